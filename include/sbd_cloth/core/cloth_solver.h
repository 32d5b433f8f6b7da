// The cloth solver: XPBD on Strain-Based Dynamics triangle constraints with small steps, damping, pins,
// kinematic groups (grasps), obstacle contact, per-step metrics and rollback on non-finite states.
//
// Units are SI throughout and positions are in the cloth frame. The solver is deterministic: the same mesh,
// options and calls give bit-identical states in the same build, whatever options.threads is. Internally it
// is a SolverState and an ordered list of constraint stages (constraint_stage.h; docs/algorithm.md, "Solver
// stages").
#pragma once

#include <sbd_cloth/core/bending.h>
#include <sbd_cloth/core/bending_rigidity.h>
#include <sbd_cloth/core/constraint_stage.h>
#include <sbd_cloth/core/metrics.h>
#include <sbd_cloth/core/obstacles.h>
#include <sbd_cloth/core/self_collision.h>
#include <sbd_cloth/core/solver_options.h>
#include <sbd_cloth/core/strain_triangle.h>
#include <sbd_cloth/core/topology.h>

#include <cmath>
#include <map>
#include <memory>
#include <vector>

namespace sbd_cloth {

class BendingRigidityStage;
class ObstacleContactStage;
class SelfCollisionStage;

/// Identifies a kinematic group while it exists.
using GroupId = int;

class ClothSolver {
 public:
  /// \throw std::invalid_argument if options.validate() reports a problem, MeshError if the mesh fails
  /// validateMesh().
  ClothSolver(const ClothMesh& mesh, const SolverOptions& options);
  // The metrics calculator refers to this object's rest data: hold a solver in place or by pointer.
  ClothSolver(const ClothSolver&) = delete;
  ClothSolver& operator=(const ClothSolver&) = delete;

  /// Advances the simulation by dt seconds (dt > 0, finite) in options().substeps substeps. Kinematic groups
  /// reach the targets set since the previous call at the end of the step.
  /// \throw std::invalid_argument if dt is not a positive finite number.
  const StepMetrics& step(double dt);

  /// Replaces the options between steps, e.g. from dynamic_reconfigure: compliances, damping, substeps,
  /// iterations, gravity and contact thickness take effect at the next step without moving the cloth.
  /// \throw std::invalid_argument if the options fail validate(), or change what was built at construction
  /// (areal density, the bending model, its levels, level_span, tight_level_offset, pin_ring or
  /// compression_springs); the old options then stay. Spring and bending compliances may change.
  void setOptions(const SolverOptions& options);

  // --- attachments -----------------------------------------------------------------------------------------
  /// Holds vertex v where it is now (inverse mass 0), together with its free neighbours up to ring
  /// options().bending.pin_ring: the pin's patch (neighbours already pinned are shared with their pins,
  /// grasped ones stay with their group). Pinned and grasped vertices also get the tight-level bending
  /// springs. Pinning v again does nothing.
  /// \throw std::out_of_range for an unknown vertex, std::invalid_argument if v belongs to a kinematic group.
  void pin(VertexIndex v);
  /// Frees v: removes every pin whose patch contains v (the whole patch, except vertices another pin's patch
  /// still covers). Unpinning a free vertex does nothing.
  /// \throw std::out_of_range for an unknown vertex, std::invalid_argument if v belongs to a kinematic group.
  void unpin(VertexIndex v);
  /// True for every vertex of a pin's patch.
  bool isPinned(VertexIndex v) const;
  /// Every pinned vertex, ascending.
  std::vector<VertexIndex> pinnedVertices() const;
  /// Force the cloth exerts on pinned vertex v, N, averaged over the last step: the constraint forces
  /// (lambda * grad C / h^2, the XPBD force estimate of Macklin et al. 2016) plus the vertex's own weight,
  /// i.e. the load the support carries. Zero for a free vertex.
  Vec3 pinForce(VertexIndex v) const;

  /// Makes `vertices` follow a rigid transform, starting at `pose` (any frame the caller tracks, e.g. the
  /// gripper's): each vertex keeps its offset pose^-1 * x. As for pins, the free neighbours of the vertices
  /// up to ring options().bending.pin_ring join the group (see groupVertices()). Returns the new group's id.
  /// \throw std::out_of_range for an unknown vertex, std::invalid_argument for an empty list, a non-finite
  /// pose, or a vertex that is pinned or already in a group.
  GroupId addKinematicGroup(const std::vector<VertexIndex>& vertices, const Isometry3& pose);
  /// Target pose the group reaches at the end of the next step; across the substeps the pose is interpolated
  /// (linear translation, slerp rotation) from the previous target, so a moving gripper drags the cloth
  /// smoothly instead of jumping once per step. \throw std::invalid_argument on an unknown id or bad pose.
  void setGroupTarget(GroupId group, const Isometry3& pose);
  /// Releases the group's vertices (they keep the group's last velocity). \throw std::invalid_argument.
  void removeKinematicGroup(GroupId group);
  /// Force the cloth exerts on the group, N, as for pinForce(). \throw std::invalid_argument on an unknown
  /// id.
  Vec3 groupForce(GroupId group) const;
  const std::vector<VertexIndex>& groupVertices(GroupId group) const;

