#pragma once
/// @file
/// The interruptible receding horizon of the paper's sec. IV-A and Fig. 3.
///
/// The robot executes blocks of T_s steps. While block b executes, a worker thread rolls the
/// MP layer out along b's commands from the state b started in (the expected state at b's end),
/// predicts T_h steps from there (the prior) and optimizes them with the EKS: block b + 1, which
/// therefore starts exactly where b ends (no jump in the commanded positions). The MP layer that
/// executes b runs with the risks b was predicted with (blockRisk()), so its state at b's end is
/// the one b + 1 was planned from; a new risk enters at the join, through the CTRNN's inputs,
/// which blend (a risk sensed during b but applied to the rollout would make b + 1 start from
/// activations b never had: a jump in the commanded velocity).
///
/// When a disturbance starts (risk/disturbance.hpp) the optimization in progress is dropped, and
/// the kinematic prediction alone (held_risk, as in every prediction during a disturbance) gives
/// the next resume_steps (T_r) steps, starting from the state k steps ahead: the steps until then
/// are already on their way to the robot; the worker optimizes the block after it (planned T_r dt
/// ahead, not T_s dt: on the wall clock its deadline interrupts it as any job's). When it ends
/// (the risk released), the same happens with the sensed risk: the reaction ends k steps later
/// with a fresh prediction for T_r steps. A prediction's risk at each step is eq. 12 from its
/// predicted world, never below the risk it holds (KinematicSimulator::stepRisk); a block keeps
/// its prediction's risks, step by step, for the MP layer executing it. k = 1 + floor(T_c / dt), where T_c is the time to compute the reaction's first
/// command (state copy, k-step rollout, one MP step): modeled under the simulated clock, the
/// largest measured so far under the wall clock. The reacting block is computed one step per
/// control step (so its first command costs one MP step, not T_r of them), while the worker
/// predicts it in full to its end and optimizes the block after it: T_r steps later the motion
/// is optimal again.
///
/// Clocks. Simulated: a job's result is available when its block starts, however long it took
/// (the modeled latency is T_s dt, the paper's definition of T_s); jobs dropped by a disturbance
/// are discarded, so a run repeats bit for bit. Wall: the caller paces the loop at dt; a job
/// still running `deadline_margin_steps` before its block starts is interrupted and its best
/// trajectory so far is used (if the EKS had not finished one sweep, its prior: a predicted block;
/// likewise for a non-finite EKS result);
/// the worker's OpenMP threads leave one core to the control loop.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include <Eigen/Core>

#include "horizon/horizon_config.hpp"
#include "predict/kinematic_simulator.hpp"

namespace rhomp::horizon {

enum class Clock { Simulated, Wall };

enum class BlockSource { Optimized, Predicted };

/// A change of the disturbance state at a control step (risk/disturbance.hpp).
enum class RiskEvent { None, Onset, Release };

/// One executed block.
struct ExecutedBlock {
  int start_step = 0;
  BlockSource source = BlockSource::Optimized;
  bool reaction = false;  ///< predicted because a disturbance started
  bool resumed = false;   ///< predicted because a disturbance ended (T_r steps long)
  bool deadline_interrupted = false;  ///< wall clock: the EKS was stopped at its deadline
  double join_gap = 0.0;  ///< max_i |q_i(0) - the last command_i| where the block took over [rad]
  int sweeps = 0, accepted = 0;
  bool converged = false, warm_started = false;
  double prediction_ms = 0.0, optimization_ms = 0.0;  ///< wall time of the worker's prediction and EKS
  double prior_objective = 0.0, initial_objective = 0.0, objective = 0.0;  ///< J of eq. 11 (optimized blocks)
  double intervention_rad = 0.0;  ///< BlockPlan's
  bool prior_touches_cost = false;
  /// Wall clock: the worker's block was not ready when it was due (the optimizer past its
  /// deadline); the control loop did not wait, the MP prediction streamed instead.
  bool late = false;
  std::string optimizer_error;  ///< BlockPlan's: the optimizer threw, the block is the prediction
};

/// One interruption.
struct Interruption {
  int detected_step = 0;  ///< the control step at which the disturbance was detected
  int lead_steps = 0;     ///< k: the reacting block starts at detected_step + k
  double compute_ms = 0.0;  ///< wall time to compute the reaction's first command
  double latency_ms = 0.0;  ///< detection to the first reacting command: k dt (simulated), measured (wall)
};

class RecedingHorizonScheduler {
 public:
  /// Keeps a copy of the config (its simulator must outlive the scheduler). Throws InputError
  /// unless T_h >= T_s + 2 (room for a reaction's lead steps; the lead is capped at T_h - T_s - 1).
  RecedingHorizonScheduler(const HorizonConfig& config, Clock clock);
  ~RecedingHorizonScheduler();  // drops the running job and joins the worker
  RecedingHorizonScheduler(const RecedingHorizonScheduler&) = delete;
  RecedingHorizonScheduler& operator=(const RecedingHorizonScheduler&) = delete;

