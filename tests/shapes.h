// Closed test surfaces the tests build themselves: jittered so that Delaunay
// has no cocircular ties, deterministic so that every run sees the same mesh.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <numbers>
#include <set>
#include <tuple>
#include <vector>

#include "geometry.h"
#include "surface.h"
#include "types.h"

namespace hexsort::testing {

// `a` and `b` as one surface (append_surface).
inline SurfaceMesh merged(SurfaceMesh a, const SurfaceMesh& b) {
  append_surface(a, b);
  return a;
}

// `m` moved by `d`.
inline SurfaceMesh shifted(SurfaceMesh m, const Vec3& d) {
  for (Vec3& p : m.vertices) p = add(p, d);
  return m;
}

// A small deterministic generator in [-1, 1].
class Jitter {
 public:
  explicit Jitter(std::uint64_t seed) : state_(seed * 2862933555777941757ull + 3037000493ull) {}
  double next() {
    state_ = state_ * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state_ >> 11) / static_cast<double>(1ull << 52) - 1.0;
  }

 private:
  std::uint64_t state_;
};

// Small deterministic integers: below(k) in [0, k), for tests that mix
// operations or pick subsets at random but the same way every run.
class Picks {
 public:
  explicit Picks(std::uint64_t seed) : state_(seed) {}
  int below(int k) {
    state_ = state_ * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<int>((state_ >> 33) % static_cast<std::uint64_t>(k));
  }

 private:
  std::uint64_t state_;
};

// Appends triangle (a, b, c), reversed if its normal disagrees with `outward`.
inline void add_oriented(SurfaceMesh& m, int a, int b, int c, const Vec3& outward) {
  const Vec3 &p = m.vertices[a], &q = m.vertices[b], &r = m.vertices[c];
  Vec3 u{q[0] - p[0], q[1] - p[1], q[2] - p[2]}, v{r[0] - p[0], r[1] - p[1], r[2] - p[2]};
  Vec3 n{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  if (n[0] * outward[0] + n[1] * outward[1] + n[2] * outward[2] < 0)
    m.triangles.push_back({a, c, b});
  else
    m.triangles.push_back({a, b, c});
}

// A 12-triangle box [0, lx] x [0, ly] x [0, lz], outward oriented.
inline SurfaceMesh coarse_box(double lx, double ly, double lz) {
  SurfaceMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.push_back({i & 1 ? lx : 0.0, i & 2 ? ly : 0.0, i & 4 ? lz : 0.0});
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.push_back({q[0], q[1], q[2]});
    m.triangles.push_back({q[0], q[2], q[3]});
  }
  return m;
}

// Lawson flips inside each group of triangles (a planar or smooth face) until
// every interior edge is locally Delaunay, like the surfaces a CAD mesher
// writes; edges between groups (feature edges) never flip.
// Edges at `pinned` vertices keep their place.
inline void flip_to_delaunay(SurfaceMesh& m, const std::vector<int>& group,
                             const std::set<int>& pinned = {}) {
  auto angle_at = [&](int apex, int a, int b) {
    const Vec3 &p = m.vertices[apex], &q = m.vertices[a], &r = m.vertices[b];
    Vec3 u{q[0] - p[0], q[1] - p[1], q[2] - p[2]}, v{r[0] - p[0], r[1] - p[1], r[2] - p[2]};
    double uv = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    double nu = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    double nv = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    return std::acos(std::max(-1.0, std::min(1.0, uv / (nu * nv))));
  };
  for (int pass = 0; pass < 200; ++pass) {
    std::map<std::pair<int, int>, int> directed;  // directed edge → triangle
    std::set<std::pair<int, int>> undirected;
    for (std::size_t f = 0; f < m.triangles.size(); ++f)
      for (int k = 0; k < 3; ++k) {
        int a = m.triangles[f][k], b = m.triangles[f][(k + 1) % 3];
        directed[{a, b}] = static_cast<int>(f);
        undirected.insert({std::min(a, b), std::max(a, b)});
      }
    std::vector<char> touched(m.triangles.size(), 0);
    int flips = 0;
    for (std::size_t f = 0; f < m.triangles.size(); ++f) {
      if (touched[f]) continue;
      for (int k = 0; k < 3 && !touched[f]; ++k) {
        int a = m.triangles[f][k], b = m.triangles[f][(k + 1) % 3], c = m.triangles[f][(k + 2) % 3];
        auto it = directed.find({b, a});
        if (it == directed.end()) continue;
        int g = it->second;
        if (touched[g] || group[g] != group[f] || pinned.count(a) || pinned.count(b)) continue;
        int d = -1;
        for (int v : m.triangles[g])
          if (v != a && v != b) d = v;
        if (undirected.count({std::min(c, d), std::max(c, d)})) continue;
        if (angle_at(c, a, b) + angle_at(d, a, b) <= M_PI + 1e-9) continue;
        m.triangles[f] = {a, d, c};
        m.triangles[g] = {d, b, c};
        touched[f] = touched[g] = 1;
        ++flips;
      }
    }
    if (flips == 0) break;
  }
}

