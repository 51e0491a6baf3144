// Stage 6 between rounds: the tets of an edited surface redone only where the
// edits reached, the step of a round that does it, and the loop that uses it.
#include <gtest/gtest.h>

#include <algorithm>
#include <optional>
#include <set>

#include "affine.h"
#include "data_parts.h"
#include "delaunay.h"
#include "geometry.h"
#include "local_retet.h"
#include "pipeline.h"
#include "repair.h"
#include "repair_round.h"
#include "resize.h"
#include "shapes.h"
#include "surface_edit.h"
#include "tet_checks.h"

namespace hexsort {
namespace {

using testing::expect_valid;

std::set<Tet> tet_set(const TetMesh& m) {
  std::set<Tet> out;
  for (Tet t : m.tets) {
    std::sort(t.begin(), t.end());
    out.insert(t);
  }
  return out;
}

// A box, its tets, and the box after a batch of collapses, splits and flips
// on its faces (flat, so every edit passes the editor's checks).
struct Edited {
  SurfaceMesh before, after;
  TetMesh tets;
  std::vector<int> vertex_map;
  int collapses = 0, splits = 0, flips = 0;
};

Edited edited_box() {
  Edited e;
  e.before = testing::box_surface(100, 60, 40, 5.0);
  auto tets = constrained_delaunay(e.before, {});
  EXPECT_TRUE(tets.ok());
  e.tets = std::move(tets.value());
  EditOptions options;
  options.tolerance = 1e-6;
  SurfaceEditor editor(e.before, dihedral_feature_edges(e.before, 30.0), options);
  for (std::size_t f = 0; f < e.before.triangles.size(); ++f) {
    const Tri& t = e.before.triangles[f];
    if (f % 97 == 0) e.collapses += editor.collapse(t[0], t[1]);
    if (f % 101 == 3) e.splits += editor.split(t[1], t[2]);
    if (f % 103 == 5) e.flips += editor.flip(t[2], t[0]);
  }
  e.after = editor.result(nullptr, &e.vertex_map);
  return e;
}

TEST(LocalRetet, EditedBoxIsRedoneOnlyWhereEdited) {
  Edited e = edited_box();
  ASSERT_GT(e.collapses, 0);
  ASSERT_GT(e.splits, 0);
  ASSERT_GT(e.flips, 0);
  ASSERT_EQ(e.vertex_map.size(), e.before.vertices.size());
  EXPECT_TRUE(std::count(e.vertex_map.begin(), e.vertex_map.end(), -1) > 0);  // collapsed

  LocalRetetInfo info;
  auto local = retetrahedralize_locally(e.tets, e.after, e.vertex_map, {}, {}, &info);
  ASSERT_TRUE(local.ok()) << local.status().message();
  expect_valid(*local, e.after);
  EXPECT_EQ(local->vertices, e.after.vertices);  // no Steiner point, every new vertex used
  EXPECT_EQ(local->steiner_points(), 0);
  EXPECT_GT(info.changed_vertices, 0);
  EXPECT_GT(info.cavity_tets, 0);
  EXPECT_LT(info.cavity_tets, static_cast<int>(e.tets.tets.size()) / 2);
  EXPECT_EQ(info.attempts, 1);
  // The tets away from the edits are the old ones, renumbered.
  std::set<Tet> kept;
  for (Tet t : e.tets.tets) {
    bool mapped = true;
    for (int& v : t) mapped &= (v = e.vertex_map[v]) >= 0;
    std::sort(t.begin(), t.end());
    if (mapped) kept.insert(t);
  }
  const std::set<Tet> now = tet_set(*local);
  int shared = 0;
  for (const Tet& t : kept) shared += now.count(t) > 0;
  EXPECT_GE(shared, static_cast<int>(e.tets.tets.size()) - info.cavity_tets);
}

TEST(LocalRetet, NoEditKeepsEveryTet) {
  SurfaceMesh s = testing::box_surface(100, 60, 40, 8.0);
  auto tets = constrained_delaunay(s, {});
  ASSERT_TRUE(tets.ok());
  std::vector<int> identity(s.vertices.size());
  for (std::size_t v = 0; v < identity.size(); ++v) identity[v] = static_cast<int>(v);
  LocalRetetInfo info;
  auto local = retetrahedralize_locally(*tets, s, identity, {}, {}, &info);
  ASSERT_TRUE(local.ok()) << local.status().message();
  EXPECT_EQ(info.changed_vertices, 0);
  EXPECT_EQ(info.cavity_tets, 0);
  EXPECT_EQ(tet_set(*local), tet_set(*tets));
  expect_valid(*local, s);
}

TEST(LocalRetet, RefusesWhatItCannotVouchFor) {
  Edited e = edited_box();
  // A vertex map of the wrong size, or one that sends two vertices to one.
  std::vector<int> short_map(e.vertex_map.begin(), e.vertex_map.end() - 1);
  EXPECT_FALSE(retetrahedralize_locally(e.tets, e.after, short_map, {}).ok());
  std::vector<int> twice = e.vertex_map;
  for (std::size_t v = 1; v < twice.size(); ++v)
    if (twice[v] >= 0 && twice[0] >= 0) {
      twice[v] = twice[0];
      break;
    }
  EXPECT_FALSE(retetrahedralize_locally(e.tets, e.after, twice, {}).ok());
  // An old mesh with a Steiner point: its tets cannot be renumbered.
  TetMesh steiner = e.tets;
  steiner.vertices.push_back({50, 30, 20});
  std::vector<int> map = e.vertex_map;
  map.push_back(-1);
  auto r = retetrahedralize_locally(steiner, e.after, map, {});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("Steiner"), std::string::npos);
  // A cavity over the share allowed.
  LocalRetetOptions small;
  small.max_cavity_share = 1e-6;
  small.extra_rings = 0;
  EXPECT_FALSE(retetrahedralize_locally(e.tets, e.after, e.vertex_map, {}, small).ok());
}

TEST(LocalRetet, RepairLoopUsesItAndStaysValid) {
  SurfaceMesh s = testing::tube_surface(15, 25, 60, 1.5, 1, 0.2);
  AffineMap phi = symmetry_breaking_map(s);
  auto a = sort_with_repairs(s, s, phi, {}, {}, {});
  auto b = sort_with_repairs(s, s, phi, {}, {}, {});
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_GE(a->info.degeneracies_per_round.size(), 2u);  // at least one round after the first
  EXPECT_GT(a->info.local_tetrahedralizations, 0);
  expect_valid(a->tets, apply_forward(phi, a->surface));
  EXPECT_EQ(a->tets.tets, b->tets.tets);  // deterministic
  // The loop sorts without tet blocks; the sorting it hands on has them, and
  // is the one its tets and surface give afresh.
  EXPECT_EQ(a->sorting.tet_block.size(), a->tets.tets.size());
  EXPECT_EQ(a->sorting.degeneracies.count("unassigned_tets"), 1u);
  Sorting fresh = sort_tets(a->tets, apply_forward(phi, a->surface));
  count_informative_degeneracies(a->surface, a->tets, fresh, RepairOptions{}.feature_angle_degrees);
  testing::expect_same_sorting(a->sorting, fresh);
  RepairOptions full;
  full.local_tetrahedralization = false;
  auto c = sort_with_repairs(s, s, phi, full, {}, {});
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->info.local_tetrahedralizations, 0);
  expect_valid(c->tets, apply_forward(phi, c->surface));
}

