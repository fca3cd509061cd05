// SPDX-License-Identifier: GPL-3.0-or-later
// The ray caster and the shape diameter function on procedural shapes with
// known answers.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "coseg/dual_graph.hpp"
#include "coseg/errors.hpp"
#include "coseg/mesh.hpp"
#include "coseg/ray_caster.hpp"
#include "coseg/sdf.hpp"
#include "descriptors/shapes.hpp"

namespace {

using coseg::Mesh;
constexpr double kPi = 3.14159265358979323846;

// ---------------------------------------------------------------- shapes

// An icosphere of `radius` around `center` (tests/descriptors/shapes.hpp):
// 20 * 4^levels triangles, counter-clockwise seen from outside.
Mesh icosphere(double radius, int levels, const Eigen::Vector3d& center = Eigen::Vector3d::Zero()) {
  Mesh m = coseg::shapes::icosphere(levels, radius);
  m.V.rowwise() += center.transpose();
  return m;
}

// Cylinder of radius r along z from 0 to length, `segments` around, `rings`
// along; with flat capping fans when `capped`.
Mesh cylinder(double r, double length, int segments, int rings, bool capped) {
  const int nv = segments * (rings + 1) + (capped ? 2 : 0);
  Eigen::MatrixXd V(nv, 3);
  for (int j = 0; j <= rings; ++j)
    for (int i = 0; i < segments; ++i) {
      const double a = 2 * kPi * i / segments;
      V.row(j * segments + i) << r * std::cos(a), r * std::sin(a), length * j / rings;
    }
  std::vector<Eigen::Vector3i> f;
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < segments; ++i) {
      const int a = j * segments + i, b = j * segments + (i + 1) % segments;
      const int c = a + segments, d = b + segments;
      f.push_back({a, b, d});
      f.push_back({a, d, c});
    }
  if (capped) {
    const int bottom = segments * (rings + 1), top = bottom + 1;
    V.row(bottom) << 0, 0, 0;
    V.row(top) << 0, 0, length;
    for (int i = 0; i < segments; ++i) {
      const int i1 = (i + 1) % segments;
      f.push_back({bottom, i1, i});
      f.push_back({top, rings * segments + i, rings * segments + i1});
    }
  }
  Eigen::MatrixXi F(f.size(), 3);
  for (size_t i = 0; i < f.size(); ++i) F.row(i) = f[i].transpose();
  return coseg::makeMesh(V, F, capped ? "capped cylinder" : "open cylinder");
}

// Keeps the faces of `mesh` for which keep(centroid) holds (vertices compacted).
template <class Keep>
Mesh subset(const Mesh& mesh, Keep keep) {
  std::vector<int> remap(mesh.vertexCount(), -1);
  std::vector<Eigen::Vector3i> f;
  std::vector<Eigen::Vector3d> v;
  for (int t = 0; t < mesh.triangleCount(); ++t) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) c += mesh.V.row(mesh.F(t, k)).transpose() / 3.0;
    if (!keep(c)) continue;
    Eigen::Vector3i tri;
    for (int k = 0; k < 3; ++k) {
      int& m = remap[mesh.F(t, k)];
      if (m < 0) {
        m = static_cast<int>(v.size());
        v.push_back(mesh.V.row(mesh.F(t, k)).transpose());
      }
      tri[k] = m;
    }
    f.push_back(tri);
  }
  Eigen::MatrixXd V(v.size(), 3);
  Eigen::MatrixXi F(f.size(), 3);
  for (size_t i = 0; i < v.size(); ++i) V.row(i) = v[i].transpose();
  for (size_t i = 0; i < f.size(); ++i) F.row(i) = f[i].transpose();
  return coseg::makeMesh(V, F, mesh.source + " subset");
}

Mesh concatenate(const Mesh& a, const Mesh& b) {
  Eigen::MatrixXd V(a.vertexCount() + b.vertexCount(), 3);
  Eigen::MatrixXi F(a.triangleCount() + b.triangleCount(), 3);
  V << a.V, b.V;
  F << a.F, (b.F.array() + a.vertexCount()).matrix();
  return coseg::makeMesh(V, F, "two components");
}

