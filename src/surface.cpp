// Stage 2: validation of the input surface. Combinatorial checks and orientation
// live here; the exact self-intersection test is in surface_cgal.cpp.
#include "surface.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <numbers>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "geometry.h"
#include "text.h"
#include "union_find.h"
#include "weld.h"

namespace hexsort {
namespace {

// Shortest text that reads back as the same double ("nan", "inf" included).
std::string num(double x) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, res.ptr);
}

// Built by appending: GCC 12 warns falsely (-Wrestrict) on "literal" + string&&.
// Coordinates as given are written exactly (`num`); computed ones are rounded.
std::string point_text(const Vec3& p, std::string (*text)(double) = num) {
  std::string s = "(";
  s += text(p[0]);
  s += ", ";
  s += text(p[1]);
  s += ", ";
  s += text(p[2]);
  s += ")";
  return s;
}

std::string edge_text(int u, int w) {
  std::string s = "(";
  s += std::to_string(u);
  s += ", ";
  s += std::to_string(w);
  s += ")";
  return s;
}

// An edge by its vertex numbers (after merging) and where it is: an STL has no
// vertex numbers, so a user finds it in a viewer by its coordinates.
std::string edge_text(const SurfaceMesh& mesh, int u, int w) {
  std::string s = edge_text(u, w);
  s += " from ";
  s += point_text(mesh.vertices[static_cast<std::size_t>(u)]);
  s += " to ";
  s += point_text(mesh.vertices[static_cast<std::size_t>(w)]);
  return s;
}

// "at about (x, y, z)", a triangle's centroid rounded: for finding it.
std::string triangle_where(const SurfaceMesh& mesh, std::size_t t) {
  Vec3 c{0, 0, 0};
  for (int v : mesh.triangles[t]) c = add(c, mesh.vertices[static_cast<std::size_t>(v)]);
  return "at about " + point_text(scale(c, 1.0 / 3.0), [](double x) { return g_text(x); });
}

// sub, scale, dot, cross and edge_key are geometry.h's.
double det(const Vec3& a, const Vec3& b, const Vec3& c) { return dot(a, cross(b, c)); }

struct TriKeyHash {
  std::size_t operator()(const Tri& t) const {
    std::uint64_t h = 0x9e3779b97f4a7c15ULL;
    for (int v : t) {
      h ^= static_cast<std::uint32_t>(v);
      h *= 0xff51afd7ed558ccdULL;
      h ^= h >> 32;
    }
    return static_cast<std::size_t>(h);
  }
};

// One undirected edge and the triangles using it, in order of first use.
struct Edge {
  int u = 0, w = 0;      // endpoints as first traversed: u -> w in triangle t0
  int t0 = -1, t1 = -1;  // first two triangles using the edge
  int count = 0;
  bool same_direction = false;  // t1 traverses it u -> w as well
};

// How many holes the open edges (used by one triangle) outline: their
// connected groups, joined at shared vertices.
std::string holes_text(const std::vector<Edge>& edges, std::size_t nv) {
  UnionFind at(nv);
  std::vector<char> on_boundary(nv, 0);
  for (const Edge& e : edges) {
    if (e.count != 1) continue;
    at.unite(e.u, e.w);
    on_boundary[static_cast<std::size_t>(e.u)] = on_boundary[static_cast<std::size_t>(e.w)] = 1;
  }
  int holes = 0;
  for (std::size_t v = 0; v < nv; ++v)
    holes += on_boundary[v] && at.find(static_cast<int>(v)) == static_cast<int>(v);
  return "around " + std::to_string(holes) + (holes == 1 ? " hole" : " holes");
}

