// Step 2 of the abstraction: the mid-meshes extended to the prism centre lines
// and the 64-tet centres (paper §5.1, Figure 25; ducts §5.5).
#include <algorithm>
#include <deque>
#include <map>
#include <unordered_map>

#include "abstraction.h"
#include "abstraction_detail.h"

namespace hexsort {
namespace {

using abstraction_detail::midpoint;
using abstraction_detail::SurfaceRelations;

// A side wall of a prism facing an extrusion pair: slots of the rails on its
// source and target patch.
struct Wall {
  int pair, slot_source, slot_target;
};

struct SectionRef {
  int prism, index;
};

// The trace a pair has on a side wall face of one of its prisms: the rungs of
// the wall in the two cross-sections of the 54-tet that face belongs to.
struct WallTrace {
  int pair;
  std::array<int, 2> r1, r2;
};

// A segment of a sheet's trace on a tet face; a < 0 for none.
struct Trace {
  int a = -1, b = -1;
};

class Extender {
 public:
  Extender(const Analysis& a, Abstraction mid) : a_(a), rel_(a), out_(std::move(mid)) {}

  Abstraction run() {
    index_rungs();
    index_prisms();
    index_ducts();
    const std::size_t nt = a_.tets.tets.size();
    std::vector<std::vector<int>> mid_tets(a_.sorting.extrusion_pairs.size());
    mid_pair_.assign(nt, -1);
    for (std::size_t f = 0; f < out_.triangles.size(); ++f) {
      int t = out_.triangle_tet[f], s = out_.sheet[f];
      if (t < 0 || s < 0 || s >= static_cast<int>(mid_tets.size())) continue;
      if (mid_pair_[t] != s) mid_tets[s].push_back(t);
      mid_pair_[t] = s;
    }
    visited_.assign(nt, -1);
    for (std::size_t p = 0; p < mid_tets.size(); ++p) {
      auto& seeds = mid_tets[p];
      std::sort(seeds.begin(), seeds.end());
      seeds.erase(std::unique(seeds.begin(), seeds.end()), seeds.end());
      extend_pair(static_cast<int>(p), seeds);
    }
    drop_unused_vertices();
    orient_sheets(out_);
    return std::move(out_);
  }

 private:
  // Vertices a trace created for a polygon that never came (kept order).
  void drop_unused_vertices() {
    std::vector<int> remap(out_.vertices.size(), -1);
    for (const Tri& t : out_.triangles)
      for (int v : t) remap[v] = 0;
    Abstraction kept;
    kept.sheets = out_.sheets;
    for (std::size_t v = 0; v < remap.size(); ++v) {
      if (remap[v] < 0) continue;
      remap[v] = kept.add_vertex(out_.vertices[v], out_.kind[v], out_.rung[v], out_.rung_vector[v],
                                 out_.rung_normal[v], out_.origin[v]);
    }
    if (kept.vertices.size() == out_.vertices.size()) return;
    for (std::size_t f = 0; f < out_.triangles.size(); ++f) {
      const Tri& t = out_.triangles[f];
      kept.add_triangle({remap[t[0]], remap[t[1]], remap[t[2]]}, out_.sheet[f],
                        out_.triangle_tet[f]);
    }
    out_ = std::move(kept);
  }

  void index_rungs() {
    for (std::size_t v = 0; v < out_.vertices.size(); ++v)
      if (out_.kind[v] == AbstractionVertexKind::kRungMidpoint)
        rungs_.emplace(edge_key(out_.rung[v][0], out_.rung[v][1]), static_cast<int>(v));
  }

