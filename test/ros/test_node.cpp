// rostest fixtures for the running sbd_cloth node (started by the .test file through launch/cloth.launch with
// a scenario YAML): its ~state and ~markers, the ~command service and topic, ~reset, and grasps that follow a
// tf frame broadcast by this test. Every wait is bounded (kTimeout or less) and polls; there is no fixed
// sleep. Each .test file selects its fixture with --gtest_filter:
//   node_rates.test     RatesTest.*     (rates.yaml)
//   node_commands.test  CommandsTest.*  (commands.yaml)
//   node_grasp.test     GraspTest.*     (grasp.yaml)
//   node_sim_time.test  SimTimeTest.*   (rates.yaml with /use_sim_time; this test publishes /clock)
// Scenario facts the tests need come from this test node's private parameters, set in the .test file.
#include <dynamic_reconfigure/DoubleParameter.h>
#include <dynamic_reconfigure/Reconfigure.h>
#include <geometry_msgs/TransformStamped.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <rosgraph_msgs/Log.h>
#include <sbd_cloth/ClothCommand.h>
#include <sbd_cloth/ClothState.h>
#include <sbd_cloth/Command.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace {

using sbd_cloth::ClothCommand;
using sbd_cloth::ClothState;

/// Upper bound of every wait, s of wall time.
constexpr double kTimeout = 20.0;

double distance(const geometry_msgs::Point& a, const geometry_msgs::Point& b) {
  return std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) + (a.z - b.z) * (a.z - b.z));
}

bool contains(const std::vector<int32_t>& list, int32_t v) {
  return std::find(list.begin(), list.end(), v) != list.end();
}

/// Tick number of a state (sim_time is an exact multiple of 1 / rate).
long tickOf(const ClothState& state, double rate) { return std::lround(state.sim_time * rate); }

class NodeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ros::NodeHandle private_nh("~");
    private_nh.param("rate", rate_, 60.0);
    state_sub_ = nh_.subscribe("/sbd_cloth/state", 1000, &NodeTest::onState, this);
    command_client_ = nh_.serviceClient<sbd_cloth::Command>("/sbd_cloth/command");
    reset_client_ = nh_.serviceClient<std_srvs::Trigger>("/sbd_cloth/reset");
    ASSERT_TRUE(command_client_.waitForExistence(ros::Duration(kTimeout))) << "no /sbd_cloth/command service";
    ASSERT_TRUE(reset_client_.waitForExistence(ros::Duration(kTimeout))) << "no /sbd_cloth/reset service";
    ASSERT_TRUE(waitFor([this] { return !states_.empty(); })) << "no ClothState on /sbd_cloth/state";
  }

  void onState(const ClothState::ConstPtr& state) { states_.push_back(*state); }

  /// Called on every iteration of waitFor(), before spinning.
  virtual void onSpin() {}

  /// Spins (and broadcasts the gripper frame, if set) until `done` holds or `timeout` s passed.
  bool waitFor(const std::function<bool()>& done, double timeout = kTimeout) {
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(timeout);
    while (ros::ok() && ros::WallTime::now() < deadline) {
      onSpin();
      broadcastGripper();
      ros::spinOnce();
      if (done()) return true;
      ros::WallDuration(0.005).sleep();
    }
    return false;
  }

  /// Waits for `count` more states and returns the last one.
  ClothState nextState(std::size_t count = 1) {
    const std::size_t target = states_.size() + count;
    EXPECT_TRUE(waitFor([&] { return states_.size() >= target; })) << "the node stopped publishing ~state";
    return states_.back();
  }

  /// The first ~state of a tick at or after ROS time `time`. After a command's response, states of earlier
  /// ticks may still be queued; a state stamped after the response comes from a tick that had applied it.
  ClothState stateFrom(const ros::Time& time) {
    EXPECT_TRUE(waitFor([&] { return !states_.empty() && states_.back().header.stamp >= time; }))
        << "no ~state stamped after " << time;
    return states_.back();
  }

  /// Calls `command` until it is accepted (bounded), for commands that name a tf frame the test has just
  /// started to publish: it reaches the node's tf listener a little later. The caller asserts success.
  sbd_cloth::Command::Response callUntilAccepted(const ClothCommand& command) {
    sbd_cloth::Command::Response response;
    waitFor([&] {
      response = call(command);
      return response.success;
    });
    return response;
  }

  sbd_cloth::Command::Response call(const ClothCommand& command) {
    sbd_cloth::Command srv;
    srv.request.command = command;
    EXPECT_TRUE(command_client_.call(srv)) << "the ~command service call itself failed";
    return srv.response;
  }

  /// Calls ~reset and returns the state of the n-th tick after it (ticks restart at 1 after a reset; states
  /// of earlier ticks may still arrive after the response, so wait for tick 1 first).
  ClothState stateAtTickAfterReset(long n) {
    std_srvs::Trigger reset;
    EXPECT_TRUE(reset_client_.call(reset));
    EXPECT_TRUE(reset.response.success) << reset.response.message;
    const std::size_t from = states_.size();
    std::size_t first = 0;
    const bool restarted = waitFor([&] {
      for (std::size_t i = from; i < states_.size(); ++i) {
        if (tickOf(states_[i], rate_) == 1) {
          first = i;
          return true;
        }
      }
      return false;
    });
    EXPECT_TRUE(restarted) << "no tick 1 after the reset";
    if (!restarted) return ClothState();
    std::size_t found = 0;
    EXPECT_TRUE(waitFor([&] {
      for (std::size_t i = first; i < states_.size(); ++i) {
        if (tickOf(states_[i], rate_) == n) {
          found = i;
          return true;
        }
      }
      return false;
    })) << "no tick "
        << n << " after the reset";
    return found ? states_[found] : ClothState();
  }

  static ClothCommand byVertices(uint8_t action, std::vector<int32_t> vertices) {
    ClothCommand command;
    command.action = action;
    command.vertices = std::move(vertices);
    return command;
  }

  void expectRefused(const ClothCommand& command, const std::string& message) {
    const sbd_cloth::Command::Response response = call(command);
    EXPECT_FALSE(response.success) << "accepted, message: " << response.message;
    EXPECT_EQ(response.message, message);
    EXPECT_TRUE(response.vertices.empty());
  }

  void setGripper(double x, double y, double z) {
    gripper_.header.frame_id = "world";
    gripper_.child_frame_id = "gripper";
    gripper_.transform.translation.x = x;
    gripper_.transform.translation.y = y;
    gripper_.transform.translation.z = z;
    gripper_.transform.rotation.w = 1.0;
    broadcast_gripper_ = true;
    broadcastGripper();
  }

  void broadcastGripper() {
    if (!broadcast_gripper_) return;
    if (!broadcaster_) broadcaster_ = std::make_unique<tf2_ros::TransformBroadcaster>();
    gripper_.header.stamp = ros::Time::now();
    broadcaster_->sendTransform(gripper_);
  }

  ros::NodeHandle nh_;
  double rate_ = 60.0;
  ros::Subscriber state_sub_;
  ros::ServiceClient command_client_;
  ros::ServiceClient reset_client_;
  std::vector<ClothState> states_;
  std::unique_ptr<tf2_ros::TransformBroadcaster> broadcaster_;
  geometry_msgs::TransformStamped gripper_;
  bool broadcast_gripper_ = false;
};

// --- rates.yaml
// ------------------------------------------------------------------------------------------------

class RatesTest : public NodeTest {
 public:
  void onMarkers(const visualization_msgs::MarkerArray::ConstPtr& markers) {
    markers_.push_back(*markers);
    marker_times_.push_back(ros::WallTime::now().toSec());
  }
  std::vector<visualization_msgs::MarkerArray> markers_;
  std::vector<double> marker_times_;
};

