#pragma once
/// @file
/// The human hand of a scenario as the closed loop senses it, step by step: its true path (or
/// the tracked samples of a CSV) moves the hand object in the world, the Kalman filter gets a
/// noisy or missing sample, and the risk of eq. 12 compares the filter's predicted hand
/// trajectory over T_rho with each protected object (human_hand.risk_objects, default the
/// graspables) held where it is. One run's sensor; the same noise
/// sequence (the scenario's seed) in every run.

#include <random>
#include <vector>

#include <Eigen/Core>

#include "motion/world_state.hpp"
#include "risk/hand_tracker.hpp"

namespace rhomp::scenario {

struct Scenario;

class HandSensor {
 public:
  /// Keeps a reference to the scenario (it must outlive the sensor).
  explicit HandSensor(const Scenario& scenario);

  /// At time t: moves the hand object in `world`, updates the tracker and returns the risk
  /// (0 without a hand, or before the tracker has its first sample).
  double sense(double t, motion::WorldState& world);

  const risk::HandTracker& tracker() const { return tracker_; }

 private:
  const Scenario& scenario_;
  risk::HandTracker tracker_;
  std::mt19937 rng_;
  std::normal_distribution<double> noise_{0.0, 1.0};
  std::vector<Eigen::Vector3d> hand_future_, object_future_;
};

}  // namespace rhomp::scenario
