#include "claims/claims.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/input_error.hpp"
#include "common/json_number.hpp"
#include "common/progress.hpp"
#include "common/report_format.hpp"
#include "common/stopwatch.hpp"
#include "distributed/folder_units.hpp"
#include "distributed/study_folder.hpp"
#include "scenario/scenario.hpp"
#include "view/replay_page.hpp"

namespace rhomp::validation {
namespace {

using Json = nlohmann::ordered_json;

/// "rho", "reactive" or "same": which value is better, within `tolerance`.
std::string better(double reactive, double rho, bool larger_is_better, double tolerance) {
  if (std::abs(reactive - rho) <= tolerance) return "same";
  return (rho > reactive) == larger_is_better ? "rho" : "reactive";
}

/// The row of run.csv with the smallest min_distance: its closest_pair and t.
void readClosestPair(const std::string& csv_path, ClaimsRun& run) {
  std::ifstream csv(csv_path);
  std::string line;
  if (!csv || !std::getline(csv, line)) throw std::runtime_error("claims: cannot read '" + csv_path + "'");
  const auto split = [](const std::string& text) {
    std::vector<std::string> fields;
    std::stringstream stream(text);
    for (std::string field; std::getline(stream, field, ',');) fields.push_back(field);
    return fields;
  };
  const std::vector<std::string> header = split(line);
  const auto column = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw std::runtime_error("claims: '" + csv_path + "' has no column " + name);
    return static_cast<std::size_t>(it - header.begin());
  };
  const std::size_t t_column = column("t"), distance_column = column("min_distance"), pair_column = column("closest_pair");
  double lowest = std::numeric_limits<double>::infinity();
  while (std::getline(csv, line)) {
    const std::vector<std::string> fields = split(line);
    if (fields.size() <= std::max({t_column, distance_column, pair_column})) continue;
    const double distance = std::strtod(fields[distance_column].c_str(), nullptr);
    if (distance < lowest) {
      lowest = distance;
      run.closest_pair = fields[pair_column];
      run.closest_t = std::strtod(fields[t_column].c_str(), nullptr);
    }
  }
}

/// Disturbances of the two modes detected within this time [s] are the same reach.
constexpr double kPairingWindow = 1.0;

ClaimsRun runMode(const scenario::Scenario& s, run::RunMode mode, const std::string& dir, std::ostream& progress) {
  progress << "claims: " << run::toString(mode) << " (dynamic plant, simulated clock) ..." << std::flush;
  const auto started = std::chrono::steady_clock::now();
  ClaimsRun result;
  run::RunOptions options{mode, plant::PlantKind::Dynamic, false};
  Progress pace(progress, std::string("claims: ") + run::toString(mode), s.duration);
  options.observe = [&](int k, const predict::SimulationState&, double) {
    if (k % 20 == 0) pace.update(k * s.dt, "t = " + number(k * s.dt) + " / " + number(s.duration) + " s simulated");
  };
  result.summary = run::runClosedLoop(s, options, dir);
  view::writeReplayPageOrWarn(dir, s);
  pace.finish();
  result.wall_s = secondsSince(started);
  readClosestPair(dir + "/run.csv", result);
  const run::RunSummary& r = result.summary;
  for (const run::BlockRecord& block : r.blocks)
    if (block.t > 0) result.max_join_gap_rad = std::max(result.max_join_gap_rad, block.join_gap);
  result.task_success = r.grasp_time_s >= 0 && r.release_time_s >= 0 && r.place_error_m >= 0 && r.place_error_m < kPlaceTolerance;
  progress << " " << number(result.wall_s) << " s: min distance " << number(r.min_distance_m) << " m (" << result.closest_pair << "), "
           << r.penetration_steps << " penetrating steps, place error " << number(r.place_error_m) << " m, "
           << r.reactions.size() << " disturbances" << std::endl;
  return result;
}

std::string timeOrNever(double t) { return t >= 0 ? fixed(t, 3) + " s" : std::string("never"); }

std::string velocityAt(double value, const run::RunSummary::Where& where) {
  return fixed(value, 3) + " (" + (where.joint.empty() ? std::string("?") : where.joint) + ", " + fixed(where.t, 3) + " s)";
}

std::string reactionText(const run::Reaction& r) {
  return r.name + ", detected " + fixed(r.t_risk, 3) + " s, latency " + (r.latency_ms >= 0 ? number(r.latency_ms, 3) + " ms" : std::string("-")) +
         " (computed in " + number(r.compute_ms, 3) + " ms)";
}

/// The rows each mode wins, and those where both are the same (context and n/a rows not counted).
struct Verdicts {
  int rho = 0, reactive = 0, same = 0;
};

Verdicts countVerdicts(const std::vector<ClaimsRow>& rows) {
  Verdicts v;
  for (const ClaimsRow& row : rows) {
    if (row.property == "context") continue;
    v.rho += row.better.rfind("rho", 0) == 0;
    v.reactive += row.better.rfind("reactive", 0) == 0;
    v.same += row.better.rfind("same", 0) == 0;
  }
  return v;
}

void writeMarkdown(const std::string& path, const ClaimsResult& c) {
  std::ofstream out(path);
  if (!out) throw InputError("--out: cannot write '" + path + "'");
  const Verdicts verdicts = countVerdicts(c.rows);
  out << "# The paper's claims in numbers: " << c.scenario << "\n\n"
      << "`" << c.file << "`, " << number(c.duration_s) << " s, both modes on the dynamic plant and the simulated clock. "
      << "reactive: the MP layer alone (its RMRC step gives every command, with the null-space gradient of the collision and "
      << "joint-limit costs); rho: the interruptible receding horizon of sec. IV (the next block optimized while the current one "
      << "runs, the kinematic prediction on a disturbance). A reaction's latency is the same quantity in both: detection to the "
      << "first executed step computed with the new risk, on the simulated clock (the MP layer: 0, the detecting tick's own "
      << "command carries it; rho: k dt); the computation of that command is given beside it. "
      << "\"better\" compares the two numbers of the row (n/a: only one mode has the quantity, or it is 0 by definition for "
      << "one; such rows are not counted).\n\n"
      << "Which rows show each property of the paper: 1 continuous optimization: the optimized fractions (the share of executed "
      << "steps from blocks with an accepted EKS sweep); 2 future horizon: penetration steps, minimum distance, joint-limit "
      << "margin and violation; 3 full movement: velocity changes over all steps and at block joins, the join gap, grasp and "
      << "release times, place error and task success; 4 interruption: each disturbance's reaction and latency, and the "
      << "interruptions of the optimization.\n\n"
      << "Rows where rho is better: " << verdicts.rho << ", the MP layer alone: " << verdicts.reactive << ", the same: " << verdicts.same
      << " (context rows not counted).\n\n"
      << "| property | quantity | reactive (MP layer alone) | rho | what the paper claims | better |\n|---|---|---|---|---|---|\n";
  for (const ClaimsRow& row : c.rows)
    out << "| " << row.property << " | " << row.quantity << " | " << row.reactive << " | " << row.rho << " | " << row.paper << " | "
        << row.better << " |\n";
  out << "\nRuns: reactive/ and rho/ (run.csv, summary.json); wall time " << number(c.reactive.wall_s) << " s and "
      << number(c.rho.wall_s) << " s.\n";
}

/// A comparison's claims.json (InputError naming it where it cannot be read).
nlohmann::ordered_json readClaimsJson(const std::string& folder) {
  std::ifstream in(folder + "/claims.json");
  nlohmann::ordered_json json = nlohmann::ordered_json::parse(in, nullptr, false);
  if (!in || json.is_discarded() || !json.is_object() || !json.contains("rows"))
    throw InputError("claims: cannot read the comparison '" + folder + "/claims.json'");
  return json;
}

/// The overview of a study of several comparisons, from their folders (claims.json, unit.json):
/// written to `out`/claims.json and claims.md; returns the JSON. `distribution`: of this run
/// (null for a merged study: its processes are the shards').
std::string writeOverview(const FolderStudy& study, const WorkDistribution* distribution, int ranks) {
  const std::string& out = study.out;
  const Json identity = Json::parse(study.identity);
  struct Tally {
    std::string property, quantity;
    int comparisons = 0, rho = 0, reactive = 0, same = 0, other = 0;
  };
  std::vector<Tally> tallies;  // in the order the quantities first appear
  Json list = Json::array();
  std::ostringstream table;
  for (const std::string& name : study.unit_folders) {
    const std::string folder = out + "/" + name;
    const Json c = readClaimsJson(folder);
    try {
      std::vector<ClaimsRow> rows;
      for (const Json& row : c.at("rows")) {
        rows.push_back({row.value("property", ""), row.value("quantity", ""), "", "", "", row.value("better", "")});
        const ClaimsRow& r = rows.back();
        if (r.property == "context") continue;
        auto tally = std::find_if(tallies.begin(), tallies.end(), [&](const Tally& t) { return t.property == r.property && t.quantity == r.quantity; });
        if (tally == tallies.end()) tally = tallies.insert(tallies.end(), Tally{r.property, r.quantity});
        ++tally->comparisons;
        const bool rho = r.better.rfind("rho", 0) == 0, reactive = r.better.rfind("reactive", 0) == 0, same = r.better.rfind("same", 0) == 0;
        tally->rho += rho, tally->reactive += reactive, tally->same += same, tally->other += !rho && !reactive && !same;
      }
      const Verdicts v = countVerdicts(rows);
      const Json &a = c.at("reactive"), &b = c.at("rho");
      auto both = [&](const char* key) { return Json{{"reactive", a.at(key)}, {"rho", b.at(key)}}; };
      list.push_back({{"folder", name}, {"scenario", c.at("scenario")}, {"file", c.at("file")}, {"seed", c.at("seed")},
                      {"rank", folderUnitRank(folder)}, {"rows_rho_better", v.rho}, {"rows_reactive_better", v.reactive},
                      {"rows_same", v.same}, {"task_success", both("task_success")}, {"penetration_steps", both("penetration_steps")},
                      {"min_distance_m", both("min_distance_m")},
                      {"disturbances", {{"reactive", a.at("reactions").size()}, {"rho", b.at("reactions").size()}}}});
      const Json& e = list.back();
      auto pair = [](const Json& j, auto format) { return format(j.at("reactive")) + " / " + format(j.at("rho")); };
      // null: no pair came within the distance cutoff (infinite), as in the comparison's claims.json
      const auto distance = [](const Json& j) { return j.is_number() ? fixed(j.get<double>(), 4) : std::string("> cutoff"); };
      table << "| " << name << " | " << c.at("scenario").get<std::string>() << " | " << c.at("seed").dump() << " | " << e.at("rank").dump()
            << " | " << v.rho << " | " << v.reactive << " | " << v.same << " | "
            << pair(e.at("task_success"), [](const Json& j) { return std::string(j.get<bool>() ? "yes" : "no"); }) << " | "
            << pair(e.at("penetration_steps"), [](const Json& j) { return j.dump(); }) << " | " << pair(e.at("min_distance_m"), distance)
            << " |\n";
    } catch (const nlohmann::json::exception& error) {
      throw InputError("claims: '" + folder + "/claims.json': " + error.what());
    }
  }
  Json quantities = Json::array();
  for (const Tally& t : tallies)
    quantities.push_back({{"property", t.property}, {"quantity", t.quantity}, {"comparisons", t.comparisons}, {"rho", t.rho},
                          {"reactive", t.reactive}, {"same", t.same}, {"n/a", t.other}});
  Json j;
  j["study"] = "claims";
  j["scenarios"] = identity.value("scenarios", Json::array());
  j["seeds"] = identity.value("seeds", Json());
  j["duration_s"] = identity.value("duration_s", Json());
  j["comparisons"] = study.unit_folders.size();
  j["ranks"] = distribution ? Json(ranks) : Json(nullptr);
  j["rank_comparisons"] = distribution ? Json(distribution->units) : Json(nullptr);
  j["rank_busy_seconds"] = distribution ? Json(distribution->busy_seconds) : Json(nullptr);
  j["load_balance"] = distribution ? jsonNumberOrNull(distribution->loadBalance()) : Json(nullptr);
  j["comparison_list"] = list;
  j["quantities"] = quantities;
  const std::string json = j.dump(2);
  writeFileAtomically(out + "/claims.json", json + "\n");

  std::ostringstream md;
  md << "# The paper's claims over " << study.unit_folders.size() << " comparisons\n\n"
     << "Each comparison is `rhomp validate claims` of one scenario with one seed of its hand tracker (--mode reactive against "
     << "--mode rho, dynamic plant, simulated clock); its folder has its table (claims.md), claims.json and both runs. "
     << "Rows counted as in each table (context and n/a rows not counted). "
     << (distribution ? std::to_string(ranks) + " process(es) ran them" : std::string("Merged from shards")) << ".\n\n"
     << "| comparison | scenario | seed | rank | rows rho better | rows reactive better | rows same | task success (reactive / rho) "
     << "| penetration steps (reactive / rho) | min distance [m] (reactive / rho) |\n|---|---|---|---|---|---|---|---|---|---|\n"
     << table.str() << "\nPer quantity, the comparisons each mode wins:\n\n"
     << "| property | quantity | comparisons | rho better | reactive better | same | n/a |\n|---|---|---|---|---|---|---|\n";
  for (const Tally& t : tallies)
    md << "| " << t.property << " | " << t.quantity << " | " << t.comparisons << " | " << t.rho << " | " << t.reactive << " | " << t.same
       << " | " << t.other << " |\n";
  writeFileAtomically(out + "/claims.md", md.str());
  return json;
}

nlohmann::ordered_json runJson(const ClaimsRun& run) {
  const run::RunSummary& r = run.summary;
  nlohmann::ordered_json j;
  j["penetration_steps"] = r.penetration_steps;
  j["min_distance_m"] = r.min_distance_m;
  j["closest_pair"] = run.closest_pair;
  j["closest_t_s"] = run.closest_t;
  j["min_joint_limit_margin_rad"] = r.min_joint_limit_margin_rad;
  j["max_limit_violation_rad"] = r.max_limit_violation_rad;
  j["max_joint_velocity_change"] = {{"value", r.max_joint_velocity_change}, {"joint", r.max_velocity_change_at.joint}, {"t", r.max_velocity_change_at.t}};
  if (r.max_joint_velocity_jump >= 0)
    j["max_joint_velocity_jump"] = {{"value", r.max_joint_velocity_jump}, {"joint", r.max_velocity_jump_at.joint}, {"t", r.max_velocity_jump_at.t}};
  else
    j["max_joint_velocity_jump"] = nullptr;
  j["max_join_gap_rad"] = jsonNonNegativeOrNull(run.max_join_gap_rad);
  j["reactions"] = nlohmann::ordered_json::array();
  for (const run::Reaction& reaction : r.reactions)
    j["reactions"].push_back({{"name", reaction.name}, {"t_risk", reaction.t_risk}, {"t_start", jsonNonNegativeOrNull(reaction.t_start)},
                              {"latency_ms", jsonNonNegativeOrNull(reaction.latency_ms)}});
  j["interruptions"] = r.interruptions;
  j["grasp_time_s"] = jsonNonNegativeOrNull(r.grasp_time_s);
  j["release_time_s"] = jsonNonNegativeOrNull(r.release_time_s);
  j["place_error_m"] = jsonNonNegativeOrNull(r.place_error_m);
  j["task_success"] = run.task_success;
  j["optimized_fraction"] = r.optimized_fraction;
  j["optimized_fraction_outside_disturbances"] = r.optimized_fraction_outside_disturbances;
  j["tracking_error_rad"] = r.tracking_error_rad;
  j["peak_effort_ratio"] = r.peak_effort_ratio;
  j["wall_s"] = run.wall_s;
  return j;
}

}  // namespace

