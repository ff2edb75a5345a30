/// The MP layer on the candy scenario: one control step (ODE advance + RMRC + collision) and its
/// parts, a kinematic prediction of 40 steps, and a reaction's first command. States are taken along the undisturbed run.
/// BM_ControllerReactiveLoop: 1000 run::Controller steps of candy.yaml's reactive mode from its
/// start, no hand seen, the commands executed exactly (validation/benchmarks/controller_step.py
/// times the same loop from Python).
/// Run: build/validation/benchmarks/bench_motion

#include <benchmark/benchmark.h>

#include "motion/hierarchy.hpp"
#include "run/controller.hpp"
#include "scenario/scenario.hpp"

namespace {

using namespace rhomp;

struct Fixture {
  scenario::Scenario scenario = scenario::loadScenario(std::string(RHOMP_SOURCE_DIR) + "/models/scenarios/candy-undisturbed.yaml");
  predict::SimulatorWorkspace workspace = scenario.simulator->createWorkspace();
  std::vector<predict::SimulationState> states;  ///< every 0.25 s of the run

  Fixture() {
    predict::SimulationState state = scenario.simulator->initialState(scenario.initial_q, workspace);
    for (int k = 0; k < static_cast<int>(scenario.duration / scenario.dt); ++k) {
      if (k % 10 == 0) states.push_back(state);
      scenario.simulator->step(state, 0.0, workspace);
    }
  }
  static Fixture& get() {
    static Fixture fixture;
    return fixture;
  }
};

void BM_CandyControlStep(benchmark::State& bench) {
  Fixture& f = Fixture::get();
  std::size_t i = 0;
  predict::SimulationState state = f.states[0];
  for (auto _ : bench) {
    bench.PauseTiming();
    state = f.states[i++ % f.states.size()];
    bench.ResumeTiming();
    f.scenario.simulator->step(state, 0.0, f.workspace);
  }
}
BENCHMARK(BM_CandyControlStep);

void BM_ControllerReactiveLoop(benchmark::State& bench) {
  const scenario::Scenario s = scenario::loadScenario(std::string(RHOMP_SOURCE_DIR) + "/models/scenarios/candy.yaml");
  for (auto _ : bench) {
    bench.PauseTiming();
    run::Controller controller(s, {run::RunMode::Reactive});
    Eigen::VectorXd q = s.initial_q;
    bench.ResumeTiming();
    for (int k = 0; k < 1000; ++k) q = controller.step(k * s.dt, q, std::nullopt).q;
    benchmark::DoNotOptimize(q.data());
  }
  bench.counters["us_per_step"] = benchmark::Counter(1000.0, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_ControllerReactiveLoop)->Unit(benchmark::kMillisecond);

/// The parts of a step, at the same states.
void BM_StepPart(benchmark::State& bench, int part) {
  Fixture& f = Fixture::get();
  const predict::KinematicSimulator& sim = *f.scenario.simulator;
  predict::SimulatorWorkspace& ws = f.workspace;
  std::size_t i = 0, narrow_phase = 0;
  for (auto _ : bench) {
    bench.PauseTiming();
    for (const robot::PairDistance& pair : ws.collision.pair) narrow_phase += pair.exact;
    predict::SimulationState state = f.states[i++ % f.states.size()];
    sim.evaluate(state, 0.0, ws);
    motion::placeObjects(state.world, ws.collision);
    const motion::TaskContext context{*f.scenario.robot, ws.kinematics, state.world.object_pose, state.world.carried_by};
    bench.ResumeTiming();
    switch (part) {
      case 0: f.scenario.robot->calcKinematics(ws.kinematics, state.q); break;
      case 1: f.scenario.motion->calcSignals(context, state.world, state.motion, 0.0, ws.motion); break;
      case 2: {
        motion::HierarchyDynamics dynamics(*f.scenario.motion, ws.motion);
        ws.integrator->advance(dynamics, state.t, f.scenario.dt, state.motion);
        break;
      }
      case 3:
        benchmark::DoNotOptimize(f.scenario.collision->calcCostAndGradient(ws.kinematics, ws.collision,
                                                                           f.scenario.rmrc->collisionParams(), ws.rmrc.cost_gradient));
        break;
      case 4:
        f.scenario.rmrc->calcStep(*f.scenario.motion, ws.motion, state.motion, ws.kinematics, ws.collision, f.scenario.dt, ws.rmrc);
        break;
    }
  }
  if (part == 3) bench.counters["narrow_phase_pairs"] = static_cast<double>(narrow_phase) / static_cast<double>(bench.iterations());
}
BENCHMARK_CAPTURE(BM_StepPart, kinematics, 0);
BENCHMARK_CAPTURE(BM_StepPart, signals_task_maps, 1);
BENCHMARK_CAPTURE(BM_StepPart, ode_advance, 2);
BENCHMARK_CAPTURE(BM_StepPart, collision_cost, 3);
BENCHMARK_CAPTURE(BM_StepPart, rmrc_with_collision, 4);

void BM_Prediction40Steps(benchmark::State& bench) {
  Fixture& f = Fixture::get();
  std::size_t i = 0;
  for (auto _ : bench) {
    const predict::Prediction prediction = f.scenario.simulator->predict(f.states[i++ % f.states.size()], 40, 0.0, f.workspace);
    benchmark::DoNotOptimize(prediction.q.data());
  }
}
BENCHMARK(BM_Prediction40Steps)->Unit(benchmark::kMicrosecond);

/// What a reaction of the receding horizon computes before its first command
/// (horizon/receding_horizon.cpp, k = 1): a copy of the state, one step of the MP layer executing
/// the current block's command (the state one step ahead), one MP step of the prediction.
void BM_ReactionFirstCommand(benchmark::State& bench) {
  Fixture& f = Fixture::get();
  std::size_t i = 0;
  for (auto _ : bench) {
    const predict::SimulationState& live = f.states[i++ % f.states.size()];
    predict::SimulationState ahead = live;
    f.scenario.simulator->stepTo(ahead, 1.0, live.q, f.workspace);
    f.scenario.simulator->step(ahead, 1.0, f.workspace);
    benchmark::DoNotOptimize(ahead.q.data());
  }
}
BENCHMARK(BM_ReactionFirstCommand)->Unit(benchmark::kMicrosecond);

}  // namespace
