#include "sorting.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <future>
#include <numbers>
#include <numeric>
#include <set>
#include <unordered_map>

#include "geometry.h"
#include "sheet_split.h"
#include "union_find.h"

namespace hexsort {

int tet_label_of(unsigned exposed_edges, const Tet& neighbours) {
  int internal_faces = 0;
  for (int n : neighbours) internal_faces += n >= 0;
  const int internal_edges = 6 - std::popcount(exposed_edges & 63u);
  int label = 10 * internal_edges + internal_faces;
  if (label == kLabel44) {  // a saddle when its two exposed edges share a vertex
    const int first = std::countr_zero(exposed_edges);
    const int second = std::countr_zero(exposed_edges & (exposed_edges - 1));
    const int* a = kTetEdges[first];
    const int* b = kTetEdges[second];
    if (a[0] == b[0] || a[0] == b[1] || a[1] == b[0] || a[1] == b[1]) label = kLabel144;
  }
  return label;
}

std::string label_name(int label) {
  char name[16];
  std::snprintf(name, sizeof name, "%02d", label);
  return name;
}

const char* prism_kind_name(PrismKind kind) {
  switch (kind) {
    case PrismKind::kRegular:
      return "regular";
    case PrismKind::kLoop:
      return "loop";
    case PrismKind::kDegenerate:
      return "degenerate";
    case PrismKind::kKnife:
      return "knife";
    case PrismKind::kIrregular:
      break;
  }
  return "irregular";
}

const char* patch_kind_name(PatchKind kind) {
  switch (kind) {
    case PatchKind::kExtrusion:
      return "extrusion";
    case PatchKind::kEdge:
      return "edge";
    case PatchKind::kCaptive:
      break;
  }
  return "captive";
}

std::vector<std::pair<int, int>> rail_edges(const Rail& rail) {
  const auto& v = rail.vertices;
  const std::size_t n = rail.closed ? v.size() : (v.empty() ? 0 : v.size() - 1);
  std::vector<std::pair<int, int>> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int a = v[i], b = v[(i + 1) % v.size()];
    out.push_back({std::min(a, b), std::max(a, b)});
  }
  return out;
}

std::map<std::pair<int, int>, std::vector<std::pair<int, int>>> shared_rail_edges(
    const std::vector<Rail>& rails) {
  // (edge, rail) for every rail edge, by edge, each edge's rails in rail order.
  std::vector<std::pair<std::pair<int, int>, int>> rails_at;
  for (std::size_t r = 0; r < rails.size(); ++r)
    for (const auto& e : rail_edges(rails[r])) rails_at.push_back({e, static_cast<int>(r)});
  std::stable_sort(rails_at.begin(), rails_at.end(),
                   [](const auto& x, const auto& y) { return x.first < y.first; });
  std::map<std::pair<int, int>, std::vector<std::pair<int, int>>> shared;
  for (std::size_t begin = 0, end; begin < rails_at.size(); begin = end) {
    const std::pair<int, int> edge = rails_at[begin].first;
    for (end = begin + 1; end < rails_at.size() && rails_at[end].first == edge;) ++end;
    for (std::size_t i = begin; i < end; ++i)
      for (std::size_t j = i + 1; j < end; ++j) {
        const int a = rails_at[i].second, b = rails_at[j].second;
        if (rails[a].prism == rails[b].prism) continue;
        shared[{std::min(a, b), std::max(a, b)}].push_back(edge);
      }
  }
  return shared;
}

bool fused_stretch(int shared, const Rail& a, const Rail& b) {
  const int shorter = static_cast<int>(std::min(rail_edges(a).size(), rail_edges(b).size()));
  return 2 * shared < shorter;
}

std::vector<char> prism_end_vertices(const TetMesh& tets, const std::vector<int>& labels,
                                     std::size_t num_vertices) {
  std::vector<char> end(num_vertices, 0);
  for (std::size_t t = 0; t < tets.tets.size() && t < labels.size(); ++t)
    if (labels[t] == kLabel64 || labels[t] == kLabel34 || labels[t] == kLabel144)
      for (int v : tets.tets[t])
        if (v >= 0 && static_cast<std::size_t>(v) < num_vertices) end[v] = 1;
  return end;
}

namespace {

// A vertex's patch so far (-1 none yet, -2 several) once it is seen in patch p.
int add_vertex_patch(int so_far, int p) {
  return so_far == -1 || so_far == p ? p : -2;
}

}  // namespace

std::vector<int> vertex_patches(const SurfaceMesh& surface, const Sorting& s) {
  std::vector<int> patch(surface.vertices.size(), -1);
  for (std::size_t f = 0; f < surface.triangles.size() && f < s.triangle_patch.size(); ++f)
    for (int v : surface.triangles[f]) patch[v] = add_vertex_patch(patch[v], s.triangle_patch[f]);
  return patch;
}

namespace {

// Twice the area of triangle f of `m`, along its normal.
Vec3 doubled_area_vector(const SurfaceMesh& m, std::size_t f) {
  return hexsort::doubled_area_vector(m.vertices, m.triangles[f]);
}

// The area of each patch of `s` on `m` (the surface it sorted, any frame).
std::vector<double> patch_areas(const SurfaceMesh& m, const Sorting& s) {
  std::vector<double> area(s.patches.size(), 0.0);
  for (std::size_t f = 0; f < m.triangles.size() && f < s.triangle_patch.size(); ++f) {
    const int p = s.triangle_patch[f];
    if (p < 0 || static_cast<std::size_t>(p) >= area.size()) continue;
    const Vec3 n = doubled_area_vector(m, f);
    area[p] += 0.5 * std::sqrt(dot(n, n));
  }
  return area;
}

// Counts of 64-bit keys, for many updates to few distinct keys: open
// addressing, grown at half load. ~0 is never a key.
class KeyCounter {
 public:
  void add(std::uint64_t key) {
    if (2 * (used_ + 1) > keys_.size()) grow();
    std::size_t i = slot_of(key);
    if (keys_[i] == kEmpty) keys_[i] = key, ++used_;
    ++counts_[i];
  }
  // (key, count), by key.
  std::vector<std::pair<std::uint64_t, int>> sorted() const {
    std::vector<std::pair<std::uint64_t, int>> out;
    out.reserve(used_);
    for (std::size_t i = 0; i < keys_.size(); ++i)
      if (keys_[i] != kEmpty) out.push_back({keys_[i], counts_[i]});
    std::sort(out.begin(), out.end());
    return out;
  }

 private:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};
  std::size_t slot_of(std::uint64_t key) const {
    const std::size_t mask = keys_.size() - 1;
    std::size_t i = static_cast<std::size_t>(mix_bits(key)) & mask;
    while (keys_[i] != kEmpty && keys_[i] != key) i = (i + 1) & mask;
    return i;
  }
  void grow() {
    std::vector<std::uint64_t> keys = std::move(keys_);
    std::vector<int> counts = std::move(counts_);
    keys_.assign(std::max<std::size_t>(64, 2 * keys.size()), kEmpty);
    counts_.assign(keys_.size(), 0);
    for (std::size_t i = 0; i < keys.size(); ++i)
      if (keys[i] != kEmpty) {
        const std::size_t j = slot_of(keys[i]);
        keys_[j] = keys[i];
        counts_[j] = counts[i];
      }
  }
  std::vector<std::uint64_t> keys_;
  std::vector<int> counts_;
  std::size_t used_ = 0;
};

int local_index(const Tet& t, int v) {
  for (int i = 0; i < 4; ++i)
    if (t[i] == v) return i;
  return -1;
}

// Everything the sorting derives, in order; one object so the steps share state.
class Sorter {
 public:
  Sorter(const TetMesh& mesh, const SurfaceMesh& surface, const SurfaceTopology& topology,
         const SortingOptions& options, TetSurfaceSlots* slots)
      : slots_(slots ? *slots : own_slots_),
        mesh_(mesh),
        surface_(surface),
        options_(options),
        surface_edges_(topology.edges),
        edge_faces_(topology.edge_faces),
        triangle_edge_slot_(topology.triangle_edge_slot),
        triangle_across_(topology.triangle_across),
        triangle_area_(topology.triangle_area),
        triangle_normal_(topology.triangle_normal),
        vertex_triangles_(topology.vertex_triangles) {}

  Sorting run() {
    label_tets();
    find_prisms();
    if (options_.drop_lone_34_tets) drop_lone_34_tets();
    partition_patches();
    find_shared_rails();
    classify_patches({});
    find_partners_by_facing();
    find_secondary_prisms();
    find_ducts();
    if (options_.tet_blocks) assign_blocks();
    count_degeneracies();
    return std::move(out_);
  }

 private:
  bool exposed(int a, int b) const { return surface_edges_.find(a, b) >= 0; }
  // exposed(a, b) for vertices a and b of tet t, read from its edge bits.
  bool exposed_in(int t, int a, int b) const {
    const int i = local_index(mesh_.tets[t], a), j = local_index(mesh_.tets[t], b);
    if (i < 0 || j < 0 || i == j) return exposed(a, b);
    return (exposed_edges_[t] >> kTetEdgeBetween[i][j]) & 1u;
  }

  // The surface triangle that is face i of tet t, or -1.
  int face_triangle(std::size_t t, int i) const { return slots_.faces[t][i]; }

  // The surface edge slot of edge kTetEdges[e] of tet t, or -1 (an internal edge).
  int edge_slot(std::size_t t, int e) const { return slots_.edges[t][e]; }

  // Step 4.2.3: labels from internal edge and face counts. Each tet's are its
  // own, so the upper half of a large mesh's tets is labelled on a second
  // thread (SortingOptions::two_thread_labels_from; below it a thread costs
  // more than it saves).
  // The same walk notes what the joins and the facing read later, so that
  // they need not go over every tet again: each 33-tet's apex (on its
  // surface face) and each 44-tet's two exposed edges.
  void label_tets() {
    const std::size_t nt = mesh_.tets.size();
    if (slots_.edges.size() != nt || slots_.faces.size() != nt || slots_.known.size() != nt) {
      slots_.edges.resize(nt);
      slots_.faces.resize(nt);
      slots_.known.assign(nt, 0);
    }
    out_.labels.resize(nt);
    exposed_edges_.resize(nt);
    apex_.assign(surface_.triangles.size(), -1);
    Labelled all;
    if (options_.two_thread_labels_from == 0 || nt < options_.two_thread_labels_from) {
      label_range(0, nt, all);
    } else {
      // Room made here: the other thread then never allocates, and glibc
      // gives it no heap of its own to keep (rocker: +30 MB peak otherwise).
      Labelled other;
      other.exposed_44.reserve(nt - nt / 2);
      std::future<void> upper =
          std::async(std::launch::async, [this, nt, &other] { label_range(nt / 2, nt, other); });
      label_range(0, nt / 2, all);
      upper.get();
      for (std::size_t label = 0; label < all.counts.size(); ++label)
        all.counts[label] += other.counts[label];
      all.exposed_44.insert(all.exposed_44.end(), other.exposed_44.begin(), other.exposed_44.end());
    }
    for (int label = 0; label <= kLabel144; ++label)
      if (all.counts[label] > 0) out_.histogram[label] = all.counts[label];
    exposed_44_ = std::move(all.exposed_44);
  }

