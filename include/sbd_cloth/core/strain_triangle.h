// Strain-Based Dynamics triangle constraint (Mueller, Chentanez, Kim, Macklin: "Strain Based Dynamics",
// SCA 2014, its triangle constraints), stateless: positions in, constraint value and gradients out.
//
// Rest data per triangle: Q = [u1 - u0, u2 - u0] from the material coordinates (2x2); stored as Q^-1.
// Current: P = [x1 - x0, x2 - x0] (3x2), F = P Q^-1 = [f1 f2], Green strain S = F^T F, S_ij = f_i . f_j.
// Constraints (one per strain entry): C11 = S11 - 1, C22 = S22 - 1 (stretch along the material axes),
// C12 = S12 (shear). Normalised variants (also from SBD): stretch |f_i| - 1 and shear
// f1.f2 / (|f1||f2|), which decouples shear from stretch.
// Our one change to SBD: a compressed axis (S_ii < 1) uses C_ii = 2 (|f_i| - 1), the C1 continuation of
// S_ii - 1 below its rest value, whose gradient does not vanish when the axis collapses (see below).
// Gradients (chain rule through F = P Q^-1): dS_ij/dx_k = Qinv(k-1, i) f_j + Qinv(k-1, j) f_i for k = 1, 2,
// and dS_ij/dx_0 = -(dS_ij/dx_1 + dS_ij/dx_2).
#pragma once

#include <sbd_cloth/core/mesh.h>
#include <sbd_cloth/core/types.h>

#include <cmath>
#include <vector>

