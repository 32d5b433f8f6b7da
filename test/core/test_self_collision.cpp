// Self-collision kernels, the self-intersection counter, and the fold and crumple scenes in the core solver.
#include <gtest/gtest.h>
#include <sbd_cloth/core/cloth_solver.h>
#include <sbd_cloth/core/obstacles.h>
#include <sbd_cloth/core/self_collision.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <utility>

#include "../../bench/self_collision_scenes.h"
#include "box_pairs.h"  // src/core: the grid of the rest filter and of the intersection counter

namespace sbd_cloth {
namespace {

constexpr double kThickness = 0.01;

TEST(SelfCollisionKernels, ClosestPoints) {
  Vec3 weights;
  const Vec3 q = closestPointOnTriangle(Vec3(0.2, 0.2, 1), Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), &weights);
  EXPECT_TRUE(q.isApprox(Vec3(0.2, 0.2, 0)));
  EXPECT_NEAR(weights.sum(), 1.0, 1e-12);
  EXPECT_NEAR(weights[1], 0.2, 1e-12);
  const Vec3 corner = closestPointOnTriangle(Vec3(-1, -1, 0), Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), &weights);
  EXPECT_TRUE(corner.isApprox(Vec3::Zero()));
  double s, u;
  const double d2 = closestPointsOfSegments(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.5, -1, 0.3), Vec3(0.5, 1, 0.3), &s, &u);
  EXPECT_NEAR(d2, 0.09, 1e-12);
  EXPECT_NEAR(s, 0.5, 1e-12);
  EXPECT_NEAR(u, 0.5, 1e-12);
}

// A vertex 2 mm above a triangle (thickness 10 mm) is pushed to 10 mm; the triangle moves the other way by
// the mass ratio (all equal masses: the vertex takes 3/4 of the correction at the centroid, 1 / (1 + 3 * 1/9)).
TEST(SelfCollisionKernels, VertexTriangleKeepsThickness) {
  Vec3 p(1.0 / 3, 1.0 / 3, 0.002), a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  const Vec3 p0 = p, a0 = a, b0 = b, c0 = c;
  Vec3* x[4] = {&p, &a, &b, &c};
  const Vec3* previous[4] = {&p0, &a0, &b0, &c0};
  const double w[4] = {1, 1, 1, 1};
  ASSERT_TRUE(solveVertexTriangleContact(x, previous, w, kThickness, 0.0));
  const double height = p.z() - (a.z() + b.z() + c.z()) / 3;
  EXPECT_NEAR(height, kThickness, 1e-12);
  EXPECT_NEAR(p.z() - 0.002, 0.75 * 0.008, 1e-12);
  // Far away or outside the triangle's prism: nothing.
  Vec3 far(0.3, 0.3, 0.02);
  Vec3* y[4] = {&far, &a, &b, &c};
  const Vec3 far0 = far;
  const Vec3* previous_far[4] = {&far0, &a0, &b0, &c0};
  EXPECT_FALSE(solveVertexTriangleContact(y, previous_far, w, kThickness, 0.0));
  Vec3 outside(1.0, 1.0, 0.001);
  const Vec3 outside0 = outside;
  Vec3* z[4] = {&outside, &a, &b, &c};
  const Vec3* previous_outside[4] = {&outside0, &a0, &b0, &c0};
  EXPECT_FALSE(solveVertexTriangleContact(z, previous_outside, w, kThickness, 0.0));
}

// A vertex that went through the triangle within one substep (from 5 mm above to 5 mm below) is put back on
// the side it came from, not pushed further through.
TEST(SelfCollisionKernels, VertexTriangleUndoesACrossing) {
  Vec3 p(0.25, 0.25, -0.005), a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  const Vec3 p0(0.25, 0.25, 0.005), a0 = a, b0 = b, c0 = c;
  Vec3* x[4] = {&p, &a, &b, &c};
  const Vec3* previous[4] = {&p0, &a0, &b0, &c0};
  const double w[4] = {1, 0, 0, 0};  // the triangle held: all of the correction on the vertex
  ASSERT_TRUE(solveVertexTriangleContact(x, previous, w, kThickness, 0.0));
  EXPECT_NEAR(p.z(), kThickness, 1e-12);
  // The same motion far below (a layer behind the triangle, 5 cm under it) is no contact.
  Vec3 deep(0.25, 0.25, -0.05);
  const Vec3 deep0(0.25, 0.25, -0.05);
  Vec3* y[4] = {&deep, &a, &b, &c};
  const Vec3* previous_deep[4] = {&deep0, &a0, &b0, &c0};
  EXPECT_FALSE(solveVertexTriangleContact(y, previous_deep, w, kThickness, 0.0));
}

