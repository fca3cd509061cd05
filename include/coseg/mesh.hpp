// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file mesh.hpp
/// The triangle mesh every stage works on, and its loading and saving.
///
/// A mesh is plain data in the libigl manner: V (#V x 3) vertex positions and
/// F (#T x 3) triangles. Polygons of the input file are fan-triangulated and
/// every triangle remembers the input face it came from (`inputFace`), so that
/// per-face results can be reported with exactly one entry per input face, in
/// input order (see `toInputFaces`).
///
/// Loading merges exactly coincident vertices (so that adjacency is found on
/// "triangle soup" files such as STL) and keeps degenerate and duplicate faces
/// in place: they take part in every output but carry zero area / no
/// adjacency where that would break the geometry.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace coseg {

struct Mesh {
  /// #V x 3 vertex positions.
  Eigen::MatrixXd V;
  /// #T x 3 triangles, indices into V, counter-clockwise seen from outside.
  Eigen::MatrixXi F;
  /// #T: for each triangle, the index of the input face it came from.
  Eigen::VectorXi inputFace;
  /// Number of faces in the input file (>= 1 triangle each).
  int inputFaceCount = 0;
  /// Where the mesh came from (a path, or a generated name); used in messages.
  std::string source;

  int triangleCount() const { return static_cast<int>(F.rows()); }
  int vertexCount() const { return static_cast<int>(V.rows()); }
};

/// Options for `loadMesh`.
struct LoadOptions {
  /// Merge vertices with bit-identical coordinates (needed for STL and
  /// other soups; harmless elsewhere).
  bool mergeDuplicateVertices = true;
};

/// Loads OFF, OBJ, PLY (ASCII or binary), STL (ASCII or binary) or glTF 2.0
/// (.gltf with its buffers, or .glb), chosen by the file's extension
/// (case-insensitive). A glTF file gives every triangle of the mesh
/// primitives of its default scene, placed by their nodes' transforms, as
/// one mesh; each triangle is an input face, in scene order (docs/mesh.md).
/// \throw IoError naming the file and what is wrong: unreadable path, unknown
///        extension, truncated data, wrong counts, indices out of range,
///        NaN/infinite coordinates, an empty mesh.
Mesh loadMesh(const std::string& path, const LoadOptions& options = {});

/// Builds a mesh from plain arrays (each row of F one triangle), validating
/// indices and coordinates. `source` names it in error messages.
/// \throw InvalidInput on out-of-range indices, non-finite coordinates or no faces.
Mesh makeMesh(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const std::string& source = "<memory>");

/// File formats `saveMesh` can write.
enum class MeshFormat { Off, Obj, PlyAscii, PlyBinary, StlAscii, StlBinary };

/// Writes the triangles of `mesh` (not the original polygons) in `format`,
/// with optional per-triangle RGB colours (#T x 3, 0..255; PLY only).
/// The file is written to a temporary name and renamed into place.
/// \throw IoError if the file cannot be written.
void saveMesh(const Mesh& mesh, const std::string& path, MeshFormat format,
              const Eigen::Matrix<unsigned char, Eigen::Dynamic, 3>* faceColors = nullptr);

/// Maps a per-triangle labeling to one label per input face: each input face
/// takes the label that covers most of its area (its first triangle's label
/// when all its triangles are degenerate). \pre labels.size() == #T.
Eigen::VectorXi toInputFaces(const Mesh& mesh, const Eigen::VectorXi& triangleLabels);

/// Maps a per-input-face labeling to the triangles. \pre labels.size() == inputFaceCount.
Eigen::VectorXi toTriangles(const Mesh& mesh, const Eigen::VectorXi& inputFaceLabels);

/// Per-triangle areas (#T).
Eigen::VectorXd triangleAreas(const Mesh& mesh);

/// Length of the diagonal of the axis-aligned bounding box.
double boundingBoxDiagonal(const Mesh& mesh);

/// Writes `contents` to `path` through a temporary file in the same folder and
/// a rename, so that a reader never sees a half-written file.
/// \throw IoError if it cannot be written.
void writeFileAtomically(const std::string& path, const std::string& contents);

/// Parses the contents of a mesh file held in memory, as `loadMesh` reads a
/// file whose extension is `extension` (".off", "off", ".glb", ...;
/// case-insensitive). A .gltf is read without its folder: its buffers must be
/// data: URIs. `source` names the data in messages.
/// \throw IoError as loadMesh.
Mesh parseMesh(const std::string& data, const std::string& extension, const std::string& source = "<memory>",
               const LoadOptions& options = {});

}  // namespace coseg
