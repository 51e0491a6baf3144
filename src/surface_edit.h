// Local edits of a closed surface for the repair stage: edge flip, half-edge
// collapse and edge split, each checked so that it keeps the surface closed,
// manifold and unfolded, never leaves the surface it edits by more than a
// tolerance nor (when given one) the input surface by more than a limit, and
// never crosses or bends a feature edge.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <map>
#include <span>
#include <string>
#include <unordered_set>
#include <vector>

#include "types.h"

namespace hexsort {

class SurfaceDistance;  // resize.h

struct EditOptions {
  // Largest distance an edit may move the surface (a removed vertex from the
  // triangles replacing it, a flipped edge from its old diagonal); absolute,
  // callers scale it to the part (e.g. 5e-4 × bounding-box diagonal).
  double tolerance = 0.0;
  // Largest angle, in degrees, a triangle's normal may turn in an edit.
  double max_normal_turn_degrees = 30.0;
  // The input surface, in the frame of the edited one, or nullptr (no check).
  // The tolerance alone compares each edit with the surface it edits, so the
  // moves of repeated edits add up; with `input`, the points an edit creates
  // (centroids of its new triangles, midpoints of its new edges, a split's new
  // vertex) must also lie within `input_limit` (absolute) of the input.
  const SurfaceDistance* input = nullptr;
  double input_limit = 0.0;
};

// Each vertex's triangles, all in one pool: a vertex's list grows in place up
// to its room, then moves to the pool's end with twice the room. An editor is
// made for every trial edit of the repair, and per-vertex vectors cost one
// allocation or more per vertex each time (rocker: 6.8 million in one analysis).
// Lists keep their order as vectors would.
class FanPool {
 public:
  // Triangle f listed, in triangle order, under each of its vertices.
  void build(const std::vector<Tri>& triangles, std::size_t num_vertices);
  int size() const { return static_cast<int>(lists_.size()); }
  // Invalidated by the next push_back or assign.
  std::span<const int> operator[](int v) const {
    return {pool_.data() + lists_[v].start, static_cast<std::size_t>(lists_[v].size)};
  }
  void push_back(int v, int f);
  void remove(int v, int f);  // every f in v's list, the others' order kept
  void clear(int v) { lists_[v].size = 0; }
  int add_vertex();  // a new vertex with no triangle; returns it
  void assign(int v, std::initializer_list<int> fs);

 private:
  struct List {
    int start = 0, size = 0, room = 0;
  };
  std::vector<int> pool_;
  std::vector<List> lists_;
};

// The edge keys (geometry.h edge_key) `keys` renumbered by `map` (old vertex
// → new, -1: gone); a key with a gone vertex is dropped.
std::unordered_set<std::uint64_t> renumbered_edge_keys(
    const std::unordered_set<std::uint64_t>& keys, const std::vector<int>& map);

class SurfaceEditor {
 public:
  // `features`: edge keys (geometry.h edge_key) of the feature edges; they are
  // never flipped, only collapsed along themselves, and their corners stay.
  // A key naming no vertex of `mesh` is a caller's bug: std::logic_error.
  SurfaceEditor(const SurfaceMesh& mesh, std::unordered_set<std::uint64_t> features,
                const EditOptions& options);

  // Replaces edge (a, b) of triangles (a, b, c), (b, a, d) by (c, d).
  bool flip(int a, int b);
  // Removes vertex `from`, moving its triangles onto `to` (a neighbour). `to`
  // keeps its position, so no vertex ever leaves the surface.
  bool collapse(int from, int to);
  // Inserts the midpoint of edge (a, b), splitting its two triangles.
  bool split(int a, int b);
  // Splits, longest first, the edges between `region` vertices longer than
  // `max_length`, again on the new ones, for at most `passes` passes; the new
  // midpoints join `region`. Refinement needs no lock: a midpoint split is
  // valid whatever was split before. Locked vertices are left alone (another
  // edit of the batch owns them). Returns the number of splits.
  int refine(std::vector<int>& region, double max_length, int passes);

  // Vertices touched by an edit are locked until result(): edits of one batch
  // stay apart, so each sees the surface as it was.
  bool locked(int v) const { return locked_[v] != 0; }
  // Keeps every edit of this batch off vertex v.
  void lock(int v) {
    if (vertex(v)) locked_[v] = 1;
  }
  // The third vertex of the triangle that uses the directed edge (a, b), or -1.
  int opposite(int a, int b) const;
  int edits() const { return edits_; }
  // Collapses refused so far, by the check that refused them ("locked",
  // "corner", "off_feature_line", "link_condition", "thin_triangle",
  // "normal_turn", "distance", "feature_fold", "input_distance").
  const std::map<std::string, int>& collapse_refusals() const { return refusals_; }
  const Vec3& position(int v) const { return mesh_.vertices[v]; }

  // The edited surface, compacted (removed vertices dropped, order kept), and
  // its feature edges renumbered alike. `vertex_map`, when given, receives the
  // new index of every vertex of the surface the editor was given (-1: removed).
  SurfaceMesh result(std::unordered_set<std::uint64_t>* features = nullptr,
                     std::vector<int>* vertex_map = nullptr) const;

 private:
  bool refuse(const char* reason) {
    ++refusals_[reason];
    return false;
  }
  bool vertex(int v) const { return v >= 0 && v < fans_.size(); }
  bool is_feature(int a, int b) const;
  // Every point within options_.input_limit of options_.input (true without one).
  bool near_input(std::initializer_list<Vec3> points) const;
  // The triangles (a, b, c) and (b, a, d) of edge (a, b); false when either is missing.
  bool edge_triangles(int a, int b, int& fab, int& fba, int& c, int& d) const;
  int feature_degree(int v) const;
  std::vector<int> ring(int v) const;  // neighbouring vertices

  SurfaceMesh mesh_;
  std::unordered_set<std::uint64_t> features_;
  EditOptions options_;
  FanPool fans_;               // triangles around each vertex (alive only)
  std::vector<char> alive_;    // per triangle
  std::vector<char> removed_;  // per vertex
  std::vector<char> locked_;   // per vertex
  std::vector<int> feature_count_;
  int input_vertices_ = 0;  // vertices of the surface given (splits append more)
  int edits_ = 0;
  std::map<std::string, int> refusals_;
};

// Lawson flips towards a locally Delaunay surface triangulation: every
// non-feature edge whose opposite angles sum above π is flipped when the flip
// passes SurfaceEditor's checks; repeated until nothing flips or `max_passes`.
// A Delaunay-like surface gives the tetrahedralization no flat 12-tets to make
// between coplanar triangles (paper 4.2.1–4.2.2). Returns the number of flips.
int flip_to_surface_delaunay(SurfaceMesh& mesh, std::unordered_set<std::uint64_t>& features,
                             const EditOptions& options, int max_passes = 50);

// Unsigned dihedral turn, in degrees, between the normals of two triangles.
double normal_turn_degrees(const Vec3& n0, const Vec3& n1);

}  // namespace hexsort
