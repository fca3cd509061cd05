// SPDX-License-Identifier: GPL-3.0-or-later
// Over-segmentation into primitive patches; see include/coseg/patches.hpp.
#include "coseg/patches.hpp"

#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <queue>
#include <string>
#include <utility>
#include <vector>

#include "coseg/errors.hpp"
#include "coseg/spectral.hpp"
#include "patches/fuzzy_cut.hpp"
#include "coseg/random.hpp"

namespace coseg {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr bool kCoarseSelfLoops = false;
using MinQueue = std::priority_queue<std::pair<double, int>, std::vector<std::pair<double, int>>,
                                     std::greater<std::pair<double, int>>>;

struct EdgeTerms {
  Eigen::VectorXd angular;   // dAng(e)
  Eigen::VectorXd distance;  // dGeo(e)
  double meanAngular = 1, meanDistance = 1;
};

EdgeTerms edgeTerms(const DualGraph& g, const OverSegmentationOptions& o) {
  const int m = static_cast<int>(g.edges.size());
  EdgeTerms t;
  t.angular.resize(m);
  t.distance = centroidDistances(g);
  for (int e = 0; e < m; ++e) {
    const DualEdge& d = g.edges[e];
    const double eta = d.convex ? o.convexAngleFactor : 1.0;
    t.angular[e] = eta * (1.0 - std::cos(d.bend));
  }
  if (m > 0) {
    t.meanAngular = t.angular.mean();
    t.meanDistance = t.distance.mean();
  }
  // A flat mesh (or one of coincident centroids) has nothing to normalize by.
  if (!(t.meanAngular > 0)) t.meanAngular = 1;
  if (!(t.meanDistance > 0)) t.meanDistance = 1;
  return t;
}

void validate(const Mesh& mesh, const DualGraph& g, const OverSegmentationOptions& o) {
  if (g.nodeCount() != mesh.triangleCount() || static_cast<int>(g.component.size()) != mesh.triangleCount())
    throw InvalidInput("overSegment: dual graph has " + std::to_string(g.nodeCount()) + " nodes, mesh '" +
                       mesh.source + "' has " + std::to_string(mesh.triangleCount()) +
                       " triangles; build it with buildDualGraph(mesh)");
  if (static_cast<int>(g.offset.size()) != g.nodeCount() + 1)
    throw InvalidInput("overSegment: dual graph of '" + mesh.source + "' has no CSR adjacency");
  if (mesh.triangleCount() == 0) throw InvalidInput("overSegment: mesh '" + mesh.source + "' has no triangles");
  if (o.patches < 1) throw InvalidInput("overSegment: options.patches = " + std::to_string(o.patches) + ", must be >= 1");
  if (o.superFaces < 1)
    throw InvalidInput("overSegment: options.superFaces = " + std::to_string(o.superFaces) + ", must be >= 1");
  if (!(o.convexAngleFactor >= 0) || !(o.geodesicWeight >= 0 && o.geodesicWeight <= 1) ||
      !(o.fuzzyBandWidth >= 0) || !(o.minPatchArea >= 0 && o.minPatchArea < 1))
    throw InvalidInput(
        "overSegment: options out of range (convexAngleFactor >= 0, geodesicWeight in [0,1], "
        "fuzzyBandWidth >= 0, minPatchArea in [0,1))");
}

/// Lloyd-relaxed farthest-point Voronoi regions of one component on the dual
/// graph; writes region ids firstId.. into superOf and returns the count.
int growSuperFaces(const DualGraph& g, const std::vector<int>& faces, int count, const Eigen::VectorXd& step,
                   uint64_t seed, std::vector<int>& superOf, std::vector<double>& dist) {
  const int n = static_cast<int>(faces.size());
  count = std::max(1, std::min(count, n));
  std::vector<int> seeds;
  seeds.reserve(count);
  for (int f : faces) dist[f] = kInf;

  // Dijkstra from `sources`, relaxing only faces that get closer (incremental
  // farthest-point sampling and the final multi-source pass alike).
  auto relax = [&](const std::vector<int>& sources, const std::vector<int>& owners) {
    MinQueue queue;
    for (std::size_t s = 0; s < sources.size(); ++s) {
      dist[sources[s]] = 0;
      superOf[sources[s]] = owners[s];
      queue.emplace(0.0, sources[s]);
    }
    while (!queue.empty()) {
      auto [d, t] = queue.top();
      queue.pop();
      if (d > dist[t]) continue;
      for (int k = g.offset[t]; k < g.offset[t + 1]; ++k) {
        const int u = g.neighbor[k];
        const double nd = d + step[g.edgeOf[k]];
        if (nd < dist[u]) {
          dist[u] = nd;
          superOf[u] = superOf[t];
          queue.emplace(nd, u);
        }
      }
    }
  };

  random::SplitMix64 rng(seed);
  seeds.push_back(faces[rng.below(static_cast<uint64_t>(n))]);
  relax({seeds[0]}, {0});
  while (static_cast<int>(seeds.size()) < count) {
    int far = faces[0];
    for (int f : faces)
      if (dist[f] > dist[far]) far = f;
    if (!(dist[far] > 0)) break;  // every face is a seed already (or coincides with one)
    relax({far}, {static_cast<int>(seeds.size())});
    seeds.push_back(far);
  }
  const int regions = static_cast<int>(seeds.size());

  // One Lloyd step: re-seed each region at its face nearest the area centroid.
  std::vector<Eigen::Vector3d> centre(regions, Eigen::Vector3d::Zero());
  std::vector<double> mass(regions, 0.0);
  for (int f : faces) {
    const double a = g.area[f] + 1e-300;
    centre[superOf[f]] += a * g.centroid.row(f).transpose();
    mass[superOf[f]] += a;
  }
  std::vector<int> best(regions, -1);
  std::vector<double> bestDist(regions, kInf);
  for (int f : faces) {
    const int r = superOf[f];
    const double d = (g.centroid.row(f).transpose() - centre[r] / mass[r]).squaredNorm();
    if (d < bestDist[r]) bestDist[r] = d, best[r] = f;
  }
  std::vector<int> owners(regions);
  std::iota(owners.begin(), owners.end(), 0);
  for (int f : faces) dist[f] = kInf;
  relax(best, owners);
  return regions;
}

/// Splits every patch into its connected pieces and merges pieces smaller than
/// minArea[component] into the neighbour they share most affinity with, until
/// every label is one connected piece. Faces with label < 0 are left alone.
void enforceConnectedPatches(const DualGraph& g, const Eigen::VectorXd& w, const std::vector<double>& minArea,
                             std::vector<int>& label) {
  const int nt = g.nodeCount();
  std::vector<int> piece(nt), stack;
  for (int pass = 0; pass < 30; ++pass) {
    const bool splitOnly = pass == 29;  // last resort: guarantees connectivity
    std::fill(piece.begin(), piece.end(), -1);
    std::vector<double> pieceArea;
    std::vector<int> pieceLabel, pieceFirst;
    for (int s = 0; s < nt; ++s) {
      if (piece[s] >= 0 || label[s] < 0) continue;
      const int id = static_cast<int>(pieceArea.size());
      pieceArea.push_back(0);
      pieceLabel.push_back(label[s]);
      pieceFirst.push_back(s);
      piece[s] = id;
      stack.assign(1, s);
      while (!stack.empty()) {
        const int t = stack.back();
        stack.pop_back();
        pieceArea[id] += g.area[t];
        for (int k = g.offset[t]; k < g.offset[t + 1]; ++k) {
          const int u = g.neighbor[k];
          if (piece[u] < 0 && label[u] == label[s]) piece[u] = id, stack.push_back(u);
        }
      }
    }
    const int np = static_cast<int>(pieceArea.size());
    int maxLabel = -1;
    for (int l : pieceLabel) maxLabel = std::max(maxLabel, l);
    std::vector<int> primary(maxLabel + 1, -1);
    for (int p = 0; p < np; ++p) {
      int& q = primary[pieceLabel[p]];
      if (q < 0 || pieceArea[p] > pieceArea[q]) q = p;
    }
    std::vector<std::vector<int>> facesOf(np);
    for (int t = 0; t < nt; ++t)
      if (piece[t] >= 0) facesOf[piece[t]].push_back(t);
    // Small pieces first, smallest first; then the remaining strays get labels of their own.
    std::vector<int> order(np);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return pieceArea[a] < pieceArea[b]; });
    bool changed = false;
    int nextLabel = maxLabel + 1;
    for (int p : order) {
      const int comp = g.component[pieceFirst[p]];
      const bool small = pieceArea[p] < minArea[comp];
      const bool stray = primary[pieceLabel[p]] != p;
      if (!small && !stray) continue;
      const int own = label[pieceFirst[p]];
      int target = -1;
      if (small && !splitOnly) {
        // Merge into the neighbouring label sharing the most affinity (then
        // the longest boundary, then the lowest label, for determinism).
        std::vector<std::pair<int, std::pair<double, double>>> shared;
        for (int t : facesOf[p])
          for (int k = g.offset[t]; k < g.offset[t + 1]; ++k) {
            const int u = g.neighbor[k];
            if (label[u] == own || label[u] < 0) continue;
            const int e = g.edgeOf[k];
            auto it = std::find_if(shared.begin(), shared.end(), [&](auto& s) { return s.first == label[u]; });
            if (it == shared.end()) shared.push_back({label[u], {0.0, 0.0}}), it = shared.end() - 1;
            it->second.first += w[e];
            it->second.second += g.edges[e].length;
          }
        std::pair<double, double> best{-1, -1};
        for (auto& s : shared)
          if (s.second > best || (s.second == best && s.first < target)) best = s.second, target = s.first;
      }
      if (target < 0 && stray) target = nextLabel++;
      if (target < 0) continue;  // a small patch alone in its component stays
      for (int t : facesOf[p]) label[t] = target;
      changed = true;
    }
    if (!changed) return;
  }
}

}  // namespace

