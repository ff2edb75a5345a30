/// `rhomp validate eks-ipopt`: the outputs of a short run, and its input errors.

#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/input_error.hpp"
#include "eks/extended_kalman_smoother.hpp"
#include "eks_vs_ipopt/eks_vs_ipopt.hpp"
#include "solvers/linear_chain.hpp"
#include "test_support.hpp"

using namespace rhomp;

namespace {

validation::EksIpoptOptions shortCandyStudy(const std::string& out) {
  validation::EksIpoptOptions options;
  options.scenario = test::sourcePath("models/scenarios/candy-undisturbed.yaml");
  options.cases = 3;
  options.horizon_steps = 10;
  options.hard_max_iterations = 0;
  options.out = out;
  return options;
}

}  // namespace

// The EKS reaches the converged Ipopt optimum on short candy horizons; stopped after one sweep
// it does not, and the same check fails. The online stop's progress tolerance is tightened to
// 1e-4 (there the EKS stops 1.1e-3 above the optimum on one case): this checks where the EKS
// converges, not what the online budget trades.
TEST(EksIpoptValidation, EksReachesTheConvergedReference) {
  const test::TempFile folder("tight.yaml", "include: " + test::sourcePath("models/scenarios/candy-undisturbed.yaml") +
                                                "\noptimizer:\n  eks: {progress_tolerance: 1.0e-4}\n");
  validation::EksIpoptOptions options = shortCandyStudy(folder.dir() + "/full");
  options.scenario = folder.path();
  std::ostringstream progress;
  const validation::EksIpoptSummary full = validation::runEksIpoptValidation(options, progress);
  ASSERT_EQ(full.cases.size(), 3u);
  EXPECT_EQ(full.reference_converged, 3) << progress.str();
  for (const validation::EksIpoptCase& c : full.cases) {
    EXPECT_TRUE(c.reference_converged) << c.ipopt_status;
    EXPECT_LE(std::abs(c.gap), 1e-3) << "case " << c.index;
    EXPECT_LE(c.polish_gap, 1e-3) << "case " << c.index;
    EXPECT_LE(c.objective_ipopt, std::min(c.from_prior.objective, c.from_eks.objective));
    EXPECT_LT(c.optimality_ipopt, 1e-4);
  }

  options = shortCandyStudy(folder.dir() + "/one-sweep");
  options.scenario = folder.path();
  options.eks_max_sweeps = 1;
  const validation::EksIpoptSummary stopped = validation::runEksIpoptValidation(options, progress);
  ASSERT_EQ(stopped.reference_converged, 3);
  EXPECT_GT(stopped.max_gap, 1e-3) << "one sweep must leave a gap the check above sees";
  EXPECT_GT(stopped.max_polish_gap, 1e-4);
  EXPECT_GT(stopped.eks_not_local_optimum, 0);
  EXPECT_GT(stopped.median_optimality_eks, full.median_optimality_eks);
}

TEST(EksIpoptValidation, PolishGapCertifiesAnOptimum) {
  const ipopt::IpoptSolver ipopt;
  // Linear-quadratic: the EKS's solution is the optimum, Ipopt finds nothing below it.
  const test::LinearChain chain(8, 3, 2, 5);
  eks::EksSettings tight;
  tight.progress_tolerance = 0.0;  // past the damped first sweep, to the optimum
  eks::ExtendedKalmanSmoother smoother(tight);
  const eks::EksResult exact = smoother.solve(chain, Eigen::MatrixXd::Zero(3, 8));
  const validation::IpoptSolve at_optimum = validation::solveFrom(ipopt, chain, exact.states);
  ASSERT_TRUE(at_optimum.converged) << at_optimum.status;
  EXPECT_LT(std::abs(validation::relativeGap(exact.objective, at_optimum.objective)), 1e-9);
  // Nonlinear, the EKS stopped after one sweep: Ipopt descends further from there.
  const test::Pendulum pendulum;
  eks::EksSettings one_sweep;
  one_sweep.max_sweeps = 1;
  const eks::EksResult stopped = eks::ExtendedKalmanSmoother(one_sweep).solve(pendulum, Eigen::MatrixXd::Zero(3, 6));
  const validation::IpoptSolve polish = validation::solveFrom(ipopt, pendulum, stopped.states);
  ASSERT_TRUE(polish.converged) << polish.status;
  EXPECT_GT(validation::relativeGap(stopped.objective, polish.objective), 1e-4);
  bool absolute = false;
  EXPECT_DOUBLE_EQ(validation::relativeGap(1e-7, 2e-8, &absolute), 8e-8);
  EXPECT_TRUE(absolute) << "a tiny reference gives an absolute, marked gap";
}

