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
  options.scenario = test::sourcePath("models/scenarios/candy-obstacle.yaml");
  options.duration = 3.0;  // the first disturbance comes at about 1.4 s
  options.out = folder.dir() + "/out";
  std::ostringstream progress;
  const validation::ClaimsResult result = validation::runClaims(options, progress);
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
  options.scenario = test::sourcePath("models/scenarios/candy-obstacle.yaml");
  options.duration = -1.0;
  EXPECT_THROW(validation::runClaims(options, std::cerr), InputError);

  auto [code, err] = test::runRhomp("validate claims /no/such/scenario.yaml");
  EXPECT_EQ(code, 2);
  EXPECT_NE(err.find("rhomp: error:"), std::string::npos) << err;
  EXPECT_NE(err.find("/no/such/scenario.yaml"), std::string::npos) << err;
  std::tie(code, err) = test::runRhomp("validate claims " + options.scenario + " --duration -2");
  EXPECT_EQ(code, 2);
  EXPECT_NE(err.find("--duration must be a non-negative time"), std::string::npos) << err;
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
