// SPDX-License-Identifier: GPL-3.0-or-later
// Normalized-cut eigenproblem and k-means; see include/coseg/spectral.hpp.
#include "coseg/spectral.hpp"

#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SparseCholesky>
#include <Spectra/SymEigsSolver.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <type_traits>
#include <vector>

#include "coseg/errors.hpp"
#include "coseg/random.hpp"

namespace coseg {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using SparseMatrixD = Eigen::SparseMatrix<double>;

// D^{-1/2}, with 0 for nodes of zero degree (decoupled).
VectorXd inverseSqrtDegree(const VectorXd& degree) {
  VectorXd dm(degree.size());
  for (Index i = 0; i < degree.size(); ++i) dm[i] = degree[i] > 0 ? 1.0 / std::sqrt(degree[i]) : 0.0;
  return dm;
}

// y = M x with M = D^{-1/2} W D^{-1/2}; the operator Spectra iterates on.
template <class Matrix>
class NormalizedAffinityOp {
 public:
  using Scalar = double;
  NormalizedAffinityOp(const Matrix& W, const VectorXd& dm) : W_(W), dm_(dm) {}
  Index rows() const { return W_.rows(); }
  Index cols() const { return W_.cols(); }
  void perform_op(const double* x, double* y) const {
    Eigen::Map<const VectorXd> xin(x, rows());
    Eigen::Map<VectorXd> yout(y, rows());
    VectorXd scaled = dm_.cwiseProduct(xin);
    yout.noalias() = W_ * scaled;
    yout = dm_.cwiseProduct(yout);
  }

 private:
  const Matrix& W_;
  const VectorXd& dm_;
};

// Gram-Schmidt (twice per column), dropping columns that are (nearly) in the
// span of the ones before.
MatrixXd orthonormalBasis(const MatrixXd& A) {
  MatrixXd Q(A.rows(), A.cols());
  Index kept = 0;
  for (Index c = 0; c < A.cols(); ++c) {
    VectorXd v = A.col(c);
    const double before = v.norm();
    for (int pass = 0; pass < 2 && kept > 0; ++pass) v -= Q.leftCols(kept) * (Q.leftCols(kept).transpose() * v);
    const double after = v.norm();
    // A column that is mostly in the span already would be amplified noise
    // once normalized: drop it (the guard finds any direction really missing).
    if (!(after > 1e-2 * before) || after == 0) continue;
    Q.col(kept++) = v / after;
  }
  return Q.leftCols(kept);
}

struct TopPairs {
  VectorXd values;  // descending
  MatrixXd vectors;
  bool ok = false;
};

// The `nev` largest eigenpairs of a symmetric operator by Lanczos. With
// `retries`, a run that does not converge is repeated with a larger subspace
// and more iterations. A run that still fails returns the pairs that did
// converge, with ok = false.
template <class Op>
TopPairs lanczosTop(Op& op, Index nev, int maxIterations, double tolerance, int retries) {
  const Index n = op.rows();
  TopPairs out;
  for (int attempt = 0; attempt <= retries && !out.ok; ++attempt) {
    Index ncv = std::min<Index>(n, std::max<Index>(2 * nev + 1, nev + 20) * (attempt + 1));
    if (ncv <= nev) break;
    Spectra::SymEigsSolver<Op> eigs(op, nev, ncv);
    eigs.init();
    const Index converged = eigs.compute(Spectra::SortRule::LargestAlge, maxIterations * (1 + 4 * attempt),
                                         tolerance, Spectra::SortRule::LargestAlge);
    out.ok = eigs.info() == Spectra::CompInfo::Successful;
    if (out.ok || converged > 0) {
      out.values = eigs.eigenvalues();
      out.vectors = eigs.eigenvectors();
    }
  }
  return out;
}

template <class Matrix>
SpectralEigenpairs denseSolve(const Matrix& W, const VectorXd& dm, int k) {
  const Index n = W.rows();
  MatrixXd M = MatrixXd(W);
  M = dm.asDiagonal() * M * dm.asDiagonal();
  M = 0.5 * (M + M.transpose());
  Eigen::SelfAdjointEigenSolver<MatrixXd> es(M);
  if (es.info() != Eigen::Success)
    throw SolverError("normalized cut: dense eigensolver failed on a graph of " + std::to_string(n) +
                      " nodes");
  SpectralEigenpairs out;
  out.dense = true;
  out.values.resize(k);
  out.vectors.resize(n, k);
  for (int i = 0; i < k; ++i) {  // eigenvalues of M come ascending: take the top k
    out.values[i] = 1.0 - es.eigenvalues()[n - 1 - i];
    out.vectors.col(i) = es.eigenvectors().col(n - 1 - i);
  }
  return out;
}

// y = (L + shift I)^{-1} x by a sparse Cholesky factorization.
class ShiftInvertOp {
 public:
  using Scalar = double;
  explicit ShiftInvertOp(const SparseMatrixD& A) : n_(A.rows()) { ldlt_.compute(A); }
  bool ok() const { return ldlt_.info() == Eigen::Success; }
  Index rows() const { return n_; }
  Index cols() const { return n_; }
  void perform_op(const double* x, double* y) const {
    Eigen::Map<const VectorXd> xin(x, n_);
    Eigen::Map<VectorXd>(y, n_) = ldlt_.solve(xin);
  }

