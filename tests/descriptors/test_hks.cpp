// SPDX-License-Identifier: GPL-3.0-or-later
#include "coseg/hks.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <vector>

#include "coseg/errors.hpp"
#include "descriptors/shapes.hpp"

using namespace coseg;

namespace {

double areaWeightedStd(const Eigen::VectorXd& x, const Eigen::VectorXd& area) {
  const double mean = x.dot(area) / area.sum();
  return std::sqrt((x.array() - mean).square().matrix().dot(area) / area.sum());
}

// Lumped (barycentric) vertex areas over the unit-area mesh: the M of
// laplacianSpectrum on a mesh without degenerate triangles.
Eigen::VectorXd unitAreaLumpedMass(const Mesh& mesh) {
  const Eigen::VectorXd area = triangleAreas(mesh);
  Eigen::VectorXd mass = Eigen::VectorXd::Zero(mesh.vertexCount());
  for (int f = 0; f < mesh.triangleCount(); ++f)
    for (int k = 0; k < 3; ++k) mass[mesh.F(f, k)] += area[f] / 3;
  return mass / area.sum();
}

// A w x h rectangle of (nx x ny) squares, each split in two; with `radius`
// > 0, rolled around the y axis into a cylinder of that radius (arc length
// along x kept), an isometry up to the chords of the grid.
Mesh sheet(double w, double h, int nx, int ny, double radius) {
  Eigen::MatrixXd V((nx + 1) * (ny + 1), 3);
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const double x = w * i / nx - w / 2, y = h * j / ny - h / 2;
      if (radius > 0)
        V.row(j * (nx + 1) + i) << radius * std::sin(x / radius), y, radius * (1 - std::cos(x / radius));
      else
        V.row(j * (nx + 1) + i) << x, y, 0;
    }
  Eigen::MatrixXi F(2 * nx * ny, 3);
  int t = 0;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 1, d = c + 1;
      // Alternate the diagonal so that the grid has no preferred direction.
      if ((i + j) % 2 == 0) {
        F.row(t++) << a, b, d;
        F.row(t++) << a, d, c;
      } else {
        F.row(t++) << a, b, c;
        F.row(t++) << b, d, c;
      }
    }
  return makeMesh(V, F, radius > 0 ? "rolled sheet" : "flat sheet");
}

}  // namespace

TEST(LaplacianSpectrum, UnitSphereEigenvaluesAreAnalytic) {
  // On a sphere of radius R the eigenvalues are l (l + 1) / R^2 with
  // multiplicity 2 l + 1; scaled to area 1 (R^2 = 1 / (4 pi)) they are
  // 4 pi l (l + 1): 0 once, 8 pi three times, 24 pi five times.
  const Mesh sphere = shapes::icosphere(4);
  const LaplacianSpectrum s = laplacianSpectrum(sphere, 8);
  ASSERT_EQ(s.values.size(), 9);
  EXPECT_EQ(s.components, 1);
  EXPECT_NEAR(s.area, 4 * M_PI, 0.01 * 4 * M_PI);
  EXPECT_EQ(s.values[0], 0.0);
  for (int i = 1; i <= 3; ++i) EXPECT_NEAR(s.values[i], 8 * M_PI, 0.01 * 8 * M_PI) << i;
  for (int i = 4; i <= 8; ++i) EXPECT_NEAR(s.values[i], 24 * M_PI, 0.01 * 24 * M_PI) << i;
  // The gap between the multiplets is real, not noise.
  EXPECT_GT(s.values[4] / s.values[3], 2.5);
}

TEST(LaplacianSpectrum, VectorsAreMassOrthonormalEigenvectors) {
  const Mesh shape = shapes::bumpy(4);
  const LaplacianSpectrum s = laplacianSpectrum(shape, 20);
  const Eigen::VectorXd mass = unitAreaLumpedMass(shape);
  const Eigen::MatrixXd gram = s.vectors.transpose() * mass.asDiagonal() * s.vectors;
  EXPECT_LT((gram - Eigen::MatrixXd::Identity(21, 21)).cwiseAbs().maxCoeff(), 1e-8);
  for (int i = 1; i < s.values.size(); ++i) EXPECT_GE(s.values[i], s.values[i - 1]);
  EXPECT_GT(s.values[1], 1.0);
}