std::vector<ClaimsRow> claimsRows(const ClaimsResult& c) {
  const run::RunSummary& a = c.reactive.summary;
  const run::RunSummary& b = c.rho.summary;
  std::vector<ClaimsRow> rows;
  const std::string p1 = "1 continuous optimization", p2 = "2 future horizon (collisions, limits)",
                    p3 = "3 full movement optimized (task, smoothness)", p4 = "4 interruptible (reaction)";
  const std::string collision_claim = "no collision: the optimization keeps the robot and the cup off the obstacle and itself (Fig. 7, images 6, 9, 10)";

  rows.push_back({p2, "steps in penetration", std::to_string(a.penetration_steps), std::to_string(b.penetration_steps), collision_claim,
                  better(a.penetration_steps, b.penetration_steps, false, 0.0)});
  rows.push_back({p2, "minimum distance [m] (pair, time)",
                  fixed(a.min_distance_m, 4) + " (" + c.reactive.closest_pair + ", " + fixed(c.reactive.closest_t, 3) + " s)",
                  fixed(b.min_distance_m, 4) + " (" + c.rho.closest_pair + ", " + fixed(c.rho.closest_t, 3) + " s)", collision_claim,
                  better(a.min_distance_m, b.min_distance_m, true, 1e-4)});
  rows.push_back({p2, "minimum joint-limit margin [rad] (< 0: beyond a limit)", fixed(a.min_joint_limit_margin_rad, 4),
                  fixed(b.min_joint_limit_margin_rad, 4), "joint limits avoided (a cost term of eq. 11)",
                  better(a.min_joint_limit_margin_rad, b.min_joint_limit_margin_rad, true, 1e-4)});
  rows.push_back({p2, "max joint-limit violation of the plant [rad]", fixed(a.max_limit_violation_rad, 4), fixed(b.max_limit_violation_rad, 4),
                  "joint limits avoided", better(a.max_limit_violation_rad, b.max_limit_violation_rad, false, 1e-4)});

  rows.push_back({p3, "max joint velocity change over all steps [rad/s] (joint, time)",
                  velocityAt(a.max_joint_velocity_change, a.max_velocity_change_at), velocityAt(b.max_joint_velocity_change, b.max_velocity_change_at),
                  "a smooth movement without discontinuities (Fig. 6)", better(a.max_joint_velocity_change, b.max_joint_velocity_change, false, 1e-3)});
  rows.push_back({p3, "max joint velocity change at block joins [rad/s] (joint, time)", "- (no blocks)",
                  b.max_joint_velocity_jump >= 0 ? velocityAt(b.max_joint_velocity_jump, b.max_velocity_jump_at) : std::string("- (no joins)"),
                  "the next block starts from the optimal final state of the current one: seamless joins", "n/a"});
  rows.push_back({p3, "max joint position gap at block joins [rad]", "- (no blocks)",
                  c.rho.max_join_gap_rad >= 0 ? number(c.rho.max_join_gap_rad, 3) : std::string("- (no joins)"), "no discontinuities", "n/a"});
  rows.push_back({p3, "cup grasped at (earlier: faster)", timeOrNever(a.grasp_time_s), timeOrNever(b.grasp_time_s), "pick and place completed despite the disturbances",
                  a.grasp_time_s >= 0 && b.grasp_time_s >= 0 ? better(a.grasp_time_s, b.grasp_time_s, false, 1e-9)
                                                             : (a.grasp_time_s >= 0 ? "reactive" : b.grasp_time_s >= 0 ? "rho" : "same")});
  rows.push_back({p3, "cup released at (earlier: faster)", timeOrNever(a.release_time_s), timeOrNever(b.release_time_s), "pick and place completed",
                  a.release_time_s >= 0 && b.release_time_s >= 0 ? better(a.release_time_s, b.release_time_s, false, 1e-9)
                                                                 : (a.release_time_s >= 0 ? "reactive" : b.release_time_s >= 0 ? "rho" : "same")});
  rows.push_back({p3, "place error [m]", a.place_error_m >= 0 ? fixed(a.place_error_m, 4) : "-", b.place_error_m >= 0 ? fixed(b.place_error_m, 4) : "-",
                  "the cup put to the table's centre", better(a.place_error_m, b.place_error_m, false, 1e-4)});
  rows.push_back({p3, "task success (grasped, released, place error < 2 cm)", c.reactive.task_success ? "yes" : "no", c.rho.task_success ? "yes" : "no",
                  "yes", c.reactive.task_success == c.rho.task_success ? "same" : (c.rho.task_success ? "rho" : "reactive")});

  rows.push_back({p4, "disturbances detected", std::to_string(a.reactions.size()), std::to_string(b.reactions.size()),
                  "3, each answered by one of three reactions (cover left, cover right, retract)", "n/a"});
  // Disturbances paired by their detection (within kPairingWindow: the same reach); one that has
  // no partner in the other mode (a reach detected again after its reaction ended) stands alone.
  std::size_t i = 0, j = 0, row = 0;
  while (i < a.reactions.size() || j < b.reactions.size()) {
    const bool in_a = i < a.reactions.size(), in_b = j < b.reactions.size();
    const bool paired = in_a && in_b && std::abs(a.reactions[i].t_risk - b.reactions[j].t_risk) <= kPairingWindow;
    const bool take_a = paired || (in_a && (!in_b || a.reactions[i].t_risk < b.reactions[j].t_risk));
    const bool take_b = paired || !take_a;
    std::string verdict = "n/a";
    if (paired && a.reactions[i].latency_ms >= 0 && b.reactions[j].latency_ms >= 0)
      verdict = better(a.reactions[i].latency_ms, b.reactions[j].latency_ms, false, 1e-3);
    if (paired && a.reactions[i].name != b.reactions[j].name) verdict += " (different reactions)";
    rows.push_back({p4, "disturbance " + std::to_string(++row) + ": reaction skill, detection, latency",
                    take_a ? reactionText(a.reactions[i]) : "-", take_b ? reactionText(b.reactions[j]) : "-",
                    "optimization interrupted, the kinematic prediction from 2 steps ahead: reaction after 50 ms", verdict});
    i += take_a;
    j += take_b;
  }
  rows.push_back({p4, "interruptions of the optimization", "- (no optimization)", std::to_string(b.interruptions),
                  "one per disturbance", "n/a"});

  // 0 for the MP layer by definition (it has no optimizer): shown, not counted.
  rows.push_back({p1, "optimized fraction of the executed steps (at least one accepted EKS sweep)", fixed(a.optimized_fraction, 3),
                  fixed(b.optimized_fraction, 3), "continuously optimized; one T_s after a reaction the movement is optimal again",
                  "n/a (0 by definition for the MP layer)"});
  rows.push_back({p1, "optimized fraction outside disturbances", fixed(a.optimized_fraction_outside_disturbances, 3),
                  fixed(b.optimized_fraction_outside_disturbances, 3), "continuously optimized", "n/a (0 by definition for the MP layer)"});

  rows.push_back({"context", "plant tracking error, max [rad]", fixed(a.tracking_error_rad, 4), fixed(b.tracking_error_rad, 4), "-",
                  better(a.tracking_error_rad, b.tracking_error_rad, false, 1e-4)});
  rows.push_back({"context", "peak effort ratio (max torque / effort limit)", fixed(a.peak_effort_ratio, 3), fixed(b.peak_effort_ratio, 3), "-",
                  better(a.peak_effort_ratio, b.peak_effort_ratio, false, 1e-3)});
  return rows;
}

