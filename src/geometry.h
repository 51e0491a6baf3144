// Small shared helpers: keys for edges and faces, tet faces, orientation.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "types.h"

namespace hexsort {

// splitmix64's finalizer: spreads every input bit over the output.
inline std::uint64_t mix_bits(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// A hash of exact coordinates (-0 as 0), for looking positions up: cheaper
// than std::hash<double>.
template <std::size_t N>
std::uint64_t coordinates_hash(const std::array<double, N>& x) {
  std::uint64_t h = 0;
  for (double v : x) h = mix_bits(h ^ std::bit_cast<std::uint64_t>(v + 0.0));
  return h;
}

// An undirected edge as one 64-bit key (smaller vertex in the high half).
inline std::uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) |
         static_cast<std::uint32_t>(b);
}
inline int edge_key_first(std::uint64_t k) { return static_cast<int>(k >> 32); }
inline int edge_key_second(std::uint64_t k) { return static_cast<int>(k & 0xffffffffu); }

// An unordered triangle as its sorted vertices.
using FaceKey = std::array<int, 3>;
inline FaceKey face_key(Tri f) {
  // Three compare-and-swaps: std::sort's general path costs more on three ints.
  if (f[1] < f[0]) std::swap(f[0], f[1]);
  if (f[2] < f[1]) std::swap(f[1], f[2]);
  if (f[1] < f[0]) std::swap(f[0], f[1]);
  return f;
}
// a == b, spelled out: std::array's == calls memcmp out of line.
inline bool same_key(const FaceKey& a, const FaceKey& b) {
  return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
}
inline bool same_tet(const Tet& a, const Tet& b) {
  return a[0] == b[0] && a[1] == b[1] && a[2] == b[2] && a[3] == b[3];
}
struct FaceKeyHash {
  std::size_t operator()(const FaceKey& f) const {
    std::uint64_t h = static_cast<std::uint32_t>(f[0]);
    h = h * 0x9E3779B97F4A7C15ull ^ static_cast<std::uint32_t>(f[1]);
    h = h * 0x9E3779B97F4A7C15ull ^ static_cast<std::uint32_t>(f[2]);
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
};

// The face of `t` opposite its vertex i, oriented outward for a positive tet.
inline Tri tet_face(const Tet& t, int i) {
  static constexpr int kFace[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  return {t[kFace[i][0]], t[kFace[i][1]], t[kFace[i][2]]};
}

// The six edges of a tet as local vertex pairs, and which of them joins local
// vertices i and j (-1 when i == j).
inline constexpr int kTetEdges[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
inline constexpr int kTetEdgeBetween[4][4] = {
    {-1, 0, 1, 2}, {0, -1, 3, 4}, {1, 3, -1, 5}, {2, 4, 5, -1}};

// The edges of a triangle surface by their lower vertex (CSR): an edge is found
// by scanning a handful of ints, far cheaper than a hash lookup in an inner
// loop. Each edge has one slot (its index); vertices from `num_vertices` on
// (Steiner points of a tet mesh, say) have none.
struct SurfaceEdgeIndex {
  std::vector<int> start, other;  // edges (a, other[i]) for i in [start[a], start[a + 1])

  SurfaceEdgeIndex() = default;
  // `side_slots`, when given, receives the slot of every triangle side
  // (3 f + k: from vertex k to vertex k + 1), as find would give it.
  SurfaceEdgeIndex(const std::vector<Tri>& triangles, std::size_t num_vertices,
                   std::vector<int>* side_slots = nullptr) {
    start.assign(num_vertices + 1, 0);
    for (const Tri& t : triangles)
      for (int k = 0; k < 3; ++k) ++start[std::min(t[k], t[(k + 1) % 3]) + 1];
    for (std::size_t v = 0; v < num_vertices; ++v) start[v + 1] += start[v];
    other.assign(start[num_vertices], -1);  // room counted per triangle side: half stays -1
    if (side_slots) side_slots->resize(3 * triangles.size());
    for (std::size_t f = 0; f < triangles.size(); ++f)
      for (int k = 0; k < 3; ++k) {
        const Tri& t = triangles[f];
        const int a = std::min(t[k], t[(k + 1) % 3]), b = std::max(t[k], t[(k + 1) % 3]);
        int i = start[a];
        while (other[i] != -1 && other[i] != b) ++i;
        other[i] = b;
        if (side_slots) (*side_slots)[3 * f + k] = i;  // where it is before the squeeze
      }
    // Squeezed out, in order, so that a lookup scans only real edges.
    std::vector<int> moved_to;  // per place before the squeeze: the slot after it
    if (side_slots) moved_to.assign(other.size(), -1);
    int kept = 0;
    for (std::size_t v = 0; v < num_vertices; ++v) {
      const int begin = start[v];
      start[v] = kept;
      for (int i = begin; i < start[v + 1] && other[i] != -1; ++i) {
        if (side_slots) moved_to[i] = kept;
        other[kept++] = other[i];
      }
    }
    start[num_vertices] = kept;
    other.resize(kept);
    if (side_slots)
      for (int& slot : *side_slots) slot = moved_to[slot];
  }
  // The slot of edge (a, b), or -1 when it is no surface edge.
  int find(int a, int b) const {
    if (a > b) std::swap(a, b);
    if (a < 0 || static_cast<std::size_t>(a) + 1 >= start.size()) return -1;
    for (int i = start[a]; i < start[a + 1]; ++i)
      if (other[i] == b) return i;
    return -1;
  }
  std::size_t slots() const { return other.size(); }
  // The slots of the six edges kTetEdges of tet `t` (-1: no surface edge),
  // as find gives them, with one scan of each vertex's edges instead of a
  // search per edge. The highest vertex has none to the others.
  std::array<int, 6> tet_slots(const std::array<int, 4>& t) const {
    std::array<int, 6> slot = {-1, -1, -1, -1, -1, -1};
    const int top = std::max(std::max(t[0], t[1]), std::max(t[2], t[3]));
    for (int i = 0; i < 4; ++i) {
      const int a = t[i];
      if (a == top || a < 0 || static_cast<std::size_t>(a) + 1 >= start.size()) continue;
      for (int k = start[a]; k < start[a + 1]; ++k)
        for (int j = 0; j < 4; ++j)
          if (t[j] == other[k]) slot[kTetEdgeBetween[i][j]] = k;
    }
    return slot;
  }
};

// Lists per node in one flat array (CSR), a graph's neighbour lists say: node
// i's are items[start[i], start[i + 1]), without an allocation per node. Built
// a node at a time, in node order (push_back to `items`, then end_node), or
// all at once by lists_of.
struct FlatGraph {
  std::vector<int> start{0}, items;

  std::size_t size() const { return start.size() - 1; }
  std::span<const int> operator[](std::size_t i) const {
    return {items.data() + start[i], items.data() + start[i + 1]};
  }
  // Closes the current node; the next push_back goes to the node after it.
  void end_node() { start.push_back(static_cast<int>(items.size())); }

  // Item i (of `num_items`) listed, in item order, under each of the
  // `num_nodes` nodes that `each(i, add)` adds.
  template <class Each>
  static FlatGraph lists_of(std::size_t num_nodes, std::size_t num_items, Each&& each) {
    FlatGraph g;
    g.start.assign(num_nodes + 1, 0);
    for (std::size_t i = 0; i < num_items; ++i) each(i, [&](int v) { ++g.start[v + 1]; });
    for (std::size_t v = 0; v < num_nodes; ++v) g.start[v + 1] += g.start[v];
    g.items.resize(g.start[num_nodes]);
    std::vector<int> fill(g.start.begin(), g.start.end() - 1);
    for (std::size_t i = 0; i < num_items; ++i)
      each(i, [&](int v) { g.items[fill[v]++] = static_cast<int>(i); });
    return g;
  }
};

// Each vertex's triangles, in triangle order.
inline FlatGraph vertex_triangles(const SurfaceMesh& m) {
  return FlatGraph::lists_of(m.vertices.size(), m.triangles.size(), [&](std::size_t f, auto&& add) {
    for (int v : m.triangles[f]) add(v);
  });
}

// Each vertex's successors: for each triangle in order that has it, the
// vertex after it there (its ring, once per triangle, on a closed surface).
inline FlatGraph vertex_successors(const SurfaceMesh& m) {
  FlatGraph g =
      FlatGraph::lists_of(m.vertices.size(), 3 * m.triangles.size(),
                          [&](std::size_t h, auto&& add) { add(m.triangles[h / 3][h % 3]); });
  for (int& h : g.items) h = m.triangles[h / 3][(h % 3 + 1) % 3];
  return g;
}

// Triangles (as vertex sets) by their lowest vertex (CSR): whether a face is
// one of them is a scan of a handful of keys, not a hash lookup.
struct TriangleIndex {
  std::vector<int> start, id;  // triangles id[i] for i in [start[v], start[v + 1])
  std::vector<FaceKey> keys;   // keys[i]: the vertices of triangle id[i], sorted

  TriangleIndex(const std::vector<Tri>& triangles, std::size_t num_vertices) {
    start.assign(num_vertices + 1, 0);
    for (const Tri& t : triangles) ++start[face_key(t)[0] + 1];
    for (std::size_t v = 0; v < num_vertices; ++v) start[v + 1] += start[v];
    id.resize(triangles.size());
    keys.resize(triangles.size());
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (std::size_t f = 0; f < triangles.size(); ++f) {
      const FaceKey k = face_key(triangles[f]);
      id[fill[k[0]]] = static_cast<int>(f);
      keys[fill[k[0]]++] = k;
    }
  }
  // The first triangle with the vertices of `key` (sorted), or -1.
  int find(const FaceKey& key) const {
    if (key[0] < 0 || static_cast<std::size_t>(key[2]) + 1 >= start.size()) return -1;
    for (int i = start[key[0]]; i < start[key[0] + 1]; ++i)
      if (same_key(keys[i], key)) return id[i];
    return -1;
  }
  bool contains(const FaceKey& key) const { return find(key) >= 0; }
  // Calls visit(f) for every triangle f with the vertices of `key`; their number.
  template <class Visit>
  int for_each_with(const FaceKey& key, Visit&& visit) const {
    if (key[0] < 0 || static_cast<std::size_t>(key[2]) + 1 >= start.size()) return 0;
    int n = 0;
    for (int i = start[key[0]]; i < start[key[0] + 1]; ++i)
      if (same_key(keys[i], key)) visit(id[i]), ++n;
    return n;
  }
};

inline Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3 scale(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
inline double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

// Twice the area of triangle t of `points`, along its normal (b − a) × (c − a).
inline Vec3 doubled_area_vector(const std::vector<Vec3>& points, const Tri& t) {
  const Vec3& a = points[static_cast<std::size_t>(t[0])];
  return cross(sub(points[static_cast<std::size_t>(t[1])], a),
               sub(points[static_cast<std::size_t>(t[2])], a));
}

// Six times the signed volume of (a, b, c, d): positive when d lies on the side
// of the normal (b − a) × (c − a).
inline double orient3d(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  return dot(cross(sub(b, a), sub(c, a)), sub(d, a));
}

// Centre and radius of the sphere through a, b, c, d; false when they are flat.
inline bool circumsphere(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, Vec3& centre,
                         double& radius) {
  const Vec3 u = sub(b, a), v = sub(c, a), w = sub(d, a);
  const double det = 2 * dot(u, cross(v, w));
  if (std::fabs(det) < 1e-300) return false;
  const Vec3 x = add(add(scale(cross(v, w), dot(u, u)), scale(cross(w, u), dot(v, v))),
                     scale(cross(u, v), dot(w, w)));
  const Vec3 o = scale(x, 1 / det);
  centre = add(a, o);
  radius = std::sqrt(dot(o, o));
  return std::isfinite(radius);
}

}  // namespace hexsort