TEST(LaplacianSpectrum, LanczosAgreesWithDenseSolve) {
  // 642 vertices: 47 eigenpairs go through shift-invert Lanczos, 160 through
  // the dense solver (which takes meshes of up to 4 x count + 200 vertices).
  const Mesh shape = shapes::bumpy(3);
  const LaplacianSpectrum lanczos = laplacianSpectrum(shape, 47);
  const LaplacianSpectrum dense = laplacianSpectrum(shape, 160);
  ASSERT_EQ(lanczos.values.size(), 48);
  ASSERT_EQ(dense.values.size(), 161);
  EXPECT_LT((lanczos.values - dense.values.head(48)).cwiseAbs().maxCoeff(), 1e-8 * dense.values[47]);
  // Eigenvectors up to sign (the bumpy shape has no repeated eigenvalue).
  for (int i = 1; i < 48; ++i) {
    const double dot = lanczos.vectors.col(i).dot(dense.vectors.col(i));
    EXPECT_LT((lanczos.vectors.col(i) - (dot > 0 ? 1 : -1) * dense.vectors.col(i)).cwiseAbs().maxCoeff(), 1e-6) << i;
  }
}

TEST(LaplacianSpectrum, ConstantsOfEveryComponentAreExact) {
  const Mesh two = shapes::combine(shapes::icosphere(3), shapes::icosphere(3, 2.0), Eigen::Vector3d(5, 0, 0));
  const LaplacianSpectrum s = laplacianSpectrum(two, 10);
  ASSERT_EQ(s.components, 2);
  // 10 non-constant pairs, and the rest of the last one's eigenspace.
  ASSERT_GE(s.values.size(), 12);
  EXPECT_EQ(s.values[0], 0.0);
  EXPECT_EQ(s.values[1], 0.0);
  EXPECT_GT(s.values[2], 1.0);
  // The big sphere has 4/5 of the area: phi^2 = 1 / area fraction.
  const int nv = shapes::icosphere(3).vertexCount();
  EXPECT_NEAR(s.vectors(0, 0), std::sqrt(5.0), 1e-2);
  EXPECT_EQ(s.vectors(nv, 0), 0.0);
  EXPECT_NEAR(s.vectors(nv, 1), std::sqrt(5.0 / 4.0), 1e-2);
  // The smallest non-zero eigenvalues are those of the big sphere (on the
  // unit-area pair, R^2 = 4 / (5 * 4 pi)): 2 / R^2 = 10 pi, three times.
  for (int i = 2; i < 5; ++i) EXPECT_NEAR(s.values[i], 10 * M_PI, 0.02 * 10 * M_PI) << i;
}

TEST(HeatKernelSignature, SphereIsConstantAtEveryScale) {
  const Mesh sphere = shapes::icosphere(4);
  const DualGraph dual = buildDualGraph(sphere);
  for (HksTimes times : {HksTimes::FromSpectrum, HksTimes::FixedOnUnitArea}) {
    HeatKernelSignatureOptions o;
    o.times = times;
    const Eigen::MatrixXd hks = heatKernelSignature(sphere, dual, o);
    ASSERT_EQ(hks.rows(), sphere.triangleCount());
    ASSERT_EQ(hks.cols(), 5);
    for (int s = 0; s < hks.cols(); ++s) {
      EXPECT_LT(areaWeightedStd(hks.col(s), dual.area), 2e-3) << s;
      EXPECT_LT(std::abs(hks.col(s).dot(dual.area) / dual.totalArea), 1e-4) << s;  // log(mean / mean)
    }
  }
}

TEST(HeatKernelSignature, CapsuleTipsKeepMoreHeatThanTheMiddle) {
  // Heat put on a tip has nowhere to go but back along the body: more of it
  // stays than in the middle, at every scale, and at the largest scale the
  // most of all stays at the very ends.
  const double len = 3.0;
  const Mesh capsule = shapes::capsule(0.5, len, 48, 12, 45);
  const DualGraph dual = buildDualGraph(capsule);
  const Eigen::MatrixXd hks = heatKernelSignature(capsule, dual);
  for (int s = 0; s < hks.cols(); ++s) {
    double tip = 0, tipArea = 0, middle = 0, middleArea = 0;
    for (int f = 0; f < capsule.triangleCount(); ++f) {
      const double z = std::abs(dual.centroid(f, 2));
      if (z > len / 2) {
        tip += dual.area[f] * hks(f, s);
        tipArea += dual.area[f];
      } else if (z < 0.2 * len) {
        middle += dual.area[f] * hks(f, s);
        middleArea += dual.area[f];
      }
    }
    // (At the largest times the values are small, ~exp(-lambda_1 t) of the
    // heat is still uneven, so compare against the column's own range.)
    const double range = hks.col(s).maxCoeff() - hks.col(s).minCoeff();
    EXPECT_GT(tip / tipArea, middle / middleArea + 0.5 * range) << s;
  }
  Eigen::Index hi;
  hks.col(hks.cols() - 1).maxCoeff(&hi);
  EXPECT_GT(std::abs(dual.centroid(hi, 2)), len / 2 + 0.4);
}

