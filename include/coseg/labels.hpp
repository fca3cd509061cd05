// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file labels.hpp
/// Per-face labelings: the ground-truth formats users bring, the `.seg` files
/// coseg writes, and the one categorical palette used for every coloured
/// output (PLY, PNG renders, the HTML report), so that label 3 has the same
/// colour on every shape.
///
/// Labels are 0-based ints, one per *input* face, in input face order.
/// A negative label means "unlabeled".
#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "coseg/dual_graph.hpp"
#include "coseg/mesh.hpp"

namespace coseg {

enum class LabelFormat {
  /// Kalogerakis et al. 2010 `<id>_labels.txt`: pairs of lines, a part name
  /// then the 1-based indices of the faces that carry it.
  Labeled,
  /// Princeton Segmentation Benchmark `.seg`: one 0-based segment id per line.
  Psb,
  /// COSEG (Sidi et al. 2011) `.seg`: one 1-based label per line.
  Coseg,
};

/// A labeling read from a file.
struct FaceLabels {
  /// One label per input face (0-based; -1 where a Labeled file leaves a face out).
  Eigen::VectorXi label;
  /// Part names by label, where the format has them (Labeled); else empty.
  std::vector<std::string> partNames;
};

/// Reads labels for a mesh of `faceCount` input faces.
/// \throw IoError naming the file: unreadable, malformed, a face index out of
///        range, a face listed twice, or a count that does not match faceCount.
FaceLabels readLabels(const std::string& path, LabelFormat format, int faceCount);

/// Reads labels that may leave faces free (-1): absent from a Labeled file,
/// -1 in a Psb `.seg`, 0 in a Coseg `.seg` (`coseg run --labeled`). A
/// Labeled file's names extend `vocabulary` when given (as
/// readLabeledWithVocabulary). \throw IoError as readLabels.
FaceLabels readPartialLabels(const std::string& path, LabelFormat format, int faceCount,
                             std::vector<std::string>* vocabulary = nullptr);

/// Part names are taken from the Labeled file; the mapping name -> label is
/// fixed by the order of `vocabulary`, extended in place with names not seen
/// before, so that the same part name gets the same label on every shape.
FaceLabels readLabeledWithVocabulary(const std::string& path, int faceCount,
                                     std::vector<std::string>& vocabulary);

/// Guesses the format of a label file from its name and first lines:
/// `*_labels.txt` -> Labeled; a `.seg` whose values include 0 -> Psb,
/// otherwise Coseg. \throw IoError if unreadable.
LabelFormat detectLabelFormat(const std::string& path);

/// The human segmentations of the Princeton Segmentation Benchmark (Chen et
/// al. 2009) for one mesh: every `<dir>/<id>/<id>_<n>.seg` (Psb format), in
/// ascending n. \throw IoError naming the file: no such folder or no such
/// file in it, or a file that `readLabels` refuses (malformed, or not
/// `faceCount` labels).
std::vector<Eigen::VectorXi> readHumanSegmentations(const std::string& dir, const std::string& id, int faceCount);

/// Splits every label into its connected pieces: faces with the same label
/// are in one piece when a path joins them across shared mesh edges (the
/// edges of `graph`, so a degenerate triangle, which has none, is a piece of
/// its own). Negative labels are split like the others.
/// \pre graph = buildDualGraph(mesh); inputFaceLabels has one entry per input face.
/// \return one piece per input face, 0-based, numbered in input face order.
/// \throw InvalidInput on a size mismatch.
Eigen::VectorXi connectedPieces(const Mesh& mesh, const DualGraph& graph, const Eigen::VectorXi& inputFaceLabels);

/// Writes a `.seg`: one 0-based label per line, one line per input face.
/// Written to a temporary name and renamed into place. \throw IoError.
void writeSeg(const std::string& path, const Eigen::VectorXi& inputFaceLabels);

/// The fixed categorical palette (RGB, 0..255); label l gets colour l mod size.
/// Negative labels are grey.
std::array<unsigned char, 3> labelColor(int label);

/// Per cluster in [0, count): its share of each shape's area, averaged over
/// the shapes. `triangleLabels[i]` has one label per triangle of meshes[i];
/// labels outside [0, count) count for no cluster.
/// \throw InvalidInput if the sizes do not match.
std::vector<double> clusterAreaShares(const std::vector<Mesh>& meshes,
                                      const std::vector<Eigen::VectorXi>& triangleLabels, int count);
/// One shape's part of clusterAreaShares: per cluster in [0, count), its
/// share of the shape's area (all 0 for a shape of no area). The set's
/// shares are these averaged over the shapes, added in shape order.
/// \throw InvalidInput if the sizes do not match.
std::vector<double> shapeClusterShares(const Mesh& mesh, const Eigen::VectorXi& triangleLabels, int count);

/// The share below which a cluster counts as vanished (0.1% of the area).
inline constexpr double kVanishedShare = 1e-3;

/// The clusters whose share (clusterAreaShares) is below `minShare`, in
/// increasing order. The refinement can empty a cluster or leave it a few
/// faces (docs/refine.md), so a run asked for k parts may end with fewer;
/// `coseg run` and `coseg bench` report it.
std::vector<int> vanishedClusters(const std::vector<double>& shares, double minShare = kVanishedShare);

/// Writes a binary PLY of the mesh with each triangle coloured by the label of
/// its input face. \pre inputFaceLabels.size() == mesh.inputFaceCount. \throw IoError.
void writeLabeledPly(const std::string& path, const Mesh& mesh, const Eigen::VectorXi& inputFaceLabels);

/// Writes `path` (`<stem>.obj`: the triangles, in mesh order) and beside it
/// `<stem>.mtl` with one material per label present, `part<l>` with the
/// diffuse colour labelColor(l) (`unlabeled`, grey, for negative labels), so
/// that tools that ignore PLY colours (Blender's and many viewers' OBJ
/// import) show the parts. Each triangle takes its input face's label; a
/// `usemtl` line starts each run of triangles of one label.
/// \pre inputFaceLabels.size() == mesh.inputFaceCount. \throw IoError.
void writeLabeledObj(const std::string& path, const Mesh& mesh, const Eigen::VectorXi& inputFaceLabels);

}  // namespace coseg
