#pragma once
/// @file
/// ARKODE's adaptive Runge-Kutta methods (internal to librhomp_ode; use makeIntegrator): ERKStep
/// (explicit, embedded error estimate) and ARKStep with the whole right-hand side implicit (DIRK,
/// Newton with a dense direct solver, the system's analytic Jacobian when it has one).

#include "ode/integrator.hpp"

namespace rhomp::ode {

class ArkodeIntegrator final : public Integrator {
 public:
  ArkodeIntegrator(const IntegratorSettings& settings, int dimension);
  ~ArkodeIntegrator() override;
  AdvanceStats advance(OdeSystem& system, double t, double dt, Eigen::Ref<Eigen::VectorXd> y) override;

  struct Memory;  ///< SUNDIALS objects, kept out of this header

 private:
  std::unique_ptr<Memory> memory_;
};

}  // namespace rhomp::ode
