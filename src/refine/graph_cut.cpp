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

/// How the flow graph numbers its nodes and orders its arcs.
struct FlowLayout {
  /// The nodes in the flow graph's order, and the edges that can become arcs
  /// in the order they are added; both empty for the problem's own order.
  std::vector<int> order, arcs;
};

/// The median distance between the numbers of an edge's two ends, over at
/// most 1024 edges spread over the list (0 without edges).
int medianIndexGap(const LabelingProblem& p) {
  const size_t m = p.edges.size(), stride = std::max<size_t>(1, m / 1024);
  std::vector<int> gap;
  for (size_t e = 0; e < m; e += stride)
    if (p.edges[e].a != p.edges[e].b) gap.push_back(std::abs(p.edges[e].a - p.edges[e].b));
  if (gap.empty()) return 0;
  std::nth_element(gap.begin(), gap.begin() + gap.size() / 2, gap.end());
  return gap[gap.size() / 2];
}

/// The nodes in breadth-first order over the edges, each component from its
/// lowest node.
std::vector<int> breadthFirstOrder(const LabelingProblem& p) {
  std::vector<int> start(p.nodes + 1, 0);
  for (const WeightedEdge& e : p.edges)
    if (e.a != e.b) ++start[e.a + 1], ++start[e.b + 1];
  for (int v = 0; v < p.nodes; ++v) start[v + 1] += start[v];
  std::vector<int> neighbours(start[p.nodes]), fill(start.begin(), start.end() - 1);
  for (const WeightedEdge& e : p.edges)
    if (e.a != e.b) neighbours[fill[e.a]++] = e.b, neighbours[fill[e.b]++] = e.a;
  std::vector<int> order;
  order.reserve(p.nodes);
  std::vector<bool> seen(p.nodes, false);
  for (int root = 0; root < p.nodes; ++root) {
    if (seen[root]) continue;
    seen[root] = true;
    order.push_back(root);
    for (size_t next = order.size() - 1; next < order.size(); ++next) {
      const int v = order[next];
      for (int i = start[v]; i < start[v + 1]; ++i)
        if (!seen[neighbours[i]]) seen[neighbours[i]] = true, order.push_back(neighbours[i]);
    }
  }
  return order;
}

/// The problem's own numbering where neighbours are near each other in it;
/// otherwise breadth-first, with the arcs sorted by the earlier place of
/// their two ends.
/// Mesh files often list their faces in no spatial order (PSB Armadillo's
/// neighbouring faces lie a median of 10,000 numbers apart), and the flow's
/// search trees walk the graph along its arcs: a node record is 48 bytes, so
/// such a walk leaves the cache at nearly every step. Where the file's order
/// is already local (most PSB meshes: a median gap of 1-400), it is kept, as
/// measured faster than breadth-first there.
FlowLayout flowLayout(const LabelingProblem& p) {
  constexpr int kLocalGap = 2048;
  FlowLayout layout;
  if (medianIndexGap(p) <= kLocalGap) return layout;
  for (int e = 0; e < static_cast<int>(p.edges.size()); ++e)
    if (p.edges[e].a != p.edges[e].b && p.edges[e].weight != 0) layout.arcs.push_back(e);
  layout.order = breadthFirstOrder(p);
  // The arcs by the earlier place of their two ends (a counting sort).
  std::vector<int> place(p.nodes), first(p.nodes + 1, 0);
  for (int i = 0; i < p.nodes; ++i) place[layout.order[i]] = i;
  auto key = [&](int e) { return std::min(place[p.edges[e].a], place[p.edges[e].b]); };
  for (int e : layout.arcs) ++first[key(e) + 1];
  for (int i = 0; i < p.nodes; ++i) first[i + 1] += first[i];
  std::vector<int> sorted(layout.arcs.size());
  for (int e : layout.arcs) sorted[first[key(e)]++] = e;
  layout.arcs = std::move(sorted);
  return layout;
}

/// The expansion move of label alpha: a binary problem on the nodes not
/// labeled alpha, x_v = 1 meaning "switch to alpha" (sink side of the cut).
/// The flow graph's numbering (flowLayout) changes neither the capacities
/// (the same numbers, summed in the problem's edge order) nor the cut: the
/// nodes that can reach the sink once the flow is maximal, which is the same
/// set for every maximum flow.
class ExpansionMove {
 public:
  explicit ExpansionMove(const LabelingProblem& p)
      : problem_(p),
        graph_(p.nodes, static_cast<int>(p.edges.size()), maxflowError),
        layout_(flowLayout(p)),
        nodeOf_(p.nodes),
        cost0_(p.nodes),
        cost1_(p.nodes) {}

  /// The labeling after the best expansion of alpha from `labels`; false if
  /// no node could change (every node already has alpha).
  bool propose(const Eigen::VectorXi& labels, int alpha, Eigen::VectorXi& proposal) {
    const LabelingProblem& p = problem_;
    const bool own = layout_.order.empty();
    int count = 0;
    for (int i = 0; i < p.nodes; ++i) {
      const int v = own ? i : layout_.order[i];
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
        if (own) graph_.add_edge(ia, ib, arcCapacity(e, labels), 0.0);
      }
    }
    for (int index : layout_.arcs) {  // the arcs, when not in the problem's own order
      const WeightedEdge& e = p.edges[index];
      const int ia = nodeOf_[e.a], ib = nodeOf_[e.b];
      if (ia < 0 || ib < 0) continue;
      graph_.add_edge(ia, ib, arcCapacity(e, labels), 0.0);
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
  /// The arc of an edge whose two ends keep their labels: B + C - A - D of
  /// the decomposition above, 2w less w where the two labels differ.
  static double arcCapacity(const WeightedEdge& e, const Eigen::VectorXi& labels) {
    return 2.0 * e.weight - ((labels[e.a] != labels[e.b]) ? e.weight : 0.0);
  }

  const LabelingProblem& problem_;
  FlowGraph graph_;
  FlowLayout layout_;
  std::vector<int> nodeOf_;            // the flow graph's node of each problem node, -1 for alpha
  std::vector<double> cost0_, cost1_;  // terminal costs, by flow graph node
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
