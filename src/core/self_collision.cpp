#include <sbd_cloth/core/self_collision.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "box_pairs.h"
#include "simd.h"

#if SBD_CLOTH_SIMD && defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace sbd_cloth {
namespace {

using detail::Box;

constexpr std::uint64_t pairKey(std::size_t first, std::size_t second) {
  return (static_cast<std::uint64_t>(first) << 32) | static_cast<std::uint64_t>(second);
}
constexpr int firstOf(std::uint64_t key) { return static_cast<int>(key >> 32); }
constexpr int secondOf(std::uint64_t key) { return static_cast<int>(key & 0xffffffffu); }

/// CSR lists from pair keys (first << 32 | second) in any order: list `first` holds every `second`,
/// ascending; with `both_orders` each pair also puts `first` in the list of `second`.
void fillSortedLists(const std::vector<std::uint64_t>& pairs, std::size_t lists, bool both_orders,
                     std::vector<int>* offsets, std::vector<int>* items) {
  std::vector<int>& start = *offsets;
  start.assign(lists + 1, 0);
  for (const std::uint64_t key : pairs) {
    ++start[firstOf(key) + 1];
    if (both_orders) ++start[secondOf(key) + 1];
  }
  for (std::size_t k = 0; k < lists; ++k) start[k + 1] += start[k];
  items->resize(static_cast<std::size_t>(start[lists]));
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (const std::uint64_t key : pairs) {
    (*items)[fill[firstOf(key)]++] = secondOf(key);
    if (both_orders) (*items)[fill[secondOf(key)]++] = firstOf(key);
  }
  for (std::size_t k = 0; k < lists; ++k) std::sort(items->begin() + start[k], items->begin() + start[k + 1]);
}

/// The most a contact's correction may move one particle, in units of the correction (applyCorrection()).
constexpr double kMaxLeverage = 4.0;

/// Splits a relative correction `delta` of the contact's "pair" coordinate sum_k coefficient_k x_k over the
/// four particles by inverse mass (the XPBD / PBD update for a constraint with gradient coefficient_k * n).
/// No particle moves by more than kMaxLeverage times `delta`: where the only free particle has a small
/// coefficient (a contact point next to a held corner, the others held), the exact update moves it by
/// delta / coefficient, metres for a millimetre's correction (a 64 x 64 cloth crushed by pins and grasps
/// threw a vertex 800 m in one substep, then 1e35 m). With every particle free the factors are at most
/// about 1.4 (equal masses), so only such held levers are shortened; the rest of their correction is left to
/// the next substeps.
void applyCorrection(Vec3* const x[4], const double w[4], const double coefficient[4], double weight_sum,
                     const Vec3& delta) {
  for (int k = 0; k < 4; ++k) {
    if (w[k] > 0.0) {
      const double factor = std::clamp(w[k] * coefficient[k] / weight_sum, -kMaxLeverage, kMaxLeverage);
      *x[k] += factor * delta;
    }
  }
}

/// The contact along unit normal n with separation `separation` < thickness: pushes the pair apart to the
/// thickness, then applies positional Coulomb friction to the substep's relative tangential motion
/// (Macklin et al. 2014, "Unified particle physics for real-time applications", section 6.1: static within
/// mu * correction, else kinetic).
bool resolveProximity(Vec3* const x[4], const Vec3* const previous[4], const double w[4],
                      const double coefficient[4], const Vec3& n, double separation, double thickness,
                      double friction) {
  double weight_sum = 0.0;
  for (int k = 0; k < 4; ++k) weight_sum += w[k] * coefficient[k] * coefficient[k];
  if (weight_sum <= 0.0) return false;
  const double correction = thickness - separation;
  applyCorrection(x, w, coefficient, weight_sum, correction * n);
  if (friction <= 0.0) return true;
  Vec3 relative = Vec3::Zero();
  for (int k = 0; k < 4; ++k) relative += coefficient[k] * (*x[k] - *previous[k]);
  const Vec3 tangential = relative - relative.dot(n) * n;
  const double length = tangential.norm();
  const double limit = friction * correction;
  if (length <= 0.0) return true;
  applyCorrection(x, w, coefficient, weight_sum, -tangential * (length <= limit ? 1.0 : limit / length));
  return true;
}

/// True when the boxes swept by the first `split` points and by the others over the substep (start and end
/// positions) are more than `thickness` apart: then the two primitives neither came within the thickness
/// nor crossed. The cheap rejection that most candidate pairs take.
#if SBD_CLOTH_SIMD && defined(__SSE2__)
// x and y in one SSE2 register and z in another (Vec3 is three unaligned doubles). For finite positions the
// same answer as the Eigen form below, whatever the order of the minima (a non-finite step is rolled back).
bool sweptBoxesApart(const Vec3* const x[4], const Vec3* const previous[4], int split, double thickness) {
  auto xy = [](const Vec3* p) { return _mm_loadu_pd(p->data()); };
  auto z = [](const Vec3* p) { return _mm_load_sd(p->data() + 2); };
  __m128d lo_xy[2], hi_xy[2], lo_z[2], hi_z[2];
  for (int side = 0; side < 2; ++side) {
    const int begin = side == 0 ? 0 : split, end = side == 0 ? split : 4;
    lo_xy[side] = _mm_min_pd(xy(x[begin]), xy(previous[begin]));
    hi_xy[side] = _mm_max_pd(xy(x[begin]), xy(previous[begin]));
    lo_z[side] = _mm_min_pd(z(x[begin]), z(previous[begin]));
    hi_z[side] = _mm_max_pd(z(x[begin]), z(previous[begin]));
    for (int k = begin + 1; k < end; ++k) {
      lo_xy[side] = _mm_min_pd(lo_xy[side], _mm_min_pd(xy(x[k]), xy(previous[k])));
      hi_xy[side] = _mm_max_pd(hi_xy[side], _mm_max_pd(xy(x[k]), xy(previous[k])));
      lo_z[side] = _mm_min_pd(lo_z[side], _mm_min_pd(z(x[k]), z(previous[k])));
      hi_z[side] = _mm_max_pd(hi_z[side], _mm_max_pd(z(x[k]), z(previous[k])));
    }
  }
  const __m128d limit = _mm_set1_pd(thickness);
  const __m128d apart_xy = _mm_or_pd(_mm_cmpgt_pd(_mm_sub_pd(lo_xy[0], hi_xy[1]), limit),
                                     _mm_cmpgt_pd(_mm_sub_pd(lo_xy[1], hi_xy[0]), limit));
  const __m128d apart_z = _mm_or_pd(_mm_cmpgt_pd(_mm_sub_pd(lo_z[0], hi_z[1]), limit),
                                    _mm_cmpgt_pd(_mm_sub_pd(lo_z[1], hi_z[0]), limit));
  return (_mm_movemask_pd(apart_xy) | (_mm_movemask_pd(apart_z) & 1)) != 0;
}
#else
bool sweptBoxesApart(const Vec3* const x[4], const Vec3* const previous[4], int split, double thickness) {
  Vec3 lo_a = x[0]->cwiseMin(*previous[0]), hi_a = x[0]->cwiseMax(*previous[0]);
  for (int k = 1; k < split; ++k) {
    lo_a = lo_a.cwiseMin(*x[k]).cwiseMin(*previous[k]);
    hi_a = hi_a.cwiseMax(*x[k]).cwiseMax(*previous[k]);
  }
  Vec3 lo_b = x[split]->cwiseMin(*previous[split]), hi_b = x[split]->cwiseMax(*previous[split]);
  for (int k = split + 1; k < 4; ++k) {
    lo_b = lo_b.cwiseMin(*x[k]).cwiseMin(*previous[k]);
    hi_b = hi_b.cwiseMax(*x[k]).cwiseMax(*previous[k]);
  }
  return ((lo_a.array() - hi_b.array()).maxCoeff() > thickness) ||
         ((lo_b.array() - hi_a.array()).maxCoeff() > thickness);
}
#endif

/// True when the line through p and q passes inside triangle (a, b, c) (the signs of the three tetrahedra's
/// volumes agree, Ericson, "Real-Time Collision Detection", 5.3.4); with p and q on opposite sides of its plane
/// the segment then pierces the triangle.
bool lineThroughTriangle(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 d = q - p;
  const double u = d.dot((b - p).cross(c - p)), v = d.dot((c - p).cross(a - p)), w = d.dot((a - p).cross(b - p));
  return (u > 0.0 && v > 0.0 && w > 0.0) || (u < 0.0 && v < 0.0 && w < 0.0);
}

double pointTriangleDistance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  Vec3 weights;
  return (p - closestPointOnTriangle(p, a, b, c, &weights)).norm();
}

}  // namespace

Vec3 closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Vec3* weights) {
  // Voronoi regions of the vertices, then the edges, then the face (Ericson 5.1.5).
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) {
    *weights = Vec3(1, 0, 0);
    return a;
  }
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) {
    *weights = Vec3(0, 1, 0);
    return b;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    const double v = d1 / (d1 - d3);
    *weights = Vec3(1 - v, v, 0);
    return a + v * ab;
  }
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) {
    *weights = Vec3(0, 0, 1);
    return c;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    const double w = d2 / (d2 - d6);
    *weights = Vec3(1 - w, 0, w);
    return a + w * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    *weights = Vec3(0, 1 - w, w);
    return b + w * (c - b);
  }
  const double denominator = va + vb + vc;
  if (!(std::abs(denominator) > 0.0)) {  // a degenerate triangle: its first vertex
    *weights = Vec3(1, 0, 0);
    return a;
  }
  const double v = vb / denominator, w = vc / denominator;
  *weights = Vec3(1 - v - w, v, w);
  return a + ab * v + ac * w;
}

