// SPDX-License-Identifier: GPL-3.0-or-later
// The guided stage's correspondence (transferParts) and its referee
// (carryBack) on planted animals: the parts reach the other shapes by where
// they sit, whatever the pose, and a labeling that mixes the parts carries
// back worse than the truth.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "coseg/dual_graph.hpp"
#include "coseg/guided.hpp"
#include "coseg/synthetic.hpp"

namespace {

struct Planted {
  std::vector<coseg::Mesh> meshes;
  std::vector<coseg::DualGraph> graphs;
  std::vector<Eigen::VectorXi> truth;
};

/// Animals (torso, leg, head, tail), randomly rotated and of varied
/// proportions, with the legs split by where they stand: the two nearer
/// the head are front legs (part 4).
Planted animals(int shapes, uint64_t seed) {
  coseg::SyntheticOptions o;
  o.kind = coseg::SyntheticKind::Animal;
  o.shapes = shapes;
  o.minFaces = 2000;
  o.maxFaces = 3000;
  o.seed = seed;
  o.randomRotation = true;
  Planted p;
  for (coseg::LabeledMesh& m : coseg::syntheticFamily(o)) {
    p.graphs.push_back(coseg::buildDualGraph(m.mesh));
    const coseg::DualGraph& g = p.graphs.back();
    Eigen::RowVector3d head = Eigen::RowVector3d::Zero(), tail = Eigen::RowVector3d::Zero();
    double headArea = 0, tailArea = 0;
    for (Eigen::Index t = 0; t < m.labels.size(); ++t) {
      if (m.labels[t] == 2) head += g.centroid.row(t) * g.area[t], headArea += g.area[t];
      if (m.labels[t] == 3) tail += g.centroid.row(t) * g.area[t], tailArea += g.area[t];
    }
    head /= headArea;
    tail /= tailArea;
    const Eigen::RowVector3d dir = (head - tail).normalized();
    const double middle = 0.5 * (head + tail).dot(dir);
    for (Eigen::Index t = 0; t < m.labels.size(); ++t)
      if (m.labels[t] == 1 && g.centroid.row(t).dot(dir) > middle) m.labels[t] = 4;
    p.truth.push_back(m.labels);
    p.meshes.push_back(std::move(m.mesh));
  }
  return p;
}

std::vector<Eigen::VectorXi> transfer(const Planted& p, const std::vector<int>& labeled) {
  std::vector<const coseg::Mesh*> meshes;
  std::vector<const coseg::DualGraph*> graphs;
  std::vector<Eigen::VectorXi> fixed(p.meshes.size());
  for (size_t i = 0; i < p.meshes.size(); ++i) meshes.push_back(&p.meshes[i]), graphs.push_back(&p.graphs[i]);
  for (int i : labeled) fixed[static_cast<size_t>(i)] = p.truth[static_cast<size_t>(i)];
  return coseg::transferParts(meshes, graphs, fixed, 5, 64);
}

/// The area share of shape i's faces of `part` (-1: all) whose label is the truth's.
double accuracy(const Planted& p, size_t i, const Eigen::VectorXi& labels, int part = -1) {
  double ok = 0, all = 0;
  for (Eigen::Index t = 0; t < labels.size(); ++t) {
    if (part >= 0 && p.truth[i][t] != part) continue;
    all += p.graphs[i].area[t];
    ok += labels[t] == p.truth[i][t] ? p.graphs[i].area[t] : 0.0;
  }
  return ok / all;
}

TEST(TransferParts, CarriesThePartsToRotatedShapesOfOtherProportions) {
  const Planted p = animals(6, 5);
  const std::vector<Eigen::VectorXi> moved = transfer(p, {0});
  EXPECT_EQ(moved[0].maxCoeff(), -1) << "the labeled shape gets no transferred part";
  double mean = 0;
  for (size_t i = 1; i < p.meshes.size(); ++i) {
    EXPECT_GE(accuracy(p, i, moved[i]), 0.7) << "shape " << i;
    EXPECT_GE(accuracy(p, i, moved[i], 0), 0.85) << "the torso of shape " << i;
    mean += accuracy(p, i, moved[i]) / static_cast<double>(p.meshes.size() - 1);
  }
  // Front and hind legs look alike and differ in where they sit, which the
  // animals' proportions change: the transfer gets most of the rest.
  EXPECT_GE(mean, 0.8);
}

TEST(TransferParts, TheSameAtAnyThreadCountAndFromSeveralLabeledShapes) {
  const Planted p = animals(5, 7);
  std::vector<Eigen::VectorXi> one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = transfer(p, {0, 1});
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = transfer(p, {0, 1});
  }
  for (size_t i = 0; i < one.size(); ++i) EXPECT_TRUE(one[i] == two[i]) << "shape " << i;
  EXPECT_EQ(one[1].maxCoeff(), -1);
  for (size_t i = 2; i < p.meshes.size(); ++i) EXPECT_GE(accuracy(p, i, one[i]), 0.8) << "shape " << i;
}

