// Stage 2: isotropic re-meshing with protected feature edges and the sampled
// surface distance. The second (and last) translation unit that includes CGAL.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <functional>
#include <future>
#include <limits>
#include <mutex>
#include <numbers>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "geometry.h"
#include "long_edges.h"
#include "resize.h"
#include "surface.h"
#include "text.h"

namespace hexsort {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using Mesh = CGAL::Surface_mesh<Point>;
using VertexIndex = Mesh::Vertex_index;
using EdgeIndex = Mesh::Edge_index;

Point point(const Vec3& p) { return {p[0], p[1], p[2]}; }

double bbox_diagonal(const SurfaceMesh& m) {
  if (m.vertices.empty()) return 0;
  Vec3 lo = m.vertices[0], hi = lo;
  for (const Vec3& p : m.vertices)
    for (std::size_t d = 0; d < 3; ++d) {
      lo[d] = std::min(lo[d], p[d]);
      hi[d] = std::max(hi[d], p[d]);
    }
  double s = 0;
  for (std::size_t d = 0; d < 3; ++d) s += (hi[d] - lo[d]) * (hi[d] - lo[d]);
  return std::sqrt(s);
}

// The exact vertex positions and triangles (corner positions, sorted) of a
// surface. A sample of another surface on one of these is at distance 0 from
// it, so the part two surfaces share — most of it between repair rounds —
// needs no query.
using Corners = std::array<Vec3, 3>;
struct ValueHash {
  template <std::size_t N>
  std::size_t operator()(const std::array<double, N>& x) const {
    return static_cast<std::size_t>(coordinates_hash(x));
  }
  std::size_t operator()(const Corners& c) const {
    return ((*this)(c[0]) * 1000003u ^ (*this)(c[1])) * 1000003u ^ (*this)(c[2]);
  }
};
// Keys (positions, or a triangle's corners) held in numbered slots, found by
// their hash (open addressing, linear probing): the distances look up every
// vertex and triangle of a whole surface, where std::unordered_set's node per
// key costs more than the lookups. A slot is reused after its key is erased;
// `generation` tells its tenants apart.
template <class Key>
class SlotTable {
 public:
  // The slot of `key`, and whether it was added now.
  std::pair<int, bool> find_or_add(const Key& key) {
    if (2 * (size_ + 1) > table_.size()) rehash(std::max<std::size_t>(64, 2 * table_.size()));
    const std::uint64_t h = ValueHash{}(key);
    const std::size_t i = place(key, h);
    if (table_[i] >= 0) return {table_[i], false};
    int slot;
    if (!free_.empty()) {
      slot = free_.back();
      free_.pop_back();
    } else {
      slot = static_cast<int>(keys_.size());
      keys_.emplace_back();
      hash_.push_back(0);
      alive_.push_back(0);
      generation_.push_back(0);
    }
    keys_[slot] = key;
    hash_[slot] = h;
    alive_[slot] = 1;
    ++generation_[slot];
    table_[i] = slot;
    ++size_;
    return {slot, true};
  }

  void erase(int slot) {
    const std::size_t mask = table_.size() - 1;
    std::size_t i = hash_[slot] & mask;
    while (table_[i] != slot) i = (i + 1) & mask;
    // Backward shift: later entries of the run move up into the hole.
    for (std::size_t j = (i + 1) & mask; table_[j] >= 0; j = (j + 1) & mask) {
      const std::size_t home = hash_[table_[j]] & mask;
      if (((j - home) & mask) >= ((j - i) & mask)) {
        table_[i] = table_[j];
        i = j;
      }
    }
    table_[i] = -1;
    alive_[slot] = 0;
    free_.push_back(slot);
    --size_;
  }

  void reserve(std::size_t n) {
    std::size_t capacity = 64;
    while (capacity < 2 * n) capacity *= 2;
    if (capacity > table_.size()) rehash(capacity);
  }
  void insert(const Key& key) { find_or_add(key); }
  bool count(const Key& key) const {
    return !table_.empty() && table_[place(key, ValueHash{}(key))] >= 0;
  }

  std::size_t slots() const { return keys_.size(); }
  bool alive(int slot) const { return alive_[slot] != 0; }
  std::uint32_t generation(int slot) const { return generation_[slot]; }
  const Key& key(int slot) const { return keys_[slot]; }

 private:
  // Where `key` (of hash h) is in the table, or the free place it would take.
  std::size_t place(const Key& key, std::uint64_t h) const {
    std::size_t i = h & (table_.size() - 1);
    while (table_[i] >= 0 && !(hash_[table_[i]] == h && keys_[table_[i]] == key))
      i = (i + 1) & (table_.size() - 1);
    return i;
  }

  void rehash(std::size_t capacity) {
    table_.assign(capacity, -1);
    for (std::size_t slot = 0; slot < keys_.size(); ++slot) {
      if (!alive_[slot]) continue;
      std::size_t i = hash_[slot] & (capacity - 1);
      while (table_[i] >= 0) i = (i + 1) & (capacity - 1);
      table_[i] = static_cast<int>(slot);
    }
  }

  std::vector<int> table_;
  std::vector<Key> keys_;
  std::vector<std::uint64_t> hash_;
  std::vector<char> alive_;
  std::vector<std::uint32_t> generation_;
  std::vector<int> free_;
  std::size_t size_ = 0;
};

struct Keys {
  SlotTable<Vec3> vertices;
  SlotTable<Corners> triangles;
};

Corners corners(const SurfaceMesh& m, const Tri& t) {
  Corners c{m.vertices[static_cast<std::size_t>(t[0])], m.vertices[static_cast<std::size_t>(t[1])],
            m.vertices[static_cast<std::size_t>(t[2])]};
  std::sort(c.begin(), c.end());
  return c;
}

Keys keys(const SurfaceMesh& m) {
  Keys k;
  k.triangles.reserve(m.triangles.size());
  k.vertices.reserve(m.vertices.size());
  for (const Tri& t : m.triangles) {
    k.triangles.insert(corners(m, t));
    for (int v : t) k.vertices.insert(m.vertices[static_cast<std::size_t>(v)]);
  }
  return k;
}

// The vertices and triangle centroids of `from` that are not on `on` (the
// keys of the other surface) by construction.
std::vector<Vec3> samples(const SurfaceMesh& from, const Keys* on) {
  std::vector<Vec3> out;
  for (const Vec3& p : from.vertices)
    if (!on || !on->vertices.count(p)) out.push_back(p);
  for (const Tri& t : from.triangles) {
    if (on && on->triangles.count(corners(from, t))) continue;
    Vec3 c{0, 0, 0};
    for (int v : t)
      for (std::size_t d = 0; d < 3; ++d) c[d] += from.vertices[static_cast<std::size_t>(v)][d] / 3;
    out.push_back(c);
  }
  return out;
}

// The triangles of a surface in uniform grids of cells, for the closest
// triangle to a point: each triangle is listed in every cell its box overlaps,
// in the fine grid when that is at most kMaxCells cells, else in the coarse one
// (kCoarse times the cell), else on a list of its own. Triangles come and go by
// id without a rebuild, which makes the repair rounds' distances cheap (a CGAL
// tree over the whole surface, built again for each, cost most of their time),
// and a query meets fewer candidates than a tree's descent.
class TriangleGrid {
 public:
  // `cell`: the fine cells' edge, a few triangle edges.
  explicit TriangleGrid(double cell) : levels_{Level(cell), Level(kCoarse * cell)} {}

