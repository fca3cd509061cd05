// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file dual_graph.hpp
/// The dual graph of a triangle mesh: one node per triangle, one edge per pair
/// of triangles that share a mesh edge. Every later stage (over-segmentation,
/// graph cuts, geodesics on faces) reads it.
///
/// Non-manifold edges (shared by more than two triangles) connect every pair
/// of their triangles. Degenerate triangles (zero area) get a zero normal and
/// take part in no dual edge, so they cannot break angle computations; the
/// stages give them the label of a neighbour or their own.
#include <Eigen/Core>
#include <vector>

#include "coseg/mesh.hpp"

namespace coseg {

struct DualEdge {
  int a = 0;  ///< first triangle (a < b)
  int b = 0;  ///< second triangle
  /// Length of the shared mesh edge.
  double length = 0;
  /// Angle between the two face normals, in [0, pi]: 0 where the surface is
  /// flat, near pi at a sharp fold. (The interior dihedral angle is pi - bend.)
  double bend = 0;
  /// True where the edge is convex (the surface turns away from the outside
  /// normal, like the edge of a cube), false where it is concave (a crease
  /// between a leg and a body) or flat.
  bool convex = false;
};

struct DualGraph {
  /// #T areas.
  Eigen::VectorXd area;
  /// #T x 3 unit normals (zero for degenerate triangles).
  Eigen::MatrixXd normal;
  /// #T x 3 centroids.
  Eigen::MatrixXd centroid;
  /// The dual edges, sorted by (a, b).
  std::vector<DualEdge> edges;
  /// CSR adjacency: the neighbours of triangle t are
  /// neighbor[offset[t] .. offset[t+1]), through edges edgeOf[...] .
  std::vector<int> offset, neighbor, edgeOf;
  /// #T: connected component of each triangle (0-based, in order of first triangle).
  Eigen::VectorXi component;
  int componentCount = 0;
  /// Total surface area.
  double totalArea = 0;

  int nodeCount() const { return static_cast<int>(area.size()); }
};

/// Builds the dual graph of `mesh`.
DualGraph buildDualGraph(const Mesh& mesh);

/// Per dual edge (in `g.edges` order), the distance between the centroids of
/// its two triangles: the step of a walk across the surface from face to face.
Eigen::VectorXd centroidDistances(const DualGraph& g);

}  // namespace coseg
