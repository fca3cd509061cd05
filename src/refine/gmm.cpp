// SPDX-License-Identifier: GPL-3.0-or-later
#include "coseg/gmm.hpp"

#include "coseg/spread.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "coseg/errors.hpp"
#include "coseg/random.hpp"

namespace coseg {
namespace {

// Rows are processed in fixed blocks: every per-block partial sum is formed
// by one thread and the blocks are added in index order, so the result does
// not depend on how TBB schedules them (or on the thread count).
constexpr Eigen::Index kBlockRows = 1024;

Eigen::Index blockCount(Eigen::Index rows) { return (rows + kBlockRows - 1) / kBlockRows; }

template <class Body>
void forEachBlock(Eigen::Index rows, const Body& body) {
  const Eigen::Index blocks = blockCount(rows);
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, blocks, 1), [&](const tbb::blocked_range<Eigen::Index>& r) {
    for (Eigen::Index b = r.begin(); b != r.end(); ++b) {
      const Eigen::Index begin = b * kBlockRows;
      body(b, begin, std::min(rows, begin + kBlockRows));
    }
  });
}

constexpr double kLog2Pi = 1.8378770664093453;

/// The parameters EM works on.
struct Parameters {
  Eigen::VectorXd weights;
  Eigen::MatrixXd means;
  std::vector<Eigen::MatrixXd> covariances;
  std::vector<Eigen::MatrixXd> cholesky;
  /// Per component, the log density of the tightness columns at 0:
  /// -m/2 log(2 pi variance), their variance the ridge (GmmOptions::tightnessColumns).
  Eigen::VectorXd tightness;
  Eigen::VectorXd logConstant;
};

/// Lower Cholesky factor of `cov`, adding ridge (more each time) until it
/// succeeds; the ridge actually added is folded into `cov` and, if given,
/// returned in `added`. Returns false if even a large ridge does not help
/// (non-finite entries).
bool choleskyWithRidge(Eigen::MatrixXd& cov, double ridge, bool allowRidge, Eigen::MatrixXd& lower,
                       double* added = nullptr) {
  double extra = 0.0;
  const double step = ridge > 0 ? ridge : 1e-12 * std::max(1.0, cov.diagonal().cwiseAbs().maxCoeff());
  for (int attempt = 0; attempt < (allowRidge ? 12 : 1); ++attempt) {
    Eigen::MatrixXd a = cov;
    a.diagonal().array() += extra;
    Eigen::LLT<Eigen::MatrixXd> llt(a);
    if (llt.info() == Eigen::Success) {
      Eigen::MatrixXd l = llt.matrixL();
      const auto diag = l.diagonal().array();
      if ((diag > 0).all() && diag.isFinite().all() && (diag.minCoeff() > 1e-150)) {
        cov = a;
        lower = std::move(l);
        if (added) *added = extra;
        return true;
      }
    }
    extra = (extra == 0.0) ? step : extra * 10.0;
  }
  return false;
}

void computeConstants(Parameters& p) {
  const Eigen::Index k = p.weights.size();
  const double d = static_cast<double>(p.means.cols());
  p.logConstant.resize(k);
  for (Eigen::Index c = 0; c < k; ++c) {
    p.logConstant[c] = std::log(p.weights[c]) - 0.5 * d * kLog2Pi -
                       p.cholesky[c].diagonal().array().log().sum();
    if (p.tightness.size() == k) p.logConstant[c] += p.tightness[c];
  }
}

/// out (rows end-begin x K) = log(w_k g(x | mu_k, Sigma_k)) for rows [begin, end) of X.
void componentLogDensityBlock(const Eigen::VectorXd& logConstant, const Eigen::MatrixXd& means,
                              const std::vector<Eigen::MatrixXd>& cholesky, const Eigen::MatrixXd& X,
                              Eigen::Index begin, Eigen::Index end, Eigen::Ref<Eigen::MatrixXd> out) {
  const Eigen::Index m = end - begin;
  Eigen::MatrixXd centered(X.cols(), m);
  for (Eigen::Index c = 0; c < logConstant.size(); ++c) {
    // Mahalanobis distance by one triangular solve: |L^-1 (x - mu)|^2.
    centered = (X.middleRows(begin, m).rowwise() - means.row(c)).transpose();
    cholesky[c].triangularView<Eigen::Lower>().solveInPlace(centered);
    out.col(c) = (logConstant[c] - 0.5 * centered.colwise().squaredNorm().array()).transpose();
  }
}

