// Eight vertex-disjoint SBD triangles solved at once: the solver's hot loop. Private to src/core: the GCC
// vector types must not reach the public headers (their calling convention differs with and without AVX).
//
// Solving one triangle's three Green-strain constraints is a chain of dependent operations (each constraint
// reads the corrections of the previous, each has a square root or a division), and neighbouring triangles
// share vertices, so a one-triangle-at-a-time sweep waits on latency rather than computing. Triangles that
// share no vertex (same colour of a greedy colouring) are independent: eight of them in the lanes of two
// four-double GCC/Clang vectors run as two AVX chains (or four SSE2 chains) side by side. Per lane these are
// the constraints and updates of solveStrainTriangle() with normalized = false (strain_triangle.h), with the
// gradients' norms factored as below, which the tests compare it against (to 1e-12: the factoring rounds
// differently).
//
// Written out so that nothing is recomputed: a stretch constraint's gradients are multiples of one vector f_i
// (grad_1 = 2 q0 f_i, grad_2 = 2 q1 f_i, grad_0 = -(grad_1 + grad_2), with (q0, q1) the column i of Q^-1), so
// sum_k w_k |grad_k|^2 = 4 |f_i|^2 (w0 (q0 + q1)^2 + w1 q0^2 + w2 q1^2).
#pragma once

#include <sbd_cloth/core/strain_triangle.h>

#include <cmath>
#include <cstddef>

#include "simd.h"

// GCC warns (-Wpsabi) that a four-double vector is passed differently with and without AVX; every function of
// this header that takes or returns one is always inlined, so no call crosses that boundary. GCC reports it
// at the end of the translation unit, so the suppression stays on for the rest of the file that includes this
// header (stages.cpp and the kernel's test only: the header is private to src/core, and the package builds
// without -Wno-psabi).
#if SBD_CLOTH_SIMD && defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

