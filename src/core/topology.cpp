#include <sbd_cloth/core/topology.h>

#include <algorithm>
#include <numeric>
#include <sstream>

namespace sbd_cloth {

MeshTopology::MeshTopology(const ClothMesh& mesh) {
  const std::size_t vertex_count = mesh.positions.size();
  const std::size_t triangle_count = mesh.triangles.size();

  // Every triangle side once as (a, b, triangle); sorting groups the sides of one edge together.
  struct Side {
    VertexIndex a, b;
    int triangle;
  };
  std::vector<Side> sides;
  sides.reserve(3 * triangle_count);
  for (std::size_t t = 0; t < triangle_count; ++t) {
    const Triangle& tri = mesh.triangles[t];
    for (int k = 0; k < 3; ++k) {
      const VertexIndex p = tri[k];
      const VertexIndex q = tri[(k + 1) % 3];
      sides.push_back({std::min(p, q), std::max(p, q), static_cast<int>(t)});
    }
  }
  std::sort(sides.begin(), sides.end(), [](const Side& l, const Side& r) {
    return l.a != r.a ? l.a < r.a : l.b != r.b ? l.b < r.b : l.triangle < r.triangle;
  });

  is_boundary_.assign(vertex_count, 0);
  triangle_neighbours_.assign(triangle_count, {-1, -1, -1});
  auto link = [this](int t, int other) {
    for (int& slot : triangle_neighbours_[t]) {
      if (slot < 0) {
        slot = other;
        return;
      }
    }
  };
  for (std::size_t first = 0; first < sides.size();) {
    std::size_t last = first;
    while (last < sides.size() && sides[last].a == sides[first].a && sides[last].b == sides[first].b) ++last;
    const int count = static_cast<int>(last - first);
    edges_.push_back({sides[first].a, sides[first].b});
    edge_triangle_count_.push_back(count);
    if (count == 1) {
      is_boundary_[sides[first].a] = is_boundary_[sides[first].b] = 1;
    } else if (count == 2) {
      link(sides[first].triangle, sides[first + 1].triangle);
      link(sides[first + 1].triangle, sides[first].triangle);
    } else {
      ++non_manifold_edges_;
    }
    first = last;
  }

  // CSR adjacency from the edges; edges are sorted by (a, b), so sorting each row keeps it ascending.
  adjacency_offsets_.assign(vertex_count + 1, 0);
  for (const Edge& e : edges_) {
    ++adjacency_offsets_[e.a + 1];
    ++adjacency_offsets_[e.b + 1];
  }
  std::partial_sum(adjacency_offsets_.begin(), adjacency_offsets_.end(), adjacency_offsets_.begin());
  adjacency_.resize(adjacency_offsets_.back());
  std::vector<int> fill(adjacency_offsets_.begin(), adjacency_offsets_.end() - 1);
  for (const Edge& e : edges_) {
    adjacency_[fill[e.a]++] = e.b;
    adjacency_[fill[e.b]++] = e.a;
  }
  for (std::size_t v = 0; v < vertex_count; ++v) {
    std::sort(adjacency_.begin() + adjacency_offsets_[v], adjacency_.begin() + adjacency_offsets_[v + 1]);
  }

  double length_sum = 0.0;
  for (const Edge& e : edges_) length_sum += (mesh.positions[e.a] - mesh.positions[e.b]).norm();
  mean_rest_edge_length_ = edges_.empty() ? 0.0 : length_sum / static_cast<double>(edges_.size());

  if (vertex_count > 0) {
    rest_bounds_.min = rest_bounds_.max = mesh.positions[0];
    for (const Vec3& p : mesh.positions) {
      rest_bounds_.min = rest_bounds_.min.cwiseMin(p);
      rest_bounds_.max = rest_bounds_.max.cwiseMax(p);
    }
  }
}

KRingSearch::KRingSearch(const MeshTopology& topology)
    : topology_(topology), distance_(topology.vertexCount(), -1) {}

void KRingSearch::search(VertexIndex center, int k) {
  for (VertexIndex v : visited_) distance_[v] = -1;
  visited_.clear();
  distance_[center] = 0;
  visited_.push_back(center);
  // visited_ doubles as the BFS queue: vertices are appended in order of non-decreasing distance.
  for (std::size_t head = 0; head < visited_.size(); ++head) {
    const VertexIndex v = visited_[head];
    if (distance_[v] == k) break;
    const auto [begin, end] = topology_.neighbours(v);
    for (const VertexIndex* n = begin; n != end; ++n) {
      if (distance_[*n] < 0) {
        distance_[*n] = distance_[v] + 1;
        visited_.push_back(*n);
      }
    }
  }
}

const std::vector<VertexIndex>& KRingSearch::exactRing(VertexIndex center, int k) {
  search(center, k);
  result_.clear();
  for (VertexIndex v : visited_) {
    if (distance_[v] == k) result_.push_back(v);
  }
  std::sort(result_.begin(), result_.end());
  return result_;
}

const std::vector<VertexIndex>& KRingSearch::doublingRings(VertexIndex center, int first) {
  search(center, -1);
  result_.clear();
  // visited_ is in order of non-decreasing distance, so each ring is one contiguous run of it.
  auto ring_begin = visited_.begin();
  for (int k = first; k > 0 && k < (1 << 20); k *= 2) {
    ring_begin = std::find_if(ring_begin, visited_.end(), [&](VertexIndex v) { return distance_[v] >= k; });
    if (ring_begin == visited_.end() || distance_[*ring_begin] != k) break;
    const auto ring_end =
        std::find_if(ring_begin, visited_.end(), [&](VertexIndex v) { return distance_[v] != k; });
    const std::size_t size = result_.size();
    result_.insert(result_.end(), ring_begin, ring_end);
    std::sort(result_.begin() + static_cast<std::ptrdiff_t>(size), result_.end());
    ring_begin = ring_end;
  }
  return result_;
}

const std::vector<VertexIndex>& KRingSearch::ringsWithin(VertexIndex center, int k) {
  search(center, k);
  result_.assign(visited_.begin() + 1, visited_.end());
  std::sort(result_.begin(), result_.end());
  return result_;
}

namespace {
/// Examples named per kind of warning; the count says how many there are in all.
constexpr std::size_t kMaxExamples = 5;
}  // namespace

std::vector<std::string> meshWarnings(const ClothMesh& mesh) {
  const MeshTopology topology(mesh);
  std::vector<std::string> warnings;

  std::vector<std::string> non_manifold;
  for (std::size_t e = 0; e < topology.edges().size(); ++e) {
    if (topology.edgeTriangleCount(e) > 2) {
      const Edge& edge = topology.edges()[e];
      non_manifold.push_back("(" + std::to_string(edge.a) + ", " + std::to_string(edge.b) + ")");
    }
  }
  std::vector<std::string> isolated;
  for (std::size_t v = 0; v < topology.vertexCount(); ++v) {
    if (topology.degree(static_cast<VertexIndex>(v)) == 0) isolated.push_back(std::to_string(v));
  }
  auto examples = [](const std::vector<std::string>& items) {
    std::ostringstream out;
    for (std::size_t i = 0; i < std::min(items.size(), kMaxExamples); ++i) out << (i ? ", " : "") << items[i];
    if (items.size() > kMaxExamples) out << ", ...";
    return out.str();
  };
  if (!non_manifold.empty()) {
    warnings.push_back(std::to_string(non_manifold.size()) +
                       " non-manifold edge(s), shared by more than two triangles: " + examples(non_manifold) +
                       "; simulated as they are");
  }
  if (!isolated.empty()) {
    warnings.push_back(std::to_string(isolated.size()) + " isolated vertex(es), in no triangle: " +
                       examples(isolated) + "; they get no mass and are held fixed");
  }
  return warnings;
}

}  // namespace sbd_cloth
