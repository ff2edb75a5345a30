/// @file
/// The Python module `rhomp` (pybind11): the robot model, scenarios, `rhomp run`, the step-wise
/// controller, the horizon problem of eq. 11 with the EKS and Ipopt, and the ODE integrators.
/// numpy arrays in and out (Eigen's pybind11 casters): float64 inputs are read in place
/// (Eigen::Ref, a copy only for another dtype or layout), results are moved into new arrays. rhomp::InputError raises rhomp.InputError (a
/// ValueError) with the message of the command line; integrator failures raise rhomp.IntegrationError.

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "common/input_error.hpp"
#include "eks/extended_kalman_smoother.hpp"
#include "ipopt/ipopt_solver.hpp"
#include "ode/integrator.hpp"
#include "optimize/horizon_problem.hpp"
#include "robot/collision_model.hpp"
#include "robot/robot_model.hpp"
#include "run/closed_loop_run.hpp"
#include "run/controller.hpp"
#include "scenario/hand_sensor.hpp"
#include "scenario/scenario.hpp"
#include "view/replay_page.hpp"

namespace py = pybind11;
using namespace rhomp;

namespace {

Eigen::Vector3d toPoint(const std::optional<Eigen::Vector3d>& point) { return point ? *point : Eigen::Vector3d::Zero(); }

void checkConfiguration(const robot::RobotModel& robot, const Eigen::Ref<const Eigen::VectorXd>& q) {
  if (q.size() != robot.dof())
    throw InputError("q: expected " + std::to_string(robot.dof()) + " values (the movable joints), got " + std::to_string(q.size()));
  if (!q.allFinite()) throw InputError("q: a value is not finite");
}

/// `rhomp fk` as a dict: position, quaternion (w, x, y, z), 6 x dof Jacobian.
py::dict forwardKinematics(const robot::RobotModel& robot, const Eigen::Ref<const Eigen::VectorXd>& q, const std::string& link_name,
                           const std::optional<Eigen::Vector3d>& point) {
  checkConfiguration(robot, q);
  const int link = robot.linkIndex(link_name);
  robot::KinematicsData data = robot.createData();
  robot.calcKinematics(data, q);
  const Eigen::Vector3d position = robot.pointPosition(data, link, toPoint(point));
  const Eigen::Quaterniond rotation(robot.linkPose(data, link).linear());
  robot::Jacobian6 jacobian(6, robot.dof());
  robot.calcFrameJacobian(data, link, position, jacobian);
  py::dict out;
  out["position"] = Eigen::Vector3d(position);
  out["quaternion"] = Eigen::Vector4d(rotation.w(), rotation.x(), rotation.y(), rotation.z());
  out["jacobian"] = Eigen::MatrixXd(jacobian);
  return out;
}

/// Signed distances of every pair at q (exact within `cutoff`, else a lower bound).
py::list distances(const robot::CollisionModel& collision, const Eigen::Ref<const Eigen::VectorXd>& q, double cutoff,
                   const std::vector<Eigen::Isometry3d>* object_poses) {
  const robot::RobotModel& robot = collision.robot();
  checkConfiguration(robot, q);
  robot::KinematicsData kinematics = robot.createData();
  robot.calcKinematics(kinematics, q);
  robot::CollisionData data = collision.createData();
  if (object_poses)
    for (std::size_t o = 0; o < object_poses->size() && o < data.object_pose.size(); ++o) data.object_pose[o] = (*object_poses)[o];
  collision.calcDistances(kinematics, data, cutoff);
  py::list out;
  for (std::size_t p = 0; p < data.pair.size(); ++p) {
    const robot::PairDistance& d = data.pair[p];
    py::dict pair;
    pair["pair"] = collision.pairName(static_cast<int>(p));
    pair["distance"] = d.distance;
    pair["point_a"] = Eigen::Vector3d(d.point_a);
    pair["point_b"] = Eigen::Vector3d(d.point_b);
    pair["normal"] = Eigen::Vector3d(d.normal);
    pair["exact"] = d.exact;
    out.append(pair);
  }
  return out;
}

/// solve() with the GIL released (other Python threads run meanwhile).
template <class Solve>
auto withoutGil(Solve&& solve) {
  py::gil_scoped_release release;
  return solve();
}

/// run.csv as columns: numpy arrays of the numeric ones, lists of strings for the others.
py::dict readColumns(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot read");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  {
    std::istringstream header(line);
    for (std::string name; std::getline(header, name, ',');) names.push_back(name);
  }
  std::vector<std::vector<std::string>> cells(names.size());
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::istringstream fields(line);
    std::string field;
    for (std::size_t c = 0; c < names.size() && std::getline(fields, field, ','); ++c) cells[c].push_back(field);
  }
  py::dict out;
  for (std::size_t c = 0; c < names.size(); ++c) {
    Eigen::VectorXd values(static_cast<Eigen::Index>(cells[c].size()));
    bool numeric = true;
    for (std::size_t r = 0; r < cells[c].size() && numeric; ++r) {
      try {
        std::size_t used = 0;
        values[static_cast<Eigen::Index>(r)] = std::stod(cells[c][r], &used);
        numeric = used == cells[c][r].size();
      } catch (const std::exception&) {
        numeric = cells[c][r] == "nan" || cells[c][r] == "-nan";
        values[static_cast<Eigen::Index>(r)] = std::numeric_limits<double>::quiet_NaN();
      }
    }
    if (numeric)
      out[py::str(names[c])] = values;
    else
      out[py::str(names[c])] = cells[c];
  }
  return out;
}

