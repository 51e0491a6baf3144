// Stage 2: surface re-sizing (paper step 2.1). Isotropic re-meshing of a
// validated surface with its feature edges protected, decided by an automatic
// rule unless forced. The CGAL work lives in resize_cgal.cpp; the rule and the
// statistics it reads in resize.cpp.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "feature_edges.h"
#include "status.h"
#include "types.h"

namespace hexsort {

// What to do (defaults in the spirit of Geogram's remesh options).
struct ResizeOptions {
  double target_size = 0;              // edge length; 0 = automatic (see decide_resize)
  double feature_angle_degrees = 30;   // feature edges: normals differ by more than this
  bool force = false;                  // resize even when the automatic rule does not fire
  int iterations = 3;                  // isotropic re-meshing passes
  // Edges kept fixed while re-meshing: normals differ by more than this (0: the
  // feature angle). 20 also pins the soft creases of the ambiguous band: on
  // fandisk that cuts the distance to the input by 4 and the new 34-tets by 3,
  // on wrench it costs patches (docs/resize.md).
  double protect_angle_degrees = 0;
  std::size_t max_triangles = 400000;  // automatic sizes never aim above this many triangles
  // A surface the rule re-meshes that has more triangles than this is too
  // fine: each single edit of the repair sorts the whole mesh again, so its
  // time grows faster than the surface, and the corpus' CAD exports refined
  // end slower and with fewer sheets (docs/resize.md, "Too fine"). It is
  // re-meshed at the size that covers its area with half as many equilateral
  // triangles, its feature lines divided anew; when that size and 1/sqrt(2)
  // of it fail (a fold, beyond the budget, neither below this nor half the
  // triangles), at the rule's own size. A surface the rule keeps is kept, however fine: re-meshing
  // one that sorts well costs it edge patches (but see too_fine_when_kept). 0: never.
  std::size_t fine_triangles = 100000;
  // A surface the rule keeps that is too fine (above fine_triangles) is
  // re-meshed coarser all the same, as one the rule re-meshes (kept as it is
  // when that fails). The pipeline asks for it when such a surface's first
  // sorting has degeneracies that stop the method: its repair would be slow.
  bool too_fine_when_kept = false;
  bool check_self_intersections = true;  // part of the validation of the output
  // How far the output may be from the input (two-sided, share of the input's
  // bounding-box diagonal), shared with the repair loop, which spends the rest.
  // Above half of it the re-meshing is retried once with the creases above 2/3
  // of the feature angle protected; an automatic re-sizing still above it keeps
  // the input. 0: no limit.
  double distance_budget_relative = 1e-3;
  // With `force`, an output beyond the budget is refused (a usage error)
  // instead of kept: the pipeline's finer retries, which need not run on it.
  bool refuse_beyond_budget = false;
  // resize_bodies with `force` and no target_size: each body at its own
  // rule's size times this (the pipeline's finer retries: 1/2, 1/4).
  double size_scale = 1.0;
};

// Area of an equilateral triangle of unit edge: an isotropic mesh of edge
// `size` covers `area` with about isotropic_triangles(area, size) triangles.
inline constexpr double kUnitTriangleArea = 0.4330127018922193;
inline double isotropic_triangles(double area, double size) {
  return area / (kUnitTriangleArea * size * size);
}

// The figures the automatic rule reads (measure_sizing).
struct SizingStats {
  std::size_t triangles = 0;
  std::size_t edges = 0;
  double diagonal = 0;  // of the bounding box
  double area = 0;
  double edge_p10 = 0, edge_p50 = 0, edge_p90 = 0;  // edge length percentiles
  double skinny_share = 0;     // triangles with an angle below 15 degrees
  double ambiguous_share = 0;  // edges whose normals turn by (2/3, 1] x the feature angle
  // Edges between two triangles on one circle (opposite angles summing to 180
  // degrees, within half a degree) with an edge of the two turning by 1 degree
  // to the feature angle: a parametric grid on a curved face.
  double cocircular_share = 0;
  int dangling_feature_ends = 0;  // vertices on exactly one feature edge
  int feature_edges = 0;
  double feature_p50 = 0;  // median feature edge length (0 without features)
};

// The rule's verdict: whether to resize, at which size, and why (for the report).
struct ResizeDecision {
  bool resize = false;
  double target_size = 0;
  bool too_fine = false;  // coarser than the surface: its feature lines are divided anew too
  std::string reason;
};

// What the stage found and did, for the report.
struct ResizeInfo {
  bool resized = false;
  std::string reason;     // the rule that fired, "forced", or why nothing was done
  double target_size = 0;  // the size asked for (0 when not resized)
  std::size_t input_vertices = 0, input_triangles = 0;
  std::size_t output_vertices = 0, output_triangles = 0;
  int feature_edges = 0;         // of the input
  int protected_edges = 0;       // of the input, kept fixed while re-meshing
  int output_feature_edges = 0;  // of the output, at the same angle
  int corners = 0;               // of the input, kept in place
  bool too_fine = false;  // re-meshed coarser, feature lines divided anew (see fine_triangles)
  double hausdorff = 0;  // two-sided distance input <-> output over the input's bbox diagonal
  double seconds = 0;
  SizingStats stats;  // of the input
  // resize_bodies only, per body (separate shell) in input order: the size
  // its rule picks (as if forced, at size_scale 1), its area, and the size it
  // was re-meshed at (0: kept as it was). Empty for resize_surface.
  std::vector<double> body_rule_sizes, body_areas, body_sizes;
  // resize_bodies only: the bodies the rule kept that are too fine, which
  // ResizeOptions::too_fine_when_kept would re-mesh coarser.
  int kept_too_fine_bodies = 0;
};

// Edge lengths, triangle shapes and dihedral angles of `mesh`, with feature
// edges at `feature_angle_degrees`.
SizingStats measure_sizing(const SurfaceMesh& mesh, double feature_angle_degrees = 30);

// The automatic rule. Resize when the surface is
//  - uneven: edge length p90 / p10 > 3, or more than 5% of the triangles have
//    an angle below 15 degrees (slivers of CAD exports);
//  - ambiguous: more than 0.05% of the edges turn by between 2/3 of the feature
//    angle and the feature angle (20-30 degrees by default): too close to the
//    threshold to be clearly smooth or sharp, the signature of coarsely faceted
//    curved CAD faces; or some feature line ends in the middle of a face;
//  - a grid on curved faces: more than 5% of the edges lie between two
//    cocircular triangles next to a smoothly turning edge (u-v quads of a
//    torus: every one a tie of the Delaunay mesh).
// A merely coarse surface is left alone: small test parts (a single tet, a
// 48-triangle box) must sort as they are; --size refines them on request.
// Target: options.target_size when given, else the median edge, but no
// longer than the median feature edge — exporters
// refine curved feature edges to their chord tolerance, so those lengths say
// how finely the curvature must be resolved (a cylinder of long slivers with
// finely divided rims) — and never so small that more than
// options.max_triangles triangles of that size would be needed to cover the area;
// but when the surface has more than options.fine_triangles triangles, the size of
// half as many equilateral triangles over its area if that is longer (too_fine).
// options.force resizes whatever the rule says, at its own size. Measured on the benchmark parts:
// see docs/resize.md.
ResizeDecision decide_resize(const SizingStats& stats, const ResizeOptions& options);

// Whether the rule keeps a surface of these figures as it is although it is
// too fine: over options.fine_triangles triangles, with the limit's size
// coarser than its own edges, so that ResizeOptions::too_fine_when_kept
// would re-mesh it coarser. False when forced or when the rule re-meshes.
bool kept_too_fine(const SizingStats& stats, const ResizeOptions& options);

// Re-meshes `in` (a validated surface) when decide_resize says so or when
// forced: CGAL's isotropic re-meshing at the target size, feature edges
// (at options.protect_angle_degrees, by default the feature angle) constrained and protected —
// split beforehand to at most 4/3 of the target, then never collapsed, flipped or moved — their
// vertices fixed, every other vertex projected back onto the input. The output is validated
// (closed, manifold, oriented as the input, no degenerate triangle, no self-intersection unless
// disabled); a failure is Internal. The distance budget (see ResizeOptions) may ask for a second
// pass with more creases protected, the closer of the two is kept; an automatic re-sizing that
// still moves the surface by more than the budget returns `in` unchanged (not resized,
// ResizeInfo::reason says why); a forced one keeps its output and says so. When not resizing,
// returns `in` unchanged. `info`, when given, is filled on success.
Result<SurfaceMesh> resize_surface(const SurfaceMesh& in, const ResizeOptions& options = {},
                                   ResizeInfo* info = nullptr);

// resize_surface for a surface of several separate bodies (shells none of
// which encloses another: validate_surface's shells with no cavity): each
// body is re-sized by itself, by its own rule and at its own size, so that a
// small or finely meshed body beside a large one neither sets the large one's
// size nor gets it. With `force` and no target_size, each at its rule's size
// times size_scale. Each body's distance budget is of its own diagonal
// (stricter than the whole's), and ResizeInfo::hausdorff, of the whole
// diagonal, is the largest body's distance scaled to it (a bound). An
// automatic re-sizing keeps a body whose re-meshing fails as it is; when the
// re-meshed bodies intersect one another, the whole surface is re-sized at
// once instead (resize_surface; its error, when it fails, says both), and
// with `force` that is an error. The bodies keep their order.
Result<SurfaceMesh> resize_bodies(const SurfaceMesh& in, const ResizeOptions& options = {},
                                  ResizeInfo* info = nullptr);

// Distance to one fixed surface (the pipeline's input), for checking edits
// against the input rather than against the surface they change, so that
// their moves cannot add up. A grid of the surface's triangles (cells twice
// its median edge; larger triangles in coarser cells), built once by the
// constructor; a query projects the point onto the triangles of the cells
// around it, as CGAL's AABB tree would, and does not change the object. The
// surface is copied: it need not outlive this.
class SurfaceDistance {
 public:
  explicit SurfaceDistance(const SurfaceMesh& surface);
  ~SurfaceDistance();
  SurfaceDistance(SurfaceDistance&&) noexcept;
  SurfaceDistance& operator=(SurfaceDistance&&) noexcept;

