// Collision shapes the cloth cannot enter (plane, sphere, oriented box, capsule, triangle mesh) and the contact
// stage that moves them along pose targets and resolves contact with friction against their moving surfaces.
#pragma once

#include <sbd_cloth/core/types.h>

#include <memory>
#include <string>
#include <vector>

namespace sbd_cloth {

class TriangleMeshShape;  // obstacle_mesh.h

/// A rigid shape. Its pose is in the cloth frame; the contact stage moves it along pose targets.
struct Obstacle {
  enum class Shape {
    kPlane,    ///< half-space below the plane through pose.translation() with normal pose z axis (a table)
    kSphere,   ///< centre pose.translation(), `radius`
    kBox,      ///< centre and orientation from pose, `half_extents` along its local axes
    kCapsule,  ///< segment of half length `half_length` along pose z through the centre, `radius`
    kCylinder, ///< axis pose z through the centre, `half_length` each way, `radius` (flat ends: a URDF cylinder)
    kMesh,     ///< the triangle surface `mesh` (its vertices in the local frame of pose), see obstacle_mesh.h
  };
  Shape shape = Shape::kPlane;
  Isometry3 pose = Isometry3::Identity();
  double radius = 0.0;               ///< m (sphere, capsule, cylinder)
  Vec3 half_extents = Vec3::Zero();  ///< m (box)
  double half_length = 0.0;          ///< m (capsule, cylinder)
  double friction = 0.5;             ///< Coulomb coefficient (static = kinetic), >= 0
  double padding = 0.0;              ///< m, >= 0: the shape grown by this much (a robot link's safety margin)
  std::shared_ptr<const TriangleMeshShape> mesh;  ///< kMesh only, shared between copies (immutable)

  static Obstacle plane(const Vec3& point, const Vec3& normal, double friction = 0.5);
  static Obstacle sphere(const Vec3& center, double radius, double friction = 0.5);
  static Obstacle box(const Isometry3& pose, const Vec3& half_extents, double friction = 0.5);
  static Obstacle capsule(const Isometry3& pose, double half_length, double radius, double friction = 0.5);
  static Obstacle cylinder(const Isometry3& pose, double half_length, double radius, double friction = 0.5);
  static Obstacle triangleMesh(const Isometry3& pose, std::shared_ptr<const TriangleMeshShape> mesh,
                               double friction = 0.5);

