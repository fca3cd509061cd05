// SPDX-License-Identifier: GPL-3.0-or-later
// Exact k-nearest neighbours under a metric, with pivots; see spectral.hpp.
#include <tbb/parallel_for.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <string>

#include "coseg/errors.hpp"
#include "coseg/spectral.hpp"
#include "coseg/spread.hpp"

namespace coseg {

std::vector<std::vector<std::pair<double, int>>> nearestNeighbors(int n, int m,
                                                                  const std::function<double(int, int)>& squared,
                                                                  int pivots, const ShapeSpread* spread) {
  if (m < 1 || m >= n || pivots < 1)
    throw InvalidInput("nearestNeighbors: need 1 <= m < n and pivots >= 1 (m = " + std::to_string(m) +
                       ", n = " + std::to_string(n) + ", pivots = " + std::to_string(pivots) + ")");
  const int P = std::min(pivots, n);
  // Farthest-point pivots from point 0; root distances to each.
  Eigen::MatrixXd toPivot(n, P);
  std::vector<double> nearestPivot(n, std::numeric_limits<double>::infinity());
  int pivot = 0;
  for (int p = 0; p < P; ++p) {
    tbb::parallel_for(0, n, [&](int j) { toPivot(j, p) = std::sqrt(std::max(0.0, squared(pivot, j))); });
    int next = 0;
    for (int j = 0; j < n; ++j) {
      nearestPivot[j] = std::min(nearestPivot[j], toPivot(j, p));
      if (nearestPivot[j] > nearestPivot[next]) next = j;
    }
    pivot = next;
  }
  std::vector<int> order(n);
  for (int j = 0; j < n; ++j) order[j] = j;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return toPivot(a, 0) < toPivot(b, 0); });
  std::vector<int> position(n);
  for (int q = 0; q < n; ++q) position[order[q]] = q;

  // Rounding can break the triangle inequality by a few ulps: a candidate is
  // skipped only when its bound clears the current m-th distance by more.
  const auto beyond = [](double bound, double radius) { return bound > radius * (1 + 1e-9) + 1e-300; };
  std::vector<std::vector<std::pair<double, int>>> out(n);
  const ShapeSpread& processes = spread ? *spread : singleProcess();
  runOwned(processes, itemOwners(n, processes.ranks()), [&](size_t row) {
    const int i = static_cast<int>(row);
    std::priority_queue<std::pair<double, int>> best;  // the m smallest (d, j) so far; top = the largest
    const auto radius = [&] { return best.size() < static_cast<size_t>(m) ? std::numeric_limits<double>::infinity()
                                                                          : std::sqrt(std::max(0.0, best.top().first)); };
    const auto consider = [&](int j) {
      const double r = radius();
      for (int p = 0; p < P; ++p)
        if (beyond(std::abs(toPivot(j, p) - toPivot(i, p)), r)) return;
      const std::pair<double, int> candidate(squared(i, j), j);
      if (best.size() < static_cast<size_t>(m)) {
        best.push(candidate);
      } else if (candidate < best.top()) {
        best.pop();
        best.push(candidate);
      }
    };
    // Outward from i along the first pivot's order; a side ends where its
    // gap alone exceeds the radius (every point further out has a larger gap).
    int down = position[i] - 1, up = position[i] + 1;
    while (down >= 0 || up < n) {
      const double r = radius();
      const double gapDown = down >= 0 ? toPivot(i, 0) - toPivot(order[down], 0) : std::numeric_limits<double>::infinity();
      const double gapUp = up < n ? toPivot(order[up], 0) - toPivot(i, 0) : std::numeric_limits<double>::infinity();
      if (beyond(std::min(gapDown, gapUp), r)) break;
      if (gapDown <= gapUp) consider(order[down--]);
      else consider(order[up++]);
    }
    std::vector<std::pair<double, int>>& list = out[i];
    list.reserve(m);
    while (!best.empty()) list.push_back(best.top()), best.pop();
    std::reverse(list.begin(), list.end());
  }, [&](size_t i, std::string& bytes) {
    bytes::put<std::int64_t>(bytes, static_cast<std::int64_t>(out[i].size()));
    for (const auto& [d, j] : out[i]) bytes::put<double>(bytes, d), bytes::put<int>(bytes, j);
  }, [&](size_t i, bytes::Reader& in) {
    out[i].resize(static_cast<size_t>(in.get<std::int64_t>()));
    for (auto& [d, j] : out[i]) d = in.get<double>(), j = in.get<int>();
  });
  return out;
}

}  // namespace coseg
