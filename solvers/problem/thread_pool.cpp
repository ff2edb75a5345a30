#include "problem/thread_pool.hpp"

#include <algorithm>
#include <chrono>

namespace rhomp::problem {

ThreadPool::ThreadPool(int threads) {
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  for (int w = 1; w < threads; ++w) workers_.emplace_back([this, w] { workerLoop(w); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  for (std::thread& worker : workers_) worker.join();
}

namespace {
/// A run whose end waits for a worker longer than the caller worked in it and than about a
/// scheduler's time slice marks the team contended (a balanced run waits about one index, an
/// unbalanced split such as the EKS's 60/40 factorization less than the caller's share), and the
/// next kSoloRuns runs are the caller's alone.
constexpr std::chrono::microseconds kContendedWaitAtLeast{500};
constexpr int kSoloRuns = 8;
}  // namespace

void ThreadPool::runTask(int count, Task& task) {
  if (count <= 0) return;
  if (solo_runs_left_ > 0 || workers_.empty()) {  // the calling thread alone
    if (solo_runs_left_ > 0) --solo_runs_left_, ++serial_runs_;
    // Playing every slot in turn keeps each slot's data in use (sized), as a team run would: a
    // solo stretch leaves no first use, and no allocation, for the team's next run.
    const int slots = threads();
    for (int i = 0; i < count; ++i) task.call(i % slots, i);
    return;
  }
  const auto started = std::chrono::steady_clock::now();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    task_ = &task;
    count_ = count;
    next_.store(0);
    error_ = nullptr;
    busy_ = static_cast<int>(workers_.size());
    ++generation_;
  }
  wake_.notify_all();
  work(0);
  const auto caller_done = std::chrono::steady_clock::now();
  std::unique_lock<std::mutex> lock(mutex_);
  finished_.wait(lock, [&] { return busy_ == 0; });
  task_ = nullptr;
  const auto finished = std::chrono::steady_clock::now();
  const auto waited = finished - caller_done;
  if (waited > kContendedWaitAtLeast && waited > caller_done - started) solo_runs_left_ = kSoloRuns;
  if (error_) std::rethrow_exception(error_);
}

void ThreadPool::work(int worker) {
  for (int i = next_.fetch_add(1); i < count_; i = next_.fetch_add(1)) {
    try {
      task_->call(worker, i);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!error_) error_ = std::current_exception();
      next_.store(count_);
    }
  }
}

void ThreadPool::workerLoop(int worker) {
  unsigned seen = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || generation_ != seen; });
      if (stopping_) return;
      seen = generation_;
    }
    work(worker);
    bool last = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      last = --busy_ == 0;
    }
    if (last) finished_.notify_one();
  }
}

}  // namespace rhomp::problem
