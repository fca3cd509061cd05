// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file spectral.hpp
/// Normalized-cut spectral clustering (Shi & Malik 2000, in the k-way form of
/// Ng, Jordan & Weiss 2002), shared by the over-segmentation of one mesh
/// (patches.hpp) and the clustering of all patches of a set (initial.hpp).
///
/// For a symmetric non-negative affinity W (n x n) with degrees D = diag(W 1),
/// the relaxed normalized cut is the generalized eigenproblem
///     (D - W) v = lambda D v,
/// solved as the ordinary symmetric one for M = D^{-1/2} W D^{-1/2}
/// (eigenvalue mu = 1 - lambda, eigenvector u = D^{1/2} v). A diagonal of W
/// is allowed (self-loops): it adds to the degree and cancels in D - W, which
/// is how a coarsened graph keeps the volume of the faces it merged.
/// Nodes of zero degree are decoupled (u = 0 on them).
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

namespace coseg {

class ShapeSpread;

/// Options of `normalizedLaplacianEigenpairs`.
struct SpectralEigenOptions {
  /// Graphs with at most this many nodes are solved densely (Eigen's
  /// SelfAdjointEigenSolver, exact for repeated eigenvalues); larger ones by
  /// Lanczos (Spectra) with the guard below.
  int denseSolveLimit = 500;
  /// Lanczos asks for this many eigenpairs beyond the k needed, so that a
  /// cluster of (near-)repeated eigenvalues at the k-th place is seen whole.
  int extraEigenpairs = 6;
  /// Rounds of the deflation check: a Krylov space of M projected off the
  /// pairs found so far must show no eigenvalue above the k-th found one; any
  /// it shows is a missed (repeated) eigenvalue and is added. 0 turns it off.
  int guardRounds = 6;
  /// Graphs with at most this many nodes fall back to the dense solver when
  /// Lanczos does not converge; larger ones throw SolverError.
  int denseFallbackLimit = 4000;
  /// Sparse input: run Lanczos on (L + 1e-3 I)^{-1} (one sparse Cholesky
  /// factorization) instead of on D^{-1/2} W D^{-1/2}. Far fewer iterations on
  /// mesh-like graphs, whose small eigenvalues crowd together; turn off for
  /// graphs whose factorization fills in badly (k-nearest-neighbour graphs).
  bool shiftInvert = true;
};

/// The k smallest eigenpairs of the normalized Laplacian I - M.
struct SpectralEigenpairs {
  /// k eigenvalues lambda of (D - W) v = lambda D v, ascending, in [0, 2].
  Eigen::VectorXd values;
  /// n x k orthonormal eigenvectors u = D^{1/2} v of I - M (column i goes
  /// with values[i]).
  Eigen::MatrixXd vectors;
  /// True when the dense solver was used.
  bool dense = false;
  /// Eigenpairs that the deflation check added (missed by the first Lanczos run).
  int recoveredByGuard = 0;
};

/// \pre W symmetric, non-negative, 1 <= k <= n. \throw InvalidInput on bad
/// sizes, SolverError if the eigensolver fails on a graph too large for the
/// dense fallback.
SpectralEigenpairs normalizedLaplacianEigenpairs(const Eigen::SparseMatrix<double>& W, int k,
                                                 const SpectralEigenOptions& options = {});
/// Same, for a dense affinity matrix.
SpectralEigenpairs normalizedLaplacianEigenpairs(const Eigen::MatrixXd& W, int k,
                                                 const SpectralEigenOptions& options = {});

/// Options of `kMeans`.
struct KMeansOptions {
  /// Independent k-means++ starts; the one of lowest cost is kept.
  int restarts = 8;
  /// Lloyd iterations per start (it stops earlier when labels stop changing).
  int maxIterations = 100;
  uint64_t seed = 1;
};

struct KMeansResult {
  /// n labels in [0, k).
  Eigen::VectorXi label;
  /// k x dim cluster centres.
  Eigen::MatrixXd centers;
  /// Sum over points of weight * squared distance to its centre.
  double cost = 0;
};

/// Weighted k-means (Lloyd) on the rows of `points` (n x dim) with k-means++
/// seeding and restarts. An emptied cluster is re-seeded at the point farthest
/// from its centre, so every cluster is non-empty whenever the points have at
/// least k distinct rows. Restarts run in parallel, each with its own seed, and
/// the lowest cost wins (ties by restart index): the result does not depend on
/// the thread count. `weights` (n, positive) may be null (all 1).
/// \throw InvalidInput if k < 1, k > n or weights has the wrong size.
KMeansResult kMeans(const Eigen::MatrixXd& points, int k, const Eigen::VectorXd* weights,
                    const KMeansOptions& options = {});

/// Options of `normalizedCutClusters`.
struct NormalizedCutOptions {
  SpectralEigenOptions eigen;
  KMeansOptions kmeans;
  /// Weight each node by its degree in the k-means, so that weakly connected
  /// nodes (whose embedding rows are noisy) cannot claim clusters of their own.
  bool degreeWeightedKMeans = false;
};

/// k-way normalized cut: the k smallest eigenvectors of the normalized
/// Laplacian, rows normalized to unit length (Ng-Jordan-Weiss), clustered by
/// k-means. Returns n labels in [0, k).
Eigen::VectorXi normalizedCutClusters(const Eigen::SparseMatrix<double>& W, int k,
                                      const NormalizedCutOptions& options = {});
Eigen::VectorXi normalizedCutClusters(const Eigen::MatrixXd& W, int k,
                                      const NormalizedCutOptions& options = {});
/// The clustering step alone, from eigenvectors already computed (n x k).
/// `weights` (n, positive) may be null.
Eigen::VectorXi clusterSpectralEmbedding(const Eigen::MatrixXd& eigenvectors, int k,
                                         const KMeansOptions& options = {},
                                         const Eigen::VectorXd* weights = nullptr);

/// The `m` nearest other points of each of `n` points, each list sorted by
/// (distance, index): exactly the first m of every row sorted that way, the
/// same as sorting all n - 1 (ties go to the lower index). `squared(i, j)`
/// must be the square of a metric (symmetric, zero on the diagonal, its
/// root obeying the triangle inequality): the search measures every point
/// against `pivots` farthest-point pivots once, then scans each point's
/// neighbourhood in the order of the first pivot's distance and skips the
/// candidates that the pivots' triangle inequalities rule out, so far fewer
/// than n^2 distances are taken where the points cluster. Deterministic.
/// With `spread` (spread.hpp; every process calling with the same points),
/// each process searches the rows i with i mod ranks its rank, and every
/// process gets every row: the same lists as one process finds.
/// \throw InvalidInput if m < 1, m >= n or pivots < 1.
std::vector<std::vector<std::pair<double, int>>> nearestNeighbors(int n, int m,
                                                                  const std::function<double(int, int)>& squared,
                                                                  int pivots = 16, const ShapeSpread* spread = nullptr);

}  // namespace coseg
