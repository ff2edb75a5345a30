#pragma once
/// @file
/// RobotModel: a fixed-base kinematic tree built from a RobotDescription into a Simbody system,
/// with forward kinematics, 6D Jacobians and the centre of mass. Model/data split as in
/// Pinocchio: the model is immutable after construction, KinematicsData is its workspace, sized
/// once by createData(); calcKinematics() and the Jacobian calls do not allocate.
///
/// The Simbody system (simbody_access.hpp) is the physical model: masses, inertias, gravity, for
/// the dynamics plant. Per-step kinematics runs rhomp's own recursion over the same tree
/// (T_child = T_parent * origin * motion(q), about 1 us for the humanoid against about 11 us for
/// Simbody's realize(Position), which Debian builds with its debug checks on); the tests hold
/// both to the same poses and Jacobians to 1e-12.
///
/// The joint vector q holds the movable joints (revolute, continuous, prismatic) in the order of
/// RobotDescription::joints, except mimic joints, which follow their master
/// (q_mimic = multiplier * q_master + offset) and are folded into the master's Jacobian column.

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "robot/robot_description.hpp"

namespace rhomp::robot {

class RobotModel;

/// Workspace of one RobotModel: link poses and joint axes in the world frame after calcKinematics.
struct KinematicsData {
  Eigen::VectorXd q;                                   ///< last configuration given to calcKinematics
  std::vector<Eigen::Isometry3d> link_pose;            ///< world <- link frame, per link
  std::vector<Eigen::Vector3d> joint_axis_world;       ///< per movable joint (mimic ones included)
  std::vector<Eigen::Vector3d> joint_origin_world;
};

/// 6 x n Jacobian: rows 0-2 linear velocity of a point, rows 3-5 angular velocity, world frame.
using Jacobian6 = Eigen::Matrix<double, 6, Eigen::Dynamic>;

class RobotModel {
 public:
  /// Builds the Simbody system. The root link is welded to the world at `base_pose`.
  /// Links without <inertial> keep mass 0 in every figure rhomp reports (link mass, total mass,
  /// centre of mass); inside Simbody they get a negligible mass (1e-6 kg) so dynamics stays defined.
  explicit RobotModel(RobotDescription description, const Eigen::Isometry3d& base_pose = Eigen::Isometry3d::Identity());
  static RobotModel fromUrdfFile(const std::string& path, const Eigen::Isometry3d& base_pose = Eigen::Isometry3d::Identity(),
                                 const UrdfReadOptions& options = {});

  RobotModel(RobotModel&&) noexcept;
  RobotModel& operator=(RobotModel&&) noexcept;
  ~RobotModel();

  const RobotDescription& description() const;
  const Eigen::Isometry3d& basePose() const;

  /// Number of independent joint coordinates (size of q).
  int dof() const;
  int numLinks() const;
  /// Names, limits and description index of the independent joints, in q order.
  const std::vector<std::string>& jointNames() const;
  int jointDescriptionIndex(int q_index) const;
  const Eigen::VectorXd& lowerLimits() const;     ///< -inf for continuous joints
  const Eigen::VectorXd& upperLimits() const;     ///< +inf for continuous joints
  const Eigen::VectorXd& velocityLimits() const;  ///< 0 where the URDF gives none
  const Eigen::VectorXd& effortLimits() const;
  /// q = 0 clipped to the limits: the pose the collision pair filter calls "home".
  Eigen::VectorXd homeConfiguration() const;

  /// Index of a link; throws InputError naming the link and the robot if it does not exist.
  int linkIndex(const std::string& name) const;
  /// Index of an independent joint in q; throws InputError if it does not exist or is not independent.
  int jointIndex(const std::string& name) const;
  /// Links that are rigidly attached to each other (fixed joints) share a group id.
  int rigidGroup(int link) const;
  double totalMass() const;

  KinematicsData createData() const;

  /// Sets q; fills link poses and joint axes.
  /// q must have dof() finite entries (checked in debug builds).
  void calcKinematics(KinematicsData& data, const Eigen::Ref<const Eigen::VectorXd>& q) const;

