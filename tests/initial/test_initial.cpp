// SPDX-License-Identifier: GPL-3.0-or-later
// Initial co-segmentation: the exact 1-D EMD on hand-made histograms, and
// recovery of planted part clusters over a family of shapes.
#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <vector>

#include "coseg/errors.hpp"
#include "coseg/initial.hpp"

namespace {

using Eigen::VectorXd;

VectorXd hist(std::initializer_list<double> v) {
  VectorXd h(v.size());
  int i = 0;
  for (double x : v) h[i++] = x;
  return h;
}

TEST(EarthMovers, HandMadeHistograms) {
  // All mass moved from the first to the last of 4 bins: 3 bin widths.
  EXPECT_DOUBLE_EQ(coseg::earthMoversDistance1D(hist({1, 0, 0, 0}), hist({0, 0, 0, 1})), 3.0);
  // Half the mass moved by two bins: 1.
  EXPECT_DOUBLE_EQ(coseg::earthMoversDistance1D(hist({0.5, 0.5, 0, 0}), hist({0, 0.5, 0.5, 0})), 1.0);
  EXPECT_DOUBLE_EQ(coseg::earthMoversDistance1D(hist({0.5, 0, 0.5}), hist({0, 1, 0})), 1.0);
  EXPECT_DOUBLE_EQ(coseg::earthMoversDistance1D(hist({2, 1, 1}), hist({2, 1, 1})), 0.0);
  // Histograms are normalized first: a scaled copy is at distance 0.
  EXPECT_DOUBLE_EQ(coseg::earthMoversDistance1D(hist({1, 2, 3}), hist({2, 4, 6})), 0.0);
  // Symmetric and a metric on random histograms.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 50; ++trial) {
    VectorXd a(8), b(8), c(8);
    for (int i = 0; i < 8; ++i) a[i] = u(rng), b[i] = u(rng), c[i] = u(rng);
    const double ab = coseg::earthMoversDistance1D(a, b), ba = coseg::earthMoversDistance1D(b, a);
    EXPECT_DOUBLE_EQ(ab, ba);
    EXPECT_LE(ab, coseg::earthMoversDistance1D(a, c) + coseg::earthMoversDistance1D(c, b) + 1e-12);
  }
  EXPECT_THROW(coseg::earthMoversDistance1D(hist({1, 0}), hist({1, 0, 0})), coseg::InvalidInput);
  EXPECT_THROW(coseg::earthMoversDistance1D(hist({0, 0}), hist({1, 0})), coseg::InvalidInput);
}

// A family of `shapes` shapes with 4 planted parts. Every part has 3-8
// patches of 20-60 faces; per-face descriptors are drawn around a part mean
// (AGD, CF, SDF, 3 shape-context columns), shifted per shape so that no
// single threshold separates the parts in every shape.
struct Family {
  std::vector<VectorXd> area;
  std::vector<coseg::FaceDescriptors> descriptors;
  std::vector<coseg::OverSegmentation> patches;
  std::vector<Eigen::VectorXi> part;  // per triangle
  std::vector<coseg::InitialShape> view() const {
    std::vector<coseg::InitialShape> v;
    for (std::size_t s = 0; s < area.size(); ++s) v.push_back({&area[s], &descriptors[s], &patches[s]});
    return v;
  }
};

Family plantedFamily(int shapes, uint64_t seed, double patchSpread = 0.5) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> patchCount(3, 8), faceCount(20, 60);
  std::uniform_real_distribution<double> areaOf(0.5, 2.0), shift(-0.06, 0.06);
  std::normal_distribution<double> noise(0.0, 0.05);
  const double agd[4] = {0.2, 0.45, 0.6, 0.85}, cf[4] = {0.7, 0.3, 0.6, 0.2}, sdf[4] = {0.8, 0.2, 0.5, 0.3};
  Family f;
  for (int s = 0; s < shapes; ++s) {
    std::vector<double> a, vals;
    std::vector<int> pot, prt;
    int patch = 0;
    const double off = shift(rng);
    for (int q = 0; q < 4; ++q) {
      const int np = patchCount(rng);
      for (int p = 0; p < np; ++p, ++patch) {
        const int nf = faceCount(rng);
        const double patchShift = patchSpread * noise(rng);
        for (int t = 0; t < nf; ++t) {
          a.push_back(areaOf(rng));
          pot.push_back(patch);
          prt.push_back(q);
          vals.push_back(agd[q] + off + patchShift + noise(rng));
          vals.push_back(cf[q] - off + noise(rng));
          vals.push_back(sdf[q] + noise(rng));
          for (int j = 0; j < 3; ++j) vals.push_back(0.5 + 0.1 * j * (q - 1.5) + noise(rng));
        }
      }
    }
    const int nt = static_cast<int>(a.size());
    f.area.push_back(Eigen::Map<VectorXd>(a.data(), nt));
    coseg::FaceDescriptors d;
    d.values = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(vals.data(), nt, 6);
    d.names = {"agd", "cf", "sdf", "sc0", "sc1", "sc2"};
    using K = coseg::DescriptorKind;
    d.kinds = {K::Agd, K::ConformalFactor, K::Sdf, K::ShapeContext, K::ShapeContext, K::ShapeContext};
    f.descriptors.push_back(d);
    coseg::OverSegmentation o;
    o.patchOfTriangle = Eigen::Map<Eigen::VectorXi>(pot.data(), nt);
    o.patchCount = patch;
    f.patches.push_back(o);
    f.part.push_back(Eigen::Map<Eigen::VectorXi>(prt.data(), nt));
  }
  return f;
}

