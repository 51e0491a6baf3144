// Stage 6 inside the tet mesh: flips among near-cospherical points that take
// small prisms apart, the surface untouched.
#include <gtest/gtest.h>

#include <algorithm>

#include "affine.h"
#include "delaunay.h"
#include "geometry.h"
#include "repair.h"
#include "shapes.h"
#include "tet_checks.h"
#include "tet_flips.h"

namespace hexsort {
namespace {

int small_prisms(const Sorting& s) {
  int n = 0;
  for (const PrimaryPrism& p : s.primary_prisms) n += p.tets.size() < 3;
  return n;
}

using testing::expect_valid;

struct Case {
  SurfaceMesh mapped;
  TetMesh tets;
  Sorting sorting;
};

// A coarse jittered pipe: Delaunay leaves one- and two-tet prisms in it.
Case coarse_tube() {
  SurfaceMesh s = testing::tube_surface(15, 25, 60, 1.5, 1, 0.2);
  Case c;
  c.mapped = apply_forward(symmetry_breaking_map(s), s);
  auto tets = constrained_delaunay(c.mapped, {});
  EXPECT_TRUE(tets.ok());
  c.tets = std::move(tets.value());
  c.sorting = sort_tets(c.tets, c.mapped);
  return c;
}

using testing::expect_same_sorting;

// The flips sort many meshes of one surface with its topology built once
// (SurfaceTopology): each sorting is the one sort_tets makes on its own.
TEST(TetFlips, SortingsWithTheSurfaceTopologyBuiltOnceAreTheSame) {
  Case c = coarse_tube();
  const SurfaceTopology topology(c.mapped, c.tets.vertices.size());
  const Sorting before = sort_tets(c.tets, c.mapped, topology);
  expect_same_sorting(before, c.sorting);
  ASSERT_GT(small_prisms(before), 0);
  const TetFlipInfo info = flip_small_prisms(c.tets, c.mapped, c.sorting, {});
  ASSERT_GT(info.flips_23 + info.flips_32, 0);
  const Sorting after = sort_tets(c.tets, c.mapped, topology);
  EXPECT_NE(after.labels, before.labels);
  expect_same_sorting(after, sort_tets(c.tets, c.mapped));
  expect_same_sorting(after, c.sorting);
  // A tet's six slots at once are the slots found edge by edge.
  for (const Tet& tet : c.tets.tets) {
    const std::array<int, 6> slots = topology.edges.tet_slots(tet);
    for (int e = 0; e < 6; ++e)
      ASSERT_EQ(slots[e], topology.edges.find(tet[kTetEdges[e][0]], tet[kTetEdges[e][1]]));
  }
  // Each triangle side's slot is the slot of that edge, and the slot's
  // triangles are the two on it.
  for (std::size_t f = 0; f < c.mapped.triangles.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Tri& t = c.mapped.triangles[f];
      const int e = topology.triangle_edge_slot[3 * f + k];
      ASSERT_EQ(e, topology.edges.find(t[k], t[(k + 1) % 3]));
      const auto& faces = topology.edge_faces[e];
      EXPECT_TRUE(faces[0] == static_cast<int>(f) || faces[1] == static_cast<int>(f));
      EXPECT_GE(faces[1], 0);
      // Each vertex lists its triangles, and the normals are unit.
      const auto around = topology.vertex_triangles[t[k]];
      EXPECT_NE(std::find(around.begin(), around.end(), static_cast<int>(f)), around.end());
      EXPECT_NEAR(dot(topology.triangle_normal[f], topology.triangle_normal[f]), 1.0, 1e-12);
    }
  std::size_t listed = 0;
  for (std::size_t v = 0; v < topology.vertex_triangles.size(); ++v)
    listed += topology.vertex_triangles[v].size();
  EXPECT_EQ(listed, 3 * c.mapped.triangles.size());
}

// The flips hand each pass's sorting the surface slots of the tets they kept
// (TetSurfaceSlots): the sortings, and so the flips, are the same as without.
TEST(TetFlips, SlotsHandedOnGiveTheSameSortingsAndFlips) {
  Case a = coarse_tube(), b = coarse_tube();
  const SurfaceTopology topology(a.mapped, a.tets.vertices.size());
  TetSurfaceSlots slots;
  expect_same_sorting(sort_tets(a.tets, a.mapped, topology, {}, slots), a.sorting);
  // Every tet's slots are found: its edges' slots, and a triangle on exactly
  // its surface faces, with that face's vertices.
  const std::size_t nt = a.tets.tets.size();
  ASSERT_EQ(slots.known, std::vector<char>(nt, 1));
  for (std::size_t t = 0; t < nt; ++t) {
    const Tet& tet = a.tets.tets[t];
    EXPECT_EQ(slots.edges[t], topology.edges.tet_slots(tet));
    for (int i = 0; i < 4; ++i) {
      const int f = slots.faces[t][i];
      ASSERT_EQ(f >= 0, a.tets.neighbours[t][i] < 0) << "tet " << t << " face " << i;
      if (f >= 0) {
        EXPECT_TRUE(same_key(face_key(a.mapped.triangles[f]), face_key(tet_face(tet, i))));
      }
    }
  }
  // Slots known for every other tet only (the rest wrong and not known), or
  // of another size, give the same sorting, and every slot found again.
  TetSurfaceSlots partial = slots;
  for (std::size_t t = 1; t < nt; t += 2) {
    partial.known[t] = 0;
    partial.edges[t] = {7, 7, 7, 7, 7, 7};
    partial.faces[t] = {7, 7, 7, 7};
  }
  expect_same_sorting(sort_tets(a.tets, a.mapped, topology, {}, partial), a.sorting);
  EXPECT_EQ(partial.edges, slots.edges);
  EXPECT_EQ(partial.faces, slots.faces);
  TetSurfaceSlots misfit;
  misfit.known.assign(3, 1);
  misfit.edges.resize(3);
  misfit.faces.resize(3);
  expect_same_sorting(sort_tets(a.tets, a.mapped, topology, {}, misfit), a.sorting);
  EXPECT_EQ(misfit.edges, slots.edges);
  // The flips with the slots handed on make the flips made without them.
  const TetFlipInfo with =
      flip_small_prisms(a.tets, a.mapped, topology, a.sorting, {}, {}, nullptr, &slots);
  const TetFlipInfo without = flip_small_prisms(b.tets, b.mapped, b.sorting, {});
  ASSERT_GT(with.flips_23 + with.flips_32, 0);
  EXPECT_EQ(with.flips_23, without.flips_23);
  EXPECT_EQ(with.flips_32, without.flips_32);
  EXPECT_EQ(a.tets.tets, b.tets.tets);
  EXPECT_EQ(a.tets.neighbours, b.tets.neighbours);
  expect_same_sorting(a.sorting, b.sorting);
  // The slots handed back are those of the flipped mesh.
  TetSurfaceSlots fresh;
  sort_tets(a.tets, a.mapped, topology, {}, fresh);
  EXPECT_EQ(slots.edges, fresh.edges);
  EXPECT_EQ(slots.faces, fresh.faces);
  EXPECT_EQ(slots.known, fresh.known);
}

TEST(TetFlips, SmallPrismsAreTakenApartAndTheMeshStaysValid) {
  Case c = coarse_tube();
  expect_valid(c.tets, c.mapped);
  const int small_before = small_prisms(c.sorting);
  const int left_before = repairable_degeneracies(c.sorting);
  const std::size_t pairs_before = c.sorting.extrusion_pairs.size();
  const std::size_t vertices = c.tets.vertices.size();
  ASSERT_GT(small_before, 0);

  const TetFlipInfo info = flip_small_prisms(c.tets, c.mapped, c.sorting, {});
  EXPECT_GT(info.flips_23 + info.flips_32, 0);
  EXPECT_LT(small_prisms(c.sorting), small_before);
  EXPECT_LT(repairable_degeneracies(c.sorting), left_before);
  EXPECT_GE(c.sorting.extrusion_pairs.size(), pairs_before);
  // The flips add no point and leave the surface as it was.
  EXPECT_EQ(c.tets.vertices.size(), vertices);
  expect_valid(c.tets, c.mapped);
  // The sorting handed back is the sorting of the mesh handed back.
  const Sorting again = sort_tets(c.tets, c.mapped);
  EXPECT_EQ(again.labels, c.sorting.labels);
  EXPECT_EQ(repairable_degeneracies(again), repairable_degeneracies(c.sorting));
}

TEST(TetFlips, SameInputSameFlips) {
  Case a = coarse_tube(), b = coarse_tube();
  flip_small_prisms(a.tets, a.mapped, a.sorting, {});
  flip_small_prisms(b.tets, b.mapped, b.sorting, {});
  EXPECT_EQ(a.tets.tets, b.tets.tets);
  EXPECT_EQ(a.tets.neighbours, b.tets.neighbours);
}

TEST(TetFlips, ATightToleranceFlipsLess) {
  // Only near-ties are the sorting's to break: with the five points of a flip
  // required on one sphere to 10⁻⁶, (almost) nothing qualifies.
  Case loose = coarse_tube(), tight = coarse_tube();
  TetFlipOptions strict;
  strict.cosphere_tolerance = 1e-6;
  const TetFlipInfo a = flip_small_prisms(loose.tets, loose.mapped, loose.sorting, {});
  const TetFlipInfo b = flip_small_prisms(tight.tets, tight.mapped, tight.sorting, {}, strict);
  EXPECT_LT(b.flips_23 + b.flips_32, a.flips_23 + a.flips_32);
  expect_valid(tight.tets, tight.mapped);
}

TEST(TetFlips, FailedSearchesAreRememberedByNeighbourhood) {
  // One flip tried per seed: some searches fail.
  Case c = coarse_tube();
  TetFlipOptions tight;
  tight.depth = 1;
  tight.max_tries_per_seed = 1;
  FlipMemo memo;
  const TetFlipInfo first = flip_small_prisms(c.tets, c.mapped, c.sorting, {}, tight, &memo);
  ASSERT_GT(first.searched, 0);
  ASSERT_FALSE(memo.failed.empty());  // small prisms are left that no search could take apart
  ASSERT_GT(small_prisms(c.sorting), 0);
  // Again on the result: every seed left failed, among the same tets, so
  // none is searched and nothing changes; without the memo, all are.
  const TetMesh before = c.tets;
  Case plain = c;
  const TetFlipInfo again = flip_small_prisms(c.tets, c.mapped, c.sorting, {}, tight, &memo);
  EXPECT_EQ(again.searched, 0);
  EXPECT_GT(again.remembered, 0);
  EXPECT_EQ(again.flips_23 + again.flips_32, 0);
  EXPECT_EQ(c.tets.tets, before.tets);
  const TetFlipInfo fresh = flip_small_prisms(plain.tets, plain.mapped, plain.sorting, {}, tight);
  EXPECT_GT(fresh.searched, 0);
  EXPECT_EQ(fresh.remembered, 0);
  EXPECT_EQ(fresh.flips_23 + fresh.flips_32, 0);
  // A renumbering of the same mesh (tets reversed) is the same neighbourhoods.
  Case shuffled = c;
  std::reverse(shuffled.tets.tets.begin(), shuffled.tets.tets.end());
  std::reverse(shuffled.tets.neighbours.begin(), shuffled.tets.neighbours.end());
  const int n = static_cast<int>(shuffled.tets.tets.size());
  for (Tet& nb : shuffled.tets.neighbours)
    for (int& x : nb) x = x >= 0 ? n - 1 - x : -1;
  shuffled.sorting = sort_tets(shuffled.tets, shuffled.mapped);
  const TetFlipInfo moved =
      flip_small_prisms(shuffled.tets, shuffled.mapped, shuffled.sorting, {}, tight, &memo);
  EXPECT_EQ(moved.searched, 0);
  EXPECT_GT(moved.remembered, 0);
}

TEST(TetFlips, CleanSortingIsLeftAlone) {
  SurfaceMesh s = testing::box_surface(100, 60, 40, 2.0);
  SurfaceMesh mapped = apply_forward(symmetry_breaking_map(s), s);
  auto tets = constrained_delaunay(mapped, {});
  ASSERT_TRUE(tets.ok());
  Sorting sorting = sort_tets(*tets, mapped);
  ASSERT_EQ(small_prisms(sorting), 0);
  const TetMesh copy = *tets;
  const TetFlipInfo info = flip_small_prisms(*tets, mapped, sorting, {});
  EXPECT_EQ(info.flips_23 + info.flips_32, 0);
  EXPECT_EQ(tets->tets, copy.tets);
}

}  // namespace
}  // namespace hexsort
