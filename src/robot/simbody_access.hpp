#pragma once
/// @file
/// The Simbody side of a RobotModel, for the layers that need the multibody system itself (the
/// dynamics plant, and tests that cross-check against Simbody). Includes Simbody.h: keep it out
/// of widely included headers.

#include <vector>

#include <Simbody.h>

#include "robot/robot_model.hpp"

namespace rhomp::robot {

struct RobotModel::Impl {
  RobotDescription description;
  Eigen::Isometry3d base_pose = Eigen::Isometry3d::Identity();

  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  SimTK::GeneralForceSubsystem forces{system};
  std::vector<SimTK::MobilizedBodyIndex> link_body;  ///< per link

  /// Movable joints (mimic ones included), in description order.
  struct Movable {
    int joint = -1;                 ///< index into description.joints
    int child_link = -1;
    bool prismatic = false;
    Eigen::Vector3d axis_in_child;  ///< unit axis in the child link frame
    int owner = -1;                 ///< independent coordinate that drives it
    double multiplier = 1.0;        ///< q_this = multiplier * q_owner + offset
    double offset = 0.0;
    SimTK::QIndex q_index;
  };
  std::vector<Movable> movable;

  /// The tree for rhomp's own kinematics, per link (parent before child).
  struct TreeLink {
    int parent = -1;                    ///< -1 for the root
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  ///< parent frame -> joint frame
    int movable = -1;                   ///< index into `movable`, -1 for fixed joints and the root
  };
  std::vector<TreeLink> tree;

  std::vector<int> independent;     ///< q index -> movable index
  std::vector<std::string> joint_names;
  Eigen::VectorXd lower, upper, velocity, effort;
  std::vector<std::vector<int>> supporting;  ///< per link: movable indices from the root
  std::vector<int> rigid_group;
  double total_mass = 0.0;
  SimTK::State default_state;
};

/// A Simbody state of the robot's system at configuration q (mimic joints set from their
/// masters), realized to Position.
SimTK::State simbodyStateAt(const RobotModel& robot, const Eigen::Ref<const Eigen::VectorXd>& q);

}  // namespace rhomp::robot