  // Cross-sections of the chain prisms, and the walls of each prism that face a pair.
  void index_prisms() {
    const Sorting& s = a_.sorting;
    walls_.assign(s.primary_prisms.size(), {});
    for (std::size_t x = 0; x < s.primary_prisms.size(); ++x) {
      const PrimaryPrism& prism = s.primary_prisms[x];
      if (!usable(static_cast<int>(x))) continue;
      for (std::size_t j = 0; j < prism.cross_sections.size(); ++j)
        sections_.emplace(face_key(prism.cross_sections[j]),
                          SectionRef{static_cast<int>(x), static_cast<int>(j)});
    }
    // pair → prism → slots on source / target.
    std::map<std::pair<int, int>, std::array<int, 2>> slots;
    for (std::size_t pi = 0; pi < s.patches.size(); ++pi) {
      const Patch& patch = s.patches[pi];
      if (patch.kind != PatchKind::kExtrusion || patch.pair < 0) continue;
      const ExtrusionPair& pair = s.extrusion_pairs[patch.pair];
      const int side = static_cast<int>(pi) == pair.source ? 0 : 1;
      for (int r : patch.rails) {
        int x = s.rails[r].prism;
        if (x < 0 || !usable(x)) continue;
        const auto& rails = s.primary_prisms[x].rails;
        int slot = static_cast<int>(std::find(rails.begin(), rails.end(), r) - rails.begin());
        auto [it, fresh] = slots.try_emplace({patch.pair, x}, std::array<int, 2>{-1, -1});
        int& current = it->second[side];
        // A prism with two rails on one patch (an edge patch folded into a
        // pair) has no well-defined wall: mark it unusable for this pair.
        current = current == -1 ? slot : -2;
      }
    }
    for (const auto& [px, sl] : slots)
      if (sl[0] >= 0 && sl[1] >= 0 && sl[0] != sl[1])
        walls_[px.second].push_back({px.first, sl[0], sl[1]});
    // The side wall faces of those walls, from the two cross-sections of each 54-tet.
    for (std::size_t x = 0; x < s.primary_prisms.size(); ++x) {
      if (walls_[x].empty()) continue;
      for (int t : s.primary_prisms[x].tets) {
        const Tri* c[2];
        int found = 0;
        for (int i = 0; i < 4; ++i) {
          auto it = sections_.find(face_key(tet_face(a_.tets.tets[t], i)));
          if (it == sections_.end() || it->second.prism != static_cast<int>(x)) continue;
          if (found < 2) c[found] = &s.primary_prisms[x].cross_sections[it->second.index];
          ++found;
        }
        if (found != 2) continue;
        int k = -1, changed = 0;
        for (int slot = 0; slot < 3; ++slot)
          if ((*c[0])[slot] != (*c[1])[slot]) {
            k = slot;
            ++changed;
          }
        if (changed != 1) continue;
        for (const Wall& w : walls_[x]) {
          if (k != w.slot_source && k != w.slot_target) continue;
          const int other = k == w.slot_source ? w.slot_target : w.slot_source;
          Tri face{(*c[0])[k], (*c[1])[k], (*c[0])[other]};
          wall_faces_[face_key(face)].push_back({w.pair,
                                                 {(*c[0])[w.slot_source], (*c[0])[w.slot_target]},
                                                 {(*c[1])[w.slot_source], (*c[1])[w.slot_target]}});
        }
      }
    }
  }

  bool usable(int x) const {
    const PrimaryPrism& prism = a_.sorting.primary_prisms[x];
    return prism.chain && prism.rails.size() == 3 && !prism.cross_sections.empty();
  }

  const Wall* wall(int x, int pair) const {
    if (x < 0) return nullptr;
    for (const Wall& w : walls_[x])
      if (w.pair == pair) return &w;
    return nullptr;
  }

