// Fold stops: no triangle folds over all of its neighbours.
//
// A triangle flipped against every neighbour (its normal against all of theirs: each of its hinges folded past
// 90 degrees) is what hang_corner counts as flipped. On the free edge a triangle has only two neighbours, and
// when the edge whips during a swing or a fall a single boundary triangle folds over both (every flip of
// hang_corner at n = 25 and 50, most at 100). Neither the membrane (SBD's Green strain does not see a
// reflection) nor the bending rigidity stops it: folding one cell costs about G pi^2 / 2 whatever the cell
// size, less than the kinetic energy of the whipping edge.
// A stop watches one triangle with two or three neighbours. It acts only while every one of its hinges
// (interior edges) is folded past 90 degrees, the dihedral angle phi (0 = flat, pi = folded onto itself)
// measured with Mueller et al. 2007's gradients ("Position Based Dynamics", appendix A): it then projects each
// hinge back to phi = pi / 2 as a hard constraint. A crease, a hem or a fold of the cloth in half folds a
// triangle over one of its neighbours (two on a zig-zag line), never over all three, so none of these is
// touched; below the threshold the stops cost one normal per triangle and a dot product per hinge.
#pragma once

#include <sbd_cloth/core/bending.h>
#include <sbd_cloth/core/mesh.h>
#include <sbd_cloth/core/topology.h>

#include <array>
#include <vector>

namespace sbd_cloth {

struct FoldStop {
  std::array<int, 3> neighbours;     ///< triangle indices; the first `hinge_count` are valid
  std::array<EdgeStencil, 3> hinges; ///< the shared edges, in the same order
  int hinge_count;                   ///< 2 (a triangle on the free edge) or 3
};

class FoldStops {
 public:
  /// The largest fold of every hinge of a triangle at once, rad.
  static constexpr double kMaxFold = 1.5707963267948966;

  /// A stop for every triangle with two or three neighbours across manifold edges.
  FoldStops(const ClothMesh& mesh, const MeshTopology& topology);

  /// One per triangle, indexed by triangle; hinge_count 0 where the triangle has no stop.
  const std::vector<FoldStop>& stops() const { return stops_; }
  /// Triangles with a stop.
  std::size_t size() const { return size_; }

  /// Opens the hinges of every triangle folded past kMaxFold over all its neighbours to kMaxFold (one
  /// projection each); held vertices (w = 0) stay and get the impulse grad C * dlambda in held_impulse.
  void solve(Vec3* x, const double* inverse_masses, Vec3* held_impulse);

 private:
  std::vector<Triangle> triangles_;
  std::vector<FoldStop> stops_;
  std::size_t size_ = 0;
  std::vector<Vec3> normals_;  // scratch: the current unnormalised triangle normals
};

}  // namespace sbd_cloth
