// SPDX-License-Identifier: GPL-3.0-or-later
// Initial co-segmentation: the exact 1-D EMD on hand-made histograms, and
// recovery of planted part clusters over a family of shapes.
#include <gtest/gtest.h>

#include <memory>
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
  coseg::InitialOptions o;
  o.clusters = 4;
  coseg::InitialResult r = coseg::initialCoSegmentation(f.view(), o);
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
  o.clusters = 4;
  o.denseLimit = 50;  // force the k-nearest-neighbour path
  o.neighbors = 15;
  const double acc = bestAccuracy(f, coseg::initialCoSegmentation(f.view(), o), 4);
  RecordProperty("accuracy", std::to_string(acc));
  EXPECT_GE(acc, 0.98);
}

TEST(InitialCoSegmentation, GlobalSigmaAndAreaWeightingAlsoRecover) {
  Family f = plantedFamily(10, 3);
  for (int variant = 0; variant < 2; ++variant) {
    coseg::InitialOptions o;
    o.clusters = 4;
    if (variant == 0) o.scaleNeighbor = 0;
    if (variant == 1) o.areaWeighted = true;
    const double acc = bestAccuracy(f, coseg::initialCoSegmentation(f.view(), o), 4);
    RecordProperty(variant == 0 ? "accuracy_median_sigma" : "accuracy_area_weighted", std::to_string(acc));
    EXPECT_GE(acc, 0.9) << "variant " << variant;
  }
}

// Over-clustering into 2k or 3k clusters, then greedy normalized-cut merges,
// gives back exactly k clusters that still follow the planted parts; with no
// same-shape affinities the parts are recovered as well.
TEST(InitialCoSegmentation, OverClusteringMergesBackToThePlantedParts) {
  Family f = plantedFamily(12, 7);
  for (double over : {2.0, 3.0}) {
    coseg::InitialOptions o;
    o.clusters = 4;
    o.overCluster = over;
    const coseg::InitialResult r = coseg::initialCoSegmentation(f.view(), o);
    EXPECT_EQ(r.clusters, 4);
    std::vector<int> used(4, 0);
    for (const auto& pc : r.patchCluster)
      for (int p = 0; p < pc.size(); ++p) {
        ASSERT_GE(pc[p], 0);
        ASSERT_LT(pc[p], 4);
        ++used[pc[p]];
      }
    for (int c = 0; c < 4; ++c) EXPECT_GT(used[c], 0) << "cluster " << c << ", over " << over;
    const double acc = bestAccuracy(f, r, 4);
    RecordProperty("accuracy_over" + std::to_string(static_cast<int>(over)), std::to_string(acc));
    EXPECT_GE(acc, 0.95) << "over " << over;
  }
  coseg::InitialOptions o;
  o.clusters = 4;
  o.sameShapeAffinity = 0;
  EXPECT_GE(bestAccuracy(f, coseg::initialCoSegmentation(f.view(), o), 4), 0.95);
}

// A chain dual graph over each shape's triangles in their order (grouped by
// part, then patch): consecutive triangles share an edge of length 1, nearly
// flat inside a part, a concave right angle where the part changes.
std::vector<coseg::DualGraph> chainGraphs(const Family& f) {
  std::vector<coseg::DualGraph> out;
  for (std::size_t s = 0; s < f.area.size(); ++s) {
    coseg::DualGraph g;
    const int n = static_cast<int>(f.area[s].size());
    g.area = f.area[s];
    g.centroid = Eigen::MatrixXd::Zero(n, 3);
    for (int t = 0; t < n; ++t) g.centroid(t, 0) = t;
    for (int t = 0; t + 1 < n; ++t) {
      coseg::DualEdge e;
      e.a = t;
      e.b = t + 1;
      e.length = 1;
      e.bend = f.part[s][t] == f.part[s][t + 1] ? 0.02 : 1.5707963;
      g.edges.push_back(e);
    }
    out.push_back(std::move(g));
  }
  return out;
}

