#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "ode/integrator.hpp"

using namespace rhomp::ode;

namespace {

/// y' = A y with A = [[-1, 2], [-2, -1]] (decaying rotation) plus a stiff third component
/// y3' = -k (y3 - cos t): exact solution known; Jacobian analytic when `with_jacobian`.
class LinearSystem : public OdeSystem {
 public:
  explicit LinearSystem(double stiffness, bool with_jacobian) : k_(stiffness), with_jacobian_(with_jacobian) {}
  int dimension() const override { return 3; }
  void calcRhs(double t, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::VectorXd> ydot) override {
    ++rhs_calls;
    ydot[0] = -y[0] + 2 * y[1];
    ydot[1] = -2 * y[0] - y[1];
    ydot[2] = -k_ * (y[2] - std::cos(t));
  }
  bool providesJacobian() const override { return with_jacobian_; }
  void calcJacobian(double, const Eigen::Ref<const Eigen::VectorXd>&, Eigen::Ref<Eigen::MatrixXd> J) override {
    ++jacobian_calls;
    J.setZero();
    J(0, 0) = -1, J(0, 1) = 2, J(1, 0) = -2, J(1, 1) = -1, J(2, 2) = -k_;
  }
  /// Exact solution from y(0) = (1, 0, 0).
  Eigen::Vector3d exact(double t) const {
    const double e = std::exp(-t);
    // y3 = (k^2 cos t + k sin t)/(k^2 + 1) - k^2/(k^2 + 1) e^{-k t}
    const double k2 = k_ * k_;
    const double y3 = (k2 * std::cos(t) + k_ * std::sin(t)) / (k2 + 1) - k2 / (k2 + 1) * std::exp(-k_ * t);
    return {e * std::cos(2 * t), -e * std::sin(2 * t), y3};
  }

  long rhs_calls = 0, jacobian_calls = 0;

 private:
  double k_;
  bool with_jacobian_;
};

double integrate(Integrator& integrator, OdeSystem& system, double dt, double t_end, Eigen::VectorXd& y, AdvanceStats* total = nullptr) {
  y = Eigen::Vector3d(1, 0, 0);
  double t = 0.0;
  while (t < t_end - 1e-12) {
    const AdvanceStats stats = integrator.advance(system, t, dt, y);
    if (total) {
      total->steps += stats.steps;
      total->rhs_evaluations += stats.rhs_evaluations;
      total->jacobian_evaluations += stats.jacobian_evaluations;
      total->rejected_steps += stats.rejected_steps;
      total->linear_solver_setups += stats.linear_solver_setups;
    }
    t += dt;
  }
  return t;
}

}  // namespace

TEST(Integrators, AllMethodsMatchTheExactSolution) {
  LinearSystem system(5.0, true);
  for (const Method method :
       {Method::CvodeBdf, Method::CvodeAdams, Method::ExplicitEuler, Method::Rk4, Method::ArkodeErk, Method::ArkodeDirk}) {
    IntegratorSettings settings;
    settings.method = method;
    settings.relative_tolerance = 1e-9;
    settings.absolute_tolerance = 1e-11;
    settings.fixed_step = method == Method::ExplicitEuler ? 1e-5 : 1e-3;
    auto integrator = makeIntegrator(settings, 3);
    Eigen::VectorXd y;
    AdvanceStats total;
    const double t = integrate(*integrator, system, 0.025, 2.0, y, &total);
    const double tolerance = method == Method::ExplicitEuler ? 1e-4 : 1e-7;
    EXPECT_LT((y - system.exact(t)).norm(), tolerance) << toString(method);
    EXPECT_GT(total.steps, 0);
    EXPECT_GE(total.rhs_evaluations, total.steps);
    if (method == Method::CvodeBdf || method == Method::ArkodeDirk) {
      EXPECT_GT(total.jacobian_evaluations, 0) << toString(method);
      EXPECT_GT(total.linear_solver_setups, 0) << toString(method);
    } else {
      EXPECT_EQ(total.jacobian_evaluations, 0) << toString(method);
      EXPECT_EQ(total.linear_solver_setups, 0) << toString(method);
    }
  }
}

TEST(Integrators, FixedStepErrorOrders) {
  // Halving the step divides Euler's error by about 2 and RK4's by about 16.
  LinearSystem system(5.0, false);
  for (const auto& [method, ratio] : {std::pair{Method::ExplicitEuler, 2.0}, std::pair{Method::Rk4, 16.0}}) {
    double previous = 0.0;
    for (const double step : {0.01, 0.005, 0.0025}) {
      IntegratorSettings settings;
      settings.method = method;
      settings.fixed_step = step;
      auto integrator = makeIntegrator(settings, 3);
      Eigen::VectorXd y;
      const double t = integrate(*integrator, system, 0.05, 1.0, y);
      const double error = (y - system.exact(t)).norm();
      if (previous > 0.0) {
        EXPECT_NEAR(previous / error, ratio, 0.15 * ratio) << toString(method) << " step " << step;
      }
      previous = error;
    }
  }
}

