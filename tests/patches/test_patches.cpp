// SPDX-License-Identifier: GPL-3.0-or-later
// Over-segmentation on procedural voxel shapes with planted parts: patches are
// connected, planted part boundaries lie on patch boundaries, every component
// gets a patch, the result is deterministic.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <vector>

#include "coseg/dual_graph.hpp"
#include "coseg/errors.hpp"
#include "coseg/patches.hpp"
#include "patches/voxel_shapes.hpp"

namespace {

using coseg::testing::meshVoxels;
using coseg::testing::PlantedMesh;
using coseg::testing::VoxelShape;

// Number of connected pieces of every patch (over dual edges).
std::vector<int> piecesPerPatch(const coseg::DualGraph& g, const coseg::OverSegmentation& s) {
  const int n = g.nodeCount();
  std::vector<int> seen(n, 0), pieces(s.patchCount, 0), stack;
  for (int r = 0; r < n; ++r) {
    if (seen[r]) continue;
    ++pieces[s.patchOfTriangle[r]];
    seen[r] = 1;
    stack.assign(1, r);
    while (!stack.empty()) {
      int t = stack.back();
      stack.pop_back();
      for (int k = g.offset[t]; k < g.offset[t + 1]; ++k) {
        int u = g.neighbor[k];
        if (!seen[u] && s.patchOfTriangle[u] == s.patchOfTriangle[t]) seen[u] = 1, stack.push_back(u);
      }
    }
  }
  return pieces;
}

// Share of the planted part-boundary length that lies on patch boundaries.
double boundaryRecall(const coseg::DualGraph& g, const Eigen::VectorXi& part, const coseg::OverSegmentation& s) {
  double total = 0, hit = 0;
  for (const auto& e : g.edges) {
    if (part[e.a] == part[e.b]) continue;
    total += e.length;
    if (s.patchOfTriangle[e.a] != s.patchOfTriangle[e.b]) hit += e.length;
  }
  return total > 0 ? hit / total : 1.0;
}

void expectValid(const coseg::DualGraph& g, const coseg::OverSegmentation& s) {
  ASSERT_EQ(s.patchOfTriangle.size(), g.nodeCount());
  ASSERT_GT(s.patchCount, 0);
  EXPECT_GE(s.patchOfTriangle.minCoeff(), 0);
  EXPECT_LT(s.patchOfTriangle.maxCoeff(), s.patchCount);
  std::vector<int> pieces = piecesPerPatch(g, s);
  for (int p = 0; p < s.patchCount; ++p) EXPECT_EQ(pieces[p], 1) << "patch " << p << " is not one connected piece";
}

// Three stacked boxes of shrinking width, parts 0 (bottom) to 2 (top).
PlantedMesh stackOfBoxes() {
  VoxelShape stack;
  stack.box(0, 0, 0, 8, 8, 3, 0);
  stack.box(2, 2, 3, 6, 6, 6, 1);
  stack.box(3, 3, 6, 5, 5, 10, 2);
  return meshVoxels(stack, 4);
}

TEST(OverSegment, TablePatchesAreConnectedAndCoverThePlantedBoundaries) {
  // 10x10x2 slab on four 1x1x5 legs, inset: legs meet the slab at concave creases.
  PlantedMesh t = meshVoxels(coseg::testing::table(10, 2, 5), 4);
  coseg::DualGraph g = coseg::buildDualGraph(t.mesh);
  for (int target : {10, 20, 30}) {
    coseg::OverSegmentationOptions o;
    o.patches = target;
    coseg::OverSegmentation s = coseg::overSegment(t.mesh, g, o);
    expectValid(g, s);
    EXPECT_GE(s.patchCount, target / 2) << "target " << target;
    EXPECT_LE(s.patchCount, 2 * target) << "target " << target;
    // Each leg is a small part (the slab takes most of the area): at least 90%
    // of the length of the leg-slab creases is a patch boundary.
    EXPECT_GE(boundaryRecall(g, t.part, s), 0.9) << "target " << target;
  }
}

TEST(OverSegment, StackOfBoxesBoundariesFollowCreases) {
  PlantedMesh m = stackOfBoxes();
  coseg::DualGraph g = coseg::buildDualGraph(m.mesh);
  coseg::OverSegmentationOptions o;
  o.patches = 20;
  coseg::OverSegmentation s = coseg::overSegment(m.mesh, g, o);
  expectValid(g, s);
  EXPECT_GE(boundaryRecall(g, m.part, s), 0.9);
}

TEST(OverSegment, FuzzyCutsDoNotLoseCreases) {
  PlantedMesh t = meshVoxels(coseg::testing::table(10, 2, 5), 4);
  coseg::DualGraph g = coseg::buildDualGraph(t.mesh);
  coseg::OverSegmentationOptions o;
  o.patches = 20;
  o.refineBoundaries = false;
  double before = boundaryRecall(g, t.part, coseg::overSegment(t.mesh, g, o));
  o.refineBoundaries = true;
  double after = boundaryRecall(g, t.part, coseg::overSegment(t.mesh, g, o));
  RecordProperty("recall_without_fuzzy", std::to_string(before));
  RecordProperty("recall_with_fuzzy", std::to_string(after));
  EXPECT_GE(after, before - 1e-9);
}

TEST(OverSegment, EveryComponentGetsAPatch) {
  VoxelShape two = coseg::testing::table(6, 1, 3);
  two.box(20, 0, 0, 22, 2, 2, 9);    // a separate cube
  two.box(30, 0, 0, 31, 1, 1, 10);   // and a tiny one
  PlantedMesh m = meshVoxels(two, 3);
  coseg::DualGraph g = coseg::buildDualGraph(m.mesh);
  ASSERT_EQ(g.componentCount, 3);
  for (int target : {1, 2, 12}) {
    coseg::OverSegmentationOptions o;
    o.patches = target;
    coseg::OverSegmentation s = coseg::overSegment(m.mesh, g, o);
    expectValid(g, s);
    // No patch spans two components, and each component has one.
    std::vector<int> compOfPatch(s.patchCount, -1);
    for (int t = 0; t < g.nodeCount(); ++t) {
      int& c = compOfPatch[s.patchOfTriangle[t]];
      if (c < 0) c = g.component[t];
      EXPECT_EQ(c, g.component[t]);
    }
    std::vector<int> patchesOfComp(3, 0);
    for (int c : compOfPatch) ++patchesOfComp[c];
    for (int c = 0; c < 3; ++c) EXPECT_GE(patchesOfComp[c], 1) << "component " << c;
    if (target <= 3) {
      EXPECT_EQ(s.patchCount, 3);
    }
  }
}

TEST(OverSegment, DeterministicForASeedAtAnyThreadCount) {
  PlantedMesh t = meshVoxels(coseg::testing::table(8, 1, 4), 4);
  coseg::DualGraph g = coseg::buildDualGraph(t.mesh);
  coseg::OverSegmentationOptions o;
  o.patches = 25;
  coseg::OverSegmentation a = coseg::overSegment(t.mesh, g, o);
  coseg::OverSegmentation b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    b = coseg::overSegment(t.mesh, g, o);
  }
  EXPECT_EQ(a.patchCount, b.patchCount);
  EXPECT_EQ(a.patchOfTriangle, b.patchOfTriangle);
}