TEST(HeatKernelSignature, ScaleRotationAndTranslationInvariant) {
  const Mesh shape = shapes::bumpy(4);
  Mesh moved = shapes::transformed(shape, 10.0, shapes::someRotation());
  moved.V.rowwise() += Eigen::RowVector3d(3, -7, 11);
  const Eigen::MatrixXd a = heatKernelSignature(shape, buildDualGraph(shape));
  const Eigen::MatrixXd b = heatKernelSignature(moved, buildDualGraph(moved));
  for (int s = 0; s < a.cols(); ++s) {
    const double range = a.col(s).maxCoeff() - a.col(s).minCoeff();
    EXPECT_GT(range, 1e-5) << s;
    // Far below the 1% asked for: the same operators up to rounding.
    EXPECT_LT((a.col(s) - b.col(s)).cwiseAbs().maxCoeff(), 1e-6 * range) << s;
  }
}

TEST(HeatKernelSignature, IntrinsicUnderBending) {
  // A sheet rolled into a half cylinder is (up to the chords of its grid)
  // isometric to the flat sheet: the same heat kernel.
  const Mesh flat = sheet(M_PI, 2.0, 60, 40, 0.0);
  const Mesh rolled = sheet(M_PI, 2.0, 60, 40, 1.0);
  const Eigen::MatrixXd a = heatKernelSignature(flat, buildDualGraph(flat));
  const Eigen::MatrixXd b = heatKernelSignature(rolled, buildDualGraph(rolled));
  for (int s = 0; s < a.cols(); ++s) {
    const double range = a.col(s).maxCoeff() - a.col(s).minCoeff();
    EXPECT_GT(range, 1e-4) << s;  // the corners and the edges keep more heat
    EXPECT_LT((a.col(s) - b.col(s)).cwiseAbs().maxCoeff(), 2e-3 * range) << s;
  }
}

TEST(HeatKernelSignature, TimesAreFixedOrFromTheSpectrum) {
  const Mesh sphere = shapes::icosphere(4);
  const LaplacianSpectrum spectrum = laplacianSpectrum(sphere, 47);
  HeatKernelSignatureOptions fixed;
  fixed.times = HksTimes::FixedOnUnitArea;
  fixed.tMin = 0.02;
  fixed.tMax = 2.0;
  fixed.scales = 3;
  const Eigen::VectorXd t = heatKernelTimes(spectrum, fixed);
  ASSERT_EQ(t.size(), 3);
  EXPECT_DOUBLE_EQ(t[0], 0.02);
  EXPECT_NEAR(t[1], 0.2, 1e-12);
  EXPECT_DOUBLE_EQ(t[2], 2.0);
  fixed.scales = 1;  // one scale: the geometric middle
  EXPECT_NEAR(heatKernelTimes(spectrum, fixed)[0], 0.2, 1e-12);

  // Sun et al. (the default): up to 4 ln 10 / lambda_1, lambda_1 = 8 pi on
  // the unit-area sphere.
  const HeatKernelSignatureOptions sun;
  ASSERT_EQ(sun.times, HksTimes::FromSpectrum);
  const Eigen::VectorXd ts = heatKernelTimes(spectrum, sun);
  ASSERT_EQ(ts.size(), 5);
  EXPECT_NEAR(ts[4], 4 * std::log(10.0) / (8 * M_PI), 0.01 * ts[4]);
  EXPECT_NEAR(ts[0], 4 * std::log(10.0) / spectrum.values[47], 1e-12);
  const Mesh capsule = shapes::capsule(0.5, 3.0, 32, 8, 30);
  EXPECT_TRUE(heatKernelSignature(capsule, buildDualGraph(capsule), fixed).allFinite());
}

TEST(HeatKernelSignature, OpenMeshesAreFinite) {
  for (const Mesh& m : {shapes::disc(1.0, 48, 16), shapes::tube(0.5, 2.0, 48, 24)}) {
    const Eigen::MatrixXd hks = heatKernelSignature(m, buildDualGraph(m));
    EXPECT_TRUE(hks.allFinite()) << m.source;
  }
}