Mesh unitCube() {
  Eigen::MatrixXd V(8, 3);
  for (int i = 0; i < 8; ++i) V.row(i) << (i & 1), (i >> 1) & 1, (i >> 2) & 1;
  Eigen::MatrixXi F(12, 3);
  F << 0, 2, 1, 1, 2, 3,  // z = 0 (outward -z)
      4, 5, 6, 5, 7, 6,   // z = 1
      0, 1, 4, 1, 5, 4,   // y = 0
      2, 6, 3, 3, 6, 7,   // y = 1
      0, 4, 2, 2, 4, 6,   // x = 0
      1, 3, 5, 3, 7, 5;   // x = 1
  return coseg::makeMesh(V, F, "unit cube");
}

coseg::SdfOptions rawOptions() {
  coseg::SdfOptions o;
  o.scale = coseg::SdfScale::None;
  o.logNormalize = false;
  return o;
}

// ---------------------------------------------------------------- ray caster

TEST(RayCaster, UnitCubeDistancesByHand) {
  const Mesh cube = unitCube();
  const coseg::RayCaster caster(cube);
  EXPECT_EQ(caster.triangleCount(), 12);
  Eigen::MatrixXd o(6, 3), d(6, 3);
  o << 0.5, 0.5, 0.5,  // from the center to +x: 0.5, face x = 1
      -1, 0.5, 0.25,   // from outside through x = 0: 1.0
      0.5, 0.5, 0.5,   // diagonal (unnormalized) into the edge x = y = 1: sqrt(0.5)
      2, 2, 2,         // pointing away: miss
      0.25, 0.75, 0.5, // straight down to z = 0: 0.5
      -1, 0.5, 0.25;   // same as ray 1 but tnear skips x = 0: hits x = 1 at 2.0
  d << 1, 0, 0, 1, 0, 0, 3, 3, 0, 1, 1, 1, 0, 0, -2, 1, 0, 0;
  Eigen::VectorXd tnear(6);
  tnear << 0, 0, 0, 0, 0, 1.5;
  const coseg::RayHits hits = caster.cast(o, d, tnear);
  const double expected[6] = {0.5, 1.0, std::sqrt(0.5), INFINITY, 0.5, 2.0};
  for (int r = 0; r < 6; ++r) {
    if (std::isinf(expected[r])) {
      EXPECT_TRUE(std::isinf(hits.distance(r)) && hits.distance(r) > 0) << r;
      EXPECT_EQ(hits.triangle(r), -1) << r;
    } else {
      EXPECT_NEAR(hits.distance(r), expected[r], 1e-6) << r;
    }
  }
  auto on = [&](int r, int t0) { return hits.triangle(r) == t0 || hits.triangle(r) == t0 + 1; };
  EXPECT_TRUE(on(0, 10)) << hits.triangle(0);  // x = 1
  EXPECT_TRUE(on(1, 8)) << hits.triangle(1);   // x = 0
  EXPECT_TRUE(on(2, 10) || on(2, 6)) << hits.triangle(2);  // the x = 1 / y = 1 edge
  EXPECT_TRUE(on(4, 0)) << hits.triangle(4);   // z = 0
  EXPECT_TRUE(on(5, 10)) << hits.triangle(5);  // x = 1
}

TEST(RayCaster, ManyRaysFromTheCenterAllHitAtTheRightDistance) {
  // 2000 rays in all directions from the cube's center: the distance to the
  // first plane crossed is 0.5 / max|d_i| (d unit), a closed form.
  const Mesh cube = unitCube();
  const coseg::RayCaster caster(cube);
  const int n = 2000;
  Eigen::MatrixXd o = Eigen::MatrixXd::Constant(n, 3, 0.5), d(n, 3);
  for (int i = 0; i < n; ++i) {
    const double z = 1 - 2 * (i + 0.5) / n, a = i * kPi * (3 - std::sqrt(5.0));
    d.row(i) << std::sqrt(1 - z * z) * std::cos(a), std::sqrt(1 - z * z) * std::sin(a), z;
  }
  const coseg::RayHits hits = caster.cast(o, d, Eigen::VectorXd::Zero(1));
  for (int i = 0; i < n; ++i) {
    ASSERT_GE(hits.triangle(i), 0) << i;
    EXPECT_NEAR(hits.distance(i), 0.5 / d.row(i).cwiseAbs().maxCoeff(), 2e-6) << i;
  }
}

