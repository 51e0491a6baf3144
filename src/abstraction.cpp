// Stage 7: the 2D abstraction — orientation, thickness, the driver, figures and writers.
#include "abstraction.h"
#include "union_find.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <numeric>
#include <ostream>

#include "abstraction_detail.h"
#include "io.h"

namespace hexsort {

using abstraction_detail::Incidence;
using abstraction_detail::incidences;
using abstraction_detail::kFoldDegrees;
using abstraction_detail::norm;

const char* abstraction_vertex_kind_name(AbstractionVertexKind kind) {
  switch (kind) {
    case AbstractionVertexKind::kRungMidpoint:
      return "rung_midpoint";
    case AbstractionVertexKind::kSectionCentre:
      return "section_centre";
    case AbstractionVertexKind::kTetCentre:
      break;
  }
  return "tet_centre";
}

namespace {

// Does triangle t run from u to v?
bool runs(const Tri& t, int u, int v) {
  for (int k = 0; k < 3; ++k)
    if (t[k] == u && t[(k + 1) % 3] == v) return true;
  return false;
}

Vec3 triangle_normal(const Abstraction& a, const Tri& t) {
  return doubled_area_vector(a.vertices, t);
}

}  // namespace

int orient_sheets(Abstraction& a) {
  const std::size_t nf = a.triangles.size();
  std::vector<Incidence> inc = incidences(a);
  // Neighbours across edges two triangles of one sheet share: CSR by triangle.
  std::vector<std::array<int, 3>> across(nf, {-1, -1, -1});
  for (std::size_t i = 0; i < inc.size();) {
    std::size_t j = i;
    while (j < inc.size() && inc[j].edge == inc[i].edge && inc[j].sheet == inc[i].sheet) ++j;
    if (j - i == 2) {
      int f = inc[i].triangle, g = inc[i + 1].triangle;
      auto put = [&](int x, int y) {
        for (int& slot : across[x])
          if (slot < 0) {
            slot = y;
            return;
          }
      };
      put(f, g);
      put(g, f);
    }
    i = j;
  }
  std::vector<char> visited(nf, 0);
  std::vector<int> component;
  int conflicts = 0;
  for (std::size_t seed = 0; seed < nf; ++seed) {
    if (visited[seed]) continue;
    component.assign(1, static_cast<int>(seed));
    visited[seed] = 1;
    for (std::size_t q = 0; q < component.size(); ++q) {
      const int f = component[q];
      for (int g : across[f]) {
        if (g < 0) continue;
        // The shared edge as f runs it.
        const Tri& tf = a.triangles[f];
        int u = -1, v = -1;
        for (int k = 0; k < 3; ++k) {
          int x = tf[k], y = tf[(k + 1) % 3];
          const Tri& tg = a.triangles[g];
          if (std::find(tg.begin(), tg.end(), x) != tg.end() &&
              std::find(tg.begin(), tg.end(), y) != tg.end()) {
            u = x;
            v = y;
          }
        }
        if (u < 0) continue;
        const bool same = runs(a.triangles[g], u, v);
        if (!visited[g]) {
          if (same) std::swap(a.triangles[g][1], a.triangles[g][2]);
          visited[g] = 1;
          component.push_back(g);
        } else if (same && f < g) {
          ++conflicts;
        }
      }
    }
    // Source-to-target vote over the component.
    double vote = 0.0;
    for (int f : component) {
      const Tri& t = a.triangles[f];
      Vec3 dir{0, 0, 0};
      for (int v : t) {
        const Vec3& r = a.rung_vector[v];
        const double len = norm(r);
        if (len > 0) dir = add(dir, scale(r, 1.0 / len));
      }
      vote += dot(triangle_normal(a, t), dir);
    }
    if (vote < 0)
      for (int f : component) std::swap(a.triangles[f][1], a.triangles[f][2]);
  }
  return conflicts;
}

void compute_thickness(Abstraction& a) {
  const std::size_t nv = a.vertices.size();
  std::vector<Vec3> pure(nv, Vec3{0, 0, 0});
  for (const Tri& t : a.triangles) {
    const Vec3 n = triangle_normal(a, t);
    bool rung_only = true;
    for (int v : t) rung_only &= a.kind[v] == AbstractionVertexKind::kRungMidpoint;
    if (rung_only)
      for (int v : t) pure[v] = add(pure[v], n);
  }
  std::vector<char> known(nv, 0);
  for (std::size_t v = 0; v < nv; ++v) {
    a.thickness[v] = 0.0;
    if (a.kind[v] != AbstractionVertexKind::kRungMidpoint) continue;
    // Across the wall; else across the sheet's mid-mesh triangles; else from the neighbours.
    const Vec3& n = norm(a.rung_normal[v]) > 0 ? a.rung_normal[v] : pure[v];
    const double len = norm(n);
    if (len == 0) continue;
    a.thickness[v] = std::fabs(dot(a.rung_vector[v], n)) / len;
    known[v] = 1;
  }
  // The others: breadth-first layers, each vertex the mean of its neighbours
  // known before its layer.
  std::vector<std::vector<int>> adj(nv);
  for (const Tri& t : a.triangles)
    for (int k = 0; k < 3; ++k) {
      adj[t[k]].push_back(t[(k + 1) % 3]);
      adj[t[(k + 1) % 3]].push_back(t[k]);
    }
  std::vector<int> frontier;
  for (std::size_t v = 0; v < nv; ++v)
    if (known[v]) frontier.push_back(static_cast<int>(v));
  while (!frontier.empty()) {
    std::vector<int> layer;
    for (int u : frontier)
      for (int v : adj[u])
        if (!known[v]) layer.push_back(v);
    std::sort(layer.begin(), layer.end());
    layer.erase(std::unique(layer.begin(), layer.end()), layer.end());
    std::vector<double> value(layer.size(), 0.0);
    for (std::size_t i = 0; i < layer.size(); ++i) {
      auto& l = adj[layer[i]];
      std::sort(l.begin(), l.end());
      l.erase(std::unique(l.begin(), l.end()), l.end());
      double sum = 0;
      int count = 0;
      for (int u : l)
        if (known[u]) {
          sum += a.thickness[u];
          ++count;
        }
      value[i] = count > 0 ? sum / count : 0.0;
    }
    for (std::size_t i = 0; i < layer.size(); ++i) {
      a.thickness[layer[i]] = value[i];
      known[layer[i]] = 1;
    }
    frontier = std::move(layer);
  }
}

Result<AbstractionStages> build_abstraction(const Analysis& analysis,
                                            const AbstractionOptions& options) {
  if (analysis.sorting.extrusion_pairs.empty())
    return Status::BadInput(
        analysis.input_path +
        ": the sorting found no extrusion pair, so there is nothing to abstract");
  AbstractionStages out;
  auto clock = [] { return std::chrono::steady_clock::now(); };
  auto seconds = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
  auto t0 = clock();
  out.midmeshes = build_midmeshes(analysis);
  auto t1 = clock();
  if (out.midmeshes.triangles.empty())
    return Status::BadInput(analysis.input_path +
                            ": no 33- or 44-tet joins the two patches of any extrusion pair");
  out.raw = extend_midmeshes(analysis, out.midmeshes);
  auto t2 = clock();
  out.smoothed = smooth_abstraction(out.raw, options.smooth);
  auto t3 = clock();
  compute_thickness(out.smoothed);
  auto t4 = clock();
  compute_thickness(out.raw);
  compute_thickness(out.midmeshes);
  out.timings = {{"midmesh", seconds(t0, t1)},
                 {"extension", seconds(t1, t2)},
                 {"smoothing", seconds(t2, t3)},
                 {"thickness", seconds(t3, t4)}};
  return out;
}

AbstractionStats abstraction_stats(const Abstraction& a) {
  AbstractionStats st;
  const std::size_t nv = a.vertices.size(), nf = a.triangles.size();
  st.vertices = static_cast<int>(nv);
  st.triangles = static_cast<int>(nf);
  for (auto k : a.kind) st.kinds[static_cast<int>(k)]++;
  {
    std::vector<int> tets(a.triangle_tet);
    std::sort(tets.begin(), tets.end());
    st.tets = static_cast<int>(std::unique(tets.begin(), tets.end()) - tets.begin());
  }
  // Bounding box, areas, zero-area triangles.
  Vec3 lo{0, 0, 0}, hi{0, 0, 0};
  for (std::size_t v = 0; v < nv; ++v)
    for (int i = 0; i < 3; ++i) {
      lo[i] = v == 0 ? a.vertices[v][i] : std::min(lo[i], a.vertices[v][i]);
      hi[i] = v == 0 ? a.vertices[v][i] : std::max(hi[i], a.vertices[v][i]);
    }
  const double diag2 = dot(sub(hi, lo), sub(hi, lo));
  std::vector<Vec3> unit(nf);
  std::map<int, AbstractionStats::Sheet> sheets;
  std::map<int, std::vector<int>> sheet_triangles;
  for (std::size_t f = 0; f < nf; ++f) {
    const Vec3 n = triangle_normal(a, a.triangles[f]);
    const double len = norm(n);
    unit[f] = len > 0 ? scale(n, 1.0 / len) : Vec3{0, 0, 0};
    const double area = 0.5 * len;
    if (area <= 1e-12 * diag2) st.zero_area_triangles++;
    st.area += area;
    auto& s = sheets[a.sheet[f]];
    s.id = a.sheet[f];
    s.triangles++;
    s.area += area;
    sheet_triangles[a.sheet[f]].push_back(static_cast<int>(f));
  }
  // Duplicate positions.
  std::vector<int> order(nv);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int x, int y) {
    return a.vertices[x] != a.vertices[y] ? a.vertices[x] < a.vertices[y] : x < y;
  });
  for (std::size_t i = 1; i < nv; ++i)
    st.duplicate_vertices += a.vertices[order[i]] == a.vertices[order[i - 1]];
  // Edges over all sheets, and per sheet.
  std::vector<Incidence> inc = incidences(a);
  const double fold_cos = std::cos(kFoldDegrees * M_PI / 180.0);
  double min_cos = 1.0;
  std::map<int, std::vector<std::uint64_t>> sheet_boundary;
  std::map<int, int> sheet_edges;
  for (std::size_t i = 0; i < inc.size();) {
    std::size_t j = i;
    while (j < inc.size() && inc[j].edge == inc[i].edge) ++j;
    const std::size_t n = j - i;
    if (n == 1) st.boundary_edges++;
    if (n > 2) {
      st.nonmanifold_edges++;
      int u = edge_key_first(inc[i].edge), v = edge_key_second(inc[i].edge);
      if (a.kind[u] == AbstractionVertexKind::kRungMidpoint ||
          a.kind[v] == AbstractionVertexKind::kRungMidpoint)
        st.nonmanifold_off_centre_line++;
    }
    for (std::size_t k = i; k < j;) {  // per sheet
      std::size_t l = k;
      while (l < j && inc[l].sheet == inc[k].sheet) ++l;
      sheet_edges[inc[k].sheet]++;
      if (l - k == 1) sheet_boundary[inc[k].sheet].push_back(inc[k].edge);
      if (l - k == 2) {
        int f = inc[k].triangle, g = inc[k + 1].triangle;
        double c = dot(unit[f], unit[g]);
        min_cos = std::min(min_cos, c);
        if (c < fold_cos) st.fold_overs++;
        int u = edge_key_first(inc[k].edge), v = edge_key_second(inc[k].edge);
        if (runs(a.triangles[f], u, v) == runs(a.triangles[g], u, v)) st.orientation_conflicts++;
      }
      k = l;
    }
    i = j;
  }
  st.max_normal_angle_degrees = std::acos(std::clamp(min_cos, -1.0, 1.0)) * 180.0 / M_PI;
  // Per sheet: vertices, components (through shared vertices), boundary loops
  // (components of its boundary edges), Euler characteristic, genus.
  UnionFind uf(nv);
  for (auto& [id, s] : sheets) {
    std::vector<int> vs;
    for (int f : sheet_triangles[id])
      for (int v : a.triangles[f]) vs.push_back(v);
    std::sort(vs.begin(), vs.end());
    vs.erase(std::unique(vs.begin(), vs.end()), vs.end());
    s.vertices = static_cast<int>(vs.size());
    for (int v : vs) uf.parent[v] = v;
    for (int f : sheet_triangles[id]) {
      uf.unite(a.triangles[f][0], a.triangles[f][1]);
      uf.unite(a.triangles[f][0], a.triangles[f][2]);
    }
    for (int v : vs) s.components += uf.find(v) == v;
    const auto& be = sheet_boundary[id];
    s.boundary_edges = static_cast<int>(be.size());
    std::vector<int> bv;
    for (std::uint64_t e : be) {
      bv.push_back(edge_key_first(e));
      bv.push_back(edge_key_second(e));
    }
    std::sort(bv.begin(), bv.end());
    bv.erase(std::unique(bv.begin(), bv.end()), bv.end());
    for (int v : bv) uf.parent[v] = v;
    for (std::uint64_t e : be) uf.unite(edge_key_first(e), edge_key_second(e));
    for (int v : bv) s.boundary_loops += uf.find(v) == v;
    s.euler = s.vertices - sheet_edges[id] + s.triangles;
    s.genus = (2 * s.components - s.euler - s.boundary_loops) / 2;
    st.per_sheet.push_back(s);
  }
  st.sheets = static_cast<int>(st.per_sheet.size());
  if (nv > 0) {
    st.thickness_min = std::numeric_limits<double>::infinity();
    st.thickness_max = -st.thickness_min;
    double sum = 0;
    for (double t : a.thickness) {
      st.thickness_min = std::min(st.thickness_min, t);
      st.thickness_max = std::max(st.thickness_max, t);
      sum += t;
    }
    st.thickness_mean = sum / static_cast<double>(nv);
  }
  return st;
}

