// sbd_cloth_experiment: the paper's figures (Kim 2023, docs/algorithm.md) as numbers (docs/results.md). Runs
// named experiments on 1 m x 1 m grids at several resolutions and on the repository's non-grid meshes, for
// each bending model, and prints markdown tables, or with --json one JSON object per line. With --out DIR it
// also writes every final shape as an OBJ file plus a .stretch file (max edge stretch per triangle) for
// scripts/plot_results.py.
//
// The fabric experiments (cantilever, drape_meter: bench/fabric_experiments.h) run per material preset.
//
//   sbd_cloth_experiment [--experiment hang_corner,drape,lod_savings,material,meshes,cantilever,drape_meter]
//                        [--n 25,50,100] [--models none,crossover,dihedral,isometric,adaptive,lod]
//                        [--presets cotton_shirting,denim,...] [--seconds 3] [--rate 60]
//                        [--savings-level 4] [--mesh-dir DIR] [--out DIR] [--json] [--compression-springs]
//                        [--substeps 10] [--spring-compliance 1e-4] [--bending-rigidity 5e-6] [--specimens 4]
//                        [--stretch-limit 1.2]
// The meshes experiment reads disc.obj and hexagon_uv.obj from --mesh-dir (and builds a jittered and a
// quad-triangulated square itself), by default the package's share
// directory next to the executable (<prefix>/share/sbd_cloth/meshes for <prefix>/lib/sbd_cloth/), where the
// build copies them (devel space) and `catkin_make install` installs them: no path of the source tree is
// compiled in.
// --experiment self_collision (not in the default list, it has its own fixed scenes and durations): the fold
// in half at 2 m/s and the crumple, with self-collision on and off.
#include "fabric_experiments.h"

#include <sbd_cloth/core/cloth_solver.h>
#include <sbd_cloth/core/material_presets.h>

#include "self_collision_scenes.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>


