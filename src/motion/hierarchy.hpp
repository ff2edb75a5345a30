#pragma once
/// @file
/// The MP hierarchy of the paper's sec. II: linear-attractor MPs (eq. 1) on task maps, skills whose
/// activation dynamics are CTRNNs (eq. 4-10), and the one ODE of all neuron potentials and MP
/// attractor states that solvers/ode advances each control step.
///
/// Neuron e drives one child (an MP or a skill) of its skill P:
///   tau du_e/dt = -u_e - kappa u_e^3 + h + w0 f(u_e) + s_e                          (4)
///   s_e = w^e a_P - sum_k w^i_ek f(u_k) - sum_j w^g_ej g_j - w^r (1 - r_c) - w^p p_c - w^rho rho   (5-10)
/// with f(u) = 1 / (1 + exp(-slope u)). Activations flow down: a_root = 1 and a node's activation
/// is min(1, sum over the neurons that drive it of a_P f(u_e)); it scales the node's output and
/// what it drives.
///
/// MP i with offset e_i(q) from its goal (task_map.hpp) has an attractor state y_i, the offset it
/// commands:  dy/dt = -a_i K y - (1 - a_i) K_t (y - e_i): an active MP pulls its command to the goal
/// (eq. 1, a linear attractor), an inactive one follows the robot, so that it starts from where
/// the robot is. Its goal distance g = min(1, |e| / scale), prediction error p = min(1, |y - e| / scale)
/// and responsibility r (world_state.hpp) are its situation assessment. A skill's g is that of its
/// goal child, its p the largest of its children's, its r its own condition.

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "motion/task_map.hpp"
#include "motion/world_state.hpp"
#include "ode/integrator.hpp"

namespace rhomp::motion {

struct NeuronParams {
  double tau = 0.2;    ///< [s]
  double kappa = 0.0;  ///< cubic term
  double h = -1.8;     ///< resting level (paper)
  double w0 = 3.6;     ///< self-excitation, -2 h (paper)
  double slope = 4.0;  ///< of the sigmoid f
  /// Throws InputError unless tau > 0, kappa >= 0, slope > 0.
  void validate() const;
};

/// f(u) = 1 / (1 + exp(-slope u)) and its derivative.
double sigmoid(double u, double slope);
double sigmoidDerivative(double u, double slope);

/// Eq. 4's drive tau du/dt = F(u) = -u - kappa u^3 + h + w0 f(u) + s of a neuron with input s,
/// given its output f(u); and F'(u) = -1 - 3 kappa u^2 + w0 f'(u), given f'(u).
inline double neuronDrive(const NeuronParams& p, double u, double output, double stimulus) {
  return -u - p.kappa * u * u * u + p.h + p.w0 * output + stimulus;
}
inline double neuronDriveSlope(const NeuronParams& p, double u, double output_slope) {
  return -1.0 - 3.0 * p.kappa * u * u + p.w0 * output_slope;
}

struct NodeRef {
  enum class Kind { Mp, Skill };
  Kind kind = Kind::Mp;
  int index = -1;
  bool operator==(const NodeRef& other) const { return kind == other.kind && index == other.index; }
};

struct MovementPrimitive {
  std::string name;
  std::shared_ptr<const TaskMap> task;
  double gain = 1.0;            ///< K [1/s]
  double tracking_gain = 10.0;  ///< K_t [1/s]
  double distance_scale = 0.2;  ///< for g and p, in the task's units (m, rad)
  std::vector<ConditionClause> responsibility;
};

struct Skill {
  std::string name;
  std::vector<ConditionClause> responsibility;
  int goal_neuron = -1;  ///< the neuron whose child's g is this skill's g; -1: g = 0
};

struct Neuron {
  int parent = -1;  ///< skill
  NodeRef child;
  double excitation = 0.0;                              ///< w^e (5)
  std::vector<std::pair<int, double>> inhibition;       ///< (neuron, w^i) (6)
  std::vector<std::pair<NodeRef, double>> goal_distance;  ///< (node, w^g) (7)
  double responsibility = 0.0;                          ///< w^r (8)
  double prediction_error = 0.0;                        ///< w^p (9)
  double risk = 0.0;                                    ///< w^rho (10)
};

/// Per-step values of a MotionModel: situation assessment (held over the ODE step) and activations.
struct MotionData {
  explicit MotionData(int dof) : scratch(dof) {}
  std::vector<Eigen::VectorXd> offset;     ///< per MP: e_i
  std::vector<Eigen::MatrixXd> jacobian;   ///< per MP: de_i/dq
  std::vector<double> mp_g, mp_p, mp_r, skill_g, skill_p, skill_r;
  double risk = 0.0;
  std::vector<double> mp_activation, skill_activation, neuron_output;  ///< a and f(u)
  Eigen::MatrixXd mp_activation_gradient, skill_activation_gradient;   ///< da/du (nodes x neurons)
  Eigen::VectorXd work;                                                ///< scratch, the largest MP dimension
  TaskScratch scratch;
};

class MotionModel {
 public:
  /// Throws InputError for an invalid hierarchy (a skill driving itself through a cycle, a root
  /// that is driven, references out of range, bad parameters).
  MotionModel(std::vector<MovementPrimitive> mps, std::vector<Skill> skills, std::vector<Neuron> neurons, int root_skill,
              const NeuronParams& params, int dof);

