#pragma once
/// @file
/// The subcommands of `rhomp`, as plain functions of plain options (CLI11 stays in main.cpp).
/// Each returns the process exit code and throws InputError for bad input.

#include <string>

namespace rhomp::app {

struct InspectOptions {
  std::string urdf;
  std::string scene;  ///< optional: adds robot-environment pairs
  bool json = false;
  bool pairs = false;  ///< list every pair with its distance at the home configuration
};

struct FkOptions {
  std::string urdf;
  std::string q;      ///< comma-separated joint values, in `inspect` order
  std::string link;
  std::string point;  ///< optional "x,y,z" in the link frame
};

struct RunOptions {
  std::string scenario;
  std::string mode = "reactive";
  std::string plant = "dynamic";
  bool realtime = false;
  std::string out;  ///< default results/<scenario name>
};

/// `rhomp validate eks-ipopt` (validation/eks_vs_ipopt).
struct ValidateEksIpoptOptions {
  std::string scenario;
  int cases = 20;
  unsigned seed = 1;
  std::string out;  ///< default results/<scenario name>/eks-ipopt
  std::string object = "obstacle";
  double perturbation = 0.02;  ///< [m] per axis
  int horizon_steps = 0;       ///< 0: the scenario's
  int ipopt_max_iterations = 500;
  int hard_max_iterations = 200;
};

int runInspect(const InspectOptions& options);
int runValidateEksIpopt(const ValidateEksIpoptOptions& options);
int runScenario(const RunOptions& options);
int runFk(const FkOptions& options);

}  // namespace rhomp::app
