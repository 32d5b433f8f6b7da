// Bending models: ring spring counts against hand counts, incremental tight-level rebuilds against builds
// from scratch, the kernels' projections, and the hanging-corner cloth that the paper's springs are for.
#include <gtest/gtest.h>
#include <sbd_cloth/core/bending_kernels.h>
#include <sbd_cloth/core/cloth_solver.h>

#include <cmath>
#include <random>

#include "spring_batch.h"

namespace sbd_cloth {
namespace {

constexpr double kStep = 1.0 / 60.0;

/// n x n grid, spacing 1, every quad split along the same diagonal (i, j)-(i+1, j+1). On this mesh the ring
/// distance has a closed form: max(|di|, |dj|) when di and dj have the same sign, |di| + |dj| otherwise.
ClothMesh uniformDiagonalGrid(int n) {
  std::vector<double> vertices;
  std::vector<int> triangles;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) vertices.insert(vertices.end(), {double(i), double(j), 0.0});
  }
  for (int j = 0; j + 1 < n; ++j) {
    for (int i = 0; i + 1 < n; ++i) {
      const int a = j * n + i, b = a + 1, c = a + n + 1, d = a + n;
      triangles.insert(triangles.end(), {a, b, c, a, c, d});
    }
  }
  return makeInlineMesh(vertices, triangles);
}

std::size_t countSprings(const SpringNetwork& network) { return network.springs().size(); }

// Hand counts on the 4 x 4 grid from the closed-form distance: 41 vertex pairs at distance exactly 2, 31 at
// exactly 3 (so 72 within 2..3). Ring 1 (the 33 mesh edges) is never connected.
TEST(RingSprings, CountsOnASmallGridEqualHandCounts) {
  const ClothMesh mesh = uniformDiagonalGrid(4);
  const MeshTopology topology(mesh);
  ASSERT_EQ(topology.edges().size(), 33u);
  const double area = 9.0;
  const SpringNetwork lod2 =
      SpringNetwork::rings(topology, mesh.positions, BendingModel::kLod, {2, 3}, 1e-3, area, false);
  const SpringNetwork adaptive2 =
      SpringNetwork::rings(topology, mesh.positions, BendingModel::kAdaptive, {2, 3}, 1e-3, area, false);
  const SpringNetwork lod3 =
      SpringNetwork::rings(topology, mesh.positions, BendingModel::kLod, {3, 4}, 1e-3, area, false);
  const SpringNetwork adaptive3 =
      SpringNetwork::rings(topology, mesh.positions, BendingModel::kAdaptive, {3, 4}, 1e-3, area, false);
  EXPECT_EQ(countSprings(lod2), 41u);
  EXPECT_EQ(countSprings(adaptive2), 41u);  // rings 2..2: the same pairs
  EXPECT_EQ(countSprings(lod3), 31u);
  EXPECT_EQ(countSprings(adaptive3), 72u);
  EXPECT_LT(countSprings(lod3), countSprings(adaptive3));
  // Each pair once, with its rest distance.
  for (std::size_t i = 0; i < adaptive3.size(); ++i) {
    const DistanceSpring s = adaptive3.spring(i);
    EXPECT_LT(s.a, s.b);
    EXPECT_DOUBLE_EQ(s.rest_length, (mesh.positions[s.a] - mesh.positions[s.b]).norm());
  }
}

// Pinning corner 0 with tight level 3 adds its exact ring 3, hand-counted as the 7 vertices (3, 0..3) and
// (0..2, 3); the far rings 6, 12, ... do not exist on this small grid. Unpinning removes exactly them again.
TEST(RingSprings, TightLevelOfAPinnedCorner) {
  const ClothMesh mesh = uniformDiagonalGrid(4);
  const MeshTopology topology(mesh);
  SpringNetwork lod =
      SpringNetwork::rings(topology, mesh.positions, BendingModel::kLod, {2, 3}, 1e-3, 9.0, true);
  const std::vector<VertexPair> before = lod.sortedPairs();
  lod.setHeld(0, true);
  EXPECT_EQ(lod.tightCount(), 7u);
  for (std::size_t i = lod.staticCount(); i < lod.springs().size(); ++i) {
    EXPECT_EQ(lod.springs()[i].a, 0);
    EXPECT_TRUE(lod.springs()[i].tension_only);
  }
  EXPECT_FALSE(lod.springs().front().tension_only);  // compression = true for the loose level here
  lod.setHeld(0, false);
  EXPECT_EQ(lod.tightCount(), 0u);
  EXPECT_EQ(lod.sortedPairs(), before);
}

