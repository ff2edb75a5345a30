/// @file
/// Self pairs that cannot come within a distance anywhere in the joint ranges (CollisionModel::
/// pruneOverJointRanges), certified by a Lipschitz bound over a grid of the joints that move them.
///
/// The pose of shape b relative to shape a depends only on the movable joints J on the tree path
/// between their links. Turning joint j in J by dq moves the shape s on j's side of the path
/// (rigidly, about j's axis) by at most r_j |dq|, with
///   r_j = sum_k |t_k| + |c_s| + R_s
/// (t_k the origins of the joints from j down to the shape's link, plus the travel of the prismatic
/// ones among them, c_s the centre of its bounding sphere in that link, R_s its radius; r_j = 1 for
/// a prismatic joint), whatever the other joints.
/// The distance of two sets changes by at most how far either moves, so over a cell of joint
/// half-widths w_j around q_c:  d(q) >= d(q_c) - sum_j r_j w_j.  A pair is left out when this bound
/// exceeds `beyond` on every cell of a grid over the joints' ranges (a cell that fails is split once
/// more). Pairs moved by more than kMaxJoints joints, or by a mimic joint, are kept.

#include <algorithm>
#include <cmath>
#include <vector>

#include "robot/collision_model.hpp"
#include "robot/robot_model.hpp"