TEST_F(RatesTest, StateAndMarkersArriveAtTheConfiguredRatesWithTheRightCounts) {
  ros::NodeHandle private_nh("~");
  double publish_rate = 0.0, window = 0.0;
  int vertices = 0, triangles = 0;
  std::vector<int> pins;
  ASSERT_TRUE(private_nh.getParam("publish_rate", publish_rate));
  ASSERT_TRUE(private_nh.getParam("vertices", vertices));
  ASSERT_TRUE(private_nh.getParam("triangles", triangles));
  ASSERT_TRUE(private_nh.getParam("pins", pins));
  private_nh.param("window", window, 3.0);
  ros::Subscriber marker_sub =
      nh_.subscribe("/sbd_cloth/markers", 100, &RatesTest::onMarkers, static_cast<RatesTest*>(this));
  ASSERT_TRUE(waitFor([this] { return !markers_.empty(); })) << "no MarkerArray on /sbd_cloth/markers";

  // Count over `window` s of wall time, from the first message of each after this point.
  const std::size_t state_start = states_.size();
  const std::size_t marker_start = markers_.size();
  const double start = ros::WallTime::now().toSec();
  waitFor([&] { return ros::WallTime::now().toSec() - start >= window; }, window + 1.0);
  const double elapsed = ros::WallTime::now().toSec() - start;
  const double state_rate = (states_.size() - state_start) / elapsed;
  const double marker_rate = (markers_.size() - marker_start) / elapsed;
  EXPECT_NEAR(state_rate, rate_, 0.2 * rate_) << "~state messages per second";
  EXPECT_NEAR(marker_rate, publish_rate, 0.2 * publish_rate) << "~markers messages per second";

  // Consecutive states are consecutive ticks, 1 / rate of ROS time apart.
  for (std::size_t i = state_start + 1; i < states_.size(); ++i) {
    ASSERT_EQ(tickOf(states_[i], rate_), tickOf(states_[i - 1], rate_) + 1) << "a tick was not published";
  }
  const ClothState& state = states_.back();
  EXPECT_EQ(state.header.frame_id, "world");
  EXPECT_EQ(state.positions.size(), static_cast<std::size_t>(vertices));
  EXPECT_EQ(state.triangles.size(), 3u * triangles);
  // Each configured pin is held (with bending/pin_ring > 0 its neighbours too).
  for (const int v : pins) EXPECT_TRUE(contains(state.pinned, v)) << "pin " << v;
  EXPECT_TRUE(state.grasp_ids.empty());
  EXPECT_EQ(state.grasp_forces.size(), state.grasp_ids.size());
  EXPECT_GE(state.max_stretch, 0.9);
  EXPECT_GT(state.step_time, 0.0);
  EXPECT_LT(state.step_time, 1.0) << "wall time of a tick, s";
  EXPECT_NEAR(state.achieved_rate, rate_, 0.2 * rate_);
  EXPECT_NEAR(state.real_time_factor, 1.0, 0.2);
  for (const geometry_msgs::Point& p : state.positions) {
    ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
  }

  const visualization_msgs::MarkerArray& array = markers_.back();
  std::size_t cloth_points = 0, pin_spheres = 0;
  bool have_cloth = false;
  for (const visualization_msgs::Marker& marker : array.markers) {
    EXPECT_EQ(marker.header.frame_id, "world") << marker.ns;
    if (marker.ns == "cloth") {
      have_cloth = true;
      EXPECT_EQ(marker.type, visualization_msgs::Marker::TRIANGLE_LIST);
      cloth_points = marker.points.size();
      EXPECT_EQ(3 * marker.colors.size(), marker.points.size()) << "one colour per triangle";
    }
    if (marker.ns == "pins") pin_spheres = marker.points.size();
  }
  ASSERT_TRUE(have_cloth);
  EXPECT_EQ(cloth_points, 3u * triangles) << "every triangle once, in one winding";
  EXPECT_EQ(pin_spheres, state.pinned.size()) << "one sphere per pinned vertex";
}

// --- commands.yaml: 5 x 5 grid, 0.4 m x 0.4 m lying flat at z = 1 m, pinned at vertices 0 and 4
// -------------