double closestPointsOfSegments(const Vec3& p1, const Vec3& p2, const Vec3& q1, const Vec3& q2, double* s,
                               double* u) {
  // Ericson 5.1.9, with the degenerate (point) cases.
  const Vec3 d1 = p2 - p1, d2 = q2 - q1, r = p1 - q1;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  constexpr double kTiny = 1e-30;
  if (a <= kTiny && e <= kTiny) {
    *s = *u = 0.0;
  } else if (a <= kTiny) {
    *s = 0.0;
    *u = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= kTiny) {
      *u = 0.0;
      *s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2);
      const double denominator = a * e - b * b;
      *s = denominator > 0.0 ? std::clamp((b * f - c * e) / denominator, 0.0, 1.0) : 0.0;
      *u = (b * *s + f) / e;
      if (*u < 0.0) {
        *u = 0.0;
        *s = std::clamp(-c / a, 0.0, 1.0);
      } else if (*u > 1.0) {
        *u = 1.0;
        *s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p1 + *s * d1) - (q1 + *u * d2)).squaredNorm();
}

bool solveVertexTriangleContact(Vec3* const x[4], const Vec3* const previous[4], const double w[4],
                                double thickness, double friction) {
  if (sweptBoxesApart(x, previous, 1, thickness)) return false;
  const Vec3& p = *x[0];
  const Vec3& a = *x[1];
  const Vec3& b = *x[2];
  const Vec3& c = *x[3];
  Vec3 normal = (b - a).cross(c - a);
  const double twice_area = normal.norm();
  if (!(twice_area > 0.0)) return false;
  normal /= twice_area;
  const double height = normal.dot(p - a);
  // Cheap rejection first: far from the plane on either side, nothing crossed within this substep.
  const Vec3 previous_normal = (*previous[2] - *previous[1]).cross(*previous[3] - *previous[1]);
  const double previous_height = previous_normal.dot(*previous[0] - *previous[1]);
  // The side the vertex was on at the start of the substep, in the current normal's orientation.
  double side = previous_height >= 0.0 ? 1.0 : -1.0;
  if (previous_normal.dot(normal) < 0.0) side = -side;
  const double separation = side * height;
  if (separation >= thickness) return false;
  // Only where p projects into the triangle (barycentric coordinates of the projection all >= 0).
  const Vec3 projected = p - height * normal;
  const double wa = (b - projected).cross(c - projected).dot(normal) / twice_area;
  const double wb = (c - projected).cross(a - projected).dot(normal) / twice_area;
  const double wc = 1.0 - wa - wb;
  if (wa < 0.0 || wb < 0.0 || wc < 0.0) return false;
  // A vertex much further through than one substep's motion can carry it was not on this side: a layer
  // behind the triangle, not a crossing (the bound is generous: any motion up to the thickness plus its own
  // substep displacement).
  const double travelled = (p - *previous[0]).norm() + (a - *previous[1]).norm() +
                           (b - *previous[2]).norm() + (c - *previous[3]).norm();
  if (separation < -(thickness + travelled)) return false;
  const double coefficient[4] = {1.0, -wa, -wb, -wc};
  return resolveProximity(x, previous, w, coefficient, side * normal, separation, thickness, friction);
}

bool solveEdgeEdgeContact(Vec3* const x[4], const Vec3* const previous[4], const double w[4],
                          double thickness, double friction) {
  if (sweptBoxesApart(x, previous, 2, thickness)) return false;
  double s = 0.0, u = 0.0;
  const Vec3 &p1 = *x[0], &p2 = *x[1], &q1 = *x[2], &q2 = *x[3];
  const double distance_squared = closestPointsOfSegments(p1, p2, q1, q2, &s, &u);
  const Vec3 offset = (p1 + s * (p2 - p1)) - (q1 + u * (q2 - q1));
  const Vec3 previous_offset = (*previous[0] + s * (*previous[1] - *previous[0])) -
                               (*previous[2] + u * (*previous[3] - *previous[2]));
  const bool interior = s > 0.0 && s < 1.0 && u > 0.0 && u < 1.0;
  // Crossed within the substep: the closest points swapped sides (only meaningful between interior points;
  // at an end point the offset swings around the vertex without any crossing).
  const bool crossed = interior && offset.dot(previous_offset) < 0.0;
  if (!crossed && distance_squared >= thickness * thickness) return false;
  // Nearly parallel edges have no unique closest points; the vertex-triangle contacts hold them.
  const Vec3 e1 = p2 - p1, e2 = q2 - q1;
  if (e1.cross(e2).squaredNorm() < 1e-6 * e1.squaredNorm() * e2.squaredNorm()) return false;
  Vec3 normal;
  double separation;
  if (crossed) {
    const double previous_length = previous_offset.norm();
    const double travelled = (p1 - *previous[0]).norm() + (p2 - *previous[1]).norm() +
                             (q1 - *previous[2]).norm() + (q2 - *previous[3]).norm();
    if (!(previous_length > 0.0) || previous_length > thickness + travelled) return false;
    normal = previous_offset / previous_length;
    separation = offset.dot(normal);
  } else {
    const double distance = std::sqrt(distance_squared);
    if (distance > 1e-12 * thickness) {
      normal = offset / distance;
    } else {
      const double previous_length = previous_offset.norm();
      if (!(previous_length > 0.0)) return false;
      normal = previous_offset / previous_length;
    }
    separation = distance;
  }
  const double coefficient[4] = {1.0 - s, s, -(1.0 - u), -u};
  return resolveProximity(x, previous, w, coefficient, normal, separation, thickness, friction);
}

// --- motion boxes ------------------------------------------------------------------------------------------

namespace {

/// The doubles of a motion box's bound (self_collision.h: x, y, z and a lane that stays 0).
constexpr int kBoundLanes = 4;

void storeVec3(double* p, const Vec3& v) {
  p[0] = v.x();
  p[1] = v.y();
  p[2] = v.z();
  p[3] = 0.0;
}

}  // namespace

SelfCollision::MotionBox SelfCollision::MotionBox::empty() {
  const Vec3 inf = Vec3::Constant(std::numeric_limits<double>::infinity());
  MotionBox box;
  for (double* bound : {box.lo, box.linear_lo, box.quadratic_lo}) storeVec3(bound, inf);
  for (double* bound : {box.hi, box.linear_hi, box.quadratic_hi}) storeVec3(bound, -inf);
  return box;
}

SelfCollision::MotionBox SelfCollision::MotionBox::of(const Vec3& lo, const Vec3& hi, const Vec3& linear,
                                                      const Vec3& quadratic) {
  MotionBox box;
  storeVec3(box.lo, lo);
  storeVec3(box.hi, hi);
  storeVec3(box.linear_lo, linear);
  storeVec3(box.linear_hi, linear);
  storeVec3(box.quadratic_lo, quadratic);
  storeVec3(box.quadratic_hi, quadratic);
  return box;
}

// Inline here: every use is in this file, and apart() is the broad phase's most frequent test.
#if SBD_CLOTH_SIMD && defined(__SSE2__)
// On x86-64, SSE2 instructions on the two halves of each bound, loaded and stored in place: MINPD (x, y) is
// x < y ? x : y and MAXPD (x, y) is x > y ? x : y, NaN and signed zeros included, i.e. the portable form's
// selects below with their operands swapped, and one MOVMSKPD tells whether any lane is positive. GCC
// compiled the select on vector types into compare-and-blend sequences, and a comparison's lanes into
// extractions one by one: the motion boxes' tests took about twice the instructions (callgrind, the 100 x 100
// corner fall; docs/results.md).
SBD_CLOTH_ALWAYS_INLINE inline void SelfCollision::MotionBox::add(const MotionBox& other) {
  for (int half = 0; half < kBoundLanes; half += 2) {
    _mm_store_pd(lo + half, _mm_min_pd(_mm_load_pd(other.lo + half), _mm_load_pd(lo + half)));
    _mm_store_pd(hi + half, _mm_max_pd(_mm_load_pd(other.hi + half), _mm_load_pd(hi + half)));
    _mm_store_pd(linear_lo + half,
                 _mm_min_pd(_mm_load_pd(other.linear_lo + half), _mm_load_pd(linear_lo + half)));
    _mm_store_pd(linear_hi + half,
                 _mm_max_pd(_mm_load_pd(other.linear_hi + half), _mm_load_pd(linear_hi + half)));
    _mm_store_pd(quadratic_lo + half,
                 _mm_min_pd(_mm_load_pd(other.quadratic_lo + half), _mm_load_pd(quadratic_lo + half)));
    _mm_store_pd(quadratic_hi + half,
                 _mm_max_pd(_mm_load_pd(other.quadratic_hi + half), _mm_load_pd(quadratic_hi + half)));
  }
}

SBD_CLOTH_ALWAYS_INLINE inline bool SelfCollision::MotionBox::apart(const MotionBox& other) const {
  const __m128d zero = _mm_setzero_pd();
  __m128d positive = zero;
  for (int half = 0; half < kBoundLanes; half += 2) {
    auto at = [half](const double* bound) { return _mm_load_pd(bound + half); };
    // min(x, 0) as the portable closing() computes it (0 < x ? 0 : x): MINPD (0, x).
    const __m128d closing_from_above =
        _mm_add_pd(_mm_min_pd(zero, _mm_sub_pd(at(linear_lo), at(other.linear_hi))),
                   _mm_min_pd(zero, _mm_sub_pd(at(quadratic_lo), at(other.quadratic_hi))));
    const __m128d closing_from_below =
        _mm_add_pd(_mm_min_pd(zero, _mm_sub_pd(at(other.linear_lo), at(linear_hi))),
                   _mm_min_pd(zero, _mm_sub_pd(at(other.quadratic_lo), at(quadratic_hi))));
    const __m128d above = _mm_add_pd(_mm_sub_pd(at(lo), at(other.hi)), closing_from_above);
    const __m128d below = _mm_add_pd(_mm_sub_pd(at(other.lo), at(hi)), closing_from_below);
    positive = _mm_or_pd(positive, _mm_or_pd(_mm_cmpgt_pd(above, zero), _mm_cmpgt_pd(below, zero)));
  }
  return _mm_movemask_pd(positive) != 0;
}
#else
// The portable form, lane by lane: std::min and std::max as Eigen's cwiseMin, cwiseMax and Array::min(scalar)
// compute them (b < a ? b : a), so that the boxes are those of the former Eigen code to the bit.
SBD_CLOTH_ALWAYS_INLINE inline void SelfCollision::MotionBox::add(const MotionBox& other) {
  auto grow = [](double* lower, double* upper, const double* other_lower, const double* other_upper) {
    for (int lane = 0; lane < kBoundLanes; ++lane) {
      lower[lane] = other_lower[lane] < lower[lane] ? other_lower[lane] : lower[lane];
      upper[lane] = upper[lane] < other_upper[lane] ? other_upper[lane] : upper[lane];
    }
  };
  grow(lo, hi, other.lo, other.hi);
  grow(linear_lo, linear_hi, other.linear_lo, other.linear_hi);
  grow(quadratic_lo, quadratic_hi, other.quadratic_lo, other.quadratic_hi);
}