TEST(RayCaster, RejectsBadInput) {
  const Mesh cube = unitCube();
  const coseg::RayCaster caster(cube);
  Eigen::MatrixXd o = Eigen::MatrixXd::Constant(2, 3, 0.5), d = Eigen::MatrixXd::Zero(2, 3);
  d(0, 0) = 1;
  EXPECT_THROW(caster.cast(o, d, Eigen::VectorXd::Zero(1)), coseg::InvalidInput);  // zero direction
  d(1, 1) = 1;
  EXPECT_THROW(caster.cast(o, d, Eigen::VectorXd::Zero(3)), coseg::InvalidInput);  // tnear size
  EXPECT_THROW(caster.cast(o, d, Eigen::VectorXd::Constant(1, -1.0)), coseg::InvalidInput);
  EXPECT_THROW(caster.cast(o.topRows(1), d, Eigen::VectorXd::Zero(1)), coseg::InvalidInput);
  Mesh empty;
  empty.V = cube.V;
  empty.F.resize(0, 3);
  EXPECT_THROW(coseg::RayCaster{empty}, coseg::InvalidInput);
}

// Coordinates far beyond float's comfortable range (found by fuzz_describe:
// Embree asserted on rays from 9e19, which it takes as invalid): the scene
// is scaled by a power of two, and distances come back in mesh units.
TEST(RayCaster, HugeCoordinates) {
  Mesh cube = unitCube();
  cube.V *= 1e20;
  const coseg::RayCaster caster(cube);
  Eigen::MatrixXd o = Eigen::MatrixXd::Constant(2, 3, 0.5e20), d = Eigen::MatrixXd::Zero(2, 3);
  o(1, 0) = -1e20;
  d(0, 0) = 1;
  d(1, 0) = 1;
  const coseg::RayHits hits = caster.cast(o, d, Eigen::VectorXd::Zero(1));
  EXPECT_NEAR(hits.distance(0) / 0.5e20, 1.0, 1e-6);
  EXPECT_NEAR(hits.distance(1) / 1e20, 1.0, 1e-6);
  o(1, 0) = 1e40;
  EXPECT_THROW(caster.cast(o, d, Eigen::VectorXd::Zero(1)), coseg::InvalidInput);  // too far out
  // The raw SDF scales with the mesh.
  const Mesh unit = unitCube();
  const Eigen::VectorXd sdf = coseg::shapeDiameter(cube, coseg::buildDualGraph(cube), rawOptions());
  const Eigen::VectorXd reference = coseg::shapeDiameter(unit, coseg::buildDualGraph(unit), rawOptions());
  ASSERT_TRUE(sdf.allFinite());
  EXPECT_LT((sdf / 1e20 - reference).cwiseAbs().maxCoeff(), 1e-5 * reference.cwiseAbs().maxCoeff());
}

// ---------------------------------------------------------------- sdf

// Mean of the raw SDF over the faces whose centroid satisfies `where`.
template <class Where>
double meanWhere(const coseg::DualGraph& dual, const Eigen::VectorXd& sdf, Where where, double* worst = nullptr,
                 double target = 0) {
  double sum = 0, w = 0;
  if (worst) *worst = 0;
  for (int t = 0; t < dual.nodeCount(); ++t) {
    if (!where(Eigen::Vector3d(dual.centroid.row(t).transpose()))) continue;
    sum += sdf(t);
    w += 1;
    if (worst) *worst = std::max(*worst, std::abs(sdf(t) - target) / target);
  }
  return sum / w;
}

