// SPDX-License-Identifier: GPL-3.0-or-later
// The folder evaluator: layouts and formats on tiny generated meshes, and on
// the real Cup category: the truth against itself under a permutation, a
// planted mistake with its expected scores, and per-shape failures.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include "common/test_data.hpp"
#include "coseg/errors.hpp"
#include "coseg/eval_folders.hpp"

namespace coseg {
namespace {

namespace fs = std::filesystem;

// A strip of 4 unit squares (8 triangles, 8 input faces of area 1/2).
Mesh strip4() {
  Eigen::MatrixXd V(10, 3);
  for (int i = 0; i <= 4; ++i) {
    V.row(2 * i) << i, 0, 0;
    V.row(2 * i + 1) << i, 1, 0;
  }
  Eigen::MatrixXi F(8, 3);
  for (int k = 0; k < 4; ++k) {
    F.row(2 * k) << 2 * k, 2 * k + 2, 2 * k + 3;
    F.row(2 * k + 1) << 2 * k, 2 * k + 3, 2 * k + 1;
  }
  return makeMesh(V, F, "strip4");
}

Eigen::VectorXi labels(std::initializer_list<int> v) {
  Eigen::VectorXi x(static_cast<Eigen::Index>(v.size()));
  std::copy(v.begin(), v.end(), x.data());
  return x;
}

void writeText(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

// Beside layout, PSB truth: shape "1" perfect up to a permutation, shape "2"
// with 2 of its 8 equal faces wrong under the one mapping -> (1 + 0.75)/2.
TEST(EvaluateFolders, PsbBesideLayoutOnGeneratedMeshes) {
  const fs::path root = testing::tempDir("eval_folders_psb");
  const fs::path gt = root / "gt", pred = root / "pred";
  fs::create_directories(gt);
  fs::create_directories(pred);
  const Mesh m = strip4();
  for (const char* id : {"1", "2", "10"}) saveMesh(m, (gt / (std::string(id) + ".off")).string(), MeshFormat::Off);
  const Eigen::VectorXi truth = labels({0, 0, 0, 0, 1, 1, 1, 1});
  for (const char* id : {"1", "2", "10"}) writeSeg((gt / (std::string(id) + ".seg")).string(), truth);
  writeSeg((pred / "1.seg").string(), labels({5, 5, 5, 5, 2, 2, 2, 2}));
  writeSeg((pred / "2.seg").string(), labels({5, 5, 5, 2, 2, 2, 2, 5}));
  // "10" has no prediction.
  const SetScore s = evaluateFolders(gt.string(), pred.string());
  ASSERT_EQ(s.shapes.size(), 3u);
  // Numeric id order.
  EXPECT_EQ(s.shapes[0].name, "1");
  EXPECT_EQ(s.shapes[1].name, "2");
  EXPECT_EQ(s.shapes[2].name, "10");
  EXPECT_EQ(s.scoredCount, 2);
  EXPECT_EQ(s.failedCount, 1);
  EXPECT_NE(s.shapes[2].error.find("no prediction"), std::string::npos) << s.shapes[2].error;
  EXPECT_EQ(s.mapping[5], 0);
  EXPECT_EQ(s.mapping[2], 1);
  EXPECT_NEAR(s.shapes[0].accuracy, 1.0, 1e-12);
  EXPECT_NEAR(s.shapes[1].accuracy, 0.75, 1e-12);
  EXPECT_NEAR(s.accuracy, 0.875, 1e-12);
  EXPECT_NEAR(s.shapes[0].cutDiscrepancy, 0.0, 1e-12);
  EXPECT_GT(s.shapes[1].cutDiscrepancy, 0.0);
  EXPECT_TRUE(s.truthPartNames.empty());
}

// COSEG layout (shapes/ + gt/, 1-based), detected; then the same files read
// with an explicit format that shifts them.
TEST(EvaluateFolders, CosegLayoutAndExplicitFormat) {
  const fs::path root = testing::tempDir("eval_folders_coseg");
  const fs::path gt = root / "set", pred = root / "pred";
  fs::create_directories(gt / "shapes");
  fs::create_directories(gt / "gt");
  fs::create_directories(pred);
  saveMesh(strip4(), (gt / "shapes" / "a.off").string(), MeshFormat::Off);
  // 1-based truth: labels 1 and 2 are truth 0 and 1.
  writeText(gt / "gt" / "a.seg", "1\n1\n1\n1\n2\n2\n2\n2\n");
  writeSeg((pred / "a.seg").string(), labels({0, 0, 0, 0, 1, 1, 1, 1}));
  const SetScore detected = evaluateFolders(gt.string(), pred.string());
  ASSERT_EQ(detected.scoredCount, 1);
  EXPECT_NEAR(detected.accuracy, 1.0, 1e-12);
  EXPECT_EQ(detected.mapping, (std::vector<int>{0, 1}));
  // Read as PSB (0-based) instead, the truth labels are 1 and 2.
  FolderEvalOptions asPsb;
  asPsb.groundTruthFormat = LabelFormat::Psb;
  const SetScore shifted = evaluateFolders(gt.string(), pred.string(), asPsb);
  EXPECT_EQ(shifted.mapping, (std::vector<int>{1, 2}));
  EXPECT_NEAR(shifted.accuracy, 1.0, 1e-12);
}

// Human segmentations: scored per shape; a missing or wrong-length file
// refuses the whole evaluation, naming the file.
TEST(EvaluateFolders, HumanSegmentationsAreScoredOrRefused) {
  const fs::path root = testing::tempDir("eval_folders_human");
  const fs::path gt = root / "gt", pred = root / "pred", human = root / "human";
  for (const fs::path& d : {gt, pred, human / "1", human / "2"}) fs::create_directories(d);
  const Mesh m = strip4();
  const Eigen::VectorXi truth = labels({0, 0, 0, 0, 1, 1, 1, 1});
  for (const char* id : {"1", "2"}) {
    saveMesh(m, (gt / (std::string(id) + ".off")).string(), MeshFormat::Off);
    writeSeg((gt / (std::string(id) + ".seg")).string(), truth);
    writeSeg((pred / (std::string(id) + ".seg")).string(), truth);
  }
  writeSeg((human / "1" / "1_0.seg").string(), truth);
  writeSeg((human / "1" / "1_1.seg").string(), labels({0, 0, 1, 1, 1, 1, 2, 2}));
  writeSeg((human / "2" / "2_0.seg").string(), truth);
  FolderEvalOptions options;
  options.humanDir = human.string();
  const SetScore s = evaluateFolders(gt.string(), pred.string(), options);
  ASSERT_EQ(s.scoredCount, 2);
  EXPECT_EQ(s.shapes[0].human.segmentations, 2);
  EXPECT_EQ(s.shapes[1].human.segmentations, 1);
  EXPECT_NEAR(s.shapes[1].human.randIndexError, 0, 1e-12);
  EXPECT_GT(s.shapes[0].human.randIndexError, 0);
  EXPECT_EQ(s.human.segmentations, 3);
  const auto refusal = [&]() -> std::string {
    try {
      evaluateFolders(gt.string(), pred.string(), options);
    } catch (const IoError& e) {
      return e.what();
    }
    return "no error";
  };
  writeText(human / "2" / "2_0.seg", "0\n1\n");
  EXPECT_NE(refusal().find((human / "2" / "2_0.seg").string() + ": has 2 labels"), std::string::npos) << refusal();
  fs::remove_all(human / "2");
  EXPECT_NE(refusal().find((human / "2" / "2_<n>.seg").string()), std::string::npos) << refusal();
}

TEST(EvaluateFolders, BadFoldersThrow) {
  const fs::path root = testing::tempDir("eval_folders_bad");
  fs::create_directories(root / "empty");
  EXPECT_THROW(evaluateFolders((root / "nope").string(), root.string()), IoError);
  EXPECT_THROW(evaluateFolders(root.string(), (root / "nope").string()), IoError);
  EXPECT_THROW(evaluateFolders((root / "empty").string(), root.string()), IoError);
}

// --- The Cup category ----------------------------------------------------------

struct CupShape {
  std::string id;
  int faces = 0;
  Eigen::VectorXi truth;
  Eigen::VectorXd area;
};

// The category as the evaluator should read it: ids in numeric order, one
// vocabulary.
std::vector<CupShape> readCategory(const std::string& dir, std::vector<std::string>& vocabulary) {
  std::map<int, std::string> ids;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".off") ids[std::stoi(e.path().stem().string())] = e.path().stem().string();
  std::vector<CupShape> shapes;
  for (const auto& [n, id] : ids) {
    CupShape s;
    s.id = id;
    const Mesh m = loadMesh((fs::path(dir) / (id + ".off")).string());
    s.faces = m.inputFaceCount;
    s.area = inputFaceAreas(m);
    s.truth = readLabeledWithVocabulary((fs::path(dir) / (id + "_labels.txt")).string(), s.faces, vocabulary).label;
    shapes.push_back(std::move(s));
  }
  return shapes;
}

class Cup : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::psbCategoryDir("Cup");
    if (dir_.empty()) GTEST_SKIP() << "needs the shared benchmark data (Cup); absent here";
    shapes_ = readCategory(dir_, vocabulary_);
    ASSERT_EQ(shapes_.size(), 20u);
    ASSERT_EQ(vocabulary_.size(), 2u);  // body, handle
  }
  // Truth label t is predicted as 2 (K - 1 - t) + 1: reversed and non-contiguous.
  int permuted(int t) const { return 2 * (static_cast<int>(vocabulary_.size()) - 1 - t) + 1; }
  fs::path writePermuted(const std::string& name) const {
    const fs::path out = testing::tempDir(name);
    for (const CupShape& s : shapes_) writeSeg((out / (s.id + ".seg")).string(), s.truth.unaryExpr([&](int t) {
      return permuted(t);
    }));
    return out;
  }
  int label(const std::string& part) const {
    return static_cast<int>(std::find(vocabulary_.begin(), vocabulary_.end(), part) - vocabulary_.begin());
  }

