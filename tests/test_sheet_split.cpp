// The two sides of a sheet without rim prisms: two_sided_split on small graphs,
// and the sorting's use of it on a thin lens.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <limits>
#include <map>
#include <numbers>

#include "affine.h"
#include "data_parts.h"
#include "geometry.h"
#include "pipeline.h"
#include "shapes.h"
#include "sheet_split.h"
#include "sorting.h"

namespace hexsort {
namespace {

// A closed band of 2k nodes, 0..k-1 on top and k..2k-1 on the bottom, each top
// node facing the bottom node below it: the cross-section of a sheet whose two
// rims join top to bottom.
struct Band {
  std::vector<std::vector<int>> neighbours;
  std::vector<std::vector<std::pair<int, double>>> facing;
};
Band band(int k) {
  Band b;
  const int n = 2 * k;
  b.neighbours.resize(n);
  b.facing.resize(n);
  for (int i = 0; i < n; ++i) {
    b.neighbours[i].push_back((i + 1) % n);
    b.neighbours[(i + 1) % n].push_back(i);
  }
  for (int i = 0; i < k; ++i) {
    b.facing[i].push_back({n - 1 - i, 1.0});
    b.facing[n - 1 - i].push_back({i, 1.0});
  }
  return b;
}

bool side_connected(const Band& b, const std::vector<char>& side, char s) {
  int first = -1, count = 0;
  for (std::size_t i = 0; i < side.size(); ++i)
    if (side[i] == s) {
      ++count;
      if (first < 0) first = static_cast<int>(i);
    }
  if (first < 0) return false;
  std::vector<char> seen(side.size(), 0);
  std::deque<int> queue{first};
  seen[first] = 1;
  int reached = 0;
  while (!queue.empty()) {
    const int i = queue.front();
    queue.pop_front();
    ++reached;
    for (int j : b.neighbours[i])
      if (!seen[j] && side[j] == s) {
        seen[j] = 1;
        queue.push_back(j);
      }
  }
  return reached == count;
}

TEST(TwoSidedSplit, BandSplitsIntoItsTopAndBottom) {
  const Band b = band(20);
  const TwoSidedSplit split = two_sided_split(b.neighbours, b.facing);
  ASSERT_EQ(split.side.size(), 40u);
  for (int i = 1; i < 20; ++i) EXPECT_EQ(split.side[i], split.side[0]) << "top node " << i;
  for (int i = 20; i < 40; ++i) EXPECT_NE(split.side[i], split.side[0]) << "bottom node " << i;
  EXPECT_DOUBLE_EQ(split.agreement, 1.0);
  EXPECT_EQ(split.cut_links, 2);  // once at each rim
}

TEST(TwoSidedSplit, WrongFacingLinksAreOutvotedAndEachSideStaysConnected) {
  Band b = band(20);
  // Two top nodes also "face" their top neighbours, as a 33-tet on a rim might.
  for (int i : {5, 12}) {
    b.facing[i].push_back({i + 1, 0.5});
    b.facing[i + 1].push_back({i, 0.5});
  }
  const TwoSidedSplit split = two_sided_split(b.neighbours, b.facing);
  for (int i = 1; i < 20; ++i) EXPECT_EQ(split.side[i], split.side[0]) << "top node " << i;
  EXPECT_LT(split.agreement, 1.0);
  EXPECT_GT(split.agreement, 0.9);
  EXPECT_TRUE(side_connected(b, split.side, 0));
  EXPECT_TRUE(side_connected(b, split.side, 1));
}

// The band's top cut in two between nodes 9 and 10: each half is joined to
// the bottom at one rim only, as a cup's inner walls are when the rim is one
// triangle wide. Kept connected, one half goes over to the bottom; without
// connected_sides both halves are the top.
TEST(TwoSidedSplit, WithoutConnectedSidesASideMayBeInPieces) {
  Band b = band(20);
  for (auto [i, j] : {std::pair{9, 10}, std::pair{10, 9}})
    b.neighbours[i].erase(std::find(b.neighbours[i].begin(), b.neighbours[i].end(), j));
  const TwoSidedSplit connected = two_sided_split(b.neighbours, b.facing);
  EXPECT_NEAR(connected.agreement, 0.5, 1e-12);
  EXPECT_TRUE(connected.moved.empty());

  TwoSidedSplitOptions pieces;
  pieces.connected_sides = false;
  const TwoSidedSplit split = two_sided_split(b.neighbours, b.facing, pieces);
  for (int i = 1; i < 20; ++i) EXPECT_EQ(split.side[i], split.side[0]) << "top node " << i;
  for (int i = 20; i < 40; ++i) EXPECT_NE(split.side[i], split.side[0]) << "bottom node " << i;
  EXPECT_DOUBLE_EQ(split.agreement, 1.0);
  ASSERT_EQ(split.moved.size(), 40u);
  EXPECT_EQ(std::count(split.moved.begin(), split.moved.end(), 1), 0);
  EXPECT_FALSE(side_connected(b, split.side, split.side[0]));
}

// Three nodes inside the bottom (neighbours of bottom nodes only) that face
// the bottom too: a bit of another sheet within the patch. The facing puts
// them on the top; being under a quarter of it, they go over to the bottom
// around them, and the agreement leaves them out.
TEST(TwoSidedSplit, ASmallPieceGoesToTheSideAroundItAndOutOfTheAgreement) {
  Band b = band(20);
  b.neighbours.resize(43);
  b.facing.resize(43);
  const auto link = [](auto& lists, int i, auto j) {
    lists[i].push_back(j);
    lists[static_cast<int>(j)].push_back(i);
  };
  for (auto [i, j] : {std::pair{40, 41}, std::pair{41, 42}, std::pair{40, 25}, std::pair{42, 27}})
    link(b.neighbours, i, j);
  for (auto [i, j] : {std::pair{40, 26}, std::pair{41, 26}, std::pair{42, 26}}) {
    b.facing[i].push_back({j, 1.0});
    b.facing[j].push_back({i, 1.0});
  }
  TwoSidedSplitOptions pieces;
  pieces.connected_sides = false;
  const TwoSidedSplit split = two_sided_split(b.neighbours, b.facing, pieces);
  ASSERT_EQ(split.moved.size(), 43u);
  for (int i = 20; i < 43; ++i) EXPECT_NE(split.side[i], split.side[0]) << "node " << i;
  for (int i = 0; i < 43; ++i) EXPECT_EQ(split.moved[i], i >= 40 ? 1 : 0) << "node " << i;
  EXPECT_DOUBLE_EQ(split.agreement, 1.0);
  // Kept connected the same nodes go over, but count against the agreement.
  const TwoSidedSplit connected = two_sided_split(b.neighbours, b.facing);
  EXPECT_EQ(connected.side, split.side);
  EXPECT_NEAR(connected.agreement, 20.0 / 23.0, 1e-12);
  // A quarter of nothing: every piece is a side's.
  pieces.side_piece_share = 0;
  const TwoSidedSplit all = two_sided_split(b.neighbours, b.facing, pieces);
  for (int i = 40; i < 43; ++i) EXPECT_EQ(all.side[i], all.side[0]) << "node " << i;
  EXPECT_DOUBLE_EQ(all.agreement, 1.0);
}

TEST(TwoSidedSplit, WithoutFacingThereIsNoAgreement) {
  Band b = band(10);
  for (auto& f : b.facing) f.clear();
  const TwoSidedSplit split = two_sided_split(b.neighbours, b.facing);
  EXPECT_EQ(split.agreement, 0.0);
  EXPECT_EQ(split.cut_links, 0);  // nothing to split on: one side
  EXPECT_EQ(two_sided_split({}, {}).side.size(), 0u);
}

TEST(TwoSidedSplit, DeterministicAndIndependentOfTheSpectralStepOnACleanBand) {
  const Band b = band(30);
  TwoSidedSplitOptions grown_only;
  grown_only.spectral_iterations = 0;
  const TwoSidedSplit a = two_sided_split(b.neighbours, b.facing);
  EXPECT_EQ(a.side, two_sided_split(b.neighbours, b.facing).side);
  EXPECT_EQ(two_sided_split(b.neighbours, b.facing, grown_only).agreement, a.agreement);
}

// The inverse iterations stop once the sides have held for
// stable_sides_iterations, long before the vector converges on a long band
// (its two smallest eigenvalues are close), with the same sides.
TEST(TwoSidedSplit, SpectralStepStopsOnceTheSidesHold) {
  Band b = band(200);
  for (int i : {50, 120}) {  // a few wrong links, so that the growth is not the answer
    b.facing[i].push_back({i + 1, 0.5});
    b.facing[i + 1].push_back({i, 0.5});
  }
  TwoSidedSplitOptions converged;
  converged.stable_sides_iterations = 0;
  const TwoSidedSplit full = two_sided_split(b.neighbours, b.facing, converged);
  const TwoSidedSplit early = two_sided_split(b.neighbours, b.facing);
  EXPECT_EQ(early.side, full.side);
  EXPECT_EQ(early.agreement, full.agreement);
  EXPECT_GE(early.spectral_iterations, TwoSidedSplitOptions{}.stable_sides_iterations);
  EXPECT_LT(early.spectral_iterations, full.spectral_iterations);
}

TEST(TwoSidedSplit, OnGroupsOfNodesTheBandSplitsTheSame) {
  const Band b = band(40);
  TwoSidedSplitOptions grouped;
  grouped.aggregate_above = 0;  // groups of the nodes within 2 links of a seed
  const TwoSidedSplit split = two_sided_split(b.neighbours, b.facing, grouped);
  for (int i = 1; i < 40; ++i) EXPECT_EQ(split.side[i], split.side[0]) << "top node " << i;
  for (int i = 40; i < 80; ++i) EXPECT_NE(split.side[i], split.side[0]) << "bottom node " << i;
  EXPECT_DOUBLE_EQ(split.agreement, 1.0);
}

// An n × n grid of nodes, 4-connected.
std::vector<std::vector<int>> grid(int n) {
  std::vector<std::vector<int>> g(n * n);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      if (x + 1 < n) g[y * n + x].push_back(y * n + x + 1), g[y * n + x + 1].push_back(y * n + x);
      if (y + 1 < n)
        g[y * n + x].push_back((y + 1) * n + x), g[(y + 1) * n + x].push_back(y * n + x);
    }
  return g;
}

TEST(MarkedRegion, OnePieceWithItsHolesFilledAndStrayMarksDropped) {
  const int n = 12;
  const auto g = grid(n);
  std::vector<double> w(n * n, 0);
  // A 6 × 6 block marked but for two pinholes, and a stray mark far off.
  for (int y = 2; y < 8; ++y)
    for (int x = 2; x < 8; ++x) w[y * n + x] = 1;
  w[4 * n + 4] = w[5 * n + 6] = 0;
  w[10 * n + 10] = 1;
  const std::vector<char> r = marked_region(g, w);
  int inside = 0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const bool block = x >= 2 && x < 8 && y >= 2 && y < 8;
      EXPECT_EQ(r[y * n + x], block ? 1 : 0) << x << "," << y;
      inside += r[y * n + x];
    }
  EXPECT_EQ(inside, 36);
}

