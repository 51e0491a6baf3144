// Stage 7: the 2D abstraction (paper §3.6, §5.1, §5.5, §5.8; DESIGN.md §1, §4 step 2).
//
// Three steps, each a pure function in its own source file:
//   build_midmeshes     (abstraction_midmesh.cpp)  the mid-mesh of every extrusion pair
//   extend_midmeshes    (abstraction_extend.cpp)   sheets extended to prism centre lines
//   smooth_abstraction  (abstraction_smooth.cpp)   shrink-free HC smoothing
// then compute_thickness, and build_abstraction runs them all (abstraction.cpp).
// Everything here reads an Analysis (surface, tets, sorting) and never changes it.
#pragma once

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pipeline.h"
#include "status.h"
#include "types.h"

namespace hexsort {

// Where an abstraction vertex comes from.
enum class AbstractionVertexKind : std::uint8_t {
  kRungMidpoint = 0,   // midpoint of a rung (s, t): an internal edge from source to target patch
  kSectionCentre = 1,  // centroid of a prism cross-section (a point of a prism centre line)
  kTetCentre = 2,      // centroid of a 64-tet, or of the 34-/144-tet that ends a prism
};
const char* abstraction_vertex_kind_name(AbstractionVertexKind kind);

// A set of triangle sheets, one per extrusion pair, sharing the vertices of the
// prism centre lines where they meet. Coordinates are in the part's frame (Φ⁻¹).
struct Abstraction {
  std::vector<Vec3> vertices;
  std::vector<AbstractionVertexKind> kind;  // per vertex
  // Per vertex: the rung's (source, target) tet-mesh vertices, or (-1, -1).
  std::vector<std::array<int, 2>> rung;
  // Per vertex: t − s in the part frame for a rung midpoint, else (0, 0, 0).
  std::vector<Vec3> rung_vector;
  // Per vertex: for a rung midpoint the unit normal across the wall, the
  // bisector of the surface normals at s and t (pointing from source to
  // target: the normal a mid-surface has there); else, or where the two
  // normals cancel, (0, 0, 0).
  std::vector<Vec3> rung_normal;
  // Per vertex: the tet-mesh element it stands for: for a section centre the
  // prism id, for a tet centre the tet id, for a rung midpoint -1.
  std::vector<int> origin;
  // Per vertex: local wall thickness (0 until compute_thickness has run).
  std::vector<double> thickness;

  std::vector<Tri> triangles;
  std::vector<int> sheet;  // per triangle: its extrusion pair (index into Sorting::extrusion_pairs)
  std::vector<int> triangle_tet;  // per triangle: the tet it lies in

  int sheets = 0;  // number of extrusion pairs: sheet ids are in [0, sheets)

