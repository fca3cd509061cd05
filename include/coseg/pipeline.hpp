// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file pipeline.hpp
/// The whole method, end to end (paper, Fig. 2): per shape the dual graph,
/// descriptors and primitive patches; the initial co-segmentation over all
/// patches of all shapes; the iterative multi-label optimization. Plus what
/// `coseg run` needs around it: collecting inputs, the descriptor cache, and
/// writing the outputs.
#include <Eigen/Core>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "coseg/descriptors.hpp"
#include "coseg/dual_graph.hpp"
#include "coseg/initial.hpp"
#include "coseg/mesh.hpp"
#include "coseg/patches.hpp"
#include "coseg/refine.hpp"

namespace coseg {

struct RunOptions {
  /// k, the number of parts (clusters) to find; required (>= 2).
  int clusters = 0;
  /// Seed of every randomized step (k-means restarts, GMM initialization);
  /// the same inputs and seed give the same labels at any thread count.
  uint64_t seed = 1;
  /// Maximum refinement iterations (paper: 5); 0 stops after the initial
  /// co-segmentation.
  int iterations = 5;
  /// Runs of the initial co-segmentation and the refinement, each with its
  /// own seed (the first with `seed`), of which the one whose final labels
  /// have the highest crease score (refine.hpp's creaseScore: boundaries on
  /// concave creases) is kept. 1 = one run. 3 by default (docs/tuning.md
  /// round 11): PSB mean over seeds 1-3 78.8% (78.8 / 79.0 / 78.6) against
  /// 78.4% (79.6 / 78.2 / 77.3) with one run, the seed's spread down from
  /// 2.3 to 0.4 points, and the synthetic animal family 0.86 -> 0.92; the
  /// initial and refinement stages take 3 times as long.
  int restarts = 3;
  /// The initial stage's AGD weight of each restart, in turn (restart r
  /// takes entry r mod size, in place of initial.weights[Agd]); empty (the
  /// default) = the same weights for every restart, which then differ by
  /// their seeds only. {0, 0.7, 0.3} measured (docs/tuning.md round 12, with
  /// the label context): PSB Chair 85.5% -> 96.4%, but Bust 46.5% -> 44.1%,
  /// Armadillo 59.1% -> 57.4%, a little lower on 5 more categories, and the
  /// synthetic animal family 0.92 -> 0.87: not the default.
  std::vector<double> restartAgdWeights;
  /// Folder for cached descriptors ("" = no cache). A cached file is reused
  /// when the mesh's contents and the descriptor options are unchanged.
  std::string descriptorCache;
  DescriptorOptions descriptors;
  OverSegmentationOptions patches;
  /// Its `clusters` and `seed` are overwritten from the fields above.
  InitialOptions initial;
  /// The refinement takes k, the seed and the iteration count from the
  /// fields above. Its tightnessPrior is 7 here (0 in RefineOptions): the
  /// prior the 7 unused descriptor columns gave the models as columns of
  /// zeros (refine.hpp; docs/defaults.md).
  RefineOptions refine = [] {
    RefineOptions r;
    r.tightnessPrior = 7;
    return r;
  }();
};

/// Wall seconds per stage.
struct StageSeconds {
  double graph = 0, descriptors = 0, patches = 0, initial = 0, refine = 0, total = 0;
};

struct CoSegmentation {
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
    /// The initial stage's AGD weight in this run (RunOptions::restartAgdWeights).
    double agdWeight = 0;
    /// creaseScore of the run's final labels.
    double crease = 0;
    /// Its last iteration's energy (NaN without iterations).
    double energy = 0;
  };
  std::vector<Restart> restarts;
  /// Index in `restarts` of the run kept (the first of highest crease score).
  int chosenRestart = 0;
};

/// Reports progress: a stage name, items done, items in all.
using ProgressCallback = std::function<void(const std::string& stage, int done, int total)>;
/// Scores a labeling of the set (per shape, per triangle), e.g. accuracy
/// against ground truth; used to record accuracy per iteration.
using SetScorer = std::function<double(const std::vector<Eigen::VectorXi>&)>;

/// What the per-shape stages compute for one mesh: its dual graph, per-face
/// descriptors and primitive patches.
struct PreparedShape {
  DualGraph graph;
  FaceDescriptors descriptors;
  OverSegmentation patches;
};

/// Runs the per-shape stages on every mesh (in parallel, deterministically).
/// `seconds`, when given, receives the wall time of the graph, descriptor
/// and patch stages.
std::vector<PreparedShape> prepareShapes(const std::vector<Mesh>& meshes, const RunOptions& options,
                                         const ProgressCallback& progress = {},
                                         const std::vector<std::string>& meshFiles = {},
                                         StageSeconds* seconds = nullptr);

/// The iterative refinement alone (paper, section 5) of prepared shapes from
/// the per-triangle labels `start` (-1 = unlabeled), with options.refine and
/// options' clusters, seed and iterations (>= 1); what coSegmentPrepared runs
/// after the initial co-segmentation.
RefineResult refinePrepared(const std::vector<PreparedShape>& shapes, const std::vector<Eigen::VectorXi>& start,
                            const RunOptions& options, const SetScorer& scorer = {});

/// The set-wide stages (initial co-segmentation and refinement) on shapes
/// already prepared with `prepareShapes`; lets several settings of those
/// stages share one preparation.
CoSegmentation coSegmentPrepared(const std::vector<Mesh>& meshes, const std::vector<PreparedShape>& shapes,
                                 const RunOptions& options, const SetScorer& scorer = {},
                                 const ProgressCallback& progress = {});

/// Co-segments `meshes` into `options.clusters` parts.
/// `meshFiles`, when not empty, gives the file each mesh came from (for the
/// descriptor cache key).
/// \throw InvalidInput for fewer than 2 shapes, k < 2, or k above the
///        patches available.
CoSegmentation coSegment(const std::vector<Mesh>& meshes, const RunOptions& options,
                         const SetScorer& scorer = {}, const ProgressCallback& progress = {},
                         const std::vector<std::string>& meshFiles = {});

/// The mesh files named by `inputs`: each a mesh file, or a folder whose mesh
/// files (.off .obj .ply .stl) are taken in natural name order ("2" before
/// "10"). \throw IoError for a path that does not exist, an unknown
/// extension, or a folder with no mesh.
std::vector<std::string> collectMeshFiles(const std::vector<std::string>& inputs);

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
