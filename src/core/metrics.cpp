#include <sbd_cloth/core/constraint_stage.h>
#include <sbd_cloth/core/metrics.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "box_pairs.h"

namespace sbd_cloth {

MetricsCalculator::MetricsCalculator(const MeshTopology& topology, const std::vector<Vec3>& rest_positions,
                                     const std::vector<StrainTriangleRest>& triangles)
    : topology_(topology),
      triangles_(triangles),
      normals_(triangles.size(), Vec3::Zero()),
      degenerate_(triangles.size(), 0),
      chunk_results_(kChunks) {
  inverse_rest_lengths_.reserve(topology.edges().size());
  for (const Edge& e : topology.edges()) {
    inverse_rest_lengths_.push_back(1.0 / (rest_positions[e.a] - rest_positions[e.b]).norm());
  }
}

void MetricsCalculator::compute(const std::vector<Vec3>& positions, const std::vector<Vec3>& velocities,
                                const std::vector<double>& masses, StepMetrics* metrics,
                                const ParallelChunks* parallel) {
  const std::vector<Edge>& edges = topology_.edges();
  std::fill(chunk_results_.begin(), chunk_results_.end(), ChunkResult{});
  // [begin, end) of chunk c of `count` items.
  auto bounds = [](std::size_t c, std::size_t count) {
    return std::make_pair(c * count / kChunks, (c + 1) * count / kChunks);
  };
  auto run = [parallel](const ParallelChunks::ChunkBody& body) {
    if (parallel) {
      parallel->forChunks(kChunks, 1, body);
    } else {
      for (std::size_t c = 0; c < kChunks; ++c) body(c, c, c + 1);
    }
  };
  // First pass: the edges' stretch and the triangles' strain, area and normal.
  run([&](std::size_t c, std::size_t, std::size_t) {
    ChunkResult& result = chunk_results_[c];
    const auto [edge_begin, edge_end] = bounds(c, edges.size());
    for (std::size_t e = edge_begin; e < edge_end; ++e) {
      const double stretch =
          (positions[edges[e].a] - positions[edges[e].b]).norm() * inverse_rest_lengths_[e];
      result.max_stretch = std::max(result.max_stretch, stretch);
      result.stretch_sum += stretch;
      result.over_10pct += stretch > 1.1 ? 1 : 0;
    }
    result.min_area_ratio = std::numeric_limits<double>::infinity();
    const auto [triangle_begin, triangle_end] = bounds(c, triangles_.size());
    for (std::size_t t = triangle_begin; t < triangle_end; ++t) {
      const StrainTriangleRest& tri = triangles_[t];
      const Vec3& x0 = positions[tri.vertices[0]];
      const Vec3& x1 = positions[tri.vertices[1]];
      const Vec3& x2 = positions[tri.vertices[2]];
      Vec3 f1, f2;
      deformationGradient(x0, x1, x2, tri.inverse_q, &f1, &f2);
      // Largest |eigenvalue| of the symmetric 2x2 E = (S - I) / 2: |mean| + radius of its Mohr circle.
      const double e11 = 0.5 * (f1.squaredNorm() - 1.0);
      const double e22 = 0.5 * (f2.squaredNorm() - 1.0);
      const double e12 = 0.5 * f1.dot(f2);
      const double mean = 0.5 * (e11 + e22);
      const double radius = std::sqrt(0.25 * (e11 - e22) * (e11 - e22) + e12 * e12);
      result.max_strain = std::max(result.max_strain, std::abs(mean) + radius);
      normals_[t] = (x1 - x0).cross(x2 - x0);
      const double area = 0.5 * normals_[t].norm();
      result.min_area_ratio = std::min(result.min_area_ratio, area * tri.inverse_rest_area);
      degenerate_[t] = area < kDegenerateAreaRatio * tri.rest_area ? 1 : 0;
    }
  });
  // Second pass, on every normal: a triangle that points against every neighbour has flipped over (the
  // failure SBD shows near pins); and the kinetic energy.
  run([&](std::size_t c, std::size_t, std::size_t) {
    ChunkResult& result = chunk_results_[c];
    const auto [triangle_begin, triangle_end] = bounds(c, triangles_.size());
    for (std::size_t t = triangle_begin; t < triangle_end; ++t) {
      if (!degenerate_[t]) {
        int neighbours = 0;
        int opposed = 0;
        for (int n : topology_.triangleNeighbours(t)) {
          if (n < 0) continue;
          ++neighbours;
          opposed += normals_[t].dot(normals_[n]) < 0.0 ? 1 : 0;
        }
        degenerate_[t] = neighbours >= 2 && opposed == neighbours ? 1 : 0;
      }
      result.degenerate += degenerate_[t];
    }
    const auto [vertex_begin, vertex_end] = bounds(c, velocities.size());
    for (std::size_t v = vertex_begin; v < vertex_end; ++v)
      result.kinetic += masses[v] * velocities[v].squaredNorm();
  });
  double max_stretch = 0.0, stretch_sum = 0.0, max_strain = 0.0, kinetic = 0.0;
  double min_area_ratio = triangles_.empty() ? 1.0 : std::numeric_limits<double>::infinity();
  int over_10pct = 0, degenerate = 0;
  for (const ChunkResult& result : chunk_results_) {
    max_stretch = std::max(max_stretch, result.max_stretch);
    stretch_sum += result.stretch_sum;
    over_10pct += result.over_10pct;
    max_strain = std::max(max_strain, result.max_strain);
    min_area_ratio = std::min(min_area_ratio, result.min_area_ratio);
    degenerate += result.degenerate;
    kinetic += result.kinetic;
  }
  metrics->edges_over_10pct = over_10pct;
  metrics->max_stretch = max_stretch;
  metrics->mean_stretch = edges.empty() ? 1.0 : stretch_sum / static_cast<double>(edges.size());
  metrics->max_green_strain = max_strain;
  metrics->min_area_ratio = min_area_ratio;
  metrics->degenerate_triangles = degenerate;
  metrics->kinetic_energy = 0.5 * kinetic;
}

// --- Moeller 1997 -------------------------------------------------------------------------------------------
namespace {

/// Interval of the intersection line (projected on `axis`) covered by a triangle whose vertices have signed
/// plane distances d and projections p; returns false if the triangle does not cross the plane properly.
bool lineInterval(const double p[3], const double d[3], double* lo, double* hi) {
  // The vertex alone on its side of the plane: k.
  int k;
  if (d[0] * d[1] > 0.0) k = 2;
  else if (d[0] * d[2] > 0.0) k = 1;
  else if (d[1] * d[2] > 0.0 || d[0] != 0.0) k = 0;
  else if (d[1] != 0.0) k = 1;
  else if (d[2] != 0.0) k = 2;
  else return false;  // coplanar
  const int i = (k + 1) % 3, j = (k + 2) % 3;
  const double t1 = p[k] + (p[i] - p[k]) * d[k] / (d[k] - d[i]);
  const double t2 = p[k] + (p[j] - p[k]) * d[k] / (d[k] - d[j]);
  *lo = std::min(t1, t2);
  *hi = std::max(t1, t2);
  return true;
}

bool segmentsIntersect2d(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  auto cross = [](const Vec2& o, const Vec2& p, const Vec2& q) {
    return (p.x() - o.x()) * (q.y() - o.y()) - (p.y() - o.y()) * (q.x() - o.x());
  };
  const double d1 = cross(c, d, a), d2 = cross(c, d, b), d3 = cross(a, b, c), d4 = cross(a, b, d);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return true;
  auto on = [](const Vec2& p, const Vec2& q, const Vec2& r) {  // r on segment pq, given collinear
    return std::min(p.x(), q.x()) <= r.x() && r.x() <= std::max(p.x(), q.x()) &&
           std::min(p.y(), q.y()) <= r.y() && r.y() <= std::max(p.y(), q.y());
  };
  return (d1 == 0 && on(c, d, a)) || (d2 == 0 && on(c, d, b)) || (d3 == 0 && on(a, b, c)) ||
         (d4 == 0 && on(a, b, d));
}

bool pointInTriangle2d(const Vec2& p, const Vec2& a, const Vec2& b, const Vec2& c) {
  auto cross = [](const Vec2& o, const Vec2& q, const Vec2& r) {
    return (q.x() - o.x()) * (r.y() - o.y()) - (q.y() - o.y()) * (r.x() - o.x());
  };
  const double c1 = cross(a, b, p), c2 = cross(b, c, p), c3 = cross(c, a, p);
  return (c1 >= 0 && c2 >= 0 && c3 >= 0) || (c1 <= 0 && c2 <= 0 && c3 <= 0);
}

bool coplanarTrianglesIntersect(const Vec3& normal, const Vec3 a[3], const Vec3 b[3]) {
  // Project onto the plane of the largest normal component.
  int drop = 0;
  normal.cwiseAbs().maxCoeff(&drop);
  const int i0 = (drop + 1) % 3, i1 = (drop + 2) % 3;
  Vec2 a2[3], b2[3];
  for (int k = 0; k < 3; ++k) {
    a2[k] = Vec2(a[k][i0], a[k][i1]);
    b2[k] = Vec2(b[k][i0], b[k][i1]);
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (segmentsIntersect2d(a2[i], a2[(i + 1) % 3], b2[j], b2[(j + 1) % 3])) return true;
    }
  }
  return pointInTriangle2d(a2[0], b2[0], b2[1], b2[2]) || pointInTriangle2d(b2[0], a2[0], a2[1], a2[2]);
}

}  // namespace

