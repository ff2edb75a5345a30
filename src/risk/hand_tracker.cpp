#include "risk/hand_tracker.hpp"

#include <string>

#include <Eigen/Cholesky>

#include "common/input_error.hpp"

namespace rhomp::risk {

HandTracker::HandTracker(const HandTrackerParams& params) : params_(params) {
  if (!(params.acceleration_noise > 0.0) || !(params.measurement_noise > 0.0) || !(params.initial_velocity_std > 0.0))
    throw InputError("hand tracker: acceleration_noise, measurement_noise and initial_velocity_std must be positive");
}

void HandTracker::propagate(double dt) {
  Eigen::Matrix<double, 6, 6> F = Eigen::Matrix<double, 6, 6>::Identity();
  F.topRightCorner<3, 3>().diagonal().setConstant(dt);
  const double q = params_.acceleration_noise;
  Eigen::Matrix<double, 6, 6> Q = Eigen::Matrix<double, 6, 6>::Zero();
  Q.topLeftCorner<3, 3>().diagonal().setConstant(q * dt * dt * dt / 3.0);
  Q.topRightCorner<3, 3>().diagonal().setConstant(q * dt * dt / 2.0);
  Q.bottomLeftCorner<3, 3>().diagonal().setConstant(q * dt * dt / 2.0);
  Q.bottomRightCorner<3, 3>().diagonal().setConstant(q * dt);
  state_ = F * state_;
  covariance_ = F * covariance_ * F.transpose() + Q;
}

void HandTracker::predictOnly(double dt) {
  if (initialized_) propagate(dt);
}

bool HandTracker::step(double dt, const Eigen::Vector3d& sample) {
  if (!sample.allFinite()) {
    predictOnly(dt);
    return false;
  }
  const double r2 = params_.measurement_noise * params_.measurement_noise;
  if (!initialized_) {
    state_ << sample, Eigen::Vector3d::Zero();
    covariance_.setZero();
    covariance_.topLeftCorner<3, 3>().diagonal().setConstant(r2);
    covariance_.bottomRightCorner<3, 3>().diagonal().setConstant(params_.initial_velocity_std * params_.initial_velocity_std);
    initialized_ = true;
    return true;
  }
  propagate(dt);
  // K = P H^T (H P H^T + R)^-1 with H = [I 0]
  const Eigen::Matrix3d S = covariance_.topLeftCorner<3, 3>() + r2 * Eigen::Matrix3d::Identity();
  const Eigen::Matrix<double, 6, 3> K = S.llt().solve(covariance_.topRows<3>()).transpose();  // S symmetric
  state_ += K * (sample - state_.head<3>());
  covariance_ -= K * covariance_.topRows<3>();
  covariance_ = 0.5 * (covariance_ + covariance_.transpose()).eval();
  return true;
}

void HandTracker::predictTrajectory(int steps, double dt, std::vector<Eigen::Vector3d>& positions) const {
  if (static_cast<int>(positions.size()) != steps) positions.resize(steps);
  for (int k = 0; k < steps; ++k) positions[k] = position() + velocity() * (dt * (k + 1));
}

}  // namespace rhomp::risk
