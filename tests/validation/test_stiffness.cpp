/// `rhomp validate stiffness` on the small grid: the outputs, the single neuron's predicted
/// stability bound against the measured one, the kinematic record against `rhomp run`, the
/// skill network, and the input errors.

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/input_error.hpp"
#include "run/closed_loop_run.hpp"
#include "scenario/scenario.hpp"
#include "stiffness/replay.hpp"
#include "stiffness/stiffness.hpp"
#include "test_support.hpp"

using namespace rhomp;

namespace {

int lines(const std::string& text) { return static_cast<int>(std::count(text.begin(), text.end(), '\n')); }

}  // namespace

TEST(StiffnessStudy, SmallGridRunsAndTheNeuronBoundMatchesTheMeasuredOne) {
  const test::TempFile folder("unused", "");
  validation::StiffnessOptions options;
  options.scenario = test::sourcePath("models/scenarios/candy.yaml");
  options.grid = "small";
  options.duration = 3.0;  // 120 control steps of the candy run
  options.out = folder.dir() + "/out";
  std::ostringstream progress;
  const validation::StiffnessSummary summary = validation::runStiffnessStudy(options, progress);

  // Grid: neuron 11 tau x 2 kappa x 1 S, replays 5 tau x 1 kappa; ten integrators each (Euler,
  // RK4, and CVODE BDF and Adams, ARKODE ERK and DIRK at two tolerances).
  ASSERT_EQ(summary.tau_grid_neuron.size(), 11u);
  ASSERT_EQ(summary.tau_grid_replay.size(), 5u);
  EXPECT_EQ(summary.cells.size(), (11u * 2 + 2 * 5) * 10);
  EXPECT_EQ(summary.replay_steps, 120);
  EXPECT_EQ(summary.network_skill, "transport_and_place");

  // The single neuron: the linearized bound at the fixed points matches the measured divergence
  // boundary within one grid cell, for Euler and RK4 and each kappa.
  int neuron_boundaries = 0;
  for (const validation::StabilityBoundary& b : summary.boundaries) {
    if (b.system != "neuron") continue;
    ++neuron_boundaries;
    EXPECT_TRUE(b.agrees) << b.integrator << " kappa " << b.kappa << ": predicted cell " << b.predicted_cell << ", measured "
                          << b.measured_cell;
    EXPECT_GT(b.measured_cell, 0) << "explicit methods diverge at the smallest tau (4 ms)";
    EXPECT_LT(b.measured_cell, 11) << "and stay bounded at the largest";
  }
  EXPECT_EQ(neuron_boundaries, 4);
  // kappa = 0: tau >= dt / 2 (Euler) and dt / 2.785 (RK4).
  for (const validation::StabilityBoundary& b : summary.boundaries)
    if (b.system == "neuron" && b.kappa == 0.0) {
      EXPECT_NEAR(b.predicted_tau, b.integrator == "euler" ? 0.0125 : 0.025 / 2.7853, 2e-4) << b.integrator;
    }

  // Every cell: the adaptive methods (CVODE, ARKODE) stay bounded; the fixed-step ones diverge
  // only below their bound; a diverged or failed cell says why; counts are consistent.
  for (const validation::StiffnessCell& c : summary.cells) {
    if (c.integrator.rfind("cvode", 0) == 0 || c.integrator.rfind("arkode", 0) == 0) {
      EXPECT_EQ(c.status, "bounded") << c.system << " " << c.integrator << " tau " << c.tau << ": " << c.reason;
      EXPECT_GE(c.steps, c.control_steps);
      EXPECT_TRUE(std::isinf(c.step_limit));
    } else {
      EXPECT_EQ(c.steps, c.completed_steps) << "one step per control step";
      EXPECT_EQ(c.rhs_evaluations, (c.integrator == "rk4" ? 4 : 1) * c.steps);
      EXPECT_EQ(c.jacobian_evaluations, 0);
    }
    EXPECT_EQ(c.status != "bounded", !c.reason.empty()) << c.reason;
    if (c.status == "bounded") {
      EXPECT_EQ(c.completed_steps, c.control_steps);
    }
    EXPECT_EQ(c.accurate, c.status == "bounded" && c.activation_error_max <= options.activation_tolerance);
    if (c.integrator.find("cvode_bdf") == 0 || c.integrator.find("arkode_dirk") == 0) {
      EXPECT_GT(c.jacobian_evaluations, 0) << c.integrator;
    }
  }
  // The replays at kappa = 0: the boundary of the eigenvalues along the run matches the measured one.
  for (const validation::StabilityBoundary& b : summary.boundaries)
    if (b.system != "neuron") {
      EXPECT_TRUE(b.eigen_agrees) << b.system << " " << b.integrator;
    }

  // The spectrum of the full hierarchy at the scenario's cell, and the reference check.
  ASSERT_EQ(summary.spectra.size(), 2u);
  const validation::SpectrumStats& hierarchy = summary.spectra[1];
  EXPECT_EQ(hierarchy.system, "hierarchy");
  EXPECT_EQ(hierarchy.samples, 120);
  EXPECT_GE(hierarchy.ratio_max, hierarchy.ratio_median);
  EXPECT_GE(hierarchy.ratio_median, 1.0);
  // The MP attractors' tracking gain 10 1/s sets the explicit limits at tau = 0.15 s.
  EXPECT_NEAR(hierarchy.euler_step_limit, 0.2, 0.01);
  EXPECT_NEAR(hierarchy.rk4_step_limit, 0.2785, 0.01);
  ASSERT_EQ(summary.reference_checks.size(), 2u);
  for (const validation::ReferenceCheck& c : summary.reference_checks) EXPECT_LT(c.state_difference, 1e-4) << c.system;

  // The recommendation is the fastest eligible hierarchy cell at the scenario's tau and kappa
  // (accurate, an explicit method's stability margin >= 2) by this run's own times, and the
  // scenario's integrator is eligible there (which one is fastest is measured, not tested).
  const scenario::Scenario candy = scenario::loadScenario(options.scenario);
  const validation::StiffnessCell* recommended = nullptr;
  std::vector<const validation::StiffnessCell*> eligible;
  for (const validation::StiffnessCell& c : summary.cells)
    if (c.system == "hierarchy" && std::abs(c.tau - summary.tau) <= 1e-12 * summary.tau && c.kappa == summary.kappa && c.accurate &&
        std::min(c.step_limit, c.eigen_step_limit) / summary.dt >= 2.0) {
      eligible.push_back(&c);
      if (c.integrator == summary.recommendation.integrator) recommended = &c;
    }
  ASSERT_NE(recommended, nullptr) << summary.recommendation.reason;
  EXPECT_GE(summary.recommendation.stability_margin, 2.0);
  bool scenario_eligible = false;
  for (const validation::StiffnessCell* c : eligible) {
    EXPECT_GE(c->time_ms, recommended->time_ms) << c->integrator;
    scenario_eligible = scenario_eligible || c->integrator.rfind(ode::toString(candy.integrator.method), 0) == 0;
  }
  EXPECT_TRUE(scenario_eligible) << ode::toString(candy.integrator.method) << ": " << summary.recommendation.reason;

  // Outputs.
  const std::string cells = test::readFile(options.out + "/cells.csv");
  EXPECT_EQ(lines(cells), 1 + static_cast<int>(summary.cells.size()));
  EXPECT_EQ(cells.rfind("system,tau_s,kappa,stimulus,integrator,status,", 0), 0u);
  EXPECT_EQ(lines(test::readFile(options.out + "/boundaries.csv")), 1 + static_cast<int>(summary.boundaries.size()));
  EXPECT_EQ(lines(test::readFile(options.out + "/spectrum.csv")), 1 + 2 * 120);
  EXPECT_EQ(lines(test::readFile(options.out + "/spectrum_grid.csv")), 1 + 2 * 5);
  const nlohmann::json json = nlohmann::json::parse(test::readFile(options.out + "/summary.json"));
  for (const char* key : {"cells", "boundaries", "spectra", "recommendation", "run_time_s", "tau_grid_neuron_s", "reference_checks",
                          "neuron_boundaries_agreeing", "status_counts", "own_cell"})
    EXPECT_TRUE(json.contains(key)) << key;
  EXPECT_EQ(json["neuron_boundaries_agreeing"], json["neuron_boundaries"]);
  const std::string md = test::readFile(options.out + "/summary.md");
  for (const char* heading : {"## At the scenario's tau and kappa", "## hierarchy: max activation error", "## Explicit stability at dt",
                              "## Stiffness along the replayed run", "## Recommendation"})
    EXPECT_NE(md.find(heading), std::string::npos) << heading;
  const std::string text = progress.str();
  EXPECT_NE(text.find("stiffness: neuron kappa 0:"), std::string::npos) << text;
  EXPECT_NE(text.find("stiffness: hierarchy tau 0.15 kappa 0:"), std::string::npos) << text;
}

