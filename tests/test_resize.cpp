// Stage 2 re-sizing: the automatic rule, protected features, projection onto
// the input, validity and determinism of the output, the pipeline's prepare stage.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "feature_edges.h"
#include "geometry.h"
#include "io.h"
#include "long_edges.h"
#include "pipeline.h"
#include "repair.h"
#include "report.h"
#include "resize.h"
#include "shapes.h"
#include "surface.h"

namespace hexsort {
namespace {

using testing::coarse_box;

// A closed cylinder (radius r, height h, n sides) faceted the way a careless
// exporter does it: one ring at each end, side quads split into two slivers,
// caps as fans around their centre.
SurfaceMesh sliver_cylinder(double r, double h, int n) {
  SurfaceMesh m;
  for (int z = 0; z < 2; ++z)
    for (int i = 0; i < n; ++i) {
      const double t = 2 * std::numbers::pi * i / n;
      m.vertices.push_back({r * std::cos(t), r * std::sin(t), z * h});
    }
  m.vertices.push_back({0, 0, 0});
  m.vertices.push_back({0, 0, h});
  const int bottom = 2 * n, top = 2 * n + 1;
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    const double t = 2 * std::numbers::pi * (i + 0.5) / n;
    const Vec3 out{std::cos(t), std::sin(t), 0};
    testing::add_oriented(m, i, j, n + j, out);
    testing::add_oriented(m, i, n + j, n + i, out);
    testing::add_oriented(m, bottom, j, i, {0, 0, -1});
    testing::add_oriented(m, top, n + i, n + j, {0, 0, 1});
  }
  return m;
}

double signed_volume(const SurfaceMesh& m) {
  double v = 0;
  for (const Tri& t : m.triangles) {
    const Vec3 &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
    v += a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
         a[2] * (b[0] * c[1] - b[1] * c[0]);
  }
  return v / 6;
}

// Distance from p to the surface of the box [0, l]: p must lie in the box.
double box_distance(const Vec3& p, const Vec3& l) {
  double inside = 0;
  double to_face = 1e300;
  for (std::size_t d = 0; d < 3; ++d) {
    inside = std::max({inside, -p[d], p[d] - l[d]});
    to_face = std::min({to_face, std::abs(p[d]), std::abs(l[d] - p[d])});
  }
  return inside > 0 ? inside : to_face;
}

bool same_bytes(const SurfaceMesh& a, const SurfaceMesh& b) {
  return a.vertices.size() == b.vertices.size() && a.triangles.size() == b.triangles.size() &&
         std::memcmp(a.vertices.data(), b.vertices.data(), a.vertices.size() * sizeof(Vec3)) == 0 &&
         std::memcmp(a.triangles.data(), b.triangles.data(), a.triangles.size() * sizeof(Tri)) == 0;
}

ResizeOptions forced(double size) {
  ResizeOptions o;
  o.force = true;
  o.target_size = size;
  return o;
}

TEST(ResizeBox, CoarseBoxAtSizeOneKeepsCornersAndEdgesExact) {
  const Vec3 l{4, 3, 2};
  const SurfaceMesh in = coarse_box(l[0], l[1], l[2]);
  ResizeInfo info;
  Result<SurfaceMesh> r = resize_surface(in, forced(1.0), &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const SurfaceMesh& out = *r;
  EXPECT_TRUE(info.resized);
  EXPECT_EQ(info.reason, "forced");
  EXPECT_EQ(info.target_size, 1.0);
  EXPECT_EQ(info.input_triangles, 12u);
  EXPECT_EQ(info.output_triangles, out.triangles.size());
  EXPECT_EQ(info.output_vertices, out.vertices.size());
  EXPECT_EQ(info.feature_edges, 12);
  EXPECT_EQ(info.corners, 8);
  // About area / (0.433 h^2) = 52 / 0.433 = 120 triangles.
  EXPECT_GT(out.triangles.size(), 60u);
  EXPECT_LT(out.triangles.size(), 300u);

  // Closed, manifold, oriented as the input, no degenerate triangle.
  ValidateInfo vi;
  Result<SurfaceMesh> valid = validate_surface(out, {}, &vi);
  ASSERT_TRUE(valid.ok()) << valid.status().message();
  EXPECT_FALSE(vi.reoriented);
  EXPECT_NEAR(signed_volume(out), 24.0, 1e-9);

  // The eight corners are still vertices, bit for bit.
  for (const Vec3& c : in.vertices)
    EXPECT_NE(std::find(out.vertices.begin(), out.vertices.end(), c), out.vertices.end());
  // Every vertex lies on the input surface.
  const double diag = std::sqrt(4 * 4 + 3 * 3 + 2 * 2);
  for (const Vec3& p : out.vertices) EXPECT_LE(box_distance(p, l), 1e-9 * diag);
  // The features are the twelve box edges cut into straight pieces of at most
  // 4/3: every piece lies on a box edge and together they cover them.
  const FeatureEdges f = find_feature_edges(out);
  EXPECT_EQ(static_cast<int>(f.edges.size()), info.output_feature_edges);
  EXPECT_EQ(f.num_concave(), 0);
  EXPECT_EQ(f.num_corners(), 8);
  double length = 0;
  for (const auto& [a, b] : f.edges) {
    const Vec3 &p = out.vertices[a], &q = out.vertices[b];
    int fixed = 0;
    for (std::size_t d = 0; d < 3; ++d)
      fixed += p[d] == q[d] && (p[d] == 0.0 || p[d] == l[d]);
    EXPECT_EQ(fixed, 2) << a << " " << b;
    const double e = std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                               (p[2] - q[2]) * (p[2] - q[2]));
    EXPECT_LE(e, 4.0 / 3.0 + 1e-12);
    length += e;
  }
  EXPECT_NEAR(length, 4 * (4 + 3 + 2), 1e-9);
  EXPECT_LE(info.hausdorff, 1e-12);
  EXPECT_GE(info.seconds, 0.0);
}

double smallest_angle_degrees(const SurfaceMesh& m) {
  double smallest = 180;
  for (const Tri& t : m.triangles)
    for (std::size_t i = 0; i < 3; ++i) {
      const Vec3& a = m.vertices[t[i]];
      const Vec3 u = sub(m.vertices[t[(i + 1) % 3]], a), v = sub(m.vertices[t[(i + 2) % 3]], a);
      const Vec3 x = cross(u, v);
      smallest =
          std::min(smallest, std::atan2(std::sqrt(dot(x, x)), dot(u, v)) * 180 / std::numbers::pi);
    }
  return smallest;
}

TEST(LongEdges, BisectionKeepsTheBoxAndItsFeatureLines) {
  const Vec3 l{4, 3, 2};
  const SurfaceMesh in = coarse_box(l[0], l[1], l[2]);
  SurfaceMesh out = in;
  FeatureEdges f = find_feature_edges(out);
  const double before = smallest_angle_degrees(in);
  const int splits = bisect_long_edges(out, f, 1.0);
  EXPECT_GT(splits, 0);
  EXPECT_EQ(out.vertices.size(), in.vertices.size() + static_cast<std::size_t>(splits));
  EXPECT_EQ(out.triangles.size(), in.triangles.size() + 2 * static_cast<std::size_t>(splits));
  EXPECT_LE(longest_edge(out), 1.0);
  // Longest-edge bisection: no angle below half the smallest one of the input.
  EXPECT_GE(smallest_angle_degrees(out), before / 2);
  // The same solid, closed, manifold, oriented as before; the old vertices kept.
  ValidateInfo vi;
  Result<SurfaceMesh> valid = validate_surface(out, {}, &vi);
  ASSERT_TRUE(valid.ok()) << valid.status().message();
  EXPECT_FALSE(vi.reoriented);
  EXPECT_NEAR(signed_volume(out), 24.0, 1e-9);
  for (std::size_t v = 0; v < in.vertices.size(); ++v) EXPECT_EQ(out.vertices[v], in.vertices[v]);
  for (const Vec3& p : out.vertices) EXPECT_LE(box_distance(p, l), 1e-12);
  // The feature lines split with their edges are those found on the result.
  const FeatureEdges found = find_feature_edges(out);
  EXPECT_EQ(f.edges, found.edges);
  EXPECT_EQ(f.convex, found.convex);
  EXPECT_EQ(f.degree, found.degree);
  EXPECT_EQ(f.feature_vertex, found.feature_vertex);
  EXPECT_EQ(f.corner, found.corner);
  EXPECT_EQ(f.angle.size(), f.edges.size());
  // Nothing to split: nothing changes.
  SurfaceMesh again = out;
  FeatureEdges g = f;
  EXPECT_EQ(bisect_long_edges(again, g, 1.0), 0);
  EXPECT_TRUE(same_bytes(again, out));
  EXPECT_EQ(g.edges, f.edges);
}

TEST(LongEdges, BisectionIsDeterministic) {
  const SurfaceMesh in = coarse_box(7, 1, 1);
  SurfaceMesh a = in, b = in;
  FeatureEdges fa = find_feature_edges(a), fb = find_feature_edges(b);
  EXPECT_EQ(bisect_long_edges(a, fa, 0.3), bisect_long_edges(b, fb, 0.3));
  EXPECT_TRUE(same_bytes(a, b));
  EXPECT_EQ(fa.edges, fb.edges);
}

// A needle box of 12 triangles (100 x 1 x 1) at size 1: CGAL's own splitting
// fanned its long faces into needles and split those again (2,268 triangles,
// 3.5 s, 126 MB; 1000 long: every gigabyte of the machine). Bisected first,
// it gets about the isotropic count of triangles.
TEST(LongEdges, ANeedleBoxIsReMeshedAtAboutTheIsotropicCount) {
  const Vec3 l{100, 1, 1};
  const SurfaceMesh in = coarse_box(l[0], l[1], l[2]);
  ResizeInfo info;
  Result<SurfaceMesh> r = resize_surface(in, forced(1.0), &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const double isotropic = (4 * 100 + 2) / (0.4330127018922193 * 1.0 * 1.0);
  EXPECT_GT(static_cast<double>(r->triangles.size()), 0.6 * isotropic);
  EXPECT_LT(static_cast<double>(r->triangles.size()), 1.6 * isotropic);
  EXPECT_NEAR(signed_volume(*r), 100.0, 1e-9);
  for (const Vec3& p : r->vertices) EXPECT_LE(box_distance(p, l), 1e-9);
  // The twelve box edges are still feature lines, whole.
  const FeatureEdges f = find_feature_edges(*r);
  double length = 0;
  for (const auto& [a, b] : f.edges) {
    const Vec3 d = sub(r->vertices[a], r->vertices[b]);
    length += std::sqrt(dot(d, d));
  }
  EXPECT_NEAR(length, 4 * (100 + 1 + 1), 1e-9);
  EXPECT_EQ(f.num_corners(), 8);
}

TEST(ResizeRule, DoesNotFireOnASingleTet) {
  SurfaceMesh tet;
  tet.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  tet.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  EXPECT_FALSE(decide_resize(measure_sizing(tet), {}).resize);
  EXPECT_FALSE(decide_resize(measure_sizing(coarse_box(4, 3, 2)), {}).resize);
}

TEST(ResizeRule, DoesNotFireOnTheTestShapes) {
  const std::vector<SurfaceMesh> shapes = {
      testing::box_surface(10, 8, 6, 2.0),      testing::box_surface(100, 60, 40, 2.0),
      testing::box_surface(30, 20, 10, 2.0),    testing::box_surface(10, 10, 10, 2.5),
      testing::box_surface(10, 10, 10, 5.0),    testing::tube_surface(15, 25, 60, 1.5),
      testing::tube_surface(15, 25, 60, 3.0),   testing::tube_surface(15, 25, 60, 1.0)};
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    const ResizeDecision d = decide_resize(measure_sizing(shapes[i]), {});
    EXPECT_FALSE(d.resize) << "shape " << i << ": " << d.reason;
    ResizeInfo info;
    Result<SurfaceMesh> r = resize_surface(shapes[i], {}, &info);
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_FALSE(info.resized);
    EXPECT_EQ(info.reason, "not needed");
    EXPECT_TRUE(same_bytes(*r, shapes[i])) << "shape " << i;
  }
}

// A torus exported as its u-v grid: every quad a tie of the Delaunay mesh.
// As given it sorted with captive patches and tiny prisms (16 degeneracies
// that stop the method, 10 s, six stretches); re-meshed, clean in 0.7 s.
TEST(ResizeRule, AGridOnACurvedFaceIsReMeshed) {
  const SurfaceMesh grid = testing::grid_torus(3, 1, 72, 36);
  ValidateInfo vi;
  ASSERT_TRUE(validate_surface(grid, {}, &vi).ok());
  EXPECT_FALSE(vi.reoriented);
  const SizingStats stats = measure_sizing(grid);
  EXPECT_GT(stats.cocircular_share, 0.3);  // the diagonals: a third of the edges
  const ResizeDecision d = decide_resize(stats, {});
  EXPECT_TRUE(d.resize);
  EXPECT_EQ(d.reason.rfind("a grid on curved faces (", 0), 0u) << d.reason;
  // Ties on planar faces and a torus of jittered vertices are no such grid.
  EXPECT_EQ(measure_sizing(testing::box_surface(10, 8, 6, 2.0)).cocircular_share, 0.0);
  EXPECT_LT(measure_sizing(testing::torus_surface(3, 1, 0.25)).cocircular_share, 0.01);

  PipelineOptions o;
  Result<Analysis> a = analyze_surface(grid, o);
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_TRUE(a->resize_info.resized) << a->resize_info.reason;
  EXPECT_EQ(make_report(*a)["clean"], true);
}

TEST(ResizeRule, FiresOnSkinnyTriangles) {
  const SurfaceMesh in = sliver_cylinder(1.0, 10.0, 64);
  ASSERT_TRUE(validate_surface(in).ok());
  const SizingStats s = measure_sizing(in);
  EXPECT_GT(s.skinny_share, 0.5);
  const ResizeDecision d = decide_resize(s, {});
  EXPECT_TRUE(d.resize);
  EXPECT_GT(d.target_size, 0.0);

  ResizeInfo info;
  Result<SurfaceMesh> r = resize_surface(in, {}, &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(info.resized);
  EXPECT_EQ(info.target_size, d.target_size);
  ValidateInfo vi;
  Result<SurfaceMesh> valid = validate_surface(*r, {}, &vi);
  ASSERT_TRUE(valid.ok()) << valid.status().message();
  EXPECT_FALSE(vi.reoriented);
  EXPECT_GT(signed_volume(*r), 0.0);
  EXPECT_LT(measure_sizing(*r).skinny_share, s.skinny_share);
  // The rims are features: their vertices stay put, all 128 of them.
  for (int v = 0; v < 128; ++v)
    EXPECT_NE(std::find(r->vertices.begin(), r->vertices.end(), in.vertices[v]), r->vertices.end());
  // Vertices on the input's facets, triangles within a chord of them.
  EXPECT_LT(info.hausdorff, 0.02);
  EXPECT_GT(info.hausdorff, 0.0);
}

// The figures of a closed surface of `triangles` triangles whose edges are
// all `edge` long, with nothing else for the rule to object to.
SizingStats even_sizing(std::size_t triangles, double diagonal, double area, double edge) {
  SizingStats s;
  s.triangles = triangles;
  s.edges = triangles * 3 / 2;
  s.diagonal = diagonal;
  s.area = area;
  s.edge_p10 = s.edge_p50 = s.edge_p90 = edge;
  return s;
}

// A surface the rule keeps is too fine only over the limit and when the
// limit's size is coarser than its own edges: else re-meshing it "coarser"
// would give the surface again.
TEST(ResizeRule, KeptTooFineOnlyWhenTheLimitIsCoarserThanItsEdges) {
  SizingStats s = even_sizing(1000, 20, 100, 0.5);
  ResizeOptions o;
  o.fine_triangles = 500;  // its size: sqrt(2 · 100 / (500 · √3/4)) ≈ 0.96
  EXPECT_FALSE(decide_resize(s, o).resize);
  EXPECT_TRUE(kept_too_fine(s, o));
  s.edge_p10 = s.edge_p50 = s.edge_p90 = 1.2;  // its edges coarser than that
  EXPECT_FALSE(kept_too_fine(s, o));
  s.edge_p10 = s.edge_p50 = s.edge_p90 = 0.5;
  o.fine_triangles = 1000;  // not over the limit
  EXPECT_FALSE(kept_too_fine(s, o));
  o.fine_triangles = 500;
  s.skinny_share = 0.5;  // the rule re-meshes it anyway
  EXPECT_TRUE(decide_resize(s, o).resize);
  EXPECT_FALSE(kept_too_fine(s, o));
  s.skinny_share = 0;
  o.force = true;
  EXPECT_FALSE(kept_too_fine(s, o));
}

TEST(ResizeRule, EachCriterionAndTheTarget) {
  SizingStats s = even_sizing(12, 10, 100, 5);  // coarse (half the diagonal) but even
  EXPECT_FALSE(decide_resize(s, {}).resize);
  s.edge_p10 = s.edge_p50 = s.edge_p90 = 1;
  EXPECT_FALSE(decide_resize(s, {}).resize);
  s.edge_p10 = 0.3;  // p90 / p10 > 3
  EXPECT_TRUE(decide_resize(s, {}).resize);
  s.edge_p10 = 1;
  s.skinny_share = 0.06;
  EXPECT_TRUE(decide_resize(s, {}).resize);
  s.skinny_share = 0.04;
  EXPECT_FALSE(decide_resize(s, {}).resize);
  s.ambiguous_share = 0.01;
  ResizeDecision d = decide_resize(s, {});
  EXPECT_TRUE(d.resize);
  EXPECT_DOUBLE_EQ(d.target_size, 1.0);  // the median edge
  s.feature_edges = 40;
  s.feature_p50 = 0.5;
  EXPECT_DOUBLE_EQ(decide_resize(s, {}).target_size, 0.5);  // finer features win
  s.feature_edges = 0;
  s.feature_p50 = 0;
  s.ambiguous_share = 0;
  s.dangling_feature_ends = 3;
  EXPECT_TRUE(decide_resize(s, {}).resize);
  s.dangling_feature_ends = 0;

  // The budget caps the automatic size: 100 / (0.433 h^2) <= 10 triangles.
  ResizeOptions o;
  o.force = true;
  o.max_triangles = 10;
  d = decide_resize(s, o);
  EXPECT_TRUE(d.resize);
  EXPECT_NEAR(d.target_size, std::sqrt(100 / (0.4330127018922193 * 10)), 1e-12);
  // An explicit size is taken as it is.
  o.target_size = 0.25;
  EXPECT_EQ(decide_resize(s, o).target_size, 0.25);
}

TEST(ResizeRule, AbsurdSizeIsRefused) {
  Result<SurfaceMesh> r = resize_surface(coarse_box(1000, 1000, 1000), forced(1e-3));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kUsage);
}

// A wall lower than the size asked for: CGAL leaves triangles on three
// collinear rim vertices (here of a slab whose walls have a vertex column
// at x = 20, unbent), which validation refuses; they are flipped away, and
// the slab keeps its shape.
TEST(ResizeRule, AWallLowerThanTheSizeKeepsNoFlatTriangle) {
  const SurfaceMesh slab = testing::bent_slab(40, 20, 6, 1.0, 0);
  ResizeInfo info;
  Result<SurfaceMesh> r = resize_surface(slab, forced(7), &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  for (const Tri& t : r->triangles)
    EXPECT_FALSE(zero_area(r->vertices[t[0]], r->vertices[t[1]], r->vertices[t[2]]));
  EXPECT_LT(info.hausdorff, 1e-9);  // flat faces and straight edges: nowhere to move
  EXPECT_LT(r->triangles.size(), slab.triangles.size() / 4);
}

// A thin slab bent by 26°, a soft crease under the feature angle: at size 4
// the first pass cuts the crease through the slab's other side, and the pass
// with the creases above 20° pinned keeps it whole.
TEST(ResizeRule, ASurfaceFoldedThroughItselfIsReMeshedWithItsCreasesPinned) {
  const SurfaceMesh slab = testing::bent_slab(40, 20, 6, 1.0, 26);
  ResizeInfo info;
  Result<SurfaceMesh> r = resize_surface(slab, forced(4), &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_NE(info.reason.find("re-meshed again with the creases above 20 deg protected (the first "
                             "pass made the surface intersect itself near ("),
            std::string::npos)
      << info.reason;
  EXPECT_GT(info.protected_edges, static_cast<int>(find_feature_edges(slab, 30).edges.size()));
  int a = -1, b = -1;
  EXPECT_FALSE(find_self_intersection(*r, &a, &b)) << a << ' ' << b;
}

// A size too coarse for the tube's wall folds the re-meshed surface through
// itself, and pinning the creases too cannot help on a round tube: the size
// asked for is refused as a usage error that says where and what to do.
TEST(ResizeRule, ASizeThatFoldsTheSurfaceThroughItselfSaysWhere) {
  const SurfaceMesh tube = testing::tube_surface(15, 25, 60, 1.5);
  Result<SurfaceMesh> r = resize_surface(tube, forced(4));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kUsage);
  const std::string& m = r.status().message();
  EXPECT_NE(m.find("re-meshing at size 4 made the surface intersect itself near ("),
            std::string::npos)
      << m;
  EXPECT_NE(m.find("too coarse for the part there"), std::string::npos) << m;
  EXPECT_NE(m.find("the automatic rule would take 1.5"), std::string::npos) << m;
  // The place named is on the part (within its bounding box).
  double x = 0, y = 0, z = 0;
  ASSERT_EQ(std::sscanf(m.c_str() + m.find("near (") + 6, "%lf, %lf, %lf", &x, &y, &z), 3) << m;
  EXPECT_LE(std::hypot(x, y), 25.0);
  EXPECT_GE(z, -1e-9);
  EXPECT_LE(z, 60.0 + 1e-9);
  // A size that does not fold it is taken.
  EXPECT_TRUE(resize_surface(tube, forced(3)).ok());
}

// A surface the rule re-meshes with more triangles than
// ResizeOptions::fine_triangles is too fine: re-meshed at the size of half as
// many equilateral triangles. One the rule keeps is kept, however fine.
TEST(ResizeRule, ASurfaceOfMoreTrianglesThanTheLimitIsTooFine) {
  SizingStats s;
  s.triangles = 300000;
  s.area = 1000;
  s.edge_p10 = s.edge_p50 = s.edge_p90 = 0.1;  // even, nothing ambiguous
  ResizeOptions o;
  o.fine_triangles = 200000;
  EXPECT_FALSE(decide_resize(s, o).resize);
  s.ambiguous_share = 0.01;
  o.fine_triangles = 300000;  // not more than the limit
  ResizeDecision d = decide_resize(s, o);
  EXPECT_TRUE(d.resize);
  EXPECT_FALSE(d.too_fine);
  EXPECT_DOUBLE_EQ(d.target_size, 0.1);
  o.fine_triangles = 200000;
  d = decide_resize(s, o);
  EXPECT_TRUE(d.resize);
  EXPECT_TRUE(d.too_fine);
  EXPECT_NEAR(d.target_size, std::sqrt(1000 / (0.4330127018922193 * 100000)), 1e-12);
  EXPECT_NE(d.reason.find("ambiguous dihedral angles"), std::string::npos) << d.reason;
  EXPECT_NE(d.reason.find("; too fine (300000 triangles, above 200000)"), std::string::npos)
      << d.reason;
  // Never finer than the rule's own size (long edges, many triangles).
  s.edge_p10 = s.edge_p50 = s.edge_p90 = 1;
  d = decide_resize(s, o);
  EXPECT_FALSE(d.too_fine);
  EXPECT_DOUBLE_EQ(d.target_size, 1.0);
  s.edge_p10 = s.edge_p50 = s.edge_p90 = 0.1;
  o.fine_triangles = 0;  // never
  EXPECT_FALSE(decide_resize(s, o).too_fine);
  // A size asked for is taken as it is.
  o.fine_triangles = 200000;
  o.force = true;
  o.target_size = 0.05;
  d = decide_resize(s, o);
  EXPECT_FALSE(d.too_fine);
  EXPECT_EQ(d.target_size, 0.05);
}

// A finely meshed slab with a soft 25° crease (ambiguous, so re-meshed) over
// the limit is re-meshed at the coarser size with its feature lines divided
// anew: fewer feature edges than the input's, all on the input's feature
// lines, its corners where they were.
TEST(ResizeRule, ATooFineSurfaceIsReMeshedCoarserWithItsFeatureLinesDividedAnew) {
  const SurfaceMesh fine = testing::bent_slab(40, 20, 6, 0.5, 25);
  ResizeOptions o;
  o.fine_triangles = 3000;
  ASSERT_GT(fine.triangles.size(), 4 * o.fine_triangles);
  ResizeInfo info;
  Result<SurfaceMesh> r = resize_surface(fine, o, &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(info.resized);
  EXPECT_TRUE(info.too_fine);
  EXPECT_NEAR(info.target_size, decide_resize(measure_sizing(fine), o).target_size, 1e-12);
  EXPECT_LT(r->triangles.size(), o.fine_triangles);
  EXPECT_GT(r->triangles.size(), o.fine_triangles / 4);
  EXPECT_LT(info.hausdorff, 1e-9);  // flat pieces, straight lines
  const FeatureEdges in_features = find_feature_edges(fine, 30);
  const FeatureEdges out_features = find_feature_edges(*r, 30);
  EXPECT_LT(out_features.edges.size(), in_features.edges.size() / 2);
  // Each output feature vertex lies on an input feature edge.
  const auto off_the_lines = [&](const Vec3& p) {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& [a, b] : in_features.edges) {
      const Vec3& u = fine.vertices[static_cast<std::size_t>(a)];
      const Vec3 d = sub(fine.vertices[static_cast<std::size_t>(b)], u);
      const double t = std::clamp(dot(sub(p, u), d) / dot(d, d), 0.0, 1.0);
      const Vec3 e = sub(p, add(u, scale(d, t)));
      best = std::min(best, std::sqrt(dot(e, e)));
    }
    return best;
  };
  for (const auto& [a, b] : out_features.edges)
    for (int v : {a, b}) EXPECT_LT(off_the_lines(r->vertices[static_cast<std::size_t>(v)]), 1e-9);
  EXPECT_EQ(out_features.num_corners(), in_features.num_corners());
  for (std::size_t v = 0; v < fine.vertices.size(); ++v)
    if (in_features.corner[v]) {
      EXPECT_NE(std::find(r->vertices.begin(), r->vertices.end(), fine.vertices[v]),
                r->vertices.end());
    }
  // Just above the limit: re-meshed below it, though not to half the input.
  o.fine_triangles = fine.triangles.size() - 100;
  ResizeInfo near;
  Result<SurfaceMesh> below = resize_surface(fine, o, &near);
  ASSERT_TRUE(below.ok()) << below.status().message();
  EXPECT_TRUE(near.too_fine) << near.reason;
  EXPECT_LT(below->triangles.size(), o.fine_triangles);
  EXPECT_GT(2 * below->triangles.size(), fine.triangles.size());
  // Without the limit it is re-meshed at its own median edge.
  o.fine_triangles = 0;
  ResizeInfo plain;
  Result<SurfaceMesh> own = resize_surface(fine, o, &plain);
  ASSERT_TRUE(own.ok());
  EXPECT_FALSE(plain.too_fine);
  EXPECT_GT(own->triangles.size(), fine.triangles.size() / 2);
}

// A cylinder of slivers (re-meshed by the rule) whose coarser sizes cut
// across its 64 facets beyond the budget: both are refused, and it is
// re-meshed at the rule's own size, as without the limit.
TEST(ResizeRule, ATooFineSurfaceThatCannotBeCoarserWithinTheBudgetTakesTheRulesOwnSize) {
  const SurfaceMesh in = sliver_cylinder(1.0, 10.0, 64);
  ResizeOptions o;
  o.fine_triangles = 100;
  ResizeOptions without = o;
  without.fine_triangles = 0;
  const SizingStats s = measure_sizing(in);
  ASSERT_TRUE(decide_resize(s, o).too_fine);
  ResizeInfo info, plain;
  Result<SurfaceMesh> r = resize_surface(in, o, &info);
  Result<SurfaceMesh> same = resize_surface(in, without, &plain);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_TRUE(same.ok()) << same.status().message();
  EXPECT_TRUE(info.resized);
  EXPECT_FALSE(info.too_fine);
  EXPECT_EQ(info.target_size, decide_resize(s, without).target_size);
  EXPECT_EQ(r->triangles, same->triangles);
  EXPECT_EQ(r->vertices, same->vertices);
  const std::string& m = info.reason;
  EXPECT_EQ(m.find(plain.reason + "; too fine (256 triangles, above 100): re-meshed at the rule's "
                                  "own size instead; not at size 1.7"),
            0u)
      << m;
  EXPECT_NE(m.find("; not at size 1.2"), std::string::npos) << m;
  EXPECT_EQ(m.find("kept the input"), std::string::npos) << m;
}

TEST(ResizeDeterminism, TwiceTheSameBytes) {
  const SurfaceMesh in = testing::box_surface(30, 20, 10, 2.0);
  Result<SurfaceMesh> a = resize_surface(in, forced(1.3));
  Result<SurfaceMesh> b = resize_surface(in, forced(1.3));
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_TRUE(same_bytes(*a, *b));
  const SurfaceMesh cyl = sliver_cylinder(1.0, 10.0, 64);
  Result<SurfaceMesh> c = resize_surface(cyl);
  Result<SurfaceMesh> d = resize_surface(cyl);
  ASSERT_TRUE(c.ok() && d.ok());
  EXPECT_TRUE(same_bytes(*c, *d));
}

TEST(ResizeBox, GriddedBoxForcedStaysABox) {
  const SurfaceMesh in = testing::box_surface(30, 20, 10, 2.0);
  ResizeInfo info;
  Result<SurfaceMesh> r = resize_surface(in, forced(1.5), &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  for (const Vec3& p : r->vertices) EXPECT_LE(box_distance(p, {30, 20, 10}), 1e-9 * 37.5);
  EXPECT_NEAR(signed_volume(*r), 6000.0, 1e-6);
  EXPECT_LE(info.hausdorff, 1e-9);
  const FeatureEdges f = find_feature_edges(*r);
  EXPECT_EQ(f.num_corners(), 8);
  EXPECT_EQ(f.num_concave(), 0);
  EXPECT_EQ(info.feature_edges, 120);
  EXPECT_EQ(info.output_feature_edges, static_cast<int>(f.edges.size()));
}

// A prism along y whose roof has a soft crease: the two roof planes slope by
// 12.5 degrees each, so the normals turn by 25 degrees at the ridge, below the
// default feature angle but above 20.
SurfaceMesh soft_roof() {
  const double rise = 2 * std::tan(12.5 * std::numbers::pi / 180);
  const double xz[5][2] = {{0, 0}, {4, 0}, {4, 1}, {2, 1 + rise}, {0, 1}};
  SurfaceMesh m;
  for (int y = 0; y < 2; ++y)
    for (const auto& p : xz) m.vertices.push_back({p[0], 6.0 * y, p[1]});
  for (int i = 1; i + 1 < 5; ++i) {
    testing::add_oriented(m, 0, i, i + 1, {0, -1, 0});
    testing::add_oriented(m, 5, 5 + i, 5 + i + 1, {0, 1, 0});
  }
  for (int i = 0; i < 5; ++i) {
    const int j = (i + 1) % 5;
    const Vec3 out{xz[j][1] - xz[i][1], 0, xz[i][0] - xz[j][0]};
    testing::add_oriented(m, i, j, 5 + j, out);
    testing::add_oriented(m, i, 5 + j, 5 + i, out);
  }
  return m;
}

TEST(ResizeProtect, LowerProtectAngleKeepsASoftCrease) {
  const SurfaceMesh in = soft_roof();
  ASSERT_TRUE(validate_surface(in).ok());
  EXPECT_EQ(find_feature_edges(in).edges.size(), 14u);  // the ridge is no feature at 30
  ResizeOptions o = forced(0.4);
  o.protect_angle_degrees = 20;
  ResizeInfo info;
  Result<SurfaceMesh> r = resize_surface(in, o, &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(info.feature_edges, 14);
  EXPECT_EQ(info.protected_edges, 15);
  // Every vertex stays on the input and the ridge is still a line of edges,
  // so nothing is cut off: the surfaces coincide.
  EXPECT_LE(info.hausdorff, 1e-12);
  const FeatureEdges ridge = find_feature_edges(*r, 20);
  double length = 0;
  for (const auto& [a, b] : ridge.edges) {
    const Vec3 &p = r->vertices[a], &q = r->vertices[b];
    if (p[0] == 2.0 && q[0] == 2.0) length += std::abs(p[1] - q[1]);
  }
  EXPECT_NEAR(length, 6.0, 1e-12);
  ASSERT_TRUE(validate_surface(*r).ok());
}

// Re-meshing at 0.4 cuts the 25-degree ridge, which is no feature at 30:
// above half the budget, the second pass pins it (protect angle 20).
TEST(ResizeBudget, SecondPassProtectsSoftCreases) {
  const SurfaceMesh in = soft_roof();
  ResizeOptions o = forced(0.4);
  o.distance_budget_relative = 0;  // no budget: one pass
  ResizeInfo first;
  ASSERT_TRUE(resize_surface(in, o, &first).ok());
  EXPECT_EQ(first.protected_edges, 14);
  ASSERT_GT(first.hausdorff, 5e-4);

  o.distance_budget_relative = 1e-3;
  ResizeInfo info;
  Result<SurfaceMesh> r = resize_surface(in, o, &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(info.resized);
  EXPECT_EQ(info.protected_edges, 15);
  EXPECT_LE(info.hausdorff, 1e-12);
  EXPECT_NE(info.reason.find("re-meshed again"), std::string::npos) << info.reason;
  EXPECT_NEAR(relative_surface_distance(in, *r), info.hausdorff, 1e-15);
}

// An automatic re-sizing that moves the surface by more than the budget keeps
// the input and says why; a forced one keeps its output and says what it costs.
TEST(ResizeBudget, AboveTheBudgetKeepsTheInput) {
  const SurfaceMesh in = sliver_cylinder(1.0, 10.0, 32);
  ResizeOptions o;
  o.protect_angle_degrees = 20;  // no second pass: nothing turns by 20 to 30 degrees here
  ResizeInfo free;
  Result<SurfaceMesh> first = resize_surface(in, o, &free);
  ASSERT_TRUE(first.ok());
  ASSERT_TRUE(free.resized);
  ASSERT_GT(free.hausdorff, 0.0);

  ResizeOptions tight = o;
  tight.distance_budget_relative = free.hausdorff / 4;
  ResizeInfo info;
  Result<SurfaceMesh> r = resize_surface(in, tight, &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_FALSE(info.resized);
  EXPECT_TRUE(same_bytes(*r, in));
  EXPECT_EQ(info.hausdorff, 0.0);
  EXPECT_EQ(info.target_size, 0.0);
  EXPECT_EQ(info.output_triangles, in.triangles.size());
  EXPECT_NE(info.reason.find("budget: kept the input"), std::string::npos) << info.reason;

  ResizeOptions forced_tight = tight;
  forced_tight.force = true;
  ResizeInfo forced_info;
  Result<SurfaceMesh> f = resize_surface(in, forced_tight, &forced_info);
  ASSERT_TRUE(f.ok()) << f.status().message();
  EXPECT_TRUE(forced_info.resized);
  EXPECT_GT(forced_info.hausdorff, tight.distance_budget_relative);
  EXPECT_NE(forced_info.reason.find("above the"), std::string::npos) << forced_info.reason;

  // The pipeline passes its budget to the re-sizing, and to the repairs.
  PipelineOptions p;
  p.resize = tight;
  Result<Analysis> a = analyze_surface(in, p);
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_FALSE(a->resize_info.resized);
  EXPECT_TRUE(same_bytes(a->input_surface, in));
  EXPECT_LE(a->repair_info.distance_to_input, tight.distance_budget_relative);
}

TEST(ResizeDistance, OracleMatchesThePointDistances) {
  const SurfaceMesh a = coarse_box(2, 2, 2);
  SurfaceDistance d(a);
  EXPECT_DOUBLE_EQ(d.diagonal(), std::sqrt(12.0));
  EXPECT_NEAR(d({1, 1, 1}), 1.0, 1e-12);             // the centre
  EXPECT_NEAR(d({1, 1, 2.5}), 0.5, 1e-12);           // above the top
  EXPECT_NEAR(d({3, 3, 1}), std::sqrt(2.0), 1e-12);  // beside an edge
  EXPECT_EQ(d({0, 0, 0}), 0.0);
  SurfaceMesh b = a;
  for (Vec3& p : b.vertices) p[2] += 0.1;
  EXPECT_NEAR(d.max_distance(b), 0.1, 1e-12);
  EXPECT_EQ(d.relative_distance(b), relative_surface_distance(a, b));
  const SurfaceDistance moved = std::move(d);
  EXPECT_NEAR(moved({1, 1, 2.5}), 0.5, 1e-12);
  EXPECT_EQ(SurfaceDistance(SurfaceMesh{})({1, 2, 3}), 0.0);
}

// Closest point of triangle abc to p (Ericson, Real-Time Collision Detection 5.1.5).
Vec3 closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = sub(p, b);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return add(a, scale(ab, d1 / (d1 - d3)));
  const Vec3 cp = sub(p, c);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return add(a, scale(ac, d2 / (d2 - d6)));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
    return add(b, scale(sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6))));
  const double denom = 1 / (va + vb + vc);
  return add(a, add(scale(ab, vb * denom), scale(ac, vc * denom)));
}

// The distance's grid holds small triangles in fine cells, larger ones in
// coarse cells and the largest on a list of their own: a fine ellipsoid, a
// box of 20 and one of 400 in one mesh, queried near and far, against every
// triangle one by one.
TEST(ResizeDistance, PointDistancesMatchEveryTriangleOnMixedSizes) {
  SurfaceMesh m = testing::ellipsoid_surface(3, 2.5, 2, 16, 0.25, 5);
  const auto append = [&](SurfaceMesh part, const Vec3& shift) {
    const int base = static_cast<int>(m.vertices.size());
    for (const Vec3& p : part.vertices) m.vertices.push_back(add(p, shift));
    for (const Tri& t : part.triangles)
      m.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  };
  append(coarse_box(20, 20, 20), {10, -10, -10});
  append(coarse_box(400, 400, 400), {-200, -200, -200});
  const SurfaceDistance d(m);
  std::uint64_t state = 7;
  const auto uniform = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) / 9007199254740992.0;
  };
  for (int i = 0; i < 2000; ++i) {
    const double reach = i < 1000 ? 8 : 300;  // near the small parts, then anywhere
    const Vec3 q{reach * (2 * uniform() - 1), reach * (2 * uniform() - 1),
                 reach * (2 * uniform() - 1)};
    double best = std::numeric_limits<double>::infinity();
    for (const Tri& t : m.triangles) {
      const Vec3 c = closest_on_triangle(q, m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]);
      best = std::min(best, std::sqrt(dot(sub(q, c), sub(q, c))));
    }
    EXPECT_NEAR(d(q), best, 1e-9 * std::max(1.0, best)) << i;
  }
}

