// SPDX-License-Identifier: GPL-3.0-or-later
#include "coseg/refine.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <queue>
#include <string>

#include <tbb/parallel_for.h>

#include "coseg/errors.hpp"
#include "coseg/random.hpp"

namespace coseg {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string shapeName(size_t s) { return "refine: shape " + std::to_string(s); }

void validateOptions(const RefineOptions& o) {
  for (int k = 0; k < kDescriptorKinds; ++k)
    if (!(o.weights[k] >= 0) || !std::isfinite(o.weights[k]))
      throw InvalidInput("RefineOptions.weights[" + std::to_string(k) + "] must be finite and >= 0");
  if (!(o.smoothness >= 0) || !std::isfinite(o.smoothness))
    throw InvalidInput("RefineOptions.smoothness must be finite and >= 0");
  if (!(o.minBend > 0) || !(o.minBend <= kPi)) throw InvalidInput("RefineOptions.minBend must be in (0, pi]");
  if (!(o.changedAreaThreshold >= 0)) throw InvalidInput("RefineOptions.changedAreaThreshold must be >= 0");
  if (!(o.epsilon > 0) || !std::isfinite(o.epsilon)) throw InvalidInput("RefineOptions.epsilon must be finite and > 0");
  if (o.splitMergeCandidates < 0 || o.splitMergeRounds < 0 || o.splitMergeIterations < 1)
    throw InvalidInput("RefineOptions: splitMergeCandidates and splitMergeRounds must be >= 0, splitMergeIterations >= 1");
  if (!(o.splitMergeMinShare >= 0 && o.splitMergeMinShare <= 1))
    throw InvalidInput("RefineOptions.splitMergeMinShare must be in [0, 1]");
  if (!(o.contextWeight >= 0) || !(o.contextScale > 0) || !(o.contextFloor >= 0))
    throw InvalidInput("RefineOptions: contextWeight and contextFloor must be >= 0, contextScale > 0");
  if (!(o.splitMergeMinGain >= 0 && o.splitMergeMinGain < 1))
    throw InvalidInput("RefineOptions.splitMergeMinGain must be in [0, 1)");
}

void validateShapes(const std::vector<RefineShape>& shapes, const RefineOptions& o) {
  if (shapes.empty()) throw InvalidInput("refine: no shapes");
  Eigen::Index columns = -1;
  for (size_t s = 0; s < shapes.size(); ++s) {
    const RefineShape& shape = shapes[s];
    if (!shape.graph || !shape.features) throw InvalidInput(shapeName(s) + " has a null graph or features pointer");
    const Eigen::MatrixXd& f = *shape.features;
    if (f.rows() != shape.graph->nodeCount())
      throw InvalidInput(shapeName(s) + " has " + std::to_string(f.rows()) + " feature rows, its dual graph has " +
                         std::to_string(shape.graph->nodeCount()) + " faces");
    if (columns < 0) columns = f.cols();
    if (f.cols() != columns)
      throw InvalidInput(shapeName(s) + " has " + std::to_string(f.cols()) + " feature columns, shape 0 has " +
                         std::to_string(columns));
    if (!f.allFinite()) {
      for (Eigen::Index t = 0; t < f.rows(); ++t)
        for (Eigen::Index c = 0; c < f.cols(); ++c)
          if (!std::isfinite(f(t, c)))
            throw InvalidInput(shapeName(s) + ", face " + std::to_string(t) + ": feature column " +
                               std::to_string(c) + " is not finite");
    }
  }
  if (columns < 1) throw InvalidInput("refine: the features have no columns");
  if (!o.columnKinds.empty() && static_cast<Eigen::Index>(o.columnKinds.size()) != columns)
    throw InvalidInput("RefineOptions.columnKinds has " + std::to_string(o.columnKinds.size()) +
                       " entries, the features have " + std::to_string(columns) + " columns");
}

// The state after a run of iterations: labels, records, and the last
// iteration's models (for the active clusters, in increasing id order).
struct Pass {
  std::vector<Eigen::VectorXi> labels;
  std::vector<IterationRecord> records;
  std::vector<std::optional<GaussianMixture>> models;
  std::vector<int> active;
  Eigen::VectorXd logPrior;
  // The label context the models were fitted with (empty without context).
  std::vector<Eigen::MatrixXd> context;
};

// Merge cluster `from` into `into` (none if into < 0: `from` is a cluster
// that lost its faces), then give the faces of `split` for which `component`
// is 1 the label `from`.
struct SplitMergeMove {
  int into, from, split;
  std::vector<Eigen::VectorXi> component;  // per shape, per face: 0 or 1 (faces of `split` only)
};

struct ClusterRows {
  Eigen::MatrixXd X;
  Eigen::VectorXd w;
};

/// The set's total area (uniform weights if it has none).
Eigen::VectorXd faceWeights(const DualGraph& g, bool uniform) {
  return uniform ? Eigen::VectorXd::Ones(g.nodeCount()) : Eigen::VectorXd(g.area.cwiseMax(0.0));
}

/// Per shape, per face: the area (negative areas count 0).
std::vector<Eigen::VectorXd> faceAreas(const std::vector<RefineShape>& shapes) {
  std::vector<Eigen::VectorXd> out;
  for (const RefineShape& s : shapes) out.push_back(s.graph->area.cwiseMax(0.0));
  return out;
}

}  // namespace

