// Step 3 of the abstraction: shrink-free HC smoothing of the sheets, their free
// boundaries and the prism centre lines (paper §5.8; Vollmer, Mencl, Müller 1999).
#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>

#include "abstraction.h"
#include "abstraction_detail.h"

namespace hexsort {

namespace {

// Each vertex's smoothing neighbours (empty: fixed), as a compressed table.
struct Neighbours {
  std::vector<int> start, list;
  int size(int v) const { return start[v + 1] - start[v]; }
};

Neighbours smoothing_neighbours(const Abstraction& a, int reach) {
  const std::size_t nv = a.vertices.size();
  // Edges with their triangle counts (all sheets together).
  std::vector<std::uint64_t> edges;
  edges.reserve(a.triangles.size() * 3);
  for (const Tri& t : a.triangles)
    for (int k = 0; k < 3; ++k) edges.push_back(edge_key(t[k], t[(k + 1) % 3]));
  std::sort(edges.begin(), edges.end());
  std::vector<std::vector<int>> all(nv), curve(nv), boundary(nv);
  std::vector<char> on_nonmanifold(nv, 0);
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    const int count = static_cast<int>(j - i);
    const int u = edge_key_first(edges[i]), v = edge_key_second(edges[i]);
    all[u].push_back(v);
    all[v].push_back(u);
    const bool centre_u = a.kind[u] != AbstractionVertexKind::kRungMidpoint;
    const bool centre_v = a.kind[v] != AbstractionVertexKind::kRungMidpoint;
    if (centre_u && centre_v) {
      curve[u].push_back(v);
      curve[v].push_back(u);
    } else {
      if (count == 1) {
        boundary[u].push_back(v);
        boundary[v].push_back(u);
      }
      if (count > 2) on_nonmanifold[u] = on_nonmanifold[v] = 1;
    }
    i = j;
  }
  // What each vertex is: 0 fixed, 1 inside a sheet, 2 on a centre line, 3 on a free boundary.
  std::vector<char> role(nv, 0);
  for (std::size_t v = 0; v < nv; ++v) {
    switch (a.kind[v]) {
      case AbstractionVertexKind::kTetCentre:
        break;  // centre-line branch points stay put
      case AbstractionVertexKind::kSectionCentre:
        if (curve[v].size() == 2) role[v] = 2;
        break;
      case AbstractionVertexKind::kRungMidpoint:
        if (on_nonmanifold[v]) break;
        if (boundary[v].empty())
          role[v] = 1;
        else if (boundary[v].size() == 2)
          role[v] = 3;
        break;
    }
  }
  Neighbours n;
  n.start.assign(nv + 1, 0);
  std::vector<int> stencil;
  for (std::size_t v = 0; v < nv; ++v) {
    stencil.clear();
    if (role[v] == 1) stencil = all[v];
    if (role[v] >= 2) {
      // Along the curve, up to `reach` steps each way, stopping at (and
      // including) a vertex that does not move along this curve.
      const auto& links = role[v] == 2 ? curve : boundary;
      for (int first : links[v]) {
        int prev = static_cast<int>(v), cur = first;
        for (int step = 0; step < reach; ++step) {
          stencil.push_back(cur);
          if (role[cur] != role[v] || links[cur].size() != 2 || cur == static_cast<int>(v)) break;
          int next = links[cur][0] == prev ? links[cur][1] : links[cur][0];
          prev = cur;
          cur = next;
        }
      }
    }
    n.list.insert(n.list.end(), stencil.begin(), stencil.end());
    n.start[v + 1] = static_cast<int>(n.list.size());
  }
  return n;
}

// For every centre-line vertex and tet centre: its rung neighbours, grouped by sheet.
struct SheetLinks {
  std::vector<int> vertex;  // the vertices that get projected
  std::vector<int> start;   // per projected vertex: its groups in [start[i], start[i+1])
  std::vector<int> group_start, members;  // per group: its rung vertices
  std::vector<double> limit;              // per projected vertex: largest move from the original
};

SheetLinks sheet_links(const Abstraction& a) {
  const std::size_t nv = a.vertices.size();
  std::vector<std::vector<std::pair<int, int>>> links(nv);  // (sheet, rung neighbour)
  std::vector<double> length(nv, 0.0);
  std::vector<int> degree(nv, 0);
  for (std::size_t f = 0; f < a.triangles.size(); ++f) {
    const Tri& t = a.triangles[f];
    for (int k = 0; k < 3; ++k) {
      const int c = t[k];
      for (int j = 1; j < 3; ++j) {
        const int m = t[(k + j) % 3];
        length[c] += abstraction_detail::norm(sub(a.vertices[m], a.vertices[c]));
        degree[c]++;
        if (a.kind[c] != AbstractionVertexKind::kRungMidpoint &&
            a.kind[m] == AbstractionVertexKind::kRungMidpoint)
          links[c].push_back({a.sheet[f], m});
      }
    }
  }
  SheetLinks out;
  out.group_start.push_back(0);
  for (std::size_t c = 0; c < nv; ++c) {
    auto& l = links[c];
    if (l.empty()) continue;
    std::sort(l.begin(), l.end());
    l.erase(std::unique(l.begin(), l.end()), l.end());
    out.vertex.push_back(static_cast<int>(c));
    out.start.push_back(static_cast<int>(out.group_start.size()) - 1);
    out.limit.push_back(0.5 * length[c] / std::max(1, degree[c]));
    for (std::size_t i = 0; i < l.size(); ++i) {
      out.members.push_back(l[i].second);
      if (i + 1 == l.size() || l[i + 1].first != l[i].first)
        out.group_start.push_back(static_cast<int>(out.members.size()));
    }
  }
  out.start.push_back(static_cast<int>(out.group_start.size()) - 1);
  return out;
}

// Moves every centre-line vertex and tet centre that one sheet only reaches
// towards that sheet's tangent plane through the vertex's rung neighbours, with
// their mean rung_normal (least squares with the vertex itself at weight
// kStay). The move is averaged along the centre line over the vertex's curve
// stencil, so the zig-zag of the rung neighbours does not come back, and never
// takes a vertex further than half an edge from its original position. Where
// the centroids all lean to one side of the sheet (a rail running off the
// mid-plane, as on a side face meshed in rows) this brings the sheet's edge
// back into the sheet. Where several sheets meet, the curve smoothing alone
// decides: the intersection of their extrapolated planes is too sensitive to
// their noise.
void project_on_sheets(Abstraction& a, const SheetLinks& links, const Neighbours& nb,
                       const std::vector<Vec3>& original, std::vector<Vec3>& delta,
                       std::vector<char>& has) {
  constexpr double kStay = 0.1;
  for (std::size_t i = 0; i < links.vertex.size(); ++i) {
    const int c = links.vertex[i];
    const Vec3 y = a.vertices[c];
    Eigen::Matrix3d m = kStay * Eigen::Matrix3d::Identity();
    Eigen::Vector3d rhs = kStay * Eigen::Vector3d(y[0], y[1], y[2]);
    int planes = 0;
    for (int g = links.start[i]; g < links.start[i + 1]; ++g) {
      Vec3 p{0, 0, 0}, n{0, 0, 0};
      const int count = links.group_start[g + 1] - links.group_start[g];
      for (int k = links.group_start[g]; k < links.group_start[g + 1]; ++k) {
        p = add(p, a.vertices[links.members[k]]);
        n = add(n, a.rung_normal[links.members[k]]);
      }
      const double len = abstraction_detail::norm(n);
      if (len == 0 || count == 0) continue;
      p = scale(p, 1.0 / count);
      n = scale(n, 1.0 / len);
      Eigen::Vector3d ne(n[0], n[1], n[2]);
      m += ne * ne.transpose();
      rhs += ne * dot(n, p);
      ++planes;
    }
    has[c] = 0;
    // Where several sheets meet, the intersection of their extrapolated planes
    // is too sensitive to their noise: leave such vertices to the curve smoothing.
    if (planes != 1) continue;
    Eigen::Vector3d x = m.ldlt().solve(rhs);
    const Vec3 d{x[0] - y[0], x[1] - y[1], x[2] - y[2]};
    if (!std::isfinite(d[0]) || !std::isfinite(d[1]) || !std::isfinite(d[2])) continue;
    delta[c] = d;
    has[c] = 1;
  }
  std::vector<Vec3> moved(links.vertex.size());
  for (std::size_t i = 0; i < links.vertex.size(); ++i) {
    const int c = links.vertex[i];
    if (!has[c]) continue;
    Vec3 sum = delta[c];
    int count = 1;
    if (a.kind[c] == AbstractionVertexKind::kSectionCentre)
      for (int k = nb.start[c]; k < nb.start[c + 1]; ++k)
        if (has[nb.list[k]]) {
          sum = add(sum, delta[nb.list[k]]);
          ++count;
        }
    Vec3 to = add(a.vertices[c], scale(sum, 1.0 / count));
    const Vec3 d = sub(to, original[c]);
    const double dist = abstraction_detail::norm(d);
    if (dist > links.limit[i]) to = add(original[c], scale(d, links.limit[i] / dist));
    moved[i] = to;
  }
  for (std::size_t i = 0; i < links.vertex.size(); ++i)
    if (has[links.vertex[i]]) a.vertices[links.vertex[i]] = moved[i];
}

// The two triangles of each edge of one sheet that has only two.
std::vector<std::array<int, 2>> sheet_edge_pairs(const Abstraction& a) {
  const std::vector<abstraction_detail::Incidence> inc = abstraction_detail::incidences(a);
  std::vector<std::array<int, 2>> pairs;
  for (std::size_t i = 0; i < inc.size();) {
    std::size_t j = i;
    while (j < inc.size() && inc[j].edge == inc[i].edge && inc[j].sheet == inc[i].sheet) ++j;
    if (j - i == 2) pairs.push_back({inc[i].triangle, inc[i + 1].triangle});
    i = j;
  }
  return pairs;
}

// Whether t is too flat for its normal to tell a fold: its area a
// millionth of its longest edge's square, or less.
bool too_flat(const std::vector<Vec3>& p, const Tri& t) {
  double longest = 0;
  for (int k = 0; k < 3; ++k) {
    const Vec3 e = sub(p[t[(k + 1) % 3]], p[t[k]]);
    longest = std::max(longest, dot(e, e));
  }
  return abstraction_detail::norm(doubled_area_vector(p, t)) <= 1e-6 * longest;
}

bool folded(const std::vector<Vec3>& p, const Tri& s, const Tri& t) {
  const Vec3 m = doubled_area_vector(p, s), n = doubled_area_vector(p, t);
  const double lm = abstraction_detail::norm(m), ln = abstraction_detail::norm(n);
  if (lm == 0 || ln == 0) return false;
  return dot(m, n) < std::cos(abstraction_detail::kFoldDegrees * M_PI / 180.0) * lm * ln;
}

// Where the smoothing folded the sheet over (a sharp bend whose narrow
// triangles it pulled across each other) and `original` was neither folded
// nor too flat to tell, the vertices of both triangles take back half of
// their smoothing move, again and again (at most 6 times, then all of it),
// until no such fold is left: the smoothing adds no fold-over to a sheet that
// had a shape there, and keeps what of its move it can. (Where the unsmoothed
// sheet is flat, the smoothing gives it its only shape, folded or not.)
void undo_new_folds(Abstraction& a, const std::vector<Vec3>& original) {
  std::vector<std::array<int, 2>> pairs = sheet_edge_pairs(a);
  std::erase_if(pairs, [&](const std::array<int, 2>& pair) {
    const Tri &s = a.triangles[pair[0]], &t = a.triangles[pair[1]];
    return too_flat(original, s) || too_flat(original, t) || folded(original, s, t);
  });
  const std::vector<Vec3> smoothed = a.vertices;
  std::vector<double> share(a.vertices.size(), 1.0);  // of the smoothing move kept
  for (bool again = true; again;) {
    again = false;
    std::vector<int> fold_vertices;
    for (const auto& [f, g] : pairs) {
      const Tri &s = a.triangles[f], &t = a.triangles[g];
      if (!folded(a.vertices, s, t)) continue;
      fold_vertices.insert(fold_vertices.end(), s.begin(), s.end());
      fold_vertices.insert(fold_vertices.end(), t.begin(), t.end());
    }
    std::sort(fold_vertices.begin(), fold_vertices.end());
    fold_vertices.erase(std::unique(fold_vertices.begin(), fold_vertices.end()),
                        fold_vertices.end());
    for (int v : fold_vertices) {
      if (share[v] == 0) continue;
      share[v] = share[v] > 1.0 / 64 ? share[v] / 2 : 0.0;
      a.vertices[v] = add(original[v], scale(sub(smoothed[v], original[v]), share[v]));
      again = true;
    }
  }
}

}  // namespace

