#pragma once
/// @file
/// Faults for the tests (tests/run/test_faults.cpp) to inject, each read at one place in the
/// library, so that every documented safe outcome is tested. Not a run-time option: no scenario
/// key, command-line flag or environment variable sets them; a test sets and resets them.
///
/// | fault | read in | safe outcome |
/// |---|---|---|
/// | optimizer_throws | BlockPlanner::plan | the block executes its MP prediction (BlockPlan::optimizer_error says why) |
/// | optimizer_nan | BlockPlanner::plan | the block executes its MP prediction (a non-finite result is not optimized) |
/// | optimizer_delay_ms | BlockPlanner::plan | wall clock: the scheduler does not wait for a late block, it streams the MP prediction (ExecutedBlock::late) |
/// | integrator_fails_at | KinematicSimulator's MP advance | the run stops, run.csv and summary.json keep the steps so far (`stopped`), exit 4 |

#include <atomic>
#include <limits>

namespace rhomp::fault_injection {

struct Faults {
  std::atomic<bool> optimizer_throws{false};
  std::atomic<bool> optimizer_nan{false};
  std::atomic<int> optimizer_delay_ms{0};  ///< the EKS takes this much longer, ignoring its interruption
  /// The MP layer's ODE throws ode::IntegrationError at every advance that starts at simulated
  /// time t >= this (s). A time, not a count: in --mode rho the worker's predictions and the
  /// loop's steps advance concurrently, and a dropped job's advances depend on timing.
  std::atomic<double> integrator_fails_at{std::numeric_limits<double>::infinity()};

  void reset() {
    optimizer_throws = false;
    optimizer_nan = false;
    optimizer_delay_ms = 0;
    integrator_fails_at = std::numeric_limits<double>::infinity();
  }
};

/// The process's faults (all off unless a test sets them).
inline Faults& faults() {
  static Faults instance;
  return instance;
}

}  // namespace rhomp::fault_injection
