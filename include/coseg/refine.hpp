// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file refine.hpp
/// The iterative multi-label optimization (paper, section 5): starting from
/// an initial co-segmentation, repeat
///   1. fit one GMM per cluster on that cluster's faces of every shape (Eq. 4),
///   2. compute p(c | v) for every face and cluster,
///   3. relabel every shape alone by alpha-expansion on
///        E(L) = sum_v -ln(p(c_{l_v} | v) + eps)                    (Eq. 5, 6)
///             + omega sum_{(u,v)} -ln(theta_uv / pi) e_uv [l_u != l_v]  (Eq. 7)
/// until little area changes label or CommonOptions::iterations is reached.
/// Then split-and-merge moves and a last pass with the label context
/// (RefineOptions), both beyond the paper.
///
/// Choices where the paper is silent:
/// - Features: each column is standardized on each shape (its area-weighted
///   mean and standard deviation on that shape), then multiplied by its
///   kind's weight divided by sqrt(#columns of that kind), so that a kind's
///   total variance is weight^2 whether it has one column (SDF) or many
///   (shape-context bins). Standardized over the whole set instead, a
///   cluster could follow one shape's offset, and the clusters drift towards
///   groups of whole shapes.
///   Note that a full-covariance GMM is affine invariant: scaling columns
///   changes log p(f|c) by the same constant for every cluster, so the weights
///   act only through the k-means++ seeding and the covariance ridge.
/// - p(c | v) is the posterior with cluster priors proportional to cluster
///   area.
/// - theta_uv is DualEdge::bend (angle between the normals: 0 on flat
///   surface, so cutting there is expensive), floored at `minBend`. e_uv is
///   the edge length divided by the shape's mean dual-edge length, so omega
///   does not depend on the mesh's scale.
/// - A cluster that has no face (of positive area) left is dropped: the
///   iteration does not use its label again (a split-and-merge move may
///   refill it, as it refills one below `refillShare`; see
///   splitMergeCandidates).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "coseg/common_options.hpp"
#include "coseg/descriptors.hpp"
#include "coseg/dual_graph.hpp"
#include "coseg/errors.hpp"
#include "coseg/gmm.hpp"
#include "coseg/graph_cut.hpp"
#include "coseg/spread.hpp"

