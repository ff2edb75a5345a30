#pragma once
/// @file
/// Work units whose result is a folder of files (a claims comparison, a soak run), dealt to the
/// processes of a study as distributed/work_units.hpp deals any unit. One process solves each
/// unit straight into its folder. Under MPI a rank solves into a private scratch folder and sends
/// its files with the result; rank 0 writes them into the unit's folder, so that the study's
/// folder holds the same files whichever rank solved a unit (and no rank needs the others' disks).

#include <functional>
#include <string>
#include <vector>

#include "distributed/work_units.hpp"

namespace rhomp::validation {

/// Solves every unit of `units` once: `solveInto(unit, folder)` writes the unit's files into
/// `folder` (created); on rank 0 they end up in `folderOf(unit)` and `done(unit, rank)` is called
/// in order of completion (never two calls at once). Errors as runWorkUnits.
WorkDistribution runFolderUnits(const StudyWorld& world, const std::vector<int>& units,
                                const std::function<std::string(int unit)>& folderOf,
                                const std::function<void(int unit, const std::string& folder)>& solveInto,
                                const std::function<void(int unit, int rank)>& done);

/// The files under `folder` (recursively, by relative path) as one text; unpackFolder writes
/// them under another folder (created; files of the same names replaced, others kept).
/// InputError naming the file that cannot be read or written.
std::string packFolder(const std::string& folder);
void unpackFolder(const std::string& text, const std::string& folder);

}  // namespace rhomp::validation