SBD_CLOTH_ALWAYS_INLINE inline bool SelfCollision::MotionBox::apart(const MotionBox& other) const {
  auto closing = [](double gap) { return 0.0 < gap ? 0.0 : gap; };  // min(gap, 0)
  for (int lane = 0; lane < kBoundLanes; ++lane) {
    const double closing_from_above = closing(linear_lo[lane] - other.linear_hi[lane]) +
                                      closing(quadratic_lo[lane] - other.quadratic_hi[lane]);
    const double closing_from_below = closing(other.linear_lo[lane] - linear_hi[lane]) +
                                      closing(other.quadratic_lo[lane] - quadratic_hi[lane]);
    if ((lo[lane] - other.hi[lane]) + closing_from_above > 0.0 ||
        (other.lo[lane] - hi[lane]) + closing_from_below > 0.0)
      return true;
  }
  return false;
}
#endif

// --- the stage ----------------------------------------------------------------------------------------------

double defaultSelfCollisionThickness(double mean_rest_edge_length) { return 0.5 * mean_rest_edge_length; }

SelfCollision::SelfCollision(const std::vector<Triangle>& triangles, const MeshTopology& topology,
                             const std::vector<Vec3>& rest_positions, double thickness)
    : triangles_(triangles),
      edges_(topology.edges()),
      rest_positions_(rest_positions),
      thickness_(thickness),
      mean_edge_(topology.meanRestEdgeLength()) {
  if (!(thickness > 0.0 && std::isfinite(thickness))) {
    throw std::invalid_argument("self-collision thickness must be a finite number > 0, got " +
                                std::to_string(thickness));
  }
  buildRestFilter();
  buildHierarchy();
  neighbour_offsets_.assign(1, 0);
  for (std::size_t v = 0; v < rest_positions_.size(); ++v) {
    const auto range = topology.neighbours(static_cast<VertexIndex>(v));
    neighbours_.insert(neighbours_.end(), range.first, range.second);
    neighbour_offsets_.push_back(static_cast<int>(neighbours_.size()));
  }
  tangled_.assign(rest_positions_.size(), 0);
  // Room for the re-found vertices and for as many candidates as the budget allows, so that stepping does
  // not allocate (reserved, not touched: the memory in use grows with the candidates).
  left_.reserve(rest_positions_.size());
  is_left_.assign(rest_positions_.size(), 0);
  scratch_velocity_.resize(rest_positions_.size());
  cone_positions_.resize(rest_positions_.size());
  dirty_nodes_.reserve(nodes_.size());
  vertex_triangle_.reserve(kCandidatesPerVertex * rest_positions_.size() + 1);
  edge_edge_.reserve(kCandidatesPerVertex * rest_positions_.size() + 1);
}

// FleX's rule (Macklin et al. 2014, section 7.1): pairs closer than the contact distance in the rest shape
// never collide, so a flat or gently curved cloth does not push itself apart, and the contacts that remain
// are between parts that are far apart along the cloth (layers). Here with vertex-triangle and edge-edge rest
// distances; a primitive's own triangles and edges are at distance 0 and therefore always excluded. The
// radius is 1.5 thicknesses rather than one: more than the thickness plus two slacks (findCandidates), so
// that a cloth in its rest shape has no candidate pairs at all, and still below a regular grid's spacing
// (about 1.75 thicknesses at the default), so that every pair of vertices one quad apart keeps colliding.
void SelfCollision::buildRestFilter() {
  const double radius = kRestFilterRadius * thickness_;
  std::vector<Box> vertex_boxes(rest_positions_.size()), triangle_boxes(triangles_.size()),
      edge_boxes(edges_.size());
  const Vec3 half(0.5 * radius, 0.5 * radius, 0.5 * radius);
  for (std::size_t v = 0; v < rest_positions_.size(); ++v)
    vertex_boxes[v] = {rest_positions_[v] - half, rest_positions_[v] + half};
  for (std::size_t t = 0; t < triangles_.size(); ++t) {
    const Vec3 &x0 = rest_positions_[triangles_[t][0]], &x1 = rest_positions_[triangles_[t][1]],
               &x2 = rest_positions_[triangles_[t][2]];
    triangle_boxes[t] = {x0.cwiseMin(x1).cwiseMin(x2) - half, x0.cwiseMax(x1).cwiseMax(x2) + half};
  }
  for (std::size_t e = 0; e < edges_.size(); ++e) {
    const Vec3 &x0 = rest_positions_[edges_[e].a], &x1 = rest_positions_[edges_[e].b];
    edge_boxes[e] = {x0.cwiseMin(x1) - half, x0.cwiseMax(x1) + half};
  }
  // The pairs go into their lists by a counting sort (a count per list, then a fill), and each short list is
  // sorted on its own: a sort of every pair's key took 90 ms of a 250 x 250 cloth's start-up. The edges come
  // first, as they have more pairs: the vertices then reuse the finder's and the pairs' memory (fresh memory
  // costs its page faults, which were a fifth of this start-up).
  detail::BoxPairFinder finder;
  std::vector<std::uint64_t> pairs;
  // Both orders of each edge pair, so that either edge's list can be searched.
  finder.find(edge_boxes, edge_boxes, true, [&](std::size_t e, std::size_t f) {
    double s, u;
    const Edge &a = edges_[e], &b = edges_[f];
    if (closestPointsOfSegments(rest_positions_[a.a], rest_positions_[a.b], rest_positions_[b.a],
                                rest_positions_[b.b], &s, &u) < radius * radius) {
      pairs.push_back(pairKey(e, f));
    }
  });
  fillSortedLists(pairs, edges_.size(), true, &near_edge_offsets_, &near_edges_);

  pairs.clear();
  finder.find(vertex_boxes, triangle_boxes, false, [&](std::size_t v, std::size_t t) {
    const Triangle& tri = triangles_[t];
    if (pointTriangleDistance(rest_positions_[v], rest_positions_[tri[0]], rest_positions_[tri[1]],
                              rest_positions_[tri[2]]) < radius) {
      pairs.push_back(pairKey(v, t));
    }
  });
  fillSortedLists(pairs, rest_positions_.size(), false, &near_triangle_offsets_, &near_triangles_);
}