TEST(EksIpoptValidation, StatisticsExcludeFailedReferences) {
  validation::EksIpoptSummary summary;
  auto converged = [](int index, double gap) {
    validation::EksIpoptCase c;
    c.index = index;
    c.time_eks_ms = 10.0;
    c.from_prior = {true, true, "solved", 100.0, 30, 1e-9, 1000.0};
    c.reference_converged = true;
    c.reference_start = "prior";
    c.gap = gap;
    return c;
  };
  summary.cases = {converged(0, 1e-4), converged(1, 3e-4)};
  validation::EksIpoptCase failed = converged(2, -0.5);  // the best point of a failed solve lies above J_EKS
  failed.from_prior = {true, false, "maximum iterations exceeded", 120.0, 3000, 1e-2, 9e4};
  failed.reference_converged = false;
  summary.cases.push_back(failed);
  validation::computeStatistics(summary);
  EXPECT_EQ(summary.reference_converged, 2);
  EXPECT_EQ(summary.ipopt_failures, 1);
  EXPECT_DOUBLE_EQ(summary.median_gap, 2e-4);
  EXPECT_DOUBLE_EQ(summary.min_gap, 1e-4);
  EXPECT_DOUBLE_EQ(summary.max_gap, 3e-4);
  EXPECT_DOUBLE_EQ(summary.median_time_ipopt_ms, 1000.0) << "the failed solve's time is not a solve time";
  EXPECT_DOUBLE_EQ(summary.median_speedup, 100.0);
  ASSERT_EQ(summary.failures.size(), 1u);
  EXPECT_EQ(summary.failures[0].index, 2);
  EXPECT_EQ(summary.failures[0].status, "maximum iterations exceeded");
  EXPECT_TRUE(std::isnan(summary.median_polish_gap)) << "no polish ran";
  const nlohmann::json json = nlohmann::json::parse(validation::summaryJson(summary, validation::EksIpoptOptions{}));
  EXPECT_TRUE(json["median_polish_gap"].is_null());
  EXPECT_EQ(json["failures"].size(), 1u);
}