class CommandsTest : public NodeTest {};

TEST_F(CommandsTest, PinKeepsAVertexStill) {
  const sbd_cloth::Command::Response response = call(byVertices(ClothCommand::PIN, {24}));
  ASSERT_TRUE(response.success) << response.message;
  EXPECT_TRUE(contains(response.vertices, 24));
  const ClothState first = nextState();
  ASSERT_TRUE(contains(first.pinned, 24));
  for (int i = 0; i < 30; ++i) {
    const ClothState state = nextState();
    ASSERT_LE(distance(state.positions[24], first.positions[24]), 1e-9) << "tick " << i;
  }
  // The free vertex next to it keeps moving (the cloth is falling and swinging around its pins).
  const sbd_cloth::Command::Response unpinned = call(byVertices(ClothCommand::UNPIN, {24}));
  ASSERT_TRUE(unpinned.success) << unpinned.message;
  EXPECT_TRUE(contains(unpinned.vertices, 24));
  EXPECT_FALSE(contains(stateFrom(ros::Time::now()).pinned, 24));
}

TEST_F(CommandsTest, EveryBadCommandIsRefusedWithAMessage) {
  const ClothState before = nextState();
  ClothCommand command;
  command.action = 0;
  expectRefused(command, "unknown action 0: expected 1 (PIN), 2 (UNPIN), 3 (GRASP) or 4 (RELEASE)");
  command.action = 9;
  expectRefused(command, "unknown action 9: expected 1 (PIN), 2 (UNPIN), 3 (GRASP) or 4 (RELEASE)");
  expectRefused(byVertices(ClothCommand::PIN, {3, 25}),
                "vertex index 25 is out of range: the cloth has 25 vertices (0..24)");
  expectRefused(byVertices(ClothCommand::UNPIN, {-1}),
                "vertex index -1 is out of range: the cloth has 25 vertices (0..24)");

  ClothCommand by_point;
  by_point.action = ClothCommand::PIN;
  by_point.point.x = std::numeric_limits<double>::quiet_NaN();
  expectRefused(by_point, "point (nan, 0, 0) is not finite");
  by_point.point.x = 0.0;
  by_point.radius = std::numeric_limits<double>::infinity();
  expectRefused(by_point, "radius inf is not finite");
  by_point.radius = std::numeric_limits<double>::quiet_NaN();
  expectRefused(by_point, "radius nan is not finite");
  by_point.radius = -0.5;
  expectRefused(by_point, "radius -0.5 is negative: expected >= 0 m (0 = the vertex nearest to point)");
  by_point.radius = 0.01;
  by_point.point.x = by_point.point.y = by_point.point.z = 5.0;
  expectRefused(by_point, "no vertex within radius 0.01 m of point (5, 5, 5) (in the cloth frame 'world')");
  by_point.header.frame_id = "no_such_frame";
  expectRefused(by_point, "header.frame_id 'no_such_frame' cannot be transformed to the cloth frame 'world'");

  ClothCommand grasp = byVertices(ClothCommand::GRASP, {12});
  grasp.grasp_id = "g1";
  expectRefused(grasp, "GRASP needs a follow_frame (the tf frame the grasped vertices follow)");
  grasp.follow_frame = "no_such_frame";
  expectRefused(grasp,
                "unknown follow_frame 'no_such_frame': tf cannot transform it to the cloth frame 'world'");
  grasp.grasp_id = "";
  grasp.follow_frame = "world";
  expectRefused(grasp, "GRASP needs a grasp_id (a unique name for the new grasp)");
  grasp.grasp_id = "g1";
  const sbd_cloth::Command::Response first = call(grasp);
  ASSERT_TRUE(first.success) << first.message;
  EXPECT_TRUE(contains(first.vertices, 12));
  grasp.vertices = {22};
  expectRefused(grasp, "grasp_id 'g1' is already in use; RELEASE it first or choose another name");
  ClothCommand release;
  release.action = ClothCommand::RELEASE;
  release.grasp_id = "nope";
  expectRefused(release, "unknown grasp_id 'nope' to RELEASE (active grasps: 'g1')");
  release.grasp_id = "g1";
  const sbd_cloth::Command::Response released = call(release);
  ASSERT_TRUE(released.success) << released.message;
  EXPECT_EQ(released.vertices, first.vertices);
  release.grasp_id = "g1";
  expectRefused(release, "unknown grasp_id 'g1' to RELEASE (no active grasp)");

  // Nothing changed, and the node still runs.
  const ClothState after = stateFrom(ros::Time::now());
  EXPECT_EQ(after.pinned, before.pinned);
  EXPECT_TRUE(after.grasp_ids.empty());
  EXPECT_GT(after.sim_time, before.sim_time);
}

