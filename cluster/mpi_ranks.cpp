#include "cluster/mpi_ranks.hpp"

#include <mpi.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace stiffmap::cluster {
namespace {

enum Tag : int { kReady = 11, kGo, kRequest, kUnit, kResult, kDone, kFinal };

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "PMI_RANK"})
    if (std::getenv(v)) return true;
  return false;
}

int count_of(const MPI_Status& st) {
  int n = 0;
  MPI_Get_count(&st, MPI_CHAR, &n);
  return n;
}

}  // namespace

struct MpiRanks::Impl {
  std::mutex mpi;  // every MPI call
  std::mutex queue;
  std::vector<std::size_t> todo;
  std::size_t next = 0;
  std::function<void(std::size_t, std::string&&)> deliver;
  std::function<bool()> stop;
  std::thread server;
  std::atomic<bool> failed{false};
  std::string failures;  // rank 0: "rank R: message" lines
  bool started = false, served = false, finished = false, exhausted = false;
  int taken = 0;

  void recv_text(int source, int tag, std::string& out) {
    MPI_Status st;
    MPI_Probe(source, tag, MPI_COMM_WORLD, &st);
    out.resize(static_cast<std::size_t>(count_of(st)));
    MPI_Recv(out.data(), static_cast<int>(out.size()), MPI_CHAR, st.MPI_SOURCE, tag, MPI_COMM_WORLD,
             MPI_STATUS_IGNORE);
  }

  std::optional<std::size_t> hand_out() {
    std::lock_guard lock(queue);
    if (failed || next >= todo.size() || (stop && stop())) return std::nullopt;
    return todo[next++];
  }

  void fail(const std::string& text) {
    std::lock_guard lock(queue);
    failures += text + "\n";
    failed = true;
  }

  // Rank 0's service loop: until every other rank has reported the end of its work.
  void serve_loop(int workers) {
    std::string bytes;
    while (workers > 0) {
      int flag = 0;
      MPI_Status st;
      {
        std::lock_guard lock(mpi);
        MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
        if (flag && st.MPI_TAG == kRequest) {
          MPI_Recv(nullptr, 0, MPI_CHAR, st.MPI_SOURCE, kRequest, MPI_COMM_WORLD,
                   MPI_STATUS_IGNORE);
          const std::optional<std::size_t> u = hand_out();
          const long long unit = u ? static_cast<long long>(*u) : -1;
          MPI_Send(&unit, 1, MPI_LONG_LONG, st.MPI_SOURCE, kUnit, MPI_COMM_WORLD);
          continue;
        }
        if (flag) {
          bytes.resize(static_cast<std::size_t>(count_of(st)));
          MPI_Recv(bytes.data(), static_cast<int>(bytes.size()), MPI_CHAR, st.MPI_SOURCE,
                   st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        }
      }
      if (!flag) {
        // OpenMPI's blocking receive spins; a short sleep leaves the core to the computing threads.
        std::this_thread::sleep_for(std::chrono::microseconds(200));
        continue;
      }
      const std::string from = "rank " + std::to_string(st.MPI_SOURCE);
      if (st.MPI_TAG == kDone) {
        if (!bytes.empty()) fail(from + ": " + bytes);
        --workers;
      } else if (st.MPI_TAG == kResult) {
        try {
          if (bytes.size() < sizeof(std::uint64_t))
            throw std::runtime_error("a result of " + std::to_string(bytes.size()) + " bytes");
          std::uint64_t unit;
          std::memcpy(&unit, bytes.data(), sizeof unit);
          if (deliver) deliver(static_cast<std::size_t>(unit), bytes.substr(sizeof unit));
        } catch (const std::exception& e) {
          fail(from + ": " + e.what());
        }
      }
    }
  }
};

std::unique_ptr<MpiRanks> launch(int& argc, char**& argv) {
  if (!launched_by_mpi()) return nullptr;
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_SERIALIZED, &provided);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (provided < MPI_THREAD_SERIALIZED) {
    MPI_Finalize();
    throw std::runtime_error(
        "this MPI library does not allow MPI calls from several threads (MPI_THREAD_SERIALIZED)");
  }
  if (size == 1) {
    MPI_Finalize();
    return nullptr;
  }
  return std::make_unique<MpiRanks>(rank, size);
}

MpiRanks::MpiRanks(int rank, int size)
    : impl_(std::make_unique<Impl>()), rank_(rank), size_(size) {}

