#pragma once
/// @file
/// The inside of a RobotModel: the kinematic tree (no Simbody here; see simbody_access.hpp for
/// the physical model). For the robot layer and its tests.

#include <memory>
#include <string>
#include <vector>

#include "robot/robot_model.hpp"

namespace rhomp::robot {

struct SimbodySystem;
struct SimbodySystemDeleter {
  void operator()(SimbodySystem* system) const;
};

struct RobotModel::Impl {
  RobotDescription description;
  Eigen::Isometry3d base_pose = Eigen::Isometry3d::Identity();

  /// Movable joints (mimic ones included), in description order.
  struct Movable {
    int joint = -1;                 ///< index into description.joints
    int child_link = -1;
    bool prismatic = false;
    Eigen::Vector3d axis_in_child;  ///< unit axis in the child link frame
    int owner = -1;                 ///< independent coordinate that drives it
    double multiplier = 1.0;        ///< q_this = multiplier * q_owner + offset
    double offset = 0.0;
  };
  std::vector<Movable> movable;

  /// Per link (parent before child): T_link = T_parent * origin * motion(q).
  struct TreeLink {
    int parent = -1;                ///< -1 for the root
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  ///< parent frame -> joint frame
    int movable = -1;               ///< index into `movable`, -1 for fixed joints and the root
  };
  std::vector<TreeLink> tree;

  std::vector<int> independent;     ///< q index -> movable index
  std::vector<std::string> joint_names;
  Eigen::VectorXd lower, upper, velocity, effort;
  std::vector<std::vector<int>> supporting;  ///< per link: movable indices from the root
  std::vector<std::vector<int>> supporting_coordinates;  ///< per link: the owners of `supporting`, sorted, unique
  std::vector<int> rigid_group;
  double total_mass = 0.0;

  std::unique_ptr<SimbodySystem, SimbodySystemDeleter> simbody;
};

/// Builds the Simbody system of a model whose tree is complete; appends warnings (invalid
/// inertias) to impl.description.warnings.
std::unique_ptr<SimbodySystem, SimbodySystemDeleter> buildSimbodySystem(RobotModel::Impl& impl);

}  // namespace rhomp::robot
