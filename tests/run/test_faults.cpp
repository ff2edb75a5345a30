/// Injected faults and their documented safe outcomes (common/fault_injection.hpp): an optimizer
/// that throws, returns NaN or runs past its deadline; an MP-layer integrator that fails; a hand
/// tracker fed garbage; a run interrupted by SIGINT. (A plant driven to diverge or saturate:
/// DivergenceMonitor.FiresWhenAPlantIsDrivenPastItsEfforts, Cli.ADivergingPlantStopsTheRunWithExitFive.)

#include <csignal>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <thread>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/fault_injection.hpp"
#include "run/closed_loop_run.hpp"
#include "test_support.hpp"

using namespace rhomp;

namespace {

/// candy.yaml for `duration` seconds.
struct ShortCandy {
  explicit ShortCandy(double duration)
      : file("candy-short.yaml", "include: " + test::sourcePath("models/scenarios/candy.yaml") + "\nparameters:\n  duration: " +
                                     std::to_string(duration) + "\n"),
        scenario(scenario::loadScenario(file.path())) {}
  test::TempFile file;
  scenario::Scenario scenario;
};

/// Resets every fault when the test ends, whatever happens.
struct FaultGuard {
  ~FaultGuard() { fault_injection::faults().reset(); }
};

/// The rows of run.csv, each checked to have the header's number of columns.
int completeRows(const std::string& path) {
  std::ifstream csv(path);
  std::string header, line;
  std::getline(csv, header);
  const auto columns = std::count(header.begin(), header.end(), ',');
  int rows = 0;
  while (std::getline(csv, line)) {
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), columns) << "row " << rows;
    ++rows;
  }
  return rows;
}

/// Lines of a file being written (the last one may be partial).
int lines(const std::string& path) {
  const std::string content = test::readFile(path);
  return static_cast<int>(std::count(content.begin(), content.end(), '\n'));
}

}  // namespace

TEST(Faults, AnOptimizerThatThrowsCostsEachBlockItsOptimizationNotTheRun) {
  const FaultGuard guard;
  const ShortCandy candy(3.0);
  fault_injection::faults().optimizer_throws = true;
  for (const run::RunMode mode : {run::RunMode::Optimized, run::RunMode::Rho}) {
    const test::TempFile out("x", "");
    const run::RunSummary summary = run::runClosedLoop(candy.scenario, {mode, plant::PlantKind::Kinematic}, out.dir());
    EXPECT_EQ(summary.steps, 120);
    EXPECT_EQ(summary.optimized_fraction, 0.0);
    int planned = 0;  // the blocks a worker planned (not the reactions' streamed predictions)
    for (const run::BlockRecord& block : summary.blocks) {
      if (block.source == "reaction" || block.source == "resumed") continue;
      ++planned;
      EXPECT_EQ(block.source, "predicted");
      EXPECT_NE(block.optimizer_error.find("injected optimizer failure"), std::string::npos);
    }
    EXPECT_GE(planned, 2);
    const nlohmann::json json = nlohmann::json::parse(test::readFile(out.dir() + "/summary.json"));
    EXPECT_EQ(json["optimizer"]["optimizer_failures"].get<int>(), planned);
  }
}

TEST(Faults, AnOptimizerThatReturnsNanIsNotExecuted) {
  const FaultGuard guard;
  const ShortCandy candy(3.0);
  fault_injection::faults().optimizer_nan = true;
  const test::TempFile out("x", "");
  const run::RunSummary summary = run::runClosedLoop(candy.scenario, {run::RunMode::Rho, plant::PlantKind::Kinematic}, out.dir());
  EXPECT_EQ(summary.steps, 120);
  EXPECT_EQ(summary.optimized_fraction, 0.0);
  for (const run::BlockRecord& block : summary.blocks) EXPECT_NE(block.source, "optimized");
  EXPECT_EQ(completeRows(out.dir() + "/run.csv"), 120);
}

TEST(Faults, OnTheWallClockALateOptimizerIsNotWaitedFor) {
  // Every worker job sleeps 1.5 s, ignoring its deadline: when a block is due the loop streams
  // the MP prediction instead (block source "late") and every tick is computed on time.
  const FaultGuard guard;
  const ShortCandy candy(2.5);
  fault_injection::faults().optimizer_delay_ms = 1500;
  run::RunOptions options{run::RunMode::Rho, plant::PlantKind::Kinematic};
  options.realtime = true;
  const test::TempFile out("x", "");
  const run::RunSummary summary = run::runClosedLoop(candy.scenario, options, out.dir());
  EXPECT_EQ(summary.steps, 100);
  int late = 0;
  for (const run::BlockRecord& block : summary.blocks) late += block.source == "late";
  EXPECT_GE(late, 1);
  EXPECT_EQ(completeRows(out.dir() + "/run.csv"), 100);
}

