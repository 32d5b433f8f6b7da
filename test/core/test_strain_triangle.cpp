// The SBD triangle kernels: gradients against finite differences, zero strain and no correction at rest,
// and the batched Green-strain kernel against the reference kernel.
#include <gtest/gtest.h>
#include "green_strain_batch.h"
#include <sbd_cloth/core/strain_triangle.h>

#include <random>

namespace sbd_cloth {
namespace {

constexpr StrainComponent kComponents[] = {StrainComponent::kStretchU, StrainComponent::kStretchV,
                                           StrainComponent::kShear};

StrainTriangleRest restTriangle(const Vec2& u0, const Vec2& u1, const Vec2& u2) {
  StrainTriangleRest rest;
  EXPECT_TRUE(makeStrainTriangleRest({0, 1, 2}, u0, u1, u2, &rest));
  return rest;
}

TEST(StrainTriangle, GradientsMatchFiniteDifferences) {
  std::mt19937 random(7);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  const StrainTriangleRest rest = restTriangle(Vec2(0, 0), Vec2(0.1, 0.01), Vec2(0.02, 0.08));
  for (int trial = 0; trial < 20; ++trial) {
    Vec3 x[3] = {Vec3(0, 0, 0), Vec3(0.1, 0, 0), Vec3(0, 0.1, 0)};
    for (Vec3& p : x) p += 0.1 * Vec3(jitter(random), jitter(random), jitter(random));
    for (bool normalized : {false, true}) {
      for (StrainComponent c : kComponents) {
        const TriangleConstraintEval eval =
            evaluateStrainConstraint(x[0], x[1], x[2], rest.inverse_q, c, normalized);
        ASSERT_TRUE(eval.valid);
        const double step = 1e-7;
        for (int k = 0; k < 3; ++k) {
          for (int axis = 0; axis < 3; ++axis) {
            Vec3 plus[3] = {x[0], x[1], x[2]};
            Vec3 minus[3] = {x[0], x[1], x[2]};
            plus[k][axis] += step;
            minus[k][axis] -= step;
            const double numeric =
                (evaluateStrainConstraint(plus[0], plus[1], plus[2], rest.inverse_q, c, normalized).value -
                 evaluateStrainConstraint(minus[0], minus[1], minus[2], rest.inverse_q, c, normalized)
                     .value) /
                (2 * step);
            EXPECT_NEAR(eval.gradient[k][axis], numeric, 1e-6 * std::max(1.0, std::abs(numeric)))
                << "component " << static_cast<int>(c) << " normalized " << normalized << " corner " << k;
          }
        }
      }
    }
  }
}

TEST(StrainTriangle, RestTriangleHasZeroStrainAndIsNotCorrected) {
  // A triangle at rest but rotated and translated in 3D: strain is invariant under rigid motion.
  const StrainTriangleRest rest = restTriangle(Vec2(0, 0), Vec2(0.2, 0), Vec2(0.05, 0.1));
  const Isometry3 pose = Eigen::Translation3d(1, 2, 3) * Eigen::AngleAxisd(0.7, Vec3(1, 2, 0.5).normalized());
  Vec3 x[3] = {pose * Vec3(0, 0, 0), pose * Vec3(0.2, 0, 0), pose * Vec3(0.05, 0.1, 0)};
  for (bool normalized : {false, true}) {
    for (StrainComponent c : kComponents) {
      EXPECT_NEAR(evaluateStrainConstraint(x[0], x[1], x[2], rest.inverse_q, c, normalized).value, 0.0,
                  1e-14);
    }
  }
  const Vec3 before[3] = {x[0], x[1], x[2]};
  Vec3* corners[3] = {&x[0], &x[1], &x[2]};
  const Vec3* previous[3] = {&before[0], &before[1], &before[2]};
  const double w[3] = {1.0, 2.0, 3.0};
  const bool normalized[3] = {false, false, false};
  XpbdCoefficients xpbd = {{1e-3, 1e-3, 1e-2}, {0.1, 0.1, 0.1}};
  double lambda[3] = {0, 0, 0};
  Vec3 impulse[3] = {Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
  solveStrainTriangle(corners, previous, w, rest.inverse_q, normalized, xpbd, lambda, impulse);
  for (int k = 0; k < 3; ++k) EXPECT_LT((x[k] - before[k]).norm(), 1e-14);
}

TEST(StrainTriangle, DegenerateRestTriangleIsRefused) {
  StrainTriangleRest rest;
  EXPECT_FALSE(makeStrainTriangleRest({0, 1, 2}, Vec2(0, 0), Vec2(1, 1), Vec2(2, 2), &rest));
}

TEST(GreenStrainBatch, MatchesTheReferenceKernelLaneByLane) {
  // kLanes disjoint triangles (vertices 0 .. 3 kLanes - 1), one held corner in each half of the lanes, with
  // and without damping, in a full batch and in one of five lanes (whose other triangles must not move).
  constexpr int kTriangles = kernel::kLanes;
  constexpr int kVertices = 3 * kTriangles;
  std::mt19937 random(11);
  std::uniform_real_distribution<double> jitter(-0.02, 0.02);
  std::vector<StrainTriangleRest> rest(kTriangles);
  std::vector<double> positions(3 * kVertices), previous(3 * kVertices), inverse_masses(kVertices, 50.0);
  const int held[2] = {4, 3 * (kTriangles - 2) + 2};  // corner 1 of triangle 1, corner 2 of the last but one
  for (int v : held) inverse_masses[v] = 0.0;
  for (int t = 0; t < kTriangles; ++t) {
    const Vec2 u1(0.1 + 0.01 * t, 0.0), u2(0.03, 0.09);
    makeStrainTriangleRest({3 * t, 3 * t + 1, 3 * t + 2}, Vec2(0, 0), u1, u2, &rest[t]);
    const Vec3 corners[3] = {Vec3(0, 0, t), Vec3(u1.x(), u1.y(), t), Vec3(u2.x(), u2.y(), t)};
    for (int k = 0; k < 3; ++k) {
      for (int axis = 0; axis < 3; ++axis) {
        previous[9 * t + 3 * k + axis] = corners[k][axis] + jitter(random);
        positions[9 * t + 3 * k + axis] = previous[9 * t + 3 * k + axis] + jitter(random);
      }
    }
  }
  const double h = 1.0 / 600.0;
  for (const int count : {kTriangles, 5}) {
    for (double beta : {0.0, 0.01}) {
      // Reference: one triangle at a time.
      std::vector<double> expected = positions;
      std::vector<Vec3> expected_impulse(kVertices, Vec3::Zero());
      const bool normalized[3] = {false, false, false};
      for (int t = 0; t < count; ++t) {
        Vec3 x[3], p[3];
        double w[3];
        for (int k = 0; k < 3; ++k) {
          x[k] = Eigen::Map<Vec3>(&expected[9 * t + 3 * k]);
          p[k] = Eigen::Map<Vec3>(&previous[9 * t + 3 * k]);
          w[k] = inverse_masses[3 * t + k];
        }
        Vec3* corners[3] = {&x[0], &x[1], &x[2]};
        const Vec3* previous_corners[3] = {&p[0], &p[1], &p[2]};
        XpbdCoefficients xpbd;
        for (int c = 0; c < 3; ++c) {
          const double alpha = (c < 2 ? 1e-4 : 1e-3) * rest[t].inverse_rest_area;
          xpbd.alpha_tilde[c] = alpha / (h * h);
          xpbd.gamma[c] = alpha * beta / h;
        }
        double lambda[3] = {0, 0, 0};
        Vec3 impulse[3] = {Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
        solveStrainTriangle(corners, previous_corners, w, rest[t].inverse_q, normalized, xpbd, lambda,
                            impulse);
        for (int k = 0; k < 3; ++k) {
          Eigen::Map<Vec3> solved(&expected[9 * t + 3 * k]);
          solved = x[k];
          expected_impulse[3 * t + k] = impulse[k];
        }
      }
      // Batched: all lanes at once.
      const StrainTriangleRest* members[kTriangles];
      for (int t = 0; t < kTriangles; ++t) members[t] = &rest[t];
      const GreenStrainBatch batch = makeGreenStrainBatch(members, count);
      const GreenStrainSubstep substep{1e-4 / (h * h), 1e-3 / (h * h), 1e-4 * beta / h, 1e-3 * beta / h};
      std::vector<double> actual = positions;
      std::vector<double> impulse(3 * kVertices, 0.0);
      BatchLambda lambda = {};
      if (beta > 0.0) {
        solveGreenStrainBatch<true>(batch, substep, actual.data(), previous.data(), inverse_masses.data(),
                                    lambda, impulse.data());
      } else {
        solveGreenStrainBatch<false>(batch, substep, actual.data(), previous.data(), inverse_masses.data(),
                                     lambda, impulse.data());
      }
      // The batch factors the gradients' norms (green_strain_batch.h), so it rounds differently.
      for (int i = 0; i < 3 * kVertices; ++i)
        EXPECT_NEAR(actual[i], expected[i], 1e-12)
            << "coordinate " << i << " beta " << beta << " lanes " << count;
      for (int v = 0; v < kVertices; ++v) {
        EXPECT_LT((Eigen::Map<Vec3>(&impulse[3 * v]) - expected_impulse[v]).norm(), 1e-9) << "vertex " << v;
      }
      // The batch moved the cloth (the test is not vacuous) but not the held corners; a held corner of a lane
      // in use received an impulse.
      EXPECT_GT(std::abs(actual[0] - positions[0]), 1e-6);
      EXPECT_GT(expected_impulse[held[0]].norm(), 0.0);
      for (int v : held)
        for (int axis = 0; axis < 3; ++axis) EXPECT_EQ(actual[3 * v + axis], positions[3 * v + axis]);
      // The last lanes' triangle in use moved (both halves of the lanes computed).
      EXPECT_GT(std::abs(actual[9 * (count - 1)] - positions[9 * (count - 1)]), 1e-6) << "lanes " << count;
    }
  }
}

// The area floor (green_strain_batch.h): a triangle sheared to 5 % of its rest area is lifted back to the
// floor's quarter by one projection, split by inverse mass with the held corner's share in its impulse; one
// above the floor is not touched by it. The strain constraints are switched off (infinite compliance) so
// that only the floor acts.
TEST(GreenStrainBatch, AreaFloorLiftsASquashedTriangleToAQuarterOfItsArea) {
  const Vec2 u0(0, 0), u1(0.1, 0), u2(0, 0.1);
  std::vector<StrainTriangleRest> rest(2);
  makeStrainTriangleRest({0, 1, 2}, u0, u1, u2, &rest[0]);
  makeStrainTriangleRest({3, 4, 5}, u0, u1, u2, &rest[1]);
  // Triangle 0 sheared flat: its third corner slid along the first edge to 5 % of the area; triangle 1 at
  // 50 %. Corner 0 of triangle 0 is held.
  const std::vector<double> start = {0, 0, 0, 0.1, 0, 0, 0.09, 0.005, 0, 0, 0, 1, 0.1, 0, 1, 0.05, 0.05, 1};
  std::vector<double> inverse_masses = {0.0, 50.0, 50.0, 50.0, 50.0, 50.0};
  auto areaRatio = [&](const std::vector<double>& x, int t) {
    const Vec3 a = Eigen::Map<const Vec3>(&x[9 * t]), b = Eigen::Map<const Vec3>(&x[9 * t + 3]),
               c = Eigen::Map<const Vec3>(&x[9 * t + 6]);
    return 0.5 * (b - a).cross(c - a).norm() / 0.005;
  };
  ASSERT_NEAR(areaRatio(start, 0), 0.05, 1e-12);
  ASSERT_NEAR(areaRatio(start, 1), 0.5, 1e-12);
  const StrainTriangleRest* members[2] = {&rest[0], &rest[1]};
  const GreenStrainBatch batch = makeGreenStrainBatch(members, 2);
  for (const double floor : {0.0, 0.25}) {
    const GreenStrainSubstep substep{1e300, 1e300, 0.0, 0.0, floor};
    std::vector<double> x = start, impulse(18, 0.0);
    BatchLambda lambda = {};
    solveGreenStrainBatch<false>(batch, substep, x.data(), start.data(), inverse_masses.data(), lambda,
                                 impulse.data());
    if (floor == 0.0) {
      EXPECT_NEAR(areaRatio(x, 0), 0.05, 1e-9);  // without the floor nothing resists the shear here
      continue;
    }
    // One linearised projection of |e1 x e2|, which is quadratic in the positions: close to the floor.
    EXPECT_NEAR(areaRatio(x, 0), 0.25, 0.01);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(x[i], start[i]) << "the held corner moved";
    EXPECT_GT(Eigen::Map<const Vec3>(&impulse[0]).norm(), 0.0);
    // The lift is along the triangle's plane (the normal's gradient lies in it), so z stays 0.
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(x[3 * k + 2], 0.0, 1e-15);
    // (The switched-off strain constraints still move it by about 1e-300.)
    for (int i = 9; i < 18; ++i) EXPECT_NEAR(x[i], start[i], 1e-12) << "triangle 1 is above the floor";
  }
}

}  // namespace
}  // namespace sbd_cloth
