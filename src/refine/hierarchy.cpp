// SPDX-License-Identifier: GPL-3.0-or-later
// clusterHierarchy (refine.hpp): coarser levels of a solved set's parts,
// by merging the clusters whose features are most alike.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

#include <Eigen/Cholesky>

#include "coseg/errors.hpp"
#include "coseg/refine.hpp"

namespace coseg {
namespace {

/// Area-weighted first and second moments of a group of faces.
struct Moments {
  double weight = 0;
  Eigen::VectorXd sum;     // sum w f
  Eigen::MatrixXd square;  // sum w f f^T
  void add(const Moments& o) {
    weight += o.weight;
    sum += o.sum;
    square += o.square;
  }
};

/// A cluster's moments from its model: each component of its GMM weighs its
/// share of the cluster's area.
Moments momentsOf(const ClusterModel& c) {
  const GaussianMixture& g = c.features;
  const Eigen::Index d = g.dimension();
  Moments m{0, Eigen::VectorXd::Zero(d), Eigen::MatrixXd::Zero(d, d)};
  const double area = std::exp(c.logPrior);
  for (int j = 0; j < g.components(); ++j) {
    const double w = area * g.weights()[j];
    const Eigen::VectorXd mu = g.means().row(j).transpose();
    m.weight += w;
    m.sum += w * mu;
    m.square += w * (g.covariances()[j] + mu * mu.transpose());
  }
  return m;
}

double logDet(const Eigen::LLT<Eigen::MatrixXd>& l) { return 2 * l.matrixLLT().diagonal().array().log().sum(); }

/// The Bhattacharyya distance between the Gaussians of two groups.
double bhattacharyya(const Moments& a, const Moments& b) {
  const Eigen::VectorXd ma = a.sum / a.weight, mb = b.sum / b.weight;
  const Eigen::MatrixXd ca = a.square / a.weight - ma * ma.transpose();
  const Eigen::MatrixXd cb = b.square / b.weight - mb * mb.transpose();
  const Eigen::LLT<Eigen::MatrixXd> c(0.5 * (ca + cb)), la(ca), lb(cb);
  if (c.info() != Eigen::Success || la.info() != Eigen::Success || lb.info() != Eigen::Success)
    return std::numeric_limits<double>::infinity();
  const Eigen::VectorXd d = mb - ma;
  return d.dot(c.solve(d)) / 8 + 0.5 * (logDet(c) - 0.5 * (logDet(la) + logDet(lb)));
}

}  // namespace

ClusterHierarchy clusterHierarchy(const SetModel& model, const std::vector<int>& coarser) {
  const int k = model.clusters;
  if (model.models.empty()) throw InvalidInput("clusterHierarchy: the model has no cluster");
  for (int level : coarser)
    if (level < 1 || level >= k)
      throw InvalidInput("clusterHierarchy: a coarser level of " + std::to_string(level) + " parts, not in [1, " +
                         std::to_string(k) + ")");
  std::vector<Moments> group(k);
  std::vector<int> alive;
  for (const ClusterModel& c : model.models) {
    group[c.label] = momentsOf(c);
    alive.push_back(c.label);
  }
  const std::vector<int> withModel = alive;
  std::vector<int> root(k);  // the group of each fine cluster: its smallest member
  std::iota(root.begin(), root.end(), 0);
  std::vector<int> levels = coarser;
  std::sort(levels.begin(), levels.end());
  levels.erase(std::unique(levels.begin(), levels.end()), levels.end());
  ClusterHierarchy out;
  std::vector<std::vector<int>> rootAt(levels.size());
  for (int l = static_cast<int>(levels.size()) - 1; l >= 0; --l) {
    while (static_cast<int>(alive.size()) > levels[l]) {
      double best = std::numeric_limits<double>::infinity();
      size_t bi = 0, bj = 1;
      for (size_t i = 0; i < alive.size(); ++i)
        for (size_t j = i + 1; j < alive.size(); ++j) {
          const double dist = bhattacharyya(group[alive[i]], group[alive[j]]);
          if (dist < best) best = dist, bi = i, bj = j;
        }
      const int a = alive[bi], b = alive[bj];  // a < b: the group keeps a's id
      out.merges.push_back({a, b, best});
      group[a].add(group[b]);
      for (int& r : root)
        if (r == b) r = a;
      alive.erase(alive.begin() + static_cast<std::ptrdiff_t>(bj));
    }
    rootAt[l] = root;
    for (int c = 0; c < k; ++c) {  // a cluster without a model goes with the nearest id that has one
      if (std::find(withModel.begin(), withModel.end(), c) != withModel.end()) continue;
      int nearest = withModel.front();
      for (int m : withModel)
        if (std::abs(m - c) < std::abs(nearest - c)) nearest = m;
      rootAt[l][c] = root[nearest];
    }
  }
  // Each level's groups numbered by their smallest fine cluster.
  for (size_t l = 0; l < levels.size(); ++l) {
    std::vector<int> number(k, -1), parent(k);
    int next = 0;
    for (int c = 0; c < k; ++c) {
      const int r = rootAt[l][c];
      if (number[r] < 0) number[r] = next++;
      parent[c] = number[r];
    }
    out.levels.push_back(next);
    out.parent.push_back(parent);
  }
  out.levels.push_back(k);
  std::vector<int> identity(k);
  std::iota(identity.begin(), identity.end(), 0);
  out.parent.push_back(identity);
  return out;
}

}  // namespace coseg
