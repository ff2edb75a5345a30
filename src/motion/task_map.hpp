#pragma once
/// @file
/// Task maps: the task-space offset e(q) of the robot from an MP's goal, and its Jacobian de/dq.
/// The linear-attractor MPs (eq. 1) live in these offset coordinates, and RMRC (eq. 2) drives
/// the offsets to the MPs' commanded values.
///
///  - position:    e = R_ref^T (p - o_ref) - goal               (point on a link, in a reference frame)
///  - orientation: e = log(W^T R_link), W = R_ref G             (rotation vector in the goal frame)
///  - joints:      e = q_S - goal, wrapped to [-pi, pi] for continuous joints (a selection of joints, e.g. the grasp)
///  - gaze:        e = a - d, a the link's gaze axis, d the unit vector from the link to the target
///  - attachment:  no offset (dimension 0); at its goal when an object is (or is not) attached,
///                 the "closed" and "open" of a hand that grasps by attachment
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
  explicit TaskScratch(int dof)
      : frame(6, dof), reference_frame(6, dof), frame_derivative(6, dof), reference_derivative(6, dof), point(3, dof),
        reference_point(3, dof), difference(3, dof), jacobian(3, dof), work(3, dof), jacobian_derivative(3, dof),
        coordinates(dof) {}
  robot::Jacobian6 frame, reference_frame;
  robot::Jacobian6 frame_derivative, reference_derivative;  ///< dJ/dq_k of the task's and the reference's frame
  Eigen::Matrix3Xd point, reference_point;
  /// Second order of the 3D maps: the Jacobian's factors, J, a work matrix and dJ/dq_k.
  Eigen::Matrix3Xd difference, jacobian, work, jacobian_derivative;
  Eigen::VectorXi coordinates;  ///< the coordinates that move the task (first num_coordinates), sorted
  int num_coordinates = 0;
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
  /// |e|, the distance to the goal that g and p of eq. 1 scale; a task without offset
  /// coordinates may measure it otherwise (infinite: not at its goal).
  virtual double goalDistance(const TaskContext&, const Eigen::Ref<const Eigen::VectorXd>& offset) const {
    return offset.norm();
  }
  /// True where J does not depend on q (its second-order terms are zero).
  virtual bool hasConstantJacobian() const { return false; }
  /// Offset from the goal and its Jacobian (dimension x dof); `jacobian` is overwritten.
  virtual void calc(const TaskContext& context, TaskScratch& scratch, Eigen::Ref<Eigen::VectorXd> offset,
                    Eigen::Ref<Eigen::MatrixXd> jacobian) const = 0;
  /// dJ/dq_k (dimension x dof, overwritten) of the Jacobian J that calc() returns, at the context's
  /// kinematics; carried objects are taken to move rigidly with their link.
  virtual void calcJacobianDerivative(const TaskContext& context, TaskScratch& scratch, int k,
                                      Eigen::Ref<Eigen::MatrixXd> derivative) const = 0;
  /// The contractions of the second derivative that RMRC needs (both overwritten):
  /// hessian_v = d(J^T v)/dq (dof x dof, column k = (dJ/dq_k)^T v), v of size dimension();
  /// jacobian_w = d(J w)/dq (dimension x dof, column k = (dJ/dq_k) w), w of size dof.
  /// Loops only over the coordinates that move the task (the others' columns are zero); does not allocate.
  virtual void calcSecondOrder(const TaskContext& context, TaskScratch& scratch, const Eigen::Ref<const Eigen::VectorXd>& v,
                               const Eigen::Ref<const Eigen::VectorXd>& w, Eigen::Ref<Eigen::MatrixXd> hessian_v,
                               Eigen::Ref<Eigen::MatrixXd> jacobian_w) const = 0;
};

/// e = R_r^T (p - o_r) - goal, J = R_r^T D, D = J_p - J_rp (J_rp: p taken as fixed to the reference's
/// moving link r, whose angular Jacobian is J_wr). With H. = dJ./dq_k (linear rows) and w_rk = J_wr e_k:
/// dJ/dq_k = R_r^T (H_p - H_rp + [D e_k]x J_wr - [w_rk]x D), since dR_r/dq_k = [w_rk]x R_r.
class PositionTaskMap final : public TaskMap {
 public:
  PositionTaskMap(int link, const Eigen::Vector3d& point_in_link, FrameRef reference, const Eigen::Vector3d& goal);
  int dimension() const override { return 3; }
  void calc(const TaskContext& context, TaskScratch& scratch, Eigen::Ref<Eigen::VectorXd> offset,
            Eigen::Ref<Eigen::MatrixXd> jacobian) const override;
  void calcJacobianDerivative(const TaskContext& context, TaskScratch& scratch, int k,
                              Eigen::Ref<Eigen::MatrixXd> derivative) const override;
  void calcSecondOrder(const TaskContext& context, TaskScratch& scratch, const Eigen::Ref<const Eigen::VectorXd>& v,
                       const Eigen::Ref<const Eigen::VectorXd>& w, Eigen::Ref<Eigen::MatrixXd> hessian_v,
                       Eigen::Ref<Eigen::MatrixXd> jacobian_w) const override;

