// The analysis pipeline, stages 1–5: read, validate, prepare (resize, features), Φ,
// Delaunay, sorting.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "affine.h"
#include "delaunay.h"
#include "feature_edges.h"
#include "repair.h"
#include "resize.h"
#include "sorting.h"
#include "status.h"
#include "surface.h"
#include "types.h"
#include "weld.h"

namespace hexsort {

struct PipelineOptions {
  bool affine = true;  // apply Φ before the tetrahedralization (paper §6.1)
  // When the sorting the repair hands on is not clean (a degeneracy that
  // stops the method is left, or the surface is beyond the distance budget),
  // Delaunay, sorting and repair run again with Φ's factors in another order
  // (symmetry_breaking_map's `attempt`), at most this many times: 5 tries
  // every order. The first clean result is kept (unless it has next to no
  // sheets, below), else the best: within the budget first, then by
  // degeneracy_score, the earlier on a tie. Only with
  // `affine` and the repair on: Φ is what changes between the attempts.
  int affine_retries = 5;
  // A clean result in which one patch holds more than `poor_structure_share`
  // of the area has found next to no sheets: the rails no longer partition
  // the surface (rocker turned by (23°, −41°, 67°): 92%, 4% of the area in
  // pairs, where as given it has 66% and 34%). Such an attempt is tried again
  // with the next order of Φ's factors too, at most this many times
  // (within the attempts affine_retries allows), and of the clean attempts
  // the one with the most area in extrusion pairs is kept (the earlier on a
  // tie). 0: a clean attempt always ends the retries.
  int affine_structure_retries = 2;
  double poor_structure_share = 0.9;
  // When the analysis ends with a degeneracy that stops the method and the
  // size was the rule's (not forced), it runs again on the surface re-meshed
  // at half that size (the rule's target, also when the rule kept the
  // surface), and that run is kept when it leaves fewer such degeneracies
  // within the distance budget; while it does and some are left, at half that
  // size again, at most this many runs. A surface too coarse for the part's
  // thickness (a needle box with one edge across, a torus of coarse u-v
  // quads, a box in a box) sorts clean so. A run is skipped when its surface
  // would need more than resize.fine_triangles triangles. 0: never.
  int finer_retries = 2;
  // Before validation, each vertex of an open edge is merged into one within
  // this distance (model units; weld_open_edges): closes the cracks of
  // exporters that tessellate each face alone. 0: off, only exactly equal
  // vertices are one (the readers' merge).
  double weld_tolerance = 0;
  // Candidate edges the weld's T-junction search may look at in a pass
  // before it gives up and splits none (weld_open_edges).
  std::int64_t weld_search_limit = kWeldSearchLimit;
  ValidateOptions validate;
  bool resize_enabled = true;  // stage "prepare": re-size when the rule fires or when forced
  ResizeOptions resize;        // also holds the feature angle and the distance budget
  DelaunayOptions delaunay;
  SortingOptions sorting;
  RepairOptions repair;  // stage "repair": the degeneracy loop (paper 4.2.1–4.2.14)
  // analyze_file refuses a surface with more triangles than this (right after reading).
  std::size_t max_triangles = 20'000'000;
  // Called when a stage starts (seconds = -1) and when it ends (its duration).
  std::function<void(const std::string& stage, double seconds)> progress;
  // Called with a line of news within the repair stage (RepairOptions::note).
  std::function<void(const std::string& line)> note;
};

// Seconds per stage, in pipeline order.
// CPU seconds this process spent (TetGen's children apart): on the thread
// that ran the stage, and on all of its threads (the other core's distances,
// labels, topologies). Less noisy than wall time on a shared machine, and the
// work a time budget is up against.
struct CpuSeconds {
  double main_thread = 0.0;
  double all_threads = 0.0;
};

// The current thread's and the process's CPU seconds so far.
CpuSeconds cpu_seconds_now();

struct Timings {
  std::vector<std::pair<std::string, double>> stages;
  double total = 0.0;
  // Per stage as above, and "delaunay_sorting_repair" for the three stages
  // the repair loop runs as one.
  std::vector<std::pair<std::string, CpuSeconds>> cpu;
  // Wall seconds of the attempts after the first (PipelineOptions::
  // affine_retries), inside the "repair" stage.
  double affine_retries = 0.0;
};

// One run of Delaunay, sorting and repair with one Φ (PipelineOptions::
// affine_retries): how it ended and its wall time.
struct AffineAttempt {
  Vec3 scale{1, 1, 1};
  bool clean = false;
  int structural = 0;   // degeneracies that stop the method, left
  int repairable = 0;   // and all the repairable ones (degeneracy_score)
  double distance = 0;  // of its surface to the input, over the diagonal
  // What its repair held that distance to (RepairInfo::distance_limit): the
  // budget, or more when the surface started beyond it. `settled`: no
  // structural degeneracy and within that limit, so that no other stretch can
  // do better (clean, unless the limit is above the budget).
  double distance_limit = -1;
  bool settled = false;
  PatchAreaShares shares;  // of its sorting
  double seconds = 0;
};

// What PipelineOptions::finer_retries did.
struct FinerRetry {
  int runs = 0;               // finer runs made
  bool kept = false;          // one of them is the analysis
  double from_size = 0;       // the size of the first run (the rule's target)
  double to_size = 0;         // the last finer run's
  double kept_size = 0;       // the kept one's (0: none kept)
  int structural_before = 0;  // degeneracies that stop the method, first run
  int structural_after = -1;  // and the last finer run (-1: it failed)
  std::string why;            // why the last one was not kept ("" when it was)
};

struct Analysis {
  std::string input_path;
  std::size_t input_vertices = 0, input_triangles = 0;
  SurfaceMesh surface;  // validated, outward oriented, original coordinates; re-sized
                        // when prepare did: the surface the tets are built on
  SurfaceMesh input_surface;  // validated input before re-sizing (== surface when not re-sized)
  ValidateInfo validation;
  WeldInfo weld;            // what PipelineOptions::weld_tolerance did
  int unused_vertices = 0;  // input vertices no triangle used, dropped before validation
  ResizeInfo resize_info;   // what prepare decided and did
  FeatureEdges features;    // of `surface`, at options.resize.feature_angle_degrees
  RepairInfo repair_info;   // what the repair loop did; `surface` is the repaired surface
  AffineMap phi;            // the kept attempt's
  std::vector<AffineAttempt> affine_attempts;  // in order; one unless retried
  int kept_affine_attempt = 0;                 // the index of the one kept
  TetMesh tets;         // in Φ coordinates
  std::string tetgen_switches;  // those every tetrahedralization ran with
  Sorting sorting;
  double distance_budget = 0;  // options.resize.distance_budget_relative (0: none)
  FinerRetry finer_retry;
  // A too fine surface the rule kept (ResizeOptions::too_fine_when_kept):
  // the degeneracies that stop the method in its first sorting, which made
  // the pipeline re-mesh it coarser; 0 when that did not happen.
  int too_fine_first_sorting = 0;
  Timings timings;

  // Coordinates of tet-mesh vertex v in the part's own frame (Φ⁻¹): exact
  // for surface vertices, which keep their input coordinates.
  Vec3 part_point(int v) const {
    return v < tets.input_vertices ? surface.vertices[v] : phi.inverse(tets.vertices[v]);
  }
};

// Runs stages 1–5 on a surface file. Stage names in Timings: read, validate,
// prepare, affine, delaunay, sorting.
Result<Analysis> analyze_file(const std::string& path, const PipelineOptions& options = {});

// Runs stages 2–5 on a surface already in memory.
Result<Analysis> analyze_surface(SurfaceMesh surface, const PipelineOptions& options = {});

// Tunes the C allocator for the analysis, once, at the start of a program (the
// CLI and the bench call it; a library user may): freed blocks of up to
// 256 MB stay in the process for the next allocation instead of going back to
// the system. The repair allocates and frees the same large arrays hundreds of
// times, mostly in the distance thread, and each fresh page costs a fault
// (about 14 µs on a VM). Peak memory grows only a little, since the blocks are
// reused (rocker: 128–132 MB before, 129–136 MB with it).
// False when the allocator refuses the settings (sanitizers replace it).
bool tune_allocator();

}  // namespace hexsort