  // The fine cells' edge for `m`'s triangles: twice its median edge.
  static double cell_for(const SurfaceMesh& m) {
    std::vector<double> lengths;
    lengths.reserve(3 * m.triangles.size());
    for (const Tri& t : m.triangles)
      for (int k = 0; k < 3; ++k) {
        const Vec3 e = sub(m.vertices[static_cast<std::size_t>(t[k])],
                           m.vertices[static_cast<std::size_t>(t[(k + 1) % 3])]);
        lengths.push_back(std::sqrt(dot(e, e)));
      }
    if (lengths.empty()) return 1.0;
    std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
    const double median = lengths[lengths.size() / 2];
    return median > 0 && std::isfinite(median) ? 2 * median : 1.0;
  }

  // A grid of `m`'s triangles, their indices as ids.
  static TriangleGrid of(const SurfaceMesh& m) {
    TriangleGrid grid(cell_for(m));
    for (std::size_t f = 0; f < m.triangles.size(); ++f) {
      const Tri& t = m.triangles[f];
      grid.insert(static_cast<int>(f), Triangle(point(m.vertices[static_cast<std::size_t>(t[0])]),
                                                point(m.vertices[static_cast<std::size_t>(t[1])]),
                                                point(m.vertices[static_cast<std::size_t>(t[2])])));
    }
    return grid;
  }

  bool empty() const { return size_ == 0; }

  void insert(int id, const Triangle& t) {
    const std::size_t need = static_cast<std::size_t>(id) + 1;
    if (triangles_.size() < need) {
      triangles_.resize(need);
      boxes_.resize(need);
      level_of_.resize(need, -1);
    }
    triangles_[id] = t;
    boxes_[id] = t.bbox();
    int level = 2;
    for (int l = 1; l >= 0; --l)
      if (levels_[l].fits(boxes_[id])) level = l;
    level_of_[id] = level;
    if (level < 2)
      levels_[level].add(boxes_[id], id);
    else
      oversized_.push_back(id);
    ++size_;
  }

  void erase(int id) {
    if (level_of_[id] < 2)
      levels_[level_of_[id]].remove(boxes_[id], id);
    else
      drop(oversized_, id);
    level_of_[id] = -1;
    --size_;
  }

  // The same corners in another order: the same cells.
  void replace(int id, const Triangle& t) { triangles_[id] = t; }

  const Triangle& triangle(int id) const { return triangles_[id]; }

  // The triangle closest to q and its squared distance, as CGAL's tree finds
  // it: the projection of q onto each candidate. Equally close candidates go
  // to the smaller in corner order, so the answer depends neither on the order
  // the triangles came in nor on the cells they are met in. {inf, -1} when
  // there is none. It only reads: queries may run on several threads.
  std::pair<double, int> closest(const Point& q) const {
    const std::array<double, 3> x = {q.x(), q.y(), q.z()};
    double best = std::numeric_limits<double>::infinity();
    int best_id = -1;
    const Kernel::Construct_projected_point_3 project;
    const auto consider = [&](int id) {
      if (id == best_id) return;
      // Farther than its box, it cannot be the closest: most candidates stop here.
      const CGAL::Bbox_3& b = boxes_[id];
      double outside = 0;
      for (int d = 0; d < 3; ++d) {
        const double below = b.min(d) - x[d], above = x[d] - b.max(d);
        if (below > 0) outside += below * below;
        if (above > 0) outside += above * above;
      }
      if (outside > best) return;
      const Triangle& t = triangles_[id];
      const double d = CGAL::squared_distance(q, project(t, q));
      if (d < best || (d == best && (best_id < 0 || corners_less(t, triangles_[best_id])))) {
        best = d;
        best_id = id;
      }
    };
    for (int id : oversized_) consider(id);
    for (const Level& level : levels_) level.search(x, best, consider);
    return {best, best_id};
  }

 private:
  static constexpr std::int64_t kMaxCells = 64;
  static constexpr double kCoarse = 16;
  static constexpr std::int64_t kMaxLookups = 1024;

  static void drop(std::vector<int>& list, int id) {
    const auto it = std::find(list.begin(), list.end(), id);
    *it = list.back();
    list.pop_back();
  }

  struct Level {
    explicit Level(double edge) : cell(edge) {}

    // Cell coordinates are clamped to ±kFar: a triangle out there is on the
    // list of its own, and a query out there searches every cell.
    static constexpr double kFar = 4503599627370496.0;  // 2^52
    std::int64_t coordinate(double x) const {
      return static_cast<std::int64_t>(std::clamp(std::floor(x / cell), -kFar, kFar));
    }
    static std::uint64_t key(std::int64_t i, std::int64_t j, std::int64_t k) {
      return mix_bits(static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ull ^
                      static_cast<std::uint64_t>(j) * 0xC2B2AE3D27D4EB4Full ^
                      static_cast<std::uint64_t>(k));
    }
    std::array<std::int64_t, 3> low_cell(const CGAL::Bbox_3& b) const {
      return {coordinate(b.xmin()), coordinate(b.ymin()), coordinate(b.zmin())};
    }
    std::array<std::int64_t, 3> high_cell(const CGAL::Bbox_3& b) const {
      return {coordinate(b.xmax()), coordinate(b.ymax()), coordinate(b.zmax())};
    }
    bool fits(const CGAL::Bbox_3& b) const {
      const auto lo = low_cell(b), hi = high_cell(b);
      for (int d = 0; d < 3; ++d)
        if (std::abs(static_cast<double>(lo[d])) >= kFar ||
            std::abs(static_cast<double>(hi[d])) >= kFar)
          return false;
      return (hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1) * (hi[2] - lo[2] + 1) <= kMaxCells;
    }
    template <class Visit>
    void for_cells(const CGAL::Bbox_3& b, Visit&& visit) const {
      const auto lo = low_cell(b), hi = high_cell(b);
      for (std::int64_t i = lo[0]; i <= hi[0]; ++i)
        for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
          for (std::int64_t k = lo[2]; k <= hi[2]; ++k) visit(key(i, j, k));
    }
    void add(const CGAL::Bbox_3& b, int id) {
      const auto lo = low_cell(b), hi = high_cell(b);
      for (int d = 0; d < 3; ++d) {
        low[d] = std::min(low[d], lo[d]);
        high[d] = std::max(high[d], hi[d]);
      }
      for_cells(b, [&](std::uint64_t k) { cells[k].push_back(id); });
    }
    void remove(const CGAL::Bbox_3& b, int id) {
      for_cells(b, [&](std::uint64_t k) {
        const auto it = cells.find(k);
        drop(it->second, id);
        if (it->second.empty()) cells.erase(it);
      });
    }

