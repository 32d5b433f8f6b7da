// The node's health on /diagnostics (ROS adapter, diagnostic_updater): three statuses, published about once a
// second from the tick (so rqt_robot_monitor and the diagnostic aggregator show them):
//   "<node>: simulation"  achieved rate against ~rate (WARN below 90 % of the ticks ROS time asked for),
//                         tick time
//   "<node>: cloth"       max stretch and degenerate triangles (WARN above ~diagnostics/max_stretch and
//                         ~diagnostics/degenerate_fraction), NaN recoveries (ERROR when one happened since
//                         the last report), the fraction of the bending rigidity the substeps allow
//   "<node>: grasps"      active grasps and their frames (WARN while a frame is lost)
// The thresholds are parameters (loadDiagnosticThresholds); docs/node.md "Diagnostics" lists every value.
#pragma once

#include <diagnostic_updater/diagnostic_updater.h>
#include <ros/node_handle.h>
#include <sbd_cloth/core/metrics.h>
#include <sbd_cloth/ros/commands.h>

#include <cstddef>
#include <vector>

namespace sbd_cloth {

/// When the statuses leave OK (defaults are documented in docs/node.md and config/default.yaml).
struct DiagnosticThresholds {
  /// The cloth status is WARN above this max edge stretch (current / rest length).
  double max_stretch = 1.5;
  /// ... and when more than this fraction of the triangles is degenerate.
  double degenerate_fraction = 0.01;
  /// The simulation status is WARN below this fraction of the ticks ROS time asked for (the node's own
  /// falling-behind warning uses the same fraction).
  double rate_fraction = 0.9;
};

/// Reads diagnostics/max_stretch (> 1) and diagnostics/degenerate_fraction (in [0, 1]).
/// \throw ParameterError naming the key.
DiagnosticThresholds loadDiagnosticThresholds(const ros::NodeHandle& nh);

/// What one rate window measured (ClothNode::monitor, about once per wall-clock second).
struct RateWindow {
  double achieved_rate = 0.0;     ///< Hz, ticks per wall-clock second
  double asked_fraction = 1.0;    ///< ticks made / ticks ROS time asked for
  double real_time_factor = 0.0;  ///< simulated s per wall-clock s
};

class ClothDiagnostics {
 public:
  /// Advertises /diagnostics (through diagnostic_updater, which reads ~diagnostic_period).
  ClothDiagnostics(const ros::NodeHandle& nh, const ros::NodeHandle& private_nh, double rate_hz,
                   const DiagnosticThresholds& thresholds);

  /// Every tick: its wall time, the solver's metrics after it, the triangle count and the grasps; publishes
  /// when the updater's period has passed.
  void tick(double tick_wall_time, const StepMetrics& metrics, std::size_t triangle_count,
            const std::vector<Grasp>& grasps);
  /// Every rate window.
  void rateWindow(const RateWindow& window) { window_ = window; }
  /// At start-up and after live tuning: ClothSolver::bendingRigidityRatio at the node's rate and
  /// substepsForExactRigidity (the cloth status shows the fraction of the rigidity the cloth gets).
  void rigidityRange(double ratio, int exact_substeps) {
    rigidity_ratio_ = ratio;
    exact_substeps_ = exact_substeps;
  }

 private:
  void simulationStatus(diagnostic_updater::DiagnosticStatusWrapper& status);
  void clothStatus(diagnostic_updater::DiagnosticStatusWrapper& status);
  void graspStatus(diagnostic_updater::DiagnosticStatusWrapper& status);

  double rate_hz_;
  DiagnosticThresholds thresholds_;
  diagnostic_updater::Updater updater_;
  RateWindow window_;
  // Since the last report (reset when the statuses are published).
  int ticks_ = 0;
  double sum_tick_time_ = 0.0;
  double max_tick_time_ = 0.0;
  // Latest tick.
  StepMetrics metrics_;
  std::size_t triangle_count_ = 0;
  std::vector<Grasp> grasps_;
  int reported_recoveries_ = 0;  ///< recoveries at the last cloth report
  double rigidity_ratio_ = 0.0;
  int exact_substeps_ = 0;
};

}  // namespace sbd_cloth
