// sbd_cloth_bench: times the ROS-free solver on N x N vertex grids of 1 m x 1 m hanging from their two top
// corners, for a fixed simulated time at a fixed step, and reports the median wall time per step together
// with the state's quality (max edge stretch, degenerate triangles) at the end. With --engine bullet it runs
// the same cloth in Bullet's btSoftBody in the same process, judged by the same metrics.
//
//   sbd_cloth_bench [--n 32,64,100,128] [--engine sbd,bullet] [--substeps 10] [--iterations 1]
//                   [--seconds 2] [--rate 60] [--bullet-iterations 10] [--normalized] [--json]
//                   [--hang corners|corner] [--bending none|crossover|dihedral|isometric|adaptive|lod]
//                   [--loose-level 0] [--tight-level 0] [--pin-ring 1] [--spring-compliance 1e-3]
#include <sbd_cloth/core/cloth_solver.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "bullet_cloth.h"

namespace {

struct BenchOptions {
  std::vector<int> sizes = {32, 64, 100, 128};
  std::vector<std::string> engines = {"sbd"};
  int bullet_iterations = 10;
  int substeps = 10;
  int iterations = 1;
  double seconds = 2.0;
  double rate = 60.0;
  bool normalized = false;
  bool json = false;
  bool one_corner = false;
  sbd_cloth::BendingOptions bending;
};

struct BenchResult {
  std::string engine;
  int n = 0;
  int substeps = 0, iterations = 0;
  std::size_t vertices = 0, triangles = 0, constraints = 0;
  double median_ms = 0.0, min_ms = 0.0;
  sbd_cloth::StepMetrics final_metrics;
  int steps = 0;
  std::size_t bending_constraints = 0;
  sbd_cloth::BendingLevels levels;
  double build_ms = 0.0;
};

[[noreturn]] void usage(const std::string& problem) {
  std::fprintf(
      stderr,
      "sbd_cloth_bench: %s\nusage: sbd_cloth_bench [--n 32,64,100,128] [--substeps 10] [--iterations 1]"
      " [--seconds 2] [--rate 60] [--normalized] [--json] [--hang corners|corner]"
      " [--bending none|crossover|dihedral|isometric|adaptive|lod] [--loose-level 0] [--tight-level 0]"
      " [--pin-ring 1] [--spring-compliance 1e-3] [--bending-compliance 1e4]\n",
      problem.c_str());
  std::exit(2);
}

double parseNumber(const std::string& flag, const char* text, double minimum = 0.0) {
  char* end = nullptr;
  const double value = std::strtod(text, &end);
  const bool in_range = minimum == 0.0 ? value > 0.0 : value >= minimum;
  if (end == text || *end != '\0' || !in_range) usage(flag + " needs a positive number, got '" + text + "'");
  return value;
}

int parseLevel(const std::string& flag, const char* text) {
  char* end = nullptr;
  const long value = std::strtol(text, &end, 10);
  if (end == text || *end != '\0' || value < 0 || value > 1000)
    usage(flag + " needs an integer 0..1000, got '" + text + "'");
  return static_cast<int>(value);
}

BenchOptions parseArguments(int argc, char** argv) {
  BenchOptions options;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) usage(flag + " needs a value");
      return argv[++i];
    };
    if (flag == "--n") {
      options.sizes.clear();
      std::stringstream list(value());
      std::string item;
      while (std::getline(list, item, ',')) {
        const double n = parseNumber("--n", item.c_str());
        if (n < 2 || n != static_cast<int>(n)) usage("--n needs integers >= 2, got '" + item + "'");
        options.sizes.push_back(static_cast<int>(n));
      }
    } else if (flag == "--engine") {
      options.engines.clear();
      std::stringstream list(value());
      std::string item;
      while (std::getline(list, item, ',')) {
        if (item != "sbd" && item != "bullet") usage("--engine takes sbd and/or bullet, got '" + item + "'");
        options.engines.push_back(item);
      }
    } else if (flag == "--bullet-iterations") {
      options.bullet_iterations = static_cast<int>(parseNumber(flag, value()));
    } else if (flag == "--substeps") {
      options.substeps = static_cast<int>(parseNumber(flag, value()));
    } else if (flag == "--iterations") {
      options.iterations = static_cast<int>(parseNumber(flag, value()));
    } else if (flag == "--seconds") {
      options.seconds = parseNumber(flag, value());
    } else if (flag == "--rate") {
      options.rate = parseNumber(flag, value());
    } else if (flag == "--hang") {
      const std::string hang = value();
      if (hang != "corner" && hang != "corners") usage("--hang takes corner or corners, got '" + hang + "'");
      options.one_corner = hang == "corner";
    } else if (flag == "--bending") {
      const std::string name = value();
      const auto model = sbd_cloth::parseBendingModel(name);
      if (!model)
        usage("--bending takes none, crossover, dihedral, isometric, adaptive or lod, got '" + name + "'");
      options.bending.model = *model;
    } else if (flag == "--loose-level") {
      options.bending.loose_level = parseLevel(flag, value());
    } else if (flag == "--tight-level") {
      options.bending.tight_level = parseLevel(flag, value());
    } else if (flag == "--pin-ring") {
      options.bending.pin_ring = parseLevel(flag, value());
    } else if (flag == "--spring-compliance") {
      options.bending.spring_compliance = parseNumber(flag, value());
    } else if (flag == "--bending-compliance") {
      options.bending.bending_compliance = parseNumber(flag, value());
    } else if (flag == "--normalized") {
      options.normalized = true;
    } else if (flag == "--json") {
      options.json = true;
    } else {
      usage("unknown argument '" + flag + "'");
    }
  }
  return options;
}

