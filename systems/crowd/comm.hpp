// How the processes of a distributed crowd talk (systems/crowd/distributed.hpp):
// a few collectives over byte buffers and numbers, which MPI implements
// (systems/crowd/mpi/mpi_comm.hpp) and SoloComm implements for one process. Every
// call is a collective: every process makes the same calls in the same order.
// An implementation that gives up (a process died or stopped answering) throws
// CommError naming the process and the call.
#pragma once
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace simhuman::crowd {

struct CommError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

using Bytes = std::vector<std::byte>;

class Comm {
 public:
  virtual ~Comm() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  /// out[r] goes to process r (out.size() == size(); out[rank()] is delivered to
  /// itself); returns what each process sent this one, by process. `what` names
  /// the call in errors.
  std::vector<Bytes> exchange(const std::vector<Bytes>& out, const char* what) { return exchange_among(out, what, {}); }
  /// The same among `peers` only (ascending, this process not among them; empty:
  /// every process): messages go to and come from them alone, the others' out
  /// entries must be empty and their in entries stay so. Every process must name
  /// the others that name it (a symmetric relation, such as regions' nearness).
  virtual std::vector<Bytes> exchange_among(const std::vector<Bytes>& out, const char* what,
                                            std::span<const int> peers) = 0;
  /// Every process's bytes on every process, by process.
  virtual std::vector<Bytes> all_gather(std::span<const std::byte> mine, const char* what) = 0;
  /// Element-wise sums and maxima over the processes, in place. By default
  /// through all_gather (every process sends its values to every other).
  virtual void sum(std::span<std::uint64_t> v, const char* what);
  virtual void max(std::span<double> v, const char* what);
};

/// Seconds as a message gives them ("0.3", "120").
std::string seconds_text(double s);

/// One process: every collective returns what it was given.
class SoloComm final : public Comm {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  std::vector<Bytes> exchange_among(const std::vector<Bytes>& out, const char*, std::span<const int>) override {
    return out;
  }
  std::vector<Bytes> all_gather(std::span<const std::byte> mine, const char*) override {
    return {Bytes(mine.begin(), mine.end())};
  }
  void sum(std::span<std::uint64_t>, const char*) override {}
  void max(std::span<double>, const char*) override {}
};

}  // namespace simhuman::crowd
