#include <sbd_cloth/core/obstacle_mesh.h>
#include <sbd_cloth/core/self_collision.h>  // closestPointOnTriangle

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <utility>

namespace sbd_cloth {
namespace {

/// Triangles per leaf: a few, so that a leaf's box is tight but the tree stays shallow.
constexpr int kLeafSize = 4;

/// Which part of a triangle a closest point lies on.
enum class Feature { kFace, kVertex0, kVertex1, kVertex2, kEdge01, kEdge12, kEdge20 };

/// Closest point of triangle (a, b, c) to p, and its feature, from the barycentric weights of
/// closestPointOnTriangle() (Ericson, "Real-Time Collision Detection" (2005), section 5.1.5): a weight of exactly 1
/// is a vertex region, an exact 0 an edge region (that function sets them so), anything else the face.
Vec3 closestOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Feature* feature) {
  Vec3 w;
  const Vec3 closest = closestPointOnTriangle(p, a, b, c, &w);
  if (w[0] == 1.0) *feature = Feature::kVertex0;
  else if (w[1] == 1.0) *feature = Feature::kVertex1;
  else if (w[2] == 1.0) *feature = Feature::kVertex2;
  else if (w[2] == 0.0) *feature = Feature::kEdge01;
  else if (w[0] == 0.0) *feature = Feature::kEdge12;
  else if (w[1] == 0.0) *feature = Feature::kEdge20;
  else *feature = Feature::kFace;
  return closest;
}

double boxDistanceSquared(const Vec3& p, const Vec3& min, const Vec3& max) {
  const Vec3 outside = (min - p).cwiseMax(p - max).cwiseMax(0.0);
  return outside.squaredNorm();
}

}  // namespace

TriangleMeshShape::TriangleMeshShape(std::vector<Vec3> vertices, const std::vector<Triangle>& triangles)
    : vertices_(std::move(vertices)) {
  for (std::size_t v = 0; v < vertices_.size(); ++v) {
    if (!vertices_[v].allFinite())
      throw std::invalid_argument("mesh obstacle: vertex " + std::to_string(v) + " is not finite");
  }
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const Triangle& tri = triangles[t];
    for (const VertexIndex v : tri) {
      if (v < 0 || static_cast<std::size_t>(v) >= vertices_.size()) {
        throw std::invalid_argument("mesh obstacle: triangle " + std::to_string(t) + " has vertex index " +
                                    std::to_string(v) + ", but there are " +
                                    std::to_string(vertices_.size()) + " vertices");
      }
    }
    const Vec3 normal = (vertices_[tri[1]] - vertices_[tri[0]]).cross(vertices_[tri[2]] - vertices_[tri[0]]);
    if (normal.norm() > 1e-18) triangles_.push_back(tri);
  }
  if (triangles_.empty()) throw std::invalid_argument("mesh obstacle: no triangle with a non-zero area");

  std::vector<Vec3> centroids(triangles_.size());
  for (std::size_t t = 0; t < triangles_.size(); ++t) {
    const Triangle& tri = triangles_[t];
    centroids[t] = (vertices_[tri[0]] + vertices_[tri[1]] + vertices_[tri[2]]) / 3.0;
  }
  nodes_.reserve(4 * triangles_.size() / kLeafSize + 2);
  nodes_.emplace_back();
  build(0, 0, static_cast<int>(triangles_.size()), centroids);

  // Pseudo-normals (Baerentzen and Aanaes 2005): faces' unit normals, edges' the sum of their two faces',
  // vertices' the sum of the incident faces' normals weighted by the incident angle.
  face_normals_.resize(triangles_.size());
  vertex_normals_.assign(vertices_.size(), Vec3::Zero());
  std::map<std::pair<VertexIndex, VertexIndex>, Vec3> edge_sums;
  for (std::size_t t = 0; t < triangles_.size(); ++t) {
    const Triangle& tri = triangles_[t];
    const Vec3 n = (vertices_[tri[1]] - vertices_[tri[0]]).cross(vertices_[tri[2]] - vertices_[tri[0]]).normalized();
    face_normals_[t] = n;
    for (int k = 0; k < 3; ++k) {
      const VertexIndex a = tri[k], b = tri[(k + 1) % 3], c = tri[(k + 2) % 3];
      const Vec3 e1 = (vertices_[b] - vertices_[a]).normalized(), e2 = (vertices_[c] - vertices_[a]).normalized();
      vertex_normals_[a] += std::acos(std::clamp(e1.dot(e2), -1.0, 1.0)) * n;
      // emplace first: a default-constructed Eigen vector is not zero.
      edge_sums.emplace(std::minmax(a, b), Vec3::Zero()).first->second += n;
    }
  }
  edge_normals_.resize(3 * triangles_.size());
  for (std::size_t t = 0; t < triangles_.size(); ++t) {
    for (int k = 0; k < 3; ++k)
      edge_normals_[3 * t + k] = edge_sums[std::minmax(triangles_[t][k], triangles_[t][(k + 1) % 3])];
  }
}