TEST(MarkedRegion, NothingMarkedOrEverythingMarkedIsNoRegion) {
  const auto g = grid(5);
  EXPECT_EQ(marked_region(g, std::vector<double>(25, 0)), std::vector<char>(25, 0));
  EXPECT_EQ(marked_region(g, std::vector<double>(25, 1)), std::vector<char>(25, 0));
}

TEST(MarkedRegion, ARingOfMarksEnclosesItsInside) {
  const int n = 11;
  const auto g = grid(n);
  std::vector<double> w(n * n, 0);
  for (int i = 1; i < 8; ++i) w[1 * n + i] = w[7 * n + i] = w[i * n + 1] = w[i * n + 7] = 1;
  const std::vector<char> r = marked_region(g, w);
  EXPECT_EQ(r[4 * n + 4], 1);  // the majority filter grows in from the corners
  EXPECT_EQ(r[9 * n + 9], 0);
}

TEST(MarkedRegion, APieceLeadingOnBeyondTheGraphIsNoHole) {
  const int n = 10;
  const auto g = grid(n);
  std::vector<double> w(n * n, 0);
  // Columns 3..9 marked, but for a 2 × 2 pocket in a corner.
  for (int y = 0; y < n; ++y)
    for (int x = 3; x < n; ++x) w[y * n + x] = (x >= 8 && y < 2) ? 0 : 1;
  const int pocket = 0 * n + 9;
  EXPECT_EQ(marked_region(g, w)[pocket], 1);  // a hole: filled
  std::vector<char> anchored(n * n, 0);
  for (int y = 0; y < 2; ++y)  // the pocket opens onto the rest of the patch
    for (int x = 8; x < n; ++x) anchored[y * n + x] = 1;
  const std::vector<char> r = marked_region(g, w, anchored);
  for (int y = 0; y < 2; ++y)
    for (int x = 8; x < n; ++x) EXPECT_EQ(r[y * n + x], 0) << x << "," << y;
  EXPECT_EQ(r[5 * n + 5], 1);
  EXPECT_EQ(r[5 * n + 1], 0);
}

// The ball of `graph` around the marked nodes as the sorting's partner
// carving builds it: breadth first from them, nodes within `reach` steps
// taken in, a node at the reach with a neighbour beyond anchored; `nodes`
// maps its nodes back, and cut.near_edge_from is its first node within a
// step of the reach.
struct Ball {
  FlatGraph graph;
  std::vector<int> nodes;
  std::vector<char> anchored;
  std::vector<double> weight;
  RegionReach cut;
};
Ball ball_around(const std::vector<std::vector<int>>& graph, const std::vector<double>& weight,
                 int reach) {
  Ball b;
  std::vector<int> local(graph.size(), -1), hops;
  for (std::size_t v = 0; v < graph.size(); ++v)
    if (weight[v] > 0)
      local[v] = static_cast<int>(b.nodes.size()), b.nodes.push_back(v), hops.push_back(0);
  b.cut.near_edge_from = std::numeric_limits<std::size_t>::max();
  for (std::size_t i = 0; i < b.nodes.size(); ++i) {
    if (hops[i] >= reach - 1) b.cut.near_edge_from = std::min(b.cut.near_edge_from, i);
    char leads_on = 0;
    for (int o : graph[b.nodes[i]]) {
      if (local[o] < 0) {
        if (hops[i] >= reach) {
          leads_on = 1;
          continue;
        }
        local[o] = static_cast<int>(b.nodes.size());
        b.nodes.push_back(o);
        hops.push_back(hops[i] + 1);
      }
      b.graph.items.push_back(local[o]);
    }
    b.graph.end_node();
    b.anchored.push_back(leads_on);
  }
  for (int v : b.nodes) b.weight.push_back(weight[v]);
  return b;
}