TEST(Integrators, CvodeErrorsFollowTheTolerance) {
  // The analytic linear case for the two CVODE methods: each tolerance 100 times tighter divides
  // the error by at least 10 (variable order and step: there is no fixed order to see), the error
  // stays within a small multiple of the tolerance, and the work grows.
  LinearSystem system(5.0, true);
  for (const Method method : {Method::CvodeBdf, Method::CvodeAdams}) {
    double previous_error = 0.0;
    long previous_steps = 0;
    for (const double tolerance : {1e-4, 1e-6, 1e-8}) {
      IntegratorSettings settings;
      settings.method = method;
      settings.relative_tolerance = tolerance;
      settings.absolute_tolerance = tolerance * 1e-2;
      auto integrator = makeIntegrator(settings, 3);
      Eigen::VectorXd y;
      AdvanceStats total;
      const double t = integrate(*integrator, system, 0.025, 2.0, y, &total);
      const double error = (y - system.exact(t)).norm();
      EXPECT_LT(error, 50.0 * tolerance) << toString(method) << " tolerance " << tolerance;
      if (previous_error > 0.0) {
        EXPECT_GT(previous_error / error, 10.0) << toString(method) << " tolerance " << tolerance;
        EXPECT_GT(total.steps, previous_steps) << toString(method);
      }
      previous_error = error, previous_steps = total.steps;
    }
  }
}

TEST(Integrators, ArkodeErrorsFollowTheToleranceAndTheOrder) {
  // The analytic linear case for ARKODE's ERK (orders 2, 3, 4, 5) and DIRK (3, 4, 5), in one
  // advance over 2 s (the step controller's own steps, no restarts): each tolerance 100 times
  // tighter divides the error by at least 10 and the error stays within a small multiple of the
  // tolerance; at one tolerance a higher order takes fewer steps.
  LinearSystem system(5.0, true);
  for (const auto& [method, orders] : {std::pair{Method::ArkodeErk, std::vector<int>{2, 3, 4, 5}},
                                       std::pair{Method::ArkodeDirk, std::vector<int>{3, 4, 5}}}) {
    long previous_order_steps = 0;
    for (const int order : orders) {
      double previous_error = 0.0;
      long steps_at_1e6 = 0;
      for (const double tolerance : {1e-4, 1e-6, 1e-8}) {
        IntegratorSettings settings;
        settings.method = method;
        settings.order = order;
        settings.relative_tolerance = tolerance;
        settings.absolute_tolerance = tolerance * 1e-2;
        settings.max_steps = 100000;
        auto integrator = makeIntegrator(settings, 3);
        Eigen::VectorXd y;
        AdvanceStats total;
        const double t = integrate(*integrator, system, 2.0, 2.0, y, &total);
        const double error = (y - system.exact(t)).norm();
        const std::string what = std::string(toString(method)) + " order " + std::to_string(order) + " tolerance " + std::to_string(tolerance);
        EXPECT_LT(error, 50.0 * tolerance) << what;
        if (previous_error > 0.0) {
          EXPECT_GT(previous_error / error, 10.0) << what;
        }
        previous_error = error;
        if (tolerance == 1e-6) steps_at_1e6 = total.steps;
      }
      if (previous_order_steps > 0) {
        EXPECT_LT(steps_at_1e6, previous_order_steps) << toString(method) << " order " << order;
      }
      previous_order_steps = steps_at_1e6;
    }
  }
}

TEST(Integrators, DirkHandlesStiffnessWhereErkPaysForStability) {
  // k = 1e4: ERK's steps are bounded by stability (k h below ~3: at least t k / 3 steps), DIRK's by
  // accuracy only.
  LinearSystem stiff(1e4, true);
  AdvanceStats erk_total, dirk_total;
  for (const Method method : {Method::ArkodeErk, Method::ArkodeDirk}) {
    IntegratorSettings settings;
    settings.method = method;
    settings.relative_tolerance = 1e-6;
    settings.absolute_tolerance = 1e-8;
    settings.max_steps = 100000;
    auto integrator = makeIntegrator(settings, 3);
    Eigen::VectorXd y;
    AdvanceStats& total = method == Method::ArkodeErk ? erk_total : dirk_total;
    const double t = integrate(*integrator, stiff, 0.025, 0.5, y, &total);
    EXPECT_LT((y - stiff.exact(t)).norm(), 1e-4) << toString(method);
  }
  EXPECT_GT(erk_total.steps, 0.5 * 1e4 / 3.0);
  EXPECT_GT(erk_total.steps, 3 * dirk_total.steps);
  // The analytic Jacobian was used: the system saw exactly the evaluations counted.
  EXPECT_EQ(dirk_total.jacobian_evaluations, stiff.jacobian_calls);
  EXPECT_EQ(dirk_total.rhs_evaluations + erk_total.rhs_evaluations, stiff.rhs_calls);
}

