// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file common_options.hpp
/// What every set-wide stage of a run shares: k, the seed and the iteration
/// count. They are stated here once; RunOptions (pipeline.hpp) is a
/// CommonOptions, and the stages take them from it as an argument beside
/// their own options.
#include <cstdint>
#include <string>

namespace coseg {

struct CommonOptions {
  /// k, the number of parts (clusters) to find (`coseg run -k`).
  int clusters = 0;
  /// Seed of every randomized step; the same inputs and seed give the same
  /// labels at any thread count (`--seed`).
  std::uint64_t seed = 1;
  /// Refinement iterations at most (paper: 5); 0 stops after the initial
  /// co-segmentation (`--iterations`).
  int iterations = 5;
};

/// Checks `options` once, at the entry of a stage: k >= `minClusters`,
/// 0 <= iterations <= 100. `where` names the caller in the message.
/// \throw InvalidInput naming the flag and the value.
void validateCommonOptions(const CommonOptions& options, int minClusters, const std::string& where);

}  // namespace coseg
