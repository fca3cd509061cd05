// SPDX-License-Identifier: GPL-3.0-or-later
// guidedCoSegment: the refinement with the user's labeled faces fixed, then
// each face's confidence against the labeled faces of its part.
#include "coseg/guided.hpp"

#include <algorithm>
#include <cstdint>
#include <string>

#include "coseg/spread.hpp"

namespace coseg {

int Guide::labeledShapes() const {
  int count = 0;
  for (const Eigen::VectorXi& l : labels) count += l.size() > 0 && l.maxCoeff() >= 0;
  return count;
}

namespace {

/// Every part in [0, parts) has a labeled face somewhere.
void checkEveryPartLabeled(const std::vector<Eigen::VectorXi>& fixed, int parts) {
  std::vector<bool> seen(static_cast<size_t>(parts), false);
  for (const Eigen::VectorXi& f : fixed)
    for (Eigen::Index t = 0; t < f.size(); ++t)
      if (f[t] >= 0 && f[t] < parts) seen[static_cast<size_t>(f[t])] = true;
  for (int c = 0; c < parts; ++c)
    if (!seen[static_cast<size_t>(c)])
      throw InvalidInput("guided co-segmentation: part " + std::to_string(c) + " of " + std::to_string(parts) +
                         " has no labeled face");
}

}  // namespace

ClusterParts clusterParts(const std::vector<Eigen::VectorXi>& clusters, int clusterCount,
                          const std::vector<Eigen::VectorXi>& fixed, const std::vector<Eigen::VectorXd>& area,
                          int parts) {
  if (clusters.size() != fixed.size() || area.size() != fixed.size())
    throw InvalidInput("clusterParts: " + std::to_string(clusters.size()) + " labelings, " +
                       std::to_string(fixed.size()) + " fixed, " + std::to_string(area.size()) + " areas");
  // overlap(c, p): the labeled area of part p in cluster c.
  Eigen::MatrixXd overlap = Eigen::MatrixXd::Zero(clusterCount, parts);
  for (size_t s = 0; s < fixed.size(); ++s) {
    if (clusters[s].size() != fixed[s].size() || area[s].size() != fixed[s].size())
      throw InvalidInput("clusterParts: shape " + std::to_string(s) + ": sizes differ");
    for (Eigen::Index t = 0; t < fixed[s].size(); ++t) {
      const int c = clusters[s][t], p = fixed[s][t];
      if (c >= 0 && c < clusterCount && p >= 0 && p < parts) overlap(c, p) += std::max(0.0, area[s][t]);
    }
  }
  ClusterParts out;
  out.part.assign(static_cast<size_t>(clusterCount), -1);
  double agreeing = 0;
  for (int c = 0; c < clusterCount; ++c) {
    Eigen::Index best = 0;
    const double most = overlap.row(c).maxCoeff(&best);
    if (most > 0) out.part[static_cast<size_t>(c)] = static_cast<int>(best), agreeing += most;
  }
  const double total = overlap.sum();
  out.agreement = total > 0 ? agreeing / total : 0.0;
  return out;
}

double carryBack(const std::vector<RefineShape>& shapes, const std::vector<Eigen::VectorXi>& labels,
                 const std::vector<Eigen::VectorXi>& fixed, const CommonOptions& common,
                 const RefineOptions& options) {
  if (labels.size() != shapes.size() || fixed.size() != shapes.size())
    throw InvalidInput("carryBack: " + std::to_string(shapes.size()) + " shapes, " + std::to_string(labels.size()) +
                       " labelings, " + std::to_string(fixed.size()) + " fixed");
  const auto labeled = [&](size_t s) { return fixed[s].size() > 0 && fixed[s].maxCoeff() >= 0; };
  std::vector<Eigen::VectorXi> others = labels;
  std::vector<RefineShape> plain = shapes;
  for (size_t s = 0; s < shapes.size(); ++s) {
    plain[s].cues = nullptr;
    plain[s].fixed = nullptr;
    if (labeled(s)) others[s].setConstant(-1);
  }
  const SetModel model = fitSetModel(plain, others, common, options);
  // Each labeled shape on the process that owns its features (spread.hpp).
  std::vector<std::int64_t> faces;
  for (const RefineShape& s : shapes) faces.push_back(s.graph->nodeCount());
  const ShapeSpread& spread = shapeSpread();
  std::vector<Eigen::Vector2d> areas(shapes.size(), Eigen::Vector2d::Zero());  // agreeing, labeled
  runOwned(
      spread, shapeOwners(faces, spread.ranks()),
      [&](size_t s) {
        if (!labeled(s)) return;
        const Eigen::VectorXi back = labelWithModel(model, plain[s], common, options).labels;
        for (Eigen::Index t = 0; t < fixed[s].size(); ++t) {
          if (fixed[s][t] < 0) continue;
          const double a = std::max(0.0, shapes[s].graph->area[t]);
          areas[s] += Eigen::Vector2d(back[t] == fixed[s][t] ? a : 0.0, a);
        }
      },
      [&](size_t s, std::string& out) { bytes::putMatrix(out, areas[s]); },
      [&](size_t s, bytes::Reader& in) { areas[s] = in.getMatrix<Eigen::Vector2d>(); });
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& a : areas) sum += a;
  if (!(sum[1] > 0)) throw InvalidInput("carryBack: no shape has a labeled face");
  return sum[0] / sum[1];
}

