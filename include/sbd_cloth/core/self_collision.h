// Self-collision of the cloth: vertex-triangle and edge-edge proximity contacts with a thickness, a
// rest-distance filter, a broad phase built from swept bounds once per step, and positional Coulomb friction.
//
// The stage only sees flat arrays (positions, positions at the start of the substep, velocities, inverse
// masses) and the rest mesh it was built from, so it does not depend on the solver's layout.
#pragma once

#include <sbd_cloth/core/topology.h>
#include <sbd_cloth/core/types.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace sbd_cloth {

// --- kernels (Bridson, Fedkiw, Anderson 2002, "Robust treatment of collisions, contact and friction for cloth
// animation", section 6 proximity; solved as position-level constraints, Macklin et al. 2014) ---------------

/// Closest point on triangle (a, b, c) to p (Ericson, "Real-Time Collision Detection", 5.1.5); its
/// barycentric weights go to `weights` (sum 1, each >= 0).
Vec3 closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Vec3* weights);

/// Closest points p1 + s (p2 - p1), q1 + u (q2 - q1) of two segments (Ericson 5.1.9); s, u in [0, 1].
/// Returns the squared distance.
double closestPointsOfSegments(const Vec3& p1, const Vec3& p2, const Vec3& q1, const Vec3& q2, double* s,
                               double* u);

/// Keeps vertex p at least `thickness` from triangle (a, b, c) on the side it was on at the start of the
/// substep (p0, a0, b0, c0 in `previous`), so a vertex that crossed the triangle within one substep is put
/// back instead of being pushed further through. Acts only where p projects into the triangle (near its
/// edges, the edge-edge contacts take over). Then removes the tangential relative motion of the substep
/// within the static cone |dx_t| <= mu * correction, or shortens it by mu * correction (Coulomb, as in
/// resolveContact()). Corrections are split by inverse mass w (0 = held). Returns true when in contact.
/// x: {p, a, b, c}; previous, w in the same order.
bool solveVertexTriangleContact(Vec3* const x[4], const Vec3* const previous[4], const double w[4],
                                double thickness, double friction);

/// The same for two edges (p1, p2) and (q1, q2): their closest points are kept `thickness` apart on the side
/// they were on at the start of the substep. Nearly parallel edges are left to the vertex-triangle contacts
/// (their closest points are not unique). x: {p1, p2, q1, q2}.
bool solveEdgeEdgeContact(Vec3* const x[4], const Vec3* const previous[4], const double w[4],
                          double thickness, double friction);

// --- the stage --------------------------------------------------------------------------------------------

/// The default thickness: half the mean rest edge length (see docs/algorithm.md, "Self-collision").
double defaultSelfCollisionThickness(double mean_rest_edge_length);

class SelfCollision {
 public:
  /// Builds the rest-distance filter for `thickness` (m, > 0).
  SelfCollision(const std::vector<Triangle>& triangles, const MeshTopology& topology,
                const std::vector<Vec3>& rest_positions, double thickness);

  /// Once per step of length dt (`substeps` substeps), before its substeps: finds every vertex-triangle and
  /// edge-edge pair that may come within the thickness within the horizon (the step, or fewer substeps when
  /// the cloth's parts move fast against each other: horizonLength()), predicting each vertex's path from its
  /// velocity (and gravity, for free vertices: inverse mass > 0). A changed thickness (m, > 0) rebuilds the
  /// rest filter.
  void beginStep(const std::vector<Vec3>& positions, const std::vector<Vec3>& velocities,
                 const std::vector<double>& inverse_masses, const Vec3& gravity, double dt, double thickness,
                 int substeps);

  /// At the end of substep `substep` (0-based, of `substeps` of length h), after the constraint solve:
  /// resolves the candidate contacts (vertex-triangle, then edge-edge) against the positions at the
  /// substep's start (`previous`). If the horizon ends within this substep, or a vertex has left its
  /// predicted path by more than its slack, the candidates are found again first, from the substep's start,
  /// so none is missed. Returns the number of active contacts.
  int solve(std::vector<Vec3>* positions, const std::vector<Vec3>& previous,
            const std::vector<double>& inverse_masses, double friction, double h, int substep, int substeps);