TEST(Integrators, BdfUsesTheAnalyticJacobianAndHandlesStiffness) {
  // k = 1e5: explicit methods at the control step diverge, BDF does not.
  LinearSystem stiff(1e5, true);
  IntegratorSettings bdf;
  auto implicit = makeIntegrator(bdf, 3);
  Eigen::VectorXd y;
  AdvanceStats total;
  const double t = integrate(*implicit, stiff, 0.025, 1.0, y, &total);
  EXPECT_LT((y - stiff.exact(t)).norm(), 1e-4);
  EXPECT_GT(total.jacobian_evaluations, 0);
  // The statistics count exactly the calls the system saw: the analytic Jacobian was used.
  EXPECT_EQ(total.jacobian_evaluations, stiff.jacobian_calls);
  EXPECT_EQ(total.rhs_evaluations, stiff.rhs_calls);
  // Without an analytic Jacobian CVODE spends right-hand sides on difference quotients, counted too.
  LinearSystem numeric(1e5, false);
  AdvanceStats numeric_total;
  auto difference_quotients = makeIntegrator(bdf, 3);
  integrate(*difference_quotients, numeric, 0.025, 1.0, y, &numeric_total);
  EXPECT_EQ(numeric.jacobian_calls, 0);
  EXPECT_EQ(numeric_total.rhs_evaluations, numeric.rhs_calls);
  EXPECT_GT(numeric_total.jacobian_evaluations, 0);

  IntegratorSettings euler;
  euler.method = Method::ExplicitEuler;
  auto explicit_euler = makeIntegrator(euler, 3);
  try {
    integrate(*explicit_euler, stiff, 0.025, 5.0, y);  // |1 - k dt| = 2499 per step: overflow
    FAIL() << "explicit Euler at 25 ms should diverge for k = 1e5";
  } catch (const IntegrationError& error) {
    EXPECT_NE(std::string(error.what()).find("non-finite"), std::string::npos) << error.what();
  }
}

TEST(Integrators, CvodeFailuresNameTheFlag) {
  LinearSystem system(5.0, false);
  IntegratorSettings settings;
  settings.max_steps = 2;
  settings.relative_tolerance = 1e-12;
  settings.absolute_tolerance = 1e-14;
  auto integrator = makeIntegrator(settings, 3);
  Eigen::VectorXd y = Eigen::Vector3d(1, 0, 0);
  try {
    integrator->advance(system, 0.0, 10.0, y);
    FAIL() << "no error";
  } catch (const IntegrationError& error) {
    EXPECT_NE(std::string(error.what()).find("CV_TOO_MUCH_WORK"), std::string::npos) << error.what();
  }
  for (const Method method : {Method::ArkodeErk, Method::ArkodeDirk}) {
    settings.method = method;
    auto arkode = makeIntegrator(settings, 3);
    y = Eigen::Vector3d(1, 0, 0);
    try {
      arkode->advance(system, 0.0, 10.0, y);
      ADD_FAILURE() << toString(method) << ": no error";
    } catch (const IntegrationError& error) {
      EXPECT_NE(std::string(error.what()).find("ARK_TOO_MUCH_WORK"), std::string::npos) << error.what();
    }
  }
}

TEST(Integrators, ExceptionsInTheRightHandSidePropagate) {
  struct Throwing : OdeSystem {
    int dimension() const override { return 1; }
    void calcRhs(double, const Eigen::Ref<const Eigen::VectorXd>&, Eigen::Ref<Eigen::VectorXd>) override {
      throw std::runtime_error("sensor gone");
    }
  } system;
  for (const Method method : {Method::CvodeBdf, Method::CvodeAdams, Method::Rk4, Method::ArkodeErk, Method::ArkodeDirk}) {
    IntegratorSettings settings;
    settings.method = method;
    auto integrator = makeIntegrator(settings, 1);
    Eigen::VectorXd y = Eigen::VectorXd::Zero(1);
    EXPECT_THROW(integrator->advance(system, 0.0, 0.1, y), std::runtime_error) << toString(method);
  }
}

TEST(Integrators, SettingsAreChecked) {
  EXPECT_THROW(makeIntegrator({}, 0), std::invalid_argument);
  IntegratorSettings bad;
  bad.relative_tolerance = -1;
  EXPECT_THROW(makeIntegrator(bad, 2), std::invalid_argument);
  EXPECT_EQ(parseMethod("rk4"), Method::Rk4);
  EXPECT_EQ(parseMethod("arkode_dirk"), Method::ArkodeDirk);
  EXPECT_THROW(parseMethod("leapfrog"), std::invalid_argument);
  IntegratorSettings order;
  order.method = Method::ArkodeDirk;
  order.order = 7;  // DIRK tableaux go to 5, ERK's are 2-6 and 8
  EXPECT_THROW(makeIntegrator(order, 2), std::invalid_argument);
  order.method = Method::ArkodeErk;
  EXPECT_THROW(makeIntegrator(order, 2), std::invalid_argument);
  order.order = 8;
  EXPECT_NO_THROW(makeIntegrator(order, 2));
  order.method = Method::Rk4;
  order.order = 3;
  EXPECT_THROW(makeIntegrator(order, 2), std::invalid_argument);
}