TEST(HeatKernelSignature, DegenerateTrianglesGiveNoNaN) {
  const Mesh mesh = shapes::sphereWithDegenerateTriangles();
  const DualGraph dual = buildDualGraph(mesh);
  const Eigen::MatrixXd hks = heatKernelSignature(mesh, dual);
  ASSERT_EQ(hks.rows(), mesh.triangleCount());
  EXPECT_TRUE(hks.allFinite());
  // The sphere around them is still constant.
  const int ns = shapes::icosphere(3).triangleCount();
  for (int s = 0; s < hks.cols(); ++s) EXPECT_LT(areaWeightedStd(hks.col(s).head(ns), dual.area.head(ns)), 1e-2);
}

TEST(HeatKernelSignature, TwoComponentsAreFiniteAndEachIsItsOwnShape) {
  // Two equal spheres: every point is alike, on either sphere.
  const Mesh pair = shapes::combine(shapes::icosphere(3), shapes::icosphere(3), Eigen::Vector3d(5, 0, 0));
  const DualGraph dual = buildDualGraph(pair);
  const Eigen::MatrixXd hks = heatKernelSignature(pair, dual);
  ASSERT_TRUE(hks.allFinite());
  for (int s = 0; s < hks.cols(); ++s) EXPECT_LT(areaWeightedStd(hks.col(s), dual.area), 1e-2) << s;

  // A sphere and a capsule: the sphere stays constant.
  const Mesh mixed =
      shapes::combine(shapes::icosphere(3), shapes::capsule(0.5, 3.0, 32, 8, 30), Eigen::Vector3d(5, 0, 0));
  const DualGraph md = buildDualGraph(mixed);
  const Eigen::MatrixXd mh = heatKernelSignature(mixed, md);
  ASSERT_TRUE(mh.allFinite());
  const int ns = shapes::icosphere(3).triangleCount();
  for (int s = 0; s < mh.cols(); ++s) EXPECT_LT(areaWeightedStd(mh.col(s).head(ns), md.area.head(ns)), 1e-2) << s;
}

TEST(HeatKernelSignature, TinyMeshesUseWhatEigenpairsThereAre) {
  // 12 vertices: fewer than the 48 eigenpairs asked for.
  const Mesh ico = shapes::icosphere(0);
  const Eigen::MatrixXd hks = heatKernelSignature(ico, buildDualGraph(ico));
  EXPECT_TRUE(hks.allFinite());
  EXPECT_LT(hks.cwiseAbs().maxCoeff(), 1e-9);  // all vertices alike
}

TEST(HeatKernelSignature, DeterministicAtAnyThreadCount) {
  const Mesh shape = shapes::bumpy(4);
  const DualGraph dual = buildDualGraph(shape);
  const Eigen::MatrixXd a = heatKernelSignature(shape, dual);
  Eigen::MatrixXd b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    b = heatKernelSignature(shape, dual);
  }
  EXPECT_TRUE((a.array() == b.array()).all());
  EXPECT_TRUE((a.array() == heatKernelSignature(shape, dual).array()).all());
}

TEST(HeatKernelSignature, RejectsInvalidInput) {
  const Mesh sphere = shapes::icosphere(2);
  const DualGraph dual = buildDualGraph(sphere);
  HeatKernelSignatureOptions o;
  o.eigenpairs = 1;
  EXPECT_THROW(heatKernelSignature(sphere, dual, o), InvalidInput);
  o = {};
  o.scales = 0;
  EXPECT_THROW(heatKernelSignature(sphere, dual, o), InvalidInput);
  o = {};
  o.times = HksTimes::FixedOnUnitArea;
  o.tMin = 0;
  EXPECT_THROW(heatKernelSignature(sphere, dual, o), InvalidInput);
  o.tMin = 2 * o.tMax;
  EXPECT_THROW(heatKernelSignature(sphere, dual, o), InvalidInput);
  EXPECT_THROW(heatKernelSignature(sphere, buildDualGraph(shapes::icosphere(1))), InvalidInput);
  EXPECT_THROW(laplacianSpectrum(sphere, 0), InvalidInput);
  // Only degenerate triangles: nothing to diffuse on.
  Eigen::MatrixXd V(3, 3);
  V << 0, 0, 0, 1, 0, 0, 2, 0, 0;
  const Mesh flat = makeMesh(V, Eigen::RowVector3i(0, 1, 2), "collinear");
  EXPECT_THROW(heatKernelSignature(flat, buildDualGraph(flat)), InvalidInput);
}