// For an open surface whose open edges are a crack (every vertex of one
// within a ten-thousandth of the part of another or of an open edge, the way
// exporters that tessellate each face alone leave shared edges): the weld that
// closes it, checked by welding. Empty for holes.
std::string crack_hint(const SurfaceMesh& mesh, const Vec3& lo, const Vec3& hi) {
  const Vec3 size = sub(hi, lo);
  const double diagonal = std::sqrt(dot(size, size));
  const std::optional<double> gap = crack_width(mesh, 1e-4 * diagonal);
  if (!gap) return "";
  // A vertex exactly on an edge still needs a weld above the rounding of
  // its distance.
  const double width = std::max(*gap, 1e-12 * diagonal);
  // Rounded up to two digits, so that the value shown closes it too.
  const double unit = std::pow(10.0, std::floor(std::log10(width)) - 1);
  const std::string tolerance = g_text((std::floor(width / unit) + 1) * unit, 2);
  WeldInfo welded;
  weld_open_edges(mesh, std::stod(tolerance), &welded);
  if (welded.open_edges_after != 0) return "";
  const bool t_junctions = welded.split_edges > 0;
  return "; every vertex of an open edge is within " + g_text(width, 2) +
         (t_junctions ? " of another or of an open edge" : " of another") +
         ": a crack between separately exported faces" +
         (t_junctions ? " that divide their shared edges differently" : "") +
         ", which welding them closes (--weld " + tolerance + ")";
}

// Generalised winding number of a closed shell around p: the sum of signed solid
// angles (Van Oosterom-Strackee) over 4 pi. It is +-1 inside and 0 outside for any
// point off the surface, with no ray to align with an edge or vertex.
double winding_number(const SurfaceMesh& mesh, const std::vector<int>& tris, const Vec3& p) {
  double total = 0.0;
  for (int t : tris) {
    const Tri& tri = mesh.triangles[static_cast<std::size_t>(t)];
    const Vec3 a = sub(mesh.vertices[static_cast<std::size_t>(tri[0])], p);
    const Vec3 b = sub(mesh.vertices[static_cast<std::size_t>(tri[1])], p);
    const Vec3 c = sub(mesh.vertices[static_cast<std::size_t>(tri[2])], p);
    const double la = std::sqrt(dot(a, a));
    const double lb = std::sqrt(dot(b, b));
    const double lc = std::sqrt(dot(c, c));
    const double numer = det(a, b, c);
    const double denom = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la;
    total += 2.0 * std::atan2(numer, denom);
  }
  return total / (4.0 * std::numbers::pi);
}

struct Shell {
  std::vector<int> triangles;
  Vec3 lo{}, hi{};
  double volume = 0.0;
  int depth = 0;
};

