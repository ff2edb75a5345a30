/// The horizon optimizer on the candy scenario: the EKS for T_h = 80 from the prior (cold) and
/// from what the receding horizon starts it from (warm: the previous block's solution shifted,
/// where its J is below the prior's, else the prior; counter warm_started), on 1 and 2
/// threads; one sweep for T_h = 40 .. 320; the transition's derivative df/dx of one time step,
/// exact against forward differences; the MP layer's control step (the unit of the ratio
/// "warm solve / control step"); Ipopt on the same problems. The problems are the blocks of the
/// optimized candy run at 2, 6, 10 and 14 s (reaching, grasping, carrying, placing); each
/// benchmark cycles through them.
/// Run: build/validation/benchmarks/bench_optimizer; 1 against 2 threads beside a busy process or
/// a running `rhomp run --mode rho`: validation/benchmarks/contention.sh [busy|rho|none].
/// RHOMP_BENCH_EKS_SCENARIO=FILE solves the same problems (always candy.yaml's) with FILE's
/// optimizer.eks settings: an A/B of EKS settings on identical problems.

#include <cstdlib>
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
  std::unique_ptr<optimize::HorizonProblem> problem;
  Eigen::MatrixXd warm;  ///< what BlockPlanner::plan starts from: the warm start of the block before, or the prior
  bool warm_started = false;  ///< the warm start's J was below the prior's
};

struct Fixture {
  scenario::Scenario scenario = scenario::loadScenario(std::string(RHOMP_SOURCE_DIR) + "/models/scenarios/candy.yaml");
  std::vector<predict::SimulationState> block_starts;  ///< states of the optimized run at 2, 6, 10, 14 s
  std::vector<horizon::BlockPlan> previous_plans;      ///< the block before each, optimized

  Fixture() {
    // The optimized run, sequential as `rhomp run --mode optimized` (without the hand: its risk
    // only moves the ODE, and the benchmark's problems should not depend on tracking noise).
    const scenario::Scenario& s = scenario;
    predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
    predict::SimulationState state = s.simulator->initialState(s.initial_q, ws);
    horizon::BlockPlanner planner(scenario::horizonConfig(s));
    for (int block = 0; block <= 14; ++block) {
      const horizon::BlockPlan& plan = planner.plan(state, 0.0, block > 0 ? &previous_plans.back().result.states : nullptr);
      previous_plans.push_back(plan);
      for (int k = 1; k <= s.block_steps; ++k) s.simulator->stepTo(state, 0.0, plan.q(k), ws);
      if (block % 4 == 1) block_starts.push_back(state);
    }
  }
  /// The settings the benchmarks solve with (RHOMP_BENCH_EKS_SCENARIO, else the scenario's).
  eks::EksSettings eks = [this] {
    const char* file = std::getenv("RHOMP_BENCH_EKS_SCENARIO");
    return file && *file ? scenario::loadScenario(file).optimizer.eks : scenario.optimizer.eks;
  }();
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
    if (horizon_steps == s.horizon_steps) {  // as BlockPlanner::plan chooses
      auto data = c.problem->createData();
      const Eigen::MatrixXd warm = horizon::BlockPlanner::warmStart(*c.problem, *data, previous_plans[4 * i + 1].result.states, s.block_steps);
      c.warm_started = c.problem->calcObjective(*data, warm) < c.problem->calcObjective(*data, c.warm);
      if (c.warm_started) c.warm = warm;
    }
    return result;
  }
};

