// Stage 6, after the repair rounds: single edits at each structural
// degeneracy left, each judged by what it does to the sorting. The rounds
// apply a batch of edits planned from one sorting and see their effect only
// together; near a doubly curved blend, where the tetrahedralization's
// choices are near ties, a batch fixes some sites and breaks others, and the
// rounds settle on a plateau. Here one edit is tried at a time, the tet mesh
// redone only around it, sorted and flipped as a round would, and kept only
// when the structural count falls without losing structure elsewhere.
#pragma once

#include <atomic>
#include <functional>
#include <map>
#include <string>
#include <unordered_set>
#include <vector>

#include "affine.h"
#include "delaunay.h"
#include "repair.h"
#include "resize.h"
#include "sorting.h"
#include "tet_flips.h"
#include "types.h"

namespace hexsort {

// The state the repair rounds hand on: surface (part frame), its tets (Φ
// frame, same vertex numbering) and their sorting.
struct PolishState {
  SurfaceMesh surface;
  TetMesh tets;
  Sorting sorting;
  std::unordered_set<std::uint64_t> features;  // feature edge keys of `surface`
};

// The sites of the structural degeneracies the single edits work at, each the
// sorted surface vertices of one prism of fewer than 3 tets or one captive
// patch of at most `max_triangles` triangles. A prism's tet may have a
// Steiner point of TetGen's (the sliver cylinder re-meshed finer): it is no
// surface vertex, so it is left out (it was read past the surface's vertices).
std::vector<std::vector<int>> structural_sites(const PolishState& state, int max_triangles);

// Which tier of edits at which site the single edits try next: the first
// tier never tried, with every site's tier 0 (the edges between its vertices)
// before any site's tier 1 (the edges from them to their neighbours), since a
// stubborn site would otherwise spend the trials on its ring while the others
// wait (rocker turned by 90° about its centroid: 57 of 64 trials on one site,
// three captive patches never tried); else the first tier that failed before
// an edit was last kept (the sorting around it may have changed). `kept`:
// edits kept so far; `failed_at(site, tier)`: the edits kept when that tier
// last failed, -1 if it never did. {-1, 0} when none is left.
struct SiteTier {
  int site = -1, tier = 0;
};
SiteTier next_site_tier(int num_sites, int kept, const std::function<int(int, int)>& failed_at);

// Tries, site by site and tier by tier (next_site_tier), the collapses (both
// ways), flips and splits of the surface edges at each prism of fewer than 3
// tets and each captive patch of at most `max_site_triangles` triangles, and
// keeps an edit when the sorting after it (local tetrahedralization, peel,
// sort, tet flips, as in a round) has a lower structural count
// (degeneracy_score), the area shares within `max_share_change`, and the
// surface within `distance_limit` of the input (over the diagonal; the
// rounds' limit, RepairInfo::distance_limit). Sites are visited again after every
// edit kept, until no edit helps or the trials run out. `state` is left at
// the last edit kept. `distance` measures the two-sided distance to the input
// (nullptr: no budget). Uses repair.polish; the other options of `repair` as
// the rounds do. `cancel`, when set, ends it before its next trial (what it
// hands back is then of no use). `progress`, when set, is told every
// repair.polish.progress_every trials what they did so far and the
// structural count left.
using PolishProgress = std::function<void(const PolishInfo& so_far, int left)>;
PolishInfo polish_structural(PolishState& state, const AffineMap& phi, const RepairOptions& repair,
                             const DelaunayOptions& delaunay, const SortingOptions& sorting_options,
                             const SurfaceDistance* input, RoundDistance* distance,
                             double distance_limit, const std::atomic<bool>* cancel = nullptr,
                             const PolishProgress& progress = {});

}  // namespace hexsort
