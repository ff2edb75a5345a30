#include "distributed/work_units.hpp"

#include <sched.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <exception>
#include <limits>
#include <mutex>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <thread>

#ifdef RHOMP_WITH_MPI
#include <dlfcn.h>
#include <mpi.h>
#endif

#include "common/input_error.hpp"

namespace rhomp::validation {
namespace {

/// The first of the variables an MPI launcher sets (Open MPI's mpirun, PMIx or PMI: srun, Hydra).
const char* launcherVariable(std::initializer_list<const char*> names) {
  for (const char* name : names)
    if (const char* value = std::getenv(name)) return value;
  return nullptr;
}

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

WorkDistribution runOnOneProcess(const std::vector<int>& units, const std::function<std::string(int)>& solve,
                                 const std::function<void(int, int, const std::string&)>& record) {
  WorkDistribution distribution{{0}, {0.0}};
  for (const int unit : units) {
    const auto started = std::chrono::steady_clock::now();
    const std::string text = solve(unit);
    distribution.busy_seconds[0] += secondsSince(started);
    ++distribution.units[0];
    record(unit, 0, text);
  }
  return distribution;
}

#ifdef RHOMP_WITH_MPI
constexpr int kResultTag = 1;  ///< rank > 0 -> 0: "unit busy_seconds\n" + result ("-1 0\n": the first request)
constexpr int kErrorTag = 2;   ///< rank > 0 -> 0: "unit 0\n" + the error's message
constexpr int kAssignTag = 3;  ///< 0 -> rank: the unit to solve, -1: no more
constexpr auto kPoll = std::chrono::milliseconds(1);

/// Waits for `request` sleeping between tests (MPI's blocking calls poll on the core).
void waitPolitely(MPI_Request& request) {
  for (int done = 0;;) {
    MPI_Test(&request, &done, MPI_STATUS_IGNORE);
    if (done) return;
    std::this_thread::sleep_for(kPoll);
  }
}

void barrierPolitely() {
  MPI_Request request;
  MPI_Ibarrier(MPI_COMM_WORLD, &request);
  waitPolitely(request);
}

/// Rank 0: a dispatcher thread answers the other ranks (each request carries the result of the
/// unit before) while this thread solves units itself.
WorkDistribution dispatch(const StudyWorld& world, const std::vector<int>& units, const std::function<std::string(int)>& solve,
                          const std::function<void(int, int, const std::string&)>& record) {
  WorkDistribution distribution{std::vector<int>(world.ranks, 0), std::vector<double>(world.ranks, 0.0)};
  std::mutex mutex;  // of everything below, and of the calls of `record`
  std::size_t next = 0;
  std::exception_ptr failure;
  auto take = [&] {
    std::lock_guard<std::mutex> lock(mutex);
    return failure || next >= units.size() ? -1 : units[next++];
  };
  auto deliver = [&](int unit, int rank, double busy, const std::string& text) {
    std::lock_guard<std::mutex> lock(mutex);
    ++distribution.units[rank];
    distribution.busy_seconds[rank] += busy;
    try {
      if (!failure) record(unit, rank, text);
    } catch (...) {
      failure = std::current_exception();
    }
  };
  auto fail = [&](std::exception_ptr error) {
    std::lock_guard<std::mutex> lock(mutex);
    if (!failure) failure = error;
  };
  std::thread dispatcher([&] {
    std::string buffer;
    for (int active = world.ranks - 1; active > 0;) {
      int arrived = 0;
      MPI_Status status;
      MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &arrived, &status);
      if (!arrived) {
        std::this_thread::sleep_for(kPoll);
        continue;
      }
      int length = 0;
      MPI_Get_count(&status, MPI_CHAR, &length);
      buffer.resize(static_cast<std::size_t>(length));
      MPI_Recv(buffer.data(), length, MPI_CHAR, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      const std::size_t line_end = buffer.find('\n');
      std::istringstream head(buffer.substr(0, line_end));
      int unit = -1;
      double busy = 0.0;
      head >> unit >> busy;
      const std::string text = line_end == std::string::npos ? std::string() : buffer.substr(line_end + 1);
      if (status.MPI_TAG == kErrorTag)
        fail(std::make_exception_ptr(std::runtime_error("rank " + std::to_string(status.MPI_SOURCE) + ", unit " +
                                                        std::to_string(unit) + ": " + text)));
      else if (unit >= 0)
        deliver(unit, status.MPI_SOURCE, busy, text);
      const int assigned = take();
      MPI_Send(&assigned, 1, MPI_INT, status.MPI_SOURCE, kAssignTag, MPI_COMM_WORLD);
      if (assigned < 0) --active;
    }
  });
  for (int unit; (unit = take()) >= 0;) {
    const auto started = std::chrono::steady_clock::now();
    try {
      const std::string text = solve(unit);
      deliver(unit, 0, secondsSince(started), text);
    } catch (...) {
      fail(std::current_exception());
    }
  }
  dispatcher.join();
  barrierPolitely();
  if (failure) std::rethrow_exception(failure);
  return distribution;
}

/// Ranks > 0: ask for a unit, solve it, send its result with the next request.
void work(const std::function<std::string(int)>& solve) {
  std::string message = "-1 0\n";
  int tag = kResultTag;
  for (;;) {
    MPI_Send(message.data(), static_cast<int>(message.size()), MPI_CHAR, 0, tag, MPI_COMM_WORLD);
    int unit = -1;
    MPI_Request request;
    MPI_Irecv(&unit, 1, MPI_INT, 0, kAssignTag, MPI_COMM_WORLD, &request);
    waitPolitely(request);
    if (unit < 0) break;
    const auto started = std::chrono::steady_clock::now();
    try {
      const std::string text = solve(unit);
      std::ostringstream head;
      head.precision(9);
      head << unit << ' ' << secondsSince(started) << '\n';
      message = head.str() + text;
      tag = kResultTag;
    } catch (const std::exception& error) {
      message = std::to_string(unit) + " 0\n" + error.what();
      tag = kErrorTag;
    }
  }
  barrierPolitely();
}
#endif

}  // namespace

bool builtWithMpi() {
#ifdef RHOMP_WITH_MPI
  return true;
#else
  return false;
#endif
}

const StudyWorld& studyWorld() {
  static const StudyWorld world = [] {
    StudyWorld w;
    const char* size = launcherVariable({"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "MPI_LOCALNRANKS"});
    const char* rank = launcherVariable({"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK"});
    if (!size && !rank) return w;
#ifdef RHOMP_WITH_MPI
    int provided = MPI_THREAD_SINGLE;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided);
    std::atexit([] {
      int finalized = 0;
      MPI_Finalized(&finalized);
      if (!finalized) MPI_Finalize();
    });
    if (provided < MPI_THREAD_SERIALIZED)
      throw std::runtime_error("the MPI library gives thread level " + std::to_string(provided) +
                               ", rank 0's dispatcher needs MPI_THREAD_SERIALIZED");
    MPI_Comm_rank(MPI_COMM_WORLD, &w.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &w.ranks);
    MPI_Comm node;
    MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, w.rank, MPI_INFO_NULL, &node);
    MPI_Comm_size(node, &w.local_ranks);
    MPI_Comm_free(&node);
    // Another library's stub MPI (Ipopt's sequential MUMPS exports MPI_Comm_rank returning 0)
    // would make every rank a rank 0 waiting for the others: the launcher's rank must agree.
    if ((rank && std::atoi(rank) != w.rank) || (size && std::atoi(size) != w.ranks)) {
      Dl_info provider{};
      const bool known = dladdr(reinterpret_cast<void*>(&MPI_Comm_rank), &provider) != 0 && provider.dli_fname;
      throw std::runtime_error("MPI says rank " + std::to_string(w.rank) + " of " + std::to_string(w.ranks) + ", the launcher " +
                               (rank ? rank : "?") + " of " + (size ? size : "?") + ": MPI_Comm_rank comes from " +
                               (known ? provider.dli_fname : "an unknown library") +
                               ", not the MPI library (link MPI before Ipopt and MUMPS, whose sequential build exports stub MPI functions)");
    }
#else
    if ((size && std::atoi(size) > 1) || (rank && std::atoi(rank) > 0))
      throw InputError("this rhomp was built without MPI, so each of the launcher's processes would run the whole study: install "
                       "libopenmpi-dev and openmpi-bin (scripts/install_dependencies.sh does) and rebuild, or run shards "
                       "(--shard K/N) and rhomp validate merge");
#endif
    return w;
  }();
  return world;
}

int threadsPerRank(int threads, const StudyWorld& world) {
  if (world.ranks == 1) return threads;
  if (threads > 0) return std::max(1, threads / world.local_ranks);
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  const int node = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int own = sched_getaffinity(0, sizeof allowed, &allowed) == 0 ? CPU_COUNT(&allowed) : node;
  return std::max(1, std::min(own, node / world.local_ranks));  // a launcher's binding, or the node's share
}

double WorkDistribution::loadBalance() const {
  const double total = std::accumulate(busy_seconds.begin(), busy_seconds.end(), 0.0);
  if (busy_seconds.empty() || !(total > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  return *std::max_element(busy_seconds.begin(), busy_seconds.end()) / (total / static_cast<double>(busy_seconds.size()));
}

WorkDistribution runWorkUnits(const StudyWorld& world, const std::vector<int>& units, const std::function<std::string(int)>& solve,
                              const std::function<void(int, int, const std::string&)>& record) {
  if (world.ranks == 1) return runOnOneProcess(units, solve, record);
#ifdef RHOMP_WITH_MPI
  if (world.root()) return dispatch(world, units, solve, record);
  work(solve);
#endif
  return {};
}

void abortOtherRanks(int code) {
#ifdef RHOMP_WITH_MPI
  int initialized = 0, finalized = 0, size = 1;
  MPI_Initialized(&initialized);
  MPI_Finalized(&finalized);
  if (!initialized || finalized) return;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (size > 1) MPI_Abort(MPI_COMM_WORLD, code);
#else
  (void)code;
#endif
}

}  // namespace rhomp::validation
