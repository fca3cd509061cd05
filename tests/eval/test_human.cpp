// SPDX-License-Identifier: GPL-3.0-or-later
// Scoring against the human segmentations of the benchmark: hand-computed
// values on strips of squares, a segmentation against itself, every face in
// one segment, and the same truths on real meshes with their real human
// segmentations.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <filesystem>
#include <map>

#include "common/test_data.hpp"
#include "coseg/errors.hpp"
#include "coseg/eval.hpp"
#include "coseg/labels.hpp"

namespace coseg {
namespace {

namespace fs = std::filesystem;

// A strip of unit-high columns of the given widths along x, two triangles
// per column; triangle 2k and 2k + 1 are column k.
Mesh strip(const std::vector<double>& widths) {
  const int n = static_cast<int>(widths.size());
  Eigen::MatrixXd V(2 * n + 2, 3);
  double x = 0;
  for (int i = 0; i <= n; ++i) {
    V.row(2 * i) << x, 0, 0;
    V.row(2 * i + 1) << x, 1, 0;
    if (i < n) x += widths[i];
  }
  Eigen::MatrixXi F(2 * n, 3);
  for (int k = 0; k < n; ++k) {
    F.row(2 * k) << 2 * k, 2 * k + 2, 2 * k + 3;
    F.row(2 * k + 1) << 2 * k, 2 * k + 3, 2 * k + 1;
  }
  return makeMesh(V, F, "strip");
}

// Labels per triangle: value(k) for column k of `columns`.
template <class Fn>
Eigen::VectorXi columns(int count, Fn value) {
  Eigen::VectorXi l(2 * count);
  for (int k = 0; k < count; ++k) l[2 * k] = l[2 * k + 1] = value(k);
  return l;
}

void expectAllZero(const HumanScore& s) {
  EXPECT_NEAR(s.randIndexError, 0, 1e-12);
  EXPECT_NEAR(s.randIndexErrorArea, 0, 1e-12);
  EXPECT_NEAR(s.randIndexErrorLabels, 0, 1e-12);
  EXPECT_NEAR(s.cutDiscrepancy, 0, 1e-12);
  EXPECT_NEAR(s.hammingRm, 0, 1e-12);
  EXPECT_NEAR(s.hammingRf, 0, 1e-12);
  EXPECT_NEAR(s.hamming, 0, 1e-12);
  EXPECT_NEAR(s.gce, 0, 1e-12);
  EXPECT_NEAR(s.lce, 0, 1e-12);
}

// Ten unit columns (20 triangles of equal area). The prediction gives columns
// 0-1 and 8-9 one label (two pieces, like two legs) and 2-7 another: its
// pieces are A = 0-1 (4 faces), B = 2-7 (12), C = 8-9 (4).
// Human 1 draws exactly A, B, C. Human 2 draws halves L = 0-4, R = 5-9
// (10 faces each), overlapping A: L 4; B: L 6, R 6; C: R 4.
TEST(HumanScore, HandComputedOnAStripWithTwoLegs) {
  const Mesh m = strip(std::vector<double>(10, 1.0));
  const Eigen::VectorXi predicted = columns(10, [](int k) { return k < 2 || k >= 8 ? 0 : 1; });
  const Eigen::VectorXi human1 = columns(10, [](int k) { return k < 2 ? 0 : k < 8 ? 1 : 2; });
  const Eigen::VectorXi human2 = columns(10, [](int k) { return k < 5 ? 0 : 1; });

  // Against human 1 alone: the pieces are its segments, so every measure is
  // 0 but the Rand index of the labels as they are, where the 4 x 4 pairs
  // between A and C disagree: 16 of the 190 pairs.
  const HumanScore one = scoreAgainstHumans(m, predicted, {human1});
  EXPECT_EQ(one.segmentations, 1);
  EXPECT_NEAR(one.randIndexError, 0, 1e-12);
  EXPECT_NEAR(one.randIndexErrorLabels, 16.0 / 190, 1e-12);
  EXPECT_NEAR(one.cutDiscrepancy, 0, 1e-12);
  EXPECT_NEAR(one.hamming, 0, 1e-12);
  EXPECT_NEAR(one.gce, 0, 1e-12);

  // Against human 2, with sum P^2 = 16 + 144 + 16, sum T^2 = 200, sum O^2 =
  // 16 + 36 + 36 + 16 = 104 over N^2 - N = 380: RI error (176 + 200 - 208) /
  // 380 on the pieces; on the labels (8 and 12 faces, overlaps 4 4 6 6)
  // (208 + 200 - 208) / 380. Hamming: Rm = (20 - 6 - 6) / 20, Rf =
  // (20 - 4 - 6 - 4) / 20. GCE: sum E(P,T) = 6 (half of B), sum E(T,P) =
  // 4 x 0.6 x 2 + 6 x 0.4 x 2 = 9.6, min / 20; LCE = 6 x 0.4 x 2 / 20.
  // Cut: x = 5 against x = 2 and x = 8, 3 apart both ways: CD = 6 / r.
  const HumanScore two = scoreAgainstHumans(m, predicted, {human2});
  const double r = CutDistances(m).averageRadius();
  EXPECT_NEAR(two.randIndexError, 168.0 / 380, 1e-12);
  EXPECT_NEAR(two.randIndexErrorArea, 168.0 / 380, 1e-12);  // equal areas
  EXPECT_NEAR(two.randIndexErrorLabels, 200.0 / 380, 1e-12);
  EXPECT_NEAR(two.hammingRm, 0.4, 1e-12);
  EXPECT_NEAR(two.hammingRf, 0.3, 1e-12);
  EXPECT_NEAR(two.hamming, 0.35, 1e-12);
  EXPECT_NEAR(two.gce, 0.3, 1e-12);
  EXPECT_NEAR(two.lce, 0.24, 1e-12);
  EXPECT_NEAR(two.cutDiscrepancy, 6.0 / r, 1e-12);

  // Against both: the means over the two.
  const HumanScore both = scoreAgainstHumans(m, predicted, {human1, human2});
  EXPECT_EQ(both.segmentations, 2);
  EXPECT_NEAR(both.randIndexError, 84.0 / 380, 1e-12);
  EXPECT_NEAR(both.randIndexErrorLabels, (32.0 + 200.0) / 2 / 380, 1e-12);
  EXPECT_NEAR(both.hammingRm, 0.2, 1e-12);
  EXPECT_NEAR(both.hammingRf, 0.15, 1e-12);
  EXPECT_NEAR(both.gce, 0.15, 1e-12);
  EXPECT_NEAR(both.lce, 0.12, 1e-12);
  EXPECT_NEAR(both.cutDiscrepancy, 3.0 / r, 1e-12);
}

// Two columns of widths 1 and 3: triangles of area 1/2, 1/2, 3/2, 3/2. The
// human splits the columns; the prediction is one segment.
TEST(HumanScore, OneSegmentGivesTheKnownValues) {
  const Mesh m = strip({1.0, 3.0});
  const Eigen::VectorXi human = columns(2, [](int k) { return k; });
  const HumanScore s = scoreAgainstHumans(m, Eigen::VectorXi::Zero(4), {human});
  // Unweighted: the 2 x 2 pairs across the columns of the 6: (N^2 - sum T^2)
  // / (N^2 - N) = (16 - 8) / 12.
  EXPECT_NEAR(s.randIndexError, 2.0 / 3, 1e-12);
  EXPECT_NEAR(s.randIndexErrorLabels, 2.0 / 3, 1e-12);
  // Area weighted: A = 4, T = (1, 3), sum a_i^2 = 5: (16 - 10) / (16 - 5).
  EXPECT_NEAR(s.randIndexErrorArea, 6.0 / 11, 1e-12);
  // Nothing of the human's is missed; all but its largest segment is a false
  // alarm; one segmentation refines the other.
  EXPECT_NEAR(s.hammingRm, 0, 1e-12);
  EXPECT_NEAR(s.hammingRf, 0.25, 1e-12);
  EXPECT_NEAR(s.gce, 0, 1e-12);
  EXPECT_NEAR(s.lce, 0, 1e-12);
  // No cut against a cut: undefined, and so is the mean over it.
  EXPECT_TRUE(std::isnan(s.cutDiscrepancy));
}

TEST(HumanScore, NoneAndSizeMismatches) {
  const Mesh m = strip({1.0, 1.0});
  const HumanScore none = scoreAgainstHumans(m, Eigen::VectorXi::Zero(4), {});
  EXPECT_EQ(none.segmentations, 0);
  EXPECT_TRUE(std::isnan(none.randIndexError));
  EXPECT_THROW(scoreAgainstHumans(m, Eigen::VectorXi::Zero(3), {Eigen::VectorXi::Zero(4)}), InvalidInput);
  EXPECT_THROW(scoreAgainstHumans(m, Eigen::VectorXi::Zero(4), {Eigen::VectorXi::Zero(5)}), InvalidInput);
  // In a set, the same mismatch fails that shape only.
  ShapeLabels shape;
  shape.name = "s";
  shape.mesh = &m;
  shape.area = inputFaceAreas(m);
  shape.truth = shape.predicted = Eigen::VectorXi::Zero(4);
  shape.human = {Eigen::VectorXi::Zero(5)};
  const SetScore set = evaluateSet({shape});
  EXPECT_EQ(set.failedCount, 1);
  EXPECT_NE(set.shapes[0].error.find("human segmentation 0 has 5 faces"), std::string::npos) << set.shapes[0].error;
}

TEST(HumanScore, SetMeansTableAndJson) {
  const Mesh m = strip(std::vector<double>(10, 1.0));
  const Eigen::VectorXi predicted = columns(10, [](int k) { return k < 2 || k >= 8 ? 0 : 1; });
  const Eigen::VectorXi human1 = columns(10, [](int k) { return k < 2 ? 0 : k < 8 ? 1 : 2; });
  const Eigen::VectorXi human2 = columns(10, [](int k) { return k < 5 ? 0 : 1; });
  std::vector<ShapeLabels> shapes(3);
  for (int s = 0; s < 3; ++s) {
    shapes[s].name = "s" + std::to_string(s);
    shapes[s].mesh = &m;
    shapes[s].area = inputFaceAreas(m);
    shapes[s].truth = shapes[s].predicted = predicted;
  }
  shapes[0].human = {human1};
  shapes[1].human = {human2};  // shapes[2] has none and stays out of the human means
  const SetScore score = evaluateSet(shapes);
  EXPECT_EQ(score.scoredCount, 3);
  EXPECT_EQ(score.human.segmentations, 2);
  EXPECT_EQ(score.shapes[2].human.segmentations, 0);
  EXPECT_NEAR(score.human.randIndexError, 84.0 / 380, 1e-12);
  EXPECT_NEAR(score.human.hamming, 0.175, 1e-12);
  const std::string json = scoreToJson(score);
  for (const char* key : {"\"human_segmentations\":2,", "\"human_rand_index_error\":", "\"human_rand_index_error_area\":",
                          "\"human_rand_index_error_labels\":", "\"human_cut_discrepancy\":", "\"human_hamming_rm\":",
                          "\"human_hamming_rf\":", "\"human_hamming\":", "\"human_gce\":", "\"human_lce\":"})
    EXPECT_NE(json.find(key), std::string::npos) << key;
  EXPECT_NE(json.find("\"human_segmentations\":0,\"human_rand_index_error\":null"), std::string::npos) << json;
  const std::string table = formatScoreTable(score);
  EXPECT_NE(table.find("against the human segmentations"), std::string::npos) << table;
  // Without human segmentations the table has no such part.
  for (ShapeLabels& s : shapes) s.human.clear();
  EXPECT_EQ(formatScoreTable(evaluateSet(shapes)).find("human"), std::string::npos);
}

// --- Real meshes with their real human segmentations -------------------------

class RealHumans : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string cup = testing::psbCategoryDir("Cup");
    const std::string human = testing::psbHumanDir();
    if (cup.empty() || human.empty())
      GTEST_SKIP() << "needs the shared benchmark data and its human segmentations (../shared/data); absent here";
    mesh = loadMesh((fs::path(cup) / "21.off").string());
    segmentations = readHumanSegmentations(human, "21", mesh.inputFaceCount);
  }
  Mesh mesh;
  std::vector<Eigen::VectorXi> segmentations;
};

