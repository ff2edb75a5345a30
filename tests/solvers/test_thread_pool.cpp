#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "problem/thread_pool.hpp"

using rhomp::problem::ThreadPool;

TEST(ThreadPool, CallsEveryIndexOnceWithAValidWorkerSlot) {
  ThreadPool pool(2);
  ASSERT_EQ(pool.threads(), 2);
  for (int count : {0, 1, 2, 7, 100}) {
    std::vector<std::atomic<int>> calls(count);
    std::atomic<bool> bad_worker{false};
    pool.run(count, [&](int worker, int i) {
      if (worker < 0 || worker >= pool.threads()) bad_worker = true;
      ++calls[i];
    });
    EXPECT_FALSE(bad_worker);
    for (int i = 0; i < count; ++i) EXPECT_EQ(calls[i].load(), 1) << "count " << count << " index " << i;
  }
}

TEST(ThreadPool, RethrowsTheFirstExceptionAndStaysUsable) {
  ThreadPool pool(2);
  EXPECT_THROW(pool.run(50, [](int, int i) { if (i == 17) throw std::runtime_error("index 17"); }), std::runtime_error);
  std::atomic<int> sum{0};
  pool.run(10, [&](int, int i) { sum += i; });
  EXPECT_EQ(sum.load(), 45);
}

// A worker that holds an index far longer than the caller's share (as when another process
// preempts it) makes the following runs the caller's alone; later runs try the team again.
TEST(ThreadPool, ContendedTeamFallsBackToTheCallerAndRetries) {
  ThreadPool pool(2);
  const std::thread::id caller = std::this_thread::get_id();
  for (int attempt = 0; attempt < 20 && pool.serialRuns() == 0; ++attempt) {
    pool.run(4, [&](int, int) {  // the caller's indices take long enough for the worker to wake
      std::this_thread::sleep_for(std::chrono::milliseconds(std::this_thread::get_id() == caller ? 1 : 20));
    });
    std::atomic<bool> worker_called{false};  // this run: serial if the last one was contended
    std::atomic<int> slots{0};               // bit per slot used
    pool.run(4, [&](int worker, int) {
      if (std::this_thread::get_id() != caller) worker_called = true;
      slots |= 1 << worker;
    });
    if (pool.serialRuns() > 0) {
      EXPECT_FALSE(worker_called);
      EXPECT_EQ(slots, 3) << "a solo run plays every slot, keeping each slot's data in use";
    }
  }
  ASSERT_GT(pool.serialRuns(), 0) << "a 20 ms wait for the worker never counted as contended";
  // After a few caller-only runs the team is used again: a long run lets the worker take indices.
  std::atomic<bool> worker_called{false};
  for (int run = 0; run < 40 && !worker_called; ++run)
    pool.run(8, [&](int, int) {
      if (std::this_thread::get_id() != caller) worker_called = true;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    });
  EXPECT_TRUE(worker_called);
}
