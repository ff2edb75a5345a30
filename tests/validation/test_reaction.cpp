/// `rhomp validate reaction`: the outputs of a short run (structure only: wall-clock figures
/// vary, so no timing thresholds), and its input errors.

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/input_error.hpp"
#include "reaction/reaction_latency.hpp"
#include "test_support.hpp"

using namespace rhomp;

namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream stream(line);
  for (std::string field; std::getline(stream, field, ',');) fields.push_back(field);
  return fields;
}

}  // namespace

TEST(ReactionValidation, WritesOneRowPerTrialAndTheSummary) {
  const test::TempFile folder("unused", "");
  validation::ReactionOptions options;
  options.scenario = test::sourcePath("models/scenarios/candy.yaml");
  options.trials = 2;
  options.margin = 0.2;  // each trial ends 0.2 s after the expected detection
  options.out = folder.dir() + "/out";
  std::ostringstream progress;
  const validation::ReactionSummary summary = validation::runReactionValidation(options, progress);
  ASSERT_EQ(summary.trials.size(), 2u);
  const std::string lines = progress.str();
  EXPECT_EQ(std::count(lines.begin(), lines.end(), '\n'), 2) << "a progress line per trial";

  const double block_time = summary.block_steps * summary.dt;
  for (const validation::ReactionTrial& t : summary.trials) {
    EXPECT_GE(t.offset_s, 0.0);
    EXPECT_LT(t.offset_s, block_time);
    ASSERT_TRUE(t.detected) << "trial " << t.index;
    EXPECT_GE(t.expected_detection_s, 1.0) << "the hand's first approach comes after its first waypoints";
    EXPECT_LE(t.duration_s, t.expected_detection_s + options.margin + summary.dt + 1e-9) << "the run stops after the margin";
    EXPECT_GE(t.phase_steps, 0);
    EXPECT_LT(t.phase_steps, summary.block_steps);
    EXPECT_GE(t.lead_steps, 1) << "the reacting block starts at least one control step after the detection";
    EXPECT_GT(t.latency_ms, 0.0);
    EXPECT_GE(t.compute_ms, 0.0);
  }
  EXPECT_EQ(summary.without_disturbance, 0);
  EXPECT_EQ(summary.with_latency, 2);
  EXPECT_LE(summary.all_median_latency_ms, summary.all_max_latency_ms);
  EXPECT_LE(summary.all_median_compute_ms, summary.all_max_compute_ms);
  // Whether a trial was on time depends on the machine's load: only the consistency is tested.
  int on_time = 0;
  for (const validation::ReactionTrial& t : summary.trials) on_time += t.on_time;
  EXPECT_EQ(summary.on_time, on_time);
  if (on_time > 0) EXPECT_LE(summary.median_latency_ms, summary.max_latency_ms);
  else EXPECT_TRUE(std::isnan(summary.median_latency_ms)) << "no on-time trial: no statistic";

  const std::string csv = test::readFile(options.out + "/trials.csv");
  std::stringstream rows(csv);
  std::string header;
  std::getline(rows, header);
  const std::vector<std::string> columns = split(header);
  for (const char* column : {"trial", "offset_s", "t_risk_s", "phase_steps", "lead_steps", "latency_ms", "compute_ms", "reaction",
                             "realtime_overruns", "on_time"})
    EXPECT_NE(std::find(columns.begin(), columns.end(), column), columns.end()) << column;
  int count = 0;
  for (std::string row; std::getline(rows, row); ++count) EXPECT_EQ(split(row).size(), columns.size()) << row;
  EXPECT_EQ(count, 2) << "one row per trial";

  const nlohmann::json json = nlohmann::json::parse(test::readFile(options.out + "/summary.json"));
  for (const char* key : {"trials", "median_latency_ms", "p90_latency_ms", "max_latency_ms", "median_compute_ms", "max_compute_ms",
                          "without_disturbance"})
    EXPECT_TRUE(json.contains(key)) << key;
  EXPECT_EQ(json["trials"], 2);
  const std::string markdown = test::readFile(options.out + "/summary.md");
  EXPECT_NE(markdown.find("| reaction latency, median [ms] |"), std::string::npos);
  EXPECT_NE(markdown.find("| 50 |"), std::string::npos) << "the paper's 50 ms beside";
  EXPECT_TRUE(std::filesystem::exists(options.out + "/runs/00/run.csv"));
  EXPECT_FALSE(std::filesystem::exists(options.out + "/runs/prepass")) << "the reactive pre-runs are removed";
}

TEST(ReactionValidation, BadInputIsAClearError) {
  validation::ReactionOptions options;
  options.scenario = test::sourcePath("models/scenarios/candy.yaml");
  options.trials = 0;
  EXPECT_THROW(validation::runReactionValidation(options, std::cerr), InputError);
  options.trials = 1;
  options.margin = -1.0;
  EXPECT_THROW(validation::runReactionValidation(options, std::cerr), InputError);
  options.margin = 1.0;
  options.scenario = test::sourcePath("models/scenarios/candy-undisturbed.yaml");  // the hand never moves
  std::ostringstream progress;
  EXPECT_THROW(validation::runReactionValidation(options, progress), InputError);

  auto [code, err] = test::runRhomp("validate reaction /no/such/scenario.yaml --trials 2");
  EXPECT_EQ(code, 2);
  EXPECT_NE(err.find("rhomp: error:"), std::string::npos) << err;
  EXPECT_NE(err.find("/no/such/scenario.yaml"), std::string::npos) << err;
  std::tie(code, err) = test::runRhomp("validate reaction " + test::sourcePath("models/scenarios/candy.yaml") + " --trials 0");
  EXPECT_EQ(code, 2);
  EXPECT_NE(err.find("--trials must be positive"), std::string::npos) << err;
  std::tie(code, err) = test::runRhomp("validate reaction " + test::sourcePath("models/scenarios/candy.yaml") + " --margin 0");
  EXPECT_EQ(code, 2);
  EXPECT_NE(err.find("--margin must be a positive time"), std::string::npos) << err;
}