// The region of a ball, as graph nodes, and whether the ball decided it.
std::pair<std::vector<int>, bool> region_of_ball(const std::vector<std::vector<int>>& graph,
                                                 const std::vector<double>& weight, int reach) {
  Ball b = ball_around(graph, weight, reach);
  const std::vector<char> r = marked_region(b.graph, b.weight, b.anchored, 20, &b.cut);
  std::vector<int> out;
  for (std::size_t i = 0; i < r.size(); ++i)
    if (r[i]) out.push_back(b.nodes[i]);
  std::sort(out.begin(), out.end());
  return {out, b.cut.decided};
}

// Removes the edge between grid nodes a and b (a wall, as a rail is).
void wall(std::vector<std::vector<int>>& g, int a, int b) {
  std::erase(g[a], b);
  std::erase(g[b], a);
}

// A region decided on a small ball is the one the whole graph gives. An 8 × 8
// marked block with a dead-end corridor of 12 nodes walled off on both sides:
// on the whole grid the corridor is a hole (under a quarter of the block) and
// is filled; a ball cut 8 steps out cuts it, and so it opens onto the rest
// there. That ball must not claim its region.
TEST(MarkedRegion, ARegionDecidedOnASmallBallIsTheWholeGraphsOne) {
  const int n = 40;
  auto g = grid(n);
  std::vector<double> w(n * n, 0);
  for (int y = 10; y < 18; ++y)
    for (int x = 10; x < 18; ++x) w[y * n + x] = 1;
  // The corridor: column 13, rows 18..29, walls to columns 12 and 14 and below.
  for (int y = 18; y < 30; ++y) {
    wall(g, y * n + 13, y * n + 12);
    wall(g, y * n + 13, y * n + 14);
  }
  wall(g, 29 * n + 13, 30 * n + 13);
  const auto [whole, whole_decided] = region_of_ball(g, w, 1000);
  EXPECT_TRUE(whole_decided);  // nothing anchored: the ball is the whole graph
  EXPECT_TRUE(std::binary_search(whole.begin(), whole.end(), 25 * n + 13));  // the hole filled
  EXPECT_EQ(whole.size(), 64u + 12u);
  const auto [cut, cut_decided] = region_of_ball(g, w, 8);
  EXPECT_NE(cut, whole);
  EXPECT_FALSE(cut_decided);
  const auto [far, far_decided] = region_of_ball(g, w, 16);  // the corridor within the ball
  EXPECT_TRUE(far_decided);
  EXPECT_EQ(far, whole);
  // Blocks and walls at random: whenever a small ball decides, it is right,
  // and both verdicts occur.
  testing::Picks picks(7);
  const auto next = [&](int k) { return picks.below(k); };
  int decided = 0, undecided = 0;
  for (int trial = 0; trial < 80; ++trial) {
    auto h = grid(n);
    std::vector<double> marks(n * n, 0);
    const int x0 = 4 + next(24), y0 = 4 + next(24), size = 1 + next(trial % 2 ? 3 : 16);
    for (int y = y0; y < std::min(n, y0 + size); ++y)
      for (int x = x0; x < std::min(n, x0 + size); ++x)
        if (next(5) > 0) marks[y * n + x] = 1;
    for (int k = 0; k < 300; ++k) {  // walls: short runs of removed edges
      const int x = next(n - 1), y = next(n - 1);
      if (next(2))
        wall(h, y * n + x, y * n + x + 1);
      else
        wall(h, y * n + x, (y + 1) * n + x);
    }
    const auto truth = region_of_ball(h, marks, 1000).first;
    for (int reach : {3, 5, 8}) {
      const auto [r, sure] = region_of_ball(h, marks, reach);
      if (sure) {
        EXPECT_EQ(r, truth) << "trial " << trial << " reach " << reach;
        ++decided;
      } else {
        ++undecided;
      }
    }
  }
  EXPECT_GT(decided, 20);
  EXPECT_GE(undecided, 3);
}

// A torus is one sheet facing itself all round its tube, with no rim at all:
// the sorting splits it into two sides and pairs them, and the repair ends
// clean. Its split's eigenvector converges slowly (close eigenvalues), which
// is where the iterations stop once the sides hold.
TEST(SortingSheets, TorusEndsCleanAsOnePairOfSides) {
  const SurfaceMesh torus = testing::torus_surface(3, 1, 0.3);
  Result<Analysis> a = analyze_surface(torus);
  ASSERT_TRUE(a.ok()) << a.status().message();
  const Sorting& s = a->sorting;
  EXPECT_EQ(degeneracy_score(s).structural, 0);
  ASSERT_EQ(s.extrusion_pairs.size(), 1u);
  EXPECT_EQ(s.patches.size(), 2u);
  const PatchAreaShares shares = patch_area_shares(a->surface, s);
  EXPECT_GT(shares.paired, 0.99);
  // Without the split the torus is one captive patch, which nothing repairs
  // (with the paper's stretch: the other stretches are tried in
  // Pipeline.AffineRetries*).
  PipelineOptions no_split;
  no_split.sorting.split_sheets = false;
  no_split.affine_retries = 0;
  Result<Analysis> b = analyze_surface(torus, no_split);
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_GT(b->sorting.degeneracies.at("captive_patches"), 0);
}

