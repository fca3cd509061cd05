// SPDX-License-Identifier: GPL-3.0-or-later
// Over-segmentation of the synthetic families: every patch connected, and
// most of the planted part-boundary length on patch boundaries.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "coseg/dual_graph.hpp"
#include "coseg/patches.hpp"
#include "coseg/synthetic.hpp"

namespace {

// Share of the planted boundary length (dual edges between two parts) whose
// edge has a patch boundary within `rings` steps on the dual graph of one of
// its triangles (rings 0: the edge itself is a patch boundary).
double recall(const coseg::DualGraph& g, const Eigen::VectorXi& part, const Eigen::VectorXi& patch, int rings) {
  const int n = g.nodeCount();
  std::vector<int> dist(n, -1), frontier;
  for (int t = 0; t < n; ++t)
    for (int k = g.offset[t]; k < g.offset[t + 1]; ++k)
      if (patch[g.neighbor[k]] != patch[t]) {
        dist[t] = 0;
        frontier.push_back(t);
        break;
      }
  for (int r = 1; r <= rings; ++r) {
    std::vector<int> next;
    for (int t : frontier)
      for (int k = g.offset[t]; k < g.offset[t + 1]; ++k)
        if (dist[g.neighbor[k]] < 0) dist[g.neighbor[k]] = r, next.push_back(g.neighbor[k]);
    frontier.swap(next);
  }
  double total = 0, hit = 0;
  for (const auto& e : g.edges) {
    if (part[e.a] == part[e.b]) continue;
    total += e.length;
    const bool found = rings == 0 ? patch[e.a] != patch[e.b] : (dist[e.a] >= 0 || dist[e.b] >= 0);
    if (found) hit += e.length;
  }
  return total > 0 ? hit / total : 1.0;
}

// Number of connected pieces of every patch (over dual edges).
std::vector<int> piecesPerPatch(const coseg::DualGraph& g, const coseg::OverSegmentation& s) {
  std::vector<int> seen(g.nodeCount(), 0), pieces(s.patchCount, 0), stack;
  for (int r = 0; r < g.nodeCount(); ++r) {
    if (seen[r]) continue;
    ++pieces[s.patchOfTriangle[r]];
    seen[r] = 1;
    stack.assign(1, r);
    while (!stack.empty()) {
      const int t = stack.back();
      stack.pop_back();
      for (int k = g.offset[t]; k < g.offset[t + 1]; ++k) {
        const int u = g.neighbor[k];
        if (!seen[u] && s.patchOfTriangle[u] == s.patchOfTriangle[t]) seen[u] = 1, stack.push_back(u);
      }
    }
  }
  return pieces;
}

// The default over-segmentation of 6 members (2,000-8,000 faces, seed 11) of
// each family. Goblets are exact profile grids, and their part boundaries are
// exact rings of edges: patch boundaries take all of them. The implicit kinds
// (table, animal) are smooth unions whose labels go to the nearest primitive
// at each triangle's centroid, a staircase across the blended crease; the
// patch boundaries follow the crease, within one triangle of that staircase
// (measured 2026-12-16, mean over members: exact 0.58 / 0.50 / 1.00, within
// one ring 1.00 / 0.98 / 1.00 for table / animal / goblet).
TEST(SyntheticPatches, PatchesAreConnectedAndPlantedBoundariesLieOnPatchBoundaries) {
  for (auto kind : {coseg::SyntheticKind::Table, coseg::SyntheticKind::Animal, coseg::SyntheticKind::Goblet}) {
    coseg::SyntheticOptions so;
    so.kind = kind;
    so.shapes = 6;
    so.minFaces = 2000;
    so.maxFaces = 8000;
    so.seed = 11;
    const auto family = coseg::syntheticFamily(so);
    const std::string name = coseg::syntheticKindName(kind);
    double exact = 0, ring = 0;
    for (const auto& m : family) {
      const coseg::DualGraph g = coseg::buildDualGraph(m.mesh);
      const coseg::OverSegmentation s = coseg::overSegment(m.mesh, g);
      const std::vector<int> pieces = piecesPerPatch(g, s);
      for (int p = 0; p < s.patchCount; ++p) EXPECT_EQ(pieces[p], 1) << m.name << " patch " << p;
      exact += recall(g, m.labels, s.patchOfTriangle, 0) / family.size();
      ring += recall(g, m.labels, s.patchOfTriangle, 1) / family.size();
    }
    RecordProperty(name + "_recall_exact", std::to_string(exact));
    RecordProperty(name + "_recall_one_ring", std::to_string(ring));
    EXPECT_GE(ring, 0.9) << name;
    EXPECT_GE(exact, kind == coseg::SyntheticKind::Goblet ? 0.95 : 0.45) << name;
  }
}

}  // namespace
