// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include <string>

#include "coseg/dual_graph.hpp"
#include "coseg/errors.hpp"
#include "coseg/mesh.hpp"
#include "coseg/spread.hpp"

using namespace coseg;

TEST(Spread, OwnersBalanceFacesNotShapeCounts) {
  // One large shape and four small ones: the large one alone on a rank.
  const std::vector<int> owner = shapeOwners({100, 10, 10, 10, 10}, 2);
  EXPECT_EQ(owner, (std::vector<int>{0, 1, 1, 1, 1}));
  EXPECT_EQ(itemOwners(5, 2), (std::vector<int>{0, 1, 0, 1, 0}));
  EXPECT_THROW(shapeOwners({1}, 0), InvalidInput);
}

TEST(Spread, VarintsAndRunsReadBackWhatWasPut) {
  std::string out;
  for (std::uint64_t v : {0ULL, 1ULL, 127ULL, 128ULL, 300ULL, ~0ULL}) bytes::putVarint(out, v);
  Eigen::VectorXi labels(9);
  labels << 3, 3, 3, -1, 0, 0, 7, 7, 100000;
  bytes::putRuns(out, labels);
  bytes::putRuns(out, Eigen::VectorXi());
  bytes::Reader in(out);
  for (std::uint64_t v : {0ULL, 1ULL, 127ULL, 128ULL, 300ULL, ~0ULL}) EXPECT_EQ(in.getVarint(), v);
  EXPECT_EQ(in.getRuns(), labels);
  EXPECT_EQ(in.getRuns().size(), 0);
  EXPECT_THROW(in.getVarint(), InvalidInput);
}

TEST(Spread, RunsOfOneLabelTakeAFewBytes) {
  std::string out;
  bytes::putRuns(out, Eigen::VectorXi::Constant(5000, 2));
  EXPECT_LE(out.size(), 5u);
}

TEST(Spread, ARunPastTheEndIsRefused) {
  std::string out;
  bytes::putVarint(out, 3);  // three values
  bytes::putVarint(out, 2);  // value 1 (zigzag)
  bytes::putVarint(out, 4);  // a run of four
  bytes::Reader in(out);
  EXPECT_THROW(in.getRuns(), InvalidInput);
}

TEST(Spread, AHollowMeshKeepsItsCountsAndRefusesGeometry) {
  Eigen::MatrixXd V(4, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  Eigen::MatrixXi F(4, 3);
  F << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  const Mesh mesh = makeMesh(V, F, "tet.off");
  const Mesh hollow = hollowMesh(mesh);
  EXPECT_TRUE(hasGeometry(mesh));
  EXPECT_FALSE(hasGeometry(hollow));
  EXPECT_EQ(hollow.triangleCount(), 4);
  EXPECT_EQ(hollow.vertexCount(), 4);
  EXPECT_EQ(hollow.inputFaceCount, 4);
  EXPECT_EQ(hollow.source, "tet.off");
  // Labels still map to input faces; what reads positions refuses it.
  const Eigen::VectorXi labels = Eigen::VectorXi::LinSpaced(4, 0, 3);
  EXPECT_EQ(toInputFaces(hollow, labels), toInputFaces(mesh, labels));
  try {
    triangleAreas(hollow);
    FAIL() << "a hollow mesh has no areas";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("tet.off"), std::string::npos);
  }
  EXPECT_THROW(buildDualGraph(hollow), InvalidInput);
}