// Two small parts 10,000 apart, and points between them or far off (up to
// 1e150): the grid's shells would have to grow for thousands of steps, so it
// offers every triangle instead. The distances are those to every triangle,
// found at once.
TEST(ResizeDistance, FarApartPartsAndFarPointsAreMeasured) {
  SurfaceMesh m = testing::torus_surface(3, 1, 0.5);
  const std::size_t one = m.triangles.size();
  const int base = static_cast<int>(m.vertices.size());
  for (const Vec3& p : testing::torus_surface(3, 1, 0.5, 9).vertices)
    m.vertices.push_back(add(p, Vec3{1e4, 0, 0}));
  for (std::size_t f = 0; f < one; ++f)
    m.triangles.push_back(
        {m.triangles[f][0] + base, m.triangles[f][1] + base, m.triangles[f][2] + base});
  const SurfaceDistance d(m);
  const std::vector<Vec3> points = {{5e3, 1, 2},  {2e3, -40, 7},      {1e4 + 2, 0.5, 0},
                                    {-3e5, 0, 0}, {1, 1e150, -1e150}, {7e3, 3e3, -2e3}};
  for (const Vec3& q : points) {
    double best = std::numeric_limits<double>::infinity();
    for (const Tri& t : m.triangles) {
      const Vec3 c = closest_on_triangle(q, m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]);
      best = std::min(best, std::sqrt(dot(sub(q, c), sub(q, c))));
    }
    EXPECT_NEAR(d(q), best, 1e-9 * best) << q[0] << " " << q[1] << " " << q[2];
  }
}

