#include <sbd_cloth/core/bending.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <stdexcept>
#include <string>
#include <utility>

namespace sbd_cloth {
namespace {

/// Target ring distances of a vertex: [first, last] for kAdaptive, {last} for kLod.
struct RingRange {
  int first;
  int last;
};

RingRange looseRange(BendingModel model, const BendingLevels& levels) {
  return model == BendingModel::kLod ? RingRange{levels.loose, levels.loose} : RingRange{2, levels.loose};
}

RingRange tightRange(BendingModel model, const BendingLevels& levels) {
  return model == BendingModel::kLod ? RingRange{levels.tight, levels.tight}
                                     : RingRange{levels.loose + 1, levels.tight};
}

/// Appends the vertices at ring distance range.first..range.last from v (ascending per query).
void appendRing(KRingSearch& search, VertexIndex v, const RingRange& range, std::vector<VertexIndex>* out) {
  if (range.first == range.last) {
    const std::vector<VertexIndex>& ring = search.exactRing(v, range.last);
    out->insert(out->end(), ring.begin(), ring.end());
    return;
  }
  // Rings first..last = within(last) minus within(first - 1); both lists are sorted.
  std::vector<VertexIndex> inner;
  if (range.first > 1) inner = search.ringsWithin(v, range.first - 1);
  const std::vector<VertexIndex>& outer = search.ringsWithin(v, range.last);
  std::set_difference(outer.begin(), outer.end(), inner.begin(), inner.end(), std::back_inserter(*out));
}

/// The LOD hierarchy beyond the tight level: rings 2 k_t, 4 k_t, 8 k_t, ... while the mesh reaches them. One
/// search for all of them: a search per ring went over the whole mesh for each of the outer ones, and made a
/// grasp at 100 x 100 cost about a millisecond.
void appendFarRings(KRingSearch& search, VertexIndex v, const BendingLevels& levels,
                    std::vector<VertexIndex>* out) {
  const std::vector<VertexIndex>& rings = search.doublingRings(v, 2 * levels.tight);
  out->insert(out->end(), rings.begin(), rings.end());
}

double cotangent(const Vec3& a, const Vec3& b) {
  const double sine = a.cross(b).norm();
  return sine > 0.0 ? a.dot(b) / sine : 0.0;
}

}  // namespace

BendingLevels chooseBendingLevels(const MeshTopology& topology, const BendingOptions& options) {
  BendingLevels levels;
  const double edge = topology.meanRestEdgeLength();
  const double domain = topology.restBounds().diagonal();
  const double automatic = edge > 0.0 ? std::round(options.level_span * domain / edge) : 2.0;
  levels.loose =
      options.loose_level != 0 ? options.loose_level : static_cast<int>(std::clamp(automatic, 2.0, 1000.0));
  levels.tight = options.tight_level != 0 ? options.tight_level : levels.loose + options.tight_level_offset;
  if (levels.tight <= levels.loose) {
    throw std::invalid_argument("bending.tight_level (" + std::to_string(levels.tight) +
                                ") must be greater than the loose level (" + std::to_string(levels.loose) +
                                ")");
  }
  return levels;
}

std::vector<EdgeStencil> interiorEdgeStencils(const ClothMesh& mesh, const MeshTopology& topology) {
  // Opposite vertices per edge, found through a sorted list of (edge pair, opposite vertex).
  std::vector<std::pair<VertexPair, VertexIndex>> corners;
  corners.reserve(3 * mesh.triangles.size());
  for (const Triangle& tri : mesh.triangles) {
    for (int k = 0; k < 3; ++k)
      corners.emplace_back(makeVertexPair(tri[k], tri[(k + 1) % 3]), tri[(k + 2) % 3]);
  }
  std::sort(corners.begin(), corners.end());
  std::vector<EdgeStencil> stencils;
  for (std::size_t e = 0; e < topology.edges().size(); ++e) {
    if (topology.edgeTriangleCount(e) != 2) continue;
    const Edge& edge = topology.edges()[e];
    const VertexPair key = makeVertexPair(edge.a, edge.b);
    const auto first = std::lower_bound(corners.begin(), corners.end(), std::make_pair(key, VertexIndex{-1}));
    stencils.push_back({edge.a, edge.b, first->second, (first + 1)->second});
  }
  return stencils;
}

std::vector<VertexPair> ringSpringPairs(const MeshTopology& topology, BendingModel model,
                                        const BendingLevels& levels, const std::vector<char>& held) {
  KRingSearch search(topology);
  std::vector<VertexPair> pairs;
  std::vector<VertexIndex> ring;
  for (std::size_t v = 0; v < topology.vertexCount(); ++v) {
    ring.clear();
    const VertexIndex center = static_cast<VertexIndex>(v);
    appendRing(search, center, looseRange(model, levels), &ring);
    if (held[v]) {
      appendRing(search, center, tightRange(model, levels), &ring);
      appendFarRings(search, center, levels, &ring);
    }
    for (VertexIndex u : ring) pairs.push_back(makeVertexPair(center, u));
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  return pairs;
}

double springComplianceScale(double compliance, std::size_t spring_count, double rest_area) {
  return rest_area > 0.0 ? compliance * static_cast<double>(spring_count) / rest_area : 0.0;
}

// --- SpringNetwork -----------------------------------------------------------------------------------------

SpringNetwork::SpringNetwork(const MeshTopology& topology, std::shared_ptr<const RestShape> rest,
                             BendingModel model, const BendingLevels& levels)
    : rest_(std::move(rest)),
      model_(model),
      levels_(levels),
      held_(topology.vertexCount(), 0),
      search_(topology) {
  if (topology.vertexCount() >= kMaxSpringNetworkVertices)
    throw std::invalid_argument("a spring network takes fewer than 2^30 vertices, this mesh has " +
                                std::to_string(topology.vertexCount()));
}

DistanceSpring SpringNetwork::spring(std::size_t i) const {
  const SpringEnds& s = springs_[i];
  const std::vector<Vec3>& x = rest_->positions;
  return {s.a, s.b, (x[s.a] - x[s.b]).norm(), s.tension_only};
}

SpringNetwork SpringNetwork::crossover(const ClothMesh& mesh, const MeshTopology& topology, double compliance,
                                       double rest_area, bool compression) {
  SpringNetwork network(topology, std::make_shared<const RestShape>(RestShape{mesh.positions, {}}),
                        BendingModel::kCrossover, BendingLevels{});
  std::vector<VertexPair> pairs;
  for (const EdgeStencil& s : interiorEdgeStencils(mesh, topology))
    pairs.push_back(makeVertexPair(s.o0, s.o1));
  // Two quads sharing their opposite vertices would give the same pair twice.
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  network.scale_per_compliance_ = springComplianceScale(1.0, pairs.size(), rest_area);
  network.compliance_scale_ = compliance * network.scale_per_compliance_;
  for (VertexPair pair : pairs) network.springs_.push_back({pairFirst(pair), pairSecond(pair), !compression});
  network.static_count_ = network.springs_.size();
  return network;
}

SpringNetwork SpringNetwork::rings(const MeshTopology& topology, const std::vector<Vec3>& rest_positions,
                                   BendingModel model, const BendingLevels& levels, double compliance,
                                   double rest_area, bool compression) {
  return rings(topology, std::make_shared<const RestShape>(RestShape{rest_positions, {}}), model, levels,
               compliance, rest_area, compression);
}

SpringNetwork SpringNetwork::rings(const MeshTopology& topology, std::shared_ptr<const RestShape> rest,
                                   BendingModel model, const BendingLevels& levels, double compliance,
                                   double rest_area, bool compression) {
  if (model != BendingModel::kAdaptive && model != BendingModel::kLod) {
    throw std::invalid_argument("SpringNetwork::rings needs the adaptive or lod model");
  }
  SpringNetwork network(topology, std::move(rest), model, levels);
  // Breadth-first search per vertex, keeping only the partners with a larger index: each pair once, in
  // O(vertices x ring size), with no pair set to deduplicate.
  const RingRange range = looseRange(model, levels);
  std::vector<VertexPair> pairs;
  // Room for a regular mesh's pairs (ring k of valence-6 vertices has 6 k of them, each pair counted from one
  // end), so that the list is not copied as it grows: reserving touches no memory, copying does.
  int ring_sum = 0;
  for (int k = range.first; k <= range.last; ++k) ring_sum += k;
  pairs.reserve(topology.vertexCount() * 3 * static_cast<std::size_t>(ring_sum));
  for (std::size_t v = 0; v < topology.vertexCount(); ++v) {
    const VertexIndex center = static_cast<VertexIndex>(v);
    network.targets_.clear();
    appendRing(network.search_, center, range, &network.targets_);
    for (VertexIndex u : network.targets_) {
      if (u > center) pairs.push_back(makeVertexPair(center, u));
    }
  }
  network.scale_per_compliance_ = springComplianceScale(1.0, pairs.size(), rest_area);
  network.compliance_scale_ = compliance * network.scale_per_compliance_;
  // Room for the tight springs of the first holds (setHeld() appends them): a vector filled to capacity
  // doubled at the first pin, which at 250 x 250 (1.45 million springs) first-touched a 46 MB copy, the
  // largest allocation of the start-up.
  network.springs_.reserve(pairs.size() + std::max<std::size_t>(1024, pairs.size() / 32));
  for (VertexPair pair : pairs) network.springs_.push_back({pairFirst(pair), pairSecond(pair), !compression});
  network.static_count_ = network.springs_.size();
  return network;
}

const std::vector<VertexIndex>& SpringNetwork::tightTargets(VertexIndex v) {
  targets_.clear();
  appendRing(search_, v, tightRange(model_, levels_), &targets_);
  appendFarRings(search_, v, levels_, &targets_);
  return targets_;
}

void SpringNetwork::setHeld(VertexIndex v, bool held) {
  if (model_ != BendingModel::kAdaptive && model_ != BendingModel::kLod) return;
  if ((held_[v] != 0) == held) return;
  held_[v] = held ? 1 : 0;
  for (VertexIndex u : tightTargets(v)) {
    const VertexPair pair = makeVertexPair(v, u);
    if (held) {
      auto [entry, inserted] = tight_.try_emplace(pair, TightEntry{springs_.size(), 0});
      if (inserted) springs_.push_back({std::min(u, v), std::max(u, v), true});
      ++entry->second.references;
      continue;
    }
    const auto entry = tight_.find(pair);
    if (entry == tight_.end() || --entry->second.references > 0) continue;
    // Swap-remove: the last tight spring takes the freed slot.
    const std::size_t index = entry->second.index;
    const SpringEnds& last = springs_.back();
    if (index != springs_.size() - 1) {
      tight_.at(makeVertexPair(last.a, last.b)).index = index;
      springs_[index] = last;
    }
    springs_.pop_back();
    tight_.erase(entry);
  }
}

void SpringNetwork::setCompliance(double compliance) {
  compliance_scale_ = compliance * scale_per_compliance_;
}

std::vector<VertexPair> SpringNetwork::sortedPairs() const {
  std::vector<VertexPair> pairs;
  pairs.reserve(springs_.size());
  for (const SpringEnds& s : springs_) pairs.push_back(makeVertexPair(s.a, s.b));
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

// --- edge bending elements ---------------------------------------------------------------------------------

std::vector<DihedralElement> makeDihedralElements(const std::vector<EdgeStencil>& stencils,
                                                  const std::vector<Vec3>& rest_positions) {
  std::vector<DihedralElement> elements;
  elements.reserve(stencils.size());
  for (const EdgeStencil& s : stencils) {
    const Vec3& e0 = rest_positions[s.e0];
    const Vec3& e1 = rest_positions[s.e1];
    const Vec3 n0 = (e0 - rest_positions[s.o0]).cross(e1 - rest_positions[s.o0]);
    const Vec3 n1 = (e1 - rest_positions[s.o1]).cross(e0 - rest_positions[s.o1]);
    const double area_sum = 0.5 * (n0.norm() + n1.norm());
    const double edge_squared = (e1 - e0).squaredNorm();
    if (area_sum <= 0.0 || edge_squared <= 0.0) continue;
    const double cosine = std::clamp(n0.normalized().dot(n1.normalized()), -1.0, 1.0);
    elements.push_back({s, std::acos(cosine), area_sum / (3.0 * edge_squared)});
  }
  return elements;
}

std::vector<IsometricElement> makeIsometricElements(const std::vector<EdgeStencil>& stencils,
                                                    const std::vector<Vec3>& rest_positions) {
  std::vector<IsometricElement> elements;
  elements.reserve(stencils.size());
  for (const EdgeStencil& s : stencils) {
    // Bergou et al. 2006, eq. 7 notation: edge x0-x1, opposite x2 and x3.
    const Vec3& x0 = rest_positions[s.e0];
    const Vec3& x1 = rest_positions[s.e1];
    const Vec3& x2 = rest_positions[s.o0];
    const Vec3& x3 = rest_positions[s.o1];
    const Vec3 edge = x1 - x0;
    const double c01 = cotangent(edge, x2 - x0);
    const double c02 = cotangent(edge, x3 - x0);
    const double c03 = cotangent(-edge, x2 - x1);
    const double c04 = cotangent(-edge, x3 - x1);
    const double area_sum = 0.5 * (edge.cross(x2 - x0).norm() + edge.cross(x3 - x0).norm());
    if (area_sum <= 0.0) continue;
    elements.push_back({s, {c03 + c04, c01 + c02, -c01 - c03, -c02 - c04}, std::sqrt(3.0 / area_sum)});
  }
  return elements;
}

}  // namespace sbd_cloth
