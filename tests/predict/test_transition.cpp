/// The transition f(q_t, a_t) of eq. 11 is exactly the step of the MP layer.

#include <gtest/gtest.h>

#include "predict/transition.hpp"
#include "scenario/scenario.hpp"
#include "test_support.hpp"

using namespace rhomp;

TEST(Transition, ReproducesThePredictionStepByStep) {
  const scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/candy-undisturbed.yaml"));
  predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
  predict::SimulationState state = s.simulator->initialState(s.initial_q, ws);
  for (int k = 0; k < 160; ++k) s.simulator->step(state, 0.0, ws);  // through the grasp, with a carried cup later
  const predict::Prediction prior = s.simulator->predict(state, 80, 0.0, ws);
  predict::Transition f(*s.simulator);
  Eigen::VectorXd next(s.robot->dof());
  double worst = 0.0;
  for (int t = 0; t + 1 < 80; ++t) {
    f.calc(prior.states[t], prior.commands[t], prior.q.col(t), prior.activation.col(t), next);
    worst = std::max(worst, (next - prior.q.col(t + 1)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-12);
  EXPECT_TRUE(prior.final_state.world.grasped[s.collision->objectIndex("cup")]) << "the horizon should include the grasp";
}

TEST(Transition, ActivationsAreClippedAndMatter) {
  const scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/candy-undisturbed.yaml"));
  predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
  predict::SimulationState state = s.simulator->initialState(s.initial_q, ws);
  for (int k = 0; k < 20; ++k) s.simulator->step(state, 0.0, ws);
  const predict::Prediction prior = s.simulator->predict(state, 2, 0.0, ws);
  predict::Transition f(*s.simulator);
  Eigen::VectorXd a = prior.activation.col(0), at_one(s.robot->dof()), above(s.robot->dof()), off(s.robot->dof());
  const int pregrasp = s.motion->findMp("r_pregrasp");
  a[pregrasp] = 1.0;
  f.calc(prior.states[0], prior.commands[0], prior.q.col(0), a, at_one);
  a[pregrasp] = 1.7;  // clipped to 1
  f.calc(prior.states[0], prior.commands[0], prior.q.col(0), a, above);
  EXPECT_EQ(at_one, above);
  a[pregrasp] = 0.0;
  f.calc(prior.states[0], prior.commands[0], prior.q.col(0), a, off);
  EXPECT_GT((at_one - off).norm(), 1e-6);
}
