// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file graph_cut.hpp
/// Multi-label optimization by alpha-expansion (Boykov, Veksler, Zabih 2001),
/// the "multi-label optimization technique [31]" of the paper (section 5).
///
/// It minimizes the Potts energy with per-edge weights
///
///     E(L) = sum_v D(v, l_v) + sum_{(u,v)} w_uv [l_u != l_v],
///
/// where D is `LabelingProblem::dataCost` (any finite values) and w_uv >= 0
/// the edge weights (Eq. 5 with omega and Eq. 7 folded into w_uv by the
/// caller). Each expansion move ("every node keeps its label or switches to
/// alpha") is solved exactly by one s-t minimum cut (Kolmogorov's maxflow
/// library); since the Potts term is a metric the move energy is submodular,
/// and the local minimum reached is within a factor 2 of the global one.
#include <Eigen/Core>
#include <vector>

namespace coseg {

/// An undirected edge of a labeling problem.
struct WeightedEdge {
  int a = 0;  ///< first node
  int b = 0;  ///< second node
  /// Cost paid when a and b take different labels (>= 0, finite).
  double weight = 0;
};

/// A Potts labeling problem.
struct LabelingProblem {
  int nodes = 0;
  int labels = 0;
  /// nodes x labels: D(v, l), finite.
  Eigen::MatrixXd dataCost;
  /// Edges between distinct nodes; an edge listed twice counts twice. Self
  /// loops are allowed and cost nothing.
  std::vector<WeightedEdge> edges;
};

struct AlphaExpansionOptions {
  /// At most this many sweeps over the labels (one expansion move per label
  /// and sweep, labels in order 0, 1, ..., labels-1).
  int maxSweeps = 20;
};

struct AlphaExpansionResult {
  /// nodes: the labeling reached (a local minimum w.r.t. expansion moves
  /// unless maxSweeps ran out).
  Eigen::VectorXi labels;
  /// E(labels).
  double energy = 0;
  /// Sweeps started (the last one found no improving move unless maxSweeps
  /// ran out).
  int sweeps = 0;
  /// Energy after each attempted move, in order (non-increasing: a move that
  /// would not lower the energy is rejected).
  std::vector<double> energyPerMove;
};

/// Minimizes E(L) by alpha-expansion from `initial` (nodes labels in
/// [0, labels)). Labels are tried in a fixed order until every label's move
/// fails to lower the energy: `labels` consecutive failures, or `labels - 1`
/// after a success (the label that succeeded cannot gain again). A move whose cut raises the energy (only
/// possible through floating-point rounding) is rejected and reported once
/// on stderr. Deterministic.
/// \throw InvalidInput on mismatched sizes, labels or edge ends out of
///        range, non-finite costs or negative / non-finite weights.
AlphaExpansionResult alphaExpansion(const LabelingProblem& problem, const Eigen::VectorXi& initial,
                                    const AlphaExpansionOptions& options = {});

/// E(labeling) for `problem` (summed in node then edge order).
/// \throw InvalidInput as alphaExpansion.
double labelingEnergy(const LabelingProblem& problem, const Eigen::VectorXi& labeling);

}  // namespace coseg
