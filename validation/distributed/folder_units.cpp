#include "distributed/folder_units.hpp"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>

#include <nlohmann/json.hpp>

#include "common/input_error.hpp"
#include "distributed/study_folder.hpp"
#include "distributed/unit_text.hpp"

namespace rhomp::validation {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

Json readJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("'" + path + "': not found");
  Json json = Json::parse(in, nullptr, false);
  if (json.is_discarded() || !json.is_object()) throw InputError("'" + path + "': not a JSON object");
  return json;
}

/// study.json's content for `study`.
Json studyJson(const FolderStudy& study) {
  Json identity = Json::parse(study.identity);
  identity["study"] = study.kind;
  return {{"identity", identity},
          {"shard", {{"index", study.shard_index}, {"count", study.shard_count}}},
          {"units", study.unit_folders}};
}

std::string unitFolder(const FolderStudy& study, int unit) {
  return study.single ? study.out : study.out + "/" + study.unit_folders.at(static_cast<std::size_t>(unit));
}

bool unitDone(const std::string& folder) { return fs::exists(folder + "/unit.json"); }

/// A complete unit's folder put into place: its unit.json, then <folder>.partial renamed.
void finishUnit(const FolderStudy& study, int unit, int rank) {
  if (study.single) return;
  const std::string folder = unitFolder(study, unit), partial = folder + ".partial";
  std::ofstream(partial + "/unit.json") << Json{{"unit", unit}, {"rank", rank}}.dump() << "\n";
  fs::remove_all(folder);
  fs::rename(partial, folder);
}

}  // namespace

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

std::vector<int> openFolderStudy(const FolderStudy& study, std::ostream& progress) {
  std::vector<int> todo;
  const int units = static_cast<int>(study.unit_folders.size());
  for (int i = study.shard_index; i < units; i += study.shard_count) todo.push_back(i);
  if (!studyWorld().root() || study.single) return todo;
  std::error_code ec;
  fs::create_directories(study.out, ec);
  if (ec) throw InputError("--out: cannot create '" + study.out + "': " + ec.message());
  const Json wanted = studyJson(study);
  if (study.resume) {
    const Json stored = readJson(study.out + "/study.json");
    if (stored != wanted)
      throw InputError("--resume " + study.out + ": its study.json is of another study or shard (" + stored.dump() +
                       "), not of these options (" + wanted.dump() + ")");
  }
  std::vector<int> left;
  for (const int i : todo) {
    const std::string folder = unitFolder(study, i);
    fs::remove_all(folder + ".partial");
    if (study.resume && unitDone(folder)) continue;
    fs::remove_all(folder);
    left.push_back(i);
  }
  if (study.resume)
    progress << study.kind << ": resuming " << study.out << " with " << todo.size() - left.size() << " unit(s) done\n";
  else
    writeFileAtomically(study.out + "/study.json", wanted.dump(2) + "\n");
  return left;
}

WorkDistribution runFolderUnits(const StudyWorld& world, const FolderStudy& study, const std::vector<int>& todo,
                                const std::function<void(int, const std::string&)>& solveInto, const std::function<void(int, int)>& done) {
  auto target = [&](int unit) { return study.single ? study.out : unitFolder(study, unit) + ".partial"; };
  if (world.ranks == 1)
    return runWorkUnits(
        world, todo,
        [&](int unit) {
          solveInto(unit, target(unit));
          return std::string();
        },
        [&](int unit, int rank, const std::string&) {
          finishUnit(study, unit, rank);
          done(unit, rank);
        });
  return runWorkUnits(
      world, todo,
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
        unpackFolder(text, target(unit));
        finishUnit(study, unit, rank);
        done(unit, rank);
      });
}

