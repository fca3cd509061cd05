// SPDX-License-Identifier: GPL-3.0-or-later
// The shape diameter function (Shapira, Shamir, Cohen-Or 2008); see sdf.hpp.
#include "coseg/sdf.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "coseg/errors.hpp"

namespace coseg {

namespace {

constexpr double kPi = 3.14159265358979323846;

void validate(const SdfOptions& o) {
  if (!(o.coneAngleDegrees > 0 && o.coneAngleDegrees < 180))
    throw InvalidInput("sdf: coneAngleDegrees is " + std::to_string(o.coneAngleDegrees) + ", expected in (0, 180)");
  if (o.rayCount < 1) throw InvalidInput("sdf: rayCount is " + std::to_string(o.rayCount) + ", expected >= 1");
  if (!(o.outlierDeviations > 0))
    throw InvalidInput("sdf: outlierDeviations is " + std::to_string(o.outlierDeviations) + ", expected > 0");
  if (!(o.relativeTnear >= 0) || !std::isfinite(o.relativeTnear))
    throw InvalidInput("sdf: relativeTnear is " + std::to_string(o.relativeTnear) + ", expected finite and >= 0");
  if (o.smoothingIterations < 0)
    throw InvalidInput("sdf: smoothingIterations is " + std::to_string(o.smoothingIterations) + ", expected >= 0");
  if (!(o.smoothingRangeSigma > 0) || !std::isfinite(o.smoothingRangeSigma))
    throw InvalidInput("sdf: smoothingRangeSigma is " + std::to_string(o.smoothingRangeSigma) + ", expected > 0");
  if (!(o.logAlpha > 0) || !std::isfinite(o.logAlpha))
    throw InvalidInput("sdf: logAlpha is " + std::to_string(o.logAlpha) + ", expected > 0");
}

double medianOf(std::vector<double> values) {
  const size_t n = values.size();
  std::sort(values.begin(), values.end());
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

// Faces per ray batch: bounds the memory of the ray arrays (30 rays x 2048
// faces x 6 doubles = 3 MB, reused) without changing any result.
constexpr int kFacesPerBatch = 2048;
// Rays are laid out so that each run of kCoherent consecutive rays has the
// same pattern index on kCoherent consecutive faces: neighbouring faces have
// similar normals, so such a run is nearly parallel and traverses the BVH as
// one coherent packet. (The layout changes speed, never a result.)
constexpr int kCoherent = 8;

}  // namespace

SdfConeRays sdfConeRays(const SdfOptions& options) {
  validate(options);
  const int n = options.rayCount;
  const double halfAngle = 0.5 * options.coneAngleDegrees * kPi / 180.0;
  const double capHeight = 1.0 - std::cos(halfAngle);
  // Golden-angle spiral: consecutive rays turn by 137.5 degrees, so any
  // prefix of the pattern is spread evenly in azimuth.
  const double goldenAngle = kPi * (3.0 - std::sqrt(5.0));
  SdfConeRays rays;
  rays.directions.resize(n, 3);
  rays.weights.resize(n);
  for (int i = 0; i < n; ++i) {
    // Uniform in solid angle over the cap: cos(theta) evenly spaced, with a
    // half-step offset so that no ray lies on the axis (where 1/theta would
    // be infinite) and the outermost stays inside the cone.
    const double cosTheta = 1.0 - (i + 0.5) / n * capHeight;
    const double theta = std::acos(cosTheta);
    const double sinTheta = std::sin(theta);
    const double phi = goldenAngle * i;
    rays.directions.row(i) << sinTheta * std::cos(phi), sinTheta * std::sin(phi), cosTheta;
    rays.weights(i) = options.inverseAngleWeights ? 1.0 / theta : 1.0;
  }
  return rays;
}

Eigen::VectorXd shapeDiameter(const Mesh& mesh, const DualGraph& dual, const SdfOptions& options) {
  validate(options);
  const RayCaster caster(mesh);
  return shapeDiameter(mesh, dual, caster, options);
}

namespace {

// The robust mean length of the rays of every face's inward cone (Shapira
// et al.'s SDF before smoothing), in batches of faces; `valued` marks the
// faces that got one (a degenerate face casts nothing, a ray may miss).
void castCones(const Mesh& mesh, const DualGraph& dual, const RayCaster& caster, const SdfOptions& options,
               const SdfConeRays& cone, double diagonal, Eigen::VectorXd& raw, std::vector<char>& valued) {
  const int nt = mesh.triangleCount();
  const int nr = options.rayCount;
  const Eigen::VectorXd tnear = Eigen::VectorXd::Constant(1, options.relativeTnear * diagonal);
  const bool keepAll = !std::isfinite(options.outlierDeviations);
  raw = Eigen::VectorXd::Zero(nt);
  valued.assign(static_cast<size_t>(nt), 0);

  Eigen::MatrixXd origins, directions;
  std::vector<char> casts;
  for (int first = 0; first < nt; first += kFacesPerBatch) {
    const int count = std::min(kFacesPerBatch, nt - first);
    origins.resize(static_cast<Eigen::Index>(count) * nr, 3);
    directions.resize(static_cast<Eigen::Index>(count) * nr, 3);
    casts.assign(static_cast<size_t>(count), 0);
    auto rayIndex = [&](int k, int i) {
      const int group = k / kCoherent * kCoherent;
      const int size = std::min(kCoherent, count - group);
      return static_cast<Eigen::Index>(group) * nr + static_cast<Eigen::Index>(i) * size + (k - group);
    };
    tbb::parallel_for(tbb::blocked_range<int>(0, count, 256), [&](const tbb::blocked_range<int>& range) {
      for (int k = range.begin(); k < range.end(); ++k) {
        const int t = first + k;
        const Eigen::Vector3d normal = dual.normal.row(t).transpose();
        const Eigen::Vector3d centroid = dual.centroid.row(t).transpose();
        const Eigen::Vector3d axis = -normal;
        // The frame's first tangent points from the centroid to the face's
        // first vertex, so the ray pattern turns with the mesh: the SDF of a
        // rotated mesh is the rotated SDF (up to float rounding).
        Eigen::Vector3d tangent = mesh.V.row(mesh.F(t, 0)).transpose() - centroid;
        tangent -= tangent.dot(axis) * axis;
        const double tangentNorm = tangent.norm();
        // Degenerate faces (zero normal) cast nothing; they are valued from
        // their neighbours below.
        casts[k] = normal.squaredNorm() > 0.5 && tangentNorm > 0;
        if (casts[k]) tangent /= tangentNorm;
        const Eigen::Vector3d bitangent = axis.cross(tangent);
        for (int i = 0; i < nr; ++i) {
          const Eigen::Index r = rayIndex(k, i);
          origins.row(r) = centroid.transpose();
          if (casts[k]) {
            directions.row(r) = (cone.directions(i, 0) * tangent + cone.directions(i, 1) * bitangent +
                                 cone.directions(i, 2) * axis)
                                    .transpose();
          } else {
            directions.row(r) << 0, 0, 1;  // cast but ignored
          }
        }
      }
    });
    const RayHits hits = caster.cast(origins, directions, tnear);

    tbb::parallel_for(tbb::blocked_range<int>(0, count, 256), [&](const tbb::blocked_range<int>& range) {
      std::vector<double> lengths, weights;
      for (int k = range.begin(); k < range.end(); ++k) {
        if (!casts[k]) continue;
        const int t = first + k;
        lengths.clear();
        weights.clear();
        for (int i = 0; i < nr; ++i) {
          const Eigen::Index r = rayIndex(k, i);
          const int h = hits.triangle(r);
          if (h < 0) continue;  // miss: open mesh
          // Shapira's check: the ray must leave the solid through the hit
          // face, whose outward normal then points along the ray.
          if (dual.normal.row(h).dot(directions.row(r)) <= 0) continue;
          lengths.push_back(hits.distance(r));
          weights.push_back(cone.weights(i));
        }
        if (lengths.empty()) continue;
        const size_t m = lengths.size();
        const double median = medianOf(lengths);
        double mean = 0;
        for (double l : lengths) mean += l;
        mean /= static_cast<double>(m);
        double variance = 0;
        for (double l : lengths) variance += (l - mean) * (l - mean);
        const double band = options.outlierDeviations * std::sqrt(variance / static_cast<double>(m));
        double sum = 0, weightSum = 0;
        for (size_t j = 0; j < m; ++j) {
          if (keepAll || std::abs(lengths[j] - median) <= band) {
            sum += weights[j] * lengths[j];
            weightSum += weights[j];
          }
        }
        raw(t) = weightSum > 0 ? sum / weightSum : median;
        valued[static_cast<size_t>(t)] = 1;
      }
    });
  }
}

void fillUnvalued(const Mesh& mesh, double diagonal, Eigen::VectorXd& raw, std::vector<char>& valued) {
  const int nt = mesh.triangleCount();
  // Faces without a value (every ray missed or was rejected, or degenerate):
  // spread values from faces sharing a vertex, one ring per round (Jacobi, so
  // the result does not depend on the face order).
  if (std::find(valued.begin(), valued.end(), 0) == valued.end()) return;
  {
    const int nv = mesh.vertexCount();
    std::vector<int> vertexOffset(static_cast<size_t>(nv) + 1, 0), vertexFaces(static_cast<size_t>(nt) * 3);
    for (int t = 0; t < nt; ++t)
      for (int c = 0; c < 3; ++c) ++vertexOffset[static_cast<size_t>(mesh.F(t, c)) + 1];
    for (int v = 0; v < nv; ++v) vertexOffset[v + 1] += vertexOffset[v];
    std::vector<int> cursor(vertexOffset.begin(), vertexOffset.end() - 1);
    for (int t = 0; t < nt; ++t)
      for (int c = 0; c < 3; ++c) vertexFaces[static_cast<size_t>(cursor[mesh.F(t, c)]++)] = t;

    std::vector<double> fromRays;
    for (int t = 0; t < nt; ++t)
      if (valued[t]) fromRays.push_back(raw(t));
    bool changed = true;
    while (changed) {
      changed = false;
      std::vector<char> next = valued;
      Eigen::VectorXd nextRaw = raw;
      for (int t = 0; t < nt; ++t) {
        if (valued[t]) continue;
        double sum = 0;
        int count = 0;
        for (int c = 0; c < 3; ++c) {
          const int v = mesh.F(t, c);
          for (int j = vertexOffset[v]; j < vertexOffset[v + 1]; ++j) {
            const int s = vertexFaces[j];
            if (valued[s]) sum += raw(s), ++count;
          }
        }
        if (count > 0) {
          nextRaw(t) = sum / count;
          next[t] = 1;
          changed = true;
        }
      }
      valued.swap(next);
      raw.swap(nextRaw);
    }
    // A component no ray measured (a flat sheet, an isolated degenerate
    // face): the median of the shape, or, with no measurement at all, the
    // bounding-box diagonal (the largest thickness the shape could have).
    const double fallback = fromRays.empty() ? diagonal : medianOf(fromRays);
    for (int t = 0; t < nt; ++t)
      if (!valued[t]) raw(t) = fallback;
  }
}

void smoothBilateral(const DualGraph& dual, const SdfOptions& options, Eigen::VectorXd& raw) {
  const int nt = dual.nodeCount();
  // Bilateral smoothing over edge-neighbours (Jacobi; see SdfOptions).
  for (int iteration = 0; iteration < options.smoothingIterations; ++iteration) {
    Eigen::VectorXd smoothed(nt);
    tbb::parallel_for(tbb::blocked_range<int>(0, nt, 1024), [&](const tbb::blocked_range<int>& range) {
      for (int t = range.begin(); t < range.end(); ++t) {
        const double own = raw(t);
        const double sigma = options.smoothingRangeSigma * own;
        double sum = dual.area(t) * own, weightSum = dual.area(t);
        if (sigma > 0) {
          for (int j = dual.offset[t]; j < dual.offset[t + 1]; ++j) {
            const int s = dual.neighbor[j];
            const double difference = raw(s) - own;
            const double w = dual.area(s) * std::exp(-difference * difference / (2 * sigma * sigma));
            sum += w * raw(s);
            weightSum += w;
          }
        }
        smoothed(t) = weightSum > 0 ? sum / weightSum : own;
      }
    });
    raw.swap(smoothed);
  }
}

// The scale normalization and Shapira's log normalization (SdfOptions).
Eigen::VectorXd normalizeSdf(const Mesh& mesh, const DualGraph& dual, const SdfOptions& options, double diagonal,
                             const Eigen::VectorXd& raw) {
  const int nt = mesh.triangleCount();
  double scale = 1;
  switch (options.scale) {
    case SdfScale::None: scale = 1; break;
    case SdfScale::BoundingBoxDiagonal: scale = diagonal; break;
    case SdfScale::SqrtArea: scale = std::sqrt(dual.totalArea); break;
  }
  if (!(scale > 0) || !std::isfinite(scale))
    throw InvalidInput("sdf: mesh '" + mesh.source + "' has zero size (bounding-box diagonal or area), cannot normalize");
  Eigen::VectorXd sdf = raw / scale;

  if (options.logNormalize) {
    // Shapira, section 3.1: normalize to [0, 1], then log-scale so that thin
    // parts (small SDF) keep more resolution than thick ones.
    const double lo = sdf.minCoeff(), hi = sdf.maxCoeff();
    const double range = hi - lo;
    const double alpha = options.logAlpha;
    for (int t = 0; t < nt; ++t) {
      const double unit = range > 0 ? (sdf(t) - lo) / range : 0.0;
      sdf(t) = std::log(unit * alpha + 1) / std::log(alpha + 1);
    }
  }
  return sdf;
}

}  // namespace

Eigen::VectorXd shapeDiameter(const Mesh& mesh, const DualGraph& dual, const RayCaster& caster,
                              const SdfOptions& options) {
  const SdfConeRays cone = sdfConeRays(options);
  const int nt = mesh.triangleCount();
  if (nt == 0) throw InvalidInput("sdf: mesh '" + mesh.source + "' has no triangles");
  if (dual.nodeCount() != nt || dual.normal.rows() != nt || dual.centroid.rows() != nt)
    throw InvalidInput("sdf: dual graph has " + std::to_string(dual.nodeCount()) + " nodes, mesh '" + mesh.source +
                       "' has " + std::to_string(nt) + " triangles");
  if (caster.triangleCount() != nt)
    throw InvalidInput("sdf: ray caster has " + std::to_string(caster.triangleCount()) + " triangles, mesh '" +
                       mesh.source + "' has " + std::to_string(nt));

  const double diagonal = boundingBoxDiagonal(mesh);
  Eigen::VectorXd raw;
  std::vector<char> valued;
  castCones(mesh, dual, caster, options, cone, diagonal, raw, valued);
  fillUnvalued(mesh, diagonal, raw, valued);
  smoothBilateral(dual, options, raw);
  return normalizeSdf(mesh, dual, options, diagonal, raw);
}

}  // namespace coseg
