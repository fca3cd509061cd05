// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file memory.hpp
/// What a run will need in memory, and what the machine has: `coseg run`
/// compares the two before the heavy work and refuses a set that would not
/// fit (docs/performance.md, "Memory").
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "coseg/mesh.hpp"
#include "coseg/pipeline.hpp"

namespace coseg {

/// The estimated peak resident bytes of co-segmenting `meshes` with
/// `options` on `threads` threads (0: the machine's), from loading to the
/// outputs: per triangle of the set (graphs, descriptors, features,
/// posteriors and the graph cuts' problems, which grow with k), plus the
/// per-shape stages' transient work on the largest shapes, one per thread.
/// Fitted to `coseg bench`'s per-category peaks with a margin (BENCHMARKS.md).
std::uint64_t estimatePeakBytes(const std::vector<Mesh>& meshes, const RunOptions& options, int threads = 0);

/// The memory this process may still use: MemAvailable of /proc/meminfo, or
/// the cgroup's limit less its usage where that is lower; nothing where
/// neither can be read.
std::optional<std::uint64_t> availableMemoryBytes();

/// Throws InsufficientMemory when `needed` exceeds `available`: one line
/// with `what` needs, both numbers in GiB, `limit` (what the available
/// number is, e.g. "the machine has free") and what to change.
void checkMemory(std::uint64_t needed, std::optional<std::uint64_t> available, const std::string& what,
                 const std::string& limit);

/// The run's check, for `coseg run` and Python's `cosegment`: the estimate
/// of `meshes` with `options` against `maxMemoryGiB` (0: availableMemoryBytes),
/// naming the set, k and which limit it was. \return the estimate.
/// \throw InsufficientMemory as checkMemory.
std::uint64_t checkRunFits(const std::vector<Mesh>& meshes, const RunOptions& options, int threads,
                           double maxMemoryGiB = 0);

}  // namespace coseg
