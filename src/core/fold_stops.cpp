#include <sbd_cloth/core/bending_kernels.h>
#include <sbd_cloth/core/fold_stops.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <utility>

namespace sbd_cloth {
namespace {

/// The fewest triangles a thread gets in the normals' sweep and in the first tests (each writes its own
/// normal or hit).
constexpr std::size_t kTrianglesPerChunk = 4096;

}  // namespace

FoldStops::FoldStops(const ClothMesh& mesh, const MeshTopology& topology)
    : FoldStops(makeRestShape(mesh), topology) {}

FoldStops::FoldStops(std::shared_ptr<const RestShape> rest, const MeshTopology& topology)
    : rest_(std::move(rest)),
      stops_(rest_->triangles.size()),
      normals_(rest_->triangles.size()),
      last_pass_(rest_->triangles.size(), -1),
      beside_held_(rest_->positions.size(), 0) {
  // Reserved here, so that stepping does not allocate.
  active_.reserve(stops_.size());
  opened_.reserve(stops_.size());
  for (std::size_t t = 0; t < stops_.size(); ++t) {
    FoldStop& stop = stops_[t];
    stop.hinge_count = 0;
    // MeshTopology links two triangles only across an edge that exactly these two share, which is the edge
    // that interiorEdgeStencils() gives a stencil for (a triangle with a repeated corner can be linked to
    // itself, and has no hinge there).
    for (int neighbour : topology.triangleNeighbours(t)) {
      if (neighbour >= 0 && neighbour != static_cast<int>(t)) stop.neighbours[stop.hinge_count++] = neighbour;
    }
    if (stop.hinge_count < 2) stop.hinge_count = 0;  // a corner triangle can fold over its one neighbour
    if (stop.hinge_count > 0) watched_.push_back({static_cast<int>(t), stop.neighbours[0]});
  }
}

EdgeStencil FoldStops::hinge(int t, int k) const {
  const Triangle& own = rest_->triangles[t];
  const Triangle& other = rest_->triangles[stops_[t].neighbours[k]];
  const auto in_other = [&other](VertexIndex v) { return v == other[0] || v == other[1] || v == other[2]; };
  int shared[2] = {0, 1};  // corners of `own`
  int count = 0;
  for (int i = 0; i < 3 && count < 2; ++i) {
    if (in_other(own[i])) shared[count++] = i;
  }
  const VertexIndex e0 = own[shared[0]], e1 = own[shared[1]];
  const VertexIndex own_opposite = own[3 - shared[0] - shared[1]];
  VertexIndex other_opposite = other[0];
  for (const VertexIndex u : other) {
    if (u != e0 && u != e1) other_opposite = u;
  }
  return {std::min(e0, e1), std::max(e0, e1), std::min(own_opposite, other_opposite),
          std::max(own_opposite, other_opposite)};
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

bool FoldStops::foldedOverAll(int t) const {
  const FoldStop& stop = stops_[t];
  if (stop.hinge_count == 0) return false;
  for (int k = 0; k < stop.hinge_count; ++k) {
    if (!(normals_[t].dot(normals_[stop.neighbours[k]]) < 0.0)) return false;
  }
  return true;
}

void FoldStops::open(int t, Vec3* x, const double* w, Vec3* held_impulse) {
  // Unfolding one hinge to below 90 degrees is enough to unflip the triangle: the least folded one, the
  // smallest move (opening every hinge also moved the vertices beside a pin patch, and stretched the edges the
  // membrane had no iteration left to correct: hang_corner n = 100, max stretch 1.71 against 1.50).
  const FoldStop& stop = stops_[t];
  EdgeStencil hinges[3];
  int least = -1;
  double least_angle = 0.0;
  for (int k = 0; k < stop.hinge_count; ++k) {
    hinges[k] = hinge(t, k);
    double angle = 0.0;
    Vec3 grad[4];
    if (dihedralAngleGradients(hinges[k], x, &angle, grad) && (least < 0 || angle < least_angle)) {
      least = k;
      least_angle = angle;
    }
  }
  if (least >= 0) stopHinge(hinges[least], kOpenedFold, x, w, held_impulse);
  opened_.push_back(t);
}

void FoldStops::solve(Vec3* x, const double* w, Vec3* held_impulse, Scope scope,
                      const ParallelChunks* parallel) {
  // A hinge is folded past 90 degrees exactly when the two (consistently oriented) normals point apart. The
  // sweep over every triangle is the stops' whole cost while nothing is folded, so it runs on flat arrays: the
  // normals, then the first neighbour of each watched triangle (almost always on the same side, which ends the
  // test).
  const std::vector<Triangle>& triangles = rest_->triangles;
  const std::size_t count = triangles.size();
  if (count == 0) return;
  // Beside held vertices only: the corners of every triangle with a held corner are flagged, and a triangle is
  // watched when one of its corners is. (The vertices beside a held one are exactly those sharing a triangle
  // with it.) The flags change only when a vertex is held or released (heldChanged()).
  const bool everywhere = scope == Scope::kEverywhere;
  auto watched = [&](int t) {
    const Triangle& tri = triangles[t];
    return everywhere || beside_held_[tri[0]] || beside_held_[tri[1]] || beside_held_[tri[2]];
  };
  if (!everywhere && !beside_held_valid_) {
    beside_held_.assign(beside_held_.size(), 0);
    for (const Triangle& tri : triangles) {
      if (w[tri[0]] == 0.0 || w[tri[1]] == 0.0 || w[tri[2]] == 0.0) {
        for (const VertexIndex v : tri) beside_held_[v] = 1;
      }
    }
    beside_watched_.clear();
    beside_normals_.clear();
    for (const auto& entry : watched_) {
      const int t = entry[0];
      if (!watched(t)) continue;
      beside_watched_.push_back(entry);
      beside_normals_.push_back(t);
      beside_normals_.insert(beside_normals_.end(), stops_[t].neighbours.begin(),
                             stops_[t].neighbours.begin() + stops_[t].hinge_count);
    }
    std::sort(beside_normals_.begin(), beside_normals_.end());
    beside_normals_.erase(std::unique(beside_normals_.begin(), beside_normals_.end()), beside_normals_.end());
    beside_held_valid_ = true;
  }
  if (!everywhere && beside_watched_.empty()) return;
  const double* p = x[0].data();
  double* normal = normals_[0].data();
  auto computeNormal = [&](std::size_t t) {
    const Triangle& tri = triangles[t];
    const double* a = p + 3 * static_cast<std::size_t>(tri[0]);
    const double* b = p + 3 * static_cast<std::size_t>(tri[1]);
    const double* c = p + 3 * static_cast<std::size_t>(tri[2]);
    const double u0 = b[0] - a[0], u1 = b[1] - a[1], u2 = b[2] - a[2];
    const double v0 = c[0] - a[0], v1 = c[1] - a[1], v2 = c[2] - a[2];
    normal[3 * t] = u1 * v2 - u2 * v1;
    normal[3 * t + 1] = u2 * v0 - u0 * v2;
    normal[3 * t + 2] = u0 * v1 - u1 * v0;
  };
  opened_.clear();
  if (everywhere && parallel && parallel->threads() > 1) {
    // Two phases of one parallel region: the normals, then the first test of every watched triangle, which
    // reads only the normals (open() moves positions, never normals_), so its hits are those of the serial
    // scan; they are then opened in the scan's order. The scan ran on one thread after the normals: 1.7 % of
    // the 100 x 100 step's samples, which the second thread spent waiting. (On one thread the plain loops
    // below are about 1 % of the step faster: the same bits.)
    const std::size_t phases[3] = {0, count, count + watched_.size()};
    // Set only for a hit, which is rare, and cleared after it is opened: a char store in every iteration may
    // alias anything and made the loop reload its arrays' addresses (the one-thread step 1 % slower).
    first_hits_.resize(watched_.size(), 0);
    char* const hits = first_hits_.data();
    const std::array<int, 2>* const watched = watched_.data();
    const Vec3* const normals = normals_.data();
    parallel->forColours(phases, 2, kTrianglesPerChunk,
                         [&](std::size_t phase, std::size_t begin, std::size_t end) {
                           if (phase == 0) {
                             for (std::size_t t = begin; t < end; ++t) computeNormal(t);
                             return;
                           }
                           for (std::size_t i = begin - count; i < end - count; ++i) {
                             const int t = watched[i][0];
                             if (normals[t].dot(normals[watched[i][1]]) < 0.0 && foldedOverAll(t))
                               hits[i] = 1;
                           }
                         });
    const char* const hits_end = hits + watched_.size();
    for (char* hit = hits; (hit = static_cast<char*>(std::memchr(hit, 1, hits_end - hit))); ++hit) {
      *hit = 0;
      open(watched[hit - hits][0], x, w, held_impulse);
    }
  } else {
    if (everywhere) {
      for (std::size_t t = 0; t < count; ++t) computeNormal(t);
    } else {
      for (const int t : beside_normals_) computeNormal(static_cast<std::size_t>(t));
    }
    // (Every entry of beside_watched_ is watched, so the first test needs no watched() check.)
    for (const auto& [t, first_neighbour] : everywhere ? watched_ : beside_watched_) {
      if (normals_[t].dot(normals_[first_neighbour]) < 0.0 && foldedOverAll(t)) open(t, x, w, held_impulse);
    }
  }
  // Opening one triangle moves vertices of its neighbours, and one linearised projection may leave a sharp
  // fold still past 90 degrees: look again at the opened triangles and their neighbours (each once, with
  // fresh normals) until none is folded over all of its neighbours, at most kMaxPasses passes in all. (Only
  // the passes read last_pass_: a substep that opened nothing skips its 4 bytes per triangle.)
  if (!opened_.empty()) std::fill(last_pass_.begin(), last_pass_.end(), -1);
  for (int pass = 1; pass < kMaxPasses && !opened_.empty(); ++pass) {
    active_.clear();
    for (const int t : opened_) {
      for (int k = -1; k < stops_[t].hinge_count; ++k) {
        const int u = k < 0 ? t : stops_[t].neighbours[k];
        if (last_pass_[u] == pass) continue;
        last_pass_[u] = pass;
        active_.push_back(u);
      }
    }
    auto refresh = [&](int t) {
      const Triangle& tri = triangles[t];
      normals_[t] = (x[tri[1]] - x[tri[0]]).cross(x[tri[2]] - x[tri[0]]);
    };
    for (const int t : active_) {
      refresh(t);
      for (int k = 0; k < stops_[t].hinge_count; ++k) refresh(stops_[t].neighbours[k]);
    }
    opened_.clear();
    for (const int t : active_) {
      if (watched(t) && foldedOverAll(t)) open(t, x, w, held_impulse);
    }
  }
}

}  // namespace sbd_cloth
