// SPDX-License-Identifier: GPL-3.0-or-later
// The memory estimate and the memory available; see include/coseg/memory.hpp.
#include "coseg/memory.hpp"

#include <tbb/info.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>

#include <fmt/format.h>

#include "coseg/errors.hpp"

namespace coseg {
namespace {

// Fitted to the per-category peaks of `coseg bench` (BENCHMARKS.md, "Seconds
// by stage"): bytes per triangle of the set, for the stages that keep every
// shape, and per cluster of the refinement (posteriors, data costs, the
// graph cuts' problems); bytes per triangle of each thread's shape in the
// per-shape stages (the SDF's rays, the HKS's eigenvectors); and the
// process itself. The least-squares fit over the 15 PSB categories (2
// threads, warm cache) gives 381, 11.9 and 992 bytes and 18 MiB, within 35%
// of every category's peak; each is taken times 1.25, and the base as 64 MiB,
// so that the estimate lies above every one.
constexpr double kPerTriangle = 476;
constexpr double kPerTrianglePerCluster = 15;
constexpr double kPerShapeTriangle = 1240;
constexpr double kBase = 64.0 * 1024 * 1024;
// The paper's descriptors (AGD, CF, shape contexts) keep geodesic distances
// from samples of every face: more per triangle.
constexpr double kPerTriangleFullDescriptors = 400;

std::optional<std::uint64_t> readNumber(const std::string& path) {
  std::ifstream in(path);
  std::string word;
  if (!(in >> word) || word == "max") return std::nullopt;
  try {
    return static_cast<std::uint64_t>(std::stoull(word));
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

std::optional<std::uint64_t> memAvailable() {
  std::ifstream in("/proc/meminfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("MemAvailable:", 0) == 0) {
      std::istringstream fields(line.substr(13));
      std::uint64_t kib = 0;
      if (fields >> kib) return kib * 1024;
    }
  return std::nullopt;
}

// The cgroup's limit less its usage (v2, then v1); nothing without a limit.
std::optional<std::uint64_t> cgroupRoom() {
  for (const auto& [limitFile, usageFile] :
       {std::pair<std::string, std::string>{"/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"},
        {"/sys/fs/cgroup/memory/memory.limit_in_bytes", "/sys/fs/cgroup/memory/memory.usage_in_bytes"}}) {
    const auto limit = readNumber(limitFile);
    if (!limit || *limit >= (std::uint64_t(1) << 60)) continue;  // v1 writes "no limit" as ~2^63
    const std::uint64_t usage = readNumber(usageFile).value_or(0);
    return *limit > usage ? *limit - usage : 0;
  }
  return std::nullopt;
}

double gib(std::uint64_t bytes) { return static_cast<double>(bytes) / (1024.0 * 1024 * 1024); }

}  // namespace

std::uint64_t estimatePeakBytes(const std::vector<Mesh>& meshes, const RunOptions& options, int threads) {
  const int t = threads > 0 ? threads : std::max(1, tbb::info::default_concurrency());
  std::vector<double> sizes;
  double total = 0;
  for (const Mesh& m : meshes) {
    sizes.push_back(static_cast<double>(m.triangleCount()));
    total += sizes.back();
  }
  std::sort(sizes.begin(), sizes.end(), std::greater<>());
  double transient = 0;
  for (int i = 0; i < t && i < static_cast<int>(sizes.size()); ++i) transient += sizes[i];
  const DescriptorOptions d = neededDescriptors(options);
  const bool full = d.compute[static_cast<int>(DescriptorKind::Agd)] ||
                    d.compute[static_cast<int>(DescriptorKind::ConformalFactor)] ||
                    d.compute[static_cast<int>(DescriptorKind::ShapeContext)];
  // With k chosen (-k auto), the largest candidate bounds it.
  const int k = options.clusters > 0 ? options.clusters : options.clusterCount.maxClusters;
  const double perTriangle = kPerTriangle + kPerTrianglePerCluster * std::max(k, 1) +
                             (full ? kPerTriangleFullDescriptors : 0.0);
  return static_cast<std::uint64_t>(kBase + perTriangle * total + kPerShapeTriangle * transient);
}

std::optional<std::uint64_t> availableMemoryBytes() {
  const auto mem = memAvailable();
  const auto group = cgroupRoom();
  if (mem && group) return std::min(*mem, *group);
  return mem ? mem : group;
}

void checkMemory(std::uint64_t needed, std::optional<std::uint64_t> available, const std::string& what,
                 const std::string& limit) {
  if (!available || needed <= *available) return;
  throw InsufficientMemory(fmt::format("{} needs about {:.2f} GiB of memory, more than the {:.2f} GiB {}; "
                                       "co-segment fewer or coarser shapes",
                                       what, gib(needed), gib(*available), limit));
}

std::uint64_t checkRunFits(const std::vector<Mesh>& meshes, const RunOptions& options, int threads,
                           double maxMemoryGiB) {
  const std::uint64_t needed = estimatePeakBytes(meshes, options, threads);
  const std::optional<std::uint64_t> room =
      maxMemoryGiB > 0 ? std::optional<std::uint64_t>(static_cast<std::uint64_t>(maxMemoryGiB * 1024 * 1024 * 1024))
                       : availableMemoryBytes();
  long long triangles = 0;
  for (const Mesh& m : meshes) triangles += m.triangleCount();
  checkMemory(needed, room,
              fmt::format("co-segmenting {} shapes of {} triangles in all at k = {}", meshes.size(), triangles,
                          options.clusters > 0 ? std::to_string(options.clusters)
                                               : "auto (up to " + std::to_string(options.clusterCount.maxClusters) + ")"),
              maxMemoryGiB > 0 ? "that --max-memory allows"
                               : "that the machine has free (MemAvailable or the cgroup's limit)");
  return needed;
}

}  // namespace coseg
