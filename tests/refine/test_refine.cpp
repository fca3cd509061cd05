// SPDX-License-Identifier: GPL-3.0-or-later
// The iteration on planted problems: grid dual graphs with two or three
// planted regions, noisy features drawn per region, initial labels with 30%
// of the faces wrong. Plus the pieces with analytic values (Eq. 7 weights,
// standardized features) and determinism at any thread count.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

#include <tbb/global_control.h>

#include "coseg/errors.hpp"
#include "coseg/refine.hpp"

namespace {

using coseg::CommonOptions;
using coseg::DualGraph;
using coseg::RefineOptions;
using coseg::RefineShape;

/// A flat side x side grid of unit squares, each split into two triangles:
/// triangle 2c is (p00, p10, p11), 2c+1 is (p00, p11, p01) of cell c = i*side+j.
DualGraph gridDualGraph(int side) {
  DualGraph g;
  const int n = 2 * side * side;
  g.area = Eigen::VectorXd::Constant(n, 0.5);
  g.normal = Eigen::MatrixXd::Zero(n, 3);
  g.normal.col(2).setOnes();
  g.centroid.resize(n, 3);
  auto cell = [side](int i, int j) { return i * side + j; };
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j) {
      g.centroid.row(2 * cell(i, j)) << i + 2.0 / 3, j + 1.0 / 3, 0;
      g.centroid.row(2 * cell(i, j) + 1) << i + 1.0 / 3, j + 2.0 / 3, 0;
    }
  auto add = [&](int a, int b, double length) {
    coseg::DualEdge e;
    e.a = std::min(a, b);
    e.b = std::max(a, b);
    e.length = length;
    e.bend = 0;
    g.edges.push_back(e);
  };
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j) {
      const int lower = 2 * cell(i, j), upper = lower + 1;
      add(lower, upper, std::sqrt(2.0));                          // diagonal
      if (j > 0) add(lower, 2 * cell(i, j - 1) + 1, 1.0);         // bottom / top
      if (i + 1 < side) add(lower, 2 * cell(i + 1, j) + 1, 1.0);  // right / left
    }
  std::sort(g.edges.begin(), g.edges.end(),
            [](const coseg::DualEdge& x, const coseg::DualEdge& y) { return std::tie(x.a, x.b) < std::tie(y.a, y.b); });
  g.offset.assign(n + 1, 0);
  for (const auto& e : g.edges) ++g.offset[e.a + 1], ++g.offset[e.b + 1];
  for (int t = 0; t < n; ++t) g.offset[t + 1] += g.offset[t];
  g.neighbor.resize(g.offset[n]);
  g.edgeOf.resize(g.offset[n]);
  std::vector<int> fill(g.offset.begin(), g.offset.end() - 1);
  for (size_t k = 0; k < g.edges.size(); ++k) {
    const auto& e = g.edges[k];
    g.neighbor[fill[e.a]] = e.b, g.edgeOf[fill[e.a]++] = static_cast<int>(k);
    g.neighbor[fill[e.b]] = e.a, g.edgeOf[fill[e.b]++] = static_cast<int>(k);
  }
  g.component = Eigen::VectorXi::Zero(n);
  g.componentCount = 1;
  g.totalArea = g.area.sum();
  return g;
}

struct PlantedSet {
  std::vector<DualGraph> graphs;
  std::vector<Eigen::MatrixXd> features;
  std::vector<Eigen::VectorXi> truth, initial;
  std::vector<RefineShape> shapes() const {
    std::vector<RefineShape> out;
    for (size_t s = 0; s < graphs.size(); ++s) out.push_back({&graphs[s], &features[s]});
    return out;
  }
};

/// Options for the flat grids: every edge there sits at the minBend floor
/// (the most expensive cut there is) and a shape has only ~3k faces, so the
/// default omega, measured on real meshes whose parts meet at creases, would
/// make one label cheaper than any boundary; omega = 1 suits this scale
/// (the planted problems are recovered for omega in [0.5, 1], not above 1.5).
RefineOptions flatGridOptions() {
  RefineOptions options;
  options.smoothness = 1.0;
  return options;
}

/// k clusters, the default seed, at most `iterations` iterations.
CommonOptions common(int k, int iterations = 5) {
  CommonOptions c;
  c.clusters = k;
  c.iterations = iterations;
  return c;
}

/// Shapes of the given sides; region of a face: 0 left of a vertical line,
/// 1 right of it, and (regions == 3) 2 in a disc. Features: 3-D, region r
/// ~ N(means[r], I) on a noisy background; 30% of initial labels wrong.
/// With `crease`, the surface folds by pi/2 (concave) along the region
/// boundaries and bends by up to 0.05 rad elsewhere, as a curved shape would.
PlantedSet plantedSet(const std::vector<int>& sides, int regions, unsigned seed, double separation,
                      bool crease = false) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform;
  Eigen::MatrixXd means(3, 3);
  means << 0, 0, 0, separation, 0, separation * 0.5, 0, separation, -separation * 0.5;
  PlantedSet set;
  for (size_t s = 0; s < sides.size(); ++s) {
    const int side = sides[s];
    set.graphs.push_back(gridDualGraph(side));
    const DualGraph& g = set.graphs.back();
    const int n = g.nodeCount();
    Eigen::VectorXi truth(n), initial(n);
    Eigen::MatrixXd f(n, 3);
    const double cut = side * (0.35 + 0.1 * s);  // the boundary moves from shape to shape
    for (int t = 0; t < n; ++t) {
      const double x = g.centroid(t, 0), y = g.centroid(t, 1);
      int r = x < cut ? 0 : 1;
      if (regions == 3 && std::hypot(x - 0.7 * side, y - 0.7 * side) < 0.2 * side) r = 2;
      truth[t] = r;
      for (int c = 0; c < 3; ++c) f(t, c) = means(r, c) + normal(rng);
      initial[t] = uniform(rng) < 0.3 ? static_cast<int>((r + 1 + rng() % (regions - 1)) % regions) : r;
    }
    if (crease)
      for (auto& e : set.graphs.back().edges) e.bend = truth[e.a] != truth[e.b] ? M_PI / 2 : 0.05 * uniform(rng);
    set.features.push_back(f);
    set.truth.push_back(truth);
    set.initial.push_back(initial);
  }
  return set;
}

