#include "motion/task_map.hpp"

#include <cmath>

namespace rhomp::motion {

namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

}  // namespace

Eigen::Isometry3d TaskContext::framePose(const FrameRef& frame) const {
  switch (frame.kind) {
    case FrameRef::Kind::World: return Eigen::Isometry3d::Identity();
    case FrameRef::Kind::Link: return kinematics.link_pose[frame.index];
    case FrameRef::Kind::Object: return object_pose[frame.index];
  }
  return Eigen::Isometry3d::Identity();
}

int TaskContext::movingLink(const FrameRef& frame) const {
  switch (frame.kind) {
    case FrameRef::Kind::World: return -1;
    case FrameRef::Kind::Link: return frame.index;
    case FrameRef::Kind::Object: return carried_by.empty() ? -1 : carried_by[frame.index];
  }
  return -1;
}

Eigen::Vector3d rotationLog(const Eigen::Matrix3d& rotation) {
  const Eigen::AngleAxisd angle_axis(rotation);
  return angle_axis.angle() * angle_axis.axis();
}

Eigen::Matrix3d inverseLeftJacobian(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d P = skew(phi);
  // 1/theta^2 - (1 + cos theta) / (2 theta sin theta), -> 1/12 as theta -> 0
  const double c = theta < 1e-4 ? 1.0 / 12.0 + theta * theta / 720.0
                                : 1.0 / (theta * theta) - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  return Eigen::Matrix3d::Identity() - 0.5 * P + c * P * P;
}

PositionTaskMap::PositionTaskMap(int link, const Eigen::Vector3d& point_in_link, FrameRef reference, const Eigen::Vector3d& goal)
    : link_(link), point_(point_in_link), reference_(reference), goal_(goal) {}

void PositionTaskMap::calc(const TaskContext& c, TaskScratch& scratch, Eigen::Ref<Eigen::VectorXd> offset,
                           Eigen::Ref<Eigen::MatrixXd> jacobian) const {
  const Eigen::Isometry3d reference = c.framePose(reference_);
  const Eigen::Vector3d p = c.robot.pointPosition(c.kinematics, link_, point_);
  offset = reference.linear().transpose() * (p - reference.translation()) - goal_;
  c.robot.calcPointJacobian(c.kinematics, link_, p, scratch.point);
  if (const int moving = c.movingLink(reference_); moving >= 0) {  // J = R_r^T (J_p - J of p fixed to r)
    c.robot.calcPointJacobian(c.kinematics, moving, p, scratch.reference_point);
    scratch.point -= scratch.reference_point;
  }
  jacobian.noalias() = reference.linear().transpose() * scratch.point;
}

OrientationTaskMap::OrientationTaskMap(int link, FrameRef reference, const Eigen::Matrix3d& goal)
    : link_(link), reference_(reference), goal_(goal) {}

void OrientationTaskMap::calc(const TaskContext& c, TaskScratch& scratch, Eigen::Ref<Eigen::VectorXd> offset,
                           Eigen::Ref<Eigen::MatrixXd> jacobian) const {
  const Eigen::Matrix3d W = c.framePose(reference_).linear() * goal_;
  const Eigen::Vector3d phi = rotationLog(W.transpose() * c.robot.linkPose(c.kinematics, link_).linear());
  offset = phi;
  const Eigen::Vector3d origin = c.robot.linkPose(c.kinematics, link_).translation();
  c.robot.calcFrameJacobian(c.kinematics, link_, origin, scratch.frame);
  if (const int moving = c.movingLink(reference_); moving >= 0) {
    c.robot.calcFrameJacobian(c.kinematics, moving, origin, scratch.reference_frame);
    scratch.frame -= scratch.reference_frame;
  }
  jacobian.noalias() = (inverseLeftJacobian(phi) * W.transpose()) * scratch.frame.bottomRows<3>();
}

JointTaskMap::JointTaskMap(std::vector<int> joints, const Eigen::VectorXd& goal) : joints_(std::move(joints)), goal_(goal) {}

void JointTaskMap::calc(const TaskContext& c, TaskScratch& scratch, Eigen::Ref<Eigen::VectorXd> offset,
                           Eigen::Ref<Eigen::MatrixXd> jacobian) const {
  jacobian.setZero();
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    offset[i] = c.kinematics.q[joints_[i]] - goal_[i];
    jacobian(i, joints_[i]) = 1.0;
  }
}

GazeTaskMap::GazeTaskMap(int link, const Eigen::Vector3d& axis_in_link, FrameRef target_frame, const Eigen::Vector3d& target)
    : link_(link), axis_(axis_in_link.normalized()), target_frame_(target_frame), target_(target) {}

void GazeTaskMap::calc(const TaskContext& c, TaskScratch& scratch, Eigen::Ref<Eigen::VectorXd> offset,
                           Eigen::Ref<Eigen::MatrixXd> jacobian) const {
  const Eigen::Isometry3d& pose = c.robot.linkPose(c.kinematics, link_);
  const Eigen::Vector3d a = pose.linear() * axis_;
  const Eigen::Vector3d target = c.framePose(target_frame_) * target_;
  const Eigen::Vector3d to_target = target - pose.translation();
  const double distance = std::max(to_target.norm(), 1e-6);
  const Eigen::Vector3d d = to_target / distance;
  offset = a - d;
  // da/dq = -[a]x J_w; dd/dq = (I - d d^T) / |t - p| (J_t - J_p), J_t for a target carried by a link
  c.robot.calcFrameJacobian(c.kinematics, link_, pose.translation(), scratch.frame);
  jacobian.noalias() = -skew(a) * scratch.frame.bottomRows<3>();
  scratch.point = -scratch.frame.topRows<3>();
  if (const int moving = c.movingLink(target_frame_); moving >= 0) {
    c.robot.calcPointJacobian(c.kinematics, moving, target, scratch.reference_point);
    scratch.point += scratch.reference_point;
  }
  jacobian.noalias() -= ((Eigen::Matrix3d::Identity() - d * d.transpose()) / distance) * scratch.point;
}

}  // namespace rhomp::motion
