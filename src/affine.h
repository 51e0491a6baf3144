// Stage 3: the symmetry-breaking affine map Φ of paper §6.1.
#pragma once

#include "types.h"

namespace hexsort {

// Φ(x) = centre + scale ⊙ (x − centre). The stretch breaks the local symmetries
// (cocircular points) that make Delaunay pick tets at random and fragment prisms.
struct AffineMap {
  Vec3 centre{0, 0, 0};
  Vec3 scale{1, 1, 1};

  Vec3 forward(const Vec3& p) const;
  Vec3 inverse(const Vec3& p) const;
  bool identity() const { return scale == Vec3{1, 1, 1}; }
};

// The paper's Φ = diag(1.1, 1.2, 1.3) about the centre of the bounding box of
// `surface`; the identity when `enabled` is false. `attempt` k > 0 gives
// another order of the same three factors, so the same amount of stretch
// with the near ties of the Delaunay mesh falling elsewhere (PipelineOptions::
// affine_retries): shifted along the axes (k = 1: diag(1.3, 1.1, 1.2), k = 2:
// diag(1.2, 1.3, 1.1)), then reversed (k = 3: diag(1.3, 1.2, 1.1), k = 4:
// diag(1.1, 1.3, 1.2), k = 5: diag(1.2, 1.1, 1.3)), then round again.
AffineMap symmetry_breaking_map(const SurfaceMesh& surface, bool enabled = true, int attempt = 0);

// `surface` with every vertex mapped through Φ.
SurfaceMesh apply_forward(const AffineMap& map, SurfaceMesh surface);

}  // namespace hexsort
