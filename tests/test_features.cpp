// Stage 2 feature edges: dihedral threshold, convexity, corners, on surfaces
// built here or by tests/shapes.h.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "feature_edges.h"
#include "io.h"
#include "shapes.h"
#include "surface.h"

namespace hexsort {
namespace {

using testing::coarse_box;

// The L-shaped prism {(0,0) (2,0) (2,1) (1,1) (1,2) (0,2)} x [0, 1]: one concave
// vertical edge, at (1, 1).
SurfaceMesh l_shape() {
  const double xy[6][2] = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  SurfaceMesh m;
  for (int z = 0; z < 2; ++z)
    for (const auto& p : xy) m.vertices.push_back({p[0], p[1], static_cast<double>(z)});
  // Caps: fans from corner (0, 0), which sees the whole L.
  for (int i = 1; i + 1 < 6; ++i) {
    testing::add_oriented(m, 0, i, i + 1, {0, 0, -1});
    testing::add_oriented(m, 6, 6 + i, 6 + i + 1, {0, 0, 1});
  }
  for (int i = 0; i < 6; ++i) {
    const int j = (i + 1) % 6;
    // Outward normal of side (i, j) of the counter-clockwise L: (dy, -dx).
    const Vec3 out{xy[j][1] - xy[i][1], xy[i][0] - xy[j][0], 0};
    testing::add_oriented(m, i, j, 6 + j, out);
    testing::add_oriented(m, i, 6 + j, 6 + i, out);
  }
  return m;
}

// Both endpoints of (a, b) on one edge of the box [0, l]^3: two coordinates
// shared and at a bound.
bool on_box_edge(const SurfaceMesh& m, int a, int b, const Vec3& l) {
  int fixed = 0;
  for (std::size_t d = 0; d < 3; ++d) {
    const double x = m.vertices[a][d], y = m.vertices[b][d];
    if (x == y && (x == 0.0 || x == l[d])) ++fixed;
  }
  return fixed >= 2;
}

TEST(Features, CoarseBoxHasItsTwelveEdgesAllConvex) {
  const SurfaceMesh m = coarse_box(4, 3, 2);
  ASSERT_TRUE(validate_surface(m).ok());
  const FeatureEdges f = find_feature_edges(m);
  ASSERT_EQ(f.edges.size(), 12u);  // the six face diagonals are flat
  EXPECT_EQ(f.num_convex(), 12);
  EXPECT_EQ(f.num_concave(), 0);
  EXPECT_EQ(f.num_corners(), 8);
  for (std::size_t e = 0; e < f.edges.size(); ++e) {
    EXPECT_LT(f.edges[e][0], f.edges[e][1]);
    EXPECT_NEAR(f.angle[e], 90.0, 1e-9);
    EXPECT_TRUE(on_box_edge(m, f.edges[e][0], f.edges[e][1], {4, 3, 2}));
  }
  EXPECT_TRUE(std::is_sorted(f.edges.begin(), f.edges.end()));
  for (int v = 0; v < 8; ++v) {
    EXPECT_EQ(f.degree[v], 3);
    EXPECT_TRUE(f.corner[v]);
    EXPECT_TRUE(f.feature_vertex[v]);
  }
}

TEST(Features, GriddedBoxEdgesAreTheBoxEdgeSegments) {
  // 10 x 8 x 6 at h = 2: 5 + 4 + 3 segments along each of the 4 edges per axis.
  const SurfaceMesh m = testing::box_surface(10, 8, 6, 2.0);
  const FeatureEdges f = find_feature_edges(m);
  ASSERT_EQ(f.edges.size(), 4u * (5 + 4 + 3));
  EXPECT_EQ(f.num_convex(), static_cast<int>(f.edges.size()));
  for (const auto& [a, b] : f.edges) EXPECT_TRUE(on_box_edge(m, a, b, {10, 8, 6})) << a << " " << b;
  EXPECT_EQ(f.num_corners(), 8);
  for (std::size_t v = 0; v < m.vertices.size(); ++v) {
    const Vec3& p = m.vertices[v];
    int bounds = 0;
    for (std::size_t d = 0; d < 3; ++d) bounds += p[d] == 0.0 || p[d] == (d == 0 ? 10 : d == 1 ? 8 : 6);
    EXPECT_EQ(f.corner[v] != 0, bounds == 3) << v;
    EXPECT_EQ(f.feature_vertex[v] != 0, bounds >= 2) << v;
    if (f.feature_vertex[v] && !f.corner[v]) {
      EXPECT_EQ(f.degree[v], 2);
    }
  }
}

TEST(Features, LShapeHasOneConcaveEdge) {
  const SurfaceMesh m = l_shape();
  ASSERT_TRUE(validate_surface(m).ok()) << validate_surface(m).status().message();
  const FeatureEdges f = find_feature_edges(m);
  ASSERT_EQ(f.edges.size(), 18u);  // 6 vertical, 6 on each cap
  ASSERT_EQ(f.num_concave(), 1);
  for (std::size_t e = 0; e < f.edges.size(); ++e) {
    if (f.convex[e]) continue;
    const Vec3& p = m.vertices[f.edges[e][0]];
    const Vec3& q = m.vertices[f.edges[e][1]];
    EXPECT_EQ(p[0], 1.0);
    EXPECT_EQ(p[1], 1.0);
    EXPECT_EQ(q[0], 1.0);
    EXPECT_EQ(q[1], 1.0);
    EXPECT_NEAR(f.angle[e], 90.0, 1e-9);
  }
  EXPECT_EQ(f.num_corners(), 12);
  // Reversed orientation (inside out) swaps convex and concave.
  SurfaceMesh inside_out = m;
  for (Tri& t : inside_out.triangles) std::swap(t[1], t[2]);
  const FeatureEdges g = find_feature_edges(inside_out);
  EXPECT_EQ(g.edges, f.edges);
  EXPECT_EQ(g.num_concave(), 17);
}

// One vertex at a time, from its triangles alone, the concave feature
// vertices are find_feature_edges' own: on the L (one concave edge), inside
// out (17), on the heatsink fin (its root's valleys) and at two thresholds.
TEST(Features, ConcaveVertexAloneAgreesWithTheWholeSurface) {
  SurfaceMesh inside_out = l_shape();
  for (Tri& t : inside_out.triangles) std::swap(t[1], t[2]);
  auto fin = read_surface(std::string(HEXSORT_DATA_DIR) + "/fin_small.stl");
  ASSERT_TRUE(fin.ok()) << fin.status().message();
  const std::vector<SurfaceMesh> meshes = {l_shape(), inside_out, *fin};
  std::vector<int> concave_vertices(meshes.size(), 0);  // at 30 deg
  for (std::size_t i = 0; i < meshes.size(); ++i)
    for (double angle : {30.0, 60.0}) {
      const SurfaceMesh& m = meshes[i];
      const FeatureEdges f = find_feature_edges(m, angle);
      std::vector<char> expected(m.vertices.size(), 0);
      for (std::size_t e = 0; e < f.edges.size(); ++e)
        if (!f.convex[e]) expected[f.edges[e][0]] = expected[f.edges[e][1]] = 1;
      const FlatGraph around = vertex_triangles(m);
      for (std::size_t v = 0; v < m.vertices.size(); ++v) {
        ASSERT_EQ(on_concave_feature_edge(m, around, static_cast<int>(v), angle), expected[v] == 1)
            << "mesh " << i << " vertex " << v << " at " << angle << " deg";
        if (angle == 30.0) concave_vertices[i] += expected[v];
      }
    }
  EXPECT_EQ(concave_vertices[0], 2);   // the L's one valley
  EXPECT_EQ(concave_vertices[1], 12);  // inside out: every vertex
  EXPECT_GT(concave_vertices[2], 0);   // the fin's root
}

TEST(Features, ThresholdDecides) {
  const SurfaceMesh m = coarse_box(1, 1, 1);
  EXPECT_EQ(find_feature_edges(m, 89.0).edges.size(), 12u);
  EXPECT_EQ(find_feature_edges(m, 91.0).edges.size(), 0u);
  // Below the threshold nothing is a feature, so no vertex is a corner.
  const FeatureEdges none = find_feature_edges(m, 91.0);
  EXPECT_EQ(none.num_corners(), 0);
  EXPECT_EQ(none.degree.size(), m.vertices.size());
  // Every edge turns when the threshold is 0 except the flat diagonals.
  EXPECT_EQ(find_feature_edges(m, 0.0).edges.size(), 12u);
}

TEST(Features, TubeRimsAreClosedConvexLoops) {
  const SurfaceMesh m = testing::tube_surface(15, 25, 60, 3.0);
  const FeatureEdges f = find_feature_edges(m);
  EXPECT_GT(f.edges.size(), 0u);
  EXPECT_EQ(f.num_concave(), 0);
  EXPECT_EQ(f.num_corners(), 0);  // four closed loops, every vertex on two edges
  for (const auto& [a, b] : f.edges) {
    EXPECT_TRUE(m.vertices[a][2] == 0.0 || m.vertices[a][2] == 60.0);
    EXPECT_EQ(m.vertices[a][2], m.vertices[b][2]);
  }
}

TEST(Features, FindLooksUpEitherOrder) {
  const SurfaceMesh m = coarse_box(1, 1, 1);
  const FeatureEdges f = find_feature_edges(m);
  for (std::size_t e = 0; e < f.edges.size(); ++e) {
    EXPECT_EQ(f.find(f.edges[e][0], f.edges[e][1]), static_cast<int>(e));
    EXPECT_EQ(f.find(f.edges[e][1], f.edges[e][0]), static_cast<int>(e));
  }
  EXPECT_EQ(f.find(0, 3), -1);  // a face diagonal
}

TEST(Features, Deterministic) {
  const SurfaceMesh m = testing::box_surface(30, 20, 10, 2.0);
  const FeatureEdges a = find_feature_edges(m);
  const FeatureEdges b = find_feature_edges(m);
  EXPECT_EQ(a.edges, b.edges);
  EXPECT_EQ(a.convex, b.convex);
  EXPECT_EQ(a.angle, b.angle);
  EXPECT_EQ(a.corner, b.corner);
}

}  // namespace
}  // namespace hexsort
