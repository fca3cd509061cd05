// SPDX-License-Identifier: GPL-3.0-or-later
#include "coseg/dual_graph.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "mesh/union_find.hpp"

namespace coseg {

using detail::UnionFind;

// The most triangles around one edge that are all linked pairwise.
constexpr size_t kAllPairs = 8;

DualGraph buildDualGraph(const Mesh& mesh) {
  requireGeometry(mesh, "buildDualGraph");
  const int nt = mesh.triangleCount();
  DualGraph g;
  g.area.resize(nt);
  g.normal.setZero(nt, 3);
  g.centroid.resize(nt, 3);
  // A triangle is degenerate when its area is negligible against its longest
  // edge squared (slivers and repeated corners alike).
  std::vector<char> degenerate(nt, 0);
  for (int t = 0; t < nt; ++t) {
    const Eigen::Vector3d p0 = mesh.V.row(mesh.F(t, 0)), p1 = mesh.V.row(mesh.F(t, 1)), p2 = mesh.V.row(mesh.F(t, 2));
    const Eigen::Vector3d n = (p1 - p0).cross(p2 - p0);
    const double len = n.norm();
    g.area[t] = 0.5 * len;
    g.centroid.row(t) = (p0 + p1 + p2) / 3.0;
    const double longest2 = std::max({(p1 - p0).squaredNorm(), (p2 - p1).squaredNorm(), (p0 - p2).squaredNorm()});
    const bool repeated = mesh.F(t, 0) == mesh.F(t, 1) || mesh.F(t, 1) == mesh.F(t, 2) || mesh.F(t, 0) == mesh.F(t, 2);
    if (repeated || !(len > 1e-12 * longest2) || longest2 == 0) {
      degenerate[t] = 1;
    } else {
      g.normal.row(t) = n / len;
    }
  }
  g.totalArea = g.area.sum();

  // Half-edges keyed by their undirected vertex pair; sorting groups the
  // triangles around each mesh edge.
  struct HalfEdge {
    int lo, hi, tri;
    bool forward;  // lo -> hi in the triangle's winding
  };
  std::vector<HalfEdge> he;
  he.reserve(3 * static_cast<size_t>(nt));
  for (int t = 0; t < nt; ++t)
    for (int c = 0; c < 3; ++c) {
      const int u = mesh.F(t, c), v = mesh.F(t, (c + 1) % 3);
      if (u == v) continue;
      he.push_back({std::min(u, v), std::max(u, v), t, u < v});
    }
  std::sort(he.begin(), he.end(), [](const HalfEdge& a, const HalfEdge& b) {
    return a.lo != b.lo ? a.lo < b.lo : a.hi != b.hi ? a.hi < b.hi : a.tri < b.tri;
  });
  UnionFind uf(nt);
  for (size_t i = 0; i < he.size();) {
    size_t j = i;
    while (j < he.size() && he[j].lo == he[i].lo && he[j].hi == he[i].hi) ++j;
    const double length = (mesh.V.row(he[i].lo) - mesh.V.row(he[i].hi)).norm();
    // Every pair of triangles on this edge (more than one pair only at
    // non-manifold edges). Around an edge of more than kAllPairs triangles,
    // each is linked to the next in index order instead, so that the cost
    // stays linear in the triangles around it.
    const bool allPairs = j - i <= kAllPairs;
    for (size_t x = i; x < j; ++x)
      for (size_t y = x + 1; y < (allPairs ? j : std::min(j, x + 2)); ++y) {
        const int a = he[x].tri, b = he[y].tri;
        if (a == b) continue;
        uf.unite(a, b);
        if (degenerate[a] || degenerate[b]) continue;
        DualEdge e;
        e.a = std::min(a, b);
        e.b = std::max(a, b);
        e.length = length;
        Eigen::Vector3d na = g.normal.row(a), nb = g.normal.row(b);
        // Consistently oriented neighbours traverse the shared edge in
        // opposite directions; if not, one of them is flipped: compare the
        // normals as if it were not.
        if (he[x].forward == he[y].forward) nb = -nb;
        e.bend = std::acos(std::clamp(na.dot(nb), -1.0, 1.0));
        const Eigen::Vector3d ca = g.centroid.row(a), cb = g.centroid.row(b);
        const double side = na.dot(cb - ca) + nb.dot(ca - cb);
        e.convex = e.bend > 1e-9 && side < 0;
        g.edges.push_back(e);
      }
    i = j;
  }
  std::sort(g.edges.begin(), g.edges.end(),
            [](const DualEdge& p, const DualEdge& q) { return p.a != q.a ? p.a < q.a : p.b < q.b; });
  // Duplicate pairs (two triangles sharing two or three edges, e.g. duplicate
  // faces) keep one dual edge with the longest shared edge.
  std::vector<DualEdge> unique;
  unique.reserve(g.edges.size());
  for (const auto& e : g.edges) {
    if (!unique.empty() && unique.back().a == e.a && unique.back().b == e.b) {
      if (e.length > unique.back().length) unique.back() = e;
    } else {
      unique.push_back(e);
    }
  }
  g.edges.swap(unique);

  g.offset.assign(nt + 1, 0);
  for (const auto& e : g.edges) {
    ++g.offset[e.a + 1];
    ++g.offset[e.b + 1];
  }
  for (int t = 0; t < nt; ++t) g.offset[t + 1] += g.offset[t];
  g.neighbor.resize(g.offset[nt]);
  g.edgeOf.resize(g.offset[nt]);
  std::vector<int> fill(g.offset.begin(), g.offset.end() - 1);
  for (int k = 0; k < static_cast<int>(g.edges.size()); ++k) {
    const auto& e = g.edges[k];
    g.neighbor[fill[e.a]] = e.b;
    g.edgeOf[fill[e.a]++] = k;
    g.neighbor[fill[e.b]] = e.a;
    g.edgeOf[fill[e.b]++] = k;
  }

  g.component.resize(nt);
  std::vector<int> id(nt, -1);
  g.componentCount = 0;
  for (int t = 0; t < nt; ++t) {
    const int r = uf.find(t);
    if (id[r] < 0) id[r] = g.componentCount++;
    g.component[t] = id[r];
  }
  return g;
}

Eigen::VectorXd centroidDistances(const DualGraph& g) {
  Eigen::VectorXd step(static_cast<Eigen::Index>(g.edges.size()));
  for (size_t e = 0; e < g.edges.size(); ++e)
    step[static_cast<Eigen::Index>(e)] = (g.centroid.row(g.edges[e].a) - g.centroid.row(g.edges[e].b)).norm();
  return step;
}

}  // namespace coseg