TEST_F(RealHumans, EverySegmentationAgainstItselfIsPerfect) {
  ASSERT_GE(segmentations.size(), 5u);
  for (const Eigen::VectorXi& h : segmentations) {
    const HumanScore s = scoreAgainstHumans(mesh, h, {h});
    EXPECT_EQ(s.segmentations, 1);
    expectAllZero(s);
  }
}

TEST_F(RealHumans, OneSegmentGivesTheKnownRandIndexError) {
  // Every pair across two of a human's segments disagrees:
  // (N^2 - sum T_t^2) / (N^2 - N) for each, then the mean.
  const double n = mesh.inputFaceCount;
  double expected = 0;
  for (const Eigen::VectorXi& h : segmentations) {
    std::map<int, double> size;
    for (Eigen::Index f = 0; f < h.size(); ++f) size[h[f]] += 1;
    double sumT2 = 0;
    for (const auto& [segment, count] : size) sumT2 += count * count;
    expected += (n * n - sumT2) / (n * n - n);
  }
  expected /= static_cast<double>(segmentations.size());
  const HumanScore s = scoreAgainstHumans(mesh, Eigen::VectorXi::Zero(mesh.inputFaceCount), segmentations);
  EXPECT_EQ(s.segmentations, static_cast<int>(segmentations.size()));
  EXPECT_NEAR(s.randIndexError, expected, 1e-12);
  EXPECT_NEAR(s.randIndexErrorLabels, expected, 1e-12);
  EXPECT_GT(s.randIndexError, 0.1);
  EXPECT_NEAR(s.hammingRm, 0, 1e-12);
  EXPECT_NEAR(s.gce, 0, 1e-12);
  EXPECT_NEAR(s.lce, 0, 1e-12);
  EXPECT_TRUE(std::isnan(s.cutDiscrepancy));
}

TEST_F(RealHumans, GeodesicCutDistancesAreNeverBelowTheStraightLine) {
  // Cup 21 is one piece of surface: every vertex reaches the cut; none is
  // nearer to it along the surface than through space.
  const CutDistances cuts(mesh);
  const CutDistances::Cut cut = cuts.cut(segmentations.front());
  ASSERT_FALSE(cut.edges.empty());
  std::vector<int> cutVertices;
  for (int v = 0; v < mesh.vertexCount(); ++v)
    if (cut.distance[v] == 0) cutVertices.push_back(v);
  for (int v = 0; v < mesh.vertexCount(); v += 97) {
    double straight = std::numeric_limits<double>::infinity();
    for (const int c : cutVertices) straight = std::min(straight, (mesh.V.row(v) - mesh.V.row(c)).norm());
    ASSERT_TRUE(std::isfinite(cut.distance[v])) << v;
    EXPECT_GE(cut.distance[v], straight * (1 - 1e-12)) << v;
  }
}

}  // namespace
}  // namespace coseg
