// Moving obstacles and triangle-mesh obstacles (issue 14): pose targets interpolated across substeps, friction
// relative to the moving surface (push, carry, pinch), contact forces, the mesh tree against brute force, the
// mesh file loader.
#include <gtest/gtest.h>
#include <sbd_cloth/core/cloth_solver.h>
#include <sbd_cloth/core/obstacle_mesh.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>

namespace sbd_cloth {
namespace {

constexpr double kStep = 1.0 / 60.0;

Isometry3 translation(const Vec3& t) {
  Isometry3 pose = Isometry3::Identity();
  pose.translation() = t;
  return pose;
}

Vec3 centroid(const std::vector<Vec3>& positions) {
  Vec3 sum = Vec3::Zero();
  for (const Vec3& p : positions) sum += p;
  return sum / static_cast<double>(positions.size());
}

/// A cloth of 0.3 m x 0.3 m (11 x 11) lying at rest on the plane z = 0.
std::unique_ptr<ClothSolver> clothOnTable(double friction) {
  GridSpec spec;
  spec.width = spec.height = 0.3;
  spec.nx = spec.ny = 11;
  SolverOptions options;
  spec.origin = Vec3(-0.15, -0.15, options.collision_thickness);
  auto solver = std::make_unique<ClothSolver>(makeGridMesh(spec), options);
  solver->setObstacles({Obstacle::plane(Vec3::Zero(), Vec3::UnitZ(), friction)});
  for (int s = 0; s < 30; ++s) solver->step(kStep);
  return solver;
}

TEST(MovingObstacles, ASlidingTrayCarriesTheClothByFriction) {
  auto solver = clothOnTable(0.8);
  const Vec3 start = centroid(solver->positions());
  // 0.2 m along x in 1 s (smooth start and stop), then 0.5 s at rest.
  for (int s = 1; s <= 90; ++s) {
    const double t = std::min(1.0, s * kStep);
    const double x = 0.2 * (0.5 - 0.5 * std::cos(M_PI * t));
    solver->setObstacleTarget(0, translation(Vec3(x, 0, 0)));
    solver->step(kStep);
  }
  const Vec3 moved = centroid(solver->positions()) - start;
  EXPECT_NEAR(moved.x(), 0.2, 0.005);
  EXPECT_NEAR(moved.y(), 0.0, 0.001);
  // The table ended where its target was.
  EXPECT_NEAR(solver->obstacles()[0].pose.translation().x(), 0.2, 1e-12);
}

TEST(MovingObstacles, WithoutFrictionTheTraySlidesAwayUnderTheCloth) {
  auto solver = clothOnTable(0.0);
  const Vec3 start = centroid(solver->positions());
  for (int s = 1; s <= 60; ++s) {
    solver->setObstacleTarget(0, translation(Vec3(0.2 * s / 60.0, 0, 0)));
    solver->step(kStep);
  }
  EXPECT_LT(std::abs(centroid(solver->positions()).x() - start.x()), 0.005);
}

/// A 4 cm x 4 cm x 4 cm box resting on the table at x = -0.2 m (obstacle 1), beside the lying cloth.
const Vec3 kPusherHalf(0.02, 0.02, 0.02);
const Vec3 kPusherStart(-0.2, 0.0, 0.02);

std::unique_ptr<ClothSolver> clothOnTableWithPusher() {
  auto solver = clothOnTable(0.3);
  std::vector<Obstacle> obstacles = solver->obstacles();
  obstacles.push_back(Obstacle::box(translation(kPusherStart), kPusherHalf, 0.3));
  solver->setObstacles(obstacles);
  return solver;
}

/// Sweeps the pusher 0.3 m along +x through the middle of the cloth in `ticks` steps; returns the
/// vertex-steps with a vertex under it (in its footprint, below its top face).
int sweepPusher(ClothSolver* solver, int ticks) {
  int under = 0;
  for (int s = 1; s <= ticks; ++s) {
    solver->setObstacleTarget(1, translation(kPusherStart + Vec3(0.3 * s / ticks, 0, 0)));
    solver->step(kStep);
    const Vec3 center = solver->obstacles()[1].pose.translation();
    for (const Vec3& p : solver->positions()) {
      if (std::abs(p.x() - center.x()) < kPusherHalf.x() && std::abs(p.y() - center.y()) < kPusherHalf.y() &&
          p.z() < center.z() + kPusherHalf.z()) {
        ++under;
      }
    }
  }
  return under;
}

TEST(MovingObstacles, ABoxSweptAcrossALyingClothPushesItAndNothingEndsInside) {
  auto solver = clothOnTableWithPusher();
  const std::vector<Vec3> before = solver->positions();
  // 2 s: 0.15 m/s. The box rests on the table, so the cloth can only be pushed ahead of it: no vertex slips
  // under its front face (one did before the contact left a box through the face the vertex came from: it sat
  // on the bottom face, squeezed between the table and the box, at a distance of +-1e-6 m from being inside).
  EXPECT_EQ(sweepPusher(solver.get(), 120), 0);
  const Obstacle& box = solver->obstacles()[1];
  int pushed = 0;
  for (std::size_t v = 0; v < before.size(); ++v) {
    Vec3 normal;
    EXPECT_GE(signedDistance(box, solver->positions()[v], &normal), 0.0) << "vertex " << v;
    if (std::abs(before[v].y()) < 0.015 && before[v].x() < 0.08) {
      // In the box's path: moved along +x, at least to the box's back face minus the cloth's compression.
      EXPECT_GT(solver->positions()[v].x() - before[v].x(), 0.02) << "vertex " << v;
      ++pushed;
    }
  }
  EXPECT_GT(pushed, 5);
  // The push is felt: the box's force report points against its motion at the end of the sweep... the cloth
  // resists being pushed (force of the cloth on the box along -x).
  EXPECT_LT(solver->obstacleForce(1).x(), 0.0);
}

TEST(MovingObstacles, ABoxSweptFastAcrossALyingClothPushesItAhead) {
  // The same box swept 0.3 m in 0.25 s (1.2 m/s, 2 mm a substep): the table's and the box's contacts at right
  // angles act in full, so the cloth's edge keeps up with the front face instead of falling behind it by more
  // than its height above the table and leaving through the bottom face.
  auto solver = clothOnTableWithPusher();
  EXPECT_EQ(sweepPusher(solver.get(), 15), 0);
  for (int s = 0; s < 30; ++s) solver->step(kStep);  // at rest at the end pose
  const Obstacle& box = solver->obstacles()[1];
  for (std::size_t v = 0; v < solver->positions().size(); ++v) {
    Vec3 normal;
    EXPECT_GE(signedDistance(box, solver->positions()[v], &normal),
              0.5 * solver->options().collision_thickness)
        << "vertex " << v;
  }
}

TEST(MovingObstacles, TheTableCarriesTheClothWeight) {
  auto solver = clothOnTable(0.5);
  for (int s = 0; s < 60; ++s) solver->step(kStep);
  const Vec3 weight = solver->totalMass() * solver->options().gravity;
  EXPECT_NEAR(solver->obstacleForce(0).z(), weight.z(), 0.02 * std::abs(weight.z()));
  EXPECT_NEAR(solver->obstacleForce(0).x(), 0.0, 1e-6);
}

TEST(MovingObstacles, ADisabledObstacleTouchesNothingAndPlaceDoesNotSweep) {
  auto solver = clothOnTable(0.8);
  solver->setObstacleEnabled(0, false);
  solver->step(kStep);
  solver->step(kStep);
  EXPECT_LT(solver->positions()[0].z(), solver->options().collision_thickness - 1e-4);  // falling through
  // Placed far away at once: it drags nothing on its way.
  auto other = clothOnTable(0.8);
  const Vec3 start = centroid(other->positions());
  other->placeObstacle(0, translation(Vec3(1.0, 0, 0)));
  other->step(kStep);
  EXPECT_NEAR(centroid(other->positions()).x(), start.x(), 1e-9);
  EXPECT_THROW(other->setObstacleTarget(3, Isometry3::Identity()), std::invalid_argument);
}

/// Two box fingers (5 mm thick plates) closing on the top strip of a hanging cloth, then lifted 0.2 m.
struct PinchResult {
  double slip;          // how far the cloth's top row slid down relative to the fingers, m
  double final_drop;    // how far the cloth's top row is below the fingers' height at the end, m
  Vec3 finger_force;    // force of the cloth on finger 0 at the end, N
};

PinchResult pinch(double friction) {
  GridSpec spec;
  spec.width = spec.height = 0.2;
  spec.nx = spec.ny = 11;
  spec.plane = GridPlane::kXZ;
  spec.origin = Vec3(-0.1, 0.0, 1.0);  // an xz grid hangs down from its origin: the top row is row 0
  SolverOptions options;
  ClothSolver solver(makeGridMesh(spec), options);
  const int top_left = 0, top_right = 10;
  solver.pin(top_left);
  solver.pin(top_right);
  // Finger plates: 0.24 m wide along x, 4 cm tall, 5 mm thick along y, starting 2 cm either side of the cloth.
  const Vec3 half(0.12, 0.0025, 0.02);
  const double z = 0.97;  // the plates span z 0.95 .. 0.99: rows 1 and 2 between them, row 0 above
  // The final gap between the plates' inner faces: thinner than 2 x thickness (1 cm), so the cloth between
  // them is squeezed, and wider than the thickness (5 mm): a frictionless cloth above a narrower gap rests on
  // the plates' two top edges, whose contacts push it up together (ObstacleContacts::resolve()).
  const double gap = 0.006;
  auto fingerPose = [&](int side, double opening, double lift) {
    return translation(Vec3(0.0, side * (0.5 * opening + half.y()), z + lift));
  };
  solver.setObstacles({Obstacle::box(fingerPose(-1, 0.04, 0), half, friction),
                       Obstacle::box(fingerPose(1, 0.04, 0), half, friction)});
  for (int s = 0; s < 30; ++s) solver.step(kStep);
  // Close in 0.5 s.
  for (int s = 1; s <= 30; ++s) {
    const double opening = 0.04 + (gap - 0.04) * s / 30.0;
    solver.setObstacleTarget(0, fingerPose(-1, opening, 0));
    solver.setObstacleTarget(1, fingerPose(1, opening, 0));
    solver.step(kStep);
  }
  solver.unpin(top_left);
  solver.unpin(top_right);
  auto topRowZ = [&solver]() {
    double sum = 0.0;
    for (int i = 0; i < 11; ++i) sum += solver.positions()[i].z();
    return sum / 11.0;
  };
  const double start_offset = topRowZ() - z;
  // Lift 0.2 m in 1 s, hold 1 s: 2 s in all.
  for (int s = 1; s <= 120; ++s) {
    const double lift = 0.2 * std::min(1.0, s / 60.0);
    solver.setObstacleTarget(0, fingerPose(-1, gap, lift));
    solver.setObstacleTarget(1, fingerPose(1, gap, lift));
    solver.step(kStep);
  }
  const double end_offset = topRowZ() - (z + 0.2);
  return PinchResult{start_offset - end_offset, -end_offset, solver.obstacleForce(0)};
}

TEST(MovingObstacles, TwoFingersHoldAHangingClothByFrictionAlone) {
  const PinchResult held = pinch(0.8);
  EXPECT_LT(held.slip, 0.01);
  // The fingers squeeze (finger 0 at -y is pushed towards -y by the cloth) and carry the weight (down).
  EXPECT_LT(held.finger_force.y(), 0.0);
  EXPECT_LT(held.finger_force.z(), 0.0);
  const PinchResult slipped = pinch(0.0);
  EXPECT_GT(slipped.final_drop, 0.3);  // fell out and away
}

// --- triangle meshes -------------------------------------------------------------------------------------------

/// A UV sphere of `rings` x `segments` quads (2 triangles each, outward counter-clockwise).
std::shared_ptr<const TriangleMeshShape> uvSphere(double radius, int rings, int segments) {
  std::vector<Vec3> vertices;
  std::vector<Triangle> triangles;
  for (int r = 0; r <= rings; ++r) {
    const double theta = M_PI * r / rings;
    for (int s = 0; s < segments; ++s) {
      const double phi = 2.0 * M_PI * s / segments;
      vertices.emplace_back(radius * std::sin(theta) * std::cos(phi), radius * std::sin(theta) * std::sin(phi),
                            radius * std::cos(theta));
    }
  }
  auto index = [segments](int r, int s) { return r * segments + (s % segments); };
  for (int r = 0; r < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      triangles.push_back({index(r, s), index(r + 1, s), index(r + 1, s + 1)});
      triangles.push_back({index(r, s), index(r + 1, s + 1), index(r, s + 1)});
    }
  }
  return std::make_shared<const TriangleMeshShape>(vertices, triangles);
}

TEST(MeshObstacles, TreeQueriesAgreeWithTheRoundSphere) {
  const auto sphere = uvSphere(0.3, 40, 80);  // 6400 triangles, some degenerate at the poles (dropped)
  std::mt19937 random(7);
  std::uniform_real_distribution<double> coordinate(-0.5, 0.5);
  for (int k = 0; k < 300; ++k) {
    const Vec3 p(coordinate(random), coordinate(random), coordinate(random));
    double distance;
    Vec3 normal;
    ASSERT_TRUE(sphere->closest(p, 1e300, &distance, &normal));
    const double exact = p.norm() - 0.3;
    // The polygonal sphere lies inside the round one, by at most r (1 - cos(pi / 80)) ~ 0.23 mm on the faces.
    EXPECT_NEAR(distance, exact, 5e-4) << formatVec(p);
    EXPECT_GT(normal.dot(p.normalized()), 0.99) << formatVec(p);
    // Bounded queries: found exactly when within the radius.
    double bounded;
    Vec3 n2;
    const bool found = sphere->closest(p, 0.05, &bounded, &n2);
    EXPECT_EQ(found, std::abs(distance) <= 0.05) << formatVec(p);
    if (found) {
      EXPECT_DOUBLE_EQ(bounded, distance);
    }
  }
}

TEST(MeshObstacles, ABoxMeshHasTheBoxDistances) {
  // The 12 triangles of a 0.2 x 0.4 x 0.6 box (outward counter-clockwise).
  const Vec3 h(0.1, 0.2, 0.3);
  std::vector<Vec3> v;
  for (int i = 0; i < 8; ++i) v.emplace_back((i & 1 ? 1 : -1) * h.x(), (i & 2 ? 1 : -1) * h.y(), (i & 4 ? 1 : -1) * h.z());
  const std::vector<Triangle> t = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                                   {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  auto mesh = std::make_shared<const TriangleMeshShape>(v, t);
  Isometry3 pose = translation(Vec3(0.5, -0.2, 1.0));
  pose.linear() = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const Obstacle as_mesh = Obstacle::triangleMesh(pose, mesh);
  const Obstacle as_box = Obstacle::box(pose, h);
  std::mt19937 random(3);
  std::uniform_real_distribution<double> coordinate(-0.6, 0.6);
  for (int k = 0; k < 500; ++k) {
    const Vec3 p = pose * Vec3(coordinate(random), coordinate(random), coordinate(random));
    Vec3 n_mesh, n_box;
    const double d_mesh = signedDistance(as_mesh, p, &n_mesh);
    const double d_box = signedDistance(as_box, p, &n_box);
    EXPECT_NEAR(d_mesh, d_box, 1e-9) << formatVec(p);
    EXPECT_GT(n_mesh.dot(n_box), 0.999) << formatVec(p);
  }
}

TEST(MeshObstacles, AClothDropsOntoAMeshSphereAndStaysOutside) {
  GridSpec spec;
  spec.nx = spec.ny = 16;
  spec.origin = Vec3(-0.5, -0.5, 0.4);
  ClothSolver solver(makeGridMesh(spec), SolverOptions());
  const Obstacle ball = Obstacle::triangleMesh(Isometry3::Identity(), uvSphere(0.3, 24, 48));
  solver.setObstacles({ball});
  for (int s = 0; s < 90; ++s) solver.step(kStep);
  Vec3 normal;
  for (const Vec3& p : solver.positions())
    EXPECT_GE(signedDistance(ball, p, &normal), solver.options().collision_thickness - 1e-6);
  EXPECT_NEAR(solver.positions()[8 * 16 + 8].z(), 0.3 + solver.options().collision_thickness, 0.01);
}

TEST(MeshObstacles, FilesLoadThroughAssimpAndErrorsNameThem) {
  const std::string path = ::testing::TempDir() + "sbd_cloth_cube.obj";
  {
    std::ofstream out(path);
    out << "v -1 -1 -1\nv 1 -1 -1\nv -1 1 -1\nv 1 1 -1\nv -1 -1 1\nv 1 -1 1\nv -1 1 1\nv 1 1 1\n"
           "f 1 3 2\nf 2 3 4\nf 5 6 7\nf 6 8 7\nf 1 2 5\nf 2 6 5\nf 3 7 4\nf 4 7 8\nf 1 5 3\nf 3 5 7\n"
           "f 2 4 6\nf 4 8 6\n";
  }
  const auto cube = loadTriangleMeshFile(path, Vec3(0.1, 0.2, 0.3));
  EXPECT_EQ(cube->triangleCount(), 12u);
  EXPECT_NEAR(cube->boundsMax().z(), 0.3, 1e-12);
  double distance;
  Vec3 normal;
  ASSERT_TRUE(cube->closest(Vec3(0, 0, 0.5), 1.0, &distance, &normal));
  EXPECT_NEAR(distance, 0.2, 1e-12);
  std::remove(path.c_str());
  try {
    loadTriangleMeshFile("/no/such/dir/finger.stl", Vec3::Ones());
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/no/such/dir/finger.stl: cannot read this mesh file"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(loadTriangleMeshFile(path, Vec3(1, 0, 1)), std::runtime_error);
}

}  // namespace
}  // namespace sbd_cloth
