// SPDX-License-Identifier: GPL-3.0-or-later
#include "synthetic/implicit_mesher.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <queue>
#include <unordered_map>

#include "coseg/errors.hpp"

namespace coseg::synthetic_detail {
namespace {

using Eigen::Vector3d;

// The iso-polygon of one tetrahedron: 0, 3 or 4 crossed tetrahedron edges
// (pairs of local vertex indices i < j), in counter-clockwise order seen from
// the positive side.
struct TetPolygon {
  int size = 0;
  std::array<std::array<int, 2>, 4> edges{};
};

// Kuhn triangulation of the unit cube: for each permutation (a, b, c) of the
// axes, the tetrahedron 0 -> e_a -> e_a + e_b -> (1,1,1). Corners are bit masks
// (bit 0 = x, bit 1 = y, bit 2 = z). Along each tetrahedron the corners form a
// chain, so the edge from local vertex i to j > i is a 0/1 offset: every
// tetrahedron edge is a grid edge in one of 7 directions, shared by neighbours.
struct KuhnTables {
  std::array<std::array<int, 4>, 6> corners{};
  std::array<std::array<TetPolygon, 16>, 6> polygons{};

  KuhnTables() {
    const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    for (int t = 0; t < 6; ++t) {
      corners[t][0] = 0;
      corners[t][1] = 1 << perms[t][0];
      corners[t][2] = corners[t][1] | (1 << perms[t][1]);
      corners[t][3] = 7;
      for (int mask = 1; mask < 15; ++mask) polygons[t][mask] = build(t, mask);
    }
  }

  Vector3d cornerPoint(int t, int i) const {
    const int c = corners[t][i];
    return Vector3d(c & 1, (c >> 1) & 1, (c >> 2) & 1);
  }

