// The sbd_cloth ROS node: a thin scheduler around the core solver. It reads its parameters once, then one
// ros::Timer at ~rate (ROS time, so /use_sim_time works) applies the queued commands, moves the grasps to
// their tf frames, advances the solver by exactly 1 / ~rate and publishes ~state; a second timer at
// ~publish_rate publishes ~markers (only while someone subscribes). The whole API (parameters, topics,
// services, frames) is documented in docs/node.md.
//
// Threads: the timers and dynamic_reconfigure run in the main thread (ros::spin), so only they touch the
// solver. The ~command topic and the ~command and ~reset services have their own callback queue and spinner
// thread: a callback checks its command (prepareCommand(), tf lookups never block), queues it and, for the
// services, waits (bounded, kServiceTimeout of wall time) until the next tick has applied it, so that the
// response says what the solver actually did. A command that times out before a tick took it is dropped.
#pragma once

#include <dynamic_reconfigure/server.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <sbd_cloth/ClothCommand.h>
#include <sbd_cloth/ClothConfig.h>
#include <sbd_cloth/ClothState.h>
#include <sbd_cloth/Command.h>
#include <sbd_cloth/core/cloth_solver.h>
#include <sbd_cloth/core/mesh.h>
#include <sbd_cloth/ros/cloth_diagnostics.h>
#include <sbd_cloth/ros/commands.h>
#include <sbd_cloth/ros/marker_conversion.h>
#include <sbd_cloth/ros/solver_params.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <atomic>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace sbd_cloth {

/// Node-level options (the mesh and the solver have their own readers).
struct ClothNodeOptions {
  std::string frame_id = "world";    ///< the cloth frame: positions, markers, obstacles, gravity
  double rate_hz = 60.0;             ///< simulation ticks per second; each advances 1 / rate_hz s
  double publish_rate_hz = 30.0;     ///< ~markers per second
  double grasp_frame_timeout = 0.5;  ///< s of ROS time after which a grasp frame counts as lost
  EdgeMarkers marker_edges = EdgeMarkers::kAuto;  ///< the ~markers wireframe (drawsEdges())
};

/// Reads frame_id, rate, publish_rate, grasp_frame_timeout and markers/edges. \throw ParameterError naming the
/// key.
ClothNodeOptions loadNodeOptions(const ros::NodeHandle& nh);

class ClothNode {
 public:
  /// `nh` for the timers, `private_nh` ("~") for parameters, topics and services.
  ClothNode(ros::NodeHandle nh, ros::NodeHandle private_nh);
  ~ClothNode();

  /// Reads and validates every parameter, builds the mesh and the solver and logs a summary once; then
  /// advertises and starts the timers. On any error it logs one ROS_FATAL line naming the key and returns
  /// false before advertising anything.
  bool init();

 private:
  /// A command or reset waiting for the next tick; the service callback waits on `done`.
  struct PendingCommand {
    bool reset = false;
    PreparedCommand command;
    bool from_service = false;
    bool taken = false;  ///< the timer has started applying it (it can no longer be dropped)
    bool done = false;
    CommandResult result;
  };

  void logSummary(const std::string& mesh_description) const;
  /// Gives the diagnostics the fraction of the bending rigidity the cloth gets at the node's rate
  /// (ClothSolver::bendingRigidityRatio), and ROS_WARNs when the substeps are too few for all of it, naming
  /// the substeps that would do.
  void checkRigidityRange();

  // --- callbacks of the command thread: check, queue, (services) wait for the result
  void onCommandTopic(const ClothCommand::ConstPtr& command);
  bool onCommandService(Command::Request& request, Command::Response& response);
  bool onResetService(std_srvs::Trigger::Request& request, std_srvs::Trigger::Response& response);
  /// Queues `pending`; for a service waits up to kServiceTimeout for the tick to apply it.
  CommandResult submit(const std::shared_ptr<PendingCommand>& pending);
  /// Latest pose of `frame` in the cloth frame, never blocking; nothing if tf cannot transform it.
  std::optional<Isometry3> lookupFrame(const std::string& frame, ros::Time* stamp = nullptr) const;
  /// Pose of `frame` at `time`, interpolated by tf (never blocking); nothing if tf has no data around it.
  std::optional<Isometry3> lookupFrameAt(const std::string& frame, const ros::Time& time) const;

