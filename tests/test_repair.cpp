// Stage 6 tests: the checked surface edits, and each repair removing the
// degeneracy it targets on a surface that shows it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <future>
#include <optional>

#include "affine.h"
#include "delaunay.h"
#include "feature_edges.h"
#include "geometry.h"
#include "io.h"
#include "pipeline.h"
#include "repair.h"
#include "resize.h"
#include "shapes.h"
#include "surface.h"
#include "surface_edit.h"

namespace hexsort {
namespace {

int degeneracy(const Sorting& s, const std::string& name) {
  auto it = s.degeneracies.find(name);
  return it == s.degeneracies.end() ? 0 : it->second;
}

// A flat 4 × 4 grid of unit squares lifted into a closed slab (grid on top,
// one big fan below) is awkward; an octahedron-like closed surface with a
// refined top is enough for edit checks: a box of 3 × 3 squares per face.
SurfaceMesh small_box() {
  return testing::box_surface(3, 3, 3, 1.0);
}

EditOptions loose() {
  EditOptions o;
  o.tolerance = 1e-9;
  return o;
}

int vertex_near(const SurfaceMesh& m, const Vec3& p) {
  for (std::size_t v = 0; v < m.vertices.size(); ++v) {
    Vec3 d = sub(m.vertices[v], p);
    if (dot(d, d) < 1e-12) return static_cast<int>(v);
  }
  return -1;
}

// An edge between two interior vertices of the top face.
std::pair<int, int> top_interior_edge(const SurfaceMesh& m) {
  for (const Tri& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      int a = t[k], b = t[(k + 1) % 3];
      const Vec3 &p = m.vertices[a], &q = m.vertices[b];
      auto inside = [](const Vec3& x) {
        return x[2] == 3 && x[0] > 0 && x[0] < 3 && x[1] > 0 && x[1] < 3;
      };
      if (inside(p) && inside(q)) return {a, b};
    }
  return {-1, -1};
}

// The neighbours of `a` in the order its triangles list them; `fan`, when
// given, receives the indices of those triangles.
std::vector<int> ring_of(const SurfaceMesh& m, int a, std::vector<int>* fan = nullptr) {
  std::vector<int> ring;
  for (std::size_t f = 0; f < m.triangles.size(); ++f) {
    const Tri& t = m.triangles[f];
    if (!std::count(t.begin(), t.end(), a)) continue;
    if (fan) fan->push_back(static_cast<int>(f));
    for (int v : t)
      if (v != a && std::find(ring.begin(), ring.end(), v) == ring.end()) ring.push_back(v);
  }
  return ring;
}

TEST(RepairEdit, CollapseInFlatFaceKeepsSurfaceValid) {
  SurfaceMesh m = small_box();
  auto features = dihedral_feature_edges(m, 30);
  auto [a, b] = top_interior_edge(m);
  ASSERT_GE(a, 0);
  SurfaceEditor editor(m, features, loose());
  ASSERT_TRUE(editor.collapse(a, b));
  EXPECT_TRUE(editor.locked(b));
  EXPECT_FALSE(editor.collapse(b, a));  // gone, and b is locked for this batch
  EXPECT_EQ(editor.collapse_refusals().at("locked"), 1);
  SurfaceMesh out = editor.result();
  EXPECT_EQ(out.triangles.size(), m.triangles.size() - 2);
  EXPECT_EQ(out.vertices.size(), m.vertices.size() - 1);
  ValidateInfo info;
  auto valid = validate_surface(out, {}, &info);
  ASSERT_TRUE(valid.ok()) << valid.status().message();
  EXPECT_NEAR(info.volume, 27.0, 1e-9);  // a collapse inside a flat face moves nothing
}

TEST(RepairEdit, CornersAndFeatureLinesStay) {
  SurfaceMesh m = small_box();
  auto features = dihedral_feature_edges(m, 30);
  EXPECT_EQ(features.size(), 12u * 3u);  // 12 box edges of 3 segments
  int corner = vertex_near(m, {0, 0, 0});
  ASSERT_GE(corner, 0);
  SurfaceEditor editor(m, features, loose());
  for (const Tri& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      if (t[k] == corner) {
        EXPECT_FALSE(editor.collapse(corner, t[(k + 1) % 3]));
      }
    }
  // A vertex on a box edge may not leave its edge for a face.
  int on_edge = -1, into_face = -1;
  for (const Tri& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      int a = t[k], b = t[(k + 1) % 3];
      const Vec3& p = m.vertices[a];
      if (p[1] == 0 && p[2] == 0 && p[0] > 0 && p[0] < 3 && !features.count(edge_key(a, b))) {
        on_edge = a;
        into_face = b;
      }
    }
  ASSERT_GE(on_edge, 0);
  EXPECT_FALSE(editor.collapse(on_edge, into_face));
  // Each refusal is counted under the check that made it.
  EXPECT_GE(editor.collapse_refusals().at("corner"), 1);
  EXPECT_EQ(editor.collapse_refusals().at("off_feature_line"), 1);
  EXPECT_EQ(editor.collapse_refusals().count("locked"), 0u);
  // A feature edge never flips.
  std::uint64_t k = *features.begin();
  EXPECT_FALSE(editor.flip(edge_key_first(k), edge_key_second(k)));
}

TEST(RepairEdit, CollapseThatWouldLeaveTheSurfaceIsRefused) {
  // Pull one top vertex up: removing it would flatten a bump beyond tolerance.
  SurfaceMesh m = small_box();
  auto [a, b] = top_interior_edge(m);
  m.vertices[a][2] += 0.2;
  auto features = dihedral_feature_edges(m, 30);
  SurfaceEditor editor(m, features, loose());
  EXPECT_FALSE(editor.collapse(a, b));
  EXPECT_EQ(editor.collapse_refusals().at("distance"), 1);
  EditOptions generous;
  generous.tolerance = 0.5;
  SurfaceEditor editor2(m, features, generous);
  EXPECT_TRUE(editor2.collapse(a, b));
}

// The tolerance compares an edit with the surface it edits; the input check
// compares it with the input, here the bumped box itself: flattening the bump
// is within a generous tolerance but not within a tight input limit.
TEST(RepairEdit, CollapseTheInputDistanceRefuses) {
  SurfaceMesh m = small_box();
  auto [a, b] = top_interior_edge(m);
  ASSERT_GE(a, 0);
  m.vertices[a][2] += 0.2;
  auto features = dihedral_feature_edges(m, 30);
  const SurfaceDistance input(m);
  EditOptions o;
  o.tolerance = 0.5;
  EXPECT_TRUE(SurfaceEditor(m, features, o).collapse(a, b));  // the current-surface check allows it
  o.input = &input;
  o.input_limit = 0.01;
  SurfaceEditor checked(m, features, o);
  EXPECT_FALSE(checked.collapse(a, b));
  EXPECT_FALSE(checked.locked(a));  // a refused edit leaves the surface alone
  EXPECT_EQ(checked.edits(), 0);
  o.input_limit = 0.5;
  EXPECT_TRUE(SurfaceEditor(m, features, o).collapse(a, b));
}

// Against an input 0.1 above the top face (a different surface), a split of a
// top edge puts its midpoint 0.1 away, a flip its new diagonal: both refused.
TEST(RepairEdit, FlipAndSplitTheInputDistanceRefuses) {
  SurfaceMesh m = small_box();
  auto features = dihedral_feature_edges(m, 30);
  SurfaceMesh raised = m;
  for (Vec3& p : raised.vertices)
    if (p[2] == 3) p[2] += 0.1;
  const SurfaceDistance input(raised);
  EXPECT_NEAR(input(m.vertices[top_interior_edge(m).first]), 0.1, 1e-12);
  auto [a, b] = top_interior_edge(m);
  EditOptions o = loose();
  o.input = &input;
  o.input_limit = 0.05;
  SurfaceEditor checked(m, features, o);
  EXPECT_FALSE(checked.flip(a, b));
  EXPECT_FALSE(checked.split(a, b));
  EXPECT_EQ(checked.edits(), 0);
  o.input_limit = 0.2;
  SurfaceEditor looser(m, features, o);
  EXPECT_TRUE(looser.flip(a, b));
  auto [c, d] = top_interior_edge(looser.result());
  SurfaceMesh flipped = looser.result();
  EXPECT_TRUE(SurfaceEditor(flipped, features, o).split(c, d));
}

TEST(RepairEdit, FlipAndSplitKeepSurfaceClosed) {
  SurfaceMesh m = small_box();
  auto features = dihedral_feature_edges(m, 30);
  auto [a, b] = top_interior_edge(m);
  SurfaceEditor editor(m, features, loose());
  ASSERT_TRUE(editor.flip(a, b));
  EXPECT_FALSE(editor.flip(a, b));  // locked, and no longer an edge
  SurfaceMesh flipped = editor.result();
  ASSERT_TRUE(validate_surface(flipped).ok());
  SurfaceEditor splitter(flipped, features, loose());
  auto e = top_interior_edge(flipped);
  ASSERT_TRUE(splitter.split(e.first, e.second));
  SurfaceMesh split = splitter.result();
  EXPECT_EQ(split.triangles.size(), flipped.triangles.size() + 2);
  ValidateInfo info;
  ASSERT_TRUE(validate_surface(split, {}, &info).ok());
  EXPECT_NEAR(info.volume, 27.0, 1e-9);
}

// The editor's pool of vertex fans behaves as one vector per vertex: lists
// grown past their room (moved to the pool's end), items removed, lists
// cleared and assigned, vertices added, all in a fixed pseudo-random mix.
TEST(RepairEdit, FanPoolListsMatchVectorsThroughGrowthAndRemoval) {
  const SurfaceMesh m = small_box();
  FanPool pool;
  pool.build(m.triangles, m.vertices.size());
  std::vector<std::vector<int>> model(m.vertices.size());
  for (std::size_t f = 0; f < m.triangles.size(); ++f)
    for (int v : m.triangles[f]) model[v].push_back(static_cast<int>(f));
  testing::Picks picks(12345);
  const auto next = [&](int k) { return picks.below(k); };
  const auto same = [&] {
    if (pool.size() != static_cast<int>(model.size())) return false;
    for (int v = 0; v < pool.size(); ++v) {
      const std::span<const int> got = pool[v];
      if (!std::equal(got.begin(), got.end(), model[v].begin(), model[v].end())) return false;
    }
    return true;
  };
  ASSERT_TRUE(same());
  for (int step = 0; step < 4000; ++step) {
    const int v = next(pool.size()), op = next(10);
    if (op < 5) {  // pushes outnumber removals, so lists outgrow their room
      const int f = next(1000);
      pool.push_back(v, f);
      model[v].push_back(f);
    } else if (op < 8 && !model[v].empty()) {
      const int f = model[v][next(static_cast<int>(model[v].size()))];
      pool.remove(v, f);
      model[v].erase(std::remove(model[v].begin(), model[v].end(), f), model[v].end());
    } else if (op == 8) {
      pool.clear(v);
      model[v].clear();
    } else if (next(4) == 0) {
      EXPECT_EQ(pool.add_vertex(), static_cast<int>(model.size()));
      model.emplace_back();
    } else {
      pool.assign(v, {7, 3, 7});
      model[v] = {7, 3, 7};
    }
    ASSERT_TRUE(same()) << "after step " << step;
  }
}

// Refining the top face in one editor grows its vertices' fans far past the
// pool's spare room; a collapse onto one of them then moves its list while
// the collapsed vertex's list is read. The surface stays closed and valid.
TEST(RepairEdit, RefinedFansThenACollapseKeepTheSurface) {
  const SurfaceMesh m = small_box();
  SurfaceEditor editor(m, {}, loose());
  std::vector<int> top;
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    if (m.vertices[v][2] == 3) top.push_back(static_cast<int>(v));
  const int splits = editor.refine(top, 0.3, 4);
  EXPECT_GT(splits, 100);
  // The collapse of an edge (u, w) on the top face, both vertices off its
  // rim, with the most triangles at w: w's list grows by u's.
  const SurfaceMesh refined = editor.result();
  ValidateInfo info;
  ASSERT_TRUE(validate_surface(refined, {}, &info).ok());
  EXPECT_NEAR(info.volume, 27.0, 1e-9);
  std::vector<int> fan(refined.vertices.size(), 0);
  for (const Tri& t : refined.triangles)
    for (int v : t) ++fan[v];
  EXPECT_GT(*std::max_element(fan.begin(), fan.end()), 8);  // past 6 + 2 spare places
  // The editor's fans still know every triangle (no vertex was removed, so
  // the result's numbering is the editor's): each directed edge's third vertex.
  int known = 0;
  for (const Tri& t : refined.triangles)
    for (int k = 0; k < 3; ++k) known += editor.opposite(t[k], t[(k + 1) % 3]) == t[(k + 2) % 3];
  EXPECT_EQ(known, static_cast<int>(3 * refined.triangles.size()));
  int collapsed = 0;
  // The editor still holds the refined surface (result() does not reset it):
  // collapse there, in the same pool, onto the vertex of the largest fan.
  const int w = static_cast<int>(std::max_element(fan.begin(), fan.end()) - fan.begin());
  std::vector<int> around;
  for (const Tri& t : refined.triangles)
    for (int k = 0; k < 3; ++k)
      if (t[k] == w) around.push_back(t[(k + 1) % 3]);
  // Vertex numbers of `refined` are those of the editor: nothing was removed.
  ASSERT_EQ(refined.vertices.size(), m.vertices.size() + static_cast<std::size_t>(splits));
  for (int u : around)
    if (!collapsed && editor.collapse(u, w)) collapsed = 1;
  ASSERT_EQ(collapsed, 1);
  const SurfaceMesh after = editor.result();
  EXPECT_EQ(after.triangles.size(), refined.triangles.size() - 2);
  ASSERT_TRUE(validate_surface(after, {}, &info).ok());
  EXPECT_NEAR(info.volume, 27.0, 1e-9);
}

// The triangles an edit made, found through the editor's vertex map: a flip
// makes 2, a split of the flipped edge 4 (its midpoint's fan), and no edit none.
TEST(RepairEdit, TrianglesMadeAreThoseOfTheEdit) {
  SurfaceMesh m = small_box();
  auto features = dihedral_feature_edges(m, 30);
  auto [a, b] = top_interior_edge(m);
  std::vector<int> map;
  SurfaceEditor none(m, features, loose());
  SurfaceMesh same = none.result(nullptr, &map);
  EXPECT_TRUE(triangles_made(m, same, map).empty());
  SurfaceEditor flipper(m, features, loose());
  ASSERT_TRUE(flipper.flip(a, b));
  SurfaceMesh flipped = flipper.result(nullptr, &map);
  const std::vector<int> made = triangles_made(m, flipped, map);
  ASSERT_EQ(made.size(), 2u);
  for (int f : made) {
    const Tri& t = flipped.triangles[f];
    EXPECT_TRUE(std::find(t.begin(), t.end(), map[a]) == t.end() ||
                std::find(t.begin(), t.end(), map[b]) == t.end());  // the old edge is gone
  }
  auto e = top_interior_edge(flipped);
  SurfaceEditor splitter(flipped, features, loose());
  ASSERT_TRUE(splitter.split(e.first, e.second));
  SurfaceMesh split = splitter.result(nullptr, &map);
  const std::vector<int> around = triangles_made(flipped, split, map);
  ASSERT_EQ(around.size(), 4u);
  const int midpoint = static_cast<int>(split.vertices.size()) - 1;
  for (int f : around) {
    const Tri& t = split.triangles[f];
    EXPECT_NE(std::find(t.begin(), t.end(), midpoint), t.end());
  }
}

TEST(RepairEdit, SplitOfAFeatureEdgeKeepsTheFeature) {
  SurfaceMesh m = small_box();
  auto features = dihedral_feature_edges(m, 30);
  std::uint64_t k = *features.begin();
  SurfaceEditor editor(m, features, loose());
  ASSERT_TRUE(editor.split(edge_key_first(k), edge_key_second(k)));
  std::unordered_set<std::uint64_t> after;
  SurfaceMesh out = editor.result(&after);
  EXPECT_EQ(after.size(), features.size() + 1);
  EXPECT_EQ(dihedral_feature_edges(out, 30), after);
}

// Refinement splits only edges between region vertices, again on the new
// ones, and keeps the surface closed and in place.
TEST(RepairEdit, RefineSplitsOnlyTheRegion) {
  SurfaceMesh m = small_box();
  auto features = dihedral_feature_edges(m, 30);
  std::vector<int> region;
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    if (m.vertices[v][2] == 3) region.push_back(static_cast<int>(v));  // the top face
  SurfaceEditor editor(m, features, loose());
  const int splits = editor.refine(region, 0.3, 3);
  EXPECT_GT(splits, 0);
  SurfaceMesh out = editor.result();
  EXPECT_EQ(out.vertices.size(), m.vertices.size() + static_cast<std::size_t>(splits));
  ValidateInfo info;
  ASSERT_TRUE(validate_surface(out, {}, &info).ok());
  EXPECT_NEAR(info.volume, 27.0, 1e-9);
  for (std::size_t v = m.vertices.size(); v < out.vertices.size(); ++v)
    EXPECT_EQ(out.vertices[v][2], 3.0) << "a new vertex off the top face";
  // Edges elsewhere are untouched: the bottom face keeps its 18 triangles.
  int bottom = 0;
  for (const Tri& t : out.triangles)
    bottom +=
        out.vertices[t[0]][2] == 0 && out.vertices[t[1]][2] == 0 && out.vertices[t[2]][2] == 0;
  EXPECT_EQ(bottom, 18);
  // Three passes at 0.3 bring the top's unit edges down: more triangles there than before.
  int top = 0;
  for (const Tri& t : out.triangles)
    top += out.vertices[t[0]][2] == 3 && out.vertices[t[1]][2] == 3 && out.vertices[t[2]][2] == 3;
  EXPECT_GT(top, 18 * 4);
}

// Two rails of different prisms sharing one edge of six are fused there; two
// sharing most of their length are a duct, not a fused segment.
TEST(RepairFused, FusedRailEdgesAreTheShortSharedStretches) {
  Sorting s;
  s.rails.push_back({0, {0, 1, 2, 3, 4, 5, 6}, false});
  s.rails.push_back({1, {10, 2, 1, 11, 12, 13, 14}, false});  // shares (1, 2)
  s.rails.push_back({2, {20, 21, 22, 23}, false});
  s.rails.push_back({3, {20, 21, 22, 24}, false});  // shares 2 of 3: a duct
  s.rails.push_back({0, {1, 2, 30}, false});        // same prism: never fused
  auto fused = fused_rail_edges(s);
  ASSERT_EQ(fused.size(), 1u);
  EXPECT_EQ(fused[0], std::make_pair(1, 2));
}

// 4.2.12: a fused rail segment on the surface is split by the repair round.
TEST(RepairFused, FusedSegmentIsSplit) {
  SurfaceMesh m = small_box();
  auto features = dihedral_feature_edges(m, 30);
  auto [a, b] = top_interior_edge(m);
  ASSERT_GE(a, 0);
  Sorting s;
  s.rails.push_back({0, {a, b}, false});
  s.rails.push_back({1, {b, a}, false});
  // Long enough rails elsewhere make the shared edge a short stretch (the
  // rails need not be surface paths for the count).
  std::vector<int> others;
  for (int v = 0; static_cast<int>(others.size()) < 8; ++v)
    if (v != a && v != b) others.push_back(v);
  s.rails[0].vertices = {a, b, others[0], others[1], others[2], others[3]};
  s.rails[1].vertices = {b, a, others[4], others[5], others[6], others[7]};
  TetMesh no_tets;
  RepairOptions options;
  std::map<std::string, int> applied;
  SurfaceMesh out = plan_and_apply_repairs(m, no_tets, s, features, options, applied);
  EXPECT_EQ(applied["split_fused_rails"], 1);
  EXPECT_EQ(out.vertices.size(), m.vertices.size() + 1);
  EXPECT_TRUE(validate_surface(out).ok());
}

// 4.2.14: of a duct's two prisms, the one with the longer stack loses a tet
// (a collapse of its shortest exposed edge); the shorter is left alone.
TEST(RepairDucts, LongerStackOfADuctCollapses) {
  SurfaceMesh m = small_box();
  auto features = dihedral_feature_edges(m, 30);
  // Stand-in tets on surface vertices: only their exposed edges matter here.
  auto [a, b] = top_interior_edge(m);
  ASSERT_GE(a, 0);
  std::vector<int> ring = ring_of(m, a);
  ring.erase(std::remove(ring.begin(), ring.end(), b), ring.end());
  ASSERT_GE(ring.size(), 3u);
  TetMesh tets;
  // Stacks of 3 and 4 (not tiny prisms, which another repair would take).
  const Tet far = {b, ring[1], ring[2], ring[0]};
  tets.tets = {{a, b, ring[0], ring[1]}, {a, ring[0], ring[1], ring[2]}, far, far, far, far, far};
  Sorting s;
  s.labels.assign(tets.tets.size(), kLabel54);
  PrimaryPrism shorter, longer;
  shorter.tets = {2, 3, 4};
  longer.tets = {0, 1, 5, 6};
  s.primary_prisms = {shorter, longer};
  s.ducts.push_back({{0, 1}});
  RepairOptions options;
  std::map<std::string, int> applied;
  SurfaceMesh out = plan_and_apply_repairs(m, tets, s, features, options, applied);
  EXPECT_EQ(applied["collapse_duct_stacks"], 1);
  EXPECT_EQ(out.vertices.size(), m.vertices.size() - 1);
  ValidateInfo info;
  ASSERT_TRUE(validate_surface(out, {}, &info).ok());
  s.primary_prisms[1].tets = {0, 1, 5};  // equal stacks: nothing to do
  applied.clear();
  plan_and_apply_repairs(m, tets, s, features, options, applied);
  EXPECT_EQ(applied.count("collapse_duct_stacks"), 0u);
}

// An L-shaped prism, 2 × 2 × 1 less a 1 × 1 corner: its inner vertical edge is
// concave. The top is a fan around an interior vertex `c` beside the inner
// corner's top vertex `w` (on the concave edge); the rest is coarse.
SurfaceMesh l_prism(int& c, int& w) {
  SurfaceMesh m;
  const double xy[6][2] = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  for (double z : {0.0, 1.0})
    for (const auto& p : xy) m.vertices.push_back({p[0], p[1], z});
  c = static_cast<int>(m.vertices.size());
  m.vertices.push_back({0.6, 0.7, 1.0});
  w = 6 + 3;
  for (int i = 0; i < 6; ++i) {  // side walls, outward normals of the L's edges
    int j = (i + 1) % 6;
    Vec3 n{xy[j][1] - xy[i][1], xy[i][0] - xy[j][0], 0};
    testing::add_oriented(m, i, j, 6 + j, n);
    testing::add_oriented(m, i, 6 + j, 6 + i, n);
  }
  for (int i = 0; i < 6; ++i) testing::add_oriented(m, c, 6 + i, 6 + (i + 1) % 6, {0, 0, 1});
  for (int i : {0, 1, 4, 5})
    testing::add_oriented(m, 3, i, (i + 1) % 6, {0, 0, -1});  // fan at the reflex corner
  return m;
}

// 4.2.8: a 64-tet corner one edge away from a concave node moves onto it.
TEST(RepairCorners, Tet64CornerBesideAConcaveNodeMovesOntoIt) {
  int c = -1, w = -1;
  SurfaceMesh m = l_prism(c, w);
  ValidateInfo info;
  ASSERT_TRUE(validate_surface(m, {}, &info).ok());
  ASSERT_NEAR(info.volume, 3.0, 1e-12);
  FeatureEdges fe = find_feature_edges(m, 30);
  ASSERT_EQ(fe.num_concave(), 1);
  TetMesh tets;  // a stand-in 64-tet: only its corners matter
  tets.tets = {{c, 6, 7, 11}};
  Sorting s;
  s.labels = {kLabel64};
  auto pairs = tet64_corners_beside_concave_nodes(m, tets, s, 30);
  // Top corners 6, 7 and 11 have no concave neighbour; c has w.
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0], std::make_pair(c, w));
  auto features = dihedral_feature_edges(m, 30);
  RepairOptions options;
  std::map<std::string, int> applied;
  SurfaceMesh out = plan_and_apply_repairs(m, tets, s, features, options, applied);
  EXPECT_EQ(applied["collapse_64_corners_to_concave_nodes"], 1);
  EXPECT_EQ(out.vertices.size(), m.vertices.size() - 1);
  ASSERT_TRUE(validate_surface(out, {}, &info).ok());
  EXPECT_NEAR(info.volume, 3.0, 1e-12);  // a collapse within the flat top moves nothing
  s.labels = {kLabel54};                 // not a 64-tet: nothing to move
  EXPECT_TRUE(tet64_corners_beside_concave_nodes(m, tets, s, 30).empty());
}

