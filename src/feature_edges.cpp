// Stage 2: feature edges by dihedral angle.
#include "feature_edges.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>

#include "geometry.h"

namespace hexsort {

namespace {

// The normal find_feature_edges compares: not normalised, only directions count.
Vec3 raw_normal(const SurfaceMesh& mesh, const Tri& f) {
  const auto P = [&](int v) -> const Vec3& { return mesh.vertices[static_cast<std::size_t>(v)]; };
  return cross(sub(P(f[1]), P(f[0])), sub(P(f[2]), P(f[0])));
}

// The bend at an edge between triangles of normals n0 and n1, the first
// running from -> to: whether the normals differ by more than
// `angle_degrees` (then `angle` is set), and whether it is a ridge.
bool bends(const Vec3& n0, const Vec3& n1, const Vec3& from, const Vec3& to, double angle_degrees,
           double& angle, bool& convex) {
  const Vec3 c = cross(n0, n1);
  angle = std::atan2(std::sqrt(dot(c, c)), dot(n0, n1)) * (180.0 / std::numbers::pi);
  if (!(angle > angle_degrees)) return false;
  // t0 runs from -> to with its inside on the left; the solid bends away
  // from the outward normals (a ridge) exactly when n0 x n1 points along it.
  convex = dot(c, sub(to, from)) > 0.0;
  return true;
}

}  // namespace

int FeatureEdges::num_convex() const {
  return static_cast<int>(std::count(convex.begin(), convex.end(), std::uint8_t{1}));
}

int FeatureEdges::num_corners() const {
  return static_cast<int>(std::count(corner.begin(), corner.end(), std::uint8_t{1}));
}

int FeatureEdges::find(int a, int b) const {
  if (a > b) std::swap(a, b);
  const std::array<int, 2> key{a, b};
  const auto it = std::lower_bound(edges.begin(), edges.end(), key);
  return it != edges.end() && *it == key ? static_cast<int>(it - edges.begin()) : -1;
}

FeatureEdges find_feature_edges(const SurfaceMesh& mesh, double angle_degrees) {
  FeatureEdges out;
  out.angle_degrees = angle_degrees;
  const std::size_t nv = mesh.vertices.size();
  const std::size_t nt = mesh.triangles.size();
  const auto P = [&](int v) -> const Vec3& { return mesh.vertices[static_cast<std::size_t>(v)]; };

  std::vector<Vec3> normal(nt);  // not normalised: only directions are compared
  for (std::size_t t = 0; t < nt; ++t) normal[t] = raw_normal(mesh, mesh.triangles[t]);

  // Each undirected edge: the triangle that traverses it first (and in which
  // direction), the second one, and how many use it; by edge slot.
  struct Use {
    int t0 = -1, t1 = -1, count = 0;
    int from = 0, to = 0;  // direction in t0
  };
  std::size_t num_vertices = nv;
  for (const Tri& f : mesh.triangles)
    for (int v : f) num_vertices = std::max(num_vertices, static_cast<std::size_t>(v) + 1);
  const SurfaceEdgeIndex index(mesh.triangles, num_vertices);
  std::vector<Use> uses(index.slots());
  for (std::size_t t = 0; t < nt; ++t) {
    const Tri& f = mesh.triangles[t];
    for (int i = 0; i < 3; ++i) {
      const int u = f[static_cast<std::size_t>(i)];
      const int w = f[static_cast<std::size_t>((i + 1) % 3)];
      Use& e = uses[static_cast<std::size_t>(index.find(u, w))];
      if (e.count == 0) {
        e.t0 = static_cast<int>(t);
        e.from = u;
        e.to = w;
      } else if (e.count == 1) {
        e.t1 = static_cast<int>(t);
      }
      ++e.count;
    }
  }

  struct Found {
    std::array<int, 2> edge;
    bool convex;
    double angle;
  };
  std::vector<Found> found;
  for (std::size_t a = 0; a < num_vertices; ++a)
    for (int slot = index.start[a]; slot < index.start[a + 1]; ++slot) {
      const Use& e = uses[static_cast<std::size_t>(slot)];
      if (e.count != 2) continue;
      const Vec3& n0 = normal[static_cast<std::size_t>(e.t0)];
      const Vec3& n1 = normal[static_cast<std::size_t>(e.t1)];
      double angle = 0;
      bool convex = false;
      if (!bends(n0, n1, P(e.from), P(e.to), angle_degrees, angle, convex)) continue;
      found.push_back(
          {{static_cast<int>(a), index.other[static_cast<std::size_t>(slot)]}, convex, angle});
    }
  std::sort(found.begin(), found.end(),
            [](const Found& x, const Found& y) { return x.edge < y.edge; });

  out.edges.reserve(found.size());
  out.convex.reserve(found.size());
  out.angle.reserve(found.size());
  out.degree.assign(nv, 0);
  for (const Found& f : found) {
    out.edges.push_back(f.edge);
    out.convex.push_back(f.convex ? 1 : 0);
    out.angle.push_back(f.angle);
    for (int v : f.edge)
      if (v >= 0 && static_cast<std::size_t>(v) < nv) ++out.degree[static_cast<std::size_t>(v)];
  }
  out.feature_vertex.assign(nv, 0);
  out.corner.assign(nv, 0);
  for (std::size_t v = 0; v < nv; ++v) {
    out.feature_vertex[v] = out.degree[v] > 0 ? 1 : 0;
    out.corner[v] = out.degree[v] == 1 || out.degree[v] >= 3 ? 1 : 0;
  }
  return out;
}

bool on_concave_feature_edge(const SurfaceMesh& mesh, const FlatGraph& vertex_triangles, int v,
                             double angle_degrees) {
  const auto around = vertex_triangles[static_cast<std::size_t>(v)];
  for (int t : around) {
    const Tri& f = mesh.triangles[static_cast<std::size_t>(t)];
    for (int w : f) {
      if (w == v) continue;
      // The edge (v, w) as find_feature_edges sees it: its triangles, the
      // first in triangle order traversing it from -> to; only edges of two.
      int t0 = -1, t1 = -1, count = 0;
      for (int u : around) {
        const Tri& g = mesh.triangles[static_cast<std::size_t>(u)];
        if (g[0] != w && g[1] != w && g[2] != w) continue;
        ++count;
        if (t0 < 0 || u < t0) t1 = t0, t0 = u;
        else if (t1 < 0 || u < t1) t1 = u;
      }
      if (count != 2 || t != t0) continue;  // each edge once, from its first triangle
      const Tri& g = mesh.triangles[static_cast<std::size_t>(t0)];
      int from = -1, to = -1;
      for (int k = 0; k < 3; ++k)
        if ((g[k] == v && g[(k + 1) % 3] == w) || (g[k] == w && g[(k + 1) % 3] == v))
          from = g[k], to = g[(k + 1) % 3];
      double angle = 0;
      bool convex = false;
      if (bends(raw_normal(mesh, g), raw_normal(mesh, mesh.triangles[static_cast<std::size_t>(t1)]),
                mesh.vertices[static_cast<std::size_t>(from)],
                mesh.vertices[static_cast<std::size_t>(to)], angle_degrees, angle, convex) &&
          !convex)
        return true;
    }
  }
  return false;
}

}  // namespace hexsort