 private:
  int link_;
  Eigen::Vector3d point_;
  FrameRef reference_;
  Eigen::Vector3d goal_;
  struct Linearization;  ///< first-order quantities shared by the slices dJ/dq_k
  Linearization linearize(const TaskContext& context, TaskScratch& scratch) const;
  /// Columns scratch.coordinates of dJ/dq_k into scratch.jacobian_derivative.
  void calcSlice(const TaskContext& context, TaskScratch& scratch, const Linearization& lin, int k) const;
};

/// e = phi = log(W^T R_L), J = Jinv(phi) B, B = W^T (J_wL - J_wr) (angular Jacobians of the link and of
/// the reference's moving link r). With H_w. = dJ_w./dq_k, w_rk = J_wr e_k and dW/dq_k = [w_rk]x W:
/// dJ/dq_k = dJinv(phi)[J e_k] B + Jinv(phi) (W^T (H_wL - H_wr) - [W^T w_rk]x B).
class OrientationTaskMap final : public TaskMap {
 public:
  OrientationTaskMap(int link, FrameRef reference, const Eigen::Matrix3d& goal);
  int dimension() const override { return 3; }
  void calc(const TaskContext& context, TaskScratch& scratch, Eigen::Ref<Eigen::VectorXd> offset,
            Eigen::Ref<Eigen::MatrixXd> jacobian) const override;
  void calcJacobianDerivative(const TaskContext& context, TaskScratch& scratch, int k,
                              Eigen::Ref<Eigen::MatrixXd> derivative) const override;
  void calcSecondOrder(const TaskContext& context, TaskScratch& scratch, const Eigen::Ref<const Eigen::VectorXd>& v,
                       const Eigen::Ref<const Eigen::VectorXd>& w, Eigen::Ref<Eigen::MatrixXd> hessian_v,
                       Eigen::Ref<Eigen::MatrixXd> jacobian_w) const override;

 private:
  int link_;
  FrameRef reference_;
  Eigen::Matrix3d goal_;
  struct Linearization;  ///< first-order quantities shared by the slices dJ/dq_k
  Linearization linearize(const TaskContext& context, TaskScratch& scratch) const;
  /// Columns scratch.coordinates of dJ/dq_k into scratch.jacobian_derivative.
  void calcSlice(const TaskContext& context, TaskScratch& scratch, const Linearization& lin, int k) const;
};

/// e = q_S - goal: J is constant, dJ/dq_k = 0. For a continuous joint (`wrapped`) e_i is taken
/// modulo 2 pi into [-pi, pi]: the MP drives the joint to the nearest turn of its goal.
class JointTaskMap final : public TaskMap {
 public:
  /// `wrapped` is empty (no joint wraps) or one flag per joint.
  JointTaskMap(std::vector<int> joints, const Eigen::VectorXd& goal, std::vector<bool> wrapped = {});
  int dimension() const override { return static_cast<int>(joints_.size()); }
  bool hasConstantJacobian() const override { return true; }
  void calc(const TaskContext& context, TaskScratch& scratch, Eigen::Ref<Eigen::VectorXd> offset,
            Eigen::Ref<Eigen::MatrixXd> jacobian) const override;
  void calcJacobianDerivative(const TaskContext& context, TaskScratch& scratch, int k,
                              Eigen::Ref<Eigen::MatrixXd> derivative) const override;
  void calcSecondOrder(const TaskContext& context, TaskScratch& scratch, const Eigen::Ref<const Eigen::VectorXd>& v,
                       const Eigen::Ref<const Eigen::VectorXd>& w, Eigen::Ref<Eigen::MatrixXd> hessian_v,
                       Eigen::Ref<Eigen::MatrixXd> jacobian_w) const override;

 private:
  std::vector<int> joints_;
  Eigen::VectorXd goal_;
  std::vector<bool> wrapped_;
};