TEST(StiffnessStudy, RecordIsTheReactiveKinematicRun) {
  scenario::Scenario sc = scenario::loadScenario(test::sourcePath("models/scenarios/candy.yaml"));
  sc.duration = 3.0;  // the hand reaches in from t = 1 s: the risk is in the record
  const test::TempFile folder("unused", "");
  run::runClosedLoop(sc, run::RunOptions{run::RunMode::Reactive, plant::PlantKind::Kinematic, false}, folder.dir());
  const validation::KinematicRecord record = validation::recordKinematicRun(sc, 120);
  ASSERT_EQ(record.steps(), 120);
  // run.csv's a_<mp> columns (6 significant digits) are the record's activations.
  std::ifstream csv(folder.dir() + "/run.csv");
  std::string header, row;
  std::getline(csv, header);
  std::vector<std::string> names;
  std::stringstream columns(header);
  for (std::string name; std::getline(columns, name, ',');) names.push_back(name);
  double largest_risk = 0.0;
  for (int k = 0; k < 120 && std::getline(csv, row); ++k) {
    std::stringstream fields(row);
    std::vector<std::string> values;
    for (std::string value; std::getline(fields, value, ',');) values.push_back(value);
    for (std::size_t i = 0; i < sc.motion->mps().size(); ++i) {
      const auto at = std::find(names.begin(), names.end(), "a_" + sc.motion->mps()[i].name) - names.begin();
      EXPECT_NEAR(std::stod(values[at]), record.activation(static_cast<Eigen::Index>(i), k), 2e-6) << names[at] << " step " << k;
    }
    const auto risk = std::find(names.begin(), names.end(), "risk") - names.begin();
    // run.csv's risk is the step's; the record holds it for the same step.
    EXPECT_NEAR(std::stod(values[risk]), record.risk[k], 2e-6) << "step " << k;
    largest_risk = std::max(largest_risk, record.risk[k]);
  }
  EXPECT_GT(largest_risk, 0.5);

  // Replaying the record with the scenario's own integrator reproduces the run.
  const validation::Replay again = validation::replay(record, *sc.robot, *sc.motion, sc.integrator);
  ASSERT_EQ(again.completed, 120);
  EXPECT_LT((again.activation.rightCols(120) - record.activation).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(StiffnessStudy, SubNetworkOfOneSkill) {
  const scenario::Scenario sc = scenario::loadScenario(test::sourcePath("models/scenarios/candy.yaml"));
  EXPECT_EQ(validation::defaultNetworkSkill(*sc.motion), "transport_and_place");
  const auto network = validation::subNetwork(*sc.motion, "transport_and_place");
  EXPECT_EQ(network->numNeurons(), 6);
  EXPECT_EQ(network->mps().size(), 6u);
  EXPECT_EQ(network->skills().size(), 1u);
  EXPECT_EQ(network->stateDimension(), 6 + 3 + 3 + 2 + 2 + 3 + 3);
  // A skill with skill children keeps its sub-skills: pick_and_place drives three of them.
  const auto deeper = validation::subNetwork(*sc.motion, "pick_and_place");
  EXPECT_EQ(deeper->skills().size(), 4u);
  EXPECT_EQ(deeper->numNeurons(), 3 + 3 + 4 + 6);
  EXPECT_THROW(validation::subNetwork(*sc.motion, "no_such_skill"), InputError);
  EXPECT_THROW(validation::subNetwork(*sc.motion, "main"), InputError);
}

TEST(StiffnessStudy, BadInputIsAClearError) {
  validation::StiffnessOptions options;
  options.scenario = test::sourcePath("models/scenarios/candy.yaml");
  options.grid = "huge";
  EXPECT_THROW(options.validate(), InputError);
  options.grid = "small";
  options.systems = {"neuron", "pendulum"};
  EXPECT_THROW(options.validate(), InputError);
  options.systems = {"network"};
  options.network_skill = "no_such_skill";
  std::ostringstream progress;
  EXPECT_THROW(validation::runStiffnessStudy(options, progress), InputError);

  auto [code, err] = test::runRhomp("validate stiffness --grid huge");
  EXPECT_EQ(code, 2);
  EXPECT_NE(err.find("--grid must be 'full' or 'small', got 'huge'"), std::string::npos) << err;
  std::tie(code, err) = test::runRhomp("validate stiffness /no/such/scenario.yaml --grid small");
  EXPECT_EQ(code, 2);
  EXPECT_NE(err.find("/no/such/scenario.yaml"), std::string::npos) << err;
  std::tie(code, err) = test::runRhomp("validate stiffness --tolerances 0.5");
  EXPECT_EQ(code, 2);
  EXPECT_NE(err.find("--tolerances"), std::string::npos) << err;
  std::tie(code, err) = test::runRhomp("validate stiffness --methods rk4,leapfrog");
  EXPECT_EQ(code, 2);
  EXPECT_NE(err.find("--methods: unknown integrator 'leapfrog'"), std::string::npos) << err;
}

namespace {
/// A CSV's lines with the columns time_ms and rank emptied: what repeats between runs.
std::vector<std::string> rowsWithoutTimes(const std::string& path) {
  return test::csvRowsWithout(path, [](const std::string& name) { return name == "time_ms" || name == "rank"; });
}
}  // namespace

TEST(StiffnessStudy, ShardsAndAResumedShardMergeIntoTheSingleProcessStudy) {
  // The small grid's neuron (2 kappa units) and hierarchy (5 replay cells) over 0.5 s: one
  // process against two shards, the first losing two of its units (a death) and resumed.
  const test::TempFile folder("unused", "");
  validation::StiffnessOptions options;
  options.scenario = test::sourcePath("models/scenarios/candy.yaml");
  options.grid = "small";
  options.systems = {"neuron", "hierarchy"};
  options.duration = 0.5;
  options.out = folder.dir() + "/whole";
  std::ostringstream progress;
  validation::runStiffnessStudy(options, progress);
  options.shard_count = 2;
  for (int k = 0; k < 2; ++k) {
    options.shard_index = k;
    options.out = folder.dir() + "/shard" + std::to_string(k);
    const validation::StiffnessSummary shard = validation::runStiffnessStudy(options, progress);
    EXPECT_FALSE(shard.complete);
    EXPECT_FALSE(std::filesystem::exists(options.out + "/cells.csv")) << "a shard writes its units only";
  }
  const std::string dead = folder.dir() + "/shard0";
  std::filesystem::remove(dead + "/units/0.txt");
  std::filesystem::rename(dead + "/units/4.txt", dead + "/units/4.txt.partial");  // cut while being written
  try {
    validation::mergeStiffnessShards({folder.dir() + "/shard0", folder.dir() + "/shard1"}, folder.dir() + "/bad");
    ADD_FAILURE() << "missing units were not reported";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("2 unit(s) missing: 0 (shard 0/2: rerun it with --resume " + dead + "); 4"),
              std::string::npos)
        << error.what();
  }
  validation::StiffnessOptions resumed = options;
  resumed.shard_index = 0;
  resumed.out.clear();
  resumed.resume = dead;
  std::ostringstream resume_progress;
  validation::runStiffnessStudy(resumed, resume_progress);
  EXPECT_NE(resume_progress.str().find("resuming " + dead + " with 2 unit(s) done"), std::string::npos) << resume_progress.str();
  validation::mergeStiffnessShards({folder.dir() + "/shard1", folder.dir() + "/shard0"}, folder.dir() + "/merged");
  for (const char* file : {"cells.csv", "boundaries.csv", "spectrum.csv", "spectrum_grid.csv"})
    EXPECT_EQ(rowsWithoutTimes(folder.dir() + "/merged/" + file), rowsWithoutTimes(folder.dir() + "/whole/" + file)) << file;

  // A shard twice, a folder of another study, a resume with other options: clear errors.
  EXPECT_THROW(validation::mergeStiffnessShards({folder.dir() + "/shard0", folder.dir() + "/shard0"}, folder.dir() + "/bad"), InputError);
  resumed.tolerances = {1e-5};
  EXPECT_THROW(validation::runStiffnessStudy(resumed, resume_progress), InputError);
  options.tolerances = {1e-5};
  options.shard_index = 1;
  options.out = folder.dir() + "/other";
  validation::runStiffnessStudy(options, progress);
  EXPECT_THROW(validation::mergeStiffnessShards({folder.dir() + "/shard0", folder.dir() + "/other"}, folder.dir() + "/bad"), InputError);
}
