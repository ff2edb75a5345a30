/// The `rhomp` command as a user runs it: outputs, exit codes, one-line errors, never a crash.

#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/progress.hpp"
#include "test_support.hpp"

namespace {

struct CommandResult {
  int exit_code = -1;
  std::string out;  ///< stdout
  std::string err;  ///< stderr
};

CommandResult runRhomp(const std::string& arguments) {
  const rhomp::test::TempFile err_file("stderr.txt", "");
  const std::string command = std::string(RHOMP_EXECUTABLE) + " " + arguments + " 2>" + err_file.path();
  CommandResult run;
  FILE* pipe = popen(command.c_str(), "r");
  std::array<char, 4096> buffer{};
  for (std::size_t n; (n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0;) run.out.append(buffer.data(), n);
  const int status = pclose(pipe);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  std::ifstream stream(err_file.path());
  run.err.assign(std::istreambuf_iterator<char>(stream), {});
  return run;
}

std::string zeros(int n) {
  std::string q;
  for (int i = 0; i < n; ++i) q += (i ? ",0" : "0");
  return q;
}

void expectOneLineError(const CommandResult& run, const std::string& expected) {
  EXPECT_EQ(run.exit_code, 2) << run.err;
  EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
  EXPECT_NE(run.err.find(expected), std::string::npos) << run.err;
}

}  // namespace

TEST(Cli, RunPrintsAShortSummaryOrTheJson) {
  const rhomp::test::TempFile scenario(
      "short.yaml", "include: " + rhomp::test::sourcePath("models/scenarios/candy.yaml") + "\nparameters:\n  duration: 1.0\n");
  const std::string out = scenario.dir() + "/out";
  const CommandResult text = runRhomp("run " + scenario.path() + " --plant kinematic --out " + out);
  EXPECT_EQ(text.exit_code, 0) << text.err;
  for (const char* line : {"candy: reactive mode, kinematic plant, 1.0 s simulated in ", "\n  task       FAILED: grasped never",
                           "\n  collision  min distance ", "\n  limits     min joint-limit margin ", "\n  control    step median "})
    EXPECT_NE(text.out.find(line), std::string::npos) << line << " in\n" << text.out;
  EXPECT_LE(std::count(text.out.begin(), text.out.end(), '\n'), 10);
  EXPECT_NE(text.err.find("rhomp: results are in " + out + "/"), std::string::npos) << text.err;
  for (const char* file : {"/run.csv", "/summary.json", "/view.html"})
    EXPECT_TRUE(std::filesystem::exists(out + file)) << "rhomp run wrote no " << file;
  const CommandResult json = runRhomp("run " + scenario.path() + " --plant kinematic --json --out " + out);
  EXPECT_EQ(json.exit_code, 0) << json.err;
  EXPECT_EQ(nlohmann::json::parse(json.out)["steps"], 40);
}

TEST(Cli, ProgressIsOneLineOnATerminalAndATenthPerLineElsewhere) {
  std::ostringstream log;
  rhomp::Progress plain(log, "job", 100.0, false);
  for (int done = 0; done <= 100; ++done) plain.update(done, "at " + std::to_string(done));
  const std::string text = log.str();
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 10) << text;  // at 10, 20, ..., 100
  EXPECT_NE(text.find("job: at 10, ETA "), std::string::npos) << text;
  EXPECT_NE(text.find("job: at 100\n"), std::string::npos) << text;  // done: no ETA
  EXPECT_EQ(text.find('\r'), std::string::npos);

  std::ostringstream terminal;
  rhomp::Progress line(terminal, "job", 10.0, true);
  line.update(0.0, "start");
  line.update(10.0, "done");  // the last update always shows
  line.finish();
  const std::string shown = terminal.str();
  EXPECT_EQ(shown.find('\n'), std::string::npos) << shown;
  EXPECT_NE(shown.find("\rjob: done\x1b[K"), std::string::npos) << shown;
  EXPECT_EQ(shown.substr(shown.size() - 4), "\r\x1b[K");
}

TEST(Cli, VersionIsTheProjects) {
  const CommandResult run = runRhomp("--version");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(run.out, std::string("rhomp ") + RHOMP_VERSION + "\n");
}

TEST(Cli, InspectJsonHasTheDocumentedKeys) {
  const CommandResult run = runRhomp("inspect " + rhomp::test::humanoidUrdf() + " --json --scene " + rhomp::test::candyScene());
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto json = nlohmann::json::parse(run.out);
  EXPECT_EQ(json["dof"], 22);
  ASSERT_EQ(json["joints"].size(), 22u);
  for (const char* key : {"name", "type", "lower", "upper", "velocity", "effort"}) EXPECT_TRUE(json["joints"][0].contains(key)) << key;
  for (const char* key : {"name", "mass", "collision_shapes"}) EXPECT_TRUE(json["links"][0].contains(key)) << key;
  EXPECT_EQ(json["joints"][0]["name"], "torso_yaw");
  EXPECT_NEAR(json["total_mass"].get<double>(), 50.2, 1e-9);
  EXPECT_GT(json["collision_pairs"].get<int>(), json["self_collision_pairs"].get<int>());
}