// An lx × ly × lz box with faces gridded at about `h`, vertices jittered within
// their face (or along their edge), each grid quad split along its shorter diagonal.
inline SurfaceMesh box_surface(double lx, double ly, double lz, double h, std::uint64_t seed = 2) {
  const int n[3] = {std::max(1, static_cast<int>(std::lround(lx / h))),
                    std::max(1, static_cast<int>(std::lround(ly / h))),
                    std::max(1, static_cast<int>(std::lround(lz / h)))};
  const double len[3] = {lx, ly, lz};
  SurfaceMesh m;
  Jitter jitter(seed);
  std::map<std::tuple<int, int, int>, int> index;
  std::set<int> corners_;
  auto vertex = [&](int i, int j, int k) {
    auto key = std::make_tuple(i, j, k);
    auto it = index.find(key);
    if (it != index.end()) return it->second;
    int ijk[3] = {i, j, k};
    Vec3 p;
    // The face vertex diagonal to a box corner sits where a frontal mesher puts
    // it (0.73 h from both edges), so the corner's Delaunay tet is a 34-tet.
    int at_corner_square = 0, on_face = 0;
    for (int a = 0; a < 3; ++a) {
      on_face += ijk[a] == 0 || ijk[a] == n[a];
      at_corner_square += ijk[a] == 1 || ijk[a] == n[a] - 1;
    }
    bool corner_square = on_face == 1 && at_corner_square == 2;
    for (int a = 0; a < 3; ++a) {
      double step = len[a] / n[a];
      p[a] = ijk[a] * step;
      bool on_boundary = ijk[a] == 0 || ijk[a] == n[a];
      if (corner_square && !on_boundary)
        p[a] = ijk[a] == 1 ? 0.732 * step : len[a] - 0.732 * step;
      else if (!on_boundary)
        p[a] += 0.25 * step * jitter.next();
    }
    int id = static_cast<int>(m.vertices.size());
    m.vertices.push_back(p);
    index.emplace(key, id);
    if ((i == 0 || i == n[0]) && (j == 0 || j == n[1]) && (k == 0 || k == n[2])) corners_.insert(id);
    return id;
  };
  std::vector<int> group;
  for (int axis = 0; axis < 3; ++axis) {
    int u = (axis + 1) % 3, v = (axis + 2) % 3;
    for (int side = 0; side < 2; ++side) {
      Vec3 outward{0, 0, 0};
      outward[axis] = side ? 1 : -1;
      for (int a = 0; a < n[u]; ++a)
        for (int b = 0; b < n[v]; ++b) {
          int q[4];
          int corners[4][2] = {{a, b}, {a + 1, b}, {a + 1, b + 1}, {a, b + 1}};
          for (int c = 0; c < 4; ++c) {
            int ijk[3];
            ijk[axis] = side ? n[axis] : 0;
            ijk[u] = corners[c][0];
            ijk[v] = corners[c][1];
            q[c] = vertex(ijk[0], ijk[1], ijk[2]);
          }
          auto d2 = [&](int x, int y) {
            double s = 0;
            for (int k = 0; k < 3; ++k) s += std::pow(m.vertices[x][k] - m.vertices[y][k], 2);
            return s;
          };
          // At a box corner the split goes through the corner, so that the corner
          // is not cut off by one triangle per face (a 01-tet).
          bool corner02 = corners_.count(q[0]) || corners_.count(q[2]);
          bool corner13 = corners_.count(q[1]) || corners_.count(q[3]);
          if (corner02 || (!corner13 && d2(q[0], q[2]) <= d2(q[1], q[3]))) {
            add_oriented(m, q[0], q[1], q[2], outward);
            add_oriented(m, q[0], q[2], q[3], outward);
          } else {
            add_oriented(m, q[0], q[1], q[3], outward);
            add_oriented(m, q[1], q[2], q[3], outward);
          }
          group.resize(m.triangles.size(), 2 * axis + side);
        }
    }
  }
  flip_to_delaunay(m, group, corners_);
  return m;
}

