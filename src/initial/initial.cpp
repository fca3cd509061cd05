// SPDX-License-Identifier: GPL-3.0-or-later
// Initial co-segmentation by clustering all patches; see include/coseg/initial.hpp.
#include "coseg/initial.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "coseg/common_options.hpp"
#include "coseg/errors.hpp"
#include "coseg/spread.hpp"
#include "coseg/spectral.hpp"
#include "initial/patch_space.hpp"

namespace coseg {
namespace {

// Eigengap: k clusters use lambda_0..lambda_{k-1}; the gap after them is
// lambda_k - lambda_{k-1}. The k of the largest gap, k >= 2.
int eigengapClusters(const SpectralEigenpairs& eig, int n) {
  int k = std::min(2, n);
  double bestGap = -1;
  for (int c = 2; c < eig.values.size(); ++c) {
    const double gap = eig.values[c] - eig.values[c - 1];
    if (gap > bestGap) bestGap = gap, k = c;
  }
  return k;
}

}  // namespace

double earthMoversDistance1D(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  if (a.size() != b.size() || a.size() == 0)
    throw InvalidInput("earthMoversDistance1D: histograms of " + std::to_string(a.size()) + " and " +
                       std::to_string(b.size()) + " bins; need the same, non-zero count");
  if ((a.array() < 0).any() || (b.array() < 0).any())
    throw InvalidInput("earthMoversDistance1D: a histogram has a negative bin");
  const double sa = a.sum(), sb = b.sum();
  if (!(sa > 0) || !(sb > 0)) throw InvalidInput("earthMoversDistance1D: a histogram sums to 0");
  double fa = 0, fb = 0, emd = 0;
  for (Eigen::Index i = 0; i + 1 < a.size(); ++i) {
    fa += a[i] / sa;
    fb += b[i] / sb;
    emd += std::abs(fa - fb);
  }
  return emd;
}

InitialResult initialCoSegmentation(const std::vector<InitialShape>& shapes, const CommonOptions& common,
                                    const InitialOptions& o) {
  initial_detail::validateInitialInput(shapes, common, o, "initialCoSegmentation");
  const int S = static_cast<int>(shapes.size());
  const initial_detail::PatchSpace space = initial_detail::buildPatchSpace(shapes, o);
  const int n = space.firstPatch[S];
  const int K = common.clusters;
  if (K > n)
    throw InvalidInput("initialCoSegmentation: " + std::to_string(K) + " clusters asked for " + std::to_string(n) +
                       " patches in all");
  const int wanted = K > 0 ? K : std::min(n, 11);
  const SpectralEigenpairs eig = initial_detail::patchSpectrum(space.distance, wanted, o, &shapeSpread());
  const int k = K > 0 ? K : eigengapClusters(eig, n);
  KMeansOptions km;
  km.restarts = o.kmeansRestarts;
  km.seed = common.seed;
  const Eigen::VectorXi cluster = clusterSpectralEmbedding(eig.vectors.leftCols(k), k, km);

  InitialResult out;
  out.clusters = k;
  out.labels.resize(S);
  out.patchCluster.resize(S);
  for (int s = 0; s < S; ++s) out.patchCluster[s] = cluster.segment(space.firstPatch[s], shapes[s].patches->patchCount);
  // Each shape's face labels on its owner, which alone holds its patch ids
  // (spread.hpp); the others receive them as runs of one label.
  const ShareTopic topic("initial");
  runOwned(
      shapeSpread(), initial_detail::initialOwners(shapes),
      [&](size_t s) {
        const Eigen::VectorXi& pot = shapes[s].patches->patchOfTriangle;
        out.labels[s].resize(pot.size());
        for (Eigen::Index t = 0; t < pot.size(); ++t) out.labels[s][t] = out.patchCluster[s][pot[t]];
      },
      [&](size_t s, std::string& bytes) { bytes::putRuns(bytes, out.labels[s]); },
      [&](size_t s, bytes::Reader& in) { out.labels[s] = in.getRuns(); });
  return out;
}

}  // namespace coseg