// The hierarchy: median splits of the rest centroids along their longest extent (a rest-space BVH, refitted
// rather than rebuilt as the cloth moves; its leaves stay compact patches of the cloth). Each vertex and
// edge is owned by the leaf of the first ordered triangle that holds it.
void SelfCollision::buildHierarchy() {
  const std::size_t count = triangles_.size();
  std::vector<Vec3> centroids(count);
  for (std::size_t t = 0; t < count; ++t) {
    centroids[t] = (rest_positions_[triangles_[t][0]] + rest_positions_[triangles_[t][1]] +
                    rest_positions_[triangles_[t][2]]) / 3.0;
  }
  ordered_triangles_.resize(count);
  for (std::size_t t = 0; t < count; ++t) ordered_triangles_[t] = static_cast<int>(t);
  nodes_.clear();
  if (count == 0) return;
  // A split leaves at least two triangles on each side, so there are fewer nodes than triangles: reserved
  // (not touched) so that the nodes are not copied as they grow (a 250 x 250 cloth's 65,535 nodes of nearly
  // 300 bytes outgrew the old reserve of one per two triangles and were moved to fresh memory).
  nodes_.reserve(count);
  buildNode(0, static_cast<int>(count), centroids);

  // Ownership, leaf by leaf in preorder (which is also the order of the triangle ranges).
  std::vector<int> vertex_owner(rest_positions_.size(), -1), edge_owner(edges_.size(), -1);
  auto edgeIndex = [this](VertexIndex a, VertexIndex b) {
    if (a > b) std::swap(a, b);
    const auto it = std::lower_bound(edges_.begin(), edges_.end(), Edge{a, b}, [](const Edge& x, const Edge& y) {
      return x.a < y.a || (x.a == y.a && x.b < y.b);
    });
    return it != edges_.end() && it->a == a && it->b == b ? static_cast<int>(it - edges_.begin()) : -1;
  };
  owned_vertices_.clear();
  owned_edges_.clear();
  for (std::size_t n = 0; n < nodes_.size(); ++n) {
    Node& node = nodes_[n];
    if (node.left >= 0) continue;
    node.vertex_begin = static_cast<int>(owned_vertices_.size());
    node.edge_begin = static_cast<int>(owned_edges_.size());
    for (int k = node.triangle_begin; k < node.triangle_end; ++k) {
      const Triangle& tri = triangles_[ordered_triangles_[k]];
      for (int c = 0; c < 3; ++c) {
        if (vertex_owner[tri[c]] < 0) {
          vertex_owner[tri[c]] = static_cast<int>(n);
          owned_vertices_.push_back(tri[c]);
        }
        const int e = edgeIndex(tri[c], tri[(c + 1) % 3]);
        if (e >= 0 && edge_owner[e] < 0) {
          edge_owner[e] = static_cast<int>(n);
          owned_edges_.push_back(e);
        }
      }
    }
    node.vertex_end = static_cast<int>(owned_vertices_.size());
    node.edge_end = static_cast<int>(owned_edges_.size());
  }
  ordered_triangle_vertices_.resize(count);
  for (std::size_t k = 0; k < count; ++k) ordered_triangle_vertices_[k] = triangles_[ordered_triangles_[k]];
  owned_edge_vertices_.resize(owned_edges_.size());
  for (std::size_t i = 0; i < owned_edges_.size(); ++i) owned_edge_vertices_[i] = edges_[owned_edges_[i]];
  // Each leaf's vertices once, in the order its triangles first name them: its box when none is torn.
  leaf_vertex_offsets_.assign(1, 0);
  leaf_vertices_.clear();
  std::vector<char> in_leaf(rest_positions_.size(), 0);
  for (const Node& node : nodes_) {
    const std::size_t first = leaf_vertices_.size();
    if (node.left < 0) {
      for (int k = node.triangle_begin; k < node.triangle_end; ++k) {
        for (VertexIndex v : ordered_triangle_vertices_[k]) {
          if (!in_leaf[v]) leaf_vertices_.push_back(v);
          in_leaf[v] = 1;
        }
      }
    }
    for (std::size_t j = first; j < leaf_vertices_.size(); ++j) in_leaf[leaf_vertices_[j]] = 0;
    leaf_vertex_offsets_.push_back(static_cast<int>(leaf_vertices_.size()));
  }

  // Connectivity of each node's triangles (union-find over shared vertices), and each triangle's tilt bound.
  std::vector<int> parent(count), first_triangle_of_vertex(rest_positions_.size(), -1);
  auto root = [&parent](int t) {
    while (parent[t] != t) t = parent[t] = parent[parent[t]];  // path halving
    return t;
  };
  for (Node& node : nodes_) {
    for (int k = node.triangle_begin; k < node.triangle_end; ++k) parent[k] = k;
    for (int k = node.triangle_begin; k < node.triangle_end; ++k) {
      for (VertexIndex v : triangles_[ordered_triangles_[k]]) {
        int& first = first_triangle_of_vertex[v];
        if (first >= node.triangle_begin && first < node.triangle_end) {
          parent[root(k)] = root(first);
        } else {
          first = k;
        }
      }
    }
    int roots = 0;
    for (int k = node.triangle_begin; k < node.triangle_end; ++k) roots += root(k) == k ? 1 : 0;
    node.connected = roots == 1;
    for (int k = node.triangle_begin; k < node.triangle_end; ++k)
      for (VertexIndex v : triangles_[ordered_triangles_[k]]) first_triangle_of_vertex[v] = -1;
  }

  // The leaves that share a vertex with each leaf (CSR over node indices, ascending; empty for inner nodes).
  std::vector<std::vector<int>> leaves_of_vertex(rest_positions_.size());
  for (std::size_t n = 0; n < nodes_.size(); ++n) {
    const Node& node = nodes_[n];
    if (node.left >= 0) continue;
    for (int k = node.triangle_begin; k < node.triangle_end; ++k)
      for (VertexIndex v : triangles_[ordered_triangles_[k]]) leaves_of_vertex[v].push_back(static_cast<int>(n));
  }
  vertex_leaf_offsets_.assign(1, 0);
  vertex_leaves_.clear();
  for (const std::vector<int>& leaves : leaves_of_vertex) {
    vertex_leaves_.insert(vertex_leaves_.end(), leaves.begin(), leaves.end());
    vertex_leaf_offsets_.push_back(static_cast<int>(vertex_leaves_.size()));
  }
  parents_.assign(nodes_.size(), -1);
  for (std::size_t n = 0; n < nodes_.size(); ++n) {
    if (nodes_[n].left >= 0) parents_[nodes_[n].left] = parents_[nodes_[n].right] = static_cast<int>(n);
  }
  adjacent_leaf_offsets_.assign(1, 0);
  adjacent_leaves_.clear();
  std::vector<int> adjacent;
  for (std::size_t n = 0; n < nodes_.size(); ++n) {
    const Node& node = nodes_[n];
    adjacent.clear();
    if (node.left < 0) {
      for (int k = node.triangle_begin; k < node.triangle_end; ++k)
        for (VertexIndex v : triangles_[ordered_triangles_[k]])
          for (int leaf : leaves_of_vertex[v])
            if (leaf != static_cast<int>(n)) adjacent.push_back(leaf);
      std::sort(adjacent.begin(), adjacent.end());
      adjacent.erase(std::unique(adjacent.begin(), adjacent.end()), adjacent.end());
    }
    adjacent_leaves_.insert(adjacent_leaves_.end(), adjacent.begin(), adjacent.end());
    adjacent_leaf_offsets_.push_back(static_cast<int>(adjacent_leaves_.size()));
  }
  updateTilts();
}

int SelfCollision::buildNode(int begin, int end, const std::vector<Vec3>& centroids) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  nodes_[index].triangle_begin = begin;
  nodes_[index].triangle_end = end;
  if (end - begin <= kLeafTriangles) return index;
  Vec3 lo = centroids[ordered_triangles_[begin]], hi = lo;
  for (int k = begin + 1; k < end; ++k) {
    lo = lo.cwiseMin(centroids[ordered_triangles_[k]]);
    hi = hi.cwiseMax(centroids[ordered_triangles_[k]]);
  }
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  const int middle = begin + (end - begin) / 2;
  std::nth_element(ordered_triangles_.begin() + begin, ordered_triangles_.begin() + middle,
                   ordered_triangles_.begin() + end,
                   [&](int a, int b) { return centroids[a][axis] < centroids[b][axis]; });
  const int left = buildNode(begin, middle, centroids);
  const int right = buildNode(middle, end, centroids);
  nodes_[index].left = left;
  nodes_[index].right = right;
  return index;
}

// Each triangle's tilt bound and torn limit, in hierarchy order. The tilt: how far the slacks of its vertices
// can turn its normal; relative to the opposite edge a vertex is at most two slacks off, over the triangle's
// smallest rest altitude. Every vertex's slack is kSlackFloor thicknesses (findCandidates()), so the bound
// changes only with the thickness.
void SelfCollision::updateTilts() {
  torn_.assign(triangles_.size(), 0);
  edge_torn_.assign(edges_.size(), 0);
  owned_edge_limit2_.resize(owned_edges_.size());
  for (std::size_t i = 0; i < owned_edges_.size(); ++i) {
    const Edge& e = owned_edge_vertices_[i];
    const double limit = kTornStretch * (rest_positions_[e.a] - rest_positions_[e.b]).norm();
    owned_edge_limit2_[i] = limit * limit;
  }
  const double off = 2.0 * (kSlackFloor * thickness_);
  ordered_torn_limit2_.resize(ordered_triangle_vertices_.size());
  ordered_tilt_.resize(ordered_triangle_vertices_.size());
  for (std::size_t k = 0; k < ordered_triangle_vertices_.size(); ++k) {
    const Triangle& tri = ordered_triangle_vertices_[k];
    const Vec3 &a = rest_positions_[tri[0]], &b = rest_positions_[tri[1]], &c = rest_positions_[tri[2]];
    const double twice_area = (b - a).cross(c - a).norm();
    const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    const double altitude = longest > 0.0 ? twice_area / longest : 0.0;
    const double limit = kTornStretch * longest;
    ordered_torn_limit2_[k] = limit * limit;
    ordered_tilt_[k] = off < altitude ? std::asin(off / altitude) : M_PI;
  }
}

void SelfCollision::beginStep(const std::vector<Vec3>& positions, const std::vector<Vec3>& velocities,
                              const std::vector<double>& inverse_masses, const Vec3& gravity, double dt,
                              double thickness, int substeps) {
  if (thickness != thickness_) {
    if (!(thickness > 0.0 && std::isfinite(thickness))) {
      throw std::invalid_argument("self-collision thickness must be a finite number > 0, got " +
                                  std::to_string(thickness));
    }
    thickness_ = thickness;
    buildRestFilter();
    updateTilts();
  }
  const std::size_t n = positions.size();
  // Each vertex's acceleration over the previous step predicts its path through this one (gravity alone at
  // the first step).
  if (last_velocity_.size() != n || !(dt == last_dt_)) {
    last_velocity_.resize(n);
    step_acceleration_.assign(n, Vec3::Zero());
    for (std::size_t v = 0; v < n; ++v) {
      last_velocity_[v] = velocities[v] - dt * (inverse_masses[v] > 0.0 ? gravity : Vec3::Zero());
    }
  }
  last_dt_ = dt;
  for (std::size_t v = 0; v < n; ++v) {
    // The acceleration of the last step, unless it was an impact (more than 3 g away from the free fall):
    // a vertex stopped by the floor does not keep decelerating.
    const Vec3 fall = inverse_masses[v] > 0.0 ? gravity : Vec3::Zero();
    const Vec3 acceleration = (velocities[v] - last_velocity_[v]) / dt;
    step_acceleration_[v] = (acceleration - fall).norm() <= 3.0 * gravity.norm() ? acceleration : fall;
  }
  last_velocity_ = velocities;
  fixed_.resize(n);
  for (std::size_t v = 0; v < n; ++v) fixed_[v] = inverse_masses[v] > 0.0 ? 0 : 1;
  updateWad(dt);
  pair_tests_ = 0;
  exhausted_ = false;
  step_start_ += last_step_;
  last_step_ = dt;
  // Every step builds: a horizon ends within its step (horizonLength() counts the step's substeps only).
  // Predicting two or four steps ahead instead, with the last build's candidates kept while every vertex
  // stays within the slack of its path, made more vertices leave their paths than it saved builds (a 30 x 30
  // cloth hanging from a corner: 12.7 and 14.5 against 9.4 ms a step; docs/results.md).
  horizon_end_ = step_start_ + horizonLength(velocities, dt / substeps, substeps, substeps);
  left_.clear();
  findCandidates(positions, velocities, step_start_, left_);
  findTangles(positions);
}

// A wad (kWadSteps): kWadSteps consecutive steps over the full bound start it, as many within its smaller
// bound end it, and so does a probe, a step with kWadProbeFraction of the bound every kWadProbeInterval
// seconds, that stays within that (a cloth spread out again from the heap can need more than the wad's
// bound).
void SelfCollision::updateWad(double dt) {
  steps_over_budget_ = exhausted_ ? steps_over_budget_ + 1 : 0;
  steps_within_budget_ = exhausted_ ? 0 : steps_within_budget_ + 1;
  if (!in_wad_) {
    in_wad_ = steps_over_budget_ >= kWadSteps;
    time_since_probe_ = 0.0;
  } else if ((probing_ && !exhausted_) || (!probing_ && steps_within_budget_ >= kWadSteps)) {
    in_wad_ = false;
  }
  probing_ = false;
  if (in_wad_) {
    time_since_probe_ += dt;
    if (time_since_probe_ >= kWadProbeInterval * (1.0 - 1e-9)) {
      probing_ = true;
      time_since_probe_ = 0.0;
    }
  }
}

