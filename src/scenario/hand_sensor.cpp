#include "scenario/hand_sensor.hpp"

#include <algorithm>
#include <limits>

#include "risk/risk.hpp"
#include "scenario/scenario.hpp"

namespace rhomp::scenario {

HandRisk::HandRisk(const Scenario& scenario)
    : scenario_(scenario), tracker_(scenario.tracker), object_future_(scenario.risk_horizon_steps) {}

double HandRisk::update(const Eigen::Vector3d& sample, const motion::WorldState& world) {
  const Scenario& sc = scenario_;
  if (!sc.hand.present) return 0.0;
  tracker_.step(sc.dt, plausibleHandSample(sample) ? sample : Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()));
  if (!tracker_.initialized()) return 0.0;
  tracker_.predictTrajectory(sc.risk_horizon_steps, sc.dt, hand_future_);
  double rho = 0.0;
  if (last_position_.size() != world.object_pose.size())
    last_position_.assign(world.object_pose.size(), Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()));
  auto riskTo = [&](int object) {
    const Eigen::Vector3d position = world.object_pose[object].translation();
    const Eigen::Vector3d step = last_position_[object].allFinite() ? Eigen::Vector3d(position - last_position_[object]) : Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < object_future_.size(); ++k) object_future_[k] = position + static_cast<double>(k + 1) * step;
    rho = std::max(rho, risk::calcRisk(object_future_, hand_future_, sc.risk));
  };
  if (sc.hand.risk_objects.empty())
    for (const predict::Graspable& g : sc.simulator->graspables()) riskTo(g.object);
  else
    for (const int object : sc.hand.risk_objects) riskTo(object);
  for (std::size_t o = 0; o < world.object_pose.size(); ++o) last_position_[o] = world.object_pose[o].translation();
  return rho;
}

HandSensor::HandSensor(const Scenario& scenario) : scenario_(scenario), risk_(scenario), rng_(scenario.hand.seed) {}

HandSample HandSensor::observe(double t) {
  const Scenario& sc = scenario_;
  HandSample sample{std::nullopt, Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN())};
  if (!sc.hand.present) return sample;
  if (sc.hand.samples_are_tracked) {
    sample.tracked = sc.hand.sampleAt(t);
    if (sample.tracked.allFinite()) sample.world_position = sample.tracked;
  } else {
    const Eigen::Vector3d truth = sc.hand.positionAt(t);
    sample.world_position = truth;
    sample.tracked = truth + sc.hand.noise * Eigen::Vector3d(noise_(rng_), noise_(rng_), noise_(rng_));
    if (sc.hand.inDropout(t)) sample.tracked.setConstant(std::numeric_limits<double>::quiet_NaN());
  }
  return sample;
}

double HandSensor::sense(double t, motion::WorldState& world) {
  if (!scenario_.hand.present) return 0.0;
  const HandSample sample = observe(t);
  if (sample.world_position) world.object_pose[scenario_.hand_object].translation() = *sample.world_position;
  return risk_.update(sample.tracked, world);
}

}  // namespace rhomp::scenario