namespace sbd_cloth {
namespace kernel {

constexpr int kLanes = 8;

#if SBD_CLOTH_SIMD
/// Four doubles in one GCC/Clang vector: SSE2 (two registers) on any x86-64, one AVX register on x86-64-v3.
using Quad = double __attribute__((vector_size(4 * sizeof(double)), aligned(4 * sizeof(double))));
/// A comparison of Quads: all bits set in the lanes where it holds.
using QuadBits = decltype(Quad{} < Quad{});

/// Eight lanes as two Quads, each operation written out for both halves in turn: two independent dependency
/// chains side by side. One triangle's strain constraints (or one spring) are a chain of square roots and
/// divisions, so one Quad of them waits on latency; the second half fills the wait (the 100 x 100 step's
/// strain kernel 29 % and spring kernel 11 % faster than with one Quad, docs/results.md "Speed"). Not a
/// single eight-double vector: GCC 12 compiles its comparisons lane by lane (scalar compares and mask
/// moves, 1.5x slower). Not a loop over the halves either, nor three or four Quads: each was slower on this
/// machine.
struct Lanes {
  Quad half[2];
  SBD_CLOTH_ALWAYS_INLINE double operator[](int lane) const { return half[lane >> 2][lane & 3]; }
  /// Clang binds no reference to a vector's element, so lanes are written through this.
  SBD_CLOTH_ALWAYS_INLINE void set(int lane, double value) { half[lane >> 2][lane & 3] = value; }
};
struct Mask {
  QuadBits half[2];
};
static_assert(kLanes == 8, "Lanes are two Quads");
#define SBD_CLOTH_LANE_OPERATOR(op, Result, A, a_at, B, b_at)                 \
  SBD_CLOTH_ALWAYS_INLINE inline Result operator op(const A& a, const B& b) { \
    constexpr int q0 = 0, q1 = 1;                                             \
    return {{a_at(q0) op b_at(q0), a_at(q1) op b_at(q1)}};                    \
  }
#define SBD_CLOTH_QUAD(i) .half[i]
#define SBD_CLOTH_SCALAR(i)
SBD_CLOTH_LANE_OPERATOR(+, Lanes, Lanes, a SBD_CLOTH_QUAD, Lanes, b SBD_CLOTH_QUAD)
SBD_CLOTH_LANE_OPERATOR(-, Lanes, Lanes, a SBD_CLOTH_QUAD, Lanes, b SBD_CLOTH_QUAD)
SBD_CLOTH_LANE_OPERATOR(*, Lanes, Lanes, a SBD_CLOTH_QUAD, Lanes, b SBD_CLOTH_QUAD)
SBD_CLOTH_LANE_OPERATOR(/, Lanes, Lanes, a SBD_CLOTH_QUAD, Lanes, b SBD_CLOTH_QUAD)
SBD_CLOTH_LANE_OPERATOR(*, Lanes, double, a SBD_CLOTH_SCALAR, Lanes, b SBD_CLOTH_QUAD)
SBD_CLOTH_LANE_OPERATOR(<, Mask, Lanes, a SBD_CLOTH_QUAD, Lanes, b SBD_CLOTH_QUAD)
SBD_CLOTH_LANE_OPERATOR(>, Mask, Lanes, a SBD_CLOTH_QUAD, Lanes, b SBD_CLOTH_QUAD)
SBD_CLOTH_LANE_OPERATOR(>, Mask, Lanes, a SBD_CLOTH_QUAD, double, b SBD_CLOTH_SCALAR)
SBD_CLOTH_LANE_OPERATOR(&, Mask, Mask, a SBD_CLOTH_QUAD, Mask, b SBD_CLOTH_QUAD)
SBD_CLOTH_LANE_OPERATOR(|, Mask, Mask, a SBD_CLOTH_QUAD, Mask, b SBD_CLOTH_QUAD)
#undef SBD_CLOTH_LANE_OPERATOR
#undef SBD_CLOTH_QUAD
#undef SBD_CLOTH_SCALAR
SBD_CLOTH_ALWAYS_INLINE inline Lanes operator-(const Lanes& a) { return {{-a.half[0], -a.half[1]}}; }
SBD_CLOTH_ALWAYS_INLINE inline Lanes& operator+=(Lanes& a, const Lanes& b) { return a = a + b; }
/// Lane-wise a where mask, else b.
SBD_CLOTH_ALWAYS_INLINE inline Lanes select(const Mask& mask, const Lanes& a, const Lanes& b) {
  return {{mask.half[0] ? a.half[0] : b.half[0], mask.half[1] ? a.half[1] : b.half[1]}};
}
/// Every lane s.
SBD_CLOTH_ALWAYS_INLINE inline Lanes broadcast(double s) {
  const Quad quad = {s, s, s, s};
  return {{quad, quad}};
}
/// std::sqrt lane by lane (one SQRTPD per half with -fno-math-errno).
SBD_CLOTH_ALWAYS_INLINE inline Lanes sqrt(const Lanes& a) {
  Lanes r = a;
  for (Quad& quad : r.half)
    for (int lane = 0; lane < 4; ++lane) quad[lane] = std::sqrt(quad[lane]);
  return r;
}
#else
// Portable build (CMake option SBD_CLOTH_SIMD=OFF): the same eight lanes as plain arrays with the same
// element-wise arithmetic in the same order, for compilers without GCC vector extensions.
struct Lanes {
  double lane[kLanes];
  double operator[](int i) const { return lane[i]; }
  void set(int i, double value) { lane[i] = value; }
};
struct Mask {
  bool lane[kLanes];
};
template <typename F>
inline Lanes map(const Lanes& a, const Lanes& b, F f) {
  Lanes r;
  for (int i = 0; i < kLanes; ++i) r.lane[i] = f(a.lane[i], b.lane[i]);
  return r;
}
inline Lanes broadcast(double s) {
  Lanes r;
  for (double& lane : r.lane) lane = s;
  return r;
}
inline Lanes operator+(const Lanes& a, const Lanes& b) {
  return map(a, b, [](double x, double y) { return x + y; });
}
inline Lanes operator-(const Lanes& a, const Lanes& b) {
  return map(a, b, [](double x, double y) { return x - y; });
}
inline Lanes operator*(const Lanes& a, const Lanes& b) {
  return map(a, b, [](double x, double y) { return x * y; });
}
inline Lanes operator/(const Lanes& a, const Lanes& b) {
  return map(a, b, [](double x, double y) { return x / y; });
}
inline Lanes operator*(double s, const Lanes& a) { return broadcast(s) * a; }
inline Lanes operator-(const Lanes& a) { return broadcast(0.0) - a; }
inline Lanes& operator+=(Lanes& a, const Lanes& b) { return a = a + b; }
inline Mask compare(const Lanes& a, const Lanes& b, bool (*f)(double, double)) {
  Mask m;
  for (int i = 0; i < kLanes; ++i) m.lane[i] = f(a.lane[i], b.lane[i]);
  return m;
}
inline Mask operator>(const Lanes& a, const Lanes& b) {
  return compare(a, b, [](double x, double y) { return x > y; });
}
inline Mask operator<(const Lanes& a, const Lanes& b) {
  return compare(a, b, [](double x, double y) { return x < y; });
}
inline Mask operator>(const Lanes& a, double s) { return a > broadcast(s); }
inline Mask operator&(const Mask& a, const Mask& b) {
  Mask m;
  for (int i = 0; i < kLanes; ++i) m.lane[i] = a.lane[i] && b.lane[i];
  return m;
}
inline Mask operator|(const Mask& a, const Mask& b) {
  Mask m;
  for (int i = 0; i < kLanes; ++i) m.lane[i] = a.lane[i] || b.lane[i];
  return m;
}
inline Lanes select(const Mask& mask, const Lanes& a, const Lanes& b) {
  Lanes r;
  for (int i = 0; i < kLanes; ++i) r.lane[i] = mask.lane[i] ? a.lane[i] : b.lane[i];
  return r;
}
inline Lanes sqrt(const Lanes& a) {
  Lanes r;
  for (int i = 0; i < kLanes; ++i) r.lane[i] = std::sqrt(a.lane[i]);
  return r;
}
#endif

struct L3 {
  Lanes x, y, z;
};
SBD_CLOTH_ALWAYS_INLINE inline L3 operator+(const L3& a, const L3& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
SBD_CLOTH_ALWAYS_INLINE inline L3 operator-(const L3& a, const L3& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
SBD_CLOTH_ALWAYS_INLINE inline L3 operator*(const Lanes& s, const L3& a) {
  return {s * a.x, s * a.y, s * a.z};
}
SBD_CLOTH_ALWAYS_INLINE inline Lanes dot(const L3& a, const L3& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}

/// Lane k = base[stride * index[k]]. Each half is one vector initializer, so that the compiler inserts the
/// values into registers: filled lane by lane, GCC stored each pair of lanes to the stack and loaded the
/// whole vector back, a store-forwarding stall per vector (the strain kernel took 14 % longer,
/// docs/results.md "Speed").
SBD_CLOTH_ALWAYS_INLINE inline Lanes gather(const double* base, std::size_t stride,
                                            const VertexIndex* index) {
  auto at = [&](int lane)
                SBD_CLOTH_ALWAYS_INLINE { return base[stride * static_cast<std::size_t>(index[lane])]; };
#if SBD_CLOTH_SIMD
  return {{Quad{at(0), at(1), at(2), at(3)}, Quad{at(4), at(5), at(6), at(7)}}};
#else
  Lanes r;
  for (int lane = 0; lane < kLanes; ++lane) r.set(lane, at(lane));
  return r;
#endif
}
/// The three coordinates of the vertices index[0, kLanes) of a flat array of 3 doubles per vertex.
SBD_CLOTH_ALWAYS_INLINE inline L3 gather3(const double* base, const VertexIndex* index) {
  return {gather(base, 3, index), gather(base + 1, 3, index), gather(base + 2, 3, index)};
}

}  // namespace kernel

/// The XPBD multipliers of a batch's three constraints (wrapped so containers keep the 32-byte alignment).
struct BatchLambda {
  kernel::Lanes constraint[3];
};

/// Rest data of up to kLanes vertex-disjoint triangles, lane by lane. Unused lanes (count < kLanes) hold a
/// copy of lane 0's rest data and are never written back.
struct GreenStrainBatch {
  kernel::Lanes q00, q01, q10, q11;         ///< entries of Q^-1 per lane, 1/m
  kernel::Lanes inverse_rest_area;          ///< 1/m^2
  VertexIndex vertices[3][kernel::kLanes];  ///< [corner][lane]
  int count = 0;                            ///< lanes in use, 1..kLanes
};

/// Packs up to kLanes triangles (which must share no vertex) into a batch.
inline GreenStrainBatch makeGreenStrainBatch(const StrainTriangleRest* const triangles[], int count) {
  GreenStrainBatch batch;
  batch.count = count;
  for (int lane = 0; lane < kernel::kLanes; ++lane) {
    const int source = lane < count ? lane : 0;
    const StrainTriangleRest& tri = *triangles[source];
    batch.q00.set(lane, tri.inverse_q(0, 0));
    batch.q01.set(lane, tri.inverse_q(0, 1));
    batch.q10.set(lane, tri.inverse_q(1, 0));
    batch.q11.set(lane, tri.inverse_q(1, 1));
    batch.inverse_rest_area.set(lane, tri.inverse_rest_area);
    for (int k = 0; k < 3; ++k) batch.vertices[k][lane] = tri.vertices[k];
  }
  return batch;
}

/// Per-substep constants shared by every batch: alpha~ per unit inverse area (compliance / h^2) and
/// gamma per unit inverse area (compliance * beta / h), for stretch and shear.
struct GreenStrainSubstep {
  double stretch_alpha_tilde, shear_alpha_tilde;
  double stretch_gamma, shear_gamma;
  /// Smallest area ratio |det F| a triangle keeps (a hard one-sided constraint after the shear); 0 = none.
  double area_floor = 0.0;
};

/// One XPBD Gauss-Seidel pass over the three Green-strain constraints of the batch's triangles (SBD's
/// C11, C22, C12 with the XPBD update, Macklin et al. 2016 eq. 18, and Rayleigh damping, eq. 26).
/// `positions`, `previous` (substep start) and `inverse_masses` are the solver's flat arrays; `lambda`
/// accumulates across iterations. Impulses grad_k C * dlambda on corners
/// with w_k == 0 are added to `held_impulse` (3 doubles per vertex).
template <bool kDamped>
SBD_CLOTH_ALWAYS_INLINE inline void solveGreenStrainBatch(const GreenStrainBatch& batch,
                                                          const GreenStrainSubstep& substep,
                                                          double* positions, const double* previous,
                                                          const double* inverse_masses,
                                                          BatchLambda& multipliers, double* held_impulse) {
  using kernel::L3;
  using kernel::Lanes;
  constexpr double kMinDenominator = 1e-30;
  constexpr double kMinAxisLength = 1e-12;
  const int count = batch.count;
  kernel::Lanes* lambda = multipliers.constraint;

  L3 x[3], v[3] = {};
  Lanes w[3];
  for (int k = 0; k < 3; ++k) {
    x[k] = kernel::gather3(positions, batch.vertices[k]);
    w[k] = kernel::gather(inverse_masses, 1, batch.vertices[k]);
    if (kDamped) v[k] = kernel::gather3(previous, batch.vertices[k]);
  }
  // Unused lanes get w = 0: they compute, but move nothing and are never stored.
  for (int k = 0; k < 3; ++k)
    for (int lane = count; lane < kernel::kLanes; ++lane) w[k].set(lane, 0.0);
  bool any_held = false;
  for (int lane = 0; lane < count; ++lane)
    any_held |= w[0][lane] == 0.0 || w[1][lane] == 0.0 || w[2][lane] == 0.0;
  const Lanes zero = kernel::broadcast(0.0);
  // The held corners' impulses, zeroed, summed and stored only in a batch with a held corner: zeroed in every
  // batch, their 576 bytes were a `rep stos` that held 4 % of the kernel's samples.
  L3 impulse[3];
  if (any_held) {
    for (L3& corner : impulse) corner = {zero, zero, zero};
  }
  const Lanes one = kernel::broadcast(1.0);
  auto delta_lambda = [&](int c, const Lanes& value, const Lanes& weighted_gradient, const Lanes& rate,
                          double alpha_tilde_per_area, double gamma_per_area) SBD_CLOTH_ALWAYS_INLINE {
    const Lanes alpha_tilde = alpha_tilde_per_area * batch.inverse_rest_area;
    const Lanes gamma = kDamped ? gamma_per_area * batch.inverse_rest_area : zero;
    Lanes denominator = (one + gamma) * weighted_gradient + alpha_tilde;
    // Collapsed triangles (zero gradient) and fully held ones solve nothing; avoid dividing by zero there.
    const auto solvable = (weighted_gradient > zero) & (denominator > kMinDenominator);
    denominator = kernel::select(solvable, denominator, one);
    const Lanes numerator = -value - alpha_tilde * lambda[c] - gamma * rate;
    const Lanes delta = kernel::select(solvable, numerator / denominator, zero);
    lambda[c] += delta;
    return delta;
  };
  auto apply = [&](const Lanes& s0, const Lanes& s1, const Lanes& s2, const L3& g0, const L3& g1,
                   const L3& g2) SBD_CLOTH_ALWAYS_INLINE {
    x[0] = x[0] + (w[0] * s0) * g0;
    x[1] = x[1] + (w[1] * s1) * g1;
    x[2] = x[2] + (w[2] * s2) * g2;
    if (any_held) {
      impulse[0] = impulse[0] + s0 * g0;
      impulse[1] = impulse[1] + s1 * g1;
      impulse[2] = impulse[2] + s2 * g2;
    }
  };
  // Velocities x - x(substep start) for the Rayleigh term, current after every correction.
  auto velocity = [&](int k) SBD_CLOTH_ALWAYS_INLINE { return x[k] - v[k]; };

  // Stretch along material axis i: f = q0 e1 + q1 e2, (q0, q1) = column i of Q^-1, C = |f|^2 - 1 in tension
  // and 2 (|f| - 1) under compression (strain_triangle.h); dC/df = scale f with scale = 2 or 2 / |f|.
  auto stretch = [&](int c, const Lanes& q0, const Lanes& q1) SBD_CLOTH_ALWAYS_INLINE {
    const L3 f = q0 * (x[1] - x[0]) + q1 * (x[2] - x[0]);
    const Lanes f_squared = kernel::dot(f, f);
    const Lanes length = kernel::sqrt(f_squared);
    const auto compressed = f_squared < one;
    const Lanes two = one + one;
    // A collapsed axis (length ~ 0) has no direction: scale 0 makes the constraint unsolvable there.
    const Lanes scale =
        kernel::select(compressed, kernel::select(length > kMinAxisLength, two / length, zero), two);
    const Lanes value = kernel::select(compressed, two * (length - one), f_squared - one);
    const Lanes q01 = q0 + q1;
    const Lanes weights = w[0] * q01 * q01 + w[1] * q0 * q0 + w[2] * q1 * q1;
    Lanes rate = zero;
    if (kDamped) {
      const L3 v0 = velocity(0);
      rate = scale * kernel::dot(f, q0 * (velocity(1) - v0) + q1 * (velocity(2) - v0));
    }
    const Lanes delta = delta_lambda(c, value, scale * scale * f_squared * weights, rate,
                                     substep.stretch_alpha_tilde, substep.stretch_gamma);
    const Lanes s = scale * delta;
    apply((zero - q01) * s, q0 * s, q1 * s, f, f, f);
  };
  stretch(0, batch.q00, batch.q10);
  stretch(1, batch.q01, batch.q11);

  // Shear: C = f1 . f2, grad_1 = Q(0,0) f2 + Q(0,1) f1, grad_2 = Q(1,0) f2 + Q(1,1) f1.
  const L3 e1 = x[1] - x[0];
  const L3 e2 = x[2] - x[0];
  const L3 f1 = batch.q00 * e1 + batch.q10 * e2;
  const L3 f2 = batch.q01 * e1 + batch.q11 * e2;
  const L3 g1 = batch.q00 * f2 + batch.q01 * f1;
  const L3 g2 = batch.q10 * f2 + batch.q11 * f1;
  const L3 g0 = (zero - one) * (g1 + g2);
  Lanes rate = zero;
  if (kDamped)
    rate = kernel::dot(g0, velocity(0)) + kernel::dot(g1, velocity(1)) + kernel::dot(g2, velocity(2));
  const Lanes weighted_gradient =
      w[0] * kernel::dot(g0, g0) + w[1] * kernel::dot(g1, g1) + w[2] * kernel::dot(g2, g2);
  const Lanes delta = delta_lambda(2, kernel::dot(f1, f2), weighted_gradient, rate, substep.shear_alpha_tilde,
                                   substep.shear_gamma);
  apply(delta, delta, delta, g0, g1, g2);

  // Area floor: C = |det F| - a >= 0 with |det F| = |f1 x f2| = |det Q^-1| |e1 x e2|, the area ratio, one
  // hard projection (PBD, no compliance) on the lanes below it. grad_1 = s (e2 x n), grad_2 = s (n x e1),
  // grad_0 = -(grad_1 + grad_2) with n the unit normal and s = |det Q^-1|. Soft shear lets a triangle shear
  // almost flat between stiff stretch constraints (a 100 x 100 cloth hanging from a corner sheared interior
  // triangles to 7 % of their area); nothing else in SBD bounds the area (docs/algorithm.md, "Area floor").
  if (substep.area_floor > 0.0) {
    const L3 d1 = x[1] - x[0];
    const L3 d2 = x[2] - x[0];
    const L3 normal = {d1.y * d2.z - d1.z * d2.y, d1.z * d2.x - d1.x * d2.z, d1.x * d2.y - d1.y * d2.x};
    const Lanes twice_area_squared = kernel::dot(normal, normal);
    const Lanes det = batch.q00 * batch.q11 - batch.q10 * batch.q01;
    const Lanes ratio_squared = (det * det) * twice_area_squared;
    bool any_below = false;  // almost never: the rest (a square root and a division per lane) is skipped
    for (int lane = 0; lane < count; ++lane)
      any_below |= ratio_squared[lane] < substep.area_floor * substep.area_floor;
    if (any_below) {
      const Lanes twice_area = kernel::sqrt(twice_area_squared);
      const Lanes scale = kernel::select(det < zero, zero - det, det);
      const Lanes floor = substep.area_floor * one;
      const Lanes value = scale * twice_area - floor;
      // Only lanes below the floor with a defined normal (a triangle collapsed to a line has none).
      const auto active = (value < zero) & (twice_area > kMinAxisLength * kMinAxisLength);
      const Lanes inverse_length =
          kernel::select(active, scale / kernel::select(active, twice_area, one), zero);
      const L3 n = inverse_length * normal;  // s n: the scale folded in
      const L3 h1 = {d2.y * n.z - d2.z * n.y, d2.z * n.x - d2.x * n.z, d2.x * n.y - d2.y * n.x};
      const L3 h2 = {n.y * d1.z - n.z * d1.y, n.z * d1.x - n.x * d1.z, n.x * d1.y - n.y * d1.x};
      const L3 h0 = (zero - one) * (h1 + h2);
      const Lanes weights =
          w[0] * kernel::dot(h0, h0) + w[1] * kernel::dot(h1, h1) + w[2] * kernel::dot(h2, h2);
      const auto solvable = active & (weights > kMinDenominator);
      const Lanes lift =
          kernel::select(solvable, (zero - value) / kernel::select(solvable, weights, one), zero);
      apply(lift, lift, lift, h0, h1, h2);
    }
  }

  for (int k = 0; k < 3; ++k) {
    for (int lane = 0; lane < count; ++lane) {
      const auto vertex = static_cast<std::size_t>(batch.vertices[k][lane]);
      double* p = positions + 3 * vertex;
      p[0] = x[k].x[lane];
      p[1] = x[k].y[lane];
      p[2] = x[k].z[lane];
      if (any_held && w[k][lane] == 0.0) {
        double* j = held_impulse + 3 * vertex;
        j[0] += impulse[k].x[lane];
        j[1] += impulse[k].y[lane];
        j[2] += impulse[k].z[lane];
      }
    }
  }
}

}  // namespace sbd_cloth