TEST(TransferParts, RefusesTooFewSamplesNoLabeledShapeAndMismatchedSizes) {
  const Planted p = animals(2, 3);
  std::vector<const coseg::Mesh*> meshes{&p.meshes[0], &p.meshes[1]};
  std::vector<const coseg::DualGraph*> graphs{&p.graphs[0], &p.graphs[1]};
  std::vector<Eigen::VectorXi> fixed{p.truth[0], Eigen::VectorXi()};
  EXPECT_THROW(coseg::transferParts(meshes, graphs, fixed, 5, 1), coseg::InvalidInput);
  EXPECT_THROW(coseg::transferParts(meshes, graphs, {Eigen::VectorXi(), Eigen::VectorXi()}, 5, 64),
               coseg::InvalidInput);
  EXPECT_THROW(coseg::transferParts(meshes, graphs, {p.truth[1], Eigen::VectorXi()}, 5, 64), coseg::InvalidInput);
}

TEST(CarryBack, TheTruthCarriesBackBetterThanLabelsThatMixTheParts) {
  const Planted p = animals(6, 9);
  std::vector<coseg::RefineShape> shapes;
  std::vector<Eigen::MatrixXd> features;
  for (size_t i = 0; i < p.meshes.size(); ++i) {
    // Features that tell the torso, the legs, the head and the tail apart,
    // but not front legs from hind legs: one indicator column per kind.
    Eigen::MatrixXd f = Eigen::MatrixXd::Zero(p.truth[i].size(), 4);
    for (Eigen::Index t = 0; t < f.rows(); ++t) f(t, p.truth[i][t] == 4 ? 1 : p.truth[i][t]) = 1;
    features.push_back(f + 0.05 * Eigen::MatrixXd::Random(f.rows(), f.cols()));
  }
  for (size_t i = 0; i < p.meshes.size(); ++i) shapes.push_back(coseg::RefineShape{&p.graphs[i], &features[i]});
  std::vector<Eigen::VectorXi> fixed(p.meshes.size());
  fixed[0] = p.truth[0];
  coseg::CommonOptions common;
  common.clusters = 5;
  coseg::RefineOptions ro;
  ro.contextWeight = 1;
  const double truth = coseg::carryBack(shapes, p.truth, fixed, common, ro);
  // The others' heads and tails swapped: parts the features keep apart, mixed.
  std::vector<Eigen::VectorXi> swapped = p.truth;
  for (size_t i = 1; i < swapped.size(); ++i)
    for (Eigen::Index t = 0; t < swapped[i].size(); ++t)
      if (swapped[i][t] == 2 || swapped[i][t] == 3) swapped[i][t] = 5 - swapped[i][t];
  const double mixed = coseg::carryBack(shapes, swapped, fixed, common, ro);
  EXPECT_GE(truth, 0.9);
  EXPECT_LT(mixed, truth - 0.05);
  EXPECT_THROW(coseg::carryBack(shapes, p.truth, std::vector<Eigen::VectorXi>(p.meshes.size()), common, ro),
               coseg::InvalidInput);
}

}  // namespace