    // Offers `consider` the triangles of the cells around x, shell by shell
    // (Chebyshev steps from x's cell, within the cells ever used), until
    // `best` is strictly nearer than anything outside the block searched, or
    // the block holds every cell used. Nothing when all of them are farther
    // than `best`.
    template <class Consider>
    void search(const std::array<double, 3>& x, const double& best, Consider&& consider) const {
      if (cells.empty()) return;
      double gap = 0;  // squared, from x to the box of the cells used
      std::array<std::int64_t, 3> c;
      std::int64_t r = 0;
      for (int d = 0; d < 3; ++d) {
        const double below = static_cast<double>(low[d]) * cell - x[d];
        const double above = x[d] - static_cast<double>(high[d] + 1) * cell;
        if (below > 0) gap += below * below;
        if (above > 0) gap += above * above;
        c[d] = coordinate(x[d]);
        r = std::max({r, low[d] - c[d], c[d] - high[d]});
      }
      if (gap > best) return;
      // Far from its nearest triangles (parts far apart, a point far off) the
      // shells would grow as the cube of the steps: past kMaxLookups cells,
      // every triangle of the level is offered instead, once.
      std::int64_t lookups = 0;
      for (;; ++r) {
        const std::int64_t i0 = std::max(c[0] - r, low[0]), i1 = std::min(c[0] + r, high[0]);
        const std::int64_t j0 = std::max(c[1] - r, low[1]), j1 = std::min(c[1] + r, high[1]);
        for (std::int64_t i = i0; i <= i1; ++i)
          for (std::int64_t j = j0; j <= j1; ++j) {
            if (lookups > kMaxLookups) {
              for (const auto& [cell_key, ids] : cells)
                for (int id : ids) consider(id);
              return;
            }
            const bool side = i == c[0] - r || i == c[0] + r || j == c[1] - r || j == c[1] + r;
            const auto visit = [&](std::int64_t k) {
              ++lookups;
              const auto it = cells.find(key(i, j, k));
              if (it != cells.end())
                for (int id : it->second) consider(id);
            };
            if (side) {
              for (std::int64_t k = std::max(c[2] - r, low[2]); k <= std::min(c[2] + r, high[2]);
                   ++k)
                visit(k);
            } else {
              if (c[2] - r >= low[2]) visit(c[2] - r);
              if (r > 0 && c[2] + r <= high[2]) visit(c[2] + r);
            }
          }
        // Less a hair for the rounding of the cell coordinates.
        double margin = std::numeric_limits<double>::infinity();
        for (int d = 0; d < 3; ++d)
          margin = std::min({margin, x[d] - static_cast<double>(c[d] - r) * cell,
                             static_cast<double>(c[d] + r + 1) * cell - x[d]});
        margin *= 1 - 1e-9;
        if (margin > 0 && best < margin * margin) return;
        bool covers = true;
        for (int d = 0; d < 3; ++d) covers = covers && c[d] - r <= low[d] && c[d] + r >= high[d];
        if (covers) return;
      }
    }

    double cell;
    std::unordered_map<std::uint64_t, std::vector<int>> cells;
    std::array<std::int64_t, 3> low = {std::numeric_limits<std::int64_t>::max(),
                                       std::numeric_limits<std::int64_t>::max(),
                                       std::numeric_limits<std::int64_t>::max()};
    std::array<std::int64_t, 3> high = {std::numeric_limits<std::int64_t>::min(),
                                        std::numeric_limits<std::int64_t>::min(),
                                        std::numeric_limits<std::int64_t>::min()};
  };

  static bool corners_less(const Triangle& a, const Triangle& b) {
    for (int k = 0; k < 3; ++k) {
      if (a[k] < b[k]) return true;
      if (b[k] < a[k]) return false;
    }
    return false;
  }

  std::array<Level, 2> levels_;
  std::vector<int> oversized_;
  std::vector<Triangle> triangles_;
  std::vector<CGAL::Bbox_3> boxes_;
  std::vector<int> level_of_;  // 0, 1: the grid it is in; 2: oversized; -1: none
  std::size_t size_ = 0;
};

// Largest distance from `points` to the triangles of `grid`. Many points are
// split between two threads; the largest value is the same whichever half
// finds it.
double farthest(const std::vector<Vec3>& points, const TriangleGrid& grid) {
  if (grid.empty()) return 0;
  const auto worst_of = [&](std::size_t begin, std::size_t end) {
    double worst = 0;
    for (std::size_t i = begin; i < end; ++i)
      worst = std::max(worst, grid.closest(point(points[i])).first);
    return worst;
  };
  const std::size_t n = points.size();
  if (n < 20000) return std::sqrt(worst_of(0, n));
  std::future<double> first = std::async(std::launch::async, worst_of, 0, n / 2);
  const double second = worst_of(n / 2, n);
  return std::sqrt(std::max(first.get(), second));
}

// A share of the diagonal as a percentage with two significant digits, for reasons.
std::string percent(double share) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2g%%", 100 * share);
  return buf;
}

// "(12.5, -3, 40.25)": a point of the part, for messages.
std::string point_text(const Vec3& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.6g, %.6g, %.6g)", p[0], p[1], p[2]);
  return buf;
}

