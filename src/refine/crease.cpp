// SPDX-License-Identifier: GPL-3.0-or-later
// creaseScore: how well a labeling's boundaries follow concave creases; the
// referee of the split-and-merge moves and of the pipeline's restarts.
#include <array>
#include <string>

#include "coseg/errors.hpp"
#include "coseg/refine.hpp"
#include "coseg/spread.hpp"

namespace coseg {

double creaseScore(const std::vector<const DualGraph*>& graphs, const std::vector<Eigen::VectorXi>& labels,
                   const ShapeSpread& spread) {
  if (graphs.size() != labels.size())
    throw InvalidInput("creaseScore: " + std::to_string(labels.size()) + " labelings for " +
                       std::to_string(graphs.size()) + " graphs");
  for (size_t s = 0; s < graphs.size(); ++s)
    if (!graphs[s] || labels[s].size() != graphs[s]->nodeCount())
      throw InvalidInput("creaseScore: shape " + std::to_string(s) + " has " + std::to_string(labels[s].size()) +
                         " labels for " + (graphs[s] ? std::to_string(graphs[s]->nodeCount()) : std::string("no")) +
                         " triangles");
  // Per shape, on its owner (which alone holds its edges): the length of
  // its boundaries and their concave bend; summed in shape order.
  std::vector<std::array<double, 2>> sums(graphs.size(), {0.0, 0.0});
  const ShareTopic topic("crease");
  runOwned(
      spread, graphOwners(graphs, spread.ranks()),
      [&](size_t s) {
        for (const DualEdge& e : graphs[s]->edges)
          if (labels[s][e.a] != labels[s][e.b]) {
            sums[s][1] += e.length;
            if (!e.convex) sums[s][0] += e.length * e.bend;
          }
      },
      [&](size_t s, std::string& out) { bytes::put<double>(out, sums[s][0]), bytes::put<double>(out, sums[s][1]); },
      [&](size_t s, bytes::Reader& in) { sums[s][0] = in.get<double>(), sums[s][1] = in.get<double>(); });
  double bend = 0, length = 0;
  for (const auto& [b, l] : sums) bend += b, length += l;
  return length > 0 ? bend / length : 0.0;
}

}  // namespace coseg