TEST(Cli, InspectWritesHullsAndPrunesPairs) {
  // The UR10's collision meshes as OBJ hulls; the pairs that never come within 5 cm counted.
  const rhomp::test::TempFile dir("keep", "");
  const std::string ur10 = rhomp::test::sourcePath("models/robots/third_party/ur10_robot.urdf");
  const CommandResult run = runRhomp("inspect " + ur10 + " --json --prune 0.05 --write-hulls " + dir.dir() + "/hulls");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto json = nlohmann::json::parse(run.out);
  EXPECT_TRUE(json.contains("pruned_self_pairs"));
  int written = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.dir() + "/hulls")) {
    const std::string text = rhomp::test::readFile(entry.path().string());
    EXPECT_EQ(entry.path().extension(), ".obj");
    EXPECT_EQ(text.rfind("# convex hull of ", 0), 0u) << entry.path();
    EXPECT_NE(text.find("\nv "), std::string::npos);
    EXPECT_NE(text.find("\nf "), std::string::npos);
    ++written;
  }
  EXPECT_EQ(written, 7);  // base, shoulder, upper arm, forearm and three wrists
  EXPECT_NE(run.err.find("rhomp: wrote "), std::string::npos);
  // A URDF pointing at a written hull loads it (as romeo_small_hulls.urdf does).
  const rhomp::test::TempFile urdf("hull.urdf", "<robot name=\"h\"><link name=\"a\"><collision><geometry><mesh filename=\"" +
                                                    dir.dir() + "/hulls/Forearm.obj\"/></geometry></collision></link></robot>");
  const CommandResult loaded = runRhomp("inspect " + urdf.path() + " --json");
  ASSERT_EQ(loaded.exit_code, 0) << loaded.err;
  EXPECT_EQ(nlohmann::json::parse(loaded.out)["links"][0]["collision_shapes"], 1);
}

TEST(Cli, FkMatchesTheModel) {
  const CommandResult run = runRhomp("fk " + rhomp::test::humanoidUrdf() + " --q " + zeros(22) + " --link r_hand_link --point 0,0,-0.1");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto json = nlohmann::json::parse(run.out);
  // Arm hanging down: shoulder at (0, -0.22, 1.12), 0.30 + 0.27 to the wrist, 0.1 below it.
  EXPECT_NEAR(json["position"][0].get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(json["position"][1].get<double>(), -0.22, 1e-12);
  EXPECT_NEAR(json["position"][2].get<double>(), 1.12 - 0.30 - 0.27 - 0.1, 1e-12);
  EXPECT_NEAR(json["quaternion"][0].get<double>(), 1.0, 1e-12);
  ASSERT_EQ(json["jacobian_linear"].size(), 3u);
  EXPECT_EQ(json["jacobian_linear"][0].size(), 22u);
  EXPECT_EQ(json["jacobian_angular"][2].size(), 22u);
  // torso_yaw turns the hand about the world z axis through the origin: v = z x p = (0.22, 0, 0)
  EXPECT_NEAR(json["jacobian_linear"][0][0].get<double>(), 0.22, 1e-12);
  EXPECT_NEAR(json["jacobian_angular"][2][0].get<double>(), 1.0, 1e-12);
}

TEST(Cli, BadInputGivesOneLineAndExitCode2) {
  const std::string humanoid = rhomp::test::humanoidUrdf();
  expectOneLineError(runRhomp("inspect /nonexistent.urdf"), "/nonexistent.urdf: URDF file not found");
  expectOneLineError(runRhomp("fk " + humanoid + " --q 1,2,3 --link r_hand_link"), "--q: expected 22 values");
  expectOneLineError(runRhomp("fk " + humanoid + " --q " + zeros(21) + ",nan --link r_hand_link"), "'nan' is not a finite number");
  expectOneLineError(runRhomp("fk " + humanoid + " --q " + zeros(22) + " --link claw"), "unknown link 'claw'");
  expectOneLineError(runRhomp("fk " + humanoid + " --q " + zeros(22) + " --link r_hand_link --point 1,2"), "--point: expected x,y,z");
  expectOneLineError(runRhomp("inspect " + humanoid + " --scene /nonexistent.yaml"), "scene file not found");
  expectOneLineError(runRhomp("fk " + humanoid + " --link r_hand_link"), "--q is required");
  expectOneLineError(runRhomp("teleport"), "rhomp: error:");
  const std::string candy = std::string(RHOMP_SOURCE_DIR) + "/models/scenarios/candy.yaml";
  expectOneLineError(runRhomp("run " + candy + " --mode mpc"), "--mode: 'mpc' is not available");
  expectOneLineError(runRhomp("run " + candy + " --plant rigid"), "--plant: unknown plant 'rigid'");
  const rhomp::test::TempFile malformed("bad.urdf", "<robot name='x'><link name='a'></robot>");
  expectOneLineError(runRhomp("inspect " + malformed.path()), "malformed XML");
  const rhomp::test::TempFile floating(
      "floating.urdf",
      "<robot name='x'><link name='a'/><link name='b'/><joint name='free' type='floating'><parent link='a'/>"
      "<child link='b'/></joint></robot>");
  expectOneLineError(runRhomp("inspect " + floating.path()), "joint 'free': type 'floating' is not supported");
}

TEST(Cli, MissingMeshesWarnOnceNameTheBareLinkAndCarryOn) {
  const rhomp::test::TempFile urdf(
      "meshes.urdf",
      "<robot name='m'><link name='a'><visual><geometry><mesh filename='package://absent/a.dae'/></geometry></visual>"
      "<collision><geometry><mesh filename='package://absent/a.stl'/></geometry></collision></link><link name='b'>"
      "<visual><geometry><mesh filename='package://absent/b.dae'/></geometry></visual></link><joint name='j' "
      "type='revolute'><parent link='a'/><child link='b'/><axis xyz='0 0 1'/><limit lower='-1' upper='1' effort='1' "
      "velocity='1'/></joint></robot>");
  const CommandResult run = runRhomp("fk " + urdf.path() + " --q 0.5 --link b");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 2) << run.err;  // the meshes, link 'a'
  EXPECT_NE(run.err.find("rhomp: warning: "), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("link 'a' has no collision geometry left"), std::string::npos) << run.err;
}