std::vector<Eigen::MatrixXd> refineFeatures(const std::vector<RefineShape>& shapes, const RefineOptions& options) {
  validateOptions(options);
  validateShapes(shapes, options);
  const Eigen::Index d = shapes[0].features->cols();
  double totalArea = 0;
  for (const RefineShape& s : shapes) totalArea += s.graph->area.cwiseMax(0.0).sum();
  const bool uniform = !(totalArea > 0);
  const std::vector<Eigen::VectorXd> area = faceAreas(shapes);

  // Area-weighted mean and variance over the faces of shapes [first, last)
  // (two passes, summed in shape order).
  auto moments = [&](size_t first, size_t last) {
    Eigen::RowVectorXd mean = Eigen::RowVectorXd::Zero(d);
    double weightSum = 0;
    for (size_t i = first; i < last; ++i) {
      const Eigen::VectorXd w = uniform ? faceWeights(*shapes[i].graph, true) : area[i];
      mean += w.transpose() * *shapes[i].features;
      weightSum += w.sum();
    }
    mean /= weightSum;
    Eigen::RowVectorXd variance = Eigen::RowVectorXd::Zero(d);
    for (size_t i = first; i < last; ++i) {
      const Eigen::VectorXd w = uniform ? faceWeights(*shapes[i].graph, true) : area[i];
      variance += w.transpose() * (shapes[i].features->rowwise() - mean).array().square().matrix();
    }
    variance /= weightSum;
    return std::make_pair(mean, variance);
  };
  const auto [mean, variance] = moments(0, shapes.size());

  // Kind weight w spread over the kind's m columns as w / sqrt(m).
  std::array<int, kDescriptorKinds> columnsOfKind{};
  auto kindOf = [&](Eigen::Index c) {
    return options.columnKinds.empty() ? static_cast<int>(DescriptorKind::Extra)
                                       : static_cast<int>(options.columnKinds[c]);
  };
  for (Eigen::Index c = 0; c < d; ++c) ++columnsOfKind[kindOf(c)];
  Eigen::RowVectorXd scale(d);
  for (Eigen::Index c = 0; c < d; ++c) {
    const double sd = std::sqrt(variance[c]);
    const double kindWeight = options.weights[kindOf(c)] / std::sqrt(static_cast<double>(columnsOfKind[kindOf(c)]));
    // A column constant over the set carries nothing: it becomes 0.
    scale[c] = (sd > 1e-12 * std::max(1.0, std::abs(mean[c]))) ? kindWeight / sd : 0.0;
  }
  std::vector<Eigen::MatrixXd> out;
  out.reserve(shapes.size());
  // Each shape to its own mean and standard deviation (columns constant on
  // the shape only centred), then the set-wide kind weights.
  for (size_t i = 0; i < shapes.size(); ++i) {
    const auto [m, v] = moments(i, i + 1);
    Eigen::RowVectorXd own(d);
    for (Eigen::Index c = 0; c < d; ++c) {
      const double sd = std::sqrt(v[c]);
      own[c] = scale[c] == 0 ? 0.0 : (sd > 1e-12 * std::max(1.0, std::abs(m[c])) ? scale[c] * std::sqrt(variance[c]) / sd : 0.0);
    }
    out.push_back(((shapes[i].features->rowwise() - m).array().rowwise() * own.array()).matrix());
  }
  if (options.dropConstantColumns) {
    std::vector<Eigen::Index> kept;
    for (Eigen::Index c = 0; c < d; ++c)
      if (scale[c] != 0) kept.push_back(c);
    if (kept.empty()) kept.push_back(0);  // keep the shapes' matrices non-empty
    if (static_cast<Eigen::Index>(kept.size()) < d)
      for (Eigen::MatrixXd& f : out) f = f(Eigen::all, kept).eval();
  }
  return out;
}

