#include "surface_edit.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "geometry.h"
#include "resize.h"

namespace hexsort {
namespace {

Vec3 normal(const Vec3& a, const Vec3& b, const Vec3& c) {
  return cross(sub(b, a), sub(c, a));
}

double norm(const Vec3& v) {
  return std::sqrt(dot(v, v));
}

// Distance from p to triangle (a, b, c).
double point_triangle_distance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return norm(ap);
  const Vec3 bp = sub(p, b);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return norm(bp);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return norm(sub(p, add(a, scale(ab, d1 / (d1 - d3)))));
  const Vec3 cp = sub(p, c);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return norm(cp);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return norm(sub(p, add(a, scale(ac, d2 / (d2 - d6)))));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
    return norm(sub(p, add(b, scale(sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6))))));
  const double den = 1.0 / (va + vb + vc);
  return norm(sub(p, add(a, add(scale(ab, vb * den), scale(ac, vc * den)))));
}

// A triangle is too thin when its height is below 1e-3 of its longest edge.
bool too_thin(const Vec3& a, const Vec3& b, const Vec3& c) {
  double l =
      std::max({dot(sub(b, a), sub(b, a)), dot(sub(c, b), sub(c, b)), dot(sub(a, c), sub(a, c))});
  double area2 = norm(normal(a, b, c));
  return area2 <= 1e-3 * l;  // 2·area / longest² = height / longest
}

Vec3 midpoint(const Vec3& a, const Vec3& b) {
  return scale(add(a, b), 0.5);
}
Vec3 centroid(const Vec3& a, const Vec3& b, const Vec3& c) {
  return scale(add(add(a, b), c), 1.0 / 3.0);
}

}  // namespace

double normal_turn_degrees(const Vec3& n0, const Vec3& n1) {
  double d = norm(n0) * norm(n1);
  if (d <= 0) return 180.0;
  return std::acos(std::clamp(dot(n0, n1) / d, -1.0, 1.0)) * 180.0 / M_PI;
}

void FanPool::build(const std::vector<Tri>& triangles, std::size_t num_vertices) {
  lists_.assign(num_vertices, {});
  for (const Tri& t : triangles)
    for (int v : t) ++lists_[v].room;
  // Two spare places each: most edits then grow a list in place.
  int start = 0;
  for (List& l : lists_) {
    l.start = start;
    l.room += 2;
    start += l.room;
  }
  pool_.assign(static_cast<std::size_t>(start), -1);
  for (std::size_t f = 0; f < triangles.size(); ++f)
    for (int v : triangles[f]) {
      List& l = lists_[v];
      pool_[l.start + l.size++] = static_cast<int>(f);
    }
}

void FanPool::push_back(int v, int f) {
  List& l = lists_[v];
  if (l.size == l.room) {
    const int start = static_cast<int>(pool_.size()), room = std::max(4, 2 * l.room);
    pool_.resize(pool_.size() + static_cast<std::size_t>(room), -1);
    std::copy_n(pool_.begin() + l.start, l.size, pool_.begin() + start);
    l.start = start;
    l.room = room;
  }
  pool_[l.start + l.size++] = f;
}

void FanPool::remove(int v, int f) {
  List& l = lists_[v];
  const auto begin = pool_.begin() + l.start;
  l.size = static_cast<int>(std::remove(begin, begin + l.size, f) - begin);
}

int FanPool::add_vertex() {
  lists_.push_back({static_cast<int>(pool_.size()), 0, 0});
  return static_cast<int>(lists_.size()) - 1;
}

void FanPool::assign(int v, std::initializer_list<int> fs) {
  clear(v);
  for (int f : fs) push_back(v, f);
}

