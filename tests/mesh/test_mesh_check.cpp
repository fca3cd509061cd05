// SPDX-License-Identifier: GPL-3.0-or-later
// What loading does to every mesh: unreferenced vertices go, the mesh moves
// into the unit frame (and is written back in the file's units), and the
// defects it keeps are counted (docs/mesh.md, "Defects").
#include <gtest/gtest.h>

#include <fstream>

#include "common/test_data.hpp"
#include "coseg/dual_graph.hpp"
#include "coseg/errors.hpp"
#include "coseg/mesh.hpp"

using namespace coseg;
namespace fs = std::filesystem;

namespace {

// A tetrahedron: closed, manifold, one component.
Mesh tetrahedron(double scale = 1, double shift = 0) {
  Eigen::MatrixXd V(4, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  V = V * scale;
  V.array() += shift;
  Eigen::MatrixXi F(4, 3);
  F << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  Mesh m = makeMesh(V, F, "tetrahedron");
  cleanMesh(m);
  return m;
}

}  // namespace

TEST(MeshCheck, MeshesAreInTheUnitFrameAndWrittenInTheirOwnUnits) {
  for (double scale : {1e-20, 1.0, 3e7, 1e300}) {
    const Mesh m = tetrahedron(scale, 5 * scale);
    EXPECT_DOUBLE_EQ(m.V.cwiseAbs().maxCoeff(), 1.0) << scale;
    EXPECT_NEAR(m.unit, scale / 2, 1e-12 * scale);
    const Eigen::MatrixXd P = filePositions(m);
    EXPECT_NEAR(P(1, 0), 6 * scale, 1e-12 * scale);
    EXPECT_NEAR(P(3, 2), 6 * scale, 1e-12 * scale);
  }
  const fs::path dir = coseg::testing::tempDir("mesh_check_units");
  const Mesh m = tetrahedron(1e6, 2e6);
  saveMesh(m, (dir / "t.obj").string(), MeshFormat::Obj);
  std::ifstream in(dir / "t.obj");
  std::string v;
  double x, y, z;
  in >> v >> x >> y >> z >> v >> x;
  EXPECT_DOUBLE_EQ(x, 3e6) << "written in the file's units";
  const Mesh back = loadMesh((dir / "t.obj").string());
  EXPECT_TRUE(back.V.isApprox(m.V, 1e-12));
}

TEST(MeshCheck, ACleanClosedMeshHasNoDefects) {
  const Mesh m = tetrahedron();
  EXPECT_EQ(m.defects.components, 1);
  EXPECT_EQ(describeDefects(m.defects), "");
}

TEST(MeshCheck, UnreferencedVerticesAreRemovedAndFaceOrderKept) {
  Eigen::MatrixXd V(6, 3);
  V << 9, 9, 9, 0, 0, 0, 1, 0, 0, 0, 1, 0, -9, 4, 4, 0, 0, 1;
  Eigen::MatrixXi F(4, 3);
  F << 1, 3, 2, 1, 2, 5, 1, 5, 3, 2, 3, 5;
  Mesh m = makeMesh(V, F, "stray");
  cleanMesh(m);
  EXPECT_EQ(m.vertexCount(), 4);
  EXPECT_EQ(m.defects.unreferencedVertices, 2);
  EXPECT_EQ(m.F(0, 0), 0);
  EXPECT_EQ(m.F(1, 2), 3);
  EXPECT_DOUBLE_EQ(filePositions(m)(3, 2), 1.0) << "the bounding box is of the referenced vertices";
  EXPECT_EQ(describeDefects(m.defects), "2 unreferenced vertices (removed)");
}

TEST(MeshCheck, KeptDefectsAreCounted) {
  // Two tetrahedra touching at vertex 3, one of them open, a duplicate face,
  // a zero-area face and a fin on the edge 0-1.
  Eigen::MatrixXd V(8, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 2, 0, 1, 2, 0, 0, 2, 0.5, -1, 0;
  Eigen::MatrixXi F(9, 3);
  F << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3,  // closed
      3, 4, 5, 3, 5, 6,                     // open, touching at 3
      1, 2, 3,                              // duplicate
      0, 0, 1,                              // repeated corner
      0, 1, 7;                              // fin: edge 0-1 has 3 faces
  Mesh m = makeMesh(V, F, "defects");
  cleanMesh(m);
  const MeshDefects& d = m.defects;
  EXPECT_EQ(d.duplicateFaces, 1);
  EXPECT_EQ(d.degenerateFaces, 1);
  // 0-1 (the fin and the repeated corner), and the three edges of the
  // duplicate face, each now in 3 faces.
  EXPECT_EQ(d.nonManifoldEdges, 4);
  EXPECT_EQ(d.nonManifoldVertices, 1) << "vertex 3 joins two fans";
  EXPECT_EQ(d.components, 2);
  EXPECT_EQ(d.boundaryEdges, 6) << "4 around the open pair, 2 of the fin";
  EXPECT_NE(describeDefects(d).find("non-manifold vertex"), std::string::npos);
}

// Thousands of faces on one edge: the dual graph links each to the next
// rather than every pair.
TEST(MeshCheck, ManyFacesOnOneEdgeCostLinearDualEdges) {
  const int n = 4000;
  Eigen::MatrixXd V(n + 2, 3);
  V.row(0) << 0, 0, -1;
  V.row(1) << 0, 0, 1;
  Eigen::MatrixXi F(n, 3);
  for (int i = 0; i < n; ++i) {
    V.row(i + 2) << std::cos(2 * M_PI * i / n), std::sin(2 * M_PI * i / n), 0;
    F.row(i) << 0, 1, i + 2;
  }
  Mesh m = makeMesh(V, F, "book");
  cleanMesh(m);
  EXPECT_EQ(m.defects.nonManifoldEdges, 1);
  EXPECT_EQ(m.defects.components, 1);
  const DualGraph g = buildDualGraph(m);
  EXPECT_EQ(g.edges.size(), static_cast<size_t>(n - 1));
  EXPECT_EQ(g.component.maxCoeff(), 0);
}

TEST(MeshCheck, ADeclaredCountTheFileCannotHoldIsRefused) {
  const fs::path dir = coseg::testing::tempDir("mesh_check_counts");
  std::ofstream(dir / "a.off") << "OFF\n150000000 1 0\n0 0 0\n";
  std::ofstream(dir / "b.ply") << "ply\nformat binary_little_endian 1.0\nelement vertex 300000000\nproperty float x\n"
                                   "property float y\nproperty float z\nend_header\n";
  std::ofstream(dir / "c.ply") << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                   "property float z\nelement face 90000000\nproperty list uchar int vertex_indices\n"
                                   "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  for (const char* name : {"a.off", "b.ply", "c.ply"}) {
    try {
      loadMesh((dir / name).string());
      ADD_FAILURE() << name << " loaded";
    } catch (const IoError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bytes can hold"), std::string::npos) << e.what();
    }
  }
}