  struct Labelled {
    std::array<int, kLabel144 + 1> counts{};     // per label (at most 144)
    std::vector<std::array<int, 2>> exposed_44;  // per 44-tet, in tet order
  };

  // The slots of tet t: its edges' in one scan of its vertices' edges; a face
  // on the surface is the triangle on one of its edges that has its third
  // vertex (the first such, as a search by vertices finds).
  void find_slots(std::size_t t) {
    // Per face (opposite vertex i): one of its edges (kTetEdges) and its third vertex.
    static constexpr int kFaceEdge[4] = {3, 1, 0, 0}, kFaceThird[4] = {3, 3, 3, 2};
    const Tet& tet = mesh_.tets[t];
    const std::array<int, 6> slots = surface_edges_.tet_slots(tet);
    slots_.edges[t] = slots;
    std::array<int, 4>& faces = slots_.faces[t];
    faces = {-1, -1, -1, -1};
    for (int i = 0; i < 4; ++i) {
      const int slot = slots[kFaceEdge[i]];
      if (mesh_.neighbours[t][i] >= 0 || slot < 0) continue;
      const int third = tet[kFaceThird[i]];
      for (int f : edge_faces_[slot]) {
        if (f < 0) continue;
        const Tri& tri = surface_.triangles[f];
        if (tri[0] == third || tri[1] == third || tri[2] == third) {
          faces[i] = f;
          break;
        }
      }
    }
    slots_.known[t] = 1;
  }

  // Labels tets [begin, end) (finding the slots not known yet), and notes the
  // apexes of the 33-tets among them; counts and 44-tets go to `done`.
  void label_range(std::size_t begin, std::size_t end, Labelled& done) {
    const int nv = static_cast<int>(surface_.vertices.size());
    for (std::size_t t = begin; t < end; ++t) {
      const Tet& tet = mesh_.tets[t];
      if (!slots_.known[t]) find_slots(t);
      const std::array<int, 6>& slots = slots_.edges[t];
      unsigned mask = 0;
      for (int e = 0; e < 6; ++e)
        if (slots[e] >= 0) mask |= 1u << e;
      exposed_edges_[t] = static_cast<std::uint8_t>(mask);
      int surface_face = -1;  // the last face on the surface
      for (int i = 0; i < 4; ++i)
        if (slots_.faces[t][i] >= 0) surface_face = i;
      const int label = tet_label_of(mask, mesh_.neighbours[t]);
      out_.labels[t] = label;
      ++done.counts[label];
      // A 33-tet has one face on the surface; its triangle has no other tet,
      // so the two threads never write the same apex.
      if (label == kLabel33 && surface_face >= 0 && tet[surface_face] < nv)
        apex_[slots_.faces[t][surface_face]] = tet[surface_face];
      if (label == kLabel44) {
        std::array<int, 2> pair = {-1, -1};
        int found = 0;
        for (int e = 0; e < 6 && found < 2; ++e)
          if (slots[e] >= 0) pair[found++] = slots[e];
        done.exposed_44.push_back(pair);
      }
    }
  }

  bool in_prism_label(int t) const {
    return out_.labels[t] == kLabel54 || out_.labels[t] == kLabel34;
  }

  // Faces of a tet with no exposed edge: the cross-sections of a prism stack.
  bool cross_section_face(int t, int i) const {
    // Per face (opposite vertex i): its three edges, as bits of kTetEdges.
    static constexpr unsigned kFaceEdges[4] = {0b111000, 0b100110, 0b010101, 0b001011};
    return (exposed_edges_[t] & kFaceEdges[i]) == 0;
  }

  // Step 4.2.4: primary prisms = components of 54- and 34-tets connected through
  // their cross-sections (faces without an exposed edge). Two stacks that touch
  // along a side wall stay two prisms: that is a duct, not one bigger prism.
  void find_prisms() {
    const std::size_t nt = mesh_.tets.size();
    out_.tet_prism.assign(nt, -1);
    std::vector<int> stack;
    for (std::size_t seed = 0; seed < nt; ++seed) {
      if (!in_prism_label(static_cast<int>(seed)) || out_.tet_prism[seed] >= 0) continue;
      int id = static_cast<int>(out_.primary_prisms.size());
      out_.primary_prisms.emplace_back();
      PrimaryPrism& prism = out_.primary_prisms.back();
      out_.tet_prism[seed] = id;
      stack.assign(1, static_cast<int>(seed));
      while (!stack.empty()) {
        int t = stack.back();
        stack.pop_back();
        prism.tets.push_back(t);
        for (int i = 0; i < 4; ++i) {
          int n = mesh_.neighbours[t][i];
          if (n >= 0 && in_prism_label(n) && out_.tet_prism[n] < 0 && cross_section_face(t, i)) {
            out_.tet_prism[n] = id;
            stack.push_back(n);
          }
        }
      }
      std::sort(prism.tets.begin(), prism.tets.end());
      walk_prism(id);
    }
    UnionFind uf(out_.primary_prisms.size());
    for (const PrimaryPrism& prism : out_.primary_prisms)  // their tets only: few of all
      for (int t : prism.tets)
        for (int n : mesh_.neighbours[t])
          if (n >= 0 && out_.tet_prism[n] >= 0) uf.unite(out_.tet_prism[t], out_.tet_prism[n]);
    for (std::size_t p = 0; p < out_.primary_prisms.size(); ++p)
      out_.prism_face_components += uf.find(static_cast<int>(p)) == static_cast<int>(p);
  }

  struct OpenEnd {
    int tet, face;
  };

  // Walks a prism stack from one end, advancing one rail per tet; falls back
  // to chains of the exposed-edge graph when the stack is not a chain.
  void walk_prism(int id) {
    PrimaryPrism& prism = out_.primary_prisms[id];
    std::vector<OpenEnd> open_ends;
    std::vector<int> end_labels;
    for (int t : prism.tets) {
      if (out_.labels[t] == kLabel34) ++prism.tets_34;
      for (int i = 0; i < 4; ++i) {
        int n = mesh_.neighbours[t][i];
        if (n >= 0 && out_.tet_prism[n] == id) continue;
        if (!cross_section_face(t, i)) continue;
        open_ends.push_back({t, i});
        prism.end_tets.push_back(n);
        end_labels.push_back(n >= 0 ? out_.labels[n] : -1);
      }
    }
    // Kind from what the stack opens onto (the same rule whether or not it is a chain).
    int n64 = 0, n144 = 0, nother = 0;
    for (int l : end_labels) (l == kLabel64 ? n64 : l == kLabel144 ? n144 : nother)++;
    if (n144 > 0)
      prism.kind = PrismKind::kKnife;
    else if (nother > 0)
      prism.kind = PrismKind::kIrregular;
    else if (prism.tets_34 > 0)
      prism.kind = PrismKind::kDegenerate;
    else if (n64 == 0)
      prism.kind = PrismKind::kLoop;
    else
      prism.kind = PrismKind::kRegular;

    std::array<std::vector<int>, 3> rails;
    bool closed = false;
    prism.chain = walk(id, open_ends, rails, closed);
    if (!prism.chain) {
      prism.cross_sections.clear();
      graph_rails(id);
      return;
    }
    for (int k = 0; k < 3; ++k) {
      prism.rails.push_back(static_cast<int>(out_.rails.size()));
      out_.rails.push_back({id, std::move(rails[k]), closed});
    }
  }

  bool walk(int id, const std::vector<OpenEnd>& open_ends, std::array<std::vector<int>, 3>& rails,
            bool& closed) {
    PrimaryPrism& prism = out_.primary_prisms[id];
    std::vector<int> order;
    // The tets walked (those in `order`), marked per tet and unmarked on the way out.
    walked_.resize(mesh_.tets.size(), 0);
    struct Unmark {
      std::vector<char>& marks;
      const std::vector<int>& tets;
      ~Unmark() {
        for (int t : tets) marks[t] = 0;
      }
    } unmark{walked_, order};
    int cur = -1, entry = -1;
    Tri slots{};
    auto start_at = [&](int t, int face) {
      cur = t;
      entry = face;
      slots = tet_face(mesh_.tets[t], face);
      for (int k = 0; k < 3; ++k) rails[k] = {slots[k]};
      prism.cross_sections.push_back(slots);
    };
    if (!open_ends.empty()) {
      start_at(open_ends.front().tet, open_ends.front().face);
    } else {
      int t34 = -1;
      for (int t : prism.tets)
        if (out_.labels[t] == kLabel34) {
          t34 = t;
          break;
        }
      if (t34 >= 0) {
        // Both ends are 34-tets: start behind the first one, its corner first on every rail.
        int face = -1;
        for (int i = 0; i < 4 && face < 0; ++i)
          if (cross_section_face(t34, i)) face = i;
        if (face < 0) return false;
        int next = mesh_.neighbours[t34][face];
        if (next < 0 || out_.tet_prism[next] != id) return false;
        Tri f = tet_face(mesh_.tets[t34], face);
        int w = mesh_.tets[t34][face];
        for (int k = 0; k < 3; ++k) rails[k] = {w, f[k]};
        order.push_back(t34);
        walked_[t34] = 1;
        prism.cross_sections.push_back(f);
        slots = f;
        cur = next;
        entry = local_index(mesh_.tets[next], -1);
        for (int i = 0; i < 4; ++i)
          if (mesh_.neighbours[next][i] == t34) entry = i;
        if (entry < 0) return false;
      } else {
        // A loop: no end at all. Start at its first tet, through its first cross-section.
        int t = prism.tets.front();
        int face = -1;
        for (int i = 0; i < 4 && face < 0; ++i)
          if (cross_section_face(t, i)) face = i;
        if (face < 0) return false;
        start_at(t, face);
      }
    }
    const int start = cur;
    const FaceKey start_face = face_key(slots);
    const Tri start_slots = slots;
    for (;;) {
      const Tet& tet = mesh_.tets[cur];
      walked_[cur] = 1;
      order.push_back(cur);
      const int w = tet[entry];
      if (out_.labels[cur] == kLabel34) {
        // The stack closes at a corner: every rail ends at w.
        for (int k = 0; k < 3; ++k)
          if (!exposed_in(cur, slots[k], w)) return false;
        for (int k = 0; k < 3; ++k) rails[k].push_back(w);
        break;
      }
      int advancing = -1;
      for (int k = 0; k < 3; ++k)
        if (exposed_in(cur, slots[k], w)) {
          if (advancing >= 0) return false;
          advancing = k;
        }
      if (advancing < 0) return false;
      int exit = local_index(tet, slots[advancing]);
      slots[advancing] = w;
      rails[advancing].push_back(w);
      prism.cross_sections.push_back(slots);
      int next = mesh_.neighbours[cur][exit];
      if (next < 0 || out_.tet_prism[next] != id) break;  // an open end
      if (next == start) {
        if (face_key(slots) != start_face) return false;
        if (slots != start_slots) {
          twisted_loops_++;
          return false;
        }
        closed = true;
        for (auto& r : rails) r.pop_back();  // the closing vertex repeats the first
        prism.cross_sections.pop_back();
        break;
      }
      if (walked_[next]) return false;
      int e = -1;
      for (int i = 0; i < 4; ++i)
        if (mesh_.neighbours[next][i] == cur) e = i;
      if (e < 0) return false;
      cur = next;
      entry = e;
    }
    if (order.size() != prism.tets.size()) return false;
    prism.tets = order;  // a copy: `unmark` reads `order`
    return true;
  }

