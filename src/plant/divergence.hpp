#pragma once
/// @file
/// Watching a plant for divergence and saturation after each control step.
///
/// The limits are PlantSettings::divergence (plant.hpp): past them the run is meaningless and
/// stops (run::RunSummary::plant_diverged).

#include <string>
#include <vector>

#include <Eigen/Core>

#include "plant/plant.hpp"
#include "robot/robot_model.hpp"

namespace rhomp::plant {

class DivergenceMonitor {
 public:
  /// `robot` must outlive the monitor.
  DivergenceMonitor(const robot::RobotModel& robot, const DivergenceLimits& limits);

  /// After plant.advance(command, dt) of the control step that ends at time t [s]: false and
  /// message() set when the plant diverged; saturation warnings accumulate in warnings().
  bool check(double t, const Eigen::VectorXd& command, const Plant& plant);

  const std::string& message() const { return message_; }
  /// At most kMaxWarnings; saturationStretches() counts them all.
  const std::vector<std::string>& warnings() const { return warnings_; }
  int saturationStretches() const { return saturation_stretches_; }
  static constexpr int kMaxWarnings = 10;

 private:
  const robot::RobotModel& robot_;
  DivergenceLimits limits_;
  std::vector<int> saturated_steps_;  ///< per joint: consecutive saturated control steps
  std::string message_;
  std::vector<std::string> warnings_;
  int saturation_stretches_ = 0;
};

}  // namespace rhomp::plant
