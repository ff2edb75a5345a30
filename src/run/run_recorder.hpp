#pragma once
/// @file
/// run.csv of a closed-loop run (run/closed_loop_run.hpp): the header names every column, and one
/// row per control step holds the state at its time t with what the step decided and measured.

#include <fstream>
#include <optional>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "predict/kinematic_simulator.hpp"
#include "scenario/scenario.hpp"

namespace rhomp::run {

class Controller;

/// What a step adds to the state in its row.
struct StepRecord {
  double risk = 0.0;
  std::string_view active_reaction;
  double min_distance = 0.0;          ///< [m] exact, below 0.2 m (inf beyond)
  std::string_view closest_pair;      ///< "none" without a pair below 0.2 m
  bool optimized = false, block_join = false;
  double tracking_error = 0.0, effort_ratio = 0.0;
  const Eigen::VectorXd* prior_command = nullptr;  ///< the block's MP prediction (optimized and rho modes)
  std::optional<double> lateness_ms;               ///< wall clock: how late the step's work ended
};

class RunRecorder {
 public:
  /// Creates `out_dir` and writes run.csv's header: prior_q_<joint> columns with `prior`,
  /// lateness_ms with `realtime`. Throws InputError where it cannot write.
  RunRecorder(const std::string& out_dir, const scenario::Scenario& scenario, bool prior, bool realtime);

  void write(const predict::SimulationState& state, const Controller& controller, const StepRecord& step);
  void close() { csv_.close(); }

 private:
  const scenario::Scenario& scenario_;
  std::ofstream csv_;
  bool prior_, realtime_;
};

}  // namespace rhomp::run
