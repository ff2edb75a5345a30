/// `rhomp validate claims`: the files and the table's rows of a short run (the first 3 s of
/// candy-obstacle.yaml, one disturbance), and its input errors. No thresholds on the figures.

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "claims/claims.hpp"
#include "common/input_error.hpp"
#include "test_support.hpp"

using namespace rhomp;

TEST(ClaimsValidation, WritesTheTableAndBothRuns) {
  const test::TempFile folder("unused", "");
  validation::ClaimsOptions options;
  options.scenarios = {test::sourcePath("models/scenarios/candy-obstacle.yaml")};
  options.duration = 3.0;  // the first disturbance comes at about 1.4 s
  options.out = folder.dir() + "/out";
  std::ostringstream progress;
  const validation::ClaimsResult result = validation::runClaims(options.scenarios.front(), 0, options, options.out, progress);
  EXPECT_EQ(result.scenario, "candy-obstacle");
  EXPECT_DOUBLE_EQ(result.duration_s, 3.0);
  EXPECT_EQ(result.reactive.summary.mode, "reactive");
  EXPECT_EQ(result.rho.summary.mode, "rho");
  EXPECT_EQ(result.rho.summary.plant, "dynamic");
  EXPECT_FALSE(result.rho.summary.realtime);
  EXPECT_NE(result.reactive.closest_pair, "none");
  ASSERT_FALSE(result.rho.summary.reactions.empty());

  for (const char* mode : {"reactive", "rho"}) {
    EXPECT_TRUE(std::filesystem::exists(options.out + "/" + mode + "/run.csv")) << mode;
    EXPECT_TRUE(std::filesystem::exists(options.out + "/" + mode + "/summary.json")) << mode;
  }
  const std::string table = test::readFile(options.out + "/claims.md");
  EXPECT_NE(table.find("| property | quantity | reactive (MP layer alone) | rho | what the paper claims | better |"), std::string::npos);
  for (const char* quantity : {"| steps in penetration |", "| minimum distance [m]", "| minimum joint-limit margin [rad]",
                               "| max joint velocity change over all steps", "| max joint velocity change at block joins",
                               "| disturbance 1: reaction skill", "| cup grasped at", "| cup released at", "| place error [m] |",
                               "| task success", "| optimized fraction of the executed steps (at least one accepted EKS sweep) |"})
    EXPECT_NE(table.find(quantity), std::string::npos) << quantity;
  for (const validation::ClaimsRow& row : result.rows)
    EXPECT_TRUE(row.better == "rho" || row.better == "reactive" || row.better == "same" || row.better.rfind("n/a", 0) == 0 ||
                row.better.find("(different reactions)") != std::string::npos)
        << row.quantity << ": " << row.better;

  // Rows that are 0 by definition for the MP layer are shown and not counted; a reaction's latency
  // is the same quantity in both modes (simulated clock: the MP layer's detecting tick reacts).
  for (const validation::ClaimsRow& row : result.rows)
    if (row.quantity.rfind("optimized fraction", 0) == 0) {
      EXPECT_EQ(row.better.rfind("n/a", 0), 0u) << row.quantity;
    }
  ASSERT_FALSE(result.reactive.summary.reactions.empty());
  EXPECT_EQ(result.reactive.summary.reactions[0].latency_ms, 0.0);
  EXPECT_GT(result.reactive.summary.reactions[0].compute_ms, 0.0);
  EXPECT_GT(result.rho.summary.reactions[0].latency_ms, 0.0);

  const nlohmann::json json = nlohmann::json::parse(test::readFile(options.out + "/claims.json"));
  for (const char* key : {"scenario", "reactive", "rho", "rows"}) EXPECT_TRUE(json.contains(key)) << key;
  EXPECT_EQ(json["rows"].size(), result.rows.size());
  for (const char* key : {"penetration_steps", "min_distance_m", "min_joint_limit_margin_rad", "max_joint_velocity_change", "reactions",
                          "task_success", "optimized_fraction"})
    EXPECT_TRUE(json["rho"].contains(key)) << key;
  EXPECT_EQ(json["reactive"]["optimized_fraction"], 0.0);
}