double accuracy(const std::vector<Eigen::VectorXi>& labels, const std::vector<Eigen::VectorXi>& truth) {
  long agree = 0, all = 0;
  for (size_t s = 0; s < labels.size(); ++s) {
    agree += (labels[s].array() == truth[s].array()).count();
    all += labels[s].size();
  }
  return static_cast<double>(agree) / all;
}

TEST(Refine, RecoversTwoPlantedRegionsFromThirtyPercentWrongLabels) {
  const PlantedSet set = plantedSet({40, 32, 36}, 2, 1, 2.0);
  ASSERT_NEAR(accuracy(set.initial, set.truth), 0.7, 0.02);
  RefineOptions options = flatGridOptions();
  const auto scorer = [&](const std::vector<Eigen::VectorXi>& l) { return accuracy(l, set.truth); };
  const coseg::RefineResult r = coseg::refine(set.shapes(), set.initial, common(2), options, scorer);
  ASSERT_FALSE(r.iterations.empty());
  for (size_t s = 0; s < set.truth.size(); ++s) {
    const double a = static_cast<double>((r.labels[s].array() == set.truth[s].array()).count()) / set.truth[s].size();
    EXPECT_GE(a, 0.95) << "shape " << s;
  }
  EXPECT_DOUBLE_EQ(r.iterations.back().accuracy, accuracy(r.labels, set.truth));
  for (const auto& it : r.iterations) {
    EXPECT_TRUE(std::isfinite(it.energy));
    EXPECT_GE(it.changedArea, 0.0);
    EXPECT_LE(it.changedArea, 1.0);
    EXPECT_EQ(it.activeClusters, 2);
  }
  // The first iteration undoes most of the 30% noise.
  EXPECT_GT(r.iterations.front().changedArea, 0.2);
}

TEST(Refine, RecoversThreePlantedRegions) {
  const PlantedSet set = plantedSet({40, 36}, 3, 2, 2.5);
  RefineOptions options = flatGridOptions();
  const coseg::RefineResult r = coseg::refine(set.shapes(), set.initial, common(3), options);
  EXPECT_GE(accuracy(r.labels, set.truth), 0.95);
  // Without a scorer the accuracy is NaN.
  for (const auto& it : r.iterations) EXPECT_TRUE(std::isnan(it.accuracy));
}

TEST(Refine, SmoothnessHelpsBeyondTheDataTerm) {
  // Features alone (omega = 0) misclassify about Phi(-1) = 16% of faces at
  // this separation; the smoothness term must recover most of them.
  const PlantedSet set = plantedSet({40, 40}, 2, 3, 1.8);
  RefineOptions none;
  none.smoothness = 0;
  const double dataOnly = accuracy(coseg::refine(set.shapes(), set.initial, common(2, 1), none).labels, set.truth);
  RefineOptions smooth = flatGridOptions();
  const double smoothed = accuracy(coseg::refine(set.shapes(), set.initial, common(2), smooth).labels, set.truth);
  EXPECT_LT(dataOnly, 0.9);
  EXPECT_GE(smoothed, 0.95);
}

TEST(Refine, SameSeedSameLabelsAtAnyThreadCount) {
  const PlantedSet set = plantedSet({30, 34, 38, 26}, 3, 4, 2.0);
  RefineOptions options = flatGridOptions();
  options.changedAreaThreshold = 0;
  options.gmm.maxSamples = 500;  // exercise the subsample too
  coseg::RefineResult serial;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    serial = coseg::refine(set.shapes(), set.initial, common(3, 3), options);
  }
  const coseg::RefineResult parallel = coseg::refine(set.shapes(), set.initial, common(3, 3), options);
  ASSERT_EQ(serial.iterations.size(), parallel.iterations.size());
  for (size_t i = 0; i < serial.iterations.size(); ++i) {
    EXPECT_EQ(serial.iterations[i].energy, parallel.iterations[i].energy);
    EXPECT_EQ(serial.iterations[i].changedArea, parallel.iterations[i].changedArea);
  }
  for (size_t s = 0; s < serial.labels.size(); ++s) EXPECT_TRUE(serial.labels[s] == parallel.labels[s]);
}

TEST(Refine, StopsWhenLittleAreaChanges) {
  const PlantedSet set = plantedSet({30, 30}, 2, 5, 3.0);
  RefineOptions options = flatGridOptions();
  options.changedAreaThreshold = 0.01;
  options.contextWeight = 0;  // one pass: the paper's iteration and its stop
  const coseg::RefineResult r = coseg::refine(set.shapes(), set.initial, common(2, 10), options);
  ASSERT_LT(r.iterations.size(), 10u);
  EXPECT_LT(r.iterations.back().changedArea, 0.01);
  for (size_t i = 0; i + 1 < r.iterations.size(); ++i) EXPECT_GE(r.iterations[i].changedArea, 0.01);
  // 0 iterations return the initial labels untouched.
  const coseg::RefineResult none = coseg::refine(set.shapes(), set.initial, common(2, 0), options);
  EXPECT_TRUE(none.iterations.empty());
  EXPECT_TRUE(none.labels[0] == set.initial[0]);
}

TEST(Refine, EmptyClusterIsDroppedAndUnlabeledFacesGetALabel) {
  PlantedSet set = plantedSet({30, 30}, 2, 6, 3.0);
  for (int t = 0; t < 50; ++t) set.initial[0][t] = -1;  // unlabeled faces
  RefineOptions options = flatGridOptions();
  // k = 4: labels 2 and 3 have no face.
  const coseg::RefineResult r = coseg::refine(set.shapes(), set.initial, common(4), options);
  for (const auto& it : r.iterations) EXPECT_EQ(it.activeClusters, 2);
  for (const auto& l : r.labels) {
    EXPECT_GE(l.minCoeff(), 0);
    EXPECT_LE(l.maxCoeff(), 1);
  }
  EXPECT_GE(accuracy(r.labels, set.truth), 0.95);
}

