// XPBD projections of the bending constraints of bending.h, one element at a time (Macklin, Mueller,
// Chentanez 2016, "XPBD", eqs. 18 and 26):
//   dlambda = (-C - alpha~ lambda - gamma grad C . (x - x_prev)) / ((1 + gamma) sum_i w_i |grad_i C|^2 +
//   alpha~) dx_i    = w_i grad_i C dlambda,   alpha~ = alpha / h^2,   gamma = alpha beta / h.
// Each kernel adds grad_i C dlambda of held vertices (w_i = 0) to held_impulse, from which the solver reports
// the force on pins and grasps, and skips elements whose gradient vanishes (no direction to correct).
#pragma once

#include <sbd_cloth/core/bending.h>

#include <algorithm>
#include <cmath>

namespace sbd_cloth {

/// Per-substep factors shared by the kernels.
struct XpbdSubstep {
  double inverse_h2;      ///< 1 / h^2
  double damping_over_h;  ///< Rayleigh beta / h (0 = undamped)
};

/// |x_a - x_b| - rest_length = 0 (Mueller et al. 2007, section 3.3, in XPBD form).
inline void solveDistanceSpring(const DistanceSpring& s, double compliance, const XpbdSubstep& step, Vec3* x,
                                const Vec3* previous, const double* w, double* lambda, Vec3* held_impulse) {
  const double wa = w[s.a], wb = w[s.b];
  const double w_sum = wa + wb;
  if (w_sum == 0.0) return;
  const Vec3 d = x[s.a] - x[s.b];
  const double length = d.norm();
  if (!(length > 1e-12)) return;
  if (s.tension_only && length <= s.rest_length) return;
  const Vec3 n = (1.0 / length) * d;  // grad_a C = n, grad_b C = -n (one division, as the SIMD batches)
  const double alpha_tilde = compliance * step.inverse_h2;
  const double gamma = compliance * step.damping_over_h;
  const double rate = gamma != 0.0 ? gamma * n.dot((x[s.a] - previous[s.a]) - (x[s.b] - previous[s.b])) : 0.0;
  const double dlambda =
      (-(length - s.rest_length) - alpha_tilde * *lambda - rate) / ((1.0 + gamma) * w_sum + alpha_tilde);
  *lambda += dlambda;
  x[s.a] += (wa * dlambda) * n;
  x[s.b] -= (wb * dlambda) * n;
  if (wa == 0.0) held_impulse[s.a] += dlambda * n;
  if (wb == 0.0) held_impulse[s.b] -= dlambda * n;
}

/// Applies dlambda along the four gradients of an edge stencil.
inline void applyStencilCorrection(const EdgeStencil& s, const Vec3 (&grad)[4], double dlambda, Vec3* x,
                                   const double* w, Vec3* held_impulse) {
  const VertexIndex v[4] = {s.e0, s.e1, s.o0, s.o1};
  for (int i = 0; i < 4; ++i) {
    if (w[v[i]] == 0.0) {
      held_impulse[v[i]] += dlambda * grad[i];
    } else {
      x[v[i]] += (w[v[i]] * dlambda) * grad[i];
    }
  }
}

/// The dihedral angle phi (0 = flat, pi = folded onto itself) between the triangles (e0, e1, o0) and
/// (e1, e0, o1) and its gradients in the order e0, e1, o0, o1 (Mueller et al. 2007, appendix A: the normals
/// n0, n1 scaled by 1 / |unnormalised n|^2). False where the edge or a triangle is degenerate.
inline bool dihedralAngleGradients(const EdgeStencil& s, const Vec3* x, double* angle, Vec3 (&grad)[4]) {
  const Vec3& p0 = x[s.o0];
  const Vec3& p1 = x[s.o1];
  const Vec3& p2 = x[s.e0];
  const Vec3& p3 = x[s.e1];
  const Vec3 edge = p3 - p2;
  const double edge_length = edge.norm();
  if (!(edge_length > 1e-12)) return false;
  Vec3 n0 = (p2 - p0).cross(p3 - p0);
  Vec3 n1 = (p3 - p1).cross(p2 - p1);
  const double n0_squared = n0.squaredNorm(), n1_squared = n1.squaredNorm();
  if (!(n0_squared > 1e-24 && n1_squared > 1e-24)) return false;
  n0 /= n0_squared;
  n1 /= n1_squared;
  const double inverse_edge = 1.0 / edge_length;
  grad[2] = edge_length * n0;
  grad[3] = edge_length * n1;
  grad[0] = (p0 - p3).dot(edge) * inverse_edge * n0 + (p1 - p3).dot(edge) * inverse_edge * n1;
  grad[1] = (p2 - p0).dot(edge) * inverse_edge * n0 + (p2 - p1).dot(edge) * inverse_edge * n1;
  const Vec3 n0_unit = n0.normalized(), n1_unit = n1.normalized();
  *angle = std::acos(std::clamp(n0_unit.dot(n1_unit), -1.0, 1.0));
  // acos gives the unsigned angle; its gradient flips with the side the fold goes to.
  const double sign = n0_unit.cross(n1_unit).dot(edge) > 0.0 ? -1.0 : 1.0;
  for (Vec3& g : grad) g *= sign;
  return true;
}

/// Dihedral angle phi - phi_0 = 0 (dihedralAngleGradients). `compliance` is 1 / k_b (1/(N m)); the element
/// scales it by its weight.
inline void solveDihedral(const DihedralElement& element, double compliance, const XpbdSubstep& step, Vec3* x,
                          const Vec3* previous, const double* w, double* lambda, Vec3* held_impulse) {
  const EdgeStencil& s = element.stencil;
  double angle = 0.0;
  Vec3 grad[4];
  if (!dihedralAngleGradients(s, x, &angle, grad)) return;
  const VertexIndex v[4] = {s.e0, s.e1, s.o0, s.o1};
  double denominator = 0.0;
  double rate = 0.0;
  for (int i = 0; i < 4; ++i) {
    denominator += w[v[i]] * grad[i].squaredNorm();
    rate += grad[i].dot(x[v[i]] - previous[v[i]]);
  }
  if (!(denominator > 1e-24)) return;
  const double alpha = compliance * element.compliance_weight;
  const double alpha_tilde = alpha * step.inverse_h2;
  const double gamma = alpha * step.damping_over_h;
  const double dlambda = (-(angle - element.rest_angle) - alpha_tilde * *lambda - gamma * rate) /
                         ((1.0 + gamma) * denominator + alpha_tilde);
  *lambda += dlambda;
  applyStencilCorrection(s, grad, dlambda, x, w, held_impulse);
}

/// Isometric bending as the linear vector constraint C = scale * sum_i K_i x_i = 0 (Bergou et al. 2006): the
/// three components have gradients scale K_i along each axis and one shared denominator, so one projection
/// solves all three. `lambda` holds three values; `compliance` is 1 / k_b (1/(N m)).
inline void solveIsometric(const IsometricElement& element, double compliance, const XpbdSubstep& step,
                           Vec3* x, const Vec3* previous, const double* w, double* lambda,
                           Vec3* held_impulse) {
  const EdgeStencil& s = element.stencil;
  const VertexIndex v[4] = {s.e0, s.e1, s.o0, s.o1};
  Vec3 c = Vec3::Zero();
  Vec3 rate = Vec3::Zero();
  double denominator = 0.0;
  for (int i = 0; i < 4; ++i) {
    const double g = element.scale * element.k[i];
    c += g * x[v[i]];
    rate += g * (x[v[i]] - previous[v[i]]);
    denominator += w[v[i]] * g * g;
  }
  if (!(denominator > 1e-24)) return;
  const double alpha_tilde = compliance * step.inverse_h2;
  const double gamma = compliance * step.damping_over_h;
  const Vec3 lambda_now(lambda[0], lambda[1], lambda[2]);
  const Vec3 dlambda =
      (-c - alpha_tilde * lambda_now - gamma * rate) / ((1.0 + gamma) * denominator + alpha_tilde);
  for (int axis = 0; axis < 3; ++axis) lambda[axis] += dlambda[axis];
  for (int i = 0; i < 4; ++i) {
    const Vec3 correction = (element.scale * element.k[i]) * dlambda;
    if (w[v[i]] == 0.0) {
      held_impulse[v[i]] += correction;
    } else {
      x[v[i]] += w[v[i]] * correction;
    }
  }
}

}  // namespace sbd_cloth
