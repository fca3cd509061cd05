// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include <array>
#include <fstream>
#include <map>
#include <sstream>

#include "coseg/errors.hpp"
#include "coseg/labels.hpp"
#include "common/test_data.hpp"

using namespace coseg;
namespace fs = std::filesystem;

namespace {
void writeText(const fs::path& p, const std::string& s) { std::ofstream(p) << s; }
}

TEST(Labels, ReadsAllThreeFormats) {
  const fs::path dir = coseg::testing::tempDir("labels");
  writeText(dir / "1_labels.txt", "head\n2 3\nbody\n1 4 5\n");
  FaceLabels l = readLabels((dir / "1_labels.txt").string(), LabelFormat::Labeled, 5);
  EXPECT_EQ(l.label, (Eigen::VectorXi(5) << 1, 0, 0, 1, 1).finished());
  EXPECT_EQ(l.partNames, (std::vector<std::string>{"head", "body"}));
  writeText(dir / "1_0.seg", "0\n2\n2\n1\n");
  EXPECT_EQ(readLabels((dir / "1_0.seg").string(), LabelFormat::Psb, 4).label, (Eigen::VectorXi(4) << 0, 2, 2, 1).finished());
  writeText(dir / "c.seg", "1\n3\n3\n2\n");
  EXPECT_EQ(readLabels((dir / "c.seg").string(), LabelFormat::Coseg, 4).label, (Eigen::VectorXi(4) << 0, 2, 2, 1).finished());
  EXPECT_EQ(detectLabelFormat((dir / "1_labels.txt").string()), LabelFormat::Labeled);
  EXPECT_EQ(detectLabelFormat((dir / "1_0.seg").string()), LabelFormat::Psb);
  EXPECT_EQ(detectLabelFormat((dir / "c.seg").string()), LabelFormat::Coseg);
}

TEST(Labels, VocabularyGivesTheSamePartTheSameLabel) {
  const fs::path dir = coseg::testing::tempDir("vocab");
  writeText(dir / "1_labels.txt", "head\n1\nbody\n2\n");
  writeText(dir / "2_labels.txt", "body\n1\nhead\n2\n");
  std::vector<std::string> vocab;
  auto a = readLabeledWithVocabulary((dir / "1_labels.txt").string(), 2, vocab);
  auto b = readLabeledWithVocabulary((dir / "2_labels.txt").string(), 2, vocab);
  EXPECT_EQ(a.label, (Eigen::VectorXi(2) << 0, 1).finished());
  EXPECT_EQ(b.label, (Eigen::VectorXi(2) << 1, 0).finished());
}

TEST(Labels, SegRoundTripAndErrors) {
  const fs::path dir = coseg::testing::tempDir("segrt");
  Eigen::VectorXi l(6);
  l << 0, 5, 2, 2, 11, 0;
  writeSeg((dir / "x.seg").string(), l);
  EXPECT_EQ(readLabels((dir / "x.seg").string(), LabelFormat::Psb, 6).label, l);
  EXPECT_THROW(readLabels((dir / "x.seg").string(), LabelFormat::Psb, 7), IoError);
  writeText(dir / "bad.seg", "0\nx\n");
  EXPECT_THROW(readLabels((dir / "bad.seg").string(), LabelFormat::Psb, 2), IoError);
  writeText(dir / "2_labels.txt", "head\n1 9\n");
  EXPECT_THROW(readLabels((dir / "2_labels.txt").string(), LabelFormat::Labeled, 3), IoError);
  writeText(dir / "3_labels.txt", "head\n1\nbody\n1\n");
  EXPECT_THROW(readLabels((dir / "3_labels.txt").string(), LabelFormat::Labeled, 3), IoError);
  EXPECT_THROW(readLabels((dir / "none.seg").string(), LabelFormat::Psb, 3), IoError);
}