  // Prisms of a duct: the two rails each shares most with the duct's other prisms.
  void index_ducts() {
    const Sorting& s = a_.sorting;
    duct_slots_.assign(s.primary_prisms.size(), {-1, -1});
    for (const Duct& duct : s.ducts) {
      std::unordered_map<std::uint64_t, std::vector<int>> edge_prisms;
      for (int x : duct.prisms)
        for (int r : s.primary_prisms[x].rails) {
          const Rail& rail = s.rails[r];
          const std::size_t n = rail.vertices.size();
          const std::size_t segments = rail.closed ? n : (n > 0 ? n - 1 : 0);
          for (std::size_t i = 0; i < segments; ++i)
            edge_prisms[edge_key(rail.vertices[i], rail.vertices[(i + 1) % n])].push_back(x);
        }
      for (int x : duct.prisms) {
        if (!usable(x)) continue;
        const auto& rails = s.primary_prisms[x].rails;
        std::array<std::pair<int, int>, 3> shared{};  // (−count, slot)
        for (int k = 0; k < 3; ++k) {
          const Rail& rail = s.rails[rails[k]];
          const std::size_t n = rail.vertices.size();
          const std::size_t segments = rail.closed ? n : (n > 0 ? n - 1 : 0);
          int count = 0;
          for (std::size_t i = 0; i < segments; ++i) {
            const auto& owners =
                edge_prisms[edge_key(rail.vertices[i], rail.vertices[(i + 1) % n])];
            count += std::any_of(owners.begin(), owners.end(), [x](int o) { return o != x; });
          }
          shared[k] = {-count, k};
        }
        std::sort(shared.begin(), shared.end());
        if (shared[0].first < 0 && shared[1].first < 0)
          duct_slots_[x] = {std::min(shared[0].second, shared[1].second),
                            std::max(shared[0].second, shared[1].second)};
      }
    }
  }

  int rung_vertex(int pair, int s, int t) {
    return abstraction_detail::rung_vertex(rungs_, a_, rel_, out_, pair, s, t);
  }

  int face_centre(const Tri& f, int prism) {
    auto [it, fresh] = centres_.try_emplace(face_key(f), -1);
    if (fresh) {
      Vec3 c{0, 0, 0};
      for (int v : f) c = add(c, a_.part_point(v));
      it->second = out_.add_vertex(scale(c, 1.0 / 3.0), AbstractionVertexKind::kSectionCentre,
                                   {-1, -1}, {0, 0, 0}, {0, 0, 0}, prism);
    }
    return it->second;
  }

  // The centre-line point of cross-section `c` of prism x: its centroid, or
  // for a prism in a duct the midpoint of its edge on the wall the duct shares.
  int section_centre(int x, const Tri& c) {
    const auto& d = duct_slots_[x];
    if (d[0] < 0) return face_centre(c, x);
    auto [it, fresh] = duct_centres_.try_emplace(edge_key(c[d[0]], c[d[1]]), -1);
    if (fresh)
      it->second =
          out_.add_vertex(midpoint(a_.part_point(c[d[0]]), a_.part_point(c[d[1]])),
                          AbstractionVertexKind::kSectionCentre, {-1, -1}, {0, 0, 0}, {0, 0, 0}, x);
    return it->second;
  }

  int tet_centre(int t) {
    auto [it, fresh] = tet_centres_.try_emplace(t, -1);
    if (fresh) {
      Vec3 c{0, 0, 0};
      for (int v : a_.tets.tets[t]) c = add(c, a_.part_point(v));
      it->second = out_.add_vertex(scale(c, 0.25), AbstractionVertexKind::kTetCentre, {-1, -1},
                                   {0, 0, 0}, {0, 0, 0}, t);
    }
    return it->second;
  }

  // Is (u, v) a rung of `pair`: internal, one end on its source, the other on its target?
  // Returns the oriented rung, or (-1, -1).
  std::array<int, 2> rung_of(int pair, int u, int v) const {
    const ExtrusionPair& p = a_.sorting.extrusion_pairs[pair];
    if (rel_.on_patch(u, p.source) && rel_.on_patch(v, p.target)) return {u, v};
    if (rel_.on_patch(v, p.source) && rel_.on_patch(u, p.target)) return {v, u};
    return {-1, -1};
  }

