// SPDX-License-Identifier: GPL-3.0-or-later
// Choosing k on the initial stage's spectrum; see include/coseg/cluster_count.hpp.
#include "coseg/cluster_count.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cctype>
#include <limits>
#include <cmath>
#include <map>
#include <numeric>
#include <string>
#include <vector>

#include "coseg/errors.hpp"
#include "coseg/spread.hpp"
#include "coseg/random.hpp"
#include "coseg/spectral.hpp"
#include "initial/patch_space.hpp"

namespace coseg {
namespace {

// k-means on the first k eigenvectors, as initialCoSegmentation clusters.
Eigen::VectorXi clusterAt(const SpectralEigenpairs& eig, int k, std::uint64_t seed, const InitialOptions& o) {
  KMeansOptions km;
  km.restarts = o.kmeansRestarts;
  km.seed = seed;
  return clusterSpectralEmbedding(eig.vectors.leftCols(k), k, km);
}

// round(keep * S) distinct shapes (at least 2, at most S), ascending.
std::vector<int> drawShapes(int S, double keep, std::uint64_t seed) {
  const int m = std::clamp(static_cast<int>(std::lround(keep * S)), std::min(2, S), S);
  std::vector<int> order(S);
  std::iota(order.begin(), order.end(), 0);
  random::SplitMix64 rng(seed);
  for (int i = 0; i < m; ++i) std::swap(order[i], order[i + static_cast<int>(rng.below(S - i))]);
  order.resize(m);
  std::sort(order.begin(), order.end());
  return order;
}

// Mean over the k clusters of the fraction of shapes holding >= share of it.
double presence(const Eigen::VectorXi& cluster, int k, const initial_detail::PatchSpace& space, double share) {
  const int S = static_cast<int>(space.firstPatch.size()) - 1;
  double total = 0;
  for (int s = 0; s < S; ++s) {
    std::vector<double> held(k, 0.0);
    for (int p = space.firstPatch[s]; p < space.firstPatch[s + 1]; ++p) held[cluster[p]] += space.shapeShare[p];
    for (int c = 0; c < k; ++c) total += held[c] >= share ? 1 : 0;
  }
  return total / (static_cast<double>(k) * S);
}

}  // namespace

std::string clusterCountCriterionName(ClusterCountCriterion c) {
  switch (c) {
    case ClusterCountCriterion::Eigengap: return "eigengap";
    case ClusterCountCriterion::Stability: return "stability";
    case ClusterCountCriterion::FinestStable: return "finest-stable";
  }
  return "?";
}

ClusterCountCriterion parseClusterCountCriterion(const std::string& name) {
  for (ClusterCountCriterion c : {ClusterCountCriterion::Eigengap, ClusterCountCriterion::Stability,
                                  ClusterCountCriterion::FinestStable})
    if (clusterCountCriterionName(c) == name) return c;
  throw InvalidInput("unknown k criterion '" + name +
                     "' (expected finest-stable, stability or eigengap)");
}

namespace {

// A whole decimal number in [2, 64], or -1.
int partCount(const std::string& text) {
  if (text.empty() || text.size() > 2 || !std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c); }))
    return -1;
  const int k = std::stoi(text);
  return k >= 2 && k <= 64 ? k : -1;
}

}  // namespace

ClusterArgument parseClusterArgument(const std::string& text, const std::string& flag) {
  const std::string expected =
      "expected a number of parts in [2, 64], a list of them (3,6), 'auto' or 'auto:LO-HI' with 2 <= LO <= HI <= 64";
  ClusterArgument a;
  if (text == "auto") return a;
  if (text.rfind("auto:", 0) == 0) {
    const std::string range = text.substr(5);
    const size_t dash = range.find('-');
    const int lo = dash == std::string::npos ? -1 : partCount(range.substr(0, dash));
    const int hi = dash == std::string::npos ? -1 : partCount(range.substr(dash + 1));
    if (lo < 0 || hi < 0 || lo > hi) throw InvalidInput(flag + " " + text + ": " + expected);
    a.minClusters = lo;
    a.maxClusters = hi;
    return a;
  }
  if (text.find(',') != std::string::npos) {  // levels: "3,6"
    std::vector<int> levels;
    size_t start = 0;
    for (size_t comma; start <= text.size(); start = comma + 1) {
      comma = std::min(text.find(',', start), text.size());
      const int k = partCount(text.substr(start, comma - start));
      if (k < 0 || std::find(levels.begin(), levels.end(), k) != levels.end())
        throw InvalidInput(flag + " " + text + ": expected distinct numbers of parts in [2, 64], e.g. 3,6");
      levels.push_back(k);
    }
    std::sort(levels.begin(), levels.end());
    a.clusters = levels.back();
    a.coarser.assign(levels.begin(), levels.end() - 1);
    return a;
  }
  a.clusters = partCount(text);
  if (a.clusters < 0) throw InvalidInput(flag + " " + text + ": " + expected);
  return a;
}

void validateClusterCountOptions(const ClusterCountOptions& o) {
  if (o.minClusters < 2 || o.maxClusters > 64 || o.minClusters > o.maxClusters)
    throw InvalidInput("-k auto:" + std::to_string(o.minClusters) + "-" + std::to_string(o.maxClusters) +
                       ": the range of k must satisfy 2 <= LO <= HI <= 64");
  if (!(o.tolerance >= 0) || !std::isfinite(o.tolerance))
    throw InvalidInput("chooseClusterCount: tolerance must be finite and >= 0");
  if (o.resamples < 1) throw InvalidInput("chooseClusterCount: resamples must be >= 1");
  if (!(o.keepShapes > 0 && o.keepShapes <= 1)) throw InvalidInput("chooseClusterCount: keepShapes must be in (0, 1]");
  if (!(o.presenceShare >= 0 && o.presenceShare < 1))
    throw InvalidInput("chooseClusterCount: presenceShare must be in [0, 1)");
}

