#include "affine.h"

#include <algorithm>
#include <limits>

namespace hexsort {

Vec3 AffineMap::forward(const Vec3& p) const {
  Vec3 q;
  for (int k = 0; k < 3; ++k) q[k] = centre[k] + scale[k] * (p[k] - centre[k]);
  return q;
}

Vec3 AffineMap::inverse(const Vec3& p) const {
  Vec3 q;
  for (int k = 0; k < 3; ++k) q[k] = centre[k] + (p[k] - centre[k]) / scale[k];
  return q;
}

AffineMap symmetry_breaking_map(const SurfaceMesh& surface, bool enabled, int attempt) {
  AffineMap map;
  if (!enabled || surface.vertices.empty()) return map;
  Vec3 lo, hi;
  lo.fill(std::numeric_limits<double>::infinity());
  hi.fill(-std::numeric_limits<double>::infinity());
  for (const Vec3& p : surface.vertices) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], p[k]);
      hi[k] = std::max(hi[k], p[k]);
    }
  }
  for (int k = 0; k < 3; ++k) map.centre[k] = 0.5 * (lo[k] + hi[k]);
  // The six orders of the paper's three factors: its own, shifted along the
  // axes twice, then the same reversed.
  static constexpr double kScale[6][3] = {{1.1, 1.2, 1.3}, {1.3, 1.1, 1.2}, {1.2, 1.3, 1.1},
                                          {1.3, 1.2, 1.1}, {1.1, 1.3, 1.2}, {1.2, 1.1, 1.3}};
  const int order = ((attempt % 6) + 6) % 6;
  for (int k = 0; k < 3; ++k) map.scale[k] = kScale[order][k];
  return map;
}

SurfaceMesh apply_forward(const AffineMap& map, SurfaceMesh surface) {
  if (map.identity()) return surface;
  for (Vec3& p : surface.vertices) p = map.forward(p);
  return surface;
}

}  // namespace hexsort