  // Rails of a stack that is not a chain: its exposed edges split into chains
  // at vertices where they do not continue one-to-one.
  void graph_rails(int id) {
    PrimaryPrism& prism = out_.primary_prisms[id];
    // Scratch kept between calls (one per prism that is no chain: thousands
    // in a repair's sortings).
    std::vector<std::uint64_t>& edges = rails_scratch_.edges;  // sorted, distinct
    edges.clear();
    for (int t : prism.tets)
      for (int e = 0; e < 6; ++e)
        if (edge_slot(t, e) >= 0)
          edges.push_back(edge_key(mesh_.tets[t][kTetEdges[e][0]], mesh_.tets[t][kTetEdges[e][1]]));
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    // Each vertex's neighbours, by vertex, each list in the order of the
    // edges: (vertex, neighbour) pairs sorted stably by vertex.
    std::vector<std::pair<int, int>>& pairs = rails_scratch_.pairs;
    pairs.clear();
    for (std::uint64_t k : edges) {
      pairs.push_back({edge_key_first(k), edge_key_second(k)});
      pairs.push_back({edge_key_second(k), edge_key_first(k)});
    }
    std::stable_sort(pairs.begin(), pairs.end(),
                     [](const auto& x, const auto& y) { return x.first < y.first; });
    std::vector<int>& vertices = rails_scratch_.vertices;  // with an edge, ascending
    std::vector<int>& start = rails_scratch_.start;        // of each one's neighbours
    std::vector<int>& nb_items = rails_scratch_.neighbours;
    vertices.clear();
    start.clear();
    nb_items.clear();
    for (std::size_t i = 0; i < pairs.size(); ++i) {
      if (i == 0 || pairs[i].first != pairs[i - 1].first) {
        vertices.push_back(pairs[i].first);
        start.push_back(static_cast<int>(i));
      }
      nb_items.push_back(pairs[i].second);
    }
    start.push_back(static_cast<int>(pairs.size()));
    const auto neighbours = [&](std::size_t i) {
      return std::span<const int>(nb_items.data() + start[i], nb_items.data() + start[i + 1]);
    };
    const auto neighbours_of = [&](int v) {
      return neighbours(std::lower_bound(vertices.begin(), vertices.end(), v) - vertices.begin());
    };
    std::vector<char>& used = rails_scratch_.used;  // per edge
    used.assign(edges.size(), 0);
    const auto edge_used = [&](int a, int b) -> char& {
      return used[std::lower_bound(edges.begin(), edges.end(), edge_key(a, b)) - edges.begin()];
    };
    auto trace = [&](int from, int to, bool& closed) {
      std::vector<int> chain{from};
      int prev = from, v = to;
      edge_used(from, to) = 1;
      for (;;) {
        chain.push_back(v);
        if (v == from) {
          chain.pop_back();
          closed = true;
          break;
        }
        const std::span<const int> nb = neighbours_of(v);
        if (nb.size() != 2) break;
        int next = nb[0] == prev ? nb[1] : nb[0];
        if (edge_used(v, next)) break;
        edge_used(v, next) = 1;
        prev = v;
        v = next;
      }
      return chain;
    };
    auto add_rail = [&](std::vector<int> chain, bool closed) {
      prism.rails.push_back(static_cast<int>(out_.rails.size()));
      out_.rails.push_back({id, std::move(chain), closed});
    };
    for (std::size_t i = 0; i < vertices.size(); ++i) {  // chains from their ends and junctions
      const std::span<const int> nb = neighbours(i);
      if (nb.size() == 2) continue;
      for (int u : nb)
        if (!edge_used(vertices[i], u)) {
          bool closed = false;
          add_rail(trace(vertices[i], u, closed), false);
        }
    }
    for (std::size_t i = 0; i < vertices.size(); ++i) {  // what is left are closed cycles
      for (int u : neighbours(i))
        if (!edge_used(vertices[i], u)) {
          bool closed = false;
          auto chain = trace(vertices[i], u, closed);
          add_rail(std::move(chain), closed);
        }
    }
  }

  // A primary prism is a stack of 54-tets and the 34-tets that end it. A
  // component of 34-tets alone is no stack: on the CAD exports' blends it is
  // a tet lying along the surface, its three exposed edges a path a–b–c–d
  // (one "rail") inside a patch or between two fragments of one. It joins
  // the extrusion or secondary prism around it, like the 33-, 44- and 12-tets
  // there, and its edges stop cutting the surface. Drops them from the
  // prisms, with their rails; the rest are renumbered.
  void drop_lone_34_tets() {
    std::vector<char> lone(out_.primary_prisms.size(), 0);
    for (std::size_t p = 0; p < out_.primary_prisms.size(); ++p) {
      const PrimaryPrism& prism = out_.primary_prisms[p];
      if (prism.tets_34 != static_cast<int>(prism.tets.size())) continue;
      lone[p] = 1;
      ++out_.lone_34_components;
    }
    if (out_.lone_34_components == 0) return;
    std::vector<int> prism_index(out_.primary_prisms.size(), -1);
    std::vector<PrimaryPrism> prisms;
    for (std::size_t p = 0; p < out_.primary_prisms.size(); ++p)
      if (!lone[p]) {
        prism_index[p] = static_cast<int>(prisms.size());
        prisms.push_back(std::move(out_.primary_prisms[p]));
      }
    for (int& p : out_.tet_prism)
      if (p >= 0) p = prism_index[p];
    std::vector<int> rail_index(out_.rails.size(), -1);
    std::vector<Rail> rails;
    for (std::size_t r = 0; r < out_.rails.size(); ++r) {
      const int p = prism_index[out_.rails[r].prism];
      if (p < 0) continue;
      rail_index[r] = static_cast<int>(rails.size());
      rails.push_back(std::move(out_.rails[r]));
      rails.back().prism = p;
    }
    for (PrimaryPrism& prism : prisms)
      for (int& r : prism.rails) r = rail_index[r];
    out_.primary_prisms = std::move(prisms);
    out_.rails = std::move(rails);
  }

  // Step 4.2.9: patches = triangles connected across edges that are on no rail.
  void partition_patches() {
    // The rails through each edge slot, in rail order.
    std::vector<std::pair<int, int>> slot_rails;  // (edge slot, rail) per rail edge on the surface
    for (std::size_t r = 0; r < out_.rails.size(); ++r)
      for (const auto& [a, b] : rail_edges(out_.rails[r])) {
        const int e = surface_edges_.find(a, b);
        if (e >= 0) slot_rails.push_back({e, static_cast<int>(r)});
      }
    on_rail_.assign(surface_edges_.slots(), 0);
    for (const auto& [e, r] : slot_rails) on_rail_[e] = 1;
    rail_edges_ = FlatGraph::lists_of(surface_edges_.slots(), slot_rails.size(),
                                      [&](std::size_t i, auto&& add) { add(slot_rails[i].first); });
    for (int& i : rail_edges_.items) i = slot_rails[i].second;
    const std::size_t nf = surface_.triangles.size();
    UnionFind uf(nf);
    for (std::size_t e = 0; e < edge_faces_.size(); ++e)
      if (edge_faces_[e][1] >= 0 && !on_rail_[e]) uf.unite(edge_faces_[e][0], edge_faces_[e][1]);
    out_.triangle_patch.assign(nf, -1);
    std::vector<int> root_patch(nf, -1);
    for (std::size_t f = 0; f < nf; ++f) {
      int root = uf.find(static_cast<int>(f));
      if (root_patch[root] < 0) {
        root_patch[root] = static_cast<int>(out_.patches.size());
        out_.patches.emplace_back();
      }
      out_.triangle_patch[f] = root_patch[root];
      out_.patches[root_patch[root]].triangles.push_back(static_cast<int>(f));
    }
    vertex_patch_ = vertex_patches(surface_, out_);
    collect_patch_rails();
  }

  // Which rails bound which patches (a rail edge with the same patch on both
  // sides runs inside a patch and bounds nothing), and the prisms they belong to.
  // Also each patch's rail edges and how many of them it shares with another
  // patch, for bonded_strip.
  void collect_patch_rails() {
    inner_rail_edges_ = 0;
    std::vector<std::set<int>> patch_rails(out_.patches.size());
    patch_rail_slots_.assign(out_.patches.size(), {});
    patch_outline_.assign(out_.patches.size(), 0);
    for (std::size_t e = 0; e < edge_faces_.size(); ++e) {
      const auto& faces = edge_faces_[e];
      if (!on_rail_[e] || faces[0] < 0) continue;
      const int p0 = out_.triangle_patch[faces[0]];
      const int p1 = faces[1] < 0 ? p0 : out_.triangle_patch[faces[1]];
      patch_rail_slots_[p0].push_back(static_cast<int>(e));
      if (p1 != p0) {
        patch_rail_slots_[p1].push_back(static_cast<int>(e));
        ++patch_outline_[p0];
        ++patch_outline_[p1];
      }
      if (faces[1] < 0) continue;
      if (p0 == p1) {
        inner_rail_edges_++;
        continue;
      }
      for (int r : rail_edges_[e]) {
        patch_rails[p0].insert(r);
        patch_rails[p1].insert(r);
      }
    }
    for (std::size_t p = 0; p < out_.patches.size(); ++p) {
      Patch& patch = out_.patches[p];
      patch.rails.assign(patch_rails[p].begin(), patch_rails[p].end());
      std::set<int> prisms;
      for (int r : patch.rails) prisms.insert(out_.rails[r].prism);
      patch.prisms.assign(prisms.begin(), prisms.end());
    }
  }

  // Per prism, how many of `rails` (distinct rail ids) are its.
  std::map<int, int> count_rails_per_prism(const std::vector<int>& rails) const {
    std::map<int, int> per_prism;
    for (int r : rails) ++per_prism[out_.rails[r].prism];
    return per_prism;
  }
  // An edge patch's mark: two of its rails are one prism's.
  static bool two_rails_of_a_prism(const std::map<int, int>& rails_per_prism) {
    return std::any_of(rails_per_prism.begin(), rails_per_prism.end(),
                       [](const auto& prism_count) { return prism_count.second >= 2; });
  }

  // The patch of the surface edge in slot e when it is on no rail, else -1.
  int slot_patch(int e) const {
    if (e < 0 || on_rail_[e] || edge_faces_[e][0] < 0) return -1;
    return out_.triangle_patch[edge_faces_[e][0]];
  }

