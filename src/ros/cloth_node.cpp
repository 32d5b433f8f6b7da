#include <sbd_cloth/core/self_collision.h>
#include <sbd_cloth/ros/cloth_node.h>
#include <sbd_cloth/ros/mesh_params.h>
#include <sbd_cloth/ros/parameters.h>
#include <sbd_cloth/ros/robot_colliders.h>
#include <sbd_cloth/ros/solver_params.h>
#include <tf2_eigen/tf2_eigen.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <utility>

namespace sbd_cloth {
namespace {

/// Seconds between two status lines, and of the overrun / falling-behind warnings' throttling.
constexpr double kStatusPeriod = 5.0;
/// Wall-clock seconds over which the achieved rate and the real-time factor are measured.
constexpr double kRateWindow = 1.0;
/// A falling-behind warning names self-collision as the cause when it took at least this share of the ticks.
constexpr double kSelfCollisionShareToName = 0.5;
/// Wall-clock seconds a service call waits for the tick that applies its command.
constexpr double kServiceTimeout = 5.0;
/// Messages of ~command the subscriber keeps before dropping the oldest: its callback only checks and queues
/// (tf lookups never block), so this holds a burst of commands, not a backlog.
constexpr uint32_t kCommandTopicQueue = 100;
/// Obstacles follow their tf frames this far behind ROS time, s, so that tf interpolates between two
/// broadcasts: a frame broadcast at 50 Hz (robot_state_publisher's default) sampled by 60 Hz ticks with the
/// latest transform moves in jerks (one tick in six stands still), and friction turns those jerks into drift:
/// a tray carrying a cloth 0.2 m overshot by 13 mm in the core with 50 Hz-quantised targets, 0.0 mm with smooth
/// ones. Any broadcast rate of at least 1 / kObstacleFrameDelay = 20 Hz is smoothed.
constexpr double kObstacleFrameDelay = 0.05;

/// Keys under the node's namespace that its libraries own: dynamic_reconfigure writes the live-tunable values there
/// (they persist on the master when the node restarts), diagnostic_updater reads ~diagnostic_period.
std::vector<std::string> acceptedForeignParameters(const ros::NodeHandle& nh) {
  std::vector<std::string> keys = {fullKey(nh, "diagnostic_period")};
  for (const auto& description : ClothConfig::__getParamDescriptions__()) {
    keys.push_back(fullKey(nh, description->name));
  }
  return keys;
}

void checkRate(const ros::NodeHandle& nh, const std::string& key, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    std::ostringstream message;
    message << fullKey(nh, key) << ": expected a finite number > 0 (Hz), got " << value;
    throw ParameterError(message.str());
  }
}

/// ~markers/edges: true, false or 'auto' (a boolean or a string, as YAML and rosparam write them).
EdgeMarkers readEdgeMarkers(const ros::NodeHandle& nh) {
  const std::string key = "markers/edges";
  declareParameter(nh, key, XmlRpc::XmlRpcValue("auto"));
  XmlRpc::XmlRpcValue value;
  if (!nh.getParam(key, value)) return EdgeMarkers::kAuto;
  if (value.getType() == XmlRpc::XmlRpcValue::TypeBoolean) {
    return static_cast<bool&>(value) ? EdgeMarkers::kOn : EdgeMarkers::kOff;
  }
  if (value.getType() == XmlRpc::XmlRpcValue::TypeString && static_cast<std::string&>(value) == "auto") {
    return EdgeMarkers::kAuto;
  }
  throw ParameterError(fullKey(nh, key) + ": expected true, false or 'auto' (the wireframe of ~markers), got " +
                       describeValue(value));
}

}  // namespace

ClothNode::ClothNode(ros::NodeHandle nh, ros::NodeHandle private_nh)
    : nh_(std::move(nh)), private_nh_(std::move(private_nh)) {}

ClothNode::~ClothNode() {
  pending_done_.notify_all();  // a service still waiting for a tick sees !ros::ok() and answers
  if (command_spinner_) command_spinner_->stop();
  if (command_topic_spinner_) command_topic_spinner_->stop();
  {
    std::lock_guard<std::mutex> lock(marker_mutex_);
    marker_stop_ = true;
  }
  marker_wake_.notify_all();
  if (marker_thread_.joinable()) marker_thread_.join();
}