  /// Candidate pairs of the current broad phase (vertex-triangle, edge-edge).
  std::size_t vertexTriangleCandidates() const { return vertex_triangle_.size(); }
  std::size_t edgeEdgeCandidates() const { return edge_edge_.size(); }
  /// Broad-phase builds since construction.
  int broadPhaseBuilds() const { return builds_; }
  /// Mesh edges found piercing a candidate triangle at the latest beginStep() (the cloth got through itself;
  /// counted once from each end that is a candidate of the triangle). The contacts among their vertices and
  /// their triangles' are not resolved in that step, so that the cloth's own forces can pull it back
  /// (findTangles()).
  int piercingEdges() const { return piercing_edges_; }
  /// True when the latest step ran out of its work bound (kPairTestsPerVertexSecond, kCandidatesPerVertex).
  bool budgetRanOut() const { return exhausted_; }
  /// Consecutive steps up to the latest that ran out of their work bound.
  int stepsOverBudget() const { return steps_over_budget_; }
  /// True while the cloth is a wad: kWadSteps consecutive steps ran out of the full work bound, and its steps
  /// get kWadBudgetFraction of it (a probe every kWadProbeInterval gets kWadProbeFraction), until it comes
  /// apart.
  bool inWad() const { return in_wad_; }
  /// The latest step's work bound as a fraction of the full one: kWadBudgetFraction in a wad
  /// (kWadProbeFraction in its probes), 1 otherwise.
  double budgetFraction() const { return !in_wad_ ? 1.0 : probing_ ? kWadProbeFraction : kWadBudgetFraction; }
  double thickness() const { return thickness_; }

 private:
  /// Where a vertex, or a set of them, can be within the current horizon: the box of positions at the query
  /// time (inflated by the slack and half the thickness) and the boxes of each path's two displacement terms
  /// to the horizon's end, u T and a T^2 / 2. Two such sets stay apart when their position boxes are apart by
  /// more than the most their displacements can close the gap: the test is on relative motion, so a cloth
  /// that falls or swings as a whole overlaps only where it is near itself, however fast it moves.
  ///
  /// Each bound is four doubles: x, y, z and a fourth lane that stays 0 in every box and so never separates
  /// two of them, so that add() and apart() are four-wide vector operations (self_collision.cpp). apart() was
  /// a quarter of the self-collision's time as Eigen 3-vectors, which are not vectorised.
  struct alignas(32) MotionBox {
    double lo[4], hi[4], linear_lo[4], linear_hi[4], quadratic_lo[4], quadratic_hi[4];
    /// The box of nothing: apart from every box.
    static MotionBox empty();
    /// Positions in [lo, hi] moving by linear s + quadratic s^2, s in [0, 1].
    static MotionBox of(const Vec3& lo, const Vec3& hi, const Vec3& linear, const Vec3& quadratic);
    void add(const MotionBox& other);
    /// Along each axis the gap between a point p of one set and q of the other changes over the horizon by
    /// (u_p - u_q) T s + (a_p - a_q) T^2 s^2 / 2 with s = tau / T in [0, 1]: it closes by at most the negative
    /// parts of the two terms' differences, each bounded by the boxes (a Minkowski difference of the relative
    /// motion, not of each set's own sweep, which is what lets a falling cloth cull as well as a resting one).
    bool apart(const MotionBox& other) const;
  };
  /// A node of the bounding-volume hierarchy over the triangles, built once on the rest shape (median splits
  /// of the rest centroids) and refitted at every build: its box over the predicted paths and its cone of
  /// triangle normals. Preorder: a node's children come after it, so a reverse sweep refits bottom-up.
  struct Node {
    int left = -1, right = -1;        // children; -1: a leaf
    int triangle_begin = 0, triangle_end = 0;  // range of ordered_triangles_
    int vertex_begin = 0, vertex_end = 0;      // leaves: range of owned_vertices_
    int edge_begin = 0, edge_end = 0;          // leaves: range of owned_edges_
    bool connected = false;            // its triangles form one edge-connected sheet
    bool dirty = false;                // a local re-find: holds a vertex that left its path
    MotionBox motion = MotionBox::empty();     // of its vertices' predicted paths (m)
    Vec3 axis = Vec3::UnitZ();         // normal cone: axis and half-angle (rad); pi = unbounded
    double angle = 0.0;
  };

