#include "weld.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <unordered_map>
#include <vector>

#include "geometry.h"

namespace hexsort {
namespace {

const Vec3& point(const SurfaceMesh& mesh, int v) {
  return mesh.vertices[static_cast<std::size_t>(v)];
}

double distance(const SurfaceMesh& mesh, int a, int b) {
  const Vec3 d = sub(point(mesh, a), point(mesh, b));
  return std::sqrt(dot(d, d));
}

// An open edge as its triangle has it: from corner `at` to the next.
struct OpenEdge {
  int triangle = 0;
  int at = 0;
};

// Every edge of the surface with its triangle count; the open ones (used by
// one triangle) in triangle order, and their vertices in increasing order.
struct OpenEdges {
  std::unordered_map<std::uint64_t, int> count;
  std::vector<OpenEdge> edges;
  std::vector<int> vertices;
};

OpenEdges open_edges(const SurfaceMesh& mesh) {
  OpenEdges e;
  e.count.reserve(mesh.triangles.size() * 3 / 2 + 1);
  for (const Tri& t : mesh.triangles)
    for (int i = 0; i < 3; ++i) ++e.count[edge_key(t[i], t[(i + 1) % 3])];
  std::vector<char> on_open(mesh.vertices.size(), 0);
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int i = 0; i < 3; ++i) {
      const Tri& tri = mesh.triangles[t];
      if (e.count[edge_key(tri[i], tri[(i + 1) % 3])] != 1) continue;
      e.edges.push_back({static_cast<int>(t), i});
      on_open[static_cast<std::size_t>(tri[i])] =
          on_open[static_cast<std::size_t>(tri[(i + 1) % 3])] = 1;
    }
  for (std::size_t v = 0; v < on_open.size(); ++v)
    if (on_open[v]) e.vertices.push_back(static_cast<int>(v));
  return e;
}

using Cube = std::array<std::int64_t, 3>;

// The cube of p, its numbers held within +-1e15 (coordinates near the
// largest doubles overflow the differences; such a cube only adds candidates).
Cube cube_of(const Vec3& p, const Vec3& lo, double cell) {
  Cube c{};
  for (int d = 0; d < 3; ++d) {
    const double x = std::floor((p[d] - lo[d]) / cell);
    c[d] = std::isfinite(x) ? static_cast<std::int64_t>(std::clamp(x, -1e15, 1e15)) : 0;
  }
  return c;
}

// 21 bits a coordinate wrap around: distinct cubes may share a key, which only
// adds candidates, each checked by its distance.
std::uint64_t cube_key(const Cube& c) {
  std::uint64_t k = 0;
  for (int d = 0; d < 3; ++d) k = (k << 21) | (static_cast<std::uint64_t>(c[d]) & 0x1fffffu);
  return k;
}

// Calls at(cube) for the 27 cubes around c, c among them.
template <class At>
void cubes_around(const Cube& c, At&& at) {
  for (std::int64_t dx = -1; dx <= 1; ++dx)
    for (std::int64_t dy = -1; dy <= 1; ++dy)
      for (std::int64_t dz = -1; dz <= 1; ++dz) at(Cube{c[0] + dx, c[1] + dy, c[2] + dz});
}

// The corner of the box around `points`, and its largest side.
double bounds(const std::vector<Vec3>& points, Vec3& lo) {
  lo = points.empty() ? Vec3{0, 0, 0} : points[0];
  Vec3 hi = lo;
  for (const Vec3& p : points)
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::min(lo[d], p[d]);
      hi[d] = std::max(hi[d], p[d]);
    }
  double extent = 0;
  for (int d = 0; d < 3; ++d) extent = std::max(extent, hi[d] - lo[d]);
  return extent;
}

// The open-edge vertices bucketed in cubes of side `cell`, so that the
// vertices within `cell` of one are in the 27 cubes around its own.
class VertexGrid {
 public:
  VertexGrid(const SurfaceMesh& mesh, const std::vector<int>& vertices, double cell) : mesh_(mesh) {
    std::vector<Vec3> points;
    for (int v : vertices) points.push_back(point(mesh, v));
    // A cell far below the extent would overflow the cube numbers; there
    // such a cell holds only equal points anyway.
    cell_ = std::max(cell, bounds(points, lo_) * 1e-12);
    for (int v : vertices) cells_[cube_key(cube_of(point(mesh, v), lo_, cell_))].push_back(v);
  }

