#pragma once
/// @file
/// A scenario's scripted human (HandSensor): its true path (or the tracked samples of a CSV)
/// places the hand object in the world, and the tracker gets a noisy or missing sample (the
/// scenario's seed: the same noise sequence in every run); sense() feeds its risk::HandRisk
/// (risk/hand_risk.hpp), whose parameters the scenario gives (handRiskParams).

#include <optional>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "motion/world_state.hpp"
#include "risk/hand_risk.hpp"

namespace rhomp::scenario {

struct Scenario;

/// The hand risk's parameters from the scenario (protected objects: human_hand.risk_objects,
/// default the graspables).
risk::HandRiskParams handRiskParams(const Scenario& scenario);

/// One sample of the scripted hand.
struct HandSample {
  std::optional<Eigen::Vector3d> world_position;  ///< where the hand object is (none: it stays)
  Eigen::Vector3d tracked;                        ///< what the tracker gets (NaN: a dropout)
};

class HandSensor {
 public:
  /// Keeps a reference to the scenario (it must outlive the sensor).
  explicit HandSensor(const Scenario& scenario);

  /// The hand at time t: the true path's position and a noisy sample of it (NaN in a dropout);
  /// a CSV of tracked samples gives the sample as both. Without a hand: nothing.
  HandSample observe(double t);
  /// observe(t), the hand object moved in `world`, and the risk of the sample.
  double sense(double t, motion::WorldState& world);

  const risk::HandTracker& tracker() const { return risk_.tracker(); }

 private:
  const Scenario& scenario_;
  risk::HandRisk risk_;
  std::mt19937 rng_;
  std::normal_distribution<double> noise_{0.0, 1.0};
};

}  // namespace rhomp::scenario
