// Stage 2: isotropic re-meshing with protected feature edges and the sampled
// surface distance. The second (and last) translation unit that includes CGAL.
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <functional>
#include <future>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "geometry.h"
#include "resize.h"
#include "surface.h"

namespace hexsort {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using Mesh = CGAL::Surface_mesh<Point>;
using VertexIndex = Mesh::Vertex_index;
using EdgeIndex = Mesh::Edge_index;

using TriangleList = std::vector<Triangle>;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, TriangleList::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

Point point(const Vec3& p) { return {p[0], p[1], p[2]}; }

double bbox_diagonal(const SurfaceMesh& m) {
  if (m.vertices.empty()) return 0;
  Vec3 lo = m.vertices[0], hi = lo;
  for (const Vec3& p : m.vertices)
    for (std::size_t d = 0; d < 3; ++d) {
      lo[d] = std::min(lo[d], p[d]);
      hi[d] = std::max(hi[d], p[d]);
    }
  double s = 0;
  for (std::size_t d = 0; d < 3; ++d) s += (hi[d] - lo[d]) * (hi[d] - lo[d]);
  return std::sqrt(s);
}

TriangleList triangles(const SurfaceMesh& m) {
  TriangleList list;
  list.reserve(m.triangles.size());
  for (const Tri& t : m.triangles)
    list.emplace_back(point(m.vertices[static_cast<std::size_t>(t[0])]),
                      point(m.vertices[static_cast<std::size_t>(t[1])]),
                      point(m.vertices[static_cast<std::size_t>(t[2])]));
  return list;
}

// The exact vertex positions and triangles (corner positions, sorted) of a
// surface. A sample of another surface on one of these is at distance 0 from
// it, so the part two surfaces share — most of it between repair rounds —
// needs no query.
using Corners = std::array<Vec3, 3>;
struct ValueHash {
  template <std::size_t N>
  std::size_t operator()(const std::array<double, N>& x) const {
    return static_cast<std::size_t>(coordinates_hash(x));
  }
  std::size_t operator()(const Corners& c) const {
    return ((*this)(c[0]) * 1000003u ^ (*this)(c[1])) * 1000003u ^ (*this)(c[2]);
  }
};
// A set of exact positions, open addressing with linear probing: the
// distances look up every vertex and triangle of a whole surface each time,
// where std::unordered_set's node per key costs more than the lookups.
template <class Key>
class PositionSet {
 public:
  void reserve(std::size_t n) {
    std::size_t capacity = 16;
    while (capacity < 2 * n) capacity *= 2;
    if (capacity > slots_.size()) rehash(capacity);
  }
  void insert(const Key& key) {
    if (2 * (size_ + 1) > slots_.size()) rehash(std::max<std::size_t>(16, 2 * slots_.size()));
    std::size_t i = ValueHash{}(key) & (slots_.size() - 1);
    for (; used_[i]; i = (i + 1) & (slots_.size() - 1))
      if (slots_[i] == key) return;
    used_[i] = 1;
    slots_[i] = key;
    ++size_;
  }
  bool count(const Key& key) const {
    if (slots_.empty()) return false;
    for (std::size_t i = ValueHash{}(key) & (slots_.size() - 1); used_[i];
         i = (i + 1) & (slots_.size() - 1))
      if (slots_[i] == key) return true;
    return false;
  }

