// rostest fixture for the node's ~markers: subscribes, waits a bounded time for two marker arrays and checks
// them against expectations given as this test node's private parameters (set per scenario in the .test
// file):
//   ~topic                    marker topic (default /sbd_cloth/markers)
//   ~timeout                  s to wait for the first message (default 10)
//   ~expected_frame           frame_id of both markers
//   ~expected_markers         markers in the array (default 4: cloth, cloth_edges, pins, grasps; plus one per
//                             obstacle)
//   ~expected_triangles       triangle count: the TRIANGLE_LIST has 6 points per triangle (both windings)
//   ~expected_edges           edge count: the LINE_LIST has 2 points per edge
//   ~expected_first_triangle  optional, 9 numbers: the three corners of the first triangle, m
//   ~expected_min, ~expected_max  optional, 3 numbers each: the bounding box of all points, m
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <visualization_msgs/MarkerArray.h>

#include <cmath>
#include <string>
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
    subscriber_ = nh_.subscribe(topic_, 10, &MarkersTest::onMarkers, this);
  }

  void onMarkers(const visualization_msgs::MarkerArray& markers) { received_.push_back(markers); }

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
};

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
  ASSERT_EQ(cloth->points.size(), 6u * expected_triangles_);
  EXPECT_EQ(cloth->colors.size(), cloth->points.size()) << "one stretch colour per point";
  expectFinite(*cloth);
  // The second half of each triangle's six points is the same triangle with the opposite winding.
  for (std::size_t t = 0; t < static_cast<std::size_t>(expected_triangles_); ++t) {
    const auto& p = cloth->points;
    ASSERT_EQ(p[6 * t + 3], p[6 * t + 0]) << "triangle " << t;
    ASSERT_EQ(p[6 * t + 4], p[6 * t + 2]) << "triangle " << t;
    ASSERT_EQ(p[6 * t + 5], p[6 * t + 1]) << "triangle " << t;
  }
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
  EXPECT_GT(edges->scale.x, 0.0) << "LINE_LIST needs a line width";
  expectIdentityPose(*edges);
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
