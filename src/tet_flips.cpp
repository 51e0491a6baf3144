#include "tet_flips.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "geometry.h"
#include "repair.h"

namespace hexsort {
namespace {

double distance(const Vec3& a, const Vec3& b) {
  const Vec3 d = sub(a, b);
  return std::sqrt(dot(d, d));
}

// What every run of one pass starts from: the sorting's sound patches and,
// per surface edge slot, the 54/34-tets on it. Computed once a pass, since
// the bisection runs the pass again from the same mesh and sorting.
struct PassStart {
  // `slots`: those of `mesh`'s tets where known (the sorting's).
  PassStart(const TetMesh& mesh, const SurfaceTopology& topology, const Sorting& sorting,
            const TetSurfaceSlots& slots)
      : topology(topology), sorting(sorting), rail_count(topology.edges.slots(), 0) {
    for (const Patch& p : sorting.patches)
      keep.push_back(p.kind != PatchKind::kCaptive && p.triangles.size() >= 3);
    const bool known = slots.known.size() == mesh.tets.size();
    for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
      const int label = sorting.labels[t];
      if (label != kLabel54 && label != kLabel34) continue;
      const std::array<int, 6> edges =
          known && slots.known[t] ? slots.edges[t] : topology.edges.tet_slots(mesh.tets[t]);
      for (int edge : edges)
        if (edge >= 0) ++rail_count[edge];
    }
  }
  const SurfaceTopology& topology;
  const Sorting& sorting;  // of the mesh the pass starts from
  std::vector<char> keep;  // per patch: sound (not captive, three faces or more)
  std::vector<int> rail_count;
};

// `to` becomes a copy of `from` with room for the tets a pass of flips adds,
// so that the first ones do not move the whole mesh.
void copy_with_room(const TetMesh& from, TetMesh& to) {
  const std::size_t room = from.tets.size() + from.tets.size() / 8 + 64;
  to.vertices = from.vertices;
  to.input_vertices = from.input_vertices;
  to.tets.clear();
  to.tets.reserve(room);
  to.tets.assign(from.tets.begin(), from.tets.end());
  to.neighbours.clear();
  to.neighbours.reserve(room);
  to.neighbours.assign(from.neighbours.begin(), from.neighbours.end());
}

// The in-place flips of one pass, with dead slots compacted at the end and
// each flip undoable until the next one.
class Flipper {
 public:
  Flipper(TetMesh& mesh, const PassStart& start, const TetFlipOptions& options)
      : m_(mesh),
        options_(options),
        start_(start),
        edges_(start.topology.edges),
        rail_count_(start.rail_count),
        touched_initial_(edges_.slots(), -1),
        alive_(m_.tets.size(), 1),
        labels_(start.sorting.labels) {  // the sorting's labels are those of this mesh
    alive_.reserve(m_.tets.capacity());
    labels_.reserve(m_.tets.capacity());
  }

  int flips_23 = 0, flips_32 = 0;

  bool alive(int t) const { return alive_[t] != 0; }

  // One flip: the tets it removes and the ones it puts in their place.
  struct Flip {
    std::vector<int> old;
    std::vector<Tet> made;
    bool two_three = true;
  };

  // The valid flips at tet t: 2-3 through each of its inner faces, 3-2 about
  // each inner edge with three tets around it.
  std::vector<Flip> flips_at(int t) const {
    std::vector<Flip> out;
    if (t < 0 || !alive_[t]) return out;
    Flip f;
    // Moved out: a flip that passes sets every field of `f` anew.
    for (int i = 0; i < 4; ++i)
      if (flip_23(t, i, f)) out.push_back(std::move(f));
    for (int e = 0; e < 6; ++e)
      if (flip_32(t, e, f)) out.push_back(std::move(f));
    return out;
  }

  // Flips around `seed`, up to options.depth in a row, keeping the first
  // sequence that leaves fewer small prisms; true when one was kept.
  bool improve_at(int seed) {
    std::vector<int> sites = {seed};
    for (int n : m_.neighbours[seed])
      if (n >= 0) sites.push_back(n);
    tried_ = 0;
    for (int site : sites) {
      forget_touched();
      if (search(site, 0, options_.depth)) return true;
    }
    return false;
  }