/// The accuracy under the best one-to-one mapping of the labels onto the
/// truth's (every permutation of k labels; k small).
double bestPermutation(const std::vector<Eigen::VectorXi>& labels, const std::vector<Eigen::VectorXi>& truth, int k) {
  std::vector<int> map(k);
  for (int c = 0; c < k; ++c) map[c] = c;
  double best = 0;
  do {
    std::vector<Eigen::VectorXi> mapped = labels;
    for (auto& l : mapped)
      for (Eigen::Index t = 0; t < l.size(); ++t) l[t] = map[l[t]];
    best = std::max(best, accuracy(mapped, truth));
  } while (std::next_permutation(map.begin(), map.end()));
  return best;
}

// The three parts of a planted side x side grid: 0 left of x = 0.45 side,
// 1 right of it, 2 a disc of radius 0.2 side in part 1.
int plantedPart(const DualGraph& g, int t, int side) {
  const double x = g.centroid(t, 0), y = g.centroid(t, 1);
  if (std::hypot(x - 0.72 * side, y - 0.5 * side) < 0.2 * side) return 2;
  return x < 0.45 * side ? 0 : 1;
}

// Three parts on creased grids (sides 40, 36, 38): part 0 (left; its lower
// and upper halves differ a little in feature 0), part 1 (right) and part 2
// (a disc in part 1, far from it in feature 2). Start: the two halves of
// part 0 as clusters 0 and 1, parts 1 and 2 merged into cluster 2. With
// `shapeOffsets`, a feature 3 where shape s adds 6 s on parts 1 and 2.
PlantedSet mergedAndSplitSet(unsigned seed, bool shapeOffsets) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  PlantedSet set;
  int shape = 0;
  for (int side : {40, 36, 38}) {
    set.graphs.push_back(gridDualGraph(side));
    DualGraph& g = set.graphs.back();
    const int n = g.nodeCount();
    Eigen::VectorXi truth(n), initial(n);
    Eigen::MatrixXd f(n, shapeOffsets ? 4 : 3);
    for (int t = 0; t < n; ++t) {
      const bool upper = g.centroid(t, 1) >= 0.5 * side;
      const int part = plantedPart(g, t, side);
      truth[t] = part;
      initial[t] = part == 0 ? (upper ? 1 : 0) : 2;
      f(t, 0) = (part == 0 && upper ? 1.5 : 0.0) + normal(rng);
      f(t, 1) = (part == 0 ? 0.0 : 4.0) + normal(rng);
      f(t, 2) = (part == 2 ? 4.0 : 0.0) + normal(rng);
      if (shapeOffsets) f(t, 3) = (part == 0 ? 0.0 : 6.0 * shape) + normal(rng);
    }
    for (auto& e : g.edges) {
      const bool halves = truth[e.a] == 0 && truth[e.b] == 0 && initial[e.a] != initial[e.b];
      e.bend = truth[e.a] != truth[e.b] || halves ? M_PI / 2 : 0.05;
    }
    set.features.push_back(f);
    set.truth.push_back(truth);
    set.initial.push_back(initial);
    ++shape;
  }
  return set;
}

TEST(Refine, SplitAndMergeUndoesAMergedAndASplitCluster) {
  // The plain iteration keeps the start's structure (mergedAndSplitSet); one
  // split-and-merge move (merge 0 and 1, split 2) is the way out, and it
  // lowers the energy.
  const PlantedSet set = mergedAndSplitSet(4, false);
  RefineOptions plain;
  plain.splitMergeCandidates = 0;  // the paper's iteration alone
  plain.contextWeight = 0;         // no last pass, whose energies differ
  const coseg::RefineResult stuck = coseg::refine(set.shapes(), set.initial, common(3), plain);
  EXPECT_LT(bestPermutation(stuck.labels, set.truth, 3), 0.85);
  for (const auto& it : stuck.iterations) EXPECT_EQ(it.activeClusters, 3);
  RefineOptions moves = plain;
  moves.splitMergeCandidates = 3;
  const auto scorer = [&](const std::vector<Eigen::VectorXi>& l) { return bestPermutation(l, set.truth, 3); };
  const coseg::RefineResult fixed = coseg::refine(set.shapes(), set.initial, common(3), moves, scorer);
  EXPECT_GE(bestPermutation(fixed.labels, set.truth, 3), 0.95);
  ASSERT_GT(fixed.iterations.size(), stuck.iterations.size());
  EXPECT_LT(fixed.iterations.back().energy, stuck.iterations.back().energy);
  for (const auto& it : fixed.iterations) EXPECT_EQ(it.activeClusters, 3);
  // Deterministic at any thread count.
  coseg::RefineResult serial;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    serial = coseg::refine(set.shapes(), set.initial, common(3), moves, scorer);
  }
  for (size_t s = 0; s < serial.labels.size(); ++s) EXPECT_TRUE(serial.labels[s] == fixed.labels[s]);
}

/// Per cluster in [0, k), its share of the set's area.
std::vector<double> shares(const PlantedSet& set, const std::vector<Eigen::VectorXi>& labels, int k) {
  std::vector<double> out(k, 0.0);
  double total = 0;
  for (size_t s = 0; s < labels.size(); ++s)
    for (Eigen::Index t = 0; t < labels[s].size(); ++t) {
      out[labels[s][t]] += set.graphs[s].area[t];
      total += set.graphs[s].area[t];
    }
  for (double& a : out) a /= total;
  return out;
}