// The step a round and a single edit share (repair_round.h): the edited box
// redone around the edits, peeled, sorted, flipped and measured, as the
// same tets sorted afresh would be.
TEST(RepairRound, EditedSurfaceIsRedoneLocallyAndSorted) {
  Edited e = edited_box();
  const SurfaceDistance input(e.before);
  RoundDistance measure(input);
  EditOptions peel;
  peel.tolerance = 1e-6;
  const TetFlipOptions flips;
  FlipMemo memo;
  RoundSortingOptions step;
  step.previous = &e.tets;
  step.vertex_map = &e.vertex_map;
  step.peel = &peel;
  step.flat_angle_degrees = 1.0;
  step.flips = &flips;
  step.flip_memo = &memo;
  step.distance = &measure;
  SurfaceMesh surface = e.after, mapped = e.after;
  std::optional<DistanceBeside> distance;
  RoundSorting r = tetrahedralize_and_sort(surface, mapped, {}, {}, step, distance);
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  EXPECT_TRUE(r.local);
  expect_valid(r.tets, mapped);
  EXPECT_EQ(surface.triangles, mapped.triangles);  // a peel changes both alike
  ASSERT_TRUE(distance && distance->started());
  const DistanceBeside::Measured d = distance->get();
  EXPECT_GE(d.value, 0.0);
  EXPECT_LT(d.value, 1e-3);           // the box's faces are flat: the edits keep them
  EXPECT_EQ(r.warm_up.seconds, 0.0);  // none asked for
  const Sorting fresh = sort_tets(r.tets, mapped);
  EXPECT_EQ(r.sorting.labels, fresh.labels);
  EXPECT_EQ(r.sorting.triangle_patch, fresh.triangle_patch);
  EXPECT_EQ(r.sorting.degeneracies, fresh.degeneracies);
}

