// sbd_cloth_bench: times the ROS-free solver on N x N vertex grids of 1 m x 1 m hanging from their two top
// corners (or one, --hang corner), for a fixed simulated time at a fixed step, and reports the median wall
// time per step together with the state's quality (max edge stretch, degenerate triangles) at the end. With
// --peer bullet it also runs the same cloth in Bullet's btSoftBody in the same process, interleaved with the
// sbd_cloth runs, at the same vertex count and iteration budget, judged by the same metrics code.
//
//   sbd_cloth_bench [--n 32,64,100,128] [--peer bullet] [--repeat 1] [--substeps 10] [--iterations 1]
//                   [--seconds 2] [--rate 60] [--bullet-iterations 0] [--bullet-bending 2] [--normalized]
//                   [--json] [--hang corners|corner]
//                   [--bending none|crossover|dihedral|isometric|adaptive|lod] [--loose-level 0]
//                   [--tight-level 0] [--pin-ring 1] [--spring-compliance 1e-4] [--bending-compliance 1e4]
//                   [--obstacles] [--bending-rigidity 5e-6] [--stretch-limit 1.2] [--implicit-rigidity]
// --obstacles runs every size twice, interleaved: without obstacles and pressed by 10 colliders (5 boxes, 5
// capsules) plus a 20,000-triangle mesh sphere, and reports the share of the step the contact stage costs.
//                   [--self-collision on|off|both]
// --self-collision both runs every size with self-collision on and off, interleaved, and prints their ratio.
//                   [--threads 1]
// --implicit-rigidity: SolverOptions::implicit_rigidity (the rigidity solved implicitly where the substep is
// too long for its explicit step; the JSON's rigidity_iterations_per_substep counts its iterations).
// --threads N: the solver's threads (SolverOptions::threads; 0 = all cores); a list (--threads 1,2) runs each
// count in turn, interleaved, so that the scaling comes from one run.
#include <sbd_cloth/core/cloth_solver.h>
#include <sbd_cloth/core/obstacle_mesh.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <sstream>
#include <string>
#include <vector>

#ifdef SBD_CLOTH_HAVE_BULLET
#include "bullet_cloth.h"
#endif