// CGAL's re-meshing can leave a triangle on three collinear vertices of a
// straight protected edge: the strip of a wall lower than the target size
// between its two rims (a 40 x 20 x 6 slab at size 7, its rims' vertices in line). Its longest edge
// then joins the two outer ones and is no rim edge: flipping it splits the triangle across it at
// the middle vertex, so the surface keeps its shape and its features; `zero_area` (validation's own
// criterion) decides, so that only a surface validation would refuse changes. Faces in index order.
// Returns the flips made.
int flip_collinear_triangles(Mesh& mesh, const Mesh::Property_map<EdgeIndex, bool>& constrained) {
  const auto flat = [&mesh](VertexIndex a, VertexIndex b, VertexIndex c) {
    const auto v = [&mesh](VertexIndex x) {
      const Point& p = mesh.point(x);
      return Vec3{p.x(), p.y(), p.z()};
    };
    return zero_area(v(a), v(b), v(c));
  };
  int flips = 0;
  for (int pass = 0; pass < 8; ++pass) {
    int made = 0;
    for (Mesh::Face_index f : mesh.faces()) {
      const Mesh::Halfedge_index h0 = mesh.halfedge(f);
      const Mesh::Halfedge_index hs[3] = {h0, mesh.next(h0), mesh.next(mesh.next(h0))};
      if (!flat(mesh.target(hs[0]), mesh.target(hs[1]), mesh.target(hs[2]))) continue;
      // The longest side (its ends are the outer two of the three).
      Mesh::Halfedge_index e = hs[0];
      double longest = -1;
      for (Mesh::Halfedge_index h : hs) {
        const double l =
            CGAL::squared_distance(mesh.point(mesh.source(h)), mesh.point(mesh.target(h)));
        if (l > longest) longest = l, e = h;
      }
      const Mesh::Halfedge_index across = mesh.opposite(e);
      if (constrained[mesh.edge(e)] || mesh.is_border(across)) continue;
      const VertexIndex middle = mesh.target(mesh.next(e));
      const VertexIndex apex = mesh.target(mesh.next(across));
      if (mesh.halfedge(middle, apex) != Mesh::null_halfedge()) continue;  // an edge already
      if (flat(mesh.source(e), mesh.target(e), apex)) continue;  // flat too: it goes first
      CGAL::Euler::flip_edge(e, mesh);
      ++made;
    }
    flips += made;
    if (made == 0) break;
  }
  return flips;
}

// The re-meshing proper, on a validated surface. Exceptions are left to the caller.
// With `redivide`, the feature lines are constrained but not protected: CGAL
// splits and collapses their edges at the target too (their vertices still do
// not move, so what is left of them lies on the input's lines), and only the
// corners are fixed.
Result<SurfaceMesh> remesh(const SurfaceMesh& given, const FeatureEdges& given_features,
                           double target, int iterations, bool redivide) {
  // CGAL fans the triangles along an edge many times the target and splits
  // the fans' needles over and over: a 12-triangle box of 1000 x 1 x 1 at size
  // 1 took minutes and every gigabyte of the machine. Such edges are bisected
  // first, longest first, down to twice the target (long_edges.h); no edge of
  // the corpus is that long, so their re-meshing does not change.
  const double bisect_above = 2 * target;
  SurfaceMesh bisected;
  FeatureEdges bisected_features;
  const SurfaceMesh* surface = &given;
  const FeatureEdges* feature_lines = &given_features;
  if (longest_edge(given) > bisect_above) {
    bisected = given;
    bisected_features = given_features;
    bisect_long_edges(bisected, bisected_features, bisect_above);
    surface = &bisected;
    feature_lines = &bisected_features;
  }
  const SurfaceMesh& in = *surface;
  const FeatureEdges& features = *feature_lines;

  Mesh mesh;
  mesh.reserve(static_cast<Mesh::size_type>(in.vertices.size()),
               static_cast<Mesh::size_type>(in.triangles.size() * 3 / 2),
               static_cast<Mesh::size_type>(in.triangles.size()));
  for (const Vec3& p : in.vertices) mesh.add_vertex(point(p));
  for (std::size_t t = 0; t < in.triangles.size(); ++t) {
    const Tri& f = in.triangles[t];
    const Mesh::Face_index face = mesh.add_face(VertexIndex(static_cast<Mesh::size_type>(f[0])),
                                                VertexIndex(static_cast<Mesh::size_type>(f[1])),
                                                VertexIndex(static_cast<Mesh::size_type>(f[2])));
    if (face == Mesh::null_face())
      return Status::Internal("re-meshing: triangle " + std::to_string(t) +
                              " does not fit a manifold half-edge mesh");
  }

  auto edge_constrained = mesh.add_property_map<EdgeIndex, bool>("e:feature", false).first;
  auto vertex_constrained = mesh.add_property_map<VertexIndex, bool>("v:feature", false).first;
  std::vector<EdgeIndex> feature_edges;
  feature_edges.reserve(features.edges.size());
  for (const auto& [a, b] : features.edges) {
    const Mesh::Halfedge_index h = mesh.halfedge(VertexIndex(static_cast<Mesh::size_type>(a)),
                                                 VertexIndex(static_cast<Mesh::size_type>(b)));
    if (h == Mesh::null_halfedge())
      return Status::Internal("re-meshing: feature edge (" + std::to_string(a) + ", " +
                              std::to_string(b) + ") is not an edge of the surface");
    feature_edges.push_back(mesh.edge(h));
    edge_constrained[mesh.edge(h)] = true;
  }

  if (redivide) {
    for (std::size_t v = 0; v < features.corner.size(); ++v)
      if (features.corner[v])
        vertex_constrained[VertexIndex(static_cast<Mesh::size_type>(v))] = true;
  } else {
    // Protected constraints must not exceed 4/3 of the target: split them at
    // their midpoints first (the pieces inherit the constraint; the geometry
    // does not change, a midpoint of a feature edge lies on it).
    const double high = 4.0 / 3.0 * target;
    PMP::split_long_edges(feature_edges, high, mesh,
                          CGAL::parameters::edge_is_constrained_map(edge_constrained));
    // Every vertex on a feature edge, corners included, stays where it is.
    for (EdgeIndex e : mesh.edges()) {
      if (!edge_constrained[e]) continue;
      vertex_constrained[mesh.vertex(e, 0)] = true;
      vertex_constrained[mesh.vertex(e, 1)] = true;
    }
  }

  // The default face patches are the components bounded by the constrained
  // edges; every moved or new vertex is projected onto its own patch of the
  // input, copied by the remesher before the first pass.
  PMP::isotropic_remeshing(
      faces(mesh), target, mesh,
      CGAL::parameters::number_of_iterations(static_cast<unsigned int>(std::max(1, iterations)))
          .edge_is_constrained_map(edge_constrained)
          .vertex_is_constrained_map(vertex_constrained)
          .protect_constraints(!redivide));
  flip_collinear_triangles(mesh, edge_constrained);

  // Back to indexed triangles, vertices and faces in the mesh's (deterministic) order.
  SurfaceMesh out;
  std::vector<int> index(mesh.num_vertices(), -1);  // used and removed slots
  out.vertices.reserve(mesh.number_of_vertices());
  for (VertexIndex v : mesh.vertices()) {
    index[static_cast<std::size_t>(v)] = static_cast<int>(out.vertices.size());
    const Point& p = mesh.point(v);
    out.vertices.push_back({p.x(), p.y(), p.z()});
  }
  out.triangles.reserve(mesh.number_of_faces());
  for (Mesh::Face_index f : mesh.faces()) {
    Tri tri{};
    int k = 0;
    for (VertexIndex v : mesh.vertices_around_face(mesh.halfedge(f))) {
      if (k == 3) return Status::Internal("re-meshing produced a face that is not a triangle");
      tri[static_cast<std::size_t>(k++)] = index[static_cast<std::size_t>(v)];
    }
    if (k != 3) return Status::Internal("re-meshing produced a face that is not a triangle");
    out.triangles.push_back(tri);
  }
  return out;
}