Eigen::VectorXd dualEdgeAffinity(const DualGraph& g, const OverSegmentationOptions& o) {
  const EdgeTerms t = edgeTerms(g, o);
  Eigen::VectorXd w(t.angular.size());
  for (Eigen::Index e = 0; e < w.size(); ++e) {
    const double D = (1 - o.geodesicWeight) * t.angular[e] / t.meanAngular +
                     o.geodesicWeight * t.distance[e] / t.meanDistance;
    // Katz & Tal's 1 / (1 + D) rather than exp(-D): the mean bend shrinks with
    // the edge length, so on fine meshes exp(-D) would underflow along every
    // noisy edge and cut the graph into numerically disconnected islands.
    w[e] = g.edges[e].length / (1.0 + D);
  }
  return w;
}

std::vector<PatchBoundary> patchBoundaries(const DualGraph& g, const OverSegmentation& patches,
                                           const Eigen::VectorXd& affinity) {
  const Eigen::VectorXi& pot = patches.patchOfTriangle;
  if (pot.size() != g.nodeCount() || affinity.size() != static_cast<Eigen::Index>(g.edges.size()))
    throw InvalidInput("patchBoundaries: " + std::to_string(pot.size()) + " patch ids and " +
                       std::to_string(affinity.size()) + " edge affinities for a graph of " +
                       std::to_string(g.nodeCount()) + " nodes and " + std::to_string(g.edges.size()) + " edges");
  std::vector<PatchBoundary> edges;  // one per dual edge between patches, then merged per pair
  for (std::size_t e = 0; e < g.edges.size(); ++e) {
    const int p = pot[g.edges[e].a], q = pot[g.edges[e].b];
    if (p == q || !(g.edges[e].length > 0)) continue;
    edges.push_back({std::min(p, q), std::max(p, q), affinity[static_cast<Eigen::Index>(e)], g.edges[e].length});
  }
  std::stable_sort(edges.begin(), edges.end(), [](const PatchBoundary& x, const PatchBoundary& y) {
    return std::make_pair(x.p, x.q) < std::make_pair(y.p, y.q);
  });
  std::vector<PatchBoundary> out;
  for (const PatchBoundary& b : edges) {
    if (out.empty() || out.back().p != b.p || out.back().q != b.q) {
      out.push_back(b);
    } else {
      out.back().affinity += b.affinity;
      out.back().length += b.length;
    }
  }
  return out;
}

