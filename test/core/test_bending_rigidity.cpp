// Bending rigidity (bending_rigidity.h), the elastica (elastica.h) and the material presets: the discrete
// energy's continuum limit, the elastica's known limits, and a simulated cantilever against the elastica.
#include <sbd_cloth/core/bending_rigidity.h>
#include <sbd_cloth/core/cloth_solver.h>
#include <sbd_cloth/core/elastica.h>
#include <sbd_cloth/core/material_presets.h>

#include <Eigen/Dense>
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
// triangulations and on a jittered grid. The error is the cylinder's turn per cell phi = l / R (about
// 1 + 2 phi^2 along the grid to 1 + 3.5 phi^2 along the diagonal, docs/algorithm.md "Bending rigidity"):
// 7-12 % at 11 x 11 (0.2 rad per cell), 0.5-0.9 % at 41 x 41 (0.05 rad); the boundary triangles (a cylinder
// bends across the free edges, which the model keeps moment-free) add about 0.1 %.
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

/// A strip of n cells along its free length L = 1 and `across` cells across, plus two clamp columns behind
/// x = 0 (the clamp holds the columns at x = -2l, -l and 0: position and slope), as the cantilever experiment
/// builds it.
ClothMesh clampedStripMesh(int n, int across, double length, GridSpec* spec) {
  GridSpec& grid = *spec;
  const double cell = length / n;
  grid.nx = n + 3;
  grid.ny = across + 1;
  grid.width = cell * (grid.nx - 1);
  grid.height = cell * across;
  grid.origin = Vec3(-2.0 * cell, 0.0, 0.0);
  return makeGridMesh(grid);
}

/// The small-deflection statics of that strip under the plate energy alone: K z = f with K from energy()
/// (E = G/2 z^T K z for a flat strip displaced along z), unit weight per area and G = 1, the clamp held
/// through setHeld() unless `hold_clamp` is false. Returns the tip row's mean deflection over the linear
/// cantilever's w L^4 / (8 G), minus 1.
double clampedStripStaticError(int n, bool hold_clamp) {
  GridSpec grid;
  const ClothMesh mesh = clampedStripMesh(n, 4, 1.0, &grid);
  BendingRigidity rigidity(mesh, MeshTopology(mesh));
  rigidity.keepElementRows();  // energy() below runs about 10,000 times
  const int count = static_cast<int>(mesh.vertexCount());
  std::vector<int> unknown(count, -1);
  int unknowns = 0;
  for (int v = 0; v < count; ++v) {
    if (v % grid.nx < 3) {
      if (hold_clamp) rigidity.setHeld(v, true);
    } else {
      unknown[v] = unknowns++;
    }
  }
  auto energy = [&](int a, int b) {
    std::vector<Vec3> x = mesh.positions;
    x[a].z() += 1.0;
    if (b >= 0) x[b].z() += 1.0;
    return rigidity.energy(x, 1.0);
  };
  std::vector<double> diagonal(count);
  for (int v = 0; v < count; ++v) diagonal[v] = energy(v, -1);
  Eigen::MatrixXd k = Eigen::MatrixXd::Zero(unknowns, unknowns);
  for (int a = 0; a < count; ++a) {
    for (int b = 0; b < count; ++b) {
      if (unknown[a] < 0 || unknown[b] < 0) continue;
      // Stencils reach two cells (a vertex's elements and the triangles across them).
      if (std::abs(a % grid.nx - b % grid.nx) > 4) continue;
      k(unknown[a], unknown[b]) = a == b ? 2.0 * diagonal[a] : energy(a, b) - diagonal[a] - diagonal[b];
    }
  }
  Eigen::VectorXd weight = Eigen::VectorXd::Zero(unknowns);
  for (const Triangle& t : mesh.triangles) {
    const auto& p = mesh.positions;
    const double third = (p[t[1]] - p[t[0]]).cross(p[t[2]] - p[t[0]]).norm() / 6.0;
    for (VertexIndex v : t) {
      if (unknown[v] >= 0) weight[unknown[v]] += third;
    }
  }
  const Eigen::VectorXd z = k.ldlt().solve(weight);
  double tip = 0.0;
  for (int j = 0; j < grid.ny; ++j) tip += z[unknown[j * grid.nx + grid.nx - 1]] / grid.ny;
  return tip / (1.0 / 8.0) - 1.0;
}