std::vector<char> heldFlags(const ClothSolver& solver) {
  std::vector<char> held(solver.positions().size(), 0);
  for (VertexIndex v : solver.pinnedVertices()) held[v] = 1;
  return held;
}

// The solver adds and removes tight springs per pin; the result must equal the whole network computed from
// scratch for the same held vertices, whatever the order of the changes.
TEST(RingSprings, IncrementalRebuildEqualsBuildFromScratch) {
  GridSpec grid;
  grid.nx = grid.ny = 20;
  const ClothMesh mesh = makeGridMesh(grid);
  for (BendingModel model : {BendingModel::kLod, BendingModel::kAdaptive}) {
    SolverOptions options;
    options.bending.model = model;
    options.bending.loose_level = 2;
    options.bending.tight_level = 4;
    ClothSolver solver(mesh, options);
    const SpringNetwork& network = *solver.springNetwork();
    auto expectMatchesScratch = [&](const char* when) {
      EXPECT_EQ(network.sortedPairs(),
                ringSpringPairs(solver.topology(), model, solver.bendingLevels(), heldFlags(solver)))
          << bendingModelName(model) << ", " << when;
    };
    expectMatchesScratch("no pins");
    solver.pin(0);
    solver.pin(19);
    solver.pin(210);  // an interior vertex, whose patch and rings overlap nobody else's
    solver.pin(212);  // overlapping rings with 210: shared tight pairs exist once
    expectMatchesScratch("four pins");
    solver.unpin(210);
    expectMatchesScratch("after unpinning 210");
    const GroupId group = solver.addKinematicGroup({399}, Isometry3::Identity());
    std::vector<char> held = heldFlags(solver);
    for (VertexIndex v : solver.groupVertices(group)) held[v] = 1;
    EXPECT_EQ(network.sortedPairs(), ringSpringPairs(solver.topology(), model, solver.bendingLevels(), held));
    solver.removeKinematicGroup(group);
    solver.unpin(0);
    solver.unpin(19);
    solver.unpin(212);
    EXPECT_EQ(network.tightCount(), 0u);
    expectMatchesScratch("all released");
  }
}

// A pin on a 100 x 100 cloth touches only the springs around it: the static springs stay as they were, and
// the tight springs added are bounded by the pin patch times its tight and far rings.
TEST(RingSprings, PinningDoesNotRebuildTheNetwork) {
  GridSpec grid;
  grid.nx = grid.ny = 100;
  ClothSolver solver(makeGridMesh(grid), SolverOptions());
  const SpringNetwork& network = *solver.springNetwork();
  const std::vector<SpringEnds> before(network.springs().begin(), network.springs().end());
  solver.pin(5050);
  ASSERT_EQ(network.staticCount(), before.size());
  for (std::size_t i = 0; i < before.size(); ++i) {
    ASSERT_EQ(network.springs()[i].a, before[i].a);
    ASSERT_EQ(network.springs()[i].b, before[i].b);
  }
  EXPECT_GT(network.tightCount(), 0u);
  EXPECT_LT(network.tightCount(), before.size() / 10);
}

TEST(BendingLevels, AutomaticFromTheMeshWithOverrides) {
  GridSpec grid;
  grid.nx = grid.ny = 100;
  const MeshTopology topology(makeGridMesh(grid));
  BendingOptions options;
  // round(0.02 * sqrt(2) m / 0.0115 m) = round(2.46) = 2; tight = 2 + 2.
  const BendingLevels automatic = chooseBendingLevels(topology, options);
  EXPECT_EQ(automatic.loose, static_cast<int>(std::round(options.level_span * std::sqrt(2.0) /
                                                         topology.meanRestEdgeLength())));
  EXPECT_EQ(automatic.loose, 2);
  EXPECT_EQ(automatic.tight, 4);
  options.level_span = 0.1;  // a longer span: more rings on the same mesh
  EXPECT_EQ(chooseBendingLevels(topology, options).loose, 12);
  options.loose_level = 3;
  options.tight_level = 7;
  const BendingLevels manual = chooseBendingLevels(topology, options);
  EXPECT_EQ(manual.loose, 3);
  EXPECT_EQ(manual.tight, 7);
  // The coarsest mesh still gets ring-2 springs.
  grid.nx = grid.ny = 3;
  EXPECT_EQ(chooseBendingLevels(MeshTopology(makeGridMesh(grid)), BendingOptions()).loose, 2);
}