  // Calls visit(w) for every bucketed vertex in the cubes around v's.
  template <class Visit>
  void around(int v, Visit&& visit) const {
    const Cube c = cube_of(point(mesh_, v), lo_, cell_);
    cubes_around(c, [&](const Cube& cube) {
      const auto it = cells_.find(cube_key(cube));
      if (it != cells_.end())
        for (int w : it->second) visit(w);
    });
  }

 private:
  const SurfaceMesh& mesh_;
  Vec3 lo_{};
  double cell_ = 1;
  std::unordered_map<std::uint64_t, std::vector<int>> cells_;
};

// The open edges listed by the cubes along them, in levels of cubes 4 times
// larger each, the first twice `reach`: an edge goes into the first level
// where it is at most `span` cubes long (64, fewer for over 62,500 open
// edges, down to 4 past a million, so that the lists stay within some 8 to
// 10 million entries), sampled every half cube. So a long edge beside short
// ones costs as little as they do, and edges apart share no cube, however
// long (a box around a long edge would hold every point near it). A point
// within `reach` of an edge lies in one of the 27 cubes around one the edge
// is listed in: a sample is within a quarter cube of the nearest point of the
// edge, and that within half a cube of the point. The lists are one sorted
// array of (level and cube, edge).
class EdgeGrid {
 public:
  EdgeGrid(const SurfaceMesh& mesh, const OpenEdges& open, double reach,
           std::int64_t limit = kWeldSearchLimit)
      : seen_(open.edges.size(), -1), limit_(limit) {
    std::vector<Vec3> points;
    for (const OpenEdge& e : open.edges)
      points.push_back(point(mesh, mesh.triangles[static_cast<std::size_t>(e.triangle)][e.at]));
    first_ = std::max(2 * reach, bounds(points, lo_) * 1e-12);
    const double span = std::clamp(
        4e6 / static_cast<double>(std::max<std::size_t>(open.edges.size(), 1)), 4.0, 64.0);
    for (std::size_t i = 0; i < open.edges.size(); ++i) {
      const Tri& t = mesh.triangles[static_cast<std::size_t>(open.edges[i].triangle)];
      const Vec3& p = point(mesh, t[open.edges[i].at]);
      const Vec3 pq = sub(point(mesh, t[(open.edges[i].at + 1) % 3]), p);
      const double length = std::sqrt(dot(pq, pq));
      int level = 0;
      double cell = first_;
      for (; length > span * cell && level < kLevels - 1; ++level) cell *= 4;
      levels_used_ |= 1u << level;
      const double steps = std::ceil(2 * length / cell);
      const int n = std::isfinite(steps) ? static_cast<int>(std::clamp(steps, 1.0, 2 * span)) : 1;
      std::uint64_t last = 0;
      for (int k = 0; k <= n; ++k) {
        const std::uint64_t key =
            level_key(level, cube_of(add(p, scale(pq, double(k) / n)), lo_, cell));
        if (k > 0 && key == last) continue;
        entries_.push_back({key, static_cast<int>(i)});
        last = key;
      }
    }
    std::sort(entries_.begin(), entries_.end());
  }

  // Calls visit(i) once for every open edge i listed in the cubes around
  // p's, at every level; nothing once `limit` visits are made in all
  // (exhausted()).
  template <class Visit>
  void around(const Vec3& p, Visit&& visit) {
    if (exhausted()) return;
    ++query_;
    double cell = first_;
    for (int level = 0; level < kLevels; ++level, cell *= 4) {
      if (!(levels_used_ & (1u << level))) continue;
      const Cube c = cube_of(p, lo_, cell);
      cubes_around(c, [&](const Cube& cube) {
        const std::uint64_t key = level_key(level, cube);
        for (auto it = std::lower_bound(entries_.begin(), entries_.end(), Entry{key, -1});
             it != entries_.end() && it->key == key && visits_ <= limit_; ++it)
          if (seen_[static_cast<std::size_t>(it->edge)] != query_ && ++visits_ <= limit_) {
            seen_[static_cast<std::size_t>(it->edge)] = query_;
            visit(it->edge);
          }
      });
    }
  }

  // Whether the search stopped short (`limit`): what it found is partial.
  bool exhausted() const { return visits_ > limit_; }

