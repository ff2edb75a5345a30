#pragma once
/// @file
/// The Simbody side of a RobotModel, for the layers that need the multibody system itself (the
/// dynamics plant, and tests that cross-check against Simbody). Includes Simbody.h: keep it out
/// of widely included headers.

#include <vector>

#include <Simbody.h>

#include "robot/robot_model.hpp"

namespace rhomp::robot {

struct KinematicsData::SimbodyState {
  SimTK::State state;
};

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

  std::vector<int> independent;     ///< q index -> movable index
  std::vector<std::string> joint_names;
  Eigen::VectorXd lower, upper, velocity, effort;
  std::vector<std::vector<int>> supporting;  ///< per link: movable indices from the root
  std::vector<int> rigid_group;
  double total_mass = 0.0;
  SimTK::State default_state;
};

}  // namespace rhomp::robot
