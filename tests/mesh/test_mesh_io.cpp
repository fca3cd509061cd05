// SPDX-License-Identifier: GPL-3.0-or-later
// Mesh loading and saving: round trips in every format, polygons, soups, and
// every kind of bad input giving an IoError that names the file.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <random>

#include "coseg/errors.hpp"
#include "coseg/mesh.hpp"
#include "common/test_data.hpp"

using namespace coseg;
namespace fs = std::filesystem;

namespace {

Mesh unitCube() {
  Eigen::MatrixXd V(8, 3);
  V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1;
  Eigen::MatrixXi F(12, 3);
  F << 0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4, 1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7;
  return makeMesh(V, F, "cube");
}

void writeText(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary);
  out << s;
}

void expectLoadError(const fs::path& p, const std::string& fragment) {
  try {
    loadMesh(p.string());
    FAIL() << "expected an IoError for " << p;
  } catch (const IoError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(p.string()), std::string::npos) << "message does not name the file: " << msg;
    EXPECT_NE(msg.find(fragment), std::string::npos) << "message '" << msg << "' lacks '" << fragment << "'";
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "message is not one line";
  }
}

}  // namespace

class RoundTrip : public ::testing::TestWithParam<std::pair<MeshFormat, const char*>> {};

TEST_P(RoundTrip, KeepsGeometryAndFaceOrder) {
  const auto [format, ext] = GetParam();
  const Mesh cube = unitCube();
  // One folder per format: ASCII and binary PLY (and STL) share an extension
  // and run concurrently under ctest -j.
  const fs::path dir = coseg::testing::tempDir("roundtrip-" + std::to_string(static_cast<int>(format)) + ext);
  const fs::path file = dir / (std::string("cube") + ext);
  saveMesh(cube, file.string(), format);
  const Mesh back = loadMesh(file.string());
  ASSERT_EQ(back.triangleCount(), 12);
  ASSERT_EQ(back.inputFaceCount, 12);
  // STL is a soup: the merge must find the 8 corners again.
  ASSERT_EQ(back.vertexCount(), 8);
  for (int t = 0; t < 12; ++t)
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR((filePositions(back).row(back.F(t, c)) - cube.V.row(cube.F(t, c))).norm(), 0.0, 1e-6) << "triangle " << t;
}

INSTANTIATE_TEST_SUITE_P(AllFormats, RoundTrip,
                         ::testing::Values(std::make_pair(MeshFormat::Off, ".off"), std::make_pair(MeshFormat::Obj, ".obj"),
                                           std::make_pair(MeshFormat::PlyAscii, ".ply"),
                                           std::make_pair(MeshFormat::PlyBinary, ".ply"),
                                           std::make_pair(MeshFormat::StlAscii, ".stl"),
                                           std::make_pair(MeshFormat::StlBinary, ".stl")));

TEST(MeshIo, PolygonalObjIsTriangulatedAndRemembersInputFaces) {
  const fs::path dir = coseg::testing::tempDir("polyobj");
  // A quad, a pentagon and a triangle; a texture index and a negative index.
  writeText(dir / "poly.obj",
            "# polygons\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\nv 3 0.5 0\nvt 0 0\n"
            "f 1/1 2/1 3/1 4/1\nf 2 5 6 -5\nf 5 7 6\n");
  const Mesh m = loadMesh((dir / "poly.obj").string());
  EXPECT_EQ(m.inputFaceCount, 3);
  EXPECT_EQ(m.triangleCount(), 2 + 2 + 1);
  EXPECT_EQ(m.inputFace[0], 0);
  EXPECT_EQ(m.inputFace[1], 0);
  EXPECT_EQ(m.inputFace[2], 1);
  EXPECT_EQ(m.inputFace[4], 2);
  // Per-triangle labels map back to one label per input face.
  Eigen::VectorXi tri(5);
  tri << 7, 7, 3, 3, 9;
  const Eigen::VectorXi face = toInputFaces(m, tri);
  ASSERT_EQ(face.size(), 3);
  EXPECT_EQ(face[0], 7);
  EXPECT_EQ(face[1], 3);
  EXPECT_EQ(face[2], 9);
  EXPECT_EQ(toTriangles(m, face), tri);
}

TEST(MeshIo, OffPolygonsAndCommentsAndDegenerateFacesKeepTheirPlace) {
  const fs::path dir = coseg::testing::tempDir("offpoly");
  writeText(dir / "q.off", "OFF\n# comment\n5 3 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 0.5 0\n4 0 1 2 3\n3 0 0 1\n3 0 1 2\n");
  const Mesh m = loadMesh((dir / "q.off").string());
  EXPECT_EQ(m.inputFaceCount, 3);
  EXPECT_EQ(m.triangleCount(), 4);
  EXPECT_EQ(triangleAreas(m)[2], 0.0);  // the degenerate face is still there
}

