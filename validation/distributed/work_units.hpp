#pragma once
/// @file
/// The processes a study runs on, and its work units (cases, grid cells, seeds) dealt to them.
/// Under an MPI launcher (`mpirun -np N rhomp validate ...`, or srun) every rank runs the same
/// study: each sets the study up (deterministically), rank 0 hands out the units one at a time to
/// whichever rank asks (dynamic load balancing: units differ 10x in cost) and solves units itself
/// between its hand-outs, and it alone receives the results and writes the outputs. Every wait
/// sleeps (1 ms polls), so that no rank spins on a core its neighbours' solver threads need.

#include <functional>
#include <string>
#include <vector>

namespace rhomp::validation {

/// This process in its study: rank 0 of 1 unless launched by an MPI launcher.
struct StudyWorld {
  int rank = 0;
  int ranks = 1;
  int local_ranks = 1;  ///< ranks on this node, sharing its cores
  bool root() const { return rank == 0; }
};

/// Initializes MPI on the first call if an MPI launcher started this process (MPI is finalized at
/// exit), else one process. InputError if launched by one while rhomp was built without MPI
/// (each rank would run the whole study into the same folder).
const StudyWorld& studyWorld();

/// Whether this rhomp was built with MPI.
bool builtWithMpi();

/// Solver threads of each rank: `threads` (0: one per core) unchanged for a single process; for
/// ranks sharing a node, the cores given (`threads`, or those this rank may run on) divided among
/// the node's ranks, at least 1, so that ranks x threads do not exceed the cores.
int threadsPerRank(int threads, const StudyWorld& world);

/// Where the units went: per rank, the units it solved and its busy (solving) wall time.
struct WorkDistribution {
  std::vector<int> units;
  std::vector<double> busy_seconds;
  /// max over ranks of busy_seconds / their mean (1: perfectly balanced; NaN without units)
  double loadBalance() const;
};

/// Solves every unit of `units` once: `solve(unit)` returns its result as text, and on rank 0
/// `record(unit, rank, text)` receives each result in order of completion (never two calls at
/// once). Ranks other than 0 ignore `units` (rank 0's decide) and return after the last one.
/// An exception of `solve` on any rank reaches rank 0's caller (as std::runtime_error naming the
/// rank and unit); ranks > 0 then return. Returns the distribution (on rank 0; empty elsewhere).
WorkDistribution runWorkUnits(const StudyWorld& world, const std::vector<int>& units,
                              const std::function<std::string(int)>& solve,
                              const std::function<void(int unit, int rank, const std::string& text)>& record);

/// After an error that ends this process: with several ranks, aborts them all with `code` (a
/// rank waiting for units would wait forever); otherwise returns.
void abortOtherRanks(int code);

}  // namespace rhomp::validation