TEST(Refine, ALostClusterIsRefilledEvenAgainstTheEnergy) {
  // mergedAndSplitSet's parts; the start has part 0 as cluster 0, parts 1
  // and 2 merged as cluster 2, and cluster 1 left with two faces in the
  // corner of each shape: lost, though not empty.
  PlantedSet set = mergedAndSplitSet(4, false);
  for (size_t s = 0; s < set.initial.size(); ++s) {
    for (Eigen::Index t = 0; t < set.initial[s].size(); ++t) set.initial[s][t] = set.truth[s][t] == 0 ? 0 : 2;
    set.initial[s][0] = set.initial[s][1] = 1;
  }
  RefineOptions refill;
  refill.contextWeight = 0;
  refill.splitMergeMinGain = 0.9;  // no move passes the energy test
  ASSERT_GT(refill.refillShare, 0.0);
  RefineOptions without = refill;
  without.refillShare = 0;
  const coseg::RefineResult lost = coseg::refine(set.shapes(), set.initial, common(3), without);
  const std::vector<double> lostShares = shares(set, lost.labels, 3);
  EXPECT_LT(*std::min_element(lostShares.begin(), lostShares.end()), 0.002);
  // The refill splits cluster 2 into its parts, which the energy test alone
  // would not let through: every requested cluster is there.
  const coseg::RefineResult found = coseg::refine(set.shapes(), set.initial, common(3), refill);
  const std::vector<double> foundShares = shares(set, found.labels, 3);
  EXPECT_GT(*std::min_element(foundShares.begin(), foundShares.end()), 0.05);
  EXPECT_GE(bestPermutation(found.labels, set.truth, 3), 0.95);
  RefineOptions bad = refill;
  bad.refillShare = 1;
  EXPECT_THROW(coseg::refine(set.shapes(), set.initial, common(3), bad), coseg::InvalidInput);
}

// Six grids with mergedAndSplitSet's three parts. Part 0 of shapes 4 and 5
// is off the others' in feature 0, far enough that the plain iteration
// keeps the start's two clusters for it. Start: part 0 as cluster 0 in
// shapes 0-3 and as cluster 1 in shapes 4-5 (one role split into two
// groups of shapes), parts 1 and 2 merged into cluster 2.
PlantedSet roleSplitSet(unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  PlantedSet set;
  for (int shape = 0; shape < 6; ++shape) {
    const int side = 34 + 2 * shape;
    set.graphs.push_back(gridDualGraph(side));
    DualGraph& g = set.graphs.back();
    const int n = g.nodeCount();
    const bool groupB = shape >= 4;
    Eigen::VectorXi truth(n), initial(n);
    Eigen::MatrixXd f(n, 3);
    for (int t = 0; t < n; ++t) {
      const int part = plantedPart(g, t, side);
      truth[t] = part;
      initial[t] = part == 0 ? (groupB ? 1 : 0) : 2;
      f(t, 0) = (part == 0 && groupB ? 4.0 : 0.0) + normal(rng);
      f(t, 1) = (part == 0 ? 0.0 : 4.0) + normal(rng);
      f(t, 2) = (part == 2 ? 4.0 : 0.0) + normal(rng);
    }
    for (auto& e : g.edges) e.bend = truth[e.a] != truth[e.b] ? M_PI / 2 : 0.05;
    set.features.push_back(f);
    set.truth.push_back(truth);
    set.initial.push_back(initial);
  }
  return set;
}

TEST(Refine, ARoleSplitIntoGroupsOfShapesIsJoinedEvenAgainstTheEnergy) {
  // No shape holds both cluster 0 and cluster 1 (roleSplitSet): the moves
  // merge them, with the split of cluster 2 into its parts, though no move
  // passes the energy test: the presence rises (capped at 3 of 6 shapes:
  // 3 + 2 + 3 before, 3 + 3 + 3 after).
  const PlantedSet set = roleSplitSet(7);
  RefineOptions plain;
  plain.contextWeight = 0;
  plain.splitMergeCandidates = 0;
  const coseg::RefineResult stuck = coseg::refine(set.shapes(), set.initial, common(3), plain);
  EXPECT_LT(bestPermutation(stuck.labels, set.truth, 3), 0.85);
  EXPECT_EQ((stuck.labels[0].array() == 1).count(), 0) << "the plain iteration keeps the role split";
  RefineOptions moves = plain;
  moves.splitMergeCandidates = 2;
  moves.splitMergeMinGain = 0.9;  // no move passes the energy test
  const coseg::RefineResult joined = coseg::refine(set.shapes(), set.initial, common(3), moves);
  EXPECT_GE(bestPermutation(joined.labels, set.truth, 3), 0.95);
  // Every cluster is then in every shape.
  for (size_t s = 0; s < joined.labels.size(); ++s)
    for (int c = 0; c < 3; ++c) EXPECT_GT((joined.labels[s].array() == c).count(), 0) << "shape " << s << ", cluster " << c;
}

TEST(Refine, SplitsWithinShapesFollowPartsNotShapes) {
  // As above, but every shape adds its own offset (0, 6, 12) to feature 3
  // on parts 1 and 2, so that the merged cluster's faces differ from shape
  // to shape. The split is fitted with each shape's own mean of the cluster
  // removed, so it follows the disc, not the shapes.
  const PlantedSet set = mergedAndSplitSet(5, true);
  RefineOptions within;
  within.splitMergeCandidates = 3;
  const auto scorer = [&](const std::vector<Eigen::VectorXi>& l) { return bestPermutation(l, set.truth, 3); };
  const coseg::RefineResult fixed = coseg::refine(set.shapes(), set.initial, common(3), within, scorer);
  EXPECT_GE(bestPermutation(fixed.labels, set.truth, 3), 0.95);
  for (const auto& it : fixed.iterations) EXPECT_EQ(it.activeClusters, 3);
}

/// Four bands across x: A [0, 0.25), B [0.25, 0.45), C [0.45, 0.65), D
/// [0.65, 1] of the side; B and D have the same features, so only their
/// neighbours tell them apart (B borders A, D does not). Initial labels: the
/// truth with 30% of the faces wrong.
PlantedSet bandSet(unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform;
  const Eigen::Matrix3d means = (Eigen::Matrix3d() << 0, 0, 0, 3, 3, 0, 0, 3, 3).finished();
  const int featureRow[4] = {0, 1, 2, 1};
  PlantedSet set;
  for (int side : {30, 34, 38}) {
    set.graphs.push_back(gridDualGraph(side));
    const DualGraph& g = set.graphs.back();
    const int n = g.nodeCount();
    Eigen::VectorXi truth(n), initial(n);
    Eigen::MatrixXd f(n, 3);
    for (int t = 0; t < n; ++t) {
      const double u = g.centroid(t, 0) / side;
      const int r = u < 0.25 ? 0 : u < 0.45 ? 1 : u < 0.65 ? 2 : 3;
      truth[t] = r;
      for (int c = 0; c < 3; ++c) f(t, c) = means(featureRow[r], c) + normal(rng);
      initial[t] = uniform(rng) < 0.3 ? static_cast<int>((r + 1 + rng() % 3) % 4) : r;
    }
    set.features.push_back(f);
    set.truth.push_back(truth);
    set.initial.push_back(initial);
  }
  return set;
}

