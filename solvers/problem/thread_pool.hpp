#pragma once
/// @file
/// A fixed team of threads for loops over the time steps of a chain problem. run() hands out the
/// indices one at a time from a shared counter, so a thread that gets more CPU takes more of
/// them, and the calling thread takes part. Between runs the workers sleep on a condition
/// variable and a run ends with a blocking wait: nothing spins, so when other processes share
/// the cores a run costs about the CPU time its work needs (OpenMP's default barriers spin: with
/// one busy process beside it an 80-step EKS solve on 2 threads took 2.9x the single-thread time).
/// When a run has to wait at its end for a worker longer than the caller worked in it (a worker
/// preempted by another process while it holds an index: the caller cannot take that index
/// over), the following runs use the
/// calling thread alone for a while and then try the team again: a contended machine gets about
/// the single-thread time instead of paying a worker's time slice at every run.
/// run() allocates nothing.

#include <atomic>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace rhomp::problem {

class ThreadPool {
 public:
  /// `threads` in all, the caller's included (0: one per core).
  explicit ThreadPool(int threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }
  /// Runs done by the calling thread alone because the team was found contended.
  long serialRuns() const { return serial_runs_; }

  /// Calls body(worker, i) for every i in [0, count), worker in [0, threads()) naming the calling
  /// thread's slot (0 is the caller; a solo run's caller plays every slot in turn, one call at a
  /// time); returns when all calls are done. The first exception a
  /// call throws is rethrown here (the indices not yet handed out are skipped). Not reentrant.
  template <class Body>
  void run(int count, Body&& body) {
    Adapter<Body> task(body);
    runTask(count, task);
  }

 private:
  struct Task {
    virtual void call(int worker, int index) = 0;
  };
  template <class Body>
  struct Adapter final : Task {
    explicit Adapter(Body& body) : body_(body) {}
    void call(int worker, int index) override { body_(worker, index); }
    Body& body_;
  };

  void runTask(int count, Task& task);
  void work(int worker);  ///< takes indices of the current run until none is left
  void workerLoop(int worker);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, finished_;
  unsigned generation_ = 0;  ///< guarded by mutex_: a new run
  bool stopping_ = false;    ///< guarded by mutex_
  int busy_ = 0;             ///< guarded by mutex_: workers inside the current run
  Task* task_ = nullptr;
  int count_ = 0;
  std::atomic<int> next_{0};
  std::exception_ptr error_;  ///< guarded by mutex_
  int solo_runs_left_ = 0;    ///< the caller's: runs to do alone before trying the team again
  long serial_runs_ = 0;
};

}  // namespace rhomp::problem
