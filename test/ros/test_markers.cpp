// rostest fixture for the node's ~markers: subscribes, waits a bounded time for two marker arrays and checks
// them against expectations given as this test node's private parameters (set per scenario in the .test
// file):
//   ~topic                    marker topic (default /sbd_cloth/markers)
//   ~timeout                  s to wait for the first message (default 10)
//   ~expected_frame           frame_id of both markers
//   ~expected_markers         markers in the array (default 4: cloth, cloth_edges, pins, grasps; plus one per
//                             obstacle)
//   ~expected_triangles       triangle count: the TRIANGLE_LIST has 3 points and 1 colour per triangle
//   ~expected_edges           edge count: the LINE_LIST has 2 points per edge
//   ~expected_wireframe       whether the LINE_LIST is drawn (default true; false: a DELETE without points)
//   ~cloth_at_rest            the scenario has no gravity (default false): every marker point must then be the
//                             position ~state gives its vertex, within 1e-9 m (the triangles' corners in
//                             ~state's triangle order; the LINE_LIST's pairs are the mesh's edges, each once)
//   ~expected_first_triangle  optional, 9 numbers: the three corners of the first triangle, m
//   ~expected_min, ~expected_max  optional, 3 numbers each: the bounding box of all points, m
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sbd_cloth/ClothState.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace {

constexpr double kTolerance = 1e-9;

class MarkersTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ros::NodeHandle private_nh("~");
    private_nh.param<std::string>("topic", topic_, "/sbd_cloth/markers");
    private_nh.param("timeout", timeout_, 10.0);
    private_nh.param("expected_markers", expected_markers_, 4);
    ASSERT_TRUE(private_nh.getParam("expected_frame", expected_frame_))
        << "set ~expected_frame in the .test file";
    ASSERT_TRUE(private_nh.getParam("expected_triangles", expected_triangles_));
    ASSERT_TRUE(private_nh.getParam("expected_edges", expected_edges_));
    private_nh.getParam("expected_first_triangle", expected_first_triangle_);
    private_nh.getParam("expected_min", expected_min_);
    private_nh.getParam("expected_max", expected_max_);
    private_nh.param("expected_wireframe", expected_wireframe_, true);
    private_nh.param("cloth_at_rest", cloth_at_rest_, false);
    subscriber_ = nh_.subscribe(topic_, 10, &MarkersTest::onMarkers, this);
  }

  void onMarkers(const visualization_msgs::MarkerArray& markers) { received_.push_back(markers); }

  /// One ~state message (the marker topic's sibling), or nullptr after the timeout.
  sbd_cloth::ClothStateConstPtr waitForState() {
    const std::string state_topic = topic_.substr(0, topic_.rfind('/') + 1) + "state";
    return ros::topic::waitForMessage<sbd_cloth::ClothState>(state_topic, nh_, ros::Duration(timeout_));
  }

  /// Spins until `count` arrays arrived or the timeout passed; true if they arrived.
  bool waitForMessages(std::size_t count) {
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(timeout_);
    while (received_.size() < count && ros::ok() && ros::WallTime::now() < deadline) {
      ros::spinOnce();
      ros::WallDuration(0.01).sleep();
    }
    return received_.size() >= count;
  }

  /// The marker in namespace `ns`, or nullptr.
  static const visualization_msgs::Marker* find(const visualization_msgs::MarkerArray& array,
                                                const std::string& ns) {
    for (const visualization_msgs::Marker& marker : array.markers) {
      if (marker.ns == ns) return &marker;
    }
    return nullptr;
  }

  static void expectFinite(const visualization_msgs::Marker& marker) {
    for (std::size_t i = 0; i < marker.points.size(); ++i) {
      const geometry_msgs::Point& p = marker.points[i];
      ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))
          << marker.ns << " point " << i << " is not finite";
    }
  }

  static void expectIdentityPose(const visualization_msgs::Marker& marker) {
    EXPECT_EQ(marker.pose.position.x, 0.0);
    EXPECT_EQ(marker.pose.position.y, 0.0);
    EXPECT_EQ(marker.pose.position.z, 0.0);
    EXPECT_EQ(marker.pose.orientation.x, 0.0);
    EXPECT_EQ(marker.pose.orientation.y, 0.0);
    EXPECT_EQ(marker.pose.orientation.z, 0.0);
    EXPECT_EQ(marker.pose.orientation.w, 1.0);
  }

  ros::NodeHandle nh_;
  ros::Subscriber subscriber_;
  std::vector<visualization_msgs::MarkerArray> received_;

  std::string topic_;
  double timeout_ = 10.0;
  std::string expected_frame_;
  int expected_markers_ = 4;
  int expected_triangles_ = 0;
  int expected_edges_ = 0;
  std::vector<double> expected_first_triangle_;
  std::vector<double> expected_min_;
  std::vector<double> expected_max_;
  bool expected_wireframe_ = true;
  bool cloth_at_rest_ = false;
};

