#include "scenario/hand_sensor.hpp"

#include <algorithm>
#include <limits>

#include "scenario/scenario.hpp"

namespace rhomp::scenario {

risk::HandRiskParams handRiskParams(const Scenario& scenario) {
  risk::HandRiskParams params;
  params.hand_present = scenario.hand.present;
  params.dt = scenario.dt;
  params.horizon_steps = scenario.risk_horizon_steps;
  params.risk = scenario.risk;
  params.tracker = scenario.tracker;
  params.protected_objects = scenario.hand.risk_objects;
  if (params.protected_objects.empty())
    for (const predict::Graspable& g : scenario.simulator->graspables()) params.protected_objects.push_back(g.object);
  return params;
}

HandSensor::HandSensor(const Scenario& scenario) : scenario_(scenario), risk_(handRiskParams(scenario)), rng_(scenario.hand.seed) {}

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
  return risk_.update(sample.tracked, world.object_pose);
}

}  // namespace rhomp::scenario