// Top-down build: split at the median centroid along the longest axis of the centroids' box (balanced, so the
// depth is log2(n / kLeafSize)), triangles reordered in place so a leaf is a consecutive range.
void TriangleMeshShape::build(int node, int first, int count, std::vector<Vec3>& centroids) {
  Vec3 min = Vec3::Constant(1e300), max = Vec3::Constant(-1e300);
  Vec3 cmin = min, cmax = max;
  for (int t = first; t < first + count; ++t) {
    for (const VertexIndex v : triangles_[t]) {
      min = min.cwiseMin(vertices_[v]);
      max = max.cwiseMax(vertices_[v]);
    }
    cmin = cmin.cwiseMin(centroids[t]);
    cmax = cmax.cwiseMax(centroids[t]);
  }
  nodes_[node].min = min;
  nodes_[node].max = max;
  if (count <= kLeafSize) {
    nodes_[node].first = first;
    nodes_[node].count = count;
    return;
  }
  int axis = 0;
  (cmax - cmin).maxCoeff(&axis);
  const int half = count / 2;
  std::vector<int> order(count);
  for (int k = 0; k < count; ++k) order[k] = first + k;
  std::nth_element(order.begin(), order.begin() + half, order.end(),
                   [&centroids, axis](int a, int b) { return centroids[a][axis] < centroids[b][axis]; });
  std::vector<Triangle> triangles(count);
  std::vector<Vec3> moved(count);
  for (int k = 0; k < count; ++k) {
    triangles[k] = triangles_[order[k]];
    moved[k] = centroids[order[k]];
  }
  std::copy(triangles.begin(), triangles.end(), triangles_.begin() + first);
  std::copy(moved.begin(), moved.end(), centroids.begin() + first);
  const int left = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  nodes_.emplace_back();
  nodes_[node].first = left;
  nodes_[node].count = 0;
  build(left, first, half, centroids);
  build(left + 1, first + half, count - half, centroids);
}

bool TriangleMeshShape::closest(const Vec3& p, double max_distance, double* signed_distance,
                                Vec3* normal) const {
  double best_squared = max_distance * max_distance;
  int best_triangle = -1;
  Feature best_feature = Feature::kFace;
  Vec3 best_point = Vec3::Zero();
  // Depth-first, nearer child first, pruning boxes farther than the best distance so far.
  int stack[128];
  int top = 0;
  if (boxDistanceSquared(p, nodes_[0].min, nodes_[0].max) > best_squared) return false;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (boxDistanceSquared(p, node.min, node.max) > best_squared) continue;
    if (node.count > 0) {
      for (int t = node.first; t < node.first + node.count; ++t) {
        const Triangle& tri = triangles_[t];
        Feature feature;
        const Vec3 q = closestOnTriangle(p, vertices_[tri[0]], vertices_[tri[1]], vertices_[tri[2]], &feature);
        const double d2 = (p - q).squaredNorm();
        if (d2 <= best_squared) {
          best_squared = d2;
          best_triangle = t;
          best_feature = feature;
          best_point = q;
        }
      }
      continue;
    }
    const int left = node.first, right = node.first + 1;
    const double dl = boxDistanceSquared(p, nodes_[left].min, nodes_[left].max);
    const double dr = boxDistanceSquared(p, nodes_[right].min, nodes_[right].max);
    // Push the farther child first so that the nearer one is searched first. The depth is at most
    // log2(2^31 / kLeafSize) + 1 levels, each pushing at most 2: 128 entries suffice.
    if (dl < dr) {
      if (dr <= best_squared) stack[top++] = right;
      if (dl <= best_squared) stack[top++] = left;
    } else {
      if (dl <= best_squared) stack[top++] = left;
      if (dr <= best_squared) stack[top++] = right;
    }
  }
  if (best_triangle < 0) return false;
  Vec3 pseudo_normal = face_normals_[best_triangle];  // every case sets it; a start keeps GCC from guessing
  switch (best_feature) {
    case Feature::kFace: pseudo_normal = face_normals_[best_triangle]; break;
    case Feature::kVertex0: pseudo_normal = vertex_normals_[triangles_[best_triangle][0]]; break;
    case Feature::kVertex1: pseudo_normal = vertex_normals_[triangles_[best_triangle][1]]; break;
    case Feature::kVertex2: pseudo_normal = vertex_normals_[triangles_[best_triangle][2]]; break;
    case Feature::kEdge01: pseudo_normal = edge_normals_[3 * best_triangle + 0]; break;
    case Feature::kEdge12: pseudo_normal = edge_normals_[3 * best_triangle + 1]; break;
    case Feature::kEdge20: pseudo_normal = edge_normals_[3 * best_triangle + 2]; break;
  }
  const Vec3 offset = p - best_point;
  const double distance = std::sqrt(best_squared);
  const bool inside = offset.dot(pseudo_normal) < 0.0;
  if (distance > 1e-12) {
    *normal = inside ? Vec3(-offset / distance) : Vec3(offset / distance);
  } else {
    *normal = pseudo_normal.normalized();
  }
  *signed_distance = inside ? -distance : distance;
  return true;
}

}  // namespace sbd_cloth
