#include <atomic>
#include <cmath>
#include <random>
#include <stdexcept>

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

TEST(Eks, ConvergesToAStationaryPointOfTheObjective) {
  // The accept rule keeps the objective history monotone by construction; what it does not
  // guarantee is where the solve ends: at a stationary point of J, its finite-difference
  // gradient (central, over every state entry) small against the gradient at the start. The
  // swing-up takes the damped Gauss-Newton sweeps long (hundreds: J falls by about 1 % per sweep
  // after the first 60), hence the budget.
  const Pendulum pendulum;
  const Eigen::MatrixXd start = Eigen::MatrixXd::Zero(3, 40);
  eks::EksSettings settings;
  settings.max_sweeps = 2000;
  settings.progress_tolerance = 0.0;  // the online budget's early stop off
  const eks::EksResult result = eks::ExtendedKalmanSmoother(settings).solve(pendulum, start);
  ASSERT_TRUE(result.converged);
  EXPECT_NEAR(result.objective, pendulum.objective(result.states), 1e-12);
  auto gradient = [&](const Eigen::MatrixXd& x) {
    Eigen::MatrixXd g(x.rows(), x.cols()), probe = x;
    const double h = 1e-6;
    for (Eigen::Index j = 0; j < x.cols(); ++j)
      for (Eigen::Index i = 0; i < x.rows(); ++i) {
        probe(i, j) = x(i, j) + h;
        const double up = pendulum.objective(probe);
        probe(i, j) = x(i, j) - h;
        g(i, j) = (up - pendulum.objective(probe)) / (2 * h);
        probe(i, j) = x(i, j);
      }
    return g;
  };
  const double at_start = gradient(start).norm(), at_end = gradient(result.states).norm();
  EXPECT_GT(at_start, 1.0);
  EXPECT_LT(at_end, 1e-3 * at_start) << "the EKS stopped away from a stationary point (|grad J| " << at_end << ")";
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
  pendulum.interrupt_calls = 205;  // some sweeps in (the count of cost evaluations a sweep takes is the solver's)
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

TEST(Eks, ACandidateIsRolledOutThroughTheTransitionWithTheModelsResiduals) {
  // One undamped sweep (its full or its half step alpha delta):
  // x'_{t+1} - f(x'_t) = e_t + alpha (delta_{t+1} - F_t delta_t), the linearized transition
  // residual, where adding the step to every state leaves f's second-order error.
  const Pendulum pendulum;
  const Eigen::MatrixXd start = Eigen::MatrixXd::Zero(3, 40);
  eks::EksSettings settings;
  settings.initial_damping = 0.0;
  settings.max_sweeps = 1;
  const Eigen::MatrixXd delta = eks::ExtendedKalmanSmoother(settings).calcStep(pendulum, start, 0.0);
  const eks::EksResult result = eks::ExtendedKalmanSmoother(settings).solve(pendulum, start);
  ASSERT_EQ(result.accepted, 1);
  const double alpha = (result.states.col(0) - start.col(0)).dot(delta.col(0)) / delta.col(0).squaredNorm();
  ASSERT_TRUE(std::abs(alpha - 1.0) < 1e-12 || std::abs(alpha - 0.5) < 1e-12) << alpha;
  double model_gap = 0.0, step_gap = 0.0;  // against the rolled-out states and against start + alpha delta
  for (int t = 0; t + 1 < 40; ++t) {
    Eigen::Vector3d f, f_rolled, f_stepped;
    Eigen::MatrixXd F(3, 3);
    pendulum.transition(t, start.col(t), f, &F);
    pendulum.transition(t, result.states.col(t), f_rolled, nullptr);
    pendulum.transition(t, start.col(t) + alpha * delta.col(t), f_stepped, nullptr);
    const Eigen::Vector3d model = start.col(t + 1) - f + alpha * (delta.col(t + 1) - F * delta.col(t));
    model_gap = std::max(model_gap, (result.states.col(t + 1) - f_rolled - model).cwiseAbs().maxCoeff());
    step_gap = std::max(step_gap, (start.col(t + 1) + alpha * delta.col(t + 1) - f_stepped - model).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(model_gap, 1e-12);
  EXPECT_GT(step_gap, 1e-4);  // the pendulum's sin bends: the plain step would not keep the residuals
}

TEST(Eks, RollingOutConvergesFasterOnAStiffNonlinearChain) {
  // Transitions 30x stiffer than the costs' scale: the plain step's second-order error of f,
  // weighted by the transition precision, is what rejects and damps its sweeps.
  Pendulum pendulum;
  pendulum.L.assign(40, Eigen::Vector3d(3000.0, 3000.0, 1.0));
  const Eigen::MatrixXd start = Eigen::MatrixXd::Zero(3, 40);
  eks::EksSettings settings;
  settings.max_sweeps = 8;
  settings.progress_tolerance = 0.0;
  settings.relative_decrease_tolerance = 0.0;
  settings.rollout = true;
  const eks::EksResult rolled = eks::ExtendedKalmanSmoother(settings).solve(pendulum, start);
  settings.rollout = false;
  const eks::EksResult stepped = eks::ExtendedKalmanSmoother(settings).solve(pendulum, start);
  std::printf("J after 8 sweeps: rolled out %.6g (%d accepted), stepped %.6g (%d accepted), from %.6g\n", rolled.objective,
              rolled.accepted, stepped.objective, stepped.accepted, rolled.initial_objective);
  EXPECT_LT(rolled.objective, stepped.objective);
  EXPECT_NEAR(rolled.objective, pendulum.objective(rolled.states), 1e-9 * rolled.objective);
}

TEST(Eks, ARolledOutSolveIsTheSameOnAnyNumberOfThreads) {
  // One thread rolls out while the others evaluate the costs behind it: the same states and J,
  // bit for bit, for 1, 2 and 3 threads (more than the cores: the waiting ones sleep).
  Pendulum pendulum;
  pendulum.L.assign(40, Eigen::Vector3d(3000.0, 3000.0, 1.0));
  const Eigen::MatrixXd start = Eigen::MatrixXd::Zero(3, 40);
  eks::EksSettings settings;
  settings.max_sweeps = 8;
  settings.rollout = true;
  settings.threads = 1;
  const eks::EksResult one = eks::ExtendedKalmanSmoother(settings).solve(pendulum, start);
  ASSERT_GT(one.accepted, 0);
  for (const int threads : {2, 3}) {
    settings.threads = threads;
    const eks::EksResult many = eks::ExtendedKalmanSmoother(settings).solve(pendulum, start);
    EXPECT_EQ(many.objective, one.objective) << threads << " threads";
    EXPECT_EQ(many.accepted, one.accepted) << threads << " threads";
    EXPECT_TRUE(many.states == one.states) << threads << " threads";
  }
}

TEST(Eks, ATransitionThatThrowsDuringTheRolloutReachesTheCaller) {
  // The threads evaluating costs behind the rollout stop waiting; the solve rethrows.
  class ThrowingPendulum : public Pendulum {
   public:
    void transition(int t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> next, Eigen::MatrixXd* J) const override {
      if (!J && t == 20) throw std::runtime_error("transition failed");  // values only: the rollout's calls
      Pendulum::transition(t, x, next, J);
    }
  };
  const ThrowingPendulum pendulum;
  eks::EksSettings settings;
  settings.rollout = true;
  for (const int threads : {1, 2, 3}) {
    settings.threads = threads;
    eks::ExtendedKalmanSmoother smoother(settings);
    EXPECT_THROW(smoother.solve(pendulum, Eigen::MatrixXd::Zero(3, 40)), std::runtime_error) << threads << " threads";
  }
}
