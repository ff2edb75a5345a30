#pragma once
/// @file
/// The subcommands of `rhomp`, as plain functions of plain options (CLI11 stays in main.cpp).
/// Each returns the process exit code and throws InputError for bad input.

#include <string>
#include <vector>

namespace rhomp::robot {
struct RobotDescription;
}

namespace rhomp::app {

/// Exit codes besides 0: 2 bad input, 3 internal error, 4 an integration failed, 5 the plant
/// diverged, 130 interrupted (SIGINT; a run keeps its results so far).
constexpr int kExitIntegrationFailed = 4;
constexpr int kExitPlantDiverged = 5;
constexpr int kExitInterrupted = 130;

/// The URDF reader's notes and warnings, on stderr ("rhomp: note: ...", "rhomp: warning: ...").
void printMessages(const robot::RobotDescription& description);

struct InspectOptions {
  std::string urdf;
  std::string scene;  ///< optional: adds robot-environment pairs
  bool json = false;
  bool pairs = false;  ///< list every pair with its distance at the home configuration
  std::vector<std::string> package_paths;  ///< roots for package:// meshes (--package-path)
  std::string write_hulls;   ///< optional folder: each collision mesh's convex hull as an OBJ file
  double prune_beyond = 0.0;  ///< [m] > 0: leave out self pairs that never come this close (--prune)
  double hull_tolerance = 0.001;  ///< [m] of the written hulls (convex_hull's simplification)
};

struct FkOptions {
  std::string urdf;
  std::string q;      ///< comma-separated joint values, in `inspect` order
  std::string link;
  std::string point;  ///< optional "x,y,z" in the link frame
  std::vector<std::string> package_paths;
};

struct RunOptions {
  std::string scenario;
  std::string mode = "reactive";
  std::string plant = "dynamic";
  bool realtime = false;
  std::string load = "none";  ///< with realtime: a competing process beside the run (none, busy, alloc)
  bool json = false;  ///< print summary.json instead of the short summary
  std::string out;  ///< default results/<scenario name>
  std::vector<std::string> package_paths;
};

/// `rhomp view DIR` (view/replay_page.hpp).
struct ViewOptions {
  std::string dir;  ///< a run folder: run.csv and summary.json
};

/// `rhomp validate eks-ipopt` (validation/eks_vs_ipopt).
struct ValidateEksIpoptOptions {
  std::vector<std::string> scenarios;  ///< the first names the output folder
  std::vector<std::string> sources = {"kinematic"};  ///< kinematic, reactive, rho
  int cases = 20;
  unsigned seed = 1;
  std::string out;  ///< default results/<scenario name>/eks-ipopt
  std::string object = "obstacle";
  double perturbation = 0.02;  ///< [m] per axis
  int horizon_steps = 0;       ///< 0: the scenario's
  int ipopt_max_iterations = 3000;  ///< Ipopt's default
  int hard_max_iterations = 3000;
  std::string ipopt_hessian = "exact";  ///< exact, convexified, gauss-newton or limited-memory
  bool no_polish = false;
  int threads = 0;  ///< of both solvers (0: one per core)
  int eks_max_sweeps = 0;  ///< 0: the scenario's
  std::vector<int> only_cases;  ///< empty: all
};

/// `rhomp validate reaction` (validation/reaction).
struct ValidateReactionOptions {
  std::string scenario;
  int trials = 20;
  unsigned seed = 1;
  std::string out;      ///< default results/<scenario name>/reaction
  double margin = 1.0;  ///< [s] each trial runs on this long after the expected detection
  std::string load = "none";  ///< a competing process beside each measured run: none, busy, alloc
};

/// `rhomp validate claims` (validation/claims).
struct ValidateClaimsOptions {
  std::string scenario;
  std::string out;        ///< default results/<scenario name>/claims
  double duration = 0.0;  ///< [s] 0: the scenario's
};

/// `rhomp validate stiffness` (validation/stiffness).
struct ValidateStiffnessOptions {
  std::string scenario;               ///< empty: models/scenarios/candy.yaml of the source tree
  std::string out;                    ///< default results/<scenario name>/stiffness
  std::string grid = "full";          ///< full or small
  std::vector<std::string> systems;   ///< empty: neuron, network, hierarchy
  std::string network_skill;          ///< empty: the skill with the most neurons driving only MPs
  double duration = 0.0;              ///< [s] of the replayed run, 0: the scenario's
  std::vector<double> tolerances;     ///< CVODE relative tolerances, empty: 1e-4, 1e-6
  double activation_tolerance = 0.01;
  int threads = 2;
};

/// `rhomp validate soak` (validation/soak).
struct ValidateSoakOptions {
  std::string scenario;
  double duration = 3600.0;  ///< [s] simulated
  unsigned seed = 1;
  std::string out;           ///< default results/<scenario name>/soak
};

int runInspect(const InspectOptions& options);
int runValidateEksIpopt(const ValidateEksIpoptOptions& options);
int runValidateReaction(const ValidateReactionOptions& options);
int runValidateClaims(const ValidateClaimsOptions& options);
int runValidateStiffness(const ValidateStiffnessOptions& options);
int runValidateSoak(const ValidateSoakOptions& options);
int runScenario(const RunOptions& options);
int runView(const ViewOptions& options);
int runFk(const FkOptions& options);

}  // namespace rhomp::app
