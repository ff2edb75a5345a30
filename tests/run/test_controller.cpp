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
  const scenario::Scenario s = candy();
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
  EXPECT_EQ(static_cast<int>(controller.scheduler()->interruptions().size()), summary.interruptions);
  EXPECT_EQ(controller.scheduler()->blocks().size(), summary.blocks.size());
  // The last block: optimized, with its prior; the command is its column for the step reached.
  EXPECT_TRUE(controller.optimized());
  ASSERT_EQ(controller.blockTrajectory().cols(), s.horizon_steps);
  ASSERT_EQ(controller.blockPrior().cols(), s.horizon_steps);
  const int j = steps - controller.scheduler()->blocks().back().start_step;
  EXPECT_EQ(controller.blockTrajectory().col(j), q);
  EXPECT_EQ(*controller.priorCommand(), controller.blockPrior().col(j));
  EXPECT_EQ(controller.activeReaction(), "none");  // the third reaction is over at the end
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
