// SPDX-License-Identifier: GPL-3.0-or-later
// The cleaning every loaded mesh goes through (cleanMesh): unreferenced
// vertices out, the unit frame, and a count of the defects that are kept.
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <numeric>
#include <string>
#include <vector>

#include "coseg/errors.hpp"
#include "coseg/mesh.hpp"
#include "mesh/union_find.hpp"

namespace coseg {
namespace {

using detail::UnionFind;

void removeUnreferencedVertices(Mesh& mesh) {
  const Eigen::Index nv = mesh.V.rows();
  std::vector<int> newIndex(static_cast<size_t>(nv), -1);
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t)
    for (int c = 0; c < 3; ++c) newIndex[mesh.F(t, c)] = 0;
  int kept = 0;
  for (auto& i : newIndex)
    if (i == 0) i = kept++;
  mesh.defects.unreferencedVertices = static_cast<int>(nv) - kept;
  if (kept == 0) throw InvalidInput(mesh.source + ": no face refers to a vertex");
  if (kept == nv) return;
  Eigen::MatrixXd V(kept, 3);
  for (Eigen::Index v = 0; v < nv; ++v)
    if (newIndex[v] >= 0) V.row(newIndex[v]) = mesh.V.row(v);
  mesh.V.swap(V);
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t)
    for (int c = 0; c < 3; ++c) mesh.F(t, c) = newIndex[mesh.F(t, c)];
}

// Centre of the bounding box to 0, largest half extent to 1. Halves are
// taken before the difference, so that no finite coordinate overflows.
void moveToUnitFrame(Mesh& mesh) {
  const Eigen::RowVector3d lo = mesh.V.colwise().minCoeff(), hi = mesh.V.colwise().maxCoeff();
  const Eigen::RowVector3d centre = lo / 2 + hi / 2;
  const double half = (hi / 2 - lo / 2).maxCoeff();
  mesh.origin = centre;
  mesh.unit = half > 0 ? half : 1.0;
  for (Eigen::Index v = 0; v < mesh.V.rows(); ++v) mesh.V.row(v) = (mesh.V.row(v) - centre) / mesh.unit;
}

bool degenerate(const Mesh& m, Eigen::Index t) {
  const int a = m.F(t, 0), b = m.F(t, 1), c = m.F(t, 2);
  if (a == b || b == c || a == c) return true;
  const Eigen::Vector3d p0 = m.V.row(a), p1 = m.V.row(b), p2 = m.V.row(c);
  const double longest = std::max({(p1 - p0).squaredNorm(), (p2 - p1).squaredNorm(), (p0 - p2).squaredNorm()});
  return (p1 - p0).cross(p2 - p0).norm() <= 1e-12 * longest;
}

int cornerOf(const Mesh& m, int t, int v) {
  for (int c = 0; c < 3; ++c)
    if (m.F(t, c) == v) return 3 * t + c;
  return 3 * t;
}