SurfaceEditor::SurfaceEditor(const SurfaceMesh& mesh, std::unordered_set<std::uint64_t> features,
                             const EditOptions& options)
    : mesh_(mesh),
      features_(std::move(features)),
      options_(options),
      input_vertices_(static_cast<int>(mesh.vertices.size())) {
  const std::size_t nv = mesh_.vertices.size();
  fans_.build(mesh_.triangles, nv);
  alive_.assign(mesh_.triangles.size(), 1);
  removed_.assign(nv, 0);
  locked_.assign(nv, 0);
  feature_count_.assign(nv, 0);
  for (std::uint64_t k : features_) {
    const int a = edge_key_first(k), b = edge_key_second(k);
    if (a < 0 || b < 0 || static_cast<std::size_t>(std::max(a, b)) >= nv)
      throw std::logic_error("feature edge (" + std::to_string(a) + ", " + std::to_string(b) +
                             ") names no vertex of a surface of " + std::to_string(nv));
    ++feature_count_[a];
    ++feature_count_[b];
  }
}

std::unordered_set<std::uint64_t> renumbered_edge_keys(
    const std::unordered_set<std::uint64_t>& keys, const std::vector<int>& map) {
  std::unordered_set<std::uint64_t> renumbered;
  renumbered.reserve(keys.size());
  for (std::uint64_t k : keys) {
    const int a = map[edge_key_first(k)], b = map[edge_key_second(k)];
    if (a >= 0 && b >= 0) renumbered.insert(edge_key(a, b));
  }
  return renumbered;
}

bool SurfaceEditor::is_feature(int a, int b) const {
  return features_.count(edge_key(a, b)) > 0;
}

bool SurfaceEditor::near_input(std::initializer_list<Vec3> points) const {
  if (!options_.input) return true;
  for (const Vec3& p : points)
    if ((*options_.input)(p) > options_.input_limit) return false;
  return true;
}
int SurfaceEditor::feature_degree(int v) const {
  return feature_count_[v];
}

std::vector<int> SurfaceEditor::ring(int v) const {
  std::vector<int> r;
  for (int f : fans_[v])
    for (int u : mesh_.triangles[f])
      if (u != v) r.push_back(u);
  std::sort(r.begin(), r.end());
  r.erase(std::unique(r.begin(), r.end()), r.end());
  return r;
}

int SurfaceEditor::opposite(int a, int b) const {
  for (int f : fans_[a]) {
    const Tri& t = mesh_.triangles[f];
    for (int k = 0; k < 3; ++k)
      if (t[k] == a && t[(k + 1) % 3] == b) return t[(k + 2) % 3];
  }
  return -1;
}

bool SurfaceEditor::edge_triangles(int a, int b, int& fab, int& fba, int& c, int& d) const {
  fab = fba = c = d = -1;
  const int n = fans_.size();
  if (a < 0 || b < 0 || a >= n || b >= n) return false;  // not vertices: no edge
  for (int f : fans_[a]) {
    const Tri& t = mesh_.triangles[f];
    for (int k = 0; k < 3; ++k) {
      if (t[k] == a && t[(k + 1) % 3] == b) fab = f, c = t[(k + 2) % 3];
      if (t[k] == b && t[(k + 1) % 3] == a) fba = f, d = t[(k + 2) % 3];
    }
  }
  return fab >= 0 && fba >= 0;
}

