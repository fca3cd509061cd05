// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file refine_parts.hpp
/// The parts of refine() (include/coseg/refine.hpp), private to src/refine:
/// the read-only state they share and the free functions each file adds.
///   refine.cpp        the paper's iteration (runPass) and refine() itself;
///   split_merge.cpp   the split-and-merge moves and their presence guard;
///   label_context.cpp the label-context proximities and the models' input;
///   crease.cpp        creaseScore, the referee of the moves;
///   set_model.cpp     a solved set's models, and labeling a new shape with them.
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <vector>

#include "coseg/common_options.hpp"
#include "coseg/dual_graph.hpp"
#include "coseg/gmm.hpp"
#include "coseg/graph_cut.hpp"
#include "coseg/refine.hpp"
#include "coseg/spread.hpp"

namespace coseg::refine_parts {

using Labels = std::vector<Eigen::VectorXi>;
using Scorer = std::function<double(const Labels&)>;
/// Per shape, #T x clusters: the label-context proximities (labelContext);
/// empty outside the context pass.
using Context = std::vector<Eigen::MatrixXd>;

/// What the label context needs beyond the labels, computed once.
struct ContextSetup {
  /// contextWeight > 0.
  bool enabled = false;
  /// The columns a model gains with the context: one per other cluster.
  Eigen::Index columns = 0;
  /// Per shape, the centroid distance across each dual edge (the Dijkstra's
  /// steps); on its owner only.
  std::vector<Eigen::VectorXd> centroidStep;
  /// GmmOptions::columnFloor of the context pass's models (d + columns entries).
  Eigen::VectorXd floor;
};

/// The read-only state every part of one refine() call reads; built once
/// from its arguments (refine.cpp).
struct RefineState {
  /// `scaling`, when given, is a solved set's (SetModel::scaling), used in
  /// place of the one `shapes` give.
  /// `local`: this process does all of the state's work alone, whatever
  /// the spread (coseg apply labels each shape where it is read).
  RefineState(const std::vector<RefineShape>& shapes, const CommonOptions& common, const RefineOptions& options,
              const Scorer& scorer, const FeatureScaling* scaling = nullptr, bool local = false);