// What every re-sizing of one input reads, found once however many sizes are
// tried: its feature edges, those kept fixed, the creases pinned when asked
// for, and the distance to it (built on the other core while CGAL runs).
struct InputFeatures {
  InputFeatures(const SurfaceMesh& in, const ResizeOptions& options)
      : in(in),
        features(find_feature_edges(in, options.feature_angle_degrees)),
        kept(options.protect_angle_degrees > 0 &&
                     options.protect_angle_degrees != options.feature_angle_degrees
                 ? find_feature_edges(in, options.protect_angle_degrees)
                 : features) {}
  // The distance, built on the other core from the first call on.
  void start_distance() {
    if (!to_input.valid())
      to_input = std::async(std::launch::async, [this] { return SurfaceDistance(in); }).share();
  }
  // The creases above `angle` (always the same angle for one input).
  const FeatureEdges& pinned(double angle) {
    if (!more) more = find_feature_edges(in, angle);
    return *more;
  }
  const SurfaceMesh& in;
  const FeatureEdges features;
  const FeatureEdges kept;
  std::optional<FeatureEdges> more;
  std::shared_future<SurfaceDistance> to_input;  // once started
};

// One re-sizing at decision.target_size (the stage's contract: resize_surface).
Result<SurfaceMesh> resize_at(const SurfaceMesh& in, const ResizeOptions& options,
                              const SizingStats& stats, const ResizeDecision& decision,
                              InputFeatures& given, ResizeInfo* info) {
  const auto start = std::chrono::steady_clock::now();
  ResizeInfo r;
  r.input_vertices = in.vertices.size();
  r.input_triangles = in.triangles.size();
  r.stats = stats;
  r.reason = decision.reason;
  // Coarser than the surface, each pass can only halve its edges' count:
  // two more passes for each doubling of the edge length.
  const double coarser = stats.edge_p50 > 0 ? decision.target_size / stats.edge_p50 : 1;
  const int iterations =
      decision.too_fine && coarser > 1
          ? options.iterations + 2 * static_cast<int>(std::ceil(std::log2(std::min(coarser, 64.0))))
          : options.iterations;
  const FeatureEdges& features = given.features;
  r.feature_edges = static_cast<int>(features.edges.size());
  r.corners = features.num_corners();
  const FeatureEdges& kept = given.kept;

  SurfaceMesh out;
  if (decision.resize) {
    if (!(decision.target_size > 0) || !std::isfinite(decision.target_size))
      return Status::Usage("re-meshing needs a positive target size, not " +
                           g_text(decision.target_size));
    // A size that would need far more triangles than the budget is a mistake
    // (a size in the wrong unit), not a wish: refuse it rather than run for hours.
    const double needed = isotropic_triangles(r.stats.area, decision.target_size);
    if (options.max_triangles > 0 && needed > 25.0 * static_cast<double>(options.max_triangles))
      return Status::Usage("re-meshing at size " + g_text(decision.target_size) +
                           " would need more than " + std::to_string(25 * options.max_triangles) +
                           " triangles");
    // One pass: re-mesh with `protect` fixed, then validate. A surface that
    // intersects itself notes where (`crossing`, the first pair's centroid).
    std::optional<Vec3> crossing;
    auto pass = [&](const FeatureEdges& protect) -> Result<SurfaceMesh> {
      Result<SurfaceMesh> remeshed =
          remesh(in, protect, decision.target_size, iterations, decision.too_fine);
      if (!remeshed.ok()) return remeshed.status();
      ValidateOptions vo;
      vo.check_self_intersections = false;  // below, to know where
      ValidateInfo vi;
      Result<SurfaceMesh> valid = validate_surface(std::move(remeshed.value()), vo, &vi);
      if (!valid.ok())
        return Status::Internal("re-meshing at size " + g_text(decision.target_size) +
                                " produced an invalid surface: " + valid.status().message());
      if (vi.reoriented)
        return Status::Internal("re-meshing reversed the orientation of the surface");
      int a = -1, b = -1;
      if (options.check_self_intersections && find_self_intersection(*valid, &a, &b)) {
        const SurfaceMesh& m = *valid;
        Vec3 c{0, 0, 0};
        for (int t : {a, b})
          for (int v : m.triangles[static_cast<std::size_t>(t)])
            c = add(c, scale(m.vertices[static_cast<std::size_t>(v)], 1.0 / 6.0));
        crossing = c;
        return Status::Internal("re-meshing at size " + g_text(decision.target_size) +
                                " made the surface intersect itself near " + point_text(c));
      }
      crossing.reset();
      return valid;
    };
    given.start_distance();  // while the first re-meshing runs on this core
    Result<SurfaceMesh> first = pass(kept);
    const SurfaceDistance& to_input = given.to_input.get();
    const double protect_angle = options.protect_angle_degrees > 0 ? options.protect_angle_degrees
                                                                   : options.feature_angle_degrees;
    const double retry_angle = 2.0 / 3.0 * options.feature_angle_degrees;
    const bool can_pin_more = retry_angle < protect_angle;
    bool creases_pinned = false;  // those above retry_angle, in this size's passes
    const auto pinned_more = [&]() -> const FeatureEdges& {
      creases_pinned = true;
      return given.pinned(retry_angle);
    };
    r.protected_edges = static_cast<int>(kept.edges.size());
    // A size too coarse for a thin place folds the surface through itself
    // there; the creases pinned too may hold it apart (fandisk at 1.75 times
    // its automatic size). Else the size is the caller's to change.
    if (!first.ok() && crossing && can_pin_more) {
      const Vec3 where = *crossing;
      Result<SurfaceMesh> pinned = pass(pinned_more());
      if (pinned.ok()) {
        r.reason += "; re-meshed again with the creases above " + g_text(retry_angle) +
                    " deg protected (the first pass made the surface intersect itself near " +
                    point_text(where) + ")";
        first = std::move(pinned);
        r.protected_edges = static_cast<int>(given.more->edges.size());
      }
    }
    if (!first.ok()) {
      if (!crossing || !options.force) return first.status();
      ResizeOptions automatic = options;
      automatic.target_size = 0;
      return Status::Usage(first.status().message() +
                           ": the size is too coarse for the part there; try a smaller one (the "
                           "automatic rule would take " +
                           g_text(decide_resize(r.stats, automatic).target_size) + ")");
    }
    out = std::move(first.value());
    r.hausdorff = to_input.relative_distance(out);
    // Most of the move is soft creases cut off (docs/resize.md): above half the
    // budget, a second pass pins those above 2/3 of the feature angle too,
    // unless they already were; the closer pass wins.
    const double budget = options.distance_budget_relative;
    if (budget > 0 && r.hausdorff > 0.5 * budget && can_pin_more && !creases_pinned) {
      Result<SurfaceMesh> second = pass(pinned_more());
      // A second pass that fails validation is no worse than none: the first stands.
      const double h = second.ok() ? to_input.relative_distance(*second) : r.hausdorff;
      if (second.ok() && h < r.hausdorff) {
        r.reason += "; re-meshed again with the creases above " + g_text(retry_angle) +
                    " deg protected (the first pass moved the surface by " + percent(r.hausdorff) +
                    " of the diagonal)";
        out = std::move(second.value());
        r.hausdorff = h;
        r.protected_edges = static_cast<int>(given.more->edges.size());
      }
    }
    bool kept_input = false;
    if (budget > 0 && r.hausdorff > budget) {
      const std::string moved = "re-meshing moved the surface by " + percent(r.hausdorff) +
                                " of the diagonal, above the " + percent(budget) + " budget";
      if (options.force && options.refuse_beyond_budget) {
        return Status::Usage(moved);
      } else if (options.force) {
        // The size was asked for: keep it, but say what it costs.
        r.reason += "; " + moved;
      } else {
        r.reason = moved + ": kept the input";
        kept_input = true;
        r.hausdorff = 0;
        r.protected_edges = 0;
        out = in;
        r.output_feature_edges = r.feature_edges;
      }
    }
    if (!kept_input) {
      r.resized = true;
      r.too_fine = decision.too_fine;
      r.target_size = decision.target_size;
      r.output_feature_edges =
          static_cast<int>(find_feature_edges(out, options.feature_angle_degrees).edges.size());
    }
  } else {
    out = in;
    r.output_feature_edges = r.feature_edges;
  }
  r.output_vertices = out.vertices.size();
  r.output_triangles = out.triangles.size();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (info) *info = std::move(r);
  return out;
}

