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
  std::string out;  ///< default results/<scenario name>
};

int runInspect(const InspectOptions& options);
int runScenario(const RunOptions& options);
int runFk(const FkOptions& options);

}  // namespace rhomp::app
