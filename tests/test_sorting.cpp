// Stage 5 tests on surfaces the tests build: labels, prisms, rails, patches, pairs.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "geometry.h"
#include "pipeline.h"
#include "repair.h"
#include "shapes.h"
#include "sorting.h"
#include "tet_checks.h"

namespace hexsort {
namespace {

using testing::box_surface;
using testing::tube_surface;

int count_kind(const Sorting& s, PrismKind kind) {
  int n = 0;
  for (const auto& p : s.primary_prisms) n += p.kind == kind;
  return n;
}
int count_kind(const Sorting& s, PatchKind kind) {
  int n = 0;
  for (const auto& p : s.patches) n += p.kind == kind;
  return n;
}
int label_count(const Sorting& s, int label) {
  auto it = s.histogram.find(label);
  return it == s.histogram.end() ? 0 : it->second;
}

Analysis analyze_or_die(SurfaceMesh surface) {
  auto a = analyze_surface(std::move(surface));
  EXPECT_TRUE(a.ok()) << a.status().message();
  return std::move(a.value());
}

// Invariants every clean sorting has, whatever the part.
void expect_clean_structure(const Analysis& a) {
  const Sorting& s = a.sorting;
  for (std::size_t p = 0; p < s.primary_prisms.size(); ++p) {
    const PrimaryPrism& prism = s.primary_prisms[p];
    EXPECT_TRUE(prism.chain) << "prism " << p;
    ASSERT_EQ(prism.rails.size(), 3u) << "prism " << p;
    for (int r : prism.rails) EXPECT_EQ(s.rails[r].prism, static_cast<int>(p));
    // A chain of n tets has n + 1 walked faces, ends included; a loop has n.
    std::size_t expected = prism.kind == PrismKind::kLoop ? prism.tets.size()
                           : prism.kind == PrismKind::kDegenerate
                               ? prism.tets.size()  // the 34-tet closes it at a vertex
                               : prism.tets.size() + 1;
    EXPECT_EQ(prism.cross_sections.size(), expected) << "prism " << p;
    // Every cross-section is a face shared by consecutive tets of the stack.
    for (std::size_t i = 1; i + 1 < prism.tets.size(); ++i) {
      FaceKey f = face_key(prism.cross_sections[i]);
      std::set<int> a0(a.tets.tets[prism.tets[i - 1]].begin(),
                       a.tets.tets[prism.tets[i - 1]].end());
      std::set<int> a1(a.tets.tets[prism.tets[i]].begin(), a.tets.tets[prism.tets[i]].end());
      for (int v : f) {
        EXPECT_TRUE(a0.count(v) && a1.count(v)) << "prism " << p << " section " << i;
      }
    }
  }
  for (const auto& [name, count] : s.degeneracies) {
    // Present on the corpus's clean parts too; the repair stage removes them.
    if (name == "flat_12_tets" || name == "flat_01_tets" || name == "folded_rails" ||
        name == "rail_edges_inside_patches" || name == "fused_rail_segments")
      continue;
    EXPECT_EQ(count, 0) << name;
  }
  // Every tet is in a block, every surface triangle in a patch.
  for (int b : s.tet_block) EXPECT_GE(b, 0);
  for (int p : s.triangle_patch) EXPECT_GE(p, 0);
}

TEST(SortingLabels, SingleTetIsAllSurface) {
  SurfaceMesh tet;
  tet.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  tet.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  Analysis a = analyze_or_die(tet);
  ASSERT_EQ(a.tets.tets.size(), 1u);
  EXPECT_EQ(a.sorting.labels[0], 0);  // no internal edge, no internal face
  EXPECT_EQ(label_name(a.sorting.labels[0]), "00");
  EXPECT_TRUE(a.sorting.primary_prisms.empty());
  EXPECT_EQ(a.sorting.patches.size(), 1u);
}

TEST(SortingLabels, NamesAndSaddleLabel) {
  EXPECT_EQ(label_name(kLabel01), "01");
  EXPECT_EQ(label_name(kLabel64), "64");
  EXPECT_EQ(label_name(kLabel144), "144");
}

TEST(SortingLabels, HistogramCountsEveryTet) {
  Analysis a = analyze_or_die(box_surface(10, 8, 6, 2.0));
  int total = 0;
  for (const auto& [label, count] : a.sorting.histogram) total += count;
  EXPECT_EQ(total, static_cast<int>(a.tets.tets.size()));
  // Labels are consistent with the tet's surface faces: 33 has one, 12 two, 01 three.
  for (std::size_t t = 0; t < a.tets.tets.size(); ++t) {
    int surface_faces = 0;
    for (int n : a.tets.neighbours[t]) surface_faces += n < 0;
    int label = a.sorting.labels[t] == kLabel144 ? 44 : a.sorting.labels[t];
    EXPECT_EQ(label % 10, 4 - surface_faces);
  }
}

TEST(SortingBox, MatchesDesignFigures) {
  Analysis a = analyze_or_die(box_surface(100, 60, 40, 2.0));
  const Sorting& s = a.sorting;
  EXPECT_EQ(label_count(s, kLabel64), 4);
  EXPECT_EQ(s.primary_prisms.size(), 12u);
  EXPECT_EQ(count_kind(s, PrismKind::kRegular), 4);
  EXPECT_EQ(count_kind(s, PrismKind::kDegenerate), 8);
  EXPECT_EQ(s.rails.size(), 36u);
  EXPECT_EQ(s.patches.size(), 14u);
  EXPECT_EQ(count_kind(s, PatchKind::kExtrusion), 2);
  EXPECT_EQ(count_kind(s, PatchKind::kEdge), 12);
  ASSERT_EQ(s.extrusion_pairs.size(), 1u);
  EXPECT_EQ(s.secondary_prisms.size(), 12u);
  EXPECT_GT(s.extrusion_pairs[0].connecting_tets, 100);
  expect_clean_structure(a);
  // The pair is top and bottom: the thin direction of the box is z.
  for (int p : {s.extrusion_pairs[0].source, s.extrusion_pairs[0].target}) {
    for (int f : s.patches[p].triangles) {
      const Tri& t = a.surface.triangles[f];
      double z = a.surface.vertices[t[0]][2];
      EXPECT_TRUE(z == 0.0 || z == 40.0);
      EXPECT_EQ(a.surface.vertices[t[1]][2], z);
    }
  }
}

// Two patches pair only when they are of a size: asking the box's top and
// bottom (equal areas) for more than equality leaves both captive.
TEST(SortingBox, UnbalancedPatchesDoNotPair) {
  Analysis a = analyze_or_die(box_surface(100, 60, 40, 2.0));
  EXPECT_EQ(a.sorting.degeneracies.at("unbalanced_pairs_refused"), 0);
  SortingOptions strict;
  strict.min_pair_area_ratio = 1.5;
  const Sorting s = sort_tets(a.tets, apply_forward(a.phi, a.surface), strict);
  EXPECT_TRUE(s.extrusion_pairs.empty());
  EXPECT_EQ(count_kind(s, PatchKind::kCaptive), 2);
  EXPECT_GE(s.degeneracies.at("unbalanced_pairs_refused"), 1);
  EXPECT_EQ(s.labels, a.sorting.labels);  // the labels and prisms do not change
  EXPECT_EQ(s.primary_prisms.size(), a.sorting.primary_prisms.size());
}

TEST(SortingShares, LargestPatchAndPairedAreaByArea) {
  // Triangles of areas 1, 1 and 2: the first two a paired patch, the third an edge patch.
  SurfaceMesh m;
  m.vertices = {{0, 0, 0}, {2, 0, 0}, {0, 1, 0}, {0, 0, 5}, {2, 0, 5},
                {0, 1, 5}, {0, 0, 9}, {4, 0, 9}, {0, 1, 9}};
  m.triangles = {{0, 1, 2}, {3, 4, 5}, {6, 7, 8}};
  Sorting s;
  s.triangle_patch = {0, 0, 1};
  s.patches.resize(2);
  s.patches[0].kind = PatchKind::kExtrusion;
  s.patches[1].kind = PatchKind::kEdge;
  PatchAreaShares shares = patch_area_shares(m, s);
  EXPECT_DOUBLE_EQ(shares.largest, 0.5);
  EXPECT_DOUBLE_EQ(shares.paired, 0.5);
  s.patches[0].kind = PatchKind::kCaptive;
  s.triangle_patch = {0, 1, 1};
  shares = patch_area_shares(m, s);
  EXPECT_DOUBLE_EQ(shares.largest, 0.75);
  EXPECT_DOUBLE_EQ(shares.paired, 0.0);
}

TEST(SortingTube, MatchesDesignFigures) {
  Analysis a = analyze_or_die(tube_surface(15, 25, 60, 1.5));
  const Sorting& s = a.sorting;
  EXPECT_EQ(label_count(s, kLabel64), 0);
  EXPECT_EQ(s.primary_prisms.size(), 2u);
  EXPECT_EQ(count_kind(s, PrismKind::kLoop), 2);
  EXPECT_EQ(s.patches.size(), 6u);
  EXPECT_EQ(count_kind(s, PatchKind::kExtrusion), 2);
  EXPECT_EQ(count_kind(s, PatchKind::kEdge), 4);
  EXPECT_EQ(s.extrusion_pairs.size(), 1u);
  for (const Rail& r : s.rails) EXPECT_TRUE(r.closed);
  expect_clean_structure(a);
}

TEST(SortingTube, WithoutAffineStillSorts) {
  PipelineOptions o;
  o.affine = false;
  auto a = analyze_surface(tube_surface(15, 25, 60, 1.5), o);
  ASSERT_TRUE(a.ok());
  EXPECT_FALSE(a->sorting.primary_prisms.empty());
  EXPECT_TRUE(a->phi.identity());
}

TEST(SortingDeterminism, SameInputSameSorting) {
  Analysis a = analyze_or_die(box_surface(30, 20, 10, 2.0));
  Analysis b = analyze_or_die(box_surface(30, 20, 10, 2.0));
  EXPECT_EQ(a.sorting.labels, b.sorting.labels);
  EXPECT_EQ(a.sorting.tet_prism, b.sorting.tet_prism);
  EXPECT_EQ(a.sorting.triangle_patch, b.sorting.triangle_patch);
}

// Without tet blocks, a sorting is the same but for them and the count of
// tets in none.
TEST(SortingDeterminism, WithoutTetBlocksTheRestIsTheSame) {
  const SurfaceMesh surface = apply_forward(symmetry_breaking_map(box_surface(30, 20, 10, 2.0)),
                                            box_surface(30, 20, 10, 2.0));
  Result<TetMesh> tets = constrained_delaunay(surface, {});
  ASSERT_TRUE(tets.ok()) << tets.status().message();
  SortingOptions without;
  without.tet_blocks = false;
  const Sorting a = sort_tets(*tets, surface);
  Sorting b = sort_tets(*tets, surface, without);
  EXPECT_EQ(a.tet_block.size(), tets->tets.size());
  EXPECT_TRUE(b.tet_block.empty());
  EXPECT_TRUE(b.block_kinds.empty());
  EXPECT_EQ(b.degeneracies.count("unassigned_tets"), 0u);
  b.tet_block = a.tet_block;
  b.degeneracies["unassigned_tets"] = a.degeneracies.at("unassigned_tets");
  testing::expect_same_sorting(a, b);
  EXPECT_EQ(degeneracy_score(a), degeneracy_score(b));
}

// The slots the edge index notes per triangle side as it is built are those
// find gives, and the topology's sides and faces agree with them.
TEST(SurfaceTopology, SideSlotsAreTheSlotsFindGives) {
  const SurfaceMesh surface = box_surface(30, 20, 10, 2.0);
  std::vector<int> sides;
  const SurfaceEdgeIndex index(surface.triangles, surface.vertices.size(), &sides);
  ASSERT_EQ(sides.size(), 3 * surface.triangles.size());
  std::set<int> used;
  for (std::size_t f = 0; f < surface.triangles.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Tri& t = surface.triangles[f];
      EXPECT_EQ(sides[3 * f + k], index.find(t[k], t[(k + 1) % 3]));
      used.insert(sides[3 * f + k]);
    }
  EXPECT_EQ(used.size(), index.slots());  // a closed surface: every edge on two sides
  EXPECT_EQ(2 * index.slots(), sides.size());
  const SurfaceTopology topology(surface, surface.vertices.size());
  EXPECT_EQ(topology.triangle_edge_slot, sides);
  EXPECT_EQ(topology.edges.other, index.other);
  for (std::size_t e = 0; e < topology.edge_faces.size(); ++e)
    for (int f : topology.edge_faces[e]) {
      ASSERT_GE(f, 0);
      const int* side = &topology.triangle_edge_slot[3 * f];
      EXPECT_TRUE(side[0] == static_cast<int>(e) || side[1] == static_cast<int>(e) ||
                  side[2] == static_cast<int>(e));
    }
}

// Built on two threads, a large surface's topology is the one-thread one.
TEST(SurfaceTopology, TwoThreadsGiveTheOneThreadTopology) {
  const SurfaceMesh surface = box_surface(30, 20, 10, 0.45);
  ASSERT_GE(surface.triangles.size(), 20000u);
  const SurfaceTopology one(surface, surface.vertices.size());
  const SurfaceTopology two(surface, surface.vertices.size(), true);
  EXPECT_EQ(one.edges.start, two.edges.start);
  EXPECT_EQ(one.edges.other, two.edges.other);
  EXPECT_EQ(one.triangle_edge_slot, two.triangle_edge_slot);
  EXPECT_EQ(one.triangle_across, two.triangle_across);
  EXPECT_EQ(one.edge_faces, two.edge_faces);
  EXPECT_EQ(one.triangle_area, two.triangle_area);
  EXPECT_EQ(one.triangle_normal, two.triangle_normal);
  EXPECT_EQ(one.vertex_triangles.start, two.vertex_triangles.start);
  EXPECT_EQ(one.vertex_triangles.items, two.vertex_triangles.items);
}

// A mesh above the two-thread threshold is labelled on two threads: the
// sorting is the one-thread sorting, field by field.
TEST(SortingDeterminism, TwoThreadLabelsGiveTheOneThreadSorting) {
  const SurfaceMesh surface = apply_forward(symmetry_breaking_map(box_surface(30, 20, 10, 0.9)),
                                            box_surface(30, 20, 10, 0.9));
  Result<TetMesh> tets = constrained_delaunay(surface, {});
  ASSERT_TRUE(tets.ok()) << tets.status().message();
  SortingOptions one, two;
  one.two_thread_labels_from = 0;
  two.two_thread_labels_from = 1000;
  ASSERT_GT(tets->tets.size(), two.two_thread_labels_from);
  const Sorting a = sort_tets(*tets, surface, one);
  const Sorting b = sort_tets(*tets, surface, two);
  testing::expect_same_sorting(a, b);
  EXPECT_GT(label_count(a, kLabel33), 0);
  EXPECT_GT(label_count(a, kLabel44), 0);
}

// The heatsink's first fin (data/fin_small.stl, 4 from the base's side): the
// prism beside the fin root and the one under it both lean on the root's
// concave edge, and the bottom strip between their rails is their edge patch,
// not a captive patch. Without repair, so that the sorting sees the surface as
// Gmsh wrote it.
TEST(SortingBonded, StripBetweenPrismsSharingARailIsAnEdgePatch) {
  PipelineOptions options;
  options.repair.enabled = false;
  auto a = analyze_file(std::string(HEXSORT_DATA_DIR) + "/fin_small.stl", options);
  ASSERT_TRUE(a.ok()) << a.status().message();
  const Sorting& s = a->sorting;
  int bonded = 0;
  for (const Patch& patch : s.patches) {
    if (!patch.between_bonded_prisms) continue;
    ++bonded;
    EXPECT_EQ(patch.kind, PatchKind::kEdge);
    ASSERT_GE(patch.secondary, 0);
    // Its secondary prism leans on the bonded prisms, which share a rail's edges.
    const SecondaryPrism& sp = s.secondary_prisms[patch.secondary];
    ASSERT_FALSE(sp.prisms.empty());
    std::set<int> on_patch;
    for (int r : patch.rails) on_patch.insert(s.rails[r].prism);
    EXPECT_GE(on_patch.size(), 2u);
    std::set<std::uint64_t> edges_of_first;
    int shared = 0;
    for (const Rail& rail : s.rails) {
      if (rail.prism != sp.prisms[0]) continue;
      for (std::size_t i = 0; i + 1 < rail.vertices.size(); ++i)
        edges_of_first.insert(edge_key(rail.vertices[i], rail.vertices[i + 1]));
    }
    for (const Rail& rail : s.rails) {
      if (rail.prism == sp.prisms[0] || !on_patch.count(rail.prism)) continue;
      for (std::size_t i = 0; i + 1 < rail.vertices.size(); ++i)
        shared += edges_of_first.count(edge_key(rail.vertices[i], rail.vertices[i + 1])) > 0;
    }
    EXPECT_GE(shared, 3) << "the two prisms share no rail";
  }
  EXPECT_GE(bonded, 1);
  // Only a strip: asked for narrower ones than these, the sorting calls them captive.
  SortingOptions narrow;
  narrow.max_strip_triangles_per_edge = 0.1;
  const Sorting n = sort_tets(a->tets, apply_forward(a->phi, a->surface), narrow);
  int strips = 0, captive = 0;
  for (const Patch& patch : n.patches) {
    strips += patch.between_bonded_prisms;
    captive += patch.kind == PatchKind::kCaptive;
  }
  EXPECT_EQ(strips, 0);
  EXPECT_GE(captive, bonded);
  // The strips are the only place the rule applies: the clean box has none.
  Analysis box = analyze_or_die(box_surface(100, 60, 40, 2.0));
  for (const Patch& patch : box.sorting.patches) EXPECT_FALSE(patch.between_bonded_prisms);
}

// A coarse tube (8 vertices a ring inside) fills its curved walls with lone
// 34-tets. A component of 34-tets without a 54-tet is no stack, so no prism:
// its tets join the blocks around them and its edges stop cutting the
// surface, so every patch of the sorting that keeps them lies inside one
// patch of the sorting that does not.
TEST(SortingLone34, ComponentsWithoutA54TetAreNoPrisms) {
  PipelineOptions options;
  options.repair.enabled = false;
  auto a = analyze_surface(tube_surface(1.0, 2.0, 3.0, 1.0, 1, 0.2), options);
  ASSERT_TRUE(a.ok()) << a.status().message();
  const SurfaceMesh mapped = apply_forward(a.value().phi, a.value().surface);
  // Without the sheet split, which would take the coarse tube's one patch
  // apart (SortingSheets.CoarseTubeWallIsASheet).
  SortingOptions drop, keep;
  drop.split_sheets = keep.split_sheets = false;
  keep.drop_lone_34_tets = false;
  const Sorting with = sort_tets(a.value().tets, mapped, drop);
  const Sorting without = sort_tets(a.value().tets, mapped, keep);
  EXPECT_GT(with.lone_34_components, 0);
  EXPECT_EQ(without.lone_34_components, 0);
  EXPECT_EQ(with.primary_prisms.size() + with.lone_34_components, without.primary_prisms.size());
  EXPECT_LT(with.degeneracies.at("prisms_under_3_tets"),
            without.degeneracies.at("prisms_under_3_tets"));
  // Coarser patches: each patch of `without` lies inside one of `with`.
  std::vector<int> image(without.patches.size(), -1);
  for (std::size_t f = 0; f < with.triangle_patch.size(); ++f) {
    int& target = image[without.triangle_patch[f]];
    if (target < 0) target = with.triangle_patch[f];
    EXPECT_EQ(target, with.triangle_patch[f]) << "triangle " << f;
  }
  EXPECT_LE(with.patches.size(), without.patches.size());
  // Every prism left has a 54-tet, and its rails and tets point back at it.
  for (std::size_t p = 0; p < with.primary_prisms.size(); ++p) {
    const PrimaryPrism& prism = with.primary_prisms[p];
    EXPECT_LT(prism.tets_34, static_cast<int>(prism.tets.size())) << "prism " << p;
    for (int r : prism.rails) EXPECT_EQ(with.rails[r].prism, static_cast<int>(p));
    for (int t : prism.tets) EXPECT_EQ(with.tet_prism[t], static_cast<int>(p));
  }
  for (const Rail& rail : with.rails) EXPECT_GE(rail.prism, 0);
  // The freed tets are 34-tets, in no prism's block. (This tube's "prisms" are
  // all lone 34-tets: without them it has no prism and one patch, captive
  // until the sheet split takes its two walls apart.)
  int freed = 0;
  for (std::size_t t = 0; t < with.tet_prism.size(); ++t)
    if (with.tet_prism[t] < 0 && without.tet_prism[t] >= 0) {
      ++freed;
      EXPECT_EQ(with.labels[t], kLabel34);
      const int b = with.tet_block[t];
      EXPECT_TRUE(b < 0 || with.block_kinds[b] != BlockKind::kPrimaryPrism);
    }
  EXPECT_GE(freed, with.lone_34_components);
  // A finer tube has real (loop) prisms and no lone 34-tet: nothing changes.
  auto fine = analyze_surface(tube_surface(1.0, 2.0, 3.0, 0.6, 1, 0.2), options);
  ASSERT_TRUE(fine.ok()) << fine.status().message();
  const SurfaceMesh fine_mapped = apply_forward(fine.value().phi, fine.value().surface);
  const Sorting f1 = sort_tets(fine.value().tets, fine_mapped, drop);
  const Sorting f0 = sort_tets(fine.value().tets, fine_mapped, keep);
  EXPECT_EQ(f1.lone_34_components, 0);
  EXPECT_EQ(f1.primary_prisms.size(), f0.primary_prisms.size());
  EXPECT_EQ(f1.triangle_patch, f0.triangle_patch);
  EXPECT_EQ(f1.extrusion_pairs.size(), 1u);
}

}  // namespace
}  // namespace hexsort
