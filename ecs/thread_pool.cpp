// ThreadPool: one queue under one mutex. Tasks here are coarse (whole systems or
// chunks of thousands of entities), so a lock per task costs nothing measurable.
#include "ecs/thread_pool.hpp"

#include <exception>
#include <memory>

namespace simhuman::ecs {

ThreadPool::ThreadPool(unsigned threads) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  workers_.reserve(threads - 1);
  for (unsigned i = 1; i < threads; ++i) workers_.emplace_back([this] { worker_loop(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  for (auto& t : workers_) t.join();
}

void ThreadPool::submit(Task task) {
  {
    std::lock_guard lock(mutex_);
    queue_.push_back(std::move(task));
  }
  cv_.notify_all();
}

void ThreadPool::notify() {
  { std::lock_guard lock(mutex_); }  // orders the caller's state change before the wake-up
  cv_.notify_all();
}

bool ThreadPool::run_one(std::unique_lock<std::mutex>& lock) {
  if (queue_.empty()) return false;
  Task t = std::move(queue_.front());
  queue_.pop_front();
  lock.unlock();
  t();
  lock.lock();
  return true;
}

void ThreadPool::help_until(const std::function<bool()>& done) {
  std::unique_lock lock(mutex_);
  while (!done()) {
    if (!run_one(lock)) cv_.wait(lock);
  }
}

void ThreadPool::worker_loop() {
  std::unique_lock lock(mutex_);
  while (true) {
    if (run_one(lock)) continue;
    if (stop_) return;
    cv_.wait(lock);
  }
}

void ThreadPool::parallel_for(std::size_t n, std::size_t grain,
                              const std::function<void(std::size_t, std::size_t)>& fn) {
  if (n == 0) return;
  grain = std::max<std::size_t>(1, grain);
  const std::size_t chunks = (n + grain - 1) / grain;
  if (chunks == 1 || workers_.empty()) {
    fn(0, n);
    return;
  }
  // Shared so a helper task that starts after the loop has finished still sees
  // valid state; it then finds no chunk left and never touches fn.
  struct Job {
    std::atomic<std::size_t> next{0};
    std::atomic<std::size_t> finished{0};
    std::exception_ptr error;
    std::mutex error_mutex;
  };
  auto job = std::make_shared<Job>();
  auto work = [this, job, n, grain, chunks, &fn] {
    for (std::size_t c; (c = job->next.fetch_add(1)) < chunks;) {
      try {
        const std::size_t b = c * grain;
        fn(b, std::min(n, b + grain));
      } catch (...) {
        std::lock_guard lock(job->error_mutex);
        if (!job->error) job->error = std::current_exception();
      }
      if (job->finished.fetch_add(1) + 1 == chunks) notify();
    }
  };
  const std::size_t helpers = std::min<std::size_t>(workers_.size(), chunks - 1);
  for (std::size_t i = 0; i < helpers; ++i) submit(work);
  work();
  help_until([&] { return job->finished.load() == chunks; });
  if (job->error) std::rethrow_exception(job->error);
}

}  // namespace simhuman::ecs