  // A patch lying between a rail of each of two bonded prisms: its rail
  // edges are mostly on one of the two only (a patch beside two rails that
  // run together has most of its rail edges on both), and it is a strip,
  // narrow beside its outline (SortingOptions::max_strip_triangles_per_edge).
  bool bonded_strip(int p, const std::map<int, int>& rails_per_prism) const {
    if (bonded_prisms_.empty()) return false;
    const Patch& patch = out_.patches[p];
    // The rail edges (their slots, each once) on the patch; its outline the
    // ones it shares with another patch (collect_patch_rails).
    const std::vector<int>& boundary = patch_rail_slots_[p];
    if (static_cast<double>(patch.triangles.size()) >
        options_.max_strip_triangles_per_edge * static_cast<double>(patch_outline_[p]))
      return false;
    for (auto i = rails_per_prism.begin(); i != rails_per_prism.end(); ++i)
      for (auto j = std::next(i); j != rails_per_prism.end(); ++j) {
        if (!bonded_prisms_.count({i->first, j->first})) continue;
        int only_a = 0, only_b = 0, both = 0;
        for (int e : boundary) {
          bool on_a = false, on_b = false;
          for (int r : rail_edges_[e]) {
            on_a |= out_.rails[r].prism == i->first;
            on_b |= out_.rails[r].prism == j->first;
          }
          only_a += on_a && !on_b;
          only_b += on_b && !on_a;
          both += on_a && on_b;
        }
        if (only_a > 0 && only_b > 0 && 2 * both < only_a + only_b) return true;
      }
    return false;
  }

  // Step 4.2.10: extrusion pairs and edge patches, classified topologically:
  // an edge patch carries two rails of one prism; two extrusion patches pair
  // when the same prisms bound them, one rail each. The 33/44-tets joining two
  // patches confirm a pair and settle the cases the prism sets leave open.
  //
  // Two prisms that run together along a rail (a concave edge both lean on)
  // act as one there: an unpaired strip between a rail of each is their edge
  // patch, the wedge between them its secondary prism — not a captive patch.
  // (patch, patch) → the 33/44-tets joining them: a 33-tet's face on one and
  // its apex inside the other, or a 44-tet's two exposed edges one in each.
  std::map<std::pair<int, int>, int> count_joins() const {
    // Vertices inside one patch only (not on a rail): vertex_patch_.
    KeyCounter counter;  // (lower patch, higher patch) per joining tet
    const auto add = [&](int a, int b) {
      if (a >= 0 && b >= 0 && a != b)
        counter.add((static_cast<std::uint64_t>(std::min(a, b)) << 32) |
                    static_cast<std::uint32_t>(std::max(a, b)));
    };
    for (std::size_t f = 0; f < apex_.size(); ++f)
      if (apex_[f] >= 0) add(out_.triangle_patch[f], vertex_patch_[apex_[f]]);
    for (const auto& [e, g] : exposed_44_) add(slot_patch(e), slot_patch(g));
    std::map<std::pair<int, int>, int> joins;
    for (const auto& [key, count] : counter.sorted())
      joins.emplace_hint(
          joins.end(),
          std::pair<int, int>{static_cast<int>(key >> 32), static_cast<int>(key & 0xffffffffu)},
          count);
    return joins;
  }

  // Kinds and pairs of the patches; `forced` pairs (found by facing) first.
  void classify_patches(const std::vector<std::pair<int, int>>& forced) {
    const std::size_t np = out_.patches.size();
    out_.extrusion_pairs.clear();
    unbalanced_pairs_ = 0;  // self_facing_pairs_ counts over both classifications
    std::vector<char> candidate(np, 0), is_forced(np, 0);
    for (const auto& [a, b] : forced) is_forced[a] = is_forced[b] = 1;
    for (std::size_t p = 0; p < np; ++p) {
      Patch& patch = out_.patches[p];
      patch.kind = PatchKind::kCaptive;
      patch.pair = patch.partner = -1;
      patch.between_bonded_prisms = false;
      if (is_forced[p]) continue;
      const bool edge = two_rails_of_a_prism(count_rails_per_prism(patch.rails));
      // A patch with no rail is a whole shell (the two sides of a closed
      // vessel: a hollow sphere, a capsule, a hollow torus); it pairs only
      // with another such.
      if (edge)
        patch.kind = PatchKind::kEdge;
      else if (!patch.rails.empty())
        candidate[p] = 1;
      else if (smooth_wall(static_cast<int>(p)))
        candidate[p] = 2;
    }
    const std::map<std::pair<int, int>, int> joins = count_joins();
    // Patch areas, for the balance of a pair (pairable).
    std::vector<double> area(out_.patches.size(), 0.0);  // as patch_areas, from the cache
    const std::vector<double>& triangle_area = triangle_area_;
    for (std::size_t f = 0; f < triangle_area.size(); ++f)
      area[out_.triangle_patch[f]] += triangle_area[f];
    // A side that mostly faces itself is two sides already
    // (SortingOptions::refuse_self_facing_sides).
    std::vector<signed char> self_facing(np, -1);  // per patch, when asked
    const auto pairable = [&](int a, int b) {
      const bool ok =
          std::min(area[a], area[b]) >= options_.min_pair_area_ratio * std::max(area[a], area[b]);
      if (!ok) {
        ++unbalanced_pairs_;
        return false;
      }
      if (!options_.refuse_self_facing_sides) return true;
      for (int p : {a, b}) {
        if (self_facing[p] < 0) self_facing[p] = faces_itself(p, vertex_patch_);
        if (self_facing[p]) {
          ++self_facing_pairs_;
          return false;
        }
      }
      return true;
    };
    // Pairs by identical bounding prism sets.
    std::map<std::vector<int>, std::vector<int>> by_prisms;
    // (Patches with no rail have no prisms to match: only the tets joining
    // them pair them, below; two separate solids' would match here.)
    for (std::size_t p = 0; p < np; ++p)
      if (candidate[p] == 1) by_prisms[out_.patches[p].prisms].push_back(static_cast<int>(p));
    auto make_pair = [&](int a, int b) {
      pair_patches(a, b, joins);
      candidate[a] = candidate[b] = 0;
    };
    for (const auto& [a, b] : forced) pair_patches(a, b, joins);
    for (const auto& [prisms, group] : by_prisms)
      if (group.size() == 2 && pairable(group[0], group[1])) make_pair(group[0], group[1]);
    // The rest: mutual best connection by joining tets, most joined first.
    std::vector<std::pair<int, std::pair<int, int>>> ranked;
    for (const auto& [pq, count] : joins)
      if (candidate[pq.first] && candidate[pq.second]) ranked.push_back({-count, pq});
    std::sort(ranked.begin(), ranked.end());
    for (const auto& [neg, pq] : ranked)
      if (candidate[pq.first] && candidate[pq.first] == candidate[pq.second] &&
          pairable(pq.first, pq.second))
        make_pair(pq.first, pq.second);
    for (std::size_t p = 0; p < np; ++p)
      if (candidate[p]) {
        // Unpaired: a strip between two bonded prisms is their edge patch;
        // anything else is captive.
        Patch& patch = out_.patches[p];
        patch.between_bonded_prisms =
            bonded_strip(static_cast<int>(p), count_rails_per_prism(patch.rails));
        patch.kind = patch.between_bonded_prisms ? PatchKind::kEdge : PatchKind::kCaptive;
      }
  }

  // Whether no edge inside patch p turns by more than smooth_wall_degrees.
  bool smooth_wall(int p) const {
    const double least_cos = std::cos(options_.smooth_wall_degrees * std::numbers::pi / 180.0);
    for (int f : out_.patches[p].triangles)
      for (int k = 0; k < 3; ++k) {
        const int g = triangle_across_[3 * f + k];
        if (g > f && out_.triangle_patch[g] == p &&
            dot(triangle_normal_[f], triangle_normal_[g]) < least_cos)
          return false;
      }
    return true;
  }

  void pair_patches(int a, int b, const std::map<std::pair<int, int>, int>& joins) {
    if (a > b) std::swap(a, b);
    const int id = static_cast<int>(out_.extrusion_pairs.size());
    auto it = joins.find({a, b});
    out_.extrusion_pairs.push_back({a, b, it == joins.end() ? 0 : it->second});
    for (int p : {a, b}) {
      out_.patches[p].kind = PatchKind::kExtrusion;
      out_.patches[p].pair = id;
    }
    out_.patches[a].partner = b;
    out_.patches[b].partner = a;
  }

  // What the partners by facing read: per surface triangle the apex of its
  // 33-tet (-1 when it has none), its unit normal and area; per vertex its
  // triangles.
  struct Facing {
    const std::vector<int>& apex;       // apex_
    const std::vector<Vec3>& normal;    // the topology's
    const std::vector<double>& area;    // the topology's
    const FlatGraph& vertex_triangles;  // the topology's
    FlatGraph apex_of;  // per vertex: the triangles whose 33-tet's apex it is
    // How squarely triangle f faces u across its 33-tet (u around f's apex):
    // the opposition of their normals, shared over the apex's fan.
    double weight(int f, int u) const {
      const auto& fan = vertex_triangles[apex[f]];
      return std::max(0.0, -dot(normal[f], normal[u])) / static_cast<double>(fan.size());
    }
  };

  Facing facing_data() const {
    const std::size_t nf = surface_.triangles.size();
    Facing out{apex_, triangle_normal_, triangle_area_, vertex_triangles_, {}};
    out.apex_of = FlatGraph::lists_of(surface_.vertices.size(), nf, [&](std::size_t f, auto&& add) {
      if (apex_[f] >= 0) add(apex_[f]);
    });
    return out;
  }

  // The neighbours of triangle f across edges on no rail (on any edge with
  // `across_rails`), in patch `patch`.
  template <class Visit>
  void for_patch_neighbours(int f, int patch, Visit&& visit, bool across_rails = false) const {
    for (int k = 0; k < 3; ++k) {
      if (!across_rails && on_rail_[triangle_edge_slot_[3 * f + k]]) continue;
      const int other = triangle_across_[3 * f + k];
      if (other >= 0 && out_.triangle_patch[other] == patch) visit(other);
    }
  }

  // Moves `triangles` of their patch into a new patch; returns its id. The
  // patch they leave lists them until settle_patch_list (a large patch may
  // give up several partners in one sorting: one pass over its list then).
  int new_patch_of(const std::vector<int>& triangles) {
    const int q = static_cast<int>(out_.patches.size());
    const int p = out_.triangle_patch[triangles.front()];
    out_.patches.emplace_back();
    out_.patches[q].triangles = triangles;
    for (int f : triangles) out_.triangle_patch[f] = q;
    if (std::find(unsettled_.begin(), unsettled_.end(), p) == unsettled_.end())
      unsettled_.push_back(p);
    for (int f : triangles)  // the moved triangles' vertices change patch
      for (int v : surface_.triangles[f]) {
        int patch = -1;
        for (int g : vertex_triangles_[v]) patch = add_vertex_patch(patch, out_.triangle_patch[g]);
        vertex_patch_[v] = patch;
      }
    return q;
  }

