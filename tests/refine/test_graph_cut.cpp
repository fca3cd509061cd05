// SPDX-License-Identifier: GPL-3.0-or-later
// Alpha-expansion against exhaustive search on tiny graphs, and the
// properties every run must have: energy never rises, the result is a local
// minimum, the reported energy is the energy of the labels.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "coseg/errors.hpp"
#include "coseg/graph_cut.hpp"

namespace {

using coseg::AlphaExpansionResult;
using coseg::LabelingProblem;
using coseg::WeightedEdge;

LabelingProblem randomProblem(std::mt19937_64& rng, int nodes, int labels) {
  std::uniform_real_distribution<double> cost(0.0, 10.0), weight(0.0, 6.0), coin(0.0, 1.0);
  LabelingProblem p;
  p.nodes = nodes;
  p.labels = labels;
  p.dataCost.resize(nodes, labels);
  for (int v = 0; v < nodes; ++v)
    for (int l = 0; l < labels; ++l) p.dataCost(v, l) = cost(rng);
  for (int a = 0; a < nodes; ++a)
    for (int b = a + 1; b < nodes; ++b)
      if (coin(rng) < 0.6) p.edges.push_back({a, b, weight(rng)});
  return p;
}

/// A side x side grid with noisy data costs that favour label l on the
/// columns l * side / labels onwards (each other label costs `bias` more),
/// and edge weights uniform in [0.5, maxWeight]; data costs are drawn before
/// the edges.
LabelingProblem gridProblem(std::mt19937_64& rng, int side, int labels, double bias, double maxWeight) {
  std::uniform_real_distribution<double> cost(0.0, 5.0), weight(0.5, maxWeight);
  const int nodes = side * side;
  LabelingProblem p;
  p.nodes = nodes;
  p.labels = labels;
  p.dataCost.resize(nodes, labels);
  for (int v = 0; v < nodes; ++v)
    for (int l = 0; l < labels; ++l) p.dataCost(v, l) = cost(rng) + ((v % side) * labels / side == l ? 0.0 : bias);
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j) {
      if (i + 1 < side) p.edges.push_back({i * side + j, (i + 1) * side + j, weight(rng)});
      if (j + 1 < side) p.edges.push_back({i * side + j, i * side + j + 1, weight(rng)});
    }
  return p;
}

/// Each of `nodes` labels drawn uniformly from [0, labels).
Eigen::VectorXi randomLabels(std::mt19937_64& rng, int nodes, int labels) {
  Eigen::VectorXi x(nodes);
  for (int v = 0; v < nodes; ++v) x[v] = static_cast<int>(rng() % labels);
  return x;
}

/// The exhaustive minimum over all labels^nodes labelings.
double bruteForceMinimum(const LabelingProblem& p) {
  Eigen::VectorXi x = Eigen::VectorXi::Zero(p.nodes);
  double best = coseg::labelingEnergy(p, x);
  for (;;) {
    int v = 0;
    while (v < p.nodes && ++x[v] == p.labels) x[v++] = 0;
    if (v == p.nodes) break;
    best = std::min(best, coseg::labelingEnergy(p, x));
  }
  return best;
}

void expectConsistent(const LabelingProblem& p, const Eigen::VectorXi& initial, const AlphaExpansionResult& r) {
  EXPECT_DOUBLE_EQ(r.energy, coseg::labelingEnergy(p, r.labels));
  double previous = coseg::labelingEnergy(p, initial);
  for (double e : r.energyPerMove) {
    EXPECT_LE(e, previous);
    previous = e;
  }
  if (!r.energyPerMove.empty()) {
    EXPECT_EQ(r.energyPerMove.back(), r.energy);
  }
}

TEST(AlphaExpansion, TwoLabelsFromAllZeroIsTheExactMinimum) {
  // With two labels the expansion of label 1 from all-0 is the whole binary
  // problem, solved exactly by one max-flow.
  std::mt19937_64 rng(2024);
  for (int trial = 0; trial < 400; ++trial) {
    const int nodes = 1 + trial % 6;
    const LabelingProblem p = randomProblem(rng, nodes, 2);
    const Eigen::VectorXi zero = Eigen::VectorXi::Zero(nodes);
    const AlphaExpansionResult r = coseg::alphaExpansion(p, zero, {});
    expectConsistent(p, zero, r);
    EXPECT_NEAR(r.energy, bruteForceMinimum(p), 1e-9) << "trial " << trial;
  }
}

