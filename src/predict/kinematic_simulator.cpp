#include "predict/kinematic_simulator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/fault_injection.hpp"
#include "common/input_error.hpp"

namespace rhomp::predict {

KinematicSimulator::KinematicSimulator(const robot::RobotModel& robot, const robot::CollisionModel& collision,
                                       const motion::MotionModel& motion, const control::Rmrc& rmrc,
                                       const ode::IntegratorSettings& integrator, std::vector<Graspable> graspables, double dt)
    : robot_(robot), collision_(collision), motion_(motion), rmrc_(rmrc), integrator_settings_(integrator),
      graspables_(std::move(graspables)), dt_(dt) {
  if (!(dt > 0.0)) throw InputError("simulator: dt must be positive, got " + std::to_string(dt));
}

SimulatorWorkspace KinematicSimulator::createWorkspace() const {
  return SimulatorWorkspace{robot_.createData(),
                            collision_.createData(),
                            motion_.createData(),
                            rmrc_.createData(),
                            ode::makeIntegrator(integrator_settings_, motion_.stateDimension()),
                            Eigen::VectorXd::Zero(robot_.dof()),
                            {}};
}

SimulationState KinematicSimulator::initialState(const Eigen::VectorXd& q, SimulatorWorkspace& ws) const {
  SimulationState state;
  state.q = q;
  for (const robot::EnvironmentObject& object : collision_.environment()) state.world.object_pose.push_back(object.pose);
  state.world.grasped.assign(state.world.object_pose.size(), false);
  state.world.carried_by.assign(state.world.object_pose.size(), -1);
  state.grasp_offset.assign(state.world.object_pose.size(), Eigen::Isometry3d::Identity());
  robot_.calcKinematics(ws.kinematics, q);
  const motion::TaskContext context{robot_, ws.kinematics, state.world.object_pose, state.world.carried_by};
  state.motion = motion_.initialState(context, state.world, ws.motion);
  return state;
}

void KinematicSimulator::evaluate(const SimulationState& state, double risk, SimulatorWorkspace& ws) const {
  robot_.calcKinematics(ws.kinematics, state.q);
  const motion::TaskContext context{robot_, ws.kinematics, state.world.object_pose, state.world.carried_by};
  motion_.calcSignals(context, state.world, state.motion, risk, ws.motion);
  motion_.calcActivations(state.motion, ws.motion);
}

void KinematicSimulator::advanceMotion(SimulationState& state, double risk, SimulatorWorkspace& ws) const {
  robot_.calcKinematics(ws.kinematics, state.q);
  motion::placeObjects(state.world, ws.collision);
  const motion::TaskContext context{robot_, ws.kinematics, state.world.object_pose, state.world.carried_by};
  motion_.calcSignals(context, state.world, state.motion, risk, ws.motion);
  motion::HierarchyDynamics dynamics(motion_, ws.motion);
  if (state.t >= fault_injection::faults().integrator_fails_at)
    throw ode::IntegrationError("injected integrator failure (fault injection)");
  ws.last_advance = ws.integrator->advance(dynamics, state.t, dt_, state.motion);
  motion_.calcActivations(state.motion, ws.motion);
}

void KinematicSimulator::startJoinBlend(SimulationState& state, int steps) {
  state.join_step = 0;
  state.join_steps = steps;
  if (state.last_step.size() != state.q.size()) state.last_step = Eigen::VectorXd::Zero(state.q.size());
}

void KinematicSimulator::beginObjectSteps(SimulationState& state) {
  const std::vector<Eigen::Isometry3d>& pose = state.world.object_pose;
  state.object_step.resize(pose.size());
  for (std::size_t o = 0; o < pose.size(); ++o) state.object_step[o] = -pose[o].translation();
}

void KinematicSimulator::endObjectSteps(SimulationState& state) {
  for (std::size_t o = 0; o < state.object_step.size(); ++o) state.object_step[o] += state.world.object_pose[o].translation();
}

double KinematicSimulator::worldRisk(const SimulationState& state) const {
  if (!predictsRisk()) return 0.0;
  const motion::WorldState& world = state.world;
  const auto hand = static_cast<std::size_t>(world_risk_.hand_object);
  const Eigen::Vector3d hand_position = world.object_pose[hand].translation();
  const bool hand_moves = hand < world.object_velocity.size() && hand < world.object_motion_time.size();
  const Eigen::Vector3d hand_velocity = hand_moves ? world.object_velocity[hand] : Eigen::Vector3d::Zero();
  const double motion_time = hand_moves ? world.object_motion_time[hand] : 0.0;
  if (motion_time < 0.0) return 0.0;  // not tracked yet: no hand, as risk::HandRisk
  double closest = std::numeric_limits<double>::infinity();
  for (const int object : world_risk_.protected_objects) {  // eq. 12 over t = 1 .. T_rho, as risk::HandRisk
    const auto o = static_cast<std::size_t>(object);
    const Eigen::Vector3d position = world.object_pose[o].translation();
    const Eigen::Vector3d step = o < state.object_step.size() ? state.object_step[o] : Eigen::Vector3d::Zero();
    for (int k = 1; k <= world_risk_.horizon_steps; ++k) {
      const Eigen::Vector3d hand_k = hand_position + std::min(k * dt_, motion_time) * hand_velocity;
      closest = std::min(closest, (position + k * step - hand_k).norm());
    }
  }
  return std::isfinite(closest) ? risk::riskAtDistance(closest, world_risk_.params) : 0.0;
}

void KinematicSimulator::step(SimulationState& state, double risk, SimulatorWorkspace& ws) const {
  // Sec. II-C: the CTRNN and MPs (eq. 1, 4-10) over dt, then the RMRC step of eq. 2-3.
  beginObjectSteps(state);
  advanceMotion(state, risk, ws);
  rmrc_.calcStep(motion_, ws.motion, state.motion, ws.kinematics, ws.collision, dt_, ws.rmrc);
  rmrc_.applyStep(state.q, ws.rmrc, ws.next_q);
  if (state.join_step < state.join_steps) {
    if (state.join_step == 0) state.join_offset = state.last_step - (ws.next_q - state.q);
    ws.next_q += (1.0 - static_cast<double>(state.join_step) / state.join_steps) * state.join_offset;
    ++state.join_step;
  }
  state.last_step = ws.next_q - state.q;
  state.q = ws.next_q;
  state.t += dt_;
  moveObjects(state);
  robot_.calcKinematics(ws.kinematics, state.q);
  updateGrasps(state, ws.kinematics, ws.motion);
  endObjectSteps(state);
}

void KinematicSimulator::stepTo(SimulationState& state, double risk, const Eigen::Ref<const Eigen::VectorXd>& next_q,
                                SimulatorWorkspace& ws) const {
  beginObjectSteps(state);
  advanceMotion(state, risk, ws);
  state.last_step = next_q - state.q;
  state.join_steps = 0;
  state.q = next_q;
  state.t += dt_;
  moveObjects(state);
  robot_.calcKinematics(ws.kinematics, state.q);
  updateGrasps(state, ws.kinematics, ws.motion);
  endObjectSteps(state);
}

void KinematicSimulator::moveObjects(SimulationState& state) const {
  motion::WorldState& world = state.world;
  for (std::size_t o = 0; o < world.object_velocity.size() && o < world.object_motion_time.size(); ++o) {
    const double time = std::min(dt_, world.object_motion_time[o]);
    if (!(time > 0.0) || world.carried_by[o] >= 0) continue;
    world.object_pose[o].translation() += time * world.object_velocity[o];
    world.object_motion_time[o] -= time;
  }
}

void KinematicSimulator::setJointPositions(SimulationState& state, const Eigen::Ref<const Eigen::VectorXd>& q,
                                           SimulatorWorkspace& ws) const {
  state.q = q;
  robot_.calcKinematics(ws.kinematics, state.q);
  updateGrasps(state, ws.kinematics, ws.motion);
}

void KinematicSimulator::updateGrasps(SimulationState& state, const robot::KinematicsData& kinematics,
                                      const motion::MotionData& signals) const {
  for (const Graspable& g : graspables_) {
    const Eigen::Isometry3d& hand = kinematics.link_pose[g.hand_link];
    Eigen::Isometry3d& object = state.world.object_pose[g.object];
    bool closed = false, open = false;
    if (g.grasp_joints.empty()) {  // attachment, commanded by MPs
      closed = signals.mp_activation[static_cast<std::size_t>(g.attach_mp)] > 0.5;
      open = signals.mp_activation[static_cast<std::size_t>(g.release_mp)] > 0.5;
    } else {
      double largest = -1e300, mean = 0.0;
      for (const int j : g.grasp_joints) {
        largest = std::max(largest, state.q[j]);
        mean += state.q[j] / static_cast<double>(g.grasp_joints.size());
      }
      closed = largest < g.closed_below;
      open = mean > g.open_above;
    }
    if (state.world.grasped[g.object]) {
      if (state.world.carried_by[g.object] != g.hand_link) continue;  // held by another hand
      if (open) {
        state.world.grasped[g.object] = false;  // released: stays where it is
        state.world.carried_by[g.object] = -1;
      } else {
        object = hand * state.grasp_offset[g.object];
      }
    } else if (closed && !open && (hand * g.grasp_point - object * g.object_point).norm() < g.attach_distance) {
      state.world.grasped[g.object] = true;
      state.world.carried_by[g.object] = g.hand_link;
      state.grasp_offset[g.object] = hand.inverse() * object;
    }
  }
}

Prediction KinematicSimulator::predict(const SimulationState& start, int steps, double held_risk, SimulatorWorkspace& ws) const {
  Prediction prediction;
  prediction.q.resize(robot_.dof(), steps);
  prediction.activation.resize(static_cast<Eigen::Index>(motion_.mps().size()), steps);
  prediction.object_position.assign(start.world.object_pose.size(), Eigen::Matrix3Xd(3, steps));
  for (std::size_t i = 0; i < motion_.mps().size(); ++i)
    prediction.offset.emplace_back(motion_.mpDimension(static_cast<int>(i)), steps);
  SimulationState state = start;
  prediction.states.reserve(steps);
  prediction.commands.reserve(steps);
  prediction.join_offset = Eigen::MatrixXd::Zero(robot_.dof(), steps);
  prediction.join_steps = std::max(0, start.join_steps - start.join_step);
  prediction.risk.resize(steps);
  for (int t = 0; t < steps; ++t) {
    prediction.states.push_back(state);
    prediction.q.col(t) = state.q;
    for (std::size_t o = 0; o < state.world.object_pose.size(); ++o)
      prediction.object_position[o].col(t) = state.world.object_pose[o].translation();
    const bool blending = state.join_step < state.join_steps;
    prediction.risk(t) = predictStep(state, held_risk, ws);  // q_{t+1} = f(q_t, a_t): a_t and e(q_t) are this step's
    if (blending) prediction.join_offset.col(t) = state.last_step - ws.rmrc.step;
    prediction.commands.push_back(state.motion);
    for (std::size_t i = 0; i < motion_.mps().size(); ++i) {
      prediction.activation(static_cast<Eigen::Index>(i), t) = ws.motion.mp_activation[i];
      prediction.offset[i].col(t) = ws.motion.offset[i];
    }
  }
  prediction.final_state = std::move(state);
  return prediction;
}

}  // namespace rhomp::predict