TEST_F(CommandsTest, PointInAnotherFrameIsTransformedWithTf) {
  // Frame "shifted" sits at the rest position of vertex 4 (0.4, 0, 1): point (0, 0, 0) in it is vertex 4,
  // which is pinned, so it stays exactly there.
  tf2_ros::StaticTransformBroadcaster static_broadcaster;
  geometry_msgs::TransformStamped shifted;
  shifted.header.stamp = ros::Time::now();
  shifted.header.frame_id = "world";
  shifted.child_frame_id = "shifted";
  shifted.transform.translation.x = 0.4;
  shifted.transform.translation.z = 1.0;
  shifted.transform.rotation.w = 1.0;
  static_broadcaster.sendTransform(shifted);
  ClothCommand unpin;
  unpin.action = ClothCommand::UNPIN;
  unpin.header.frame_id = "shifted";
  // The static transform reaches the node's tf listener shortly after it is sent.
  const sbd_cloth::Command::Response response = callUntilAccepted(unpin);
  ASSERT_TRUE(response.success) << response.message;
  EXPECT_TRUE(contains(response.vertices, 4));
  EXPECT_FALSE(contains(response.vertices, 0));
  EXPECT_FALSE(contains(stateFrom(ros::Time::now()).pinned, 4));
}

TEST_F(CommandsTest, TopicCommandsAreAppliedAndBadOnesIgnored) {
  ros::Publisher publisher = nh_.advertise<ClothCommand>("/sbd_cloth/command", 10);
  ASSERT_TRUE(waitFor([&] { return publisher.getNumSubscribers() > 0; }));
  ClothCommand bad;
  bad.action = 0;
  publisher.publish(bad);
  publisher.publish(byVertices(ClothCommand::PIN, {12}));
  EXPECT_TRUE(waitFor([this] { return !states_.empty() && contains(states_.back().pinned, 12); }))
      << "PIN on the ~command topic was not applied";
}

TEST_F(CommandsTest, ResetRestoresTheInitialState) {
  // Tick n after a reset, before and after changing pins and grasps, must be the same state (the solver is
  // deterministic, and a reset puts it back to its initial state: rest mesh, start-up pins, no grasp).
  constexpr long kTick = 10;
  const ClothState reference = stateAtTickAfterReset(kTick);
  ros::NodeHandle private_nh("~");
  std::vector<int> pins;
  ASSERT_TRUE(private_nh.getParam("pins", pins));
  for (const int v : pins) EXPECT_TRUE(contains(reference.pinned, v)) << "start-up pin " << v;
  EXPECT_TRUE(reference.grasp_ids.empty());

  ASSERT_TRUE(call(byVertices(ClothCommand::PIN, {24})).success);
  ClothCommand grasp = byVertices(ClothCommand::GRASP, {12});
  grasp.grasp_id = "g";
  grasp.follow_frame = "world";
  ASSERT_TRUE(call(grasp).success);
  ASSERT_TRUE(call(byVertices(ClothCommand::UNPIN, {0})).success);
  const ClothState changed = nextState(5);
  EXPECT_EQ(changed.grasp_ids, std::vector<std::string>{"g"});

  const ClothState repeated = stateAtTickAfterReset(kTick);
  EXPECT_EQ(repeated.pinned, reference.pinned);
  EXPECT_TRUE(repeated.grasp_ids.empty());
  ASSERT_EQ(repeated.positions.size(), reference.positions.size());
  for (std::size_t v = 0; v < reference.positions.size(); ++v) {
    EXPECT_LE(distance(repeated.positions[v], reference.positions[v]), 1e-9) << "vertex " << v;
  }
}