TEST(ShapeDiameter, NarrowConeOnALongCylinderIsTheDiameter) {
  // Radius 1, length 12: away from the caps, every ray of a narrow cone
  // crosses the cylinder; its length is 2r cos(theta) / (cos^2 theta +
  // sin^2 theta cos^2 phi), within [2r cos theta, 2r / cos theta].
  const double r = 1.0;
  const Mesh mesh = cylinder(r, 12 * r, 96, 48, true);
  const coseg::DualGraph dual = coseg::buildDualGraph(mesh);
  coseg::SdfOptions o = rawOptions();
  o.coneAngleDegrees = 20;
  const Eigen::VectorXd sdf = coseg::shapeDiameter(mesh, dual, o);
  double worst = 0;
  auto middle = [&](const Eigen::Vector3d& c) { return std::abs(c.z() - 6 * r) < 2 * r && std::hypot(c.x(), c.y()) > 0.9 * r; };
  const double mean = meanWhere(dual, sdf, middle, &worst, 2 * r);
  EXPECT_NEAR(mean, 2 * r, 0.03 * 2 * r);
  EXPECT_LT(worst, 0.03);
}

TEST(ShapeDiameter, DefaultConeOnALongCylinderIsNearTheDiameter) {
  // With the 120-degree cone the short tangential chords and the long axial
  // ones largely cancel in the robust mean (measured: within 3% of 2r).
  const double r = 0.5;
  const Mesh mesh = cylinder(r, 12 * r, 96, 48, true);
  const coseg::DualGraph dual = coseg::buildDualGraph(mesh);
  const Eigen::VectorXd sdf = coseg::shapeDiameter(mesh, dual, rawOptions());
  double worst = 0;
  auto middle = [&](const Eigen::Vector3d& c) { return std::abs(c.z() - 6 * r) < 2 * r && std::hypot(c.x(), c.y()) > 0.9 * r; };
  const double mean = meanWhere(dual, sdf, middle, &worst, 2 * r);
  EXPECT_NEAR(mean, 2 * r, 0.03 * 2 * r);
  EXPECT_LT(worst, 0.03);
}

TEST(ShapeDiameter, NarrowConeOnASphereIsTheDiameterEverywhere) {
  const double radius = 2.0;
  const Mesh mesh = icosphere(radius, 4);
  const coseg::DualGraph dual = coseg::buildDualGraph(mesh);
  coseg::SdfOptions o = rawOptions();
  o.coneAngleDegrees = 20;
  const Eigen::VectorXd sdf = coseg::shapeDiameter(mesh, dual, o);
  for (int t = 0; t < mesh.triangleCount(); ++t) ASSERT_NEAR(sdf(t), 2 * radius, 0.03 * 2 * radius) << t;
}

TEST(ShapeDiameter, DefaultConeOnASphereMatchesTheClosedForm) {
  // On a sphere of diameter D every ray at angle theta to the inward normal
  // has length D cos(theta): the SDF is the robust mean of those lengths over
  // the fixed pattern, which we recompute here by brute force.
  const double radius = 1.0, D = 2 * radius;
  const coseg::SdfOptions o = rawOptions();
  const coseg::SdfConeRays cone = coseg::sdfConeRays(o);
  ASSERT_EQ(cone.directions.rows(), 30);
  std::vector<double> l;
  for (int i = 0; i < 30; ++i) {
    EXPECT_NEAR(cone.directions.row(i).norm(), 1.0, 1e-12);
    EXPECT_GE(cone.directions(i, 2), std::cos(kPi / 3) - 1e-12);  // inside the 120-degree cone
    l.push_back(D * cone.directions(i, 2));
  }
  std::vector<double> sorted = l;
  std::sort(sorted.begin(), sorted.end());
  const double median = 0.5 * (sorted[14] + sorted[15]);
  double mean = 0, var = 0;
  for (double x : l) mean += x / 30;
  for (double x : l) var += (x - mean) * (x - mean) / 30;
  double sum = 0, wsum = 0;
  for (int i = 0; i < 30; ++i)
    if (std::abs(l[i] - median) <= std::sqrt(var)) {
      const double w = 1.0 / std::acos(cone.directions(i, 2));
      sum += w * l[i];
      wsum += w;
    }
  const double expected = sum / wsum;
  EXPECT_GT(expected, 0.6 * D);
  EXPECT_LT(expected, 0.9 * D);  // Shapira's SDF of a sphere is not its diameter

  const Mesh mesh = icosphere(radius, 4);
  const Eigen::VectorXd sdf = coseg::shapeDiameter(mesh, coseg::buildDualGraph(mesh), o);
  for (int t = 0; t < mesh.triangleCount(); ++t) ASSERT_NEAR(sdf(t), expected, 0.02 * expected) << t;
}

