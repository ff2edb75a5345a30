#include "distributed/folder_units.hpp"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "common/input_error.hpp"
#include "distributed/unit_text.hpp"

namespace rhomp::validation {

namespace fs = std::filesystem;

std::string packFolder(const std::string& folder) {
  std::vector<std::string> files;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec))
    if (it->is_regular_file()) files.push_back(fs::relative(it->path(), folder).string());
  if (ec) throw InputError("cannot list '" + folder + "': " + ec.message());
  std::sort(files.begin(), files.end());
  UnitTextWriter text;
  text(static_cast<long>(files.size()));
  for (const std::string& file : files) {
    std::ifstream in(folder + "/" + file, std::ios::binary);
    if (!in) throw InputError("cannot read '" + folder + "/" + file + "'");
    text(file)(std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()));
  }
  return text.text();
}

void unpackFolder(const std::string& text, const std::string& folder) {
  UnitTextReader reader(text);
  long count = 0;
  reader(count);
  for (long i = 0; i < count; ++i) {
    std::string file, bytes;
    reader(file)(bytes);
    const fs::path relative(file);
    if (relative.is_absolute() || std::find(relative.begin(), relative.end(), "..") != relative.end())
      throw std::runtime_error("a folder unit's file '" + file + "' lies outside its folder");
    const fs::path path = fs::path(folder) / relative;
    std::error_code ec;
    fs::create_directories(path.parent_path(), ec);
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (ec || !(out << bytes) || !out.flush()) throw InputError("cannot write '" + path.string() + "'");
  }
}

WorkDistribution runFolderUnits(const StudyWorld& world, const std::vector<int>& units, const std::function<std::string(int)>& folderOf,
                                const std::function<void(int, const std::string&)>& solveInto, const std::function<void(int, int)>& done) {
  if (world.ranks == 1)
    return runWorkUnits(
        world, units,
        [&](int unit) {
          solveInto(unit, folderOf(unit));
          return std::string();
        },
        [&](int unit, int rank, const std::string&) { done(unit, rank); });
  return runWorkUnits(
      world, units,
      [&](int unit) {
        const fs::path scratch = fs::temp_directory_path() /
                                 ("rhomp-" + std::to_string(::getpid()) + "-rank-" + std::to_string(world.rank) + "-unit-" + std::to_string(unit));
        fs::remove_all(scratch);
        struct RemoveOnExit {
          fs::path path;
          ~RemoveOnExit() {
            std::error_code ignored;
            fs::remove_all(path, ignored);
          }
        } scratch_folder{scratch};
        solveInto(unit, scratch.string());
        return packFolder(scratch.string());
      },
      [&](int unit, int rank, const std::string& text) {
        unpackFolder(text, folderOf(unit));
        done(unit, rank);
      });
}

}  // namespace rhomp::validation
