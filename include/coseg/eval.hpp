// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file eval.hpp
/// Segmentation metrics against ground truth: the labeling accuracy of the
/// paper (Meng et al. 2013, Eq. 8) and the four measures of Chen, Golovinskiy,
/// Funkhouser, "A Benchmark for 3D Mesh Segmentation" (SIGGRAPH 2009): Rand
/// index, cut discrepancy, Hamming distance, and the global / local
/// consistency errors.
///
/// Conventions shared by every function here:
/// - Labelings are one int per *input* face (the order of the mesh file), with
///   one area per input face (`inputFaceAreas`). Label values need not be
///   contiguous.
/// - Faces whose *truth* label is negative (unlabeled) are ignored by every
///   metric: they carry no area and make no cut.
/// - A negative *predicted* label ("no label") is never mapped to a truth
///   label, so it always counts as wrong in the accuracy; in the partition
///   metrics each negative value is a segment like any other.
/// - Every measure is area weighted: a face counts with its area, a pair of
///   faces with the product of their areas.
#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "coseg/mesh.hpp"

namespace coseg {

/// The value of a measure that was not computed.
inline constexpr double kNotScored = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------------------
// Building blocks

/// Per-input-face areas (#inputFaceCount): the sum of the areas of the
/// triangles each input face was split into.
Eigen::VectorXd inputFaceAreas(const Mesh& mesh);

/// A maximum-weight assignment of rows to columns of a rectangular matrix
/// (Hungarian algorithm with potentials, O(n^2 m) for n = min(#rows, #cols)
/// and m = max). Each row is matched to at most one column and vice versa;
/// min(#rows, #cols) pairs are matched. Weights may be any finite values.
/// Ties are broken deterministically (the same matrix gives the same answer).
/// \return #rows entries: the column of each row, -1 where a row is unmatched
///         (only possible when #rows > #cols).
/// \throw InvalidInput if a weight is not finite.
std::vector<int> maximumWeightAssignment(const Eigen::MatrixXd& weight);

/// The area-overlap (contingency) matrix of two labelings of one shape, from
/// which every partition metric below follows in closed form.
struct LabelOverlap {
  /// The distinct predicted labels on the scored faces, ascending: the rows.
  std::vector<int> predictedLabels;
  /// The distinct truth labels (>= 0), ascending: the columns.
  std::vector<int> truthLabels;
  /// #rows x #cols: total area of the faces carrying (predicted, truth).
  Eigen::MatrixXd area;
  /// Total area of the scored faces (truth >= 0).
  double totalArea = 0;
  /// Sum of the squared face areas of the scored faces: the weight of the
  /// self-pairs (f, f) that the Rand index leaves out.
  double sumSquaredFaceArea = 0;
};

/// \pre area, truth, predicted have the same size (one entry per input face).
/// \throw InvalidInput naming the argument on a size mismatch or a negative
///        or non-finite area.
LabelOverlap labelOverlap(const Eigen::VectorXd& area, const Eigen::VectorXi& truth,
                          const Eigen::VectorXi& predicted);

// ---------------------------------------------------------------------------
// Metrics on one shape (each takes the same three vectors; see labelOverlap)

/// Accuracy (Eq. 8) under a given mapping of predicted labels to truth labels:
/// sum_i a_i delta(mapping(l_i) - t_i) / sum_i a_i over the faces with t_i >= 0.
/// `predictedToTruth[l]` is the truth label of predicted label l, or -1 (no
/// match); labels l outside [0, size) and negative labels are unmatched.
/// Returns 0 when no face is labeled in the truth.
double accuracy(const Eigen::VectorXd& area, const Eigen::VectorXi& truth, const Eigen::VectorXi& predicted,
                const std::vector<int>& predictedToTruth);

/// Eq. 8 under the one-to-one mapping that is best for this shape alone
/// (maximum-weight assignment on its overlap matrix). With more predicted
/// labels than truth labels, the unmatched predicted labels count as wrong.
double accuracyPerShape(const Eigen::VectorXd& area, const Eigen::VectorXi& truth,
                        const Eigen::VectorXi& predicted);

/// 1 - Rand index (Chen et al. 2009, Sec. 4.4): the weight of the unordered
/// pairs of distinct faces {i, j} on which the two labelings disagree (same
/// segment in one, different in the other), over the weight of all pairs,
/// a pair weighing a_i a_j. In closed form from the overlap matrix O with row
/// sums P and column sums T (the self-pairs cancel in the numerator):
///   (sum P_p^2 + sum T_t^2 - 2 sum O_pt^2) / (A^2 - sum a_i^2).
/// With unit areas this is exactly Chen's face-pair count. 0 for one face.
double randIndexError(const Eigen::VectorXd& area, const Eigen::VectorXi& truth,
                      const Eigen::VectorXi& predicted);

/// Hamming distance (Chen et al. 2009, Sec. 4.3, after Huang and Dom 1995),
/// with S1 the prediction and S2 the truth. The directional distance
/// D(S1 => S2) = sum over truth segments T_t of |T_t \ P_best(t)|, P_best(t)
/// the predicted segment that overlaps T_t most.
struct HammingDistance {
  /// Rm = D(S1 => S2) / A: truth area missed by the best-matching predictions.
  double missingRate = 0;
  /// Rf = D(S2 => S1) / A: predicted area outside its best-matching truth segment.
  double falseAlarmRate = 0;
  /// (Rm + Rf) / 2.
  double distance = 0;
};
HammingDistance hammingDistance(const Eigen::VectorXd& area, const Eigen::VectorXi& truth,
                                const Eigen::VectorXi& predicted);

/// Consistency errors (Martin et al. 2001, as in Chen et al. 2009, Sec. 4.4).
/// With R(S, f) the segment of S holding face f, the local refinement error is
/// E(S1, S2, f) = |R(S1, f) \ R(S2, f)| / |R(S1, f)|, and, weighting faces by
/// area (A = total area):
///   GCE = min(sum_f a_f E(S1,S2,f), sum_f a_f E(S2,S1,f)) / A,
///   LCE = sum_f a_f min(E(S1,S2,f), E(S2,S1,f)) / A.
/// Both are 0 when one labeling refines the other.
struct ConsistencyError {
  double global = 0;
  double local = 0;
};
ConsistencyError consistencyError(const Eigen::VectorXd& area, const Eigen::VectorXi& truth,
                                  const Eigen::VectorXi& predicted);

/// The cuts of labelings of one mesh and the geodesic distances between them,
/// for the cut discrepancy (Chen et al. 2009, Sec. 4.1). Built once per mesh
/// (its edges and their lengths), it serves any number of labelings: one
/// shortest-path solve per cut.
///
/// A cut edge of a labeling is a mesh edge between two triangles of positive
/// area, both scored, whose labels differ (any two of its triangles, on a
/// non-manifold edge). Geodesic distances are shortest paths along the mesh
/// edges (Dijkstra, through every edge of the mesh), from every vertex to
/// the nearest vertex of a cut: they never underestimate the distance along
/// the surface, and overestimate it by a few percent where the path runs
/// across the grain of the triangles.
///
/// Thread safety: const methods may be called concurrently.
class CutDistances {
 public:
  explicit CutDistances(const Mesh& mesh);