// A thin slab bent along x = lx/2 by `degrees` (both faces, the crease on
// grid edges): a soft crease, under the feature angle.
inline SurfaceMesh bent_slab(double lx, double ly, double lz, double h, double degrees) {
  SurfaceMesh m = box_surface(lx, ly, lz, h);
  const double step = lx / std::lround(lx / h);
  const double k = std::tan(degrees / 2 * std::numbers::pi / 180);
  for (Vec3& p : m.vertices) {
    if (std::fabs(p[0] - lx / 2) < 0.4 * step) p[0] = lx / 2;
    p[2] += k * std::fabs(p[0] - lx / 2);
  }
  return m;
}

// A thick pipe along z: radii r_in < r_out, height `height`, rings of about
// 2πr/h vertices at spacing about `h`, alternate rings staggered by half a
// step, vertices jittered on their surface, then flipped to Delaunay per face.
inline SurfaceMesh tube_surface(double r_in, double r_out, double height, double h,
                                std::uint64_t seed = 1, double amplitude = 0.05) {
  const int nz = std::max(1, static_cast<int>(std::lround(height / (h * 0.866))));
  const int nr = std::max(1, static_cast<int>(std::lround((r_out - r_in) / h)));
  SurfaceMesh m;
  Jitter jitter(seed);
  struct Ring {
    int first, count;
    std::vector<double> angle;
  };
  auto ring = [&](double r, double z, bool shift, bool jitter_z) {
    Ring ring{static_cast<int>(m.vertices.size()),
              std::max(8, static_cast<int>(std::lround(2 * M_PI * r / h))), {}};
    for (int i = 0; i < ring.count; ++i) {
      double t = 2 * M_PI * (i + (shift ? 0.5 : 0.0) + amplitude * jitter.next()) / ring.count;
      double zz = jitter_z ? z + amplitude * (height / nz) * jitter.next() : z;
      ring.angle.push_back(t);
      m.vertices.push_back({r * std::cos(t), r * std::sin(t), zz});
    }
    return ring;
  };
  std::vector<int> group;
  // Joins two rings by triangles, advancing on whichever ring's next vertex
  // comes first in angle.
  auto strip = [&](const Ring& a, const Ring& b, int face, const auto& outward) {
    int i = 0, j = 0;
    while (i < a.count || j < b.count) {
      double ta = i < a.count ? a.angle[(i + 1) % a.count] + (i + 1 >= a.count ? 2 * M_PI : 0) : 1e9;
      double tb = j < b.count ? b.angle[(j + 1) % b.count] + (j + 1 >= b.count ? 2 * M_PI : 0) : 1e9;
      int a0 = a.first + i % a.count, b0 = b.first + j % b.count, c;
      if (ta <= tb) {
        c = a.first + (i + 1) % a.count;
        ++i;
      } else {
        c = b.first + (j + 1) % b.count;
        ++j;
      }
      const Vec3 &p = m.vertices[a0], &q = m.vertices[b0];
      Vec3 mid{0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1]), 0.5 * (p[2] + q[2])};
      add_oriented(m, a0, b0, c, outward(mid));
      group.push_back(face);
    }
  };
  auto radial = [](double sign) {
    return [sign](const Vec3& c) { return Vec3{sign * c[0], sign * c[1], 0}; };
  };
  auto axial = [](double sign) { return [sign](const Vec3&) { return Vec3{0, 0, sign}; }; };
  std::vector<Ring> bottom, top, outer(nz + 1), inner(nz + 1);
  for (int j = 0; j <= nr; ++j) {
    double r = r_in + j * (r_out - r_in) / nr;
    bottom.push_back(ring(r, 0.0, j % 2, false));
    top.push_back(ring(r, height, (j + nz) % 2, false));
  }
  outer[0] = bottom[nr];
  inner[0] = bottom[0];
  outer[nz] = top[nr];
  inner[nz] = top[0];
  for (int k = 1; k < nz; ++k) {
    outer[k] = ring(r_out, k * height / nz, k % 2, true);
    inner[k] = ring(r_in, k * height / nz, k % 2, true);
  }
  for (int k = 0; k < nz; ++k) {
    strip(outer[k], outer[k + 1], 0, radial(1));
    strip(inner[k], inner[k + 1], 1, radial(-1));
  }
  for (int j = 0; j < nr; ++j) {
    strip(bottom[j], bottom[j + 1], 2, axial(-1));
    strip(top[j], top[j + 1], 3, axial(1));
  }
  flip_to_delaunay(m, group);
  return m;
}

