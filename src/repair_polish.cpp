#include "repair_polish.h"

#include <algorithm>
#include <optional>
#include <set>
#include <utility>

#include "geometry.h"
#include "repair_round.h"
#include "surface.h"
#include "surface_edit.h"

namespace hexsort {

std::vector<std::vector<int>> structural_sites(const PolishState& state, int max_triangles) {
  std::vector<std::vector<int>> sites;
  for (const PrimaryPrism& prism : state.sorting.primary_prisms) {
    if (prism.tets.size() >= 3) continue;
    std::vector<int> site;
    for (int t : prism.tets)
      for (int v : state.tets.tets[t])
        if (v < state.tets.input_vertices)
          site.push_back(v);  // a Steiner point is no surface vertex
    sites.push_back(std::move(site));
  }
  for (const Patch& patch : state.sorting.patches) {
    if (patch.kind != PatchKind::kCaptive ||
        static_cast<int>(patch.triangles.size()) > max_triangles)
      continue;
    std::vector<int> site;
    for (int f : patch.triangles)
      for (int v : state.surface.triangles[f]) site.push_back(v);
    sites.push_back(std::move(site));
  }
  for (auto& site : sites) {
    std::sort(site.begin(), site.end());
    site.erase(std::unique(site.begin(), site.end()), site.end());
  }
  return sites;
}

namespace {

enum class Edit { kCollapse, kFlip, kSplit };

struct Candidate {
  Edit edit;
  int a, b;  // collapse: a onto b
};

// One tier of a site's edits: collapses (both ways) shortest edge first, then
// flips, then splits longest first.
std::vector<Candidate> tier_candidates(const SurfaceMesh& surface,
                                       const std::set<std::pair<int, int>>& edges) {
  std::vector<std::pair<int, int>> by_length(edges.begin(), edges.end());
  auto length2 = [&](const std::pair<int, int>& e) {
    const Vec3 d = sub(surface.vertices[e.first], surface.vertices[e.second]);
    return dot(d, d);
  };
  std::stable_sort(by_length.begin(), by_length.end(),
                   [&](const auto& e, const auto& f) { return length2(e) < length2(f); });
  std::vector<Candidate> out;
  for (const auto& [a, b] : by_length) {
    out.push_back({Edit::kCollapse, a, b});
    out.push_back({Edit::kCollapse, b, a});
  }
  for (const auto& [a, b] : by_length) out.push_back({Edit::kFlip, a, b});
  for (auto it = by_length.rbegin(); it != by_length.rend(); ++it)
    out.push_back({Edit::kSplit, it->first, it->second});
  return out;
}

// The edits of one tier at a site: tier 0 on the surface edges between its
// vertices, tier 1 on those from them to their neighbours.
std::vector<Candidate> candidates(const SurfaceMesh& surface, const std::vector<int>& site,
                                  int tier) {
  std::set<std::pair<int, int>> edges;
  for (const Tri& t : surface.triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = std::min(t[k], t[(k + 1) % 3]), b = std::max(t[k], t[(k + 1) % 3]);
      const int ends = std::binary_search(site.begin(), site.end(), a) +
                       std::binary_search(site.begin(), site.end(), b);
      if (ends == 2 - tier) edges.insert({a, b});
    }
  return tier_candidates(surface, edges);
}

const char* edit_name(Edit e) {
  return e == Edit::kCollapse ? "collapse" : e == Edit::kFlip ? "flip" : "split";
}

}  // namespace

SiteTier next_site_tier(int num_sites, int kept, const std::function<int(int, int)>& failed_at) {
  SiteTier retry;
  for (int tier = 0; tier < 2; ++tier)
    for (int i = 0; i < num_sites; ++i) {
      const int failed = failed_at(i, tier);
      if (failed < 0) return {i, tier};
      if (failed < kept && retry.site < 0) retry = {i, tier};
    }
  return retry;
}

PolishInfo polish_structural(PolishState& state, const AffineMap& phi, const RepairOptions& repair,
                             const DelaunayOptions& delaunay, const SortingOptions& sorting_options,
                             const SurfaceDistance* input, RoundDistance* distance,
                             double distance_limit, const std::atomic<bool>* cancel,
                             const PolishProgress& progress) {
  const PolishOptions& options = repair.polish;
  PolishInfo info;
  if (options.max_trials <= 0) return info;
  FlipMemo memo;
  DegeneracyScore score = degeneracy_score(state.sorting);
  PatchAreaShares shares = patch_area_shares(state.surface, state.sorting);
  // Site tiers whose every edit failed, by the positions of the site's
  // vertices and the tier, with the number of edits kept then (next_site_tier).
  std::map<std::uint64_t, int> exhausted;
  auto tier_key = [&](const std::vector<int>& site, int tier) {
    std::vector<std::uint64_t> h;
    for (int v : site) h.push_back(coordinates_hash(state.surface.vertices[v]));
    std::sort(h.begin(), h.end());
    std::uint64_t key = mix_bits(h.size() ^ (static_cast<std::uint64_t>(tier) << 32));
    for (std::uint64_t x : h) key = mix_bits(key ^ x);
    return key;
  };
  const auto cancelled = [cancel] { return cancel && cancel->load(std::memory_order_relaxed); };
  while (score.structural > 0 && info.trials < options.max_trials && !cancelled()) {
    const std::vector<std::vector<int>> sites = structural_sites(state, options.max_site_triangles);
    const SiteTier chosen =
        next_site_tier(static_cast<int>(sites.size()), info.kept_total(), [&](int i, int tier) {
          const auto it = exhausted.find(tier_key(sites[i], tier));
          return it == exhausted.end() ? -1 : it->second;
        });
    if (chosen.site < 0) break;
    const std::vector<int>& site = sites[chosen.site];
    bool kept = false;
    const EditOptions edit = repair_edit_options(state.surface, repair, input);
    for (const Candidate& c : candidates(state.surface, site, chosen.tier)) {
      if (info.trials >= options.max_trials || cancelled()) break;
      SurfaceEditor editor(state.surface, state.features, edit);
      const bool done = c.edit == Edit::kCollapse ? editor.collapse(c.a, c.b)
                        : c.edit == Edit::kFlip   ? editor.flip(c.a, c.b)
                                                  : editor.split(c.a, c.b);
      if (!done) continue;
      std::vector<int> vertex_map;
      PolishState next;
      next.features = state.features;
      next.surface = editor.result(&next.features, &vertex_map);
      int fa = -1, fb = -1;
      if (find_self_intersection(next.surface,
                                 triangles_made(state.surface, next.surface, vertex_map), &fa, &fb))
        continue;
      if (progress && options.progress_every > 0 && info.trials > 0 &&
          info.trials % options.progress_every == 0)
        progress(info, score.structural);
      ++info.trials;
      SurfaceMesh mapped = apply_forward(phi, next.surface);
      // As in a round: the tets redone only around the edit, the topology on
      // the other core meanwhile, and the distance, which needs only the
      // peeled surface, on the other core while this one sorts and flips. Its
      // value does not depend on the surfaces measured before (RoundDistance),
      // so measuring every trial gives the verdicts of measuring only the
      // better ones. It is joined before `next` goes, and before the next
      // trial forks TetGen's child.
      RoundSortingOptions step;
      step.previous = &state.tets;
      step.vertex_map = &vertex_map;
      step.whole_when_local_fails = false;
      step.peel = &edit;
      step.flat_angle_degrees = sorting_options.flat_angle_degrees;
      if (repair.tet_flips) step.flips = &repair.flips;
      step.flip_memo = &memo;
      step.distance = distance;
      std::optional<DistanceBeside> distance_to_input;
      RoundSorting sorted = tetrahedralize_and_sort(next.surface, mapped, delaunay, sorting_options,
                                                    step, distance_to_input);
      info.step_seconds["tetrahedralize"] += sorted.tetrahedralize_seconds;
      info.tetgen_time_outs += sorted.tetgen_time_outs;
      if (!sorted.status.ok()) continue;
      if (!sorted.peeled_vertex_map.empty())
        next.features = renumbered_edge_keys(next.features, sorted.peeled_vertex_map);
      next.tets = std::move(sorted.tets);
      next.sorting = std::move(sorted.sorting);
      info.step_seconds["peel"] += sorted.peel_seconds;
      info.step_seconds["sort"] += sorted.sort_seconds;
      info.step_seconds["tet_flips"] += sorted.flip_seconds;
      const auto join_distance = [&] {
        if (!distance_to_input->started()) return 0.0;
        const auto w0 = StepClock::now();
        const DistanceBeside::Measured measured = distance_to_input->get();
        info.step_seconds["distance"] += seconds_between(w0, StepClock::now());
        info.overlapped_step_seconds["distance"] += measured.seconds;
        return measured.value;
      };
      const DegeneracyScore s = degeneracy_score(next.sorting);
      const PatchAreaShares sh = patch_area_shares(next.surface, next.sorting);
      const double d = join_distance();
      if (s.structural >= score.structural) continue;
      if (sh.paired < shares.paired - options.max_share_change ||
          sh.largest > shares.largest + options.max_share_change)
        continue;
      if (distance && d > distance_limit) {
        ++info.over_budget;
        continue;
      }
      state = std::move(next);
      score = s;
      shares = sh;
      info.distance = distance ? d : -1;
      ++info.kept[edit_name(c.edit)];
      kept = true;
      break;
    }
    if (!kept && info.trials < options.max_trials)
      exhausted[tier_key(site, chosen.tier)] = info.kept_total();
  }
  return info;
}

}  // namespace hexsort