 private:
  // Levels up to cubes 4^31 times the first: past any part's extent.
  static constexpr int kLevels = 32;
  struct Entry {
    std::uint64_t key;
    int edge;
    bool operator<(const Entry& o) const { return key != o.key ? key < o.key : edge < o.edge; }
  };
  // The level in the top 5 bits, the cube's 19 bits a coordinate below (wrapping
  // only adds candidates, each checked by its distance).
  static std::uint64_t level_key(int level, const Cube& c) {
    std::uint64_t k = static_cast<std::uint64_t>(level);
    for (int d = 0; d < 3; ++d) k = (k << 19) | (static_cast<std::uint64_t>(c[d]) & 0x7ffffu);
    return k;
  }
  Vec3 lo_{};
  double first_ = 1;
  std::uint32_t levels_used_ = 0;
  std::vector<Entry> entries_;
  std::vector<std::int64_t> seen_;  // per edge: the last query that visited it
  std::int64_t query_ = 0;
  std::int64_t visits_ = 0;
  std::int64_t limit_ = 0;
};

// Where vertex v lies on an open edge of another triangle: the edge's index,
// the distance to it and the parameter along it, from its first corner.
struct OnEdge {
  int edge = -1;
  double distance = 0;
  double along = 0;
};

// The open edge nearest to v within `reach` that v lies beside, strictly
// between its ends and farther than `reach` from both (else v is a crack's
// vertex to merge, not a T-junction): no edge of v's own, nor one v is the
// third corner of. Ties go to the edge listed first.
OnEdge edge_beside(const SurfaceMesh& mesh, const OpenEdges& open, EdgeGrid& grid, int v,
                   double reach) {
  OnEdge best;
  const Vec3& p = point(mesh, v);
  grid.around(p, [&](int i) {
    const OpenEdge& e = open.edges[static_cast<std::size_t>(i)];
    const Tri& t = mesh.triangles[static_cast<std::size_t>(e.triangle)];
    const int a = t[e.at], b = t[(e.at + 1) % 3];
    if (t[0] == v || t[1] == v || t[2] == v) return;
    if (distance(mesh, v, a) <= reach || distance(mesh, v, b) <= reach) return;
    const Vec3 ab = sub(point(mesh, b), point(mesh, a));
    const double along = dot(sub(p, point(mesh, a)), ab) / dot(ab, ab);
    if (!(along > 0 && along < 1)) return;
    const Vec3 off = sub(p, add(point(mesh, a), scale(ab, along)));
    const double d = std::sqrt(dot(off, off));
    if (d > reach ||
        (best.edge >= 0 && (d > best.distance || (d == best.distance && i > best.edge))))
      return;
    best = {i, d, along};
  });
  return best;
}

bool same_side(const SurfaceMesh& mesh, const Tri& t, const Vec3& normal) {
  return dot(doubled_area_vector(mesh.vertices, t), normal) > 0;
}