OverSegmentation overSegment(const Mesh& mesh, const DualGraph& g, const OverSegmentationOptions& o,
                             std::uint64_t seed) {
  validate(mesh, g, o);
  const int nt = g.nodeCount();
  const EdgeTerms terms = edgeTerms(g, o);
  const Eigen::VectorXd w = dualEdgeAffinity(g, o);
  Eigen::VectorXd step(w.size());
  for (Eigen::Index e = 0; e < w.size(); ++e)
    step[e] = terms.distance[e] * (1 + terms.angular[e] / terms.meanAngular) + 1e-300;

  // Components and their areas; zero-area ones (isolated degenerate triangles)
  // tag along at the end.
  const int nc = g.componentCount;
  std::vector<std::vector<int>> facesOf(nc);
  std::vector<double> compArea(nc, 0.0);
  // Triangles without dual edges inside a larger component (degenerate ones
  // the dual graph links by vertex only) tag along too.
  std::vector<int> compSize(nc, 0);
  for (int t = 0; t < nt; ++t) ++compSize[g.component[t]];
  for (int t = 0; t < nt; ++t) {
    const bool isolated = g.offset[t + 1] == g.offset[t] && compSize[g.component[t]] > 1;
    if (isolated) continue;
    facesOf[g.component[t]].push_back(t);
    compArea[g.component[t]] += g.area[t];
  }
  std::vector<int> live;
  double liveArea = 0;
  for (int c = 0; c < nc; ++c)
    if (compArea[c] > 0) live.push_back(c), liveArea += compArea[c];

  // Patch budget by area (largest remainder), at least one per component.
  std::vector<int> budget(nc, 0);
  {
    const int spare = std::max(0, o.patches - static_cast<int>(live.size()));
    std::vector<std::pair<double, int>> remainder;
    int given = 0;
    for (int c : live) {
      const double share = spare * compArea[c] / liveArea;
      budget[c] = 1 + static_cast<int>(std::floor(share));
      given += budget[c] - 1;
      remainder.push_back({-(share - std::floor(share)), c});
    }
    std::sort(remainder.begin(), remainder.end());
    for (std::size_t i = 0; given < spare && i < remainder.size(); ++i, ++given) ++budget[remainder[i].second];
    for (int c : live) budget[c] = std::min<int>(budget[c], static_cast<int>(facesOf[c].size()));
  }

  std::vector<int> label(nt, -1), superOf(nt, -1);
  std::vector<double> dist(nt, kInf), minArea(nc, 0.0), bandRadius(nc, 0.0);
  int nextLabel = 0;
  for (int c : live) {
    const std::vector<int>& faces = facesOf[c];
    const int k = budget[c];
    minArea[c] = o.minPatchArea * compArea[c] / k;
    bandRadius[c] = o.fuzzyBandWidth * std::sqrt(compArea[c] / k);
    if (k == 1) {
      for (int f : faces) label[f] = nextLabel;
      ++nextLabel;
      continue;
    }
    const int superCount = std::max(k, static_cast<int>(std::lround(o.superFaces * compArea[c] / liveArea)));
    const int regions = growSuperFaces(g, faces, superCount, step, random::SplitMix64::seedFor(seed, 2 * c), superOf, dist);
    std::vector<int> patchOfRegion(regions);
    if (regions <= k) {
      std::iota(patchOfRegion.begin(), patchOfRegion.end(), 0);
    } else {
      // Coarse graph: diagonal = twice the affinity inside (volume kept).
      std::vector<Eigen::Triplet<double>> trip;
      for (int f : faces)
        for (int kk = g.offset[f]; kk < g.offset[f + 1]; ++kk) {
          const int u = g.neighbor[kk];
          if (u < f) continue;
          const double we = w[g.edgeOf[kk]];
          const int A = superOf[f], B = superOf[u];
          if (A == B) {
            if (kCoarseSelfLoops) trip.emplace_back(A, A, 2 * we);
          } else {
            trip.emplace_back(A, B, we);
            trip.emplace_back(B, A, we);
          }
        }
      Eigen::SparseMatrix<double> W(regions, regions);
      W.setFromTriplets(trip.begin(), trip.end());
      NormalizedCutOptions nco;
      nco.kmeans.restarts = o.kmeansRestarts;
      nco.degreeWeightedKMeans = true;
      nco.kmeans.seed = random::SplitMix64::seedFor(seed, 2 * c + 1);
      Eigen::VectorXi cl = normalizedCutClusters(W, k, nco);
      for (int r = 0; r < regions; ++r) patchOfRegion[r] = cl[r];
    }
    for (int f : faces) label[f] = nextLabel + patchOfRegion[superOf[f]];
    nextLabel += k;
  }

  enforceConnectedPatches(g, w, minArea, label);
  if (o.refineBoundaries && o.fuzzyBandWidth > 0) {
    refineBoundariesByFuzzyCuts(g, w, bandRadius, label);
    enforceConnectedPatches(g, w, minArea, label);
  }

  // Degenerate triangles: the patch of a triangle sharing a vertex.
  {
    std::vector<int> labelAtVertex(mesh.vertexCount(), -1);
    for (int t = 0; t < nt; ++t)
      if (label[t] >= 0)
        for (int j = 0; j < 3; ++j)
          if (labelAtVertex[mesh.F(t, j)] < 0) labelAtVertex[mesh.F(t, j)] = label[t];
    int maxLabel = -1;
    for (int l : label) maxLabel = std::max(maxLabel, l);
    for (int t = 0; t < nt; ++t) {
      if (label[t] >= 0) continue;
      for (int j = 0; j < 3 && label[t] < 0; ++j) label[t] = labelAtVertex[mesh.F(t, j)];
      if (label[t] < 0) label[t] = ++maxLabel;
    }
  }

  // Renumber in order of first triangle.
  OverSegmentation out;
  out.patchOfTriangle.resize(nt);
  std::vector<int> renumber;
  for (int t = 0; t < nt; ++t) {
    if (label[t] >= static_cast<int>(renumber.size())) renumber.resize(label[t] + 1, -1);
    if (renumber[label[t]] < 0) renumber[label[t]] = out.patchCount++;
    out.patchOfTriangle[t] = renumber[label[t]];
  }
  return out;
}

}  // namespace coseg