bool trianglesIntersect(const Vec3& a0, const Vec3& a1, const Vec3& a2, const Vec3& b0, const Vec3& b1,
                        const Vec3& b2) {
  const Vec3 a[3] = {a0, a1, a2}, b[3] = {b0, b1, b2};
  // Plane of b; distances of a's vertices to it (tiny ones snapped to 0, Moeller's epsilon test, relative to
  // the triangles' size so that it does not depend on the unit).
  const Vec3 nb = (b1 - b0).cross(b2 - b0);
  const Vec3 na = (a1 - a0).cross(a2 - a0);
  const double scale = std::max({(a1 - a0).norm(), (a2 - a0).norm(), (b1 - b0).norm(), (b2 - b0).norm()});
  const double epsilon_b = 1e-12 * nb.norm() * scale, epsilon_a = 1e-12 * na.norm() * scale;
  double da[3], db[3];
  for (int k = 0; k < 3; ++k) {
    da[k] = nb.dot(a[k] - b0);
    if (std::abs(da[k]) < epsilon_b) da[k] = 0.0;
  }
  if ((da[0] > 0 && da[1] > 0 && da[2] > 0) || (da[0] < 0 && da[1] < 0 && da[2] < 0)) return false;
  for (int k = 0; k < 3; ++k) {
    db[k] = na.dot(b[k] - a0);
    if (std::abs(db[k]) < epsilon_a) db[k] = 0.0;
  }
  if ((db[0] > 0 && db[1] > 0 && db[2] > 0) || (db[0] < 0 && db[1] < 0 && db[2] < 0)) return false;
  if (da[0] == 0.0 && da[1] == 0.0 && da[2] == 0.0) return coplanarTrianglesIntersect(nb, a, b);
  // Both triangles cross the other's plane: compare their intervals on the line of intersection, projected
  // onto the coordinate axis along which that line is longest.
  const Vec3 direction = na.cross(nb);
  int axis = 0;
  direction.cwiseAbs().maxCoeff(&axis);
  const double pa[3] = {a0[axis], a1[axis], a2[axis]}, pb[3] = {b0[axis], b1[axis], b2[axis]};
  double alo, ahi, blo, bhi;
  if (!lineInterval(pa, da, &alo, &ahi) || !lineInterval(pb, db, &blo, &bhi)) {
    return coplanarTrianglesIntersect(nb, a, b);
  }
  return alo <= bhi && blo <= ahi;
}