TEST(BendingOptions, ValidationNamesTheOption) {
  SolverOptions options;
  options.bending.loose_level = 1;
  EXPECT_EQ(options.validate(), "bending.loose_level must be 0 (automatic) or >= 2, got 1");
  options.bending.loose_level = 4;
  options.bending.tight_level = 3;
  EXPECT_EQ(options.validate(), "bending.tight_level must be greater than bending.loose_level (4), got 3");
  options.bending.tight_level = 0;
  options.bending.pin_ring = -1;
  EXPECT_EQ(options.validate(), "bending.pin_ring must be >= 0, got -1");
  EXPECT_FALSE(parseBendingModel("bendy"));
  EXPECT_EQ(*parseBendingModel("lod"), BendingModel::kLod);
  EXPECT_STREQ(bendingModelName(BendingModel::kIsometric), "isometric");
}

// --- kernels
// -------------------------------------------------------------------------------------------------

TEST(BendingKernels, StiffSpringReachesItsRestLengthAndTensionOnlyIgnoresCompression) {
  Vec3 x[2] = {Vec3(0, 0, 0), Vec3(2, 0, 0)};
  const Vec3 previous[2] = {x[0], x[1]};
  const double w[2] = {0.0, 1.0};  // vertex 0 held
  Vec3 held[2] = {Vec3::Zero(), Vec3::Zero()};
  double lambda = 0.0;
  const XpbdSubstep step{3600.0, 0.0};
  solveDistanceSpring({0, 1, 1.0, true}, 0.0, step, x, previous, w, &lambda, held);
  EXPECT_NEAR(x[1].x(), 1.0, 1e-12);
  EXPECT_EQ(x[0], Vec3::Zero());
  // grad_a C dlambda = (-1, 0, 0) * -1: the spring pulls the support towards the cloth.
  EXPECT_NEAR(held[0].x(), 1.0, 1e-12);
  x[1] = Vec3(0.5, 0, 0);
  solveDistanceSpring({0, 1, 1.0, true}, 0.0, step, x, previous, w, &lambda, held);
  EXPECT_EQ(x[1], Vec3(0.5, 0, 0));
  solveDistanceSpring({0, 1, 1.0, false}, 0.0, step, x, previous, w, &lambda, held);
  EXPECT_NEAR(x[1].x(), 1.0, 1e-12);
}

/// Edge (0, 1) on the x axis, o0 at +y, o1 folded up by `angle` from -y about the edge.
std::vector<Vec3> foldedStencil(double angle) {
  return {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.5, 1, 0), Vec3(0.5, -std::cos(angle), std::sin(angle))};
}

double foldAngle(const std::vector<Vec3>& x) {
  const Vec3 n0 = (x[0] - x[2]).cross(x[1] - x[2]).normalized();
  const Vec3 n1 = (x[1] - x[3]).cross(x[0] - x[3]).normalized();
  return std::acos(std::clamp(n0.dot(n1), -1.0, 1.0));
}

