// Stage 6, inside the tet mesh: 2-3 and 3-2 flips among near-cospherical points
// that take apart the prisms of fewer than three tets (paper 4.2.7) without
// touching the surface.
#pragma once

#include <cstdint>
#include <unordered_set>

#include "sorting.h"
#include "types.h"

namespace hexsort {

struct TetFlipOptions {
  // A flip is tried only when its five points lie within this share of the
  // circumradius of one sphere: Delaunay could as well have chosen either
  // tetrahedralization of them, so the choice is the sorting's to make.
  double cosphere_tolerance = 0.25;
  int max_passes = 8;
  // Flips in a row tried from one tet (each at a tet the previous one made).
  int depth = 4;
  // Flips tried from one tet before giving it up (the search tree grows fast).
  int max_tries_per_seed = 100;
  // Flips that break something only the whole sorting sees are found and
  // banned, at most this many per pass.
  int max_bans_per_pass = 16;
  // New tets must have at least this volume over the cube of their longest edge.
  double min_volume_relative = 1e-9;
};

struct TetFlipInfo {
  int flips_23 = 0, flips_32 = 0;  // flips kept
  int passes = 0;                  // passes run
  int bans = 0;                    // flip sequences banned after the whole sorting refused them
  int searched = 0;                // seeds searched
  int remembered = 0;              // seeds skipped: they failed before, among the same tets
};

// Seeds whose search found nothing, by a hash of the positions of the tets
// within `hops` face steps of them. A later pass, or a later repair round
// (whose tet mesh keeps the tets away from its edits), skips a seed whose
// neighbourhood is unchanged: the search there would fail again. Positions,
// not vertex numbers, so that it survives the renumbering of the edits.
struct FlipMemo {
  int hops = 3;
  std::unordered_set<std::uint64_t> failed;
};

// Flips the tets of the prisms of fewer than three tets in `tets` (a
// tetrahedralization of `surface` without boundary Steiner points, positively
// oriented as constrained_delaunay makes it, Φ frame) and
// their face neighbours: sequences of up to `depth` flips, each sequence kept
// only when it leaves fewer such prisms around it and takes the last prism tet
// off no rail edge between two sound patches. After each pass the whole mesh
// is sorted again; a pass that does not lower repairable_degeneracies() is cut
// back to the sequence that spoilt it, whose seed is banned, and tried again.
// The surface faces, and so the surface, never change. `sorting` is the
// sorting of `tets` on entry and is kept current. `memo`, when given, is read
// and added to (see FlipMemo).
TetFlipInfo flip_small_prisms(TetMesh& tets, const SurfaceMesh& surface, Sorting& sorting,
                              const SortingOptions& sorting_options,
                              const TetFlipOptions& options = {}, FlipMemo* memo = nullptr);

// The same with the surface's topology built before (for `surface` and a tet
// mesh of as many vertices as `tets`), as the caller's own sorting used it.
// `slots`, when given, holds the tets' surface slots as that sorting left
// them (sort_tets); the passes' sortings then find only those of the tets
// the flips made, and it is kept current.
TetFlipInfo flip_small_prisms(TetMesh& tets, const SurfaceMesh& surface,
                              const SurfaceTopology& topology, Sorting& sorting,
                              const SortingOptions& sorting_options,
                              const TetFlipOptions& options = {}, FlipMemo* memo = nullptr,
                              TetSurfaceSlots* slots = nullptr);

}  // namespace hexsort
