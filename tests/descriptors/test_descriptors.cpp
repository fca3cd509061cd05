// SPDX-License-Identifier: GPL-3.0-or-later
#include "coseg/descriptors.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "coseg/errors.hpp"
#include "descriptors/shapes.hpp"

using namespace coseg;

TEST(ComputeDescriptors, ColumnsInOrderWithKinds) {
  const Mesh shape = shapes::bumpy(3);
  const DualGraph dual = buildDualGraph(shape);
  const FaceDescriptors d = computeDescriptors(shape, dual);
  const std::vector<std::string> names = {"agd", "cf",  "sdf", "sc0",  "sc1",  "sc2", "sc3",
                                          "sc4", "hks0", "hks1", "hks2", "hks3", "hks4"};
  EXPECT_EQ(d.names, names);
  ASSERT_EQ(d.columns(), 13);
  ASSERT_EQ(d.values.rows(), shape.triangleCount());
  EXPECT_TRUE(d.values.allFinite());
  const std::vector<DescriptorKind> kinds = {DescriptorKind::Agd,          DescriptorKind::ConformalFactor,
                                             DescriptorKind::Sdf,          DescriptorKind::ShapeContext,
                                             DescriptorKind::ShapeContext, DescriptorKind::ShapeContext,
                                             DescriptorKind::ShapeContext, DescriptorKind::ShapeContext,
                                             DescriptorKind::Hks,          DescriptorKind::Hks,
                                             DescriptorKind::Hks,          DescriptorKind::Hks,
                                             DescriptorKind::Hks};
  EXPECT_EQ(d.kinds, kinds);
  // Each column is what its own function gives.
  const DescriptorOptions o;
  EXPECT_EQ(d.values.col(0), averageGeodesicDistance(shape, dual, o.agd));
  EXPECT_EQ(d.values.col(1), conformalFactor(shape, dual, o.cf));
  EXPECT_EQ(d.values.col(2), shapeDiameter(shape, dual, o.sdf));
  EXPECT_EQ(d.values.middleCols(3, 5), shapeContexts(shape, dual, o.sc));
  EXPECT_EQ(d.values.rightCols(5), heatKernelSignature(shape, dual, o.hks));
}

// Only the families asked for are computed, each with the values it has
// among all of them; asking for none is refused.
TEST(ComputeDescriptors, ComputesOnlyTheFamiliesAskedFor) {
  const Mesh shape = shapes::bumpy(3);
  const DualGraph dual = buildDualGraph(shape);
  const FaceDescriptors all = computeDescriptors(shape, dual);
  DescriptorOptions o;
  o.compute = {false, false, true, false, true, false};  // SDF and HKS
  const FaceDescriptors some = computeDescriptors(shape, dual, o);
  EXPECT_EQ(some.names, (std::vector<std::string>{"sdf", "hks0", "hks1", "hks2", "hks3", "hks4"}));
  ASSERT_EQ(some.columns(), 6);
  EXPECT_EQ(some.values.col(0), all.values.col(2));
  EXPECT_EQ(some.values.rightCols(5), all.values.rightCols(5));
  o.compute = {false, true, false, true, false, false};  // CF and SC, without the AGD
  const FaceDescriptors geodesic = computeDescriptors(shape, dual, o);
  ASSERT_EQ(geodesic.columns(), 6);
  EXPECT_EQ(geodesic.kinds.front(), DescriptorKind::ConformalFactor);
  EXPECT_EQ(geodesic.values.col(0), all.values.col(1));
  EXPECT_EQ(geodesic.values.rightCols(5), all.values.middleCols(3, 5));
  o.compute = {false, false, false, false, false, true};
  EXPECT_THROW(computeDescriptors(shape, dual, o), InvalidInput);
}

TEST(ComputeDescriptors, BitIdenticalAtAnyThreadCount) {
  const Mesh shape = shapes::combine(shapes::bumpy(3), shapes::tube(0.4, 1.5, 24, 12), Eigen::Vector3d(4, 0, 0));
  const DualGraph dual = buildDualGraph(shape);
  Eigen::MatrixXd one, many;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = computeDescriptors(shape, dual).values;
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 4);
    many = computeDescriptors(shape, dual).values;
  }
  EXPECT_TRUE(one.allFinite());
  EXPECT_EQ(one, many);
}

TEST(ComputeDescriptors, ShapeContextBandsSetTheColumnCount) {
  const Mesh shape = shapes::icosphere(2);
  DescriptorOptions o;
  o.sc.bands = 5;
  o.sc.sampling.count = 16;  // differs from the AGD's: drawn separately
  o.hks.scales = 0;  // left out
  const FaceDescriptors d = computeDescriptors(shape, buildDualGraph(shape), o);
  EXPECT_EQ(d.columns(), 3 + 6);
  EXPECT_EQ(d.names.back(), "sc5");
}

TEST(ComputeDescriptors, HksScalesSetItsColumnCount) {
  const Mesh shape = shapes::icosphere(2);
  DescriptorOptions o;
  o.hks.scales = 3;
  const FaceDescriptors d = computeDescriptors(shape, buildDualGraph(shape), o);
  EXPECT_EQ(d.columns(), 3 + 5 + 3);
  EXPECT_EQ(d.names.back(), "hks2");
  EXPECT_EQ(d.kinds.back(), DescriptorKind::Hks);
}

TEST(ComputeDescriptors, RejectsMismatchedDualGraph) {
  EXPECT_THROW(computeDescriptors(shapes::icosphere(1), buildDualGraph(shapes::icosphere(2))), InvalidInput);
}
