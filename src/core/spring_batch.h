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

#include <cstdint>
#include <cstring>

#include "green_strain_batch.h"

namespace sbd_cloth {

/// Rest data of up to four springs of a SpringNetwork that share no vertex and have no held end, lane by
/// lane, in 72 bytes: a spring's compliance is the network's scale times its rest length squared
/// (SpringNetwork::complianceScale()), so it is computed in the kernel, in the same order of operations,
/// instead of stored (the former 160-byte batch with aligned lanes of compliance and tension-only flags was
/// 58 MB at 250 x 250). Unused lanes (count < 4) repeat lane 0 and are never written back.
struct SpringBatch {
  double rest_length[kernel::kLanes];  ///< m
  VertexIndex a[kernel::kLanes], b[kernel::kLanes];
  std::uint8_t count = 0;
  std::uint8_t tension_only = 0;  ///< bit k set: lane k's spring is tension-only
};

/// XPBD multipliers of a batch (wrapped so containers keep the vector alignment).
struct SpringBatchLambda {
  kernel::Lanes value;
};

/// The tension-only flags of a batch as lanes of 1 and 0, for each of the 16 values of its bits.
struct TensionOnlyLanes {
  kernel::Lanes value[16];
};
inline const TensionOnlyLanes kTensionOnlyLanes = [] {
  TensionOnlyLanes table;
  for (unsigned bits = 0; bits < 16; ++bits)
    for (int lane = 0; lane < kernel::kLanes; ++lane)
      table.value[bits][lane] = (bits >> lane) & 1u ? 1.0 : 0.0;
  return table;
}();

/// The batch of springs[0, count) (count 1 to 4) of one network.
inline SpringBatch makeSpringBatch(const DistanceSpring springs[], int count) {
  SpringBatch batch;
  batch.count = static_cast<std::uint8_t>(count);
  for (int lane = 0; lane < kernel::kLanes; ++lane) {
    const DistanceSpring& s = springs[lane < count ? lane : 0];
    batch.rest_length[lane] = s.rest_length;
    batch.a[lane] = s.a;
    batch.b[lane] = s.b;
    if (s.tension_only) batch.tension_only |= static_cast<std::uint8_t>(1u << lane);
  }
  return batch;
}

/// One XPBD projection of the batch's springs, of a network with compliance scale `compliance_scale`.
/// `positions`, `previous` and `inverse_masses` are the state's flat arrays (3 doubles per vertex for the
/// positions).
// GCC 12 reports the lane-by-lane fill of the zero-initialised va and vb below as a use of uninitialised
// values (-Wmaybe-uninitialized, 16 times in a build of stages.cpp): a false positive of its vector lowering,
// silenced here rather than paid for with a different fill in the hottest kernel.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
template <bool kDamped>
SBD_CLOTH_ALWAYS_INLINE inline void solveSpringBatch(const SpringBatch& batch, double compliance_scale,
                                                     const XpbdSubstep& step, double* positions,
                                                     const double* previous, const double* inverse_masses,
                                                     SpringBatchLambda& lambda) {
  using kernel::L3;
  using kernel::Lanes;
  const int count = batch.count;
  Lanes rest_length;
  std::memcpy(&rest_length, batch.rest_length, sizeof rest_length);
  const Lanes compliance = compliance_scale * rest_length * rest_length;  // as SpringNetwork::compliance()
  const Lanes tension_only = kTensionOnlyLanes.value[batch.tension_only & 15u];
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
  const auto solvable = (length > 1e-12) & ((tension_only < half) | (rest_length < length));
  const Lanes safe_length = kernel::select(solvable, length, one);
  const Lanes inverse_length = one / safe_length;
  const L3 n = inverse_length * d;
  const Lanes alpha_tilde = step.inverse_h2 * compliance;
  const Lanes gamma = kDamped ? step.damping_over_h * compliance : zero;
  Lanes rate = zero;
  if (kDamped) rate = gamma * kernel::dot(n, (xa - va) - (xb - vb));
  const Lanes delta = (-(length - rest_length) - alpha_tilde * lambda.value - rate) /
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
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

}  // namespace sbd_cloth
