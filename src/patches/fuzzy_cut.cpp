// SPDX-License-Identifier: GPL-3.0-or-later
// Fuzzy-cut boundary refinement; see fuzzy_cut.hpp.
#include "patches/fuzzy_cut.hpp"

#include <maxflow/graph.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <utility>
#include <vector>

namespace coseg {

void refineBoundariesByFuzzyCuts(const DualGraph& g, const Eigen::VectorXd& w,
                                 const std::vector<double>& bandRadius, std::vector<int>& label) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const int nt = g.nodeCount();
  std::vector<std::pair<int, int>> pairs;
  int maxLabel = -1;
  for (int t = 0; t < nt; ++t) maxLabel = std::max(maxLabel, label[t]);
  for (const DualEdge& e : g.edges) {
    const int la = label[e.a], lb = label[e.b];
    if (la >= 0 && lb >= 0 && la != lb) pairs.emplace_back(std::min(la, lb), std::max(la, lb));
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  std::vector<double> labelArea(maxLabel + 1, 0.0);
  for (int t = 0; t < nt; ++t)
    if (label[t] >= 0) labelArea[label[t]] += g.area[t];

  // The distance from the boundary is walked between face centroids.
  const Eigen::VectorXd step = centroidDistances(g);

  std::vector<double> dist(nt, kInf);
  std::vector<int> node(nt, -1), touched, band;
  using MinQueue = std::priority_queue<std::pair<double, int>, std::vector<std::pair<double, int>>,
                                       std::greater<std::pair<double, int>>>;
  for (const auto& [A, B] : pairs) {
    touched.clear();
    MinQueue queue;
    for (const DualEdge& e : g.edges) {
      const int la = label[e.a], lb = label[e.b];
      if (!((la == A && lb == B) || (la == B && lb == A))) continue;
      for (int f : {e.a, e.b})
        if (dist[f] != 0) {
          if (dist[f] == kInf) touched.push_back(f);
          dist[f] = 0;
          queue.emplace(0.0, f);
        }
    }
    if (touched.empty()) continue;  // an earlier cut removed this boundary
    const double radius = bandRadius[g.component[touched[0]]];
    while (!queue.empty()) {
      auto [d, t] = queue.top();
      queue.pop();
      if (d > dist[t]) continue;
      for (int k = g.offset[t]; k < g.offset[t + 1]; ++k) {
        const int u = g.neighbor[k];
        if (label[u] != A && label[u] != B) continue;
        const double nd = d + step[g.edgeOf[k]];
        if (nd < radius && nd < dist[u]) {
          if (dist[u] == kInf) touched.push_back(u);
          dist[u] = nd;
          queue.emplace(nd, u);
        }
      }
    }
    // Each side gives at most half its area to the band, nearest faces first.
    band.clear();
    for (int side : {A, B}) {
      std::vector<std::pair<double, int>> faces;
      for (int f : touched)
        if (label[f] == side) faces.emplace_back(dist[f], f);
      std::sort(faces.begin(), faces.end());
      double taken = 0;
      for (const auto& [d, f] : faces) {
        if (taken + g.area[f] > 0.5 * labelArea[side]) break;
        taken += g.area[f];
        band.push_back(f);
      }
    }
    for (int f : touched) dist[f] = kInf;
    if (band.empty()) continue;
    const int m = static_cast<int>(band.size());
    for (int i = 0; i < m; ++i) node[band[i]] = i;

    maxflow::Graph<double, double, double> flow(m, 3 * m);
    flow.add_node(m);
    for (int i = 0; i < m; ++i) {
      const int f = band[i];
      double toSource = 0, toSink = 0;
      for (int k = g.offset[f]; k < g.offset[f + 1]; ++k) {
        const int u = g.neighbor[k];
        const double cap = w[g.edgeOf[k]];
        if (node[u] >= 0) {
          if (u > f) flow.add_edge(i, node[u], cap, cap);
        } else if (label[u] == A) {
          toSource += cap;
        } else if (label[u] == B) {
          toSink += cap;
        }
      }
      flow.add_tweights(i, toSource, toSink);
    }
    flow.maxflow();
    using Flow = maxflow::Graph<double, double, double>;
    for (int i = 0; i < m; ++i) {
      const int f = band[i];
      const int before = label[f];
      // Faces the cut leaves undecided keep their label.
      const auto seg = flow.what_segment(i, before == A ? Flow::SOURCE : Flow::SINK);
      const int after = seg == Flow::SOURCE ? A : B;
      if (after != before) {
        labelArea[before] -= g.area[f];
        labelArea[after] += g.area[f];
        label[f] = after;
      }
    }
    for (int f : band) node[f] = -1;
  }
}

}  // namespace coseg