/// Row-wise log-sum-exp of `logp` (m x K) into `lse`, and the normalized
/// responsibilities into `logp` (overwritten) when `toResponsibilities`.
void rowLogSumExp(Eigen::Ref<Eigen::MatrixXd> logp, Eigen::Ref<Eigen::VectorXd> lse, bool toResponsibilities) {
  for (Eigen::Index i = 0; i < logp.rows(); ++i) {
    const double mx = logp.row(i).maxCoeff();
    if (!std::isfinite(mx)) {
      lse[i] = mx;
      if (toResponsibilities) logp.row(i).setConstant(1.0 / static_cast<double>(logp.cols()));
      continue;
    }
    const double s = (logp.row(i).array() - mx).exp().sum();
    lse[i] = mx + std::log(s);
    if (toResponsibilities) logp.row(i) = (logp.row(i).array() - lse[i]).exp();
  }
}

/// Weighted k-means++ seeding (Arthur & Vassilvitskii 2007): each new centre
/// is drawn with probability proportional to weight x squared distance to the
/// nearest centre already chosen. Stops early when every point coincides with
/// a centre (fewer distinct points than components).
std::vector<Eigen::Index> kmeansPlusPlus(const Eigen::MatrixXd& X, const Eigen::VectorXd& w, int components,
                                         random::Random& random) {
  const Eigen::Index n = X.rows();
  std::vector<Eigen::Index> centers;
  auto draw = [&](const Eigen::VectorXd& mass) -> Eigen::Index {
    const double total = mass.sum();
    const double target = random.uniform() * total;
    double acc = 0.0;
    Eigen::Index last = -1;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (mass[i] <= 0) continue;
      acc += mass[i];
      last = i;
      if (acc > target) return i;
    }
    return last;
  };
  centers.push_back(draw(w));
  Eigen::VectorXd dist2 = (X.rowwise() - X.row(centers[0])).rowwise().squaredNorm();
  while (static_cast<int>(centers.size()) < components) {
    const Eigen::VectorXd mass = w.cwiseProduct(dist2);
    if (!(mass.sum() > 0)) break;
    const Eigen::Index next = draw(mass);
    if (next < 0) break;
    centers.push_back(next);
    dist2 = dist2.cwiseMin((X.rowwise() - X.row(next)).rowwise().squaredNorm());
  }
  return centers;
}

struct FitResult {
  Parameters params;
  double logLikelihood = -std::numeric_limits<double>::infinity();
};

class EmFitter {
 public:
  EmFitter(const Eigen::MatrixXd& X, const Eigen::VectorXd& w, double ridge, const GmmOptions& options)
      : X_(X), w_(w), ridge_(ridge), options_(options), totalWeight_(w.sum()) {}

  FitResult run(std::uint64_t seed) const {
    random::Random random(random::mixSeed(seed));
    const std::vector<Eigen::Index> centers = kmeansPlusPlus(X_, w_, options_.components, random);
    const Eigen::Index k = static_cast<Eigen::Index>(centers.size());
    // Hard assignment to the nearest centre starts EM (the first M-step).
    Eigen::MatrixXd resp = Eigen::MatrixXd::Zero(X_.rows(), k);
    forEachBlock(X_.rows(), [&](Eigen::Index, Eigen::Index begin, Eigen::Index end) {
      for (Eigen::Index i = begin; i < end; ++i) {
        Eigen::Index best = 0;
        double bestD = std::numeric_limits<double>::infinity();
        for (Eigen::Index c = 0; c < k; ++c) {
          const double d = (X_.row(i) - X_.row(centers[c])).squaredNorm();
          if (d < bestD) bestD = d, best = c;
        }
        resp(i, best) = 1.0;
      }
    });
    FitResult result;
    Parameters p = mStep(resp);
    double previous = -std::numeric_limits<double>::infinity();
    for (int iteration = 0;; ++iteration) {
      const double ll = eStep(p, resp);
      result.params = p;
      result.logLikelihood = ll;
      if (iteration >= options_.maxIterations) break;
      if (iteration > 0 && ll - previous < options_.tolerance * totalWeight_) break;
      previous = ll;
      p = mStep(resp);
    }
    return result;
  }

