// Stage 6, after the repair: folds the repair left in the surface opened by
// moving vertices along the input. A peel (paper 4.2.1) is an edge flip made
// in the tet mesh, and where the flat tet's quad is not convex it leaves two
// triangles folded over each other (rocker: 11 edges turning by over 150° on
// a surface whose input has none over 30°). Moving a vertex changes no tet's
// vertices, so the sorting's labels, prisms and patches stay as they are.
#pragma once

#include <utility>
#include <vector>

#include "affine.h"
#include "resize.h"
#include "types.h"

namespace hexsort {

struct UnfoldOptions {
  // A surface triangle is folded when its normal is further than this from
  // the input's at the point of the input closest to its centroid.
  double folded_degrees = 60;
  int max_sweeps = 20;
  // The tets at a moved vertex keep their orientation, each with at least
  // this volume over the cube of its longest edge.
  double min_volume_relative = 1e-6;
  // Times the moved surface is tested for self-intersection and the moves at
  // an intersection undone, before all of them are.
  int max_self_intersection_checks = 8;
};

struct UnfoldInfo {
  int folded_before = 0;   // folded triangles found
  int folded_after = 0;    // folded triangles left
  // Each vertex moved, in order, with where it was (part frame).
  std::vector<std::pair<int, Vec3>> moved;
  int sweeps = 0;
  int self_intersections_undone = 0;  // intersections the moves made, undone
};

// Opens the folds of `surface` (part frame) against `input` (part frame):
// each vertex of a folded triangle, and the vertices around one it moved,
// goes to the point of the input closest to the centroid of its neighbours
// (or a half or a quarter of the way there), when that turns the worst of its
// triangles nearer the input's normal and every tet at it keeps its
// orientation. `tets` (Φ frame, the surface's vertices first) move with it.
// A move that makes the surface intersect itself is undone.
// Vertices marked in `fixed` (per vertex of `surface`; the repair marks
// those on feature edges) and vertices of no surface triangle stay put. Only triangles at an edge
// turning by more than options.folded_degrees are looked at: elsewhere the normals agree with their
// neighbours', and so with the input's. Deterministic.
UnfoldInfo unfold_surface(SurfaceMesh& surface, TetMesh& tets, const AffineMap& phi,
                          const SurfaceDistance& input, const std::vector<char>& fixed,
                          const UnfoldOptions& options = {});

// Puts the vertices unfold_surface moved (`info.moved`) back where they were,
// in `surface` and, through `phi`, in `tets`.
void undo_unfold(SurfaceMesh& surface, TetMesh& tets, const AffineMap& phi, const UnfoldInfo& info);

}  // namespace hexsort
