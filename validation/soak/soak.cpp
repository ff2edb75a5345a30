#include "soak/soak.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <limits>
#include <optional>
#include <random>
#include <sstream>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "common/input_error.hpp"
#include "common/json_number.hpp"
#include "common/percentile.hpp"
#include "common/progress.hpp"
#include "common/stopwatch.hpp"
#include "distributed/folder_units.hpp"
#include "distributed/study_folder.hpp"
#include "horizon/receding_horizon.hpp"
#include "plant/divergence.hpp"
#include "run/controller.hpp"
#include "scenario/scenario.hpp"

namespace rhomp::validation {

namespace {

constexpr double kRiskZone = 0.3;  ///< [m] a reach in the risk zone comes this close to the protected object

/// Resident memory of this process [MB] (/proc/self/statm; 0 where it cannot be read).
double residentMegabytes() {
  std::ifstream statm("/proc/self/statm");
  long total = 0, resident = 0;
  if (!(statm >> total >> resident)) return 0.0;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

BlockTimes blockTimes(const std::vector<double>& milliseconds) {
  if (milliseconds.empty()) return {};
  return {static_cast<int>(milliseconds.size()), percentile(milliseconds, 0.5), percentile(milliseconds, 0.99),
          *std::max_element(milliseconds.begin(), milliseconds.end())};
}

/// The randomized human of one episode: a state machine of rest, approach, hold and withdraw,
/// and what the tracker gets of it.
class RandomHuman {
 public:
  RandomHuman(unsigned seed, int episode, const Eigen::Vector3d& rest, double noise, double dt)
      : rest_(rest), position_(rest), noise_(noise), dt_(dt) {
    std::seed_seq seeds{seed, static_cast<unsigned>(episode), 0x50a4u};
    rng_.seed(seeds);
    next_reach_ = uniform(1.0, 4.0);
  }

  /// Moves the hand to episode time t (called once per step, t increasing); `object`: where the
  /// protected object is now. Returns true when a reach starts at this step.
  bool advance(double t, const Eigen::Vector3d& object) {
    bool started = false;
    switch (phase_) {
      case Phase::Rest:
        moveTowards(rest_);
        if (t >= next_reach_) {
          // From a random direction on the far side (+x: the human's side of the table), stopping
          // 0 .. 0.35 m short of the object.
          const double angle = uniform(-1.2, 1.2), elevation = uniform(0.0, 0.6);
          const Eigen::Vector3d direction(std::cos(angle) * std::cos(elevation), std::sin(angle) * std::cos(elevation), std::sin(elevation));
          target_ = object + uniform(0.0, 0.35) * direction;
          target_.z() = std::max(target_.z(), object.z() - 0.02);
          rest_reach_ = object + 0.7 * direction + Eigen::Vector3d(0, 0, 0.1);
          speed_ = uniform(0.25, 1.0);
          phase_ = Phase::Approach;
          started = true;
        }
        break;
      case Phase::Approach:
        if (moveTowards(target_)) phase_ = Phase::Hold, hold_until_ = t + uniform(0.3, 2.5);
        break;
      case Phase::Hold:
        if (t >= hold_until_) phase_ = Phase::Withdraw, speed_ = uniform(0.25, 1.0);
        break;
      case Phase::Withdraw:
        if (moveTowards(rest_reach_)) phase_ = Phase::Rest, rest_ = rest_reach_, next_reach_ = t + uniform(1.5, 8.0);
        break;
    }
    return started;
  }
  bool reaching() const { return phase_ != Phase::Rest; }
  const Eigen::Vector3d& position() const { return position_; }

  /// The tracker's sample at this step: noisy, missing (a dropout) or NaN (a burst).
  std::optional<Eigen::Vector3d> sample(double t) {
    if (t >= dropout_until_ && t >= nan_until_) {
      if (uniform(0.0, 1.0) < dt_ / 8.0) dropout_until_ = t + uniform(0.05, 0.5);
      else if (uniform(0.0, 1.0) < dt_ / 15.0) nan_until_ = t + uniform(0.05, 0.3);
    }
    if (t < dropout_until_) return std::nullopt;
    if (t < nan_until_) return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    return position_ + noise_ * Eigen::Vector3d(gauss_(rng_), gauss_(rng_), gauss_(rng_));
  }

  /// Whether the obstacle jumps at this step, and its offset from where it started.
  std::optional<Eigen::Vector3d> obstacleJump(double t) {
    if (t < next_jump_) return std::nullopt;
    next_jump_ = t + uniform(8.0, 20.0);
    return Eigen::Vector3d(uniform(-0.05, 0.05), uniform(-0.05, 0.05), 0.0);
  }

 private:
  enum class Phase { Rest, Approach, Hold, Withdraw };
  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }
  /// One step at speed_ towards `goal`; true when there.
  bool moveTowards(const Eigen::Vector3d& goal) {
    const Eigen::Vector3d gap = goal - position_;
    const double step = speed_ * dt_;
    if (gap.norm() <= step) {
      position_ = goal;
      return true;
    }
    position_ += step * gap.normalized();
    return false;
  }

  std::mt19937_64 rng_;
  std::normal_distribution<double> gauss_{0.0, 1.0};
  Eigen::Vector3d rest_, position_, target_ = Eigen::Vector3d::Zero(), rest_reach_ = Eigen::Vector3d::Zero();
  double noise_, dt_, speed_ = 0.5;
  Phase phase_ = Phase::Rest;
  double next_reach_ = 0.0, hold_until_ = 0.0, dropout_until_ = -1.0, nan_until_ = -1.0, next_jump_ = 8.0;
};

/// " (pair: steps, ...)", or "" without penetrations.
std::string penetrationPairs(const std::map<std::string, int>& pairs) {
  std::string text;
  for (const auto& [name, steps] : pairs) text += (text.empty() ? " (" : ", ") + name + ": " + std::to_string(steps);
  return text.empty() ? text : text + ")";
}

int nonFinite(const Eigen::Ref<const Eigen::VectorXd>& values) {
  return static_cast<int>((!values.array().isFinite()).count());
}

/// The object the human reaches for: the hand's first risk object, else the first graspable (-1: none).
int protectedObject(const scenario::Scenario& sc) {
  return !sc.hand.risk_objects.empty()          ? sc.hand.risk_objects.front()
         : !sc.simulator->graspables().empty() ? sc.simulator->graspables().front().object
                                               : -1;
}

/// The scenario of a soak, checked, with this rank's share of the cores for the EKS.
scenario::Scenario soakScenario(const SoakOptions& options) {
  scenario::Scenario sc = scenario::loadScenario(options.scenario);
  sc.optimizer.eks.threads = threadsPerRank(sc.optimizer.eks.threads, studyWorld());
  if (!sc.hand.present || sc.hand_object < 0) throw InputError(sc.file + ": validate soak needs a human_hand in the scenario");
  if (protectedObject(sc) < 0) throw InputError(sc.file + ": validate soak needs an object the human reaches for (a graspable or human_hand.risk_objects)");
  if (std::lround(sc.duration / sc.dt) < 1 || std::lround(options.duration / sc.dt) < 1)
    throw InputError("validate soak: --duration " + std::to_string(options.duration) + " s is shorter than the scenario's step of " +
                     std::to_string(sc.dt) + " s");
  return sc;
}

}  // namespace

SoakResult runSoak(const SoakOptions& options, std::ostream& progress_out) {
  const scenario::Scenario sc = soakScenario(options);
  const int object = protectedObject(sc);
  const int episode_steps = static_cast<int>(std::lround(sc.duration / sc.dt));
  const int total_steps = static_cast<int>(std::lround(options.duration / sc.dt));
  const robot::CollisionModel& collision = *sc.collision;
  int obstacle = -1;
  for (std::size_t o = 0; o < collision.environment().size(); ++o)
    if (collision.environment()[o].name == "obstacle") obstacle = static_cast<int>(o);
  const Eigen::Vector3d rest = sc.hand.positions.empty() || !sc.hand.positions.front().allFinite()
                                   ? Eigen::Vector3d(1.4, -0.8, 1.0)
                                   : sc.hand.positions.front();

  SoakResult result;
  result.out = options.out.empty() ? "results/" + sc.name + "/soak" : options.out;
  std::error_code ec;
  std::filesystem::create_directories(result.out, ec);
  std::ofstream minutes_csv(result.out + "/minutes.csv"), reaches_csv(result.out + "/reaches.csv");
  if (!minutes_csv || !reaches_csv) throw InputError(result.out + ": cannot write the soak's files there");
  minutes_csv << "minute,steps,episodes,reaches_in_risk_zone,reactions_answered,disturbances,penetration_steps,min_distance_m,"
                 "nan_values,blocks,block_ms_p50,block_ms_p99,block_ms_max,rss_mb\n";
  reaches_csv << "episode,t_start_s,closest_m,in_risk_zone,answered\n";

  const int steps_per_minute = static_cast<int>(std::lround(60.0 / sc.dt));
  const int minutes = (total_steps + steps_per_minute - 1) / steps_per_minute;
  result.minutes.resize(static_cast<std::size_t>(minutes));
  for (int m = 0; m < minutes; ++m) result.minutes[m].minute = m, result.minutes[m].min_distance_m = std::numeric_limits<double>::infinity();
  std::vector<std::vector<double>> minute_blocks(static_cast<std::size_t>(minutes));
  std::vector<double> all_blocks;
  result.min_distance_m = std::numeric_limits<double>::infinity();
  robot::CollisionData distances = collision.createData();
  Progress progress(progress_out, sc.name + " soak", options.duration);
  const auto wall_start = std::chrono::steady_clock::now();
  int global = 0;  // the soak's step
  auto minuteOf = [&](int step) { return std::min(step / steps_per_minute, minutes - 1); };
  // Writes minute m's row (after its last step, or at the end).
  int written_minutes = 0;
  auto closeMinutesUpTo = [&](int last) {
    for (; written_minutes <= last && written_minutes < minutes; ++written_minutes) {
      SoakMinute& row = result.minutes[written_minutes];
      row.rss_mb = residentMegabytes();
      if (written_minutes == 0) result.rss_after_first_minute_mb = row.rss_mb;
    }
  };

  for (int episode = 0; global < total_steps; ++episode) {
    const int episode_start = global;
    ++result.episodes;
    ++result.minutes[minuteOf(global)].episodes;
    run::Controller controller(sc, {run::RunMode::Rho, false, nullptr});
    const predict::SimulationState& state = controller.state();
    const std::unique_ptr<plant::Plant> plant = plant::makePlant(plant::PlantKind::Dynamic, *sc.robot, sc.plant);
    plant->reset(state.q);
    plant::DivergenceMonitor divergence(*sc.robot, sc.plant.divergence);
    RandomHuman human(options.seed, episode, rest, sc.hand.noise, sc.dt);
    const Eigen::Vector3d obstacle_start =
        obstacle >= 0 ? Eigen::Vector3d(state.world.object_pose[obstacle].translation()) : Eigen::Vector3d::Zero();
    std::optional<SoakReach> reach;  // the reach under way
    double reach_end = 0.0;          // when the last reach ended (answers count until the release time after it)
    auto closeReach = [&] {
      if (!reach) return;
      reach->in_risk_zone = reach->closest_m < kRiskZone;
      SoakMinute& row = result.minutes[minuteOf(episode_start + static_cast<int>(std::lround(reach->t_start / sc.dt)))];
      row.reaches_in_risk_zone += reach->in_risk_zone;
      row.reactions_answered += reach->in_risk_zone && reach->answered;
      ++result.reaches;
      result.reaches_in_risk_zone += reach->in_risk_zone;
      result.reactions_answered += reach->in_risk_zone && reach->answered;
      reaches_csv << reach->episode << "," << reach->t_start << "," << reach->closest_m << "," << reach->in_risk_zone << ","
                  << reach->answered << "\n";
      result.reach_list.push_back(*reach);
      reach.reset();
    };
    for (int k = 0; k < episode_steps && global < total_steps; ++k, ++global) {
      const double t = k * sc.dt;
      SoakMinute& row = result.minutes[minuteOf(global)];
      const Eigen::Vector3d object_position = state.world.object_pose[object].translation();
      if (human.advance(t, object_position)) {
        closeReach();
        reach = SoakReach{episode, t, std::numeric_limits<double>::infinity(), false, false};
      }
      if (reach) {
        reach->closest_m = std::min(reach->closest_m, (human.position() - object_position).norm());
        if (human.reaching()) reach_end = t;
        if (controller.activeReaction() != "none") reach->answered = true;
        if (!human.reaching() && t - reach_end > sc.disturbance.release_time + 0.5) closeReach();
      }
      if (obstacle >= 0)
        if (const std::optional<Eigen::Vector3d> jump = human.obstacleJump(t)) controller.setObjectPosition(obstacle, obstacle_start + *jump);
      controller.setObjectPosition(sc.hand_object, human.position());
      controller.step(t, plant->q(), human.sample(t));
      row.disturbances += controller.lastEvent() == run::DisturbanceEvent::Onset;
      const Eigen::VectorXd command = state.q;
      const int bad = nonFinite(command) + !std::isfinite(controller.risk());
      std::string divergence_message;
      try {
        plant->advance(command, sc.dt);
        if (!divergence.check(state.t, command, *plant)) divergence_message = divergence.message();
      } catch (const std::runtime_error& error) {
        divergence_message = std::string("the plant's integration failed: ") + error.what();
      }
      const bool diverged = !divergence_message.empty();
      if (diverged) result.divergences.push_back("episode " + std::to_string(episode) + ": " + divergence_message);
      row.nan_values += bad + nonFinite(plant->q());
      controller.measure(plant->q());
      ++row.steps;

      motion::placeObjects(state.world, distances);
      collision.calcDistances(controller.kinematics(), distances, 0.2);
      double min_distance = std::numeric_limits<double>::infinity();
      std::size_t closest = 0;
      for (std::size_t p = 0; p < distances.pair.size(); ++p)
        if (distances.pair[p].distance < min_distance) min_distance = distances.pair[p].distance, closest = p;
      row.min_distance_m = std::min(row.min_distance_m, min_distance);
      row.penetration_steps += min_distance < 0.0;
      if (min_distance < 0.0) ++result.penetration_pairs[collision.pairName(static_cast<int>(closest))];
      if ((global + 1) % steps_per_minute == 0) closeMinutesUpTo(minuteOf(global));
      if (global % 400 == 0)
        progress.update(global * sc.dt, "t = " + std::to_string(static_cast<int>(global * sc.dt)) + " / " +
                                            std::to_string(static_cast<int>(options.duration)) + " s simulated, episode " +
                                            std::to_string(episode + 1));
      if (diverged) {
        ++result.plant_divergences;
        global += 1;  // the episode ends here; the next starts afresh
        break;
      }
    }
    closeReach();
    // The episode's blocks, at the minute they started.
    for (const horizon::ExecutedBlock& block : controller.scheduler()->blocks())
      if (block.source == horizon::BlockSource::Optimized) {
        minute_blocks[minuteOf(episode_start + block.start_step)].push_back(block.optimization_ms);
        all_blocks.push_back(block.optimization_ms);
      }
    const bool completed = global - episode_start == episode_steps;
    result.episodes_completed += completed;
    if (sc.target && completed) {
      const Eigen::Vector3d placed = state.world.object_pose[sc.target->object].translation();
      result.tasks_succeeded += !state.world.grasped[sc.target->object] && (placed - sc.target->position).norm() < 0.02;
    }
  }
  closeMinutesUpTo(minutes - 1);
  progress.finish();
  result.wall_s = secondsSince(wall_start);
  result.duration_s = global * sc.dt;
  result.steps = global;
  for (int m = 0; m < minutes; ++m) {
    SoakMinute& row = result.minutes[m];
    row.block_time = blockTimes(minute_blocks[m]);
    result.nan_values += row.nan_values;
    result.disturbances += row.disturbances;
    result.penetration_steps += row.penetration_steps;
    result.min_distance_m = std::min(result.min_distance_m, row.min_distance_m);
    minutes_csv << row.minute << "," << row.steps << "," << row.episodes << "," << row.reaches_in_risk_zone << ","
                << row.reactions_answered << "," << row.disturbances << "," << row.penetration_steps << "," << row.min_distance_m << ","
                << row.nan_values << "," << row.block_time.blocks << "," << row.block_time.p50 << "," << row.block_time.p99 << ","
                << row.block_time.max << "," << row.rss_mb << "\n";
  }
  result.block_time = blockTimes(all_blocks);
  result.rss_end_mb = result.minutes.back().rss_mb;
  result.rss_growth_mb = minutes > 1 ? result.rss_end_mb - result.rss_after_first_minute_mb : 0.0;

  std::ofstream(result.out + "/summary.json") << soakJson(result) << "\n";
  std::ofstream md(result.out + "/summary.md");
  md << "# Soak: " << sc.name << ", " << result.duration_s << " s simulated (rho, dynamic plant, simulated clock), seed "
     << options.seed << "\n\n"
     << "| figure | value |\n|---|---|\n"
     << "| episodes (task restarts) | " << result.episodes << " (" << result.episodes_completed << " ran their whole "
     << sc.duration << " s; of them " << result.tasks_succeeded << " placed the cup within 2 cm) |\n"
     << "| steps | " << result.steps << " |\n"
     << "| non-finite values (commands, measured joints, risk) | " << result.nan_values << " |\n"
     << "| reaches in the risk zone (< " << kRiskZone << " m) / answered by a reaction | " << result.reaches_in_risk_zone << " / "
     << result.reactions_answered << " (of " << result.reaches << " reaches) |\n"
     << "| disturbances detected | " << result.disturbances << " |\n"
     << "| penetration steps | " << result.penetration_steps << penetrationPairs(result.penetration_pairs) << " |\n"
     << "| min distance [m] | " << result.min_distance_m << " |\n"
     << "| block optimization [ms] p50 / p99 / max | " << result.block_time.p50 << " / " << result.block_time.p99 << " / "
     << result.block_time.max << " (" << result.block_time.blocks << " blocks) |\n"
     << "| resident memory [MB] after the first minute / at the end (growth) | " << result.rss_after_first_minute_mb << " / "
     << result.rss_end_mb << " (" << result.rss_growth_mb << ") |\n"
     << "| plant divergences | " << result.plant_divergences << " |\n"
     << "| wall time [s] | " << result.wall_s << " |\n\n"
     << "A reach is in the risk zone when the true hand comes within " << kRiskZone
     << " m of the protected object, answered when a reaction skill is active while it lasts or within the release time after it.\n";
  int unanswered = 0;
  for (const SoakReach& r : result.reach_list)
    if (r.in_risk_zone && !r.answered) {
      if (unanswered++ == 0) md << "\nUnanswered reaches in the risk zone (episode, start, closest):\n\n";
      md << "- episode " << r.episode << ", t = " << r.t_start << " s, " << r.closest_m << " m\n";
    }
  for (const std::string& message : result.divergences) md << "\nPlant divergence: " << message << "\n";
  return result;
}

std::string soakJson(const SoakResult& r) {
  using Json = nlohmann::ordered_json;
  auto times = [](const BlockTimes& b) { return Json{{"blocks", b.blocks}, {"p50", b.p50}, {"p99", b.p99}, {"max", b.max}}; };
  Json minutes = Json::array();
  for (const SoakMinute& m : r.minutes)
    minutes.push_back({{"minute", m.minute}, {"steps", m.steps}, {"reaches_in_risk_zone", m.reaches_in_risk_zone},
                       {"reactions_answered", m.reactions_answered}, {"penetration_steps", m.penetration_steps},
                       {"nan_values", m.nan_values}, {"block_time_ms", times(m.block_time)}, {"rss_mb", m.rss_mb}});
  const Json out = {{"duration_s", r.duration_s},
                    {"steps", r.steps},
                    {"episodes", r.episodes},
                    {"episodes_completed", r.episodes_completed},
                    {"tasks_succeeded", r.tasks_succeeded},
                    {"nan_values", r.nan_values},
                    {"reaches", r.reaches},
                    {"reaches_in_risk_zone", r.reaches_in_risk_zone},
                    {"reactions_answered", r.reactions_answered},
                    {"disturbances", r.disturbances},
                    {"penetration_steps", r.penetration_steps},
                    {"min_distance_m", r.min_distance_m},
                    {"penetration_pairs", r.penetration_pairs},
                    {"rss_after_first_minute_mb", r.rss_after_first_minute_mb},
                    {"rss_end_mb", r.rss_end_mb},
                    {"rss_growth_mb", r.rss_growth_mb},
                    {"block_time_ms", times(r.block_time)},
                    {"plant_divergences", r.plant_divergences},
                    {"wall_s", r.wall_s},
                    {"minutes", minutes}};
  return out.dump(2);
}

namespace {

/// The overview of a study of several seeds, from their folders (summary.json, unit.json):
/// written to `out`/summary.json and summary.md; returns the JSON. `distribution`: of this run
/// (null for a merged study: its processes are the shards').
std::string writeOverview(const FolderStudy& study, const WorkDistribution* distribution, int ranks) {
  using Json = nlohmann::ordered_json;
  const Json identity = Json::parse(study.identity);
  Json scenario, duration;
  unsigned first_seed = 0;
  try {
    scenario = identity.at("scenario"), duration = identity.at("duration_s");
    first_seed = identity.at("seed").get<unsigned>();
  } catch (const nlohmann::json::exception& error) {
    throw InputError("soak: '" + study.out + "/study.json': " + error.what());
  }
  auto readSummary = [](const std::string& folder) {
    std::ifstream in(folder + "/summary.json");
    Json json = Json::parse(in, nullptr, false);
    if (!in || json.is_discarded() || !json.is_object()) throw InputError("soak: cannot read '" + folder + "/summary.json'");
    return json;
  };
  // Totals of the counts, the worst of the extremes, a row per seed.
  const std::vector<std::string> counted = {"steps", "episodes", "episodes_completed", "tasks_succeeded", "nan_values", "reaches",
                                            "reaches_in_risk_zone", "reactions_answered", "disturbances", "penetration_steps",
                                            "plant_divergences"};
  Json totals;
  for (const std::string& key : counted) totals[key] = 0;
  double min_distance = std::numeric_limits<double>::infinity(), max_rss_growth = -std::numeric_limits<double>::infinity();
  double max_block_p99 = 0.0, max_block = 0.0;
  Json list = Json::array(), seeds = Json::array();
  std::ostringstream rows;
  const auto distance = [](const Json& j) { return j.is_number() ? j.get<double>() : std::numeric_limits<double>::infinity(); };
  for (std::size_t unit = 0; unit < study.unit_folders.size(); ++unit) {
    const std::string folder = study.out + "/" + study.unit_folders[unit];
    const Json r = readSummary(folder);
    try {
      const unsigned seed = first_seed + static_cast<unsigned>(unit);
      seeds.push_back(seed);
      for (const std::string& key : counted) totals[key] = totals[key].get<long>() + r.at(key).get<long>();
      min_distance = std::min(min_distance, distance(r.at("min_distance_m")));  // null: none within the cutoff
      max_rss_growth = std::max(max_rss_growth, r.at("rss_growth_mb").get<double>());
      const Json& times = r.at("block_time_ms");
      max_block_p99 = std::max(max_block_p99, times.at("p99").get<double>());
      max_block = std::max(max_block, times.at("max").get<double>());
      list.push_back({{"seed", seed}, {"folder", study.unit_folders[unit]}, {"rank", folderUnitRank(folder)},
                      {"episodes", r.at("episodes")}, {"tasks_succeeded", r.at("tasks_succeeded")}, {"nan_values", r.at("nan_values")},
                      {"reaches_in_risk_zone", r.at("reaches_in_risk_zone")}, {"reactions_answered", r.at("reactions_answered")},
                      {"penetration_steps", r.at("penetration_steps")}, {"min_distance_m", r.at("min_distance_m")},
                      {"rss_growth_mb", r.at("rss_growth_mb")}, {"block_time_ms", times},
                      {"plant_divergences", r.at("plant_divergences")}, {"wall_s", r.at("wall_s")}});
      rows << "| " << seed << " | " << folderUnitRank(folder) << " | " << r.at("episodes").dump() << " | " << r.at("tasks_succeeded").dump()
           << " | " << r.at("nan_values").dump() << " | " << r.at("reaches_in_risk_zone").dump() << " / " << r.at("reactions_answered").dump()
           << " | " << r.at("penetration_steps").dump() << " | " << distance(r.at("min_distance_m")) << " | " << times.at("p99").get<double>()
           << " / " << times.at("max").get<double>() << " | " << r.at("rss_growth_mb").get<double>() << " | "
           << r.at("plant_divergences").dump() << " | " << r.at("wall_s").get<double>() << " |\n";
    } catch (const nlohmann::json::exception& error) {
      throw InputError("soak: '" + folder + "/summary.json': " + error.what());
    }
  }
  Json j;
  j["study"] = "soak";
  j["scenario"] = scenario;
  j["duration_s"] = duration;
  j["seeds"] = seeds;
  j["ranks"] = distribution ? Json(ranks) : Json(nullptr);
  j["rank_soaks"] = distribution ? Json(distribution->units) : Json(nullptr);
  j["rank_busy_seconds"] = distribution ? Json(distribution->busy_seconds) : Json(nullptr);
  j["load_balance"] = distribution ? jsonNumberOrNull(distribution->loadBalance()) : Json(nullptr);
  j["totals"] = totals;
  j["min_distance_m"] = min_distance;
  j["max_rss_growth_mb"] = max_rss_growth;
  j["max_block_time_ms"] = {{"p99", max_block_p99}, {"max", max_block}};
  j["soak_list"] = list;
  const std::string json = j.dump(2);
  writeFileAtomically(study.out + "/summary.json", json + "\n");
  std::ostringstream md;
  md << "# Soak: " << (scenario.is_object() ? scenario.value("file", std::string("?")) : std::string("?")) << ", " << study.unit_folders.size() << " seeds of " << duration.dump()
     << " s simulated each (rho, dynamic plant, simulated clock)\n\n"
     << "Each seed is one long run in one process (its folder seed-<seed> has its minutes, reaches and summary); "
     << (distribution ? std::to_string(ranks) + " process(es) ran them" : std::string("merged from shards")) << ".\n\n"
     << "Totals: " << totals["episodes"].dump() << " episodes (" << totals["tasks_succeeded"].dump() << " placed the cup), "
     << totals["nan_values"].dump() << " non-finite values, " << totals["reaches_in_risk_zone"].dump() << " reaches in the risk zone of which "
     << totals["reactions_answered"].dump() << " answered, " << totals["penetration_steps"].dump() << " penetration steps (min distance "
     << min_distance << " m), " << totals["plant_divergences"].dump() << " plant divergences; the largest memory growth " << max_rss_growth
     << " MB, block optimization p99 " << max_block_p99 << " ms at worst (max " << max_block << " ms).\n\n"
     << "| seed | rank | episodes | tasks succeeded | non-finite values | reaches in risk zone / answered | penetration steps | "
        "min distance [m] | block ms p99 / max | memory growth [MB] | plant divergences | wall [s] |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|\n"
     << rows.str();
  writeFileAtomically(study.out + "/summary.md", md.str());
  return json;
}

}  // namespace

SoakStudy runSoakStudy(const SoakOptions& options, std::ostream& progress) {
  if (options.seeds < 1) throw InputError("--seeds must be at least 1, got " + std::to_string(options.seeds));
  if (options.shard_count < 1 || options.shard_index < 0 || options.shard_index >= options.shard_count)
    throw InputError("--shard K/N needs N >= 1 and 0 <= K < N (got " + std::to_string(options.shard_index) + "/" +
                     std::to_string(options.shard_count) + ")");
  const std::string name = soakScenario(options).name;  // on every rank: the same input errors everywhere
  FolderStudy folders;
  folders.kind = "soak";
  folders.identity = nlohmann::ordered_json{
      {"scenario", {{"file", std::filesystem::path(options.scenario).filename().string()}, {"fnv1a64", fileHash(options.scenario)}}},
      {"duration_s", options.duration},
      {"seed", options.seed},
      {"seeds", options.seeds}}.dump();
  for (int k = 0; k < options.seeds; ++k) folders.unit_folders.push_back("seed-" + std::to_string(options.seed + static_cast<unsigned>(k)));
  folders.shard_index = options.shard_index;
  folders.shard_count = options.shard_count;
  folders.resume = !options.resume.empty();
  folders.single = options.seeds == 1 && options.shard_count == 1 && !folders.resume;
  folders.out = folders.resume ? options.resume
                : !options.out.empty() ? options.out
                : folders.single       ? "results/" + name + "/soak"
                                       : "results/" + name + "/soak-seeds" +
                                       (options.shard_count > 1 ? "-shard-" + std::to_string(options.shard_index) + "-of-" +
                                                                      std::to_string(options.shard_count)
                                                                : std::string());
  return runFolderStudy(
      folders,
      [&](int unit, const std::string& folder) {
        SoakOptions one = options;
        one.seed = options.seed + static_cast<unsigned>(unit);
        one.out = folder;
        runSoak(one, progress);
      },
      "summary.json", writeOverview, progress);
}

SoakStudy mergeSoakShards(const std::vector<std::string>& folders, const std::string& out) {
  const FolderStudy merged = mergeFolderStudies(folders, out, "soak");
  return {out, true, static_cast<int>(merged.unit_folders.size()), true, writeOverview(merged, nullptr, 0)};
}

}  // namespace rhomp::validation
