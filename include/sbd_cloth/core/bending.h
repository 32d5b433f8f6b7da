// Bending and load-spreading constraints of the cloth, built once from the rest mesh:
//  - distance springs: tensile crossover springs across interior edges, and the paper's k-ring springs
//    (Kim 2023, "Simulation of Stable Cloth on Triangular Mesh via LOD-Based Bending Springs on Strain-Based
//    Dynamics"; docs/algorithm.md), either to every vertex within the ring (adaptive) or only to the
//    vertices exactly at the ring (LOD connection), with a tight level around pinned and grasped vertices
//    that is rebuilt incrementally when attachments change;
//  - dihedral-angle elements (Mueller et al. 2007) and isometric bending elements (Bergou et al. 2006) on the
//    four vertices around each interior edge.
#pragma once

#include <sbd_cloth/core/solver_options.h>
#include <sbd_cloth/core/topology.h>

#include <array>
#include <cstdint>
#include <memory>
#include <unordered_map>
#include <vector>

namespace sbd_cloth {

/// An XPBD distance constraint |x_a - x_b| = rest_length; a tension-only spring acts only while
/// |x_a - x_b| > rest_length (a long-range attachment, Kim et al. 2012). Its compliance is not stored: a
/// network's springs all have the network's scale times their rest length squared
/// (SpringNetwork::compliance()).
struct DistanceSpring {
  VertexIndex a;
  VertexIndex b;
  double rest_length;  ///< m
  bool tension_only;
};

/// A spring as a SpringNetwork stores it: its ends and kind, 8 bytes (b and the kind share a word, so a
/// network's vertices are fewer than kMaxSpringNetworkVertices). Its rest length is the distance of its ends
/// in the network's rest shape, computed when asked for (SpringNetwork::spring()): 1.45 million springs at
/// 250 x 250 held 35 MB as DistanceSprings, 12 MB so.
struct SpringEnds {
  VertexIndex a;
  VertexIndex b : 31;
  bool tension_only : 1;
};
static_assert(sizeof(SpringEnds) == 8, "SpringEnds packs b and tension_only into one 32-bit word");
/// The vertex count a SpringNetwork accepts: below the largest b that SpringEnds holds, 2^30.
constexpr std::size_t kMaxSpringNetworkVertices = std::size_t{1} << 30;

/// The ring levels of the k-ring springs.
struct BendingLevels {
  int loose = 0;  ///< ring level of free vertices (>= 2)
  int tight = 0;  ///< ring level of pinned and grasped vertices (> loose)
};

/// Levels from the mesh (docs/algorithm.md; the paper's eqs. 6-8, our interpretation): with L the
/// diagonal of the rest bounding box and l_avg the mean rest edge length, the automatic loose level is
/// max(2, round(level_span L / l_avg)), so a spring spans about level_span L at every resolution; the tight
/// level is loose + tight_level_offset. A non-zero loose_level / tight_level overrides its automatic value.
BendingLevels chooseBendingLevels(const MeshTopology& topology, const BendingOptions& options);

/// The four vertices around an interior edge: the edge (e0, e1), o0 opposite it in one triangle and o1 in
/// the other.
struct EdgeStencil {
  VertexIndex e0, e1, o0, o1;
};
/// One stencil per edge shared by exactly two triangles, in edge order. Non-manifold edges get none.
std::vector<EdgeStencil> interiorEdgeStencils(const ClothMesh& mesh, const MeshTopology& topology);

/// A vertex pair (a < b) packed for sorting and hashing.
using VertexPair = std::uint64_t;
inline VertexPair makeVertexPair(VertexIndex a, VertexIndex b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
}
inline VertexIndex pairFirst(VertexPair pair) { return static_cast<VertexIndex>(pair >> 32); }
inline VertexIndex pairSecond(VertexPair pair) { return static_cast<VertexIndex>(pair & 0xffffffffu); }

/// The k-ring spring pairs of the whole mesh computed from scratch (sorted, unique): vertex v connects to the
/// vertices at ring distance d in its target set T(v), and a pair exists once if d(a, b) is in T(a) or T(b).
/// kAdaptive: T(v) = {2..loose}, plus {loose+1..tight} when v is held. kLod: T(v) = {loose}, plus {tight}
/// when held. A held vertex also connects to the LOD hierarchy of far rings 2 tight, 4 tight, 8 tight, ...
/// as far as the mesh reaches, which carries the load of the whole cloth straight to the support. Ring 1 is
/// never connected: those pairs are mesh edges, already held by the strain triangles. `held` has one flag per
/// vertex. This is the reference the incremental RingSpringNetwork must match.
std::vector<VertexPair> ringSpringPairs(const MeshTopology& topology, BendingModel model,
                                        const BendingLevels& levels, const std::vector<char>& held);

/// Compliance scaling of a spring network (our choice, documented in docs/algorithm.md):
/// spring s gets alpha_s = compliance * l_s^2 * N / A, with N springs in the network and A the cloth's rest
/// area. Under a uniform strain e every spring then stores l_s^2 e^2 / (2 alpha_s) = (A / N) e^2 / (2
/// compliance), and the network as a whole stores A e^2 / (2 compliance): the energy of a membrane of that
/// compliance, whatever the resolution, the ring level or the spring count.
double springComplianceScale(double compliance, std::size_t spring_count, double rest_area);

/// The distance springs of one bending model: static springs (crossover, or the loose k-ring level) plus,
/// for kAdaptive and kLod, tight-level springs around held vertices, added and removed per vertex.
class SpringNetwork {
 public:
  /// Crossover springs: one across each interior edge, between its two opposite vertices. With
  /// `compression` false they are tension-only.
  static SpringNetwork crossover(const ClothMesh& mesh, const MeshTopology& topology, double compliance,
                                 double rest_area, bool compression);
  /// The k-ring springs of kAdaptive or kLod with no vertex held; the static (loose) springs resist
  /// compression only with `compression`, the tight springs never do (a grasp must be able to fold the
  /// cloth).
  static SpringNetwork rings(const MeshTopology& topology, const std::vector<Vec3>& rest_positions,
                             BendingModel model, const BendingLevels& levels, double compliance,
                             double rest_area, bool compression);
  /// The same, on a rest shape shared with other parts of a solver (the network keeps `rest`; only its
  /// positions are read).
  static SpringNetwork rings(const MeshTopology& topology, std::shared_ptr<const RestShape> rest,
                             BendingModel model, const BendingLevels& levels, double compliance,
                             double rest_area, bool compression);

