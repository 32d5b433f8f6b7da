// Fold stops (fold_stops.h): a triangle folded past 90 degrees over all its neighbours is opened to 90; folded
// over one of them only (a hem, the end of a crease), or less, it is left alone.
#include <sbd_cloth/core/bending_kernels.h>
#include <sbd_cloth/core/fold_stops.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace sbd_cloth {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegree = kPi / 180.0;

// T = (a, b, c) with a boundary edge a-c and neighbours (b, a, d) across a-b and (c, b, e) across b-c.
const ClothMesh& fan() {
  static const ClothMesh mesh =
      makeInlineMesh({0, 0, 0, 1, 0, 0, 0, 1, 0, 0.5, -1, 0, 1, 1, 0}, {0, 1, 2, 1, 0, 3, 2, 1, 4});
  return mesh;
}

/// The fan with d folded by `fold_d` about a-b and e by `fold_e` about b-c (0 = flat, towards T's side).
std::vector<Vec3> folded(double fold_d, double fold_e) {
  std::vector<Vec3> x = fan().positions;
  x[3] = Vec3(0.5, -std::cos(fold_d), std::sin(fold_d));
  const Vec3 middle(0.5, 0.5, 0.0), away = Vec3(1, 1, 0).normalized();
  x[4] = middle + std::sqrt(0.5) * (std::cos(fold_e) * away + std::sin(fold_e) * Vec3::UnitZ());
  return x;
}

double hingeAngle(const EdgeStencil& hinge, const std::vector<Vec3>& x) {
  double angle = 0.0;
  Vec3 grad[4];
  EXPECT_TRUE(dihedralAngleGradients(hinge, x.data(), &angle, grad));
  return angle;
}

TEST(FoldStops, ATriangleFoldedOverBothNeighboursOpensToNinetyDegrees) {
  FoldStops stops(fan(), MeshTopology(fan()));
  ASSERT_EQ(stops.stops().size(), 3u);
  EXPECT_EQ(stops.stops()[0].hinge_count, 2);  // T
  EXPECT_EQ(stops.stops()[1].hinge_count, 0);  // its neighbours have one hinge each
  EXPECT_EQ(stops.stops()[2].hinge_count, 0);
  const double w[5] = {1.0, 1.0, 1.0, 1.0, 1.0};
  for (double degrees : {100.0, 150.0, 175.0}) {
    std::vector<Vec3> x = folded(degrees * kDegree, degrees * kDegree);
    for (int k = 0; k < 2; ++k) EXPECT_NEAR(hingeAngle(stops.stops()[0].hinges[k], x), degrees * kDegree, 1e-9);
    std::vector<Vec3> held(5, Vec3::Zero());
    for (int pass = 0; pass < 10; ++pass) stops.solve(x.data(), w, held.data());
    const double a0 = hingeAngle(stops.stops()[0].hinges[0], x), a1 = hingeAngle(stops.stops()[0].hinges[1], x);
    EXPECT_LE(std::min(a0, a1), 90.0 * kDegree + 1e-9) << degrees << " degrees: no longer flipped over both";
    EXPECT_LT(std::max(a0, a1), 105.0 * kDegree) << degrees;  // the other one may stay a little over
    EXPECT_GT(std::min(a0, a1), 80.0 * kDegree) << degrees << " degrees: opened to about 90, not flat";
  }
}

TEST(FoldStops, AHemOrALesserFoldIsLeftAlone) {
  FoldStops stops(fan(), MeshTopology(fan()));
  const double w[5] = {1.0, 1.0, 1.0, 1.0, 1.0};
  for (const auto& [fold_d, fold_e] : {std::pair{170.0, 0.0}, std::pair{0.0, 170.0}, std::pair{170.0, 89.0},
                                       std::pair{89.0, 89.0}, std::pair{45.0, 10.0}}) {
    std::vector<Vec3> x = folded(fold_d * kDegree, fold_e * kDegree);
    const std::vector<Vec3> before = x;
    std::vector<Vec3> held(5, Vec3::Zero());
    stops.solve(x.data(), w, held.data());
    for (int v = 0; v < 5; ++v) EXPECT_EQ(x[v], before[v]) << fold_d << " and " << fold_e << " degrees";
  }
}

TEST(FoldStops, HeldVerticesStayAndCarryTheImpulse) {
  FoldStops stops(fan(), MeshTopology(fan()));
  std::vector<Vec3> x = folded(150.0 * kDegree, 150.0 * kDegree);
  const Vec3 held_position = x[3];
  const double w[5] = {1.0, 1.0, 1.0, 0.0, 1.0};
  std::vector<Vec3> held(5, Vec3::Zero());
  stops.solve(x.data(), w, held.data());
  EXPECT_EQ(x[3], held_position);
  EXPECT_GT(held[3].norm(), 0.0);
}

TEST(FoldStops, EveryTriangleWithTwoOrThreeNeighboursHasAStop) {
  GridSpec grid;
  grid.nx = grid.ny = 6;
  const ClothMesh mesh = makeGridMesh(grid);
  const MeshTopology topology(mesh);
  const FoldStops stops(mesh, topology);
  ASSERT_EQ(stops.stops().size(), mesh.triangles.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& neighbours = topology.triangleNeighbours(t);
    const int count = 3 - static_cast<int>(std::count(neighbours.begin(), neighbours.end(), -1));
    EXPECT_EQ(stops.stops()[t].hinge_count, count >= 2 ? count : 0) << "triangle " << t;
  }
}

}  // namespace
}  // namespace sbd_cloth