TEST(RepairRound, LocalFailureIsReturnedOrMeshedWhole) {
  Edited e = edited_box();
  TetMesh steiner = e.tets;  // its tets cannot be renumbered: the local run fails
  steiner.vertices.push_back({50, 30, 20});
  std::vector<int> map = e.vertex_map;
  map.push_back(-1);
  const SurfaceDistance input(e.before);
  RoundDistance measure(input);
  RoundSortingOptions step;
  step.previous = &steiner;
  step.vertex_map = &map;
  step.whole_when_local_fails = false;
  step.warm_up = &measure;
  step.distance = &measure;
  SurfaceMesh surface = e.after, mapped = e.after;
  std::optional<DistanceBeside> distance;
  RoundSorting dropped = tetrahedralize_and_sort(surface, mapped, {}, {}, step, distance);
  EXPECT_FALSE(dropped.status.ok());
  EXPECT_TRUE(dropped.tets.tets.empty());
  EXPECT_FALSE(distance.has_value());       // nothing to measure
  EXPECT_EQ(dropped.warm_up.seconds, 0.0);  // no whole run, so no warm-up
  step.whole_when_local_fails = true;
  RoundSorting whole = tetrahedralize_and_sort(surface, mapped, {}, {}, step, distance);
  ASSERT_TRUE(whole.status.ok()) << whole.status.message();
  EXPECT_FALSE(whole.local);
  EXPECT_GT(whole.warm_up.seconds, 0.0);  // measured while TetGen ran
  expect_valid(whole.tets, mapped);
  EXPECT_EQ(whole.peeled, 0);  // no peel asked for
  ASSERT_TRUE(distance.has_value());
  EXPECT_NEAR(distance->get().value, whole.warm_up.value, 1e-12);  // same surface, same value
}

TEST(RepairPlan, FrozenVerticesAreNotEdited) {
  SurfaceMesh s = testing::tube_surface(15, 25, 60, 1.5, 1, 0.2);
  SurfaceMesh mapped = apply_forward(symmetry_breaking_map(s), s);
  auto tets = constrained_delaunay(mapped, {});
  ASSERT_TRUE(tets.ok());
  const Sorting sorting = sort_tets(*tets, mapped);
  RepairOptions options;
  auto features = dihedral_feature_edges(s, options.feature_angle_degrees);
  std::map<std::string, int> applied;
  std::vector<int> map;
  auto copy = features;
  SurfaceMesh edited =
      plan_and_apply_repairs(s, *tets, sorting, copy, options, applied, nullptr, nullptr, &map);
  ASSERT_FALSE(applied.empty());  // something to repair
  EXPECT_NE(edited.triangles, s.triangles);

  const std::vector<char> all(s.vertices.size(), 1);
  std::map<std::string, int> none;
  copy = features;
  SurfaceMesh frozen =
      plan_and_apply_repairs(s, *tets, sorting, copy, options, none, nullptr, nullptr, &map, &all);
  EXPECT_TRUE(none.empty());
  EXPECT_EQ(frozen.triangles, s.triangles);
  EXPECT_EQ(frozen.vertices, s.vertices);
  for (std::size_t v = 0; v < map.size(); ++v) EXPECT_EQ(map[v], static_cast<int>(v));
  // Without a self-intersection to avoid, the careful plan is the plain one.
  std::map<std::string, int> careful;
  std::vector<int> careful_map;
  int replans = 0;
  copy = features;
  SurfaceMesh same = plan_without_self_intersections(s, *tets, sorting, copy, options, careful,
                                                     nullptr, nullptr, careful_map, &replans);
  EXPECT_EQ(replans, 0);
  EXPECT_EQ(same.triangles, edited.triangles);
  EXPECT_EQ(careful, applied);
}

