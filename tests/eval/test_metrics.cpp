// SPDX-License-Identifier: GPL-3.0-or-later
// The metrics of one shape against hand computations on tiny labelings, the
// assignment against brute force, and the set mapping on planted cases.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <random>

#include "common/test_data.hpp"
#include "coseg/errors.hpp"
#include "coseg/eval.hpp"

namespace coseg {
namespace {

Eigen::VectorXd vecd(std::initializer_list<double> v) {
  Eigen::VectorXd x(static_cast<Eigen::Index>(v.size()));
  std::copy(v.begin(), v.end(), x.data());
  return x;
}
Eigen::VectorXi veci(std::initializer_list<int> v) {
  Eigen::VectorXi x(static_cast<Eigen::Index>(v.size()));
  std::copy(v.begin(), v.end(), x.data());
  return x;
}

// --- Hungarian -------------------------------------------------------------

double assignmentValue(const Eigen::MatrixXd& w, const std::vector<int>& columnOfRow) {
  double sum = 0;
  for (std::size_t r = 0; r < columnOfRow.size(); ++r)
    if (columnOfRow[r] >= 0) sum += w(static_cast<Eigen::Index>(r), columnOfRow[r]);
  return sum;
}

// The best value over every injective matching of min(#rows, #cols) pairs.
double bruteForceBest(const Eigen::MatrixXd& w) {
  const int rows = static_cast<int>(w.rows()), cols = static_cast<int>(w.cols());
  const bool byRows = rows <= cols;
  std::vector<int> perm(byRows ? cols : rows);
  std::iota(perm.begin(), perm.end(), 0);
  double best = -std::numeric_limits<double>::infinity();
  do {
    double sum = 0;
    for (int k = 0; k < std::min(rows, cols); ++k) sum += byRows ? w(k, perm[k]) : w(perm[k], k);
    best = std::max(best, sum);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

TEST(Hungarian, MatchesBruteForceOnRandomRectangularMatrices) {
  std::mt19937 rng(12345);
  for (int trial = 0; trial < 400; ++trial) {
    const int rows = 1 + static_cast<int>(rng() % 6), cols = 1 + static_cast<int>(rng() % 6);
    Eigen::MatrixXd w(rows, cols);
    // Half the trials with small integers (many ties), half continuous,
    // some with negative weights.
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c)
        w(r, c) = trial % 2 ? static_cast<double>(rng() % 4)
                            : std::uniform_real_distribution<double>(trial % 3 ? 0.0 : -1.0, 1.0)(rng);
    const std::vector<int> columnOfRow = maximumWeightAssignment(w);
    ASSERT_EQ(static_cast<int>(columnOfRow.size()), rows);
    // A matching: min(rows, cols) rows matched, to distinct columns.
    std::vector<int> used;
    for (int c : columnOfRow)
      if (c >= 0) {
        ASSERT_LT(c, cols);
        used.push_back(c);
      }
    ASSERT_EQ(static_cast<int>(used.size()), std::min(rows, cols));
    std::sort(used.begin(), used.end());
    ASSERT_EQ(std::unique(used.begin(), used.end()), used.end());
    EXPECT_NEAR(assignmentValue(w, columnOfRow), bruteForceBest(w), 1e-12) << "trial " << trial << "\n" << w;
  }
}

TEST(Hungarian, HandExampleAndEdgeCases) {
  // Greedy takes the 9 (row 0 -> col 0) and is left with the 1: 10. The
  // optimum crosses over: 8 + 8 = 16.
  Eigen::MatrixXd w(2, 2);
  w << 9, 8,  //
      8, 1;
  EXPECT_EQ(maximumWeightAssignment(w), (std::vector<int>{1, 0}));
  // 3 x 3: row0->col1 (9), row1->col0 (8), row2->col2 (8) = 25 is the only optimum.
  Eigen::MatrixXd w3(3, 3);
  w3 << 8, 9, 1,  //
      8, 1, 1,    //
      1, 1, 8;
  EXPECT_EQ(maximumWeightAssignment(w3), (std::vector<int>{1, 0, 2}));
  // More rows than columns: the two rows with the largest weights are matched.
  Eigen::MatrixXd tall(3, 1);
  tall << 1, 5, 2;
  EXPECT_EQ(maximumWeightAssignment(tall), (std::vector<int>{-1, 0, -1}));
  EXPECT_TRUE(maximumWeightAssignment(Eigen::MatrixXd(0, 3)).empty());
  EXPECT_EQ(maximumWeightAssignment(Eigen::MatrixXd(2, 0)), (std::vector<int>{-1, -1}));
  Eigen::MatrixXd bad = Eigen::MatrixXd::Zero(2, 2);
  bad(1, 0) = std::nan("");
  EXPECT_THROW(maximumWeightAssignment(bad), InvalidInput);
}

// --- Hand-computed metrics ---------------------------------------------------
//
// Example 1: areas a = (1, 2, 3, 4), truth t = (0, 0, 1, 1), prediction
// p = (5, 5, 5, 7). Overlap O (rows p = 5, 7; cols t = 0, 1):
//   O = [3 3; 0 4], row sums P = (6, 4), column sums T = (3, 7), A = 10,
//   sum a^2 = 1 + 4 + 9 + 16 = 30.
// - accuracy per shape: best matching 5->0, 7->1 covers 3 + 4 = 7 -> 0.7.
// - Rand index error: pairs i<j with weight a_i a_j:
//   (1,2) w2 agree, (1,3) w3 P-same T-diff, (1,4) w4 agree, (2,3) w6 disagree,
//   (2,4) w8 agree, (3,4) w12 P-diff T-same -> 21 / 35 = 0.6.
//   (Closed form: (52 + 58 - 2*34) / (100 - 30) = 42 / 70.)
// - Hamming: truth {1,2} is inside p=5 (missing 0); truth {3,4} best p=7
//   misses face 3 (3) -> Rm = 0.3. p=5 {1,2,3}: best truth covers 3, outside
//   3; p=7 {4} inside truth 1 -> Rf = 0.3. HD = 0.3.
// - Consistency: cells (p,t): (5,0) O=3: E(P,T) = 3/6, E(T,P) = 0/3;
//   (5,1) O=3: E(P,T) = 3/6, E(T,P) = 4/7; (7,1) O=4: E(P,T) = 0, E(T,P) = 3/7.
//   sum a E(P,T) = 1.5 + 1.5 = 3; sum a E(T,P) = 12/7 + 12/7 = 24/7.
//   GCE = min(3, 24/7) / 10 = 0.3; LCE = (3*0 + 3*0.5 + 4*0) / 10 = 0.15.
struct Example1 {
  Eigen::VectorXd a = vecd({1, 2, 3, 4});
  Eigen::VectorXi t = veci({0, 0, 1, 1});
  Eigen::VectorXi p = veci({5, 5, 5, 7});
};

TEST(Metrics, Example1ByHand) {
  const Example1 e;
  EXPECT_NEAR(accuracyPerShape(e.a, e.t, e.p), 0.7, 1e-15);
  EXPECT_NEAR(randIndexError(e.a, e.t, e.p), 0.6, 1e-15);
  const HammingDistance h = hammingDistance(e.a, e.t, e.p);
  EXPECT_NEAR(h.missingRate, 0.3, 1e-15);
  EXPECT_NEAR(h.falseAlarmRate, 0.3, 1e-15);
  EXPECT_NEAR(h.distance, 0.3, 1e-15);
  const ConsistencyError c = consistencyError(e.a, e.t, e.p);
  EXPECT_NEAR(c.global, 0.3, 1e-15);
  EXPECT_NEAR(c.local, 0.15, 1e-15);
  // A given mapping 5->1, 7->0: only face 3 (p=5, t=1) is right: 3/10.
  std::vector<int> mapping(8, -1);
  mapping[5] = 1;
  mapping[7] = 0;
  EXPECT_NEAR(accuracy(e.a, e.t, e.p, mapping), 0.3, 1e-15);
  // The overlap matrix itself.
  const LabelOverlap o = labelOverlap(e.a, e.t, e.p);
  EXPECT_EQ(o.predictedLabels, (std::vector<int>{5, 7}));
  EXPECT_EQ(o.truthLabels, (std::vector<int>{0, 1}));
  EXPECT_DOUBLE_EQ(o.area(0, 0), 3);
  EXPECT_DOUBLE_EQ(o.area(0, 1), 3);
  EXPECT_DOUBLE_EQ(o.area(1, 0), 0);
  EXPECT_DOUBLE_EQ(o.area(1, 1), 4);
  EXPECT_DOUBLE_EQ(o.totalArea, 10);
  EXPECT_DOUBLE_EQ(o.sumSquaredFaceArea, 30);
}

// Example 2: a = (1, 1, 2, 2, 4), t = (0, 0, 0, 1, 1), p = (3, 3, 3, 3, 3):
// one predicted segment. O = [4 6], A = 10, sum a^2 = 26.
// - Rm: both truth segments lie inside the prediction -> 0.
//   Rf: the prediction's best truth segment covers 6 -> (10 - 6)/10 = 0.4.
// - RI error: only the cross pairs (truth differs, prediction same) disagree:
//   4 * 6 = 24, over all pairs (100 - 26)/2 = 37 -> 24/37.
// - The truth refines the prediction, so GCE = LCE = 0 (E(T,P,f) = 0 for all f).
// - accuracy per shape: the one label matches truth 1 (area 6) -> 0.6.
TEST(Metrics, Example2ByHand) {
  const Eigen::VectorXd a = vecd({1, 1, 2, 2, 4});
  const Eigen::VectorXi t = veci({0, 0, 0, 1, 1});
  const Eigen::VectorXi p = veci({3, 3, 3, 3, 3});
  const HammingDistance h = hammingDistance(a, t, p);
  EXPECT_NEAR(h.missingRate, 0.0, 1e-15);
  EXPECT_NEAR(h.falseAlarmRate, 0.4, 1e-15);
  EXPECT_NEAR(h.distance, 0.2, 1e-15);
  EXPECT_NEAR(randIndexError(a, t, p), 24.0 / 37.0, 1e-15);
  const ConsistencyError c = consistencyError(a, t, p);
  EXPECT_NEAR(c.global, 0.0, 1e-15);
  EXPECT_NEAR(c.local, 0.0, 1e-15);
  EXPECT_NEAR(accuracyPerShape(a, t, p), 0.6, 1e-15);
}

// Example 3 (more predicted labels than truth labels): a = (1, 2, 3),
// t = (0, 0, 1), p = (0, 1, 2). The best matching is 1->0 (2) and 2->1 (3);
// predicted label 0 is left unmatched and counts as wrong: 5/6.
TEST(Metrics, UnmatchedPredictedLabelsCountAsWrong) {
  EXPECT_NEAR(accuracyPerShape(vecd({1, 2, 3}), veci({0, 0, 1}), veci({0, 1, 2})), 5.0 / 6.0, 1e-15);
  // A negative prediction ("no label") is never right: a = (1, 1), t = (0, 1),
  // p = (0, -1) -> 1/2.
  EXPECT_NEAR(accuracyPerShape(vecd({1, 1}), veci({0, 1}), veci({0, -1})), 0.5, 1e-15);
  std::vector<int> identity{0, 1};
  EXPECT_NEAR(accuracy(vecd({1, 1}), veci({0, 1}), veci({0, -1}), identity), 0.5, 1e-15);
}

TEST(Metrics, PermutedNonContiguousLabelsArePerfect) {
  std::mt19937 rng(7);
  const int n = 200;
  Eigen::VectorXd a(n);
  Eigen::VectorXi t(n), p(n);
  const int code[] = {41, 3, 17, 8, 100};  // truth 0..4 -> arbitrary distinct values
  for (int f = 0; f < n; ++f) {
    a[f] = std::uniform_real_distribution<double>(0.01, 2.0)(rng);
    t[f] = static_cast<int>(rng() % 5);
    p[f] = code[t[f]];
  }
  EXPECT_NEAR(accuracyPerShape(a, t, p), 1.0, 1e-12);
  EXPECT_NEAR(randIndexError(a, t, p), 0.0, 1e-12);
  EXPECT_NEAR(hammingDistance(a, t, p).distance, 0.0, 1e-12);
  EXPECT_NEAR(consistencyError(a, t, p).global, 0.0, 1e-12);
  EXPECT_NEAR(consistencyError(a, t, p).local, 0.0, 1e-12);
  // Swapping the roles of truth and prediction leaves RI, GCE and LCE alone.
  EXPECT_NEAR(randIndexError(a, p, t), 0.0, 1e-12);
}

TEST(Metrics, RandIndexClosedFormMatchesPairLoop) {
  std::mt19937 rng(99);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 30;
    Eigen::VectorXd a(n);
    Eigen::VectorXi t(n), p(n);
    for (int f = 0; f < n; ++f) {
      a[f] = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
      t[f] = static_cast<int>(rng() % 3);
      p[f] = static_cast<int>(rng() % 4);
    }
    double disagree = 0, all = 0;
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) {
        all += a[i] * a[j];
        if ((t[i] == t[j]) != (p[i] == p[j])) disagree += a[i] * a[j];
      }
    EXPECT_NEAR(randIndexError(a, t, p), disagree / all, 1e-12);
    // GCE / LCE against the per-face definition.
    double ePT = 0, eTP = 0, local = 0, total = a.sum();
    for (int f = 0; f < n; ++f) {
      double segP = 0, segT = 0, both = 0;
      for (int g = 0; g < n; ++g) {
        if (p[g] == p[f]) segP += a[g];
        if (t[g] == t[f]) segT += a[g];
        if (p[g] == p[f] && t[g] == t[f]) both += a[g];
      }
      ePT += a[f] * (segP - both) / segP;
      eTP += a[f] * (segT - both) / segT;
      local += a[f] * std::min((segP - both) / segP, (segT - both) / segT);
    }
    const ConsistencyError c = consistencyError(a, t, p);
    EXPECT_NEAR(c.global, std::min(ePT, eTP) / total, 1e-12);
    EXPECT_NEAR(c.local, local / total, 1e-12);
  }
}

TEST(Metrics, UnlabeledTruthFacesAreIgnored) {
  // Example 1 with two extra faces of large area that the truth leaves
  // unlabeled: every metric is unchanged.
  const Example1 e;
  const Eigen::VectorXd a = vecd({1, 2, 3, 4, 100, 50});
  const Eigen::VectorXi t = veci({0, 0, 1, 1, -1, -3});
  const Eigen::VectorXi p = veci({5, 5, 5, 7, 9, 5});
  EXPECT_NEAR(accuracyPerShape(a, t, p), 0.7, 1e-15);
  EXPECT_NEAR(randIndexError(a, t, p), 0.6, 1e-15);
  EXPECT_NEAR(hammingDistance(a, t, p).missingRate, 0.3, 1e-15);
  EXPECT_NEAR(consistencyError(a, t, p).local, 0.15, 1e-15);
  EXPECT_DOUBLE_EQ(labelOverlap(a, t, p).totalArea, 10);
}

TEST(Metrics, ValidatesSizesAndAreas) {
  EXPECT_THROW(randIndexError(vecd({1, 1}), veci({0}), veci({0, 0})), InvalidInput);
  EXPECT_THROW(labelOverlap(vecd({1, -1}), veci({0, 0}), veci({0, 0})), InvalidInput);
  // One face: no pair, no error.
  EXPECT_EQ(randIndexError(vecd({2}), veci({0}), veci({1})), 0.0);
}

// --- Cut discrepancy on a planar strip ---------------------------------------
//
// The strip [0, 10] x [0, 1], one unit square per column k (two triangles).
// A labeling that switches at x = c has its cut on the segment x = c.

Mesh strip() {
  Eigen::MatrixXd V(22, 3);
  for (int i = 0; i <= 10; ++i) {
    V.row(2 * i) << i, 0, 0;
    V.row(2 * i + 1) << i, 1, 0;
  }
  Eigen::MatrixXi F(20, 3);
  for (int k = 0; k < 10; ++k) {
    F.row(2 * k) << 2 * k, 2 * k + 2, 2 * k + 3;
    F.row(2 * k + 1) << 2 * k, 2 * k + 3, 2 * k + 1;
  }
  return makeMesh(V, F, "strip");
}

// Labels per triangle: value(k) for column k.
template <class Fn>
Eigen::VectorXi columns(Fn value) {
  Eigen::VectorXi l(20);
  for (int k = 0; k < 10; ++k) l[2 * k] = l[2 * k + 1] = value(k);
  return l;
}

// Mean distance from the strip to its centroid (5, 0.5), by a fine midpoint rule.
double stripAverageRadius() {
  const int nx = 4000, ny = 400;
  double sum = 0;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) sum += std::hypot((i + 0.5) * 10.0 / nx - 5, (j + 0.5) / ny - 0.5);
  return sum / (double(nx) * ny);
}

