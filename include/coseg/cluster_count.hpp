// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file cluster_count.hpp
/// Choosing k, the number of parts, without being told (`coseg run -k auto`):
/// every candidate k in [minClusters, maxClusters] is scored on the initial
/// co-segmentation (initial.hpp), and one is chosen, by default the finest
/// stable k (ClusterCountCriterion::FinestStable), and returned with every
/// candidate's scores. docs/cluster-count.md has the measurements behind the
/// criterion: on the 15 PSB categories it is within 1 of the truth's count
/// on 6.6 on average over twelve seeds (11 at seed 1), no better than a
/// constant k = 4 or 5 (7 of 15).
///
/// Candidates are scored by:
/// - eigengap: lambda_k - lambda_{k-1}, the gap after the k smallest
///   eigenvalues of Eq. 3's normalized Laplacian (the whole set).
/// - stability: how well the clustering into k of the whole set is found
///   again from subsets of its shapes. Each of `resamples` subsets keeps
///   round(keepShapes * S) shapes drawn at random; its patches are clustered
///   on their own (histogram ranges of the whole set, the affinity and its
///   spectrum recomputed), and agreement is the adjusted Rand index between
///   that clustering and the whole set's on the same patches, each patch
///   weighing its share of its shape's area. stability = the mean over the
///   subsets.
/// - presence: the mean over the k clusters of the fraction of shapes in
///   which the cluster holds at least `presenceShare` of the area: a part of
///   a family is found in (nearly) every member.
#include <cstdint>
#include <string>
#include <vector>

#include "coseg/common_options.hpp"
#include "coseg/initial.hpp"

namespace coseg {

/// How the candidates are compared.
enum class ClusterCountCriterion {
  /// The k of the largest eigengap.
  Eigengap,
  /// The k of the highest stability.
  Stability,
  /// The largest k whose stability is within `tolerance` of the highest:
  /// the finest of the (nearly) equally stable clusterings (a coarser level
  /// of a clear hierarchy of parts is as stable as the parts themselves).
  FinestStable,
};

/// "eigengap", "stability", "finest-stable".
std::string clusterCountCriterionName(ClusterCountCriterion c);
/// \throw InvalidInput naming the accepted names.
ClusterCountCriterion parseClusterCountCriterion(const std::string& name);

struct ClusterCountOptions {
  /// The candidates: every k in [minClusters, maxClusters] (2 <= min <= max
  /// <= 64; max is lowered to the number of patches of the set).
  int minClusters = 2;
  int maxClusters = 12;
  ClusterCountCriterion criterion = ClusterCountCriterion::FinestStable;
  /// FinestStable's tolerance on the stability (an adjusted Rand index), >= 0.
  double tolerance = 0.03;
  /// Subsets of shapes for the stability (>= 1).
  int resamples = 64;
  /// Fraction of the shapes each subset keeps, in (0, 1]; at least 2 shapes.
  double keepShapes = 0.5;
  /// A cluster is present in a shape holding at least this share of its area.
  double presenceShare = 0.01;
};

/// One candidate k and its scores.
struct ClusterCountCandidate {
  int clusters = 0;
  /// The criterion's value (higher is better).
  double score = 0;
  double eigengap = 0, stability = 0, presence = 0;
  /// The stability of each subset, in order.
  std::vector<double> subsetStability;
};

struct ClusterCountChoice {
  /// The k chosen: the candidate of highest score (the smallest k on ties;
  /// FinestStable: the largest k within the tolerance of the highest).
  int clusters = 0;
  ClusterCountCriterion criterion = ClusterCountCriterion::FinestStable;
  /// FinestStable's tolerance on the stability (an adjusted Rand index), >= 0.
  double tolerance = 0.03;
  /// Every candidate, by increasing k.
  std::vector<ClusterCountCandidate> candidates;
  /// The smallest eigenvalues of the whole set's normalized Laplacian, ascending.
  std::vector<double> eigenvalues;
};

/// A value of `-k`: a number of parts, several ("3,6": levels, the largest
/// the run's k), or "auto" / "auto:LO-HI" to choose one.
struct ClusterArgument {
  /// The k given (the largest of a list), or 0 for "auto".
  int clusters = 0;
  /// The other levels of a list, increasing (clusterHierarchy, refine.hpp).
  std::vector<int> coarser;
  /// With "auto": the range (ClusterCountOptions' defaults for plain "auto").
  int minClusters = ClusterCountOptions{}.minClusters, maxClusters = ClusterCountOptions{}.maxClusters;
};

/// Parses "N" (2 <= N <= 64), "N1,N2,..." (distinct, each 2..64), "auto" or
/// "auto:LO-HI" (2 <= LO <= HI <= 64);
/// `flag` names the option in the message.
/// \throw InvalidInput naming the flag and the value.
ClusterArgument parseClusterArgument(const std::string& text, const std::string& flag = "-k");

/// Checks the options. \throw InvalidInput naming the field (and `-k auto`'s range).
void validateClusterCountOptions(const ClusterCountOptions& options);

/// Scores every candidate k on the shapes' patches (as initialCoSegmentation
/// sees them, with `initial`) and picks one; common.clusters is ignored,
/// common.seed seeds the subsets and every k-means. The same inputs and seed
/// give the same choice at any thread count.
/// \throw InvalidInput as initialCoSegmentation does, on bad options, or
///        when the set has fewer patches than options.minClusters.
ClusterCountChoice chooseClusterCount(const std::vector<InitialShape>& shapes, const CommonOptions& common,
                                      const InitialOptions& initial = {}, const ClusterCountOptions& options = {});

/// The adjusted Rand index of two labelings of the same items (labels >= 0),
/// each item of weight `weight` (> 0; the pair counts of Hubert and Arabie
/// 1985 with sums of squared weights in place of binomials): 1 for the same
/// partition, about 0 for independent ones. 1 when both have one part.
/// \throw InvalidInput on size mismatches or a negative label or weight.
double weightedAdjustedRandIndex(const Eigen::VectorXi& a, const Eigen::VectorXi& b, const Eigen::VectorXd& weight);

}  // namespace coseg
