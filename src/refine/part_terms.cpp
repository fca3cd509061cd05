// SPDX-License-Identifier: GPL-3.0-or-later
// partLevelObjective: how alike a labeling's parts are across the set, by
// their place and size in their shapes (refine.hpp).
#include <Eigen/Eigenvalues>
#include <cmath>
#include <string>

#include "coseg/errors.hpp"
#include "coseg/refine.hpp"
#include "coseg/spread.hpp"

namespace coseg {
namespace {

constexpr int kPartFeatures = 7;
constexpr double kVarianceFloor = 1e-3;

/// Per cluster (rows), the part's features on one shape; NaN rows for a
/// cluster absent from it: its area share, the absolute coordinates of its
/// centroid in the shape's principal frame over the shape's RMS radius,
/// and its three extents (square roots of its covariance's eigenvalues,
/// largest first) in the same units.
Eigen::MatrixXd partFeatures(const DualGraph& g, const Eigen::VectorXi& labels, int clusters) {
  const Eigen::VectorXd area = g.area.cwiseMax(0.0);
  const double total = area.sum();
  Eigen::MatrixXd out = Eigen::MatrixXd::Constant(clusters, kPartFeatures, std::nan(""));
  if (!(total > 0)) return out;
  const Eigen::RowVector3d mean = (area.transpose() * g.centroid) / total;
  const Eigen::MatrixXd X = g.centroid.rowwise() - mean;
  const Eigen::Matrix3d cov = X.transpose() * area.asDiagonal() * X / total;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> frame(cov);
  const double radius = std::sqrt(std::max(cov.trace(), 1e-300));
  const Eigen::MatrixXd P = X * frame.eigenvectors().rowwise().reverse() / radius;
  for (int c = 0; c < clusters; ++c) {
    double a = 0;
    Eigen::RowVector3d centroid = Eigen::RowVector3d::Zero();
    for (Eigen::Index t = 0; t < P.rows(); ++t)
      if (labels[t] == c) a += area[t], centroid += area[t] * P.row(t);
    if (!(a > 0)) continue;
    centroid /= a;
    Eigen::Matrix3d spread = Eigen::Matrix3d::Zero();
    for (Eigen::Index t = 0; t < P.rows(); ++t)
      if (labels[t] == c) {
        const Eigen::RowVector3d q = P.row(t) - centroid;
        spread += area[t] * q.transpose() * q;
      }
    const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(spread / a).eigenvalues();
    out(c, 0) = a / total;
    for (int i = 0; i < 3; ++i) out(c, 1 + i) = std::abs(centroid[i]);
    for (int i = 0; i < 3; ++i) out(c, 4 + i) = std::sqrt(std::max(ev[2 - i], 0.0));
  }
  return out;
}

}  // namespace

double partLevelObjective(const std::vector<const DualGraph*>& graphs, const std::vector<Eigen::VectorXi>& labels,
                          int clusters, const ShapeSpread& spread) {
  if (graphs.size() != labels.size() || graphs.size() < 2)
    throw InvalidInput("part-level objective: " + std::to_string(graphs.size()) + " shapes and " +
                       std::to_string(labels.size()) + " labelings (at least 2 each)");
  std::vector<Eigen::MatrixXd> features(graphs.size());
  for (size_t s = 0; s < graphs.size(); ++s)
    if (!graphs[s] || labels[s].size() != graphs[s]->nodeCount())
      throw InvalidInput("part-level objective: shape " + std::to_string(s) + " has labels of another size");
  // Each shape's parts on its owner (which alone holds its centroids).
  const ShareTopic topic("objective");
  runOwned(
      spread, graphOwners(graphs, spread.ranks()),
      [&](size_t s) { features[s] = partFeatures(*graphs[s], labels[s], clusters); },
      [&](size_t s, std::string& out) { bytes::putMatrix(out, features[s]); },
      [&](size_t s, bytes::Reader& in) { features[s] = in.getMatrix<Eigen::MatrixXd>(); });
  // Cross-fitted: the shapes at even positions score under the Gaussians of
  // those at odd positions, and the other way round.
  double sum = 0;
  long scored = 0;
  for (size_t half = 0; half < 2; ++half)
    for (int c = 0; c < clusters; ++c) {
      Eigen::ArrayXd mean = Eigen::ArrayXd::Zero(kPartFeatures), square = Eigen::ArrayXd::Zero(kPartFeatures);
      int n = 0;
      for (size_t s = 1 - half; s < graphs.size(); s += 2)
        if (!std::isnan(features[s](c, 0))) mean += features[s].row(c).transpose().array(), ++n;
      if (n == 0) continue;
      mean /= n;
      for (size_t s = 1 - half; s < graphs.size(); s += 2)
        if (!std::isnan(features[s](c, 0))) square += (features[s].row(c).transpose().array() - mean).square();
      Eigen::ArrayXd variance = Eigen::ArrayXd::Ones(kPartFeatures);
      if (n > 1) variance = square / n;
      variance += kVarianceFloor;
      for (size_t s = half; s < graphs.size(); s += 2) {
        if (std::isnan(features[s](c, 0))) continue;
        const Eigen::ArrayXd d = features[s].row(c).transpose().array() - mean;
        sum += 0.5 * (d.square() / variance + (2 * M_PI * variance).log()).sum();
        ++scored;
      }
    }
  return scored > 0 ? sum / static_cast<double>(scored) : 0.0;
}

}  // namespace coseg
