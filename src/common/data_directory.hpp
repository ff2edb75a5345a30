#pragma once
/// @file
/// Where rhomp's data is: the replay page's web assets and three.js, the models and scenarios.
/// The environment's RHOMP_DATA_DIR if set, else share/rhomp beside the running program's folder:
/// an installed <prefix>/bin/rhomp reads <prefix>/share/rhomp; the build tree stages the same
/// layout (build/share/rhomp, links into the sources) for build/src/rhomp and build/tests/*.

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

#include "common/input_error.hpp"

namespace rhomp {

/// Throws InputError naming where it looked.
inline std::string dataDirectory() {
  if (const char* override_dir = std::getenv("RHOMP_DATA_DIR"); override_dir && *override_dir) {
    if (!std::filesystem::is_directory(override_dir))
      throw InputError(std::string("RHOMP_DATA_DIR=") + override_dir + ": no such folder");
    return override_dir;
  }
  std::error_code error;
  const std::filesystem::path program = std::filesystem::read_symlink("/proc/self/exe", error);
  const std::filesystem::path beside = program.parent_path().parent_path() / "share" / "rhomp";
  if (!error && std::filesystem::is_directory(beside, error)) return beside.string();
  throw InputError("rhomp's data folder is not at " + beside.string() + " (share/rhomp beside the folder of " + program.string() +
                   "): install rhomp (cmake --install) or set RHOMP_DATA_DIR to the folder");
}

/// dataDirectory() + "/" + relative.
inline std::string dataPath(const std::string& relative) { return dataDirectory() + "/" + relative; }

}  // namespace rhomp