// Above 20,000 samples a direction is measured on two threads: the same
// largest distance as the point queries one by one.
TEST(ResizeDistance, ManySamplesOnTwoThreadsGiveThePointByPointMaximum) {
  const SurfaceMesh a = testing::ellipsoid_surface(10, 8, 6, 40, 0.25, 5);
  const SurfaceMesh b = testing::ellipsoid_surface(10.05, 8, 6, 40, 0.25, 6);
  ASSERT_GT(b.vertices.size() + b.triangles.size(), 20000u);
  const SurfaceDistance d(a);
  double worst = 0;
  for (const Vec3& p : b.vertices) worst = std::max(worst, d(p));
  for (const Tri& t : b.triangles) {
    Vec3 c{0, 0, 0};
    for (int v : t)
      for (int k = 0; k < 3; ++k) c[k] += b.vertices[v][k] / 3;
    worst = std::max(worst, d(c));
  }
  EXPECT_GT(worst, 0.01);
  EXPECT_EQ(d.max_distance(b), worst);
  // And the same again: nothing depends on which thread finishes first.
  EXPECT_EQ(d.relative_distance(b), SurfaceDistance(a).relative_distance(b));
}

TEST(ResizeDistance, ZeroForTheSameSurfaceAndTheShiftOtherwise) {
  const SurfaceMesh a = coarse_box(1, 1, 1);
  EXPECT_EQ(relative_surface_distance(a, a), 0.0);
  SurfaceMesh b = a;
  for (Vec3& p : b.vertices) p[2] += 0.1;
  // The top of b is 0.1 above a's top; the farthest sample is a vertex.
  EXPECT_NEAR(relative_surface_distance(a, b), 0.1 / std::sqrt(3.0), 1e-12);
}