  std::string dir_;
  std::vector<std::string> vocabulary_;
  std::vector<CupShape> shapes_;
};

TEST_F(Cup, TruthAgainstItselfPermutedIsPerfect) {
  const fs::path pred = writePermuted("eval_cup_permuted");
  const SetScore s = evaluateFolders(dir_, pred.string());
  EXPECT_EQ(s.scoredCount, 20);
  EXPECT_EQ(s.failedCount, 0);
  EXPECT_NEAR(s.accuracy, 1.0, 1e-12);
  EXPECT_NEAR(s.accuracyPerShape, 1.0, 1e-12);
  EXPECT_NEAR(s.randIndexError, 0.0, 1e-12);
  EXPECT_NEAR(s.hamming, 0.0, 1e-12);
  EXPECT_NEAR(s.gce, 0.0, 1e-12);
  EXPECT_NEAR(s.lce, 0.0, 1e-12);
  EXPECT_NEAR(s.cutDiscrepancy, 0.0, 1e-9);
  for (int t = 0; t < static_cast<int>(vocabulary_.size()); ++t) EXPECT_EQ(s.mapping[permuted(t)], t);
  EXPECT_EQ(s.truthPartNames, vocabulary_);
}

// On the first shape, every handle face is predicted as body. That shape
// scores 1 - H/A under the set mapping (and under its own), Rand index error
// 2 B H / (A^2 - sum a^2), Rm = 0 (both truth parts lie inside the one
// predicted part), Rf = H/A (that part's best truth part leaves the handle
// out), GCE = 0 (the truth refines the prediction); the others stay perfect.
TEST_F(Cup, HandleRelabeledAsBodyOnOneShape) {
  const fs::path pred = writePermuted("eval_cup_perturbed");
  const CupShape& first = shapes_[0];
  const int body = label("body"), handle = label("handle");
  ASSERT_LT(handle, 2);
  Eigen::VectorXi p = first.truth.unaryExpr([&](int t) { return permuted(t == handle ? body : t); });
  writeSeg((pred / (first.id + ".seg")).string(), p);
  double b = 0, h = 0, sumSq = 0;
  for (int f = 0; f < first.faces; ++f) {
    (first.truth[f] == handle ? h : b) += first.area[f];
    sumSq += first.area[f] * first.area[f];
  }
  const double a = b + h;
  ASSERT_GT(h, 0);
  const SetScore s = evaluateFolders(dir_, pred.string());
  ASSERT_EQ(s.scoredCount, 20);
  const ShapeScore& x = s.shapes[0];
  EXPECT_EQ(x.name, first.id);
  EXPECT_NEAR(x.accuracy, 1 - h / a, 1e-12);
  EXPECT_NEAR(x.accuracyPerShape, 1 - h / a, 1e-12);
  EXPECT_NEAR(x.randIndexError, 2 * b * h / (a * a - sumSq), 1e-12);
  EXPECT_NEAR(x.hammingRm, 0.0, 1e-12);
  EXPECT_NEAR(x.hammingRf, h / a, 1e-12);
  EXPECT_NEAR(x.gce, 0.0, 1e-12);
  EXPECT_TRUE(std::isnan(x.cutDiscrepancy));  // the prediction has no cut left
  EXPECT_NEAR(s.accuracy, (19 + (1 - h / a)) / 20, 1e-12);
  EXPECT_NEAR(s.cutDiscrepancy, 0.0, 1e-9);  // mean over the 19 where defined
}

