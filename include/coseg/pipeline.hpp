// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file pipeline.hpp
/// The whole method, end to end (paper, Fig. 2): per shape the dual graph,
/// descriptors and primitive patches; the initial co-segmentation over all
/// patches of all shapes; the iterative multi-label optimization. Plus what
/// `coseg run` needs around it: collecting inputs, the descriptor cache, and
/// writing the outputs.
#include <Eigen/Core>
#include <atomic>
#include <functional>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "coseg/cluster_count.hpp"
#include "coseg/common_options.hpp"
#include "coseg/descriptors.hpp"
#include "coseg/dual_graph.hpp"
#include "coseg/guided.hpp"
#include "coseg/initial.hpp"
#include "coseg/mesh.hpp"
#include "coseg/patches.hpp"
#include "coseg/refine.hpp"

namespace coseg {

class Checkpoint;

/// Everything `coseg run` can set. k, the seed and the iteration count are
/// the CommonOptions fields; each stage's own knobs are in its options
/// struct. `coseg run --print-defaults` prints them all (docs/cli.md).
/// clusters = 0 chooses k (`-k auto`) by `clusterCount` before the restarts.
struct RunOptions : CommonOptions {
  /// Runs of the initial co-segmentation and the refinement, each with its
  /// own seed (the first with `seed`) and its own primitive patches; the one
  /// whose final labels have the highest crease score (creaseScore,
  /// refine.hpp: boundaries on concave creases) is kept. 1 = one run.
  int restarts = 3;
  /// Folder for cached descriptors ("" = no cache). A cached file is reused
  /// when the mesh's contents and the descriptor options are unchanged.
  std::string descriptorCache;
  DescriptorOptions descriptors;
  OverSegmentationOptions patches;
  InitialOptions initial;
  /// How k is chosen when clusters is 0 (cluster_count.hpp).
  ClusterCountOptions clusterCount;
  /// The refinement's tightnessPrior is 7 here (0 in RefineOptions): the
  /// prior that the 7 descriptor columns a run does not weigh used to give
  /// the models as columns of zeros (refine.hpp; docs/defaults.md).
  RefineOptions refine = [] {
    RefineOptions r;
    r.tightnessPrior = 7;
    return r;
  }();
  /// A guided run's knobs (`--labeled`, coSegmentGuided).
  GuidedOptions guided;
};

/// Named sets of defaults (`--preset`).
enum class Preset {
  /// coseg's own defaults (RunOptions as constructed).
  Default,
  /// The published method as written (Meng et al. 2013, sections 4-6): the
  /// paper's four descriptors at its weights in each stage, its initial
  /// stage (Eq. 3 with one global sigma), GMMs of K = 3 components, and the
  /// iteration of section 5 alone, once. Where the paper is silent (omega,
  /// feature scaling, the over-segmentation) coseg's choices stay. Its
  /// stopping rule, which reads the ground truth (accuracy >= 0.9), is left
  /// out: the iteration stops on the changed area or the iteration count.
  Paper,
};

/// The preset named `name` ("default" or "paper"). \throw InvalidInput.
Preset parsePreset(const std::string& name);

/// Sets every method option of `options` to the preset's, keeping k, the
/// seed, the iteration count and the descriptor cache.
void applyPreset(RunOptions& options, Preset preset);

/// Wall seconds per stage.
struct StageSeconds {
  /// clusterCount: choosing k (`-k auto`; 0 when k is given).
  double graph = 0, descriptors = 0, patches = 0, clusterCount = 0, initial = 0, refine = 0, total = 0;
};

struct CoSegmentation {
  /// The k of the run: RunOptions::clusters, or the one chosen.
  int clusters = 0;
  /// With clusters = 0 in the options (`-k auto`): the choice and every
  /// candidate's score; else empty (clusters 0, no candidates).
  ClusterCountChoice clusterCount;
  /// Per shape, per triangle: the initial co-segmentation (clusters of patches).
  std::vector<Eigen::VectorXi> initialLabels;
  /// Per shape, per triangle: the final labels, in [0, clusters).
  std::vector<Eigen::VectorXi> labels;
  /// Per shape: the number of primitive patches.
  std::vector<int> patchCounts;
  /// One record per refinement iteration.
  std::vector<IterationRecord> iterations;
  /// Accuracy of the initial labels when a scorer was given (else NaN).
  double initialAccuracy = 0;
  StageSeconds seconds;
  /// One record per run (RunOptions::restarts), in order.
  struct Restart {
    uint64_t seed = 0;
    /// creaseScore of the run's final labels; in a guided run, the referee's
    /// score instead: its agreement with the labeled faces (clusterParts).
    double crease = 0;
    /// Its last iteration's energy (NaN without iterations).
    double energy = 0;
  };
  std::vector<Restart> restarts;
  /// Index in `restarts` of the run kept (the first of highest score).
  int chosenRestart = 0;
  /// A guided run's (coSegmentGuided), empty otherwise: the shapes with
  /// labeled faces; per shape, per triangle, the confidence (GuidedResult);
  /// per shape its mean, and the share of its area in clusters of the
  /// unsupervised start that hold no labeled face (a part the labeled
  /// shapes lack); the shapes where that share reaches
  /// GuidedOptions::warnShare.
  std::vector<int> labeledShapes;
  std::vector<Eigen::VectorXd> confidence;
  std::vector<double> fit, unlabeledShare;
  std::vector<int> warned;
  /// A guided run's start ("clusters": the unsupervised start's named
  /// clusters, or the labeled faces' models where there is no such start;
  /// "transfer": the parts carried over by correspondence) and how well
  /// each start's labels carry back to the labeled shapes (carryBack,
  /// guided.hpp; NaN where that start did not run, and outside guided runs).
  std::string guidedStart = "clusters";
  double carryBackClusters = std::numeric_limits<double>::quiet_NaN();
  double carryBackTransfer = std::numeric_limits<double>::quiet_NaN();
};

/// Reports progress: a stage name, items done, items in all.
using ProgressCallback = std::function<void(const std::string& stage, int done, int total)>;
/// Scores a labeling of the set (per shape, per triangle), e.g. accuracy
/// against ground truth; used to record accuracy per iteration.
using SetScorer = std::function<double(const std::vector<Eigen::VectorXi>&)>;

/// A run's stop flag (CancelFlag, errors.hpp) is read between steps:
/// between the stages of a shape, between the initial co-segmentation and
/// the refinement, between restarts, and in the refinement between
/// iterations and shapes; a step under way (one shape's descriptors, one
/// shape's graph cut) runs to its end.

/// What the per-shape stages compute for one mesh: its dual graph, per-face
/// descriptors and primitive patches.
struct PreparedShape {
  /// In the set frame: the mesh's unit frame scaled by its unit over the
  /// set's largest, so that shapes keep their files' relative sizes for the
  /// set-wide stages (descriptors and patches are computed before, in the
  /// unit frame). With several processes (spread.hpp), a shape another
  /// process owns keeps only its areas (`area`, `totalArea`), as its
  /// descriptors keep only their column names and its patches only their
  /// counts (`patchOfTriangle` empty).
  DualGraph graph;
  FaceDescriptors descriptors;
  /// The first run's patches (RunOptions::restarts), drawn with the run's
  /// seed; what `-k auto` and coseg.json's patch counts use.
  OverSegmentation patches;
  /// Runs 2, 3, ... of the restarts (restarts - 1 entries): each run's own
  /// patches, drawn with that run's seed.
  std::vector<OverSegmentation> restartPatches;
};

/// Every knob of `options`, by stage, as JSON (`coseg run --print-defaults`
/// prints it; coseg.json records it as "options").
nlohmann::json runOptionsJson(const RunOptions& options);
/// The inverse of runOptionsJson: every knob read back from `j`, so that
/// runOptionsFromJson(runOptionsJson(o)) equals o (the descriptors as
/// neededDescriptors gives them). \throw InvalidInput naming the key that is
/// missing, mistyped or not a known value ("options.refine.smoothness: is
/// missing").
RunOptions runOptionsFromJson(const nlohmann::json& j);

/// options.descriptors with only the families that the initial stage or the
/// refinement gives a weight > 0 left to compute: a family of weight 0 would
/// carry nothing.
DescriptorOptions neededDescriptors(const RunOptions& options);

/// Checks a run's options against its meshes, once, before any work: at
/// least 2 shapes, k >= 2 and no more than the patches and triangles allow
/// (with k = 0, the range of `clusterCount` instead), iterations and
/// restarts in range. \throw InvalidInput naming the flag.
void validateRunOptions(const std::vector<Mesh>& meshes, const RunOptions& options);

/// Runs the per-shape stages on every mesh (in parallel, deterministically);
/// without `withPatches`, no patches (a guided run needs none).
/// `seconds`, when given, receives the wall time of the graph, descriptor
/// and patch stages. `checkpoint`, when given (`coseg run --resume`),
/// gives the shapes it kept and keeps each shape as it is done.
/// \throw Cancelled when `cancel` is set (CancelFlag).
std::vector<PreparedShape> prepareShapes(const std::vector<Mesh>& meshes, const RunOptions& options,
                                         const ProgressCallback& progress = {},
                                         const std::vector<std::string>& meshFiles = {},
                                         StageSeconds* seconds = nullptr, const CancelFlag* cancel = nullptr,
                                         bool withPatches = true, const Checkpoint* checkpoint = nullptr);

/// The iterative refinement alone (paper, section 5) of prepared shapes from
/// the per-triangle labels `start` (-1 = unlabeled), with options.refine and
/// the CommonOptions of `options`; what coSegmentPrepared runs after the
/// initial co-segmentation. \throw Cancelled when `cancel` is set.
RefineResult refinePrepared(const std::vector<PreparedShape>& shapes, const std::vector<Eigen::VectorXi>& start,
                            const RunOptions& options, const SetScorer& scorer = {},
                            const CancelFlag* cancel = nullptr);

/// The set-wide stages (initial co-segmentation and refinement) on shapes
/// already prepared with `prepareShapes`; lets several settings of those
/// stages share one preparation. \throw Cancelled when `cancel` is set.
CoSegmentation coSegmentPrepared(const std::vector<Mesh>& meshes, const std::vector<PreparedShape>& shapes,
                                 const RunOptions& options, const SetScorer& scorer = {},
                                 const ProgressCallback& progress = {}, const CancelFlag* cancel = nullptr);

/// The choice of k (cluster_count.hpp) on shapes already prepared, with
/// options.initial, options.clusterCount and options.seed.
ClusterCountChoice chooseClusterCountPrepared(const std::vector<PreparedShape>& shapes, const RunOptions& options);

struct CosegModel;  // model.hpp

/// Co-segments `meshes` into `options.clusters` parts (0: k chosen first).
/// `meshFiles`, when not empty, gives the file each mesh came from (for the
/// descriptor cache key). `model`, when given, receives the model of the
/// result (buildModel, model.hpp: what `coseg apply` labels new shapes with);
/// its fit counts in seconds.total. `checkpoint`, when given (`coseg run
/// --resume`, checkpoint.hpp), gives what an interrupted run of the same
/// inputs and options kept, and keeps each shape and restart as it ends:
/// the labels are those of a run never interrupted.
/// \throw InvalidInput for fewer than 2 shapes, k < 2, or k above the
///        patches available; Cancelled when `cancel` is set (CancelFlag).
CoSegmentation coSegment(const std::vector<Mesh>& meshes, const RunOptions& options,
                         const SetScorer& scorer = {}, const ProgressCallback& progress = {},
                         const std::vector<std::string>& meshFiles = {}, const CancelFlag* cancel = nullptr,
                         CosegModel* model = nullptr, const Checkpoint* checkpoint = nullptr);

/// The unsupervised restarts of a set, by their k, for guided runs of the
/// same shapes with the same options: they do not depend on the labels,
/// only the choice among them does (`coseg bench --labeled` runs five
/// choices of labeled shapes on each category).
struct GuidedStartCache {
  std::map<int, std::vector<std::vector<Eigen::VectorXi>>> runs;
};

/// The guided co-segmentation of `meshes` (`coseg run --labeled`;
/// guided.hpp): k = guide.parts() (options.clusters must be 0 or agree),
/// the labeled faces keep their labels (docs/guided.md). The descriptors
/// are computed at options.guided.weights as well. `model`, when given,
/// receives the model of the result with the guide's part names; `reuse`
/// keeps the unsupervised restarts for another call on the same shapes and
/// options. Arguments as coSegment (the checkpoint keeps the shapes and the
/// start's restarts; the guided refinement after them runs again).
/// \throw InvalidInput for a guide of another size, a labeling of another
///        face count, or a k that disagrees; as guidedCoSegment.
CoSegmentation coSegmentGuided(const std::vector<Mesh>& meshes, const Guide& guide, const RunOptions& options,
                               const SetScorer& scorer = {}, const ProgressCallback& progress = {},
                               const std::vector<std::string>& meshFiles = {}, const CancelFlag* cancel = nullptr,
                               CosegModel* model = nullptr, GuidedStartCache* reuse = nullptr,
                               const Checkpoint* checkpoint = nullptr);

/// The mesh files named by `inputs`: each a mesh file, a folder whose mesh
/// files (.off .obj .ply .stl .gltf .glb) are taken in natural name order
/// ("2" before "10"), or `@LIST`: a text file naming one mesh file or folder
/// per line (blank lines and `#` comments skipped; relative paths are taken
/// from the list's folder), as large collections are kept.
/// \throw IoError for a path that does not exist, an unknown extension, a
/// folder with no mesh, or a list with none (naming the list and the line).
std::vector<std::string> collectMeshFiles(const std::vector<std::string>& inputs);

/// The descriptor cache of `coseg run` and Python's `cosegment` when none is
/// given: $XDG_CACHE_HOME/coseg/descriptors, else ~/.cache/coseg/descriptors;
/// "" (no cache) when neither variable is set.
std::string defaultDescriptorCacheDir();

/// Orders strings naturally: digit runs compare as numbers.
bool naturalLess(const std::string& a, const std::string& b);

/// A stable text of the descriptor options, part of the cache key and of the
/// `coseg describe` header.
std::string descriptorOptionsText(const DescriptorOptions& options);

/// Descriptors of one mesh through the cache folder (computed and stored on
/// a miss). `cacheDir` "" computes without caching.
FaceDescriptors cachedDescriptors(const Mesh& mesh, const DualGraph& graph, const DescriptorOptions& options,
                                  const std::string& meshFile, const std::string& cacheDir);

}  // namespace coseg