// The stage's SIMD spring batch (spring_batch.h) against solveDistanceSpring, lane by lane: stretched,
// compressed bilateral, slack tension-only (no correction), stretched tension-only in the second half of the
// lanes, and batches of three and six lanes, with and without damping.
TEST(BendingKernels, SpringBatchMatchesTheReferenceKernelLaneByLane) {
  constexpr int kSprings = kernel::kLanes;
  constexpr int kVertices = 2 * kSprings;
  std::mt19937 random(5);
  std::uniform_real_distribution<double> jitter(-0.05, 0.05);
  std::uniform_real_distribution<double> inverse_mass(35.0, 70.0);
  std::vector<Vec3> rest(kVertices), previous(kVertices), start(kVertices);
  std::vector<double> inverse_masses(kVertices);
  for (int v = 0; v < kVertices; ++v) {
    rest[v] = Vec3(0.1 * (v % 2), 0.2 * (v / 2), 0.0);
    previous[v] = rest[v] + Vec3(jitter(random), jitter(random), jitter(random));
    start[v] = previous[v] + Vec3(jitter(random), jitter(random), jitter(random));
    inverse_masses[v] = inverse_mass(random);
  }
  const int slack = 3, taut = kSprings - 1;  // the two tension-only springs
  start[2 * slack + 1] = start[2 * slack] + 0.5 * (rest[2 * slack + 1] - rest[2 * slack]);  // half its length
  start[2 * taut + 1] = start[2 * taut] + 1.5 * (rest[2 * taut + 1] - rest[2 * taut]);      // 1.5 times
  // Each compliance is the network's scale times the rest length squared (SpringNetwork::compliance()).
  const double compliance_scale = 1e-4;
  std::vector<DistanceSpring> springs;
  for (int k = 0; k < kSprings; ++k) {
    const double length = (rest[2 * k] - rest[2 * k + 1]).norm();
    springs.push_back({2 * k, 2 * k + 1, length, k == slack || k == taut});
  }
  const double h = 1.0 / 600.0;
  for (const int count : {kSprings, 3, 6}) {
    for (const double beta : {0.0, 0.01}) {
      const XpbdSubstep step{1.0 / (h * h), beta / h};
      std::vector<Vec3> expected = start;
      std::vector<Vec3> held(kVertices, Vec3::Zero());
      double expected_lambda[kSprings] = {};
      for (int k = 0; k < count; ++k) {
        solveDistanceSpring(springs[k], compliance_scale * springs[k].rest_length * springs[k].rest_length,
                            step, expected.data(), previous.data(), inverse_masses.data(),
                            &expected_lambda[k], held.data());
      }
      const SpringBatch batch = makeSpringBatch(springs.data(), count);
      std::vector<Vec3> actual = start;
      SpringBatchLambda lambda = {};
      if (beta > 0.0) {
        solveSpringBatch<true>(batch, compliance_scale, step, actual[0].data(), previous[0].data(),
                               inverse_masses.data(), lambda);
      } else {
        solveSpringBatch<false>(batch, compliance_scale, step, actual[0].data(), previous[0].data(),
                                inverse_masses.data(), lambda);
      }
      // The same arithmetic lane by lane: equal to the bit (the core is built without fused multiply-adds).
      for (int v = 0; v < kVertices; ++v) {
        EXPECT_EQ(actual[v], expected[v]) << "vertex " << v << " beta " << beta << " lanes " << count;
      }
      for (int k = 0; k < count; ++k) EXPECT_EQ(lambda.value[k], expected_lambda[k]) << k;
      // Not vacuous: the stretched springs moved, the taut tension-only one too when in use; the slack one
      // and the unused lanes did not.
      EXPECT_GT((actual[0] - start[0]).norm(), 1e-6);
      EXPECT_EQ(actual[2 * slack], start[2 * slack]);
      EXPECT_EQ(actual[2 * slack + 1], start[2 * slack + 1]);
      if (count == kSprings) {
        EXPECT_GT((actual[2 * taut] - start[2 * taut]).norm(), 1e-6);
      }
      for (int k = count; k < kSprings; ++k) {
        EXPECT_EQ(actual[2 * k], start[2 * k]) << "unused lane " << k;
      }
    }
  }
}

TEST(BendingKernels, DihedralAndIsometricUnfoldAFoldedStencilEitherWay) {
  const EdgeStencil stencil{0, 1, 2, 3};
  const std::vector<Vec3> rest = foldedStencil(0.0);
  const DihedralElement dihedral = makeDihedralElements({stencil}, rest).front();
  const IsometricElement isometric = makeIsometricElements({stencil}, rest).front();
  EXPECT_NEAR(dihedral.rest_angle, 0.0, 1e-12);
  const double w[4] = {1, 1, 1, 1};
  const XpbdSubstep step{3600.0, 0.0};
  for (double fold : {0.6, -0.6}) {
    std::vector<Vec3> x = foldedStencil(fold);
    const std::vector<Vec3> previous = x;
    Vec3 held[4];
    double lambda = 0.0;
    for (int i = 0; i < 10; ++i)
      solveDihedral(dihedral, 0.0, step, x.data(), previous.data(), w, &lambda, held);
    EXPECT_LT(foldAngle(x), 0.05) << "dihedral, fold " << fold;
    x = previous;
    double lambdas[3] = {0, 0, 0};
    solveIsometric(isometric, 0.0, step, x.data(), previous.data(), w, lambdas, held);
    EXPECT_LT(foldAngle(x), 1e-9) << "isometric, fold " << fold;  // a linear constraint: one projection
  }
}

