#include <sbd_cloth/ros/cloth_diagnostics.h>
#include <sbd_cloth/ros/parameters.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace sbd_cloth {

using diagnostic_msgs::DiagnosticStatus;
using diagnostic_updater::DiagnosticStatusWrapper;

DiagnosticThresholds loadDiagnosticThresholds(const ros::NodeHandle& nh) {
  DiagnosticThresholds t;
  t.max_stretch = readDouble(nh, "diagnostics/max_stretch", t.max_stretch, "(> 1, current / rest length)");
  if (!(std::isfinite(t.max_stretch) && t.max_stretch > 1.0)) {
    std::ostringstream message;
    message << fullKey(nh, "diagnostics/max_stretch") << ": expected a finite number > 1 (a stretch ratio), got "
            << t.max_stretch;
    throw ParameterError(message.str());
  }
  t.degenerate_fraction = readDouble(nh, "diagnostics/degenerate_fraction", t.degenerate_fraction,
                                     "(0 .. 1, fraction of the triangles)");
  if (!(t.degenerate_fraction >= 0.0 && t.degenerate_fraction <= 1.0)) {
    std::ostringstream message;
    message << fullKey(nh, "diagnostics/degenerate_fraction") << ": expected a number in [0, 1], got "
            << t.degenerate_fraction;
    throw ParameterError(message.str());
  }
  return t;
}

ClothDiagnostics::ClothDiagnostics(const ros::NodeHandle& nh, const ros::NodeHandle& private_nh, double rate_hz,
                                   const DiagnosticThresholds& thresholds)
    : rate_hz_(rate_hz), thresholds_(thresholds), updater_(nh, private_nh) {
  updater_.setHardwareID("none");  // a simulation: no device behind it
  updater_.add("simulation", this, &ClothDiagnostics::simulationStatus);
  updater_.add("cloth", this, &ClothDiagnostics::clothStatus);
  updater_.add("grasps", this, &ClothDiagnostics::graspStatus);
}

void ClothDiagnostics::tick(double tick_wall_time, const StepMetrics& metrics, std::size_t triangle_count,
                            const std::vector<Grasp>& grasps) {
  ++ticks_;
  sum_tick_time_ += tick_wall_time;
  max_tick_time_ = std::max(max_tick_time_, tick_wall_time);
  metrics_ = metrics;
  triangle_count_ = triangle_count;
  grasps_ = grasps;
  updater_.update();  // publishes only once its period (~diagnostic_period, 1 s) has passed
}

void ClothDiagnostics::simulationStatus(DiagnosticStatusWrapper& status) {
  const double period_ms = 1e3 / rate_hz_;
  const double mean_ms = ticks_ > 0 ? 1e3 * sum_tick_time_ / ticks_ : 0.0;
  std::ostringstream summary;
  summary.precision(3);
  summary << window_.achieved_rate << " Hz of " << rate_hz_ << " Hz, " << 100.0 * window_.asked_fraction
          << " % of the ticks ROS time asked for; tick " << mean_ms << " ms mean of " << period_ms << " ms";
  if (window_.asked_fraction < thresholds_.rate_fraction) {
    status.summary(DiagnosticStatus::WARN, "falling behind: " + summary.str());
  } else {
    status.summary(DiagnosticStatus::OK, summary.str());
  }
  status.add("achieved rate (Hz)", window_.achieved_rate);
  status.add("rate (Hz)", rate_hz_);
  status.add("ticks asked for by ROS time (%)", 100.0 * window_.asked_fraction);
  status.add("real-time factor", window_.real_time_factor);
  status.add("tick time mean (ms)", mean_ms);
  status.add("tick time max (ms)", 1e3 * max_tick_time_);
  status.add("tick period (ms)", period_ms);
  status.add("ticks since last report", ticks_);
  ticks_ = 0;
  sum_tick_time_ = 0.0;
  max_tick_time_ = 0.0;
}

void ClothDiagnostics::clothStatus(DiagnosticStatusWrapper& status) {
  const int new_recoveries = metrics_.recoveries - reported_recoveries_;
  reported_recoveries_ = metrics_.recoveries;
  const double degenerate_limit = thresholds_.degenerate_fraction * static_cast<double>(triangle_count_);
  std::ostringstream summary;
  summary.precision(4);
  if (new_recoveries > 0) {
    summary << new_recoveries << " NaN recovery(ies) since the last report: a step produced a non-finite value"
            << " and was rolled back (velocities zeroed); " << metrics_.recoveries << " in all";
    status.summary(DiagnosticStatus::ERROR, summary.str());
  } else if (metrics_.max_stretch > thresholds_.max_stretch) {
    summary << "over-stretched: max stretch " << metrics_.max_stretch << " > " << thresholds_.max_stretch;
    status.summary(DiagnosticStatus::WARN, summary.str());
  } else if (static_cast<double>(metrics_.degenerate_triangles) > degenerate_limit) {
    summary << metrics_.degenerate_triangles << " degenerate triangles of " << triangle_count_ << " (more than "
            << 100.0 * thresholds_.degenerate_fraction << " %)";
    status.summary(DiagnosticStatus::WARN, summary.str());
  } else {
    summary << "max stretch " << metrics_.max_stretch << ", " << metrics_.degenerate_triangles
            << " degenerate triangles";
    status.summary(DiagnosticStatus::OK, summary.str());
  }
  status.add("max stretch", metrics_.max_stretch);
  status.add("max stretch WARN above", thresholds_.max_stretch);
  status.add("degenerate triangles", metrics_.degenerate_triangles);
  status.add("degenerate triangles WARN above", degenerate_limit);
  status.add("triangles", triangle_count_);
  status.add("NaN recoveries", metrics_.recoveries);
  status.add("kinetic energy (J)", metrics_.kinetic_energy);
  // Not a WARN: the node logs it at start-up, and a fine mesh at few substeps is a choice (speed), not a
  // fault.
  status.add("bending rigidity applied (fraction, worst vertex)",
             rigidity_ratio_ > 1.0 ? 1.0 / rigidity_ratio_ : 1.0);
  status.add("substeps for the full bending rigidity", exact_substeps_);
}

void ClothDiagnostics::graspStatus(DiagnosticStatusWrapper& status) {
  std::string lost;
  for (const Grasp& grasp : grasps_) {
    status.add("grasp '" + grasp.id + "'",
               "frame '" + grasp.follow_frame + "'" + (grasp.frame_lost ? " LOST, holding its last pose" : ""));
    if (grasp.frame_lost) {
      lost += (lost.empty() ? "" : ", ") + std::string("'") + grasp.id + "' (frame '" + grasp.follow_frame + "')";
    }
  }
  status.add("active grasps", grasps_.size());
  if (!lost.empty()) {
    status.summary(DiagnosticStatus::WARN, "grasp frame lost: " + lost + "; holding the last pose");
  } else {
    status.summary(DiagnosticStatus::OK, std::to_string(grasps_.size()) + " active grasp(s)");
  }
}

}  // namespace sbd_cloth