  // A hash of the positions of the live tets within `hops` face steps of t
  // (order-free): the same neighbourhood gives the same hash whatever the
  // numbering of its vertices and tets.
  std::uint64_t neighbourhood(int t, int hops) const {
    std::vector<int> near = {t};
    for (std::size_t begin = 0; hops-- > 0;) {
      const std::size_t end = near.size();
      for (std::size_t i = begin; i < end; ++i)
        for (int n : m_.neighbours[near[i]])
          if (n >= 0 && alive_[n] && std::find(near.begin(), near.end(), n) == near.end())
            near.push_back(n);
      begin = end;
    }
    std::vector<std::uint64_t> keys;
    keys.reserve(near.size());
    for (int q : near) {
      std::array<std::uint64_t, 4> v;
      for (int k = 0; k < 4; ++k) v[k] = coordinates_hash(m_.vertices[m_.tets[q][k]]);
      std::sort(v.begin(), v.end());
      std::uint64_t h = 0;
      for (std::uint64_t x : v) h = mix_bits(h ^ x);
      keys.push_back(h);
    }
    std::sort(keys.begin(), keys.end());
    std::uint64_t h = keys.size();
    for (std::uint64_t k : keys) h = mix_bits(h ^ k);
    return h;
  }

  // Writes the live tets back, renumbered, with their neighbours; returns
  // each one's index before.
  std::vector<int> compact() {
    std::vector<int> id(m_.tets.size(), -1);
    int next = 0;
    for (std::size_t t = 0; t < m_.tets.size(); ++t)
      if (alive_[t]) id[t] = next++;
    TetMesh out;
    out.vertices = std::move(m_.vertices);
    out.input_vertices = m_.input_vertices;
    out.tets.reserve(next);
    out.neighbours.reserve(next);
    std::vector<int> before;
    before.reserve(next);
    for (std::size_t t = 0; t < m_.tets.size(); ++t) {
      if (!alive_[t]) continue;
      out.tets.push_back(m_.tets[t]);
      Tet nb = m_.neighbours[t];
      for (int& x : nb) x = x >= 0 ? id[x] : -1;
      out.neighbours.push_back(nb);
      before.push_back(static_cast<int>(t));
    }
    m_ = std::move(out);
    return before;
  }

 private:
  // The index of surface edge (a, b), or -1 when it is not one.
  int surface_edge(int a, int b) const { return edges_.find(a, b); }
  bool exposed(int a, int b) const { return surface_edge(a, b) >= 0; }

  double volume(const Tet& t) const {
    return orient3d(m_.vertices[t[0]], m_.vertices[t[1]], m_.vertices[t[2]], m_.vertices[t[3]]);
  }

  int label(int t) const {
    return tet_label(m_.tets[t], m_.neighbours[t], [this](int a, int b) { return exposed(a, b); });
  }

  bool prism_label(int t) const { return labels_[t] == kLabel54 || labels_[t] == kLabel34; }

  bool cross_section_face(int t, int i) const {
    const Tri f = tet_face(m_.tets[t], i);
    return !exposed(f[0], f[1]) && !exposed(f[1], f[2]) && !exposed(f[2], f[0]);
  }

  // The five points lie near one sphere: the fifth within the tolerance of the
  // circumsphere of the first four.
  bool cospherical(const Tet& four, int fifth) const {
    Vec3 c;
    double r;
    const auto& v = m_.vertices;
    if (!circumsphere(v[four[0]], v[four[1]], v[four[2]], v[four[3]], c, r)) return false;
    return std::fabs(distance(v[fifth], c) - r) <= options_.cosphere_tolerance * r;
  }

  // Orients every tet positively, as constrained_delaunay leaves them; false
  // when one is too flat or when they disagree (the flip's region is not convex).
  bool orient_all(std::vector<Tet>& made) const {
    int sign = 0;
    for (Tet& t : made) {
      const double vol = volume(t);
      double longest = 0;
      for (const auto& e : kTetEdges)
        longest = std::max(longest, distance(m_.vertices[t[e[0]]], m_.vertices[t[e[1]]]));
      if (std::fabs(vol) <= options_.min_volume_relative * longest * longest * longest)
        return false;
      const int s = vol > 0 ? 1 : -1;
      if (sign == 0) sign = s;
      if (s != sign) return false;
    }
    if (sign < 0)
      for (Tet& t : made) std::swap(t[0], t[1]);
    return true;
  }