// 4.2.12, touching rails: rails of two prisms meeting at a vertex of a captive
// patch split their edges there; where a 64-tet has the vertex, prisms end
// there by design and nothing is split.
TEST(RepairFused, TouchingRailsAtACaptivePatchSplit) {
  SurfaceMesh m = small_box();
  auto features = dihedral_feature_edges(m, 30);
  auto [a, b] = top_interior_edge(m);
  ASSERT_GE(a, 0);
  Patch captive;
  const std::vector<int> ring = ring_of(m, a, &captive.triangles);
  ASSERT_GE(ring.size(), 4u);
  Sorting s;
  s.rails.push_back({0, {ring[0], a, ring[1]}, false});
  s.rails.push_back({1, {ring[2], a, ring[3]}, false});
  captive.kind = PatchKind::kCaptive;
  s.patches.push_back(captive);
  TetMesh no_tets;
  auto edges = kissing_rail_edges(m, no_tets, s);
  ASSERT_EQ(edges.size(), 4u);  // the four rail edges at a
  for (const auto& [x, y] : edges) EXPECT_TRUE(x == a || y == a);
  RepairOptions options;
  std::map<std::string, int> applied;
  SurfaceMesh out = plan_and_apply_repairs(m, no_tets, s, features, options, applied);
  EXPECT_EQ(applied["split_kissing_rails"], 1);           // the first split locks a
  EXPECT_GE(out.vertices.size(), m.vertices.size() + 1);  // (the refinement of the patch adds more)
  EXPECT_TRUE(validate_surface(out).ok());
  // A 64-tet at a: the rails meet where prisms end.
  TetMesh corner;
  corner.tets = {{a, ring[0], ring[1], ring[2]}};
  s.labels = {kLabel64};
  EXPECT_TRUE(kissing_rail_edges(m, corner, s).empty());
  // Not on a captive patch: nothing either.
  s.labels.clear();
  s.patches[0].kind = PatchKind::kExtrusion;
  EXPECT_TRUE(kissing_rail_edges(m, no_tets, s).empty());
}

