// SPDX-License-Identifier: GPL-3.0-or-later
// A solved set's model (fitSetModel) and labeling a new shape with it
// (labelWithModel): the refinement's cluster models, kept for shapes that
// were not in the set.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include <tbb/parallel_for.h>

#include "coseg/spread.hpp"

#include "coseg/errors.hpp"
#include "coseg/random.hpp"
#include "refine/refine_parts.hpp"

namespace coseg {
namespace {

using refine_parts::ClusterModels;
using refine_parts::Context;
using refine_parts::Labels;
using refine_parts::RefineState;

/// Quantile levels of ClusterModel::fitQuantiles: 0, 1/Q, ..., 1.
constexpr int kQuantiles = 64;

/// Area-weighted quantiles of `values` at 0, 1/Q, ..., 1.
std::vector<double> weightedQuantiles(const std::vector<std::pair<double, double>>& valueWeight) {
  std::vector<std::pair<double, double>> sorted = valueWeight;
  std::sort(sorted.begin(), sorted.end());
  double total = 0;
  for (const auto& p : sorted) total += p.second;
  std::vector<double> out(kQuantiles + 1, sorted.empty() ? 0.0 : sorted.front().first);
  if (sorted.empty()) return out;
  double below = 0;
  size_t i = 0;
  for (int q = 0; q <= kQuantiles; ++q) {
    const double level = total * q / kQuantiles;
    while (i + 1 < sorted.size() && below + sorted[i].second < level) below += sorted[i++].second;
    out[q] = sorted[i].first;
  }
  out.back() = sorted.back().first;
  return out;
}

/// The share of a cluster's faces that score below `value`, from its
/// quantiles, interpolated linearly between them; 0 below all, 1 above.
double confidenceOf(const std::vector<double>& quantiles, double value) {
  if (!(value > quantiles.front())) return 0.0;
  if (value >= quantiles.back()) return 1.0;
  const auto it = std::upper_bound(quantiles.begin(), quantiles.end(), value);
  const auto hi = static_cast<size_t>(it - quantiles.begin());
  const double a = quantiles[hi - 1], b = quantiles[hi];
  const double within = b > a ? (value - a) / (b - a) : 0.5;
  return (static_cast<double>(hi - 1) + within) / kQuantiles;
}

/// The model's clusters as the refinement's
/// ClusterModels, with or without the context.
ClusterModels asClusterModels(const SetModel& model, bool withContext) {
  ClusterModels cm;
  cm.logPrior.resize(static_cast<Eigen::Index>(model.models.size()));
  for (size_t j = 0; j < model.models.size(); ++j) {
    cm.active.push_back(model.models[j].label);
    cm.models.push_back(withContext ? model.models[j].withContext : model.models[j].features);
    cm.logPrior[static_cast<Eigen::Index>(j)] = model.models[j].logPrior;
  }
  return cm;
}

/// Per face of shape s: the confidence of its label under the plain models.
Eigen::VectorXd faceConfidence(const RefineState& state, size_t s, const SetModel& model, const Eigen::VectorXi& labels) {
  const Eigen::Index n = labels.size();
  Eigen::VectorXd confidence = Eigen::VectorXd::Zero(n);
  for (const ClusterModel& cm : model.models) {
    const Eigen::VectorXd logp = cm.features.logDensity(state.features[s]);
    for (Eigen::Index t = 0; t < n; ++t)
      if (labels[t] == cm.label) confidence[t] = confidenceOf(cm.fitQuantiles, logp[t]);
  }
  return confidence;
}

double areaMean(const Eigen::VectorXd& value, const Eigen::VectorXd& area) {
  const double total = area.sum();
  return total > 0 ? value.dot(area) / total : (value.size() > 0 ? value.mean() : 0.0);
}

void checkLabels(const std::vector<RefineShape>& shapes, const Labels& labels, int clusters) {
  if (labels.size() != shapes.size())
    throw InvalidInput("fitSetModel: " + std::to_string(labels.size()) + " labelings for " +
                       std::to_string(shapes.size()) + " shapes");
  for (size_t s = 0; s < shapes.size(); ++s) {
    if (labels[s].size() != shapes[s].graph->nodeCount())
      throw InvalidInput("fitSetModel: shape " + std::to_string(s) + " has " + std::to_string(labels[s].size()) +
                         " labels for " + std::to_string(shapes[s].graph->nodeCount()) + " faces");
    if (labels[s].size() > 0 && (labels[s].minCoeff() < -1 || labels[s].maxCoeff() >= clusters))
      throw InvalidInput("fitSetModel: shape " + std::to_string(s) + " has a label outside [-1, " +
                         std::to_string(clusters) + ")");
  }
}

}  // namespace

SetModel fitSetModel(const std::vector<RefineShape>& shapes, const std::vector<Eigen::VectorXi>& labels,
                     const CommonOptions& common, const RefineOptions& options) {
  validateCommonOptions(common, 1, "fitSetModel");
  refine_parts::validateInputs(shapes, options);
  checkLabels(shapes, labels, common.clusters);
  const ShareTopic topic("model");
  RefineState state(shapes, common, options, {});
  const std::uint64_t base = random::deriveSeed(common.seed, random::salt::kSetModel);
  std::vector<bool> dropped(common.clusters, false);
  const ClusterModels plain = refine_parts::fitClusterModels(state, labels, {}, base, 0, dropped);
  ClusterModels context;
  if (state.context.enabled) {
    const Context q = refine_parts::labelContext(state, labels);
    context = refine_parts::fitClusterModels(state, labels, q, base, 1, dropped);
  }
  SetModel model;
  model.clusters = common.clusters;
  model.scaling = state.scaling;
  model.models.resize(plain.active.size());
  for (size_t j = 0; j < plain.active.size(); ++j) {
    ClusterModel& cm = model.models[j];
    cm.label = plain.active[j];
    cm.logPrior = plain.logPrior[static_cast<Eigen::Index>(j)];
    cm.features = plain.models[j];
    if (state.context.enabled) cm.withContext = context.models[j];
  }
  // Each cluster's fit quantiles over the set's faces it holds: per shape,
  // on its owner, log p(f | c) of its faces of positive area in c, in face
  // order (item j * n + s), sent to the process of cluster j alone
  // (itemOwners), which sorts them, over the shapes in order, into the
  // quantiles; those are shared.
  const size_t k = plain.active.size(), n = state.shapeCount;
  const int rank = state.spread->rank();
  const std::vector<int> quantileOwner = itemOwners(static_cast<int>(k), state.spread->ranks());
  std::vector<Eigen::VectorXd> logp(k * n);
  std::vector<std::string> items(k * n);
  tbb::parallel_for(size_t(0), n, [&](size_t s) {
    if (state.owners[s] != rank) return;
    std::vector<std::vector<double>> values(k);
    for (size_t j = 0; j < k; ++j) {
      const Eigen::VectorXd density = model.models[j].features.logDensity(state.features[s]);
      for (Eigen::Index t = 0; t < labels[s].size(); ++t)
        if (labels[s][t] == plain.active[j] && state.area[s][t] > 0) values[j].push_back(density[t]);
    }
    for (size_t j = 0; j < k; ++j) {
      const Eigen::Map<const Eigen::VectorXd> v(values[j].data(), static_cast<Eigen::Index>(values[j].size()));
      if (quantileOwner[j] == rank) logp[j * n + s] = v;
      else bytes::putMatrix(items[j * n + s], v);
    }
  });
  if (state.spread->ranks() > 1) {
    deliverToItemOwners(*state.spread, state.owners, static_cast<int>(k), items);
    for (size_t j = 0; j < k; ++j)
      for (size_t s = 0; s < n; ++s)
        if (quantileOwner[j] == rank && state.owners[s] != rank) {
          bytes::Reader in(items[j * n + s]);
          logp[j * n + s] = in.getMatrix<Eigen::VectorXd>();
        }
  }
  runOwned(
      *state.spread, quantileOwner,
      [&](size_t j) {
        std::vector<std::pair<double, double>> scored;
        for (size_t s = 0; s < n; ++s) {
          Eigen::Index i = 0;
          for (Eigen::Index t = 0; t < labels[s].size(); ++t)
            if (labels[s][t] == plain.active[j] && state.area[s][t] > 0) scored.emplace_back(logp[j * n + s][i++], state.area[s][t]);
        }
        model.models[j].fitQuantiles = weightedQuantiles(scored);
      },
      [&](size_t j, std::string& out) {
        const std::vector<double>& q = model.models[j].fitQuantiles;
        bytes::putMatrix(out, Eigen::Map<const Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(q.size())));
      },
      [&](size_t j, bytes::Reader& in) {
        const Eigen::VectorXd q = in.getMatrix<Eigen::VectorXd>();
        model.models[j].fitQuantiles.assign(q.data(), q.data() + q.size());
      });
  // Each shape's fit on its owner.
  std::vector<double> fit(state.shapeCount, -1);
  runOwned(
      *state.spread, state.owners,
      [&](size_t s) {
        if (labels[s].size() > 0 && labels[s].maxCoeff() >= 0)
          fit[s] = areaMean(faceConfidence(state, s, model, labels[s]), state.area[s]);
      },
      [&](size_t s, std::string& out) { bytes::put<double>(out, fit[s]); },
      [&](size_t s, bytes::Reader& in) { fit[s] = in.get<double>(); });
  for (size_t s = 0; s < state.shapeCount; ++s)
    if (labels[s].size() > 0 && labels[s].maxCoeff() >= 0) model.shapeFits.push_back(fit[s]);
  std::sort(model.shapeFits.begin(), model.shapeFits.end());
  return model;
}

