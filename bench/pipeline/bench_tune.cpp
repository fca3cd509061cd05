// SPDX-License-Identifier: GPL-3.0-or-later
// A tuning harness: runs named variants of the default options on real
// categories, preparing each category's shapes (descriptors, patches) once
// per distinct per-shape setting, and prints initial and final accuracy per
// variant and category. Used to choose the defaults; see docs/tuning.md.
//
// usage: bench_tune PSB_DIR CATEGORIES(comma) VARIANT[,VARIANT...] [MAX_SHAPES]
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <Eigen/Eigenvalues>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <tuple>

#include "coseg/dataset.hpp"
#include "coseg/eval.hpp"
#include "coseg/pipeline.hpp"
#include "coseg/spectral.hpp"

using namespace coseg;

namespace {

struct Variant {
  bool perShape;  // changes descriptors or patches: needs its own preparation
  std::function<void(RunOptions&)> apply;
  // Optional: edits (a copy of) the prepared descriptors, e.g. zeroes a
  // column so that both stages ignore it.
  std::function<void(FaceDescriptors&)> columns = {};
  // Refine from the ground truth instead of the initial co-segmentation: an
  // upper bound on what the refinement's features can hold.
  bool fromTruth = false;
  // Optional second refinement from the first one's labels, with these options.
  std::function<void(RunOptions&)> second = {};
  // Score each patch's majority truth label: the patches' ceiling.
  bool patchOracle = false;
  // Several runs (each edits a copy of the variant's options); the one of
  // least final energy (or, with pickByCrease, of highest creaseScore) is
  // kept. Prints energy:accuracy:crease per run and the best accuracy.
  std::vector<std::function<void(RunOptions&)>> restarts = {};
  // > 0: that many runs (seeds 1..N); their patch labels (area majority per
  // primitive patch) give a co-association matrix, clustered by a k-way
  // normalized cut; the default refinement runs from that labeling.
  int consensus = 0;
  // With restarts: keep the run of highest creaseScore instead of least energy.
  bool pickByCrease = false;
  // With restarts: keep the medoid run, whose labels agree most (mean Rand
  // index over the shapes) with the other runs'; overrides pickByCrease.
  bool pickMedoid = false;
  // > 0: the run uses k + extraClusters clusters, and the cluster pair whose
  // shared boundary is the least concave over the set is merged until k
  // remain (then `second`, if any, refines from the merged labels).
  int extraClusters = 0;
  // Optional: like `columns`, with the shape's dual graph (for columns
  // derived from the surface, e.g. diffused descriptors).
  std::function<void(const DualGraph&, FaceDescriptors&)> graphColumns = {};
  // With fromTruth: this share of each shape's primitive patches starts with
  // a random label instead of the truth (seeded, the same for every variant).
  double truthNoise = 0.0;
  // Session 9: > 0: the initial co-segmentation makes this many clusters
  // (at most k); the refinement runs with k, and its split-and-merge moves
  // may refill the empty clusters, one a round (divisive). -1: ceil(k / 2).
  int initialClusters = 0;
  // Session 9: edits (a copy of) each shape's primitive patches, e.g. merges
  // them into super-patches before the initial stage.
  std::function<void(const DualGraph&, const FaceDescriptors&, OverSegmentation&)> patchEdit = {};
  // Session 9: print, per adjacent patch pair, the smoothness b of their
  // shared boundary against whether their majority truth labels agree.
  bool boundaryStats = false;
  // Session 9: with fromTruth: one structured error in the start. The two
  // truth parts of longest shared boundary (over the set) are merged, and
  // the biggest other part is split in two by its faces' first HKS column
  // (standardized per shape, at the part's area-weighted median on each
  // shape); the freed label takes the split's upper half.
  bool truthSplitMerge = false;
  // Session 10: print the truth's presence (per part, the shapes where it
  // holds >= 2% of the area; the sum capped at half the shapes, as the
  // split-and-merge moves' guard counts it) and its exclusivity (over part
  // pairs, the shapes where the rarer is present without the other).
  bool truthPresence = false;
  // Session 11: print, per Extra column, its area-weighted mean and standard
  // deviation on each truth part (pooled over the shapes).
  bool columnStats = false;
};

// Per patch, the label of most area among its faces (negative labels are
// ignored; ties and patches without a label go to the lowest label).
Eigen::VectorXi patchMajority(const OverSegmentation& p, const Eigen::VectorXd& area, const std::function<int(int)>& labelOf,
                              int labels) {
  Eigen::MatrixXd vote = Eigen::MatrixXd::Zero(p.patchCount, labels);
  for (Eigen::Index t = 0; t < p.patchOfTriangle.size(); ++t) {
    const int l = labelOf(static_cast<int>(t));
    if (l >= 0 && l < labels) vote(p.patchOfTriangle[t], l) += area[t];
  }
  Eigen::VectorXi out(p.patchCount);
  for (int q = 0; q < p.patchCount; ++q) {
    Eigen::Index b;
    vote.row(q).maxCoeff(&b);
    out[q] = static_cast<int>(b);
  }
  return out;
}

// Per shape, per label in [0, labels): whether the label holds at least 2%
// of the shape's area, as the split-and-merge moves' presence guard counts
// it (refine.hpp). labelOf(shape, triangle); other labels are ignored.
std::vector<std::vector<char>> presentIn(const std::vector<PreparedShape>& prepared,
                                         const std::function<int(int, int)>& labelOf, int labels) {
  std::vector<std::vector<char>> present(prepared.size(), std::vector<char>(labels, 0));
  for (size_t i = 0; i < prepared.size(); ++i) {
    const Eigen::VectorXd& area = prepared[i].graph.area;
    std::vector<double> share(labels, 0.0);
    for (Eigen::Index t = 0; t < area.size(); ++t) {
      const int l = labelOf(static_cast<int>(i), static_cast<int>(t));
      if (l >= 0 && l < labels) share[l] += area[t];
    }
    const double total = area.sum();
    for (int l = 0; l < labels; ++l) present[i][l] = share[l] > 0 && share[l] >= 0.02 * total;
  }
  return present;
}

// Session 9: per patch, the area-weighted mean of the SDF and the five HKS
// columns, each standardized on the shape (area-weighted), scaled so that
// d^2 = 0.3 dSDF^2 + 0.5 mean_j dHKS_j^2 (the initial stage's weights).
Eigen::MatrixXd patchMeans(const DualGraph& g, const FaceDescriptors& d, const Eigen::VectorXi& patchOf, int patches) {
  std::vector<int> cols;
  std::vector<double> scale;
  for (size_t c = 0; c < d.names.size(); ++c) {
    if (d.names[c] == "sdf") cols.push_back(static_cast<int>(c)), scale.push_back(std::sqrt(0.3));
    if (d.names[c].rfind("hks", 0) == 0) cols.push_back(static_cast<int>(c)), scale.push_back(std::sqrt(0.5 / 5));
  }
  const double A = g.totalArea;
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(patches, static_cast<Eigen::Index>(cols.size()) + 1);
  for (size_t j = 0; j < cols.size(); ++j) {
    const Eigen::VectorXd f = d.values.col(cols[j]);
    const double mean = g.area.dot(f) / A;
    const double sd = std::sqrt(std::max(1e-24, g.area.dot((f.array() - mean).square().matrix()) / A));
    for (Eigen::Index t = 0; t < f.size(); ++t) out(patchOf[t], j) += g.area[t] * (f[t] - mean) / sd * scale[j];
  }
  const Eigen::Index last = out.cols() - 1;
  for (Eigen::Index t = 0; t < patchOf.size(); ++t) out(patchOf[t], last) += g.area[t];
  for (int q = 0; q < patches; ++q)
    if (out(q, last) > 0) out.row(q).head(last) /= out(q, last);
  return out;  // last column: the patch's area
}

// Session 9: super-patches. Adjacent patches of one shape are merged, the
// pair of smoothest shared boundary first (b = sum w(e) / sum length over
// it, w the over-segmentation's affinity: near 1 on smooth surface, low
// along creases), while b >= tau and more than minPatches remain.
// With maxDistance > 0, only pairs whose descriptor means (patchMeans) are
// within that distance are merged.
std::function<void(const DualGraph&, const FaceDescriptors&, OverSegmentation&)> mergeSmoothPatches(double tau, int minPatches,
                                                                                                  double maxDistance = 0) {
  return [=](const DualGraph& g, const FaceDescriptors& desc, OverSegmentation& p) {
    std::map<std::pair<int, int>, PatchBoundary> bd;  // by (p, q)
    for (const PatchBoundary& x : patchBoundaries(g, p, dualEdgeAffinity(g))) bd[{x.p, x.q}] = x;
    Eigen::MatrixXd means = patchMeans(g, desc, p.patchOfTriangle, p.patchCount);
    const Eigen::Index last = means.cols() - 1;
    auto distance = [&](int a, int b) { return (means.row(a).head(last) - means.row(b).head(last)).norm(); };
    std::vector<int> root(p.patchCount);
    for (int i = 0; i < p.patchCount; ++i) root[i] = i;
    int count = p.patchCount;
    while (count > minPatches) {
      double best = -1;
      std::pair<int, int> pick{-1, -1};
      for (const auto& [key, v] : bd)
        if (v.length > 0 && v.smoothness() > best && (maxDistance <= 0 || distance(key.first, key.second) <= maxDistance))
          best = v.smoothness(), pick = key;
      if (pick.first < 0 || best < tau) break;
      const int a = pick.first, b = pick.second;  // b into a
      const double wa = means(a, last), wb = means(b, last);
      if (wa + wb > 0) means.row(a).head(last) = (wa * means.row(a).head(last) + wb * means.row(b).head(last)) / (wa + wb);
      means(a, last) = wa + wb;
      for (auto& r : root)
        if (r == b) r = a;
      std::map<std::pair<int, int>, PatchBoundary> next;
      for (const auto& [key, v] : bd) {
        int x = key.first == b ? a : key.first, y = key.second == b ? a : key.second;
        if (x == y) continue;
        if (x > y) std::swap(x, y);
        PatchBoundary& merged = next[{x, y}];
        merged.p = x, merged.q = y;
        merged.affinity += v.affinity;
        merged.length += v.length;
      }
      bd = std::move(next);
      --count;
    }
    std::map<int, int> dense;
    Eigen::VectorXi out(p.patchOfTriangle.size());
    for (Eigen::Index t = 0; t < out.size(); ++t) {
      const int r = root[p.patchOfTriangle[t]];
      auto it = dense.emplace(r, static_cast<int>(dense.size())).first;
      out[t] = it->second;
    }
    p.patchOfTriangle = out;
    p.patchCount = static_cast<int>(dense.size());
  };
}

// Session 8: a face-level diffusion of column `name`, u = (M + t L)^-1 M f
// with L the dual graph's finite-volume Laplacian (weights edge length /
// centroid distance), M the face areas and t = (c sqrt(A))^2: the
// descriptor's mean over a geodesic neighbourhood of radius ~ c sqrt(A).
// Appended as Extra columns "d<name><c*100>".
// Appends named columns of the Extra kind to the descriptors.
void appendExtraColumns(FaceDescriptors& d, const std::vector<std::pair<std::string, Eigen::VectorXd>>& added) {
  const int n = static_cast<int>(d.values.rows());
  Eigen::MatrixXd values(n, d.columns() + static_cast<int>(added.size()));
  values.leftCols(d.columns()) = d.values;
  for (size_t j = 0; j < added.size(); ++j) {
    values.col(d.columns() + static_cast<int>(j)) = added[j].second;
    d.names.push_back(added[j].first);
    d.kinds.push_back(DescriptorKind::Extra);
  }
  d.values = std::move(values);
}

// The face centroids of a dual graph bucketed in cubes of a given side; each
// query visits the 27 cubes around a point, so it finds every centroid within
// one side of it.
struct CentroidGrid {
  CentroidGrid(const DualGraph& g, double side) : side(side) {
    for (int t = 0; t < g.nodeCount(); ++t) cells[cell(g.centroid.row(t))].push_back(t);
  }
  std::tuple<long, long, long> cell(const Eigen::RowVector3d& x) const {
    return std::make_tuple(static_cast<long>(std::floor(x[0] / side)), static_cast<long>(std::floor(x[1] / side)),
                           static_cast<long>(std::floor(x[2] / side)));
  }
  template <class F>
  void around(const Eigen::RowVector3d& x, F&& visit) const {
    const auto [cx, cy, cz] = cell(x);
    for (long i = cx - 1; i <= cx + 1; ++i)
      for (long j = cy - 1; j <= cy + 1; ++j)
        for (long k = cz - 1; k <= cz + 1; ++k) {
          auto it = cells.find(std::make_tuple(i, j, k));
          if (it != cells.end())
            for (int u : it->second) visit(u);
        }
  }
  double side;
  std::map<std::tuple<long, long, long>, std::vector<int>> cells;
};

std::function<void(const DualGraph&, FaceDescriptors&)> diffuseColumns(std::vector<std::string> names,
                                                                       std::vector<double> scales) {
  return [=](const DualGraph& g, FaceDescriptors& d) {
    const int n = g.nodeCount();
    const Eigen::VectorXd dist = centroidDistances(g);
    std::vector<Eigen::Triplet<double>> lap;
    for (size_t e = 0; e < g.edges.size(); ++e) {
      const double w = g.edges[e].length / std::max(dist[e], 1e-12);
      const int a = g.edges[e].a, b = g.edges[e].b;
      lap.emplace_back(a, a, w);
      lap.emplace_back(b, b, w);
      lap.emplace_back(a, b, -w);
      lap.emplace_back(b, a, -w);
    }
    Eigen::SparseMatrix<double> L(n, n);
    L.setFromTriplets(lap.begin(), lap.end());
    std::vector<std::pair<std::string, Eigen::VectorXd>> added;
    for (double c : scales) {
      const double t = c * c * g.totalArea;
      Eigen::SparseMatrix<double> A = t * L;
      for (int i = 0; i < n; ++i) A.coeffRef(i, i) += std::max(g.area[i], 1e-300);
      Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(A);
      for (const auto& name : names)
        for (int col = 0; col < d.columns(); ++col)
          if (d.names[col] == name) {
            const Eigen::VectorXd rhs = g.area.cwiseProduct(d.values.col(col));
            added.emplace_back("d" + name + std::to_string(static_cast<int>(std::lround(100 * c))), solver.solve(rhs));
          }
    }
    appendExtraColumns(d, added);
  };
}

// Session 11: local shape by PCA. For every face, the area-weighted
// covariance of the centroids of the faces within Euclidean distance
// c sqrt(A) of its centroid (A the shape's area), at each scale c; its
// eigenvalues l1 >= l2 >= l3 give the linearity (l1 - l2) / l1 (a finger, a
// leg) and the planarity (l2 - l3) / l1 (a palm, a seat). The scattering
// l3 / l1 = 1 - both is left out (it would make the columns dependent).
std::function<void(const DualGraph&, FaceDescriptors&)> pcaColumns(std::vector<double> scales) {
  return [=](const DualGraph& g, FaceDescriptors& d) {
    const int n = g.nodeCount();
    std::vector<std::pair<std::string, Eigen::VectorXd>> added;
    for (double c : scales) {
      const double r = c * std::sqrt(std::max(g.totalArea, 1e-300));
      const CentroidGrid grid(g, r);
      Eigen::VectorXd lin(n), pla(n);
      tbb::parallel_for(0, n, [&](int t) {
        const Eigen::RowVector3d x = g.centroid.row(t);
        double w = 0;
        Eigen::Vector3d m = Eigen::Vector3d::Zero();
        Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
        grid.around(x, [&](int u) {
          const Eigen::Vector3d y = (g.centroid.row(u) - x).transpose();
          if (y.squaredNorm() > r * r) return;
          const double a = std::max(g.area[u], 0.0);
          w += a;
          m += a * y;
          S += a * y * y.transpose();
        });
        lin[t] = pla[t] = 0;
        if (w <= 0) return;
        m /= w;
        const Eigen::Matrix3d C = S / w - m * m.transpose();
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
        es.computeDirect(C, Eigen::EigenvaluesOnly);
        const Eigen::Vector3d l = es.eigenvalues().cwiseMax(0.0);  // ascending
        if (l[2] <= 0) return;
        lin[t] = (l[2] - l[1]) / l[2];
        pla[t] = (l[1] - l[0]) / l[2];
      });
      const std::string tag = std::to_string(static_cast<int>(std::lround(100 * c)));
      added.emplace_back("lin" + tag, lin);
      added.emplace_back("pla" + tag, pla);
    }
    appendExtraColumns(d, added);
  };
}

// Session 11: branches. For every face, the faces whose centroids lie in the
// spherical shell r (1 +- 0.25) around its centroid (r = c sqrt(A)), grouped
// into connected pieces along the dual graph; the column is the effective
// number of pieces (sum a)^2 / sum a^2 over their areas a: about 1 at a tip
// or on a plate, 2 along a limb, 3-4 where limbs meet (a plier's pivot).
std::function<void(const DualGraph&, FaceDescriptors&)> branchColumns(std::vector<double> scales) {
  return [=](const DualGraph& g, FaceDescriptors& d) {
    const int n = g.nodeCount();
    std::vector<std::pair<std::string, Eigen::VectorXd>> added;
    for (double c : scales) {
      const double r = c * std::sqrt(std::max(g.totalArea, 1e-300));
      const double lo = 0.75 * r, hi = 1.25 * r;
      const CentroidGrid grid(g, hi);
      Eigen::VectorXd out(n);
      tbb::enumerable_thread_specific<std::vector<int>> marks([n] { return std::vector<int>(n, -1); });
      tbb::parallel_for(0, n, [&](int t) {
        std::vector<int>& mark = marks.local();  // -1 outside, -2 in the shell unvisited, >= 0 visited
        const Eigen::RowVector3d x = g.centroid.row(t);
        std::vector<int> shell;
        grid.around(x, [&](int u) {
          const double dist = (g.centroid.row(u) - x).norm();
          if (dist >= lo && dist <= hi) {
            shell.push_back(u);
            mark[u] = -2;
          }
        });
        double sum = 0, sumSq = 0;
        std::vector<int> stack;
        for (int u : shell) {
          if (mark[u] != -2) continue;
          double a = 0;
          stack.push_back(u);
          mark[u] = 0;
          while (!stack.empty()) {
            const int v = stack.back();
            stack.pop_back();
            a += std::max(g.area[v], 0.0);
            for (int e = g.offset[v]; e < g.offset[v + 1]; ++e) {
              const int w = g.neighbor[e];
              if (mark[w] == -2) {
                mark[w] = 0;
                stack.push_back(w);
              }
            }
          }
          sum += a;
          sumSq += a * a;
        }
        for (int u : shell) mark[u] = -1;
        out[t] = sumSq > 0 ? sum * sum / sumSq : 0.0;
      });
      added.emplace_back("br" + std::to_string(static_cast<int>(std::lround(100 * c))), out);
    }
    appendExtraColumns(d, added);
  };
}

// Zeroes the named columns (a constant column carries nothing in either stage).
std::function<void(FaceDescriptors&)> zeroColumns(std::vector<std::string> names) {
  return [names](FaceDescriptors& d) {
    for (int c = 0; c < d.columns(); ++c)
      for (const auto& n : names)
        if (d.names[c] == n) d.values.col(c).setZero();
  };
}

std::map<std::string, Variant> variants() {
  std::map<std::string, Variant> v;
  v["default"] = {false, [](RunOptions&) {}};
  v["iter0"] = {false, [](RunOptions& o) { o.iterations = 0; }};
  v["iter1"] = {false, [](RunOptions& o) { o.iterations = 1; }};
  v["iter2"] = {false, [](RunOptions& o) { o.iterations = 2; }};
  for (double w : {1.0, 2.0, 8.0, 16.0})
    v["omega" + std::to_string(int(w))] = {false, [w](RunOptions& o) { o.refine.smoothness = w; }};
  v["uniformprior"] = {false, [](RunOptions& o) { o.refine.prior = ClusterPrior::Uniform; }};
  v["gmm1"] = {false, [](RunOptions& o) { o.refine.gmm.components = 1; }};
  v["gmm5"] = {false, [](RunOptions& o) { o.refine.gmm.components = 5; }};
  v["gmm1omega16"] = {false, [](RunOptions& o) {
    o.refine.gmm.components = 1;
    o.refine.smoothness = 16;
  }};
  v["gmm1omega32"] = {false, [](RunOptions& o) {
    o.refine.gmm.components = 1;
    o.refine.smoothness = 32;
  }};
  v["gmm1omega16uniform"] = {false, [](RunOptions& o) {
    o.refine.gmm.components = 1;
    o.refine.smoothness = 16;
    o.refine.prior = ClusterPrior::Uniform;
  }};
  v["gmm1omega16it2"] = {false, [](RunOptions& o) {
    o.refine.gmm.components = 1;
    o.refine.smoothness = 16;
    o.iterations = 2;
  }};
  v["omega64"] = {false, [](RunOptions& o) { o.refine.smoothness = 64; }};
  v["omega128"] = {false, [](RunOptions& o) { o.refine.smoothness = 128; }};
  v["iter10"] = {false, [](RunOptions& o) { o.iterations = 10; }};
  v["gmm3"] = {false, [](RunOptions& o) { o.refine.gmm.components = 3; }};
  v["nosc"] = {false, [](RunOptions& o) {
    o.initial.weights[3] = 0;
    o.refine.weights[3] = 0;
  }};
  v["nocf"] = {false, [](RunOptions& o) {
    o.initial.weights[1] = 0;
    o.refine.weights[1] = 0;
  }};
  v["noscnocf"] = {false, [](RunOptions& o) {
    o.initial.weights[1] = o.initial.weights[3] = 0;
    o.refine.weights[1] = o.refine.weights[3] = 0;
  }};
  v["refnoscnocf"] = {false, [](RunOptions& o) { o.refine.weights[1] = o.refine.weights[3] = 0; }};
  v["gmm2omega8"] = {false, [](RunOptions& o) {
    o.refine.gmm.components = 2;
    o.refine.smoothness = 8;
  }};
  v["refnointrinsic"] = {false, [](RunOptions& o) { o.refine.weights = {0, 0, 0.7, 0.7, 0, 0}; }};
  v["convex03"] = {false, [](RunOptions& o) { o.refine.convexBendScale = 0.3; }};
  v["initarea"] = {false, [](RunOptions& o) { o.initial.areaWeighted = true; }};
  v["initglobalsigma"] = {false, [](RunOptions& o) { o.initial.scaleNeighbor = 0; }};
  v["initbins32"] = {false, [](RunOptions& o) { o.initial.bins = 32; }};
  v["initbins8"] = {false, [](RunOptions& o) { o.initial.bins = 8; }};
  v["initeq"] = {false, [](RunOptions& o) { o.initial.weights = {1, 1, 1, 1, 0, 0}; }};
  v["initsdf"] = {false, [](RunOptions& o) { o.initial.weights = {0.3, 0.3, 0.7, 0.7, 0, 0}; }};
  v["patches15"] = {true, [](RunOptions& o) { o.patches.patches = 15; }};
  v["patches50"] = {true, [](RunOptions& o) { o.patches.patches = 50; }};
  v["nofuzzy"] = {true, [](RunOptions& o) { o.patches.refineBoundaries = false; }};
  v["oracle"] = {false, [](RunOptions&) {}, {}, true};
  v["scgeo"] = {false, [](RunOptions& o) {
    o.initial.weights[3] = 0.3;
    o.refine.weights[3] = 0.7;
  }, zeroColumns({"sc3", "sc4"})};
  v["scabs"] = {false, [](RunOptions& o) {
    o.initial.weights[3] = 0.3;
    o.refine.weights[3] = 0.7;
  }, zeroColumns({"sc3"})};
  v["refscgeo"] = {false, [](RunOptions& o) { o.refine.weights[3] = 0.7; }, zeroColumns({"sc3", "sc4"})};
  v["refscabs"] = {false, [](RunOptions& o) { o.refine.weights[3] = 0.7; }, zeroColumns({"sc3"})};
  v["oraclescabs"] = {false, [](RunOptions& o) { o.refine.weights[3] = 0.7; }, zeroColumns({"sc3"}), true};
  auto all4 = [](RunOptions& o) { o.refine.weights = {0.3, 0.3, 0.7, 0.7, 0, 0}; };
  for (double w : {8.0, 16.0, 64.0})
    v["oracleallomega" + std::to_string(int(w))] = {false, [=](RunOptions& o) { all4(o); o.refine.smoothness = w; }, {}, true};
  v["oracleallgmm3"] = {false, [=](RunOptions& o) { all4(o); o.refine.gmm.components = 3; }, {}, true};
  v["oracleallit1"] = {false, [=](RunOptions& o) { all4(o); o.iterations = 1; }, {}, true};
  v["oraclealluniform"] = {false, [=](RunOptions& o) { all4(o); o.refine.prior = ClusterPrior::Uniform; }, {}, true};
  v["refall"] = {false, all4};
  v["refallgmm3"] = {false, [=](RunOptions& o) { all4(o); o.refine.gmm.components = 3; }};
  v["paper"] = {false, [=](RunOptions& o) {
    all4(o);
    o.initial.weights = {0.7, 0.7, 0.3, 0.3, 0, 0};
    o.refine.gmm.components = 3;
  }};
  v["then3"] = {false, [](RunOptions&) {}, {}, false, [=](RunOptions& o) { all4(o); o.refine.gmm.components = 3; }};
  v["then3it2"] = {false, [](RunOptions& o) { o.iterations = 2; }, {}, false, [=](RunOptions& o) { all4(o); o.refine.gmm.components = 3; }};
  v["then1"] = {false, [](RunOptions&) {}, {}, false, [=](RunOptions& o) { all4(o); }};
  v["oracleall"] = {false, [](RunOptions& o) { o.refine.weights = {0.3, 0.3, 0.7, 0.7, 0, 0}; }, {}, true};
  // Round 7: the heat kernel signature (kind Hks, weight index 4).
  auto hksInit = [](RunOptions& o) { o.initial.weights = {0.7, 0, 0.3, 0, 0.5, 0}; };
  auto hksRef = [](RunOptions& o) { o.refine.weights = {0.3, 0, 0.7, 0, 0.7, 0}; };
  auto allRef = [](RunOptions& o) { o.refine.weights = {0.3, 0.3, 0.7, 0.7, 0.7, 0}; };
  v["h1"] = {false, [=](RunOptions& o) { hksInit(o); hksRef(o); }};
  v["h3"] = {false, [=](RunOptions& o) { hksInit(o); hksRef(o); o.refine.gmm.components = 3; }};
  v["h3all"] = {false, [=](RunOptions& o) { hksInit(o); allRef(o); o.refine.gmm.components = 3; }};
  v["oh3all"] = {false, [=](RunOptions& o) { allRef(o); o.refine.gmm.components = 3; }, {}, true};
  v["oh1"] = {false, [=](RunOptions& o) { hksRef(o); }, {}, true};
  v["oh3"] = {false, [=](RunOptions& o) { hksRef(o); o.refine.gmm.components = 3; }, {}, true};
  v["inithksonly"] = {false, [=](RunOptions& o) { o.initial.weights = {0.7, 0, 0, 0, 0.7, 0}; hksRef(o); }};
  v["patchoracle"] = {false, [](RunOptions&) {}, {}, false, {}};
  v["patchoracle"].patchOracle = true;
  for (double f : {0.0, 0.1, 0.3})
    v["same" + std::to_string(int(f * 10))] = {false, [=](RunOptions& o) { o.initial.sameShapeAffinity = f; }};
  v["hsame1"] = {false, [=](RunOptions& o) { hksInit(o); hksRef(o); o.initial.sameShapeAffinity = 0.1; }};
  {
    Variant m{false, [=](RunOptions& o) { hksRef(o); }};
    m.restarts = {[](RunOptions& o) { o.initial.weights = {0.7, 0, 0.3, 0, 0.5, 0}; },
                  [](RunOptions& o) { o.initial.weights = {0.7, 0, 0.3, 0, 0, 0}; },
                  [](RunOptions& o) { o.initial.weights = {0.7, 0, 0, 0, 0.7, 0}; },
                  [](RunOptions& o) { o.initial.weights = {0.7, 0.7, 0.3, 0.3, 0.5, 0}; },
                  [](RunOptions& o) { o.initial.weights = {0.7, 0, 0.3, 0, 0.5, 0}; o.initial.scaleNeighbor = 0; }};
    v["multi"] = m;
  }
  v["hi3"] = {false, [=](RunOptions& o) { hksRef(o); o.initial.weights = {0.7, 0, 0.3, 0, 0.3, 0}; }};
  v["hi10"] = {false, [=](RunOptions& o) { hksRef(o); o.initial.weights = {0.7, 0, 0.3, 0, 1.0, 0}; }};
  v["hr0"] = {false, [=](RunOptions& o) { hksInit(o); }};
  v["hsame0"] = {false, [=](RunOptions& o) { hksInit(o); hksRef(o); o.initial.sameShapeAffinity = 0; }};
  for (double f : {1.5, 2.0, 3.0})
    v["over" + std::to_string(int(f * 10))] = {false, [=](RunOptions& o) { o.initial.overCluster = f; }};
  // The defaults, then more iterations of the richest model (all five kinds, K = 3).
  auto allHks3 = [](RunOptions& o) { o.refine.weights = {0.3, 0.3, 0.7, 0.7, 0.7, 0}; o.refine.gmm.components = 3; };
  v["thenall3"] = {false, [](RunOptions&) {}, {}, false, allHks3};
  v["thenall3it1"] = {false, [](RunOptions&) {}, {}, false, [=](RunOptions& o) { allHks3(o); o.iterations = 1; }};
  v["hksno0"] = {false, [](RunOptions&) {}, zeroColumns({"hks0"})};
  v["hksno01"] = {false, [](RunOptions&) {}, zeroColumns({"hks0", "hks1"})};
  // Round 8: same-shape patch adjacency in the initial affinity.
  for (double a : {0.25, 0.5, 1.0, 2.0, 4.0, 8.0})
    v["adj" + std::to_string(int(a * 100))] = {false, [=](RunOptions& o) { o.initial.adjacency = a; }};
  // Round 8: split-and-merge moves in the refinement.
  for (int m : {2, 4, 8})
    v["sm" + std::to_string(m)] = {false, [=](RunOptions& o) { o.refine.splitMergeCandidates = m; }};
  v["sm4r4"] = {false, [](RunOptions& o) { o.refine.splitMergeCandidates = 4; o.refine.splitMergeRounds = 4; }};
  v["sm4all3"] = {false, [](RunOptions& o) {
    o.refine.splitMergeCandidates = 4;
    o.refine.weights = {0.3, 0.3, 0.7, 0.7, 0.7, 0};
    o.refine.gmm.components = 3;
  }};
  v["pershape"] = {false, [](RunOptions& o) { o.refine.standardizePerShape = true; }};
  v["pershapesm4"] = {false, [](RunOptions& o) { o.refine.standardizePerShape = true; o.refine.splitMergeCandidates = 4; }};
  v["adj200sm4"] = {false, [](RunOptions& o) { o.initial.adjacency = 2; o.refine.splitMergeCandidates = 4; }};
  v["equal"] = {false, [](RunOptions& o) { o.refine.equalShapeWeights = true; }};
  v["equalpershape"] = {false, [](RunOptions& o) { o.refine.equalShapeWeights = true; o.refine.standardizePerShape = true; }};
  v["adjps"] = {false, [](RunOptions& o) { o.initial.adjacency = 2; o.refine.standardizePerShape = true; }};
  v["adjpseq"] = {false, [](RunOptions& o) {
    o.initial.adjacency = 2;
    o.refine.standardizePerShape = true;
    o.refine.equalShapeWeights = true;
  }};
  v["adjpssm"] = {false, [](RunOptions& o) {
    o.initial.adjacency = 2;
    o.refine.standardizePerShape = true;
    o.refine.splitMergeCandidates = 4;
  }};
  v["psnoagd"] = {false, [](RunOptions& o) { o.refine.standardizePerShape = true; o.refine.weights[0] = 0; }};
  v["pssdf2"] = {false, [](RunOptions& o) { o.refine.standardizePerShape = true; o.refine.weights[2] = 1.4; }};
  v["pshks35"] = {false, [](RunOptions& o) { o.refine.standardizePerShape = true; o.refine.weights[4] = 0.35; }};
  v["bend2"] = {false, [](RunOptions& o) { o.refine.bendExponent = 2; }};
  v["bend2omega64"] = {false, [](RunOptions& o) { o.refine.bendExponent = 2; o.refine.smoothness = 64; }};
  v["psbend2"] = {false, [](RunOptions& o) { o.refine.bendExponent = 2; o.refine.standardizePerShape = true; }};
  auto psNoAgd = [](RunOptions& o) { o.refine.standardizePerShape = true; o.refine.weights[0] = 0; };
  v["psnoagdadj"] = {false, [=](RunOptions& o) { psNoAgd(o); o.initial.adjacency = 2; }};
  v["psnoagdhks35"] = {false, [=](RunOptions& o) { psNoAgd(o); o.refine.weights[4] = 0.35; }};
  v["psnoagdsdf1"] = {false, [=](RunOptions& o) { psNoAgd(o); o.refine.weights[2] = 1.0; }};
  v["psagd1"] = {false, [=](RunOptions& o) { psNoAgd(o); o.refine.weights[0] = 0.1; }};
  v["noagd"] = {false, [=](RunOptions& o) { o.refine.weights[0] = 0; }};
  // Round 9: on top of the round-8 defaults.
  v["initps"] = {false, [](RunOptions& o) { o.initial.standardizePerShape = true; }};
  v["initnoagd"] = {false, [](RunOptions& o) { o.initial.weights[0] = 0; }};
  v["psall"] = {false, [](RunOptions& o) { o.refine.weights = {0, 0.7, 0.7, 0.7, 0.7, 0.7}; }};
  v["psallgmm3"] = {false, [](RunOptions& o) {
    o.refine.weights = {0, 0.7, 0.7, 0.7, 0.7, 0.7};
    o.refine.gmm.components = 3;
  }};
  v["noagdsm4"] = {false, [](RunOptions& o) { o.initial.weights[0] = 0; o.refine.splitMergeCandidates = 4; }};
  v["noagdps"] = {false, [](RunOptions& o) { o.initial.weights[0] = 0; o.initial.standardizePerShape = true; }};
  v["noagdpssm4"] = {false, [](RunOptions& o) {
    o.initial.weights[0] = 0;
    o.initial.standardizePerShape = true;
    o.refine.splitMergeCandidates = 4;
  }};
  // Cheaper or longer searches around the round-9 defaults.
  v["smc2"] = {false, [](RunOptions& o) { o.refine.splitMergeCandidates = 2; }};
  v["smi2"] = {false, [](RunOptions& o) { o.refine.splitMergeIterations = 2; }};
  v["smr4"] = {false, [](RunOptions& o) { o.refine.splitMergeRounds = 4; }};
  // Session 4: the current refinement held from the truth.
  v["opsall3"] = {false, [](RunOptions& o) {
    o.refine.weights = {0, 0.7, 0.7, 0.7, 0.7, 0.7};
    o.refine.gmm.components = 3;
  }, {}, true};
  v["opsall1"] = {false, [](RunOptions& o) { o.refine.weights = {0, 0.7, 0.7, 0.7, 0.7, 0.7}; }, {}, true};
  // Session 4: the defaults, then a second refinement on all five kinds.
  auto all5 = [](RunOptions& o) { o.refine.weights = {0, 0.7, 0.7, 0.7, 0.7, 0.7}; };
  v["then5"] = {false, [](RunOptions&) {}, {}, false, all5};
  v["then5k3"] = {false, [](RunOptions&) {}, {}, false, [=](RunOptions& o) { all5(o); o.refine.gmm.components = 3; }};
  v["then5sm4"] = {false, [](RunOptions&) {}, {}, false, [=](RunOptions& o) {
    all5(o);
    o.refine.splitMergeCandidates = 4;
    o.refine.splitMergeRounds = 3;
  }};
  v["then5nosm"] = {false, [](RunOptions&) {}, {}, false, [=](RunOptions& o) { all5(o); o.refine.splitMergeCandidates = 0; }};
  v["thensc"] = {false, [](RunOptions&) {}, {}, false, [](RunOptions& o) { o.refine.weights = {0, 0, 0.7, 0.7, 0.7, 0.7}; }};
  // Session 4: the shape contexts (and the conformal factor) back in the initial stage.
  v["initsc"] = {false, [](RunOptions& o) { o.initial.weights[3] = 0.3; }};
  v["initscps"] = {false, [](RunOptions& o) { o.initial.weights[3] = 0.3; o.initial.standardizePerShape = true; }};
  v["initcfsc"] = {false, [](RunOptions& o) { o.initial.weights[1] = 0.3; o.initial.weights[3] = 0.3; }};
  v["initsc7"] = {false, [](RunOptions& o) { o.initial.weights[3] = 0.7; }};
  v["over30all5"] = {false, [](RunOptions& o) { o.initial.overCluster = 3; o.refine.weights = {0, 0.7, 0.7, 0.7, 0.7, 0.7}; }};
  // Session 4: split proposals within shapes.
  v["smws"] = {false, [](RunOptions& o) { o.refine.splitWithinShapes = SplitKind::Within; }};
  v["smws4"] = {false, [](RunOptions& o) { o.refine.splitWithinShapes = SplitKind::Within; o.refine.splitMergeCandidates = 4; }};
  v["smws4r4"] = {false, [](RunOptions& o) {
    o.refine.splitWithinShapes = SplitKind::Within;
    o.refine.splitMergeCandidates = 4;
    o.refine.splitMergeRounds = 4;
  }};
  for (int share : {30, 50, 70})
    v["smwsh" + std::to_string(share)] = {false, [=](RunOptions& o) {
      o.refine.splitWithinShapes = SplitKind::Within;
      o.refine.splitMergeMinShare = share / 100.0;
    }};
  v["smsh50"] = {false, [](RunOptions& o) { o.refine.splitMergeMinShare = 0.5; }};
  v["smwsh50c4"] = {false, [](RunOptions& o) {
    o.refine.splitWithinShapes = SplitKind::Within;
    o.refine.splitMergeMinShare = 0.5;
    o.refine.splitMergeCandidates = 4;
  }};
  v["cap50"] = {false, [](RunOptions& o) { o.refine.splitWithinShapes = SplitKind::Within; o.refine.splitMergeMinShare = 0.5; }};
  v["cap50g5"] = {false, [](RunOptions& o) {
    o.refine.splitWithinShapes = SplitKind::Within;
    o.refine.splitMergeMinShare = 0.5;
    o.refine.splitMergeMinGain = 0.05;
  }};
  v["both"] = {false, [](RunOptions& o) { o.refine.splitWithinShapes = SplitKind::Both; }};
  v["bothcap50g5"] = {false, [](RunOptions& o) {
    o.refine.splitWithinShapes = SplitKind::Both;
    o.refine.splitMergeMinShare = 0.5;
    o.refine.splitMergeMinGain = 0.05;
  }};
  v["bothcap50"] = {false, [](RunOptions& o) {
    o.refine.splitWithinShapes = SplitKind::Both;
    o.refine.splitMergeMinShare = 0.5;
  }};
  // Round 10, on top of the round-10 defaults.
  v["c4"] = {false, [](RunOptions& o) { o.refine.splitMergeCandidates = 4; }};
  v["r4"] = {false, [](RunOptions& o) { o.refine.splitMergeRounds = 4; }};
  v["g2"] = {false, [](RunOptions& o) { o.refine.splitMergeMinGain = 0.02; }};
  v["g10"] = {false, [](RunOptions& o) { o.refine.splitMergeMinGain = 0.10; }};
  v["cap30g5"] = {false, [](RunOptions& o) { o.refine.splitMergeMinShare = 0.3; }};
  v["initscpsr10"] = {false, [](RunOptions& o) { o.initial.weights[3] = 0.3; o.initial.standardizePerShape = true; }};
  v["over30r10"] = {false, [](RunOptions& o) { o.initial.overCluster = 3; }};
  v["adj200r10"] = {false, [](RunOptions& o) { o.initial.adjacency = 2; }};
  v["r9"] = {false, [](RunOptions& o) {  // the round-9 moves: splits across shapes, pairs guard, any gain
    o.refine.splitWithinShapes = SplitKind::Across;
    o.refine.splitMergeMinShare = 0;
    o.refine.splitMergeMinGain = 0;
  }};
  v["cons3"] = {false, [](RunOptions&) {}};
  v["cons3"].consensus = 3;
  v["cons5"] = {false, [](RunOptions&) {}};
  v["cons5"].consensus = 5;
  v["atw"] = {false, [](RunOptions& o) { o.refine.splitWithinShapes = SplitKind::AcrossThenWithin; }};
  // Session 5.
  v["nosm"] = {false, [](RunOptions& o) { o.refine.splitMergeCandidates = 0; }};
  v["km50"] = {false, [](RunOptions& o) { o.initial.kmeansRestarts = 50; }};
  v["agdi"] = {false, [](RunOptions& o) { o.initial.weights[0] = 0.7; }};
  v["agdi3"] = {false, [](RunOptions& o) { o.initial.weights[0] = 0.3; }};
  v["agdr"] = {false, [](RunOptions& o) { o.refine.weights[0] = 0.3; }};
  v["agdir"] = {false, [](RunOptions& o) { o.initial.weights[0] = 0.7; o.refine.weights[0] = 0.3; }};
  v["cg"] = {false, [](RunOptions& o) { o.refine.splitMergeCrease = CreaseReferee::Guard; }};
  v["cp"] = {false, [](RunOptions& o) { o.refine.splitMergeCrease = CreaseReferee::Pick; }};
  v["cgc4"] = {false, [](RunOptions& o) { o.refine.splitMergeCrease = CreaseReferee::Guard; o.refine.splitMergeCandidates = 4; }};
  v["cpc4"] = {false, [](RunOptions& o) { o.refine.splitMergeCrease = CreaseReferee::Pick; o.refine.splitMergeCandidates = 4; }};
  v["creaseoff"] = {false, [](RunOptions& o) { o.refine.splitMergeCrease = CreaseReferee::Off; }};  // round 10
  // Session 8: diffused SDF / HKS columns (Extra kind: weights 0.3 initial,
  // 0.7 refinement by default), one restart.
  for (const auto& [vname, cols, scales] :
       std::vector<std::tuple<std::string, std::vector<std::string>, std::vector<double>>>{
           {"dsdf", {"sdf"}, {0.1, 0.3}},
           {"dsdf2", {"sdf"}, {0.2}},
           {"dall", {"sdf", "hks0", "hks2", "hks4"}, {0.1, 0.3}}}) {
    Variant d{false, [](RunOptions& o) { o.restarts = 1; }};
    d.graphColumns = diffuseColumns(cols, scales);
    v[vname] = d;
    Variant t = d;
    t.fromTruth = true;
    v["or" + vname] = t;
    Variant r = d;  // refinement only: the initial stage ignores the new columns
    r.apply = [](RunOptions& o) {
      o.restarts = 1;
      o.initial.weights[static_cast<int>(DescriptorKind::Extra)] = 0.0;
    };
    v[vname + "r"] = r;
  }
  // Session 11: local-shape columns (PCA, branches), in both stages (Extra
  // kind), in the refinement only ("r") or the initial stage only ("i"), from
  // the truth ("or"), and with each column's statistics per truth part ("s").
  auto columnVariants = [&](const std::string& vname,
                            const std::function<void(const DualGraph&, FaceDescriptors&)>& columns) {
    Variant d{false, [](RunOptions& o) { o.restarts = 1; }};
    d.graphColumns = columns;
    v[vname] = d;
    v["or" + vname] = d;
    v["or" + vname].fromTruth = true;
    v[vname + "r"] = d;
    v[vname + "r"].apply = [](RunOptions& o) {
      o.restarts = 1;
      o.initial.weights[static_cast<int>(DescriptorKind::Extra)] = 0.0;
    };
    v[vname + "s"] = d;
    v[vname + "s"].columnStats = true;
    v[vname + "i"] = d;  // the initial stage only
    v[vname + "i"].apply = [](RunOptions& o) {
      o.restarts = 1;
      o.refine.weights[static_cast<int>(DescriptorKind::Extra)] = 0.0;
    };
  };
  for (const auto& [vname, scales] : std::vector<std::pair<std::string, std::vector<double>>>{
           {"pca1", {0.1}}, {"pca2", {0.2}}, {"pca05", {0.05}}, {"pca12", {0.1, 0.2}}, {"pca512", {0.05, 0.1, 0.2}}})
    columnVariants(vname, pcaColumns(scales));
  for (const auto& [vname, scales] : std::vector<std::pair<std::string, std::vector<double>>>{
           {"br1", {0.1}}, {"br2", {0.2}}, {"br12", {0.1, 0.2}}, {"br123", {0.1, 0.2, 0.3}}, {"br3", {0.3}},
           {"br34", {0.3, 0.45}}, {"br234", {0.2, 0.3, 0.45}}})
    columnVariants(vname, branchColumns(scales));
  // Session 8: the local-scaling neighbour of the initial stage (7 by default).
  for (int nb : {3, 15, 30})
    v["sn" + std::to_string(nb)] = {false, [=](RunOptions& o) {
      o.restarts = 1;
      o.initial.scaleNeighbor = nb;
    }};
  v["rs1"] = {false, [](RunOptions& o) { o.restarts = 1; }};
  // Session 13: convex edges made cheaper to keep uncut (the minima rule:
  // boundaries on concave creases), from the initial labels and the truth;
  // and the paper's stopping rule, which reads the truth (accuracy >= 0.9).
  for (int c : {2, 10, 30}) {
    const std::string name = "cb" + std::to_string(c);
    v[name] = {false, [c](RunOptions& o) { o.restarts = 1; o.refine.convexBendScale = c / 100.0; }};
    v["or" + name] = v[name];
    v["or" + name].fromTruth = true;
  }
  // Session 13: the HKS's largest scales (limb position: noses, wing tips) left out.
  v["h4"] = {false, [](RunOptions& o) { o.restarts = 1; }, zeroColumns({"hks4"})};
  v["h34"] = {false, [](RunOptions& o) { o.restarts = 1; }, zeroColumns({"hks3", "hks4"})};
  v["h234"] = {false, [](RunOptions& o) { o.restarts = 1; }, zeroColumns({"hks2", "hks3", "hks4"})};
  v["orh34"] = v["h34"];
  v["orh34"].fromTruth = true;
  v["gt90"] = {false, [](RunOptions& o) { o.restarts = 1; o.refine.accuracyTarget = 0.9; }};
  v["gt90r3"] = {false, [](RunOptions& o) { o.refine.accuracyTarget = 0.9; }};
  // Session 11: the refinement on the SDF alone and on the HKS alone; omega;
  // the plain iteration (no moves, no context), also from the truth.
  v["rsdf"] = {false, [](RunOptions& o) { o.restarts = 1; o.refine.weights = {0, 0, 0.7, 0, 0, 0}; }};
  for (int w : {4, 8, 16, 64})
    v["om" + std::to_string(w)] = {false, [w](RunOptions& o) { o.restarts = 1; o.refine.smoothness = w; }};
  v["plain"] = {false, [](RunOptions& o) {
                  o.restarts = 1;
                  o.refine.splitMergeCandidates = 0;
                  o.refine.contextWeight = 0;
                }};
  v["orplain"] = v["plain"];
  v["orplain"].fromTruth = true;
  v["orplain1"] = {false, [](RunOptions& o) {
                     o.restarts = 1;
                     o.iterations = 1;
                     o.refine.splitMergeCandidates = 0;
                     o.refine.contextWeight = 0;
                   }};
  v["orplain1"].fromTruth = true;
  v["orsdf1"] = {false, [](RunOptions& o) {
                   o.restarts = 1;
                   o.iterations = 1;
                   o.refine.splitMergeCandidates = 0;
                   o.refine.contextWeight = 0;
                   o.refine.weights = {0, 0, 0.7, 0, 0, 0};
                 }};
  v["orsdf1"].fromTruth = true;
  v["orplain1u"] = v["orplain1"];
  v["orplain1u"].apply = [](RunOptions& o) {
    o.restarts = 1;
    o.iterations = 1;
    o.refine.splitMergeCandidates = 0;
    o.refine.contextWeight = 0;
    o.refine.prior = ClusterPrior::Uniform;
  };
  v["orplain1g3"] = v["orplain1"];
  v["orplain1g3"].apply = [](RunOptions& o) {
    o.restarts = 1;
    o.iterations = 1;
    o.refine.splitMergeCandidates = 0;
    o.refine.contextWeight = 0;
    o.refine.gmm.components = 3;
  };
  v["rhks"] = {false, [](RunOptions& o) { o.restarts = 1; o.refine.weights = {0, 0, 0, 0, 0.7, 0}; }};
  v["rs3"] = {false, [](RunOptions& o) { o.restarts = 3; }};
  for (int w : {2, 3, 5, 10})
    for (int sc : {5, 10, 20}) {
      const std::string name = "ctx" + std::to_string(w) + (sc == 10 ? "" : "s" + std::to_string(sc));
      v[name] = {false, [=](RunOptions& o) { o.restarts = 1; o.refine.contextWeight = w / 10.0; o.refine.contextScale = sc / 100.0; }};
      v["o" + name] = {false, [=](RunOptions& o) { o.restarts = 1; o.refine.contextWeight = w / 10.0; o.refine.contextScale = sc / 100.0; }, {}, true};
    }
  v["orc1"] = {false, [](RunOptions& o) { o.restarts = 1; }, {}, true};
  // Session 7: from the truth with the context in every pass (the model's ceiling).
  v["orctx"] = {false, [](RunOptions& o) { o.restarts = 1; o.refine.contextThroughout = true; }, {}, true};
  for (int w : {2, 5, 10}) {
    v["ct" + std::to_string(w)] = {false, [](RunOptions& o) { o.restarts = 1; }, {}, false, [=](RunOptions& o) {
      o.refine.contextWeight = w / 10.0;
      o.refine.splitMergeCandidates = 0;
    }};
    v["ct" + std::to_string(w) + "m"] = {false, [](RunOptions& o) { o.restarts = 1; }, {}, false,
                                         [=](RunOptions& o) { o.refine.contextWeight = w / 10.0; }};
  }
  // Session 8: the paper's fuller model (all four descriptors and the HKS,
  // K = 3) as a second refinement from the defaults' labels (no moves), and
  // from the truth.
  auto fuller = [](RunOptions& o) {
    o.refine.weights = {0.3, 0.3, 0.7, 0.7, 0.7, 0};
    o.refine.gmm.components = 3;
  };
  v["fin3"] = {false, [](RunOptions& o) { o.restarts = 1; }, {}, false, [=](RunOptions& o) {
    fuller(o);
    o.refine.splitMergeCandidates = 0;
  }};
  v["fin1"] = {false, [](RunOptions& o) { o.restarts = 1; }, {}, false, [=](RunOptions& o) {
    fuller(o);
    o.refine.gmm.components = 1;
    o.refine.splitMergeCandidates = 0;
  }};
  {
    Variant tp{false, [](RunOptions& o) { o.restarts = 1; o.iterations = 0; }};
    tp.truthPresence = true;
    v["tpres"] = tp;
  }
  // Session 10: fin3 with the split-and-merge moves.
  v["fin3m"] = {false, [](RunOptions& o) { o.restarts = 1; }, {}, false, [=](RunOptions& o) { fuller(o); }};
  v["full3"] = {false, [=](RunOptions& o) { o.restarts = 1; fuller(o); }};
  v["orfull3"] = {false, [=](RunOptions& o) { o.restarts = 1; fuller(o); }, {}, true};
  // Session 12: the paper's four descriptors and the HKS in the refinement,
  // K = 1, with the spread prior beta (full1bB) or from the truth (orfull1bB).
  for (int b : {0, 7, 14}) {
    auto full1 = [=](RunOptions& o) {
      o.restarts = 1;
      o.refine.weights = {0.3, 0.3, 0.7, 0.7, 0.7, 0};
      o.refine.spreadPrior = b;
    };
    v["full1b" + std::to_string(b)] = {false, full1};
    v["orfull1b" + std::to_string(b)] = {false, full1, {}, true};
  }
  // Session 8: how far the truth's basin reaches: N% of the patches start
  // with a random label, then the defaults (orcnN) or the context in every
  // pass (orxnN), one restart.
  for (int noise : {20, 40}) {
    Variant a = v.at("orc1"), b = v.at("orctx");
    a.truthNoise = b.truthNoise = noise / 100.0;
    v["orcn" + std::to_string(noise)] = a;
    v["orxn" + std::to_string(noise)] = b;
    Variant f = v.at("orfull3");
    f.truthNoise = noise / 100.0;
    v["orfn" + std::to_string(noise)] = f;
  }
  // Session 9: divisive: the initial stage makes 2 (div2) or ceil(k/2)
  // (divh) clusters; the moves refill the rest. `o`: the crease referee off
  // (least energy), `c4`: 4 candidates a round, `i`: the initial stage alone.
  for (int k0 : {2, 3, -1}) {
    const std::string base = k0 < 0 ? "divh" : "div" + std::to_string(k0);
    Variant d{false, [](RunOptions& o) { o.restarts = 1; }};
    d.initialClusters = k0;
    Variant i0 = d;
    i0.apply = [](RunOptions& o) { o.restarts = 1; o.iterations = 0; };
    v[base + "i"] = i0;
    if (k0 == 3) continue;
    v[base] = d;
    Variant off = d;
    off.apply = [](RunOptions& o) { o.restarts = 1; o.refine.splitMergeCrease = CreaseReferee::Off; };
    v[base + "o"] = off;
    Variant c4 = d;
    c4.apply = [](RunOptions& o) { o.restarts = 1; o.refine.splitMergeCandidates = 4; };
    v[base + "c4"] = c4;
  }
  // Session 9: super-patches (mergeSmoothPatches): `spT` merges at b >= T/100,
  // `spTTDD` at b >= TT/100 with the descriptor gate DD/10; then the
  // defaults at one restart. `o`: the merged patches' oracle, `i`: the
  // initial stage alone; sp60f / sp60x: the fuller model / the label context
  // in every pass from the sp60 start. `bstat`: b against the truth.
  {
    Variant st{false, [](RunOptions& o) { o.restarts = 1; o.iterations = 0; }};
    st.boundaryStats = true;
    v["bstat"] = st;
  }
  for (int tau : {50, 60, 70, 80, 3008, 4005, 5003, 6005}) {
    Variant sp{false, [](RunOptions& o) { o.restarts = 1; }};
    sp.patchEdit = tau > 100 ? mergeSmoothPatches(tau / 100 / 100.0, 1, (tau % 100) / 10.0) : mergeSmoothPatches(tau / 100.0, 1);
    const std::string name = "sp" + std::to_string(tau);
    v[name] = sp;
    Variant so = sp;
    so.patchOracle = true;
    v[name + "o"] = so;
    Variant si = sp;
    si.apply = [](RunOptions& o) { o.restarts = 1; o.iterations = 0; };
    v[name + "i"] = si;
    if (tau != 60) continue;
    Variant sf = sp;
    sf.apply = [=](RunOptions& o) { o.restarts = 1; fuller(o); };
    v[name + "f"] = sf;
    Variant sx = sp;
    sx.apply = [](RunOptions& o) { o.restarts = 1; o.refine.contextThroughout = true; };
    v[name + "x"] = sx;
  }
  // Session 12: the unused columns left out of the models (dropConstantColumns):
  // `nz`, and `ornz` from the truth; `nzbB` adds the explicit spreadPrior B
  // (`ornzbB` from the truth); `rsbB` adds it on top of the zero columns.
  {
    v["nz"] = {false, [](RunOptions& o) { o.restarts = 1; o.refine.dropConstantColumns = true; }};
    Variant oz = v.at("orc1");
    oz.apply = [](RunOptions& o) { o.restarts = 1; o.refine.dropConstantColumns = true; };
    v["ornz"] = oz;
    for (int b : {4, 7, 10, 14, 20, 28}) {
      v["nzb" + std::to_string(b)] = {false, [=](RunOptions& o) {
        o.restarts = 1;
        o.refine.dropConstantColumns = true;
        o.refine.spreadPrior = b;
      }};
      v["rsb" + std::to_string(b)] = {false, [=](RunOptions& o) { o.restarts = 1; o.refine.spreadPrior = b; }};
      Variant ob = v.at("orc1");
      ob.apply = [=](RunOptions& o) {
        o.restarts = 1;
        o.refine.dropConstantColumns = true;
        o.refine.spreadPrior = b;
      };
      v["ornzb" + std::to_string(b)] = ob;
    }
  }
  // Session 9: from the truth with one merged pair and one split part.
  {
    Variant a = v.at("orc1");
    a.truthSplitMerge = true;
    v["orsm"] = a;
    Variant x = v.at("orctx");  // the label context in every pass
    x.truthSplitMerge = true;
    v["orsmx"] = x;
    Variant f = v.at("orfull3");  // the fuller model, K = 3
    f.truthSplitMerge = true;
    v["orsmf"] = f;
  }
  v["noagdw"] = {false, [](RunOptions& o) { o.restartAgdWeights.clear(); }};
  v["noctx"] = {false, [](RunOptions& o) { o.refine.contextWeight = 0; }};
  for (int f : {3, 5, 20, 40})
    v["cf" + std::to_string(f)] = {false, [=](RunOptions& o) { o.refine.contextFloor = f / 100.0; }};
  for (int sc : {5, 20})
    v["cs" + std::to_string(sc)] = {false, [=](RunOptions& o) { o.refine.contextScale = sc / 100.0; }};
  for (int f : {3, 30})
    v["r1cf" + std::to_string(f)] = {false, [=](RunOptions& o) { o.restarts = 1; o.refine.contextFloor = f / 100.0; }};
  for (int sc : {5, 20})
    v["r1cs" + std::to_string(sc)] = {false, [=](RunOptions& o) { o.restarts = 1; o.refine.contextScale = sc / 100.0; }};
  // Round 12: from the defaults' labels, a second refinement with the context
  // in every pass, its split-and-merge moves included.
  v["ctm"] = {false, [](RunOptions& o) { o.restarts = 1; }, {}, false, [](RunOptions& o) { o.refine.contextThroughout = true; }};
  v["agdi1"] = {false, [](RunOptions& o) { o.restarts = 1; o.initial.weights[0] = 0.7; }};
  v["agdi31"] = {false, [](RunOptions& o) { o.restarts = 1; o.initial.weights[0] = 0.3; }};
  v["rs3cp"] = {false, [](RunOptions& o) { o.restarts = 3; o.refine.splitMergeCrease = CreaseReferee::Pick; }};
  v["rs5"] = {false, [](RunOptions& o) { o.restarts = 5; }};
  // Session 7: the context in every pass, with a looser floor (weaker context).
  for (int f : {30, 60})
    v["ctxt" + std::to_string(f)] = {false, [=](RunOptions& o) {
      o.restarts = 1;
      o.refine.contextThroughout = true;
      o.refine.contextFloor = f / 100.0;
    }};
  // Session 7: k + 1 or k + 2 clusters, merged back by the smoothest boundary.
  for (int x : {1, 2}) {
    v["kp" + std::to_string(x)] = {false, [=](RunOptions& o) { o.restarts = 1; o.clusters += x; }};
    v["kp" + std::to_string(x)].extraClusters = x;
  }
  // Session 7: 5 one-restart runs at seeds seed..seed+4, the medoid kept.
  v["med5"] = {false, [](RunOptions&) {}};
  for (int i = 0; i < 5; ++i)
    v["med5"].restarts.push_back([=](RunOptions& o) { o.restarts = 1; o.seed += i; });
  v["med5"].pickMedoid = true;
  v["sdfnolog"] = {true, [](RunOptions& o) { o.descriptors.sdf.logNormalize = false; }};
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::cerr << "usage: bench_tune PSB_DIR CATEGORIES VARIANTS [MAX_SHAPES]\n";
    return 2;
  }
  auto split = [](const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string x;
    while (std::getline(ss, x, ',')) out.push_back(x);
    return out;
  };
  const auto categories = split(argv[2]);
  const auto names = split(argv[3]);
  const int maxShapes = argc > 4 ? std::atoi(argv[4]) : 0;
  auto all = variants();
  // "pick:A+B+C": runs the (per-shape-free) variants A, B, C and keeps the
  // one whose labels have the highest creaseScore.
  for (const auto& n : names)
    if (n.rfind("pick:", 0) == 0) {
      Variant p{false, [](RunOptions&) {}};
      std::stringstream ss(n.substr(5));
      std::string part;
      while (std::getline(ss, part, '+')) {
        if (!all.count(part) || all.at(part).perShape) {
          std::cerr << "pick: unknown or per-shape variant " << part << "\n";
          return 2;
        }
        p.restarts.push_back(all.at(part).apply);
      }
      p.pickByCrease = true;
      all[n] = p;
    }
  // The CLI's descriptor cache (COSEG_TUNE_CACHE overrides; empty disables).
  std::string cache;
  if (const char* c = std::getenv("COSEG_TUNE_CACHE")) cache = c;
  else if (const char* home = std::getenv("HOME")) cache = std::string(home) + "/.cache/coseg/descriptors";
  for (const auto& n : names)
    if (!all.count(n)) {
      std::cerr << "unknown variant " << n << "\n";
      return 2;
    }
  std::map<std::string, std::pair<double, double>> sums;
  std::printf("%-10s", "category");
  for (const auto& n : names) std::printf(" %18s", n.c_str());
  std::printf("\n");
  for (const auto& c : categories) {
    const LabeledSet set = loadLabeledSet(std::string(argv[1]) + "/" + c, maxShapes);
    const int n = static_cast<int>(set.meshes.size());
    int truthLabels = 0;  // 1 + the largest truth label
    for (const auto& t : set.truth)
      if (t.size()) truthLabels = std::max(truthLabels, t.maxCoeff() + 1);
    auto score = [&](const std::vector<Eigen::VectorXi>& labels) {
      return scoreTriangleLabels(set.meshes, set.truth, labels).accuracy;
    };
    // COSEG_TUNE_CONFUSION: per variant, the final labels' area share (% of
    // the set) of each (cluster, truth part), and in how many shapes each
    // cluster holds >= 2% of the area.
    const bool confusion = std::getenv("COSEG_TUNE_CONFUSION") != nullptr;
    auto printConfusion = [&](const std::string& name, const std::vector<PreparedShape>& prepared,
                              const std::vector<Eigen::VectorXi>& labels) {
      if (!confusion) return;
      const int parts = static_cast<int>(set.partNames.size());
      int k = 0;
      for (const auto& l : labels) k = std::max(k, l.size() ? l.maxCoeff() + 1 : 0);
      Eigen::MatrixXd m = Eigen::MatrixXd::Zero(k, std::max(parts, 1));
      double total = 0;
      for (int i = 0; i < n; ++i) {
        const Mesh& mesh = set.meshes[i];
        const Eigen::VectorXd& area = prepared[i].graph.area;
        for (int t = 0; t < mesh.triangleCount(); ++t) {
          const int g = set.truth[i][mesh.inputFace[t]];
          if (g >= 0 && g < m.cols()) m(labels[i][t], g) += area[t];
          total += area[t];
        }
      }
      std::vector<int> present(k, 0);
      for (const auto& shape : presentIn(prepared, [&](int i, int t) { return labels[i][t]; }, k))
        for (int j = 0; j < k; ++j) present[j] += shape[j];
      std::fprintf(stderr, "%s %s confusion (rows clusters, %% of set area; shapes present)\n%12s", c.c_str(), name.c_str(), "");
      for (int g = 0; g < parts; ++g) std::fprintf(stderr, " %9.9s", set.partNames[g].c_str());
      std::fprintf(stderr, "\n");
      for (int j = 0; j < k; ++j) {
        std::fprintf(stderr, "  cluster %2d", j);
        for (int g = 0; g < parts; ++g) std::fprintf(stderr, " %9.1f", 100 * m(j, g) / total);
        std::fprintf(stderr, "   [%d]\n", present[j]);
      }
    };
    std::vector<PreparedShape> base;
    std::printf("%-10s", c.c_str());
    std::fflush(stdout);
    for (const auto& name : names) {
      RunOptions o;
      o.clusters = set.labelCount;
      o.descriptorCache = cache;
      if (const char* seed = std::getenv("COSEG_TUNE_SEED")) o.seed = std::strtoull(seed, nullptr, 10);
      all.at(name).apply(o);
      std::vector<PreparedShape> own;
      const std::vector<PreparedShape>* prepared = &base;
      if (all.at(name).perShape) {
        own = prepareShapes(set.meshes, o);
        prepared = &own;
      } else if (base.empty()) {
        RunOptions d;
        d.clusters = set.labelCount;
        d.descriptorCache = cache;
        base = prepareShapes(set.meshes, d);
      }
      const Variant& variant = all.at(name);
      std::vector<PreparedShape> edited;
      if (variant.columns || variant.graphColumns || variant.patchEdit) {
        edited = *prepared;
        for (auto& p : edited) {
          if (variant.columns) variant.columns(p.descriptors);
          if (variant.graphColumns) variant.graphColumns(p.graph, p.descriptors);
          if (variant.patchEdit) variant.patchEdit(p.graph, p.descriptors, p.patches);
        }
        prepared = &edited;
        if (variant.patchEdit) {
          double patches = 0;
          for (const auto& p : edited) patches += p.patches.patchCount;
          std::fprintf(stderr, "%s %s patches per shape %.1f\n", c.c_str(), name.c_str(), patches / n);
        }
      }
      if (variant.boundaryStats) {
        // Per adjacent pair: b and whether the majority truth labels agree; histogram in 10 bins of b.
        std::vector<int> same(10, 0), diff(10, 0), dsame(10, 0), ddiff(10, 0);
        for (int i = 0; i < n; ++i) {
          const Mesh& m = set.meshes[i];
          const PreparedShape& ps = (*prepared)[i];
          const Eigen::VectorXi major = patchMajority(
              ps.patches, ps.graph.area, [&](int t) { return set.truth[i][m.inputFace[t]]; }, truthLabels);
          const Eigen::MatrixXd means = patchMeans(ps.graph, ps.descriptors, ps.patches.patchOfTriangle, ps.patches.patchCount);
          const Eigen::Index last = means.cols() - 1;
          for (const PatchBoundary& x : patchBoundaries(ps.graph, ps.patches, dualEdgeAffinity(ps.graph))) {
            const double b = x.smoothness();
            const bool agree = major[x.p] == major[x.q];
            if (b >= 0.6) {
              const double dd = (means.row(x.p).head(last) - means.row(x.q).head(last)).norm();
              (agree ? dsame : ddiff)[std::min(9, static_cast<int>(dd / 0.1))]++;
            }
            (agree ? same : diff)[std::min(9, std::max(0, static_cast<int>(10 * b)))]++;
          }
        }
        std::fprintf(stderr, "%s boundary b bins 0..1: same", c.c_str());
        for (int x : same) std::fprintf(stderr, " %d", x);
        std::fprintf(stderr, " | different");
        for (int x : diff) std::fprintf(stderr, " %d", x);
        std::fprintf(stderr, "\n%s b >= 0.6, descriptor distance bins of 0.1: same", c.c_str());
        for (int x : dsame) std::fprintf(stderr, " %d", x);
        std::fprintf(stderr, " | different");
        for (int x : ddiff) std::fprintf(stderr, " %d", x);
        std::fprintf(stderr, "\n");
      }
      if (variant.columnStats) {
        const int parts = static_cast<int>(set.partNames.size());
        const FaceDescriptors& d0 = (*prepared)[0].descriptors;
        for (int col = 0; col < d0.columns(); ++col) {
          if (d0.kinds[col] != DescriptorKind::Extra) continue;
          std::vector<double> w(parts, 0), m(parts, 0), q(parts, 0);
          for (int i = 0; i < n; ++i) {
            const PreparedShape& p = (*prepared)[i];
            for (Eigen::Index t = 0; t < p.graph.area.size(); ++t) {
              const int g = set.truth[i][set.meshes[i].inputFace[t]];
              if (g < 0 || g >= parts) continue;
              const double a = p.graph.area[t], x = p.descriptors.values(t, col);
              w[g] += a, m[g] += a * x, q[g] += a * x * x;
            }
          }
          std::string line = c + " " + d0.names[col] + ":";
          for (int g = 0; g < parts; ++g) {
            const double mean = w[g] > 0 ? m[g] / w[g] : 0, var = w[g] > 0 ? q[g] / w[g] - mean * mean : 0;
            char buf[96];
            std::snprintf(buf, sizeof buf, " %s %.2f+-%.2f", set.partNames[g].c_str(), mean, std::sqrt(std::max(var, 0.0)));
            line += buf;
          }
          std::fprintf(stderr, "%s\n", line.c_str());
        }
      }
      if (variant.truthPresence) {
        const int parts = static_cast<int>(set.partNames.size());
        const std::vector<std::vector<char>> present = presentIn(
            *prepared, [&](int i, int t) { return set.truth[i][set.meshes[i].inputFace[t]]; }, parts);
        const int cap = (n + 1) / 2;
        int capped = 0, exclusive = 0;
        std::string rare;
        std::vector<int> count(parts, 0);
        for (int g = 0; g < parts; ++g) {
          for (int i = 0; i < n; ++i) count[g] += present[i][g];
          capped += std::min(cap, count[g]);
          if (count[g] < cap) rare += " " + set.partNames[g] + " " + std::to_string(count[g]);
        }
        for (int g = 0; g < parts; ++g)
          for (int h = g + 1; h < parts; ++h) {
            int both = 0;
            for (int i = 0; i < n; ++i) both += present[i][g] && present[i][h];
            exclusive += std::min(count[g], count[h]) - both;
          }
        std::fprintf(stderr, "%s truth presence %d of %d, exclusivity %d, parts in fewer than %d shapes:%s\n", c.c_str(),
                     capped, cap * parts, exclusive, cap, rare.c_str());
      }
      double initialAccuracy = 0, acc = 0;
      if (variant.patchOracle) {
        std::vector<Eigen::VectorXi> labels(n);
        for (int i = 0; i < n; ++i) {
          const Mesh& m = set.meshes[i];
          const auto& pot = (*prepared)[i].patches.patchOfTriangle;
          const Eigen::VectorXi major = patchMajority(
              (*prepared)[i].patches, (*prepared)[i].graph.area, [&](int t) { return set.truth[i][m.inputFace[t]]; },
              truthLabels);
          labels[i].resize(m.triangleCount());
          for (int t = 0; t < m.triangleCount(); ++t) labels[i][t] = major[pot[t]];
        }
        initialAccuracy = acc = score(labels);
      } else if (variant.fromTruth) {
        // Truth labels, made dense, per triangle (-1 stays unlabeled).
        std::map<int, int> dense;
        for (const auto& t : set.truth)
          for (Eigen::Index f = 0; f < t.size(); ++f)
            if (t[f] >= 0) dense.emplace(t[f], 0);
        int next = 0;
        for (auto& kv : dense) kv.second = next++;
        std::vector<Eigen::VectorXi> start(n);
        for (int i = 0; i < n; ++i) {
          const Mesh& m = set.meshes[i];
          start[i].resize(m.triangleCount());
          for (int t = 0; t < m.triangleCount(); ++t) {
            const int l = set.truth[i][m.inputFace[t]];
            start[i][t] = l >= 0 ? dense.at(l) : -1;
          }
        }
        if (variant.truthSplitMerge) {
          Eigen::MatrixXd shared = Eigen::MatrixXd::Zero(next, next);
          Eigen::VectorXd partArea = Eigen::VectorXd::Zero(next);
          for (int i = 0; i < n; ++i) {
            const DualGraph& g = (*prepared)[i].graph;
            for (const DualEdge& e : g.edges) {
              const int a = start[i][e.a], b = start[i][e.b];
              if (a >= 0 && b >= 0 && a != b) shared(std::min(a, b), std::max(a, b)) += e.length / std::sqrt(g.totalArea);
            }
            for (Eigen::Index t = 0; t < start[i].size(); ++t)
              if (start[i][t] >= 0) partArea[start[i][t]] += g.area[t] / g.totalArea;
          }
          Eigen::Index ma, mb;
          shared.maxCoeff(&ma, &mb);
          int big = -1;
          for (int q = 0; q < next; ++q)
            if (q != ma && q != mb && (big < 0 || partArea[q] > partArea[big])) big = q;
          int hks = -1;
          for (size_t cc = 0; cc < (*prepared)[0].descriptors.names.size(); ++cc)
            if ((*prepared)[0].descriptors.names[cc] == "hks0") hks = static_cast<int>(cc);
          for (int i = 0; i < n && big >= 0 && hks >= 0; ++i) {
            const Eigen::VectorXd& area = (*prepared)[i].graph.area;
            const Eigen::VectorXd f = (*prepared)[i].descriptors.values.col(hks);
            std::vector<std::pair<double, double>> vals;
            for (Eigen::Index t = 0; t < f.size(); ++t)
              if (start[i][t] == big) vals.push_back({f[t], area[t]});
            std::sort(vals.begin(), vals.end());
            double total = 0, below = 0, median = 0;
            for (const auto& x : vals) total += x.second;
            for (const auto& x : vals)
              if ((below += x.second) >= total / 2) { median = x.first; break; }
            for (Eigen::Index t = 0; t < f.size(); ++t) {
              if (start[i][t] == static_cast<int>(mb)) start[i][t] = static_cast<int>(ma);
              else if (start[i][t] == big && f[t] > median) start[i][t] = static_cast<int>(mb);
            }
          }
          std::fprintf(stderr, "%s %s merged parts %s (%d) + %s (%d), split %s (%d)\n", c.c_str(), name.c_str(),
                       set.partNames[ma].c_str(), int(ma), set.partNames[mb].c_str(), int(mb), big >= 0 ? set.partNames[big].c_str() : "-", big);
        }
        if (variant.truthNoise > 0) {
          std::mt19937_64 rng(12345);
          for (int i = 0; i < n; ++i) {
            const auto& pot = (*prepared)[i].patches.patchOfTriangle;
            const int patches = (*prepared)[i].patches.patchCount;
            std::vector<int> relabel(patches, -1);
            for (int q = 0; q < patches; ++q)
              if (std::uniform_real_distribution<double>(0, 1)(rng) < variant.truthNoise)
                relabel[q] = std::uniform_int_distribution<int>(0, next - 1)(rng);
            for (int t = 0; t < start[i].size(); ++t)
              if (relabel[pot[t]] >= 0) start[i][t] = relabel[pot[t]];
          }
        }
        RunOptions ot = o;
        ot.clusters = next;
        initialAccuracy = score(start);
        const RefineResult rr = refinePrepared(*prepared, start, ot);
        acc = score(rr.labels);
        printConfusion(name, *prepared, rr.labels);
        if (!rr.iterations.empty())
          std::fprintf(stderr, "%s %s energy %.0f accuracy %.1f\n", c.c_str(), name.c_str(), rr.iterations.back().energy,
                       100 * acc);
      } else if (variant.consensus > 0) {
        const int R = variant.consensus;
        std::vector<int> first(n + 1, 0);
        for (int i = 0; i < n; ++i) first[i + 1] = first[i] + (*prepared)[i].patches.patchCount;
        const int P = first[n];
        Eigen::MatrixXd A = Eigen::MatrixXd::Zero(P, P);
        std::string runs;
        for (int r = 0; r < R; ++r) {
          RunOptions orun = o;
          orun.seed = static_cast<uint64_t>(r + 1);
          const CoSegmentation cr = coSegmentPrepared(set.meshes, *prepared, orun, score);
          if (r == 0) initialAccuracy = cr.initialAccuracy;
          char buf[32];
          std::snprintf(buf, sizeof buf, " %.1f", 100 * score(cr.labels));
          runs += buf;
          Eigen::VectorXi patchLabel(P);
          for (int i = 0; i < n; ++i)
            patchLabel.segment(first[i], (*prepared)[i].patches.patchCount) = patchMajority(
                (*prepared)[i].patches, (*prepared)[i].graph.area, [&](int t) { return cr.labels[i][t]; }, o.clusters);
          for (int a = 0; a < P; ++a)
            for (int b = 0; b < P; ++b) A(a, b) += patchLabel[a] == patchLabel[b] ? 1.0 / R : 0.0;
        }
        A.diagonal().setZero();
        NormalizedCutOptions nco;
        nco.kmeans.seed = o.seed;
        nco.kmeans.restarts = 10;
        const Eigen::VectorXi pc = normalizedCutClusters(A, o.clusters, nco);
        std::vector<Eigen::VectorXi> start(n);
        for (int i = 0; i < n; ++i) {
          const auto& pot = (*prepared)[i].patches.patchOfTriangle;
          start[i].resize(pot.size());
          for (Eigen::Index t = 0; t < pot.size(); ++t) start[i][t] = pc[first[i] + pot[t]];
        }
        const double startAcc = score(start);
        const RefineResult rr = refinePrepared(*prepared, start, o);
        acc = score(rr.labels);
        std::fprintf(stderr, "%s %s runs%s start %.1f final %.1f\n", c.c_str(), name.c_str(), runs.c_str(), 100 * startAcc,
                     100 * acc);
      } else if (variant.initialClusters != 0) {
        std::vector<InitialShape> is(n);
        for (int i = 0; i < n; ++i)
          is[i] = InitialShape{&(*prepared)[i].graph.area, &(*prepared)[i].descriptors, &(*prepared)[i].patches,
                               &(*prepared)[i].graph};
        InitialOptions io = o.initial;
        io.clusters = variant.initialClusters < 0 ? (o.clusters + 1) / 2 : std::min(variant.initialClusters, o.clusters);
        io.seed = o.seed;
        const std::vector<Eigen::VectorXi> start = initialCoSegmentation(is, io).labels;
        initialAccuracy = score(start);
        RunOptions od = o;
        od.refine.splitMergeRounds = std::max(od.refine.splitMergeRounds, o.clusters - io.clusters + 2);
        const RefineResult rr = refinePrepared(*prepared, start, od);
        acc = score(rr.labels);
        printConfusion(name, *prepared, rr.labels);
        std::vector<char> used(o.clusters, 0);
        for (const auto& l : rr.labels)
          for (Eigen::Index t = 0; t < l.size(); ++t) used[l[t]] = 1;
        int live = 0;
        for (char u : used) live += u;
        std::fprintf(stderr, "%s %s clusters %d of %d, iterations %zu, accuracy %.1f\n", c.c_str(), name.c_str(), live,
                     o.clusters, rr.iterations.size(), 100 * acc);
      } else {
        CoSegmentation r;
        if (variant.restarts.empty()) {
          r = coSegmentPrepared(set.meshes, *prepared, o, score);
        } else {
          double bestEnergy = std::numeric_limits<double>::infinity(), bestAcc = 0;
          double bestCrease = -1;
          std::string energies;
          std::vector<CoSegmentation> all;
          for (const auto& edit : variant.restarts) {
            RunOptions oi = o;
            edit(oi);
            CoSegmentation ri = coSegmentPrepared(set.meshes, *prepared, oi, score);
            if (variant.pickMedoid) all.push_back(ri);
            const double e = ri.iterations.empty() ? 0.0 : ri.iterations.back().energy;
            const double a = score(ri.labels);
            bestAcc = std::max(bestAcc, a);
            const double cr = ri.restarts[ri.chosenRestart].crease;  // creaseScore of ri.labels
            char buf[64];
            std::snprintf(buf, sizeof buf, " %.0f:%.1f:%.4f", e, 100 * a, cr);
            energies += buf;
            if (variant.pickByCrease ? cr > bestCrease : e < bestEnergy) bestEnergy = e, bestCrease = cr, r = std::move(ri);
          }
          if (variant.pickMedoid && !all.empty()) {
            const size_t runs = all.size();
            std::vector<double> agree(runs, 0.0);
            for (size_t a = 0; a < runs; ++a)
              for (size_t b = a + 1; b < runs; ++b) {
                double ri = 0;
                for (int i = 0; i < n; ++i)
                  ri += 1 - randIndexError((*prepared)[i].graph.area, all[a].labels[i], all[b].labels[i]);
                agree[a] += ri / n, agree[b] += ri / n;
              }
            size_t best = 0;
            std::string line;
            for (size_t a = 0; a < runs; ++a) {
              char buf[48];
              std::snprintf(buf, sizeof buf, " %.4f", agree[a] / std::max<size_t>(1, runs - 1));
              line += buf;
              if (agree[a] > agree[best]) best = a;
            }
            size_t byCrease = 0;
            auto creaseOf = [&](size_t a) { return all[a].restarts[all[a].chosenRestart].crease; };
            for (size_t a = 0; a < runs; ++a)
              if (creaseOf(a) > creaseOf(byCrease)) byCrease = a;
            std::fprintf(stderr, "%s agreement%s medoid %.1f crease-pick %.1f\n", c.c_str(), line.c_str(),
                         100 * score(all[best].labels), 100 * score(all[byCrease].labels));
            r = std::move(all[best]);
          }
          std::fprintf(stderr, "%s multi%s [best %.1f]\n", c.c_str(), energies.c_str(), 100 * bestAcc);
        }
        initialAccuracy = r.initialAccuracy;
        acc = score(r.labels);
        if (variant.extraClusters > 0) {
          std::vector<Eigen::VectorXi> merged = r.labels;
          const int want = set.labelCount;
          for (;;) {
            int top = 0;
            for (const auto& l : merged) top = std::max(top, l.size() ? l.maxCoeff() + 1 : 0);
            std::vector<char> used(top, 0);
            for (const auto& l : merged)
              for (Eigen::Index t = 0; t < l.size(); ++t) used[l[t]] = 1;
            int live = 0;
            for (char u : used) live += u;
            if (live <= want) break;
            Eigen::MatrixXd len = Eigen::MatrixXd::Zero(top, top), bend = Eigen::MatrixXd::Zero(top, top);
            Eigen::MatrixXi shared = Eigen::MatrixXi::Zero(top, top);
            for (int i = 0; i < n; ++i) {
              Eigen::MatrixXi here = Eigen::MatrixXi::Zero(top, top);
              for (const DualEdge& e : (*prepared)[i].graph.edges) {
                int a = merged[i][e.a], b = merged[i][e.b];
                if (a == b) continue;
                if (a > b) std::swap(a, b);
                len(a, b) += e.length;
                if (!e.convex) bend(a, b) += e.length * e.bend;
                here(a, b) = 1;
              }
              shared += here;
            }
            int ba = -1, bb = -1;
            double best = std::numeric_limits<double>::infinity();
            for (int a = 0; a < top; ++a)
              for (int b = a + 1; b < top; ++b)
                if (shared(a, b) >= std::max(2, n / 4) && len(a, b) > 0 && bend(a, b) / len(a, b) < best)
                  best = bend(a, b) / len(a, b), ba = a, bb = b;
            if (ba < 0) break;
            for (auto& l : merged)
              for (Eigen::Index t = 0; t < l.size(); ++t)
                if (l[t] == bb) l[t] = ba;
            std::fprintf(stderr, "%s merge %d into %d (concave %.4f): %.1f\n", c.c_str(), bb, ba, best, 100 * score(merged));
          }
          acc = score(merged);
          r.labels = merged;
        }
        printConfusion(name + " initial", *prepared, r.initialLabels);
        printConfusion(name, *prepared, r.labels);
        {
          std::vector<const DualGraph*> gs(n);
          for (int i = 0; i < n; ++i) gs[i] = &(*prepared)[i].graph;
          std::fprintf(stderr, "%s %s crease %.5f accuracy %.1f\n", c.c_str(), name.c_str(), creaseScore(gs, r.labels), 100 * acc);
        }
        if (!r.iterations.empty())
          std::fprintf(stderr, "%s %s energy %.0f accuracy %.1f\n", c.c_str(), name.c_str(), r.iterations.back().energy,
                       100 * acc);
        if (variant.second) {
          RunOptions o2 = o;
          variant.second(o2);
          const RefineResult r2 = refinePrepared(*prepared, r.labels, o2);
          acc = score(r2.labels);
          printConfusion(name + " second", *prepared, r2.labels);
        }
      }
      sums[name].first += initialAccuracy;
      sums[name].second += acc;
      std::printf("   %6.1f -> %6.1f", 100 * initialAccuracy, 100 * acc);
      std::fflush(stdout);
    }
    std::printf("\n");
  }
  std::printf("%-10s", "mean");
  for (const auto& n : names)
    std::printf("   %6.1f -> %6.1f", 100 * sums[n].first / categories.size(), 100 * sums[n].second / categories.size());
  std::printf("\n");
  return 0;
}
