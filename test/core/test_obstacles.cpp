// Signed distances and contact resolution of the collision primitives.
#include <gtest/gtest.h>
#include <sbd_cloth/core/obstacles.h>

#include <string>
#include <vector>

namespace sbd_cloth {
namespace {

TEST(Obstacles, SignedDistancesAndNormals) {
  Vec3 normal;
  const Obstacle table = Obstacle::plane(Vec3(0, 0, 0.7), Vec3::UnitZ());
  EXPECT_NEAR(signedDistance(table, Vec3(3, -2, 1.0), &normal), 0.3, 1e-12);
  EXPECT_TRUE(normal.isApprox(Vec3::UnitZ()));

  const Obstacle ball = Obstacle::sphere(Vec3(1, 0, 0), 0.5);
  EXPECT_NEAR(signedDistance(ball, Vec3(1, 0, 2), &normal), 1.5, 1e-12);
  EXPECT_NEAR(signedDistance(ball, Vec3(1.2, 0, 0), &normal), -0.3, 1e-12);
  EXPECT_TRUE(normal.isApprox(Vec3::UnitX()));

  // A box turned 90 degrees about z: its 0.1 m half extent along local x lies along world y.
  const Isometry3 turned(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()));
  const Obstacle box = Obstacle::box(turned, Vec3(0.1, 0.2, 0.3));
  EXPECT_NEAR(signedDistance(box, Vec3(0, 0.5, 0), &normal), 0.4, 1e-12);
  EXPECT_TRUE(normal.isApprox(Vec3::UnitY()));
  EXPECT_NEAR(signedDistance(box, Vec3(0.5, 0, 0), &normal), 0.3, 1e-12);
  EXPECT_NEAR(signedDistance(box, Vec3(0, 0, 0.25), &normal), -0.05, 1e-12);  // inside, nearest face is +z
  EXPECT_TRUE(normal.isApprox(Vec3::UnitZ()));
  EXPECT_NEAR(signedDistance(box, Vec3(0.3, 0.2, 0.3), &normal), std::sqrt(0.1 * 0.1 + 0.1 * 0.1),
              1e-12);  // edge

  // A capsule along world x (pose z turned onto x), half length 0.5, radius 0.1.
  const Isometry3 along_x(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitY()));
  const Obstacle capsule = Obstacle::capsule(along_x, 0.5, 0.1);
  EXPECT_NEAR(signedDistance(capsule, Vec3(0.3, 0, 0.5), &normal), 0.4, 1e-12);
  EXPECT_NEAR(signedDistance(capsule, Vec3(0.9, 0, 0), &normal), 0.3, 1e-12);
  EXPECT_TRUE(normal.isApprox(Vec3::UnitX()));
}

TEST(Obstacles, APointInsideABoxLeavesThroughTheFaceItCameThrough) {
  // A 4 cm cube at the origin; p is 8 mm behind its -x face and 3 mm above its bottom face.
  const Obstacle box = Obstacle::box(Isometry3::Identity(), Vec3::Constant(0.02));
  const Vec3 p(-0.012, 0.0, -0.017);
  Vec3 normal;
  EXPECT_NEAR(signedDistance(box, p, &normal), -0.003, 1e-12);  // the nearest face: the bottom
  EXPECT_TRUE(normal.isApprox(-Vec3::UnitZ()));
  // It came from in front of the -x face: it leaves through that face, 8 mm away.
  EXPECT_NEAR(contactDistance(box, p, Vec3(-0.025, 0.0, -0.017), &normal), -0.008, 1e-12);
  EXPECT_TRUE(normal.isApprox(-Vec3::UnitX()));
  // It was inside already, 4 mm behind the -x face (nearer the bottom, 3 mm): the face a ray back along its
  // motion (-x) leaves by, still the -x face.
  EXPECT_NEAR(contactDistance(box, p, Vec3(-0.016, 0.0, -0.017), &normal), -0.008, 1e-12);
  EXPECT_TRUE(normal.isApprox(-Vec3::UnitX()));
  // Outside, the distance does not depend on where the point came from.
  EXPECT_NEAR(contactDistance(box, Vec3(-0.022, 0, 0), Vec3(0.5, 0, 0), &normal), 0.002, 1e-12);
  EXPECT_TRUE(normal.isApprox(-Vec3::UnitX()));

  // A cylinder along z, radius 0.05, half length 0.02: p is 4 mm below its top cap and 10 mm inside its side.
  const Obstacle cylinder = Obstacle::cylinder(Isometry3::Identity(), 0.02, 0.05);
  const Vec3 q(0.04, 0.0, 0.016);
  EXPECT_NEAR(signedDistance(cylinder, q, &normal), -0.004, 1e-12);
  EXPECT_TRUE(normal.isApprox(Vec3::UnitZ()));
  EXPECT_NEAR(contactDistance(cylinder, q, Vec3(0.06, 0.0, 0.016), &normal), -0.01, 1e-12);  // from the side
  EXPECT_TRUE(normal.isApprox(Vec3::UnitX()));
  EXPECT_NEAR(contactDistance(cylinder, q, Vec3(0.04, 0.0, -0.03), &normal), -0.036, 1e-12);  // from below
  EXPECT_TRUE(normal.isApprox(-Vec3::UnitZ()));
}