// The clamp's triangles count half (BendingRigidity::setHeld): the linear cantilever's tip deflection is then
// within 2 % at 12, 25 and 50 cells. At full weight they store the root's curvature over a cell inside the
// clamp, where nothing bends: 13 % too stiff at 12 cells, 6 % at 25 (docs/algorithm.md "Bending rigidity").
TEST(BendingRigidity, ClampedStripStaticsMatchTheBeamWithTheClampHeld) {
  for (const int n : {12, 25, 50}) EXPECT_LT(std::abs(clampedStripStaticError(n, true)), 0.02) << n << " cells";
  EXPECT_LT(clampedStripStaticError(12, false), -0.1);
  EXPECT_LT(clampedStripStaticError(25, false), -0.05);
}

// Holding and releasing vertices reassembles the rows their triangles reach; with every hold released the
// matrix is the constructor's to the bit, and while a patch is held the sweep differs beside it only.
TEST(BendingRigidity, ReleasingEveryHeldVertexRestoresTheMatrixToTheBit) {
  const ClothMesh mesh = flatGrid(9);
  const MeshTopology topology(mesh);
  const BendingRigidity fresh(mesh, topology);
  BendingRigidity cycled(mesh, topology);
  std::mt19937 random(3);
  std::uniform_real_distribution<double> offset(-0.01, 0.01);
  std::vector<Vec3> x = mesh.positions;
  for (Vec3& p : x) p += Vec3(offset(random), offset(random), offset(random));
  const std::vector<double> w(mesh.vertexCount(), 10.0);
  auto sweep = [&](const BendingRigidity& rigidity) {
    std::vector<Vec3> moved = x, held(mesh.vertexCount(), Vec3::Zero());
    rigidity.solve(1e-4, 1e-3, moved.data(), x.data(), w.data(), nullptr, held.data());
    return moved;
  };
  const std::vector<Vec3> expected = sweep(fresh);
  // The 3 x 3 block around the centre vertex 40: its 8 triangles have all three corners held.
  const std::vector<VertexIndex> patch = {40, 39, 41, 31, 49, 30, 32, 48, 50};
  for (VertexIndex v : patch) cycled.setHeld(v, true);
  const std::vector<Vec3> while_held = sweep(cycled);
  int changed = 0;
  for (std::size_t v = 0; v < x.size(); ++v) changed += while_held[v] != expected[v];
  EXPECT_GT(changed, 9);
  EXPECT_LT(changed, 60);
  EXPECT_LT(cycled.energy(x, 1e-4), fresh.energy(x, 1e-4));
  for (VertexIndex v : patch) cycled.setHeld(v, false);
  const std::vector<Vec3> released = sweep(cycled);
  for (std::size_t v = 0; v < x.size(); ++v) {
    for (int axis = 0; axis < 3; ++axis) EXPECT_EQ(released[v][axis], expected[v][axis]) << v;
  }
  EXPECT_EQ(cycled.energy(x, 1e-4), fresh.energy(x, 1e-4));
}

// The constructor adds each element's own matrix into K and keeps no element rows; energy() fits the elements
// again. Both must describe the same energy: G/2 x . K x, read from the one-iteration sweep's move
// (h^2 G w (K x)_v with every r_v below 1), equals the elements' energy on a jittered mesh bent at random.
TEST(BendingRigidity, TheAssembledMatrixHoldsTheElementsEnergy) {
  const ClothMesh mesh = flatGrid(12, 0.3);
  const MeshTopology topology(mesh);
  const BendingRigidity rigidity(mesh, topology);
  std::mt19937 random(5);
  std::uniform_real_distribution<double> offset(-0.02, 0.02);
  std::vector<Vec3> x = mesh.positions;
  for (Vec3& p : x) p += Vec3(offset(random), offset(random), offset(random));
  const double g = 1e-4, h = 1e-3;
  const std::vector<double> w(mesh.vertexCount(), 1.0);
  ASSERT_LT(rigidity.numericalRatio(g, h, w), 1.0);
  std::vector<Vec3> moved = x, held(mesh.vertexCount(), Vec3::Zero());
  rigidity.solve(g, h, moved.data(), x.data(), w.data(), nullptr, held.data());
  double matrix_energy = 0.0;
  for (std::size_t v = 0; v < x.size(); ++v)
    matrix_energy += 0.5 * g * x[v].dot(-(moved[v] - x[v]) / (h * h * g));
  const double element_energy = rigidity.energy(x, g);
  ASSERT_GT(element_energy, 0.0);
  EXPECT_NEAR(matrix_energy, element_energy, 1e-6 * element_energy);
}