std::vector<WeightedEdge> smoothnessEdges(const DualGraph& graph, const RefineOptions& options) {
  validateOptions(options);
  double lengthSum = 0;
  int counted = 0;
  for (const DualEdge& e : graph.edges)
    if (e.length > 0) lengthSum += e.length, ++counted;
  const double meanLength = (counted > 0 && lengthSum > 0) ? lengthSum / counted : 1.0;
  // Resolution-independent balance with the data term (RefineOptions::referenceFaces).
  const double omega = options.referenceFaces > 0
                           ? options.smoothness * std::sqrt(graph.nodeCount() / options.referenceFaces)
                           : options.smoothness;
  std::vector<WeightedEdge> edges;
  edges.reserve(graph.edges.size());
  for (const DualEdge& e : graph.edges) {
    if (!(e.length > 0) || e.a == e.b) continue;
    const double theta = std::min(kPi, std::max(e.bend, options.minBend));
    // Eq. 7: -ln(theta / pi) * e_uv, omega of Eq. 5 folded in.
    const double cost = -std::log(theta / kPi);
    edges.push_back({e.a, e.b, omega * cost * (e.length / meanLength)});
  }
  return edges;
}

double creaseScore(const std::vector<const DualGraph*>& graphs, const std::vector<Eigen::VectorXi>& labels) {
  if (graphs.size() != labels.size())
    throw InvalidInput("creaseScore: " + std::to_string(labels.size()) + " labelings for " +
                       std::to_string(graphs.size()) + " graphs");
  double bend = 0, length = 0;
  for (size_t s = 0; s < graphs.size(); ++s) {
    if (!graphs[s] || labels[s].size() != graphs[s]->nodeCount())
      throw InvalidInput("creaseScore: shape " + std::to_string(s) + " has " + std::to_string(labels[s].size()) +
                         " labels for " + (graphs[s] ? std::to_string(graphs[s]->nodeCount()) : std::string("no")) +
                         " triangles");
    for (const DualEdge& e : graphs[s]->edges)
      if (labels[s][e.a] != labels[s][e.b]) {
        length += e.length;
        if (!e.convex) bend += e.length * e.bend;
      }
  }
  return length > 0 ? bend / length : 0.0;
}