void ClaimsOptions::validate() const {
  if (shard_count < 1 || shard_index < 0 || shard_index >= shard_count)
    throw InputError("--shard K/N needs N >= 1 and 0 <= K < N (got " + std::to_string(shard_index) + "/" + std::to_string(shard_count) + ")");
  if (scenarios.empty()) throw InputError("validate claims: name at least one scenario file");
  if (seeds < 1) throw InputError("--seeds must be at least 1, got " + std::to_string(seeds));
  if (!(duration >= 0.0 && std::isfinite(duration)))
    throw InputError("--duration must be a non-negative time in s, 0 for the scenario's (got " + number(duration) + ")");
}

ClaimsResult runClaims(const std::string& scenario_file, int seed_offset, const ClaimsOptions& options, const std::string& out,
                       std::ostream& progress) {
  options.validate();
  scenario::Scenario s = scenario::loadScenario(scenario_file);
  if (options.duration > 0) s.duration = options.duration;
  s.hand.seed += static_cast<unsigned>(seed_offset);
  s.optimizer.eks.threads = threadsPerRank(s.optimizer.eks.threads, studyWorld());
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) throw InputError("--out: cannot create '" + out + "': " + ec.message());

  ClaimsResult result;
  result.out = out;
  result.scenario = s.name;
  result.file = scenario_file;
  result.seed = s.hand.seed;
  result.duration_s = std::lround(s.duration / s.dt) * s.dt;
  result.reactive = runMode(s, run::RunMode::Reactive, out + "/reactive", progress);
  result.rho = runMode(s, run::RunMode::Rho, out + "/rho", progress);
  result.rows = claimsRows(result);

  std::ofstream(out + "/claims.json") << claimsJson(result) << "\n";
  writeMarkdown(out + "/claims.md", result);
  return result;
}