MpiRanks::~MpiRanks() {
  if (impl_->server.joinable()) impl_->server.join();
}

bool MpiRanks::start(const std::string& failure, std::string& failures) {
  Impl& m = *impl_;
  m.started = true;
  std::lock_guard lock(m.mpi);
  if (rank_ != 0) {
    MPI_Send(failure.data(), static_cast<int>(failure.size()), MPI_CHAR, 0, kReady, MPI_COMM_WORLD);
    char go = 0;
    MPI_Recv(&go, 1, MPI_CHAR, 0, kGo, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    return go != 0;
  }
  failures.clear();
  std::string text;
  for (int r = 1; r < size_; ++r) {
    m.recv_text(r, kReady, text);
    if (!text.empty()) failures += "rank " + std::to_string(r) + ": " + text + "\n";
  }
  const char go = failure.empty() && failures.empty() ? 1 : 0;
  for (int r = 1; r < size_; ++r) MPI_Send(&go, 1, MPI_CHAR, r, kGo, MPI_COMM_WORLD);
  return go != 0;
}

void MpiRanks::serve(std::vector<std::size_t> todo,
                     std::function<void(std::size_t, std::string&&)> deliver,
                     std::function<bool()> stop) {
  Impl& m = *impl_;
  if (rank_ != 0 || m.served) throw std::logic_error("MpiRanks::serve: rank 0, once");
  m.todo = std::move(todo);
  m.deliver = std::move(deliver);
  m.stop = std::move(stop);
  m.served = true;
  m.server = std::thread([this] { impl_->serve_loop(size_ - 1); });
}

std::optional<std::size_t> MpiRanks::take() {
  Impl& m = *impl_;
  // Fault injection for the tests (tests/cluster): this rank fails on its second unit.
  if (const char* f = std::getenv("STIFFMAP_TEST_FAIL_RANK");
      f && std::atoi(f) == rank_ && m.taken++ > 0)
    throw std::runtime_error("failure injected by STIFFMAP_TEST_FAIL_RANK");
  if (rank_ == 0) return m.hand_out();
  std::lock_guard lock(m.mpi);
  if (m.exhausted) return std::nullopt;
  MPI_Send(nullptr, 0, MPI_CHAR, 0, kRequest, MPI_COMM_WORLD);
  long long unit = -1;
  MPI_Recv(&unit, 1, MPI_LONG_LONG, 0, kUnit, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  if (unit < 0) {
    m.exhausted = true;
    return std::nullopt;
  }
  return static_cast<std::size_t>(unit);
}

void MpiRanks::send(std::size_t unit, const std::string& bytes) {
  std::string message(sizeof(std::uint64_t), '\0');
  const auto u = static_cast<std::uint64_t>(unit);
  std::memcpy(message.data(), &u, sizeof u);
  message += bytes;
  std::lock_guard lock(impl_->mpi);
  MPI_Send(message.data(), static_cast<int>(message.size()), MPI_CHAR, 0, kResult, MPI_COMM_WORLD);
}

bool MpiRanks::failed() const { return impl_->failed; }

std::string MpiRanks::finish(const std::string& failure) {
  Impl& m = *impl_;
  if (m.finished) return {};
  m.finished = true;
  if (rank_ != 0) {
    std::lock_guard lock(m.mpi);
    MPI_Send(failure.data(), static_cast<int>(failure.size()), MPI_CHAR, 0, kDone, MPI_COMM_WORLD);
    return {};
  }
  if (m.served)
    m.server.join();
  else
    m.serve_loop(size_ - 1);
  std::lock_guard lock(m.queue);
  std::string f = m.failures;
  if (!f.empty() && f.back() == '\n') f.pop_back();
  return f;
}

int MpiRanks::end(int status, const std::string& failure) {
  Impl& m = *impl_;
  const std::string why =
      status == 0 ? std::string()
                  : (failure.empty() ? "exit status " + std::to_string(status) : failure);
  std::string failures;
  if (!m.started) start(why, failures);
  if (!m.finished) finish(why);
  int final_status = status;
  {
    std::lock_guard lock(m.mpi);
    if (rank_ == 0) {
      for (int r = 1; r < size_; ++r) MPI_Send(&status, 1, MPI_INT, r, kFinal, MPI_COMM_WORLD);
    } else {
      MPI_Recv(&final_status, 1, MPI_INT, 0, kFinal, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    }
  }
  if (m.server.joinable()) m.server.join();
  MPI_Finalize();
  return final_status;
}

}  // namespace stiffmap::cluster