namespace rhomp::robot {

namespace {

constexpr int kMaxJoints = 3;

struct PathJoint {
  int q = -1;          ///< index into q
  double rate = 0.0;   ///< r_j [m/rad or m/m]
  double lower = 0.0, upper = 0.0;
};

/// Joints from `link` up to the root, nearest first (indices into RobotDescription::joints).
std::vector<int> jointsToRoot(const RobotDescription& description, int link) {
  std::vector<int> joints;
  for (int j = description.links[link].parent_joint; j >= 0; j = description.links[description.joints[j].parent_link].parent_joint)
    joints.push_back(j);
  return joints;
}

/// The movable joints between two shapes' links with their rates; false if a mimic joint moves them.
/// `q_of`: the q index of each RobotDescription joint (-1: fixed or mimic).
bool pathJoints(const RobotModel& robot, const std::vector<int>& q_of, const CollisionShape& a, const CollisionShape& b,
                std::vector<PathJoint>& out) {
  const RobotDescription& description = robot.description();
  std::vector<int> up_a = jointsToRoot(description, a.link), up_b = jointsToRoot(description, b.link);
  // Drop the common part (from the common ancestor up to the root).
  while (!up_a.empty() && !up_b.empty() && up_a.back() == up_b.back()) {
    up_a.pop_back();
    up_b.pop_back();
  }
  out.clear();
  for (const auto& [branch, shape] : {std::pair{&up_a, &a}, std::pair{&up_b, &b}}) {
    // Walking up from the shape: the lever grows by each joint origin passed.
    double lever = (shape->origin * shape->bound_center).norm() + shape->bound_radius;
    for (const int j : *branch) {
      const JointDescription& joint = description.joints[j];
      if (joint.type != JointType::Fixed) {
        if (joint.mimic) return false;
        PathJoint path;
        path.q = q_of[j];
        path.rate = joint.type == JointType::Prismatic ? 1.0 : lever;
        const bool bounded = std::isfinite(joint.lower) && std::isfinite(joint.upper);
        if (!bounded && joint.type == JointType::Prismatic) return false;
        path.lower = bounded ? joint.lower : -M_PI;  // continuous: one turn
        path.upper = bounded ? joint.upper : M_PI;
        if (path.q < 0 || !(path.upper >= path.lower)) return false;
        out.push_back(path);
      }
      lever += joint.origin.translation().norm();
      if (joint.type == JointType::Prismatic) lever += std::max(std::abs(joint.lower), std::abs(joint.upper));
    }
  }
  return true;
}

}  // namespace

void CollisionModel::pruneOverJointRanges(double beyond, const Eigen::VectorXd& home) {
  const RobotModel& robot = *robot_;
  if (home.size() != robot.dof() || !home.allFinite()) return;  // buildPairs has checked it when it is used
  KinematicsData kinematics = robot.createData();
  CollisionData data = createData();
  std::vector<PathJoint> joints;
  std::vector<int> q_of(robot.description().joints.size(), -1);
  for (int j = 0; j < robot.dof(); ++j) q_of[robot.jointDescriptionIndex(j)] = j;
  Eigen::VectorXd q = home;
  // Is the bound above `beyond` on the box centre +- half (one entry per path joint)?
  auto cellClear = [&](const std::vector<double>& centre, const std::vector<double>& half, int p) {
    double slack = 0.0;
    for (std::size_t j = 0; j < joints.size(); ++j) {
      q[joints[j].q] = centre[j];
      slack += joints[j].rate * half[j];
    }
    robot.calcKinematics(kinematics, q);
    calcShapePoses(kinematics, data);
    calcPairDistanceBeyond(p, data, beyond + slack);
    return data.pair[p].distance - slack > beyond;
  };
  // Every cell of an n-joint grid of `cells` per joint over [lower, upper] (or over a parent cell).
  auto gridClear = [&](const std::vector<double>& lower, const std::vector<double>& upper, int cells, int p) {
    const std::size_t n = joints.size();
    std::vector<int> index(n, 0);
    std::vector<double> centre(n), half(n);
    for (std::size_t j = 0; j < n; ++j) half[j] = 0.5 * (upper[j] - lower[j]) / cells;
    while (true) {
      for (std::size_t j = 0; j < n; ++j) centre[j] = lower[j] + (2 * index[j] + 1) * half[j];
      if (!cellClear(centre, half, p)) {
        // Split the failing cell once: 3 per joint.
        std::vector<double> sub_half(n), sub_centre(n);
        for (std::size_t j = 0; j < n; ++j) sub_half[j] = half[j] / 3.0;
        std::vector<int> sub(n, 0);
        while (true) {
          for (std::size_t j = 0; j < n; ++j) sub_centre[j] = centre[j] - half[j] + (2 * sub[j] + 1) * sub_half[j];
          if (!cellClear(sub_centre, sub_half, p)) return false;
          std::size_t j = 0;
          while (j < n && ++sub[j] == 3) sub[j++] = 0;
          if (j == n) break;
        }
      }
      std::size_t j = 0;
      while (j < n && ++index[j] == cells) index[j++] = 0;
      if (j == n) return true;
    }
  };
  std::vector<CollisionPair> kept;
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    const CollisionShape& a = shapes_[pairs_[p].a];
    const CollisionShape& b = shapes_[pairs_[p].b];
    bool prunable = a.link >= 0 && b.link >= 0 && pathJoints(robot, q_of, a, b, joints) && !joints.empty() &&
                    static_cast<int>(joints.size()) <= kMaxJoints;
    q = home;
    if (prunable) {  // not if it is within `beyond` at home already (the usual case of pairs that matter)
      robot.calcKinematics(kinematics, q);
      calcShapePoses(kinematics, data);
      calcPairDistanceBeyond(static_cast<int>(p), data, beyond);
      prunable = !data.pair[p].exact || data.pair[p].distance > beyond;
    }
    if (prunable) {
      std::vector<double> lower, upper;
      for (const PathJoint& joint : joints) {
        lower.push_back(joint.lower);
        upper.push_back(joint.upper);
      }
      constexpr int kCells[kMaxJoints + 1] = {1, 24, 8, 4};  // per joint, by the number of joints
      prunable = gridClear(lower, upper, kCells[joints.size()], static_cast<int>(p));
    }
    if (!prunable) kept.push_back(pairs_[p]);
  }
  num_pruned_pairs_ = static_cast<int>(pairs_.size() - kept.size());
  pairs_ = std::move(kept);
}

}  // namespace rhomp::robot