/// EKS with the scenario's settings on `threads` (range 1); `warm`: from the warm start. A fixed
/// number of iterations, a multiple of the four problems, so that every variant sees the same ones.
void BM_Eks(benchmark::State& bench, int horizon_steps, bool warm) {
  Fixture& f = Fixture::get();
  std::vector<std::unique_ptr<Case>> cases;
  for (std::size_t i = 0; i < f.block_starts.size(); ++i) cases.push_back(f.makeCase(i, horizon_steps));
  eks::EksSettings settings = f.eks;
  settings.threads = static_cast<int>(bench.range(0));
  eks::ExtendedKalmanSmoother smoother(settings);
  std::size_t i = 0;
  double sweeps = 0, linearizations = 0, passes = 0, transitions = 0, objective = 0, linearize = 0, factorize = 0, evaluate = 0,
         warm_started = 0;
  for (auto _ : bench) {
    const Case& c = *cases[i++ % cases.size()];
    const eks::EksResult result = smoother.solve(*c.problem, warm ? c.warm : c.problem->priorStates());
    sweeps += result.sweeps;
    warm_started += warm && c.warm_started;
    passes += result.forward_passes;
    transitions += result.transition_linearizations;
    linearizations += result.linearizations;
    objective += result.objective;
    linearize += result.times.linearize;
    factorize += result.times.factorize;
    evaluate += result.times.evaluate;
  }
  const double runs = static_cast<double>(bench.iterations());
  bench.counters["sweeps"] = sweeps / runs;
  if (warm) bench.counters["warm_started"] = warm_started / runs;  // fraction of solves the warm start served
  bench.counters["linearizations"] = linearizations / runs;
  bench.counters["factorizations"] = passes / runs;  // incl. the re-solves with variables fixed on the domain's faces
  bench.counters["transition_derivatives"] = transitions / runs;  // df_t/dx_t evaluated (the others reused)
  bench.counters["objective"] = objective / runs;  // mean J at the end: cold and warm solve the same problems
  bench.counters["linearize_ms"] = linearize / runs;
  bench.counters["factorize_ms"] = factorize / runs;
  bench.counters["evaluate_ms"] = evaluate / runs;
}
BENCHMARK_CAPTURE(BM_Eks, T80_cold, 80, false)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->Iterations(8)->UseRealTime();
BENCHMARK_CAPTURE(BM_Eks, T80_warm, 80, true)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->Iterations(8)->UseRealTime();
BENCHMARK_CAPTURE(BM_Eks, T40_cold, 40, false)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->Iterations(8)->UseRealTime();
BENCHMARK_CAPTURE(BM_Eks, T160_cold, 160, false)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->Iterations(8)->UseRealTime();
BENCHMARK_CAPTURE(BM_Eks, T320_cold, 320, false)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->Iterations(4)->UseRealTime();

/// One EKS sweep (linearization with the forward pass, and the backward pass) from the prior,
/// per horizon length: the per-step cost without the stopping rule's influence.
void BM_EksSweep(benchmark::State& bench, int horizon_steps) {
  Fixture& f = Fixture::get();
  const std::unique_ptr<Case> c = f.makeCase(0, horizon_steps);
  const Eigen::MatrixXd x = c->problem->priorStates();
  eks::EksSettings settings = f.eks;
  settings.threads = static_cast<int>(bench.range(0));
  eks::ExtendedKalmanSmoother smoother(settings);
  for (auto _ : bench) benchmark::DoNotOptimize(smoother.calcStep(*c->problem, x, 1e-3));
  bench.counters["steps_per_s"] = benchmark::Counter(horizon_steps, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK_CAPTURE(BM_EksSweep, T40, 40)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_EksSweep, T80, 80)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_EksSweep, T160, 160)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_EksSweep, T320, 320)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();

/// df/dx of one time step (the transition's derivative, eq. 11), exact or by forward
/// differences, cycling through the steps of the four problems; and the value f alone.
void BM_TransitionDerivative(benchmark::State& bench, optimize::TransitionDerivative derivative, bool value_only) {
  Fixture& f = Fixture::get();
  std::vector<std::unique_ptr<Case>> cases;
  for (std::size_t i = 0; i < f.block_starts.size(); ++i) cases.push_back(f.makeCase(i, 80));
  const scenario::Scenario& s = f.scenario;
  const optimize::Transition transition(*s.simulator, derivative);
  optimize::TransitionData data = transition.createData();
  const int dof = s.robot->dof(), mps = static_cast<int>(s.motion->mps().size());
  Eigen::VectorXd next(dof);
  Eigen::MatrixXd jacobian_q(dof, dof), jacobian_a(dof, mps);
  std::size_t k = 0;
  for (auto _ : bench) {
    const Case& c = *cases[(k / 79) % cases.size()];
    const int t = static_cast<int>(k++ % 79);
    if (value_only)
      transition.calc(data, c.prior.states[t], c.prior.commands[t], c.prior.q.col(t), c.prior.activation.col(t), next);
    else
      transition.calcDiff(data, c.prior.states[t], c.prior.commands[t], c.prior.q.col(t), c.prior.activation.col(t), next,
                          jacobian_q, jacobian_a);
    benchmark::DoNotOptimize(next.data());
  }
}
BENCHMARK_CAPTURE(BM_TransitionDerivative, exact, optimize::TransitionDerivative::Exact, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_TransitionDerivative, forward_differences, optimize::TransitionDerivative::FiniteDifferences, false)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_TransitionDerivative, value, optimize::TransitionDerivative::Exact, true)->Unit(benchmark::kMicrosecond);