ClaimsStudy runClaimsStudy(const ClaimsOptions& options, std::ostream& progress) {
  options.validate();
  // Every rank loads every scenario: the same input errors everywhere, and the folders' names.
  std::vector<std::string> names;
  std::vector<unsigned> seeds;  // each scenario's own
  Json files = Json::array();
  for (const std::string& file : options.scenarios) {
    const scenario::Scenario s = scenario::loadScenario(file);
    if (options.seeds > 1 && !s.hand.present)
      throw InputError(file + ": --seeds " + std::to_string(options.seeds) + " varies the hand tracker's seed, and this scenario has no human_hand");
    for (std::size_t other = 0; other < names.size(); ++other)
      if (names[other] == s.name)
        throw InputError(file + ": its name '" + s.name + "' is also " + options.scenarios[other] + "'s: their comparisons would share a folder");
    names.push_back(s.name);
    seeds.push_back(s.hand.seed);
    files.push_back({{"file", std::filesystem::path(file).filename().string()}, {"fnv1a64", fileHash(file)}});
  }
  FolderStudy folders;
  folders.kind = "claims";
  folders.identity = Json{{"scenarios", files}, {"seeds", options.seeds}, {"duration_s", options.duration}}.dump();
  for (std::size_t scenario = 0; scenario < names.size(); ++scenario)
    for (int k = 0; k < options.seeds; ++k)
      folders.unit_folders.push_back(names[scenario] + (options.seeds > 1 ? "-seed-" + std::to_string(seeds[scenario] + static_cast<unsigned>(k)) : ""));
  folders.shard_index = options.shard_index;
  folders.shard_count = options.shard_count;
  folders.resume = !options.resume.empty();
  folders.single = folders.unit_folders.size() == 1 && options.shard_count == 1 && !folders.resume;
  if (!folders.single)
    for (std::size_t scenario = 0; scenario < names.size(); ++scenario)
      if (!isUnitFolderName(names[scenario]))
        throw InputError(options.scenarios[scenario] + ": its name '" + names[scenario] +
                         "' cannot name a comparison's folder in a study (one folder name, no slash)");
  const std::string shard = "-shard-" + std::to_string(options.shard_index) + "-of-" + std::to_string(options.shard_count);
  folders.out = folders.resume        ? options.resume
                : !options.out.empty() ? options.out
                : folders.single       ? "results/" + names.front() + "/claims"
                                       : "results/claims" + (options.shard_count > 1 ? shard : std::string());
  return runFolderStudy(
      folders,
      [&](int unit, const std::string& folder) {
        runClaims(options.scenarios[static_cast<std::size_t>(unit / options.seeds)], unit % options.seeds, options, folder, progress);
      },
      "claims.json", writeOverview, progress);
}

ClaimsStudy mergeClaimsShards(const std::vector<std::string>& folders, const std::string& out) {
  const FolderStudy merged = mergeFolderStudies(folders, out, "claims");
  return {out, true, static_cast<int>(merged.unit_folders.size()), true, writeOverview(merged, nullptr, 0)};
}

std::string claimsJson(const ClaimsResult& c) {
  nlohmann::ordered_json j;
  j["scenario"] = c.scenario;
  j["file"] = c.file;
  j["seed"] = c.seed;
  j["duration_s"] = c.duration_s;
  j["plant"] = "dynamic";
  j["clock"] = "simulated";
  j["place_tolerance_m"] = kPlaceTolerance;
  j["reactive"] = runJson(c.reactive);
  j["rho"] = runJson(c.rho);
  j["rows"] = nlohmann::ordered_json::array();
  for (const ClaimsRow& row : c.rows)
    j["rows"].push_back({{"property", row.property}, {"quantity", row.quantity}, {"reactive", row.reactive}, {"rho", row.rho},
                         {"paper", row.paper}, {"better", row.better}});
  return j.dump(2);
}

}  // namespace rhomp::validation
