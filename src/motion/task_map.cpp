#include "motion/task_map.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace rhomp::motion {

namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

/// scratch.coordinates = the union of the coordinates that move `link` and `moving` (-1: none), sorted:
/// outside them J and all dJ/dq_k are zero.
void collectCoordinates(const robot::RobotModel& robot, int link, int moving, TaskScratch& scratch) {
  const std::vector<int>& a = robot.supportingCoordinates(link);
  const std::vector<int>& b = moving >= 0 ? robot.supportingCoordinates(moving) : a;
  std::size_t i = 0, j = 0;
  int count = 0;
  while (i < a.size() || j < b.size()) {
    if (j == b.size() || (i < a.size() && a[i] < b[j])) scratch.coordinates[count++] = a[i++];
    else if (i == a.size() || b[j] < a[i]) scratch.coordinates[count++] = b[j++];
    else scratch.coordinates[count++] = a[i++], ++j;
  }
  scratch.num_coordinates = count;
}

/// For k in scratch.coordinates: column k of hessian_v = (dJ/dq_k)^T v and of jacobian_w = (dJ/dq_k) w,
/// where slice(k) leaves the columns j in scratch.coordinates of dJ/dq_k in scratch.jacobian_derivative
/// (the others are zero). The other columns of the outputs are zero.
template <typename Slice>
void contractSlices(TaskScratch& scratch, const Eigen::Ref<const Eigen::VectorXd>& v, const Eigen::Ref<const Eigen::VectorXd>& w,
                    Eigen::Ref<Eigen::MatrixXd> hessian_v, Eigen::Ref<Eigen::MatrixXd> jacobian_w, Slice&& slice) {
  assert(v.size() == 3 && w.size() == scratch.jacobian_derivative.cols());
  hessian_v.setZero();
  jacobian_w.setZero();
  const Eigen::Vector3d v3 = v;
  const int* const support = scratch.coordinates.data();
  for (int x = 0; x < scratch.num_coordinates; ++x) {
    const int k = support[x];
    slice(k);
    Eigen::Vector3d jw = Eigen::Vector3d::Zero();
    for (int y = 0; y < scratch.num_coordinates; ++y) {
      const int j = support[y];
      hessian_v(j, k) = scratch.jacobian_derivative.col(j).dot(v3);
      jw += w[j] * scratch.jacobian_derivative.col(j);
    }
    jacobian_w.col(k) = jw;
  }
}

/// Full dJ/dq_k (dimension 3) from a slice that fills the columns in scratch.coordinates.
template <typename Slice>
void fullSlice(TaskScratch& scratch, int k, Eigen::Ref<Eigen::MatrixXd> derivative, Slice&& slice) {
  scratch.jacobian_derivative.setZero();
  slice(k);
  derivative = scratch.jacobian_derivative;
}

/// c(t) of the inverse left Jacobian and g(t) = c'(t)/t. Below t = 0.1 their series (to t^6, error
/// < 1e-16 there); the closed forms lose about eps/t^2 and eps/t^4 to cancellation.
double inverseLeftJacobianC(double t) {
  const double t2 = t * t;
  if (t < 0.1) return 1.0 / 12.0 + t2 * (1.0 / 720.0 + t2 * (1.0 / 30240.0 + t2 / 1209600.0));
  return 1.0 / t2 - (1.0 + std::cos(t)) / (2.0 * t * std::sin(t));
}

double inverseLeftJacobianG(double t) {
  const double t2 = t * t;
  if (t < 0.1) return 1.0 / 360.0 + t2 * (1.0 / 7560.0 + t2 * (1.0 / 201600.0 + t2 / 5987520.0));
  const double s = std::sin(0.5 * t);
  return -2.0 / (t2 * t2) + 1.0 / (4.0 * t2 * s * s) + 1.0 / (2.0 * t2 * t * std::tan(0.5 * t));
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
  const Eigen::Matrix3d P = skew(phi);
  return Eigen::Matrix3d::Identity() - 0.5 * P + inverseLeftJacobianC(phi.norm()) * P * P;
}