bool SurfaceEditor::flip(int a, int b) {
  if (!vertex(a) || !vertex(b) || locked_[a] || locked_[b] || is_feature(a, b)) return false;
  int fab, fba, c, d;
  if (!edge_triangles(a, b, fab, fba, c, d) || c == d) return false;
  for (int u : ring(c))
    if (u == d) return false;  // (c, d) already an edge
  const Vec3 &pa = mesh_.vertices[a], &pb = mesh_.vertices[b], &pc = mesh_.vertices[c],
             &pd = mesh_.vertices[d];
  Vec3 n_old = add(normal(pa, pb, pc), normal(pb, pa, pd));
  Vec3 n1 = normal(pa, pd, pc), n2 = normal(pd, pb, pc);
  if (too_thin(pa, pd, pc) || too_thin(pd, pb, pc)) return false;
  if (normal_turn_degrees(n_old, n1) > options_.max_normal_turn_degrees ||
      normal_turn_degrees(n_old, n2) > options_.max_normal_turn_degrees)
    return false;
  // The surface moves by about the gap between the old and the new diagonal.
  const Vec3 mid_ab = scale(add(pa, pb), 0.5), mid_cd = scale(add(pc, pd), 0.5);
  double gap = std::max(std::min(point_triangle_distance(mid_ab, pa, pd, pc),
                                 point_triangle_distance(mid_ab, pd, pb, pc)),
                        std::min(point_triangle_distance(mid_cd, pa, pb, pc),
                                 point_triangle_distance(mid_cd, pb, pa, pd)));
  // Rounding of an in-plane flip is not a move: allow 1e-9 of the edge length.
  if (gap > options_.tolerance + 1e-9 * std::sqrt(dot(sub(pb, pa), sub(pb, pa)))) return false;
  if (!near_input({centroid(pa, pd, pc), centroid(pd, pb, pc), mid_cd})) return false;
  mesh_.triangles[fab] = {a, d, c};
  mesh_.triangles[fba] = {d, b, c};
  fans_.remove(a, fba);
  fans_.remove(b, fab);
  fans_.push_back(c, fba);
  fans_.push_back(d, fab);
  for (int v : {a, b, c, d}) locked_[v] = 1;
  ++edits_;
  return true;
}

bool SurfaceEditor::collapse(int from, int to) {
  if (from == to || !vertex(from) || !vertex(to)) return false;
  if (locked_[from] || locked_[to]) return refuse("locked");
  // Features: a corner never moves; a feature vertex moves only along its line.
  int fd = feature_degree(from);
  if (fd > 2 || (fd == 1)) return refuse("corner");
  if (fd == 2 && !is_feature(from, to)) return refuse("off_feature_line");
  // The edge must exist, with exactly two triangles, and the link condition hold.
  std::vector<int> shared;
  for (int f : fans_[from]) {
    const Tri& t = mesh_.triangles[f];
    if (t[0] == to || t[1] == to || t[2] == to) shared.push_back(f);
  }
  if (shared.size() != 2) return refuse("link_condition");
  std::vector<int> rf = ring(from), rt = ring(to), common;
  std::set_intersection(rf.begin(), rf.end(), rt.begin(), rt.end(), std::back_inserter(common));
  if (common.size() != 2) return refuse("link_condition");
  if (rf.size() <= 3 && rt.size() <= 3)
    return refuse("link_condition");  // would collapse a tetrahedron
  // New triangles: from's other triangles with `to` in its place.
  const Vec3& p_from = mesh_.vertices[from];
  const Vec3 edge = sub(mesh_.vertices[to], p_from);
  const double allowed = options_.tolerance + 1e-9 * std::sqrt(dot(edge, edge));
  for (int f : fans_[from]) {
    if (f == shared[0] || f == shared[1]) continue;
    Tri t = mesh_.triangles[f];
    const Vec3 n_old = normal(mesh_.vertices[t[0]], mesh_.vertices[t[1]], mesh_.vertices[t[2]]);
    for (int& v : t)
      if (v == from) v = to;
    const Vec3 &a = mesh_.vertices[t[0]], &b = mesh_.vertices[t[1]], &c = mesh_.vertices[t[2]];
    if (too_thin(a, b, c)) return refuse("thin_triangle");
    if (normal_turn_degrees(n_old, normal(a, b, c)) > options_.max_normal_turn_degrees)
      return refuse("normal_turn");
    if (point_triangle_distance(p_from, a, b, c) > allowed) {
      // The removed vertex must stay close to at least the surface that replaces it.
      bool near = false;
      for (int g : fans_[from]) {
        if (g == shared[0] || g == shared[1]) continue;
        Tri s = mesh_.triangles[g];
        for (int& v : s)
          if (v == from) v = to;
        near |= point_triangle_distance(p_from, mesh_.vertices[s[0]], mesh_.vertices[s[1]],
                                        mesh_.vertices[s[2]]) <= allowed;
      }
      if (!near) return refuse("distance");
    }
  }
  // A feature edge other than (from, to) must not fold onto another one.
  for (int u : rf)
    if (u != to && is_feature(from, u) && is_feature(to, u)) return refuse("feature_fold");
  if (options_.input) {
    const Vec3& p_to = mesh_.vertices[to];
    for (int f : fans_[from]) {
      if (f == shared[0] || f == shared[1]) continue;
      Tri t = mesh_.triangles[f];
      for (int& v : t)
        if (v == from) v = to;
      if (!near_input({centroid(mesh_.vertices[t[0]], mesh_.vertices[t[1]], mesh_.vertices[t[2]])}))
        return refuse("input_distance");
    }
    // The new edges join `to` to from's ring; those to the two common
    // neighbours exist already.
    for (int u : rf)
      if (u != to && u != common[0] && u != common[1] &&
          !near_input({midpoint(p_to, mesh_.vertices[u])}))
        return refuse("input_distance");
  }
  // Apply.
  for (int f : shared) {
    alive_[f] = 0;
    for (int v : mesh_.triangles[f]) fans_.remove(v, f);
  }
  // By index: growing to's list may move the pool under from's.
  for (std::size_t i = 0; i < fans_[from].size(); ++i) {
    const int f = fans_[from][i];
    for (int& v : mesh_.triangles[f])
      if (v == from) v = to;
    fans_.push_back(to, f);
  }
  // Feature edges at `from` move to `to`.
  for (int u : rf) {
    if (!is_feature(from, u)) continue;
    features_.erase(edge_key(from, u));
    --feature_count_[u];
    --feature_count_[from];
    if (u != to && features_.insert(edge_key(to, u)).second) {
      ++feature_count_[u];
      ++feature_count_[to];
    } else if (u == to) {
      // the collapsed edge itself disappears
    }
  }
  fans_.clear(from);
  removed_[from] = 1;
  // The fans stay exact; the lock keeps one batch's edits from stacking on
  // each other (each is planned on the surface as it was).
  locked_[from] = locked_[to] = 1;
  for (int u : rf) locked_[u] = 1;
  ++edits_;
  return true;
}

