// SPDX-License-Identifier: GPL-3.0-or-later
// Initial co-segmentation by clustering all patches; see include/coseg/initial.hpp.
#include "coseg/initial.hpp"

#include <tbb/parallel_for.h>

#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "coseg/errors.hpp"
#include "coseg/spectral.hpp"

namespace coseg {
namespace {

std::string shapeName(std::size_t s) { return "initialCoSegmentation: shape " + std::to_string(s); }

void validate(const std::vector<InitialShape>& shapes, const InitialOptions& o) {
  if (shapes.empty()) throw InvalidInput("initialCoSegmentation: no shapes");
  for (double w : o.weights)
    if (!(w >= 0) || !std::isfinite(w))
      throw InvalidInput("initialCoSegmentation: descriptor weights must be finite and >= 0");
  if (o.clusters < 0) throw InvalidInput("initialCoSegmentation: options.clusters must be >= 0 (0 = automatic)");
  if (o.bins < 2) throw InvalidInput("initialCoSegmentation: options.bins must be >= 2");
  if (!(o.rangeQuantile >= 0 && o.rangeQuantile < 0.5))
    throw InvalidInput("initialCoSegmentation: options.rangeQuantile must be in [0, 0.5)");
  if (o.kmeansRestarts < 1 || o.denseLimit < 1 || o.neighbors < 1 || o.scaleNeighbor < 0)
    throw InvalidInput(
        "initialCoSegmentation: kmeansRestarts, denseLimit and neighbors must be >= 1, scaleNeighbor >= 0");
  if (!(o.sameShapeAffinity >= 0 && o.sameShapeAffinity <= 1))
    throw InvalidInput("initialCoSegmentation: options.sameShapeAffinity must be in [0, 1]");
  if (!(o.overCluster >= 1) || !std::isfinite(o.overCluster))
    throw InvalidInput("initialCoSegmentation: options.overCluster must be finite and >= 1");
  if (!(o.adjacency >= 0) || !std::isfinite(o.adjacency))
    throw InvalidInput("initialCoSegmentation: options.adjacency must be finite and >= 0");
  const InitialShape& first = shapes[0];
  for (std::size_t s = 0; s < shapes.size(); ++s) {
    const InitialShape& sh = shapes[s];
    if (!sh.area || !sh.descriptors || !sh.patches) throw InvalidInput(shapeName(s) + " has a null pointer");
    const Eigen::Index nt = sh.area->size();
    if (sh.descriptors->values.rows() != nt || sh.patches->patchOfTriangle.size() != nt)
      throw InvalidInput(shapeName(s) + ": " + std::to_string(nt) + " areas, " +
                         std::to_string(sh.descriptors->values.rows()) + " descriptor rows, " +
                         std::to_string(sh.patches->patchOfTriangle.size()) + " patch ids; all must match");
    if (nt == 0) throw InvalidInput(shapeName(s) + " has no triangles");
    if (sh.descriptors->columns() != first.descriptors->columns() ||
        sh.descriptors->kinds != first.descriptors->kinds ||
        static_cast<int>(sh.descriptors->kinds.size()) != sh.descriptors->columns())
      throw InvalidInput(shapeName(s) + ": descriptor columns differ from shape 0's (or kinds missing)");
    if (sh.patches->patchCount < 1) throw InvalidInput(shapeName(s) + " has no patches");
    if (sh.graph && sh.graph->nodeCount() != nt)
      throw InvalidInput(shapeName(s) + ": its dual graph has " + std::to_string(sh.graph->nodeCount()) +
                         " nodes for " + std::to_string(nt) + " triangles");
    std::vector<char> used(sh.patches->patchCount, 0);
    for (Eigen::Index t = 0; t < nt; ++t) {
      const int p = sh.patches->patchOfTriangle[t];
      if (p < 0 || p >= sh.patches->patchCount)
        throw InvalidInput(shapeName(s) + ": triangle " + std::to_string(t) + " has patch " + std::to_string(p) +
                           ", outside [0, " + std::to_string(sh.patches->patchCount) + ")");
      used[p] = 1;
      if (!((*sh.area)[t] >= 0) || !std::isfinite((*sh.area)[t]))
        throw InvalidInput(shapeName(s) + ": triangle " + std::to_string(t) + " has a negative or non-finite area");
      for (int c = 0; c < sh.descriptors->columns(); ++c)
        if (!std::isfinite(sh.descriptors->values(t, c)))
          throw InvalidInput(shapeName(s) + ": triangle " + std::to_string(t) + " has a non-finite descriptor '" +
                             (c < static_cast<int>(sh.descriptors->names.size()) ? sh.descriptors->names[c]
                                                                                  : std::to_string(c)) +
                             "'");
    }
    for (int p = 0; p < sh.patches->patchCount; ++p)
      if (!used[p]) throw InvalidInput(shapeName(s) + ": patch " + std::to_string(p) + " has no triangles");
  }
}

// Area-weighted quantile of (value, weight) pairs sorted by value.
double weightedQuantile(const std::vector<std::pair<double, double>>& sorted, double total, double q) {
  double acc = 0;
  for (const auto& [v, w] : sorted) {
    acc += w;
    if (acc >= q * total) return v;
  }
  return sorted.back().first;
}

// Greedy merging of m clusters down to k: each step merges the pair after
// which the k-way normalized cut sum_a (vol(a) - assoc(a, a)) / vol(a) is
// least. Ties go to the lowest pair; the result is renumbered 0..k-1 in
// order of first appearance.
// assoc(a, b) = sum of W_ij over patches i in cluster a, j in cluster b.
Eigen::MatrixXd clusterAssociation(const Eigen::VectorXi& cluster, int m, const Eigen::MatrixXd& W) {
  Eigen::MatrixXd assoc = Eigen::MatrixXd::Zero(m, m);
  for (Eigen::Index i = 0; i < W.rows(); ++i)
    for (Eigen::Index j = 0; j < W.cols(); ++j) assoc(cluster[i], cluster[j]) += W(i, j);
  return assoc;
}
Eigen::MatrixXd clusterAssociation(const Eigen::VectorXi& cluster, int m, const Eigen::SparseMatrix<double>& W) {
  Eigen::MatrixXd assoc = Eigen::MatrixXd::Zero(m, m);
  for (int j = 0; j < W.outerSize(); ++j)
    for (Eigen::SparseMatrix<double>::InnerIterator it(W, j); it; ++it) assoc(cluster[it.row()], cluster[j]) += it.value();
  return assoc;
}

Eigen::VectorXi mergeByNormalizedCut(const Eigen::VectorXi& cluster, int m, int k, Eigen::MatrixXd assoc) {
  std::vector<int> root(m);
  std::iota(root.begin(), root.end(), 0);
  std::vector<bool> alive(m, true);
  auto term = [&](double self, double volume) { return volume > 0 ? (volume - self) / volume : 0.0; };
  for (int live = m; live > k; --live) {
    Eigen::VectorXd vol = assoc.rowwise().sum();
    int bestA = -1, bestB = -1;
    double bestDelta = std::numeric_limits<double>::infinity();
    for (int a = 0; a < m; ++a) {
      if (!alive[a]) continue;
      for (int b = a + 1; b < m; ++b) {
        if (!alive[b]) continue;
        const double merged = term(assoc(a, a) + assoc(b, b) + 2 * assoc(a, b), vol[a] + vol[b]);
        const double delta = merged - term(assoc(a, a), vol[a]) - term(assoc(b, b), vol[b]);
        if (delta < bestDelta) bestDelta = delta, bestA = a, bestB = b;
      }
    }
    assoc.row(bestA) += assoc.row(bestB);
    assoc.col(bestA) += assoc.col(bestB);
    assoc.row(bestB).setZero();
    assoc.col(bestB).setZero();
    alive[bestB] = false;
    for (int c = 0; c < m; ++c)
      if (root[c] == bestB) root[c] = bestA;
  }
  std::vector<int> number(m, -1);
  int next = 0;
  Eigen::VectorXi out(cluster.size());
  for (Eigen::Index i = 0; i < cluster.size(); ++i) {
    const int r = root[cluster[i]];
    if (number[r] < 0) number[r] = next++;
    out[i] = number[r];
  }
  return out;
}

}  // namespace

double earthMoversDistance1D(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  if (a.size() != b.size() || a.size() == 0)
    throw InvalidInput("earthMoversDistance1D: histograms of " + std::to_string(a.size()) + " and " +
                       std::to_string(b.size()) + " bins; need the same, non-zero count");
  if ((a.array() < 0).any() || (b.array() < 0).any())
    throw InvalidInput("earthMoversDistance1D: a histogram has a negative bin");
  const double sa = a.sum(), sb = b.sum();
  if (!(sa > 0) || !(sb > 0)) throw InvalidInput("earthMoversDistance1D: a histogram sums to 0");
  double fa = 0, fb = 0, emd = 0;
  for (Eigen::Index i = 0; i + 1 < a.size(); ++i) {
    fa += a[i] / sa;
    fb += b[i] / sb;
    emd += std::abs(fa - fb);
  }
  return emd;
}

InitialResult initialCoSegmentation(const std::vector<InitialShape>& shapes, const InitialOptions& o) {
  validate(shapes, o);
  const int S = static_cast<int>(shapes.size());
  const int D = shapes[0].descriptors->columns();
  const int B = o.bins;

  // Column weights: a kind's weight shared among its columns.
  std::array<int, kDescriptorKinds> perKind{};
  for (DescriptorKind k : shapes[0].descriptors->kinds) ++perKind[static_cast<int>(k)];
  std::vector<double> columnWeight(D);
  for (int c = 0; c < D; ++c) {
    const int k = static_cast<int>(shapes[0].descriptors->kinds[c]);
    columnWeight[c] = o.weights[k] / perKind[k];
  }

  // Per shape and column: the value the histograms see (standardized on the
  // shape with standardizePerShape).
  std::vector<Eigen::VectorXd> shift(S, Eigen::VectorXd::Zero(D)), stretch(S, Eigen::VectorXd::Ones(D));
  if (o.standardizePerShape) {
    tbb::parallel_for(0, S, [&](int s) {
      const Eigen::VectorXd& a = *shapes[s].area;
      const Eigen::MatrixXd& v = shapes[s].descriptors->values;
      const double total = a.sum();
      for (int c = 0; c < D; ++c) {
        const double m = total > 0 ? a.dot(v.col(c)) / total : v.col(c).mean();
        const double var =
            total > 0 ? a.dot((v.col(c).array() - m).square().matrix()) / total : (v.col(c).array() - m).square().mean();
        const double sd = std::sqrt(var);
        shift[s][c] = m;
        stretch[s][c] = sd > 1e-12 * std::max(1.0, std::abs(m)) ? 1.0 / sd : 0.0;
      }
    });
  }
  auto value = [&](int s, Eigen::Index t, int c) {
    return (shapes[s].descriptors->values(t, c) - shift[s][c]) * stretch[s][c];
  };

  // Robust range of every column over the set (on at most ~200k faces,
  // taken at a fixed stride, to keep the sorts cheap on big sets).
  long long totalFaces = 0;
  for (const auto& sh : shapes) totalFaces += sh.area->size();
  const long long stride = std::max<long long>(1, totalFaces / 200000);
  std::vector<double> lo(D), hi(D);
  std::vector<int> active;
  tbb::parallel_for(0, D, [&](int c) {
    std::vector<std::pair<double, double>> pool;
    long long index = 0;
    for (int s = 0; s < S; ++s)
      for (Eigen::Index t = 0; t < shapes[s].area->size(); ++t, ++index)
        if (index % stride == 0) pool.emplace_back(value(s, t, c), (*shapes[s].area)[t]);
    double total = 0;
    for (const auto& p : pool) total += p.second;
    if (!(total > 0)) {  // all degenerate: count faces instead
      for (auto& p : pool) p.second = 1;
      total = static_cast<double>(pool.size());
    }
    std::sort(pool.begin(), pool.end());
    lo[c] = weightedQuantile(pool, total, o.rangeQuantile);
    hi[c] = weightedQuantile(pool, total, 1 - o.rangeQuantile);
    if (!(hi[c] > lo[c])) {  // robust range collapsed: fall back to the full range
      lo[c] = pool.front().first;
      hi[c] = pool.back().first;
    }
  });
  for (int c = 0; c < D; ++c)
    if (hi[c] > lo[c] && columnWeight[c] > 0) active.push_back(c);
  const int C = static_cast<int>(active.size());

  // Patch cumulative histograms: row = patch, C blocks of B-1 values.
  std::vector<int> firstPatch(S + 1, 0);
  for (int s = 0; s < S; ++s) firstPatch[s + 1] = firstPatch[s] + shapes[s].patches->patchCount;
  const int n = firstPatch[S];
  std::vector<int> shapeOf(n);
  for (int s = 0; s < S; ++s)
    for (int p = firstPatch[s]; p < firstPatch[s + 1]; ++p) shapeOf[p] = s;
  if (o.extraAffinity) {
    const Eigen::MatrixXd& x = *o.extraAffinity;
    if (x.rows() != n || x.cols() != n)
      throw InvalidInput("initialCoSegmentation: options.extraAffinity is " + std::to_string(x.rows()) + " x " +
                         std::to_string(x.cols()) + " for " + std::to_string(n) + " patches in all");
    if (!x.allFinite() || (x.array() < 0).any() ||
        (x - x.transpose()).cwiseAbs().maxCoeff() > 1e-12 * std::max(1.0, x.cwiseAbs().maxCoeff()))
      throw InvalidInput("initialCoSegmentation: options.extraAffinity must be symmetric, finite and >= 0");
  }
  const int K = o.clusters;
  if (K > n)
    throw InvalidInput("initialCoSegmentation: " + std::to_string(K) + " clusters asked for " + std::to_string(n) +
                       " patches in all");
  Eigen::MatrixXd cdf = Eigen::MatrixXd::Zero(n, static_cast<Eigen::Index>(C) * (B - 1));
  Eigen::VectorXd patchWeight = Eigen::VectorXd::Zero(n);
  tbb::parallel_for(0, S, [&](int s) {
    const InitialShape& sh = shapes[s];
    const int P = sh.patches->patchCount;
    Eigen::MatrixXd hist = Eigen::MatrixXd::Zero(P, static_cast<Eigen::Index>(C) * B);
    Eigen::VectorXd mass = Eigen::VectorXd::Zero(P), count = Eigen::VectorXd::Zero(P);
    for (Eigen::Index t = 0; t < sh.area->size(); ++t) {
      const int p = sh.patches->patchOfTriangle[t];
      mass[p] += (*sh.area)[t];
      count[p] += 1;
    }
    const double shapeArea = mass.sum();
    for (Eigen::Index t = 0; t < sh.area->size(); ++t) {
      const int p = sh.patches->patchOfTriangle[t];
      const double w = mass[p] > 0 ? (*sh.area)[t] : 1.0;  // a zero-area patch: count its faces
      for (int j = 0; j < C; ++j) {
        const int c = active[j];
        const double x = (value(s, t, c) - lo[c]) / (hi[c] - lo[c]);
        const int bin = std::clamp(static_cast<int>(std::floor(x * B)), 0, B - 1);
        hist(p, static_cast<Eigen::Index>(j) * B + bin) += w;
      }
    }
    for (int p = 0; p < P; ++p) {
      const double total = mass[p] > 0 ? mass[p] : count[p];
      for (int j = 0; j < C; ++j) {
        double acc = 0;
        for (int b = 0; b + 1 < B; ++b) {
          acc += hist(p, static_cast<Eigen::Index>(j) * B + b) / total;
          cdf(firstPatch[s] + p, static_cast<Eigen::Index>(j) * (B - 1) + b) = acc;
        }
      }
      // Share of the shape's area times the shape's patch count: mean 1 per shape.
      patchWeight[firstPatch[s] + p] = shapeArea > 0 ? std::max(1e-6, mass[p] / shapeArea * P) : 1.0;
    }
  });

  // Eq. 2, the EMD in units of the robust range (the 1/B), on a row-major
  // copy for cache-friendly distance loops.
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const RowMatrix F = cdf;
  std::vector<double> wcol(C);
  for (int c = 0; c < C; ++c) wcol[c] = columnWeight[active[c]] / (static_cast<double>(B) * B);
  auto fastDistance = [&](int i, int j) {
    const double* a = F.row(i).data();
    const double* b = F.row(j).data();
    double d = 0;
    for (int c = 0; c < C; ++c) {
      double emd = 0;
      for (int q = 0; q < B - 1; ++q) emd += std::abs(a[c * (B - 1) + q] - b[c * (B - 1) + q]);
      d += wcol[c] * emd * emd;
    }
    return d;
  };

  // Same-shape adjacency terms, in global patch ids: (i, j, adjacency * b^2).
  std::vector<std::tuple<int, int, double>> contacts;
  if (o.adjacency > 0) {
    // b_pq: the smoothness of the shared boundary (patches.hpp's PatchBoundary).
    std::vector<std::vector<PatchBoundary>> per(S);
    tbb::parallel_for(0, S, [&](int s) {
      if (shapes[s].graph)
        per[s] = patchBoundaries(*shapes[s].graph, *shapes[s].patches, dualEdgeAffinity(*shapes[s].graph));
    });
    for (int s = 0; s < S; ++s)
      for (const auto& c : per[s]) {
        const double smooth = c.smoothness();
        contacts.emplace_back(firstPatch[s] + c.p, firstPatch[s] + c.q, o.adjacency * smooth * smooth);
      }
  }

  const int scaleK = std::min(o.scaleNeighbor, n - 1);
  SpectralEigenOptions eigenOptions;
  eigenOptions.denseSolveLimit = 1000;
  const int over = K > 0 ? std::min(n, std::max(K, static_cast<int>(std::lround(o.overCluster * K)))) : 0;
  const int wanted = K > 0 ? over : std::min(n, 11);
  SpectralEigenpairs eig;
  // With over-clustering, the affinity is kept for the merges (one of the two).
  Eigen::MatrixXd denseAffinity;
  Eigen::SparseMatrix<double> sparseAffinity;

  if (n <= o.denseLimit) {
    Eigen::MatrixXd Dm = Eigen::MatrixXd::Zero(n, n);
    tbb::parallel_for(0, n, [&](int i) {
      for (int j = i + 1; j < n; ++j) Dm(i, j) = fastDistance(i, j);
    });
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < i; ++j) Dm(i, j) = Dm(j, i);
    Eigen::VectorXd sigma = Eigen::VectorXd::Ones(n);
    if (scaleK > 0) {
      tbb::parallel_for(0, n, [&](int i) {
        std::vector<double> row;
        row.reserve(n - 1);
        for (int j = 0; j < n; ++j)
          if (j != i) row.push_back(Dm(i, j));
        std::nth_element(row.begin(), row.begin() + (scaleK - 1), row.end());
        sigma[i] = std::sqrt(row[scaleK - 1]);
      });
    } else if (n > 1) {
      std::vector<double> all;
      all.reserve(static_cast<std::size_t>(n) * (n - 1) / 2);
      for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j) all.push_back(Dm(i, j));
      std::nth_element(all.begin(), all.begin() + all.size() / 2, all.end());
      sigma.setConstant(std::sqrt(all[all.size() / 2]));
    }
    // A floor keeps identical patches (sigma 0) from dividing by zero.
    const double floor = std::max(1e-12, 1e-3 * sigma.maxCoeff());
    for (int i = 0; i < n; ++i) sigma[i] = std::max(sigma[i], floor);
    Eigen::MatrixXd W(n, n);
    tbb::parallel_for(0, n, [&](int i) {
      for (int j = 0; j < n; ++j) {
        double a = i == j ? 0.0 : std::exp(-Dm(i, j) / (2 * sigma[i] * sigma[j]));
        if (o.areaWeighted) a *= patchWeight[i] * patchWeight[j];
        if (shapeOf[i] == shapeOf[j]) a *= o.sameShapeAffinity;
        W(i, j) = a;
      }
    });
    Dm.resize(0, 0);
    for (const auto& [i, j, a] : contacts) {
      W(i, j) += a;
      W(j, i) += a;
    }
    if (o.extraAffinity) {
      W += *o.extraAffinity;
      W.diagonal().setZero();
    }
    eig = normalizedLaplacianEigenpairs(W, wanted, eigenOptions);
    if (over > K) denseAffinity = std::move(W);
  } else {
    const int m = std::min(o.neighbors, n - 1);
    const int sk = std::min(std::max(scaleK, 1), m);
    std::vector<std::vector<std::pair<double, int>>> nearest(n);
    tbb::parallel_for(0, n, [&](int i) {
      std::vector<std::pair<double, int>> row;
      row.reserve(n - 1);
      for (int j = 0; j < n; ++j)
        if (j != i) row.emplace_back(fastDistance(i, j), j);
      std::partial_sort(row.begin(), row.begin() + m, row.end());
      row.resize(m);
      nearest[i] = std::move(row);
    });
    Eigen::VectorXd sigma(n);
    for (int i = 0; i < n; ++i) sigma[i] = std::sqrt(nearest[i][sk - 1].first);
    const double floor = std::max(1e-12, 1e-3 * sigma.maxCoeff());
    for (int i = 0; i < n; ++i) sigma[i] = std::max(sigma[i], floor);
    std::vector<std::pair<int, int>> pairs;
    for (int i = 0; i < n; ++i)
      for (const auto& [d, j] : nearest[i]) pairs.emplace_back(std::min(i, j), std::max(i, j));
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(2 * pairs.size());
    for (const auto& [i, j] : pairs) {
      double a = std::exp(-fastDistance(i, j) / (2 * sigma[i] * sigma[j]));
      if (o.areaWeighted) a *= patchWeight[i] * patchWeight[j];
      if (shapeOf[i] == shapeOf[j]) a *= o.sameShapeAffinity;
      trip.emplace_back(i, j, a);
      trip.emplace_back(j, i, a);
    }
    for (const auto& [i, j, a] : contacts) {  // summed with any kNN entry of the same pair
      trip.emplace_back(i, j, a);
      trip.emplace_back(j, i, a);
    }
    if (o.extraAffinity)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
          if (i != j && (*o.extraAffinity)(i, j) > 0) trip.emplace_back(i, j, (*o.extraAffinity)(i, j));
    Eigen::SparseMatrix<double> W(n, n);
    W.setFromTriplets(trip.begin(), trip.end());
    eigenOptions.shiftInvert = false;  // a k-nearest-neighbour graph fills in under Cholesky
    eig = normalizedLaplacianEigenpairs(W, wanted, eigenOptions);
    if (over > K) sparseAffinity = std::move(W);
  }

  int k = K;
  if (k == 0) {
    // Eigengap: k clusters use lambda_0..lambda_{k-1}; the gap after them is lambda_k - lambda_{k-1}.
    k = std::min(2, n);
    double bestGap = -1;
    for (int c = 2; c < eig.values.size(); ++c) {
      const double gap = eig.values[c] - eig.values[c - 1];
      if (gap > bestGap) bestGap = gap, k = c;
    }
  }
  KMeansOptions km;
  km.restarts = o.kmeansRestarts;
  km.seed = o.seed;
  Eigen::VectorXi cluster;
  if (K > 0 && over > K) {
    cluster = clusterSpectralEmbedding(eig.vectors.leftCols(over), over, km);
    cluster = mergeByNormalizedCut(cluster, over, K,
                                   n <= o.denseLimit ? clusterAssociation(cluster, over, denseAffinity)
                                                     : clusterAssociation(cluster, over, sparseAffinity));
  } else {
    cluster = clusterSpectralEmbedding(eig.vectors.leftCols(k), k, km);
  }

  InitialResult out;
  out.clusters = k;
  out.labels.resize(S);
  out.patchCluster.resize(S);
  for (int s = 0; s < S; ++s) {
    const int P = shapes[s].patches->patchCount;
    out.patchCluster[s] = cluster.segment(firstPatch[s], P);
    const Eigen::VectorXi& pot = shapes[s].patches->patchOfTriangle;
    out.labels[s].resize(pot.size());
    for (Eigen::Index t = 0; t < pot.size(); ++t) out.labels[s][t] = out.patchCluster[s][pot[t]];
  }
  return out;
}

}  // namespace coseg