  void buildRestFilter();
  /// At each step's start: whether the cloth is a wad (kWadSteps) and the step a probe, from the step before.
  void updateWad(double dt);
  /// A wad's probe that ran out: keeps kWadBudgetFraction of the candidates' cap.
  void keepWadShare();
  void buildHierarchy();
  void updateTilts();
  int buildNode(int begin, int end, const std::vector<Vec3>& centroids);
  /// Predicts the paths of `vertices` (all when empty) from `positions` at `start_time` along `velocities`
  /// and the step's accelerations to the horizon's end, refits the hierarchy and finds their candidates.
  void findCandidates(const std::vector<Vec3>& positions, const std::vector<Vec3>& velocities,
                      double start_time, const std::vector<int>& vertices);
  /// Every vertex's motion box at query_time_ and every node, bottom-up; the cones of every node, or with
  /// `every_cone` false only of the nodes marked dirty (a local re-find that moved the query time).
  void refit(bool every_cone);
  /// Whether the whole (connected) cloth is one patch within kFlatConeAngle from `now` (the build's start) to
  /// the horizon's end (end_positions_): then it has no candidates, and the build need not refit.
  bool wholeClothFlat(const std::vector<Vec3>& now);
  /// Triangle k of the hierarchy order stretched past kTornStretch at `now`.
  bool triangleTorn(int k, const std::vector<Vec3>& now) const;
  /// Triangle k's unit normals at `now` and at the horizon's end (end_positions_); false if either is
  /// degenerate.
  bool triangleUnitNormals(int k, const std::vector<Vec3>& now, Vec3* at_now, Vec3* at_end) const;
  /// After `vertices` got new paths at `now` (s): the nodes that hold them are marked dirty and refitted,
  /// with their cones from the positions at `now`; either every vertex's motion box is moved to `now` or only
  /// theirs are updated at the kept query time (see self_collision.cpp).
  void refitLeft(const std::vector<int>& vertices, double now);
  void updateVertexMotion(int v);
  void refitNode(int index, const std::vector<Vec3>& now, bool cone);
  /// The leaf's triangle and owned-edge motion boxes at the latest refit (computed on first use).
  void leafBoxes(int leaf);
  void computeLeafBoxes(int leaf);
  void selfPairs(int node);
  void nodePairs(int a, int b);
  void leafPairs(int a, int b);
  bool flatTogether(int a, int b) const;
  bool conesWithin(const Vec3& axis_a, double angle_a, const Vec3& axis_b, double angle_b) const;
  void emitVertexTriangle(int v, int t, const MotionBox& triangle_motion);
  void emitEdgeEdge(int e, int f, const MotionBox& first, const MotionBox& second);
  /// Counts one pair test against the step's budget; false once it has run out.
  bool spendPairTest() {
    if (exhausted_) return false;
    const double n = static_cast<double>(rest_positions_.size());
    const double fraction = budgetFraction();
    if (static_cast<double>(++pair_tests_) > fraction * kPairTestsPerVertexSecond * last_step_ * n ||
        static_cast<double>(vertex_triangle_.size() + edge_edge_.size()) >
            fraction * static_cast<double>(kCandidatesPerVertex) * n) {
      exhausted_ = true;
    }
    return !exhausted_;
  }
  /// The largest displacement of vertex p relative to vertex q on their predicted paths between the test time
  /// (test_time_) and the horizon's end: |dv (t - from) + da (t^2 - from^2) / 2| bounded for every t up to
  /// `to`.
  double relativeReach(int p, int q) const {
    const double from = test_time_ - origin_time_, to = horizon_end_ - origin_time_;
    const Vec3 dv = velocity_[p] - velocity_[q], da = acceleration_[p] - acceleration_[q];
    return (dv + da * from).norm() * (to - from) + 0.5 * da.norm() * (to - from) * (to - from);
  }
  /// How long after the test time (test_time_) the predicted relative displacement of vertices p and q can
  /// first reach `gap` (m, > 0): the smallest tau with |dv + da from| tau + |da| tau^2 / 2 = gap, the bound
  /// relativeReach() takes at the horizon's end; infinity when they do not move against each other.
  double reachTime(int p, int q, double gap) const {
    const double from = test_time_ - origin_time_;
    const Vec3 da = acceleration_[p] - acceleration_[q];
    const double linear = (velocity_[p] - velocity_[q] + da * from).norm(), quadratic = 0.5 * da.norm();
    if (quadratic > 0.0) return 2.0 * gap / (linear + std::sqrt(linear * linear + 4.0 * quadratic * gap));
    return linear > 0.0 ? gap / linear : std::numeric_limits<double>::infinity();
  }
  /// When a candidate whose primitives are `distance` apart at the query time can first come within the
  /// thickness: the query time plus the earliest reachTime() of its vertex pairs, or -infinity when it is
  /// within reach already.
  double wakeTime(double distance, double slacks, const VertexIndex* first, int first_count,
                  const VertexIndex* second, int second_count) const {
    const double gap = distance - thickness_ - slacks;
    if (!(gap > 0.0)) return -std::numeric_limits<double>::infinity();
    double earliest = std::numeric_limits<double>::infinity();
    for (int i = 0; i < first_count; ++i)
      for (int j = 0; j < second_count; ++j)
        earliest = std::min(earliest, reachTime(first[i], second[j], gap));
    return test_time_ + earliest;
  }
  /// Where vertex v is on its path at the test time.
  Vec3 testPosition(int v) const {
    return test_time_ == query_time_ ? query_positions_[v] : predicted(v, test_time_);
  }
  /// Where vertex v's predicted path is at `time` (s since construction).
  Vec3 predicted(int v, double time) const {
    const double tau = time - origin_time_;
    return origin_[v] + tau * velocity_[v] + (0.5 * tau * tau) * acceleration_[v];
  }
  /// The horizon of a build at a substep boundary: the largest whole number of substeps of length h, up to
  /// `remaining`, over which the spread of `velocities` (the diagonal of their box, which bounds every
  /// pair's relative speed) covers at most kHorizonReach thicknesses, but no fewer than
  /// substeps_per_step / kMaxHorizonsPerStep (rounded up).
  double horizonLength(const std::vector<Vec3>& velocities, double h, int remaining,
                       int substeps_per_step) const;
  /// The vertices further than the slack from their predicted position at `time`, into left_.
  void findLeftVertices(const std::vector<Vec3>& positions, double time);
  /// Finds the edges that pierce a candidate triangle at `positions` and the contacts that hold them.
  void findTangles(const std::vector<Vec3>& positions);
  /// True when both primitives (vertex lists) have a tangled vertex.
  bool holdsTangle(const VertexIndex* first, int first_count, const VertexIndex* second, int second_count) const {
    bool a = false, b = false;
    for (int k = 0; k < first_count; ++k) a = a || tangled_[first[k]];
    for (int k = 0; k < second_count; ++k) b = b || tangled_[second[k]];
    return a && b;
  }

