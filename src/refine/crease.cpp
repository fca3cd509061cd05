// SPDX-License-Identifier: GPL-3.0-or-later
// creaseScore: how well a labeling's boundaries follow concave creases; the
// referee of the split-and-merge moves and of the pipeline's restarts.
#include <string>

#include "coseg/errors.hpp"
#include "coseg/refine.hpp"

namespace coseg {

double creaseScore(const std::vector<const DualGraph*>& graphs, const std::vector<Eigen::VectorXi>& labels) {
  if (graphs.size() != labels.size())
    throw InvalidInput("creaseScore: " + std::to_string(labels.size()) + " labelings for " +
                       std::to_string(graphs.size()) + " graphs");
  double bend = 0, length = 0;
  for (size_t s = 0; s < graphs.size(); ++s) {
    if (!graphs[s] || labels[s].size() != graphs[s]->nodeCount())
      throw InvalidInput("creaseScore: shape " + std::to_string(s) + " has " + std::to_string(labels[s].size()) +
                         " labels for " + (graphs[s] ? std::to_string(graphs[s]->nodeCount()) : std::string("no")) +
                         " triangles");
    for (const DualEdge& e : graphs[s]->edges)
      if (labels[s][e.a] != labels[s][e.b]) {
        length += e.length;
        if (!e.convex) bend += e.length * e.bend;
      }
  }
  return length > 0 ? bend / length : 0.0;
}

}  // namespace coseg