namespace {

using sbd_cloth::BendingModel;
using sbd_cloth::ClothMesh;
using sbd_cloth::SolverOptions;
using sbd_cloth::Vec3;
using sbd_cloth::VertexIndex;

const char* const kAllExperiments[] = {"hang_corner", "drape",      "lod_savings", "material",
                                       "meshes",      "cantilever", "drape_meter"};
const char* const kOtherExperiments[] = {"self_collision"};
const BendingModel kAllModels[] = {BendingModel::kNone,     BendingModel::kCrossover,
                                   BendingModel::kDihedral, BendingModel::kIsometric,
                                   BendingModel::kAdaptive, BendingModel::kLod};

struct Options {
  std::vector<std::string> experiments{std::begin(kAllExperiments), std::end(kAllExperiments)};
  std::vector<int> sizes = {25, 50, 100};
  std::vector<BendingModel> models{std::begin(kAllModels), std::end(kAllModels)};
  double seconds = 3.0;
  double rate = 60.0;
  int savings_level = 4;
  std::string mesh_dir;  // empty: defaultMeshDir()
  std::string out_dir;
  bool json = false;
  bool compression_springs = false;
  int substeps = 0;                // 0 = the solver's default
  double spring_compliance = 0.0;  // 0 = the solver's default
  std::vector<std::string> presets;  // cantilever and drape_meter; empty = every preset
  double bending_rigidity = -1.0;    // < 0 = the solver's default (the cotton_shirting preset's)
  int specimens = 4;                 // drape_meter: specimens (noise seeds) per preset and resolution
  double stretch_limit = -1.0;       // < 0 = the solver's default (1.2), 0 = off
};

/// <prefix>/share/sbd_cloth/meshes for this executable at <prefix>/lib/sbd_cloth/sbd_cloth_experiment.
std::string defaultMeshDir() {
  std::error_code error;
  const std::filesystem::path executable = std::filesystem::read_symlink("/proc/self/exe", error);
  if (error) return "meshes";
  return (executable.parent_path().parent_path().parent_path() / "share" / "sbd_cloth" / "meshes").string();
}

/// Prints the usage and exits: to stderr with status 2 after a problem, to stdout with status 0 for --help.
[[noreturn]] void usage(const std::string& problem, int status = 2) {
  std::FILE* const out = status == 0 ? stdout : stderr;
  if (status != 0) std::fprintf(out, "sbd_cloth_experiment: %s\n", problem.c_str());
  std::fprintf(
      out,
      "usage: sbd_cloth_experiment [--experiment hang_corner,drape,lod_savings,"
      "material,meshes,cantilever,drape_meter,self_collision] [--n 25,50,100] [--models "
      "none,crossover,dihedral,isometric,"
      "adaptive,lod] [--presets cotton_shirting,denim,...] [--seconds 3] [--rate 60] [--savings-level 4] "
      "[--mesh-dir DIR] [--out DIR] [--json] [--compression-springs] [--substeps 10] "
      "[--spring-compliance 1e-4] [--bending-rigidity 5e-6] [--specimens 4] [--stretch-limit 1.2]\n");
  std::exit(status);
}

std::vector<std::string> splitList(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream list(text);
  std::string item;
  while (std::getline(list, item, ',')) items.push_back(item);
  return items;
}

double positiveNumber(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0' || !(value > 0.0) || !std::isfinite(value))
    usage(flag + " needs a positive number, got '" + text + "'");
  return value;
}

Options parseArguments(int argc, char** argv) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") usage("", 0);
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(flag + " needs a value");
      return argv[++i];
    };
    if (flag == "--experiment") {
      options.experiments = splitList(value());
      for (const std::string& e : options.experiments) {
        if (std::find(std::begin(kAllExperiments), std::end(kAllExperiments), e) == std::end(kAllExperiments) &&
            std::find(std::begin(kOtherExperiments), std::end(kOtherExperiments), e) ==
                std::end(kOtherExperiments))
          usage("unknown experiment '" + e + "'");
      }
    } else if (flag == "--n") {
      options.sizes.clear();
      for (const std::string& item : splitList(value())) {
        const double n = positiveNumber(flag, item);
        if (n < 4 || n != std::floor(n)) usage("--n needs integers >= 4, got '" + item + "'");
        options.sizes.push_back(static_cast<int>(n));
      }
    } else if (flag == "--models") {
      options.models.clear();
      for (const std::string& item : splitList(value())) {
        const auto model = sbd_cloth::parseBendingModel(item);
        if (!model) usage("unknown model '" + item + "'");
        options.models.push_back(*model);
      }
    } else if (flag == "--seconds") {
      options.seconds = positiveNumber(flag, value());
    } else if (flag == "--rate") {
      options.rate = positiveNumber(flag, value());
    } else if (flag == "--savings-level") {
      const double level = positiveNumber(flag, value());
      if (level < 3 || level != std::floor(level)) usage("--savings-level needs an integer >= 3");
      options.savings_level = static_cast<int>(level);
    } else if (flag == "--mesh-dir") {
      options.mesh_dir = value();
    } else if (flag == "--out") {
      options.out_dir = value();
    } else if (flag == "--json") {
      options.json = true;
    } else if (flag == "--compression-springs") {
      options.compression_springs = true;
    } else if (flag == "--substeps") {
      const double substeps = positiveNumber(flag, value());
      if (substeps != std::floor(substeps)) usage("--substeps needs an integer >= 1");
      options.substeps = static_cast<int>(substeps);
    } else if (flag == "--bending-rigidity") {
      const std::string text = value();
      char* end = nullptr;
      options.bending_rigidity = std::strtod(text.c_str(), &end);
      if (end == text.c_str() || *end != '\0' || !(options.bending_rigidity >= 0.0) ||
          !std::isfinite(options.bending_rigidity))
        usage("--bending-rigidity needs a number >= 0 (N m), got '" + text + "'");
    } else if (flag == "--presets" || flag == "--preset") {
      options.presets = splitList(value());
      for (const std::string& p : options.presets) {
        if (!sbd_cloth::findMaterialPreset(p))
          usage("unknown preset '" + p + "' (presets: " + sbd_cloth::materialPresetNames() + ")");
      }
    } else if (flag == "--specimens") {
      const double specimens = positiveNumber(flag, value());
      if (specimens != std::floor(specimens)) usage("--specimens needs an integer >= 1");
      options.specimens = static_cast<int>(specimens);
    } else if (flag == "--spring-compliance") {
      options.spring_compliance = positiveNumber(flag, value());
    } else if (flag == "--stretch-limit") {
      const std::string text = value();
      char* end = nullptr;
      options.stretch_limit = std::strtod(text.c_str(), &end);
      if (end == text.c_str() || *end != '\0' || !std::isfinite(options.stretch_limit) ||
          !(options.stretch_limit == 0.0 || options.stretch_limit > 1.0))
        usage("--stretch-limit needs a number > 1 (times the rest length) or 0 (off), got '" + text + "'");
    } else {
      usage("unknown argument '" + flag + "'");
    }
  }
  return options;
}

