#include "plant/divergence.hpp"

#include <cmath>
#include <sstream>

#include "common/input_error.hpp"

namespace rhomp::plant {

void DivergenceLimits::validate() const {
  auto require = [](const char* field, double value) {
    if (!(value > 0.0) || !std::isfinite(value)) {
      std::ostringstream message;
      message << "plant.divergence." << field << ": must be finite and > 0 (got " << value << ")";
      throw InputError(message.str());
    }
  };
  require("limit_violation", limit_violation);
  require("tracking_error", tracking_error);
  require("effort_ratio", effort_ratio);
  require("saturation_warning_steps", saturation_warning_steps);
}

DivergenceMonitor::DivergenceMonitor(const robot::RobotModel& robot, const DivergenceLimits& limits)
    : robot_(robot), limits_(limits), saturated_steps_(static_cast<std::size_t>(robot.dof()), 0) {
  limits_.validate();
}

bool DivergenceMonitor::check(double t, const Eigen::VectorXd& command, const Plant& plant) {
  const Eigen::VectorXd& q = plant.q();
  const std::vector<std::string>& names = robot_.jointNames();
  // The first joint past a limit; the message is formatted only then (nothing allocates per step).
  enum class Why { None, NotFinite, Limits, Lag } why = Why::None;
  Eigen::Index joint = 0;
  double amount = 0.0;
  for (Eigen::Index i = 0; i < q.size() && why == Why::None; ++i) {
    const double outside = std::max(robot_.lowerLimits()[i] - q[i], q[i] - robot_.upperLimits()[i]);
    const double lag = std::abs(command[i] - q[i]);
    joint = i;
    if (!std::isfinite(q[i]))
      why = Why::NotFinite, amount = q[i];
    else if (outside > limits_.limit_violation)
      why = Why::Limits, amount = outside;
    else if (lag > limits_.tracking_error)
      why = Why::Lag, amount = lag;
  }
  const bool effort_exploded = why == Why::None && plant.peakEffortRatio() > limits_.effort_ratio;
  if (why != Why::None || effort_exploded) {
    std::ostringstream message;
    message.precision(4);
    message << "the plant diverged at t = " << t << " s: ";
    const std::string& name = names[static_cast<std::size_t>(joint)];
    if (effort_exploded)
      message << "a joint torque of " << plant.peakEffortRatio() << " times its effort limit was requested (tolerance "
              << limits_.effort_ratio << ")";
    else if (why == Why::NotFinite)
      message << "joint '" << name << "' is " << amount;
    else if (why == Why::Limits)
      message << "joint '" << name << "' is " << amount << " outside its limits (tolerance " << limits_.limit_violation << ")";
    else
      message << "joint '" << name << "' lags its command by " << amount << " (tolerance " << limits_.tracking_error << ")";
    message_ = message.str();
    return false;
  }

  const Eigen::VectorXd& torque = plant.torque();
  const Eigen::VectorXd& effort = robot_.effortLimits();
  for (Eigen::Index i = 0; i < torque.size(); ++i) {
    const bool saturated = effort[i] > 0.0 && std::abs(torque[i]) >= effort[i] * (1.0 - 1e-12);
    int& steps = saturated_steps_[static_cast<std::size_t>(i)];
    steps = saturated ? steps + 1 : 0;
    if (steps != limits_.saturation_warning_steps) continue;
    ++saturation_stretches_;
    if (saturation_stretches_ > kMaxWarnings) continue;
    std::ostringstream warning;
    warning << "joint '" << names[static_cast<std::size_t>(i)] << "' saturated at its effort limit " << effort[i] << " for "
            << steps << " control steps up to t = " << t << " s: it cannot follow its command";
    if (saturation_stretches_ == kMaxWarnings) warning << " (further saturations are counted, not listed)";
    warnings_.push_back(warning.str());
  }
  return true;
}

}  // namespace rhomp::plant