  const std::vector<MovementPrimitive>& mps() const { return mps_; }
  const std::vector<Skill>& skills() const { return skills_; }
  const std::vector<Neuron>& neurons() const { return neurons_; }
  const NeuronParams& params() const { return params_; }
  int root() const { return root_; }
  int dof() const { return dof_; }

  /// ODE state: [u (one per neuron); y_0; y_1; ...].
  int stateDimension() const { return state_dimension_; }
  int numNeurons() const { return static_cast<int>(neurons_.size()); }
  int mpStateOffset(int mp) const { return mp_offset_[mp]; }
  int mpDimension(int mp) const { return mps_[mp].task->dimension(); }

  MotionData createData() const;
  /// Neurons at rest, every MP commanding where the robot is (y = e). Rest is the stable fixed
  /// point of eq. 4 without stimulus nearest h (neuron_stability.hpp): h + w0 f(h) = -1.797 for the
  /// paper's values with kappa = 0; kappa > 0 pulls it towards 0 (-0.95 at kappa = 1), where u = h
  /// would start every neuron with a transient of rate (1 + 3 kappa h^2) / tau.
  Eigen::VectorXd initialState(const TaskContext& context, const WorldState& world, MotionData& data) const;

  /// Offsets, Jacobians, g, p, r of all nodes at the state's y; `risk` is stored for the ODE.
  void calcSignals(const TaskContext& context, const WorldState& world, const Eigen::Ref<const Eigen::VectorXd>& state,
                   double risk, MotionData& data) const;
  /// a and f(u) of all nodes from the state's u (with their gradients when `gradients`).
  void calcActivations(const Eigen::Ref<const Eigen::VectorXd>& state, MotionData& data, bool gradients = false) const;

  /// The ODE's right-hand side and Jacobian with the signals in `data` held.
  void calcRhs(const Eigen::Ref<const Eigen::VectorXd>& state, MotionData& data, Eigen::Ref<Eigen::VectorXd> rhs) const;
  void calcJacobian(const Eigen::Ref<const Eigen::VectorXd>& state, MotionData& data, Eigen::Ref<Eigen::MatrixXd> jacobian) const;

  /// Index of an MP or skill by name, or -1.
  int findMp(const std::string& name) const;
  int findSkill(const std::string& name) const;

 private:
  double nodeG(const NodeRef& node, const MotionData& data) const;

  std::vector<MovementPrimitive> mps_;
  std::vector<Skill> skills_;
  std::vector<Neuron> neurons_;
  int root_;
  NeuronParams params_;
  double rest_state_ = 0.0;  ///< u of a neuron at rest (initialState)
  int dof_;
  std::vector<int> skill_order_;                      ///< root first, every skill after its parents
  std::vector<std::vector<int>> neurons_into_mp_, neurons_into_skill_, neurons_of_skill_;
  std::vector<int> mp_offset_;
  int state_dimension_ = 0;
};

/// The ODE of a MotionModel for solvers/ode, with the signals of `data` held over the advance.
class HierarchyDynamics final : public ode::OdeSystem {
 public:
  HierarchyDynamics(const MotionModel& model, MotionData& data) : model_(model), data_(data) {}
  int dimension() const override { return model_.stateDimension(); }
  void calcRhs(double, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::VectorXd> ydot) override {
    model_.calcRhs(y, data_, ydot);
  }
  bool providesJacobian() const override { return true; }
  void calcJacobian(double, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::MatrixXd> jacobian) override {
    model_.calcJacobian(y, data_, jacobian);
  }

 private:
  const MotionModel& model_;
  MotionData& data_;
};

}  // namespace rhomp::motion
