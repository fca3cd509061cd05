// SPDX-License-Identifier: GPL-3.0-or-later
// A measuring harness (session 14): functional maps between the shapes of a
// category (Ovsjanikov et al. 2012), and how well they carry labels from one
// shape to another. Not part of the pipeline; see docs/tuning.md round 20.
//
// For every shape: the first `basis` Laplace-Beltrami eigenfunctions of the
// unit-area mesh (hks.hpp), and descriptor functions: the heat kernel
// signature at `times` log-spaced times and the wave kernel signature at
// `energies` log-spaced energies (both from the same spectrum, each
// normalized to unit L2 norm), plus the pipeline's own descriptor columns
// moved to the vertices. For every ordered pair (j -> i): the map C (basis x
// basis) minimizing ||C A_j - A_i||^2 + mu ||C L_j - L_i C||^2 (A the
// descriptors' coefficients, L the eigenvalues), row by row in closed form.
//
// Measurements, per category:
//   loo:     every shape labelled by the truth of the other 19, carried by
//            the maps (indicator functions, summed, argmax per face);
//   from R:  the same from the labels of the default pipeline (one restart),
//            against that labelling itself (R) and against the truth;
//   gG:      the maps' patch correspondences, times G, added to the initial
//            stage's affinity (InitialOptions::extraAffinity), then the
//            default refinement: initial -> final accuracy, and in brackets
//            the final labelling's consistency under the maps; `pick` keeps
//            the most consistent G. FMAP_GAMMAS lists the G (default
//            0,3,10,30; 0 = the defaults). FMAP_MIN > 0 keeps, per pair of
//            shapes, only each patch's best match, when it takes at least
//            that share of the patch.
//
// usage: bench_fmap PSB_DIR CATEGORIES(comma) [BASIS=30] [MU=0.01] [MAX_SHAPES=0]
#include <Eigen/Cholesky>
#include <tbb/parallel_for.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <sstream>

#include "coseg/dataset.hpp"
#include "coseg/eval.hpp"
#include "coseg/hks.hpp"
#include "coseg/initial.hpp"
#include "coseg/patches.hpp"
#include "coseg/pipeline.hpp"
#include "coseg/spectral.hpp"

using namespace coseg;