// A probe that ran out of its bound has told what it was for (the wad still needs more); solving its
// candidates at every substep would cost the tick it is in several times a wad's step, so it keeps the wad's
// share of them, each list in proportion.
void SelfCollision::keepWadShare() {
  const double share = kWadBudgetFraction * static_cast<double>(kCandidatesPerVertex) *
                       static_cast<double>(rest_positions_.size());
  const double total = static_cast<double>(vertex_triangle_.size() + edge_edge_.size());
  if (!(total > share)) return;
  const auto vertex_triangle = static_cast<std::size_t>(share * vertex_triangle_.size() / total);
  vertex_triangle_.resize(vertex_triangle);
  edge_edge_.resize(std::min(edge_edge_.size(), static_cast<std::size_t>(share) - vertex_triangle));
}

// Untangling, after Baraff, Witkin and Kass 2003 ("Untangling cloth", SIGGRAPH): a cloth that got through
// itself (a grasp teleported by metres, a triangle torn past kTornStretch and back, a budget that ran out) is
// held in that state by contacts that keep each primitive on the side it is on: the two ends of an edge that
// pierces a triangle are each kept off it on their own sides, so the edge stays through it and the cloth stays
// stretched and knotted. Baraff et al. find the intersection regions and let their vertices pass back. Here,
// more cheaply, the piercing edges among the candidates are found once per step (the edges of each candidate
// vertex whose other end is on the other side of the triangle's plane, then a segment-triangle test); the ends
// of each and the corners of its triangle are flagged, and for that step the contacts between two primitives
// that both have a flagged vertex are skipped. The strain and bending constraints then pull the pierced
// patches apart; as the intersection line moves, the next edges are found and freed in turn. Contacts of the
// flagged vertices with the rest of the cloth still act, and a cloth without intersections is not affected.
// (Skipping only the contacts of each edge with its own triangle left a teleported cloth with 10-16
// intersecting pairs after 10 s; the flagged patches untangle it completely.)
void SelfCollision::findTangles(const std::vector<Vec3>& x) {
  if (piercing_edges_ > 0) std::fill(tangled_.begin(), tangled_.end(), 0);
  piercing_edges_ = 0;
  for (const Candidate& candidate : vertex_triangle_) {
    const int v = firstOf(candidate.key);
    const Triangle& tri = triangles_[secondOf(candidate.key)];
    const Vec3 &a = x[tri[0]], &b = x[tri[1]], &c = x[tri[2]];
    const Vec3 normal = (b - a).cross(c - a);
    const double side = normal.dot(x[v] - a);
    if (side == 0.0) continue;
    for (int k = neighbour_offsets_[v]; k < neighbour_offsets_[v + 1]; ++k) {
      const int u = neighbours_[k];
      // Only an edge whose other end is on the other side of the plane can pierce the triangle.
      if (!(side * normal.dot(x[u] - a) < 0.0) || u == tri[0] || u == tri[1] || u == tri[2]) continue;
      if (!lineThroughTriangle(x[v], x[u], a, b, c)) continue;
      ++piercing_edges_;  // found from each end that is a candidate of the triangle
      for (const int w : {v, u, tri[0], tri[1], tri[2]}) tangled_[w] = 1;
    }
  }
}

double SelfCollision::horizonLength(const std::vector<Vec3>& velocities, double h, int remaining,
                                    int substeps_per_step) const {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const Vec3& v : velocities) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  // Paths faster than kMaxPathSpeed are slowed to it (findCandidates()), so no two differ by more.
  const double spread = std::min((hi - lo).norm(), 2.0 * std::sqrt(3.0) * kMaxPathSpeed);
  if (!(spread * remaining * h > kHorizonReach * thickness_)) return remaining * h;
  const int substeps = static_cast<int>(kHorizonReach * thickness_ / (spread * h));
  const int shortest = (substeps_per_step + kMaxHorizonsPerStep - 1) / kMaxHorizonsPerStep;
  return std::clamp(std::max(substeps, shortest), 1, remaining) * h;
}

void SelfCollision::findLeftVertices(const std::vector<Vec3>& positions, double time) {
  left_.clear();
  for (std::size_t v = 0; v < positions.size(); ++v) {
    if ((positions[v] - predicted(static_cast<int>(v), time)).squaredNorm() > slack_[v] * slack_[v])
      left_.push_back(static_cast<int>(v));
  }
}

// The broad phase. Each vertex is predicted to move along x(tau) = x + v tau + a tau^2 / 2 (a: the step's
// acceleration) to the horizon's end, and every substep checks that it stays within the slack of that path
// (else it is predicted again from there, alone: a local re-find). A pair's distance at any time in the
// horizon is then at least its distance now, minus the largest predicted relative displacement of its
// vertices, minus two slacks: the pairs for which that bound is below the thickness are the candidates.
// Relative rather than absolute motion, so that a cloth falling or carried as a whole has no more
// candidates than one at rest. The pairs to test come from a traversal of the rest-built hierarchy, refitted
// over the boxes of the paths, that skips every flat connected node (refit(), selfPairs()).
void SelfCollision::findCandidates(const std::vector<Vec3>& positions, const std::vector<Vec3>& velocities,
                                   double start_time, const std::vector<int>& vertices) {
  ++builds_;
  const std::size_t n = positions.size();
  local_ = !vertices.empty();
  // A full build that found the whole cloth flat skipped the refit (wholeClothFlat()); the first re-find
  // after it does that refit now, before any path changes, so that it sees the hierarchy the build would have
  // left.
  if (local_ && hierarchy_stale_) {
    refit(true);
    hierarchy_stale_ = false;
  }
  if (!local_) {
    origin_time_ = start_time;
    origin_.resize(n);
    velocity_.resize(n);
    acceleration_.resize(n);
    end_positions_.resize(n);
    slack_.resize(n);
  }
  const double duration = horizon_end_ - start_time;
  const double offset = start_time - origin_time_;
  const double max_path = kMaxPathSpeed * duration;
  const double floor = kSlackFloor * thickness_;
  auto predict = [&](std::size_t v) {
    Vec3 velocity = velocities[v], acceleration = step_acceleration_[v];
    // A path longer than max_path is shortened to it: the vertex will leave it and be found again.
    const double length = velocity.norm() * duration + 0.5 * acceleration.norm() * duration * duration;
    if (length > max_path) {
      velocity *= max_path / length;
      acceleration *= max_path / length;
    }
    // Expressed from the common origin time (local re-finds start later).
    const Vec3 w = velocity - offset * acceleration;
    velocity_[v] = w;
    acceleration_[v] = acceleration;
    origin_[v] = positions[v] - offset * w - (0.5 * offset * offset) * acceleration;
    const Vec3 end = positions[v] + duration * velocity + (0.5 * duration * duration) * acceleration;
    end_positions_[v] = end;
    // A fixed slack (one that grew with the path, for fast vertices, widened the cones and the reach more
    // than it saved re-finds: measured on the fold and the crumple at 50 x 50).
    slack_[v] = floor;
  };
  if (local_) {
    for (int v : vertices) {
      is_left_[v] = 1;
      predict(static_cast<std::size_t>(v));
    }
    // The old candidates of the vertices that left are found again below with their new paths.
    auto involves = [this](const Candidate& candidate, bool edges) {
      const std::uint64_t key = candidate.key;
      if (edges) {
        const Edge &e = edges_[firstOf(key)], &f = edges_[secondOf(key)];
        return is_left_[e.a] || is_left_[e.b] || is_left_[f.a] || is_left_[f.b];
      }
      const Triangle& tri = triangles_[secondOf(key)];
      return is_left_[firstOf(key)] || is_left_[tri[0]] || is_left_[tri[1]] || is_left_[tri[2]];
    };
    vertex_triangle_.erase(std::remove_if(vertex_triangle_.begin(), vertex_triangle_.end(),
                                          [&](const Candidate& c) { return involves(c, false); }),
                           vertex_triangle_.end());
    edge_edge_.erase(std::remove_if(edge_edge_.begin(), edge_edge_.end(),
                                    [&](const Candidate& c) { return involves(c, true); }),
                     edge_edge_.end());
  } else {
    for (std::size_t v = 0; v < n; ++v) predict(v);
    vertex_triangle_.clear();
    edge_edge_.clear();
  }
  if (nodes_.empty()) return;
  test_time_ = start_time;
  if (local_) {
    refitLeft(vertices, start_time);
  } else {
    query_time_ = start_time;
    full_leaf_pairs_ = 0;
    // A cloth that was flat as a whole at the last build (a curtain, a cloth on a table) is tested as one
    // patch first: one pass over the triangles instead of the refit of every box and cone, which was nearly
    // all of its self-collision time (3.3 of 3.4 ms a step for the 100 x 100 curtain; docs/results.md).
    if (whole_cloth_was_flat_ && wholeClothFlat(positions)) {
      hierarchy_stale_ = true;
      return;
    }
    refit(true);
    hierarchy_stale_ = false;
    whole_cloth_was_flat_ = nodes_[0].connected && nodes_[0].angle <= kFlatConeAngle;
  }
  selfPairs(0);
  if (local_) {
    for (int v : vertices) is_left_[v] = 0;
    local_ = false;
  }
}

namespace {

// Normal cones (Provot 1997, "Collision and self-collision handling in cloth model dedicated to design
// garments"; Volino and Magnenat-Thalmann 1994): the smallest cone holding two cones, conservatively.
void mergeCones(const Vec3& axis_a, double angle_a, const Vec3& axis_b, double angle_b, Vec3* axis,
                double* angle) {
  if (angle_a >= M_PI || angle_b >= M_PI) {
    *axis = axis_a;
    *angle = M_PI;
    return;
  }
  const double between = std::acos(std::clamp(axis_a.dot(axis_b), -1.0, 1.0));
  if (between + angle_b <= angle_a) {
    *axis = axis_a;
    *angle = angle_a;
    return;
  }
  if (between + angle_a <= angle_b) {
    *axis = axis_b;
    *angle = angle_b;
    return;
  }
  const double merged = 0.5 * (between + angle_a + angle_b);
  if (merged >= M_PI || !(std::sin(between) > 1e-9)) {
    *axis = axis_a;
    *angle = M_PI;
    return;
  }
  // Turn axis_a towards axis_b by merged - angle_a (spherical interpolation).
  const double turn = merged - angle_a;
  *axis = (std::sin(between - turn) * axis_a + std::sin(turn) * axis_b) / std::sin(between);
  axis->normalize();
  *angle = merged;
}

}  // namespace

