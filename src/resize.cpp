// Stage 2: the automatic re-sizing rule and the statistics it reads. No CGAL
// here; the re-meshing itself is in resize_cgal.cpp.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <unordered_map>
#include <vector>

#include "geometry.h"
#include "resize.h"

namespace hexsort {
namespace {

// The rule's thresholds; docs/resize.md gives the measurements behind them.
constexpr double kMaxEdgeRatio = 3.0;        // p90 / p10 of the edge lengths
constexpr double kSkinnyAngle = 15.0;        // degrees
constexpr double kMaxSkinnyShare = 0.05;     // of the triangles
constexpr double kAmbiguousBand = 2.0 / 3.0;  // of the feature angle
constexpr double kMaxAmbiguousShare = 5e-4;  // of the edges
constexpr double kCocircularDegrees = 0.5;   // |opposite angles' sum - 180| of a tie
constexpr double kCurvedDegrees = 1.0;       // a quad's outer edge turning more is on a curved face
constexpr double kMaxCocircularShare = 0.05;  // of the edges

double percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0;
  const auto i = static_cast<std::size_t>(q * static_cast<double>(sorted.size() - 1) + 0.5);
  return sorted[std::min(i, sorted.size() - 1)];
}

double angle_degrees(const Vec3& u, const Vec3& v) {
  const Vec3 c = cross(u, v);
  return std::atan2(std::sqrt(dot(c, c)), dot(u, v)) * (180.0 / std::numbers::pi);
}

// The size of a too fine surface (ResizeOptions::fine_triangles), 0 when it is not.
double fine_size(const SizingStats& s, const ResizeOptions& o) {
  if (o.fine_triangles == 0 || s.triangles <= o.fine_triangles || !(s.area > 0)) return 0;
  return std::sqrt(2.0 * s.area / (kUnitTriangleArea * static_cast<double>(o.fine_triangles)));
}

}  // namespace

SizingStats measure_sizing(const SurfaceMesh& mesh, double feature_angle_degrees) {
  SizingStats s;
  s.triangles = mesh.triangles.size();
  if (mesh.vertices.empty() || mesh.triangles.empty()) return s;
  const auto P = [&](int v) -> const Vec3& { return mesh.vertices[static_cast<std::size_t>(v)]; };

  Vec3 lo = mesh.vertices[0], hi = lo;
  for (const Vec3& p : mesh.vertices)
    for (std::size_t d = 0; d < 3; ++d) {
      lo[d] = std::min(lo[d], p[d]);
      hi[d] = std::max(hi[d], p[d]);
    }
  s.diagonal = std::sqrt(dot(sub(hi, lo), sub(hi, lo)));

  // Each undirected edge once (from the triangle that has it as u < w, or the
  // only one), with the two triangles' normals for the dihedral angle.
  std::unordered_map<std::uint64_t, std::array<int, 2>> sides;
  sides.reserve(mesh.triangles.size() * 3 / 2 + 1);
  std::vector<Vec3> normal(mesh.triangles.size());
  std::size_t skinny = 0;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Tri& f = mesh.triangles[t];
    const Vec3 &a = P(f[0]), &b = P(f[1]), &c = P(f[2]);
    normal[t] = cross(sub(b, a), sub(c, a));
    s.area += 0.5 * std::sqrt(dot(normal[t], normal[t]));
    const double smallest = std::min({angle_degrees(sub(b, a), sub(c, a)),
                                      angle_degrees(sub(c, b), sub(a, b)),
                                      angle_degrees(sub(a, c), sub(b, c))});
    skinny += smallest < kSkinnyAngle ? 1 : 0;
    for (int i = 0; i < 3; ++i) {
      auto [it, inserted] = sides.try_emplace(
          edge_key(f[static_cast<std::size_t>(i)], f[static_cast<std::size_t>((i + 1) % 3)]),
          std::array<int, 2>{static_cast<int>(t), -1});
      if (!inserted) it->second[1] = static_cast<int>(t);
    }
  }
  s.skinny_share = static_cast<double>(skinny) / static_cast<double>(mesh.triangles.size());

  // An edge whose quad (its two triangles) is cocircular, the opposite angles
  // summing to 180 degrees, where a neighbouring edge of the quad turns
  // smoothly: a parametric grid on a curved face (a torus as u-v quads, each
  // an isosceles trapezoid). Every such quad is a tie of the Delaunay mesh, on
  // planar faces harmless, on curved ones not: tori so exported sort with
  // captive patches and tiny prisms, and clean once re-meshed.
  const auto turn_at = [&](int a, int b) {
    const auto it = sides.find(edge_key(a, b));
    if (it == sides.end() || it->second[1] < 0) return 0.0;
    return angle_degrees(normal[static_cast<std::size_t>(it->second[0])],
                         normal[static_cast<std::size_t>(it->second[1])]);
  };
  const auto opposite = [&](int t, int a, int b) {
    for (int v : mesh.triangles[static_cast<std::size_t>(t)])
      if (v != a && v != b) return v;
    return a;
  };
  const auto cocircular_on_curved_face = [&](std::uint64_t key, const std::array<int, 2>& tris) {
    const int a = edge_key_first(key), b = edge_key_second(key);
    const int c = opposite(tris[0], a, b), d = opposite(tris[1], a, b);
    const double sum = angle_degrees(sub(P(a), P(c)), sub(P(b), P(c))) +
                       angle_degrees(sub(P(a), P(d)), sub(P(b), P(d)));
    if (!(std::abs(sum - 180.0) < kCocircularDegrees)) return false;
    for (const auto& [x, y] : {std::pair{a, c}, {c, b}, {b, d}, {d, a}}) {
      const double t = turn_at(x, y);
      if (t > kCurvedDegrees && t <= feature_angle_degrees) return true;
    }
    return false;
  };

  std::vector<double> lengths;
  lengths.reserve(sides.size());
  std::size_t ambiguous = 0, cocircular = 0;
  const double band_low = kAmbiguousBand * feature_angle_degrees;
  for (const auto& [key, tris] : sides) {
    lengths.push_back(std::sqrt(dot(sub(P(edge_key_first(key)), P(edge_key_second(key))),
                                    sub(P(edge_key_first(key)), P(edge_key_second(key))))));
    if (tris[1] < 0) continue;
    const double turn = angle_degrees(normal[static_cast<std::size_t>(tris[0])],
                                      normal[static_cast<std::size_t>(tris[1])]);
    ambiguous += turn > band_low && turn <= feature_angle_degrees ? 1 : 0;
    cocircular += cocircular_on_curved_face(key, tris) ? 1 : 0;
  }
  std::sort(lengths.begin(), lengths.end());
  s.edges = lengths.size();
  s.edge_p10 = percentile(lengths, 0.1);
  s.edge_p50 = percentile(lengths, 0.5);
  s.edge_p90 = percentile(lengths, 0.9);
  s.ambiguous_share = static_cast<double>(ambiguous) / static_cast<double>(s.edges);
  s.cocircular_share = static_cast<double>(cocircular) / static_cast<double>(s.edges);

  const FeatureEdges features = find_feature_edges(mesh, feature_angle_degrees);
  s.dangling_feature_ends =
      static_cast<int>(std::count(features.degree.begin(), features.degree.end(), 1));
  s.feature_edges = static_cast<int>(features.edges.size());
  std::vector<double> feature_lengths;
  feature_lengths.reserve(features.edges.size());
  for (const auto& [a, b] : features.edges)
    feature_lengths.push_back(std::sqrt(dot(sub(P(a), P(b)), sub(P(a), P(b)))));
  std::sort(feature_lengths.begin(), feature_lengths.end());
  s.feature_p50 = percentile(feature_lengths, 0.5);
  return s;
}

