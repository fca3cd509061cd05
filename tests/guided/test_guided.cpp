// SPDX-License-Identifier: GPL-3.0-or-later
// The guided stage's inputs and pieces: readGuide's formats, matching and
// refusals, clusterParts, and fixed faces in the refinement.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "coseg/guided.hpp"

namespace fs = std::filesystem;
using coseg::Guide;
using coseg::IoError;
using coseg::LabelFormat;
using coseg::Mesh;

namespace {

/// A closed tetrahedron: 4 faces.
Mesh tetrahedron(const std::string& name) {
  Eigen::MatrixXd V(4, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  Eigen::MatrixXi F(4, 3);
  F << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  return coseg::makeMesh(V, F, name + ".off");
}

class GuideFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("coseg-guide-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    meshes_ = {tetrahedron("a"), tetrahedron("b"), tetrahedron("c")};
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
    return p.string();
  }
  Guide read(const std::vector<std::string>& paths, std::optional<LabelFormat> format = std::nullopt) {
    return coseg::readGuide(paths, names_, meshes_, format);
  }
  /// The message of the IoError that reading `paths` throws ("" if none).
  std::string refusal(const std::vector<std::string>& paths, std::optional<LabelFormat> format = std::nullopt) {
    try {
      read(paths, format);
    } catch (const IoError& e) {
      return e.what();
    }
    return "";
  }

  fs::path dir_;
  std::vector<Mesh> meshes_;
  std::vector<std::string> names_ = {"a", "b", "c"};
};

TEST_F(GuideFiles, LabeledFilesShareOneVocabularyInShapeOrderAndLeaveAbsentFacesFree) {
  write("c_labels.txt", "seat\n1 2\nleg\n3\n");
  write("a_labels.txt", "leg\n1\nback\n2 4\n");
  const Guide g = read({dir_.string()});
  // a is read first (shape order), so leg = 0, back = 1, then seat = 2.
  EXPECT_EQ(g.partNames, (std::vector<std::string>{"leg", "back", "seat"}));
  EXPECT_EQ(g.labeledShapes(), 2);
  EXPECT_EQ(g.labels[0], (Eigen::VectorXi(4) << 0, 1, -1, 1).finished());
  EXPECT_EQ(g.labels[1].size(), 0);
  EXPECT_EQ(g.labels[2], (Eigen::VectorXi(4) << 2, 2, 0, -1).finished());
  EXPECT_NE(g.files[0].find("a_labels.txt"), std::string::npos);
}

TEST_F(GuideFiles, SegFormatsTellFreeFacesApart) {
  // PSB: 0-based, -1 free. COSEG gt/: 1-based, 0 free.
  Guide g = read({write("b.seg", "1\n-1\n0\n1\n")});
  EXPECT_EQ(g.labels[1], (Eigen::VectorXi(4) << 1, -1, 0, 1).finished());
  EXPECT_EQ(g.partNames, (std::vector<std::string>{"part0", "part1"}));
  g = read({write("gt/c.seg", "2\n0\n1\n1\n")});
  EXPECT_EQ(g.labels[2], (Eigen::VectorXi(4) << 1, -1, 0, 0).finished());
  // A .seg whose base cannot be told is refused, unless the format is given.
  const std::string ambiguous = write("a.seg", "1\n2\n2\n1\n");
  EXPECT_NE(refusal({ambiguous}).find("0-based or 1-based"), std::string::npos);
  EXPECT_EQ(read({ambiguous}, LabelFormat::Coseg).labels[0], (Eigen::VectorXi(4) << 0, 1, 1, 0).finished());
  // Read as 0-based, it numbers parts 1 and 2 and leaves part 0 without a face.
  EXPECT_NE(refusal({ambiguous}, LabelFormat::Psb).find("part 0 of 0..2 labels no face"), std::string::npos);
}

TEST_F(GuideFiles, BadFilesAreRefusedNamingTheFile) {
  struct Case {
    std::string file, text, says;
  };
  const std::vector<Case> cases = {
      {"a.seg", "0\n1\n0\n", "has 3 labels, the mesh has 4 faces"},
      {"a_labels.txt", "leg\n1 9\n", "face 9 out of range"},
      {"a.seg", "0\n-2\n1\n1\n", "label -2 below"},
      {"z_labels.txt", "leg\n1\n", "matches no input shape"},
      {"a_labels.txt", "", "empty label file"},
      {"a.seg", "", "empty label file"},
      {"a.seg", "-1\n-1\n-1\n-1\n", "labels no face"},
      {"a.seg", "0\n2\n2\n-1\n", "part 1 of 0..2 labels no face"},
  };
  for (const Case& c : cases) {
    fs::remove_all(dir_);
    const std::string path = write(c.file, c.text);
    const std::string message = refusal({path});
    EXPECT_NE(message.find(c.says), std::string::npos) << c.file << ": " << message;
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
}

TEST_F(GuideFiles, MissingPathsTwoFilesForAShapeAndMixedFormatsAreRefused) {
  EXPECT_NE(refusal({(dir_ / "nowhere").string()}).find("no such label file or folder"), std::string::npos);
  fs::create_directories(dir_ / "empty");
  EXPECT_NE(refusal({(dir_ / "empty").string()}).find("holds no label file"), std::string::npos);
  write("a_labels.txt", "leg\n1\n");
  write("a.seg", "0\n0\n0\n0\n");
  EXPECT_NE(refusal({dir_.string()}, LabelFormat::Labeled).find("a second label file for shape 'a'"), std::string::npos);
  fs::remove(dir_ / "a.seg");
  write("b.seg", "0\n0\n0\n0\n");
  EXPECT_NE(refusal({dir_.string()}).find("mix formats"), std::string::npos);
}

TEST(ClusterParts, EachClusterNamesThePartOfMostOfItsLabeledArea) {
  // Shape 0 labeled: faces 0-3 part 0, faces 4-5 part 1; shape 1 free.
  const std::vector<Eigen::VectorXi> fixed = {(Eigen::VectorXi(6) << 0, 0, 0, 0, 1, 1).finished(),
                                              Eigen::VectorXi::Constant(3, -1)};
  const std::vector<Eigen::VectorXi> clusters = {(Eigen::VectorXi(6) << 2, 2, 2, 0, 0, 0).finished(),
                                                 (Eigen::VectorXi(3) << 1, 1, 0).finished()};
  const std::vector<Eigen::VectorXd> area = {Eigen::VectorXd::Ones(6), Eigen::VectorXd::Ones(3)};
  const coseg::ClusterParts named = coseg::clusterParts(clusters, 3, fixed, area, 2);
  // Cluster 0 holds one face of part 0 and two of part 1; cluster 1 no labeled face.
  EXPECT_EQ(named.part, (std::vector<int>{1, -1, 0}));
  EXPECT_DOUBLE_EQ(named.agreement, 5.0 / 6.0);
}

}  // namespace