// k clusters at seed 1.
coseg::CommonOptions k(int clusters) {
  coseg::CommonOptions c;
  c.clusters = clusters;
  return c;
}

// Area-weighted accuracy under the best one-to-one map from clusters to parts.
double bestAccuracy(const Family& f, const coseg::InitialResult& r, int k) {
  std::vector<int> perm(k);
  std::iota(perm.begin(), perm.end(), 0);
  double best = 0, total = 0;
  for (const auto& a : f.area) total += a.sum();
  do {
    double hit = 0;
    for (std::size_t s = 0; s < f.area.size(); ++s)
      for (Eigen::Index t = 0; t < f.area[s].size(); ++t)
        if (perm[r.labels[s][t]] == f.part[s][t]) hit += f.area[s][t];
    best = std::max(best, hit / total);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

TEST(InitialCoSegmentation, RecoversPlantedPartsDense) {
  Family f = plantedFamily(12, 1);
  coseg::InitialResult r = coseg::initialCoSegmentation(f.view(), k(4));
  ASSERT_EQ(r.labels.size(), 12u);
  EXPECT_EQ(r.clusters, 4);
  for (std::size_t s = 0; s < 12; ++s) {
    ASSERT_EQ(r.labels[s].size(), f.area[s].size());
    ASSERT_EQ(r.patchCluster[s].size(), f.patches[s].patchCount);
  }
  const double acc = bestAccuracy(f, r, 4);
  RecordProperty("accuracy", std::to_string(acc));
  EXPECT_GE(acc, 0.98);
}

TEST(InitialCoSegmentation, SparseNearestNeighbourAffinityRecoversPlantedParts) {
  Family f = plantedFamily(12, 2);
  coseg::InitialOptions o;
  o.denseLimit = 50;  // force the k-nearest-neighbour path
  o.neighbors = 15;
  const double acc = bestAccuracy(f, coseg::initialCoSegmentation(f.view(), k(4), o), 4);
  RecordProperty("accuracy", std::to_string(acc));
  EXPECT_GE(acc, 0.98);
}

// Eq. 3 as written: one global sigma (the median distance).
TEST(InitialCoSegmentation, GlobalSigmaAlsoRecovers) {
  Family f = plantedFamily(10, 3);
  coseg::InitialOptions o;
  o.scaleNeighbor = 0;
  const double acc = bestAccuracy(f, coseg::initialCoSegmentation(f.view(), k(4), o), 4);
  RecordProperty("accuracy_median_sigma", std::to_string(acc));
  EXPECT_GE(acc, 0.9);
}

// clusters = 0: the eigengap choice is a heuristic (on this family it picks
// 8, over-splitting the 4 parts), so only its contract is checked: k in
// [2, 10] and every cluster used.
TEST(InitialCoSegmentation, AutomaticClusterCountIsInRangeAndUsed) {
  Family f = plantedFamily(12, 4);
  coseg::InitialResult r = coseg::initialCoSegmentation(f.view(), k(0));
  EXPECT_GE(r.clusters, 2);
  EXPECT_LE(r.clusters, 10);
  std::vector<int> used(r.clusters, 0);
  for (const auto& pc : r.patchCluster)
    for (int p = 0; p < pc.size(); ++p) ++used[pc[p]];
  for (int c = 0; c < r.clusters; ++c) EXPECT_GT(used[c], 0) << c;
}

TEST(InitialCoSegmentation, EveryClusterNonEmptyAndDeterministicAtAnyThreadCount) {
  Family f = plantedFamily(8, 5);
  const coseg::CommonOptions seven = k(7);  // more clusters than parts: still all used
  coseg::InitialResult a = coseg::initialCoSegmentation(f.view(), seven), b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    b = coseg::initialCoSegmentation(f.view(), seven);
  }
  std::vector<int> used(7, 0);
  for (std::size_t s = 0; s < f.area.size(); ++s) {
    EXPECT_EQ(a.labels[s], b.labels[s]);
    for (int p = 0; p < f.patches[s].patchCount; ++p) ++used[a.patchCluster[s][p]];
  }
  for (int c = 0; c < 7; ++c) EXPECT_GT(used[c], 0) << "cluster " << c;
}

TEST(InitialCoSegmentation, RejectsBadInput) {
  Family f = plantedFamily(2, 6);
  auto v = f.view();
  EXPECT_THROW(coseg::initialCoSegmentation(v, k(1000000)), coseg::InvalidInput);
  EXPECT_THROW(coseg::initialCoSegmentation({}, k(2)), coseg::InvalidInput);
  EXPECT_THROW(coseg::initialCoSegmentation(v, k(-1)), coseg::InvalidInput);
  Family g = f;
  g.descriptors[1].values(3, 2) = std::nan("");
  EXPECT_THROW(coseg::initialCoSegmentation(g.view(), k(2)), coseg::InvalidInput);
  Family h = f;
  h.patches[0].patchOfTriangle[0] = h.patches[0].patchCount;
  EXPECT_THROW(coseg::initialCoSegmentation(h.view(), k(2)), coseg::InvalidInput);
  coseg::InitialOptions bad;
  bad.bins = 1;
  EXPECT_THROW(coseg::initialCoSegmentation(v, k(2), bad), coseg::InvalidInput);
  bad.bins = 16;
  bad.rangeQuantile = 0.5;
  EXPECT_THROW(coseg::initialCoSegmentation(v, k(2), bad), coseg::InvalidInput);
}

}  // namespace