// The ellipsoid x²/a² + y²/b² + z²/c² = 1 on `rings` latitude rings (polar
// angle steps of π / (rings + 1)) of about `h`-spaced jittered vertices, poles
// closed by fans; Delaunay flipped as one smooth face. With c ≪ a, b it is a
// thin lens: a sheet with a rounded rim and no feature edge.
inline SurfaceMesh ellipsoid_surface(double a, double b, double c, int rings, double h,
                                     std::uint64_t seed = 3) {
  SurfaceMesh m;
  Jitter jitter(seed);
  const auto point = [&](double theta, double phi) {
    return Vec3{a * std::sin(theta) * std::cos(phi), b * std::sin(theta) * std::sin(phi),
                c * std::cos(theta)};
  };
  m.vertices.push_back(point(0, 0));
  const int per_ring = std::max(8, static_cast<int>(std::lround(2 * M_PI * std::max(a, b) / h)));
  for (int k = 1; k <= rings; ++k) {
    const double theta = M_PI * k / (rings + 1);
    for (int i = 0; i < per_ring; ++i) {
      const double phi = 2 * M_PI * (i + 0.5 * (k % 2) + 0.1 * jitter.next()) / per_ring;
      m.vertices.push_back(point(theta + 0.1 * M_PI / (rings + 1) * jitter.next(), phi));
    }
  }
  m.vertices.push_back(point(M_PI, 0));
  const int south = static_cast<int>(m.vertices.size()) - 1;
  const auto at = [&](int k, int i) { return 1 + (k - 1) * per_ring + (i % per_ring); };
  const auto outward = [&](int x, int y, int z) {
    const Vec3 &p = m.vertices[x], &q = m.vertices[y], &r = m.vertices[z];
    Vec3 g{(p[0] + q[0] + r[0]) / (a * a), (p[1] + q[1] + r[1]) / (b * b),
           (p[2] + q[2] + r[2]) / (c * c)};
    return g;
  };
  for (int i = 0; i < per_ring; ++i) {
    add_oriented(m, 0, at(1, i), at(1, i + 1), outward(0, at(1, i), at(1, i + 1)));
    add_oriented(m, south, at(rings, i), at(rings, i + 1),
                 outward(south, at(rings, i), at(rings, i + 1)));
  }
  for (int k = 1; k < rings; ++k)
    for (int i = 0; i < per_ring; ++i) {
      // Odd rings are shifted by half a step: each quad splits into two near-isosceles triangles.
      const int p = at(k, i), q = at(k, i + 1), r = at(k + 1, i), s = at(k + 1, i + 1);
      if (k % 2) {
        add_oriented(m, p, q, s, outward(p, q, s));
        add_oriented(m, p, s, r, outward(p, s, r));
      } else {
        add_oriented(m, p, q, r, outward(p, q, r));
        add_oriented(m, q, s, r, outward(q, s, r));
      }
    }
  flip_to_delaunay(m, std::vector<int>(m.triangles.size(), 0));
  return m;
}