  // Patch p's list without the triangles new_patch_of moved out of it.
  void settle_patch_list(int p) {
    const auto it = std::find(unsettled_.begin(), unsettled_.end(), p);
    if (it == unsettled_.end()) return;
    unsettled_.erase(it);
    std::vector<int>& keep = out_.patches[p].triangles;
    keep.erase(std::remove_if(keep.begin(), keep.end(),
                              [&](int f) { return out_.triangle_patch[f] != p; }),
               keep.end());
  }

  // Patches the rails failed to cut out, found through the 33-tets instead
  // (split_sheets, carve_partners); the sorting is reclassified with them.
  void find_partners_by_facing() {
    if (!options_.split_sheets && !options_.carve_partners) return;
    // Both act on captive patches, and the sheet split on edge patches after
    // them when asked.
    const auto any_of_kind = [&](PatchKind kind) {
      return std::any_of(out_.patches.begin(), out_.patches.end(),
                         [&](const Patch& p) { return p.kind == kind; });
    };
    const bool edge_sheets = options_.split_sheets && options_.split_edge_sheets;
    if (!any_of_kind(PatchKind::kCaptive) && !(edge_sheets && any_of_kind(PatchKind::kEdge)))
      return;
    const Facing facing = facing_data();
    std::vector<std::pair<int, int>> forced;
    // The patches settled, and classified again when pairs were forced since `before`.
    const auto reclassify = [&](std::size_t before) {
      while (!unsettled_.empty()) settle_patch_list(unsettled_.back());
      if (forced.size() == before) return;
      collect_patch_rails();
      classify_patches(forced);
    };
    if (options_.split_sheets) split_sheets(facing, PatchKind::kCaptive, forced);
    out_.sheet_splits = static_cast<int>(forced.size());
    if (options_.carve_partners) out_.carved_partners = carve_partners(facing, forced);
    reclassify(0);
    // Edge patches, as the pairs above left them, that are two sides of a
    // thin sheet (SortingOptions::split_edge_sheets).
    if (!edge_sheets || !any_of_kind(PatchKind::kEdge)) return;
    const std::size_t before = forced.size();
    split_sheets(facing, PatchKind::kEdge, forced);
    out_.sheet_splits += static_cast<int>(forced.size() - before);
    reclassify(before);
  }

  // Whether most (SortingOptions::min_sheet_self_facing) of patch p's 33-tets
  // whose apex is inside a patch (`vertex_patch`) have it inside p.
  bool faces_itself(int p, const std::vector<int>& vertex_patch) const {
    int facing_tets = 0, self_facing = 0;
    for (int f : out_.patches[p].triangles)
      if (apex_[f] >= 0 && vertex_patch[apex_[f]] != -1) {
        ++facing_tets;
        self_facing += vertex_patch[apex_[f]] == p;
      }
    return facing_tets > 0 && self_facing >= options_.min_sheet_self_facing * facing_tets;
  }

  // A captive patch that faces itself is the two sides of a thin sheet whose
  // rim grew no prism (a rounded rim: paper §6.5's convex curvature, where the
  // method gives up). Its 33-tets tell the sides apart: a face and its apex are
  // on opposite sides. Such a patch is split in two along the rim and the
  // halves paired, when the split agrees with the tets (two_sided_split).
  // `taken`: the patches split, captive ones, or edge ones that are a sheet's
  // two sides (edge_sheet).
  void split_sheets(const Facing& facing, PatchKind taken,
                    std::vector<std::pair<int, int>>& forced) {
    const std::vector<int> vertex_patch = vertex_patch_;  // as the splits found them
    const std::size_t np = out_.patches.size();
    for (std::size_t p = 0; p < np; ++p) {
      const PatchKind kind = out_.patches[p].kind;
      if (kind != taken) continue;
      const std::vector<int> tris = out_.patches[p].triangles;  // a copy: patches grow below
      if (!faces_itself(static_cast<int>(p), vertex_patch)) continue;
      // The patch as a graph: triangles joined across edges on no rail, and
      // each 33-tet's face facing the triangles around its apex.
      std::unordered_map<int, int> local;
      for (std::size_t i = 0; i < tris.size(); ++i) local.emplace(tris[i], static_cast<int>(i));
      std::vector<std::vector<int>> neighbours(tris.size());
      std::vector<std::vector<std::pair<int, double>>> links(tris.size());
      for (std::size_t i = 0; i < tris.size(); ++i) {
        // An edge patch's across the rails inside it too: the rails of the
        // prisms that made it one may cut a side into pieces (a cup's inner
        // walls at its inner vertical corners).
        for_patch_neighbours(
            tris[i], static_cast<int>(p),
            [&](int other) { neighbours[i].push_back(local.at(other)); }, kind == PatchKind::kEdge);
        const int v = facing.apex[tris[i]];
        if (v < 0 || vertex_patch[v] != static_cast<int>(p)) continue;
        for (int u : facing.vertex_triangles[v]) {
          const double w = facing.weight(tris[i], u);
          if (w <= 0) continue;
          const int j = local.at(u);
          links[i].push_back({j, w});
          links[j].push_back({static_cast<int>(i), w});
        }
      }
      // An edge patch's sides may be in pieces (edge_sheet_sides_in_pieces):
      // the cup's inner walls, joined only across its rim one triangle wide.
      // The small pieces are a bit of another sheet inside the patch
      // (rocker's bore chamfer, facing the groove around the boss) and go to
      // the side around them.
      TwoSidedSplitOptions split_options;
      split_options.connected_sides =
          kind != PatchKind::kEdge || !options_.edge_sheet_sides_in_pieces;
      const TwoSidedSplit split = two_sided_split(neighbours, links, split_options);
      double side_area[2] = {0, 0};
      std::vector<int> other_side;
      for (std::size_t i = 0; i < tris.size(); ++i) {
        side_area[static_cast<int>(split.side[i])] += facing.area[tris[i]];
        if (split.side[i]) other_side.push_back(tris[i]);
      }
      if (split.agreement < options_.min_sheet_agreement) continue;
      const bool unbalanced_edge_sheet =
          kind == PatchKind::kEdge &&
          std::min(side_area[0], side_area[1]) <
              options_.min_edge_sheet_area_ratio * std::max(side_area[0], side_area[1]);
      if (unbalanced_edge_sheet && options_.carve_edge_sheets) {
        carve_edge_sheet(static_cast<int>(p), tris, local, neighbours, links, split, side_area,
                         vertex_patch, forced);
        continue;
      }
      if (std::min(side_area[0], side_area[1]) <
          options_.min_pair_area_ratio * std::max(side_area[0], side_area[1]))
        continue;
      if (kind == PatchKind::kEdge &&
          !edge_sheet(static_cast<int>(p), tris, local, links,
                      std::vector<signed char>(split.side.begin(), split.side.end()), split.moved,
                      side_area, vertex_patch))
        continue;
      forced.push_back({static_cast<int>(p), new_patch_of(other_side)});
    }
  }

  // An edge patch whose split agrees with its facing but leaves one side
  // small holds a sheet beside parts that face nothing squarely (rocker's
  // hub in some placements: the bore facing the boss's outer wall, one patch
  // with the arms, whose sections are about square). The small side and the
  // part of the large side it faces (made whole, as a carved partner is) are
  // cut out as a pair when they pass the edge sheet's tests; the rest stays
  // an edge patch, each piece of it a patch of its own that keeps two rails
  // of some prism (else nothing is cut).
  void carve_edge_sheet(int p, const std::vector<int>& tris,
                        const std::unordered_map<int, int>& local,
                        const std::vector<std::vector<int>>& neighbours,
                        const std::vector<std::vector<std::pair<int, double>>>& links,
                        const TwoSidedSplit& split, const double (&side_area)[2],
                        const std::vector<int>& vertex_patch,
                        std::vector<std::pair<int, int>>& forced) {
    const char small = side_area[1] < side_area[0] ? 1 : 0;
    const std::size_t n = tris.size();
    // The large side as a graph, each node weighted by the small side's
    // facing into it.
    std::vector<int> large_index(n, -1), large;
    for (std::size_t i = 0; i < n; ++i)
      if (split.side[i] != small)
        large_index[i] = static_cast<int>(large.size()), large.push_back(static_cast<int>(i));
    std::vector<std::vector<int>> large_neighbours(large.size());
    for (std::size_t k = 0; k < large.size(); ++k)
      for (int j : neighbours[large[k]])
        if (large_index[j] >= 0) large_neighbours[k].push_back(large_index[j]);
    std::vector<double> weight(large.size(), 0.0);
    double small_weight = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (split.side[i] == small)
        for (const auto& [j, w] : links[i]) {
          if (split.side[j] == small) continue;
          weight[large_index[j]] += w;
          small_weight += w;
        }
    const std::vector<char> region = marked_region(large_neighbours, weight);
    if (region.empty() || small_weight <= 0) return;
    double into_region = 0;
    for (std::size_t k = 0; k < large.size(); ++k)
      if (region[k]) into_region += weight[k];
    if (into_region < options_.min_sheet_agreement * small_weight) return;
    // The pair: the small side (1) and the region (0); the rest (-1).
    std::vector<signed char> side(n, -1);
    double pair_area[2] = {0, 0};
    for (std::size_t i = 0; i < n; ++i) {
      if (split.side[i] == small)
        side[i] = 1;
      else if (region[large_index[i]])
        side[i] = 0;
      if (side[i] >= 0) pair_area[side[i]] += triangle_area_[tris[i]];
    }
    if (!edge_sheet(p, tris, local, links, side, split.moved, pair_area, vertex_patch)) return;
    // The rest in connected pieces, each with two rails of some prism.
    std::vector<int> piece(n, -1);
    std::vector<std::vector<int>> pieces;
    for (std::size_t i = 0; i < n; ++i) {
      if (side[i] >= 0 || piece[i] >= 0) continue;
      const int id = static_cast<int>(pieces.size());
      pieces.emplace_back(1, static_cast<int>(i));
      piece[i] = id;
      for (std::size_t k = 0; k < pieces[id].size(); ++k)
        for (int j : neighbours[pieces[id][k]])
          if (side[j] < 0 && piece[j] < 0) piece[j] = id, pieces[id].push_back(j);
    }
    // (As collect_patch_rails counts them: rails on its outline, not inside.)
    for (std::size_t id = 0; id < pieces.size(); ++id) {
      std::set<int> outline;
      for (int i : pieces[id])
        for (int k = 0; k < 3; ++k) {
          const int other = triangle_across_[3 * tris[i] + k];
          if (other < 0) continue;
          const auto it = out_.triangle_patch[other] == p ? local.find(other) : local.end();
          if (it != local.end() && piece[it->second] == static_cast<int>(id)) continue;
          for (int r : rail_edges_[triangle_edge_slot_[3 * tris[i] + k]]) outline.insert(r);
        }
      if (!two_rails_of_a_prism(count_rails_per_prism({outline.begin(), outline.end()}))) return;
    }
    std::vector<int> sides[2];
    for (std::size_t i = 0; i < n; ++i)
      if (side[i] >= 0) sides[side[i]].push_back(tris[i]);
    const int a = new_patch_of(sides[1]), b = new_patch_of(sides[0]);
    forced.push_back({a, b});
    out_.carved_edge_sheets.push_back({p, a, b});
    // The largest piece stays p.
    std::size_t largest = 0;
    for (std::size_t k = 1; k < pieces.size(); ++k)
      if (pieces[k].size() > pieces[largest].size()) largest = k;
    for (std::size_t k = 0; k < pieces.size(); ++k) {
      if (k == largest) continue;
      std::vector<int> moved_out;
      for (int i : pieces[k]) moved_out.push_back(tris[i]);
      std::sort(moved_out.begin(), moved_out.end());
      out_.carved_edge_sheets.back().push_back(new_patch_of(moved_out));
    }
  }

