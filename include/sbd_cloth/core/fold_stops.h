// Fold stops: no triangle folds over all of its neighbours.
//
// A triangle flipped against every neighbour (its normal against all of theirs: each of its hinges folded past
// 90 degrees) is what hang_corner counts as flipped. Where it happens (docs/algorithm.md, "Fold stops"): on
// the free edge, where a boundary triangle has only two neighbours and a whipping edge folds one over both;
// beside a pin patch, where the triangle with two held corners hangs over the patch's rim and its free corner
// swings under it; and, at 100 x 100, inside crumples. Neither the membrane (SBD's Green strain does not see a
// reflection) nor the bending rigidity stops it: folding one cell costs about G pi^2 / 2 whatever the cell
// size, less than the kinetic energy of the whipping edge.
// A stop watches one triangle with two or three neighbours. It acts only while every one of its hinges
// (interior edges) is folded past 90 degrees, the dihedral angle phi (0 = flat, pi = folded onto itself)
// measured with Mueller et al. 2007's gradients ("Position Based Dynamics", appendix A): it then projects the
// least folded hinge back to kOpenedFold as a hard constraint, which unflips the triangle with the smallest
// move, and looks again (kMaxPasses) at what it opened. The stops run once per substep after the iterations,
// so that no membrane or spring correction of the same substep folds the triangle back (run inside the
// iterations, before the strain triangles, they left 1-2 flipped triangles at every n). A crease, a hem or a
// fold of the cloth in half folds a triangle over one of its neighbours (two on a zig-zag line), never over
// all three, so none of these is touched; below the threshold the stops cost one normal and about one dot
// product per triangle (hang_corner 100 x 100: about 5 % of the step).
// With self-collision on, the stops watch only the triangles with a corner on or beside a held vertex
// (Scope::kBesideHeldVertices): everywhere else they reopened the folds of a cloth lying on itself and pushed
// vertices through the layer below, while the rim of a pin or grasp patch is where a hanging cloth flips.
#pragma once

#include <sbd_cloth/core/bending.h>
#include <sbd_cloth/core/constraint_stage.h>
#include <sbd_cloth/core/mesh.h>
#include <sbd_cloth/core/topology.h>

#include <array>
#include <memory>
#include <vector>

namespace sbd_cloth {

/// A triangle's stop: the neighbours it folds over. (16 bytes: the hinges are found again from the two
/// triangles when a stop acts, FoldStops::hinge(), so that at 250 x 250 the stops take 2 MB instead of 8.)
struct FoldStop {
  std::array<int, 3> neighbours;  ///< triangle indices; the first `hinge_count` are valid
  int hinge_count;                ///< 2 (a triangle on the free edge) or 3
};

class FoldStops {
 public:
  /// The largest fold of every hinge of a triangle at once, rad.
  static constexpr double kMaxFold = 1.5707963267948966;
  /// The angle a stop opens a hinge to, rad (85 degrees): a margin below kMaxFold, so that the projection's
  /// rounding does not leave the normals just past perpendicular.
  static constexpr double kOpenedFold = 1.4835298641951802;
  /// Passes of solve() at most (each over the triangles the previous one opened and their neighbours).
  static constexpr int kMaxPasses = 4;

  /// A stop for every triangle with two or three neighbours across manifold edges.
  FoldStops(const ClothMesh& mesh, const MeshTopology& topology);
  /// The same, on a rest shape shared with other parts of a solver (it keeps `rest`; only its triangles are
  /// read).
  FoldStops(std::shared_ptr<const RestShape> rest, const MeshTopology& topology);

  /// One per triangle, indexed by triangle; hinge_count 0 where the triangle has no stop.
  const std::vector<FoldStop>& stops() const { return stops_; }
  /// The edge triangle t shares with its k-th neighbour of stops()[t], as interiorEdgeStencils() gives it:
  /// the edge's ends ascending, then the two opposite vertices ascending.
  EdgeStencil hinge(int t, int k) const;
  /// Triangles with a stop.
  std::size_t size() const { return watched_.size(); }

  /// Which triangles the stops watch: all, or only those with a corner on or beside a held vertex (a corner
  /// of a triangle that has a held corner: the rim of a pin or grasp patch).
  enum class Scope { kEverywhere, kBesideHeldVertices };

  /// Opens the least folded hinge of every watched triangle folded past kMaxFold over all its neighbours to
  /// kOpenedFold (one projection), then looks again at the opened triangles and their neighbours, up to
  /// kMaxPasses passes in all; held vertices (w = 0) stay and get the impulse grad C * dlambda in held_impulse.
  /// `parallel` (optional) computes the normals on the solver's threads (each triangle's own; the same bits for
  /// every thread count); the opening itself is serial.
  void solve(Vec3* x, const double* inverse_masses, Vec3* held_impulse, Scope scope = Scope::kEverywhere,
             const ParallelChunks* parallel = nullptr);
  /// A vertex was held or released (its inverse mass changed): Scope::kBesideHeldVertices finds the triangles
  /// it watches again at the next solve(). Until then it keeps those of the last one.
  void heldChanged() { beside_held_valid_ = false; }

 private:
  /// Whether triangle t has a stop and its normal (normals_) points against every neighbour's.
  bool foldedOverAll(int t) const;
  /// Projects t's least folded hinge to kOpenedFold and records t in opened_.
  void open(int t, Vec3* x, const double* w, Vec3* held_impulse);

  std::shared_ptr<const RestShape> rest_;
  std::vector<FoldStop> stops_;
  std::vector<std::array<int, 2>> watched_;  // the triangles with a stop, ascending, and their first neighbour
  std::vector<Vec3> normals_;  // scratch: the current unnormalised triangle normals
  std::vector<int> active_;    // scratch: the triangles a pass looks at
  std::vector<int> opened_;    // scratch: the triangles a pass opened
  std::vector<char> first_hits_;  // scratch per entry of watched_: 1 while its first test's hit is unopened
  std::vector<int> last_pass_; // scratch per triangle: the last pass that queued it for the next
  // Scope::kBesideHeldVertices, found again after heldChanged(): per vertex, on or beside a held vertex; the
  // entries of watched_ with such a corner; and the triangles whose normals their first test needs (they and
  // their neighbours), so that a substep computes a few dozen normals instead of every triangle's.
  std::vector<char> beside_held_;
  std::vector<std::array<int, 2>> beside_watched_;
  std::vector<int> beside_normals_;
  bool beside_held_valid_ = false;
};

}  // namespace sbd_cloth
