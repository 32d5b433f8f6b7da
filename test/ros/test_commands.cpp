// Unit tests of the command layer (sbd_cloth/ros/commands.h) without ROS communication: prepareCommand()'s
// checks and their exact messages, selectVertices(), and ClothCommands applying commands to a real solver
// (a 3 x 3 grid; bending/pin_ring 0, so that a pin holds exactly its vertex).
#include <gtest/gtest.h>
#include <sbd_cloth/core/mesh.h>
#include <sbd_cloth/ros/commands.h>

#include <limits>
#include <map>
#include <string>
#include <vector>

namespace sbd_cloth {
namespace {

/// tf stand-in: frames with a known pose in the cloth frame "world".
struct FakeTf {
  std::map<std::string, Isometry3> frames;
  FrameLookup lookup() const {
    return [this](const std::string& frame) -> std::optional<Isometry3> {
      const auto it = frames.find(frame);
      if (it == frames.end()) return std::nullopt;
      return it->second;
    };
  }
};

Isometry3 translation(double x, double y, double z) {
  Isometry3 pose = Isometry3::Identity();
  pose.translation() = Vec3(x, y, z);
  return pose;
}

ClothCommand command(std::uint8_t action, std::vector<int32_t> vertices = {}) {
  ClothCommand c;
  c.action = action;
  c.vertices = std::move(vertices);
  return c;
}

std::string prepare(const ClothCommand& c, const FakeTf& tf, PreparedCommand* prepared = nullptr) {
  PreparedCommand scratch;
  return prepareCommand(c, 9, "world", tf.lookup(), prepared ? prepared : &scratch);
}

TEST(PrepareCommand, RefusesEachBadFieldWithItsMessage) {
  FakeTf tf;
  tf.frames["gripper"] = translation(0, 0, 1);
  EXPECT_EQ(prepare(command(0), tf),
            "unknown action 0: expected 1 (PIN), 2 (UNPIN), 3 (GRASP) or 4 (RELEASE)");
  EXPECT_EQ(prepare(command(5), tf),
            "unknown action 5: expected 1 (PIN), 2 (UNPIN), 3 (GRASP) or 4 (RELEASE)");
  EXPECT_EQ(prepare(command(ClothCommand::PIN, {1, 9}), tf),
            "vertex index 9 is out of range: the cloth has 9 vertices (0..8)");
  EXPECT_EQ(prepare(command(ClothCommand::UNPIN, {-3}), tf),
            "vertex index -3 is out of range: the cloth has 9 vertices (0..8)");
  ClothCommand c = command(ClothCommand::PIN);
  c.point.z = std::numeric_limits<double>::infinity();
  EXPECT_EQ(prepare(c, tf), "point (0, 0, inf) is not finite");
  c.point.z = 0.0;
  c.radius = -1.0;
  EXPECT_EQ(prepare(c, tf), "radius -1 is negative: expected >= 0 m (0 = the vertex nearest to point)");
  c.radius = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(prepare(c, tf), "radius nan is not finite");
  c.radius = 0.0;
  c.header.frame_id = "elsewhere";
  EXPECT_EQ(prepare(c, tf), "header.frame_id 'elsewhere' cannot be transformed to the cloth frame 'world'");

  ClothCommand grasp = command(ClothCommand::GRASP, {0});
  EXPECT_EQ(prepare(grasp, tf), "GRASP needs a grasp_id (a unique name for the new grasp)");
  grasp.grasp_id = "g";
  EXPECT_EQ(prepare(grasp, tf), "GRASP needs a follow_frame (the tf frame the grasped vertices follow)");
  grasp.follow_frame = "nowhere";
  EXPECT_EQ(prepare(grasp, tf),
            "unknown follow_frame 'nowhere': tf cannot transform it to the cloth frame 'world'");
  grasp.follow_frame = "gripper";
  EXPECT_EQ(prepare(grasp, tf), "");
}

TEST(PrepareCommand, TransformsThePointAndDeduplicatesVertices) {
  FakeTf tf;
  tf.frames["table"] = translation(1, 2, 3);
  ClothCommand c = command(ClothCommand::PIN);
  c.header.frame_id = "table";
  c.point.x = 0.5;
  c.radius = 0.25;
  PreparedCommand prepared;
  ASSERT_EQ(prepare(c, tf, &prepared), "");
  EXPECT_TRUE(prepared.point.isApprox(Vec3(1.5, 2, 3)));
  EXPECT_EQ(prepared.radius, 0.25);
  ASSERT_EQ(prepare(command(ClothCommand::PIN, {3, 1, 3}), tf, &prepared), "");
  EXPECT_EQ(prepared.vertices, (std::vector<VertexIndex>{3, 1}));
}

TEST(SelectVertices, NearestWithinRadiusOrNone) {
  const std::vector<Vec3> positions = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0)};
  PreparedCommand c;
  c.action = ClothCommand::PIN;
  c.point = Vec3(0.9, 0.1, 0);
  std::string error;
  EXPECT_EQ(selectVertices(c, positions, "world", &error), (std::vector<VertexIndex>{1}));
  EXPECT_EQ(error, "");
  c.radius = 1.2;
  EXPECT_EQ(selectVertices(c, positions, "world", &error), (std::vector<VertexIndex>{0, 1, 2}));
  c.point = Vec3(5, 5, 5);
  c.radius = 0.5;
  EXPECT_TRUE(selectVertices(c, positions, "world", &error).empty());
  EXPECT_EQ(error, "no vertex within radius 0.5 m of point (5, 5, 5) (in the cloth frame 'world')");
  c.vertices = {2, 0};
  EXPECT_EQ(selectVertices(c, positions, "world", &error), (std::vector<VertexIndex>{0, 2}));
}