  // The three tets around the interior edge (a, b), starting at t, and the
  // vertices opposite it in the same order; false when the walk meets the
  // surface or the edge has another number of tets (a 3-2 flip needs three).
  bool three_around_edge(int t, int a, int b, std::array<int, 3>& ring,
                         std::array<int, 3>& around) const {
    int cur = t;
    int from = -1;
    for (int step = 0; step < 3; ++step) {
      ring[step] = cur;
      const Tet& q = m_.tets[cur];
      int others[2], no = 0;
      for (int v : q)
        if (v != a && v != b) others[no++] = v;
      // Leave through the face that holds a, b and the vertex not shared with
      // the tet we came from.
      int keep = others[0], drop = others[1];
      if (from >= 0) {
        bool first_shared = false;
        for (int v : m_.tets[from]) first_shared |= v == others[0];
        if (first_shared) std::swap(keep, drop);
      }
      // keep: the vertex on the face we leave through; drop: the one opposite it.
      around[step] = drop;
      int face = -1;
      for (int i = 0; i < 4; ++i)
        if (q[i] == drop) face = i;
      const int next = m_.neighbours[cur][face];
      if (next < 0) return false;
      from = cur;
      cur = next;
      if (cur == t) return step == 2;
    }
    return false;
  }

  // Distinct prisms of fewer than three tets (components of 54/34-tets through
  // cross-section faces, as the sorting builds them) with a tet in `region`.
  int small_prisms_touching(const std::vector<int>& region) {
    std::vector<int>&small = small_, &seen = seen_, &stack = stack_;
    small.clear();
    for (int s : region) {
      if (s < 0 || !alive_[s] || !prism_label(s)) continue;
      seen.assign(1, s);
      stack.assign(1, s);
      bool big = false;
      while (!stack.empty() && !big) {
        const int t = stack.back();
        stack.pop_back();
        for (int i = 0; i < 4 && !big; ++i) {
          const int n = m_.neighbours[t][i];
          if (n < 0 || !prism_label(n) || !cross_section_face(t, i)) continue;
          if (std::find(seen.begin(), seen.end(), n) != seen.end()) continue;
          seen.push_back(n);
          stack.push_back(n);
          big = seen.size() >= 3;
        }
      }
      if (big) continue;
      const int id = *std::min_element(seen.begin(), seen.end());
      if (std::find(small.begin(), small.end(), id) == small.end()) small.push_back(id);
    }
    return static_cast<int>(small.size());
  }

  // Depth-first: a flip at `site`, then (depth allowing) flips at the tets it
  // made; keeps the first sequence whose total change is negative.
  bool search(int site, int delta, int depth) {
    for (const Flip& f : flips_at(site)) {
      if (++tried_ > options_.max_tries_per_seed) return false;
      Undo u = apply(f);
      if (delta + u.delta < 0 && !merges_patches()) {
        (f.two_three ? flips_23 : flips_32)++;
        return true;
      }
      if (depth > 1)
        for (int made : u.ids)
          if (search(made, delta + u.delta, depth - 1)) {
            (f.two_three ? flips_23 : flips_32)++;
            return true;
          }
      undo(u);
    }
    return false;
  }

  bool flip_23(int t, int i, Flip& flip) const {
    const int n = m_.neighbours[t][i];
    if (n < 0) return false;
    const Tri f = tet_face(m_.tets[t], i);
    const int d = m_.tets[t][i];
    int e = -1;
    for (int v : m_.tets[n])
      if (v != f[0] && v != f[1] && v != f[2]) e = v;
    if (e < 0 || exposed(d, e) || !cospherical(m_.tets[t], e)) return false;
    flip.old = {t, n};
    flip.made.clear();
    for (int k = 0; k < 3; ++k) flip.made.push_back({f[k], f[(k + 1) % 3], d, e});
    flip.two_three = true;
    return orient_all(flip.made);
  }

