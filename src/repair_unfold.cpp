// Stage 6, after the repair: unfold_surface (repair_unfold.h).
#include "repair_unfold.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <vector>

#include "geometry.h"
#include "surface.h"

namespace hexsort {
namespace {

Vec3 unit(const Vec3& v) {
  const double length = std::sqrt(dot(v, v));
  return length > 0 ? scale(v, 1 / length) : Vec3{0, 0, 0};
}

// The tets at each vertex below `n`, in a flat index.
struct VertexTets {
  std::vector<int> start, tets;

  VertexTets(const TetMesh& m, std::size_t n) : start(n + 1, 0) {
    for (const Tet& t : m.tets)
      for (int v : t)
        if (static_cast<std::size_t>(v) < n) ++start[static_cast<std::size_t>(v) + 1];
    for (std::size_t v = 0; v < n; ++v) start[v + 1] += start[v];
    tets.resize(static_cast<std::size_t>(start[n]));
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < m.tets.size(); ++i)
      for (int v : m.tets[i])
        if (static_cast<std::size_t>(v) < n)
          tets[static_cast<std::size_t>(fill[v]++)] = static_cast<int>(i);
  }
};

}  // namespace

UnfoldInfo unfold_surface(SurfaceMesh& surface, TetMesh& tets, const AffineMap& phi,
                          const SurfaceDistance& input, const std::vector<char>& fixed,
                          const UnfoldOptions& options) {
  UnfoldInfo info;
  const std::size_t n = surface.vertices.size();
  const std::vector<Tri>& tris = surface.triangles;
  const SurfaceMesh& in = input.surface();
  if (tris.empty() || in.triangles.empty() || tets.vertices.size() < n) return info;
  std::vector<std::vector<int>> vertex_triangles(n);
  for (std::size_t f = 0; f < tris.size(); ++f)
    for (int v : tris[f])
      vertex_triangles[static_cast<std::size_t>(v)].push_back(static_cast<int>(f));
  const auto normal = [&](int f) {
    return unit(doubled_area_vector(surface.vertices, tris[static_cast<std::size_t>(f)]));
  };
  // The cosine between triangle f's normal and the input's at the point
  // closest to f's centroid.
  const auto alignment = [&](int f) {
    const Tri& t = tris[static_cast<std::size_t>(f)];
    const Vec3 centroid = scale(add(add(surface.vertices[static_cast<std::size_t>(t[0])],
                                        surface.vertices[static_cast<std::size_t>(t[1])]),
                                    surface.vertices[static_cast<std::size_t>(t[2])]),
                                1.0 / 3);
    int closest = -1;
    input.closest_point(centroid, &closest);
    if (closest < 0) return 1.0;
    return dot(normal(f), unit(doubled_area_vector(
                              in.vertices, in.triangles[static_cast<std::size_t>(closest)])));
  };
  const double folded_cos = std::cos(options.folded_degrees * std::numbers::pi / 180);

  // The triangles at edges turning by more than the limit: where a fold shows.
  std::vector<Vec3> normals(tris.size());
  for (std::size_t f = 0; f < tris.size(); ++f) normals[f] = normal(static_cast<int>(f));
  std::set<int> at_turns;
  for (std::size_t f = 0; f < tris.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = tris[f][k], b = tris[f][(k + 1) % 3];
      for (int g : vertex_triangles[static_cast<std::size_t>(a)]) {
        if (g <= static_cast<int>(f)) continue;
        const Tri& u = tris[static_cast<std::size_t>(g)];
        if (u[0] != b && u[1] != b && u[2] != b) continue;
        if (dot(normals[f], normals[static_cast<std::size_t>(g)]) < folded_cos) {
          at_turns.insert(static_cast<int>(f));
          at_turns.insert(g);
        }
      }
    }
  std::vector<char> locked(n, 0);
  for (std::size_t v = 0; v < n && v < fixed.size(); ++v) locked[v] = fixed[v];
  std::set<int> active;
  for (int f : at_turns)
    if (alignment(f) < folded_cos) {
      ++info.folded_before;
      for (int v : tris[static_cast<std::size_t>(f)])
        if (!locked[static_cast<std::size_t>(v)]) active.insert(v);
    }
  info.folded_after = info.folded_before;
  if (active.empty()) return info;
  info.folded_after = 0;

  const VertexTets at(tets, n);
  const auto worst_alignment = [&](int v) {
    double worst = 1;
    for (int f : vertex_triangles[static_cast<std::size_t>(v)])
      worst = std::min(worst, alignment(f));
    return worst;
  };
  // Six times the volume of tet i over the cube of its longest edge (Φ frame).
  const auto shape = [&](int i) {
    const Tet& t = tets.tets[static_cast<std::size_t>(i)];
    const Vec3* p[4];
    for (int k = 0; k < 4; ++k) p[k] = &tets.vertices[static_cast<std::size_t>(t[k])];
    double longest = 0;
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b)
        longest = std::max(longest, dot(sub(*p[a], *p[b]), sub(*p[a], *p[b])));
    const double cube = longest * std::sqrt(longest);
    return cube > 0 ? orient3d(*p[0], *p[1], *p[2], *p[3]) / cube : 0.0;
  };
  std::set<int> moved;
  std::vector<std::pair<int, Vec3>> first_position;  // of each vertex moved, as found
  std::vector<int> ring;
  std::vector<double> before;
  for (int sweep = 0; sweep < options.max_sweeps; ++sweep) {
    std::set<int> next;
    for (int v : active) {
      const auto vi = static_cast<std::size_t>(v);
      if (locked[vi] || vertex_triangles[vi].empty()) continue;
      const double worst = worst_alignment(v);
      if (worst >= folded_cos) continue;
      ring.clear();
      for (int f : vertex_triangles[vi])
        for (int u : tris[static_cast<std::size_t>(f)])
          if (u != v) ring.push_back(u);
      std::sort(ring.begin(), ring.end());
      ring.erase(std::unique(ring.begin(), ring.end()), ring.end());
      Vec3 target{0, 0, 0};
      for (int u : ring) target = add(target, surface.vertices[static_cast<std::size_t>(u)]);
      target = scale(target, 1.0 / static_cast<double>(ring.size()));
      const Vec3 old = surface.vertices[vi], old_phi = tets.vertices[vi];
      before.clear();
      for (int i = at.start[vi]; i < at.start[vi + 1]; ++i)
        before.push_back(shape(at.tets[static_cast<std::size_t>(i)]));
      bool accepted = false;
      for (double w : {1.0, 0.5, 0.25}) {
        const Vec3 candidate = input.closest_point(add(old, scale(sub(target, old), w)));
        surface.vertices[vi] = candidate;
        tets.vertices[vi] = phi.forward(candidate);
        bool oriented = true;
        for (int i = at.start[vi], k = 0; i < at.start[vi + 1] && oriented; ++i, ++k) {
          const double s = shape(at.tets[static_cast<std::size_t>(i)]);
          const double was = before[static_cast<std::size_t>(k)];
          oriented = (was > 0) == (s > 0) &&
                     std::abs(s) >= std::min(std::abs(was), 6 * options.min_volume_relative);
        }
        if (oriented && worst_alignment(v) > worst) {
          accepted = true;
          break;
        }
        surface.vertices[vi] = old;
        tets.vertices[vi] = old_phi;
      }
      if (!accepted) continue;
      if (moved.insert(v).second) first_position.push_back({v, old});
      for (int u : ring)
        if (!locked[static_cast<std::size_t>(u)]) next.insert(u);
    }
    info.sweeps = sweep + 1;
    if (next.empty()) break;
    active.insert(next.begin(), next.end());
  }
  // The moves are checked at their own vertices only; a triangle moved into
  // another one far off (which no tet at the vertex sees) sends the vertices
  // of both back, and so on a few times, else every one.
  std::vector<Vec3> original(n);
  for (const auto& [v, p] : first_position) original[static_cast<std::size_t>(v)] = p;
  const auto put_back = [&](int v) {
    surface.vertices[static_cast<std::size_t>(v)] = original[static_cast<std::size_t>(v)];
    tets.vertices[static_cast<std::size_t>(v)] = phi.forward(original[static_cast<std::size_t>(v)]);
    moved.erase(v);
  };
  for (int check = 0; !moved.empty(); ++check) {
    std::set<int> at_moved;
    for (int v : moved)
      for (int f : vertex_triangles[static_cast<std::size_t>(v)]) at_moved.insert(f);
    int a = -1, b = -1;
    if (!find_self_intersection(surface, std::vector<int>(at_moved.begin(), at_moved.end()), &a,
                                &b))
      break;
    ++info.self_intersections_undone;
    if (check == options.max_self_intersection_checks) {
      for (const auto& [v, p] : first_position) put_back(v);
      break;
    }
    for (int f : {a, b})
      for (int v : tris[static_cast<std::size_t>(f)])
        if (moved.count(v)) put_back(v);
  }
  for (const auto& [v, p] : first_position)
    if (moved.count(v)) info.moved.push_back({v, p});
  std::sort(info.moved.begin(), info.moved.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  // What is left: the triangles looked at, and those at a vertex moved.
  std::set<int> looked = at_turns;
  for (int v : moved)
    for (int f : vertex_triangles[static_cast<std::size_t>(v)]) looked.insert(f);
  for (int f : looked) info.folded_after += alignment(f) < folded_cos;
  return info;
}

void undo_unfold(SurfaceMesh& surface, TetMesh& tets, const AffineMap& phi,
                 const UnfoldInfo& info) {
  for (const auto& [v, p] : info.moved) {
    surface.vertices[static_cast<std::size_t>(v)] = p;
    tets.vertices[static_cast<std::size_t>(v)] = phi.forward(p);
  }
}

}  // namespace hexsort
