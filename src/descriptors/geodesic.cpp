// SPDX-License-Identifier: GPL-3.0-or-later
#include "coseg/geodesic.hpp"

#include <Eigen/SparseCholesky>
#include <tbb/task_group.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "coseg/errors.hpp"
#include "descriptors/cotan_laplacian.hpp"

namespace coseg {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}

struct HeatGeodesics::Impl {
  Mesh mesh;  // V and F only, for the orphan fallback and sizes
  detail::CotanOperators ops;
  double t = 0;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> heat;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> poisson;
};

HeatGeodesics::HeatGeodesics(const Mesh& mesh, const HeatGeodesicsOptions& options)
    : impl_(std::make_unique<Impl>()) {
  if (!(options.timeFactor > 0) || !std::isfinite(options.timeFactor))
    throw InvalidInput("HeatGeodesicsOptions.timeFactor must be finite and > 0, got " +
                       std::to_string(options.timeFactor));
  impl_->mesh.V = mesh.V;
  impl_->mesh.F = mesh.F;
  impl_->mesh.source = mesh.source;
  impl_->ops = detail::buildCotanOperators(mesh);
  const auto& ops = impl_->ops;
  if (ops.componentCount == 0)
    throw InvalidInput("mesh '" + mesh.source + "' has no non-degenerate triangle: geodesics undefined");
  impl_->t = options.timeFactor * ops.meanEdgeLength * ops.meanEdgeLength;
  // The two factorizations are independent: run them side by side.
  tbb::task_group tasks;
  tasks.run([&] { impl_->heat.compute(detail::assembleSystem(ops, 1.0, impl_->t, false)); });
  impl_->poisson.compute(detail::assembleSystem(ops, 0.0, 1.0, true));
  tasks.wait();
  if (impl_->heat.info() != Eigen::Success)
    throw SolverError("mesh '" + mesh.source + "': factorization of the heat operator M + tL failed");
  if (impl_->poisson.info() != Eigen::Success)
    throw SolverError("mesh '" + mesh.source + "': factorization of the pinned cotangent Laplacian failed");
}

HeatGeodesics::~HeatGeodesics() = default;
HeatGeodesics::HeatGeodesics(HeatGeodesics&&) noexcept = default;
HeatGeodesics& HeatGeodesics::operator=(HeatGeodesics&&) noexcept = default;

int HeatGeodesics::vertexCount() const { return impl_->ops.vertexCount; }
int HeatGeodesics::faceCount() const { return impl_->ops.faceCount; }
int HeatGeodesics::componentCount() const { return impl_->ops.componentCount; }
const Eigen::VectorXi& HeatGeodesics::faceComponent() const { return impl_->ops.faceComponent; }
double HeatGeodesics::heatTime() const { return impl_->t; }
const detail::CotanOperators& HeatGeodesics::operators() const { return impl_->ops; }

Eigen::VectorXd HeatGeodesics::solveLaplacian(const Eigen::VectorXd& b) const {
  const auto& ops = impl_->ops;
  if (b.size() != ops.vertexCount)
    throw InvalidInput("HeatGeodesics::solveLaplacian: right-hand side has " + std::to_string(b.size()) +
                       " entries, mesh has " + std::to_string(ops.vertexCount) + " vertices");
  Eigen::VectorXd rhs = b;
  for (int v : ops.pin) rhs[v] = 0;
  for (int v = 0; v < ops.vertexCount; ++v)
    if (ops.vertexComponent[v] < 0) rhs[v] = 0;
  return impl_->poisson.solve(rhs);
}

Eigen::VectorXd HeatGeodesics::toFaces(const Eigen::VectorXd& vertexDistances) const {
  if (vertexDistances.size() != vertexCount())
    throw InvalidInput("HeatGeodesics::toFaces: field has " + std::to_string(vertexDistances.size()) +
                       " entries, mesh has " + std::to_string(vertexCount()) + " vertices");
  return detail::vertexToFaceMean(impl_->mesh.F, vertexDistances);
}

Eigen::VectorXd HeatGeodesics::distancesFrom(int vertex) const {
  if (vertex < 0 || vertex >= vertexCount())
    throw InvalidInput("HeatGeodesics::distancesFrom: vertex " + std::to_string(vertex) +
                       " out of range [0, " + std::to_string(vertexCount()) + ")");
  if (impl_->ops.vertexComponent[vertex] < 0)
    throw InvalidInput("HeatGeodesics::distancesFrom: vertex " + std::to_string(vertex) +
                       " touches no non-degenerate triangle");
  Eigen::VectorXd delta = Eigen::VectorXd::Zero(vertexCount());
  Eigen::VectorXd sourceOffset = Eigen::VectorXd::Constant(vertexCount(), -1.0);
  delta[vertex] = 1;
  sourceOffset[vertex] = 0;
  return solve(delta, sourceOffset);
}

