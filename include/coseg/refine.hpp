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
///
/// Choices where the paper is silent:
/// - Features: each column is standardized on each shape (its area-weighted
///   mean and standard deviation on that shape; `standardizePerShape`, or
///   over the whole set without it), then multiplied by its kind's weight
///   divided by sqrt(#columns of that kind), so that a kind's total variance
///   is weight^2 whether it has one column (SDF) or many (shape-context bins).
///   Per shape, a cluster cannot follow one shape's offset or spread: on PSB
///   the clusters otherwise drift towards groups of whole shapes (docs/tuning.md
///   round 8).
///   Note that a full-covariance GMM is affine invariant: scaling columns
///   changes log p(f|c) by the same constant for every cluster, so the weights
///   act only through the k-means++ seeding and the covariance ridge.
/// - p(c | v) is the posterior with cluster priors proportional to cluster
///   area (ClusterPrior::Area) or the normalized likelihood (Uniform).
/// - theta_uv is DualEdge::bend (angle between the normals: 0 on flat
///   surface, so cutting there is expensive), floored at `minBend`; convex
///   edges may have their bend scaled by `convexBendScale` (< 1 makes convex
///   creases look flatter, so cuts prefer concave ones, as in Kalogerakis et
///   al. 2010). e_uv is the edge length divided by the shape's mean dual-edge
///   length, so omega does not depend on the mesh's scale.
/// - A cluster that has no face (of positive area) left is dropped: the
///   iteration does not use its label again (a split-and-merge move may
///   refill it; see splitMergeCandidates).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "coseg/common_options.hpp"
#include "coseg/descriptors.hpp"
#include "coseg/dual_graph.hpp"
#include "coseg/gmm.hpp"
#include "coseg/graph_cut.hpp"