  int add_vertex(const Vec3& p, AbstractionVertexKind k, std::array<int, 2> r, const Vec3& rv,
                 const Vec3& rn, int o) {
    vertices.push_back(p);
    kind.push_back(k);
    rung.push_back(r);
    rung_vector.push_back(rv);
    rung_normal.push_back(rn);
    origin.push_back(o);
    thickness.push_back(0.0);
    return static_cast<int>(vertices.size()) - 1;
  }
  void add_triangle(const Tri& t, int s, int tet) {
    triangles.push_back(t);
    sheet.push_back(s);
    triangle_tet.push_back(tet);
  }
  // Quad (q0, q1, q2, q3) as two triangles split along its shorter diagonal (0–2 on a tie).
  void add_quad(const std::array<int, 4>& q, int s, int tet) {
    auto d2 = [&](int i, int j) {
      const Vec3 &a = vertices[q[i]], &b = vertices[q[j]];
      const double x = a[0] - b[0], y = a[1] - b[1], z = a[2] - b[2];
      return x * x + y * y + z * z;
    };
    if (d2(0, 2) <= d2(1, 3)) {
      add_triangle({q[0], q[1], q[2]}, s, tet);
      add_triangle({q[0], q[2], q[3]}, s, tet);
    } else {
      add_triangle({q[0], q[1], q[3]}, s, tet);
      add_triangle({q[1], q[2], q[3]}, s, tet);
    }
  }
};

// Step 1 (paper §3.6, §5.1). Every 33-tet whose surface face lies on one patch of
// an extrusion pair and whose fourth vertex lies on the other (a vertex of one of
// its triangles, rails included) is cut through its 3 internal edges (a triangle),
// every 44-tet whose two exposed edges lie on the two patches of a pair through
// its 4 internal edges (a quad, split along its shorter diagonal). Vertices are
// the rung midpoints (exactly (s + t) / 2 of the part-frame endpoints), one per
// rung, shared by all tets around it. Each sheet is oriented consistently with
// normals pointing from the source patch (lower patch id) towards the target.
// Triangles come in tet order, vertices in order of first use: deterministic.
Abstraction build_midmeshes(const Analysis& analysis);

// Step 2 (paper §5.1, Figure 25). Extends the mid-meshes `mid` (the output of
// build_midmeshes on the same analysis) into the primary prisms bordering each
// pair and into the 64-tets, so that the sheets reach the prism centre lines,
// the polylines of cross-section centroids, and meet there. Each tet the sheet
// enters gets the polygon bounded by the sheet's traces on its faces:
//   * on a cross-section of a prism with a side wall facing the pair: the
//     segment from the midpoint of the wall's rung to the section's centroid;
//   * on a face of that side wall: the segment between the wall's rungs in the
//     two cross-sections of its 54-tet (from the prism's slots, so a rail
//     vertex off the patch, where a rail folds into an edge patch, still counts);
//   * on any other face: the segment joining its two rungs, or, on a face with
//     no exposed edge and one rung, the segment from that rung to the centroid.
// The traces of a face depend on the face only, so neighbouring tets agree. In a
// 54-tet the polygon closes along the centre line (centroid to centroid), in a
// 64-, 34- or 144-tet through the tet's centroid. The sheet enters, through
// faces it has a trace on, the prism tets of prisms facing its pair, 64- and
// 144-tets, and any other tet outside the mid-meshes whose traces close into
// one polygon of rungs (it fills a hole next to a folded rail). Prisms the
// sorting could not walk as a chain are not entered. The centre-line vertices
// are shared by every sheet that reaches them, so the edges between two
// non-rung vertices are the only edges more than two triangles may share.
// Prisms in a duct (paper §5.5) take the midpoints of the edges of the wall the
// duct's prisms share as their centre line, so sheets on both sides meet there.
// Vertices no triangle uses are dropped; the result is oriented like
// build_midmeshes' output.
Abstraction extend_midmeshes(const Analysis& analysis, Abstraction mid);

struct SmoothOptions {
  int iterations = 30;
  double alpha = 0.1;  // pull towards the original positions (Vollmer et al. 1999)
  double beta = 0.5;   // weight of the vertex's own correction against its neighbours'
  // Curve vertices average the vertices up to this many steps each way along
  // their curve: HC keeps what the Laplacian cannot reach in a few iterations,
  // and the zig-zag of cross-section centroids is several vertices long.
  int curve_reach = 4;
  // After each iteration, move centre-line vertices and tet centres that one
  // sheet only reaches onto its tangent plane (see smooth_abstraction).
  bool project_centre_lines = true;
};

// Step 3 (paper §5.8): HC smoothing (Vollmer, Mencl and Müller 1999), a
// Laplacian with a correction that pushes every vertex back by its and its
// neighbours' displacement, which keeps the sheets from shrinking. Interior
// vertices average their 1-ring; vertices on a sheet's free boundary and on a
// centre line move as 1D curves (along their own curve only); vertices where
// centre lines branch or end, tet centres and vertices of edges shared by more
// than two triangles away from centre lines stay fixed. A vertex shared by
// several sheets is one vertex, so every sheet sees the same position. Curve
// vertices average up to curve_reach neighbours each way (HC with the 1-ring
// alone keeps the zig-zag of the centroids). After each iteration a centre-line
// vertex or tet centre that only one sheet reaches moves onto that sheet's
// tangent plane at its rung neighbours (their rung_normal through their
// positions), the move averaged along the curve: the centroid of a
// cross-section leans towards the prism's third rail, and this undoes the lean
// across the sheet. Topology, kinds and rungs are unchanged.
Abstraction smooth_abstraction(Abstraction abstraction, const SmoothOptions& options = {});

// Step 4: the local wall thickness at every vertex: for a rung vertex
// |(t − s) · n|, t − s its rung_vector and n the normal across the sheet: its
// rung_normal (the ideal mid-surface's normal; a mesh normal tilts wherever
// smoothing has bent the sheet, and a rung is usually slanted, so a tilt of a
// few degrees shows), or where that is undefined the sheet's own normal over the
// vertex's mid-mesh triangles. Every other vertex takes the mean of its
// neighbours that have one, in breadth-first layers from those vertices.
void compute_thickness(Abstraction& abstraction);

// Orients each connected component of each sheet consistently (across edges two
// triangles of that sheet share) and so that, summed over its triangles with rung
// corners and weighted by area, its normals point from source to target. Returns
// the number of edges where the orientation could not be made consistent.
int orient_sheets(Abstraction& abstraction);

struct AbstractionOptions {
  SmoothOptions smooth;
};

// What build_abstraction produces: the three stages and their timings.
struct AbstractionStages {
  Abstraction midmeshes;                                // unsmoothed, unextended
  Abstraction raw;                                      // extended, unsmoothed
  Abstraction smoothed;                                 // extended, smoothed, with thickness
  std::vector<std::pair<std::string, double>> timings;  // midmesh, extension, smoothing, thickness
};

// Runs the four steps on an analysis.
Result<AbstractionStages> build_abstraction(const Analysis& analysis,
                                            const AbstractionOptions& options = {});

// Figures of an abstraction, as in the report.
struct AbstractionStats {
  int sheets = 0;  // sheets with at least one triangle
  int vertices = 0, triangles = 0;
  int nonmanifold_edges = 0;            // edges of more than two triangles
  int nonmanifold_off_centre_line = 0;  // of those, edges with a rung-midpoint end
  int boundary_edges = 0;               // edges of one triangle
  double area = 0.0;
  int zero_area_triangles = 0;  // area below 1e-12 of the squared bounding-box diagonal
  int duplicate_vertices = 0;   // vertices at exactly the position of an earlier one
  int fold_overs = 0;           // edges where two triangles of one sheet meet at normals > 120°
  double max_normal_angle_degrees = 0.0;  // over the edges two triangles of one sheet share
  int orientation_conflicts = 0;          // such edges traversed the same way by both
  std::array<int, 3> kinds{};             // vertex counts per AbstractionVertexKind
  int tets = 0;  // distinct tets the triangles lie in (for a mid-mesh: its polygons)
  struct Sheet {
    int id = -1;
    int triangles = 0, vertices = 0, components = 0;
    int boundary_edges = 0, boundary_loops = 0;  // edges of one triangle of this sheet
    int euler = 0;                               // V − E + F
    int genus = 0;                               // (2·components − euler − loops) / 2
    double area = 0.0;
  };
  std::vector<Sheet> per_sheet;
  double thickness_min = 0.0, thickness_mean = 0.0, thickness_max = 0.0;
};
AbstractionStats abstraction_stats(const Abstraction& abstraction);

// The report's "abstraction" block: sheets, vertices, triangles,
// nonmanifold_edges, boundary_edges, area, and the rest of AbstractionStats.
nlohmann::json abstraction_report(const Abstraction& abstraction);

// The abstraction as triangle cells with cell data sheet and point data
// thickness, kind, rung_source and rung_target.
CellMesh abstraction_cells(const Abstraction& abstraction);

// Writes the abstraction; the format follows the extension: .vtu and .msh
// (write_cells), .obj (write_surface, geometry only) and .inp, an Abaqus shell
// model: S3 elements, one element set SHEET_k per sheet, *NODAL THICKNESS, a
// placeholder steel material and one *SHELL SECTION ..., NODAL THICKNESS per
// sheet. Another extension is a Usage error.
Status write_abstraction(const std::string& path, const Abstraction& abstraction);

// Ok for the extensions write_abstraction knows (.vtu, .obj, .inp, .msh; any
// case), else the Usage error it would give: checked before the pipeline runs.
Status check_abstraction_format(const std::string& path);

}  // namespace hexsort