TEST(CutDiscrepancy, ParallelCutsOneApart) {
  const Mesh m = strip();
  const Eigen::VectorXi truth = columns([](int k) { return k < 5 ? 0 : 1; });
  const Eigen::VectorXi shifted1 = columns([](int k) { return k < 6 ? 4 : 2; });
  const Eigen::VectorXi shifted2 = columns([](int k) { return k < 7 ? 4 : 2; });
  // Every point of the cut x = 6 is at distance 1 from the cut x = 5 and back:
  // CD = (1 + 1) / avgRadius.
  // The distances are exact here; avgRadius is a 3-point rule per triangle.
  const double radius = CutDistances(m).averageRadius();
  EXPECT_NEAR(radius, stripAverageRadius(), 1e-3 * radius);
  EXPECT_NEAR(cutDiscrepancy(m, truth, shifted1), 2.0 / radius, 1e-12);
  EXPECT_NEAR(cutDiscrepancy(m, truth, shifted2) / cutDiscrepancy(m, truth, shifted1), 2.0, 1e-12);
  EXPECT_NEAR(cutDiscrepancy(m, truth, truth), 0.0, 1e-12);
  // An extra cut at x = 8: from the prediction, half its cut length (x = 5)
  // is at 0 and half (x = 8) at 3, mean 1.5; from the truth, 0. CD = 1.5 / r.
  const Eigen::VectorXi extra = columns([](int k) { return k < 5 ? 0 : k < 8 ? 1 : 2; });
  EXPECT_NEAR(cutDiscrepancy(m, truth, extra) / cutDiscrepancy(m, truth, shifted1), 0.75, 1e-12);
}