  // --- obstacles -------------------------------------------------------------------------------------------
  /// Replaces the obstacle set (poses in the cloth frame); each stays where it is until setObstacleTarget().
  /// \throw std::invalid_argument naming the obstacle index if one fails Obstacle::validate().
  void setObstacles(const std::vector<Obstacle>& obstacles);
  /// Pose obstacle i reaches at the end of the next step, interpolated across the substeps like a kinematic
  /// group's; contact friction acts relative to its moving surface (ObstacleContacts).
  /// \throw std::invalid_argument on an unknown index or a non-finite pose.
  void setObstacleTarget(std::size_t i, const Isometry3& pose) { obstacleContacts().setTarget(i, pose); }
  /// Puts obstacle i at `pose` at once (ObstacleContacts::place()); disables or enables it.
  void placeObstacle(std::size_t i, const Isometry3& pose) { obstacleContacts().place(i, pose); }
  void setObstacleEnabled(std::size_t i, bool enabled) { obstacleContacts().setEnabled(i, enabled); }
  bool obstacleEnabled(std::size_t i) const { return obstacleContacts().enabled(i); }
  /// The obstacles at their current poses.
  const std::vector<Obstacle>& obstacles() const { return obstacleContacts().obstacles(); }
  /// Force the cloth exerted on obstacle i over the last step, N (contact and friction; opposite to what the
  /// obstacle does to the cloth). \throw std::invalid_argument on an unknown index.
  Vec3 obstacleForce(std::size_t i) const { return obstacleContacts().force(i); }

  // --- state -----------------------------------------------------------------------------------------------
  /// Replaces all positions (m) and sets every velocity to zero, e.g. to reset the cloth. Pinned vertices are
  /// held at their new positions; group members return to their group's pose at the next step.
  /// \throw std::invalid_argument on a wrong count or a non-finite coordinate (the state is then unchanged).
  void setPositions(const std::vector<Vec3>& positions);
  const std::vector<Vec3>& positions() const { return state_.positions; }
  const std::vector<Vec3>& velocities() const { return state_.velocities; }
  const std::vector<double>& masses() const { return masses_; }
  double totalMass() const { return total_mass_; }
  const StepMetrics& metrics() const { return metrics_; }
  const SolverOptions& options() const { return options_; }
  const MeshTopology& topology() const { return *topology_; }
  const std::vector<StrainTriangleRest>& strainTriangles() const { return triangles_; }
  /// Number of scalar strain constraints solved per iteration (3 per triangle).
  std::size_t constraintCount() const { return 3 * triangles_.size(); }
  /// Bending constraints solved per iteration: springs, dihedral or isometric elements (0 for kNone).
  std::size_t bendingConstraintCount() const;
  /// The spring network of the crossover, adaptive and lod models; null for the others.
  const SpringNetwork* springNetwork() const;
  /// The curvature elements of options().bending_rigidity (built for every mesh; solved while the rigidity
  /// is > 0).
  const BendingRigidity& bendingRigidity() const;
  /// How far options().bending_rigidity is from its exact range for steps of dt seconds: the worst r_v of the
  /// one-iteration rigidity step (BendingRigidity::numericalRatio at the substep dt / options().substeps,
  /// over the free vertices). <= 1: every vertex gets the rigidity G exactly; above, the vertices that bend
  /// most get down to G / ratio (the step's stability bound; docs/algorithm.md "Bending rigidity"), a bending
  /// length down to c / ratio^(1/3). 0 while the rigidity is 0, iterations > 1 or options().implicit_rigidity
  /// (those solves have no such bound). r grows as (dt / substeps)^2 / l^4 (l the cell size): a fine mesh
  /// needs more substeps. \throw std::invalid_argument if dt is not a positive finite number.
  double bendingRigidityRatio(double dt) const;
  /// The fewest substeps per step of dt seconds for which bendingRigidityRatio(dt) <= 1 with the other
  /// options as they are (options().substeps when it already is). \throw std::invalid_argument if dt is not a
  /// positive finite number.
  int substepsForExactRigidity(double dt) const;
  /// The constraint stages in the order they run (constraint_stage.h).
  std::vector<const ConstraintStage*> stages() const;
  /// Ring levels in use (adaptive and lod; zero otherwise).
  const BendingLevels& bendingLevels() const { return bending_levels_; }
  /// Threads the solver runs on (options().threads resolved: 0 = all cores).
  int threadCount() const { return parallel_->threads(); }
  /// Self-collision thickness in use, m: options().self_collision.thickness, or the automatic default.
  double selfCollisionThickness() const;
  /// The self-collision detector; null while self-collision has never been enabled.
  const SelfCollision* selfCollision() const;
  /// Simulated time since construction, s.
  double time() const { return time_; }