/// `rhomp run` into `out`: (summary as a dict, run.csv's columns).
py::tuple runScenario(const scenario::Scenario& scenario, const std::string& mode, const std::string& plant, const std::string& out,
                      bool realtime) {
  run::RunOptions options;
  options.mode = run::parseRunMode(mode);
  options.plant = plant::parsePlantKind(plant);
  options.realtime = realtime;
  const run::RunSummary summary = withoutGil([&] {
    const run::RunSummary result = run::runClosedLoop(scenario, options, out);
    view::writeReplayPageOrWarn(out, scenario);
    return result;
  });
  const py::object json = py::module_::import("json");
  return py::make_tuple(json.attr("loads")(run::summaryJson(summary)), readColumns(out + "/run.csv"));
}

/// A Python callable f(t, y) -> y' as an OdeSystem.
class PythonOde final : public ode::OdeSystem {
 public:
  PythonOde(py::function rhs, int dimension) : rhs_(std::move(rhs)), dimension_(dimension) {}
  int dimension() const override { return dimension_; }
  void calcRhs(double t, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::VectorXd> ydot) override {
    const Eigen::VectorXd value = rhs_(t, Eigen::VectorXd(y)).cast<Eigen::VectorXd>();
    if (value.size() != dimension_)
      throw InputError("ode: f(t, y) returned " + std::to_string(value.size()) + " values, expected " + std::to_string(dimension_));
    ydot = value;
  }

 private:
  py::function rhs_;
  int dimension_;
};

/// A horizon problem of eq. 11 with its prior (the scenario's MP prediction from its initial state).
struct PyHorizonProblem {
  PyHorizonProblem(const scenario::Scenario& scenario, double risk, int steps, bool hard) {
    predict::SimulatorWorkspace workspace = scenario.simulator->createWorkspace();
    const predict::SimulationState start = scenario.simulator->initialState(scenario.initial_q, workspace);
    prior = std::make_unique<predict::Prediction>(
        scenario.simulator->predict(start, steps > 0 ? steps : scenario.horizon_steps, risk, workspace));
    problem = scenario::makeHorizonProblem(scenario, *prior, hard);
    data = problem->createData();
  }
  std::unique_ptr<predict::Prediction> prior;
  std::unique_ptr<optimize::HorizonProblem> problem;
  std::unique_ptr<problem::ChainData> data;
};

Eigen::MatrixXd initialOrPrior(const PyHorizonProblem& p, const std::optional<Eigen::MatrixXd>& initial) {
  return initial ? *initial : p.problem->priorStates();
}

/// rhomp's data folder for this module (common/data_directory.hpp looks beside the running
/// program, which is python3 here): share/rhomp of the build tree (build/python/..) or of the
/// install prefix (lib/python3/dist-packages/../../..), unless RHOMP_DATA_DIR is set.
void setDataDirectory() {
  if (std::getenv("RHOMP_DATA_DIR")) return;
  Dl_info info;
  if (dladdr(reinterpret_cast<void*>(&setDataDirectory), &info) == 0 || !info.dli_fname) return;
  const std::filesystem::path module = std::filesystem::absolute(info.dli_fname).parent_path();
  for (const std::filesystem::path& prefix : {module.parent_path(), module.parent_path().parent_path().parent_path()})
    if (std::filesystem::is_directory(prefix / "share" / "rhomp")) {
      setenv("RHOMP_DATA_DIR", (prefix / "share" / "rhomp").c_str(), 0);
      return;
    }
}

}  // namespace