  // Orientation is fixed once per (tetrahedron, case) on the edge midpoints:
  // the iso-polygon of the linear interpolant never degenerates while its
  // vertices slide inside their edges, so the orientation found at the
  // midpoints holds for every interpolated position.
  TetPolygon build(int t, int mask) const {
    std::vector<int> in, out;
    for (int i = 0; i < 4; ++i) ((mask >> i) & 1 ? in : out).push_back(i);
    TetPolygon poly;
    auto edge = [](int i, int j) { return std::array<int, 2>{std::min(i, j), std::max(i, j)}; };
    if (in.size() == 1 || in.size() == 3) {
      const int lone = in.size() == 1 ? in[0] : out[0];
      const std::vector<int>& others = in.size() == 1 ? out : in;
      poly.size = 3;
      for (int k = 0; k < 3; ++k) poly.edges[k] = edge(lone, others[k]);
    } else {
      poly.size = 4;  // Varignon parallelogram, in cyclic order.
      poly.edges = {edge(in[0], out[0]), edge(in[0], out[1]), edge(in[1], out[1]), edge(in[1], out[0])};
    }
    auto mid = [&](const std::array<int, 2>& e) -> Vector3d { return 0.5 * (cornerPoint(t, e[0]) + cornerPoint(t, e[1])); };
    const Vector3d normal = (mid(poly.edges[1]) - mid(poly.edges[0])).cross(mid(poly.edges[2]) - mid(poly.edges[0]));
    Vector3d inside = Vector3d::Zero(), outside = Vector3d::Zero();
    for (int i : in) inside += cornerPoint(t, i) / double(in.size());
    for (int i : out) outside += cornerPoint(t, i) / double(out.size());
    if (normal.dot(outside - inside) < 0) std::reverse(poly.edges.begin(), poly.edges.begin() + poly.size);
    return poly;
  }
};

const KuhnTables& kuhnTables() {
  static const KuhnTables tables;
  return tables;
}

Vector3d numericalGradient(const ScalarField& field, const Vector3d& p, double step) {
  Vector3d g;
  for (int axis = 0; axis < 3; ++axis) {
    Vector3d d = Vector3d::Zero();
    d[axis] = step;
    g[axis] = (field(p + d) - field(p - d)) / (2 * step);
  }
  return g;
}

// Shape quality of a triangle: 1 for equilateral, 0 for degenerate.
double triangleQuality(const Vector3d& a, const Vector3d& b, const Vector3d& c) {
  const double twiceArea = (b - a).cross(c - a).norm();
  const double sumSq = (b - a).squaredNorm() + (c - b).squaredNorm() + (a - c).squaredNorm();
  return sumSq > 0 ? 2.0 * std::sqrt(3.0) * twiceArea / sumSq : 0.0;
}

}  // namespace

IndexedMesh marchingTetrahedra(const ScalarField& field, const Vector3d& lo, const Vector3d& hi, double spacing) {
  if (!(spacing > 0)) throw InvalidInput("marching tetrahedra: grid spacing must be positive");
  std::array<int, 3> n{};
  for (int a = 0; a < 3; ++a) n[a] = std::max(2, static_cast<int>(std::ceil((hi[a] - lo[a]) / spacing)) + 1);
  const int64_t pointCount = int64_t(n[0]) * n[1] * n[2];
  if (pointCount > 60'000'000) throw InvalidInput("marching tetrahedra: grid of " + std::to_string(pointCount) + " points is too large");
  auto pointIndex = [&](int x, int y, int z) { return int64_t(x) + int64_t(n[0]) * (y + int64_t(n[1]) * z); };
  auto position = [&](int x, int y, int z) { return Vector3d(lo.x() + spacing * x, lo.y() + spacing * y, lo.z() + spacing * z); };

  // Field values; each grid point independently, so any thread count gives the same grid.
  std::vector<double> value(static_cast<size_t>(pointCount));
  const double nudge = 1e-6 * spacing;
  tbb::parallel_for(tbb::blocked_range<int>(0, n[2]), [&](const tbb::blocked_range<int>& r) {
    for (int z = r.begin(); z != r.end(); ++z)
      for (int y = 0; y < n[1]; ++y)
        for (int x = 0; x < n[0]; ++x) {
          double v = field(position(x, y, z));
          if (std::abs(v) < nudge) v = nudge;  // no vertex exactly on a grid point
          value[pointIndex(x, y, z)] = v;
        }
  });

  const KuhnTables& tables = kuhnTables();
  IndexedMesh mesh;
  // Vertex of grid edge (base point, direction 1..7), -1 while not created.
  // A base point in grid layer z serves only the cells of layers z - 1 and
  // z, so two layers of slots, reused in turn, are enough.
  const size_t layerPoints = static_cast<size_t>(n[0]) * n[1];
  std::vector<int> edgeVertex(2 * layerPoints * 7, -1);
  auto edgeSlot = [&](int64_t point, int direction) -> int& {
    const size_t layer = static_cast<size_t>(point / int64_t(layerPoints)) % 2;
    return edgeVertex[(layer * layerPoints + static_cast<size_t>(point % int64_t(layerPoints))) * 7 + (direction - 1)];
  };
  auto cornerIndex = [&](int x, int y, int z, int c) { return pointIndex(x + (c & 1), y + ((c >> 1) & 1), z + ((c >> 2) & 1)); };

  for (int z = 0; z + 1 < n[2]; ++z) {
    if (z > 0) {  // layer z + 1 takes over the slots of layer z - 1
      const size_t layer = static_cast<size_t>(z + 1) % 2;
      std::fill(edgeVertex.begin() + layer * layerPoints * 7, edgeVertex.begin() + (layer + 1) * layerPoints * 7, -1);
    }
    for (int y = 0; y + 1 < n[1]; ++y)
      for (int x = 0; x + 1 < n[0]; ++x) {
        std::array<int64_t, 8> idx;
        int insideCount = 0;
        for (int c = 0; c < 8; ++c) {
          idx[c] = cornerIndex(x, y, z, c);
          insideCount += value[idx[c]] < 0;
        }
        if (insideCount == 0 || insideCount == 8) continue;
        for (int t = 0; t < 6; ++t) {
          int mask = 0;
          for (int i = 0; i < 4; ++i) mask |= (value[idx[tables.corners[t][i]]] < 0) << i;
          const TetPolygon& poly = tables.polygons[t][mask];
          if (poly.size == 0) continue;
          std::array<int, 4> vid{};
          for (int k = 0; k < poly.size; ++k) {
            const int ci = tables.corners[t][poly.edges[k][0]], cj = tables.corners[t][poly.edges[k][1]];
            const int64_t pi = idx[ci], pj = idx[cj];
            int& slot = edgeSlot(pi, ci ^ cj);
            if (slot < 0) {
              const Vector3d a = position(x + (ci & 1), y + ((ci >> 1) & 1), z + ((ci >> 2) & 1));
              const Vector3d b = position(x + (cj & 1), y + ((cj >> 1) & 1), z + ((cj >> 2) & 1));
              const double s = value[pi] / (value[pi] - value[pj]);
              slot = static_cast<int>(mesh.vertices.size());
              mesh.vertices.push_back(a + s * (b - a));
            }
            vid[k] = slot;
          }
          if (poly.size == 3) {
            mesh.triangles.push_back({vid[0], vid[1], vid[2]});
          } else {
            // Split the (planar, convex) quad along its shorter diagonal.
            const auto& P = mesh.vertices;
            if ((P[vid[0]] - P[vid[2]]).squaredNorm() <= (P[vid[1]] - P[vid[3]]).squaredNorm()) {
              mesh.triangles.push_back({vid[0], vid[1], vid[2]});
              mesh.triangles.push_back({vid[0], vid[2], vid[3]});
            } else {
              mesh.triangles.push_back({vid[1], vid[2], vid[3]});
              mesh.triangles.push_back({vid[1], vid[3], vid[0]});
            }
          }
        }
      }
  }
  return mesh;
}

void keepLargestComponent(IndexedMesh& mesh) {
  const int nv = static_cast<int>(mesh.vertices.size());
  std::vector<int> parent(nv);
  for (int i = 0; i < nv; ++i) parent[i] = i;
  auto find = [&](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (const auto& t : mesh.triangles)
    for (int k = 1; k < 3; ++k) {
      const int a = find(t[0]), b = find(t[k]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  std::vector<int> count(nv, 0);
  for (const auto& t : mesh.triangles) ++count[find(t[0])];
  const int best = static_cast<int>(std::max_element(count.begin(), count.end()) - count.begin());
  std::vector<int> remap(nv, -1);
  IndexedMesh kept;
  for (const auto& t : mesh.triangles) {
    if (find(t[0]) != best) continue;
    std::array<int, 3> nt{};
    for (int k = 0; k < 3; ++k) {
      int& r = remap[t[k]];
      if (r < 0) {
        r = static_cast<int>(kept.vertices.size());
        kept.vertices.push_back(mesh.vertices[t[k]]);
      }
      nt[k] = r;
    }
    kept.triangles.push_back(nt);
  }
  mesh = std::move(kept);
}

Vector3d projectToSurface(const ScalarField& field, Vector3d p, double gradientStep) {
  // Converged when within a ten-thousandth of the gradient step of the
  // surface: far below anything a triangle of this mesh can show.
  const double tolerance = 1e-4 * gradientStep;
  for (int iter = 0; iter < 8; ++iter) {
    const double f = field(p);
    if (std::abs(f) < tolerance) break;
    const Vector3d g = numericalGradient(field, p, gradientStep);
    const double g2 = g.squaredNorm();
    if (!(g2 > 1e-24)) break;
    Vector3d step = (f / g2) * g;
    // A near-distance field never needs long steps; capping them keeps a
    // vertex from jumping across a thin part.
    const double cap = 4 * gradientStep;
    if (step.norm() > cap) step *= cap / step.norm();
    p -= step;
  }
  return p;
}

namespace {

// Quadric-error edge collapses on one mesh (see collapseToTarget): the state
// shared by the collapses, with the mesh's positions and triangles edited in
// place and compacted at the end.
class EdgeCollapser {
 public:
  EdgeCollapser(IndexedMesh& mesh, const ScalarField& field, double gradientStep);
  // Collapses cheapest first until at most targetTriangles remain, or no
  // collapse is allowed any more.
  void run(int targetTriangles);
  // The surviving vertices and triangles, in index order.
  IndexedMesh compacted() const;

 private:
  struct Entry {
    double cost;
    int a, b;
    uint32_t versionA, versionB;
  };
  // Cheapest first; ties by vertex ids, so the order never depends on the heap's internals.
  struct Later {
    bool operator()(const Entry& x, const Entry& y) const {
      if (x.cost != y.cost) return x.cost > y.cost;
      if (x.a != y.a) return x.a > y.a;
      return x.b > y.b;
    }
  };
  // Needles: triangles of quality below this.
  static constexpr double kNeedle = 0.1;
  static constexpr double kLengthWeight = 0.02;

  void setupQuadrics();
  static double quadricError(const Eigen::Matrix4d& k, const Vector3d& p);
  static double candidateCost(const Eigen::Matrix4d& k, const Vector3d& p, double length2, int candidate);
  void push(int a, int b);
  void pushAllEdges();
  void neighbours(int v, std::vector<int>& out) const;
  bool findSharedFaces(int a, int b);
  bool linkConditionHolds(int a, int b);
  void needlesBefore(int a, int b, double& worst, int& needles) const;
  double normalAgreement(int a, int b, const Vector3d& p, double& worstAfter, int& needlesAfter) const;
  bool tryCollapse(int a, int b);
  void applyCollapse(int a, int b, const Vector3d& p, const Eigen::Matrix4d& merged);

  std::vector<Vector3d>& P;
  std::vector<std::array<int, 3>>& F;
  const ScalarField& field;
  const double gradientStep;
  const int nv, nf;
  std::vector<char> faceAlive, vertexAlive;
  std::vector<uint32_t> version;
  std::vector<std::vector<int>> vertexFaces;
  int aliveFaces;
  std::vector<Eigen::Matrix4d> quadric;
  std::priority_queue<Entry, std::vector<Entry>, Later> heap;
  double minNormalCosine = 0;
  // Scratch: neighbours of the edge's ends and their intersection, the two
  // triangles on the edge.
  std::vector<int> na, nb, common, shared;
};

EdgeCollapser::EdgeCollapser(IndexedMesh& mesh, const ScalarField& field, double gradientStep)
    : P(mesh.vertices),
      F(mesh.triangles),
      field(field),
      gradientStep(gradientStep),
      nv(static_cast<int>(P.size())),
      nf(static_cast<int>(F.size())),
      faceAlive(nf, 1),
      vertexAlive(nv, 1),
      version(nv, 0),
      vertexFaces(nv),
      aliveFaces(nf) {
  for (int f = 0; f < nf; ++f)
    for (int v : F[f]) vertexFaces[v].push_back(f);
  setupQuadrics();
}

// Garland-Heckbert quadrics: the area-weighted squared distances to the
// planes of the triangles a vertex has absorbed. A collapse costs the
// quadric error of the new position plus lengthWeight * length^4, the
// second term keeping flat regions from turning into a few huge triangles.
void EdgeCollapser::setupQuadrics() {
  quadric.assign(nv, Eigen::Matrix4d::Zero());
  for (int f = 0; f < nf; ++f) {
    const Vector3d n = (P[F[f][1]] - P[F[f][0]]).cross(P[F[f][2]] - P[F[f][0]]);
    const double twiceArea = n.norm();
    if (!(twiceArea > 0)) continue;
    Eigen::Vector4d plane;
    plane << n / twiceArea, -(n / twiceArea).dot(P[F[f][0]]);
    const Eigen::Matrix4d k = (0.5 * twiceArea) * plane * plane.transpose();
    for (int v : F[f]) quadric[v] += k;
  }
}

double EdgeCollapser::quadricError(const Eigen::Matrix4d& k, const Vector3d& p) {
  const Eigen::Vector4d h(p.x(), p.y(), p.z(), 1.0);
  return std::max(0.0, h.dot(k * h));
}

// Cost of each candidate position: 0 the midpoint, 1 end a, 2 end b; the
// ends pay a little more, so that the mesh stays even where nothing is lost.
double EdgeCollapser::candidateCost(const Eigen::Matrix4d& k, const Vector3d& p, double length2, int candidate) {
  return quadricError(k, p) + kLengthWeight * length2 * length2 * (candidate == 0 ? 1.0 : 1.5);
}

void EdgeCollapser::push(int a, int b) {
  if (a > b) std::swap(a, b);
  const Eigen::Matrix4d k = quadric[a] + quadric[b];
  const double length2 = (P[a] - P[b]).squaredNorm();
  const double cost = std::min({candidateCost(k, 0.5 * (P[a] + P[b]), length2, 0), candidateCost(k, P[a], length2, 1),
                                candidateCost(k, P[b], length2, 2)});
  heap.push({cost, a, b, version[a], version[b]});
}

void EdgeCollapser::pushAllEdges() {
  for (int f = 0; f < nf; ++f)
    if (faceAlive[f])
      for (int k = 0; k < 3; ++k)
        if (F[f][k] < F[f][(k + 1) % 3]) push(F[f][k], F[f][(k + 1) % 3]);  // each edge once in a closed mesh
}

// The alive neighbours of v, sorted, each once.
void EdgeCollapser::neighbours(int v, std::vector<int>& out) const {
  out.clear();
  for (int f : vertexFaces[v])
    if (faceAlive[f])
      for (int w : F[f])
        if (w != v) out.push_back(w);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

// The two triangles on edge ab (into shared); false unless there are exactly
// two with distinct opposite vertices.
bool EdgeCollapser::findSharedFaces(int a, int b) {
  shared.clear();
  std::array<int, 2> opposite{-1, -1};
  for (int f : vertexFaces[a]) {
    if (!faceAlive[f]) continue;
    const auto& t = F[f];
    if (t[0] != b && t[1] != b && t[2] != b) continue;
    if (shared.size() < 2) opposite[shared.size()] = t[0] != a && t[0] != b ? t[0] : t[1] != a && t[1] != b ? t[1] : t[2];
    shared.push_back(f);
  }
  return shared.size() == 2 && opposite[0] != opposite[1];
}

// Link condition: a and b may have no common neighbour but the two opposite vertices.
bool EdgeCollapser::linkConditionHolds(int a, int b) {
  neighbours(a, na);
  neighbours(b, nb);
  common.clear();
  std::set_intersection(na.begin(), na.end(), nb.begin(), nb.end(), std::back_inserter(common));
  if (common.size() != 2) return false;
  if (na.size() <= 3 && nb.size() <= 3) return false;  // would fold a tetrahedron flat
  return true;
}

// Needles (quality < 0.1) in the neighbourhood, counted before the collapse.
void EdgeCollapser::needlesBefore(int a, int b, double& worst, int& needles) const {
  worst = 1;
  needles = 0;
  for (int v : {a, b})
    for (int f : vertexFaces[v])
      if (faceAlive[f] && (v == a || (f != shared[0] && f != shared[1]))) {
        const double q = triangleQuality(P[F[f][0]], P[F[f][1]], P[F[f][2]]);
        worst = std::min(worst, q);
        needles += q < kNeedle;
      }
}

// Smallest cosine between a surviving triangle's normal before and after
// moving a and b to p (-2 where a triangle would degenerate).
double EdgeCollapser::normalAgreement(int a, int b, const Vector3d& p, double& worstAfter, int& needlesAfter) const {
  double agreement = 1;
  worstAfter = 1;
  needlesAfter = 0;
  for (int v : {a, b})
    for (int f : vertexFaces[v]) {
      if (!faceAlive[f] || f == shared[0] || f == shared[1]) continue;
      std::array<Vector3d, 3> before, after;
      for (int k = 0; k < 3; ++k) {
        before[k] = P[F[f][k]];
        after[k] = F[f][k] == a || F[f][k] == b ? p : before[k];
      }
      const Vector3d nAfter = (after[1] - after[0]).cross(after[2] - after[0]);
      if (!(nAfter.norm() > 0)) return -2.0;
      const double q = triangleQuality(after[0], after[1], after[2]);
      worstAfter = std::min(worstAfter, q);
      needlesAfter += q < kNeedle;
      // Against the old normal, or the surface's where the old triangle was degenerate.
      Vector3d reference;
      if (triangleQuality(before[0], before[1], before[2]) > 0.01)
        reference = (before[1] - before[0]).cross(before[2] - before[0]);
      else
        reference = numericalGradient(field, (after[0] + after[1] + after[2]) / 3, gradientStep);
      agreement = std::min(agreement, nAfter.normalized().dot(reference.normalized()));
    }
  return agreement;
}

bool EdgeCollapser::tryCollapse(int a, int b) {
  if (!findSharedFaces(a, b) || !linkConditionHolds(a, b)) return false;
  double worstBefore = 1;
  int needleCountBefore = 0;
  needlesBefore(a, b, worstBefore, needleCountBefore);
  // Candidates: the midpoint projected onto the surface, or either end (an
  // end on a crease the edge crosses keeps the crease); the cheapest allowed one.
  const std::array<Vector3d, 3> candidates{projectToSurface(field, 0.5 * (P[a] + P[b]), gradientStep), P[a], P[b]};
  const Eigen::Matrix4d merged = quadric[a] + quadric[b];
  const double length2 = (P[a] - P[b]).squaredNorm();
  int chosen = -1;
  double bestCost = 0;
  for (int c = 0; c < 3; ++c) {
    double worstAfter = 1;
    int needlesAfter = 0;
    const double agreement = normalAgreement(a, b, candidates[c], worstAfter, needlesAfter);
    if (!(agreement > minNormalCosine)) continue;
    // Needles may only go away: none more of them, none worse than before.
    if (worstAfter < kNeedle && (needlesAfter > needleCountBefore || worstAfter < worstBefore)) continue;
    const double cost = candidateCost(merged, candidates[c], length2, c);
    if (chosen < 0 || cost < bestCost) {
      bestCost = cost;
      chosen = c;
    }
  }
  if (chosen < 0) return false;
  applyCollapse(a, b, candidates[chosen], merged);
  return true;
}

// Merges b into a at p: drops the two triangles on ab, hands b's others to a,
// and queues a's edges again with the merged quadric.
void EdgeCollapser::applyCollapse(int a, int b, const Vector3d& p, const Eigen::Matrix4d& merged) {
  for (int f : vertexFaces[b]) {
    if (!faceAlive[f]) continue;
    if (f == shared[0] || f == shared[1]) {
      faceAlive[f] = 0;
      --aliveFaces;
      continue;
    }
    for (int& w : F[f])
      if (w == b) w = a;
    vertexFaces[a].push_back(f);
  }
  vertexFaces[b].clear();
  vertexAlive[b] = 0;
  auto& fa = vertexFaces[a];
  fa.erase(std::remove_if(fa.begin(), fa.end(), [&](int f) { return !faceAlive[f]; }), fa.end());
  std::sort(fa.begin(), fa.end());
  P[a] = p;
  quadric[a] = merged;
  ++version[a];
  neighbours(a, na);
  for (int w : na) push(a, w);
}

void EdgeCollapser::run(int targetTriangles) {
  // First no normal may turn by more than 60 degrees; only if that stalls
  // short of the target, up to 78 degrees.
  const std::array<double, 2> tiers{0.5, 0.2};
  size_t tier = 0;
  minNormalCosine = tiers[0];
  pushAllEdges();
  int collapsesSinceRefill = 0;
  while (aliveFaces > targetTriangles && aliveFaces > 8) {
    if (heap.empty()) {
      if (collapsesSinceRefill == 0) {  // nothing allowed any more at this tier
        if (++tier == tiers.size()) break;
        minNormalCosine = tiers[tier];
      }
      collapsesSinceRefill = 0;
      pushAllEdges();
      continue;
    }
    const Entry e = heap.top();
    heap.pop();
    if (!vertexAlive[e.a] || !vertexAlive[e.b] || version[e.a] != e.versionA || version[e.b] != e.versionB) continue;
    if (tryCollapse(e.a, e.b)) ++collapsesSinceRefill;
  }
}

// Compact, keeping the surviving vertices and triangles in index order.
IndexedMesh EdgeCollapser::compacted() const {
  std::vector<int> remap(nv, -1);
  IndexedMesh out;
  for (int f = 0; f < nf; ++f) {
    if (!faceAlive[f]) continue;
    std::array<int, 3> t{};
    for (int k = 0; k < 3; ++k) {
      int& r = remap[F[f][k]];
      if (r < 0) {
        r = static_cast<int>(out.vertices.size());
        out.vertices.push_back(P[F[f][k]]);
      }
      t[k] = r;
    }
    out.triangles.push_back(t);
  }
  return out;
}

}  // namespace

int collapseToTarget(IndexedMesh& mesh, int targetTriangles, const ScalarField& field, double gradientStep) {
  EdgeCollapser collapser(mesh, field, gradientStep);
  collapser.run(targetTriangles);
  mesh = collapser.compacted();
  flipToImproveQuality(mesh);
  return static_cast<int>(mesh.triangles.size());
}

void flipToImproveQuality(IndexedMesh& mesh) {
  auto& P = mesh.vertices;
  auto& F = mesh.triangles;
  const int nv = static_cast<int>(P.size()), nf = static_cast<int>(F.size());
  auto key = [nv](int a, int b) { return int64_t(a) * nv + b; };
  auto unitNormal = [&](int a, int b, int c) -> Vector3d { return (P[b] - P[a]).cross(P[c] - P[a]).normalized(); };
  for (int sweep = 0; sweep < 4; ++sweep) {
    // Directed edge -> its triangle; valences.
    std::unordered_map<int64_t, int> faceOf;
    faceOf.reserve(3 * static_cast<size_t>(nf));
    std::vector<int> valence(nv, 0);
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) {
        faceOf[key(F[f][k], F[f][(k + 1) % 3])] = f;
        ++valence[F[f][k]];
      }
    std::vector<char> touched(nf, 0);
    int flips = 0;
    for (int f1 = 0; f1 < nf; ++f1)
      for (int k = 0; k < 3 && !touched[f1]; ++k) {
        // f1 = (a, b, c) and its neighbour f2 = (b, a, d) across ab.
        const int a = F[f1][k], b = F[f1][(k + 1) % 3], c = F[f1][(k + 2) % 3];
        const auto it = faceOf.find(key(b, a));
        if (it == faceOf.end()) continue;
        const int f2 = it->second;
        if (touched[f2] || f2 < f1) continue;
        int d = -1;
        for (int j = 0; j < 3; ++j)
          if (F[f2][j] != a && F[f2][j] != b) d = F[f2][j];
        if (d < 0 || d == c || valence[a] <= 3 || valence[b] <= 3) continue;
        if (faceOf.count(key(c, d)) || faceOf.count(key(d, c))) continue;  // would duplicate an edge
        const double before = std::min(triangleQuality(P[a], P[b], P[c]), triangleQuality(P[b], P[a], P[d]));
        const double after = std::min(triangleQuality(P[a], P[d], P[c]), triangleQuality(P[d], P[b], P[c]));
        if (!(after > before + 0.05)) continue;
        // Only where the two triangles are nearly coplanar (the flip must not
        // change the shape) and the new ones face the same way (no fold).
        const Vector3d n1 = unitNormal(a, b, c), n2 = unitNormal(b, a, d);
        if (!(n1.dot(n2) > 0.985)) continue;
        const Vector3d m1 = unitNormal(a, d, c), m2 = unitNormal(d, b, c);
        if (!(m1.dot(n1) > 0.9 && m2.dot(n1) > 0.9 && m1.dot(n2) > 0.9 && m2.dot(n2) > 0.9)) continue;
        F[f1] = {a, d, c};
        F[f2] = {d, b, c};
        faceOf.erase(key(a, b));
        faceOf.erase(key(b, a));
        faceOf[key(a, d)] = faceOf[key(d, c)] = faceOf[key(c, a)] = f1;
        faceOf[key(d, b)] = faceOf[key(b, c)] = faceOf[key(c, d)] = f2;
        --valence[a];
        --valence[b];
        ++valence[c];
        ++valence[d];
        touched[f1] = touched[f2] = 1;
        ++flips;
      }
    if (flips == 0) break;
  }
}

}  // namespace coseg::synthetic_detail
