// SPDX-License-Identifier: GPL-3.0-or-later
#include "coseg/graph_cut.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <iostream>
#include <string>

#include <maxflow/graph.h>

#include "coseg/errors.hpp"

namespace coseg {
namespace {

using FlowGraph = maxflow::Graph<double, double, double>;

void validateProblem(const LabelingProblem& p) {
  if (p.nodes < 0) throw InvalidInput("labeling problem: node count is negative");
  if (p.labels < 1) throw InvalidInput("labeling problem: has " + std::to_string(p.labels) + " labels, needs >= 1");
  if (p.dataCost.rows() != p.nodes || p.dataCost.cols() != p.labels)
    throw InvalidInput("labeling problem: data cost is " + std::to_string(p.dataCost.rows()) + " x " +
                       std::to_string(p.dataCost.cols()) + ", expected nodes x labels = " + std::to_string(p.nodes) +
                       " x " + std::to_string(p.labels));
  if (!p.dataCost.allFinite()) {
    for (int v = 0; v < p.nodes; ++v)
      for (int l = 0; l < p.labels; ++l)
        if (!std::isfinite(p.dataCost(v, l)))
          throw InvalidInput("labeling problem: data cost of node " + std::to_string(v) + ", label " +
                             std::to_string(l) + " is not finite");
  }
  for (size_t e = 0; e < p.edges.size(); ++e) {
    const WeightedEdge& edge = p.edges[e];
    if (edge.a < 0 || edge.a >= p.nodes || edge.b < 0 || edge.b >= p.nodes)
      throw InvalidInput("labeling problem: edge " + std::to_string(e) + " (" + std::to_string(edge.a) + ", " +
                         std::to_string(edge.b) + ") has an end outside [0, " + std::to_string(p.nodes) + ")");
    if (!(edge.weight >= 0) || !std::isfinite(edge.weight))
      throw InvalidInput("labeling problem: edge " + std::to_string(e) + " has weight " +
                         std::to_string(edge.weight) + ", must be finite and >= 0");
  }
}

void validateLabeling(const LabelingProblem& p, const Eigen::VectorXi& labeling, const char* what) {
  if (labeling.size() != p.nodes)
    throw InvalidInput(std::string("labeling problem: ") + what + " has " + std::to_string(labeling.size()) +
                       " labels, problem has " + std::to_string(p.nodes) + " nodes");
  for (int v = 0; v < p.nodes; ++v)
    if (labeling[v] < 0 || labeling[v] >= p.labels)
      throw InvalidInput(std::string("labeling problem: ") + what + " gives node " + std::to_string(v) + " label " +
                         std::to_string(labeling[v]) + ", outside [0, " + std::to_string(p.labels) + ")");
}

double energyOf(const LabelingProblem& p, const Eigen::VectorXi& labeling) {
  double data = 0.0;
  for (int v = 0; v < p.nodes; ++v) data += p.dataCost(v, labeling[v]);
  double smooth = 0.0;
  for (const WeightedEdge& e : p.edges)
    if (labeling[e.a] != labeling[e.b]) smooth += e.weight;
  return data + smooth;
}

[[noreturn]] void maxflowError(const char* message) {
  throw SolverError(std::string("alpha-expansion: maxflow failed: ") + (message ? message : "unknown error"));
}

std::atomic<bool> warnedAboutRise{false};

/// The expansion move of label alpha: a binary problem on the nodes not
/// labeled alpha, x_v = 1 meaning "switch to alpha" (sink side of the cut).
class ExpansionMove {
 public:
  explicit ExpansionMove(const LabelingProblem& p)
      : problem_(p),
        graph_(p.nodes, static_cast<int>(p.edges.size()), maxflowError),
        nodeOf_(p.nodes),
        cost0_(p.nodes),
        cost1_(p.nodes) {}