namespace {

struct BenchOptions {
  std::vector<int> sizes = {32, 64, 100, 128};
  bool peer_bullet = false;
  int repeat = 1;
  int bullet_iterations = 0;  // 0 = the same budget as sbd_cloth: substeps x iterations
  int bullet_bending = 2;
  int substeps = 10;
  int iterations = 1;
  double seconds = 2.0;
  double rate = 60.0;
  bool normalized = false;
  bool json = false;
  bool one_corner = false;
  bool obstacles = false;
  sbd_cloth::BendingOptions bending;
  bool self_collision_on = false;  // --self-collision on or both
  // --self-collision off (the default, unlike the solver's: Bullet, the peer, has none, and results.md's speed
  // tables were measured without it) or both.
  bool self_collision_off = true;
  std::vector<int> threads = {1};
  double bending_rigidity = -1.0;   // N m; < 0 = the solver's default (the cotton_shirting preset's), 0 = off
  double stretch_limit = -1.0;      // < 0 = the solver's default (1.2), 0 = off
  bool implicit_rigidity = false;
};

struct BenchResult {
  std::string engine;
  int n = 0;
  int substeps = 0, iterations = 0;
  std::size_t vertices = 0, triangles = 0, constraints = 0;
  double median_ms = 0.0, min_ms = 0.0;
  double median_cpu_ms = 0.0;  // process CPU time per step: all threads together, not counting waits
  sbd_cloth::StepMetrics final_metrics;
  int steps = 0;
  std::size_t bending_constraints = 0;
  sbd_cloth::BendingLevels levels;
  double build_ms = 0.0;
  bool self_collision = false;
  int threads = 1;
  double rigidity_iterations_per_substep = 0.0;  // options.implicit_rigidity's CG iterations
};

/// Prints the usage and exits: to stderr with status 2 after a problem, to stdout with status 0 for --help.
[[noreturn]] void usage(const std::string& problem, int status = 2) {
  std::FILE* const out = status == 0 ? stdout : stderr;
  if (status != 0) std::fprintf(out, "sbd_cloth_bench: %s\n", problem.c_str());
  std::fprintf(
      out,
      "usage: sbd_cloth_bench [--n 32,64,100,128] [--peer bullet] [--repeat 1]"
      " [--substeps 10] [--iterations 1] [--seconds 2] [--rate 60] [--bullet-iterations 0] [--bullet-bending "
      "2]"
      " [--normalized] [--json] [--hang corners|corner]"
      " [--bending none|crossover|dihedral|isometric|adaptive|lod] [--loose-level 0] [--tight-level 0]"
      " [--pin-ring 1] [--spring-compliance 1e-4] [--bending-compliance 1e4] [--obstacles]"
      " [--bending-rigidity 5e-6] [--stretch-limit 1.2] [--implicit-rigidity]\n"
      "  [--self-collision on|off|both] [--threads 1]\n");
  std::exit(status);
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
    if (flag == "--help" || flag == "-h") usage("", 0);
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
    } else if (flag == "--peer") {
      const std::string peer = value();
      if (peer != "bullet") usage("--peer takes bullet, got '" + peer + "'");
      options.peer_bullet = true;
    } else if (flag == "--repeat") {
      options.repeat = static_cast<int>(parseNumber(flag, value()));
    } else if (flag == "--bullet-bending") {
      options.bullet_bending = parseLevel(flag, value());
    } else if (flag == "--bullet-iterations") {
      options.bullet_iterations = parseLevel(flag, value());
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
    } else if (flag == "--threads") {
      options.threads.clear();
      std::stringstream list(value());
      std::string item;
      while (std::getline(list, item, ',')) {
        options.threads.push_back(parseLevel("--threads", item.c_str()));  // 0 = all cores
      }
      if (options.threads.empty()) usage("--threads needs a value");
    } else if (flag == "--bending-rigidity") {
      const char* text = value();
      options.bending_rigidity = std::string(text) == "0" ? 0.0 : parseNumber(flag, text);  // 0: off
    } else if (flag == "--stretch-limit") {
      const char* text = value();
      options.stretch_limit = std::string(text) == "0" ? 0.0 : parseNumber(flag, text);  // 0: off
      if (options.stretch_limit != 0.0 && !(options.stretch_limit > 1.0))
        usage(std::string("--stretch-limit needs a number > 1 (times the rest length) or 0 (off), got '") +
              text + "'");
    } else if (flag == "--implicit-rigidity") {
      options.implicit_rigidity = true;
    } else if (flag == "--normalized") {
      options.normalized = true;
    } else if (flag == "--self-collision") {
      const std::string mode = value();
      if (mode != "on" && mode != "off" && mode != "both")
        usage("--self-collision takes on, off or both, got '" + mode + "'");
      options.self_collision_on = mode != "off";
      options.self_collision_off = mode != "on";
    } else if (flag == "--json") {
      options.json = true;
    } else if (flag == "--obstacles") {
      options.obstacles = true;
    } else {
      usage("unknown argument '" + flag + "'");
    }
  }
  return options;
}

int stepCount(const BenchOptions& bench) {
  return std::max(1, static_cast<int>(bench.seconds * bench.rate + 0.5));
}

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

void setTimes(std::vector<double> times_ms, BenchResult* result) {
  std::sort(times_ms.begin(), times_ms.end());
  result->median_ms = times_ms[times_ms.size() / 2];
  result->min_ms = times_ms.front();
  result->steps = static_cast<int>(times_ms.size());
}

/// A UV sphere of 101 x 100 quads: 20,200 triangles, of which the 200 degenerate ones at the poles are dropped:
/// 20,000 remain.
std::shared_ptr<const sbd_cloth::TriangleMeshShape> meshSphere(double radius) {
  constexpr int kRings = 101, kSegments = 100;
  std::vector<sbd_cloth::Vec3> vertices;
  std::vector<sbd_cloth::Triangle> triangles;
  for (int r = 0; r <= kRings; ++r) {
    const double theta = M_PI * r / kRings;
    for (int s = 0; s < kSegments; ++s) {
      const double phi = 2.0 * M_PI * s / kSegments;
      vertices.emplace_back(radius * std::sin(theta) * std::cos(phi), radius * std::sin(theta) * std::sin(phi),
                            radius * std::cos(theta));
    }
  }
  auto index = [](int r, int s) { return r * kSegments + (s % kSegments); };
  for (int r = 0; r < kRings; ++r) {
    for (int s = 0; s < kSegments; ++s) {
      triangles.push_back({index(r, s), index(r + 1, s), index(r + 1, s + 1)});
      triangles.push_back({index(r, s), index(r + 1, s + 1), index(r, s + 1)});
    }
  }
  return std::make_shared<const sbd_cloth::TriangleMeshShape>(vertices, triangles);
}

