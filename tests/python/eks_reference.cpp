/// The C++ side of tests/python/test_bindings.py's EKS check: the horizon problem the module's
/// HorizonProblem(scenario, steps=40) builds (the MP prediction from the scenario's initial
/// state, risk 0), solved by the EKS with its default settings on one thread. Prints the
/// objective, the sweeps and the states (column-major) as JSON. Usage: eks_reference SCENARIO
#include <iomanip>
#include <iostream>

#include <nlohmann/json.hpp>

#include "eks/extended_kalman_smoother.hpp"
#include "scenario/scenario.hpp"

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  using namespace rhomp;
  const scenario::Scenario s = scenario::loadScenario(argv[1]);
  predict::SimulatorWorkspace workspace = s.simulator->createWorkspace();
  const predict::SimulationState start = s.simulator->initialState(s.initial_q, workspace);
  const predict::Prediction prior = s.simulator->predict(start, 40, 0.0, workspace);
  const auto problem = scenario::makeHorizonProblem(s, prior);
  eks::EksSettings settings;
  settings.threads = 1;
  eks::ExtendedKalmanSmoother smoother(settings);
  const eks::EksResult result = smoother.solve(*problem, problem->priorStates());
  nlohmann::json out;
  out["objective"] = result.objective;
  out["sweeps"] = result.sweeps;
  out["states"] = std::vector<double>(result.states.data(), result.states.data() + result.states.size());
  std::cout << std::setprecision(17) << out.dump() << "\n";
  return 0;
}
