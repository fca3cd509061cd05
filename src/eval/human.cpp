// SPDX-License-Identifier: GPL-3.0-or-later
// A labeling against the human segmentations of its mesh: the benchmark's
// measures (Chen et al. 2009) against each one, averaged over them.
#include <cmath>
#include <string>

#include "coseg/dual_graph.hpp"
#include "coseg/errors.hpp"
#include "coseg/eval.hpp"
#include "coseg/labels.hpp"

namespace coseg {

HumanScore scoreAgainstHumans(const Mesh& mesh, const Eigen::VectorXi& predicted,
                              const std::vector<Eigen::VectorXi>& human) {
  if (predicted.size() != mesh.inputFaceCount)
    throw InvalidInput("scoreAgainstHumans: the labeling has " + std::to_string(predicted.size()) + " entries, mesh '" +
                       mesh.source + "' has " + std::to_string(mesh.inputFaceCount) + " input faces");
  for (std::size_t h = 0; h < human.size(); ++h)
    if (human[h].size() != mesh.inputFaceCount)
      throw InvalidInput("scoreAgainstHumans: human segmentation " + std::to_string(h) + " has " +
                         std::to_string(human[h].size()) + " entries, mesh '" + mesh.source + "' has " +
                         std::to_string(mesh.inputFaceCount) + " input faces");
  HumanScore score;
  if (human.empty()) return score;

  // The cuts of the pieces are those of the labels: two faces across an edge
  // are in different pieces exactly when their labels differ.
  const Eigen::VectorXi pieces = connectedPieces(mesh, buildDualGraph(mesh), predicted);
  const Eigen::VectorXd area = inputFaceAreas(mesh);
  const Eigen::VectorXd unit = Eigen::VectorXd::Ones(mesh.inputFaceCount);
  const CutDistances cuts(mesh);
  const CutDistances::Cut predictedCut = cuts.cut(pieces);

  double ri = 0, riArea = 0, riLabels = 0, rm = 0, rf = 0, hd = 0, gce = 0, lce = 0, cd = 0;
  int cdCount = 0;
  for (const Eigen::VectorXi& segmentation : human) {
    ri += randIndexError(unit, segmentation, pieces);
    riArea += randIndexError(area, segmentation, pieces);
    riLabels += randIndexError(unit, segmentation, predicted);
    const HammingDistance h = hammingDistance(area, segmentation, pieces);
    rm += h.missingRate;
    rf += h.falseAlarmRate;
    hd += h.distance;
    const ConsistencyError c = consistencyError(area, segmentation, pieces);
    gce += c.global;
    lce += c.local;
    const double d = cuts.discrepancy(cuts.cut(segmentation), predictedCut);
    if (std::isfinite(d)) {
      cd += d;
      ++cdCount;
    }
  }
  const double n = static_cast<double>(human.size());
  score.segmentations = static_cast<int>(human.size());
  score.randIndexError = ri / n;
  score.randIndexErrorArea = riArea / n;
  score.randIndexErrorLabels = riLabels / n;
  score.hammingRm = rm / n;
  score.hammingRf = rf / n;
  score.hamming = hd / n;
  score.gce = gce / n;
  score.lce = lce / n;
  score.cutDiscrepancy = cdCount > 0 ? cd / cdCount : kNotScored;
  return score;
}

}  // namespace coseg