namespace {

struct Basis {
  Eigen::MatrixXd phi;     // #V x b
  Eigen::VectorXd lambda;  // b
  Eigen::VectorXd mass;    // #V lumped mass on the unit-area mesh
  Eigen::MatrixXd desc;    // b x q coefficients of the descriptor functions
};

// Face function -> vertex function (area-weighted mean of the incident faces).
Eigen::MatrixXd toVertices(const Mesh& m, const Eigen::VectorXd& area, const Eigen::MatrixXd& f) {
  Eigen::MatrixXd v = Eigen::MatrixXd::Zero(m.vertexCount(), f.cols());
  Eigen::VectorXd w = Eigen::VectorXd::Zero(m.vertexCount());
  for (int t = 0; t < m.triangleCount(); ++t)
    for (int c = 0; c < 3; ++c) {
      v.row(m.F(t, c)) += area[t] * f.row(t);
      w[m.F(t, c)] += area[t];
    }
  for (int x = 0; x < m.vertexCount(); ++x)
    if (w[x] > 0) v.row(x) /= w[x];
  return v;
}

Eigen::MatrixXd toFaces(const Mesh& m, const Eigen::MatrixXd& v) {
  Eigen::MatrixXd f(m.triangleCount(), v.cols());
  for (int t = 0; t < m.triangleCount(); ++t) f.row(t) = (v.row(m.F(t, 0)) + v.row(m.F(t, 1)) + v.row(m.F(t, 2))) / 3.0;
  return f;
}

Basis makeBasis(const Mesh& m, const PreparedShape& p, int b, int times, int energies) {
  const LaplacianSpectrum s = laplacianSpectrum(m, b + 10);
  Basis out;
  const int have = std::min<int>(b, static_cast<int>(s.values.size()));
  out.phi = s.vectors.leftCols(have);
  out.lambda = s.values.head(have);
  out.mass = Eigen::VectorXd::Zero(m.vertexCount());
  for (int t = 0; t < m.triangleCount(); ++t)
    for (int c = 0; c < 3; ++c) out.mass[m.F(t, c)] += p.graph.area[t] / (3.0 * p.graph.totalArea);
  // Descriptor functions from the full computed spectrum (more than the basis).
  const Eigen::MatrixXd& P = s.vectors;
  const Eigen::VectorXd& L = s.values;
  const int all = static_cast<int>(L.size());
  std::vector<Eigen::VectorXd> fs;
  double lmin = 0, lmax = L[all - 1];
  for (int i = 0; i < all; ++i)
    if (L[i] > 1e-9) { lmin = L[i]; break; }
  if (lmin <= 0) lmin = 1;
  for (int a = 0; a < times; ++a) {
    const double t = 4 * std::log(10.0) / lmax * std::pow(lmax / lmin, a / std::max(1.0, times - 1.0));
    Eigen::VectorXd h = Eigen::VectorXd::Zero(m.vertexCount());
    for (int i = 0; i < all; ++i) h += std::exp(-L[i] * t) * P.col(i).cwiseAbs2();
    fs.push_back(h);
  }
  const double e0 = std::log(lmin), e1 = std::log(lmax);
  const double sigma = 7 * (e1 - e0) / std::max(1, energies);
  for (int a = 0; a < energies; ++a) {
    const double e = e0 + (e1 - e0) * (a + 0.5) / energies;
    Eigen::VectorXd h = Eigen::VectorXd::Zero(m.vertexCount());
    double norm = 0;
    for (int i = 0; i < all; ++i) {
      if (L[i] <= 1e-9) continue;
      const double g = std::exp(-std::pow(e - std::log(L[i]), 2) / (2 * sigma * sigma));
      h += g * P.col(i).cwiseAbs2();
      norm += g;
    }
    fs.push_back(h / std::max(norm, 1e-300));
  }
  // The pipeline's descriptor columns with a weight in the refinement.
  const Eigen::MatrixXd cols = toVertices(m, p.graph.area, p.descriptors.values);
  for (int c = 0; c < cols.cols(); ++c) {
    const Eigen::VectorXd f = cols.col(c);
    const double mean = f.dot(out.mass);
    fs.push_back(f.array() - mean);
  }
  out.desc.resize(have, static_cast<Eigen::Index>(fs.size()));
  for (size_t q = 0; q < fs.size(); ++q) {
    const double nrm = std::sqrt(fs[q].cwiseAbs2().dot(out.mass));
    const Eigen::VectorXd f = nrm > 0 ? Eigen::VectorXd(fs[q] / nrm) : fs[q];
    out.desc.col(static_cast<Eigen::Index>(q)) = out.phi.transpose() * out.mass.cwiseProduct(f);
  }
  return out;
}

// C (b x b) carrying coefficients on shape j to shape i.
Eigen::MatrixXd functionalMap(const Basis& j, const Basis& i, double mu) {
  const int b = static_cast<int>(std::min(j.lambda.size(), i.lambda.size()));
  const Eigen::MatrixXd Aj = j.desc.topRows(b), Ai = i.desc.topRows(b);
  const Eigen::MatrixXd G = Aj * Aj.transpose();
  const double scaleG = G.trace() / b;
  const double lscale = std::max(j.lambda[b - 1], i.lambda[b - 1]);
  Eigen::MatrixXd C(b, b);
  for (int r = 0; r < b; ++r) {
    Eigen::MatrixXd H = G;
    for (int s = 0; s < b; ++s) H(s, s) += mu * scaleG * std::pow((j.lambda[s] - i.lambda[r]) / lscale, 2) * b * b + 1e-9 * scaleG;
    const Eigen::VectorXd rhs = Aj * Ai.row(r).transpose();
    C.row(r) = H.ldlt().solve(rhs).transpose();
  }
  return C;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: bench_fmap PSB_DIR CATEGORIES [BASIS] [MU] [MAX_SHAPES]\n";
    return 2;
  }
  std::vector<std::string> categories;
  {
    std::stringstream ss(argv[2]);
    std::string x;
    while (std::getline(ss, x, ',')) categories.push_back(x);
  }
  const int b = argc > 3 ? std::atoi(argv[3]) : 30;
  const double mu = argc > 4 ? std::atof(argv[4]) : 1e-2;
  const int maxShapes = argc > 5 ? std::atoi(argv[5]) : 0;
  const int times = 20, energies = 20;
  std::string cache;
  if (const char* home = std::getenv("HOME")) cache = std::string(home) + "/.cache/coseg/descriptors";
  double sumLoo = 0, sumR = 0, sumRT = 0, sumDef = 0;
  std::vector<std::pair<double, double>> sumG(16);
  double sumPick = 0;
  std::printf("%-10s %8s %8s %10s %10s %17s %8s\n", "category", "loo", "default", "fromR->R", "fromR->T", "initial -> final at gamma", "seconds");
  for (const auto& c : categories) {
    const auto t0 = std::chrono::steady_clock::now();
    const LabeledSet set = loadLabeledSet(std::string(argv[1]) + "/" + c, maxShapes);
    const int n = static_cast<int>(set.meshes.size());
    RunOptions o;
    o.clusters = set.labelCount;
    o.descriptorCache = cache;
    o.restarts = 1;
    const std::vector<PreparedShape> prepared = prepareShapes(set.meshes, o);
    std::vector<Basis> basis(n);
    tbb::parallel_for(0, n, [&](int i) { basis[i] = makeBasis(set.meshes[i], prepared[i], b, times, energies); });
    std::vector<std::vector<Eigen::MatrixXd>> maps(n, std::vector<Eigen::MatrixXd>(n));
    tbb::parallel_for(0, n * n, [&](int x) {
      const int j = x / n, i = x % n;
      if (i != j) maps[j][i] = functionalMap(basis[j], basis[i], mu);
    });
    // Per-triangle labels in [0, labels) -> per-shape coefficient matrices (b x labels).
    auto carry = [&](const std::vector<Eigen::VectorXi>& labels, int count) {
      std::vector<Eigen::MatrixXd> coef(n);
      for (int j = 0; j < n; ++j) {
        Eigen::MatrixXd ind = Eigen::MatrixXd::Zero(set.meshes[j].triangleCount(), count);
        for (int t = 0; t < ind.rows(); ++t)
          if (labels[j][t] >= 0 && labels[j][t] < count) ind(t, labels[j][t]) = 1;
        const Eigen::MatrixXd v = toVertices(set.meshes[j], prepared[j].graph.area, ind);
        coef[j] = basis[j].phi.transpose() * basis[j].mass.asDiagonal() * v;
      }
      std::vector<Eigen::VectorXi> out(n);
      tbb::parallel_for(0, n, [&](int i) {
        Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(basis[i].phi.cols(), count);
        for (int j = 0; j < n; ++j)
          if (j != i) {
            const Eigen::Index bb = maps[j][i].rows();
            sum.topRows(bb) += maps[j][i] * coef[j].topRows(bb);
          }
        const Eigen::MatrixXd f = toFaces(set.meshes[i], basis[i].phi * sum);
        out[i].resize(f.rows());
        for (Eigen::Index t = 0; t < f.rows(); ++t) {
          Eigen::Index best;
          f.row(t).maxCoeff(&best);
          out[i][t] = static_cast<int>(best);
        }
      });
      return out;
    };
    std::vector<Eigen::VectorXi> truth(n);
    for (int i = 0; i < n; ++i) {
      truth[i].resize(set.meshes[i].triangleCount());
      for (int t = 0; t < set.meshes[i].triangleCount(); ++t) truth[i][t] = set.truth[i][set.meshes[i].inputFace[t]];
    }
    const double loo = setAccuracy(set.meshes, set.truth, carry(truth, set.labelCount));
    const CoSegmentation def = coSegmentPrepared(set.meshes, prepared, o);
    const double defAcc = setAccuracy(set.meshes, set.truth, def.labels);
    // How far a labelling survives being carried by the maps: `carried`
    // scored against `labels` itself.
    auto consistency = [&](const std::vector<Eigen::VectorXi>& labels, const std::vector<Eigen::VectorXi>& carried) {
      std::vector<Eigen::VectorXi> asTruth(n);
      for (int i = 0; i < n; ++i) asTruth[i] = toInputFaces(set.meshes[i], labels[i]);
      return setAccuracy(set.meshes, asTruth, carried);
    };
    const std::vector<Eigen::VectorXi> fromR = carry(def.labels, o.clusters);
    const double rr = consistency(def.labels, fromR);
    const double rt = setAccuracy(set.meshes, set.truth, fromR);
    // Patch correspondences: across shapes, the share of patch p (shape j)
    // that the map carries onto patch q (shape i), symmetrized and averaged
    // over the other shapes; added, times gamma, to the initial stage's
    // affinity (InitialOptions::extraAffinity).
    std::vector<int> first(n + 1, 0);
    for (int i = 0; i < n; ++i) first[i + 1] = first[i] + prepared[i].patches.patchCount;
    const int P = first[n];
    std::vector<Eigen::MatrixXd> pc(n);  // b x patches coefficients of patch indicators
    std::vector<Eigen::VectorXd> parea(n);
    for (int j = 0; j < n; ++j) {
      const int np = prepared[j].patches.patchCount;
      Eigen::MatrixXd ind = Eigen::MatrixXd::Zero(set.meshes[j].triangleCount(), np);
      parea[j] = Eigen::VectorXd::Zero(np);
      for (int t = 0; t < ind.rows(); ++t) {
        ind(t, prepared[j].patches.patchOfTriangle[t]) = 1;
        parea[j][prepared[j].patches.patchOfTriangle[t]] += prepared[j].graph.area[t] / prepared[j].graph.totalArea;
      }
      pc[j] = basis[j].phi.transpose() * basis[j].mass.asDiagonal() * toVertices(set.meshes[j], prepared[j].graph.area, ind);
    }
    const double minShare = std::getenv("FMAP_MIN") ? std::atof(std::getenv("FMAP_MIN")) : 0.0;
    Eigen::MatrixXd W = Eigen::MatrixXd::Zero(P, P);
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        if (i == j) continue;
        const Eigen::Index bb = maps[j][i].rows();
        // O(q, p): integral over q (shape i) of the carried indicator of p, / area of p.
        Eigen::MatrixXd O = pc[i].topRows(bb).transpose() * maps[j][i] * pc[j].topRows(bb);
        for (Eigen::Index p = 0; p < O.cols(); ++p)
          for (Eigen::Index q = 0; q < O.rows(); ++q) {
            double share = std::max(0.0, O(q, p)) / std::max(parea[j][p], 1e-12);
            // FMAP_MIN: keep only p's best match on shape i, when it takes at least this share.
            if (minShare > 0) {
              Eigen::Index top;
              O.col(p).maxCoeff(&top);
              if (q != top || share < minShare) share = 0;
            }
            W(first[i] + q, first[j] + p) += 0.5 * share / (n - 1);
            W(first[j] + p, first[i] + q) += 0.5 * share / (n - 1);
          }
      }
    std::vector<InitialShape> is(n);
    for (int i = 0; i < n; ++i)
      is[i] = InitialShape{&prepared[i].graph.area, &prepared[i].descriptors, &prepared[i].patches, &prepared[i].graph};
    double bestCons = -1, bestAcc = 0;
    std::string line;
    const char* gammaEnv = std::getenv("FMAP_GAMMAS");
    std::stringstream gs(gammaEnv ? gammaEnv : "0,3,10,30");
    std::string g;
    int gi = 0;
    while (std::getline(gs, g, ',') && gi < static_cast<int>(sumG.size())) {
      const double gamma = std::atof(g.c_str());
      InitialOptions io = o.initial;
      io.clusters = o.clusters;
      io.seed = o.seed;
      if (gamma > 0) io.extraAffinity = std::make_shared<const Eigen::MatrixXd>(gamma * W);
      const std::vector<Eigen::VectorXi> start = initialCoSegmentation(is, io).labels;
      const double ji = setAccuracy(set.meshes, set.truth, start);
      const RefineResult jr = refinePrepared(prepared, start, o);
      const double jf = setAccuracy(set.meshes, set.truth, jr.labels);
      const double cons = consistency(jr.labels, carry(jr.labels, o.clusters));
      if (cons > bestCons) bestCons = cons, bestAcc = jf;
      char buf[80];
      std::snprintf(buf, sizeof buf, "  g%s %5.1f -> %5.1f (%4.1f)", g.c_str(), 100 * ji, 100 * jf, 100 * cons);
      line += buf;
      sumG[gi].first += ji, sumG[gi].second += jf;
      ++gi;
    }
    sumPick += bestAcc;
    {
      char buf[32];
      std::snprintf(buf, sizeof buf, "  pick %5.1f", 100 * bestAcc);
      line += buf;
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%-10s %8.1f %8.1f %10.1f %10.1f %s %8.1f\n", c.c_str(), 100 * loo, 100 * defAcc, 100 * rr, 100 * rt,
                line.c_str(), secs);
    std::fflush(stdout);
    sumLoo += loo, sumDef += defAcc, sumR += rr, sumRT += rt;
  }
  const double k = static_cast<double>(categories.size());
  std::printf("%-10s %8.1f %8.1f %10.1f %10.1f", "mean", 100 * sumLoo / k, 100 * sumDef / k, 100 * sumR / k, 100 * sumRT / k);
  for (const auto& x : sumG)
    if (x.second > 0) std::printf("  %5.1f -> %5.1f", 100 * x.first / k, 100 * x.second / k);
  std::printf("  pick %5.1f\n", 100 * sumPick / k);
  return 0;
}