ClothNodeOptions loadNodeOptions(const ros::NodeHandle& nh) {
  ClothNodeOptions options;
  options.frame_id = readString(nh, "frame_id", options.frame_id, "(the cloth frame)");
  if (options.frame_id.empty()) {
    throw ParameterError(fullKey(nh, "frame_id") + ": expected a frame name, got an empty string");
  }
  options.rate_hz = readDouble(nh, "rate", options.rate_hz, "(> 0, in Hz)");
  checkRate(nh, "rate", options.rate_hz);
  options.publish_rate_hz = readDouble(nh, "publish_rate", options.publish_rate_hz, "(> 0, in Hz)");
  checkRate(nh, "publish_rate", options.publish_rate_hz);
  options.grasp_frame_timeout =
      readDouble(nh, "grasp_frame_timeout", options.grasp_frame_timeout, "(> 0, in s)");
  if (!(std::isfinite(options.grasp_frame_timeout) && options.grasp_frame_timeout > 0.0)) {
    std::ostringstream message;
    message << fullKey(nh, "grasp_frame_timeout") << ": expected a finite number > 0 (s), got "
            << options.grasp_frame_timeout;
    throw ParameterError(message.str());
  }
  options.marker_edges = readEdgeMarkers(nh);
  return options;
}

bool ClothNode::init() {
  std::string mesh_description;
  SolverOptions solver_options;
  try {
    options_ = loadNodeOptions(private_nh_);
    LoadedMesh loaded = loadMeshParameters(private_nh_);
    for (const std::string& warning : loaded.warnings) ROS_WARN("%s", warning.c_str());
    mesh_ = std::move(loaded.mesh);
    mesh_description = std::move(loaded.description);
    solver_options = loadSolverOptions(private_nh_);
    obstacles_ = loadObstacles(private_nh_);
    for (ObstacleSpec& collider : loadRobotColliders(private_nh_)) obstacles_.push_back(std::move(collider));
    initial_pins_ = loadPins(private_nh_, mesh_.vertexCount());
    diagnostic_thresholds_ = loadDiagnosticThresholds(private_nh_);
    checkUnknownParameters(private_nh_, acceptedForeignParameters(private_nh_));
    solver_ = std::make_unique<ClothSolver>(mesh_, solver_options);
    std::vector<Obstacle> shapes;
    for (const ObstacleSpec& spec : obstacles_) shapes.push_back(spec.obstacle);
    solver_->setObstacles(shapes);
    // An obstacle on a tf frame touches nothing until its frame has been seen.
    obstacle_tracks_.assign(obstacles_.size(), FrameTrack());
    for (std::size_t i = 0; i < obstacles_.size(); ++i) {
      if (!obstacles_[i].frame.empty()) solver_->setObstacleEnabled(i, false);
    }
    for (const VertexIndex v : initial_pins_) solver_->pin(v);
  } catch (const std::exception& error) {  // ParameterError, MeshError; the solver's own checks as a backstop
    ROS_FATAL("%s; not starting", error.what());
    return false;
  }
  commands_ = std::make_unique<ClothCommands>(solver_.get(), options_.frame_id);
  markers_ = std::make_unique<ClothMarkers>(options_.frame_id, mesh_, solver_->topology(), solver_->obstacles(),
                                            drawsEdges(options_.marker_edges, mesh_.vertexCount()));
  state_.header.frame_id = options_.frame_id;
  for (const Triangle& t : mesh_.triangles)
    state_.triangles.insert(state_.triangles.end(), t.begin(), t.end());
  state_.positions.resize(mesh_.vertexCount());
  for (const ObstacleSpec& spec : obstacles_) state_.obstacle_names.push_back(spec.name);
  state_.obstacle_forces.resize(obstacles_.size());
  logSummary(mesh_description);

  // Only now that everything is valid: a refused config must not leave a publisher behind.
  diagnostics_ = std::make_unique<ClothDiagnostics>(nh_, private_nh_, options_.rate_hz, diagnostic_thresholds_);
  checkRigidityRange();
  tf_listener_ = std::make_unique<tf2_ros::TransformListener>(tf_buffer_);  // its own spinning thread
  markers_pub_ = private_nh_.advertise<visualization_msgs::MarkerArray>("markers", 1);
  state_pub_ = private_nh_.advertise<ClothState>("state", 10);

  reconfigure_server_ =
      std::make_unique<dynamic_reconfigure::Server<ClothConfig>>(reconfigure_mutex_, private_nh_);
  ClothConfig config;
  config.substeps = solver_options.substeps;
  config.iterations = solver_options.iterations;
  config.gravity_x = solver_options.gravity.x();
  config.gravity_y = solver_options.gravity.y();
  config.gravity_z = solver_options.gravity.z();
  config.stretch_compliance = solver_options.stretch_compliance;
  config.shear_compliance = solver_options.shear_compliance;
  config.bending_rigidity = solver_options.bending_rigidity;
  config.implicit_rigidity = solver_options.implicit_rigidity;
  config.spring_compliance = solver_options.bending.spring_compliance;
  config.bending_compliance = solver_options.bending.bending_compliance;
  config.strain_damping = solver_options.strain_damping;
  config.deformation_damping = solver_options.deformation_damping;
  config.air_drag = solver_options.air_drag;
  config.stretch_limit = solver_options.stretch_limit;
  config.self_collision_thickness = solver_options.self_collision.thickness;
  config.self_collision_friction = solver_options.self_collision.friction;
  reconfigure_server_->updateConfig(config);  // start from the start-up parameters, not the .cfg defaults
  reconfigure_server_->setCallback([this](const ClothConfig& c, uint32_t level) { onReconfigure(c, level); });
  pending_options_.reset();  // setCallback's immediate call repeats the start-up values: nothing to apply

  status_start_ = window_start_wall_ = ros::WallTime::now();
  window_start_ros_ = ros::Time::now();
  tick_timer_ = nh_.createTimer(ros::Duration(1.0 / options_.rate_hz), &ClothNode::onTick, this);
  marker_thread_ = std::thread([this] { markerLoop(); });
  marker_timer_ =
      nh_.createTimer(ros::Duration(1.0 / options_.publish_rate_hz), &ClothNode::onMarkerTimer, this);

  ros::NodeHandle command_nh(private_nh_);
  command_nh.setCallbackQueue(&command_queue_);
  command_service_ = command_nh.advertiseService("command", &ClothNode::onCommandService, this);
  reset_service_ = command_nh.advertiseService("reset", &ClothNode::onResetService, this);
  ros::NodeHandle command_topic_nh(private_nh_);
  command_topic_nh.setCallbackQueue(&command_topic_queue_);
  command_sub_ = command_topic_nh.subscribe("command", kCommandTopicQueue, &ClothNode::onCommandTopic, this);
  command_spinner_ = std::make_unique<ros::AsyncSpinner>(1, &command_queue_);
  command_spinner_->start();
  command_topic_spinner_ = std::make_unique<ros::AsyncSpinner>(1, &command_topic_queue_);
  command_topic_spinner_->start();
  return true;
}

