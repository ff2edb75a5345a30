/// validation/distributed: the work units of a study on one process, and each rank's threads.
/// (Several ranks: tests/validation/test_cluster_study.sh under mpirun.)

#include <cmath>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "distributed/work_units.hpp"

using namespace rhomp;

TEST(WorkUnits, OneProcessSolvesEachUnitOnceAndRecordsItsResult) {
  const validation::StudyWorld world;
  std::vector<int> solved;
  std::vector<std::string> recorded;
  const validation::WorkDistribution distribution = validation::runWorkUnits(
      world, {4, 1, 7},
      [&](int unit) {
        solved.push_back(unit);
        return "unit " + std::to_string(unit);
      },
      [&](int unit, int rank, const std::string& text) {
        EXPECT_EQ(rank, 0);
        recorded.push_back(std::to_string(unit) + ": " + text);
      });
  EXPECT_EQ(solved, (std::vector<int>{4, 1, 7}));
  EXPECT_EQ(recorded, (std::vector<std::string>{"4: unit 4", "1: unit 1", "7: unit 7"}));
  ASSERT_EQ(distribution.units, std::vector<int>{3});
  ASSERT_EQ(distribution.busy_seconds.size(), 1u);
  EXPECT_GE(distribution.busy_seconds[0], 0.0);
  EXPECT_TRUE(std::isnan(validation::runWorkUnits(world, {}, [](int) { return std::string(); }, [](int, int, const std::string&) {})
                             .loadBalance()));
}

TEST(WorkUnits, AnErrorOfAUnitReachesTheCaller) {
  std::vector<int> recorded;
  EXPECT_THROW(validation::runWorkUnits(
                   validation::StudyWorld{}, {0, 1, 2},
                   [](int unit) {
                     if (unit == 1) throw std::runtime_error("unit 1 failed");
                     return std::string("ok");
                   },
                   [&](int unit, int, const std::string&) { recorded.push_back(unit); }),
               std::runtime_error);
  EXPECT_EQ(recorded, std::vector<int>{0});
}

TEST(WorkUnits, LoadBalanceIsTheBusiestRankOverTheMean) {
  validation::WorkDistribution distribution{{2, 1, 1}, {3.0, 1.0, 2.0}};
  EXPECT_DOUBLE_EQ(distribution.loadBalance(), 1.5);
}

TEST(WorkUnits, RanksOfOneNodeShareItsCores) {
  const validation::StudyWorld alone;
  EXPECT_EQ(validation::threadsPerRank(0, alone), 0) << "one process keeps 'one per core'";
  EXPECT_EQ(validation::threadsPerRank(3, alone), 3);
  validation::StudyWorld pair{0, 2, 2};
  EXPECT_EQ(validation::threadsPerRank(4, pair), 2);
  EXPECT_EQ(validation::threadsPerRank(1, pair), 1) << "at least one";
  const int automatic = validation::threadsPerRank(0, pair);
  EXPECT_GE(automatic, 1);
  EXPECT_LE(automatic, std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / 2));
  validation::StudyWorld spread{0, 4, 1};  // one rank per node: all of its node
  EXPECT_EQ(validation::threadsPerRank(4, spread), 4);
}