 private:
  /// Responsibilities (n x K) -> parameters; components that lost all their
  /// weight are dropped (their columns removed from `resp`).
  Parameters mStep(Eigen::MatrixXd& resp) const {
    const Eigen::Index n = X_.rows(), d = X_.cols();
    Eigen::VectorXd mass = resp.transpose() * w_;
    std::vector<Eigen::Index> keep;
    for (Eigen::Index c = 0; c < resp.cols(); ++c)
      if (mass[c] > 1e-10 * totalWeight_) keep.push_back(c);
    if (static_cast<Eigen::Index>(keep.size()) != resp.cols()) {
      Eigen::MatrixXd kept(n, keep.size());
      for (size_t j = 0; j < keep.size(); ++j) kept.col(j) = resp.col(keep[j]);
      resp = std::move(kept);
      mass = resp.transpose() * w_;
    }
    const Eigen::Index k = resp.cols();
    const Eigen::MatrixXd wr = resp.array().colwise() * w_.array();  // n x K
    Parameters p;
    p.weights = mass / mass.sum();
    // Means and covariances from per-block partial sums in block order.
    const Eigen::Index blocks = blockCount(n);
    std::vector<Eigen::MatrixXd> meanParts(blocks);
    forEachBlock(n, [&](Eigen::Index b, Eigen::Index begin, Eigen::Index end) {
      meanParts[b] = wr.middleRows(begin, end - begin).transpose() * X_.middleRows(begin, end - begin);
    });
    p.means = Eigen::MatrixXd::Zero(k, d);
    for (const auto& part : meanParts) p.means += part;
    p.means.array().colwise() /= mass.array();
    // Two-pass covariance (centered sums), more accurate than E[xx'] - mu mu'.
    std::vector<std::vector<Eigen::MatrixXd>> covParts(blocks);
    forEachBlock(n, [&](Eigen::Index b, Eigen::Index begin, Eigen::Index end) {
      covParts[b].resize(k);
      for (Eigen::Index c = 0; c < k; ++c) {
        const Eigen::MatrixXd centered =
            (X_.middleRows(begin, end - begin).rowwise() - p.means.row(c)).array().colwise() *
            wr.col(c).segment(begin, end - begin).array().sqrt();
        covParts[b][c] = centered.transpose() * centered;
      }
    });
    p.covariances.assign(k, Eigen::MatrixXd::Zero(d, d));
    p.cholesky.resize(k);
    const int m = options_.tightnessColumns;
    if (m > 0) p.tightness.resize(k);
    for (Eigen::Index c = 0; c < k; ++c) {
      for (Eigen::Index b = 0; b < blocks; ++b) p.covariances[c] += covParts[b][c];
      p.covariances[c] /= mass[c];
      p.covariances[c] = 0.5 * (p.covariances[c] + p.covariances[c].transpose());
      p.covariances[c].diagonal().array() += ridge_;
      if (options_.columnFloor.size() == d) p.covariances[c].diagonal() += options_.columnFloor;
      double added = 0;
      if (!choleskyWithRidge(p.covariances[c], ridge_, true, p.cholesky[c], &added))
        throw SolverError("GMM fit: covariance of component " + std::to_string(c) +
                          " is not positive definite even with added ridge (non-finite data?)");
      // A zero column's variance: the ridge, and what Cholesky added to every column.
      if (m > 0) p.tightness[c] = -0.5 * m * (kLog2Pi + std::log(ridge_ + added));
    }
    computeConstants(p);
    return p;
  }

  /// Parameters -> responsibilities; returns the weighted log-likelihood.
  double eStep(const Parameters& p, Eigen::MatrixXd& resp) const {
    const Eigen::Index n = X_.rows();
    resp.resize(n, p.weights.size());
    std::vector<double> parts(blockCount(n));
    forEachBlock(n, [&](Eigen::Index b, Eigen::Index begin, Eigen::Index end) {
      auto block = resp.middleRows(begin, end - begin);
      componentLogDensityBlock(p.logConstant, p.means, p.cholesky, X_, begin, end, block);
      Eigen::VectorXd lse(end - begin);
      rowLogSumExp(block, lse, true);
      parts[b] = w_.segment(begin, end - begin).dot(lse);
    });
    double ll = 0.0;
    for (double part : parts) ll += part;
    return ll;
  }