  /// How far a vertex may stray from its predicted path before it is predicted again (a local re-find), as a
  /// fraction of the thickness. A slack is paid for three times: in every pair's reach (two slacks), in the
  /// boxes, and in the normal cones, which it widens by asin(2 slacks / the triangle's altitude): with a
  /// quarter (before) that was 24 of the 40 degrees at the default thickness, so the leaves of a curved cloth
  /// failed the flat test and their pairs one grid spacing apart became candidates; with a tenth it is 9.
  /// The 40 x 40 cloth swinging from a corner then kept 3,000 instead of 25,000 candidates per step and ran
  /// 1.4x faster, at the price of more re-finds, which refitLeft() keeps cheap (docs/results.md).
  static constexpr double kSlackFloor = 0.1;
  /// How far, in thicknesses, the cloth's parts may move relative to each other within one horizon: the
  /// horizon is shortened to whole substeps until the spread of the vertex velocities covers at most this
  /// (horizonLength()). Every pair whose relative motion could close its gap within the horizon is a
  /// candidate, so a whole step's horizon on a 100 x 100 cloth folding over itself at 6 m/s (17 thicknesses a
  /// step) spent the step's budget and left the cloth knotted. 8 measured best on that fall (2 s: 0
  /// intersecting pairs and 59 s of CPU, against 3,427 pairs and 97 s without the cut; 2 and 4 also untangled
  /// it but cost 99 and 109 s, 16 left 45 pairs); the fold and the crumple at 25 and 50 never reach it.
  static constexpr double kHorizonReach = 8.0;
  /// At most this many horizons (full builds) a step from that cut: its horizons are at least a third of the
  /// step. A cloth whipped about at 2-20 m/s by frames that jump (the soak's kind of input, 64 x 64 at 30 Hz)
  /// otherwise built at every substep and took 2.7x the CPU (107-117 s for 200 steps against 40 before the
  /// cut) for as many intersecting pairs; with 3 it took 36 s, and the corner drop kept its 0 pairs (56 s).
  static constexpr int kMaxHorizonsPerStep = 3;
  /// Pairs closer than this many thicknesses in the rest shape never collide.
  static constexpr double kRestFilterRadius = 1.5;
  /// Triangles per leaf of the hierarchy.
  static constexpr int kLeafTriangles = 4;
  /// A connected node whose normal cone (with the slack's tilt) is at most this wide has no self-contacts, nor
  /// have two adjacent leaves (or two with a leaf between) whose cones fit in it together (selfPairs()).
  static constexpr double kFlatConeAngle = 40.0 * 3.14159265358979323846 / 180.0;
  /// A path faster than this (m/s) over the horizon is slowed to it: the vertex then leaves it and is re-found
  /// substep by substep, so that a grasp jumping by metres cannot make every box hold the cloth. A cloth falling
  /// from 3 m is slower. Paths are otherwise not shortened: the boxes are compared by relative motion
  /// (MotionBox), so a long coherent path costs little. With boxes of each vertex's own sweep (before), paths
  /// had to be capped at 1.5 edge lengths, and the 100 x 100 cloth falling from a corner still spent its whole
  /// budget (5 million pair tests a step) and ended with 6,681 intersecting triangle pairs.
  static constexpr double kMaxPathSpeed = 10.0;
  /// A triangle or edge stretched to this many times its rest length is torn: it takes no part in
  /// self-collision until it recovers (grasps that jump apart; its boxes would span the cloth).
  static constexpr double kTornStretch = 3.0;
  /// The work bound of a step, per vertex of the cloth: pair tests (exact distance tests after the boxes and
  /// the rest filter) per simulated second, since a longer step predicts longer paths (so that the cost per
  /// second of simulated time is bounded), and candidates kept per step. The fold at 60 Hz spends 34 tests
  /// per vertex and step on average and 137 at most, the crumple at 30 Hz 67 and 461 at most (27,700 per
  /// second); they keep 7-16 candidates per vertex on average and 49 at most. Beyond the bound a cloth
  /// crushed into a wad or flung across the room keeps the candidates found so far for the rest of the step
  /// (each is solved every substep). A back-off after every step over the bound failed the crumple's jerk
  /// (docs/algorithm.md); the bound is cut only for a wad (kWadSteps).
  static constexpr double kPairTestsPerVertexSecond = 30000.0;
  static constexpr long kCandidatesPerVertex = 100;
  /// A wad: a cloth that runs out of its work bound at this many consecutive steps (half a second at 30 Hz)
  /// is crushed or torn into a heap that fills any bound (pins and grasps on jumping frames, the soak's
  /// input), not jerked once: a grasp teleported by 10 m runs out for at most 10 steps in a row, the fold,
  /// the crumple and the corner drops never. Its steps then get kWadBudgetFraction of the bound, until as
  /// many in a row stay within that, or a probe (kWadProbeInterval) within its own bound: then the full
  /// bound returns. The soak's 64 x 64 wad at 30 Hz spent 110-520 ms per step in self-collision (it kept the
  /// kCandidatesPerVertex cap: 409,600 candidates, each solved at every substep); with a thirty-second 7-8
  /// ms. A sixteenth (11-14 ms) left the node's ticks at 24-28 ms of the 33 ms period, and one 1 s window of
  /// the soak at 28.2 Hz.
  static constexpr int kWadSteps = 15;
  static constexpr double kWadBudgetFraction = 1.0 / 32.0;
  /// In a wad, one step this often (s of simulated time) is a probe with kWadProbeFraction of the bound: a
  /// cloth that needs that little again (one spread out again from the heap, not a heap at rest) ends the
  /// wad. A probe's tick must stay under two periods, beyond which roscpp's timer drops ticks: with the full
  /// bound a probe cost a 64 x 64 heap's tick 118-183 ms (its search alone), with a quarter 52-66 ms, with an
  /// eighth 39-50 ms. A probe that runs out keeps only the wad's share of its candidates (keepWadShare()).
  static constexpr double kWadProbeInterval = 3.0;
  static constexpr double kWadProbeFraction = 0.125;

