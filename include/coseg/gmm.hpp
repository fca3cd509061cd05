// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file gmm.hpp
/// Full-covariance Gaussian mixture models fitted by EM on weighted samples:
/// the statistical model of one cluster of parts (paper, section 5, Eq. 4),
///
///     p(f | c) = sum_k w_k g(f | mu_k, Sigma_k),   sum_k w_k = 1.
///
/// Samples carry weights (face areas in the refinement), so that a finely
/// tessellated region does not outweigh a coarse one of the same area.
#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace coseg {
namespace bytes {
class Reader;
}

/// Options of `GaussianMixture::fit`.
struct GmmOptions {
  /// K, the number of components (paper: "typically K = 3"). Reduced
  /// automatically when the data has fewer distinct points.
  int components = 3;
  /// EM runs from different k-means++ seedings; the one with the highest
  /// weighted log-likelihood is kept.
  int restarts = 3;
  /// EM iterations (M-steps) per restart at most.
  int maxIterations = 100;
  /// EM stops when the weighted mean log-likelihood (per unit of sample
  /// weight, in nats) rises by less than this between two iterations.
  double tolerance = 1e-4;
  /// Ridge added to every covariance diagonal, relative to the data's mean
  /// per-dimension variance (trace of its covariance / (D +
  /// tightnessColumns)); where the data has no variance at all it is taken
  /// as an absolute value. Keeps small and flat clusters (all points
  /// identical, a descriptor constant on a part) from giving singular
  /// covariances.
  double regularization = 1e-3;
  /// m: the fit behaves as if X had m more columns of zeros. Such a column's
  /// variance is the ridge alone, so each adds -ln(2 pi ridge) / 2 to every
  /// log density (and to the log-likelihood): a prior for tight data, since
  /// the ridge is relative to the data's spread. The covariance stays D x D
  /// (the zero columns would be independent of the others); the ridge's
  /// denominator counts them. >= 0; > 0 needs regularization > 0.
  int tightnessColumns = 0;
  /// Empty, or one absolute variance per column added to that column's
  /// covariance diagonal on top of `regularization`: a floor for columns
  /// whose spread within a cluster can vanish (the refinement's label
  /// context, RefineOptions::contextWeight).
  Eigen::VectorXd columnFloor;
  /// Fit on a deterministic weighted subsample of at most this many points
  /// (systematic sampling with probability proportional to weight, every
  /// sample carrying an equal share of the total weight); 0 = use every point.
  int maxSamples = 20000;
  /// Seed of the subsample and of the k-means++ seedings.
  std::uint64_t seed = 1;
};

/// A Gaussian mixture in D dimensions with K full-covariance components.
class GaussianMixture {
 public:
  GaussianMixture() = default;

  /// A mixture with given parameters: `weights` (K, positive, normalized here
  /// to sum 1), `means` (K x D), `covariances` (K matrices D x D, symmetric
  /// positive definite), and optionally `extraLogConstant` (K, finite, or
  /// empty for zeros): what each component's log density has beyond its
  /// Gaussian (extraLogConstant(); a fitted mixture's tightness columns).
  /// \throw InvalidInput on mismatched sizes, non-positive weights, a
  /// covariance that is not positive definite or a non-finite value.
  GaussianMixture(const Eigen::VectorXd& weights, const Eigen::MatrixXd& means,
                  const std::vector<Eigen::MatrixXd>& covariances, const Eigen::VectorXd& extraLogConstant = {});

  /// Fits a mixture to the rows of `X` (n x D) with sample weights `w` (n,
  /// finite, >= 0, e.g. face areas) by EM (weighted responsibilities),
  /// initialized by weighted k-means++ and restarted `options.restarts` times.
  /// Deterministic for a given seed at any thread count.
  /// \throw SolverError if there are no samples (or all weights are zero), or
  ///        a covariance stays singular after adding ridge.
  /// \throw InvalidInput on mismatched sizes, non-finite values, negative
  ///        weights or invalid options.
  static GaussianMixture fit(const Eigen::MatrixXd& X, const Eigen::VectorXd& w, const GmmOptions& options = {});

  /// The samples `fit` works on, chosen from the weights alone: every row
  /// of positive weight, or when there are more than options.maxSamples a
  /// systematic subsample of them (probability proportional to weight, one
  /// offset from options.seed), each with its sample weight. So a caller
  /// whose rows are spread over processes (spread.hpp) fetches the chosen
  /// rows only. 	hrow SolverError if no weight is positive.
  struct Samples {
    std::vector<Eigen::Index> rows;
    Eigen::VectorXd weights;
  };
  static Samples chooseSamples(const Eigen::VectorXd& w, const GmmOptions& options = {});
  /// `fit` on the chosen samples: row j of `samples` is row rows[j] of X,
  /// `weights` its sample weight (Samples::weights); the same mixture as
  /// fit(X, w, options) to the last bit.
  static GaussianMixture fitSamples(const Eigen::MatrixXd& samples, const Eigen::VectorXd& weights,
                                    const GmmOptions& options = {});

  /// log p(x) for every row of `X` (n x D), by a stable log-sum-exp over the
  /// components. \throw InvalidInput if X has not D columns.
  Eigen::VectorXd logDensity(const Eigen::MatrixXd& X) const;

  /// n x K: log(w_k g(x | mu_k, Sigma_k)) for every row of X and component k
  /// (the unnormalized log-responsibilities). \throw InvalidInput as logDensity.
  Eigen::MatrixXd componentLogDensity(const Eigen::MatrixXd& X) const;

  int components() const { return static_cast<int>(weights_.size()); }
  int dimension() const { return static_cast<int>(means_.cols()); }
  /// K mixture weights, summing to 1.
  const Eigen::VectorXd& weights() const { return weights_; }
  /// K x D component means.
  const Eigen::MatrixXd& means() const { return means_; }
  /// K covariance matrices (D x D), ridge included.
  const std::vector<Eigen::MatrixXd>& covariances() const { return covariances_; }
  /// K: the constant each component's log density has beyond log(w_k g):
  /// -m/2 ln(2 pi ridge_k) for m tightness columns (GmmOptions), else 0.
  /// With weights, means and covariances it rebuilds the mixture exactly.
  const Eigen::VectorXd& extraLogConstant() const { return extra_; }
  /// Weighted log-likelihood sum_i w_i log p(x_i) of the samples the fit used
  /// (the subsample, with its weights); NaN for a mixture built from parameters.
  double logLikelihood() const { return logLikelihood_; }

  /// Every parameter as raw bytes (spread.hpp), and back: the same
  /// mixture to the last bit, as coseg-mpi shares fitted models.
  void appendBytes(std::string& out) const;
  static GaussianMixture readBytes(bytes::Reader& in);

 private:
  Eigen::VectorXd weights_;
  Eigen::MatrixXd means_;
  std::vector<Eigen::MatrixXd> covariances_;
  /// Lower Cholesky factors of the covariances.
  std::vector<Eigen::MatrixXd> cholesky_;
  /// log w_k - D/2 log(2 pi) - log det(L_k), plus the tightness columns'
  /// -m/2 log(2 pi ridge_k): the constant of each component.
  Eigen::VectorXd logConstant_;
  Eigen::VectorXd extra_;
  double logLikelihood_ = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace coseg