// The walls of a closed vessel (a hollow sphere, a hollow torus): two shells,
// each one patch with no rail, joined across the wall by its tets. They pair
// as one sheet with no rim (they were two captive patches, which nothing
// repaired). Two solid tori apart, each a rail-less patch too, are not
// paired with each other: nothing joins them.
TEST(SortingSheets, TheTwoWallsOfAClosedVesselPair) {
  using testing::merged;
  const SurfaceMesh vessels[] = {
      merged(testing::ellipsoid_surface(10, 10, 10, 24, 1.0, 3),
             testing::ellipsoid_surface(9, 9, 9, 22, 1.0, 7)),
      merged(testing::torus_surface(10, 3, 0.6, 4), testing::torus_surface(10, 2.4, 0.6, 8)),
  };
  for (const SurfaceMesh& vessel : vessels) {
    Result<Analysis> a = analyze_surface(vessel);
    ASSERT_TRUE(a.ok()) << a.status().message();
    EXPECT_EQ(a->validation.cavities, 1);
    const Sorting& s = a->sorting;
    EXPECT_EQ(degeneracy_score(s).structural, 0);
    ASSERT_EQ(s.extrusion_pairs.size(), 1u);
    ASSERT_EQ(s.patches.size(), 2u);
    for (const Patch& p : s.patches) {
      EXPECT_TRUE(p.rails.empty());
      EXPECT_EQ(p.kind, PatchKind::kExtrusion);
    }
    EXPECT_GT(patch_area_shares(a->surface, s).paired, 0.99);
  }
  // Two solid tori side by side: each is split into its own two sides.
  const SurfaceMesh torus = testing::torus_surface(3, 1, 0.3);
  const SurfaceMesh two = merged(torus, testing::shifted(torus, {10, 0, 0}));
  Result<Analysis> b = analyze_surface(two);
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_EQ(degeneracy_score(b->sorting).structural, 0);
  ASSERT_EQ(b->sorting.extrusion_pairs.size(), 2u);
  for (const ExtrusionPair& pair : b->sorting.extrusion_pairs) {
    // Both sides of a pair are on one torus: their triangles on one side of x = 5.
    const auto side = [&](int patch) {
      const Tri& t =
          b->surface.triangles[static_cast<std::size_t>(b->sorting.patches[patch].triangles[0])];
      return b->surface.vertices[static_cast<std::size_t>(t[0])][0] > 5;
    };
    EXPECT_EQ(side(pair.source), side(pair.target));
  }
}

// A 12 × 10 × 2 lens: no feature edge, no rim prism, so its whole surface is
// one patch facing itself through its 33-tets.
TEST(SortingSheets, ThinLensIsOnePairOfUpperAndLowerHalves) {
  PipelineOptions options;
  options.repair.enabled = false;
  options.resize_enabled = false;
  auto a = analyze_surface(testing::ellipsoid_surface(6, 5, 1, 10, 1.0), options);
  ASSERT_TRUE(a.ok()) << a.status().message();
  const Analysis& an = a.value();
  const SurfaceMesh mapped = apply_forward(an.phi, an.surface);
  SortingOptions no_split;
  no_split.split_sheets = false;
  const Sorting before = sort_tets(an.tets, mapped, no_split);
  ASSERT_EQ(before.patches.size(), 1u);
  EXPECT_EQ(before.patches[0].kind, PatchKind::kCaptive);
  EXPECT_EQ(before.sheet_splits, 0);

  const Sorting& s = an.sorting;  // default options split it
  EXPECT_EQ(s.sheet_splits, 1);
  ASSERT_EQ(s.patches.size(), 2u);
  ASSERT_EQ(s.extrusion_pairs.size(), 1u);
  EXPECT_GT(s.extrusion_pairs[0].connecting_tets, 0);
  for (const Patch& p : s.patches) EXPECT_EQ(p.kind, PatchKind::kExtrusion);
  EXPECT_EQ(s.patches[0].partner, 1);
  EXPECT_EQ(s.degeneracies.at("captive_patches"), 0);
  // The halves are the upper and the lower side: the split runs round the rim.
  int upper_patch = -1, lower_patch = -1, off = 0, away_from_rim = 0;
  for (std::size_t f = 0; f < an.surface.triangles.size(); ++f) {
    double z = 0;
    for (int v : an.surface.triangles[f]) z += an.surface.vertices[v][2] / 3;
    if (std::abs(z) < 0.3) continue;
    ++away_from_rim;
    int& expected = z > 0 ? upper_patch : lower_patch;
    if (expected < 0) expected = s.triangle_patch[f];
    off += s.triangle_patch[f] != expected;
  }
  EXPECT_GT(away_from_rim, 500);
  EXPECT_NE(upper_patch, lower_patch);
  EXPECT_EQ(off, 0);
  const PatchAreaShares shares = patch_area_shares(an.surface, s);
  EXPECT_NEAR(shares.largest, 0.5, 0.05);
  EXPECT_DOUBLE_EQ(shares.paired, 1.0);
  for (int b : s.tet_block) EXPECT_GE(b, 0);
}

// The coarse tube (a wall 8 vertices round) has no prism once its lone
// 34-tets are dropped: one patch, inner and outer wall facing each other
// through its 33-tets. It is split into the two walls.
TEST(SortingSheets, CoarseTubeWallIsASheet) {
  PipelineOptions options;
  options.repair.enabled = false;
  auto a = analyze_surface(testing::tube_surface(1.0, 2.0, 3.0, 1.0, 1, 0.2), options);
  ASSERT_TRUE(a.ok()) << a.status().message();
  const Analysis& an = a.value();
  const Sorting& s = an.sorting;
  EXPECT_EQ(s.primary_prisms.size(), 0u);
  EXPECT_EQ(s.sheet_splits, 1);
  ASSERT_EQ(s.extrusion_pairs.size(), 1u);
  EXPECT_EQ(s.degeneracies.at("captive_patches"), 0);
  // Away from the end annuli, each wall is on one side: the inner (r = 1) and
  // the outer (r = 2) vertices' triangles are in different patches.
  std::map<int, int> inner, outer;
  for (std::size_t f = 0; f < an.surface.triangles.size(); ++f) {
    double r = 0, z = 0;
    for (int v : an.surface.triangles[f]) {
      const Vec3& p = an.surface.vertices[v];
      r += std::sqrt(p[0] * p[0] + p[1] * p[1]) / 3;
      z += p[2] / 3;
    }
    if (z < 0.2 || z > 2.8) continue;
    (r < 1.5 ? inner : outer)[s.triangle_patch[f]]++;
  }
  ASSERT_FALSE(inner.empty());
  ASSERT_FALSE(outer.empty());
  const auto main_patch = [](const std::map<int, int>& m) {
    return std::max_element(m.begin(), m.end(),
                            [](const auto& x, const auto& y) { return x.second < y.second; })
        ->first;
  };
  EXPECT_NE(main_patch(inner), main_patch(outer));
  EXPECT_EQ(inner.size(), 1u);
  EXPECT_EQ(outer.size(), 1u);
}

// A patch that faces another patch is not a sheet: the tube's and the box's
// sortings have no split (their figures are checked in test_sorting.cpp).
TEST(SortingSheets, PartsWithRimPrismsAreNotSplit) {
  PipelineOptions options;
  options.repair.enabled = false;
  auto tube = analyze_surface(testing::tube_surface(1.0, 2.0, 3.0, 0.6, 1, 0.2), options);
  ASSERT_TRUE(tube.ok()) << tube.status().message();
  EXPECT_EQ(tube.value().sorting.sheet_splits, 0);
  auto box = analyze_surface(testing::box_surface(10, 6, 4, 1.0), options);
  ASSERT_TRUE(box.ok()) << box.status().message();
  EXPECT_EQ(box.value().sorting.sheet_splits, 0);
}

// The freer readings of the facing (second_look_options), on small parts
// sorted straight from their first tetrahedralization. Each reading pairs a
// captive patch the default leaves; neither changes a sorting it does not
// need (every carve still needs its partner of a size and facing it).
Analysis first_sorting(SurfaceMesh surface, PipelineOptions options = {}) {
  options.repair.enabled = false;
  options.resize_enabled = false;
  auto a = analyze_surface(std::move(surface), options);
  EXPECT_TRUE(a.ok()) << a.status().message();
  return a.ok() ? std::move(a.value()) : Analysis{};
}

