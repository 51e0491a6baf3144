// Stage 4: constrained Delaunay tetrahedralization without interior points.
#pragma once

#include <cstddef>
#include <string>

#include "status.h"
#include "types.h"

namespace hexsort {

struct DelaunayOptions {
  // TetGen's switches: PLC, no boundary Steiner points, quiet, neighbours. No
  // quality switch: the method needs the Delaunay mesh of the surface points.
  const char* switches = "pYQn";
  // TetGen's own mesh optimization after the constrained tetrahedralization:
  // its default -O2 flips tets towards larger dihedral angles, away from the
  // Delaunay mesh the paper assumes (which, keeping every surface triangle
  // without Steiner points, TetGen cannot always reach). Off: -O0;
  // docs/repair.md compares the two on the corpus.
  bool tetgen_optimization = true;
  // Back the child's heap with transparent huge pages: the same tets, fewer
  // page faults (rocker: 0.87 s a run for 1.10 s; the analysis 15.3 s for 19.6 s).
  bool huge_pages = true;
  double time_limit_seconds = 600.0;  // the child is killed past this
  std::size_t memory_limit_bytes = 0;  // 0: three quarters of the machine's memory
};

// Tetrahedralizes the volume bounded by `surface` (closed, outward oriented)
// with TetGen in a child process, so that an abort, a crash or a time-out in
// TetGen becomes a Status instead of taking the caller down. The input
// vertices keep their indices; Steiner points, if any, follow them. Tets of
// cavities (regions on the outer side of an input triangle) are removed and
// every tet is positively oriented.
Result<TetMesh> constrained_delaunay(const SurfaceMesh& surface, const DelaunayOptions& options = {});

// Whether `status` is constrained_delaunay's for a run stopped at its time limit.
bool tetgen_timed_out(const Status& status);

// The switches TetGen runs with: `options.switches`, and -O0 when its own
// optimization is off.
std::string tetgen_switches(const DelaunayOptions& options);

// The children are forked by a small process of their own, itself forked once
// (at the first call, or here: call it while this process is small, before
// other threads run). Where it cannot run, this process forks them itself.
// False when it could not be started.
bool prefork_tetgen();

// The largest resident size of a TetGen child of this process so far, in bytes.
std::size_t tetgen_peak_rss_bytes();

// The spawning process's pid, -1 when none runs for this process.
int tetgen_spawner_pid();

}  // namespace hexsort