 private:
  /// A vertex not held by anything.
  static constexpr int kFree = -1;
  /// A pinned vertex; group members hold their group's slot index (>= 0).
  static constexpr int kPinned = -2;
  /// A vertex in no triangle: no mass, held fixed, reports no force.
  static constexpr int kIsolated = -3;

  struct KinematicGroup {
    bool active = false;
    std::vector<VertexIndex> vertices;
    std::vector<Vec3> local_offsets;                // pose^-1 * x at creation
    Isometry3 start_pose = Isometry3::Identity();   // pose at the beginning of the current step
    Isometry3 target_pose = Isometry3::Identity();  // pose at its end
  };

  void checkVertex(VertexIndex v) const;
  const KinematicGroup& checkedGroup(GroupId group) const;
  /// Substep `index` (0-based) of options().substeps, each h s long.
  void substep(double h, int index);
  void predictPositions(double h, double fraction);
  /// The stage list of docs/algorithm.md: bending stages, strain triangles, self-collision, obstacle contacts.
  void buildStages(const ClothMesh& mesh);
  /// v and its neighbours up to the pin ring.
  std::vector<VertexIndex> patch(VertexIndex v);
  void updateVelocities(double h);
  void applyDeformationDamping(double h);
  /// Last in a vertex's velocity update, so that nothing after it speeds the vertex up again.
  void clampSpeed(Vec3* velocity) const {
    const double speed_squared = velocity->squaredNorm();
    if (speed_squared > options_.max_speed * options_.max_speed)
      *velocity *= options_.max_speed / std::sqrt(speed_squared);
  }
  void setHeld(VertexIndex v, int holder);
  void release(VertexIndex v);
  bool stateIsFinite() const;

  SolverOptions options_;
  std::unique_ptr<MeshTopology> topology_;
  std::vector<StrainTriangleRest> triangles_;

  SolverState state_;
  std::vector<double> masses_;
  std::vector<int> holder_;       // kFree, kPinned, kIsolated or a group slot
  std::vector<Vec3> held_force_;  // reported force per held vertex, from the last step
  std::vector<KinematicGroup> groups_;

  std::unique_ptr<ParallelChunks> parallel_;  // the threads of options_.threads
  /// Vertices per chunk of the velocity update, whose damping sums are kept per chunk: fixed, so that the
  /// sums do not depend on the threads (and the fewest a thread gets in the other per-vertex loops).
  static constexpr std::size_t kVerticesPerChunk = 2048;
  struct DampingSums {  // one chunk's share of the free vertices' sums about the origin (updateVelocities())
    double mass = 0.0;
    Vec3 first_moment = Vec3::Zero(), momentum = Vec3::Zero(), angular_momentum = Vec3::Zero();
    Mat3 second_moment = Mat3::Zero();  // sum m x x^T
  };
  std::vector<DampingSums> damping_sums_;

  // The constraint stages in the order they run; the typed pointers below point into this list.
  std::vector<std::unique_ptr<ConstraintStage>> stages_;
  std::vector<const ConstraintStage*> bending_stages_;  // for bendingConstraintCount()
  const SpringNetwork* springs_ = nullptr;              // the spring stage's network, if any
  ObstacleContactStage* contacts_ = nullptr;            // always present
  SelfCollisionStage* self_collision_ = nullptr;        // always present (idle while disabled)
  BendingRigidityStage* rigidity_ = nullptr;            // always present (idle while the rigidity is 0)
  ObstacleContacts& obstacleContacts();
  const ObstacleContacts& obstacleContacts() const;

  BendingLevels bending_levels_;
  std::unique_ptr<KRingSearch> ring_search_;
  std::map<VertexIndex, std::vector<VertexIndex>> pin_patches_;  // pinned vertex -> the vertices it holds

  // Positions of the last finite state, restored (at rest) when a step produces a non-finite value.
  std::vector<Vec3> good_positions_;

  std::unique_ptr<MetricsCalculator> metrics_calculator_;
  StepMetrics metrics_;
  double total_mass_ = 0.0;
  double time_ = 0.0;
};

}  // namespace sbd_cloth
