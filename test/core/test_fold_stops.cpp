// Fold stops (fold_stops.h): a triangle folded past 90 degrees over all its neighbours gets its least folded
// hinge opened to 85; folded over one of them only (a hem, the end of a crease), or less, it is left alone. And
// the outcome in the solver: a cloth falling from a corner pin flips no triangle at any step.
#include <gtest/gtest.h>
#include <sbd_cloth/core/bending_kernels.h>
#include <sbd_cloth/core/cloth_solver.h>
#include <sbd_cloth/core/fold_stops.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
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

TEST(FoldStops, ATriangleFoldedOverBothNeighboursOpensItsLeastFoldedHinge) {
  FoldStops stops(fan(), MeshTopology(fan()));
  ASSERT_EQ(stops.stops().size(), 3u);
  EXPECT_EQ(stops.stops()[0].hinge_count, 2);  // T
  EXPECT_EQ(stops.stops()[1].hinge_count, 0);  // its neighbours have one hinge each
  EXPECT_EQ(stops.stops()[2].hinge_count, 0);
  const double w[5] = {1.0, 1.0, 1.0, 1.0, 1.0};
  for (const auto& [fold_d, fold_e] : {std::pair{100.0, 100.0}, std::pair{150.0, 120.0},
                                       std::pair{120.0, 175.0}, std::pair{175.0, 175.0}}) {
    std::vector<Vec3> x = folded(fold_d * kDegree, fold_e * kDegree);
    EXPECT_NEAR(hingeAngle(stops.hinge(0, 0), x), fold_d * kDegree, 1e-9);
    EXPECT_NEAR(hingeAngle(stops.hinge(0, 1), x), fold_e * kDegree, 1e-9);
    std::vector<Vec3> held(5, Vec3::Zero());
    stops.solve(x.data(), w, held.data());
    const double a0 = hingeAngle(stops.hinge(0, 0), x), a1 = hingeAngle(stops.hinge(0, 1), x);
    const std::string label = std::to_string(fold_d) + " and " + std::to_string(fold_e) + " degrees";
    // No longer flipped over both, opened to about 85 degrees, not flat; the more folded hinge stays folded.
    EXPECT_LT(std::min(a0, a1), 90.0 * kDegree) << label;
    EXPECT_GT(std::min(a0, a1), 75.0 * kDegree) << label;
    EXPECT_GT(std::max(a0, a1), 90.0 * kDegree) << label;
    const Vec3 n = (x[1] - x[0]).cross(x[2] - x[0]);
    const Vec3 nd = (x[0] - x[1]).cross(x[3] - x[1]), ne = (x[1] - x[2]).cross(x[4] - x[2]);
    EXPECT_FALSE(n.dot(nd) < 0.0 && n.dot(ne) < 0.0) << label << ": the normals point against both neighbours";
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

// The stops keep only the neighbours and find each hinge again from the two triangles; the dihedral angle's
// sign depends on the order of its four vertices, so each must be the stencil interiorEdgeStencils() gives
// that edge (the one the dihedral model and the stops were written against). On a grid and on the irregular
// disc (valences 5 to 7, triangles in every orientation).
TEST(FoldStops, EachHingeIsTheEdgeStencilOfTheSharedEdge) {
  GridSpec grid;
  grid.nx = grid.ny = 7;
  for (const ClothMesh& mesh : {makeGridMesh(grid), loadObjMesh(SBD_CLOTH_TEST_DATA "/disc.obj")}) {
    const MeshTopology topology(mesh);
    const FoldStops stops(mesh, topology);
    std::vector<EdgeStencil> stencils = interiorEdgeStencils(mesh, topology);
    const auto by_edge = [](const EdgeStencil& l, const EdgeStencil& r) {
      return std::make_pair(l.e0, l.e1) < std::make_pair(r.e0, r.e1);
    };
    std::sort(stencils.begin(), stencils.end(), by_edge);
    int hinges = 0;
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
      for (int k = 0; k < stops.stops()[t].hinge_count; ++k) {
        const EdgeStencil hinge = stops.hinge(static_cast<int>(t), k);
        const auto found = std::lower_bound(stencils.begin(), stencils.end(), hinge, by_edge);
        ASSERT_TRUE(found != stencils.end() && found->e0 == hinge.e0 && found->e1 == hinge.e1)
            << "triangle " << t << " hinge " << k << ": no interior edge " << hinge.e0 << "-" << hinge.e1;
        EXPECT_EQ(found->o0, hinge.o0) << "triangle " << t << " hinge " << k;
        EXPECT_EQ(found->o1, hinge.o1) << "triangle " << t << " hinge " << k;
        ++hinges;
      }
    }
    // Every interior edge between two triangles with stops is a hinge of both.
    EXPECT_GT(hinges, static_cast<int>(stencils.size()));
  }
}

// hang_corner (docs/results.md): a 1 m cloth lying flat, pinned at one corner, falls and swings down at the
// default options but without self-collision, as the hang_corner experiment measures it (with it, the 50 x 50
// cloth swinging through its own folds had 1 flipped triangle at step 50, and its far corner was still 0.61 m
// high after 2 s). Before the stops ran after the iterations (and opened the least folded hinge), 1-3
// triangles were flipped at the worst step: at the pin patch's rim and on the free edge.
/// A grid lying flat at 1 m, pinned at one corner, without self-collision, falls for 2 s: the worst count of
/// flipped or collapsed triangles over its steps (and the step), the worst edge stretch (length over rest
/// length, from the positions after each step), and whether it fell (far corner 0.5 m down).
struct CornerFall {
  int worst = 0, worst_step = -1;
  double worst_stretch = 0.0;
  bool fell = false;
};
CornerFall fallFromACorner(int n) {
  GridSpec grid;
  grid.nx = grid.ny = n;
  grid.origin = Vec3(0, 0, 1);
  const ClothMesh mesh = makeGridMesh(grid);
  SolverOptions options;
  options.self_collision.enabled = false;
  ClothSolver solver(mesh, options);
  solver.pin(0);
  const MeshTopology topology(mesh);
  CornerFall fall;
  for (int step = 0; step < 120; ++step) {  // 2 s at 60 Hz
    const int degenerate = solver.step(1.0 / 60.0).degenerate_triangles;
    if (degenerate > fall.worst) {
      fall.worst = degenerate;
      fall.worst_step = step;
    }
    const std::vector<Vec3>& x = solver.positions();
    for (const Edge& edge : topology.edges()) {
      fall.worst_stretch =
          std::max(fall.worst_stretch,
                   (x[edge.a] - x[edge.b]).norm() / (mesh.positions[edge.a] - mesh.positions[edge.b]).norm());
    }
  }
  fall.fell = solver.positions()[n * n - 1].z() < 1.0 - 0.5;
  return fall;
}

// The same falls load the stretch limit (docs/algorithm.md "Stretch limit"): at 50 x 50 the whip through the
// bottom of the swing stretched edges to 1.263 times their rest length without it.
TEST(FoldStops, AClothFallingFromACornerFlipsNoTriangleAndOverstretchesNoEdgeAtAnyStep) {
  for (const int n : {25, 50}) {
    const CornerFall fall = fallFromACorner(n);
    EXPECT_EQ(fall.worst, 0) << n << " x " << n << ": " << fall.worst
                             << " flipped or collapsed triangles at step " << fall.worst_step;
    EXPECT_TRUE(fall.fell) << n << " x " << n;
    EXPECT_LE(fall.worst_stretch, 1.2 + 1e-9) << n << " x " << n;
  }
}

// At 100 x 100 interior triangles used to shear to 7-10 % of their area for a step (1.48-1.80 s): the strain
// kernel's area floor keeps them at a quarter (green_strain_batch.h). The whip at the bottom of the swing
// (1.6 s) took edges to 1.59 times their rest length without the stretch limit, and to 1.24 with a
// mass-weighted pass of it; the sweep outwards from the pin keeps them at 1.2. A test of its own, so that the
// sanitizer build (test/native), where it takes 90 s, can leave it out.
TEST(FoldStops, AHundredByHundredClothFallingFromACornerCollapsesNoTriangleAndOverstretchesNoEdge) {
  const CornerFall fall = fallFromACorner(100);
  EXPECT_EQ(fall.worst, 0) << fall.worst << " flipped or collapsed triangles at step " << fall.worst_step;
  EXPECT_TRUE(fall.fell);
  EXPECT_LE(fall.worst_stretch, 1.2 + 1e-9);
}

// The same fall at the default options, self-collision on: the stops then watch only the triangles beside held
// vertices (folds elsewhere are self-collision's), which is where the two flips of a 25 x 25 fall were, at the
// pin patch's rim (steps 33-90 with the stops off under self-collision). The run is 3 s, as hang_corner's.
TEST(FoldStops, WithSelfCollisionThePinPatchRimDoesNotFlip) {
  const int n = 25;
  GridSpec grid;
  grid.nx = grid.ny = n;
  grid.origin = Vec3(0, 0, 1);
  const ClothMesh mesh = makeGridMesh(grid);
  SolverOptions options;
  ASSERT_TRUE(options.self_collision.enabled);
  ClothSolver solver(mesh, options);
  solver.pin(0);
  int worst = 0, worst_step = -1;
  for (int step = 0; step < 180; ++step) {
    const int degenerate = solver.step(1.0 / 60.0).degenerate_triangles;
    if (degenerate > worst) {
      worst = degenerate;
      worst_step = step;
    }
  }
  EXPECT_EQ(worst, 0) << worst << " flipped or collapsed triangles at step " << worst_step;
  EXPECT_LT(solver.positions()[n * n - 1].z(), 1.0 - 0.5);
}

}  // namespace
}  // namespace sbd_cloth