TEST(EksIpoptValidation, WritesCasesAndSummary) {
  const test::TempFile folder("unused", "");
  validation::EksIpoptOptions options = shortCandyStudy(folder.dir() + "/out");
  options.cases = 2;
  options.horizon_steps = 8;
  options.hard_max_iterations = 200;
  std::ostringstream progress;
  const validation::EksIpoptSummary summary = validation::runEksIpoptValidation(options, progress);
  ASSERT_EQ(summary.cases.size(), 2u);
  const std::string lines = progress.str();
  EXPECT_EQ(std::count(lines.begin(), lines.end(), '\n'), 2) << "a progress line per case";

  const nlohmann::json json = nlohmann::json::parse(test::readFile(options.out + "/summary.json"));
  for (const char* key : {"cases", "reference_converged", "ipopt_failures", "median_gap", "p90_gap", "max_gap", "min_gap",
                          "median_polish_gap", "p90_polish_gap", "median_time_eks_ms", "median_time_ipopt_ms", "median_speedup",
                          "eks_infeasible_where_ipopt_feasible", "threads", "failures", "hard_converged"})
    EXPECT_TRUE(json.contains(key)) << key;
  EXPECT_EQ(json["cases"], 2);
  EXPECT_EQ(json["threads"], summary.threads);
  for (const validation::EksIpoptCase& c : summary.cases) {
    EXPECT_LE(c.objective_eks, c.objective_prior);
    EXPECT_GT(c.time_eks_ms, 0.0);
    EXPECT_TRUE(c.hard_solved);
    EXPECT_TRUE(c.hard_success) << c.hard_status;
    EXPECT_GE(c.min_distance_hard, -1e-6) << c.hard_status;
    EXPECT_GE(c.objective_hard_soft, c.objective_ipopt * (1 - 1e-6)) << "the soft optimum is the soft problem's lowest";
  }
  const std::string csv = test::readFile(options.out + "/cases.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3) << "header and two cases";
  EXPECT_EQ(csv.rfind("case,source,start_step,", 0), 0u);
  const std::string md = test::readFile(options.out + "/summary.md");
  EXPECT_NE(md.find("| median gap |"), std::string::npos);
  EXPECT_NE(md.find("## Failures"), std::string::npos);
}

// Cases from the closed-loop runs and from a second scenario, dealt in turn; the same seed gives
// the same cases.
TEST(EksIpoptValidation, SamplesTheClosedLoopRunsAndMoreScenariosReproducibly) {
  // The first 6 s of each scenario: where the cases come from is what is checked.
  const auto shortened = [](const std::string& name) {
    return "include: " + test::sourcePath("models/scenarios/" + name) + "\nparameters: {duration: 6.0}\n";
  };
  const test::TempFile folder("candy-undisturbed.yaml", shortened("candy-undisturbed.yaml"));
  std::ofstream(folder.dir() + "/candy-obstacle.yaml") << shortened("candy-obstacle.yaml");
  validation::EksIpoptOptions options = shortCandyStudy(folder.dir() + "/a");
  options.scenario = folder.path();
  options.more_scenarios = {folder.dir() + "/candy-obstacle.yaml"};
  options.sources = {"kinematic", "reactive", "rho"};
  options.cases = 7;
  options.polish = false;
  std::ostringstream progress;
  const validation::EksIpoptSummary a = validation::runEksIpoptValidation(options, progress);
  ASSERT_EQ(a.cases.size(), 7u);
  const char* sources[] = {"kinematic", "reactive", "rho"};
  for (int i = 0; i < 7; ++i) {
    const validation::EksIpoptCase& c = a.cases[i];
    EXPECT_EQ(c.source, sources[i % 3]) << "case " << i;
    EXPECT_EQ(c.scenario, (i % 6) < 3 ? "candy-undisturbed" : "candy-obstacle") << "case " << i;
    EXPECT_TRUE(std::isfinite(c.objective_eks)) << "case " << i;
  }
  // Stream 0 holds cases 0 and 6: the first and the second of its two starts.
  EXPECT_LT(a.cases[0].start_step, a.cases[6].start_step);
  EXPECT_TRUE(std::filesystem::exists(options.out + "/runs/candy-obstacle-rho/summary.json"));
  const std::string csv = test::readFile(options.out + "/cases.csv");
  EXPECT_NE(csv.find(",\"candy-obstacle\","), std::string::npos) << "the scenario column";

  options.out = folder.dir() + "/b";
  const validation::EksIpoptSummary b = validation::runEksIpoptValidation(options, progress);
  ASSERT_EQ(b.cases.size(), a.cases.size());
  for (std::size_t i = 0; i < a.cases.size(); ++i) {
    EXPECT_EQ(b.cases[i].start_step, a.cases[i].start_step);
    EXPECT_EQ(b.cases[i].risk, a.cases[i].risk);
    EXPECT_EQ(b.cases[i].objective_prior, a.cases[i].objective_prior) << "case " << i;
    EXPECT_EQ(b.cases[i].objective_eks, a.cases[i].objective_eks) << "case " << i;
  }
}

TEST(EksIpoptValidation, OnlyCasesSolvesTheSameProblemsAsTheFullStudy) {
  const test::TempFile folder("unused", "");
  validation::EksIpoptOptions options = shortCandyStudy(folder.dir() + "/all");
  options.polish = false;
  options.ipopt_max_iterations = 2;  // every reference fails: summary.md lists them
  std::ostringstream progress;
  const validation::EksIpoptSummary all = validation::runEksIpoptValidation(options, progress);
  ASSERT_EQ(all.failures.size(), 3u);
  {  // (whether Ipopt returned its last or its best feasible iterate depends on rounding)
    const std::string md = test::readFile(options.out + "/summary.md");
    const std::size_t line = md.find("- case 0, ipopt from prior: maximum iterations exceeded");
    ASSERT_NE(line, std::string::npos) << md;
    EXPECT_NE(md.substr(line, md.find('\n', line) - line).find("after 2 iterations ("), std::string::npos)
        << "a failure line names the non-smooth pair-steps at its iterate:\n" << md;
  }
  options.out = folder.dir() + "/some";
  options.only_cases = {2, 0};
  const validation::EksIpoptSummary some = validation::runEksIpoptValidation(options, progress);
  ASSERT_EQ(some.cases.size(), 2u);
  for (const validation::EksIpoptCase& c : some.cases) {
    const validation::EksIpoptCase& same = all.cases[static_cast<std::size_t>(c.index)];
    for (int k = 0; k < 3; ++k) EXPECT_EQ(c.offset[k], same.offset[k]) << "case " << c.index;
    EXPECT_EQ(c.objective_prior, same.objective_prior) << "case " << c.index;
    EXPECT_EQ(c.objective_eks, same.objective_eks) << "case " << c.index;
  }
  EXPECT_EQ(some.cases[0].index, 0);
  EXPECT_EQ(some.cases[1].index, 2);
  options.only_cases = {3};
  EXPECT_THROW(validation::runEksIpoptValidation(options, progress), InputError);
}

TEST(EksIpoptValidation, BadInputIsAClearError) {
  validation::EksIpoptOptions options;
  options.scenario = test::sourcePath("models/scenarios/candy-undisturbed.yaml");
  options.cases = 0;
  EXPECT_THROW(validation::runEksIpoptValidation(options, std::cerr), InputError);
  options.cases = 1;
  options.threads = -1;
  EXPECT_THROW(validation::runEksIpoptValidation(options, std::cerr), InputError);
  options.threads = 0;
  options.sources = {"kinematic", "replayed"};
  EXPECT_THROW(validation::runEksIpoptValidation(options, std::cerr), InputError);
  options.sources = {"rho", "rho"};
  EXPECT_THROW(validation::runEksIpoptValidation(options, std::cerr), InputError);
  options.sources = {};
  EXPECT_THROW(validation::runEksIpoptValidation(options, std::cerr), InputError);
  options.sources = {"kinematic"};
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
  std::tie(code, err) = test::runRhomp("validate eks-ipopt " + options.scenario + " --sources kinematic,replayed");
  EXPECT_EQ(code, 2);
  EXPECT_NE(err.find("'replayed' is not one of kinematic, reactive, rho"), std::string::npos) << err;
}

namespace {
/// cases.csv's lines with its time columns (time_*) emptied: what repeats between runs.
std::vector<std::string> rowsWithoutTimes(const std::string& path) {
  return test::csvRowsWithout(path, [](const std::string& name) { return name.rfind("time_", 0) == 0; });
}
}  // namespace

TEST(EksIpoptValidation, ShardsMergeIntoTheSingleProcessStudy) {
  // One process against two shards merged: the same rows (all but the times; one thread, so
  // that Ipopt's evaluations repeat bit for bit), the same statistics.
  const test::TempFile folder("unused", "");
  validation::EksIpoptOptions options = shortCandyStudy(folder.dir() + "/whole");
  options.threads = 1;
  std::ostringstream progress;
  const validation::EksIpoptSummary whole = validation::runEksIpoptValidation(options, progress);
  options.shard_count = 2;
  for (int k = 0; k < 2; ++k) {
    options.shard_index = k;
    options.out = folder.dir() + "/shard" + std::to_string(k);
    const validation::EksIpoptSummary shard = validation::runEksIpoptValidation(options, progress);
    for (const validation::EksIpoptCase& c : shard.cases) EXPECT_EQ(c.index % 2, k);
  }
  const validation::EksIpoptSummary merged =
      validation::mergeEksIpoptShards({folder.dir() + "/shard1", folder.dir() + "/shard0"}, folder.dir() + "/merged");
  EXPECT_EQ(rowsWithoutTimes(folder.dir() + "/merged/cases.csv"), rowsWithoutTimes(folder.dir() + "/whole/cases.csv"));
  ASSERT_EQ(merged.cases.size(), 3u);
  EXPECT_EQ(merged.reference_converged, whole.reference_converged);
  EXPECT_EQ(merged.median_gap, whole.median_gap);
  EXPECT_EQ(merged.p90_gap, whole.p90_gap);
  EXPECT_TRUE(std::filesystem::exists(folder.dir() + "/merged/summary.md"));

  // A shard missing, a shard twice, a shard of another study: clear errors.
  try {
    validation::mergeEksIpoptShards({folder.dir() + "/shard0"}, folder.dir() + "/bad");
    ADD_FAILURE() << "a missing case was not reported";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("1 case(s) missing: 1"), std::string::npos) << error.what();
  }
  EXPECT_THROW(validation::mergeEksIpoptShards({folder.dir() + "/shard0", folder.dir() + "/shard0"}, folder.dir() + "/bad"), InputError);
  EXPECT_THROW(validation::mergeEksIpoptShards({folder.dir() + "/whole", folder.dir() + "/shard0"}, folder.dir() + "/bad"), InputError);
  options.seed = 2;
  options.shard_index = 1;
  options.only_cases = {1};
  options.out = folder.dir() + "/other";
  validation::runEksIpoptValidation(options, progress);
  EXPECT_THROW(validation::mergeEksIpoptShards({folder.dir() + "/shard0", folder.dir() + "/other"}, folder.dir() + "/bad"), InputError);
}

