// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// What the initial co-segmentation (initial.hpp) and the choice of k
// (cluster_count.hpp) share: the patch histograms of a set, Eq. 2's distance
// between them, and the smallest eigenpairs of Eq. 3's normalized Laplacian.
#include <Eigen/Core>
#include <vector>

#include "coseg/common_options.hpp"
#include "coseg/initial.hpp"
#include "coseg/spectral.hpp"

namespace coseg::initial_detail {

/// Checks the shapes and options of the initial stage (`where` names the
/// caller in the messages). \throw InvalidInput.
void validateInitialInput(const std::vector<InitialShape>& shapes, const CommonOptions& common,
                          const InitialOptions& options, const std::string& where);

/// Eq. 2: d(i, j) = sum_c w_c EMD_c^2 between the patches' cumulative
/// histograms (C blocks of B - 1 values per row), the EMD in units of the
/// robust range (the 1/B).
class PatchDistance {
 public:
  PatchDistance(const Eigen::MatrixXd& cdf, const std::vector<double>& activeWeight, int bins);
  int patches() const { return static_cast<int>(F_.rows()); }
  double operator()(int i, int j) const;
  /// The distance restricted to the patches `rows` (in that order).
  PatchDistance subset(const std::vector<int>& rows) const;

 private:
  PatchDistance() = default;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> F_;
  int C_ = 0, B_ = 0;
  std::vector<double> wcol_;  // per active column: w_c / B^2
};

/// Every patch of every shape, shape by shape, each in patch-id order.
struct PatchSpace {
  PatchDistance distance;
  /// firstPatch[s] = the index of shape s's patch 0; firstPatch[S] = all patches.
  std::vector<int> firstPatch;
  /// Per patch: its area over its shape's total area (each shape sums to 1;
  /// a shape of zero area counts faces instead).
  Eigen::VectorXd shapeShare;
};

/// Per shape, its owner among the processes (spread.hpp), which alone
/// holds its descriptors and its triangles' patch ids.
std::vector<int> initialOwners(const std::vector<InitialShape>& shapes);

/// The patch histograms and distances of a validated set.
PatchSpace buildPatchSpace(const std::vector<InitialShape>& shapes, const InitialOptions& options);

/// Eq. 3's affinity on the patches of `distance` (dense up to
/// options.denseLimit, else the options.neighbors nearest), locally scaled,
/// and its `wanted` smallest normalized-Laplacian eigenpairs.
/// `spread`, when given (the whole set's patches, every process calling):
/// the nearest-neighbour rows are searched a share a process.
SpectralEigenpairs patchSpectrum(const PatchDistance& distance, int wanted, const InitialOptions& options,
                                 const ShapeSpread* spread = nullptr);

}  // namespace coseg::initial_detail
