#pragma once
/// @file
/// The subcommands of `rhomp`, as plain functions of plain options (CLI11 stays in command_line.cpp).
/// Each returns the process exit code and throws InputError for bad input.

#include <string>
#include <vector>

#include "claims/claims_options.hpp"
#include "eks_vs_ipopt/eks_vs_ipopt.hpp"
#include "reaction/reaction_latency.hpp"
#include "soak/soak.hpp"
#include "stiffness/stiffness.hpp"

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

int runInspect(const InspectOptions& options);
/// The studies of validation/ (their options structs are theirs: the command line fills them).
int runValidateEksIpopt(const validation::EksIpoptOptions& options);
int runValidateReaction(const validation::ReactionOptions& options);
int runValidateClaims(const validation::ClaimsOptions& options);
int runValidateStiffness(const validation::StiffnessOptions& options);
int runValidateSoak(const validation::SoakOptions& options);

/// `rhomp validate merge`: shard folders of one study joined (validation::mergeEksIpoptShards).
struct MergeOptions {
  std::vector<std::string> folders;
  std::string out;
};
int runValidateMerge(const MergeOptions& options);
int runScenario(const RunOptions& options);
int runView(const ViewOptions& options);
/// `rhomp keys`: prints the scenario format's key reference (Markdown).
int runKeys();
int runFk(const FkOptions& options);

}  // namespace rhomp::app