 private:
  void rehash(std::size_t capacity) {
    std::vector<Key> old_slots = std::move(slots_);
    std::vector<char> old_used = std::move(used_);
    slots_.assign(capacity, Key{});
    used_.assign(capacity, 0);
    size_ = 0;
    for (std::size_t i = 0; i < old_slots.size(); ++i)
      if (old_used[i]) insert(old_slots[i]);
  }
  std::vector<Key> slots_;
  std::vector<char> used_;
  std::size_t size_ = 0;
};

struct Keys {
  PositionSet<Vec3> vertices;
  PositionSet<Corners> triangles;
};

Corners corners(const SurfaceMesh& m, const Tri& t) {
  Corners c{m.vertices[static_cast<std::size_t>(t[0])], m.vertices[static_cast<std::size_t>(t[1])],
            m.vertices[static_cast<std::size_t>(t[2])]};
  std::sort(c.begin(), c.end());
  return c;
}

Keys keys(const SurfaceMesh& m) {
  Keys k;
  k.triangles.reserve(m.triangles.size());
  k.vertices.reserve(m.vertices.size());
  for (const Tri& t : m.triangles) {
    k.triangles.insert(corners(m, t));
    for (int v : t) k.vertices.insert(m.vertices[static_cast<std::size_t>(v)]);
  }
  return k;
}

// The vertices and triangle centroids of `from` that are not on `on` (the
// keys of the other surface) by construction.
std::vector<Vec3> samples(const SurfaceMesh& from, const Keys* on) {
  std::vector<Vec3> out;
  for (const Vec3& p : from.vertices)
    if (!on || !on->vertices.count(p)) out.push_back(p);
  for (const Tri& t : from.triangles) {
    if (on && on->triangles.count(corners(from, t))) continue;
    Vec3 c{0, 0, 0};
    for (int v : t)
      for (std::size_t d = 0; d < 3; ++d) c[d] += from.vertices[static_cast<std::size_t>(v)][d] / 3;
    out.push_back(c);
  }
  return out;
}

// Largest distance from `points` to the surface held by `tree`. Many points
// are split between two threads: the first query, made before, builds what
// the tree builds lazily, later ones only read it, and the largest value is
// the same whichever half finds it.
double farthest(const std::vector<Vec3>& points, const Tree& tree) {
  if (tree.empty()) return 0;
  const auto worst_of = [&](std::size_t begin, std::size_t end) {
    double worst = 0;
    for (std::size_t i = begin; i < end; ++i)
      worst = std::max(worst, tree.squared_distance(point(points[i])));
    return worst;
  };
  const std::size_t n = points.size();
  if (n < 20000) return std::sqrt(worst_of(0, n));
  const double start = worst_of(0, 1);
  std::future<double> first = std::async(std::launch::async, worst_of, 1, n / 2);
  const double second = worst_of(n / 2, n);
  return std::sqrt(std::max({start, first.get(), second}));
}

std::string number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}

// A share of the diagonal as a percentage with two significant digits, for reasons.
std::string percent(double share) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2g%%", 100 * share);
  return buf;
}

// The re-meshing proper, on a validated surface. Exceptions are left to the caller.
Result<SurfaceMesh> remesh(const SurfaceMesh& in, const FeatureEdges& features, double target,
                           int iterations) {
  Mesh mesh;
  mesh.reserve(static_cast<Mesh::size_type>(in.vertices.size()),
               static_cast<Mesh::size_type>(in.triangles.size() * 3 / 2),
               static_cast<Mesh::size_type>(in.triangles.size()));
  for (const Vec3& p : in.vertices) mesh.add_vertex(point(p));
  for (std::size_t t = 0; t < in.triangles.size(); ++t) {
    const Tri& f = in.triangles[t];
    const Mesh::Face_index face = mesh.add_face(VertexIndex(static_cast<Mesh::size_type>(f[0])),
                                                VertexIndex(static_cast<Mesh::size_type>(f[1])),
                                                VertexIndex(static_cast<Mesh::size_type>(f[2])));
    if (face == Mesh::null_face())
      return Status::Internal("re-meshing: triangle " + std::to_string(t) +
                              " does not fit a manifold half-edge mesh");
  }

  auto edge_constrained = mesh.add_property_map<EdgeIndex, bool>("e:feature", false).first;
  auto vertex_constrained = mesh.add_property_map<VertexIndex, bool>("v:feature", false).first;
  std::vector<EdgeIndex> feature_edges;
  feature_edges.reserve(features.edges.size());
  for (const auto& [a, b] : features.edges) {
    const Mesh::Halfedge_index h = mesh.halfedge(VertexIndex(static_cast<Mesh::size_type>(a)),
                                                 VertexIndex(static_cast<Mesh::size_type>(b)));
    if (h == Mesh::null_halfedge())
      return Status::Internal("re-meshing: feature edge (" + std::to_string(a) + ", " +
                              std::to_string(b) + ") is not an edge of the surface");
    feature_edges.push_back(mesh.edge(h));
    edge_constrained[mesh.edge(h)] = true;
  }

  // Protected constraints must not exceed 4/3 of the target: split them at
  // their midpoints first (the pieces inherit the constraint; the geometry
  // does not change, a midpoint of a feature edge lies on it).
  const double high = 4.0 / 3.0 * target;
  PMP::split_long_edges(feature_edges, high, mesh,
                        CGAL::parameters::edge_is_constrained_map(edge_constrained));
  // Every vertex on a feature edge, corners included, stays where it is.
  for (EdgeIndex e : mesh.edges()) {
    if (!edge_constrained[e]) continue;
    vertex_constrained[mesh.vertex(e, 0)] = true;
    vertex_constrained[mesh.vertex(e, 1)] = true;
  }

  // The default face patches are the components bounded by the constrained
  // edges; every moved or new vertex is projected onto its own patch of the
  // input, copied by the remesher before the first pass.
  PMP::isotropic_remeshing(faces(mesh), target, mesh,
                           CGAL::parameters::number_of_iterations(
                               static_cast<unsigned int>(std::max(1, iterations)))
                               .edge_is_constrained_map(edge_constrained)
                               .vertex_is_constrained_map(vertex_constrained)
                               .protect_constraints(true));

  // Back to indexed triangles, vertices and faces in the mesh's (deterministic) order.
  SurfaceMesh out;
  std::vector<int> index(mesh.num_vertices(), -1);  // used and removed slots
  out.vertices.reserve(mesh.number_of_vertices());
  for (VertexIndex v : mesh.vertices()) {
    index[static_cast<std::size_t>(v)] = static_cast<int>(out.vertices.size());
    const Point& p = mesh.point(v);
    out.vertices.push_back({p.x(), p.y(), p.z()});
  }
  out.triangles.reserve(mesh.number_of_faces());
  for (Mesh::Face_index f : mesh.faces()) {
    Tri tri{};
    int k = 0;
    for (VertexIndex v : mesh.vertices_around_face(mesh.halfedge(f))) {
      if (k == 3) return Status::Internal("re-meshing produced a face that is not a triangle");
      tri[static_cast<std::size_t>(k++)] = index[static_cast<std::size_t>(v)];
    }
    if (k != 3) return Status::Internal("re-meshing produced a face that is not a triangle");
    out.triangles.push_back(tri);
  }
  return out;
}