  /// Adds (held) or removes (not held) the tight-level springs of v; a pair shared by two held vertices
  /// exists once and stays until neither holds it. Work is proportional to v's tight ring, not to the mesh.
  /// Does nothing for crossover networks or when the state does not change.
  void setHeld(VertexIndex v, bool held);
  /// Replaces the network compliance (m/N per unit strain, as at construction) of every spring.
  void setCompliance(double compliance);

  /// Static springs first, in a fixed order; tight springs after them (order depends on the history of
  /// setHeld calls, the set does not).
  const std::vector<SpringEnds>& springs() const { return springs_; }
  std::size_t size() const { return springs_.size(); }
  /// Spring i with its rest length (the same bits every time: computed here, in one translation unit).
  DistanceSpring spring(std::size_t i) const;
  std::size_t staticCount() const { return static_count_; }
  std::size_t tightCount() const { return springs_.size() - static_count_; }
  const BendingLevels& levels() const { return levels_; }
  /// Every spring's compliance is this times its rest length squared (m/N per m^2).
  double complianceScale() const { return compliance_scale_; }
  /// The XPBD compliance of one of the network's springs, m/N.
  double compliance(const DistanceSpring& s) const {
    return compliance_scale_ * s.rest_length * s.rest_length;
  }
  /// Every spring's pair, sorted: for comparing networks.
  std::vector<VertexPair> sortedPairs() const;

 private:
  SpringNetwork(const MeshTopology& topology, std::shared_ptr<const RestShape> rest, BendingModel model,
                const BendingLevels& levels);
  /// The vertices v's tight springs go to (depend on the topology only).
  const std::vector<VertexIndex>& tightTargets(VertexIndex v);

  std::shared_ptr<const RestShape> rest_;  // the rest lengths' positions
  BendingModel model_;
  BendingLevels levels_;
  double scale_per_compliance_ = 0.0;  // N / A of springComplianceScale
  double compliance_scale_ = 0.0;      // alpha = compliance_scale_ * l^2
  std::vector<SpringEnds> springs_;
  std::size_t static_count_ = 0;
  std::vector<char> held_;
  // Tight springs: pair -> (index in springs_, number of held endpoints that want it).
  struct TightEntry {
    std::size_t index;
    int references;
  };
  std::unordered_map<VertexPair, TightEntry> tight_;
  KRingSearch search_;
  std::vector<VertexIndex> targets_;
};

/// A dihedral-angle constraint on an interior edge (Mueller et al. 2007, "Position Based Dynamics",
/// section 4.2 and appendix A): the angle between the two triangle normals keeps its rest value.
struct DihedralElement {
  EdgeStencil stencil;
  double rest_angle;         ///< rad
  double compliance_weight;  ///< (A0 + A1) / (3 |e|^2): the element's compliance is this times 1 / k_b
};
/// Elements with the discrete-shells weight (Grinspun et al. 2003): compliance (A0 + A1) / (3 |e|^2 k_b) per
/// element, k_b the bending modulus in N m, so the bending stiffness does not depend on the resolution.
std::vector<DihedralElement> makeDihedralElements(const std::vector<EdgeStencil>& stencils,
                                                  const std::vector<Vec3>& rest_positions);

/// Isometric bending (Bergou et al. 2006, "A Quadratic Bending Model for Inextensible Surfaces"): the energy
/// E = k_b / 2 * 3 / (A0 + A1) |sum_i K_i x_i|^2 with K the cotangent weights of the stencil, zero on the
/// flat rest shape (Bender et al.'s PositionBasedDynamics keeps it as the matrix Q = 3 / (A0 + A1) K K^T). We
/// solve it exactly as XPBD on the linear vector constraint C = scale * sum_i K_i x_i, scale = sqrt(3 / (A0 +
/// A1)), with compliance 1 / k_b: its three components share one denominator.
struct IsometricElement {
  EdgeStencil stencil;
  std::array<double, 4> k;  ///< cotangent weights for (e0, e1, o0, o1), sum zero
  double scale;             ///< sqrt(3 / (A0 + A1)), 1/m
};
std::vector<IsometricElement> makeIsometricElements(const std::vector<EdgeStencil>& stencils,
                                                    const std::vector<Vec3>& rest_positions);

}  // namespace sbd_cloth