// The rule, then the re-sizing. A too fine surface is re-meshed coarser, at
// its size or 1/sqrt(2) of it, when that keeps it within the budget and takes
// it below the limit or at least halves it (CGAL cannot coarsen by much less
// than a factor of 2); else the rule decides as if the limit were not there.
Result<SurfaceMesh> resize(const SurfaceMesh& in, const ResizeOptions& options, ResizeInfo* info) {
  const auto start = std::chrono::steady_clock::now();
  const SizingStats stats = measure_sizing(in, options.feature_angle_degrees);
  ResizeDecision decision = decide_resize(stats, options);
  InputFeatures given(in, options);
  if (!decision.too_fine) return resize_at(in, options, stats, decision, given, info);
  ResizeOptions as_if = options;
  as_if.fine_triangles = 0;
  const ResizeDecision own = decide_resize(stats, as_if);
  std::string failed;  // the coarser sizes tried, and why they were not kept
  for (int step = 0; step < 2 && decision.target_size > own.target_size;
       ++step, decision.target_size /= std::numbers::sqrt2) {
    ResizeInfo r;
    Result<SurfaceMesh> out = resize_at(in, options, stats, decision, given, &r);
    std::string why;
    if (!out.ok())
      why = out.status().message();
    else if (!r.resized)  // beyond the budget
      why = r.reason.substr(0, r.reason.rfind(": kept the input"));
    else if (out->triangles.size() > options.fine_triangles &&
             2 * out->triangles.size() > in.triangles.size())  // coarser for little
      why = "still " + std::to_string(out->triangles.size()) + " triangles";
    if (why.empty()) {
      r.reason += failed;
      r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (info) *info = std::move(r);
      return out;
    }
    failed += "; not at size " + g_text(decision.target_size) + ": " + why;
  }
  ResizeInfo r;
  Result<SurfaceMesh> out = resize_at(in, options, stats, own, given, &r);
  const std::string fine = decision.reason.substr(decision.reason.rfind("; too fine"));
  if (!out.ok()) return Status::Internal(out.status().message() + fine + failed);
  // A surface the rule keeps (ResizeOptions::too_fine_when_kept) stays as it is.
  r.reason += fine +
              (own.resize ? ": re-meshed at the rule's own size instead" : ": kept as it is") +
              failed;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (info) *info = std::move(r);
  return out;
}

}  // namespace

struct SurfaceDistance::Impl {
  SurfaceMesh surface;  // for the samples of the other direction
  Keys keys;
  TriangleGrid grid{1.0};
  double diag = 0;
};

SurfaceDistance::SurfaceDistance(const SurfaceMesh& surface) : impl_(std::make_unique<Impl>()) {
  impl_->surface = surface;
  impl_->keys = keys(surface);
  impl_->diag = bbox_diagonal(surface);
  impl_->grid = TriangleGrid::of(surface);
}

SurfaceDistance::~SurfaceDistance() = default;
SurfaceDistance::SurfaceDistance(SurfaceDistance&&) noexcept = default;
SurfaceDistance& SurfaceDistance::operator=(SurfaceDistance&&) noexcept = default;

double SurfaceDistance::operator()(const Vec3& p) const {
  if (impl_->grid.empty()) return 0;
  return std::sqrt(impl_->grid.closest(point(p)).first);
}

