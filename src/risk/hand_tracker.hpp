#pragma once
/// @file
/// Constant-velocity Kalman filter of the tracked human hand (paper sec. IV-B).
///
/// State x = (p, v) in R^6, x_{k+1} = F x_k + w, F = [I dt I; 0 I], with white-noise acceleration
/// of density q: Q = q [dt^3/3 I, dt^2/2 I; dt^2/2 I, dt I]. Measurement z = p + n, n ~ N(0, r^2 I).
/// A missing or non-finite sample is a dropout: the filter predicts without updating, so NaN never
/// enters the state.

#include <vector>

#include <Eigen/Core>

namespace rhomp::risk {

struct HandTrackerParams {
  double acceleration_noise = 2.0;   ///< q [m^2/s^3]: how fast a hand may change its velocity
  double measurement_noise = 0.01;   ///< r [m]: tracker noise (standard deviation)
  double initial_velocity_std = 1.0; ///< [m/s] at the first sample (the velocity is unknown then)
};

class HandTracker {
 public:
  /// Throws InputError for non-positive noise values.
  explicit HandTracker(const HandTrackerParams& params = {});

  /// Advances the estimate by dt and, if `sample` is finite, corrects it with the sample. The
  /// first finite sample initializes the filter (position = sample, velocity 0). Returns whether
  /// the sample was used.
  bool step(double dt, const Eigen::Vector3d& sample);
  /// A dropout: advance by dt without a sample.
  void predictOnly(double dt);

  bool initialized() const { return initialized_; }
  Eigen::Vector3d position() const { return state_.head<3>(); }
  Eigen::Vector3d velocity() const { return state_.tail<3>(); }
  const Eigen::Matrix<double, 6, 6>& covariance() const { return covariance_; }

  /// Constant-velocity prediction p + v k dt for k = 1..steps, written into `positions` (resized
  /// only when its size differs).
  void predictTrajectory(int steps, double dt, std::vector<Eigen::Vector3d>& positions) const;

 private:
  void propagate(double dt);

  HandTrackerParams params_;
  bool initialized_ = false;
  Eigen::Matrix<double, 6, 1> state_ = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 6> covariance_ = Eigen::Matrix<double, 6, 6>::Identity();
};

}  // namespace rhomp::risk
