// Stage 6: the degeneracy repair loop (paper 4.2.1–4.2.14, §6). Local edits of
// the surface (flip, collapse, split), then a new tetrahedralization and
// sorting, until no repairable degeneracy is left or the round limit is hit.
#pragma once

#include <array>
#include <functional>
#include <future>
#include <map>
#include <optional>
#include <string>
#include <unordered_set>
#include <utility>
#include <vector>

#include "affine.h"
#include "delaunay.h"
#include "repair_unfold.h"
#include "resize.h"
#include "sorting.h"
#include "status.h"
#include "surface_edit.h"
#include "tet_flips.h"
#include "types.h"

namespace hexsort {

struct PolishOptions {
  // Edits evaluated at most (each a local tetrahedralization and a sorting,
  // about 0.1 s on rocker); 0 turns the phase off. Placed otherwise, rocker
  // needs up to 163 (turned by 45° about y; bench/placements.py,
  // docs/repair.md). Only what ends unclean spends them all.
  int max_trials = 256;
  // Captive patches of more triangles are a missing pair, not a local tie:
  // no single edit mends them. Rocker turned by 45° about y keeps one of 17
  // triangles between 8 rails, which single edits do mend.
  int max_site_triangles = 24;
  // An edit may not lower the paired share of the surface area, nor raise
  // the largest patch's share, by more than this (absolute): fewer
  // degeneracies through merged patches is less structure, not more.
  double max_share_change = 0.01;
  // When at most this many rounds can follow a new best round (the round
  // limit is that near), its single edits start on another thread while
  // those rounds run, and are dropped if one of them does better; else they
  // start after the loop. The result is the same either way (the single
  // edits read nothing the rounds change, and RoundDistance's value does not
  // depend on what it measured before). 0: always after the loop.
  int early_rounds = 2;
  // When the second look's facing (RepairOptions::second_look_facing) leaves
  // fewer degeneracies that stop the method, the edits are first judged by
  // it, with at most this many trials per degeneracy it leaves (and half of
  // max_trials); when that leaves any, the edits judged as the rounds are get
  // the trials left, from the same state, and the better result is kept.
  // Measured without second_look_min_captive_triangles (thirty-ninth
  // session): where that ended clean (rocker as given and in five
  // placements, the keyed shafts) it took 1–2.4 trials a degeneracy; where it
  // got stuck (three placements of rocker) 128 trials did not do, and the
  // other judge ended clean in 68–108. With the limit, of the corpus and its
  // placements only rocker at z 90° takes the other judge. 0: never judged
  // by it.
  int second_look_trials_per_degeneracy = 3;
  // Captive patches of fewer triangles stay sites of single edits in that
  // judge's sorting (SortingOptions::min_carved_captive_triangles).
  int second_look_min_captive_triangles = 8;
  // RepairOptions::note hears how they go every this many trials.
  int progress_every = 32;
};

struct PolishInfo {
  int trials = 0;                              // edits evaluated
  std::map<std::string, int> kept;             // edits kept, by kind ("collapse", "flip", "split")
  int over_budget = 0;                         // better edits refused for the distance budget
  // Trials whose TetGen run was stopped as stuck (RepairOptions::later_tetgen_factor).
  int tetgen_time_outs = 0;
  // The distance to the input (RoundDistance) of the surface handed back,
  // when an edit was kept and measured; else -1.
  double distance = -1;
  std::map<std::string, double> step_seconds;  // the trials' time, by step
  // Time on the other core, apart ("distance": its wait is in step_seconds).
  std::map<std::string, double> overlapped_step_seconds;

