// SPDX-License-Identifier: GPL-3.0-or-later
// Synthetic families: every member a closed, connected, genus-0, outward
// manifold with all its parts, deterministic from the seed, with part
// boundaries on concave creases, and written files that read back exactly.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <map>
#include <numeric>
#include <set>

#include "coseg/errors.hpp"
#include "coseg/labels.hpp"
#include "coseg/synthetic.hpp"
#include "common/test_data.hpp"

namespace coseg {
namespace {

struct TopologyReport {
  bool closed = true;             // every directed edge has its reverse
  bool edgeManifold = true;       // no directed edge twice (=> consistent orientation)
  bool vertexManifold = true;     // the triangles around each vertex form one fan
  bool allVerticesUsed = true;
  int components = 0;
  int eulerCharacteristic = 0;
  double signedVolume = 0;
  double minArea = 0;
};

TopologyReport inspect(const Mesh& mesh) {
  TopologyReport r;
  const int nv = mesh.vertexCount(), nf = mesh.triangleCount();
  std::map<std::pair<int, int>, int> directed;
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) ++directed[{mesh.F(f, k), mesh.F(f, (k + 1) % 3)}];
  for (const auto& [edge, count] : directed) {
    if (count != 1) r.edgeManifold = false;
    if (!directed.count({edge.second, edge.first})) r.closed = false;
  }
  // Vertex fans: around v, triangle (v, a, b) links a -> b; one cycle through all of them.
  std::vector<std::map<int, int>> next(nv);
  std::vector<int> degree(nv, 0);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      next[mesh.F(f, k)][mesh.F(f, (k + 1) % 3)] = mesh.F(f, (k + 2) % 3);
      ++degree[mesh.F(f, k)];
    }
  for (int v = 0; v < nv; ++v) {
    if (degree[v] == 0) {
      r.allVerticesUsed = false;
      continue;
    }
    const int start = next[v].begin()->first;
    int w = start, steps = 0;
    do {
      auto it = next[v].find(w);
      if (it == next[v].end()) break;
      w = it->second;
      ++steps;
    } while (w != start && steps <= degree[v]);
    if (w != start || steps != degree[v]) r.vertexManifold = false;
  }
  // Components over shared vertices.
  std::vector<int> parent(nv);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (int f = 0; f < nf; ++f)
    for (int k = 1; k < 3; ++k) parent[find(mesh.F(f, k))] = find(mesh.F(f, 0));
  std::set<int> roots;
  for (int v = 0; v < nv; ++v)
    if (degree[v] > 0) roots.insert(find(v));
  r.components = static_cast<int>(roots.size());
  r.eulerCharacteristic = nv - static_cast<int>(directed.size() / 2) + nf;
  r.minArea = triangleAreas(mesh).minCoeff();
  for (int f = 0; f < nf; ++f) {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)), c = mesh.V.row(mesh.F(f, 2));
    r.signedVolume += a.dot(b.cross(c)) / 6;
  }
  return r;
}

// Length-weighted mean signed bending angle (radians; > 0 concave, < 0
// convex) over the edges between two different parts (first) and over all
// edges (second). The bending angle is the angle between the two normals,
// concave where the far vertex of one triangle lies above the other's plane.
std::pair<double, double> meanBending(const Mesh& mesh, const Eigen::VectorXi& labels) {
  std::map<std::pair<int, int>, int> faceOfDirected;
  for (int f = 0; f < mesh.triangleCount(); ++f)
    for (int k = 0; k < 3; ++k) faceOfDirected[{mesh.F(f, k), mesh.F(f, (k + 1) % 3)}] = f;
  auto normalOf = [&](int f) -> Eigen::Vector3d {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)), c = mesh.V.row(mesh.F(f, 2));
    return (b - a).cross(c - a).normalized();
  };
  double boundarySum = 0, boundaryLength = 0, allSum = 0, allLength = 0;
  for (const auto& [edge, f] : faceOfDirected) {
    if (edge.first > edge.second) continue;
    const int g = faceOfDirected.at({edge.second, edge.first});
    int far = -1;
    for (int k = 0; k < 3; ++k)
      if (mesh.F(g, k) != edge.first && mesh.F(g, k) != edge.second) far = mesh.F(g, k);
    const Eigen::Vector3d nf = normalOf(f), ng = normalOf(g);
    const Eigen::Vector3d a = mesh.V.row(edge.first), b = mesh.V.row(edge.second), farPoint = mesh.V.row(far);
    const double angle = std::acos(std::clamp(nf.dot(ng), -1.0, 1.0));
    const double bending = nf.dot(farPoint - a) > 0 ? angle : -angle;
    const double length = (b - a).norm();
    allSum += bending * length;
    allLength += length;
    if (labels[f] != labels[g]) {
      boundarySum += bending * length;
      boundaryLength += length;
    }
  }
  return {boundarySum / boundaryLength, allSum / allLength};
}