TEST(AlphaExpansion, ThreeLabelsWithinFactorTwoAndUsuallyOptimal) {
  std::mt19937_64 rng(77);
  int optimal = 0;
  const int trials = 600;
  for (int trial = 0; trial < trials; ++trial) {
    const int nodes = 2 + trial % 5;
    const LabelingProblem p = randomProblem(rng, nodes, 3);
    Eigen::VectorXi initial(nodes);
    for (int v = 0; v < nodes; ++v) initial[v] = static_cast<int>(rng() % 3);
    const AlphaExpansionResult r = coseg::alphaExpansion(p, initial, {});
    expectConsistent(p, initial, r);
    const double best = bruteForceMinimum(p);
    EXPECT_LE(r.energy, 2.0 * best + 1e-9) << "trial " << trial;  // Boykov et al. 2001, Potts
    EXPECT_GE(r.energy, best - 1e-9);
    if (r.energy <= best + 1e-9) ++optimal;
  }
  EXPECT_GE(optimal, trials * 95 / 100) << optimal << " of " << trials << " optimal";
}

TEST(AlphaExpansion, ResultIsALocalMinimumOnALargerGrid) {
  // 40 x 40 grid, 5 labels, noisy data: no single node can improve by
  // changing its label (each such change is part of some expansion move).
  std::mt19937_64 rng(5);
  const int side = 40, labels = 5, nodes = side * side;
  const LabelingProblem p = gridProblem(rng, side, labels, 1.5, 2.0);
  const Eigen::VectorXi initial = randomLabels(rng, nodes, labels);
  const AlphaExpansionResult r = coseg::alphaExpansion(p, initial, {});
  expectConsistent(p, initial, r);
  EXPECT_LT(r.energy, coseg::labelingEnergy(p, initial));
  EXPECT_GE(r.sweeps, 1);
  Eigen::VectorXi probe = r.labels;
  for (int v = 0; v < nodes; ++v) {
    for (int l = 0; l < labels; ++l) {
      probe[v] = l;
      EXPECT_GE(coseg::labelingEnergy(p, probe), r.energy - 1e-9) << "node " << v << " label " << l;
    }
    probe[v] = r.labels[v];
  }
  // Deterministic: the same call gives the same bits.
  const AlphaExpansionResult again = coseg::alphaExpansion(p, initial, {});
  EXPECT_TRUE(again.labels == r.labels);
  EXPECT_EQ(again.energy, r.energy);
}

TEST(AlphaExpansion, TheNodesNumberingDoesNotChangeTheLabels) {
  // A 120 x 120 grid, 4 labels, numbered row by row (neighbours near each
  // other: the flow graph keeps that numbering) and then at random (a median
  // gap of thousands: the flow graph renumbers it breadth-first). Both are
  // the same problem, so they must reach the same labels, node for node.
  std::mt19937_64 rng(11);
  const int side = 120, labels = 4, nodes = side * side;
  const LabelingProblem rows = gridProblem(rng, side, labels, 2.0, 3.0);
  const Eigen::VectorXi initial = randomLabels(rng, nodes, labels);

  std::vector<int> number(nodes);  // the shuffled number of each row-major node
  for (int v = 0; v < nodes; ++v) number[v] = v;
  std::shuffle(number.begin(), number.end(), rng);
  LabelingProblem shuffled = rows;
  Eigen::VectorXi shuffledInitial(nodes);
  for (int v = 0; v < nodes; ++v) {
    shuffled.dataCost.row(number[v]) = rows.dataCost.row(v);
    shuffledInitial[number[v]] = initial[v];
  }
  for (WeightedEdge& e : shuffled.edges) e = {number[e.a], number[e.b], e.weight};

  const AlphaExpansionResult a = coseg::alphaExpansion(rows, initial, {});
  const AlphaExpansionResult b = coseg::alphaExpansion(shuffled, shuffledInitial, {});
  EXPECT_LT(a.energy, coseg::labelingEnergy(rows, initial));
  int differ = 0;
  for (int v = 0; v < nodes; ++v) differ += a.labels[v] != b.labels[number[v]];
  EXPECT_EQ(differ, 0);
  EXPECT_NEAR(a.energy, b.energy, 1e-9 * std::abs(a.energy));
  EXPECT_EQ(a.sweeps, b.sweeps);
}