TEST(Refine, LabelContextIsALastRecordedPass) {
  const PlantedSet set = bandSet(12);
  RefineOptions plain = flatGridOptions();
  plain.splitMergeCandidates = 0;
  plain.contextWeight = 0;
  // Without context, D's larger area wins B's faces (same features).
  const coseg::RefineResult without = coseg::refine(set.shapes(), set.initial, common(4), plain);
  EXPECT_LT(accuracy(without.labels, set.truth), 0.9);
  // The label context comes in a last pass, after the others, and is
  // recorded. (Here it cannot bring B back: the first pass has dropped it.)
  RefineOptions context = plain;
  context.contextWeight = 0.5;
  const coseg::RefineResult with = coseg::refine(set.shapes(), set.initial, common(4), context);
  EXPECT_GT(with.iterations.size(), without.iterations.size());
  // Deterministic at any thread count.
  coseg::RefineResult serial;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    serial = coseg::refine(set.shapes(), set.initial, common(4), context);
  }
  for (size_t s = 0; s < serial.labels.size(); ++s) EXPECT_TRUE(serial.labels[s] == with.labels[s]);
  // Bad context options are refused.
  for (auto edit : std::vector<std::function<void(RefineOptions&)>>{[](RefineOptions& o) { o.contextWeight = -1; },
                                                                     [](RefineOptions& o) { o.contextScale = 0; },
                                                                     [](RefineOptions& o) { o.contextFloor = -0.1; }}) {
    RefineOptions bad = context;
    edit(bad);
    EXPECT_THROW(coseg::refine(set.shapes(), set.initial, common(4), bad), coseg::InvalidInput);
  }
}

TEST(Refine, PartsThatDifferOnlyByWhatTheyBorderComeApart) {
  // B and D have the same features; only their neighbours tell them apart.
  // The paper's iteration (presets.cpp: no moves, no refills, no context, no
  // tightness prior, K = 3) gives B's faces to D, whose area is larger.
  // coseg's defaults lose B the same way in the plain passes, keep it lost
  // in the label-context pass (it has no faces left to model), and then
  // refill it by a split fitted on the label context: D's faces that
  // border A.
  RefineOptions paper = flatGridOptions();
  paper.splitMergeCandidates = 0;
  paper.refillShare = 0;
  paper.contextWeight = 0;
  paper.tightnessPrior = 0;
  paper.gmm.components = 3;
  for (unsigned seed : {12u, 13u, 14u}) {
    const PlantedSet set = bandSet(seed);
    const coseg::RefineResult ours = coseg::refine(set.shapes(), set.initial, common(4), flatGridOptions());
    EXPECT_GE(bestPermutation(ours.labels, set.truth, 4), 0.95) << "seed " << seed;
    const coseg::RefineResult theirs = coseg::refine(set.shapes(), set.initial, common(4), paper);
    EXPECT_LT(bestPermutation(theirs.labels, set.truth, 4), 0.9) << "seed " << seed;
    if (seed == 12) {  // the same labels at one thread
      tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
      const coseg::RefineResult serial = coseg::refine(set.shapes(), set.initial, common(4), flatGridOptions());
      for (size_t s = 0; s < serial.labels.size(); ++s) EXPECT_TRUE(serial.labels[s] == ours.labels[s]);
    }
  }
}

TEST(Refine, DefaultOptionsRecoverRegionsThatMeetAtCreases) {
  const PlantedSet set = plantedSet({40, 32, 36}, 3, 8, 2.0, true);
  const coseg::RefineResult r = coseg::refine(set.shapes(), set.initial, common(3));
  for (size_t s = 0; s < set.truth.size(); ++s) {
    const double a = static_cast<double>((r.labels[s].array() == set.truth[s].array()).count()) / set.truth[s].size();
    EXPECT_GE(a, 0.95) << "shape " << s;
  }
}

TEST(Refine, SmoothnessWeightsFollowEquationSeven) {
  DualGraph g;
  g.area = Eigen::VectorXd::Ones(4);
  auto edge = [](int a, int b, double length, double bend, bool convex) {
    coseg::DualEdge e;
    e.a = a, e.b = b, e.length = length, e.bend = bend, e.convex = convex;
    return e;
  };
  // Mean length 2 (the zero-length edge is ignored).
  g.edges = {edge(0, 1, 2.0, M_PI / 2, false), edge(0, 2, 1.0, 0.0, false), edge(1, 3, 3.0, M_PI / 4, true),
             edge(2, 3, 0.0, 1.0, false)};
  RefineOptions o;
  o.smoothness = 1.5;
  o.minBend = 1e-3;
  o.referenceFaces = 0;  // no resolution scaling: the plain Eq. 7
  const auto w = coseg::smoothnessEdges(g, o);
  ASSERT_EQ(w.size(), 3u);
  EXPECT_NEAR(w[0].weight, 1.5 * std::log(2.0) * 1.0, 1e-12);                // -ln(1/2)
  EXPECT_NEAR(w[1].weight, 1.5 * -std::log(1e-3 / M_PI) * 0.5, 1e-12);       // flat: floored
  EXPECT_NEAR(w[2].weight, 1.5 * -std::log(0.25) * 1.5, 1e-12);              // convex: the same Eq. 7
  EXPECT_EQ(w[2].a, 1);
  EXPECT_EQ(w[2].b, 3);
  // With the resolution scaling, every weight is multiplied by sqrt(4 / 16).
  o.referenceFaces = 16;
  const auto scaled = coseg::smoothnessEdges(g, o);
  for (size_t i = 0; i < w.size(); ++i) EXPECT_NEAR(scaled[i].weight, 0.5 * w[i].weight, 1e-12);
}