// Same-shape adjacency (InitialOptions::adjacency): where patch histograms
// alone blur the parts (a large spread of each patch's descriptors), tying the
// patches that meet across smooth surface recovers them; the patches of one
// part meet smoothly, different parts at creases.
TEST(InitialCoSegmentation, AdjacencyAcrossSmoothBoundariesTiesThePatchesOfAPart) {
  Family f = plantedFamily(12, 5, 6.0);
  const std::vector<coseg::DualGraph> graphs = chainGraphs(f);
  std::vector<coseg::InitialShape> view = f.view();
  for (std::size_t s = 0; s < view.size(); ++s) view[s].graph = &graphs[s];
  coseg::InitialOptions o;
  o.clusters = 4;
  o.weights = {0.7, 0, 0.3, 0, 0, 0};  // AGD and SDF only, whatever the defaults
  o.adjacency = 0;
  const double without = bestAccuracy(f, coseg::initialCoSegmentation(view, o), 4);
  o.adjacency = 2;
  const double with = bestAccuracy(f, coseg::initialCoSegmentation(view, o), 4);
  RecordProperty("accuracy_without", std::to_string(without));
  RecordProperty("accuracy_with", std::to_string(with));
  EXPECT_LT(without, 0.9);
  EXPECT_GE(with, 0.95);
  // Shapes without a graph get no adjacency terms: the same as adjacency 0.
  const coseg::InitialResult noGraphs = coseg::initialCoSegmentation(f.view(), o);
  o.adjacency = 0;
  const coseg::InitialResult zero = coseg::initialCoSegmentation(view, o);
  for (std::size_t s = 0; s < view.size(); ++s) EXPECT_EQ(noGraphs.labels[s], zero.labels[s]);
  // A graph that does not match the shape, or a negative weight: clear errors.
  o.adjacency = 2;
  std::vector<coseg::InitialShape> wrong = view;
  wrong[1].graph = &graphs[0];
  ASSERT_NE(graphs[0].nodeCount(), graphs[1].nodeCount());
  EXPECT_THROW(coseg::initialCoSegmentation(wrong, o), coseg::InvalidInput);
  o.adjacency = -1;
  EXPECT_THROW(coseg::initialCoSegmentation(view, o), coseg::InvalidInput);
}

// Per-shape standardization: when every shape's descriptors are moved and
// stretched by a shape-specific affine map, set-wide histograms group
// patches by shape; standardized on each shape, the patches see the same
// values as before the maps and the clustering is the one of the unmoved family.
TEST(InitialCoSegmentation, PerShapeStandardizationUndoesShapeOffsets) {
  const Family f = plantedFamily(10, 6);
  Family moved = f;
  for (std::size_t s = 0; s < moved.descriptors.size(); ++s)
    moved.descriptors[s].values = (moved.descriptors[s].values.array() * (1.0 + 0.5 * s) + 0.8 * s).matrix();
  coseg::InitialOptions o;
  o.clusters = 4;
  const double plain = bestAccuracy(moved, coseg::initialCoSegmentation(moved.view(), o), 4);
  o.standardizePerShape = true;
  const coseg::InitialResult a = coseg::initialCoSegmentation(f.view(), o);
  const coseg::InitialResult b = coseg::initialCoSegmentation(moved.view(), o);
  RecordProperty("accuracy_moved_set_wide", std::to_string(plain));
  EXPECT_LT(plain, 0.8);
  EXPECT_GE(bestAccuracy(f, a, 4), 0.95);
  for (std::size_t s = 0; s < f.area.size(); ++s) EXPECT_EQ(a.labels[s], b.labels[s]) << "shape " << s;
}

// clusters = 0: the eigengap choice is a heuristic (on this family it picks
// 8, over-splitting the 4 parts), so only its contract is checked: k in
// [2, 10] and every cluster used.
TEST(InitialCoSegmentation, AutomaticClusterCountIsInRangeAndUsed) {
  Family f = plantedFamily(12, 4);
  coseg::InitialResult r = coseg::initialCoSegmentation(f.view(), {});
  EXPECT_GE(r.clusters, 2);
  EXPECT_LE(r.clusters, 10);
  std::vector<int> used(r.clusters, 0);
  for (const auto& pc : r.patchCluster)
    for (int p = 0; p < pc.size(); ++p) ++used[pc[p]];
  for (int c = 0; c < r.clusters; ++c) EXPECT_GT(used[c], 0) << c;
}

TEST(InitialCoSegmentation, EveryClusterNonEmptyAndDeterministicAtAnyThreadCount) {
  Family f = plantedFamily(8, 5);
  coseg::InitialOptions o;
  o.clusters = 7;  // more clusters than parts: still all used
  coseg::InitialResult a = coseg::initialCoSegmentation(f.view(), o), b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    b = coseg::initialCoSegmentation(f.view(), o);
  }
  std::vector<int> used(7, 0);
  for (std::size_t s = 0; s < f.area.size(); ++s) {
    EXPECT_EQ(a.labels[s], b.labels[s]);
    for (int p = 0; p < f.patches[s].patchCount; ++p) ++used[a.patchCluster[s][p]];
  }
  for (int c = 0; c < 7; ++c) EXPECT_GT(used[c], 0) << "cluster " << c;
}