GuidedResult guidedCoSegment(const std::vector<RefineShape>& shapes, const std::vector<Eigen::VectorXi>& fixed,
                             const std::vector<Eigen::VectorXi>& start, const CommonOptions& common, const RefineOptions& refineOptions,
                             const GuidedOptions& options,
                             const std::function<double(const std::vector<Eigen::VectorXi>&)>& scorer,
                             const CancelFlag* cancel) {
  if (fixed.size() != shapes.size())
    throw InvalidInput("guided co-segmentation: " + std::to_string(fixed.size()) + " labelings for " +
                       std::to_string(shapes.size()) + " shapes");
  if (!(options.labeledWeight > 0)) throw InvalidInput("GuidedOptions.labeledWeight must be > 0");
  checkEveryPartLabeled(fixed, common.clusters);
  std::vector<RefineShape> withFixed = shapes;
  for (size_t s = 0; s < shapes.size(); ++s) withFixed[s].fixed = &fixed[s];
  // A part is the one the user named: no move splits or merges parts.
  RefineOptions ro = refineOptions;
  ro.splitMergeCandidates = 0;
  ro.fixedWeight = options.labeledWeight;
  std::vector<Eigen::VectorXi> from = start.empty() ? fixed : start;
  if (from.size() != fixed.size())
    throw InvalidInput("guided co-segmentation: " + std::to_string(from.size()) + " start labelings for " +
                       std::to_string(fixed.size()) + " shapes");
  for (size_t s = 0; s < from.size(); ++s)
    if (from[s].size() == fixed[s].size()) from[s] = (fixed[s].array() >= 0).select(fixed[s], from[s]);
  RefineResult refined = refine(withFixed, from, common, ro, scorer, cancel);

  GuidedResult out;
  out.iterations = std::move(refined.iterations);
  // The confidence: against the parts' models over the set's final labels.
  const SetModel model = fitSetModel(shapes, refined.labels, common, ro);
  out.confidence = setConfidence(model, shapes, refined.labels, ro);
  for (size_t s = 0; s < shapes.size(); ++s) {
    const Eigen::VectorXd area = shapes[s].graph->area.cwiseMax(0.0);
    out.fit.push_back(area.sum() > 0 ? area.dot(out.confidence[s]) / area.sum() : 0.0);
  }
  out.labels = std::move(refined.labels);
  return out;
}

}  // namespace coseg
