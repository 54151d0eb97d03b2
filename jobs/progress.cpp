#include "jobs/progress.hpp"

#include <unistd.h>

#include <csignal>
#include <string>

namespace stiffmap::jobs {
namespace {

volatile std::sig_atomic_t g_signal = 0;

extern "C" void on_signal(int sig) { g_signal = sig; }

std::string duration(double s) {
  char buf[32];
  if (s < 60)
    std::snprintf(buf, sizeof buf, "%.0f s", s);
  else if (s < 3600)
    std::snprintf(buf, sizeof buf, "%d min %02d s", static_cast<int>(s) / 60,
                  static_cast<int>(s) % 60);
  else
    std::snprintf(buf, sizeof buf, "%.1f h", s / 3600);
  return buf;
}

struct sigaction g_old_int, g_old_term;
int g_depth = 0;  // nested guards (a study runs maps) share the first guard's handlers and flag

}  // namespace

Progress::Progress(std::size_t total, std::string what, std::FILE* out)
    : total_(total),
      what_(std::move(what)),
      out_(out),
      tty_(out != nullptr && ::isatty(::fileno(out))),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

void Progress::add(std::size_t n) {
  const std::size_t done = done_.fetch_add(n) + n;
  if (!out_) return;
  const auto now = std::chrono::steady_clock::now();
  const auto every = tty_ ? std::chrono::milliseconds(100) : std::chrono::milliseconds(5000);
  std::unique_lock lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock() || now - last_ < every) return;
  last_ = now;
  print(done, false);
}

void Progress::finish() {
  std::lock_guard lock(mutex_);
  if (finished_ || !out_) return;
  finished_ = true;
  print(done_.load(), true);
}

void Progress::print(std::size_t done, bool final) {
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0;
  const double frac = total_ ? static_cast<double>(done) / static_cast<double>(total_) : 1;
  const std::string eta =
      rate > 0 ? duration(static_cast<double>(total_ - done) / rate) : std::string("?");
  if (tty_) {
    constexpr int width = 30;
    const int filled = static_cast<int>(frac * width);
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.resize(width, '.');
    std::fprintf(out_, "\r%s [%s] %zu/%zu %5.1f%%  %.0f/s  ETA %s   ", what_.c_str(), bar.c_str(),
                 done, total_, 100 * frac, rate, eta.c_str());
    if (final) std::fprintf(out_, "\n");
  } else {
    const std::string tail = !final           ? "ETA " + eta
                             : done == total_ ? "done in " + duration(elapsed)
                                              : "stopped after " + duration(elapsed);
    std::fprintf(out_, "%s: %zu/%zu (%.1f%%), %.0f/s, %s\n", what_.c_str(), done, total_,
                 100 * frac, rate, tail.c_str());
  }
  std::fflush(out_);
}

InterruptGuard::InterruptGuard() {
  if (g_depth++ > 0) return;
  g_signal = 0;
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &g_old_int);
  sigaction(SIGTERM, &sa, &g_old_term);
}

InterruptGuard::~InterruptGuard() {
  if (--g_depth > 0) return;
  sigaction(SIGINT, &g_old_int, nullptr);
  sigaction(SIGTERM, &g_old_term, nullptr);
}

bool InterruptGuard::requested() { return g_signal != 0; }
void InterruptGuard::reset() { g_signal = 0; }

}  // namespace stiffmap::jobs
