#include "report.h"

#include <algorithm>
#include <cmath>

#include "geometry.h"
#include "io.h"

namespace hexsort {

nlohmann::json make_report(const Analysis& a) {
  using nlohmann::json;
  const Sorting& s = a.sorting;
  json r;
  r["input"] = {
      {"file", a.input_path}, {"vertices", a.input_vertices}, {"triangles", a.input_triangles}};
  r["validation"] = {{"shells", a.validation.shells},
                     {"cavities", a.validation.cavities},
                     {"reoriented", a.validation.reoriented},
                     {"unused_vertices_removed", a.unused_vertices},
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
                  {"target_size", z.target_size},
                  {"hausdorff_relative", z.hausdorff}};
  r["affine"] = {{"applied", !a.phi.identity()}, {"scale", a.phi.scale}, {"centre", a.phi.centre}};
  r["delaunay"] = {{"tets", a.tets.tets.size()},
                   {"vertices", a.tets.vertices.size()},
                   {"steiner_points", a.tets.steiner_points()}};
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
  prisms["under_3_tets"] = under3;
  r["prisms"] = prisms;
  r["rails"] = s.rails.size();
  json patches = {{"total", s.patches.size()}, {"extrusion", 0}, {"edge", 0}, {"captive", 0}};
  for (const Patch& p : s.patches)
    patches[patch_kind_name(p.kind)] = patches[patch_kind_name(p.kind)].get<int>() + 1;
  patches["edge_between_bonded_prisms"] = std::count_if(
      s.patches.begin(), s.patches.end(), [](const Patch& p) { return p.between_bonded_prisms; });
  // The largest patch's share of the surface area: near 1 when the rails
  // have broken and no longer partition the surface, whatever its kind.
  {
    std::vector<double> area(s.patches.size(), 0.0);
    double total = 0, paired = 0;
    const SurfaceMesh& m = a.surface;
    for (std::size_t f = 0; f < m.triangles.size() && f < s.triangle_patch.size(); ++f) {
      const Tri& t = m.triangles[f];
      const Vec3 n =
          cross(sub(m.vertices[t[1]], m.vertices[t[0]]), sub(m.vertices[t[2]], m.vertices[t[0]]));
      const double da = 0.5 * std::sqrt(dot(n, n));
      total += da;
      const int p = s.triangle_patch[f];
      if (p < 0) continue;
      area[p] += da;
      if (s.patches[p].kind == PatchKind::kExtrusion) paired += da;
    }
    const double largest = area.empty() ? 0.0 : *std::max_element(area.begin(), area.end());
    // To 6 decimals: the same part at another scale gives the same figure.
    const auto share = [&](double x) {
      return total > 0 ? std::round(x / total * 1e6) / 1e6 : 0.0;
    };
    patches["largest_area_share"] = share(largest);
    // The share in extrusion pairs: what the hex mesh can extrude.
    patches["paired_area_share"] = share(paired);
  }
  r["patches"] = patches;
  r["extrusion_pairs"] = s.extrusion_pairs.size();
  r["secondary_prisms"] = s.secondary_prisms.size();
  r["ducts"] = s.ducts.size();
  r["cables"] = s.cables;
  r["degeneracies"] = s.degeneracies;
  r["repairs"] = a.repair_info.repairs;
  r["repair_rounds"] = a.repair_info.rounds;
  r["repair_stop"] = a.repair_info.stop_reason;
  r["repair_refusals"] = a.repair_info.collapse_refusals;
  r["surface"]["distance_to_input_relative"] = a.repair_info.distance_to_input;
  r["repair_degeneracies_per_round"] = a.repair_info.degeneracies_per_round;
  r["repair_structural_per_round"] = a.repair_info.structural_per_round;
  r["repair_local_tetrahedralizations"] = a.repair_info.local_tetrahedralizations;
  r["repair_self_intersection_replans"] = a.repair_info.self_intersection_replans;
  r["repair_distance_per_round"] = a.repair_info.distance_per_round;
  json timings = json::object();
  for (const auto& [stage, seconds] : a.timings.stages) timings[stage] = seconds;
  timings["total"] = a.timings.total;
  timings["repair_steps"] = a.repair_info.repair_step_seconds;  // where "repair" went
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