  bool flip_32(int t, int edge, Flip& flip) const {
    const Tet& tet = m_.tets[t];
    const int a = tet[kTetEdges[edge][0]], b = tet[kTetEdges[edge][1]];
    if (exposed(a, b)) return false;
    std::array<int, 3> ring, around;
    if (!three_around_edge(t, a, b, ring, around)) return false;
    if (!cospherical({around[0], around[1], around[2], a}, b)) return false;
    // a and b lie on either side of (p, q, r): swapping p and q in the second
    // tet gives both the same sign when the flip is valid.
    flip.old.assign(ring.begin(), ring.end());
    flip.made = {{around[0], around[1], around[2], a}, {around[1], around[0], around[2], b}};
    flip.two_three = false;
    return orient_all(flip.made);
  }

  // What apply() changed, and by how much it changed the small-prism count.
  struct Undo {
    struct Saved {
      int id;
      Tet tet, neighbours;
      int label;
    };
    std::vector<Saved> saved;
    std::vector<std::pair<int, Tet>> saved_outer;
    std::size_t size_before = 0;
    std::vector<int> ids;
    int delta = 0;
  };

  // Replaces the flip's old tets by its new ones (same outer faces).
  Undo apply(const Flip& flip) {
    const std::vector<int>& old = flip.old;
    Undo u;
    // The outer faces of the region (at most 4 per old tet), with the tet
    // outside and the old tet inside; linear scans beat hashing at this size.
    std::vector<Outer>& outer = outer_;
    outer.clear();
    std::vector<int>& region = region_;
    region.assign(old.begin(), old.end());
    for (int o : old)
      for (int k = 0; k < 4; ++k) {
        const int nb = m_.neighbours[o][k];
        if (std::find(old.begin(), old.end(), nb) != old.end()) continue;
        outer.push_back({face_key(tet_face(m_.tets[o], k)), nb, o});
        region.push_back(nb);
      }
    const int before = small_prisms_touching(region);
    u.saved.reserve(old.size());
    u.saved_outer.reserve(outer.size());
    u.ids.reserve(flip.made.size());
    for (int o : old) u.saved.push_back({o, m_.tets[o], m_.neighbours[o], labels_[o]});
    for (const Outer& f : outer)
      if (f.outside >= 0) u.saved_outer.push_back({f.outside, m_.neighbours[f.outside]});
    u.size_before = m_.tets.size();

    for (std::size_t j = 0; j < flip.made.size(); ++j) {
      if (j < old.size()) {
        u.ids.push_back(old[j]);
      } else {
        u.ids.push_back(static_cast<int>(m_.tets.size()));
        m_.tets.push_back({});
        m_.neighbours.push_back({-1, -1, -1, -1});
        labels_.push_back(0);
        alive_.push_back(1);
      }
    }
    for (std::size_t j = flip.made.size(); j < old.size(); ++j) alive_[old[j]] = 0;
    for (std::size_t j = 0; j < flip.made.size(); ++j) m_.tets[u.ids[j]] = flip.made[j];
    std::vector<Inner>& inner = inner_;
    inner.clear();
    for (int id : u.ids)
      for (int k = 0; k < 4; ++k) {
        const FaceKey key = face_key(tet_face(m_.tets[id], k));
        auto it = std::find_if(outer.begin(), outer.end(),
                               [&](const Outer& f) { return same_key(f.key, key); });
        if (it != outer.end()) {
          const int nb = it->outside;
          m_.neighbours[id][k] = nb;
          if (nb >= 0)
            for (int kk = 0; kk < 4; ++kk)
              if (m_.neighbours[nb][kk] == it->inside &&
                  same_key(face_key(tet_face(m_.tets[nb], kk)), key))
                m_.neighbours[nb][kk] = id;
          continue;
        }
        auto jt = std::find_if(inner.begin(), inner.end(),
                               [&](const Inner& f) { return same_key(f.key, key); });
        if (jt == inner.end()) {
          inner.push_back({key, id, k});
        } else {
          m_.neighbours[id][k] = jt->tet;
          m_.neighbours[jt->tet][jt->face] = id;
        }
      }
    for (int o : old) count_rails(o, -1);
    for (int id : u.ids) labels_[id] = label(id);
    for (int id : u.ids) count_rails(id, +1);
    region.assign(u.ids.begin(), u.ids.end());  // now the region after the flip
    for (const Outer& f : outer) region.push_back(f.outside);
    u.delta = small_prisms_touching(region) - before;
    return u;
  }

