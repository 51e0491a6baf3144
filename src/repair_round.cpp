#include "repair_round.h"

#include <future>

#include "local_retet.h"

namespace hexsort {

RoundSorting tetrahedralize_and_sort(SurfaceMesh& surface, SurfaceMesh& mapped,
                                     const DelaunayOptions& delaunay,
                                     const SortingOptions& sorting_options,
                                     const RoundSortingOptions& options,
                                     std::optional<DistanceBeside>& distance) {
  RoundSorting out;
  const auto t0 = StepClock::now();
  Result<TetMesh> tets = Status::Internal("no local tetrahedralization");
  // The surface's topology, built on the other core while TetGen meshes the
  // cavity: the peel looks up the boundary's edges in it, and the sorting
  // takes it when the peel removed nothing.
  std::future<SurfaceTopology> ahead;
  if (options.previous) {
    ahead = topology_ahead(mapped);
    LocalRetetInfo local;
    tets = retetrahedralize_locally(*options.previous, mapped, *options.vertex_map, delaunay, {},
                                    &local);
    out.local = tets.ok();
    out.tetgen_time_outs += local.timed_out;
  }
  std::optional<DistanceBeside> warm_up;
  if (!out.local && (!options.previous || options.whole_when_local_fails)) {
    warm_up.emplace(options.warm_up, surface);
    tets = constrained_delaunay(mapped, delaunay);
    out.tetgen_time_outs += !tets.ok() && tetgen_timed_out(tets.status());
  }
  const auto t1 = StepClock::now();
  out.tetrahedralize_seconds = seconds_between(t0, t1);
  auto t2 = t1;  // after the wait for the warm-up, if any
  if (warm_up && warm_up->started()) {
    out.warm_up = warm_up->get();
    t2 = StepClock::now();
    out.warm_up_wait_seconds = seconds_between(t1, t2);
  }
  // The peel's time from here: it includes the wait for the topology.
  std::optional<SurfaceTopology> topology;  // of `mapped`, before the peel and after
  if (ahead.valid()) topology.emplace(ahead.get());
  if (!tets.ok()) {
    out.status = tets.status();
    return out;
  }
  out.tets = std::move(tets.value());
  if (options.peel)
    out.peeled =
        peel_flat_tets(out.tets, surface, mapped, options.flat_angle_degrees,
                       options.peel->tolerance, options.peel->input, options.peel->input_limit,
                       topology ? &*topology : nullptr, &out.peeled_vertex_map);
  const auto t3 = StepClock::now();
  // The topology first, on both cores when the peel changed the surface; the
  // distance after it, on the other one while this one sorts and flips.
  const SurfaceTopology& sorted_with = topology_after_peel(topology, out.peeled, mapped, out.tets);
  distance.emplace(options.distance, surface);
  TetSurfaceSlots slots;  // the flips' sortings reuse those of the tets they keep
  out.sorting = sort_tets(out.tets, mapped, sorted_with, sorting_options, slots);
  const auto t4 = StepClock::now();
  if (options.flips)
    out.flipped = flip_small_prisms(out.tets, mapped, sorted_with, out.sorting, sorting_options,
                                    *options.flips, options.flip_memo, &slots);
  const auto t5 = StepClock::now();
  out.peel_seconds = seconds_between(t2, t3);
  out.sort_seconds = seconds_between(t3, t4);
  out.flip_seconds = seconds_between(t4, t5);
  return out;
}

}  // namespace hexsort