TEST(ShapeDiameter, NormalizedSdfIgnoresScaleAndRotation) {
  const Mesh mesh = cylinder(1.0, 10.0, 64, 40, true);
  Mesh moved = mesh;
  const Eigen::Matrix3d R =
      (Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()))
          .toRotationMatrix();
  moved.V = ((10.0 * mesh.V * R.transpose()).rowwise() + Eigen::RowVector3d(3, -7, 11)).eval();
  const coseg::DualGraph dual = coseg::buildDualGraph(mesh), movedDual = coseg::buildDualGraph(moved);

  coseg::SdfOptions byArea;
  byArea.logNormalize = false;
  for (const coseg::SdfOptions& o : {coseg::SdfOptions{}, byArea}) {
    const Eigen::VectorXd a = coseg::shapeDiameter(mesh, dual, o);
    const Eigen::VectorXd b = coseg::shapeDiameter(moved, movedDual, o);
    ASSERT_EQ(a.size(), b.size());
    const double range = a.maxCoeff() - a.minCoeff();
    EXPECT_GT(range, 0);
    for (int t = 0; t < a.size(); ++t) ASSERT_LT(std::abs(a(t) - b(t)), 0.01 * std::max(std::abs(a(t)), 1e-3)) << t;
  }
  // The raw SDF scales with the mesh.
  const Eigen::VectorXd rawA = coseg::shapeDiameter(mesh, dual, rawOptions());
  const Eigen::VectorXd rawB = coseg::shapeDiameter(moved, movedDual, rawOptions());
  EXPECT_NEAR(rawB.mean() / rawA.mean(), 10.0, 0.01);
}

TEST(ShapeDiameter, LogNormalizationSpansZeroToOne) {
  const Mesh mesh = cylinder(1.0, 6.0, 48, 24, true);
  const Eigen::VectorXd sdf = coseg::shapeDiameter(mesh, coseg::buildDualGraph(mesh));
  EXPECT_DOUBLE_EQ(sdf.minCoeff(), 0.0);
  EXPECT_DOUBLE_EQ(sdf.maxCoeff(), 1.0);
}

