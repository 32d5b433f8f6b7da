// ClothSolver: physical outcomes (free fall, hanging drapes, pins, grasps, forces, contact, friction),
// independence of the time discretisation, robustness on degenerate states, determinism.
#include <gtest/gtest.h>
#include <oneapi/tbb/global_control.h>
#include <sbd_cloth/core/cloth_solver.h>
#include <sbd_cloth/core/topology.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <new>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "parallel.h"  // src/core: the solver's threads

// Counts heap allocations so a test can check that stepping allocates nothing. Every form of the ordinary
// operators is replaced, so that each allocation and its release go through the same malloc / free pair (the
// standard library's nothrow new in std::stable_sort met the replaced delete otherwise; AddressSanitizer
// reported the mismatch).
namespace {
std::atomic<long> allocation_count{0};
void* countedAllocation(std::size_t size) noexcept {
  ++allocation_count;
  return std::malloc(size == 0 ? 1 : size);
}
}  // namespace
void* operator new(std::size_t size) {
  if (void* p = countedAllocation(size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept { return countedAllocation(size); }
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept { return countedAllocation(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

namespace sbd_cloth {
namespace {

constexpr double kStep = 1.0 / 60.0;
constexpr double kGravity = 9.81;

ClothMesh hangingGrid(int n, double size = 1.0) {
  GridSpec spec;
  spec.nx = spec.ny = n;
  spec.width = spec.height = size;
  spec.plane = GridPlane::kXZ;
  spec.origin = Vec3(0, 0, 2);
  return makeGridMesh(spec);
}

void run(ClothSolver& solver, double seconds, double dt = kStep) {
  const int steps = static_cast<int>(std::lround(seconds / dt));
  for (int s = 0; s < steps; ++s) solver.step(dt);
}

/// Pins the two top corners of an n x n hanging grid and lets the cloth settle for 8 s.
void hangFromTopCornersAndSettle(ClothSolver& solver, int n, double dt = kStep) {
  solver.pin(0);
  solver.pin(n - 1);
  run(solver, 8.0, dt);
}

double maxDistance(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double distance = 0.0;
  for (std::size_t v = 0; v < a.size(); ++v) distance = std::max(distance, (a[v] - b[v]).norm());
  return distance;
}

TEST(SolverOptions, ValidateNamesEveryBadOption) {
  SolverOptions options;
  EXPECT_EQ(options.validate(), "");
  options.substeps = 0;
  options.areal_density = -1.0;
  options.stretch_compliance = std::nan("");
  EXPECT_EQ(options.validate(),
            "substeps must be >= 1, got 0\nareal_density must be > 0 kg/m^2, got -1\n"
            "stretch_compliance must be >= 0 m/N, got nan");
  EXPECT_THROW(ClothSolver(hangingGrid(3), options), std::invalid_argument);
}

TEST(ClothSolver, LumpedMassesAddUpToTheClothMass) {
  SolverOptions options;
  options.areal_density = 0.2;
  const ClothSolver solver(hangingGrid(7, 0.5), options);
  EXPECT_NEAR(solver.totalMass(), 0.2 * 0.25, 1e-12);
}

TEST(ClothSolver, FreeFallMatchesTheAnalyticPosition) {
  // No pins, no drag: the deformation damping preserves rigid motion, so the cloth falls freely.
  SolverOptions options;
  options.air_drag = 0.0;
  options.substeps = 10;
  ClothSolver solver(hangingGrid(6), options);
  const std::vector<Vec3> start = solver.positions();
  const double seconds = 1.0;
  run(solver, seconds);
  // Symplectic Euler with substep h gives z = z0 - g h^2 n (n + 1) / 2 after n substeps: the analytic
  // -g t^2 / 2 plus the integrator's first-order term -g h t / 2.
  const double h = kStep / options.substeps;
  const double n = seconds / h;
  for (std::size_t v = 0; v < start.size(); ++v) {
    const Vec3 fallen = solver.positions()[v] - start[v];
    EXPECT_NEAR(fallen.z(), -kGravity * h * h * n * (n + 1) / 2, 1e-9);
    EXPECT_NEAR(fallen.z(), -0.5 * kGravity * seconds * seconds, 0.5 * kGravity * h * seconds + 1e-9);
    EXPECT_NEAR(fallen.x(), 0.0, 1e-12);
    EXPECT_NEAR(fallen.y(), 0.0, 1e-12);
  }
  EXPECT_NEAR(solver.velocities()[0].z(), -kGravity * seconds, 1e-9);
}

TEST(ClothSolver, ClothPinnedAtTwoCornersComesToRestWithLittleStretch) {
  const int n = 10;
  ClothSolver solver(hangingGrid(n), SolverOptions());
  hangFromTopCornersAndSettle(solver, n);
  const StepMetrics& metrics = solver.metrics();
  EXPECT_LT(metrics.kinetic_energy, 1e-6);
  EXPECT_LT(metrics.max_stretch, 1.05);
  EXPECT_GT(metrics.max_stretch, 1.0);  // it does carry its weight
  EXPECT_EQ(metrics.degenerate_triangles, 0);
  EXPECT_FALSE(metrics.recovered);
  // The cloth hangs below its pins.
  for (const Vec3& p : solver.positions()) EXPECT_LE(p.z(), 2.0 + 1e-9);
}

TEST(ClothSolver, PinnedVertexDoesNotMoveAtAll) {
  const int n = 8;
  ClothSolver solver(hangingGrid(n), SolverOptions());
  const Vec3 corner = solver.positions()[n - 1];
  const Vec3 middle = solver.positions()[n / 2];
  solver.pin(n - 1);
  solver.pin(n / 2);
  for (int s = 0; s < 120; ++s) {
    solver.step(kStep);
    ASSERT_EQ(solver.positions()[n - 1], corner);
    ASSERT_EQ(solver.positions()[n / 2], middle);
  }
  EXPECT_TRUE(solver.isPinned(n - 1));
  // Unpinned, it falls with the rest.
  solver.unpin(n - 1);
  solver.unpin(n / 2);
  run(solver, 0.5);
  EXPECT_LT(solver.positions()[n - 1].z(), corner.z() - 0.5);
  EXPECT_FALSE(solver.isPinned(n - 1));
}

TEST(ClothSolver, StaticDrapeDoesNotDependOnSubstepsOrStepLength) {
  auto drape = [](int substeps, double dt) {
    const int n = 8;
    SolverOptions options;
    options.substeps = substeps;
    ClothSolver solver(hangingGrid(n), options);
    hangFromTopCornersAndSettle(solver, n, dt);
    EXPECT_LT(solver.metrics().kinetic_energy, 1e-6) << substeps << " substeps, dt " << dt;
    return solver.positions();
  };
  const std::vector<Vec3> reference = drape(10, kStep);
  EXPECT_LT(maxDistance(drape(20, kStep), reference), 0.003);
  EXPECT_LT(maxDistance(drape(10, kStep / 2), reference), 0.003);
}

/// Sum of pinForce() over the pinned vertices whose rest x is below (left) or above (right) the middle.
Vec3 patchForce(const ClothSolver& solver, bool left) {
  Vec3 force = Vec3::Zero();
  for (VertexIndex v : solver.pinnedVertices()) {
    if ((solver.positions()[v].x() < 0.5) == left) force += solver.pinForce(v);
  }
  return force;
}

TEST(ClothSolver, HangingClothPinForceEqualsItsWeight) {
  const int n = 10;
  for (int pin_ring : {0, 1}) {
    SolverOptions options;
    options.bending.pin_ring = pin_ring;
    ClothSolver solver(hangingGrid(n), options);
    hangFromTopCornersAndSettle(solver, n);
    const Vec3 left = patchForce(solver, true), right = patchForce(solver, false);
    const Vec3 total = left + right;
    const double weight = solver.totalMass() * kGravity;
    EXPECT_NEAR(total.z(), -weight, 0.01 * weight) << "pin ring " << pin_ring;
    EXPECT_NEAR(total.x(), 0.0, 0.01 * weight);
    EXPECT_NEAR(total.y(), 0.0, 0.01 * weight);
    // Symmetric drape: each corner carries half, pulled inwards. The alternating diagonals make the two
    // corner patches differ (one corner has a diagonal neighbour), which shifts a few percent of the load.
    EXPECT_NEAR(left.z(), right.z(), (pin_ring == 0 ? 0.01 : 0.05) * weight);
    EXPECT_GT(left.x(), 0.0);
    EXPECT_LT(right.x(), 0.0);
    // The pin ring decides how many vertices carry the load: the corner alone, or the corner and its
    // neighbours (2 at one top corner, 3 at the other, whose quad has its diagonal there).
    EXPECT_EQ(solver.pinnedVertices().size(), pin_ring == 0 ? 2u : 7u);
    EXPECT_EQ(solver.pinForce(n / 2), Vec3::Zero());
  }
}

/// The longest mesh edge over its rest length.
double worstStretch(const ClothSolver& solver, const ClothMesh& mesh, const MeshTopology& topology) {
  double worst = 0.0;
  for (const Edge& edge : topology.edges()) {
    worst = std::max(worst, (solver.positions()[edge.a] - solver.positions()[edge.b]).norm() /
                                (mesh.positions[edge.a] - mesh.positions[edge.b]).norm());
  }
  return worst;
}

// A membrane a thousand times softer than the default hangs more than 20 % long under its own weight, so the
// stretch limit (docs/algorithm.md "Stretch limit") holds it at rest: every edge ends at 1.2 times its rest
// length at most, measured from the positions, and the pins still carry the cloth's weight, since the limit's
// one-sided moves hand their reaction to the hold that anchors them.
TEST(ClothSolver, ASoftClothIsHeldAtTheStretchLimitAndItsPinsCarryItsWeight) {
  const int n = 10;
  SolverOptions options;
  options.stretch_compliance = 4.0;  // 1 N/m
  options.shear_compliance = 40.0;
  options.bending.spring_compliance = 0.1;
  options.self_collision.enabled = false;
  const ClothMesh mesh = hangingGrid(n);
  ClothSolver solver(mesh, options);
  hangFromTopCornersAndSettle(solver, n);
  const MeshTopology topology(mesh);
  const double worst = worstStretch(solver, mesh, topology);
  EXPECT_GT(worst, 1.19);  // the limit holds the cloth, not the membrane
  EXPECT_LE(worst, 1.2 + 1e-9);
  const double weight = solver.totalMass() * kGravity;
  const Vec3 total = patchForce(solver, true) + patchForce(solver, false);
  EXPECT_NEAR(total.z(), -weight, 0.02 * weight);

  // solver/stretch_limit is live: a lower limit holds the cloth at it (within 2 %: in a substep where the
  // sweeps from the two pins disagree, the mass-weighted pass leaves up to 1 % over), 0 lets it go.
  SolverOptions tighter = solver.options();
  tighter.stretch_limit = 1.1;
  solver.setOptions(tighter);
  run(solver, 0.5);
  EXPECT_LE(worstStretch(solver, mesh, topology), 1.1 * 1.02);
  EXPECT_GT(worstStretch(solver, mesh, topology), 1.09);
  SolverOptions off = solver.options();
  off.stretch_limit = 0.0;
  solver.setOptions(off);
  run(solver, 2.0);
  EXPECT_GT(worstStretch(solver, mesh, topology), 1.25);
}

// ~bending/spring_compliance is live for the batched springs too: a batch computes each compliance from the
// network's scale at every projection (spring_batch.h) instead of storing it, and the batches are not rebuilt
// when it changes. A membrane a thousand times softer than the default, with the stretch limit off, hangs
// more than twice its length on lod springs 10^5 times softer than the default; stiffening them live pulls
// it back to within 5 %.
TEST(ClothSolver, ALiveSpringComplianceActsOnTheBatchedSprings) {
  const int n = 10;
  SolverOptions options;
  options.stretch_compliance = 4.0;  // 1 N/m
  options.shear_compliance = 40.0;
  options.stretch_limit = 0.0;
  options.self_collision.enabled = false;
  options.bending.spring_compliance = 10.0;
  const ClothMesh mesh = hangingGrid(n);
  ClothSolver solver(mesh, options);
  hangFromTopCornersAndSettle(solver, n);
  const MeshTopology topology(mesh);
  EXPECT_GT(worstStretch(solver, mesh, topology), 2.0);
  // Most springs have two free ends (the others are the pins' tight springs), so they are solved in batches.
  std::size_t free_springs = 0;
  for (const SpringEnds& s : solver.springNetwork()->springs())
    free_springs += !solver.isPinned(s.a) && !solver.isPinned(s.b);
  EXPECT_GT(free_springs, solver.springNetwork()->springs().size() / 2);
  SolverOptions stiff = solver.options();
  stiff.bending.spring_compliance = 1e-6;
  solver.setOptions(stiff);
  run(solver, 8.0);
  EXPECT_LT(worstStretch(solver, mesh, topology), 1.05);
}

// Two grasps that pull a cloth's top corners 1.5 m apart ask for more than the limit allows between them: the
// sweep from each hold would make its half rigid and leave the whole extension to the seam where the halves
// meet (35 edges at up to 9.9 times their rest length). The limit falls back to the mass-weighted pass there,
// and the stretch spreads over the cloth (187 edges past 1.2, none past 2.2).
TEST(ClothSolver, TwoGraspsPullingPastTheStretchLimitSpreadTheStretchInsteadOfTearingASeam) {
  const int n = 25;
  SolverOptions options;
  options.self_collision.enabled = false;
  const ClothMesh mesh = hangingGrid(n);
  ClothSolver solver(mesh, options);
  const GroupId left = solver.addKinematicGroup({0}, Isometry3::Identity());
  const GroupId right = solver.addKinematicGroup({n - 1}, Isometry3::Identity());
  for (int step = 0; step < 120; ++step) {
    const double out = std::min(1.0, step / 60.0) * 0.25;  // 0.25 m each way over 1 s, then held
    Isometry3 pose = Isometry3::Identity();
    pose.translation() = Vec3(-out, 0.0, 0.0);
    solver.setGroupTarget(left, pose);
    pose.translation() = Vec3(out, 0.0, 0.0);
    solver.setGroupTarget(right, pose);
    solver.step(kStep);
  }
  const MeshTopology topology(mesh);
  double worst = 0.0;
  int past_limit = 0;
  for (const Edge& edge : topology.edges()) {
    const double stretch = (solver.positions()[edge.a] - solver.positions()[edge.b]).norm() /
                           (mesh.positions[edge.a] - mesh.positions[edge.b]).norm();
    worst = std::max(worst, stretch);
    past_limit += stretch > 1.2 + 1e-6 ? 1 : 0;
  }
  EXPECT_LT(worst, 3.0);
  EXPECT_GT(past_limit, 100);
  EXPECT_GT(solver.groupForce(left).x(), 0.0);  // both pulled inwards
  EXPECT_LT(solver.groupForce(right).x(), 0.0);
}

TEST(ClothSolver, KinematicGroupMovesItsVerticesExactlyAndReportsTheLoad) {
  const int n = 8;
  ClothSolver solver(hangingGrid(n), SolverOptions());
  const std::vector<VertexIndex> grasped = {0, 1, n - 2, n - 1};
  const Isometry3 start = Isometry3(Eigen::Translation3d(0.5, 0, 2));
  const GroupId group = solver.addKinematicGroup(grasped, start);
  const std::vector<Vec3> initial = solver.positions();
  // Lift by 0.3 m and turn 30 degrees about z, over one second.
  const Isometry3 end = Eigen::Translation3d(0.5, 0, 2.3) * Eigen::AngleAxisd(M_PI / 6, Vec3::UnitZ());
  const int steps = 60;
  for (int s = 1; s <= steps; ++s) {
    const Isometry3 target = Eigen::Translation3d((1.0 - s / double(steps)) * start.translation() +
                                                  (s / double(steps)) * end.translation()) *
                             Eigen::AngleAxisd(M_PI / 6 * s / steps, Vec3::UnitZ());
    solver.setGroupTarget(group, target);
    solver.step(kStep);
    for (VertexIndex v : grasped) {
      ASSERT_LT((solver.positions()[v] - target * (start.inverse() * initial[v])).norm(), 1e-12);
    }
  }
  run(solver, 6.0);  // hold still and let it settle
  const double weight = solver.totalMass() * kGravity;
  EXPECT_NEAR(solver.groupForce(group).z(), -weight, 0.01 * weight);
  // Released, the grasped vertices fall.
  solver.removeKinematicGroup(group);
  run(solver, 0.5);
  EXPECT_LT(solver.positions()[0].z(), 2.3 - 0.5);
  EXPECT_THROW(solver.groupForce(group), std::invalid_argument);
}

TEST(ClothSolver, AttachmentsRejectBadRequests) {
  SolverOptions options;
  options.bending.pin_ring = 0;  // vertex by vertex
  ClothSolver solver(hangingGrid(4), options);
  EXPECT_THROW(solver.pin(16), std::out_of_range);
  EXPECT_THROW(solver.pin(-1), std::out_of_range);
  const GroupId group = solver.addKinematicGroup({0, 1}, Isometry3::Identity());
  try {
    solver.pin(1);
    ADD_FAILURE() << "pinning a grasped vertex must throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "vertex 1 is held by kinematic group 0; remove the group before pinning it");
  }
  solver.pin(5);
  try {
    solver.addKinematicGroup({4, 5}, Isometry3::Identity());
    ADD_FAILURE() << "grasping a pinned vertex must throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "kinematic group: vertex 5 is pinned");
  }
  EXPECT_THROW(solver.addKinematicGroup({}, Isometry3::Identity()), std::invalid_argument);
  EXPECT_THROW(solver.addKinematicGroup({6, 6}, Isometry3::Identity()), std::invalid_argument);
  Isometry3 bad = Isometry3::Identity();
  bad.translation().x() = std::nan("");
  EXPECT_THROW(solver.setGroupTarget(group, bad), std::invalid_argument);
  EXPECT_THROW(solver.setGroupTarget(group + 1, Isometry3::Identity()), std::invalid_argument);
  EXPECT_THROW(solver.step(0.0), std::invalid_argument);
  EXPECT_THROW(solver.step(std::nan("")), std::invalid_argument);
  EXPECT_THROW(solver.setPositions(std::vector<Vec3>(3, Vec3::Zero())), std::invalid_argument);
  // Nothing above changed the state: the solver still steps.
  EXPECT_NO_THROW(solver.step(kStep));
}

TEST(ClothSolver, ClothDroppedOnATableStaysAboveIt) {
  GridSpec spec;
  spec.nx = spec.ny = 10;
  spec.origin = Vec3(-0.5, -0.5, 0.2);
  ClothSolver solver(makeGridMesh(spec), SolverOptions());
  solver.setObstacles({Obstacle::plane(Vec3::Zero(), Vec3::UnitZ())});
  const double thickness = solver.options().collision_thickness;
  for (int s = 0; s < 120; ++s) {
    solver.step(kStep);
    for (const Vec3& p : solver.positions()) ASSERT_GE(p.z(), thickness - 1e-9);
  }
  // It landed and lies flat on the table.
  for (const Vec3& p : solver.positions()) EXPECT_LT(p.z(), thickness + 1e-3);
}

TEST(ClothSolver, ClothDrapedOverASphereStaysOutsideIt) {
  GridSpec spec;
  spec.nx = spec.ny = 16;
  spec.origin = Vec3(-0.5, -0.5, 0.4);
  ClothSolver solver(makeGridMesh(spec), SolverOptions());
  const Obstacle ball = Obstacle::sphere(Vec3::Zero(), 0.3);
  solver.setObstacles({ball});
  run(solver, 1.5);
  Vec3 normal;
  for (const Vec3& p : solver.positions())
    EXPECT_GE(signedDistance(ball, p, &normal), solver.options().collision_thickness - 1e-9);
  // The middle rests on top of the ball, the corners hang below its equator.
  EXPECT_NEAR(solver.positions()[8 * 16 + 8].z(), 0.3 + solver.options().collision_thickness, 0.01);
  EXPECT_LT(solver.positions()[0].z(), 0.0);
}

// A small free triangle resting on a plane tilted by `degrees` about x, with Coulomb coefficient 0.5
// (friction angle 26.6 degrees); returns how far it slid down in one second.
double slideOnSlope(double degrees) {
  const double angle = degrees * M_PI / 180.0;
  const Vec3 normal(0, -std::sin(angle), std::cos(angle));
  const Vec3 downhill(0, -std::cos(angle), -std::sin(angle));
  SolverOptions options;
  options.deformation_damping = 0.0;
  options.air_drag = 0.0;
  const Vec3 across = Vec3::UnitX();
  const Vec3 up_slope = -downhill;
  const Vec3 base = options.collision_thickness * normal;
  std::vector<double> vertices;
  for (const Vec3& p : {base, Vec3(base + 0.05 * across), Vec3(base + 0.05 * up_slope)}) {
    vertices.insert(vertices.end(), {p.x(), p.y(), p.z()});
  }
  ClothSolver solver(makeInlineMesh(vertices, {0, 1, 2}), options);
  solver.setObstacles({Obstacle::plane(Vec3::Zero(), normal, 0.5)});
  const Vec3 start = solver.positions()[0];
  run(solver, 1.0);
  return (solver.positions()[0] - start).dot(downhill);
}

TEST(ClothSolver, VertexOnASlopeSlidesOnlyBeyondTheFrictionAngle) {
  EXPECT_LT(std::abs(slideOnSlope(20.0)), 1e-6);
  EXPECT_LT(std::abs(slideOnSlope(25.0)), 1e-6);
  // Beyond it, Coulomb sliding: s = g (sin a - mu cos a) t^2 / 2 (first order in the substep).
  const double angle = 35.0 * M_PI / 180.0;
  const double expected = 0.5 * kGravity * (std::sin(angle) - 0.5 * std::cos(angle));
  EXPECT_NEAR(slideOnSlope(35.0), expected, 0.03 * expected);
}

TEST(ClothSolver, DegenerateStatesNeverProduceNaN) {
  const int n = 6;
  ClothSolver solver(hangingGrid(n), SolverOptions());
  solver.pin(0);
  // Every vertex at one point: all triangles collapsed, all gradients zero.
  solver.setPositions(std::vector<Vec3>(n * n, Vec3(0, 0, 2)));
  run(solver, 0.5);
  for (const Vec3& p : solver.positions()) ASSERT_TRUE(p.allFinite());
  // Every other row flipped through the plane: inverted triangles.
  std::vector<Vec3> folded = hangingGrid(n).positions;
  for (int v = 0; v < n * n; v += 2) folded[v].y() = (v % 3 == 0 ? 1.0 : -1.0) * 0.05;
  for (int v = 0; v < n; ++v) folded[v] = hangingGrid(n).positions[v];
  solver.setPositions(folded);
  run(solver, 1.0);
  for (const Vec3& p : solver.positions()) ASSERT_TRUE(p.allFinite());
  EXPECT_FALSE(solver.metrics().recovered);
}

TEST(ClothSolver, NonFiniteStepIsRolledBackAndReported) {
  // Gravity of 1e300 m/s^2 against a pin: the strain of the edges at the pin overflows within the first
  // step; the solver must restore the last finite state.
  SolverOptions options;
  options.gravity = Vec3(0, 0, -1e300);
  ClothSolver solver(hangingGrid(4), options);
  solver.pin(0);
  const std::vector<Vec3> start = solver.positions();
  const StepMetrics& metrics = solver.step(kStep);
  EXPECT_TRUE(metrics.recovered);
  EXPECT_EQ(metrics.recoveries, 1);
  EXPECT_EQ(solver.positions(), start);
  for (const Vec3& v : solver.velocities()) EXPECT_EQ(v, Vec3::Zero());
}

// The stage list of constraint_stage.h: bending first, the strain triangles last among the iterated stages,
// the fold stops, self-collision, the stretch limit and then the obstacle contacts once per substep after
// them; counts come from the stages.
TEST(ClothSolver, StagesRunInTheDocumentedOrder) {
  const std::vector<std::string> after = {"bending rigidity", "strain triangles", "fold stops",
                                          "self-collision",   "stretch limit",    "obstacle contacts"};
  auto with = [&](const char* bending) {
    std::vector<std::string> names{bending};
    names.insert(names.end(), after.begin(), after.end());
    return names;
  };
  const std::pair<BendingModel, std::vector<std::string>> expected[] = {
      {BendingModel::kLod, with("lod springs")},     {BendingModel::kCrossover, with("crossover springs")},
      {BendingModel::kDihedral, with("dihedral")},   {BendingModel::kIsometric, with("isometric")},
      {BendingModel::kNone, after},
  };
  for (const auto& [model, names] : expected) {
    SolverOptions options;
    options.bending.model = model;
    ClothSolver solver(hangingGrid(8), options);
    std::vector<std::string> actual;
    std::size_t bending = 0;
    for (const ConstraintStage* stage : solver.stages()) {
      actual.emplace_back(stage->name());
      // The bending model's stages come before the rigidity (which bendingConstraintCount() leaves out).
      if (actual.size() < names.size() - 5) bending += stage->constraintCount();
      EXPECT_EQ(stage->phase() == StagePhase::kAfterIterations,
                actual.back() == "stretch limit" || actual.back() == "fold stops" ||
                    actual.back() == "self-collision" || actual.back() == "obstacle contacts");
    }
    EXPECT_EQ(actual, names) << bendingModelName(model);
    EXPECT_EQ(bending, solver.bendingConstraintCount()) << bendingModelName(model);
    EXPECT_EQ(solver.stages()[names.size() - 5]->constraintCount(), solver.constraintCount());
  }
}

TEST(ClothSolver, SameInputsGiveBitIdenticalStates) {
  auto simulate = [] {
    const int n = 12;
    SolverOptions options;
    options.strain_damping = 0.01;
    ClothSolver solver(hangingGrid(n), options);
    solver.pin(0);
    const GroupId group = solver.addKinematicGroup({n - 1}, Isometry3::Identity());
    solver.setObstacles(
        {Obstacle::sphere(Vec3(0.5, 0.2, 1.2), 0.2), Obstacle::plane(Vec3(0, 0, 0.9), Vec3::UnitZ())});
    for (int s = 0; s < 90; ++s) {
      solver.setGroupTarget(group, Isometry3(Eigen::Translation3d(0.0, 0.3 * s / 90.0, -0.2 * s / 90.0)));
      solver.step(kStep);
    }
    return solver.positions();
  };
  const std::vector<Vec3> first = simulate();
  const std::vector<Vec3> second = simulate();
  ASSERT_EQ(first.size(), second.size());
  EXPECT_EQ(std::memcmp(first.data(), second.data(), first.size() * sizeof(Vec3)), 0);
}

// The colours and per-vertex loops are split into chunks of a fixed size and the damping sums are added chunk
// by chunk in order: 1, 2 and 3 threads give the same bits, with pins, a moving grasp (tight springs added
// and removed, the spring colouring rebuilt), obstacles, damping and several iterations; and with the
// implicit rigidity (two substeps are far too few for the explicit step on this mesh), whose conjugate
// gradients sum their dot products in fixed chunks, across holds that change its matrix.
TEST(ClothSolver, EveryThreadCountGivesBitIdenticalStates) {
  struct Run {
    int iterations;
    bool implicit_rigidity;
  };
  for (const Run run : {Run{1, false}, Run{2, false}, Run{1, true}}) {
    const int iterations = run.iterations;
    auto simulate = [iterations, run](int threads) {
      const int n = 48;  // 2304 vertices: two vertex chunks, several batch chunks per colour
      SolverOptions options;
      options.threads = threads;
      options.iterations = iterations;
      options.strain_damping = iterations > 1 ? 0.01 : 0.0;
      // Self-collision (the default) in the first run only: the stage is part of what must be identical for
      // every thread count, and the draped cloth's contacts make it most of this test's time.
      options.self_collision.enabled = iterations == 1 && !run.implicit_rigidity;
      if (run.implicit_rigidity) {
        options.implicit_rigidity = true;
        options.substeps = 2;
      }
      ClothSolver solver(hangingGrid(n), options);
      EXPECT_EQ(solver.threadCount(), threads);
      solver.pin(0);
      const GroupId group = solver.addKinematicGroup({n - 1}, Isometry3::Identity());
      solver.setObstacles(
          {Obstacle::sphere(Vec3(0.5, 0.2, 1.2), 0.2), Obstacle::plane(Vec3(0, 0, 0.9), Vec3::UnitZ())});
      long rigidity_iterations = 0;
      for (int s = 0; s < 40; ++s) {
        if (s == 13) solver.pin(n * (n - 1));
        if (s == 26) solver.unpin(n * (n - 1));
        solver.setGroupTarget(group, Isometry3(Eigen::Translation3d(0.0, 0.3 * s / 40.0, -0.2 * s / 40.0)));
        rigidity_iterations += solver.step(kStep).rigidity_iterations;
      }
      EXPECT_FALSE(solver.metrics().recovered);
      // The implicit step ran, more than once a substep; the explicit one otherwise.
      if (run.implicit_rigidity)
        EXPECT_GT(rigidity_iterations, 40 * options.substeps);
      else
        EXPECT_EQ(rigidity_iterations, 0);
      return std::make_pair(solver.positions(), solver.groupForce(group));
    };
    const auto one = simulate(1);
    for (const int threads : {2, 3}) {
      const auto other = simulate(threads);
      ASSERT_EQ(one.first.size(), other.first.size());
      EXPECT_EQ(std::memcmp(one.first.data(), other.first.data(), one.first.size() * sizeof(Vec3)), 0)
          << threads << " threads, " << iterations << " iteration(s)"
          << (run.implicit_rigidity ? ", implicit rigidity" : "");
      EXPECT_EQ(std::memcmp(one.second.data(), other.second.data(), sizeof(Vec3)), 0);
    }
  }
  SolverOptions options;
  options.threads = -1;
  EXPECT_EQ(options.validate(), "threads must be >= 0 (0 = all cores), got -1");
}

// The stages whose tests run on the threads only when there are several (the fold stops' first test, the
// stretch limit's edge tests and the sweep that then visits only the vertices that can move; the rigidity's
// lane copy) must give the bits of their one-thread loops. A flat cloth falling from a corner folds at the
// pin's patch (the stops open) and, with a limit of 1.02, pulls edges past it in every substep of the swing.
TEST(ClothSolver, FoldStopsAndStretchLimitGiveTheSameBitsOnEveryThreadCount) {
  auto simulate = [](int threads) {
    const int n = 30;
    GridSpec grid;
    grid.nx = grid.ny = n;
    grid.plane = GridPlane::kXY;
    SolverOptions options;
    options.threads = threads;
    options.self_collision.enabled = false;  // fold stops everywhere
    options.stretch_limit = 1.02;
    ClothSolver solver(makeGridMesh(grid), options);
    solver.pin(0);
    double worst_stretch = 0.0;
    for (int s = 0; s < 60; ++s) {
      solver.step(kStep);
      worst_stretch = std::max(worst_stretch, solver.metrics().max_stretch);
    }
    EXPECT_FALSE(solver.metrics().recovered);
    // The limit acted: the swing stretches edges to it and no further than its one pass leaves.
    EXPECT_GT(worst_stretch, 1.02);
    EXPECT_EQ(solver.metrics().degenerate_triangles, 0);
    return solver.positions();
  };
  const std::vector<Vec3> one = simulate(1);
  for (const int threads : {2, 3}) {
    const std::vector<Vec3> other = simulate(threads);
    ASSERT_EQ(one.size(), other.size());
    EXPECT_EQ(std::memcmp(one.data(), other.data(), one.size() * sizeof(Vec3)), 0) << threads << " threads";
  }
}

// The colour sweep on several threads (TbbChunks::forColours(), the springs' and strain triangles'
// Gauss-Seidel order): every item exactly once, in the parts of its own colour, and no part of a colour
// before every part of the colours before it has ended, empty colours included; also when TBB may run one
// thread in all, so that no worker ever joins the sweep and the calling thread has to take every part.
TEST(TbbChunks, AColourSweepRunsEveryItemOnceAndTheColoursOneAfterAnother) {
  const std::vector<std::size_t> colour_begin = {0, 300, 300, 301, 1000, 1000, 1500, 1501};
  const std::size_t colours = colour_begin.size() - 1, items = colour_begin.back();
  auto sweep = [&](const TbbChunks& chunks, const char* what) {
    for (int repeat = 0; repeat < 50; ++repeat) {
      std::vector<std::atomic<int>> visits(items);
      std::vector<std::atomic<std::size_t>> finished(colours);  // items of each colour done
      std::atomic<int> early{0}, outside{0};
      chunks.forColours(colour_begin.data(), colours, 16,
                        [&](std::size_t c, std::size_t begin, std::size_t end) {
                          for (std::size_t earlier = 0; earlier < c; ++earlier) {
                            if (finished[earlier].load() != colour_begin[earlier + 1] - colour_begin[earlier])
                              ++early;
                          }
                          if (begin < colour_begin[c] || end > colour_begin[c + 1] || !(begin < end))
                            ++outside;
                          double work = 0.0;  // long enough for a colour's parts to overlap on two threads
                          for (std::size_t i = begin; i < end; ++i) {
                            for (int k = 0; k < 200; ++k) work += std::sqrt(static_cast<double>(i + k));
                            ++visits[i];
                          }
                          if (!(work > 0.0)) ++outside;
                          finished[c] += end - begin;
                        });
      ASSERT_EQ(early.load(), 0) << what;
      ASSERT_EQ(outside.load(), 0) << what;
      for (std::size_t i = 0; i < items; ++i) ASSERT_EQ(visits[i].load(), 1) << what << ", item " << i;
    }
  };
  sweep(TbbChunks(2), "2 threads");
  sweep(TbbChunks(3), "3 threads");
  sweep(TbbChunks(8), "8 threads");  // more threads than cores: waits for parts whose thread is not running
  sweep(TbbChunks(1), "1 thread");
  const oneapi::tbb::global_control one_thread(oneapi::tbb::global_control::max_allowed_parallelism, 1);
  sweep(TbbChunks(2), "2 threads, TBB limited to one");
}

TEST(ClothSolver, SteppingAllocatesNothing) {
  const int n = 12;
  for (bool normalized : {false, true}) {
    SolverOptions options;
    options.normalize_stretch = normalized;
    options.iterations = normalized ? 2 : 1;
    ClothSolver solver(hangingGrid(n), options);
    solver.pin(0);
    const GroupId group = solver.addKinematicGroup({n - 1}, Isometry3::Identity());
    solver.setObstacles({Obstacle::sphere(Vec3(0.5, 0.1, 1.5), 0.2)});
    solver.step(kStep);
    const long before = allocation_count.load();
    for (int s = 0; s < 30; ++s) {
      solver.setGroupTarget(group, Isometry3(Eigen::Translation3d(0.0, 0.01 * s, 0.0)));
      solver.step(kStep);
    }
    EXPECT_EQ(allocation_count.load() - before, 0) << "normalized " << normalized;
  }
}

// A vertex thrown 100 m away is pulled back by its triangles within one substep: without the speed limit it
// would leave with about 100 m / h = 60 km/s and pump that energy into the cloth.
TEST(ClothSolver, SpeedLimitBoundsAThrownVertex) {
  SolverOptions options;
  options.bending.model = BendingModel::kNone;
  ClothSolver solver(hangingGrid(6), options);
  std::vector<Vec3> positions = solver.positions();
  positions[14].x() += 100.0;
  solver.setPositions(positions);
  for (int s = 0; s < 10; ++s) {
    solver.step(kStep);
    for (const Vec3& v : solver.velocities()) ASSERT_LE(v.norm(), options.max_speed * (1.0 + 1e-12));
  }
  EXPECT_FALSE(solver.metrics().recovered);
  options.max_speed = 0.0;
  EXPECT_EQ(options.validate(), "max_speed must be > 0 m/s, got 0");
}

// 1 would forbid any stretch at all; 0 switches the limit off.
TEST(SolverOptions, StretchLimitIsAboveOneOrZero) {
  SolverOptions options;
  for (const double limit : {1.0, 0.5, -1.0, std::numeric_limits<double>::infinity()}) {
    options.stretch_limit = limit;
    std::ostringstream expected;
    expected << "stretch_limit must be > 1 (times the rest length) or 0 (off), got " << limit;
    EXPECT_EQ(options.validate(), expected.str());
  }
  for (const double limit : {0.0, 1.05, 1.2, 3.0}) {
    options.stretch_limit = limit;
    EXPECT_EQ(options.validate(), "") << limit;
  }
}

TEST(ClothSolver, NormalisedVariantsHangToo) {
  const int n = 10;
  SolverOptions options;
  options.normalize_stretch = options.normalize_shear = true;
  ClothSolver solver(hangingGrid(n), options);
  hangFromTopCornersAndSettle(solver, n);
  EXPECT_LT(solver.metrics().kinetic_energy, 1e-6);
  EXPECT_LT(solver.metrics().max_stretch, 1.05);
  const double weight = solver.totalMass() * kGravity;
  EXPECT_NEAR((patchForce(solver, true) + patchForce(solver, false)).z(), -weight, 0.01 * weight);
}

}  // namespace
}  // namespace sbd_cloth