  const Eigen::MatrixXd& X_;
  const Eigen::VectorXd& w_;
  double ridge_;
  const GmmOptions& options_;
  double totalWeight_;
};

void validateOptions(const GmmOptions& o) {
  if (o.components < 1) throw InvalidInput("GmmOptions.components is " + std::to_string(o.components) + ", must be >= 1");
  if (o.restarts < 1) throw InvalidInput("GmmOptions.restarts is " + std::to_string(o.restarts) + ", must be >= 1");
  if (o.maxIterations < 0)
    throw InvalidInput("GmmOptions.maxIterations is " + std::to_string(o.maxIterations) + ", must be >= 0");
  if (!(o.tolerance >= 0)) throw InvalidInput("GmmOptions.tolerance must be >= 0");
  if (!(o.regularization >= 0) || !std::isfinite(o.regularization))
    throw InvalidInput("GmmOptions.regularization must be finite and >= 0");
  if (o.columnFloor.size() > 0 && (!o.columnFloor.allFinite() || !(o.columnFloor.array() >= 0).all()))
    throw InvalidInput("GmmOptions.columnFloor must be finite and >= 0");
  if (o.maxSamples < 0) throw InvalidInput("GmmOptions.maxSamples is " + std::to_string(o.maxSamples) + ", must be >= 0");
  if (o.tightnessColumns < 0)
    throw InvalidInput("GmmOptions.tightnessColumns is " + std::to_string(o.tightnessColumns) + ", must be >= 0");
  if (o.tightnessColumns > 0 && !(o.regularization > 0))
    throw InvalidInput("GmmOptions.tightnessColumns needs regularization > 0 (their variance is the ridge)");
}

}  // namespace

GaussianMixture::GaussianMixture(const Eigen::VectorXd& weights, const Eigen::MatrixXd& means,
                                 const std::vector<Eigen::MatrixXd>& covariances,
                                 const Eigen::VectorXd& extraLogConstant) {
  const Eigen::Index k = weights.size(), d = means.cols();
  if (k == 0) throw InvalidInput("GaussianMixture: no components");
  if (means.rows() != k || static_cast<Eigen::Index>(covariances.size()) != k)
    throw InvalidInput("GaussianMixture: " + std::to_string(k) + " weights but " + std::to_string(means.rows()) +
                       " means and " + std::to_string(covariances.size()) + " covariances");
  if (!(weights.array() > 0).all() || !weights.allFinite())
    throw InvalidInput("GaussianMixture: mixture weights must be positive and finite");
  if (extraLogConstant.size() != 0 && (extraLogConstant.size() != k || !extraLogConstant.allFinite()))
    throw InvalidInput("GaussianMixture: " + std::to_string(extraLogConstant.size()) + " extra log constants for " +
                       std::to_string(k) + " components, or one not finite");
  if (!means.allFinite()) throw InvalidInput("GaussianMixture: the means must be finite");
  Parameters p;
  p.weights = weights / weights.sum();
  p.means = means;
  p.covariances = covariances;
  p.cholesky.resize(k);
  p.tightness = extraLogConstant.size() == k ? extraLogConstant : Eigen::VectorXd::Zero(k);
  for (Eigen::Index c = 0; c < k; ++c) {
    if (covariances[c].rows() != d || covariances[c].cols() != d)
      throw InvalidInput("GaussianMixture: covariance " + std::to_string(c) + " is not " + std::to_string(d) + " x " +
                         std::to_string(d));
    if (!choleskyWithRidge(p.covariances[c], 0.0, false, p.cholesky[c]))
      throw InvalidInput("GaussianMixture: covariance " + std::to_string(c) + " is not positive definite");
  }
  computeConstants(p);
  weights_ = std::move(p.weights);
  means_ = std::move(p.means);
  covariances_ = std::move(p.covariances);
  cholesky_ = std::move(p.cholesky);
  logConstant_ = std::move(p.logConstant);
  extra_ = std::move(p.tightness);
}