namespace {

/// "lod, levels 2 (free) / 4 (held), 4712 springs (4632 static, 80 tight)" and the like.
std::string describeBending(const ClothSolver& solver) {
  std::ostringstream text;
  const BendingOptions& bending = solver.options().bending;
  text << bendingModelName(bending.model);
  if (bending.model == BendingModel::kAdaptive || bending.model == BendingModel::kLod) {
    const BendingLevels& levels = solver.bendingLevels();
    text << ", levels " << levels.loose << " (free) / " << levels.tight << " (held)"
         << (bending.loose_level == 0 ? " chosen from the mesh" : " as configured");
  }
  if (const SpringNetwork* springs = solver.springNetwork()) {
    text << ", " << springs->springs().size() << " springs (" << springs->staticCount() << " static, "
         << springs->tightCount() << " tight)";
  } else if (bending.model != BendingModel::kNone) {
    text << ", " << solver.bendingConstraintCount() << " edge elements";
  }
  return text.str();
}

}  // namespace

void ClothNode::checkRigidityRange() {
  const double dt = 1.0 / options_.rate_hz;
  const double ratio = solver_->bendingRigidityRatio(dt);
  const int exact_substeps = solver_->substepsForExactRigidity(dt);
  diagnostics_->rigidityRange(ratio, exact_substeps);
  if (ratio <= 1.0) return;
  const SolverOptions& o = solver_->options();
  // The rigidity's explicit step (docs/algorithm.md "Bending rigidity") is stable only for r_v <= 1; beyond,
  // a vertex gets G / r_v, and the bending length goes as G^(1/3).
  const std::string substeps_key = fullKey(private_nh_, "solver/substeps");
  ROS_WARN(
      "%s: %g N m is applied at down to 1/%.3g of itself where the cloth bends (a bending length down to "
      "%.0f %%): at %s = %d and %g Hz the substep is too long for this mesh's explicit rigidity step. "
      "%s >= %d gives the full rigidity (the step's cost grows with the substeps), and so does %s: true (a "
      "few sparse products per substep instead of one).",
      fullKey(private_nh_, "material/bending_rigidity").c_str(), o.bending_rigidity, ratio,
      100.0 / std::cbrt(ratio), substeps_key.c_str(), o.substeps, options_.rate_hz, substeps_key.c_str(),
      exact_substeps, fullKey(private_nh_, "solver/implicit_rigidity").c_str());
}

