// A distributed crowd's processes as threads of one program (Comm, comm.hpp): N
// endpoints that pass their messages through shared mailboxes. It runs the same
// decomposition, halos and migrations as MPI without launching processes, for
// tests (under ThreadSanitizer too) and for trying a decomposition on one machine.
//
//   crowd::ThreadCommGroup group(3);
//   std::vector<std::thread> ranks;
//   for (int r = 0; r < 3; ++r)
//     ranks.emplace_back([&, r] { crowd::DistributedCrowd c(scene, group.at(r)); c.run_for(10); });
//
// Each pair of endpoints keeps its messages in order (a queue per sender and
// receiver), so collectives match up as they would over MPI. A call that waits
// longer than the timeout throws CommError naming the endpoints it waited for.
#pragma once
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <vector>

#include "systems/crowd/comm.hpp"

namespace simhuman::crowd {

class ThreadCommGroup {
 public:
  explicit ThreadCommGroup(int size, double timeout_s = 60);
  ~ThreadCommGroup();
  ThreadCommGroup(const ThreadCommGroup&) = delete;
  ThreadCommGroup& operator=(const ThreadCommGroup&) = delete;
  int size() const { return static_cast<int>(endpoints_.size()); }
  /// Endpoint `rank` (0 .. size − 1; throws std::out_of_range otherwise).
  Comm& at(int rank);

 private:
  struct Shared {
    std::mutex mutex;
    std::condition_variable changed;
    std::vector<std::deque<Bytes>> box;  ///< [from * size + to]
    double timeout_s = 60;
  };
  class Endpoint;
  std::shared_ptr<Shared> shared_;
  std::vector<std::unique_ptr<Endpoint>> endpoints_;
};

}  // namespace simhuman::crowd
