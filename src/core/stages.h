// The constraint stages of the solver (constraint_stage.h): private to src/core, built by ClothSolver in the
// order of docs/algorithm.md ("Solver stages").
#pragma once

#include <sbd_cloth/core/bending.h>
#include <sbd_cloth/core/bending_rigidity.h>
#include <sbd_cloth/core/constraint_stage.h>
#include <sbd_cloth/core/fold_stops.h>
#include <sbd_cloth/core/obstacles.h>
#include <sbd_cloth/core/self_collision.h>
#include <sbd_cloth/core/strain_triangle.h>

#include <memory>
#include <utility>
#include <vector>

namespace sbd_cloth {

// Defined in green_strain_batch.h, which only stages.cpp includes (its SIMD types stay in one file).
struct GreenStrainBatch;
struct BatchLambda;
struct SpringBatch;
struct SpringBatchLambda;

/// Distance springs of a SpringNetwork (crossover, adaptive or lod k-ring springs), XPBD. Owns the network,
/// whose tight springs follow the held vertices (heldChanged()). The springs between two free vertices are
/// coloured (no two springs of a colour share a vertex) and solved colour by colour in SIMD batches of four,
/// the batches of a colour in parallel; the springs with a held end follow, one at a time in the network's
/// order, because they all add to the held vertices' impulses. The colouring is rebuilt at the next substep
/// after an attachment changes.
class SpringStage : public ConstraintStage {
 public:
  SpringStage(std::unique_ptr<SpringNetwork> network, const char* name);
  ~SpringStage() override;
  const char* name() const override { return name_; }
  std::size_t constraintCount() const override { return network_->size(); }
  void beginSubstep(const SolverState& state, const SubstepContext& context) override;
  void solve(SolverState& state, const SubstepContext& context) override;
  void heldChanged(VertexIndex v, bool held) override;
  void optionsChanged(const SolverOptions& options) override;
  const SpringNetwork& network() const { return *network_; }
  /// Colours of the batched springs (after the first substep).
  std::size_t colourCount() const { return colour_begin_.empty() ? 0 : colour_begin_.size() - 1; }

 private:
  void buildBatches(const SolverState& state);

  std::unique_ptr<SpringNetwork> network_;
  const char* name_;
  bool batches_valid_ = false;
  std::vector<SpringBatch> batches_;       // colour by colour
  std::vector<std::size_t> colour_begin_;  // batches of colour c: [colour_begin_[c], colour_begin_[c + 1])
  std::vector<SpringBatchLambda> lambda_;  // per batch, accumulated over a substep's iterations
  std::vector<DistanceSpring> held_;       // the springs with a held end, in network order
  std::vector<double> held_lambda_;        // per held spring
};

/// Dihedral-angle elements (Mueller et al. 2007) with compliance options.bending.bending_compliance.
class DihedralStage : public ConstraintStage {
 public:
  explicit DihedralStage(std::vector<DihedralElement> elements) : elements_(std::move(elements)) {}
  const char* name() const override { return "dihedral"; }
  std::size_t constraintCount() const override { return elements_.size(); }
  void beginSubstep(const SolverState& state, const SubstepContext& context) override;
  void solve(SolverState& state, const SubstepContext& context) override;

 private:
  std::vector<DihedralElement> elements_;
  std::vector<double> lambda_;  // one per element
};

/// Isometric bending elements (Bergou et al. 2006) with compliance options.bending.bending_compliance.
class IsometricStage : public ConstraintStage {
 public:
  explicit IsometricStage(std::vector<IsometricElement> elements) : elements_(std::move(elements)) {}
  const char* name() const override { return "isometric"; }
  std::size_t constraintCount() const override { return elements_.size(); }
  void beginSubstep(const SolverState& state, const SubstepContext& context) override;
  void solve(SolverState& state, const SubstepContext& context) override;

 private:
  std::vector<IsometricElement> elements_;
  std::vector<double> lambda_;  // three per element (the vector constraint's components)
};

/// The physical bending rigidity options.bending_rigidity (N m; bending_rigidity.h: the plate's curvature
/// elements as one sparse matrix), after the bending model's stages and before the strain triangles. Idle while
/// the rigidity is 0.
class BendingRigidityStage : public ConstraintStage {
 public:
  explicit BendingRigidityStage(std::unique_ptr<BendingRigidity> rigidity) : rigidity_(std::move(rigidity)) {}
  const char* name() const override { return "bending rigidity"; }
  std::size_t constraintCount() const override { return rigidity_->rows(); }
  void beginSubstep(const SolverState& state, const SubstepContext& context) override;
  void solve(SolverState& state, const SubstepContext& context) override;
  void heldChanged(VertexIndex v, bool held) override {
    rigidity_->setHeld(v, held);
    warm_start_.clear();  // K changed, and the held vertex's move must be 0
    ratio_h_ = 0.0;
  }
  const BendingRigidity& rigidity() const { return *rigidity_; }
  /// After the positions were replaced (ClothSolver::setPositions()): the implicit step starts afresh, as it
  /// does in a new solver.
  void forgetWarmStart() { warm_start_.clear(); }
  /// Conjugate-gradient iterations of the implicit step (options.implicit_rigidity) since construction.
  long implicitIterations() const { return implicit_iterations_; }

