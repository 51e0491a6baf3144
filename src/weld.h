// Welding of cracks: exporters that tessellate each CAD face on its own may
// write a shared edge's vertices twice, a few float steps apart, or divide it
// differently on its two sides (T-junctions), so the surface reads as open
// along that edge. Vertices are merged only when exactly equal (io.h); this
// closes such cracks when the user asks for it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "types.h"

namespace hexsort {

struct WeldInfo {
  double tolerance = 0;       // as asked
  int open_edges_before = 0;  // edges of one triangle
  int open_edges_after = 0;
  int merged_vertices = 0;    // vertices merged into another (then unused)
  int dropped_triangles = 0;  // triangles that lost a corner to a merge
  int split_edges = 0;        // open edges split at T-junctions
  int t_junction_vertices = 0;  // the vertices they were split at
  // The search for T-junctions gave up (long open edges packed close, as in a
  // soup of triangles): no edge was split in that pass.
  bool t_junction_search_stopped = false;
};

// Merges every vertex of an open edge (an edge of one triangle) into the
// open-edge vertex of smallest index within `tolerance` of it (Euclidean),
// unless an edge joins the two. A vertex keeps its place only by being the one
// merged into, so every vertex stays an input point, and the distances are to
// that vertex, never chained. Vertices on no open edge are never touched.
// Triangles left with a repeated corner are dropped.
// Then each open edge that open-edge vertices lie on, within `tolerance` of it
// and farther than that from its ends, is split at them (a T-junction: one
// side divides the edge where the other does not): its triangle becomes a fan
// around its third corner, never one that turns a triangle over or repeats an
// edge. No vertex moves and none is added. The search gives up after
// `search_limit` candidate edges in a pass (long open edges packed close, as
// in a soup of triangles, put thousands beside every vertex), and then splits
// nothing in that pass (WeldInfo::t_junction_search_stopped).
// A tolerance of 0 or a closed surface returns the surface as it is.
// Deterministic: the result depends only on the input's numbering.
inline constexpr std::int64_t kWeldSearchLimit = 100'000'000;  // candidate edges, in all
SurfaceMesh weld_open_edges(SurfaceMesh mesh, double tolerance, WeldInfo* info = nullptr,
                            std::int64_t search_limit = kWeldSearchLimit);

// The smallest tolerance that gives every open-edge vertex a partner to weld
// with (another such vertex, or an open edge it lies on as above), when that
// is at most `limit`; none when there is no open edge or a vertex has no
// partner within `limit` (a hole, not a crack). A T-junction whose vertex is
// exactly on the edge has width 0.
std::optional<double> crack_width(const SurfaceMesh& mesh, double limit);

}  // namespace hexsort