RefineResult refine(const std::vector<RefineShape>& shapes, const std::vector<Eigen::VectorXi>& initialLabels,
                    const CommonOptions& common, const RefineOptions& options,
                    const std::function<double(const std::vector<Eigen::VectorXi>&)>& scorer) {
  validateCommonOptions(common, 1, "refine");
  validateOptions(options);
  validateShapes(shapes, options);
  if (initialLabels.size() != shapes.size())
    throw InvalidInput("refine: " + std::to_string(initialLabels.size()) + " initial labelings for " +
                       std::to_string(shapes.size()) + " shapes");
  const int clusters = common.clusters;
  for (size_t s = 0; s < shapes.size(); ++s)
    if (initialLabels[s].size() != shapes[s].graph->nodeCount())
      throw InvalidInput(shapeName(s) + " has " + std::to_string(initialLabels[s].size()) +
                         " initial labels, its dual graph has " + std::to_string(shapes[s].graph->nodeCount()) +
                         " faces");
  for (size_t s = 0; s < shapes.size(); ++s)
    for (Eigen::Index t = 0; t < initialLabels[s].size(); ++t)
      if (initialLabels[s][t] >= clusters)
        throw InvalidInput(shapeName(s) + ", face " + std::to_string(t) + ": initial label " +
                           std::to_string(initialLabels[s][t]) + " is not below the " + std::to_string(clusters) +
                           " clusters");

  const std::vector<Eigen::MatrixXd> features = refineFeatures(shapes, options);
  const Eigen::Index d = features[0].cols();
  const size_t shapeCount = shapes.size();
  const std::vector<Eigen::VectorXd> area = faceAreas(shapes);
  std::vector<std::vector<WeightedEdge>> edges(shapeCount);
  double totalArea = 0;
  for (size_t s = 0; s < shapeCount; ++s) {
    edges[s] = smoothnessEdges(*shapes[s].graph, options);
    totalArea += area[s].sum();
  }

  // Label context (RefineOptions::contextWeight): with it, the models of the
  // context pass have k - 1 more columns, the weighted proximities to the
  // other clusters (labelContext below).
  const bool useContext = options.contextWeight > 0;
  const Eigen::Index contextColumns = useContext ? clusters - 1 : 0;

  // The faces (of positive area) labeled c, in shape then face order; with a
  // label context q, each row also carries the weighted proximities of its
  // face to every other cluster.
  auto gatherCluster = [&](const std::vector<Eigen::VectorXi>& labels, int c, Eigen::Index count,
                           const std::vector<Eigen::MatrixXd>& q = {}) {
    ClusterRows rows{Eigen::MatrixXd(count, d + (q.empty() ? 0 : contextColumns)), Eigen::VectorXd(count)};
    Eigen::Index row = 0;
    for (size_t s = 0; s < shapeCount; ++s)
      for (Eigen::Index t = 0; t < labels[s].size(); ++t) {
        const double a = area[s][t];
        if (labels[s][t] == c && a > 0) {
          rows.X.row(row).head(d) = features[s].row(t);
          if (!q.empty()) {
            Eigen::Index col = d;
            for (int c2 = 0; c2 < clusters; ++c2)
              if (c2 != c) rows.X(row, col++) = options.contextWeight * q[s](t, c2);
          }
          rows.w[row] = a;
          ++row;
        }
      }
    return rows;
  };

  // Per shape (row), the area-weighted mean feature of cluster c's faces there
  // (zero where the shape has none).
  auto clusterShapeMeans = [&](const std::vector<Eigen::VectorXi>& labels, int c) {
    Eigen::MatrixXd mean = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(shapeCount), d);
    for (size_t s = 0; s < shapeCount; ++s) {
      double w = 0;
      for (Eigen::Index t = 0; t < labels[s].size(); ++t)
        if (labels[s][t] == c && area[s][t] > 0) {
          mean.row(static_cast<Eigen::Index>(s)) += area[s][t] * features[s].row(t);
          w += area[s][t];
        }
      if (w > 0) mean.row(static_cast<Eigen::Index>(s)) /= w;
    }
    return mean;
  };

  // Label context (RefineOptions::contextWeight): per shape, #T x clusters
  // proximities exp(-g / sigma) to the nearest face of each cluster, by a
  // multi-source Dijkstra over the dual graph's centroid distances, cut off
  // at 6 sigma (proximity 0 beyond, and for a cluster absent from the shape).
  // Per shape, the centroid distance across each dual edge (the Dijkstra's
  // steps), computed once.
  std::vector<Eigen::VectorXd> centroidStep(useContext ? shapeCount : 0);
  tbb::parallel_for(size_t(0), centroidStep.size(), [&](size_t s) { centroidStep[s] = centroidDistances(*shapes[s].graph); });
  auto labelContext = [&](const std::vector<Eigen::VectorXi>& labels) {
    if (!useContext) return std::vector<Eigen::MatrixXd>{};
    std::vector<Eigen::MatrixXd> q(shapeCount);
    tbb::parallel_for(size_t(0), shapeCount, [&](size_t s) {
      const DualGraph& g = *shapes[s].graph;
      const Eigen::VectorXd& step = centroidStep[s];
      const Eigen::Index n = g.nodeCount();
      const double sigma = options.contextScale * std::sqrt(std::max(g.area.cwiseMax(0.0).sum(), 1e-300));
      const double cutoff = 6 * sigma;
      q[s] = Eigen::MatrixXd::Zero(n, clusters);
      std::vector<double> dist(static_cast<size_t>(n));
      using Item = std::pair<double, int>;
      for (int c = 0; c < clusters; ++c) {
        std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
        std::fill(dist.begin(), dist.end(), std::numeric_limits<double>::infinity());
        for (Eigen::Index t = 0; t < n; ++t)
          if (labels[s][t] == c) dist[t] = 0, heap.push({0.0, static_cast<int>(t)});
        while (!heap.empty()) {
          const auto [dt, t] = heap.top();
          heap.pop();
          if (dt > dist[t]) continue;
          for (int i = g.offset[t]; i < g.offset[t + 1]; ++i) {
            const int u = g.neighbor[i];
            const double du = dt + step[g.edgeOf[i]];
            if (du < dist[u] && du <= cutoff) dist[u] = du, heap.push({du, u});
          }
        }
        for (Eigen::Index t = 0; t < n; ++t)
          if (std::isfinite(dist[t])) q[s](t, c) = std::exp(-dist[t] / sigma);
      }
    });
    return q;
  };
  // The input of cluster c's model on shape s: the features, then the
  // weighted proximities to every other cluster.
  auto modelInput = [&](size_t s, int c, const std::vector<Eigen::MatrixXd>& q) {
    Eigen::MatrixXd X(features[s].rows(), d + contextColumns);
    X.leftCols(d) = features[s];
    Eigen::Index col = d;
    for (int c2 = 0; c2 < clusters; ++c2)
      if (c2 != c) X.col(col++) = options.contextWeight * q[s].col(c2);
    return X;
  };
  // log p(f | c) of model m (cluster c) on shape s, with context q or without (empty).
  auto modelLogDensity = [&](const GaussianMixture& m, size_t s, int c, const std::vector<Eigen::MatrixXd>& q) {
    return q.empty() ? m.logDensity(features[s]) : m.logDensity(modelInput(s, c, q));
  };
  Eigen::VectorXd contextFloor;
  if (useContext) {
    contextFloor = Eigen::VectorXd::Zero(d + contextColumns);
    contextFloor.tail(contextColumns).setConstant(std::pow(options.contextFloor * options.contextWeight, 2));
  }

  // Split-and-merge candidates from a pass's last models, best first: pairs by
  // the overlap of their posteriors (Ueda et al. 2000: P_a . P_b / |P_a| |P_b|
  // over the faces, area weighted), each with the other cluster whose
  // two-Gaussian fit gains the most log-likelihood over its one-Gaussian fit.
  auto rankMoves = [&](const Pass& pass, int round) {
    const int k = static_cast<int>(pass.active.size());
    std::vector<SplitMergeMove> moves;
    if (k < 1) return moves;
    std::vector<Eigen::MatrixXd> gram(shapeCount, Eigen::MatrixXd::Zero(k, k));
    tbb::parallel_for(size_t(0), shapeCount, [&](size_t s) {
      Eigen::MatrixXd P(features[s].rows(), k);
      for (int j = 0; j < k; ++j)
        P.col(j) = modelLogDensity(*pass.models[j], s, pass.active[j], pass.context).array() + pass.logPrior[j];
      for (Eigen::Index t = 0; t < P.rows(); ++t) {
        const double mx = P.row(t).maxCoeff();
        P.row(t) = (P.row(t).array() - mx).exp();
        P.row(t) /= P.row(t).sum();
      }
      gram[s] = P.transpose() * area[s].asDiagonal() * P;
    });
    Eigen::MatrixXd G = Eigen::MatrixXd::Zero(k, k);
    for (const auto& g : gram) G += g;
    std::vector<double> gain(k, -std::numeric_limits<double>::infinity());
    std::vector<std::optional<GaussianMixture>> two(k);
    std::vector<Eigen::MatrixXd> offset(k);  // per cluster, shape x d
    tbb::parallel_for(0, k, [&](int j) {
      Eigen::Index count = 0;
      for (size_t s = 0; s < shapeCount; ++s)
        for (Eigen::Index t = 0; t < pass.labels[s].size(); ++t)
          if (pass.labels[s][t] == pass.active[j] && area[s][t] > 0) ++count;
      if (count < 4) return;
      ClusterRows rows = gatherCluster(pass.labels, pass.active[j], count);
      // Each shape's own mean of the cluster removed: the split follows
      // what varies inside the shapes, not what tells them apart.
      offset[j] = clusterShapeMeans(pass.labels, pass.active[j]);
      Eigen::Index row = 0;
      for (size_t s = 0; s < shapeCount; ++s)
        for (Eigen::Index t = 0; t < pass.labels[s].size(); ++t)
          if (pass.labels[s][t] == pass.active[j] && area[s][t] > 0) rows.X.row(row++) -= offset[j].row(s);
      GmmOptions g = options.gmm;
      g.seed = random::deriveSeed(random::deriveSeed(common.seed, random::salt::kSplitFit + static_cast<std::uint64_t>(round)),
                                  static_cast<std::uint64_t>(pass.active[j]));
      g.components = 1;
      const GaussianMixture one = GaussianMixture::fit(rows.X, rows.w, g);
      g.components = 2;
      two[j] = GaussianMixture::fit(rows.X, rows.w, g);
      if (two[j]->components() == 2) gain[j] = two[j]->logLikelihood() - one.logLikelihood();
    });
    // Per split cluster, once: which of its two Gaussians each face is nearer
    // (several moves often split the same cluster).
    std::vector<std::vector<Eigen::VectorXi>> componentOf(k);
    auto splitOf = [&](SplitMergeMove& move, int split) {
      move.split = pass.active[split];
      if (componentOf[split].empty()) {
        componentOf[split].resize(shapeCount);
        tbb::parallel_for(size_t(0), shapeCount, [&](size_t s) {
          const Eigen::MatrixXd r = two[split]->componentLogDensity(features[s].rowwise() - offset[split].row(s));
          componentOf[split][s] = (r.col(1).array() > r.col(0).array()).cast<int>();
        });
      }
      move.component = componentOf[split];
    };
    // A cluster that lost all its faces: first, splits into its free id.
    int freeId = -1;
    for (int c = 0; c < clusters && freeId < 0; ++c)
      if (std::find(pass.active.begin(), pass.active.end(), c) == pass.active.end()) freeId = c;
    if (freeId >= 0) {
      std::vector<int> order;
      for (int j = 0; j < k; ++j)
        if (std::isfinite(gain[j])) order.push_back(j);
      std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return gain[x] > gain[y]; });
      for (int j : order) {
        if (static_cast<int>(moves.size()) >= options.splitMergeCandidates) return moves;
        SplitMergeMove move;
        move.into = -1;
        move.from = freeId;
        splitOf(move, j);
        moves.push_back(std::move(move));
      }
    }
    std::vector<std::pair<double, std::pair<int, int>>> pairs;
    for (int a = 0; a < k; ++a)
      for (int b = a + 1; b < k; ++b)
        if (G(a, a) > 0 && G(b, b) > 0) pairs.push_back({-G(a, b) / std::sqrt(G(a, a) * G(b, b)), {a, b}});
    std::sort(pairs.begin(), pairs.end());
    for (const auto& [overlap, ab] : pairs) {
      int split = -1;
      for (int j = 0; j < k; ++j)
        if (j != ab.first && j != ab.second && std::isfinite(gain[j]) && (split < 0 || gain[j] > gain[split])) split = j;
      if (split < 0) continue;
      SplitMergeMove move;
      // The bigger of the pair keeps its id.
      const bool firstBigger = G(ab.first, ab.first) >= G(ab.second, ab.second);
      move.into = pass.active[firstBigger ? ab.first : ab.second];
      move.from = pass.active[firstBigger ? ab.second : ab.first];
      splitOf(move, split);
      moves.push_back(std::move(move));
      if (static_cast<int>(moves.size()) >= options.splitMergeCandidates) break;
    }
    // The refills may have filled the list before the first pair was added.
    if (static_cast<int>(moves.size()) > options.splitMergeCandidates) moves.resize(options.splitMergeCandidates);
    return moves;
  };
  auto applyMove = [&](const std::vector<Eigen::VectorXi>& labels, const SplitMergeMove& m) {
    std::vector<Eigen::VectorXi> out = labels;
    for (size_t s = 0; s < shapeCount; ++s)
      for (Eigen::Index t = 0; t < out[s].size(); ++t) {
        if (m.into >= 0 && out[s][t] == m.from) out[s][t] = m.into;
        else if (out[s][t] == m.split && m.component[s][t] == 1) out[s][t] = m.from;
      }
    return out;
  };

  // One pass of the paper's iteration from `start`: fit, label, refit, ...
  // `salt` 0 gives the seeds of the plain method; split-and-merge trials use others.
  auto runPass = [&](std::vector<Eigen::VectorXi> start, int iterations, std::uint64_t salt, bool withContext = false) {
    Pass pass;
    pass.labels = std::move(start);
    const std::uint64_t base = salt == 0 ? common.seed : random::deriveSeed(common.seed, random::salt::kTrialPass + salt);
    std::vector<bool> dropped(clusters, false);
    for (int iteration = 0; iteration < iterations; ++iteration) {
      // 1. One GMM per cluster on its faces (of positive area) across the set,
      //    area weighted (Eq. 4). Rows are gathered in shape then face order.
      std::vector<double> clusterArea(clusters, 0.0);
      std::vector<Eigen::Index> clusterRows(clusters, 0);
      for (size_t s = 0; s < shapeCount; ++s)
        for (Eigen::Index t = 0; t < pass.labels[s].size(); ++t) {
          const int c = pass.labels[s][t];
          const double a = area[s][t];
          if (c >= 0 && a > 0) clusterArea[c] += a, ++clusterRows[c];
        }
      // The label context of this iteration's start (empty outside the context pass).
      std::vector<Eigen::MatrixXd> context = withContext ? labelContext(pass.labels) : std::vector<Eigen::MatrixXd>{};
      std::vector<int> active;  // cluster ids with a model, in increasing order
      for (int c = 0; c < clusters; ++c) {
        if (clusterRows[c] == 0) dropped[c] = true;  // an empty cluster stays dropped
        if (!dropped[c]) active.push_back(c);
      }
      if (active.empty()) throw SolverError("refine: no cluster has a face of positive area");
      const int k = static_cast<int>(active.size());
      std::vector<std::optional<GaussianMixture>> models(k);
      tbb::parallel_for(0, k, [&](int j) {
        const int c = active[j];
        const ClusterRows rows = gatherCluster(pass.labels, c, clusterRows[c], context);
        GmmOptions gmm = options.gmm;
        if (!context.empty()) gmm.columnFloor = contextFloor;
        gmm.seed = random::deriveSeed(random::deriveSeed(base, static_cast<std::uint64_t>(iteration)),
                                      static_cast<std::uint64_t>(c));
        models[j] = GaussianMixture::fit(rows.X, rows.w, gmm);
      });
      Eigen::VectorXd logPrior(k);
      double activeArea = 0;
      for (int j = 0; j < k; ++j) activeArea += clusterArea[active[j]];
      for (int j = 0; j < k; ++j) logPrior[j] = std::log(clusterArea[active[j]] / activeArea);
      std::vector<int> indexOf(clusters, -1);
      for (int j = 0; j < k; ++j) indexOf[active[j]] = j;

      // 2-3. Each shape alone: p(c | v), the data term (Eq. 6), alpha-expansion.
      std::vector<Eigen::VectorXi> next(shapeCount);
      std::vector<double> energy(shapeCount, 0.0), changed(shapeCount, 0.0);
      tbb::parallel_for(size_t(0), shapeCount, [&](size_t s) {
        const Eigen::Index n = features[s].rows();
        Eigen::MatrixXd logPosterior(n, k);
        for (int j = 0; j < k; ++j)
          logPosterior.col(j) = modelLogDensity(*models[j], s, active[j], context).array() + logPrior[j];
        LabelingProblem problem;
        problem.nodes = static_cast<int>(n);
        problem.labels = k;
        problem.dataCost.resize(n, k);
        Eigen::VectorXi from(n);
        for (Eigen::Index t = 0; t < n; ++t) {
          const double mx = logPosterior.row(t).maxCoeff();
          const double lse = mx + std::log((logPosterior.row(t).array() - mx).exp().sum());
          for (int j = 0; j < k; ++j)
            problem.dataCost(t, j) = -std::log(std::exp(logPosterior(t, j) - lse) + options.epsilon);
          const int current = pass.labels[s][t];
          if (current >= 0 && indexOf[current] >= 0) {
            from[t] = indexOf[current];
          } else {  // unlabeled, or in a dropped cluster: start from the most probable
            Eigen::Index best;
            logPosterior.row(t).maxCoeff(&best);
            from[t] = static_cast<int>(best);
          }
        }
        problem.edges = edges[s];
        const AlphaExpansionResult cut = alphaExpansion(problem, from, options.expansion);
        next[s].resize(n);
        double changedArea = 0;
        for (Eigen::Index t = 0; t < n; ++t) {
          next[s][t] = active[cut.labels[t]];
          if (next[s][t] != pass.labels[s][t]) changedArea += std::max(0.0, area[s][t]);
        }
        energy[s] = cut.energy;
        changed[s] = changedArea;
      });

      IterationRecord record;
      double changedArea = 0;
      for (size_t s = 0; s < shapeCount; ++s) record.energy += energy[s], changedArea += changed[s];
      record.changedArea = totalArea > 0 ? changedArea / totalArea : 0.0;
      record.activeClusters = k;
      pass.labels = std::move(next);
      record.accuracy = scorer ? scorer(pass.labels) : std::numeric_limits<double>::quiet_NaN();
      pass.records.push_back(record);
      pass.models = std::move(models);
      pass.active = std::move(active);
      pass.logPrior = std::move(logPrior);
      pass.context = std::move(context);
      if (record.changedArea < options.changedAreaThreshold) break;
    }
    return pass;
  };

  // Per cluster, the shapes where it holds at least 2% of the area (one scan).
  auto shapesWith = [&](const std::vector<Eigen::VectorXi>& labels) {
    std::vector<int> count(clusters, 0);
    std::vector<double> a(clusters);
    for (size_t s = 0; s < shapeCount; ++s) {
      std::fill(a.begin(), a.end(), 0.0);
      double total = 0;
      for (Eigen::Index t = 0; t < labels[s].size(); ++t) {
        const double at = std::max(0.0, area[s][t]);
        total += at;
        if (labels[s][t] >= 0) a[labels[s][t]] += at;
      }
      for (int c = 0; c < clusters; ++c) count[c] += a[c] >= 0.02 * total && a[c] > 0;
    }
    return count;
  };
  // The presence guard's measure: the sum over clusters of min(cap, shapes
  // with the cluster). With cap = the shape count it is the number of
  // (cluster, shape) pairs, which no move may lower, or clusters turn into
  // groups of shapes.
  auto cappedPresence = [&](const std::vector<Eigen::VectorXi>& labels, int cap) {
    int sum = 0;
    for (int n : shapesWith(labels)) sum += std::min(cap, n);
    return sum;
  };

  std::vector<const DualGraph*> graphs(shapeCount);
  for (size_t s = 0; s < shapeCount; ++s) graphs[s] = shapes[s].graph;
  auto crease = [&](const std::vector<Eigen::VectorXi>& labels) { return creaseScore(graphs, labels); };

  Pass current = runPass(initialLabels, common.iterations, 0);
  RefineResult result;
  result.iterations = current.records;
  // Split-and-merge moves (refine.hpp): up to splitMergeRounds rounds; a
  // move merges the two clusters whose posteriors overlap most and splits
  // the cluster a second Gaussian helps most. A move passes if, refined
  // again, it lowers the energy by at least splitMergeMinGain without losing
  // a cluster, and the presence capped at splitMergeMinShare of the shapes
  // (all of them for 0) does not fall; of the passing moves, the one of
  // highest crease score is kept if it beats the current labeling's.
  const int cap = options.splitMergeMinShare > 0
                      ? static_cast<int>(std::ceil(options.splitMergeMinShare * static_cast<double>(shapeCount) - 1e-9))
                      : static_cast<int>(shapeCount);
  for (int round = 0; round < options.splitMergeRounds && options.splitMergeCandidates > 0; ++round) {
    if (current.records.empty()) break;
    const std::vector<SplitMergeMove> moves = rankMoves(current, round);
    const double energyNow = current.records.back().energy;
    const int activeNow = current.records.back().activeClusters;
    const int presenceNow = cappedPresence(current.labels, cap);
    const double required = energyNow - std::max(1e-6, options.splitMergeMinGain) * std::abs(energyNow);
    double bestCrease = crease(current.labels);
    std::optional<Pass> winner;
    const std::uint64_t roundSalt =
        static_cast<std::uint64_t>(round) * 2 * static_cast<std::uint64_t>(options.splitMergeCandidates);
    for (int m = 0; m < static_cast<int>(moves.size()); ++m) {
      Pass trial = runPass(applyMove(current.labels, moves[m]), options.splitMergeIterations,
                           1 + roundSalt + static_cast<std::uint64_t>(m));
      if (trial.records.empty()) continue;
      const IterationRecord& last = trial.records.back();
      if (last.activeClusters < activeNow || cappedPresence(trial.labels, cap) < presenceNow) continue;
      const double trialCrease = crease(trial.labels);
      if (last.energy < required && trialCrease > bestCrease) {
        bestCrease = trialCrease;
        winner = std::move(trial);
      }
    }
    if (!winner) break;
    current = std::move(*winner);
    result.iterations.insert(result.iterations.end(), current.records.begin(), current.records.end());
  }
  // The label-context pass (RefineOptions::contextWeight), from the settled labels.
  if (useContext && !current.records.empty()) {
    current = runPass(current.labels, common.iterations, random::salt::kContextPass, true);
    result.iterations.insert(result.iterations.end(), current.records.begin(), current.records.end());
  }
  result.labels = std::move(current.labels);
  return result;
}

}  // namespace coseg
