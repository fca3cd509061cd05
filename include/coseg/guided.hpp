// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file guided.hpp
/// Guided co-segmentation (`coseg run --labeled`): the user's parts, given
/// as labels on some faces of some shapes (a whole labeled shape, or a few
/// strokes), carried to every other shape of the set (docs/guided.md).
///
/// The method (coSegmentGuided, pipeline.hpp, runs it on a set):
///   1. an unsupervised co-segmentation of the set into k + extraClusters
///      clusters, its restarts refereed by their agreement with the
///      labeled faces (clusterParts); the chosen restart's clusters, named
///      by the parts they hold, are the start, and every restart's clusters
///      are categorical cues of every face (RefineShape::cues);
///   2. the refinement (refine.hpp) from that start with the labeled faces
///      fixed: one Gaussian per part on the labels of the whole set (the
///      labeled faces weighing `labeledWeight` times their area) with each
///      part's table of the cues, alpha-expansion per shape (Eq. 5) in which
///      a labeled face keeps its label, repeated until little area changes;
///   3. the refinement's label-context pass, in which each part also learns
///      which parts it borders.
/// No split-and-merge move runs: a part is the one the user named.
/// With GuidedOptions::transferSamples, steps 2-3 also run from a second
/// start, the labeled shapes' parts carried over by correspondence
/// (transferParts), and the run whose labels carry back to the labeled
/// shapes better (carryBack) is kept.
///
/// Then each face's confidence: how typical its features are of its part
/// over the set (as `coseg apply` gives it). The unsupervised start also
/// tells where the labels fall short: a cluster of it that holds no labeled
/// face is a part the labeled shapes lack; its faces get confidence 0 and
/// the shapes where it holds area a warning (coSegmentGuided, pipeline.hpp).
#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "coseg/common_options.hpp"
#include "coseg/dual_graph.hpp"
#include "coseg/errors.hpp"
#include "coseg/labels.hpp"
#include "coseg/mesh.hpp"
#include "coseg/refine.hpp"
#include "coseg/spread.hpp"

namespace coseg {

/// The user's labels for a set of shapes.
struct Guide {
  /// Per shape of the run, one label per input face in [0, parts()), -1
  /// where the face is free; an empty vector for a shape without labels.
  std::vector<Eigen::VectorXi> labels;
  /// The parts' names, by label (`part<N>` where a `.seg` gives numbers only).
  std::vector<std::string> partNames;
  /// Per shape, the label file it was read from ("" for none).
  std::vector<std::string> files;