GaussianMixture GaussianMixture::fit(const Eigen::MatrixXd& X, const Eigen::VectorXd& w, const GmmOptions& options) {
  validateOptions(options);
  if (X.rows() != w.size())
    throw InvalidInput("GMM fit: " + std::to_string(X.rows()) + " samples but " + std::to_string(w.size()) + " weights");
  if (X.cols() < 1) throw InvalidInput("GMM fit: samples have no columns");
  if (options.columnFloor.size() > 0 && options.columnFloor.size() != X.cols())
    throw InvalidInput("GMM fit: " + std::to_string(options.columnFloor.size()) + " column floors for " +
                       std::to_string(X.cols()) + " columns");
  if (!X.allFinite()) throw InvalidInput("GMM fit: a sample has a non-finite coordinate");
  if (!w.allFinite() || (w.array() < 0).any()) throw InvalidInput("GMM fit: a sample weight is negative or non-finite");

  const Samples chosen = chooseSamples(w, options);
  Eigen::MatrixXd samples(static_cast<Eigen::Index>(chosen.rows.size()), X.cols());
  for (size_t j = 0; j < chosen.rows.size(); ++j) samples.row(static_cast<Eigen::Index>(j)) = X.row(chosen.rows[j]);
  return fitSamples(samples, chosen.weights, options);
}

GaussianMixture::Samples GaussianMixture::chooseSamples(const Eigen::VectorXd& w, const GmmOptions& options) {
  // The samples EM works on: every positive-weight point, or a systematic
  // probability-proportional-to-weight subsample of them (one uniform offset,
  // equal steps through the cumulative weight in row order, so it is spread
  // over the whole input and each point is taken about w_i / step times).
  const Eigen::Index positive = (w.array() > 0).count();
  if (positive == 0) throw SolverError("GMM fit: no samples with positive weight (an empty cluster?)");
  std::vector<double> sampleWeight;
  std::vector<Eigen::Index> sampleRow;
  const double total = w.sum();
  if (options.maxSamples > 0 && positive > options.maxSamples) {
    random::Random random(random::mixSeed(random::deriveSeed(options.seed, random::salt::kGmmSubsample)));
    const double step = total / options.maxSamples;
    double next = random.uniform() * step;
    double acc = 0.0;
    int draws = 0;
    for (Eigen::Index i = 0; i < w.size(); ++i) {
      if (!(w[i] > 0)) continue;
      acc += w[i];
      int taken = 0;
      while (next < acc && draws < options.maxSamples) {
        ++taken;
        ++draws;
        next += step;
      }
      if (taken > 0) {
        sampleRow.push_back(i);
        sampleWeight.push_back(taken * step);
      }
    }
  } else {
    sampleRow.reserve(static_cast<size_t>(positive)), sampleWeight.reserve(static_cast<size_t>(positive));
    for (Eigen::Index i = 0; i < w.size(); ++i)
      if (w[i] > 0) sampleRow.push_back(i), sampleWeight.push_back(w[i]);
  }
  Samples out;
  out.rows = std::move(sampleRow);
  out.weights = Eigen::Map<const Eigen::VectorXd>(sampleWeight.data(), static_cast<Eigen::Index>(sampleWeight.size()));
  return out;
}

