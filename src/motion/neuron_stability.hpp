#pragma once
/// @file
/// Linearized stability of explicit integrators on the CTRNN of eq. 4 and the MP attractors.
///
/// A neuron with a constant stimulus s, tau du/dt = F(u) = -u - kappa u^3 + h + w0 f(u) + s, has
/// fixed points F(u*) = 0 with eigenvalue lambda = F'(u*) / tau, F'(u) = -1 - 3 kappa u^2 + w0 f'(u).
/// An explicit one-step method with stability function R is stable at a fixed point when
/// |R(h lambda)| <= 1. On the negative real axis this holds for h |lambda| <= r with r = 2
/// (Euler, R = 1 + z) and r = 2.7853 (RK4, R = 1 + z + z^2/2 + z^3/6 + z^4/24), so the largest
/// stable step is h_max = r tau / |F'(u*)|. With kappa = 0 and a saturated sigmoid F' is about -1:
/// h_max = 2 tau (Euler) and 2.785 tau (RK4); kappa > 0 shrinks it by 1 + 3 kappa u*^2.
///
/// For a hierarchy each neuron's stimulus ranges over what its weights allow (eq. 5-10 with every
/// input in [0, 1]); an MP's attractor rate a K + (1 - a) K_t lies between its gain K and its
/// tracking gain K_t. The coupling terms of the Jacobian (inhibition, parent activations) carry a
/// factor f'(u), small at the saturated fixed points, and are left out here; validation/stiffness
/// checks the prediction against the full Jacobian's eigenvalues along a run.

#include <complex>
#include <limits>
#include <string>
#include <vector>

#include "motion/hierarchy.hpp"
#include "ode/integrator.hpp"

namespace rhomp::motion {

/// tau du/dt of eq. 4 for a constant stimulus s, and its derivative in u.
double neuronDrive(const NeuronParams& params, double u, double stimulus);
double neuronDriveDerivative(const NeuronParams& params, double u);

struct NeuronFixedPoint {
  double u = 0.0;
  double eigenvalue = 0.0;  ///< F'(u*) / tau [1/s]
  bool stable() const { return eigenvalue < 0.0; }
};

/// All fixed points of eq. 4 for a constant stimulus, ascending: sign changes of F on a grid of
/// 2000 cells over the interval that holds every root (|u| <= |h| + |w0| + |s| + 1), refined by
/// bisection. A double root where F touches zero without changing sign is not reported.
std::vector<NeuronFixedPoint> neuronFixedPoints(const NeuronParams& params, double stimulus);

/// The rest state: the stable fixed point without stimulus nearest h (h itself when there is none).
/// With kappa = 0 it is h + w0 f(h) to first order (-1.797 for the paper's values); kappa > 0 pulls
/// it towards 0 (-0.95 at kappa = 1).
double neuronRestState(const NeuronParams& params);

/// r of the method: z = h lambda in [-r, 0] keeps |R(z)| <= 1. 2 for Euler, 2.785293563 for RK4,
/// infinity for the CVODE methods (error-controlled, BDF A(alpha)-stable).
double realStabilityInterval(ode::Method method);
/// |R(z)| <= 1 (Euler, RK4); always true for the CVODE methods.
bool insideStabilityRegion(ode::Method method, std::complex<double> z);

/// The linearized step limit of an explicit method and what sets it.
struct StepLimit {
  double step = std::numeric_limits<double>::infinity();  ///< largest stable step [s]
  double rate = 0.0;                                       ///< the largest |lambda| [1/s]
  std::string limited_by;                                  ///< what has that rate
};

/// One neuron over constant stimuli in [s_min, s_max] (33 samples): the stable fixed point with the
/// largest |lambda|.
StepLimit neuronStepLimit(const NeuronParams& params, ode::Method method, double s_min, double s_max);

/// The range of eq. 5-10 for neuron e of `model` with every input (a_P, f(u_k), g, r, p, rho) in
/// [0, 1] (a_P = 1 under the root).
std::pair<double, double> stimulusRange(const MotionModel& model, int neuron);

/// Every neuron over its stimulus range and every MP's attractor rate max(K, K_t).
StepLimit hierarchyStepLimit(const MotionModel& model, ode::Method method);

/// The step an explicit integrator takes within a control step dt (integrator.hpp: ceil(dt /
/// fixed_step) equal steps, one if fixed_step is 0).
double explicitStep(const ode::IntegratorSettings& settings, double dt);

/// A warning when `settings` is Euler or RK4 and its step exceeds hierarchyStepLimit (empty
/// otherwise): names the step, the limit, what sets it and the remedy the stiffness study
/// supports (validation/stiffness: CVODE Adams at rtol 1e-6 was the fastest integrator with an
/// activation error below 0.01 on the candy hierarchy wherever Euler and RK4 diverged). The
/// limit is conservative with kappa > 0: it takes every neuron's most extreme stimulus.
std::string explicitStabilityWarning(const MotionModel& model, const ode::IntegratorSettings& settings, double dt);

}  // namespace rhomp::motion