// Friction: a vertex resting on a held triangle and sliding 1 mm in a substep with a 4 mm correction keeps
// still for mu = 0.5 (static cone 2 mm) and slides 1 mm - 0.1 * 4 mm = 0.6 mm for mu = 0.1.
TEST(SelfCollisionKernels, VertexTriangleFriction) {
  for (const double mu : {0.5, 0.1}) {
    Vec3 p(0.251, 0.25, 0.006), a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
    const Vec3 p0(0.25, 0.25, 0.01), a0 = a, b0 = b, c0 = c;
    Vec3* x[4] = {&p, &a, &b, &c};
    const Vec3* previous[4] = {&p0, &a0, &b0, &c0};
    const double w[4] = {1, 0, 0, 0};
    ASSERT_TRUE(solveVertexTriangleContact(x, previous, w, kThickness, mu));
    EXPECT_NEAR(p.z(), kThickness, 1e-12);
    EXPECT_NEAR(p.x() - 0.25, mu == 0.5 ? 0.0 : 0.0006, 1e-12);
  }
}

// Two crossing edges: one passes through the other within a substep and is put back to the thickness on its
// side; edges in proximity are pushed apart.
TEST(SelfCollisionKernels, EdgeEdge) {
  Vec3 p1(0, 0, -0.002), p2(1, 0, -0.002), q1(0.5, -0.5, 0), q2(0.5, 0.5, 0);
  const Vec3 p10(0, 0, 0.003), p20(1, 0, 0.003), q10 = q1, q20 = q2;
  Vec3* x[4] = {&p1, &p2, &q1, &q2};
  const Vec3* previous[4] = {&p10, &p20, &q10, &q20};
  const double w[4] = {1, 1, 0, 0};
  ASSERT_TRUE(solveEdgeEdgeContact(x, previous, w, kThickness, 0.0));
  EXPECT_NEAR(0.5 * (p1.z() + p2.z()), kThickness, 1e-12);
  // Apart by more than the thickness, not crossed: nothing.
  Vec3 r1(0, 0, 0.02), r2(1, 0, 0.02);
  const Vec3 r10 = r1, r20 = r2;
  Vec3* y[4] = {&r1, &r2, &q1, &q2};
  const Vec3* previous_r[4] = {&r10, &r20, &q10, &q20};
  EXPECT_FALSE(solveEdgeEdgeContact(y, previous_r, w, kThickness, 0.0));
}

// A contact whose only free particle has a small coefficient (an edge held at one end, touched next to that
// end; a triangle with two held corners, touched next to them): the exact update would move that particle by
// the correction over its coefficient (100 times 8 mm here). It moves by at most 4 corrections, the right
// way.
TEST(SelfCollisionKernels, AHeldLeverMovesItsFreeEndAtMostFourCorrections) {
  {
    Vec3 p1(0, 0, 0.002), p2(1, 0, 0.002), q1(0.01, -0.5, 0), q2(0.01, 0.5, 0);
    const Vec3 p10 = p1, p20 = p2, q10 = q1, q20 = q2;
    Vec3* x[4] = {&p1, &p2, &q1, &q2};
    const Vec3* previous[4] = {&p10, &p20, &q10, &q20};
    const double w[4] = {0, 1, 0, 0};  // only p2 free; the closest points at s = 0.01, u = 0.5
    ASSERT_TRUE(solveEdgeEdgeContact(x, previous, w, kThickness, 0.0));
    const double correction = kThickness - 0.002;
    EXPECT_NEAR((p2 - p20).norm(), 4.0 * correction, 1e-12);
    EXPECT_GT(p2.z(), p20.z());  // away from the other edge
    EXPECT_EQ(p1, p10);
  }
  {
    Vec3 p(0.98, 0.01, 0.002), a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
    const Vec3 p0 = p, a0 = a, b0 = b, c0 = c;
    Vec3* x[4] = {&p, &a, &b, &c};
    const Vec3* previous[4] = {&p0, &a0, &b0, &c0};
    const double w[4] = {0, 1, 0, 0};  // only corner a free; p projects at barycentric weight 0.01 of a
    ASSERT_TRUE(solveVertexTriangleContact(x, previous, w, kThickness, 0.0));
    EXPECT_NEAR((a - a0).norm(), 4.0 * (kThickness - 0.002), 1e-12);
    EXPECT_LT(a.z(), 0.0);  // away from the vertex above
  }
}