// The vertices of box_surface(10, 8, 6, ·)'s top face off its rim.
std::vector<int> inner_top_vertices(const SurfaceMesh& box) {
  std::vector<int> top;
  for (std::size_t v = 0; v < box.vertices.size(); ++v) {
    const Vec3& p = box.vertices[v];
    if (p[2] == 6 && p[0] > 0 && p[0] < 10 && p[1] > 0 && p[1] < 8)
      top.push_back(static_cast<int>(v));
  }
  return top;
}

// The repair loop's per-round distance: on a run of surfaces that differ
// locally, then everywhere, then not at all, it equals the full computation.
TEST(ResizeDistance, RoundDistanceEqualsTheFullOneRoundAfterRound) {
  const SurfaceMesh input = testing::box_surface(10, 8, 6, 1.0);
  const SurfaceDistance full(input);
  RoundDistance rounds(full);
  const std::vector<int> top = inner_top_vertices(input);
  ASSERT_GE(top.size(), 6u);
  std::vector<SurfaceMesh> sequence;
  SurfaceMesh s = input;
  s.vertices[top[0]][2] -= 0.3;  // a dent
  sequence.push_back(s);
  s.vertices[top[3]][2] += 0.2;  // a bump elsewhere, the dent stays
  sequence.push_back(s);
  s.vertices[top[0]][2] += 0.3;  // the dent undone
  sequence.push_back(s);
  s.vertices[top[5]][2] -= 0.05;  // a smaller dent: the bump's bound still rules
  sequence.push_back(s);
  for (Vec3& p : s.vertices) p[0] += 0.01;  // every triangle moves
  sequence.push_back(s);
  sequence.push_back(input);
  for (std::size_t i = 0; i < sequence.size(); ++i)
    EXPECT_EQ(rounds.relative_distance(sequence[i]), full.relative_distance(sequence[i])) << i;
  EXPECT_GT(full.relative_distance(sequence[1]), full.relative_distance(sequence[0]) * 0.5);
  EXPECT_EQ(rounds.relative_distance(input), 0.0);
}