TEST(OverSegment, DegenerateTrianglesJoinANeighbouringPatch) {
  PlantedMesh t = meshVoxels(coseg::testing::table(6, 1, 3), 3);
  Eigen::MatrixXi F(t.mesh.F.rows() + 1, 3);
  F << t.mesh.F, Eigen::RowVector3i(t.mesh.F(0, 0), t.mesh.F(0, 1), t.mesh.F(0, 0));  // zero area
  coseg::Mesh mesh = coseg::makeMesh(t.mesh.V, F, "table+degenerate");
  coseg::DualGraph g = coseg::buildDualGraph(mesh);
  coseg::OverSegmentationOptions o;
  o.patches = 10;
  coseg::OverSegmentation s = coseg::overSegment(mesh, g, o);
  const int last = mesh.triangleCount() - 1;
  ASSERT_EQ(s.patchOfTriangle.size(), mesh.triangleCount());
  // It shares vertices with triangle 0 (and others): it must take an existing
  // patch, not open one of its own.
  int sameElsewhere = 0;
  for (int k = 0; k < last; ++k) sameElsewhere += s.patchOfTriangle[k] == s.patchOfTriangle[last];
  EXPECT_GT(sameElsewhere, 0);
}

TEST(OverSegment, RejectsAMismatchedGraph) {
  PlantedMesh a = meshVoxels(coseg::testing::table(6, 1, 3), 2);
  PlantedMesh b = meshVoxels(coseg::testing::table(6, 1, 3), 3);
  coseg::DualGraph g = coseg::buildDualGraph(b.mesh);
  EXPECT_THROW(coseg::overSegment(a.mesh, g, {}), coseg::InvalidInput);
  coseg::OverSegmentationOptions bad;
  bad.patches = 0;
  EXPECT_THROW(coseg::overSegment(b.mesh, g, bad), coseg::InvalidInput);
}

TEST(PatchBoundaries, StackOfBoxesPartsMeetAtTwoCreases) {
  // Three stacked boxes, the planted parts as patches: parts 0-1 and 1-2
  // touch, 0-2 do not; each boundary's length is that of the planted
  // crease, and a concave crease is less smooth than the parts' insides.
  PlantedMesh m = stackOfBoxes();
  coseg::DualGraph g = coseg::buildDualGraph(m.mesh);
  coseg::OverSegmentation parts;
  parts.patchOfTriangle = m.part;
  parts.patchCount = m.part.maxCoeff() + 1;
  ASSERT_EQ(parts.patchCount, 3);
  const Eigen::VectorXd w = coseg::dualEdgeAffinity(g);
  const std::vector<coseg::PatchBoundary> b = coseg::patchBoundaries(g, parts, w);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b[0].p, 0);
  EXPECT_EQ(b[0].q, 1);
  EXPECT_EQ(b[1].p, 1);
  EXPECT_EQ(b[1].q, 2);
  double crease01 = 0, insideAffinity = 0, insideLength = 0;
  for (std::size_t e = 0; e < g.edges.size(); ++e) {
    const int pa = m.part[g.edges[e].a], pb = m.part[g.edges[e].b];
    if (std::min(pa, pb) == 0 && std::max(pa, pb) == 1) crease01 += g.edges[e].length;
    if (pa == pb) insideAffinity += w[static_cast<Eigen::Index>(e)], insideLength += g.edges[e].length;
  }
  EXPECT_NEAR(b[0].length, crease01, 1e-9 * crease01);
  for (const auto& x : b) EXPECT_LT(x.smoothness(), insideAffinity / insideLength);
  coseg::OverSegmentation wrong = parts;
  wrong.patchOfTriangle.conservativeResize(parts.patchOfTriangle.size() - 1);
  EXPECT_THROW(coseg::patchBoundaries(g, wrong, w), coseg::InvalidInput);
}

}  // namespace