using testing::data_part;

// The share of patch p's triangles whose 33-tet (the tet on the triangle,
// with its other faces inside) has its apex inside p, among those whose apex
// is inside some patch (a vertex all of whose triangles are in it). Read from
// the tets and the patches alone.
double self_facing_share(const SurfaceMesh& surface, const TetMesh& tets, const Sorting& s, int p) {
  std::map<std::array<int, 3>, int> triangle_of;
  for (std::size_t f = 0; f < surface.triangles.size(); ++f) {
    std::array<int, 3> key = surface.triangles[f];
    std::sort(key.begin(), key.end());
    triangle_of[key] = static_cast<int>(f);
  }
  std::vector<int> vertex_patch(surface.vertices.size(), -2);  // -2: none yet, -1: several
  for (std::size_t f = 0; f < surface.triangles.size(); ++f)
    for (int v : surface.triangles[f]) {
      int& at = vertex_patch[static_cast<std::size_t>(v)];
      at = at == -2 || at == s.triangle_patch[f] ? s.triangle_patch[f] : -1;
    }
  int facing = 0, self = 0;
  for (const Tet& t : tets.tets) {
    int on_surface = 0, face = -1;
    for (int i = 0; i < 4; ++i) {
      std::array<int, 3> key{t[(i + 1) % 4], t[(i + 2) % 4], t[(i + 3) % 4]};
      std::sort(key.begin(), key.end());
      if (const auto it = triangle_of.find(key); it != triangle_of.end()) {
        ++on_surface;
        face = i;
      }
    }
    if (on_surface != 1) continue;
    std::array<int, 3> key{t[(face + 1) % 4], t[(face + 2) % 4], t[(face + 3) % 4]};
    std::sort(key.begin(), key.end());
    const int f = triangle_of.at(key);
    const int apex = t[face];
    if (s.triangle_patch[static_cast<std::size_t>(f)] != p ||
        apex >= static_cast<int>(surface.vertices.size()) ||
        vertex_patch[static_cast<std::size_t>(apex)] < 0)
      continue;
    ++facing;
    self += vertex_patch[static_cast<std::size_t>(apex)] == p;
  }
  return facing > 0 ? static_cast<double>(self) / facing : 0.0;
}

// A cup of wall 2 meshed at 2 (data/cup_small.stl): its rim, one triangle
// wide, grows no prism, so the outer walls, the rim and the inner walls are
// one patch, facing itself across the wall. Paired with the inner bottom (a
// tenth of the area) it hid the sheet: the mid-surface was the bottom's
// alone. Refused as a side, it is split into the cup's two sides instead.
TEST(SortingSheets, APatchFacingItselfIsNoSideOfAPair) {
  PipelineOptions options;
  options.repair.enabled = false;
  options.resize_enabled = false;
  options.sorting.refuse_self_facing_sides = false;
  const Analysis before = first_sorting(data_part("cup_small.stl"), options);
  ASSERT_EQ(before.sorting.extrusion_pairs.size(), 1u);
  const ExtrusionPair& pair = before.sorting.extrusion_pairs[0];
  const double largest = patch_area_shares(before.surface, before.sorting).largest;
  EXPECT_GT(largest, 0.8);
  EXPECT_GT(std::max(self_facing_share(before.surface, before.tets, before.sorting, pair.source),
                     self_facing_share(before.surface, before.tets, before.sorting, pair.target)),
            0.5);

  options.sorting.refuse_self_facing_sides = true;
  const Analysis after = first_sorting(data_part("cup_small.stl"), options);
  const Sorting& s = after.sorting;
  EXPECT_GE(s.degeneracies.at("self_facing_pairs_refused"), 1);
  EXPECT_GE(s.sheet_splits, 1);
  ASSERT_FALSE(s.extrusion_pairs.empty());
  for (const ExtrusionPair& p : s.extrusion_pairs)
    for (int side : {p.source, p.target})
      EXPECT_LT(self_facing_share(after.surface, after.tets, s, side), 0.5) << side;
  EXPECT_EQ(s.labels, before.sorting.labels);  // the same tets, other patches

  // The whole analysis ends clean with the cup's two sides as the pair.
  Result<Analysis> a = analyze_surface(data_part("cup_small.stl"));
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_EQ(degeneracy_score(a->sorting).structural, 0);
  const PatchAreaShares shares = patch_area_shares(a->surface, a->sorting);
  EXPECT_GT(shares.paired, 0.99);
  EXPECT_LT(shares.largest, 0.7);
}

using testing::turned;

// A cup of the same wall and size, larger (data/cup_knife_rim.stl): its rim
// grows knife prisms, each with a rail on the inner and the outer wall, so
// the walls' two sides end as one edge patch (two rails of one prism on it),
// which the sheet split of captive patches never takes. The sorting handed
// on splits it into the two sides (SortingOptions::split_edge_sheets); the
// repair loop's path is as without it.
// `after`, sorted with an edge patch's split that `before` lacked: the loop's
// path the same (equal surfaces and labels), clean, and every patch paired.
void expect_all_paired_on_the_same_path(const Analysis& before, const Analysis& after) {
  EXPECT_EQ(after.surface.vertices, before.surface.vertices);
  EXPECT_EQ(after.sorting.labels, before.sorting.labels);
  EXPECT_EQ(degeneracy_score(after.sorting).structural, 0);
  EXPECT_GT(patch_area_shares(after.surface, after.sorting).paired, 0.99);
  for (const Patch& patch : after.sorting.patches) EXPECT_EQ(patch.kind, PatchKind::kExtrusion);
}

TEST(SortingSheets, AnEdgePatchThatIsBothSidesOfAWallIsSplit) {
  PipelineOptions off;
  off.sorting.split_edge_sheets = false;
  Result<Analysis> before = analyze_surface(data_part("cup_knife_rim.stl"), off);
  ASSERT_TRUE(before.ok()) << before.status().message();
  const Sorting& b = before->sorting;
  int walls = -1;
  for (std::size_t p = 0; p < b.patches.size(); ++p)
    if (b.patches[p].kind == PatchKind::kEdge) walls = static_cast<int>(p);
  ASSERT_GE(walls, 0);
  EXPECT_GT(self_facing_share(before->surface, before->tets, b, walls), 0.5);
  EXPECT_LT(patch_area_shares(before->surface, b).paired, 0.4);

  Result<Analysis> after = analyze_surface(data_part("cup_knife_rim.stl"));
  ASSERT_TRUE(after.ok()) << after.status().message();
  const Sorting& s = after->sorting;
  expect_all_paired_on_the_same_path(*before, *after);
  // The walls' pair: one side on the outer walls, the other on the inner
  // ones (the rim, at z = 12, shared out between them).
  const auto outer = [](const Vec3& c) {
    return std::min({c[0], 32 - c[0], c[1], 20 - c[1]}) < 1e-6;
  };
  bool found = false;
  for (const ExtrusionPair& pair : s.extrusion_pairs) {
    int outer_count[2] = {0, 0}, inner_count[2] = {0, 0};
    for (int k = 0; k < 2; ++k)
      for (int f : s.patches[k ? pair.target : pair.source].triangles) {
        const Tri& t = after->surface.triangles[f];
        Vec3 c{0, 0, 0};
        for (int v : t) c = add(c, scale(after->surface.vertices[v], 1.0 / 3));
        if (c[2] < 2 + 1e-6 || c[2] > 12 - 1e-6) continue;  // bottoms and rim
        ++(outer(c) ? outer_count : inner_count)[k];
      }
    if (outer_count[0] + outer_count[1] + inner_count[0] + inner_count[1] < 100) continue;
    found = true;
    const int o = outer_count[0] > outer_count[1] ? 0 : 1;
    EXPECT_EQ(inner_count[o], 0);
    EXPECT_EQ(outer_count[1 - o], 0);
    EXPECT_GT(inner_count[1 - o], 100);
  }
  EXPECT_TRUE(found);
}