Result<SurfaceMesh> resize(const SurfaceMesh& in, const ResizeOptions& options, ResizeInfo* info) {
  const auto start = std::chrono::steady_clock::now();
  ResizeInfo r;
  r.input_vertices = in.vertices.size();
  r.input_triangles = in.triangles.size();
  r.stats = measure_sizing(in, options.feature_angle_degrees);
  const ResizeDecision decision = decide_resize(r.stats, options);
  r.reason = decision.reason;
  const FeatureEdges features = find_feature_edges(in, options.feature_angle_degrees);
  r.feature_edges = static_cast<int>(features.edges.size());
  r.corners = features.num_corners();
  const FeatureEdges kept = options.protect_angle_degrees > 0 &&
                                    options.protect_angle_degrees != options.feature_angle_degrees
                                ? find_feature_edges(in, options.protect_angle_degrees)
                                : features;

  SurfaceMesh out;
  if (decision.resize) {
    if (!(decision.target_size > 0) || !std::isfinite(decision.target_size))
      return Status::Usage("re-meshing needs a positive target size, not " +
                           std::to_string(decision.target_size));
    // A size that would need far more triangles than the budget is a mistake
    // (a size in the wrong unit), not a wish: refuse it rather than run for hours.
    const double needed = r.stats.area / (0.4330127018922193 * decision.target_size *
                                          decision.target_size);
    if (options.max_triangles > 0 && needed > 25.0 * static_cast<double>(options.max_triangles))
      return Status::Usage("re-meshing at size " + std::to_string(decision.target_size) +
                           " would need more than " +
                           std::to_string(25 * options.max_triangles) + " triangles");
    // One pass: re-mesh with `protect` fixed, then validate.
    auto pass = [&](const FeatureEdges& protect) -> Result<SurfaceMesh> {
      Result<SurfaceMesh> remeshed = remesh(in, protect, decision.target_size, options.iterations);
      if (!remeshed.ok()) return remeshed.status();
      ValidateOptions vo;
      vo.check_self_intersections = options.check_self_intersections;
      ValidateInfo vi;
      Result<SurfaceMesh> valid = validate_surface(std::move(remeshed.value()), vo, &vi);
      if (!valid.ok())
        return Status::Internal("re-meshing at size " + std::to_string(decision.target_size) +
                                " produced an invalid surface: " + valid.status().message());
      if (vi.reoriented)
        return Status::Internal("re-meshing reversed the orientation of the surface");
      return valid;
    };
    // The distance to the input is built on the other core while the
    // re-meshing, which runs on one, goes on.
    std::future<SurfaceDistance> building =
        std::async(std::launch::async, [&in] { return SurfaceDistance(in); });
    Result<SurfaceMesh> first = pass(kept);
    const SurfaceDistance to_input = building.get();
    if (!first.ok()) return first.status();
    out = std::move(first.value());
    r.protected_edges = static_cast<int>(kept.edges.size());
    r.hausdorff = to_input.relative_distance(out);
    // Most of the move is soft creases cut off (docs/resize.md): above half the
    // budget, a second pass pins those above 2/3 of the feature angle too,
    // unless they already were; the closer pass wins.
    const double budget = options.distance_budget_relative;
    const double protect_angle = options.protect_angle_degrees > 0 ? options.protect_angle_degrees
                                                                   : options.feature_angle_degrees;
    const double retry_angle = 2.0 / 3.0 * options.feature_angle_degrees;
    if (budget > 0 && r.hausdorff > 0.5 * budget && retry_angle < protect_angle) {
      const FeatureEdges more = find_feature_edges(in, retry_angle);
      Result<SurfaceMesh> second = pass(more);
      // A second pass that fails validation is no worse than none: the first stands.
      const double h = second.ok() ? to_input.relative_distance(*second) : r.hausdorff;
      if (second.ok() && h < r.hausdorff) {
        r.reason += "; re-meshed again with the creases above " + number(retry_angle) +
                    " deg protected (the first pass moved the surface by " + percent(r.hausdorff) +
                    " of the diagonal)";
        out = std::move(second.value());
        r.hausdorff = h;
        r.protected_edges = static_cast<int>(more.edges.size());
      }
    }
    bool kept_input = false;
    if (budget > 0 && r.hausdorff > budget) {
      const std::string moved = "re-meshing moved the surface by " + percent(r.hausdorff) +
                                " of the diagonal, above the " + percent(budget) + " budget";
      if (options.force) {
        // The size was asked for: keep it, but say what it costs.
        r.reason += "; " + moved;
      } else {
        r.reason = moved + ": kept the input";
        kept_input = true;
        r.hausdorff = 0;
        r.protected_edges = 0;
        out = in;
        r.output_feature_edges = r.feature_edges;
      }
    }
    if (!kept_input) {
      r.resized = true;
      r.target_size = decision.target_size;
      r.output_feature_edges =
          static_cast<int>(find_feature_edges(out, options.feature_angle_degrees).edges.size());
    }
  } else {
    out = in;
    r.output_feature_edges = r.feature_edges;
  }
  r.output_vertices = out.vertices.size();
  r.output_triangles = out.triangles.size();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (info) *info = std::move(r);
  return out;
}

}  // namespace