  int kept_total() const {
    int n = 0;
    for (const auto& [kind, count] : kept) n += count;
    return n;
  }
};

struct RepairOptions {
  bool enabled = true;
  int max_rounds = 12;
  // End right after the first sorting when it has degeneracies that stop the
  // method (RepairInfo::stopped_after_first_sorting): the pipeline's test of
  // a too fine surface the rule keeps, re-meshed coarser when it fails
  // (ResizeOptions::too_fine_when_kept).
  bool stop_when_first_sorting_stops = false;
  int stall_rounds = 3;  // stop after this many rounds without a new best
  // A round that lowers the paired share of the area, or raises the largest
  // patch's share, by more than this (absolute) against the round kept before
  // it loses structure: it is kept only as the count-only candidate, handed on
  // when the other's single edits leave more (RepairInfo::count_only_round).
  double max_round_share_change = 0.2;
  // When the result of the two candidates above has a paired share of the
  // area more than this (absolute) below that of the within-budget round with
  // the largest paired share, that round's single edits are tried too, and
  // it is handed on when they leave no more structural degeneracies
  // (RepairInfo::structured_round): a round may count fewer degeneracies
  // than every later one only because its rails no longer partition the
  // surface (wrench turned by (-159°, 3°, -167°): paired 0.02% against 99.99%
  // two rounds later). 0.05, not 0.2: fandisk holds about 0.3 of its area in
  // pairs, and lost 0.05–0.19 of it in 14 of 31 placements; 13 of those 14 get
  // it back. Negative: never.
  double min_structure_gain = 0.05;
  // A round whose paired share falls, or whose largest patch's share grows, by
  // more than max_round_share_change against the round before it does not
  // hand its plan on: the next round starts again from the round before,
  // planned with the vertices on the rails of its pairs held, at most this
  // many times in a loop (RepairInfo::structure_retries). 0: never.
  int structure_retries = 2;
  // After the first such retry, every later round's plan holds the vertices on
  // the rails of its own pairs too: the loop has shown that its edits break
  // them (rocker turned by 45° about y: 76 single edits instead of 173).
  bool hold_pairs_after_retry = true;
  // ... and only when the single edits' trial limit (PolishOptions::max_trials)
  // gives each of that round's structural degeneracies this many trials at
  // least: rocker turned by (17°, 83°, 97°) has 57 in its most structured
  // round, 256 trials end short of the 9 of the result, and double its time.
  int structured_trials_per_degeneracy = 16;
  // An edit may move the surface by at most this share of the bounding-box diagonal.
  double tolerance_relative = 5e-4;
  // The surface kept may be at most this share of the input's bounding-box
  // diagonal from the input (two-sided), re-sizing included: every edit keeps
  // the points it creates within edit_budget_share of it, and a round
  // measured above it is never the one kept. 0: no budget.
  double distance_budget_relative = 1e-3;
  // Share of the budget an edit may use at the points it checks: those miss
  // some of the distance between them, and the input's own points are not checked.
  double edit_budget_share = 0.8;
  double feature_angle_degrees = 30.0;
  // 4.2.7 inside the tet mesh: after each tetrahedralization, flips among
  // near-cospherical points take small prisms apart (src/tet_flips.h).
  bool tet_flips = true;
  TetFlipOptions flips;
  // Rounds after the first tetrahedralize only where the edits reached
  // (src/local_retet.h), falling back to the whole surface when that fails.
  bool local_tetrahedralization = true;
  // TetGen's runs after the first round's mesh a surface of about its size,
  // or a cavity of it: one that takes longer than this many times the first
  // round's (and at least later_tetgen_min_seconds) is stuck (TetGen's
  // boundary recovery can flip without end on a cavity) and is stopped, the
  // whole surface tried in its place, or the round given up. The user's
  // DelaunayOptions::time_limit_seconds stays the most any run may take.
  double later_tetgen_factor = 20;
  double later_tetgen_min_seconds = 10;
  // 4.2.7: a tiny prism none of whose collapses passes splits its longest
  // exposed edge instead (split_tiny_prisms). Off: it takes most tiny prisms
  // apart by merging patches (rocker: 255 → 102 tiny prisms, but the paired
  // share of the surface falls from 16% to 2%; docs/repair.md).
  bool split_tiny_prisms = false;
  // 4.2.11: collapse the gaps between the far-side rails of a captive patch
  // (captive_patch_rail_gaps), so that its missing partner is cut out.
  bool close_captive_gaps = true;
  // Times a round is planned again when its edits make the surface intersect
  // itself (the editor's checks are local), with the vertices there frozen.
  int max_replans = 8;
  // After the rounds: single edits at each structural degeneracy left
  // (src/repair_polish.h).
  PolishOptions polish;
  // When captive patches are left after all that, the tets handed on are
  // sorted once more with second_look_options, and that sorting is handed on
  // when it scores lower (degeneracy_score). The same look is taken before the
  // single edits, which then work on what it leaves.
  bool second_look_facing = true;
  // Then the folds the repair left are opened (src/repair_unfold.h), within
  // the distance budget and only when the sorting of the moved surface has
  // no more degeneracies that stop the method.
  bool unfold = true;
  UnfoldOptions unfold_options;
  // A line of news for whoever waits (the command line's progress): each
  // round's counts, and the single edits as they start, go and end. Called
  // on one thread at a time: the loop's, or while it waits for single edits
  // started beside the last rounds, theirs. Unset: none.
  std::function<void(const std::string&)> note;
};

struct RepairInfo {
  int rounds = 0;                                 // repair rounds that led to the surface kept
  std::map<std::string, int> repairs;             // repair name → edits applied
  std::vector<int> degeneracies_per_round;        // what each sorting left, summed
  std::vector<int> structural_per_round;          // DegeneracyScore::structural of each
  std::vector<PatchAreaShares> shares_per_round;  // each round's patch_area_shares
  int local_tetrahedralizations = 0;              // rounds tetrahedralized only where edited
  // TetGen runs of the rounds stopped at the later runs' time limit (which
  // is this), the round's whole surface then tried, or the loop ended.
  int tetgen_time_outs = 0;
  double later_tetgen_time_limit = 0;
  int self_intersection_replans = 0;              // plans redone: see max_replans
  int structure_retries = 0;  // rounds started again (RepairOptions::structure_retries)
  std::string stop_reason;                        // why the loop ended (for the report)
  // RepairOptions::stop_when_first_sorting_stops ended the loop: the result
  // is the first sorting, unrepaired.
  bool stopped_after_first_sorting = false;
  // Collapses refused when repairing what the kept round left, by the check
  // that refused them (SurfaceEditor::collapse_refusals).
  std::map<std::string, int> collapse_refusals;
  // Each round's two-sided distance to the input over the input's diagonal.
  std::vector<double> distance_per_round;
  double delaunay_seconds = 0;  // the first tetrahedralization
  double sorting_seconds = 0;   // the first sorting
  double repair_seconds = 0;    // everything else: edits, later rounds, discards
  // Where repair_seconds went: "surface_flips" (before the first round),
  // "tetrahedralize" and "sort" (rounds after the first), "peel" (4.2.1 discards),
  // "distance" (the wait for each round's two-sided distance to the input,
  // measured on another thread), "plan_and_edit", "polish" (the single edits)
  // and "second_look" (RepairOptions::second_look_facing).
  std::map<std::string, double> repair_step_seconds;
  // Work done on another thread while the steps above ran, by step (its own
  // seconds; the wait for it is in repair_step_seconds).
  std::map<std::string, double> overlapped_step_seconds;
  // Two-sided distance between the input and the surface sorted in the end,
  // over the input's bounding-box diagonal (filled by the pipeline).
  double distance_to_input = 0;
  // That distance as the loop measured it (RoundDistance gives exactly what
  // relative_surface_distance gives), or -1 when it measured none.
  double kept_distance = -1;
  // The distance the rounds and single edits were held to (over the
  // diagonal): the budget, or where the first round's surface already was
  // when that is beyond it (a forced re-sizing). -1: no budget.
  double distance_limit = -1;
  PolishInfo polish;  // the single edits after the rounds
  // The round ranked best by its counts alone (-1: none), which is `rounds`
  // unless a round that lost structure ranked best
  // (RepairOptions::max_round_share_change); whether it was handed on after
  // all, and the trials of the single edits that were not.
  int count_only_round = -1;
  bool count_only_handed_on = false;
  int discarded_polish_trials = 0;
  // The within-budget round with the largest paired share of the area (-1:
  // none, earliest on ties), whether its single edits were tried because the
  // result handed on otherwise had less structure
  // (RepairOptions::min_structure_gain), and whether it was handed on.
  int structured_round = -1;
  bool structured_tried = false;
  bool structured_handed_on = false;
  // Whether the second look at the captive patches left ran
  // (RepairOptions::second_look_facing), and whether its sorting was handed on.
  // It is looked at before the single edits too: where it leaves fewer
  // degeneracies that stop the method, the edits start from its sorting and
  // are judged by it (`second_look_before_polish`: on how many kept rounds).
  bool second_look_ran = false;
  bool second_look_handed_on = false;
  int second_look_before_polish = 0;
  // The folds opened (RepairOptions::unfold), and whether the moves were kept.
  UnfoldInfo unfold;
  bool unfold_kept = false;
  // Single edits started beside the last rounds (PolishOptions::early_rounds),
  // and whether those of the round handed on were among them. Not reported:
  // they change only the time.
  int early_polish_started = 0;
  bool early_polish_used = false;
};

// The result of the loop: the surface it ended with and its sorting.
struct Repaired {
  SurfaceMesh surface;  // part frame
  TetMesh tets;         // Φ frame
  Sorting sorting;
  RepairInfo info;
};

// The degeneracies that count as "left" (a repair targets each).
int repairable_degeneracies(const Sorting& sorting);

// The degeneracies that stop the method, by their names in
// Sorting::degeneracies: a sorting with none of them is clean (within the
// distance budget).
inline constexpr std::array<const char*, 3> kStructuralDegeneracies = {
    "prisms_under_3_tets", "captive_patches", "rails_with_loose_ends"};

// What the loop minimizes, compared lexicographically. First the structural
// degeneracies, those that stop the method (prisms of under 3 tets, captive
// patches, rails with loose ends); then all repairable ones. The plain sum
// would trade a captive patch for a few flat 12-tets on a curved face, which
// are far more numerous (rocker: 2,176 of 2,814) and harmless once sorted.
struct DegeneracyScore {
  int structural = 0;  // the sum of kStructuralDegeneracies' counts
  int repairable = 0;
  auto operator<=>(const DegeneracyScore&) const = default;
};
DegeneracyScore degeneracy_score(const Sorting& sorting);

// "n degeneracies that stop the method" (n structural ones), for notes.
std::string stopping_the_method(int n);

// The rail edges (a < b, sorted) that two rails of different prisms share over
// less than half of the shorter rail: fused segments, which 4.2.12 peels apart
// by splitting them (a longer shared stretch makes the prisms a duct).
std::vector<std::pair<int, int>> fused_rail_edges(const Sorting& sorting);

// Paper 4.2.8: (corner, concave node) for every vertex of a 64-tet that is on
// no concave feature edge but one surface edge away from a vertex that is
// (the closest one, lowest index on ties), sorted. `tets` shares its vertex
// numbering with `surface`.
std::vector<std::pair<int, int>> tet64_corners_beside_concave_nodes(const SurfaceMesh& surface,
                                                                    const TetMesh& tets,
                                                                    const Sorting& sorting,
                                                                    double feature_angle_degrees);

// Paper 4.2.12 for rails that touch: the rail edges (a < b, sorted) at every
// vertex of a captive patch where rails of two prisms meet, unless it is a
// vertex of a 64-, 34- or 144-tet (where prisms end and rails meet by design).
std::vector<std::pair<int, int>> kissing_rail_edges(const SurfaceMesh& surface, const TetMesh& tets,
                                                    const Sorting& sorting);

// The rail ends on no rail of another prism (loose ends) that lie at most
// `max_hops` surface edges from a loose end of another prism, through
// vertices on no rail: rails that stop short of each other, so that the
// surface between them is one patch where it should be two. The generated
// parts have none (their rails meet, or end alone at 34-tets); the CAD
// exports have many (reported as degeneracies.rail_end_gaps). Returns the
// paths (end, …, end), shortest first, each end in one gap only.
std::vector<std::vector<int>> rail_end_gaps(const SurfaceMesh& surface, const Sorting& sorting,
                                            int max_hops = 2);

// Paper 4.2.11: a captive patch is one side of an extrusion pair whose other
// side is missing: the 33-tets on it mostly reach into one other patch, the
// facing one, where its prisms' far-side rails end short of each other, so
// no rail loop cuts the partner out. Returns the surface paths (rail end,
// …, rail end of another prism; at most `max_hops` edges, through the facing
// patch) between those loose ends: the nearest one from each end, shortest
// first, each end in one gap only. Collapsing a gap's edges makes the rails
// meet. `tets` shares its vertex numbering with `surface`.
std::vector<std::vector<int>> captive_patch_rail_gaps(const SurfaceMesh& surface,
                                                     const TetMesh& tets,
                                                     const Sorting& sorting, int max_hops = 3);

// Paper 4.2.2 (§6, degeneracy 5): the convex feature edges (a < b, sorted)
// that are not on exactly one tet that is a 12-tet (the tet of their two
// triangles). `tets` shares its vertex numbering with `surface`.
std::vector<std::pair<int, int>> convex_feature_edges_without_12_tet(const SurfaceMesh& surface,
                                                                     const TetMesh& tets,
                                                                     const Sorting& sorting,
                                                                     double feature_angle_degrees);

// Adds to sorting.degeneracies the counts the repair reports but does not
// minimize: convex_feature_edges_without_12_tet and rail_end_gaps.
void count_informative_degeneracies(const SurfaceMesh& surface, const TetMesh& tets,
                                    Sorting& sorting, double feature_angle_degrees);

// Edge keys of the edges whose dihedral angle exceeds `angle_degrees`.
std::unordered_set<std::uint64_t> dihedral_feature_edges(const SurfaceMesh& surface,
                                                         double angle_degrees);

// One round of planning and editing: the edits that the degeneracies in
// `sorting` (of `surface`, tetrahedralized as `tets`) call for. Returns the
// edited surface; `applied` counts the edits by repair name, `features` are
// the feature edges, updated in place. `input` (part frame), when given, holds
// every edit within the distance budget's edit share of it. `refusals`, when
// given, receives the collapses the editor refused, by check; `vertex_map`,
// the new index of each vertex of `surface` (-1: removed). No edit touches a
// vertex v with (*frozen)[v] set.
SurfaceMesh plan_and_apply_repairs(
    const SurfaceMesh& surface, const TetMesh& tets, const Sorting& sorting,
    std::unordered_set<std::uint64_t>& features, const RepairOptions& options,
    std::map<std::string, int>& applied, const SurfaceDistance* input = nullptr,
    std::map<std::string, int>* refusals = nullptr, std::vector<int>* vertex_map = nullptr,
    const std::vector<char>* frozen = nullptr);

// The limits every repair edit of `surface` is held to: options.tolerance_relative
// of its bounding-box diagonal, and the edit share of the budget around `input`
// (part frame; nullptr: no budget).
EditOptions repair_edit_options(const SurfaceMesh& surface, const RepairOptions& options,
                                const SurfaceDistance* input);

// For each vertex of `surface`, whether it lies on a rail of a patch in an
// extrusion pair of `sorting` (what a structure retry holds).
std::vector<char> paired_rail_vertices(const SurfaceMesh& surface, const Sorting& sorting);

// The triangles of `after` that are not triangles of `before`, which the edits
// mapped by `vertex_map` (SurfaceEditor::result) turned into `after`.
std::vector<int> triangles_made(const SurfaceMesh& before, const SurfaceMesh& after,
                                const std::vector<int>& vertex_map);

// plan_and_apply_repairs, planned again with the vertices around them frozen
// while the edits make two triangles intersect (at most options.max_replans
// times): the editor's checks are local and miss a fold into a nearby part of
// the surface, which TetGen cannot mesh. `vertex_map` as there; `replans`,
// when given, counts the plans redone; `held`, when given, the vertices
// frozen from the start.
SurfaceMesh plan_without_self_intersections(
    const SurfaceMesh& surface, const TetMesh& tets, const Sorting& sorting,
    std::unordered_set<std::uint64_t>& features, const RepairOptions& options,
    std::map<std::string, int>& applied, const SurfaceDistance* input,
    std::map<std::string, int>* refusals, std::vector<int>& vertex_map, int* replans = nullptr,
    const std::vector<char>* held = nullptr);

// Paper 4.2.1: discards the flat 12- and 01-tets (two or three surface faces
// whose normals turn by less than `flat_angle_degrees`, no higher than
// `tolerance`) straight from the tet mesh, again and again as new ones surface.
// `surface` (part frame) and `mapped` (Φ frame) become the new boundary; the
// vertex numbering of all three stays shared. With `input` (part frame), a tet
// is kept when a centroid or a new edge's midpoint of the faces it would
// expose lies farther than `input_limit` (absolute) from it: each layer is
// thinner than `tolerance`, but layers add up. `boundary_topology`, when
// given, is that of the tets' boundary faces (`mapped` before the peel, whose
// triangles they are, as a tetrahedralization without boundary Steiner points
// makes them), built already: its edges and their faces are read instead of
// counted again. A tet of three surface faces takes their apex with it, and
// the vertices after it are renumbered: `surface_vertex_map`, when given,
// receives each surface vertex's new number (-1: gone), or nothing when no
// vertex went. Returns how many were discarded.
int peel_flat_tets(TetMesh& tets, SurfaceMesh& surface, SurfaceMesh& mapped,
                   double flat_angle_degrees, double tolerance,
                   const SurfaceDistance* input = nullptr, double input_limit = 0,
                   const SurfaceTopology* boundary_topology = nullptr,
                   std::vector<int>* surface_vertex_map = nullptr);

// The distance of `surface` to the input (RoundDistance), measured on another
// thread and timed there, while the caller goes on; no thread when `distance`
// is null. TetGen's spawner is forked before the thread starts. `surface` and
// `distance` must stay as they are until get(), which the destructor also
// waits for.
class DistanceBeside {
 public:
  struct Measured {
    double value = 0;    // RoundDistance::relative_distance (0: none measured)
    double seconds = 0;  // the thread's own time
  };
  DistanceBeside(RoundDistance* distance, const SurfaceMesh& surface);
  bool started() const { return measured_.valid(); }
  // Waits for it; {0, 0} when none was started.
  Measured get();

 private:
  std::future<Measured> measured_;
};

// The topology of `mapped`, built on another thread: for a caller with a wait
// to fill, TetGen's child meshing it. `mapped` must stay as it is until the
// future is joined.
std::future<SurfaceTopology> topology_ahead(const SurfaceMesh& mapped);

// The topology to sort `tets` with after a peel that removed `peeled` tets:
// `topology`, that of `mapped` before the peel (if any), when it still serves
// (nothing was removed and the tets have no Steiner point), else a new one of
// `mapped` put in its place.
const SurfaceTopology& topology_after_peel(std::optional<SurfaceTopology>& topology, int peeled,
                                           const SurfaceMesh& mapped, const TetMesh& tets);

// Tetrahedralizes and sorts `surface` (part frame), then repairs and repeats.
// `input` is the surface before re-sizing (part frame): the distance budget is
// measured against it.
Result<Repaired> sort_with_repairs(SurfaceMesh surface, const SurfaceMesh& input,
                                   const AffineMap& phi, const RepairOptions& options,
                                   const DelaunayOptions& delaunay,
                                   const SortingOptions& sorting_options);

}  // namespace hexsort
