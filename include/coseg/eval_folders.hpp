// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file eval_folders.hpp
/// The library side of `coseg eval --gt G --pred P [--gt-format F]`: scores a
/// folder of predicted `.seg` files against a folder of ground truth.
///
/// Layouts of the ground-truth folder G (one shape per mesh, named by the
/// file stem `<id>`; meshes in any format `loadMesh` reads):
/// - beside: G/<id>.off with G/<id>_labels.txt (Labeled) or G/<id>.seg;
/// - COSEG:  G/shapes/<id>.off with G/gt/<id>.seg (chosen when both
///           subfolders exist).
/// The prediction folder P holds P/<id>.seg, one 0-based label per input face
/// (as coseg writes them).
#include <optional>
#include <string>

#include "coseg/eval.hpp"
#include "coseg/labels.hpp"

namespace coseg {

/// Options for `evaluateFolders`; the CLI flags map onto them.
struct FolderEvalOptions {
  /// --gt-format: how ground-truth files are read. Unset: Labeled where
  /// `<id>_labels.txt` files exist; otherwise the `.seg` files are read as
  /// Psb (0-based) if any of them holds a 0 and as Coseg (1-based) if none
  /// does, the same for the whole set.
  std::optional<LabelFormat> groundTruthFormat;
  /// --human: a folder of the benchmark's human segmentations,
  /// `<humanDir>/<id>/<id>_<n>.seg` (`readHumanSegmentations`), scored
  /// against every shape (`ShapeScore::human`); "" = none.
  std::string humanDir;
  /// The metrics computed.
  EvaluateOptions metrics;
};

/// Loads every mesh of G with its ground truth and prediction, and scores the
/// set with `evaluateSet`. Shapes are in ascending order of id (numerically
/// where ids are numbers). Labeled ground truth goes through one part-name
/// vocabulary for the set (`readLabeledWithVocabulary`, in id order), so the
/// same part gets the same truth label on every shape; the names end up in
/// `SetScore::truthPartNames`.
///
/// A shape whose mesh, truth or prediction cannot be read (missing file,
/// face-count mismatch, malformed) is reported in its `ShapeScore::error`
/// and left out of the means; the others are scored.
/// Human segmentations are not per-shape problems: with `humanDir`, a shape
/// whose mesh loads and whose human segmentations are missing or of the
/// wrong length is refused with an IoError naming the file, before any
/// shape is scored.
/// \throw IoError if G or P is not a folder, or G holds no mesh; or as above.
SetScore evaluateFolders(const std::string& groundTruthDir, const std::string& predictionDir,
                         const FolderEvalOptions& options = {});

}  // namespace coseg