TEST(Obstacles, ValidateRejectsBadShapes) {
  EXPECT_EQ(Obstacle::sphere(Vec3::Zero(), 0.0).validate(), "sphere radius must be > 0");
  EXPECT_EQ(Obstacle::box(Isometry3::Identity(), Vec3(1, 0, 1)).validate(),
            "box half extents must all be > 0");
  EXPECT_EQ(Obstacle::plane(Vec3::Zero(), Vec3::UnitZ(), -0.1).validate(),
            "friction must be a finite number >= 0");
  EXPECT_EQ(Obstacle::capsule(Isometry3::Identity(), 0.2, 0.05).validate(), "");
}

TEST(Obstacles, ContactPushesOutAndFrictionHolds) {
  const Obstacle table = Obstacle::plane(Vec3::Zero(), Vec3::UnitZ(), 0.5);
  // Moved 1 mm into the table and 0.2 mm sideways: inside the friction cone, so it sticks.
  Vec3 position(0.0002, 0, -0.001);
  EXPECT_TRUE(resolveContact(table, 0.0, Vec3::Zero(), &position));
  EXPECT_LT((position - Vec3::Zero()).norm(), 1e-15);
  // 1 mm sideways: outside the cone, it slides by 1 mm - 0.5 * 1 mm.
  position = Vec3(0.001, 0, -0.001);
  EXPECT_TRUE(resolveContact(table, 0.0, Vec3::Zero(), &position));
  EXPECT_NEAR(position.x(), 0.0005, 1e-15);
  EXPECT_NEAR(position.z(), 0.0, 1e-15);
  // Above the surface plus thickness: untouched.
  position = Vec3(0, 0, 0.01);
  EXPECT_FALSE(resolveContact(table, 0.005, Vec3::Zero(), &position));
  EXPECT_EQ(position, Vec3(0, 0, 0.01));
}

// ObstacleContacts leaves an obstacle out of a substep when the free vertices' bounding box is farther than
// the thickness from it (its half-space, or its bounding sphere): a vertex 1 um inside the contact band is
// still pushed out to the band's edge, with the other vertices a metre away, and one 1 um outside it is not
// moved.
TEST(Obstacles, AVertexJustInsideTheContactBandIsPushedOutAndOneJustOutsideIsNot) {
  constexpr double kThickness = 0.005;
  Obstacle tilted_floor = Obstacle::plane(Vec3(0, 0, 0.1), Vec3(0.3, 0, 1).normalized(), 0.0);
  tilted_floor.padding = 0.01;
  const Obstacle sphere = Obstacle::sphere(Vec3(2, 0, 0), 0.2, 0.0);
  Isometry3 capsule_pose = Isometry3::Identity();
  capsule_pose.translation() = Vec3(-1, 1, 0.5);
  capsule_pose.linear() = Eigen::AngleAxisd(0.7, Vec3::UnitX()).toRotationMatrix();
  const Obstacle capsule = Obstacle::capsule(capsule_pose, 0.3, 0.05, 0.0);
  for (const Obstacle& obstacle : {tilted_floor, sphere, capsule}) {
    Vec3 normal;
    // A point on the surface (padding included) and the outward normal there.
    const Vec3 probe = obstacle.pose.translation() + Vec3(0.03, 0.02, 1.0);
    const double probe_distance = signedDistance(obstacle, probe, &normal, 10.0);
    const Vec3 surface = probe - probe_distance * normal;
    for (const double offset : {-1e-6, 1e-6}) {
      ObstacleContacts contacts;
      contacts.set({obstacle});
      contacts.beginSubstep(1.0);
      std::vector<Vec3> x = {surface + (kThickness + offset) * normal, surface + 1.0 * normal,
                             surface + 1.0 * normal + Vec3(0.5, 0.5, 0.5)};
      const std::vector<Vec3> previous = x;
      const std::vector<double> masses(x.size(), 1.0), inverse_masses(x.size(), 1.0);
      contacts.resolve(kThickness, masses, inverse_masses, previous, &x);
      Vec3 unused;
      const std::string label = "obstacle type " + std::to_string(static_cast<int>(obstacle.shape)) +
                                ", vertex " + std::to_string(offset) + " m from the band's edge";
      if (offset < 0.0) {
        EXPECT_NEAR(signedDistance(obstacle, x[0], &unused, 10.0), kThickness, 1e-12) << label;
      } else {
        EXPECT_EQ(x[0], previous[0]) << label;
      }
      EXPECT_EQ(x[1], previous[1]) << label;
      EXPECT_EQ(x[2], previous[2]) << label;
    }
  }
}

}  // namespace
}  // namespace sbd_cloth
