#include <algorithm>
#include <cassert>
#include <cmath>

#include "common/input_error.hpp"
#include "robot/robot_model_impl.hpp"

namespace rhomp::robot {


RobotModel::RobotModel(RobotModel&&) noexcept = default;
RobotModel& RobotModel::operator=(RobotModel&&) noexcept = default;
RobotModel::~RobotModel() = default;

RobotModel RobotModel::fromUrdfFile(const std::string& path, const Eigen::Isometry3d& base_pose,
                                    const UrdfReadOptions& options) {
  return RobotModel(readUrdfFile(path, options), base_pose);
}

RobotModel::RobotModel(RobotDescription description, const Eigen::Isometry3d& base_pose)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.description = std::move(description);
  m.base_pose = base_pose;
  const RobotDescription& d = m.description;
  if (d.links.empty()) throw InputError(d.source + ": the robot has no links");
  if (!base_pose.matrix().allFinite()) throw InputError(d.source + ": the base pose is not finite");

  // Movable joints and their independent coordinates.
  std::vector<int> movable_of_joint(d.joints.size(), -1);
  for (std::size_t j = 0; j < d.joints.size(); ++j) {
    const JointDescription& joint = d.joints[j];
    if (joint.type == JointType::Fixed) continue;
    movable_of_joint[j] = static_cast<int>(m.movable.size());
    Impl::Movable entry;
    entry.joint = static_cast<int>(j);
    entry.child_link = joint.child_link;
    entry.prismatic = joint.type == JointType::Prismatic;
    entry.axis_in_child = joint.axis;
    if (!joint.mimic) {
      entry.owner = static_cast<int>(m.independent.size());
      m.independent.push_back(movable_of_joint[j]);
      m.joint_names.push_back(joint.name);
    }
    m.movable.push_back(entry);
  }
  // Mimic joints: driven by the independent joint at the end of their chain of masters.
  for (Impl::Movable& entry : m.movable) {
    const RobotDescription::MimicMaster master = d.resolveMimic(entry.joint);
    entry.owner = m.movable[movable_of_joint[master.joint]].owner;
    entry.multiplier = master.multiplier;
    entry.offset = master.offset;
  }

  const int n = static_cast<int>(m.independent.size());
  m.lower.resize(n);
  m.upper.resize(n);
  m.velocity.resize(n);
  m.effort.resize(n);
  for (int i = 0; i < n; ++i) {
    const JointDescription& joint = d.joints[m.movable[m.independent[i]].joint];
    m.lower[i] = joint.lower;
    m.upper[i] = joint.upper;
    m.velocity[i] = joint.velocity;
    m.effort[i] = joint.effort;
  }

  m.tree.resize(d.links.size());
  m.supporting.resize(d.links.size());
  m.rigid_group.resize(d.links.size());
  for (std::size_t l = 0; l < d.links.size(); ++l) {
    const LinkDescription& link = d.links[l];
    if (link.has_inertial) m.total_mass += link.mass;
    m.rigid_group[l] = static_cast<int>(l);
    if (link.parent_joint < 0) {
      if (l != 0) throw InputError(d.source + ": link '" + link.name + "' has no parent joint but is not the root");
      continue;
    }
    const JointDescription& joint = d.joints[link.parent_joint];
    m.tree[l] = {joint.parent_link, joint.origin, movable_of_joint[link.parent_joint]};
    m.supporting[l] = m.supporting[joint.parent_link];
    if (joint.type == JointType::Fixed)
      m.rigid_group[l] = m.rigid_group[joint.parent_link];
    else
      m.supporting[l].push_back(movable_of_joint[link.parent_joint]);
  }
  m.supporting_coordinates.resize(d.links.size());
  for (std::size_t l = 0; l < d.links.size(); ++l) {
    std::vector<int>& owners = m.supporting_coordinates[l];
    for (const int k : m.supporting[l]) owners.push_back(m.movable[k].owner);
    std::sort(owners.begin(), owners.end());
    owners.erase(std::unique(owners.begin(), owners.end()), owners.end());
  }
  m.simbody = buildSimbodySystem(m);
}