TEST(EksIpoptValidation, AResumedStudyKeepsItsRowsAndSolvesTheRest) {
  // A study that died while writing its third row: --resume keeps the two rows and solves the
  // third; the result is the uninterrupted study's.
  const test::TempFile folder("unused", "");
  validation::EksIpoptOptions options = shortCandyStudy(folder.dir() + "/whole");
  options.threads = 1;
  options.polish = false;
  std::ostringstream progress;
  validation::runEksIpoptValidation(options, progress);
  const std::string dead = folder.dir() + "/dead";
  std::filesystem::create_directories(dead);
  std::filesystem::copy_file(options.out + "/study.json", dead + "/study.json");
  {
    std::ifstream in(options.out + "/cases.csv");
    std::string header, first, second, third;
    std::getline(in, header), std::getline(in, first), std::getline(in, second), std::getline(in, third);
    std::ofstream(dead + "/cases.csv") << header << '\n' << first << '\n' << second << '\n' << third.substr(0, 30);
  }
  validation::EksIpoptOptions resumed = options;
  resumed.out.clear();
  resumed.resume = dead;
  std::ostringstream resume_progress;
  const validation::EksIpoptSummary summary = validation::runEksIpoptValidation(resumed, resume_progress);
  const std::string lines = resume_progress.str();
  EXPECT_NE(lines.find("resuming " + dead + " with 2 case(s)"), std::string::npos) << lines;
  EXPECT_EQ(std::count(lines.begin(), lines.end(), '\n'), 2) << "one resume line, one case line:\n" << lines;
  ASSERT_EQ(summary.cases.size(), 3u);
  EXPECT_EQ(rowsWithoutTimes(dead + "/cases.csv"), rowsWithoutTimes(options.out + "/cases.csv"));
  EXPECT_TRUE(std::filesystem::exists(dead + "/summary.json"));
  // Other options than the folder's study: refused.
  resumed.seed = 5;
  EXPECT_THROW(validation::runEksIpoptValidation(resumed, resume_progress), InputError);
}