bool SelfCollision::triangleTorn(int k, const std::vector<Vec3>& now) const {
  const Triangle& tri = ordered_triangle_vertices_[k];
  const Vec3 &a = now[tri[0]], &b = now[tri[1]], &c = now[tri[2]];
  const double limit2 = ordered_torn_limit2_[k];
  return (b - a).squaredNorm() > limit2 || (c - b).squaredNorm() > limit2 || (a - c).squaredNorm() > limit2;
}

bool SelfCollision::triangleUnitNormals(int k, const std::vector<Vec3>& now, Vec3* at_now,
                                        Vec3* at_end) const {
  const Triangle& tri = ordered_triangle_vertices_[k];
  const Vec3 &a = now[tri[0]], &b = now[tri[1]], &c = now[tri[2]];
  const Vec3 normal_now = (b - a).cross(c - a);
  const Vec3 later = (end_positions_[tri[1]] - end_positions_[tri[0]])
                         .cross(end_positions_[tri[2]] - end_positions_[tri[0]]);
  const double now_norm = normal_now.norm(), later_norm = later.norm();
  if (!(now_norm > 0.0 && later_norm > 0.0)) return false;
  *at_now = normal_now / now_norm;
  *at_end = later / later_norm;
  return true;
}

// The whole cloth as one patch: the cone of every triangle's normal at the build's start (`now`) and at the
// horizon's end, as a leaf takes its own (refitNode()), with the largest slack tilt. Within kFlatConeAngle
// the connected cloth has no pair that can come within the thickness over the horizon (the argument of
// selfPairs()). The refitted hierarchy's root cone holds its leaves' cones and is never narrower than this
// one, so it may not find the cloth flat and may still pair some primitives, none of which can then come
// within the thickness: skipping them loses no contact. A torn or collapsed triangle makes the cloth not
// flat, as it makes its leaf's cone unbounded.
bool SelfCollision::wholeClothFlat(const std::vector<Vec3>& now) {
  if (!nodes_[0].connected) return false;
  const std::size_t count = ordered_triangle_vertices_.size();
  flat_normals_.resize(2 * count);
  Vec3 sum = Vec3::Zero();
  double tilt = 0.0;
  for (std::size_t k = 0; k < count; ++k) {
    const int t = static_cast<int>(k);
    if (triangleTorn(t, now) ||
        !triangleUnitNormals(t, now, &flat_normals_[2 * k], &flat_normals_[2 * k + 1]))
      return false;
    sum += flat_normals_[2 * k] + flat_normals_[2 * k + 1];
    tilt = std::max(tilt, ordered_tilt_[k]);
  }
  const double sum_norm = sum.norm();
  if (!(sum_norm > 0.0) || tilt >= kFlatConeAngle) return false;
  const Vec3 axis = sum / sum_norm;
  const double least_cosine = std::cos(kFlatConeAngle - tilt);
  for (const Vec3& normal : flat_normals_) {
    if (!(normal.dot(axis) >= least_cosine)) return false;
  }
  return true;
}

// Bottom-up: a leaf's box holds its triangles' vertex boxes, and its cone the normals of its triangles both
// now and at the horizon's end (the path between is close to straight over two steps), each widened by the
// tilt the slack allows.
void SelfCollision::refit(bool every_cone) {
  // Every vertex's motion box at the query time (query_time_): one pass over the vertices.
  vertex_motion_.resize(rest_positions_.size());
  query_positions_.resize(rest_positions_.size());
  // Room for every leaf's boxes, reserved at the first refit (so that a disabled self-collision holds none)
  // and not touched until used: stepping does not allocate, and the memory in use grows with the leaves
  // visited.
  if (leaf_boxes_.size() != nodes_.size()) {
    leaf_boxes_.assign(nodes_.size(), LeafBoxes{});
    triangle_motion_.reserve(ordered_triangle_vertices_.size());
    edge_motion_.reserve(owned_edge_vertices_.size());
  }
  triangle_motion_.clear();
  edge_motion_.clear();
  ++refits_;
  for (std::size_t v = 0; v < rest_positions_.size(); ++v) updateVertexMotion(static_cast<int>(v));
  if (every_cone) {
    for (int index : dirty_nodes_) nodes_[index].dirty = false;
    dirty_nodes_.clear();
  }
  for (int index = static_cast<int>(nodes_.size()) - 1; index >= 0; --index)
    refitNode(index, query_positions_, every_cone || nodes_[index].dirty);
}

// A local re-find refits what its vertices' new paths change. In a cloth that is flat or gently curved almost
// everywhere (the latest full build visited fewer leaf pairs than the hierarchy has leaves) it keeps the
// query time of that build, so that only the left vertices get new motion boxes (their new paths, which start
// later, extended back to the query time: a box that holds more, never less) and only their leaves and those
// leaves' ancestors are refitted; their cones are taken from the positions at the re-find's start (`now`) and
// at the horizon's end, as a full build takes them at its own start, and the pairs' exact tests at `now`
// (test_time_). Before, every re-find moved the query time to its start and refitted every vertex and node:
// 0.9 ms at 100 x 100, nearly all of a re-find in a cloth without contacts, which a slack of a tenth of the
// thickness makes re-find at most substeps (the 100 x 100 curtain: 1.32-1.38x its step without self-collision
// instead of 1.17x). In a cloth curved or folded as a whole (a cloth swinging from a corner: 5-6 leaf pairs
// per leaf) the traversal costs more than that refit, and the boxes kept at the query time are looser by the
// motion since (8-12 % slower there), so the re-find moves the query time and refits every vertex and node
// as before, the cones only of the nodes that hold left vertices.
void SelfCollision::refitLeft(const std::vector<int>& vertices, double now) {
  for (int index : dirty_nodes_) nodes_[index].dirty = false;
  dirty_nodes_.clear();
  for (int v : vertices) {
    for (int k = vertex_leaf_offsets_[v]; k < vertex_leaf_offsets_[v + 1]; ++k) {
      for (int index = vertex_leaves_[k]; index >= 0 && !nodes_[index].dirty; index = parents_[index]) {
        nodes_[index].dirty = true;
        dirty_nodes_.push_back(index);
      }
    }
  }
  if (static_cast<std::size_t>(full_leaf_pairs_) * 2 > nodes_.size()) {
    query_time_ = now;
    refit(false);
    return;
  }
  for (int v : vertices) updateVertexMotion(v);
  // Children come after their parents in preorder, so descending indices refit bottom-up.
  std::sort(dirty_nodes_.begin(), dirty_nodes_.end(), std::greater<int>());
  for (int index : dirty_nodes_) {
    if (nodes_[index].left >= 0) continue;
    for (int k = leaf_vertex_offsets_[index]; k < leaf_vertex_offsets_[index + 1]; ++k) {
      const int v = leaf_vertices_[k];
      cone_positions_[v] = predicted(v, now);
    }
  }
  for (int index : dirty_nodes_) {
    refitNode(index, cone_positions_, true);
    // Boxes a leaf pair already computed at this refit are computed again in place (their counts are fixed).
    if (nodes_[index].left < 0 && leaf_boxes_[index].refit == refits_) computeLeafBoxes(index);
  }
}

void SelfCollision::updateVertexMotion(int v) {
  const double horizon = horizon_end_ - query_time_, from = query_time_ - origin_time_;
  const Vec3 start = predicted(v, query_time_);
  query_positions_[v] = start;
  const Vec3 margin = Vec3::Constant(slack_[v] + 0.5 * thickness_);
  const Vec3 linear = (velocity_[v] + from * acceleration_[v]) * horizon;
  const Vec3 quadratic = (0.5 * horizon * horizon) * acceleration_[v];
  vertex_motion_[v] = MotionBox::of(start - margin, start + margin, linear, quadratic);
}

