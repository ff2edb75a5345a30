// Uses installed rhomp as a library: forward kinematics of the humanoid, then 100 control steps
// of the candy scenario's MP layer. Argument: rhomp's data folder (share/rhomp of the prefix).
#include <iostream>

#include "common/input_error.hpp"
#include "predict/kinematic_simulator.hpp"
#include "robot/robot_model.hpp"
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
    rhomp::predict::SimulatorWorkspace workspace = scenario.simulator->createWorkspace();
    rhomp::predict::SimulationState state = scenario.simulator->initialState(scenario.initial_q, workspace);
    for (int k = 0; k < 100; ++k) scenario.simulator->step(state, 0.0, workspace);
    std::cout << "after 100 steps (t = " << state.t << " s): |q - q_0| = " << (state.q - scenario.initial_q).norm() << "\n";
    return state.q.allFinite() && state.t > 2.4 ? 0 : 1;
  } catch (const rhomp::InputError& error) {
    std::cerr << "outside: " << error.what() << "\n";
    return 1;
  }
}
