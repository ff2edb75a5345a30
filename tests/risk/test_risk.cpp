#include <cmath>
#include <random>

#include <Eigen/Cholesky>
#include <gtest/gtest.h>

#include "common/input_error.hpp"
#include "risk/disturbance.hpp"
#include "risk/hand_tracker.hpp"
#include "risk/risk.hpp"

using namespace rhomp::risk;

TEST(Risk, Eq12AtChosenDistances) {
  // 1 - 1/(1 + e^{-20 (d - 0.3)})
  EXPECT_NEAR(riskAtDistance(0.3), 0.5, 1e-15);
  EXPECT_NEAR(riskAtDistance(0.1), 1.0 - 1.0 / (1.0 + std::exp(4.0)), 1e-15);  // 0.982
  EXPECT_NEAR(riskAtDistance(0.5), 1.0 - 1.0 / (1.0 + std::exp(-4.0)), 1e-15);  // 0.018
  EXPECT_NEAR(riskAtDistance(0.1), 0.98201379, 1e-8);
  EXPECT_NEAR(riskAtDistance(0.5), 0.01798621, 1e-8);
  EXPECT_EQ(riskAtDistance(1e6), 0.0);  // no overflow far away
  EXPECT_EQ(riskAtDistance(-1e6), 1.0);
}

TEST(Risk, MaximumOverTheWindow) {
  // The hand passes the object at 0.1 m at step 3: the risk is that of the closest approach.
  std::vector<Eigen::Vector3d> object(6, Eigen::Vector3d(0.5, 0, 0.75)), hand;
  for (int t = 0; t < 6; ++t) hand.emplace_back(0.5 + 0.1 * std::abs(t - 3) + 0.1, 0, 0.75);
  EXPECT_NEAR(calcRisk(object, hand), riskAtDistance(0.1), 1e-15);
  EXPECT_EQ(calcRisk({}, hand), 0.0);
}

TEST(HandTracker, WithoutProcessNoiseItIsTheLeastSquaresLine) {
  // With (almost) no process noise and a diffuse velocity prior, the estimate after N samples is
  // the least-squares fit of p0 + v t; dropouts just remove samples from the fit.
  HandTrackerParams params;
  params.acceleration_noise = 1e-12;
  params.measurement_noise = 0.02;
  params.initial_velocity_std = 1e4;
  HandTracker tracker(params);
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0.0, 0.02);
  const Eigen::Vector3d p0(1.0, 0.5, 0.8), v(-0.4, 0.1, 0.05);
  const double dt = 0.025;
  std::vector<double> times;
  std::vector<Eigen::Vector3d> samples;
  for (int k = 0; k < 60; ++k) {
    const double t = k * dt;
    const bool dropout = (k % 7 == 3) || (k > 20 && k < 30);
    Eigen::Vector3d z = p0 + v * t + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    if (k == 44) z.x() = std::numeric_limits<double>::quiet_NaN();  // a NaN sample is a dropout too
    if (dropout) z.setConstant(std::numeric_limits<double>::quiet_NaN());
    const bool used = k == 0 ? tracker.step(0.0, z) : tracker.step(dt, z);
    EXPECT_EQ(used, !dropout && k != 44);
    if (used) times.push_back(t), samples.push_back(z);
    ASSERT_TRUE(tracker.position().allFinite() && tracker.velocity().allFinite());
  }
  // Least squares per axis: [1 t] [a; b] = z
  Eigen::MatrixXd A(times.size(), 2);
  Eigen::MatrixXd Z(times.size(), 3);
  for (std::size_t i = 0; i < times.size(); ++i) {
    A.row(i) << 1.0, times[i];
    Z.row(i) = samples[i].transpose();
  }
  const Eigen::MatrixXd coefficients = (A.transpose() * A).ldlt().solve(A.transpose() * Z);
  const double t_end = 59 * dt;
  const Eigen::Vector3d fitted_position = (coefficients.row(0) + t_end * coefficients.row(1)).transpose();
  const Eigen::Vector3d fitted_velocity = coefficients.row(1).transpose();
  EXPECT_LT((tracker.position() - fitted_position).norm(), 1e-6);
  EXPECT_LT((tracker.velocity() - fitted_velocity).norm(), 1e-5);
}

TEST(HandTracker, PredictsConstantVelocityAndGrowsUncertainInDropouts) {
  HandTracker tracker;
  EXPECT_FALSE(tracker.initialized());
  tracker.predictOnly(0.025);  // nothing to predict yet
  EXPECT_FALSE(tracker.initialized());
  for (int k = 0; k < 40; ++k) tracker.step(0.025, Eigen::Vector3d(0.025 * k * 0.5, 0, 1));  // 0.5 m/s along x
  EXPECT_NEAR(tracker.velocity().x(), 0.5, 0.02);
  std::vector<Eigen::Vector3d> future;
  tracker.predictTrajectory(10, 0.1, future);
  ASSERT_EQ(future.size(), 10u);
  EXPECT_NEAR(future[9].x() - tracker.position().x(), 0.5 * 1.0, 0.02);
  const double before = tracker.covariance()(0, 0);
  for (int k = 0; k < 10; ++k) tracker.predictOnly(0.025);
  EXPECT_GT(tracker.covariance()(0, 0), before);
}

TEST(HandTracker, RejectsBadNoise) {
  HandTrackerParams params;
  params.measurement_noise = 0.0;
  EXPECT_THROW(HandTracker{params}, rhomp::InputError);
}

TEST(Disturbance, EndsAfterTheReleaseTimeOrAtOnceWhenTheHandLeaves) {
  DisturbanceParams params;  // onset 0.5, release 0.25 for 0.5 s, or at once receding faster than 0.3 m/s
  const double dt = 0.025;
  // Flicker below release_risk while the hand waits (receding 0.2 m/s by noise) ends it only
  // after release_time; a leaving hand (0.5 m/s) with the same risk ends it at once.
  DisturbanceDetector waiting(params), leaving(params);
  EXPECT_TRUE(waiting.update(0.0, 0.8, 0.0));
  EXPECT_TRUE(leaving.update(0.0, 0.8, 0.0));
  EXPECT_FALSE(waiting.update(dt, 0.2, 0.2));
  EXPECT_TRUE(waiting.active());
  EXPECT_FALSE(leaving.update(dt, 0.2, 0.5));
  EXPECT_FALSE(leaving.active());
  // Receding fast above release_risk is no release (a hand passing near the cup).
  DisturbanceDetector passing(params);
  passing.update(0.0, 0.8, 0.0);
  passing.update(dt, 0.4, 1.0);
  EXPECT_TRUE(passing.active());
  int k = 1;
  while (waiting.active()) waiting.update(++k * dt, 0.2, 0.2);
  EXPECT_NEAR(k * dt, params.release_time, 1e-9);  // release_time after the last step above release_risk
  // Predictions hold held_risk while it lasts, the given risk otherwise.
  EXPECT_DOUBLE_EQ(passing.heldRisk(0.3), params.held_risk);
  EXPECT_DOUBLE_EQ(waiting.heldRisk(0.3), 0.3);
  // release_speed 0: the hand's motion is not used.
  params.release_speed = 0.0;
  DisturbanceDetector off(params);
  off.update(0.0, 0.8, 0.0);
  off.update(dt, 0.2, 5.0);
  EXPECT_TRUE(off.active());
}