bool SurfaceEditor::split(int a, int b) {
  if (!vertex(a) || !vertex(b) || locked_[a] || locked_[b]) return false;
  int fab, fba, c, d;
  if (!edge_triangles(a, b, fab, fba, c, d)) return false;
  const Vec3 pm = midpoint(mesh_.vertices[a], mesh_.vertices[b]);
  if (options_.input) {
    const Vec3 &pa = mesh_.vertices[a], &pb = mesh_.vertices[b], &pc = mesh_.vertices[c],
               &pd = mesh_.vertices[d];
    if (!near_input({pm, midpoint(pa, pm), midpoint(pm, pb), midpoint(pm, pc), midpoint(pm, pd),
                     centroid(pa, pm, pc), centroid(pm, pb, pc), centroid(pb, pm, pd),
                     centroid(pm, pa, pd)}))
      return false;
  }
  const int m = static_cast<int>(mesh_.vertices.size());
  mesh_.vertices.push_back(pm);
  fans_.add_vertex();
  removed_.push_back(0);
  locked_.push_back(0);
  feature_count_.push_back(0);
  // (a, b, c) → (a, m, c) + (m, b, c); (b, a, d) → (b, m, d) + (m, a, d).
  mesh_.triangles[fab] = {a, m, c};
  mesh_.triangles[fba] = {b, m, d};
  const int g1 = static_cast<int>(mesh_.triangles.size());
  mesh_.triangles.push_back({m, b, c});
  mesh_.triangles.push_back({m, a, d});
  alive_.push_back(1);
  alive_.push_back(1);
  fans_.remove(b, fab);
  fans_.remove(a, fba);
  fans_.assign(m, {fab, fba, g1, g1 + 1});
  fans_.push_back(b, g1);
  fans_.push_back(c, g1);
  fans_.push_back(a, g1 + 1);
  fans_.push_back(d, g1 + 1);
  if (is_feature(a, b)) {
    features_.erase(edge_key(a, b));
    features_.insert(edge_key(a, m));
    features_.insert(edge_key(m, b));
    feature_count_[m] = 2;
  }
  for (int v : {a, b, c, d, m}) locked_[v] = 1;
  ++edits_;
  return true;
}

