#include "optimize/transition.hpp"

namespace rhomp::optimize {

TransitionData::TransitionData(const predict::KinematicSimulator& simulator)
    : workspace(simulator.createWorkspace()),
      point(simulator.robot().dof() + static_cast<int>(simulator.motion().mps().size())),
      value(simulator.robot().dof()) {}

void Transition::placeCarriedObjects(const robot::KinematicsData& kinematics, const predict::SimulationState& held,
                                     std::vector<Eigen::Isometry3d>& poses) {
  for (std::size_t o = 0; o < poses.size(); ++o)
    if (held.world.carried_by[o] >= 0) poses[o] = kinematics.link_pose[held.world.carried_by[o]] * held.grasp_offset[o];
}

void Transition::calc(TransitionData& data, const predict::SimulationState& held, const Eigen::Ref<const Eigen::VectorXd>& commands,
                      const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& a,
                      Eigen::Ref<Eigen::VectorXd> next) const {
  const robot::RobotModel& robot = simulator_.robot();
  const motion::MotionModel& motion = simulator_.motion();
  predict::SimulatorWorkspace& ws = data.workspace;
  const bool distances_ready = data.kinematics_ready && data.distances_ready;
  if (!data.kinematics_ready) robot.calcKinematics(ws.kinematics, q);
  data.kinematics_ready = data.distances_ready = false;
  data.world = held.world;
  placeCarriedObjects(ws.kinematics, held, data.world.object_pose);
  motion::placeObjects(data.world, ws.collision);
  const motion::TaskContext context{robot, ws.kinematics, data.world.object_pose, data.world.carried_by};
  motion.calcSignals(context, data.world, commands, 0.0, ws.motion);
  for (std::size_t i = 0; i < motion.mps().size(); ++i) ws.motion.mp_activation[i] = a[static_cast<Eigen::Index>(i)];
  simulator_.rmrc().calcStep(motion, ws.motion, commands, ws.kinematics, ws.collision, simulator_.dt(), ws.rmrc, distances_ready);
  simulator_.rmrc().applyStep(q, ws.rmrc, next);
}

void Transition::calcDiff(TransitionData& data, const predict::SimulationState& held, const Eigen::Ref<const Eigen::VectorXd>& commands,
                          const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& a,
                          Eigen::Ref<Eigen::VectorXd> next, Eigen::Ref<Eigen::MatrixXd> jacobian_q,
                          Eigen::Ref<Eigen::MatrixXd> jacobian_a) const {
  calc(data, held, commands, q, a, next);
  predict::SimulatorWorkspace& ws = data.workspace;
  const int dof = static_cast<int>(q.size());
  if (derivative_ == TransitionDerivative::Exact) {
    const motion::TaskContext context{simulator_.robot(), ws.kinematics, data.world.object_pose, data.world.carried_by};
    simulator_.rmrc().calcActivationJacobian(simulator_.motion(), ws.motion, commands, simulator_.dt(), ws.rmrc, jacobian_a);
    simulator_.rmrc().calcConfigurationJacobian(simulator_.motion(), context, ws.motion, commands, ws.kinematics, ws.collision,
                                                simulator_.dt(), ws.rmrc, jacobian_q);
    return;
  }
  // Forward differences, one column of [q; a] at a time (calc overwrites the workspace).
  const Eigen::VectorXd base = next;
  const double h = kFiniteDifferenceStep;
  for (int i = 0; i < data.point.size(); ++i) {
    data.point.head(dof) = q;
    data.point.tail(a.size()) = a;
    data.point[i] += h;
    calc(data, held, commands, data.point.head(dof), data.point.tail(a.size()), data.value);
    (i < dof ? jacobian_q.col(i) : jacobian_a.col(i - dof)) = (data.value - base) / h;
  }
  next = base;
}

}  // namespace rhomp::optimize

namespace rhomp::optimize {

void Transition::addActivationCurvature(TransitionData& data, const Eigen::Ref<const Eigen::VectorXd>& v,
                                        Eigen::Ref<Eigen::MatrixXd> hessian) const {
  if (derivative_ != TransitionDerivative::Exact) return;  // finite differences give no curvature
  predict::SimulatorWorkspace& ws = data.workspace;
  simulator_.rmrc().calcActivationSecondOrder(simulator_.motion(), ws.motion, simulator_.dt(), ws.rmrc, v, hessian);
}

}  // namespace rhomp::optimize
