#include "local_retet.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "geometry.h"

namespace hexsort {
namespace {

// Six times the volume inside `s`, about its first vertex (far from the
// origin, the products would cancel).
double enclosed_volume6(const SurfaceMesh& s) {
  if (s.vertices.empty()) return 0;
  const Vec3 o = s.vertices[0];
  double v = 0;
  for (const Tri& t : s.triangles)
    v += dot(sub(s.vertices[t[0]], o), cross(sub(s.vertices[t[1]], o), sub(s.vertices[t[2]], o)));
  return v;
}

// A face of the cavity's boundary, `triangle` oriented out of the cavity: a
// face of a kept tet towards it (`tet`, `face` in the output mesh) or an
// edited triangle no kept tet has (`tet` -1).
struct Wall {
  FaceKey key;
  int tet, face;
  Tri triangle;
};

// Links the tets from `first_new` on (the cavity's) among themselves and to
// the kept tets through `walls`; the kept tets' other links are set already.
// False unless the new tets' faces pair up inside the cavity and their
// unpaired faces are the walls, each once. The faces are sorted rather than
// hashed, and only the cavity's: the kept tets keep their old links.
bool link_cavity(TetMesh& m, std::size_t first_new, std::vector<Wall> walls) {
  struct Slot {
    FaceKey key;
    int tet, face;
  };
  const auto before = [](const auto& a, const auto& b) {
    return !same_key(a.key, b.key) ? a.key < b.key
           : a.tet != b.tet        ? a.tet < b.tet
                                   : a.face < b.face;
  };
  std::vector<Slot> slots;
  slots.reserve((m.tets.size() - first_new) * 4);
  for (std::size_t t = first_new; t < m.tets.size(); ++t)
    for (int i = 0; i < 4; ++i)
      slots.push_back({face_key(tet_face(m.tets[t], i)), static_cast<int>(t), i});
  std::sort(slots.begin(), slots.end(), before);
  std::sort(walls.begin(), walls.end(), before);
  std::vector<char> used(walls.size(), 0);
  const auto wall_of = [&](const FaceKey& key) {
    auto it = std::lower_bound(walls.begin(), walls.end(), key,
                               [](const Wall& w, const FaceKey& k) { return w.key < k; });
    if (it == walls.end() || !same_key(it->key, key)) return -1;
    if (it + 1 != walls.end() && same_key((it + 1)->key, key)) return -2;  // a wall twice
    return static_cast<int>(it - walls.begin());
  };
  for (std::size_t k = 0; k < slots.size();) {
    std::size_t j = k + 1;
    while (j < slots.size() && same_key(slots[j].key, slots[k].key)) ++j;
    const int w = wall_of(slots[k].key);
    if (j - k > 2 || w == -2) return false;  // a third tet on this face
    if (j - k == 2) {
      if (w >= 0) return false;  // two cavity tets and a wall on one face
      m.neighbours[slots[k].tet][slots[k].face] = slots[k + 1].tet;
      m.neighbours[slots[k + 1].tet][slots[k + 1].face] = slots[k].tet;
    } else {
      if (w < 0) return false;  // a cavity face on nothing
      used[w] = 1;
      const Wall& wall = walls[w];
      if (wall.tet >= 0) {
        m.neighbours[slots[k].tet][slots[k].face] = wall.tet;
        m.neighbours[wall.tet][wall.face] = slots[k].tet;
      }
    }
    k = j;
  }
  return std::all_of(used.begin(), used.end(), [](char u) { return u != 0; });
}

// One attempt with the cavity grown by `rings` surface rings.
Result<TetMesh> retetrahedralize_with_rings(const TetMesh& old, const SurfaceMesh& edited,
                                            const std::vector<int>& vertex_map,
                                            const DelaunayOptions& delaunay, int rings,
                                            double max_cavity_share, LocalRetetInfo* info) {
  const int nv = static_cast<int>(edited.vertices.size());
  if (old.steiner_points() != 0)
    return Status::Internal("local tetrahedralization: the old mesh has Steiner points");
  if (vertex_map.size() != old.vertices.size())
    return Status::Internal("local tetrahedralization: the vertex map does not fit the old mesh");
  // Vertices the edits changed: new ones, and those whose triangles differ.
  std::vector<char> changed(static_cast<std::size_t>(nv), 1);
  std::vector<char> mapped(static_cast<std::size_t>(nv), 0);
  for (int w : vertex_map) {
    if (w < -1 || w >= nv || (w >= 0 && mapped[w]))
      return Status::Internal("local tetrahedralization: the vertex map is not one-to-one");
    if (w >= 0) changed[w] = 0, mapped[w] = 1;
  }
  auto map_face = [&](const Tri& f, Tri& out) {
    for (int k = 0; k < 3; ++k) out[k] = vertex_map[f[k]];
    return out[0] >= 0 && out[1] >= 0 && out[2] >= 0;
  };
  // The edited triangles that are faces of the old boundary are marked (one
  // index, over the edited surface, answers both ways), and each old boundary
  // face (4 t + i) notes its edited triangle (-1: none, -2: several), so that
  // a kept tet's surface faces are not looked up again.
  const TriangleIndex new_faces(edited.triangles, edited.vertices.size());
  std::vector<char> on_old_boundary(edited.triangles.size(), 0);
  std::vector<int> old_face_triangle(4 * old.tets.size(), -1);
  for (std::size_t t = 0; t < old.tets.size(); ++t)
    for (int i = 0; i < 4; ++i) {
      if (old.neighbours[t][i] >= 0) continue;
      Tri f;
      if (!map_face(tet_face(old.tets[t], i), f)) {
        for (int w : f)
          if (w >= 0) changed[w] = 1;
        continue;
      }
      int& match = old_face_triangle[4 * t + i];
      if (new_faces.for_each_with(face_key(f), [&](int g) {
            on_old_boundary[g] = 1;
            match = match == -1 ? g : -2;
          }) == 0)
        for (int w : f) changed[w] = 1;
    }
  for (std::size_t g = 0; g < edited.triangles.size(); ++g)
    if (!on_old_boundary[g])
      for (int w : edited.triangles[g]) changed[w] = 1;
  LocalRetetInfo local;
  for (char c : changed) local.changed_vertices += c;
  // Grow by surface rings: an edited triangle may lean over tets of its neighbours.
  for (int ring = 0; ring < rings; ++ring) {
    std::vector<char> grown = changed;
    for (const Tri& t : edited.triangles)
      if (changed[t[0]] || changed[t[1]] || changed[t[2]])
        grown[t[0]] = grown[t[1]] = grown[t[2]] = 1;
    changed = std::move(grown);
  }
  // The cavity: old tets on a removed or changed vertex.
  std::vector<char> in_cavity(old.tets.size(), 0);
  for (std::size_t t = 0; t < old.tets.size(); ++t)
    for (int v : old.tets[t]) {
      const int w = vertex_map[v];
      if (w < 0 || changed[w]) in_cavity[t] = 1;
    }
  for (char c : in_cavity) local.cavity_tets += c;
  if (local.cavity_tets > max_cavity_share * static_cast<double>(old.tets.size()))
    return Status::Internal("local tetrahedralization: the edits reach " +
                            std::to_string(local.cavity_tets) + " of " +
                            std::to_string(old.tets.size()) + " tets");
  // Its boundary: the faces of the kept tets towards it, oriented out of it
  // (as the removed tet sees them), and the edited triangles no kept tet has.
  TetMesh out;
  out.vertices = edited.vertices;
  out.input_vertices = nv;
  std::vector<int> kept_id(old.tets.size(), -1);  // old tet → its index in `out`
  for (std::size_t t = 0; t < old.tets.size(); ++t)
    if (!in_cavity[t]) kept_id[t] = static_cast<int>(out.tets.size()), out.tets.emplace_back();
  out.neighbours.assign(out.tets.size(), {-1, -1, -1, -1});
  std::vector<char> kept_face(edited.triangles.size(), 0);  // a kept tet's face
  std::vector<Wall> walls;
  for (std::size_t t = 0; t < old.tets.size(); ++t) {
    Tet q;
    for (int k = 0; k < 4; ++k) q[k] = vertex_map[old.tets[t][k]];
    for (int i = 0; i < 4; ++i) {
      const int n = old.neighbours[t][i];
      if (in_cavity[t]) {
        Tri f;
        if (n >= 0 && !in_cavity[n] && map_face(tet_face(old.tets[t], i), f)) {
          int back = 0;
          while (back < 4 && old.neighbours[n][back] != static_cast<int>(t)) ++back;
          if (back == 4) return Status::Internal("local tetrahedralization: old links disagree");
          walls.push_back({face_key(f), kept_id[n], back, f});
        }
      } else if (n < 0) {
        const int g = old_face_triangle[4 * t + i];
        if (g >= 0)
          kept_face[g] = 1;
        else if (new_faces.for_each_with(face_key(tet_face(q, i)),
                                         [&](int h) { kept_face[h] = 1; }) == 0)
          return Status::Internal("local tetrahedralization: a kept tet's surface face is gone");
      } else if (!in_cavity[n]) {
        out.neighbours[kept_id[t]][i] = kept_id[n];
      }
    }
    if (!in_cavity[t]) out.tets[kept_id[t]] = q;
  }
  for (std::size_t g = 0; g < edited.triangles.size(); ++g)
    if (!kept_face[g]) {
      const Tri& t = edited.triangles[g];
      walls.push_back({face_key(t), -1, -1, t});
    }
  const std::size_t first_new = out.tets.size();
  // Tetrahedralize the cavity (all its pieces in one TetGen run).
  SurfaceMesh cavity;
  std::vector<int> local_index(static_cast<std::size_t>(nv), -1), global;
  for (const Wall& wall : walls) {
    Tri f = wall.triangle;
    for (int& w : f) {
      if (local_index[w] < 0) {
        local_index[w] = static_cast<int>(global.size());
        global.push_back(w);
        cavity.vertices.push_back(edited.vertices[w]);
      }
      w = local_index[w];
    }
    cavity.triangles.push_back(f);
  }
  if (!walls.empty()) {
    Result<TetMesh> filled = constrained_delaunay(cavity, delaunay);
    if (!filled.ok()) {
      if (info) info->timed_out = tetgen_timed_out(filled.status());
      return Status::Internal("local tetrahedralization: " + filled.status().message());
    }
    if (filled->steiner_points() != 0)
      return Status::Internal("local tetrahedralization: the cavity needs Steiner points");
    for (Tet q : filled->tets) {
      for (int& v : q) v = global[v];
      out.tets.push_back(q);
    }
    local.new_tets = static_cast<int>(filled->tets.size());
  }
  // The checks that make the result a tetrahedralization of `edited`.
  out.neighbours.resize(out.tets.size(), {-1, -1, -1, -1});
  if (!link_cavity(out, first_new, std::move(walls)))
    return Status::Internal("local tetrahedralization: the cavity's tets do not fit its walls");
  std::size_t boundary = 0;
  double volume6 = 0;
  for (std::size_t t = 0; t < out.tets.size(); ++t) {
    const Tet& q = out.tets[t];
    const double o =
        orient3d(out.vertices[q[0]], out.vertices[q[1]], out.vertices[q[2]], out.vertices[q[3]]);
    if (!(o > 0)) return Status::Internal("local tetrahedralization: a tet is not positive");
    volume6 += o;
    // A kept tet's open faces are its surface faces, found above.
    for (int i = 0; i < 4; ++i)
      if (out.neighbours[t][i] < 0) {
        if (t >= first_new && !new_faces.contains(face_key(tet_face(q, i))))
          return Status::Internal("local tetrahedralization: a boundary face is no triangle");
        ++boundary;
      }
  }
  if (boundary != edited.triangles.size())
    return Status::Internal("local tetrahedralization: the boundary is not the surface");
  const double expected = enclosed_volume6(edited);
  if (!(std::fabs(volume6 - expected) <= 1e-9 * std::fabs(expected)))
    return Status::Internal("local tetrahedralization: the tets do not fill the surface once");
  if (info) *info = local;
  return out;
}

}  // namespace

Result<TetMesh> retetrahedralize_locally(const TetMesh& old, const SurfaceMesh& edited,
                                         const std::vector<int>& vertex_map,
                                         const DelaunayOptions& delaunay,
                                         const LocalRetetOptions& options, LocalRetetInfo* info) {
  LocalRetetInfo local;
  Result<TetMesh> out = Status::Internal("local tetrahedralization: no attempt");
  int attempts = 0;
  for (int rings = options.rings; rings <= options.rings + options.extra_rings; ++rings) {
    out = retetrahedralize_with_rings(old, edited, vertex_map, delaunay, rings,
                                      options.max_cavity_share, &local);
    ++attempts;
    // A larger cavity would be stuck as long.
    if (out.ok() || local.timed_out) break;
  }
  local.attempts = attempts;
  if (info) *info = local;
  return out;
}

}  // namespace hexsort