// 4.2.11, captive patch: the box's bottom is captive, its 33-tets reach the
// top, and of the three prisms around it two end their top rails one edge
// apart (u, v). That edge is the gap; collapsing it closes the rail loop.
TEST(RepairCaptiveGaps, FarSideRailsOneEdgeApartCollapse) {
  SurfaceMesh m = small_box();
  auto features = dihedral_feature_edges(m, 30);
  auto [u, v] = top_interior_edge(m);
  ASSERT_GE(u, 0);
  auto on_top = [&](int x) { return m.vertices[x][2] == 3; };
  auto top_vertices = [&] {
    int n = 0;
    for (const Vec3& p : m.vertices) n += p[2] == 3;
    return n;
  };
  // w1 beside u, w2 beside v, both on the top and apart from the other end.
  const std::vector<int> ru = ring_of(m, u), rv = ring_of(m, v);
  int w1 = -1, w2 = -1;
  for (int x : ru)
    if (on_top(x) && x != v && !std::count(rv.begin(), rv.end(), x)) w1 = x;
  for (int x : rv)
    if (on_top(x) && x != u && x != w1 && !std::count(ru.begin(), ru.end(), x)) w2 = x;
  ASSERT_GE(w1, 0);
  ASSERT_GE(w2, 0);
  // The third prism's top rail: a path w2 … w1 over the top that avoids u and v.
  std::vector<int> parent(m.vertices.size(), -1), frontier{w2};
  parent[w2] = w2;
  while (!frontier.empty() && parent[w1] < 0) {
    std::vector<int> next;
    for (int x : frontier)
      for (int y : ring_of(m, x))
        if (parent[y] < 0 && on_top(y) && y != u && y != v) parent[y] = x, next.push_back(y);
    frontier = next;
  }
  ASSERT_GE(parent[w1], 0);
  std::vector<int> closing;
  for (int x = w1; x != w2; x = parent[x]) closing.push_back(x);
  closing.push_back(w2);
  std::reverse(closing.begin(), closing.end());

  Sorting s;
  s.triangle_patch.assign(m.triangles.size(), 2);
  s.patches.resize(3);
  s.patches[0].kind = PatchKind::kCaptive;  // the bottom
  s.patches[1].kind = PatchKind::kEdge;     // the top, facing it
  s.patches[2].kind = PatchKind::kEdge;     // the sides
  std::vector<int> bottom_vertices;
  for (std::size_t f = 0; f < m.triangles.size(); ++f) {
    int below = 0, above = 0;
    for (int x : m.triangles[f]) below += m.vertices[x][2] == 0, above += on_top(x);
    const int p = below == 3 ? 0 : above == 3 ? 1 : 2;
    s.triangle_patch[f] = p;
    s.patches[p].triangles.push_back(static_cast<int>(f));
    if (p == 0)
      for (int x : m.triangles[f]) bottom_vertices.push_back(x);
  }
  std::sort(bottom_vertices.begin(), bottom_vertices.end());
  bottom_vertices.erase(std::unique(bottom_vertices.begin(), bottom_vertices.end()),
                        bottom_vertices.end());
  // Three prisms: a rail each on the bottom (apart), and the far ones on top.
  const std::vector<std::vector<int>> far = {{w1, u}, {v, w2}, closing};
  for (int q = 0; q < 3; ++q) {
    PrimaryPrism prism;
    prism.rails = {2 * q, 2 * q + 1};
    s.primary_prisms.push_back(prism);
    s.rails.push_back({q, {bottom_vertices[3 * q]}, false});
    s.rails.push_back({q, far[q], false});
    s.patches[0].rails.push_back(2 * q);
    s.patches[0].prisms.push_back(q);
  }
  // Stand-in 33-tets: a bottom triangle each, their apex inside the top.
  TetMesh tets;
  for (int f : s.patches[0].triangles) {
    const Tri& t = m.triangles[f];
    tets.tets.push_back({u, t[0], t[1], t[2]});
    tets.neighbours.push_back({-1, 0, 0, 0});
    s.labels.push_back(kLabel33);
  }
  const auto gaps = captive_patch_rail_gaps(m, tets, s);
  ASSERT_EQ(gaps.size(), 1u);  // w1 and w2 are joined through the third prism
  EXPECT_EQ(gaps[0], (std::vector<int>{std::min(u, v), std::max(u, v)}));

  RepairOptions options;
  std::map<std::string, int> applied;
  SurfaceMesh out = plan_and_apply_repairs(m, tets, s, features, options, applied);
  EXPECT_EQ(applied["collapse_captive_patch_gaps"], 1);
  int top_after = 0;
  for (const Vec3& p : out.vertices) top_after += p[2] == 3;
  EXPECT_EQ(top_after, top_vertices() - 1);  // u and v are one vertex now
  ValidateInfo info;
  ASSERT_TRUE(validate_surface(out, {}, &info).ok());
  EXPECT_NEAR(info.volume, 27.0, 1e-9);  // a collapse within the flat top moves nothing

  // Switched off, nothing on top changes.
  options.close_captive_gaps = false;
  applied.clear();
  features = dihedral_feature_edges(m, 30);  // the first plan renumbered them to its output
  out = plan_and_apply_repairs(m, tets, s, features, options, applied);
  EXPECT_EQ(applied.count("collapse_captive_patch_gaps"), 0u);
  top_after = 0;
  for (const Vec3& p : out.vertices) top_after += p[2] == 3;
  EXPECT_EQ(top_after, top_vertices());
  // Rails that already meet leave no gap; nor does a patch that is not captive.
  s.rails[3].vertices = {u, w2};
  EXPECT_TRUE(captive_patch_rail_gaps(m, tets, s).empty());
  s.rails[3].vertices = {v, w2};
  s.patches[0].kind = PatchKind::kExtrusion;
  EXPECT_TRUE(captive_patch_rail_gaps(m, tets, s).empty());
}

