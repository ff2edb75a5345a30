#include "motion/hierarchy.hpp"

#include <algorithm>
#include <cmath>

#include "common/input_error.hpp"
#include "common/logistic.hpp"
#include "motion/neuron_stability.hpp"

namespace rhomp::motion {

void NeuronParams::validate() const {
  if (!(tau > 0.0) || !(kappa >= 0.0) || !(slope > 0.0) || !std::isfinite(h) || !std::isfinite(w0))
    throw InputError("neuron parameters: tau and slope must be positive, kappa non-negative (got tau " + std::to_string(tau) +
                     ", kappa " + std::to_string(kappa) + ", slope " + std::to_string(slope) + ")");
}

double sigmoid(double u, double slope) { return logistic(slope * u); }

double sigmoidDerivative(double u, double slope) {
  const double f = sigmoid(u, slope);
  return slope * f * (1.0 - f);
}

MotionModel::MotionModel(std::vector<MovementPrimitive> mps, std::vector<Skill> skills, std::vector<Neuron> neurons,
                         int root_skill, const NeuronParams& params, int dof)
    : mps_(std::move(mps)), skills_(std::move(skills)), neurons_(std::move(neurons)), root_(root_skill), params_(params), dof_(dof) {
  params_.validate();
  rest_state_ = neuronRestState(params_);
  const int num_skills = static_cast<int>(skills_.size()), num_mps = static_cast<int>(mps_.size());
  if (root_ < 0 || root_ >= num_skills) throw InputError("motion hierarchy: the root skill does not exist");
  neurons_into_mp_.resize(num_mps);
  neurons_into_skill_.resize(num_skills);
  neurons_of_skill_.resize(num_skills);
  for (int e = 0; e < numNeurons(); ++e) {
    const Neuron& n = neurons_[e];
    const int limit = n.child.kind == NodeRef::Kind::Mp ? num_mps : num_skills;
    if (n.parent < 0 || n.parent >= num_skills || n.child.index < 0 || n.child.index >= limit)
      throw InputError("motion hierarchy: neuron " + std::to_string(e) + " refers to a node that does not exist");
    (n.child.kind == NodeRef::Kind::Mp ? neurons_into_mp_ : neurons_into_skill_)[n.child.index].push_back(e);
    neurons_of_skill_[n.parent].push_back(e);
    for (const auto& [k, w] : n.inhibition)
      if (k < 0 || k >= numNeurons()) throw InputError("motion hierarchy: an inhibition refers to a neuron that does not exist");
  }
  if (!neurons_into_skill_[root_].empty())
    throw InputError("motion hierarchy: the root skill '" + skills_[root_].name + "' is driven by another skill");
  // Skills in an order where every parent comes first (Kahn); what remains lies on a cycle.
  std::vector<int> pending(num_skills, 0);
  for (int s = 0; s < num_skills; ++s) pending[s] = static_cast<int>(neurons_into_skill_[s].size());
  std::vector<int> ready;
  for (int s = 0; s < num_skills; ++s)
    if (pending[s] == 0) ready.push_back(s);
  while (!ready.empty()) {
    const int s = ready.back();
    ready.pop_back();
    skill_order_.push_back(s);
    for (const int e : neurons_of_skill_[s])
      if (neurons_[e].child.kind == NodeRef::Kind::Skill && --pending[neurons_[e].child.index] == 0)
        ready.push_back(neurons_[e].child.index);
  }
  if (static_cast<int>(skill_order_.size()) != num_skills) {
    for (int s = 0; s < num_skills; ++s)
      if (pending[s] > 0) throw InputError("motion hierarchy: skill '" + skills_[s].name + "' drives itself through a cycle");
  }
  state_dimension_ = numNeurons();
  for (const MovementPrimitive& mp : mps_) {
    if (!mp.task) throw InputError("motion hierarchy: MP '" + mp.name + "' has no task");
    if (!(mp.gain > 0.0) || !(mp.tracking_gain > 0.0) || !(mp.distance_scale > 0.0))
      throw InputError("MP '" + mp.name + "': gain, tracking_gain and distance_scale must be positive");
    mp_offset_.push_back(state_dimension_);
    state_dimension_ += mp.task->dimension();
  }
}

int MotionModel::findMp(const std::string& name) const {
  for (std::size_t i = 0; i < mps_.size(); ++i)
    if (mps_[i].name == name) return static_cast<int>(i);
  return -1;
}

int MotionModel::findSkill(const std::string& name) const {
  for (std::size_t i = 0; i < skills_.size(); ++i)
    if (skills_[i].name == name) return static_cast<int>(i);
  return -1;
}

MotionData MotionModel::createData() const {
  MotionData data(dof_);
  for (const MovementPrimitive& mp : mps_) {
    data.offset.emplace_back(Eigen::VectorXd::Zero(mp.task->dimension()));
    data.jacobian.emplace_back(Eigen::MatrixXd::Zero(mp.task->dimension(), dof_));
  }
  const std::size_t m = mps_.size(), s = skills_.size();
  data.mp_g.assign(m, 0.0), data.mp_p.assign(m, 0.0), data.mp_r.assign(m, 1.0), data.mp_activation.assign(m, 0.0);
  data.skill_g.assign(s, 0.0), data.skill_p.assign(s, 0.0), data.skill_r.assign(s, 1.0), data.skill_activation.assign(s, 0.0);
  data.neuron_output.assign(neurons_.size(), 0.0);
  data.mp_activation_gradient = Eigen::MatrixXd::Zero(m, neurons_.size());
  data.skill_activation_gradient = Eigen::MatrixXd::Zero(s, neurons_.size());
  int largest = 0;
  for (const MovementPrimitive& mp : mps_) largest = std::max(largest, mp.task->dimension());
  data.work = Eigen::VectorXd::Zero(largest);
  return data;
}

Eigen::VectorXd MotionModel::initialState(const TaskContext& context, const WorldState& world, MotionData& data) const {
  Eigen::VectorXd state = Eigen::VectorXd::Zero(state_dimension_);
  state.head(numNeurons()).setConstant(rest_state_);
  calcSignals(context, world, state, 0.0, data);
  for (std::size_t i = 0; i < mps_.size(); ++i) state.segment(mp_offset_[i], mpDimension(static_cast<int>(i))) = data.offset[i];
  calcSignals(context, world, state, 0.0, data);
  calcActivations(state, data);
  return state;
}

double MotionModel::nodeG(const NodeRef& node, const MotionData& data) const {
  return node.kind == NodeRef::Kind::Mp ? data.mp_g[node.index] : data.skill_g[node.index];
}

void MotionModel::calcSignals(const TaskContext& context, const WorldState& world,
                              const Eigen::Ref<const Eigen::VectorXd>& state, double risk, MotionData& data) const {
  data.risk = risk;
  for (std::size_t i = 0; i < mps_.size(); ++i) {
    const MovementPrimitive& mp = mps_[i];
    mp.task->calc(context, data.scratch, data.offset[i], data.jacobian[i]);
    const auto y = state.segment(mp_offset_[i], mp.task->dimension());
    data.mp_g[i] = std::min(1.0, mp.task->goalDistance(context, data.offset[i]) / mp.distance_scale);
    data.mp_p[i] = std::min(1.0, (y - data.offset[i]).norm() / mp.distance_scale);
    data.mp_r[i] = evaluateCondition(mp.responsibility, world);
  }
  // Children before parents: reverse of skill_order_.
  for (auto it = skill_order_.rbegin(); it != skill_order_.rend(); ++it) {
    const int s = *it;
    double p = 0.0;
    for (const int e : neurons_of_skill_[s]) {
      const NodeRef& child = neurons_[e].child;
      p = std::max(p, child.kind == NodeRef::Kind::Mp ? data.mp_p[child.index] : data.skill_p[child.index]);
    }
    data.skill_p[s] = p;
    data.skill_g[s] = skills_[s].goal_neuron >= 0 ? nodeG(neurons_[skills_[s].goal_neuron].child, data) : 0.0;
    data.skill_r[s] = evaluateCondition(skills_[s].responsibility, world);
  }
}

void MotionModel::calcActivations(const Eigen::Ref<const Eigen::VectorXd>& state, MotionData& data, bool gradients) const {
  for (int e = 0; e < numNeurons(); ++e) data.neuron_output[e] = sigmoid(state[e], params_.slope);
  if (gradients) {
    data.skill_activation_gradient.setZero();
    data.mp_activation_gradient.setZero();
  }
  // a = min(1, sum_e a_P f(u_e)); da/du = sum_e (f(u_e) da_P/du + a_P f'(u_e) 1_e) below the clip.
  auto accumulate = [&](const std::vector<int>& incoming, double& activation, auto gradient_row) {
    double sum = 0.0;
    for (const int e : incoming) sum += data.skill_activation[neurons_[e].parent] * data.neuron_output[e];
    activation = std::min(1.0, sum);
    if (!gradients || sum >= 1.0) return;
    for (const int e : incoming) {
      const int parent = neurons_[e].parent;
      gradient_row += data.neuron_output[e] * data.skill_activation_gradient.row(parent);
      gradient_row[e] += data.skill_activation[parent] * sigmoidDerivative(state[e], params_.slope);
    }
  };
  for (const int s : skill_order_) {
    if (s == root_) {
      data.skill_activation[s] = 1.0;
      continue;
    }
    accumulate(neurons_into_skill_[s], data.skill_activation[s], data.skill_activation_gradient.row(s));
  }
  for (std::size_t i = 0; i < mps_.size(); ++i)
    accumulate(neurons_into_mp_[i], data.mp_activation[i], data.mp_activation_gradient.row(i));
}

void MotionModel::calcRhs(const Eigen::Ref<const Eigen::VectorXd>& state, MotionData& data, Eigen::Ref<Eigen::VectorXd> rhs) const {
  calcActivations(state, data);
  const NeuronParams& c = params_;
  for (int e = 0; e < numNeurons(); ++e) {
    const Neuron& n = neurons_[e];
    const double u = state[e];
    const bool mp_child = n.child.kind == NodeRef::Kind::Mp;
    const double r_child = mp_child ? data.mp_r[n.child.index] : data.skill_r[n.child.index];
    const double p_child = mp_child ? data.mp_p[n.child.index] : data.skill_p[n.child.index];
    // s_i: base excitation (eq. 5), responsibility (8), prediction error (9), risk (10) ...
    double s = n.excitation * data.skill_activation[n.parent] - n.responsibility * (1.0 - r_child) -
               n.prediction_error * p_child - n.risk * data.risk;
    for (const auto& [k, w] : n.inhibition) s -= w * data.neuron_output[k];  // ... recurrent inhibition (6)
    for (const auto& [node, w] : n.goal_distance) s -= w * nodeG(node, data);  // ... goal distance (7)
    rhs[e] = neuronDrive(c, u, data.neuron_output[e], s) / c.tau;  // eq. 4
  }
  for (std::size_t i = 0; i < mps_.size(); ++i) {
    const MovementPrimitive& mp = mps_[i];
    const double a = data.mp_activation[i];
    const int m = mp.task->dimension();
    // eq. 1: the linear attractor (gain K) of an active MP, tracking the robot when inactive
    rhs.segment(mp_offset_[i], m) = -(a * mp.gain + (1.0 - a) * mp.tracking_gain) * state.segment(mp_offset_[i], m) +
                                    (1.0 - a) * mp.tracking_gain * data.offset[i];
  }
}

void MotionModel::calcJacobian(const Eigen::Ref<const Eigen::VectorXd>& state, MotionData& data,
                               Eigen::Ref<Eigen::MatrixXd> jacobian) const {
  calcActivations(state, data, /*gradients=*/true);
  jacobian.setZero();
  const NeuronParams& c = params_;
  const int E = numNeurons();
  for (int e = 0; e < E; ++e) {
    const Neuron& n = neurons_[e];
    const double u = state[e];
    jacobian(e, e) += neuronDriveSlope(c, u, sigmoidDerivative(u, c.slope)) / c.tau;
    jacobian.row(e).head(E) += (n.excitation / c.tau) * data.skill_activation_gradient.row(n.parent);
    for (const auto& [k, w] : n.inhibition) jacobian(e, k) -= w * sigmoidDerivative(state[k], c.slope) / c.tau;
  }
  for (std::size_t i = 0; i < mps_.size(); ++i) {
    const MovementPrimitive& mp = mps_[i];
    const double a = data.mp_activation[i];
    const int m = mp.task->dimension(), o = mp_offset_[i];
    jacobian.block(o, o, m, m).diagonal().setConstant(-(a * mp.gain + (1.0 - a) * mp.tracking_gain));
    auto d_da = data.work.head(m);  // d(dy/dt)/da
    d_da.noalias() = (mp.tracking_gain - mp.gain) * state.segment(o, m) - mp.tracking_gain * data.offset[i];
    jacobian.block(o, 0, m, E).noalias() += d_da * data.mp_activation_gradient.row(i);
  }
}

}  // namespace rhomp::motion