// --- grasp.yaml: 9 x 9 grid, 0.4 m x 0.4 m hanging (xz) from z = 1 m, nothing pinned, gravity off at
// start-up (so the cloth waits for the grasp); the test turns gravity on through dynamic_reconfigure
// ---------------------

class GraspTest : public NodeTest {
 protected:
  /// Live tuning through dynamic_reconfigure's service, as `dynparam set` does.
  void setGravityZ(double gz) {
    dynamic_reconfigure::Reconfigure srv;
    dynamic_reconfigure::DoubleParameter parameter;
    parameter.name = "gravity_z";
    parameter.value = gz;
    srv.request.config.doubles.push_back(parameter);
    ASSERT_TRUE(ros::service::waitForService("/sbd_cloth/set_parameters", ros::Duration(kTimeout)));
    ASSERT_TRUE(ros::service::call("/sbd_cloth/set_parameters", srv));
  }

 public:
  void onLog(const rosgraph_msgs::Log::ConstPtr& log) { logs_.push_back(log->msg); }
  std::vector<std::string> logs_;
};

TEST_F(GraspTest, GraspFollowsTheFrameCarriesTheWeightAndReleaseLetsGo) {
  ros::NodeHandle private_nh("~");
  double weight = 0.0;
  std::vector<int> top_row;
  ASSERT_TRUE(private_nh.getParam("weight", weight));
  ASSERT_TRUE(private_nh.getParam("top_row", top_row));
  // The gripper frame at the middle of the top edge.
  setGripper(0.2, 0.0, 1.0);
  ClothCommand grasp = byVertices(ClothCommand::GRASP, std::vector<int32_t>(top_row.begin(), top_row.end()));
  grasp.grasp_id = "left_hand";
  grasp.follow_frame = "gripper";
  const sbd_cloth::Command::Response response = callUntilAccepted(grasp);
  ASSERT_TRUE(response.success) << response.message;
  for (const int v : top_row) EXPECT_TRUE(contains(response.vertices, v)) << "vertex " << v;
  const std::vector<int32_t> held = response.vertices;

  // Gravity on, between two ticks: the cloth starts to fall from rest, no vertex jumps.
  const ClothState before_gravity = nextState();
  setGravityZ(-9.81);
  for (int i = 0; i < 5; ++i) {
    const ClothState state = nextState();
    for (std::size_t v = 0; v < state.positions.size(); ++v) {
      ASSERT_LT(distance(state.positions[v], before_gravity.positions[v]), 0.01)
          << "vertex " << v << " jumped";
    }
  }

  // At rest the grasp carries the whole cloth: force (0, 0, -weight) within 5 %.
  ASSERT_TRUE(waitFor([this] { return !states_.empty() && states_.back().kinetic_energy < 1e-7; }, 30.0))
      << "the cloth did not come to rest; kinetic energy " << states_.back().kinetic_energy << " J";
  const ClothState rest = nextState();
  ASSERT_EQ(rest.grasp_ids, std::vector<std::string>{"left_hand"});
  ASSERT_EQ(rest.grasp_forces.size(), 1u);
  EXPECT_NEAR(rest.grasp_forces[0].z, -weight, 0.05 * weight);
  EXPECT_NEAR(rest.grasp_forces[0].x, 0.0, 0.05 * weight);
  EXPECT_NEAR(rest.grasp_forces[0].y, 0.0, 0.05 * weight);

  // The frame moves by (0.1, 0.05, 0.05): the held vertices follow within 1 mm.
  setGripper(0.3, 0.05, 1.05);
  const auto followed = [&] {
    const ClothState& state = states_.back();
    for (const int32_t v : held) {
      geometry_msgs::Point expected = rest.positions[v];
      expected.x += 0.1;
      expected.y += 0.05;
      expected.z += 0.05;
      if (distance(state.positions[v], expected) > 1e-3) return false;
    }
    return true;
  };
  EXPECT_TRUE(waitFor(followed, 2.0)) << "the grasped vertices did not follow the frame within 1 mm";

  // RELEASE: the vertices are free and fall.
  ClothCommand release;
  release.action = ClothCommand::RELEASE;
  release.grasp_id = "left_hand";
  const sbd_cloth::Command::Response released = call(release);
  ASSERT_TRUE(released.success) << released.message;
  EXPECT_EQ(released.vertices, held);
  const ClothState at_release = stateFrom(ros::Time::now());
  EXPECT_TRUE(at_release.grasp_ids.empty());
  EXPECT_TRUE(waitFor(
      [&] { return states_.back().positions[held[0]].z < at_release.positions[held[0]].z - 0.05; }, 2.0))
      << "released vertex " << held[0] << " did not fall 5 cm";
}

