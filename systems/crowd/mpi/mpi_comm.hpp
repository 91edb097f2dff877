// MPI's implementation of the distributed crowd's Comm (systems/crowd/comm.hpp):
// OpenMPI from Debian (libopenmpi-dev), run under `mpirun`. Every call is made of
// non-blocking point-to-point messages waited on with a deadline, so a process
// that died or hangs is found by name: the call throws CommError naming the
// processes that did not answer within the timeout, and the caller can stop the
// whole job (abort()) instead of waiting for ever.
//
//   crowd::MpiComm comm(&argc, &argv, {.timeout_s = 120});
//   crowd::DistributedCrowd crowd(scene, comm, {});
//
// Messages per call: one to every other process, its size found by probing
// (O(P²) in all: fine for the tens of processes this runs on; a tree would
// replace the reductions beyond that).
#pragma once
#include "systems/crowd/comm.hpp"

namespace simhuman::crowd {

struct MpiOptions {
  /// s a call waits for the others before it gives up (the first call at least
  /// 300 s: it also waits for them to build their share of the crowd).
  double timeout_s = 120;
};

class MpiComm final : public Comm {
 public:
  /// Initialises MPI (threads serialised: one thread calls at a time, whichever
  /// runs crowd.halo) unless it already is; finalises on destruction if it did.
  /// Throws CommError when MPI cannot start.
  MpiComm(int* argc, char*** argv, const MpiOptions& options = {});
  ~MpiComm() override;
  MpiComm(const MpiComm&) = delete;
  MpiComm& operator=(const MpiComm&) = delete;

  int rank() const override { return rank_; }
  int size() const override { return size_; }
  std::vector<Bytes> exchange_among(const std::vector<Bytes>& out, const char* what,
                                    std::span<const int> peers) override;
  std::vector<Bytes> all_gather(std::span<const std::byte> mine, const char* what) override;

  /// Ends every process of the job (MPI_Abort) with this exit code.
  [[noreturn]] void abort(int code);
  /// Whether this process was started by mpirun (OpenMPI's or a PMI launcher's
  /// environment), so a program can go distributed only then.
  static bool launched();

 private:
  int rank_ = 0, size_ = 1;
  bool owns_ = false;
  bool first_ = true;
  MpiOptions options_;
};

}  // namespace simhuman::crowd