/// Equal within kTolerance: the resting cloth's positions may differ by rounding between two ticks.
bool samePoint(const geometry_msgs::Point& a, const geometry_msgs::Point& b) {
  return std::fabs(a.x - b.x) <= kTolerance && std::fabs(a.y - b.y) <= kTolerance &&
         std::fabs(a.z - b.z) <= kTolerance;
}

TEST_F(MarkersTest, TriangleListHasEveryTriangle) {
  ASSERT_TRUE(waitForMessages(1)) << "no MarkerArray on " << topic_ << " within " << timeout_ << " s";
  const visualization_msgs::MarkerArray& array = received_.front();
  EXPECT_EQ(array.markers.size(), static_cast<std::size_t>(expected_markers_));
  const visualization_msgs::Marker* cloth = find(array, "cloth");
  ASSERT_NE(cloth, nullptr) << "no marker in namespace 'cloth'";
  EXPECT_EQ(cloth->type, visualization_msgs::Marker::TRIANGLE_LIST);
  EXPECT_EQ(cloth->action, visualization_msgs::Marker::ADD);
  EXPECT_EQ(cloth->id, 0);
  EXPECT_EQ(cloth->header.frame_id, expected_frame_);
  EXPECT_EQ(cloth->scale.x, 1.0);
  EXPECT_EQ(cloth->scale.y, 1.0);
  EXPECT_EQ(cloth->scale.z, 1.0);
  EXPECT_GT(cloth->color.a, 0.0F);
  expectIdentityPose(*cloth);
  ASSERT_EQ(cloth->points.size(), 3u * expected_triangles_) << "one winding: rviz draws both sides";
  EXPECT_EQ(cloth->colors.size(), static_cast<std::size_t>(expected_triangles_)) << "one stretch colour per triangle";
  expectFinite(*cloth);
  for (std::size_t t = 0; t < cloth->colors.size(); ++t) {
    ASSERT_EQ(cloth->colors[t].a, 1.0F) << "triangle " << t << " is not opaque";
  }
}

TEST_F(MarkersTest, PointsAreTheVerticesOfTheStatesTriangles) {
  if (!cloth_at_rest_) GTEST_SKIP() << "the cloth moves in this scenario: ~state and ~markers differ in time";
  const sbd_cloth::ClothStateConstPtr state = waitForState();
  ASSERT_TRUE(state) << "no ~state within " << timeout_ << " s";
  ASSERT_TRUE(waitForMessages(1)) << "no MarkerArray on " << topic_ << " within " << timeout_ << " s";
  const visualization_msgs::Marker* cloth = find(received_.front(), "cloth");
  ASSERT_NE(cloth, nullptr);
  ASSERT_EQ(state->triangles.size(), 3u * expected_triangles_);
  ASSERT_EQ(cloth->points.size(), state->triangles.size());
  for (std::size_t k = 0; k < state->triangles.size(); ++k) {
    ASSERT_LT(state->triangles[k], state->positions.size());
    ASSERT_TRUE(samePoint(cloth->points[k], state->positions[state->triangles[k]]))
        << "point " << k << " is not vertex " << state->triangles[k] << " of triangle " << k / 3;
  }
  // The mesh's edges: the unordered vertex pairs of the triangles.
  std::set<std::pair<std::uint32_t, std::uint32_t>> mesh_edges;
  for (std::size_t t = 0; t < state->triangles.size(); t += 3) {
    for (int c = 0; c < 3; ++c) {
      const std::uint32_t a = state->triangles[t + c], b = state->triangles[t + (c + 1) % 3];
      mesh_edges.insert({std::min(a, b), std::max(a, b)});
    }
  }
  ASSERT_EQ(mesh_edges.size(), static_cast<std::size_t>(expected_edges_));
  if (!expected_wireframe_) return;
  const visualization_msgs::Marker* edges = find(received_.front(), "cloth_edges");
  ASSERT_NE(edges, nullptr);
  // Every mesh edge once, its ends matched to vertices by position.
  const auto vertexAt = [&](const geometry_msgs::Point& p) {
    for (std::uint32_t v = 0; v < state->positions.size(); ++v) {
      if (samePoint(p, state->positions[v])) return static_cast<std::int64_t>(v);
    }
    return std::int64_t{-1};
  };
  std::set<std::pair<std::uint32_t, std::uint32_t>> drawn;
  for (std::size_t k = 0; k + 1 < edges->points.size(); k += 2) {
    const std::int64_t a = vertexAt(edges->points[k]), b = vertexAt(edges->points[k + 1]);
    ASSERT_GE(a, 0) << "edge point " << k << " is no vertex";
    ASSERT_GE(b, 0) << "edge point " << k + 1 << " is no vertex";
    drawn.insert({static_cast<std::uint32_t>(std::min(a, b)), static_cast<std::uint32_t>(std::max(a, b))});
  }
  EXPECT_EQ(drawn, mesh_edges) << "the LINE_LIST is not the mesh's edges, each once";
}