// Rails of two prisms that stop one edge short of each other leave a gap;
// rails that meet, rails of one prism, and ends with a third prism's rail
// between them do not.
TEST(RailEndGaps, LooseEndsOfTwoPrismsOneEdgeApart) {
  SurfaceMesh m = small_box();
  auto [u, v] = top_interior_edge(m);
  ASSERT_GE(u, 0);
  const std::vector<int> ru = ring_of(m, u), rv = ring_of(m, v);
  int w1 = -1, w2 = -1;
  for (int x : ru)
    if (x != v && !std::count(rv.begin(), rv.end(), x)) w1 = x;
  for (int x : rv)
    if (x != u && x != w1 && !std::count(ru.begin(), ru.end(), x)) w2 = x;
  ASSERT_GE(w1, 0);
  ASSERT_GE(w2, 0);
  Sorting s;
  s.rails.push_back({0, {w1, u}, false});
  s.rails.push_back({1, {v, w2}, false});
  auto gaps = rail_end_gaps(m, s, 1);
  ASSERT_EQ(gaps.size(), 1u);
  EXPECT_EQ(gaps[0], (std::vector<int>{std::min(u, v), std::max(u, v)}));
  // Two hops also join the far ends w1 and w2, through a vertex on no rail:
  // shortest first.
  gaps = rail_end_gaps(m, s, 2);
  ASSERT_EQ(gaps.size(), 2u);
  EXPECT_EQ(gaps[0].size(), 2u);
  ASSERT_EQ(gaps[1].size(), 3u);
  EXPECT_EQ(std::min(gaps[1].front(), gaps[1].back()), std::min(w1, w2));
  EXPECT_EQ(std::max(gaps[1].front(), gaps[1].back()), std::max(w1, w2));
  EXPECT_TRUE(rail_end_gaps(m, s, 0).empty());  // no hop allowed
  // One prism: its own rails' ends are no gap.
  s.rails[1].prism = 0;
  EXPECT_TRUE(rail_end_gaps(m, s).empty());
  // Rails that meet at u.
  s.rails[1] = {1, {u, w2}, false};
  EXPECT_TRUE(rail_end_gaps(m, s, 1).empty());
  // A closed rail has no ends.
  s.rails[1] = {1, {v, w2}, false};
  s.rails[0].closed = true;
  EXPECT_TRUE(rail_end_gaps(m, s, 1).empty());
}

// A triangular bipyramid: equator A, B, C on the unit circle, poles at ±h.
SurfaceMesh bipyramid(double h) {
  SurfaceMesh m;
  const double pi = 3.14159265358979323846;
  for (int k = 0; k < 3; ++k)
    m.vertices.push_back({std::cos(2 * pi * k / 3), std::sin(2 * pi * k / 3), 0});
  m.vertices.push_back({0, 0, h});
  m.vertices.push_back({0, 0, -h});
  for (int k = 0; k < 3; ++k) {
    const int a = k, b = (k + 1) % 3;
    m.triangles.push_back({a, b, 3});
    m.triangles.push_back({b, a, 4});
  }
  return m;
}

// Paper 4.2.2: a convex feature edge belongs on one 12-tet, the tet of its
// two triangles. A flat bipyramid is Delaunay as three tets around the pole
// axis: each equator edge is on its 12-tet, each pole edge on two tets. A tall
// one (h > 1) is two tets on the equator: no edge has its 12-tet.
TEST(RepairConvexFeatures, EdgesOffTheirTwelveTetAreFound) {
  for (double h : {0.3, 1.5}) {
    SurfaceMesh s = bipyramid(h);
    ASSERT_TRUE(validate_surface(s).ok()) << h;
    auto tets = constrained_delaunay(s);
    ASSERT_TRUE(tets.ok()) << tets.status().message();
    const Sorting sorting = sort_tets(*tets, s);
    EXPECT_EQ(find_feature_edges(s, 30).num_convex(), 9) << h;
    const auto found = convex_feature_edges_without_12_tet(s, *tets, sorting, 30);
    std::vector<std::pair<int, int>> poles, all;
    for (int k = 0; k < 3; ++k) {
      poles.push_back({k, 3});
      poles.push_back({k, 4});
    }
    all = poles;
    all.insert(all.end(), {{0, 1}, {0, 2}, {1, 2}});
    std::sort(poles.begin(), poles.end());
    std::sort(all.begin(), all.end());
    if (h < 1) {
      EXPECT_EQ(tets->tets.size(), 3u);
      EXPECT_EQ(found, poles);
    } else {
      EXPECT_EQ(tets->tets.size(), 2u);
      EXPECT_EQ(found, all);
    }
    // Above every dihedral angle there is no feature edge to check.
    EXPECT_TRUE(convex_feature_edges_without_12_tet(s, *tets, sorting, 179).empty());
  }
  // The test box's convex edges each sit on their 12-tet.
  SurfaceMesh box = testing::box_surface(10, 8, 6, 2.0);
  auto tets = constrained_delaunay(box);
  ASSERT_TRUE(tets.ok());
  EXPECT_TRUE(convex_feature_edges_without_12_tet(box, *tets, sort_tets(*tets, box), 30).empty());
}

