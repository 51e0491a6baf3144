#include "report.h"

#include <algorithm>
#include <cmath>

#include "io.h"

namespace hexsort {
namespace {

// Shares of the area to six decimals: the same part at another scale gives
// the same figures.
double six_digits(double x) {
  return std::round(x * 1e6) / 1e6;
}

}  // namespace

nlohmann::json make_report(const Analysis& a) {
  using nlohmann::json;
  const Sorting& s = a.sorting;
  json r;
  r["input"] = {
      {"file", a.input_path}, {"vertices", a.input_vertices}, {"triangles", a.input_triangles}};
  r["validation"] = {{"shells", a.validation.shells},
                     {"cavities", a.validation.cavities},
                     {"reoriented", a.validation.reoriented},
                     {"turned_triangles", a.validation.turned_triangles},
                     {"unused_vertices_removed", a.unused_vertices},
                     {"weld",
                      {{"tolerance", a.weld.tolerance},
                       {"open_edges_before", a.weld.open_edges_before},
                       {"open_edges_after", a.weld.open_edges_after},
                       {"merged_vertices", a.weld.merged_vertices},
                       {"dropped_triangles", a.weld.dropped_triangles},
                       {"split_edges", a.weld.split_edges},
                       {"t_junction_vertices", a.weld.t_junction_vertices},
                       {"t_junction_search_stopped", a.weld.t_junction_search_stopped}}},
                     {"volume", a.validation.volume}};
  const ResizeInfo& z = a.resize_info;
  r["surface"] = {{"vertices", a.surface.vertices.size()},
                  {"triangles", a.surface.triangles.size()},
                  {"feature_edges", a.features.edges.size()},
                  {"concave_feature_edges", a.features.num_concave()},
                  {"corners", a.features.num_corners()},
                  {"feature_angle", a.features.angle_degrees},
                  {"resized", z.resized},
                  {"resize_reason", z.reason},
                  {"too_fine", z.too_fine},
                  {"too_fine_first_sorting", a.too_fine_first_sorting},
                  {"target_size", z.target_size},
                  {"body_sizes", z.body_sizes},
                  {"hausdorff_relative", z.hausdorff}};
  const FinerRetry& f = a.finer_retry;
  r["surface"]["finer_retry"] = {{"runs", f.runs},
                                 {"kept", f.kept},
                                 {"from_size", f.from_size},
                                 {"to_size", f.to_size},
                                 {"kept_size", f.kept_size},
                                 {"structural_before", f.structural_before},
                                 {"structural_after", f.structural_after},
                                 {"why_not_kept", f.why}};
  r["affine"] = {{"applied", !a.phi.identity()}, {"scale", a.phi.scale}, {"centre", a.phi.centre}};
  json attempts = json::array();
  for (const AffineAttempt& t : a.affine_attempts)
    attempts.push_back({{"scale", t.scale},
                        {"clean", t.clean},
                        {"settled", t.settled},
                        {"distance_limit_relative", t.distance_limit},
                        {"structural_degeneracies", t.structural},
                        {"repairable_degeneracies", t.repairable},
                        {"distance_to_input_relative", t.distance},
                        {"largest_area_share", six_digits(t.shares.largest)},
                        {"paired_area_share", six_digits(t.shares.paired)}});
  r["affine"]["attempts"] = attempts;
  r["affine"]["kept_attempt"] = a.kept_affine_attempt;
  r["delaunay"] = {{"tets", a.tets.tets.size()},
                   {"vertices", a.tets.vertices.size()},
                   {"steiner_points", a.tets.steiner_points()},
                   {"switches", a.tetgen_switches}};
  json labels = json::object();
  for (const auto& [label, count] : s.histogram) labels[label_name(label)] = count;
  r["labels"] = labels;
  json prisms = {{"primary", s.primary_prisms.size()}};
  for (PrismKind k : {PrismKind::kRegular, PrismKind::kLoop, PrismKind::kDegenerate,
                      PrismKind::kKnife, PrismKind::kIrregular})
    prisms[prism_kind_name(k)] = 0;
  std::size_t chains = 0, under3 = 0;
  for (const PrimaryPrism& p : s.primary_prisms) {
    prisms[prism_kind_name(p.kind)] = prisms[prism_kind_name(p.kind)].get<int>() + 1;
    chains += p.chain;
    under3 += p.tets.size() < 3;
  }
  prisms["chains"] = chains;
  prisms["face_components"] = s.prism_face_components;
  prisms["lone_34_components"] = s.lone_34_components;
  prisms["under_3_tets"] = under3;
  r["prisms"] = prisms;
  r["rails"] = s.rails.size();
  json patches = {{"total", s.patches.size()}, {"extrusion", 0}, {"edge", 0}, {"captive", 0}};
  for (const Patch& p : s.patches)
    patches[patch_kind_name(p.kind)] = patches[patch_kind_name(p.kind)].get<int>() + 1;
  patches["edge_between_bonded_prisms"] = std::count_if(
      s.patches.begin(), s.patches.end(), [](const Patch& p) { return p.between_bonded_prisms; });
  patches["sheet_splits"] = s.sheet_splits;
  patches["carved_partners"] = s.carved_partners;
  patches["carved_edge_sheets"] = static_cast<int>(s.carved_edge_sheets.size());
  const PatchAreaShares shares = patch_area_shares(a.surface, s);
  patches["largest_area_share"] = six_digits(shares.largest);
  patches["paired_area_share"] = six_digits(shares.paired);
  r["patches"] = patches;
  r["extrusion_pairs"] = s.extrusion_pairs.size();
  r["secondary_prisms"] = s.secondary_prisms.size();
  r["ducts"] = s.ducts.size();
  r["cables"] = s.cables;
  r["degeneracies"] = s.degeneracies;
  // The method can go on from a clean sorting: none of the structural
  // degeneracies, and the surface it was built on within the distance budget.
  const int structural = degeneracy_score(s).structural;
  r["structural_degeneracies"] = structural;
  r["clean"] = structural == 0 &&
               (a.distance_budget <= 0 || a.repair_info.distance_to_input <= a.distance_budget);
  r["repairs"] = a.repair_info.repairs;
  r["repair_rounds"] = a.repair_info.rounds;
  r["repair_stop"] = a.repair_info.stop_reason;
  // The budget, or where a forced re-sizing left the surface beyond it.
  r["repair_distance_limit"] = a.repair_info.distance_limit;
  r["repair_refusals"] = a.repair_info.collapse_refusals;
  r["surface"]["distance_to_input_relative"] = a.repair_info.distance_to_input;
  r["repair_degeneracies_per_round"] = a.repair_info.degeneracies_per_round;
  r["repair_structural_per_round"] = a.repair_info.structural_per_round;
  r["repair_local_tetrahedralizations"] = a.repair_info.local_tetrahedralizations;
  // TetGen runs after the first stopped as stuck (RepairOptions::later_tetgen_factor).
  r["repair_tetgen_time_outs"] =
      a.repair_info.tetgen_time_outs + a.repair_info.polish.tetgen_time_outs;
  json largest = json::array(), paired = json::array();
  for (const PatchAreaShares& round : a.repair_info.shares_per_round) {
    largest.push_back(six_digits(round.largest));
    paired.push_back(six_digits(round.paired));
  }
  r["repair_largest_patch_share_per_round"] = largest;
  r["repair_paired_share_per_round"] = paired;
  r["repair_self_intersection_replans"] = a.repair_info.self_intersection_replans;
  r["repair_structure_retries"] = a.repair_info.structure_retries;
  r["repair_distance_per_round"] = a.repair_info.distance_per_round;
  const PolishInfo& polish = a.repair_info.polish;
  r["repair_polish"] = {{"trials", polish.trials},
                        {"kept", polish.kept},
                        {"refused_over_budget", polish.over_budget}};
  r["repair_structure_guard"] = {{"count_only_round", a.repair_info.count_only_round},
                                 {"count_only_handed_on", a.repair_info.count_only_handed_on},
                                 {"discarded_polish_trials", a.repair_info.discarded_polish_trials},
                                 {"structured_round", a.repair_info.structured_round},
                                 {"structured_tried", a.repair_info.structured_tried},
                                 {"structured_handed_on", a.repair_info.structured_handed_on}};
  r["repair_second_look"] = {{"ran", a.repair_info.second_look_ran},
                             {"handed_on", a.repair_info.second_look_handed_on},
                             {"before_single_edits", a.repair_info.second_look_before_polish}};
  const UnfoldInfo& u = a.repair_info.unfold;
  r["repair_unfold"] = {
      {"ran", a.repair_info.repair_step_seconds.count("unfold") > 0},
      {"folded_before", u.folded_before},
      {"folded_after", a.repair_info.unfold_kept ? u.folded_after : u.folded_before},
      {"moved_vertices", a.repair_info.unfold_kept ? u.moved.size() : 0},
      {"kept", a.repair_info.unfold_kept}};
  json timings = json::object();
  for (const auto& [stage, seconds] : a.timings.stages) timings[stage] = seconds;
  timings["total"] = a.timings.total;
  timings["affine_retries"] = a.timings.affine_retries;  // inside "repair"
  json attempt_seconds = json::array();
  for (const AffineAttempt& t : a.affine_attempts) attempt_seconds.push_back(t.seconds);
  timings["affine_attempts"] = attempt_seconds;
  json cpu = json::object();
  for (const auto& [stage, c] : a.timings.cpu)
    cpu[stage] = {{"main_thread", c.main_thread}, {"all_threads", c.all_threads}};
  timings["cpu"] = cpu;
  timings["repair_steps"] = a.repair_info.repair_step_seconds;  // where "repair" went
  timings["repair_overlapped"] = a.repair_info.overlapped_step_seconds;  // on another thread
  timings["repair_polish_steps"] = a.repair_info.polish.step_seconds;    // inside "polish"
  // The time limit of TetGen's runs after the first (from the first's time).
  timings["repair_tetgen_time_limit"] = a.repair_info.later_tetgen_time_limit;
  r["timings"] = timings;
  return r;
}

Status write_report(const std::string& path, const nlohmann::json& report) {
  return write_atomically(path, [&](std::ostream& out) {
    out << report.dump(2) << '\n';
    return Status::Ok();
  });
}

}  // namespace hexsort