Eigen::VectorXd HeatGeodesics::distancesFromFaces(const std::vector<int>& faces) const {
  if (faces.empty()) throw InvalidInput("HeatGeodesics::distancesFromFaces: no source face");
  Eigen::VectorXd delta = Eigen::VectorXd::Zero(vertexCount());
  // sourceOffset[v]: distance of source vertex v to the centroid of its
  // source face (the nearest one if several): the field is anchored so that
  // the source vertices carry it on average, i.e. it measures from the
  // centroids. The heat source (1/3 on each corner) is the finite-element
  // point source at the centroid, so the direction field already is.
  Eigen::VectorXd sourceOffset = Eigen::VectorXd::Constant(vertexCount(), -1.0);
  for (int f : faces) {
    if (f < 0 || f >= faceCount())
      throw InvalidInput("HeatGeodesics::distancesFromFaces: face " + std::to_string(f) + " out of range [0, " +
                         std::to_string(faceCount()) + ")");
    const auto& F = impl_->mesh.F;
    const auto& V = impl_->mesh.V;
    const Eigen::RowVector3d centroid = (V.row(F(f, 0)) + V.row(F(f, 1)) + V.row(F(f, 2))) / 3.0;
    for (int k = 0; k < 3; ++k) {
      const int v = F(f, k);
      if (impl_->ops.vertexComponent[v] < 0) continue;
      delta[v] = 1;
      const double offset = (V.row(v) - centroid).norm();
      sourceOffset[v] = sourceOffset[v] < 0 ? offset : std::min(sourceOffset[v], offset);
    }
  }
  return solve(delta, sourceOffset);
}

Eigen::VectorXd HeatGeodesics::solve(const Eigen::VectorXd& heatSource, const Eigen::VectorXd& sourceOffset) const {
  const auto& ops = impl_->ops;
  const auto& F = impl_->mesh.F;
  const int nv = ops.vertexCount;
  Eigen::VectorXd rhs = heatSource;
  for (int v = 0; v < nv; ++v)
    if (ops.vertexComponent[v] < 0) rhs[v] = 0;
  const Eigen::VectorXd u = impl_->heat.solve(rhs);

  // Crane eq. 6-7: normalized gradient, then its weak divergence b_i = sum_f A_f X_f . grad(hat_i).
  Eigen::VectorXd b = Eigen::VectorXd::Zero(nv);
  for (int f = 0; f < ops.faceCount; ++f) {
    if (!ops.faceUsed[f]) continue;
    const auto g = ops.hatGradient.row(f);
    Eigen::Vector3d grad = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) grad += u[F(f, k)] * g.segment<3>(3 * k).transpose();
    const double norm = grad.norm();
    if (!(norm > 0) || !std::isfinite(norm)) continue;  // heat underflow: no direction here
    const Eigen::Vector3d X = -grad / norm;
    for (int k = 0; k < 3; ++k) b[F(f, k)] += ops.faceArea[f] * X.dot(g.segment<3>(3 * k).transpose());
  }
  Eigen::VectorXd phi = solveLaplacian(b);

  // Shift each component so that its source vertices carry their offsets
  // (0 for a vertex source) on average.
  std::vector<double> shift(ops.componentCount, 0.0);
  std::vector<int> sources(ops.componentCount, 0);
  for (int v = 0; v < nv; ++v) {
    const int c = ops.vertexComponent[v];
    if (c < 0 || sourceOffset[v] < 0) continue;
    shift[c] += phi[v] - sourceOffset[v];
    ++sources[c];
  }
  for (int c = 0; c < ops.componentCount; ++c) shift[c] = sources[c] > 0 ? shift[c] / sources[c] : kInf;
  for (int v = 0; v < nv; ++v) {
    const int c = ops.vertexComponent[v];
    if (c < 0 || !std::isfinite(shift[c])) {
      phi[v] = kInf;
    } else {
      phi[v] = std::max(0.0, phi[v] - shift[c]);
      if (!std::isfinite(phi[v])) phi[v] = kInf;
    }
  }
  detail::fillOrphans(impl_->mesh, ops, phi, true);
  return phi;
}