// The test tube with a coarse jitter shows flat 12-tets, folding rails and
// one-tet prisms; the loop must remove them and keep its structure.
TEST(Repair, FlatTetsFoldedRailsTinyPrismsAreRemoved) {
  SurfaceMesh s = testing::tube_surface(15, 25, 60, 1.5, 1, 0.2);
  AffineMap phi = symmetry_breaking_map(s);
  RepairOptions off;
  off.enabled = false;
  auto before = sort_with_repairs(s, s, phi, off, {}, {});
  ASSERT_TRUE(before.ok());
  EXPECT_GT(degeneracy(before->sorting, "flat_12_tets"), 0);
  EXPECT_GT(degeneracy(before->sorting, "folded_rails"), 0);
  EXPECT_GT(degeneracy(before->sorting, "prisms_under_3_tets"), 0);
  EXPECT_EQ(before->info.rounds, 0);

  auto after = sort_with_repairs(s, s, phi, {}, {}, {});
  ASSERT_TRUE(after.ok()) << after.status().message();
  EXPECT_EQ(repairable_degeneracies(after->sorting), 0);
  EXPECT_EQ(degeneracy(after->sorting, "flat_12_tets"), 0);
  EXPECT_EQ(degeneracy(after->sorting, "folded_rails"), 0);
  EXPECT_EQ(degeneracy(after->sorting, "prisms_under_3_tets"), 0);
  int edits = 0;
  for (const auto& [name, n] : after->info.repairs) edits += n;
  EXPECT_GT(edits, 0);
  EXPECT_GT(after->info.repairs["discard_flat_tets"] + after->info.repairs["flip_flat_12_tets"], 0);
  EXPECT_GE(after->info.rounds, 1);
  // The repair stage's time is split by step, and the steps add up to it.
  const auto& steps = after->info.repair_step_seconds;
  double summed = 0;
  for (const char* step : {"surface_flips", "tetrahedralize", "peel", "tet_flips", "sort",
                           "distance", "plan_and_edit", "unfold"}) {
    ASSERT_TRUE(steps.count(step)) << step;
    EXPECT_GE(steps.at(step), 0) << step;
    summed += steps.at(step);
  }
  EXPECT_EQ(steps.size(), 8u);
  EXPECT_GT(steps.at("tetrahedralize"), 0);
  EXPECT_NEAR(summed, after->info.repair_seconds, 1e-6 + 1e-6 * after->info.repair_seconds);
  // The distance to the input runs on another thread, timed apart.
  ASSERT_TRUE(after->info.overlapped_step_seconds.count("distance"));
  EXPECT_GT(after->info.overlapped_step_seconds.at("distance"), 0);
  EXPECT_EQ(after->sorting.primary_prisms.size(), 2u);
  EXPECT_EQ(after->sorting.patches.size(), 6u);
  EXPECT_EQ(after->sorting.extrusion_pairs.size(), 1u);
  // The repaired surface is still a valid closed surface, and close to the input.
  ValidateInfo a, b;
  ASSERT_TRUE(validate_surface(s, {}, &a).ok());
  ASSERT_TRUE(validate_surface(after->surface, {}, &b).ok());
  EXPECT_NEAR(b.volume, a.volume, 1e-3 * a.volume);
}

TEST(Repair, CleanPartsAreLeftAlone) {
  SurfaceMesh s = testing::box_surface(100, 60, 40, 2.0);
  auto r = sort_with_repairs(s, s, symmetry_breaking_map(s), {}, {}, {});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->info.rounds, 0);
  EXPECT_TRUE(r->info.repairs.empty());
  EXPECT_EQ(r->surface.triangles, s.triangles);
  EXPECT_EQ(r->sorting.primary_prisms.size(), 12u);
  // Only four fused rail segments are left, which one
  // round of splits does not change: the loop stops after that round.
  EXPECT_EQ(r->info.stop_reason, "no new best in 1 round");
  EXPECT_EQ(r->info.degeneracies_per_round.size(), 2u);
  EXPECT_EQ(repairable_degeneracies(r->sorting), r->sorting.degeneracies.at("fused_rail_segments"));
  RepairOptions off;
  off.enabled = false;
  auto o = sort_with_repairs(s, s, symmetry_breaking_map(s), off, {}, {});
  ASSERT_TRUE(o.ok());
  EXPECT_EQ(o->info.stop_reason, "repair disabled");
}

TEST(Repair, NeverWorseThanNoRepair) {
  // A coarse tube gets worse under some edits; the loop keeps its best round.
  SurfaceMesh s = testing::tube_surface(15, 25, 60, 3.0, 1, 0.3);
  AffineMap phi = symmetry_breaking_map(s);
  RepairOptions off;
  off.enabled = false;
  auto before = sort_with_repairs(s, s, phi, off, {}, {});
  auto after = sort_with_repairs(s, s, phi, {}, {}, {});
  ASSERT_TRUE(before.ok() && after.ok());
  EXPECT_LE(repairable_degeneracies(after->sorting), repairable_degeneracies(before->sorting));
  EXPECT_LE(after->info.degeneracies_per_round.size(), 13u);  // bounded rounds
}

// With edits allowed three times the budget, the coarse tube's later rounds
// end up beyond it: the loop must not keep one of them, though they leave
// fewer degeneracies than round 0.
TEST(Repair, NoRoundAboveTheBudgetIsKept) {
  SurfaceMesh s = testing::tube_surface(15, 25, 60, 3.0, 1, 0.3);
  RepairOptions o;
  o.distance_budget_relative = 3e-4;
  o.edit_budget_share = 3;
  auto r = sort_with_repairs(s, s, symmetry_breaking_map(s), o, {}, {});
  ASSERT_TRUE(r.ok()) << r.status().message();
  const std::vector<double>& distance = r->info.distance_per_round;
  const std::vector<int>& left = r->info.degeneracies_per_round;
  ASSERT_EQ(distance.size(), left.size());
  const auto kept = static_cast<std::size_t>(r->info.rounds);
  ASSERT_LT(kept, left.size());
  bool better_but_far = false;
  for (std::size_t i = 0; i < distance.size(); ++i)
    if (distance[i] > o.distance_budget_relative) {
      EXPECT_NE(i, kept);
      better_but_far |= left[i] < left[kept];
    }
  EXPECT_TRUE(better_but_far);  // else the budget decided nothing here
  EXPECT_LE(distance[kept], o.distance_budget_relative);
  EXPECT_LE(relative_surface_distance(s, r->surface), o.distance_budget_relative);
  EXPECT_EQ(repairable_degeneracies(r->sorting), left[kept]);
  // The distance the loop hands on is the kept round's, exactly the full one.
  EXPECT_EQ(r->info.kept_distance, distance[kept]);
  EXPECT_EQ(r->info.kept_distance, relative_surface_distance(s, r->surface));
  // Without a budget nothing is measured, and the pipeline measures itself.
  o.distance_budget_relative = 0;
  auto free = sort_with_repairs(s, s, symmetry_breaking_map(s), o, {}, {});
  ASSERT_TRUE(free.ok()) << free.status().message();
  EXPECT_EQ(free->info.kept_distance, -1);
}

// A surface that starts beyond the budget (as a forced re-sizing may leave
// it): with every round beyond, none would rank above round 0 by its counts,
// and the loop would stall there. It is held where it starts instead, and
// repairs as it would within the budget.
TEST(Repair, ASurfaceThatStartsBeyondTheBudgetIsHeldWhereItStarts) {
  SurfaceMesh s = testing::tube_surface(15, 25, 60, 1.5, 1, 0.2);
  // The input the surface is measured against: one vertex of it moved out
  // by 0.2% of the diagonal, far from most of the edits.
  SurfaceMesh input = s;
  const double diagonal = SurfaceDistance(s).diagonal();
  Vec3& moved = input.vertices[0];
  const double r = std::hypot(moved[0], moved[1]);
  moved[0] += 2e-3 * diagonal * moved[0] / r;
  moved[1] += 2e-3 * diagonal * moved[1] / r;
  const double start = relative_surface_distance(input, s);
  RepairOptions o;
  ASSERT_GT(start, 1.5 * o.distance_budget_relative);
  const AffineMap phi = symmetry_breaking_map(s);
  auto r0 = sort_with_repairs(s, s, phi, o, {}, {});
  auto held = sort_with_repairs(s, input, phi, o, {}, {});
  ASSERT_TRUE(r0.ok() && held.ok()) << held.status().message();
  const std::vector<double>& distance = held->info.distance_per_round;
  ASSERT_FALSE(distance.empty());
  EXPECT_DOUBLE_EQ(distance[0], start);
  // Held at round 0's distance (and the last bits of its measure), not at the budget.
  EXPECT_GE(held->info.distance_limit, distance[0]);
  EXPECT_NEAR(held->info.distance_limit, distance[0], 1e-8 * distance[0]);
  EXPECT_EQ(r0->info.distance_limit, o.distance_budget_relative);
  // Rounds past the first are kept, and the repair ends as it does within the budget.
  const std::vector<int>& left = held->info.structural_per_round;
  ASSERT_GT(left.size(), 1u);
  EXPECT_GT(held->info.rounds, 0);
  EXPECT_EQ(repairable_degeneracies(held->sorting), repairable_degeneracies(r0->sorting));
  EXPECT_EQ(repairable_degeneracies(held->sorting), 0);
  EXPECT_LE(held->info.kept_distance, held->info.distance_limit);
}

}  // namespace
}  // namespace hexsort

