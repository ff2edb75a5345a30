#pragma once
/// @file
/// Where a control step's command comes from, one source per mode of run::Controller:
///  - reactive: the MP layer's step (RMRC from the state, paper sec. II-C);
///  - optimized: blocks of T_s steps, each predicted and optimized from the state it starts in
///    (eq. 11), executed while the MP layer runs along;
///  - rho: the interruptible receding horizon of sec. IV (horizon/receding_horizon.hpp).
/// The controller senses, detects disturbances and keeps the command; a source only advances
/// the MP layer's state to q_{k+1}.

#include <memory>

#include <Eigen/Core>

#include "predict/kinematic_simulator.hpp"
#include "run/controller.hpp"

namespace rhomp::run {

/// What a source did in one step.
struct SourceStep {
  bool optimized = false;     ///< the command came from an optimized block
  bool block_join = false;    ///< it was the first of its block
  bool plan_started = false;  ///< optimized mode: this step planned a block
  const Eigen::VectorXd* prior_command = nullptr;  ///< the block's MP prior at the command's step (null: reactive)
  double wait_ms = 0.0;       ///< wall time the step waited for the rho worker
};

class CommandSource {
 public:
  virtual ~CommandSource() = default;
  /// Before the timed part of step k: work the controller does not count as the step's
  /// computation (the optimized mode plans its block here, its prediction holding `held_risk`).
  virtual void prepare(int k, const predict::SimulationState& state, double held_risk) { (void)k, (void)state, (void)held_risk; }
  /// Step k: `state` (q_k and the sensed world) advanced to the command q_{k+1}; `risk` the sensed
  /// risk, `held_risk` the one a prediction starting now holds (risk::DisturbanceDetector::heldRisk),
  /// `event` the disturbance event of this step.
  virtual SourceStep advance(int k, predict::SimulationState& state, double risk, double held_risk, DisturbanceEvent event,
                             predict::SimulatorWorkspace& workspace) = 0;
  /// The current block's commanded q and MP prior (dof x T_h; empty for the reactive mode).
  virtual Eigen::Ref<const Eigen::MatrixXd> blockTrajectory() const = 0;
  virtual Eigen::Ref<const Eigen::MatrixXd> blockPrior() const = 0;
  virtual const horizon::BlockPlan* plan() const { return nullptr; }
  virtual const horizon::RecedingHorizonScheduler* scheduler() const { return nullptr; }
};

/// The source of `mode` for the scenario (which must outlive it), starting from `initial` (rho
/// plans its first block here). Throws InputError if the mode cannot run the scenario.
std::unique_ptr<CommandSource> makeCommandSource(RunMode mode, const scenario::Scenario& scenario, const predict::SimulationState& initial,
                                                 bool wall_clock);

}  // namespace rhomp::run