// The grid reports every overlapping pair exactly once, as a test of every pair does: boxes of a flat layer
// (a cloth's), boxes spread over more cells than the table has buckets (so that the grid wraps and far cells
// share buckets), and boxes over too many cells to be stored (tested against every query), in one set and in
// two.
TEST(BoxPairs, TheGridFindsEveryOverlappingPairOnceAsTestingEveryPairDoes) {
  using detail::Box;
  std::mt19937 random(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto boxes = [&](int count, double spread, double flatness, double size) {
    std::vector<Box> result;
    for (int k = 0; k < count; ++k) {
      const Vec3 corner(spread * unit(random), spread * unit(random), flatness * spread * unit(random));
      result.push_back({corner, corner + size * Vec3(unit(random), unit(random), unit(random))});
    }
    return result;
  };
  auto check = [](const std::vector<Box>& a, const std::vector<Box>& b, bool same_set) {
    std::multiset<std::pair<std::size_t, std::size_t>> found;
    detail::BoxPairFinder finder;
    finder.find(a, b, same_set, [&](std::size_t i, std::size_t j) { found.insert({i, j}); });
    std::multiset<std::pair<std::size_t, std::size_t>> expected;
    for (std::size_t i = 0; i < a.size(); ++i)
      for (std::size_t j = same_set ? i + 1 : 0; j < b.size(); ++j)
        if (a[i].overlaps(b[j])) expected.insert({i, j});
    EXPECT_FALSE(expected.empty());
    EXPECT_EQ(found, expected);
  };
  // A layer 1 m wide, boxes about a grid cell across.
  const std::vector<Box> layer = boxes(3000, 1.0, 0.0, 0.03);
  check(layer, layer, true);
  check(boxes(1000, 1.0, 0.0, 0.03), layer, false);
  // A cube of about 300 cells a side: 2^25 cells against a table of 2^16 buckets, so the grid wraps.
  const std::vector<Box> cube = boxes(4000, 3.0, 1.0, 0.02);
  check(cube, cube, true);
  // Boxes far larger than the cells (over more than 4096 of them each), among the layer's; the last spans the
  // whole range of cell coordinates, more cells along each axis than an int counts.
  std::vector<Box> with_large = layer;
  with_large.push_back({Vec3(0.2, 0.2, -0.5), Vec3(0.8, 0.8, 0.5)});
  with_large.push_back({Vec3(-5, -5, -5), Vec3(5, 5, 5)});
  with_large.push_back({Vec3::Constant(-1e12), Vec3::Constant(1e12)});
  check(with_large, with_large, true);
  check(layer, with_large, false);
  check(with_large, layer, false);
}

TEST(SelfIntersections, MoellerTriangleTriangle) {
  const Vec3 a0(0, 0, 0), a1(1, 0, 0), a2(0, 1, 0);
  // Pierces a through its interior.
  EXPECT_TRUE(trianglesIntersect(a0, a1, a2, Vec3(0.2, 0.2, -1), Vec3(0.3, 0.2, 1), Vec3(0.2, 0.3, 1)));
  // Above it.
  EXPECT_FALSE(trianglesIntersect(a0, a1, a2, Vec3(0.2, 0.2, 0.1), Vec3(0.3, 0.2, 1), Vec3(0.2, 0.3, 1)));
  // Crosses a's plane outside a.
  EXPECT_FALSE(trianglesIntersect(a0, a1, a2, Vec3(2, 2, -1), Vec3(3, 2, 1), Vec3(2, 3, 1)));
  // Coplanar and overlapping, coplanar and apart.
  EXPECT_TRUE(trianglesIntersect(a0, a1, a2, Vec3(0.2, 0.2, 0), Vec3(1.2, 0.2, 0), Vec3(0.2, 1.2, 0)));
  EXPECT_FALSE(trianglesIntersect(a0, a1, a2, Vec3(2, 2, 0), Vec3(3, 2, 0), Vec3(2, 3, 0)));
  // An edge through a's interior while no vertex of either is inside the other (the edge-edge case).
  EXPECT_TRUE(trianglesIntersect(a0, a1, a2, Vec3(0.3, -1, 0.1), Vec3(0.3, 2, 0.1), Vec3(0.3, 0.5, -1)));
}

TEST(SelfIntersections, CountsOnlyNonAdjacentPairs) {
  // Two grids crossing at a right angle: the xy grid z = 0 and a xz grid through its middle.
  GridSpec flat;
  flat.nx = flat.ny = 5;
  ClothMesh a = makeGridMesh(flat);
  GridSpec wall = flat;
  wall.plane = GridPlane::kXZ;
  wall.origin = Vec3(0, 0.5 + 1e-3, 0.5);
  const ClothMesh b = makeGridMesh(wall);
  const VertexIndex offset = static_cast<VertexIndex>(a.positions.size());
  for (const Vec3& p : b.positions) a.positions.push_back(p);
  for (Triangle t : b.triangles) a.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  const SelfIntersections crossing = countSelfIntersections(a.positions, a.triangles);
  EXPECT_GT(crossing.triangle_pairs, 0u);
  EXPECT_GT(crossing.vertices, 0u);
  // A flat grid alone: its neighbours touch along edges and corners, which is not an intersection.
  const ClothMesh alone = makeGridMesh(flat);
  EXPECT_EQ(countSelfIntersections(alone.positions, alone.triangles).triangle_pairs, 0u);
}

SolverOptions withSelfCollision(bool enabled) {
  SolverOptions options;
  options.self_collision.enabled = enabled;
  return options;
}

// A flat cloth at rest on a table: the rest-distance filter keeps every neighbour out of contact, so the cloth
// neither moves nor reports contacts.
TEST(SelfCollisionSolver, FlatClothHasNoContacts) {
  GridSpec grid;
  grid.nx = grid.ny = 20;
  grid.origin = Vec3(0, 0, 0.005);
  ClothSolver solver(makeGridMesh(grid), withSelfCollision(true));
  solver.setObstacles({Obstacle::plane(Vec3::Zero(), Vec3::UnitZ())});
  const std::vector<Vec3> start = solver.positions();
  for (int s = 0; s < 30; ++s) EXPECT_EQ(solver.step(1.0 / 60).self_contacts, 0);
  double moved = 0.0;
  for (std::size_t v = 0; v < start.size(); ++v) moved = std::max(moved, (solver.positions()[v] - start[v]).norm());
  EXPECT_LT(moved, 1e-4);
  // Half the mean rest edge length (diagonals included).
  EXPECT_NEAR(solver.selfCollisionThickness(), 0.5 * solver.topology().meanRestEdgeLength(), 1e-15);
}

// Fold in half at 2 m/s at the default substeps: with self-collision the moved half lies on the lower one,
// at least half the thickness above it, with no intersecting triangles; without, it sinks through.
TEST(SelfCollisionSolver, FoldInHalf) {
  for (const int n : {20, 30}) {
    const sbd_cloth_scenes::SceneResult on = sbd_cloth_scenes::runFold(n, withSelfCollision(true), 2.0);
    EXPECT_TRUE(on.finite);
    EXPECT_EQ(on.below_lower_half, 0) << "n = " << n;
    EXPECT_GE(on.min_layer_gap, 0.5 * on.thickness) << "n = " << n;
    EXPECT_EQ(on.intersections.triangle_pairs, 0u) << "n = " << n;
    EXPECT_GT(on.max_self_contacts, 0);
  }
  const sbd_cloth_scenes::SceneResult off = sbd_cloth_scenes::runFold(20, withSelfCollision(false), 2.0);
  EXPECT_GT(off.below_lower_half, 0);
  EXPECT_LT(off.min_layer_gap, 0.5 * off.thickness);
}

TEST(SelfCollisionSolver, Crumple) {
  const sbd_cloth_scenes::SceneResult on = sbd_cloth_scenes::runCrumple(25, withSelfCollision(true));
  EXPECT_TRUE(on.finite);
  EXPECT_EQ(on.intersections.triangle_pairs, 0u);
  EXPECT_GT(on.max_self_contacts, 0);
}

// A 50 x 50 cloth released flat from one corner swings down and folds over itself within the first second
// (133 intersecting pairs after 1 s without self-collision). Its parts then move at up to 3 m/s relative to
// the pinned corner but slowly relative to each other; with boxes of each vertex's own sweep, and paths capped
// to stay short, this spent the whole pair-test budget and ended with 229 intersecting pairs.
int intersectingPairsAfterFallingFromACorner(bool self_collision, int* most_contacts) {
  GridSpec grid;
  grid.nx = grid.ny = 50;
  grid.plane = GridPlane::kXY;
  const ClothMesh mesh = makeGridMesh(grid);
  ClothSolver solver(mesh, withSelfCollision(self_collision));
  solver.pin(0);
  *most_contacts = 0;
  for (int step = 0; step < 60; ++step) *most_contacts = std::max(*most_contacts, solver.step(1.0 / 60).self_contacts);
  return static_cast<int>(countSelfIntersections(solver.positions(), mesh.triangles).triangle_pairs);
}

TEST(SelfCollisionSolver, ClothFallingFromACornerOverItself) {
  int most_contacts = 0;
  EXPECT_GT(intersectingPairsAfterFallingFromACorner(false, &most_contacts), 0);
  EXPECT_EQ(intersectingPairsAfterFallingFromACorner(true, &most_contacts), 0);
  EXPECT_GT(most_contacts, 0);
}

// StepMetrics::self_collision_time is the part of step_time spent in self-collision (the node names it when
// it falls behind): positive and within the step while self-collision is on, zero while it is off.
TEST(SelfCollisionSolver, StepMetricsTimeTheSelfCollisionWithinTheStep) {
  GridSpec grid;
  grid.nx = grid.ny = 20;
  grid.plane = GridPlane::kXY;
  const ClothMesh mesh = makeGridMesh(grid);
  for (const bool enabled : {true, false}) {
    ClothSolver solver(mesh, withSelfCollision(enabled));
    solver.pin(0);
    for (int step = 0; step < 30; ++step) {
      const StepMetrics& metrics = solver.step(1.0 / 60);
      if (enabled) {
        EXPECT_GT(metrics.self_collision_time, 0.0) << "step " << step;
        EXPECT_LT(metrics.self_collision_time, metrics.step_time) << "step " << step;
      } else {
        EXPECT_EQ(metrics.self_collision_time, 0.0) << "step " << step;
      }
    }
  }
}

// The broad phase's horizon: a step's candidates cover every pair whose relative motion can close its gap
// within the horizon, so when the cloth's parts move fast against each other the horizon is cut to whole
// substeps over which the spread of the velocities covers at most kHorizonReach (8) thicknesses, and no fewer
// than a third of the step (kMaxHorizonsPerStep). Here the two halves of a sheet slide apart along x at +-u,
// and the step of 10 substeps must build its candidates once per horizon of k substeps: ceil(10 / k) builds.
int broadPhaseBuildsInOneStep(double spread_in_thicknesses_per_substep) {
  GridSpec grid;
  grid.nx = grid.ny = 10;
  const ClothMesh mesh = makeGridMesh(grid);
  const MeshTopology topology(mesh);
  const double thickness = 0.01, dt = 1.0 / 60.0, h = dt / 10.0;
  SelfCollision detector(mesh.triangles, topology, mesh.positions, thickness);
  const double u = 0.5 * spread_in_thicknesses_per_substep * thickness / h;
  std::vector<Vec3> velocities(mesh.positions.size());
  for (std::size_t v = 0; v < velocities.size(); ++v)
    velocities[v] = Vec3(mesh.positions[v].x() < 0.5 * grid.width ? -u : u, 0.0, 0.0);
  const std::vector<double> inverse_masses(mesh.positions.size(), 1.0);
  std::vector<Vec3> x = mesh.positions;
  const int before = detector.broadPhaseBuilds();
  detector.beginStep(x, velocities, inverse_masses, Vec3::Zero(), dt, thickness, 10);
  for (int substep = 0; substep < 10; ++substep) {
    const std::vector<Vec3> previous = x;
    for (std::size_t v = 0; v < x.size(); ++v) x[v] += h * velocities[v];
    detector.solve(&x, previous, inverse_masses, 0.0, h, substep, 10);
  }
  return detector.broadPhaseBuilds() - before;
}

TEST(SelfCollisionBroadPhase, HorizonShrinksToTheSubstepsTheVelocitySpreadAllows) {
  // The spread, in thicknesses per substep (each half moves at 3 m/s per unit: below the 10 m/s path cap).
  EXPECT_EQ(broadPhaseBuildsInOneStep(0.0), 1);  // at rest: one build for the step
  EXPECT_EQ(broadPhaseBuildsInOneStep(0.7), 1);  // 7 thicknesses over the 10 substeps: the whole step
  EXPECT_EQ(broadPhaseBuildsInOneStep(1.5), 2);  // 5 substeps a horizon: builds at substeps 0 and 5
  EXPECT_EQ(broadPhaseBuildsInOneStep(2.0), 3);  // 4 substeps a horizon: builds at 0, 4 and 8
  EXPECT_EQ(broadPhaseBuildsInOneStep(3.0), 3);  // 2 would do, but a horizon is at least 4 of the 10
}

// A local re-find in a cloth that is flat almost everywhere keeps the full build's query time and refits only
// the vertices that left their paths (SelfCollision::refitLeft()): their new boxes must still find their
// pairs. A small sheet (one quad) rests 5 thicknesses above a held flat sheet, so the step's build finds no
// pair between them; at substep 3 it is moved to a quarter thickness above the lower sheet, faster than its
// path can follow (57 m/s), and at substep 4 it stays there. Its vertices left their paths both times; the
// second re-find must find them against the sheet below and push them to the thickness. Without their boxes
// updated (or their pairs paired in the leaf pairs) they would stay a quarter thickness above it.
TEST(SelfCollisionBroadPhase, VerticesThatLeaveTheirPathsOverAFlatSheetAreFoundAgainstIt) {
  GridSpec lower_grid;
  lower_grid.nx = lower_grid.ny = 10;
  GridSpec upper_grid;
  upper_grid.nx = upper_grid.ny = 2;
  upper_grid.width = upper_grid.height = 0.05;
  const double thickness = 0.02, dt = 1.0 / 60.0, h = dt / 10.0;
  upper_grid.origin = Vec3(0.475, 0.475, 5.0 * thickness);
  ClothMesh mesh = makeGridMesh(lower_grid);
  const ClothMesh upper = makeGridMesh(upper_grid);
  const auto offset = static_cast<VertexIndex>(mesh.positions.size());
  mesh.positions.insert(mesh.positions.end(), upper.positions.begin(), upper.positions.end());
  for (const Triangle& tri : upper.triangles)
    mesh.triangles.push_back({tri[0] + offset, tri[1] + offset, tri[2] + offset});
  mesh.material_coords.insert(mesh.material_coords.end(), upper.material_coords.begin(),
                              upper.material_coords.end());
  const MeshTopology topology(mesh);
  const std::size_t n = mesh.positions.size();
  SelfCollision detector(mesh.triangles, topology, mesh.positions, thickness);
  std::vector<double> inverse_masses(n, 0.0);
  for (std::size_t v = offset; v < n; ++v) inverse_masses[v] = 1.0;
  const std::vector<Vec3> velocities(n, Vec3::Zero());
  std::vector<Vec3> x = mesh.positions;
  detector.beginStep(x, velocities, inverse_masses, Vec3::Zero(), dt, thickness, 10);
  ASSERT_EQ(detector.vertexTriangleCandidates() + detector.edgeEdgeCandidates(), 0u);
  for (int substep = 0; substep < 10; ++substep) {
    const std::vector<Vec3> previous = x;
    if (substep == 3) {
      for (std::size_t v = offset; v < n; ++v) x[v].z() = 0.25 * thickness;
    }
    detector.solve(&x, previous, inverse_masses, 0.0, h, substep, 10);
  }
  EXPECT_GT(detector.vertexTriangleCandidates(), 0u);
  for (std::size_t v = offset; v < n; ++v) {
    EXPECT_NEAR(x[v].z(), thickness, 1e-12) << "vertex " << v;
    EXPECT_EQ(x[v].head<2>(), mesh.positions[v].head<2>()) << "vertex " << v;  // no friction, pushed along z
  }
}

// A build that finds the whole cloth flat skips the refit (SelfCollision::wholeClothFlat()), so its boxes are
// those of an earlier build; the first local re-find after it must refit before it looks for pairs. A held
// 10 x 10 sheet is built flat 1 m up (a refit), then lowered to 0 as a whole (flat: no refit, the boxes stay
// 1 m up). At substep 3 its free corner vertex is moved to a quarter thickness above the sheet's middle,
// faster than its path can follow: the re-find must pair it with the triangles below it and push it up to the
// thickness. Against the boxes left 1 m up it would find nothing and stay where it was put.
TEST(SelfCollisionBroadPhase, AReFindAfterAFlatBuildFindsPairsWhereTheClothIsNow) {
  GridSpec grid;
  grid.nx = grid.ny = 10;
  grid.origin = Vec3(0.0, 0.0, 1.0);
  const ClothMesh mesh = makeGridMesh(grid);
  const MeshTopology topology(mesh);
  const std::size_t n = mesh.positions.size();
  const double thickness = 0.02, dt = 1.0 / 60.0, h = dt / 10.0;
  SelfCollision detector(mesh.triangles, topology, mesh.positions, thickness);
  std::vector<double> inverse_masses(n, 0.0);
  inverse_masses[0] = 1.0;  // the corner at (0, 0)
  const std::vector<Vec3> velocities(n, Vec3::Zero());
  std::vector<Vec3> x = mesh.positions;
  for (int step = 0; step < 3; ++step) {
    if (step == 1) {
      for (Vec3& p : x) p.z() = 0.0;  // lowered as a whole between the steps
    }
    detector.beginStep(x, velocities, inverse_masses, Vec3::Zero(), dt, thickness, 10);
    ASSERT_EQ(detector.vertexTriangleCandidates() + detector.edgeEdgeCandidates(), 0u) << "step " << step;
    if (step < 2) {
      for (int substep = 0; substep < 10; ++substep) {
        const std::vector<Vec3> previous = x;
        detector.solve(&x, previous, inverse_masses, 0.0, h, substep, 10);
      }
    }
  }
  const Vec3 above_middle(0.5, 0.5, 0.25 * thickness);  // inside a triangle of the sheet (cells of 1/9 m)
  for (int substep = 0; substep < 10; ++substep) {
    const std::vector<Vec3> previous = x;
    if (substep == 3) x[0] = above_middle;
    detector.solve(&x, previous, inverse_masses, 0.0, h, substep, 10);
  }
  EXPECT_GT(detector.vertexTriangleCandidates(), 0u);
  EXPECT_NEAR(x[0].z(), thickness, 1e-12);
  EXPECT_EQ(x[0].head<2>(), above_middle.head<2>());  // no friction: pushed along the sheet's normal
}

// The wad's states, on positions set by the test (so the steps are exact on every compiler): a 16 x 16 sheet
// whose vertices all lie in a 1 cm ball runs out of the work bound at every step, so from its 16th step
// (after 15 steps over the bound) it is a wad with a thirty-second of the bound, and a probe with an eighth 3
// s of simulated time later (step 104 at 30 Hz) runs out too. Laid flat again (no candidates), it stays
// within the wad's bound, and after 15 such steps the full bound is back.
TEST(SelfCollisionBudget, AHeapIsAWadFromItsSixteenthStepOverTheBoundUntilFifteenStepsWithin) {
  GridSpec grid;
  grid.nx = grid.ny = 16;
  const ClothMesh mesh = makeGridMesh(grid);
  const MeshTopology topology(mesh);
  const std::size_t n = mesh.positions.size();
  const double thickness = 0.02, dt = 1.0 / 30.0, h = dt / 10.0;
  SelfCollision detector(mesh.triangles, topology, mesh.positions, thickness);
  std::vector<Vec3> heap(n);
  std::uint32_t state = 12345;  // a fixed LCG: the same heap on every standard library
  auto next = [&state] {
    state = state * 1664525u + 1013904223u;
    return (state >> 8) * (1.0 / 16777216.0) - 0.5;
  };
  for (Vec3& x : heap) x = Vec3(0.5, 0.5, 0.5) + 0.01 * Vec3(next(), next(), next());
  const std::vector<Vec3> velocities(n, Vec3::Zero());
  const std::vector<double> inverse_masses(n, 1.0);
  const std::size_t wad_candidates = n * 100 / 32 + 1, probe_candidates = n * 100 / 8 + 1;
  constexpr int kHeapSteps = 120, kSteps = 150;
  for (int s = 0; s < kSteps; ++s) {
    std::vector<Vec3> x = s < kHeapSteps ? heap : mesh.positions;
    detector.beginStep(x, velocities, inverse_masses, Vec3::Zero(), dt, thickness, 10);
    for (int substep = 0; substep < 10; ++substep) {
      const std::vector<Vec3> previous = x;
      detector.solve(&x, previous, inverse_masses, 0.0, h, substep, 10);
    }
    const bool wad = (s >= 15 && s < kHeapSteps + 15);
    ASSERT_EQ(detector.inWad(), wad) << "step " << s;
    EXPECT_EQ(detector.budgetRanOut(), s < kHeapSteps) << "step " << s;
    const std::size_t candidates = detector.vertexTriangleCandidates() + detector.edgeEdgeCandidates();
    if (!wad) {
      EXPECT_EQ(detector.budgetFraction(), 1.0) << "step " << s;
    } else if (s == 104) {  // the probe, which ran out: the wad's share of its candidates kept
      EXPECT_EQ(detector.budgetFraction(), 1.0 / 8.0);
      EXPECT_LE(candidates, wad_candidates);
    } else {
      EXPECT_EQ(detector.budgetFraction(), 1.0 / 32.0) << "step " << s;
      EXPECT_LE(candidates, wad_candidates) << "step " << s;
    }
    if (s == 14) {
      EXPECT_GT(candidates, probe_candidates) << "the heap does not fill the full bound";
    }
  }
}

// A wad in the solver: a 24 x 24 cloth hanging from two corners, whose four grasps (3 x 3 patches) pull it
// together and jerk it about, runs out of the work bound at every step (100 candidates per vertex). After 15
// such steps in a row it gets a thirty-second of the bound (an eighth in a probe every 3 s), and nothing in
// it is thrown away (the held levers, AHeldLeverMovesItsFreeEndAtMostFourCorrections).
TEST(SelfCollisionBudget, AClothCrushedByGraspsBecomesAWadWithAThirtySecondOfTheBound) {
  constexpr int kN = 24;
  GridSpec grid;
  grid.width = grid.height = 1.0;
  grid.nx = grid.ny = kN;
  grid.origin = Vec3(-0.5, 0.0, 1.5);
  grid.plane = GridPlane::kXZ;
  const ClothMesh mesh = makeGridMesh(grid);
  ClothSolver solver(mesh, SolverOptions{});
  solver.setObstacles({Obstacle::plane(Vec3::Zero(), Vec3::UnitZ(), 0.5)});
  solver.pin(0);
  solver.pin(kN - 1);
  const int anchors[4] = {6 * kN + 6, 6 * kN + 18, 18 * kN + 6, 18 * kN + 18};
  std::vector<GroupId> grasps;
  for (const int anchor : anchors) {
    std::vector<VertexIndex> patch;
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) patch.push_back(anchor + dj * kN + di);
    grasps.push_back(solver.addKinematicGroup(patch, Isometry3::Identity()));
  }
  const double dt = 1.0 / 30.0;
  constexpr int kSteps = 135;
  const std::size_t wad_candidates = mesh.positions.size() * 100 / 32 + 1;
  const std::size_t probe_candidates = mesh.positions.size() * 100 / 8 + 1;
  const SelfCollision& detector = *solver.selfCollision();
  int wad_from = -1, probes = 0;
  for (int s = 0; s < kSteps; ++s) {
    const double t = s * dt;
    for (std::size_t g = 0; g < grasps.size(); ++g) {
      // To a common point 0.8 m up within 0.5 s, jerked about it by 15 cm out of phase.
      const Vec3 rest = mesh.positions[anchors[g]];
      const double k = std::min(1.0, t / 0.5);
      const Vec3 jerk(std::sin(7.0 * t + 1.7 * g), std::sin(5.3 * t + 2.9 * g), std::sin(6.1 * t + 0.7 * g));
      Isometry3 pose = Isometry3::Identity();
      pose.translation() = k * (Vec3(0, 0, 0.8) + 0.15 * jerk - rest);
      solver.setGroupTarget(grasps[g], pose);
    }
    solver.step(dt);
    for (const Vec3& x : solver.positions()) ASSERT_LT(x.norm(), 5.0) << "step " << s;
    if (!detector.inWad()) {
      EXPECT_LT(wad_from, 0) << "step " << s << ": the crushed cloth stopped being a wad";
      continue;
    }
    if (wad_from < 0) {
      wad_from = s;
      EXPECT_GE(detector.stepsOverBudget(), 15) << "a wad after fewer steps over the bound than 15";
    }
    const std::size_t candidates = detector.vertexTriangleCandidates() + detector.edgeEdgeCandidates();
    if (detector.budgetFraction() == 1.0 / 32.0) {
      EXPECT_LE(candidates, wad_candidates) << "step " << s;
    } else {  // a probe: an eighth of the bound, and only the wad's share kept when it ran out
      EXPECT_EQ(detector.budgetFraction(), 1.0 / 8.0) << "step " << s;
      EXPECT_LE(candidates, detector.budgetRanOut() ? wad_candidates : probe_candidates) << "step " << s;
      ++probes;
    }
  }
  ASSERT_GE(wad_from, 0) << "the crushed cloth never became a wad";
  EXPECT_LT(wad_from, 45);
  EXPECT_EQ(probes, 1);
}

}  // namespace
}  // namespace sbd_cloth

