// SPDX-License-Identifier: GPL-3.0-or-later
// GaussianMixture: analytic densities, recovery of planted mixtures, weighted
// samples equal duplicated samples, degenerate data, determinism, and the
// tightness columns against real columns of zeros.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include <tbb/global_control.h>

#include "coseg/errors.hpp"
#include "coseg/gmm.hpp"

namespace {

using coseg::GaussianMixture;
using coseg::GmmOptions;

struct Planted {
  Eigen::MatrixXd X;
  Eigen::VectorXi component;
};

/// n samples of the mixture (weights, means K x D, covariances).
Planted sample(const GaussianMixture& truth, int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  std::discrete_distribution<int> pick(truth.weights().data(), truth.weights().data() + truth.components());
  Planted p;
  p.X.resize(n, truth.dimension());
  p.component.resize(n);
  for (int i = 0; i < n; ++i) {
    const int k = pick(rng);
    Eigen::VectorXd z(truth.dimension());
    for (int j = 0; j < z.size(); ++j) z[j] = normal(rng);
    const Eigen::MatrixXd L = Eigen::LLT<Eigen::MatrixXd>(truth.covariances()[k]).matrixL();
    p.X.row(i) = (truth.means().row(k).transpose() + L * z).transpose();
    p.component[i] = k;
  }
  return p;
}

Eigen::VectorXi mostLikely(const GaussianMixture& gmm, const Eigen::MatrixXd& X) {
  const Eigen::MatrixXd logp = gmm.componentLogDensity(X);
  Eigen::VectorXi out(X.rows());
  for (Eigen::Index i = 0; i < X.rows(); ++i) logp.row(i).maxCoeff(&out[i]);
  return out;
}

/// Best agreement over all matchings of fitted to planted components.
double matchedAgreement(const Eigen::VectorXi& fitted, const Eigen::VectorXi& truth, int k) {
  std::vector<int> perm(k);
  std::iota(perm.begin(), perm.end(), 0);
  double best = 0;
  do {
    int agree = 0;
    for (Eigen::Index i = 0; i < truth.size(); ++i) agree += (perm[fitted[i]] == truth[i]);
    best = std::max(best, static_cast<double>(agree) / truth.size());
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

GaussianMixture planted2d() {
  Eigen::VectorXd w(3);
  w << 0.5, 0.3, 0.2;
  Eigen::MatrixXd mu(3, 2);
  mu << 0, 0, 6, 0, 0, 6;
  std::vector<Eigen::MatrixXd> cov(3, Eigen::MatrixXd(2, 2));
  cov[0] << 1.0, 0.6, 0.6, 1.0;
  cov[1] << 0.5, 0.0, 0.0, 2.0;
  cov[2] << 1.5, -0.4, -0.4, 0.4;
  return GaussianMixture(w, mu, cov);
}

GaussianMixture planted3d() {
  Eigen::VectorXd w(3);
  w << 0.2, 0.4, 0.4;
  Eigen::MatrixXd mu(3, 3);
  mu << 0, 0, 0, 5, 1, 0, 1, 5, 4;
  std::vector<Eigen::MatrixXd> cov(3, Eigen::MatrixXd(3, 3));
  cov[0] << 1, 0.3, 0, 0.3, 1, 0.2, 0, 0.2, 0.5;
  cov[1] = Eigen::Matrix3d::Identity() * 0.8;
  cov[2] << 2, 0, 0.5, 0, 0.3, 0, 0.5, 0, 1;
  return GaussianMixture(w, mu, cov);
}

TEST(Gmm, LogDensityOfAKnownMixtureMatchesTheFormula) {
  // One standard normal in 1-D: log p(0) = -log(2 pi) / 2.
  GaussianMixture unit(Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Zero(1, 1), {Eigen::MatrixXd::Identity(1, 1)});
  Eigen::MatrixXd x(2, 1);
  x << 0.0, 2.0;
  const Eigen::VectorXd lp = unit.logDensity(x);
  EXPECT_NEAR(lp[0], -0.5 * std::log(2 * M_PI), 1e-14);
  EXPECT_NEAR(lp[1], -0.5 * std::log(2 * M_PI) - 2.0, 1e-14);

  // The 2-D planted mixture against a direct evaluation of Eq. 4.
  const GaussianMixture gmm = planted2d();
  Eigen::MatrixXd pts(3, 2);
  pts << 0.3, -0.2, 5.0, 1.0, -1.0, 7.0;
  const Eigen::VectorXd got = gmm.logDensity(pts);
  for (int i = 0; i < 3; ++i) {
    double p = 0;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Matrix2d S = gmm.covariances()[k];
      const Eigen::Vector2d d = pts.row(i).transpose() - gmm.means().row(k).transpose();
      p += gmm.weights()[k] * std::exp(-0.5 * d.dot(S.inverse() * d)) / (2 * M_PI * std::sqrt(S.determinant()));
    }
    EXPECT_NEAR(got[i], std::log(p), 1e-12);
  }
}

TEST(Gmm, LogDensityFarFromEveryComponentStaysFinite) {
  const GaussianMixture gmm = planted2d();
  Eigen::MatrixXd far(1, 2);
  far << 1e4, -1e4;  // exp() of every component underflows; log-sum-exp must not
  const double lp = gmm.logDensity(far)[0];
  EXPECT_TRUE(std::isfinite(lp));
  EXPECT_LT(lp, -1e7);
}

TEST(Gmm, RecoversAPlanted2dMixture) {
  const GaussianMixture truth = planted2d();
  const Planted data = sample(truth, 3000, 7);
  const GaussianMixture fit = GaussianMixture::fit(data.X, Eigen::VectorXd::Ones(data.X.rows()), {});
  ASSERT_EQ(fit.components(), 3);
  EXPECT_GE(matchedAgreement(mostLikely(fit, data.X), data.component, 3), 0.95);
  // Every planted mean has a fitted mean close to it.
  for (int k = 0; k < 3; ++k) {
    double nearest = 1e300;
    for (int j = 0; j < 3; ++j) nearest = std::min(nearest, (fit.means().row(j) - truth.means().row(k)).norm());
    EXPECT_LT(nearest, 0.2) << "planted component " << k;
  }
  EXPECT_NEAR(fit.weights().sum(), 1.0, 1e-12);
}

TEST(Gmm, RecoversAPlanted3dMixture) {
  const GaussianMixture truth = planted3d();
  const Planted data = sample(truth, 4000, 11);
  const GaussianMixture fit = GaussianMixture::fit(data.X, Eigen::VectorXd::Ones(data.X.rows()), {});
  ASSERT_EQ(fit.components(), 3);
  EXPECT_GE(matchedAgreement(mostLikely(fit, data.X), data.component, 3), 0.95);
  // The fitted model explains the data about as well as the truth does.
  const double perPointFit = fit.logDensity(data.X).mean();
  const double perPointTruth = truth.logDensity(data.X).mean();
  EXPECT_GE(perPointFit, perPointTruth - 0.01);
}

TEST(Gmm, WeightedFitEqualsFitOnDuplicatedPoints) {
  const Planted data = sample(planted2d(), 600, 3);
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> count(1, 3);
  Eigen::VectorXd w(data.X.rows());
  for (Eigen::Index i = 0; i < w.size(); ++i) w[i] = count(rng);
  Eigen::MatrixXd dup(static_cast<Eigen::Index>(w.sum()), 2);
  Eigen::Index r = 0;
  for (Eigen::Index i = 0; i < w.size(); ++i)
    for (int c = 0; c < static_cast<int>(w[i]); ++c) dup.row(r++) = data.X.row(i);
  GmmOptions options;
  options.maxSamples = 0;  // no subsampling: the two fits must see the same data
  const GaussianMixture a = GaussianMixture::fit(data.X, w, options);
  const GaussianMixture b = GaussianMixture::fit(dup, Eigen::VectorXd::Ones(dup.rows()), options);
  ASSERT_EQ(a.components(), b.components());
  EXPECT_NEAR(a.logLikelihood(), b.logLikelihood(), 1e-8 * std::abs(b.logLikelihood()));
  for (int k = 0; k < a.components(); ++k) {
    EXPECT_NEAR(a.weights()[k], b.weights()[k], 1e-9);
    EXPECT_LT((a.means().row(k) - b.means().row(k)).norm(), 1e-9);
    EXPECT_LT((a.covariances()[k] - b.covariances()[k]).norm(), 1e-9);
  }
}

TEST(Gmm, FlatClusterOfIdenticalPointsDoesNotThrow) {
  Eigen::MatrixXd X = Eigen::RowVector3d(1.0, 2.0, 3.0).replicate(50, 1);
  GaussianMixture gmm;
  ASSERT_NO_THROW(gmm = GaussianMixture::fit(X, Eigen::VectorXd::Ones(50), {}));
  EXPECT_EQ(gmm.components(), 1);  // one distinct point: one component
  EXPECT_LT((gmm.means().row(0) - X.row(0)).norm(), 1e-12);
  Eigen::MatrixXd probe(2, 3);
  probe << 1.0, 2.0, 3.0, 1.5, 2.0, 3.0;
  const Eigen::VectorXd lp = gmm.logDensity(probe);
  EXPECT_TRUE(lp.allFinite());
  EXPECT_GT(lp[0], lp[1]);
}

TEST(Gmm, ConstantColumnAndFewPointsAreHandled) {
  // A column constant over the cluster (a descriptor flat on a part).
  const Planted data = sample(planted2d(), 300, 9);
  Eigen::MatrixXd X(300, 3);
  X << data.X, Eigen::VectorXd::Constant(300, 4.0);
  GaussianMixture gmm;
  ASSERT_NO_THROW(gmm = GaussianMixture::fit(X, Eigen::VectorXd::Ones(300), {}));
  EXPECT_TRUE(gmm.logDensity(X).allFinite());
  // Two samples, three components asked: reduced to two.
  Eigen::MatrixXd two(2, 2);
  two << 0, 0, 1, 1;
  const GaussianMixture small = GaussianMixture::fit(two, Eigen::Vector2d(1, 2), {});
  EXPECT_LE(small.components(), 2);
  EXPECT_TRUE(small.logDensity(two).allFinite());
}

TEST(Gmm, ColumnFloorIsAddedToThatColumnsVariance) {
  // A column constant over the samples: without a floor its variance is the
  // relative ridge alone; with one it is at least the floor.
  const Planted data = sample(planted2d(), 300, 9);
  Eigen::MatrixXd X(300, 3);
  X << data.X, Eigen::VectorXd::Constant(300, 4.0);
  GmmOptions o;
  o.components = 1;
  const GaussianMixture plain = GaussianMixture::fit(X, Eigen::VectorXd::Ones(300), o);
  o.columnFloor = Eigen::Vector3d(0, 0, 0.25);
  const GaussianMixture floored = GaussianMixture::fit(X, Eigen::VectorXd::Ones(300), o);
  EXPECT_LT(plain.covariances()[0](2, 2), 0.01);
  EXPECT_NEAR(floored.covariances()[0](2, 2), 0.25 + plain.covariances()[0](2, 2), 1e-9);
  // The other columns are untouched.
  EXPECT_NEAR(floored.covariances()[0](0, 0), plain.covariances()[0](0, 0), 1e-9);
  // A sample off the constant by 0.5 is far less unlikely with the floor.
  Eigen::MatrixXd probe = X.topRows(1);
  probe(0, 2) += 0.5;
  EXPECT_GT(floored.logDensity(probe)[0], plain.logDensity(probe)[0] + 10);
  o.columnFloor = Eigen::Vector2d(0, 0.25);
  EXPECT_THROW(GaussianMixture::fit(X, Eigen::VectorXd::Ones(300), o), coseg::InvalidInput);
  o.columnFloor = Eigen::Vector3d(0, -1, 0);
  EXPECT_THROW(GaussianMixture::fit(X, Eigen::VectorXd::Ones(300), o), coseg::InvalidInput);
  o.columnFloor = Eigen::Vector3d(0, std::numeric_limits<double>::infinity(), 0);
  EXPECT_THROW(GaussianMixture::fit(X, Eigen::VectorXd::Ones(300), o), coseg::InvalidInput);
}

TEST(Gmm, NoSamplesIsASolverError) {
  EXPECT_THROW(GaussianMixture::fit(Eigen::MatrixXd(0, 2), Eigen::VectorXd(0), {}), coseg::SolverError);
  EXPECT_THROW(GaussianMixture::fit(Eigen::MatrixXd::Ones(4, 2), Eigen::VectorXd::Zero(4), {}), coseg::SolverError);
}

TEST(Gmm, BadInputIsRejected) {
  EXPECT_THROW(GaussianMixture::fit(Eigen::MatrixXd::Ones(4, 2), Eigen::VectorXd::Ones(3), {}), coseg::InvalidInput);
  Eigen::MatrixXd nan = Eigen::MatrixXd::Ones(4, 2);
  nan(2, 1) = std::nan("");
  EXPECT_THROW(GaussianMixture::fit(nan, Eigen::VectorXd::Ones(4), {}), coseg::InvalidInput);
  EXPECT_THROW(GaussianMixture::fit(Eigen::MatrixXd::Ones(4, 2), -Eigen::VectorXd::Ones(4), {}), coseg::InvalidInput);
  GmmOptions bad;
  bad.components = 0;
  EXPECT_THROW(GaussianMixture::fit(Eigen::MatrixXd::Ones(4, 2), Eigen::VectorXd::Ones(4), bad), coseg::InvalidInput);
  const GaussianMixture gmm = planted2d();
  EXPECT_THROW(gmm.logDensity(Eigen::MatrixXd::Ones(3, 3)), coseg::InvalidInput);
  std::vector<Eigen::MatrixXd> notPd(1, Eigen::MatrixXd::Zero(2, 2));
  EXPECT_THROW(GaussianMixture(Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Zero(1, 2), notPd), coseg::InvalidInput);
}

TEST(Gmm, SubsampledFitIsCloseToTheFullFit) {
  const Planted data = sample(planted2d(), 60000, 21);
  // Area-like weights that differ by component: the subsample must respect them.
  Eigen::VectorXd w(data.X.rows());
  for (Eigen::Index i = 0; i < w.size(); ++i) w[i] = data.component[i] == 0 ? 0.25 : 1.0;
  GmmOptions all;
  all.maxSamples = 0;
  GmmOptions sub;
  sub.maxSamples = 6000;
  const GaussianMixture a = GaussianMixture::fit(data.X, w, all);
  const GaussianMixture b = GaussianMixture::fit(data.X, w, sub);
  ASSERT_EQ(a.components(), 3);
  ASSERT_EQ(b.components(), 3);
  // Weighted mixture weights: 0.5*0.25 : 0.3 : 0.2 -> 0.2, 0.48, 0.32.
  for (int k = 0; k < 3; ++k) {
    int j = 0;
    for (int c = 1; c < 3; ++c)
      if ((b.means().row(c) - a.means().row(k)).norm() < (b.means().row(j) - a.means().row(k)).norm()) j = c;
    EXPECT_LT((b.means().row(j) - a.means().row(k)).norm(), 0.1);
    EXPECT_NEAR(b.weights()[j], a.weights()[k], 0.02);
  }
  std::vector<double> ws(a.weights().data(), a.weights().data() + 3);
  std::sort(ws.begin(), ws.end());
  EXPECT_NEAR(ws[0], 0.5 * 0.25 / (0.5 * 0.25 + 0.5), 0.02);
}

TEST(Gmm, SameSeedSameBitsAtAnyThreadCount) {
  const Planted data = sample(planted3d(), 5000, 4);
  Eigen::VectorXd w = Eigen::VectorXd::LinSpaced(5000, 0.5, 2.0);
  GmmOptions options;
  options.maxSamples = 3000;
  GaussianMixture one, many;
  {
    tbb::global_control serial(tbb::global_control::max_allowed_parallelism, 1);
    one = GaussianMixture::fit(data.X, w, options);
  }
  many = GaussianMixture::fit(data.X, w, options);
  ASSERT_EQ(one.components(), many.components());
  EXPECT_EQ(one.logLikelihood(), many.logLikelihood());
  EXPECT_TRUE(one.means() == many.means());
  for (int k = 0; k < one.components(); ++k) EXPECT_TRUE(one.covariances()[k] == many.covariances()[k]);
  EXPECT_TRUE(one.logDensity(data.X) == many.logDensity(data.X));
  // A different seed is allowed to differ, but must still fit well.
  options.seed = 99;
  const GaussianMixture other = GaussianMixture::fit(data.X, w, options);
  EXPECT_NEAR(other.logDensity(data.X).mean(), many.logDensity(data.X).mean(), 0.05);
}

TEST(Gmm, TightnessColumnsActAsColumnsOfZeros) {
  // X (3 columns) with 4 columns of zeros interleaved, as the refinement's
  // unused descriptor columns reached the models, against X alone with
  // tightnessColumns = 4: the same log densities, component densities and
  // log-likelihood, for 1 to 3 components, with and without a subsample.
  const Planted data = sample(planted3d(), 4000, 31);
  const Eigen::VectorXd w = Eigen::VectorXd::LinSpaced(4000, 0.2, 1.7);
  const int m = 4;
  const std::vector<int> columnOf = {1, 3, 4};  // X's columns among the 7; 0, 2, 5, 6 are zeros
  Eigen::MatrixXd padded = Eigen::MatrixXd::Zero(data.X.rows(), 3 + m);
  for (int c = 0; c < 3; ++c) padded.col(columnOf[c]) = data.X.col(c);
  const Planted probe = sample(planted3d(), 500, 32);
  Eigen::MatrixXd paddedProbe = Eigen::MatrixXd::Zero(probe.X.rows(), 3 + m);
  for (int c = 0; c < 3; ++c) paddedProbe.col(columnOf[c]) = probe.X.col(c);
  for (const int components : {1, 2, 3})
    for (const int maxSamples : {0, 1500}) {
      GmmOptions o;
      o.components = components;
      o.maxSamples = maxSamples;
      const GaussianMixture zeros = GaussianMixture::fit(padded, w, o);
      o.tightnessColumns = m;
      const GaussianMixture explicitPrior = GaussianMixture::fit(data.X, w, o);
      ASSERT_EQ(zeros.components(), explicitPrior.components()) << components << " components";
      EXPECT_NEAR(explicitPrior.logLikelihood(), zeros.logLikelihood(), 1e-9 * std::abs(zeros.logLikelihood()));
      const Eigen::VectorXd a = zeros.logDensity(paddedProbe), b = explicitPrior.logDensity(probe.X);
      for (Eigen::Index i = 0; i < a.size(); ++i) EXPECT_NEAR(b[i], a[i], 1e-9 * std::abs(a[i])) << "row " << i;
      const Eigen::MatrixXd ca = zeros.componentLogDensity(paddedProbe), cb = explicitPrior.componentLogDensity(probe.X);
      EXPECT_LE((ca - cb).cwiseAbs().maxCoeff(), 1e-9 * ca.cwiseAbs().maxCoeff());
      // The prior is there: without it the densities differ by m/2 ln(2 pi ridge).
      o.tightnessColumns = 0;
      const GaussianMixture none = GaussianMixture::fit(data.X, w, o);
      EXPECT_GT((none.logDensity(probe.X) - b).cwiseAbs().minCoeff(), 1.0);
    }
  GmmOptions bad;
  bad.tightnessColumns = -1;
  EXPECT_THROW(GaussianMixture::fit(data.X, w, bad), coseg::InvalidInput);
  bad.tightnessColumns = 2;
  bad.regularization = 0;
  EXPECT_THROW(GaussianMixture::fit(data.X, w, bad), coseg::InvalidInput);
}

}  // namespace

TEST(Gmm, ItsParametersRebuildItExactlyTightnessIncluded) {
  const Planted p = sample(planted2d(), 600, 21);
  GmmOptions o;
  o.components = 2;
  o.tightnessColumns = 3;
  const GaussianMixture fitted = GaussianMixture::fit(p.X, Eigen::VectorXd::Ones(p.X.rows()), o);
  ASSERT_EQ(fitted.extraLogConstant().size(), fitted.components());
  EXPECT_GT(fitted.extraLogConstant().minCoeff(), 0.0) << "three columns of a small ridge raise the density";
  const GaussianMixture rebuilt(fitted.weights(), fitted.means(), fitted.covariances(), fitted.extraLogConstant());
  EXPECT_EQ(rebuilt.logDensity(p.X), fitted.logDensity(p.X));
  // Without the constants the densities differ by them.
  const GaussianMixture bare(fitted.weights(), fitted.means(), fitted.covariances());
  EXPECT_EQ(bare.extraLogConstant(), Eigen::VectorXd::Zero(fitted.components()));
  EXPECT_GT((bare.logDensity(p.X) - fitted.logDensity(p.X)).cwiseAbs().minCoeff(), 1e-6);
  Eigen::VectorXd wrong = Eigen::VectorXd::Zero(fitted.components() + 1);
  EXPECT_THROW(GaussianMixture(fitted.weights(), fitted.means(), fitted.covariances(), wrong), coseg::InvalidInput);
}
