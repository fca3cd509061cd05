// SPDX-License-Identifier: GPL-3.0-or-later
// Cut discrepancy (Chen et al. 2009, Sec. 4.1) with geodesic distances: the
// cut edges of each labeling are the sources of one Dijkstra solve along the
// mesh edges, and the other labeling's cut edges read the distance field.
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <string>

#include "coseg/errors.hpp"
#include "coseg/eval.hpp"

namespace coseg {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// Mean Euclidean distance from a point of the surface to the area centroid,
// integrated per triangle with the 3-point rule (exact for quadratics).
double meanDistanceToCentroid(const Mesh& mesh, const Eigen::VectorXd& area) {
  const double total = area.sum();
  if (!(total > 0)) return 0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (int t = 0; t < mesh.triangleCount(); ++t) {
    const Eigen::Vector3d g =
        (mesh.V.row(mesh.F(t, 0)) + mesh.V.row(mesh.F(t, 1)) + mesh.V.row(mesh.F(t, 2))).transpose() / 3.0;
    centroid += area[t] * g;
  }
  centroid /= total;
  double sum = 0;
  for (int t = 0; t < mesh.triangleCount(); ++t) {
    if (!(area[t] > 0)) continue;
    const Eigen::Vector3d p0 = mesh.V.row(mesh.F(t, 0)).transpose();
    const Eigen::Vector3d p1 = mesh.V.row(mesh.F(t, 1)).transpose();
    const Eigen::Vector3d p2 = mesh.V.row(mesh.F(t, 2)).transpose();
    const double r = ((4 * p0 + p1 + p2) / 6 - centroid).norm() + ((p0 + 4 * p1 + p2) / 6 - centroid).norm() +
                     ((p0 + p1 + 4 * p2) / 6 - centroid).norm();
    sum += area[t] * r / 3;
  }
  return sum / total;
}

}  // namespace

CutDistances::CutDistances(const Mesh& mesh)
    : vertexCount_(mesh.vertexCount()),
      inputFaceCount_(mesh.inputFaceCount),
      triangleInputFace_(mesh.inputFace.data(), mesh.inputFace.data() + mesh.inputFace.size()),
      triangleArea_(triangleAreas(mesh)) {
  // Undirected edges, grouped by their two vertices.
  struct HalfEdge {
    int u, v, triangle;
  };
  std::vector<HalfEdge> halfEdges;
  halfEdges.reserve(3 * static_cast<std::size_t>(mesh.triangleCount()));
  for (int t = 0; t < mesh.triangleCount(); ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.F(t, k), b = mesh.F(t, (k + 1) % 3);
      if (a != b) halfEdges.push_back({std::min(a, b), std::max(a, b), t});
    }
  std::sort(halfEdges.begin(), halfEdges.end(), [](const HalfEdge& x, const HalfEdge& y) {
    return x.u != y.u ? x.u < y.u : x.v != y.v ? x.v < y.v : x.triangle < y.triangle;
  });
  edgeTriangleOffset_.push_back(0);
  for (std::size_t i = 0; i < halfEdges.size();) {
    std::size_t j = i;
    for (; j < halfEdges.size() && halfEdges[j].u == halfEdges[i].u && halfEdges[j].v == halfEdges[i].v; ++j)
      edgeTriangle_.push_back(halfEdges[j].triangle);
    edgeTriangleOffset_.push_back(static_cast<int>(edgeTriangle_.size()));
    edgeU_.push_back(halfEdges[i].u);
    edgeV_.push_back(halfEdges[i].v);
    edgeLength_.push_back((mesh.V.row(halfEdges[i].u) - mesh.V.row(halfEdges[i].v)).norm());
    i = j;
  }
  // Vertex adjacency (CSR) through every edge.
  const int edges = static_cast<int>(edgeU_.size());
  vertexOffset_.assign(vertexCount_ + 1, 0);
  for (int e = 0; e < edges; ++e) {
    ++vertexOffset_[edgeU_[e] + 1];
    ++vertexOffset_[edgeV_[e] + 1];
  }
  for (int v = 0; v < vertexCount_; ++v) vertexOffset_[v + 1] += vertexOffset_[v];
  vertexNeighbor_.resize(2 * static_cast<std::size_t>(edges));
  vertexEdge_.resize(vertexNeighbor_.size());
  std::vector<int> fill(vertexOffset_.begin(), vertexOffset_.end() - 1);
  for (int e = 0; e < edges; ++e) {
    vertexNeighbor_[fill[edgeU_[e]]] = edgeV_[e];
    vertexEdge_[fill[edgeU_[e]]++] = e;
    vertexNeighbor_[fill[edgeV_[e]]] = edgeU_[e];
    vertexEdge_[fill[edgeV_[e]]++] = e;
  }
  averageRadius_ = meanDistanceToCentroid(mesh, triangleArea_);
}