int SurfaceEditor::refine(std::vector<int>& region, double max_length, int passes) {
  int splits = 0;
  for (int pass = 0; pass < passes; ++pass) {
    std::sort(region.begin(), region.end());
    region.erase(std::unique(region.begin(), region.end()), region.end());
    std::vector<std::pair<double, std::pair<int, int>>> edges;
    for (int v : region)
      for (int w : ring(v))
        if (v < w && std::binary_search(region.begin(), region.end(), w)) {
          Vec3 d = sub(mesh_.vertices[v], mesh_.vertices[w]);
          double l = std::sqrt(dot(d, d));
          if (l > max_length) edges.push_back({-l, {v, w}});
        }
    if (edges.empty()) break;
    std::sort(edges.begin(), edges.end());
    std::vector<int> added;
    for (const auto& [neg, ab] : edges) {
      auto [a, b] = ab;
      if (locked_[a] || locked_[b]) continue;
      int fab, fba, c, d;
      if (!edge_triangles(a, b, fab, fba, c, d)) continue;  // split earlier in this pass
      if (!split(a, b)) continue;
      ++splits;
      const int m = static_cast<int>(mesh_.vertices.size()) - 1;
      added.push_back(m);
      for (int v : {a, b, c, d, m}) locked_[v] = 0;
    }
    region.insert(region.end(), added.begin(), added.end());
  }
  return splits;
}

SurfaceMesh SurfaceEditor::result(std::unordered_set<std::uint64_t>* features,
                                  std::vector<int>* vertex_map) const {
  SurfaceMesh out;
  std::vector<int> index(mesh_.vertices.size(), -1);
  for (std::size_t v = 0; v < mesh_.vertices.size(); ++v)
    if (!removed_[v] && !fans_[v].empty()) {
      index[v] = static_cast<int>(out.vertices.size());
      out.vertices.push_back(mesh_.vertices[v]);
    }
  for (std::size_t f = 0; f < mesh_.triangles.size(); ++f) {
    if (!alive_[f]) continue;
    const Tri& t = mesh_.triangles[f];
    out.triangles.push_back({index[t[0]], index[t[1]], index[t[2]]});
  }
  if (features) *features = renumbered_edge_keys(features_, index);
  if (vertex_map) vertex_map->assign(index.begin(), index.begin() + input_vertices_);
  return out;
}

int flip_to_surface_delaunay(SurfaceMesh& mesh, std::unordered_set<std::uint64_t>& features,
                             const EditOptions& options, int max_passes) {
  auto angle_at = [&](int apex, int a, int b) {
    Vec3 u = sub(mesh.vertices[a], mesh.vertices[apex]),
         v = sub(mesh.vertices[b], mesh.vertices[apex]);
    double d = norm(u) * norm(v);
    return d > 0 ? std::acos(std::clamp(dot(u, v) / d, -1.0, 1.0)) : M_PI;
  };
  int total = 0;
  for (int pass = 0; pass < max_passes; ++pass) {
    SurfaceEditor editor(mesh, features, options);
    for (const Tri& t : mesh.triangles)
      for (int k = 0; k < 3; ++k) {
        int a = t[k], b = t[(k + 1) % 3], c = t[(k + 2) % 3];
        if (a > b || editor.locked(a) || editor.locked(b)) continue;  // each edge once
        // The apex across the edge: the third vertex of triangle (b, a, ·).
        int d = editor.opposite(b, a);
        if (d < 0 || angle_at(c, a, b) + angle_at(d, a, b) <= M_PI * (1 + 1e-9)) continue;
        editor.flip(a, b);
      }
    if (editor.edits() == 0) break;
    total += editor.edits();
    mesh = editor.result(&features);
  }
  return total;
}

}  // namespace hexsort