// --- scenes
// --------------------------------------------------------------------------------------------------

/// A mesh, the vertices held for the whole run, and the vertices a shape measure refers to.
struct Scene {
  std::string name;
  ClothMesh mesh;
  std::vector<VertexIndex> pins;
  std::vector<VertexIndex> probe;  ///< vertices whose mean height the shape measure uses
  int n = 0;
};

/// n x n vertices, 1 m x 1 m, in the vertical xz plane with row 0 on top (vertex 0 = top-left corner).
ClothMesh verticalGrid(int n) {
  sbd_cloth::GridSpec grid;
  grid.nx = grid.ny = n;
  grid.plane = sbd_cloth::GridPlane::kXZ;
  grid.origin = Vec3(0, 0, 1);
  return sbd_cloth::makeGridMesh(grid);
}

/// Paper Fig. 1 and 5: a cloth lying flat at rest, pinned at one corner, falls and swings down and hangs from
/// it. (A cloth starting vertical would stay exactly in its plane, with gravity in that plane: it could only
/// compress in-plane where a real one buckles out of it.)
Scene hangCorner(int n) {
  sbd_cloth::GridSpec grid;
  grid.nx = grid.ny = n;
  grid.origin = Vec3(0, 0, 1);
  return {"hang_corner", sbd_cloth::makeGridMesh(grid), {0}, {}, n};
}

/// Fig. 5c,d: a curtain held at its two top corners; the shape measure is the sag of its top edge's middle.
Scene twoCornerDrape(int n) { return {"drape", verticalGrid(n), {0, n - 1}, {n / 2}, n}; }

/// Fig. 5c,d: a 1 m x about 0.2 m strip lying flat (square cells of the n x n grid's spacing), clamped along
/// its first column (a cantilever); the shape measure is the droop of its free end.
Scene cantilever(int n) {
  sbd_cloth::GridSpec grid;
  grid.nx = n;
  grid.ny = std::max(3, static_cast<int>(std::lround(0.2 * (n - 1))) + 1);
  grid.height = static_cast<double>(grid.ny - 1) / static_cast<double>(n - 1);
  grid.origin = Vec3(0, 0, 1);
  Scene scene{"cantilever", sbd_cloth::makeGridMesh(grid), {}, {}, n};
  for (int j = 0; j < grid.ny; ++j) {
    scene.pins.push_back(j * n);
    scene.probe.push_back(j * n + n - 1);
  }
  return scene;
}

/// The repository's non-grid meshes, lying in the xy plane: hung from the boundary vertex with the largest x.
Scene meshScene(std::string directory, const std::string& file) {
  if (directory.empty()) directory = defaultMeshDir();
  Scene scene{file, sbd_cloth::loadObjMesh(directory + "/" + file), {}, {}, 0};
  const auto& x = scene.mesh.positions;
  VertexIndex right = 0;
  for (std::size_t v = 1; v < x.size(); ++v) {
    if (x[v].x() > x[right].x()) right = static_cast<VertexIndex>(v);
  }
  scene.pins = {right};
  return scene;
}