TEST(EksIpoptValidation, ACasesCsvOfEarlierVersionsIsReadWithRankZero) {
  // The 47 columns before MPI (no Ipopt J from the prior, no rank), then the same row with both;
  // a header of neither length is refused.
  const std::string old_header =
      "case,source,start_step,start_time_s,offset_x_m,offset_y_m,offset_z_m,objective_prior,objective_eks,objective_ipopt,"
      "reference_converged,reference_start,gap,gap_absolute,polish_gap,optimality_eks,optimality_ipopt,"
      "min_distance_prior_m,min_distance_eks_m,min_distance_ipopt_m,limit_violation_eks_rad,limit_violation_ipopt_rad,"
      "eks_sweeps,eks_converged,ipopt_iterations,ipopt_success,ipopt_status,time_eks_ms,time_ipopt_ms,ipopt_kkt_error,"
      "objective_polish,polish_iterations,polish_success,polish_status,time_polish_ms,"
      "objective_hard,objective_hard_soft,min_distance_hard_m,limit_violation_hard_rad,hard_iterations,hard_success,"
      "hard_status,time_hard_ms,scenario,risk,nonsmooth_pair_steps_eks,nonsmooth_pair_steps_ipopt";
  const std::string old_row =
      "3,kinematic,12,0.3,0.01,0,-0.02,100,90,89,1,prior,0.011,0,0.01,0.001,0.0001,0.05,0.04,0.04,0,0,5,1,30,1,\"solved\","
      "3.5,400,1e-9,89,20,1,\"solved\",300,,,,,,,,,\"candy\",0.25,2,1";
  const test::TempFile old_file("cases.csv", old_header + "\n" + old_row + "\n");
  const std::vector<validation::EksIpoptCase> old_cases = validation::readCasesCsv(old_file.path());
  ASSERT_EQ(old_cases.size(), 1u);
  EXPECT_EQ(old_cases[0].index, 3);
  EXPECT_EQ(old_cases[0].rank, 0);
  EXPECT_EQ(old_cases[0].objective_eks, 90.0);
  EXPECT_EQ(old_cases[0].scenario, "candy");
  EXPECT_EQ(old_cases[0].nonsmooth_pair_steps_ipopt, 1);
  EXPECT_TRUE(std::isnan(old_cases[0].from_prior.objective));
  const test::TempFile new_file("cases.csv", old_header + ",objective_ipopt_from_prior,rank\n" + old_row + ",89.5,1\n");
  const std::vector<validation::EksIpoptCase> new_cases = validation::readCasesCsv(new_file.path());
  ASSERT_EQ(new_cases.size(), 1u);
  EXPECT_EQ(new_cases[0].rank, 1);
  EXPECT_EQ(new_cases[0].from_prior.objective, 89.5);
  EXPECT_EQ(new_cases[0].nonsmooth_pair_steps_ipopt, 1);
  const test::TempFile cut_header("cases.csv", old_header.substr(0, old_header.rfind(',')) + "\n");
  EXPECT_THROW(validation::readCasesCsv(cut_header.path()), InputError);
}