TEST_F(Cup, MissingPredictionAndFaceCountMismatchAreErrors) {
  const fs::path pred = writePermuted("eval_cup_broken");
  fs::remove(pred / (shapes_[1].id + ".seg"));
  const CupShape& third = shapes_[2];
  writeSeg((pred / (third.id + ".seg")).string(), third.truth.head(third.faces - 1));
  const SetScore s = evaluateFolders(dir_, pred.string());
  EXPECT_EQ(s.scoredCount, 18);
  EXPECT_EQ(s.failedCount, 2);
  EXPECT_NE(s.shapes[1].error.find("no prediction"), std::string::npos) << s.shapes[1].error;
  EXPECT_NE(s.shapes[2].error.find(third.id + ".seg"), std::string::npos) << s.shapes[2].error;
  EXPECT_TRUE(std::isnan(s.shapes[2].accuracy));
  EXPECT_NEAR(s.accuracy, 1.0, 1e-12);  // the scored ones
  const std::string table = formatScoreTable(s);
  EXPECT_NE(table.find("2 failed"), std::string::npos);
}

// A prediction with cuts in new places (one part shifted onto a neighbour
// strip of faces), scored with 1 and 2 threads: the same bits.
TEST_F(Cup, SameScoresAtAnyThreadCount) {
  const fs::path pred = writePermuted("eval_cup_threads");
  for (int k = 0; k < 3; ++k) {
    const CupShape& s = shapes_[k];
    Eigen::VectorXi p = s.truth.unaryExpr([&](int t) { return permuted(t); });
    for (int f = 0; f < s.faces; f += 7) p[f] = permuted((s.truth[f] + 1) % 2);
    writeSeg((pred / (s.id + ".seg")).string(), p);
  }
  std::string one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = scoreToJson(evaluateFolders(dir_, pred.string()));
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = scoreToJson(evaluateFolders(dir_, pred.string()));
  }
  EXPECT_EQ(one, two);
  const SetScore s = evaluateFolders(dir_, pred.string());
  EXPECT_GT(s.shapes[0].cutDiscrepancy, 0.0);
  EXPECT_LT(s.accuracy, 1.0);
}

}  // namespace
}  // namespace coseg