Eigen::Matrix3d inverseLeftJacobianDerivative(const Eigen::Vector3d& phi, const Eigen::Vector3d& u) {
  const double t = phi.norm();
  const Eigen::Matrix3d P = skew(phi), U = skew(u);
  return -0.5 * U + inverseLeftJacobianC(t) * (U * P + P * U) + (inverseLeftJacobianG(t) * phi.dot(u)) * P * P;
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

struct PositionTaskMap::Linearization {
  Eigen::Matrix3d rotation;  // R_r
  Eigen::Vector3d point;     // p
  int moving;                // r, -1: static reference
};

// scratch.difference = D = J_p - J_rp, scratch.reference_frame = frame Jacobian of r at p.
PositionTaskMap::Linearization PositionTaskMap::linearize(const TaskContext& c, TaskScratch& scratch) const {
  const Linearization lin{c.framePose(reference_).linear(), c.robot.pointPosition(c.kinematics, link_, point_),
                          c.movingLink(reference_)};
  collectCoordinates(c.robot, link_, lin.moving, scratch);
  c.robot.calcPointJacobian(c.kinematics, link_, lin.point, scratch.difference);
  if (lin.moving >= 0) {
    c.robot.calcFrameJacobian(c.kinematics, lin.moving, lin.point, scratch.reference_frame);
    scratch.difference -= scratch.reference_frame.topRows<3>();
  }
  return lin;
}

void PositionTaskMap::calcSlice(const TaskContext& c, TaskScratch& scratch, const Linearization& lin, int k) const {
  // column j: R_r^T (H_p e_j - H_rp e_j + D_k x J_wr e_j - w_rk x D_j)
  const TaskScratch& s = scratch;
  c.robot.calcFrameJacobianDerivative(c.kinematics, link_, lin.point, k, scratch.frame_derivative);
  if (lin.moving >= 0)
    c.robot.calcFrameJacobianDerivative(c.kinematics, lin.moving, lin.point, k, scratch.reference_derivative);
  const Eigen::Vector3d D_k = s.difference.col(k), w_rk = s.reference_frame.col(k).tail<3>();
  for (int x = 0; x < s.num_coordinates; ++x) {
    const int j = s.coordinates[x];
    Eigen::Vector3d column = s.frame_derivative.col(j).head<3>();
    if (lin.moving >= 0)
      column += D_k.cross(s.reference_frame.col(j).tail<3>()) - w_rk.cross(s.difference.col(j)) -
                s.reference_derivative.col(j).head<3>();
    scratch.jacobian_derivative.col(j).noalias() = lin.rotation.transpose() * column;
  }
}

void PositionTaskMap::calcJacobianDerivative(const TaskContext& c, TaskScratch& scratch, int k,
                                             Eigen::Ref<Eigen::MatrixXd> derivative) const {
  const Linearization lin = linearize(c, scratch);
  fullSlice(scratch, k, derivative, [&](int slice) { calcSlice(c, scratch, lin, slice); });
}

void PositionTaskMap::calcSecondOrder(const TaskContext& c, TaskScratch& scratch, const Eigen::Ref<const Eigen::VectorXd>& v,
                                      const Eigen::Ref<const Eigen::VectorXd>& w, Eigen::Ref<Eigen::MatrixXd> hessian_v,
                                      Eigen::Ref<Eigen::MatrixXd> jacobian_w) const {
  const int moving = c.movingLink(reference_);
  if (moving == link_) {  // the point is fixed in its reference frame (e.g. a hand and the cup it carries): J = 0
    hessian_v.setZero();
    jacobian_w.setZero();
    return;
  }
  if (moving < 0) {  // a static reference: J = R^T J_p, the point Hessian's contractions directly
    const Eigen::Matrix3d R = c.framePose(reference_).linear();
    const Eigen::Vector3d p = c.robot.pointPosition(c.kinematics, link_, point_);
    c.robot.calcPointSecondOrder(c.kinematics, link_, p, R * Eigen::Vector3d(v), w, hessian_v, scratch.work);
    jacobian_w.noalias() = R.transpose() * scratch.work;
    return;
  }
  const Linearization lin = linearize(c, scratch);
  contractSlices(scratch, v, w, hessian_v, jacobian_w, [&](int k) { calcSlice(c, scratch, lin, k); });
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

struct OrientationTaskMap::Linearization {
  Eigen::Matrix3d W;        // R_ref G
  Eigen::Vector3d phi;      // log(W^T R_L)
  Eigen::Matrix3d inverse;  // Jinv(phi)
  Eigen::Matrix3d right;    // Jinv(phi) W^T
  Eigen::Vector3d origin;   // link origin (the angular rows do not depend on the point)
  int moving;               // r, -1: static reference
};

// scratch.frame, scratch.reference_frame: frame Jacobians of the link and r; scratch.difference = B,
// scratch.jacobian = J.
OrientationTaskMap::Linearization OrientationTaskMap::linearize(const TaskContext& c, TaskScratch& scratch) const {
  const Eigen::Isometry3d& pose = c.robot.linkPose(c.kinematics, link_);
  Linearization lin;
  lin.W = c.framePose(reference_).linear() * goal_;
  lin.phi = rotationLog(lin.W.transpose() * pose.linear());
  lin.inverse = inverseLeftJacobian(lin.phi);
  lin.right = lin.inverse * lin.W.transpose();
  lin.origin = pose.translation();
  lin.moving = c.movingLink(reference_);
  collectCoordinates(c.robot, link_, lin.moving, scratch);
  c.robot.calcFrameJacobian(c.kinematics, link_, lin.origin, scratch.frame);
  scratch.work = scratch.frame.bottomRows<3>();
  if (lin.moving >= 0) {
    c.robot.calcFrameJacobian(c.kinematics, lin.moving, lin.origin, scratch.reference_frame);
    scratch.work -= scratch.reference_frame.bottomRows<3>();
  }
  scratch.difference.noalias() = lin.W.transpose().lazyProduct(scratch.work);
  scratch.jacobian.noalias() = lin.inverse.lazyProduct(scratch.difference);
  return lin;
}

void OrientationTaskMap::calcSlice(const TaskContext& c, TaskScratch& scratch, const Linearization& lin, int k) const {
  // column j: left B_j + Jinv W^T (H_wL - H_wr) e_j, left = dJinv[J e_k] - Jinv [W^T w_rk]x
  const TaskScratch& s = scratch;
  c.robot.calcFrameJacobianDerivative(c.kinematics, link_, lin.origin, k, scratch.frame_derivative);
  Eigen::Matrix3d left = inverseLeftJacobianDerivative(lin.phi, s.jacobian.col(k));
  if (lin.moving >= 0) {
    c.robot.calcFrameJacobianDerivative(c.kinematics, lin.moving, lin.origin, k, scratch.reference_derivative);
    left.noalias() -= lin.inverse * skew(lin.W.transpose() * s.reference_frame.col(k).tail<3>());
  }
  for (int x = 0; x < s.num_coordinates; ++x) {
    const int j = s.coordinates[x];
    Eigen::Vector3d angular = s.frame_derivative.col(j).tail<3>();
    if (lin.moving >= 0) angular -= s.reference_derivative.col(j).tail<3>();
    scratch.jacobian_derivative.col(j).noalias() = lin.right * angular + left * s.difference.col(j);
  }
}

void OrientationTaskMap::calcJacobianDerivative(const TaskContext& c, TaskScratch& scratch, int k,
                                                Eigen::Ref<Eigen::MatrixXd> derivative) const {
  const Linearization lin = linearize(c, scratch);
  fullSlice(scratch, k, derivative, [&](int slice) { calcSlice(c, scratch, lin, slice); });
}

void OrientationTaskMap::calcSecondOrder(const TaskContext& c, TaskScratch& scratch, const Eigen::Ref<const Eigen::VectorXd>& v,
                                         const Eigen::Ref<const Eigen::VectorXd>& w, Eigen::Ref<Eigen::MatrixXd> hessian_v,
                                         Eigen::Ref<Eigen::MatrixXd> jacobian_w) const {
  const Linearization lin = linearize(c, scratch);
  if (lin.moving < 0) {
    // A static reference: J = Jinv(phi) B, B = W^T J_w. With E_l = dJinv[e_l] (linear in its argument):
    //   d(J^T v)/dq = d(J_w^T v'')/dq|_{v''} + B^T F J,  v'' = W Jinv^T v,  F = [E_0^T v, E_1^T v, E_2^T v];
    //   d(J w)/dq   = Jinv W^T d(J_w w)/dq + G J,        G = [E_0 B w, E_1 B w, E_2 B w].
    const Eigen::Vector3d v3 = v, v2 = lin.W * (lin.inverse.transpose() * v3), bw = scratch.difference * w;
    Eigen::Matrix3d F, G;
    for (int l = 0; l < 3; ++l) {
      const Eigen::Matrix3d E = inverseLeftJacobianDerivative(lin.phi, Eigen::Vector3d::Unit(l));
      F.col(l) = E.transpose() * v3;
      G.col(l) = E * bw;
    }
    c.robot.calcAngularSecondOrder(c.kinematics, link_, v2, w, hessian_v, scratch.work);
    scratch.point.noalias() = F * scratch.jacobian;  // F J (3 x dof)
    hessian_v.noalias() += scratch.difference.transpose() * scratch.point;
    jacobian_w.noalias() = lin.right * scratch.work;
    jacobian_w.noalias() += G * scratch.jacobian;
    return;
  }
  contractSlices(scratch, v, w, hessian_v, jacobian_w, [&](int k) { calcSlice(c, scratch, lin, k); });
}

double AttachmentTaskMap::goalDistance(const TaskContext& context, const Eigen::Ref<const Eigen::VectorXd>&) const {
  return (context.carried_by[object_] >= 0) == attached_ ? 0.0 : std::numeric_limits<double>::infinity();
}

JointTaskMap::JointTaskMap(std::vector<int> joints, const Eigen::VectorXd& goal, std::vector<bool> wrapped)
    : joints_(std::move(joints)), goal_(goal), wrapped_(std::move(wrapped)) {
  if (wrapped_.empty()) wrapped_.assign(joints_.size(), false);
  if (wrapped_.size() != joints_.size() || goal_.size() != static_cast<Eigen::Index>(joints_.size()))
    throw std::invalid_argument("JointTaskMap: joints, goal and wrapped flags differ in size");
}

void JointTaskMap::calc(const TaskContext& c, TaskScratch& scratch, Eigen::Ref<Eigen::VectorXd> offset,
                           Eigen::Ref<Eigen::MatrixXd> jacobian) const {
  jacobian.setZero();
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    const double difference = c.kinematics.q[joints_[i]] - goal_[i];
    offset[i] = wrapped_[i] ? std::remainder(difference, 2.0 * M_PI) : difference;
    jacobian(i, joints_[i]) = 1.0;
  }
}

void JointTaskMap::calcJacobianDerivative(const TaskContext&, TaskScratch&, int, Eigen::Ref<Eigen::MatrixXd> derivative) const {
  derivative.setZero();
}

void JointTaskMap::calcSecondOrder(const TaskContext&, TaskScratch&, const Eigen::Ref<const Eigen::VectorXd>&,
                                   const Eigen::Ref<const Eigen::VectorXd>&, Eigen::Ref<Eigen::MatrixXd> hessian_v,
                                   Eigen::Ref<Eigen::MatrixXd> jacobian_w) const {
  hessian_v.setZero();
  jacobian_w.setZero();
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

struct GazeTaskMap::Linearization {
  Eigen::Vector3d a;       // R_L a_0
  Eigen::Vector3d origin;  // p
  Eigen::Vector3d target;  // t
  Eigen::Vector3d d;       // (t - p) / rho
  double distance;         // rho
  Eigen::Matrix3d M;       // (I - d d^T) / rho
  int moving;              // link carrying the target, -1: static
};

// scratch.frame: frame Jacobian of the link at p; scratch.difference = Delta = J_t - J_p.
GazeTaskMap::Linearization GazeTaskMap::linearize(const TaskContext& c, TaskScratch& scratch) const {
  const Eigen::Isometry3d& pose = c.robot.linkPose(c.kinematics, link_);
  Linearization lin;
  lin.a = pose.linear() * axis_;
  lin.origin = pose.translation();
  lin.target = c.framePose(target_frame_) * target_;
  const Eigen::Vector3d to_target = lin.target - lin.origin;
  lin.distance = std::max(to_target.norm(), 1e-6);
  lin.d = to_target / lin.distance;
  lin.M = (Eigen::Matrix3d::Identity() - lin.d * lin.d.transpose()) / lin.distance;
  lin.moving = c.movingLink(target_frame_);
  collectCoordinates(c.robot, link_, lin.moving, scratch);
  c.robot.calcFrameJacobian(c.kinematics, link_, lin.origin, scratch.frame);
  scratch.difference = -scratch.frame.topRows<3>();
  if (lin.moving >= 0) {
    c.robot.calcPointJacobian(c.kinematics, lin.moving, lin.target, scratch.reference_point);
    scratch.difference += scratch.reference_point;
  }
  return lin;
}

void GazeTaskMap::calcSlice(const TaskContext& c, TaskScratch& scratch, const Linearization& lin, int k) const {
  // column j: -(w_k x a) x J_wL e_j - a x H_wL e_j - dM_k Delta_j - M (H_t - H_p) e_j
  const TaskScratch& s = scratch;
  c.robot.calcFrameJacobianDerivative(c.kinematics, link_, lin.origin, k, scratch.frame_derivative);
  if (lin.moving >= 0)
    c.robot.calcFrameJacobianDerivative(c.kinematics, lin.moving, lin.target, k, scratch.reference_derivative);
  const Eigen::Vector3d delta = s.difference.col(k);
  const Eigen::Vector3d dd = lin.M * delta;
  const Eigen::Matrix3d dM = -(dd * lin.d.transpose() + lin.d * dd.transpose() + lin.M * lin.d.dot(delta)) / lin.distance;
  const Eigen::Vector3d da = s.frame.col(k).tail<3>().cross(lin.a);
  for (int x = 0; x < s.num_coordinates; ++x) {
    const int j = s.coordinates[x];
    Eigen::Vector3d delta_derivative = -s.frame_derivative.col(j).head<3>();
    if (lin.moving >= 0) delta_derivative += s.reference_derivative.col(j).head<3>();
    scratch.jacobian_derivative.col(j).noalias() = -da.cross(s.frame.col(j).tail<3>()) -
                                                   lin.a.cross(s.frame_derivative.col(j).tail<3>()) -
                                                   dM * s.difference.col(j) - lin.M * delta_derivative;
  }
}

void GazeTaskMap::calcJacobianDerivative(const TaskContext& c, TaskScratch& scratch, int k,
                                         Eigen::Ref<Eigen::MatrixXd> derivative) const {
  const Linearization lin = linearize(c, scratch);
  fullSlice(scratch, k, derivative, [&](int slice) { calcSlice(c, scratch, lin, slice); });
}

void GazeTaskMap::calcSecondOrder(const TaskContext& c, TaskScratch& scratch, const Eigen::Ref<const Eigen::VectorXd>& v,
                                  const Eigen::Ref<const Eigen::VectorXd>& w, Eigen::Ref<Eigen::MatrixXd> hessian_v,
                                  Eigen::Ref<Eigen::MatrixXd> jacobian_w) const {
  const Linearization lin = linearize(c, scratch);
  contractSlices(scratch, v, w, hessian_v, jacobian_w, [&](int k) { calcSlice(c, scratch, lin, k); });
}

}  // namespace rhomp::motion
