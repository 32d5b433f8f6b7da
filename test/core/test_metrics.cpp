// StepMetrics on hand-made states: uniform scaling, a collapsed triangle, a flipped vertex, kinetic energy.
#include <gtest/gtest.h>
#include <sbd_cloth/core/metrics.h>

namespace sbd_cloth {
namespace {

class GridMetrics : public ::testing::Test {
 protected:
  static constexpr int kN = 5;
  GridMetrics() : mesh_(makeMesh()), topology_(mesh_), triangles_(makeStrainTriangles(mesh_)) {}
  static ClothMesh makeMesh() {
    GridSpec spec;
    spec.nx = spec.ny = kN;  // 1 m x 1 m lying flat
    return makeGridMesh(spec);
  }
  StepMetrics compute(const std::vector<Vec3>& positions, const std::vector<Vec3>& velocities,
                      const std::vector<double>& masses) {
    MetricsCalculator calculator(topology_, mesh_.positions, triangles_);
    StepMetrics metrics;
    calculator.compute(positions, velocities, masses, &metrics);
    return metrics;
  }
  ClothMesh mesh_;
  MeshTopology topology_;
  std::vector<StrainTriangleRest> triangles_;
};

TEST_F(GridMetrics, UniformStretchAndKineticEnergy) {
  std::vector<Vec3> stretched = mesh_.positions;
  for (Vec3& p : stretched) p *= 1.2;
  const std::vector<Vec3> velocities(stretched.size(), Vec3(0, 0, 2.0));
  const std::vector<double> masses(stretched.size(), 0.01);
  const StepMetrics metrics = compute(stretched, velocities, masses);
  EXPECT_NEAR(metrics.max_stretch, 1.2, 1e-12);
  EXPECT_NEAR(metrics.mean_stretch, 1.2, 1e-12);
  EXPECT_NEAR(metrics.max_green_strain, 0.5 * (1.2 * 1.2 - 1.0), 1e-12);
  EXPECT_EQ(metrics.degenerate_triangles, 0);
  EXPECT_EQ(metrics.edges_over_10pct, static_cast<int>(topology_.edges().size()));
  EXPECT_NEAR(metrics.min_area_ratio, 1.44, 1e-12);
  EXPECT_NEAR(metrics.kinetic_energy, 0.5 * 0.01 * 4.0 * stretched.size(), 1e-12);
}

TEST_F(GridMetrics, CollapsedAndFlippedTrianglesAreDegenerate) {
  const std::vector<Vec3> velocities(mesh_.vertexCount(), Vec3::Zero());
  const std::vector<double> masses(mesh_.vertexCount(), 0.01);
  // Corner vertex 0 moved onto vertex 1: the corner triangle (0, 1, 6) collapses to a segment.
  std::vector<Vec3> collapsed = mesh_.positions;
  collapsed[0] = collapsed[1];
  const StepMetrics metrics = compute(collapsed, velocities, masses);
  EXPECT_EQ(metrics.degenerate_triangles, 1);
  EXPECT_NEAR(metrics.min_area_ratio, 0.0, 1e-12);
  // Edge (0, 1) shrinks to nothing, the diagonal (0, 6) to an axis length (x 0.71), and (0, 5) becomes a
  // diagonal (x 1.41): the only edge over 10 %.
  EXPECT_EQ(metrics.edges_over_10pct, 1);
  EXPECT_EQ(compute(mesh_.positions, velocities, masses).degenerate_triangles, 0);
  EXPECT_EQ(compute(mesh_.positions, velocities, masses).min_area_ratio, 1.0);
}

TEST(Metrics, TriangleFlippedAgainstAllItsNeighboursIsDegenerate) {
  // A centre triangle (0, 1, 2) with an ear on each edge, all facing +z.
  const ClothMesh mesh = makeInlineMesh({0, 0, 0, 1, 0, 0, 0, 1, 0, 0.5, -1, 0, 1, 1, 0, -1, 0.5, 0},
                                        {0, 1, 2, 1, 0, 3, 2, 1, 4, 0, 2, 5});
  const MeshTopology topology(mesh);
  const std::vector<StrainTriangleRest> triangles = makeStrainTriangles(mesh);
  MetricsCalculator calculator(topology, mesh.positions, triangles);
  // Vertex 0 moved across the edge (1, 2): the centre triangle faces -z and keeps 60% of its area, the ears
  // still face +z.
  std::vector<Vec3> positions = mesh.positions;
  positions[0] = Vec3(0.8, 0.8, 0.0);
  const std::vector<Vec3> velocities(positions.size(), Vec3::Zero());
  const std::vector<double> masses(positions.size(), 1.0);
  StepMetrics metrics;
  calculator.compute(positions, velocities, masses, &metrics);
  EXPECT_EQ(metrics.degenerate_triangles, 1);
  calculator.compute(mesh.positions, velocities, masses, &metrics);
  EXPECT_EQ(metrics.degenerate_triangles, 0);
}

}  // namespace
}  // namespace sbd_cloth