TEST_F(GraspTest, AGraspWhoseFrameDisappearsHoldsItsLastPose) {
  std_srvs::Trigger reset;  // the cloth of an earlier test may be falling freely
  ASSERT_TRUE(reset_client_.call(reset));
  setGripper(0.2, 0.0, 1.0);
  ClothCommand grasp = byVertices(ClothCommand::GRASP, {4});
  grasp.grasp_id = "lost";
  grasp.follow_frame = "gripper";
  const sbd_cloth::Command::Response response = callUntilAccepted(grasp);
  ASSERT_TRUE(response.success) << response.message;
  ros::Subscriber log_sub = nh_.subscribe("/rosout", 100, &GraspTest::onLog, static_cast<GraspTest*>(this));
  const ClothState held = nextState(2);
  broadcast_gripper_ =
      false;  // the frame stops being published: after ~grasp_frame_timeout it counts as lost
  const std::string warning = "grasp 'lost': no transform of frame 'gripper' to 'world'";
  EXPECT_TRUE(waitFor([&] {
    return std::any_of(logs_.begin(), logs_.end(),
                       [&](const std::string& text) { return text.find(warning) == 0; });
  })) << "no warning starting with: "
      << warning;
  const ClothState later = nextState();
  for (const int32_t v : response.vertices) {
    EXPECT_LE(distance(later.positions[v], held.positions[v]), 1e-9) << "vertex " << v;
  }
  EXPECT_EQ(later.grasp_ids, std::vector<std::string>{"lost"});
  ClothCommand release;
  release.action = ClothCommand::RELEASE;
  ASSERT_TRUE(call(release).success);
}

// --- /use_sim_time: this test drives ROS time through /clock at half the wall-clock speed
// ----------------------

class SimTimeTest : public NodeTest {
 protected:
  void SetUp() override {
    clock_pub_ = nh_.advertise<rosgraph_msgs::Clock>("/clock", 10);
    wall_start_ = ros::WallTime::now();
    NodeTest::SetUp();  // waits for the first state, which needs the clock to run
  }

  void onSpin() override {
    // ROS time = 100 s + half the wall time since SetUp, less the time it was paused.
    const ros::WallTime now = ros::WallTime::now();
    rosgraph_msgs::Clock clock;
    clock.clock =
        ros::Time(kClockStart) + ros::Duration(kSpeed * ((paused_ ? paused_at_ : now) - wall_start_).toSec());
    clock_pub_.publish(clock);
  }

  /// Stops ROS time (the node then makes no tick) or lets it run on from where it stopped.
  void pauseClock(bool pause) {
    const ros::WallTime now = ros::WallTime::now();
    if (pause && !paused_) paused_at_ = now;
    if (!pause && paused_) wall_start_ += now - paused_at_;
    paused_ = pause;
  }

