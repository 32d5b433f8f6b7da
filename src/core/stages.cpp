#include "stages.h"

#include <sbd_cloth/core/bending_kernels.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <numeric>

#include "green_strain_batch.h"
#include "simd.h"
#include "spring_batch.h"

namespace sbd_cloth {
namespace {

/// With one iteration per substep every lambda starts at zero (a scratch value), else the stored one.
struct LambdaSource {
  bool accumulate;
  double* stored;
  double scratch[3];
  double* at(std::size_t index, int count) {
    if (accumulate) return stored + index;
    std::fill(scratch, scratch + count, 0.0);
    return scratch;
  }
};

void resetLambda(std::vector<double>* lambda, std::size_t count, const SubstepContext& context) {
  if (context.accumulate_lambda) lambda->assign(count, 0.0);
}

/// The fewest batches a thread gets of a colour (forEqualParts(): the batches of a colour share no vertex, so
/// each thread takes an equal part of every colour and the bounds need not be fixed).
constexpr std::size_t kBatchesPerChunk = 64;
/// The area ratio below which the strain kernel lifts a triangle back (green_strain_batch.h): a quarter, well
/// above the metrics' degenerate tenth; measured on the 100 x 100 corner hang (docs/results.md).
constexpr double kAreaFloor = 0.25;

// `lambda` is null for one iteration per substep: lambda then starts at zero for every constraint.
SBD_CLOTH_CLONES void solveGreenStrainBatches(const GreenStrainBatch* batches, std::size_t count,
                                              const GreenStrainSubstep& substep, bool damped,
                                              BatchLambda* lambda, double* positions, const double* previous,
                                              const double* inverse_masses, double* held_impulse) {
  for (std::size_t b = 0; b < count; ++b) {
    BatchLambda zero_lambda = {};
    BatchLambda& batch_lambda = lambda ? lambda[b] : zero_lambda;
    if (damped) {
      solveGreenStrainBatch<true>(batches[b], substep, positions, previous, inverse_masses, batch_lambda,
                                  held_impulse);
    } else {
      solveGreenStrainBatch<false>(batches[b], substep, positions, previous, inverse_masses, batch_lambda,
                                   held_impulse);
    }
  }
}

SBD_CLOTH_CLONES void solveSpringBatches(const SpringBatch* batches, std::size_t count,
                                         double compliance_scale, const XpbdSubstep& step, bool damped,
                                         SpringBatchLambda* lambda, double* positions, const double* previous,
                                         const double* inverse_masses) {
  for (std::size_t b = 0; b < count; ++b) {
    SpringBatchLambda zero_lambda = {};
    SpringBatchLambda& batch_lambda = lambda ? lambda[b] : zero_lambda;
    if (damped) {
      solveSpringBatch<true>(batches[b], compliance_scale, step, positions, previous, inverse_masses,
                             batch_lambda);
    } else {
      solveSpringBatch<false>(batches[b], compliance_scale, step, positions, previous, inverse_masses,
                              batch_lambda);
    }
  }
}

/// The colour of an item that has none: all kMaxColours are taken at one of its vertices, or it was left out.
constexpr std::uint16_t kNoColour = std::numeric_limits<std::uint16_t>::max();

/// Greedy colouring of items with two or three vertices each: an item takes the lowest of 256 colours that no
/// item before it at one of its vertices has. `vertices_of(i, v)` writes item i's vertices to v and returns
/// their count, or returns 0 to leave the item out. Returns the colour per item, kNoColour for the items left
/// out and those for which all 256 are taken. (16 bits per item: at 250 x 250 there are 1.45 million springs,
/// and every byte of this list is a fresh page to touch at the first substep.)
template <typename VerticesOf>
std::vector<std::uint16_t> greedyColours(std::size_t item_count, std::size_t vertex_count, VerticesOf vertices_of) {
  constexpr int kWords = 4;  // 256 colours
  std::vector<std::uint64_t> used(kWords * vertex_count, 0);
  std::vector<std::uint16_t> colour(item_count, kNoColour);
  VertexIndex v[3];
  for (std::size_t i = 0; i < item_count; ++i) {
    const int k = vertices_of(i, v);
    if (k == 0) continue;
    for (int word = 0; word < kWords; ++word) {
      std::uint64_t taken = 0;
      for (int j = 0; j < k; ++j) taken |= used[kWords * static_cast<std::size_t>(v[j]) + word];
      if (taken == ~std::uint64_t{0}) continue;
      const int bit = __builtin_ctzll(~taken);
      colour[i] = static_cast<std::uint16_t>(64 * word + bit);
      for (int j = 0; j < k; ++j)
        used[kWords * static_cast<std::size_t>(v[j]) + word] |= std::uint64_t{1} << bit;
      break;
    }
  }
  return colour;
}

}  // namespace

// --- springs -----------------------------------------------------------------------------------------------

SpringStage::SpringStage(std::unique_ptr<SpringNetwork> network, const char* name)
    : network_(std::move(network)), name_(name) {}

SpringStage::~SpringStage() = default;

void SpringStage::heldChanged(VertexIndex v, bool held) {
  network_->setHeld(v, held);
  batches_valid_ = false;
}

// The batches hold no compliance (spring_batch.h), so a new one needs no new colouring: at 250 x 250 that was
// half a second of CPU at the substep after every live change of ~bending/spring_compliance.
void SpringStage::optionsChanged(const SolverOptions& options) {
  network_->setCompliance(options.bending.spring_compliance);
}

void SpringStage::buildBatches(const SolverState& state) {
  constexpr int kColours = 256;
  const std::vector<SpringEnds>& springs = network_->springs();
  const double* w = state.inverse_masses.data();
  // Only the springs with both ends free are coloured; the others are left out (kNoColour).
  const std::vector<std::uint16_t> colour =
      greedyColours(springs.size(), state.vertexCount(), [&](std::size_t i, VertexIndex* v) {
        if (!(w[springs[i].a] > 0.0 && w[springs[i].b] > 0.0)) return 0;
        v[0] = springs[i].a;
        v[1] = springs[i].b;
        return 2;
      });
  std::array<std::size_t, kColours> per_colour{};
  for (const std::uint16_t c : colour) {
    if (c != kNoColour) ++per_colour[c];
  }
  int colours = kColours;  // greedy colours are 0 .. colours - 1, none of them empty
  while (colours > 0 && per_colour[colours - 1] == 0) --colours;
  // Exactly as many batches as needed: no growth by doubling (at 250 x 250 that transient was tens of MB of
  // peak memory). The storage of the last build is kept when it is large enough, so that a grasp or a release
  // does not fault in fresh pages.
  colour_begin_.assign(1, 0);
  for (int c = 0; c < colours; ++c)
    colour_begin_.push_back(colour_begin_.back() + (per_colour[c] + kernel::kLanes - 1) / kernel::kLanes);
  const std::size_t batch_count = colour_begin_.back();
  batches_.clear();
  if (batches_.capacity() < batch_count) {
    std::vector<SpringBatch>().swap(batches_);
    batches_.reserve(batch_count);
  }
  batches_.resize(batch_count);
  // Each colour's springs in the network's order, four to a batch. The colours interleave in that order, so
  // each colour collects its next batch's springs and writes the batch when the last of them arrives: no list
  // of the springs ordered by colour (5.8 MB at 250 x 250, at the start-up's peak) is needed. The springs with
  // a held end, and those no colour was left for (a vertex in more than 256 free springs), are solved one at a
  // time, in the network's order.
  struct ColourFill {
    DistanceSpring members[kernel::kLanes];
    int count = 0;
    std::size_t next_batch = 0;
    std::size_t left = 0;  // springs of the colour not yet in a batch
  };
  std::vector<ColourFill> fill(static_cast<std::size_t>(colours));
  for (int c = 0; c < colours; ++c) {
    fill[c].next_batch = colour_begin_[c];
    fill[c].left = per_colour[c];
  }
  held_.clear();
  for (std::size_t i = 0; i < springs.size(); ++i) {
    if (colour[i] == kNoColour) {
      held_.push_back(network_->spring(i));
      continue;
    }
    ColourFill& f = fill[colour[i]];
    f.members[f.count++] = network_->spring(i);
    const auto lanes = static_cast<int>(std::min<std::size_t>(kernel::kLanes, f.left));
    if (f.count < lanes) continue;
    batches_[f.next_batch++] = makeSpringBatch(f.members, lanes);
    f.left -= static_cast<std::size_t>(lanes);
    f.count = 0;
  }
  // The multipliers exist only while substeps iterate (beginSubstep): at one iteration they start at zero in
  // every projection, and 11.6 MB of them at 250 x 250 were first-touched for nothing.
  lambda_.clear();
  held_lambda_.clear();
  batches_valid_ = true;
}

void SpringStage::beginSubstep(const SolverState& state, const SubstepContext& context) {
  if (!batches_valid_) buildBatches(state);
  if (!context.accumulate_lambda) return;
  lambda_.assign(batches_.size(), SpringBatchLambda{});
  held_lambda_.assign(held_.size(), 0.0);
}

// Colour by colour in SIMD batches (spring_batch.h), then the springs with a held end one at a time
// (bending_kernels.h): Mueller et al. 2007 section 3.3 in XPBD form.
void SpringStage::solve(SolverState& state, const SubstepContext& context) {
  const XpbdSubstep step{context.inverse_h2, context.damping_over_h};
  const bool damped = context.damping_over_h > 0.0;
  const double compliance_scale = network_->complianceScale();
  double* x = state.positions[0].data();
  const double* previous = state.previous_positions[0].data();
  const double* w = state.inverse_masses.data();
  context.parallel->forColours(
      colour_begin_.data(), colourCount(), kBatchesPerChunk,
      [&](std::size_t, std::size_t begin, std::size_t end) {
        solveSpringBatches(batches_.data() + begin, end - begin, compliance_scale, step, damped,
                           context.accumulate_lambda ? lambda_.data() + begin : nullptr, x, previous, w);
      });
  LambdaSource lambda{context.accumulate_lambda, held_lambda_.data(), {}};
  for (std::size_t k = 0; k < held_.size(); ++k) {
    const DistanceSpring& spring = held_[k];
    solveDistanceSpring(spring, network_->compliance(spring), step, state.positions.data(),
                        state.previous_positions.data(), w, lambda.at(k, 1), state.held_impulse.data());
  }
}

// --- dihedral and isometric elements -----------------------------------------------------------------------

void DihedralStage::beginSubstep(const SolverState&, const SubstepContext& context) {
  resetLambda(&lambda_, elements_.size(), context);
}

void DihedralStage::solve(SolverState& state, const SubstepContext& context) {
  const XpbdSubstep step{context.inverse_h2, context.damping_over_h};
  LambdaSource lambda{context.accumulate_lambda, lambda_.data(), {}};
  const double compliance = context.options->bending.bending_compliance;
  for (std::size_t i = 0; i < elements_.size(); ++i) {
    solveDihedral(elements_[i], compliance, step, state.positions.data(), state.previous_positions.data(),
                  state.inverse_masses.data(), lambda.at(i, 1), state.held_impulse.data());
  }
}

void IsometricStage::beginSubstep(const SolverState&, const SubstepContext& context) {
  resetLambda(&lambda_, 3 * elements_.size(), context);
}

void IsometricStage::solve(SolverState& state, const SubstepContext& context) {
  const XpbdSubstep step{context.inverse_h2, context.damping_over_h};
  LambdaSource lambda{context.accumulate_lambda, lambda_.data(), {}};
  const double compliance = context.options->bending.bending_compliance;
  for (std::size_t i = 0; i < elements_.size(); ++i) {
    solveIsometric(elements_[i], compliance, step, state.positions.data(), state.previous_positions.data(),
                   state.inverse_masses.data(), lambda.at(3 * i, 3), state.held_impulse.data());
  }
}

// --- bending rigidity ---------------------------------------------------------------------------------------

void BendingRigidityStage::beginSubstep(const SolverState&, const SubstepContext& context) {
  // Iterated substeps project the elements' rows, which the rigidity fits and keeps at the first of them.
  if (context.accumulate_lambda && context.options->bending_rigidity > 0.0) rigidity_->keepElementRows();
  resetLambda(&lambda_, 3 * rigidity_->rows(), context);
}

double BendingRigidityStage::explicitRatio(const SolverState& state, double rigidity, double h) {
  if (h != ratio_h_ || rigidity != ratio_rigidity_) {
    ratio_ = rigidity_->numericalRatio(rigidity, h, state.inverse_masses);
    ratio_h_ = h;
    ratio_rigidity_ = rigidity;
  }
  return ratio_;
}

void BendingRigidityStage::solve(SolverState& state, const SubstepContext& context) {
  const double rigidity = context.options->bending_rigidity;
  if (!(rigidity > 0.0)) return;
  // Beyond the explicit step's exact range, the implicit step where asked for (options.implicit_rigidity).
  if (!context.accumulate_lambda && context.options->implicit_rigidity &&
      explicitRatio(state, rigidity, context.h) > 1.0) {
    implicit_iterations_ +=
        rigidity_->solveImplicit(rigidity, context.h, state.positions.data(), state.inverse_masses.data(),
                                 state.held_impulse.data(), &warm_start_, context.parallel);
    return;
  }
  warm_start_.clear();  // the explicit step moved the cloth: the last implicit move is no guess for the next
  rigidity_->solve(rigidity, context.h, state.positions.data(), state.previous_positions.data(),
                   state.inverse_masses.data(),
                   context.accumulate_lambda ? lambda_.data() : nullptr, state.held_impulse.data(),
                   context.parallel);
}

void FoldStopStage::solve(SolverState& state, const SubstepContext& context) {
  // With self-collision on, the folds away from held vertices are left to it: the stops reopened the folds of
  // a cloth lying on itself and pushed vertices through the layer below. The rims of pin and grasp patches keep
  // their stops: there the cloth hanging from the patch flips its rim triangles under it (docs/algorithm.md,
  // "Fold stops").
  stops_.solve(state.positions.data(), state.inverse_masses.data(), state.held_impulse.data(),
               context.options->self_collision.enabled ? FoldStops::Scope::kBesideHeldVertices
                                                       : FoldStops::Scope::kEverywhere,
               context.parallel);
}

// --- stretch limit -----------------------------------------------------------------------------------------

StretchLimitStage::StretchLimitStage(const MeshTopology& topology, const std::vector<Vec3>& rest_positions)
    : topology_(topology) {
  edges_.reserve(topology.edges().size());
  for (const Edge& edge : topology.edges()) {
    const double rest = (rest_positions[edge.a] - rest_positions[edge.b]).norm();
    if (rest > 0.0) edges_.push_back({edge.a, edge.b, rest});
  }
}

void StretchLimitStage::heldChanged(VertexIndex, bool) { order_valid_ = false; }

// Breadth-first levels from the held vertices. The order (level, then index) depends on the mesh and the
// held set only, so the solve is deterministic.
void StretchLimitStage::orderFromHeldVertices(const std::vector<double>& inverse_masses) {
  constexpr int kUnreached = std::numeric_limits<int>::max();
  const std::size_t vertex_count = topology_.vertexCount();
  std::vector<int> level(vertex_count, kUnreached);
  root_.resize(vertex_count);
  order_.clear();
  for (std::size_t v = 0; v < vertex_count; ++v) {
    if (inverse_masses[v] == 0.0 && topology_.degree(static_cast<VertexIndex>(v)) > 0) {
      level[v] = 0;
      root_[v] = static_cast<VertexIndex>(v);
      order_.push_back(static_cast<VertexIndex>(v));
    }
  }
  for (std::size_t head = 0; head < order_.size(); ++head) {
    const VertexIndex v = order_[head];
    const auto [begin, end] = topology_.neighbours(v);
    for (const VertexIndex* u = begin; u != end; ++u) {
      if (level[*u] != kUnreached) continue;
      level[*u] = level[v] + 1;
      root_[*u] = root_[v];
      order_.push_back(*u);
    }
  }
  // A breadth-first queue is level by level already; within a level, by index.
  for (std::size_t first = 0; first < order_.size();) {
    std::size_t last = first;
    while (last < order_.size() && level[order_[last]] == level[order_[first]]) ++last;
    std::sort(order_.begin() + static_cast<std::ptrdiff_t>(first),
              order_.begin() + static_cast<std::ptrdiff_t>(last));
    first = last;
  }
  std::vector<std::size_t> rank(vertex_count, std::numeric_limits<std::size_t>::max());
  for (std::size_t i = 0; i < order_.size(); ++i) rank[order_[i]] = i;
  // Each edge anchors its later end at its earlier one.
  std::vector<std::size_t> count(order_.size() + 1, 0);
  free_edges_.clear();
  for (const LimitedEdge& edge : edges_) {
    const std::size_t ra = rank[edge.a], rb = rank[edge.b];
    if (ra == std::numeric_limits<std::size_t>::max()) {
      free_edges_.push_back(edge);
    } else {
      ++count[std::max(ra, rb) + 1];
    }
  }
  anchor_begin_.assign(order_.size() + 1, 0);
  for (std::size_t i = 0; i < order_.size(); ++i) anchor_begin_[i + 1] = anchor_begin_[i] + count[i + 1];
  anchors_.resize(anchor_begin_.back());
  std::vector<std::size_t> next(anchor_begin_.begin(), anchor_begin_.end() - 1);
  for (const LimitedEdge& edge : edges_) {
    const std::size_t ra = rank[edge.a], rb = rank[edge.b];
    if (ra == std::numeric_limits<std::size_t>::max()) continue;
    LimitedEdge anchored = edge;
    if (ra > rb) std::swap(anchored.a, anchored.b);
    anchors_[next[std::max(ra, rb)]++] = anchored;
  }
  order_valid_ = true;
}

// PBD's distance constraint made one-sided (Mueller et al. 2007, section 3.3; Provot 1995's strain limit as
// a projection), swept once per substep outwards from the held vertices. Each vertex, in order of its graph
// distance from the holds, is projected onto the balls of radius limit x rest around its anchors (its
// neighbours earlier in that order), which have their final positions already: the unilateral projection of
// long range attachments (Kim, Chentanez and Mueller 2012) and follow-the-leader (Mueller et al. 2012), so
// that what an edge near the holds gives back is not pulled long again by the edges beyond it. A
// mass-weighted Gauss-Seidel pass over the edges instead leaves a 100 x 100 corner hang's whip at 1.24 times
// the rest length (docs/results.md, "Stretch limit"). Cycling over a vertex's anchors a few times reaches a
// point within all their balls (alternating projections onto convex sets). An anchor that is held takes the
// springs' kernel, whose held end's share goes into its impulse; a move towards a free anchor hands the
// momentum it takes out of the cloth to the impulse of the vertex's root (its nearest hold), as if the
// anchors between were rigid, so that the pin and grasp forces include the limit's pull (a cloth hanging at
// the limit still has its weight on its pins). Parts that no hold reaches are mass-weighted. Where holds pull
// the cloth apart (a vertex cannot reach all its anchors), the sweep would leave the whole extension to the
// seam between them: the substep is restored and gets the mass-weighted pass instead, which spreads it. A
// substep with no edge beyond the limit (at rest, all of them) costs one squared length per edge.
void StretchLimitStage::solve(SolverState& state, const SubstepContext& context) {
  const double limit = context.options->stretch_limit;
  if (limit == 0.0) return;  // off
  limit_ = limit;
  // With threads, every edge is tested on them first and the sweep visits only the vertices that can move; on
  // one thread that first test cost more than it saves (the test below stops at the first edge beyond, and
  // the sweep tests each vertex's anchors itself): 1 % of the 100 x 100 corner step. Both give the same bits.
  const bool tested_on_threads = context.parallel->threads() > 1;
  if (tested_on_threads) {
    if (!order_valid_) orderFromHeldVertices(state.inverse_masses);
    if (!findEdgesBeyond(state, *context.parallel)) return;  // at rest: every substep
  } else {
    const Vec3* x = state.positions.data();
    const auto beyond = [this, x](const LimitedEdge& edge) { return beyondLimit(edge, x); };
    if (std::none_of(edges_.begin(), edges_.end(), beyond)) return;  // at rest: every substep
    if (!order_valid_) orderFromHeldVertices(state.inverse_masses);
  }
  undo_.clear();
  if (sweepFromHolds(state, tested_on_threads)) {
    projectMassWeighted(free_edges_, state);
  } else {
    // Back to the state before the sweep: each overwritten value, newest first.
    for (auto entry = undo_.rbegin(); entry != undo_.rend(); ++entry) *entry->first = entry->second;
    projectMassWeighted(edges_, state);
  }
}

// The edges' test against the limit, on the solver's threads: the anchors of each reached vertex into
// anchor_beyond_ (per index of order_), the free edges into one flag. Both only read the positions, so the
// result is the same for every thread count. On one thread after the solve's other stages, this test of every
// edge (and the sweep's test of every vertex's anchors, which it now replaces) was 3-4 % of the 100 x 100
// corner step, which the second thread spent waiting.
bool StretchLimitStage::findEdgesBeyond(const SolverState& state, const ParallelChunks& parallel) {
  constexpr std::size_t kVerticesPerPart = 2048;
  const Vec3* x = state.positions.data();
  const std::size_t reached = order_.size();
  // Zeroed here and set only where an edge is beyond, which is rare: a char store in every iteration may
  // alias anything, and made the loop reload its arrays' addresses after each.
  anchor_beyond_.assign(reached, 0);
  char* const anchor_beyond = anchor_beyond_.data();
  const std::size_t* const anchor_begin = anchor_begin_.data();
  const LimitedEdge* const anchors = anchors_.data();
  const LimitedEdge* const free_edges = free_edges_.data();
  const double limit = limit_;  // a local: the loops below then keep it in a register
  auto beyond = [x, limit](const LimitedEdge& edge) { return beyondLimit(edge, x, limit); };
  std::atomic<bool> any{false};
  const std::size_t phases[3] = {0, reached, reached + free_edges_.size()};
  // Two "colours" of one sweep, the reached vertices and the free edges, each part writing its own flags.
  parallel.forColours(phases, 2, kVerticesPerPart,
                      [&](std::size_t phase, std::size_t begin, std::size_t end) {
                        bool found = false;
                        if (phase == 0) {
                          for (std::size_t i = begin; i < end; ++i) {
                            bool vertex_beyond = false;
                            for (std::size_t k = anchor_begin[i]; k < anchor_begin[i + 1]; ++k)
                              vertex_beyond |= beyond(anchors[k]);
                            if (vertex_beyond) {
                              anchor_beyond[i] = 1;
                              found = true;
                            }
                          }
                        } else {
                          for (std::size_t k = begin - reached; k < end - reached && !found; ++k)
                            found = beyond(free_edges[k]);
                        }
                        if (found) any.store(true, std::memory_order_relaxed);
                      });
  return any.load(std::memory_order_relaxed);
}

bool StretchLimitStage::sweepFromHolds(SolverState& state, bool edges_tested) {
  constexpr int kAnchorCycles = 4;
  // A vertex left this much beyond an anchor after its cycles is pulled apart by two holds.
  constexpr double kConflictSquared = 1.01 * 1.01;
  Vec3* x = state.positions.data();
  const double* w = state.inverse_masses.data();
  const XpbdSubstep hard{0.0, 0.0};  // compliance 0 and no damping: alpha~ and gamma vanish
  // A vertex moves only at its own turn, so its edges to its anchors change only if it or an anchor has
  // moved: with `edges_tested` (findEdgesBeyond()), a vertex none of whose anchors moved in this sweep and
  // none of whose edges to them was beyond the limit before it would test them all and move nothing, and is
  // passed over.
  if (edges_tested && (moved_in_sweep_.size() != state.vertexCount() || ++sweep_ == 0)) {
    moved_in_sweep_.assign(state.vertexCount(), 0);
    sweep_ = 1;
  }
  for (std::size_t i = 0; i < order_.size(); ++i) {
    const VertexIndex v = order_[i];
    if (w[v] == 0.0) continue;
    const LimitedEdge* begin = anchors_.data() + anchor_begin_[i];
    const LimitedEdge* end = anchors_.data() + anchor_begin_[i + 1];
    if (edges_tested && !anchor_beyond_[i] && std::none_of(begin, end, [this](const LimitedEdge& edge) {
          return moved_in_sweep_[edge.a] == sweep_;
        }))
      continue;
    bool moved = false;
    for (int cycle = 0; cycle < kAnchorCycles; ++cycle) {
      moved = false;
      for (const LimitedEdge* edge = begin; edge != end; ++edge) {
        const VertexIndex anchor = edge->a;
        const Vec3 d = x[v] - x[anchor];
        const double length_squared = d.squaredNorm();
        const double max_length = maxLength(*edge);
        if (!(length_squared > max_length * max_length)) continue;
        moved = true;
        if (edges_tested) moved_in_sweep_[v] = sweep_;
        undo_.emplace_back(&x[v], x[v]);
        Vec3& impulse = state.held_impulse[w[anchor] == 0.0 ? anchor : root_[v]];
        undo_.emplace_back(&impulse, impulse);
        if (w[anchor] == 0.0) {
          double lambda = 0.0;
          solveDistanceSpring(limitSpring(*edge), 0.0, hard, x, state.previous_positions.data(), w, &lambda,
                              state.held_impulse.data());
        } else {
          const Vec3 before = x[v];
          x[v] = x[anchor] + (max_length / std::sqrt(length_squared)) * d;
          impulse -= (x[v] - before) / w[v];
        }
      }
      if (!moved) break;
    }
    if (!moved) continue;
    for (const LimitedEdge* edge = begin; edge != end; ++edge) {
      const double max_length = maxLength(*edge);
      if ((x[v] - x[edge->a]).squaredNorm() > kConflictSquared * (max_length * max_length)) return false;
    }
  }
  return true;
}

void StretchLimitStage::projectMassWeighted(const std::vector<LimitedEdge>& edges, SolverState& state) {
  Vec3* x = state.positions.data();
  const XpbdSubstep hard{0.0, 0.0};
  for (const LimitedEdge& edge : edges) {
    if (!beyondLimit(edge, x)) continue;
    double lambda = 0.0;
    solveDistanceSpring(limitSpring(edge), 0.0, hard, x, state.previous_positions.data(),
                        state.inverse_masses.data(), &lambda, state.held_impulse.data());
  }
}

// --- strain triangles --------------------------------------------------------------------------------------

StrainTriangleStage::StrainTriangleStage(const std::vector<StrainTriangleRest>& triangles,
                                         std::size_t vertex_count)
    : triangles_(triangles) {
  buildSolveOrder(vertex_count);
}

StrainTriangleStage::~StrainTriangleStage() = default;

// Greedy colouring: triangles of one colour share no vertex, so they can be solved in any order or at once.
// The sweep goes colour by colour (a multi-colour Gauss-Seidel), four triangles of a colour per batch.
void StrainTriangleStage::buildSolveOrder(std::size_t vertex_count) {
  constexpr int kMaxColors = 64;
  std::vector<std::uint64_t> used_colors(vertex_count, 0);
  std::vector<int> color(triangles_.size());
  for (std::size_t t = 0; t < triangles_.size(); ++t) {
    const Triangle& tri = triangles_[t].vertices;
    const std::uint64_t taken = used_colors[tri[0]] | used_colors[tri[1]] | used_colors[tri[2]];
    // A vertex in more than 63 triangles would exhaust the colours; such a triangle goes to the last colour,
    // whose batches are then filled with vertex-disjoint triangles only (checked below).
    color[t] = taken == ~std::uint64_t{0} ? kMaxColors - 1 : __builtin_ctzll(~taken);
    for (VertexIndex v : tri) used_colors[v] |= std::uint64_t{1} << color[t];
  }
  solve_order_.resize(triangles_.size());
  std::iota(solve_order_.begin(), solve_order_.end(), 0);
  std::stable_sort(solve_order_.begin(), solve_order_.end(),
                   [&color](int a, int b) { return color[a] < color[b]; });

  batches_.clear();
  colour_begin_.clear();
  // Full batches plus one partial batch per colour: a vector grown by doubling instead held both copies at
  // once (7.3 MB of the start-up's peak at 250 x 250). Only vertex-disjointness breaks inside the last colour
  // go beyond this.
  batches_.reserve((triangles_.size() + kernel::kLanes - 1) / kernel::kLanes + kMaxColors);
  for (std::size_t first = 0; first < solve_order_.size();) {
    if (first == 0 || color[solve_order_[first]] != color[solve_order_[first - 1]])
      colour_begin_.push_back(batches_.size());
    const StrainTriangleRest* members[kernel::kLanes];
    int count = 0;
    std::size_t next = first;
    while (next < solve_order_.size() && count < kernel::kLanes &&
           color[solve_order_[next]] == color[solve_order_[first]]) {
      const int t = solve_order_[next];
      bool disjoint = true;
      for (int m = 0; m < count; ++m) {
        for (VertexIndex a : members[m]->vertices) {
          for (VertexIndex b : triangles_[t].vertices) disjoint &= a != b;
        }
      }
      if (!disjoint) break;
      members[count++] = &triangles_[t];
      ++next;
    }
    batches_.push_back(makeGreenStrainBatch(members, count));
    first = next;
  }
  colour_begin_.push_back(batches_.size());
}

void StrainTriangleStage::beginSubstep(const SolverState&, const SubstepContext& context) {
  // The multipliers only while substeps iterate, as for the springs.
  if (!context.accumulate_lambda) return;
  lambda_.assign(3 * triangles_.size(), 0.0);
  batch_lambda_.assign(batches_.size(), BatchLambda{});
}

// XPBD (Macklin, Mueller, Chentanez 2016) on the SBD constraints: alpha is the option's compliance divided by
// the triangle's rest area (the constraint energy is A/2 C^2 / alpha), so stiffness does not depend on the
// resolution; alpha~ = alpha / h^2 and gamma = alpha beta / h (Rayleigh damping, eq. 26).
void StrainTriangleStage::solve(SolverState& state, const SubstepContext& context) {
  const SolverOptions& options = *context.options;
  const double inverse_h2 = context.inverse_h2;
  const double damping_per_compliance = context.damping_over_h;
  if (!options.normalize_stretch && !options.normalize_shear) {
    // The area floor only without self-collision: inside a knot (a grasp teleported by metres) the floor
    // reopened squashed triangles across the other layer and the untangling then left 3 intersecting pairs
    // (docs/algorithm.md, "Area floor").
    const GreenStrainSubstep substep{
        options.stretch_compliance * inverse_h2, options.shear_compliance * inverse_h2,
        options.stretch_compliance * damping_per_compliance,
        options.shear_compliance * damping_per_compliance, options.self_collision.enabled ? 0.0 : kAreaFloor};
    // Colour by colour; the batches of a colour share no vertex (held ones included), so they run in
    // parallel chunks and write disjoint positions and held impulses.
    const bool damped = options.strain_damping > 0.0;
    context.parallel->forColours(colour_begin_.data(), colourCount(), kBatchesPerChunk,
                                 [&](std::size_t, std::size_t begin, std::size_t end) {
                                   solveGreenStrainBatches(
                                       batches_.data() + begin, end - begin, substep, damped,
                                       context.accumulate_lambda ? batch_lambda_.data() + begin : nullptr,
                                       state.positions[0].data(), state.previous_positions[0].data(),
                                       state.inverse_masses.data(), state.held_impulse[0].data());
                                 });
    return;
  }
  // Normalised variants: the reference kernel, one triangle at a time, in the same colour order.
  const double compliance[3] = {options.stretch_compliance, options.stretch_compliance,
                                options.shear_compliance};
  const bool normalized[3] = {options.normalize_stretch, options.normalize_stretch, options.normalize_shear};
  for (const int t : solve_order_) {
    const StrainTriangleRest& tri = triangles_[t];
    const VertexIndex i0 = tri.vertices[0], i1 = tri.vertices[1], i2 = tri.vertices[2];
    Vec3* x[3] = {&state.positions[i0], &state.positions[i1], &state.positions[i2]};
    const Vec3* previous[3] = {&state.previous_positions[i0], &state.previous_positions[i1],
                               &state.previous_positions[i2]};
    const double w[3] = {state.inverse_masses[i0], state.inverse_masses[i1], state.inverse_masses[i2]};
    XpbdCoefficients xpbd;
    for (int c = 0; c < 3; ++c) {
      const double alpha = compliance[c] * tri.inverse_rest_area;
      xpbd.alpha_tilde[c] = alpha * inverse_h2;
      xpbd.gamma[c] = alpha * damping_per_compliance;
    }
    Vec3 impulse[3] = {Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
    double zero_lambda[3] = {0.0, 0.0, 0.0};  // one iteration: lambda starts at zero, lambda_ is not reset
    double* lambda = context.accumulate_lambda ? &lambda_[3 * t] : zero_lambda;
    solveStrainTriangle(x, previous, w, tri.inverse_q, normalized, xpbd, lambda, impulse);
    for (int k = 0; k < 3; ++k) {
      if (w[k] == 0.0) state.held_impulse[tri.vertices[k]] += impulse[k];
    }
  }
}

// --- obstacle contacts -------------------------------------------------------------------------------------

SelfCollisionStage::SelfCollisionStage(std::shared_ptr<const RestShape> rest, const MeshTopology& topology)
    : rest_(std::move(rest)), topology_(topology) {}

std::size_t SelfCollisionStage::constraintCount() const {
  return detector_ ? detector_->vertexTriangleCandidates() + detector_->edgeEdgeCandidates() : 0;
}

void SelfCollisionStage::enable(double thickness) {
  if (!detector_)
    detector_ = std::make_unique<SelfCollision>(rest_->triangles, topology_, rest_->positions, thickness);
}

void SelfCollisionStage::beginStep(const SolverState& state, const SolverOptions& options, double dt,
                                   double thickness) {
  contacts_ = 0;
  time_ = 0.0;
  if (!options.self_collision.enabled || !detector_) return;
  const auto start = std::chrono::steady_clock::now();
  detector_->beginStep(state.positions, state.velocities, state.inverse_masses, options.gravity, dt,
                       thickness, options.substeps);
  time_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void SelfCollisionStage::solve(SolverState& state, const SubstepContext& context) {
  if (!context.options->self_collision.enabled || !detector_) return;
  const auto start = std::chrono::steady_clock::now();
  contacts_ = detector_->solve(&state.positions, state.previous_positions, state.inverse_masses,
                               context.options->self_collision.friction, context.h, context.substep,
                               context.options->substeps);
  time_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void ObstacleContactStage::beginSubstep(const SolverState& /*state*/, const SubstepContext& context) {
  if (!contacts_.empty()) contacts_.beginSubstep(context.fraction);
}

void ObstacleContactStage::solve(SolverState& state, const SubstepContext& context) {
  if (contacts_.empty()) return;
  // One thread: a vertex touching several obstacles is resolved against all of them together.
  contacts_.resolve(context.options->collision_thickness, masses_, state.inverse_masses,
                    state.previous_positions, &state.positions);
}

}  // namespace sbd_cloth