  // The trace of sheet `pair` on face f: it depends on the face only.
  Trace trace(int pair, const Tri& f) {
    auto it = sections_.find(face_key(f));
    if (it != sections_.end()) {
      const int x = it->second.prism;
      const Wall* w = wall(x, pair);
      if (w == nullptr) return {};
      const Tri& c = a_.sorting.primary_prisms[x].cross_sections[it->second.index];
      return {rung_vertex(pair, c[w->slot_source], c[w->slot_target]), section_centre(x, c)};
    }
    auto wt = wall_faces_.find(face_key(f));
    if (wt != wall_faces_.end())
      for (const WallTrace& w : wt->second)
        if (w.pair == pair)
          return {rung_vertex(pair, w.r1[0], w.r1[1]), rung_vertex(pair, w.r2[0], w.r2[1])};
    int rungs[3], nr = 0, exposed = 0;
    for (int k = 0; k < 3; ++k) {
      int u = f[k], v = f[(k + 1) % 3];
      if (rel_.exposed(u, v)) {
        ++exposed;
        continue;
      }
      auto r = rung_of(pair, u, v);
      if (r[0] < 0) continue;
      auto found = rungs_.find(edge_key(u, v));
      rungs[nr++] = found != rungs_.end() ? found->second : rung_vertex(pair, r[0], r[1]);
    }
    if (nr == 2) return {rungs[0], rungs[1]};
    if (nr == 1 && exposed == 0) return {rungs[0], face_centre(f, -1)};
    return {};
  }

  // May sheet `pair` enter tet t (which is not one of its mid-mesh tets)?
  bool enterable(int pair, int t) const {
    const int l = a_.sorting.labels[t];
    if (l == kLabel64 || l == kLabel144) return true;
    return (l == kLabel54 || l == kLabel34) && wall(a_.sorting.tet_prism[t], pair) != nullptr;
  }

  // Is tet t (outside every mid-mesh) cut by sheet `pair` in one closed polygon
  // of rungs? That happens next to a rail that folds into an edge patch, where
  // a wall rung ends on a rail vertex off the patch: the tet then fills the
  // hole between the mid-mesh and the prism wall.
  bool closes(int pair, int t) {
    if (mid_pair_[t] >= 0) return false;
    const int l = a_.sorting.labels[t];
    if (l == kLabel64 || l == kLabel144 || a_.sorting.tet_prism[t] >= 0) return false;
    std::vector<int> ends;
    int segments = 0;
    for (int i = 0; i < 4; ++i) {
      Trace tr = trace(pair, tet_face(a_.tets.tets[t], i));
      if (tr.a < 0) continue;
      ++segments;
      ends.push_back(tr.a);
      ends.push_back(tr.b);
    }
    if (segments < 3) return false;
    std::sort(ends.begin(), ends.end());
    for (std::size_t k = 0; k < ends.size(); k += 2)
      if (k + 1 >= ends.size() || ends[k] != ends[k + 1] ||
          (k + 2 < ends.size() && ends[k + 2] == ends[k]))
        return false;
    return true;
  }

  void extend_pair(int pair, const std::vector<int>& seeds) {
    std::deque<int> queue;
    for (int t : seeds) {
      visited_[t] = pair;
      queue.push_back(t);
    }
    std::array<Trace, 4> traces;
    while (!queue.empty()) {
      const int t = queue.front();
      queue.pop_front();
      const Tet& tet = a_.tets.tets[t];
      for (int i = 0; i < 4; ++i) {
        traces[i] = trace(pair, tet_face(tet, i));
        if (traces[i].a < 0) continue;
        const int n = a_.tets.neighbours[t][i];
        if (n < 0 || visited_[n] == pair || mid_pair_[n] == pair) continue;
        if (!enterable(pair, n) && !closes(pair, n)) continue;
        visited_[n] = pair;
        queue.push_back(n);
      }
      if (mid_pair_[t] != pair) fill(pair, t, traces);
    }
  }

  bool is_centre(int v) const { return out_.kind[v] != AbstractionVertexKind::kRungMidpoint; }