// The iterated solve projects the elements' rows, which are kept only on request (they are most of the
// rigidity's memory); without them it refuses instead of reading nothing. The kept rows are the fits' to the
// bit.
TEST(BendingRigidity, TheIteratedSolveProjectsTheKeptRows) {
  const ClothMesh mesh = flatGrid(8);
  const MeshTopology topology(mesh);
  BendingRigidity rigidity(mesh, topology);
  std::vector<Vec3> x = mesh.positions;
  x[27].z() += 0.02;
  const std::vector<double> w(mesh.vertexCount(), 1.0);
  std::vector<double> lambda(3 * rigidity.rows(), 0.0);
  std::vector<Vec3> held(mesh.vertexCount(), Vec3::Zero());
  EXPECT_THROW(rigidity.solve(1e-4, 1e-3, x.data(), x.data(), w.data(), lambda.data(), held.data()),
               std::logic_error);
  const double refitted = rigidity.energy(x, 1e-4);
  rigidity.keepElementRows();
  const double before = rigidity.energy(x, 1e-4);
  EXPECT_EQ(before, refitted);  // the kept rows are the fits' to the bit
  for (int sweep = 0; sweep < 20; ++sweep)
    rigidity.solve(1.0, 1.0, x.data(), x.data(), w.data(), lambda.data(), held.data());
  EXPECT_LT(rigidity.energy(x, 1e-4), 0.5 * before);
}

// A clamped strip of length 2 c (large deflection) settles on the elastica's tip deflection within a few per
// cent already at 8 and 16 cells (docs/results.md "cantilever" has 25-100 cells at L/c = 1-4).
struct SettledStrip {
  double drop;         ///< of the tip row below the clamp, m
  double ratio;        ///< ClothSolver::bendingRigidityRatio(1/60 s) with the clamp held
  int exact_substeps;  ///< ClothSolver::substepsForExactRigidity(1/60 s)
  long rigidity_iterations = 0;  ///< of the implicit step, over the run
};

SettledStrip settleClampedStrip(int n, int substeps, bool implicit = false) {
  const double rigidity = 5e-6, density = 0.12;
  const double length = 2.0 * bendingLength(rigidity, density, 9.81);
  GridSpec grid;
  const ClothMesh strip = clampedStripMesh(n, 4, length, &grid);
  SolverOptions options;
  options.areal_density = density;
  options.bending_rigidity = rigidity;
  options.bending.pin_ring = 0;
  options.deformation_damping = 0.0;
  const double omega = 3.516 * std::sqrt(rigidity / (density * std::pow(length, 4)));
  options.air_drag = 2.0 * omega;
  options.substeps = substeps;
  options.implicit_rigidity = implicit;
  ClothSolver solver(strip, options);
  for (int j = 0; j < grid.ny; ++j) {
    for (int i = 0; i < 3; ++i) solver.pin(j * grid.nx + i);
  }
  SettledStrip settled{0.0, solver.bendingRigidityRatio(1.0 / 60), solver.substepsForExactRigidity(1.0 / 60)};
  for (int s = 0; s < static_cast<int>(12.0 / omega * 60); ++s)
    settled.rigidity_iterations += solver.step(1.0 / 60).rigidity_iterations;
  for (int j = 0; j < grid.ny; ++j)
    settled.drop -= solver.positions()[j * grid.nx + grid.nx - 1].z() / grid.ny;
  return settled;
}

double clampedStripDrop(int n, int substeps_per_cell2 = 4) {
  // 4 n^2 substeps keep the rigidity in its exact range (h ~ l^2).
  const SettledStrip settled = settleClampedStrip(n, substeps_per_cell2 * n * n);
  EXPECT_LE(settled.ratio, 1.0);
  return settled.drop;
}

TEST(BendingRigidity, ClampedStripConvergesOnTheElastica) {
  const double elastica =
      solveCantileverElastica(2.0 * bendingLength(5e-6, 0.12, 9.81), 5e-6, 0.12 * 9.81).tip_deflection;
  const double coarse = clampedStripDrop(8) / elastica - 1.0;
  const double fine = clampedStripDrop(16) / elastica - 1.0;
  EXPECT_LT(std::abs(coarse), 0.05) << "at n = 8";
  EXPECT_LT(std::abs(fine), 0.03) << "at n = 16";
}

// The settled strip does not depend on the substep within the exact range: the rigidity's force is taken at
// the substep's start positions. (Taken at the positions the sweep had already moved, as before, it was stiffer
// by O(r), r the numerical ratio: at 25 cells along 1 c the tip deflection was -9.6 % of the elastica with
// r <= 0.5 and -6.9 % with r <= 0.125, against -6.0 % now at both; docs/algorithm.md "Bending rigidity".)
TEST(BendingRigidity, SettledStripDoesNotDependOnTheSubstep) {
  const double near_the_bound = clampedStripDrop(8, 4), finer = clampedStripDrop(8, 16);
  EXPECT_NEAR(near_the_bound / finer, 1.0, 1e-3) << near_the_bound << " m with 4 n^2 substeps, " << finer << " m with 16 n^2";
}

