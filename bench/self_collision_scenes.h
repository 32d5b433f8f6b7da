// The self-collision scenes of sbd_cloth_experiment (--experiment self_collision), shared with the core tests:
// a fold in half on a table and a crumple onto a sphere and the floor, each judged from positions alone.
#pragma once

#include <sbd_cloth/core/cloth_solver.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

namespace sbd_cloth_scenes {

using sbd_cloth::Vec3;
using sbd_cloth::VertexIndex;

struct SceneResult {
  sbd_cloth::ClothMesh mesh;  // the rest mesh
  sbd_cloth::StepMetrics metrics;  // of the last step
  std::vector<Vec3> positions;
  std::vector<sbd_cloth::Triangle> triangles;
  sbd_cloth::SelfIntersections intersections;  // at the end
  int below_lower_half = -1;                   // fold: moved-half vertices under the lower half
  int moved_over_lower_half = 0;               // fold: moved-half vertices over the lower half as it lies
  double min_layer_gap = 0.0;                  // fold: their smallest height over it, m (0: none)
  double thickness = 0.0;                      // self-collision thickness in use, m
  int max_self_contacts = 0;                   // over the run
  double ms_per_step = 0.0;                    // median wall time of a step
  int steps = 0;
  bool finite = true;
  std::size_t springs = 0;  // bending constraints
  int broad_phase_builds = 0;
  sbd_cloth::BendingLevels levels;
};

inline double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

/// The lower half of the folded cloth as it lies now: its triangles (every vertex outside the moved half)
/// projected onto the table, in a uniform grid of their boxes. topAt() is the height of its highest sheet
/// over a point of the table, i.e. the surface a moved vertex there must lie above. (A map from the rest
/// positions, as before, read the lower half where it lay at rest: it is dragged towards the fold line and
/// lifted at the crease, so at n = 100 it counted 77 moved vertices "below" a lower half that was not under
/// them, and gave a smallest gap of 0 where the surface's is the thickness.)
class LowerHalfSurface {
 public:
  LowerHalfSurface(const std::vector<Vec3>& x, const std::vector<sbd_cloth::Triangle>& triangles,
                   const std::vector<char>& moved, double cell)
      : x_(x), cell_(cell) {
    for (const sbd_cloth::Triangle& t : triangles) {
      if (!moved[t[0]] && !moved[t[1]] && !moved[t[2]]) lower_.push_back(t);
    }
    lo_x_ = lo_y_ = std::numeric_limits<double>::infinity();
    double hi_x = -lo_x_, hi_y = -lo_y_;
    for (const sbd_cloth::Triangle& t : lower_) {
      for (VertexIndex v : t) {
        lo_x_ = std::min(lo_x_, x[v].x());
        lo_y_ = std::min(lo_y_, x[v].y());
        hi_x = std::max(hi_x, x[v].x());
        hi_y = std::max(hi_y, x[v].y());
      }
    }
    if (lower_.empty()) return;
    columns_ = static_cast<int>((hi_x - lo_x_) / cell_) + 1;
    rows_ = static_cast<int>((hi_y - lo_y_) / cell_) + 1;
    cells_.resize(static_cast<std::size_t>(columns_) * rows_);
    for (std::size_t k = 0; k < lower_.size(); ++k) {
      const sbd_cloth::Triangle& t = lower_[k];
      double x0 = x[t[0]].x(), x1 = x0, y0 = x[t[0]].y(), y1 = y0;
      for (VertexIndex v : t) {
        x0 = std::min(x0, x[v].x());
        x1 = std::max(x1, x[v].x());
        y0 = std::min(y0, x[v].y());
        y1 = std::max(y1, x[v].y());
      }
      for (int r = row(y0); r <= row(y1); ++r)
        for (int c = column(x0); c <= column(x1); ++c)
          cells_[static_cast<std::size_t>(r) * columns_ + c].push_back(k);
    }
  }
  /// The height of the highest lower-half triangle over (px, py); false where none is.
  bool topAt(double px, double py, double* top) const {
    if (lower_.empty() || px < lo_x_ || py < lo_y_ || column(px) >= columns_ || row(py) >= rows_)
      return false;
    bool found = false;
    for (std::size_t k : cells_[static_cast<std::size_t>(row(py)) * columns_ + column(px)]) {
      const Vec3 &a = x_[lower_[k][0]], &b = x_[lower_[k][1]], &c = x_[lower_[k][2]];
      // Barycentric coordinates of (px, py) in the triangle's projection.
      const double d = (b.y() - c.y()) * (a.x() - c.x()) + (c.x() - b.x()) * (a.y() - c.y());
      if (!(std::abs(d) > 0.0)) continue;
      const double u = ((b.y() - c.y()) * (px - c.x()) + (c.x() - b.x()) * (py - c.y())) / d;
      const double v = ((c.y() - a.y()) * (px - c.x()) + (a.x() - c.x()) * (py - c.y())) / d;
      if (u < 0.0 || v < 0.0 || u + v > 1.0) continue;
      const double z = u * a.z() + v * b.z() + (1.0 - u - v) * c.z();
      *top = found ? std::max(*top, z) : z;
      found = true;
    }
    return found;
  }