TEST(AlphaExpansion, StrongSmoothnessGivesOneLabelAndZeroSmoothnessGivesTheDataArgmin) {
  std::mt19937_64 rng(8);
  LabelingProblem p = randomProblem(rng, 6, 3);
  // Without edges each node takes its cheapest label.
  LabelingProblem free = p;
  free.edges.clear();
  const AlphaExpansionResult r0 = coseg::alphaExpansion(free, Eigen::VectorXi::Zero(6), {});
  for (int v = 0; v < 6; ++v) {
    Eigen::Index best;
    free.dataCost.row(v).minCoeff(&best);
    EXPECT_EQ(r0.labels[v], best);
  }
  // Chain with huge weights: one label everywhere, the one with the least total cost.
  p.edges.clear();
  for (int v = 0; v + 1 < 6; ++v) p.edges.push_back({v, v + 1, 1e6});
  const AlphaExpansionResult r1 = coseg::alphaExpansion(p, Eigen::VectorXi::Zero(6), {});
  Eigen::Index best;
  p.dataCost.colwise().sum().minCoeff(&best);
  EXPECT_TRUE((r1.labels.array() == best).all());
}

TEST(AlphaExpansion, NegativeDataCostsAndDuplicateEdgesAreHandled) {
  std::mt19937_64 rng(31);
  for (int trial = 0; trial < 100; ++trial) {
    LabelingProblem p = randomProblem(rng, 5, 2);
    p.dataCost.array() -= 7.0;               // energies may be negative
    if (!p.edges.empty()) p.edges.push_back(p.edges.front());  // listed twice: counts twice
    p.edges.push_back({2, 2, 3.0});           // a self loop costs nothing
    const AlphaExpansionResult r = coseg::alphaExpansion(p, Eigen::VectorXi::Zero(5), {});
    EXPECT_NEAR(r.energy, bruteForceMinimum(p), 1e-9);
  }
}

TEST(AlphaExpansion, LabelingEnergyByHand) {
  LabelingProblem p;
  p.nodes = 3;
  p.labels = 2;
  p.dataCost.resize(3, 2);
  p.dataCost << 1, 4, 2, 0, 5, 3;
  p.edges = {{0, 1, 1.5}, {1, 2, 2.0}, {0, 2, 0.25}};
  Eigen::VectorXi x(3);
  x << 0, 1, 1;
  EXPECT_DOUBLE_EQ(coseg::labelingEnergy(p, x), 1 + 0 + 3 + 1.5 + 0.25);
}

TEST(AlphaExpansion, InvalidProblemsAreRejected) {
  LabelingProblem p;
  p.nodes = 2;
  p.labels = 2;
  p.dataCost = Eigen::MatrixXd::Zero(2, 2);
  p.edges = {{0, 1, 1.0}};
  const Eigen::VectorXi ok = Eigen::VectorXi::Zero(2);
  EXPECT_NO_THROW(coseg::alphaExpansion(p, ok, {}));
  LabelingProblem bad = p;
  bad.edges = {{0, 2, 1.0}};
  EXPECT_THROW(coseg::alphaExpansion(bad, ok, {}), coseg::InvalidInput);
  bad = p;
  bad.edges = {{0, 1, -1.0}};
  EXPECT_THROW(coseg::alphaExpansion(bad, ok, {}), coseg::InvalidInput);
  bad = p;
  bad.dataCost(1, 1) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(coseg::alphaExpansion(bad, ok, {}), coseg::InvalidInput);
  bad = p;
  bad.dataCost = Eigen::MatrixXd::Zero(2, 3);
  EXPECT_THROW(coseg::alphaExpansion(bad, ok, {}), coseg::InvalidInput);
  Eigen::VectorXi outOfRange(2);
  outOfRange << 0, 2;
  EXPECT_THROW(coseg::alphaExpansion(p, outOfRange, {}), coseg::InvalidInput);
  EXPECT_THROW(coseg::alphaExpansion(p, Eigen::VectorXi::Zero(3), {}), coseg::InvalidInput);
}

}  // namespace
