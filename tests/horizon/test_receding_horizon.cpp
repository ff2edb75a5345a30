/// The receding-horizon scheduler driven directly, with disturbances injected at chosen control
/// steps: before a block join, at one, and inside a reacting block, and released; the block
/// planner's warm start and what counts as an optimized block.

#include <limits>

#include <gtest/gtest.h>

#include "common/input_error.hpp"
#include "horizon/block_planner.hpp"
#include "horizon/receding_horizon.hpp"
#include "scenario/scenario.hpp"
#include "test_support.hpp"

using namespace rhomp;

namespace {

struct Drive {
  std::vector<Eigen::VectorXd> commands;  ///< q_0, q_1, ...
  std::vector<horizon::BlockSource> sources;
  std::vector<double> block_risks;  ///< per step: the risk the executing block was predicted with
};

/// Runs `steps` control steps of the MP layer executing the scheduler's commands: disturbances
/// start at the `onsets` (risk 1 from then on) and end at the `releases` (risk 0 from then on).
Drive drive(const scenario::Scenario& s, horizon::RecedingHorizonScheduler& scheduler, int steps, const std::vector<int>& onsets,
            const std::vector<int>& releases = {}) {
  predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
  predict::SimulationState state = s.simulator->initialState(s.initial_q, ws);
  scheduler.start(state, 0.0);
  Drive d;
  d.commands.push_back(state.q);
  double risk = 0.0;
  auto contains = [](const std::vector<int>& steps, int k) { return std::find(steps.begin(), steps.end(), k) != steps.end(); };
  for (int k = 0; k < steps; ++k) {
    horizon::RiskEvent event = horizon::RiskEvent::None;
    if (contains(onsets, k)) event = horizon::RiskEvent::Onset, risk = 1.0;
    if (contains(releases, k)) event = horizon::RiskEvent::Release, risk = 0.0;
    const Eigen::VectorXd& command = scheduler.command(k, state, risk, event);
    d.commands.push_back(command);
    d.sources.push_back(scheduler.source());
    d.block_risks.push_back(scheduler.blockRisk());
    s.simulator->stepTo(state, scheduler.blockRisk(), command, ws);
  }
  return d;
}

}  // namespace

TEST(RecedingHorizon, BlocksJoinContinuouslyAndDisturbancesStartReactionsOneStepAhead) {
  const scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/candy.yaml"));
  ASSERT_EQ(s.block_steps, 40);
  horizon::RecedingHorizonScheduler scheduler(scenario::horizonConfig(s), horizon::Clock::Simulated);
  // 39: just before the first join; 80: inside the optimized block that follows the first
  // reaction's T_r = T_s / 4 = 10 predicted steps; 100: inside the block after the second.
  ASSERT_EQ(s.receding_horizon.resume_steps, 0);
  const Drive d = drive(s, scheduler, 200, {39, 80, 100});

  const std::vector<std::pair<int, bool>> expected = {{0, false},  {40, true},  {50, false},  {81, true}, {91, false},
                                                      {101, true}, {111, false}, {151, false}, {191, false}};
  const std::vector<horizon::ExecutedBlock>& blocks = scheduler.blocks();
  ASSERT_EQ(blocks.size(), expected.size());
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    EXPECT_EQ(blocks[b].start_step, expected[b].first) << b;
    EXPECT_EQ(blocks[b].reaction, expected[b].second) << b;
    EXPECT_EQ(blocks[b].source, expected[b].second ? horizon::BlockSource::Predicted : horizon::BlockSource::Optimized) << b;
    // The block starts where the commands were: the EKS's x_0 is held by its start clamp.
    EXPECT_LT(blocks[b].join_gap, 1e-4) << b;
  }
  ASSERT_EQ(scheduler.interruptions().size(), 3u);
  for (const horizon::Interruption& i : scheduler.interruptions()) {
    EXPECT_EQ(i.lead_steps, 1);  // the modeled 1 ms of computation fits into one control step
    EXPECT_DOUBLE_EQ(i.latency_ms, 25.0);
  }
  EXPECT_EQ(scheduler.droppedJobs(), 3);

  // The commanded path is continuous, at joins too: no joint moves faster than its velocity
  // limit (which the MP layer's RMRC respects; the EKS may leave f by a few mrad per step).
  const Eigen::VectorXd& v = s.robot->velocityLimits();
  for (std::size_t k = 1; k < d.commands.size(); ++k)
    for (int j = 0; j < s.robot->dof(); ++j)
      if (v[j] > 0) {
        EXPECT_LE(std::abs(d.commands[k][j] - d.commands[k - 1][j]), v[j] * s.dt + 0.005) << "step " << k << " joint " << j;
      }
  // ... and continuous in velocity at the joins: a block's first steps blend from the velocity of
  // the block before (exactly for predicted blocks; the EKS may depart from the blend by a
  // fraction of its transition's sigma per step).
  for (const horizon::ExecutedBlock& b : blocks) {
    const int k = b.start_step;
    if (k == 0) continue;
    const double change = ((d.commands[k + 1] - d.commands[k]) - (d.commands[k] - d.commands[k - 1])).cwiseAbs().maxCoeff() / s.dt;
    if (b.source == horizon::BlockSource::Predicted)
      EXPECT_LT(change, 1e-9) << "join at " << k;
    else
      EXPECT_LT(change, 0.25) << "join at " << k;
  }
  // Reacting steps are the kinematic prediction: steps 40..49 came from the first reaction,
  // then the worker's optimized block.
  for (int k = 40; k < 50; ++k) EXPECT_EQ(d.sources[k], horizon::BlockSource::Predicted) << k;
  for (int k = 50; k < 81; ++k) EXPECT_EQ(d.sources[k], horizon::BlockSource::Optimized) << k;
  for (int k = 111; k < 200; ++k) EXPECT_EQ(d.sources[k], horizon::BlockSource::Optimized) << k;
}

