// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Disjoint sets over 0..n-1, for the mesh stage's connectivity counts.
#include <algorithm>
#include <numeric>
#include <vector>

namespace coseg::detail {

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  /// Joins the sets of a and b; the smaller root index stays the root.
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

}  // namespace coseg::detail