TEST(CutDiscrepancy, NoCutsAndUnlabeledFaces) {
  const Mesh m = strip();
  const Eigen::VectorXi one = Eigen::VectorXi::Zero(20);
  const Eigen::VectorXi truth = columns([](int k) { return k < 5 ? 0 : 1; });
  EXPECT_EQ(cutDiscrepancy(m, one, one), 0.0);
  EXPECT_TRUE(std::isnan(cutDiscrepancy(m, truth, one)));
  // Column 9 unlabeled in the truth: the prediction's cut at x = 9 borders an
  // ignored face and is no cut, so the prediction matches the truth exactly.
  const Eigen::VectorXi truthPartial = columns([](int k) { return k < 5 ? 0 : k < 9 ? 1 : -1; });
  const Eigen::VectorXi predicted = columns([](int k) { return k < 5 ? 0 : k < 9 ? 1 : 2; });
  EXPECT_NEAR(cutDiscrepancy(m, truthPartial, predicted), 0.0, 1e-12);
  EXPECT_THROW(cutDiscrepancy(m, truth, veci({0, 1})), InvalidInput);
}

// A strip of unit squares folded into a hairpin: 5 along +x at z = 0, one up
// to z = 1, 5 back along -x at z = 1. Vertex pairs (y = 0, 1) at path
// positions s = 0..11; square k spans s in [k, k + 1].
Mesh hairpin() {
  const auto at = [](int s) -> Eigen::Vector2d {  // (x, z) at path position s
    if (s <= 5) return {double(s), 0.0};
    if (s == 6) return {5.0, 1.0};
    return {5.0 - (s - 6), 1.0};
  };
  Eigen::MatrixXd V(24, 3);
  for (int s = 0; s <= 11; ++s) {
    V.row(2 * s) << at(s)[0], 0, at(s)[1];
    V.row(2 * s + 1) << at(s)[0], 1, at(s)[1];
  }
  Eigen::MatrixXi F(22, 3);
  for (int k = 0; k < 11; ++k) {
    F.row(2 * k) << 2 * k, 2 * k + 2, 2 * k + 3;
    F.row(2 * k + 1) << 2 * k, 2 * k + 3, 2 * k + 1;
  }
  return makeMesh(V, F, "hairpin");
}

