#pragma once
/// @file
/// Explicit Euler and RK4 (internal to librhomp_ode; use makeIntegrator).

#include "ode/integrator.hpp"

namespace rhomp::ode {

class FixedStepIntegrator final : public Integrator {
 public:
  FixedStepIntegrator(const IntegratorSettings& settings, int dimension);
  AdvanceStats advance(OdeSystem& system, double t, double dt, Eigen::Ref<Eigen::VectorXd> y) override;

 private:
  Eigen::VectorXd k1_, k2_, k3_, k4_, stage_;
};

}  // namespace rhomp::ode