TEST(ClaimsValidation, BadInputIsAClearError) {
  validation::ClaimsOptions options;
  options.scenarios = {test::sourcePath("models/scenarios/candy-obstacle.yaml")};
  options.duration = -1.0;
  EXPECT_THROW(validation::runClaimsStudy(options, std::cerr), InputError);
  options.duration = 0.0;
  options.seeds = 0;
  EXPECT_THROW(validation::runClaimsStudy(options, std::cerr), InputError);
  options.seeds = 1;
  options.scenarios = {};
  EXPECT_THROW(validation::runClaimsStudy(options, std::cerr), InputError);
  options.scenarios = {test::sourcePath("models/scenarios/candy-obstacle.yaml")};

  auto [code, err] = test::runRhomp("validate claims /no/such/scenario.yaml");
  EXPECT_EQ(code, 2);
  EXPECT_NE(err.find("rhomp: error:"), std::string::npos) << err;
  EXPECT_NE(err.find("/no/such/scenario.yaml"), std::string::npos) << err;
  const std::string& scenario = options.scenarios.front();
  std::tie(code, err) = test::runRhomp("validate claims " + scenario + " --duration -2");
  EXPECT_EQ(code, 2);
  EXPECT_NE(err.find("--duration must be a non-negative time"), std::string::npos) << err;
  std::tie(code, err) = test::runRhomp("validate claims " + scenario + " " + scenario + " --duration 0.1");
  EXPECT_EQ(code, 2);
  EXPECT_NE(err.find("its name 'candy-obstacle' is also"), std::string::npos) << err;
  const std::string no_hand = test::sourcePath("models/scenarios/reach-iiwa.yaml");
  std::tie(code, err) = test::runRhomp("validate claims " + no_hand + " --seeds 2 --duration 0.1");
  EXPECT_EQ(code, 2);
  EXPECT_NE(err.find("has no human_hand"), std::string::npos) << err;
  EXPECT_NE(err.find("reach-iiwa.yaml"), std::string::npos) << err;
}

/// A study of the first `duration` s of candy-obstacle.yaml with `seeds` seeds of its tracker.
validation::ClaimsOptions seedStudy(int seeds, double duration, const std::string& out) {
  validation::ClaimsOptions options;
  options.scenarios = {test::sourcePath("models/scenarios/candy-obstacle.yaml")};
  options.duration = duration;
  options.seeds = seeds;
  options.out = out;
  return options;
}

// A study of several comparisons: a folder each, the same as that comparison alone, and their
// overview counting every row of every table.
TEST(ClaimsValidation, SeveralSeedsHaveAFolderEachAndAnOverview) {
  const test::TempFile folder("unused", "");
  validation::ClaimsOptions options = seedStudy(2, 0.5, folder.dir() + "/study");
  std::ostringstream progress;
  const validation::ClaimsStudy study = validation::runClaimsStudy(options, progress);
  EXPECT_TRUE(study.root);
  EXPECT_EQ(study.units, 2);
  const nlohmann::json overview = nlohmann::json::parse(study.json);
  EXPECT_EQ(overview, nlohmann::json::parse(test::readFile(options.out + "/claims.json")));
  EXPECT_EQ(overview["study"], "claims");
  EXPECT_EQ(overview["comparisons"], 2);
  EXPECT_EQ(overview["ranks"], 1);
  ASSERT_EQ(overview["comparison_list"].size(), 2u);
  const unsigned seed = overview["comparison_list"][0]["seed"];  // candy-obstacle's human_hand.seed, then + 1
  EXPECT_EQ(overview["comparison_list"][1]["seed"], seed + 1);
  int counted = 0;
  for (const nlohmann::json& comparison : overview["comparison_list"]) {
    const std::string name = comparison["folder"];
    EXPECT_EQ(name, "candy-obstacle-seed-" + std::to_string(comparison["seed"].get<unsigned>()));
    const nlohmann::json own = nlohmann::json::parse(test::readFile(options.out + "/" + name + "/claims.json"));
    EXPECT_EQ(own["seed"], comparison["seed"]);
    for (const nlohmann::json& row : own["rows"])
      counted += row["property"] != "context" && (row["better"].get<std::string>().rfind("rho", 0) == 0 ||
                                                  row["better"].get<std::string>().rfind("reactive", 0) == 0 || row["better"] == "same");
  }
  int tallied = 0;
  for (const nlohmann::json& quantity : overview["quantities"]) tallied += quantity["rho"].get<int>() + quantity["reactive"].get<int>() + quantity["same"].get<int>();
  EXPECT_EQ(tallied, counted);
  EXPECT_NE(test::readFile(options.out + "/claims.md").find("| candy-obstacle-seed-" + std::to_string(seed + 1) + " | candy-obstacle |"),
            std::string::npos);

  // The second seed's comparison alone: the same table.
  const validation::ClaimsResult alone = validation::runClaims(options.scenarios.front(), 1, options, folder.dir() + "/alone", progress);
  EXPECT_EQ(alone.seed, seed + 1);
  const nlohmann::json own = nlohmann::json::parse(test::readFile(options.out + "/candy-obstacle-seed-" + std::to_string(seed + 1) + "/claims.json"));
  ASSERT_EQ(own["rows"].size(), alone.rows.size());
  for (std::size_t i = 0; i < alone.rows.size(); ++i)
    if (alone.rows[i].quantity.find("disturbance") == std::string::npos) {  // its latency's computation time varies
      EXPECT_EQ(own["rows"][i]["rho"].get<std::string>() + own["rows"][i]["reactive"].get<std::string>(), alone.rows[i].rho + alone.rows[i].reactive)
          << alone.rows[i].quantity;
    }
}

