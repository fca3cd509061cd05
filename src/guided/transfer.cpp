// SPDX-License-Identifier: GPL-3.0-or-later
// transferParts: the labeled shapes' parts carried to every other shape by
// matching geodesic farthest-point samples (graduated assignment on the
// samples' pairwise geodesic distances).
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <tbb/parallel_for.h>

#include "coseg/geodesic.hpp"
#include "coseg/guided.hpp"
#include "coseg/spread.hpp"

namespace coseg {

namespace {

// The matching's constants: the tolerance of a sample's distance profile
// and of a pairwise distance (both in units of sqrt(area)), and the
// annealing of graduated assignment, whose inverse temperature grows
// geometrically. Set once, not tuned: on Hand (a development category) a
// pairwise tolerance of 0.05 or 0.2, no profile term, or a last beta of 60
// move the transfer's own accuracy by at most 1.6 points.
constexpr double kProfileSigma = 0.15;
constexpr double kDistanceSigma = 0.1;
constexpr int kAnnealSteps = 30;
constexpr double kFirstBeta = 0.5, kLastBeta = 20;
constexpr int kBalanceSteps = 30;
// A shape with many components gets a sample in each: past `samples` +
// kExtraSamples samples it is not matched (the pair table of a match holds
// (n m)^2 floats) and gets no transferred part.
constexpr int kExtraSamples = 8;

/// One shape's samples: their pairwise geodesic distances over sqrt(area),
/// cell areas, a few quantiles of each sample's distances to the others, and
/// each face's nearest sample.
struct Samples {
  Eigen::MatrixXd distance;
  Eigen::VectorXd weight;
  Eigen::MatrixXd profile;
  std::vector<int> nearest;
};

Samples sampleShape(const Mesh& mesh, const DualGraph& graph, int count) {
  Samples s;
  const HeatGeodesics geodesics(mesh);
  GeodesicSamplingOptions o;
  o.count = count;
  o.minPerComponent = 1;
  const GeodesicSamples g = farthestPointSamples(geodesics, graph, o);
  const int n = static_cast<int>(g.face.size());
  s.distance.resize(n, n);
  double far = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double d = g.component[i] == g.component[j] ? g.distance(g.face[j], g.round[i]) : -1.0;
      s.distance(i, j) = std::isfinite(d) ? d : -1.0;
      far = std::max(far, s.distance(i, j));
    }
  s.distance = s.distance.unaryExpr([far](double d) { return d < 0 ? far : d; });
  s.distance = 0.5 * (s.distance + s.distance.transpose()) / std::sqrt(std::max(1e-300, graph.totalArea));
  s.weight = g.cellArea.cwiseMax(1e-9 * g.cellArea.sum());
  s.weight /= s.weight.sum();
  const int faces = graph.nodeCount();
  s.nearest.assign(static_cast<size_t>(faces), 0);
  for (int f = 0; f < faces; ++f) {
    double best = std::numeric_limits<double>::infinity();
    for (int r = 0; r < g.rounds(); ++r) {
      const int si = g.sampleOf(f, r);
      if (si >= 0 && g.distance(f, r) < best) best = g.distance(f, r), s.nearest[static_cast<size_t>(f)] = si;
    }
  }
  const double quantile[] = {0.1, 0.3, 0.5, 0.7, 0.9, 1.0};
  s.profile.resize(n, 6);
  for (int i = 0; i < n; ++i) {
    std::vector<std::pair<double, double>> row;
    for (int j = 0; j < n; ++j) row.push_back({s.distance(i, j), s.weight[j]});
    std::sort(row.begin(), row.end());
    double sum = 0;
    int q = 0;
    for (const auto& [d, w] : row) {
      sum += w;
      while (q < 6 && sum >= quantile[q] - 1e-12) s.profile(i, q++) = d;
    }
    while (q < 6) s.profile(i, q++) = row.back().first;
  }
  return s;
}

void balance(Eigen::MatrixXd& x, const Eigen::VectorXd& rows, const Eigen::VectorXd& cols) {
  for (int it = 0; it < kBalanceSteps; ++it) {
    const Eigen::VectorXd r = x.rowwise().sum();
    for (Eigen::Index i = 0; i < x.rows(); ++i) x.row(i) *= rows[i] / std::max(1e-300, r[i]);
    const Eigen::VectorXd c = x.colwise().sum();
    for (Eigen::Index j = 0; j < x.cols(); ++j) x.col(j) *= cols[j] / std::max(1e-300, c[j]);
  }
}

/// Soft assignment of t's samples (rows) to s's (columns).
Eigen::MatrixXd matchSamples(const Samples& t, const Samples& s) {
  const int n = static_cast<int>(t.distance.rows()), m = static_cast<int>(s.distance.rows());
  const double su = kProfileSigma, sd = kDistanceSigma;
  Eigen::MatrixXd unary(n, m);
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < m; ++a) unary(i, a) = -(t.profile.row(i) - s.profile.row(a)).squaredNorm() / (2 * su * su);
  Eigen::MatrixXf pair(n * m, n * m);
  for (int ia = 0; ia < n * m; ++ia) {
    const int i = ia / m, a = ia % m;
    for (int j = 0; j < n; ++j)
      for (int b = 0; b < m; ++b) {
        const double d = t.distance(i, j) - s.distance(a, b);
        pair(ia, j * m + b) = static_cast<float>(std::exp(-d * d / (2 * sd * sd)));
      }
  }
  Eigen::MatrixXd x = unary.array().exp();
  balance(x, t.weight, s.weight);
  for (int it = 0; it < kAnnealSteps; ++it) {
    const double beta = kFirstBeta * std::pow(kLastBeta / kFirstBeta, it / double(kAnnealSteps - 1));
    Eigen::VectorXf v(n * m);
    for (int i = 0; i < n; ++i)
      for (int a = 0; a < m; ++a) v[i * m + a] = static_cast<float>(x(i, a) / t.weight[i]);
    const Eigen::VectorXf q = pair * v;
    Eigen::MatrixXd e(n, m);
    for (int i = 0; i < n; ++i)
      for (int a = 0; a < m; ++a) e(i, a) = beta * q[i * m + a] / n + unary(i, a);
    e.array() -= e.maxCoeff();
    x = e.array().exp();
    balance(x, t.weight, s.weight);
  }
  return x;
}

}  // namespace

