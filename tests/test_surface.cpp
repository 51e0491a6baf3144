// Stage 2 surface validation: every check on small surfaces built right here.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <map>
#include <numbers>
#include <string>
#include <utility>

#include "shapes.h"
#include "surface.h"
#include "text.h"

namespace hexsort {
namespace {

Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// Adds quad (a, b, c, d), given in cyclic order, as two triangles facing `outward`.
void add_quad(SurfaceMesh& m, int a, int b, int c, int d, const Vec3& outward) {
  const Vec3 n = cross(sub(m.vertices[b], m.vertices[a]), sub(m.vertices[c], m.vertices[a]));
  if (dot(n, outward) > 0) {
    m.triangles.push_back({a, b, c});
    m.triangles.push_back({a, c, d});
  } else {
    m.triangles.push_back({a, c, b});
    m.triangles.push_back({a, d, c});
  }
}

// Axis-aligned cube, outward-facing; vertex x + 2y + 4z is corner (x, y, z).
SurfaceMesh cube(const Vec3& lo = {0, 0, 0}, double size = 1.0) {
  SurfaceMesh m;
  for (int i = 0; i < 8; ++i) {
    m.vertices.push_back({lo[0] + size * (i & 1), lo[1] + size * ((i >> 1) & 1),
                          lo[2] + size * ((i >> 2) & 1)});
  }
  add_quad(m, 0, 2, 6, 4, {-1, 0, 0});
  add_quad(m, 1, 3, 7, 5, {1, 0, 0});
  add_quad(m, 0, 1, 5, 4, {0, -1, 0});
  add_quad(m, 2, 3, 7, 6, {0, 1, 0});
  add_quad(m, 0, 1, 3, 2, {0, 0, -1});
  add_quad(m, 4, 5, 7, 6, {0, 0, 1});
  return m;
}

// Unit sphere from an octahedron subdivided `levels` times: 8 * 4^levels triangles.
SurfaceMesh sphere(int levels, double radius = 1.0, const Vec3& centre = {0, 0, 0}) {
  SurfaceMesh m;
  m.vertices = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (int sx = 0; sx < 2; ++sx) {
    for (int sy = 0; sy < 2; ++sy) {
      for (int sz = 0; sz < 2; ++sz) {
        Tri t{sx, 2 + sy, 4 + sz};
        const Vec3& a = m.vertices[t[0]];
        const Vec3 n = cross(sub(m.vertices[t[1]], a), sub(m.vertices[t[2]], a));
        if (dot(n, a) < 0) std::swap(t[1], t[2]);
        m.triangles.push_back(t);
      }
    }
  }
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int u, int w) {
      const std::pair<int, int> key = std::minmax(u, w);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      const Vec3& p = m.vertices[u];
      const Vec3& q = m.vertices[w];
      Vec3 c{(p[0] + q[0]) / 2, (p[1] + q[1]) / 2, (p[2] + q[2]) / 2};
      const double len = std::sqrt(dot(c, c));
      for (double& x : c) x /= len;
      m.vertices.push_back(c);
      mid.emplace(key, static_cast<int>(m.vertices.size()) - 1);
      return static_cast<int>(m.vertices.size()) - 1;
    };
    std::vector<Tri> next;
    for (const Tri& t : m.triangles) {
      const int a = midpoint(t[0], t[1]);
      const int b = midpoint(t[1], t[2]);
      const int c = midpoint(t[2], t[0]);
      next.push_back({t[0], a, c});
      next.push_back({t[1], b, a});
      next.push_back({t[2], c, b});
      next.push_back({a, b, c});
    }
    m.triangles = std::move(next);
  }
  for (Vec3& v : m.vertices) {
    for (int d = 0; d < 3; ++d) v[d] = centre[d] + radius * v[d];
  }
  return m;
}

// Appends `b` to `a` as a separate set of vertices.
SurfaceMesh flipped(SurfaceMesh m) {
  for (Tri& t : m.triangles) std::swap(t[1], t[2]);
  return m;
}

// Tetrahedron with an outward-facing surface.
SurfaceMesh tetrahedron(const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec3& p3) {
  SurfaceMesh m;
  m.vertices = {p0, p1, p2, p3};
  const Tri faces[4] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  const bool positive = dot(sub(p1, p0), cross(sub(p2, p0), sub(p3, p0))) > 0;
  for (Tri t : faces) {
    if (!positive) std::swap(t[1], t[2]);
    m.triangles.push_back(t);
  }
  return m;
}

