#pragma once
/// @file
/// The Simbody side of a RobotModel: the multibody system with masses, inertias and gravity, for
/// the layers that need physics (the dynamics plant) and for tests that cross-check the
/// kinematics. Includes Simbody.h: keep it out of widely included headers, and link the target
/// rhomp_simbody (Debian's Simbody is built without NDEBUG; see cmake/RhompDependencies.cmake).

#include <vector>

#include <Simbody.h>

#include "robot/robot_model.hpp"

namespace rhomp::robot {

/// The root link is welded to Ground at the base pose; one mobilized body per link: Pin for
/// revolute and continuous joints, Slider for prismatic ones, Weld for fixed ones; a mimic joint's
/// coordinate is coupled to its master by a Constraint::CoordinateCoupler. Links without
/// <inertial> get 1e-6 kg; physically invalid inertias a sphere of equal trace. Gravity is
/// 9.81 m/s^2 along -z of the world; there is no joint damping or friction.
struct SimbodySystem {
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  SimTK::GeneralForceSubsystem forces{system};
  /// Joint torques (forces for prismatic joints) held in each State, zero by default: the input
  /// of the dynamics plant. The system stays immutable; each plant's State carries its own.
  SimTK::Force::DiscreteForces joint_forces{forces, matter};
  std::vector<SimTK::MobilizedBodyIndex> link_body;  ///< per link
  std::vector<SimTK::QIndex> movable_q;              ///< per movable joint (mimic ones included)
  std::vector<SimTK::UIndex> movable_u;              ///< likewise
  SimTK::State default_state;                        ///< realized to Model
};

const SimbodySystem& simbodySystem(const RobotModel& robot);

/// A state of the robot's system at configuration q (mimic joints set from their masters),
/// realized to Position.
SimTK::State simbodyStateAt(const RobotModel& robot, const Eigen::Ref<const Eigen::VectorXd>& q);

}  // namespace rhomp::robot