// The polish measures every trial, kept or not: a surface measured and then
// dropped must not change what later surfaces measure.
TEST(ResizeDistance, RoundDistanceDoesNotDependOnTheSurfacesMeasuredBefore) {
  const SurfaceMesh input = testing::box_surface(10, 8, 6, 1.0);
  const SurfaceDistance full(input);
  RoundDistance only(full), every(full);
  const std::vector<int> top = inner_top_vertices(input);
  ASSERT_GE(top.size(), 6u);
  SurfaceMesh kept = input;
  for (std::size_t i = 0; i + 1 < top.size() && i < 5; ++i) {
    // A trial that is dropped: a deep dent at one vertex, a bump at another.
    SurfaceMesh dropped = kept;
    dropped.vertices[top[i + 1]][2] -= 0.4;
    dropped.vertices[top[(i + 3) % top.size()]][2] += 0.25;
    const double d = every.relative_distance(dropped);
    EXPECT_EQ(d, full.relative_distance(dropped)) << i;
    // The one kept: a smaller dent.
    kept.vertices[top[i]][2] -= 0.05 * static_cast<double>(i + 1);
    const double a = only.relative_distance(kept), b = every.relative_distance(kept);
    EXPECT_EQ(a, b) << i;
    EXPECT_EQ(b, full.relative_distance(kept)) << i;
    EXPECT_LT(b, d) << i;
  }
}

// What the repair's surfaces do between two measures, on a jittered torus
// (no two triangles equally near a sample): triangles turned round in their
// listing, the whole surface renumbered, a triangle split at a raised centre,
// every vertex moved, the surface moved off by a few cells of the round
// distance's grid, and triangles far larger than those it was sized by. Each
// measure equals the full computation.
TEST(ResizeDistance, RoundDistanceFollowsTurnedRenumberedMovedAndLargeTriangles) {
  const SurfaceMesh input = testing::torus_surface(10, 3, 1.0);
  const SurfaceDistance full(input);
  RoundDistance rounds(full);
  std::vector<std::pair<std::string, SurfaceMesh>> sequence;
  SurfaceMesh s = input;
  for (int v : {3, 40, 41, 200}) s.vertices[v] = scale(s.vertices[v], 1.01);
  sequence.push_back({"bumps", s});
  for (std::size_t f = 0; f < s.triangles.size(); f += 3) {
    const Tri t = s.triangles[f];
    s.triangles[f] = {t[1], t[2], t[0]};
  }
  sequence.push_back({"turned", s});
  {
    SurfaceMesh r;
    const std::size_t nv = s.vertices.size();
    std::vector<int> to(nv);
    for (std::size_t v = 0; v < nv; ++v) to[v] = static_cast<int>((v * 7919) % nv);
    r.vertices.resize(nv);
    for (std::size_t v = 0; v < nv; ++v) r.vertices[to[v]] = s.vertices[v];
    for (auto it = s.triangles.rbegin(); it != s.triangles.rend(); ++it)
      r.triangles.push_back({to[(*it)[0]], to[(*it)[1]], to[(*it)[2]]});
    ASSERT_EQ(nv % 7919 != 0, true);
    s = r;
  }
  sequence.push_back({"renumbered", s});
  {
    const Tri t = s.triangles[10];
    Vec3 c{0, 0, 0};
    for (int v : t) c = add(c, scale(s.vertices[v], 1.0 / 3));
    const int m = static_cast<int>(s.vertices.size());
    s.vertices.push_back(scale(c, 1.02));
    s.triangles[10] = {t[0], t[1], m};
    s.triangles.push_back({t[1], t[2], m});
    s.triangles.push_back({t[2], t[0], m});
  }
  sequence.push_back({"split", s});
  for (Vec3& p : s.vertices) p = scale(p, 1.001);
  sequence.push_back({"scaled", s});
  for (Vec3& p : s.vertices) p[0] += 7.3;
  sequence.push_back({"moved off", s});
  SurfaceMesh large = testing::coarse_box(60, 50, 20);
  for (Vec3& p : large.vertices) p = add(p, Vec3{-30, -25, -10});
  sequence.push_back({"large", large});
  sequence.push_back({"input", input});
  for (const auto& [name, surface] : sequence)
    EXPECT_EQ(rounds.relative_distance(surface), full.relative_distance(surface)) << name;
  EXPECT_GT(full.relative_distance(sequence[5].second), 0.1);
  EXPECT_EQ(rounds.relative_distance(input), 0.0);
}

