/// @file
/// Explicit Euler and classical RK4 at a fixed step.

#include <cmath>

#include "ode/explicit_integrators.hpp"

namespace rhomp::ode {

FixedStepIntegrator::FixedStepIntegrator(const IntegratorSettings& settings, int dimension)
    : Integrator(settings, dimension),
      k1_(dimension), k2_(dimension), k3_(dimension), k4_(dimension), stage_(dimension) {}

AdvanceStats FixedStepIntegrator::advance(OdeSystem& system, double t, double dt, Eigen::Ref<Eigen::VectorXd> y) {
  const double max_step = settings_.fixed_step > 0.0 ? settings_.fixed_step : dt;
  const long steps = std::max(1L, static_cast<long>(std::ceil(dt / max_step - 1e-9)));
  const double h = dt / static_cast<double>(steps);
  AdvanceStats stats;
  for (long i = 0; i < steps; ++i) {
    const double ti = t + static_cast<double>(i) * h;
    system.calcRhs(ti, y, k1_);
    if (settings_.method == Method::ExplicitEuler) {
      y.noalias() += h * k1_;
      stats.rhs_evaluations += 1;
    } else {  // y_{n+1} = y_n + h/6 (k1 + 2 k2 + 2 k3 + k4)
      stage_.noalias() = y + 0.5 * h * k1_;
      system.calcRhs(ti + 0.5 * h, stage_, k2_);
      stage_.noalias() = y + 0.5 * h * k2_;
      system.calcRhs(ti + 0.5 * h, stage_, k3_);
      stage_.noalias() = y + h * k3_;
      system.calcRhs(ti + h, stage_, k4_);
      y.noalias() += (h / 6.0) * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_);
      stats.rhs_evaluations += 4;
    }
    ++stats.steps;
    if (!y.allFinite())
      throw IntegrationError(std::string(toString(settings_.method)) + ": the state became non-finite at t = " +
                             std::to_string(ti + h) + " (step " + std::to_string(h) + " s beyond the stability limit?)");
  }
  return stats;
}

}  // namespace rhomp::ode