namespace hexsort {
namespace {

// A thin-walled tube whose first tetrahedralization has flat tets to peel: the
// part, its Φ frame and the tets there (none if TetGen failed).
struct FlatTube {
  SurfaceMesh part = testing::tube_surface(15, 25, 60, 1.5, 1, 0.2);
  AffineMap phi = symmetry_breaking_map(part);
  SurfaceMesh mapped = apply_forward(phi, part);
  TetMesh tets;
};
FlatTube flat_tube() {
  FlatTube tube;
  Result<TetMesh> tets = constrained_delaunay(tube.mapped);
  if (tets.ok()) tube.tets = std::move(tets.value());
  return tube;
}

TEST(RepairPeel, FlatTetsAreDiscardedFromTheTetMesh) {
  SurfaceMesh s = testing::tube_surface(15, 25, 60, 1.5, 1, 0.2);
  AffineMap phi = symmetry_breaking_map(s);
  SurfaceMesh mapped = apply_forward(phi, s);
  auto tets = constrained_delaunay(mapped);
  ASSERT_TRUE(tets.ok());
  int flat_before = degeneracy(sort_tets(*tets, mapped), "flat_12_tets");
  ASSERT_GT(flat_before, 0);
  TetMesh m = *tets;
  SurfaceMesh part = s;
  int peeled = peel_flat_tets(m, part, mapped, 30.0, 1e-3 * 85.0);
  EXPECT_GT(peeled, 0);
  EXPECT_EQ(m.tets.size(), tets->tets.size() - peeled);
  Sorting after = sort_tets(m, mapped);
  EXPECT_LT(degeneracy(after, "flat_12_tets"), flat_before);
  // The boundary is still a closed, oriented surface, shared by both frames.
  ValidateInfo info;
  ASSERT_TRUE(validate_surface(part, {}, &info).ok());
  EXPECT_EQ(part.triangles, mapped.triangles);
  std::size_t boundary = 0;
  for (const Tet& n : m.neighbours)
    for (int x : n) boundary += x < 0;
  EXPECT_EQ(boundary, part.triangles.size());
  for (std::size_t v = 0; v < part.vertices.size(); ++v)
    EXPECT_EQ(phi.forward(part.vertices[v])[0], mapped.vertices[v][0]);
}

// Each flat tet is thinner than the tolerance, but the input check holds back
// the ones whose exposed faces leave the input by more than the limit.
TEST(RepairPeel, TetsBeyondTheInputLimitStay) {
  const FlatTube tube = flat_tube();
  ASSERT_FALSE(tube.tets.tets.empty());
  const SurfaceDistance input(tube.part);
  auto peel = [&](const SurfaceDistance* oracle, double limit, SurfaceMesh& part) {
    TetMesh m = tube.tets;
    SurfaceMesh mapped = tube.mapped;
    part = tube.part;
    return peel_flat_tets(m, part, mapped, 30.0, 1e-3 * 85.0, oracle, limit);
  };
  SurfaceMesh free_part, loose_part, tight_part;
  const int free = peel(nullptr, 0, free_part);
  ASSERT_GT(free, 0);
  const double free_distance = input.max_distance(free_part);
  ASSERT_GT(free_distance, 0.0);
  EXPECT_EQ(peel(&input, 2 * free_distance, loose_part), free);  // a loose limit changes nothing
  const double limit = 0.25 * free_distance;
  const int tight = peel(&input, limit, tight_part);
  EXPECT_LT(tight, free);
  // Every centroid of the new boundary (and its vertices) lies within the limit.
  EXPECT_LE(input.max_distance(tight_part), limit);
  ASSERT_TRUE(validate_surface(tight_part).ok());
}

// The boundary's topology built ahead (that of the surface before the peel)
// changes nothing; one of another surface is not read.
TEST(RepairPeel, GivenBoundaryTopologyGivesTheSamePeel) {
  const FlatTube tube = flat_tube();
  ASSERT_FALSE(tube.tets.tets.empty());
  const SurfaceMesh& mapped0 = tube.mapped;
  const SurfaceTopology unpeeled(mapped0, mapped0.vertices.size());
  SurfaceMesh half = mapped0;
  half.triangles.resize(mapped0.triangles.size() / 2);
  const SurfaceTopology other(half, mapped0.vertices.size());
  struct Peeled {
    int count;
    TetMesh tets;
    SurfaceMesh part, mapped;
  };
  auto peel = [&](const SurfaceTopology* topology) {
    Peeled out{0, tube.tets, tube.part, mapped0};
    out.count =
        peel_flat_tets(out.tets, out.part, out.mapped, 30.0, 1e-3 * 85.0, nullptr, 0, topology);
    return out;
  };
  const Peeled own = peel(nullptr);
  ASSERT_GT(own.count, 0);
  for (const SurfaceTopology* topology : {&unpeeled, &other}) {
    const Peeled given = peel(topology);
    EXPECT_EQ(given.count, own.count);
    EXPECT_EQ(given.tets.tets, own.tets.tets);
    EXPECT_EQ(given.tets.neighbours, own.tets.neighbours);
    EXPECT_EQ(given.part.triangles, own.part.triangles);
    EXPECT_EQ(given.mapped.vertices, own.mapped.vertices);
  }
  // After a peel the topology is made again; after none, the one before serves.
  std::optional<SurfaceTopology> kept(unpeeled);
  const SurfaceTopology* before = &*kept;
  EXPECT_EQ(&topology_after_peel(kept, 0, mapped0, tube.tets), before);
  EXPECT_EQ(kept->edges.other, unpeeled.edges.other);
  std::optional<SurfaceTopology> remade(unpeeled);
  const SurfaceTopology& rebuilt = topology_after_peel(remade, own.count, own.mapped, own.tets);
  const SurfaceTopology fresh(own.mapped, own.tets.vertices.size());
  EXPECT_EQ(rebuilt.edges.other, fresh.edges.other);
  EXPECT_EQ(rebuilt.triangle_across, fresh.triangle_across);
  EXPECT_NE(own.mapped.triangles, mapped0.triangles);  // so the one before would not do
  EXPECT_NE(rebuilt.triangle_across, unpeeled.triangle_across);
  // A tet mesh with a vertex past the surface's gets its own, and so does a caller with none.
  TetMesh steiner = tube.tets;
  steiner.vertices.push_back({0, 0, 0});
  std::optional<SurfaceTopology> widened(unpeeled);
  EXPECT_EQ(topology_after_peel(widened, 0, mapped0, steiner).edges.start.size(),
            steiner.vertices.size() + 1);
  std::optional<SurfaceTopology> none;
  EXPECT_EQ(topology_after_peel(none, 0, mapped0, tube.tets).edges.other, unpeeled.edges.other);
  // Built on another thread, it is the same topology.
  std::future<SurfaceTopology> ahead = topology_ahead(mapped0);
  const SurfaceTopology threaded = ahead.get();
  EXPECT_EQ(threaded.edges.other, unpeeled.edges.other);
  EXPECT_EQ(threaded.triangle_edge_slot, unpeeled.triangle_edge_slot);
}

// Three tets fanned around edge (a, b), open below: the middle one is a flat
// sliver whose surface faces are its top, but its inner faces meet on (a, b),
// a surface edge already. Peeling it would give (a, b) four faces: it stays,
// whether the boundary's edges are counted here or read from its topology.
// With a fourth tet closing the fan, (a, b) is inside, and the sliver goes.
TEST(RepairPeel, ASliverWhoseInnerEdgeIsOnTheSurfaceStays) {
  const double h = 0.01;
  const std::vector<Vec3> points = {{0, 0, 0},     {1, 0, 0},      {0.5, 0.5, -1},
                                    {0.5, 0.5, h}, {0.5, -0.5, h}, {0.5, -0.5, -1}};  // a b c d e f
  const auto peeled = [&](const std::vector<Tet>& fan, bool given_topology) {
    TetMesh m;
    m.vertices = points;
    m.input_vertices = static_cast<int>(points.size());
    for (Tet t : fan) {
      if (orient3d(points[t[0]], points[t[1]], points[t[2]], points[t[3]]) < 0)
        std::swap(t[2], t[3]);
      m.tets.push_back(t);
    }
    const int n = static_cast<int>(fan.size());
    m.neighbours.assign(fan.size(), {-1, -1, -1, -1});
    for (int t = 0; t < n; ++t)
      for (int u = 0; u < n; ++u)
        for (int i = 0; t != u && i < 4; ++i)
          for (int j = 0; j < 4; ++j)
            if (same_key(face_key(tet_face(m.tets[t], i)), face_key(tet_face(m.tets[u], j))))
              m.neighbours[t][i] = u;
    SurfaceMesh surface;
    surface.vertices = points;
    for (int t = 0; t < n; ++t)
      for (int i = 0; i < 4; ++i)
        if (m.neighbours[t][i] < 0) surface.triangles.push_back(tet_face(m.tets[t], i));
    EXPECT_TRUE(validate_surface(surface).ok());
    const SurfaceTopology topology(surface, points.size());
    SurfaceMesh mapped = surface;
    return peel_flat_tets(m, surface, mapped, 30.0, 0.05, nullptr, 0,
                          given_topology ? &topology : nullptr);
  };
  for (bool given : {false, true}) {
    EXPECT_EQ(peeled({{0, 1, 2, 3}, {0, 1, 3, 4}, {0, 1, 4, 5}}, given), 0);
    EXPECT_EQ(peeled({{0, 1, 2, 3}, {0, 1, 3, 4}, {0, 1, 4, 5}, {0, 1, 5, 2}}, given), 1);
  }
}

// A flat tet of three surface faces takes their apex with it, and the
// vertices after it move down: the peel says how, and the feature edges
// renumbered so still name the same edges (they named vertices beyond the
// surface before, and the next editor wrote past its arrays: wrench refined
// 16 times crashed in its third stretch).
TEST(RepairPeel, AnApexPeeledOffRenumbersTheVerticesAfterIt) {
  const double h = 0.01;
  //                                   p               a          b          c          d
  const std::vector<Vec3> points = {{0.3, 0.3, h}, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.3, 0.3, -1}};
  TetMesh m;
  m.vertices = points;
  m.input_vertices = 5;
  for (Tet t : std::vector<Tet>{{1, 2, 3, 0}, {1, 2, 3, 4}}) {
    if (orient3d(points[t[0]], points[t[1]], points[t[2]], points[t[3]]) < 0) std::swap(t[2], t[3]);
    m.tets.push_back(t);
  }
  m.neighbours.assign(2, {-1, -1, -1, -1});
  for (int t = 0; t < 2; ++t)  // abc is shared
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        if (same_key(face_key(tet_face(m.tets[t], i)), face_key(tet_face(m.tets[1 - t], j))))
          m.neighbours[t][i] = 1 - t;
  SurfaceMesh surface;
  surface.vertices = points;
  for (int t = 0; t < 2; ++t)
    for (int i = 0; i < 4; ++i)
      if (m.neighbours[t][i] < 0) surface.triangles.push_back(tet_face(m.tets[t], i));
  ASSERT_TRUE(validate_surface(surface).ok());
  SurfaceMesh mapped = surface;
  std::vector<int> map = {7};  // cleared when nothing went, filled here
  ASSERT_EQ(peel_flat_tets(m, surface, mapped, 30.0, 0.05, nullptr, 0, nullptr, &map), 1);
  EXPECT_EQ(map, (std::vector<int>{-1, 0, 1, 2, 3}));
  ASSERT_EQ(surface.vertices.size(), 4u);
  EXPECT_EQ(surface.vertices[3], points[4]);
  ASSERT_TRUE(validate_surface(surface).ok());
  const std::unordered_set<std::uint64_t> features =
      renumbered_edge_keys({edge_key(1, 4), edge_key(0, 2)}, map);
  EXPECT_EQ(features, (std::unordered_set<std::uint64_t>{edge_key(0, 3)}));  // a-d; p-b went
  EXPECT_NO_THROW(SurfaceEditor(surface, features, {}));
  // Unrenumbered, a-d names vertex 4 of 4: refused with a clear error.
  EXPECT_THROW(SurfaceEditor(surface, {edge_key(1, 4)}, {}), std::logic_error);
  // Peeled again, nothing goes: the map is left empty.
  SurfaceMesh again = surface, again_mapped = surface;
  EXPECT_EQ(peel_flat_tets(m, again, again_mapped, 30.0, 0.05, nullptr, 0, nullptr, &map), 0);
  EXPECT_TRUE(map.empty());
}

TEST(RepairPeel, NothingFlatNothingPeeled) {
  SurfaceMesh s = testing::box_surface(20, 10, 10, 2.0);
  SurfaceMesh mapped = s;
  auto tets = constrained_delaunay(mapped);
  ASSERT_TRUE(tets.ok());
  TetMesh m = *tets;
  SurfaceMesh part = s;
  EXPECT_EQ(peel_flat_tets(m, part, mapped, 30.0, 0.1), 0);
  EXPECT_EQ(m.tets.size(), tets->tets.size());
  EXPECT_EQ(part.triangles, s.triangles);
}

// Non-feature edges whose opposite angles sum above π.
int non_delaunay_edges(const SurfaceMesh& m, const std::unordered_set<std::uint64_t>& features) {
  SurfaceEditor probe(m, features, {});
  auto angle = [&](int apex, int a, int b) {
    Vec3 u = sub(m.vertices[a], m.vertices[apex]), v = sub(m.vertices[b], m.vertices[apex]);
    return std::acos(dot(u, v) / std::sqrt(dot(u, u) * dot(v, v)));
  };
  int n = 0;
  for (const Tri& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      int a = t[k], b = t[(k + 1) % 3], c = t[(k + 2) % 3];
      if (a > b || features.count(edge_key(a, b))) continue;
      int d = probe.opposite(b, a);
      n += d >= 0 && angle(c, a, b) + angle(d, a, b) > M_PI * (1 + 1e-9);
    }
  return n;
}

TEST(RepairFlips, SurfaceDelaunayFlipsUndoBadDiagonals) {
  SurfaceMesh s = testing::box_surface(10, 10, 10, 1.0);
  auto features = dihedral_feature_edges(s, 30);
  ASSERT_EQ(non_delaunay_edges(s, features), 0);
  // Spoil it: flip a batch of Delaunay edges inside the faces.
  EditOptions exact;
  SurfaceEditor spoil(s, features, exact);
  for (const Tri& t : s.triangles) spoil.flip(t[0], t[1]);
  ASSERT_GT(spoil.edits(), 20);
  SurfaceMesh m = spoil.result();
  ASSERT_GT(non_delaunay_edges(m, features), 0);
  int flips = flip_to_surface_delaunay(m, features, exact);
  EXPECT_GT(flips, 0);
  EXPECT_EQ(non_delaunay_edges(m, features), 0);
  ValidateInfo info;
  ASSERT_TRUE(validate_surface(m, {}, &info).ok());
  EXPECT_NEAR(info.volume, 1000.0, 1e-9);  // flips inside flat faces move nothing
  EXPECT_EQ(dihedral_feature_edges(m, 30), features);
}

}  // namespace
}  // namespace hexsort

