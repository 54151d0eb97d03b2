#pragma once
// jobs::Ranks over MPI (Debian's OpenMPI; built only when CMake finds MPI): rank 0 serves units
// from a service thread that polls for requests, results and reports, so that its own threads
// compute too; the other ranks ask for a unit whenever a thread of theirs is free (dynamic load
// balancing). Every MPI call is made under one lock (MPI_THREAD_SERIALIZED).
#include <memory>
#include <string>

#include "jobs/ranks.hpp"

namespace stiffmap::cluster {

class MpiRanks;

// MPI started when the process was launched by mpirun or srun (their environment variables say
// so) and has more than one rank; null otherwise (no MPI call is made). Throws std::runtime_error
// when MPI cannot give the thread support needed.
std::unique_ptr<MpiRanks> launch(int& argc, char**& argv);

class MpiRanks final : public jobs::Ranks {
 public:
  MpiRanks(int rank, int size);
  ~MpiRanks() override;
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  bool start(const std::string& failure, std::string& failures) override;
  void serve(std::vector<std::size_t> todo, std::function<void(std::size_t, std::string&&)> deliver,
             std::function<bool()> stop) override;
  std::optional<std::size_t> take() override;
  void send(std::size_t unit, const std::string& bytes) override;
  bool failed() const override;
  std::string finish(const std::string& failure) override;

  // The end of the process, on every rank: a rank whose command did not reach start() (its input
  // refused, or a command only rank 0 runs) takes part in it here, with `failure` when its
  // status is not 0; then rank 0's exit status is sent to every rank, every rank returns it, and
  // MPI is finalized.
  int end(int status, const std::string& failure);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int rank_, size_;
};

}  // namespace stiffmap::cluster
