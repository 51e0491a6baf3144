// Internal to the abstraction stage: the surface relations its steps share
// (which patches a vertex or an exposed edge touches). Not part of the API.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "abstraction.h"
#include "geometry.h"
#include "pipeline.h"

namespace hexsort::abstraction_detail {

// Which patches every surface vertex and edge touches, derived from the sorting.
class SurfaceRelations {
 public:
  explicit SurfaceRelations(const Analysis& a) : a_(a) {
    const auto& tris = a.surface.triangles;
    const std::size_t nv = a.tets.vertices.size();
    edge_faces_.reserve(tris.size() * 2);
    for (std::size_t f = 0; f < tris.size(); ++f)
      for (int k = 0; k < 3; ++k) {
        auto [it, fresh] = edge_faces_.try_emplace(edge_key(tris[f][k], tris[f][(k + 1) % 3]),
                                                   std::array<int, 2>{static_cast<int>(f), -1});
        if (!fresh) it->second[1] = static_cast<int>(f);
      }
    // Vertex → patches as a compressed table, patches sorted and unique.
    std::vector<std::vector<int>> lists(nv);
    for (std::size_t f = 0; f < tris.size(); ++f) {
      int p = a.sorting.triangle_patch[f];
      for (int v : tris[f]) {
        auto& l = lists[static_cast<std::size_t>(v)];
        if (std::find(l.begin(), l.end(), p) == l.end()) l.push_back(p);
      }
    }
    // Vertex → surface triangles, compressed.
    tri_start_.assign(nv + 1, 0);
    for (const Tri& t : tris)
      for (int v : t) tri_start_[static_cast<std::size_t>(v) + 1]++;
    for (std::size_t v = 0; v < nv; ++v) tri_start_[v + 1] += tri_start_[v];
    vertex_tris_.resize(tris.size() * 3);
    {
      std::vector<int> fill(tri_start_.begin(), tri_start_.end() - 1);
      for (std::size_t f = 0; f < tris.size(); ++f)
        for (int v : tris[f]) vertex_tris_[fill[v]++] = static_cast<int>(f);
    }
    start_.assign(nv + 1, 0);
    for (std::size_t v = 0; v < nv; ++v) {
      std::sort(lists[v].begin(), lists[v].end());
      start_[v + 1] = start_[v] + static_cast<int>(lists[v].size());
      patches_.insert(patches_.end(), lists[v].begin(), lists[v].end());
    }
  }

  bool exposed(int u, int v) const { return edge_faces_.count(edge_key(u, v)) > 0; }

  // Does vertex v lie on patch p (on one of its triangles, its rails included)?
  bool on_patch(int v, int p) const {
    if (v < 0 || static_cast<std::size_t>(v) + 1 >= start_.size()) return false;
    auto b = patches_.begin() + start_[v], e = patches_.begin() + start_[v + 1];
    return std::binary_search(b, e, p);
  }

  // The patches both u and v lie on, ascending.
  std::vector<int> common_patches(int u, int v) const {
    std::vector<int> out;
    if (u < 0 || v < 0 || static_cast<std::size_t>(std::max(u, v)) + 1 >= start_.size()) return out;
    std::set_intersection(patches_.begin() + start_[u], patches_.begin() + start_[u + 1],
                          patches_.begin() + start_[v], patches_.begin() + start_[v + 1],
                          std::back_inserter(out));
    return out;
  }

  // The (one or two) patches of the triangles on exposed edge (u, v); -1 for none.
  std::array<int, 2> edge_patches(int u, int v) const {
    auto it = edge_faces_.find(edge_key(u, v));
    if (it == edge_faces_.end()) return {-1, -1};
    const auto& tp = a_.sorting.triangle_patch;
    int p0 = tp[it->second[0]];
    int p1 = it->second[1] >= 0 ? tp[it->second[1]] : -1;
    return {p0, p1 == p0 ? -1 : p1};
  }