void ClothNode::logSummary(const std::string& mesh_description) const {
  const MeshTopology& topology = solver_->topology();
  const BoundingBox& bounds = topology.restBounds();
  std::ostringstream pins;
  for (const VertexIndex v : initial_pins_) pins << (pins.tellp() > 0 ? ", " : "") << v;
  ROS_INFO_STREAM("cloth mesh: " << mesh_description << "\n  " << mesh_.vertexCount() << " vertices, "
                                 << mesh_.triangleCount() << " triangles, " << topology.edges().size()
                                 << " edges, mean rest edge length " << topology.meanRestEdgeLength()
                                 << " m, rest bounds " << formatVec(bounds.min) << " .. "
                                 << formatVec(bounds.max) << " m, mass " << solver_->totalMass() << " kg"
                                 << "\n  solver: " << describeSolverOptions(solver_->options())
                                 << "\n  bending: " << describeBending(*solver_) << "\n  pins: ["
                                 << pins.str() << "] (" << solver_->pinnedVertices().size()
                                 << " vertices held), " << obstacles_.size() << " obstacle(s)"
                                 << "\n  frame '" << options_.frame_id << "', " << options_.rate_hz
                                 << " Hz ticks of " << 1e3 / options_.rate_hz << " ms, markers at "
                                 << options_.publish_rate_hz << " Hz on "
                                 << private_nh_.resolveName("markers")
                                 << (drawsEdges(options_.marker_edges, mesh_.vertexCount()) ? " (with"
                                                                                            : " (without")
                                 << " the wireframe), state on "
                                 << private_nh_.resolveName("state"));
}

// --- command thread
// -------------------------------------------------------------------------------------------

std::optional<Isometry3> ClothNode::lookupFrame(const std::string& frame, ros::Time* stamp) const {
  if (frame == options_.frame_id) {
    if (stamp) *stamp = ros::Time(0);
    return Isometry3::Identity();
  }
  try {
    // ros::Time(0): the latest transform tf has; no timeout, so this never blocks.
    const geometry_msgs::TransformStamped transform =
        tf_buffer_.lookupTransform(options_.frame_id, frame, ros::Time(0));
    if (stamp) *stamp = transform.header.stamp;
    const Isometry3 pose = tf2::transformToEigen(transform);
    if (!isFiniteRigidTransform(pose)) return std::nullopt;
    return pose;
  } catch (const tf2::TransformException& e) {
    ROS_DEBUG("tf lookup of '%s' in '%s' failed: %s", frame.c_str(), options_.frame_id.c_str(), e.what());
    return std::nullopt;
  }
}

std::optional<Isometry3> ClothNode::lookupFrameAt(const std::string& frame, const ros::Time& time) const {
  try {
    const Isometry3 pose = tf2::transformToEigen(tf_buffer_.lookupTransform(options_.frame_id, frame, time));
    if (isFiniteRigidTransform(pose)) return pose;
  } catch (const tf2::TransformException& e) {
    ROS_DEBUG("tf lookup of '%s' in '%s' at %.3f failed: %s", frame.c_str(), options_.frame_id.c_str(),
              time.toSec(), e.what());
  }
  return std::nullopt;
}

CommandResult ClothNode::submit(const std::shared_ptr<PendingCommand>& pending) {
  std::unique_lock<std::mutex> lock(pending_mutex_);
  pending_.push_back(pending);
  if (!pending->from_service) return CommandResult{true, "queued", {}};
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(kServiceTimeout);
  while (!pending->done && ros::ok()) {
    if (pending_done_.wait_until(lock, deadline) == std::cv_status::timeout && !pending->done) {
      if (pending->taken) {  // being applied right now: the result is moments away
        pending_done_.wait(lock, [&pending] { return pending->done; });
        break;
      }
      for (auto it = pending_.begin(); it != pending_.end(); ++it) {
        if (*it == pending) {
          pending_.erase(it);
          break;
        }
      }
      std::ostringstream message;
      message << "not applied: no simulation tick within " << kServiceTimeout
              << " s (is ROS time advancing? with /use_sim_time, is /clock published?)";
      return CommandResult{false, message.str(), {}};
    }
  }
  if (!pending->done) return CommandResult{false, "not applied: the node is shutting down", {}};
  return pending->result;
}