TEST(ShapeDiameter, OpenMeshesGiveFiniteValuesEverywhere) {
  const Mesh open = cylinder(1.0, 10.0, 48, 30, false);
  const Mesh hemisphere = subset(icosphere(1.0, 3), [](const Eigen::Vector3d& c) { Eigen::Vector3d x = c; return x.z() > 0; });
  Eigen::MatrixXd V(3, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  Eigen::MatrixXi F(1, 3);
  F << 0, 1, 2;
  const Mesh triangle = coseg::makeMesh(V, F, "one triangle");
  for (const Mesh* mesh : {&open, &hemisphere, &triangle}) {
    const coseg::DualGraph dual = coseg::buildDualGraph(*mesh);
    for (const coseg::SdfOptions& o : {coseg::SdfOptions{}, rawOptions()}) {
      const Eigen::VectorXd sdf = coseg::shapeDiameter(*mesh, dual, o);
      ASSERT_EQ(sdf.size(), mesh->triangleCount());
      EXPECT_TRUE(sdf.allFinite()) << mesh->source;
      EXPECT_GE(sdf.minCoeff(), 0.0) << mesh->source;
    }
  }
  // Away from its ends the open cylinder is still 2r thick.
  coseg::SdfOptions o = rawOptions();
  o.coneAngleDegrees = 20;
  const coseg::DualGraph dual = coseg::buildDualGraph(open);
  const Eigen::VectorXd sdf = coseg::shapeDiameter(open, dual, o);
  EXPECT_NEAR(meanWhere(dual, sdf, [](const Eigen::Vector3d& c) { return std::abs(c.z() - 5) < 2; }), 2.0, 0.06);
}

TEST(ShapeDiameter, TwoComponentsEachGetTheirOwnDiameter) {
  const Mesh mesh = concatenate(icosphere(1.0, 3), icosphere(0.25, 3, Eigen::Vector3d(4, 0, 0)));
  const coseg::DualGraph dual = coseg::buildDualGraph(mesh);
  ASSERT_EQ(dual.componentCount, 2);
  coseg::SdfOptions o = rawOptions();
  o.coneAngleDegrees = 20;
  const Eigen::VectorXd sdf = coseg::shapeDiameter(mesh, dual, o);
  for (int t = 0; t < mesh.triangleCount(); ++t) {
    const double expected = dual.component(t) == 0 ? 2.0 : 0.5;
    ASSERT_NEAR(sdf(t), expected, 0.03 * expected) << t;
  }
}

TEST(ShapeDiameter, ThinPartsHaveSmallerValues) {
  // A thick and a thin cylinder side by side: the log-normalized SDF orders them.
  const Mesh thick = cylinder(1.0, 8.0, 48, 24, true);
  Mesh thin = cylinder(0.25, 8.0, 48, 24, true);
  thin.V.col(0).array() += 3.0;
  const Mesh mesh = concatenate(thick, thin);
  const coseg::DualGraph dual = coseg::buildDualGraph(mesh);
  const Eigen::VectorXd sdf = coseg::shapeDiameter(mesh, dual);
  const double thickMean = meanWhere(dual, sdf, [](const Eigen::Vector3d& c) { return c.x() < 2 && std::abs(c.z() - 4) < 2; });
  const double thinMean = meanWhere(dual, sdf, [](const Eigen::Vector3d& c) { return c.x() > 2 && std::abs(c.z() - 4) < 2; });
  EXPECT_LT(thinMean + 0.3, thickMean);
}

TEST(ShapeDiameter, SameResultAtAnyThreadCountAndWithAPrebuiltCaster) {
  const Mesh mesh = concatenate(cylinder(1.0, 6.0, 48, 24, true), icosphere(0.5, 3, Eigen::Vector3d(3, 0, 0)));
  const coseg::DualGraph dual = coseg::buildDualGraph(mesh);
  Eigen::VectorXd one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = coseg::shapeDiameter(mesh, dual);
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = coseg::shapeDiameter(mesh, dual);
  }
  const coseg::RayCaster caster(mesh);
  const Eigen::VectorXd prebuilt = coseg::shapeDiameter(mesh, dual, caster);
  for (int t = 0; t < mesh.triangleCount(); ++t) {
    ASSERT_EQ(one(t), two(t)) << t;
    ASSERT_EQ(one(t), prebuilt(t)) << t;
  }
}

TEST(ShapeDiameter, RejectsBadOptionsAndMismatchedInputs) {
  const Mesh mesh = unitCube();
  const coseg::DualGraph dual = coseg::buildDualGraph(mesh);
  coseg::SdfOptions o;
  o.coneAngleDegrees = 0;
  EXPECT_THROW(coseg::shapeDiameter(mesh, dual, o), coseg::InvalidInput);
  o = {};
  o.rayCount = 0;
  EXPECT_THROW(coseg::shapeDiameter(mesh, dual, o), coseg::InvalidInput);
  o = {};
  o.logAlpha = -1;
  EXPECT_THROW(coseg::shapeDiameter(mesh, dual, o), coseg::InvalidInput);
  const Mesh other = icosphere(1.0, 1);
  EXPECT_THROW(coseg::shapeDiameter(other, dual), coseg::InvalidInput);
  const coseg::RayCaster caster(other);
  EXPECT_THROW(coseg::shapeDiameter(mesh, dual, caster), coseg::InvalidInput);
}

}  // namespace
