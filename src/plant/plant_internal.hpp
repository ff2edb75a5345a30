#pragma once
/// @file
/// Shared by the plant implementations (not part of the plant's interface).

#include <memory>
#include <string>

#include <Eigen/Core>

#include "plant/plant.hpp"

namespace rhomp::plant::internal {

/// Throws std::invalid_argument "<what>: ..." unless `q` has dof() finite values (names the joint).
void checkJointVector(const robot::RobotModel& robot, const Eigen::Ref<const Eigen::VectorXd>& q, const char* what);
/// Throws std::invalid_argument unless dt is finite and > 0.
void checkStep(double dt);
/// max_i of how far q_i lies outside the robot's limits (0 inside).
double calcLimitViolation(const robot::RobotModel& robot, const Eigen::VectorXd& q);

std::unique_ptr<Plant> makeKinematicPlant(const robot::RobotModel& robot);
std::unique_ptr<Plant> makeDynamicPlant(const robot::RobotModel& robot, const PlantSettings& settings);

}  // namespace rhomp::plant::internal
