// Stage 6: the step a repair round and a single edit (repair_polish) share.
// An edited surface is tetrahedralized (around the edits when it can be),
// its flat tets peeled, the tets sorted and the small prisms flipped; each
// caller then judges the sorting its own way.
#pragma once

#include <chrono>
#include <optional>
#include <vector>

#include "delaunay.h"
#include "repair.h"
#include "sorting.h"
#include "status.h"
#include "surface_edit.h"
#include "tet_flips.h"
#include "types.h"

namespace hexsort {

// The clock the repair steps are timed with, and the seconds from a to b.
using StepClock = std::chrono::steady_clock;
inline double seconds_between(StepClock::time_point a, StepClock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

struct RoundSortingOptions {
  // The tets before the edits (Φ frame) and the map of their vertices into
  // the edited surface (SurfaceEditor::result): the tets are then redone only
  // where the edits reached. nullptr: the whole surface is tetrahedralized.
  const TetMesh* previous = nullptr;
  const std::vector<int>* vertex_map = nullptr;
  // When the local tetrahedralization fails: the whole surface (a round), or
  // the failure returned (a single edit, which is then dropped).
  bool whole_when_local_fails = true;
  // The peel's limits (4.2.1: tolerance, input, input_limit); nullptr: no peel.
  const EditOptions* peel = nullptr;
  double flat_angle_degrees = 0;
  const TetFlipOptions* flips = nullptr;  // nullptr: no tet flips
  FlipMemo* flip_memo = nullptr;          // read and added to by the flips
  // Measured on the other core while TetGen meshes the whole surface, on the
  // surface before the peel, and waited for before the peel (the first
  // round's, which warms up `distance`).
  RoundDistance* warm_up = nullptr;
  // Measured on the other core after the peel (DistanceBeside) while the tets
  // are sorted and flipped; the caller joins it.
  RoundDistance* distance = nullptr;
};

struct RoundSorting {
  Status status;  // not ok: no tet mesh; only tetrahedralize_seconds is set
  TetMesh tets;   // peeled and flipped
  Sorting sorting;
  bool local = false;  // tetrahedralized only around the edits
  // TetGen runs stopped at their time limit: the local one (the whole
  // surface then tried, when asked) and the whole one.
  int tetgen_time_outs = 0;
  int peeled = 0;
  // The surface vertices' numbers after the peel (-1: gone with a tet of three
  // surface faces), empty when none went: the caller renumbers its feature
  // edges by it.
  std::vector<int> peeled_vertex_map;
  TetFlipInfo flipped;
  DistanceBeside::Measured warm_up;  // {0, 0} when none
  double tetrahedralize_seconds = 0;
  double warm_up_wait_seconds = 0;  // after the tetrahedralization
  double peel_seconds = 0, sort_seconds = 0, flip_seconds = 0;
};

// Tetrahedralizes `mapped` (Φ image of `surface`, same numbering), peels the
// flat tets off both (`options.peel`), sorts the tets and flips their small
// prisms (`options.flips`). `distance`, when options.distance is given,
// receives the measure of `surface` after the peel, still running: `surface`
// must stay as it is until the caller has joined it.
RoundSorting tetrahedralize_and_sort(SurfaceMesh& surface, SurfaceMesh& mapped,
                                     const DelaunayOptions& delaunay,
                                     const SortingOptions& sorting_options,
                                     const RoundSortingOptions& options,
                                     std::optional<DistanceBeside>& distance);

}  // namespace hexsort
