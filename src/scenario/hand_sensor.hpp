#pragma once
/// @file
/// The human hand as rhomp senses it.
///  - HandRisk: the Kalman filter of the hand (risk/hand_tracker.hpp) fed with position samples
///    (a missing or non-finite one is a dropout), and the risk of eq. 12 between the filter's
///    predicted hand trajectory over T_rho and each protected object (human_hand.risk_objects,
///    default the graspables) predicted with its known motion: its velocity over the last step
///    (a carried cup moves with the hand; one on the table is held). What a controller has of the hand.
///  - HandSensor: a scenario's scripted human: its true path (or the tracked samples of a CSV)
///    places the hand object in the world, and the tracker gets a noisy or missing sample (the
///    scenario's seed: the same noise sequence in every run); sense() feeds its HandRisk.

#include <optional>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "motion/world_state.hpp"
#include "risk/hand_tracker.hpp"

namespace rhomp::scenario {

struct Scenario;

/// A tracked hand farther than this from the world origin [m] is a tracker fault (inf, 1e300,
/// a jump of a kilometre), not a hand: such a sample counts as a dropout.
constexpr double kMaxHandDistance = 100.0;
/// Finite and within kMaxHandDistance.
inline bool plausibleHandSample(const Eigen::Vector3d& sample) { return sample.allFinite() && sample.norm() <= kMaxHandDistance; }

class HandRisk {
 public:
  /// Keeps a reference to the scenario (it must outlive it).
  explicit HandRisk(const Scenario& scenario);

  /// Advances the filter by dt with `sample` (not plausibleHandSample: a dropout) and returns the risk against
  /// the objects of `world` (0 without a hand in the scenario, or before the first sample).
  double update(const Eigen::Vector3d& sample, const motion::WorldState& world);

  const risk::HandTracker& tracker() const { return tracker_; }

 private:
  const Scenario& scenario_;
  risk::HandTracker tracker_;
  std::vector<Eigen::Vector3d> hand_future_, object_future_;
  std::vector<Eigen::Vector3d> last_position_;  ///< per object: at the last update (NaN: none yet)
};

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
  HandRisk risk_;
  std::mt19937 rng_;
  std::normal_distribution<double> noise_{0.0, 1.0};
};

}  // namespace rhomp::scenario
