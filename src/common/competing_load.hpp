#pragma once
/// @file
/// A competing process, for measurements under load (a robot computer always runs other work):
///  - busy: spins on one core;
///  - alloc: maps and unmaps 64 KB .. 8 MB of memory as fast as it can, touching every page
///    (page faults, zeroing, TLB shootdowns: what a perception or logging process does to its
///    neighbours).
/// Forked when constructed, killed when destroyed. The child makes system calls only (no malloc,
/// no locks), so forking from a process that runs threads is safe.

#include <csignal>
#include <cstddef>
#include <string>

#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include "common/input_error.hpp"

namespace rhomp {

class CompetingLoad {
 public:
  /// "none" (nothing), "busy" or "alloc"; throws InputError naming `option` otherwise.
  CompetingLoad(const std::string& kind, const std::string& option) {
    if (kind == "none") return;
    if (kind != "busy" && kind != "alloc") throw InputError(option + ": '" + kind + "' is not one of none, busy, alloc");
    child_ = fork();
    if (child_ < 0) throw InputError(option + ": cannot start the competing process");
    if (child_ > 0) return;
    if (kind == "busy")
      for (volatile unsigned long spin = 0;; spin = spin + 1) {
      }
    const long page = sysconf(_SC_PAGESIZE);
    for (std::size_t round = 0;; ++round) {
      const std::size_t bytes = std::size_t{64} << (10 + round % 8);  // 64 KB .. 8 MB
      void* block = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
      if (block == MAP_FAILED) continue;
      for (std::size_t at = 0; at < bytes; at += static_cast<std::size_t>(page)) static_cast<volatile char*>(block)[at] = 1;
      munmap(block, bytes);
    }
  }
  ~CompetingLoad() {
    if (child_ <= 0) return;
    kill(child_, SIGKILL);
    waitpid(child_, nullptr, 0);
  }
  CompetingLoad(const CompetingLoad&) = delete;
  CompetingLoad& operator=(const CompetingLoad&) = delete;

 private:
  pid_t child_ = 0;
};

}  // namespace rhomp