  int parts() const { return static_cast<int>(partNames.size()); }
  /// Shapes with at least one labeled face.
  int labeledShapes() const;
};

/// Reads the label files of `--labeled PATH...` for the shapes named
/// `names` (output stems, as RunInputs gives them) with `meshes`.
///
/// Each PATH is a label file or a folder of them. A file's id, which names
/// its shape, is its stem without `_labels`: `<id>_labels.txt` (Labeled
/// format, faces absent are free), `<id>.seg` (Psb, 0-based, -1 free), or
/// `gt/<id>.seg` (Coseg, 1-based, 0 free); a folder is searched for these
/// and its `gt/` subfolder too. `format`, when given (`--labeled-format`),
/// reads every file in it instead. Without it, a `<id>.seg` outside `gt/`
/// whose values hold no 0 and no -1 cannot be told 0-based from 1-based
/// and is refused.
///
/// Part ids follow the labels' vocabulary: Labeled files' part names in the
/// order first met, files in the shapes' order; `.seg` ids as numbered,
/// named `part<N>`.
/// \throw IoError naming the file: a PATH that does not exist, a folder
///        with no label file, a file that matches no shape, two files for
///        one shape, files of different formats, an ambiguous `.seg`, an
///        empty file or one with no labeled face, a face count that does not
///        match the mesh, a label out of range.
Guide readGuide(const std::vector<std::string>& paths, const std::vector<std::string>& names,
                const std::vector<Mesh>& meshes, std::optional<LabelFormat> format = std::nullopt);

/// readGuide's reading once each file is matched: `files` has one entry
/// per shape, "" for none, each read as readGuide reads it.
/// \throw IoError as readGuide; InvalidInput when no shape has a file.
Guide readGuideFiles(const std::vector<std::string>& files, const std::vector<Mesh>& meshes,
                     std::optional<LabelFormat> format = std::nullopt);

/// The guide of labels given in memory (Python's `labeled=`): per shape,
/// one label per input face (-1 free) or an empty vector; parts numbered
/// 0..K-1 without gaps, named `part<N>`. \throw InvalidInput naming the
/// shape: a face count that does not match, a label below -1, a gap in the
/// numbering, or no labeled face at all.
Guide guideFromArrays(const std::vector<Eigen::VectorXi>& labels, const std::vector<Mesh>& meshes);

/// The guided stage's own knobs; the refinement's are RefineOptions.
struct GuidedOptions {
  /// The start: an unsupervised co-segmentation of the set (its restarts
  /// refereed by their agreement with the labeled faces) into k +
  /// extraClusters clusters, each named by clusterParts; < 0: no such start,
  /// the models of the labeled faces alone label the other shapes first.
  int extraClusters = 2;
  /// A second start, by correspondence: the labeled shapes' parts carried
  /// to every other shape by matching this many geodesic farthest-point
  /// samples of each shape to theirs (transferParts); the guided refinement
  /// runs from both starts, and the one whose labels carry back to the
  /// labeled shapes better (carryBack) is kept. 0: the clusters' start
  /// alone. Needs the unsupervised start (extraClusters >= 0).
  int transferSamples = 64;
  /// The transferred start's run is kept only when it carries back better
  /// by at least this share of the labeled area: where the two are
  /// about as good, the clusters' start, which follows the set's own
  /// segments, stays. In [0, 1].
  double transferMargin = 0.01;
  /// How many times a labeled face counts in the parts' models, relative
  /// to a face the run labeled (RefineOptions::fixedWeight): the labeled
  /// shapes keep the models near the user's parts while the other shapes
  /// join them (docs/guided.md).
  double labeledWeight = 4.0;
  /// The descriptor weights of the guided refinement, by DescriptorKind
  /// (RefineOptions::weights): every family, where the unsupervised run
  /// weighs the SDF and the HKS only; the labeled faces tell the models
  /// which columns matter (docs/guided.md).
  std::array<double, kDescriptorKinds> weights = {0.35, 0.35, 0.7, 0.35, 0.7, 0.7};
  /// A shape gets a warning when at least this share of its area lies in
  /// clusters of the unsupervised start that hold no labeled face.
  double warnShare = 0.02;
  /// A face counts as like no labeled part where its cluster in the start
  /// holds no labeled face and its confidence in the part it got is below
  /// this: faces of another kind, not a part cut in two by the start.
  double lowConfidence = 0.1;
};

/// The guided stage's result.
struct GuidedResult {
  /// Per shape, per triangle: the parts, in [0, parts).
  std::vector<Eigen::VectorXi> labels;
  /// Per shape, per triangle, in [0, 1]: how typical the face's features
  /// are of its part over the set (the area share of the set's faces of
  /// that part that fit its model worse; 0.5 on average).
  std::vector<Eigen::VectorXd> confidence;
  /// Per shape: the area-weighted mean confidence.
  std::vector<double> fit;
  /// One record per refinement iteration.
  std::vector<IterationRecord> iterations;
};

/// How an unsupervised co-segmentation's clusters name the user's parts:
/// `clusters` (per shape, per triangle, in [0, clusterCount)) against the
/// labeled faces `fixed` (-1 free), weighed by `area`.
struct ClusterParts {
  /// Per cluster, the part that most of its labeled area carries (-1: the
  /// cluster covers no labeled face).
  std::vector<int> part;
  /// The share of the labeled area whose cluster names its own part: how
  /// well the clusters follow the labels (1: every labeled part is a union
  /// of clusters).
  double agreement = 0;
};
ClusterParts clusterParts(const std::vector<Eigen::VectorXi>& clusters, int clusterCount,
                          const std::vector<Eigen::VectorXi>& fixed, const std::vector<Eigen::VectorXd>& area,
                          int parts);

constexpr int kMaxTransferSamples = 96;

/// The labeled shapes' parts carried to the other shapes by correspondence.
/// Each shape gets `samples` geodesic farthest-point samples (geodesic.hpp);
/// the samples of each other shape are matched softly to those of each
/// labeled shape (those with a face of `fixed` >= 0) by graduated
/// assignment: a doubly stochastic coupling between the two sets, weighted
/// by the samples' Voronoi areas, that keeps the pairwise geodesic
/// distances (over the square root of the area) and the profile of each
/// sample's distances to the others. A sample takes the part that most of
/// its coupling to the labeled samples carries (each labeled sample: the
/// part of most labeled area in its cell), and each face the part of its
/// nearest sample. Intrinsic, so a rotated, posed or mirrored shape is
/// matched alike.
/// Returns per shape, per triangle, a part in [0, parts), -1 on the labeled
/// shapes. Deterministic at any thread count. With several processes
/// (`spread`, spread.hpp), each shape is sampled and matched on its owner,
/// which alone reads its mesh and graph beyond the areas; the labeled
/// shapes' samples and every shape's parts reach every process.
/// \pre graphs[i] = buildDualGraph(*meshes[i]) where this process owns shape i.
/// Memory: each match holds a table of (n m)^2 floats for n and m samples
/// (64 samples: 67 MB per thread), so samples are at most
/// kMaxTransferSamples; a shape with more components than samples allow
/// gets a sample in each, and past 8 more than `samples` it gets no part.
/// \throw InvalidInput on sizes that do not match, samples outside [2,
/// kMaxTransferSamples], or no labeled shape.
std::vector<Eigen::VectorXi> transferParts(const std::vector<const Mesh*>& meshes,
                                           const std::vector<const DualGraph*>& graphs,
                                           const std::vector<Eigen::VectorXi>& fixed, int parts, int samples,
                                           const ShapeSpread& spread = singleProcess());

/// How well a labeling of the set carries back to its labeled shapes: the
/// parts' models (fitSetModel, features and label context, no cues) fitted
/// on the other shapes' `labels` alone label each labeled shape afresh
/// (labelWithModel); the share of the labeled area (`fixed` >= 0) that gets
/// its own part. A labeling whose parts the features and the context tell
/// apart as the user's labels do scores high; one that mixes them, low.
/// \throw InvalidInput as fitSetModel, or when no shape is labeled.
double carryBack(const std::vector<RefineShape>& shapes, const std::vector<Eigen::VectorXi>& labels,
                 const std::vector<Eigen::VectorXi>& fixed, const CommonOptions& common,
                 const RefineOptions& options);

/// The guided co-segmentation of `shapes` (features as the refinement takes
/// them) with the labels `fixed` (per shape, per triangle, -1 free; at least
/// one face labeled somewhere): k = `common.clusters` parts, each with a
/// labeled face. `start`, when not empty, gives every shape's labels to
/// start from (-1 free; the labeled faces' own override it): an
/// unsupervised run's clusters named by clusterParts. Deterministic for the
/// seed at any thread count.
/// \throw InvalidInput as refine, or for a part with no labeled face;
///        Cancelled when `cancel` is set.
GuidedResult guidedCoSegment(const std::vector<RefineShape>& shapes, const std::vector<Eigen::VectorXi>& fixed,
                             const std::vector<Eigen::VectorXi>& start,
                             const CommonOptions& common, const RefineOptions& refineOptions,
                             const GuidedOptions& options = {},
                             const std::function<double(const std::vector<Eigen::VectorXi>&)>& scorer = {},
                             const CancelFlag* cancel = nullptr);

}  // namespace coseg
