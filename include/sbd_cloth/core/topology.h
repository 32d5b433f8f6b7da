// Connectivity of a ClothMesh: edges, vertex adjacency, boundary, k-ring neighbourhoods, rest measures.
#pragma once

#include <sbd_cloth/core/mesh.h>

#include <utility>
#include <vector>

namespace sbd_cloth {

/// An undirected mesh edge, a < b.
struct Edge {
  VertexIndex a;
  VertexIndex b;
};

/// Axis-aligned bounding box, m.
struct BoundingBox {
  Vec3 min = Vec3::Zero();
  Vec3 max = Vec3::Zero();
  double diagonal() const { return (max - min).norm(); }
};

/// Immutable connectivity derived once from a mesh. Adjacency is stored compressed (CSR): no per-vertex
/// allocations, neighbours sorted by index, so every traversal is deterministic.
class MeshTopology {
 public:
  explicit MeshTopology(const ClothMesh& mesh);

  std::size_t vertexCount() const { return adjacency_offsets_.size() - 1; }
  /// Unique edges sorted by (a, b).
  const std::vector<Edge>& edges() const { return edges_; }
  /// Number of triangles incident to edges()[e].
  int edgeTriangleCount(std::size_t e) const { return edge_triangle_count_[e]; }

  /// Vertices sharing an edge with v, ascending. Returned as a [begin, end) pointer range.
  std::pair<const VertexIndex*, const VertexIndex*> neighbours(VertexIndex v) const {
    return {adjacency_.data() + adjacency_offsets_[v], adjacency_.data() + adjacency_offsets_[v + 1]};
  }
  int degree(VertexIndex v) const { return adjacency_offsets_[v + 1] - adjacency_offsets_[v]; }

  /// True for vertices on an edge that belongs to exactly one triangle.
  bool isBoundary(VertexIndex v) const { return is_boundary_[v] != 0; }
  /// Indices of the triangles sharing an edge with triangle t (up to 3 for a manifold mesh; -1 pads).
  const std::array<int, 3>& triangleNeighbours(std::size_t t) const { return triangle_neighbours_[t]; }

  /// Edges shared by more than two triangles.
  std::size_t nonManifoldEdgeCount() const { return non_manifold_edges_; }

  /// Mean rest length of the edges, m.
  double meanRestEdgeLength() const { return mean_rest_edge_length_; }
  /// Rest bounding box, m.
  const BoundingBox& restBounds() const { return rest_bounds_; }

 private:
  std::vector<Edge> edges_;
  std::vector<int> edge_triangle_count_;
  std::vector<int> adjacency_offsets_;
  std::vector<VertexIndex> adjacency_;
  std::vector<char> is_boundary_;
  std::vector<std::array<int, 3>> triangle_neighbours_;
  std::size_t non_manifold_edges_ = 0;
  double mean_rest_edge_length_ = 0.0;
  BoundingBox rest_bounds_;
};

/// Breadth-first k-ring search over the edge graph. Owns its scratch buffers, so repeated queries (one per
/// vertex when building springs) allocate nothing after the first; not thread-safe.
class KRingSearch {
 public:
  explicit KRingSearch(const MeshTopology& topology);

  /// Vertices at graph distance exactly k from `center` (k >= 1), ascending. The reference stays valid until
  /// the next query.
  const std::vector<VertexIndex>& exactRing(VertexIndex center, int k);
  /// Vertices at graph distance 1..k from `center` (the center itself excluded), ascending.
  const std::vector<VertexIndex>& ringsWithin(VertexIndex center, int k);
  /// The rings at distance first, 2 first, 4 first, ... (first >= 1) while the mesh reaches them, each
  /// ascending, one after the other: what exactRing() gives for each, from one search instead of one per ring.
  const std::vector<VertexIndex>& doublingRings(VertexIndex center, int first);

 private:
  /// BFS to depth k (k < 0: no limit); leaves every reached vertex with its distance in distance_ and in
  /// visited_ order.
  void search(VertexIndex center, int k);

  const MeshTopology& topology_;
  std::vector<int> distance_;  // -1 = not reached in the current query
  std::vector<VertexIndex> visited_;
  std::vector<VertexIndex> result_;
};

}  // namespace sbd_cloth
