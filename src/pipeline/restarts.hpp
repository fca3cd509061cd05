// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The set-wide part of a run: restarts of the initial co-segmentation and the
// refinement, and the referee that keeps one of them.
#include <vector>

#include "coseg/pipeline.hpp"

namespace coseg {

/// Runs options.restarts times the initial co-segmentation (paper, section
/// 4) and the refinement (section 5), each run with its own seed (the first
/// with options.seed, run r >= 1 with deriveSeed(seed, kRestart + r)), and
/// keeps the first run of highest crease score. \pre validateRunOptions.
/// \throw Cancelled when `cancel` is set, checked before each run and
/// between its two stages.
CoSegmentation runRestarts(const std::vector<Mesh>& meshes, const std::vector<PreparedShape>& prepared,
                           const RunOptions& options, const SetScorer& scorer, const ProgressCallback& progress,
                           const CancelFlag* cancel);

}  // namespace coseg
