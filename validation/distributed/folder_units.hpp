#pragma once
/// @file
/// Studies whose work units are folders of files (the comparisons of `validate claims`, the soaks
/// of `validate soak`), dealt to the processes of a study as distributed/work_units.hpp deals
/// any unit. The study's folder holds study.json (what makes the study, the shard, each unit's
/// folder name), then a folder per unit as it is done: written as <folder>.partial and renamed
/// when complete, with its unit.json (the unit and the rank that ran it), so that a study cut
/// short loses only the units under way and --resume keeps the others. Under MPI a rank solves
/// into a private scratch folder and sends its files; rank 0 writes them, so the study's folder
/// holds the same files whichever rank solved a unit (and no rank needs the others' disks).

#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "distributed/work_units.hpp"

namespace rhomp::validation {

struct FolderStudy {
  std::string kind;      ///< study.json's identity.study ("claims", "soak")
  std::string identity;  ///< a JSON object's text: what makes the study (options, input file hashes)
  std::vector<std::string> unit_folders;  ///< unit i's folder, under `out`
  std::string out;
  int shard_index = 0, shard_count = 1;  ///< --shard K/N: the units i with i % N == K
  bool resume = false;                   ///< --resume `out`
  /// One unit whose folder is `out` itself (one comparison, one soak: their files as they always
  /// were, no study.json, no unit.json, written in place): no shards, no resume.
  bool single = false;
};

/// Rank 0 writes `out`/study.json (resuming: checks that it is this study's and shard's, else
/// InputError) and removes what units cut short left and the folders of other shards' or runs'
/// units; returns the shard's units not done yet (every rank: the same list but for the done
/// ones, which only rank 0 knows). InputError for a unit folder name that isUnitFolderName refuses.
std::vector<int> openFolderStudy(const FolderStudy& study, std::ostream& progress);

/// Solves every unit of `todo`: `solveInto(unit, folder)` writes the unit's files into `folder`
/// (created); rank 0 puts them into place (`out`/unit_folders[unit]) and calls `done(unit,
/// rank)` in order of completion (never two calls at once). Errors as runWorkUnits.
WorkDistribution runFolderUnits(const StudyWorld& world, const FolderStudy& study, const std::vector<int>& todo,
                                const std::function<void(int unit, const std::string& folder)>& solveInto,
                                const std::function<void(int unit, int rank)>& done);

/// What a folder study did (on rank 0).
struct FolderStudyReport {
  std::string out;
  bool root = true;      ///< false on MPI ranks > 0 (rank 0 reports)
  int units = 0;         ///< of the whole study
  bool complete = true;  ///< false for a shard (--shard K/N, N > 1): its units, no overview
  std::string json;      ///< rank 0, complete: the single unit's `single_json` file, or the overview
};

/// A whole folder study: opened (openFolderStudy), its units solved (runFolderUnits, a progress
/// line per unit under MPI), and on rank 0 reported: a single unit's file `single_json`, nothing
/// for a shard, else `overview(study, &distribution, ranks)`, which writes the study's overview.
FolderStudyReport runFolderStudy(const FolderStudy& study, const std::function<void(int unit, const std::string& folder)>& solveInto,
                                 const std::string& single_json,
                                 const std::function<std::string(const FolderStudy&, const WorkDistribution*, int ranks)>& overview,
                                 std::ostream& progress);

/// Whether `name` can be a unit's folder: one path component (not empty, . or .., no slash), not
/// a file of the study's own (study.json, the overviews).
bool isUnitFolderName(const std::string& name);

/// The rank that ran the unit in `folder` (its unit.json; -1 where it has none).
int folderUnitRank(const std::string& folder);

/// Joins the shard folders of one folder study of `kind` into `out`: study.json without a shard,
/// each unit's folder copied. InputError for a folder of another study, a unit found twice, or
/// missing units (each named with the shard folder to resume). Returns the joined study.
FolderStudy mergeFolderStudies(const std::vector<std::string>& folders, const std::string& out, const std::string& kind);

/// The files under `folder` (recursively, by relative path) as one text; unpackFolder writes
/// them under another folder (created; files of the same names replaced, others kept).
/// InputError naming the file that cannot be read or written.
std::string packFolder(const std::string& folder);
void unpackFolder(const std::string& text, const std::string& folder);

}  // namespace rhomp::validation