FolderStudyReport runFolderStudy(const FolderStudy& study, const std::function<void(int, const std::string&)>& solveInto,
                                 const std::string& single_json,
                                 const std::function<std::string(const FolderStudy&, const WorkDistribution*, int)>& overview,
                                 std::ostream& progress) {
  const StudyWorld& world = studyWorld();
  FolderStudyReport report;
  report.out = study.out;
  report.root = world.root();
  report.units = static_cast<int>(study.unit_folders.size());
  const std::vector<int> todo = openFolderStudy(study, progress);
  const WorkDistribution distribution = runFolderUnits(world, study, todo, solveInto, [&](int unit, int rank) {
    if (world.ranks > 1) progress << study.kind << ": " << study.unit_folders[static_cast<std::size_t>(unit)] << " done (rank " << rank << ")\n";
  });
  if (!world.root()) return report;
  if (study.single) {
    std::ifstream in(study.out + "/" + single_json);
    report.json.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    while (!report.json.empty() && report.json.back() == '\n') report.json.pop_back();
    if (!in || report.json.empty()) throw std::runtime_error(study.kind + ": '" + study.out + "/" + single_json + "' was not written");
  } else if (study.shard_count > 1) {  // the overview needs every unit: rhomp validate merge
    report.complete = false;
  } else {
    report.json = overview(study, &distribution, world.ranks);
  }
  return report;
}

int folderUnitRank(const std::string& folder) {
  std::ifstream in(folder + "/unit.json");
  const Json unit = Json::parse(in, nullptr, false);
  return unit.is_object() && unit.contains("rank") && unit["rank"].is_number_integer() ? unit["rank"].get<int>() : -1;
}

FolderStudy mergeFolderStudies(const std::vector<std::string>& folders, const std::string& out, const std::string& kind) {
  if (folders.empty()) throw InputError("validate merge: name the shard folders to merge");
  FolderStudy merged;
  merged.kind = kind;
  merged.out = out;
  Json identity, units;
  std::map<int, std::string> found;  // unit -> the shard folder it came from
  std::vector<std::pair<std::string, std::pair<int, int>>> shards;  // folder, (K, N)
  for (const std::string& folder : folders) {
    const Json study = readJson(folder + "/study.json");
    if (!study.contains("identity") || !study["identity"].is_object() || study["identity"].value("study", "") != kind ||
        !study.contains("shard") || !study["shard"].is_object() || !study.contains("units") || !study["units"].is_array())
      throw InputError("validate merge: '" + folder + "/study.json' is not of a " + kind + " study");
    shards.push_back({folder, {study["shard"].value("index", 0), std::max(1, study["shard"].value("count", 1))}});
    if (identity.is_null()) {
      identity = study["identity"];
      units = study["units"];
    } else if (study["identity"] != identity || study["units"] != units) {
      throw InputError("validate merge: '" + folder + "' is of another study than '" + folders.front() + "' (study.json: " +
                       study["identity"].dump() + " against " + identity.dump() + ")");
    }
    for (std::size_t i = 0; i < units.size(); ++i)
      if (unitDone(folder + "/" + units[i].get<std::string>())) {
        if (found.count(static_cast<int>(i)))
          throw InputError("validate merge: unit " + std::to_string(i) + " (" + units[i].get<std::string>() + ") is in both '" +
                           found[static_cast<int>(i)] + "' and '" + folder + "'");
        found[static_cast<int>(i)] = folder;
      }
  }
  std::string missing;
  for (std::size_t i = 0; i < units.size(); ++i) {
    if (found.count(static_cast<int>(i))) continue;
    std::string where = "no folder of its shard";
    for (const auto& [folder, shard] : shards)
      if (static_cast<int>(i) % shard.second == shard.first)
        where = "shard " + std::to_string(shard.first) + "/" + std::to_string(shard.second) + ": rerun it with --resume " + folder;
    missing += (missing.empty() ? "" : "; ") + units[i].get<std::string>() + " (" + where + ")";
  }
  if (!missing.empty()) throw InputError("validate merge: units missing: " + missing);
  merged.unit_folders = units.get<std::vector<std::string>>();
  identity.erase("study");
  merged.identity = identity.dump();
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw InputError("--out: cannot create '" + out + "': " + ec.message());
  for (const auto& [unit, folder] : found) {
    const std::string target = out + "/" + merged.unit_folders[static_cast<std::size_t>(unit)];
    if (fs::equivalent(folder + "/" + merged.unit_folders[static_cast<std::size_t>(unit)], target, ec)) continue;
    fs::remove_all(target);
    fs::copy(folder + "/" + merged.unit_folders[static_cast<std::size_t>(unit)], target, fs::copy_options::recursive);
  }
  writeFileAtomically(out + "/study.json", studyJson(merged).dump(2) + "\n");
  return merged;
}

}  // namespace rhomp::validation
