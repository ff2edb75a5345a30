// The replay page (view/replay_page.hpp): written by every run, rewritten by `rhomp view`,
// self-contained, with the run's geometry and frames; errors name the missing file. The page in
// a browser: tests/view/test_replay_page.py.

#include <array>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <regex>
#include <string>
#include <sys/wait.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/input_error.hpp"
#include "run/closed_loop_run.hpp"
#include "scenario/scenario.hpp"
#include "test_support.hpp"
#include "view/replay_page.hpp"

namespace rhomp {
namespace {

std::string fileText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

nlohmann::json embedded(const std::string& page) {
  const std::string open = "<script type=\"application/json\" id=\"rhomp-data\">";
  const std::size_t start = page.find(open);
  EXPECT_NE(start, std::string::npos);
  const std::size_t end = page.find("</script>", start);
  return nlohmann::json::parse(page.substr(start + open.size(), end - start - open.size()));
}

int rhompExit(const std::string& arguments, std::string& err) {
  const test::TempFile err_file("stderr.txt", "");
  const int status = std::system((std::string(RHOMP_EXECUTABLE) + " " + arguments + " >/dev/null 2>" + err_file.path()).c_str());
  err = fileText(err_file.path());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(ReplayPage, ARunsPageIsSelfContainedWithItsShapesFramesAndPrior) {
  scenario::Scenario s = scenario::loadScenario(test::sourcePath("models/scenarios/candy.yaml"));
  s.duration = 2.0;
  const test::TempFile dir("keep", "");
  run::runClosedLoop(s, {run::RunMode::Optimized, plant::PlantKind::Kinematic, false}, dir.dir());
  ASSERT_TRUE(view::writeReplayPageOrWarn(dir.dir(), s));  // as rhomp run does after a run
  const std::string page = fileText(dir.dir() + "/view.html");
  ASSERT_FALSE(page.empty()) << "the run wrote no view.html";
  EXPECT_EQ(page.find("<script src"), std::string::npos) << "the page loads a script from outside";
  EXPECT_NE(page.find("WebGLRenderer"), std::string::npos) << "three.js is not inlined";
  EXPECT_NE(page.find("rhompReplay"), std::string::npos) << "the page's code is not inlined";

  const nlohmann::json data = embedded(page);
  int robot_shapes = 0;
  for (const robot::CollisionShape& shape : s.collision->shapes()) robot_shapes += shape.link >= 0;
  EXPECT_EQ(static_cast<int>(data["robot"]["parts"].size()), robot_shapes);
  EXPECT_EQ(data["objects"].size(), s.collision->environment().size());
  const int steps = static_cast<int>(std::lround(s.duration / s.dt));
  const std::size_t frames = data["frames"]["t"].size();
  EXPECT_GE(frames, static_cast<std::size_t>(steps / 2));  // at most ~25 frames/s at dt = 25 ms: every second step
  EXPECT_LE(frames, static_cast<std::size_t>(steps));
  ASSERT_FALSE(data["frames"]["prior"].is_null()) << "the optimized mode has a prior";
  const std::size_t links = data["robot"]["links"].size();
  EXPECT_EQ(data["frames"]["executed"][0].size(), 7 * links);
  EXPECT_EQ(data["frames"]["prior"][0].size(), 7 * links);
  EXPECT_EQ(data["frames"]["objects"][0].size(), 7 * s.collision->environment().size());
  EXPECT_EQ(data["timeline"]["risk"].size(), frames);
  EXPECT_EQ(data["timeline"]["skills"].size(), s.motion->skills().size());
  EXPECT_EQ(data["timeline"]["reaction"].size(), frames);

  // The executed frames are forward kinematics of run.csv's q: the first link of the first row.
  robot::KinematicsData kin = s.robot->createData();
  s.robot->calcKinematics(kin, s.initial_q);
  const int link = s.robot->linkIndex(data["robot"]["links"][0].get<std::string>());
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(data["frames"]["executed"][0][i].get<double>(), kin.link_pose[link].translation()[i], 2e-3);

  // rhomp view rewrites it from the folder alone (its speed is measured, not tested: no
  // wall-clock thresholds in tests).
  std::filesystem::remove(dir.dir() + "/view.html");
  const view::ReplayPageInfo info = view::writeReplayPage(dir.dir());
  EXPECT_TRUE(std::filesystem::exists(dir.dir() + "/view.html"));
  EXPECT_EQ(info.robot_parts, robot_shapes);
  EXPECT_TRUE(info.has_prior);
  std::string err;
  EXPECT_EQ(rhompExit("view " + dir.dir(), err), 0) << err;
}

TEST(ReplayPage, AFolderWithoutRunCsvOrSummaryIsAnInputErrorNamingThePath) {
  const test::TempFile dir("run.csv", "t,q_a\n0,0\n");
  try {
    view::writeReplayPage(dir.dir() + "/missing");
    FAIL() << "no error";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find(dir.dir() + "/missing/run.csv"), std::string::npos) << error.what();
  }
  try {
    view::writeReplayPage(dir.dir());
    FAIL() << "no error";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find(dir.dir() + "/summary.json"), std::string::npos) << error.what();
  }
  std::string err;
  EXPECT_EQ(rhompExit("view " + dir.dir(), err), 2);
  EXPECT_NE(err.find("summary.json"), std::string::npos) << err;
}

}  // namespace
}  // namespace rhomp