struct SurfaceDistance::Impl {
  SurfaceMesh surface;  // for the samples of the other direction
  Keys keys;
  TriangleList list;  // the tree points into it
  Tree tree;
  double diag = 0;
};

SurfaceDistance::SurfaceDistance(const SurfaceMesh& surface) : impl_(std::make_unique<Impl>()) {
  impl_->surface = surface;
  impl_->keys = keys(surface);
  impl_->diag = bbox_diagonal(surface);
  impl_->list = triangles(surface);
  impl_->tree.insert(impl_->list.begin(), impl_->list.end());
  if (!impl_->list.empty()) {
    // Built now, not at the first query: queries then leave the object as it is.
    impl_->tree.build();
    impl_->tree.accelerate_distance_queries();
  }
}

SurfaceDistance::~SurfaceDistance() = default;
SurfaceDistance::SurfaceDistance(SurfaceDistance&&) noexcept = default;
SurfaceDistance& SurfaceDistance::operator=(SurfaceDistance&&) noexcept = default;

double SurfaceDistance::operator()(const Vec3& p) const {
  if (impl_->tree.empty()) return 0;
  return std::sqrt(impl_->tree.squared_distance(point(p)));
}

double SurfaceDistance::diagonal() const {
  return impl_->diag;
}

double SurfaceDistance::max_distance(const SurfaceMesh& other) const {
  return farthest(samples(other, &impl_->keys), impl_->tree);
}

double SurfaceDistance::relative_distance(const SurfaceMesh& other) const {
  if (impl_->list.empty() || other.triangles.empty() || !(impl_->diag > 0)) return 0;
  const double there = max_distance(other);
  // The other direction needs a tree over `other` only for the samples of
  // this surface that `other` does not share.
  const Keys shared = keys(other);
  const std::vector<Vec3> back = samples(impl_->surface, &shared);
  double here = 0;
  if (!back.empty()) {
    const TriangleList list = triangles(other);
    Tree tree(list.begin(), list.end());
    tree.accelerate_distance_queries();
    here = farthest(back, tree);
  }
  return std::max(there, here) / impl_->diag;
}

struct RoundDistance::Impl {
  const SurfaceDistance::Impl* input = nullptr;
  // Squared distance to the input of every point of a surface seen so far.
  std::unordered_map<Vec3, double, ValueHash> to_input;
  // The input's own samples; per sample, a squared distance to the last
  // surface that is exact for its triangle `closest` (an upper bound once
  // other triangles come near), and whether `closest` is set.
  std::vector<Vec3> samples;
  std::vector<Corners> input_corners;  // per input triangle (the samples after its vertices)
  std::vector<double> bound;
  std::vector<Corners> closest;
  std::vector<char> known;
};