 private:
  int column(double px) const { return std::max(0, static_cast<int>((px - lo_x_) / cell_)); }
  int row(double py) const { return std::max(0, static_cast<int>((py - lo_y_) / cell_)); }
  const std::vector<Vec3>& x_;
  double cell_;
  std::vector<sbd_cloth::Triangle> lower_;
  double lo_x_ = 0.0, lo_y_ = 0.0;
  int columns_ = 0, rows_ = 0;
  std::vector<std::vector<std::size_t>> cells_;
};

/// Fold in half: an n x n cloth of 1 m lies on a table (z = 0). A grasp on its edge x = 0 moves along a half
/// circle over the middle line x = 0.5 at `speed` m/s to just short of the opposite edge, releases, and the
/// cloth settles for `settle` s. Judged: moved-half vertices (rest x < 0.5) that lie over the lower half as
/// it lies now (LowerHalfSurface) must be above it, by at least half the thickness.
inline SceneResult runFold(int n, sbd_cloth::SolverOptions options, double speed, double settle = 1.0,
                           double rate = 60.0) {
  constexpr double kSize = 1.0;
  sbd_cloth::GridSpec grid;
  grid.nx = grid.ny = n;
  grid.width = grid.height = kSize;
  grid.plane = sbd_cloth::GridPlane::kXY;
  const double table_gap = options.collision_thickness;
  grid.origin = Vec3(0, 0, table_gap);
  SceneResult result;
  result.mesh = sbd_cloth::makeGridMesh(grid);
  sbd_cloth::ClothSolver solver(result.mesh, options);
  solver.setObstacles({sbd_cloth::Obstacle::plane(Vec3::Zero(), Vec3::UnitZ(), 0.5)});
  std::vector<VertexIndex> edge;
  for (int j = 0; j < n; ++j) edge.push_back(j * n);
  sbd_cloth::Isometry3 pose = sbd_cloth::Isometry3::Identity();
  const sbd_cloth::GroupId grasp = solver.addKinematicGroup(edge, pose);
  result.thickness = solver.selfCollisionThickness();
  result.springs = solver.bendingConstraintCount();
  result.levels = solver.bendingLevels();
  const double dt = 1.0 / rate;
  // The arc: angle from pi to ~0 about (0.5, z = lift) with radius 0.5 - margin, so the edge lands a little
  // inside the opposite edge, two thicknesses above the table.
  const double lift = table_gap + 2.0 * std::max(result.thickness, 1e-3);
  const double radius = 0.5 * kSize - 2.0 * kSize / (n - 1);
  const double duration = M_PI * radius / speed;
  std::vector<double> times;
  auto step = [&]() {
    const sbd_cloth::StepMetrics& m = solver.step(dt);
    result.metrics = m;
    times.push_back(1e3 * m.step_time);
    result.max_self_contacts = std::max(result.max_self_contacts, m.self_contacts);
    result.finite = result.finite && !m.recovered;
  };
  const int moving_steps = static_cast<int>(std::ceil(duration / dt));
  for (int s = 1; s <= moving_steps; ++s) {
    const double angle = M_PI * (1.0 - std::min(1.0, s * dt / duration));
    const Vec3 point(0.5 * kSize + radius * std::cos(angle), 0.0, lift + radius * std::sin(angle));
    pose.translation() = point - Vec3(0, 0, table_gap);  // the edge started at (0, y, table_gap)
    solver.setGroupTarget(grasp, pose);
    step();
  }
  solver.removeKinematicGroup(grasp);
  const int settle_steps = static_cast<int>(std::ceil(settle / dt));
  for (int s = 0; s < settle_steps; ++s) step();

  const std::vector<Vec3>& x = solver.positions();
  result.positions = x;
  result.steps = static_cast<int>(times.size());
  result.broad_phase_builds = solver.selfCollision() ? solver.selfCollision()->broadPhaseBuilds() : 0;
  result.ms_per_step = median(times);
  result.below_lower_half = 0;
  result.min_layer_gap = std::numeric_limits<double>::infinity();
  std::vector<char> moved(x.size(), 0);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n / 2; ++i) moved[j * n + i] = 1;
  const LowerHalfSurface lower(x, result.mesh.triangles, moved, kSize / (n - 1));
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n / 2; ++i) {
      const Vec3& p = x[j * n + i];
      double top = 0.0;
      if (!lower.topAt(p.x(), p.y(), &top)) continue;  // not over the lower half (past its edge or the fold)
      const double gap = p.z() - top;
      ++result.moved_over_lower_half;
      result.min_layer_gap = std::min(result.min_layer_gap, gap);
      if (gap < 0.0) ++result.below_lower_half;
    }
  }
  if (result.moved_over_lower_half == 0) result.min_layer_gap = 0.0;
  for (const auto& t : solver.strainTriangles()) result.triangles.push_back(t.vertices);
  result.intersections = sbd_cloth::countSelfIntersections(x, result.triangles);
  return result;
}