TEST_F(MarkersTest, FirstTriangleIsAtTheExpectedPositions) {
  if (expected_first_triangle_.empty()) GTEST_SKIP() << "no ~expected_first_triangle for this scenario";
  ASSERT_EQ(expected_first_triangle_.size(), 9u);
  ASSERT_TRUE(waitForMessages(1)) << "no MarkerArray on " << topic_ << " within " << timeout_ << " s";
  const visualization_msgs::Marker* cloth = find(received_.front(), "cloth");
  ASSERT_NE(cloth, nullptr);
  ASSERT_GE(cloth->points.size(), 3u);
  for (int corner = 0; corner < 3; ++corner) {
    const geometry_msgs::Point& p = cloth->points[corner];
    EXPECT_NEAR(p.x, expected_first_triangle_[3 * corner + 0], kTolerance) << "corner " << corner;
    EXPECT_NEAR(p.y, expected_first_triangle_[3 * corner + 1], kTolerance) << "corner " << corner;
    EXPECT_NEAR(p.z, expected_first_triangle_[3 * corner + 2], kTolerance) << "corner " << corner;
  }
}

TEST_F(MarkersTest, PointsSpanTheExpectedBounds) {
  if (expected_min_.empty() || expected_max_.empty())
    GTEST_SKIP() << "no ~expected_min/max for this scenario";
  ASSERT_EQ(expected_min_.size(), 3u);
  ASSERT_EQ(expected_max_.size(), 3u);
  ASSERT_TRUE(waitForMessages(1)) << "no MarkerArray on " << topic_ << " within " << timeout_ << " s";
  const visualization_msgs::Marker* cloth = find(received_.front(), "cloth");
  ASSERT_NE(cloth, nullptr);
  ASSERT_FALSE(cloth->points.empty());
  std::vector<double> low = {cloth->points[0].x, cloth->points[0].y, cloth->points[0].z};
  std::vector<double> high = low;
  for (const geometry_msgs::Point& p : cloth->points) {
    const double xyz[3] = {p.x, p.y, p.z};
    for (int k = 0; k < 3; ++k) {
      low[k] = std::min(low[k], xyz[k]);
      high[k] = std::max(high[k], xyz[k]);
    }
  }
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(low[k], expected_min_[k], kTolerance) << "axis " << k;
    EXPECT_NEAR(high[k], expected_max_[k], kTolerance) << "axis " << k;
  }
}

TEST_F(MarkersTest, EdgeLinesShowEveryEdge) {
  ASSERT_TRUE(waitForMessages(1)) << "no MarkerArray on " << topic_ << " within " << timeout_ << " s";
  const visualization_msgs::Marker* cloth = find(received_.front(), "cloth");
  const visualization_msgs::Marker* edges = find(received_.front(), "cloth_edges");
  ASSERT_NE(cloth, nullptr);
  ASSERT_NE(edges, nullptr) << "no marker in namespace 'cloth_edges'";
  EXPECT_EQ(edges->type, visualization_msgs::Marker::LINE_LIST);
  EXPECT_EQ(edges->id, 0);
  EXPECT_EQ(edges->header.frame_id, expected_frame_);
  EXPECT_EQ(edges->header.stamp, cloth->header.stamp);
  expectIdentityPose(*edges);
  if (!expected_wireframe_) {
    EXPECT_EQ(edges->action, visualization_msgs::Marker::DELETE) << "the wireframe is off: rviz must drop it";
    EXPECT_TRUE(edges->points.empty()) << "the wireframe is off but the LINE_LIST has points";
    return;
  }
  EXPECT_EQ(edges->action, visualization_msgs::Marker::ADD);
  EXPECT_GT(edges->scale.x, 0.0) << "LINE_LIST needs a line width";
  ASSERT_EQ(edges->points.size(), 2u * expected_edges_);
  expectFinite(*edges);
}

TEST_F(MarkersTest, KeepsPublishingWithNewStamps) {
  ASSERT_TRUE(waitForMessages(2)) << "fewer than 2 MarkerArrays on " << topic_ << " within " << timeout_
                                  << " s";
  const visualization_msgs::Marker* first = find(received_[0], "cloth");
  const visualization_msgs::Marker* second = find(received_[1], "cloth");
  ASSERT_NE(first, nullptr);
  ASSERT_NE(second, nullptr);
  EXPECT_GT(second->header.stamp, first->header.stamp);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_markers");
  // Keeps the node registered between tests: each fixture's own NodeHandle would otherwise shut it down.
  ros::NodeHandle keep_alive;
  return RUN_ALL_TESTS();
}