  /// The labeling after the best expansion of alpha from `labels`; false if
  /// no node could change (every node already has alpha).
  bool propose(const Eigen::VectorXi& labels, int alpha, Eigen::VectorXi& proposal) {
    const LabelingProblem& p = problem_;
    int count = 0;
    for (int v = 0; v < p.nodes; ++v) {
      if (labels[v] == alpha) {
        nodeOf_[v] = -1;
      } else {
        nodeOf_[v] = count;
        cost0_[count] = p.dataCost(v, labels[v]);
        cost1_[count] = p.dataCost(v, alpha);
        ++count;
      }
    }
    if (count == 0) return false;
    // One graph serves every move: reset() keeps its node and arc arrays, so
    // a move allocates nothing (see bench_refine for the measured cost).
    graph_.reset();
    graph_.add_node(count);
    for (const WeightedEdge& e : p.edges) {
      if (e.a == e.b || e.weight == 0) continue;
      const int ia = nodeOf_[e.a], ib = nodeOf_[e.b];
      if (ia < 0 && ib < 0) continue;  // both alpha: never cut by this move
      if (ia < 0) {                    // a is alpha: cut iff b keeps its label
        cost0_[ib] += e.weight;
      } else if (ib < 0) {
        cost0_[ia] += e.weight;
      } else {
        // E(x_a, x_b) with A = E(0,0) = w[l_a != l_b], B = E(0,1) = C =
        // E(1,0) = w, D = E(1,1) = 0, written as
        // A + (C - A) x_a + (D - C) x_b + (B + C - A - D)(1 - x_a) x_b
        // (Kolmogorov & Zabih 2004); B + C - A - D >= 0 since Potts is a metric.
        const double a = (labels[e.a] != labels[e.b]) ? e.weight : 0.0;
        cost1_[ia] += e.weight - a;
        cost1_[ib] -= e.weight;
        graph_.add_edge(ia, ib, 2.0 * e.weight - a, 0.0);
      }
    }
    for (int i = 0; i < count; ++i) {
      const double m = std::min(cost0_[i], cost1_[i]);
      // Source capacity is paid on the sink side (x = 1), sink capacity on the source side.
      graph_.add_tweights(i, cost1_[i] - m, cost0_[i] - m);
    }
    graph_.maxflow();
    proposal = labels;
    for (int v = 0; v < p.nodes; ++v)
      if (nodeOf_[v] >= 0 && graph_.what_segment(nodeOf_[v]) == FlowGraph::SINK) proposal[v] = alpha;
    return true;
  }

 private:
  const LabelingProblem& problem_;
  FlowGraph graph_;
  std::vector<int> nodeOf_;
  std::vector<double> cost0_, cost1_;
};

}  // namespace

double labelingEnergy(const LabelingProblem& problem, const Eigen::VectorXi& labeling) {
  validateProblem(problem);
  validateLabeling(problem, labeling, "labeling");
  return energyOf(problem, labeling);
}

AlphaExpansionResult alphaExpansion(const LabelingProblem& problem, const Eigen::VectorXi& initial,
                                    const AlphaExpansionOptions& options) {
  validateProblem(problem);
  validateLabeling(problem, initial, "initial labeling");
  if (options.maxSweeps < 0)
    throw InvalidInput("AlphaExpansionOptions.maxSweeps is " + std::to_string(options.maxSweeps) + ", must be >= 0");

  AlphaExpansionResult result;
  result.labels = initial;
  result.energy = energyOf(problem, initial);
  if (problem.nodes == 0 || problem.labels == 1) return result;

  ExpansionMove move(problem);
  Eigen::VectorXi proposal;
  int failures = 0;  // consecutive moves that did not lower the energy
  // Converged after `labels` consecutive failures, or `labels - 1` after a
  // success: the label that succeeded need not be tried again, as a move from
  // the best expansion of alpha to alpha cannot lower the energy (its moves
  // are a subset of the ones it was best among).
  int enough = problem.labels;
  while (result.sweeps < options.maxSweeps && failures < enough) {
    ++result.sweeps;
    for (int alpha = 0; alpha < problem.labels && failures < enough; ++alpha) {
      bool improved = false;
      if (move.propose(result.labels, alpha, proposal)) {
        const double energy = energyOf(problem, proposal);
        if (energy < result.energy) {
          result.labels.swap(proposal);
          result.energy = energy;
          improved = true;
        } else if (energy > result.energy + 1e-9 * std::max(1.0, std::abs(result.energy)) &&
                   !warnedAboutRise.exchange(true)) {
          // The move contains the current labeling, so its minimum cut cannot
          // be worse; a rise can only come from rounding in the flow.
          std::cerr << "coseg: warning: alpha-expansion move " << alpha << " would raise the energy from "
                    << result.energy << " to " << energy << " (floating-point rounding); move rejected\n";
        }
      }
      failures = improved ? 0 : failures + 1;
      if (improved) enough = problem.labels - 1;
      result.energyPerMove.push_back(result.energy);
    }
  }
  return result;
}

}  // namespace coseg
