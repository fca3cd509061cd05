// SPDX-License-Identifier: GPL-3.0-or-later
// The normalized-cut eigensolver against a dense solve (repeated eigenvalues
// included), and spectral clustering recovering planted clusters.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "coseg/errors.hpp"
#include "coseg/spectral.hpp"

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using SparseD = Eigen::SparseMatrix<double>;

// `copies` identical disjoint cycles of `length` nodes (unit weights): the
// normalized Laplacian has eigenvalue 0 `copies` times and every other
// eigenvalue 1 - cos(2 pi j / length) 2 * copies times (exactly repeated).
SparseD identicalCycles(int copies, int length) {
  std::vector<Eigen::Triplet<double>> t;
  for (int c = 0; c < copies; ++c)
    for (int i = 0; i < length; ++i) {
      int a = c * length + i, b = c * length + (i + 1) % length;
      t.emplace_back(a, b, 1.0);
      t.emplace_back(b, a, 1.0);
    }
  SparseD W(copies * length, copies * length);
  W.setFromTriplets(t.begin(), t.end());
  return W;
}

// A torus grid graph: the symmetries of the square give multiplicities 2, 4 and 8.
SparseD torusGrid(int side) {
  std::vector<Eigen::Triplet<double>> t;
  auto id = [&](int i, int j) { return ((i + side) % side) * side + (j + side) % side; };
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j) {
      for (int b : {id(i + 1, j), id(i, j + 1)}) {
        t.emplace_back(id(i, j), b, 1.0);
        t.emplace_back(b, id(i, j), 1.0);
      }
    }
  SparseD W(side * side, side * side);
  W.setFromTriplets(t.begin(), t.end());
  return W;
}

// Reference: dense generalized eigenvalues of (D - W) v = lambda D v.
VectorXd denseReference(const SparseD& W) {
  MatrixXd Wd(W);
  VectorXd d = Wd.rowwise().sum();
  VectorXd dm = d.cwiseSqrt().cwiseInverse();
  MatrixXd L = MatrixXd::Identity(W.rows(), W.rows()) - dm.asDiagonal() * Wd * dm.asDiagonal();
  Eigen::SelfAdjointEigenSolver<MatrixXd> es(L);
  return es.eigenvalues();
}

double projectorGap(const MatrixXd& U, const MatrixXd& V) {
  return (U * U.transpose() - V * V.transpose()).norm();
}

coseg::SpectralEigenOptions lanczosOnly() {
  coseg::SpectralEigenOptions o;
  o.denseSolveLimit = 0;  // force the sparse path
  return o;
}

TEST(Spectral, RepeatedEigenvaluesOfIdenticalComponentsMatchDenseSolve) {
  const SparseD W = identicalCycles(6, 20);
  const VectorXd ref = denseReference(W);
  for (int k : {6, 8, 18, 20}) {
    // (Where the Krylov guard cannot certify the Lanczos result, the dense
    // fallback answers: either way the values must be the dense ones.)
    auto sparse = coseg::normalizedLaplacianEigenpairs(W, k, lanczosOnly());
    for (int i = 0; i < k; ++i) EXPECT_NEAR(sparse.values[i], ref[i], 1e-8) << "k=" << k << " i=" << i;
    // Columns orthonormal and true eigenvectors.
    EXPECT_LT((sparse.vectors.transpose() * sparse.vectors - MatrixXd::Identity(k, k)).norm(), 1e-8);
  }
  // k = 6 ends at a gap: the 6-dimensional null space itself must match.
  auto sparse = coseg::normalizedLaplacianEigenpairs(W, 6, lanczosOnly());
  coseg::SpectralEigenOptions denseOpt;
  denseOpt.denseSolveLimit = 1000;
  auto dense = coseg::normalizedLaplacianEigenpairs(W, 6, denseOpt);
  EXPECT_TRUE(dense.dense);
  EXPECT_LT(projectorGap(sparse.vectors, dense.vectors), 1e-6);
}

TEST(Spectral, TorusSymmetriesMatchDenseSolve) {
  const SparseD W = torusGrid(12);
  const VectorXd ref = denseReference(W);
  // Eigenvalue groups of the 12x12 torus: 1, 4, 4, 4, 8, ... ; k = 9 and 13 end at gaps.
  for (int k : {5, 9, 13, 17}) {
    auto sparse = coseg::normalizedLaplacianEigenpairs(W, k, lanczosOnly());
    for (int i = 0; i < k; ++i) EXPECT_NEAR(sparse.values[i], ref[i], 1e-8) << "k=" << k << " i=" << i;
  }
}

TEST(Spectral, GuardRecoversWhatPlainLanczosMisses) {
  // 12 identical components: null space of dimension 12; ask for exactly 12
  // with no extra pairs, so only the deflation check can complete it.
  const SparseD W = identicalCycles(12, 15);
  coseg::SpectralEigenOptions o = lanczosOnly();
  o.extraEigenpairs = 0;
  auto e = coseg::normalizedLaplacianEigenpairs(W, 12, o);
  for (int i = 0; i < 12; ++i) EXPECT_NEAR(e.values[i], 0.0, 1e-8) << i;
  // Plain restarted Lanczos finds only some of the 12 (measured: 3 with
  // Spectra 1.0.1); the guard must have added the rest.
  EXPECT_TRUE(e.dense || e.recoveredByGuard > 0);
}