namespace coseg {

/// One shape of the set, by pointers to data the caller keeps alive.
struct RefineShape {
  const DualGraph* graph = nullptr;
  /// #T x d per-face features (the same d columns, in the same order, for
  /// every shape; e.g. FaceDescriptors::values).
  const Eigen::MatrixXd* features = nullptr;
  /// Optional: per face, a label the face must keep (a guided run's labeled
  /// faces, guided.hpp), or -1 where it is free; null = every face free. A
  /// fixed face keeps its label in every graph cut, and its cluster, which
  /// it keeps non-empty, counts it RefineOptions::fixedWeight times.
  const Eigen::VectorXi* fixed = nullptr;
  /// Optional: #T x R categorical cues, each column one clustering of the
  /// set's faces (a guided run's unsupervised restarts), with categories in
  /// [0, m_r) across the set (-1: none); null = none. Every cluster also
  /// models, per column, how its area falls on the categories (a table
  /// refit with its Gaussian, smoothed by cueSmoothing), and a face's data
  /// term adds cueWeight x ln P(category | cluster) for each column, as
  /// further independent evidence. Every shape has the same R columns or
  /// none.
  const Eigen::MatrixXi* cues = nullptr;
};

struct RefineOptions {
  /// The kind of each feature column (d entries); empty = every column Extra.
  std::vector<DescriptorKind> columnKinds;
  /// Weight of each kind, in DescriptorKind order (AGD, CF, SDF, SC, HKS,
  /// Extra). The paper uses (0.3, 0.3, 0.7, 0.7) for (AGD, CF, SDF, SC) in
  /// this stage; coseg drops the AGD, CF and SC and adds the HKS
  /// (docs/defaults.md). A column of weight 0 is constant and carries no
  /// information and is left out of the models (see tightnessPrior).
  std::array<double, kDescriptorKinds> weights = {0.0, 0.0, 0.7, 0.0, 0.7, 0.7};
  /// The GMM of each cluster (Eq. 4). Its seed is replaced by one derived
  /// from the run's seed, the iteration and the cluster. One full-covariance
  /// Gaussian per cluster, not the paper's K = 3: with more components a
  /// cluster's model grows over its neighbours' faces (docs/defaults.md).
  GmmOptions gmm = [] {
    GmmOptions g;
    g.components = 1;
    return g;
  }();
  /// omega of Eq. 5, per unit of (mean-normalized) edge length, at
  /// referenceFaces faces (docs/defaults.md). The data term grows with the
  /// face count, a boundary with its length, and a perfectly flat region
  /// costs the most to cut (minBend): on flat grids of a few thousand faces
  /// an omega above ~1.5 makes one label win everywhere.
  double smoothness = 32.0;
  /// The smoothness weight is scaled by sqrt(faces / referenceFaces) per
  /// shape, so that one omega serves meshes of every resolution: the data
  /// term of a part grows with its face count n, the cost of its boundary
  /// with the number of boundary edges, about sqrt(n). 0 turns the scaling
  /// off.
  double referenceFaces = 20000;
  /// Floor of theta in Eq. 7, radians (the bend of a flat edge is 0 and
  /// -ln(0) is infinite): a flat edge costs -ln(minBend / pi) = 8.05 per unit length.
  double minBend = 1e-3;
  /// Stop when the area that changed label in an iteration is below this
  /// fraction of the set's total area.
  double changedAreaThreshold = 1e-3;
  /// epsilon of Eq. 6.
  double epsilon = 1e-6;
  /// Split-and-merge moves (beyond the paper; Ueda et al. 2000's SMEM on
  /// the labeling). After the iterations have settled, up to
  /// `splitMergeCandidates` moves are tried, each merging the two clusters
  /// whose posteriors overlap most (area-weighted P_a . P_b / |P_a| |P_b|)
  /// and splitting, by a two-Gaussian fit, the cluster whose log-likelihood
  /// that fit raises most (a cluster that lost all its faces is refilled by
  /// such a split first; a part split into two groups of shapes, two
  /// clusters no shape holds together, is merged by one more move on top of
  /// the candidates, which passes if the presence rises; docs/refine.md).
  /// The split is fitted within shapes: each shape's
  /// own mean of the split cluster is subtracted from its faces' features
  /// first, so that the split follows what varies inside the shapes, not
  /// what tells them apart. Each move is refined for `splitMergeIterations`
  /// iterations; a move passes if its energy is at least `splitMergeMinGain`
  /// below the current one, it loses no cluster and the presence guard
  /// (`splitMergeMinShare`) holds. Of the passing moves, the one whose
  /// boundaries follow concave creases best (creaseScore) is kept, if it
  /// scores at least the current labeling's (to within 1e-9 of it, where
  /// two scores are the same creases summed in another order): the energy
  /// alone favours labelings whose clusters are groups of whole shapes. Up
  /// to `splitMergeRounds` rounds; their iterations are appended to the
  /// records (so a run may record more iterations than
  /// CommonOptions::iterations).
  /// 0 candidates = the paper's method alone.
  int splitMergeCandidates = 2;
  /// The presence guard of a move. > 0: the sum over clusters of
  /// min(shapes where the cluster holds >= 2% of the area, ceil(share x
  /// shapes)) must not fall: a cluster present in that many shapes may lose
  /// some, one present in fewer may not. 0: the number of such (cluster,
  /// shape) pairs must not fall. A part present in fewer shapes than the
  /// cap cannot gain its own cluster by a move once every cluster is spread
  /// over the set.
  double splitMergeMinShare = 0.5;
  /// A move is kept only if it lowers the energy by at least this fraction.
  double splitMergeMinGain = 0.05;
  /// A cluster left with less than this share of the set's area is lost,
  /// though it may keep a few faces: the moves refill it first, by a split
  /// of another cluster into its label, and a refill that brings the
  /// clusters above this share back to more than before passes without the
  /// energy test (the energy of posteriors is lowest when one cluster holds
  /// everything); of those, the one whose boundaries follow creases best is
  /// kept. The user asked for k parts. 0: only a cluster with no face left
  /// is refilled, and by the energy test.
  double refillShare = 0.002;
  int splitMergeRounds = 2;
  int splitMergeIterations = 3;
  /// A prior for tight clusters, in units of columns of zeros
  /// (GmmOptions::tightnessColumns, which it replaces in every GMM fit of the
  /// refinement): each unit adds -ln(2 pi ridge_c) / 2 to cluster c's
  /// log-density, ridge_c = gmm.regularization x the cluster's mean
  /// per-column variance, so that where a tight and a wide cluster meet the
  /// tight one is favoured. 0 = Eq. 4 as it is. The whole method uses 7
  /// (RunOptions::refine; docs/defaults.md): what its 7 unused descriptor
  /// columns gave the models when they reached them as zeros. On clean
  /// problems it lets one cluster swallow the others (tests/refine). >= 0.
  int tightnessPrior = 0;
  /// Label context (beyond the paper): after the split-and-merge moves, a
  /// last pass of up to CommonOptions::iterations iterations in which each
  /// cluster's model also sees, for every other cluster c', the proximity
  /// exp(-g / sigma) of the face to the nearest face labeled c' on its shape
  /// (g geodesic, along the dual graph's centroids, cut off at 6 sigma;
  /// sigma = contextScale x sqrt(shape area)), times contextWeight. A
  /// cluster then learns which parts it borders (an upper arm the torso, a
  /// lower arm the hand), which the descriptors alone cannot tell apart. It
  /// comes last because it holds errors of its start as firmly as the right
  /// labels. After it, a cluster still lost (refillShare) is refilled by a
  /// split of another cluster's connected pieces by their mean context:
  /// alike parts that border differently (docs/refine.md). 0 = off.
  double contextWeight = 0.5;
  double contextScale = 0.1;
  /// Variance floor of a context column, in proximity units (squared, times
  /// contextWeight^2): a cluster that never borders c' does not make the
  /// faces near c' impossible.
  double contextFloor = 0.1;
  /// How many times a fixed face (RefineShape::fixed) counts in the cluster
  /// models' fits, relative to a free face of the same area. > 0.
  double fixedWeight = 1.0;
  /// The weight of each cue column's log-probability (RefineShape::cues),
  /// and the additive smoothing of its tables: each cluster's table is its
  /// area by category plus cueSmoothing x its area spread evenly over the
  /// categories. Both > 0.
  double cueWeight = 1.0;
  double cueSmoothing = 0.05;
  AlphaExpansionOptions expansion;
};

struct IterationRecord {
  /// Sum over shapes of E(L) (Eq. 5) after this iteration's labeling, under
  /// this iteration's GMMs (energies of different iterations use different
  /// models and are not comparable).
  double energy = 0;
  /// Fraction of the set's area whose label changed in this iteration.
  double changedArea = 0;
  /// The scorer's value for this iteration's labels; NaN without a scorer.
  double accuracy = 0;
  /// Clusters that had faces (and so a GMM) in this iteration.
  int activeClusters = 0;
};

struct RefineResult {
  /// Per shape, per triangle: the final labels, in [0, clusters).
  std::vector<Eigen::VectorXi> labels;
  /// One record per iteration run.
  std::vector<IterationRecord> iterations;
};

/// Runs the refinement on `shapes` from `initialLabels` (per shape, per
/// triangle, in [0, common.clusters); a negative label marks a face as
/// unlabeled: it does not enter the first GMM fit and starts from its most
/// probable cluster). `common` gives k (>= 1), the seed and the iteration
/// count of the paper's loop and of the label-context pass. `scorer`, if
/// given, is called on the labels after every iteration. Shapes are labeled
/// in parallel; deterministic for a given seed at any thread count.
/// \throw InvalidInput naming the shape and what is wrong: null pointers,
///        sizes that do not match the dual graph, differing feature columns,
///        non-finite features, labels >= clusters, bad options.
/// \throw SolverError if no cluster has any face.
/// \throw Cancelled when `cancel` is set (read before every iteration and
///        every shape's graph cut).
RefineResult refine(const std::vector<RefineShape>& shapes, const std::vector<Eigen::VectorXi>& initialLabels,
                    const CommonOptions& common, const RefineOptions& options = {},
                    const std::function<double(const std::vector<Eigen::VectorXi>&)>& scorer = {},
                    const CancelFlag* cancel = nullptr);

/// The objective the refinement lowers, of `labels` (per shape, per
/// triangle, every face in [0, common.clusters)): the cluster models fitted
/// to them as an iteration fits them (with the label context of `labels`
/// when options.contextWeight > 0, as the last pass fits them), then E(L)
/// (Eq. 5: the data term of Eq. 6 and the smoothness) of each shape's
/// labels under those models, summed over the shapes; lower is better.
/// `coseg bench --objective` compares the truth's with the run's. Fixed
/// faces (RefineShape::fixed) cost nothing in their label.
/// \throw InvalidInput as refine, or for an unlabeled face.
double refineObjective(const std::vector<RefineShape>& shapes, const std::vector<Eigen::VectorXi>& labels,
                       const CommonOptions& common, const RefineOptions& options = {});

/// A part-level objective of `labels` (per shape, per triangle, in [0,
/// clusters)), not yet in the refinement: each shape's parts described by
/// their area share, the absolute coordinates of their centroid in the
/// shape's principal frame (over its RMS radius) and their three extents;
/// one diagonal Gaussian per cluster over the shapes at odd positions
/// scores the parts of those at even positions, and the other way round;
/// the mean negative log-likelihood per part present (a cluster absent
/// from a shape is not scored). Lower: the clusters are parts of the same
/// place and size in every shape. `coseg bench --objective` reports it
/// for the truth and the run's labels (docs/defaults.md). With several
/// processes (`spread`), each shape's parts are described on its owner.
/// \throw InvalidInput for fewer than 2 shapes or labels of another size.
double partLevelObjective(const std::vector<const DualGraph*>& graphs, const std::vector<Eigen::VectorXi>& labels,
                          int clusters, const ShapeSpread& spread = singleProcess());

/// How the refinement turns a shape's descriptor columns into the features
/// its models see (refineFeatures): each column standardized on the shape,
/// times a per-column weight, and only the columns `kept`.
struct FeatureScaling {
  /// The columns kept, increasing (those of weight > 0 or, where none is,
  /// column 0).
  std::vector<Eigen::Index> kept;
  /// d entries: each column's weight after standardization, about its
  /// kind's weight / sqrt(#columns of the kind) (0: the column carries
  /// nothing over the set).
  Eigen::VectorXd weight;
};

/// One cluster of a solved set, as SetModel holds it.
struct ClusterModel {
  /// The cluster's label, in [0, k).
  int label = 0;
  /// ln of the cluster's share of the set's area (the prior of p(c | v)).
  double logPrior = 0;
  /// p(f | c) (Eq. 4) on the features alone.
  GaussianMixture features;
  /// p(f, q | c) with the label context (RefineOptions::contextWeight): the
  /// features, then the weighted proximities to every other cluster in
  /// increasing order. No components where the context is off.
  GaussianMixture withContext;
  /// ln p(f | c) of the set's faces labeled c at the area-weighted quantiles
  /// 0, 1/Q, ..., 1 (Q + 1 non-decreasing values): what a face of this
  /// cluster typically scores, for a new face's confidence.
  std::vector<double> fitQuantiles;
};

/// What labels a new shape consistently with a solved set (labelWithModel):
/// the refinement's cluster models fitted once more on the set's final
/// labels, and the feature scaling they were fitted in.
struct SetModel {
  /// k of the run (some clusters may have no model: they ended empty).
  int clusters = 0;
  FeatureScaling scaling;
  /// The clusters with faces, by increasing label.
  std::vector<ClusterModel> models;
  /// The set's shapes' fits (LabelsWithConfidence::fit of their own
  /// labels), lowest first: what a shape of the family scores.
  std::vector<double> shapeFits;
};

/// Fits the SetModel of a solved set: `labels` are the final labels of
/// `shapes` (what refine returned), `common` and `options` those of the
/// run; a face labeled -1 enters no model (a guided run's models of its
/// labeled faces alone, guided.hpp). Deterministic for the seed at any
/// thread count.
/// \throw InvalidInput as refine; SolverError if no cluster has a face.
SetModel fitSetModel(const std::vector<RefineShape>& shapes, const std::vector<Eigen::VectorXi>& labels,
                     const CommonOptions& common, const RefineOptions& options);

/// Per shape, per face: the confidence of `labels` (in [-1, clusters); -1
/// scores 0) under `model`, as LabelsWithConfidence::confidence gives it,
/// with the shapes' features standardized in the model's scaling.
/// \throw InvalidInput as fitSetModel.
std::vector<Eigen::VectorXd> setConfidence(const SetModel& model, const std::vector<RefineShape>& shapes,
                                           const std::vector<Eigen::VectorXi>& labels, const RefineOptions& options);

/// A new shape's labels under a SetModel, and how well they fit it.
struct LabelsWithConfidence {
  /// #T labels, each a label of one of the model's clusters.
  Eigen::VectorXi labels;
  /// #T in [0, 1]: the confidence of each face's label, the area share of
  /// the set's faces of that cluster that its features fit worse
  /// (ln p(f | c) below the face's; ClusterModel::fitQuantiles). Faces as
  /// typical of their cluster as the set's have 0.5 on average; a face
  /// unlike any of the set's has 0.
  Eigen::VectorXd confidence;
  /// The area-weighted mean confidence.
  double fit = 0;
};

/// Labels one new shape with a solved set's model, without the set: the
/// features in the model's scaling, p(c | v) from its clusters, one
/// alpha-expansion (Eq. 5), then up to common.iterations passes with the
/// label context. `options` must be those the model was fitted with (the
/// smoothness, context and stopping knobs); common.clusters is ignored.
/// \throw InvalidInput if the features do not have the model's columns or
///        the model is empty.
LabelsWithConfidence labelWithModel(const SetModel& model, const RefineShape& shape, const CommonOptions& common,
                                    const RefineOptions& options);

/// Coarser levels of a solved set's parts (`coseg run -k 3,6`): the fine
/// clusters merged in pairs, each time the two whose features are most
/// alike, until as few remain as each coarser level asks for. Every fine
/// part lies inside one coarse part by construction.
///
/// Alike: the Bhattacharyya distance between the two groups' Gaussians,
/// each moment-matched to the group's cluster models (SetModel: the GMMs on
/// the features, weighted by the clusters' areas), so that a merged group's
/// Gaussian is that of the union of its faces. Parts of one kind (the
/// fingers of a hand) look alike and merge first; parts that merely touch
/// do not.
struct ClusterHierarchy {
  /// The levels' k, from the coarsest; the last is the fine labels' k.
  std::vector<int> levels;
  /// Per level, per fine cluster (k_fine entries): its cluster at that
  /// level, in [0, levels[l]), numbered by their smallest fine cluster. A
  /// fine cluster without a model (it ended empty) takes the parent of the
  /// nearest cluster id that has one (the lower of two).
  std::vector<std::vector<int>> parent;
  /// Per merge, in order: the smallest fine cluster of each group it joined
  /// and their distance.
  struct Merge {
    int a = 0, b = 0;
    double distance = 0;
  };
  std::vector<Merge> merges;
};

/// The hierarchy of a solved set's clusters with coarser levels `coarser`
/// (each in [1, model.clusters), any order; a level above the number of
/// clusters with a model keeps them all). \throw InvalidInput for a level
/// out of range or an empty model.
ClusterHierarchy clusterHierarchy(const SetModel& model, const std::vector<int>& coarser);

/// The smoothness edges of one shape (Eq. 7 times omega): for every dual edge
/// of positive length, weight = smoothness * -ln(max(theta, minBend) / pi) *
/// length / (mean dual-edge length), theta = bend capped at pi.
std::vector<WeightedEdge> smoothnessEdges(const DualGraph& graph, const RefineOptions& options);

/// The features as the GMMs see them: per shape, #T x d, each column
/// standardized on that shape (area-weighted) and weighted by kind; the
/// columns that carry nothing (weight 0, or constant over the set) are left
/// out (if every column is such, the first is kept).
/// \throw InvalidInput as refine.
std::vector<Eigen::MatrixXd> refineFeatures(const std::vector<RefineShape>& shapes, const RefineOptions& options);

/// The crease score of a labeling of a set: the length-weighted mean concave
/// bend (DualEdge::bend, in radians; convex edges count 0) along its label
/// boundaries, over all shapes. High when the boundaries follow concave
/// creases (the minima rule), low when they cut across smooth surface; 0
/// without boundaries. Picks among split-and-merge moves
/// (RefineOptions::splitMergeCandidates) and among restarts
/// (RunOptions::restarts).
/// With several processes (`spread`, spread.hpp), each shape's sums are
/// taken on its owner, the only one that needs its edges, and added in
/// shape order.
/// \throw InvalidInput if a labeling's size differs from its graph's node count.
double creaseScore(const std::vector<const DualGraph*>& graphs, const std::vector<Eigen::VectorXi>& labels,
                   const ShapeSpread& spread = singleProcess());

}  // namespace coseg