TEST(ResizePipeline, PrepareStageLeavesTheTestBoxAlone) {
  PipelineOptions no_repair;  // the repair stage may edit the surface; this is about prepare
  no_repair.repair.enabled = false;
  Result<Analysis> a = analyze_surface(testing::box_surface(30, 20, 10, 2.0), no_repair);
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_FALSE(a->resize_info.resized);
  EXPECT_EQ(a->features.edges.size(), 120u);
  EXPECT_TRUE(same_bytes(a->surface, a->input_surface));
  bool prepare = false;
  for (const auto& [stage, seconds] : a->timings.stages) prepare = prepare || stage == "prepare";
  EXPECT_TRUE(prepare);
  const nlohmann::json r = make_report(*a);
  ASSERT_TRUE(r.contains("surface"));
  for (const char* key : {"vertices", "triangles", "feature_edges", "resized", "target_size",
                          "hausdorff_relative"})
    EXPECT_TRUE(r["surface"].contains(key)) << key;
  EXPECT_EQ(r["surface"]["resized"], false);
  EXPECT_EQ(r["surface"]["feature_edges"], 120);
}

// The report's `clean`: no structural degeneracy, and within the distance
// budget the re-sizing and the repair share.
TEST(ResizePipeline, CleanNeedsTheSurfaceWithinTheDistanceBudget) {
  Result<Analysis> a = analyze_surface(testing::box_surface(30, 20, 10, 2.0));
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_EQ(a->distance_budget, PipelineOptions{}.resize.distance_budget_relative);
  nlohmann::json r = make_report(*a);
  EXPECT_EQ(r["structural_degeneracies"], 0);
  EXPECT_EQ(r["clean"], true);
  a->repair_info.distance_to_input = 2 * a->distance_budget;  // as if moved past it
  EXPECT_EQ(make_report(*a)["clean"], false);
  a->distance_budget = 0;  // no budget
  EXPECT_EQ(make_report(*a)["clean"], true);
}

// A needle box of 12 triangles, 10 x 1 x 1: the rule re-meshes it (uneven) at
// its median feature edge, 1, one edge across the section, and the sorting
// ends with a degeneracy that stops the method. At half the size it is clean,
// and that run is the analysis: its surface, sorting and report.
TEST(FinerRetry, ANeedleBoxWithOneEdgeAcrossIsAnalysedAgainAtHalfTheSize) {
  const SurfaceMesh needle = coarse_box(10, 1, 1);
  PipelineOptions once;
  once.finer_retries = 0;
  Result<Analysis> first = analyze_surface(needle, once);
  ASSERT_TRUE(first.ok()) << first.status().message();
  ASSERT_TRUE(first->resize_info.resized);
  EXPECT_EQ(first->resize_info.target_size, 1.0);
  const int left = degeneracy_score(first->sorting).structural;
  ASSERT_GT(left, 0);
  EXPECT_EQ(first->finer_retry.runs, 0);

  Result<Analysis> a = analyze_surface(needle);
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_EQ(a->finer_retry.runs, 1);  // clean at the first: no second
  EXPECT_TRUE(a->finer_retry.kept);
  EXPECT_EQ(a->finer_retry.kept_size, 0.5);
  EXPECT_EQ(a->finer_retry.why, "");
  EXPECT_EQ(a->finer_retry.from_size, 1.0);
  EXPECT_EQ(a->finer_retry.to_size, 0.5);
  EXPECT_EQ(a->finer_retry.structural_before, left);
  EXPECT_EQ(a->finer_retry.structural_after, 0);
  EXPECT_EQ(a->resize_info.target_size, 0.5);
  // The sizes by their values: "at that size" read as the kept one's, after "re-meshed at size 0.5
  // (".
  EXPECT_NE(a->resize_info.reason.find("left at size 1: re-meshed finer, at 0.5"),
            std::string::npos)
      << a->resize_info.reason;
  EXPECT_GT(a->surface.triangles.size(), first->surface.triangles.size());
  EXPECT_EQ(a->input_triangles, 12u);
  const nlohmann::json r = make_report(*a);
  EXPECT_EQ(r["clean"], true);
  EXPECT_EQ(r["surface"]["finer_retry"]["kept"], true);
  EXPECT_EQ(r["surface"]["triangles"], a->surface.triangles.size());
  // The stages, the first run among them, add up to the total.
  double stages = 0;
  for (const auto& [stage, seconds] : a->timings.stages) stages += seconds;
  EXPECT_NEAR(stages, a->timings.total, 1e-9 + 1e-9 * a->timings.total);
  EXPECT_TRUE(r["timings"].contains("finer_retry_earlier_runs"));

  // Not when the finer surface would need more triangles than the limit.
  PipelineOptions few;
  few.resize.fine_triangles = 100;
  Result<Analysis> limited = analyze_surface(needle, few);
  ASSERT_TRUE(limited.ok()) << limited.status().message();
  EXPECT_EQ(limited->finer_retry.runs, 0);
  EXPECT_EQ(degeneracy_score(limited->sorting).structural, left);
  // Nor when the size was forced: it is the user's.
  PipelineOptions forced_size;
  forced_size.resize.force = true;
  forced_size.resize.target_size = 1.0;
  Result<Analysis> given = analyze_surface(needle, forced_size);
  ASSERT_TRUE(given.ok()) << given.status().message();
  EXPECT_EQ(given->finer_retry.runs, 0);
}

// Kept by the rule, a surface over the limit stays as it is unless the
// pipeline asks (ResizeOptions::too_fine_when_kept), and then only when the
// limit's size is coarser than its own edges.
TEST(ResizeRule, ATooFineSurfaceTheRuleKeepsIsReMeshedCoarserOnlyWhenAsked) {
  SizingStats s;
  s.triangles = 2000;
  s.area = 100;
  s.edge_p10 = s.edge_p50 = s.edge_p90 = 0.3;
  ResizeOptions o;
  o.fine_triangles = 1000;
  EXPECT_FALSE(decide_resize(s, o).resize);
  EXPECT_EQ(decide_resize(s, o).reason, "not needed");
  o.too_fine_when_kept = true;
  const ResizeDecision d = decide_resize(s, o);
  EXPECT_TRUE(d.resize);
  EXPECT_TRUE(d.too_fine);
  EXPECT_DOUBLE_EQ(d.target_size, std::sqrt(2 * 100 / (kUnitTriangleArea * 1000)));
  EXPECT_EQ(d.reason, "kept by the rule; too fine (2000 triangles, above 1000)");
  s.triangles = 900;  // under the limit
  EXPECT_FALSE(decide_resize(s, o).resize);
  s.triangles = 2000;
  s.edge_p10 = s.edge_p50 = s.edge_p90 = 1.0;  // coarser already than the limit's 0.68
  EXPECT_FALSE(decide_resize(s, o).resize);
  EXPECT_EQ(decide_resize(s, o).reason, "not needed");
}

// An icosphere of 20,480 triangles is kept by the rule, and its first sorting
// stops the method. Above a limit of 10,000 it is analysed again re-meshed
// coarser, at the limit's size: the repair of so many triangles is slow
// (a 327,680-triangle one took 5.6 minutes and four stretches, and ended as one patch).
TEST(TooFine, AKeptSurfaceWhoseFirstSortingStopsTheMethodIsReMeshedCoarser) {
  const SurfaceMesh sphere = testing::icosphere(5);
  ASSERT_EQ(sphere.triangles.size(), 20480u);
  // Its first sorting, as the pipeline's test of it ends: no round after it.
  RepairOptions first;
  first.stop_when_first_sorting_stops = true;
  Result<Repaired> once =
      sort_with_repairs(sphere, sphere, symmetry_breaking_map(sphere), first, {}, {});
  ASSERT_TRUE(once.ok()) << once.status().message();
  EXPECT_TRUE(once->info.stopped_after_first_sorting);
  EXPECT_EQ(once->info.degeneracies_per_round.size(), 1u);
  const int structural = degeneracy_score(once->sorting).structural;
  ASSERT_GT(structural, 0);

  PipelineOptions options;
  options.resize.fine_triangles = 10000;
  Result<Analysis> a = analyze_surface(sphere, options);
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_EQ(a->too_fine_first_sorting, structural);
  EXPECT_TRUE(a->resize_info.resized);
  EXPECT_TRUE(a->resize_info.too_fine);
  EXPECT_LT(a->surface.triangles.size(), 10000u);
  EXPECT_EQ(a->input_triangles, 20480u);
  EXPECT_EQ(a->resize_info.reason,
            "kept by the rule; too fine (20480 triangles, above 10000); its first sorting as given "
            "left " +
                stopping_the_method(structural));
  EXPECT_EQ(degeneracy_score(a->sorting).structural, 0);
  const nlohmann::json r = make_report(*a);
  EXPECT_EQ(r["clean"], true);
  EXPECT_EQ(r["surface"]["too_fine_first_sorting"], structural);
  EXPECT_TRUE(r["timings"].contains("too_fine_first_sorting"));
  double stages = 0;
  for (const auto& [stage, seconds] : a->timings.stages) stages += seconds;
  EXPECT_NEAR(stages, a->timings.total, 1e-9 + 1e-9 * a->timings.total);
}

