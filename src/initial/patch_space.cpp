// SPDX-License-Identifier: GPL-3.0-or-later
// The patch histograms, Eq. 2's distance and Eq. 3's spectrum; see
// src/initial/patch_space.hpp and include/coseg/initial.hpp.
#include "initial/patch_space.hpp"

#include <tbb/parallel_for.h>

#include "coseg/spread.hpp"

#include <Eigen/SparseCore>
#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "coseg/errors.hpp"

namespace coseg::initial_detail {
namespace {

std::string shapeName(std::size_t s) { return "initialCoSegmentation: shape " + std::to_string(s); }

// Area-weighted quantile of (value, weight) pairs sorted by value.
double weightedQuantile(const std::vector<std::pair<double, double>>& sorted, double total, double q) {
  double acc = 0;
  for (const auto& [v, w] : sorted) {
    acc += w;
    if (acc >= q * total) return v;
  }
  return sorted.back().first;
}

// Per column: its kind's weight, shared among the kind's columns.
std::vector<double> columnWeights(const FaceDescriptors& descriptors, const InitialOptions& o) {
  std::array<int, kDescriptorKinds> perKind{};
  for (DescriptorKind k : descriptors.kinds) ++perKind[static_cast<int>(k)];
  std::vector<double> weight(descriptors.columns());
  for (int c = 0; c < descriptors.columns(); ++c) {
    const int k = static_cast<int>(descriptors.kinds[c]);
    weight[c] = o.weights[k] / perKind[k];
  }
  return weight;
}

// The robust range [lo, hi] of every column over the set (on at most ~200k
// faces, taken at a fixed stride, to keep the sorts cheap on big sets), and
// the columns that have a range and a weight.
struct ColumnRanges {
  std::vector<double> lo, hi;
  std::vector<int> active;
};


ColumnRanges robustRanges(const std::vector<InitialShape>& shapes, const InitialOptions& o,
                          const std::vector<double>& columnWeight, const std::vector<int>& owners) {
  const int S = static_cast<int>(shapes.size());
  const int D = shapes[0].descriptors->columns();
  long long totalFaces = 0;
  std::vector<long long> firstFace(S + 1, 0);
  for (int s = 0; s < S; ++s) firstFace[s + 1] = totalFaces += shapes[s].area->size();
  const long long stride = std::max<long long>(1, totalFaces / 200000);
  // The faces taken, per shape (index % stride == 0), and their
  // descriptors, read on the shape's owner.
  std::vector<std::vector<Eigen::Index>> taken(S);
  for (int s = 0; s < S; ++s)
    for (long long index = (firstFace[s] + stride - 1) / stride * stride; index < firstFace[s + 1]; index += stride)
      taken[s].push_back(static_cast<Eigen::Index>(index - firstFace[s]));
  std::vector<Eigen::MatrixXd> values(S);
  runOwned(
      shapeSpread(), owners,
      [&](size_t s) {
        values[s] = shapes[s].descriptors->values(taken[s], Eigen::all);
      },
      [&](size_t s, std::string& out) { bytes::putMatrix(out, values[s]); },
      [&](size_t s, bytes::Reader& in) { values[s] = in.getMatrix<Eigen::MatrixXd>(); });
  ColumnRanges r{std::vector<double>(D), std::vector<double>(D), {}};
  tbb::parallel_for(0, D, [&](int c) {
    std::vector<std::pair<double, double>> pool;
    for (int s = 0; s < S; ++s)
      for (size_t i = 0; i < taken[s].size(); ++i)
        pool.emplace_back(values[s](static_cast<Eigen::Index>(i), c), (*shapes[s].area)[taken[s][i]]);
    double total = 0;
    for (const auto& p : pool) total += p.second;
    if (!(total > 0)) {  // all degenerate: count faces instead
      for (auto& p : pool) p.second = 1;
      total = static_cast<double>(pool.size());
    }
    std::sort(pool.begin(), pool.end());
    r.lo[c] = weightedQuantile(pool, total, o.rangeQuantile);
    r.hi[c] = weightedQuantile(pool, total, 1 - o.rangeQuantile);
    if (!(r.hi[c] > r.lo[c])) {  // robust range collapsed: fall back to the full range
      r.lo[c] = pool.front().first;
      r.hi[c] = pool.back().first;
    }
  });
  for (int c = 0; c < D; ++c)
    if (r.hi[c] > r.lo[c] && columnWeight[c] > 0) r.active.push_back(c);
  return r;
}

// Every patch of every shape (shape by shape, each in patch-id order): its
// area-weighted cumulative histograms, C blocks of B - 1 values per row.
struct PatchHistograms {
  Eigen::MatrixXd cdf;
  /// firstPatch[s] = the row of shape s's patch 0; firstPatch[S] = all patches.
  std::vector<int> firstPatch;
  /// Per patch: its area over its shape's area (faces where the shape has none).
  Eigen::VectorXd shapeShare;
};

PatchHistograms patchHistograms(const std::vector<InitialShape>& shapes, const ColumnRanges& ranges, int B,
                                const std::vector<int>& owners) {
  const int S = static_cast<int>(shapes.size());
  const int C = static_cast<int>(ranges.active.size());
  PatchHistograms out;
  out.firstPatch.assign(S + 1, 0);
  for (int s = 0; s < S; ++s) out.firstPatch[s + 1] = out.firstPatch[s] + shapes[s].patches->patchCount;
  out.cdf = Eigen::MatrixXd::Zero(out.firstPatch[S], static_cast<Eigen::Index>(C) * (B - 1));
  out.shapeShare = Eigen::VectorXd::Zero(out.firstPatch[S]);
  // Each shape's rows on its owner (spread.hpp).
  runOwned(shapeSpread(), owners, [&](size_t shape) {
    const int s = static_cast<int>(shape);
    const InitialShape& sh = shapes[s];
    const int P = sh.patches->patchCount;
    Eigen::MatrixXd hist = Eigen::MatrixXd::Zero(P, static_cast<Eigen::Index>(C) * B);
    Eigen::VectorXd mass = Eigen::VectorXd::Zero(P), count = Eigen::VectorXd::Zero(P);
    for (Eigen::Index t = 0; t < sh.area->size(); ++t) {
      const int p = sh.patches->patchOfTriangle[t];
      mass[p] += (*sh.area)[t];
      count[p] += 1;
    }
    for (Eigen::Index t = 0; t < sh.area->size(); ++t) {
      const int p = sh.patches->patchOfTriangle[t];
      const double w = mass[p] > 0 ? (*sh.area)[t] : 1.0;  // a zero-area patch: count its faces
      for (int j = 0; j < C; ++j) {
        const int c = ranges.active[j];
        const double x = (sh.descriptors->values(t, c) - ranges.lo[c]) / (ranges.hi[c] - ranges.lo[c]);
        const int bin = std::clamp(static_cast<int>(std::floor(x * B)), 0, B - 1);
        hist(p, static_cast<Eigen::Index>(j) * B + bin) += w;
      }
    }
    const double shapeMass = mass.sum();
    for (int p = 0; p < P; ++p) {
      out.shapeShare[out.firstPatch[s] + p] = shapeMass > 0 ? mass[p] / shapeMass : count[p] / count.sum();
      const double total = mass[p] > 0 ? mass[p] : count[p];
      for (int j = 0; j < C; ++j) {
        double acc = 0;
        for (int b = 0; b + 1 < B; ++b) {
          acc += hist(p, static_cast<Eigen::Index>(j) * B + b) / total;
          out.cdf(out.firstPatch[s] + p, static_cast<Eigen::Index>(j) * (B - 1) + b) = acc;
        }
      }
    }
  }, [&](size_t s, std::string& bytes) {
    const int first = out.firstPatch[s], P = out.firstPatch[s + 1] - first;
    bytes::putMatrix(bytes, Eigen::MatrixXd(out.cdf.middleRows(first, P)));
    bytes::putMatrix(bytes, Eigen::VectorXd(out.shapeShare.segment(first, P)));
  }, [&](size_t s, bytes::Reader& in) {
    const int first = out.firstPatch[s], P = out.firstPatch[s + 1] - first;
    out.cdf.middleRows(first, P) = in.getMatrix<Eigen::MatrixXd>();
    out.shapeShare.segment(first, P) = in.getMatrix<Eigen::VectorXd>();
  });
  return out;
}

// A floor keeps identical patches (sigma 0) from dividing by zero.
void floorScales(Eigen::VectorXd& sigma) {
  const double floor = std::max(1e-12, 1e-3 * sigma.maxCoeff());
  for (Eigen::Index i = 0; i < sigma.size(); ++i) sigma[i] = std::max(sigma[i], floor);
}

// Eq. 3 on every pair (dense), locally scaled (or by the median with
// scaleNeighbor 0), and its `wanted` smallest normalized-Laplacian eigenpairs.
SpectralEigenpairs denseSpectrum(const PatchDistance& distance, int scaleK, int wanted,
                                 const SpectralEigenOptions& eigenOptions) {
  const int n = distance.patches();
  Eigen::MatrixXd Dm = Eigen::MatrixXd::Zero(n, n);
  tbb::parallel_for(0, n, [&](int i) {
    for (int j = i + 1; j < n; ++j) Dm(i, j) = distance(i, j);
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
  floorScales(sigma);
  Eigen::MatrixXd W(n, n);
  tbb::parallel_for(0, n, [&](int i) {
    for (int j = 0; j < n; ++j) W(i, j) = i == j ? 0.0 : std::exp(-Dm(i, j) / (2 * sigma[i] * sigma[j]));
  });
  Dm.resize(0, 0);
  return normalizedLaplacianEigenpairs(W, wanted, eigenOptions);
}

// Eq. 3 on the `neighbors` nearest patches of each patch (symmetrized by
// union), locally scaled, and its smallest eigenpairs.
SpectralEigenpairs sparseSpectrum(const PatchDistance& distance, int neighbors, int scaleK, int wanted,
                                  SpectralEigenOptions eigenOptions, const ShapeSpread* spread) {
  const int n = distance.patches();
  const int m = std::min(neighbors, n - 1);
  const int sk = std::min(std::max(scaleK, 1), m);
  // sqrt(d) is a metric (an L2 norm of the columns' EMDs, each a metric), so
  // the pivots' triangle inequalities find the exact neighbours without
  // measuring all n^2 pairs.
  const std::vector<std::vector<std::pair<double, int>>> nearest =
      nearestNeighbors(n, m, [&](int i, int j) { return distance(i, j); }, 16, spread);
  Eigen::VectorXd sigma(n);
  for (int i = 0; i < n; ++i) sigma[i] = std::sqrt(nearest[i][sk - 1].first);
  floorScales(sigma);
  std::vector<std::pair<int, int>> pairs;
  for (int i = 0; i < n; ++i)
    for (const auto& [d, j] : nearest[i]) pairs.emplace_back(std::min(i, j), std::max(i, j));
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(2 * pairs.size());
  for (const auto& [i, j] : pairs) {
    const double a = std::exp(-distance(i, j) / (2 * sigma[i] * sigma[j]));
    trip.emplace_back(i, j, a);
    trip.emplace_back(j, i, a);
  }
  Eigen::SparseMatrix<double> W(n, n);
  W.setFromTriplets(trip.begin(), trip.end());
  eigenOptions.shiftInvert = false;  // a k-nearest-neighbour graph fills in under Cholesky
  return normalizedLaplacianEigenpairs(W, wanted, eigenOptions);
}

}  // namespace

std::vector<int> initialOwners(const std::vector<InitialShape>& shapes) {
  std::vector<std::int64_t> faces;
  for (const auto& sh : shapes) faces.push_back(sh.area->size());
  return shapeOwners(faces, shapeSpread().ranks());
}

void validateInitialInput(const std::vector<InitialShape>& shapes, const CommonOptions& common,
                          const InitialOptions& o, const std::string& where) {
  if (shapes.empty()) throw InvalidInput(where + ": no shapes");
  validateCommonOptions(common, 0, where);
  for (double w : o.weights)
    if (!(w >= 0) || !std::isfinite(w))
      throw InvalidInput("initialCoSegmentation: descriptor weights must be finite and >= 0");
  if (o.bins < 2) throw InvalidInput("initialCoSegmentation: options.bins must be >= 2");
  if (!(o.rangeQuantile >= 0 && o.rangeQuantile < 0.5))
    throw InvalidInput("initialCoSegmentation: options.rangeQuantile must be in [0, 0.5)");
  if (o.kmeansRestarts < 1 || o.denseLimit < 1 || o.neighbors < 1 || o.scaleNeighbor < 0)
    throw InvalidInput(
        "initialCoSegmentation: kmeansRestarts, denseLimit and neighbors must be >= 1, scaleNeighbor >= 0");
  const InitialShape& first = shapes[0];
  for (std::size_t s = 0; s < shapes.size(); ++s) {
    const InitialShape& sh = shapes[s];
    if (!sh.area || !sh.descriptors || !sh.patches) throw InvalidInput(shapeName(s) + " has a null pointer");
    const Eigen::Index nt = sh.area->size();
    // With several processes, a shape's descriptors and patch ids are on
    // its owner alone.
    const bool elsewhere = sh.descriptors->values.rows() == 0 && shapeSpread().ranks() > 1;
    const bool noIds = elsewhere && sh.patches->patchOfTriangle.size() == 0;
    if ((!elsewhere && sh.descriptors->values.rows() != nt) || (!noIds && sh.patches->patchOfTriangle.size() != nt))
      throw InvalidInput(shapeName(s) + ": " + std::to_string(nt) + " areas, " +
                         std::to_string(sh.descriptors->values.rows()) + " descriptor rows, " +
                         std::to_string(sh.patches->patchOfTriangle.size()) + " patch ids; all must match");
    if (nt == 0) throw InvalidInput(shapeName(s) + " has no triangles");
    if (sh.descriptors->columns() != first.descriptors->columns() ||
        sh.descriptors->kinds != first.descriptors->kinds ||
        static_cast<int>(sh.descriptors->kinds.size()) != sh.descriptors->columns())
      throw InvalidInput(shapeName(s) + ": descriptor columns differ from shape 0's (or kinds missing)");
    if (sh.patches->patchCount < 1) throw InvalidInput(shapeName(s) + " has no patches");
    std::vector<char> used(sh.patches->patchCount, noIds);
    for (Eigen::Index t = 0; t < nt; ++t) {
      const int p = noIds ? 0 : sh.patches->patchOfTriangle[t];
      if (p < 0 || p >= sh.patches->patchCount)
        throw InvalidInput(shapeName(s) + ": triangle " + std::to_string(t) + " has patch " + std::to_string(p) +
                           ", outside [0, " + std::to_string(sh.patches->patchCount) + ")");
      used[p] = 1;
      if (!((*sh.area)[t] >= 0) || !std::isfinite((*sh.area)[t]))
        throw InvalidInput(shapeName(s) + ": triangle " + std::to_string(t) + " has a negative or non-finite area");
      for (int c = 0; c < sh.descriptors->columns() && !elsewhere; ++c)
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

PatchDistance::PatchDistance(const Eigen::MatrixXd& cdf, const std::vector<double>& activeWeight, int bins)
    : F_(cdf), C_(static_cast<int>(activeWeight.size())), B_(bins), wcol_(C_) {
  for (int c = 0; c < C_; ++c) wcol_[c] = activeWeight[c] / (static_cast<double>(bins) * bins);
}

double PatchDistance::operator()(int i, int j) const {
  const double* a = F_.row(i).data();
  const double* b = F_.row(j).data();
  double d = 0;
  for (int c = 0; c < C_; ++c) {
    double emd = 0;
    for (int q = 0; q < B_ - 1; ++q) emd += std::abs(a[c * (B_ - 1) + q] - b[c * (B_ - 1) + q]);
    d += wcol_[c] * emd * emd;
  }
  return d;
}

PatchDistance PatchDistance::subset(const std::vector<int>& rows) const {
  PatchDistance out;
  out.F_.resize(static_cast<Eigen::Index>(rows.size()), F_.cols());
  for (std::size_t r = 0; r < rows.size(); ++r) out.F_.row(static_cast<Eigen::Index>(r)) = F_.row(rows[r]);
  out.C_ = C_;
  out.B_ = B_;
  out.wcol_ = wcol_;
  return out;
}

PatchSpace buildPatchSpace(const std::vector<InitialShape>& shapes, const InitialOptions& o) {
  const ShareTopic topic("initial");
  const std::vector<double> columnWeight = columnWeights(*shapes[0].descriptors, o);
  const std::vector<int> owners = initialOwners(shapes);
  const ColumnRanges ranges = robustRanges(shapes, o, columnWeight, owners);
  PatchHistograms histograms = patchHistograms(shapes, ranges, o.bins, owners);
  std::vector<double> activeWeight;
  for (int c : ranges.active) activeWeight.push_back(columnWeight[c]);
  return PatchSpace{PatchDistance(histograms.cdf, activeWeight, o.bins), std::move(histograms.firstPatch),
                    std::move(histograms.shapeShare)};
}

SpectralEigenpairs patchSpectrum(const PatchDistance& distance, int wanted, const InitialOptions& o,
                                 const ShapeSpread* spread) {
  const ShareTopic topic("initial");
  const int n = distance.patches();
  const int scaleK = std::min(o.scaleNeighbor, n - 1);
  SpectralEigenOptions eigenOptions;
  eigenOptions.denseSolveLimit = 1000;
  return n <= o.denseLimit ? denseSpectrum(distance, scaleK, wanted, eigenOptions)
                           : sparseSpectrum(distance, o.neighbors, scaleK, wanted, eigenOptions, spread);
}

}  // namespace coseg::initial_detail