/// Dimension 0: moves nothing; its goal distance is 0 when `object` is carried (attached) as
/// `attached` asks, infinite otherwise. The MP that a grasp by attachment takes (releases) the
/// object with, so that the next step of a sequence waits for the grasp (the release).
class AttachmentTaskMap final : public TaskMap {
 public:
  AttachmentTaskMap(int object, bool attached) : object_(object), attached_(attached) {}
  int dimension() const override { return 0; }
  bool hasConstantJacobian() const override { return true; }
  double goalDistance(const TaskContext& context, const Eigen::Ref<const Eigen::VectorXd>&) const override;
  void calc(const TaskContext&, TaskScratch&, Eigen::Ref<Eigen::VectorXd>, Eigen::Ref<Eigen::MatrixXd>) const override {}
  void calcJacobianDerivative(const TaskContext&, TaskScratch&, int, Eigen::Ref<Eigen::MatrixXd>) const override {}
  void calcSecondOrder(const TaskContext&, TaskScratch&, const Eigen::Ref<const Eigen::VectorXd>&,
                       const Eigen::Ref<const Eigen::VectorXd>&, Eigen::Ref<Eigen::MatrixXd>,
                       Eigen::Ref<Eigen::MatrixXd>) const override {}

 private:
  int object_;
  bool attached_;
};

/// e = a - d, a = R_L a_0, d = (t - p) / rho, rho = |t - p| (p the link origin, t the target);
/// J = -[a]x J_wL - M Delta, M = (I - d d^T) / rho, Delta = J_t - J_p (J_t: t fixed to its moving link).
/// With H. = dJ./dq_k, w_k = J_wL e_k, Delta_k = Delta e_k, dd_k = M Delta_k, drho_k = d^T Delta_k,
/// dM_k = -(dd_k d^T + d dd_k^T) / rho - M drho_k / rho:
/// dJ/dq_k = -[w_k x a]x J_wL - [a]x H_wL - dM_k Delta - M (H_t - H_p).
class GazeTaskMap final : public TaskMap {
 public:
  /// The axis `axis_in_link` through the link origin should point at `target` (a point in `target_frame`).
  GazeTaskMap(int link, const Eigen::Vector3d& axis_in_link, FrameRef target_frame, const Eigen::Vector3d& target);
  int dimension() const override { return 3; }
  void calc(const TaskContext& context, TaskScratch& scratch, Eigen::Ref<Eigen::VectorXd> offset,
            Eigen::Ref<Eigen::MatrixXd> jacobian) const override;
  void calcJacobianDerivative(const TaskContext& context, TaskScratch& scratch, int k,
                              Eigen::Ref<Eigen::MatrixXd> derivative) const override;
  void calcSecondOrder(const TaskContext& context, TaskScratch& scratch, const Eigen::Ref<const Eigen::VectorXd>& v,
                       const Eigen::Ref<const Eigen::VectorXd>& w, Eigen::Ref<Eigen::MatrixXd> hessian_v,
                       Eigen::Ref<Eigen::MatrixXd> jacobian_w) const override;

 private:
  int link_;
  Eigen::Vector3d axis_;
  FrameRef target_frame_;
  Eigen::Vector3d target_;
  struct Linearization;  ///< first-order quantities shared by the slices dJ/dq_k
  Linearization linearize(const TaskContext& context, TaskScratch& scratch) const;
  /// Columns scratch.coordinates of dJ/dq_k into scratch.jacobian_derivative.
  void calcSlice(const TaskContext& context, TaskScratch& scratch, const Linearization& lin, int k) const;
};

/// log of a rotation (rotation vector) and the inverse of the left Jacobian of SO(3):
/// d log(X) = J_l^{-1}(phi) omega for X -> exp([omega]) X.
Eigen::Vector3d rotationLog(const Eigen::Matrix3d& rotation);
/// Jinv(phi) = I - [phi]/2 + c(t) [phi]^2, t = |phi|, c(t) = 1/t^2 - (1 + cos t) / (2 t sin t) (series below t = 0.1).
Eigen::Matrix3d inverseLeftJacobian(const Eigen::Vector3d& phi);
/// Directional derivative d/ds Jinv(phi + s u) at s = 0:
/// -[u]/2 + c(t) ([u][phi] + [phi][u]) + (c'(t)/t) (phi . u) [phi]^2,
/// c'(t)/t = -2/t^4 + 1/(4 t^2 sin^2(t/2)) + cot(t/2)/(2 t^3) = 1/360 + t^2/7560 + t^4/201600 + t^6/5987520 + O(t^8).
Eigen::Matrix3d inverseLeftJacobianDerivative(const Eigen::Vector3d& phi, const Eigen::Vector3d& u);

}  // namespace rhomp::motion
