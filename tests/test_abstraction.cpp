// Stage 7 tests: mid-meshes, extension, smoothing, thickness, writers and the
// `abstract` subcommand, on surfaces the tests build (tests/shapes.h) and on the
// small Gmsh parts of data/ (scripts/make-test-parts.py).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "abstraction.h"
#include "geometry.h"
#include "io.h"
#include "pipeline.h"
#include "shapes.h"

namespace hexsort {
namespace {

namespace fs = std::filesystem;

struct Case {
  Analysis analysis;
  AbstractionStages stages;
};

// Each part is analysed once for the whole binary.
const Case& part(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Case>> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return *it->second;
  Result<Analysis> a = name == "box"    ? analyze_surface(testing::box_surface(100, 60, 40, 2.0))
                       : name == "tube" ? analyze_surface(testing::tube_surface(15, 25, 60, 1.5))
                                        : analyze_file(std::string(HEXSORT_DATA_DIR) + "/" + name);
  EXPECT_TRUE(a.ok()) << name << ": " << a.status().message();
  auto c = std::make_unique<Case>();
  if (a.ok()) {
    c->analysis = std::move(a.value());
    Result<AbstractionStages> s = build_abstraction(c->analysis);
    EXPECT_TRUE(s.ok()) << name << ": " << s.status().message();
    if (s.ok()) c->stages = std::move(s.value());
  }
  return *cache.emplace(name, std::move(c)).first->second;
}

const char* const kPlate = "plate_holes_small.stl";  // 60 x 40 x 4, four holes of radius 4
const char* const kTee = "tee_small.stl";            // flange 60 x 30 x 6, web 6 x 30 x 24

using Distance = std::function<double(const Vec3&)>;

// Share of vertices within `tol` of the reference surface, and the largest distance.
std::pair<double, double> closeness(const Abstraction& a, const Distance& d, double tol) {
  int within = 0;
  double worst = 0;
  for (const Vec3& p : a.vertices) {
    const double x = d(p);
    within += x <= tol;
    worst = std::max(worst, x);
  }
  return {a.vertices.empty() ? 0.0 : static_cast<double>(within) / a.vertices.size(), worst};
}

Vec3 normal_of(const Abstraction& a, const Tri& t) {
  return cross(sub(a.vertices[t[1]], a.vertices[t[0]]), sub(a.vertices[t[2]], a.vertices[t[0]]));
}

// The invariants every abstraction of a cleanly sorted part has; the smoothed
// one has no fold-over either (the raw one may: the centroids zig-zag).
void expect_clean(const Abstraction& a, const std::string& what) {
  const bool smoothed = what == "smoothed";
  SCOPED_TRACE(what);
  ASSERT_FALSE(a.triangles.empty());
  const AbstractionStats st = abstraction_stats(a);
  EXPECT_EQ(st.duplicate_vertices, 0);
  EXPECT_EQ(st.zero_area_triangles, 0);
  EXPECT_EQ(st.orientation_conflicts, 0);
  EXPECT_EQ(st.nonmanifold_off_centre_line, 0);
  if (smoothed) {
    EXPECT_EQ(st.fold_overs, 0);
    EXPECT_LE(st.max_normal_angle_degrees, 120.0);
  }
  // Independently: an edge of more than two triangles joins two centre-line
  // vertices (section or tet centres), and no sheet uses an edge more than twice.
  std::map<std::uint64_t, std::vector<int>> edges;
  for (std::size_t f = 0; f < a.triangles.size(); ++f) {
    const Tri& t = a.triangles[f];
    EXPECT_TRUE(t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
    for (int k = 0; k < 3; ++k) edges[edge_key(t[k], t[(k + 1) % 3])].push_back(a.sheet[f]);
  }
  for (const auto& [key, sheets] : edges) {
    std::map<int, int> per_sheet;
    for (int s : sheets) per_sheet[s]++;
    for (const auto& [s, n] : per_sheet) EXPECT_LE(n, 2) << "sheet " << s;
    if (sheets.size() > 2) {
      EXPECT_NE(a.kind[edge_key_first(key)], AbstractionVertexKind::kRungMidpoint);
      EXPECT_NE(a.kind[edge_key_second(key)], AbstractionVertexKind::kRungMidpoint);
    }
  }
  // Every vertex is used, and per-vertex arrays match.
  EXPECT_EQ(a.kind.size(), a.vertices.size());
  EXPECT_EQ(a.rung.size(), a.vertices.size());
  EXPECT_EQ(a.thickness.size(), a.vertices.size());
  EXPECT_EQ(a.sheet.size(), a.triangles.size());
  std::vector<char> used(a.vertices.size(), 0);
  for (const Tri& t : a.triangles)
    for (int v : t) used[v] = 1;
  EXPECT_EQ(std::count(used.begin(), used.end(), 0), 0);
}

// Mid-mesh triangles face from source to target: normal · (t − s) > 0.
void expect_source_to_target(const Abstraction& a) {
  int agree = 0, total = 0;
  for (const Tri& t : a.triangles) {
    Vec3 dir{0, 0, 0};
    bool rungs = true;
    for (int v : t) {
      rungs &= a.kind[v] == AbstractionVertexKind::kRungMidpoint;
      dir = add(dir, a.rung_vector[v]);
    }
    if (!rungs) continue;
    ++total;
    agree += dot(normal_of(a, t), dir) > 0;
  }
  ASSERT_GT(total, 0);
  EXPECT_GE(agree, 0.999 * total) << agree << " of " << total;
}

void expect_thickness(const Abstraction& a, double expected, double tol) {
  int rungs = 0;
  for (std::size_t v = 0; v < a.vertices.size(); ++v) {
    EXPECT_GT(a.thickness[v], 0.0) << "vertex " << v;
    if (a.kind[v] != AbstractionVertexKind::kRungMidpoint) continue;
    ++rungs;
    EXPECT_NEAR(a.thickness[v], expected, tol) << "vertex " << v;
  }
  EXPECT_GT(rungs, 0);
}

TEST(AbstractionBox, MidMeshAtMidHeightMatchesDesign) {
  const Case& c = part("box");
  const Abstraction& mid = c.stages.midmeshes;
  ASSERT_EQ(mid.sheets, 1);
  for (std::size_t v = 0; v < mid.vertices.size(); ++v) {
    ASSERT_EQ(mid.kind[v], AbstractionVertexKind::kRungMidpoint);
    EXPECT_NEAR(mid.vertices[v][2], 20.0, 20.0 * 1e-9);
    // The rung joins the bottom (source, lower patch id) or top patch to the other.
    const auto& r = mid.rung[v];
    const double zs = c.analysis.part_point(r[0])[2], zt = c.analysis.part_point(r[1])[2];
    EXPECT_TRUE((zs == 0 && zt == 40) || (zs == 40 && zt == 0));
  }
  const AbstractionStats st = abstraction_stats(mid);
  ASSERT_EQ(st.per_sheet.size(), 1u);
  EXPECT_EQ(st.per_sheet[0].components, 1);
  EXPECT_EQ(st.per_sheet[0].boundary_loops, 1);
  EXPECT_EQ(st.nonmanifold_edges, 0);
  expect_source_to_target(mid);
}

TEST(AbstractionBox, SheetReachesCentreLinesAtMidHeight) {
  const Case& c = part("box");
  const Abstraction& s = c.stages.smoothed;
  expect_clean(c.stages.raw, "raw");
  expect_clean(s, "smoothed");
  const AbstractionStats st = abstraction_stats(s);
  ASSERT_EQ(st.sheets, 1);
  EXPECT_EQ(st.per_sheet[0].components, 1);
  EXPECT_EQ(st.per_sheet[0].genus, 0);
  EXPECT_EQ(st.per_sheet[0].boundary_loops, 1);
  EXPECT_EQ(st.kinds[static_cast<int>(AbstractionVertexKind::kTetCentre)], 4);  // the 64-tets
  // Its boundary is the centre lines of the 4 regular prisms and the 64-tet
  // centres: only section and tet centres are on it.
  std::map<std::uint64_t, int> count;
  for (const Tri& t : s.triangles)
    for (int k = 0; k < 3; ++k) count[edge_key(t[k], t[(k + 1) % 3])]++;
  for (const auto& [key, n] : count)
    if (n == 1) {
      EXPECT_NE(s.kind[edge_key_first(key)], AbstractionVertexKind::kRungMidpoint);
      EXPECT_NE(s.kind[edge_key_second(key)], AbstractionVertexKind::kRungMidpoint);
    }
  auto [share, worst] = closeness(
      s, [](const Vec3& p) { return std::fabs(p[2] - 20.0); }, 0.1);
  EXPECT_GE(share, 0.95);
  EXPECT_LE(worst, 1.0);
  // It covers the middle section: beyond the mid-mesh, short of the side faces.
  double lo[2] = {1e9, 1e9}, hi[2] = {-1e9, -1e9};
  for (const Vec3& p : s.vertices)
    for (int i = 0; i < 2; ++i) {
      lo[i] = std::min(lo[i], p[i]);
      hi[i] = std::max(hi[i], p[i]);
    }
  EXPECT_GT(lo[0], 5.0);
  EXPECT_LT(hi[0], 95.0);
  EXPECT_GT(lo[1], 5.0);
  EXPECT_LT(hi[1], 55.0);
  double mid_lo = 1e9;
  for (const Vec3& p : c.stages.midmeshes.vertices) mid_lo = std::min(mid_lo, p[1]);
  EXPECT_LT(lo[1], mid_lo - 1.0);
  expect_thickness(s, 40.0, 0.1);
  expect_source_to_target(s);
}

TEST(AbstractionTube, OneCylindricalSheet) {
  const Case& c = part("tube");
  const Abstraction& s = c.stages.smoothed;
  expect_clean(c.stages.raw, "raw");
  expect_clean(s, "smoothed");
  const AbstractionStats st = abstraction_stats(s);
  ASSERT_EQ(st.sheets, 1);
  EXPECT_EQ(st.per_sheet[0].components, 1);
  EXPECT_EQ(st.per_sheet[0].boundary_loops, 2);  // the two loop prisms' centre lines
  EXPECT_EQ(st.per_sheet[0].euler, 0);           // a cylinder
  EXPECT_EQ(st.per_sheet[0].genus, 0);
  EXPECT_EQ(st.kinds[static_cast<int>(AbstractionVertexKind::kTetCentre)], 0);  // no 64-tet
  auto radius = [](const Vec3& p) { return std::fabs(std::hypot(p[0], p[1]) - 20.0); };
  auto [share, worst] = closeness(s, radius, 0.1);
  EXPECT_GE(share, 0.95);
  EXPECT_LE(worst, 0.5);
  expect_thickness(s, 10.0, 0.1);
  expect_source_to_target(s);
}

TEST(AbstractionPlate, OneSheetWithFourHoles) {
  const Case& c = part(kPlate);
  ASSERT_EQ(c.analysis.sorting.extrusion_pairs.size(), 1u);
  // The raw mid-mesh: every rung midpoint exactly on the mid-plane.
  for (const Vec3& p : c.stages.midmeshes.vertices) EXPECT_NEAR(p[2], 2.0, 2.0 * 1e-9);
  for (const Abstraction* a : {&c.stages.midmeshes, &c.stages.raw, &c.stages.smoothed}) {
    const AbstractionStats st = abstraction_stats(*a);
    ASSERT_EQ(st.per_sheet.size(), 1u);
    EXPECT_EQ(st.per_sheet[0].components, 1);
    EXPECT_EQ(st.per_sheet[0].boundary_loops, 5);  // the outline and four holes
    EXPECT_EQ(st.per_sheet[0].genus, 0);
    EXPECT_EQ(st.per_sheet[0].euler, -3);
  }
  expect_clean(c.stages.raw, "raw");
  expect_clean(c.stages.smoothed, "smoothed");
  auto [share, worst] = closeness(
      c.stages.smoothed, [](const Vec3& p) { return std::fabs(p[2] - 2.0); }, 0.1);
  EXPECT_GE(share, 0.95);
  EXPECT_LE(worst, 0.5);
  expect_thickness(c.stages.smoothed, 4.0, 0.05);
}

// Every edge of one sheet (its only two triangles) that `smoothed` folds
// over (normals more than 120 degrees apart) is folded in `raw` too, or one
// of its triangles is flat there (area at most a millionth of its longest
// edge squared): the smoothing adds no fold-over. Returns the folds.
int expect_no_new_folds(const Abstraction& raw, const Abstraction& smoothed) {
  std::map<std::pair<int, std::uint64_t>, std::vector<int>> edges;
  for (std::size_t f = 0; f < smoothed.triangles.size(); ++f)
    for (int k = 0; k < 3; ++k)
      edges[{smoothed.sheet[f],
             edge_key(smoothed.triangles[f][k], smoothed.triangles[f][(k + 1) % 3])}]
          .push_back(static_cast<int>(f));
  const auto normal = [](const Abstraction& a, int f) { return normal_of(a, a.triangles[f]); };
  const auto norm = [](const Vec3& v) { return std::sqrt(dot(v, v)); };
  const auto flat = [&](const Abstraction& a, int f) {
    const Tri& t = a.triangles[f];
    double longest = 0;
    for (int k = 0; k < 3; ++k) {
      const Vec3 e = sub(a.vertices[t[(k + 1) % 3]], a.vertices[t[k]]);
      longest = std::max(longest, dot(e, e));
    }
    return norm(normal(a, f)) <= 1e-6 * longest;
  };
  const auto folded = [&](const Abstraction& a, int f, int g) {
    const Vec3 m = normal(a, f), n = normal(a, g);
    return norm(m) > 0 && norm(n) > 0 && dot(m, n) < -0.5 * norm(m) * norm(n);
  };
  int folds = 0;
  for (const auto& [key, tris] : edges) {
    if (tris.size() != 2 || !folded(smoothed, tris[0], tris[1])) continue;
    ++folds;
    EXPECT_TRUE(folded(raw, tris[0], tris[1]) || flat(raw, tris[0]) || flat(raw, tris[1]))
        << "sheet " << key.first << ", triangles " << tris[0] << " and " << tris[1];
  }
  return folds;
}

// The cup of wall 2 (data/cup_small.stl, 24 x 16 x 12 open at the top): its
// walls and rim sort as one patch facing itself, split into the two sides.
// The sheet is the cup's mid-surface, the open box [1, 23] x [1, 15] x
// [1, 12] less its top, of area 22 * 14 + 2 * (22 + 14) * 11 = 1100 (it was
// the bottom's alone, about a quarter of it, when that patch was paired with
// the inner bottom).
// The distance to the mid-surface of a cup of wall 2 from (0, 0, 0) to `top`:
// the box from (1, 1, 1) to top less (1, 1, 0), open at the top.
std::function<double(const Vec3&)> cup_mid_surface(const Vec3& top) {
  return [top](const Vec3& p) {
    double best = std::numeric_limits<double>::max();
    const double lo[3] = {1, 1, 1}, hi[3] = {top[0] - 1, top[1] - 1, top[2]};
    for (int axis = 0; axis < 3; ++axis)
      for (int side = 0; side < 2; ++side) {
        if (axis == 2 && side == 1) continue;  // open at the top
        double d2 = 0;
        for (int k = 0; k < 3; ++k) {
          const double v = k == axis ? (side ? hi[k] : lo[k]) : std::clamp(p[k], lo[k], hi[k]);
          d2 += (p[k] - v) * (p[k] - v);
        }
        best = std::min(best, std::sqrt(d2));
      }
    return best;
  };
}

TEST(AbstractionCup, OneSheetAlongTheWholeWall) {
  const Case& c = part("cup_small.stl");
  ASSERT_EQ(c.analysis.sorting.extrusion_pairs.size(), 1u);
  const Abstraction& a = c.stages.smoothed;
  const AbstractionStats st = abstraction_stats(a);
  ASSERT_EQ(st.per_sheet.size(), 1u);
  EXPECT_GT(st.area, 0.8 * 1100);
  EXPECT_LT(st.area, 1.1 * 1100);
  auto [share, worst] = closeness(a, cup_mid_surface({24, 16, 12}), 0.5);
  EXPECT_GE(share, 0.9);
  EXPECT_LE(worst, 2.0);
  int rungs = 0, near_two = 0;
  for (std::size_t v = 0; v < a.vertices.size(); ++v)
    if (a.kind[v] == AbstractionVertexKind::kRungMidpoint) {
      ++rungs;
      near_two += std::fabs(a.thickness[v] - 2.0) < 0.25;
    }
  EXPECT_GE(near_two, 0.75 * rungs);  // corners and the rim have longer rungs
  // Its bends are sharp, between narrow triangles: the smoothing left 32
  // fold-overs there, where the unsmoothed sheet has 5, before it took back
  // its moves where they fold.
  EXPECT_LE(expect_no_new_folds(c.stages.raw, a), abstraction_stats(c.stages.raw).fold_overs);
}

// A cup whose rim grows knife prisms (data/cup_knife_rim.stl): its walls'
// two sides were one edge patch, and the mid-surface was the bottom's alone
// (about 31% of the cup's). Split into their two sides (split_edge_sheets),
// the walls have their sheet too.
TEST(AbstractionCup, AKnifeRimCupsWallsHaveTheirSheet) {
  const Case& c = part("cup_knife_rim.stl");
  ASSERT_EQ(c.analysis.sorting.extrusion_pairs.size(), 2u);
  const Abstraction& a = c.stages.smoothed;
  const AbstractionStats st = abstraction_stats(a);
  const double expected = 30 * 18 + 2 * (30 + 18) * 11;  // the open box at mid-wall
  EXPECT_GT(st.area, 0.85 * expected);
  EXPECT_LT(st.area, 1.1 * expected);
  auto [share, worst] = closeness(a, cup_mid_surface({32, 20, 12}), 0.5);
  EXPECT_GE(share, 0.9);
  EXPECT_LE(worst, 2.0);
  EXPECT_LE(expect_no_new_folds(c.stages.raw, a), abstraction_stats(c.stages.raw).fold_overs);
}

// The other parts' smoothing folds nothing that was not folded before either.
TEST(AbstractionSmoothing, AddsNoFoldOver) {
  for (const char* name : {"box", "tube", kPlate, kTee, "fin_small.stl", "bracket.stl"}) {
    SCOPED_TRACE(name);
    const Case& c = part(name);
    expect_no_new_folds(c.stages.raw, c.stages.smoothed);
  }
}

TEST(AbstractionTee, ThreeSheetsMeetOnACentreLine) {
  const Case& c = part(kTee);
  const Abstraction& s = c.stages.smoothed;
  expect_clean(c.stages.raw, "raw");
  expect_clean(s, "smoothed");
  const AbstractionStats st = abstraction_stats(s);
  EXPECT_EQ(st.sheets, 3);  // two flange halves and the web
  EXPECT_GT(st.nonmanifold_edges, 10);
  // The edges the three sheets share form one centre line, along y, at the junction.
  std::map<std::uint64_t, std::set<int>> edge_sheets;
  for (std::size_t f = 0; f < s.triangles.size(); ++f)
    for (int k = 0; k < 3; ++k)
      edge_sheets[edge_key(s.triangles[f][k], s.triangles[f][(k + 1) % 3])].insert(s.sheet[f]);
  int shared3 = 0;
  for (const auto& [key, sheets] : edge_sheets) {
    if (sheets.size() < 3) continue;
    ++shared3;
    for (int v : {edge_key_first(key), edge_key_second(key)}) {
      EXPECT_NEAR(s.vertices[v][0], 30.0, 3.0);
      EXPECT_NEAR(s.vertices[v][2], 3.0, 3.0);
    }
  }
  EXPECT_GT(shared3, 10);
  for (std::size_t v = 0; v < s.vertices.size(); ++v)
    if (s.kind[v] == AbstractionVertexKind::kRungMidpoint) {
      EXPECT_NEAR(s.thickness[v], 6.0, 0.1) << "vertex " << v;
    }
}

TEST(AbstractionSmoothing, ZeroIterationsKeepsPositions) {
  const Case& c = part("box");
  SmoothOptions o;
  o.iterations = 0;
  Abstraction s = smooth_abstraction(c.stages.raw, o);
  EXPECT_EQ(s.vertices, c.stages.raw.vertices);
  EXPECT_EQ(s.triangles, c.stages.raw.triangles);
}

TEST(AbstractionSmoothing, SharedCentreLineVerticesAreOneVertex) {
  // The tee's centre line vertices belong to three sheets: one position each.
  const Case& c = part(kTee);
  const Abstraction& s = c.stages.smoothed;
  std::map<int, std::set<int>> vertex_sheets;
  for (std::size_t f = 0; f < s.triangles.size(); ++f)
    for (int v : s.triangles[f]) vertex_sheets[v].insert(s.sheet[f]);
  int shared = 0;
  for (const auto& [v, sheets] : vertex_sheets)
    if (sheets.size() >= 2) {
      ++shared;
      EXPECT_NE(s.kind[v], AbstractionVertexKind::kRungMidpoint);
    }
  EXPECT_GT(shared, 10);
  EXPECT_EQ(abstraction_stats(s).duplicate_vertices, 0);
}

TEST(AbstractionDeterminism, SameInputSameAbstraction) {
  Result<Analysis> a = analyze_surface(testing::box_surface(30, 20, 6, 1.0));
  Result<Analysis> b = analyze_surface(testing::box_surface(30, 20, 6, 1.0));
  ASSERT_TRUE(a.ok() && b.ok());
  auto x = build_abstraction(*a), y = build_abstraction(*b);
  ASSERT_TRUE(x.ok() && y.ok());
  EXPECT_EQ(x->smoothed.vertices, y->smoothed.vertices);
  EXPECT_EQ(x->smoothed.triangles, y->smoothed.triangles);
  EXPECT_EQ(x->smoothed.thickness, y->smoothed.thickness);
  EXPECT_EQ(x->raw.vertices, y->raw.vertices);
}

// A fresh folder, removed with everything in it.
class AbstractionFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("hexsort_abs_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  static std::string slurp(const std::string& p) {
    std::ifstream f(p, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  }
  fs::path dir_;
};

struct RunResult {
  int code;
  std::string out;
};

RunResult run(const std::string& command) {
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) return {-1, "popen failed"};
  std::string out;
  char buf[4096];
  while (std::size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

TEST_F(AbstractionFiles, ShellInpReadByMeshioWithNodalThickness) {
  const Case& c = part("tube");
  const Abstraction& s = c.stages.smoothed;
  const std::string inp = path("tube.inp");
  ASSERT_TRUE(write_abstraction(inp, s).ok());
  // meshio reads nodes and S3 elements; *NODAL THICKNESS it skips, so parse that here.
  const std::string script = path("read.py");
  {
    std::ofstream py(script);
    py << "import sys, meshio\n"
          "m = meshio.read(sys.argv[1])\n"
          "tris = sum(len(b.data) for b in m.cells if b.type == 'triangle')\n"
          "other = sum(len(b.data) for b in m.cells if b.type != 'triangle')\n"
          "thick = {}\n"
          "section = False\n"
          "for line in open(sys.argv[1]):\n"
          "    if line.startswith('*'):\n"
          "        section = line.upper().startswith('*NODAL THICKNESS')\n"
          "        continue\n"
          "    if section and line.strip():\n"
          "        n, t = line.split(',')\n"
          "        thick[int(n)] = float(t)\n"
          "elements = [0.0] * tris\n"
          "k = 0\n"
          "for b in m.cells:\n"
          "    for e in b.data:\n"
          "        elements[k] = sum(thick[int(i) + 1] for i in e) / 3.0\n"
          "        k += 1\n"
          "sets = sorted(m.cell_sets.keys())\n"
          "print(len(m.points), tris, other, len(thick), min(elements), max(elements), ' "
          "'.join(sets))\n";
  }
  // Must fail, not skip, when Debian's python3 or meshio is missing.
  ASSERT_TRUE(fs::exists("/usr/bin/python3")) << "/usr/bin/python3 is required";
  RunResult r = run("/usr/bin/python3 " + script + " " + inp);
  ASSERT_EQ(r.code, 0) << r.out;
  std::istringstream in(r.out);
  std::size_t points = 0, tris = 0, other = 0, thick = 0;
  double tmin = 0, tmax = 0;
  std::string set_name;
  in >> points >> tris >> other >> thick >> tmin >> tmax >> set_name;
  EXPECT_EQ(points, s.vertices.size());
  EXPECT_EQ(tris, s.triangles.size());
  EXPECT_EQ(other, 0u);
  EXPECT_EQ(thick, s.vertices.size());
  EXPECT_EQ(set_name, "SHEET_0");
  EXPECT_NEAR(tmin, 10.0, 0.1);
  EXPECT_NEAR(tmax, 10.0, 0.1);
  // The file itself: one section per sheet, with nodal thickness.
  const std::string text = slurp(inp);
  EXPECT_NE(text.find("*SHELL SECTION, ELSET=SHEET_0, MATERIAL=STEEL, NODAL THICKNESS"),
            std::string::npos);
  EXPECT_NE(text.find("*ELEMENT, TYPE=S3, ELSET=SHEET_0"), std::string::npos);
}

TEST_F(AbstractionFiles, VtuCarriesSheetAndThicknessAndWritesAreDeterministic) {
  const Abstraction& s = part(kTee).stages.smoothed;
  for (const char* ext : {".vtu", ".obj", ".inp", ".msh"}) {
    SCOPED_TRACE(ext);
    ASSERT_TRUE(write_abstraction(path(std::string("a") + ext), s).ok());
    ASSERT_TRUE(write_abstraction(path(std::string("b") + ext), s).ok());
    EXPECT_EQ(slurp(path(std::string("a") + ext)), slurp(path(std::string("b") + ext)));
  }
  const std::string vtu = slurp(path("a.vtu"));
  EXPECT_NE(vtu.find("Name=\"sheet\""), std::string::npos);
  EXPECT_NE(vtu.find("Name=\"thickness\""), std::string::npos);
  Status bad = write_abstraction(path("a.STL"), s);
  EXPECT_FALSE(bad.ok());
  EXPECT_EQ(bad.code(), ErrorCode::kUsage);
  EXPECT_EQ(bad.message(),
            path("a.STL") + ": unknown output format '.STL' (expected .vtu, .obj, .inp or .msh)");
  EXPECT_FALSE(fs::exists(path("a.STL")));
  bad = write_abstraction(path("sheets"), s);
  EXPECT_EQ(
      bad.message(),
      path("sheets") +
          ": no file extension to tell the output format (expected .vtu, .obj, .inp or .msh)");
}

TEST_F(AbstractionFiles, CliWritesAbstractionReportAndStages) {
  const std::string in = std::string(HEXSORT_DATA_DIR) + "/" + kPlate;
  const std::string bin = HEXSORT_BINARY;
  RunResult r = run(bin + " abstract -q " + in + " -o " + path("plate.vtu") + " --report " +
                    path("r.json") + " --stages " + path("st"));
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream f(path("r.json"));
  nlohmann::json j = nlohmann::json::parse(f);
  for (const char* key : {"input", "labels", "prisms", "patches", "extrusion_pairs", "timings"})
    EXPECT_TRUE(j.contains(key)) << key;
  const auto& a = j["abstraction"];
  for (const char* key :
       {"sheets", "vertices", "triangles", "nonmanifold_edges", "boundary_edges", "area"})
    EXPECT_TRUE(a.contains(key)) << key;
  EXPECT_EQ(a["sheets"].get<int>(), 1);
  EXPECT_GT(a["area"].get<double>(), 1000.0);
  // The summary says, as analyze's does, whether the sorting behind it is clean.
  EXPECT_EQ(j["clean"], true);
  EXPECT_NE(r.out.find("; clean\n"), std::string::npos) << r.out;
  for (const char* key : {"midmesh", "extension", "smoothing"})
    EXPECT_TRUE(j["timings"].contains(key)) << key;
  EXPECT_TRUE(fs::exists(path("st/midmeshes.vtu")));
  EXPECT_TRUE(fs::exists(path("st/abstraction_raw.vtu")));
  EXPECT_TRUE(fs::exists(path("plate.vtu")));
  // Same input, same bytes.
  r = run(bin + " abstract -q " + in + " -o " + path("again.vtu"));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(slurp(path("plate.vtu")), slurp(path("again.vtu")));
}

TEST_F(AbstractionFiles, CliRefusesBadOutputsAndBadInput) {
  const std::string bin = HEXSORT_BINARY;
  const std::string in = path("plate.stl");
  fs::copy_file(std::string(HEXSORT_DATA_DIR) + "/" + kPlate, in);
  RunResult r = run(bin + " abstract -q " + in + " -o " + path("out.xyz"));
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("unknown output format"), std::string::npos) << r.out;
  r = run(bin + " abstract -q " + in + " -o " + in);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_TRUE(fs::exists(in));
  EXPECT_EQ(slurp(in), slurp(std::string(HEXSORT_DATA_DIR) + "/" + kPlate));
  r = run(bin + " abstract -q " + path("missing.stl") + " -o " + path("out.vtu"));
  EXPECT_EQ(r.code, 1) << r.out;
  {
    std::ofstream junk(path("junk.stl"));
    junk << "solid junk\nthis is not an STL\n";
  }
  r = run(bin + " abstract -q " + path("junk.stl") + " -o " + path("out.vtu"));
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;  // one line
  EXPECT_FALSE(fs::exists(path("out.vtu")));
}

}  // namespace
}  // namespace hexsort