Result<SurfaceMesh> validate(SurfaceMesh mesh, const ValidateOptions& options,
                             ValidateInfo* info) {
  const std::size_t nt = mesh.triangles.size();
  const std::size_t nv = mesh.vertices.size();

  // 1. Something to validate.
  if (nt == 0) return Status::BadInput("surface has no triangles");

  // 2. Finite coordinates, and indices the reader should already have checked.
  for (std::size_t v = 0; v < nv; ++v) {
    const Vec3& p = mesh.vertices[v];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
      return Status::BadInput("vertex " + std::to_string(v) + " has a non-finite coordinate " +
                              point_text(p));
    }
  }
  // Magnitudes the exact predicates (here and in TetGen) evaluate without overflow
  // or underflow: their determinants raise coordinate differences to the fifth
  // power. Parts of 1e9 or 1e-9 are far inside; beyond, lengths like 1e200 would
  // overflow and read as degenerate triangles.
  Vec3 lo{0, 0, 0}, hi{0, 0, 0};  // the bounding box
  {
    constexpr double kMaxCoordinate = 1e60;
    constexpr double kMinExtent = 1e-60;
    for (std::size_t v = 0; v < nv; ++v) {
      const Vec3& p = mesh.vertices[v];
      for (std::size_t d = 0; d < 3; ++d) {
        if (std::abs(p[d]) > kMaxCoordinate) {
          return Status::BadInput("vertex " + std::to_string(v) + " at " + point_text(p) +
                                  " is beyond 1e60 from the origin, outside the range hexsort computes in "
                                  "(rescale the part)");
        }
        lo[d] = v == 0 ? p[d] : std::min(lo[d], p[d]);
        hi[d] = v == 0 ? p[d] : std::max(hi[d], p[d]);
      }
    }
    const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
    if (extent > 0.0 && extent < kMinExtent) {
      return Status::BadInput("the part is " + num(extent) +
                              " across, below 1e-60, outside the range hexsort computes in (rescale the part)");
    }
  }
  if (nv > static_cast<std::size_t>(INT32_MAX) || nt > static_cast<std::size_t>(INT32_MAX / 3)) {
    return Status::Internal("surface is larger than 32-bit indices can address");
  }
  for (std::size_t t = 0; t < nt; ++t) {
    for (int v : mesh.triangles[t]) {
      if (v < 0 || static_cast<std::size_t>(v) >= nv) {
        return Status::Internal("triangle " + std::to_string(t) + " references vertex " +
                                std::to_string(v) + " but the surface has " +
                                std::to_string(nv) + " vertices");
      }
    }
  }
  const auto V = [&](int v) -> const Vec3& { return mesh.vertices[static_cast<std::size_t>(v)]; };

  // 3. Degenerate triangles. A part far from the origin for its size may have
  // lost them to 32-bit coordinates (binary STL, most PLY files): 2^-23 of the
  // distance apart, they run together when that is a thousandth of the part.
  const auto far_out = [&]() -> std::string {
    const double distance = std::max({std::abs(lo[0]), std::abs(hi[0]), std::abs(lo[1]),
                                      std::abs(hi[1]), std::abs(lo[2]), std::abs(hi[2])});
    const Vec3 size = sub(hi, lo);
    const double diagonal = std::sqrt(dot(size, size));
    const double spacing = std::ldexp(distance, -23);
    if (!(spacing > 1e-3 * diagonal)) return "";
    return (diagonal > 0 ? "; the part is " + g_text(diagonal, 3) + " across but "
                         : std::string("; all its vertices are one point ")) +
           g_text(distance, 3) +
           " from the origin, where 32-bit coordinates (binary STL, most PLY files) are " +
           g_text(spacing, 3) + " apart: export it nearer the origin or with 64-bit coordinates";
  };
  for (std::size_t t = 0; t < nt; ++t) {
    const Tri& tri = mesh.triangles[t];
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0]) {
      const int rep = tri[0] == tri[1] || tri[0] == tri[2] ? tri[0] : tri[1];
      return Status::BadInput("triangle " + std::to_string(t) + " " + triangle_where(mesh, t) +
                              " is degenerate (repeated vertex " + std::to_string(rep) + ")" +
                              far_out());
    }
    if (zero_area(V(tri[0]), V(tri[1]), V(tri[2]))) {
      return Status::BadInput("triangle " + std::to_string(t) + " " + triangle_where(mesh, t) +
                              " is degenerate (zero area)" + far_out());
    }
  }

  // 4. Duplicates, in either orientation: the first triangle repeating an earlier one.
  {
    std::unordered_map<Tri, int, TriKeyHash> seen;
    seen.reserve(nt);
    for (std::size_t t = 0; t < nt; ++t) {
      Tri key = mesh.triangles[t];
      std::sort(key.begin(), key.end());
      const auto [it, inserted] = seen.emplace(key, static_cast<int>(t));
      if (!inserted) {
        return Status::BadInput("triangles " + std::to_string(it->second) + " and " +
                                std::to_string(t) + " " + triangle_where(mesh, t) +
                                " are duplicates");
      }
    }
  }

  // 5. Every undirected edge used by exactly two triangles.
  std::vector<Edge> edges;
  edges.reserve(nt * 3 / 2 + 1);
  std::vector<int> tri_edge(nt * 3);  // edge of side i, from corner i to corner i+1
  {
    std::unordered_map<std::uint64_t, int> index;
    index.reserve(nt * 3 / 2 + 1);
    for (std::size_t t = 0; t < nt; ++t) {
      const Tri& tri = mesh.triangles[t];
      for (int i = 0; i < 3; ++i) {
        const int u = tri[static_cast<std::size_t>(i)];
        const int w = tri[static_cast<std::size_t>((i + 1) % 3)];
        const auto [it, inserted] = index.emplace(edge_key(u, w), static_cast<int>(edges.size()));
        if (inserted) {
          Edge e;
          e.u = u;
          e.w = w;
          e.t0 = static_cast<int>(t);
          edges.push_back(e);
        }
        Edge& e = edges[static_cast<std::size_t>(it->second)];
        if (e.count == 1) {
          e.t1 = static_cast<int>(t);
          e.same_direction = e.u == u;
        }
        ++e.count;
        tri_edge[t * 3 + static_cast<std::size_t>(i)] = it->second;
      }
    }
  }
  {
    const Edge* first_open = nullptr;
    std::size_t open = 0;
    for (const Edge& e : edges) {
      if (e.count == 1) {
        if (!first_open) first_open = &e;
        ++open;
      }
    }
    if (first_open) {
      const Edge& e = *first_open;
      return Status::BadInput(
          "open surface: edge " + edge_text(mesh, std::min(e.u, e.w), std::max(e.u, e.w)) +
          " belongs to only triangle " + std::to_string(e.t0) + " (" + std::to_string(open) +
          " boundary edges in all, " + holes_text(edges, nv) + ")" + crack_hint(mesh, lo, hi));
    }
    for (std::size_t id = 0; id < edges.size(); ++id) {
      const Edge& e = edges[id];
      if (e.count <= 2) continue;
      std::string list;
      int listed = 0;
      for (std::size_t k = 0; k < tri_edge.size(); ++k) {
        if (tri_edge[k] != static_cast<int>(id)) continue;
        if (listed == 8) {
          list += ", ...";
          break;
        }
        list += (listed ? ", " : "") + std::to_string(k / 3);
        ++listed;
      }
      return Status::BadInput(
          "non-manifold edge " + edge_text(mesh, std::min(e.u, e.w), std::max(e.u, e.w)) +
          " shared by " + std::to_string(e.count) + " triangles (" + list + ")");
    }
  }

  // 6. Every vertex a single fan. Corners (triangle, vertex) are joined across each
  // edge at both endpoints; a vertex with several groups of corners is pinched.
  {
    const auto corner = [&](int t, int v) {
      const Tri& tri = mesh.triangles[static_cast<std::size_t>(t)];
      const int i = tri[0] == v ? 0 : (tri[1] == v ? 1 : 2);
      return t * 3 + i;
    };
    UnionFind corners(nt * 3);
    for (const Edge& e : edges) {
      corners.unite(corner(e.t0, e.u), corner(e.t1, e.u));
      corners.unite(corner(e.t0, e.w), corner(e.t1, e.w));
    }
    std::vector<int> fans(nv, 0);
    for (std::size_t c = 0; c < nt * 3; ++c) {
      if (corners.find(static_cast<int>(c)) == static_cast<int>(c)) {
        ++fans[static_cast<std::size_t>(mesh.triangles[c / 3][c % 3])];
      }
    }
    for (std::size_t v = 0; v < nv; ++v) {
      if (fans[v] > 1) {
        return Status::BadInput("non-manifold vertex " + std::to_string(v) + " at " +
                                point_text(mesh.vertices[v]) + ": its triangles form " +
                                std::to_string(fans[v]) + " separate fans");
      }
    }
  }

  // 7. Orientation: consistent across every edge, then each shell by nesting.
  std::vector<Shell> shells;
  std::vector<int> shell_of(nt, -1);  // per triangle
  {
    UnionFind comp(nt);
    for (const Edge& e : edges) comp.unite(e.t0, e.t1);
    for (std::size_t t = 0; t < nt; ++t) {
      const auto root = static_cast<std::size_t>(comp.find(static_cast<int>(t)));
      // Roots are the smallest member, so the root's shell is already known.
      if (shell_of[root] < 0) {
        shell_of[root] = static_cast<int>(shells.size());
        shells.emplace_back();
      }
      shell_of[t] = shell_of[root];
      shells[static_cast<std::size_t>(shell_of[t])].triangles.push_back(static_cast<int>(t));
    }
  }
  // Triangles that cross an edge the way their neighbour does (exporters that
  // orient each CAD face by its own parameters) are turned to agree with the
  // rest of their shell: walking the shell from its first triangle decides
  // each one's side, and the smaller side is turned. Only a one-sided surface
  // has no such sides.
  int turned = 0;
  if (std::any_of(edges.begin(), edges.end(), [](const Edge& e) { return e.same_direction; })) {
    std::vector<signed char> side(nt, -1);
    std::vector<int> walk;
    for (std::size_t s = 0; s < shells.size(); ++s) {
      const std::vector<int>& members = shells[s].triangles;
      side[static_cast<std::size_t>(members[0])] = 0;
      walk.assign(1, members[0]);
      while (!walk.empty()) {
        const int t = walk.back();
        walk.pop_back();
        for (int i = 0; i < 3; ++i) {
          const Edge& e =
              edges[static_cast<std::size_t>(tri_edge[static_cast<std::size_t>(t) * 3 + i])];
          const int other = e.t0 == t ? e.t1 : e.t0;
          const auto want = static_cast<signed char>(side[static_cast<std::size_t>(t)] ^
                                                     (e.same_direction ? 1 : 0));
          signed char& has = side[static_cast<std::size_t>(other)];
          if (has < 0) {
            has = want;
            walk.push_back(other);
          } else if (has != want) {
            return Status::BadInput(
                "shell " + std::to_string(s) + " (from triangle " + std::to_string(members[0]) +
                ") is one-sided (not orientable): triangles " + std::to_string(t) + " and " +
                std::to_string(other) + " cannot both face out across edge " +
                edge_text(mesh, e.u, e.w));
          }
        }
      }
      const auto other_side =
          static_cast<std::size_t>(std::count_if(members.begin(), members.end(), [&](int t) {
            return side[static_cast<std::size_t>(t)] == 1;
          }));
      const signed char turn = 2 * other_side > members.size() ? 0 : 1;  // the smaller side
      for (int t : members) {
        if (side[static_cast<std::size_t>(t)] != turn) continue;
        Tri& tri = mesh.triangles[static_cast<std::size_t>(t)];
        std::swap(tri[1], tri[2]);
        ++turned;
      }
    }
  }
  for (std::size_t s = 0; s < shells.size(); ++s) {
    Shell& shell = shells[s];
    // Volume relative to the mean corner: the terms stay as small as the shell,
    // wherever it sits in space.
    Vec3 centre{0.0, 0.0, 0.0};
    shell.lo = shell.hi = V(mesh.triangles[static_cast<std::size_t>(shell.triangles[0])][0]);
    for (int t : shell.triangles) {
      for (int v : mesh.triangles[static_cast<std::size_t>(t)]) {
        const Vec3& p = V(v);
        for (std::size_t d = 0; d < 3; ++d) {
          centre[d] += p[d];
          shell.lo[d] = std::min(shell.lo[d], p[d]);
          shell.hi[d] = std::max(shell.hi[d], p[d]);
        }
      }
    }
    centre = scale(centre, 1.0 / (3.0 * static_cast<double>(shell.triangles.size())));
    double six_volume = 0.0;
    double magnitude = 0.0;
    for (int t : shell.triangles) {
      const Tri& tri = mesh.triangles[static_cast<std::size_t>(t)];
      const double d = det(sub(V(tri[0]), centre), sub(V(tri[1]), centre), sub(V(tri[2]), centre));
      six_volume += d;
      magnitude += std::abs(d);
    }
    // A closed shell whose signed volume is lost in cancellation has no inside
    // to face; its orientation cannot be decided (it is flat or folded).
    if (!(std::abs(six_volume) > 1e-12 * magnitude)) {
      return Status::BadInput("shell " + std::to_string(s) + " (from triangle " +
                              std::to_string(shell.triangles[0]) +
                              ") encloses no volume, so its orientation is undefined");
    }
    shell.volume = six_volume / 6.0;
  }
  // Nesting depth: how many other shells enclose a vertex of this one. Shells are
  // vertex-disjoint (a shared vertex fails check 6), and once step 8 has passed they
  // do not cross, so one vertex stands for the whole shell.
  // Only shells whose box holds that vertex can enclose it; finding those pairs
  // by box intersection keeps thousands of separate shells from costing
  // shells^2 comparisons.
  if (shells.size() > 1) {
    std::vector<Vec3> probes;
    std::vector<std::pair<Vec3, Vec3>> boxes;
    probes.reserve(shells.size());
    boxes.reserve(shells.size());
    for (const Shell& a : shells) {
      probes.push_back(V(mesh.triangles[static_cast<std::size_t>(a.triangles[0])][0]));
      boxes.emplace_back(a.lo, a.hi);
    }
    for (const auto& [a, b] : points_in_boxes(probes, boxes)) {
      if (a == b) continue;
      const Shell& outer = shells[static_cast<std::size_t>(b)];
      if (std::abs(winding_number(mesh, outer.triangles, probes[static_cast<std::size_t>(a)])) > 0.5)
        ++shells[static_cast<std::size_t>(a)].depth;
    }
  }
  int reversed = 0;
  int cavities = 0;
  double volume = 0.0;
  for (const Shell& shell : shells) {
    const bool cavity = shell.depth % 2 == 1;
    cavities += cavity ? 1 : 0;
    if ((shell.volume > 0.0) == cavity) {
      ++reversed;
      for (int t : shell.triangles) {
        Tri& tri = mesh.triangles[static_cast<std::size_t>(t)];
        std::swap(tri[1], tri[2]);
      }
    }
    volume += cavity ? -std::abs(shell.volume) : std::abs(shell.volume);
  }

  // 8. No two triangles crossing or overlapping beyond their shared edge or vertex.
  if (options.check_self_intersections) {
    int a = -1;
    int b = -1;
    if (find_self_intersection(mesh, &a, &b)) {
      const int sa = shell_of[static_cast<std::size_t>(a)];
      const int sb = shell_of[static_cast<std::size_t>(b)];
      // Assemblies exported as one file are the usual cause of two shells meeting.
      const std::string shells_text =
          sa == sb ? ""
                   : "; they are on different shells (" + std::to_string(sa) + " and " +
                         std::to_string(sb) +
                         "): two bodies touch or overlap, unite them into one closed surface";
      return Status::BadInput(
          "self-intersecting surface: triangles " + std::to_string(a) + " and " +
          std::to_string(b) + " intersect at about " +
          point_text(self_intersection_point(mesh, a, b), [](double x) { return g_text(x); }) +
          shells_text);
    }
  }

  if (info) {
    info->reoriented = reversed > 0;
    info->shells = static_cast<int>(shells.size());
    info->volume = volume;
    info->cavities = cavities;
    info->reversed_shells = reversed;
    info->turned_triangles = turned;
  }
  return mesh;
}

}  // namespace