Abstraction smooth_abstraction(Abstraction a, const SmoothOptions& options) {
  const std::size_t nv = a.vertices.size();
  const Neighbours nb = smoothing_neighbours(a, std::max(1, options.curve_reach));
  const std::vector<Vec3> original = a.vertices;
  const SheetLinks links = sheet_links(a);
  std::vector<Vec3> q(nv), b(nv), delta(nv);
  std::vector<char> has(nv, 0);
  std::vector<Vec3>& p = a.vertices;
  const double alpha = options.alpha, beta = options.beta;
  for (int it = 0; it < options.iterations; ++it) {
    q = p;
    for (std::size_t v = 0; v < nv; ++v) {
      const int k = nb.size(static_cast<int>(v));
      if (k == 0) {
        b[v] = {0, 0, 0};
        continue;
      }
      Vec3 sum{0, 0, 0};
      for (int i = nb.start[v]; i < nb.start[v + 1]; ++i) sum = add(sum, q[nb.list[i]]);
      p[v] = scale(sum, 1.0 / k);
      b[v] = sub(p[v], add(scale(original[v], alpha), scale(q[v], 1.0 - alpha)));
    }
    for (std::size_t v = 0; v < nv; ++v) {
      const int k = nb.size(static_cast<int>(v));
      if (k == 0) continue;
      Vec3 sum{0, 0, 0};
      for (int i = nb.start[v]; i < nb.start[v + 1]; ++i) sum = add(sum, b[nb.list[i]]);
      p[v] = sub(p[v], add(scale(b[v], beta), scale(sum, (1.0 - beta) / k)));
    }
    if (options.project_centre_lines) project_on_sheets(a, links, nb, original, delta, has);
  }
  undo_new_folds(a, original);
  return a;
}

}  // namespace hexsort