  /// The cut of one labeling.
  struct Cut {
    /// Indices of the cut edges (into the mesh's edges, ascending).
    std::vector<int> edges;
    /// #V: the geodesic distance of each vertex to the nearest vertex of the
    /// cut; +infinity on a component the cut does not reach; empty when
    /// there is no cut.
    Eigen::VectorXd distance;
  };

  /// \param labels one label per input face.
  /// \param scored per input face, negative where the face is left out (as a
  ///        truth labeling marks unlabeled faces); empty: every face counts.
  /// \throw InvalidInput on a size mismatch.
  Cut cut(const Eigen::VectorXi& labels, const Eigen::VectorXi& scored = {}) const;

  /// CD(a, b) = (DCD(a => b) + DCD(b => a)) / avgRadius, DCD(x => y) the mean,
  /// over the points of x's cut edges (by length), of their geodesic distance
  /// to y's cut, with the distance linear along each edge between its two
  /// vertices' values (so an edge of both cuts is at 0). Points on a
  /// component y's cut does not reach have no distance and are left out.
  /// 0 when neither has a cut; NaN when exactly one has none, or no point of
  /// one reaches the other.
  double discrepancy(const Cut& a, const Cut& b) const;

  /// avgRadius: the mean Euclidean distance from a point of the surface to
  /// its area centroid (3-point rule per triangle, exact for quadratics).
  double averageRadius() const { return averageRadius_; }

