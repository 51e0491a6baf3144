#include "repair.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <future>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <unordered_map>

#include "feature_edges.h"
#include "geometry.h"
#include "local_retet.h"
#include "repair_polish.h"
#include "repair_round.h"
#include "surface.h"
#include "surface_edit.h"

namespace hexsort {
namespace {

double bbox_diagonal(const SurfaceMesh& m) {
  Vec3 lo, hi;
  lo.fill(std::numeric_limits<double>::infinity());
  hi.fill(-std::numeric_limits<double>::infinity());
  for (const Vec3& p : m.vertices)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], p[k]);
      hi[k] = std::max(hi[k], p[k]);
    }
  return std::sqrt(dot(sub(hi, lo), sub(hi, lo)));
}

double length2(const SurfaceMesh& m, int a, int b) {
  Vec3 d = sub(m.vertices[a], m.vertices[b]);
  return dot(d, d);
}

// How far from the input an edit may put the points it checks (absolute).
double input_limit(const RepairOptions& options, const SurfaceDistance& input) {
  return options.edit_budget_share * options.distance_budget_relative * input.diagonal();
}

// Tries the collapse of edge (a, b) in both directions, the vertex with fewer
// feature edges going first.
bool collapse_edge(SurfaceEditor& editor, int a, int b) {
  return editor.collapse(a, b) || editor.collapse(b, a);
}

// `edges` by length, shortest first (longest first when asked), ties by index.
std::vector<std::pair<int, int>> by_length(const SurfaceMesh& m,
                                           std::vector<std::pair<int, int>> edges,
                                           bool longest_first) {
  std::sort(edges.begin(), edges.end(), [&](const auto& e, const auto& f) {
    double le = length2(m, e.first, e.second), lf = length2(m, f.first, f.second);
    if (le != lf) return longest_first ? le > lf : le < lf;
    return e < f;
  });
  return edges;
}

// Tries to collapse the edges in order of increasing length.
bool collapse_shortest(SurfaceEditor& editor, const SurfaceMesh& m,
                       std::vector<std::pair<int, int>> edges) {
  for (const auto& [a, b] : by_length(m, std::move(edges), false))
    if (collapse_edge(editor, a, b)) return true;
  return false;
}

// A round the loop may hand on, with what it was ranked by (sort_with_repairs).
struct KeptRound {
  int round = -1;
  DegeneracyScore score{std::numeric_limits<int>::max(), std::numeric_limits<int>::max()};
  bool within = false;  // within the distance budget
  double distance = std::numeric_limits<double>::infinity();
  PatchAreaShares shares;
  PolishState state;                   // surface, tets, sorting, feature edges
  std::map<std::string, int> repairs;  // the edits that led to it
  std::map<std::string, int> refusals;
};

// The note on single edits `on`: what they kept of how many, and what is left.
std::string polish_tally(const std::string& on, const PolishInfo& so_far, int left, bool done) {
  return on + ": " + std::to_string(so_far.kept_total()) + " of " + std::to_string(so_far.trials) +
         (done ? " kept, " : " kept so far, ") + std::to_string(left) + " left";
}

// Whether a round ranks above `kept` by its counts alone: within the budget a
// lower score, else (while none is within) a smaller distance.
bool ranks_above(const KeptRound* kept, const DegeneracyScore& score, bool within,
                 double distance) {
  if (!kept) return true;
  return within ? !kept->within || score < kept->score : !kept->within && distance < kept->distance;
}

// Whether `now` keeps the structure of `before`: the paired share of the area
// falls, and the largest patch's share grows, by at most `max_change`.
bool keeps_structure(const PatchAreaShares& now, const PatchAreaShares& before, double max_change) {
  return now.paired >= before.paired - max_change && now.largest <= before.largest + max_change;
}

// "12.3%"
std::string percent_text(double share) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f%%", 100 * share);
  return text;
}

// "0.129%": a distance over the diagonal, as the command line prints it.
std::string distance_text(double share) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3f%%", 100 * share);
  return text;
}

// Tries to split the edges in order of decreasing length.
bool split_longest(SurfaceEditor& editor, const SurfaceMesh& m,
                   std::vector<std::pair<int, int>> edges) {
  for (const auto& [a, b] : by_length(m, std::move(edges), true))
    if (editor.split(a, b)) return true;
  return false;
}

}  // namespace

std::string stopping_the_method(int n) {
  return std::to_string(n) +
         (n == 1 ? " degeneracy that stops the method" : " degeneracies that stop the method");
}

EditOptions repair_edit_options(const SurfaceMesh& surface, const RepairOptions& options,
                                const SurfaceDistance* input) {
  EditOptions edit;
  edit.tolerance = options.tolerance_relative * bbox_diagonal(surface);
  if (input && options.distance_budget_relative > 0) {
    edit.input = input;
    edit.input_limit = input_limit(options, *input);
  }
  return edit;
}

std::vector<char> paired_rail_vertices(const SurfaceMesh& surface, const Sorting& s) {
  std::vector<char> held(surface.vertices.size(), 0);
  for (const Patch& patch : s.patches)
    if (patch.pair >= 0)
      for (int r : patch.rails)
        for (int v : s.rails[r].vertices) held[v] = 1;
  return held;
}

std::vector<int> triangles_made(const SurfaceMesh& before, const SurfaceMesh& after,
                                const std::vector<int>& vertex_map) {
  std::vector<int> old_of(after.vertices.size(), -1);
  for (std::size_t v = 0; v < vertex_map.size(); ++v)
    if (vertex_map[v] >= 0) old_of[vertex_map[v]] = static_cast<int>(v);
  const TriangleIndex kept_before(before.triangles, before.vertices.size());
  std::vector<int> made;
  for (std::size_t f = 0; f < after.triangles.size(); ++f) {
    Tri old = after.triangles[f];
    bool kept = true;
    for (int& w : old) {
      w = old_of[w];
      kept &= w >= 0;
    }
    if (!kept || !kept_before.contains(face_key(old))) made.push_back(static_cast<int>(f));
  }
  return made;
}

SurfaceMesh plan_without_self_intersections(
    const SurfaceMesh& surface, const TetMesh& tets, const Sorting& sorting,
    std::unordered_set<std::uint64_t>& features, const RepairOptions& options,
    std::map<std::string, int>& applied, const SurfaceDistance* input,
    std::map<std::string, int>* refusals, std::vector<int>& vertex_map, int* replans,
    const std::vector<char>* held) {
  const std::unordered_set<std::uint64_t> features_before = features;
  std::vector<char> frozen = held ? *held : std::vector<char>(surface.vertices.size(), 0);
  const FlatGraph ring = vertex_successors(surface);
  for (int attempt = 0;; ++attempt) {
    applied.clear();
    features = features_before;
    SurfaceMesh next = plan_and_apply_repairs(surface, tets, sorting, features, options, applied,
                                              input, refusals, &vertex_map, &frozen);
    std::vector<int> old_of(next.vertices.size(), -1);
    for (std::size_t v = 0; v < vertex_map.size(); ++v)
      if (vertex_map[v] >= 0) old_of[vertex_map[v]] = static_cast<int>(v);
    // Only the triangles the edits made can meet another one.
    const std::vector<int> made = triangles_made(surface, next, vertex_map);
    int fa = -1, fb = -1;
    if (attempt >= options.max_replans || !find_self_intersection(next, made, &fa, &fb))
      return next;
    // Freeze the old vertices of the two triangles and their neighbours (a
    // split's new vertex has none: its triangle's old vertices stand for it).
    bool froze = false;
    for (int f : {fa, fb})
      for (int w : next.triangles[f]) {
        const int v = old_of[w];
        if (v < 0) continue;
        froze |= !frozen[v];
        frozen[v] = 1;
        for (int u : ring[v]) froze |= !frozen[u], frozen[u] = 1;
      }
    if (!froze) return next;  // nothing more to hold back: TetGen will say
    if (replans) ++*replans;
  }
}