TEST(Faults, AFailingIntegratorStopsTheRunAndKeepsWhatItWrote) {
  const FaultGuard guard;
  const ShortCandy candy(3.0);
  for (const run::RunMode mode : {run::RunMode::Reactive, run::RunMode::Rho}) {
    // Reactive: the advance of step 40 (t = 1 s) fails. Rho: the first block's prediction ends at
    // t = 2 s; its successor's (the block of step 40, predicted to t = 3 s) fails, and the failure
    // is rethrown on the control thread when that block is taken at step 40.
    fault_injection::faults().integrator_fails_at = mode == run::RunMode::Reactive ? 0.99 : 2.5;
    const test::TempFile out("x", "");
    const run::RunSummary summary = run::runClosedLoop(candy.scenario, {mode, plant::PlantKind::Kinematic}, out.dir());
    EXPECT_TRUE(summary.integration_failed);
    EXPECT_NE(summary.stopped.find("injected integrator failure"), std::string::npos) << summary.stopped;
    EXPECT_EQ(summary.steps, 40);
    EXPECT_EQ(completeRows(out.dir() + "/run.csv"), summary.steps);
    const nlohmann::json json = nlohmann::json::parse(test::readFile(out.dir() + "/summary.json"));
    EXPECT_EQ(json["steps"].get<int>(), summary.steps);
    EXPECT_EQ(json["stopped"].get<std::string>(), summary.stopped);
  }
}

TEST(Faults, AHandTrackerFedGarbageTreatsTheHandAsUnseen) {
  // inf, NaN, 1e300 and a jump of a kilometre: the risk and the commands stay finite, and the
  // filter keeps the hand where it was last seen well.
  const ShortCandy candy(1.0);
  run::Controller controller(candy.scenario, {run::RunMode::Reactive});
  Eigen::VectorXd q = candy.scenario.initial_q;
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<Eigen::Vector3d> garbage = {Eigen::Vector3d(inf, 0, 1), Eigen::Vector3d(1e300, 1e300, 1e300),
                                                Eigen::Vector3d(1000.0, -1000.0, 1.0), Eigen::Vector3d::Constant(-inf)};
  for (int k = 0; k < 40; ++k) {
    const std::optional<Eigen::Vector3d> sample =
        k < 10 ? std::optional<Eigen::Vector3d>(Eigen::Vector3d(1.4, -0.8, 1.0)) : garbage[k % garbage.size()];
    q = controller.step(k * candy.scenario.dt, q, sample).q;
    ASSERT_TRUE(q.allFinite()) << k;
    ASSERT_TRUE(std::isfinite(controller.risk())) << k;
    ASSERT_TRUE(controller.tracker().position().allFinite()) << k;
  }
  EXPECT_LT((controller.tracker().position() - Eigen::Vector3d(1.4, -0.8, 1.0)).norm(), 0.5);
}

TEST(Faults, AnInterruptedRunFlushesItsRowsAndSummary) {
  const ShortCandy candy(30.0);
  const test::TempFile out("x", "");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const int null = open("/dev/null", O_WRONLY);
    dup2(null, 1);
    dup2(null, 2);
    execl(RHOMP_EXECUTABLE, RHOMP_EXECUTABLE, "run", candy.file.path().c_str(), "--realtime", "--plant", "kinematic", "--out",
          out.dir().c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // SIGINT once the run has written rows (it runs on the wall clock: 30 s).
  for (int i = 0; i < 600 && lines(out.dir() + "/run.csv") < 21; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  kill(child, SIGINT);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  const int rows = completeRows(out.dir() + "/run.csv");
  EXPECT_GE(rows, 20);
  EXPECT_LT(rows, 1200);
  const nlohmann::json json = nlohmann::json::parse(test::readFile(out.dir() + "/summary.json"));
  EXPECT_EQ(json["steps"].get<int>(), rows);
  EXPECT_NE(json["stopped"].get<std::string>().find("interrupted"), std::string::npos);
}
