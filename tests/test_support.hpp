#pragma once
/// @file
/// Helpers shared by the tests: paths, random configurations, finite differences, temp files,
/// reading files, running the rhomp command.

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <sys/wait.h>

#include <Eigen/Core>

#include "robot/robot_model.hpp"

namespace rhomp::test {

inline std::string sourcePath(const std::string& relative) { return std::string(RHOMP_SOURCE_DIR) + "/" + relative; }
inline std::string humanoidUrdf() { return sourcePath("models/robots/humanoid/humanoid.urdf"); }
inline std::string candyScene() { return sourcePath("models/scenes/candy_table.yaml"); }

/// Uniform in the joint limits shrunk by `inset` of each range (continuous joints: [-pi, pi]).
inline Eigen::VectorXd randomConfiguration(const robot::RobotModel& robot, std::mt19937& rng, double inset = 0.02) {
  Eigen::VectorXd q(robot.dof());
  for (int i = 0; i < robot.dof(); ++i) {
    double lo = robot.lowerLimits()[i], hi = robot.upperLimits()[i];
    if (!std::isfinite(lo) || !std::isfinite(hi)) lo = -M_PI, hi = M_PI;
    const double margin = inset * (hi - lo);
    q[i] = std::uniform_real_distribution<double>(lo + margin, hi - margin)(rng);
  }
  return q;
}

/// Central finite-difference step of about eps^(1/3) (Crocoddyl's choice for first derivatives).
constexpr double kFiniteDifferenceStep = 1e-5;

/// A file in a fresh temporary folder, removed with the object.
class TempFile {
 public:
  TempFile(const std::string& name, const std::string& content) {
    dir_ = std::filesystem::temp_directory_path() / ("rhomp_test_" + std::to_string(std::random_device{}()));
    std::filesystem::create_directories(dir_);
    path_ = dir_ / name;
    std::ofstream(path_) << content;
  }
  ~TempFile() { std::filesystem::remove_all(dir_); }
  std::string path() const { return path_.string(); }
  std::string dir() const { return dir_.string(); }

 private:
  std::filesystem::path dir_, path_;
};

/// The whole content of a file ("" if it cannot be read).
inline std::string readFile(const std::string& path) {
  std::ifstream stream(path);
  return std::string(std::istreambuf_iterator<char>(stream), {});
}

/// The lines of the CSV file `path` with the columns whose header name `varies` selects emptied
/// (what repeats between runs of a study: not its times). std::runtime_error for a line with
/// another number of fields than the header.
inline std::vector<std::string> csvRowsWithout(const std::string& path, const std::function<bool(const std::string&)>& varies) {
  std::istringstream text(readFile(path));
  std::vector<std::string> rows;
  std::vector<bool> emptied;
  for (std::string line; std::getline(text, line);) {
    std::vector<std::string> fields(1);
    bool quoted = false;
    for (const char c : line) {
      if (c == '"') quoted = !quoted;
      if (c == ',' && !quoted) fields.emplace_back();
      else fields.back() += c;
    }
    if (emptied.empty())
      for (const std::string& name : fields) emptied.push_back(varies(name));
    if (fields.size() != emptied.size()) throw std::runtime_error(path + ": " + std::to_string(fields.size()) + " fields in '" + line + "'");
    std::string row;
    for (std::size_t k = 0; k < fields.size(); ++k) row += (emptied[k] ? std::string() : fields[k]) + ',';
    rows.push_back(row);
  }
  return rows;
}

#ifdef RHOMP_EXECUTABLE
/// Exit code and stderr of `rhomp ARGUMENTS` (stdout discarded), for tests of the command line.
inline std::pair<int, std::string> runRhomp(const std::string& arguments) {
  const TempFile err_file("stderr.txt", "");
  const std::string command = std::string(RHOMP_EXECUTABLE) + " " + arguments + " >/dev/null 2>" + err_file.path();
  const int status = std::system(command.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status), readFile(err_file.path())};
}
#endif

}  // namespace rhomp::test
