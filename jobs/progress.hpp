#pragma once
#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>

namespace stiffmap::jobs {

// Progress on stderr: a bar with rate and ETA redrawn in place on a terminal, a plain line
// every few seconds otherwise. Thread-safe; add() is cheap when nothing is due.
class Progress {
 public:
  Progress(std::size_t total, std::string what, std::FILE* out = stderr);
  void add(std::size_t n = 1);
  void finish();

 private:
  void print(std::size_t done, bool final);

  std::size_t total_;
  std::string what_;
  std::FILE* out_;
  bool tty_;
  std::atomic<std::size_t> done_{0};
  std::chrono::steady_clock::time_point start_, last_;
  std::mutex mutex_;
  bool finished_ = false;
};

// While alive, SIGINT and SIGTERM set a flag instead of killing the process, so that a long
// run can stop between poses and keep what it finished.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
  static bool requested();
  static void reset();
};

}  // namespace stiffmap::jobs
