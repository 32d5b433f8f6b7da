#include <sbd_cloth/core/obstacle_mesh.h>
#include <sbd_cloth/ros/marker_conversion.h>

#include <algorithm>

namespace sbd_cloth {
namespace {

/// Line width of the edge marker, m: visible but thin next to the default grid's 42 mm edges.
constexpr double kEdgeLineWidth = 0.003;
/// Pin and grasp spheres: this fraction of the mean rest edge length, within [kMinSphere, kMaxSphere] m.
constexpr double kSphereEdgeFraction = 0.6;
constexpr double kMinSphere = 0.01;
constexpr double kMaxSphere = 0.05;
/// Obstacle planes are drawn as square slabs of this side and thickness, m.
constexpr double kPlaneSide = 2.0;
constexpr double kPlaneThickness = 0.01;

std_msgs::ColorRGBA rgba(float r, float g, float b, float a) {
  std_msgs::ColorRGBA color;
  color.r = r;
  color.g = g;
  color.b = b;
  color.a = a;
  return color;
}

visualization_msgs::Marker makeMarker(const std::string& frame_id, const char* ns, int32_t type, int id = 0) {
  visualization_msgs::Marker marker;
  marker.header.frame_id = frame_id;
  marker.ns = ns;
  marker.id = id;
  marker.type = type;
  marker.action = visualization_msgs::Marker::ADD;
  marker.pose.orientation.w = 1.0;       // identity: points are already in frame_id
  marker.lifetime = ros::Duration(0.0);  // until replaced
  return marker;
}

void setPoint(const Vec3& position, geometry_msgs::Point* point) {
  point->x = position.x();
  point->y = position.y();
  point->z = position.z();
}

void setPose(const Isometry3& pose, geometry_msgs::Pose* out) {
  setPoint(pose.translation(), &out->position);
  const Quat q(pose.linear());
  out->orientation.x = q.x();
  out->orientation.y = q.y();
  out->orientation.z = q.z();
  out->orientation.w = q.w();
}

void fillSpheres(const std::vector<Vec3>& positions, const std::vector<VertexIndex>& vertices,
                 visualization_msgs::Marker* marker) {
  // rviz refuses a SPHERE_LIST without points: an empty list deletes the marker instead.
  marker->action = vertices.empty() ? visualization_msgs::Marker::DELETE : visualization_msgs::Marker::ADD;
  marker->points.resize(vertices.size());
  for (std::size_t k = 0; k < vertices.size(); ++k) setPoint(positions[vertices[k]], &marker->points[k]);
}

/// The colour a triangle list with per-vertex colours would show at a triangle's centroid (rviz interpolates
/// vertex colours linearly), for the one colour per triangle.
std_msgs::ColorRGBA meanColor(const std_msgs::ColorRGBA& a, const std_msgs::ColorRGBA& b,
                              const std_msgs::ColorRGBA& c) {
  constexpr float kThird = 1.0F / 3.0F;
  return rgba((a.r + b.r + c.r) * kThird, (a.g + b.g + c.g) * kThird, (a.b + b.b + c.b) * kThird,
              (a.a + b.a + c.a) * kThird);
}

}  // namespace

bool drawsEdges(EdgeMarkers choice, std::size_t vertex_count) {
  switch (choice) {
    case EdgeMarkers::kOn:
      return true;
    case EdgeMarkers::kOff:
      return false;
    case EdgeMarkers::kAuto:
      break;
  }
  return vertex_count <= kAutoEdgeMaxVertices;
}

std_msgs::ColorRGBA stretchColor(double stretch) {
  const double t = std::clamp((stretch - 1.0) / 0.2, 0.0, 1.0);
  // Blue (0.15, 0.35, 0.95) -> green (0.2, 0.8, 0.3) at t = 0.5 -> red (0.95, 0.15, 0.1).
  const double u = t < 0.5 ? 2.0 * t : 2.0 * t - 1.0;
  const float r = static_cast<float>(t < 0.5 ? 0.15 + u * 0.05 : 0.2 + u * 0.75);
  const float g = static_cast<float>(t < 0.5 ? 0.35 + u * 0.45 : 0.8 - u * 0.65);
  const float b = static_cast<float>(t < 0.5 ? 0.95 - u * 0.65 : 0.3 - u * 0.2);
  return rgba(r, g, b, 1.0F);
}

void computeVertexStretch(const std::vector<Vec3>& positions, const std::vector<Edge>& edges,
                          const std::vector<double>& inverse_rest_lengths, std::vector<double>* stretch) {
  stretch->assign(positions.size(), 0.0);  // no reallocation after the first call
  for (std::size_t e = 0; e < edges.size(); ++e) {
    const double s = (positions[edges[e].a] - positions[edges[e].b]).norm() * inverse_rest_lengths[e];
    (*stretch)[edges[e].a] = std::max((*stretch)[edges[e].a], s);
    (*stretch)[edges[e].b] = std::max((*stretch)[edges[e].b], s);
  }
  for (double& s : *stretch) {
    if (s == 0.0) s = 1.0;  // a vertex without edges (or all of them collapsed) shows the rest colour
  }
}

visualization_msgs::Marker makeObstacleMarker(const std::string& frame_id, const Obstacle& obstacle, int id) {
  using visualization_msgs::Marker;
  Marker marker = makeMarker(frame_id, kObstacleMarkerNamespace, Marker::CUBE, id);
  marker.color = rgba(0.55F, 0.45F, 0.35F, 1.0F);  // wood-like, apart from the cloth's stretch colours
  Isometry3 pose = obstacle.pose;
  switch (obstacle.shape) {
    case Obstacle::Shape::kPlane:
      // Top face on the plane: the slab's centre is half a thickness below it along the normal.
      pose.translation() -= 0.5 * kPlaneThickness * obstacle.pose.linear().col(2);
      marker.scale.x = marker.scale.y = kPlaneSide;
      marker.scale.z = kPlaneThickness;
      break;
    case Obstacle::Shape::kSphere:
      marker.type = Marker::SPHERE;
      marker.scale.x = marker.scale.y = marker.scale.z = 2.0 * obstacle.radius;
      break;
    case Obstacle::Shape::kBox:
      marker.scale.x = 2.0 * obstacle.half_extents.x();
      marker.scale.y = 2.0 * obstacle.half_extents.y();
      marker.scale.z = 2.0 * obstacle.half_extents.z();
      break;
    case Obstacle::Shape::kCapsule:  // the cylinder between the caps; the caps are two more markers
    case Obstacle::Shape::kCylinder:
      marker.type = Marker::CYLINDER;
      marker.scale.x = marker.scale.y = 2.0 * (obstacle.radius + obstacle.padding);
      marker.scale.z = 2.0 * obstacle.half_length;
      if (obstacle.shape == Obstacle::Shape::kCylinder) marker.scale.z += 2.0 * obstacle.padding;
      break;
    case Obstacle::Shape::kMesh: {
      marker.type = Marker::TRIANGLE_LIST;  // points in the mesh's frame, placed by the marker's pose
      marker.scale.x = marker.scale.y = marker.scale.z = 1.0;
      const std::vector<Vec3>& vertices = obstacle.mesh->vertices();
      for (const Triangle& t : obstacle.mesh->triangles()) {
        for (const VertexIndex v : t) {
          geometry_msgs::Point point;
          setPoint(vertices[v], &point);
          marker.points.push_back(point);
        }
      }
      break;
    }
  }
  if (obstacle.shape == Obstacle::Shape::kSphere) marker.scale.x = marker.scale.y = marker.scale.z += 2.0 * obstacle.padding;
  if (obstacle.shape == Obstacle::Shape::kBox) {
    marker.scale.x += 2.0 * obstacle.padding;
    marker.scale.y += 2.0 * obstacle.padding;
    marker.scale.z += 2.0 * obstacle.padding;
  }
  setPose(pose, &marker.pose);
  return marker;
}

namespace {

/// The centre of a capsule's cap sphere: `end` -1 or 1 half lengths along its axis.
Isometry3 capsuleCapPose(const Obstacle& capsule, int end) {
  Isometry3 pose = capsule.pose;
  pose.translation() += end * capsule.half_length * capsule.pose.linear().col(2);
  return pose;
}

}  // namespace

visualization_msgs::Marker makeCapsuleCapMarker(const std::string& frame_id, const Obstacle& capsule, int id,
                                                 int end) {
  using visualization_msgs::Marker;
  Marker marker = makeMarker(frame_id, kObstacleCapMarkerNamespace, Marker::SPHERE, id);
  marker.color = rgba(0.55F, 0.45F, 0.35F, 1.0F);
  marker.scale.x = marker.scale.y = marker.scale.z = 2.0 * (capsule.radius + capsule.padding);
  setPose(capsuleCapPose(capsule, end), &marker.pose);
  return marker;
}

ClothMarkers::ClothMarkers(const std::string& frame_id, const ClothMesh& mesh, const MeshTopology& topology,
                           const std::vector<Obstacle>& obstacles, bool draw_edges)
    : triangles_(mesh.triangles), topology_(topology), draw_edges_(draw_edges) {
  using visualization_msgs::Marker;
  for (const Edge& edge : topology.edges()) {
    inverse_rest_lengths_.push_back(1.0 / (mesh.positions[edge.a] - mesh.positions[edge.b]).norm());
  }
  markers_.markers.resize(kFirstObstacleMarker);

  Marker& cloth = markers_.markers[kTriangleMarker];
  cloth = makeMarker(frame_id, kTriangleMarkerNamespace, Marker::TRIANGLE_LIST);
  cloth.scale.x = cloth.scale.y = cloth.scale.z = 1.0;  // TRIANGLE_LIST scales its points by this
  cloth.color = stretchColor(1.0);                      // used by rviz only when `colors` is empty
  cloth.points.resize(3 * triangles_.size());
  cloth.colors.resize(triangles_.size());  // one per triangle: rviz's face colours
  stretch_.reserve(mesh.vertexCount());
  vertex_colors_.resize(mesh.vertexCount());

  Marker& edges = markers_.markers[kEdgeMarker];
  edges = makeMarker(frame_id, kEdgeMarkerNamespace, Marker::LINE_LIST);
  edges.scale.x = kEdgeLineWidth;  // LINE_LIST: line width, m
  edges.color = rgba(0.08F, 0.08F, 0.12F, 1.0F);
  if (draw_edges_) {
    edges.points.resize(2 * topology.edges().size());
  } else {
    edges.action = Marker::DELETE;  // also clears a wireframe an earlier run left in rviz
  }

  const double diameter =
      std::clamp(kSphereEdgeFraction * topology.meanRestEdgeLength(), kMinSphere, kMaxSphere);
  Marker& pins = markers_.markers[kPinMarker];
  pins = makeMarker(frame_id, kPinMarkerNamespace, Marker::SPHERE_LIST);
  pins.scale.x = pins.scale.y = pins.scale.z = diameter;
  pins.color = rgba(1.0F, 0.85F, 0.1F, 1.0F);  // yellow
  Marker& grasps = markers_.markers[kGraspMarker];
  grasps = makeMarker(frame_id, kGraspMarkerNamespace, Marker::SPHERE_LIST);
  grasps.scale.x = grasps.scale.y = grasps.scale.z = diameter;
  grasps.color = rgba(0.9F, 0.2F, 0.9F, 1.0F);  // magenta

  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    markers_.markers.push_back(makeObstacleMarker(frame_id, obstacles[i], static_cast<int>(i)));
  }
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    if (obstacles[i].shape != Obstacle::Shape::kCapsule) continue;
    cap_owners_.push_back(i);
    markers_.markers.push_back(makeCapsuleCapMarker(frame_id, obstacles[i], static_cast<int>(2 * i), -1));
    markers_.markers.push_back(makeCapsuleCapMarker(frame_id, obstacles[i], static_cast<int>(2 * i + 1), 1));
  }
}