// Edges, components and fans around vertices, from one sort of the edges.
void countTopology(Mesh& mesh) {
  const int nt = mesh.triangleCount();
  struct Side {
    int lo, hi, tri;
  };
  std::vector<Side> sides;
  sides.reserve(3 * static_cast<size_t>(nt));
  for (int t = 0; t < nt; ++t)
    for (int c = 0; c < 3; ++c) {
      const int a = mesh.F(t, c), b = mesh.F(t, (c + 1) % 3);
      if (a != b) sides.push_back({std::min(a, b), std::max(a, b), t});
    }
  std::sort(sides.begin(), sides.end(), [](const Side& p, const Side& q) {
    return p.lo != q.lo ? p.lo < q.lo : p.hi != q.hi ? p.hi < q.hi : p.tri < q.tri;
  });
  UnionFind pieces(static_cast<size_t>(nt)), fans(3 * static_cast<size_t>(nt));
  MeshDefects& d = mesh.defects;
  for (size_t i = 0; i < sides.size();) {
    size_t end = i + 1;
    while (end < sides.size() && sides[end].lo == sides[i].lo && sides[end].hi == sides[i].hi) ++end;
    const size_t around = end - i;
    if (around == 1) ++d.boundaryEdges;
    if (around > 2) ++d.nonManifoldEdges;
    // A chain through the triangles around the edge: linear in their number.
    for (size_t j = i + 1; j < end; ++j) {
      const int a = sides[j - 1].tri, b = sides[j].tri;
      pieces.unite(a, b);
      fans.unite(cornerOf(mesh, a, sides[i].lo), cornerOf(mesh, b, sides[i].lo));
      fans.unite(cornerOf(mesh, a, sides[i].hi), cornerOf(mesh, b, sides[i].hi));
    }
    i = end;
  }
  for (int t = 0; t < nt; ++t)
    if (pieces.find(t) == t) ++d.components;
  // A vertex whose corners fall into more than one fan is non-manifold.
  std::vector<int> firstFan(static_cast<size_t>(mesh.vertexCount()), -1);
  std::vector<char> counted(static_cast<size_t>(mesh.vertexCount()), 0);
  for (int t = 0; t < nt; ++t)
    for (int c = 0; c < 3; ++c) {
      const int v = mesh.F(t, c);
      if (cornerOf(mesh, t, v) != 3 * t + c) continue;  // a repeated corner
      const int fan = fans.find(3 * t + c);
      if (firstFan[v] < 0) firstFan[v] = fan;
      else if (firstFan[v] != fan && !counted[v]) {
        counted[v] = 1;
        ++d.nonManifoldVertices;
      }
    }
}

void countDegenerateAndDuplicateFaces(Mesh& mesh) {
  std::vector<std::array<int, 3>> sorted(static_cast<size_t>(mesh.triangleCount()));
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t) {
    if (degenerate(mesh, t)) ++mesh.defects.degenerateFaces;
    sorted[t] = {mesh.F(t, 0), mesh.F(t, 1), mesh.F(t, 2)};
    std::sort(sorted[t].begin(), sorted[t].end());
  }
  std::sort(sorted.begin(), sorted.end());
  for (size_t i = 1; i < sorted.size(); ++i)
    if (sorted[i] == sorted[i - 1]) ++mesh.defects.duplicateFaces;
}

}  // namespace

void cleanMesh(Mesh& mesh) {
  const int largestFace = mesh.defects.largestFace;
  mesh.defects = MeshDefects{};
  mesh.defects.largestFace = largestFace;
  removeUnreferencedVertices(mesh);
  moveToUnitFrame(mesh);
  countDegenerateAndDuplicateFaces(mesh);
  countTopology(mesh);
}

Eigen::MatrixXd filePositions(const Mesh& mesh) {
  Eigen::MatrixXd P = mesh.V * mesh.unit;
  P.rowwise() += mesh.origin;
  return P;
}

std::string describeDefects(const MeshDefects& d) {
  std::vector<std::string> parts;
  auto add = [&](int n, const char* one, const char* many) {
    if (n > 0) parts.push_back(std::to_string(n) + " " + (n == 1 ? one : many));
  };
  add(d.unreferencedVertices, "unreferenced vertex (removed)", "unreferenced vertices (removed)");
  add(d.degenerateFaces, "zero-area face", "zero-area faces");
  add(d.duplicateFaces, "duplicate face", "duplicate faces");
  add(d.nonManifoldEdges, "non-manifold edge", "non-manifold edges");
  add(d.nonManifoldVertices, "non-manifold vertex", "non-manifold vertices");
  add(d.boundaryEdges, "boundary edge (open surface)", "boundary edges (open surface)");
  if (d.components > 1) parts.push_back(std::to_string(d.components) + " components");
  if (d.largestFace >= 1000) parts.push_back("a face of " + std::to_string(d.largestFace) + " corners");
  std::string line;
  for (size_t i = 0; i < parts.size(); ++i) line += (i ? ", " : "") + parts[i];
  return line;
}

}  // namespace coseg
