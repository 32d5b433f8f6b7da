// Bending rigidity (bending_rigidity.h), the elastica (elastica.h) and the material presets: the discrete
// energy's continuum limit, the elastica's known limits, and a simulated cantilever against the elastica.
#include <sbd_cloth/core/bending_rigidity.h>
#include <sbd_cloth/core/cloth_solver.h>
#include <sbd_cloth/core/elastica.h>
#include <sbd_cloth/core/material_presets.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace sbd_cloth {
namespace {

constexpr double kPi = 3.14159265358979323846;

ClothMesh flatGrid(int n, double jitter = 0.0) {
  GridSpec grid;
  grid.nx = grid.ny = n;
  ClothMesh mesh = makeGridMesh(grid);
  if (jitter > 0.0) {
    std::mt19937 random(7);
    std::uniform_real_distribution<double> offset(-jitter / (n - 1), jitter / (n - 1));
    MeshTopology topology(mesh);
    for (std::size_t v = 0; v < mesh.vertexCount(); ++v) {
      if (topology.isBoundary(static_cast<VertexIndex>(v))) continue;
      mesh.positions[v].x() += offset(random);
      mesh.positions[v].y() += offset(random);
    }
    mesh = makeInlineMesh(
        [&] {
          std::vector<double> flat;
          for (const Vec3& p : mesh.positions) flat.insert(flat.end(), {p.x(), p.y(), p.z()});
          return flat;
        }(),
        [&] {
          std::vector<int> flat;
          for (const Triangle& t : mesh.triangles) flat.insert(flat.end(), {t[0], t[1], t[2]});
          return flat;
        }());
  }
  return mesh;
}

/// The flat mesh wrapped isometrically onto a cylinder of radius R whose axis is perpendicular to the
/// in-plane direction at `angle`.
std::vector<Vec3> cylinder(const ClothMesh& mesh, double radius, double angle) {
  const Vec3 d(std::cos(angle), std::sin(angle), 0.0), q(-std::sin(angle), std::cos(angle), 0.0);
  std::vector<Vec3> x;
  for (const Vec3& p : mesh.positions) {
    const double s = p.dot(d), t = p.dot(q);
    x.push_back(radius * std::sin(s / radius) * d + t * q + Vec3(0, 0, radius * (1.0 - std::cos(s / radius))));
  }
  return x;
}

double area(const ClothMesh& mesh) {
  double total = 0.0;
  for (const Triangle& t : mesh.triangles) {
    const auto& p = mesh.positions;
    total += 0.5 * (p[t[1]] - p[t[0]]).cross(p[t[2]] - p[t[0]]).norm();
  }
  return total;
}

// The discrete energy of a cylinder converges to the plate's G/2 kappa^2 A in every direction, on both grid
// triangulations and on a jittered grid. Only the boundary triangles differ (a cylinder bends across the
// free edges, which the model keeps moment-free), so the error is their area fraction, about 1/n.
double cylinderEnergyRatio(const ClothMesh& mesh, double angle) {
  const double rigidity = 2e-5, radius = 0.5;
  const BendingRigidity elements(mesh, MeshTopology(mesh));
  return elements.energy(cylinder(mesh, radius, angle), rigidity) / (0.5 * rigidity * area(mesh) / (radius * radius));
}

TEST(BendingRigidity, CylinderEnergyConvergesToThePlateEnergyInEveryDirection) {
  for (double angle : {0.0, kPi / 4, kPi / 2, 0.3}) {
    const double coarse = std::abs(cylinderEnergyRatio(flatGrid(11), angle) - 1.0);
    const double fine = std::abs(cylinderEnergyRatio(flatGrid(41), angle) - 1.0);
    EXPECT_LT(coarse, 0.15) << angle;
    EXPECT_LT(fine, 0.03) << angle;
    EXPECT_LT(fine, coarse / 3.0) << angle;
  }
}

TEST(BendingRigidity, IrregularMeshEnergyConvergesToThePlateEnergy) {
  for (double angle : {0.0, kPi / 4}) {
    EXPECT_NEAR(cylinderEnergyRatio(flatGrid(41, 0.3), angle), 1.0, 0.03) << angle;
  }
}

TEST(BendingRigidity, RigidMotionsAndFlatStretchCostNothing) {
  const ClothMesh mesh = flatGrid(9);
  const BendingRigidity elements(mesh, MeshTopology(mesh));
  std::vector<Vec3> moved;
  const Eigen::AngleAxisd rotation(0.7, Vec3(1, 2, 3).normalized());
  for (const Vec3& p : mesh.positions) moved.push_back(rotation * (1.3 * p) + Vec3(1, -2, 3));
  EXPECT_NEAR(elements.energy(moved, 1.0), 0.0, 1e-20);
}

// Small deflections: the linear cantilever under uniform load, w L^4 / (8 D).
TEST(Elastica, SmallDeflectionIsTheLinearCantilever) {
  const double rigidity = 1e-5, weight = 1.0, length = 0.2 * std::cbrt(rigidity / weight);
  const ElasticaShape shape = solveCantileverElastica(length, rigidity, weight);
  const double linear = weight * std::pow(length, 4) / (8.0 * rigidity);
  EXPECT_NEAR(shape.tip_deflection / linear, 1.0, 1e-3);
  EXPECT_NEAR(shape.root_curvature, weight * length * length / (2.0 * rigidity), 1e-3 * shape.root_curvature);
}

// Large deflections: inextensible (the tip stays at arc length L from the clamp, chord <= L), and Peirce's
// 41.5 deg reading c = overhang / 2 is within 2 % of the exact elastica.
TEST(Elastica, LargeDeflectionIsInextensibleAndMatchesPeirce) {
  const ElasticaShape shape = solveCantileverElastica(4.0, 1.0, 1.0);
  EXPECT_GT(shape.tip_deflection, 0.5 * 4.0);
  EXPECT_LT(std::hypot(shape.tip_deflection, shape.tip_reach), 4.0);
  EXPECT_NEAR(overhangAtChordAngle(1.0, 41.5 * kPi / 180.0) / 2.0, 1.0, 0.02);
}

TEST(MaterialPresets, DefaultOptionsAreTheFirstPresetAndEveryPresetIsValid) {
  SolverOptions defaults, cotton;
  applyMaterialPreset(materialPresets().front(), &cotton);
  EXPECT_STREQ(materialPresets().front().name, "cotton_shirting");
  EXPECT_DOUBLE_EQ(defaults.areal_density, cotton.areal_density);
  EXPECT_DOUBLE_EQ(defaults.stretch_compliance, cotton.stretch_compliance);
  EXPECT_DOUBLE_EQ(defaults.shear_compliance, cotton.shear_compliance);
  EXPECT_DOUBLE_EQ(defaults.bending_rigidity, cotton.bending_rigidity);
  for (const MaterialPreset& preset : materialPresets()) {
    SolverOptions options;
    applyMaterialPreset(preset, &options);
    EXPECT_EQ(options.validate(), "") << preset.name;
    EXPECT_EQ(findMaterialPreset(preset.name), &preset);
    const double c = bendingLength(preset.bending_rigidity, preset.areal_density, 9.81);
    EXPECT_GT(c, 0.005) << preset.name;  // real fabrics: about 1-5 cm
    EXPECT_LT(c, 0.05) << preset.name;
  }
  EXPECT_EQ(findMaterialPreset("tinfoil"), nullptr);
  EXPECT_EQ(materialPresetNames().find("cotton_shirting, denim"), 0u);
}

TEST(BendingRigidity, NegativeOrNonFiniteRigidityIsRefused) {
  SolverOptions options;
  options.bending_rigidity = -1.0;
  EXPECT_NE(options.validate().find("bending_rigidity must be >= 0 N m"), std::string::npos);
  options.bending_rigidity = std::nan("");
  EXPECT_NE(options.validate().find("bending_rigidity"), std::string::npos);
}

// A clamped strip of length 2 c converges on the elastica's tip deflection: the error of the discrete plate
// (stiffer, through the fit residual's O(l) share) halves with the cell size (docs/results.md "cantilever").
double clampedStripDrop(int n, int substeps_per_cell2 = 4) {
  const double rigidity = 5e-6, density = 0.12;
  const double length = 2.0 * bendingLength(rigidity, density, 9.81);
  GridSpec grid;
  const double cell = length / n;
  grid.nx = n + 3;
  grid.ny = 5;
  grid.width = cell * (grid.nx - 1);
  grid.height = cell * 4;
  grid.origin = Vec3(-2.0 * cell, 0.0, 0.0);
  const ClothMesh strip = makeGridMesh(grid);
  SolverOptions options;
  options.areal_density = density;
  options.bending_rigidity = rigidity;
  options.bending.pin_ring = 0;
  options.deformation_damping = 0.0;
  const double omega = 3.516 * std::sqrt(rigidity / (density * std::pow(length, 4)));
  options.air_drag = 2.0 * omega;
  options.substeps = substeps_per_cell2 * n * n;  // 4 n^2 keeps BendingRigidity::numericalRatio below 1 (h ~ l^2)
  ClothSolver solver(strip, options);
  for (int j = 0; j < grid.ny; ++j) {
    for (int i = 0; i < 3; ++i) solver.pin(j * grid.nx + i);
  }
  std::vector<double> w;
  for (std::size_t v = 0; v < strip.vertexCount(); ++v) {
    w.push_back(solver.isPinned(static_cast<VertexIndex>(v)) ? 0.0 : 1.0 / solver.masses()[v]);
  }
  EXPECT_LE(solver.bendingRigidity().numericalRatio(rigidity, 1.0 / 60 / options.substeps, w), 1.0);
  for (int s = 0; s < static_cast<int>(12.0 / omega * 60); ++s) solver.step(1.0 / 60);
  double drop = 0.0;
  for (int j = 0; j < grid.ny; ++j) drop -= solver.positions()[j * grid.nx + grid.nx - 1].z() / grid.ny;
  return drop;
}

TEST(BendingRigidity, ClampedStripConvergesOnTheElastica) {
  const double elastica =
      solveCantileverElastica(2.0 * bendingLength(5e-6, 0.12, 9.81), 5e-6, 0.12 * 9.81).tip_deflection;
  const double coarse = std::abs(clampedStripDrop(8) / elastica - 1.0);
  const double fine = std::abs(clampedStripDrop(16) / elastica - 1.0);
  EXPECT_LT(coarse, 0.25);
  EXPECT_LT(fine, 0.12);
  EXPECT_LT(fine, 0.7 * coarse) << "error " << coarse << " at n = 8, " << fine << " at n = 16";
}

// The settled strip does not depend on the substep within the exact range: the rigidity's force is taken at
// the substep's start positions. (Taken at the positions the sweep had already moved, as before, it was stiffer
// by O(r), r the numerical ratio: at 25 cells along 1 c the tip deflection was -9.6 % of the elastica with
// r <= 0.5 and -6.9 % with r <= 0.125, against -6.0 % now at both; docs/algorithm.md "Bending rigidity".)
TEST(BendingRigidity, SettledStripDoesNotDependOnTheSubstep) {
  const double near_the_bound = clampedStripDrop(8, 4), finer = clampedStripDrop(8, 16);
  EXPECT_NEAR(near_the_bound / finer, 1.0, 1e-3) << near_the_bound << " m with 4 n^2 substeps, " << finer << " m with 16 n^2";
}

}  // namespace
}  // namespace sbd_cloth
