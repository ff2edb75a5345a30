/// The step-wise controller with an external clock: what it does with each kind of input
/// (a good measurement, a jumping one, a non-finite one; a hand sample, a dropout, NaN), and that
/// a loop of its steps is what `rhomp run` executes.

#include <cmath>
#include <limits>
#include <optional>
#include <sstream>

#include <gtest/gtest.h>

#include "common/input_error.hpp"
#include "horizon/receding_horizon.hpp"
#include "risk/risk.hpp"
#include "run/closed_loop_run.hpp"
#include "scenario/hand_sensor.hpp"
#include "test_support.hpp"

using namespace rhomp;

namespace {

scenario::Scenario candy() { return scenario::loadScenario(test::sourcePath("models/scenarios/candy.yaml")); }

}  // namespace

TEST(Controller, CommandsAreTheMpLayersStepsFromTheMeasuredJoints) {
  const scenario::Scenario s = candy();
  run::Controller controller(s, {run::RunMode::Reactive});
  predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
  predict::SimulationState reference = s.simulator->initialState(s.initial_q, ws);
  Eigen::VectorXd q = s.initial_q;
  for (int k = 0; k < 40; ++k) {
    const run::Command& command = controller.step(k * s.dt, q, std::nullopt);
    s.simulator->step(reference, 0.0, ws);  // no hand seen: risk 0
    ASSERT_EQ(command.q, reference.q) << k;
    EXPECT_TRUE(command.qd.isApprox((command.q - q) / s.dt)) << k;
    q = command.q;
  }
  EXPECT_EQ(controller.steps(), 40);
  EXPECT_DOUBLE_EQ(controller.risk(), 0.0);
  EXPECT_FALSE(controller.tracker().initialized());
}

TEST(Controller, AJumpingMeasurementIsTakenAndANonFiniteOneIsNot) {
  const scenario::Scenario s = candy();
  run::Controller controller(s, {run::RunMode::Reactive});
  Eigen::VectorXd q = controller.step(0.0, s.initial_q, std::nullopt).q;
  // A jump of 0.1 rad in every joint: the MP layer goes on from there.
  const Eigen::VectorXd jumped = q.array() + 0.1;
  controller.step(s.dt, jumped, std::nullopt);
  EXPECT_EQ(controller.rejectedMeasurements(), 0);
  run::Controller twin(s, {run::RunMode::Reactive});
  twin.step(0.0, s.initial_q, std::nullopt);
  twin.measure(jumped);
  EXPECT_EQ(twin.state().q, jumped);
  // NaN in one joint: not used; the MP layer goes on from its last command.
  Eigen::VectorXd broken = controller.state().q;
  const Eigen::VectorXd last = broken;
  broken[3] = std::numeric_limits<double>::quiet_NaN();
  const run::Command& command = controller.step(2 * s.dt, broken, std::nullopt);
  EXPECT_EQ(controller.rejectedMeasurements(), 1);
  EXPECT_TRUE(command.q.allFinite());
  EXPECT_LT((command.q - last).cwiseAbs().maxCoeff(), 0.1);  // one step's motion from the last command
  EXPECT_EQ(controller.step(3 * s.dt, Eigen::VectorXd::Zero(2), std::nullopt).q.size(), s.robot->dof());  // wrong size
  EXPECT_EQ(controller.rejectedMeasurements(), 2);
}

TEST(Controller, AMissingOrNanHandIsADropoutAndASampleMovesTheHand) {
  const scenario::Scenario s = candy();
  ASSERT_GE(s.hand_object, 0);
  run::Controller controller(s, {run::RunMode::Reactive});
  const int cup = s.simulator->graspables().front().object;
  const Eigen::Vector3d near_cup = controller.state().world.object_pose[cup].translation() + Eigen::Vector3d(0, 0, 0.05);  // risk 0.99
  Eigen::VectorXd q = s.initial_q;
  for (int k = 0; k < 10; ++k) q = controller.step(k * s.dt, q, near_cup).q;
  EXPECT_TRUE(controller.tracker().initialized());
  EXPECT_GT(controller.risk(), 0.9);
  EXPECT_TRUE(controller.state().world.object_pose[s.hand_object].translation().isApprox(near_cup));
  EXPECT_EQ(controller.lastEvent(), run::DisturbanceEvent::None);
  EXPECT_TRUE(controller.disturbed());  // since the first step over the onset risk
  for (int k = 10; k < 40 && controller.activeReaction() == "none"; ++k) q = controller.step(k * s.dt, q, near_cup).q;
  EXPECT_EQ(controller.activeReaction(), "cover_right");  // the cup on the right, not grasped
  // Dropouts: the filter predicts (the hand still at the cup), the hand object stays.
  for (int k = 40; k < 44; ++k) {
    q = controller.step(k * s.dt, q, k % 2 ? std::optional<Eigen::Vector3d>() : Eigen::Vector3d::Constant(NAN)).q;
    EXPECT_GT(controller.risk(), 0.9) << k;
    EXPECT_TRUE(controller.state().world.object_pose[s.hand_object].translation().isApprox(near_cup)) << k;
  }
  // The caller may place the hand (the truth) while the tracker gets another sample.
  const Eigen::Vector3d far(1.4, -0.8, 1.0);
  controller.setObjectPosition(s.hand_object, far);
  controller.step(44 * s.dt, q, near_cup);
  EXPECT_TRUE(controller.state().world.object_pose[s.hand_object].translation().isApprox(far));
  EXPECT_THROW(controller.setObjectPosition(99, far), InputError);
}