TEST(RecedingHorizon, AReactionEndsOneStepAfterTheRiskFalls) {
  const scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/candy.yaml"));
  ASSERT_EQ(s.block_steps, 40);
  ASSERT_EQ(s.receding_horizon.resume_steps, 0);  // the default: T_r = T_s / 4 = 10
  horizon::RecedingHorizonScheduler scheduler(scenario::horizonConfig(s), horizon::Clock::Simulated);
  // The disturbance starts at 10 (reaction 11 .. 20, then a block planned with the risk held)
  // and is released at 60, inside that block: the reaction ends at 61 with a fresh prediction
  // under the new risk, and the worker's block follows it 10 steps later.
  const Drive d = drive(s, scheduler, 120, {10}, {60});
  const std::vector<std::pair<int, horizon::BlockSource>> expected = {{0, horizon::BlockSource::Optimized},
                                                                      {11, horizon::BlockSource::Predicted},
                                                                      {21, horizon::BlockSource::Optimized},
                                                                      {61, horizon::BlockSource::Predicted},
                                                                      {71, horizon::BlockSource::Optimized},
                                                                      {111, horizon::BlockSource::Optimized}};
  const std::vector<horizon::ExecutedBlock>& blocks = scheduler.blocks();
  ASSERT_EQ(blocks.size(), expected.size());
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    EXPECT_EQ(blocks[b].start_step, expected[b].first) << b;
    EXPECT_EQ(blocks[b].source, expected[b].second) << b;
    EXPECT_EQ(blocks[b].reaction, b == 1) << b;
    EXPECT_EQ(blocks[b].resumed, b == 3) << b;
    EXPECT_LT(blocks[b].join_gap, 1e-4) << b;
  }
  EXPECT_EQ(scheduler.interruptions().size(), 1u);  // a release is not an interruption by the human
  EXPECT_EQ(scheduler.droppedJobs(), 2);
  // The risk 1 held until the resumed block starts at 61, the released risk from then on: its
  // prediction's own (eq. 12 from the predicted world, the hand far from the cup: about 0).
  for (int k = 11; k < 61; ++k) EXPECT_DOUBLE_EQ(d.block_risks[k], 1.0) << k;
  for (int k = 61; k < 120; ++k) EXPECT_LT(d.block_risks[k], 1e-3) << k;
}