// The torus of tube radius r round a circle of radius R in the xy plane, on
// jittered vertices about `h` apart; Delaunay flipped as one smooth face. No
// feature edge and no rim: its whole surface is one sheet facing itself
// across the tube.
inline SurfaceMesh torus_surface(double R, double r, double h, std::uint64_t seed = 4) {
  SurfaceMesh m;
  Jitter jitter(seed);
  const int around = std::max(8, static_cast<int>(std::lround(2 * M_PI * (R + r) / h)));
  const int across = std::max(6, static_cast<int>(std::lround(2 * M_PI * r / h)));
  for (int i = 0; i < around; ++i)
    for (int k = 0; k < across; ++k) {
      const double phi = 2 * M_PI * (i + 0.1 * jitter.next()) / around;
      const double theta = 2 * M_PI * (k + 0.5 * (i % 2) + 0.1 * jitter.next()) / across;
      const double rho = R + r * std::cos(theta);
      m.vertices.push_back({rho * std::cos(phi), rho * std::sin(phi), r * std::sin(theta)});
    }
  const auto at = [&](int i, int k) { return (i % around) * across + (k % across); };
  // Outward: away from the tube's centre circle.
  const auto outward = [&](int x, int y, int z) {
    Vec3 c{0, 0, 0};
    for (int v : {x, y, z})
      for (int d = 0; d < 3; ++d) c[d] += m.vertices[v][d] / 3;
    const double rho = std::hypot(c[0], c[1]);
    return Vec3{c[0] - R * c[0] / rho, c[1] - R * c[1] / rho, c[2]};
  };
  for (int i = 0; i < around; ++i)
    for (int k = 0; k < across; ++k) {
      const int p = at(i, k), q = at(i + 1, k), s = at(i, k + 1), t = at(i + 1, k + 1);
      add_oriented(m, p, q, t, outward(p, q, t));
      add_oriented(m, p, t, s, outward(p, t, s));
    }
  flip_to_delaunay(m, std::vector<int>(m.triangles.size(), 0));
  return m;
}

inline double top_of(const SurfaceMesh& m) {
  double top = m.vertices[0][2];
  for (const Vec3& p : m.vertices) top = std::max(top, p[2]);
  return top;
}

// `m` as an exporter that tessellates each face alone may write it: the top
// face's triangles get their own copies, `offset` away along x, of the
// vertices they share with the side faces. The copies come after the
// originals, so welding them back gives `m` exactly.
inline SurfaceMesh cracked_top(const SurfaceMesh& m, double offset) {
  const double top = top_of(m);
  const auto on_top = [&](const Tri& t) {
    return std::all_of(t.begin(), t.end(),
                       [&](int v) { return m.vertices[static_cast<std::size_t>(v)][2] == top; });
  };
  std::set<int> shared;  // top vertices a side triangle uses too
  for (const Tri& t : m.triangles)
    if (!on_top(t))
      for (int v : t)
        if (m.vertices[static_cast<std::size_t>(v)][2] == top) shared.insert(v);
  SurfaceMesh out = m;
  std::vector<int> copy(m.vertices.size(), -1);
  for (int v : shared) {
    copy[static_cast<std::size_t>(v)] = static_cast<int>(out.vertices.size());
    Vec3 p = m.vertices[static_cast<std::size_t>(v)];
    p[0] += offset;
    out.vertices.push_back(p);
  }
  for (Tri& t : out.triangles)
    if (on_top(t))
      for (int& v : t)
        if (copy[static_cast<std::size_t>(v)] >= 0) v = copy[static_cast<std::size_t>(v)];
  return out;
}

// cracked_top whose top face also divides the edges it shares with the sides
// where they do not (T-junctions, as exporters that tessellate each face to
// its own tolerance write them): each top triangle's first open edge is split
// at its midpoint, on the top's side only.
inline SurfaceMesh t_junction_top(const SurfaceMesh& m, double offset) {
  SurfaceMesh out = cracked_top(m, offset);
  std::map<std::pair<int, int>, int> uses;
  for (const Tri& t : out.triangles)
    for (int i = 0; i < 3; ++i) ++uses[std::minmax(t[i], t[(i + 1) % 3])];
  const int copies = static_cast<int>(m.vertices.size());  // cracked_top's copies come after
  std::vector<Tri> triangles;
  for (const Tri& t : out.triangles) {
    int at = -1;
    for (int i = 0; i < 3 && at < 0; ++i)
      if (t[i] >= copies && t[(i + 1) % 3] >= copies &&
          uses[std::minmax(t[i], t[(i + 1) % 3])] == 1)
        at = i;
    if (at < 0) {
      triangles.push_back(t);
      continue;
    }
    const int a = t[at], b = t[(at + 1) % 3], c = t[(at + 2) % 3];
    const int mid = static_cast<int>(out.vertices.size());
    out.vertices.push_back(scale(
        add(out.vertices[static_cast<std::size_t>(a)], out.vertices[static_cast<std::size_t>(b)]),
        0.5));
    triangles.push_back({a, mid, c});
    triangles.push_back({mid, b, c});
  }
  out.triangles = std::move(triangles);
  return out;
}