TEST(CutDiscrepancy, DistancesRunAlongTheSurface) {
  // Cuts at s = 1 (x = 1, z = 0) and s = 10 (x = 1, z = 1): one apart in
  // space, 9 along the surface. Every point of either cut is 9 from the
  // other: CD = (9 + 9) / avgRadius.
  const Mesh m = hairpin();
  Eigen::VectorXi a(22), b(22);
  for (int k = 0; k < 11; ++k) {
    a[2 * k] = a[2 * k + 1] = k < 1 ? 0 : 1;
    b[2 * k] = b[2 * k + 1] = k < 10 ? 0 : 1;
  }
  const CutDistances cuts(m);
  const CutDistances::Cut cutA = cuts.cut(a), cutB = cuts.cut(b);
  ASSERT_EQ(cutA.edges.size(), 1u);
  ASSERT_EQ(cutB.edges.size(), 1u);
  EXPECT_DOUBLE_EQ(cutA.distance[2 * 10], 9.0);
  EXPECT_DOUBLE_EQ(cutA.distance[2 * 10 + 1], 9.0);
  EXPECT_NEAR(cuts.discrepancy(cutA, cutB) * cuts.averageRadius(), 18.0, 1e-12);
  EXPECT_DOUBLE_EQ(cuts.discrepancy(cutA, cutB), cutDiscrepancy(m, a, b));
  // No cut on one side: undefined; on neither: 0.
  const CutDistances::Cut none = cuts.cut(Eigen::VectorXi::Zero(22));
  EXPECT_TRUE(none.edges.empty());
  EXPECT_TRUE(std::isnan(cuts.discrepancy(cutA, none)));
  EXPECT_EQ(cuts.discrepancy(none, none), 0.0);
  EXPECT_THROW(cuts.cut(veci({0, 1})), InvalidInput);
}

