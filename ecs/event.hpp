// Typed event queues: one system (or user code) sends events of a type, others read
// them, without either knowing the other.
//
//   struct BallCaught { Entity ball, by; double time; };
//   scheduler.add_event<BallCaught>(world);                       // registers Events<BallCaught>
//   void catcher(EventWriter<BallCaught> out, ...) { out.send({ball, me, now}); }
//   void counter(EventReader<BallCaught> in, Res<Stats> s) { in.each([&](const BallCaught&) { ++s->catches; }); }
//
// Events<E> is a resource. Events live for two updates (the scheduler updates every
// registered queue at the start of each frame): a reader that runs every frame sees
// every event exactly once, whichever stage or fixed step sent it and whether it
// runs before or after the sender. Each reader keeps its own cursor (a system's
// EventReader keeps it in the system's local state), so readers never consume each
// other's events. A reader that falls more than two updates behind has missed the
// oldest (EventCursor::missed counts them).
//
// Order: events are read in the order they were sent. An EventWriter is one
// system's exclusive right to send (two writers of one type are ordered like any
// two systems that write the same resource), so the order is the same for any
// thread count. Sending is not thread-safe: a system that works in parallel
// collects what happened and sends after its parallel part.
#pragma once
#include <cstdint>
#include <utility>
#include <vector>

namespace simhuman::ecs {

template <typename E>
class Events {
 public:
  using value_type = E;
  /// Appends an event; returns its id (ids count up from 0 over the queue's life).
  std::uint64_t send(E e) {
    newer_.push_back(std::move(e));
    return next_id_++;
  }
  /// Drops the events of the update before the last one and starts a new update.
  void update() {
    older_ = std::move(newer_);
    newer_.clear();
    older_start_ = next_id_ - older_.size();
  }
  /// Drops every event (readers' cursors move past them).
  void clear() {
    older_.clear();
    newer_.clear();
    older_start_ = next_id_;
  }
  /// Events held now (sent during this update and the one before).
  std::size_t size() const { return older_.size() + newer_.size(); }
  bool empty() const { return size() == 0; }
  /// The id the next event will get.
  std::uint64_t next_id() const { return next_id_; }
  /// The id of the oldest event held.
  std::uint64_t oldest_id() const { return older_start_; }
  /// The event with that id; it must be held (oldest_id() <= id < next_id()).
  const E& at(std::uint64_t id) const {
    const std::uint64_t k = id - older_start_;
    return k < older_.size() ? older_[k] : newer_[k - older_.size()];
  }

 private:
  std::vector<E> older_, newer_;
  std::uint64_t older_start_ = 0;  // id of older_[0]
  std::uint64_t next_id_ = 0;
};

/// A reader's position in an Events<E> queue: the events it has not read yet.
template <typename E>
class EventCursor {
 public:
  /// Calls f(const E&) for every event sent since the last read, oldest first.
  template <typename F>
  void each(const Events<E>& q, F&& f) {
    if (next_ < q.oldest_id()) {
      missed_ += q.oldest_id() - next_;
      next_ = q.oldest_id();
    }
    for (; next_ < q.next_id(); ++next_) f(q.at(next_));
  }
  /// The unread events, copied, oldest first.
  std::vector<E> read(const Events<E>& q) {
    std::vector<E> out;
    each(q, [&](const E& e) { out.push_back(e); });
    return out;
  }
  /// Number of unread events.
  std::size_t unread(const Events<E>& q) const {
    const std::uint64_t from = next_ < q.oldest_id() ? q.oldest_id() : next_;
    return static_cast<std::size_t>(q.next_id() - from);
  }
  /// Events dropped before this cursor read them.
  std::uint64_t missed() const { return missed_; }

 private:
  std::uint64_t next_ = 0;
  std::uint64_t missed_ = 0;
};

}  // namespace simhuman::ecs