  void undo(const Undo& u) {
    for (int id : u.ids) count_rails(id, -1);
    for (const auto& s : u.saved) {
      m_.tets[s.id] = s.tet;
      m_.neighbours[s.id] = s.neighbours;
      labels_[s.id] = s.label;
      alive_[s.id] = 1;
    }
    for (const auto& s : u.saved) count_rails(s.id, +1);
    for (const auto& [id, nb] : u.saved_outer) m_.neighbours[id] = nb;
    m_.tets.resize(u.size_before);
    m_.neighbours.resize(u.size_before);
    labels_.resize(u.size_before);
    alive_.resize(u.size_before);
  }

  // Rail edges are the exposed edges of 54/34-tets: `sign` adds or removes
  // tet t's, noting the count each edge had when the search first touched it.
  void count_rails(int t, int sign) {
    if (!prism_label(t)) return;
    for (int edge : edges_.tet_slots(m_.tets[t])) {
      if (edge < 0) continue;
      if (touched_initial_[edge] < 0) {
        touched_initial_[edge] = rail_count_[edge];
        touched_.push_back(edge);
      }
      rail_count_[edge] += sign;
    }
  }

  // The flips since the search began took the last prism tet off a rail edge
  // between two sound patches (paired or edge patches of three faces or
  // more): they would merge, and the sorting would lose structure that the
  // local count of small prisms does not see. A captive or tiny patch may
  // merge into its neighbour: that is the repair.
  bool merges_patches() const {
    for (int edge : touched_) {
      if (touched_initial_[edge] == 0 || rail_count_[edge] > 0) continue;
      const auto& faces = start_.topology.edge_faces[edge];
      const int p0 = start_.sorting.triangle_patch[faces[0]];
      const int p1 = start_.sorting.triangle_patch[faces[1]];
      if (p0 != p1 && start_.keep[p0] && start_.keep[p1]) return true;
    }
    return false;
  }

  void forget_touched() {
    for (int edge : touched_) touched_initial_[edge] = -1;
    touched_.clear();
  }

  TetMesh& m_;
  const TetFlipOptions& options_;
  int tried_ = 0;           // flips tried from the current seed
  const PassStart& start_;
  const SurfaceEdgeIndex& edges_;               // surface edges by their lower vertex
  std::vector<int> rail_count_;                 // per surface edge: 54/34-tets on it
  std::vector<int> touched_initial_;            // its count when the search first touched it
  std::vector<int> touched_;                    // the edges touched since the search began
  std::vector<char> alive_;
  std::vector<int> labels_;
  // Scratch of apply() and small_prisms_touching(), kept for their capacity
  // (neither calls itself, and the search calls them 200,000 times on rocker).
  // apply's outer faces of the region (at most 4 per old tet) with the tet
  // outside and the old tet inside, and its new tets' faces met once so far.
  struct Outer {
    FaceKey key;
    int outside, inside;
  };
  struct Inner {
    FaceKey key;
    int tet, face;
  };
  std::vector<Outer> outer_;
  std::vector<Inner> inner_;
  std::vector<int> region_, small_, seen_, stack_;
};

}  // namespace

TetFlipInfo flip_small_prisms(TetMesh& tets, const SurfaceMesh& surface, Sorting& sorting,
                              const SortingOptions& sorting_options, const TetFlipOptions& options,
                              FlipMemo* memo) {
  return flip_small_prisms(tets, surface, SurfaceTopology(surface, tets.vertices.size()), sorting,
                           sorting_options, options, memo);
}

