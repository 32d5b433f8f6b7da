#include "fabric_experiments.h"

#include <sbd_cloth/core/cloth_solver.h>
#include <sbd_cloth/core/elastica.h>
#include <sbd_cloth/core/material_presets.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <numeric>
#include <random>
#include <stdexcept>

namespace sbd_cloth_bench {
namespace {

using sbd_cloth::ClothMesh;
using sbd_cloth::ClothSolver;
using sbd_cloth::MaterialPreset;
using sbd_cloth::SolverOptions;
using sbd_cloth::Vec3;
using sbd_cloth::VertexIndex;

constexpr double kGravity = 9.81;
constexpr double kPi = 3.14159265358979323846;
constexpr double kPeirceAngle = 41.5 * kPi / 180.0;
constexpr double kRate = 60.0;

const MaterialPreset& preset(const std::string& name) {
  const MaterialPreset* found = sbd_cloth::findMaterialPreset(name);
  if (!found) throw std::invalid_argument("unknown preset '" + name + "' (presets: " + sbd_cloth::materialPresetNames() + ")");
  return *found;
}

SolverOptions presetOptions(const MaterialPreset& material) {
  SolverOptions options;
  sbd_cloth::applyMaterialPreset(material, &options);
  options.gravity = Vec3(0, 0, -kGravity);
  // A strip over a ledge and a disc on a pedestal, measured without self-collision (results.md's tables; the
  // drape's folds do not touch).
  options.self_collision.enabled = false;
  return options;
}

/// Substeps that keep the rigidity in its exact range (ClothSolver::substepsForExactRigidity: the explicit
/// step's ratio <= 1) for the solver's current holds, at least `minimum`. Within that range the settled shape
/// does not depend on the substep (the rigidity's force is taken at the substep's start positions), so a
/// margin below 1 buys no accuracy.
int rigiditySubsteps(const ClothSolver& solver, double dt, int minimum) {
  return std::max(minimum, solver.substepsForExactRigidity(dt));
}

/// Substeps that keep the membrane at its stated stiffness. With one iteration and lambda reset every substep,
/// XPBD settles where a strain constraint's force is C / (alpha + h^2 sum_k w_k |grad_k C|^2) (Macklin et al.
/// 2016, eq. 18 with one iteration; algorithm.md "Bending rigidity", "Small steps"): softer than the material's
/// 1 / alpha by a numerical compliance that grows as h^2 / l^4. Returns the smallest substep count for which that
/// term is at most `tolerance` times alpha for every triangle's stretch and shear constraints at rest (F = I).
int membraneSubsteps(const ClothSolver& solver, double dt, double tolerance) {
  const SolverOptions& options = solver.options();
  double worst = 0.0;  // max over the constraints of sum_k w_k |grad_k C|^2 / alpha, 1/s^2
  for (const sbd_cloth::StrainTriangleRest& t : solver.strainTriangles()) {
    double w[3];
    for (int k = 0; k < 3; ++k) {
      const VertexIndex v = t.vertices[k];
      w[k] = solver.isPinned(v) || solver.masses()[v] <= 0.0 ? 0.0 : 1.0 / solver.masses()[v];
    }
    // At rest f_1, f_2 are orthonormal: |grad_k S_ii|^2 = 4 q_ki^2 and |grad_k S_12|^2 = q_k1^2 + q_k2^2, with
    // q_k row k - 1 of Q^-1 for k = 1, 2 and q_0 = -(q_1 + q_2).
    const sbd_cloth::Mat2& q = t.inverse_q;
    const double rows[3][2] = {{-q(0, 0) - q(1, 0), -q(0, 1) - q(1, 1)}, {q(0, 0), q(0, 1)}, {q(1, 0), q(1, 1)}};
    double stretch[2] = {0.0, 0.0}, shear = 0.0;
    for (int k = 0; k < 3; ++k) {
      for (int i = 0; i < 2; ++i) stretch[i] += w[k] * 4.0 * rows[k][i] * rows[k][i];
      shear += w[k] * (rows[k][0] * rows[k][0] + rows[k][1] * rows[k][1]);
    }
    // alpha = compliance / rest area per constraint.
    worst = std::max({worst, std::max(stretch[0], stretch[1]) * t.rest_area / options.stretch_compliance,
                      shear * t.rest_area / options.shear_compliance});
  }
  return static_cast<int>(std::ceil(dt * std::sqrt(worst / tolerance)));
}

/// Worst figures over a run, as the experiments report them.
struct Worst {
  double max_stretch = 0.0;
  int degenerate = 0;
  double min_area_ratio = 1e300;
  void add(const sbd_cloth::StepMetrics& m) {
    max_stretch = std::max(max_stretch, m.max_stretch);
    degenerate = std::max(degenerate, m.degenerate_triangles);
    min_area_ratio = std::min(min_area_ratio, m.min_area_ratio);
  }
};

// --- cantilever -------------------------------------------------------------------------------------------

/// A horizontal strip of free length `length` with n segments along it and 4 across (square cells), plus two
/// clamp columns behind x = 0; the clamp (columns at x = -2l, -l, 0) holds position and slope.
struct Strip {
  ClothMesh mesh;
  std::vector<VertexIndex> clamp, tip;
};

Strip makeStrip(double length, int n) {
  constexpr int kAcross = 4;
  sbd_cloth::GridSpec grid;
  const double cell = length / n;
  grid.nx = n + 3;
  grid.ny = kAcross + 1;
  grid.width = cell * (grid.nx - 1);
  grid.height = cell * kAcross;
  grid.origin = Vec3(-2.0 * cell, 0.0, 0.0);
  Strip strip{sbd_cloth::makeGridMesh(grid), {}, {}};
  for (int j = 0; j < grid.ny; ++j) {
    for (int i = 0; i < 3; ++i) strip.clamp.push_back(j * grid.nx + i);
    strip.tip.push_back(j * grid.nx + grid.nx - 1);
  }
  return strip;
}

struct StripResult {
  double deflection = 0.0;  ///< drop of the tip row's mean below the clamp, m
  double reach = 0.0;       ///< its horizontal distance from the clamp, m
  int substeps = 0;
  double ms_per_step = 0.0;
  std::size_t vertices = 0, springs = 0;
  Worst worst;
  double chordAngle() const { return std::atan2(deflection, reach); }
};

/// Lets the clamped strip settle under gravity: air drag 2 omega_1 (critical for the first linear mode,
/// omega_1 = 3.516 sqrt(G / (rho L^4))) damps every mode at >= omega_1 and leaves the static shape alone;
/// the run lasts 12 / omega_1.
StripResult settleStrip(const MaterialPreset& material, double length, int n) {
  const Strip strip = makeStrip(length, n);
  SolverOptions options = presetOptions(material);
  options.bending.pin_ring = 0;
  options.deformation_damping = 0.0;
  const double omega = 3.516 * std::sqrt(material.bending_rigidity / (material.areal_density * std::pow(length, 4)));
  options.air_drag = 2.0 * omega;
  options.max_speed = 1e3;
  ClothSolver solver(strip.mesh, options);
  for (VertexIndex v : strip.clamp) solver.pin(v);
  options.substeps = rigiditySubsteps(solver, 1.0 / kRate, 10);
  solver.setOptions(options);
  StripResult result;
  result.substeps = options.substeps;
  result.vertices = strip.mesh.vertexCount();
  result.springs = solver.bendingConstraintCount() + solver.bendingRigidity().size();
  const int steps = std::max(10, static_cast<int>(std::ceil(12.0 / omega * kRate)));
  std::vector<double> times;
  for (int s = 0; s < steps; ++s) {
    times.push_back(1e3 * solver.step(1.0 / kRate).step_time);
    result.worst.add(solver.metrics());
  }
  std::sort(times.begin(), times.end());
  result.ms_per_step = times[times.size() / 2];
  double z = 0.0, x = 0.0;
  for (VertexIndex v : strip.tip) {
    z += solver.positions()[v].z();
    x += solver.positions()[v].x();
  }
  result.deflection = -z / static_cast<double>(strip.tip.size());
  result.reach = x / static_cast<double>(strip.tip.size());
  return result;
}

void printCommon(const char* experiment, const std::string& preset_name, int n, std::size_t vertices,
                 std::size_t springs, const Worst& worst, double ms_per_step) {
  std::printf(
      "{\"experiment\": \"%s\", \"model\": \"lod\", \"preset\": \"%s\", \"n\": %d, \"vertices\": %zu, "
      "\"springs\": %zu, \"max_stretch\": %.5f, \"edges_over_10pct\": 0, \"degenerate\": %d, "
      "\"min_area_ratio\": %.5f, \"ms_per_step\": %.4f",
      experiment, preset_name.c_str(), n, vertices, springs, worst.max_stretch, worst.degenerate,
      worst.min_area_ratio, ms_per_step);
}

}  // namespace

void cantileverExperiment(const FabricRunOptions& options) {
  if (!options.json) {
    std::printf(
        "\n## cantilever: Peirce / ASTM D1388 bending length and the clamped strip against the elastica\n"
        "\n| preset | n | c expected mm | c = overhang/2 mm | error | L/c | tip deflection mm | elastica mm | "
        "error | substeps |\n|---|---|---|---|---|---|---|---|---|---|\n");
  }
  for (const std::string& name : options.presets) {
    const MaterialPreset& material = preset(name);
    const double weight = material.areal_density * kGravity;
    const double c = sbd_cloth::bendingLength(material.bending_rigidity, material.areal_density, kGravity);
    for (int n : options.sizes) {
      // Peirce: the overhang at which the tip chord reaches 41.5 deg, by the secant method on the simulated
      // chord angle, starting from Peirce's 2 c and the elastica's exact overhang.
      double l0 = 2.0 * c, l1 = sbd_cloth::overhangAtChordAngle(c, kPeirceAngle);
      double f0 = settleStrip(material, l0, n).chordAngle() - kPeirceAngle;
      double f1 = settleStrip(material, l1, n).chordAngle() - kPeirceAngle;
      for (int iteration = 0; iteration < 3 && std::abs(f1) > 1e-4 && f1 != f0; ++iteration) {
        const double l2 = l1 - f1 * (l1 - l0) / (f1 - f0);
        l0 = l1;
        f0 = f1;
        l1 = std::clamp(l2, 0.5 * c, 8.0 * c);
        f1 = settleStrip(material, l1, n).chordAngle() - kPeirceAngle;
      }
      const double measured_c = 0.5 * l1;
      for (int ratio = 1; ratio <= 4; ++ratio) {
        const double length = ratio * c;
        const StripResult strip = settleStrip(material, length, n);
        const double elastica = sbd_cloth::solveCantileverElastica(length, material.bending_rigidity, weight).tip_deflection;
        if (options.json) {
          printCommon("cantilever", name, n, strip.vertices, strip.springs, strip.worst, strip.ms_per_step);
          std::printf(
              ", \"bending_length\": %.6g, \"expected_bending_length\": %.6g, \"length_ratio\": %d, "
              "\"tip_deflection\": %.6g, \"elastica_tip_deflection\": %.6g, \"substeps\": %d}\n",
              measured_c, c, ratio, strip.deflection, elastica, strip.substeps);
        } else {
          std::printf("| %s | %d | %.2f | %.2f | %+.1f %% | %d | %.2f | %.2f | %+.1f %% | %d |\n", name.c_str(), n,
                      1e3 * c, 1e3 * measured_c, 100.0 * (measured_c / c - 1.0), ratio, 1e3 * strip.deflection,
                      1e3 * elastica, 100.0 * (strip.deflection / elastica - 1.0), strip.substeps);
        }
        std::fflush(stdout);
      }
    }
  }
}

// --- drape meter ------------------------------------------------------------------------------------------

namespace {

/// A disc of radius `radius` in the xy plane at height z: rings k = 1..N with 6k vertices each (near-equilateral
/// triangles), N = round(n / 2) so that n vertices span the diameter. One ring lies exactly on the support's edge
/// (`support_radius`): N_s = round(N support_radius / radius) rings inside it, N - N_s outside, each part evenly
/// spaced. With rings at k R / N the clamp (the vertices within the support) reached only 8.1 cm at n = 25.
ClothMesh makeDisc(double radius, double support_radius, int n, double z) {
  const int rings = std::max(2, (n + 1) / 2);
  const int inner_rings = std::clamp(static_cast<int>(std::lround(rings * support_radius / radius)), 1, rings - 1);
  auto ringRadius = [&](int k) {
    return k <= inner_rings ? support_radius * k / inner_rings
                            : support_radius + (radius - support_radius) * (k - inner_rings) / (rings - inner_rings);
  };
  std::vector<double> vertices = {0.0, 0.0, z};
  std::vector<int> triangles;
  std::vector<int> first = {0};  // index of each ring's first vertex; ring 0 is the centre
  for (int k = 1; k <= rings; ++k) {
    first.push_back(static_cast<int>(vertices.size() / 3));
    for (int i = 0; i < 6 * k; ++i) {
      const double angle = 2.0 * kPi * i / (6 * k);
      vertices.insert(vertices.end(), {ringRadius(k) * std::cos(angle), ringRadius(k) * std::sin(angle), z});
    }
  }
  // Between ring k-1 (6(k-1) vertices, or the centre) and ring k (6k): walk both rings by angle.
  for (int k = 1; k <= rings; ++k) {
    const int inner_count = k == 1 ? 1 : 6 * (k - 1), outer_count = 6 * k;
    int i = 0, o = 0;
    auto inner = [&](int a) { return first[k - 1] + (a % inner_count); };
    auto outer = [&](int a) { return first[k] + (a % outer_count); };
    while (i < inner_count || o < outer_count) {
      const double next_inner = k == 1 ? 1e9 : (i + 1.0) / inner_count;
      const double next_outer = (o + 1.0) / outer_count;
      if (k == 1 || next_outer <= next_inner) {
        triangles.insert(triangles.end(), {inner(i), outer(o), outer(o + 1)});
        ++o;
        if (k == 1 && o == outer_count) break;
      } else {
        triangles.insert(triangles.end(), {inner(i), outer(o), inner(i + 1)});
        ++i;
      }
    }
  }
  return sbd_cloth::makeInlineMesh(vertices, triangles, {}, "drape disc");
}

/// Area of the union of the triangles projected on the xy plane, m^2, by rasterising on a 1000 x 1000 grid
/// over the square of side 2 * half_extent.
double projectedArea(const std::vector<Vec3>& x, const std::vector<sbd_cloth::Triangle>& triangles,
                     double half_extent) {
  constexpr int kPixels = 1000;
  const double pixel = 2.0 * half_extent / kPixels;
  std::vector<char> covered(kPixels * kPixels, 0);
  for (const sbd_cloth::Triangle& t : triangles) {
    const Vec3 &a = x[t[0]], &b = x[t[1]], &c = x[t[2]];
    const double area2 = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
    if (std::abs(area2) < 1e-18) continue;
    const int x0 = std::max(0, static_cast<int>((std::min({a.x(), b.x(), c.x()}) + half_extent) / pixel));
    const int x1 = std::min(kPixels - 1, static_cast<int>((std::max({a.x(), b.x(), c.x()}) + half_extent) / pixel));
    const int y0 = std::max(0, static_cast<int>((std::min({a.y(), b.y(), c.y()}) + half_extent) / pixel));
    const int y1 = std::min(kPixels - 1, static_cast<int>((std::max({a.y(), b.y(), c.y()}) + half_extent) / pixel));
    for (int py = y0; py <= y1; ++py) {
      for (int px = x0; px <= x1; ++px) {
        const double qx = (px + 0.5) * pixel - half_extent, qy = (py + 0.5) * pixel - half_extent;
        const double w0 = ((b.x() - qx) * (c.y() - qy) - (c.x() - qx) * (b.y() - qy)) / area2;
        const double w1 = ((c.x() - qx) * (a.y() - qy) - (a.x() - qx) * (c.y() - qy)) / area2;
        if (w0 >= 0.0 && w1 >= 0.0 && w0 + w1 <= 1.0) covered[py * kPixels + px] = 1;
      }
    }
  }
  return pixel * pixel * static_cast<double>(std::count(covered.begin(), covered.end(), 1));
}


/// Nodes of a drape: maxima of the rim's projected radius r(theta) around the rim (the last ring's vertices in
/// angular order), counted as rises from below mean - band to above mean + band, band = 15 % of the range.
int countNodes(const std::vector<Vec3>& x, int rim_vertices) {
  std::vector<double> r;
  for (std::size_t v = x.size() - rim_vertices; v < x.size(); ++v) r.push_back(std::hypot(x[v].x(), x[v].y()));
  const double mean = std::accumulate(r.begin(), r.end(), 0.0) / static_cast<double>(r.size());
  const auto [low, high] = std::minmax_element(r.begin(), r.end());
  const double band = 0.15 * (*high - *low);
  int state = 0, nodes = 0;
  for (int pass = 0; pass < 2; ++pass) {  // the first pass finds the state at the rim's start
    for (double radius : r) {
      const int now = radius > mean + band ? 1 : (radius < mean - band ? -1 : 0);
      if (now == 0 || now == state) continue;
      if (pass == 1 && now == 1 && state == -1) ++nodes;
      state = now;
    }
  }
  return nodes;
}

}  // namespace

void drapeMeterExperiment(const FabricRunOptions& options) {
  constexpr double kSpecimenRadius = 0.15, kSupportRadius = 0.09;
  // Settled: the coefficient's last kSettleChecks values, kCheckEvery s apart, lie within kSettledChange (a
  // window of 1.2 s, longer than the swing of the skirt, about 1 s, and sampled 6 times per window so that a
  // swing cannot alias into a flat line). The longest run is options.seconds.
  constexpr double kSettledChange = 0.002, kCheckEvery = 0.2;
  constexpr std::size_t kSettleChecks = 7;
  // The membrane's numerical compliance at most this times the material's on the worst (rim) triangle.
  constexpr double kMembraneTolerance = 1.0;
  const double support = kPi * kSupportRadius * kSupportRadius;
  const double specimen_area = kPi * kSpecimenRadius * kSpecimenRadius;
  if (!options.json) {
    std::printf(
        "\n## drape_meter: Cusick drape coefficient, 30 cm disc clamped between 18 cm discs, until settled (at "
        "most %.1f s), %d specimens\n"
        "\n| preset | n | specimen | vertices | drape coefficient | nodes | settled after s | max stretch (run) | "
        "degenerate (run) | substeps | ms/step |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
        options.seconds, options.specimens);
  }
  for (const std::string& name : options.presets) {
    const MaterialPreset& material = preset(name);
    std::vector<double> means;
    for (int n : options.sizes) {
      std::vector<double> coefficients;
      for (int specimen = 1; specimen <= options.specimens; ++specimen) {
        ClothMesh disc = makeDisc(kSpecimenRadius, kSupportRadius, n, 0.5);
        const int rim_vertices = 6 * std::max(2, (n + 1) / 2);
        // A deterministic out-of-plane ripple of 0.1 mm breaks the mesh's six-fold symmetry, as a real
        // specimen's irregularities do; the fold count is the cloth's, not the mesh's. Each specimen has its own
        // seed: the fold count is multistable (results.md), so one specimen is not a measurement.
        std::mt19937 random(static_cast<unsigned>(specimen));
        std::uniform_real_distribution<double> noise(-1e-4, 1e-4);
        for (Vec3& p : disc.positions) p.z() += noise(random);
        SolverOptions solver_options = presetOptions(material);
        solver_options.bending.pin_ring = 0;
        // The material alone: membrane and rigidity. The lod springs spread point loads at pins and grasps
        // (the clamp holds a whole disc here); their tension-only stiffness (1e-4 m/N, not the preset's) over a
        // span of 2 rings at n = 25 and 50 (23 and 12 mm) moved the coefficient by 6 % at n = 25 (results.md).
        solver_options.bending.model = sbd_cloth::BendingModel::kNone;
        ClothSolver solver(disc, solver_options);
        for (std::size_t v = 0; v < disc.vertexCount(); ++v) {
          const Vec3& p = disc.positions[v];
          if (std::hypot(p.x(), p.y()) <= kSupportRadius + 1e-9) solver.pin(static_cast<VertexIndex>(v));
        }
        solver_options.substeps = std::max(rigiditySubsteps(solver, 1.0 / kRate, 10),
                                           membraneSubsteps(solver, 1.0 / kRate, kMembraneTolerance));
        solver.setOptions(solver_options);
        auto coefficientNow = [&]() {
          const double shadow = projectedArea(solver.positions(), disc.triangles, kSpecimenRadius * 1.05);
          return (shadow - support) / (specimen_area - support);
        };
        Worst worst;
        std::vector<double> times, checks;  // checks: the coefficient every kCheckEvery s
        const int steps = std::max(1, static_cast<int>(std::lround(options.seconds * kRate)));
        const int check_steps = static_cast<int>(std::lround(kCheckEvery * kRate));
        double settled_after = -1.0;
        int s = 0;
        for (; s < steps && settled_after < 0.0; ++s) {
          times.push_back(1e3 * solver.step(1.0 / kRate).step_time);
          worst.add(solver.metrics());
          if ((s + 1) % check_steps != 0) continue;
          checks.push_back(coefficientNow());
          if (checks.size() < kSettleChecks) continue;
          const auto [low, high] = std::minmax_element(checks.end() - kSettleChecks, checks.end());
          if (*high - *low < kSettledChange) settled_after = (s + 1) / kRate;
        }
        std::sort(times.begin(), times.end());
        const double coefficient = coefficientNow();
        const int nodes = countNodes(solver.positions(), rim_vertices);
        coefficients.push_back(coefficient);
        if (!options.out_dir.empty()) {
          std::string file = options.out_dir + "/drape_meter_" + name + "_n" + std::to_string(n);
          if (specimen > 1) file += "_s" + std::to_string(specimen);
          std::ofstream obj(file + ".obj");
          for (const Vec3& p : solver.positions()) obj << "v " << p.x() << " " << p.y() << " " << p.z() << "\n";
          for (const auto& t : disc.triangles) obj << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
        }
        if (options.json) {
          printCommon("drape_meter", name, n, disc.vertexCount(),
                      solver.bendingConstraintCount() + solver.bendingRigidity().size(), worst, times[times.size() / 2]);
          std::printf(
              ", \"specimen\": %d, \"drape_coefficient\": %.6g, \"nodes\": %d, \"settled\": %s, \"seconds\": %.6g, "
              "\"bending_length\": %.6g, \"substeps\": %d}\n",
              specimen, coefficient, nodes, settled_after > 0.0 ? "true" : "false", s / kRate,
              sbd_cloth::bendingLength(material.bending_rigidity, material.areal_density, kGravity),
              solver_options.substeps);
        } else {
          char settled[32];
          if (settled_after > 0.0) std::snprintf(settled, sizeof settled, "%.1f", settled_after);
          else std::snprintf(settled, sizeof settled, "not by %.1f", s / kRate);
          std::printf("| %s | %d | %d | %zu | %.3f | %d | %s | %.3f | %d | %d | %.1f |\n", name.c_str(), n, specimen,
                      disc.vertexCount(), coefficient, nodes, settled, worst.max_stretch, worst.degenerate,
                      solver_options.substeps, times[times.size() / 2]);
        }
        std::fflush(stdout);
      }
      const double mean = std::accumulate(coefficients.begin(), coefficients.end(), 0.0) / coefficients.size();
      const auto [low, high] = std::minmax_element(coefficients.begin(), coefficients.end());
      means.push_back(mean);
      if (!options.json) {
        std::printf("| %s | %d | mean | | **%.3f** (%.3f-%.3f) | | | | | | |\n", name.c_str(), n, mean, *low, *high);
      }
    }
    if (means.size() > 1 && !options.json) {
      const auto [low, high] = std::minmax_element(means.begin(), means.end());
      std::printf("| %s | spread of the means | | | %.1f %% of their mean | | | | | | |\n", name.c_str(),
                  100.0 * (*high - *low) / (std::accumulate(means.begin(), means.end(), 0.0) / means.size()));
    }
  }
}

}  // namespace sbd_cloth_bench
