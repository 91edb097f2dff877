// MPI's implementation of the distributed crowd's Comm (see mpi_comm.hpp).
#include "systems/crowd/mpi/mpi_comm.hpp"

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

namespace simhuman::crowd {

namespace {

constexpr int kDataTag = 7102;
constexpr double kFirstCallTimeout = 300;  // s

}  // namespace

bool MpiComm::launched() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE", "MPI_LOCALNRANKS"})
    if (std::getenv(v) != nullptr) return true;
  return false;
}

MpiComm::MpiComm(int* argc, char*** argv, const MpiOptions& options) : options_(options) {
  int started = 0;
  MPI_Initialized(&started);
  if (!started) {
    int provided = 0;
    if (MPI_Init_thread(argc, argv, MPI_THREAD_SERIALIZED, &provided) != MPI_SUCCESS)
      throw CommError("MPI_Init_thread failed");
    owns_ = true;
    if (provided < MPI_THREAD_SERIALIZED) {
      MPI_Finalize();
      throw CommError("this MPI gives no serialised threads (provided level " + std::to_string(provided) + ")");
    }
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiComm::~MpiComm() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (owns_ && !finalized) MPI_Finalize();
}

void MpiComm::abort(int code) {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);
}

std::vector<Bytes> MpiComm::exchange_among(const std::vector<Bytes>& out, const char* what,
                                           std::span<const int> peers) {
  const auto n = static_cast<std::size_t>(size_);
  if (out.size() != n)
    throw CommError(std::string(what) + ": " + std::to_string(out.size()) + " buffers for " + std::to_string(n) +
                    " processes");
  std::vector<char> peer(n, peers.empty() ? 1 : 0);
  for (const int r : peers) peer.at(static_cast<std::size_t>(r)) = 1;
  peer[static_cast<std::size_t>(rank_)] = 0;
  std::vector<Bytes> in(n);
  in[static_cast<std::size_t>(rank_)] = out[static_cast<std::size_t>(rank_)];
  // One message to every other process (empty ones too: the receiver counts on
  // one from each); the receiver learns each one's size by probing for it.
  std::vector<MPI_Request> sends;
  for (int r = 0; r < size_; ++r) {
    if (!peer[static_cast<std::size_t>(r)]) continue;
    const Bytes& b = out[static_cast<std::size_t>(r)];
    if (b.size() > static_cast<std::size_t>(INT_MAX))
      throw CommError(std::string(what) + ": " + std::to_string(b.size()) + " bytes for process " + std::to_string(r) +
                      ", more than one message holds");
    sends.emplace_back();
    MPI_Isend(b.data(), static_cast<int>(b.size()), MPI_BYTE, r, kDataTag, MPI_COMM_WORLD, &sends.back());
  }
  std::vector<char> received(n, 1);
  std::size_t left = 0;
  for (std::size_t r = 0; r < n; ++r)
    if (peer[r]) {
      received[r] = 0;
      ++left;
    }
  // The first call also waits for the others to finish building their share (the
  // scene, the bodies, the navigation mesh), which takes longer than a tick.
  const double timeout = first_ ? std::max(options_.timeout_s, kFirstCallTimeout) : options_.timeout_s;
  first_ = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
  const auto spin_until = std::chrono::steady_clock::now() + std::chrono::microseconds(500);
  bool sent = false;
  while (left > 0 || !sent) {
    bool progress = false;
    for (int r = 0; r < size_ && left > 0; ++r) {
      const auto k = static_cast<std::size_t>(r);
      if (received[k]) continue;
      int found = 0;
      MPI_Message msg;
      MPI_Status st;
      MPI_Improbe(r, kDataTag, MPI_COMM_WORLD, &found, &msg, &st);
      if (!found) continue;
      int count = 0;
      MPI_Get_count(&st, MPI_BYTE, &count);
      in[k].resize(static_cast<std::size_t>(count));
      MPI_Mrecv(in[k].data(), count, MPI_BYTE, &msg, MPI_STATUS_IGNORE);
      received[k] = 1;
      --left;
      progress = true;
    }
    if (!sent) {
      int done = 0;
      MPI_Testall(static_cast<int>(sends.size()), sends.data(), &done, MPI_STATUSES_IGNORE);
      sent = done != 0;
    }
    if (left == 0 && sent) break;
    const auto now = std::chrono::steady_clock::now();
    if (now > deadline) {
      std::string missing;
      for (int r = 0; r < size_; ++r)
        if (!received[static_cast<std::size_t>(r)]) missing += (missing.empty() ? " " : ", ") + std::to_string(r);
      throw CommError("process " + std::to_string(rank_) + ": no answer from process" +
                      (missing.empty() ? std::string(" (its receipt of this one's messages)") : missing) + " within " +
                      seconds_text(timeout) + " s in " + what + ": it died or hangs");
    }
    // Spin briefly, then sleep: on an oversubscribed machine a waiting process
    // must not take the core from one still computing.
    // The longer it has waited, the longer it sleeps (up to half a millisecond):
    // the others may be drawing a frame or writing a checkpoint.
    if (progress || now < spin_until)
      std::this_thread::yield();
    else
      std::this_thread::sleep_for(now < spin_until + std::chrono::milliseconds(5) ? std::chrono::microseconds(20)
                                                                                  : std::chrono::microseconds(500));
  }
  return in;
}

std::vector<Bytes> MpiComm::all_gather(std::span<const std::byte> mine, const char* what) {
  const std::vector<Bytes> out(static_cast<std::size_t>(size_), Bytes(mine.begin(), mine.end()));
  return exchange(out, what);
}

}  // namespace simhuman::crowd