  // Distance from p to the surface (0 for a surface without triangles).
  double operator()(const Vec3& p) const;
  // The point of the surface closest to p, and in `triangle` (when given) the
  // index of its triangle; p itself and -1 for a surface without triangles.
  Vec3 closest_point(const Vec3& p, int* triangle = nullptr) const;
  // The surface measured against.
  const SurfaceMesh& surface() const;
  // The surface's bounding-box diagonal.
  double diagonal() const;
  // Largest distance from a vertex or a triangle centroid of `other` to this surface.
  double max_distance(const SurfaceMesh& other) const;
  // Two-sided sampled distance between this surface and `other` over this
  // surface's diagonal: relative_surface_distance(this surface, other).
  double relative_distance(const SurfaceMesh& other) const;

 private:
  friend class RoundDistance;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// SurfaceDistance::relative_distance for a sequence of surfaces that differ
// locally (the repair rounds), the same value each time but cheaper. It keeps
// the last surface's vertices and triangles, each with its sample's distance
// to the input, and its triangles in a grid; a new surface is compared with
// the last (in order first, by hash where that fails), so only what came or
// went is measured or moved. An input sample keeps the distance to its closest
// triangle as a bound while that triangle stays, so only samples whose
// triangle went and those whose bound exceeds the largest exact distance are
// queried again. `input` must outlive this. Threads may share it: one
// measure runs at a time.
class RoundDistance {
 public:
  explicit RoundDistance(const SurfaceDistance& input);
  ~RoundDistance();
  RoundDistance(RoundDistance&&) noexcept;
  RoundDistance& operator=(RoundDistance&&) noexcept;

  double relative_distance(const SurfaceMesh& other);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Two-sided distance between two surfaces over `a`'s bounding-box diagonal:
// the largest distance from a vertex or triangle centroid of either surface to
// the other surface (a sampled Hausdorff distance), through SurfaceDistance's grids.
double relative_surface_distance(const SurfaceMesh& a, const SurfaceMesh& b);

}  // namespace hexsort