void ClothMarkers::updateObstacles(const std::vector<Obstacle>& obstacles, const std::vector<bool>& enabled) {
  using visualization_msgs::Marker;
  const std::size_t count = std::min(obstacles.size(), markers_.markers.size() - kFirstObstacleMarker);
  for (std::size_t i = 0; i < count; ++i) {
    Marker& marker = markers_.markers[kFirstObstacleMarker + i];
    // Only the pose moves; a plane's slab sits half its thickness below the plane.
    Isometry3 pose = obstacles[i].pose;
    if (obstacles[i].shape == Obstacle::Shape::kPlane)
      pose.translation() -= 0.5 * kPlaneThickness * obstacles[i].pose.linear().col(2);
    setPose(pose, &marker.pose);
    marker.action = i < enabled.size() && !enabled[i] ? Marker::DELETE : Marker::ADD;
  }
  for (std::size_t c = 0; c < cap_owners_.size(); ++c) {
    const std::size_t i = cap_owners_[c];
    for (int end = 0; end < 2; ++end) {
      Marker& marker = markers_.markers[kFirstObstacleMarker + obstacles.size() + 2 * c + end];
      setPose(capsuleCapPose(obstacles[i], end == 0 ? -1 : 1), &marker.pose);  // only the pose, no new Marker
      marker.action = i < enabled.size() && !enabled[i] ? Marker::DELETE : Marker::ADD;
    }
  }
}