// Too few substeps for the mesh soften the rigidity where the strip bends (the explicit step's stability
// bound divides it by up to the ratio), and the solver says so: the ratio grows as 1 / substeps^2, and the
// substeps it names bring the strip back to the elastica (the node warns with these figures at start-up).
TEST(BendingRigidity, TheRatioNamesTheSubstepsThatGiveTheFullRigidity) {
  const int n = 8;
  const SettledStrip exact = settleClampedStrip(n, 4 * n * n);
  ASSERT_LE(exact.ratio, 1.0);
  EXPECT_EQ(exact.exact_substeps, 4 * n * n);  // already exact: the substeps as they are

  const int few = 4 * n * n / 6;
  const SettledStrip soft = settleClampedStrip(n, few);
  EXPECT_NEAR(soft.ratio / exact.ratio, std::pow(4.0 * n * n / few, 2), 1e-9 * soft.ratio / exact.ratio);
  ASSERT_GT(soft.ratio, 1.0);
  const int named = soft.exact_substeps;
  EXPECT_GT(named, few);
  const SettledStrip at_named = settleClampedStrip(n, named);
  EXPECT_LE(at_named.ratio, 1.0);
  EXPECT_GT(settleClampedStrip(n, named - 1).ratio, 1.0);  // the fewest
  const double elastica =
      solveCantileverElastica(2.0 * bendingLength(5e-6, 0.12, 9.81), 5e-6, 0.12 * 9.81).tip_deflection;
  EXPECT_GT(soft.drop, 1.1 * exact.drop) << "with " << few << " substeps (ratio " << soft.ratio << ")";
  EXPECT_LT(std::abs(at_named.drop / elastica - 1.0), 0.05) << "with " << named << " substeps";
}

// The implicit step (SolverOptions::implicit_rigidity) gives the full rigidity where the explicit one is far
// out of its range: with a sixth of the substeps the range needs (ratio 31), the strip settles where the
// explicit step settles with all of them (0.35 % apart, measured), not 1.56 times as low; and it leaves the
// exact range to the explicit step (no iteration, the same bits).
TEST(BendingRigidity, TheImplicitStepGivesTheFullRigidityBeyondTheExplicitRange) {
  const int n = 8;
  const SettledStrip exact = settleClampedStrip(n, 4 * n * n);
  const int few = 4 * n * n / 6;
  const SettledStrip implicit = settleClampedStrip(n, few, true);
  EXPECT_EQ(implicit.ratio, 0.0);  // no bound: the implicit step applies all of G
  EXPECT_EQ(implicit.exact_substeps, few);
  EXPECT_GT(implicit.rigidity_iterations, 0);
  EXPECT_NEAR(implicit.drop / exact.drop, 1.0, 0.01) << "with " << few << " substeps";
  const SettledStrip explicit_few = settleClampedStrip(n, few);
  EXPECT_GT(explicit_few.drop, 1.4 * exact.drop);
  const SettledStrip implicit_in_range = settleClampedStrip(n, 4 * n * n, true);
  EXPECT_EQ(implicit_in_range.rigidity_iterations, 0);
  EXPECT_EQ(implicit_in_range.drop, exact.drop);
}

// No explicit bound without a rigidity, with iterated substeps (XPBD over the elements) or with the implicit
// step.
TEST(BendingRigidity, TheRatioIsZeroWhereNoExplicitBoundAppliesAndABadStepIsRefused) {
  SolverOptions options;
  ClothSolver with_rigidity(flatGrid(20), options);
  EXPECT_GT(with_rigidity.bendingRigidityRatio(1.0 / 60), 0.0);
  options.bending_rigidity = 0.0;
  EXPECT_EQ(ClothSolver(flatGrid(20), options).bendingRigidityRatio(1.0 / 60), 0.0);
  options.bending_rigidity = 5e-6;
  options.iterations = 2;
  ClothSolver iterated(flatGrid(20), options);
  EXPECT_EQ(iterated.bendingRigidityRatio(1.0 / 60), 0.0);
  EXPECT_EQ(iterated.substepsForExactRigidity(1.0 / 60), options.substeps);
  options.iterations = 1;
  options.implicit_rigidity = true;
  EXPECT_EQ(ClothSolver(flatGrid(20), options).bendingRigidityRatio(1.0 / 60), 0.0);
  try {
    with_rigidity.bendingRigidityRatio(0.0);
    FAIL() << "dt = 0 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "ClothSolver::bendingRigidityRatio: dt must be a positive number of seconds, got 0.000000");
  }
  EXPECT_THROW(with_rigidity.substepsForExactRigidity(std::nan("")), std::invalid_argument);
}

}  // namespace
}  // namespace sbd_cloth