  // Whether the two-sided split of edge patch p (triangles `tris`, facing
  // `links` between them) gives the two sides of a thin sheet
  // (SortingOptions::split_edge_sheets): sides of a size that face each other
  // squarely across a thin gap, and some prism with a rail on each. Across a
  // convex edge that grew no prism the faces meet at about 90° and face each
  // other too, but not squarely: those are no sheet.
  // `side`: per triangle of `tris`, 0 or 1, or -1 for one in neither side
  // (carve_edge_sheet's rest); `moved` as TwoSidedSplit's.
  bool edge_sheet(int p, const std::vector<int>& tris, const std::unordered_map<int, int>& local,
                  const std::vector<std::vector<std::pair<int, double>>>& links,
                  const std::vector<signed char>& side, const std::vector<char>& moved,
                  const double (&side_area)[2], const std::vector<int>& vertex_patch) const {
    if (std::min(side_area[0], side_area[1]) <
        options_.min_edge_sheet_area_ratio * std::max(side_area[0], side_area[1]))
      return false;
    // The facing weight across the split, and its mean cosine, without the
    // small pieces moved over (as the agreement).
    const auto counted = [&](std::size_t i) {
      return side[i] >= 0 && (moved.empty() || !moved[i]);
    };
    double weight = 0, cosine = 0;
    for (std::size_t i = 0; i < tris.size(); ++i)
      for (const auto& [j, w] : links[i])
        if (side[i] != side[j] && counted(i) && counted(j)) {
          weight += w;
          cosine += w * dot(triangle_normal_[tris[i]], triangle_normal_[tris[j]]);
        }
    const double most_cosine =
        std::cos(options_.min_edge_sheet_facing_degrees * std::numbers::pi / 180);
    if (weight <= 0 || cosine > most_cosine * weight) return false;
    if (facing_thickness(p, tris, side, vertex_patch) >
        options_.max_edge_sheet_thickness * std::sqrt(side_area[0] + side_area[1]))
      return false;
    return split_crosses_a_prism(p, local, side);
  }

  // The mean distance of the 33-tets' apexes inside patch p from their
  // faces' planes, over p's triangles `tris` on a side (`side` >= 0): how
  // thick the sheet is that the two sides bound.
  double facing_thickness(int p, const std::vector<int>& tris, const std::vector<signed char>& side,
                          const std::vector<int>& vertex_patch) const {
    double sum = 0;
    int n = 0;
    for (std::size_t i = 0; i < tris.size(); ++i) {
      const int f = tris[i], v = apex_[f];
      if (side[i] < 0) continue;
      if (v < 0 || vertex_patch[v] != p) continue;
      const Vec3& a = surface_.vertices[surface_.triangles[f][0]];
      sum += std::abs(dot(sub(surface_.vertices[v], a), triangle_normal_[f]));
      ++n;
    }
    return n > 0 ? sum / n : 0.0;
  }

  // Whether a two-sided split of edge patch p puts rails of some prism on
  // each side: the patch carried two rails of a prism because the sheet's
  // two sides were joined (a cup's walls across a rim one triangle wide,
  // whose knife prisms have a rail on the inner and one on the outer wall).
  bool split_crosses_a_prism(int p, const std::unordered_map<int, int>& local,
                             const std::vector<signed char>& side) const {
    // Per rail on p: its edges beside p's triangles on side 0 and on side 1.
    std::map<int, std::array<int, 2>> rail_sides;
    for (int e : patch_rail_slots_[p])
      for (int f : edge_faces_[e]) {
        if (f < 0 || out_.triangle_patch[f] != p) continue;
        const int s = side[local.at(f)];
        if (s < 0) continue;
        for (int r : rail_edges_[e]) ++rail_sides[r][s];
      }
    std::map<int, std::array<int, 2>> prism_sides;  // rails mostly on each side, per prism
    for (const auto& [r, n] : rail_sides) ++prism_sides[out_.rails[r].prism][n[1] > n[0] ? 1 : 0];
    for (const auto& [prism, n] : prism_sides)
      if (n[0] > 0 && n[1] > 0) return true;
    return false;
  }

  // A captive patch C whose 33-tets mostly reach into one other patch X (an
  // edge or captive patch) faces its partner there: the rails that should
  // have cut it out of X stop short (rail_end_gaps). The partner is carved out
  // of X: the triangles C's 33-tets face and those whose 33-tets face C, made
  // whole (marked_region), kept when it is of C's size and takes in most of
  // C's facing.
  // Returns how many partners it carved out.
  int carve_partners(const Facing& facing, std::vector<std::pair<int, int>>& forced) {
    int carvings = 0;
    const std::size_t np = out_.patches.size();
    std::vector<char> taken(np, 0);
    // The sides of the sheets split before (carve_from_extrusion_patches may
    // carve out of them too, the rest staying paired as split).
    std::vector<char> split_side(np, 0);
    for (const auto& [a, b] : forced) taken[a] = taken[b] = split_side[a] = split_side[b] = 1;
    const std::vector<int>& vertex_patch = vertex_patch_;  // new_patch_of keeps it current
    // Per triangle, scratch for one C at a time: its facing weight, and its
    // index among the triangles of X looked at (-1: not looked at). `weighted`
    // and `xs` list what the last C set, to be reset before the next one.
    const std::size_t nf = surface_.triangles.size();
    std::vector<double> weight(nf, 0);
    std::vector<char> has_weight(nf, 0);
    std::vector<int> local(nf, -1);
    std::vector<int> weighted, xs;
    for (std::size_t c = 0; c < np; ++c) {
      for (int u : xs) local[u] = -1;
      for (int u : weighted) weight[u] = 0, has_weight[u] = 0;
      xs.clear();
      weighted.clear();
      if (taken[c] || out_.patches[c].kind != PatchKind::kCaptive) continue;
      const int C = static_cast<int>(c);
      settle_patch_list(C);  // an earlier partner may have come out of it
      const std::vector<int>& cs = out_.patches[c].triangles;
      if (cs.size() < options_.min_carved_captive_triangles) continue;
      // The patch each of C's 33-tets faces (by C's triangle): that of its
      // apex, or with facing_through_rail_apexes, for an apex on a rail, that
      // of the triangle around it faced most squarely (-1: none).
      std::size_t apex_inside = 0;
      for (int f : cs) apex_inside += facing.apex[f] >= 0 && vertex_patch[facing.apex[f]] >= 0;
      const bool through_rails = options_.facing_through_rail_apexes && 4 * apex_inside < cs.size();
      std::vector<int> faced(cs.size(), -1);
      for (std::size_t i = 0; i < cs.size(); ++i) {
        const int f = cs[i], v = facing.apex[f];
        if (v < 0) continue;
        if (vertex_patch[v] >= 0) {
          faced[i] = vertex_patch[v];
          continue;
        }
        if (!through_rails) continue;
        double best_weight = 0;
        for (int u : facing.vertex_triangles[v]) {
          const double w = facing.weight(f, u);
          if (w > best_weight) best_weight = w, faced[i] = out_.triangle_patch[u];
        }
      }
      std::map<int, int> reach;  // patch → C's 33-tets facing it
      int facing_tets = 0;
      for (int patch : faced) {
        if (patch < 0) continue;
        ++facing_tets;
        ++reach[patch];
      }
      int X = -1, best = 0;
      for (const auto& [patch, count] : reach)
        if (count > best) best = count, X = patch;
      if (X < 0 || X == C || best < options_.min_sheet_self_facing * facing_tets) continue;
      const bool split = static_cast<std::size_t>(X) < np && split_side[X];
      if ((taken[X] && !split) || ((split || out_.patches[X].kind == PatchKind::kExtrusion) &&
                                   !options_.carve_from_extrusion_patches))
        continue;
      // The shadow of C in X, by facing weight both ways: C's 33-tets reaching
      // into X, and X's reaching into C.
      const auto add_weight = [&](int u, double w) {
        if (!has_weight[u]) has_weight[u] = 1, weighted.push_back(u);
        weight[u] += w;
      };
      for (std::size_t i = 0; i < cs.size(); ++i) {
        if (faced[i] != X) continue;
        const int f = cs[i];
        for (int u : facing.vertex_triangles[facing.apex[f]]) add_weight(u, facing.weight(f, u));
      }
      std::vector<int> inner;  // C's vertices on no rail, each once, sorted
      std::vector<char>& listed = vertex_marks();
      for (int f : cs)
        for (int v : surface_.triangles[f])
          if (vertex_patch[v] == C && !listed[v]) listed[v] = 1, inner.push_back(v);
      for (int v : inner) listed[v] = 0;
      sort_distinct(inner, listed);
      for (int v : inner)
        for (int u : facing.apex_of[v])
          if (out_.triangle_patch[u] == X)
            for (int g : facing.vertex_triangles[v]) add_weight(u, facing.weight(u, g));
      // The part of X within reach of the shadow (the filter cannot carry it
      // farther); its edge leads on to the rest of X.
      constexpr int kReach = 32, kMarkedRegionSweeps = 20;
      // A shadow of a few triangles is tried within kShortReach steps first.
      constexpr int kShortReach = 8;
      constexpr std::size_t kShortReachShadow = 64;
      for (int u : weighted)
        if (out_.triangle_patch[u] == X && weight[u] > 0) xs.push_back(u);
      sort_distinct(xs, triangle_marks());
      for (std::size_t i = 0; i < xs.size(); ++i) local[xs[i]] = static_cast<int>(i);
      const std::size_t shadow = xs.size();  // xs[0, shadow): the marked triangles, hop 0
      // Breadth first from the shadow, each triangle's neighbours listed as it
      // is reached: those within reach are all taken in, and a triangle at the
      // reach with a neighbour outside leads on (anchored). A small shadow
      // first to a few steps only: the region found there is the one the
      // whole reach gives unless it comes near the cut or the cut could change
      // its holes (RegionReach), and then the search is done again to the
      // whole reach. (On rocker, 526 of the 718 searches have a small shadow,
      // with regions of at most 25 triangles, and all of them end at the short
      // reach; the other 192, with regions of 400 triangles and more, go to the
      // whole reach at once, as the short one would not decide them.)
      std::vector<int> hops;
      FlatGraph neighbours;
      std::vector<char> anchored, region;
      std::vector<double> marks;
      for (const int reach : {shadow <= kShortReachShadow ? kShortReach : kReach, kReach}) {
        for (std::size_t i = shadow; i < xs.size(); ++i) local[xs[i]] = -1;
        xs.resize(shadow);
        hops.assign(shadow, 0);
        neighbours = FlatGraph{};
        neighbours.start.reserve(xs.size() + 1);
        neighbours.items.reserve(3 * xs.size());
        anchored.clear();
        RegionReach cut;
        cut.near_edge_from = std::numeric_limits<std::size_t>::max();
        for (std::size_t i = 0; i < xs.size(); ++i) {
          if (hops[i] >= reach - 1) cut.near_edge_from = std::min(cut.near_edge_from, i);
          const bool within = hops[i] < reach;
          char leads_on = 0;
          for_patch_neighbours(xs[i], X, [&](int o) {
            if (local[o] < 0) {
              if (!within) {
                leads_on = 1;
                return;
              }
              local[o] = static_cast<int>(xs.size());
              xs.push_back(o);
              hops.push_back(hops[i] + 1);
            }
            neighbours.items.push_back(local[o]);
          });
          neighbours.end_node();
          anchored.push_back(leads_on);
        }
        if (xs.empty()) break;
        marks.assign(xs.size(), 0);
        for (std::size_t i = 0; i < xs.size(); ++i) marks[i] = weight[xs[i]];
        const bool last = reach == kReach;
        region =
            marked_region(neighbours, marks, anchored, kMarkedRegionSweeps, last ? nullptr : &cut);
        if (last || cut.decided) break;
      }
      if (xs.empty()) continue;
      const auto in_region = [&](int u) { return local[u] >= 0 && region[local[u]]; };
      std::vector<int> carved;
      for (std::size_t i = 0; i < xs.size(); ++i)
        if (region[i]) carved.push_back(xs[i]);
      if (carved.empty()) continue;
      sort_distinct(carved, triangle_marks());
      // Of C's size, and facing C.
      double area_c = 0, area_s = 0;
      for (int f : cs) area_c += facing.area[f];
      for (int u : carved) area_s += facing.area[u];
      int into_shadow = 0;
      for (std::size_t i = 0; i < cs.size(); ++i) {
        if (faced[i] < 0) continue;
        bool on = false;
        for (int u : facing.vertex_triangles[facing.apex[cs[i]]]) on |= in_region(u);
        into_shadow += on;
      }
      if (std::min(area_c, area_s) < options_.min_pair_area_ratio * std::max(area_c, area_s) ||
          into_shadow < options_.min_sheet_agreement * facing_tets)
        continue;
      // Carved out of an extrusion patch (carve_from_extrusion_patches), the
      // rest of it stays its partner's: it may now have two rails of a prism
      // (those the carving left between it and the part carved out, on a
      // rib's foot) and would go edge patch, leaving the partner captive.
      const int partner =
          out_.patches[X].kind == PatchKind::kExtrusion ? out_.patches[X].partner : -1;
      const int q = new_patch_of(carved);
      taken.push_back(1);
      taken[c] = 1;
      forced.push_back({C, q});
      ++carvings;
      if (partner >= 0 && !taken[partner]) {
        taken[X] = taken[partner] = 1;
        forced.push_back({X, partner});
      }
    }
    return carvings;
  }