TEST(CutDiscrepancy, ComponentsWithoutTheOtherCutAreLeftOut) {
  // Two strips side by side, not joined. Labeling a cuts both at x = 5;
  // labeling b cuts only the first, at x = 6. From a's cuts, the second
  // strip's has no distance to b's and is left out: DCD(a => b) = 1; from
  // b's cut, DCD(b => a) = 1.
  const Mesh one = strip();
  Eigen::MatrixXd V(44, 3);
  V << one.V, one.V.rowwise() + Eigen::RowVector3d(0, 5, 0);
  Eigen::MatrixXi F(40, 3);
  F << one.F, one.F.array() + 22;
  const Mesh m = makeMesh(V, F, "two strips");
  Eigen::VectorXi a(40), b(40);
  for (int t = 0; t < 40; ++t) {
    const int k = (t % 20) / 2;
    a[t] = k < 5 ? 0 : 1;
    b[t] = t < 20 && k >= 6 ? 1 : 0;
  }
  const CutDistances cuts(m);
  EXPECT_NEAR(cuts.discrepancy(cuts.cut(a), cuts.cut(b)) * cuts.averageRadius(), 2.0, 1e-12);
}

TEST(InputFaceAreas, SumsTheTrianglesOfEachPolygon) {
  const auto dir = testing::tempDir("eval_input_face_areas");
  const std::string path = (dir / "quads.off").string();
  {
    std::ofstream out(path);
    // Two unit squares (quads) and a right triangle of legs 1 and 2.
    out << "OFF\n7 3 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 0 0\n2 1 0\n4 0 0\n4 0 1 2 3\n4 1 4 5 2\n3 4 6 5\n";
  }
  const Mesh m = loadMesh(path);
  const Eigen::VectorXd a = inputFaceAreas(m);
  ASSERT_EQ(a.size(), 3);
  // In the unit frame: the file's areas times 1 / unit^2.
  for (int f = 0; f < 3; ++f) EXPECT_NEAR(a[f] * m.unit * m.unit, 1.0, 1e-14) << f;
}