namespace hexsort {
namespace {

// 4.2.7 when no collapse may move the surface: the tiny prisms of the coarse
// tube split their longest exposed edge instead, and fewer are left.
TEST(RepairTinyPrisms, SplitWhenNoCollapsePasses) {
  SurfaceMesh s = testing::tube_surface(15, 25, 60, 1.5, 1, 0.2);
  AffineMap phi = symmetry_breaking_map(s);
  RepairOptions options;
  options.tolerance_relative = 1e-12;  // every collapse off a flat face is refused
  options.tet_flips = false;           // leave the small prisms to the surface edits
  options.split_tiny_prisms = true;
  SurfaceMesh mapped = apply_forward(phi, s);
  auto tets = constrained_delaunay(mapped, {});
  ASSERT_TRUE(tets.ok());
  const Sorting sorting = sort_tets(*tets, mapped);
  const int tiny_before = degeneracy(sorting, "prisms_under_3_tets");
  ASSERT_GT(tiny_before, 0);
  auto features = dihedral_feature_edges(s, options.feature_angle_degrees);
  std::map<std::string, int> applied;
  SurfaceMesh edited = plan_and_apply_repairs(s, *tets, sorting, features, options, applied);
  EXPECT_GT(applied["split_tiny_prisms"], 0);

  auto repaired = sort_with_repairs(s, s, phi, options, {}, {});
  ASSERT_TRUE(repaired.ok()) << repaired.status().message();
  EXPECT_GT(repaired->info.repairs["split_tiny_prisms"], 0);
  EXPECT_LT(degeneracy(repaired->sorting, "prisms_under_3_tets"), tiny_before);
  // Off by default, and then never.
  options.split_tiny_prisms = RepairOptions{}.split_tiny_prisms;
  ASSERT_FALSE(options.split_tiny_prisms);
  std::map<std::string, int> without;
  features = dihedral_feature_edges(s, options.feature_angle_degrees);
  plan_and_apply_repairs(s, *tets, sorting, features, options, without);
  EXPECT_EQ(without.count("split_tiny_prisms"), 0u);
}

// The heatsink's fin keeps a captive patch when no single edit may mend it
// (the rounds alone, Φ = diag(1.1, 1.2, 1.3)); with the stretch shifted the
// same repair ends clean, and that attempt is the one kept: its Φ, tets and
// sorting together.
TEST(AffineRetries, AnUncleanResultIsTriedWithTheNextStretch) {
  const Result<SurfaceMesh> fin = read_surface(std::string(HEXSORT_DATA_DIR) + "/fin_small.stl");
  ASSERT_TRUE(fin.ok()) << fin.status().message();
  PipelineOptions options;
  options.repair.polish.max_trials = 0;
  options.affine_retries = 0;
  options.finer_retries = 0;  // the stretches alone
  const Result<Analysis> once = analyze_surface(*fin, options);
  ASSERT_TRUE(once.ok()) << once.status().message();
  ASSERT_EQ(once->affine_attempts.size(), 1u);
  EXPECT_FALSE(once->affine_attempts[0].clean);
  EXPECT_GT(degeneracy_score(once->sorting).structural, 0);

  options.affine_retries = 5;
  const Result<Analysis> retried = analyze_surface(*fin, options);
  ASSERT_TRUE(retried.ok()) << retried.status().message();
  const Analysis& a = *retried;
  ASSERT_EQ(a.affine_attempts.size(), 2u);  // the second is clean: no third
  EXPECT_EQ(a.affine_attempts[0].scale, (Vec3{1.1, 1.2, 1.3}));
  EXPECT_EQ(a.affine_attempts[0].structural, degeneracy_score(once->sorting).structural);
  EXPECT_FALSE(a.affine_attempts[0].clean);
  EXPECT_TRUE(a.affine_attempts[1].clean);
  EXPECT_EQ(a.kept_affine_attempt, 1);
  EXPECT_EQ(a.phi.scale, (Vec3{1.3, 1.1, 1.2}));
  EXPECT_EQ(degeneracy_score(a.sorting).structural, 0);
  EXPECT_GT(a.timings.affine_retries, 0.0);
  // The tets are those of the kept Φ: sorted again in its frame, the same.
  const Sorting again = sort_tets(a.tets, apply_forward(a.phi, a.surface));
  EXPECT_EQ(again.histogram, a.sorting.histogram);
  EXPECT_EQ(again.primary_prisms.size(), a.sorting.primary_prisms.size());
  EXPECT_EQ(again.patches.size(), a.sorting.patches.size());
  EXPECT_EQ(again.extrusion_pairs.size(), a.sorting.extrusion_pairs.size());
  EXPECT_EQ(degeneracy(again, "captive_patches"), 0);
  EXPECT_EQ(degeneracy(again, "prisms_under_3_tets"), 0);
  // The same input and options, the same attempts and result.
  const Result<Analysis> twice = analyze_surface(*fin, options);
  ASSERT_TRUE(twice.ok());
  EXPECT_EQ(twice->kept_affine_attempt, a.kept_affine_attempt);
  EXPECT_EQ(twice->tets.tets, a.tets.tets);
  EXPECT_EQ(twice->surface.vertices, a.surface.vertices);

  // No retry without Φ, or without the repair: Φ is what the retry changes.
  options.affine = false;
  const Result<Analysis> plain = analyze_surface(*fin, options);
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(plain->affine_attempts.size(), 1u);
  EXPECT_TRUE(plain->phi.identity());
  options.affine = true;
  options.repair.enabled = false;
  const Result<Analysis> unrepaired = analyze_surface(*fin, options);
  ASSERT_TRUE(unrepaired.ok());
  EXPECT_EQ(unrepaired->affine_attempts.size(), 1u);
}

// The fin's first sorting alone, neither rounds nor single edits: not clean
// with the paper's stretch, clean with the next, which ends the retries.
TEST(AffineRetries, TheFirstCleanAttemptEndsThem) {
  const Result<SurfaceMesh> fin = read_surface(std::string(HEXSORT_DATA_DIR) + "/fin_small.stl");
  ASSERT_TRUE(fin.ok()) << fin.status().message();
  PipelineOptions options;
  options.repair.polish.max_trials = 0;
  options.repair.max_rounds = 0;
  const Result<Analysis> r = analyze_surface(*fin, options);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->affine_attempts.size(), 2u);
  EXPECT_FALSE(r->affine_attempts[0].clean);
  EXPECT_TRUE(r->affine_attempts[1].clean);
  EXPECT_EQ(r->kept_affine_attempt, 1);
}

// A size asked for that takes the surface beyond the budget: kept, and the
// repair held where it starts. With no degeneracy that stops the method, the
// result is as good as any stretch can make it (settled, not clean): no other
// stretch is tried.
TEST(AffineRetries, ASurfaceForcedBeyondTheBudgetEndsThemWhenSettled) {
  PipelineOptions options;
  options.resize.force = true;
  options.resize.target_size = 3;  // about 0.16% of the diagonal off the input
  const Result<Analysis> r = analyze_surface(testing::tube_surface(15, 25, 60, 1.5), options);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Analysis& a = *r;
  ASSERT_TRUE(a.resize_info.resized) << a.resize_info.reason;
  EXPECT_GT(a.resize_info.hausdorff, a.distance_budget);
  ASSERT_EQ(a.affine_attempts.size(), 1u);
  const AffineAttempt& t = a.affine_attempts[0];
  EXPECT_EQ(t.structural, 0);
  EXPECT_TRUE(t.settled);
  EXPECT_FALSE(t.clean);
  EXPECT_GT(t.distance_limit, a.distance_budget);
  EXPECT_LE(t.distance, t.distance_limit);
  EXPECT_EQ(a.repair_info.distance_limit, t.distance_limit);
}

// When no attempt is clean, the best is kept: here a thin lens with neither
// feature edges nor a rim prism, read without the facing, is one captive
// patch in every stretch, which nothing repairs. Every order is tried, and
// on a tie the earliest is kept.
TEST(AffineRetries, WithNoCleanAttemptTheBestIsKept) {
  PipelineOptions options;
  options.resize_enabled = false;
  options.sorting.split_sheets = options.sorting.carve_partners = false;
  options.repair.polish.max_trials = 0;
  options.repair.max_rounds = 2;
  const Result<Analysis> r = analyze_surface(testing::ellipsoid_surface(6, 5, 1, 10, 1.0), options);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Analysis& a = *r;
  ASSERT_EQ(a.affine_attempts.size(), 6u);
  const AffineAttempt& kept = a.affine_attempts[a.kept_affine_attempt];
  EXPECT_EQ(kept.scale, a.phi.scale);
  EXPECT_EQ(kept.structural, degeneracy_score(a.sorting).structural);
  EXPECT_GT(kept.structural, 0);
  for (std::size_t i = 0; i < a.affine_attempts.size(); ++i) {
    const AffineAttempt& t = a.affine_attempts[i];
    EXPECT_FALSE(t.clean) << i;
    const auto score = [](const AffineAttempt& x) {
      return std::make_pair(x.structural, x.repairable);
    };
    EXPECT_GE(score(t), score(kept)) << i;
    if (static_cast<int>(i) < a.kept_affine_attempt) {
      EXPECT_GT(score(t), score(kept)) << i;
    }
  }
}

// A clean attempt in which one patch holds more than
// PipelineOptions::poor_structure_share of the area is tried again, at most
// affine_structure_retries times; of the clean attempts, the one with the
// most area in pairs is kept, the earliest on a tie. A share of 0 makes
// every clean attempt poor, so the fin (clean at once) takes every retry.
TEST(AffineRetries, ACleanResultWithOneDominantPatchIsTriedAgain) {
  const Result<SurfaceMesh> fin = read_surface(std::string(HEXSORT_DATA_DIR) + "/fin_small.stl");
  ASSERT_TRUE(fin.ok()) << fin.status().message();
  PipelineOptions options;
  const Result<Analysis> as_is = analyze_surface(*fin, options);
  ASSERT_TRUE(as_is.ok()) << as_is.status().message();
  ASSERT_EQ(as_is->affine_attempts.size(), 1u);  // 14% in its largest patch: no retry
  ASSERT_TRUE(as_is->affine_attempts[0].clean);
  EXPECT_LT(as_is->affine_attempts[0].shares.largest, options.poor_structure_share);

  std::vector<std::string> notes;
  options.note = [&notes](const std::string& line) { notes.push_back(line); };
  options.poor_structure_share = 0.0;
  const Result<Analysis> r = analyze_surface(*fin, options);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Analysis& a = *r;
  ASSERT_EQ(a.affine_attempts.size(), 1u + options.affine_structure_retries);
  const AffineAttempt& kept = a.affine_attempts[a.kept_affine_attempt];
  EXPECT_TRUE(kept.clean);
  EXPECT_EQ(kept.scale, a.phi.scale);
  const PatchAreaShares shares = patch_area_shares(a.surface, a.sorting);
  EXPECT_EQ(kept.shares.paired, shares.paired);
  EXPECT_EQ(kept.shares.largest, shares.largest);
  EXPECT_EQ(a.affine_attempts[0].shares.paired, as_is->affine_attempts[0].shares.paired);
  for (std::size_t i = 0; i < a.affine_attempts.size(); ++i) {
    const AffineAttempt& t = a.affine_attempts[i];
    if (!t.clean) continue;
    EXPECT_LE(t.shares.paired, kept.shares.paired) << i;
    if (static_cast<int>(i) < a.kept_affine_attempt) {
      EXPECT_LT(t.shares.paired, kept.shares.paired) << i;
    }
  }
  const std::string first = "clean with diag(1.1, 1.2, 1.3), but one patch holds ";
  ASSERT_FALSE(notes.empty());
  EXPECT_EQ(std::count_if(notes.begin(), notes.end(),
                          [&](const std::string& n) { return n.rfind(first, 0) == 0; }),
            1);
  // No retry for structure when none is allowed.
  options.affine_structure_retries = 0;
  const Result<Analysis> none = analyze_surface(*fin, options);
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->affine_attempts.size(), 1u);
  EXPECT_EQ(none->surface.vertices, as_is->surface.vertices);
}

}  // namespace
}  // namespace hexsort