/// A 1 m square of n x n vertices lying flat at z = 1, vertex (i, j) = j n + i, with `quads` (each quad (a, b,
/// c, d) split into (a, b, c) and (a, c, d), as an OBJ loader triangulates a quad mesh: every diagonal the same
/// way) or, jittered, the interior vertices moved by up to `jitter` cell sizes along x and y (a fixed
/// sequence of std::minstd_rand, whose output the standard fixes) and pulled back by halves wherever a
/// triangle would keep less than 4 % of a cell's half area: slivers down to that.
ClothMesh generatedSquare(int n, double jitter) {
  const double cell = 1.0 / (n - 1);
  std::vector<double> xyz;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) xyz.insert(xyz.end(), {i * cell, j * cell, 1.0});
  }
  std::vector<int> triangles;
  for (int j = 0; j + 1 < n; ++j) {
    for (int i = 0; i + 1 < n; ++i) {
      const int a = j * n + i, b = a + 1, c = a + n + 1, d = a + n;
      triangles.insert(triangles.end(), {a, b, c, a, c, d});
    }
  }
  if (jitter > 0.0) {
    std::minstd_rand random(15);
    auto unit = [&random] {  // uniform in [-1, 1]
      return 2.0 * static_cast<double>(random() - std::minstd_rand::min()) /
                 static_cast<double>(std::minstd_rand::max() - std::minstd_rand::min()) -
             1.0;
    };
    std::vector<double> rest = xyz;
    auto smallest_area = [&](const std::vector<double>& p) {
      double smallest = 1.0;
      for (std::size_t t = 0; t < triangles.size(); t += 3) {
        const double* a = &p[3 * triangles[t]];
        const double* b = &p[3 * triangles[t + 1]];
        const double* c = &p[3 * triangles[t + 2]];
        const double area = 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
        smallest = std::min(smallest, area / (0.5 * cell * cell));
      }
      return smallest;
    };
    for (int j = 1; j + 1 < n; ++j) {
      for (int i = 1; i + 1 < n; ++i) {
        const int v = j * n + i;
        const double dx = jitter * cell * unit(), dy = jitter * cell * unit();
        for (double scale = 1.0; scale > 1e-3; scale *= 0.5) {
          xyz[3 * v] = rest[3 * v] + scale * dx;
          xyz[3 * v + 1] = rest[3 * v + 1] + scale * dy;
          if (smallest_area(xyz) >= 0.04) break;
          xyz[3 * v] = rest[3 * v];
          xyz[3 * v + 1] = rest[3 * v + 1];
        }
      }
    }
  }
  return sbd_cloth::makeInlineMesh(xyz, triangles, {}, jitter > 0.0 ? "jittered" : "quads");
}

/// The generated squares of the meshes experiment, hung from the middle of their x = 1 edge.
Scene generatedScene(const std::string& name, int n, double jitter) {
  Scene scene{name, generatedSquare(n, jitter), {}, {}, n};
  scene.pins = {(n / 2) * n + n - 1};
  return scene;
}

// --- runs
// ----------------------------------------------------------------------------------------------------

struct Run {
  sbd_cloth::StepMetrics metrics;
  double ms_per_step = 0.0;
  std::size_t springs = 0;
  sbd_cloth::BendingLevels levels;
  std::vector<Vec3> positions;
  double probe_drop = 0.0;  ///< height of the first pin minus the mean height of the probe vertices, m
  double max_stretch_run = 0.0;  ///< worst max edge stretch over the run (metrics holds the end of the run)
  int degenerate_run = 0;        ///< most degenerate (flipped or collapsed) triangles at any step of the run
};

Run simulate(const Scene& scene, const SolverOptions& options, const Options& run) {
  sbd_cloth::ClothSolver solver(scene.mesh, options);
  for (VertexIndex v : scene.pins) solver.pin(v);
  std::vector<double> times;
  const int steps = std::max(1, static_cast<int>(std::lround(run.seconds * run.rate)));
  Run result;
  for (int s = 0; s < steps; ++s) {
    times.push_back(1e3 * solver.step(1.0 / run.rate).step_time);
    result.max_stretch_run = std::max(result.max_stretch_run, solver.metrics().max_stretch);
    result.degenerate_run = std::max(result.degenerate_run, solver.metrics().degenerate_triangles);
  }
  std::sort(times.begin(), times.end());
  result.metrics = solver.metrics();
  result.ms_per_step = times[times.size() / 2];
  result.springs = solver.bendingConstraintCount();
  result.levels = solver.bendingLevels();
  result.positions = solver.positions();
  if (!scene.probe.empty()) {
    double z = 0.0;
    for (VertexIndex v : scene.probe) z += result.positions[v].z();
    result.probe_drop =
        result.positions[scene.pins.front()].z() - z / static_cast<double>(scene.probe.size());
  }
  return result;
}

