// Per-step quality metrics of the cloth state: cheap enough (one pass over edges and triangles) to keep on.
#pragma once

#include <sbd_cloth/core/strain_triangle.h>
#include <sbd_cloth/core/topology.h>

#include <vector>

namespace sbd_cloth {

class ParallelChunks;  // constraint_stage.h

struct StepMetrics {
  double max_stretch = 1.0;       ///< max over edges of current length / rest length
  double mean_stretch = 1.0;      ///< mean over edges of current length / rest length
  int edges_over_10pct = 0;       ///< edges longer than 1.1 times their rest length
  double min_area_ratio = 1.0;    ///< min over triangles of current area / rest area
  double max_green_strain = 0.0;  ///< max over triangles of the largest |eigenvalue| of E = (F^T F - I) / 2
  int degenerate_triangles = 0;   ///< triangles with area < 10% of rest, or flipped against all neighbours
  double kinetic_energy = 0.0;    ///< J
  int self_contacts = 0;          ///< self-collision contacts active in the last substep of the last step
  /// Conjugate-gradient iterations of the implicit rigidity step over the last step (all its substeps;
  /// SolverOptions::implicit_rigidity beyond the explicit step's range), 0 where the explicit step ran.
  int rigidity_iterations = 0;
  double step_time = 0.0;         ///< wall-clock time of the last step(), s
  /// Wall-clock time of the last step() spent in self-collision (its broad phase and contacts), s; 0 while it
  /// is disabled. Tells a slow step's cause: a cloth folded onto itself costs several times the cloth alone.
  double self_collision_time = 0.0;
  bool recovered = false;         ///< the last step produced a non-finite value and was rolled back
  int recoveries = 0;             ///< rollbacks since construction
};

/// Computes StepMetrics from positions; holds the rest data it needs (edges, rest lengths, rest areas).
class MetricsCalculator {
 public:
  /// A triangle is degenerate below this fraction of its rest area.
  static constexpr double kDegenerateAreaRatio = 0.1;

  MetricsCalculator(const MeshTopology& topology, const std::vector<Vec3>& rest_positions,
                    const std::vector<StrainTriangleRest>& triangles);

  /// Fills the geometric and energy fields of `metrics` (not step_time / recovered / recoveries). The edges,
  /// triangles and vertices are taken in kChunks chunks of fixed bounds, on the threads of `parallel` if
  /// given, and the chunks' sums are added in chunk order: the same metrics with and without threads.
  void compute(const std::vector<Vec3>& positions, const std::vector<Vec3>& velocities,
               const std::vector<double>& masses, StepMetrics* metrics,
               const ParallelChunks* parallel = nullptr);

 private:
  /// Chunks of every pass (a multiple of the usual thread counts, so that two or four threads get equal
  /// shares).
  static constexpr std::size_t kChunks = 16;
  struct ChunkResult {  // one chunk's share of the metrics
    double max_stretch = 0.0, stretch_sum = 0.0, max_strain = 0.0, min_area_ratio = 0.0, kinetic = 0.0;
    int over_10pct = 0, degenerate = 0;
  };
  const MeshTopology& topology_;
  const std::vector<StrainTriangleRest>& triangles_;
  std::vector<double> inverse_rest_lengths_;
  std::vector<Vec3> normals_;     // scratch, one per triangle
  std::vector<char> degenerate_;  // scratch, one per triangle
  std::vector<ChunkResult> chunk_results_;
};

/// Triangle-triangle intersection test (Moeller 1997, "A fast triangle-triangle intersection test"):
/// true when the two (closed) triangles share a point. For triangles without a common vertex.
bool trianglesIntersect(const Vec3& a0, const Vec3& a1, const Vec3& a2, const Vec3& b0, const Vec3& b1,
                        const Vec3& b2);

/// Counts of a self-intersection check from positions alone.
struct SelfIntersections {
  /// Pairs of triangles without a common vertex that intersect.
  std::size_t triangle_pairs = 0;
  /// Distinct vertices of those triangles.
  std::size_t vertices = 0;
};

/// Every intersecting pair of triangles that share no vertex (a uniform-grid broad phase on the bounding
/// boxes, then trianglesIntersect()). Independent of the solver: used by tests and the experiment.
SelfIntersections countSelfIntersections(const std::vector<Vec3>& positions,
                                         const std::vector<Triangle>& triangles);

}  // namespace sbd_cloth
