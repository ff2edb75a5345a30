/// `rhomp validate eks-ipopt`: the outputs of a short run, and its input errors.

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/input_error.hpp"
#include "eks_vs_ipopt/eks_vs_ipopt.hpp"
#include "test_support.hpp"

using namespace rhomp;

TEST(EksIpoptValidation, WritesCasesAndSummary) {
  const test::TempFile folder("unused", "");
  validation::EksIpoptOptions options;
  options.scenario = test::sourcePath("models/scenarios/candy-undisturbed.yaml");
  options.cases = 2;
  options.horizon_steps = 8;
  options.ipopt_max_iterations = 60;
  options.hard_max_iterations = 30;
  options.out = folder.dir() + "/out";
  std::ostringstream progress;
  const validation::EksIpoptSummary summary = validation::runEksIpoptValidation(options, progress);
  ASSERT_EQ(summary.cases.size(), 2u);
  const std::string lines = progress.str();
  EXPECT_EQ(std::count(lines.begin(), lines.end(), '\n'), 2) << "a progress line per case";

  const nlohmann::json json = nlohmann::json::parse(test::readFile(options.out + "/summary.json"));
  for (const char* key : {"cases", "median_gap", "p90_gap", "max_gap", "median_time_eks_ms", "median_time_ipopt_ms", "median_speedup",
                          "eks_infeasible_where_ipopt_feasible"})
    EXPECT_TRUE(json.contains(key)) << key;
  EXPECT_EQ(json["cases"], 2);
  EXPECT_LE(json["median_gap"].get<double>(), json["p90_gap"].get<double>());
  EXPECT_LE(json["p90_gap"].get<double>(), json["max_gap"].get<double>());
  for (const validation::EksIpoptCase& c : summary.cases) {
    EXPECT_DOUBLE_EQ(c.gap, (c.objective_eks - c.objective_ipopt) / std::abs(c.objective_ipopt));
    EXPECT_LE(c.objective_eks, c.objective_prior);
    EXPECT_GT(c.time_eks_ms, 0.0);
    EXPECT_TRUE(c.hard_solved);
    EXPECT_GE(c.min_distance_hard, -1e-6) << c.hard_status;
  }
  const std::string csv = test::readFile(options.out + "/cases.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3) << "header and two cases";
  EXPECT_EQ(csv.rfind("case,start_step,", 0), 0u);
  EXPECT_NE(test::readFile(options.out + "/summary.md").find("| median gap |"), std::string::npos);
}

TEST(EksIpoptValidation, BadInputIsAClearError) {
  validation::EksIpoptOptions options;
  options.scenario = test::sourcePath("models/scenarios/candy-undisturbed.yaml");
  options.cases = 0;
  EXPECT_THROW(validation::runEksIpoptValidation(options, std::cerr), InputError);
  options.cases = 1;
  options.object = "no_such_object";
  std::ostringstream progress;
  EXPECT_THROW(validation::runEksIpoptValidation(options, progress), InputError);

  auto [code, err] = test::runRhomp("validate eks-ipopt /no/such/scenario.yaml --cases 2");
  EXPECT_EQ(code, 2);
  EXPECT_NE(err.find("rhomp: error:"), std::string::npos) << err;
  EXPECT_NE(err.find("/no/such/scenario.yaml"), std::string::npos) << err;
  std::tie(code, err) = test::runRhomp("validate eks-ipopt " + options.scenario + " --cases 0");
  EXPECT_EQ(code, 2);
  EXPECT_NE(err.find("--cases must be positive"), std::string::npos) << err;
}