  // Sorts `v`, distinct indices below marks.size() (`marks` all 0, and left
  // so): many of them by marking them and reading the marks in order, which
  // beats std::sort from some thousands on (a captive patch's vertices).
  static void sort_distinct(std::vector<int>& v, std::vector<char>& marks) {
    if (16 * v.size() < marks.size()) {
      std::sort(v.begin(), v.end());
      return;
    }
    for (int i : v) marks[i] = 1;
    v.clear();
    for (std::size_t i = 0; i < marks.size(); ++i)
      if (marks[i]) marks[i] = 0, v.push_back(static_cast<int>(i));
  }
  // Scratch marks, all 0 between uses: per surface vertex, per triangle.
  std::vector<char>& vertex_marks() {
    vertex_marks_.resize(surface_.vertices.size(), 0);
    return vertex_marks_;
  }
  std::vector<char>& triangle_marks() {
    triangle_marks_.resize(surface_.triangles.size(), 0);
    return triangle_marks_;
  }

  void find_secondary_prisms() {
    for (std::size_t p = 0; p < out_.patches.size(); ++p) {
      Patch& patch = out_.patches[p];
      if (patch.kind != PatchKind::kEdge) continue;
      const std::map<int, int> rails_per_prism = count_rails_per_prism(patch.rails);
      SecondaryPrism secondary{static_cast<int>(p), {}};
      for (const auto& [prism, count] : rails_per_prism)
        if (count >= 2) secondary.prisms.push_back(prism);
      if (secondary.prisms.empty())  // an edge patch between two bonded prisms
        for (const auto& [a, ca] : rails_per_prism)
          for (const auto& [b, cb] : rails_per_prism)
            if (a != b && bonded_prisms_.count({std::min(a, b), std::max(a, b)})) {
              secondary.prisms.push_back(a);
              break;
            }
      patch.secondary = static_cast<int>(out_.secondary_prisms.size());
      out_.secondary_prisms.push_back(std::move(secondary));
    }
  }

  // Rails of different prisms sharing edges, and the prisms that run together
  // along a rail (over at least half of the shorter one).
  void find_shared_rails() {
    for (const auto& [rr, edges] : shared_rail_edges(out_.rails))
      shared_rails_[rr] = static_cast<int>(edges.size());
    for (const auto& [rr, count] : shared_rails_)
      if (count >= 3 && !fused_stretch(count, out_.rails[rr.first], out_.rails[rr.second])) {
        int pa = out_.rails[rr.first].prism, pb = out_.rails[rr.second].prism;
        bonded_prisms_.insert({std::min(pa, pb), std::max(pa, pb)});
      }
  }

  // Step 4.2.13: ducts (prisms sharing two rails) and cables (rails sharing all edges).
  void find_ducts() {
    // Rails of two prisms that run together over most of the shorter one make
    // the prisms a duct; a shorter shared stretch is a fused rail segment.
    std::map<std::pair<int, int>, int> prism_shared_rails;
    for (const auto& [rr, count] : shared_rails_) {
      const Rail &ra = out_.rails[rr.first], &rb = out_.rails[rr.second];
      if (count == static_cast<int>(rail_edges(ra).size()) &&
          count == static_cast<int>(rail_edges(rb).size()))
        ++out_.cables;
      if (fused_stretch(count, ra, rb)) {
        ++fused_rail_segments_;
        continue;
      }
      int pa = out_.rails[rr.first].prism, pb = out_.rails[rr.second].prism;
      ++prism_shared_rails[{std::min(pa, pb), std::max(pa, pb)}];
    }
    UnionFind uf(out_.primary_prisms.size());
    std::vector<char> in_duct(out_.primary_prisms.size(), 0);
    for (const auto& [pp, count] : prism_shared_rails)
      if (count >= 2) {
        uf.unite(pp.first, pp.second);
        in_duct[pp.first] = in_duct[pp.second] = 1;
      }
    std::map<int, std::vector<int>> groups;
    for (std::size_t p = 0; p < in_duct.size(); ++p)
      if (in_duct[p]) groups[uf.find(static_cast<int>(p))].push_back(static_cast<int>(p));
    for (auto& [root, prisms] : groups) out_.ducts.push_back({std::move(prisms)});
  }

  // Blocks of paper §4: 64-tets, primary prisms, extrusions, secondary prisms.
  void assign_blocks() {
    const std::size_t nt = mesh_.tets.size();
    out_.tet_block.assign(nt, -1);
    std::vector<int> tet64_block(nt, -1);
    for (std::size_t t = 0; t < nt; ++t)
      if (out_.labels[t] == kLabel64) {
        tet64_block[t] = static_cast<int>(out_.block_kinds.size());
        out_.block_kinds.push_back(BlockKind::kTet64);
      }
    const int prism_base = static_cast<int>(out_.block_kinds.size());
    out_.block_kinds.insert(out_.block_kinds.end(), out_.primary_prisms.size(),
                            BlockKind::kPrimaryPrism);
    const int pair_base = static_cast<int>(out_.block_kinds.size());
    out_.block_kinds.insert(out_.block_kinds.end(), out_.extrusion_pairs.size(),
                            BlockKind::kExtrusion);
    const int secondary_base = static_cast<int>(out_.block_kinds.size());
    out_.block_kinds.insert(out_.block_kinds.end(), out_.secondary_prisms.size(),
                            BlockKind::kSecondaryPrism);
    auto patch_block = [&](int p) {
      if (p < 0) return -1;
      const Patch& patch = out_.patches[p];
      if (patch.kind == PatchKind::kExtrusion) return pair_base + patch.pair;
      if (patch.kind == PatchKind::kEdge) return secondary_base + patch.secondary;
      return -1;
    };
    for (std::size_t t = 0; t < nt; ++t) {
      if (tet64_block[t] >= 0) {
        out_.tet_block[t] = tet64_block[t];
        continue;
      }
      if (out_.tet_prism[t] >= 0) {
        out_.tet_block[t] = prism_base + out_.tet_prism[t];
        continue;
      }
      int block = -1;
      for (int i = 0; i < 4 && block < 0; ++i)  // a surface face tells its patch
        if (mesh_.neighbours[t][i] < 0) {
          const int f = face_triangle(t, i);
          if (f >= 0) block = patch_block(out_.triangle_patch[f]);
        }
      for (int e = 0; e < 6 && block < 0; ++e)  // else an exposed edge inside a patch
        if (edge_slot(t, e) >= 0) block = patch_block(slot_patch(edge_slot(t, e)));
      out_.tet_block[t] = block;
    }
    // Tets touching the surface only along rails (44-tets spanning two rails)
    // join the extrusion or secondary prism of a face neighbour, lowest first.
    // A tet walled in by prisms and 64-tets (a 12-tet at a feature edge between
    // two stacks) joins the block of its first face neighbour.
    // Layer by layer, each layer's blocks read from the one before it; only
    // the neighbours of the last layer can join the next.
    std::vector<int>& block = out_.tet_block;
    std::vector<char> queued(nt, 0);
    for (int min_block : {pair_base, 0}) {
      const auto joins = [&](int t) {  // the block t takes from the layer before, or -1
        for (int n : mesh_.neighbours[t])
          if (n >= 0 && block[n] >= min_block) return block[n];
        return -1;
      };
      std::vector<int> layer;
      for (std::size_t t = 0; t < nt; ++t)
        if (block[t] < 0 && joins(static_cast<int>(t)) >= 0) layer.push_back(static_cast<int>(t));
      std::vector<std::pair<int, int>> taken;
      while (!layer.empty()) {
        taken.clear();
        for (int t : layer) taken.push_back({t, joins(t)});
        std::vector<int> next;
        for (const auto& [t, b] : taken) block[t] = b;
        for (const auto& [t, b] : taken)
          for (int n : mesh_.neighbours[t])
            if (n >= 0 && block[n] < 0 && !queued[n]) queued[n] = 1, next.push_back(n);
        for (int n : next) queued[n] = 0;
        std::sort(next.begin(), next.end());
        layer = std::move(next);
      }
    }
  }

