#pragma once
/// @file
/// CVODE BDF and Adams (internal to librhomp_ode; use makeIntegrator).

#include "ode/integrator.hpp"

namespace rhomp::ode {

class CvodeIntegrator final : public Integrator {
 public:
  CvodeIntegrator(const IntegratorSettings& settings, int dimension);
  ~CvodeIntegrator() override;
  AdvanceStats advance(OdeSystem& system, double t, double dt, Eigen::Ref<Eigen::VectorXd> y) override;

  struct Memory;  ///< SUNDIALS objects, kept out of this header

 private:
  std::unique_ptr<Memory> memory_;
};

}  // namespace rhomp::ode
