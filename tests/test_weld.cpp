// Welding of cracks (src/weld.h) and what the validation says of them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include "geometry.h"
#include "pipeline.h"
#include "shapes.h"
#include "surface.h"
#include "weld.h"

namespace hexsort {
namespace {

TEST(Weld, ACrackBetweenSeparatelyExportedFacesIsClosedExactly) {
  const SurfaceMesh box = testing::box_surface(4, 3, 2, 0.5);
  const SurfaceMesh crack = testing::cracked_top(box, 1e-6);
  ASSERT_GT(crack.vertices.size(), box.vertices.size());
  ASSERT_FALSE(validate_surface(crack).ok());

  WeldInfo info;
  const SurfaceMesh welded = remove_unused_vertices(weld_open_edges(crack, 2e-6, &info));
  EXPECT_EQ(info.tolerance, 2e-6);
  EXPECT_GT(info.open_edges_before, 0);
  EXPECT_EQ(info.open_edges_after, 0);
  EXPECT_EQ(info.merged_vertices, static_cast<int>(crack.vertices.size() - box.vertices.size()));
  EXPECT_EQ(info.dropped_triangles, 0);
  // The copies went into the originals: the box itself, vertex for vertex.
  EXPECT_EQ(welded.vertices, box.vertices);
  EXPECT_EQ(welded.triangles, box.triangles);
  EXPECT_TRUE(validate_surface(welded).ok());
}

TEST(Weld, BelowTheCrackWidthOrOnAClosedSurfaceNothingMoves) {
  const SurfaceMesh box = testing::box_surface(4, 3, 2, 0.5);
  const SurfaceMesh crack = testing::cracked_top(box, 1e-6);
  WeldInfo info;
  const SurfaceMesh same = weld_open_edges(crack, 0.5e-6, &info);
  EXPECT_EQ(info.merged_vertices, 0);
  EXPECT_EQ(info.open_edges_after, info.open_edges_before);
  EXPECT_EQ(same.triangles, crack.triangles);
  // A closed surface has no open edge: even a large tolerance changes nothing.
  const SurfaceMesh closed = weld_open_edges(box, 10.0, &info);
  EXPECT_EQ(info.open_edges_before, 0);
  EXPECT_EQ(info.merged_vertices, 0);
  EXPECT_EQ(closed.triangles, box.triangles);
}

// Two vertices an edge joins are never merged (that would collapse the edge),
// and vertices on no open edge stay put whatever the tolerance.
TEST(Weld, NeverCollapsesAnEdgeNorTouchesClosedParts) {
  SurfaceMesh box = testing::box_surface(4, 3, 2, 0.5);
  box.triangles.pop_back();  // a hole of three short edges
  WeldInfo info;
  const SurfaceMesh welded = weld_open_edges(box, 100.0, &info);
  EXPECT_EQ(info.open_edges_before, 3);
  EXPECT_EQ(info.merged_vertices, 0);  // the hole's three corners are joined pairwise
  EXPECT_EQ(welded.triangles, box.triangles);
  EXPECT_FALSE(crack_width(box, 100.0));  // a hole, not a crack
}

TEST(Weld, CrackWidthIsTheWidestGapAndZeroForAHole) {
  const SurfaceMesh box = testing::box_surface(4, 3, 2, 0.5);
  EXPECT_FALSE(crack_width(box, 1.0));  // closed
  const SurfaceMesh crack = testing::cracked_top(box, 3e-6);
  ASSERT_TRUE(crack_width(crack, 1e-3));
  EXPECT_NEAR(*crack_width(crack, 1e-3), 3e-6, 1e-12);
  EXPECT_FALSE(crack_width(crack, 1e-6));  // wider than the limit
}

// Every vertex of `part` is one of `whole`'s.
bool vertices_within(const SurfaceMesh& part, const SurfaceMesh& whole) {
  const std::set<Vec3> all(whole.vertices.begin(), whole.vertices.end());
  return std::all_of(part.vertices.begin(), part.vertices.end(),
                     [&](const Vec3& p) { return all.count(p) > 0; });
}

// The top's copies merge into the sides' vertices, then each rim edge the
// top divides at its midpoint is split there on the sides' side too.
TEST(Weld, TJunctionsAreSplitAndTheSurfaceCloses) {
  const SurfaceMesh box = testing::box_surface(4, 3, 2, 0.5);
  const SurfaceMesh crack = testing::cracked_top(box, 1e-6);
  const SurfaceMesh t = testing::t_junction_top(box, 1e-6);
  const int midpoints = static_cast<int>(t.vertices.size() - crack.vertices.size());
  ASSERT_GT(midpoints, 0);
  ASSERT_FALSE(validate_surface(t).ok());

  WeldInfo info;
  const SurfaceMesh welded = remove_unused_vertices(weld_open_edges(t, 2e-6, &info));
  EXPECT_EQ(info.merged_vertices, static_cast<int>(crack.vertices.size() - box.vertices.size()));
  EXPECT_EQ(info.split_edges, midpoints);  // one midpoint an edge
  EXPECT_EQ(info.t_junction_vertices, midpoints);
  EXPECT_EQ(info.open_edges_after, 0);
  EXPECT_EQ(welded.vertices.size(), box.vertices.size() + static_cast<std::size_t>(midpoints));
  EXPECT_EQ(welded.triangles.size(),
            box.triangles.size() + 2 * static_cast<std::size_t>(midpoints));
  EXPECT_TRUE(vertices_within(welded, t));
  EXPECT_TRUE(validate_surface(welded).ok());

  // Below the offset nothing merges, so no T-junction is found either.
  weld_open_edges(t, 0.5e-6, &info);
  EXPECT_EQ(info.merged_vertices, 0);
  EXPECT_EQ(info.split_edges, 0);
  EXPECT_EQ(info.open_edges_after, info.open_edges_before);
}

// Boxes of other sizes, grids and jitters, their tops cracked with
// T-junctions at offsets across three decades: a weld of twice the offset
// closes every one, and the welded surface passes the validation.
TEST(Weld, TJunctionBoxesOfManyShapesAllClose) {
  int cases = 0;
  for (std::uint64_t seed : {3u, 5u, 9u})
    for (double h : {0.5, 0.8, 1.3})
      for (double offset : {1e-7, 1e-6, 1e-5}) {
        SCOPED_TRACE(::testing::Message()
                     << "seed " << seed << ", h " << h << ", offset " << offset);
        const SurfaceMesh t =
            testing::t_junction_top(testing::box_surface(6, 4, 3, h, seed), offset);
        WeldInfo info;
        const SurfaceMesh welded = remove_unused_vertices(weld_open_edges(t, 2 * offset, &info));
        EXPECT_GT(info.split_edges, 0);
        EXPECT_EQ(info.open_edges_after, 0);
        EXPECT_TRUE(vertices_within(welded, t));
        const auto v = validate_surface(welded);
        EXPECT_TRUE(v.ok()) << v.status().message();
        ++cases;
      }
  EXPECT_EQ(cases, 27);
}

// A search for T-junctions that runs out of candidates splits nothing and
// says so; with room enough the same surface closes.
TEST(Weld, ASearchThatGivesUpSplitsNothing) {
  const SurfaceMesh t = testing::t_junction_top(testing::box_surface(4, 3, 2, 0.5), 1e-6);
  WeldInfo info;
  weld_open_edges(t, 2e-6, &info, 10);
  EXPECT_TRUE(info.t_junction_search_stopped);
  EXPECT_EQ(info.split_edges, 0);
  EXPECT_GT(info.merged_vertices, 0);  // the merge is no search
  EXPECT_GT(info.open_edges_after, 0);
  weld_open_edges(t, 2e-6, &info);
  EXPECT_FALSE(info.t_junction_search_stopped);
  EXPECT_EQ(info.open_edges_after, 0);
}

// The analysis's refusal says why the weld did not close the surface when
// its search gave up.
TEST(Weld, TheRefusalSaysTheSearchGaveUp) {
  const SurfaceMesh t = testing::t_junction_top(testing::box_surface(4, 3, 2, 0.5), 1e-6);
  PipelineOptions options;
  options.weld_tolerance = 2e-6;
  options.weld_search_limit = 10;
  Result<Analysis> a = analyze_surface(t, options);
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.status().code(), ErrorCode::kBadInput);
  EXPECT_NE(a.status().message().find("open surface"), std::string::npos) << a.status().message();
  EXPECT_NE(a.status().message().find("--weld gave up its search for T-junctions"),
            std::string::npos)
      << a.status().message();
  options.weld_search_limit = kWeldSearchLimit;
  Result<Analysis> b = analyze_surface(t, options);
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_FALSE(b->weld.t_junction_search_stopped);
}

// Three triangles of a plane: the upper one's long edge (a, b) has the
// lower two's vertex m on it, which the upper one does not have.
SurfaceMesh t_junction(const Vec3& m, const Vec3& c) {
  SurfaceMesh s;
  s.vertices = {{0, 0, 0}, {2, 0, 0}, c, {1, -1, 0}, m};
  s.triangles = {{0, 1, 2}, {0, 3, 4}, {4, 3, 1}};
  return s;
}

TEST(Weld, AVertexOnAnEdgeSplitsIt) {
  WeldInfo info;
  const SurfaceMesh split = weld_open_edges(t_junction({1, 0, 0}, {1, 1, 0}), 0.1, &info);
  EXPECT_EQ(info.merged_vertices, 0);
  EXPECT_EQ(info.split_edges, 1);
  EXPECT_EQ(info.open_edges_before, 7);
  EXPECT_EQ(info.open_edges_after, 4);  // the outline of the three
  EXPECT_EQ(split.triangles, (std::vector<Tri>{{0, 4, 2}, {4, 1, 2}, {0, 3, 4}, {4, 3, 1}}));
}

// Copies and midpoints exactly where the other side's vertices and edges are:
// a crack of width 0 (rounding aside), which the validation still names a
// weld for, one that closes it.
TEST(Weld, ACrackOfWidthZeroHasAWeldToo) {
  const SurfaceMesh exact = testing::t_junction_top(testing::box_surface(4, 3, 2, 0.5), 0.0);
  ASSERT_TRUE(crack_width(exact, 0.1));
  EXPECT_LT(*crack_width(exact, 0.1), 1e-15);
  const Status s = validate_surface(exact).status();
  ASSERT_FALSE(s.ok());
  const std::size_t at = s.message().find("(--weld ");
  ASSERT_NE(at, std::string::npos) << s.message();
  WeldInfo info;
  weld_open_edges(exact, std::stod(s.message().substr(at + 9)), &info);
  EXPECT_GT(info.split_edges, 0);
  EXPECT_EQ(info.open_edges_after, 0);
}

// Both sides divide the edge from (0, 0) to (3, 0), each where the other does
// not: the upper at p = (1, 0), the lower at q = (2, 0). Each is split at the
// other's vertex, and the pieces then match: only the outline stays open.
TEST(Weld, BothSidesDividingAnEdgeDifferentlySplitEachOther) {
  SurfaceMesh s;
  //            a: 0       p: 1       b: 2       q: 3       c: 4          d: 5
  s.vertices = {{0, 0, 0}, {1, 0, 0}, {3, 0, 0}, {2, 0, 0}, {1.5, 1, 0}, {1.5, -1, 0}};
  s.triangles = {{0, 1, 4}, {1, 2, 4}, {3, 0, 5}, {2, 3, 5}};
  WeldInfo info;
  const SurfaceMesh split = weld_open_edges(s, 0.1, &info);
  EXPECT_EQ(info.merged_vertices, 0);
  EXPECT_EQ(info.split_edges, 2);
  EXPECT_EQ(info.t_junction_vertices, 2);
  EXPECT_EQ(info.open_edges_before, 8);
  EXPECT_EQ(info.open_edges_after, 4);
  EXPECT_EQ(split.triangles,
            (std::vector<Tri>{{0, 1, 4}, {1, 3, 4}, {3, 2, 4}, {3, 1, 5}, {1, 0, 5}, {2, 3, 5}}));
}

// m is within the tolerance of the edge, but the fan at it would turn the
// thin upper triangle over: nothing is split.
TEST(Weld, ASplitNeverTurnsATriangleOver) {
  WeldInfo info;
  const SurfaceMesh same = weld_open_edges(t_junction({1, 0.05, 0}, {1.5, 0.01, 0}), 0.06, &info);
  EXPECT_EQ(info.split_edges, 0);
  EXPECT_EQ(info.open_edges_after, info.open_edges_before);
  EXPECT_EQ(same.triangles, t_junction({1, 0.05, 0}, {1.5, 0.01, 0}).triangles);
  // Nearer than the tolerance to an end of the edge, m is no T-junction.
  weld_open_edges(t_junction({0.05, 0, 0}, {1, 1, 0}), 0.06, &info);
  EXPECT_EQ(info.split_edges, 0);
}

// Coordinates near the largest doubles, whose differences overflow: the
// weld ends (no cube count overflows into a loop without end) and changes
// nothing it cannot measure.
TEST(Weld, CoordinatesNearTheLargestDoublesEnd) {
  SurfaceMesh s = t_junction({1, 0, 0}, {1, 1, 0});
  for (Vec3& p : s.vertices)
    for (double& x : p) x = (x - 1) * 0.9e308;  // from -0.9e308 to 0.9e308
  WeldInfo info;
  const SurfaceMesh out = weld_open_edges(s, 1e307, &info);
  EXPECT_EQ(info.open_edges_before, 7);
  EXPECT_LE(info.open_edges_after, info.open_edges_before);
  EXPECT_GE(out.triangles.size(), s.triangles.size());
  EXPECT_FALSE(crack_width(s, 1e307).has_value() && std::isnan(*crack_width(s, 1e307)));
}

// One open edge across the whole part among edges a ten-thousandth of a
// billionth of it: the grid's first cubes are 1e-12 of the part, so the long
// edge overlaps 1e36 of them, a count past any integer: it goes up a level
// instead, and the weld ends.
TEST(Weld, AnEdgeAcrossTrillionsOfCubesEnds) {
  SurfaceMesh s;
  s.vertices = {{0, 0, 0}, {1, 1, 1}, {0, 1, 0}};
  s.triangles = {{0, 1, 2}};
  for (int i = 0; i < 5; ++i) {  // tiny triangles, apart from each other
    const int base = static_cast<int>(s.vertices.size());
    const double x = 0.1 * (i + 1);
    s.vertices.push_back({x, 0.5, 0.2});
    s.vertices.push_back({x + 1e-13, 0.5, 0.2});
    s.vertices.push_back({x, 0.5 + 1e-13, 0.2});
    s.triangles.push_back({base, base + 1, base + 2});
  }
  WeldInfo info;
  const SurfaceMesh out = weld_open_edges(s, 1e-14, &info);
  EXPECT_EQ(info.open_edges_before, 18);
  EXPECT_EQ(info.split_edges, 0);
  EXPECT_EQ(out.triangles, s.triangles);
}

// One long edge with a hundred vertices of a fine side on it: one fan of a
// hundred and one triangles.
TEST(Weld, ALongEdgeBesideAFineSideSplitsAtEveryVertex) {
  SurfaceMesh s;
  s.vertices = {{0, 0, 0}, {100, 0, 0}, {50, 50, 0}, {50, -50, 0}};
  s.triangles = {{0, 1, 2}};
  int previous = 0;
  for (int i = 1; i <= 101; ++i) {
    const int next = i == 101 ? 1 : static_cast<int>(s.vertices.size());
    if (i < 101) s.vertices.push_back({100.0 * i / 101, 1e-9 * (i % 3), 0});
    s.triangles.push_back({previous, 3, next});
    previous = next;
  }
  // Along x, and turned onto a diagonal, where the long edge's box holds
  // every vertex near it: only the cubes along the edge are searched.
  SurfaceMesh turned = s;
  for (Vec3& p : turned.vertices)
    p = {0.6 * p[0] - 0.8 * p[1], 0.48 * p[0] + 0.36 * p[1] + 0.8 * p[2],
         -0.64 * p[0] - 0.48 * p[1] + 0.6 * p[2]};
  for (const SurfaceMesh& m : {s, turned}) {
    WeldInfo info;
    const SurfaceMesh split = weld_open_edges(m, 1e-6, &info);
    EXPECT_EQ(info.split_edges, 1);
    EXPECT_EQ(info.t_junction_vertices, 100);
    EXPECT_EQ(info.open_edges_after, 4);
    EXPECT_EQ(split.triangles.size(), 202u);
  }
}

TEST(Weld, IsDeterministic) {
  const SurfaceMesh crack = testing::cracked_top(testing::box_surface(4, 3, 2, 0.5), 1e-6);
  const SurfaceMesh a = weld_open_edges(crack, 2e-6);
  const SurfaceMesh b = weld_open_edges(crack, 2e-6);
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_EQ(a.triangles, b.triangles);
  const SurfaceMesh t = testing::t_junction_top(testing::box_surface(4, 3, 2, 0.5), 1e-6);
  EXPECT_EQ(weld_open_edges(t, 2e-6).triangles, weld_open_edges(t, 2e-6).triangles);
}

// The validation of a cracked surface says that welding closes it, with a
// tolerance that does; of a surface with a real hole it says nothing of it.
TEST(Weld, TheOpenSurfaceMessageNamesTheWeldThatClosesACrack) {
  const SurfaceMesh box = testing::box_surface(4, 3, 2, 0.5);
  const SurfaceMesh crack = testing::cracked_top(box, 1.234e-6);
  const Status s = validate_surface(crack).status();
  ASSERT_FALSE(s.ok());
  const std::string m = s.message();
  EXPECT_NE(m.find("open surface: edge ("), std::string::npos) << m;
  EXPECT_NE(
      m.find(
          "; every vertex of an open edge is within 1.2e-06 of another: a crack between separately "
          "exported faces, which welding them closes (--weld 1.3e-06)"),
      std::string::npos)
      << m;
  WeldInfo info;
  weld_open_edges(crack, 1.3e-6, &info);
  EXPECT_EQ(info.open_edges_after, 0);

  // With T-junctions it says so, and the weld it names closes those too.
  const Status t = validate_surface(testing::t_junction_top(box, 1.234e-6)).status();
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.message().find("; every vertex of an open edge is within 1.2e-06 of another or of an "
                             "open edge: a crack between separately exported faces that divide "
                             "their shared edges differently, which welding them closes (--weld "
                             "1.3e-06)"),
            std::string::npos)
      << t.message();

  SurfaceMesh holed = box;
  holed.triangles.pop_back();
  const Status h = validate_surface(holed).status();
  ASSERT_FALSE(h.ok());
  EXPECT_EQ(h.message().find("weld"), std::string::npos) << h.message();
}

}  // namespace
}  // namespace hexsort
