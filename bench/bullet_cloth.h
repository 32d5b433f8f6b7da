// The same hanging-cloth scenario in Bullet's btSoftBody, for sbd_cloth_bench's side-by-side comparison.
#pragma once

#include <sbd_cloth/core/types.h>

#include <vector>

namespace sbd_cloth_bench {

/// A run of Bullet's cloth: its mesh, its final state and the wall time of every step. The bench measures the
/// state with sbd_cloth's own MetricsCalculator, so both engines are judged by the same definitions.
struct BulletClothRun {
  std::vector<double> rest_vertices;  ///< 3 per node, m
  std::vector<int> triangles;         ///< 3 node indices per face
  std::size_t links = 0;              ///< btSoftBody distance constraints (structural + diagonal springs)
  std::vector<sbd_cloth::Vec3> positions, velocities;
  std::vector<double> masses;
  std::vector<double> step_ms;
  std::vector<double> step_cpu_ms;  // process CPU time per step (less sensitive to a loaded machine)
};

/// A 1 m x 1 m btSoftBody patch of n x n nodes with one diagonal per quad (CreatePatch), 0.1 kg/m^2, hanging
/// in the xz plane from its two top corners (or only the first with one_corner), stepped `steps` times by
/// `dt` (one internal step each) with `iterations` position iterations: btSoftBody's linear springs at full
/// stiffness, plus generateBendingConstraints(bending_distance) links to the nodes that many links away
/// (0 = none). Bullet's default single-precision build, as Debian ships it.
BulletClothRun runBulletHangingCloth(int n, int steps, double dt, int iterations, bool one_corner,
                                     int bending_distance);

}  // namespace sbd_cloth_bench
