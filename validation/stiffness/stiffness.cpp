#include "stiffness/stiffness.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>

#include "common/input_error.hpp"
#include "common/progress.hpp"
#include "common/stopwatch.hpp"
#include "distributed/study_folder.hpp"
#include "distributed/unit_text.hpp"
#include "distributed/work_units.hpp"
#include "scenario/scenario.hpp"
#include "stiffness/replay.hpp"
#include "stiffness/stiffness_recommendation.hpp"
#include "stiffness/stiffness_sweeps.hpp"
#include "stiffness/stiffness_report.hpp"

namespace rhomp::validation {
namespace {

std::vector<double> geometric(double first, double ratio, int count) {
  std::vector<double> values;
  for (int i = 0; i < count; ++i) values.push_back(first * std::pow(ratio, i));
  return values;
}

/// The fields of the units' results, for UnitTextWriter and UnitTextReader (the results of
/// MPI ranks, and the unit files of shards and resumed studies).
template <class Io>
void transfer(Io& io, StiffnessCell& c) {
  io(c.system)(c.tau)(c.kappa)(c.stimulus)(c.integrator)(c.status)(c.reason)(c.accurate)(c.error_max)(c.activation_error_max)(
      c.final_error)(c.completed_steps)(c.control_steps)(c.steps)(c.rhs_evaluations)(c.jacobian_evaluations)(c.time_ms)(c.step_limit)(
      c.eigen_step_limit)(c.rank);
}

template <class Io>
void transfer(Io& io, StabilityBoundary& b) {
  io(b.system)(b.integrator)(b.kappa)(b.stimulus)(b.predicted_tau)(b.predicted_cell)(b.eigen_cell)(b.measured_cell)(b.measured_tau)(
      b.accurate_tau)(b.agrees)(b.eigen_agrees);
}

template <class Io, class T>
void transfer(Io& io, std::vector<T>& items) {
  long count = static_cast<long>(items.size());
  io(count);
  items.resize(static_cast<std::size_t>(count));
  for (T& item : items) transfer(io, item);
}

template <class Io>
void transfer(Io& io, ReplayOutcome& o) {
  transfer(io, o.cells);
  SpectrumStats& x = o.spectrum;
  io(x.system)(x.tau)(x.kappa)(x.dimension)(x.samples)(x.ratio_min)(x.ratio_median)(x.ratio_p90)(x.ratio_max)(x.rate_max)(
      x.slowest_rate)(x.max_positive_real)(x.euler_step_limit)(x.rk4_step_limit);
  bool checked = o.check.has_value();
  io(o.spectrum_rows)(checked);
  if (checked) {
    if (!o.check) o.check.emplace();
    io(o.check->system)(o.check->state_difference)(o.check->activation_difference);
  }
  io(o.reference_fallback)(o.line);
}

/// Runs job(i) for i < count on `threads` threads; job returns its progress line. The first
/// exception stops the others and is rethrown.
void runJobs(std::size_t count, int threads, const std::function<std::string(std::size_t)>& job, std::ostream& progress) {
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  const Progress pace(progress, "stiffness", static_cast<double>(count));  // the ETA of each job's line
  std::size_t done = 0;
  std::mutex mutex;
  std::exception_ptr error;
  auto work = [&] {
    for (std::size_t i = next++; i < count && !stop; i = next++) {
      const auto started = std::chrono::steady_clock::now();
      try {
        const std::string line = job(i);
        const std::lock_guard<std::mutex> lock(mutex);
        progress << line << " (" << shortNumber(secondsSince(started), 2)
                 << " s" << pace.eta(static_cast<double>(++done)) << ")\n";
      } catch (...) {
        const std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
        stop = true;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::min<int>(threads, static_cast<int>(count)); ++t) pool.emplace_back(work);
  work();
  for (std::thread& thread : pool) thread.join();
  if (error) std::rethrow_exception(error);
}


template <class Io>
void transfer(Io& io, NeuronOutcome& o) {
  transfer(io, o.cells);
  transfer(io, o.boundaries);
  io(o.line);
}

// ---- the study's layout: its grids and work units ----------------------------------------

/// The grids (from the options and the scenario's tau and kappa in `summary`) into `summary`;
/// returns the replays' kappas.
std::vector<double> layOut(const StiffnessOptions& options, StiffnessSummary& summary) {
  // The neuron's tau: log-spaced over the bounds of all kappa and S; the replays' tau: the
  // scenario's tau times powers of 2 (the scenario's cell is on the grid).
  const bool small = options.grid == "small";
  summary.tau_grid_neuron = small ? geometric(0.004, std::sqrt(2.0), 11) : geometric(0.002, std::pow(250.0, 1.0 / 16.0), 17);
  summary.kappa_grid = small ? std::vector<double>{0.0, 1.0} : std::vector<double>{0.0, 0.1, 0.3, 1.0, 3.0, 10.0};
  summary.stimulus_grid = small ? std::vector<double>{2.5} : std::vector<double>{1.2, 2.5, 5.0};
  summary.tau_grid_replay = small ? geometric(summary.tau / 16.0, 2.0, 5) : geometric(summary.tau / 64.0, 2.0, 8);
  std::vector<double> replay_kappas = small ? std::vector<double>{0.0} : std::vector<double>{0.0, 0.3, 1.0, 3.0};
  if (std::find(replay_kappas.begin(), replay_kappas.end(), summary.kappa) == replay_kappas.end()) replay_kappas.push_back(summary.kappa);
  std::sort(replay_kappas.begin(), replay_kappas.end());
  return replay_kappas;
}

/// The replayed systems in order.
std::vector<std::string> replayedSystems(const StiffnessOptions& options) {
  std::vector<std::string> systems;
  for (const char* system : {"network", "hierarchy"})
    if (wants(options, system)) systems.emplace_back(system);
  return systems;
}

/// The replay cells: system x kappa x tau (their models unset).
std::vector<ReplayJob> replayJobs(const StiffnessOptions& options, const StiffnessSummary& summary, const std::vector<double>& replay_kappas) {
  std::vector<ReplayJob> jobs;
  for (const std::string& system : replayedSystems(options))
    for (const double kappa : replay_kappas)
      for (const double tau : summary.tau_grid_replay) {
        ReplayJob job{system, nullptr, tau, kappa};
        job.own = std::abs(tau - summary.tau) < 1e-12 * summary.tau && kappa == summary.kappa;
        jobs.push_back(job);
      }
  return jobs;
}

/// The work units of a study: first the neuron's kappas (if it is studied), then the replay cells.
struct StudyUnits {
  int neuron = 0;
  std::vector<ReplayJob> jobs;
  int count() const { return neuron + static_cast<int>(jobs.size()); }
};

StudyUnits studyUnits(const StiffnessOptions& options, const StiffnessSummary& summary, const std::vector<double>& replay_kappas) {
  return {wants(options, "neuron") ? static_cast<int>(summary.kappa_grid.size()) : 0, replayJobs(options, summary, replay_kappas)};
}

/// The outputs from every unit's result (`results[unit]`, as UnitTextWriter wrote it): the neuron's
/// cells and boundaries, the replays' cells, spectra and boundaries, the recommendation; written
/// into `out`.
void assemble(const StiffnessOptions& options, const std::vector<double>& replay_kappas, const StudyUnits& units,
              const std::map<int, std::string>& results, const std::string& out, StiffnessSummary& summary) {
  const std::vector<IntegratorSpec> integrators = integratorsOf(options);
  for (int i = 0; i < units.neuron; ++i) {
    NeuronOutcome outcome;
    UnitTextReader reader(results.at(i));
    transfer(reader, outcome);
    summary.cells.insert(summary.cells.end(), outcome.cells.begin(), outcome.cells.end());
    summary.boundaries.insert(summary.boundaries.end(), outcome.boundaries.begin(), outcome.boundaries.end());
  }
  if (!units.jobs.empty()) {
    std::ofstream spectrum(out + "/spectrum.csv");
    if (!spectrum) throw InputError("cannot write '" + out + "/spectrum.csv'");
    spectrum << "system,t_s,max_abs_real,min_abs_real,stiffness_ratio,max_abs,max_positive_real,euler_step_limit_s,rk4_step_limit_s\n";
    for (std::size_t j = 0; j < units.jobs.size(); ++j) {
      ReplayOutcome outcome;
      UnitTextReader reader(results.at(units.neuron + static_cast<int>(j)));
      transfer(reader, outcome);
      summary.cells.insert(summary.cells.end(), outcome.cells.begin(), outcome.cells.end());
      summary.reference_fallbacks += outcome.reference_fallback;
      if (outcome.check) summary.reference_checks.push_back(*outcome.check);
      summary.spectrum_grid.push_back(outcome.spectrum);
      if (units.jobs[j].own) {
        summary.spectra.push_back(outcome.spectrum);
        spectrum << outcome.spectrum_rows;
      }
    }
    // Boundaries over tau per system, kappa and explicit integrator.
    const std::vector<double>& taus = summary.tau_grid_replay;
    for (const std::string& system : replayedSystems(options))
      for (const double kappa : replay_kappas)
        for (std::size_t m = 0; m < integrators.size(); ++m) {
          if (!integrators[m].isFixedStep()) continue;
          std::vector<bool> measured, predicted, eigen, accurate;
          for (const StiffnessCell& c : summary.cells)
            if (c.system == system && c.kappa == kappa && c.integrator == integrators[m].label) {
              measured.push_back(c.status == "bounded");
              predicted.push_back(c.step_limit >= summary.dt);
              eigen.push_back(c.eigen_step_limit >= summary.dt);
              accurate.push_back(c.accurate);
            }
          StabilityBoundary b;
          b.system = system;
          b.integrator = integrators[m].label;
          b.kappa = kappa;
          b.predicted_cell = firstOfTail(predicted);
          b.predicted_tau = cellTau(taus, b.predicted_cell);
          b.eigen_cell = firstOfTail(eigen);
          b.measured_cell = firstOfTail(measured);
          b.measured_tau = cellTau(taus, b.measured_cell);
          b.accurate_tau = cellTau(taus, firstOfTail(accurate));
          b.agrees = std::abs(b.predicted_cell - b.measured_cell) <= 1;
          b.eigen_agrees = std::abs(b.eigen_cell - b.measured_cell) <= 1;
          summary.boundaries.push_back(b);
        }
    std::ofstream grid(out + "/spectrum_grid.csv");
    if (!grid) throw InputError("cannot write '" + out + "/spectrum_grid.csv'");
    grid << std::setprecision(8);
    grid << "system,tau_s,kappa,dimension,samples,stiffness_ratio_min,stiffness_ratio_median,stiffness_ratio_p90,stiffness_ratio_max,"
            "max_abs_eigenvalue,slowest_rate,max_positive_real,euler_step_limit_s,rk4_step_limit_s\n";
    for (const SpectrumStats& x : summary.spectrum_grid)
      grid << x.system << ',' << x.tau << ',' << x.kappa << ',' << x.dimension << ',' << x.samples << ',' << x.ratio_min << ','
           << x.ratio_median << ',' << x.ratio_p90 << ',' << x.ratio_max << ',' << x.rate_max << ',' << x.slowest_rate << ','
           << x.max_positive_real << ',' << x.euler_step_limit << ',' << x.rk4_step_limit << '\n';
  }
  recommend(options, summary);
  writeCells(out + "/cells.csv", summary.cells);
  writeBoundaries(out + "/boundaries.csv", summary);
  std::ofstream(out + "/summary.json") << summaryJson(summary) << "\n";
  std::ofstream(out + "/summary.md") << summaryMarkdown(summary);
}

// ---- the study's folder: study.json and the units' results ---------------------------------

/// What makes shards and resumed runs parts of one study (not the output folder, threads,
/// shard or resume), and what the merge needs of the scenario.
nlohmann::ordered_json studyJson(const StiffnessOptions& options, const StiffnessSummary& summary) {
  nlohmann::ordered_json identity;
  identity["study"] = "stiffness";
  identity["scenario"] = {{"file", std::filesystem::path(options.scenario).filename().string()}, {"fnv1a64", fileHash(options.scenario)}};
  identity["grid"] = options.grid;
  identity["systems"] = options.systems;
  identity["network_skill"] = options.network_skill;
  identity["duration_s"] = options.duration;
  identity["methods"] = options.methods;
  identity["tolerances"] = options.tolerances;
  identity["activation_tolerance"] = options.activation_tolerance;
  nlohmann::ordered_json study;
  study["identity"] = identity;
  study["shard"] = {{"index", options.shard_index}, {"count", options.shard_count}};
  // Of the scenario, exactly (hexadecimal), for the merge.
  UnitTextWriter facts;
  facts(summary.scenario)(summary.dt)(summary.tau)(summary.kappa)(summary.network_skill)(summary.replay_steps);
  study["scenario_facts"] = facts.text();
  return study;
}

/// The unit results in `folder`/units (unit -> text).
std::map<int, std::string> readUnits(const std::string& folder) {
  std::map<int, std::string> results;
  const std::filesystem::path units = std::filesystem::path(folder) / "units";
  if (!std::filesystem::is_directory(units)) return results;
  for (const auto& entry : std::filesystem::directory_iterator(units)) {
    const std::string name = entry.path().filename().string();
    if (entry.path().extension() != ".txt") continue;  // a .partial of a unit being written when its process died
    char* end = nullptr;
    const long unit = std::strtol(name.c_str(), &end, 10);
    if (end != name.c_str() + name.size() - 4 || unit < 0)
      throw InputError("'" + entry.path().string() + "': not a unit's result (units/<unit>.txt)");
    std::ifstream in(entry.path(), std::ios::binary);
    results[static_cast<int>(unit)] = std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  return results;
}

nlohmann::ordered_json readStudyJson(const std::string& folder) {
  const std::string path = folder + "/study.json";
  std::ifstream in(path);
  if (!in) throw InputError("'" + path + "': not found (is '" + folder + "' the folder of a stiffness study?)");
  try {
    return nlohmann::ordered_json::parse(in);
  } catch (const nlohmann::json::exception& error) {
    throw InputError("'" + path + "': not JSON (" + std::string(error.what()) + ")");
  }
}

/// InputError for no method, an unknown one or one given twice.
void checkMethods(const std::vector<std::string>& methods) {
  if (methods.empty()) throw InputError("--methods: give at least one integrator");
  for (std::size_t i = 0; i < methods.size(); ++i) {
    if (std::find(methods.begin(), methods.begin() + static_cast<std::ptrdiff_t>(i), methods[i]) != methods.begin() + static_cast<std::ptrdiff_t>(i))
      throw InputError("--methods: '" + methods[i] + "' is given twice");
    try {
      ode::parseMethod(methods[i]);
    } catch (const std::invalid_argument& error) {
      throw InputError(std::string("--methods: ") + error.what());
    }
  }
}

}  // namespace

void StiffnessOptions::validate() const {
  if (scenario.empty()) throw InputError("a scenario file is required");
  if (grid != "full" && grid != "small") throw InputError("--grid must be 'full' or 'small', got '" + grid + "'");
  if (systems.empty()) throw InputError("--systems: name at least one of neuron, network, hierarchy");
  for (const std::string& s : systems)
    if (s != "neuron" && s != "network" && s != "hierarchy")
      throw InputError("--systems: unknown system '" + s + "' (neuron, network, hierarchy)");
  if (!(duration >= 0.0)) throw InputError("--duration must be non-negative, got " + std::to_string(duration));
  checkMethods(methods);
  if (tolerances.empty()) throw InputError("--tolerances: give at least one relative tolerance");
  for (const double t : tolerances)
    if (!(t > 0.0 && t < 0.1)) throw InputError("--tolerances: each must lie in (0, 0.1), got " + shortNumber(t));
  if (!(activation_tolerance > 0.0))
    throw InputError("--activation-tolerance must be positive, got " + std::to_string(activation_tolerance));
  if (threads < 1) throw InputError("--threads must be at least 1, got " + std::to_string(threads));
  if (shard_count < 1 || shard_index < 0 || shard_index >= shard_count)
    throw InputError("--shard K/N needs N >= 1 and 0 <= K < N (got " + std::to_string(shard_index) + "/" + std::to_string(shard_count) + ")");
}

StiffnessSummary runStiffnessStudy(const StiffnessOptions& options, std::ostream& progress) {
  options.validate();
  const auto study_start = std::chrono::steady_clock::now();
  const scenario::Scenario sc = scenario::loadScenario(options.scenario);
  const motion::NeuronParams base = sc.motion->params();
  const StudyWorld& world = studyWorld();  // under MPI every rank computes units, rank 0 alone writes

  StiffnessSummary summary;
  summary.scenario = sc.name;
  summary.dt = sc.dt;
  summary.tau = base.tau;
  summary.kappa = base.kappa;
  summary.ranks = world.ranks;
  summary.root = world.root();
  const bool replays = wants(options, "network") || wants(options, "hierarchy");
  if (wants(options, "network")) {
    summary.network_skill = options.network_skill.empty() ? defaultNetworkSkill(*sc.motion) : options.network_skill;
    if (summary.network_skill.empty()) throw InputError(sc.file + ": no skill drives only MPs; name one with --network-skill");
  }
  if (replays) summary.replay_steps = std::max(1, static_cast<int>(std::lround((options.duration > 0.0 ? options.duration : sc.duration) / sc.dt)));
  const std::vector<double> replay_kappas = layOut(options, summary);
  StudyUnits units = studyUnits(options, summary, replay_kappas);
  const std::vector<IntegratorSpec> integrators = integratorsOf(options);
  const std::string out = !options.resume.empty() ? options.resume
                          : !options.out.empty()  ? options.out
                          : options.shard_count > 1 ? "results/" + sc.name + "/stiffness-shard-" + std::to_string(options.shard_index) +
                                                          "-of-" + std::to_string(options.shard_count)
                                                    : "results/" + sc.name + "/stiffness";
  summary.out = out;

  // study.json first, then each unit's result in units/ as it is done (a study that dies loses
  // only the units it was computing; --resume keeps the others).
  const nlohmann::ordered_json study = studyJson(options, summary);
  std::map<int, std::string> results;
  if (world.root()) {
    std::error_code ec;
    std::filesystem::create_directories(out + "/units", ec);
    if (ec) throw InputError("--out: cannot create '" + out + "': " + ec.message());
    if (!options.resume.empty()) {
      const nlohmann::ordered_json stored = readStudyJson(out);
      if (stored != study)
        throw InputError("--resume " + out + ": its study.json is of another study or shard (" + stored.dump() +
                         "), not of these options (" + study.dump() + ")");
      results = readUnits(out);
      progress << "stiffness: resuming " << out << " with " << results.size() << " unit(s) done\n";
    } else {
      std::filesystem::remove_all(out + "/units");
      std::filesystem::create_directories(out + "/units");
      writeFileAtomically(out + "/study.json", study.dump(2) + "\n");
    }
  }
  std::vector<int> todo;  // this shard's units still to compute
  for (int i = 0; i < units.count(); ++i)
    if (i % options.shard_count == options.shard_index && !results.count(i)) todo.push_back(i);

  // The replays' inputs, recorded once (where a replay cell may be computed here).
  KinematicRecord record;
  std::unique_ptr<motion::MotionModel> network, hierarchy;
  const bool computes_replays = !world.root() || (!todo.empty() && todo.back() >= units.neuron);
  if (replays && computes_replays) {
    const auto started = std::chrono::steady_clock::now();
    record = recordKinematicRun(sc, summary.replay_steps);
    if (world.root())
      progress << "stiffness: recorded " << summary.replay_steps << " control steps of the reactive kinematic run ("
               << shortNumber(secondsSince(started), 2) << " s)\n";
    if (wants(options, "network")) network = subNetwork(*sc.motion, summary.network_skill);
    if (wants(options, "hierarchy")) hierarchy = withNeuronParams(*sc.motion, base);
    for (ReplayJob& job : units.jobs) job.model = job.system == "network" ? network.get() : hierarchy.get();
  }

  auto solve = [&](int i) {
    UnitTextWriter text;
    if (i < units.neuron) {
      NeuronOutcome outcome = sweepNeuron(base, sc.dt, integrators, options, summary, summary.kappa_grid[static_cast<std::size_t>(i)]);
      for (StiffnessCell& cell : outcome.cells) cell.rank = world.rank;
      transfer(text, outcome);
    } else {
      const ReplayJob& job = units.jobs[static_cast<std::size_t>(i - units.neuron)];
      ReplayOutcome outcome = runReplayJob(job, record, *sc.robot, base, integrators, options.activation_tolerance);
      for (StiffnessCell& cell : outcome.cells) cell.rank = world.rank;
      transfer(text, outcome);
    }
    return text.text();
  };
  auto line = [&](int i, const std::string& text) {
    if (i < units.neuron) {
      NeuronOutcome outcome;
      UnitTextReader reader(text);
      transfer(reader, outcome);
      return outcome.line;
    }
    ReplayOutcome outcome;
    UnitTextReader reader(text);
    transfer(reader, outcome);
    const ReplayJob& job = units.jobs[static_cast<std::size_t>(i - units.neuron)];
    return "stiffness: " + job.system + " tau " + shortNumber(job.tau) + " kappa " + shortNumber(job.kappa) + ":" + outcome.line;
  };
  std::mutex mutex;  // of `results` and the unit files
  auto keep = [&](int i, const std::string& text) {
    const std::lock_guard<std::mutex> lock(mutex);
    writeFileAtomically(out + "/units/" + std::to_string(i) + ".txt", text);
    results[i] = text;
  };
  if (world.ranks == 1) {  // the units on `threads` threads
    const auto started = std::chrono::steady_clock::now();
    runJobs(todo.size(), options.threads, [&](std::size_t k) {
      const int i = todo[k];
      const std::string text = solve(i);
      keep(i, text);
      return line(i, text);
    }, progress);
    summary.rank_units = {static_cast<int>(todo.size())};
    summary.rank_busy_seconds = {secondsSince(started)};
    summary.load_balance = 1.0;
  } else {  // a unit per request to whichever rank asks (each rank one at a time: the ranks are the threads)
    const Progress pace(progress, "stiffness", static_cast<double>(todo.size()));
    int done = 0;
    const WorkDistribution distribution = runWorkUnits(world, todo, solve, [&](int i, int rank, const std::string& text) {
      keep(i, text);
      progress << line(i, text) << " (rank " << rank << pace.eta(++done) << ")\n";
    });
    if (!world.root()) return summary;
    summary.rank_units = distribution.units;
    summary.rank_busy_seconds = distribution.busy_seconds;
    summary.load_balance = distribution.loadBalance();
  }
  if (options.shard_count > 1) {  // the reports need every unit: rhomp validate merge
    summary.complete = false;
    progress << "stiffness: shard " << options.shard_index << "/" << options.shard_count << ": " << results.size() << " unit(s) in " << out
             << "/units; join the shards with rhomp validate merge\n";
    return summary;
  }
  summary.run_time_s = secondsSince(study_start);
  assemble(options, replay_kappas, units, results, out, summary);
  return summary;
}

StiffnessSummary mergeStiffnessShards(const std::vector<std::string>& folders, const std::string& out) {
  if (folders.empty()) throw InputError("validate merge: name the shard folders to merge");
  const auto started = std::chrono::steady_clock::now();
  nlohmann::ordered_json identity;
  std::string facts;
  std::map<int, std::string> results;
  std::map<int, std::string> found;  // unit -> its folder
  std::vector<std::pair<std::string, std::pair<int, int>>> shards;  // folder, (K, N)
  for (const std::string& folder : folders) {
    const nlohmann::ordered_json study = readStudyJson(folder);
    if (!study.is_object() || !study.contains("identity") || study["identity"].value("study", "") != "stiffness" ||
        !study.contains("shard") || !study["shard"].is_object() || !study.contains("scenario_facts"))
      throw InputError("validate merge: '" + folder + "/study.json' is not of a stiffness study");
    shards.push_back({folder, {study["shard"].value("index", 0), std::max(1, study["shard"].value("count", 1))}});
    if (identity.is_null()) {
      identity = study["identity"];
      facts = study["scenario_facts"].get<std::string>();
    } else if (study["identity"] != identity) {
      throw InputError("validate merge: '" + folder + "' is of another study than '" + folders.front() + "' (study.json: " +
                       study["identity"].dump() + " against " + identity.dump() + ")");
    }
    for (auto& [unit, text] : readUnits(folder)) {
      if (found.count(unit))
        throw InputError("validate merge: unit " + std::to_string(unit) + " is in both '" + found[unit] + "' and '" + folder + "'");
      found[unit] = folder;
      results[unit] = std::move(text);
    }
  }
  StiffnessOptions options;  // the study's
  StiffnessSummary summary;
  try {
    options.grid = identity.at("grid").get<std::string>();
    options.systems = identity.at("systems").get<std::vector<std::string>>();
    options.network_skill = identity.at("network_skill").get<std::string>();
    options.duration = identity.at("duration_s").get<double>();
    options.tolerances = identity.at("tolerances").get<std::vector<double>>();
    // A study of an earlier version has no methods: it computed these four.
    options.methods = identity.contains("methods") ? identity.at("methods").get<std::vector<std::string>>()
                                                   : std::vector<std::string>{"euler", "rk4", "cvode_bdf", "cvode_adams"};
    options.activation_tolerance = identity.at("activation_tolerance").get<double>();
    checkMethods(options.methods);
    UnitTextReader reader(facts);
    reader(summary.scenario)(summary.dt)(summary.tau)(summary.kappa)(summary.network_skill)(summary.replay_steps);
  } catch (const std::exception& error) {
    throw InputError("validate merge: '" + folders.front() + "/study.json': " + error.what());
  }
  const std::vector<double> replay_kappas = layOut(options, summary);
  const StudyUnits units = studyUnits(options, summary, replay_kappas);
  std::string missing;
  int missing_count = 0;
  for (int i = 0; i < units.count(); ++i) {
    if (results.count(i)) continue;
    std::string where = "no folder of its shard";
    for (const auto& [folder, shard] : shards)
      if (i % shard.second == shard.first)
        where = "shard " + std::to_string(shard.first) + "/" + std::to_string(shard.second) + ": rerun it with --resume " + folder;
    missing += (missing.empty() ? "" : "; ") + std::to_string(i) + " (" + where + ")";
    ++missing_count;
  }
  if (missing_count > 0) throw InputError("validate merge: " + std::to_string(missing_count) + " unit(s) missing: " + missing);
  summary.out = out;
  std::filesystem::create_directories(out);
  summary.run_time_s = secondsSince(started);  // of the merge: the shards' own times are theirs
  assemble(options, replay_kappas, units, results, out, summary);
  nlohmann::ordered_json study;
  study["identity"] = identity;
  study["shard"] = {{"index", 0}, {"count", 1}};
  study["scenario_facts"] = facts;
  study["merged_from"] = folders;
  std::ofstream(out + "/study.json") << study.dump(2) << "\n";
  return summary;
}

}  // namespace rhomp::validation
