#pragma once
/// @file
/// The risk of eq. 12 from a tracked hand: the Kalman filter of the hand (risk/hand_tracker.hpp)
/// fed with position samples (a missing or implausible one is a dropout), and the risk between
/// the filter's predicted hand trajectory over T_rho and each protected object predicted with
/// its known motion: its velocity over the last step (a carried cup moves with the hand; one on
/// the table is held). What a controller has of the hand.

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "risk/hand_tracker.hpp"
#include "risk/risk.hpp"

namespace rhomp::risk {

/// A tracked hand farther than this from the world origin [m] is a tracker fault (inf, 1e300,
/// a jump of a kilometre), not a hand: such a sample counts as a dropout.
constexpr double kMaxHandDistance = 100.0;
/// Finite and within kMaxHandDistance.
inline bool plausibleHandSample(const Eigen::Vector3d& sample) { return sample.allFinite() && sample.norm() <= kMaxHandDistance; }

struct HandRiskParams {
  bool hand_present = false;       ///< false: the risk is 0 (no hand is tracked)
  double dt = 0.025;               ///< [s] between samples
  int horizon_steps = 20;          ///< T_rho
  RiskParams risk;                 ///< eq. 12's alpha and beta
  HandTrackerParams tracker;
  std::vector<int> protected_objects;  ///< environment objects the risk protects (the largest risk counts)
};

class HandRisk {
 public:
  explicit HandRisk(const HandRiskParams& params);

  /// Advances the filter by dt with `sample` (not plausibleHandSample: a dropout) and returns the
  /// risk against the protected objects at `object_pose` (0 without a hand, or before the first sample).
  double update(const Eigen::Vector3d& sample, const std::vector<Eigen::Isometry3d>& object_pose);

  const HandTracker& tracker() const { return tracker_; }
  /// At the last update: the smallest speed [m/s] at which the tracked hand recedes from a
  /// protected object (its filtered velocity along the line from the object; < 0: approaching);
  /// 0 without a tracked hand. The hand's own motion: a robot that carries the cup away does not
  /// make a waiting hand leave.
  double recedingSpeed() const { return receding_speed_; }

 private:
  HandRiskParams params_;
  HandTracker tracker_;
  std::vector<Eigen::Vector3d> hand_future_, object_future_;
  std::vector<Eigen::Vector3d> last_position_;  ///< per object: at the last update (NaN: none yet)
  double receding_speed_ = 0.0;
};

}  // namespace rhomp::risk
