#include "stiffness/replay.hpp"

#include <chrono>
#include <cmath>
#include <map>

#include "common/input_error.hpp"
#include "common/stopwatch.hpp"
#include "scenario/hand_sensor.hpp"
#include "scenario/scenario.hpp"

namespace rhomp::validation {

KinematicRecord recordKinematicRun(const scenario::Scenario& sc, int steps) {
  const predict::KinematicSimulator& simulator = *sc.simulator;
  const robot::RobotModel& robot = *sc.robot;
  KinematicRecord record;
  record.dt = sc.dt;
  record.kinematics.reserve(static_cast<std::size_t>(steps));
  record.world.reserve(static_cast<std::size_t>(steps));
  record.risk.reserve(static_cast<std::size_t>(steps));
  record.activation.resize(static_cast<Eigen::Index>(sc.motion->mps().size()), steps);

  // As run/closed_loop_run.cpp in reactive mode on the kinematic plant (the same HandSensor).
  predict::SimulatorWorkspace workspace = simulator.createWorkspace();
  predict::SimulationState state = simulator.initialState(sc.initial_q, workspace);
  scenario::HandSensor hand(sc);
  robot::KinematicsData kinematics = robot.createData();
  for (int k = 0; k < steps; ++k) {
    const double t = k * sc.dt;
    const double rho = hand.sense(t, state.world);
    robot.calcKinematics(kinematics, state.q);
    record.kinematics.push_back(kinematics);
    record.world.push_back(state.world);
    record.risk.push_back(rho);
    simulator.step(state, rho, workspace);
    for (std::size_t i = 0; i < sc.motion->mps().size(); ++i)
      record.activation(static_cast<Eigen::Index>(i), k) = workspace.motion.mp_activation[i];
  }
  return record;
}

bool Replay::advance(ode::Integrator& integrator, ode::OdeSystem& system, double t, double dt, Eigen::Ref<Eigen::VectorXd> y) {
  const auto started = std::chrono::steady_clock::now();
  try {
    const ode::AdvanceStats advanced = integrator.advance(system, t, dt, y);
    stats.steps += advanced.steps;
    stats.rhs_evaluations += advanced.rhs_evaluations;
    stats.jacobian_evaluations += advanced.jacobian_evaluations;
  } catch (const ode::IntegrationError& error) {
    failed = true;
    message = error.what();
    non_finite = message.find("non-finite") != std::string::npos;
  }
  time_ms += millisecondsSince(started);
  return !failed;
}

std::unique_ptr<motion::MotionModel> withNeuronParams(const motion::MotionModel& model, const motion::NeuronParams& params) {
  return std::make_unique<motion::MotionModel>(model.mps(), model.skills(), model.neurons(), model.root(), params, model.dof());
}

std::string defaultNetworkSkill(const motion::MotionModel& model) {
  std::string best;
  int most = 0;
  for (int s = 0; s < static_cast<int>(model.skills().size()); ++s) {
    if (s == model.root()) continue;
    int count = 0;
    bool only_mps = true;
    for (const motion::Neuron& n : model.neurons())
      if (n.parent == s) ++count, only_mps &= n.child.kind == motion::NodeRef::Kind::Mp;
    if (only_mps && count > most) most = count, best = model.skills()[s].name;
  }
  return best;
}

std::unique_ptr<motion::MotionModel> subNetwork(const motion::MotionModel& model, const std::string& name) {
  using motion::NodeRef;
  const int top = model.findSkill(name);
  if (top < 0) throw InputError("--network-skill: no skill named '" + name + "' in the scenario");
  if (top == model.root()) throw InputError("--network-skill: '" + name + "' is the root skill (that is the full hierarchy)");
  // Skills reachable from `top`, in discovery order (top first: the new root).
  std::vector<int> skills{top};
  std::map<int, int> skill_index{{top, 0}}, mp_index, neuron_index;
  std::vector<int> mps, neurons;
  for (std::size_t i = 0; i < skills.size(); ++i)
    for (int e = 0; e < model.numNeurons(); ++e) {
      const motion::Neuron& n = model.neurons()[e];
      if (n.parent != skills[i]) continue;
      neuron_index.emplace(e, static_cast<int>(neurons.size()));
      neurons.push_back(e);
      if (n.child.kind == NodeRef::Kind::Skill && !skill_index.count(n.child.index)) {
        skill_index.emplace(n.child.index, static_cast<int>(skills.size()));
        skills.push_back(n.child.index);
      } else if (n.child.kind == NodeRef::Kind::Mp && !mp_index.count(n.child.index)) {
        mp_index.emplace(n.child.index, static_cast<int>(mps.size()));
        mps.push_back(n.child.index);
      }
    }
  auto map = [&](const NodeRef& ref) -> NodeRef {
    const auto& index = ref.kind == NodeRef::Kind::Mp ? mp_index : skill_index;
    const auto found = index.find(ref.index);
    if (found == index.end()) {
      const std::string node = ref.kind == NodeRef::Kind::Mp ? model.mps()[ref.index].name : model.skills()[ref.index].name;
      throw InputError("--network-skill '" + name + "': a goal distance refers to '" + node + "', which is outside its network");
    }
    return {ref.kind, found->second};
  };
  std::vector<motion::MovementPrimitive> new_mps;
  for (const int i : mps) new_mps.push_back(model.mps()[i]);
  std::vector<motion::Skill> new_skills;
  for (const int s : skills) {
    motion::Skill skill = model.skills()[s];
    if (skill.goal_neuron >= 0) skill.goal_neuron = neuron_index.at(skill.goal_neuron);
    new_skills.push_back(std::move(skill));
  }
  std::vector<motion::Neuron> new_neurons;
  for (const int e : neurons) {
    motion::Neuron n = model.neurons()[e];
    n.parent = skill_index.at(n.parent);
    n.child = map(n.child);
    for (auto& [k, w] : n.inhibition) k = neuron_index.at(k);  // siblings: inside the network
    for (auto& [node, w] : n.goal_distance) node = map(node);
    new_neurons.push_back(std::move(n));
  }
  return std::make_unique<motion::MotionModel>(std::move(new_mps), std::move(new_skills), std::move(new_neurons), 0, model.params(),
                                               model.dof());
}

Replay replay(const KinematicRecord& record, const robot::RobotModel& robot, const motion::MotionModel& model,
              const ode::IntegratorSettings& settings, double bound, const JacobianObserver& observer, int jacobian_stride) {
  const int steps = record.steps(), n = model.stateDimension(), m = static_cast<int>(model.mps().size());
  Replay result;
  result.state = Eigen::MatrixXd::Constant(n, steps + 1, std::numeric_limits<double>::quiet_NaN());
  result.activation = Eigen::MatrixXd::Constant(m, steps + 1, std::numeric_limits<double>::quiet_NaN());
  motion::MotionData data = model.createData();
  auto context = [&](int k) {
    return motion::TaskContext{robot, record.kinematics[k], record.world[k].object_pose, record.world[k].carried_by};
  };
  Eigen::VectorXd y = model.initialState(context(0), record.world[0], data);
  auto keep = [&](int column) {
    model.calcActivations(y, data);
    result.state.col(column) = y;
    for (int i = 0; i < m; ++i) result.activation(i, column) = data.mp_activation[i];
  };
  keep(0);
  std::unique_ptr<ode::Integrator> integrator = ode::makeIntegrator(settings, n);
  motion::HierarchyDynamics dynamics(model, data);
  Eigen::MatrixXd jacobian(observer ? n : 0, observer ? n : 0);
  for (int k = 0; k < steps; ++k) {
    model.calcSignals(context(k), record.world[k], y, record.risk[k], data);
    if (observer && k % jacobian_stride == 0) {
      model.calcJacobian(y, data, jacobian);
      observer(k, jacobian);
    }
    if (!result.advance(*integrator, dynamics, k * record.dt, record.dt, y)) return result;
    keep(k + 1);
    result.completed = k + 1;
    if (!(y.cwiseAbs().maxCoeff() <= bound)) return result;
  }
  return result;
}

}  // namespace rhomp::validation
