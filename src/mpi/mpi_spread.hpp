// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The spread of a run's shapes over MPI ranks (spread.hpp): the library of
// `coseg-mpi`, the only code that includes mpi.h.
#include <mpi.h>

#include <cstdint>
#include <map>
#include <string>

#include "coseg/spread.hpp"

namespace coseg::mpi {

/// The ranks of MPI_COMM_WORLD. Collectives run on the calling thread
/// (MPI_THREAD_FUNNELED), outside the stages' parallel loops.
class MpiSpread final : public ShapeSpread {
 public:
  MpiSpread();
  int rank() const override { return rank_; }
  int ranks() const override { return ranks_; }
  /// Allgather of every rank's entries, in chunks that keep each count
  /// within MPI's int.
  void share(const std::vector<int>& owners, std::vector<std::string>& perShape) const override;
  /// Each rank's items to their readers, point to point, in messages of
  /// at most 1 GiB.
  void deliver(const std::vector<int>& owners, const std::vector<int>& readers,
               std::vector<std::string>& items) const override;
  void barrier() const override;

  /// What this rank's shares moved and how long they took (waiting for the
  /// others included), by ShareTopic.
  struct Traffic {
    std::int64_t bytesIn = 0, bytesOut = 0, calls = 0;
    double seconds = 0;
  };
  const std::map<std::string, Traffic>& traffic() const { return traffic_; }

 private:
  int rank_ = 0, ranks_ = 1;
  mutable std::map<std::string, Traffic> traffic_;
};

/// Every rank's peak memory and traffic, as JSON, on rank 0 (the others
/// get ""). Collective.
std::string rankStatsJson(const MpiSpread& spread);

}  // namespace coseg::mpi
