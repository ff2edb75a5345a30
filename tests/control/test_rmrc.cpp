#include <gtest/gtest.h>

#include "control/rmrc.hpp"
#include "scenario/scenario.hpp"
#include "test_support.hpp"

using namespace rhomp;

TEST(Rmrc, ReachingConvergesMonotonically) {
  // One position task at full activation: the distance to the goal falls at every step.
  scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/reach-iiwa.yaml"));
  predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
  predict::SimulationState state = s.simulator->initialState(s.initial_q, ws);
  const motion::MotionModel& model = *s.motion;
  const int mp = model.findMp("reach_a");
  double previous = 1e9;
  for (int k = 0; k < 160; ++k) {
    s.simulator->evaluate(state, 0.0, ws);
    for (double& a : ws.motion.mp_activation) a = 0.0;
    ws.motion.mp_activation[mp] = 1.0;
    state.motion.segment(model.mpStateOffset(mp), 3).setZero();  // command: the goal itself
    s.rmrc->calcStep(model, ws.motion, state.motion, ws.kinematics, ws.collision, s.dt, ws.rmrc);
    s.rmrc->applyStep(state.q, ws.rmrc, ws.next_q);
    state.q = ws.next_q;
    s.simulator->evaluate(state, 0.0, ws);
    const double distance = ws.motion.offset[mp].norm();
    EXPECT_LT(distance, previous + 1e-12) << "step " << k;
    previous = distance;
  }
  EXPECT_LT(previous, 1e-3);
}

TEST(Rmrc, NullSpaceTermLeavesTheTaskUnchangedToFirstOrder) {
  // With the task rows active, the joint-limit/collision gradient moves the joints, but J dq of
  // that part is of order lambda: it changes the task by a tiny fraction of the joint motion.
  scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/reach-iiwa.yaml"));
  predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
  predict::SimulationState state = s.simulator->initialState(s.initial_q, ws);
  const motion::MotionModel& model = *s.motion;
  const int mp = model.findMp("reach_a");
  state.q[0] = s.robot->upperLimits()[0] - 0.05;  // near a limit: a real joint-limit gradient
  s.simulator->evaluate(state, 0.0, ws);
  for (double& a : ws.motion.mp_activation) a = 0.0;
  ws.motion.mp_activation[mp] = 1.0;
  state.motion.segment(model.mpStateOffset(mp), 3) = ws.motion.offset[mp];  // no task motion asked
  s.rmrc->calcStep(model, ws.motion, state.motion, ws.kinematics, ws.collision, s.dt, ws.rmrc);
  const Eigen::VectorXd step = ws.rmrc.step;
  ASSERT_GT(step.norm(), 1e-4) << "the null-space term should move the joints";
  EXPECT_LT((ws.motion.jacobian[mp] * step).norm(), 1e-2 * step.norm());
}

TEST(Rmrc, RespectsVelocityLimits) {
  scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/reach-iiwa.yaml"));
  predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
  predict::SimulationState state = s.simulator->initialState(s.initial_q, ws);
  const motion::MotionModel& model = *s.motion;
  const int mp = model.findMp("reach_b");
  s.simulator->evaluate(state, 0.0, ws);
  for (double& a : ws.motion.mp_activation) a = 0.0;
  ws.motion.mp_activation[mp] = 1.0;
  state.motion.segment(model.mpStateOffset(mp), 3).setZero();  // the whole way in one step
  s.rmrc->calcStep(model, ws.motion, state.motion, ws.kinematics, ws.collision, s.dt, ws.rmrc);
  EXPECT_LT(ws.rmrc.velocity_scale, 1.0);
  for (int j = 0; j < s.robot->dof(); ++j)
    EXPECT_LE(std::abs(ws.rmrc.step[j]), s.robot->velocityLimits()[j] * s.dt * (1 + 1e-12)) << j;
}
