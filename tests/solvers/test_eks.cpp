#include <atomic>
#include <cmath>
#include <random>

#include <Eigen/Cholesky>
#include <gtest/gtest.h>

#include "eks/extended_kalman_smoother.hpp"
#include "solvers/linear_chain.hpp"

using namespace rhomp;
using test::LinearChain;

namespace {

/// A pendulum driven to the upright with a soft end goal: nonlinear transition and residuals.
class Pendulum : public test::DenseChain {
 public:
  Pendulum() : DenseChain(40, 3, 3) { L.assign(40, Eigen::Vector3d(100.0, 100.0, 1.0)); }  // angle, velocity, torque
  mutable std::atomic<int> residual_calls{0};
  std::atomic<bool>* interrupt_after = nullptr;
  int interrupt_calls = 0;
  void residual(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> r, Eigen::MatrixXd* J) const override {
    if (interrupt_after && ++residual_calls > interrupt_calls) interrupt_after->store(true);
    const double w = t == steps() - 1 ? 30.0 : 0.1;  // goal at the end: angle pi, at rest
    r << w * (x[0] - M_PI), w * x[1], 0.3 * x[2];
    if (!J) return;
    J->setZero();
    (*J)(0, 0) = w;
    (*J)(1, 1) = w;
    (*J)(2, 2) = 0.3;
  }
  void transition(int, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> next, Eigen::MatrixXd* J) const override {
    const double dt = 0.05;
    next << x[0] + dt * x[1], x[1] + dt * (-9.81 * std::sin(x[0]) + x[2]), x[2];
    if (J) *J << 1, dt, 0, -dt * 9.81 * std::cos(x[0]), 1, dt, 0, 0, 1;
  }
};

}  // namespace

TEST(Eks, OneSweepSolvesALinearQuadraticProblemWithCarriedStatesExactly) {
  // The forward pass's block algebra for carried states (a_{t+1} = a_t): the same exact solution.
  const LinearChain chain(9, 5, 3, 7, /*carried=*/2);
  const Eigen::MatrixXd start = Eigen::MatrixXd::Random(5, 9);
  const Eigen::MatrixXd delta = eks::ExtendedKalmanSmoother().calcStep(chain, start, 0.0);
  EXPECT_LT((start + delta - chain.denseSolution()).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Eks, OneSweepSolvesALinearQuadraticProblemExactly) {
  const LinearChain chain(8, 3, 2, 5);
  const Eigen::MatrixXd start = Eigen::MatrixXd::Random(3, 8);
  const Eigen::MatrixXd delta = eks::ExtendedKalmanSmoother().calcStep(chain, start, 0.0);
  const Eigen::MatrixXd exact = chain.denseSolution();
  EXPECT_LT((start + delta - exact).cwiseAbs().maxCoeff(), 1e-9);
  // And the solver stops there: a second sweep does not move.
  eks::EksSettings settings;
  settings.initial_damping = 0.0;
  const eks::EksResult result = eks::ExtendedKalmanSmoother(settings).solve(chain, start);
  EXPECT_LT((result.states - exact).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_TRUE(result.converged);
  EXPECT_LE(result.sweeps, 2);
}

TEST(Eks, ObjectiveNeverIncreasesOverAcceptedSweeps) {
  const Pendulum pendulum;
  const Eigen::MatrixXd start = Eigen::MatrixXd::Zero(3, 40);
  eks::EksSettings settings;
  settings.max_sweeps = 60;
  const eks::EksResult result = eks::ExtendedKalmanSmoother(settings).solve(pendulum, start);
  ASSERT_GE(result.objective_history.size(), 3u);
  for (std::size_t i = 1; i < result.objective_history.size(); ++i)
    EXPECT_LE(result.objective_history[i], result.objective_history[i - 1]);
  EXPECT_LT(result.objective, 0.1 * result.initial_objective);
  EXPECT_NEAR(result.objective, pendulum.objective(result.states), 1e-12);
}

TEST(Eks, InterruptionReturnsTheBestSoFar) {
  Pendulum pendulum;
  std::atomic<bool> interrupt{true};
  const Eigen::MatrixXd start = Eigen::MatrixXd::Zero(3, 40);
  const eks::EksResult before = eks::ExtendedKalmanSmoother().solve(pendulum, start, &interrupt);
  EXPECT_TRUE(before.interrupted);
  EXPECT_EQ(before.sweeps, 0);
  EXPECT_EQ(before.states, start);
  // Interrupted during the third sweep's linearization: two sweeps' result comes back, valid.
  interrupt = false;
  pendulum.interrupt_after = &interrupt;
  pendulum.interrupt_calls = 40 + 2 * 80 + 5;  // the first linearization, then a candidate and a linearization per sweep
  eks::EksSettings settings;
  settings.max_sweeps = 60;
  const eks::EksResult result = eks::ExtendedKalmanSmoother(settings).solve(pendulum, start, &interrupt);
  EXPECT_TRUE(result.interrupted);
  EXPECT_GE(result.sweeps, 1);
  EXPECT_LT(result.sweeps, 60);
  EXPECT_TRUE(result.states.allFinite());
  EXPECT_LE(result.objective, result.initial_objective);
  EXPECT_NEAR(result.objective, pendulum.objective(result.states), 1e-9);
}

TEST(Eks, WarmStartShift) {
  Eigen::MatrixXd states(1, 5);
  states << 0, 1, 2, 3, 4;
  const Eigen::MatrixXd shifted = eks::ExtendedKalmanSmoother::shifted(states, 2);
  EXPECT_EQ(shifted, (Eigen::MatrixXd(1, 5) << 2, 3, 4, 4, 4).finished());
}
