/// validation/distributed: the work units of a study on one process, and each rank's threads.
/// (Several ranks: tests/validation/test_cluster_study.sh under mpirun.)

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "common/input_error.hpp"
#include "distributed/folder_units.hpp"
#include "distributed/unit_text.hpp"
#include "distributed/work_units.hpp"
#include "test_support.hpp"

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

namespace {

/// A folder study of three units whose unit i writes value.txt with "i:<tag>".
rhomp::validation::FolderStudy threeUnits(const std::string& out, int shard_index = 0, int shard_count = 1) {
  rhomp::validation::FolderStudy study;
  study.kind = "test";
  study.identity = "{\"what\": \"three units\"}";
  study.unit_folders = {"a", "b", "c"};
  study.out = out;
  study.shard_index = shard_index, study.shard_count = shard_count;
  return study;
}

void solveAll(const rhomp::validation::FolderStudy& study, const std::string& tag) {
  std::ostringstream progress;
  const std::vector<int> todo = rhomp::validation::openFolderStudy(study, progress);
  rhomp::validation::runFolderUnits(
      rhomp::validation::studyWorld(), study, todo,
      [&](int unit, const std::string& folder) {
        std::filesystem::create_directories(folder);
        std::ofstream(folder + "/value.txt") << unit << ":" << tag;
      },
      [](int, int) {});
}

std::string valueOf(const std::string& folder) {
  std::ifstream in(folder + "/value.txt");
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

}  // namespace

// Shards of a folder study merge; a shard folder's stale unit of another shard (an earlier run
// into the same folder) is neither kept by a new run nor merged; unit names and packed paths
// that would leave the study's folder are refused.
TEST(FolderUnits, ShardsMergeAndNothingStaleOrOutsideIsTaken) {
  const rhomp::test::TempFile dir("unused", "");
  const std::string root = dir.dir();
  solveAll(threeUnits(root + "/shard0", 0, 2), "new");
  solveAll(threeUnits(root + "/shard1", 1, 2), "new");
  // An earlier whole study left unit b in shard 0's folder: a new shard run removes it.
  std::filesystem::create_directories(root + "/shard0/b");
  std::ofstream(root + "/shard0/b/unit.json") << "{\"unit\": 1, \"rank\": 0}\n";
  solveAll(threeUnits(root + "/shard0", 0, 2), "new");
  EXPECT_FALSE(std::filesystem::exists(root + "/shard0/b"));
  // ... and a stale b put back after the run is not merged: unit 1 is shard 1's.
  std::filesystem::create_directories(root + "/shard0/b");
  std::ofstream(root + "/shard0/b/unit.json") << "{\"unit\": 1, \"rank\": 0}\n";
  std::ofstream(root + "/shard0/b/value.txt") << "1:stale";
  const rhomp::validation::FolderStudy merged =
      rhomp::validation::mergeFolderStudies({root + "/shard0", root + "/shard1"}, root + "/merged", "test");
  EXPECT_EQ(merged.unit_folders, (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(valueOf(root + "/merged/a"), "0:new");
  EXPECT_EQ(valueOf(root + "/merged/b"), "1:new");
  EXPECT_EQ(valueOf(root + "/merged/c"), "2:new");
  // A unit.json naming another unit does not make a folder done.
  std::ofstream(root + "/shard1/b/unit.json") << "{\"unit\": 2, \"rank\": 0}\n";
  EXPECT_THROW(rhomp::validation::mergeFolderStudies({root + "/shard0", root + "/shard1"}, root + "/merged2", "test"),
               rhomp::InputError);

  for (const char* bad : {"", ".", "..", "../x", "a/b", "study.json"}) {
    EXPECT_FALSE(rhomp::validation::isUnitFolderName(bad)) << bad;
    rhomp::validation::FolderStudy study = threeUnits(root + "/bad");
    study.unit_folders[1] = bad;
    std::ostringstream progress;
    EXPECT_THROW(rhomp::validation::openFolderStudy(study, progress), rhomp::InputError) << bad;
  }
  rhomp::validation::UnitTextWriter outside;
  outside(1L)(std::string("../escaped.txt"))(std::string("x"));
  EXPECT_THROW(rhomp::validation::unpackFolder(outside.text(), root + "/unpacked"), rhomp::InputError);
  EXPECT_FALSE(std::filesystem::exists(root + "/escaped.txt"));
  // What packFolder writes, unpackFolder reads back byte for byte (subfolders too).
  std::filesystem::create_directories(root + "/packed/sub");
  std::ofstream(root + "/packed/sub/bytes.bin", std::ios::binary) << std::string("a\0b\n", 4);
  rhomp::validation::unpackFolder(rhomp::validation::packFolder(root + "/packed"), root + "/copy");
  std::ifstream copied(root + "/copy/sub/bytes.bin", std::ios::binary);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(copied), std::istreambuf_iterator<char>()), std::string("a\0b\n", 4));
}