GeodesicSamples farthestPointSamples(const HeatGeodesics& geodesics, const DualGraph& dual,
                                     const GeodesicSamplingOptions& options) {
  if (options.count < 1)
    throw InvalidInput("GeodesicSamplingOptions.count must be >= 1, got " + std::to_string(options.count));
  if (options.minPerComponent < 1)
    throw InvalidInput("GeodesicSamplingOptions.minPerComponent must be >= 1, got " +
                       std::to_string(options.minPerComponent));
  const int nt = geodesics.faceCount();
  if (dual.nodeCount() != nt)
    throw InvalidInput("farthestPointSamples: dual graph has " + std::to_string(dual.nodeCount()) +
                       " nodes, mesh has " + std::to_string(nt) + " faces");
  const Eigen::VectorXi& comp = geodesics.faceComponent();
  const int nc = geodesics.componentCount();

  // Component areas, centroids and candidate faces (positive area).
  std::vector<double> compArea(nc, 0.0);
  std::vector<Eigen::Vector3d> compCentroid(nc, Eigen::Vector3d::Zero());
  std::vector<int> candidates(nc, 0);
  double total = 0;
  for (int f = 0; f < nt; ++f) {
    const int c = comp[f];
    if (c < 0 || !(dual.area[f] > 0)) continue;
    compArea[c] += dual.area[f];
    compCentroid[c] += dual.area[f] * dual.centroid.row(f).transpose();
    ++candidates[c];
    total += dual.area[f];
  }
  std::vector<int> want(nc, 0);
  int rounds = 0;
  for (int c = 0; c < nc; ++c) {
    if (candidates[c] == 0) continue;
    compCentroid[c] /= compArea[c];
    const int share = static_cast<int>(std::lround(options.count * compArea[c] / total));
    want[c] = std::min(candidates[c], std::max(options.minPerComponent, share));
    rounds = std::max(rounds, want[c]);
  }

  GeodesicSamples out;
  out.faceComponent = comp;
  out.sampleAt = Eigen::MatrixXi::Constant(nc, rounds, -1);
  out.distance = Eigen::MatrixXd::Constant(nt, rounds, kInf);
  Eigen::VectorXd nearest = Eigen::VectorXd::Constant(nt, kInf);
  int done = 0;
  for (int r = 0; r < rounds; ++r) {
    // Pick one face per component still short of samples.
    std::vector<int> pick(nc, -1);
    std::vector<double> best(nc, -1.0);
    for (int f = 0; f < nt; ++f) {
      const int c = comp[f];
      if (c < 0 || want[c] <= r || !(dual.area[f] > 0)) continue;
      const double score =
          r == 0 ? (dual.centroid.row(f).transpose() - compCentroid[c]).squaredNorm() : nearest[f];
      // Near-ties (within a relative 1e-9) go to the lowest face index, so
      // that rounding (a mesh in other units, say) does not move a sample.
      if (score > best[c] * (1 + 1e-9)) {
        best[c] = score;
        pick[c] = f;
      }
    }
    std::vector<int> sources;
    for (int c = 0; c < nc; ++c)
      if (pick[c] >= 0) {
        sources.push_back(pick[c]);
        out.sampleAt(c, r) = static_cast<int>(out.face.size());
        out.face.push_back(pick[c]);
        out.component.push_back(c);
        out.round.push_back(r);
      }
    if (sources.empty()) break;
    done = r + 1;
    const Eigen::VectorXd d = geodesics.toFaces(geodesics.distancesFromFaces(sources));
    for (int f = 0; f < nt; ++f) {
      const int c = comp[f];
      if (c < 0 || pick[c] < 0) continue;
      out.distance(f, r) = d[f];
      nearest[f] = std::min(nearest[f], d[f]);
    }
  }
  if (done < rounds) {
    out.distance.conservativeResize(nt, done);
    out.sampleAt.conservativeResize(nc, done);
  }
  const int S = static_cast<int>(out.face.size());

  // Geodesic Voronoi cells: each face goes to its nearest sample.
  out.cellArea = Eigen::VectorXd::Zero(S);
  for (int f = 0; f < nt; ++f) {
    if (comp[f] < 0) continue;
    int bestSample = -1;
    double bestDistance = kInf;
    for (int r = 0; r < done; ++r) {
      const int s = out.sampleAt(comp[f], r);
      if (s < 0) continue;
      if (bestSample < 0 || out.distance(f, r) < bestDistance) {
        bestSample = s;
        bestDistance = out.distance(f, r);
      }
    }
    if (bestSample >= 0) out.cellArea[bestSample] += dual.area[f];
  }
  return out;
}

}  // namespace coseg