// A grasp teleported by 10 m (node_extreme_grasp's first scenario, in the core): the cloth is flung through
// itself while its triangles are torn (stretched past 3x, outside self-collision), and when it snaps back its
// contacts would keep every edge that pierced a layer on its own side. With self-collision it does get through
// itself during the jump and ends untangled and unstretched (the untangling and the budget's back-off of
// docs/algorithm.md each sufficed here alone when this was written, each checked with the other disabled).
namespace {
struct TeleportRun {
  int most_intersecting_pairs = 0;  // over the steps after the jump
  int final_intersecting_pairs = 0;
  double final_max_stretch = 0.0;
};

TeleportRun teleportGrasp(bool self_collision, double jump = 10.0, int seconds_after = 5) {
  using namespace sbd_cloth;
  GridSpec grid;
  grid.width = grid.height = 0.5;
  grid.nx = grid.ny = 21;
  grid.origin = Vec3(0.0, 0.0, 1.0);
  grid.plane = GridPlane::kXZ;
  const ClothMesh mesh = makeGridMesh(grid);
  SolverOptions options;
  options.self_collision.enabled = self_collision;
  ClothSolver solver(mesh, options);
  std::vector<VertexIndex> top_row;
  for (int i = 0; i < grid.nx; ++i) top_row.push_back(i);
  Isometry3 hand = Isometry3::Identity();
  const GroupId grasp = solver.addKinematicGroup(top_row, hand);
  const double dt = 1.0 / 60.0;
  TeleportRun run;
  for (int step = 0; step < (1 + seconds_after) * 60; ++step) {
    if (step == 60) {
      hand.translation() = Vec3(jump, 0.0, 0.0);
      solver.setGroupTarget(grasp, hand);
    }
    run.final_max_stretch = solver.step(dt).max_stretch;
    if (step > 60) {
      run.final_intersecting_pairs = countSelfIntersections(solver.positions(), mesh.triangles).triangle_pairs;
      run.most_intersecting_pairs = std::max(run.most_intersecting_pairs, run.final_intersecting_pairs);
    }
  }
  return run;
}
}  // namespace