/// The solver options of one run: defaults, the model, and --compression-springs, --substeps,
/// --spring-compliance, --bending-rigidity and --stretch-limit, which apply to every run.
SolverOptions modelOptions(BendingModel model, const Options& run) {
  SolverOptions options;
  // The paper's figures have no self-contacts to speak of and were measured without self-collision (the
  // solver's default since): off, so that results.md's tables stay reproducible. The self_collision
  // experiment switches it on and off itself.
  options.self_collision.enabled = false;
  options.bending.model = model;
  options.bending.compression_springs = run.compression_springs;
  if (run.substeps > 0) options.substeps = run.substeps;
  if (run.spring_compliance > 0.0) options.bending.spring_compliance = run.spring_compliance;
  if (run.bending_rigidity >= 0.0) options.bending_rigidity = run.bending_rigidity;
  if (run.stretch_limit >= 0.0) options.stretch_limit = run.stretch_limit;
  return options;
}

/// Writes the final shape as OBJ and the max edge stretch of each triangle, one per line, beside it.
void writeShape(const Options& options, const std::string& stem, const Scene& scene, const Run& run) {
  if (options.out_dir.empty()) return;
  std::ofstream obj(options.out_dir + "/" + stem + ".obj");
  std::ofstream stretch(options.out_dir + "/" + stem + ".stretch");
  if (!obj || !stretch) {
    std::fprintf(stderr, "sbd_cloth_experiment: cannot write into '%s'\n", options.out_dir.c_str());
    std::exit(1);
  }
  obj << "# sbd_cloth_experiment " << stem << "\n";
  for (const Vec3& p : run.positions) obj << "v " << p.x() << " " << p.y() << " " << p.z() << "\n";
  const auto& rest = scene.mesh.positions;
  for (const sbd_cloth::Triangle& t : scene.mesh.triangles) {
    obj << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
    double worst = 0.0;
    for (int k = 0; k < 3; ++k) {
      const VertexIndex a = t[k], b = t[(k + 1) % 3];
      worst = std::max(worst, (run.positions[a] - run.positions[b]).norm() / (rest[a] - rest[b]).norm());
    }
    stretch << worst << "\n";
  }
}

/// One result row: the common fields plus the experiment's own (already formatted JSON members).
struct Row {
  std::string experiment;
  std::string model;
  std::string mesh;
  int n = 0;
  std::size_t vertices = 0;
  Run run;
  std::vector<std::pair<std::string, double>> extra;
};

void printJson(const Row& row) {
  const sbd_cloth::StepMetrics& m = row.run.metrics;
  std::printf(
      "{\"experiment\": \"%s\", \"model\": \"%s\", \"mesh\": \"%s\", \"n\": %d, \"vertices\": %zu, "
      "\"springs\": %zu, "
      "\"loose_level\": %d, \"tight_level\": %d, \"max_stretch\": %.5f, \"edges_over_10pct\": %d, "
      "\"degenerate\": "
      "%d, \"min_area_ratio\": %.5f, \"ms_per_step\": %.4f, \"recoveries\": %d",
      row.experiment.c_str(), row.model.c_str(), row.mesh.c_str(), row.n, row.vertices, row.run.springs,
      row.run.levels.loose, row.run.levels.tight, m.max_stretch, m.edges_over_10pct, m.degenerate_triangles,
      m.min_area_ratio, row.run.ms_per_step, m.recoveries);
  for (const auto& [key, value] : row.extra) std::printf(", \"%s\": %.6g", key.c_str(), value);
  std::printf("}\n");
  std::fflush(stdout);
}

void printTableHeader(const std::vector<std::string>& extra_columns) {
  std::printf(
      "\n| experiment | mesh | model | n | vertices | springs | levels | max stretch | edges > 10%% | "
      "degenerate | min area ratio | ms/step |");
  for (const std::string& c : extra_columns) std::printf(" %s |", c.c_str());
  std::printf("\n|---|---|---|---|---|---|---|---|---|---|---|---|");
  for (std::size_t i = 0; i < extra_columns.size(); ++i) std::printf("---|");
  std::printf("\n");
}

