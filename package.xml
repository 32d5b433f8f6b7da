<?xml version="1.0"?>
<package format="3">
  <name>sbd_cloth</name>
  <version>0.1.0</version>
  <description>
    Cloth simulator for robot cloth manipulation: Strain-Based Dynamics (XPBD) on a triangle mesh with
    adaptive k-ring bending springs, pin and grasp commands, rviz markers and grasp forces.
  </description>
  <maintainer email="maintainers@sbd-cloth.example.org">sbd_cloth maintainers</maintainer>
  <license>MIT</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>roscpp</depend>
  <depend>roslib</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>geometry_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_eigen</depend>
  <depend>dynamic_reconfigure</depend>
  <!-- /diagnostics: the node's health (src/ros/cloth_diagnostics.cpp) -->
  <depend>diagnostic_updater</depend>
  <depend>eigen</depend>
  <depend>tinyobjloader</depend>
  <!-- mesh obstacles and URDF mesh collision elements (STL, COLLADA, OBJ) -->
  <depend>assimp</depend>
  <!-- the robot's collision geometry (~robot/description) -->
  <depend>urdf</depend>
  <!-- oneTBB: the solver's threads (solver/threads) -->
  <depend>tbb</depend>
  <!-- Bullet only for sbd_cloth_bench's side-by-side run against btSoftBody -->
  <build_depend>bullet</build_depend>

  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rviz</exec_depend>
  <!-- launch/demo_robot.launch and the pinch rostest: link frames from /joint_states -->
  <exec_depend>robot_state_publisher</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>rosgraph_msgs</test_depend>
  <test_depend>rospy</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>diagnostic_msgs</test_depend>
</package>
