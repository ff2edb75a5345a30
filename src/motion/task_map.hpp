#pragma once
/// @file
/// Task maps: the task-space offset e(q) of the robot from an MP's goal, and its Jacobian de/dq.
/// The linear-attractor MPs (eq. 1) live in these offset coordinates, and RMRC (eq. 2) drives
/// the offsets to the MPs' commanded values.
///
///  - position:    e = R_ref^T (p - o_ref) - goal               (point on a link, in a reference frame)
///  - orientation: e = log(W^T R_link), W = R_ref G             (rotation vector in the goal frame)
///  - joints:      e = q_S - goal                               (a selection of joints, e.g. the grasp)
///  - gaze:        e = a - d, a the link's gaze axis, d the unit vector from the link to the target
/// Reference frames and targets may be links, objects or the world; an object carried by a link
/// (a grasped cup) moves with that link's Jacobian.

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "robot/robot_model.hpp"

namespace rhomp::motion {

/// A frame that tasks and goals are expressed in.
struct FrameRef {
  enum class Kind { World, Link, Object };
  Kind kind = Kind::World;
  int index = -1;  ///< link or object index
};

/// Work matrices of the task maps, sized once for the robot's dof.
struct TaskScratch {
  explicit TaskScratch(int dof) : frame(6, dof), reference_frame(6, dof), point(3, dof), reference_point(3, dof) {}
  robot::Jacobian6 frame, reference_frame;
  Eigen::Matrix3Xd point, reference_point;
};

/// What task maps read: the kinematics and the environment objects: their world poses, and the
/// link that carries each (-1: none), since a carried object moves with q.
struct TaskContext {
  const robot::RobotModel& robot;
  const robot::KinematicsData& kinematics;
  const std::vector<Eigen::Isometry3d>& object_pose;
  const std::vector<int>& carried_by;

  Eigen::Isometry3d framePose(const FrameRef& frame) const;
  /// The link a frame moves with: the link itself, the link carrying the object, or -1.
  int movingLink(const FrameRef& frame) const;
};

class TaskMap {
 public:
  virtual ~TaskMap() = default;
  virtual int dimension() const = 0;
  /// Offset from the goal and its Jacobian (dimension x dof); `jacobian` is overwritten.
  virtual void calc(const TaskContext& context, TaskScratch& scratch, Eigen::Ref<Eigen::VectorXd> offset,
                    Eigen::Ref<Eigen::MatrixXd> jacobian) const = 0;
};

class PositionTaskMap final : public TaskMap {
 public:
  PositionTaskMap(int link, const Eigen::Vector3d& point_in_link, FrameRef reference, const Eigen::Vector3d& goal);
  int dimension() const override { return 3; }
  void calc(const TaskContext& context, TaskScratch& scratch, Eigen::Ref<Eigen::VectorXd> offset,
            Eigen::Ref<Eigen::MatrixXd> jacobian) const override;

 private:
  int link_;
  Eigen::Vector3d point_;
  FrameRef reference_;
  Eigen::Vector3d goal_;
};

class OrientationTaskMap final : public TaskMap {
 public:
  OrientationTaskMap(int link, FrameRef reference, const Eigen::Matrix3d& goal);
  int dimension() const override { return 3; }
  void calc(const TaskContext& context, TaskScratch& scratch, Eigen::Ref<Eigen::VectorXd> offset,
            Eigen::Ref<Eigen::MatrixXd> jacobian) const override;

 private:
  int link_;
  FrameRef reference_;
  Eigen::Matrix3d goal_;
};

class JointTaskMap final : public TaskMap {
 public:
  JointTaskMap(std::vector<int> joints, const Eigen::VectorXd& goal);
  int dimension() const override { return static_cast<int>(joints_.size()); }
  void calc(const TaskContext& context, TaskScratch& scratch, Eigen::Ref<Eigen::VectorXd> offset,
            Eigen::Ref<Eigen::MatrixXd> jacobian) const override;

 private:
  std::vector<int> joints_;
  Eigen::VectorXd goal_;
};

class GazeTaskMap final : public TaskMap {
 public:
  /// The axis `axis_in_link` through the link origin should point at `target` (a point in `target_frame`).
  GazeTaskMap(int link, const Eigen::Vector3d& axis_in_link, FrameRef target_frame, const Eigen::Vector3d& target);
  int dimension() const override { return 3; }
  void calc(const TaskContext& context, TaskScratch& scratch, Eigen::Ref<Eigen::VectorXd> offset,
            Eigen::Ref<Eigen::MatrixXd> jacobian) const override;

 private:
  int link_;
  Eigen::Vector3d axis_;
  FrameRef target_frame_;
  Eigen::Vector3d target_;
};

/// log of a rotation (rotation vector) and the inverse of the left Jacobian of SO(3):
/// d log(X) = J_l^{-1}(phi) omega for X -> exp([omega]) X.
Eigen::Vector3d rotationLog(const Eigen::Matrix3d& rotation);
Eigen::Matrix3d inverseLeftJacobian(const Eigen::Vector3d& phi);

}  // namespace rhomp::motion