  // The degeneracies of paper §6 that are present (detection only).
  void count_degeneracies() {
    auto& d = out_.degeneracies;
    for (const char* name :
         {"prisms_under_3_tets", "patches_under_3_faces", "one_face_patches", "captive_patches",
          "non_chain_prisms", "prisms_without_3_rails", "rails_with_loose_ends", "irregular_prisms",
          "twisted_loop_prisms", "folded_rails", "rail_edges_inside_patches", "fused_rail_segments",
          "flat_12_tets", "flat_01_tets", "unusual_tets", "ducts_with_unequal_stacks"})
      d[name] = 0;
    if (options_.tet_blocks) d["unassigned_tets"] = 0;
    const std::vector<char> corner_vertices =
        prism_end_vertices(mesh_, out_.labels, mesh_.vertices.size());
    // Per tet, counted in plain integers: a look-up by name per tet was a
    // tenth of the step.
    static constexpr std::array<bool, kLabel144 + 1> kKnown = [] {
      std::array<bool, kLabel144 + 1> known{};
      for (int l : {kLabel64, kLabel54, kLabel44, kLabel144, kLabel34, kLabel33, kLabel23, kLabel12,
                    kLabel01})
        known[l] = true;
      return known;
    }();
    const double flat_limit = std::cos(options_.flat_angle_degrees * M_PI / 180.0);
    int unassigned = 0, unusual = 0, flat_12 = 0, flat_01 = 0;
    for (std::size_t t = 0; t < mesh_.tets.size(); ++t) {
      const int l = out_.labels[t];
      if (options_.tet_blocks) unassigned += out_.tet_block[t] < 0;
      unusual += l < 0 || l > kLabel144 || !kKnown[l];
      if ((l == kLabel12 || l == kLabel01) && flat_tet(static_cast<int>(t), flat_limit))
        ++(l == kLabel12 ? flat_12 : flat_01);
    }
    if (options_.tet_blocks) d["unassigned_tets"] = unassigned;
    d["unusual_tets"] = unusual;
    d["flat_12_tets"] = flat_12;
    d["flat_01_tets"] = flat_01;
    for (const PrimaryPrism& prism : out_.primary_prisms) {
      if (prism.tets.size() < 3) d["prisms_under_3_tets"]++;
      if (!prism.chain) d["non_chain_prisms"]++;
      if (prism.rails.size() != 3) d["prisms_without_3_rails"]++;
      if (prism.kind == PrismKind::kIrregular) d["irregular_prisms"]++;
    }
    for (const Rail& rail : out_.rails) {
      if (rail.closed || rail.vertices.empty()) continue;
      if (!corner_vertices[rail.vertices.front()] || !corner_vertices[rail.vertices.back()])
        d["rails_with_loose_ends"]++;
    }
    for (const Patch& patch : out_.patches) {
      if (patch.triangles.size() <= 2) d["patches_under_3_faces"]++;
      if (patch.triangles.size() == 1) d["one_face_patches"]++;
      if (patch.kind == PatchKind::kCaptive) d["captive_patches"]++;
    }
    for (const Duct& duct : out_.ducts) {
      std::set<std::size_t> sizes;
      for (int p : duct.prisms) sizes.insert(out_.primary_prisms[p].tets.size());
      if (sizes.size() > 1) d["ducts_with_unequal_stacks"]++;
    }
    d["twisted_loop_prisms"] = twisted_loops_;
    d["unbalanced_pairs_refused"] = unbalanced_pairs_;
    d["self_facing_pairs_refused"] = self_facing_pairs_;
    d["rail_edges_inside_patches"] = inner_rail_edges_;
    for (const Rail& rail : out_.rails) {  // a rail running a → b → a folds back on itself
      const auto& v = rail.vertices;
      for (std::size_t i = 0; i + 2 < v.size(); ++i) d["folded_rails"] += v[i] == v[i + 2];
    }
    d["fused_rail_segments"] = fused_rail_segments_;
  }

  // A 12/01-tet is flat when its surface faces are nearly coplanar (the
  // cosines of the angles between their normals at least `limit`): it sits
  // on a smooth surface rather than on a convex feature edge or corner.
  bool flat_tet(int t, double limit) const {
    const Tet& tet = mesh_.tets[t];
    std::array<Vec3, 4> normals;
    int count = 0;
    for (int i = 0; i < 4; ++i)
      if (mesh_.neighbours[t][i] < 0) {
        Tri f = tet_face(tet, i);
        Vec3 n = cross(sub(mesh_.vertices[f[1]], mesh_.vertices[f[0]]),
                       sub(mesh_.vertices[f[2]], mesh_.vertices[f[0]]));
        double len = std::sqrt(dot(n, n));
        if (len > 0) normals[count++] = scale(n, 1.0 / len);
      }
    for (int i = 0; i < count; ++i)
      for (int j = i + 1; j < count; ++j)
        if (dot(normals[i], normals[j]) < limit) return false;
    return count >= 2;
  }

  TetSurfaceSlots own_slots_;  // when the caller keeps none
  TetSurfaceSlots& slots_;     // per tet: where it meets the surface
  const TetMesh& mesh_;
  const SurfaceMesh& surface_;
  SortingOptions options_;
  Sorting out_;
  // The surface's topology (SurfaceTopology), read only.
  const SurfaceEdgeIndex& surface_edges_;
  const std::vector<std::array<int, 2>>& edge_faces_;  // per surface edge slot: its triangles
  const std::vector<int>& triangle_edge_slot_;         // per triangle side (3 f + k): its edge slot
  const std::vector<int>& triangle_across_;            // per triangle side: the triangle there
  const std::vector<double>& triangle_area_;           // per surface triangle: its area
  const std::vector<Vec3>& triangle_normal_;           // per surface triangle: its unit normal
  const FlatGraph& vertex_triangles_;                  // per surface vertex: its triangles
  std::vector<std::uint8_t> exposed_edges_;   // per tet: bit e set when edge_slot(t, e) >= 0
  std::vector<char> walked_;                  // per tet, scratch of walk: all 0 between walks
  FlatGraph rail_edges_;                      // per surface edge slot: the rails through it
  std::vector<std::vector<int>> patch_rail_slots_;  // per patch: its rail edges' slots, ascending
  std::vector<int> patch_outline_;            // per patch: its rail edges with another patch beside
  struct RailsScratch {                       // graph_rails'
    std::vector<std::uint64_t> edges;
    std::vector<std::pair<int, int>> pairs;
    std::vector<int> vertices, start, neighbours;
    std::vector<char> used;
  } rails_scratch_;
  std::vector<char> on_rail_;                 // per surface edge slot: rail_edges_ not empty
  std::vector<char> vertex_marks_, triangle_marks_;  // see vertex_marks
  std::vector<int> apex_;  // per surface triangle: the apex of its 33-tet (a surface vertex), or -1
  std::vector<std::array<int, 2>> exposed_44_;  // per 44-tet: the slots of its two exposed edges
  std::vector<int> vertex_patch_;  // per surface vertex: its patch, -2 on several (vertex_patches)
  std::map<std::pair<int, int>, int>
      shared_rails_;  // (rail, rail) of different prisms → shared edges
  std::set<std::pair<int, int>> bonded_prisms_;  // (prism, prism) sharing a rail
  std::vector<int> unsettled_;  // patches whose lists still hold triangles moved out (new_patch_of)
  int twisted_loops_ = 0;
  int unbalanced_pairs_ = 0;  // pairings refused by min_pair_area_ratio
  int self_facing_pairs_ = 0;  // pairings refused as a side faces itself (both classifications)
  int fused_rail_segments_ = 0;
  int inner_rail_edges_ = 0;
};

}  // namespace

PatchAreaShares patch_area_shares(const SurfaceMesh& m, const Sorting& s) {
  const std::vector<double> area = patch_areas(m, s);
  double total = 0, paired = 0;
  for (std::size_t p = 0; p < area.size(); ++p) {
    total += area[p];
    if (s.patches[p].kind == PatchKind::kExtrusion) paired += area[p];
  }
  PatchAreaShares out;
  if (total > 0) {
    out.largest = *std::max_element(area.begin(), area.end()) / total;
    out.paired = paired / total;
    out.largest_uncarved = out.largest;
    for (const std::vector<int>& pieces : s.carved_edge_sheets) {
      double whole = 0;
      for (int p : pieces) whole += area[p];
      out.largest_uncarved = std::max(out.largest_uncarved, whole / total);
    }
  }
  return out;
}

SurfaceTopology::SurfaceTopology(const SurfaceMesh& surface, std::size_t num_vertices,
                                 bool two_threads) {
  const std::size_t nf = surface.triangles.size();
  // The triangles' areas and normals and the vertices' triangles need nothing
  // of the edges: on a large surface they may be made on another thread
  // meanwhile.
  const auto per_triangle_and_vertex = [&] {
    triangle_area.resize(nf);
    triangle_normal.resize(nf);
    for (std::size_t f = 0; f < nf; ++f) {
      const Vec3 n = doubled_area_vector(surface, f);
      const double len = std::sqrt(dot(n, n));
      triangle_area[f] = 0.5 * len;
      triangle_normal[f] = len > 0 ? scale(n, 1.0 / len) : n;
    }
    vertex_triangles = hexsort::vertex_triangles(surface);
  };
  constexpr std::size_t kTwoThreadTriangles = 20000;
  std::future<void> beside;
  if (two_threads && nf >= kTwoThreadTriangles)
    beside = std::async(std::launch::async, per_triangle_and_vertex);
  else
    per_triangle_and_vertex();
  edges = SurfaceEdgeIndex(surface.triangles, num_vertices, &triangle_edge_slot);
  edge_faces.assign(edges.slots(), {-1, -1});
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      auto& faces = edge_faces[triangle_edge_slot[3 * f + k]];
      faces[faces[0] < 0 ? 0 : 1] = static_cast<int>(f);
    }
  triangle_across.resize(3 * nf);
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const auto& faces = edge_faces[triangle_edge_slot[3 * f + k]];
      triangle_across[3 * f + k] = faces[0] == static_cast<int>(f) ? faces[1] : faces[0];
    }
  if (beside.valid()) beside.get();
}

SortingOptions second_look_options(SortingOptions options) {
  options.facing_through_rail_apexes = options.carve_from_extrusion_patches = true;
  return options;
}

Sorting sort_tets(const TetMesh& tets, const SurfaceMesh& surface, const SortingOptions& options) {
  return sort_tets(tets, surface, SurfaceTopology(surface, tets.vertices.size()), options);
}

Sorting sort_tets(const TetMesh& tets, const SurfaceMesh& surface, const SurfaceTopology& topology,
                  const SortingOptions& options) {
  return Sorter(tets, surface, topology, options, nullptr).run();
}

Sorting sort_tets(const TetMesh& tets, const SurfaceMesh& surface, const SurfaceTopology& topology,
                  const SortingOptions& options, TetSurfaceSlots& slots) {
  return Sorter(tets, surface, topology, options, &slots).run();
}

}  // namespace hexsort