TEST(Refine, FeaturesAreStandardizedAndWeightedByKind) {
  // Two shapes, 3 columns: AGD, and two shape-context columns.
  std::vector<DualGraph> graphs(2);
  std::vector<Eigen::MatrixXd> features(2);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(5.0, 3.0);
  for (int s = 0; s < 2; ++s) {
    const int n = 100 + 50 * s;
    graphs[s].area = Eigen::VectorXd::LinSpaced(n, 0.1, 2.0);
    features[s].resize(n, 3);
    for (int t = 0; t < n; ++t) features[s].row(t) << normal(rng), 10 * normal(rng), -normal(rng);
  }
  std::vector<RefineShape> shapes = {{&graphs[0], &features[0]}, {&graphs[1], &features[1]}};
  RefineOptions o;
  o.columnKinds = {coseg::DescriptorKind::Agd, coseg::DescriptorKind::ShapeContext,
                   coseg::DescriptorKind::ShapeContext};
  o.weights = {0.3, 0.3, 0.7, 0.7, 0.7};  // the paper's weights for this stage
  const auto out = coseg::refineFeatures(shapes, o);
  // On each shape: mean 0, deviation the kind's weight / sqrt(its columns).
  const double expectedSd[3] = {0.3, 0.7 / std::sqrt(2.0), 0.7 / std::sqrt(2.0)};
  for (int s = 0; s < 2; ++s)
    for (int c = 0; c < 3; ++c) {
      const Eigen::VectorXd& a = graphs[s].area;
      const double m = a.dot(out[s].col(c)) / a.sum();
      const double sd = std::sqrt(a.dot((out[s].col(c).array() - m).square().matrix()) / a.sum());
      EXPECT_NEAR(m, 0.0, 1e-12);
      EXPECT_NEAR(sd, expectedSd[c], 1e-12);
    }
}

TEST(Refine, PerShapeStandardizationRemovesEachShapesOffsetAndScale) {
  // Shape 1 is shape 0 with its features shifted and stretched: standardized
  // per shape, the two give the same features, each column with mean 0 and
  // standard deviation equal to its kind's weight on each shape.
  std::vector<DualGraph> graphs(2);
  std::vector<Eigen::MatrixXd> features(2);
  std::mt19937_64 rng(9);
  std::normal_distribution<double> normal;
  const int n = 120;
  for (int s = 0; s < 2; ++s) graphs[s].area = Eigen::VectorXd::LinSpaced(n, 0.2, 1.5);
  features[0].resize(n, 2);
  for (int t = 0; t < n; ++t) features[0].row(t) << normal(rng), 2 + normal(rng);
  features[1] = features[0];
  features[1].col(0) = 3 * features[1].col(0).array() + 10;
  features[1].col(1) = 0.5 * features[1].col(1).array() - 4;
  std::vector<RefineShape> shapes = {{&graphs[0], &features[0]}, {&graphs[1], &features[1]}};
  RefineOptions o;
  o.columnKinds = {coseg::DescriptorKind::Agd, coseg::DescriptorKind::Sdf};
  o.weights = {0.3, 0.0, 0.7, 0.0, 0.0, 0.0};
  const auto out = coseg::refineFeatures(shapes, o);
  EXPECT_LT((out[0] - out[1]).cwiseAbs().maxCoeff(), 1e-9);
  const double weight[2] = {0.3, 0.7};
  for (int s = 0; s < 2; ++s)
    for (int c = 0; c < 2; ++c) {
      const Eigen::VectorXd& a = graphs[s].area;
      const double m = a.dot(out[s].col(c)) / a.sum();
      const double sd = std::sqrt(a.dot((out[s].col(c).array() - m).square().matrix()) / a.sum());
      EXPECT_NEAR(m, 0.0, 1e-12);
      EXPECT_NEAR(sd, weight[c], 1e-12);
    }
}

TEST(Refine, BadInputIsRejected) {
  const PlantedSet set = plantedSet({10, 10}, 2, 7, 3.0);
  RefineOptions options = flatGridOptions();
  auto shapes = set.shapes();
  EXPECT_THROW(coseg::refine(shapes, {set.initial[0]}, common(2), options), coseg::InvalidInput);
  auto wrongSize = set.initial;
  wrongSize[1] = Eigen::VectorXi::Zero(3);
  EXPECT_THROW(coseg::refine(shapes, wrongSize, common(2), options), coseg::InvalidInput);
  EXPECT_THROW(coseg::refine(shapes, set.initial, common(1), options), coseg::InvalidInput);  // label 1 is not below 1
  EXPECT_THROW(coseg::refine(shapes, set.initial, common(0), options), coseg::InvalidInput);  // k >= 1
  EXPECT_THROW(coseg::refine(shapes, set.initial, common(2, -1), options), coseg::InvalidInput);
  Eigen::MatrixXd narrow = set.features[1].leftCols(2);
  shapes[1].features = &narrow;
  EXPECT_THROW(coseg::refine(shapes, set.initial, common(2), options), coseg::InvalidInput);
  Eigen::MatrixXd nan = set.features[1];
  nan(5, 1) = std::nan("");
  shapes[1].features = &nan;
  EXPECT_THROW(coseg::refine(shapes, set.initial, common(2), options), coseg::InvalidInput);
  shapes[1].features = nullptr;
  EXPECT_THROW(coseg::refine(shapes, set.initial, common(2), options), coseg::InvalidInput);
  shapes = set.shapes();
  for (auto edit : std::vector<std::function<void(RefineOptions&)>>{
           [](RefineOptions& o) { o.splitMergeCandidates = -1; },
           [](RefineOptions& o) { o.splitMergeRounds = -1; }, [](RefineOptions& o) { o.splitMergeIterations = 0; },
           [](RefineOptions& o) { o.splitMergeMinShare = 1.5; }, [](RefineOptions& o) { o.splitMergeMinShare = -0.1; },
           [](RefineOptions& o) { o.splitMergeMinGain = 1; }, [](RefineOptions& o) { o.splitMergeMinGain = std::nan(""); }}) {
    RefineOptions bad = flatGridOptions();
    edit(bad);
    EXPECT_THROW(coseg::refine(shapes, set.initial, common(2), bad), coseg::InvalidInput);
  }
}