// The edge patches' split refuses the cup's walls when asked for sides more
// of a size (they are 0.66 of each other) or a thinner gap (0.04 of the
// square root of the area), and takes them however squarely they are asked
// to face each other: their facing normals are opposite (a mean cosine of
// -1.000), where a convex edge that grew no prism gives about 95° (the
// corpus turned: docs/repair.md).
// m turned as bench/placements.py turns a part: about x, then y, then z (in
// degrees) about its bounding box's centre, in floats as its STL has it.
SurfaceMesh turned_as_the_bench_does(SurfaceMesh m, double x, double y, double z) {
  const double degrees[3] = {x, y, z};
  std::array<std::array<double, 3>, 3> r{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  for (int axis = 0; axis < 3; ++axis) {  // r = turn(axis) · r, x first
    const double a = degrees[axis] * (std::numbers::pi / 180), c = std::cos(a), s = std::sin(a);
    const int i = (axis + 1) % 3, j = (axis + 2) % 3;
    std::array<std::array<double, 3>, 3> t{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
    t[i][i] = c, t[i][j] = -s, t[j][i] = s, t[j][j] = c;
    std::array<std::array<double, 3>, 3> next{};
    for (int row = 0; row < 3; ++row)
      for (int col = 0; col < 3; ++col)
        for (int k = 0; k < 3; ++k) next[row][col] += t[row][k] * r[k][col];
    r = next;
  }
  Vec3 lo = m.vertices.front(), hi = lo;
  for (const Vec3& v : m.vertices)
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], v[k]), hi[k] = std::max(hi[k], v[k]);
  const Vec3 centre = scale(add(lo, hi), 0.5);
  for (Vec3& v : m.vertices) {
    const Vec3 p = sub(v, centre);
    Vec3 q;
    for (int i = 0; i < 3; ++i)
      q[i] = static_cast<float>(p[0] * r[i][0] + p[1] * r[i][1] + p[2] * r[i][2] + centre[i]);
    v = q;
  }
  return m;
}

// data/cup_small.stl as `bench/placements.py --random 12 --seed 35` turns
// it, by (24.03°, 89.06°, 91.76°). Its rim is one triangle wide and all on
// the outer walls' side, so the inner walls are two pieces joined to each
// other only at vertices.
SurfaceMesh cup_turned_as_the_bench_does() {
  return turned_as_the_bench_does(data_part("cup_small.stl"), 24.02641044744888, 89.06007490509234,
                                  91.76339380895706);
}

// Kept connected, the split of that cup's walls sends one inner piece over
// to the outer side and agrees with the facing at about a half: the walls
// stay one edge patch. With the sides in pieces they are a pair.
TEST(SortingSheets, AnEdgeSheetsSideMayBeInPieces) {
  const SurfaceMesh cup = cup_turned_as_the_bench_does();
  PipelineOptions connected;
  connected.sorting.edge_sheet_sides_in_pieces = false;
  Result<Analysis> before = analyze_surface(cup, connected);
  ASSERT_TRUE(before.ok()) << before.status().message();
  const Sorting& b = before->sorting;
  EXPECT_EQ(degeneracy_score(b).structural, 0);
  EXPECT_EQ(std::count_if(b.patches.begin(), b.patches.end(),
                          [](const Patch& p) { return p.kind == PatchKind::kEdge; }),
            1);
  EXPECT_LT(patch_area_shares(before->surface, b).paired, 0.6);

  Result<Analysis> after = analyze_surface(cup);
  ASSERT_TRUE(after.ok()) << after.status().message();
  expect_all_paired_on_the_same_path(*before, *after);
}

// The area-weighted mean outward normal of triangles `tris`.
Vec3 mean_normal(const SurfaceMesh& s, const std::vector<int>& tris) {
  Vec3 n{0, 0, 0};
  for (int f : tris) n = add(n, doubled_area_vector(s.vertices, s.triangles[f]));
  const double length = std::sqrt(dot(n, n));
  return length > 0 ? scale(n, 1 / length) : n;
}

// data/fin_small.stl turned by (23°, −41°, 67°) (in doubles) has an edge
// patch that faces itself across a convex edge that grew no prism: a split
// along it agrees with the facing and its sides are of a size, but they
// face each other at about 90°, not squarely. Without the squareness test
// it is made, a pair whose sides' mean normals are 60° apart; with it, every
// pair's sides face each other, and the loop's path is the same.
TEST(SortingSheets, ASplitAcrossAConvexEdgeIsNoSheet) {
  const SurfaceMesh fin = testing::turned(data_part("fin_small.stl"), 23, -41, 67);
  PipelineOptions loose;
  loose.sorting.min_edge_sheet_facing_degrees = 0;
  Result<Analysis> before = analyze_surface(fin, loose);
  ASSERT_TRUE(before.ok()) << before.status().message();
  Result<Analysis> after = analyze_surface(fin);
  ASSERT_TRUE(after.ok()) << after.status().message();
  EXPECT_EQ(after->surface.vertices, before->surface.vertices);  // the same path
  EXPECT_EQ(after->sorting.labels, before->sorting.labels);
  EXPECT_EQ(degeneracy_score(after->sorting).structural, 0);

  const auto facing_cosines = [](const Analysis& a) {
    std::vector<double> out;
    for (const ExtrusionPair& p : a.sorting.extrusion_pairs)
      out.push_back(dot(mean_normal(a.surface, a.sorting.patches[p.source].triangles),
                        mean_normal(a.surface, a.sorting.patches[p.target].triangles)));
    return out;
  };
  EXPECT_EQ(before->sorting.sheet_splits, after->sorting.sheet_splits + 1);
  const std::vector<double> loose_pairs = facing_cosines(*before);
  EXPECT_EQ(std::count_if(loose_pairs.begin(), loose_pairs.end(), [](double c) { return c > 0; }),
            1);
  for (double c : facing_cosines(*after)) EXPECT_LT(c, -0.8);
  EXPECT_GT(patch_area_shares(before->surface, before->sorting).paired,
            patch_area_shares(after->surface, after->sorting).paired + 0.1);
}