void ClothNode::onCommandTopic(const ClothCommand::ConstPtr& command) {
  auto pending = std::make_shared<PendingCommand>();
  const std::string error = prepareCommand(
      *command, mesh_.vertexCount(), options_.frame_id,
      [this](const std::string& frame) { return lookupFrame(frame); }, &pending->command);
  if (!error.empty()) {
    ROS_WARN("%s: %s command refused: %s", command_sub_.getTopic().c_str(),
             actionName(command->action).c_str(), error.c_str());
    return;
  }
  submit(pending);
}

bool ClothNode::onCommandService(Command::Request& request, Command::Response& response) {
  auto pending = std::make_shared<PendingCommand>();
  pending->from_service = true;
  const std::string error = prepareCommand(
      request.command, mesh_.vertexCount(), options_.frame_id,
      [this](const std::string& frame) { return lookupFrame(frame); }, &pending->command);
  const CommandResult result = error.empty() ? submit(pending) : CommandResult{false, error, {}};
  response.success = result.success;
  response.message = result.message;
  response.vertices.assign(result.vertices.begin(), result.vertices.end());
  if (!result.success) {
    ROS_WARN("%s: %s refused: %s", command_service_.getService().c_str(),
             actionName(request.command.action).c_str(), result.message.c_str());
  }
  return true;  // a refused command is a valid answer, not a failed call
}

bool ClothNode::onResetService(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& response) {
  auto pending = std::make_shared<PendingCommand>();
  pending->reset = true;
  pending->from_service = true;
  const CommandResult result = submit(pending);
  response.success = result.success;
  response.message = result.message;
  return true;
}

// --- main thread
// ----------------------------------------------------------------------------------------------

void ClothNode::onReconfigure(const ClothConfig& config, uint32_t /*level*/) {
  SolverOptions options = pending_options_ ? *pending_options_ : solver_->options();
  options.substeps = config.substeps;
  options.iterations = config.iterations;
  options.gravity = Vec3(config.gravity_x, config.gravity_y, config.gravity_z);
  options.stretch_compliance = config.stretch_compliance;
  options.shear_compliance = config.shear_compliance;
  options.bending_rigidity = config.bending_rigidity;
  options.implicit_rigidity = config.implicit_rigidity;
  options.bending.spring_compliance = config.spring_compliance;
  options.bending.bending_compliance = config.bending_compliance;
  options.strain_damping = config.strain_damping;
  options.deformation_damping = config.deformation_damping;
  options.air_drag = config.air_drag;
  options.stretch_limit = config.stretch_limit;
  options.self_collision.thickness = config.self_collision_thickness;
  options.self_collision.friction = config.self_collision_friction;
  pending_options_ = options;  // applied by the next tick, between two steps
}

void ClothNode::applyPending() {
  if (pending_options_) {
    try {
      solver_->setOptions(*pending_options_);
      ROS_INFO("live tuning applied: %s", describeSolverOptions(solver_->options()).c_str());
      checkRigidityRange();
    } catch (const std::exception& e) {
      ROS_WARN("live tuning refused, the previous options stay: %s", e.what());
    }
    pending_options_.reset();
  }

  std::deque<std::shared_ptr<PendingCommand>> batch;
  {
    std::lock_guard<std::mutex> lock(pending_mutex_);
    batch.swap(pending_);
    for (const auto& pending : batch) pending->taken = true;
  }
  if (batch.empty()) return;
  const FrameLookup lookup = [this](const std::string& frame) { return lookupFrame(frame); };
  for (const auto& pending : batch) {
    CommandResult result;
    if (pending->reset) {
      try {
        commands_->reset(mesh_.positions, initial_pins_);
        ticks_since_reset_ = 0;
        result = CommandResult{true, "back to the initial mesh and pins, every grasp released", {}};
      } catch (const std::exception& e) {
        result = CommandResult{false, std::string("reset failed: ") + e.what(), {}};
      }
    } else {
      result = commands_->apply(pending->command, lookup);
      if (result.success) {
        ROS_INFO("%s: %s", actionName(pending->command.action).c_str(), result.message.c_str());
      } else if (!pending->from_service) {
        ROS_WARN("%s: %s command refused: %s", command_sub_.getTopic().c_str(),
                 actionName(pending->command.action).c_str(), result.message.c_str());
      }
    }
    std::lock_guard<std::mutex> lock(pending_mutex_);
    pending->result = std::move(result);
    pending->done = true;
  }
  pending_done_.notify_all();
}

