#pragma once
/// @file
/// The sweeps of `rhomp validate stiffness` (internal to validation/stiffness): the neuron of
/// eq. 4 alone over tau x stimulus at one kappa, and one replay cell (a system at one tau and
/// kappa under the recorded kinematic inputs), each integrator measured against a tight
/// reference (errors, status, the linearized and the eigenvalue stability limits).

#include <optional>
#include <string>
#include <vector>

#include "ode/integrator.hpp"
#include "stiffness/replay.hpp"
#include "stiffness/stiffness.hpp"

namespace rhomp::validation {

struct IntegratorSpec {
  std::string label;
  ode::IntegratorSettings settings;
  /// Euler or RK4 at a fixed step: an explicit method with a stability limit on its step.
  bool isFixedStep() const { return settings.method == ode::Method::ExplicitEuler || settings.method == ode::Method::Rk4; }
};


/// The options' methods: Euler and RK4 at one step per control step, the adaptive ones (CVODE
/// BDF and Adams, ARKODE ERK and DIRK) at each of the options' tolerances (absolute 1/100 of it).
std::vector<IntegratorSpec> integratorsOf(const StiffnessOptions& options);

struct ReplayJob {
  std::string system;
  const motion::MotionModel* model = nullptr;  ///< set where the cell is computed
  double tau = 0, kappa = 0;
  bool own = false;  ///< the scenario's tau and kappa
};

struct ReplayOutcome {
  std::vector<StiffnessCell> cells;
  SpectrumStats spectrum;
  std::string spectrum_rows;  ///< spectrum.csv rows (own cell)
  std::optional<ReferenceCheck> check;
  bool reference_fallback = false;
  std::string line;           ///< for the progress line
};

/// The first index j with flags[j..end) all true (where a boundary lies on a tau grid);
/// flags.size() if flags.back() is false.
int firstOfTail(const std::vector<bool>& flags);

/// The replay cell `job`: the spectrum along its reference, its cells for every integrator.
ReplayOutcome runReplayJob(const ReplayJob& job, const KinematicRecord& record, const robot::RobotModel& robot,
                           const motion::NeuronParams& base, const std::vector<IntegratorSpec>& integrators, double activation_tolerance);

/// One kappa of the neuron's sweep (a work unit): its cells and stability boundaries.
struct NeuronOutcome {
  std::vector<StiffnessCell> cells;
  std::vector<StabilityBoundary> boundaries;
  std::string line;  ///< for the progress line
};

/// The neuron of eq. 4 alone over tau x stimulus at one kappa (the grids of `grids`).
NeuronOutcome sweepNeuron(const motion::NeuronParams& base, double dt, const std::vector<IntegratorSpec>& integrators,
                          const StiffnessOptions& options, const StiffnessSummary& grids, double kappa);

}  // namespace rhomp::validation