PYBIND11_MODULE(rhomp, m) {
  setDataDirectory();
  m.doc() = "rhomp: receding-horizon optimized movement primitives";
  m.attr("__version__") = RHOMP_VERSION;
  static py::exception<InputError> input_error(m, "InputError", PyExc_ValueError);
  static py::exception<ode::IntegrationError> integration_error(m, "IntegrationError", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr error) {
    try {
      if (error) std::rethrow_exception(error);
    } catch (const InputError& e) {
      PyErr_SetString(input_error.ptr(), e.what());
    } catch (const ode::IntegrationError& e) {
      PyErr_SetString(integration_error.ptr(), e.what());
    } catch (const std::invalid_argument& e) {
      PyErr_SetString(input_error.ptr(), e.what());
    }
  });

  py::class_<robot::RobotModel>(m, "RobotModel", "A robot read from a URDF file (Simbody system and kinematics)")
      .def_static(
          "from_urdf", [](const std::string& path) { return robot::RobotModel::fromUrdfFile(path); }, py::arg("path"))
      .def_property_readonly("dof", &robot::RobotModel::dof)
      .def_property_readonly("joint_names", &robot::RobotModel::jointNames)
      .def_property_readonly("lower_limits", &robot::RobotModel::lowerLimits, py::return_value_policy::reference_internal)
      .def_property_readonly("upper_limits", &robot::RobotModel::upperLimits, py::return_value_policy::reference_internal)
      .def_property_readonly("velocity_limits", &robot::RobotModel::velocityLimits, py::return_value_policy::reference_internal)
      .def("link_index", &robot::RobotModel::linkIndex, py::arg("name"))
      .def("joint_index", &robot::RobotModel::jointIndex, py::arg("name"))
      .def("fk", &forwardKinematics, py::arg("q"), py::arg("link"), py::arg("point") = std::nullopt,
           "World position and orientation (w, x, y, z) of a point on a link, and its 6 x dof Jacobian (linear; angular)")
      .def(
          "link_pose",
          [](const robot::RobotModel& robot, const Eigen::Ref<const Eigen::VectorXd>& q, const std::string& link) {
            checkConfiguration(robot, q);
            robot::KinematicsData data = robot.createData();
            robot.calcKinematics(data, q);
            return Eigen::Matrix4d(robot.linkPose(data, robot.linkIndex(link)).matrix());
          },
          py::arg("q"), py::arg("link"), "World pose of a link as a 4 x 4 matrix");

  py::class_<robot::CollisionModel>(m, "CollisionModel", "Collision shapes and pairs (FCL)")
      .def(py::init([](const robot::RobotModel& robot) { return std::make_unique<robot::CollisionModel>(robot); }),
           py::arg("robot"), py::keep_alive<1, 2>(), "The robot's self-collision pairs")
      .def_property_readonly("pair_names",
                             [](const robot::CollisionModel& c) {
                               std::vector<std::string> names;
                               for (int p = 0; p < static_cast<int>(c.pairs().size()); ++p) names.push_back(c.pairName(p));
                               return names;
                             })
      .def(
          "distances",
          [](const robot::CollisionModel& c, const Eigen::Ref<const Eigen::VectorXd>& q, double cutoff) { return distances(c, q, cutoff, nullptr); },
          py::arg("q"), py::arg("cutoff") = std::numeric_limits<double>::infinity(),
          "Per pair: signed distance, nearest points (world), normal, and whether it is exact (else a lower bound beyond cutoff)");

  py::class_<scenario::Scenario>(m, "Scenario", "A scenario file with every model built")
      .def_readonly("name", &scenario::Scenario::name)
      .def_readonly("file", &scenario::Scenario::file)
      .def_readonly("dt", &scenario::Scenario::dt)
      .def_readonly("duration", &scenario::Scenario::duration)
      .def_readonly("block_steps", &scenario::Scenario::block_steps)
      .def_readonly("horizon_steps", &scenario::Scenario::horizon_steps)
      .def_readonly("initial_q", &scenario::Scenario::initial_q)
      .def_readonly("warnings", &scenario::Scenario::warnings)
      .def_property_readonly(
          "robot", [](const scenario::Scenario& s) -> const robot::RobotModel& { return *s.robot; }, py::return_value_policy::reference_internal)
      .def_property_readonly(
          "collision", [](const scenario::Scenario& s) -> const robot::CollisionModel& { return *s.collision; },
          py::return_value_policy::reference_internal)
      .def_property_readonly("mp_names",
                             [](const scenario::Scenario& s) {
                               std::vector<std::string> names;
                               for (const auto& mp : s.motion->mps()) names.push_back(mp.name);
                               return names;
                             })
      .def(
          "distances",
          [](const scenario::Scenario& s, const Eigen::Ref<const Eigen::VectorXd>& q, double cutoff) {
            std::vector<Eigen::Isometry3d> poses;
            for (const robot::EnvironmentObject& object : s.collision->environment()) poses.push_back(object.pose);
            return distances(*s.collision, q, cutoff, &poses);
          },
          py::arg("q"), py::arg("cutoff") = std::numeric_limits<double>::infinity(),
          "Distances of every pair, the scene's objects where the scene puts them");
  m.def(
      "load_scenario", [](const std::string& path) { return std::make_unique<scenario::Scenario>(scenario::loadScenario(path)); },
      py::arg("path"), "Reads a scenario file (YAML) and builds its models");

  m.def("run", &runScenario, py::arg("scenario"), py::arg("mode") = "reactive", py::arg("plant") = "dynamic", py::arg("out"),
        py::arg("realtime") = false,
        "`rhomp run` into the folder `out`: returns (summary.json as a dict, run.csv as columns: numpy arrays, or lists of text)");

  py::class_<run::Controller>(m, "Controller", "rhomp step by step on an external clock (run/controller.hpp)")
      .def(py::init([](const scenario::Scenario& s, const std::string& mode, bool wall_clock) {
             return std::make_unique<run::Controller>(s, run::Controller::Options{run::parseRunMode(mode), wall_clock, nullptr});
           }),
           py::arg("scenario"), py::arg("mode") = "reactive", py::arg("wall_clock") = false, py::keep_alive<1, 2>())
      .def(
          "step",
          [](run::Controller& c, double t, const Eigen::Ref<const Eigen::VectorXd>& q, const std::optional<Eigen::Vector3d>& hand) {
            const run::Command& command = c.step(t, q, hand);
            return py::make_tuple(command.q, command.qd);
          },
          py::arg("t"), py::arg("q_measured"), py::arg("hand") = std::nullopt,
          "Control step: (q, qd) of the next step; hand None or NaN is a dropout")
      .def("measure", [](run::Controller& c, const Eigen::Ref<const Eigen::VectorXd>& q) { c.measure(q); }, py::arg("q_measured"))
      .def("set_object_position", &run::Controller::setObjectPosition, py::arg("object"), py::arg("position"))
      .def_property_readonly("steps", &run::Controller::steps)
      .def_property_readonly("risk", &run::Controller::risk)
      .def_property_readonly("disturbed", &run::Controller::disturbed)
      .def_property_readonly("optimized", &run::Controller::optimized)
      .def_property_readonly("rejected_measurements", &run::Controller::rejectedMeasurements)
      .def_property_readonly("q", [](const run::Controller& c) { return c.state().q; })
      .def_property_readonly("activations",
                             [](const run::Controller& c) {
                               const auto& a = c.signals().mp_activation;
                               return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(a.data(), static_cast<Eigen::Index>(a.size())));
                             })
      .def_property_readonly("active_reaction", &run::Controller::activeReaction)
      .def_property_readonly("block_trajectory", [](const run::Controller& c) { return Eigen::MatrixXd(c.blockTrajectory()); },
                             "The current block's commanded q (dof x T_h)")
      .def_property_readonly("block_prior", [](const run::Controller& c) { return Eigen::MatrixXd(c.blockPrior()); },
                             "The current block's MP prior (empty for a predicted block)")
      .def_property_readonly("compute_us", &run::Controller::computeMicroseconds);

  py::class_<scenario::HandSensor>(m, "HandSensor", "The scenario's scripted human hand (its true path and the tracker's noisy samples)")
      .def(py::init<const scenario::Scenario&>(), py::arg("scenario"), py::keep_alive<1, 2>())
      .def(
          "observe",
          [](scenario::HandSensor& hand, double t) {
            const scenario::HandSample sample = hand.observe(t);
            return py::make_tuple(sample.world_position ? py::cast(*sample.world_position) : py::none(), sample.tracked);
          },
          py::arg("t"), "(where the hand object is, or None; the tracker's sample, NaN in a dropout) at time t");
  m.def(
      "hand_object", [](const scenario::Scenario& s) { return s.hand_object; }, py::arg("scenario"),
      "The environment object that shows the hand (-1 without one)");

  py::class_<PyHorizonProblem>(m, "HorizonProblem",
                               "Eq. 11 around the scenario's MP prediction from its initial state (T_h steps unless `steps`)")
      .def(py::init<const scenario::Scenario&, double, int, bool>(), py::arg("scenario"), py::arg("risk") = 0.0,
           py::arg("steps") = 0, py::arg("hard") = false, py::keep_alive<1, 2>())
      .def_property_readonly("steps", [](const PyHorizonProblem& p) { return p.problem->steps(); })
      .def_property_readonly("state_dimension", [](const PyHorizonProblem& p) { return p.problem->stateDimension(); })
      .def("prior_states", [](const PyHorizonProblem& p) { return p.problem->priorStates(); })
      .def(
          "objective", [](PyHorizonProblem& p, const Eigen::Ref<const Eigen::MatrixXd>& states) { return p.problem->calcObjective(*p.data, states); },
          py::arg("states"));

  py::module_ eks_module = m.def_submodule("eks", "The iterated extended Kalman smoother (solvers/eks)");
  eks_module.def(
      "solve",
      [](const PyHorizonProblem& p, const std::optional<Eigen::MatrixXd>& initial, int max_sweeps, int threads) {
        eks::EksSettings settings;
        if (max_sweeps > 0) settings.max_sweeps = max_sweeps;
        settings.threads = threads;
        eks::ExtendedKalmanSmoother smoother(settings);
        const Eigen::MatrixXd start = initialOrPrior(p, initial);
        const eks::EksResult result = withoutGil([&] { return smoother.solve(*p.problem, start); });
        py::dict out;
        out["states"] = result.states;
        out["objective"] = result.objective;
        out["initial_objective"] = result.initial_objective;
        out["sweeps"] = result.sweeps;
        out["accepted"] = result.accepted;
        out["converged"] = result.converged;
        return out;
      },
      py::arg("problem"), py::arg("initial") = std::nullopt, py::arg("max_sweeps") = 0, py::arg("threads") = 1,
      "The EKS from `initial` (default the prior): states, objective, sweeps, converged");
  py::module_ ipopt_module = m.def_submodule("ipopt", "The Ipopt reference (solvers/ipopt)");
  ipopt_module.def(
      "solve",
      [](const PyHorizonProblem& p, const std::optional<Eigen::MatrixXd>& initial, int max_iterations, int threads) {
        ipopt::IpoptSettings settings;
        settings.hessian = ipopt::HessianMode::Exact;
        settings.max_iterations = max_iterations;
        settings.threads = threads;
        const ipopt::IpoptSolver solver(settings);
        const Eigen::MatrixXd start = initialOrPrior(p, initial);
        const ipopt::IpoptResult result = withoutGil([&] { return solver.solve(*p.problem, start); });
        py::dict out;
        out["states"] = result.states;
        out["objective"] = result.objective;
        out["iterations"] = result.iterations;
        out["success"] = result.success;
        out["status"] = result.status;
        return out;
      },
      py::arg("problem"), py::arg("initial") = std::nullopt, py::arg("max_iterations") = 3000, py::arg("threads") = 1,
      "Ipopt (exact Hessian) from `initial` (default the prior): states, objective, iterations, success, status");

  py::class_<ode::Integrator>(m, "Integrator", "An integrator of solvers/ode: advance y' = f(t, y) over dt")
      .def(py::init([](const std::string& method, int dimension, double step, double relative_tolerance, double absolute_tolerance) {
             ode::IntegratorSettings settings;
             settings.method = ode::parseMethod(method);
             settings.fixed_step = step;
             settings.relative_tolerance = relative_tolerance;
             settings.absolute_tolerance = absolute_tolerance;
             return ode::makeIntegrator(settings, dimension);
           }),
           py::arg("method"), py::arg("dimension"), py::arg("step") = 0.0, py::arg("relative_tolerance") = 1e-6,
           py::arg("absolute_tolerance") = 1e-8, "method: cvode_bdf, cvode_adams, euler, rk4")
      .def(
          "advance",
          [](ode::Integrator& integrator, const py::function& f, double t, double dt, const Eigen::VectorXd& y) {
            PythonOde system(f, integrator.dimension());
            Eigen::VectorXd state = y;
            integrator.advance(system, t, dt, state);
            return state;
          },
          py::arg("f"), py::arg("t"), py::arg("dt"), py::arg("y"), "y(t + dt) from y(t); f(t, y) returns y'");
}