/// Crumple: an n x n cloth of 1 m, flat at 0.5 m, falls onto a sphere (radius 0.15 m, on the floor) and the
/// floor around it for `fall` s; then a grasp on a corner pulls it back up through the heap to 0.8 m at
/// 1 m/s and holds. Judged: no pair of non-adjacent triangles intersects at the end.
inline SceneResult runCrumple(int n, sbd_cloth::SolverOptions options, double fall = 1.5, double hold = 0.3,
                              double rate = 60.0) {
  sbd_cloth::GridSpec grid;
  grid.nx = grid.ny = n;
  grid.plane = sbd_cloth::GridPlane::kXY;
  grid.origin = Vec3(-0.5, -0.5, 0.5);
  SceneResult result;
  result.mesh = sbd_cloth::makeGridMesh(grid);
  sbd_cloth::ClothSolver solver(result.mesh, options);
  solver.setObstacles({sbd_cloth::Obstacle::plane(Vec3::Zero(), Vec3::UnitZ(), 0.5),
                       sbd_cloth::Obstacle::sphere(Vec3(0.1, 0.05, 0.15), 0.15, 0.5)});
  result.thickness = solver.selfCollisionThickness();
  result.springs = solver.bendingConstraintCount();
  result.levels = solver.bendingLevels();
  const double dt = 1.0 / rate;
  std::vector<double> times;
  auto step = [&]() {
    const sbd_cloth::StepMetrics& m = solver.step(dt);
    result.metrics = m;
    times.push_back(1e3 * m.step_time);
    result.max_self_contacts = std::max(result.max_self_contacts, m.self_contacts);
    result.finite = result.finite && !m.recovered;
  };
  for (int s = 0; s < static_cast<int>(std::ceil(fall / dt)); ++s) step();
  const VertexIndex corner = 0;
  const Vec3 start = solver.positions()[corner];
  sbd_cloth::Isometry3 pose = sbd_cloth::Isometry3::Identity();
  const sbd_cloth::GroupId grasp = solver.addKinematicGroup({corner}, pose);
  const Vec3 target(0.1, 0.05, 0.8);  // straight up over the sphere, through the heap
  const double duration = (target - start).norm() / 1.0;
  const int pull_steps = static_cast<int>(std::ceil(duration / dt));
  for (int s = 1; s <= pull_steps; ++s) {
    pose.translation() = (target - start) * std::min(1.0, s * dt / duration);
    solver.setGroupTarget(grasp, pose);
    step();
  }
  for (int s = 0; s < static_cast<int>(std::ceil(hold / dt)); ++s) step();
  result.positions = solver.positions();
  result.steps = static_cast<int>(times.size());
  result.broad_phase_builds = solver.selfCollision() ? solver.selfCollision()->broadPhaseBuilds() : 0;
  result.ms_per_step = median(times);
  for (const auto& t : solver.strainTriangles()) result.triangles.push_back(t.vertices);
  result.intersections = sbd_cloth::countSelfIntersections(result.positions, result.triangles);
  return result;
}

}  // namespace sbd_cloth_scenes
