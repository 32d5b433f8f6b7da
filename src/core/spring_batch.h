// Four vertex-disjoint distance springs solved at once, in the SIMD lanes of green_strain_batch.h: the
// spring stage's hot loop (the k-ring springs of Kim 2023 are most of a lod step's constraints).
//
// The arithmetic per lane is that of solveDistanceSpring() (bending_kernels.h; Mueller et al. 2007 section
// 3.3 in the XPBD form of Macklin et al. 2016, eqs. 18 and 26), in the same order, which the tests compare it
// against. Springs with a held end (inverse mass 0) are not batched: their impulses go to held_impulse, which
// the batches never write, so that batches of one colour touch disjoint memory and may run on any thread.
#pragma once

#include <sbd_cloth/core/bending.h>
#include <sbd_cloth/core/bending_kernels.h>

#include "green_strain_batch.h"

namespace sbd_cloth {

/// Rest data of up to four springs that share no vertex and have no held end, lane by lane. Unused lanes
/// (count < 4) repeat lane 0 and are never written back.
struct SpringBatch {
  kernel::Lanes rest_length;   ///< m
  kernel::Lanes compliance;    ///< alpha, m/N
  kernel::Lanes tension_only;  ///< 1 for a tension-only spring, else 0
  VertexIndex a[kernel::kLanes], b[kernel::kLanes];
  int count = 0;
};

/// XPBD multipliers of a batch (wrapped so containers keep the vector alignment).
struct SpringBatchLambda {
  kernel::Lanes value;
};

inline SpringBatch makeSpringBatch(const DistanceSpring* const springs[], int count) {
  SpringBatch batch;
  batch.count = count;
  for (int lane = 0; lane < kernel::kLanes; ++lane) {
    const DistanceSpring& s = *springs[lane < count ? lane : 0];
    batch.rest_length[lane] = s.rest_length;
    batch.compliance[lane] = s.compliance;
    batch.tension_only[lane] = s.tension_only ? 1.0 : 0.0;
    batch.a[lane] = s.a;
    batch.b[lane] = s.b;
  }
  return batch;
}

/// One XPBD projection of the batch's springs. `positions`, `previous` and `inverse_masses` are the state's
/// flat arrays (3 doubles per vertex for the positions).
template <bool kDamped>
SBD_CLOTH_ALWAYS_INLINE inline void solveSpringBatch(const SpringBatch& batch, const XpbdSubstep& step,
                                                     double* positions, const double* previous,
                                                     const double* inverse_masses,
                                                     SpringBatchLambda& lambda) {
  using kernel::L3;
  using kernel::Lanes;
  const int count = batch.count;
  L3 xa, xb, va = {}, vb = {};
  Lanes wa, wb;
  for (int lane = 0; lane < kernel::kLanes; ++lane) {
    const auto a = static_cast<std::size_t>(batch.a[lane]);
    const auto b = static_cast<std::size_t>(batch.b[lane]);
    xa.x[lane] = positions[3 * a];
    xa.y[lane] = positions[3 * a + 1];
    xa.z[lane] = positions[3 * a + 2];
    xb.x[lane] = positions[3 * b];
    xb.y[lane] = positions[3 * b + 1];
    xb.z[lane] = positions[3 * b + 2];
    wa[lane] = inverse_masses[a];
    wb[lane] = inverse_masses[b];
    if (kDamped) {
      va.x[lane] = previous[3 * a];
      va.y[lane] = previous[3 * a + 1];
      va.z[lane] = previous[3 * a + 2];
      vb.x[lane] = previous[3 * b];
      vb.y[lane] = previous[3 * b + 1];
      vb.z[lane] = previous[3 * b + 2];
    }
  }
  const Lanes zero = {0.0, 0.0, 0.0, 0.0};
  const Lanes one = {1.0, 1.0, 1.0, 1.0};
  const Lanes half = {0.5, 0.5, 0.5, 0.5};
  const L3 d = xa - xb;
  const Lanes length_squared = kernel::dot(d, d);
  Lanes length = length_squared;  // every lane overwritten below
  for (int lane = 0; lane < kernel::kLanes; ++lane) length[lane] = std::sqrt(length_squared[lane]);
  // As solveDistanceSpring: nothing to do for a collapsed spring (no direction) or a slack tension-only one.
  const auto solvable = (length > 1e-12) & ((batch.tension_only < half) | (batch.rest_length < length));
  const Lanes safe_length = kernel::select(solvable, length, one);
  const Lanes inverse_length = one / safe_length;
  const L3 n = inverse_length * d;
  const Lanes alpha_tilde = step.inverse_h2 * batch.compliance;
  const Lanes gamma = kDamped ? step.damping_over_h * batch.compliance : zero;
  Lanes rate = zero;
  if (kDamped) rate = gamma * kernel::dot(n, (xa - va) - (xb - vb));
  const Lanes delta = (-(length - batch.rest_length) - alpha_tilde * lambda.value - rate) /
                      ((one + gamma) * (wa + wb) + alpha_tilde);
  const Lanes dlambda = kernel::select(solvable, delta, zero);
  lambda.value += dlambda;
  xa = xa + (wa * dlambda) * n;
  xb = xb - (wb * dlambda) * n;
  for (int lane = 0; lane < count; ++lane) {
    const auto a = static_cast<std::size_t>(batch.a[lane]);
    const auto b = static_cast<std::size_t>(batch.b[lane]);
    positions[3 * a] = xa.x[lane];
    positions[3 * a + 1] = xa.y[lane];
    positions[3 * a + 2] = xa.z[lane];
    positions[3 * b] = xb.x[lane];
    positions[3 * b + 1] = xb.y[lane];
    positions[3 * b + 2] = xb.z[lane];
  }
}

}  // namespace sbd_cloth
