/// @file
/// `rhomp validate eks-ipopt SCENARIO [SCENARIO ...] [--sources kinematic,reactive,rho] [--cases N] [--seed S] [--out DIR] ...`.

#include <iostream>

#include "app/commands.hpp"
#include "eks_vs_ipopt/eks_vs_ipopt.hpp"

namespace rhomp::app {

int runValidateEksIpopt(const ValidateEksIpoptOptions& options) {
  validation::EksIpoptOptions settings;
  settings.scenario = options.scenarios.front();  // CLI11: at least one
  settings.more_scenarios.assign(options.scenarios.begin() + 1, options.scenarios.end());
  settings.sources = options.sources;
  settings.cases = options.cases;
  settings.seed = options.seed;
  settings.out = options.out;
  settings.object = options.object;
  settings.perturbation = options.perturbation;
  settings.horizon_steps = options.horizon_steps;
  settings.ipopt_max_iterations = options.ipopt_max_iterations;
  settings.hard_max_iterations = options.hard_max_iterations;
  settings.hessian = options.ipopt_hessian == "gauss-newton"     ? ipopt::HessianMode::GaussNewton
                     : options.ipopt_hessian == "limited-memory" ? ipopt::HessianMode::LimitedMemory
                     : options.ipopt_hessian == "convexified"    ? ipopt::HessianMode::Convexified
                                                                 : ipopt::HessianMode::Exact;
  settings.polish = !options.no_polish;
  settings.threads = options.threads;
  settings.eks_max_sweeps = options.eks_max_sweeps;
  settings.only_cases = options.only_cases;
  const validation::EksIpoptSummary summary = validation::runEksIpoptValidation(settings, std::cerr);
  std::cout << validation::summaryJson(summary, settings) << "\n";
  std::cerr << "rhomp: results are in " << summary.out << "/ (cases.csv, summary.json, summary.md)\n";
  return 0;
}

}  // namespace rhomp::app