  std::vector<Triangle> triangles_;
  std::vector<Edge> edges_;
  std::vector<Vec3> rest_positions_;
  std::vector<int> neighbour_offsets_, neighbours_;  // CSR: each vertex's edge neighbours (topology's order)
  double thickness_ = 0.0;
  double mean_edge_ = 0.0;

  // Rest-distance filter (CSR, each list ascending): the triangles closer than kRestFilterRadius thicknesses
  // to each vertex at rest (its own triangles included) and the edges that close to each edge (sharing a
  // vertex included).
  std::vector<int> near_triangle_offsets_, near_triangles_;
  std::vector<int> near_edge_offsets_, near_edges_;

  // The hierarchy (rest-built) and what its leaves own: each vertex and edge belongs to the leaf of the first
  // triangle (in ordered_triangles_) that holds it, so that every pair is enumerated by one pair of leaves.
  std::vector<Node> nodes_;
  std::vector<int> ordered_triangles_, owned_vertices_, owned_edges_;
  std::vector<int> adjacent_leaf_offsets_, adjacent_leaves_;  // CSR over nodes: leaves sharing a vertex
  std::vector<int> vertex_leaf_offsets_, vertex_leaves_;      // CSR over vertices: the leaves holding each
  std::vector<int> parents_;                                  // per node; -1 for the root
  std::vector<int> dirty_nodes_;           // marked dirty by the latest local refit (refitLeft())
  std::vector<char> torn_;                 // per triangle: stretched past kTornStretch at the last refit
  std::vector<char> edge_torn_;            // per edge: the same
  // What a refit reads, in hierarchy order (k of ordered_triangles_, i of owned_edges_) rather than through the
  // triangle and edge indices: the refit's time was in those scattered loads.
  std::vector<Triangle> ordered_triangle_vertices_;  // triangles_[ordered_triangles_[k]]
  std::vector<double> ordered_torn_limit2_;          // m^2: (kTornStretch x the longest rest edge)^2
  std::vector<double> ordered_tilt_;                 // rad: how far the slacks can tilt the normal (refit())
  std::vector<Edge> owned_edge_vertices_;            // edges_[owned_edges_[i]]
  std::vector<double> owned_edge_limit2_;            // m^2: (kTornStretch x its rest length)^2
  std::vector<int> leaf_vertex_offsets_, leaf_vertices_;  // CSR over nodes: each leaf's triangles' vertices