std::vector<Eigen::VectorXi> transferParts(const std::vector<const Mesh*>& meshes,
                                           const std::vector<const DualGraph*>& graphs,
                                           const std::vector<Eigen::VectorXi>& fixed, int parts, int samples,
                                           const ShapeSpread& spread) {
  const size_t n = meshes.size();
  if (graphs.size() != n || fixed.size() != n)
    throw InvalidInput("transferParts: " + std::to_string(n) + " meshes, " + std::to_string(graphs.size()) +
                       " graphs, " + std::to_string(fixed.size()) + " labelings");
  if (samples < 2 || samples > kMaxTransferSamples)
    throw InvalidInput("transferParts: samples must be in [2, " + std::to_string(kMaxTransferSamples) + "], got " +
                       std::to_string(samples));
  if (parts < 1) throw InvalidInput("transferParts: parts must be >= 1, got " + std::to_string(parts));
  std::vector<size_t> sources;
  for (size_t i = 0; i < n; ++i) {
    if (fixed[i].size() != 0 && fixed[i].size() != graphs[i]->nodeCount())
      throw InvalidInput("transferParts: shape " + std::to_string(i) + " has " + std::to_string(fixed[i].size()) +
                         " labels for " + std::to_string(graphs[i]->nodeCount()) + " triangles");
    if (fixed[i].size() > 0 && fixed[i].maxCoeff() >= 0) sources.push_back(i);
  }
  if (sources.empty()) throw InvalidInput("transferParts: no shape has a labeled face");
  // Each shape's samples on its owner (its mesh's geodesics); a labeled
  // shape's samples and their parts then reach every process, and each
  // other shape is matched on its owner, which shares its parts.
  const std::vector<int> owners = graphOwners(graphs, spread.ranks());
  const auto isSource = [&](size_t i) { return std::find(sources.begin(), sources.end(), i) != sources.end(); };
  std::vector<Samples> shape(n);
  // The labeled samples' parts: the part of most labeled area in the cell.
  std::vector<std::vector<int>> samplePart(n);
  const ShareTopic topic("transfer");
  runOwned(
      spread, owners,
      [&](size_t i) {
        shape[i] = sampleShape(*meshes[i], *graphs[i], samples);
        if (!isSource(i)) return;
        Eigen::MatrixXd area = Eigen::MatrixXd::Zero(shape[i].distance.rows(), parts);
        for (Eigen::Index f = 0; f < fixed[i].size(); ++f)
          if (fixed[i][f] >= 0 && fixed[i][f] < parts)
            area(shape[i].nearest[static_cast<size_t>(f)], fixed[i][f]) += std::max(0.0, graphs[i]->area[f]);
        for (Eigen::Index a = 0; a < area.rows(); ++a) {
          Eigen::Index p = 0;
          const double top = area.row(a).maxCoeff(&p);
          samplePart[i].push_back(top > 0 ? static_cast<int>(p) : -1);
        }
      },
      [&](size_t i, std::string& out) {
        if (!isSource(i)) return;
        bytes::putMatrix(out, shape[i].distance), bytes::putMatrix(out, shape[i].weight);
        bytes::putMatrix(out, shape[i].profile);
        const auto size = static_cast<Eigen::Index>(samplePart[i].size());
        bytes::putMatrix(out, Eigen::Map<const Eigen::VectorXi>(samplePart[i].data(), size).eval());
      },
      [&](size_t i, bytes::Reader& in) {
        if (!isSource(i)) return;
        shape[i].distance = in.getMatrix<Eigen::MatrixXd>(), shape[i].weight = in.getMatrix<Eigen::VectorXd>();
        shape[i].profile = in.getMatrix<Eigen::MatrixXd>();
        const Eigen::VectorXi part = in.getMatrix<Eigen::VectorXi>();
        samplePart[i].assign(part.data(), part.data() + part.size());
      });
  const auto matchable = [&](size_t i) { return shape[i].distance.rows() <= samples + kExtraSamples; };
  std::vector<Eigen::VectorXi> out(n);
  runOwned(
      spread, owners,
      [&](size_t t) {
        out[t] = Eigen::VectorXi::Constant(graphs[t]->nodeCount(), -1);
        if (isSource(t) || !matchable(t)) return;
        Eigen::MatrixXd vote = Eigen::MatrixXd::Zero(shape[t].distance.rows(), parts);
        for (size_t s : sources) {
          if (!matchable(s)) continue;
          const Eigen::MatrixXd x = matchSamples(shape[t], shape[s]);
          for (Eigen::Index i = 0; i < x.rows(); ++i)
            for (Eigen::Index a = 0; a < x.cols(); ++a)
              if (samplePart[s][static_cast<size_t>(a)] >= 0) vote(i, samplePart[s][static_cast<size_t>(a)]) += x(i, a);
        }
        for (Eigen::Index f = 0; f < out[t].size(); ++f) {
          Eigen::Index p = 0;
          if (vote.row(shape[t].nearest[static_cast<size_t>(f)]).maxCoeff(&p) > 0) out[t][f] = static_cast<int>(p);
        }
        shape[t] = Samples{};  // its samples are needed no more
      },
      [&](size_t t, std::string& bytes) { bytes::putMatrix(bytes, out[t]); },
      [&](size_t t, bytes::Reader& in) { out[t] = in.getMatrix<Eigen::VectorXi>(); });
  return out;
}

}  // namespace coseg