// Splits each open edge that open-edge vertices lie on (within `reach`) at
// them, its triangle into a fan around its third corner, when every piece of
// the edge is then used by two triangles: it is an open edge of the other
// side, or a piece of a split there too (both sides divide the edge, each
// where the other does not). So a split always closes the crack where it is
// made; the copy of a vertex nearer than the weld left on an edge is no
// T-junction. A triangle splits at one edge a pass; a fan that would turn a
// triangle over or repeat an edge the surface has is not made. Returns the
// number of edges split.
int split_t_junctions(SurfaceMesh& mesh, double reach, std::int64_t search_limit, WeldInfo& info) {
  const OpenEdges open = open_edges(mesh);
  if (open.edges.empty()) return 0;
  EdgeGrid grid(mesh, open, reach, search_limit);
  // The vertices on each edge, by their place along it.
  std::map<int, std::vector<std::pair<double, int>>> on;
  for (int v : open.vertices)
    if (const OnEdge at = edge_beside(mesh, open, grid, v, reach); at.edge >= 0)
      on[at.edge].push_back({at.along, v});
  if (grid.exhausted()) {  // no split on a partial search
    info.t_junction_search_stopped = true;
    return 0;
  }
  struct Split {
    std::vector<Tri> fan;
    std::vector<std::uint64_t> pieces;
    int points = 0;
  };
  std::map<int, Split> splits;  // by edge
  std::vector<char> taken(mesh.triangles.size(), 0);
  for (auto& [edge, points] : on) {
    const OpenEdge& e = open.edges[static_cast<std::size_t>(edge)];
    if (taken[static_cast<std::size_t>(e.triangle)]) continue;  // at another edge this pass
    const Tri& t = mesh.triangles[static_cast<std::size_t>(e.triangle)];
    const int a = t[e.at], b = t[(e.at + 1) % 3], c = t[(e.at + 2) % 3];
    const Vec3 normal = doubled_area_vector(mesh.vertices, {a, b, c});
    std::sort(points.begin(), points.end());
    Split split;
    split.points = static_cast<int>(points.size());
    bool fine = true;
    int from = a;
    for (std::size_t k = 0; k <= points.size() && fine; ++k) {
      const int to = k < points.size() ? points[k].second : b;
      split.fan.push_back({from, to, c});
      split.pieces.push_back(edge_key(from, to));
      fine = same_side(mesh, split.fan.back(), normal) &&
             (k == points.size() || !open.count.count(edge_key(to, c)));
      from = to;
    }
    if (!fine) continue;
    taken[static_cast<std::size_t>(e.triangle)] = 1;
    splits.emplace(edge, std::move(split));
  }
  // Drop the splits that leave a piece used once or thrice, until none does.
  for (bool dropped = true; dropped;) {
    std::unordered_map<std::uint64_t, int> uses;
    for (const auto& [edge, split] : splits)
      for (std::uint64_t piece : split.pieces) ++uses[piece];
    dropped = false;
    for (auto it = splits.begin(); it != splits.end();) {
      const bool closes =
          std::all_of(it->second.pieces.begin(), it->second.pieces.end(), [&](std::uint64_t piece) {
            const auto there = open.count.find(piece);
            return uses[piece] + (there == open.count.end() ? 0 : there->second) == 2;
          });
      if (closes) {
        ++it;
        continue;
      }
      it = splits.erase(it);
      dropped = true;
    }
  }
  if (splits.empty()) return 0;
  std::vector<const std::vector<Tri>*> fans(mesh.triangles.size(), nullptr);
  for (const auto& [edge, split] : splits) {
    fans[static_cast<std::size_t>(open.edges[static_cast<std::size_t>(edge)].triangle)] =
        &split.fan;
    info.t_junction_vertices += split.points;
  }
  std::vector<Tri> triangles;
  triangles.reserve(mesh.triangles.size() + 2 * splits.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (fans[t])
      triangles.insert(triangles.end(), fans[t]->begin(), fans[t]->end());
    else
      triangles.push_back(mesh.triangles[t]);
  }
  mesh.triangles = std::move(triangles);
  return static_cast<int>(splits.size());
}

}  // namespace

SurfaceMesh weld_open_edges(SurfaceMesh mesh, double tolerance, WeldInfo* info,
                            std::int64_t search_limit) {
  WeldInfo result;
  result.tolerance = tolerance;
  const OpenEdges edges = open_edges(mesh);
  result.open_edges_before = result.open_edges_after = static_cast<int>(edges.edges.size());
  if (tolerance > 0 && !edges.vertices.empty()) {
    const VertexGrid grid(mesh, edges.vertices, tolerance);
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
    }
    // A vertex that lies on another face's edge, where that face has no
    // vertex, is a T-junction: the edge is split there. Each pass splits a
    // triangle at one edge, so a corner triangle may take a few.
    for (int pass = 0; pass < 8; ++pass) {
      const int split = split_t_junctions(mesh, tolerance, search_limit, result);
      if (split == 0) break;
      result.split_edges += split;
    }
    if (result.merged_vertices > 0 || result.split_edges > 0)
      result.open_edges_after = static_cast<int>(open_edges(mesh).edges.size());
  }
  if (info) *info = result;
  return mesh;
}

std::optional<double> crack_width(const SurfaceMesh& mesh, double limit) {
  if (!(limit > 0)) return std::nullopt;
  const OpenEdges open = open_edges(mesh);
  if (open.vertices.empty()) return std::nullopt;
  const VertexGrid vertices(mesh, open.vertices, limit);
  EdgeGrid edges(mesh, open, limit);
  double widest = 0;
  for (int v : open.vertices) {
    double nearest = limit * 2;  // beyond the limit: no partner yet
    vertices.around(v, [&](int w) {
      if (w == v || open.count.count(edge_key(v, w))) return;
      nearest = std::min(nearest, distance(mesh, v, w));
    });
    if (const OnEdge at = edge_beside(mesh, open, edges, v, limit); at.edge >= 0)
      nearest = std::min(nearest, at.distance);
    if (nearest > limit || edges.exhausted()) return std::nullopt;
    widest = std::max(widest, nearest);
  }
  return widest;
}

}  // namespace hexsort