// One node from its children (inner) or its vertices' boxes (leaf), and with `cone` its normal cone from
// `now` (positions at the build's start) and end_positions_: a local re-find keeps the cones of the nodes
// that hold no vertex that left its path.
void SelfCollision::refitNode(int index, const std::vector<Vec3>& now, bool cone) {
  Node& node = nodes_[index];
  if (node.left >= 0) {
    const Node &a = nodes_[node.left], &b = nodes_[node.right];
    node.motion = a.motion;
    node.motion.add(b.motion);
    if (cone) mergeCones(a.axis, a.angle, b.axis, b.angle, &node.axis, &node.angle);
    return;
  }
  node.motion = MotionBox::empty();
  // The leaf's box holds its owned vertices and the triangles and edges that are not torn: a triangle
  // stretched to kTornStretch times its rest size (grasps that jump apart) would make every box that holds it
  // huge. Its owned vertices and edges belong to its triangles, so only a torn triangle leaves some to add.
  bool torn[kLeafTriangles];
  bool any_torn = false;
  for (int k = node.triangle_begin; k < node.triangle_end; ++k) {
    const bool is_torn = triangleTorn(k, now);
    torn[k - node.triangle_begin] = is_torn;
    torn_[ordered_triangles_[k]] = is_torn;
    any_torn = any_torn || is_torn;
  }
  const auto leaf_begin = leaf_vertices_.begin() + leaf_vertex_offsets_[index];
  const auto leaf_end = leaf_vertices_.begin() + leaf_vertex_offsets_[index + 1];
  if (!any_torn) {
    for (auto v = leaf_begin; v != leaf_end; ++v) node.motion.add(vertex_motion_[*v]);
  }
  if (any_torn) {
    for (int k = node.triangle_begin; k < node.triangle_end; ++k) {
      if (torn[k - node.triangle_begin]) continue;
      for (VertexIndex v : ordered_triangle_vertices_[k]) node.motion.add(vertex_motion_[v]);
    }
  }
  for (int i = node.edge_begin; i < node.edge_end; ++i) {
    const Edge& edge = owned_edge_vertices_[i];
    // Each edge is owned by one leaf, so every refit sets every edge's flag (read by emitEdgeEdge()).
    const bool is_torn = (now[edge.a] - now[edge.b]).squaredNorm() > owned_edge_limit2_[i];
    edge_torn_[owned_edges_[i]] = is_torn;
    if (any_torn && !is_torn) {
      node.motion.add(vertex_motion_[edge.a]);
      node.motion.add(vertex_motion_[edge.b]);
    }
  }
  if (any_torn) {
    for (int i = node.vertex_begin; i < node.vertex_end; ++i)
      node.motion.add(vertex_motion_[owned_vertices_[i]]);
  }
  if (!cone) return;
  Vec3 normals[2 * kLeafTriangles];
  double tilt = 0.0;
  int count = 0;
  Vec3 sum = Vec3::Zero();
  bool degenerate = false;
  for (int k = node.triangle_begin; k < node.triangle_end; ++k) {
    if (torn[k - node.triangle_begin]) {
      degenerate = true;  // a torn patch is not flat
      continue;
    }
    tilt = std::max(tilt, ordered_tilt_[k]);
    if (!triangleUnitNormals(k, now, &normals[count], &normals[count + 1])) {
      degenerate = true;
      continue;
    }
    count += 2;
    sum += normals[count - 2] + normals[count - 1];
  }
  const double sum_norm = sum.norm();
  if (degenerate || !(sum_norm > 0.0) || tilt >= M_PI) {
    node.angle = M_PI;
    return;
  }
  node.axis = sum / sum_norm;
  double cosine = 1.0;
  for (int k = 0; k < count; ++k) cosine = std::min(cosine, normals[k].dot(node.axis));
  node.angle = std::min(M_PI, std::acos(std::clamp(cosine, -1.0, 1.0)) + tilt);
}

// Self-collision culling by normal cones: a connected patch whose normals all lie within kFlatConeAngle of one
// axis is a height field over the plane across that axis, and two of its points within the thickness of each
// other are then joined on the surface by a path no longer than thickness / cos(angle) (1.31 thicknesses at
// 40 degrees), which is within the rest filter's 1.5 thicknesses while the cloth is stretched no more than
// that ratio allows: it has no pair to collide. So a flat or gently curved cloth costs the refit alone.
// (60 degrees, past that bound, was tried: faster, but a grasp teleported by 2 or 10 m then left 9 and 3
// intersecting pairs that the untangling did not undo.)
void SelfCollision::selfPairs(int index) {
  if (exhausted_) return;
  const Node& node = nodes_[index];
  if (local_ && !node.dirty) return;
  if (node.connected && node.angle <= kFlatConeAngle) return;
  if (node.left < 0) {
    leafPairs(index, index);
    return;
  }
  selfPairs(node.left);
  selfPairs(node.right);
  nodePairs(node.left, node.right);
}

void SelfCollision::nodePairs(int a, int b) {
  if (exhausted_) return;
  const Node &x = nodes_[a], &y = nodes_[b];
  if (local_ && !x.dirty && !y.dirty) return;
  if (x.motion.apart(y.motion)) return;
  const bool x_leaf = x.left < 0, y_leaf = y.left < 0;
  if (x_leaf && y_leaf) {
    if (!flatTogether(a, b)) leafPairs(a, b);
  } else if (y_leaf || (!x_leaf && x.triangle_end - x.triangle_begin >= y.triangle_end - y.triangle_begin)) {
    nodePairs(x.left, b);
    nodePairs(x.right, b);
  } else {
    nodePairs(a, y.left);
    nodePairs(a, y.right);
  }
}

// Two leaves that share a vertex form one connected patch; when the cone holding both their normal cones is
// within the flat bound, that patch has no self-contacts either (selfPairs()). Without this, every pair of
// neighbouring leaves across each split of the hierarchy is enumerated in a cloth that is curved as a whole
// (a cloth swinging from a corner: 44,000 leaf pairs at 100 x 100, 25 primitive pairs each).
bool SelfCollision::flatTogether(int a, int b) const {
  const Node &x = nodes_[a], &y = nodes_[b];
  if (!x.connected || !y.connected || !conesWithin(x.axis, x.angle, y.axis, y.angle)) return false;
  const auto x_begin = adjacent_leaves_.begin() + adjacent_leaf_offsets_[a];
  const auto x_end = adjacent_leaves_.begin() + adjacent_leaf_offsets_[a + 1];
  if (std::binary_search(x_begin, x_end, b)) return true;
  // Two leaves apart: a leaf adjacent to both joins them into one connected patch; flat if its cone fits too.
  Vec3 axis;
  double angle;
  mergeCones(x.axis, x.angle, y.axis, y.angle, &axis, &angle);
  auto y_it = adjacent_leaves_.begin() + adjacent_leaf_offsets_[b];
  const auto y_end = adjacent_leaves_.begin() + adjacent_leaf_offsets_[b + 1];
  for (auto it = x_begin; it != x_end && y_it != y_end;) {
    if (*it < *y_it) {
      ++it;
    } else if (*y_it < *it) {
      ++y_it;
    } else {
      const Node& bridge = nodes_[*it];
      if (bridge.connected && conesWithin(axis, angle, bridge.axis, bridge.angle)) return true;
      ++it;
      ++y_it;
    }
  }
  return false;
}

// True when the cone holding both cones is within the flat bound: its half-angle is
// max(a, b, (between + a + b) / 2) (mergeCones()).
bool SelfCollision::conesWithin(const Vec3& axis_a, double angle_a, const Vec3& axis_b, double angle_b) const {
  if (angle_a > kFlatConeAngle || angle_b > kFlatConeAngle) return false;
  const double spare = 2.0 * kFlatConeAngle - angle_a - angle_b;
  return spare >= M_PI || axis_a.dot(axis_b) >= std::cos(spare);
}

void SelfCollision::leafBoxes(int leaf) {
  LeafBoxes& cached = leaf_boxes_[leaf];
  if (cached.refit == refits_) return;
  cached.refit = refits_;
  cached.triangles = static_cast<int>(triangle_motion_.size());
  cached.edges = static_cast<int>(edge_motion_.size());
  const Node& node = nodes_[leaf];
  // Within the capacity reserved at the first refit: each leaf appends once per refit.
  triangle_motion_.resize(triangle_motion_.size() +
                          static_cast<std::size_t>(node.triangle_end - node.triangle_begin));
  edge_motion_.resize(edge_motion_.size() + static_cast<std::size_t>(node.edge_end - node.edge_begin));
  computeLeafBoxes(leaf);
}

void SelfCollision::computeLeafBoxes(int leaf) {
  const Node& node = nodes_[leaf];
  MotionBox* triangle_box = triangle_motion_.data() + leaf_boxes_[leaf].triangles;
  for (int k = node.triangle_begin; k < node.triangle_end; ++k) {
    const Triangle& tri = ordered_triangle_vertices_[k];
    MotionBox box = vertex_motion_[tri[0]];
    box.add(vertex_motion_[tri[1]]);
    box.add(vertex_motion_[tri[2]]);
    *triangle_box++ = box;
  }
  MotionBox* edge_box = edge_motion_.data() + leaf_boxes_[leaf].edges;
  for (int i = node.edge_begin; i < node.edge_end; ++i) {
    const Edge& edge = owned_edge_vertices_[i];
    MotionBox box = vertex_motion_[edge.a];
    box.add(vertex_motion_[edge.b]);
    *edge_box++ = box;
  }
}