TEST(Controller, ALoopOfStepsIsWhatRunExecutes) {
  // rho on the simulated clock: the closed loop of `rhomp run` is this controller with a plant.
  // The first 10 s: the first reaction (the hand at the cup from 2 to 4 s) and the task after it.
  scenario::Scenario s = candy();
  s.duration = 10.0;
  const test::TempFile dir("keep", "");
  const run::RunSummary summary = run::runClosedLoop(s, {run::RunMode::Rho, plant::PlantKind::Kinematic, false}, dir.dir());
  run::Controller controller(s, {run::RunMode::Rho});
  scenario::HandSensor hand(s);
  Eigen::VectorXd q = s.initial_q;
  const int steps = static_cast<int>(std::lround(s.duration / s.dt));
  int optimized = 0;
  for (int k = 0; k < steps; ++k) {
    const scenario::HandSample sample = hand.observe(k * s.dt);
    if (sample.world_position) controller.setObjectPosition(s.hand_object, *sample.world_position);
    q = controller.step(k * s.dt, q, sample.tracked).q;  // a kinematic plant: q executes exactly
    optimized += controller.optimized();
  }
  EXPECT_NEAR(static_cast<double>(optimized) / steps, summary.optimized_fraction, 1e-12);
  ASSERT_NE(controller.scheduler(), nullptr);
  EXPECT_GT(summary.interruptions, 0) << "the first reaction interrupts a block";
  EXPECT_EQ(static_cast<int>(controller.scheduler()->interruptions().size()), summary.interruptions);
  EXPECT_EQ(controller.scheduler()->blocks().size(), summary.blocks.size());
  // The last block: optimized, with its prior; the command is its column for the step reached.
  EXPECT_TRUE(controller.optimized());
  ASSERT_EQ(controller.blockTrajectory().cols(), s.horizon_steps);
  ASSERT_EQ(controller.blockPrior().cols(), s.horizon_steps);
  const int j = steps - controller.scheduler()->blocks().back().start_step;
  EXPECT_EQ(controller.blockTrajectory().col(j), q);
  EXPECT_EQ(*controller.priorCommand(), controller.blockPrior().col(j));
  EXPECT_EQ(controller.activeReaction(), "none");  // the reaction is over at the end
  // The last row of run.csv holds the run's last q (6 significant digits).
  std::istringstream rows(test::readFile(dir.dir() + "/run.csv"));
  std::string header, row, last;
  std::getline(rows, header);
  while (std::getline(rows, row))
    if (!row.empty()) last = row;
  std::istringstream fields(last);
  std::string field;
  std::getline(fields, field, ',');  // t
  for (int i = 0; i < s.robot->dof(); ++i) {
    ASSERT_TRUE(std::getline(fields, field, ','));
    EXPECT_NEAR(std::stod(field), q[i], 1e-5 * std::max(1.0, std::abs(q[i]))) << s.robot->jointNames()[i];
  }
}

TEST(Controller, PredictionsMoveTheTrackedHandAsTheFilterPredicts) {
  const scenario::Scenario s = candy();
  run::Controller controller(s, {run::RunMode::Reactive});
  const Eigen::Vector3d start(1.4, -0.8, 1.0), velocity(-0.4, 0.3, 0.0);  // [m], [m/s]
  Eigen::VectorXd q = s.initial_q;
  for (int k = 0; k < 40; ++k) q = controller.step(k * s.dt, q, Eigen::Vector3d(start + k * s.dt * velocity)).q;
  const motion::WorldState& world = controller.state().world;
  // The live world keeps the hand where it was seen; it carries the filter's velocity estimate.
  EXPECT_TRUE(world.object_pose[s.hand_object].translation().isApprox(start + 39 * s.dt * velocity, 1e-12));
  const Eigen::Vector3d estimate = controller.tracker().velocity();
  EXPECT_LT((estimate - velocity).norm(), 0.05);
  EXPECT_EQ(world.object_velocity[s.hand_object], estimate);
  EXPECT_DOUBLE_EQ(world.object_motion_time[s.hand_object], s.risk_horizon_steps * s.dt);

  // A prediction from there moves it with that velocity over T_rho and holds it after; with the
  // velocity removed (a held snapshot) it stays where it was seen.
  predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
  const predict::Prediction moving = s.simulator->predict(controller.state(), 40, 0.0, ws);
  predict::SimulationState held_state = controller.state();
  held_state.world.object_motion_time.assign(held_state.world.object_motion_time.size(), 0.0);
  const predict::Prediction held = s.simulator->predict(held_state, 40, 0.0, ws);
  const Eigen::Vector3d seen = world.object_pose[s.hand_object].translation();
  for (int t = 0; t < 40; ++t) {
    const double moved = std::min(t, s.risk_horizon_steps) * s.dt;
    EXPECT_TRUE(moving.object_position[s.hand_object].col(t).isApprox(seen + moved * estimate, 1e-12)) << t;
    EXPECT_TRUE(held.object_position[s.hand_object].col(t).isApprox(seen, 1e-12)) << t;
  }
}

