#pragma once
/// @file
/// When the predicted risk of eq. 12 counts as a disturbance: it starts when the risk exceeds
/// `onset_risk` and ends when the risk has stayed below `release_risk` for `release_time`
/// (tracking noise makes the predicted risk flicker). The onset interrupts the receding-horizon
/// optimization (paper sec. IV-A) and starts a reaction record.
///
/// A prediction holds a risk over its horizon (as a floor where it computes eq. 12 from its
/// predicted world). While a disturbance is active the receding horizon's predictions hold
/// `held_risk` instead of the sensed value: the sensed risk flickers
/// between about 0.3 and 0.9 with 5 mm of tracking noise, and the value sensed at one step would
/// decide a whole block (at the onset itself it is just above `onset_risk`, too weak for the
/// reaction skills). The MP layer run reactively sees the sensed risk.

namespace rhomp::risk {

struct DisturbanceParams {
  double onset_risk = 0.5;
  double release_risk = 0.25;
  double release_time = 0.5;  ///< [s]
  double held_risk = 1.0;     ///< the risk predictions hold while a disturbance is active
};

class DisturbanceDetector {
 public:
  explicit DisturbanceDetector(const DisturbanceParams& params) : params_(params) {}

  /// The risk at time t; true when a disturbance starts at this update.
  bool update(double t, double risk) {
    const bool onset = risk > params_.onset_risk && !active_;
    if (risk > params_.onset_risk) active_ = true;
    if (risk > params_.release_risk) last_risky_ = t;
    if (active_ && t - last_risky_ >= params_.release_time) active_ = false;
    return onset;
  }
  bool active() const { return active_; }
  /// The risk a prediction starting now holds.
  double heldRisk(double sensed) const { return active_ ? params_.held_risk : sensed; }

 private:
  DisturbanceParams params_;
  bool active_ = false;
  double last_risky_ = -1e300;
};

}  // namespace rhomp::risk
