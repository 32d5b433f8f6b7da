// Eight vertex-disjoint distance springs solved at once, in the SIMD lanes of green_strain_batch.h: the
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

/// Rest data of up to eight springs of a SpringNetwork that share no vertex and have no held end, lane by
/// lane, in 136 bytes (17 a spring): a spring's compliance is the network's scale times its rest length
/// squared (SpringNetwork::complianceScale()), so it is computed in the kernel, in the same order of
/// operations, instead of stored (the former 160-byte batch of four with aligned lanes of compliance and
/// tension-only flags was 58 MB at 250 x 250). Unused lanes (count < kLanes) repeat lane 0 and are never
/// written back.
struct SpringBatch {
  double rest_length[kernel::kLanes];  ///< m
  VertexIndex a[kernel::kLanes], b[kernel::kLanes];
  std::uint8_t count = 0;
  std::uint8_t tension_only = 0;  ///< bit k set: lane k's spring is tension-only (kLanes <= 8)
};

static_assert(kernel::kLanes <= 8, "a batch's tension-only flags are the bits of one byte");

/// XPBD multipliers of a batch (wrapped so containers keep the vector alignment).
struct SpringBatchLambda {
  kernel::Lanes value;
};

/// The tension-only flags of four lanes as doubles 1 and 0, for each of the 16 values of their bits.
struct alignas(32) TensionOnlyQuads {
  double value[16][4];
};
inline const TensionOnlyQuads kTensionOnlyQuads = [] {
  TensionOnlyQuads table;
  for (unsigned bits = 0; bits < 16; ++bits)
    for (int lane = 0; lane < 4; ++lane) table.value[bits][lane] = (bits >> lane) & 1u ? 1.0 : 0.0;
  return table;
}();

/// A batch's tension-only flags as lanes of 1 and 0 (a lookup per four lanes: no branch per lane).
SBD_CLOTH_ALWAYS_INLINE inline kernel::Lanes tensionOnlyLanes(unsigned bits) {
  kernel::Lanes lanes;
  static_assert(sizeof(kernel::Lanes) == kernel::kLanes * sizeof(double), "Lanes are contiguous doubles");
  for (int quad = 0; quad < kernel::kLanes / 4; ++quad)
    std::memcpy(reinterpret_cast<double*>(&lanes) + 4 * quad,
                kTensionOnlyQuads.value[(bits >> (4 * quad)) & 15u], 4 * sizeof(double));
  return lanes;
}

/// The batch of springs[0, count) (count 1 to kLanes) of one network.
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
  const Lanes tension_only = tensionOnlyLanes(batch.tension_only);
  L3 xa = kernel::gather3(positions, batch.a), xb = kernel::gather3(positions, batch.b);
  const Lanes wa = kernel::gather(inverse_masses, 1, batch.a);
  const Lanes wb = kernel::gather(inverse_masses, 1, batch.b);
  L3 va = {}, vb = {};
  if (kDamped) {
    va = kernel::gather3(previous, batch.a);
    vb = kernel::gather3(previous, batch.b);
  }
  const Lanes zero = kernel::broadcast(0.0);
  const Lanes one = kernel::broadcast(1.0);
  const Lanes half = kernel::broadcast(0.5);
  const L3 d = xa - xb;
  const Lanes length_squared = kernel::dot(d, d);
  const Lanes length = kernel::sqrt(length_squared);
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

}  // namespace sbd_cloth
