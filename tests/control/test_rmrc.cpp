#include <Eigen/Cholesky>
#include <gtest/gtest.h>

#include "control/rmrc.hpp"
#include "scenario/scenario.hpp"
#include "test_support.hpp"

using namespace rhomp;

namespace {

/// reach-iiwa with one MP made the only active one, its command `command` (the offset it asks for).
struct SingleTask {
  scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/reach-iiwa.yaml"));
  predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
  predict::SimulationState state = s.simulator->initialState(s.initial_q, ws);
  const motion::MotionModel& model = *s.motion;
  int mp;
  explicit SingleTask(const char* name) : mp(model.findMp(name)) {}

  /// The RMRC step at the current q with the MP commanding `command`.
  void calcStep(const Eigen::Vector3d& command) {
    s.simulator->evaluate(state, 0.0, ws);
    for (double& a : ws.motion.mp_activation) a = 0.0;
    ws.motion.mp_activation[mp] = 1.0;
    state.motion.segment(model.mpStateOffset(mp), 3) = command;
    s.rmrc->calcStep(model, ws.motion, state.motion, ws.kinematics, ws.collision, s.dt, ws.rmrc);
  }
};

}  // namespace

TEST(Rmrc, ReachingConvergesMonotonically) {
  // One position task at full activation: the distance to the goal falls at every step.
  SingleTask f("reach_a");
  double previous = 1e9;
  for (int k = 0; k < 160; ++k) {
    f.calcStep(Eigen::Vector3d::Zero());  // command: the goal itself
    f.s.rmrc->applyStep(f.state.q, f.ws.rmrc, f.ws.next_q);
    f.state.q = f.ws.next_q;
    f.s.simulator->evaluate(f.state, 0.0, f.ws);
    const double distance = f.ws.motion.offset[f.mp].norm();
    EXPECT_LT(distance, previous + 1e-12) << "step " << k;
    previous = distance;
  }
  EXPECT_LT(previous, 1e-3);
}

TEST(Rmrc, NullSpaceTermLeavesTheTaskUnchangedToFirstOrder) {
  // With the task rows active, the joint-limit/collision gradient moves the joints, but J dq of
  // that part is of order lambda: it changes the task by a tiny fraction of the joint motion.
  SingleTask f("reach_a");
  f.state.q[0] = f.s.robot->upperLimits()[0] - 0.05;  // near a limit: a real joint-limit gradient
  f.s.simulator->evaluate(f.state, 0.0, f.ws);
  f.calcStep(f.ws.motion.offset[f.mp]);  // no task motion asked
  const Eigen::VectorXd step = f.ws.rmrc.raw_step;
  ASSERT_GT(step.norm(), 1e-4) << "the null-space term should move the joints";
  EXPECT_LT((f.ws.motion.jacobian[f.mp] * step).norm(), 1e-2 * step.norm());
  // The one-solve form equals eq. 2-3 written out: J# de - alpha (I - J# J) dH/dq^T.
  EXPECT_LT((f.ws.rmrc.step - step).norm(), 1e-3 * step.norm()) << "far below the limits, they hardly act";
  const Eigen::MatrixXd& J = f.ws.motion.jacobian[f.mp];
  const int n = f.s.robot->dof();
  const double lambda = f.s.rmrc->params().lambda, alpha = f.s.rmrc->params().alpha;
  const Eigen::MatrixXd pseudo_inverse =
      (J.transpose() * J + lambda * Eigen::MatrixXd::Identity(n, n)).ldlt().solve(J.transpose());  // W = I here
  const Eigen::VectorXd de = f.state.motion.segment(f.model.mpStateOffset(f.mp), 3) - f.ws.motion.offset[f.mp];
  const Eigen::VectorXd eq2 = pseudo_inverse * de - alpha * (Eigen::MatrixXd::Identity(n, n) - pseudo_inverse * J) * f.ws.rmrc.cost_gradient;
  EXPECT_LT((eq2 - step).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Rmrc, KeepsJointsInsideTheirLimits) {
  // Every joint 1 mrad below its upper limit, the goal far away: joints pushed beyond the limit
  // approach it but never pass.
  SingleTask f("reach_b");
  const int n = f.s.robot->dof();
  f.state.q = f.s.robot->upperLimits().array() - 1e-3;
  int pushed = 0;
  for (int k = 0; k < 20; ++k) {
    f.calcStep(Eigen::Vector3d::Zero());
    for (int j = 0; j < n; ++j) pushed += f.ws.rmrc.raw_step[j] * f.ws.rmrc.velocity_scale > f.ws.rmrc.room[j] ? 1 : 0;
    f.s.rmrc->applyStep(f.state.q, f.ws.rmrc, f.ws.next_q);
    for (int j = 0; j < n; ++j) {
      EXPECT_LE(f.ws.next_q[j], f.s.robot->upperLimits()[j]) << j;
      EXPECT_GE(f.ws.next_q[j], f.s.robot->lowerLimits()[j]) << j;
    }
    f.state.q = f.ws.next_q;
  }
  EXPECT_GT(pushed, 0) << "no joint was commanded beyond its limit";
}

TEST(Rmrc, RespectsVelocityLimits) {
  SingleTask f("reach_b");
  f.calcStep(Eigen::Vector3d::Zero());  // the whole way in one step
  EXPECT_LT(f.ws.rmrc.velocity_scale, 1.0);
  for (int j = 0; j < f.s.robot->dof(); ++j)
    EXPECT_LE(std::abs(f.ws.rmrc.step[j]), f.s.robot->velocityLimits()[j] * f.s.dt * (1 + 1e-12)) << j;
}
