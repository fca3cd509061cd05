// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file dataset.hpp
/// A labeled shape set on disk, as `coseg bench` and `coseg run --gt` read it:
/// either the layout of the unpacked Princeton benchmark (`<id>.off` with
/// `<id>_labels.txt`, part names shared through one vocabulary) or COSEG's
/// (`shapes/<id>.off` with `gt/<id>.seg`, 1-based), or PSB `.seg` (0-based)
/// beside the meshes.
#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

#include "coseg/eval.hpp"
#include "coseg/mesh.hpp"

namespace coseg {

struct LabeledSet {
  /// Shape ids (file stems), in natural order.
  std::vector<std::string> names;
  std::vector<std::string> meshFiles;
  std::vector<Mesh> meshes;
  /// Per shape, one truth label per input face (-1 unlabeled).
  std::vector<Eigen::VectorXi> truth;
  /// Part names by truth label, where the format has them.
  std::vector<std::string> partNames;
  /// Number of distinct truth labels present in the set.
  int labelCount = 0;
};

/// A coarser labeling scheme for one category: part name -> the part it is
/// merged into. Parts not named keep their own label.
using PartMerge = std::map<std::string, std::string>;

/// Reads a labeling scheme, a CSV with the header `category,part,merged_into`
/// and one merged part per line, e.g. `Hand,finger1,finger`. Returns the
/// merges by category. A part may be merged only once, and never into a part
/// that is itself merged away. \throw IoError naming the file and line.
std::map<std::string, PartMerge> readLabelScheme(const std::string& csvPath);

/// Applies `merge` to the truth of `set`: every face of a merged part gets the
/// label of the part it is merged into (a new part name when the target is not
/// one of the set's parts). `partNames` and `labelCount` are rebuilt; the
/// labels stay contiguous, in the order of the first surviving part. Returns
/// the parts named in `merge` that no shape of `set` has.
/// \throw InvalidInput when `merge` is not empty and the set's ground truth
/// has no part names (COSEG and PSB `.seg` files are numbered only).
std::vector<std::string> mergeParts(LabeledSet& set, const PartMerge& merge);

/// The mesh files of the labeled set in `dir` (`dir/shapes/` where it
/// exists), in natural order; `maxShapes` > 0 keeps the first ones: the
/// shapes `loadLabeledSet` reads. \throw IoError.
std::vector<std::string> labeledSetMeshFiles(const std::string& dir, int maxShapes = 0);

/// Reads a labeled set from `dir`; `maxShapes` > 0 keeps the first ones.
/// \throw IoError naming the file at fault.
LabeledSet loadLabeledSet(const std::string& dir, int maxShapes = 0);

/// Reads only the ground truth for meshes already loaded, matched by stem
/// (`<stem>_labels.txt`, `<stem>.seg`, or `../gt/<stem>.seg`) in `gtDir`.
/// \throw IoError when a shape has no ground truth there.
std::vector<Eigen::VectorXi> loadGroundTruthFor(const std::string& gtDir, const std::vector<std::string>& names,
                                                const std::vector<Mesh>& meshes, std::vector<std::string>* partNames = nullptr);

/// Scores per-triangle labelings of `meshes` (as coSegment returns them)
/// against per-input-face `truth` with evaluateSet; `names` may be empty.
/// The cut discrepancy, the one slow metric, only when asked for. `human`,
/// empty or one entry per shape, holds each shape's human segmentations
/// (`ShapeLabels::human`).
SetScore scoreTriangleLabels(const std::vector<Mesh>& meshes, const std::vector<Eigen::VectorXi>& truth,
                             const std::vector<Eigen::VectorXi>& triangleLabels,
                             const std::vector<std::string>& names = {}, bool cutDiscrepancy = false,
                             const std::vector<std::vector<Eigen::VectorXi>>& human = {});

/// scoreTriangleLabels(meshes, truth, triangleLabels).accuracy (Eq. 8, one
/// mapping for the set), computing nothing else: the scorer that `coseg run
/// --gt` and `coseg bench` call at every refinement iteration.
double setAccuracy(const std::vector<Mesh>& meshes, const std::vector<Eigen::VectorXi>& truth,
                   const std::vector<Eigen::VectorXi>& triangleLabels);

}  // namespace coseg
