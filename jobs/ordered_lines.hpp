#pragma once
// Grid lines finished out of order on several threads, handed on in grid order: what makes a
// streamed file the same whatever the thread count, and a prefix of whole lines survive any stop.
// A thread far ahead of the next line to hand on waits (bounded memory).
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <map>
#include <mutex>

#include "jobs/runner.hpp"

namespace stiffmap::jobs {

template <class Line>
class OrderedLines {
 public:
  // `write(iy, line)` is called for line `first`, then first + 1, … under the lock.
  OrderedLines(std::size_t first, std::size_t max_pending,
               std::function<void(std::size_t, Line&)> write)
      : next_(first), max_pending_(max_pending), write_(std::move(write)) {}

  // Hands on line iy; false when the step context says stop while waiting (the line is lost).
  bool put(std::size_t iy, Line line, StepContext& step) {
    std::unique_lock lock(mutex_);
    while (iy != next_ && pending_.size() >= max_pending_) {
      if (!step.proceed()) return false;
      written_.wait_for(lock, std::chrono::milliseconds(50));
    }
    pending_.emplace(iy, std::move(line));
    flush();
    written_.notify_all();
    return true;
  }

  // Hands on line iy without waiting, however many lines are pending (lines that another rank
  // computed: the thread receiving them must not block).
  void put_now(std::size_t iy, Line line) {
    std::unique_lock lock(mutex_);
    pending_.emplace(iy, std::move(line));
    flush();
    written_.notify_all();
  }

  // Lines before it are written. After the run, lines past a gap are dropped.
  std::size_t next() const { return next_; }
  void drop_pending() { pending_.clear(); }

 private:
  void flush() {
    while (!pending_.empty() && pending_.begin()->first == next_) {
      write_(next_, pending_.begin()->second);
      pending_.erase(pending_.begin());
      ++next_;
    }
  }

  std::mutex mutex_;
  std::condition_variable written_;
  std::map<std::size_t, Line> pending_;
  std::size_t next_;
  std::size_t max_pending_;
  std::function<void(std::size_t, Line&)> write_;
};

}  // namespace stiffmap::jobs