// A triangle is degenerate (zero_area, surface.h) when its height over the longest edge is below
// 1e-14 of that edge: scale-free, far above the rounding noise of the cross product (a few ulps of
// the squared edge), so exactly collinear corners are always caught and the exact predicates
// downstream never see a flat triangle.
bool zero_area(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 e0 = sub(b, a);
  const Vec3 e1 = sub(c, b);
  const Vec3 e2 = sub(a, c);
  const double l2 = std::max({dot(e0, e0), dot(e1, e1), dot(e2, e2)});
  if (!(l2 > 0.0)) return true;  // all three corners coincide
  // Normalise first so that neither 1e-9 nor 1e9 parts under- or overflow.
  const double inv = 1.0 / std::sqrt(l2);
  const Vec3 n = cross(scale(e0, inv), scale(e2, inv));
  constexpr double kRelativeHeight = 1e-14;
  return dot(n, n) < kRelativeHeight * kRelativeHeight;
}

Result<SurfaceMesh> validate_surface(SurfaceMesh mesh, const ValidateOptions& options,
                                     ValidateInfo* info) {
  // Nothing may escape the public API: allocation failures (or anything CGAL
  // might throw) become an internal error.
  try {
    return validate(std::move(mesh), options, info);
  } catch (const std::exception& e) {
    return Status::Internal(std::string("surface validation failed: ") + e.what());
  } catch (...) {
    return Status::Internal("surface validation failed with an unknown error");
  }
}