namespace coseg {

/// One shape of the set, by pointers to data the caller keeps alive.
struct RefineShape {
  const DualGraph* graph = nullptr;
  /// #T x d per-face features (the same d columns, in the same order, for
  /// every shape; e.g. FaceDescriptors::values).
  const Eigen::MatrixXd* features = nullptr;
};

/// Which p(c | v) the data term uses (Eq. 6).
enum class ClusterPrior {
  /// Posterior with priors proportional to each cluster's area in the set.
  Area,
  /// Normalized likelihood p(f|c) / sum_c' p(f|c') (equal priors).
  Uniform,
};

/// How the boundaries' creases judge a split-and-merge move (RefineOptions::splitMergeCrease).
enum class CreaseReferee { Off, Guard, Pick };

/// The split proposals of the split-and-merge moves (RefineOptions::splitWithinShapes).
enum class SplitKind { Across, Within, Both, AcrossThenWithin };

struct RefineOptions {
  /// The kind of each feature column (d entries); empty = every column Extra.
  std::vector<DescriptorKind> columnKinds;
  /// Weight of each kind, in DescriptorKind order (AGD, CF, SDF, SC, HKS,
  /// Extra); paper, section 6: (0.3, 0.3, 0.7, 0.7) in this stage. CF and SC
  /// are dropped by default and the HKS added at 0.7, as in the initial stage
  /// (InitialOptions::weights, docs/tuning.md rounds 5 and 7): 73.3% mean
  /// accuracy on PSB against 69.2% without the HKS and 63.9% with CF and SC.
  /// The AGD is dropped here too (round 8): its level sets cut limbs across
  /// (plier handles, airplane wings and noses), and without it, with per-shape
  /// standardization, the mean rose to 76.1% (two seeds). The AGD stays in
  /// the initial stage. A column of weight 0 is constant; it carries no
  /// information, but see dropConstantColumns for what it does to the models.
  std::array<double, kDescriptorKinds> weights = {0.0, 0.0, 0.7, 0.0, 0.7, 0.7};
  /// GMM per cluster (Eq. 4). Its seed is replaced by one derived from
  /// the run's seed, the iteration and the cluster. The paper uses K = 3
  /// components; one full-covariance Gaussian per cluster measured better on
  /// the 15 PSB categories (first 10 shapes each, omega 16: mean accuracy
  /// 66.2% with K = 1 against 65.2% with K = 3 and 64.2% with K = 2 at
  /// omega 8): with K = 3 a cluster's model grows to cover its neighbours'
  /// faces and the labels drift over the iterations.
  GmmOptions gmm = [] {
    GmmOptions g;
    g.components = 1;
    return g;
  }();
  ClusterPrior prior = ClusterPrior::Area;
  /// omega of Eq. 5, per unit of (mean-normalized) edge length. Measured on
  /// 8 shapes each of PSB Ant, Teddy, Chair, Octopus (SDF + AGD features,
  /// initial labels with 25% of the area wrong in patches), accuracy after
  /// the first iteration for omega = 1 / 2 / 4 / 8: Ant .80/.81/.85/-,
  /// Teddy .92/.94/.95/.96, Chair .82/.84/.86/.84, Octopus .97/.97/.97/.94.
  /// Mind the mesh: the data term grows with the face count, a boundary with
  /// its length, and a perfectly flat region costs the most to cut (minBend);
  /// on flat 3k-face grids omega above ~1.5 makes one label win everywhere.
  ///
  /// Re-measured on the whole pipeline (15 PSB categories, first 10 shapes
  /// each, K = 1): mean accuracy 64.2% at omega 4, 66.2% at 16, 68.1% at 32
  /// (bench_tune; docs/refine.md).
  double smoothness = 32.0;
  /// The smoothness weight is scaled by sqrt(faces / referenceFaces) per
  /// shape, so that one omega serves meshes of every resolution: the data
  /// term of a part grows with its face count n, the cost of its boundary
  /// with the number of boundary edges, about sqrt(n). omega is the weight
  /// at referenceFaces faces (the size of the PSB meshes it was tuned on).
  /// 0 turns the scaling off.
  double referenceFaces = 20000;
  /// Floor of theta in Eq. 7, radians (the bend of a flat edge is 0 and
  /// -ln(0) is infinite): a flat edge costs -ln(minBend / pi) = 8.05 per unit length.
  double minBend = 1e-3;
  /// Factor on the bend of convex edges before Eq. 7 (1 = the paper's Eq. 7).
  double convexBendScale = 1.0;
  /// Exponent p on Eq. 7's cost, normalized to keep a flat edge's cost:
  /// c' = c_flat (c / c_flat)^p with c_flat = -ln(minBend / pi). p > 1 makes
  /// creases cheaper to cut relative to smooth surface; 1 = Eq. 7.
  double bendExponent = 1.0;
  /// Stop when the area that changed label in an iteration is below this
  /// fraction of the set's total area.
  double changedAreaThreshold = 1e-3;
  /// epsilon of Eq. 6.
  double epsilon = 1e-6;
  /// Stop once the scorer reports at least this (the paper stops at 0.9,
  /// which needs ground truth); the default never stops on it.
  double accuracyTarget = 2.0;
  /// Split-and-merge moves (beyond the paper; Ueda et al. 2000's SMEM on
  /// the labeling). After the iterations have settled, up to
  /// `splitMergeCandidates` moves are tried, each merging the two clusters
  /// whose posteriors overlap most (area-weighted P_a . P_b / |P_a| |P_b|)
  /// and splitting, by a two-Gaussian fit, the cluster whose log-likelihood
  /// that fit raises most (a cluster that lost all its faces is refilled by
  /// such a split first). Each is refined for `splitMergeIterations`
  /// iterations; the one of least energy is kept if its energy is at least
  /// `splitMergeMinGain` below the current one, with no fewer active
  /// clusters, and if the presence guard (`splitMergeMinShare`) holds. Up to
  /// `splitMergeRounds` rounds; their iterations are appended to the records
  /// (so a run may record more than CommonOptions::iterations iterations).
  /// Why the guard: the energy (-ln of posteriors) is lowest when clusters
  /// are groups of whole shapes; unguarded, the moves found such labelings
  /// (PSB Chair: energy 245k -> 34k, accuracy 84% -> 50%). Guarded, with
  /// the round-8/9 features, they fire on few categories and gain there
  /// (docs/tuning.md round 9: Plier 63.6% -> 70.1%, Armadillo 60.2% ->
  /// 64.6%; none lost). 2 candidates gave the same as 4 at half the cost.
  /// Round 10 fits the splits within shapes and loosens the guard.
  /// 0 candidates = the paper's method alone.
  int splitMergeCandidates = 2;
  /// Standardize every feature column on each shape (its own area-weighted
  /// mean and standard deviation) instead of over the whole set, so that
  /// no cluster can follow a shape's offset (see above; round 8).
  bool standardizePerShape = true;
  /// Weigh every shape the same in the cluster models, the priors and the
  /// feature standardization (face areas scaled by mean shape area / shape
  /// area), instead of by its absolute area: PSB shapes of one category
  /// differ up to 4x in area.
  bool equalShapeWeights = false;
  /// Which split proposals the moves try (SplitKind): Across fits the split
  /// cluster's two Gaussians on its features as they are; Within fits them,
  /// and assigns its faces, after each shape's own mean of the cluster is
  /// subtracted, so that a split cannot follow the differences between
  /// shapes (which the presence guard would refuse); Both tries
  /// `splitMergeCandidates` moves of each kind; AcrossThenWithin first runs
  /// the session-3 moves (Across, the pairs guard, any energy gain), then
  /// the Within moves under splitMergeMinShare and splitMergeMinGain.
  /// Within by default: on PSB it lets Ant's merged abdomen and head come
  /// apart (74.4% -> 86.9%), and the synthetic goblet rises from 0.66 to
  /// 0.87. AcrossThenWithin measured 78.3% over PSB seeds 1-3 against 77.8%
  /// (Within; Armadillo keeps its across move), but brings the goblet back
  /// to 0.66 and the animal to 0.83 (docs/tuning.md round 10).
  SplitKind splitWithinShapes = SplitKind::Within;
  /// The presence guard of a move. > 0: the sum over clusters of
  /// min(shapes where the cluster holds >= 2% of the area, ceil(share x
  /// shapes)) must not fall: a cluster present in that many shapes may lose
  /// some, one present in fewer may not. 0: the number of such (cluster,
  /// shape) pairs must not fall.
  /// Default 0.5, with splitMergeMinGain 0.05 (round 10: PSB mean 78.7% ->
  /// 79.2%; the pairs guard refused Ant's right move, a looser one let
  /// harmful moves through on Human and Teddy).
  /// Mind that a part present in fewer shapes than the cap (PSB: Airplane's
  /// engines, Bearing's bases, Vase's spouts) cannot gain its own cluster by
  /// a move once every cluster is spread over the set; without the guard
  /// the PSB mean falls from 80.2% to 78.0% (docs/tuning.md round 16).
  double splitMergeMinShare = 0.5;
  /// A move is kept only if it lowers the energy by at least this fraction.
  double splitMergeMinGain = 0.05;
  /// The creases' say in the moves (creaseScore below: the length-weighted
  /// mean concave bend along the label boundaries, high when they follow
  /// creases). Off: of the moves that pass the energy gain and the presence
  /// guard, the least energy wins; Guard: the same, and the winner may not
  /// lower the crease score; Pick: of those moves, the one of highest crease
  /// score wins, if it is higher than the current labeling's.
  /// Pick by default (docs/tuning.md round 11): the energy picked the weaker
  /// of Ant's two passing moves (86.9% over 91.6%); PSB mean over seeds 1-3
  /// 78.4% against 77.8% with Off, no category lower at any seed by more
  /// than 0.2 points.
  CreaseReferee splitMergeCrease = CreaseReferee::Pick;
  int splitMergeRounds = 2;
  int splitMergeIterations = 3;
  /// Leave out the feature columns that carry nothing (weight 0, or constant
  /// over the set) instead of passing them to the models as columns of
  /// zeros. A zero column's variance is the GMM's ridge, which is relative to
  /// the cluster's spread, so each one added -ln(ridge_c) / 2 to cluster c's
  /// log-density: a hidden spreadPrior of one per unused column (7 with the
  /// default weights), which changed whenever a descriptor gained or lost
  /// columns. false = that behaviour, which the whole method keeps
  /// (RunOptions::refine, pipeline.hpp: it measured better than spreadPrior
  /// = 7 with the columns left out; docs/tuning.md round 18).
  bool dropConstantColumns = true;
  /// beta: each cluster's log prior gets -beta / 2 ln(v_c), v_c the
  /// area-weighted mean per-column variance of its faces' features, so where
  /// a tight and a wide cluster meet the tight one is favoured. 0 = Eq. 6 as
  /// it is. With the columns left out, 7 is best on PSB (docs/tuning.md round
  /// 18, one restart: 0 -> 74.3%, 4 -> 78.0%, 7 -> 79.9%, 10 -> 78.3%, 14 ->
  /// 76.6%, 28 -> 75.4%), but the zero columns' own prior (the whole
  /// method's default, pipeline.hpp) measured better still. It breaks clean
  /// problems (tests/refine: one cluster swallows the others). >= 0.
  double spreadPrior = 0;
  /// Label context (beyond the paper): after the split-and-merge moves, a
  /// last pass of up to CommonOptions::iterations iterations in which each cluster's
  /// model also sees, for every other cluster c', the proximity
  /// exp(-g / sigma) of the face to the nearest face labeled c' on its shape
  /// (g geodesic, along the dual graph's centroids, cut off at 6 sigma;
  /// sigma = contextScale x sqrt(shape area)), times contextWeight. A
  /// cluster then learns which parts it borders (an upper arm the torso, a
  /// lower arm the hand), which the descriptors alone cannot tell apart.
  /// Refined from the ground truth, it holds far more of it (PSB Hand 72.7%
  /// -> 97.6%, Human 87.2% -> 92.7%, Airplane 82.7% -> 89.4%). As the last
  /// pass, with 3 restarts, the PSB mean goes from 78.8% to 80.4% at seed 1
  /// and stays at 79.0% at seed 2 (Plier 70.3% -> 78.8% at both, Hand +1,
  /// Airplane -2; docs/tuning.md round 12). In every pass it would hold the
  /// start's errors too (contextThroughout). 0 = off.
  double contextWeight = 0.5;
  double contextScale = 0.1;
  /// Use the label context in every pass, not only the last one. It then
  /// holds the start's errors as well (one restart, seed 1: Ant 91.6% ->
  /// 71.8%, Airplane 69.7% -> 61.5%): for refining a labeling that is
  /// nearly right.
  bool contextThroughout = false;
  /// Variance floor of a context column, in proximity units (squared, times
  /// contextWeight^2): a cluster that never borders c' does not make the
  /// faces near c' impossible.
  double contextFloor = 0.1;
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

/// Runs the iteration on `shapes` from `initialLabels` (per shape, per
/// triangle, in [0, common.clusters); a negative label marks a face as
/// unlabeled: it does not enter the first GMM fit and starts from its most
/// probable cluster). `common` gives k (>= 1), the seed and the iteration
/// count of the paper's loop and of the label-context pass. `scorer`, if given, is called on the labels after every
/// iteration. Shapes are labeled in parallel; deterministic for a given seed
/// at any thread count.
/// \throw InvalidInput naming the shape and what is wrong: null pointers,
///        sizes that do not match the dual graph, differing feature columns,
///        non-finite features, labels >= clusters, bad options.
/// \throw SolverError if no cluster has any face.
RefineResult refine(const std::vector<RefineShape>& shapes, const std::vector<Eigen::VectorXi>& initialLabels,
                    const CommonOptions& common, const RefineOptions& options = {},
                    const std::function<double(const std::vector<Eigen::VectorXi>&)>& scorer = {});

/// The smoothness edges of one shape (Eq. 7 times omega): for every dual edge
/// of positive length, weight = smoothness * -ln(max(theta, minBend) / pi) *
/// length / (mean dual-edge length), theta = bend (times convexBendScale on
/// convex edges), capped at pi.
std::vector<WeightedEdge> smoothnessEdges(const DualGraph& graph, const RefineOptions& options);

/// The features as the GMMs see them: per shape, #T x d, each column
/// standardized on that shape or over the whole set (standardizePerShape;
/// area-weighted) and weighted by kind.
/// \throw InvalidInput as refine.
std::vector<Eigen::MatrixXd> refineFeatures(const std::vector<RefineShape>& shapes, const RefineOptions& options);

/// The crease score of a labeling of a set: the length-weighted mean concave
/// bend (DualEdge::bend, in radians; convex edges count 0) along its label
/// boundaries, over all shapes. High when the boundaries follow concave
/// creases (the minima rule), low when they cut across smooth surface; 0
/// without boundaries. Used to judge split-and-merge moves
/// (RefineOptions::splitMergeCrease) and restarts (RunOptions::restarts).
/// \throw InvalidInput if a labeling's size differs from its graph's node count.
double creaseScore(const std::vector<const DualGraph*>& graphs, const std::vector<Eigen::VectorXi>& labels);

}  // namespace coseg
