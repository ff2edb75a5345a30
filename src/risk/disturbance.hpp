#pragma once
/// @file
/// When the predicted risk of eq. 12 counts as a disturbance: it starts when the risk exceeds
/// `onset_risk` and ends when the risk has stayed below `release_risk` for `release_time`
/// (tracking noise makes the predicted risk flicker), or at once when the risk is below
/// `release_risk` and the tracked hand recedes from every protected object faster than
/// `release_speed` (a hand that leaves is not flicker: the filter's velocity noise while a hand
/// waits stays below about 0.25 m/s with candy's tracker). The onset interrupts the
/// receding-horizon optimization (paper sec. IV-A) and starts a reaction record.
///
/// A prediction holds one risk over its horizon, or computes eq. 12 at every step from its
/// predicted world (predict::KinematicSimulator::stepRisk) with the held risk as a floor. While a
/// disturbance is active the receding horizon's predictions hold `held_risk`: the sensed risk flickers
/// between about 0.3 and 0.9 with 5 mm of tracking noise, and the value sensed at one step would
/// decide a whole block (at the onset itself it is just above `onset_risk`, too weak for the
/// reaction skills). The MP layer run reactively sees the sensed risk.

namespace rhomp::risk {

struct DisturbanceParams {
  double onset_risk = 0.5;
  double release_risk = 0.25;
  double release_time = 0.5;  ///< [s]
  double release_speed = 0.3; ///< [m/s] a hand receding faster ends a disturbance below release_risk at once (0: off)
  double held_risk = 1.0;     ///< the risk predictions hold while a disturbance is active
};

class DisturbanceDetector {
 public:
  explicit DisturbanceDetector(const DisturbanceParams& params) : params_(params) {}

  /// The risk at time t and the speed at which the hand recedes from the protected objects
  /// (risk::HandRisk::recedingSpeed); true when a disturbance starts at this update.
  bool update(double t, double risk, double receding_speed = 0.0) {
    const bool onset = risk > params_.onset_risk && !active_;
    if (risk > params_.onset_risk) active_ = true;
    if (risk > params_.release_risk) last_risky_ = t;
    const bool leaving = params_.release_speed > 0.0 && receding_speed > params_.release_speed && risk <= params_.release_risk;
    if (active_ && (t - last_risky_ >= params_.release_time || leaving)) active_ = false;
    return onset;
  }
  bool active() const { return active_; }
  /// The risk a prediction starting now holds: held_risk during a disturbance, else `otherwise`.
  double heldRisk(double otherwise) const { return active_ ? params_.held_risk : otherwise; }

 private:
  DisturbanceParams params_;
  bool active_ = false;
  double last_risky_ = -1e300;
};

}  // namespace rhomp::risk
