// The solver's building blocks: the cloth state every stage works on, and the interface of a constraint
// stage.
//
// ClothSolver (cloth_solver.h) owns one SolverState and an ordered list of ConstraintStage objects. Each
// substep it predicts positions, calls beginSubstep() on every stage, runs the iterated stages in list order
// options.iterations times (a Gauss-Seidel sweep over stages), runs the once-per-substep stages in list
// order, and derives the velocities. A stage owns everything it needs to solve its constraints: its rest
// data, its XPBD multipliers and its colouring (ranges of vertex-disjoint constraints).
//
// The stages, in the order ClothSolver::buildStages() (src/core/cloth_solver.cpp) creates them:
//   1. bending (iterated; zero or more stages, each with its own multipliers, so several may run together):
//      "crossover springs" / "adaptive springs" / "lod springs" (SpringStage, owns the SpringNetwork whose
//      tight springs follow the held vertices), "dihedral" (DihedralStage), "isometric" (IsometricStage),
//      then "bending rigidity" (BendingRigidityStage: the plate's curvature elements, bending_rigidity.h);
//   2. "strain triangles" (iterated; StrainTriangleStage: SBD Green strain in SIMD batches of four
//      vertex-disjoint triangles, or the normalised variants one triangle at a time, colour by colour). Last
//      among the iterated stages, so that the membrane has the last word in every iteration;
//   3. "fold stops" (once per substep after the iterations; FoldStopStage: no triangle leaves the substep
//      folded over all its neighbours, fold_stops.h);
//   4. "self-collision" (once per substep after the iterations; SelfCollisionStage, whose broad phase runs
//      once per step before the substeps);
//   5. "stretch limit" (once per substep after the iterations; StretchLimitStage: no mesh edge leaves it
//      longer than options.stretch_limit (1.2) times its rest length, swept outwards from the held vertices;
//      after self-collision, so that contacts cannot stretch the cloth past it);
//   6. "obstacle contacts" (once per substep after the iterations; ObstacleContactStage: obstacles moving
//      along pose targets, friction relative to their surfaces).
// Adding a stage: derive from ConstraintStage in src/core (private
// header src/core/stages.h or a new one), keep its multipliers and colouring inside it, reset the multipliers
// in beginSubstep() when context.accumulate_lambda, add the impulses of held vertices to state.held_impulse,
// choose its phase(), and push it into stages_ in buildStages() at its place in the order. No other stage
// changes. Stages run one after another and never concurrently with each other, so a stage may parallelise
// inside itself over vertex-disjoint batches.
#pragma once

#include <sbd_cloth/core/solver_options.h>
#include <sbd_cloth/core/types.h>

#include <cstddef>
#include <type_traits>
#include <vector>

namespace sbd_cloth {

/// What the stages read and move: one entry per vertex, SI units, cloth frame.
struct SolverState {
  std::vector<Vec3> positions;
  std::vector<Vec3> previous_positions;  ///< at the start of the current substep
  std::vector<Vec3> velocities;
  std::vector<double> inverse_masses;  ///< 0 for pinned, grasped and isolated vertices
  /// Sum of grad C * dlambda on held vertices (inverse mass 0) over the current step: the solver turns it
  /// into the force the cloth exerts on pins and grasps. A stage adds the impulses of its constraints here.
  std::vector<Vec3> held_impulse;

  std::size_t vertexCount() const { return positions.size(); }
};

/// The solver's worker threads as a stage sees them. forChunks(count, chunk, body) calls
/// body(chunk_index, begin, end) for the chunks [0, chunk), [chunk, 2 chunk), ... of [0, count), possibly at
/// once on several threads, and returns when all are done. The chunk bounds depend only on count and chunk,
/// never on the thread count; bodies of one call must write disjoint data (e.g. the batches of one colour of
/// a vertex-disjoint colouring), so the result does not depend on the thread count either. A reduction keeps
/// one partial result per chunk index and adds them up in chunk order after the call. forEqualParts() is for
/// the loops without a reduction: there the bounds may follow the thread count.
class ParallelChunks {
 public:
  /// A reference to a callable body(chunk_index, begin, end), valid for one forChunks() call (no allocation,
  /// unlike std::function: stepping allocates nothing).
  class ChunkBody {
   public:
    template <typename F, typename = std::enable_if_t<!std::is_same_v<std::decay_t<F>, ChunkBody>>>
    ChunkBody(const F& body)  // NOLINT: implicit, so that a lambda can be passed directly
        : body_(&body), call_([](const void* b, std::size_t chunk, std::size_t begin, std::size_t end) {
            (*static_cast<const F*>(b))(chunk, begin, end);
          }) {}
    void operator()(std::size_t chunk, std::size_t begin, std::size_t end) const {
      call_(body_, chunk, begin, end);
    }