// An extra affinity (e.g. correspondences between the shapes' patches) that
// ties parts 0 and 3 together, and parts 1 and 2, overrides the descriptors'
// own two-way grouping (parts 0 and 2 against 1 and 3, by the SDF), on the
// dense and on the sparse path.
TEST(InitialCoSegmentation, ExtraAffinityRegroupsThePatches) {
  Family f = plantedFamily(8, 11);
  std::vector<int> first(f.patches.size() + 1, 0), partOf;
  for (std::size_t s = 0; s < f.patches.size(); ++s) {
    first[s + 1] = first[s] + f.patches[s].patchCount;
    std::vector<int> part(f.patches[s].patchCount, -1);
    for (Eigen::Index t = 0; t < f.part[s].size(); ++t) part[f.patches[s].patchOfTriangle[t]] = f.part[s][t];
    partOf.insert(partOf.end(), part.begin(), part.end());
  }
  const int n = first.back();
  // Whether the k = 2 clustering is exactly {parts 0, 3} against {1, 2}.
  auto pairsZeroThree = [&](const coseg::InitialResult& r) {
    int side[4] = {-1, -1, -1, -1};
    for (std::size_t s = 0; s < f.patches.size(); ++s)
      for (int p = 0; p < f.patches[s].patchCount; ++p) {
        const int q = partOf[first[s] + p], c = r.patchCluster[s][p];
        if (side[q] < 0) side[q] = c;
        if (side[q] != c) return false;
      }
    return side[0] == side[3] && side[1] == side[2] && side[0] != side[1];
  };
  coseg::InitialOptions o;
  o.clusters = 2;
  EXPECT_FALSE(pairsZeroThree(coseg::initialCoSegmentation(f.view(), o)));
  Eigen::MatrixXd extra = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (i != j && (partOf[i] % 3 == 0) == (partOf[j] % 3 == 0)) extra(i, j) = 5.0;
  o.extraAffinity = std::make_shared<const Eigen::MatrixXd>(extra);
  EXPECT_TRUE(pairsZeroThree(coseg::initialCoSegmentation(f.view(), o)));
  o.denseLimit = 1;  // the nearest-neighbour path adds it too
  EXPECT_TRUE(pairsZeroThree(coseg::initialCoSegmentation(f.view(), o)));

  coseg::InitialOptions bad = o;
  bad.extraAffinity = std::make_shared<const Eigen::MatrixXd>(Eigen::MatrixXd::Zero(n - 1, n - 1));
  EXPECT_THROW(coseg::initialCoSegmentation(f.view(), bad), coseg::InvalidInput);
  Eigen::MatrixXd lopsided = extra;
  lopsided(0, 1) = 7.0;
  bad.extraAffinity = std::make_shared<const Eigen::MatrixXd>(lopsided);
  EXPECT_THROW(coseg::initialCoSegmentation(f.view(), bad), coseg::InvalidInput);
  Eigen::MatrixXd negative = extra;
  negative(0, 1) = negative(1, 0) = -1.0;
  bad.extraAffinity = std::make_shared<const Eigen::MatrixXd>(negative);
  EXPECT_THROW(coseg::initialCoSegmentation(f.view(), bad), coseg::InvalidInput);
}

TEST(InitialCoSegmentation, RejectsBadInput) {
  Family f = plantedFamily(2, 6);
  auto v = f.view();
  coseg::InitialOptions o;
  o.clusters = 1000000;
  EXPECT_THROW(coseg::initialCoSegmentation(v, o), coseg::InvalidInput);
  EXPECT_THROW(coseg::initialCoSegmentation({}, {}), coseg::InvalidInput);
  Family g = f;
  g.descriptors[1].values(3, 2) = std::nan("");
  EXPECT_THROW(coseg::initialCoSegmentation(g.view(), {}), coseg::InvalidInput);
  Family h = f;
  h.patches[0].patchOfTriangle[0] = h.patches[0].patchCount;
  EXPECT_THROW(coseg::initialCoSegmentation(h.view(), {}), coseg::InvalidInput);
  coseg::InitialOptions bad;
  bad.clusters = 2;
  bad.overCluster = 0.5;
  EXPECT_THROW(coseg::initialCoSegmentation(v, bad), coseg::InvalidInput);
  bad.overCluster = 1;
  bad.sameShapeAffinity = 1.5;
  EXPECT_THROW(coseg::initialCoSegmentation(v, bad), coseg::InvalidInput);
}

}  // namespace