TEST(Controller, APredictionsRiskFollowsItsPredictedHand) {
  // A hand approaching the cup: the prediction's risk at step t is eq. 12 between the hand it
  // predicts from t (moving with the filter's velocity for the motion time left) and the cup,
  // so it rises while the hand comes closer and stays once the hand is held; never below the
  // risk the caller holds.
  const scenario::Scenario s = candy();
  ASSERT_TRUE(s.simulator->predictsRisk());
  const int cup = s.simulator->graspables().front().object;
  predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
  predict::SimulationState state = s.simulator->initialState(s.initial_q, ws);
  motion::WorldState& world = state.world;
  const Eigen::Vector3d cup_at = world.object_pose[cup].translation(), velocity(-0.5, 0.0, 0.0);
  world.object_pose[s.hand_object].translation() = cup_at + Eigen::Vector3d(0.8, 0.0, 0.0);
  world.object_velocity.assign(world.object_pose.size(), Eigen::Vector3d::Zero());
  world.object_motion_time.assign(world.object_pose.size(), 0.0);
  world.object_velocity[s.hand_object] = velocity;
  world.object_motion_time[s.hand_object] = 1.0;  // [s]: 0.5 m nearer, 0.3 m from the cup
  const predict::Prediction p = s.simulator->predict(state, 60, 0.0, ws);
  for (int t = 0; t < 60; ++t) {
    // The cup stands on the table (its last step 0 in the prediction): the nearest predicted
    // hand over T_rho counts.
    double closest = 1e300;
    const Eigen::Vector3d hand = p.object_position[s.hand_object].col(t);
    const double left = std::max(0.0, 1.0 - t * s.dt);
    for (int k = 1; k <= s.risk_horizon_steps; ++k)
      closest = std::min(closest, (p.object_position[cup].col(t) - (hand + std::min(k * s.dt, left) * velocity)).norm());
    EXPECT_NEAR(p.risk(t), risk::riskAtDistance(closest, s.risk), 1e-12) << t;
    if (t > 0) {
      EXPECT_GE(p.risk(t), p.risk(t - 1) - 1e-12) << t;
    }
  }
  EXPECT_LT(p.risk(0), 0.05);   // 0.8 m away, 0.3 m nearer within T_rho
  EXPECT_GT(p.risk(59), 0.45);  // held 0.3 m from the cup: about 0.5
  // A held risk is the floor (a disturbance's held_risk).
  const predict::Prediction floored = s.simulator->predict(state, 60, 0.7, ws);
  for (int t = 0; t < 60; ++t) EXPECT_DOUBLE_EQ(floored.risk(t), std::max(0.7, p.risk(t))) << t;
}

TEST(Controller, TheRiskPredictsAMovingObjectWithItsLastStep) {
  // A protected object that moved towards the hand over the last step is predicted to go on:
  // more risk than the same object held where it is (eq. 12 over T_rho).
  const scenario::Scenario s = candy();
  const int cup = s.simulator->graspables().front().object;
  predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
  motion::WorldState world = s.simulator->initialState(s.initial_q, ws).world;
  const Eigen::Vector3d cup_at = world.object_pose[cup].translation(), hand = cup_at + Eigen::Vector3d(0.45, 0, 0);
  risk::HandRisk held(scenario::handRiskParams(s)), moving(scenario::handRiskParams(s));
  held.update(hand, world.object_pose);
  held.update(hand, world.object_pose);
  const double held_risk = held.update(hand, world.object_pose);
  world.object_pose[cup].translation() = cup_at - Eigen::Vector3d(0.01, 0, 0);
  moving.update(hand, world.object_pose);
  world.object_pose[cup].translation() = cup_at;  // 1 cm per step (0.4 m/s) towards the hand
  moving.update(hand, world.object_pose);
  world.object_pose[cup].translation() = cup_at + Eigen::Vector3d(0.01, 0, 0);
  const double moving_risk = moving.update(hand, world.object_pose);
  EXPECT_LT(held_risk, 0.1);  // 0.45 m away
  // 0.44 m now, T_rho = 20 steps of 1 cm more: the nearest predicted distance is 0.24 m.
  EXPECT_NEAR(moving_risk, risk::riskAtDistance(0.24, s.risk), 1e-9);
}
