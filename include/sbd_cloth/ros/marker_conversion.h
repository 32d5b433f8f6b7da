// Cloth state -> rviz markers (ROS adapter). ClothMarkers holds one visualization_msgs/MarkerArray, all in
// `frame_id` with an identity pose unless said otherwise, points in m:
//   [kTriangleMarker] ns "cloth", id 0, TRIANGLE_LIST: 3 points per triangle, in triangle order and the mesh's
//                     winding, and one colour per triangle (colors.size() == points.size() / 3): the mean of its
//                     three vertices' stretch colours (stretchColor() of the local stretch). One winding shows
//                     both sides: rviz (1.14, triangle_list_marker.cpp) draws a TRIANGLE_LIST with culling off
//                     and, when it has colours, unlit, so the back face looks exactly like the front.
//   [kEdgeMarker]     ns "cloth_edges", id 0, LINE_LIST: 2 points per mesh edge (thin, dark), the mesh
//                     structure; when the wireframe is off (drawsEdges()), a DELETE without points.
//   [kPinMarker]      ns "pins", id 0, SPHERE_LIST: one sphere per pinned vertex;
//   [kGraspMarker]    ns "grasps", id 0, SPHERE_LIST: one sphere per grasped vertex;
//   [kFirstObstacleMarker + i] ns "obstacles", id i: obstacle i (plane: a 2 m x 2 m slab 1 cm thick whose top
//                     face is the plane; sphere; box; capsule: its cylinder; cylinder; mesh: TRIANGLE_LIST),
//                     grown by its padding, at its current pose; then per capsule, in obstacle order, two
//                     markers ns "obstacle_caps", ids 2 i and 2 i + 1, SPHERE: its end caps.
// The constructor sets every fixed field and sizes every buffer once; update() overwrites points, colours and
// stamps in place (no allocation per frame once the pin and grasp lists have reached their size).
#pragma once

#include <ros/time.h>
#include <sbd_cloth/core/mesh.h>
#include <sbd_cloth/core/obstacles.h>
#include <sbd_cloth/core/topology.h>
#include <sbd_cloth/core/types.h>
#include <std_msgs/ColorRGBA.h>
#include <visualization_msgs/MarkerArray.h>

#include <string>
#include <vector>

namespace sbd_cloth {

constexpr char kTriangleMarkerNamespace[] = "cloth";
constexpr char kEdgeMarkerNamespace[] = "cloth_edges";
constexpr char kPinMarkerNamespace[] = "pins";
constexpr char kGraspMarkerNamespace[] = "grasps";
constexpr char kObstacleMarkerNamespace[] = "obstacles";
constexpr char kObstacleCapMarkerNamespace[] = "obstacle_caps";

/// Positions of the markers in ClothMarkers::markers().
constexpr std::size_t kTriangleMarker = 0;
constexpr std::size_t kEdgeMarker = 1;
constexpr std::size_t kPinMarker = 2;
constexpr std::size_t kGraspMarker = 3;
constexpr std::size_t kFirstObstacleMarker = 4;

/// The ~markers/edges choice: the wireframe always, never, or only on a cloth of at most kAutoEdgeMaxVertices.
enum class EdgeMarkers { kAuto, kOn, kOff };

/// kAuto draws the wireframe up to this many vertices (50 x 50, which covers every shipped config). Above it the
/// lines cost nearly as many bytes as the surface (about 6 points per vertex each: 0.35 MB per message at
/// 50 x 50, 1.43 MB at 100 x 100, against 1.72 MB for the surface there), and on a 1 m cloth of 100 x 100 the
/// 3 mm lines, 1 cm apart, hide most of the stretch colours.
constexpr std::size_t kAutoEdgeMaxVertices = 2500;

/// Whether a cloth of `vertex_count` vertices gets the wireframe under `choice`.
bool drawsEdges(EdgeMarkers choice, std::size_t vertex_count);

/// Stretch colour legend: blue at a local stretch <= 1.0 (rest length or compressed), green at 1.1, red at
/// >= 1.2, linear in between; opaque.
std_msgs::ColorRGBA stretchColor(double stretch);

/// Local stretch of every vertex: the largest current / rest length of its edges (1 without edges).
/// `inverse_rest_lengths` has one entry per edge.
void computeVertexStretch(const std::vector<Vec3>& positions, const std::vector<Edge>& edges,
                          const std::vector<double>& inverse_rest_lengths, std::vector<double>* stretch);

/// A marker for one obstacle (ns "obstacles", id `id`).
visualization_msgs::Marker makeObstacleMarker(const std::string& frame_id, const Obstacle& obstacle, int id);

class ClothMarkers {
 public:
  /// `topology` must be that of `mesh` and outlive this object. `draw_edges`: fill the wireframe marker (else it
  /// is a DELETE without points), see drawsEdges().
  ClothMarkers(const std::string& frame_id, const ClothMesh& mesh, const MeshTopology& topology,
               const std::vector<Obstacle>& obstacles, bool draw_edges);

  /// Moves the obstacle markers (and capsule caps) to the obstacles' current poses; a disabled obstacle's
  /// markers become DELETE (a robot link whose tf frame has not been seen). `obstacles` as at construction.
  void updateObstacles(const std::vector<Obstacle>& obstacles, const std::vector<bool>& enabled);

  /// Refills the cloth, edge, pin and grasp markers from the current state and stamps every marker.
  const visualization_msgs::MarkerArray& update(const std::vector<Vec3>& positions,
                                                const std::vector<VertexIndex>& pinned,
                                                const std::vector<VertexIndex>& grasped,
                                                const ros::Time& stamp);

  const visualization_msgs::MarkerArray& markers() const { return markers_; }

 private:
  std::vector<Triangle> triangles_;
  const MeshTopology& topology_;
  std::vector<double> inverse_rest_lengths_;
  bool draw_edges_;
  std::vector<double> stretch_;                     // scratch, one per vertex
  std::vector<std_msgs::ColorRGBA> vertex_colors_;  // scratch, one per vertex: each is shared by ~6 triangles
  std::vector<std::size_t> cap_owners_;  // the capsules, in obstacle order: two cap markers each
  visualization_msgs::MarkerArray markers_;
};

}  // namespace sbd_cloth
