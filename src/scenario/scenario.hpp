#pragma once
/// @file
/// Scenario files (YAML): a robot, a scene, MPs and skills, a human-hand disturbance and the
/// parameters of a run. `loadScenario` builds every model and checks every value; each error
/// names the file, the line, the key path and the value. Nothing here is tied to the humanoid:
/// frames, joints and objects are named in the file. The format is documented in
/// models/scenarios/README.md.

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "control/rmrc.hpp"
#include "eks/extended_kalman_smoother.hpp"
#include "horizon/horizon_config.hpp"
#include "motion/hierarchy.hpp"
#include "optimize/horizon_problem.hpp"
#include "ode/integrator.hpp"
#include "plant/plant.hpp"
#include "predict/kinematic_simulator.hpp"
#include "risk/disturbance.hpp"
#include "risk/hand_tracker.hpp"
#include "risk/risk.hpp"
#include "robot/collision_model.hpp"

namespace rhomp::scenario {

/// The human hand that disturbs the robot: its true path and what the tracker reports of it.
struct HandDisturbance {
  bool present = false;
  double radius = 0.05;
  std::vector<double> times;                 ///< ascending [s]
  std::vector<Eigen::Vector3d> positions;    ///< true positions (waypoints) or tracked samples (CSV)
  bool samples_are_tracked = false;          ///< CSV: the samples are the tracker's (NaN rows are dropouts)
  double noise = 0.0;                        ///< [m] tracking noise added to the true path
  std::vector<std::pair<double, double>> dropouts;  ///< intervals [s] without samples
  unsigned seed = 1;
  /// Environment objects the risk of eq. 12 protects (the largest risk counts); empty: every
  /// graspable object.
  std::vector<int> risk_objects;

  /// The true position at t (linear between waypoints, held outside them).
  Eigen::Vector3d positionAt(double t) const;
  /// The tracked sample in effect at t: the latest row at or before t (NaN for a dropout row or
  /// before the first row).
  Eigen::Vector3d sampleAt(double t) const;
  bool inDropout(double t) const;
};

struct PlaceTarget {
  int object = -1;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};

using horizon::OptimizerSettings;

struct Scenario {
  std::string name;
  std::string file;
  std::unique_ptr<robot::RobotModel> robot;
  std::unique_ptr<robot::CollisionModel> collision;
  std::unique_ptr<motion::MotionModel> motion;
  std::unique_ptr<control::Rmrc> rmrc;
  std::unique_ptr<predict::KinematicSimulator> simulator;
  Eigen::VectorXd initial_q;
  double dt = 0.025;
  double duration = 10.0;
  int block_steps = 40;    ///< T_s
  int horizon_steps = 80;  ///< T_h
  /// Without parameters.integrator: CVODE Adams at rtol 1e-6, the fastest integrator with an
  /// activation error below 0.01 in every cell of the stiffness study where Euler and RK4 at dt
  /// fail (`rhomp validate stiffness`; more accurate than BDF at 1e-6 and 5-10x faster on the
  /// CTRNN and MP dynamics). A scenario within RK4's stability bound should choose rk4 (candy).
  ode::IntegratorSettings integrator{ode::Method::CvodeAdams};
  risk::RiskParams risk;
  risk::HandTrackerParams tracker;
  int risk_horizon_steps = 20;  ///< T_rho
  risk::DisturbanceParams disturbance;
  horizon::RecedingHorizonSettings receding_horizon;
  plant::PlantSettings plant;   ///< parameters.plant: the dynamic plant's servo
  HandDisturbance hand;
  int hand_object = -1;         ///< environment object that shows the hand, -1 without one
  std::optional<PlaceTarget> target;
  std::vector<int> reaction_skills;
  OptimizerSettings optimizer;
  /// Problems that do not stop a run, e.g. an explicit integrator past its linearized stability
  /// limit for the neuron parameters (motion/neuron_stability.hpp); `rhomp run` prints them.
  std::vector<std::string> warnings;
};

struct LoadOptions {
  /// Searched before robot.package_paths for the URDF's package:// meshes (robot_description.hpp).
  std::vector<std::string> package_paths;
};

/// Throws InputError naming the file, key path and value for anything wrong.
Scenario loadScenario(const std::string& path, const LoadOptions& options = {});

/// What the receding horizon takes of the scenario (it must outlive the config's use).
horizon::HorizonConfig horizonConfig(const Scenario& scenario);

/// The horizon problem of eq. 11 around `prior` with the scenario's optimizer settings and
/// collision cost; `hard`: the hard-constraint form (collision and joint-limit costs off, see
/// PrecisionSchedule::withoutCosts). The scenario and `prior` must outlive it.
std::unique_ptr<optimize::HorizonProblem> makeHorizonProblem(const Scenario& scenario, const predict::Prediction& prior,
                                                             bool hard = false);
/// The same without a prior yet (HorizonProblem::setPrior before a solve): one problem for all
/// the blocks of a receding horizon.
std::unique_ptr<optimize::HorizonProblem> makeHorizonProblem(const Scenario& scenario, bool hard = false);

}  // namespace rhomp::scenario