 private:
  /// numericalRatio() at the substep, kept until the substep, the rigidity or a hold changes.
  double explicitRatio(const SolverState& state, double rigidity, double h);

  std::unique_ptr<BendingRigidity> rigidity_;
  std::vector<double> lambda_;  // three per row (the vector constraints' components), iterations > 1
  RigidityWarmStart warm_start_;
  long implicit_iterations_ = 0;
  double ratio_ = 0.0, ratio_h_ = 0.0, ratio_rigidity_ = 0.0;
};

/// The fold stops (fold_stops.h): a triangle folded past 90 degrees over all its neighbours gets its least
/// folded hinge opened to 85 degrees, once per substep after the iterations (before self-collision and the
/// obstacle contacts), so that no later membrane or spring correction of the substep folds it back. Hard
/// one-sided constraints, active only while violated (no multipliers).
class FoldStopStage : public ConstraintStage {
 public:
  explicit FoldStopStage(FoldStops stops) : stops_(std::move(stops)) {}
  const char* name() const override { return "fold stops"; }
  StagePhase phase() const override { return StagePhase::kAfterIterations; }
  std::size_t constraintCount() const override { return stops_.size(); }
  void heldChanged(VertexIndex /*v*/, bool /*held*/) override { stops_.heldChanged(); }
  void solve(SolverState& state, const SubstepContext& context) override;

 private:
  FoldStops stops_;
};

/// The strain limit (docs/algorithm.md "Stretch limit"): no mesh edge leaves it longer than
/// options.stretch_limit times its rest length (0: off). Once per substep after the iterations and the fold
/// stops, in one sweep outwards from the held vertices. Hard one-sided constraints, active only while
/// violated (no multipliers). They act where the membrane's single iteration cannot carry a whip's load along
/// the cloth within the substep.
class StretchLimitStage : public ConstraintStage {
 public:
  StretchLimitStage(const MeshTopology& topology, const std::vector<Vec3>& rest_positions);
  const char* name() const override { return "stretch limit"; }
  StagePhase phase() const override { return StagePhase::kAfterIterations; }
  std::size_t constraintCount() const override { return edges_.size(); }
  void solve(SolverState& state, const SubstepContext& context) override;
  void heldChanged(VertexIndex v, bool held) override;

 private:
  /// An edge's ends and rest length, m (16 bytes: its limit, limit_ times the rest length, is computed where it
  /// is used, so that at 250 x 250 the 186,000 edges and as many anchors take 6 MB instead of 15).
  struct LimitedEdge {
    VertexIndex a;
    VertexIndex b;
    double rest_length;
  };
  /// The longest the edge may be, m.
  double maxLength(const LimitedEdge& edge) const { return limit_ * edge.rest_length; }
  /// Whether the edge is longer than `limit` times its rest length at positions x.
  static bool beyondLimit(const LimitedEdge& edge, const Vec3* x, double limit) {
    const double max_length = limit * edge.rest_length;
    return (x[edge.a] - x[edge.b]).squaredNorm() > max_length * max_length;
  }
  bool beyondLimit(const LimitedEdge& edge, const Vec3* x) const { return beyondLimit(edge, x, limit_); }
  /// The edge as a hard, tension-only spring whose rest length is its limit.
  DistanceSpring limitSpring(const LimitedEdge& edge) const { return {edge.a, edge.b, maxLength(edge), true}; }
  /// Sorts the vertices that a held vertex reaches by their graph distance from the held vertices (then by
  /// index) and gives each its edges to the vertices before it in that order, its anchors; the other edges
  /// (of parts that no held vertex reaches) go to free_edges_.
  void orderFromHeldVertices(const std::vector<double>& inverse_masses);
  /// The sweep outwards from the holds (see solve()), logging what it overwrites in undo_. False if a vertex
  /// is pulled apart by anchors it cannot all reach (two holds farther apart than the limit lets the cloth
  /// between them be).
  /// With `edges_tested`, findEdgesBeyond() has just filled anchor_beyond_ (see the sweep).
  bool sweepFromHolds(SolverState& state, bool edges_tested);
  /// Whether any edge is beyond the limit at the current positions; fills anchor_beyond_ for the sweep.
  bool findEdgesBeyond(const SolverState& state, const ParallelChunks& parallel);
  /// One Gauss-Seidel pass over `edges`, the correction split by inverse mass.
  void projectMassWeighted(const std::vector<LimitedEdge>& edges, SolverState& state);