void printTableRow(const Row& row) {
  const sbd_cloth::StepMetrics& m = row.run.metrics;
  std::printf("| %s | %s | %s | %d | %zu | %zu | %d/%d | %.3f | %d | %d | %.3f | %.2f |",
              row.experiment.c_str(), row.mesh.c_str(), row.model.c_str(), row.n, row.vertices,
              row.run.springs, row.run.levels.loose, row.run.levels.tight, m.max_stretch, m.edges_over_10pct,
              m.degenerate_triangles, m.min_area_ratio, row.run.ms_per_step);
  for (const auto& [key, value] : row.extra) std::printf(" %.4g |", value);
  std::printf("\n");
  std::fflush(stdout);
}

class Reporter {
 public:
  explicit Reporter(const Options& options) : options_(options) {}
  void section(const std::string& title, const std::vector<std::string>& extra_columns) {
    if (options_.json) return;
    std::printf("\n## %s\n", title.c_str());
    printTableHeader(extra_columns);
  }
  void add(const Row& row) {
    if (options_.json) {
      printJson(row);
    } else {
      printTableRow(row);
    }
  }
  void note(const std::string& text) {
    if (!options_.json) std::printf("\n%s\n", text.c_str());
  }

 private:
  const Options& options_;
};

std::string modelName(BendingModel model) { return sbd_cloth::bendingModelName(model); }

// --- experiments
// -----------------------------------------------------------------------------------------------

void hangCornerExperiment(const Options& options, Reporter& report) {
  report.section("hang_corner: hanging from one corner (paper Fig. 1, 5)", {"max stretch (run)", "degenerate (run)"});
  for (int n : options.sizes) {
    const Scene scene = hangCorner(n);
    for (BendingModel model : options.models) {
      Row row{"hang_corner",
              modelName(model),
              "grid",
              n,
              scene.mesh.vertexCount(),
              simulate(scene, modelOptions(model, options), options),
              {}};
      row.extra = {{"max_stretch_run", row.run.max_stretch_run}, {"degenerate_run", row.run.degenerate_run}};
      writeShape(options, "hang_corner_" + row.model + "_n" + std::to_string(n), scene, row.run);
      report.add(row);
    }
  }
}

/// (max - min) / mean of the values.
double relativeSpread(const std::vector<double>& values) {
  if (values.empty()) return 0.0;
  const auto [low, high] = std::minmax_element(values.begin(), values.end());
  double mean = 0.0;
  for (double v : values) mean += v;
  mean /= static_cast<double>(values.size());
  return mean != 0.0 ? (*high - *low) / std::abs(mean) : 0.0;
}

void drapeExperiment(const Options& options, Reporter& report) {
  report.section("drape: stiffness against resolution (paper Fig. 5c,d)", {"sag m", "tip droop m"});
  std::map<BendingModel, std::vector<double>> sags, droops;
  for (int n : options.sizes) {
    const Scene curtain = twoCornerDrape(n);
    const Scene strip = cantilever(n);
    for (BendingModel model : options.models) {
      Row row{"drape", modelName(model),           "grid",
              n,       curtain.mesh.vertexCount(), simulate(curtain, modelOptions(model, options), options),
              {}};
      const Run cantilever_run = simulate(strip, modelOptions(model, options), options);
      row.extra = {{"sag", row.run.probe_drop}, {"tip_droop", cantilever_run.probe_drop}};
      sags[model].push_back(row.run.probe_drop);
      droops[model].push_back(cantilever_run.probe_drop);
      writeShape(options, "drape_" + row.model + "_n" + std::to_string(n), curtain, row.run);
      report.add(row);
    }
  }
  std::ostringstream spread;
  spread << "Spread over n = ";
  for (int n : options.sizes) spread << n << " ";
  spread << "((max - min) / mean):";
  for (BendingModel model : options.models) {
    spread << " " << modelName(model) << " sag " << 100.0 * relativeSpread(sags[model]) << " %, tip droop "
           << 100.0 * relativeSpread(droops[model]) << " %;";
    if (options.json) {
      std::printf(
          "{\"experiment\": \"drape_spread\", \"model\": \"%s\", \"sag_spread\": %.5f, "
          "\"tip_droop_spread\": %.5f}\n",
          modelName(model).c_str(), relativeSpread(sags[model]), relativeSpread(droops[model]));
    }
  }
  report.note(spread.str());
}

