#include <sbd_cloth/core/bending_kernels.h>
#include <sbd_cloth/core/fold_stops.h>

#include <unordered_map>

namespace sbd_cloth {

FoldStops::FoldStops(const ClothMesh& mesh, const MeshTopology& topology)
    : triangles_(mesh.triangles), stops_(mesh.triangles.size()), normals_(mesh.triangles.size()) {
  std::unordered_map<VertexPair, EdgeStencil> hinge_of_edge;
  for (const EdgeStencil& stencil : interiorEdgeStencils(mesh, topology)) {
    hinge_of_edge.emplace(makeVertexPair(stencil.e0, stencil.e1), stencil);
  }
  for (std::size_t t = 0; t < triangles_.size(); ++t) {
    FoldStop& stop = stops_[t];
    stop.hinge_count = 0;
    for (int neighbour : topology.triangleNeighbours(t)) {
      if (neighbour < 0) continue;
      // The edge t shares with this neighbour: the two vertices they have in common.
      VertexIndex shared[2];
      int count = 0;
      for (VertexIndex v : triangles_[t]) {
        for (VertexIndex u : triangles_[neighbour]) {
          if (u == v && count < 2) shared[count++] = v;
        }
      }
      if (count != 2) continue;
      const auto hinge = hinge_of_edge.find(makeVertexPair(shared[0], shared[1]));
      if (hinge == hinge_of_edge.end()) continue;  // a non-manifold edge
      stop.neighbours[stop.hinge_count] = neighbour;
      stop.hinges[stop.hinge_count] = hinge->second;
      ++stop.hinge_count;
    }
    if (stop.hinge_count < 2) stop.hinge_count = 0;  // a corner triangle can fold over its one neighbour
    size_ += stop.hinge_count > 0 ? 1 : 0;
  }
}

namespace {

/// Projects the hinge's dihedral angle down to `limit` if it is above (zero compliance).
void stopHinge(const EdgeStencil& hinge, double limit, Vec3* x, const double* w, Vec3* held_impulse) {
  double angle = 0.0;
  Vec3 grad[4];
  if (!dihedralAngleGradients(hinge, x, &angle, grad) || angle <= limit) return;
  const VertexIndex v[4] = {hinge.e0, hinge.e1, hinge.o0, hinge.o1};
  double denominator = 0.0;
  for (int i = 0; i < 4; ++i) denominator += w[v[i]] * grad[i].squaredNorm();
  if (!(denominator > 1e-24)) return;
  applyStencilCorrection(hinge, grad, -(angle - limit) / denominator, x, w, held_impulse);
}

}  // namespace

void FoldStops::solve(Vec3* x, const double* w, Vec3* held_impulse) {
  // A hinge is folded past 90 degrees exactly when the two (consistently oriented) normals point apart.
  for (std::size_t t = 0; t < triangles_.size(); ++t) {
    const Triangle& tri = triangles_[t];
    normals_[t] = (x[tri[1]] - x[tri[0]]).cross(x[tri[2]] - x[tri[0]]);
  }
  for (std::size_t t = 0; t < stops_.size(); ++t) {
    const FoldStop& stop = stops_[t];
    if (stop.hinge_count == 0) continue;
    bool over_all = true;
    for (int k = 0; k < stop.hinge_count && over_all; ++k) {
      over_all = normals_[t].dot(normals_[stop.neighbours[k]]) < 0.0;
    }
    if (!over_all) continue;
    for (int k = 0; k < stop.hinge_count; ++k) stopHinge(stop.hinges[k], kMaxFold, x, w, held_impulse);
  }
}

}  // namespace sbd_cloth
