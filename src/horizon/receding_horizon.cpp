#include "horizon/receding_horizon.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <thread>

#include "common/input_error.hpp"
#include "common/stopwatch.hpp"
#include "horizon/block_planner.hpp"

namespace rhomp::horizon {

namespace {
/// On the wall clock the control loop needs a core of its own: the optimization gets the others
/// (the config's optimizer.eks.threads where it sets them).
int optimizerThreads(const HorizonConfig& config, Clock clock) {
  if (clock != Clock::Wall || config.optimizer.eks.threads > 0) return -1;
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()) - 1);
}
}  // namespace

/// Plans the block that starts at `start_step`: from `from` (the state its predecessor starts
/// in) the predecessor is rolled out, along its commands or by its kinematic prediction, then
/// the block is predicted and optimized from where the rollout ends.
struct RecedingHorizonScheduler::Job {
  int start_step = 0;
  predict::SimulationState from;
  Eigen::MatrixXd rollout;   ///< the predecessor's commands q_1..q_{T_s}; empty: `predict_steps` MP steps
  Eigen::VectorXd rollout_risk;  ///< the risks of the predecessor's steps (with `rollout`)
  int predict_steps = 0;
  double predecessor_held_risk = 0.0;  ///< the predecessor's held risk (with `predict_steps`)
  double risk = 0.0;         ///< the floor of the block's prediction's risk (KinematicSimulator::stepRisk)
  Eigen::MatrixXd previous;  ///< the predecessor's optimized states (warm start); empty: none
  std::atomic<bool> interrupt{false};
  bool done = false;  ///< guarded by mutex_
  Block result;
  /// What the prediction threw (the MP layer's ODE failed): rethrown on the control thread when
  /// the block is taken, so that the run stops with it instead of the worker terminating the process.
  std::exception_ptr error;
};

struct RecedingHorizonScheduler::WorkerState {
  WorkerState(const HorizonConfig& config, int threads) : planner(config, threads), workspace(config.simulator->createWorkspace()) {}
  BlockPlanner planner;
  predict::SimulatorWorkspace workspace;
};

RecedingHorizonScheduler::RecedingHorizonScheduler(const HorizonConfig& config, Clock clock)
    : config_(config),
      clock_(clock),
      loop_workspace_(config.simulator->createWorkspace()),
      worker_state_(std::make_unique<WorkerState>(config, optimizerThreads(config, clock))) {
  const int needed = config.block_steps + 2;  // a lead of at least one step
  if (config.horizon_steps < needed)
    throw InputError(config.source + ": parameters.horizon_steps (" + std::to_string(config.horizon_steps) +
                     ") must be at least block_steps + 2 (" + std::to_string(needed) +
                     ") for --mode rho");
  worker_ = std::thread([this] { workerLoop(); });
}

RecedingHorizonScheduler::~RecedingHorizonScheduler() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
    queue_.clear();
    if (next_job_) next_job_->interrupt = true;
  }
  job_queued_.notify_all();
  worker_.join();
}

int RecedingHorizonScheduler::leadSteps() const {
  const double compute_ms = clock_ == Clock::Simulated ? config_.receding_horizon.modeled_reaction_ms : max_reaction_ms_;
  const double lead = 1.0 + std::floor(compute_ms / (1000.0 * config_.dt));
  // The blocks hold T_h columns: a slower reaction than that allows still starts T_h - T_s - 1 steps ahead.
  return static_cast<int>(std::min<double>(lead, config_.horizon_steps - config_.block_steps - 1));
}

void RecedingHorizonScheduler::start(const predict::SimulationState& initial, double risk) {
  if (clock_ == Clock::Wall) {  // calibration of T_c: a state copy and one MP step
    const auto started = std::chrono::steady_clock::now();
    predict::SimulationState copy = initial;
    config_.simulator->step(copy, risk, loop_workspace_);
    max_reaction_ms_ = millisecondsSince(started);
  }
  auto first = std::make_shared<Job>();
  first->start_step = 0;
  first->from = initial;
  first->risk = risk;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(first);
  }
  job_queued_.notify_one();
  current_ = takeResult(first);
  executed_.push_back(current_.record);
  command_ = current_.q.col(0);
  command_risk_ = current_.risk(0);
  predict::SimulationState from = initial;
  config_.simulator->setJointPositions(from, current_.q.col(0), loop_workspace_);
  launchSuccessor(current_, std::move(from), risk);
}

