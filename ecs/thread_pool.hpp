// A small work-sharing thread pool. The thread that waits for work always helps
// run it, so nested use (a system running on a worker that calls parallel_for) can
// never deadlock, and a pool of size 1 runs everything on the caller, in order.
#pragma once
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace simhuman::ecs {

class ThreadPool {
 public:
  using Task = std::function<void()>;

  /// A pool of `threads` participants: the caller plus threads-1 workers.
  /// 0 means std::thread::hardware_concurrency().
  explicit ThreadPool(unsigned threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  /// Participants, including the calling thread.
  unsigned size() const { return static_cast<unsigned>(workers_.size()) + 1; }

  /// Queues a task for any participant.
  void submit(Task task);
  /// Runs queued tasks on this thread until done() is true. done() is re-checked
  /// after every task and after every notify().
  void help_until(const std::function<bool()>& done);
  /// Wakes threads in help_until so they re-check their condition.
  void notify();

  /// Calls fn(begin, end) over [0, n) in chunks of about `grain` items, spread over
  /// the pool; returns when every chunk has run. Chunks are disjoint, so fn may
  /// write per-item data without locks. The first exception thrown is rethrown.
  void parallel_for(std::size_t n, std::size_t grain, const std::function<void(std::size_t, std::size_t)>& fn);

 private:
  bool run_one(std::unique_lock<std::mutex>& lock);
  void worker_loop();

  std::vector<std::thread> workers_;
  std::deque<Task> queue_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
};

}  // namespace simhuman::ecs
