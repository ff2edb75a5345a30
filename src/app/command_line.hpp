#pragma once
/// @file
/// The `rhomp` command line (CLI11): every subcommand's options parsed into the plain option
/// structs of commands.hpp. main.cpp runs what it parsed; the fuzz target tests/fuzz/fuzz_cli.cpp
/// parses hostile argument lists with it.

#include <iosfwd>

#include "app/commands.hpp"

namespace rhomp::app {

struct CommandLine {
  enum class Command { None, Inspect, Fk, Run, View, Keys, ValidateEksIpopt, ValidateReaction, ValidateClaims, ValidateStiffness, ValidateSoak, ValidateMerge };
  Command command = Command::None;
  /// >= 0: the parse ended the process (help or the version printed: 0, a parse error: 2).
  int exit_code = -1;
  InspectOptions inspect;
  FkOptions fk;
  RunOptions run;
  ViewOptions view;
  validation::EksIpoptOptions eks_ipopt;
  validation::ReactionOptions reaction;
  validation::ClaimsOptions claims;
  validation::StiffnessOptions stiffness;
  validation::SoakOptions soak;
  MergeOptions merge;
};

/// Parses argv (argv[0] the program). Help and the version go to `out`, a parse error as one
/// line "rhomp: error: ... (see rhomp --help)" to `err`.
CommandLine parseCommandLine(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace rhomp::app