  // --- main thread
  void onReconfigure(const ClothConfig& config, uint32_t level);
  void onTick(const ros::TimerEvent& event);
  void applyPending();
  void updateGraspTargets(const ros::Time& now);
  /// Moves every obstacle that has a tf frame to its frame's latest pose (a lost frame: holds, with a
  /// throttled warning; a frame never seen: the obstacle stays disabled).
  void updateObstacleTargets(const ros::Time& now);
  void publishState(const ros::Time& stamp);
  void onMarkerTimer(const ros::TimerEvent& event);
  /// Achieved rate, real-time factor, overrun and falling-behind warnings, the periodic status line.
  void monitor(double tick_wall_time);
  void reportWad();

  ros::NodeHandle nh_;
  ros::NodeHandle private_nh_;
  ClothNodeOptions options_;

  ClothMesh mesh_;
  std::vector<VertexIndex> initial_pins_;
  std::vector<ObstacleSpec> obstacles_;  ///< ~obstacles, then the robot's colliders (solver order)
  /// Per obstacle with a frame: seen at least once, lost now.
  struct FrameTrack {
    bool seen = false;
    bool lost = false;
  };
  std::vector<FrameTrack> obstacle_tracks_;
  std::unique_ptr<ClothSolver> solver_;
  std::unique_ptr<ClothCommands> commands_;
  std::unique_ptr<ClothMarkers> markers_;
  DiagnosticThresholds diagnostic_thresholds_;
  std::unique_ptr<ClothDiagnostics> diagnostics_;  ///< /diagnostics, made once the config is valid
  ClothState state_;  ///< triangles and frame set once, the rest refilled per tick

  tf2_ros::Buffer tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;

  ros::Publisher markers_pub_;
  ros::Publisher state_pub_;
  ros::Timer tick_timer_;
  ros::Timer marker_timer_;

  // Live tuning (main thread): the server calls onReconfigure, which the next tick applies.
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<ClothConfig>> reconfigure_server_;
  std::optional<SolverOptions> pending_options_;

  // Command thread -> main thread.
  std::mutex pending_mutex_;
  std::condition_variable pending_done_;
  std::deque<std::shared_ptr<PendingCommand>> pending_;

  // Rate bookkeeping (main thread).
  std::uint64_t ticks_since_reset_ = 0;
  double last_tick_wall_time_ = 0.0;
  double achieved_rate_ = 0.0;
  double real_time_factor_ = 0.0;
  ros::WallTime window_start_wall_;
  ros::Time window_start_ros_;
  int window_ticks_ = 0;
  double window_tick_time_ = 0.0;            // wall time of the window's ticks, s
  double window_self_collision_time_ = 0.0;  // of which the solver's self-collision, s
  int status_ticks_ = 0;
  double max_tick_wall_time_ = 0.0;
  bool reported_wad_ = false;  // the last self-collision wad state logged (reportWad())
  double sum_tick_wall_time_ = 0.0;
  double status_self_collision_time_ = 0.0;  // the solver's self-collision within sum_tick_wall_time_, s
  std::atomic<int> marker_publishes_{0};  // counted by the marker thread, read and reset by the status line
  ros::WallTime status_start_;

  // Marker thread: the tick thread's marker timer copies the state into `marker_frame_` and wakes it; it
  // converts and publishes off the tick thread (1.7 MB of points and colours at 100 x 100, 3.2 MB with the
  // wireframe). A frame it has not taken yet is overwritten by the next one: markers never queue up behind the
  // simulation.
  struct MarkerFrame {
    std::vector<Vec3> positions;
    std::vector<VertexIndex> pinned, grasped;
    std::vector<Obstacle> obstacles;  // at their current poses
    std::vector<bool> obstacle_enabled;
    ros::Time stamp;
  };
  void markerLoop();
  std::mutex marker_mutex_;
  std::condition_variable marker_wake_;
  MarkerFrame marker_frame_;
  bool marker_frame_ready_ = false;
  bool marker_stop_ = false;
  std::thread marker_thread_;

  // Declared last: destroyed (stopped) first, before anything their callbacks use. The services wait for a
  // tick in their callbacks, so the topic has its own queue and thread: sharing one, the topic's messages
  // piled up behind each waiting service call and the oldest were dropped.
  ros::CallbackQueue command_queue_;        // the services
  ros::CallbackQueue command_topic_queue_;  // the ~command topic
  ros::Subscriber command_sub_;
  ros::ServiceServer command_service_;
  ros::ServiceServer reset_service_;
  std::unique_ptr<ros::AsyncSpinner> command_spinner_;
  std::unique_ptr<ros::AsyncSpinner> command_topic_spinner_;
};

}  // namespace sbd_cloth
