/// @file
/// Plant kinds, settings and the factory.

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "common/input_error.hpp"
#include "plant/plant.hpp"
#include "plant/plant_internal.hpp"

namespace rhomp::plant {

PlantKind parsePlantKind(const std::string& name) {
  if (name == "kinematic") return PlantKind::Kinematic;
  if (name == "dynamic") return PlantKind::Dynamic;
  throw InputError("--plant: unknown plant '" + name + "' (choices: kinematic, dynamic)");
}

const char* toString(PlantKind kind) { return kind == PlantKind::Kinematic ? "kinematic" : "dynamic"; }

namespace {
void requirePositive(const char* field, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    std::ostringstream message;
    message << "plant." << field << ": must be > 0 (got " << value << ")";
    throw InputError(message.str());
  }
}
}  // namespace

void PlantSettings::validate() const {
  requirePositive("servo_rate_hz", servo_rate_hz);
  requirePositive("natural_frequency_hz", natural_frequency_hz);
  requirePositive("damping_ratio", damping_ratio);
  requirePositive("integrator_accuracy", integrator_accuracy);
  // The servo samples the error dynamics: keep w h well below 1 (w h < 0.5 is ample).
  if (2.0 * M_PI * natural_frequency_hz > 0.5 * servo_rate_hz) {
    std::ostringstream message;
    message << "plant.natural_frequency_hz: must be below servo_rate_hz / (4 pi) = " << servo_rate_hz / (4.0 * M_PI)
            << " for a stable servo (got " << natural_frequency_hz << ")";
    throw InputError(message.str());
  }
  if (integrator_accuracy >= 1.0) {
    std::ostringstream message;
    message << "plant.integrator_accuracy: must be < 1 (got " << integrator_accuracy << ")";
    throw InputError(message.str());
  }
  divergence.validate();
}

std::unique_ptr<Plant> makePlant(PlantKind kind, const robot::RobotModel& robot, const PlantSettings& settings) {
  settings.validate();
  if (kind == PlantKind::Kinematic) return internal::makeKinematicPlant(robot);
  return internal::makeDynamicPlant(robot, settings);
}

namespace internal {

void checkJointVector(const robot::RobotModel& robot, const Eigen::Ref<const Eigen::VectorXd>& q, const char* what) {
  if (q.size() != robot.dof())
    throw std::invalid_argument(std::string(what) + ": expected " + std::to_string(robot.dof()) + " joint values, got " +
                                std::to_string(q.size()));
  for (Eigen::Index i = 0; i < q.size(); ++i)
    if (!std::isfinite(q[i])) {
      std::ostringstream message;
      message << what << ": joint '" << robot.jointNames()[static_cast<std::size_t>(i)] << "' is " << q[i];
      throw std::invalid_argument(message.str());
    }
}

void checkStep(double dt) {
  if (!(std::isfinite(dt) && dt > 0.0)) {
    std::ostringstream message;
    message << "Plant::advance: dt must be finite and > 0 (got " << dt << ")";
    throw std::invalid_argument(message.str());
  }
}

double calcLimitViolation(const robot::RobotModel& robot, const Eigen::VectorXd& q) {
  double worst = 0.0;
  for (Eigen::Index i = 0; i < q.size(); ++i)
    worst = std::max({worst, robot.lowerLimits()[i] - q[i], q[i] - robot.upperLimits()[i]});
  return worst;
}

}  // namespace internal
}  // namespace rhomp::plant
