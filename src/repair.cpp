#include "repair.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "geometry.h"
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

// Tries the collapse of edge (a, b) in both directions, the vertex with fewer
// feature edges going first.
bool collapse_edge(SurfaceEditor& editor, int a, int b) {
  return editor.collapse(a, b) || editor.collapse(b, a);
}

// Tries to collapse the edges in order of increasing length.
bool collapse_shortest(SurfaceEditor& editor, const SurfaceMesh& m,
                       std::vector<std::pair<int, int>> edges) {
  std::sort(edges.begin(), edges.end(), [&](const auto& e, const auto& f) {
    double le = length2(m, e.first, e.second), lf = length2(m, f.first, f.second);
    return le != lf ? le < lf : e < f;
  });
  for (const auto& [a, b] : edges)
    if (collapse_edge(editor, a, b)) return true;
  return false;
}

}  // namespace

int repairable_degeneracies(const Sorting& s) {
  static const char* kNames[] = {"prisms_under_3_tets", "patches_under_3_faces", "captive_patches",
                                 "flat_12_tets",        "flat_01_tets",          "folded_rails",
                                 "rails_with_loose_ends", "irregular_prisms",    "non_chain_prisms"};
  int n = 0;
  for (const char* name : kNames) {
    auto it = s.degeneracies.find(name);
    if (it != s.degeneracies.end()) n += it->second;
  }
  return n;
}

std::unordered_set<std::uint64_t> dihedral_feature_edges(const SurfaceMesh& m, double angle) {
  std::unordered_map<std::uint64_t, std::array<int, 2>> faces;
  for (std::size_t f = 0; f < m.triangles.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Tri& t = m.triangles[f];
      auto [it, fresh] = faces.try_emplace(edge_key(t[k], t[(k + 1) % 3]),
                                           std::array<int, 2>{static_cast<int>(f), -1});
      if (!fresh) it->second[1] = static_cast<int>(f);
    }
  auto n = [&](int f) {
    const Tri& t = m.triangles[f];
    return cross(sub(m.vertices[t[1]], m.vertices[t[0]]), sub(m.vertices[t[2]], m.vertices[t[0]]));
  };
  std::unordered_set<std::uint64_t> out;
  for (const auto& [k, f] : faces)
    if (f[1] >= 0 && normal_turn_degrees(n(f[0]), n(f[1])) > angle) out.insert(k);
  return out;
}

SurfaceMesh plan_and_apply_repairs(const SurfaceMesh& surface, const TetMesh& tets,
                                   const Sorting& s, std::unordered_set<std::uint64_t>& features,
                                   const RepairOptions& options,
                                   std::map<std::string, int>& applied) {
  EditOptions edit;
  edit.tolerance = options.tolerance_relative * bbox_diagonal(surface);
  SurfaceEditor editor(surface, features, edit);
  std::unordered_set<std::uint64_t> surface_edges;
  for (const Tri& t : surface.triangles)
    for (int k = 0; k < 3; ++k) surface_edges.insert(edge_key(t[k], t[(k + 1) % 3]));
  auto exposed_edges = [&](int t) {
    std::vector<std::pair<int, int>> e;
    for (const auto& le : kTetEdges) {
      int a = tets.tets[t][le[0]], b = tets.tets[t][le[1]];
      if (surface_edges.count(edge_key(a, b))) e.push_back({a, b});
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
  // 4.2.5: folding rails (a rail running a → b → a) collapse the fold.
  for (const Rail& rail : s.rails) {
    const auto& v = rail.vertices;
    for (std::size_t i = 0; i + 2 < v.size(); ++i)
      if (v[i] == v[i + 2]) count("collapse_folded_rails", editor.collapse(v[i + 1], v[i]));
  }
  // 4.2.7: tiny prisms (fewer than 3 tets) collapse their shortest exposed edge.
  for (const PrimaryPrism& prism : s.primary_prisms) {
    if (prism.tets.size() >= 3) continue;
    std::vector<std::pair<int, int>> e;
    for (int t : prism.tets)
      for (const auto& ab : exposed_edges(t)) e.push_back(ab);
    count("collapse_tiny_prisms", collapse_shortest(editor, surface, e));
  }
  // 4.2.6 and 4.2.11: captive faces between rails (patches of one or two
  // faces) and captive patches collapse their shortest edge.
  for (const Patch& patch : s.patches) {
    if (patch.triangles.size() > 2 && patch.kind != PatchKind::kCaptive) continue;
    if (patch.triangles.size() > 8) continue;  // a large captive patch needs more than a collapse
    std::vector<std::pair<int, int>> e;
    for (int f : patch.triangles) {
      const Tri& t = surface.triangles[f];
      for (int k = 0; k < 3; ++k) e.push_back({t[k], t[(k + 1) % 3]});
    }
    count("collapse_captive_faces", collapse_shortest(editor, surface, e));
  }
  return editor.result(&features);
}

Result<Repaired> sort_with_repairs(SurfaceMesh surface, const AffineMap& phi,
                                   const RepairOptions& options, const DelaunayOptions& delaunay,
                                   const SortingOptions& sorting_options) {
  // Keeps the best round seen (fewest degeneracies left, earliest on ties):
  // a repair that makes things worse is never the answer.
  Repaired best;
  int best_left = std::numeric_limits<int>::max();
  RepairInfo info;
  std::unordered_set<std::uint64_t> features =
      dihedral_feature_edges(surface, options.feature_angle_degrees);
  for (int round = 0;; ++round) {
    SurfaceMesh mapped = apply_forward(phi, surface);
    Result<TetMesh> tets = constrained_delaunay(mapped, delaunay);
    if (!tets.ok()) {
      if (round == 0) return tets.status();
      break;  // an edit made a surface TetGen cannot mesh: keep the best so far
    }
    Sorting sorting = sort_tets(*tets, mapped, sorting_options);
    int left = repairable_degeneracies(sorting);
    info.degeneracies_per_round.push_back(left);
    bool last = !options.enabled || left == 0 || round >= options.max_rounds;
    std::map<std::string, int> applied;
    SurfaceMesh next;
    if (!last) next = plan_and_apply_repairs(surface, *tets, sorting, features, options, applied);
    if (left < best_left) {
      best_left = left;
      best.surface = std::move(surface);
      best.tets = std::move(tets.value());
      best.sorting = std::move(sorting);
      best.info.rounds = round;
      best.info.repairs = info.repairs;
    }
    if (last || applied.empty()) break;
    for (const auto& [name, n] : applied) info.repairs[name] += n;
    surface = std::move(next);
  }
  best.info.degeneracies_per_round = info.degeneracies_per_round;
  return best;
}

}  // namespace hexsort
