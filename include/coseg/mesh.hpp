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
/// adjacency where that would break the geometry. It removes unreferenced
/// vertices and moves the mesh into a unit frame (centred, largest half
/// extent 1) before any geometry, so that no result depends on the file's
/// units; the frame is kept, and meshes are written in the file's units.
/// What it found is in `Mesh::defects` (docs/mesh.md, "Defects").
#include <Eigen/Core>
#include <string>
#include <vector>

namespace coseg {

/// What loading found in a mesh: repaired (unreferenced vertices) or kept
/// and processed as they are (everything else). docs/mesh.md, "Defects".
struct MeshDefects {
  int unreferencedVertices = 0;  ///< vertices no face uses: removed
  int degenerateFaces = 0;       ///< zero-area triangles (repeated corner or sliver)
  int duplicateFaces = 0;        ///< triangles on the same 3 vertices as an earlier one
  int nonManifoldEdges = 0;      ///< edges of more than 2 triangles
  int nonManifoldVertices = 0;   ///< vertices whose triangles form more than one fan
  int boundaryEdges = 0;         ///< edges of 1 triangle (open boundaries)
  int components = 0;            ///< edge-connected pieces
  int largestFace = 0;           ///< corners of the largest input face
};

/// The defects worth a warning, as one line ("" when there are none): every
/// count above but the largest face, which is named from 1,000 corners on,
/// and the components, named when there are more than one.
std::string describeDefects(const MeshDefects& defects);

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
  /// The frame V is in: a position of the file is `V.row(i) * unit + origin`
  /// (`filePositions`). Loaded meshes are in the unit frame (`cleanMesh`);
  /// a mesh built from arrays keeps unit 1 and origin 0.
  Eigen::RowVector3d origin = Eigen::RowVector3d::Zero();
  double unit = 1;
  /// What loading found (all zero for a mesh built from arrays).
  MeshDefects defects;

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
/// indices and coordinates; V stays as given (call `cleanMesh` to treat the
/// arrays as `loadMesh` treats a file). `source` names it in error messages.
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

/// The vertex positions in the file's units: V * unit + origin.
Eigen::MatrixXd filePositions(const Mesh& mesh);

/// What `loadMesh` and `makeMesh` do after parsing: removes unreferenced
/// vertices, moves V into the unit frame (centre of the bounding box at 0,
/// largest half extent 1; a mesh of one point keeps unit 1) and counts the
/// defects, in O(T log T). `largestFace` is the caller's to set.
/// \throw InvalidInput if no vertex is referenced.
void cleanMesh(Mesh& mesh);

/// Per-triangle areas (#T).
Eigen::VectorXd triangleAreas(const Mesh& mesh);

/// What a process keeps of a shape another process owns (coseg-mpi,
/// docs/mpi.md): the counts, source, frame, defects and each triangle's
/// input face, without the geometry. Its V has #V rows and F #T rows, and
/// no columns, so triangleCount() and vertexCount() still tell; whatever
/// reads positions or corners refuses it (requireGeometry).
Mesh hollowMesh(const Mesh& mesh);
/// False for a hollowMesh.
bool hasGeometry(const Mesh& mesh);
/// \throw InvalidInput naming the mesh and `what` needed it, for a hollowMesh.
void requireGeometry(const Mesh& mesh, const char* what);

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