const RobotDescription& RobotModel::description() const { return impl_->description; }
const Eigen::Isometry3d& RobotModel::basePose() const { return impl_->base_pose; }
int RobotModel::dof() const { return static_cast<int>(impl_->independent.size()); }
int RobotModel::numLinks() const { return static_cast<int>(impl_->description.links.size()); }
const std::vector<std::string>& RobotModel::jointNames() const { return impl_->joint_names; }
int RobotModel::jointDescriptionIndex(int q_index) const { return impl_->movable[impl_->independent[q_index]].joint; }
const Eigen::VectorXd& RobotModel::lowerLimits() const { return impl_->lower; }
const Eigen::VectorXd& RobotModel::upperLimits() const { return impl_->upper; }
const Eigen::VectorXd& RobotModel::velocityLimits() const { return impl_->velocity; }
const Eigen::VectorXd& RobotModel::effortLimits() const { return impl_->effort; }
int RobotModel::rigidGroup(int link) const { return impl_->rigid_group[link]; }
double RobotModel::totalMass() const { return impl_->total_mass; }

Eigen::VectorXd RobotModel::homeConfiguration() const {
  return Eigen::VectorXd::Zero(dof()).cwiseMax(impl_->lower).cwiseMin(impl_->upper);
}

int RobotModel::linkIndex(const std::string& name) const {
  const int index = impl_->description.findLink(name);
  if (index >= 0) return index;
  std::string known;
  for (const LinkDescription& link : impl_->description.links) {
    if (known.size() > 300) { known += ", ..."; break; }
    known += (known.empty() ? "" : ", ") + link.name;
  }
  throw InputError(impl_->description.source + ": unknown link '" + name + "' (links: " + known + ")");
}

int RobotModel::jointIndex(const std::string& name) const {
  for (int i = 0; i < dof(); ++i)
    if (impl_->joint_names[i] == name) return i;
  const int joint = impl_->description.findJoint(name);
  if (joint >= 0)
    throw InputError(impl_->description.source + ": joint '" + name + "' is " +
                     (impl_->description.joints[joint].mimic ? "a mimic joint" : "fixed") + ", not an independent joint");
  throw InputError(impl_->description.source + ": unknown joint '" + name + "'");
}

KinematicsData RobotModel::createData() const {
  KinematicsData data;
  data.link_pose.assign(impl_->description.links.size(), Eigen::Isometry3d::Identity());
  data.joint_axis_world.assign(impl_->movable.size(), Eigen::Vector3d::UnitZ());
  data.joint_origin_world.assign(impl_->movable.size(), Eigen::Vector3d::Zero());
  calcKinematics(data, homeConfiguration());
  return data;
}

void RobotModel::calcKinematics(KinematicsData& data, const Eigen::Ref<const Eigen::VectorXd>& q) const {
  const Impl& m = *impl_;
  assert(q.size() == dof() && q.allFinite());
  data.q = q;
  data.link_pose[0] = m.base_pose;
  for (std::size_t l = 1; l < m.tree.size(); ++l) {
    const Impl::TreeLink& link = m.tree[l];
    Eigen::Isometry3d& pose = data.link_pose[l];
    pose = data.link_pose[link.parent] * link.origin;
    if (link.movable < 0) continue;
    const Impl::Movable& joint = m.movable[link.movable];
    const double value = joint.multiplier * q[joint.owner] + joint.offset;
    if (joint.prismatic) {
      pose.translation().noalias() += value * (pose.linear() * joint.axis_in_child);
    } else {
      pose.linear() = pose.linear() * Eigen::AngleAxisd(value, joint.axis_in_child).toRotationMatrix();
    }
    data.joint_axis_world[link.movable].noalias() = pose.linear() * joint.axis_in_child;
    data.joint_origin_world[link.movable] = pose.translation();
  }
}

void RobotModel::calcFrameJacobian(const KinematicsData& data, int link, const Eigen::Vector3d& point_world,
                                   Eigen::Ref<Jacobian6> jacobian) const {
  assert(jacobian.cols() == dof());
  jacobian.setZero();
  for (const int k : impl_->supporting[link]) {
    const Impl::Movable& entry = impl_->movable[k];
    const Eigen::Vector3d& axis = data.joint_axis_world[k];
    if (entry.prismatic) {
      jacobian.col(entry.owner).head<3>() += entry.multiplier * axis;
    } else {  // revolute: v = a x (p - o), omega = a
      jacobian.col(entry.owner).head<3>() += entry.multiplier * axis.cross(point_world - data.joint_origin_world[k]);
      jacobian.col(entry.owner).tail<3>() += entry.multiplier * axis;
    }
  }
}

