// Stage 6, between rounds: the tetrahedralization of an edited surface, redone
// only where the edits reached (paper §6: "local mesh manipulations ... fast
// data structure updates"). A repair round edits a few hundred vertices of a
// surface of tens of thousands; tetrahedralizing all of it again costs most of
// the round.
#pragma once

#include <vector>

#include "delaunay.h"
#include "status.h"
#include "types.h"

namespace hexsort {

struct LocalRetetOptions {
  // Surface rings around each changed vertex whose tets are redone too.
  int rings = 0;
  // When a cavity cannot be meshed without a Steiner point (or fails a
  // check), it is tried again grown by one more ring, this many times.
  int extra_rings = 2;
  // Give up (and let the caller tetrahedralize everything) when the cavity
  // holds more than this share of the tets: a local run would save nothing.
  double max_cavity_share = 0.5;
};

struct LocalRetetInfo {
  int changed_vertices = 0;  // vertices removed, added, or with other triangles
  int cavity_tets = 0;       // old tets removed
  int new_tets = 0;          // tets TetGen made in their place
  int attempts = 0;          // cavities tried (see extra_rings)
  bool timed_out = false;    // TetGen stopped at its time limit (no larger cavity tried then)
};

// The tet mesh of `edited` (Φ frame), built from `old` (the tet mesh of the
// surface before the edits, same frame) by removing the tets at the vertices
// the edits changed (and `options.rings` surface rings around them, more when
// that fails: `options.extra_rings`),
// and tetrahedralizing the cavity they leave, bounded by the faces of the
// tets kept and the edited triangles there, with TetGen (no Steiner point).
// `vertex_map[v]` is the index in `edited` of old vertex v, or -1 when the
// edits removed it; vertices of `edited` no old vertex maps to are new.
//
// The result is checked before it is returned: every tet positive, every
// face on at most two tets with neighbours matching, the boundary faces
// exactly the triangles of `edited`, no vertex but its own, and the volumes
// summing to the volume `edited` encloses. Any failure (an old mesh with
// Steiner points, a cavity TetGen cannot mesh without one, a check) is an
// error: the caller then tetrahedralizes the whole surface.
Result<TetMesh> retetrahedralize_locally(const TetMesh& old, const SurfaceMesh& edited,
                                         const std::vector<int>& vertex_map,
                                         const DelaunayOptions& delaunay,
                                         const LocalRetetOptions& options = {},
                                         LocalRetetInfo* info = nullptr);

}  // namespace hexsort