// A run whose dynamic plant cannot follow (a 1 N m motor under a 4.9 N m arm: it falls past its
// limit of 1 rad; the MP layer, going on from the measured q, never commands so far) stops with exit 5,
// one error line, and keeps what it has: run.csv up to the divergence, summary.json saying so.
TEST(Cli, ADivergingPlantStopsTheRunWithExitFive) {
  const rhomp::test::TempFile urdf(
      "weak.urdf",
      "<robot name='weak'><link name='base'><collision><geometry><box size='0.1 0.1 0.1'/></geometry></collision></link>"
      "<link name='arm'><inertial><origin xyz='0.5 0 0'/><mass value='1'/><inertia ixx='1e-3' iyy='1e-3' izz='1e-3' "
      "ixy='0' ixz='0' iyz='0'/></inertial><collision><origin xyz='0.5 0 0'/><geometry><sphere radius='0.05'/></geometry>"
      "</collision></link><joint name='swing' type='revolute'><parent link='base'/><child link='arm'/><axis xyz='0 1 0'/>"
      "<limit lower='-1' upper='1' effort='1' velocity='5'/></joint></robot>");
  std::ofstream(std::filesystem::path(urdf.dir()) / "weak.yaml")
      << "robot: {urdf: weak.urdf}\nparameters: {duration: 2.0}\n"
         "mps:\n  - {name: level, task: {type: joints, joints: [swing]}, goal: [0.0], gain: 2.0}\n"
         "skills:\n  - {name: main, children: [{node: level, excitation: 2.5}]}\n";
  const std::string out = urdf.dir() + "/out";
  const CommandResult run = runRhomp("run " + urdf.dir() + "/weak.yaml --plant dynamic --out " + out);
  EXPECT_EQ(run.exit_code, 5) << run.err;
  EXPECT_NE(run.err.find("rhomp: error: the plant diverged at t = "), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("joint 'swing'"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("rhomp: warning: joint 'swing' saturated"), std::string::npos) << run.err;
  const std::string summary = rhomp::test::readFile(out + "/summary.json");
  EXPECT_NE(summary.find("\"plant_diverged\": true"), std::string::npos) << summary;
  const std::string csv = rhomp::test::readFile(out + "/run.csv");
  const auto rows = std::count(csv.begin(), csv.end(), '\n') - 1;
  EXPECT_GT(rows, 0);
  EXPECT_LT(rows, 80);  // 2 s of 25 ms steps had the run gone on
  EXPECT_NE(summary.find("\"steps\": " + std::to_string(rows)), std::string::npos) << summary;
  // The same run on the kinematic plant follows its commands: exit 0.
  EXPECT_EQ(runRhomp("run " + urdf.dir() + "/weak.yaml --plant kinematic --out " + out).exit_code, 0);
}
