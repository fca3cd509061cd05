// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// glTF 2.0 input (.gltf with its buffers, or .glb), the one file that sees
// tiny_gltf.h (gltf_io.cpp); loadMesh (mesh_io.cpp) turns its triangles into
// a Mesh like any other format's.
#include <string>
#include <vector>

namespace coseg::detail {

/// Triangles in world coordinates.
struct TriangleSoup {
  /// 3 coordinates per vertex.
  std::vector<double> xyz;
  /// 3 vertex indices per triangle, counter-clockwise seen from outside.
  std::vector<int> triangles;
};

/// Every triangle of every mesh primitive reachable from the file's default
/// scene (scene 0 when none is named), each placed by the transforms of its
/// node and the node's ancestors; an instanced mesh appears once per node.
/// Order: the scene's nodes depth first (a node, then its children in the
/// order listed), a node's primitives in order, a primitive's triangles in
/// order. Triangle strips and fans are split into triangles; points and
/// lines are left out. A transform that mirrors reverses the corner order,
/// so that triangles keep facing outwards.
/// \throw IoError naming the file and what is wrong (unreadable, not glTF,
/// a compression extension, an accessor out of its buffer, no triangle).
TriangleSoup readGltf(const std::string& path);

/// The same from the contents of a file in memory: `binary` for .glb, else
/// glTF JSON. No file is read: buffers must be data: URIs or, in a .glb, its
/// BIN chunk. `source` names the data in messages. \throw IoError as readGltf.
TriangleSoup parseGltf(const std::string& data, bool binary, const std::string& source);

}  // namespace coseg::detail