// --- The set -----------------------------------------------------------------

ShapeLabels shape(const std::string& name, Eigen::VectorXd a, Eigen::VectorXi t, Eigen::VectorXi p) {
  ShapeLabels s;
  s.name = name;
  s.area = std::move(a);
  s.truth = std::move(t);
  s.predicted = std::move(p);
  return s;
}

// Shape A: a = (1,1,1), t = (0,0,1), p = (0,0,1): O_A = [2 0; 0 1].
// Shape B: a = (1,1,1), t = (0,1,1), p = (1,1,0): O_B = [0 1; 1 1].
// Set weight (O_A + O_B)/3 = [2 1; 1 2]/3: identity 4/3 beats swap 2/3.
// Under the identity, A scores 1 and B 1/3 (only face 2 right); B's own best
// mapping is the swap (1 + 1 = 2 of 3). Set accuracy = (1 + 1/3)/2 = 2/3,
// per-shape accuracy = (1 + 2/3)/2 = 5/6.
std::vector<ShapeLabels> oneMappingSet() {
  std::vector<ShapeLabels> set;
  set.push_back(shape("A", vecd({1, 1, 1}), veci({0, 0, 1}), veci({0, 0, 1})));
  set.push_back(shape("B", vecd({1, 1, 1}), veci({0, 1, 1}), veci({1, 1, 0})));
  set.push_back(shape("C", vecd({1, 1}), veci({0, 1, 1}), veci({0, 1})));  // sizes differ
  return set;
}

