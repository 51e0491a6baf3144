// Stage 2: re-sizing body by body (resize_bodies in resize.h). The CGAL work
// is resize_surface's; this splits the surface into its bodies and joins
// what each gives.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "geometry.h"
#include "resize.h"
#include "surface.h"
#include "text.h"
#include "union_find.h"

namespace hexsort {
namespace {

// The bodies shown by name in the reason; the rest are counted.
constexpr std::size_t kNamedBodies = 4;

// The edge-connected shells of a validated surface, numbered by their first
// triangle, each with its vertices in input order. A validated surface has
// no vertex on two shells (that would be a non-manifold vertex).
std::vector<SurfaceMesh> shells_of(const SurfaceMesh& mesh) {
  const std::size_t nt = mesh.triangles.size();
  UnionFind joined(nt);
  std::unordered_map<std::uint64_t, int> first_with;
  first_with.reserve(nt * 3 / 2 + 1);
  for (std::size_t t = 0; t < nt; ++t)
    for (int i = 0; i < 3; ++i) {
      const Tri& tri = mesh.triangles[t];
      const auto [it, inserted] =
          first_with.emplace(edge_key(tri[i], tri[(i + 1) % 3]), static_cast<int>(t));
      if (!inserted) joined.unite(static_cast<int>(t), it->second);
    }
  std::vector<int> number(nt, -1), shell_of(nt);
  int shells = 0;
  for (std::size_t t = 0; t < nt; ++t) {
    int& n = number[static_cast<std::size_t>(joined.find(static_cast<int>(t)))];
    if (n < 0) n = shells++;
    shell_of[t] = n;
  }
  std::vector<int> vertex_shell(mesh.vertices.size(), -1);
  for (std::size_t t = 0; t < nt; ++t)
    for (int v : mesh.triangles[t]) vertex_shell[static_cast<std::size_t>(v)] = shell_of[t];
  std::vector<SurfaceMesh> out(static_cast<std::size_t>(shells));
  std::vector<int> local(mesh.vertices.size(), -1);
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    if (vertex_shell[v] < 0) continue;
    SurfaceMesh& shell = out[static_cast<std::size_t>(vertex_shell[v])];
    local[v] = static_cast<int>(shell.vertices.size());
    shell.vertices.push_back(mesh.vertices[v]);
  }
  for (std::size_t t = 0; t < nt; ++t) {
    Tri tri = mesh.triangles[t];
    for (int& v : tri) v = local[static_cast<std::size_t>(v)];
    out[static_cast<std::size_t>(shell_of[t])].triangles.push_back(tri);
  }
  return out;
}

// An error of re-sizing with what it was re-sizing put before its message.
Status prefixed(const std::string& what, const Status& s) {
  const std::string message = what + s.message();
  return s.code() == ErrorCode::kUsage ? Status::Usage(message) : Status::Internal(message);
}

}  // namespace

Result<SurfaceMesh> resize_bodies(const SurfaceMesh& in, const ResizeOptions& options,
                                  ResizeInfo* info) {
  const auto start = std::chrono::steady_clock::now();
  const std::vector<SurfaceMesh> bodies = shells_of(in);
  // A size the user gave is one size for every body.
  if (bodies.size() < 2 || (options.force && options.target_size > 0))
    return resize_surface(in, options, info);
  ResizeOptions rule_forced = options;
  rule_forced.force = true;
  rule_forced.target_size = 0;
  ResizeInfo all;
  all.stats = measure_sizing(in, options.feature_angle_degrees);
  all.input_vertices = in.vertices.size();
  all.input_triangles = in.triangles.size();
  SurfaceMesh joined;
  std::string reasons;
  double farthest = 0;  // the largest body's distance to its input, in model units
  for (std::size_t b = 0; b < bodies.size(); ++b) {
    const SurfaceMesh& body = bodies[b];
    const SizingStats stats = measure_sizing(body, options.feature_angle_degrees);
    const double rule_size = decide_resize(stats, rule_forced).target_size;
    ResizeOptions own = options;
    if (options.force) own.target_size = rule_size * options.size_scale;
    ResizeInfo got;
    Result<SurfaceMesh> out = resize_surface(body, own, &got);
    if (!out.ok()) {
      if (options.force) return prefixed("body " + std::to_string(b) + ": ", out.status());
      got = ResizeInfo{};
      got.reason = "re-meshing failed, kept: " + out.status().message();
    }
    if (out.ok() && !got.resized && kept_too_fine(stats, options)) ++all.kept_too_fine_bodies;
    const SurfaceMesh& kept = got.resized ? out.value() : body;
    append_surface(joined, kept);
    all.body_rule_sizes.push_back(rule_size);
    all.body_areas.push_back(stats.area);
    all.body_sizes.push_back(got.resized ? got.target_size : 0.0);
    all.feature_edges += got.feature_edges;
    all.protected_edges += got.protected_edges;
    all.output_feature_edges += got.output_feature_edges;
    all.corners += got.corners;
    all.too_fine = all.too_fine || got.too_fine;
    if (got.resized) {
      all.resized = true;
      farthest = std::max(farthest, got.hausdorff * stats.diagonal);
    }
    if (b < kNamedBodies) {
      reasons += (b ? "; body " : "body ") + std::to_string(b) + " (" +
                 std::to_string(body.triangles.size()) + " triangles) " +
                 (got.resized ? "at size " + g_text(got.target_size) : std::string("kept")) + ": " +
                 got.reason;
    }
  }
  if (bodies.size() > kNamedBodies)
    reasons += "; and " + std::to_string(bodies.size() - kNamedBodies) + " more";
  int a = -1, b = -1;
  if (all.resized && options.check_self_intersections && find_self_intersection(joined, &a, &b)) {
    // Bodies close together may be re-meshed into one another at their own sizes.
    const std::string why = "the bodies re-meshed one by one intersect each other";
    if (options.force) return Status::Internal(why);
    Result<SurfaceMesh> whole = resize_surface(in, options, info);
    if (!whole.ok()) return prefixed(why + ", and re-sized as one surface: ", whole.status());
    if (info) info->reason = why + ", so re-sized as one surface: " + info->reason;
    return whole;
  }
  all.reason = "each of the " + std::to_string(bodies.size()) + " bodies by itself: " + reasons;
  all.output_vertices = all.resized ? joined.vertices.size() : in.vertices.size();
  all.output_triangles = all.resized ? joined.triangles.size() : in.triangles.size();
  all.hausdorff = all.stats.diagonal > 0 ? farthest / all.stats.diagonal : 0;
  // The size of the largest body by area (0 when it was kept).
  all.target_size = all.body_sizes[static_cast<std::size_t>(
      std::max_element(all.body_areas.begin(), all.body_areas.end()) - all.body_areas.begin())];
  all.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const bool resized = all.resized;
  if (info) *info = std::move(all);
  if (!resized) return in;
  return joined;
}

}  // namespace hexsort