void ClothNode::updateGraspTargets(const ros::Time& now) {
  for (Grasp& grasp : commands_->grasps()) {
    ros::Time stamp;
    const std::optional<Isometry3> pose = lookupFrame(grasp.follow_frame, &stamp);
    // A static transform has stamp 0 and never goes stale.
    const bool fresh = pose && (stamp.isZero() || (now - stamp).toSec() <= options_.grasp_frame_timeout);
    if (fresh) {
      if (grasp.frame_lost) {
        ROS_INFO("grasp '%s': frame '%s' is back", grasp.id.c_str(), grasp.follow_frame.c_str());
      }
      grasp.pose = *pose;
      grasp.frame_lost = false;
    } else {
      grasp.frame_lost = true;
      ROS_WARN_THROTTLE(
          2.0, "grasp '%s': no transform of frame '%s' to '%s' in the last %g s; holding its last pose",
          grasp.id.c_str(), grasp.follow_frame.c_str(), options_.frame_id.c_str(),
          options_.grasp_frame_timeout);
    }
    solver_->setGroupTarget(grasp.group, grasp.pose);
  }
}

void ClothNode::updateObstacleTargets(const ros::Time& now) {
  for (std::size_t i = 0; i < obstacles_.size(); ++i) {
    const ObstacleSpec& spec = obstacles_[i];
    if (spec.frame.empty()) continue;
    FrameTrack& track = obstacle_tracks_[i];
    ros::Time stamp;
    std::optional<Isometry3> frame_pose = lookupFrame(spec.frame, &stamp);  // the latest: is it fresh?
    const bool fresh =
        frame_pose && (stamp.isZero() || (now - stamp).toSec() <= options_.grasp_frame_timeout);
    if (fresh && !stamp.isZero() && now.toSec() > kObstacleFrameDelay) {
      // Interpolated by tf between the broadcasts around that time; the latest when tf has nothing that old.
      const std::optional<Isometry3> delayed = lookupFrameAt(spec.frame, now - ros::Duration(kObstacleFrameDelay));
      if (delayed) frame_pose = delayed;
    }
    if (!fresh) {
      track.lost = true;
      if (track.seen) {
        ROS_WARN_THROTTLE(2.0,
                          "obstacle '%s': no transform of frame '%s' to '%s' in the last %g s; holding its last "
                          "pose",
                          spec.name.c_str(), spec.frame.c_str(), options_.frame_id.c_str(),
                          options_.grasp_frame_timeout);
      } else {
        ROS_WARN_THROTTLE(2.0, "obstacle '%s': waiting for tf frame '%s' (in '%s'); it touches nothing until then",
                          spec.name.c_str(), spec.frame.c_str(), options_.frame_id.c_str());
      }
      continue;  // the solver keeps the last target: the obstacle stays where it is
    }
    const Isometry3 pose = *frame_pose * spec.obstacle.pose;
    if (!track.seen) {
      solver_->placeObstacle(i, pose);  // appears there, without sweeping from its configured pose
      solver_->setObstacleEnabled(i, true);
      track.seen = true;
    } else {
      if (track.lost) ROS_INFO("obstacle '%s': frame '%s' is back", spec.name.c_str(), spec.frame.c_str());
      solver_->setObstacleTarget(i, pose);
    }
    track.lost = false;
  }
}

void ClothNode::onTick(const ros::TimerEvent& /*event*/) {
  const ros::WallTime start = ros::WallTime::now();
  const ros::Time now = ros::Time::now();
  applyPending();
  updateGraspTargets(now);
  updateObstacleTargets(now);
  solver_->step(1.0 / options_.rate_hz);
  ++ticks_since_reset_;
  publishState(now);
  const double tick_time = (ros::WallTime::now() - start).toSec();
  last_tick_wall_time_ = tick_time;
  monitor(tick_time);
  diagnostics_->tick(tick_time, solver_->metrics(), mesh_.triangleCount(), commands_->grasps());
}