// What a structure retry holds (RepairOptions::structure_retries): the
// vertices on the rails of paired patches, which the plan then leaves where
// they are, while it still edits elsewhere.
TEST(RepairPlan, PairedRailVerticesHeldStayPut) {
  const SurfaceMesh s = testing::data_part("fin_small.stl");
  SurfaceMesh mapped = apply_forward(symmetry_breaking_map(s), s);
  auto tets = constrained_delaunay(mapped, {});
  ASSERT_TRUE(tets.ok());
  const Sorting sorting = sort_tets(*tets, mapped);
  const std::vector<char> held = paired_rail_vertices(s, sorting);
  ASSERT_EQ(held.size(), s.vertices.size());
  // Exactly the vertices of the rails of paired patches.
  std::vector<char> expected(s.vertices.size(), 0);
  int paired = 0;
  for (const Patch& p : sorting.patches) {
    if (p.pair < 0) continue;
    ++paired;
    for (int r : p.rails)
      for (int v : sorting.rails[r].vertices) expected[v] = 1;
  }
  ASSERT_GT(paired, 0);
  EXPECT_EQ(held, expected);
  const int n_held = static_cast<int>(std::count(held.begin(), held.end(), 1));
  EXPECT_GT(n_held, 0);
  EXPECT_LT(n_held, static_cast<int>(s.vertices.size()));

  RepairOptions options;
  const auto features = dihedral_feature_edges(s, options.feature_angle_degrees);
  auto copy = features;
  std::map<std::string, int> plain, holding;
  std::vector<int> plain_map, map;
  SurfaceMesh edited = plan_without_self_intersections(s, *tets, sorting, copy, options, plain,
                                                       nullptr, nullptr, plain_map);
  // Unheld, the plan moves or removes some of them.
  bool touched = false;
  for (std::size_t v = 0; v < held.size(); ++v)
    if (held[v]) touched |= plain_map[v] < 0 || edited.vertices[plain_map[v]] != s.vertices[v];
  EXPECT_TRUE(touched);
  copy = features;
  SurfaceMesh kept = plan_without_self_intersections(s, *tets, sorting, copy, options, holding,
                                                     nullptr, nullptr, map, nullptr, &held);
  EXPECT_FALSE(holding.empty());  // edits elsewhere still
  for (std::size_t v = 0; v < held.size(); ++v) {
    if (!held[v]) continue;
    ASSERT_GE(map[v], 0) << v;
    EXPECT_EQ(kept.vertices[map[v]], s.vertices[v]) << v;
  }
}

TEST(RepairScore, StructuralDegeneraciesComeFirst) {
  Sorting captive, flat;
  captive.degeneracies = {{"captive_patches", 1}, {"flat_12_tets", 0}};
  flat.degeneracies = {{"captive_patches", 0}, {"flat_12_tets", 100}};
  EXPECT_GT(repairable_degeneracies(flat), repairable_degeneracies(captive));
  EXPECT_LT(degeneracy_score(flat), degeneracy_score(captive));
  EXPECT_EQ(degeneracy_score(captive).structural, 1);
  EXPECT_EQ(degeneracy_score(flat).repairable, 100);
  Sorting tiny;
  tiny.degeneracies = {{"prisms_under_3_tets", 2}, {"rails_with_loose_ends", 1}};
  EXPECT_EQ(degeneracy_score(tiny).structural, 3);
}

// data/cup_small.stl turned by 45° about y (in doubles): in its third round
// the cavity TetGen is given for the edits sends its boundary recovery into
// flips without end. That run was waited for up to the user's limit (600 s
// by default), and a grown cavity twice more; now it is stopped at the later
// runs' limit, no grown cavity is tried, the whole surface is
// tetrahedralized in its place, and the part ends clean.
TEST(LocalRetet, AStuckCavityIsStoppedAndTheWholeSurfaceTried) {
  PipelineOptions options;
  options.repair.later_tetgen_min_seconds = 1;  // the first round's run is ~20 ms
  Result<Analysis> a =
      analyze_surface(testing::turned(testing::data_part("cup_small.stl"), 0, 45, 0), options);
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_EQ(a->repair_info.tetgen_time_outs, 1);
  EXPECT_GE(a->repair_info.later_tetgen_time_limit, 1.0);
  EXPECT_LT(a->repair_info.later_tetgen_time_limit, options.delaunay.time_limit_seconds);
  EXPECT_GT(a->repair_info.degeneracies_per_round.size(), 3u);  // rounds went on after it
  EXPECT_EQ(degeneracy_score(a->sorting).structural, 0);
}

}  // namespace
}  // namespace hexsort
