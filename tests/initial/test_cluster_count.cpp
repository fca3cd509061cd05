// SPDX-License-Identifier: GPL-3.0-or-later
// Choosing k: planted families of known part counts give their count, the
// choice repeats at any thread count, `-k` values are parsed or refused by
// name, and the weighted adjusted Rand index matches hand-computed values.
#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <random>
#include <string>
#include <vector>

#include "coseg/cluster_count.hpp"
#include "coseg/errors.hpp"

namespace {

using Eigen::VectorXd;
using Eigen::VectorXi;

// A family of `shapes` shapes, each with every one of `parts` planted parts.
// A part is 2-6 patches of 20-60 faces; its faces' descriptors (one column of
// each kind the initial stage weighs by default: SDF, HKS, extra) scatter
// around the part's mean, which sits on a grid of the 3 columns; each shape
// shifts every column a little, so no threshold is the same in all shapes.
struct Family {
  std::vector<VectorXd> area;
  std::vector<coseg::FaceDescriptors> descriptors;
  std::vector<coseg::OverSegmentation> patches;
  std::vector<coseg::InitialShape> view() const {
    std::vector<coseg::InitialShape> v;
    for (std::size_t s = 0; s < area.size(); ++s) v.push_back({&area[s], &descriptors[s], &patches[s]});
    return v;
  }
};

Family plantedFamily(int parts, int shapes, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> patchCount(2, 6), faceCount(20, 60);
  std::uniform_real_distribution<double> areaOf(0.5, 2.0), shift(-0.03, 0.03);
  std::normal_distribution<double> noise(0.0, 0.04);
  Family f;
  for (int s = 0; s < shapes; ++s) {
    std::vector<double> a, vals;
    std::vector<int> pot;
    int patch = 0;
    const double off[3] = {shift(rng), shift(rng), shift(rng)};
    for (int q = 0; q < parts; ++q) {
      // Part q's mean: its base-3 digits on the grid {0.2, 0.5, 0.8}^3.
      const double mean[3] = {0.2 + 0.3 * (q % 3), 0.2 + 0.3 * ((q / 3) % 3), 0.2 + 0.3 * ((q / 9) % 3)};
      const int np = patchCount(rng);
      for (int p = 0; p < np; ++p, ++patch) {
        const int nf = faceCount(rng);
        for (int t = 0; t < nf; ++t) {
          a.push_back(areaOf(rng));
          pot.push_back(patch);
          for (int c = 0; c < 3; ++c) vals.push_back(mean[c] + off[c] + noise(rng));
        }
      }
    }
    const int nt = static_cast<int>(a.size());
    f.area.push_back(Eigen::Map<VectorXd>(a.data(), nt));
    coseg::FaceDescriptors d;
    d.values = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(vals.data(), nt, 3);
    d.names = {"sdf", "hks", "extra"};
    d.kinds = {coseg::DescriptorKind::Sdf, coseg::DescriptorKind::Hks, coseg::DescriptorKind::Extra};
    f.descriptors.push_back(d);
    coseg::OverSegmentation o;
    o.patchOfTriangle = Eigen::Map<VectorXi>(pot.data(), nt);
    o.patchCount = patch;
    f.patches.push_back(o);
  }
  return f;
}

coseg::CommonOptions seeded(std::uint64_t seed) {
  coseg::CommonOptions c;
  c.seed = seed;
  return c;
}

class PlantedParts : public ::testing::TestWithParam<int> {};

// Every part is in every shape and apart from the others: the count is
// found exactly, at two seeds, by the default criterion. The highest
// stability alone is not enough: coarser levels of the planted grid (k = 2,
// 3) are as stable as the parts, which are found again in every subset.
TEST_P(PlantedParts, DefaultCriterionFindsTheirCount) {
  const int parts = GetParam();
  for (std::uint64_t seed : {1u, 2u}) {
    const Family f = plantedFamily(parts, 12, 10 * parts + seed);
    const coseg::ClusterCountChoice c = coseg::chooseClusterCount(f.view(), seeded(seed));
    EXPECT_EQ(c.clusters, parts) << "seed " << seed;
    EXPECT_EQ(c.criterion, coseg::ClusterCountCriterion::FinestStable);
    EXPECT_GE(c.candidates[parts - 2].stability, 0.99) << "seed " << seed;
    ASSERT_EQ(c.candidates.size(), 11u);  // k = 2..12
    for (std::size_t i = 0; i < c.candidates.size(); ++i) {
      EXPECT_EQ(c.candidates[i].clusters, static_cast<int>(i) + 2);
      EXPECT_EQ(c.candidates[i].subsetStability.size(), static_cast<std::size_t>(coseg::ClusterCountOptions{}.resamples));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Counts, PlantedParts, ::testing::Values(2, 3, 4, 5, 6, 8));

TEST(ClusterCount, SameChoiceAndScoresAtAnyThreadCount) {
  const Family f = plantedFamily(5, 10, 7);
  const coseg::ClusterCountChoice a = coseg::chooseClusterCount(f.view(), seeded(3));
  coseg::ClusterCountChoice b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    b = coseg::chooseClusterCount(f.view(), seeded(3));
  }
  EXPECT_EQ(a.clusters, b.clusters);
  ASSERT_EQ(a.candidates.size(), b.candidates.size());
  for (std::size_t i = 0; i < a.candidates.size(); ++i) {
    EXPECT_EQ(a.candidates[i].score, b.candidates[i].score) << i;
    EXPECT_EQ(a.candidates[i].subsetStability, b.candidates[i].subsetStability) << i;
  }
  EXPECT_EQ(a.eigenvalues, b.eigenvalues);
}

TEST(ClusterCount, RangeIsHonouredAndCappedByThePatches) {
  const Family f = plantedFamily(6, 8, 9);
  coseg::ClusterCountOptions o;
  o.minClusters = 3;
  o.maxClusters = 4;
  const coseg::ClusterCountChoice c = coseg::chooseClusterCount(f.view(), seeded(1), {}, o);
  ASSERT_EQ(c.candidates.size(), 2u);
  EXPECT_TRUE(c.clusters == 3 || c.clusters == 4);
  // Two shapes of 2 parts of 2 patches at least: 8 patches or more; a range
  // beyond them is cut at the patch count.
  const Family small = plantedFamily(2, 2, 4);
  int patches = 0;
  for (const auto& p : small.patches) patches += p.patchCount;
  o.minClusters = 2;
  o.maxClusters = 64;
  const coseg::ClusterCountChoice s = coseg::chooseClusterCount(small.view(), seeded(1), {}, o);
  EXPECT_EQ(s.candidates.back().clusters, patches);
}

TEST(ClusterCount, BadOptionsAreRefused) {
  const Family f = plantedFamily(3, 4, 5);
  coseg::ClusterCountOptions o;
  o.minClusters = 5;
  o.maxClusters = 3;
  EXPECT_THROW(coseg::chooseClusterCount(f.view(), seeded(1), {}, o), coseg::InvalidInput);
  o = {};
  o.resamples = 0;
  EXPECT_THROW(coseg::chooseClusterCount(f.view(), seeded(1), {}, o), coseg::InvalidInput);
  o = {};
  o.keepShapes = 0;
  EXPECT_THROW(coseg::chooseClusterCount(f.view(), seeded(1), {}, o), coseg::InvalidInput);
  EXPECT_THROW(coseg::chooseClusterCount({}, seeded(1)), coseg::InvalidInput);
}

TEST(ClusterArgument, NumbersAutoAndRangesAreParsed) {
  EXPECT_EQ(coseg::parseClusterArgument("5").clusters, 5);
  EXPECT_EQ(coseg::parseClusterArgument("64").clusters, 64);
  const coseg::ClusterArgument a = coseg::parseClusterArgument("auto");
  EXPECT_EQ(a.clusters, 0);
  EXPECT_EQ(a.minClusters, coseg::ClusterCountOptions{}.minClusters);
  EXPECT_EQ(a.maxClusters, coseg::ClusterCountOptions{}.maxClusters);
  const coseg::ClusterArgument r = coseg::parseClusterArgument("auto:3-7");
  EXPECT_EQ(r.clusters, 0);
  EXPECT_EQ(r.minClusters, 3);
  EXPECT_EQ(r.maxClusters, 7);
  EXPECT_EQ(coseg::parseClusterArgument("auto:4-4").maxClusters, 4);
  const coseg::ClusterArgument levels = coseg::parseClusterArgument("6,3");
  EXPECT_EQ(levels.clusters, 6);
  EXPECT_EQ(levels.coarser, (std::vector<int>{3}));
  EXPECT_EQ(coseg::parseClusterArgument("2,8,4").coarser, (std::vector<int>{2, 4}));
  EXPECT_TRUE(coseg::parseClusterArgument("5").coarser.empty());
}

TEST(ClusterArgument, BadValuesAreRefusedNamingTheFlag) {
  for (const std::string bad : {"foo", "", "1", "65", "-3", "3.5", "auto:5-3", "auto:1-4", "auto:3-65", "auto:3-",
                                "auto:-4", "auto:", "auto3-4", "auto:3-4-5", " 4", "3,3", "3,", ",3", "3,1", "auto,3",
                                "3,65"}) {
    try {
      coseg::parseClusterArgument(bad, "-k");
      ADD_FAILURE() << "'" << bad << "' was accepted";
    } catch (const coseg::InvalidInput& e) {
      EXPECT_EQ(std::string(e.what()).rfind("-k " + bad + ":", 0), 0u) << e.what();
    }
  }
}

TEST(WeightedAdjustedRandIndex, HandComputedValues) {
  const VectorXi a = (VectorXi(4) << 0, 0, 1, 1).finished();
  const VectorXd ones = VectorXd::Ones(4);
  // The same partition under other names: 1.
  EXPECT_DOUBLE_EQ(coseg::weightedAdjustedRandIndex(a, (VectorXi(4) << 7, 7, 2, 2).finished(), ones), 1.0);
  // {0,0,1,1} against {0,1,0,1}: sum n_ij^2 = 4, sum a^2 = sum b^2 = 8,
  // expected 8 * 8 / 16 = 4, max 8: (4 - 4) / (8 - 4) = 0.
  EXPECT_DOUBLE_EQ(coseg::weightedAdjustedRandIndex(a, (VectorXi(4) << 0, 1, 0, 1).finished(), ones), 0.0);
  // {0,0,1,1} against {0,0,0,1}: n = (2, 1, 1) -> 6; rows 8; cols 9 + 1 = 10;
  // expected 80 / 16 = 5; max 9: (6 - 5) / (9 - 5) = 0.25.
  EXPECT_DOUBLE_EQ(coseg::weightedAdjustedRandIndex(a, (VectorXi(4) << 0, 0, 0, 1).finished(), ones), 0.25);
  // A weight of 2 counts as two items of weight 1.
  const VectorXd w = (VectorXd(3) << 2, 1, 1).finished();
  EXPECT_DOUBLE_EQ(coseg::weightedAdjustedRandIndex((VectorXi(3) << 0, 1, 1).finished(),
                                                    (VectorXi(3) << 0, 0, 1).finished(), w),
                   0.25);
  // Both one part: 1.
  EXPECT_DOUBLE_EQ(coseg::weightedAdjustedRandIndex(VectorXi::Zero(3), VectorXi::Zero(3), VectorXd::Ones(3)), 1.0);
  EXPECT_THROW(coseg::weightedAdjustedRandIndex(a, VectorXi::Zero(3), ones), coseg::InvalidInput);
  EXPECT_THROW(coseg::weightedAdjustedRandIndex(a, (VectorXi(4) << 0, -1, 0, 0).finished(), ones), coseg::InvalidInput);
}

}  // namespace
