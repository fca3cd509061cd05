// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file initial.hpp
/// The initial co-segmentation (paper, section 4): all primitive patches of
/// all shapes are clustered together by a normalized cut.
///
/// Patch descriptor: for every descriptor column c, the area-weighted
/// histogram of the patch's face values over `bins` equal bins spanning the
/// set-wide robust range of c (the area-weighted `rangeQuantile` and
/// 1 - `rangeQuantile` quantiles over all faces of all shapes; values outside
/// are clamped into the end bins). Columns that are constant over the set are
/// ignored.
///
/// Distance (Eq. 2): d(p_i, p_j) = sum_c w_c EMD_c(p_i, p_j)^2, with the exact
/// 1-D earth mover's distance between the normalized histograms, i.e. the L1
/// distance between their cumulative histograms, divided by `bins` so that it
/// is in units of the column's robust range (in [0, 1), independent of the bin
/// count). w_c = weights[kind(c)] / (number of columns of that kind): a kind
/// with several columns (shape contexts) weighs as much in total as a kind
/// with one, whose weight the paper gives.
///
/// Affinity (Eq. 3): A_ij = exp(-d_ij / (2 sigma_i sigma_j)), the local
/// scaling of Zelnik-Manor & Perona 2004 in place of the global sigma^2:
/// sigma_i = sqrt(d to the `scaleNeighbor`-th nearest patch). With
/// scaleNeighbor = 0, sigma^2 = the median of all d_ij (global, Eq. 3 as written).
/// A_ii = 0. Up to `denseLimit` patches A is dense; beyond, only the
/// `neighbors` nearest patches of each patch are kept (symmetrized by union).
///
/// Clustering: the k smallest eigenvectors of (D - W) v = lambda D v
/// (spectral.hpp), rows normalized, k-means++ with `kmeansRestarts` restarts.
/// With `areaWeighted`, W_ij = a_i a_j A_ij where a_i is the patch's share of
/// its shape's area times the patch count of that shape (mean 1), so that a
/// big patch weighs like the many small ones that would cover it.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "coseg/descriptors.hpp"
#include "coseg/patches.hpp"

namespace coseg {

/// One shape of the set, by reference (nothing is copied or modified).
struct InitialShape {
  /// #T triangle areas (DualGraph::area).
  const Eigen::VectorXd* area = nullptr;
  /// #T x d face descriptors; every shape must have the same columns.
  const FaceDescriptors* descriptors = nullptr;
  /// The shape's over-segmentation.
  const OverSegmentation* patches = nullptr;
  /// The shape's dual graph, for InitialOptions::adjacency (a shape without
  /// one gets no adjacency terms).
  const DualGraph* graph = nullptr;
};

struct InitialOptions {
  /// k, the number of clusters (about the number of semantic parts).
  /// 0: chosen by the largest gap lambda_{k} - lambda_{k-1} among k = 2..10
  /// (a heuristic that over-splits with local scaling: pass k where known).
  int clusters = 0;
  /// Weights by DescriptorKind: AGD, CF, SDF, SC, HKS, Extra. The paper
  /// (section 6) uses (0.7, 0.7, 0.3, 0.3) for its four; the defaults keep
  /// its AGD and SDF weights, drop the conformal factor and the shape
  /// contexts in both stages (RefineOptions::weights), and add the heat
  /// kernel signature (beyond the paper) at 0.5. CF and SC tell the inside
  /// of a thin wall from its outside (the two clusters of the Cup category
  /// came out as inner vs outer surface), which no semantic part follows:
  /// without them the PSB mean accuracy rose from 63.9% to 69.2% (round 5);
  /// the HKS then lifts it to 73.3% (round 7 of docs/tuning.md).
  /// Round 9 dropped the AGD here as well (PSB mean 75.6% -> 77.9%; Human
  /// 66% -> 79%): with the HKS, whose large scales carry the same
  /// centre-to-extremity information, the AGD's bands only split limbs.
  std::array<double, kDescriptorKinds> weights = {0.0, 0.0, 0.3, 0.0, 0.5, 0.3};
  /// Histogram bins per descriptor column.
  int bins = 16;
  /// Robust range of each column: [q, 1 - q] area-weighted quantiles.
  double rangeQuantile = 0.01;
  /// k-means restarts on the spectral embedding.
  int kmeansRestarts = 10;
  /// Up to this many patches the affinity is dense; beyond, k-nearest-neighbour sparse.
  int denseLimit = 4000;
  /// Neighbours kept per patch in the sparse affinity.
  int neighbors = 30;
  /// Local-scaling neighbour for sigma_i; 0 = one global sigma (median).
  int scaleNeighbor = 7;
  /// Weight patches by area in the normalized cut (see above).
  bool areaWeighted = false;
  /// Factor on the affinity of two patches of the same shape (in [0, 1]);
  /// 1 = Eq. 3 as it is.
  double sameShapeAffinity = 1.0;
  /// Over-clustering: the spectral step makes round(overCluster * k)
  /// clusters (>= k), then merges, greedily, the pair whose merge gives the
  /// least k-way normalized cut (sum over clusters of cut / volume) until k
  /// remain. 1 = plain normalized cuts into k.
  double overCluster = 1.0;
  /// Weight of the adjacency of two patches of the same shape, added to
  /// their affinity: adjacency * b_pq^2, b_pq the length-weighted mean over
  /// their shared boundary of 1 / (1 + D(e)) (patches.hpp's edge affinity
  /// over the edge length): near 1 across smooth surface, near 0 along a
  /// concave crease. It ties the patches of one part together where they
  /// meet smoothly. 0 = Eq. 3 alone (the default). Measured on PSB
  /// (docs/tuning.md round 8, with the round-8 refinement): at 2 the initial
  /// accuracy rises from 60.3% to 64.6%, but the final one falls from 76.3%
  /// to 75.8% (mean of seeds 1-3; Ant 76.5% -> 66.4% at every seed).
  double adjacency = 0.0;
  /// Standardize every descriptor column on each shape (area-weighted mean
  /// 0, deviation 1) before the set-wide ranges and histograms, as the
  /// refinement does (RefineOptions::standardizePerShape).
  bool standardizePerShape = false;
  /// Optional n x n affinity (n = the patches of all shapes, shape by shape
  /// in input order, each shape's in patch-id order), symmetric, finite and
  /// >= 0, added to Eq. 3's affinity (e.g. patch correspondences carried
  /// by functional maps; bench/pipeline/bench_fmap.cpp). Null = none.
  std::shared_ptr<const Eigen::MatrixXd> extraAffinity;
  uint64_t seed = 1;
};

struct InitialResult {
  /// Per shape, per triangle: the cluster in [0, k).
  std::vector<Eigen::VectorXi> labels;
  /// Per shape, per patch: the cluster in [0, k).
  std::vector<Eigen::VectorXi> patchCluster;
  /// The k used (options.clusters or the eigengap choice).
  int clusters = 0;
};

/// Clusters the patches of all shapes.
/// \throw InvalidInput on missing pointers, size mismatches, differing
///        descriptor columns, non-finite values or bad options.
InitialResult initialCoSegmentation(const std::vector<InitialShape>& shapes, const InitialOptions& options = {});

/// The exact 1-D earth mover's distance between two histograms on the same
/// equal bins (each normalized to sum 1 first; ground distance 1 between
/// neighbouring bins): sum_b |F_a(b) - F_b(b)| with F the cumulative sums.
/// \throw InvalidInput if the sizes differ, a value is negative or a histogram sums to 0.
double earthMoversDistance1D(const Eigen::VectorXd& a, const Eigen::VectorXd& b);

}  // namespace coseg
