// SPDX-License-Identifier: GPL-3.0-or-later
// `coseg bench --held-out N`: the last N shapes of a category labeled by the
// model of the others (coseg apply), against co-segmented with them.
#include <chrono>
#include <string>

#include "coseg/bench.hpp"
#include "coseg/errors.hpp"
#include "coseg/model.hpp"

namespace coseg {
namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

template <typename T>
std::vector<T> slice(const std::vector<T>& v, size_t first, size_t last) {
  return std::vector<T>(v.begin() + static_cast<std::ptrdiff_t>(first), v.begin() + static_cast<std::ptrdiff_t>(last));
}

}  // namespace

HeldOutScore scoreHeldOut(const LabeledSet& set, const RunOptions& run, const SetScore& together, int heldOut,
                          const ProgressCallback& progress) {
  const size_t n = set.meshes.size();
  if (heldOut < 1 || n < static_cast<size_t>(heldOut) + 2)
    throw InvalidInput("--held-out " + std::to_string(heldOut) + " leaves fewer than 2 of the " + std::to_string(n) +
                       " shapes to co-segment");
  const size_t solved = n - static_cast<size_t>(heldOut);
  HeldOutScore out;
  out.shapes = heldOut;
  out.togetherAccuracy = 0;
  for (size_t i = solved; i < n; ++i) out.togetherAccuracy += together.shapes[i].accuracy / heldOut;

  // The others alone, and their model.
  const std::vector<Mesh> first = slice(set.meshes, 0, solved);
  const std::vector<Eigen::VectorXi> firstTruth = slice(set.truth, 0, solved);
  CosegModel model;
  const CoSegmentation result = coSegment(first, run, {}, progress, slice(set.meshFiles, 0, solved), nullptr, &model);
  const SetScore firstScore = scoreTriangleLabels(first, firstTruth, result.labels);
  out.solvedAccuracy = firstScore.accuracy;

  // The held-out shapes, labeled by that model (descriptors timed apart:
  // they come from the cache when the run of all shapes computed them).
  const std::vector<Mesh> rest = slice(set.meshes, solved, n);
  const std::vector<std::string> restFiles = slice(set.meshFiles, solved, n);
  auto t0 = std::chrono::steady_clock::now();
  for (size_t i = 0; i < rest.size(); ++i)
    (void)computeDescriptors(rest[i], buildDualGraph(rest[i]), model.options.descriptors);
  out.descriptorSecondsPerShape = secondsSince(t0) / heldOut;
  t0 = std::chrono::steady_clock::now();
  const std::vector<AppliedShape> applied = applyModel(model, rest);
  out.applySecondsPerShape = secondsSince(t0) / heldOut;
  out.appliedAccuracy = 0;
  for (size_t i = 0; i < rest.size(); ++i) {
    const Eigen::VectorXi labels = toInputFaces(rest[i], applied[i].result.labels);
    out.appliedAccuracy += accuracy(inputFaceAreas(rest[i]), set.truth[solved + i], labels, firstScore.mapping) / heldOut;
  }
  return out;
}

}  // namespace coseg