bool identical(const std::vector<LabeledMesh>& x, const std::vector<LabeledMesh>& y) {
  if (x.size() != y.size()) return false;
  for (size_t i = 0; i < x.size(); ++i) {
    if (x[i].name != y[i].name || x[i].mesh.V.rows() != y[i].mesh.V.rows() || x[i].mesh.F.rows() != y[i].mesh.F.rows())
      return false;
    if (x[i].mesh.V != y[i].mesh.V || x[i].mesh.F != y[i].mesh.F || x[i].labels != y[i].labels) return false;
  }
  return true;
}

class SyntheticKindTest : public ::testing::TestWithParam<SyntheticKind> {};

TEST_P(SyntheticKindTest, EveryMemberIsAClosedOutwardManifoldWithAllParts) {
  SyntheticOptions options;
  options.kind = GetParam();
  const std::vector<LabeledMesh> family = syntheticFamily(options);
  ASSERT_EQ(family.size(), 8u);
  std::set<int> faceCounts;
  std::set<std::string> names;
  for (const LabeledMesh& m : family) {
    SCOPED_TRACE(m.name);
    names.insert(m.name);
    const int nf = m.mesh.triangleCount();
    faceCounts.insert(nf);
    EXPECT_GE(nf, options.minFaces);
    EXPECT_LE(nf, options.maxFaces);
    EXPECT_EQ(m.mesh.inputFaceCount, nf);
    EXPECT_EQ(m.partNames, syntheticPartNames(options.kind));
    ASSERT_EQ(m.labels.size(), nf);
    EXPECT_GE(m.labels.minCoeff(), 0);
    EXPECT_LT(m.labels.maxCoeff(), static_cast<int>(m.partNames.size()));
    for (int part = 0; part < static_cast<int>(m.partNames.size()); ++part)
      EXPECT_GT((m.labels.array() == part).count(), 0) << "part " << m.partNames[part] << " missing";

    const TopologyReport r = inspect(m.mesh);
    EXPECT_TRUE(r.closed);
    EXPECT_TRUE(r.edgeManifold);
    EXPECT_TRUE(r.vertexManifold);
    EXPECT_TRUE(r.allVerticesUsed);
    EXPECT_EQ(r.components, 1);
    EXPECT_EQ(r.eulerCharacteristic, 2);  // all three kinds are topological spheres
    EXPECT_GT(r.signedVolume, 0);
    EXPECT_GT(r.minArea, 0);
  }
  EXPECT_EQ(names.size(), family.size());
  EXPECT_GE(faceCounts.size(), 6u) << "tessellation density should vary across members";
}

TEST_P(SyntheticKindTest, PartBoundariesLieOnConcaveCreases) {
  SyntheticOptions options;
  options.kind = GetParam();
  options.shapes = 8;
  options.maxFaces = 8000;
  for (const LabeledMesh& m : syntheticFamily(options)) {
    SCOPED_TRACE(m.name);
    const auto [boundary, overall] = meanBending(m.mesh, m.labels);
    // Goblets bend by ~1.3 rad at their rings; tables and animals, whose
    // boundaries zigzag around round junctions, by 0.14 rad or more.
    EXPECT_GT(boundary, 0.08);  // concave: about 5 degrees or more per unit length
    EXPECT_LT(overall, 0.0);    // while the surface as a whole bends outward
  }
}