TEST(ClaimsValidation, DisturbancesArePairedByTheirDetectionNotTheirOrder) {
  validation::ClaimsResult result;
  result.reactive.summary.mode = "reactive";
  result.rho.summary.mode = "rho";
  result.reactive.summary.reactions = {{"cover_right", 1.425, 1.8, 0.0}, {"retract", 11.975, 12.8, 0.0}, {"cover_left", 26.7, 27.0, 0.0}};
  // rho detects the second reach again after its reaction ended (14.1 s), and reacts 25 ms later.
  result.rho.summary.reactions = {
      {"cover_right", 1.425, 1.7, 25.0}, {"retract", 11.975, 13.1, 25.0}, {"retract", 14.1, 14.3, 25.0}, {"cover_left", 26.7, 26.95, 25.0}};
  std::vector<std::pair<std::string, std::string>> disturbances;  // (reactive, rho) of each disturbance row
  for (const validation::ClaimsRow& row : validation::claimsRows(result))
    if (row.quantity.rfind("disturbance ", 0) == 0 && row.quantity.find(": reaction") != std::string::npos) {
      disturbances.emplace_back(row.reactive, row.rho);
      if (row.reactive != "-" && row.rho != "-") EXPECT_EQ(row.better, "reactive") << row.quantity;  // 0 ms against 25 ms
      else EXPECT_EQ(row.better, "n/a") << row.quantity;
    }
  ASSERT_EQ(disturbances.size(), 4u);
  for (const std::size_t paired : {0u, 1u, 3u}) {
    EXPECT_NE(disturbances[paired].first, "-") << paired;
    EXPECT_EQ(disturbances[paired].first.substr(0, 8), disturbances[paired].second.substr(0, 8)) << paired;  // the same skill
  }
  EXPECT_EQ(disturbances[2].first, "-");
  EXPECT_EQ(disturbances[2].second.substr(0, 7), "retract");
}

// A study of comparisons in shards (a job array) merged, and one cut short resumed: the overview
// of the study run at once; merge names what is missing and refuses another study.
TEST(ClaimsValidation, ShardsMergeAndAResumedStudyKeepsItsComparisons) {
  const test::TempFile folder("unused", "");
  validation::ClaimsOptions options = seedStudy(3, 0.25, folder.dir() + "/whole");
  std::ostringstream progress;
  const nlohmann::json whole = nlohmann::json::parse(validation::runClaimsStudy(options, progress).json);
  const auto comparisons = [](const nlohmann::json& overview) {  // without the measured times
    nlohmann::json list = overview["comparison_list"];
    for (nlohmann::json& c : list) c.erase("rank");
    return list;
  };

  std::vector<std::string> shards;
  for (int k = 0; k < 2; ++k) {
    options.shard_index = k, options.shard_count = 2;
    options.out = folder.dir() + "/shard-" + std::to_string(k);
    const validation::ClaimsStudy shard = validation::runClaimsStudy(options, progress);
    EXPECT_FALSE(shard.complete);
    shards.push_back(options.out);
  }
  const auto folderOf = [&](int i) { return whole["comparison_list"][i]["folder"].get<std::string>(); };
  EXPECT_TRUE(std::filesystem::exists(shards[0] + "/" + folderOf(0) + "/claims.json"));  // comparisons 0 and 2
  EXPECT_FALSE(std::filesystem::exists(shards[0] + "/" + folderOf(1)));
  EXPECT_TRUE(std::filesystem::exists(shards[0] + "/" + folderOf(2) + "/claims.json"));
  std::filesystem::remove_all(shards[0] + "/" + folderOf(2));  // the first shard died in its second comparison
  try {
    validation::mergeClaimsShards(shards, folder.dir() + "/bad");
    ADD_FAILURE() << "a merge with a comparison missing";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find(folderOf(2) + " (shard 0/2: rerun it with --resume " + shards[0] + ")"), std::string::npos)
        << error.what();
  }
  options.shard_index = 0, options.shard_count = 2;
  options.resume = shards[0];
  validation::runClaimsStudy(options, progress);
  options.resume.clear();
  const validation::ClaimsStudy merged = validation::mergeClaimsShards(shards, folder.dir() + "/merged");
  EXPECT_EQ(comparisons(nlohmann::json::parse(merged.json)), comparisons(whole));

  // A study cut short: one comparison gone, another cut while it was written (.partial).
  const std::string first = whole["comparison_list"][0]["folder"], second = whole["comparison_list"][1]["folder"];
  std::filesystem::remove_all(folder.dir() + "/whole/" + first);
  std::filesystem::rename(folder.dir() + "/whole/" + second, folder.dir() + "/whole/" + second + ".partial");
  options.shard_index = 0, options.shard_count = 1;
  options.out.clear();
  options.resume = folder.dir() + "/whole";
  std::ostringstream resumed;
  const validation::ClaimsStudy study = validation::runClaimsStudy(options, resumed);
  EXPECT_NE(resumed.str().find("resuming " + options.resume + " with 1 unit(s) done"), std::string::npos) << resumed.str();
  EXPECT_FALSE(std::filesystem::exists(options.resume + "/" + second + ".partial"));
  EXPECT_EQ(comparisons(nlohmann::json::parse(study.json)), comparisons(whole));

  options.duration = 0.5;  // another study
  EXPECT_THROW(validation::runClaimsStudy(options, progress), InputError);
  EXPECT_THROW(validation::mergeClaimsShards({shards[0], folder.dir() + "/whole"}, folder.dir() + "/mixed"), InputError);
}