TEST(Labels, ClusterSharesAverageEachShapesAreaFractions) {
  // Two unit squares of two triangles each, the second scaled by 10: each
  // shape counts the same whatever its size.
  Eigen::MatrixXd V(4, 3);
  V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
  Eigen::MatrixXi F(2, 3);
  F << 0, 1, 2, 0, 2, 3;
  const std::vector<Mesh> meshes = {makeMesh(V, F, "a"), makeMesh(10 * V, F, "b")};
  const std::vector<Eigen::VectorXi> labels = {(Eigen::VectorXi(2) << 0, 2).finished(),
                                               (Eigen::VectorXi(2) << 2, -1).finished()};
  const std::vector<double> s = clusterAreaShares(meshes, labels, 4);
  ASSERT_EQ(s.size(), 4u);
  EXPECT_NEAR(s[0], 0.25, 1e-12);  // half of shape a
  EXPECT_NEAR(s[1], 0.0, 1e-12);
  EXPECT_NEAR(s[2], 0.5, 1e-12);   // half of a, half of b
  EXPECT_NEAR(s[3], 0.0, 1e-12);   // -1 counts for no cluster
  EXPECT_EQ(vanishedClusters(s), (std::vector<int>{1, 3}));
  EXPECT_EQ(vanishedClusters(s, 0.3), (std::vector<int>{0, 1, 3}));
  EXPECT_EQ(vanishedClusters({1e-4, 2e-3}), std::vector<int>{0});  // below 0.1% of the area
  EXPECT_THROW(clusterAreaShares(meshes, {labels[0]}, 4), InvalidInput);
  EXPECT_THROW(clusterAreaShares(meshes, {labels[0], Eigen::VectorXi::Zero(3)}, 4), InvalidInput);
}

TEST(Labels, PaletteIsFixedAndDistinct) {
  for (int a = 0; a < 12; ++a)
    for (int b = a + 1; b < 12; ++b) EXPECT_NE(labelColor(a), labelColor(b));
  EXPECT_EQ(labelColor(3), labelColor(3));
  EXPECT_EQ(labelColor(-1), (std::array<unsigned char, 3>{128, 128, 128}));
}