TEST(Refine, CreaseScoreIsTheMeanConcaveBendAlongTheBoundaries) {
  PlantedSet set = plantedSet({20, 24}, 2, 5, 2.0, true);
  std::vector<const DualGraph*> graphs;
  for (const auto& g : set.graphs) graphs.push_back(&g);
  // The truth's boundaries lie on the pi/2 folds.
  EXPECT_NEAR(coseg::creaseScore(graphs, set.truth), M_PI / 2, 1e-12);
  // A cut across the (almost) flat surface instead: bends of at most 0.05.
  std::vector<Eigen::VectorXi> across = set.truth;
  for (size_t s = 0; s < across.size(); ++s)
    for (int t = 0; t < set.graphs[s].nodeCount(); ++t) across[s][t] = set.graphs[s].centroid(t, 1) < 5 ? 1 : 0;
  const double flat = coseg::creaseScore(graphs, across);
  EXPECT_GT(flat, 0.0);
  EXPECT_LE(flat, 0.05);
  // No boundary at all: 0.
  std::vector<Eigen::VectorXi> one = set.truth;
  for (auto& l : one) l.setZero();
  EXPECT_EQ(coseg::creaseScore(graphs, one), 0.0);
  // The same folds made convex count nothing.
  for (auto& g : set.graphs)
    for (auto& e : g.edges) e.convex = e.bend > 1;
  EXPECT_NEAR(coseg::creaseScore(graphs, set.truth), 0.0, 1e-12);
  // Sizes must match.
  EXPECT_THROW(coseg::creaseScore(graphs, {set.truth[0]}), coseg::InvalidInput);
  std::vector<Eigen::VectorXi> shortLabels = set.truth;
  shortLabels[1].conservativeResize(3);
  EXPECT_THROW(coseg::creaseScore(graphs, shortLabels), coseg::InvalidInput);
}

// The planted set's three feature columns (kind Extra) plus `extra` columns
// of the conformal factor's kind, which the refinement weights 0 by default.
std::vector<Eigen::MatrixXd> withUnusedColumns(const PlantedSet& set, int extra, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  std::vector<Eigen::MatrixXd> out;
  for (const Eigen::MatrixXd& f : set.features) {
    Eigen::MatrixXd g(f.rows(), f.cols() + extra);
    g.leftCols(f.cols()) = f;
    for (Eigen::Index t = 0; t < f.rows(); ++t)
      for (int c = 0; c < extra; ++c) g(t, f.cols() + c) = 100 * normal(rng);
    out.push_back(std::move(g));
  }
  return out;
}

std::vector<coseg::DescriptorKind> extraThenCf(int extra) {
  std::vector<coseg::DescriptorKind> kinds(3, coseg::DescriptorKind::Extra);
  kinds.insert(kinds.end(), extra, coseg::DescriptorKind::ConformalFactor);
  return kinds;
}

TEST(Refine, UnusedColumnsAreLeftOutOfTheModels) {
  // Columns of weight 0 do not reach the models; the others are as without them.
  const PlantedSet set = plantedSet({12, 14}, 2, 21, 2.0);
  const std::vector<Eigen::MatrixXd> features = withUnusedColumns(set, 4, 22);
  std::vector<RefineShape> shapes = {{&set.graphs[0], &features[0]}, {&set.graphs[1], &features[1]}};
  RefineOptions o;
  o.columnKinds = extraThenCf(4);
  const auto dropped = coseg::refineFeatures(shapes, o);
  const auto plain = coseg::refineFeatures(set.shapes(), RefineOptions{});
  for (int s = 0; s < 2; ++s) {
    ASSERT_EQ(dropped[s].cols(), 3);
    EXPECT_TRUE(dropped[s] == plain[s]);
  }
}

TEST(Refine, LabelsDoNotDependOnUnusedColumns) {
  // However many columns of weight 0 come with the features, the models see
  // the same data and give the same labels.
  const PlantedSet set = plantedSet({30, 34}, 3, 23, 2.0);
  RefineOptions options = flatGridOptions();
  const coseg::RefineResult plain = coseg::refine(set.shapes(), set.initial, common(3, 3), options);
  for (int extra : {1, 7}) {
    const std::vector<Eigen::MatrixXd> features = withUnusedColumns(set, extra, 24);
    std::vector<RefineShape> shapes = {{&set.graphs[0], &features[0]}, {&set.graphs[1], &features[1]}};
    RefineOptions o = options;
    o.columnKinds = extraThenCf(extra);
    const coseg::RefineResult r = coseg::refine(shapes, set.initial, common(3, 3), o);
    ASSERT_EQ(r.iterations.size(), plain.iterations.size()) << extra << " unused columns";
    for (size_t i = 0; i < r.iterations.size(); ++i)
      EXPECT_DOUBLE_EQ(r.iterations[i].energy, plain.iterations[i].energy) << extra << " unused columns";
    for (int s = 0; s < 2; ++s) EXPECT_TRUE(r.labels[s] == plain.labels[s]) << extra << " unused columns";
  }
}

}  // namespace

namespace {

/// A SetModel of Gaussian clusters at `centres` (one row each), of unit
/// covariance and equal area.
coseg::SetModel plantedModel(const Eigen::MatrixXd& centres, const std::vector<int>& labels, int k) {
  coseg::SetModel m;
  m.clusters = k;
  for (Eigen::Index i = 0; i < centres.rows(); ++i) {
    coseg::ClusterModel c;
    c.label = labels[static_cast<size_t>(i)];
    c.logPrior = std::log(1.0 / static_cast<double>(centres.rows()));
    c.features = coseg::GaussianMixture(Eigen::VectorXd::Ones(1), centres.row(i),
                                        {Eigen::MatrixXd::Identity(centres.cols(), centres.cols())});
    m.models.push_back(c);
  }
  return m;
}

}  // namespace