ResizeDecision decide_resize(const SizingStats& s, const ResizeOptions& o) {
  ResizeDecision d;
  bool kept_by_the_rule = false;  // re-meshed only as too fine (ResizeOptions::too_fine_when_kept)
  if (o.force) {
    d.reason = "forced";
  } else if (s.edge_p10 > 0 && s.edge_p90 > kMaxEdgeRatio * s.edge_p10) {
    d.reason = "uneven edge lengths (p90/p10 = " + std::to_string(s.edge_p90 / s.edge_p10) + ")";
  } else if (s.skinny_share > kMaxSkinnyShare) {
    d.reason = "skinny triangles (" + std::to_string(100 * s.skinny_share) + "% below 15 deg)";
  } else if (s.ambiguous_share > kMaxAmbiguousShare) {
    d.reason = "ambiguous dihedral angles (" + std::to_string(100 * s.ambiguous_share) +
               "% of the edges just below the feature angle)";
  } else if (s.dangling_feature_ends > 0) {
    d.reason = "feature lines ending inside faces (" + std::to_string(s.dangling_feature_ends) +
               " ends)";
  } else if (s.cocircular_share > kMaxCocircularShare) {
    d.reason = "a grid on curved faces (" + std::to_string(100 * s.cocircular_share) +
               "% of the edges between cocircular triangles)";
  } else {
    d.reason = "not needed";
    if (!o.too_fine_when_kept || fine_size(s, o) <= 0) return d;
    kept_by_the_rule = true;
    d.reason = "kept by the rule";
  }
  d.resize = true;
  if (o.target_size > 0) {
    d.target_size = o.target_size;
    return d;
  }
  d.target_size = s.edge_p50;
  if (s.feature_p50 > 0) d.target_size = std::min(d.target_size, s.feature_p50);

  // Never aim above the triangle budget.
  if (o.max_triangles > 0 && s.area > 0) {
    const double smallest =
        std::sqrt(s.area / (kUnitTriangleArea * static_cast<double>(o.max_triangles)));
    d.target_size = std::max(d.target_size, smallest);
  }
  if (const double h = o.force ? 0 : fine_size(s, o); h > d.target_size) {
    d.too_fine = true;
    d.target_size = h;
    d.reason += "; too fine (" + std::to_string(s.triangles) + " triangles, above " +
                std::to_string(o.fine_triangles) + ")";
  } else if (kept_by_the_rule) {
    // The limit's size is no coarser than its own edges: nothing to re-mesh for.
    d = ResizeDecision{};
    d.reason = "not needed";
  }
  return d;
}

bool kept_too_fine(const SizingStats& stats, const ResizeOptions& options) {
  if (options.force || options.too_fine_when_kept || decide_resize(stats, options).resize)
    return false;
  ResizeOptions asked = options;
  asked.too_fine_when_kept = true;
  return decide_resize(stats, asked).resize;
}

}  // namespace hexsort
