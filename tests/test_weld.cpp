// Welding of cracks (src/weld.h) and what the validation says of them.
#include <gtest/gtest.h>

#include <string>

#include "geometry.h"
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
  EXPECT_EQ(crack_width(box, 100.0), 0.0);  // a hole, not a crack
}

TEST(Weld, CrackWidthIsTheWidestGapAndZeroForAHole) {
  const SurfaceMesh box = testing::box_surface(4, 3, 2, 0.5);
  EXPECT_EQ(crack_width(box, 1.0), 0.0);  // closed
  const SurfaceMesh crack = testing::cracked_top(box, 3e-6);
  EXPECT_NEAR(crack_width(crack, 1e-3), 3e-6, 1e-12);
  EXPECT_EQ(crack_width(crack, 1e-6), 0.0);  // wider than the limit
}

TEST(Weld, IsDeterministic) {
  const SurfaceMesh crack = testing::cracked_top(testing::box_surface(4, 3, 2, 0.5), 1e-6);
  const SurfaceMesh a = weld_open_edges(crack, 2e-6);
  const SurfaceMesh b = weld_open_edges(crack, 2e-6);
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_EQ(a.triangles, b.triangles);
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

  SurfaceMesh holed = box;
  holed.triangles.pop_back();
  const Status h = validate_surface(holed).status();
  ASSERT_FALSE(h.ok());
  EXPECT_EQ(h.message().find("weld"), std::string::npos) << h.message();
}

}  // namespace
}  // namespace hexsort