const visualization_msgs::MarkerArray& ClothMarkers::update(const std::vector<Vec3>& positions,
                                                            const std::vector<VertexIndex>& pinned,
                                                            const std::vector<VertexIndex>& grasped,
                                                            const ros::Time& stamp) {
  computeVertexStretch(positions, topology_.edges(), inverse_rest_lengths_, &stretch_);
  for (std::size_t v = 0; v < stretch_.size(); ++v) vertex_colors_[v] = stretchColor(stretch_[v]);
  visualization_msgs::Marker& cloth = markers_.markers[kTriangleMarker];
  for (std::size_t f = 0; f < triangles_.size(); ++f) {
    const Triangle& t = triangles_[f];
    for (int c = 0; c < 3; ++c) setPoint(positions[t[c]], &cloth.points[3 * f + c]);
    cloth.colors[f] = meanColor(vertex_colors_[t[0]], vertex_colors_[t[1]], vertex_colors_[t[2]]);
  }
  if (draw_edges_) {
    visualization_msgs::Marker& edges = markers_.markers[kEdgeMarker];
    std::size_t k = 0;
    for (const Edge& edge : topology_.edges()) {
      setPoint(positions[edge.a], &edges.points[k++]);
      setPoint(positions[edge.b], &edges.points[k++]);
    }
  }
  fillSpheres(positions, pinned, &markers_.markers[kPinMarker]);
  fillSpheres(positions, grasped, &markers_.markers[kGraspMarker]);
  for (visualization_msgs::Marker& marker : markers_.markers) marker.header.stamp = stamp;
  return markers_;
}

}  // namespace sbd_cloth