 private:
  Index n_;
  Eigen::SimplicialLDLT<SparseMatrixD> ldlt_;
};

// Lanczos for the `nev` largest eigenpairs of `op` (whose eigenvalues fall
// as lambda grows; toLambda maps them back), then the guard.
template <class Op, class ToLambda, class Dense>
SpectralEigenpairs lanczosWithGuard(Op& op, Index n, int k, Index nev, const SpectralEigenOptions& options,
                                    ToLambda toLambda, Dense dense) {
  TopPairs top = lanczosTop(op, nev, 1000, 1e-10, 1);
  if (!top.ok) {
    if (n <= options.denseFallbackLimit) return dense();
    throw SolverError("normalized cut: Lanczos did not converge on a graph of " + std::to_string(n) +
                      " nodes (" + std::to_string(nev) + " eigenpairs)");
  }
  // Lanczos can return near-duplicate vectors inside a repeated eigenspace:
  // keep an orthonormal basis of what it found.
  MatrixXd U = orthonormalBasis(top.vectors);
  int recovered = 0;
  // Guard against eigenvalues Lanczos missed (exactly repeated eigenvalues of
  // symmetric shapes or identical components: restarted Lanczos sees one
  // vector per eigenspace from its start vector). A Krylov space of the
  // operator projected off the found pairs, (I - UU^T) M (I - UU^T), is
  // explored with full reorthogonalization; its Ritz values are lower bounds
  // of what is left, so any above the k-th found value is a missed
  // eigenvalue: accurate ones are added, inaccurate ones call for a larger space.
  // A block start (not one vector) so that each round can see up to `block`
  // missing vectors of one eigenspace.
  const Index block = std::max<Index>(8, k);
  Index krylov = std::max<Index>(40, 3 * block);
  const Index maxKrylov = 4 * krylov;
  bool certified = options.guardRounds <= 0;
  for (int round = 0; round < options.guardRounds; ++round) {
    const Index m = std::min<Index>(krylov, n - U.cols() - 1);
    if (m < 1) break;
    MatrixXd MU(n, U.cols());
    for (Index c = 0; c < U.cols(); ++c) op.perform_op(U.col(c).data(), MU.col(c).data());
    VectorXd rq = (U.cwiseProduct(MU)).colwise().sum().transpose();
    std::vector<double> sorted(rq.data(), rq.data() + rq.size());
    std::sort(sorted.begin(), sorted.end(), std::greater<double>());
    const double bar = sorted[std::min<std::size_t>(k, sorted.size()) - 1] - 1e-9;

    MatrixXd V(n, m), MV(n, m);
    random::SplitMix64 rng(random::salt::kSpectralStart + static_cast<uint64_t>(round));
    VectorXd v(n);
    for (Index i = 0; i < n; ++i) v[i] = rng.uniform() - 0.5;
    Index built = 0;
    for (Index j = 0; j < m; ++j) {
      for (int pass = 0; pass < 2; ++pass) {  // classical Gram-Schmidt, twice
        v -= U * (U.transpose() * v);
        if (built > 0) v -= V.leftCols(built) * (V.leftCols(built).transpose() * v);
      }
      const double norm = v.norm();
      if (norm < 1e-10) break;  // the space is invariant: it holds all that is left
      V.col(j) = v / norm;
      op.perform_op(V.col(j).data(), MV.col(j).data());
      MV.col(j) -= U * (U.transpose() * MV.col(j));
      ++built;
      if (j + 1 < block) {
        for (Index i = 0; i < n; ++i) v[i] = rng.uniform() - 0.5;
      } else {
        v = MV.col(j + 1 - block);
      }
    }
    if (built == 0) break;
    MatrixXd H = V.leftCols(built).transpose() * MV.leftCols(built);
    H = 0.5 * (H + H.transpose());
    Eigen::SelfAdjointEigenSolver<MatrixXd> ritz(H);
    int added = 0, unsure = 0;
    MatrixXd grown = U;
    for (Index c = built - 1; c >= 0 && ritz.eigenvalues()[c] > bar; --c) {
      VectorXd x = V.leftCols(built) * ritz.eigenvectors().col(c);
      const double residual = (MV.leftCols(built) * ritz.eigenvectors().col(c) - ritz.eigenvalues()[c] * x).norm();
      if (residual > 1e-6) {  // accurate enough to embed; the final Rayleigh-Ritz polishes it
        ++unsure;
        continue;
      }
      grown.conservativeResize(Eigen::NoChange, grown.cols() + 1);
      grown.col(grown.cols() - 1) = x;
      ++added;
    }
    if (added == 0 && unsure == 0) {
      certified = true;
      break;
    }
    if (added == 0) {
      if (krylov >= maxKrylov) break;  // not resolved: the dense fallback decides
      krylov = std::min(2 * krylov, maxKrylov);  // something is there but not resolved yet
      continue;
    }
    recovered += added;
    U = orthonormalBasis(grown);
  }
  // What the guard could not certify is solved densely where affordable.
  if (!certified && n <= options.denseFallbackLimit) {
    SpectralEigenpairs out = dense();
    out.recoveredByGuard = recovered;
    return out;
  }
  // Rayleigh-Ritz on the span of everything found gives exact Ritz pairs.
  MatrixXd MU(n, U.cols());
  for (Index c = 0; c < U.cols(); ++c) op.perform_op(U.col(c).data(), MU.col(c).data());
  MatrixXd H = U.transpose() * MU;
  H = 0.5 * (H + H.transpose());
  Eigen::SelfAdjointEigenSolver<MatrixXd> small(H);
  const Index m = U.cols();
  SpectralEigenpairs out;
  out.recoveredByGuard = recovered;
  out.values.resize(k);
  out.vectors.resize(n, k);
  for (int i = 0; i < k; ++i) {
    out.values[i] = toLambda(small.eigenvalues()[m - 1 - i]);
    out.vectors.col(i) = U * small.eigenvectors().col(m - 1 - i);
  }
  return out;
}

template <class Matrix>
SpectralEigenpairs solve(const Matrix& W, int k, const SpectralEigenOptions& options) {
  const Index n = W.rows();
  if (W.cols() != n)
    throw InvalidInput("normalized cut: affinity matrix is " + std::to_string(W.rows()) + " x " +
                       std::to_string(W.cols()) + ", must be square");
  if (k < 1 || k > n)
    throw InvalidInput("normalized cut: asked for " + std::to_string(k) + " eigenvectors of a graph of " +
                       std::to_string(n) + " nodes");
  VectorXd degree = W * VectorXd::Ones(n);
  for (Index i = 0; i < n; ++i)
    if (!(degree[i] >= 0) || !std::isfinite(degree[i]))
      throw InvalidInput("normalized cut: node " + std::to_string(i) +
                         " has a negative or non-finite degree; affinities must be finite and >= 0");
  const VectorXd dm = inverseSqrtDegree(degree);

  const Index nev = std::min<Index>(k + std::max(0, options.extraEigenpairs), n - 2);
  if (n <= options.denseSolveLimit || nev < k) return denseSolve(W, dm, k);

  auto dense = [&] { return denseSolve(W, dm, k); };
  if constexpr (std::is_same_v<Matrix, SparseMatrixD>) {
    if (options.shiftInvert) {
      // Shift-invert: the smallest lambda of the normalized Laplacian are the
      // largest 1 / (lambda + shift) of (L + shift I)^{-1}, well separated even
      // where lambda crowds near 0 (mesh-like graphs).
      constexpr double shift = 1e-3;
      SparseMatrixD A = dm.asDiagonal() * W * dm.asDiagonal();
      A = -A;
      SparseMatrixD I(n, n);
      I.setIdentity();
      A += (1.0 + shift) * I;
      ShiftInvertOp op(A);
      if (op.ok())
        return lanczosWithGuard(op, n, k, nev, options, [](double nu) { return 1.0 / nu - shift; }, dense);
    }
  }
  NormalizedAffinityOp<Matrix> op(W, dm);
  return lanczosWithGuard(op, n, k, nev, options, [](double mu) { return 1.0 - mu; }, dense);
}

// Squared distances of every row of `points` to `center`.
double squaredDistance(const MatrixXd& points, Index row, const MatrixXd& centers, Index c) {
  return (points.row(row) - centers.row(c)).squaredNorm();
}

KMeansResult kMeansOnce(const MatrixXd& X, int k, const VectorXd& w, const KMeansOptions& options,
                        uint64_t seed) {
  const Index n = X.rows();
  random::SplitMix64 rng(seed);
  MatrixXd centers(k, X.cols());
  // k-means++ seeding: each next centre drawn with probability ~ w * D^2.
  VectorXd best(n);
  {
    double total = w.sum();
    double r = rng.uniform() * total;
    Index first = 0;
    for (double acc = 0; first < n - 1; ++first) {
      acc += w[first];
      if (acc > r) break;
    }
    centers.row(0) = X.row(first);
    for (Index i = 0; i < n; ++i) best[i] = squaredDistance(X, i, centers, 0);
    for (int c = 1; c < k; ++c) {
      double mass = 0;
      for (Index i = 0; i < n; ++i) mass += w[i] * best[i];
      Index pick = 0;
      if (mass > 0) {
        double t = rng.uniform() * mass, acc = 0;
        for (pick = 0; pick < n - 1; ++pick) {
          acc += w[pick] * best[pick];
          if (acc > t) break;
        }
      } else {
        pick = static_cast<Index>(rng.below(static_cast<uint64_t>(n)));
      }
      centers.row(c) = X.row(pick);
      for (Index i = 0; i < n; ++i) best[i] = std::min(best[i], squaredDistance(X, i, centers, c));
    }
  }
  Eigen::VectorXi label = Eigen::VectorXi::Constant(n, -1);
  for (int it = 0; it < std::max(1, options.maxIterations); ++it) {
    bool changed = false;
    for (Index i = 0; i < n; ++i) {
      int arg = 0;
      double bd = std::numeric_limits<double>::infinity();
      for (int c = 0; c < k; ++c) {
        double d = squaredDistance(X, i, centers, c);
        if (d < bd) bd = d, arg = c;
      }
      best[i] = bd;
      if (label[i] != arg) label[i] = arg, changed = true;
    }
    // Re-seed empty clusters at the point farthest from its centre.
    std::vector<double> mass(k, 0.0);
    for (Index i = 0; i < n; ++i) mass[label[i]] += w[i];
    for (int c = 0; c < k; ++c) {
      if (mass[c] > 0) continue;
      Index far = 0;
      for (Index i = 1; i < n; ++i)
        if (best[i] > best[far]) far = i;
      if (best[far] <= 0) break;  // fewer than k distinct points
      mass[label[far]] -= w[far];
      label[far] = c;
      mass[c] += w[far];
      best[far] = 0;
      changed = true;
    }
    centers.setZero();
    for (Index i = 0; i < n; ++i) centers.row(label[i]) += w[i] * X.row(i);
    for (int c = 0; c < k; ++c)
      if (mass[c] > 0) centers.row(c) /= mass[c];
    if (!changed) break;
  }
  KMeansResult out;
  out.cost = 0;
  for (Index i = 0; i < n; ++i) out.cost += w[i] * squaredDistance(X, i, centers, label[i]);
  out.label = label;
  out.centers = centers;
  return out;
}

}  // namespace