namespace sbd_cloth {

/// Which entry of the strain tensor a constraint drives to its rest value.
enum class StrainComponent { kStretchU = 0, kStretchV = 1, kShear = 2 };

/// Rest data of one strain triangle (64 bytes with the padding before the 16-byte aligned Q^-1).
struct StrainTriangleRest {
  Triangle vertices;
  Mat2 inverse_q;            ///< Q^-1, 1/m
  double inverse_rest_area;  ///< 1/m^2; scales the compliance (energy = A/2 * C^2 / alpha per constraint)
  double rest_area;          ///< m^2
};

/// Value and gradients (w.r.t. x0, x1, x2) of one constraint.
struct TriangleConstraintEval {
  double value = 0.0;
  Vec3 gradient[3] = {Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
  /// False when the gradient is undefined (a normalised constraint on a collapsed material axis): skip it.
  bool valid = true;
};

/// Rest data from the three material coordinates (m). Returns false if Q is singular (zero material area).
inline bool makeStrainTriangleRest(const Triangle& vertices, const Vec2& u0, const Vec2& u1, const Vec2& u2,
                                   StrainTriangleRest* rest) {
  Mat2 q;
  q.col(0) = u1 - u0;
  q.col(1) = u2 - u0;
  const double det = q.determinant();
  const double area = 0.5 * std::abs(det);
  if (!(area > 0.0)) return false;
  rest->vertices = vertices;
  rest->inverse_q = q.inverse();
  rest->rest_area = area;
  rest->inverse_rest_area = 1.0 / area;
  return true;
}

/// Rest data of every triangle of a mesh, in mesh order, from its material coordinates. A mesh that passed
/// validateMesh() has no singular Q, so every entry is valid.
inline std::vector<StrainTriangleRest> makeStrainTriangles(const ClothMesh& mesh) {
  std::vector<StrainTriangleRest> rest(mesh.triangleCount());
  for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
    const auto& u = mesh.material_coords[t];
    makeStrainTriangleRest(mesh.triangles[t], u[0], u[1], u[2], &rest[t]);
  }
  return rest;
}

/// Deformation gradient columns f1, f2 (F = P Q^-1).
inline void deformationGradient(const Vec3& x0, const Vec3& x1, const Vec3& x2, const Mat2& qinv, Vec3* f1,
                                Vec3* f2) {
  const Vec3 e1 = x1 - x0;
  const Vec3 e2 = x2 - x0;
  *f1 = qinv(0, 0) * e1 + qinv(1, 0) * e2;
  *f2 = qinv(0, 1) * e1 + qinv(1, 1) * e2;
}

/// Evaluates one SBD constraint of a triangle at the given positions (see the file comment).
inline TriangleConstraintEval evaluateStrainConstraint(const Vec3& x0, const Vec3& x1, const Vec3& x2,
                                                       const Mat2& qinv, StrainComponent component,
                                                       bool normalized) {
  // Below this length a material axis has collapsed and a normalised constraint has no direction.
  constexpr double kMinAxisLength = 1e-12;
  Vec3 f1, f2;
  deformationGradient(x0, x1, x2, qinv, &f1, &f2);
  TriangleConstraintEval eval;
  // dC/df1 and dC/df2; the chain rule df1/dx_k = Qinv(k-1, 0) I, df2/dx_k = Qinv(k-1, 1) I gives dC/dx_k.
  Vec3 d_f1 = Vec3::Zero(), d_f2 = Vec3::Zero();  // every case sets both; zero keeps GCC from guessing
  switch (component) {
    case StrainComponent::kStretchU:
    case StrainComponent::kStretchV: {
      const Vec3& f = component == StrainComponent::kStretchU ? f1 : f2;
      const double squared = f.squaredNorm();
      Vec3 d_f;
      if (normalized) {
        const double length = std::sqrt(squared);
        if (length < kMinAxisLength) {
          eval.valid = false;
          return eval;
        }
        eval.value = length - 1.0;
        d_f = f / length;
      } else if (squared >= 1.0) {
        eval.value = squared - 1.0;  // Green strain in tension
        d_f = 2.0 * f;
      } else {
        // Under compression the linearisation 2 (|f| - 1): the same value and slope at |f| = 1 (C1), but a
        // gradient that does not vanish as the axis collapses. With |f|^2 - 1 the XPBD step ~ 1 / |f| would
        // throw a nearly collapsed triangle far past its rest shape (the SBD failure next to pins).
        const double length = std::sqrt(squared);
        if (length < kMinAxisLength) {
          eval.valid = false;
          return eval;
        }
        eval.value = 2.0 * (length - 1.0);
        d_f = 2.0 * f / length;
      }
      d_f1 = component == StrainComponent::kStretchU ? d_f : Vec3::Zero();
      d_f2 = component == StrainComponent::kStretchU ? Vec3::Zero() : d_f;
      break;
    }
    case StrainComponent::kShear: {
      if (normalized) {
        const double l1 = f1.norm();
        const double l2 = f2.norm();
        if (l1 < kMinAxisLength || l2 < kMinAxisLength) {
          eval.valid = false;
          return eval;
        }
        const Vec3 n1 = f1 / l1;
        const Vec3 n2 = f2 / l2;
        eval.value = n1.dot(n2);
        d_f1 = (n2 - eval.value * n1) / l1;
        d_f2 = (n1 - eval.value * n2) / l2;
      } else {
        eval.value = f1.dot(f2);
        d_f1 = f2;
        d_f2 = f1;
      }
      break;
    }
  }
  eval.gradient[1] = qinv(0, 0) * d_f1 + qinv(0, 1) * d_f2;
  eval.gradient[2] = qinv(1, 0) * d_f1 + qinv(1, 1) * d_f2;
  eval.gradient[0] = -(eval.gradient[1] + eval.gradient[2]);
  return eval;
}

/// Per-constraint XPBD coefficients for one substep: alpha~ = alpha / h^2 and gamma = alpha beta / h.
struct XpbdCoefficients {
  double alpha_tilde[3];
  double gamma[3];
};

/// One XPBD Gauss-Seidel pass over a triangle's three strain constraints through evaluateStrainConstraint():
/// dlambda = (-C - alpha~ lambda - gamma grad C . (x - x_prev)) / ((1 + gamma) sum_k w_k |grad_k C|^2 +
/// alpha~) and x_k += w_k grad_k C dlambda (Macklin et al. 2016, eq. 18, Rayleigh damping eq. 26). The
/// reference form: the solver runs it for the normalised variants, the tests compare the batched Green kernel
/// against it. `lambda` accumulates across iterations; held corners (w_k == 0) add grad_k C * dlambda to
/// held_impulse[k].
inline void solveStrainTriangle(Vec3* const x[3], const Vec3* const previous[3], const double w[3],
                                const Mat2& inverse_q, const bool normalized[3], const XpbdCoefficients& xpbd,
                                double lambda[3], Vec3 held_impulse[3]) {
  constexpr double kMinDenominator = 1e-30;
  for (int c = 0; c < 3; ++c) {
    const TriangleConstraintEval eval = evaluateStrainConstraint(
        *x[0], *x[1], *x[2], inverse_q, static_cast<StrainComponent>(c), normalized[c]);
    if (!eval.valid) continue;
    double weighted_gradient = 0.0;
    double rate = 0.0;
    for (int k = 0; k < 3; ++k) {
      weighted_gradient += w[k] * eval.gradient[k].squaredNorm();
      if (xpbd.gamma[c] > 0.0) rate += eval.gradient[k].dot(*x[k] - *previous[k]);
    }
    const double denominator = (1.0 + xpbd.gamma[c]) * weighted_gradient + xpbd.alpha_tilde[c];
    if (!(weighted_gradient > 0.0) || !(denominator > kMinDenominator)) continue;
    const double delta = (-eval.value - xpbd.alpha_tilde[c] * lambda[c] - xpbd.gamma[c] * rate) / denominator;
    lambda[c] += delta;
    for (int k = 0; k < 3; ++k) {
      if (w[k] > 0.0) {
        *x[k] += (w[k] * delta) * eval.gradient[k];
      } else {
        held_impulse[k] += delta * eval.gradient[k];
      }
    }
  }
}

}  // namespace sbd_cloth
