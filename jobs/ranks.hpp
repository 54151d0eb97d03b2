#pragma once
// A run split over processes (MPI ranks, mpi/): rank 0 hands out units of work (grid lines of a
// map, design points of a study) to whichever rank asks next and writes every file; the other
// ranks compute what they are given and send it back as bytes. A single-process run has no
// Ranks object at all. The interface lives here so that jobs/ does not depend on MPI.
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace stiffmap::jobs {

class Ranks {
 public:
  virtual ~Ranks() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  bool root() const { return rank() == 0; }

  // Once per process, after every check of the input and before any output is touched: every
  // rank reports `failure` (empty when its checks passed). True when all passed; on rank 0,
  // `failures` then names the ranks that refused and why.
  virtual bool start(const std::string& failure, std::string& failures) = 0;

  // Rank 0: hands out `todo` in order, one unit a request; deliver(unit, bytes) runs on a service
  // thread for each unit another rank sends back. `stop` is asked before each hand-out.
  virtual void serve(std::vector<std::size_t> todo,
                     std::function<void(std::size_t, std::string&&)> deliver,
                     std::function<bool()> stop) = 0;
  // Any rank, any thread: the next unit to compute, or none (all handed out, or stopped).
  virtual std::optional<std::size_t> take() = 0;
  // A rank other than 0: the result of a unit it took.
  virtual void send(std::size_t unit, const std::string& bytes) = 0;
  // Rank 0: true once a rank failed (no more units are handed out).
  virtual bool failed() const = 0;
  // This rank's part of the work is over. Another rank reports its failure (empty if none) to
  // rank 0; rank 0 waits until every rank has reported and returns their failures, one line each
  // ("rank R: message"), empty when none failed.
  virtual std::string finish(const std::string& failure) = 0;
};

}  // namespace stiffmap::jobs