GaussianMixture GaussianMixture::fitSamples(const Eigen::MatrixXd& samples, const Eigen::VectorXd& weights,
                                            const GmmOptions& options) {
  validateOptions(options);
  if (samples.rows() != weights.size() || samples.rows() < 1)
    throw InvalidInput("GMM fit: " + std::to_string(samples.rows()) + " samples, " + std::to_string(weights.size()) +
                       " weights");
  const Eigen::Index n = samples.rows();
  const Eigen::MatrixXd& X = samples;

  // Ridge relative to the data's spread; absolute where the data has none
  // (all points identical up to rounding). The tightness columns count in
  // the per-dimension mean, as columns of zeros would.
  const double wsum = weights.sum();
  const Eigen::RowVectorXd mean = (weights.transpose() * samples) / wsum;
  const double dimensions = static_cast<double>(X.cols() + options.tightnessColumns);
  const double meanVariance = weights.dot((samples.rowwise() - mean).rowwise().squaredNorm()) / wsum / dimensions;
  const double magnitude = mean.squaredNorm() / dimensions;
  const double scale = (meanVariance > 1e-20 * std::max(magnitude, 1e-280)) ? meanVariance : 1.0;
  const double ridge = options.regularization * scale;

  GmmOptions local = options;
  local.components = static_cast<int>(std::min<Eigen::Index>(options.components, n));
  EmFitter fitter(samples, weights, ridge, local);
  std::vector<FitResult> results(options.restarts);
  tbb::parallel_for(0, options.restarts,
                    [&](int r) { results[r] = fitter.run(random::deriveSeed(options.seed, random::salt::kGmmRestart + r)); });
  int best = 0;
  for (int r = 1; r < options.restarts; ++r)
    if (results[r].logLikelihood > results[best].logLikelihood) best = r;

  GaussianMixture gmm;
  Parameters& p = results[best].params;
  gmm.weights_ = std::move(p.weights);
  gmm.means_ = std::move(p.means);
  gmm.covariances_ = std::move(p.covariances);
  gmm.cholesky_ = std::move(p.cholesky);
  gmm.logConstant_ = std::move(p.logConstant);
  gmm.extra_ = p.tightness.size() == gmm.weights_.size() ? std::move(p.tightness)
                                                          : Eigen::VectorXd::Zero(gmm.weights_.size());
  gmm.logLikelihood_ = results[best].logLikelihood;
  return gmm;
}

Eigen::MatrixXd GaussianMixture::componentLogDensity(const Eigen::MatrixXd& X) const {
  if (weights_.size() == 0) throw InvalidInput("GaussianMixture: evaluated before being fitted");
  if (X.cols() != dimension())
    throw InvalidInput("GaussianMixture: points have " + std::to_string(X.cols()) + " columns, the mixture has " +
                       std::to_string(dimension()) + " dimensions");
  Eigen::MatrixXd out(X.rows(), components());
  forEachBlock(X.rows(), [&](Eigen::Index, Eigen::Index begin, Eigen::Index end) {
    componentLogDensityBlock(logConstant_, means_, cholesky_, X, begin, end, out.middleRows(begin, end - begin));
  });
  return out;
}

Eigen::VectorXd GaussianMixture::logDensity(const Eigen::MatrixXd& X) const {
  Eigen::MatrixXd logp = componentLogDensity(X);
  Eigen::VectorXd lse(X.rows());
  forEachBlock(X.rows(), [&](Eigen::Index, Eigen::Index begin, Eigen::Index end) {
    rowLogSumExp(logp.middleRows(begin, end - begin), lse.segment(begin, end - begin), false);
  });
  return lse;
}

void GaussianMixture::appendBytes(std::string& out) const {
  bytes::putMatrix(out, weights_);
  bytes::putMatrix(out, means_);
  bytes::put<std::int64_t>(out, static_cast<std::int64_t>(covariances_.size()));
  for (const Eigen::MatrixXd& c : covariances_) bytes::putMatrix(out, c);
  bytes::put<std::int64_t>(out, static_cast<std::int64_t>(cholesky_.size()));
  for (const Eigen::MatrixXd& c : cholesky_) bytes::putMatrix(out, c);
  bytes::putMatrix(out, logConstant_);
  bytes::putMatrix(out, extra_);
  bytes::put<double>(out, logLikelihood_);
}

GaussianMixture GaussianMixture::readBytes(bytes::Reader& in) {
  GaussianMixture g;
  g.weights_ = in.getMatrix<Eigen::VectorXd>();
  g.means_ = in.getMatrix<Eigen::MatrixXd>();
  g.covariances_.resize(static_cast<size_t>(in.get<std::int64_t>()));
  for (Eigen::MatrixXd& c : g.covariances_) c = in.getMatrix<Eigen::MatrixXd>();
  g.cholesky_.resize(static_cast<size_t>(in.get<std::int64_t>()));
  for (Eigen::MatrixXd& c : g.cholesky_) c = in.getMatrix<Eigen::MatrixXd>();
  g.logConstant_ = in.getMatrix<Eigen::VectorXd>();
  g.extra_ = in.getMatrix<Eigen::VectorXd>();
  g.logLikelihood_ = in.get<double>();
  return g;
}

}  // namespace coseg
