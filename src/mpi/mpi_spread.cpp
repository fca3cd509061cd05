// SPDX-License-Identifier: GPL-3.0-or-later
#include "mpi/mpi_spread.hpp"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <string>

#include <nlohmann/json.hpp>

#include "coseg/errors.hpp"
#include "coseg/outputs.hpp"

namespace coseg::mpi {
MpiSpread::MpiSpread() {
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks_);
}

void MpiSpread::barrier() const {
  const auto t0 = std::chrono::steady_clock::now();
  MPI_Barrier(MPI_COMM_WORLD);
  Traffic& t = traffic_[ShareTopic::current()];
  t.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ++t.calls;
}

void MpiSpread::share(const std::vector<int>& owners, std::vector<std::string>& perShape) const {
  const auto t0 = std::chrono::steady_clock::now();
  const size_t n = perShape.size();
  if (owners.size() != n)
    throw InvalidInput("share: " + std::to_string(owners.size()) + " owners for " + std::to_string(n) + " shapes");
  // Every shape's size, from its owner (the others add 0).
  std::vector<std::int64_t> size(n, 0);
  for (size_t s = 0; s < n; ++s)
    if (owners[s] == rank_) size[s] = static_cast<std::int64_t>(perShape[s].size());
  MPI_Allreduce(MPI_IN_PLACE, size.data(), static_cast<int>(n), MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD);
  // Each rank's entries back to back, in shape order.
  std::vector<std::int64_t> total(static_cast<size_t>(ranks_), 0);
  for (size_t s = 0; s < n; ++s) total[static_cast<size_t>(owners[s])] += size[s];
  std::string mine;
  mine.reserve(static_cast<size_t>(total[static_cast<size_t>(rank_)]));
  for (size_t s = 0; s < n; ++s)
    if (owners[s] == rank_) mine += perShape[s];
  std::vector<std::string> all(static_cast<size_t>(ranks_));
  for (int r = 0; r < ranks_; ++r) all[static_cast<size_t>(r)].resize(static_cast<size_t>(total[static_cast<size_t>(r)]));
  const std::int64_t longest = *std::max_element(total.begin(), total.end());
  std::vector<int> counts(static_cast<size_t>(ranks_)), offsets(static_cast<size_t>(ranks_));
  // Rounds of at most `step` bytes per rank, so that the counts and their
  // sum stay within MPI's int.
  const std::int64_t step = std::max<std::int64_t>(1, (std::int64_t(1) << 31) / ranks_ - 1);
  std::string chunk;
  for (std::int64_t at = 0; at < longest; at += step) {
    int sum = 0;
    for (int r = 0; r < ranks_; ++r) {
      const std::int64_t left = std::max<std::int64_t>(0, total[static_cast<size_t>(r)] - at);
      counts[static_cast<size_t>(r)] = static_cast<int>(std::min(step, left));
      offsets[static_cast<size_t>(r)] = sum;
      sum += counts[static_cast<size_t>(r)];
    }
    chunk.resize(static_cast<size_t>(sum));
    MPI_Allgatherv(mine.data() + std::min<std::int64_t>(at, static_cast<std::int64_t>(mine.size())),
                   counts[static_cast<size_t>(rank_)], MPI_BYTE, chunk.data(), counts.data(), offsets.data(), MPI_BYTE,
                   MPI_COMM_WORLD);
    for (int r = 0; r < ranks_; ++r)
      std::copy_n(chunk.data() + offsets[static_cast<size_t>(r)], counts[static_cast<size_t>(r)],
                  all[static_cast<size_t>(r)].data() + at);
  }
  Traffic& traffic = traffic_[ShareTopic::current()];
  ++traffic.calls;
  for (int r = 0; r < ranks_; ++r)
    (r == rank_ ? traffic.bytesOut : traffic.bytesIn) += total[static_cast<size_t>(r)];
  std::vector<std::int64_t> read(static_cast<size_t>(ranks_), 0);
  for (size_t s = 0; s < n; ++s) {
    const auto r = static_cast<size_t>(owners[s]);
    if (owners[s] != rank_) perShape[s] = all[r].substr(static_cast<size_t>(read[r]), static_cast<size_t>(size[s]));
    read[r] += size[s];
  }
  traffic.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void MpiSpread::deliver(const std::vector<int>& owners, const std::vector<int>& readers,
                        std::vector<std::string>& items) const {
  const auto t0 = std::chrono::steady_clock::now();
  const size_t n = items.size();
  if (owners.size() != n || readers.size() != n)
    throw InvalidInput("deliver: " + std::to_string(owners.size()) + " owners and " + std::to_string(readers.size()) +
                       " readers for " + std::to_string(n) + " items");
  const auto R = static_cast<size_t>(ranks_);
  // To each reader, its items from this rank in item order, each as its
  // size and its bytes.
  std::vector<std::string> out(R);
  for (size_t i = 0; i < n; ++i)
    if (owners[i] == rank_ && readers[i] != rank_) {
      std::string& to = out[static_cast<size_t>(readers[i])];
      bytes::put<std::int64_t>(to, static_cast<std::int64_t>(items[i].size()));
      to += items[i];
    }
  std::vector<std::int64_t> sendSize(R), recvSize(R);
  for (size_t r = 0; r < R; ++r) sendSize[r] = static_cast<std::int64_t>(out[r].size());
  MPI_Alltoall(sendSize.data(), 1, MPI_INT64_T, recvSize.data(), 1, MPI_INT64_T, MPI_COMM_WORLD);
  std::vector<std::string> in(R);
  for (size_t r = 0; r < R; ++r) in[r].resize(static_cast<size_t>(recvSize[r]));
  constexpr std::int64_t kChunk = std::int64_t(1) << 30;
  std::vector<MPI_Request> requests;
  auto post = [&](std::string& buffer, int peer, bool send) {
    const auto size = static_cast<std::int64_t>(buffer.size());
    for (std::int64_t at = 0, tag = 0; at < size; at += kChunk, ++tag) {
      const int count = static_cast<int>(std::min(kChunk, size - at));
      requests.emplace_back();
      if (send)
        MPI_Isend(buffer.data() + at, count, MPI_BYTE, peer, static_cast<int>(tag), MPI_COMM_WORLD, &requests.back());
      else
        MPI_Irecv(buffer.data() + at, count, MPI_BYTE, peer, static_cast<int>(tag), MPI_COMM_WORLD, &requests.back());
    }
  };
  for (size_t r = 0; r < R; ++r)
    if (static_cast<int>(r) != rank_) post(in[r], static_cast<int>(r), false), post(out[r], static_cast<int>(r), true);
  MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE);
  std::vector<size_t> read(R, 0);
  for (size_t i = 0; i < n; ++i)
    if (readers[i] == rank_ && owners[i] != rank_) {
      const auto r = static_cast<size_t>(owners[i]);
      std::int64_t size = 0;
      if (read[r] + sizeof size > in[r].size()) throw InvalidInput("deliver: rank " + std::to_string(r) + " sent too few bytes");
      std::memcpy(&size, in[r].data() + read[r], sizeof size);
      read[r] += sizeof size;
      if (size < 0 || read[r] + static_cast<size_t>(size) > in[r].size())
        throw InvalidInput("deliver: rank " + std::to_string(r) + " sent too few bytes");
      items[i] = in[r].substr(read[r], static_cast<size_t>(size));
      read[r] += static_cast<size_t>(size);
    }
  Traffic& traffic = traffic_[ShareTopic::current()];
  ++traffic.calls;
  for (size_t r = 0; r < R; ++r) traffic.bytesIn += recvSize[r], traffic.bytesOut += sendSize[r];
  traffic.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string rankStatsJson(const MpiSpread& spread) {
  nlohmann::json mine;
  mine["rank"] = spread.rank();
  mine["peak_rss_mib"] = peakRssMib();
  for (const auto& [topic, t] : spread.traffic())
    mine["shares"][topic] = {{"bytes_in", t.bytesIn}, {"bytes_out", t.bytesOut}, {"calls", t.calls}, {"seconds", t.seconds}};
  const std::string text = mine.dump();
  int size = static_cast<int>(text.size());
  std::vector<int> sizes(static_cast<size_t>(spread.ranks())), offsets(static_cast<size_t>(spread.ranks()), 0);
  MPI_Gather(&size, 1, MPI_INT, sizes.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  for (size_t r = 1; r < sizes.size(); ++r) offsets[r] = offsets[r - 1] + sizes[r - 1];
  std::string all(spread.rank() == 0 ? static_cast<size_t>(offsets.back() + sizes.back()) : 0, '\0');
  MPI_Gatherv(text.data(), size, MPI_CHAR, all.data(), sizes.data(), offsets.data(), MPI_CHAR, 0, MPI_COMM_WORLD);
  if (spread.rank() != 0) return "";
  nlohmann::json out;
  out["ranks"] = nlohmann::json::array();
  for (size_t r = 0; r < sizes.size(); ++r)
    out["ranks"].push_back(nlohmann::json::parse(all.substr(static_cast<size_t>(offsets[r]), static_cast<size_t>(sizes[r]))));
  return out.dump(2) + "\n";
}

}  // namespace coseg::mpi
