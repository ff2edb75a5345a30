#pragma once
/// @file
/// Limits of the input files rhomp reads whole (URDF, scenario and scene YAML, CSV): a file
/// beyond them is one clear error instead of minutes of parsing or gigabytes of memory.

#include <cstdint>
#include <filesystem>
#include <string>
#include <system_error>

#include "common/input_error.hpp"

namespace rhomp {

/// The largest input file read whole [bytes] (the largest model file in models/ is 31 KB).
constexpr std::uintmax_t kMaxInputFileBytes = std::uintmax_t{64} << 20;

/// Throws InputError naming `path` and `what` when the file is larger than kMaxInputFileBytes.
inline void checkInputFileSize(const std::string& path, const std::string& what) {
  std::error_code ec;
  const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
  if (!ec && bytes > kMaxInputFileBytes)
    throw InputError(path + ": the " + what + " is " + std::to_string(bytes >> 20) + " MB; rhomp reads input files of up to " +
                     std::to_string(kMaxInputFileBytes >> 20) + " MB");
}

}  // namespace rhomp