nlohmann::json abstraction_report(const Abstraction& a) {
  const AbstractionStats st = abstraction_stats(a);
  nlohmann::json r;
  r["sheets"] = st.sheets;
  r["vertices"] = st.vertices;
  r["triangles"] = st.triangles;
  r["nonmanifold_edges"] = st.nonmanifold_edges;
  r["boundary_edges"] = st.boundary_edges;
  r["area"] = st.area;
  r["tets"] = st.tets;
  r["nonmanifold_edges_off_centre_lines"] = st.nonmanifold_off_centre_line;
  r["zero_area_triangles"] = st.zero_area_triangles;
  r["duplicate_vertices"] = st.duplicate_vertices;
  r["fold_overs"] = st.fold_overs;
  r["max_normal_angle_degrees"] = st.max_normal_angle_degrees;
  r["orientation_conflicts"] = st.orientation_conflicts;
  nlohmann::json kinds;
  for (int k = 0; k < 3; ++k)
    kinds[abstraction_vertex_kind_name(static_cast<AbstractionVertexKind>(k))] = st.kinds[k];
  r["vertex_kinds"] = kinds;
  r["thickness"] = {
      {"min", st.thickness_min}, {"mean", st.thickness_mean}, {"max", st.thickness_max}};
  nlohmann::json per = nlohmann::json::array();
  for (const auto& s : st.per_sheet)
    per.push_back({{"sheet", s.id},
                   {"triangles", s.triangles},
                   {"vertices", s.vertices},
                   {"components", s.components},
                   {"boundary_edges", s.boundary_edges},
                   {"boundary_loops", s.boundary_loops},
                   {"euler", s.euler},
                   {"genus", s.genus},
                   {"area", s.area}});
  r["per_sheet"] = per;
  return r;
}