SpectralEigenpairs normalizedLaplacianEigenpairs(const SparseMatrixD& W, int k, const SpectralEigenOptions& options) {
  return solve(W, k, options);
}
SpectralEigenpairs normalizedLaplacianEigenpairs(const MatrixXd& W, int k, const SpectralEigenOptions& options) {
  return solve(W, k, options);
}

KMeansResult kMeans(const MatrixXd& points, int k, const VectorXd* weights, const KMeansOptions& options) {
  const Index n = points.rows();
  if (k < 1 || k > n)
    throw InvalidInput("k-means: k = " + std::to_string(k) + " for " + std::to_string(n) +
                       " points; need 1 <= k <= points");
  VectorXd w = VectorXd::Ones(n);
  if (weights) {
    if (weights->size() != n)
      throw InvalidInput("k-means: " + std::to_string(weights->size()) + " weights for " + std::to_string(n) +
                         " points");
    w = *weights;
    for (Index i = 0; i < n; ++i)
      if (!(w[i] > 0))
        throw InvalidInput("k-means: weight of point " + std::to_string(i) + " is not positive");
  }
  const int restarts = std::max(1, options.restarts);
  std::vector<KMeansResult> runs(restarts);
  tbb::parallel_for(0, restarts, [&](int r) {
    runs[r] = kMeansOnce(points, k, w, options, random::SplitMix64::seedFor(options.seed, static_cast<uint64_t>(r)));
  });
  int bestRun = 0;
  for (int r = 1; r < restarts; ++r)
    if (runs[r].cost < runs[bestRun].cost) bestRun = r;
  return std::move(runs[bestRun]);
}