  /// Empty when usable, else what is wrong (non-finite pose, non-positive size, negative friction or padding,
  /// a mesh shape without a mesh).
  std::string validate() const;
};

/// Signed distance from p to the obstacle's surface grown by its padding (negative inside) and the outward
/// unit normal there. Exact for every primitive (boxes: the exact box SDF, normal of the nearest face inside).
/// Meshes: exact within `search_radius` of the surface (inside or out), else a lower bound > search_radius
/// (see TriangleMeshShape::closest): contact only needs the distance when it is small.
double signedDistance(const Obstacle& obstacle, const Vec3& p, Vec3* normal,
                      double search_radius = 1e300);

/// signedDistance() for contact: a point inside a box or a cylinder leaves through the face on the side of
/// `came_from` (where it was relative to the obstacle's current pose: its previous position moved with the
/// obstacle) instead of the nearest face, so that a vertex a moving obstacle drove deep into it is pushed
/// ahead, not through another face (under a box that rests on a table, through a thin finger). Every other
/// case is signedDistance()'s.
double contactDistance(const Obstacle& obstacle, const Vec3& p, const Vec3& came_from, Vec3* normal,
                       double search_radius = 1e300);

/// One obstacle alone (ObstacleContacts::resolve() treats all of a vertex's contacts together):
/// pushes a particle that came closer than `thickness` to the surface back out along the normal and applies
/// positional Coulomb friction (Macklin et al., "Unified Particle Physics for Real-Time Applications", 2014,
/// section 6.1) relative to the surface: `surface_motion` is how far the surface point the particle touches
/// moved during this substep (zero for a still obstacle). The tangential part of the relative displacement
/// (position - previous) - surface_motion is removed entirely when it is within the static cone
/// (|dx_t| < mu * penetration), else shortened by mu * penetration. A particle inside a box or a cylinder
/// leaves on the side of previous + surface_motion (contactDistance()). Returns true on contact.
bool resolveContact(const Obstacle& obstacle, double thickness, const Vec3& previous, Vec3* position,
                    const Vec3& surface_motion = Vec3::Zero());

/// The contact stage of the solver: the obstacles, their motion along pose targets and the contact impulses.
///
/// Each step, an obstacle moves from the pose it had at the end of the previous step to its target, linear in
/// translation and slerp in rotation across the substeps (as kinematic groups do), so a fast tf frame sweeps
/// smoothly instead of jumping once per step. In a substep every free vertex closer than the contact
/// thickness to an obstacle is projected out and its displacement relative to the obstacle's surface
/// (the surface point's motion over the substep, from the previous substep's pose to this one's) is limited by
/// Coulomb's cone: a moving box drags a lying cloth, a moving tray carries it, two closing fingers pinch it.
/// The positional corrections, times the vertex masses over h^2, are the contact forces (XPBD's force
/// estimate, Macklin et al. 2016, eq. 17 with lambda = m dx); their step average per obstacle is reported.
class ObstacleContacts {
 public:
  /// Replaces the obstacles; each starts and stays at its pose until setTarget().
  /// \throw std::invalid_argument naming the obstacle index if one fails Obstacle::validate().
  void set(const std::vector<Obstacle>& obstacles);
  /// Pose obstacle i reaches at the end of the next step. \throw std::invalid_argument on an unknown index or
  /// a non-finite / non-rigid pose.
  void setTarget(std::size_t i, const Isometry3& pose);
  /// Puts obstacle i at `pose` at once, without sweeping through the space between (no surface motion): for
  /// a frame seen for the first time. \throw std::invalid_argument as setTarget().
  void place(std::size_t i, const Isometry3& pose);
  /// A disabled obstacle touches nothing (a robot link whose tf frame has not been seen yet). Default: enabled.
  /// \throw std::invalid_argument on an unknown index.
  void setEnabled(std::size_t i, bool enabled);
  bool enabled(std::size_t i) const { return motion_.at(i).enabled; }
  /// The obstacles with their current poses (between steps: where the last step left them).
  const std::vector<Obstacle>& obstacles() const { return obstacles_; }
  bool empty() const { return obstacles_.empty(); }
  /// Force the cloth exerted on obstacle i, N, averaged over the last step (zero before the first).
  Vec3 force(std::size_t i) const;

  // --- called by the solver ------------------------------------------------------------------------------
  /// Moves every obstacle to its pose at `fraction` (0..1] of the step.
  void beginSubstep(double fraction);
  /// Resolves contact for every vertex of non-zero inverse mass.
  void resolve(double thickness, const std::vector<double>& masses, const std::vector<double>& inverse_masses,
               const std::vector<Vec3>& previous, std::vector<Vec3>* positions);
  /// Ends a step of `substeps` substeps of h s: the targets become the start poses, impulses become forces.
  void endStep(int substeps, double h);
  /// Forgets the impulses of a step that was rolled back.
  void discardStep();

 private:
  /// Sets each obstacle's reaches_cloth for this substep from the free vertices' bounding box; false when no
  /// enabled obstacle can touch the cloth.
  bool cullFarObstacles(double thickness, const std::vector<double>& inverse_masses,
                        const std::vector<Vec3>& positions);

  struct Motion {
    Isometry3 start = Isometry3::Identity();     // pose at the beginning of the step
    Isometry3 target = Isometry3::Identity();    // pose at its end
    Isometry3 previous = Isometry3::Identity();  // pose at the previous substep (surface motion)
    Vec3 impulse = Vec3::Zero();                 // sum of m dx over the step's substeps, on the cloth
    Vec3 force = Vec3::Zero();                   // last step's average force of the cloth on the obstacle
    bool enabled = true;
    bool moving = false;                         // during the current substep
    Vec3 bound_world = Vec3::Zero();             // broad-phase centre in the cloth frame, current substep
    double bound_radius = 0.0;                   // local bounding sphere (broad phase), <0: unbounded
    Vec3 bound_center = Vec3::Zero();            // its centre in the obstacle's frame
    bool reaches_cloth = true;                   // during the current substep: near the cloth's bounding box
  };
  std::vector<Obstacle> obstacles_;
  std::vector<Motion> motion_;
  std::vector<Isometry3> backs_;     // per obstacle: current -> previous substep pose (scratch)
  std::vector<Isometry3> forwards_;  // their inverses: previous -> current (scratch)
};

/// Pose a fraction of the way from `from` to `to`: linear in translation, slerp in rotation.
Isometry3 interpolatePose(const Isometry3& from, const Isometry3& to, double fraction);

}  // namespace sbd_cloth