// Separate bodies are decided one by one: a box beside a too fine icosphere
// (20,480 triangles over a limit of 10,000) is kept as it is, and the sphere,
// which the rule keeps, is re-meshed coarser once the first sorting of the
// two stops the method. (The box sorts clean as it is; a 12-triangle one
// would need the finer retry, which the limit does not allow the sphere.)
TEST(TooFine, ABodyTheRuleKeepsTooFineIsReMeshedCoarserAndTheOthersStayAsTheyAre) {
  const SurfaceMesh part = testing::merged(
      testing::icosphere(5), testing::shifted(testing::box_surface(2, 1.2, 0.8, 0.1), {3, 0, 0}));
  const std::size_t box_triangles = part.triangles.size() - 20480;
  ResizeOptions ro;
  ro.fine_triangles = 10000;
  ResizeInfo kept;
  Result<SurfaceMesh> as_given = resize_bodies(part, ro, &kept);
  ASSERT_TRUE(as_given.ok()) << as_given.status().message();
  EXPECT_FALSE(kept.resized);
  EXPECT_EQ(kept.kept_too_fine_bodies, 1);
  ro.fine_triangles = 30000;  // the sphere under the limit
  ResizeInfo under;
  ASSERT_TRUE(resize_bodies(part, ro, &under).ok());
  EXPECT_EQ(under.kept_too_fine_bodies, 0);

  PipelineOptions options;
  options.resize.fine_triangles = 10000;
  Result<Analysis> a = analyze_surface(part, options);
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_EQ(a->validation.shells, 2);
  EXPECT_GT(a->too_fine_first_sorting, 0);
  const ResizeInfo& info = a->resize_info;
  EXPECT_TRUE(info.resized);
  EXPECT_TRUE(info.too_fine);
  ASSERT_EQ(info.body_sizes.size(), 2u);
  EXPECT_GT(info.body_sizes[0], 0);  // the sphere, re-meshed
  EXPECT_EQ(info.body_sizes[1], 0);  // the box, kept
  EXPECT_LT(a->surface.triangles.size(), 10000u + box_triangles);
  EXPECT_NE(info.reason.find("body 0 (20480 triangles) at size "), std::string::npos)
      << info.reason;
  EXPECT_NE(info.reason.find("kept by the rule; too fine (20480 triangles, above 10000)"),
            std::string::npos)
      << info.reason;
  EXPECT_NE(info.reason.find("body 1 (" + std::to_string(box_triangles) + " triangles) kept"),
            std::string::npos)
      << info.reason;
  EXPECT_EQ(degeneracy_score(a->sorting).structural, 0);
}

// A surface over the limit that the rule keeps and whose first sorting has
// nothing that stops the method is analysed as it is, as without the limit.
TEST(TooFine, AKeptSurfaceWhoseFirstSortingIsCleanStaysAsItIs) {
  const SurfaceMesh box = testing::box_surface(100, 60, 40, 2.0);  // Repair.CleanPartsAreLeftAlone
  PipelineOptions limited, unlimited;
  limited.resize.fine_triangles = box.triangles.size() / 2;
  unlimited.resize.fine_triangles = 0;
  Result<Analysis> a = analyze_surface(box, limited), b = analyze_surface(box, unlimited);
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_FALSE(a->resize_info.resized);
  EXPECT_EQ(a->too_fine_first_sorting, 0);
  EXPECT_EQ(a->surface.triangles, b->surface.triangles);
  EXPECT_EQ(a->sorting.histogram, b->sorting.histogram);
  EXPECT_EQ(a->sorting.degeneracies, b->sorting.degeneracies);
  EXPECT_EQ(degeneracy_score(a->sorting).structural, 0);
}

// A 3-box with a 1-box cavity, 12 triangles each: re-meshed at 3 (uneven), 6
// degeneracies that stop the method are left; at 1.5, 2; at 0.75 it is clean.
// Each run that does better is kept, and halved again while some are left.
TEST(FinerRetry, ABoxWithACavityIsHalvedTwice) {
  const SurfaceMesh part =
      testing::merged(coarse_box(3, 3, 3), testing::shifted(coarse_box(1, 1, 1), {1, 1, 1}));
  Result<Analysis> a = analyze_surface(part);
  ASSERT_TRUE(a.ok()) << a.status().message();
  const FinerRetry& f = a->finer_retry;
  EXPECT_EQ(a->validation.cavities, 1);
  EXPECT_EQ(f.from_size, 3.0);
  EXPECT_GT(f.structural_before, 0);
  EXPECT_EQ(f.runs, 2);
  EXPECT_TRUE(f.kept);
  EXPECT_EQ(f.kept_size, 0.75);
  EXPECT_EQ(f.structural_after, 0);
  EXPECT_EQ(a->resize_info.target_size, 0.75);
  EXPECT_EQ(make_report(*a)["clean"], true);
  // At most one finer run: the one at 1.5, better but not clean.
  PipelineOptions one;
  one.finer_retries = 1;
  Result<Analysis> b = analyze_surface(part, one);
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_EQ(b->finer_retry.runs, 1);
  EXPECT_EQ(b->finer_retry.kept_size, 1.5);
  EXPECT_GT(degeneracy_score(b->sorting).structural, 0);
  EXPECT_LT(degeneracy_score(b->sorting).structural, f.structural_before);
}

TEST(ResizePipeline, ResizedSurfaceIsTheOneTetrahedralized) {
  PipelineOptions o;
  o.resize.force = true;
  o.resize.target_size = 1.5;
  Result<Analysis> a = analyze_surface(testing::box_surface(30, 20, 10, 2.0), o);
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_TRUE(a->resize_info.resized);
  EXPECT_EQ(a->input_surface.triangles.size(), a->resize_info.input_triangles);
  EXPECT_GT(a->resize_info.output_triangles, a->resize_info.input_triangles);
  // Later stages may still edit the surface (repairs), but the tets and the
  // features are always those of Analysis::surface.
  EXPECT_EQ(a->tets.input_vertices, static_cast<int>(a->surface.vertices.size()));
  EXPECT_EQ(a->features.edges, find_feature_edges(a->surface).edges);
  EXPECT_EQ(make_report(*a)["surface"]["resized"], true);

  PipelineOptions off = o;
  off.resize_enabled = false;
  Result<Analysis> b = analyze_surface(testing::box_surface(30, 20, 10, 2.0), off);
  ASSERT_TRUE(b.ok());
  EXPECT_FALSE(b->resize_info.resized);
  EXPECT_EQ(b->resize_info.reason, "disabled");
}

TEST(ResizePipeline, SliverCylinderIsResizedAutomatically) {
  Result<Analysis> a = analyze_surface(sliver_cylinder(1.0, 10.0, 64));
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_TRUE(a->resize_info.resized);
  EXPECT_GT(a->surface.triangles.size(), a->input_surface.triangles.size());
}