  // The polygon(s) of sheet `pair` in tet t bounded by its traces on t's faces.
  void fill(int pair, int t, const std::array<Trace, 4>& traces) {
    // Up to 4 segments; every point has degree 1 or 2.
    std::vector<std::array<int, 2>> segs;
    for (const Trace& tr : traces)
      if (tr.a >= 0) segs.push_back({tr.a, tr.b});
    if (segs.empty()) return;
    std::vector<char> used(segs.size(), 0);
    auto degree = [&](int v) {
      int d = 0;
      for (const auto& s : segs) d += (s[0] == v) + (s[1] == v);
      return d;
    };
    // Walks from `start` along unused segments.
    auto walk = [&](int start) {
      std::vector<int> path{start};
      for (bool moved = true; moved;) {
        moved = false;
        for (std::size_t k = 0; k < segs.size(); ++k) {
          if (used[k]) continue;
          int other = segs[k][0] == path.back()   ? segs[k][1]
                      : segs[k][1] == path.back() ? segs[k][0]
                                                  : -1;
          if (other < 0) continue;
          used[k] = 1;
          if (other != path.front()) {
            path.push_back(other);
            moved = true;
          }
          break;
        }
      }
      return path;
    };
    const int x = a_.sorting.tet_prism[t];
    const bool prism_tet = a_.sorting.labels[t] == kLabel54 && wall(x, pair) != nullptr;
    // Open paths first (from their lowest end, for determinism), then cycles.
    std::vector<int> ends;
    for (const auto& s : segs)
      for (int v : s)
        if (degree(v) == 1) ends.push_back(v);
    std::sort(ends.begin(), ends.end());
    for (int e : ends) {
      bool fresh = false;
      for (std::size_t k = 0; k < segs.size(); ++k)
        fresh |= !used[k] && (segs[k][0] == e || segs[k][1] == e);
      if (!fresh) continue;
      std::vector<int> path = walk(e);
      if (prism_tet && is_centre(path.front()) && is_centre(path.back())) {
        emit_polygon(path, pair, t);  // closed along the prism's centre line
      } else {
        const int c = tet_centre(t);
        for (std::size_t k = 0; k + 1 < path.size(); ++k)
          out_.add_triangle({c, path[k], path[k + 1]}, pair, t);
      }
    }
    for (std::size_t k = 0; k < segs.size(); ++k)
      if (!used[k]) emit_polygon(walk(segs[k][0]), pair, t);
  }

  void emit_polygon(const std::vector<int>& poly, int pair, int t) {
    const std::size_t n = poly.size();
    if (n < 3) return;
    if (n == 4) {
      out_.add_quad({poly[0], poly[1], poly[2], poly[3]}, pair, t);
      return;
    }
    for (std::size_t k = 1; k + 1 < n; ++k)
      out_.add_triangle({poly[0], poly[k], poly[k + 1]}, pair, t);
  }

  const Analysis& a_;
  SurfaceRelations rel_;
  Abstraction out_;
  std::unordered_map<std::uint64_t, int> rungs_;                   // rung edge → vertex
  std::unordered_map<FaceKey, int, FaceKeyHash> centres_;          // face → centroid vertex
  std::unordered_map<std::uint64_t, int> duct_centres_;            // duct wall edge → vertex
  std::unordered_map<int, int> tet_centres_;                       // tet → centroid vertex
  std::unordered_map<FaceKey, SectionRef, FaceKeyHash> sections_;  // cross-section → prism, index
  std::unordered_map<FaceKey, std::vector<WallTrace>, FaceKeyHash> wall_faces_;
  std::vector<std::vector<Wall>> walls_;        // per prism
  std::vector<std::array<int, 2>> duct_slots_;  // per prism: shared wall slots
  std::vector<int> mid_pair_;  // per tet: the pair whose mid-mesh it carries, or -1
  std::vector<int> visited_;   // per tet: the last pair that reached it
};

}  // namespace

Abstraction extend_midmeshes(const Analysis& analysis, Abstraction mid) {
  return Extender(analysis, std::move(mid)).run();
}

}  // namespace hexsort
