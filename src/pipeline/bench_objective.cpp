// SPDX-License-Identifier: GPL-3.0-or-later
// `coseg bench --objective`: does the objective the refinement lowers prefer
// the truth to the run's labels, and where does a run from the truth end?
#include <algorithm>
#include <chrono>
#include <string>

#include "coseg/bench.hpp"
#include "coseg/errors.hpp"
#include "coseg/refine.hpp"

namespace coseg {

ObjectiveScore scoreObjective(const LabeledSet& set, const RunOptions& run, const CoSegmentation& result,
                              const SetScore& final) {
  const auto t0 = std::chrono::steady_clock::now();
  // The truth in the run's cluster ids: truth label mapping[l] is cluster l.
  std::vector<int> clusterOf(static_cast<size_t>(std::max(set.labelCount, 0)), -1);
  for (size_t l = 0; l < final.mapping.size(); ++l)
    if (final.mapping[l] >= 0 && final.mapping[l] < set.labelCount) clusterOf[final.mapping[l]] = static_cast<int>(l);
  // A truth label the mapping leaves out (the run emptied a cluster) takes
  // the lowest cluster no truth label has.
  std::vector<bool> taken(static_cast<size_t>(run.clusters), false);
  for (int c : clusterOf)
    if (c >= 0) taken[static_cast<size_t>(c)] = true;
  for (int t = 0; t < set.labelCount; ++t) {
    if (clusterOf[t] >= 0) continue;
    const auto free = std::find(taken.begin(), taken.end(), false);
    if (free == taken.end())
      throw InvalidInput("--objective: " + std::to_string(set.labelCount) + " truth labels for " +
                         std::to_string(run.clusters) + " clusters");
    clusterOf[t] = static_cast<int>(free - taken.begin());
    *free = true;
  }
  std::vector<Eigen::VectorXi> truth(set.meshes.size());
  ObjectiveScore out;
  for (size_t s = 0; s < set.meshes.size(); ++s) {
    const Eigen::VectorXi t = toTriangles(set.meshes[s], set.truth[s]);
    truth[s] = result.labels[s];  // where the truth says nothing, the run's label
    for (Eigen::Index f = 0; f < t.size(); ++f)
      if (t[f] >= 0) truth[s][f] = clusterOf[t[f]];
    out.faces += static_cast<double>(t.size());
  }
  // The descriptors as the run computed them (from its cache), no patches.
  const std::vector<PreparedShape> prepared =
      prepareShapes(set.meshes, run, {}, set.meshFiles, nullptr, nullptr, false);
  std::vector<RefineShape> shapes(prepared.size());
  for (size_t i = 0; i < prepared.size(); ++i)
    shapes[i] = RefineShape{&prepared[i].graph, &prepared[i].descriptors.values};
  RefineOptions ro = run.refine;
  ro.columnKinds = prepared[0].descriptors.kinds;
  out.truth = refineObjective(shapes, truth, run, ro);
  out.run = refineObjective(shapes, result.labels, run, ro);
  std::vector<const DualGraph*> graphs;
  for (const PreparedShape& p : prepared) graphs.push_back(&p.graph);
  out.partTruth = partLevelObjective(graphs, truth, run.clusters, shapeSpread());
  out.partRun = partLevelObjective(graphs, result.labels, run.clusters, shapeSpread());
  const RefineResult from = refinePrepared(prepared, truth, run);
  out.fromTruth = refineObjective(shapes, from.labels, run, ro);
  out.fromTruthAccuracy = scoreTriangleLabels(set.meshes, set.truth, from.labels, set.names).accuracy;
  out.measured = true;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace coseg