  // The outward unit normal at surface vertex v of its triangles on patch p
  // (area-weighted; all its triangles when none is on p), or 0 for a Steiner point.
  Vec3 patch_normal(int v, int p) const {
    Vec3 on{0, 0, 0}, any{0, 0, 0};
    if (v < 0 || static_cast<std::size_t>(v) + 1 >= tri_start_.size()) return on;
    for (int i = tri_start_[v]; i < tri_start_[v + 1]; ++i) {
      const Tri& t = a_.surface.triangles[vertex_tris_[i]];
      const Vec3& x = a_.surface.vertices[t[0]];
      const Vec3 n = cross(sub(a_.surface.vertices[t[1]], x), sub(a_.surface.vertices[t[2]], x));
      any = add(any, n);
      if (a_.sorting.triangle_patch[vertex_tris_[i]] == p) on = add(on, n);
    }
    const Vec3& n = dot(on, on) > 0 ? on : any;
    const double len = std::sqrt(dot(n, n));
    return len > 0 ? scale(n, 1.0 / len) : Vec3{0, 0, 0};
  }

  // The normal across the wall at rung (s, t) of `pair`: the bisector of the
  // inward normal at s (on the source) and the outward one at t (on the target),
  // which is the normal of the ideal mid-surface there; 0 when undefined.
  Vec3 rung_normal(int pair, int s, int t) const {
    const ExtrusionPair& p = a_.sorting.extrusion_pairs[pair];
    const Vec3 n = sub(patch_normal(t, p.target), patch_normal(s, p.source));
    const double len = std::sqrt(dot(n, n));
    return len > 1e-6 ? scale(n, 1.0 / len) : Vec3{0, 0, 0};
  }

  // The surface triangle whose three vertices are those of `f`, or -1.
  int surface_triangle(const Tri& f) const {
    auto it = edge_faces_.find(edge_key(f[0], f[1]));
    if (it == edge_faces_.end()) return -1;
    for (int t : it->second) {
      if (t < 0) continue;
      const Tri& s = a_.surface.triangles[t];
      if (face_key(s) == face_key(f)) return t;
    }
    return -1;
  }

 private:
  const Analysis& a_;
  std::unordered_map<std::uint64_t, std::array<int, 2>> edge_faces_;
  std::vector<int> start_, patches_;
  std::vector<int> tri_start_, vertex_tris_;
};

// The midpoint of two part-frame points, rounded the same way everywhere.
inline Vec3 midpoint(const Vec3& p, const Vec3& q) {
  return {0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1]), 0.5 * (p[2] + q[2])};
}

inline double norm(const Vec3& v) {
  return std::sqrt(dot(v, v));
}

// One (edge, sheet, triangle) incidence; sorted, equal edges of one sheet are adjacent.
struct Incidence {
  std::uint64_t edge;
  int sheet;
  int triangle;
  bool operator<(const Incidence& o) const {
    return edge != o.edge     ? edge < o.edge
           : sheet != o.sheet ? sheet < o.sheet
                              : triangle < o.triangle;
  }
};

inline std::vector<Incidence> incidences(const Abstraction& a) {
  std::vector<Incidence> inc;
  inc.reserve(a.triangles.size() * 3);
  for (std::size_t f = 0; f < a.triangles.size(); ++f)
    for (int k = 0; k < 3; ++k)
      inc.push_back({edge_key(a.triangles[f][k], a.triangles[f][(k + 1) % 3]), a.sheet[f],
                     static_cast<int>(f)});
  std::sort(inc.begin(), inc.end());
  return inc;
}

// Two triangles of one sheet across an edge of it (its only two) fold over
// when their normals are more than this apart (AbstractionStats::fold_overs).
inline constexpr double kFoldDegrees = 120.0;

// The rung-midpoint vertex of rung (s, t) of sheet `pair` in `out`, made on
// first use and shared after that through `rungs` (rung edge key → vertex).
inline int rung_vertex(std::unordered_map<std::uint64_t, int>& rungs, const Analysis& a,
                       const SurfaceRelations& rel, Abstraction& out, int pair, int s, int t) {
  auto [it, fresh] = rungs.try_emplace(edge_key(s, t), -1);
  if (fresh) {
    const Vec3 ps = a.part_point(s), pt = a.part_point(t);
    it->second = out.add_vertex(midpoint(ps, pt), AbstractionVertexKind::kRungMidpoint, {s, t},
                                sub(pt, ps), rel.rung_normal(pair, s, t), -1);
  }
  return it->second;
}

}  // namespace hexsort::abstraction_detail