void ClothNode::publishState(const ros::Time& stamp) {
  if (state_pub_.getNumSubscribers() == 0) return;
  const std::vector<Vec3>& positions = solver_->positions();
  const StepMetrics& metrics = solver_->metrics();
  state_.header.stamp = stamp;
  for (std::size_t v = 0; v < positions.size(); ++v) {
    state_.positions[v].x = positions[v].x();
    state_.positions[v].y = positions[v].y();
    state_.positions[v].z = positions[v].z();
  }
  const std::vector<VertexIndex> pinned = solver_->pinnedVertices();
  state_.pinned.assign(pinned.begin(), pinned.end());
  state_.grasp_ids.clear();
  state_.grasp_forces.clear();
  for (const Grasp& grasp : commands_->grasps()) {
    state_.grasp_ids.push_back(grasp.id);
    const Vec3 force = solver_->groupForce(grasp.group);
    geometry_msgs::Vector3 f;
    f.x = force.x();
    f.y = force.y();
    f.z = force.z();
    state_.grasp_forces.push_back(f);
  }
  for (std::size_t i = 0; i < obstacles_.size(); ++i) {
    const Vec3 force = solver_->obstacleForce(i);
    state_.obstacle_forces[i].x = force.x();
    state_.obstacle_forces[i].y = force.y();
    state_.obstacle_forces[i].z = force.z();
  }
  state_.max_stretch = metrics.max_stretch;
  state_.degenerate_triangles = static_cast<std::uint32_t>(metrics.degenerate_triangles);
  state_.self_contacts = static_cast<std::uint32_t>(metrics.self_contacts);
  state_.kinetic_energy = metrics.kinetic_energy;
  state_.step_time = last_tick_wall_time_;  // the previous tick's total; this one is still running
  state_.sim_time = static_cast<double>(ticks_since_reset_) / options_.rate_hz;
  state_.achieved_rate = achieved_rate_;
  state_.real_time_factor = real_time_factor_;
  state_pub_.publish(state_);
}

// On the tick thread, between two ticks: only a copy of the state (240 kB at 100 x 100, into reused buffers).
void ClothNode::onMarkerTimer(const ros::TimerEvent& /*event*/) {
  if (markers_pub_.getNumSubscribers() == 0) return;  // filling the points and colours is the cost
  {
    std::lock_guard<std::mutex> lock(marker_mutex_);
    marker_frame_.positions = solver_->positions();
    marker_frame_.pinned = solver_->pinnedVertices();
    marker_frame_.grasped = commands_->graspedVertices();
    marker_frame_.obstacles = solver_->obstacles();
    marker_frame_.obstacle_enabled.resize(obstacles_.size());
    for (std::size_t i = 0; i < obstacles_.size(); ++i)
      marker_frame_.obstacle_enabled[i] = solver_->obstacleEnabled(i);
    marker_frame_.stamp = ros::Time::now();
    marker_frame_ready_ = true;
  }
  marker_wake_.notify_one();
}

// The marker thread: converts the latest frame and publishes it (roscpp's Publisher is thread-safe). Only
// this thread touches markers_ after start().
void ClothNode::markerLoop() {
  MarkerFrame frame;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(marker_mutex_);
      marker_wake_.wait(lock, [this] { return marker_stop_ || marker_frame_ready_; });
      if (marker_stop_) return;
      std::swap(frame, marker_frame_);  // both keep their capacity: no allocation after the first frames
      marker_frame_ready_ = false;
    }
    markers_->updateObstacles(frame.obstacles, frame.obstacle_enabled);
    markers_pub_.publish(markers_->update(frame.positions, frame.pinned, frame.grasped, frame.stamp));
    ++marker_publishes_;
  }
}

// A cloth crushed into a heap that fills self-collision's work bound step after step (grasps and pins pulling
// it together) gets a thirty-second of the bound, so that the ticks keep the rate (SelfCollision::kWadSteps);
// its layers may then pass through each other. Said once when it starts and once when it ends.
void ClothNode::reportWad() {
  const SelfCollision* detector = solver_->selfCollision();
  const bool wad = detector != nullptr && solver_->options().self_collision.enabled && detector->inWad();
  if (wad == reported_wad_) return;
  reported_wad_ = wad;
  if (wad) {
    ROS_WARN(
        "self-collision: the cloth is crushed into a heap that ran out of the work bound at %d steps in a "
        "row; until it comes apart it gets a thirty-second of the bound, so that the ticks keep ~rate, and "
        "its layers may pass through each other there",
        detector->stepsOverBudget());
  } else {
    ROS_INFO("self-collision: the heap came apart; the full work bound is back");
  }
}