SelfIntersections countSelfIntersections(const std::vector<Vec3>& positions,
                                         const std::vector<Triangle>& triangles) {
  std::vector<detail::Box> boxes(triangles.size());
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const Vec3 &x0 = positions[triangles[t][0]], &x1 = positions[triangles[t][1]],
               &x2 = positions[triangles[t][2]];
    boxes[t] = {x0.cwiseMin(x1).cwiseMin(x2), x0.cwiseMax(x1).cwiseMax(x2)};
  }
  SelfIntersections result;
  std::vector<char> touched(positions.size(), 0);
  detail::BoxPairFinder finder;
  finder.find(boxes, boxes, true, [&](std::size_t i, std::size_t j) {
    const Triangle &a = triangles[i], &b = triangles[j];
    for (VertexIndex u : a) {
      for (VertexIndex v : b) {
        if (u == v) return;
      }
    }
    if (!trianglesIntersect(positions[a[0]], positions[a[1]], positions[a[2]], positions[b[0]],
                            positions[b[1]], positions[b[2]])) {
      return;
    }
    ++result.triangle_pairs;
    for (VertexIndex v : a) touched[v] = 1;
    for (VertexIndex v : b) touched[v] = 1;
  });
  for (char c : touched) result.vertices += c;
  return result;
}

}  // namespace sbd_cloth
