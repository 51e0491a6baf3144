// Disjoint sets over 0..n-1 whose roots are the smallest members, so that
// component numbering never depends on the order of the unions.
#pragma once

#include <algorithm>
#include <numeric>
#include <vector>

namespace hexsort {

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

}  // namespace hexsort