TEST(EvaluateSet, OneMappingForTheSet) {
  EvaluateOptions options;
  const SetScore s = evaluateSet(oneMappingSet(), options);
  EXPECT_EQ(s.mapping, (std::vector<int>{0, 1}));
  ASSERT_EQ(s.shapes.size(), 3u);
  EXPECT_NEAR(s.shapes[0].accuracy, 1.0, 1e-15);
  EXPECT_NEAR(s.shapes[1].accuracy, 1.0 / 3.0, 1e-15);
  EXPECT_NEAR(s.shapes[1].accuracyPerShape, 2.0 / 3.0, 1e-15);
  EXPECT_NEAR(s.accuracy, 2.0 / 3.0, 1e-15);
  EXPECT_NEAR(s.accuracyPerShape, 5.0 / 6.0, 1e-15);
  EXPECT_EQ(s.scoredCount, 2);
  EXPECT_EQ(s.failedCount, 1);
  EXPECT_FALSE(s.shapes[2].error.empty());
  EXPECT_TRUE(std::isnan(s.shapes[2].accuracy));
  // No mesh given: no cut discrepancy.
  EXPECT_TRUE(std::isnan(s.shapes[0].cutDiscrepancy));
}

// The same set with accuracyOnly: the same mapping and Eq. 8 accuracies,
// and nothing else computed.
TEST(EvaluateSet, AccuracyOnlyKeepsTheMappingAndTheAccuracy) {
  EvaluateOptions options;
  options.accuracyOnly = true;
  const SetScore s = evaluateSet(oneMappingSet(), options);
  EXPECT_EQ(s.mapping, (std::vector<int>{0, 1}));
  EXPECT_NEAR(s.shapes[1].accuracy, 1.0 / 3.0, 1e-15);
  EXPECT_NEAR(s.accuracy, 2.0 / 3.0, 1e-15);
  EXPECT_EQ(s.scoredCount, 2);
  EXPECT_EQ(s.failedCount, 1);
  EXPECT_TRUE(std::isnan(s.accuracyPerShape));
  EXPECT_TRUE(std::isnan(s.randIndexError));
  EXPECT_TRUE(std::isnan(s.gce));
  EXPECT_TRUE(std::isnan(s.hamming));
}

