// SPDX-License-Identifier: GPL-3.0-or-later
// coSegmentGuided: `coseg run --labeled`, the per-shape stages, the
// unsupervised start and its cues, then the guided stage (guided.hpp) on
// the user's labels.
#include <chrono>
#include <string>

#include "coseg/errors.hpp"
#include "coseg/model.hpp"
#include "coseg/pipeline.hpp"
#include "coseg/spread.hpp"
#include "pipeline/restarts.hpp"

namespace coseg {
namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// The guide's labels per triangle (-1 free, and on shapes without labels).
std::vector<Eigen::VectorXi> fixedTriangles(const std::vector<Mesh>& meshes, const Guide& guide) {
  if (guide.labels.size() != meshes.size())
    throw InvalidInput("guided run: labels for " + std::to_string(guide.labels.size()) + " shapes, " +
                       std::to_string(meshes.size()) + " meshes");
  std::vector<Eigen::VectorXi> fixed(meshes.size());
  for (size_t i = 0; i < meshes.size(); ++i) {
    const Eigen::VectorXi& l = guide.labels[i];
    if (l.size() == 0) {
      fixed[i] = Eigen::VectorXi::Constant(meshes[i].triangleCount(), -1);
      continue;
    }
    if (l.size() != meshes[i].inputFaceCount)
      throw InvalidInput(meshes[i].source + ": " + std::to_string(l.size()) + " labels for " +
                         std::to_string(meshes[i].inputFaceCount) + " faces");
    if (l.maxCoeff() >= guide.parts() || l.minCoeff() < -1)
      throw InvalidInput(meshes[i].source + ": a label outside -1.." + std::to_string(guide.parts() - 1));
    fixed[i] = toTriangles(meshes[i], l);
  }
  return fixed;
}

/// The unsupervised start (GuidedOptions::extraClusters) and its cues:
/// the restarts' final labels, each restart a cue column of every face
/// (RefineShape::cues); the restart that agrees best with the labeled faces
/// is the start, each of its clusters named by the part most of its
/// labeled area carries. `unlabeled` receives, per shape, per triangle,
/// whether the face's cluster there holds no labeled face. `reuse`, when
/// given, keeps the restarts by k for the next call on the same shapes.
std::vector<Eigen::VectorXi> unsupervisedStart(const std::vector<Mesh>& meshes,
                                               const std::vector<PreparedShape>& prepared, const RunOptions& o,
                                               const std::vector<Eigen::VectorXi>& fixed,
                                               const ProgressCallback& progress, const CancelFlag* cancel,
                                               GuidedStartCache* reuse, CoSegmentation& out,
                                               std::vector<std::vector<bool>>& unlabeled,
                                               std::vector<Eigen::MatrixXi>& cues, const Checkpoint* checkpoint) {
  std::vector<Eigen::VectorXd> area;
  for (const PreparedShape& p : prepared) area.push_back(p.graph.area);
  RunOptions u = o;
  u.clusters = std::max(2, o.clusters + o.guided.extraClusters);
  // No split-and-merge moves: they refill clusters to give the k parts an
  // unsupervised run is asked for, where the start only needs clusters
  // that the labels then name (and with clusters beyond the parts, most of
  // its time would go to refilling them).
  u.refine.splitMergeCandidates = 0;
  u.refine.contextWeight = 0;
  const int k = u.clusters;
  validateRunOptions(meshes, u);
  std::vector<std::vector<Eigen::VectorXi>> computed;
  const std::vector<std::vector<Eigen::VectorXi>>* every = nullptr;
  if (reuse && reuse->runs.count(k)) {
    every = &reuse->runs.at(k);
  } else {
    const CoSegmentation run = runRestarts(meshes, prepared, u, {}, progress, cancel, &computed, checkpoint);
    out.seconds.initial = run.seconds.initial;
    out.seconds.refine = run.seconds.refine;
    out.patchCounts = run.patchCounts;
    every = reuse ? &(reuse->runs[k] = std::move(computed)) : &computed;
  }
  // The referee: the restart whose clusters agree best with the labeled faces.
  size_t best = 0;
  double bestAgreement = -1;
  for (size_t r = 0; r < every->size(); ++r) {
    const double a = clusterParts((*every)[r], k, fixed, area, o.clusters).agreement;
    CoSegmentation::Restart record;
    record.seed = restartSeed(o.seed, static_cast<int>(r));
    record.crease = a;  // the referee's score of a guided run
    record.energy = std::numeric_limits<double>::quiet_NaN();
    out.restarts.push_back(record);
    if (a > bestAgreement) bestAgreement = a, best = r;
  }
  out.chosenRestart = static_cast<int>(best);
  cues.assign(prepared.size(), {});
  for (size_t s = 0; s < prepared.size(); ++s) {
    cues[s].resize((*every)[0][s].size(), static_cast<Eigen::Index>(every->size()));
    for (size_t r = 0; r < every->size(); ++r) cues[s].col(static_cast<Eigen::Index>(r)) = (*every)[r][s];
  }
  const ClusterParts named = clusterParts((*every)[best], k, fixed, area, o.clusters);
  std::vector<Eigen::VectorXi> start = (*every)[best];
  unlabeled.assign(start.size(), {});
  for (size_t s = 0; s < start.size(); ++s) {
    unlabeled[s].resize(static_cast<size_t>(start[s].size()));
    for (Eigen::Index t = 0; t < start[s].size(); ++t) {
      start[s][t] = named.part[static_cast<size_t>(start[s][t])];
      unlabeled[s][static_cast<size_t>(t)] = start[s][t] < 0;
    }
  }
  return start;
}

/// The faces of clusters that hold no labeled face: confidence 0, and
/// per shape their share of the area; the shapes where it reaches the
/// warning share are warned of.
void markUnlabeledParts(const std::vector<PreparedShape>& prepared, const std::vector<std::vector<bool>>& unlabeled,
                        double warnShare, double lowConfidence, CoSegmentation& out) {
  out.unlabeledShare.assign(prepared.size(), 0.0);
  for (size_t s = 0; s < unlabeled.size(); ++s) {
    const Eigen::VectorXd& area = prepared[s].graph.area;
    double in = 0, total = 0;
    for (Eigen::Index t = 0; t < area.size(); ++t) {
      total += std::max(0.0, area[t]);
      // In a cluster of no labeled face, and atypical of the part it got.
      if (!unlabeled[s][static_cast<size_t>(t)] || out.confidence[s][t] >= lowConfidence) continue;
      in += std::max(0.0, area[t]);
      out.confidence[s][t] = 0;
    }
    out.unlabeledShare[s] = total > 0 ? in / total : 0.0;
    if (out.unlabeledShare[s] >= warnShare) out.warned.push_back(static_cast<int>(s));
    out.fit[s] = total > 0 ? area.cwiseMax(0.0).dot(out.confidence[s]) / total : 0.0;
  }
}

/// The second start (GuidedOptions::transferSamples): the labeled shapes'
/// parts carried to the others by correspondence (transferParts), also a
/// cue column of every face. The guided refinement from it replaces
/// `result` when its labels carry back to the labeled shapes better
/// (carryBack) than out.carryBackClusters by GuidedOptions::transferMargin.
void keepTheBetterStart(const std::vector<Mesh>& meshes, const std::vector<PreparedShape>& prepared,
                        const std::vector<RefineShape>& shapes, const std::vector<Eigen::MatrixXi>& cues,
                        const std::vector<Eigen::VectorXi>& start, const std::vector<Eigen::VectorXi>& fixed,
                        const RunOptions& o, const RefineOptions& ro, const SetScorer& scorer,
                        const CancelFlag* cancel, GuidedResult& result, CoSegmentation& out) {
  std::vector<const Mesh*> meshList;
  std::vector<const DualGraph*> graphs;
  for (size_t i = 0; i < prepared.size(); ++i) meshList.push_back(&meshes[i]), graphs.push_back(&prepared[i].graph);
  const std::vector<Eigen::VectorXi> moved =
      transferParts(meshList, graphs, fixed, o.clusters, o.guided.transferSamples, shapeSpread());
  throwIfCancelled(cancel);
  std::vector<Eigen::MatrixXi> movedCues = cues;
  std::vector<Eigen::VectorXi> movedStart = start;
  std::vector<RefineShape> movedShapes = shapes;
  for (size_t i = 0; i < shapes.size(); ++i) {
    Eigen::MatrixXi& c = movedCues[i];
    c.conservativeResize(moved[i].size(), c.cols() + 1);
    c.col(c.cols() - 1) = moved[i];
    if (moved[i].maxCoeff() >= 0) movedStart[i] = moved[i];
    movedShapes[i].cues = &movedCues[i];
  }
  GuidedResult transferred = guidedCoSegment(movedShapes, fixed, movedStart, o, ro, o.guided, scorer, cancel);
  out.carryBackTransfer = carryBack(shapes, transferred.labels, fixed, o, ro);
  if (out.carryBackTransfer >= out.carryBackClusters + o.guided.transferMargin) {
    result = std::move(transferred);
    out.guidedStart = "transfer";
  }
}

}  // namespace