double weightedAdjustedRandIndex(const Eigen::VectorXi& a, const Eigen::VectorXi& b, const Eigen::VectorXd& w) {
  if (a.size() != b.size() || a.size() != w.size())
    throw InvalidInput("weightedAdjustedRandIndex: " + std::to_string(a.size()) + ", " + std::to_string(b.size()) +
                       " labels and " + std::to_string(w.size()) + " weights; all must match");
  std::map<std::pair<int, int>, double> joint;
  std::map<int, double> rows, cols;
  double total = 0;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    if (a[i] < 0 || b[i] < 0 || !(w[i] >= 0))
      throw InvalidInput("weightedAdjustedRandIndex: item " + std::to_string(i) + " has a negative label or weight");
    joint[{a[i], b[i]}] += w[i];
    rows[a[i]] += w[i];
    cols[b[i]] += w[i];
    total += w[i];
  }
  double index = 0, sa = 0, sb = 0;
  for (const auto& [key, v] : joint) index += v * v;
  for (const auto& [key, v] : rows) sa += v * v;
  for (const auto& [key, v] : cols) sb += v * v;
  const double expected = total > 0 ? sa * sb / (total * total) : 0;
  const double maximum = 0.5 * (sa + sb);
  if (!(maximum - expected > 1e-15 * std::max(1.0, maximum))) return 1.0;  // both one part
  return (index - expected) / (maximum - expected);
}

ClusterCountChoice chooseClusterCount(const std::vector<InitialShape>& shapes, const CommonOptions& common,
                                      const InitialOptions& o, const ClusterCountOptions& options) {
  CommonOptions c = common;
  c.clusters = 0;
  initial_detail::validateInitialInput(shapes, c, o, "chooseClusterCount");
  validateClusterCountOptions(options);
  const int S = static_cast<int>(shapes.size());
  const initial_detail::PatchSpace space = initial_detail::buildPatchSpace(shapes, o);
  const int n = space.firstPatch[S];
  if (n < options.minClusters)
    throw InvalidInput("-k auto: the set has " + std::to_string(n) + " patches in all, fewer than k = " +
                       std::to_string(options.minClusters));
  const int lo = options.minClusters, hi = std::min(options.maxClusters, n);
  const SpectralEigenpairs eig = initial_detail::patchSpectrum(space.distance, std::min(n, hi + 1), o, &shapeSpread());
  const int K = hi - lo + 1;
  std::vector<Eigen::VectorXi> whole(K);
  tbb::parallel_for(0, K, [&](int i) { whole[i] = clusterAt(eig, lo + i, common.seed, o); });

  // Each subset of shapes: its own spectrum, clustered at every k.
  std::vector<std::vector<double>> agreement(options.resamples, std::vector<double>(K, 0.0));
  tbb::parallel_for(0, options.resamples, [&](int r) {
    const std::uint64_t seed = random::deriveSeed(common.seed, random::salt::kClusterCount + static_cast<std::uint64_t>(r));
    std::vector<int> rows;
    for (int s : drawShapes(S, options.keepShapes, seed))
      for (int p = space.firstPatch[s]; p < space.firstPatch[s + 1]; ++p) rows.push_back(p);
    const int m = static_cast<int>(rows.size());
    Eigen::VectorXd weight(m);
    for (int j = 0; j < m; ++j) weight[j] = space.shapeShare[rows[j]];
    const SpectralEigenpairs sub = initial_detail::patchSpectrum(space.distance.subset(rows), std::min(m, hi), o);
    for (int i = 0; i < K; ++i) {
      const int k = lo + i;
      if (k > m) continue;
      const Eigen::VectorXi part = clusterAt(sub, k, seed, o);
      Eigen::VectorXi ref(m);
      for (int j = 0; j < m; ++j) ref[j] = whole[i][rows[j]];
      agreement[r][i] = weightedAdjustedRandIndex(part, ref, weight);
    }
  });

  ClusterCountChoice out;
  out.criterion = options.criterion;
  out.eigenvalues.assign(eig.values.data(), eig.values.data() + eig.values.size());
  double best = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < K; ++i) {
    ClusterCountCandidate cand;
    cand.clusters = lo + i;
    cand.eigengap = cand.clusters < eig.values.size() ? eig.values[cand.clusters] - eig.values[cand.clusters - 1] : 0.0;
    for (int r = 0; r < options.resamples; ++r) cand.subsetStability.push_back(agreement[r][i]);
    cand.stability = std::accumulate(cand.subsetStability.begin(), cand.subsetStability.end(), 0.0) / options.resamples;
    cand.presence = presence(whole[i], cand.clusters, space, options.presenceShare);
    switch (options.criterion) {
      case ClusterCountCriterion::Eigengap: cand.score = cand.eigengap; break;
      case ClusterCountCriterion::Stability:
      case ClusterCountCriterion::FinestStable: cand.score = cand.stability; break;
    }
    if (cand.score > best) best = cand.score, out.clusters = cand.clusters;
    out.candidates.push_back(std::move(cand));
  }
  if (options.criterion == ClusterCountCriterion::FinestStable)
    for (const ClusterCountCandidate& cand : out.candidates)
      if (cand.score >= best - options.tolerance) out.clusters = cand.clusters;
  return out;
}

}  // namespace coseg