void append_surface(SurfaceMesh& to, const SurfaceMesh& part) {
  const int offset = static_cast<int>(to.vertices.size());
  to.vertices.insert(to.vertices.end(), part.vertices.begin(), part.vertices.end());
  to.triangles.reserve(to.triangles.size() + part.triangles.size());
  for (Tri t : part.triangles)
    to.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
}

SurfaceMesh remove_unused_vertices(SurfaceMesh mesh, int* removed) {
  std::vector<int> index(mesh.vertices.size(), -1);
  for (const Tri& t : mesh.triangles)
    for (int v : t)
      if (v >= 0 && static_cast<std::size_t>(v) < index.size()) index[v] = 0;
  int next = 0;
  std::vector<Vec3> kept;
  kept.reserve(mesh.vertices.size());
  for (std::size_t v = 0; v < index.size(); ++v)
    if (index[v] == 0) {
      index[v] = next++;
      kept.push_back(mesh.vertices[v]);
    }
  if (removed) *removed = static_cast<int>(mesh.vertices.size() - kept.size());
  if (kept.size() == mesh.vertices.size()) return mesh;
  for (Tri& t : mesh.triangles)
    for (int& v : t)
      if (v >= 0 && static_cast<std::size_t>(v) < index.size()) v = index[v];
  mesh.vertices = std::move(kept);
  return mesh;
}

}  // namespace hexsort
