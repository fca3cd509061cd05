// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The spread of a run's shapes over MPI ranks (spread.hpp): the library of
// `coseg-mpi`, the only code that includes mpi.h.
#include <mpi.h>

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
  void barrier() const override { MPI_Barrier(MPI_COMM_WORLD); }

 private:
  int rank_ = 0, ranks_ = 1;
};

}  // namespace coseg::mpi