/// The MP layer's control step along the candy run (bench_motion's BM_CandyControlStep on the
/// optimized run's block starts and the steps after them): the unit of "warm solve / control step".
void BM_CandyControlStep(benchmark::State& bench) {
  Fixture& f = Fixture::get();
  const scenario::Scenario& s = f.scenario;
  predict::SimulatorWorkspace ws = s.simulator->createWorkspace();
  std::vector<predict::SimulationState> states;
  for (predict::SimulationState state : f.block_starts)
    for (int k = 0; k < 40; ++k, s.simulator->step(state, 0.0, ws)) states.push_back(state);
  std::size_t i = 0;
  predict::SimulationState state = states[0];
  for (auto _ : bench) {
    bench.PauseTiming();
    state = states[i++ % states.size()];
    bench.ResumeTiming();
    s.simulator->step(state, 0.0, ws);
  }
}
BENCHMARK(BM_CandyControlStep);

/// Ipopt (soft formulation, tol 1e-8, 500 iterations) from the prior, per Hessian: the ground truth.
void BM_Ipopt(benchmark::State& bench, int horizon_steps, ipopt::HessianMode hessian) {
  Fixture& f = Fixture::get();
  std::vector<std::unique_ptr<Case>> cases;
  for (std::size_t i = 0; i < f.block_starts.size(); ++i) cases.push_back(f.makeCase(i, horizon_steps));
  ipopt::IpoptSettings settings;
  settings.hessian = hessian;
  const ipopt::IpoptSolver solver(settings);
  eks::ExtendedKalmanSmoother smoother(f.eks);
  std::size_t i = 0;
  double iterations = 0, gap = 0, converged = 0;
  for (auto _ : bench) {
    const Case& c = *cases[i++ % cases.size()];
    const ipopt::IpoptResult result = solver.solve(*c.problem, c.problem->priorStates());
    iterations += result.iterations;
    converged += result.success;
    bench.PauseTiming();
    gap += (smoother.solve(*c.problem, c.problem->priorStates()).objective - result.objective) / std::abs(result.objective);
    bench.ResumeTiming();
  }
  const double runs = static_cast<double>(bench.iterations());
  bench.counters["iterations"] = iterations / runs;
  bench.counters["eks_gap"] = gap / runs;
  bench.counters["converged"] = converged / runs;  // fraction of solves that converged within 500 iterations
}
BENCHMARK_CAPTURE(BM_Ipopt, T80_exact, 80, ipopt::HessianMode::Exact)->Unit(benchmark::kMillisecond)->Iterations(4);
BENCHMARK_CAPTURE(BM_Ipopt, T80_convexified, 80, ipopt::HessianMode::Convexified)->Unit(benchmark::kMillisecond)->Iterations(4);
BENCHMARK_CAPTURE(BM_Ipopt, T80_gauss_newton, 80, ipopt::HessianMode::GaussNewton)->Unit(benchmark::kMillisecond)->Iterations(4);
BENCHMARK_CAPTURE(BM_Ipopt, T80_lbfgs, 80, ipopt::HessianMode::LimitedMemory)->Unit(benchmark::kMillisecond)->Iterations(4);

}  // namespace