// Expects BadInput with a message containing every fragment.
void expect_bad_input(const Result<SurfaceMesh>& r, std::initializer_list<std::string> fragments) {
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kBadInput) << r.status().message();
  for (const std::string& f : fragments) {
    EXPECT_NE(r.status().message().find(f), std::string::npos)
        << "message \"" << r.status().message() << "\" lacks \"" << f << "\"";
  }
  EXPECT_EQ(r.status().message().find('\n'), std::string::npos);
}

TEST(SurfaceValid, CubePasses) {
  ValidateInfo info;
  const SurfaceMesh input = cube();
  auto r = validate_surface(input, {}, &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->triangles, input.triangles);
  EXPECT_FALSE(info.reoriented);
  EXPECT_EQ(info.shells, 1);
  EXPECT_EQ(info.cavities, 0);
  EXPECT_EQ(info.reversed_shells, 0);
  EXPECT_NEAR(info.volume, 1.0, 1e-12);
}

TEST(SurfaceValid, OctahedronPasses) {
  ValidateInfo info;
  auto r = validate_surface(sphere(0), {}, &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(info.shells, 1);
  EXPECT_NEAR(info.volume, 4.0 / 3.0, 1e-12);
}

TEST(SurfaceValid, HugeAndTinyCubesPass) {
  for (double s : {1e9, 1e-9}) {
    ValidateInfo info;
    auto r = validate_surface(cube({3 * s, -2 * s, s}, s), {}, &info);
    ASSERT_TRUE(r.ok()) << "scale " << s << ": " << r.status().message();
    EXPECT_NEAR(info.volume / (s * s * s), 1.0, 1e-9) << "scale " << s;
  }
}

TEST(SurfaceValid, TinyFineSphereHasNoFalseIntersection) {
  // Scale-free: a 1e-9 sphere with 2048 slim triangles, offset far from the origin.
  ValidateInfo info;
  auto r = validate_surface(sphere(4, 1e-9, {1e-6, 0, 0}), {}, &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_GT(info.volume, 0.0);
}

TEST(SurfaceValid, FineSphereHasNoFalseIntersection) {
  const SurfaceMesh s = sphere(5);  // 8192 triangles, every one touching its neighbours
  ASSERT_EQ(s.triangles.size(), 8192u);
  int a = -1;
  int b = -1;
  EXPECT_FALSE(find_self_intersection(s, &a, &b)) << a << " " << b;
  ValidateInfo info;
  auto r = validate_surface(s, {}, &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_NEAR(info.volume, 4.0 / 3.0 * std::numbers::pi, 0.01);
}

TEST(SurfaceErrors, Empty) {
  expect_bad_input(validate_surface(SurfaceMesh{}), {"surface has no triangles"});
}

TEST(SurfaceErrors, NanVertex) {
  SurfaceMesh m = cube();
  m.vertices[3][0] = std::numeric_limits<double>::quiet_NaN();
  expect_bad_input(validate_surface(m), {"vertex 3 has a non-finite coordinate (nan, 1, 0)"});
}

TEST(SurfaceErrors, InfiniteVertex) {
  SurfaceMesh m = cube();
  m.vertices[5][2] = std::numeric_limits<double>::infinity();
  expect_bad_input(validate_surface(m), {"vertex 5 has a non-finite coordinate (1, 0, inf)"});
}

TEST(SurfaceErrors, IndexOutOfRangeIsInternal) {
  SurfaceMesh m = cube();
  m.triangles[4][1] = 8;
  auto r = validate_surface(m);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kInternal);
  EXPECT_NE(r.status().message().find("triangle 4"), std::string::npos) << r.status().message();
  m.triangles[4][1] = -1;
  EXPECT_EQ(validate_surface(m).status().code(), ErrorCode::kInternal);
}

TEST(SurfaceErrors, RepeatedIndex) {
  SurfaceMesh m = cube();
  m.triangles[5] = {2, 7, 2};
  expect_bad_input(
      validate_surface(m),
      {"triangle 5 at about (0.333333, 1, 0.333333) is degenerate (repeated vertex 2)"});
}

// A part whose corners ran together in 32-bit coordinates says why.
TEST(SurfaceErrors, ADegenerateTriangleFarFromTheOriginSaysWhy) {
  SurfaceMesh m = cube({3e6, 0, 0}, 2.0);
  m.triangles[5] = {2, 7, 2};
  expect_bad_input(
      validate_surface(m),
      {"triangle 5 at about (3e+06, 2, 0.666667) is degenerate (repeated vertex 2); the part is "
       "3.46 "
       "across but 3e+06 from "
       "the origin, where 32-bit coordinates (binary STL, most PLY files) are 0.358 apart: "
       "export it nearer the origin or with 64-bit coordinates"});
  // Near the origin, or far but large enough for 32 bits, the triangle alone.
  const struct {
    Vec3 corner;
    double size;
    const char* message;
  } cases[] = {
      {{0, 0, 0},
       2.0,
       "triangle 5 at about (0.666667, 2, 0.666667) is degenerate (repeated vertex 2)"},
      {{3e6, 0, 0},
       1e4,
       "triangle 5 at about (3.00333e+06, 10000, 3333.33) is degenerate (repeated vertex 2)"},
  };
  for (const auto& c : cases) {
    SurfaceMesh near = cube(c.corner, c.size);
    near.triangles[5] = {2, 7, 2};
    const auto r = validate_surface(near);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().message(), c.message);
  }
}

TEST(SurfaceErrors, CollinearTriangle) {
  for (double s : {1.0, 1e9, 1e-9}) {
    SurfaceMesh m = cube({0, 0, 0}, s);
    // A sliver with its third corner on the edge between corners 0 and 1.
    m.vertices.push_back({s / 3, 0, 0});
    m.triangles.push_back({0, 8, 1});
    // Where it is: its centroid, (4s/9, 0, 0).
    expect_bad_input(validate_surface(m), {"triangle 12 at about (" + g_text(4 * s / 9) +
                                           ", 0, 0) is degenerate (zero area)"});
  }
}

TEST(SurfaceErrors, CoincidentCornersAreZeroArea) {
  SurfaceMesh m = cube();
  m.vertices.push_back(m.vertices[6]);
  m.triangles.push_back({6, 8, 1});
  expect_bad_input(
      validate_surface(m),
      {"triangle 12 at about (0.333333, 0.666667, 0.666667) is degenerate (zero area)"});
}

TEST(SurfaceErrors, DuplicateTriangle) {
  SurfaceMesh m = cube();
  Tri t = m.triangles[4];
  std::swap(t[0], t[2]);  // the same triangle, reversed
  m.triangles.push_back(t);
  expect_bad_input(validate_surface(m),
                   {"triangles 4 and 12 at about (0.666667, 0, 0.333333) are duplicates"});
}

TEST(SurfaceErrors, OpenSurface) {
  SurfaceMesh m = cube();
  m.triangles.pop_back();
  expect_bad_input(validate_surface(m),
                   {"open surface: edge (4, 6) from (0, 0, 1) to (0, 1, 1) belongs to only "
                    "triangle 1 (3 boundary edges in all, around 1 hole)"});
  // Two holes: the last triangle and one that shares no corner with it gone.
  SurfaceMesh two = cube();
  const Tri last = two.triangles.back();
  two.triangles.pop_back();
  const auto apart = std::find_if(two.triangles.begin(), two.triangles.end(), [&](const Tri& t) {
    return std::none_of(t.begin(), t.end(), [&](int v) {
      return std::find(last.begin(), last.end(), v) != last.end();
    });
  });
  ASSERT_NE(apart, two.triangles.end());
  two.triangles.erase(apart);
  expect_bad_input(validate_surface(two), {"(6 boundary edges in all, around 2 holes)"});
}

TEST(SurfaceErrors, NonManifoldEdgeWithMembrane) {
  // Two tetrahedra on the face (0, 1, 2), which stays inside as a membrane: its
  // three edges carry three triangles each; nothing is open.
  SurfaceMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, -1}};
  m.triangles = {{0, 1, 2}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}, {1, 0, 4}, {2, 1, 4}, {0, 2, 4}};
  expect_bad_input(
      validate_surface(m),
      {"non-manifold edge (0, 1) from (0, 0, 0) to (1, 0, 0) shared by 3 triangles (0, 1, 4)"});
}