const std::vector<int>& RobotModel::supportingCoordinates(int link) const { return impl_->supporting_coordinates[link]; }

void RobotModel::calcFrameJacobianDerivative(const KinematicsData& data, int link, const Eigen::Vector3d& point_world,
                                             int q_index, Eigen::Ref<Jacobian6> derivative) const {
  assert(derivative.cols() == dof());
  derivative.setZero();
  const std::vector<int>& chain = impl_->supporting[link];  // root first: a proximal joint comes first
  const auto linear = [&](int k) -> Eigen::Vector3d {
    const Eigen::Vector3d& axis = data.joint_axis_world[k];
    return impl_->movable[k].prismatic ? axis : Eigen::Vector3d(axis.cross(point_world - data.joint_origin_world[k]));
  };
  for (std::size_t im = 0; im < chain.size(); ++im) {
    const Impl::Movable& m = impl_->movable[chain[im]];
    if (m.owner != q_index) continue;
    const Eigen::Vector3d& axis_m = data.joint_axis_world[chain[im]];
    for (std::size_t ij = 0; ij < chain.size(); ++ij) {
      const Impl::Movable& j = impl_->movable[chain[ij]];
      const double scale = m.multiplier * j.multiplier;
      auto column = derivative.col(j.owner);
      if (ij >= im) {  // m proximal to or equal j: the rotation about a_m turns column j
        if (m.prismatic) continue;
        column.head<3>() += scale * axis_m.cross(linear(chain[ij]));
        if (!j.prismatic) column.tail<3>() += scale * axis_m.cross(data.joint_axis_world[chain[ij]]);
      } else if (!j.prismatic) {  // j proximal to m: the point moves, a_j stays
        column.head<3>() += scale * data.joint_axis_world[chain[ij]].cross(linear(chain[im]));
      }
    }
  }
}

void RobotModel::calcPointSecondOrder(const KinematicsData& data, int link, const Eigen::Vector3d& point_world,
                                      const Eigen::Vector3d& v, const Eigen::Ref<const Eigen::VectorXd>& w,
                                      Eigen::Ref<Eigen::MatrixXd> hessian_v, Eigen::Ref<Eigen::Matrix3Xd> jacobian_w) const {
  hessian_v.setZero();
  jacobian_w.setZero();
  const std::vector<int>& chain = impl_->supporting[link];  // root first
  const int s = static_cast<int>(chain.size());
  // Per movable of the chain: axis a, point velocity u = a x (p - o) (revolute) or a, and w' = multiplier w_owner.
  for (int i = 0; i < s; ++i) {
    const Impl::Movable& m = impl_->movable[chain[i]];
    const Eigen::Vector3d& a = data.joint_axis_world[chain[i]];
    if (m.prismatic) continue;
    // hessian_v(owner_i, owner_j) += mult_i mult_j v . (a_i x u_j) for j >= i, mirrored
    for (int j = i; j < s; ++j) {
      const Impl::Movable& n = impl_->movable[chain[j]];
      const Eigen::Vector3d& b = data.joint_axis_world[chain[j]];
      const Eigen::Vector3d u = n.prismatic ? b : Eigen::Vector3d(b.cross(point_world - data.joint_origin_world[chain[j]]));
      const double value = m.multiplier * n.multiplier * v.dot(a.cross(u));
      hessian_v(m.owner, n.owner) += value;
      if (j != i) hessian_v(n.owner, m.owner) += value;
    }
  }
  // d(J w)/dtheta_m = a_m x sum_{j >= m} w'_j u_j (m revolute) + (sum_{j < m, revolute} w'_j a_j) x u_m.
  Eigen::Vector3d suffix = Eigen::Vector3d::Zero(), prefix = Eigen::Vector3d::Zero();
  for (int i = s - 1; i >= 0; --i) {  // suffix sums first: jacobian_w gets the first term
    const Impl::Movable& m = impl_->movable[chain[i]];
    const Eigen::Vector3d& a = data.joint_axis_world[chain[i]];
    const Eigen::Vector3d u = m.prismatic ? a : Eigen::Vector3d(a.cross(point_world - data.joint_origin_world[chain[i]]));
    suffix += m.multiplier * w[m.owner] * u;
    if (!m.prismatic) jacobian_w.col(m.owner) += m.multiplier * a.cross(suffix);
  }
  for (int i = 0; i < s; ++i) {
    const Impl::Movable& m = impl_->movable[chain[i]];
    const Eigen::Vector3d& a = data.joint_axis_world[chain[i]];
    const Eigen::Vector3d u = m.prismatic ? a : Eigen::Vector3d(a.cross(point_world - data.joint_origin_world[chain[i]]));
    jacobian_w.col(m.owner) += m.multiplier * prefix.cross(u);
    if (!m.prismatic) prefix += m.multiplier * w[m.owner] * a;
  }
}