// Every vertex owned by one leaf against every triangle of the other (both ways), and every edge owned by one
// against every edge owned by the other; within one leaf, its own vertices against its triangles and its edge
// pairs once.
void SelfCollision::leafPairs(int a, int b) {
  if (!local_) ++full_leaf_pairs_;
  const Node &x = nodes_[a], &y = nodes_[b];
  // The primitives' motion boxes, once per leaf and refit rather than once per primitive pair (both leaves
  // first: appending may move the arrays).
  leafBoxes(a);
  leafBoxes(b);
  const MotionBox* x_triangles = triangle_motion_.data() + leaf_boxes_[a].triangles;
  const MotionBox* x_edges = edge_motion_.data() + leaf_boxes_[a].edges;
  const MotionBox* y_triangle_boxes = triangle_motion_.data() + leaf_boxes_[b].triangles;
  const MotionBox* y_edge_boxes = edge_motion_.data() + leaf_boxes_[b].edges;
  // Two different leaves: only the primitives of each that can reach the other leaf's box take part. A
  // primitive apart from the whole leaf is apart from each of its primitives (apart() is monotone in the
  // boxes, and a leaf's box holds every primitive of it that is not torn), so the candidates and their order
  // are those of the full double loop. It saves about 7 % of the builds of a cloth curved as a whole
  // (docs/results.md): the boxes of neighbouring leaves overlap over most of their primitives.
  auto reaching = [a, b](const MotionBox* primitive_boxes, int count, const MotionBox& other_leaf,
                         int* kept) {
    int kept_count = 0;
    for (int k = 0; k < count; ++k) {
      if (a == b || !primitive_boxes[k].apart(other_leaf)) kept[kept_count++] = k;
    }
    return kept_count;
  };
  auto reaching_vertices = [this, a, b](const Node& owner, const MotionBox& other_leaf, int* kept) {
    int kept_count = 0;
    for (int i = owner.vertex_begin; i < owner.vertex_end; ++i) {
      if (a == b || !vertex_motion_[owned_vertices_[i]].apart(other_leaf)) kept[kept_count++] = i;
    }
    return kept_count;
  };
  // A local re-find keeps only the pairs with a vertex that left its path (emitVertexTriangle() and
  // emitEdgeEdge() pass over the others), so there a primitive without such a vertex is paired only with the
  // other leaf's primitives that have one, in the same order: the same candidates for a fraction of the calls
  // (a dirty leaf holds a few left vertices among its dozen).
  int kept_vertices[3 * kLeafTriangles], kept_triangles[kLeafTriangles], moved_triangles[kLeafTriangles];
  auto vertices_against = [&](const Node& owner, const Node& other, const MotionBox* other_triangles) {
    const int vertex_count = reaching_vertices(owner, other.motion, kept_vertices);
    if (vertex_count == 0) return;
    const int triangle_count =
        reaching(other_triangles, other.triangle_end - other.triangle_begin, owner.motion, kept_triangles);
    int moved_count = 0;
    if (local_) {
      for (int q = 0; q < triangle_count; ++q) {
        const Triangle& tri = ordered_triangle_vertices_[other.triangle_begin + kept_triangles[q]];
        if (is_left_[tri[0]] || is_left_[tri[1]] || is_left_[tri[2]]) moved_triangles[moved_count++] = q;
      }
    }
    for (int p = 0; p < vertex_count; ++p) {
      const int v = owned_vertices_[kept_vertices[p]];
      const bool all = !local_ || is_left_[v];
      for (int r = 0; r < (all ? triangle_count : moved_count); ++r) {
        const int k = kept_triangles[all ? r : moved_triangles[r]];
        emitVertexTriangle(v, ordered_triangles_[other.triangle_begin + k], other_triangles[k]);
      }
    }
  };
  vertices_against(x, y, y_triangle_boxes);
  if (a != b) vertices_against(y, x, x_triangles);
  int kept_x_edges[3 * kLeafTriangles], kept_y_edges[3 * kLeafTriangles], moved_y_edges[3 * kLeafTriangles];
  const int x_edge_count = reaching(x_edges, x.edge_end - x.edge_begin, y.motion, kept_x_edges);
  const int y_edge_count = reaching(y_edge_boxes, y.edge_end - y.edge_begin, x.motion, kept_y_edges);
  auto moved_edge = [this](const Node& owner, int i) {
    const Edge& edge = owned_edge_vertices_[owner.edge_begin + i];
    return is_left_[edge.a] || is_left_[edge.b];
  };
  int moved_y_count = 0;
  if (local_) {
    for (int q = 0; q < y_edge_count; ++q) {
      if (moved_edge(y, kept_y_edges[q])) moved_y_edges[moved_y_count++] = q;
    }
  }
  for (int p = 0; p < x_edge_count; ++p) {
    const int i = kept_x_edges[p];
    const bool all = !local_ || moved_edge(x, i);
    // Within one leaf each pair once (kept lists are then the whole ranges, in order).
    const int first = a == b ? p + 1 : 0;
    int r = all ? first
                : static_cast<int>(std::lower_bound(moved_y_edges, moved_y_edges + moved_y_count, first) -
                                   moved_y_edges);
    for (; r < (all ? y_edge_count : moved_y_count); ++r) {
      const int q = all ? r : moved_y_edges[r];
      const int j = kept_y_edges[q];
      const int e = owned_edges_[x.edge_begin + i], f = owned_edges_[y.edge_begin + j];
      const MotionBox &e_box = x_edges[i], &f_box = y_edge_boxes[j];
      if (e < f) {
        emitEdgeEdge(e, f, e_box, f_box);
      } else {
        emitEdgeEdge(f, e, f_box, e_box);
      }
    }
  }
}

void SelfCollision::emitVertexTriangle(int v, int t, const MotionBox& triangle_motion) {
  const Triangle& tri = triangles_[t];
  if (local_ && !(is_left_[v] || is_left_[tri[0]] || is_left_[tri[1]] || is_left_[tri[2]])) return;
  if (tri[0] == v || tri[1] == v || tri[2] == v || torn_[t]) return;
  if (fixed_[v] && fixed_[tri[0]] && fixed_[tri[1]] && fixed_[tri[2]]) return;  // nothing could move
  if (vertex_motion_[v].apart(triangle_motion)) return;
  if (std::binary_search(near_triangles_.begin() + near_triangle_offsets_[v],
                         near_triangles_.begin() + near_triangle_offsets_[v + 1], t) ||
      !spendPairTest()) {
    return;
  }
  // The pair's distance now (on the paths, at their common time) against the thickness plus the largest
  // predicted relative displacement within the horizon and two slacks.
  const double slacks = slack_[v] + std::max({slack_[tri[0]], slack_[tri[1]], slack_[tri[2]]});
  const double reach =
      thickness_ + slacks +
      std::max({relativeReach(v, tri[0]), relativeReach(v, tri[1]), relativeReach(v, tri[2])});
  const double distance = pointTriangleDistance(testPosition(v), testPosition(tri[0]), testPosition(tri[1]),
                                                testPosition(tri[2]));
  if (distance < reach) {
    const VertexIndex vertex = v;
    vertex_triangle_.push_back({pairKey(v, t), wakeTime(distance, slacks, &vertex, 1, tri.data(), 3)});
  }
}

void SelfCollision::emitEdgeEdge(int e, int f, const MotionBox& first, const MotionBox& second) {
  const Edge &a = edges_[e], &b = edges_[f];
  if (local_ && !(is_left_[a.a] || is_left_[a.b] || is_left_[b.a] || is_left_[b.b])) return;
  if (a.a == b.a || a.a == b.b || a.b == b.a || a.b == b.b) return;
  if (fixed_[a.a] && fixed_[a.b] && fixed_[b.a] && fixed_[b.b]) return;
  if (edge_torn_[e] || edge_torn_[f] || first.apart(second)) return;
  if (std::binary_search(near_edges_.begin() + near_edge_offsets_[e], near_edges_.begin() + near_edge_offsets_[e + 1],
                         f) ||
      !spendPairTest()) {
    return;
  }
  const double slacks = std::max(slack_[a.a], slack_[a.b]) + std::max(slack_[b.a], slack_[b.b]);
  const double reach = thickness_ + slacks +
                       std::max({relativeReach(a.a, b.a), relativeReach(a.a, b.b), relativeReach(a.b, b.a),
                                 relativeReach(a.b, b.b)});
  double s, u;
  const double distance_squared = closestPointsOfSegments(testPosition(a.a), testPosition(a.b),
                                                          testPosition(b.a), testPosition(b.b), &s, &u);
  if (distance_squared < reach * reach) {
    const VertexIndex first[2] = {a.a, a.b}, second[2] = {b.a, b.b};
    edge_edge_.push_back({pairKey(e, f), wakeTime(std::sqrt(distance_squared), slacks, first, 2, second, 2)});
  }
}

int SelfCollision::solve(std::vector<Vec3>* positions, const std::vector<Vec3>& previous,
                         const std::vector<double>& inverse_masses, double friction, double h, int substep,
                         int substeps) {
  std::vector<Vec3>& x = *positions;
  if (probing_ && exhausted_) keepWadShare();
  const double substep_start = step_start_ + substep * h;
  // The horizon of the last build ends at this substep's start (a short one: horizonLength()).
  const bool expired = substep_start + 0.5 * h >= horizon_end_;
  if (!exhausted_) findLeftVertices(x, substep_start + h);
  if (!exhausted_ && (expired || !left_.empty())) {
    // The vertices that left their paths are predicted again from the substep's start along this substep's
    // velocity and the step's acceleration, to the horizon's end; their pairs are found again.
    scratch_velocity_.resize(x.size());
    for (int v : left_) scratch_velocity_[v] = (x[v] - previous[v]) / h;
    if (expired || left_.size() * 4 > x.size()) {
      // A new horizon, or most of the cloth left: a full build (cheaper than the bookkeeping).
      for (std::size_t v = 0; v < x.size(); ++v) scratch_velocity_[v] = (x[v] - previous[v]) / h;
      left_.clear();
      if (expired) {
        horizon_end_ = substep_start + horizonLength(scratch_velocity_, h, substeps - substep, substeps);
      }
    }
    findCandidates(previous, scratch_velocity_, substep_start, left_);
  }
  int contacts = 0;
  // Candidates that cannot be within the thickness by the substep's end are passed over; once the budget has
  // run out, vertices are no longer held to their paths, so every candidate is solved.
  const double awake_by =
      exhausted_ ? std::numeric_limits<double>::infinity() : substep_start + h * (1.0 + 1e-9);
  for (const Candidate& candidate : vertex_triangle_) {
    if (candidate.wake > awake_by) continue;
    const std::uint64_t key = candidate.key;
    const int v = firstOf(key);
    const Triangle& tri = triangles_[secondOf(key)];
    const double w[4] = {inverse_masses[v], inverse_masses[tri[0]], inverse_masses[tri[1]],
                         inverse_masses[tri[2]]};
    if (w[0] + w[1] + w[2] + w[3] == 0.0) continue;
    const VertexIndex vertex = v;
    if (piercing_edges_ > 0 && holdsTangle(&vertex, 1, tri.data(), 3)) continue;
    Vec3* const xs[4] = {&x[v], &x[tri[0]], &x[tri[1]], &x[tri[2]]};
    const Vec3* const ps[4] = {&previous[v], &previous[tri[0]], &previous[tri[1]], &previous[tri[2]]};
    contacts += solveVertexTriangleContact(xs, ps, w, thickness_, friction) ? 1 : 0;
  }
  for (const Candidate& candidate : edge_edge_) {
    if (candidate.wake > awake_by) continue;
    const std::uint64_t key = candidate.key;
    const Edge& e = edges_[firstOf(key)];
    const Edge& f = edges_[secondOf(key)];
    const double w[4] = {inverse_masses[e.a], inverse_masses[e.b], inverse_masses[f.a], inverse_masses[f.b]};
    if (w[0] + w[1] + w[2] + w[3] == 0.0) continue;
    const VertexIndex first[2] = {e.a, e.b}, second[2] = {f.a, f.b};
    if (piercing_edges_ > 0 && holdsTangle(first, 2, second, 2)) continue;
    Vec3* const xs[4] = {&x[e.a], &x[e.b], &x[f.a], &x[f.b]};
    const Vec3* const ps[4] = {&previous[e.a], &previous[e.b], &previous[f.a], &previous[f.b]};
    contacts += solveEdgeEdgeContact(xs, ps, w, thickness_, friction) ? 1 : 0;
  }
  return contacts;
}

}  // namespace sbd_cloth
