#include <atomic>
#include <cmath>
#include <random>

#include <Eigen/Cholesky>
#include <gtest/gtest.h>

#include "eks/extended_kalman_smoother.hpp"

using namespace rhomp;

namespace {

/// r_t = C_t x - d_t, f_t(x) = A_t x + b_t: a linear-quadratic chain with random data.
class LinearChain : public problem::ChainProblem {
 public:
  LinearChain(int steps, int n, int m, unsigned seed) : T_(steps), n_(n), m_(m) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> N(0.0, 1.0);
    auto random = [&](int rows, int cols) { return Eigen::MatrixXd(Eigen::MatrixXd::NullaryExpr(rows, cols, [&] { return N(rng); })); };
    for (int t = 0; t < T_; ++t) {
      C.push_back(random(m, n));
      d.push_back(random(m, 1));
      A.push_back(Eigen::MatrixXd::Identity(n, n) + 0.3 * random(n, n));
      b.push_back(random(n, 1));
      L.push_back((random(n, 1).array().abs() + 0.5).matrix());
    }
  }
  int steps() const override { return T_; }
  int stateDimension() const override { return n_; }
  int residualDimension(int) const override { return m_; }
  void calcResidual(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> r,
                    Eigen::Ref<Eigen::MatrixXd> J) const override {
    r = C[t] * x - d[t].col(0);
    J = C[t];
  }
  void calcTransition(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> next,
                      Eigen::Ref<Eigen::MatrixXd> J) const override {
    next = A[t] * x + b[t].col(0);
    J = A[t];
  }
  Eigen::VectorXd transitionSqrtPrecision(int t) const override { return L[t].col(0); }

  /// The minimizer from the dense normal equations of the stacked least-squares problem.
  Eigen::MatrixXd denseSolution() const {
    const int rows = T_ * m_ + (T_ - 1) * n_, cols = T_ * n_;
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(rows, cols);
    Eigen::VectorXd c = Eigen::VectorXd::Zero(rows);
    int row = 0;
    for (int t = 0; t < T_; ++t, row += m_) {
      M.block(row, t * n_, m_, n_) = C[t];
      c.segment(row, m_) = d[t].col(0);
    }
    for (int t = 0; t + 1 < T_; ++t, row += n_) {  // L (x_{t+1} - A x_t - b)
      M.block(row, t * n_, n_, n_) = -(L[t].col(0).asDiagonal() * A[t]);
      M.block(row, (t + 1) * n_, n_, n_) = L[t].col(0).asDiagonal();
      c.segment(row, n_) = L[t].col(0).cwiseProduct(b[t].col(0));
    }
    const Eigen::VectorXd x = (M.transpose() * M).ldlt().solve(M.transpose() * c);
    return Eigen::Map<const Eigen::MatrixXd>(x.data(), n_, T_);
  }

  std::vector<Eigen::MatrixXd> C, d, A, b, L;

 private:
  int T_, n_, m_;
};

/// A pendulum driven to the upright with a soft end goal: nonlinear transition and residuals.
class Pendulum : public problem::ChainProblem {
 public:
  mutable int residual_calls = 0;
  std::atomic<bool>* interrupt_after = nullptr;
  int interrupt_calls = 0;
  int steps() const override { return 40; }
  int stateDimension() const override { return 3; }  // angle, velocity, torque
  int residualDimension(int) const override { return 3; }
  void calcResidual(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> r,
                    Eigen::Ref<Eigen::MatrixXd> J) const override {
    if (interrupt_after && ++residual_calls > interrupt_calls) interrupt_after->store(true);
    const double w = t == steps() - 1 ? 30.0 : 0.1;  // goal at the end: angle pi, at rest
    r << w * (x[0] - M_PI), w * x[1], 0.3 * x[2];
    J.setZero();
    J(0, 0) = w;
    J(1, 1) = w;
    J(2, 2) = 0.3;
  }
  void calcTransition(int, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> next,
                      Eigen::Ref<Eigen::MatrixXd> J) const override {
    const double dt = 0.05;
    next << x[0] + dt * x[1], x[1] + dt * (-9.81 * std::sin(x[0]) + x[2]), x[2];
    J << 1, dt, 0, -dt * 9.81 * std::cos(x[0]), 1, dt, 0, 0, 1;
  }
  Eigen::VectorXd transitionSqrtPrecision(int) const override { return Eigen::Vector3d(100.0, 100.0, 1.0); }
};

}  // namespace

TEST(Eks, OneSweepSolvesALinearQuadraticProblemExactly) {
  const LinearChain chain(8, 3, 2, 5);
  const Eigen::MatrixXd start = Eigen::MatrixXd::Random(3, 8);
  const Eigen::MatrixXd delta = eks::ExtendedKalmanSmoother::calcStep(chain, start, 0.0);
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
  EXPECT_NEAR(result.objective, pendulum.calcObjective(result.states), 1e-12);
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
  pendulum.interrupt_calls = 2 * 40 + 3 * 40 + 5;  // objective + linearization calls per sweep
  eks::EksSettings settings;
  settings.max_sweeps = 60;
  const eks::EksResult result = eks::ExtendedKalmanSmoother(settings).solve(pendulum, start, &interrupt);
  EXPECT_TRUE(result.interrupted);
  EXPECT_GE(result.sweeps, 1);
  EXPECT_LT(result.sweeps, 60);
  EXPECT_TRUE(result.states.allFinite());
  EXPECT_LE(result.objective, result.initial_objective);
  EXPECT_NEAR(result.objective, pendulum.calcObjective(result.states), 1e-9);
}

TEST(Eks, WarmStartShift) {
  Eigen::MatrixXd states(1, 5);
  states << 0, 1, 2, 3, 4;
  const Eigen::MatrixXd shifted = eks::ExtendedKalmanSmoother::shifted(states, 2);
  EXPECT_EQ(shifted, (Eigen::MatrixXd(1, 5) << 2, 3, 4, 4, 4).finished());
}
