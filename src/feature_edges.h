// Stage 2: feature edges (paper step 2.2) — sharp edges of a closed surface by
// dihedral angle, their convexity, and the corner vertices where they meet.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "geometry.h"
#include "types.h"

namespace hexsort {

// Feature edges of a surface, sorted by (a, b) with a < b, and per-vertex flags.
struct FeatureEdges {
  double angle_degrees = 30;              // the threshold they were found with
  std::vector<std::array<int, 2>> edges;  // (a, b), a < b, sorted
  std::vector<std::uint8_t> convex;       // per edge: 1 convex (a ridge), 0 concave (a valley)
  std::vector<double> angle;              // per edge: angle between the two normals, degrees
  std::vector<int> degree;                // per vertex: feature edges at it
  std::vector<std::uint8_t> feature_vertex;  // per vertex: on at least one feature edge
  std::vector<std::uint8_t> corner;          // per vertex: on 1 or at least 3 feature edges

  int num_convex() const;
  int num_concave() const { return static_cast<int>(edges.size()) - num_convex(); }
  int num_corners() const;
  // Index of edge (a, b) in `edges` (either order), or -1 when it is no feature.
  int find(int a, int b) const;
};

// Edges whose two triangles' normals differ by more than `angle_degrees`, for a
// closed, manifold, consistently outward-oriented surface (validate_surface's
// output). An edge is convex when the far vertex of one triangle lies behind the
// other triangle (the solid's inside); concave otherwise. Edges that are not
// shared by exactly two triangles are skipped. Deterministic: the result depends
// only on the input arrays.
FeatureEdges find_feature_edges(const SurfaceMesh& mesh, double angle_degrees = 30);

// Whether vertex v of `mesh` is on a concave feature edge, as
// find_feature_edges finds them (the same arithmetic), from the triangles
// around it alone (`vertex_triangles`, as vertex_triangles(mesh) lists
// them, any order). For the few vertices a caller asks about, far cheaper
// than all edges.
bool on_concave_feature_edge(const SurfaceMesh& mesh, const FlatGraph& vertex_triangles, int v,
                             double angle_degrees = 30);

}  // namespace hexsort
