// A distributed crowd's processes as threads (see thread_comm.hpp).
#include "systems/crowd/thread_comm.hpp"

#include <chrono>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

namespace simhuman::crowd {

class ThreadCommGroup::Endpoint final : public Comm {
 public:
  Endpoint(std::shared_ptr<Shared> s, int rank, int size) : s_(std::move(s)), rank_(rank), size_(size) {}
  int rank() const override { return rank_; }
  int size() const override { return size_; }

  std::vector<Bytes> exchange_among(const std::vector<Bytes>& out, const char* what,
                                    std::span<const int> peers) override {
    const auto n = static_cast<std::size_t>(size_), me = static_cast<std::size_t>(rank_);
    if (out.size() != n)
      throw CommError(std::string(what) + ": " + std::to_string(out.size()) + " buffers for " + std::to_string(n) +
                      " endpoints");
    std::vector<char> peer(n, peers.empty() ? 1 : 0);
    for (const int r : peers) peer.at(static_cast<std::size_t>(r)) = 1;
    peer[me] = 0;
    std::vector<Bytes> in(n);
    in[me] = out[me];
    std::unique_lock lock(s_->mutex);
    for (std::size_t to = 0; to < n; ++to)
      if (peer[to]) s_->box[me * n + to].push_back(out[to]);
    s_->changed.notify_all();
    auto all_here = [&] {
      for (std::size_t from = 0; from < n; ++from)
        if (peer[from] && s_->box[from * n + me].empty()) return false;
      return true;
    };
    if (!s_->changed.wait_for(lock, std::chrono::duration<double>(s_->timeout_s), all_here)) {
      std::string missing;
      for (std::size_t from = 0; from < n; ++from)
        if (from != me && s_->box[from * n + me].empty())
          missing += (missing.empty() ? " " : ", ") + std::to_string(from);
      throw CommError("endpoint " + std::to_string(rank_) + ": no answer from endpoint" + missing + " within " +
                      seconds_text(s_->timeout_s) + " s in " + what + ": it died or hangs");
    }
    for (std::size_t from = 0; from < n; ++from) {
      if (!peer[from]) continue;
      std::deque<Bytes>& q = s_->box[from * n + me];
      in[from] = std::move(q.front());
      q.pop_front();
    }
    return in;
  }

  std::vector<Bytes> all_gather(std::span<const std::byte> mine, const char* what) override {
    return exchange(std::vector<Bytes>(static_cast<std::size_t>(size_), Bytes(mine.begin(), mine.end())), what);
  }

 private:
  std::shared_ptr<Shared> s_;
  int rank_, size_;
};

ThreadCommGroup::ThreadCommGroup(int size, double timeout_s) : shared_(std::make_shared<Shared>()) {
  if (size < 1 || size > 1024)
    throw std::invalid_argument("ThreadCommGroup: expected 1..1024 endpoints, got " + std::to_string(size));
  if (!(timeout_s > 0)) throw std::invalid_argument("ThreadCommGroup: expected a positive timeout");
  shared_->box.resize(static_cast<std::size_t>(size) * static_cast<std::size_t>(size));
  shared_->timeout_s = timeout_s;
  for (int r = 0; r < size; ++r) endpoints_.push_back(std::make_unique<Endpoint>(shared_, r, size));
}

ThreadCommGroup::~ThreadCommGroup() = default;

Comm& ThreadCommGroup::at(int rank) {
  if (rank < 0 || rank >= size())
    throw std::out_of_range("ThreadCommGroup: endpoint " + std::to_string(rank) + " of " + std::to_string(size()));
  return *endpoints_[static_cast<std::size_t>(rank)];
}

}  // namespace simhuman::crowd
