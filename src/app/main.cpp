/// @file
/// The `rhomp` command: parses the command line (app/command_line.hpp), runs the subcommand and
/// reports errors as one line on stderr.

#include <iostream>

#include "app/command_line.hpp"
#include "common/input_error.hpp"
#include "distributed/work_units.hpp"
#include "ode/integrator.hpp"

int main(int argc, char** argv) {
  using Command = rhomp::app::CommandLine::Command;
  const rhomp::app::CommandLine line = rhomp::app::parseCommandLine(argc, argv, std::cout, std::cerr);
  if (line.exit_code >= 0) return line.exit_code;
  try {
    switch (line.command) {
      case Command::Inspect: return rhomp::app::runInspect(line.inspect);
      case Command::Fk: return rhomp::app::runFk(line.fk);
      case Command::Run: return rhomp::app::runScenario(line.run);
      case Command::View: return rhomp::app::runView(line.view);
      case Command::Keys: return rhomp::app::runKeys();
      case Command::ValidateEksIpopt: return rhomp::app::runValidateEksIpopt(line.eks_ipopt);
      case Command::ValidateReaction: return rhomp::app::runValidateReaction(line.reaction);
      case Command::ValidateClaims: return rhomp::app::runValidateClaims(line.claims);
      case Command::ValidateStiffness: return rhomp::app::runValidateStiffness(line.stiffness);
      case Command::ValidateSoak: return rhomp::app::runValidateSoak(line.soak);
      case Command::ValidateMerge: return rhomp::app::runValidateMerge(line.merge);
      case Command::None: break;
    }
  } catch (const rhomp::InputError& error) {
    std::cerr << "rhomp: error: " << error.what() << "\n";
    rhomp::validation::abortOtherRanks(2);  // under mpirun: the other ranks would wait for this one
    return 2;
  } catch (const rhomp::ode::IntegrationError& error) {
    std::cerr << "rhomp: integration failed: " << error.what() << "\n";
    rhomp::validation::abortOtherRanks(4);
    return 4;
  } catch (const std::exception& error) {
    std::cerr << "rhomp: internal error: " << error.what() << "\n";
    rhomp::validation::abortOtherRanks(3);
    return 3;
  }
  return 1;
}
