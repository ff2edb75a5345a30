#include "scenario/hand_sensor.hpp"

#include <algorithm>
#include <limits>

#include "risk/risk.hpp"
#include "scenario/scenario.hpp"

namespace rhomp::scenario {

HandSensor::HandSensor(const Scenario& scenario)
    : scenario_(scenario), tracker_(scenario.tracker), rng_(scenario.hand.seed), object_future_(scenario.risk_horizon_steps) {}

double HandSensor::sense(double t, motion::WorldState& world) {
  const Scenario& sc = scenario_;
  if (!sc.hand.present) return 0.0;
  Eigen::Vector3d sample;
  if (sc.hand.samples_are_tracked) {
    sample = sc.hand.sampleAt(t);
    if (sample.allFinite()) world.object_pose[sc.hand_object].translation() = sample;
  } else {
    const Eigen::Vector3d truth = sc.hand.positionAt(t);
    world.object_pose[sc.hand_object].translation() = truth;
    sample = truth + sc.hand.noise * Eigen::Vector3d(noise_(rng_), noise_(rng_), noise_(rng_));
    if (sc.hand.inDropout(t)) sample.setConstant(std::numeric_limits<double>::quiet_NaN());
  }
  tracker_.step(sc.dt, sample);
  if (!tracker_.initialized()) return 0.0;
  tracker_.predictTrajectory(sc.risk_horizon_steps, sc.dt, hand_future_);
  double rho = 0.0;
  auto riskTo = [&](int object) {
    std::fill(object_future_.begin(), object_future_.end(), world.object_pose[object].translation());
    rho = std::max(rho, risk::calcRisk(object_future_, hand_future_, sc.risk));
  };
  if (sc.hand.risk_objects.empty())
    for (const predict::Graspable& g : sc.simulator->graspables()) riskTo(g.object);
  else
    for (const int object : sc.hand.risk_objects) riskTo(object);
  return rho;
}

}  // namespace rhomp::scenario