  /// Before the clock starts: plans the first block from `initial` (waiting for it) and starts
  /// the worker on the second.
  void start(const predict::SimulationState& initial, double risk);

  /// Control step k (`live` is the state at step k, `risk` the floor of the risk predictions starting now hold,
  /// `event` whether a disturbance started or ended now): the commanded joint positions for step k + 1.
  const Eigen::VectorXd& command(int k, const predict::SimulationState& live, double risk, RiskEvent event);

  /// The MP prediction's joint positions at the step of the last command (the prior the EKS
  /// started from; for predicted blocks the command itself), as in the paper's Fig. 6.
  const Eigen::VectorXd& priorCommand() const { return prior_command_; }
  /// Where the last command came from, and whether it was the first of its block.
  BlockSource source() const { return current_.record.source; }
  /// The risk of the step to the last command in the current block's prediction: the MP layer
  /// executing the block runs with its prediction's risks, so that its state at the block's end
  /// is the state the next block was planned from.
  double blockRisk() const { return command_risk_; }
  bool blockJoin() const { return block_join_; }
  /// The executing block's commanded q (dof x T_h; a streamed block's columns up to the last
  /// command) and, for an optimized block, its MP prior (else empty).
  const Eigen::MatrixXd& currentBlockQ() const { return current_.q; }
  const Eigen::MatrixXd& currentBlockPrior() const { return current_.prior; }

  const std::vector<ExecutedBlock>& blocks() const { return executed_; }
  const std::vector<Interruption>& interruptions() const { return interruptions_; }
  /// Wall time the last command() waited for the worker [ms] (a block join whose job was still running).
  double lastWaitMs() const { return last_wait_ms_; }
  /// Jobs dropped because a disturbance started or ended while they ran.
  int droppedJobs() const { return dropped_jobs_; }

 private:
  struct Block {
    ExecutedBlock record;
    Eigen::MatrixXd q;       ///< column j: the commanded q at step record.start_step + j
    Eigen::MatrixXd states;  ///< optimized blocks: the EKS states (q; a), for the next warm start
    Eigen::MatrixXd prior;   ///< optimized blocks: the MP prediction's q, like q
    int length = 0;          ///< steps it executes before its successor starts: T_s, or T_r for a streamed block
    bool streamed = false;   ///< a reacting block: columns computed one per control step
    int computed = 0;        ///< streamed blocks: columns computed so far
    predict::SimulationState stream;  ///< streamed blocks: the prediction's state after `computed` steps
    /// Column j: the risk of the step from column j to j + 1 (KinematicSimulator::stepRisk:
    /// predicted from the world, at least `held_risk`).
    Eigen::VectorXd risk;
    double held_risk = 0.0;  ///< streamed blocks: the floor of their risk (also the job that rolls them out uses it)
  };
  struct Job;

  /// Column j of a block, computing predicted columns up to j on demand.
  Eigen::Ref<const Eigen::VectorXd> column(Block& block, int j);
  /// Drops the running job and starts a predicted block k + lead from the current one's
  /// commands, `risk` its risk's floor: a reaction (Onset), the end of one (Release), both T_r
  /// steps long, or on the wall clock a worker past its deadline (None: the block is marked
  /// late; T_s steps).
  void replanAfter(int k, const predict::SimulationState& live, double risk, RiskEvent event);
  /// Queues the job that plans the block following `block`, which starts in state `from`.
  void launchSuccessor(const Block& block, predict::SimulationState from, double risk);
  /// Waits for a job and turns its result into a block.
  Block takeResult(const std::shared_ptr<Job>& job);
  /// The job has returned (its result can be taken without waiting).
  bool finished(const std::shared_ptr<Job>& job);
  void workerLoop();
  void runJob(Job& job);
  int leadSteps() const;
  int resumeSteps() const;

  HorizonConfig config_;
  Clock clock_;
  predict::SimulatorWorkspace loop_workspace_;  ///< rollouts and reacting blocks in the control loop

  Block current_;
  std::unique_ptr<Block> pending_;  ///< a predicted block (reacting or resumed) that starts at a later step
  std::shared_ptr<Job> next_job_;            ///< plans the block after the current (or pending) one
  bool block_join_ = false;
  Eigen::VectorXd command_, prior_command_;
  double command_risk_ = 0.0;
  std::vector<ExecutedBlock> executed_;
  std::vector<Interruption> interruptions_;
  std::chrono::steady_clock::time_point detected_at_;
  double last_wait_ms_ = 0.0;
  double max_reaction_ms_ = 0.0;  ///< wall clock: the largest T_c measured (a calibration at start)
  int dropped_jobs_ = 0;

  // The worker: one thread, jobs in order; the planner and its workspace are used only there.
  struct WorkerState;
  std::unique_ptr<WorkerState> worker_state_;
  std::mutex mutex_;
  std::condition_variable job_queued_, job_done_;
  std::deque<std::shared_ptr<Job>> queue_;
  bool stopping_ = false;
  std::thread worker_;
};

}  // namespace rhomp::horizon
