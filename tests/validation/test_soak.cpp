#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "address_sanitizer.hpp"
#include "common/input_error.hpp"
#include "soak/soak.hpp"

using namespace rhomp;

#if defined(RHOMP_TEST_ASAN)
// AddressSanitizer keeps freed blocks in a quarantine of 256 MB, whose filling grows the RSS for
// minutes by design; a small one still catches uses of recent frees. Its filling (with its
// shadow, 1/8 more) may still show in the RSS after the first minute: the bound allows for it
// there (LeakSanitizer checks for leaks at exit in that build).
extern "C" const char* __asan_default_options() { return "quarantine_size_mb=4"; }
constexpr double kRssGrowthBoundMb = 1.0 + 4.0 * 9.0 / 8.0;
#else
constexpr double kRssGrowthBoundMb = 1.0;
#endif

validation::SoakOptions soakOptions(const std::string& scenario, double duration, unsigned seed, const std::string& out, int seeds = 1) {
  validation::SoakOptions options;
  options.scenario = RHOMP_SOURCE_DIR "/models/scenarios/" + scenario;
  options.duration = duration;
  options.seed = seed;
  options.out = out;
  options.seeds = seeds;
  return options;
}

TEST(SoakValidation, TwoMinutesOfTheCandyTaskWithARandomHumanStayFiniteAnswerEveryReachAndDoNotGrow) {
  // The CI version of the hour-long soak: 120 s, every figure of summary.json.
  const std::string out = (std::filesystem::temp_directory_path() / "rhomp-test-soak").string();
  std::filesystem::remove_all(out);
  std::ostringstream progress;
  const validation::SoakResult result =
      validation::runSoak(soakOptions("candy.yaml", 120.0, 1, out), progress);
  EXPECT_EQ(result.steps, 4800);
  EXPECT_EQ(result.episodes, 4);  // 36 s each: the task restarted three times
  EXPECT_EQ(result.nan_values, 0);
  EXPECT_GT(result.reaches_in_risk_zone, 0);
  EXPECT_EQ(result.reactions_answered, result.reaches_in_risk_zone);
  EXPECT_GT(result.block_time.blocks, 0);
  EXPECT_EQ(result.plant_divergences, 0);
  EXPECT_LE(result.rss_growth_mb, kRssGrowthBoundMb);  // memory after the first minute (not a time)
  ASSERT_EQ(result.minutes.size(), 2u);
  EXPECT_EQ(result.minutes[0].steps + result.minutes[1].steps, 4800);

  const nlohmann::json summary = nlohmann::json::parse(std::ifstream(out + "/summary.json"));
  for (const char* key : {"duration_s", "steps", "nan_values", "reaches_in_risk_zone", "reactions_answered", "penetration_steps",
                          "rss_growth_mb", "block_time_ms"})
    EXPECT_TRUE(summary.contains(key)) << key;
  EXPECT_EQ(summary["block_time_ms"]["p99"].get<double>(), result.block_time.p99);
  std::ifstream minutes(out + "/minutes.csv");
  std::string header, line;
  std::getline(minutes, header);
  int rows = 0;
  while (std::getline(minutes, line)) ++rows;
  EXPECT_EQ(rows, 2);
  EXPECT_TRUE(std::filesystem::exists(out + "/reaches.csv"));
  EXPECT_TRUE(std::filesystem::exists(out + "/summary.md"));
}

TEST(SoakValidation, RefusesAScenarioWithoutAHumanAndADurationBelowAStep) {
  std::ostringstream progress;
  try {  // the behaviour without a human
    validation::runSoak(soakOptions("reach-iiwa.yaml", 60.0, 1, "/tmp/x"), progress);
    FAIL();
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("reach-iiwa.yaml: validate soak needs a human_hand"), std::string::npos) << error.what();
  }
  try {
    validation::runSoak(soakOptions("candy.yaml", 0.001, 1, "/tmp/x"), progress);
    FAIL();
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("shorter than the scenario's step"), std::string::npos) << error.what();
  }
}

// Several seeds: a folder each, the same soak as that seed alone, and the overview's totals.
TEST(SoakValidation, SeveralSeedsHaveAFolderEachTheSameAsAloneAndTheirTotals) {
  const std::string out = (std::filesystem::temp_directory_path() / "rhomp-test-soak-seeds").string();
  std::filesystem::remove_all(out);
  std::ostringstream progress;
  validation::SoakOptions options = soakOptions("candy.yaml", 4.0, 5, out, 2);
  const validation::SoakStudy study = validation::runSoakStudy(options, progress);
  EXPECT_EQ(study.units, 2);
  const nlohmann::json overview = nlohmann::json::parse(study.json);
  EXPECT_EQ(overview, nlohmann::json::parse(std::ifstream(out + "/summary.json")));
  EXPECT_EQ(overview["seeds"], nlohmann::json::array({5, 6}));
  EXPECT_EQ(overview["ranks"], 1);
  long steps = 0, reaches = 0;
  for (const char* seed : {"5", "6"}) {
    const nlohmann::json own = nlohmann::json::parse(std::ifstream(out + "/seed-" + seed + "/summary.json"));
    steps += own["steps"].get<long>();
    reaches += own["reaches"].get<long>();
  }
  EXPECT_EQ(steps, 2 * 160);
  EXPECT_EQ(overview["totals"]["steps"], steps);
  EXPECT_EQ(overview["totals"]["reaches"], reaches);
  EXPECT_TRUE(std::filesystem::exists(out + "/summary.md"));

  options.seed = 6;
  options.seeds = 1;
  options.out = out + "/alone";
  const validation::SoakResult alone = validation::runSoak(options, progress);
  const auto text = [](const std::string& path) {
    std::ifstream in(path);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  EXPECT_EQ(text(out + "/seed-6/reaches.csv"), text(out + "/alone/reaches.csv"));
  EXPECT_EQ(overview["soak_list"][1]["reaches_in_risk_zone"], alone.reaches_in_risk_zone);
  EXPECT_EQ(overview["soak_list"][1]["min_distance_m"].get<double>(), alone.min_distance_m);
  EXPECT_THROW(validation::runSoakStudy(soakOptions("candy.yaml", 4.0, 5, out, 0), progress), InputError);
}