/// Ten primitives and the mesh sphere pressing into the curtain (plane y = 0, x 0..1 m, z 0..-1 m) from +y.
std::vector<sbd_cloth::Obstacle> benchObstacles() {
  using sbd_cloth::Isometry3;
  using sbd_cloth::Obstacle;
  using sbd_cloth::Vec3;
  std::vector<Obstacle> obstacles;
  for (int k = 0; k < 5; ++k) {
    Isometry3 pose = Isometry3::Identity();
    pose.translation() = Vec3(0.1 + 0.2 * k, 0.015, -0.15);
    obstacles.push_back(Obstacle::box(pose, Vec3(0.05, 0.02, 0.05)));
    pose.translation() = Vec3(0.1 + 0.2 * k, 0.02, -0.85);
    pose.linear() = Eigen::AngleAxisd(M_PI / 2, Vec3::UnitY()).toRotationMatrix();  // axis along x
    obstacles.push_back(Obstacle::capsule(pose, 0.05, 0.025));
  }
  Isometry3 pose = Isometry3::Identity();
  pose.translation() = Vec3(0.5, 0.2, -0.5);
  obstacles.push_back(Obstacle::triangleMesh(pose, meshSphere(0.22)));
  return obstacles;
}

BenchResult runSbdHangingCloth(int n, const BenchOptions& bench, int threads, bool self_collision,
                               bool with_obstacles = false) {
  sbd_cloth::GridSpec grid;
  grid.nx = grid.ny = n;
  // Two corners: a curtain hanging in the vertical xz plane. One corner: the cloth starts flat (xy plane) and
  // falls, swinging down from the pinned corner (a vertical start could only deform in its own plane).
  grid.plane = bench.one_corner ? sbd_cloth::GridPlane::kXY : sbd_cloth::GridPlane::kXZ;
  sbd_cloth::SolverOptions options;
  options.substeps = bench.substeps;
  options.iterations = bench.iterations;
  options.normalize_stretch = options.normalize_shear = bench.normalized;
  options.bending = bench.bending;
  options.self_collision.enabled = self_collision;
  options.threads = threads;
  if (bench.bending_rigidity >= 0.0) options.bending_rigidity = bench.bending_rigidity;
  if (bench.stretch_limit >= 0.0) options.stretch_limit = bench.stretch_limit;
  options.implicit_rigidity = bench.implicit_rigidity;
  const sbd_cloth::ClothMesh mesh = sbd_cloth::makeGridMesh(grid);
  const auto build_start = std::chrono::steady_clock::now();
  sbd_cloth::ClothSolver solver(mesh, options);
  solver.pin(0);
  if (!bench.one_corner) solver.pin(n - 1);
  if (with_obstacles) solver.setObstacles(benchObstacles());
  const double build_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - build_start).count();

  std::vector<double> times, cpu_times;
  long rigidity_iterations = 0;
  for (int s = 0; s < stepCount(bench); ++s) {
    const std::clock_t cpu_start = std::clock();
    const sbd_cloth::StepMetrics& metrics = solver.step(1.0 / bench.rate);
    times.push_back(1e3 * metrics.step_time);
    rigidity_iterations += metrics.rigidity_iterations;
    cpu_times.push_back(1e3 * static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC);
  }

  BenchResult result;
  result.engine = with_obstacles ? "sbd_cloth+obstacles" : "sbd_cloth";
  result.n = n;
  result.substeps = bench.substeps;
  result.iterations = bench.iterations;
  result.vertices = solver.positions().size();
  result.triangles = solver.strainTriangles().size();
  result.constraints = solver.constraintCount();
  result.bending_constraints = solver.bendingConstraintCount();
  result.levels = solver.bendingLevels();
  result.build_ms = build_ms;
  result.threads = solver.threadCount();
  setTimes(std::move(times), &result);
  result.median_cpu_ms = median(std::move(cpu_times));
  result.final_metrics = solver.metrics();
  result.self_collision = self_collision;
  result.rigidity_iterations_per_substep =
      static_cast<double>(rigidity_iterations) / (static_cast<double>(stepCount(bench)) * bench.substeps);
  return result;
}