TEST_P(SyntheticKindTest, SameSeedSameFamilyOtherSeedOtherFamily) {
  SyntheticOptions options;
  options.kind = GetParam();
  options.shapes = 3;
  options.maxFaces = 6000;
  const auto a = syntheticFamily(options);
  const auto b = syntheticFamily(options);
  EXPECT_TRUE(identical(a, b));
  options.seed = 2;
  const auto c = syntheticFamily(options);
  for (size_t i = 0; i < a.size(); ++i)
    EXPECT_FALSE(a[i].mesh.V.rows() == c[i].mesh.V.rows() && a[i].mesh.V == c[i].mesh.V) << i;
}

TEST_P(SyntheticKindTest, OneThreadGivesTheSameFamily) {
  SyntheticOptions options;
  options.kind = GetParam();
  options.shapes = 3;
  options.maxFaces = 6000;
  const auto parallel = syntheticFamily(options);
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  EXPECT_TRUE(identical(parallel, syntheticFamily(options)));
}

TEST_P(SyntheticKindTest, WrittenFilesReadBackIdentically) {
  SyntheticOptions options;
  options.kind = GetParam();
  options.shapes = 2;
  options.maxFaces = 5000;
  const auto family = syntheticFamily(options);
  const auto dir = testing::tempDir("synthetic-" + syntheticKindName(options.kind));
  writeFamily(family, (dir / "family").string());  // creates the folder
  for (const LabeledMesh& m : family) {
    SCOPED_TRACE(m.name);
    const Mesh loaded = loadMesh((dir / "family" / (m.name + ".off")).string());
    // Read back in the unit frame; in the file's units, the same to rounding.
    EXPECT_LE((filePositions(loaded) - m.mesh.V).cwiseAbs().maxCoeff(), 1e-12 * m.mesh.V.cwiseAbs().maxCoeff());
    EXPECT_EQ(loaded.F, m.mesh.F);
    const std::string labelsPath = (dir / "family" / (m.name + "_labels.txt")).string();
    EXPECT_EQ(detectLabelFormat(labelsPath), LabelFormat::Labeled);
    const FaceLabels labels = readLabels(labelsPath, LabelFormat::Labeled, loaded.inputFaceCount);
    EXPECT_EQ(labels.label, m.labels);
    EXPECT_EQ(labels.partNames, m.partNames);
  }
}

INSTANTIATE_TEST_SUITE_P(AllKinds, SyntheticKindTest,
                         ::testing::Values(SyntheticKind::Goblet, SyntheticKind::Table, SyntheticKind::Animal),
                         [](const auto& info) { return syntheticKindName(info.param); });

// Without rotation and at unit scale the parts sit where they were built:
// y is up, so the goblet's base is below its stem, below its cup; the table's
// top is above its legs; the animal's legs are below its torso.
double meanHeight(const LabeledMesh& m, int part) {
  double sum = 0;
  int n = 0;
  for (int f = 0; f < m.mesh.triangleCount(); ++f)
    if (m.labels[f] == part) {
      for (int k = 0; k < 3; ++k) sum += m.mesh.V(m.mesh.F(f, k), 1);
      n += 3;
    }
  return sum / n;
}