  // The following read data filled by calcKinematics.
  const Eigen::Isometry3d& linkPose(const KinematicsData& data, int link) const { return data.link_pose[link]; }
  Eigen::Vector3d pointPosition(const KinematicsData& data, int link, const Eigen::Vector3d& point_in_link) const {
    return data.link_pose[link] * point_in_link;
  }
  /// Jacobian of a point fixed to `link`, given by its world position: J = d(p, omega)/dq.
  void calcFrameJacobian(const KinematicsData& data, int link, const Eigen::Vector3d& point_world,
                         Eigen::Ref<Jacobian6> jacobian) const;
  /// d J / d q_k of calcFrameJacobian(link, p) for the point p fixed to `link` (6 x n, overwritten):
  /// slice k of the kinematic Hessian (as Pinocchio's getJointKinematicHessian). For movable joints
  /// m, j supporting the link with m proximal to or equal j (axes a, origins o, columns
  /// J_j = (v_j, omega_j)): dJ_j/dtheta_m = (a_m x v_j, a_m x omega_j) for a revolute m, and
  /// dJ_m/dtheta_j = (a_j x v_m, 0) for a revolute j proximal to m; zero otherwise. Mimic joints
  /// enter with their multipliers on both sides.
  void calcFrameJacobianDerivative(const KinematicsData& data, int link, const Eigen::Vector3d& point_world, int q_index,
                                   Eigen::Ref<Jacobian6> derivative) const;
  /// The two contractions of the point Hessian d^2 p / dq^2 of a point p fixed to `link` that
  /// resolved motion rate control needs, in O(chain^2) and O(chain) without forming slices: with
  /// J_p = dp/dq, fixed v (3) and w (dof),
  ///   hessian_v = d(J_p^T v)/dq = sum_i v_i d^2 p_i / dq^2  (dof x dof, overwritten), and
  ///   jacobian_w = d(J_p w)/dq                             (3 x dof, overwritten).
  /// For movable joints m proximal to or equal j: d^2 p / dtheta_m dtheta_j = a_m x v_j (m revolute),
  /// 0 (m prismatic), v_j the point velocity of joint j; mimic joints with their multipliers.
  void calcPointSecondOrder(const KinematicsData& data, int link, const Eigen::Vector3d& point_world,
                            const Eigen::Vector3d& v, const Eigen::Ref<const Eigen::VectorXd>& w,
                            Eigen::Ref<Eigen::MatrixXd> hessian_v, Eigen::Ref<Eigen::Matrix3Xd> jacobian_w) const;
  /// The same for the angular Jacobian J_w of `link` (not a gradient: hessian_v is not symmetric):
  ///   hessian_v = d(J_w^T v)/dq (column k = (dJ_w/dq_k)^T v), jacobian_w = d(J_w w)/dq, with
  ///   d omega_j / dtheta_m = a_m x a_j for a revolute m strictly proximal to a revolute j, else 0.
  void calcAngularSecondOrder(const KinematicsData& data, int link, const Eigen::Vector3d& v,
                              const Eigen::Ref<const Eigen::VectorXd>& w, Eigen::Ref<Eigen::MatrixXd> hessian_v,
                              Eigen::Ref<Eigen::Matrix3Xd> jacobian_w) const;
  /// The coordinates q_k that move `link` (sorted): outside them its Jacobians and their
  /// derivatives are zero.
  const std::vector<int>& supportingCoordinates(int link) const;
  /// Linear part only (3 x n).
  void calcPointJacobian(const KinematicsData& data, int link, const Eigen::Vector3d& point_world,
                         Eigen::Ref<Eigen::Matrix3Xd> jacobian) const;
  /// Adds scale * v^T J_p to `row` (1 x n) without forming J_p: the projection the collision
  /// gradient needs (v a world direction, p a world point on `link`).
  void addProjectedPointJacobian(const KinematicsData& data, int link, const Eigen::Vector3d& point_world,
                                 const Eigen::Vector3d& direction, double scale,
                                 Eigen::Ref<Eigen::VectorXd, 0, Eigen::InnerStride<>> row) const;
  /// Centre of mass of the links with inertial data; the root origin if the robot has no mass.
  Eigen::Vector3d calcCenterOfMass(const KinematicsData& data) const;

  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace rhomp::robot