CoSegmentation coSegmentGuided(const std::vector<Mesh>& meshes, const Guide& guide, const RunOptions& options,
                               const SetScorer& scorer, const ProgressCallback& progress,
                               const std::vector<std::string>& meshFiles, const CancelFlag* cancel, CosegModel* model,
                               GuidedStartCache* reuse, const Checkpoint* checkpoint) {
  const auto t0 = std::chrono::steady_clock::now();
  if (options.clusters != 0 && options.clusters != guide.parts())
    throw InvalidInput("-k " + std::to_string(options.clusters) + " disagrees with the " + std::to_string(guide.parts()) +
                       " parts the labels name");
  RunOptions o = options;
  o.clusters = guide.parts();
  validateCommonOptions(o, 1, "guided run");
  if (meshes.size() < 2) throw InvalidInput("co-segmentation needs at least 2 shapes, got " + std::to_string(meshes.size()));
  if (o.guided.transferSamples != 0 && (o.guided.transferSamples < 2 || o.guided.transferSamples > kMaxTransferSamples))
    throw InvalidInput("guided transfer samples must be 0 (none) or in [2, " + std::to_string(kMaxTransferSamples) +
                       "], got " + std::to_string(o.guided.transferSamples));
  if (!(o.guided.transferMargin >= 0 && o.guided.transferMargin <= 1))
    throw InvalidInput("guided transfer margin must be in [0, 1], got " + std::to_string(o.guided.transferMargin));
  const std::vector<Eigen::VectorXi> fixed = fixedTriangles(meshes, guide);
  // The guided refinement sees the descriptors at the guided weights; the
  // unsupervised start, the run's own.
  RunOptions g = o;
  g.refine.weights = o.guided.weights;
  CoSegmentation out;
  const bool withStart = o.guided.extraClusters >= 0;
  const std::vector<PreparedShape> prepared =
      prepareShapes(meshes, g, progress, meshFiles, &out.seconds, cancel, withStart, checkpoint);
  std::vector<RefineShape> shapes(prepared.size());
  for (size_t i = 0; i < prepared.size(); ++i) shapes[i] = RefineShape{&prepared[i].graph, &prepared[i].descriptors.values};
  std::vector<std::vector<bool>> unlabeled;
  std::vector<Eigen::MatrixXi> cues;
  const std::vector<Eigen::VectorXi> start =
      withStart ? unsupervisedStart(meshes, prepared, o, fixed, progress, cancel, reuse, out, unlabeled, cues, checkpoint)
                : std::vector<Eigen::VectorXi>{};
  RefineOptions ro = g.refine;
  ro.columnKinds = prepared[0].descriptors.kinds;
  const auto t1 = std::chrono::steady_clock::now();
  if (progress) progress("guided", 0, 1);
  for (size_t i = 0; i < cues.size(); ++i) shapes[i].cues = &cues[i];
  GuidedResult result = guidedCoSegment(shapes, fixed, start, o, ro, o.guided, scorer, cancel);
  out.carryBackClusters = carryBack(shapes, result.labels, fixed, o, ro);
  if (withStart && o.guided.transferSamples > 0)
    keepTheBetterStart(meshes, prepared, shapes, cues, start, fixed, o, ro, scorer, cancel, result, out);
  if (progress) progress("guided", 1, 1);
  out.seconds.refine += secondsSince(t1);
  out.clusters = o.clusters;
  out.initialLabels = fixed;
  out.initialAccuracy = std::numeric_limits<double>::quiet_NaN();
  out.labels = std::move(result.labels);
  out.iterations = std::move(result.iterations);
  for (size_t i = 0; i < meshes.size(); ++i)
    if (guide.labels[i].size() > 0) out.labeledShapes.push_back(static_cast<int>(i));
  out.confidence = std::move(result.confidence);
  out.fit = std::move(result.fit);
  out.unlabeledShare.assign(meshes.size(), 0.0);
  if (withStart) markUnlabeledParts(prepared, unlabeled, o.guided.warnShare, o.guided.lowConfidence, out);
  if (model) {
    throwIfCancelled(cancel);
    *model = buildModel(prepared, out.labels, g, guide.partNames);
  }
  out.seconds.total = secondsSince(t0);
  return out;
}

}  // namespace coseg