TEST(SyntheticFamily, PartsSitWhereTheyWereBuiltWithoutRotation) {
  SyntheticOptions options;
  options.shapes = 3;
  options.maxFaces = 5000;
  options.randomRotation = false;
  options.minScale = options.maxScale = 1.0;
  options.kind = SyntheticKind::Goblet;
  for (const auto& m : syntheticFamily(options)) {
    EXPECT_LT(meanHeight(m, 0), meanHeight(m, 1)) << m.name;
    EXPECT_LT(meanHeight(m, 1), meanHeight(m, 2)) << m.name;
  }
  options.kind = SyntheticKind::Table;
  for (const auto& m : syntheticFamily(options)) EXPECT_GT(meanHeight(m, 0), meanHeight(m, 1)) << m.name;
  options.kind = SyntheticKind::Animal;
  for (const auto& m : syntheticFamily(options)) {
    EXPECT_LT(meanHeight(m, 1), meanHeight(m, 0)) << m.name;
    EXPECT_GT(meanHeight(m, 2), meanHeight(m, 0)) << m.name;
  }
}

TEST(SyntheticFamily, ScaleAndRotationVaryAcrossMembers) {
  SyntheticOptions options;
  options.shapes = 6;
  options.maxFaces = 4000;
  const auto family = syntheticFamily(options);
  std::vector<double> diagonals;
  for (const auto& m : family) diagonals.push_back(boundingBoxDiagonal(m.mesh));
  const auto [lo, hi] = std::minmax_element(diagonals.begin(), diagonals.end());
  EXPECT_GT(*hi / *lo, 1.3);
  // Unrotated goblets stand on the y axis.
  options.randomRotation = false;
  options.minScale = options.maxScale = 1.0;
  for (const auto& m : syntheticFamily(options)) {
    const Eigen::Vector3d extent = m.mesh.V.colwise().maxCoeff() - m.mesh.V.colwise().minCoeff();
    // Revolved about the y axis: x and z extents agree to within one ring step.
    EXPECT_NEAR(extent.x() / extent.z(), 1.0, 0.05) << m.name;
  }
}

TEST(SyntheticFamily, FaceCountsFollowTheRequestedRange) {
  for (SyntheticKind kind : {SyntheticKind::Goblet, SyntheticKind::Table, SyntheticKind::Animal}) {
    SyntheticOptions options;
    options.kind = kind;
    options.shapes = 2;
    options.minFaces = 3000;
    options.maxFaces = 3100;
    for (const auto& m : syntheticFamily(options)) {
      EXPECT_GE(m.mesh.triangleCount(), 3000) << m.name;
      EXPECT_LE(m.mesh.triangleCount(), 3100) << m.name;
    }
  }
}

TEST(SyntheticFamily, KindNamesParse) {
  EXPECT_EQ(parseSyntheticKind("goblet"), SyntheticKind::Goblet);
  EXPECT_EQ(parseSyntheticKind("Table"), SyntheticKind::Table);
  EXPECT_EQ(parseSyntheticKind("ANIMAL"), SyntheticKind::Animal);
  for (SyntheticKind k : {SyntheticKind::Goblet, SyntheticKind::Table, SyntheticKind::Animal})
    EXPECT_EQ(parseSyntheticKind(syntheticKindName(k)), k);
  EXPECT_THROW(parseSyntheticKind("chair"), InvalidInput);
}

TEST(SyntheticFamily, BadOptionsAreRejected) {
  SyntheticOptions options;
  options.shapes = 0;
  EXPECT_THROW(syntheticFamily(options), InvalidInput);
  options = {};
  options.minFaces = 5000;
  options.maxFaces = 4000;
  EXPECT_THROW(syntheticFamily(options), InvalidInput);
  options = {};
  options.minFaces = 100;
  EXPECT_THROW(syntheticFamily(options), InvalidInput);
  options = {};
  options.minScale = 0;
  EXPECT_THROW(syntheticFamily(options), InvalidInput);
}

TEST(SyntheticFamily, WriteFamilyRejectsMismatchedLabels) {
  SyntheticOptions options;
  options.shapes = 1;
  options.maxFaces = 3000;
  auto family = syntheticFamily(options);
  family[0].labels.conservativeResize(family[0].labels.size() - 1);
  const auto dir = testing::tempDir("synthetic-bad");
  EXPECT_THROW(writeFamily(family, dir.string()), InvalidInput);
}

}  // namespace
}  // namespace coseg