TEST(ClusterHierarchy, PartsOfOneKindMergeFirstAndLevelsNest) {
  // Two pairs of alike clusters (0 with 2, 1 with 3), and a fifth nearer to the first pair.
  Eigen::MatrixXd centres(5, 2);
  centres << 0, 0, 10, 0, 0.5, 0, 10.5, 0.5, 0, 4;
  const coseg::ClusterHierarchy h = coseg::clusterHierarchy(plantedModel(centres, {0, 1, 2, 3, 4}, 5), {3, 2});
  ASSERT_EQ(h.levels, (std::vector<int>{2, 3, 5}));
  ASSERT_EQ(h.parent.size(), 3u);
  EXPECT_EQ(h.parent[1], (std::vector<int>{0, 1, 0, 1, 2}));  // k = 3: the pairs, and the fifth
  // k = 2: the fifth joins the pair nearer to it; each k = 3 part lies in one k = 2 part.
  for (int c = 0; c < 5; ++c)
    for (int c2 = 0; c2 < 5; ++c2)
      if (h.parent[1][c] == h.parent[1][c2]) {
        EXPECT_EQ(h.parent[0][c], h.parent[0][c2]);
      }
  EXPECT_EQ(h.parent[0][0], h.parent[0][2]);
  EXPECT_NE(h.parent[0][0], h.parent[0][1]);
  EXPECT_EQ(h.parent[2], (std::vector<int>{0, 1, 2, 3, 4}));
  ASSERT_EQ(h.merges.size(), 3u);
  EXPECT_LE(h.merges[0].distance, h.merges[1].distance);
  EXPECT_LE(h.merges[1].distance, h.merges[2].distance);
  EXPECT_THROW(coseg::clusterHierarchy(plantedModel(centres, {0, 1, 2, 3, 4}, 5), {5}), coseg::InvalidInput);
}

TEST(ClusterHierarchy, AClusterThatEndedEmptyGoesWithItsNeighbour) {
  // Clusters 0, 2, 3 have models; 1 ended empty.
  Eigen::MatrixXd centres(3, 1);
  centres << 0, 0.2, 9;
  const coseg::ClusterHierarchy h = coseg::clusterHierarchy(plantedModel(centres, {0, 2, 3}, 4), {2});
  EXPECT_EQ(h.levels.front(), 2);
  EXPECT_EQ(h.parent.front(), (std::vector<int>{0, 0, 0, 1}));
}


namespace {

// refineObjective: the objective the refinement lowers, of given labels.
TEST(RefineObjective, TheTruthScoresBelowNoisyLabelsAndTheFirstCutLowersIt) {
  const PlantedSet set = plantedSet({40, 32, 36}, 2, 3, 2.0);
  RefineOptions options = flatGridOptions();
  options.contextWeight = 0;
  const double truth = coseg::refineObjective(set.shapes(), set.truth, common(2), options);
  const double noisy = coseg::refineObjective(set.shapes(), set.initial, common(2), options);
  EXPECT_LT(truth, noisy);
  // One iteration fits the same models to the noisy labels (same seeds) and
  // cuts from them: its energy is at most the noisy labels' objective.
  const coseg::RefineResult one = coseg::refine(set.shapes(), set.initial, common(2, 1), options);
  ASSERT_EQ(one.iterations.size(), 1u);
  EXPECT_LE(one.iterations[0].energy, noisy * (1 + 1e-12));
  EXPECT_LT(one.iterations[0].energy, 0.9 * noisy);
  // With the label context on, the truth still scores below the noise, and
  // the refinement's result below where it started.
  options.contextWeight = 0.5;
  const coseg::RefineResult all = coseg::refine(set.shapes(), set.initial, common(2), options);
  const double end = coseg::refineObjective(set.shapes(), all.labels, common(2), options);
  EXPECT_LT(end, coseg::refineObjective(set.shapes(), set.initial, common(2), options));
  EXPECT_LT(coseg::refineObjective(set.shapes(), set.truth, common(2), options),
            coseg::refineObjective(set.shapes(), set.initial, common(2), options));
}

TEST(RefineObjective, RefusesUnlabeledFaces) {
  const PlantedSet set = plantedSet({20, 20}, 2, 1, 2.0);
  std::vector<Eigen::VectorXi> labels = set.truth;
  labels[1][5] = -1;
  EXPECT_THROW(coseg::refineObjective(set.shapes(), labels, common(2), flatGridOptions()), coseg::InvalidInput);
}

}  // namespace

namespace {

// partLevelObjective: parts at one place in every shape score lower than
// the same parts with their labels swapped on half the shapes.
TEST(PartLevelObjective, PartsAtOnePlaceAcrossTheSetScoreBelowSwappedLabels) {
  // Grids of varied sides; part 0 left of x = 0.3 side, part 1 right of it.
  std::vector<DualGraph> graphs;
  std::vector<Eigen::VectorXi> truth, swapped;
  for (int s = 0; s < 8; ++s) {
    const int side = 20 + 2 * s;
    graphs.push_back(gridDualGraph(side));
    Eigen::VectorXi l(graphs.back().nodeCount());
    for (int t = 0; t < l.size(); ++t) l[t] = graphs.back().centroid(t, 0) < 0.3 * side ? 0 : 1;
    truth.push_back(l);
    swapped.push_back(s % 4 < 2 ? l : (1 - l.array()).matrix());
  }
  std::vector<const DualGraph*> g;
  for (const DualGraph& d : graphs) g.push_back(&d);
  const double t = coseg::partLevelObjective(g, truth, 2);
  const double w = coseg::partLevelObjective(g, swapped, 2);
  EXPECT_TRUE(std::isfinite(t));
  EXPECT_LT(t, w - 1.0);
  // A cluster absent from every shape is not scored: k = 3 changes nothing.
  EXPECT_DOUBLE_EQ(coseg::partLevelObjective(g, truth, 3), t);
  EXPECT_THROW(coseg::partLevelObjective({g[0]}, {truth[0]}, 2), coseg::InvalidInput);
  std::vector<Eigen::VectorXi> shortLabels = truth;
  shortLabels[2].conservativeResize(10);
  EXPECT_THROW(coseg::partLevelObjective(g, shortLabels, 2), coseg::InvalidInput);
}

}  // namespace
