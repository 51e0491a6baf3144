// Stage 2 helper: longest-edge bisection of a surface before it is re-meshed.
#pragma once

#include "feature_edges.h"
#include "types.h"

namespace hexsort {

// Splits the edges of `surface` longer than `max_length`, the longest first,
// each at its midpoint together with its two triangles, until none is longer
// (longest-edge bisection: a split edge is the longest of both its triangles,
// so the shapes do not degrade). The geometry, the orientation, closedness and
// manifoldness are unchanged and every new vertex lies on the surface; the old
// vertices and triangles keep their indices (a split triangle keeps one half).
// A split feature edge of `features` (found on `surface`) becomes two, with its
// angle and convexity; their midpoint is a feature vertex of degree 2, no
// corner. Deterministic: ties are split in the order of their vertex indices.
// Returns the number of edges split (0 when `max_length` is not positive).
int bisect_long_edges(SurfaceMesh& surface, FeatureEdges& features, double max_length);

// The length of the longest edge of `surface` (0 without triangles).
double longest_edge(const SurfaceMesh& surface);

}  // namespace hexsort