void RobotModel::calcAngularSecondOrder(const KinematicsData& data, int link, const Eigen::Vector3d& v,
                                        const Eigen::Ref<const Eigen::VectorXd>& w, Eigen::Ref<Eigen::MatrixXd> hessian_v,
                                        Eigen::Ref<Eigen::Matrix3Xd> jacobian_w) const {
  hessian_v.setZero();
  jacobian_w.setZero();
  const std::vector<int>& chain = impl_->supporting[link];
  const int s = static_cast<int>(chain.size());
  Eigen::Vector3d suffix = Eigen::Vector3d::Zero();  // sum over the revolute j distal to m of w'_j a_j
  for (int i = s - 1; i >= 0; --i) {
    const Impl::Movable& m = impl_->movable[chain[i]];
    if (m.prismatic) continue;
    const Eigen::Vector3d& a = data.joint_axis_world[chain[i]];
    jacobian_w.col(m.owner) += m.multiplier * a.cross(suffix);
    for (int j = i + 1; j < s; ++j) {  // (d omega_j / dtheta_m) . v into hessian_v(owner_j, owner_m)
      const Impl::Movable& n = impl_->movable[chain[j]];
      if (n.prismatic) continue;
      hessian_v(n.owner, m.owner) += m.multiplier * n.multiplier * v.dot(a.cross(data.joint_axis_world[chain[j]]));
    }
    suffix += m.multiplier * w[m.owner] * a;
  }
}

void RobotModel::calcPointJacobian(const KinematicsData& data, int link, const Eigen::Vector3d& point_world,
                                   Eigen::Ref<Eigen::Matrix3Xd> jacobian) const {
  assert(jacobian.cols() == dof());
  jacobian.setZero();
  for (const int k : impl_->supporting[link]) {
    const Impl::Movable& entry = impl_->movable[k];
    const Eigen::Vector3d& axis = data.joint_axis_world[k];
    if (entry.prismatic)
      jacobian.col(entry.owner) += entry.multiplier * axis;
    else
      jacobian.col(entry.owner) += entry.multiplier * axis.cross(point_world - data.joint_origin_world[k]);
  }
}

void RobotModel::addProjectedPointJacobian(const KinematicsData& data, int link, const Eigen::Vector3d& point_world,
                                           const Eigen::Vector3d& direction, double scale,
                                           Eigen::Ref<Eigen::VectorXd, 0, Eigen::InnerStride<>> row) const {
  for (const int k : impl_->supporting[link]) {
    const Impl::Movable& entry = impl_->movable[k];
    const Eigen::Vector3d& axis = data.joint_axis_world[k];
    // v . (a x r) = a . (r x v)
    const double projected = entry.prismatic ? direction.dot(axis)
                                             : axis.dot((point_world - data.joint_origin_world[k]).cross(direction));
    row[entry.owner] += scale * entry.multiplier * projected;
  }
}

Eigen::Vector3d RobotModel::calcCenterOfMass(const KinematicsData& data) const {
  const RobotDescription& d = impl_->description;
  if (impl_->total_mass <= 0.0) return data.link_pose[0].translation();
  Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
  for (std::size_t l = 0; l < d.links.size(); ++l)
    if (d.links[l].has_inertial) weighted += d.links[l].mass * (data.link_pose[l] * d.links[l].com);
  return weighted / impl_->total_mass;
}

}  // namespace rhomp::robot