// The CLI flags, end to end.
struct RunResult {
  int code;
  std::string out;
};
RunResult run(const std::string& args) {
  const std::string cmd = std::string(HEXSORT_BINARY) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return {-1, "popen failed"};
  std::string out;
  std::array<char, 4096> buf;
  while (std::size_t n = fread(buf.data(), 1, buf.size(), p)) out.append(buf.data(), n);
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

TEST(ResizeCli, SizeNoResizeAndFeatureAngle) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("hexsort_resize_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string in = (dir / "box.stl").string();
  ASSERT_TRUE(write_surface(in, testing::box_surface(30, 20, 10, 2.0)).ok());
  const std::string report = (dir / "r.json").string();
  auto read_report = [&]() {
    std::ifstream f(report);
    return nlohmann::json::parse(f);
  };

  RunResult r = run("analyze " + in + " --size 1.5 --report " + report + " -q");
  ASSERT_EQ(r.code, 0) << r.out;
  nlohmann::json j = read_report();
  EXPECT_EQ(j["surface"]["resized"], true);
  EXPECT_EQ(j["surface"]["target_size"], 1.5);
  EXPECT_GT(j["surface"]["triangles"].get<int>(), 1100);

  r = run("analyze " + in + " --report " + report + " -q");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(read_report()["surface"]["resized"], false);

  r = run("analyze " + in + " --no-resize --feature-angle 95 --report " + report + " -q");
  ASSERT_EQ(r.code, 0) << r.out;
  j = read_report();
  EXPECT_EQ(j["surface"]["resized"], false);
  EXPECT_EQ(j["surface"]["feature_edges"], 0);

  EXPECT_EQ(run("analyze " + in + " --no-resize --size 2 -q").code, 2);
  EXPECT_EQ(run("analyze " + in + " --size -1 -q").code, 2);
  EXPECT_EQ(run("analyze " + in + " --feature-angle 200 -q").code, 2);
  fs::remove_all(dir);
}

// ===========================================================================
// Separate bodies re-sized one by one (resize_bodies).

// A 10-box of 12 triangles the rule keeps and a 0.1 x 0.2 x 0.3 one it
// re-meshes (uneven): each gets its own verdict and size, the small one
// exactly what it gets alone, the large one untouched. As one surface both
// got the large one's size, the small one none of its own.
TEST(ResizeBodies, EachBodyGetsItsOwnRuleAndSize) {
  const SurfaceMesh large = coarse_box(10, 10, 10);
  const SurfaceMesh small = coarse_box(0.1, 0.2, 0.3);
  const SurfaceMesh both = testing::merged(large, testing::shifted(small, {20, 0, 0}));
  ResizeInfo info;
  Result<SurfaceMesh> r = resize_bodies(both, {}, &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_TRUE(info.resized) << info.reason;
  ASSERT_EQ(info.body_sizes.size(), 2u);
  EXPECT_EQ(info.body_sizes[0], 0.0);  // kept
  EXPECT_EQ(info.body_rule_sizes[0], 10.0);
  EXPECT_GT(info.body_sizes[1], 0.0);
  EXPECT_EQ(info.target_size, 0.0);  // the largest body's: kept
  EXPECT_NE(info.reason.find("each of the 2 bodies by itself: body 0 (12 triangles) kept: "),
            std::string::npos)
      << info.reason;

  ResizeInfo alone;
  Result<SurfaceMesh> s = resize_surface(testing::shifted(small, {20, 0, 0}), {}, &alone);
  ASSERT_TRUE(s.ok());
  ASSERT_TRUE(alone.resized);
  EXPECT_EQ(info.body_sizes[1], alone.target_size);
  ASSERT_EQ(r->triangles.size(), 12 + s->triangles.size());
  for (std::size_t v = 0; v < 8; ++v) EXPECT_EQ(r->vertices[v], large.vertices[v]);
  for (std::size_t v = 0; v < s->vertices.size(); ++v)
    EXPECT_EQ(r->vertices[8 + v], s->vertices[v]);
  EXPECT_TRUE(validate_surface(*r).ok());

  // As one surface: one size for both.
  ResizeInfo whole;
  Result<SurfaceMesh> w = resize_surface(both, {}, &whole);
  ASSERT_TRUE(w.ok());
  EXPECT_TRUE(whole.body_sizes.empty());
  EXPECT_NE(whole.target_size, alone.target_size);
}

// Forced with a scale (the finer retries), each body at its rule's size times
// it; a size the user gives is one size for every body.
TEST(ResizeBodies, AScaleHalvesEachBodysOwnSizeAndAGivenSizeIsOneForAll) {
  const SurfaceMesh both =
      testing::merged(coarse_box(10, 10, 10), testing::shifted(coarse_box(2, 2, 2), {20, 0, 0}));
  ResizeOptions half;
  half.force = true;
  half.size_scale = 0.5;
  ResizeInfo info;
  Result<SurfaceMesh> r = resize_bodies(both, half, &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(info.body_sizes.size(), 2u);
  EXPECT_EQ(info.body_rule_sizes, (std::vector<double>{10.0, 2.0}));
  EXPECT_EQ(info.body_sizes, (std::vector<double>{5.0, 1.0}));
  EXPECT_EQ(info.target_size, 5.0);
  EXPECT_TRUE(validate_surface(*r).ok());

  ResizeOptions given;
  given.force = true;
  given.target_size = 1.0;
  ResizeInfo one;
  ASSERT_TRUE(resize_bodies(both, given, &one).ok());
  EXPECT_TRUE(one.body_sizes.empty());
  EXPECT_EQ(one.target_size, 1.0);
}

// A 40-long slab along x whose top is a shallow V (each half 0.3° off the
// level: a crease at y = 0 that is no feature edge), of 16 triangles, which
// the rule re-meshes (uneven, at about 5), and over the crease a 3 x `width`
// x 2 box `gap` above it. Re-meshed at its own size, the slab's triangles
// across the crease rise above it by up to about 0.013; at a finer size, less.
SurfaceMesh slab_with_a_box_over_its_crease(double gap, double width) {
  const double rise = 5 * std::tan(0.3 * std::numbers::pi / 180);
  const std::array<std::array<double, 2>, 5> section = {
      {{-5, 0}, {5, 0}, {5, 2 + rise}, {0, 2}, {-5, 2 + rise}}};  // (y, z), anticlockwise
  SurfaceMesh slab;
  for (double x : {0.0, 40.0})
    for (const auto& [y, z] : section) slab.vertices.push_back({x, y, z});
  for (int k : {0, 1, 4})  // the ends: fans from the crease's ends
    for (int end = 0; end < 2; ++end)
      testing::add_oriented(slab, 5 * end + 3, 5 * end + k, 5 * end + (k + 1) % 5,
                            {end ? 1.0 : -1.0, 0, 0});
  for (int k = 0; k < 5; ++k) {  // the sides, outward from the section
    const int n = (k + 1) % 5;
    const Vec3 out{0, section[n][1] - section[k][1], section[k][0] - section[n][0]};
    testing::add_oriented(slab, k, n, 5 + n, out);
    testing::add_oriented(slab, k, 5 + n, 5 + k, out);
  }
  return testing::merged(slab,
                         testing::shifted(coarse_box(3, width, 2), {15, -width / 2, 2 + gap}));
}

// Bodies re-meshed one by one that intersect each other are re-sized as one
// surface instead, at one finer size; when that fails too, the error says
// both, and the pipeline keeps the input with that reason. With a forced size
// (the finer retries) they are an error.
TEST(ResizeBodies, BodiesReMeshedIntoEachOtherAreTriedAsOneSurface) {
  // 0.0126 above the crease: clear of the slab re-meshed by itself.
  ResizeInfo apart;
  const SurfaceMesh clear = slab_with_a_box_over_its_crease(0.0126, 2);
  ASSERT_TRUE(validate_surface(clear).ok());
  ASSERT_TRUE(resize_bodies(clear, {}, &apart).ok());
  EXPECT_EQ(apart.reason.rfind("each of the 2 bodies by itself", 0), 0u) << apart.reason;
  ASSERT_EQ(apart.body_sizes.size(), 2u);

  // 0.0084 above: the slab re-meshed at its own size rises into the box; as
  // one surface, at the finer size of both, it does not.
  const SurfaceMesh close = slab_with_a_box_over_its_crease(0.0084, 2);
  ASSERT_TRUE(validate_surface(close).ok());
  ResizeInfo info;
  Result<SurfaceMesh> r = resize_bodies(close, {}, &info);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(info.resized);
  EXPECT_EQ(info.reason.rfind("the bodies re-meshed one by one intersect each other, so re-sized "
                              "as one surface: ",
                              0),
            0u)
      << info.reason;
  EXPECT_TRUE(info.body_sizes.empty());  // one size, the whole surface's
  EXPECT_LT(info.target_size, apart.body_sizes[0]);
  EXPECT_TRUE(validate_surface(*r).ok());
  Result<SurfaceMesh> whole = resize_surface(close, {}, nullptr);
  ASSERT_TRUE(whole.ok());
  EXPECT_EQ(r->vertices, whole->vertices);
  EXPECT_EQ(r->triangles, whole->triangles);

  ResizeOptions forced;
  forced.force = true;
  Result<SurfaceMesh> f = resize_bodies(close, forced, nullptr);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.status().message(), "the bodies re-meshed one by one intersect each other");

  // A box 3 wide: as one surface the size is too coarse for it as well.
  const SurfaceMesh wide = slab_with_a_box_over_its_crease(0.0084, 3);
  ASSERT_TRUE(validate_surface(wide).ok());
  Result<SurfaceMesh> as_one = resize_surface(wide, {}, nullptr);
  ASSERT_FALSE(as_one.ok());
  Result<SurfaceMesh> w = resize_bodies(wide, {}, nullptr);
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.status().message(),
            "the bodies re-meshed one by one intersect each other, and re-sized as one surface: " +
                as_one.status().message());
  Result<Analysis> a = analyze_surface(wide);
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_FALSE(a->resize_info.resized);
  EXPECT_EQ(a->resize_info.reason, "re-meshing failed, input kept: " + w.status().message());
}

// The pipeline re-sizes separate bodies one by one and halves each from its
// own size when the result is not clean: a 10-box and a 2-box of 12
// triangles each end clean at 5 and 1. A body with a cavity stays one
// surface (ABoxWithACavityIsHalvedTwice).
TEST(ResizeBodies, ThePipelineHalvesEachBodyFromItsOwnSize) {
  const SurfaceMesh both =
      testing::merged(coarse_box(10, 10, 10), testing::shifted(coarse_box(2, 2, 2), {20, 0, 0}));
  Result<Analysis> a = analyze_surface(both);
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_EQ(a->validation.shells, 2);
  const FinerRetry& f = a->finer_retry;
  EXPECT_EQ(f.from_size, 10.0);  // the largest body's
  EXPECT_EQ(f.runs, 1);
  EXPECT_TRUE(f.kept);
  EXPECT_EQ(f.kept_size, 5.0);
  EXPECT_EQ(a->resize_info.body_sizes, (std::vector<double>{5.0, 1.0}));
  EXPECT_NE(
      a->resize_info.reason.find("left: re-meshed finer, each body at 0.5 of its rule's size"),
      std::string::npos)
      << a->resize_info.reason;
  EXPECT_EQ(make_report(*a)["clean"], true);
  EXPECT_EQ(make_report(*a)["surface"]["body_sizes"], (std::vector<double>{5.0, 1.0}));
}

}  // namespace
}  // namespace hexsort
