// Uses installed rhomp as a library: forward kinematics of the humanoid, then 100 steps of the
// candy scenario's controller (reactive mode, the hand seen at a fixed place, the commands
// executed exactly). Argument: rhomp's data folder (share/rhomp of the prefix).
#include <iostream>

#include "common/input_error.hpp"
#include "robot/robot_model.hpp"
#include "run/controller.hpp"
#include "scenario/scenario.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: outside DATA_DIR\n";
    return 2;
  }
  const std::string data = argv[1];
  try {
    const rhomp::robot::RobotModel robot = rhomp::robot::RobotModel::fromUrdfFile(data + "/models/robots/humanoid/humanoid.urdf");
    rhomp::robot::KinematicsData kinematics = robot.createData();
    robot.calcKinematics(kinematics, Eigen::VectorXd::Zero(robot.dof()));
    const int hand = robot.linkIndex("r_hand_link");
    std::cout << "dof " << robot.dof() << ", r_hand_link at " << robot.linkPose(kinematics, hand).translation().transpose() << "\n";

    const rhomp::scenario::Scenario scenario = rhomp::scenario::loadScenario(data + "/models/scenarios/candy.yaml");
    rhomp::run::Controller controller(scenario, {rhomp::run::RunMode::Reactive});
    Eigen::VectorXd q = scenario.initial_q;
    for (int k = 0; k < 100; ++k) q = controller.step(k * scenario.dt, q, Eigen::Vector3d(1.4, -0.8, 1.0)).q;
    std::cout << "after 100 controller steps: |q - q_0| = " << (q - scenario.initial_q).norm() << ", risk "
              << controller.risk() << "\n";
    return q.allFinite() && controller.steps() == 100 ? 0 : 1;
  } catch (const rhomp::InputError& error) {
    std::cerr << "outside: " << error.what() << "\n";
    return 1;
  }
}