int bulletIterations(const BenchOptions& bench) {
  return bench.bullet_iterations > 0 ? bench.bullet_iterations : bench.substeps * bench.iterations;
}

#ifdef SBD_CLOTH_HAVE_BULLET
BenchResult runBulletHangingCloth(int n, const BenchOptions& bench) {
  const sbd_cloth_bench::BulletClothRun run = sbd_cloth_bench::runBulletHangingCloth(
      n, stepCount(bench), 1.0 / bench.rate, bulletIterations(bench), bench.one_corner, bench.bullet_bending);
  // Bullet's state judged by sbd_cloth's metrics, on Bullet's own mesh.
  const sbd_cloth::ClothMesh mesh = sbd_cloth::makeInlineMesh(run.rest_vertices, run.triangles);
  const sbd_cloth::MeshTopology topology(mesh);
  const std::vector<sbd_cloth::StrainTriangleRest> triangles = sbd_cloth::makeStrainTriangles(mesh);
  sbd_cloth::MetricsCalculator metrics(topology, mesh.positions, triangles);

  BenchResult result;
  result.engine = "bullet";
  result.n = n;
  result.substeps = 1;
  result.iterations = bulletIterations(bench);
  result.vertices = mesh.vertexCount();
  result.triangles = mesh.triangleCount();
  result.constraints = run.links;
  setTimes(run.step_ms, &result);
  result.median_cpu_ms = median(run.step_cpu_ms);
  metrics.compute(run.positions, run.velocities, run.masses, &result.final_metrics);
  return result;
}
#endif

/// The median of each number over repeated runs (the state metrics of the middle run by time).
BenchResult medianOf(std::vector<BenchResult> runs) {
  std::sort(runs.begin(), runs.end(),
            [](const BenchResult& a, const BenchResult& b) { return a.median_ms < b.median_ms; });
  return runs[runs.size() / 2];
}

/// The engine's name in the text table: sbd_sc for sbd_cloth with self-collision.
std::string displayName(const BenchResult& r) {
  return r.engine == "sbd_cloth" && r.self_collision ? "sbd_sc" : r.engine;
}