std::vector<std::pair<int, int>> fused_rail_edges(const Sorting& s) {
  std::vector<std::pair<int, int>> out;
  for (const auto& [rr, edges] : shared_rail_edges(s.rails))
    if (fused_stretch(static_cast<int>(edges.size()), s.rails[rr.first], s.rails[rr.second]))
      out.insert(out.end(), edges.begin(), edges.end());
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::vector<std::pair<int, int>> tet64_corners_beside_concave_nodes(const SurfaceMesh& surface,
                                                                    const TetMesh& tets,
                                                                    const Sorting& s,
                                                                    double feature_angle_degrees) {
  const std::size_t nv = surface.vertices.size();
  // On a concave feature edge, asked of the corners and their rings only
  // (-1: not asked yet): all the surface's feature edges cost far more.
  const FlatGraph around = vertex_triangles(surface);
  std::vector<signed char> concave_memo(nv, -1);
  const auto concave = [&](int v) {
    if (concave_memo[v] < 0)
      concave_memo[v] = on_concave_feature_edge(surface, around, v, feature_angle_degrees);
    return concave_memo[v] == 1;
  };
  std::vector<std::pair<int, int>> out;
  std::vector<char> seen(nv, 0);
  for (std::size_t t = 0; t < tets.tets.size() && t < s.labels.size(); ++t) {
    if (s.labels[t] != kLabel64) continue;
    for (int v : tets.tets[t]) {
      if (v < 0 || static_cast<std::size_t>(v) >= nv || seen[v] || concave(v)) continue;
      seen[v] = 1;
      int best = -1;
      double best_d = std::numeric_limits<double>::infinity();
      for (int f : around[v]) {  // its ring: the vertex after it in each triangle
        const Tri& tri = surface.triangles[f];
        const int w = tri[tri[0] == v ? 1 : tri[1] == v ? 2 : 0];
        if (!concave(w)) continue;
        double d = length2(surface, v, w);
        if (d < best_d || (d == best_d && w < best)) best = w, best_d = d;
      }
      if (best >= 0) out.push_back({v, best});
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::pair<int, int>> kissing_rail_edges(const SurfaceMesh& surface, const TetMesh& tets,
                                                    const Sorting& s) {
  const std::size_t nv = surface.vertices.size();
  const std::vector<char> corner = prism_end_vertices(tets, s.labels, nv);
  std::vector<std::vector<int>> prisms_at(nv);
  std::vector<std::vector<std::pair<int, int>>> rail_edges_at(nv);
  for (const Rail& rail : s.rails)
    for (const auto& e : rail_edges(rail)) {
      if (e.first < 0 || static_cast<std::size_t>(e.second) >= nv) continue;
      for (int x : {e.first, e.second}) {
        prisms_at[x].push_back(rail.prism);
        rail_edges_at[x].push_back(e);
      }
    }
  std::vector<char> on_captive(nv, 0);
  for (const Patch& patch : s.patches)
    if (patch.kind == PatchKind::kCaptive)
      for (int f : patch.triangles)
        for (int v : surface.triangles[f]) on_captive[v] = 1;
  std::vector<std::pair<int, int>> out;
  for (std::size_t v = 0; v < nv; ++v) {
    if (!on_captive[v] || corner[v]) continue;
    auto& p = prisms_at[v];
    std::sort(p.begin(), p.end());
    if (std::unique(p.begin(), p.end()) - p.begin() < 2) continue;
    for (const auto& e : rail_edges_at[v]) out.push_back(e);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

namespace {

// Gaps between loose rail ends: from each end, the nearest end of another
// prism (breadth first over surface edges, ties to the lower index), then
// the shortest gaps first, each end in one gap only, so that a rail's far
// end is not a second gap of its near one.
class GapSearch {
 public:
  explicit GapSearch(const SurfaceMesh& surface)
      : ring_(vertex_successors(surface)),
        hops_(surface.vertices.size(), -1),
        parent_(surface.vertices.size(), -1) {
    for (std::size_t v = 0; v < ring_.size(); ++v)
      std::sort(ring_.items.begin() + ring_.start[v], ring_.items.begin() + ring_.start[v + 1]);
  }

  // `end_prism[v]`: the prism of loose end v, else -1. A path steps onto a
  // vertex that is `passable` or a loose end, and goes on only from a
  // passable one. Appends to `gaps` the paths (end, …, end) of at most
  // `max_hops` edges whose ends are not `taken` yet, and takes them.
  void match(const std::vector<int>& loose, const std::vector<int>& end_prism,
             const std::vector<char>& passable, int max_hops, std::set<int>& taken,
             std::vector<std::vector<int>>& gaps) {
    std::vector<std::vector<int>> found_paths;
    for (int u : loose) {
      std::vector<int> visited{u}, frontier{u};
      hops_[u] = 0;
      int found = -1;
      for (int h = 1; h <= max_hops && found < 0 && !frontier.empty(); ++h) {
        std::vector<int> next;
        for (int x : frontier)
          for (int y : ring_[x]) {
            if (hops_[y] >= 0 || (!passable[y] && end_prism[y] < 0)) continue;
            hops_[y] = h;
            parent_[y] = x;
            visited.push_back(y);
            if (passable[y]) next.push_back(y);
            if (end_prism[y] >= 0 && end_prism[y] != end_prism[u] && (found < 0 || y < found))
              found = y;
          }
        frontier = std::move(next);
      }
      if (found >= 0) {
        std::vector<int> path;
        for (int x = found; x != u; x = parent_[x]) path.push_back(x);
        path.push_back(u);
        std::reverse(path.begin(), path.end());
        found_paths.push_back(std::move(path));
      }
      for (int x : visited) hops_[x] = parent_[x] = -1;
    }
    std::sort(found_paths.begin(), found_paths.end(), [](const auto& a, const auto& b) {
      return a.size() != b.size() ? a.size() < b.size() : a < b;
    });
    for (auto& path : found_paths) {
      const int u = path.front(), v = path.back();
      if (taken.count(u) || taken.count(v)) continue;
      taken.insert(u);
      taken.insert(v);
      gaps.push_back(std::move(path));
    }
  }

 private:
  FlatGraph ring_;  // sorted
  std::vector<int> hops_, parent_;
};

}  // namespace

std::vector<std::vector<int>> rail_end_gaps(const SurfaceMesh& surface, const Sorting& s,
                                            int max_hops) {
  const std::size_t nv = surface.vertices.size();
  // Per vertex: the prism of its rails, -2 when rails of several prisms pass.
  std::vector<int> rail_prism(nv, -1);
  for (const Rail& rail : s.rails)
    for (int v : rail.vertices)
      if (v >= 0 && static_cast<std::size_t>(v) < nv)
        rail_prism[v] = rail_prism[v] == -1 || rail_prism[v] == rail.prism ? rail.prism : -2;
  std::vector<int> end_prism(nv, -1), loose;
  for (const Rail& rail : s.rails) {
    if (rail.closed || rail.vertices.empty()) continue;
    for (int v : {rail.vertices.front(), rail.vertices.back()})
      if (v >= 0 && static_cast<std::size_t>(v) < nv && rail_prism[v] >= 0) {
        end_prism[v] = rail.prism;
        loose.push_back(v);
      }
  }
  std::sort(loose.begin(), loose.end());
  loose.erase(std::unique(loose.begin(), loose.end()), loose.end());
  std::vector<char> off_rails(nv, 0);
  for (std::size_t v = 0; v < nv; ++v) off_rails[v] = rail_prism[v] == -1;
  std::set<int> taken;
  std::vector<std::vector<int>> gaps;
  GapSearch(surface).match(loose, end_prism, off_rails, max_hops, taken, gaps);
  return gaps;
}

std::vector<std::vector<int>> captive_patch_rail_gaps(const SurfaceMesh& surface,
                                                      const TetMesh& tets, const Sorting& s,
                                                      int max_hops) {
  const std::size_t nv = surface.vertices.size();
  const int np = static_cast<int>(s.patches.size());
  // A vertex inside one patch (on no rail) belongs to it; -2 on a rail.
  const std::vector<int> vertex_patch = vertex_patches(surface, s);
  // The patch each captive patch faces: where the apexes of its 33-tets lie.
  std::unordered_map<FaceKey, int, FaceKeyHash> face_patch;
  for (std::size_t f = 0; f < surface.triangles.size() && f < s.triangle_patch.size(); ++f)
    if (s.patches[s.triangle_patch[f]].kind == PatchKind::kCaptive)
      face_patch.emplace(face_key(surface.triangles[f]), s.triangle_patch[f]);
  std::map<int, std::map<int, int>> apexes;  // captive patch → facing patch → 33-tets
  // A vertex inside a patch that is not captive tells that the face on it is
  // no captive triangle, without a lookup (most 33-tets are such).
  const auto in_sound_patch = [&](int v) {
    return v >= 0 && static_cast<std::size_t>(v) < nv && vertex_patch[v] >= 0 &&
           s.patches[vertex_patch[v]].kind != PatchKind::kCaptive;
  };
  for (std::size_t t = 0; t < tets.tets.size() && t < s.labels.size(); ++t) {
    if (s.labels[t] != kLabel33) continue;
    for (int i = 0; i < 4; ++i) {
      if (tets.neighbours[t][i] >= 0) continue;
      const Tri face = tet_face(tets.tets[t], i);
      if (in_sound_patch(face[0]) || in_sound_patch(face[1]) || in_sound_patch(face[2])) continue;
      auto it = face_patch.find(face_key(face));
      const int apex = tets.tets[t][i];
      if (it != face_patch.end() && apex >= 0 && static_cast<std::size_t>(apex) < nv &&
          vertex_patch[apex] >= 0 && vertex_patch[apex] != it->second)
        ++apexes[it->second][vertex_patch[apex]];
    }
  }
  std::vector<std::vector<int>> gaps;
  std::set<int> taken;  // rail ends already in a gap
  std::vector<int> end_prism(nv, -1);
  std::vector<char> on_facing(nv, 0);
  std::optional<GapSearch> gap_search;  // built at the first loose end
  for (const auto& [captive, facing_counts] : apexes) {
    // The facing patch holds most of the apexes.
    int facing = -1, best = 0, total = 0;
    for (const auto& [p, n] : facing_counts) {
      total += n;
      if (n > best) facing = p, best = n;
    }
    if (facing < 0 || facing >= np || 2 * best <= total) continue;
    std::fill(on_facing.begin(), on_facing.end(), 0);
    for (int f : s.patches[facing].triangles)
      for (int v : surface.triangles[f]) on_facing[v] = 1;
    // The open rails of the captive patch's prisms that reach the facing
    // patch: the far side of the pair, which the gaps between their ends
    // leave unclosed.
    const Patch& patch = s.patches[captive];
    std::vector<std::pair<int, int>> ends;   // (vertex, prism)
    std::map<int, std::set<int>> prisms_on;  // vertex → prisms with a far-side rail on it
    for (int q : patch.prisms)
      for (int r : s.primary_prisms[q].rails) {
        const Rail& rail = s.rails[r];
        if (rail.closed || rail.vertices.empty() ||
            std::count(patch.rails.begin(), patch.rails.end(), r))
          continue;
        bool reaches = false, inside = true;
        for (int v : rail.vertices) {
          inside &= v >= 0 && static_cast<std::size_t>(v) < nv;
          reaches |= inside && on_facing[v] != 0;
        }
        if (!reaches || !inside) continue;
        for (int v : rail.vertices) prisms_on[v].insert(q);
        ends.push_back({rail.vertices.front(), q});
        ends.push_back({rail.vertices.back(), q});
      }
    std::vector<int> loose;  // ends on no far-side rail of another prism
    for (const auto& [v, q] : ends)
      if (prisms_on[v].size() == 1 && on_facing[v]) {
        loose.push_back(v);
        end_prism[v] = q;
      }
    std::sort(loose.begin(), loose.end());
    loose.erase(std::unique(loose.begin(), loose.end()), loose.end());
    if (!loose.empty()) {
      if (!gap_search) gap_search.emplace(surface);
      gap_search->match(loose, end_prism, on_facing, max_hops, taken, gaps);
    }
    for (int v : loose) end_prism[v] = -1;
  }
  return gaps;
}

std::vector<std::pair<int, int>> convex_feature_edges_without_12_tet(const SurfaceMesh& surface,
                                                                     const TetMesh& tets,
                                                                     const Sorting& sorting,
                                                                     double feature_angle_degrees) {
  const FeatureEdges features = find_feature_edges(surface, feature_angle_degrees);
  std::unordered_map<std::uint64_t, std::size_t> convex;  // edge key → index
  for (std::size_t i = 0; i < features.edges.size(); ++i)
    if (features.convex[i]) convex.emplace(edge_key(features.edges[i][0], features.edges[i][1]), i);
  std::vector<int> on(features.edges.size(), 0), tet(features.edges.size(), -1);
  for (std::size_t t = 0; t < tets.tets.size(); ++t)
    for (const auto& le : kTetEdges) {
      auto it = convex.find(edge_key(tets.tets[t][le[0]], tets.tets[t][le[1]]));
      if (it == convex.end()) continue;
      ++on[it->second];
      tet[it->second] = static_cast<int>(t);
    }
  std::vector<std::pair<int, int>> out;
  for (const auto& [key, i] : convex)
    if (on[i] != 1 || sorting.labels[tet[i]] != kLabel12)
      out.push_back({features.edges[i][0], features.edges[i][1]});
  std::sort(out.begin(), out.end());
  return out;
}

void count_informative_degeneracies(const SurfaceMesh& surface, const TetMesh& tets,
                                    Sorting& sorting, double feature_angle_degrees) {
  sorting.degeneracies["convex_feature_edges_without_12_tet"] = static_cast<int>(
      convex_feature_edges_without_12_tet(surface, tets, sorting, feature_angle_degrees).size());
  sorting.degeneracies["rail_end_gaps"] = static_cast<int>(rail_end_gaps(surface, sorting).size());
}

int repairable_degeneracies(const Sorting& s) {
  static const char* kNames[] = {"prisms_under_3_tets",
                                 "patches_under_3_faces",
                                 "captive_patches",
                                 "flat_12_tets",
                                 "flat_01_tets",
                                 "folded_rails",
                                 "rails_with_loose_ends",
                                 "irregular_prisms",
                                 "non_chain_prisms",
                                 "fused_rail_segments",
                                 "ducts_with_unequal_stacks"};
  int n = 0;
  for (const char* name : kNames) {
    auto it = s.degeneracies.find(name);
    if (it != s.degeneracies.end()) n += it->second;
  }
  return n;
}

DegeneracyScore degeneracy_score(const Sorting& s) {
  DegeneracyScore score;
  for (const char* name : kStructuralDegeneracies) {
    auto it = s.degeneracies.find(name);
    if (it != s.degeneracies.end()) score.structural += it->second;
  }
  score.repairable = repairable_degeneracies(s);
  return score;
}

std::unordered_set<std::uint64_t> dihedral_feature_edges(const SurfaceMesh& m, double angle) {
  std::unordered_set<std::uint64_t> out;
  for (const auto& e : find_feature_edges(m, angle).edges) out.insert(edge_key(e[0], e[1]));
  return out;
}

SurfaceMesh plan_and_apply_repairs(const SurfaceMesh& surface, const TetMesh& tets,
                                   const Sorting& s, std::unordered_set<std::uint64_t>& features,
                                   const RepairOptions& options,
                                   std::map<std::string, int>& applied,
                                   const SurfaceDistance* input,
                                   std::map<std::string, int>* refusals,
                                   std::vector<int>* vertex_map, const std::vector<char>* frozen) {
  // The detectors read only `surface`, `tets` and `s`, never the editor: they
  // run on another thread while the editor is made and the flat tets flipped.
  struct Found {
    SurfaceEdgeIndex surface_edges;
    std::vector<std::pair<int, int>> corners, kissing, fused;
    std::vector<std::vector<int>> gaps;
  };
  prefork_tetgen();  // TetGen's spawner forked before the thread starts
  std::future<Found> finding = std::async(std::launch::async, [&] {
    Found f;
    f.surface_edges = SurfaceEdgeIndex(surface.triangles, surface.vertices.size());
    f.corners = tet64_corners_beside_concave_nodes(surface, tets, s, options.feature_angle_degrees);
    f.kissing = kissing_rail_edges(surface, tets, s);
    if (options.close_captive_gaps) f.gaps = captive_patch_rail_gaps(surface, tets, s);
    f.fused = fused_rail_edges(s);
    return f;
  });
  SurfaceEditor editor(surface, features, repair_edit_options(surface, options, input));
  if (frozen)
    for (std::size_t v = 0; v < frozen->size(); ++v)
      if ((*frozen)[v]) editor.lock(static_cast<int>(v));
  std::optional<Found> found;  // joined after the flips
  // The surface edges of a prism's tets.
  auto exposed_edges = [&](const PrimaryPrism& prism) {
    const SurfaceEdgeIndex& surface_edges = found->surface_edges;
    std::vector<std::pair<int, int>> e;
    for (int t : prism.tets)
      for (const auto& le : kTetEdges) {
        int a = tets.tets[t][le[0]], b = tets.tets[t][le[1]];
        if (surface_edges.find(a, b) >= 0) e.push_back({a, b});
      }
    return e;
  };
  auto surface_faces = [&](int t) {
    std::vector<Tri> f;
    for (int i = 0; i < 4; ++i)
      if (tets.neighbours[t][i] < 0) f.push_back(tet_face(tets.tets[t], i));
    return f;
  };
  auto flat = [&](const std::vector<Tri>& faces) {
    for (std::size_t i = 0; i < faces.size(); ++i)
      for (std::size_t j = i + 1; j < faces.size(); ++j) {
        const Tri &a = faces[i], &b = faces[j];
        Vec3 na = cross(sub(tets.vertices[a[1]], tets.vertices[a[0]]),
                        sub(tets.vertices[a[2]], tets.vertices[a[0]]));
        Vec3 nb = cross(sub(tets.vertices[b[1]], tets.vertices[b[0]]),
                        sub(tets.vertices[b[2]], tets.vertices[b[0]]));
        if (normal_turn_degrees(na, nb) > options.feature_angle_degrees) return false;
      }
    return faces.size() >= 2;
  };
  auto count = [&](const char* name, bool done) {
    if (done) ++applied[name];
  };

  // 4.2.1: flat 12-tets peel off by flipping their shared surface edge; flat
  // 01-tets by removing their apex.
  for (std::size_t t = 0; t < tets.tets.size(); ++t) {
    int label = s.labels[t];
    if (label != kLabel12 && label != kLabel01) continue;
    std::vector<Tri> faces = surface_faces(static_cast<int>(t));
    if (!flat(faces)) continue;
    if (label == kLabel12) {
      // The edge the two surface faces share.
      int a = -1, b = -1;
      for (int u : faces[0])
        for (int v : faces[1])
          if (u == v) (a < 0 ? a : b) = u;
      if (a >= 0 && b >= 0) count("flip_flat_12_tets", editor.flip(a, b));
    } else {
      int apex = -1;
      for (int u : faces[0])
        if (std::count(faces[1].begin(), faces[1].end(), u) &&
            std::count(faces[2].begin(), faces[2].end(), u))
          apex = u;
      if (apex < 0) continue;
      std::vector<std::pair<int, int>> e;
      for (int v : tets.tets[t])
        if (v != apex) e.push_back({apex, v});
      count("collapse_flat_01_tets", collapse_shortest(editor, surface, e));
    }
  }
  found.emplace(finding.get());
  // 4.2.8: a 64-tet corner one edge away from a concave feature vertex (and
  // on none itself) moves onto the closest such vertex: block corners belong
  // in the part's valleys, and a corner beside one leaves a sliver of a rail.
  for (const auto& [v, w] : found->corners)
    count("collapse_64_corners_to_concave_nodes", editor.collapse(v, w));
  // 4.2.5: folding rails (a rail running a → b → a) collapse the fold.
  for (const Rail& rail : s.rails) {
    const auto& v = rail.vertices;
    for (std::size_t i = 0; i + 2 < v.size(); ++i)
      if (v[i] == v[i + 2]) count("collapse_folded_rails", editor.collapse(v[i + 1], v[i]));
  }
  // 4.2.7: tiny prisms (fewer than 3 tets) collapse their shortest exposed
  // edge, or else (when asked) split their longest.
  for (const PrimaryPrism& prism : s.primary_prisms) {
    if (prism.tets.size() >= 3) continue;
    const auto edges = exposed_edges(prism);
    if (collapse_shortest(editor, surface, edges)) {
      count("collapse_tiny_prisms", true);
      continue;
    }
    // No collapse passes the checks, which on a curved blend is the rule: a
    // collapse there moves the surface by the blend's sagitta. A split of the
    // longest exposed edge moves it by far less, and changes which points
    // the next tetrahedralization has to choose among.
    if (options.split_tiny_prisms)
      count("split_tiny_prisms", split_longest(editor, surface, edges));
  }
  // 4.2.6: captive faces between rails (patches of one or two faces)
  // collapse their shortest edge.
  auto patch_edges = [&](const Patch& patch) {
    std::vector<std::pair<int, int>> e;
    for (int f : patch.triangles) {
      const Tri& t = surface.triangles[f];
      for (int k = 0; k < 3; ++k)
        if (t[k] < t[(k + 1) % 3])
          e.push_back({t[k], t[(k + 1) % 3]});
        else
          e.push_back({t[(k + 1) % 3], t[k]});
    }
    std::sort(e.begin(), e.end());
    e.erase(std::unique(e.begin(), e.end()), e.end());
    return e;
  };
  for (const Patch& patch : s.patches) {
    if (patch.triangles.size() > 2) continue;
    count("collapse_captive_faces", collapse_shortest(editor, surface, patch_edges(patch)));
  }
  // 4.2.12, touching rails: two prisms' rails that meet at one vertex pinch the
  // patch between them in two, and one half is left captive (the bracket's hole
  // prism on its foot's bottom). The rail edges at that vertex split.
  for (const auto& [a, b] : found->kissing) count("split_kissing_rails", editor.split(a, b));
  // 4.2.11: the far side of a captive patch closes where its prisms' rails
  // end one or a few edges apart: the inner vertices of the gap collapse
  // along it (one per gap and round: the editor locks what it touched), and
  // a gap of one edge collapses that edge.
  auto close_gap = [&](const std::vector<int>& gap) {
    bool done = false;
    for (std::size_t i = 1; i + 1 < gap.size() && !done; ++i)
      done = editor.collapse(gap[i], gap[i - 1]) || editor.collapse(gap[i], gap[i + 1]);
    const std::size_t n = gap.size();
    if (!done && n >= 2)
      done = editor.collapse(gap[0], gap[1]) || editor.collapse(gap[n - 1], gap[n - 2]);
    return done;
  };
  for (const std::vector<int>& gap : found->gaps)
    count("collapse_captive_patch_gaps", close_gap(gap));
  // 4.2.11 and 4.2.12: a larger captive patch lies between rails of two
  // prisms that the surface is too coarse to hold apart (they interleave, one
  // side of the pair is missing): splitting its edges, longest first, gives
  // the next tetrahedralization room to peel the rails apart.
  auto planar = [&](const Patch& patch) {
    auto normal = [&](int f) {
      const Tri& t = surface.triangles[f];
      return cross(sub(surface.vertices[t[1]], surface.vertices[t[0]]),
                   sub(surface.vertices[t[2]], surface.vertices[t[0]]));
    };
    const Vec3 n0 = normal(patch.triangles[0]);
    for (int f : patch.triangles)
      if (normal_turn_degrees(n0, normal(f)) > 1.0) return false;
    return true;
  };
  for (const Patch& patch : s.patches) {
    if (patch.triangles.size() <= 2 || patch.kind != PatchKind::kCaptive) continue;
    // A large captive patch is a missing pair, not a squeezed strip; on a
    // curved face, new midpoints would only add curvature degeneracies.
    if (patch.triangles.size() > 128 || !planar(patch)) continue;
    std::vector<int> region;
    std::vector<double> lengths;
    for (const auto& [a, b] : patch_edges(patch)) {
      region.push_back(a);
      region.push_back(b);
      lengths.push_back(std::sqrt(length2(surface, a, b)));
    }
    std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
    int n = editor.refine(region, 0.45 * lengths[lengths.size() / 2], 2);
    if (n > 0) applied["split_captive_patches"] += n;
  }
  // 4.2.14: the prisms of a duct act as one block, so their stacks must match:
  // each longer one loses a tet by the collapse of its shortest exposed edge.
  for (const Duct& duct : s.ducts) {
    std::size_t fewest = std::numeric_limits<std::size_t>::max();
    for (int p : duct.prisms) fewest = std::min(fewest, s.primary_prisms[p].tets.size());
    for (int p : duct.prisms) {
      if (s.primary_prisms[p].tets.size() <= fewest) continue;
      count("collapse_duct_stacks",
            collapse_shortest(editor, surface, exposed_edges(s.primary_prisms[p])));
    }
  }
  // 4.2.12: rails of two prisms fused over a short stretch split it.
  for (const auto& [a, b] : found->fused) count("split_fused_rails", editor.split(a, b));
  if (refusals) *refusals = editor.collapse_refusals();
  return editor.result(&features, vertex_map);
}

DistanceBeside::DistanceBeside(RoundDistance* distance, const SurfaceMesh& surface) {
  if (!distance) return;
  prefork_tetgen();  // TetGen's spawner forked before the thread starts
  measured_ = std::async(std::launch::async, [distance, &surface] {
    const auto start = StepClock::now();
    Measured m;
    m.value = distance->relative_distance(surface);
    m.seconds = seconds_between(start, StepClock::now());
    return m;
  });
}

DistanceBeside::Measured DistanceBeside::get() {
  return measured_.valid() ? measured_.get() : Measured{};
}

std::future<SurfaceTopology> topology_ahead(const SurfaceMesh& mapped) {
  prefork_tetgen();  // TetGen's spawner forked before the thread starts, as for the distances
  return std::async(std::launch::async,
                    [&mapped] { return SurfaceTopology(mapped, mapped.vertices.size()); });
}

const SurfaceTopology& topology_after_peel(std::optional<SurfaceTopology>& topology, int peeled,
                                           const SurfaceMesh& mapped, const TetMesh& tets) {
  // Vertices past the surface's have no edge, so a topology counting only
  // the surface's serves a tet mesh with no Steiner point. A new one is built
  // on two threads: the caller waits for it.
  if (!topology || peeled > 0 || tets.vertices.size() != mapped.vertices.size())
    topology.emplace(mapped, tets.vertices.size(), true);
  return *topology;
}

int peel_flat_tets(TetMesh& m, SurfaceMesh& surface, SurfaceMesh& mapped, double flat_angle,
                   double tolerance, const SurfaceDistance* input, double input_limit,
                   const SurfaceTopology* boundary_topology, std::vector<int>* surface_vertex_map) {
  if (surface_vertex_map) surface_vertex_map->clear();
  const std::size_t nt = m.tets.size();
  std::vector<char> removed(nt, 0);
  std::vector<int> tets_at(m.vertices.size(), 0);
  for (const Tet& t : m.tets)
    for (int v : t) ++tets_at[v];
  // Boundary faces on each edge: the boundary's own edges in a flat index,
  // the few inner edges a peel exposes in a map. With the boundary's topology
  // given, its edges' faces are counted already.
  std::size_t boundary_faces = 0;
  for (std::size_t t = 0; t < nt; ++t)
    for (int i = 0; i < 4; ++i) boundary_faces += m.neighbours[t][i] < 0;
  const bool given = boundary_topology && boundary_topology->triangle_area.size() == boundary_faces;
  std::optional<SurfaceEdgeIndex> own_edges;
  std::vector<Tri> boundary;
  if (!given) {
    boundary.reserve(boundary_faces);
    for (std::size_t t = 0; t < nt; ++t)
      for (int i = 0; i < 4; ++i)
        if (m.neighbours[t][i] < 0) boundary.push_back(tet_face(m.tets[t], i));
    own_edges.emplace(boundary, m.vertices.size());
  }
  const SurfaceEdgeIndex& boundary_edges = given ? boundary_topology->edges : *own_edges;
  std::vector<int> edge_uses(boundary_edges.slots(), 0);
  std::unordered_map<std::uint64_t, int> exposed_edge_uses;
  auto uses = [&](int a, int b) -> int& {
    const int slot = boundary_edges.find(a, b);
    return slot >= 0 ? edge_uses[slot] : exposed_edge_uses[edge_key(a, b)];
  };
  auto on_surface = [&](int a, int b) {
    const int slot = boundary_edges.find(a, b);
    if (slot >= 0) return edge_uses[slot] > 0;
    auto it = exposed_edge_uses.find(edge_key(a, b));
    return it != exposed_edge_uses.end() && it->second > 0;
  };
  auto add_face_edges = [&](const Tri& f, int d) {
    for (int k = 0; k < 3; ++k) uses(f[k], f[(k + 1) % 3]) += d;
  };
  if (given) {
    for (std::size_t e = 0; e < edge_uses.size(); ++e)
      for (int f : boundary_topology->edge_faces[e]) edge_uses[e] += f >= 0;
  } else {
    for (const Tri& f : boundary) add_face_edges(f, 1);
  }
  const double limit = std::cos(flat_angle * M_PI / 180.0);
  auto unit_normal = [&](const Tri& f) {
    Vec3 n =
        cross(sub(m.vertices[f[1]], m.vertices[f[0]]), sub(m.vertices[f[2]], m.vertices[f[0]]));
    double l = std::sqrt(dot(n, n));
    return l > 0 ? scale(n, 1.0 / l) : n;
  };
  // Do the faces tet t would expose stay near the input? Measured in the part
  // frame (`surface`, same numbering): their centroids and the midpoints of
  // their edges that are not surface edges yet (the others are measured already).
  auto exposed_near_input = [&](std::size_t t) {
    if (!input) return true;
    const Tet& q = m.tets[t];
    for (int v : q)
      if (v < 0 || static_cast<std::size_t>(v) >= surface.vertices.size()) return false;
    auto at = [&](int v) { return surface.vertices[static_cast<std::size_t>(v)]; };
    for (int i = 0; i < 4; ++i) {
      if (m.neighbours[t][i] < 0) continue;
      const Tri f = tet_face(q, i);
      const Vec3 c = scale(add(add(at(f[0]), at(f[1])), at(f[2])), 1.0 / 3.0);
      if ((*input)(c) > input_limit) return false;
      for (int k = 0; k < 3; ++k) {
        const int a = f[k], b = f[(k + 1) % 3];
        if (on_surface(a, b)) continue;
        if ((*input)(scale(add(at(a), at(b)), 0.5)) > input_limit) return false;
      }
    }
    return true;
  };
  // Can tet t go? Its surface faces are flat, it is thin, removing it keeps
  // the boundary a closed 2-manifold and near the input.
  auto peelable = [&](std::size_t t) {
    int surface_faces = 0;
    for (int n : m.neighbours[t]) surface_faces += n < 0;
    if (surface_faces < 2 || surface_faces > 3) return false;
    std::array<Vec3, 3> normals;  // of the surface faces (asked of every tet: no allocation)
    int num_normals = 0;
    for (int i = 0; i < 4; ++i)
      if (m.neighbours[t][i] < 0) normals[num_normals++] = unit_normal(tet_face(m.tets[t], i));
    for (int i = 0; i < num_normals; ++i)
      for (int j = i + 1; j < num_normals; ++j)
        if (dot(normals[i], normals[j]) < limit) return false;
    const Tet& q = m.tets[t];
    double volume6 =
        std::abs(orient3d(m.vertices[q[0]], m.vertices[q[1]], m.vertices[q[2]], m.vertices[q[3]]));
    // Height over the largest face: how far the boundary moves.
    double largest = 0;
    for (int i = 0; i < 4; ++i) {
      Tri f = tet_face(q, i);
      Vec3 n =
          cross(sub(m.vertices[f[1]], m.vertices[f[0]]), sub(m.vertices[f[2]], m.vertices[f[0]]));
      largest = std::max(largest, std::sqrt(dot(n, n)));
    }
    if (largest <= 0 || volume6 / largest > tolerance) return false;
    if (surface_faces == 2) {
      // The edge shared by the two internal faces becomes a surface edge: it must not be one.
      int in[2], k = 0;
      for (int i = 0; i < 4; ++i)
        if (m.neighbours[t][i] < 0)
          in[k++] = i;  // surface faces are opposite vertices in[0], in[1]
      // The internal faces are opposite the other two vertices; they share edge (q[in0], q[in1]).
      if (on_surface(q[in[0]], q[in[1]])) return false;
      return exposed_near_input(t);
    }
    // Three surface faces: their common apex must belong to this tet only.
    int apex = -1;
    for (int i = 0; i < 4; ++i)
      if (m.neighbours[t][i] >= 0) apex = q[i];
    return apex >= 0 && tets_at[apex] == 1 && exposed_near_input(t);
  };
  int peeled = 0;
  std::vector<std::size_t> queue;
  for (std::size_t t = 0; t < nt; ++t) queue.push_back(t);
  while (!queue.empty()) {
    std::vector<std::size_t> next;
    for (std::size_t t : queue) {
      if (removed[t] || !peelable(t)) continue;
      removed[t] = 1;
      ++peeled;
      for (int i = 0; i < 4; ++i) {
        Tri f = tet_face(m.tets[t], i);
        int n = m.neighbours[t][i];
        if (n < 0) {
          add_face_edges(f, -1);
          continue;
        }
        for (int& back : m.neighbours[n])
          if (back == static_cast<int>(t)) back = -1;
        add_face_edges(f, 1);  // now a surface face of n
        next.push_back(static_cast<std::size_t>(n));
      }
      for (int v : m.tets[t]) --tets_at[v];
    }
    std::sort(next.begin(), next.end());
    next.erase(std::unique(next.begin(), next.end()), next.end());
    queue = std::move(next);
  }
  if (peeled == 0) return 0;
  // Compact: drop removed tets and vertices no tet uses; rebuild the surfaces.
  std::vector<int> vertex_index(m.vertices.size(), -1);
  int kept_vertices = 0, kept_input = 0;
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    if (tets_at[v] > 0) {
      vertex_index[v] = kept_vertices++;
      if (static_cast<int>(v) < m.input_vertices) ++kept_input;
    }
  // The surface's vertices are the tet mesh's first: their new numbers are
  // their ranks among those kept.
  if (surface_vertex_map && kept_input < m.input_vertices)
    surface_vertex_map->assign(vertex_index.begin(), vertex_index.begin() + m.input_vertices);
  std::vector<int> tet_index(nt, -1);
  TetMesh out;
  out.input_vertices = kept_input;
  out.vertices.reserve(static_cast<std::size_t>(kept_vertices));
  out.tets.reserve(nt - static_cast<std::size_t>(peeled));
  out.neighbours.reserve(nt - static_cast<std::size_t>(peeled));
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    if (vertex_index[v] >= 0) out.vertices.push_back(m.vertices[v]);
  for (std::size_t t = 0; t < nt; ++t)
    if (!removed[t]) {
      tet_index[t] = static_cast<int>(out.tets.size());
      Tet q = m.tets[t];
      for (int& v : q) v = vertex_index[v];
      out.tets.push_back(q);
    }
  for (std::size_t t = 0; t < nt; ++t)
    if (!removed[t]) {
      Tet n = m.neighbours[t];
      for (int& x : n) x = x >= 0 ? tet_index[x] : -1;
      out.neighbours.push_back(n);
    }
  SurfaceMesh part, phi;
  part.vertices.reserve(static_cast<std::size_t>(kept_input));
  phi.vertices.reserve(static_cast<std::size_t>(kept_input));
  part.triangles.reserve(boundary_faces + 2 * static_cast<std::size_t>(peeled));
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    if (vertex_index[v] >= 0 && static_cast<int>(v) < m.input_vertices) {
      part.vertices.push_back(surface.vertices[v]);
      phi.vertices.push_back(mapped.vertices[v]);
    }
  for (std::size_t t = 0; t < out.tets.size(); ++t)
    for (int i = 0; i < 4; ++i)
      if (out.neighbours[t][i] < 0) part.triangles.push_back(tet_face(out.tets[t], i));
  // Surface triangles in a canonical order (by their sorted vertices, then
  // as they are) for determinism: placed by their lowest vertex, then each
  // vertex's few sorted, which is std::sort's order at a fraction of its cost.
  std::vector<int> first(static_cast<std::size_t>(kept_vertices) + 1, 0);
  for (const Tri& t : part.triangles) ++first[face_key(t)[0] + 1];
  for (int v = 0; v < kept_vertices; ++v) first[v + 1] += first[v];
  std::vector<std::pair<FaceKey, Tri>> keyed(part.triangles.size());
  {
    std::vector<int> fill(first.begin(), first.end() - 1);
    for (const Tri& t : part.triangles) {
      const FaceKey key = face_key(t);
      keyed[fill[key[0]]++] = {key, t};
    }
  }
  for (int v = 0; v < kept_vertices; ++v)
    if (first[v + 1] - first[v] > 1)
      std::sort(keyed.begin() + first[v], keyed.begin() + first[v + 1]);
  for (std::size_t i = 0; i < keyed.size(); ++i) part.triangles[i] = keyed[i].second;
  phi.triangles = part.triangles;
  m = std::move(out);
  surface = std::move(part);
  mapped = std::move(phi);
  return peeled;
}

Result<Repaired> sort_with_repairs(SurfaceMesh surface, const SurfaceMesh& input,
                                   const AffineMap& phi, const RepairOptions& options,
                                   const DelaunayOptions& delaunay,
                                   const SortingOptions& handed_on_options) {
  // The sortings after the first round's go without tet blocks
  // (SortingOptions::tet_blocks): the one handed on, unless it is the first
  // round's (a part left clean by it), is made again with them at the end.
  SortingOptions sorting_options = handed_on_options;
  sorting_options.tet_blocks = false;
  // The rounds are judged without the sheet split of edge patches
  // (SortingOptions::split_edge_sheets): it turns an edge patch into a pair
  // and so would change the structure the loop steers by, and with it the
  // path. The sorting handed on is made again with it at the end.
  sorting_options.split_edge_sheets = false;
  SortingOptions first_round_options = handed_on_options;
  first_round_options.split_edge_sheets = false;
  // Keeps the best round seen (lowest degeneracy_score, earliest on ties)
  // among those within the distance budget: a repair that makes things worse,
  // or takes the surface too far from the input, is never the answer. Only
  // while no round is within the budget does the closest one stand in.
  // Two rounds are kept: the best by the counts alone, and the best of those
  // that keep the structure of the one kept before them (keeps_structure):
  // a round whose edits merge patches may count fewer degeneracies because
  // the patches that had them are gone (rocker turned by 90° about x, then
  // y: the largest patch from 71% of the area to 96%). Often the same one.
  std::shared_ptr<KeptRound> count_only, guarded;
  // And a third, looked at only in the end: the within-budget round with the
  // largest paired share (RepairOptions::min_structure_gain). It never counts
  // as progress: it does not keep the loop going.
  std::shared_ptr<KeptRound> structured;
  int stalled = 0;              // rounds since either was last replaced
  TetMesh previous;             // the last round's tets (Φ frame), flips included
  std::vector<int> vertex_map;  // its vertices in the edited surface (-1: removed)
  FlipMemo flip_memo;           // flip searches that failed, for the passes and rounds after
  RepairInfo info;
  std::unordered_set<std::uint64_t> features =
      dihedral_feature_edges(surface, options.feature_angle_degrees);
  const auto start = StepClock::now();
  double budget = options.distance_budget_relative;  // raised to round 0's distance beyond it
  std::optional<SurfaceDistance> to_input;  // built once: every edit and round asks it
  if (options.enabled && budget > 0) to_input.emplace(input);
  const SurfaceDistance* oracle = to_input ? &*to_input : nullptr;
  std::optional<RoundDistance> round_distance;  // each round's, querying what changed
  if (oracle) round_distance.emplace(*oracle);
  RoundDistance* const round_measure = round_distance ? &*round_distance : nullptr;
  // The single edits from a kept round's state, when it has structural
  // degeneracies; `seconds` is their wall time, booked by the caller.
  struct Finished {
    PolishState state;
    DegeneracyScore score;
    double distance = -1;
    PolishInfo polish;
    bool ran = false;
    // `state.sorting` is the second look's (second_look_of), which left
    // `second_look_left` degeneracies that stop the method before the single
    // edits (set also when the edits judged without it were kept, then with
    // `discarded_trials` those judged by it).
    bool second_look = false;
    int second_look_left = -1;
    int discarded_trials = 0;
    double seconds = 0;
  };
  const auto polishes = [&](const DegeneracyScore& score, bool within) {
    return options.enabled && options.polish.max_trials > 0 && within && score.structural > 0;
  };
  // The sorting of `state` with the second look's facing (below), when it
  // leaves fewer degeneracies that stop the method: the single edits are then
  // judged by it, not spent on captive patches whose partners the freer
  // facing carves out anyway (a shaft's end faces, facing its keyway's ends
  // across a sheet split). Captive patches of a few triangles keep their
  // sites: those are ties the edits mend, and a partner carved for each
  // would be a sheet of a few triangles.
  SortingOptions judged_by_look = second_look_options(sorting_options);
  judged_by_look.min_carved_captive_triangles =
      static_cast<std::size_t>(std::max(0, options.polish.second_look_min_captive_triangles));
  // Whether a sorting has captive patches for the second look to look at.
  const auto looks_again = [&](const Sorting& sorting) {
    if (!options.enabled || !options.second_look_facing || !sorting_options.carve_partners)
      return false;
    const auto captive = sorting.degeneracies.find("captive_patches");
    return captive != sorting.degeneracies.end() && captive->second > 0;
  };
  const auto second_look_of = [&](const PolishState& state,
                                  const DegeneracyScore& score) -> std::optional<Sorting> {
    if (!looks_again(state.sorting)) return std::nullopt;
    Sorting again = sort_tets(state.tets, apply_forward(phi, state.surface), judged_by_look);
    if (degeneracy_score(again).structural >= score.structural) return std::nullopt;
    return again;
  };
  // What the notes call the single edits from round `from`.
  const auto polish_name = [&](const KeptRound& from) {
    const bool other = &from != guarded.get();
    return "single edits on round " + std::to_string(from.round) +
           (other && &from == count_only.get()   ? " (the best by counts alone)"
            : other && &from == structured.get() ? " (the most structured)"
                                                 : "");
  };
  // The TetGen runs after the first round's, with their own time limit
  // (RepairOptions::later_tetgen_factor), set once the first has run.
  DelaunayOptions later_delaunay = delaunay;
  // Its notes go out only while `heard` is set (nullptr: always): an early
  // one's once the loop waits for it, never a dropped one's.
  const auto polish_from = [&](PolishState state, const DegeneracyScore& score, bool within,
                               double distance, const std::string& on,
                               const std::atomic<bool>* cancel, const std::atomic<bool>* heard) {
    Finished f{std::move(state), score, distance, {}};
    if (!polishes(score, within)) return f;
    const auto p0 = StepClock::now();
    f.ran = true;
    const auto edit = [&](Finished& g, const SortingOptions& judged_by, int max_trials) {
      PolishProgress progress;
      if (options.note)
        progress = [&options, heard,
                    name = g.second_look ? on + " (judged by the second look)" : on](
                       const PolishInfo& so_far, int left) {
          if (!heard || heard->load()) options.note(polish_tally(name, so_far, left, false));
        };
      RepairOptions limited = options;
      limited.polish.max_trials = max_trials;
      g.polish = polish_structural(g.state, phi, limited, later_delaunay, judged_by, oracle,
                                   round_measure, budget, cancel, progress);
      g.score = degeneracy_score(g.state.sorting);
      if (g.polish.kept_total() > 0) g.distance = g.polish.distance;
    };
    // Judged by the second look first, with a few trials
    // (PolishOptions::second_look_trials_per_degeneracy); when that leaves
    // something, judged as the rounds are, from the same state, with the
    // trials left, and the better result is kept.
    std::optional<Sorting> again;
    if (options.polish.second_look_trials_per_degeneracy > 0)
      again = second_look_of(f.state, score);
    if (!again) {
      edit(f, sorting_options, options.polish.max_trials);
      f.seconds = seconds_between(p0, StepClock::now());
      return f;
    }
    Finished looked{f.state, score, distance, {}};
    looked.ran = looked.second_look = true;
    looked.state.sorting = std::move(*again);
    looked.score = degeneracy_score(looked.state.sorting);
    looked.second_look_left = looked.score.structural;
    if (polishes(looked.score, within))
      edit(looked, judged_by_look,
           std::min((options.polish.max_trials + 1) / 2,
                    options.polish.second_look_trials_per_degeneracy * looked.score.structural));
    if (looked.score.structural > 0 && looked.polish.trials < options.polish.max_trials) {
      edit(f, sorting_options, options.polish.max_trials - looked.polish.trials);
      // The one kept books the other's trials as discarded, and its time.
      const auto drop = [](Finished& into, const Finished& other) {
        into.discarded_trials = other.polish.trials;
        into.polish.tetgen_time_outs += other.polish.tetgen_time_outs;
        for (const auto& [step, sec] : other.polish.step_seconds)
          into.polish.step_seconds[step] += sec;
        for (const auto& [step, sec] : other.polish.overlapped_step_seconds)
          into.polish.overlapped_step_seconds[step] += sec;
      };
      if (!(looked.score < f.score)) {
        drop(f, looked);
        f.second_look_left = looked.second_look_left;
        f.seconds = seconds_between(p0, StepClock::now());
        return f;
      }
      drop(looked, f);
    }
    looked.seconds = seconds_between(p0, StepClock::now());
    return looked;
  };
  // Those of the guarded round, started on another thread while the last
  // rounds run (PolishOptions::early_rounds). Dropped ones are cancelled and
  // joined when the loop is over: a trial under way is not waited for.
  struct EarlyPolish {
    const KeptRound* from = nullptr;
    std::atomic<bool> cancel{false};
    std::atomic<bool> heard{false};  // the loop waits for it: its notes go out
    std::future<Finished> done;
    ~EarlyPolish() {
      cancel = true;
      if (done.valid()) done.wait();
    }
  };
  std::unique_ptr<EarlyPolish> early;
  // The last round a structure retry would start again from.
  std::shared_ptr<KeptRound> retry_from;
  std::vector<std::unique_ptr<EarlyPolish>> dropped_early;
  if (options.enabled) {
    // Before the first tetrahedralization: a locally Delaunay surface leaves
    // Delaunay no flat 12-tets between coplanar triangles to make.
    int flips =
        flip_to_surface_delaunay(surface, features, repair_edit_options(surface, options, oracle));
    if (flips > 0) info.repairs["surface_delaunay_flips"] = flips;
  }
  info.repair_seconds = seconds_between(start, StepClock::now());
  info.repair_step_seconds["surface_flips"] = info.repair_seconds;
  for (int round = 0;; ++round) {
    SurfaceMesh mapped = apply_forward(phi, surface);
    // After the first round, only where the edits reached, when that works.
    // The first round's distance measures the whole surface (0.65 s on
    // rocker); later ones only what changed. Most of it is done on the other
    // core while TetGen runs, on the surface before the peel: the value of a
    // RoundDistance does not depend on what it measured before, so the
    // round's own measure, after the peel, is the same, only cheaper.
    RoundSortingOptions step;
    if (round > 0 && options.local_tetrahedralization) {
      step.previous = &previous;
      step.vertex_map = &vertex_map;
    }
    const EditOptions peel = repair_edit_options(surface, options, oracle);
    if (options.enabled) step.peel = &peel;  // 4.2.1: flat 12/01-tets off the tet mesh itself
    step.flat_angle_degrees = sorting_options.flat_angle_degrees;
    if (options.enabled && options.tet_flips) step.flips = &options.flips;
    step.flip_memo = &flip_memo;
    step.warm_up = round == 0 ? round_measure : nullptr;
    // The round's distance to the input needs only the peeled surface: it runs
    // on the other core while this one sorts and flips (both only read the
    // surface), and is joined before anything changes it again, and before
    // the next round forks TetGen's child.
    step.distance = round_measure;
    std::optional<DistanceBeside> distance_to_input;
    RoundSorting sorted = tetrahedralize_and_sort(
        surface, mapped, round == 0 ? delaunay : later_delaunay,
        round == 0 ? first_round_options : sorting_options, step, distance_to_input);
    auto& steps = info.repair_step_seconds;
    // The wait for the first round's warm-up, booked as the distance's.
    steps["distance"] += sorted.warm_up_wait_seconds;
    info.repair_seconds += sorted.warm_up_wait_seconds;
    info.overlapped_step_seconds["distance"] += sorted.warm_up.seconds;
    if (sorted.tetgen_time_outs > 0 && round > 0 && options.note)
      options.note(
          "round " + std::to_string(round) + ": TetGen stopped as stuck after " +
          std::to_string(static_cast<int>(std::lround(later_delaunay.time_limit_seconds))) + " s" +
          (sorted.status.ok() ? ", the whole surface tetrahedralized instead" : ""));
    info.tetgen_time_outs += sorted.tetgen_time_outs;
    if (!sorted.status.ok()) {
      if (round == 0) return sorted.status;
      // An edit made a surface TetGen cannot mesh: keep the best so far.
      info.stop_reason = "round " + std::to_string(round) + " could not be tetrahedralized (" +
                         sorted.status.message() + ")";
      break;
    }
    if (sorted.local) ++info.local_tetrahedralizations;
    if (!sorted.peeled_vertex_map.empty())
      features = renumbered_edge_keys(features, sorted.peeled_vertex_map);
    if (sorted.peeled > 0) info.repairs["discard_flat_tets"] += sorted.peeled;
    if (sorted.flipped.flips_23 > 0) info.repairs["flip_tets_2_3"] += sorted.flipped.flips_23;
    if (sorted.flipped.flips_32 > 0) info.repairs["flip_tets_3_2"] += sorted.flipped.flips_32;
    TetMesh& tets = sorted.tets;
    Sorting& sorting = sorted.sorting;
    if (round == 0) {
      const double later_limit =
          std::max(options.later_tetgen_min_seconds,
                   options.later_tetgen_factor * sorted.tetrahedralize_seconds);
      later_delaunay.time_limit_seconds = delaunay.time_limit_seconds > 0
                                              ? std::min(delaunay.time_limit_seconds, later_limit)
                                              : later_limit;
      info.later_tetgen_time_limit = later_delaunay.time_limit_seconds;
      info.delaunay_seconds = sorted.tetrahedralize_seconds;
      info.sorting_seconds = sorted.sort_seconds;
      info.repair_seconds += sorted.peel_seconds + sorted.flip_seconds;
    } else {
      info.repair_seconds += sorted.tetrahedralize_seconds + sorted.peel_seconds +
                             sorted.sort_seconds + sorted.flip_seconds;
      steps["tetrahedralize"] += sorted.tetrahedralize_seconds;
      steps["sort"] += sorted.sort_seconds;
    }
    steps["peel"] += sorted.peel_seconds;
    if (options.tet_flips) steps["tet_flips"] += sorted.flip_seconds;
    const DegeneracyScore score = degeneracy_score(sorting);
    const int left = score.repairable;
    info.degeneracies_per_round.push_back(left);
    info.structural_per_round.push_back(score.structural);
    if (options.note)
      options.note("round " + std::to_string(round) +
                   (round == 0 ? " (the first sorting): " : ": ") +
                   stopping_the_method(score.structural) + ", " + std::to_string(left) +
                   " repairable in all");
    info.shares_per_round.push_back(patch_area_shares(surface, sorting));
    if (round == 0 && options.stop_when_first_sorting_stops && score.structural > 0) {
      info.stopped_after_first_sorting = true;
      info.stop_reason = "the first sorting stops the method";
      // The distance beside reads `surface`: joined before it moves.
      if (distance_to_input) distance_to_input->get();
      Repaired first;
      first.surface = std::move(surface);
      first.tets = std::move(tets);
      first.sorting = std::move(sorting);
      first.info = std::move(info);
      return first;
    }
    // The next round's edits are planned while the distance is still being
    // measured: the plan does not read it. Only a stall, which needs the
    // distance, can still make this round the last, and its plan is then
    // dropped.
    const bool last_anyway = !options.enabled || left == 0 || round >= options.max_rounds;
    std::map<std::string, int> applied, refused;
    SurfaceMesh next;
    std::unordered_set<std::uint64_t> features_before;  // the plan renumbers them for `next`
    int replans = 0;
    const auto t4 = StepClock::now();
    if (!last_anyway) {
      features_before = features;
      // Once a round has lost structure, every later plan holds its own
      // pairs' rails too (RepairOptions::hold_pairs_after_retry).
      std::vector<char> held;
      if (options.hold_pairs_after_retry && info.structure_retries > 0)
        held = paired_rail_vertices(surface, sorting);
      next = plan_without_self_intersections(surface, tets, sorting, features, options, applied,
                                             oracle, &refused, vertex_map, &replans,
                                             held.empty() ? nullptr : &held);
    }
    const auto t5 = StepClock::now();
    // Two-sided, as the report measures it: the edits check only what they
    // create, not how far the input's own points end up from the surface.
    const DistanceBeside::Measured measured = distance_to_input->get();
    const double distance = measured.value;
    if (oracle) info.distance_per_round.push_back(distance);
    // A surface that starts beyond the budget (a forced re-sizing; the
    // automatic one keeps the input then) is held where it starts instead:
    // with every round beyond the budget, none would rank above another by
    // its counts, and the loop would stall with them unmended. The edits keep
    // their own limit (input_limit). The same worst point measured again after
    // the edits elsewhere may differ in its last bits: hence the margin.
    if (round == 0 && oracle && distance > budget) {
      budget = distance * (1 + 1e-9);
      if (options.note)
        options.note("the surface starts " + distance_text(distance) +
                     " of the diagonal from the input, beyond the " +
                     distance_text(options.distance_budget_relative) +
                     " budget: the repair holds it there instead");
    }
    if (round == 0 && oracle) info.distance_limit = budget;
    const auto t6 = StepClock::now();
    // The wait for it here; its own time, on the other core, apart.
    steps["distance"] += seconds_between(t5, t6);
    info.overlapped_step_seconds["distance"] += measured.seconds;
    const bool within = distance <= budget || !oracle;
    const PatchAreaShares shares = info.shares_per_round.back();
    const bool lower = ranks_above(count_only.get(), score, within, distance);
    const bool guarded_lower =
        ranks_above(guarded.get(), score, within, distance) &&
        (!guarded || !within || !guarded->within ||
         keeps_structure(shares, guarded->shares, options.max_round_share_change));
    const bool improved = lower || guarded_lower;
    const bool more_structured =
        within && (!structured || shares.paired > structured->shares.paired);
    stalled = improved ? 0 : stalled + 1;
    // Fused rail segments alone do not stop the method (the acceptance allows
    // them): one round without progress on them is enough.
    const auto fused = sorting.degeneracies.find("fused_rail_segments");
    const bool only_fused = fused != sorting.degeneracies.end() && fused->second == left;
    const int patience = only_fused ? std::min(1, options.stall_rounds) : options.stall_rounds;
    const bool last = last_anyway || stalled >= patience;
    if (last && !last_anyway) {  // the plan of a round that does not come
      features = std::move(features_before);
      applied.clear();
      refused.clear();
    } else if (!last) {
      info.self_intersection_replans += replans;
    }
    // A round that loses the structure of the one before it hands its plan
    // on no further: the next round starts again from the round before, with
    // the rails of its pairs held (RepairOptions::structure_retries).
    const bool lost = !last && retry_from && within && retry_from->within &&
                      info.structure_retries < options.structure_retries &&
                      !keeps_structure(shares, retry_from->shares, options.max_round_share_change);
    std::unordered_set<std::uint64_t> kept_features;  // those of `surface`
    const bool keep_state = improved || more_structured || (!last && options.structure_retries > 0);
    if (keep_state) kept_features = last ? features : std::move(features_before);
    if (last && improved && options.enabled && left > 0) {
      // The loop ends here on this round: plan once more, on a copy, only to
      // say which checks held back the repairs of what is left.
      std::unordered_set<std::uint64_t> copy = features;
      std::map<std::string, int> unused;
      plan_and_apply_repairs(surface, tets, sorting, copy, options, unused, oracle, &refused);
    }
    const auto t7 = StepClock::now();
    steps["plan_and_edit"] += seconds_between(t4, t5) + seconds_between(t6, t7);
    info.repair_seconds += seconds_between(t4, t7);
    std::shared_ptr<KeptRound> this_round;
    if (keep_state) {
      auto kept = std::make_shared<KeptRound>();
      this_round = kept;
      kept->round = round;
      kept->score = score;
      kept->within = within;
      kept->distance = distance;
      kept->shares = shares;
      kept->state =
          PolishState{std::move(surface), tets, std::move(sorting), std::move(kept_features)};
      kept->repairs = info.repairs;
      kept->refusals = std::move(refused);
      if (lower) count_only = kept;
      if (guarded_lower) guarded = kept;
      if (more_structured) structured = kept;
    }
    if (guarded_lower && early) {  // its round is no longer the one to polish
      early->cancel = true;
      dropped_early.push_back(std::move(early));
    }
    if (guarded_lower && !last && options.polish.early_rounds > 0 &&
        options.max_rounds - round <= options.polish.early_rounds &&
        polishes(guarded->score, guarded->within)) {
      early = std::make_unique<EarlyPolish>();
      early->from = guarded.get();
      ++info.early_polish_started;
      early->done = std::async(std::launch::async, polish_from, guarded->state, guarded->score,
                               guarded->within, guarded->distance, polish_name(*guarded),
                               &early->cancel, &early->heard);
    }
    // The plan from the round before, with its pairs' rails held; when no edit
    // passes the checks so, the loop goes on from this round after all.
    bool retry = false;
    std::vector<int> retry_map;
    if (lost) {
      const auto r0 = StepClock::now();
      const PolishState& from = retry_from->state;
      const std::vector<char> held = paired_rail_vertices(from.surface, from.sorting);
      std::unordered_set<std::uint64_t> retry_features = from.features;
      std::map<std::string, int> retry_applied;
      int replans = 0;
      SurfaceMesh retry_next = plan_without_self_intersections(
          from.surface, from.tets, from.sorting, retry_features, options, retry_applied, oracle,
          nullptr, retry_map, &replans, &held);
      retry = !retry_applied.empty();
      if (retry) {
        ++info.structure_retries;
        info.self_intersection_replans += replans;
        next = std::move(retry_next);
        applied = std::move(retry_applied);
        features = std::move(retry_features);
      }
      const double seconds = seconds_between(r0, StepClock::now());
      steps["plan_and_edit"] += seconds;
      info.repair_seconds += seconds;
      if (options.note)
        options.note(
            "round " + std::to_string(round) + " lost the structure of round " +
            std::to_string(retry_from->round) + " (paired " +
            percent_text(retry_from->shares.paired) + " -> " + percent_text(shares.paired) + "): " +
            (retry ? "round " + std::to_string(round + 1) + " starts again from round " +
                         std::to_string(retry_from->round) + " with the rails of its pairs held"
                   : "no edit passes the checks with the rails of its pairs held"));
    }
    if (!retry && this_round && !last) retry_from = this_round;
    if (last || applied.empty()) {
      info.stop_reason = !options.enabled              ? "repair disabled"
                         : left == 0                   ? "no degeneracy left"
                         : round >= options.max_rounds ? "round limit"
                         : stalled >= patience ? "no new best in " + std::to_string(patience) +
                                                     " round" + (patience == 1 ? "" : "s")
                                               : "no edit passes the checks";
      break;
    }
    for (const auto& [name, n] : applied) info.repairs[name] += n;
    surface = std::move(next);
    if (retry) {
      previous = retry_from->state.tets;
      vertex_map = std::move(retry_map);
    } else {
      previous = std::move(tets);
    }
  }
  if (!dropped_early.empty()) {  // cancelled: each ends at its next trial
    const auto w0 = StepClock::now();
    dropped_early.clear();
    const double waited = seconds_between(w0, StepClock::now());
    info.repair_step_seconds["polish"] += waited;
    info.repair_seconds += waited;
  }
  // The single edits, from a kept round, when it has structural degeneracies:
  // those started beside the last rounds when they are of this round, booked
  // by the wait for them.
  const auto finish = [&](KeptRound& from) {
    Finished f;
    double booked = 0;
    const std::string on = polish_name(from);
    if (options.note && polishes(from.score, from.within))
      options.note(on + ": " + stopping_the_method(from.score.structural) + ", at most " +
                   std::to_string(options.polish.max_trials) + " trials");
    if (early && early->from == &from) {
      const auto w0 = StepClock::now();
      early->heard = true;
      f = early->done.get();
      booked = seconds_between(w0, StepClock::now());
      info.early_polish_used = true;
      if (f.ran) info.overlapped_step_seconds["polish/early"] += f.seconds - booked;
    } else {
      f = polish_from(std::move(from.state), from.score, from.within, from.distance, on, nullptr,
                      nullptr);
      booked = f.seconds;
    }
    if (f.second_look_left >= 0) {
      ++info.second_look_before_polish;
      info.discarded_polish_trials += f.discarded_trials;
      if (options.note) {
        // Trials judged each way, when both ran: the look's and the rounds'.
        const int by_look = f.second_look ? f.polish.trials : f.discarded_trials;
        const int without = f.second_look ? f.discarded_trials : f.polish.trials;
        std::string how;
        if (f.second_look && f.discarded_trials == 0)
          how = f.second_look_left > 0 ? "; the edits judged by it" : "";
        else
          how = "; the edits judged by it: " + std::to_string(by_look) +
                " trials, judged without: " + std::to_string(without) + " trials, " +
                (f.second_look ? "the first kept" : "the second kept");
        options.note(on + ": the second look's facing leaves " +
                     stopping_the_method(f.second_look_left) + how);
      }
    }
    if (f.ran && options.note) options.note(polish_tally(on, f.polish, f.score.structural, true));
    if (f.ran) {
      for (const auto& [step, s] : f.polish.overlapped_step_seconds)
        info.overlapped_step_seconds["polish/" + step] += s;
      info.repair_step_seconds["polish"] += booked;
      info.repair_seconds += booked;
    }
    return f;
  };
  // Each candidate finished once, however many of the roles it plays.
  std::map<const KeptRound*, Finished> finished;
  const auto result_of = [&](KeptRound& from) -> Finished& {
    auto it = finished.find(&from);
    if (it == finished.end()) it = finished.emplace(&from, finish(from)).first;
    return it->second;
  };
  // The guarded round is handed on, unless its single edits leave more than
  // the count-only round's do.
  KeptRound* handed = guarded.get();
  Finished* chosen = &result_of(*guarded);
  info.count_only_round = count_only->round;
  if (count_only != guarded && chosen->score.structural > 0 && count_only->within) {
    Finished& other = result_of(*count_only);
    if (other.score < chosen->score) {
      chosen = &other;
      handed = count_only.get();
    }
  }
  // Then the most structured round, when what would be handed on has much
  // less of the surface in pairs: it goes on when its single edits leave no
  // more structural degeneracies, and keep the gain.
  const auto paired_share = [](const Finished& f) {
    return patch_area_shares(f.state.surface, f.state.sorting).paired;
  };
  if (structured) info.structured_round = structured->round;
  const double gain = options.min_structure_gain;
  if (structured && structured.get() != handed && options.enabled && gain >= 0 &&
      static_cast<long>(structured->score.structural) * options.structured_trials_per_degeneracy <=
          options.polish.max_trials) {
    const double chosen_paired = paired_share(*chosen);
    if (structured->shares.paired > chosen_paired + gain) {
      info.structured_tried = true;
      Finished& other = result_of(*structured);
      if (other.score.structural <= chosen->score.structural &&
          paired_share(other) > chosen_paired + gain) {
        chosen = &other;
        handed = structured.get();
        info.structured_handed_on = true;
      }
    }
  }
  // The steps of all those finished in the report's split of "polish".
  for (auto& [from, f] : finished) {
    if (&f == chosen) continue;
    info.discarded_polish_trials += f.polish.trials;
    for (const auto& [step, sec] : f.polish.step_seconds) chosen->polish.step_seconds[step] += sec;
  }
  info.count_only_handed_on = handed == count_only.get();
  Finished kept = std::move(*chosen);
  finished.clear();
  // A second look at captive patches left after all that: a facing read more
  // freely, only for the sorting handed on, kept when it scores lower. The
  // single edits may have been judged by it already (then only small captive
  // patches they left are new to it).
  if (kept.second_look) info.second_look_ran = info.second_look_handed_on = true;
  const SortingOptions second_look = second_look_options(sorting_options);
  // The options the kept sorting was made with, for the sorting handed on.
  const SortingOptions* kept_by = kept.second_look ? &judged_by_look : &sorting_options;
  if (looks_again(kept.state.sorting)) {
    const auto s0 = StepClock::now();
    Sorting again = sort_tets(kept.state.tets, apply_forward(phi, kept.state.surface), second_look);
    const DegeneracyScore score = degeneracy_score(again);
    info.second_look_ran = true;
    if (score < kept.score) {
      kept.state.sorting = std::move(again);
      kept.score = score;
      kept_by = &second_look;
      info.second_look_handed_on = true;
    }
    const double seconds = seconds_between(s0, StepClock::now());
    info.repair_step_seconds["second_look"] += seconds;
    info.repair_seconds += seconds;
  }
  // The folds opened: the vertices move, no tet changes. Kept within the
  // budget, and below when the moves take the surface farther from the input.
  const double folded_distance = kept.distance;
  if (options.enabled && options.unfold && oracle) {
    const auto s0 = StepClock::now();
    std::vector<char> on_features(kept.state.surface.vertices.size(), 0);
    for (std::uint64_t key : kept.state.features)
      for (int v : {edge_key_first(key), edge_key_second(key)})
        if (static_cast<std::size_t>(v) < on_features.size()) on_features[v] = 1;
    info.unfold = unfold_surface(kept.state.surface, kept.state.tets, phi, *oracle, on_features,
                                 options.unfold_options);
    if (!info.unfold.moved.empty()) {
      const double distance = round_measure->relative_distance(kept.state.surface);
      info.unfold_kept = distance <= std::max(budget, kept.distance);
      if (info.unfold_kept)
        kept.distance = distance;
      else
        undo_unfold(kept.state.surface, kept.state.tets, phi, info.unfold);
    }
    const double seconds = seconds_between(s0, StepClock::now());
    info.repair_step_seconds["unfold"] += seconds;
    info.repair_seconds += seconds;
  }
  const bool edge_patches =
      std::any_of(kept.state.sorting.patches.begin(), kept.state.sorting.patches.end(),
                  [](const Patch& p) { return p.kind == PatchKind::kEdge; });
  if ((handed_on_options.tet_blocks &&
       kept.state.sorting.tet_block.size() != kept.state.tets.tets.size()) ||
      (handed_on_options.split_edge_sheets && edge_patches) || info.unfold_kept) {
    // The same tets, surface and options give the same sorting, now with its
    // tet blocks and the sheet split of edge patches. The labels, prisms and
    // patches do not see the vertices move; the facing does.
    const auto s0 = StepClock::now();
    SortingOptions handed_on = *kept_by;
    handed_on.tet_blocks = handed_on_options.tet_blocks;
    handed_on.split_edge_sheets = handed_on_options.split_edge_sheets;
    kept.state.sorting =
        sort_tets(kept.state.tets, apply_forward(phi, kept.state.surface), handed_on);
    if (info.unfold_kept &&
        degeneracy_score(kept.state.sorting).structural > kept.score.structural) {
      // The facing of the moved surface leaves more than before: back.
      info.unfold_kept = false;
      kept.distance = folded_distance;
      undo_unfold(kept.state.surface, kept.state.tets, phi, info.unfold);
      kept.state.sorting =
          sort_tets(kept.state.tets, apply_forward(phi, kept.state.surface), handed_on);
    }
    const double seconds = seconds_between(s0, StepClock::now());
    info.repair_step_seconds["sort"] += seconds;
    info.repair_seconds += seconds;
  }
  Repaired best;
  best.surface = std::move(kept.state.surface);
  best.tets = std::move(kept.state.tets);
  best.sorting = std::move(kept.state.sorting);
  // What the loop did as a whole, with what belongs to the round handed on.
  info.polish = kept.polish;
  best.info = std::move(info);
  best.info.rounds = handed->round;
  best.info.repairs = handed->repairs;
  best.info.collapse_refusals = handed->refusals;
  for (const auto& [kind, n] : best.info.polish.kept) best.info.repairs["polish_" + kind] += n;
  best.info.kept_distance = oracle ? kept.distance : -1;
  // The counts reported but not minimized, once, for the round handed on:
  // nothing in the loop reads them.
  count_informative_degeneracies(best.surface, best.tets, best.sorting,
                                 options.feature_angle_degrees);
  return best;
}

}  // namespace hexsort
