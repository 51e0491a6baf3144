// Stage 2: validation of the input surface (and, later, feature edges and resizing).
#pragma once

#include <utility>
#include <vector>

#include "status.h"
#include "types.h"

namespace hexsort {

struct ValidateOptions {
  bool check_self_intersections = true;  // CGAL box-intersection test
};

// What validation found and did, for the report.
struct ValidateInfo {
  bool reoriented = false;  // the only fault was a global flip: all triangles were reversed
  int shells = 0;           // connected components of the surface
  double volume = 0.0;      // enclosed volume after orientation
  // Added with the implementation: nesting decides how each shell must face.
  int cavities = 0;         // shells inside an odd number of others: voids in the solid
  int reversed_shells = 0;  // shells whose triangles were reversed (reoriented when > 0)
  int turned_triangles =
      0;  // turned to agree with the rest of their shell (before the shells' own turn)
};

// Checks that `mesh` bounds a solid: non-empty, finite coordinates, no degenerate
// (zero-area) or duplicate triangle, every edge shared by exactly two triangles,
// every vertex a single fan, orientable, no self-intersection.
// Triangles that disagree with their neighbours are turned to agree with the
// rest of their shell, the smaller side of it (info->turned_triangles); a
// one-sided shell is an error. A surface oriented inward everywhere is
// reversed (info->reoriented). Every failure is BadInput naming the offending
// triangle, edge or vertex.
// More generally each shell (edge-connected component) is made to face by its
// nesting depth, the number of other shells enclosing it: even depth faces
// outward (a solid), odd depth inward (a cavity); shells facing the wrong way are
// reversed, counted in info->reversed_shells, and set info->reoriented.
// `info`, when given, is filled on success.
Result<SurfaceMesh> validate_surface(SurfaceMesh mesh, const ValidateOptions& options = {},
                                     ValidateInfo* info = nullptr);

// `mesh` without the vertices no triangle uses (they would become interior
// points of the tetrahedralization), the others renumbered in order.
// `removed` receives how many were dropped.
SurfaceMesh remove_unused_vertices(SurfaceMesh mesh, int* removed = nullptr);

// Appends `part`'s vertices to `to`'s and its triangles, renumbered, to
// `to`'s: the two surfaces as one, in that order.
void append_surface(SurfaceMesh& to, const SurfaceMesh& part);

// Whether triangle (a, b, c) is degenerate as validate_surface judges it: its
// height over the longest side below 1e-14 of that side.
bool zero_area(const Vec3& a, const Vec3& b, const Vec3& c);

// True when some pair of non-adjacent triangles intersects; the first such pair
// (lowest indices) is returned through `a`, `b`. Lives in its own translation unit
// because CGAL's headers compile slowly.
bool find_self_intersection(const SurfaceMesh& mesh, int* a, int* b);
// The same among the pairs with a triangle in `among` (after local edits, the
// triangles they made): far cheaper than all pairs when `among` is small.
bool find_self_intersection(const SurfaceMesh& mesh, const std::vector<int>& among, int* a, int* b);

// A point where triangles a and b of a self-intersection meet (beyond what they
// share), for the message that names them: inexact, and only for showing.
Vec3 self_intersection_point(const SurfaceMesh& mesh, int a, int b);

// Every (point, box) pair with the point inside the closed box (lo, hi), sorted:
// the candidate enclosures of the nesting test, without comparing every shell
// with every other (CGAL's box intersection, same translation unit).
std::vector<std::pair<int, int>> points_in_boxes(const std::vector<Vec3>& points,
                                                 const std::vector<std::pair<Vec3, Vec3>>& boxes);

}  // namespace hexsort