CutDistances::Cut CutDistances::cut(const Eigen::VectorXi& labels, const Eigen::VectorXi& scored) const {
  if (labels.size() != inputFaceCount_ || (scored.size() != 0 && scored.size() != inputFaceCount_))
    throw InvalidInput("CutDistances::cut: " + std::to_string(labels.size()) + " labels and " +
                       std::to_string(scored.size()) + " scored flags for a mesh of " +
                       std::to_string(inputFaceCount_) + " input faces");
  const auto counts = [&](int t) {
    return triangleArea_[t] > 0 && (scored.size() == 0 || scored[triangleInputFace_[t]] >= 0);
  };
  Cut result;
  for (std::size_t e = 0; e + 1 < edgeTriangleOffset_.size(); ++e) {
    // Cut where any two of its counted triangles carry different labels.
    int first = -1;
    bool differs = false;
    for (int k = edgeTriangleOffset_[e]; k < edgeTriangleOffset_[e + 1] && !differs; ++k) {
      const int t = edgeTriangle_[k];
      if (!counts(t)) continue;
      const int label = labels[triangleInputFace_[t]];
      if (first < 0)
        first = t;
      else
        differs = label != labels[triangleInputFace_[first]];
    }
    if (differs) result.edges.push_back(static_cast<int>(e));
  }
  if (result.edges.empty()) return result;

  // Dijkstra from every vertex of the cut; ties in the queue are broken by
  // vertex index, so the field does not depend on anything but the input.
  result.distance = Eigen::VectorXd::Constant(vertexCount_, kInfinity);
  using Entry = std::pair<double, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
  for (const int e : result.edges)
    for (const int v : {edgeU_[e], edgeV_[e]})
      if (result.distance[v] != 0) {
        result.distance[v] = 0;
        queue.push({0.0, v});
      }
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > result.distance[v]) continue;
    for (int k = vertexOffset_[v]; k < vertexOffset_[v + 1]; ++k) {
      const int u = vertexNeighbor_[k];
      const double through = d + edgeLength_[vertexEdge_[k]];
      if (through < result.distance[u]) {
        result.distance[u] = through;
        queue.push({through, u});
      }
    }
  }
  return result;
}

double CutDistances::directional(const Cut& from, const Cut& to) const {
  // Linear along each edge between its vertices' distances: the edge's mean
  // is the mean of its two ends.
  double weighted = 0, length = 0;
  for (const int e : from.edges) {
    const double a = to.distance[edgeU_[e]], b = to.distance[edgeV_[e]];
    if (!std::isfinite(a) || !std::isfinite(b)) continue;
    weighted += edgeLength_[e] * (a + b) / 2;
    length += edgeLength_[e];
  }
  return length > 0 ? weighted / length : kNotScored;
}

double CutDistances::discrepancy(const Cut& a, const Cut& b) const {
  if (a.edges.empty() && b.edges.empty()) return 0;
  if (a.edges.empty() || b.edges.empty() || !(averageRadius_ > 0)) return kNotScored;
  return (directional(a, b) + directional(b, a)) / averageRadius_;
}

double cutDiscrepancy(const Mesh& mesh, const Eigen::VectorXi& truth, const Eigen::VectorXi& predicted) {
  if (truth.size() != mesh.inputFaceCount || predicted.size() != mesh.inputFaceCount)
    throw InvalidInput("cutDiscrepancy: truth has " + std::to_string(truth.size()) + " entries, predicted " +
                       std::to_string(predicted.size()) + ", mesh '" + mesh.source + "' has " +
                       std::to_string(mesh.inputFaceCount) + " input faces");
  const CutDistances cuts(mesh);
  return cuts.discrepancy(cuts.cut(truth, truth), cuts.cut(predicted, truth));
}

}  // namespace coseg
