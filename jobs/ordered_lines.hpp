#pragma once
// Grid lines finished out of order on several threads, handed on in grid order: what makes a
// streamed file the same whatever the thread count, and a prefix of whole lines survive any stop.
// Memory is bounded twice: at most `max_pending` finished lines wait, and a line is begun only
// while the lines held (being computed, waiting or pending) stay within `max_bytes`, unless it is
// the next to be written or nothing else is held. So at most max_bytes plus one line is held.
#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <map>
#include <mutex>

#include "jobs/runner.hpp"

namespace stiffmap::jobs {

// The bytes of lines a map or budget holds at once besides the next to write (docs/reliability.md).
inline constexpr std::size_t kMaxHeldLineBytes = std::size_t{64} << 20;

template <class Line>
class OrderedLines {
 public:
  // `write(iy, line)` is called for line `first`, then first + 1, … under the lock; `bytes(line)`
  // is the memory a finished line holds.
  OrderedLines(std::size_t first, std::size_t max_pending, std::size_t max_bytes,
               std::function<std::size_t(const Line&)> bytes,
               std::function<void(std::size_t, Line&)> write)
      : next_(first),
        max_pending_(max_pending),
        max_bytes_(max_bytes),
        bytes_(std::move(bytes)),
        write_(std::move(write)) {}

  // Before line iy is computed: waits until `estimate` more bytes fit (see above); false when the
  // step context says stop while waiting.
  bool begin(std::size_t iy, std::size_t estimate, StepContext& step) {
    std::unique_lock lock(mutex_);
    while (iy != next_ && held_ > 0 && held_ + estimate > max_bytes_) {
      if (!step.proceed()) return false;
      written_.wait_for(lock, std::chrono::milliseconds(50));
    }
    hold(iy, estimate);
    return true;
  }

  // Hands on line iy; false when the step context says stop while waiting (the line is lost).
  bool put(std::size_t iy, Line line, StepContext& step) {
    std::unique_lock lock(mutex_);
    hold(iy, bytes_(line));
    while (iy != next_ && pending_.size() >= max_pending_) {
      if (!step.proceed()) {
        release(iy);
        return false;
      }
      written_.wait_for(lock, std::chrono::milliseconds(50));
    }
    pending_.emplace(iy, std::move(line));
    flush();
    written_.notify_all();
    return true;
  }

  // Hands on line iy without waiting, however many lines are pending (lines that another rank
  // computed: the thread receiving them must not block). Their memory is the ranks' bound: each
  // computing thread holds one line.
  void put_now(std::size_t iy, Line line) {
    std::unique_lock lock(mutex_);
    hold(iy, bytes_(line));
    pending_.emplace(iy, std::move(line));
    flush();
    written_.notify_all();
  }

  // A line begun but not finished (a stop): its bytes are no longer held.
  void abandon(std::size_t iy) {
    std::unique_lock lock(mutex_);
    release(iy);
    written_.notify_all();
  }

  // Lines before it are written. After the run, lines past a gap are dropped.
  std::size_t next() const { return next_; }
  void drop_pending() {
    pending_.clear();
    held_by_.clear();
    held_ = 0;
  }
  // The most bytes held at once so far.
  std::size_t peak_bytes() const { return peak_; }

 private:
  void flush() {
    while (!pending_.empty() && pending_.begin()->first == next_) {
      write_(next_, pending_.begin()->second);
      pending_.erase(pending_.begin());
      release(next_);
      ++next_;
    }
  }
  void hold(std::size_t iy, std::size_t bytes) {
    release(iy);
    held_by_[iy] = bytes;
    held_ += bytes;
    peak_ = std::max(peak_, held_);
  }
  void release(std::size_t iy) {
    const auto it = held_by_.find(iy);
    if (it == held_by_.end()) return;
    held_ -= it->second;
    held_by_.erase(it);
  }

  std::mutex mutex_;
  std::condition_variable written_;
  std::map<std::size_t, Line> pending_;
  std::map<std::size_t, std::size_t> held_by_;
  std::size_t held_ = 0, peak_ = 0;
  std::size_t next_;
  std::size_t max_pending_, max_bytes_;
  std::function<std::size_t(const Line&)> bytes_;
  std::function<void(std::size_t, Line&)> write_;
};

}  // namespace stiffmap::jobs