TEST(Spectral, RandomWeightedGraphEigenvectorsMatchDenseSolve) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.1, 1.0);
  const int n = 300;
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < n; ++i)
    for (int d : {1, 2, 17}) {
      double wgt = u(rng);
      t.emplace_back(i, (i + d) % n, wgt);
      t.emplace_back((i + d) % n, i, wgt);
    }
  SparseD W(n, n);
  W.setFromTriplets(t.begin(), t.end());
  coseg::SpectralEigenOptions denseOpt;
  denseOpt.denseSolveLimit = n;
  auto dense = coseg::normalizedLaplacianEigenpairs(W, 10, denseOpt);
  auto sparse = coseg::normalizedLaplacianEigenpairs(W, 10, lanczosOnly());
  for (int i = 0; i < 10; ++i) {
    EXPECT_NEAR(sparse.values[i], dense.values[i], 1e-9);
    EXPECT_NEAR(std::abs(sparse.vectors.col(i).dot(dense.vectors.col(i))), 1.0, 1e-6) << i;
  }
  // Dense input gives the same as sparse input.
  auto fromDense = coseg::normalizedLaplacianEigenpairs(MatrixXd(W), 10, lanczosOnly());
  for (int i = 0; i < 10; ++i) EXPECT_NEAR(fromDense.values[i], dense.values[i], 1e-9);
}

// Three Gaussian blobs in the plane, Gaussian affinity: the normalized cut
// into three clusters must recover the blobs exactly.
TEST(Spectral, NormalizedCutRecoversThreeGaussianBlobs) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.3);
  const Eigen::Vector2d centre[3] = {{0, 0}, {4, 0}, {2, 3.5}};
  const int per = 60, n = 3 * per;
  MatrixXd X(n, 2);
  std::vector<int> truth(n);
  for (int i = 0; i < n; ++i) {
    truth[i] = i / per;
    X.row(i) = centre[truth[i]].transpose() + Eigen::RowVector2d(noise(rng), noise(rng));
  }
  MatrixXd A(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) A(i, j) = i == j ? 0.0 : std::exp(-(X.row(i) - X.row(j)).squaredNorm() / 2.0);
  for (int dense : {1, 0}) {
    coseg::NormalizedCutOptions o;
    o.eigen.denseSolveLimit = dense ? 1000 : 0;
    Eigen::VectorXi label = coseg::normalizedCutClusters(A, 3, o);
    // Same cluster iff same blob, for every pair.
    int wrong = 0;
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) wrong += (label[i] == label[j]) != (truth[i] == truth[j]);
    EXPECT_EQ(wrong, 0) << (dense ? "dense" : "lanczos");
  }
}

TEST(Spectral, KMeansIsDeterministicAtAnyThreadCountAndFillsEveryCluster) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  MatrixXd X(500, 3);
  for (int i = 0; i < X.rows(); ++i)
    for (int j = 0; j < 3; ++j) X(i, j) = g(rng);
  coseg::KMeansOptions o;
  o.restarts = 6;
  coseg::KMeansResult one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = coseg::kMeans(X, 12, nullptr, o);
  }
  two = coseg::kMeans(X, 12, nullptr, o);
  EXPECT_EQ(one.label, two.label);
  EXPECT_EQ(one.cost, two.cost);
  std::vector<int> count(12, 0);
  for (int i = 0; i < X.rows(); ++i) ++count[one.label[i]];
  for (int c = 0; c < 12; ++c) EXPECT_GT(count[c], 0) << c;
  // k = n: every point its own cluster.
  MatrixXd few = X.topRows(5);
  auto all = coseg::kMeans(few, 5, nullptr, o);
  EXPECT_NEAR(all.cost, 0.0, 1e-12);
  EXPECT_THROW(coseg::kMeans(few, 6, nullptr, o), coseg::InvalidInput);
}

}  // namespace

// The pivot search returns exactly what sorting every row would: on
// clustered points, on points with many equal distances (ties to the lower
// index), and with one pivot or more pivots than points.
TEST(NearestNeighbors, EqualsTheFullSortOnClustersAndTies) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.05);
  const int n = 600, dim = 5;
  Eigen::MatrixXd x(n, dim);
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < dim; ++c) x(i, c) = (i % 6) * (c == i % dim ? 1.0 : 0.0) + noise(rng);
  for (int i = 500; i < n; ++i) x.row(i) = x.row(i % 7).array().round();  // duplicates and equal distances
  const auto squared = [&](int i, int j) { return (x.row(i) - x.row(j)).squaredNorm(); };
  for (int pivots : {1, 16, 1000})
    for (int m : {1, 7, 30}) {
      const auto fast = coseg::nearestNeighbors(n, m, squared, pivots);
      ASSERT_EQ(static_cast<int>(fast.size()), n);
      for (int i = 0; i < n; ++i) {
        std::vector<std::pair<double, int>> all;
        for (int j = 0; j < n; ++j)
          if (j != i) all.emplace_back(squared(i, j), j);
        std::partial_sort(all.begin(), all.begin() + m, all.end());
        all.resize(m);
        ASSERT_EQ(fast[i], all) << "point " << i << ", m = " << m << ", pivots = " << pivots;
      }
    }
  EXPECT_THROW(coseg::nearestNeighbors(5, 5, squared), coseg::InvalidInput);
  EXPECT_THROW(coseg::nearestNeighbors(5, 0, squared), coseg::InvalidInput);
}
