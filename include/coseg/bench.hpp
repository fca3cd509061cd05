// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file bench.hpp
/// `coseg bench`: the whole method with its defaults on every category of a
/// labeled data set, scored with `coseg eval`'s metrics, beside the paper's
/// numbers. k for a category is the number of ground-truth labels present in it
/// (after merging parts, with a labeling scheme).
#include <map>
#include <set>
#include <string>
#include <vector>

#include <limits>

#include "coseg/dataset.hpp"
#include "coseg/eval.hpp"
#include "coseg/pipeline.hpp"

namespace coseg {

struct BenchOptions {
  /// Categories (sub-folders) to run; empty = every sub-folder, in name order.
  std::vector<std::string> categories;
  /// Use only the first N shapes of each category (0 = all).
  int maxShapes = 0;
  /// The paper's Table 1 (category,dataset,accuracy_percent); "" = none.
  std::string paperCsv;
  /// A coarser labeling scheme (`readLabelScheme`'s CSV) applied to the
  /// ground truth before k is counted and the results scored; "" = the data's
  /// own labels. A category it names that is not a folder of the data, or a
  /// part that no shape of its category has (unless `maxShapes` leaves shapes
  /// out), is an error.
  std::string labelScheme;
  /// A folder of the benchmark's human segmentations, `<humanDir>/<id>/<id>_<n>.seg`
  /// (`readHumanSegmentations`): each category is also scored against them
  /// (`BenchResult::human`); "" = not. Every file is read before the first
  /// category runs, so a missing or wrong-length one refuses the whole run.
  std::string humanDir;
  /// Choose k per category (`coseg bench --auto-k`, in the range of
  /// run.clusterCount) instead of taking the number of truth labels.
  bool autoClusters = false;
  /// A labeling scheme as `labelScheme`, for two levels at once: each
  /// category it names is run at its own labels' k, and the coarser level
  /// (clusterHierarchy, refine.hpp) with as many parts as the scheme leaves
  /// is scored against the merged truth (BenchResult::coarse). Not with
  /// `labelScheme`. "" = not.
  std::string levelsScheme;
  /// N > 0: also label the last N shapes of each category (in name order)
  /// with the model of the others (`coseg apply`), and score them with the
  /// others' set mapping, beside their score in the run of all shapes
  /// (BenchResult::heldOut). 0 = not.
  int heldOut = 0;
  /// Also measure the objective (`coseg bench --objective`,
  /// BenchResult::objective): the truth's against the run's, and a run
  /// started from the truth. Not with autoClusters.
  bool objective = false;
  /// The method's options; clusters is set per category (0 with autoClusters).
  RunOptions run;
};

/// With BenchOptions::objective: whether the objective the refinement
/// lowers (refineObjective, refine.hpp) prefers the truth to the run's
/// labels. The truth is mapped one to one to the run's clusters by the
/// set mapping (SetScore::mapping), a truth label it leaves out (the run
/// emptied a cluster) to the lowest cluster left; a face the truth leaves
/// unlabeled takes the run's label. NaN where not measured.
struct ObjectiveScore {
  bool measured = false;
  /// The objective of the mapped truth, and of the run's final labels
  /// (lower is better).
  double truth = std::numeric_limits<double>::quiet_NaN();
  double run = std::numeric_limits<double>::quiet_NaN();
  /// A refinement (refinePrepared: the iterations, moves and context pass
  /// of the run's options) started from the mapped truth: the objective
  /// where it ends and its accuracy (Eq. 8 under its own set mapping).
  double fromTruth = std::numeric_limits<double>::quiet_NaN();
  double fromTruthAccuracy = std::numeric_limits<double>::quiet_NaN();
  /// partLevelObjective (refine.hpp) of the mapped truth and of the run's
  /// labels: a term the refinement does not have yet (lower is better).
  double partTruth = std::numeric_limits<double>::quiet_NaN();
  double partRun = std::numeric_limits<double>::quiet_NaN();
  /// Faces of the set, for objectives per face.
  double faces = 0;
  /// Seconds of the measure (descriptors from the cache, the objectives and
  /// the run from the truth).
  double seconds = std::numeric_limits<double>::quiet_NaN();
  /// truth < run: the objective prefers the truth to the run's labels.
  bool truthBetter() const { return truth < run; }
};

/// The objective measure of one category (BenchOptions::objective): `set`
/// the category, `run` its options (k set), `result` the run's labels and
/// `final` their score. \throw InvalidInput when there are more truth
/// labels than clusters.
ObjectiveScore scoreObjective(const LabeledSet& set, const RunOptions& run, const CoSegmentation& result,
                              const SetScore& final);

/// With BenchOptions::heldOut: how the held-out shapes fare labeled by the
/// model of the others, against co-segmented with them. Accuracies are the
/// held-out shapes' mean Eq. 8 (fractions); NaN where not measured.
struct HeldOutScore {
  int shapes = 0;
  /// The set accuracy of the run of the other shapes alone.
  double solvedAccuracy = std::numeric_limits<double>::quiet_NaN();
  /// In the run of all shapes, under its set mapping.
  double togetherAccuracy = std::numeric_limits<double>::quiet_NaN();
  /// Labeled by the others' model, under the others' set mapping.
  double appliedAccuracy = std::numeric_limits<double>::quiet_NaN();
  /// Wall seconds of the labeling per held-out shape, descriptors included,
  /// and the descriptors' share of it.
  double applySecondsPerShape = std::numeric_limits<double>::quiet_NaN();
  double descriptorSecondsPerShape = std::numeric_limits<double>::quiet_NaN();
};

/// One category's result; the JSON Lines keys are given in `benchJsonLine`.
struct BenchResult {
  std::string category;
  int shapes = 0;
  double faces = 0;  ///< mean input faces per shape
  int clusters = 0;
  /// The number of ground-truth labels in the category (the k given without
  /// `autoClusters`).
  int truthClusters = 0;
  /// With `autoClusters`: the choice and every candidate's score.
  ClusterCountChoice clusterCount;
  /// Clusters that hold at least kVanishedShare of the area at the end (the
  /// refinement can empty one).
  int clustersUsed = 0;
  /// The smallest cluster's share of the area at the end, and the smallest
  /// ground-truth part's (clusterAreaShares, means of per-shape shares).
  double smallestClusterShare = 0, smallestTruthShare = 0;
  /// Clusters that end with less than half the smallest ground-truth part's
  /// share: requested parts the run did not find.
  int partsMissing = 0;
  /// randIndexError is against the semantic labels of the data.
  double accuracy = 0, accuracyPerShape = 0, randIndexError = 0, initialAccuracy = 0;
  /// Accuracy under the many-to-one mapping (SetScore::accuracyManyToOne).
  double accuracyManyToOne = 0;
  /// Against the human segmentations (`scoreAgainstHumans`, means over the
  /// shapes), with `BenchOptions::humanDir`; else NaN.
  HumanScore human;
  /// The method's time, from loading the category to its score; scoring
  /// against the human segmentations is not counted.
  double seconds = 0, peakRssMib = 0;
  /// The run's wall seconds by stage (graph, descriptors, patches, initial,
  /// refine; total is the run's own, without loading and scoring).
  StageSeconds stageSeconds;
  /// The run's memory estimate (estimatePeakBytes), in MiB, for comparison
  /// with peakRssMib.
  double estimatedPeakMib = 0;
  /// The paper's accuracy (fraction) for this category, NaN if unknown.
  double paperAccuracy = 0;
  /// BenchOptions::heldOut's measure (shapes 0: not measured).
  HeldOutScore heldOut;
  /// BenchOptions::objective's measure.
  ObjectiveScore objective;
  /// BenchOptions::levelsScheme's coarser level: its k (0: not measured),
  /// and its accuracies against the merged truth.
  struct Coarse {
    int clusters = 0;
    double accuracy = std::numeric_limits<double>::quiet_NaN();
    double accuracyPerShape = std::numeric_limits<double>::quiet_NaN();
    /// The seconds of the hierarchy and its scoring' labels (not the scoring).
    double seconds = std::numeric_limits<double>::quiet_NaN();
  } coarse;
};

/// The held-out measure of one category (BenchOptions::heldOut): `set` the
/// category, `run` its options (k set), `together` the score of the run of
/// all its shapes. \throw InvalidInput if fewer than 2 shapes would be left.
HeldOutScore scoreHeldOut(const LabeledSet& set, const RunOptions& run, const SetScore& together, int heldOut,
                          const ProgressCallback& progress = {});

/// `coseg bench --labeled`'s protocols (docs/guided.md). Shapes are taken
/// in the order `coseg run` reads a folder (natural name order).
enum class GuidedProtocol {
  /// Each of the first 5 shapes in turn is the labeled one, with its truth.
  One,
  /// The groups of shapes 1-3, 4-6, ..., 13-15.
  Three,
  /// The shapes of One, but for each part only the kStrokeShare of its
  /// faces nearest its innermost face (strokeLabels).
  Strokes,
};
std::string guidedProtocolName(GuidedProtocol p);
/// "1", "3" or "strokes". \throw InvalidInput.
GuidedProtocol parseGuidedProtocol(const std::string& text);

/// The share of a part's faces that the strokes protocol labels.
inline constexpr double kStrokeShare = 0.05;

/// The strokes of a labeled shape: for each part of `truth` (per input
/// face, -1 unlabeled), the `share` of its faces (at least one) nearest its
/// innermost face (the farthest from the part's boundary, along the
/// surface) keep their label, walking through the part; the rest are -1.
Eigen::VectorXi strokeLabels(const Mesh& mesh, const Eigen::VectorXi& truth, double share);

/// The protocol's choices of labeled shapes (indices) for a category of
/// `shapes` shapes. \throw InvalidInput when too few shapes are left.
std::vector<std::vector<int>> guidedChoices(GuidedProtocol protocol, int shapes);

/// One guided run of the protocol on `set`: the shapes `labeled` get their
/// truth (or its strokes) as `<id>_labels.txt` files in `folder` (made
/// anew, and removed after), which the run reads with readGuide as `coseg
/// run --labeled` does; nothing else of the truth reaches it. Returns per
/// shape, per input face, the run's labels numbered as the truth numbers
/// its parts (-1: a part the truth lacks); `result` and `partNames`, when
/// given, receive the run and the guide's part names; `reuse` is
/// coSegmentGuided's.
std::vector<Eigen::VectorXi> guidedBenchRun(const LabeledSet& set, const std::vector<int>& labeled,
                                            GuidedProtocol protocol, const RunOptions& run, const std::string& folder,
                                            const ProgressCallback& progress = {}, CoSegmentation* result = nullptr,
                                            std::vector<std::string>* partNames = nullptr,
                                            GuidedStartCache* reuse = nullptr);

/// One choice of the guided protocol: the labeled shapes' ids, the mean
/// accuracy (Eq. 8, by part name, no mapping) over the other shapes, the
/// truth parts of the other shapes that the labels lack (counted wrong),
/// and the run's wall seconds.
struct GuidedBenchChoice {
  std::vector<std::string> labeled;
  double accuracy = 0, seconds = 0;
  /// The mean Rand index error against the human segmentations on the
  /// other shapes (BenchOptions::humanDir; NaN without).
  double humanRandIndexError = std::numeric_limits<double>::quiet_NaN();
  std::set<std::string> missingParts;
};

/// One category under a guided protocol; the JSON Lines keys are given in
/// `guidedBenchJsonLine`.
struct GuidedBenchResult {
  std::string category;
  GuidedProtocol protocol = GuidedProtocol::One;
  int shapes = 0;
  std::vector<GuidedBenchChoice> choices;
  /// The mean, lowest and highest accuracy over the choices.
  double accuracy = 0, accuracyMin = 0, accuracyMax = 0;
  /// The choices' mean humanRandIndexError (NaN without human segmentations).
  double humanRandIndexError = std::numeric_limits<double>::quiet_NaN();
  std::set<std::string> partsMissingFromLabels;
  /// The seconds of a whole guided run of the category with a cold
  /// descriptor cache (the first choice of the first protocol) and with a
  /// warm one (its second choice); the other choices reuse the set's
  /// unsupervised restarts. The peak memory.
  double secondsCold = 0, secondsWarm = 0, peakRssMib = 0;
};

/// The guided protocols on one loaded category, one result each.
std::vector<GuidedBenchResult> runGuidedCategory(const LabeledSet& set, const std::string& category,
                                                 const std::vector<GuidedProtocol>& protocols,
                                                 const BenchOptions& options, const ProgressCallback& progress = {});

/// The categories of `dataDir` to run: `given`, or every sub-folder in
/// name order. \throw IoError for a missing folder or category.
std::vector<std::string> benchCategories(const std::string& dataDir, const std::vector<std::string>& given);

/// `coseg bench --labeled`: the protocols on every category (options.categories,
/// maxShapes and run as runBench takes them). `onResult` is called after each.
std::vector<GuidedBenchResult> runGuidedBench(const std::string& dataDir, const std::vector<GuidedProtocol>& protocols,
                                              const BenchOptions& options,
                                              const std::function<void(const GuidedBenchResult&)>& onResult = {},
                                              const ProgressCallback& progress = {});

/// One JSON object with exactly the keys category, protocol, shapes,
/// accuracy, accuracy_min, accuracy_max, parts_missing_from_labels,
/// human_rand_index_error (null without human segmentations), seconds_cold,
/// seconds_warm, peak_rss_mib and choices (each {labeled, accuracy,
/// human_rand_index_error, seconds, parts_missing_from_labels}); accuracies
/// and errors as fractions.
std::string guidedBenchJsonLine(const GuidedBenchResult& r);

/// The paper's accuracies by category, as fractions. \throw IoError.
std::map<std::string, double> readPaperTable(const std::string& csvPath);

/// Runs every category. `onResult` is called after each one (to print a row
/// as soon as it is known). \throw IoError for a missing data folder or
/// category, or (before any category runs) a missing or unreadable human
/// segmentation, naming the file.
std::vector<BenchResult> runBench(const std::string& dataDir, const BenchOptions& options,
                                  const std::function<void(const BenchResult&)>& onResult = {},
                                  const ProgressCallback& progress = {});

/// One JSON object with exactly the keys category, shapes, faces, clusters,
/// clusters_used, smallest_cluster_share, smallest_truth_share,
/// parts_missing, truth_clusters, cluster_count (clusterCountJson, null
/// without autoClusters), accuracy, accuracy_many_to_one, accuracy_per_shape,
/// rand_index_error, initial_accuracy, seconds,
/// peak_rss_mib, human_segmentations, human_rand_index_error,
/// human_rand_index_error_area, human_rand_index_error_labels,
/// human_cut_discrepancy, human_hamming_rm, human_hamming_rf, human_hamming,
/// human_gce, human_lce, held_out, coarse, objective (accuracies and errors as fractions in
/// [0, 1]; the human measures null without human segmentations; held_out
/// null, or {shapes, solved_accuracy, together_accuracy, applied_accuracy,
/// apply_seconds_per_shape, descriptor_seconds_per_shape}; coarse null, or
/// {clusters, accuracy, accuracy_per_shape, seconds}; objective null, or
/// {truth, run, truth_better, from_truth, from_truth_accuracy, part_truth,
/// part_run, faces, seconds}).
std::string benchJsonLine(const BenchResult& r);

/// The table header, one row, and the mean row; `withHuman` adds the main
/// measures against the human segmentations.
std::string benchTableHeader(bool withPaper, bool withHuman = false);
std::string benchTableRow(const BenchResult& r, bool withPaper, bool withHuman = false);
std::string benchTableMean(const std::vector<BenchResult>& results, bool withPaper, bool withHuman = false);

}  // namespace coseg