void ClothNode::monitor(double tick_wall_time) {
  const double period = 1.0 / options_.rate_hz;
  if (tick_wall_time > period) {
    ROS_WARN_THROTTLE(kStatusPeriod, "a tick took %.1f ms, longer than the %.1f ms period of ~rate %g Hz",
                      1e3 * tick_wall_time, 1e3 * period, options_.rate_hz);
  }
  ++window_ticks_;
  ++status_ticks_;
  window_tick_time_ += tick_wall_time;
  window_self_collision_time_ += solver_->metrics().self_collision_time;
  status_self_collision_time_ += solver_->metrics().self_collision_time;
  reportWad();
  sum_tick_wall_time_ += tick_wall_time;
  max_tick_wall_time_ = std::max(max_tick_wall_time_, tick_wall_time);
  const ros::WallTime wall_now = ros::WallTime::now();
  const double wall_elapsed = (wall_now - window_start_wall_).toSec();
  if (wall_elapsed >= kRateWindow) {
    const ros::Time ros_now = ros::Time::now();
    const double ros_elapsed = (ros_now - window_start_ros_).toSec();
    achieved_rate_ = window_ticks_ / wall_elapsed;
    real_time_factor_ = window_ticks_ * period / wall_elapsed;
    const double asked_ticks = ros_elapsed * options_.rate_hz;
    diagnostics_->rateWindow({achieved_rate_, asked_ticks > 0.0 ? window_ticks_ / asked_ticks : 1.0,
                              real_time_factor_});
    // ROS time asked for ros_elapsed * rate ticks (fewer under a slow /clock); fewer than that is falling
    // behind.
    if (window_ticks_ < diagnostic_thresholds_.rate_fraction * asked_ticks) {
      // Name the likeliest cause: self-collision of a cloth folded or heaped onto itself can cost several
      // times the cloth alone (docs/results.md), and only the user can trade it away.
      const double self_collision_share =
          window_tick_time_ > 0.0 ? window_self_collision_time_ / window_tick_time_ : 0.0;
      char cause[256] = "";
      if (self_collision_share >= kSelfCollisionShareToName) {
        std::snprintf(
            cause, sizeof cause,
            "; self-collision took %.0f %% of the ticks' time (a cloth folded or heaped onto itself): "
            "~self_collision/enabled false, a coarser mesh or a lower ~rate make the ticks shorter",
            100.0 * self_collision_share);
      }
      ROS_WARN_THROTTLE(kStatusPeriod,
                        "falling behind: %d ticks in %.2f s of ROS time instead of %.0f (%.1f Hz of %g Hz, "
                        "real-time factor %.2f)%s",
                        window_ticks_, ros_elapsed, ros_elapsed * options_.rate_hz, achieved_rate_,
                        options_.rate_hz, real_time_factor_, cause);
    }
    window_start_wall_ = wall_now;
    window_start_ros_ = ros_now;
    window_ticks_ = 0;
    window_tick_time_ = 0.0;
    window_self_collision_time_ = 0.0;
  }
  const double status_elapsed = (wall_now - status_start_).toSec();
  if (status_elapsed < kStatusPeriod) return;
  ROS_INFO(
      "%.1f Hz (real-time factor %.2f), tick %.2f ms mean / %.2f ms max of %.1f ms (self-collision %.2f ms "
      "mean); max stretch %.3f, %d degenerate, %d self-contacts; markers %.1f Hz to %u subscriber(s), "
      "state to %u",
      achieved_rate_, real_time_factor_, 1e3 * sum_tick_wall_time_ / std::max(1, status_ticks_),
      1e3 * max_tick_wall_time_, 1e3 * period, 1e3 * status_self_collision_time_ / std::max(1, status_ticks_),
      solver_->metrics().max_stretch, solver_->metrics().degenerate_triangles,
      solver_->metrics().self_contacts, marker_publishes_.exchange(0) / status_elapsed,
      markers_pub_.getNumSubscribers(), state_pub_.getNumSubscribers());
  status_start_ = wall_now;
  status_ticks_ = 0;
  sum_tick_wall_time_ = 0.0;
  status_self_collision_time_ = 0.0;
  max_tick_wall_time_ = 0.0;
}

}  // namespace sbd_cloth
