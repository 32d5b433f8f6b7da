#include <sbd_cloth/core/metrics.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace sbd_cloth {

MetricsCalculator::MetricsCalculator(const MeshTopology& topology, const std::vector<Vec3>& rest_positions,
                                     const std::vector<StrainTriangleRest>& triangles)
    : topology_(topology),
      triangles_(triangles),
      normals_(triangles.size(), Vec3::Zero()),
      degenerate_(triangles.size(), 0) {
  inverse_rest_lengths_.reserve(topology.edges().size());
  for (const Edge& e : topology.edges()) {
    inverse_rest_lengths_.push_back(1.0 / (rest_positions[e.a] - rest_positions[e.b]).norm());
  }
}

void MetricsCalculator::compute(const std::vector<Vec3>& positions, const std::vector<Vec3>& velocities,
                                const std::vector<double>& masses, StepMetrics* metrics) {
  const std::vector<Edge>& edges = topology_.edges();
  double max_stretch = 0.0;
  double stretch_sum = 0.0;
  int over_10pct = 0;
  for (std::size_t e = 0; e < edges.size(); ++e) {
    const double stretch = (positions[edges[e].a] - positions[edges[e].b]).norm() * inverse_rest_lengths_[e];
    max_stretch = std::max(max_stretch, stretch);
    stretch_sum += stretch;
    over_10pct += stretch > 1.1 ? 1 : 0;
  }
  metrics->edges_over_10pct = over_10pct;
  metrics->max_stretch = max_stretch;
  metrics->mean_stretch = edges.empty() ? 1.0 : stretch_sum / static_cast<double>(edges.size());

  double max_strain = 0.0;
  double min_area_ratio = triangles_.empty() ? 1.0 : std::numeric_limits<double>::infinity();
  std::vector<char>& degenerate = degenerate_;
  for (std::size_t t = 0; t < triangles_.size(); ++t) {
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
    max_strain = std::max(max_strain, std::abs(mean) + radius);
    normals_[t] = (x1 - x0).cross(x2 - x0);
    const double area = 0.5 * normals_[t].norm();
    min_area_ratio = std::min(min_area_ratio, area * tri.inverse_rest_area);
    degenerate[t] = area < kDegenerateAreaRatio * tri.rest_area ? 1 : 0;
  }
  metrics->max_green_strain = max_strain;
  metrics->min_area_ratio = min_area_ratio;

  // A triangle that points against every neighbour has flipped over (the failure SBD shows near pins).
  int degenerate_count = 0;
  for (std::size_t t = 0; t < triangles_.size(); ++t) {
    if (!degenerate[t]) {
      int neighbours = 0;
      int opposed = 0;
      for (int n : topology_.triangleNeighbours(t)) {
        if (n < 0) continue;
        ++neighbours;
        opposed += normals_[t].dot(normals_[n]) < 0.0 ? 1 : 0;
      }
      degenerate[t] = neighbours >= 2 && opposed == neighbours ? 1 : 0;
    }
    degenerate_count += degenerate[t];
  }
  metrics->degenerate_triangles = degenerate_count;

  double kinetic = 0.0;
  for (std::size_t v = 0; v < velocities.size(); ++v) kinetic += masses[v] * velocities[v].squaredNorm();
  metrics->kinetic_energy = 0.5 * kinetic;
}

}  // namespace sbd_cloth