TEST(RecedingHorizon, ASlowerPredictionStartsTheReactionMoreStepsAhead) {
  // The paper: the prediction took about 20 ms, so it started 2 steps (50 ms) ahead. A modeled
  // 30 ms of computation does not fit into one 25 ms step: k = 2.
  scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/candy.yaml"));
  s.receding_horizon.modeled_reaction_ms = 30.0;
  horizon::RecedingHorizonScheduler scheduler(scenario::horizonConfig(s), horizon::Clock::Simulated);
  drive(s, scheduler, 60, {10});
  ASSERT_EQ(scheduler.interruptions().size(), 1u);
  EXPECT_EQ(scheduler.interruptions()[0].lead_steps, 2);
  EXPECT_DOUBLE_EQ(scheduler.interruptions()[0].latency_ms, 50.0);
  ASSERT_GE(scheduler.blocks().size(), 2u);
  EXPECT_EQ(scheduler.blocks()[1].start_step, 12);
  EXPECT_TRUE(scheduler.blocks()[1].reaction);
}

TEST(RecedingHorizon, NeedsRoomForTheLeadSteps) {
  scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/candy.yaml"));
  s.horizon_steps = s.block_steps + 1;
  EXPECT_THROW(horizon::RecedingHorizonScheduler(scenario::horizonConfig(s), horizon::Clock::Simulated), InputError);
}

TEST(BlockPlanner, WarmStartShiftsTheActivationsAndSimulatesTheJointsUnderTheNewPrior) {
  scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/candy.yaml"));
  s.horizon_steps = 20;
  s.block_steps = 8;
  predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
  predict::SimulationState state = s.simulator->initialState(s.initial_q, ws);
  for (int k = 0; k < 60; ++k) s.simulator->step(state, 0.0, ws);  // reaching: MPs are blending
  horizon::BlockPlanner planner(scenario::horizonConfig(s), 1);
  const Eigen::MatrixXd previous = planner.plan(state, 0.0).result.states;
  for (int k = 1; k <= s.block_steps; ++k) s.simulator->stepTo(state, 0.0, previous.col(k).head(s.robot->dof()), ws);

  const predict::Prediction prior = s.simulator->predict(state, s.horizon_steps, 0.0, ws);
  const std::unique_ptr<optimize::HorizonProblem> problem = scenario::makeHorizonProblem(s, prior);
  const std::unique_ptr<problem::ChainData> data = problem->createData();
  const Eigen::MatrixXd warm = horizon::BlockPlanner::warmStart(*problem, *data, previous, s.block_steps);
  const Eigen::MatrixXd prior_states = problem->priorStates();
  const int dof = problem->dof(), mps = problem->carriedDimension(), overlap = s.horizon_steps - s.block_steps;

  EXPECT_EQ(warm.col(0), prior_states.col(0));  // the state the block starts in
  EXPECT_EQ(warm.bottomRows(mps).middleCols(1, overlap - 1), previous.bottomRows(mps).middleCols(s.block_steps + 1, overlap - 1));
  EXPECT_EQ(warm.bottomRows(mps).rightCols(s.block_steps), prior_states.bottomRows(mps).rightCols(s.block_steps));
  EXPECT_GT((warm.bottomRows(mps) - prior_states.bottomRows(mps)).cwiseAbs().maxCoeff(), 1e-6);  // the old plan is carried
  for (int t = 0; t + 1 < s.horizon_steps; ++t) {  // no transition error: q follows the new prior's MP commands
    problem->calcTransition(*data, t, warm.col(t));
    EXPECT_LT((warm.col(t + 1).head(dof) - data->next.head(dof)).cwiseAbs().maxCoeff(), 1e-15) << "t = " << t;
  }
}

TEST(BlockPlanner, ABlockCountsAsOptimizedOnlyWithAnAcceptedSweep) {
  eks::EksResult result;
  result.states = Eigen::MatrixXd::Zero(3, 4);
  result.sweeps = 2;  // solved but both rejected: the states are the start, nothing was optimized
  result.accepted = 0;
  EXPECT_FALSE(horizon::BlockPlan::optimizedBy(result));
  result.accepted = 1;
  EXPECT_TRUE(horizon::BlockPlan::optimizedBy(result));
  result.states(1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(horizon::BlockPlan::optimizedBy(result));

  horizon::BlockPlan plan;  // a block that is not optimized executes its prediction
  plan.prior.q = Eigen::MatrixXd::Constant(2, 4, 0.5);
  plan.result.states = Eigen::MatrixXd::Constant(3, 4, 2.0);
  EXPECT_EQ(plan.q(1)[0], 0.5);
  plan.optimized = true;
  EXPECT_EQ(plan.q(1)[0], 2.0);
  EXPECT_EQ(plan.q(1).size(), 2);
}