   private:
    const void* body_;
    void (*call_)(const void*, std::size_t, std::size_t, std::size_t);
  };
  virtual ~ParallelChunks() = default;
  virtual int threads() const = 0;
  virtual void forChunks(std::size_t count, std::size_t chunk, const ChunkBody& body) const = 0;
  /// A sweep over colours in order: colour c is the range [colour_begin[c], colour_begin[c + 1]) of a
  /// colouring whose members of one colour write disjoint data (vertex-disjoint batches), and body(c, begin,
  /// end) gets absolute bounds within it, at least `minimum` items each (the last part of a colour may have
  /// fewer). Every part of colour c ends before any of colour c + 1 begins, so the result is that of the
  /// colours one after another, for every thread count. The default runs one forEqualParts() per colour.
  virtual void forColours(const std::size_t* colour_begin, std::size_t colours, std::size_t minimum,
                          const ChunkBody& body) const {
    for (std::size_t c = 0; c < colours; ++c) {
      const std::size_t first = colour_begin[c];
      forEqualParts(
          colour_begin[c + 1] - first, minimum,
          [&](std::size_t, std::size_t begin, std::size_t end) { body(c, first + begin, first + end); });
    }
  }
  /// forChunks() over one equal part per thread (at least `minimum` items each). Only for bodies that write
  /// disjoint data and keep nothing per chunk: their results do not depend on where the chunks begin, so the
  /// bounds may follow the thread count. Fixed chunks of forChunks() that do not divide into the threads
  /// leave one thread with more (five chunks on two threads: three and two) and the other waiting for it.
  void forEqualParts(std::size_t count, std::size_t minimum, const ChunkBody& body) const {
    const auto parts = static_cast<std::size_t>(threads() < 1 ? 1 : threads());
    const std::size_t part = (count + parts - 1) / parts;
    forChunks(count, part < minimum ? minimum : part, body);
  }
};

/// Per-substep constants every stage may need.
struct SubstepContext {
  double h = 0.0;               ///< substep length, s
  double inverse_h2 = 0.0;      ///< 1 / h^2 (XPBD alpha~ = alpha / h^2)
  double damping_over_h = 0.0;  ///< Rayleigh beta / h (options.strain_damping / h; 0 = undamped)
  int substep = 0;              ///< 0-based index of this substep in the step (of options->substeps)
  double fraction = 1.0;        ///< (substep + 1) / substeps: how far through the step this substep ends
  /// True with more than one iteration per substep: the multipliers then accumulate over the substep's
  /// iterations (reset in beginSubstep()); with one iteration every lambda starts at zero and need not be
  /// stored.
  bool accumulate_lambda = false;
  const SolverOptions* options = nullptr;
  const ParallelChunks* parallel = nullptr;  ///< never null inside solve()
};

/// When in the substep a stage runs.
enum class StagePhase {
  kIterated,         ///< inside the iteration loop, once per iteration (bending, rigidity, strain)
  kAfterIterations,  ///< once per substep after the iterations (fold stops, self-collision, obstacle contact)
};

class ConstraintStage {
 public:
  virtual ~ConstraintStage() = default;
  /// Short name for diagnostics ("lod springs", "strain triangles", ...).
  virtual const char* name() const = 0;
  virtual StagePhase phase() const { return StagePhase::kIterated; }
  /// Scalar or element constraints solved per iteration (for counts and reports).
  virtual std::size_t constraintCount() const = 0;

  /// Called at the start of every substep, after the prediction: reset multipliers here.
  virtual void beginSubstep(const SolverState& /*state*/, const SubstepContext& /*context*/) {}
  /// One pass over the stage's constraints. Must be deterministic: the same state gives the same result.
  virtual void solve(SolverState& state, const SubstepContext& context) = 0;

  /// Vertex v became held (inverse mass 0: pinned or grasped) or free again. Stages whose constraints depend
  /// on attachments (the tight k-ring springs) update themselves here.
  virtual void heldChanged(VertexIndex /*v*/, bool /*held*/) {}
  /// The solver's options were replaced between steps (only the live-tunable ones can differ).
  virtual void optionsChanged(const SolverOptions& /*options*/) {}
};

}  // namespace sbd_cloth