  static constexpr double kClockStart = 100.0;
  static constexpr double kSpeed = 0.5;
  ros::Publisher clock_pub_;
  ros::WallTime wall_start_;
  bool paused_ = false;
  ros::WallTime paused_at_;
};

TEST_F(SimTimeTest, TicksFollowRosTimeNotTheWallClock) {
  const ClothState first = nextState();
  const std::size_t from = states_.size() - 1;
  const ros::WallTime start = ros::WallTime::now();
  waitFor([&] { return (ros::WallTime::now() - start).toSec() >= 3.0; }, 4.0);
  const ClothState& last = states_.back();
  // Each tick advanced 1 / rate of ROS time and is stamped with it: the ticks made in the window match the
  // ROS time that passed (within 3 ticks: timer and clock granularity), which is half the wall time.
  const double ros_elapsed = (last.header.stamp - first.header.stamp).toSec();
  const double ticks = static_cast<double>(states_.size() - 1 - from);
  EXPECT_NEAR(ros_elapsed, 0.5 * 3.0, 0.3) << "ROS time did not run at half speed";
  EXPECT_NEAR(ticks, ros_elapsed * rate_, 3.0);
  EXPECT_NEAR(last.sim_time - first.sim_time, ticks / rate_, 1e-9);
  EXPECT_GT(first.header.stamp.toSec(), kClockStart);
  EXPECT_NEAR(last.real_time_factor, kSpeed, 0.15);
  EXPECT_NEAR(last.achieved_rate, kSpeed * rate_, 0.15 * rate_);
}

// A service call waits in its callback for the tick that applies it (here a paused clock makes it wait); the
// commands on the ~command topic that arrive meanwhile must all be kept. When both shared one callback
// thread, all but the newest 10 were dropped.
TEST_F(SimTimeTest, TopicCommandsAreKeptWhileAServiceCallWaitsForATick) {
  ros::Publisher publisher = nh_.advertise<ClothCommand>("/sbd_cloth/command", 100);
  ASSERT_TRUE(waitFor([&] { return publisher.getNumSubscribers() > 0; }));
  nextState();
  pauseClock(true);
  waitFor([] { return false; }, 0.3);  // the clock's last message reaches the node
  sbd_cloth::Command::Response service_response;
  bool service_called = false;
  std::thread service_call([&] {
    sbd_cloth::Command srv;
    srv.request.command = byVertices(ClothCommand::PIN, {1});
    service_called = ros::service::call("/sbd_cloth/command", srv);
    service_response = srv.response;
  });
  waitFor([] { return false; }, 0.5);  // the node's service callback is waiting for a tick now
  std::vector<int32_t> topic_pins;
  for (int32_t v = 6; v < 30; ++v) {  // rates.yaml: 6 x 5 vertices, pins 0 and 5
    topic_pins.push_back(v);
    publisher.publish(byVertices(ClothCommand::PIN, {v}));
  }
  waitFor([] { return false; }, 0.5);
  pauseClock(false);
  const bool pinned_all = waitFor([&] {
    if (states_.empty()) return false;
    const std::vector<int32_t>& pinned = states_.back().pinned;
    return std::all_of(topic_pins.begin(), topic_pins.end(), [&](int32_t v) { return contains(pinned, v); });
  });
  service_call.join();
  EXPECT_TRUE(service_called);
  EXPECT_TRUE(service_response.success) << service_response.message;
  ASSERT_FALSE(states_.empty());
  std::vector<int32_t> missing;
  for (const int32_t v : topic_pins) {
    if (!contains(states_.back().pinned, v)) missing.push_back(v);
  }
  EXPECT_TRUE(pinned_all) << missing.size() << " of the " << topic_pins.size()
                          << " PIN commands sent on the topic while the service call waited were lost";
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_node");
  // Keeps the node registered between tests: each fixture's own NodeHandle would otherwise shut it down.
  ros::NodeHandle keep_alive;
  return RUN_ALL_TESTS();
}
