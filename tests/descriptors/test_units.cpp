// SPDX-License-Identifier: GPL-3.0-or-later
// No descriptor depends on the units of the file: a mesh at 1e-20 and the
// same mesh at 1e20 (or moved far from the origin) get the same descriptors
// to 1e-6 relative, because every mesh is moved into the unit frame first.
// The AGD and shape contexts are left out: on this rotationally symmetric
// shape their farthest-point samples may fall on another of many equally far
// faces under rounding, which changes the estimate, not the units.
#include <gtest/gtest.h>

#include "coseg/descriptors.hpp"
#include "coseg/dual_graph.hpp"
#include "coseg/mesh.hpp"
#include "descriptors/shapes.hpp"

using namespace coseg;

namespace {

FaceDescriptors describe(const Mesh& m) {
  DescriptorOptions o;  // those a run computes (SDF, HKS), and the CF
  o.compute[static_cast<int>(DescriptorKind::Agd)] = false;
  o.compute[static_cast<int>(DescriptorKind::ShapeContext)] = false;
  return computeDescriptors(m, buildDualGraph(m), o);
}

Mesh inUnits(const Mesh& shape, double scale, double shift) {
  Eigen::MatrixXd V = shape.V * scale;
  V.col(0).array() += shift;
  Mesh m = makeMesh(V, shape.F, "scaled");
  cleanMesh(m);  // as loadMesh does
  return m;
}

}  // namespace

TEST(Units, DescriptorsAreTheSameAtEveryScaleAndPlace) {
  const Mesh shape = shapes::combine(shapes::capsule(0.3, 2.0, 24, 6, 12),
                                             shapes::icosphere(3, 0.6), Eigen::Vector3d(0, 0, 1.4));
  const FaceDescriptors reference = describe(inUnits(shape, 1.0, 0.0));
  for (const auto& [scale, shift] : std::vector<std::pair<double, double>>{{1e-20, 0.0}, {1e20, 0.0}, {1e-3, 1e4}}) {
    const Mesh m = inUnits(shape, scale, shift * scale);
    EXPECT_LE((m.V.cwiseAbs().maxCoeff()), 1.0 + 1e-12) << "the unit frame";
    const FaceDescriptors d = describe(m);
    ASSERT_EQ(d.values.rows(), reference.values.rows());
    ASSERT_EQ(d.values.cols(), reference.values.cols());
    for (Eigen::Index c = 0; c < d.values.cols(); ++c) {
      const double range = reference.values.col(c).cwiseAbs().maxCoeff();
      const double worst = (d.values.col(c) - reference.values.col(c)).cwiseAbs().maxCoeff();
      EXPECT_LE(worst, 1e-6 * range) << d.names[c] << " at scale " << scale;
    }
  }
}