CellMesh abstraction_cells(const Abstraction& a) {
  CellMesh m;
  m.points = a.vertices;
  DataArray sheet{"sheet", true, {}};
  for (std::size_t f = 0; f < a.triangles.size(); ++f) {
    const Tri& t = a.triangles[f];
    m.add_cell(CellType::kTriangle, {t[0], t[1], t[2]});
    sheet.values.push_back(a.sheet[f]);
  }
  DataArray thickness{"thickness", false, a.thickness};
  DataArray kind{"kind", true, {}}, source{"rung_source", true, {}},
      target{"rung_target", true, {}};
  for (std::size_t v = 0; v < a.vertices.size(); ++v) {
    kind.values.push_back(static_cast<int>(a.kind[v]));
    source.values.push_back(a.rung[v][0]);
    target.values.push_back(a.rung[v][1]);
  }
  m.cell_data = {std::move(sheet)};
  m.point_data = {std::move(thickness), std::move(kind), std::move(source), std::move(target)};
  return m;
}

namespace {

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// Shortest text that reads back as the same double.
void put(std::ostream& os, double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  os.write(buf, r.ptr - buf);
}

Status write_shell_inp(std::ostream& os, const Abstraction& a) {
  os << "*HEADING\nhexsort 2D abstraction: S3 shells, thickness per node\n";
  os << "** One element set SHEET_k per sheet (extrusion pair k); element id = triangle + 1.\n";
  os << "** The material is a placeholder (steel in N, mm, t): replace it with yours.\n";
  os << "*NODE\n";
  for (std::size_t v = 0; v < a.vertices.size(); ++v) {
    os << v + 1;
    for (double c : a.vertices[v]) {
      os << ", ";
      put(os, c);
    }
    os << '\n';
  }
  std::map<int, std::vector<std::size_t>> by_sheet;
  for (std::size_t f = 0; f < a.triangles.size(); ++f) by_sheet[a.sheet[f]].push_back(f);
  std::map<int, double> sheet_thickness;
  for (const auto& [s, tris] : by_sheet) {
    os << "*ELEMENT, TYPE=S3, ELSET=SHEET_" << s << '\n';
    double sum = 0;
    for (std::size_t f : tris) {
      const Tri& t = a.triangles[f];
      os << f + 1 << ", " << t[0] + 1 << ", " << t[1] + 1 << ", " << t[2] + 1 << '\n';
      sum += (a.thickness[t[0]] + a.thickness[t[1]] + a.thickness[t[2]]) / 3.0;
    }
    sheet_thickness[s] = tris.empty() ? 1.0 : sum / static_cast<double>(tris.size());
  }
  // Abaqus refuses a zero thickness: a vertex without one takes its sheet's mean.
  std::vector<double> fallback(a.vertices.size(), 0.0);
  for (std::size_t f = 0; f < a.triangles.size(); ++f)
    for (int v : a.triangles[f]) fallback[v] = sheet_thickness[a.sheet[f]];
  os << "*NODAL THICKNESS\n";
  for (std::size_t v = 0; v < a.vertices.size(); ++v) {
    const double t = a.thickness[v] > 0 ? a.thickness[v] : fallback[v] > 0 ? fallback[v] : 1.0;
    os << v + 1 << ", ";
    put(os, t);
    os << '\n';
  }
  os << "*MATERIAL, NAME=STEEL\n*ELASTIC\n210000., 0.3\n*DENSITY\n7.85e-09\n";
  for (const auto& [s, t] : sheet_thickness) {
    // With NODAL THICKNESS the first value is ignored; 5 section points.
    os << "*SHELL SECTION, ELSET=SHEET_" << s << ", MATERIAL=STEEL, NODAL THICKNESS\n";
    put(os, t);
    os << ", 5\n";
  }
  return Status::Ok();
}

}  // namespace

Status check_abstraction_format(const std::string& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".vtu" || ext == ".msh" || ext == ".inp" || ext == ".obj") return Status::Ok();
  const std::string expected = " (expected .vtu, .obj, .inp or .msh)";
  if (ext.empty())
    return Status::Usage(path + ": no file extension to tell the output format" + expected);
  return Status::Usage(path + ": unknown output format '" +
                       std::filesystem::path(path).extension().string() + "'" + expected);
}

Status write_abstraction(const std::string& path, const Abstraction& a) {
  const std::string ext = lower_extension(path);
  if (ext == ".vtu" || ext == ".msh") return write_cells(path, abstraction_cells(a));
  if (ext == ".obj") return write_surface(path, SurfaceMesh{a.vertices, a.triangles});
  if (ext == ".inp")
    return write_atomically(path, [&](std::ostream& os) { return write_shell_inp(os, a); });
  return check_abstraction_format(path);
}

}  // namespace hexsort