std::vector<Eigen::VectorXd> setConfidence(const SetModel& model, const std::vector<RefineShape>& shapes,
                                           const std::vector<Eigen::VectorXi>& labels, const RefineOptions& options) {
  refine_parts::validateInputs(shapes, options);
  checkLabels(shapes, labels, model.clusters);
  CommonOptions c;
  c.clusters = model.clusters;
  RefineState state(shapes, c, options, {}, &model.scaling);
  std::vector<Eigen::VectorXd> out(shapes.size());
  runOwned(
      *state.spread, state.owners, [&](size_t s) { out[s] = faceConfidence(state, s, model, labels[s]); },
      [&](size_t s, std::string& bytes) { bytes::putMatrix(bytes, out[s]); },
      [&](size_t s, bytes::Reader& in) { out[s] = in.getMatrix<Eigen::VectorXd>(); });
  return out;
}

LabelsWithConfidence labelWithModel(const SetModel& model, const RefineShape& shape, const CommonOptions& common,
                                    const RefineOptions& options) {
  if (model.models.empty()) throw InvalidInput("labelWithModel: the model has no cluster");
  if (!shape.graph || !shape.features) throw InvalidInput("labelWithModel: a null graph or features pointer");
  if (shape.features->cols() != model.scaling.weight.size())
    throw InvalidInput("labelWithModel: the shape has " + std::to_string(shape.features->cols()) +
                       " feature columns, the model " + std::to_string(model.scaling.weight.size()));
  const std::vector<RefineShape> one{shape};
  refine_parts::validateInputs(one, options);
  CommonOptions c = common;
  c.clusters = model.clusters;
  RefineState state(one, c, options, {}, &model.scaling, true);
  const Eigen::Index n = shape.graph->nodeCount();
  std::vector<int> indexOf(model.clusters, -1);
  for (size_t j = 0; j < model.models.size(); ++j) indexOf[model.models[j].label] = static_cast<int>(j);

  Eigen::VectorXi labels =
      refine_parts::relabelShape(state, 0, Eigen::VectorXi::Constant(n, -1), asClusterModels(model, false), indexOf, {})
          .labels;
  const bool withContext = state.context.enabled && model.models.front().withContext.components() > 0;
  if (withContext) {
    const ClusterModels cm = asClusterModels(model, true);
    for (int iteration = 0; iteration < common.iterations; ++iteration) {
      const Context q = refine_parts::labelContext(state, {labels});
      refine_parts::ShapeLabels next = refine_parts::relabelShape(state, 0, labels, cm, indexOf, q);
      labels = std::move(next.labels);
      if (!(state.totalArea > 0) || next.changedArea < options.changedAreaThreshold * state.totalArea) break;
    }
  }
  LabelsWithConfidence out;
  out.confidence = faceConfidence(state, 0, model, labels);
  out.fit = areaMean(out.confidence, state.area[0]);
  out.labels = std::move(labels);
  return out;
}

}  // namespace coseg
