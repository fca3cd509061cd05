// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The set-wide part of a run: restarts of the initial co-segmentation and the
// refinement, and the referee that keeps one of them.
#include <cstdint>
#include <vector>

#include "coseg/pipeline.hpp"

namespace coseg {

class Checkpoint;

/// The seed of run r of the restarts: `seed` for the first, and
/// deriveSeed(seed, kRestart + r) for run r >= 1.
std::uint64_t restartSeed(std::uint64_t seed, int r);

/// Runs options.restarts times the initial co-segmentation (paper, section
/// 4) and the refinement (section 5), each run with its own seed
/// (restartSeed) and its own patches (PreparedShape::patches for the first,
/// restartPatches[r - 1] for run r), and keeps the first run of highest
/// crease score. `every`, when given, receives every run's final labels,
/// in order (a guided run referees them by the labels; guided_run.cpp). \pre validateRunOptions. \throw InvalidInput if a shape has
/// fewer patchings than the restarts need; Cancelled when `cancel` is set,
/// checked before each run and between its two stages. `checkpoint`, when
/// given, gives the runs it kept (`restart-k<K>-<r>.bin`) and keeps each run
/// as it ends.
CoSegmentation runRestarts(const std::vector<Mesh>& meshes, const std::vector<PreparedShape>& prepared,
                           const RunOptions& options, const SetScorer& scorer, const ProgressCallback& progress,
                           const CancelFlag* cancel, std::vector<std::vector<Eigen::VectorXi>>* every = nullptr,
                           const Checkpoint* checkpoint = nullptr);

}  // namespace coseg
