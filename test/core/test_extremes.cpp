// Extreme inputs to the solver (hardening issue): teleported and overstretching grasps, huge gravity, tiny
// and huge cloths, a single triangle, refused options. The state must stay finite and bounded, and what can
// be checked physically (the load on the supports) must still come out right.
#include <gtest/gtest.h>
#include <sbd_cloth/core/cloth_solver.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace sbd_cloth {
namespace {

constexpr double kStep = 1.0 / 60.0;

ClothMesh grid(int n, double size, GridPlane plane = GridPlane::kXZ) {
  GridSpec spec;
  spec.nx = spec.ny = n;
  spec.width = spec.height = size;
  spec.plane = plane;
  return makeGridMesh(spec);
}

/// Every position and velocity finite, and no free vertex faster than the speed limit (`held` vertices move
/// as their holder does).
void expectSane(const ClothSolver& solver, const char* what, const std::vector<VertexIndex>& held = {}) {
  for (std::size_t v = 0; v < solver.positions().size(); ++v) {
    ASSERT_TRUE(solver.positions()[v].allFinite()) << what << ": vertex " << v;
    ASSERT_TRUE(solver.velocities()[v].allFinite()) << what << ": vertex " << v;
    if (std::find(held.begin(), held.end(), static_cast<VertexIndex>(v)) != held.end()) continue;
    ASSERT_LE(solver.velocities()[v].norm(), solver.options().max_speed * (1.0 + 1e-9))
        << what << ": vertex " << v;
  }
}

Isometry3 translation(double x, double y, double z) { return Isometry3(Eigen::Translation3d(x, y, z)); }

TEST(Extremes, GraspTeleportedTenMetresInOneStep) {
  ClothSolver solver(grid(20, 1.0), SolverOptions());
  const GroupId grasp = solver.addKinematicGroup({0}, Isometry3::Identity());
  for (int s = 0; s < 30; ++s) solver.step(kStep);
  solver.setGroupTarget(grasp, translation(10.0, 0.0, 0.0));
  for (int s = 0; s < 120; ++s) {
    solver.step(kStep);
    expectSane(solver, "after the teleport", solver.groupVertices(grasp));
  }
  // The grasped vertex is exactly at its new place, and the cloth followed it there, still in one piece.
  EXPECT_NEAR((solver.positions()[0] - Vec3(10.0, 0.0, 0.0)).norm(), 0.0, 1e-9);
  EXPECT_GT(solver.positions()[399].x(), 8.0);
  EXPECT_LT(solver.metrics().max_stretch, 3.0);
}

TEST(Extremes, TwoGraspsPullTheCornersTenTimesTheClothApart) {
  const int n = 20;
  ClothSolver solver(grid(n, 1.0), SolverOptions());
  const GroupId left = solver.addKinematicGroup({0}, Isometry3::Identity());
  const GroupId right = solver.addKinematicGroup({n - 1}, Isometry3::Identity());
  for (int s = 1; s <= 120; ++s) {
    // 10 m apart after 2 s, far beyond what the cloth can span.
    solver.setGroupTarget(left, translation(-5.0 * s / 120.0, 0.0, 0.0));
    solver.setGroupTarget(right, translation(5.0 * s / 120.0, 0.0, 0.0));
    solver.step(kStep);
    std::vector<VertexIndex> held = solver.groupVertices(left);
    held.insert(held.end(), solver.groupVertices(right).begin(), solver.groupVertices(right).end());
    expectSane(solver, "pulled apart", held);
  }
  EXPECT_NEAR(solver.positions()[n - 1].x() - solver.positions()[0].x(), 11.0, 1e-9);  // 1 m + 2 x 5 m
  // The cloth cannot hold together, but it stays finite, and the pull it reports points inwards.
  EXPECT_GT(solver.metrics().max_stretch, 2.0);
  EXPECT_GT(solver.groupForce(left).x(), 0.0);
  EXPECT_LT(solver.groupForce(right).x(), 0.0);
}

TEST(Extremes, GravityOfAThousandMetresPerSecondSquared) {
  SolverOptions options;
  options.gravity = Vec3(0, 0, -1000.0);
  const int n = 15;
  ClothSolver solver(grid(n, 1.0), options);
  solver.pin(0);
  solver.pin(n - 1);
  for (int s = 0; s < 180; ++s) {
    solver.step(kStep);
    expectSane(solver, "gravity 1000");
  }
  EXPECT_EQ(solver.metrics().recoveries, 0);
}

// The same hanging cloth at 1 um and at 100 m: finite, and at rest its supports carry its weight.
TEST(Extremes, TinyAndHugeClothsHangAndCarryTheirWeight) {
  for (double size : {1e-6, 100.0}) {
    SolverOptions options;
    options.bending.pin_ring = 0;
    const int n = 10;
    ClothSolver solver(grid(n, size), options);
    solver.pin(0);
    solver.pin(n - 1);
    const double seconds = size > 1.0 ? 40.0 : 3.0;  // a 100 m curtain swings slowly
    for (int s = 0; s < static_cast<int>(seconds / kStep); ++s) solver.step(kStep);
    expectSane(solver, size > 1.0 ? "100 m" : "1 um");
    const double weight = solver.totalMass() * 9.81;
    const double carried = -(solver.pinForce(0) + solver.pinForce(n - 1)).z();
    EXPECT_NEAR(carried, weight, 0.05 * weight) << "size " << size << " m";
  }
}

TEST(Extremes, ASingleTriangleSwingsFromItsPin) {
  const ClothMesh mesh = makeInlineMesh({0, 0, 0, 0.1, 0, 0, 0, 0.1, 0}, {0, 1, 2});
  for (BendingModel model : {BendingModel::kNone, BendingModel::kCrossover, BendingModel::kDihedral,
                             BendingModel::kIsometric, BendingModel::kAdaptive, BendingModel::kLod}) {
    SolverOptions options;
    options.bending.model = model;
    options.bending.pin_ring = 0;
    ClothSolver solver(mesh, options);
    solver.pin(0);
    for (int s = 0; s < 120; ++s) solver.step(kStep);
    expectSane(solver, bendingModelName(model));
    // One triangle has no interior edge and no vertex beyond ring 1: nothing to bend or connect.
    EXPECT_EQ(solver.bendingConstraintCount(), 0u) << bendingModelName(model);
    EXPECT_LT(solver.positions()[1].z(), -0.05) << bendingModelName(model);  // it swung down
    EXPECT_LT(solver.metrics().max_stretch, 1.05) << bendingModelName(model);
  }
}

TEST(Extremes, OptionsThatCannotRunAreRefusedWithTheirName) {
  SolverOptions options;
  options.substeps = 0;
  try {
    ClothSolver solver(grid(4, 1.0), options);
    ADD_FAILURE() << "zero substeps must be refused";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "solver options: substeps must be >= 1, got 0");
  }
  ClothSolver solver(grid(4, 1.0), SolverOptions());
  EXPECT_THROW(solver.step(0.0), std::invalid_argument);
  EXPECT_THROW(solver.step(-kStep), std::invalid_argument);
  EXPECT_THROW(solver.step(std::numeric_limits<double>::infinity()), std::invalid_argument);
  SolverOptions stiff = solver.options();
  stiff.gravity = Vec3(0, 0, std::nan(""));
  EXPECT_THROW(solver.setOptions(stiff), std::invalid_argument);
  EXPECT_TRUE(std::isfinite(solver.options().gravity.z()));  // the old options stay
}

}  // namespace
}  // namespace sbd_cloth