void lodSavingsExperiment(const Options& options, Reporter& report) {
  report.section("lod_savings: exact-ring (lod) against all-rings (adaptive) connection at loose level " +
                     std::to_string(options.savings_level) + " (paper Fig. 6)",
                 {"spring saving", "shape rms / size"});
  for (int n : options.sizes) {
    const Scene scene = twoCornerDrape(n);
    SolverOptions adaptive = modelOptions(BendingModel::kAdaptive, options);
    SolverOptions lod = modelOptions(BendingModel::kLod, options);
    adaptive.bending.loose_level = lod.bending.loose_level = options.savings_level;
    const Run adaptive_run = simulate(scene, adaptive, options);
    const Run lod_run = simulate(scene, lod, options);
    double squared = 0.0;
    for (std::size_t v = 0; v < lod_run.positions.size(); ++v)
      squared += (lod_run.positions[v] - adaptive_run.positions[v]).squaredNorm();
    const double shape_rms =
        std::sqrt(squared / static_cast<double>(lod_run.positions.size())) / 1.0;  // 1 m side
    const double saving =
        1.0 - static_cast<double>(lod_run.springs) / static_cast<double>(adaptive_run.springs);
    report.add({"lod_savings", "adaptive", "grid", n, scene.mesh.vertexCount(), adaptive_run, {}});
    report.add({"lod_savings",
                "lod",
                "grid",
                n,
                scene.mesh.vertexCount(),
                lod_run,
                {{"spring_saving", saving}, {"shape_rms", shape_rms}}});
  }
}

void materialExperiment(const Options& options, Reporter& report) {
  const int n = options.sizes.size() > 1 ? options.sizes[1] : options.sizes.front();
  report.section(
      "material: bending compliance over two decades at n = " + std::to_string(n) + " (paper Fig. 8)",
      {"compliance factor", "sag m", "tip droop m"});
  const Scene curtain = twoCornerDrape(n);
  const Scene strip = cantilever(n);
  for (BendingModel model : options.models) {
    if (model == BendingModel::kNone) continue;
    for (double factor : {0.1, 0.316, 1.0, 3.16, 10.0}) {
      SolverOptions scaled = modelOptions(model, options);
      scaled.bending.spring_compliance *= factor;
      scaled.bending.bending_compliance *= factor;
      Row row{"material", modelName(model),           "grid",
              n,          curtain.mesh.vertexCount(), simulate(curtain, scaled, options),
              {}};
      row.extra = {{"compliance_factor", factor},
                   {"sag", row.run.probe_drop},
                   {"tip_droop", simulate(strip, scaled, options).probe_drop}};
      report.add(row);
    }
  }
}

void meshesExperiment(const Options& options, Reporter& report) {
  report.section("meshes: non-grid meshes hanging from a boundary vertex (paper Fig. 7)",
                 {"max stretch (run)", "degenerate (run)"});
  std::vector<Scene> scenes;
  for (const char* file : {"disc.obj", "hexagon_uv.obj"}) scenes.push_back(meshScene(options.mesh_dir, file));
  // 25 x 25, the interior jittered by up to 0.45 cells (slivers down to 4 % of a half cell), and a quad grid
  // triangulated along one diagonal.
  scenes.push_back(generatedScene("jittered_25", 25, 0.45));
  scenes.push_back(generatedScene("quads_25", 25, 0.0));
  for (const Scene& scene : scenes) {
    for (BendingModel model : options.models) {
      Row row{"meshes", modelName(model),         scene.name,
              scene.n,  scene.mesh.vertexCount(), simulate(scene, modelOptions(model, options), options),
              {}};
      row.extra = {{"max_stretch_run", row.run.max_stretch_run}, {"degenerate_run", row.run.degenerate_run}};
      const std::string stem = scene.name.substr(0, scene.name.rfind('.'));
      writeShape(options, "meshes_" + row.model + "_" + stem, scene, row.run);
      report.add(row);
    }
  }
}

