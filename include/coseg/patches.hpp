// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file patches.hpp
/// Over-segmentation of one mesh into primitive patches (paper, section 3:
/// normalized cuts [Shi & Malik 2000; Golovinskiy & Funkhouser 2008] whose
/// boundaries are then aligned with creases by fuzzy cuts [Katz & Tal 2003]).
///
/// Edge affinity. Every dual edge e between triangles a and b gets
///     dAng(e) = eta * (1 - cos bend_e)      eta = 1 if concave, convexAngleFactor if convex
///     dGeo(e) = |centroid_a - centroid_b|
///     D(e)    = (1 - delta) dAng / mean(dAng) + delta dGeo / mean(dGeo)
///     w(e)    = length_e / (1 + D(e))      (Katz & Tal's capacity form)
/// so a cut costs the length of its boundary, little along a concave crease,
/// less along a convex one than across flat surface. (exp(-D), as in
/// Golovinskiy & Funkhouser, underflows on fine meshes, whose mean bend is
/// small, and splits the graph into numerically disconnected islands.) The same w(e) is
/// the normalized-cut affinity and the fuzzy-cut capacity.
///
/// Steps, per connected component of the dual graph (each gets at least one
/// patch; the patch budget is shared by area):
///  1. ~`superFaces` compact super-faces by Lloyd iterations of multi-source
///     Dijkstra on the dual graph (step length dGeo * (1 + dAng/mean dAng), so
///     they stop at creases);
///  2. the super-face graph (off-diagonal: summed w across; diagonal: twice the
///     summed w inside, so degrees are the faces' volumes and the coarse
///     normalized cut is the fine one restricted to unions of super-faces) is
///     cut k ways (spectral.hpp);
///  3. each boundary between two patches is re-cut by a minimum cut with
///     capacities w(e) inside a fuzzy band along it (libmaxflow);
///  4. disconnected pieces are split off, pieces below `minPatchArea` are
///     merged into the neighbour they share most affinity with.
/// Degenerate triangles (no dual edges) join the patch of a triangle that
/// shares a vertex with them (or form their own patch if there is none).
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "coseg/dual_graph.hpp"
#include "coseg/mesh.hpp"

namespace coseg {

struct OverSegmentationOptions {
  /// Target number of patches of the whole mesh. The result is close to it,
  /// not equal: tiny pieces are merged, disconnected ones split, and every
  /// connected component gets at least one. Default measured on PSB-like
  /// meshes: 30 keeps most part boundaries while patches stay large enough for
  /// meaningful descriptor histograms (paper: "primitive patches").
  int patches = 30;
  /// Size of the coarse graph the spectral step runs on (capped at #T).
  int superFaces = 1000;
  /// eta: a convex bend counts this fraction of a concave one (Katz & Tal use 0.1-0.2).
  double convexAngleFactor = 0.2;
  /// delta: share of the centroid distance in the edge distance D(e).
  double geodesicWeight = 0.1;
  /// Align boundaries with creases by fuzzy cuts (step 3).
  bool refineBoundaries = true;
  /// Half-width of the fuzzy band around each boundary, as a fraction of
  /// sqrt(mean patch area) (a band never takes more than half of a patch).
  double fuzzyBandWidth = 0.35;
  /// Pieces smaller than this fraction of the mean patch area (of their
  /// component) are merged into a neighbour.
  double minPatchArea = 0.15;
  /// k-means restarts of the spectral step.
  int kmeansRestarts = 4;
};

struct OverSegmentation {
  /// #T patch ids in [0, patchCount), mesh triangle order; patches are numbered
  /// in order of their first triangle.
  Eigen::VectorXi patchOfTriangle;
  int patchCount = 0;
};

/// Over-segments `mesh` into connected patches; `seed` seeds its super-face
/// growing and k-means (the pipeline gives shape i the run's seed + i, and
/// each restart's run its own seed: restarts.hpp).
/// \pre graph == buildDualGraph(mesh).
/// \throw InvalidInput if the graph does not match the mesh or an option is out of range.
OverSegmentation overSegment(const Mesh& mesh, const DualGraph& graph, const OverSegmentationOptions& options = {},
                             std::uint64_t seed = 1);

/// The affinity w(e) of every dual edge (graph.edges order), as defined above.
Eigen::VectorXd dualEdgeAffinity(const DualGraph& graph, const OverSegmentationOptions& options = {});

/// Two adjacent patches p < q and the sums, over the dual edges of positive
/// length between them, of the edge affinity w(e) and of the edge length.
/// affinity / length is the boundary's smoothness, the length-weighted mean
/// of 1 / (1 + D(e)): near 1 across smooth surface, near 0 along a crease.
struct PatchBoundary {
  int p = 0, q = 0;
  double affinity = 0;
  double length = 0;
  /// affinity / length (length > 0 for every boundary patchBoundaries returns).
  double smoothness() const { return affinity / length; }
};

/// Every pair of adjacent patches of `patches`, sorted by (p, q).
/// `affinity` is w(e) per dual edge (dualEdgeAffinity, graph.edges order).
/// \throw InvalidInput if the sizes do not match the graph.
std::vector<PatchBoundary> patchBoundaries(const DualGraph& graph, const OverSegmentation& patches,
                                           const Eigen::VectorXd& affinity);

}  // namespace coseg
