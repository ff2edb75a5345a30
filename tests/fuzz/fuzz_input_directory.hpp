#pragma once
/// @file
/// A private folder for the fuzz targets' inputs, laid out like models/ (scenarios/, robots/,
/// scenes/: links to the source tree's files), so that an input's includes and relative paths
/// reach the real models. The input is written to scenarios/<name>; removed at exit.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>
#include <unistd.h>

namespace rhomp::fuzz {

class InputDirectory {
 public:
  InputDirectory() {
    namespace fs = std::filesystem;
    root_ = fs::temp_directory_path() / ("rhomp-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(root_ / "scenarios");
    const fs::path models = RHOMP_SOURCE_DIR "/models";
    fs::create_directory_symlink(models / "robots", root_ / "robots");
    fs::create_directory_symlink(models / "scenes", root_ / "scenes");
    for (const fs::directory_entry& entry : fs::directory_iterator(models / "scenarios"))
      fs::create_symlink(entry.path(), root_ / "scenarios" / entry.path().filename());
  }
  ~InputDirectory() {
    std::error_code ignored;
    std::filesystem::remove_all(root_, ignored);
  }
  InputDirectory(const InputDirectory&) = delete;
  InputDirectory& operator=(const InputDirectory&) = delete;

  /// Writes the bytes to scenarios/<name> and returns its path.
  std::string write(const std::string& name, const std::uint8_t* data, std::size_t size) const {
    const std::filesystem::path path = root_ / "scenarios" / name;
    std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    return path.string();
  }

 private:
  std::filesystem::path root_;
};

}  // namespace rhomp::fuzz