int stepCount(const BenchOptions& bench) {
  return std::max(1, static_cast<int>(bench.seconds * bench.rate + 0.5));
}

void setTimes(std::vector<double> times_ms, BenchResult* result) {
  std::sort(times_ms.begin(), times_ms.end());
  result->median_ms = times_ms[times_ms.size() / 2];
  result->min_ms = times_ms.front();
  result->steps = static_cast<int>(times_ms.size());
}

BenchResult runSbdHangingCloth(int n, const BenchOptions& bench) {
  sbd_cloth::GridSpec grid;
  grid.nx = grid.ny = n;
  grid.plane = sbd_cloth::GridPlane::kXZ;
  sbd_cloth::SolverOptions options;
  options.substeps = bench.substeps;
  options.iterations = bench.iterations;
  options.normalize_stretch = options.normalize_shear = bench.normalized;
  options.bending = bench.bending;
  const sbd_cloth::ClothMesh mesh = sbd_cloth::makeGridMesh(grid);
  const auto build_start = std::chrono::steady_clock::now();
  sbd_cloth::ClothSolver solver(mesh, options);
  solver.pin(0);
  if (!bench.one_corner) solver.pin(n - 1);
  const double build_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - build_start).count();

  std::vector<double> times;
  for (int s = 0; s < stepCount(bench); ++s) times.push_back(1e3 * solver.step(1.0 / bench.rate).step_time);

  BenchResult result;
  result.engine = "sbd";
  result.n = n;
  result.substeps = bench.substeps;
  result.iterations = bench.iterations;
  result.vertices = solver.positions().size();
  result.triangles = solver.strainTriangles().size();
  result.constraints = solver.constraintCount();
  result.bending_constraints = solver.bendingConstraintCount();
  result.levels = solver.bendingLevels();
  result.build_ms = build_ms;
  setTimes(std::move(times), &result);
  result.final_metrics = solver.metrics();
  return result;
}