TEST(SortingSheets, AnEdgeSheetsSidesAreOfASizeAcrossAThinGap) {
  PipelineOptions off;
  off.sorting.split_edge_sheets = false;
  Result<Analysis> a = analyze_surface(data_part("cup_knife_rim.stl"), off);
  ASSERT_TRUE(a.ok()) << a.status().message();
  const SurfaceMesh mapped = apply_forward(a->phi, a->surface);
  const auto edge_patches = [&](const SortingOptions& o) {
    const Sorting s = sort_tets(a->tets, mapped, o);
    return std::count_if(s.patches.begin(), s.patches.end(),
                         [](const Patch& p) { return p.kind == PatchKind::kEdge; });
  };
  SortingOptions o;
  o.split_edge_sheets = false;
  ASSERT_EQ(edge_patches(o), 1);
  o.split_edge_sheets = true;
  EXPECT_EQ(edge_patches(o), 0);
  SortingOptions balance = o, square = o, thin = o;
  balance.min_edge_sheet_area_ratio = 0.8;
  thin.max_edge_sheet_thickness = 0.02;
  square.min_edge_sheet_facing_degrees = 179;
  EXPECT_EQ(edge_patches(balance), 1);
  EXPECT_EQ(edge_patches(thin), 1);
  EXPECT_EQ(edge_patches(square), 0);
}

// data/hub_arms_small.stl sorted from its first tetrahedralization (the
// surface re-sized by the rule, no repair): one edge patch holds the ring and
// the arms. Its split agrees with the facing, the bore facing the ring's outer
// wall, but leaves the bore's side under half the other, which has the arms
// too (their round sections face nothing squarely). The ring's two walls are
// carved out of it as a pair, and the arms stay out of it.
TEST(SortingSheets, ASheetBesideArmsIsCarvedOutOfAnUnbalancedEdgePatch) {
  const auto sorted = [](bool carve) {
    PipelineOptions options;
    options.repair.enabled = false;
    options.sorting.carve_edge_sheets = carve;
    auto a = analyze_surface(data_part("hub_arms_small.stl"), options);
    EXPECT_TRUE(a.ok()) << a.status().message();
    return a.ok() ? std::move(a.value()) : Analysis{};
  };
  const Analysis with = sorted(true), without = sorted(false);
  ASSERT_EQ(with.surface.triangles.size(), without.surface.triangles.size());
  // Triangles by their centroids: the bore and the ring's outer wall between
  // the rims and away from the arms (radius 4.5 along x), and the arms more
  // than their radius beyond the ring (mean radius 10, wall 1.6). The bore
  // faces the arms' roots too, which may go with the outer wall.
  enum Where { kBore, kOuter, kArm, kElsewhere };
  const auto where = [&](int f) {
    Vec3 c{0, 0, 0};
    for (int v : with.surface.triangles[f]) c = add(c, scale(with.surface.vertices[v], 1.0 / 3));
    const double r = std::hypot(c[0], c[1]);
    if (std::abs(c[0]) > 16) return kArm;
    if (std::abs(c[0]) > 11) return kElsewhere;
    if (std::abs(c[2]) > 4.5) return kElsewhere;
    if (r < 9.5) return kBore;
    if (r > 10.5 && std::abs(c[1]) > 6) return kOuter;
    return kElsewhere;
  };
  const auto main_patch = [&](const Sorting& s, Where w) {
    std::map<int, int> count;
    for (std::size_t f = 0; f < s.triangle_patch.size(); ++f)
      if (where(static_cast<int>(f)) == w) ++count[s.triangle_patch[f]];
    EXPECT_FALSE(count.empty());
    return std::max_element(count.begin(), count.end(),
                            [](const auto& x, const auto& y) { return x.second < y.second; })
        ->first;
  };
  // Without the carving the bore is in the edge patch with the arms.
  const Sorting& b = without.sorting;
  EXPECT_TRUE(b.carved_edge_sheets.empty());
  const int bore_before = main_patch(b, kBore);
  EXPECT_EQ(b.patches[bore_before].kind, PatchKind::kEdge);
  EXPECT_EQ(main_patch(b, kOuter), bore_before);
  EXPECT_EQ(main_patch(b, kArm), bore_before);

  const Sorting& s = with.sorting;
  ASSERT_EQ(s.carved_edge_sheets.size(), 1u);
  EXPECT_EQ(s.carved_edge_sheets[0][0], bore_before);
  const int bore = main_patch(s, kBore), outer = main_patch(s, kOuter);
  EXPECT_NE(bore, outer);
  EXPECT_EQ(s.patches[bore].kind, PatchKind::kExtrusion);
  EXPECT_EQ(s.patches[bore].partner, outer);
  int walls = 0, walls_in_pair = 0, arms_in_pair = 0, arms = 0;
  for (std::size_t f = 0; f < s.triangle_patch.size(); ++f) {
    const Where w = where(static_cast<int>(f));
    const bool in_pair = s.triangle_patch[f] == bore || s.triangle_patch[f] == outer;
    if (w == kBore || w == kOuter) ++walls, walls_in_pair += in_pair;
    if (w == kArm) ++arms, arms_in_pair += in_pair;
  }
  EXPECT_GT(arms, 100);
  EXPECT_EQ(arms_in_pair, 0);
  EXPECT_GE(walls_in_pair, 0.95 * walls);
  // The poor-structure test sees the patch whole: its pieces' share is the
  // uncarved sorting's largest.
  const PatchAreaShares shares = patch_area_shares(with.surface, s);
  EXPECT_LT(shares.largest, 0.5);
  EXPECT_NEAR(shares.largest_uncarved, patch_area_shares(without.surface, b).largest, 1e-9);
  EXPECT_GT(shares.largest_uncarved, 0.8);
}

// data/hub_arms_small_y45.stl (data/hub_arms_small.stl as bench/placements.py
// writes its y 45° placement), repaired: its edge patch's split is unbalanced
// again, but cutting the ring out would leave the arm without the box as a
// piece whose rails all run inside it. A patch's rails are those on its
// outline, so that piece would be captive: nothing is cut, and the sorting
// stays clean (counting every rail on the piece's triangles, the cut was
// made and left a captive patch).
TEST(SortingSheets, NoSheetIsCarvedWhereAPieceOfTheRestWouldBeCaptive) {
  PipelineOptions options;
  options.affine_retries = 0;
  auto a = analyze_surface(data_part("hub_arms_small_y45.stl"), options);
  ASSERT_TRUE(a.ok()) << a.status().message();
  const Sorting& s = a->sorting;
  EXPECT_TRUE(s.carved_edge_sheets.empty());
  EXPECT_EQ(s.degeneracies.at("captive_patches"), 0);
  EXPECT_TRUE(std::none_of(s.patches.begin(), s.patches.end(),
                           [](const Patch& p) { return p.kind == PatchKind::kCaptive; }));
  EXPECT_TRUE(std::any_of(s.patches.begin(), s.patches.end(),
                          [](const Patch& p) { return p.kind == PatchKind::kEdge; }));
}