// Whether the last knots of the teleported cloth come apart is chaotic: over 42 jumps of 9.995-10.76 m, 9
// (and 11 with the held triangles at half weight in the rigidity) kept 2-36 of their 4,000-6,000 intersecting
// pairs for good, the others were untangled 1.4-2.8 s after the jump; with the stretch limit after the
// contacts the worst is 1,000-2,800 pairs (945 for one jump in the clang builds) and 1 of these 8 jumps keeps
// 77 (docs/results.md "self_collision"). One jump passing or not says little, so eight jumps: each goes
// through itself by far more than the remnant allowed, is left with at most 100 pairs, with the stretch
// bounded, and at least three quarters of them untangle completely within 3 s.
TEST(SelfCollisionUntangling, GraspTeleportedTenMetres) {
  int untangled = 0;
  for (int k = 0; k < 8; ++k) {
    const double jump = 10.0 + 0.125 * k;
    const TeleportRun with = teleportGrasp(true, jump, 3);
    EXPECT_GT(with.most_intersecting_pairs, 500)
        << jump << " m: the jump no longer puts the cloth through itself";
    EXPECT_LE(with.final_intersecting_pairs, 100) << jump << " m";
    EXPECT_LT(with.final_max_stretch, 1.2) << jump << " m";
    untangled += with.final_intersecting_pairs == 0;
  }
  EXPECT_GE(untangled, 6);
}