  const MeshTopology& topology_;
  std::vector<LimitedEdge> edges_;  // every mesh edge with a rest length, in topology order
  /// Reached vertices in solve order; vertex order_[i]'s anchors are anchors_[anchor_begin_[i],
  /// anchor_begin_[i + 1]), each with a the anchor and b the vertex.
  std::vector<VertexIndex> order_;
  std::vector<std::size_t> anchor_begin_;
  std::vector<LimitedEdge> anchors_;
  std::vector<LimitedEdge> free_edges_;
  /// Per vertex: the held vertex that its breadth-first level counts from (the nearest hold, by edges).
  std::vector<VertexIndex> root_;
  bool order_valid_ = false;
  /// Per index of order_: one of the vertex's edges to its anchors was beyond the limit before the sweep.
  std::vector<char> anchor_beyond_;
  /// Per vertex: the number of the latest sweep (sweep_) that moved it.
  std::vector<std::uint32_t> moved_in_sweep_;
  std::uint32_t sweep_ = 0;
  double limit_ = 0.0;  // options.stretch_limit as of the last solve()
  /// What the sweep overwrote (a position or a held impulse, and its value before), in order, so that a sweep
  /// that ends in a conflict can be undone without copying the whole state first.
  std::vector<std::pair<Vec3*, Vec3>> undo_;
};

/// The SBD strain triangles (Green strain, or the normalised variants of the options), colour by colour.
class StrainTriangleStage : public ConstraintStage {
 public:
  /// `triangles` must outlive the stage (the solver's rest data).
  StrainTriangleStage(const std::vector<StrainTriangleRest>& triangles, std::size_t vertex_count);
  ~StrainTriangleStage() override;
  const char* name() const override { return "strain triangles"; }
  std::size_t constraintCount() const override { return 3 * triangles_.size(); }
  void beginSubstep(const SolverState& state, const SubstepContext& context) override;
  void solve(SolverState& state, const SubstepContext& context) override;
  /// Colours of the strain triangles.
  std::size_t colourCount() const { return colour_begin_.empty() ? 0 : colour_begin_.size() - 1; }

 private:
  void buildSolveOrder(std::size_t vertex_count);

  const std::vector<StrainTriangleRest>& triangles_;
  std::vector<int> solve_order_;           // triangle indices, colour by colour
  std::vector<GreenStrainBatch> batches_;  // solve_order_ in groups of up to four vertex-disjoint triangles
  std::vector<std::size_t> colour_begin_;  // batches of colour c: [colour_begin_[c], colour_begin_[c + 1])
  std::vector<double> lambda_;             // 3 per triangle (normalised variants)
  std::vector<BatchLambda> batch_lambda_;  // per batch (Green strain)
};

/// Self-collision of the cloth (SelfCollision, self_collision.h: vertex-triangle and edge-edge proximity with
/// friction between layers), once per substep after the iterations and before the obstacle contacts, so that
/// a table has the last word on the layer lying on it. The detector is built when self-collision is first
/// enabled (enable()); while options.self_collision.enabled is false the stage does nothing.
class SelfCollisionStage : public ConstraintStage {
 public:
  /// The rest shape the detector's rest-distance filter is built from; `topology` must outlive the stage.
  SelfCollisionStage(std::shared_ptr<const RestShape> rest, const MeshTopology& topology);
  const char* name() const override { return "self-collision"; }
  StagePhase phase() const override { return StagePhase::kAfterIterations; }
  std::size_t constraintCount() const override;
  void solve(SolverState& state, const SubstepContext& context) override;

  /// Builds the detector for `thickness` (m) unless it exists.
  void enable(double thickness);
  /// Once per step of dt s, before its substeps: the broad phase (SelfCollision::beginStep()); resets the
  /// contact count. Does nothing while the options disable self-collision.
  void beginStep(const SolverState& state, const SolverOptions& options, double dt, double thickness);
  /// Active contacts of the latest substep.
  int contacts() const { return contacts_; }
  /// Wall-clock time spent in this step's beginStep() and solve() calls so far, s.
  double time() const { return time_; }
  /// Null until enable().
  const SelfCollision* detector() const { return detector_.get(); }

 private:
  std::shared_ptr<const RestShape> rest_;
  const MeshTopology& topology_;
  std::unique_ptr<SelfCollision> detector_;
  int contacts_ = 0;
  double time_ = 0.0;
};

/// Obstacle contact (ObstacleContacts, obstacles.h: obstacles moving along pose targets, positional friction
/// relative to their surfaces, multi-contact pinching), once per substep after the iterations.
class ObstacleContactStage : public ConstraintStage {
 public:
  /// `masses` (kg per vertex) must outlive the stage: the contact forces are m dx / h^2.
  explicit ObstacleContactStage(const std::vector<double>& masses) : masses_(masses) {}
  const char* name() const override { return "obstacle contacts"; }
  StagePhase phase() const override { return StagePhase::kAfterIterations; }
  std::size_t constraintCount() const override { return contacts_.obstacles().size(); }
  /// Moves the obstacles to their poses at the end of this substep.
  void beginSubstep(const SolverState& state, const SubstepContext& context) override;
  void solve(SolverState& state, const SubstepContext& context) override;
  ObstacleContacts& contacts() { return contacts_; }
  const ObstacleContacts& contacts() const { return contacts_; }

 private:
  const std::vector<double>& masses_;
  ObstacleContacts contacts_;
};

}  // namespace sbd_cloth