 private:
  int vertexCount_ = 0, inputFaceCount_ = 0;
  std::vector<int> triangleInputFace_;
  Eigen::VectorXd triangleArea_;
  /// Undirected edges: endpoints, length, and their triangles (CSR).
  std::vector<int> edgeU_, edgeV_;
  std::vector<double> edgeLength_;
  std::vector<int> edgeTriangleOffset_, edgeTriangle_;
  /// Vertex adjacency through the edges (CSR): neighbour and edge index.
  std::vector<int> vertexOffset_, vertexNeighbor_, vertexEdge_;
  double averageRadius_ = 0;

  double directional(const Cut& from, const Cut& to) const;
};

/// Cut discrepancy of a prediction against a truth labeling (both one label
/// per input face; faces with truth < 0 are left out of both cuts):
/// `CutDistances(mesh).discrepancy` of the two cuts.
/// \throw InvalidInput on a size mismatch.
double cutDiscrepancy(const Mesh& mesh, const Eigen::VectorXi& truth, const Eigen::VectorXi& predicted);

// ---------------------------------------------------------------------------
// The human segmentations of the benchmark

/// A labeling scored against the several segmentations that people drew for
/// its mesh (Chen et al. 2009): each measure is computed against every human
/// segmentation and averaged over them. The labeling is compared as its
/// connected pieces (`connectedPieces`), since human segments are regions: a
/// label covering four legs is four segments. NaN where not computed.
struct HumanScore {
  /// Human segmentations scored against (0: none, every measure NaN).
  int segmentations = 0;
  /// 1 - Rand index over the pairs of input faces, each pair counting 1,
  /// as Chen defines it.
  double randIndexError = kNotScored;
  /// The same with a pair weighing the product of the faces' areas.
  double randIndexErrorArea = kNotScored;
  /// Unweighted, on the labels as they are (not split into pieces).
  double randIndexErrorLabels = kNotScored;
  /// `CutDistances::discrepancy`, averaged over the segmentations where it
  /// is defined.
  double cutDiscrepancy = kNotScored;
  /// Hamming distance and its missing / false-alarm rates, area weighted
  /// (`hammingDistance`, the human segmentation as the truth).
  double hammingRm = kNotScored, hammingRf = kNotScored, hamming = kNotScored;
  /// Global and local consistency errors, area weighted (`consistencyError`).
  double gce = kNotScored, lce = kNotScored;
};

/// Scores `predicted` (one label per input face) against the human
/// segmentations `human` of `mesh` (each one 0-based segment per input face).
/// Returns segmentations = 0 and NaN measures when `human` is empty.
/// \throw InvalidInput naming the segmentation on a size mismatch.
HumanScore scoreAgainstHumans(const Mesh& mesh, const Eigen::VectorXi& predicted,
                              const std::vector<Eigen::VectorXi>& human);

/// Each measure's mean over the scores where it is defined (NaN where it is
/// nowhere); `segmentations` is the sum.
HumanScore meanHumanScore(const std::vector<HumanScore>& scores);

// ---------------------------------------------------------------------------
// A set of shapes

/// The labelings of one shape of the set. Vectors have one entry per input face.
struct ShapeLabels {
  std::string name;
  /// Geometry, needed for the cut discrepancy (NaN when null) and the human
  /// segmentations. Not owned.
  const Mesh* mesh = nullptr;
  /// Per-input-face areas (`inputFaceAreas`).
  Eigen::VectorXd area;
  Eigen::VectorXi truth;
  Eigen::VectorXi predicted;
  /// The human segmentations of the mesh (`readHumanSegmentations`), each
  /// one segment per input face; empty: none (`ShapeScore::human` is NaN).
  std::vector<Eigen::VectorXi> human;
  /// Set to make the shape count as failed with this message (a loader that
  /// could not read its files); the vectors are then not looked at.
  std::string error;
};

/// The scores of one shape. Measures are NaN where the shape is not scored.
struct ShapeScore {
  std::string name;
  /// Eq. 8 under the one mapping of the whole set (`SetScore::mapping`).
  double accuracy = 0;
  /// Eq. 8 under the set's many-to-one mapping (`SetScore::manyToOneMapping`).
  double accuracyManyToOne = 0;
  /// Eq. 8 under this shape's own best mapping.
  double accuracyPerShape = 0;
  double randIndexError = 0;
  double cutDiscrepancy = 0;
  double hammingRm = 0, hammingRf = 0, hamming = 0;
  double gce = 0, lce = 0;
  /// Against the human segmentations (`scoreAgainstHumans`).
  HumanScore human;
  /// Input faces and their total scored area (truth >= 0).
  int faceCount = 0;
  double scoredArea = 0;
  /// Non-empty if the shape was not scored (missing prediction, face-count
  /// mismatch, no labeled face, ...): then it is left out of every mean.
  std::string error;
};

/// Options for `evaluateSet`.
struct EvaluateOptions {
  /// Compute the cut discrepancy (the only metric that needs geometry and
  /// time: about as long as loading the mesh).
  bool cutDiscrepancy = true;
  /// Only the set mapping and Eq. 8's accuracy (SetScore::accuracy and each
  /// shape's accuracy); every other measure is NaN. What a scorer called at
  /// every refinement iteration needs: on PSB Chair the full set of
  /// measures took a third of `coseg bench`'s time (30.9 s -> 20.6 s).
  bool accuracyOnly = false;
};

/// The scores of a set. Every measure is the plain mean over the scored
/// shapes, so each shape counts equally, as in the paper ("We then average the
/// labeling accuracies over all shapes", Sec. 5): `accuracy` is the mean of
/// the per-shape accuracies under the single set mapping. `cutDiscrepancy`
/// is the mean over the shapes where it is defined; so is each measure of
/// `human`, over the shapes that have human segmentations.
struct SetScore {
  double accuracy = 0;
  /// The mean of the shapes' accuracy under `manyToOneMapping`: what a k
  /// other than the truth's scores when extra clusters split true parts
  /// (never below `accuracy`).
  double accuracyManyToOne = 0;
  double accuracyPerShape = 0;
  double randIndexError = 0;
  double cutDiscrepancy = 0;
  double hammingRm = 0, hammingRf = 0, hamming = 0;
  double gce = 0, lce = 0;
  /// Means of the shapes' human scores; `human.segmentations` is their sum.
  HumanScore human;
  int scoredCount = 0;
  int failedCount = 0;
  /// In input order, failed ones included.
  std::vector<ShapeScore> shapes;
  /// The one-to-one mapping of the set: mapping[l] is the truth label of
  /// predicted label l, -1 if l is unmatched or unused. It maximizes
  /// sum over shapes of O_s / A_s (each shape's overlap matrix over its own
  /// scored area, so every shape weighs the same), by `maximumWeightAssignment`.
  std::vector<int> mapping;
  /// The many-to-one mapping of the set: manyToOneMapping[l] is the truth
  /// label that predicted label l overlaps most on the same weights (the
  /// lowest on ties), -1 if l is unused; several labels may share one.
  std::vector<int> manyToOneMapping;
  /// Names of the truth labels where the ground truth has them (Labeled
  /// format: truthPartNames[t] is the part of truth label t); else empty.
  std::vector<std::string> truthPartNames;
};

/// Scores every shape and the set. Problems with one shape (a set `error`,
/// vectors of different sizes, a mesh whose inputFaceCount differs, no face
/// labeled in the truth, human segmentations of the wrong size or without
/// a mesh) make that shape's `error`, not an exception.
/// Deterministic; shapes are scored in parallel.
SetScore evaluateSet(const std::vector<ShapeLabels>& shapes, const EvaluateOptions& options = {});

/// A human-readable table: one row per shape, the means, the failures and
/// the mapping; then, where shapes have human segmentations, a second table
/// of their human scores.
std::string formatScoreTable(const SetScore& score);

/// The score as one line of JSON: {"accuracy":..,"accuracy_many_to_one":..,"accuracy_per_shape":..,
/// "rand_index_error":..,"cut_discrepancy":..,"hamming_rm":..,"hamming_rf":..,
/// "hamming":..,"gce":..,"lce":..,"human_segmentations":n,
/// "human_rand_index_error":..,"human_rand_index_error_area":..,
/// "human_rand_index_error_labels":..,"human_cut_discrepancy":..,
/// "human_hamming_rm":..,"human_hamming_rf":..,"human_hamming":..,
/// "human_gce":..,"human_lce":..,"scored":n,"failed":n,"mapping":[..],
/// "truth_part_names":[..],"shapes":[{"name":..,"accuracy":..,...,"error":..}]}.
/// NaN is written as null.
std::string scoreToJson(const SetScore& score);

}  // namespace coseg