/// The fold in half (grasped edge along a half circle at 2 m/s, release, settle) and the crumple (dropped onto
/// a sphere and the floor, a corner pulled back up through the heap), with self-collision on and off; judged
/// from positions: intersecting pairs of triangles without a common vertex (Moeller's test) and their
/// vertices (penetrating_vertices), and for the fold the moved-half vertices below the lower half.
void selfCollisionExperiment(const Options& options, Reporter& report) {
  report.section("self_collision: fold in half at 2 m/s and crumple, self-collision on (1) and off (0)",
                 {"self collision", "penetrating vertices", "intersecting pairs", "below lower half",
                  "over lower half", "min layer gap m", "thickness m", "max contacts"});
  for (const std::string scene_name : {"fold", "crumple"}) {
    for (int n : options.sizes) {
      for (const bool enabled : {true, false}) {
        SolverOptions solver_options = modelOptions(BendingModel::kLod, options);
        solver_options.self_collision.enabled = enabled;
        const sbd_cloth_scenes::SceneResult scene =
            scene_name == "fold" ? sbd_cloth_scenes::runFold(n, solver_options, 2.0)
                                 : sbd_cloth_scenes::runCrumple(n, solver_options);
        Run run;
        run.springs = scene.springs;
        run.levels = scene.levels;
        run.metrics = scene.metrics;
        run.ms_per_step = scene.ms_per_step;
        run.positions = scene.positions;
        Row row{"self_collision", "lod", scene_name, n, scene.mesh.vertexCount(), run, {}};
        const bool fold = scene_name == "fold";
        row.extra = {{"self_collision", enabled ? 1.0 : 0.0},
                     {"penetrating_vertices", static_cast<double>(scene.intersections.vertices)},
                     {"intersecting_triangle_pairs", static_cast<double>(scene.intersections.triangle_pairs)},
                     {"below_lower_half", fold ? static_cast<double>(scene.below_lower_half) : 0.0},
                     {"moved_over_lower_half", fold ? static_cast<double>(scene.moved_over_lower_half) : 0.0},
                     {"min_layer_gap", fold ? scene.min_layer_gap : 0.0},
                     {"thickness", scene.thickness},
                     {"max_self_contacts", static_cast<double>(scene.max_self_contacts)}};
        const Scene shape{scene_name, scene.mesh, {}, {}, n};
        writeShape(options, "self_collision_" + scene_name + (enabled ? "_on" : "_off") + "_n" + std::to_string(n),
                   shape, row.run);
        report.add(row);
      }
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = parseArguments(argc, argv);
  Reporter report(options);
  if (!options.json) {
    const SolverOptions used = modelOptions(BendingModel::kLod, options);
    std::printf(
        "# sbd_cloth_experiment: %.2f s at %.0f Hz per run, %d substeps x %d iteration, spring compliance "
        "%g m/N, %s springs, other solver options at their defaults\n",
        options.seconds, options.rate, used.substeps, used.iterations, used.bending.spring_compliance,
        used.bending.compression_springs ? "bilateral" : "tension-only");
  }
  try {
    for (const std::string& experiment : options.experiments) {
      if (experiment == "hang_corner") hangCornerExperiment(options, report);
      if (experiment == "drape") drapeExperiment(options, report);
      if (experiment == "lod_savings") lodSavingsExperiment(options, report);
      if (experiment == "material") materialExperiment(options, report);
      if (experiment == "meshes") meshesExperiment(options, report);
      if (experiment == "self_collision") selfCollisionExperiment(options, report);
      if (experiment == "cantilever" || experiment == "drape_meter") {
        sbd_cloth_bench::FabricRunOptions fabric;
        fabric.sizes = options.sizes;
        fabric.presets = options.presets;
        if (fabric.presets.empty()) {
          for (const sbd_cloth::MaterialPreset& p : sbd_cloth::materialPresets()) fabric.presets.push_back(p.name);
        }
        fabric.seconds = options.seconds;
        fabric.specimens = options.specimens;
        fabric.json = options.json;
        fabric.out_dir = options.out_dir;
        if (experiment == "cantilever") sbd_cloth_bench::cantileverExperiment(fabric);
        if (experiment == "drape_meter") sbd_cloth_bench::drapeMeterExperiment(fabric);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sbd_cloth_experiment: %s\n", e.what());
    return 1;
  }
  return 0;
}