// Shape A of area 2000 prefers the swap (p = 1 - t); B and C of area 2 prefer
// the identity. Normalized by each shape's area, identity wins 2 : 1 (raw
// areas would pick the swap): A scores 0, B and C 1 -> set accuracy 2/3.
TEST(EvaluateSet, EveryShapeWeighsTheSame) {
  std::vector<ShapeLabels> set;
  set.push_back(shape("A", vecd({1000, 1000}), veci({0, 1}), veci({1, 0})));
  set.push_back(shape("B", vecd({1, 1}), veci({0, 1}), veci({0, 1})));
  set.push_back(shape("C", vecd({1, 1}), veci({0, 1}), veci({0, 1})));
  const SetScore s = evaluateSet(set);
  EXPECT_EQ(s.mapping, (std::vector<int>{0, 1}));
  EXPECT_NEAR(s.accuracy, 2.0 / 3.0, 1e-15);
  EXPECT_NEAR(s.accuracyPerShape, 1.0, 1e-15);
}

TEST(EvaluateSet, ShapeWithoutLabeledFaceFails) {
  std::vector<ShapeLabels> set;
  set.push_back(shape("A", vecd({1, 1}), veci({-1, -1}), veci({0, 1})));
  set.push_back(shape("B", vecd({1, 1}), veci({0, 1}), veci({3, 2})));
  const SetScore s = evaluateSet(set);
  EXPECT_EQ(s.failedCount, 1);
  EXPECT_NE(s.shapes[0].error.find("no face"), std::string::npos);
  EXPECT_NEAR(s.accuracy, 1.0, 1e-15);
  EXPECT_EQ(s.mapping, (std::vector<int>{-1, -1, 1, 0}));
}

TEST(EvaluateSet, JsonAndTable) {
  std::vector<ShapeLabels> set;
  set.push_back(shape("A \"quoted\"", vecd({1, 1, 1}), veci({0, 0, 1}), veci({0, 0, 1})));
  set.push_back(shape("B", vecd({1, 1, 1}), veci({0, 1, 1}), veci({1, 1, 0})));
  set.push_back(shape("C", vecd({1}), veci({0, 1}), veci({0})));
  SetScore s = evaluateSet(set);
  s.truthPartNames = {"body", "handle"};
  const std::string line = scoreToJson(s);
  EXPECT_EQ(line.find('\n'), std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(line);
  EXPECT_NEAR(j["accuracy"].get<double>(), 2.0 / 3.0, 1e-9);
  EXPECT_NEAR(j["accuracy_per_shape"].get<double>(), 5.0 / 6.0, 1e-9);
  EXPECT_NEAR(j["rand_index_error"].get<double>(), s.randIndexError, 1e-9);
  EXPECT_TRUE(j["cut_discrepancy"].is_null());
  EXPECT_EQ(j["failed"].get<int>(), 1);
  ASSERT_EQ(j["shapes"].size(), 3u);
  EXPECT_EQ(j["shapes"][0]["name"].get<std::string>(), "A \"quoted\"");
  EXPECT_TRUE(j["shapes"][0]["error"].is_null());
  EXPECT_TRUE(j["shapes"][2]["accuracy"].is_null());
  EXPECT_FALSE(j["shapes"][2]["error"].get<std::string>().empty());
  EXPECT_EQ(j["truth_part_names"][1].get<std::string>(), "handle");
  const std::string table = formatScoreTable(s);
  EXPECT_NE(table.find("mean"), std::string::npos);
  EXPECT_NE(table.find("1 failed"), std::string::npos);
  EXPECT_NE(table.find("1->1 (handle)"), std::string::npos);
}

}  // namespace
}  // namespace coseg