Eigen::Ref<const Eigen::VectorXd> RecedingHorizonScheduler::column(Block& block, int j) {
  if (j >= block.q.cols()) throw std::logic_error("RecedingHorizonScheduler: a block has no column " + std::to_string(j));
  for (; block.streamed && block.computed < j; ++block.computed) {
    block.risk(block.computed) = config_.simulator->predictStep(block.stream, block.held_risk, loop_workspace_);
    block.q.col(block.computed + 1) = block.stream.q;
  }
  return block.q.col(j);
}

int RecedingHorizonScheduler::resumeSteps() const {
  const int steps = config_.receding_horizon.resume_steps;
  return steps > 0 ? steps : std::max(1, config_.block_steps / 4);
}

void RecedingHorizonScheduler::replanAfter(int k, const predict::SimulationState& live, double risk, RiskEvent event) {
  const auto started = std::chrono::steady_clock::now();
  if (event == RiskEvent::Onset) detected_at_ = started;
  const int lead = leadSteps();
  if (next_job_) {
    std::lock_guard<std::mutex> lock(mutex_);
    next_job_->interrupt = true;
    for (auto it = queue_.begin(); it != queue_.end(); ++it)
      if (*it == next_job_) {
        queue_.erase(it);
        break;
      }
    next_job_.reset();
    ++dropped_jobs_;
  }
  // A block still waiting for its start (an event less than `lead` steps ago) is replaced.
  pending_.reset();
  auto block = std::make_unique<Block>();
  predict::SimulationState& s = block->stream;
  s = live;
  const int offset = k - current_.record.start_step;
  config_.simulator->setJointPositions(s, column(current_, offset), loop_workspace_);
  for (int j = 1; j <= lead; ++j) {
    column(current_, offset + j);  // a streamed block's columns (and their risks) up to it
    config_.simulator->stepTo(s, current_.risk(offset + j - 1), current_.q.col(offset + j), loop_workspace_);
  }
  block->record.start_step = k + lead;
  block->record.source = BlockSource::Predicted;
  block->record.reaction = event == RiskEvent::Onset;
  block->record.resumed = event == RiskEvent::Release;
  // A reaction or its end: T_r steps, so that the optimization takes over soon; a late worker's
  // stand-in: T_s, the time the next job needs.
  block->length = event == RiskEvent::None ? config_.block_steps : resumeSteps();
  block->streamed = true;
  block->held_risk = risk;
  block->risk = Eigen::VectorXd::Zero(config_.horizon_steps);
  predict::KinematicSimulator::startJoinBlend(s, config_.receding_horizon.join_blend_steps);
  block->q.resize(live.q.size(), config_.horizon_steps);
  block->q.col(0) = s.q;
  launchSuccessor(*block, s, risk);
  column(*block, 1);  // its first command, ready before its step starts
  if (event == RiskEvent::Onset) {
    const double compute_ms = millisecondsSince(started);
    if (clock_ == Clock::Wall) max_reaction_ms_ = std::max(max_reaction_ms_, compute_ms);
    interruptions_.push_back({k, lead, compute_ms, 1000.0 * lead * config_.dt});
  }
  pending_ = std::move(block);
}

const Eigen::VectorXd& RecedingHorizonScheduler::command(int k, const predict::SimulationState& live, double risk, RiskEvent event) {
  block_join_ = false;
  last_wait_ms_ = 0.0;
  // A disturbance's onset drops the running job and the kinematic prediction from the state
  // k steps ahead (reached by the current block's commands) gives the next block; its end likewise.
  if (event != RiskEvent::None) replanAfter(k, live, risk, event);

  if (pending_ && pending_->record.start_step == k) {
    const bool reaction = pending_->record.reaction;
    current_ = std::move(*pending_);
    pending_.reset();
    block_join_ = true;
    current_.record.join_gap = (current_.q.col(0) - command_).cwiseAbs().maxCoeff();
    executed_.push_back(current_.record);
    if (clock_ == Clock::Wall && reaction) interruptions_.back().latency_ms = millisecondsSince(detected_at_);
  } else if (!pending_ && k == current_.record.start_step + current_.length && clock_ == Clock::Wall && !finished(next_job_)) {
    // The worker is past its deadline (it was interrupted deadline_margin_steps ago and has not
    // returned): on the wall clock the loop never waits. The current block's horizon goes on for
    // the lead steps, then the MP prediction streams from there (as after a disturbance).
    replanAfter(k, live, risk, RiskEvent::None);
    pending_->record.late = true;
  } else if (!pending_ && k == current_.record.start_step + current_.length) {
    current_ = takeResult(next_job_);
    next_job_.reset();
    block_join_ = true;
    current_.record.join_gap = (current_.q.col(0) - command_).cwiseAbs().maxCoeff();
    executed_.push_back(current_.record);
    predict::SimulationState from = live;
    config_.simulator->setJointPositions(from, current_.q.col(0), loop_workspace_);
    launchSuccessor(current_, std::move(from), risk);
  }
  // (>=: a job launched fewer than the margin's steps before its block starts is interrupted at once)
  if (clock_ == Clock::Wall && next_job_ && k >= next_job_->start_step - config_.receding_horizon.deadline_margin_steps)
    next_job_->interrupt = true;

  const int j = k + 1 - current_.record.start_step;
  command_ = column(current_, j);
  command_risk_ = current_.risk(j - 1);
  prior_command_ = current_.prior.cols() > j ? current_.prior.col(j) : command_;
  return command_;
}