TetFlipInfo flip_small_prisms(TetMesh& tets, const SurfaceMesh& surface,
                              const SurfaceTopology& topology, Sorting& sorting,
                              const SortingOptions& sorting_options, const TetFlipOptions& options,
                              FlipMemo* memo, TetSurfaceSlots* slots) {
  TetSurfaceSlots own;
  TetSurfaceSlots& start_slots = slots ? *slots : own;  // those of `tets`, when known
  // The slots of a pass's mesh: those of the tets it kept as they were (by
  // their index before the compaction), the rest to be found by the sorting.
  const auto slots_after = [&](const TetMesh& out, const std::vector<int>& before) {
    TetSurfaceSlots after;
    const std::size_t n = out.tets.size();
    after.edges.resize(n);
    after.faces.resize(n);
    after.known.assign(n, 0);
    const bool have = start_slots.known.size() == tets.tets.size();
    for (std::size_t j = 0; have && j < n; ++j) {
      const int o = before[j];
      if (static_cast<std::size_t>(o) >= tets.tets.size() || !start_slots.known[o] ||
          !same_tet(out.tets[j], tets.tets[o]))
        continue;
      after.edges[j] = start_slots.edges[o];
      after.faces[j] = start_slots.faces[o];
      after.known[j] = 1;
    }
    return after;
  };
  TetFlipInfo info;
  DegeneracyScore left = degeneracy_score(sorting);
  for (int pass = 0; pass < options.max_passes && left.repairable > 0; ++pass) {
    std::vector<int> seeds;
    for (const PrimaryPrism& p : sorting.primary_prisms)
      if (p.tets.size() < 3) seeds.insert(seeds.end(), p.tets.begin(), p.tets.end());
    if (seeds.empty()) break;
    ++info.passes;
    // The pass with at most `limit` flip sequences, on a copy of the mesh;
    // `which` receives the seed of each sequence kept.
    std::vector<char> banned(tets.tets.size(), 0), skipped(tets.tets.size(), 0);
    const PassStart start(tets, topology, sorting, start_slots);
    const auto run = [&](int limit, TetMesh& out, int& f23, int& f32, std::vector<int>* which,
                         TetSurfaceSlots& out_slots) {
      copy_with_room(tets, out);
      Flipper flipper(out, start, options);
      int kept = 0;
      for (int t : seeds) {
        if (kept >= limit) break;
        if (banned[t] || !flipper.alive(t)) continue;
        // Only the full run of a pass reads and writes the memo; the
        // bisection's shorter runs replay it, skipping the seeds it skipped.
        if (!which && skipped[t]) continue;
        const std::uint64_t key = memo && which ? flipper.neighbourhood(t, memo->hops) : 0;
        if (memo && which && memo->failed.count(key)) {
          skipped[t] = 1;
          ++info.remembered;
          continue;
        }
        if (which) ++info.searched;
        if (!flipper.improve_at(t)) {
          if (memo && which) memo->failed.insert(key);
          continue;
        }
        ++kept;
        if (which) which->push_back(t);
      }
      if (kept > 0) out_slots = slots_after(out, flipper.compact());  // else the run is dropped
      f23 = flipper.flips_23;
      f32 = flipper.flips_32;
      return kept;
    };
    const auto acceptable = [&](const Sorting& s) { return degeneracy_score(s) < left; };
    TetMesh trial;
    TetSurfaceSlots trial_slots;
    Sorting next;
    int f23 = 0, f32 = 0;
    bool found = false;
    for (int attempt = 0; attempt < options.max_bans_per_pass && !found; ++attempt) {
      std::vector<int> which;
      std::fill(skipped.begin(), skipped.end(), 0);
      const int kept = run(std::numeric_limits<int>::max(), trial, f23, f32, &which, trial_slots);
      if (kept == 0) break;
      next = sort_tets(trial, surface, topology, sorting_options, trial_slots);
      if (acceptable(next)) {
        found = true;
        break;
      }
      // Some flip broke what the local count does not see (a patch, a rail):
      // find the first sequence after which the pass stops being acceptable
      // (bisection) and ban its seed.
      int lo = 0, hi = kept;  // the first bad prefix length is in (lo, hi]
      while (hi - lo > 1) {
        const int mid = (lo + hi) / 2;
        TetMesh m;
        TetSurfaceSlots m_slots;
        int m23 = 0, m32 = 0;
        run(mid, m, m23, m32, nullptr, m_slots);
        if (acceptable(sort_tets(m, surface, topology, sorting_options, m_slots)))
          lo = mid;
        else
          hi = mid;
      }
      banned[which[hi - 1]] = 1;
      ++info.bans;
    }
    if (!found) break;
    tets = std::move(trial);
    start_slots = std::move(trial_slots);
    info.flips_23 += f23;
    info.flips_32 += f32;
    sorting = std::move(next);
    left = degeneracy_score(sorting);
  }
  return info;
}

}  // namespace hexsort