TEST(MeshIo, AsciiPlyWithExtraPropertiesAndElements) {
  const fs::path dir = coseg::testing::tempDir("plyextra");
  writeText(dir / "x.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float nx\nproperty float y\n"
            "property float z\nelement face 1\nproperty uchar flags\nproperty list uchar int vertex_indices\n"
            "element edge 1\nproperty int a\nproperty int b\nend_header\n0 9 0 0\n1 9 0 0\n0 9 1 0\n5 3 0 1 2\n0 1\n");
  const Mesh m = loadMesh((dir / "x.ply").string());
  ASSERT_EQ(m.triangleCount(), 1);
  EXPECT_DOUBLE_EQ(m.V(1, 0), 1.0);
  EXPECT_DOUBLE_EQ(m.V(2, 1), 1.0);
}

TEST(MeshIo, BadInputGivesOneLineErrorsNamingTheFile) {
  const fs::path dir = coseg::testing::tempDir("badinput");
  writeText(dir / "truncated.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n");
  expectLoadError(dir / "truncated.off", "truncated");
  writeText(dir / "fewfaces.off", "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  expectLoadError(dir / "fewfaces.off", "expected 2 faces");
  writeText(dir / "range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
  expectLoadError(dir / "range.off", "refers to vertex 7");
  writeText(dir / "nan.off", "OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n");
  expectLoadError(dir / "nan.off", "non-finite");
  writeText(dir / "inf.obj", "v 0 0 0\nv inf 0 0\nv 0 1 0\nf 1 2 3\n");
  expectLoadError(dir / "inf.obj", "non-finite");
  writeText(dir / "empty.off", "OFF\n0 0 0\n");
  expectLoadError(dir / "empty.off", "empty mesh");
  writeText(dir / "empty.obj", "# nothing\n");
  expectLoadError(dir / "empty.obj", "empty mesh");
  writeText(dir / "zero.stl", "");
  expectLoadError(dir / "zero.stl", "empty file");
  writeText(dir / "objrange.obj", "v 0 0 0\nf 1 2 3\n");
  expectLoadError(dir / "objrange.obj", "refers to vertex 2");
  writeText(dir / "trunc.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                               "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\x01\x02");
  expectLoadError(dir / "trunc.ply", "truncated");
  writeText(dir / "mesh.xyz", "1 2 3\n");
  expectLoadError(dir / "mesh.xyz", "unknown mesh extension");
  expectLoadError(dir / "does-not-exist.off", "no such file");
  fs::create_directories(dir / "folder.off");
  expectLoadError(dir / "folder.off", "folder");
  // Random bytes with each mesh extension.
  std::mt19937 rng(7);
  std::string junk(4096, '\0');
  for (char& c : junk) c = static_cast<char>(rng() & 0xff);
  for (const char* ext : {".off", ".obj", ".ply", ".stl"}) {
    const fs::path p = dir / (std::string("random") + ext);
    writeText(p, junk);
    EXPECT_THROW(loadMesh(p.string()), IoError) << ext;
    try { loadMesh(p.string()); } catch (const IoError& e) {
      EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos);
    }
  }
}

TEST(MeshIo, UnreadableFileIsAnError) {
  if (::geteuid() == 0) GTEST_SKIP() << "root can read files without read permission";
  const fs::path dir = coseg::testing::tempDir("unreadable");
  writeText(dir / "locked.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  fs::permissions(dir / "locked.off", fs::perms::none);
  expectLoadError(dir / "locked.off", "cannot open");
}

TEST(MeshIo, MakeMeshValidates) {
  Eigen::MatrixXd V(3, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  Eigen::MatrixXi F(1, 3);
  F << 0, 1, 3;
  EXPECT_THROW(makeMesh(V, F, "bad"), InvalidInput);
  EXPECT_THROW(makeMesh(V, Eigen::MatrixXi(0, 3), "bad"), InvalidInput);
  V(1, 1) = std::numeric_limits<double>::quiet_NaN();
  F << 0, 1, 2;
  EXPECT_THROW(makeMesh(V, F, "bad"), InvalidInput);
}

TEST(MeshIo, AtomicWriteLeavesNoTemporaryFiles) {
  const fs::path dir = coseg::testing::tempDir("atomic");
  writeFileAtomically((dir / "a.txt").string(), "hello");
  int files = 0;
  for (auto& e : fs::directory_iterator(dir)) { (void)e; ++files; }
  EXPECT_EQ(files, 1);
  EXPECT_THROW(writeFileAtomically((dir / "no-such-folder" / "a.txt").string(), "x"), IoError);
}