void RecedingHorizonScheduler::launchSuccessor(const Block& block, predict::SimulationState from, double risk) {
  auto job = std::make_shared<Job>();
  job->start_step = block.record.start_step + block.length;
  job->from = std::move(from);
  job->risk = risk;
  if (block.streamed) {
    job->predict_steps = block.length;
    job->predecessor_held_risk = block.held_risk;
  } else {
    job->rollout = block.q.middleCols(1, block.length);
    job->rollout_risk = block.risk.head(block.length);
  }
  if (block.record.source == BlockSource::Optimized) job->previous = block.states;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(job);
  }
  job_queued_.notify_one();
  next_job_ = std::move(job);
}

bool RecedingHorizonScheduler::finished(const std::shared_ptr<Job>& job) {
  std::lock_guard<std::mutex> lock(mutex_);
  return job->done;
}

RecedingHorizonScheduler::Block RecedingHorizonScheduler::takeResult(const std::shared_ptr<Job>& job) {
  const auto started = std::chrono::steady_clock::now();
  std::unique_lock<std::mutex> lock(mutex_);
  job_done_.wait(lock, [&] { return job->done; });
  last_wait_ms_ = millisecondsSince(started);
  if (job->error) std::rethrow_exception(job->error);
  return std::move(job->result);
}

void RecedingHorizonScheduler::workerLoop() {
  for (;;) {
    std::shared_ptr<Job> job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      job_queued_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      job = queue_.front();
      queue_.pop_front();
    }
    try {
      runJob(*job);
    } catch (...) {
      job->error = std::current_exception();
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      job->done = true;
    }
    job_done_.notify_all();
  }
}

void RecedingHorizonScheduler::runJob(Job& job) {
  const predict::KinematicSimulator& simulator = *config_.simulator;
  WorkerState& w = *worker_state_;
  predict::SimulationState state = job.from;
  for (Eigen::Index j = 0; j < job.rollout.cols(); ++j) simulator.stepTo(state, job.rollout_risk(j), job.rollout.col(j), w.workspace);
  for (int j = 0; j < job.predict_steps; ++j)  // as the streamed predecessor computed its columns
    simulator.predictStep(state, job.predecessor_held_risk, w.workspace);
  const BlockPlan& plan = w.planner.plan(state, job.risk, job.previous.size() ? &job.previous : nullptr, &job.interrupt);

  Block& block = job.result;
  block.held_risk = job.risk;
  block.risk = plan.prior.risk;
  block.length = config_.block_steps;
  ExecutedBlock& r = block.record;
  r.start_step = job.start_step;
  r.sweeps = plan.result.sweeps;
  r.accepted = plan.result.accepted;
  r.converged = plan.result.converged;
  r.warm_started = plan.warm_started;
  r.deadline_interrupted = plan.result.interrupted;
  r.prediction_ms = plan.prediction_ms;
  r.optimization_ms = plan.optimization_ms;
  r.prior_objective = plan.prior_objective;
  r.initial_objective = plan.result.initial_objective;
  r.objective = plan.result.objective;
  r.intervention_rad = plan.intervention_rad;
  r.prior_touches_cost = plan.prior_touches_cost;
  r.optimizer_error = plan.optimizer_error;
  // Without one accepted sweep (or with a non-finite result) the block is the kinematic prediction.
  r.source = plan.optimized ? BlockSource::Optimized : BlockSource::Predicted;
  if (r.source == BlockSource::Optimized) {
    block.states = plan.result.states;
    block.q = plan.result.states.topRows(plan.prior.q.rows());
    block.prior = plan.prior.q;
  } else {
    block.q = plan.prior.q;
  }
}

}  // namespace rhomp::horizon
