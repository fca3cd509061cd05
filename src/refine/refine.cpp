// SPDX-License-Identifier: GPL-3.0-or-later
// refine(): the paper's iteration (section 5: a GMM per cluster, posteriors,
// alpha-expansion per shape, repeat), then the split-and-merge moves
// (split_merge.cpp) and the label-context pass (label_context.cpp). Also the
// features and smoothness edges the iteration works on.
#include "coseg/refine.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <tbb/parallel_for.h>

#include "coseg/spread.hpp"

#include "coseg/errors.hpp"
#include "coseg/random.hpp"
#include "refine/refine_parts.hpp"

namespace coseg {
namespace {

using refine_parts::ClusterModels;
using refine_parts::ClusterRows;
using refine_parts::Context;
using refine_parts::Labels;
using refine_parts::Pass;
using refine_parts::RefineState;

constexpr double kPi = 3.14159265358979323846;
/// The data cost of a fixed face (RefineShape::fixed) in any label but its
/// own: above what cutting all of a face's edges can cost at any omega the
/// options allow in practice, and small enough to keep the sums exact.
constexpr double kFixedCost = 1e9;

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
  if (!(o.refillShare >= 0 && o.refillShare < 1)) throw InvalidInput("RefineOptions.refillShare must be in [0, 1)");
  if (!(o.fixedWeight > 0) || !std::isfinite(o.fixedWeight))
    throw InvalidInput("RefineOptions.fixedWeight must be finite and > 0");
  if (!(o.cueWeight > 0) || !std::isfinite(o.cueWeight) || !(o.cueSmoothing > 0) || !std::isfinite(o.cueSmoothing))
    throw InvalidInput("RefineOptions: cueWeight and cueSmoothing must be finite and > 0");
  if (o.tightnessPrior < 0 || (o.tightnessPrior > 0 && !(o.gmm.regularization > 0)))
    throw InvalidInput("RefineOptions.tightnessPrior is " + std::to_string(o.tightnessPrior) +
                       ", must be >= 0 (and > 0 needs gmm.regularization > 0)");
}

void validateShapes(const std::vector<RefineShape>& shapes, const RefineOptions& o) {
  if (shapes.empty()) throw InvalidInput("refine: no shapes");
  Eigen::Index columns = -1;
  for (size_t s = 0; s < shapes.size(); ++s) {
    const RefineShape& shape = shapes[s];
    if (!shape.graph || !shape.features) throw InvalidInput(shapeName(s) + " has a null graph or features pointer");
    const Eigen::MatrixXd& f = *shape.features;
    // With several processes, a shape's features are on its owner alone
    // (spread.hpp): none elsewhere.
    const bool elsewhere = f.rows() == 0 && shapeSpread().ranks() > 1;
    if (!elsewhere && f.rows() != shape.graph->nodeCount())
      throw InvalidInput(shapeName(s) + " has " + std::to_string(f.rows()) + " feature rows, its dual graph has " +
                         std::to_string(shape.graph->nodeCount()) + " faces");
    const Eigen::Index faces = shape.graph->nodeCount();
    if (!shape.graph->area.allFinite() || (shape.graph->area.array() < 0).any())
      throw InvalidInput(shapeName(s) + ": its dual graph has a face area that is negative or not finite");
    if (shape.fixed && shape.fixed->size() != faces)
      throw InvalidInput(shapeName(s) + " has " + std::to_string(shape.fixed->size()) + " fixed labels, its dual graph has " +
                         std::to_string(faces) + " faces");
    if (shape.cues && shape.cues->rows() != faces)
      throw InvalidInput(shapeName(s) + " has " + std::to_string(shape.cues->rows()) + " rows of cues, its dual graph has " +
                         std::to_string(faces) + " faces");
    if (bool(shape.cues) != bool(shapes[0].cues) || (shape.cues && shape.cues->cols() != shapes[0].cues->cols()))
      throw InvalidInput(shapeName(s) + ": every shape needs the same cue columns");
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

void validateLabels(const std::vector<RefineShape>& shapes, const Labels& initialLabels, int clusters) {
  if (initialLabels.size() != shapes.size())
    throw InvalidInput("refine: " + std::to_string(initialLabels.size()) + " initial labelings for " +
                       std::to_string(shapes.size()) + " shapes");
  for (size_t s = 0; s < shapes.size(); ++s)
    if (initialLabels[s].size() != shapes[s].graph->nodeCount())
      throw InvalidInput(shapeName(s) + " has " + std::to_string(initialLabels[s].size()) +
                         " initial labels, its dual graph has " + std::to_string(shapes[s].graph->nodeCount()) +
                         " faces");
  for (size_t s = 0; s < shapes.size(); ++s)
    for (Eigen::Index t = 0; t < initialLabels[s].size(); ++t) {
      if (initialLabels[s][t] >= clusters)
        throw InvalidInput(shapeName(s) + ", face " + std::to_string(t) + ": initial label " +
                           std::to_string(initialLabels[s][t]) + " is not below the " + std::to_string(clusters) +
                           " clusters");
      if (shapes[s].fixed && (*shapes[s].fixed)[t] >= clusters)
        throw InvalidInput(shapeName(s) + ", face " + std::to_string(t) + ": fixed label " +
                           std::to_string((*shapes[s].fixed)[t]) + " is not below the " + std::to_string(clusters) +
                           " clusters");
    }
}

/// Per shape, per face: the area (negative areas count 0).
std::vector<Eigen::Map<const Eigen::VectorXd>> faceAreas(const std::vector<RefineShape>& shapes) {
  std::vector<Eigen::Map<const Eigen::VectorXd>> out;
  for (const RefineShape& s : shapes) out.emplace_back(s.graph->area.data(), s.graph->area.size());
  return out;
}

/// refineFeatures without the checks. `fixed`, when given, is a solved
/// set's scaling (SetModel::scaling), used in place of the one `shapes`
/// give; the scaling used goes to `used`. With the shapes spread over
/// processes (`owners` of `spread`), each shape's sums and standardized
/// features are computed on its owner, and the features are kept there
/// alone (empty elsewhere); the set's moments are its shapes' sums added in
/// shape order, as one process adds them.
std::vector<Eigen::MatrixXd> standardizedFeatures(const std::vector<RefineShape>& shapes, const RefineOptions& options,
                                                  const FeatureScaling* fixed, FeatureScaling* used,
                                                  const ShapeSpread& spread, const std::vector<int>& owners) {
  const ShareTopic topic("feature moments");
  const Eigen::Index d = shapes[0].features->cols();
  double totalArea = 0;
  for (const RefineShape& s : shapes) totalArea += s.graph->area.cwiseMax(0.0).sum();
  const bool uniform = !(totalArea > 0);  // no area at all: every face weighs 1
  const std::vector<Eigen::Map<const Eigen::VectorXd>> area = faceAreas(shapes);
  const size_t n = shapes.size();
  auto weightOf = [&](size_t i) -> Eigen::VectorXd {
    return uniform ? Eigen::VectorXd::Ones(shapes[i].graph->nodeCount()) : Eigen::VectorXd(area[i]);
  };
  // Area-weighted mean and variance over the set (two passes, each shape's
  // sum added in shape order).
  std::vector<Eigen::RowVectorXd> part(n);
  std::vector<double> weight(n, 0.0);
  auto putPart = [&](size_t i, std::string& out) {
    bytes::putMatrix(out, part[i]);
    bytes::put<double>(out, weight[i]);
  };
  auto getPart = [&](size_t i, bytes::Reader& in) {
    part[i] = in.getMatrix<Eigen::RowVectorXd>();
    weight[i] = in.get<double>();
  };
  runOwned(
      spread, owners,
      [&](size_t i) {
        const Eigen::VectorXd w = weightOf(i);
        part[i] = w.transpose() * *shapes[i].features;
        weight[i] = w.sum();
      },
      putPart, getPart);
  Eigen::RowVectorXd mean = Eigen::RowVectorXd::Zero(d);
  double weightSum = 0;
  for (size_t i = 0; i < n; ++i) mean += part[i], weightSum += weight[i];
  mean /= weightSum;
  runOwned(
      spread, owners,
      [&](size_t i) {
        const Eigen::VectorXd w = weightOf(i);
        part[i] = w.transpose() * (shapes[i].features->rowwise() - mean).array().square().matrix();
      },
      putPart, getPart);
  Eigen::RowVectorXd variance = Eigen::RowVectorXd::Zero(d);
  for (size_t i = 0; i < n; ++i) variance += part[i];
  variance /= weightSum;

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
  // The columns that carry nothing (weight 0, or constant over the set) are
  // left out; RefineOptions::tightnessPrior stands for what they gave the models.
  std::vector<Eigen::Index> kept;
  if (fixed) {
    kept = fixed->kept;
  } else {
    for (Eigen::Index c = 0; c < d; ++c)
      if (scale[c] != 0) kept.push_back(c);
    if (kept.empty()) kept.push_back(0);  // keep the shapes' matrices non-empty
  }
  // Each shape to its own mean and standard deviation (columns constant on
  // the shape only centred), then the set-wide kind weights; on its owner.
  std::vector<Eigen::MatrixXd> out(n, Eigen::MatrixXd(0, static_cast<Eigen::Index>(kept.size())));
  tbb::parallel_for(size_t(0), n, [&](size_t i) {
    if (owners[i] != spread.rank()) return;
    const Eigen::MatrixXd& f = *shapes[i].features;
    const Eigen::VectorXd w = weightOf(i);
    const double wsum = w.sum();
    const Eigen::RowVectorXd m = (w.transpose() * f) / wsum;
    const Eigen::RowVectorXd v = (w.transpose() * (f.rowwise() - m).array().square().matrix()) / wsum;
    Eigen::RowVectorXd own(d);
    for (Eigen::Index c = 0; c < d; ++c) {
      const double sd = std::sqrt(v[c]);
      // scale x the set's sd (about the kind weight), or a solved set's.
      const double wc = fixed ? fixed->weight[c] : scale[c] * std::sqrt(variance[c]);
      own[c] = wc == 0 ? 0.0 : (sd > 1e-12 * std::max(1.0, std::abs(m[c])) ? wc / sd : 0.0);
    }
    out[i] = ((f.rowwise() - m).array().rowwise() * own.array()).matrix();
    if (static_cast<Eigen::Index>(kept.size()) < d) out[i] = out[i](Eigen::all, kept).eval();
  });
  if (used) {
    used->kept = kept;
    used->weight.resize(d);
    for (Eigen::Index c = 0; c < d; ++c) used->weight[c] = fixed ? fixed->weight[c] : scale[c] * std::sqrt(variance[c]);
  }
  return out;
}

/// smoothnessEdges without the checks.
std::vector<WeightedEdge> edgeWeights(const DualGraph& graph, const RefineOptions& options) {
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

}  // namespace

namespace refine_parts {

/// Per cue column, ln P(category | cluster) of the `active` clusters from
/// `labels` (area weighted, fixed faces RefineOptions::fixedWeight times),
/// smoothed by RefineOptions::cueSmoothing.
std::vector<Eigen::MatrixXd> cueTables(const RefineState& state, const Labels& labels, const std::vector<int>& active) {
  std::vector<Eigen::MatrixXd> out;
  const int k = static_cast<int>(active.size());
  std::vector<int> indexOf(static_cast<size_t>(state.clusters), -1);
  for (int j = 0; j < k; ++j) indexOf[static_cast<size_t>(active[j])] = j;
  for (size_t r = 0; r < state.cueCategories.size(); ++r) {
    const int m = state.cueCategories[r];
    Eigen::MatrixXd w = Eigen::MatrixXd::Zero(k, m);
    for (size_t s = 0; s < state.shapeCount; ++s)
      for (Eigen::Index t = 0; t < labels[s].size(); ++t) {
        const int c = labels[s][t], z = (*state.cues[s])(t, static_cast<Eigen::Index>(r));
        if (c < 0 || z < 0 || indexOf[static_cast<size_t>(c)] < 0) continue;
        const bool fixed = state.fixed[s] && (*state.fixed[s])[t] >= 0;
        w(indexOf[static_cast<size_t>(c)], z) += state.area[s][t] * (fixed ? state.options.fixedWeight : 1.0);
      }
    for (int j = 0; j < k; ++j) {
      const double total = w.row(j).sum();
      const double spread = total > 0 ? state.options.cueSmoothing * total / m : 1.0;
      w.row(j) = ((w.row(j).array() + spread) / (w.row(j).sum() + spread * m)).log().matrix();
    }
    out.push_back(std::move(w));
  }
  return out;
}

std::vector<ClusterRows> gatherSamples(const RefineState& state, const Labels& labels, const std::vector<int>& clusterOf,
                                       const std::vector<GmmOptions>& options, Eigen::Index columns, bool fixedWeighs,
                                       const RowsOf& rowsOf) {
  const ShareTopic topic("samples");
  const size_t fits = clusterOf.size(), n = state.shapeCount;
  auto member = [&](size_t j, size_t s, Eigen::Index t) { return labels[s][t] == clusterOf[j] && state.area[s][t] > 0; };
  // Per fit: the weights in shape then face order, where each shape's
  // faces begin, and the samples chosen from them.
  std::vector<std::vector<Eigen::Index>> start(fits, std::vector<Eigen::Index>(n + 1, 0));
  std::vector<GaussianMixture::Samples> chosen(fits);
  tbb::parallel_for(size_t(0), fits, [&](size_t j) {
    size_t members = 0;
    for (size_t s = 0; s < n; ++s)
      for (Eigen::Index t = 0; t < labels[s].size(); ++t) members += member(j, s, t);
    std::vector<double> w;
    w.reserve(members);
    for (size_t s = 0; s < n; ++s) {
      start[j][s] = static_cast<Eigen::Index>(w.size());
      for (Eigen::Index t = 0; t < labels[s].size(); ++t)
        if (member(j, s, t)) {
          const bool fixed = fixedWeighs && state.fixed[s] && (*state.fixed[s])[t] >= 0;
          w.push_back(fixed ? state.area[s][t] * state.options.fixedWeight : state.area[s][t]);
        }
    }
    start[j][n] = static_cast<Eigen::Index>(w.size());
    chosen[j] = GaussianMixture::chooseSamples(Eigen::Map<const Eigen::VectorXd>(w.data(), static_cast<Eigen::Index>(w.size())),
                                               options[j]);
  });
  // Fit j's rows go to the process that fits it alone (itemOwners).
  const int rank = state.spread->rank();
  const std::vector<int> fitter = itemOwners(static_cast<int>(fits), state.spread->ranks());
  std::vector<ClusterRows> out(fits);
  for (size_t j = 0; j < fits; ++j)
    out[j] = ClusterRows{Eigen::MatrixXd(fitter[j] == rank ? static_cast<Eigen::Index>(chosen[j].rows.size()) : 0, columns),
                         chosen[j].weights};
  // The samples of shape s for fit j: [first, last) of chosen[j].rows.
  auto range = [&](size_t j, size_t s) {
    const auto& rows = chosen[j].rows;
    const auto first = std::lower_bound(rows.begin(), rows.end(), start[j][s]) - rows.begin();
    const auto last = std::lower_bound(rows.begin(), rows.end(), start[j][s + 1]) - rows.begin();
    return std::make_pair(static_cast<Eigen::Index>(first), static_cast<Eigen::Index>(last));
  };
  // Item j * n + s: shape s's rows of fit j, made by the shape's owner.
  std::vector<std::string> items(fits * n);
  tbb::parallel_for(size_t(0), n, [&](size_t s) {
    if (state.owners[s] != rank) return;
    for (size_t j = 0; j < fits; ++j) {
      const auto [first, last] = range(j, s);
      std::vector<Eigen::Index> faces;
      Eigen::Index index = start[j][s], next = first;
      for (Eigen::Index t = 0; t < labels[s].size() && next < last; ++t)
        if (member(j, s, t) && index++ == chosen[j].rows[static_cast<size_t>(next)]) faces.push_back(t), ++next;
      if (fitter[j] == rank) {
        rowsOf(static_cast<int>(j), s, faces, out[j].X.middleRows(first, last - first));
      } else {
        Eigen::MatrixXd rows(last - first, columns);
        rowsOf(static_cast<int>(j), s, faces, rows);
        bytes::putMatrix(items[j * n + s], rows);
      }
    }
  });
  if (state.spread->ranks() == 1) return out;
  deliverToItemOwners(*state.spread, state.owners, static_cast<int>(fits), items);
  for (size_t j = 0; j < fits; ++j)
    for (size_t s = 0; s < n; ++s)
      if (fitter[j] == rank && state.owners[s] != rank) {
        const auto [first, last] = range(j, s);
        bytes::Reader in(items[j * n + s]);
        out[j].X.middleRows(first, last - first) = in.getMatrix<Eigen::MatrixXd>();
      }
  return out;
}

ClusterModels fitClusterModels(const RefineState& state, const Labels& labels, const Context& context,
                               std::uint64_t base, int iteration, std::vector<bool>& dropped) {
  const int clusters = state.clusters;
  std::vector<double> clusterArea(clusters, 0.0);
  std::vector<Eigen::Index> clusterRows(clusters, 0);
  for (size_t s = 0; s < state.shapeCount; ++s)
    for (Eigen::Index t = 0; t < labels[s].size(); ++t) {
      const int c = labels[s][t];
      const double a = state.area[s][t];
      if (c >= 0 && a > 0) clusterArea[c] += a, ++clusterRows[c];
    }
  ClusterModels out;
  for (int c = 0; c < clusters; ++c) {
    if (clusterRows[c] == 0) dropped[c] = true;
    if (!dropped[c]) out.active.push_back(c);
  }
  if (out.active.empty()) throw SolverError("refine: no cluster has a face of positive area");
  const int k = static_cast<int>(out.active.size());
  out.models.resize(k);
  std::vector<GmmOptions> options(k, state.options.gmm);
  for (int j = 0; j < k; ++j) {
    GmmOptions& gmm = options[j];
    gmm.tightnessColumns = state.options.tightnessPrior;
    if (!context.empty()) gmm.columnFloor = state.context.floor;
    gmm.seed = random::deriveSeed(random::deriveSeed(base, static_cast<std::uint64_t>(iteration)),
                                  static_cast<std::uint64_t>(out.active[j]));
  }
  const Eigen::Index columns = state.d + (context.empty() ? 0 : state.context.columns);
  const std::vector<ClusterRows> samples = refine_parts::gatherSamples(
      state, labels, out.active, options, columns, true,
      [&](int j, size_t s, const std::vector<Eigen::Index>& faces, Eigen::Ref<Eigen::MatrixXd> rows) {
        refine_parts::clusterRowsOf(state, s, out.active[j], faces, context, rows);
      });
  // Each cluster's model is fitted by one process (spread.hpp).
  const ShareTopic topic("cluster models");
  runOwned(
      *state.spread, itemOwners(k, state.spread->ranks()),
      [&](size_t j) { out.models[j] = GaussianMixture::fitSamples(samples[j].X, samples[j].w, options[j]); },
      [&](size_t j, std::string& bytes) { out.models[j].appendBytes(bytes); },
      [&](size_t j, bytes::Reader& in) { out.models[j] = GaussianMixture::readBytes(in); });
  out.cueLog = cueTables(state, labels, out.active);
  double activeArea = 0;
  for (int j = 0; j < k; ++j) activeArea += clusterArea[out.active[j]];
  out.logPrior.resize(k);
  for (int j = 0; j < k; ++j) out.logPrior[j] = std::log(clusterArea[out.active[j]] / activeArea);
  return out;
}

LabelingProblem shapeProblem(const RefineState& state, size_t s, const Eigen::VectorXi& current,
                             const ClusterModels& cm, const std::vector<int>& indexOf, const Context& context,
                             Eigen::VectorXi& from) {
  const int k = static_cast<int>(cm.active.size());
  const Eigen::Index n = state.features[s].rows();
  Eigen::MatrixXd logPosterior(n, k);
  for (int j = 0; j < k; ++j)
    logPosterior.col(j) =
        refine_parts::modelLogDensity(state, cm.models[j], s, cm.active[j], context).array() + cm.logPrior[j];
  for (size_t r = 0; r < cm.cueLog.size(); ++r)
    for (Eigen::Index t = 0; t < n; ++t) {
      const int z = (*state.cues[s])(t, static_cast<Eigen::Index>(r));
      if (z >= 0) logPosterior.row(t) += state.options.cueWeight * cm.cueLog[r].col(z).transpose();
    }
  LabelingProblem problem;
  problem.nodes = static_cast<int>(n);
  problem.labels = k;
  problem.dataCost.resize(n, k);
  from.resize(n);
  const Eigen::VectorXi* fixed = state.fixed[s];
  for (Eigen::Index t = 0; t < n; ++t) {
    // A fixed face costs nothing in its label and more than any cut
    // elsewhere (kFixedCost), so that the expansion never moves it.
    if (fixed && (*fixed)[t] >= 0 && indexOf[(*fixed)[t]] >= 0) {
      problem.dataCost.row(t).setConstant(kFixedCost);
      from[t] = indexOf[(*fixed)[t]];
      problem.dataCost(t, from[t]) = 0;
      continue;
    }
    const double mx = logPosterior.row(t).maxCoeff();
    const double lse = mx + std::log((logPosterior.row(t).array() - mx).exp().sum());
    for (int j = 0; j < k; ++j)
      problem.dataCost(t, j) = -std::log(std::exp(logPosterior(t, j) - lse) + state.options.epsilon);
    const int label = current[t];
    if (label >= 0 && indexOf[label] >= 0) {
      from[t] = indexOf[label];
    } else {  // unlabeled, or in a dropped cluster: start from the most probable
      Eigen::Index best;
      logPosterior.row(t).maxCoeff(&best);
      from[t] = static_cast<int>(best);
    }
  }
  problem.edges = state.edges[s];
  return problem;
}

ShapeLabels relabelShape(const RefineState& state, size_t s, const Eigen::VectorXi& current,
                         const ClusterModels& cm, const std::vector<int>& indexOf, const Context& context) {
  const Eigen::Index n = state.features[s].rows();
  Eigen::VectorXi from;
  const LabelingProblem problem = shapeProblem(state, s, current, cm, indexOf, context, from);
  const AlphaExpansionResult cut = alphaExpansion(problem, from, state.options.expansion);
  ShapeLabels out;
  out.labels.resize(n);
  for (Eigen::Index t = 0; t < n; ++t) {
    out.labels[t] = cm.active[cut.labels[t]];
    if (out.labels[t] != current[t]) out.changedArea += std::max(0.0, state.area[s][t]);
  }
  out.energy = cut.energy;
  return out;
}

void validateInputs(const std::vector<RefineShape>& shapes, const RefineOptions& options) {
  validateOptions(options);
  validateShapes(shapes, options);
}

RefineState::RefineState(const std::vector<RefineShape>& shapes, const CommonOptions& common,
                         const RefineOptions& options, const Scorer& scorer, const FeatureScaling* fixed,
                         bool local)
    : options(options), scorer(scorer), clusters(common.clusters), seed(common.seed), shapeCount(shapes.size()) {
  spread = local ? &singleProcess() : &shapeSpread();
  std::vector<std::int64_t> faces;
  for (const RefineShape& s : shapes) faces.push_back(s.graph->nodeCount());
  owners = shapeOwners(faces, spread->ranks());
  for (const RefineShape& s : shapes) {
    graphs.push_back(s.graph), this->fixed.push_back(s.fixed), cues.push_back(s.cues);
    if (!s.cues) continue;
    if (cueCategories.empty()) cueCategories.assign(static_cast<size_t>(s.cues->cols()), 0);
    for (Eigen::Index r = 0; r < s.cues->cols(); ++r)
      if (s.cues->rows() > 0) cueCategories[r] = std::max(cueCategories[r], s.cues->col(r).maxCoeff() + 1);
  }
  features = standardizedFeatures(shapes, options, fixed, &scaling, *spread, owners);
  d = static_cast<Eigen::Index>(scaling.kept.size());
  area = faceAreas(shapes);
  edges.resize(shapeCount);
  for (size_t s = 0; s < shapeCount; ++s) {
    // Only the owner cuts a shape's graph: the others keep no edges.
    if (owns(s)) edges[s] = edgeWeights(*shapes[s].graph, options);
    totalArea += area[s].sum();
  }
  context = contextSetup(*this, options, clusters, d);
}

namespace {

/// A shape's new labels for the processes that hold its old ones
/// (`before`): the faces that changed, as (gap since the last changed
/// face, label) varints, about 2 bytes a changed face; or the whole
/// labeling as runs of one label (bytes::putRuns), where that takes fewer.
/// After the first passes few faces change.
void putLabelChanges(std::string& out, const Eigen::VectorXi& before, const Eigen::VectorXi& after) {
  std::string whole, changes;
  bytes::putRuns(whole, after);
  if (before.size() == after.size()) {
    std::vector<std::pair<Eigen::Index, int>> changed;
    for (Eigen::Index t = 0; t < after.size(); ++t)
      if (after[t] != before[t]) changed.emplace_back(t, after[t]);
    bytes::putVarint(changes, changed.size());
    Eigen::Index last = -1;
    for (const auto& [t, label] : changed) {
      bytes::putVarint(changes, static_cast<std::uint64_t>(t - last - 1));
      bytes::putVarint(changes, static_cast<std::uint64_t>(label + 1));
      last = t;
    }
  }
  const bool useWhole = changes.empty() || whole.size() <= changes.size();
  bytes::put<std::uint8_t>(out, useWhole ? 1 : 0);
  out += useWhole ? whole : changes;
}

Eigen::VectorXi getLabelChanges(bytes::Reader& in, const Eigen::VectorXi& before) {
  if (in.get<std::uint8_t>() != 0) return in.getRuns();
  Eigen::VectorXi after = before;
  const std::uint64_t count = in.getVarint();
  Eigen::Index t = -1;
  for (std::uint64_t i = 0; i < count; ++i) {
    t += static_cast<Eigen::Index>(in.getVarint()) + 1;
    const int label = static_cast<int>(in.getVarint()) - 1;
    if (t >= after.size()) throw InvalidInput("shared labels: a changed face past the shape's end");
    after[t] = label;
  }
  return after;
}

}  // namespace

Pass runPass(const RefineState& state, Labels start, int iterations, std::uint64_t salt, bool withContext) {
  Pass pass;
  pass.labels = std::move(start);
  const std::uint64_t base = salt == 0 ? state.seed : random::deriveSeed(state.seed, random::salt::kTrialPass + salt);
  std::vector<bool> dropped(state.clusters, false);
  for (int iteration = 0; iteration < iterations; ++iteration) {
    throwIfCancelled(state.cancel);
    // The label context of this iteration's start (empty outside the context
    // pass); the last iteration's goes first, so that one is held at a time.
    pass.context = Context{};
    Context context = withContext ? labelContext(state, pass.labels) : Context{};
    ClusterModels models = fitClusterModels(state, pass.labels, context, base, iteration, dropped);
    std::vector<int> indexOf(state.clusters, -1);
    for (size_t j = 0; j < models.active.size(); ++j) indexOf[models.active[j]] = static_cast<int>(j);

    std::vector<ShapeLabels> next(state.shapeCount);
    // Each shape's graph cut on its owner (spread.hpp).
    const ShareTopic topic("labels");
    runOwned(
        *state.spread, state.owners,
        [&](size_t s) {
          throwIfCancelled(state.cancel);
          next[s] = relabelShape(state, s, pass.labels[s], models, indexOf, context);
        },
        [&](size_t s, std::string& out) {
          putLabelChanges(out, pass.labels[s], next[s].labels);
          bytes::put<double>(out, next[s].energy);
          bytes::put<double>(out, next[s].changedArea);
        },
        [&](size_t s, bytes::Reader& in) {
          next[s].labels = getLabelChanges(in, pass.labels[s]);
          next[s].energy = in.get<double>();
          next[s].changedArea = in.get<double>();
        });
    IterationRecord record;
    double changedArea = 0;
    for (size_t s = 0; s < state.shapeCount; ++s) record.energy += next[s].energy, changedArea += next[s].changedArea;
    record.changedArea = state.totalArea > 0 ? changedArea / state.totalArea : 0.0;
    record.activeClusters = static_cast<int>(models.active.size());
    for (size_t s = 0; s < state.shapeCount; ++s) pass.labels[s] = std::move(next[s].labels);
    record.accuracy = state.scorer ? state.scorer(pass.labels) : std::numeric_limits<double>::quiet_NaN();
    pass.records.push_back(record);
    pass.last = std::move(models);
    pass.context = std::move(context);
    if (record.changedArea < state.options.changedAreaThreshold) break;
  }
  return pass;
}

}  // namespace refine_parts

std::vector<Eigen::MatrixXd> refineFeatures(const std::vector<RefineShape>& shapes, const RefineOptions& options) {
  validateOptions(options);
  validateShapes(shapes, options);
  return standardizedFeatures(shapes, options, nullptr, nullptr, singleProcess(),
                              std::vector<int>(shapes.size(), 0));
}

std::vector<WeightedEdge> smoothnessEdges(const DualGraph& graph, const RefineOptions& options) {
  validateOptions(options);
  return edgeWeights(graph, options);
}

RefineResult refine(const std::vector<RefineShape>& shapes, const std::vector<Eigen::VectorXi>& initialLabels,
                    const CommonOptions& common, const RefineOptions& options,
                    const std::function<double(const std::vector<Eigen::VectorXi>&)>& scorer,
                    const CancelFlag* cancel) {
  validateCommonOptions(common, 1, "refine");
  validateOptions(options);
  validateShapes(shapes, options);
  validateLabels(shapes, initialLabels, common.clusters);
  RefineState state(shapes, common, options, scorer);
  state.cancel = cancel;

  Pass current = refine_parts::runPass(state, initialLabels, common.iterations, 0, false);
  RefineResult result;
  result.iterations = current.records;
  refine_parts::runSplitMerge(state, current, result.iterations);
  // The label-context pass (RefineOptions::contextWeight), from the settled labels.
  if (state.context.enabled && !current.records.empty()) {
    current = refine_parts::runPass(state, current.labels, common.iterations, random::salt::kContextPass, true);
    result.iterations.insert(result.iterations.end(), current.records.begin(), current.records.end());
    // A cluster still lost is refilled with the context (split_merge.cpp).
    refine_parts::runSplitMerge(state, current, result.iterations, true);
  }
  result.labels = std::move(current.labels);
  return result;
}

double refineObjective(const std::vector<RefineShape>& shapes, const std::vector<Eigen::VectorXi>& labels,
                       const CommonOptions& common, const RefineOptions& options) {
  validateCommonOptions(common, 1, "refine objective");
  validateOptions(options);
  validateShapes(shapes, options);
  validateLabels(shapes, labels, common.clusters);
  for (size_t s = 0; s < labels.size(); ++s)
    if (labels[s].size() > 0 && labels[s].minCoeff() < 0)
      throw InvalidInput("refine objective: shape " + std::to_string(s) + " has an unlabeled face");
  RefineState state(shapes, common, options, {});
  const Context context = state.context.enabled ? refine_parts::labelContext(state, labels) : Context{};
  std::vector<bool> dropped(state.clusters, false);
  const ClusterModels models = refine_parts::fitClusterModels(state, labels, context, state.seed, 0, dropped);
  std::vector<int> indexOf(state.clusters, -1);
  for (size_t j = 0; j < models.active.size(); ++j) indexOf[models.active[j]] = static_cast<int>(j);
  std::vector<double> energy(state.shapeCount, 0.0);
  const ShareTopic topic("objective");
  runOwned(
      *state.spread, state.owners,
      [&](size_t s) {
        Eigen::VectorXi at;
        const LabelingProblem problem = refine_parts::shapeProblem(state, s, labels[s], models, indexOf, context, at);
        energy[s] = labelingEnergy(problem, at);
      },
      [&](size_t s, std::string& out) { bytes::put<double>(out, energy[s]); },
      [&](size_t s, bytes::Reader& in) { energy[s] = in.get<double>(); });
  double total = 0;
  for (double e : energy) total += e;
  return total;
}

}  // namespace coseg