RoundDistance::RoundDistance(const SurfaceDistance& input) : impl_(std::make_unique<Impl>()) {
  impl_->input = input.impl_.get();
  impl_->samples = samples(impl_->input->surface, nullptr);
  const SurfaceMesh& in = impl_->input->surface;
  impl_->input_corners.reserve(in.triangles.size());
  for (const Tri& t : in.triangles) impl_->input_corners.push_back(corners(in, t));
  impl_->bound.assign(impl_->samples.size(), 0);
  impl_->closest.resize(impl_->samples.size());
  impl_->known.assign(impl_->samples.size(), 0);
}

RoundDistance::~RoundDistance() = default;
RoundDistance::RoundDistance(RoundDistance&&) noexcept = default;
RoundDistance& RoundDistance::operator=(RoundDistance&&) noexcept = default;

double RoundDistance::relative_distance(const SurfaceMesh& other) {
  const SurfaceDistance::Impl& in = *impl_->input;
  if (in.list.empty() || other.triangles.empty() || !(in.diag > 0)) return 0;
  // From `other` to the input: its samples off the input, each queried once ever.
  double there = 0;
  for (const Vec3& p : samples(other, &in.keys)) {
    auto [it, fresh] = impl_->to_input.try_emplace(p, 0.0);
    if (fresh) it->second = in.tree.squared_distance(point(p));
    there = std::max(there, it->second);
  }
  // From the input to `other`: samples on `other` are at 0 and skipped, as
  // relative_distance does; the rest keep their bound while its triangle stays.
  const Keys shared = keys(other);
  const std::size_t n = impl_->samples.size();
  const std::size_t num_vertices = in.surface.vertices.size();
  std::vector<std::size_t> stale, bounded;
  for (std::size_t i = 0; i < n; ++i) {
    const bool on_other = i < num_vertices
                              ? shared.vertices.count(impl_->samples[i]) > 0
                              : shared.triangles.count(impl_->input_corners[i - num_vertices]) > 0;
    if (on_other) continue;
    if (impl_->known[i] && shared.triangles.count(impl_->closest[i]))
      bounded.push_back(i);
    else
      stale.push_back(i);
  }
  double here = 0;
  if (!stale.empty() || !bounded.empty()) {
    const TriangleList list = triangles(other);
    Tree tree(list.begin(), list.end());
    tree.accelerate_distance_queries();
    const auto query = [&](std::size_t i) {
      const Point q = point(impl_->samples[i]);
      const auto [nearest, primitive] = tree.closest_point_and_primitive(q);
      const double d = CGAL::squared_distance(q, nearest);
      const Triangle& t = *primitive;
      Corners c;
      for (int k = 0; k < 3; ++k) c[k] = {t[k].x(), t[k].y(), t[k].z()};
      std::sort(c.begin(), c.end());
      impl_->bound[i] = d;
      impl_->closest[i] = c;
      impl_->known[i] = 1;
      return d;
    };
    for (std::size_t i : stale) here = std::max(here, query(i));
    // A bound at or below the largest exact distance cannot raise it: those
    // at or below it now never will (it only grows), so most go unsorted.
    std::erase_if(bounded, [&](std::size_t i) { return impl_->bound[i] <= here; });
    std::sort(bounded.begin(), bounded.end(), [&](std::size_t a, std::size_t b) {
      return impl_->bound[a] > impl_->bound[b] || (impl_->bound[a] == impl_->bound[b] && a < b);
    });
    for (std::size_t i : bounded) {
      if (impl_->bound[i] <= here) break;
      here = std::max(here, query(i));
    }
  }
  return std::sqrt(std::max(there, here)) / in.diag;
}

double relative_surface_distance(const SurfaceMesh& a, const SurfaceMesh& b) {
  return SurfaceDistance(a).relative_distance(b);
}

Result<SurfaceMesh> resize_surface(const SurfaceMesh& in, const ResizeOptions& options,
                                   ResizeInfo* info) {
  // CGAL reports failed preconditions and assertions by exceptions: none may
  // cross the public API.
  try {
    return resize(in, options, info);
  } catch (const std::exception& e) {
    return Status::Internal(std::string("re-meshing failed: ") + e.what());
  } catch (...) {
    return Status::Internal("re-meshing failed with an unknown error");
  }
}

}  // namespace hexsort