// The real projective plane on six vertices (the hemi-icosahedron): closed,
// manifold and one-sided. In space it intersects itself.
inline SurfaceMesh projective_plane() {
  SurfaceMesh m;
  m.vertices = {{0, 0, 1},        {1, 0, 0.1},        {0.3, 0.95, -0.2},
                {-0.8, 0.6, 0.3}, {-0.8, -0.6, -0.1}, {0.3, -0.95, 0.2}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 5}, {0, 5, 1},
                 {1, 2, 4}, {2, 3, 5}, {3, 4, 1}, {4, 5, 2}, {5, 1, 3}};
  return m;
}

// The same torus as a parametric exporter writes it: `around` x `across`
// quads of its u-v grid, each split along one diagonal, no jitter. Every quad
// is an isosceles trapezoid, so its four corners lie on one circle.
inline SurfaceMesh grid_torus(double R, double r, int around, int across) {
  SurfaceMesh m;
  for (int i = 0; i < around; ++i)
    for (int k = 0; k < across; ++k) {
      const double phi = 2 * M_PI * i / around, theta = 2 * M_PI * k / across;
      const double rho = R + r * std::cos(theta);
      m.vertices.push_back({rho * std::cos(phi), rho * std::sin(phi), r * std::sin(theta)});
    }
  const auto at = [&](int i, int k) { return (i % around) * across + (k % across); };
  for (int i = 0; i < around; ++i)
    for (int k = 0; k < across; ++k) {
      const int p = at(i, k), q = at(i + 1, k), s = at(i, k + 1), t = at(i + 1, k + 1);
      // (p, q, t) and (p, t, s) turn outward: d/dphi x d/dtheta points out.
      m.triangles.push_back({p, q, t});
      m.triangles.push_back({p, t, s});
    }
  return m;
}

// The unit icosphere: an icosahedron whose triangles are split in four
// `levels` times, the new vertices pushed out onto the sphere (20 · 4^levels
// triangles, all about one size: the automatic rule keeps it).
inline SurfaceMesh icosphere(int levels) {
  SurfaceMesh m;
  const double t = (1 + std::sqrt(5.0)) / 2;
  for (const Vec3& v : std::vector<Vec3>{{-1, t, 0},
                                         {1, t, 0},
                                         {-1, -t, 0},
                                         {1, -t, 0},
                                         {0, -1, t},
                                         {0, 1, t},
                                         {0, -1, -t},
                                         {0, 1, -t},
                                         {t, 0, -1},
                                         {t, 0, 1},
                                         {-t, 0, -1},
                                         {-t, 0, 1}})
    m.vertices.push_back(scale(v, 1 / std::sqrt(dot(v, v))));
  m.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                 {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                 {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                 {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<int, int>, int> middle;
    const auto mid = [&](int a, int b) {
      const auto [it, added] =
          middle.emplace(std::minmax(a, b), static_cast<int>(m.vertices.size()));
      if (added) {
        const Vec3 p = add(m.vertices[a], m.vertices[b]);
        m.vertices.push_back(scale(p, 1 / std::sqrt(dot(p, p))));
      }
      return it->second;
    };
    std::vector<Tri> finer;
    for (const Tri& f : m.triangles) {
      const int ab = mid(f[0], f[1]), bc = mid(f[1], f[2]), ca = mid(f[2], f[0]);
      finer.insert(finer.end(), {{f[0], ab, ca}, {f[1], bc, ab}, {f[2], ca, bc}, {ab, bc, ca}});
    }
    m.triangles = std::move(finer);
  }
  return m;
}

// Turned about its bounding-box centre by x, then y, then z degrees.
inline SurfaceMesh turned(SurfaceMesh m, double x, double y, double z) {
  Vec3 lo = m.vertices.front(), hi = lo;
  for (const Vec3& v : m.vertices)
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], v[k]), hi[k] = std::max(hi[k], v[k]);
  const Vec3 c = scale(add(lo, hi), 0.5);
  const double degrees[3] = {x, y, z};
  for (Vec3& v : m.vertices) {
    Vec3 p = sub(v, c);
    for (int axis = 0; axis < 3; ++axis) {
      const double a = degrees[axis] * std::acos(-1.0) / 180;
      const int i = (axis + 1) % 3, j = (axis + 2) % 3;
      const double pi = p[i], pj = p[j];
      p[i] = std::cos(a) * pi - std::sin(a) * pj;
      p[j] = std::sin(a) * pi + std::cos(a) * pj;
    }
    v = add(p, c);
  }
  return m;
}

}  // namespace hexsort::testing
