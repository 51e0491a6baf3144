#include "weld.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "geometry.h"

namespace hexsort {
namespace {

// Every edge of the surface with its triangle count, and the vertices of the
// open ones (used by one triangle), in increasing order.
struct OpenEdges {
  std::unordered_map<std::uint64_t, int> count;
  std::vector<int> vertices;
  int open = 0;
};

OpenEdges open_edges(const SurfaceMesh& mesh) {
  OpenEdges e;
  e.count.reserve(mesh.triangles.size() * 3 / 2 + 1);
  for (const Tri& t : mesh.triangles)
    for (int i = 0; i < 3; ++i) ++e.count[edge_key(t[i], t[(i + 1) % 3])];
  std::vector<char> on_open(mesh.vertices.size(), 0);
  for (const auto& [key, n] : e.count) {
    if (n != 1) continue;
    ++e.open;
    on_open[static_cast<std::size_t>(edge_key_first(key))] =
        on_open[static_cast<std::size_t>(edge_key_second(key))] = 1;
  }
  for (std::size_t v = 0; v < on_open.size(); ++v)
    if (on_open[v]) e.vertices.push_back(static_cast<int>(v));
  return e;
}

// The open-edge vertices bucketed in cubes of side `cell`, so that the
// vertices within `cell` of one are in the 27 cubes around its own.
class Grid {
 public:
  Grid(const SurfaceMesh& mesh, const std::vector<int>& vertices, double cell) : mesh_(mesh) {
    lo_ = hi_ =
        vertices.empty() ? Vec3{0, 0, 0} : mesh.vertices[static_cast<std::size_t>(vertices[0])];
    for (int v : vertices)
      for (int d = 0; d < 3; ++d) {
        lo_[d] = std::min(lo_[d], mesh.vertices[static_cast<std::size_t>(v)][d]);
        hi_[d] = std::max(hi_[d], mesh.vertices[static_cast<std::size_t>(v)][d]);
      }
    // A cell far below the extent would overflow the cube numbers; there
    // such a cell holds only equal points anyway.
    double extent = 0;
    for (int d = 0; d < 3; ++d) extent = std::max(extent, hi_[d] - lo_[d]);
    cell_ = std::max(cell, extent * 1e-12);
    for (int v : vertices) cells_[key(cube(v))].push_back(v);
  }

  // Calls visit(w) for every bucketed vertex in the cubes around v's.
  template <class Visit>
  void around(int v, Visit&& visit) const {
    const std::array<std::int64_t, 3> c = cube(v);
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const auto it = cells_.find(key({c[0] + dx, c[1] + dy, c[2] + dz}));
          if (it == cells_.end()) continue;
          for (int w : it->second) visit(w);
        }
  }

 private:
  std::array<std::int64_t, 3> cube(int v) const {
    const Vec3& p = mesh_.vertices[static_cast<std::size_t>(v)];
    std::array<std::int64_t, 3> c{};
    for (int d = 0; d < 3; ++d)
      c[d] = static_cast<std::int64_t>(std::floor((p[d] - lo_[d]) / cell_));
    return c;
  }
  static std::uint64_t key(const std::array<std::int64_t, 3>& c) {
    // 21 bits a coordinate wrap around: distinct cubes may share a key, which
    // only adds candidates, each checked by its distance.
    std::uint64_t k = 0;
    for (int d = 0; d < 3; ++d) k = (k << 21) | (static_cast<std::uint64_t>(c[d]) & 0x1fffffu);
    return k;
  }

  const SurfaceMesh& mesh_;
  Vec3 lo_{}, hi_{};
  double cell_ = 1;
  std::unordered_map<std::uint64_t, std::vector<int>> cells_;
};

double distance(const SurfaceMesh& mesh, int a, int b) {
  const Vec3 d =
      sub(mesh.vertices[static_cast<std::size_t>(a)], mesh.vertices[static_cast<std::size_t>(b)]);
  return std::sqrt(dot(d, d));
}

}  // namespace

SurfaceMesh weld_open_edges(SurfaceMesh mesh, double tolerance, WeldInfo* info) {
  WeldInfo result;
  result.tolerance = tolerance;
  const OpenEdges edges = open_edges(mesh);
  result.open_edges_before = result.open_edges_after = edges.open;
  if (tolerance > 0 && !edges.vertices.empty()) {
    const Grid grid(mesh, edges.vertices, tolerance);
    std::vector<int> into(mesh.vertices.size(),
                          -1);  // the vertex each open-edge vertex merges into
    for (int v : edges.vertices) {
      if (into[static_cast<std::size_t>(v)] >= 0) continue;
      into[static_cast<std::size_t>(v)] = v;  // v keeps its place
      grid.around(v, [&](int w) {
        if (into[static_cast<std::size_t>(w)] >= 0) return;  // smaller ones are placed
        if (distance(mesh, v, w) > tolerance || edges.count.count(edge_key(v, w))) return;
        into[static_cast<std::size_t>(w)] = v;
        ++result.merged_vertices;
      });
    }
    if (result.merged_vertices > 0) {
      std::vector<Tri> kept;
      kept.reserve(mesh.triangles.size());
      for (Tri t : mesh.triangles) {
        for (int& v : t)
          if (into[static_cast<std::size_t>(v)] >= 0) v = into[static_cast<std::size_t>(v)];
        if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) {
          ++result.dropped_triangles;
          continue;
        }
        kept.push_back(t);
      }
      mesh.triangles = std::move(kept);
      result.open_edges_after = open_edges(mesh).open;
    }
  }
  if (info) *info = result;
  return mesh;
}

double crack_width(const SurfaceMesh& mesh, double limit) {
  if (!(limit > 0)) return 0;
  const OpenEdges edges = open_edges(mesh);
  if (edges.vertices.empty()) return 0;
  const Grid grid(mesh, edges.vertices, limit);
  double widest = 0;
  for (int v : edges.vertices) {
    double nearest = limit * 2;  // beyond the limit: no partner yet
    grid.around(v, [&](int w) {
      if (w == v || edges.count.count(edge_key(v, w))) return;
      nearest = std::min(nearest, distance(mesh, v, w));
    });
    if (nearest > limit) return 0;
    widest = std::max(widest, nearest);
  }
  return widest;
}

}  // namespace hexsort