TEST(Labels, LabeledPlyHasOneColourPerLabel) {
  Eigen::MatrixXd V(4, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  Eigen::MatrixXi F(4, 3);
  F << 0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2;
  const Mesh m = makeMesh(V, F, "tet");
  const fs::path dir = coseg::testing::tempDir("ply");
  writeLabeledPly((dir / "t.ply").string(), m, (Eigen::VectorXi(4) << 0, 1, 1, 3).finished());
  const Mesh back = loadMesh((dir / "t.ply").string());
  EXPECT_EQ(back.triangleCount(), 4);
  std::ifstream in(dir / "t.ply", std::ios::binary);
  std::string s((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(s.find("property uchar red"), std::string::npos);
  // The last face's colour bytes are label 3's.
  const auto c = labelColor(3);
  EXPECT_EQ(static_cast<unsigned char>(s[s.size() - 3]), c[0]);
  EXPECT_EQ(static_cast<unsigned char>(s[s.size() - 1]), c[2]);
}

TEST(Labels, LabeledObjGivesEachTriangleItsPartsMaterial) {
  const fs::path dir = coseg::testing::tempDir("obj");
  // A quad (input face 0, two triangles) and a triangle (input face 1).
  writeText(dir / "in.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nf 1 2 3 4\nf 2 5 3\n");
  const Mesh m = loadMesh((dir / "in.obj").string());
  ASSERT_EQ(m.triangleCount(), 3);
  writeLabeledObj((dir / "parts.obj").string(), m, (Eigen::VectorXi(2) << 4, -1).finished());
  // The geometry reads back as the same triangles.
  const Mesh back = loadMesh((dir / "parts.obj").string());
  EXPECT_EQ(back.V, m.V);
  EXPECT_EQ(back.F, m.F);
  // Materials: which one each face line is under, and each one's colour.
  std::ifstream obj(dir / "parts.obj");
  std::vector<std::string> faceMaterial;
  std::string line, current, mtllib;
  while (std::getline(obj, line)) {
    if (line.rfind("mtllib ", 0) == 0) mtllib = line.substr(7);
    if (line.rfind("usemtl ", 0) == 0) current = line.substr(7);
    if (line.rfind("f ", 0) == 0) faceMaterial.push_back(current);
  }
  EXPECT_EQ(mtllib, "parts.mtl");
  EXPECT_EQ(faceMaterial, (std::vector<std::string>{"part4", "part4", "unlabeled"}));
  std::ifstream mtl(dir / "parts.mtl");
  std::map<std::string, std::array<double, 3>> kd;
  for (std::string name; std::getline(mtl, line);) {
    std::istringstream words(line);
    std::string key;
    words >> key;
    if (key == "newmtl") words >> name;
    if (key == "Kd") words >> kd[name][0] >> kd[name][1] >> kd[name][2];
  }
  ASSERT_EQ(kd.size(), 2u) << "one material per label present";
  for (const auto& [name, label] : std::vector<std::pair<std::string, int>>{{"part4", 4}, {"unlabeled", -1}})
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(kd[name][c] * 255, labelColor(label)[c], 1e-9) << name;
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 3) << "in.obj, parts.obj, parts.mtl and no temporary file";
  EXPECT_THROW(writeLabeledObj((dir / "x.obj").string(), m, Eigen::VectorXi::Zero(3)), InvalidInput);
}

TEST(Labels, HumanSegmentationsInNumericOrderAndErrorsNameTheFile) {
  const fs::path dir = coseg::testing::tempDir("human_segs");
  fs::create_directories(dir / "7");
  writeText(dir / "7" / "7_0.seg", "0\n0\n1\n");
  writeText(dir / "7" / "7_2.seg", "0\n1\n1\n");
  writeText(dir / "7" / "7_10.seg", "1\n0\n0\n");
  writeText(dir / "7" / "7_x.seg", "not a segmentation\n");  // not <id>_<n>.seg: ignored
  writeText(dir / "7" / "notes.txt", "ignored\n");
  const std::vector<Eigen::VectorXi> h = readHumanSegmentations(dir.string(), "7", 3);
  ASSERT_EQ(h.size(), 3u);
  EXPECT_EQ(h[0], (Eigen::VectorXi(3) << 0, 0, 1).finished());
  EXPECT_EQ(h[1], (Eigen::VectorXi(3) << 0, 1, 1).finished());
  EXPECT_EQ(h[2], (Eigen::VectorXi(3) << 1, 0, 0).finished());
  const auto message = [&](const std::string& id, int faces) {
    try {
      readHumanSegmentations(dir.string(), id, faces);
    } catch (const IoError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  // A wrong length names the file; so does a shape without a folder or files.
  EXPECT_NE(message("7", 4).find((dir / "7" / "7_0.seg").string() + ": has 3 labels, the mesh has 4 faces"),
            std::string::npos)
      << message("7", 4);
  EXPECT_NE(message("8", 3).find((dir / "8" / "8_<n>.seg").string()), std::string::npos) << message("8", 3);
  fs::create_directories(dir / "9");
  EXPECT_NE(message("9", 3).find("no human segmentation of shape '9'"), std::string::npos) << message("9", 3);
}

TEST(Labels, ConnectedPiecesSplitDisconnectedLabelsOfInputFaces) {
  // Four quads in a row (8 triangles, 4 input faces), and a fifth quad apart.
  const fs::path dir = coseg::testing::tempDir("pieces");
  writeText(dir / "quads.off",
            "OFF\n14 5 0\n0 0 0\n1 0 0\n2 0 0\n3 0 0\n4 0 0\n0 1 0\n1 1 0\n2 1 0\n3 1 0\n4 1 0\n"
            "9 0 0\n10 0 0\n10 1 0\n9 1 0\n"
            "4 0 1 6 5\n4 1 2 7 6\n4 2 3 8 7\n4 3 4 9 8\n4 10 11 12 13\n");
  const Mesh m = loadMesh((dir / "quads.off").string());
  ASSERT_EQ(m.triangleCount(), 10);
  const DualGraph g = buildDualGraph(m);
  // Label 0 on faces 0, 2 and 4 (three pieces: not adjacent, and face 4 on
  // its own component), label 5 on faces 1 and 3 (two pieces).
  EXPECT_EQ(connectedPieces(m, g, (Eigen::VectorXi(5) << 0, 5, 0, 5, 0).finished()),
            (Eigen::VectorXi(5) << 0, 1, 2, 3, 4).finished());
  // Adjacent faces with one label stay one piece; numbered in face order.
  EXPECT_EQ(connectedPieces(m, g, (Eigen::VectorXi(5) << 3, 3, -1, -1, 3).finished()),
            (Eigen::VectorXi(5) << 0, 0, 1, 1, 2).finished());
  EXPECT_THROW(connectedPieces(m, g, Eigen::VectorXi::Zero(4)), InvalidInput);
}
