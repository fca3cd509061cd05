// SPDX-License-Identifier: GPL-3.0-or-later
// The label context (RefineOptions::contextWeight): per face, the proximity
// to the nearest face of every other cluster on its shape, and the models'
// input with those proximities as extra columns.
#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include <tbb/parallel_for.h>

#include "refine/refine_parts.hpp"

namespace coseg::refine_parts {
namespace {

/// The input of cluster c's model on shape s: the features, then the
/// weighted proximities to every other cluster.
Eigen::MatrixXd modelInput(const RefineState& state, size_t s, int c, const Context& q) {
  const Eigen::Index d = state.d;
  Eigen::MatrixXd X(state.features[s].rows(), d + state.context.columns);
  X.leftCols(d) = state.features[s];
  Eigen::Index col = d;
  for (int c2 = 0; c2 < state.clusters; ++c2)
    if (c2 != c) X.col(col++) = state.options.contextWeight * q[s].col(c2);
  return X;
}

/// Shape s's proximities (#T x clusters) to each cluster: a multi-source
/// Dijkstra per cluster over the dual graph's centroid distances, cut off at
/// 6 sigma (proximity 0 beyond, and for a cluster absent from the shape).
Eigen::MatrixXd shapeContext(const RefineState& state, size_t s, const Eigen::VectorXi& labels) {
  const DualGraph& g = *state.graphs[s];
  const Eigen::VectorXd& step = state.context.centroidStep[s];
  const Eigen::Index n = g.nodeCount();
  const double sigma = state.options.contextScale * std::sqrt(std::max(g.area.cwiseMax(0.0).sum(), 1e-300));
  const double cutoff = 6 * sigma;
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(n, state.clusters);
  std::vector<double> dist(static_cast<size_t>(n));
  using Item = std::pair<double, int>;
  for (int c = 0; c < state.clusters; ++c) {
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
    std::fill(dist.begin(), dist.end(), std::numeric_limits<double>::infinity());
    for (Eigen::Index t = 0; t < n; ++t)
      if (labels[t] == c) dist[t] = 0, heap.push({0.0, static_cast<int>(t)});
    while (!heap.empty()) {
      const auto [dt, t] = heap.top();
      heap.pop();
      if (dt > dist[t]) continue;
      for (int i = g.offset[t]; i < g.offset[t + 1]; ++i) {
        const int u = g.neighbor[i];
        const double du = dt + step[g.edgeOf[i]];
        if (du < dist[u] && du <= cutoff) dist[u] = du, heap.push({du, u});
      }
    }
    for (Eigen::Index t = 0; t < n; ++t)
      if (std::isfinite(dist[t])) q(t, c) = std::exp(-dist[t] / sigma);
  }
  return q;
}

}  // namespace

ContextSetup contextSetup(const RefineState& state, const RefineOptions& options, int clusters, Eigen::Index d) {
  ContextSetup setup;
  setup.enabled = options.contextWeight > 0;
  if (!setup.enabled) return setup;
  setup.columns = clusters - 1;
  setup.centroidStep.resize(state.shapeCount);
  tbb::parallel_for(size_t(0), state.shapeCount, [&](size_t s) {
    if (state.owns(s)) setup.centroidStep[s] = centroidDistances(*state.graphs[s]);
  });
  setup.floor = Eigen::VectorXd::Zero(d + setup.columns);
  setup.floor.tail(setup.columns).setConstant(std::pow(options.contextFloor * options.contextWeight, 2));
  return setup;
}

Context labelContext(const RefineState& state, const Labels& labels) {
  if (!state.context.enabled) return {};
  // Each shape's on its owner, which alone reads it (its graph cuts, its
  // samples' rows); empty elsewhere.
  Context q(state.shapeCount);
  tbb::parallel_for(size_t(0), state.shapeCount, [&](size_t s) {
    if (state.owns(s)) q[s] = shapeContext(state, s, labels[s]);
  });
  return q;
}

void clusterRowsOf(const RefineState& state, size_t s, int c, const std::vector<Eigen::Index>& faces, const Context& q,
                   Eigen::Ref<Eigen::MatrixXd> rows) {
  const Eigen::Index d = state.d;
  for (size_t i = 0; i < faces.size(); ++i) {
    const Eigen::Index row = static_cast<Eigen::Index>(i), t = faces[i];
    rows.row(row).head(d) = state.features[s].row(t);
    if (q.empty()) continue;
    Eigen::Index col = d;
    for (int c2 = 0; c2 < state.clusters; ++c2)
      if (c2 != c) rows(row, col++) = state.options.contextWeight * q[s](t, c2);
  }
}

Eigen::VectorXd modelLogDensity(const RefineState& state, const GaussianMixture& model, size_t s, int c,
                                const Context& q) {
  return q.empty() ? model.logDensity(state.features[s]) : model.logDensity(modelInput(state, s, c, q));
}

}  // namespace coseg::refine_parts
