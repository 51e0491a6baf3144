// Stage 2 helper: longest-edge bisection (see long_edges.h).
#include "long_edges.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <queue>
#include <unordered_map>
#include <vector>

#include "geometry.h"

namespace hexsort {

double longest_edge(const SurfaceMesh& s) {
  double longest2 = 0;
  for (const Tri& t : s.triangles)
    for (std::size_t i = 0; i < 3; ++i) {
      const Vec3 d = sub(s.vertices[static_cast<std::size_t>(t[i])],
                         s.vertices[static_cast<std::size_t>(t[(i + 1) % 3])]);
      longest2 = std::max(longest2, dot(d, d));
    }
  return std::sqrt(longest2);
}

int bisect_long_edges(SurfaceMesh& s, FeatureEdges& f, double max_length) {
  if (!(max_length > 0)) return 0;
  const double limit = max_length * max_length;
  const auto length2 = [&](int a, int b) {
    const Vec3 d =
        sub(s.vertices[static_cast<std::size_t>(a)], s.vertices[static_cast<std::size_t>(b)]);
    return dot(d, d);
  };

  // The longest edge on top; equal lengths by their vertices, for determinism.
  struct Long {
    double length2;
    int a, b;  // a < b
    bool operator<(const Long& o) const {
      if (length2 != o.length2) return length2 < o.length2;
      return a != o.a ? a > o.a : b > o.b;
    }
  };
  // Each edge of a closed surface runs a -> b, a < b, in one of its triangles.
  std::priority_queue<Long> longest;
  for (const Tri& t : s.triangles)
    for (std::size_t i = 0; i < 3; ++i) {
      const int a = t[i], b = t[(i + 1) % 3];
      if (a < b && length2(a, b) > limit) longest.push({length2(a, b), a, b});
    }
  if (longest.empty()) return 0;

  // Each edge's triangles (-1: none), and the feature edges by key.
  std::unordered_map<std::uint64_t, std::array<int, 2>> sides;
  sides.reserve(s.triangles.size() * 2);
  const auto attach = [&](int a, int b, int t) {
    auto [it, added] = sides.try_emplace(edge_key(a, b), std::array<int, 2>{t, -1});
    if (!added) it->second[it->second[0] < 0 ? 0 : 1] = t;
  };
  const auto detach = [&](int a, int b, int t) {
    std::array<int, 2>& two = sides.at(edge_key(a, b));
    for (int& x : two)
      if (x == t) x = -1;
  };
  for (std::size_t t = 0; t < s.triangles.size(); ++t)
    for (std::size_t i = 0; i < 3; ++i)
      attach(s.triangles[t][i], s.triangles[t][(i + 1) % 3], static_cast<int>(t));
  struct Bend {
    std::uint8_t convex;
    double angle;
  };
  std::unordered_map<std::uint64_t, Bend> bends;
  for (std::size_t e = 0; e < f.edges.size(); ++e)
    bends.emplace(edge_key(f.edges[e][0], f.edges[e][1]), Bend{f.convex[e], f.angle[e]});

  int splits = 0;
  while (!longest.empty()) {
    const Long e = longest.top();
    longest.pop();
    const auto found = sides.find(edge_key(e.a, e.b));
    if (found == sides.end()) continue;  // split already, as a duplicate entry
    const std::array<int, 2> two = found->second;
    sides.erase(found);
    const int m = static_cast<int>(s.vertices.size());
    s.vertices.push_back(scale(
        add(s.vertices[static_cast<std::size_t>(e.a)], s.vertices[static_cast<std::size_t>(e.b)]),
        0.5));
    for (int t : two) {
      if (t < 0) continue;
      // t runs u -> w along the edge, c opposite: t keeps (u, m, c), n takes (m, w, c).
      Tri& tri = s.triangles[static_cast<std::size_t>(t)];
      std::size_t i = 0;
      while (!((tri[i] == e.a || tri[i] == e.b) &&
               (tri[(i + 1) % 3] == e.a || tri[(i + 1) % 3] == e.b)))
        ++i;
      const int u = tri[i], w = tri[(i + 1) % 3], c = tri[(i + 2) % 3];
      const int n = static_cast<int>(s.triangles.size());
      tri = {u, m, c};
      s.triangles.push_back({m, w, c});
      detach(w, c, t);
      attach(w, c, n);
      attach(u, m, t);
      attach(m, w, n);
      attach(m, c, t);
      attach(m, c, n);
      if (length2(m, c) > limit) longest.push({length2(m, c), std::min(m, c), std::max(m, c)});
    }
    for (int v : {e.a, e.b})
      if (length2(v, m) > limit) longest.push({length2(v, m), v, m});
    if (const auto bend = bends.find(edge_key(e.a, e.b)); bend != bends.end()) {
      const Bend b = bend->second;
      bends.erase(bend);
      bends.emplace(edge_key(e.a, m), b);
      bends.emplace(edge_key(m, e.b), b);
    }
    ++splits;
  }

  // The feature edges again, sorted; the midpoints on them of degree 2.
  std::vector<std::pair<std::array<int, 2>, Bend>> listed;
  listed.reserve(bends.size());
  for (const auto& [key, b] : bends)
    listed.push_back({{edge_key_first(key), edge_key_second(key)}, b});
  std::sort(listed.begin(), listed.end(),
            [](const auto& x, const auto& y) { return x.first < y.first; });
  const std::size_t nv = s.vertices.size();
  f.edges.clear();
  f.convex.clear();
  f.angle.clear();
  f.degree.resize(nv, 0);
  f.feature_vertex.resize(nv, 0);
  f.corner.resize(nv, 0);
  for (const auto& [edge, b] : listed) {
    f.edges.push_back(edge);
    f.convex.push_back(b.convex);
    f.angle.push_back(b.angle);
    for (int v : edge)
      if (static_cast<std::size_t>(v) >= nv - static_cast<std::size_t>(splits)) {
        f.degree[static_cast<std::size_t>(v)] = 2;
        f.feature_vertex[static_cast<std::size_t>(v)] = 1;
      }
  }
  return splits;
}

}  // namespace hexsort
