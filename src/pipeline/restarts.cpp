// SPDX-License-Identifier: GPL-3.0-or-later
#include "pipeline/restarts.hpp"

#include <chrono>
#include <limits>
#include <optional>
#include <string>

#include "coseg/checkpoint.hpp"
#include "coseg/errors.hpp"
#include "coseg/random.hpp"
#include "coseg/spread.hpp"

namespace coseg {
namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// One run's labels and records.
struct Run {
  std::vector<Eigen::VectorXi> initialLabels, labels;
  std::vector<IterationRecord> iterations;
};

/// One run at `seed`: the initial co-segmentation, then the refinement.
Run runOnce(const std::vector<InitialShape>& initialShapes, const std::vector<PreparedShape>& prepared,
            const RunOptions& options, std::uint64_t seed, const SetScorer& scorer, const ProgressCallback& progress,
            const std::string& suffix, StageSeconds& seconds, const CancelFlag* cancel) {
  Run run;
  auto a = std::chrono::steady_clock::now();
  if (progress) progress("initial" + suffix, 0, 1);
  CommonOptions common = options;
  common.seed = seed;
  run.initialLabels = initialCoSegmentation(initialShapes, common, options.initial).labels;
  seconds.initial += secondsSince(a);
  if (progress) progress("initial" + suffix, 1, 1);
  throwIfCancelled(cancel);

  a = std::chrono::steady_clock::now();
  if (options.iterations > 0) {
    if (progress) progress("refine" + suffix, 0, 1);
    RunOptions ro = options;
    ro.seed = seed;
    RefineResult refined = refinePrepared(prepared, run.initialLabels, ro, scorer, cancel);
    if (progress) progress("refine" + suffix, 1, 1);
    run.labels = std::move(refined.labels);
    run.iterations = std::move(refined.iterations);
  } else {
    run.labels = run.initialLabels;
  }
  seconds.refine += secondsSince(a);
  return run;
}

std::string restartFile(int k, int r) { return "restart-k" + std::to_string(k) + "-" + std::to_string(r) + ".bin"; }

std::string runBytes(const Run& run) {
  std::string out;
  bytes::put<std::int64_t>(out, static_cast<std::int64_t>(run.labels.size()));
  for (size_t s = 0; s < run.labels.size(); ++s) {
    bytes::putMatrix(out, run.initialLabels[s]);
    bytes::putMatrix(out, run.labels[s]);
  }
  bytes::put<std::int64_t>(out, static_cast<std::int64_t>(run.iterations.size()));
  for (const IterationRecord& i : run.iterations) bytes::put<IterationRecord>(out, i);
  return out;
}

/// The run a checkpoint kept, if it kept one whole.
std::optional<Run> keptRun(const Checkpoint* checkpoint, int k, int r, size_t shapes) {
  if (!checkpoint) return std::nullopt;
  const std::optional<std::string> kept = checkpoint->read(restartFile(k, r));
  if (!kept) return std::nullopt;
  try {
    bytes::Reader in(*kept);
    Run run;
    if (in.get<std::int64_t>() != static_cast<std::int64_t>(shapes)) return std::nullopt;
    for (size_t s = 0; s < shapes; ++s) {
      run.initialLabels.push_back(in.getMatrix<Eigen::VectorXi>());
      run.labels.push_back(in.getMatrix<Eigen::VectorXi>());
    }
    const auto iterations = in.get<std::int64_t>();
    for (std::int64_t i = 0; i < iterations; ++i) run.iterations.push_back(in.get<IterationRecord>());
    return run;
  } catch (const InvalidInput&) {
    return std::nullopt;  // cut short: run again
  }
}

}  // namespace

std::uint64_t restartSeed(std::uint64_t seed, int r) {
  return r == 0 ? seed : random::deriveSeed(seed, random::salt::kRestart + static_cast<std::uint64_t>(r));
}

CoSegmentation runRestarts(const std::vector<Mesh>& meshes, const std::vector<PreparedShape>& prepared,
                           const RunOptions& options, const SetScorer& scorer, const ProgressCallback& progress,
                           const CancelFlag* cancel, std::vector<std::vector<Eigen::VectorXi>>* every,
                           const Checkpoint* checkpoint) {
  const int n = static_cast<int>(meshes.size());
  if (static_cast<int>(prepared.size()) != n)
    throw InvalidInput("coSegmentPrepared: " + std::to_string(prepared.size()) + " prepared shapes for " +
                       std::to_string(n) + " meshes");
  CoSegmentation out;
  int totalPatches = 0;
  for (int i = 0; i < n; ++i) {
    out.patchCounts.push_back(prepared[i].patches.patchCount);
    totalPatches += prepared[i].patches.patchCount;
  }
  if (totalPatches < options.clusters)
    throw InvalidInput("k = " + std::to_string(options.clusters) + " parts, but the shapes have only " +
                       std::to_string(totalPatches) + " primitive patches in all");

  for (int i = 0; i < n; ++i)
    if (static_cast<int>(prepared[i].restartPatches.size()) < options.restarts - 1)
      throw InvalidInput("coSegmentPrepared: shape " + std::to_string(i) + " has " +
                         std::to_string(prepared[i].restartPatches.size() + 1) + " patchings, " +
                         std::to_string(options.restarts) + " restarts need one each (prepareShapes with the same restarts)");
  std::vector<InitialShape> initialShapes(n);
  std::vector<const DualGraph*> graphs(n);
  for (int i = 0; i < n; ++i) {
    initialShapes[i] = InitialShape{&prepared[i].graph.area, &prepared[i].descriptors, &prepared[i].patches};
    graphs[i] = &prepared[i].graph;
  }
  // The referee: the run whose boundaries follow the creases best is kept.
  const int runs = options.restarts;
  double best = -std::numeric_limits<double>::infinity();
  for (int r = 0; r < runs; ++r) {
    throwIfCancelled(cancel);
    const std::uint64_t seed = restartSeed(options.seed, r);
    const std::string suffix = runs > 1 ? " " + std::to_string(r + 1) + "/" + std::to_string(runs) : "";
    for (int i = 0; i < n && r > 0; ++i) initialShapes[i].patches = &prepared[i].restartPatches[r - 1];
    std::optional<Run> kept = keptRun(checkpoint, options.clusters, r, prepared.size());
    Run run = kept ? std::move(*kept)
                   : runOnce(initialShapes, prepared, options, seed, scorer, progress, suffix, out.seconds, cancel);
    if (checkpoint && !kept && shapeSpread().rank() == 0) checkpoint->write(restartFile(options.clusters, r), runBytes(run));
    CoSegmentation::Restart record;
    record.seed = seed;
    record.crease = creaseScore(graphs, run.labels, shapeSpread());
    record.energy = run.iterations.empty() ? std::numeric_limits<double>::quiet_NaN() : run.iterations.back().energy;
    out.restarts.push_back(record);
    if (every) every->push_back(run.labels);
    if (record.crease > best) {
      best = record.crease;
      out.chosenRestart = r;
      out.initialLabels = std::move(run.initialLabels);
      out.labels = std::move(run.labels);
      out.iterations = std::move(run.iterations);
    }
  }
  out.initialAccuracy = scorer ? scorer(out.initialLabels) : std::numeric_limits<double>::quiet_NaN();
  return out;
}

}  // namespace coseg