Vec3 SurfaceDistance::closest_point(const Vec3& p, int* triangle) const {
  if (triangle) *triangle = -1;
  if (impl_->grid.empty()) return p;
  const int id = impl_->grid.closest(point(p)).second;
  if (triangle) *triangle = id;
  const Point q = Kernel::Construct_projected_point_3()(impl_->grid.triangle(id), point(p));
  return {q.x(), q.y(), q.z()};
}

const SurfaceMesh& SurfaceDistance::surface() const {
  return impl_->surface;
}

double SurfaceDistance::diagonal() const {
  return impl_->diag;
}

double SurfaceDistance::max_distance(const SurfaceMesh& other) const {
  return farthest(samples(other, &impl_->keys), impl_->grid);
}

double SurfaceDistance::relative_distance(const SurfaceMesh& other) const {
  if (impl_->grid.empty() || other.triangles.empty() || !(impl_->diag > 0)) return 0;
  const double there = max_distance(other);
  // The other direction needs a tree over `other` only for the samples of
  // this surface that `other` does not share.
  const Keys shared = keys(other);
  const std::vector<Vec3> back = samples(impl_->surface, &shared);
  double here = 0;
  if (!back.empty()) {
    here = farthest(back, TriangleGrid::of(other));
  }
  return std::max(there, here) / impl_->diag;
}

struct RoundDistance::Impl {
  const SurfaceDistance::Impl* input = nullptr;
  // The input's own samples (its vertices, then its triangles' centroids);
  // per sample, a squared distance to the current surface that is exact for
  // the triangle in slot `closest` (generation `closest_generation`), an upper
  // bound while that triangle stays, and whether it is set.
  std::vector<Vec3> samples;
  std::size_t num_vertices = 0;
  std::vector<double> bound;
  std::vector<int> closest;
  std::vector<std::uint32_t> closest_generation;
  std::vector<char> known;
  // Per sample, the current surface's triangles through it (a vertex) or on
  // it (a centroid): a sample on the surface is at distance 0, not queried.
  std::vector<int> on_surface;
  // The samples at each input vertex position and at each input triangle
  // (corners sorted).
  std::unordered_multimap<Vec3, int, ValueHash> vertex_samples;
  std::unordered_multimap<Corners, int, ValueHash> centroid_samples;

  // The current surface: its vertex positions and its triangles (by their
  // corners sorted, as the bounds know them), each with the squared distance
  // of its sample to the input (0 on the input) and the number of the last
  // surface it was seen in; a triangle also with its corners in the order the
  // surface lists them, which its centroid's and CGAL's arithmetic follow.
  SlotTable<Vec3> vertices;
  std::vector<double> vertex_to_input;
  std::vector<std::uint64_t> vertex_seen;
  SlotTable<Corners> triangles;
  std::vector<Corners> listed;
  std::vector<Vec3> centroids;
  std::vector<double> centroid_to_input;
  std::vector<std::uint64_t> triangle_seen;
  std::optional<TriangleGrid> grid;  // the triangles by slot
  // The slots of the last surface's vertices and triangles in its order, and
  // per slot its place there (-1: none).
  std::vector<int> last_vertices, last_triangles;
  std::vector<int> vertex_place, triangle_place;
  std::uint64_t surfaces = 0;
  // One measure at a time: the last rounds and the single edits started
  // beside them (PolishOptions::early_rounds) share it, and its value
  // does not depend on the order.
  std::mutex busy;

  // Each sample of the input at the vertices and on the triangle `c` is on
  // the surface `step` more times.
  void count_on_surface(const Corners& sorted, int step) {
    for (const Vec3& p : sorted) {
      const auto [from, to] = vertex_samples.equal_range(p);
      for (auto it = from; it != to; ++it) on_surface[it->second] += step;
    }
    const auto [from, to] = centroid_samples.equal_range(sorted);
    for (auto it = from; it != to; ++it) on_surface[it->second] += step;
  }

  // Brings the tables to `other`: only its vertices and triangles that came
  // or went are looked at beyond their lookup.
  void update(const SurfaceMesh& other) {
    const SurfaceDistance::Impl& in = *input;
    if (!grid) grid.emplace(TriangleGrid::cell_for(other));
    ++surfaces;
    // The edits keep the order of what they keep: each vertex and triangle is
    // first compared with the one after the last match in the previous
    // surface, and looked up only when that fails.
    std::vector<int> vertex_slots(other.vertices.size());
    std::size_t j = 0;
    for (std::size_t v = 0; v < other.vertices.size(); ++v) {
      const Vec3& p = other.vertices[v];
      if (j < last_vertices.size() && vertex_seen[last_vertices[j]] != surfaces &&
          vertices.key(last_vertices[j]) == p) {
        vertex_slots[v] = last_vertices[j++];
        vertex_seen[vertex_slots[v]] = surfaces;
        continue;
      }
      const auto [slot, fresh] = vertices.find_or_add(p);
      if (fresh) {
        const std::size_t need = static_cast<std::size_t>(slot) + 1;
        if (vertex_seen.size() < need)
          vertex_seen.resize(need), vertex_to_input.resize(need), vertex_place.resize(need, -1);
        vertex_to_input[slot] = in.keys.vertices.count(p) ? 0 : in.grid.closest(point(p)).first;
        vertex_place[slot] = -1;
      } else if (vertex_place[slot] >= 0) {
        j = static_cast<std::size_t>(vertex_place[slot]) + 1;
      }
      vertex_seen[slot] = surfaces;
      vertex_slots[v] = slot;
    }
    for (std::size_t slot = 0; slot < vertices.slots(); ++slot)
      if (vertices.alive(static_cast<int>(slot)) && vertex_seen[slot] != surfaces)
        vertices.erase(static_cast<int>(slot));
    for (int slot : last_vertices) vertex_place[slot] = -1;
    for (std::size_t v = 0; v < vertex_slots.size(); ++v)
      vertex_place[vertex_slots[v]] = static_cast<int>(v);
    last_vertices = std::move(vertex_slots);

    std::vector<int> triangle_slots(other.triangles.size());
    j = 0;
    for (std::size_t f = 0; f < other.triangles.size(); ++f) {
      const Tri& t = other.triangles[f];
      const Corners c{other.vertices[static_cast<std::size_t>(t[0])],
                      other.vertices[static_cast<std::size_t>(t[1])],
                      other.vertices[static_cast<std::size_t>(t[2])]};
      if (j < last_triangles.size() && triangle_seen[last_triangles[j]] != surfaces &&
          listed[last_triangles[j]] == c) {
        triangle_slots[f] = last_triangles[j++];
        triangle_seen[triangle_slots[f]] = surfaces;
        continue;
      }
      Corners sorted = c;
      std::sort(sorted.begin(), sorted.end());
      const auto [slot, fresh] = triangles.find_or_add(sorted);
      triangle_slots[f] = slot;
      if (fresh) {
        const std::size_t need = static_cast<std::size_t>(slot) + 1;
        if (triangle_seen.size() < need)
          triangle_seen.resize(need), centroid_to_input.resize(need), listed.resize(need),
              centroids.resize(need), triangle_place.resize(need, -1);
        triangle_place[slot] = -1;
        count_on_surface(sorted, 1);
      } else {
        if (triangle_place[slot] >= 0) j = static_cast<std::size_t>(triangle_place[slot]) + 1;
        if (triangle_seen[slot] == surfaces || listed[slot] == c) {
          triangle_seen[slot] = surfaces;
          continue;
        }
      }
      // New, or listed in another order (the edits turn triangles round): its
      // centroid and CGAL's triangle follow the order, as a tree built over
      // `other` would.
      triangle_seen[slot] = surfaces;
      listed[slot] = c;
      // The centroid summed in the surface's order, as samples() does.
      Vec3 centroid{0, 0, 0};
      for (const Vec3& p : c)
        for (std::size_t d = 0; d < 3; ++d) centroid[d] += p[d] / 3;
      if (fresh || centroid != centroids[slot])
        centroid_to_input[slot] =
            in.keys.triangles.count(sorted) ? 0 : in.grid.closest(point(centroid)).first;
      centroids[slot] = centroid;
      const Triangle triangle(point(c[0]), point(c[1]), point(c[2]));
      if (fresh)
        grid->insert(slot, triangle);
      else
        grid->replace(slot, triangle);
    }
    for (std::size_t slot = 0; slot < triangles.slots(); ++slot) {
      const int s = static_cast<int>(slot);
      if (!triangles.alive(s) || triangle_seen[slot] == surfaces) continue;
      count_on_surface(triangles.key(s), -1);
      grid->erase(s);
      triangles.erase(s);
    }
    for (int slot : last_triangles) triangle_place[slot] = -1;
    for (std::size_t f = 0; f < triangle_slots.size(); ++f)
      triangle_place[triangle_slots[f]] = static_cast<int>(f);
    last_triangles = std::move(triangle_slots);
  }
};