TEST(SurfaceErrors, NonManifoldEdgeOfTwoCubes) {
  // Two cubes sharing only the edge between corners 3 and 7 of the first.
  SurfaceMesh m = cube();
  SurfaceMesh other = cube({1, 1, 0});
  append_surface(m, other);
  // Merge the second cube's corners 0 and 4 onto the first cube's 3 and 7.
  for (Tri& t : m.triangles) {
    for (int& v : t) {
      if (v == 8) v = 3;
      if (v == 12) v = 7;
    }
  }
  expect_bad_input(validate_surface(m),
                   {"non-manifold edge (3, 7) from (1, 1, 0) to (1, 1, 1) shared by 4 triangles"});
}

TEST(SurfaceErrors, NonManifoldVertex) {
  // Two tetrahedra pinched together at vertex 0.
  SurfaceMesh m = tetrahedron({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1});
  const SurfaceMesh other = tetrahedron({0, 0, 0}, {-1, 0, 0}, {0, -1, 0}, {0, 0, -1});
  append_surface(m, other);
  for (Tri& t : m.triangles) {
    for (int& v : t) {
      if (v == 4) v = 0;
    }
  }
  expect_bad_input(validate_surface(m),
                   {"non-manifold vertex 0 at (0, 0, 0): its triangles form 2 separate fans"});
}