  const RefineOptions& options;
  const Scorer& scorer;
  /// k, and the run's seed.
  int clusters;
  std::uint64_t seed;
  size_t shapeCount;
  std::vector<const DualGraph*> graphs;
  /// Per shape, RefineShape::fixed (null: every face free) and
  /// RefineShape::cues (null: none); per cue column, its categories.
  std::vector<const Eigen::VectorXi*> fixed;
  std::vector<const Eigen::MatrixXi*> cues;
  std::vector<int> cueCategories;
  /// refineFeatures: per shape, #T x d.
  std::vector<Eigen::MatrixXd> features;
  /// How `features` were made from the shapes' columns.
  FeatureScaling scaling;
  Eigen::Index d;
  /// Per shape, per face: the area (>= 0), the weight of every sum: the
  /// dual graph's own (validateShapes checks it), not a copy.
  std::vector<Eigen::Map<const Eigen::VectorXd>> area;
  double totalArea = 0;
  /// Per shape, the smoothness edges (smoothnessEdges); on its owner only.
  std::vector<std::vector<WeightedEdge>> edges;
  ContextSetup context;
  /// The processes the shapes are spread over (spread.hpp), and per shape
  /// its owner: the one that holds its features and computes its graph
  /// cuts; `features[s]` is empty (no rows) on the others.
  const ShapeSpread* spread = nullptr;
  std::vector<int> owners;
  bool owns(size_t s) const { return owners[s] == spread->rank(); }
  /// The run's stop flag (null: none), read between iterations and shapes.
  const CancelFlag* cancel = nullptr;
};

/// A model's samples: rows X, sample weights w (GaussianMixture::Samples).
struct ClusterRows {
  Eigen::MatrixXd X;
  Eigen::VectorXd w;
};

/// Fills the rows of the given faces of shape s (in that order) for fit j;
/// called on the owner of s, for every fit, even with no face.
using RowsOf = std::function<void(int j, size_t s, const std::vector<Eigen::Index>& faces, Eigen::Ref<Eigen::MatrixXd> rows)>;

/// The samples of several fits, fit j over the faces of positive area
/// labeled clusterOf[j] (in shape then face order), each weighted by its
/// area (times RefineOptions::fixedWeight for a fixed face when
/// `fixedWeighs`). The samples are chosen from the weights alone
/// (GaussianMixture::chooseSamples with options[j]), which every process
/// has; their rows (`columns` wide) are made by `rowsOf` on the owners of
/// their shapes and reach only the process that fits j (itemOwners: rank j
/// mod N); elsewhere fit j's X has no rows, and its weights are whole. So
/// fitSamples on them there gives what GaussianMixture::fit gives on all
/// the faces' rows.
std::vector<ClusterRows> gatherSamples(const RefineState& state, const Labels& labels, const std::vector<int>& clusterOf,
                                       const std::vector<GmmOptions>& options, Eigen::Index columns, bool fixedWeighs,
                                       const RowsOf& rowsOf);

/// One iteration's cluster models: the active clusters (those with a
/// model, increasing ids), their models and log priors, in that order.
struct ClusterModels {
  std::vector<int> active;
  std::vector<GaussianMixture> models;
  Eigen::VectorXd logPrior;
  /// Per cue column (RefineShape::cues), active clusters x categories:
  /// ln P(category | cluster); empty without cues.
  std::vector<Eigen::MatrixXd> cueLog;
};

/// The state after a run of iterations: labels, records, and the last
/// iteration's models with the label context they were fitted with.
struct Pass {
  Labels labels;
  std::vector<IterationRecord> records;
  ClusterModels last;
  Context context;
};

/// One shape's labels after a relabeling, its energy (Eq. 5) and the area
/// whose label changed.
struct ShapeLabels {
  Eigen::VectorXi labels;
  double energy = 0, changedArea = 0;
};

// refine.cpp

/// refine's checks of its shapes and options, without its work.
/// \throw InvalidInput as refine.
void validateInputs(const std::vector<RefineShape>& shapes, const RefineOptions& options);

/// Step 1 of an iteration: one GMM per cluster on its faces (of positive
/// area) across the set, area weighted (Eq. 4), rows in shape then face
/// order, and priors proportional to the clusters' areas. A cluster without
/// faces is marked in `dropped` and stays dropped. The seeds derive from
/// `base`, the iteration and the cluster.
ClusterModels fitClusterModels(const RefineState& state, const Labels& labels, const Context& context,
                               std::uint64_t base, int iteration, std::vector<bool>& dropped);

/// Step 2 for shape s alone: p(c | v) under `cm` (with the context q, or
/// without: empty) and the data term (Eq. 6) beside the smoothness edges;
/// `from` receives each face's index in cm.active under `current` (a face
/// labeled -1, or with a cluster `cm` lacks, its most probable cluster's).
LabelingProblem shapeProblem(const RefineState& state, size_t s, const Eigen::VectorXi& current,
                             const ClusterModels& cm, const std::vector<int>& indexOf, const Context& context,
                             Eigen::VectorXi& from);

/// Steps 2-3 for shape s alone: p(c | v) under `cm` (with the context q, or
/// without: empty), the data term (Eq. 6) and alpha-expansion from
/// `current` (a face labeled -1, or with a cluster `cm` lacks, starts from
/// its most probable cluster). `indexOf` maps a cluster to its index in
/// cm.active, or -1.
ShapeLabels relabelShape(const RefineState& state, size_t s, const Eigen::VectorXi& current, const ClusterModels& cm,
                         const std::vector<int>& indexOf, const Context& context);

/// One pass of the paper's iteration from `start`: fit, label, refit, ...,
/// up to `iterations` times or until little area changes. `salt` 0 gives the
/// seeds of the plain method; split-and-merge trials and the context pass
/// use others (random::salt). With `withContext`, every model also sees the
/// label context of the iteration's start.
Pass runPass(const RefineState& state, Labels start, int iterations, std::uint64_t salt, bool withContext);

// label_context.cpp

/// The label context's setup for the state's shapes (empty unless
/// contextWeight > 0): the centroid steps of the shapes this process owns.
ContextSetup contextSetup(const RefineState& state, const RefineOptions& options, int clusters, Eigen::Index d);

/// Per shape, #T x clusters proximities exp(-g / sigma) of every face to
/// the nearest face of each cluster (RefineOptions::contextWeight), for
/// the shapes this process owns (empty matrices for the others); empty
/// when the context is off.
Context labelContext(const RefineState& state, const Labels& labels);

/// The model input of the given faces of shape s for cluster c: their
/// features and, with a context q, the weighted proximities of each face
/// to every other cluster (as modelInput).
void clusterRowsOf(const RefineState& state, size_t s, int c, const std::vector<Eigen::Index>& faces, const Context& q,
                   Eigen::Ref<Eigen::MatrixXd> rows);

/// log p(f | c) of `model` (cluster c) for every face of shape s, with the
/// context q or without (empty).
Eigen::VectorXd modelLogDensity(const RefineState& state, const GaussianMixture& model, size_t s, int c,
                                const Context& q);

// split_merge.cpp

/// The split-and-merge rounds (RefineOptions::splitMergeCandidates) from
/// `current`, which becomes each round's winning trial; the winners'
/// iterations are appended to `records`. With `withContext` (after the
/// label-context pass) the moves are refills only: a lost cluster is
/// refilled by a split of another cluster's connected pieces by what they
/// border (their mean label context), and the trials see the context too.
void runSplitMerge(const RefineState& state, Pass& current, std::vector<IterationRecord>& records,
                   bool withContext = false);

}  // namespace coseg::refine_parts