void printResult(const BenchOptions& bench, const BenchResult& r) {
  if (bench.json) {
    const bool sbd = r.engine.rfind("sbd_cloth", 0) == 0;
    std::printf(
        "{\"engine\": \"%s\", \"n\": %d, \"vertices\": %zu, \"triangles\": %zu, \"constraints\": %zu, "
        "\"substeps\": %d, \"iterations\": %d, \"steps\": %d, \"repeat\": %d, \"ms_per_step\": %.4f, "
        "\"ms_per_step_min\": %.4f, \"max_stretch\": %.5f, \"mean_stretch\": %.5f, "
        "\"max_green_strain\": %.5f, \"degenerate\": %d, \"edges_over_10pct\": %d, \"min_area_ratio\": %.5f, "
        "\"kinetic_energy\": %.6g, \"recoveries\": %d, \"normalized\": %s, \"hang\": \"%s\", \"bending\": "
        "\"%s\", \"bending_constraints\": %zu, \"loose_level\": %d, \"tight_level\": %d, \"build_ms\": "
        "%.3f, \"self_collision\": %s, \"self_contacts\": %d, \"threads\": %d, \"ns_per_vertex_substep\": "
        "%.3f, \"cpu_ms_per_step\": %.4f, \"implicit_rigidity\": %s, \"rigidity_iterations_per_substep\": "
        "%.3f}\n",
        r.engine.c_str(), r.n, r.vertices, r.triangles, r.constraints, r.substeps, r.iterations, r.steps,
        bench.repeat, r.median_ms, r.min_ms, r.final_metrics.max_stretch, r.final_metrics.mean_stretch,
        r.final_metrics.max_green_strain, r.final_metrics.degenerate_triangles,
        r.final_metrics.edges_over_10pct, r.final_metrics.min_area_ratio, r.final_metrics.kinetic_energy,
        r.final_metrics.recoveries, sbd && bench.normalized ? "true" : "false",
        bench.one_corner ? "corner" : "corners",
        sbd ? sbd_cloth::bendingModelName(bench.bending.model)
            : (bench.bullet_bending >= 2 ? "bullet_ring_links" : "none"),
        r.bending_constraints, r.levels.loose, r.levels.tight, r.build_ms,
        r.self_collision ? "true" : "false", r.final_metrics.self_contacts, r.threads,
        1e6 * r.median_ms / (static_cast<double>(r.vertices) * r.substeps), r.median_cpu_ms,
        sbd && bench.implicit_rigidity ? "true" : "false", r.rigidity_iterations_per_substep);
  } else {
    const std::string levels = std::to_string(r.levels.loose) + "/" + std::to_string(r.levels.tight);
    const std::string engine = displayName(r);
    std::printf("%-9s %6d %7d %9zu %10zu %12zu %9zu %7s %14.3f %11.3f %12.4f %11d %8d\n", engine.c_str(), r.n,
                r.threads, r.vertices, r.triangles, r.constraints, r.bending_constraints, levels.c_str(),
                r.median_ms, r.min_ms, r.final_metrics.max_stretch, r.final_metrics.degenerate_triangles,
                r.final_metrics.self_contacts);
  }
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  const BenchOptions bench = parseArguments(argc, argv);
#ifndef SBD_CLOTH_HAVE_BULLET
  if (bench.peer_bullet) {
    std::fprintf(stderr,
                 "sbd_cloth_bench: the bullet peer is unavailable: this build found no Bullet (install "
                 "libbullet-dev and rebuild)\n");
    return 2;
  }
#endif
  if (!bench.json) {
    std::printf(
        "sbd_cloth_bench: 1 m x 1 m grid hanging from %s, %.2f s at %.0f Hz, medians of %d interleaved runs; "
        "sbd_cloth: %d substeps x %d iterations, %s strain, bending %s",
        bench.one_corner ? "one corner" : "two corners", bench.seconds, bench.rate, bench.repeat,
        bench.substeps, bench.iterations, bench.normalized ? "normalised" : "Green",
        sbd_cloth::bendingModelName(bench.bending.model));
    if (bench.peer_bullet) {
      std::printf("; bullet: 1 step x %d iterations, bending links at distance %d", bulletIterations(bench),
                  bench.bullet_bending);
    }
    std::printf("; self-collision %s (sbd_sc: on)",
                bench.self_collision_on && bench.self_collision_off ? "on and off"
                : bench.self_collision_on                          ? "on"
                                                                   : "off");
    std::printf("\n%-9s %6s %7s %9s %10s %12s %9s %7s %14s %11s %12s %11s %8s\n", "engine", "n", "threads",
                "vertices", "triangles", "constraints", "bending", "levels", "ms/step (med)", "ms (min)",
                "max stretch", "degenerate", "contacts");
  }
  const int first_threads = bench.threads.front();
  for (int n : bench.sizes) {
    if (bench.obstacles) {
      std::vector<BenchResult> plain_runs, obstacle_runs;
      for (int r = 0; r < bench.repeat; ++r) {
        plain_runs.push_back(runSbdHangingCloth(n, bench, first_threads, false));
        obstacle_runs.push_back(runSbdHangingCloth(n, bench, first_threads, false, true));
      }
      const BenchResult plain = medianOf(plain_runs), with = medianOf(obstacle_runs);
      printResult(bench, plain);
      printResult(bench, with);
      const double share = (with.median_ms - plain.median_ms) / with.median_ms;
      if (bench.json) {
        std::printf("{\"engine\": \"obstacle_share\", \"n\": %d, \"obstacle_share_of_step\": %.4f}\n", n, share);
      } else {
        std::printf("%-9s %6d   10 primitives + a 20,000-triangle mesh cost %.1f %% of the step\n", "share", n,
                    100.0 * share);
      }
      std::fflush(stdout);
      continue;
    }
    // Per thread count: the runs with self-collision on and off (either may be empty).
    std::vector<std::vector<BenchResult>> on_runs(bench.threads.size()), off_runs(bench.threads.size());
    std::vector<BenchResult> bullet_runs;
    // Interleaved, so that the shared machine's load drifts over both engines and all variants alike.
    for (int r = 0; r < bench.repeat; ++r) {
      for (std::size_t t = 0; t < bench.threads.size(); ++t) {
        if (bench.self_collision_on) on_runs[t].push_back(runSbdHangingCloth(n, bench, bench.threads[t], true));
        if (bench.self_collision_off) off_runs[t].push_back(runSbdHangingCloth(n, bench, bench.threads[t], false));
      }
#ifdef SBD_CLOTH_HAVE_BULLET
      if (bench.peer_bullet) bullet_runs.push_back(runBulletHangingCloth(n, bench));
#endif
    }
    // The medians compared with Bullet and across thread counts: the self-collision runs when there are any.
    std::vector<BenchResult> sbd;
    for (std::size_t t = 0; t < bench.threads.size(); ++t) {
      if (!on_runs[t].empty()) printResult(bench, medianOf(on_runs[t]));
      if (!off_runs[t].empty()) printResult(bench, medianOf(off_runs[t]));
      sbd.push_back(medianOf(on_runs[t].empty() ? off_runs[t] : on_runs[t]));
      if (on_runs[t].empty() || off_runs[t].empty()) continue;
      const double ratio = medianOf(on_runs[t]).median_ms / medianOf(off_runs[t]).median_ms;
      if (bench.json) {
        std::printf(
            "{\"engine\": \"self_collision_ratio\", \"n\": %d, \"threads\": %d, \"on_ms_over_off_ms\": %.4f}\n",
            n, bench.threads[t], ratio);
      } else {
        std::printf("%-9s %6d   a step with self-collision costs %.2fx the step without (%d threads)\n", "ratio",
                    n, ratio, bench.threads[t]);
      }
    }
    // The scaling of each engine that ran (with and without self-collision), named: the two scale differently
    // (self-collision runs on one thread).
    for (const auto* runs : {&on_runs, &off_runs}) {
      if ((*runs)[0].empty()) continue;
      const BenchResult first = medianOf((*runs)[0]);
      for (std::size_t t = 1; t < runs->size(); ++t) {
        const BenchResult other = medianOf((*runs)[t]);
        const double scaling = first.median_ms / other.median_ms;
        if (bench.json) {
          std::printf(
              "{\"engine\": \"scaling\", \"n\": %d, \"self_collision\": %s, \"threads\": %d, "
              "\"over_threads\": %d, \"speedup\": %.4f}\n",
              n, other.self_collision ? "true" : "false", other.threads, first.threads, scaling);
        } else {
          std::printf("%-9s %6d   %s: %d threads are %.2fx as fast as %d\n", "scaling", n,
                      displayName(other).c_str(), other.threads, scaling, first.threads);
        }
      }
    }
    if (bullet_runs.empty()) continue;
    const BenchResult bullet = medianOf(bullet_runs);
    printResult(bench, bullet);
    const double speedup = bullet.median_ms / sbd[0].median_ms;
    const double stretch_ratio = bullet.final_metrics.max_stretch / sbd[0].final_metrics.max_stretch;
    if (bench.json) {
      std::printf(
          "{\"engine\": \"ratio\", \"n\": %d, \"self_collision\": %s, \"bullet_ms_over_sbd_cloth_ms\": "
          "%.4f, \"bullet_stretch_over_sbd_cloth_stretch\": %.4f}\n",
          n, sbd[0].self_collision ? "true" : "false", speedup, stretch_ratio);
    } else {
      std::printf("%-9s %6d   %s (%d threads) is %.2fx faster per step; bullet's max stretch is %.2fx %s's\n",
                  "ratio", n, displayName(sbd[0]).c_str(), sbd[0].threads, speedup, stretch_ratio,
                  displayName(sbd[0]).c_str());
    }
    std::fflush(stdout);
  }
  return 0;
}
