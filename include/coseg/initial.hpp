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
/// k and the seed come from CommonOptions.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "coseg/common_options.hpp"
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
};

struct InitialOptions {
  /// Weights by DescriptorKind: AGD, CF, SDF, SC, HKS, Extra. The paper
  /// (section 6) gives (0.7, 0.7, 0.3, 0.3) to its four; the defaults keep
  /// the SDF, drop AGD, CF and SC, and add the heat kernel signature
  /// (docs/defaults.md).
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
  /// Local-scaling neighbour for sigma_i; 0 = one global sigma (the median, Eq. 3 as written).
  int scaleNeighbor = 7;
};

struct InitialResult {
  /// Per shape, per triangle: the cluster in [0, k).
  std::vector<Eigen::VectorXi> labels;
  /// Per shape, per patch: the cluster in [0, k).
  std::vector<Eigen::VectorXi> patchCluster;
  /// The k used (CommonOptions::clusters, or the eigengap's choice where it is 0).
  int clusters = 0;
};

/// Clusters the patches of all shapes into common.clusters clusters (0: the
/// k of the largest eigengap among 2..10, a heuristic that over-splits with
/// local scaling), seeded by common.seed.
/// \throw InvalidInput on missing pointers, size mismatches, differing
///        descriptor columns, non-finite values, bad options, or more
///        clusters than patches.
InitialResult initialCoSegmentation(const std::vector<InitialShape>& shapes, const CommonOptions& common,
                                    const InitialOptions& options = {});

/// The exact 1-D earth mover's distance between two histograms on the same
/// equal bins (each normalized to sum 1 first; ground distance 1 between
/// neighbouring bins): sum_b |F_a(b) - F_b(b)| with F the cumulative sums.
/// \throw InvalidInput if the sizes differ, a value is negative or a histogram sums to 0.
double earthMoversDistance1D(const Eigen::VectorXd& a, const Eigen::VectorXd& b);

}  // namespace coseg
