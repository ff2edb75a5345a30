#include "predict/transition.hpp"

namespace rhomp::predict {

void Transition::placeCarriedObjects(const robot::KinematicsData& kinematics, const SimulationState& held,
                                     std::vector<Eigen::Isometry3d>& poses) {
  for (std::size_t o = 0; o < poses.size(); ++o)
    if (held.world.carried_by[o] >= 0) poses[o] = kinematics.link_pose[held.world.carried_by[o]] * held.grasp_offset[o];
}

void Transition::calc(const SimulationState& held, const Eigen::Ref<const Eigen::VectorXd>& commands,
                      const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& a,
                      Eigen::Ref<Eigen::VectorXd> next) {
  const robot::RobotModel& robot = simulator_.robot();
  const motion::MotionModel& motion = simulator_.motion();
  SimulatorWorkspace& ws = workspace_;
  robot.calcKinematics(ws.kinematics, q);
  world_ = held.world;
  placeCarriedObjects(ws.kinematics, held, world_.object_pose);
  const motion::WorldState& world = world_;
  for (std::size_t o = 0; o < world.object_pose.size(); ++o) {
    ws.collision.object_pose[o] = world.object_pose[o];
    ws.collision.object_carrier[o] = world.carried_by[o];
  }
  const motion::TaskContext context{robot, ws.kinematics, world.object_pose, world.carried_by};
  motion.calcSignals(context, world, commands, 0.0, ws.motion);
  for (std::size_t i = 0; i < motion.mps().size(); ++i) ws.motion.mp_activation[i] = std::clamp(a[static_cast<Eigen::Index>(i)], 0.0, 1.0);
  simulator_.rmrc().calcStep(motion, ws.motion, commands, ws.kinematics, ws.collision, simulator_.dt(), ws.rmrc);
  simulator_.rmrc().applyStep(q, ws.rmrc, next);
  commands_ = commands;
}

void Transition::calcActivationJacobian(const Eigen::Ref<const Eigen::VectorXd>& a, Eigen::Ref<Eigen::MatrixXd> jacobian) {
  simulator_.rmrc().calcActivationJacobian(simulator_.motion(), workspace_.motion, commands_, simulator_.dt(), workspace_.rmrc, jacobian);
  for (Eigen::Index i = 0; i < a.size(); ++i)
    if (a[i] < 0.0) jacobian.col(i).setZero();
}

}  // namespace rhomp::predict
