/// The horizon optimizer on the candy scenario (issue 4's figures): the EKS for T_h = 80 from
/// the prior (cold) and from the previous block's solution shifted by T_s (warm, as the receding
/// horizon runs it), Ipopt on the same problems, and the EKS for T_h = 40 .. 320. The problems are
/// the blocks of the optimized candy run at 2, 6, 10 and 14 s (reaching, grasping, carrying,
/// placing); each benchmark cycles through them.
/// Run: build/validation/benchmarks/bench_optimizer --benchmark_repetitions=3

#include <chrono>
#include <memory>

#include <benchmark/benchmark.h>

#include "eks/extended_kalman_smoother.hpp"
#include "horizon/block_planner.hpp"
#include "ipopt/ipopt_solver.hpp"
#include "scenario/scenario.hpp"

namespace {

using namespace rhomp;

/// One horizon problem and the warm start the receding horizon would give it (not movable: the
/// problem refers to the prior).
struct Case {
  Case() = default;
  Case(const Case&) = delete;
  predict::Prediction prior;
  std::unique_ptr<problem::HorizonProblem> problem;
  Eigen::MatrixXd warm;  ///< the previous block's solution shifted by T_s (x_0 and the tail from the prior)
};

struct Fixture {
  scenario::Scenario scenario = scenario::loadScenario(std::string(RHOMP_SOURCE_DIR) + "/models/scenarios/candy.yaml");
  std::vector<predict::SimulationState> block_starts;  ///< states of the optimized run at 2, 6, 10, 14 s
  std::vector<Eigen::MatrixXd> previous_solutions;     ///< the block before each, optimized

  Fixture() {
    // The optimized run, sequential as `rhomp run --mode optimized` (without the hand: its risk
    // only moves the ODE, and the benchmark's problems should not depend on tracking noise).
    const scenario::Scenario& s = scenario;
    predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
    predict::SimulationState state = s.simulator->initialState(s.initial_q, ws);
    horizon::BlockPlanner planner(s);
    Eigen::MatrixXd previous;
    for (int block = 0; block <= 14; ++block) {
      const horizon::BlockPlan& plan = planner.plan(state, 0.0, block > 0 ? &previous : nullptr);
      previous = plan.result.states;
      if (block % 4 == 1) previous_solutions.push_back(plan.result.states);
      for (int k = 1; k <= s.block_steps; ++k) s.simulator->stepTo(state, 0.0, plan.q(k), ws);
      if (block % 4 == 1) block_starts.push_back(state);
    }
  }
  static Fixture& get() {
    static Fixture fixture;
    return fixture;
  }