RoundDistance::RoundDistance(const SurfaceDistance& input) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.input = input.impl_.get();
  const SurfaceMesh& in = m.input->surface;
  m.samples = samples(in, nullptr);
  m.num_vertices = in.vertices.size();
  for (std::size_t v = 0; v < in.vertices.size(); ++v)
    m.vertex_samples.emplace(in.vertices[v], static_cast<int>(v));
  for (std::size_t t = 0; t < in.triangles.size(); ++t)
    m.centroid_samples.emplace(corners(in, in.triangles[t]), static_cast<int>(m.num_vertices + t));
  const std::size_t n = m.samples.size();
  m.bound.assign(n, 0);
  m.closest.assign(n, -1);
  m.closest_generation.assign(n, 0);
  m.known.assign(n, 0);
  m.on_surface.assign(n, 0);
}

RoundDistance::~RoundDistance() = default;
RoundDistance::RoundDistance(RoundDistance&&) noexcept = default;
RoundDistance& RoundDistance::operator=(RoundDistance&&) noexcept = default;

double RoundDistance::relative_distance(const SurfaceMesh& other) {
  Impl& m = *impl_;
  const std::lock_guard<std::mutex> lock(m.busy);
  const SurfaceDistance::Impl& in = *m.input;
  if (in.grid.empty() || other.triangles.empty() || !(in.diag > 0)) return 0;
  m.update(other);
  // From `other` to the input: its vertices and centroids off the input.
  double there = 0;
  for (std::size_t slot = 0; slot < m.vertices.slots(); ++slot)
    if (m.vertices.alive(static_cast<int>(slot))) there = std::max(there, m.vertex_to_input[slot]);
  for (std::size_t slot = 0; slot < m.triangles.slots(); ++slot)
    if (m.triangles.alive(static_cast<int>(slot)))
      there = std::max(there, m.centroid_to_input[slot]);
  // From the input to `other`: samples on `other` are at 0 and skipped, as
  // relative_distance does; the rest keep their bound while its triangle stays.
  const std::size_t n = m.samples.size();
  std::vector<std::size_t> stale, bounded;
  for (std::size_t i = 0; i < n; ++i) {
    if (m.on_surface[i] > 0) continue;
    const int c = m.closest[i];
    if (m.known[i] && m.triangles.alive(c) && m.triangles.generation(c) == m.closest_generation[i])
      bounded.push_back(i);
    else
      stale.push_back(i);
  }
  const auto query = [&](std::size_t i) {
    const auto [d, slot] = m.grid->closest(point(m.samples[i]));
    m.bound[i] = d;
    m.closest[i] = slot;
    m.closest_generation[i] = m.triangles.generation(slot);
    m.known[i] = 1;
    return d;
  };
  double here = 0;
  for (std::size_t i : stale) here = std::max(here, query(i));
  // A bound at or below the largest exact distance cannot raise it: those
  // at or below it now never will (it only grows), so most go unsorted.
  std::erase_if(bounded, [&](std::size_t i) { return m.bound[i] <= here; });
  std::sort(bounded.begin(), bounded.end(), [&](std::size_t a, std::size_t b) {
    return m.bound[a] > m.bound[b] || (m.bound[a] == m.bound[b] && a < b);
  });
  for (std::size_t i : bounded) {
    if (m.bound[i] <= here) break;
    here = std::max(here, query(i));
  }
  return std::sqrt(std::max(there, here)) / in.diag;
}

double relative_surface_distance(const SurfaceMesh& a, const SurfaceMesh& b) {
  return SurfaceDistance(a).relative_distance(b);
}

Result<SurfaceMesh> resize_surface(const SurfaceMesh& in, const ResizeOptions& options,
                                   ResizeInfo* info) {
  // CGAL reports failed preconditions and assertions by exceptions: none may
  // cross the public API.
  try {
    return resize(in, options, info);
  } catch (const std::exception& e) {
    return Status::Internal(std::string("re-meshing failed: ") + e.what());
  } catch (...) {
    return Status::Internal("re-meshing failed with an unknown error");
  }
}

}  // namespace hexsort