// data/cup_drafted.stl: a cup whose walls slope in by 37° from a rim one
// triangle wide. Each long wall's two sides are an edge patch (the rim's
// knife prisms have a rail on each), and they face each other at 145° on
// average: split and paired at the default squareness (135°), not at 150°.
TEST(SortingSheets, ADraftedWallsTwoSidesArePaired) {
  const auto sorted = [](double degrees) {  // 0: the default
    PipelineOptions options;
    if (degrees > 0) options.sorting.min_edge_sheet_facing_degrees = degrees;
    auto a = analyze_surface(data_part("cup_drafted.stl"), options);
    EXPECT_TRUE(a.ok()) << a.status().message();
    return a.ok() ? std::move(a.value()) : Analysis{};
  };
  // The patches holding the most of the outer face of the wall at y = y0 and
  // of the inner face facing it, between the floor (z = 2) and the rim.
  const auto wall_patches = [](const Analysis& an, double y0) {
    std::map<int, int> outer, inner;
    for (std::size_t f = 0; f < an.surface.triangles.size(); ++f) {
      const Tri& t = an.surface.triangles[f];
      Vec3 c{0, 0, 0};
      for (int v : t) c = add(c, scale(an.surface.vertices[v], 1.0 / 3));
      if (c[2] < 2 + 1e-6 || c[2] > 12 - 1e-6) continue;
      const Vec3 area = doubled_area_vector(an.surface.vertices, t);
      const Vec3 n = scale(area, 1 / std::sqrt(dot(area, area)));
      const int p = an.sorting.triangle_patch[f];
      if (std::abs(c[1] - y0) < 1e-6)
        ++outer[p];
      else if (std::abs(c[1] - 45) < 45 - 1e-6 && std::abs(c[0] - 60) < 40 &&
               n[1] * (y0 < 45 ? 1 : -1) > 0.5)
        ++inner[p];
    }
    const auto most = [](const std::map<int, int>& m) {
      return m.empty() ? -1
                       : std::max_element(m.begin(), m.end(), [](const auto& x, const auto& y) {
                           return x.second < y.second;
                         })->first;
    };
    return std::make_pair(most(outer), most(inner));
  };
  const Analysis square = sorted(0), squarer = sorted(150);
  for (double y0 : {0.0, 90.0}) {
    const auto [outer, inner] = wall_patches(square, y0);
    ASSERT_GE(outer, 0);
    ASSERT_GE(inner, 0);
    EXPECT_EQ(square.sorting.patches[outer].kind, PatchKind::kExtrusion) << y0;
    EXPECT_EQ(square.sorting.patches[outer].partner, inner) << y0;
    const auto [outer_150, inner_150] = wall_patches(squarer, y0);
    ASSERT_GE(outer_150, 0);
    EXPECT_EQ(squarer.sorting.patches[outer_150].kind, PatchKind::kEdge) << y0;
    EXPECT_EQ(outer_150, inner_150) << y0;
  }
  EXPECT_GT(patch_area_shares(square.surface, square.sorting).paired,
            patch_area_shares(squarer.surface, squarer.sorting).paired + 0.1);
}

int captive(const Sorting& s) {
  return s.degeneracies.at("captive_patches");
}

// The bracket's first sorting leaves one captive patch whose 33-tets face an
// extrusion patch: its partner is carved out of it, and the pair it was in
// keeps the rest.
TEST(SortingFacing, PartnerCarvedOutOfAnExtrusionPatch) {
  const Analysis an = first_sorting(data_part("bracket.stl"));
  const SurfaceMesh mapped = apply_forward(an.phi, an.surface);
  const Sorting& plain = an.sorting;
  ASSERT_EQ(captive(plain), 1);
  EXPECT_EQ(plain.carved_partners, 0);
  SortingOptions rails;
  rails.facing_through_rail_apexes = true;
  EXPECT_EQ(captive(sort_tets(an.tets, mapped, rails)), 1);  // not what this one needs
  SortingOptions extrusion;
  extrusion.carve_from_extrusion_patches = true;
  const Sorting s = sort_tets(an.tets, mapped, extrusion);
  EXPECT_EQ(captive(s), 0);
  EXPECT_EQ(s.carved_partners, 1);
  EXPECT_EQ(s.extrusion_pairs.size(), plain.extrusion_pairs.size() + 1);
  EXPECT_EQ(s.patches.size(), plain.patches.size() + 1);
  for (const Patch& p : s.patches) EXPECT_NE(p.kind, PatchKind::kCaptive);
  const Sorting both = sort_tets(an.tets, mapped, second_look_options({}));
  EXPECT_EQ(both.triangle_patch, s.triangle_patch);
}

// The small plate turned by −35°, 50°, −15°: captive patches whose 33-tets
// mostly have their apex on a rail. Counted for the patch they face most
// squarely, they find partners for some of them.
TEST(SortingFacing, ApexesOnRailsCountForThePatchTheyFace) {
  const Analysis an = first_sorting(turned(data_part("plate_holes_small.stl"), -35, 50, -15));
  const SurfaceMesh mapped = apply_forward(an.phi, an.surface);
  const Sorting& plain = an.sorting;
  ASSERT_GT(captive(plain), 0);
  SortingOptions extrusion;
  extrusion.carve_from_extrusion_patches = true;
  EXPECT_EQ(captive(sort_tets(an.tets, mapped, extrusion)), captive(plain));
  SortingOptions rails;
  rails.facing_through_rail_apexes = true;
  const Sorting s = sort_tets(an.tets, mapped, rails);
  const int paired = captive(plain) - captive(s);
  EXPECT_GT(paired, 0);
  EXPECT_EQ(s.carved_partners, plain.carved_partners + paired);
  EXPECT_EQ(s.extrusion_pairs.size(), plain.extrusion_pairs.size() + paired);
  // Every patch lists exactly its triangles, once, after the partners left.
  std::vector<std::vector<int>> listed(s.patches.size());
  for (std::size_t f = 0; f < s.triangle_patch.size(); ++f)
    listed[s.triangle_patch[f]].push_back(static_cast<int>(f));
  for (std::size_t q = 0; q < s.patches.size(); ++q) {
    std::vector<int> tris = s.patches[q].triangles;
    std::sort(tris.begin(), tris.end());
    EXPECT_EQ(tris, listed[q]) << "patch " << q;
  }
  EXPECT_GT(patch_area_shares(an.surface, s).paired, patch_area_shares(an.surface, plain).paired);
}

// Where the default leaves nothing captive, the freer readings change nothing.
TEST(SortingFacing, CleanSortingsStayAsTheyAre) {
  for (const char* name : {"tee_small.stl", "bracket.stl"}) {
    const Analysis an = first_sorting(
        name == std::string("bracket.stl") ? turned(data_part(name), 0, 45, 0) : data_part(name));
    ASSERT_EQ(captive(an.sorting), 0) << name;
    const SurfaceMesh mapped = apply_forward(an.phi, an.surface);
    const Sorting plain = sort_tets(an.tets, mapped);
    const Sorting s = sort_tets(an.tets, mapped, second_look_options({}));
    EXPECT_EQ(s.triangle_patch, plain.triangle_patch) << name;
    EXPECT_EQ(s.degeneracies, plain.degeneracies) << name;
    EXPECT_EQ(s.extrusion_pairs.size(), plain.extrusion_pairs.size()) << name;
  }
}

}  // namespace
}  // namespace hexsort