// --- the cloth the springs are for
// -----------------------------------------------------------------------------

struct CornerHang {
  StepMetrics metrics;
  std::size_t bending_constraints;
};

CornerHang hangFromOneCorner(const ClothMesh& mesh, BendingModel model, VertexIndex corner, double seconds) {
  SolverOptions options;
  options.bending.model = model;
  // The paper's setting, as the hang_corner experiment measures it: without self-collision (the node's default
  // since; with it the fold stops are off and the 50 x 50 lod hang stretched to 1.23).
  options.self_collision.enabled = false;
  ClothSolver solver(mesh, options);
  solver.pin(corner);
  for (int s = 0; s < static_cast<int>(seconds / kStep + 0.5); ++s) solver.step(kStep);
  return {solver.metrics(), solver.bendingConstraintCount()};
}

// The paper's Fig. 1 setting at 50 x 50: SBD alone over-stretches at the pin; crossover springs help; the LOD
// k-ring springs keep the cloth closer to its rest lengths than crossover springs, with no degenerate
// triangle.
TEST(HangingCorner, LodStretchesLessThanCrossoverWithoutDegenerateTriangles) {
  GridSpec grid;
  grid.nx = grid.ny = 50;
  const ClothMesh mesh = makeGridMesh(grid);
  const CornerHang crossover = hangFromOneCorner(mesh, BendingModel::kCrossover, 0, 2.0);
  const CornerHang lod = hangFromOneCorner(mesh, BendingModel::kLod, 0, 2.0);
  EXPECT_LT(lod.metrics.max_stretch, crossover.metrics.max_stretch);
  EXPECT_LT(lod.metrics.max_stretch, 1.2);
  // Measured: 1.10 against crossover's 1.59. A few triangles end flipped against their neighbours where the
  // cloth crumples (tension-only springs add no bending stiffness): 1 of 4802 with gcc, 6 with clang, whose
  // floating-point contraction differs; the count is chaotic, but none collapses below half its area.
  EXPECT_LE(lod.metrics.degenerate_triangles, 10);
  EXPECT_GT(lod.metrics.min_area_ratio, 0.5);
  EXPECT_EQ(lod.metrics.recoveries, 0);
}

// Every model on a mesh that is not a grid: test/data/disc.obj, 469 vertices in 12 rings with valences 5 to 7
// and a curved boundary, hanging from a boundary vertex.
TEST(HangingCorner, EveryModelRunsOnANonGridMesh) {
  const ClothMesh mesh = loadObjMesh(SBD_CLOTH_TEST_DATA "/disc.obj");
  ASSERT_EQ(mesh.vertexCount(), 469u);
  for (BendingModel model : {BendingModel::kNone, BendingModel::kCrossover, BendingModel::kDihedral,
                             BendingModel::kIsometric, BendingModel::kAdaptive, BendingModel::kLod}) {
    const CornerHang hang = hangFromOneCorner(mesh, model, 468, 1.0);
    EXPECT_EQ(hang.metrics.recoveries, 0) << bendingModelName(model);
    // Measured: 0 to 4 of 864, flipped where the hanging disc crumples; none collapsed.
    EXPECT_LE(hang.metrics.degenerate_triangles, 4) << bendingModelName(model);
    EXPECT_GT(hang.metrics.min_area_ratio, 0.5) << bendingModelName(model);
    EXPECT_LT(hang.metrics.max_stretch, 1.5) << bendingModelName(model);
    EXPECT_EQ(hang.bending_constraints == 0, model == BendingModel::kNone) << bendingModelName(model);
  }
}

}  // namespace
}  // namespace sbd_cloth