BenchResult runBulletHangingCloth(int n, const BenchOptions& bench) {
  const sbd_cloth_bench::BulletClothRun run = sbd_cloth_bench::runBulletHangingCloth(
      n, stepCount(bench), 1.0 / bench.rate, bench.bullet_iterations, bench.one_corner);
  // Bullet's state judged by sbd_cloth's metrics, on Bullet's own mesh.
  const sbd_cloth::ClothMesh mesh = sbd_cloth::makeInlineMesh(run.rest_vertices, run.triangles);
  const sbd_cloth::MeshTopology topology(mesh);
  const std::vector<sbd_cloth::StrainTriangleRest> triangles = sbd_cloth::makeStrainTriangles(mesh);
  sbd_cloth::MetricsCalculator metrics(topology, mesh.positions, triangles);

  BenchResult result;
  result.engine = "bullet";
  result.n = n;
  result.substeps = 1;
  result.iterations = bench.bullet_iterations;
  result.vertices = mesh.vertexCount();
  result.triangles = mesh.triangleCount();
  result.constraints = run.links;
  setTimes(run.step_ms, &result);
  metrics.compute(run.positions, run.velocities, run.masses, &result.final_metrics);
  return result;
}

}  // namespace

int main(int argc, char** argv) {
  const BenchOptions bench = parseArguments(argc, argv);
  if (!bench.json) {
    std::printf(
        "sbd_cloth_bench: 1 m x 1 m grid hanging from %s, %.2f s at %.0f Hz; sbd: %d substeps x %d "
        "iterations, %s strain, bending %s; bullet: 1 step x %d iterations\n",
        bench.one_corner ? "one corner" : "two corners", bench.seconds, bench.rate, bench.substeps,
        bench.iterations, bench.normalized ? "normalised" : "Green",
        sbd_cloth::bendingModelName(bench.bending.model), bench.bullet_iterations);
    std::printf("%-7s %6s %9s %10s %12s %9s %7s %14s %11s %12s %11s\n", "engine", "n", "vertices",
                "triangles", "constraints", "bending", "levels", "ms/step (med)", "ms (min)", "max stretch",
                "degenerate");
  }
  for (int n : bench.sizes) {
    for (const std::string& engine : bench.engines) {
      const BenchResult r = engine == "sbd" ? runSbdHangingCloth(n, bench) : runBulletHangingCloth(n, bench);
      if (bench.json) {
        std::printf(
            "{\"engine\": \"%s\", \"n\": %d, \"vertices\": %zu, \"triangles\": %zu, \"constraints\": %zu, "
            "\"substeps\": %d, \"iterations\": %d, \"steps\": %d, \"ms_per_step\": %.4f, "
            "\"ms_per_step_min\": %.4f, \"max_stretch\": %.5f, \"mean_stretch\": %.5f, "
            "\"max_green_strain\": %.5f, \"degenerate\": %d, \"kinetic_energy\": %.6g, \"recoveries\": %d, "
            "\"normalized\": %s, \"hang\": \"%s\", \"bending\": \"%s\", \"bending_constraints\": %zu, "
            "\"loose_level\": %d, \"tight_level\": %d, \"build_ms\": %.3f}\n",
            r.engine.c_str(), r.n, r.vertices, r.triangles, r.constraints, r.substeps, r.iterations, r.steps,
            r.median_ms, r.min_ms, r.final_metrics.max_stretch, r.final_metrics.mean_stretch,
            r.final_metrics.max_green_strain, r.final_metrics.degenerate_triangles,
            r.final_metrics.kinetic_energy, r.final_metrics.recoveries,
            engine == "sbd" && bench.normalized ? "true" : "false", bench.one_corner ? "corner" : "corners",
            engine == "sbd" ? sbd_cloth::bendingModelName(bench.bending.model) : "bullet_links",
            r.bending_constraints, r.levels.loose, r.levels.tight, r.build_ms);
      } else {
        const std::string levels = std::to_string(r.levels.loose) + "/" + std::to_string(r.levels.tight);
        std::printf("%-7s %6d %9zu %10zu %12zu %9zu %7s %14.3f %11.3f %12.4f %11d\n", r.engine.c_str(), r.n,
                    r.vertices, r.triangles, r.constraints, r.bending_constraints, levels.c_str(),
                    r.median_ms, r.min_ms, r.final_metrics.max_stretch, r.final_metrics.degenerate_triangles);
      }
      std::fflush(stdout);
    }
  }
  return 0;
}