  std::unique_ptr<Case> makeCase(std::size_t i, int horizon_steps) {
    const scenario::Scenario& s = scenario;
    predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
    auto result = std::make_unique<Case>();
    Case& c = *result;
    c.prior = s.simulator->predict(block_starts[i], horizon_steps, 0.0, ws);
    c.problem = scenario::makeHorizonProblem(s, c.prior);
    c.warm = c.problem->priorStates();
    if (horizon_steps == s.horizon_steps) c.warm = horizon::BlockPlanner::warmStart(previous_solutions[i], c.warm, s.block_steps);
    return result;
  }
};

/// EKS with the scenario's settings; `warm`: from the shifted previous solution. A fixed number
/// of iterations, a multiple of the four problems, so that every variant sees the same ones.
void BM_Eks(benchmark::State& bench, int horizon_steps, bool warm) {
  Fixture& f = Fixture::get();
  std::vector<std::unique_ptr<Case>> cases;
  for (std::size_t i = 0; i < f.block_starts.size(); ++i) cases.push_back(f.makeCase(i, horizon_steps));
  const eks::ExtendedKalmanSmoother smoother(f.scenario.optimizer.eks);
  std::size_t i = 0;
  double sweeps = 0, linearizations = 0, objective = 0;
  for (auto _ : bench) {
    const Case& c = *cases[i++ % cases.size()];
    const eks::EksResult result = smoother.solve(*c.problem, warm ? c.warm : c.problem->priorStates());
    sweeps += result.sweeps;
    linearizations += result.transition_linearizations;
    objective += result.objective;
  }
  const double runs = static_cast<double>(bench.iterations());
  bench.counters["sweeps"] = sweeps / runs;
  bench.counters["df_dx_per_step"] = linearizations / runs / (horizon_steps - 1);
  bench.counters["objective"] = objective / runs;  // mean J at the end: cold and warm solve the same problems
}
BENCHMARK_CAPTURE(BM_Eks, T80_cold, 80, false)->Unit(benchmark::kMillisecond)->Iterations(8);
BENCHMARK_CAPTURE(BM_Eks, T80_warm, 80, true)->Unit(benchmark::kMillisecond)->Iterations(8);
BENCHMARK_CAPTURE(BM_Eks, T40_cold, 40, false)->Unit(benchmark::kMillisecond)->Iterations(8);
BENCHMARK_CAPTURE(BM_Eks, T160_cold, 160, false)->Unit(benchmark::kMillisecond)->Iterations(8);
BENCHMARK_CAPTURE(BM_Eks, T320_cold, 320, false)->Unit(benchmark::kMillisecond)->Iterations(4);

/// One EKS sweep (linearization + block-tridiagonal solve) from the prior, per horizon length:
/// the per-step cost without the stopping rule's influence.
void BM_EksSweep(benchmark::State& bench, int horizon_steps) {
  Fixture& f = Fixture::get();
  const std::unique_ptr<Case> c = f.makeCase(0, horizon_steps);
  const Eigen::MatrixXd x = c->problem->priorStates();
  for (auto _ : bench) benchmark::DoNotOptimize(eks::ExtendedKalmanSmoother::calcStep(*c->problem, x, 1e-3));
  bench.counters["steps_per_s"] = benchmark::Counter(horizon_steps, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK_CAPTURE(BM_EksSweep, T40, 40)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_EksSweep, T80, 80)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_EksSweep, T160, 160)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_EksSweep, T320, 320)->Unit(benchmark::kMillisecond);

/// Ipopt (soft formulation, Gauss-Newton Hessian, tol 1e-8) from the prior: the ground truth.
void BM_Ipopt(benchmark::State& bench, int horizon_steps, ipopt::HessianMode hessian) {
  Fixture& f = Fixture::get();
  std::vector<std::unique_ptr<Case>> cases;
  for (std::size_t i = 0; i < f.block_starts.size(); ++i) cases.push_back(f.makeCase(i, horizon_steps));
  ipopt::IpoptSettings settings;
  settings.hessian = hessian;
  const ipopt::IpoptSolver solver(settings);
  const eks::ExtendedKalmanSmoother smoother(f.scenario.optimizer.eks);
  std::size_t i = 0;
  double iterations = 0, gap = 0;
  for (auto _ : bench) {
    const Case& c = *cases[i++ % cases.size()];
    const ipopt::IpoptResult result = solver.solve(*c.problem, c.problem->priorStates());
    iterations += result.iterations;
    bench.PauseTiming();
    gap += (smoother.solve(*c.problem, c.problem->priorStates()).objective - result.objective) / std::abs(result.objective);
    bench.ResumeTiming();
  }
  const double runs = static_cast<double>(bench.iterations());
  bench.counters["iterations"] = iterations / runs;
  bench.counters["eks_gap"] = gap / runs;
}
BENCHMARK_CAPTURE(BM_Ipopt, T80_gauss_newton, 80, ipopt::HessianMode::GaussNewton)->Unit(benchmark::kMillisecond)->Iterations(4);
BENCHMARK_CAPTURE(BM_Ipopt, T80_lbfgs, 80, ipopt::HessianMode::LimitedMemory)->Unit(benchmark::kMillisecond)->Iterations(4);

}  // namespace