TEST(SurfaceErrors, NonManifoldVertexOfTwoCubes) {
  SurfaceMesh m = cube();
  append_surface(m, cube({1, 1, 1}));
  for (Tri& t : m.triangles) {
    for (int& v : t) {
      if (v == 8) v = 7;  // the second cube's corner 0 is the first's corner 7
    }
  }
  expect_bad_input(validate_surface(m), {"non-manifold vertex 7 at (1, 1, 1)", "2 separate fans"});
}

// Exporters that orient each CAD face by its own parameters leave triangles
// that cross an edge the way their neighbour does: they are turned to agree
// with the rest of their shell (the smaller side), whichever side is larger.
TEST(SurfaceOrientation, TrianglesThatDisagreeWithTheirShellAreTurned) {
  const SurfaceMesh good = cube();
  SurfaceMesh one = good;
  std::swap(one.triangles[3][1], one.triangles[3][2]);
  ValidateInfo info;
  Result<SurfaceMesh> r = validate_surface(one, {}, &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(info.turned_triangles, 1);
  EXPECT_FALSE(info.reoriented);
  EXPECT_EQ(r->triangles, good.triangles);

  // Eight of the twelve the wrong way: the four others are turned, and then
  // the whole shell by its volume, which gives the cube back.
  SurfaceMesh most = good;
  for (int t = 0; t < 8; ++t) std::swap(most.triangles[t][1], most.triangles[t][2]);
  r = validate_surface(most, {}, &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(info.turned_triangles, 4);
  EXPECT_TRUE(info.reoriented);
  EXPECT_EQ(r->triangles, good.triangles);
  EXPECT_NEAR(info.volume, 1.0, 1e-12);

  // Two shells: each is walked on its own.
  SurfaceMesh two = good;
  append_surface(two, cube({3, 0, 0}));
  std::swap(two.triangles[14][1], two.triangles[14][2]);
  r = validate_surface(two, {}, &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(info.turned_triangles, 1);
  EXPECT_EQ(info.shells, 2);
}

// The real projective plane on six vertices: closed, manifold, and one-sided,
// so no orientation agrees across every edge (in space it would intersect
// itself; the orientation is checked first).
TEST(SurfaceErrors, AOneSidedSurfaceIsRefused) {
  const SurfaceMesh m = testing::projective_plane();
  expect_bad_input(validate_surface(m),
                   {"shell 0 (from triangle 0) is one-sided (not orientable): triangles ",
                    " cannot both face out across edge ("});
}

TEST(SurfaceErrors, FlatShellHasNoVolume) {
  // A closed "pillow" squashed flat: manifold and consistent, but with no inside.
  SurfaceMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.5, 0}, {0.5, 0.5, 0}};
  m.triangles = {{0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4},
                 {1, 0, 5}, {2, 1, 5}, {3, 2, 5}, {0, 3, 5}};
  expect_bad_input(validate_surface(m), {"shell 0", "encloses no volume"});
}

TEST(SurfaceOrientation, GlobalFlipIsReversed) {
  ValidateInfo info;
  auto r = validate_surface(flipped(cube()), {}, &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(info.reoriented);
  EXPECT_EQ(info.reversed_shells, 1);
  EXPECT_NEAR(info.volume, 1.0, 1e-12);
  EXPECT_EQ(r->triangles, cube().triangles);
  // And it is now valid as is.
  ValidateInfo again;
  ASSERT_TRUE(validate_surface(*r, {}, &again).ok());
  EXPECT_FALSE(again.reoriented);
}

TEST(SurfaceOrientation, CavityIsAccepted) {
  SurfaceMesh m = cube({0, 0, 0}, 3);
  append_surface(m, flipped(cube({1, 1, 1}, 1)));
  ValidateInfo info;
  auto r = validate_surface(m, {}, &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(info.shells, 2);
  EXPECT_EQ(info.cavities, 1);
  EXPECT_FALSE(info.reoriented);
  EXPECT_NEAR(info.volume, 26.0, 1e-9);
  EXPECT_EQ(r->triangles, m.triangles);
}

TEST(SurfaceOrientation, OutwardInnerShellBecomesCavity) {
  // Nesting decides: a shell inside another is a void, whichever way it faced.
  SurfaceMesh m = cube({0, 0, 0}, 3);
  append_surface(m, cube({1, 1, 1}, 1));
  ValidateInfo info;
  auto r = validate_surface(m, {}, &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(info.cavities, 1);
  EXPECT_EQ(info.reversed_shells, 1);
  EXPECT_TRUE(info.reoriented);
  EXPECT_NEAR(info.volume, 26.0, 1e-9);
}

TEST(SurfaceOrientation, FlippedSolidWithCavityIsReversed) {
  SurfaceMesh m = cube({0, 0, 0}, 3);
  append_surface(m, flipped(cube({1, 1, 1}, 1)));
  ValidateInfo info;
  auto r = validate_surface(flipped(m), {}, &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(info.reversed_shells, 2);
  EXPECT_TRUE(info.reoriented);
  EXPECT_NEAR(info.volume, 26.0, 1e-9);
  EXPECT_EQ(r->triangles, m.triangles);
}

TEST(SurfaceOrientation, IslandInsideCavityIsSolid) {
  SurfaceMesh m = cube({0, 0, 0}, 5);
  append_surface(m, flipped(cube({1, 1, 1}, 3)));
  append_surface(m, cube({2, 2, 2}, 1));
  ValidateInfo info;
  auto r = validate_surface(m, {}, &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(info.shells, 3);
  EXPECT_EQ(info.cavities, 1);
  EXPECT_EQ(info.reversed_shells, 0);
  EXPECT_NEAR(info.volume, 125.0 - 27.0 + 1.0, 1e-9);
}

TEST(SurfaceOrientation, TwoDisjointCubes) {
  SurfaceMesh m = cube();
  append_surface(m, cube({2, 0, 0}, 1));
  ValidateInfo info;
  auto r = validate_surface(m, {}, &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(info.shells, 2);
  EXPECT_EQ(info.cavities, 0);
  EXPECT_FALSE(info.reoriented);
  EXPECT_NEAR(info.volume, 2.0, 1e-12);
}

TEST(SurfaceOrientation, DisjointInwardCubeIsReversed) {
  SurfaceMesh m = cube();
  append_surface(m, flipped(cube({2, 0, 0}, 1)));
  ValidateInfo info;
  auto r = validate_surface(m, {}, &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(info.shells, 2);
  EXPECT_EQ(info.reversed_shells, 1);
  EXPECT_TRUE(info.reoriented);
  EXPECT_NEAR(info.volume, 2.0, 1e-12);
  SurfaceMesh expected = cube();
  append_surface(expected, cube({2, 0, 0}, 1));
  EXPECT_EQ(r->triangles, expected.triangles);
}

// The lexicographically smallest intersecting pair, by testing every pair alone.
std::pair<int, int> brute_force_first_pair(const SurfaceMesh& m) {
  for (int i = 0; i < static_cast<int>(m.triangles.size()); ++i) {
    for (int j = i + 1; j < static_cast<int>(m.triangles.size()); ++j) {
      SurfaceMesh two{m.vertices, {m.triangles[i], m.triangles[j]}};
      if (find_self_intersection(two, nullptr, nullptr)) return {i, j};
    }
  }
  return {-1, -1};
}

TEST(SurfaceSelfIntersection, InterpenetratingCubes) {
  SurfaceMesh m = cube();
  append_surface(m, cube({0.5, 0.25, 0.4}, 1));
  const auto [i, j] = brute_force_first_pair(m);
  ASSERT_GE(i, 0);
  const std::string expected = "self-intersecting surface: triangles " + std::to_string(i) +
                               " and " + std::to_string(j) + " intersect";
  expect_bad_input(validate_surface(m), {expected});
  int a = -1;
  int b = -1;
  EXPECT_TRUE(find_self_intersection(m, &a, &b));
  EXPECT_EQ(std::make_pair(a, b), std::make_pair(i, j));
  // The check can be switched off.
  EXPECT_TRUE(validate_surface(m, {.check_self_intersections = false}).ok());
}

// Whether p lies on triangle t of m, within `tol` (relative to the triangle).
bool on_triangle(const SurfaceMesh& m, int t, const Vec3& p, double tol = 1e-9) {
  const Tri& tri = m.triangles[static_cast<std::size_t>(t)];
  const Vec3 a = m.vertices[static_cast<std::size_t>(tri[0])];
  const Vec3 u = sub(m.vertices[static_cast<std::size_t>(tri[1])], a);
  const Vec3 v = sub(m.vertices[static_cast<std::size_t>(tri[2])], a);
  const Vec3 w = sub(p, a);
  const Vec3 n = cross(u, v);
  const double area2 = std::sqrt(dot(n, n));
  if (std::abs(dot(w, n)) / area2 > tol * std::sqrt(area2)) return false;  // off the plane
  // Barycentric coordinates in the plane.
  const double beta = dot(cross(w, v), n) / (area2 * area2);
  const double gamma = dot(cross(u, w), n) / (area2 * area2);
  return beta >= -tol && gamma >= -tol && beta + gamma <= 1 + tol;
}

// The message says where the two triangles meet, and when they belong to two
// shells, that two bodies meet (an assembly exported as one surface).
TEST(SurfaceSelfIntersection, TheMessageSaysWhereAndOnWhichShells) {
  SurfaceMesh m = cube();
  append_surface(m, cube({0.5, 0.25, 0.4}, 1));
  const auto [i, j] = brute_force_first_pair(m);
  ASSERT_GE(i, 0);
  const Vec3 p = self_intersection_point(m, i, j);
  EXPECT_TRUE(on_triangle(m, i, p)) << p[0] << " " << p[1] << " " << p[2];
  EXPECT_TRUE(on_triangle(m, j, p)) << p[0] << " " << p[1] << " " << p[2];
  const Status status = validate_surface(m).status();
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find(" intersect at about ("), std::string::npos) << status.message();
  EXPECT_NE(status.message().find(
                "; they are on different shells (0 and 1): two bodies touch or overlap"),
            std::string::npos)
      << status.message();

  // One shell folded through itself: a point on both, and no word of shells.
  SurfaceMesh folded = cube();
  folded.vertices[7] = {0.3, 0.6, -0.5};
  const auto [k, l] = brute_force_first_pair(folded);
  ASSERT_GE(k, 0);
  const Vec3 q = self_intersection_point(folded, k, l);
  EXPECT_TRUE(on_triangle(folded, k, q));
  EXPECT_TRUE(on_triangle(folded, l, q));
  const Status one = validate_surface(folded).status();
  ASSERT_FALSE(one.ok());
  EXPECT_EQ(one.message().find("shells"), std::string::npos) << one.message();
}

// Two triangles that share a vertex meet beyond it, and two coplanar ones on
// a shared edge overlap off that edge: the point shown is there, not at what
// they share.
TEST(SurfaceSelfIntersection, ThePointShownIsBeyondWhatTheTrianglesShare) {
  SurfaceMesh m;
  // Triangle 0 in z = 0; triangle 1 shares vertex 0 and dips through it.
  m.vertices = {{0, 0, 0}, {3, 0, 0}, {0, 3, 0}, {1, 1, -1}, {1, 1, 1}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}, {0, 3, 4}};
  const Vec3 p = self_intersection_point(m, 0, 1);
  EXPECT_TRUE(on_triangle(m, 0, p));
  EXPECT_TRUE(on_triangle(m, 1, p));
  EXPECT_GT(std::sqrt(dot(p, p)), 0.1) << p[0] << " " << p[1] << " " << p[2];
  // Coplanar on edge 0-1, the second folded back over the first.
  m.triangles = {{0, 1, 2}, {1, 0, 6}};
  const Vec3 q = self_intersection_point(m, 0, 1);
  EXPECT_TRUE(on_triangle(m, 0, q));
  EXPECT_TRUE(on_triangle(m, 1, q));
  EXPECT_GT(q[1], 0.1) << q[0] << " " << q[1] << " " << q[2];
}

TEST(SurfaceSelfIntersection, VertexPushedThroughOppositeFace) {
  SurfaceMesh m = cube();
  m.vertices[7] = {0.3, 0.6, -0.5};  // corner (1, 1, 1) poked out through z = 0
  const auto [i, j] = brute_force_first_pair(m);
  ASSERT_GE(i, 0);
  expect_bad_input(validate_surface(m), {"self-intersecting surface: triangles " +
                                         std::to_string(i) + " and " + std::to_string(j)});
  // Among the pairs with a given triangle: found from either of the two, not
  // from a triangle that meets none.
  int a = -1, b = -1;
  EXPECT_TRUE(find_self_intersection(m, std::vector<int>{j}, &a, &b));
  EXPECT_EQ(std::make_pair(a, b), std::make_pair(i, j));
  EXPECT_TRUE(find_self_intersection(m, std::vector<int>{i}, nullptr, nullptr));
  for (int t = 0; t < static_cast<int>(m.triangles.size()); ++t) {
    if (t == i || t == j) continue;
    int x = -1, y = -1;
    if (!find_self_intersection(m, std::vector<int>{t}, &x, &y)) continue;
    EXPECT_TRUE(x == t || y == t);  // whatever it finds involves t
  }
  EXPECT_FALSE(find_self_intersection(m, std::vector<int>{}, nullptr, nullptr));
}

TEST(SurfaceSelfIntersection, SharedEdgeCases) {
  SurfaceMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0.2, 0.5, 0}, {0, 0, 1}};
  m.triangles = {{0, 1, 2}, {1, 0, 3}};  // coplanar, opposite sides of the edge
  EXPECT_FALSE(find_self_intersection(m, nullptr, nullptr));
  m.triangles = {{0, 1, 2}, {1, 0, 5}};  // at a right angle
  EXPECT_FALSE(find_self_intersection(m, nullptr, nullptr));
  m.triangles = {{0, 1, 2}, {1, 0, 4}};  // folded flat onto each other
  EXPECT_TRUE(find_self_intersection(m, nullptr, nullptr));
}

TEST(SurfaceSelfIntersection, SharedVertexCases) {
  SurfaceMesh m;
  m.vertices = {{0, 0, 0},  {1, 0, 0},    {0, 1, 0},   {-1, 0, 0}, {0, -1, 0},
                {1, 1, 0},  {1, 0.2, 0},  {2, 0, 0},   {0.2, 0.2, -1}, {0.2, 0.2, 1},
                {-1, 1, 0}, {0, 0, 1},   {1, -1, 0}};
  m.triangles = {{0, 1, 2}, {0, 3, 4}};  // coplanar, opposite quadrants
  EXPECT_FALSE(find_self_intersection(m, nullptr, nullptr));
  m.triangles = {{0, 1, 2}, {0, 5, 6}};  // coplanar, the second inside the first's angle
  EXPECT_TRUE(find_self_intersection(m, nullptr, nullptr));
  m.triangles = {{0, 1, 2}, {0, 7, 12}};  // coplanar, apart but for edges 0-1 and 0-7 overlapping
  EXPECT_TRUE(find_self_intersection(m, nullptr, nullptr));
  m.triangles = {{0, 1, 2}, {0, 8, 9}};  // far edge 8-9 pierces the first triangle
  EXPECT_TRUE(find_self_intersection(m, nullptr, nullptr));
  m.triangles = {{0, 1, 2}, {0, 3, 11}};  // a fan neighbour at an angle
  EXPECT_FALSE(find_self_intersection(m, nullptr, nullptr));
}

TEST(SurfaceSelfIntersection, TouchingWithoutSharedIndexCounts) {
  // A vertex of one triangle resting on the other is contact, hence a defect.
  SurfaceMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.2, 0.2, 0}, {0.2, 0.2, 1}, {1, 1, 1}};
  m.triangles = {{0, 1, 2}, {3, 4, 5}};
  EXPECT_TRUE(find_self_intersection(m, nullptr, nullptr));
  m.vertices[3][2] = 1e-300;  // lifted by the smallest amount: apart
  EXPECT_FALSE(find_self_intersection(m, nullptr, nullptr));
}

// The search among some triangles (a grid of cubes around them) finds the
// smallest intersecting pair with one of them, as testing each of them
// against every triangle does: small cubes poked through a sphere, a large
// triangle through all of it (more cubes than the triangles searched among),
// and subsets spread over the whole surface, near each other or far apart.
TEST(SurfaceSelfIntersection, SearchAmongSomeMatchesEveryPairWithThem) {
  SurfaceMesh m = sphere(3);
  append_surface(m, cube({0.9, -0.05, -0.05}, 0.2));
  append_surface(m, cube({-0.1, 0.92, 0.0}, 0.15));
  const int n = static_cast<int>(m.vertices.size());
  for (const Vec3& p : {Vec3{-2, -2, 0.3}, Vec3{2, -1.5, 0.31}, Vec3{0, 2, 0.29}})
    m.vertices.push_back(p);
  m.triangles.push_back({n, n + 1, n + 2});
  const int nt = static_cast<int>(m.triangles.size());
  const auto brute_force_among = [&](const std::vector<int>& among) {
    std::pair<int, int> best{-1, -1};
    for (int s : among)
      for (int t = 0; t < nt; ++t) {
        if (s == t) continue;
        const std::pair<int, int> pair = std::minmax(s, t);
        if (best.first >= 0 && pair >= best) continue;
        SurfaceMesh two{m.vertices, {m.triangles[pair.first], m.triangles[pair.second]}};
        if (find_self_intersection(two, nullptr, nullptr)) best = pair;
      }
    return best;
  };
  testing::Picks picks(99);
  const auto next = [&](int k) { return picks.below(k); };
  int found = 0, none = 0;
  for (int trial = 0; trial < 60; ++trial) {
    std::vector<int> among;
    const int size = 1 + next(trial < 30 ? 4 : 40);
    for (int i = 0; i < size; ++i) among.push_back(next(nt));
    if (trial % 10 == 0) among.push_back(nt - 1);  // the large triangle
    const std::pair<int, int> expected = brute_force_among(among);
    int a = -1, b = -1;
    const bool got = find_self_intersection(m, among, &a, &b);
    EXPECT_EQ(got, expected.first >= 0) << "trial " << trial;
    if (got) {
      EXPECT_EQ(std::make_pair(a, b), expected) << "trial " << trial;
    }
    (got ? found : none)++;
  }
  EXPECT_GT(found, 5);  // both outcomes were tested
  EXPECT_GT(none, 5);
}

// From 20,000 triangles the whole-surface search splits the boxes in two
// halves by x, one thread each (the pairs across go to the second). Cubes
// poked through a sphere of 32,768 triangles in either half, across the
// split, and all at once: the answer is the one the single-threaded search
// gives, and a sphere alone has none.
TEST(SurfaceSelfIntersection, TwoThreadSearchGivesTheSmallestPair) {
  const SurfaceMesh ball = sphere(6);
  ASSERT_EQ(ball.triangles.size(), 32768u);
  EXPECT_FALSE(find_self_intersection(ball, nullptr, nullptr));
  const std::vector<Vec3> pokes = {{-1.0, -0.05, -0.05}, {0.95, 0.1, -0.05}, {-0.05, 0.98, 0.1}};
  for (unsigned which = 1; which < 8; ++which) {
    SurfaceMesh m = ball;
    for (std::size_t k = 0; k < pokes.size(); ++k)
      if (which & (1u << k)) append_surface(m, cube(pokes[k], 0.1));
    // Among all triangles: two threads as well. Among the cubes' alone: the
    // boxes near them only, one thread, the reference (every pair that
    // intersects has a cube triangle).
    std::vector<int> all(m.triangles.size()), cubes;
    for (std::size_t t = 0; t < all.size(); ++t) all[t] = static_cast<int>(t);
    for (std::size_t t = ball.triangles.size(); t < all.size(); ++t) cubes.push_back(all[t]);
    int a = -1, b = -1, x = -1, y = -1, u = -1, w = -1;
    ASSERT_TRUE(find_self_intersection(m, &a, &b)) << which;
    ASSERT_TRUE(find_self_intersection(m, all, &x, &y)) << which;
    ASSERT_TRUE(find_self_intersection(m, cubes, &u, &w)) << which;
    EXPECT_EQ(std::make_pair(a, b), std::make_pair(u, w)) << which;
    EXPECT_EQ(std::make_pair(x, y), std::make_pair(u, w)) << which;
    EXPECT_LT(a, 32768) << which;  // a sphere triangle meets a cube's
    EXPECT_GE(b, 32768) << which;
  }
  // Two triangles inside the ball, one in the plane x = -0.01 (the lower
  // half), the other from x = -0.02 to 0.05 (the upper one) through it: the
  // one pair is found only by the search across.
  SurfaceMesh m = ball;
  const int n = static_cast<int>(m.vertices.size());
  for (const Vec3& p : {Vec3{-0.01, -0.1, -0.1}, Vec3{-0.01, 0.1, -0.1}, Vec3{-0.01, 0, 0.1},
                        Vec3{-0.02, 0, 0}, Vec3{0.05, 0.01, 0}, Vec3{0.05, -0.01, 0.01}})
    m.vertices.push_back(p);
  m.triangles.push_back({n, n + 1, n + 2});
  m.triangles.push_back({n + 3, n + 4, n + 5});
  int a = -1, b = -1;
  EXPECT_TRUE(find_self_intersection(m, &a, &b));
  EXPECT_EQ(std::make_pair(a, b), std::make_pair(32768, 32769));
  std::vector<int> all(m.triangles.size());
  for (std::size_t t = 0; t < all.size(); ++t) all[t] = static_cast<int>(t);
  a = b = -1;
  EXPECT_TRUE(find_self_intersection(m, all, &a, &b));
  EXPECT_EQ(std::make_pair(a, b), std::make_pair(32768, 32769));
}

TEST(SurfacePerformance, HundredThousandTriangles) {
  const SurfaceMesh s = sphere(7);  // 131072 triangles
  ASSERT_EQ(s.triangles.size(), 131072u);
  const auto start = std::chrono::steady_clock::now();
  ValidateInfo info;
  auto r = validate_surface(s, {}, &info);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(r.ok()) << r.status().message();
  RecordProperty("validate_seconds", std::to_string(seconds));
  std::printf("validate_surface on %zu triangles: %.3f s\n", s.triangles.size(), seconds);
  EXPECT_LT(seconds, 10.0);  // generous for sanitizer and loaded machines; ~0.x s in Release
}

}  // namespace
}  // namespace hexsort