class ClothCommandsTest : public ::testing::Test {
 protected:
  ClothCommandsTest() : solver_(mesh(), options()), commands_(&solver_, "world") {
    tf_.frames["gripper"] = translation(0.5, 0, 1);
  }
  static ClothMesh mesh() {
    GridSpec grid;
    grid.nx = grid.ny = 3;
    return makeGridMesh(grid);
  }
  static SolverOptions options() {
    SolverOptions o;
    o.bending.pin_ring = 0;
    return o;
  }
  CommandResult apply(const ClothCommand& c) {
    PreparedCommand prepared;
    const std::string error = prepareCommand(c, 9, "world", tf_.lookup(), &prepared);
    EXPECT_EQ(error, "");
    return commands_.apply(prepared, tf_.lookup());
  }
  static ClothCommand grasp(const std::string& id, std::vector<int32_t> vertices) {
    ClothCommand c = command(ClothCommand::GRASP, std::move(vertices));
    c.grasp_id = id;
    c.follow_frame = "gripper";
    return c;
  }

  FakeTf tf_;
  ClothSolver solver_;
  ClothCommands commands_;
};

TEST_F(ClothCommandsTest, PinUnpinReportWhatChanged) {
  CommandResult r = apply(command(ClothCommand::PIN, {4, 2}));
  EXPECT_TRUE(r.success);
  EXPECT_EQ(r.message, "pinned 2 vertices");
  EXPECT_EQ(r.vertices, (std::vector<VertexIndex>{2, 4}));
  r = apply(command(ClothCommand::PIN, {4}));
  EXPECT_TRUE(r.success);
  EXPECT_EQ(r.message, "the selected vertices were already pinned");
  EXPECT_TRUE(r.vertices.empty());
  r = apply(command(ClothCommand::UNPIN, {4, 5}));
  EXPECT_TRUE(r.success);
  EXPECT_EQ(r.message, "freed 1 vertex");
  EXPECT_EQ(r.vertices, (std::vector<VertexIndex>{4}));
  EXPECT_EQ(solver_.pinnedVertices(), (std::vector<VertexIndex>{2}));
}

TEST_F(ClothCommandsTest, GraspConflictsAreRefusedAndChangeNothing) {
  ASSERT_TRUE(apply(command(ClothCommand::PIN, {0})).success);
  CommandResult r = apply(grasp("a", {0, 1}));
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.message, "vertex 0 is pinned; UNPIN it before GRASP");
  r = apply(grasp("a", {1, 2}));
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_EQ(r.message, "grasp 'a' holds 2 vertices, following 'gripper'");
  EXPECT_EQ(r.vertices, (std::vector<VertexIndex>{1, 2}));
  EXPECT_EQ(apply(grasp("a", {5})).message,
            "grasp_id 'a' is already in use; RELEASE it first or choose another name");
  EXPECT_EQ(apply(grasp("b", {2, 5})).message, "vertex 2 is already held by grasp 'a'");
  EXPECT_EQ(apply(command(ClothCommand::PIN, {5, 1})).message,
            "vertex 1 is held by grasp 'a'; RELEASE it before PIN");
  EXPECT_EQ(apply(command(ClothCommand::UNPIN, {1})).message,
            "vertex 1 is held by grasp 'a', not by a pin; RELEASE it instead");
  EXPECT_EQ(solver_.pinnedVertices(), (std::vector<VertexIndex>{0}));
  ASSERT_EQ(commands_.grasps().size(), 1u);
  EXPECT_EQ(commands_.graspedVertices(), (std::vector<VertexIndex>{1, 2}));

  ClothCommand release = command(ClothCommand::RELEASE);
  release.grasp_id = "b";
  r = apply(release);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.message, "unknown grasp_id 'b' to RELEASE (active grasps: 'a')");
  ASSERT_TRUE(apply(grasp("b", {5})).success);
  release.grasp_id = "";
  r = apply(release);
  EXPECT_TRUE(r.success);
  EXPECT_EQ(r.message, "released 2 grasps (3 vertices)");
  EXPECT_EQ(r.vertices, (std::vector<VertexIndex>{1, 2, 5}));
  EXPECT_TRUE(commands_.grasps().empty());
  EXPECT_EQ(apply(release).message, "no grasp to release");
}

TEST_F(ClothCommandsTest, GraspKeepsTheOffsetInTheFrameAndResetRestores) {
  const std::vector<Vec3> rest = solver_.positions();
  ASSERT_TRUE(apply(grasp("g", {8})).success);
  solver_.setGroupTarget(commands_.grasps()[0].group, translation(0.6, 0, 1));  // the frame moved 0.1 m in x
  solver_.step(1.0 / 60);
  EXPECT_TRUE(solver_.positions()[8].isApprox(rest[8] + Vec3(0.1, 0, 0), 1e-12));
  ASSERT_TRUE(apply(command(ClothCommand::PIN, {3})).success);
  commands_.reset(rest, {0});
  EXPECT_TRUE(commands_.grasps().empty());
  EXPECT_EQ(solver_.pinnedVertices(), (std::vector<VertexIndex>{0}));
  EXPECT_EQ(solver_.positions(), rest);
}

}  // namespace
}  // namespace sbd_cloth