Eigen::VectorXi clusterSpectralEmbedding(const MatrixXd& eigenvectors, int k, const KMeansOptions& options,
                                         const VectorXd* weights) {
  MatrixXd Y = eigenvectors;
  for (Index i = 0; i < Y.rows(); ++i) {
    double norm = Y.row(i).norm();
    if (norm > 0) Y.row(i) /= norm;
  }
  return kMeans(Y, k, weights, options).label;
}

Eigen::VectorXi normalizedCutClusters(const SparseMatrixD& W, int k, const NormalizedCutOptions& options) {
  SpectralEigenpairs e = normalizedLaplacianEigenpairs(W, k, options.eigen);
  if (options.degreeWeightedKMeans) {
    VectorXd degree = W * VectorXd::Ones(W.rows());
    const double floor = std::max(1e-300, 1e-9 * degree.maxCoeff());
    for (Index i = 0; i < degree.size(); ++i) degree[i] = std::max(degree[i], floor);
    return clusterSpectralEmbedding(e.vectors, k, options.kmeans, &degree);
  }
  return clusterSpectralEmbedding(e.vectors, k, options.kmeans);
}
Eigen::VectorXi normalizedCutClusters(const MatrixXd& W, int k, const NormalizedCutOptions& options) {
  SpectralEigenpairs e = normalizedLaplacianEigenpairs(W, k, options.eigen);
  if (options.degreeWeightedKMeans) {
    VectorXd degree = W.rowwise().sum();
    const double floor = std::max(1e-300, 1e-9 * degree.maxCoeff());
    for (Index i = 0; i < degree.size(); ++i) degree[i] = std::max(degree[i], floor);
    return clusterSpectralEmbedding(e.vectors, k, options.kmeans, &degree);
  }
  return clusterSpectralEmbedding(e.vectors, k, options.kmeans);
}

}  // namespace coseg
