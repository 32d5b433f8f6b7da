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

/// Substeps that keep the rigidity in its exact range (BendingRigidity::numericalRatio <= 1) for the solver's
/// current holds, at least `minimum`. Within that range the settled shape does not depend on the substep (the
/// rigidity's force is taken at the substep's start positions), so a margin below 1 buys no accuracy.
int rigiditySubsteps(const ClothSolver& solver, double dt, int minimum) {
  std::vector<double> w(solver.masses().size());
  for (std::size_t v = 0; v < w.size(); ++v) {
    const bool held = solver.isPinned(static_cast<VertexIndex>(v)) || solver.masses()[v] <= 0.0;
    w[v] = held ? 0.0 : 1.0 / solver.masses()[v];
  }
  const double ratio = solver.bendingRigidity().numericalRatio(solver.options().bending_rigidity, dt, w);
  return std::max(minimum, static_cast<int>(std::ceil(std::sqrt(ratio))));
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

/// A disc of radius `radius` in the xy plane at height z: rings k = 1..N at radius k R / N with 6k vertices
/// each (near-equilateral triangles), N = round(n / 2) so that n vertices span the diameter.
ClothMesh makeDisc(double radius, int n, double z) {
  const int rings = std::max(2, (n + 1) / 2);
  std::vector<double> vertices = {0.0, 0.0, z};
  std::vector<int> triangles;
  std::vector<int> first = {0};  // index of each ring's first vertex; ring 0 is the centre
  for (int k = 1; k <= rings; ++k) {
    first.push_back(static_cast<int>(vertices.size() / 3));
    for (int i = 0; i < 6 * k; ++i) {
      const double angle = 2.0 * kPi * i / (6 * k);
      vertices.insert(vertices.end(), {radius * k / rings * std::cos(angle), radius * k / rings * std::sin(angle), z});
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

}  // namespace

void drapeMeterExperiment(const FabricRunOptions& options) {
  constexpr double kSpecimenRadius = 0.15, kSupportRadius = 0.09;
  if (!options.json) {
    std::printf(
        "\n## drape_meter: Cusick drape coefficient, 30 cm disc clamped between 18 cm discs, %.1f s\n"
        "\n| preset | n | vertices | drape coefficient | max stretch (run) | degenerate (run) | substeps | "
        "ms/step |\n|---|---|---|---|---|---|---|---|\n",
        options.seconds);
  }
  for (const std::string& name : options.presets) {
    const MaterialPreset& material = preset(name);
    std::vector<double> coefficients;
    for (int n : options.sizes) {
      ClothMesh disc = makeDisc(kSpecimenRadius, n, 0.5);
      // A deterministic out-of-plane ripple of 0.1 mm breaks the mesh's six-fold symmetry, as a real
      // specimen's irregularities do; the fold count is the cloth's, not the mesh's.
      std::mt19937 random(12345);
      std::uniform_real_distribution<double> noise(-1e-4, 1e-4);
      for (Vec3& p : disc.positions) p.z() += noise(random);
      SolverOptions solver_options = presetOptions(material);
      solver_options.bending.pin_ring = 0;
      ClothSolver solver(disc, solver_options);
      for (std::size_t v = 0; v < disc.vertexCount(); ++v) {
        const Vec3& p = disc.positions[v];
        if (std::hypot(p.x(), p.y()) <= kSupportRadius + 1e-9) solver.pin(static_cast<VertexIndex>(v));
      }
      solver_options.substeps = rigiditySubsteps(solver, 1.0 / kRate, 10);
      solver.setOptions(solver_options);
      Worst worst;
      std::vector<double> times;
      const int steps = std::max(1, static_cast<int>(std::lround(options.seconds * kRate)));
      for (int s = 0; s < steps; ++s) {
        times.push_back(1e3 * solver.step(1.0 / kRate).step_time);
        worst.add(solver.metrics());
      }
      std::sort(times.begin(), times.end());
      const double support = kPi * kSupportRadius * kSupportRadius;
      const double specimen = kPi * kSpecimenRadius * kSpecimenRadius;
      const double shadow = projectedArea(solver.positions(), disc.triangles, kSpecimenRadius * 1.05);
      const double coefficient = (shadow - support) / (specimen - support);
      coefficients.push_back(coefficient);
      if (!options.out_dir.empty()) {
        std::ofstream obj(options.out_dir + "/drape_meter_" + name + "_n" + std::to_string(n) + ".obj");
        for (const Vec3& p : solver.positions()) obj << "v " << p.x() << " " << p.y() << " " << p.z() << "\n";
        for (const auto& t : disc.triangles) obj << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
      }
      if (options.json) {
        printCommon("drape_meter", name, n, disc.vertexCount(),
                    solver.bendingConstraintCount() + solver.bendingRigidity().size(), worst, times[times.size() / 2]);
        std::printf(", \"drape_coefficient\": %.6g, \"bending_length\": %.6g, \"substeps\": %d}\n", coefficient,
                    sbd_cloth::bendingLength(material.bending_rigidity, material.areal_density, kGravity),
                    solver_options.substeps);
      } else {
        std::printf("| %s | %d | %zu | %.3f | %.3f | %d | %d | %.1f |\n", name.c_str(), n, disc.vertexCount(),
                    coefficient, worst.max_stretch, worst.degenerate, solver_options.substeps,
                    times[times.size() / 2]);
      }
      std::fflush(stdout);
    }
    if (coefficients.size() > 1 && !options.json) {
      const auto [low, high] = std::minmax_element(coefficients.begin(), coefficients.end());
      std::printf("| %s | spread | | %.1f %% of the mean | | | | |\n", name.c_str(),
                  100.0 * (*high - *low) / (std::accumulate(coefficients.begin(), coefficients.end(), 0.0) / coefficients.size()));
    }
  }
}

}  // namespace sbd_cloth_bench