  // Candidate pairs, and the predicted paths the vertices must stay near for them to remain complete:
  // x(tau) = origin + velocity (tau - origin_time) + acceleration (tau - origin_time)^2 / 2.
  // Each with the time (s since construction) before which its primitives cannot come within the thickness
  // on their predicted paths (wakeTime()): solve() passes over it until then without reading its vertices.
  // A pair found for a whole horizon may be out of reach for its first substeps (a swing's far side, a layer
  // still falling): 41 % of the candidates a substep in the 100 x 100 corner fall, 43 % in the 25 x 25
  // crumple, 11 % in the 50 x 50 fold, whose layers rest within reach.
  struct Candidate {
    std::uint64_t key;
    double wake;
  };
  std::vector<Candidate> vertex_triangle_;  // key: vertex << 32 | triangle
  std::vector<Candidate> edge_edge_;        // key: edge << 32 | other edge, edge < other edge
  // Times are in s since construction (step_start_: the current step's start).
  std::vector<Vec3> origin_, velocity_, acceleration_;
  std::vector<MotionBox> vertex_motion_;        // per vertex, at the latest refit's query time
  // The motion boxes of each leaf's triangles and owned edges, computed at the leaf's first leaf pair after a
  // refit (leafBoxes()) rather than at every pair: a leaf of a curved cloth takes part in about ten. Appended
  // per leaf, so that the memory in use grows with the leaves visited, not with the mesh.
  std::vector<MotionBox> triangle_motion_, edge_motion_;
  struct LeafBoxes {
    std::uint64_t refit = 0;       // the refit they were computed at (0: never)
    int triangles = 0, edges = 0;  // offsets into triangle_motion_ and edge_motion_
  };
  std::vector<LeafBoxes> leaf_boxes_;  // per node
  std::uint64_t refits_ = 0;
  std::vector<Vec3> query_positions_;           // per vertex: on its path at that time
  std::vector<Vec3> end_positions_;             // per vertex: at the horizon's end
  double origin_time_ = 0.0, horizon_end_ = 0.0, step_start_ = 0.0, last_step_ = 0.0, last_dt_ = 0.0;
  // The time the motion boxes and query_positions_ are at: the latest full build's start, or the latest local
  // re-find's where it moved them (refitLeft()).
  double query_time_ = 0.0;
  // The time a pair's exact test takes its distance at and its reach from: query_time_ in a full build, the
  // re-find's start in a local one (so that the boxes, kept at the query time, only choose the pairs to test,
  // and a candidate's reach is not widened by the time since the build).
  double test_time_ = 0.0;
  long full_leaf_pairs_ = 0;                    // leaf pairs the latest full build visited
  // The latest full build that refitted found the whole cloth flat (its root's cone within kFlatConeAngle):
  // the next one tests that first (wholeClothFlat()).
  bool whole_cloth_was_flat_ = false;
  // The latest full build skipped the refit (the cloth was flat): the boxes and cones are those of an earlier
  // one until the next re-find refits (findCandidates()).
  bool hierarchy_stale_ = false;
  std::vector<Vec3> flat_normals_;              // wholeClothFlat()'s scratch: two unit normals per triangle
  std::vector<Vec3> cone_positions_;            // per vertex of a dirty leaf: at a local re-find's start
  std::vector<double> slack_;                   // per vertex, m: how far it may stray from its path
  std::vector<Vec3> last_velocity_;             // at the previous beginStep()
  std::vector<Vec3> step_acceleration_;         // over the previous step
  std::vector<Vec3> scratch_velocity_;          // substep velocities for a re-find within the step
  std::vector<int> left_;                       // vertices that left their paths
  std::vector<char> is_left_;                   // per vertex, for a local re-find
  std::vector<char> fixed_;                     // per vertex: held (inverse mass 0) in this step
  // Per vertex: an end of a piercing edge or a corner of a pierced triangle in this step. A contact between
  // two primitives that both have such a vertex is skipped in this step (findTangles()).
  std::vector<char> tangled_;
  int piercing_edges_ = 0;
  bool local_ = false;                          // the current find only adds pairs with a left vertex
  // The work bound: pair tests in this step, and whether the step's budget ran out (its remaining substeps
  // then keep the candidates they have).
  long pair_tests_ = 0;
  bool exhausted_ = false;
  int steps_over_budget_ = 0;      // consecutive steps that ran out, up to the latest
  int steps_within_budget_ = 0;    // consecutive steps that did not
  bool in_wad_ = false;            // the latest steps ran out of the full bound: kWadSteps
  bool probing_ = false;           // the current step is a wad's probe (kWadProbeFraction)
  double time_since_probe_ = 0.0;  // s, in a wad
  int builds_ = 0;
};

}  // namespace sbd_cloth
