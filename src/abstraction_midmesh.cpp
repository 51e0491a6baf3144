// Step 1 of the abstraction: the mid-meshes of the extrusion pairs (paper §3.6, §5.1).
#include <unordered_map>

#include "abstraction.h"
#include "abstraction_detail.h"

namespace hexsort {
namespace {

using abstraction_detail::midpoint;
using abstraction_detail::SurfaceRelations;

class MidMeshBuilder {
 public:
  explicit MidMeshBuilder(const Analysis& a) : a_(a), rel_(a) {
    out_.sheets = static_cast<int>(a.sorting.extrusion_pairs.size());
  }

  Abstraction run() {
    const auto& labels = a_.sorting.labels;
    for (std::size_t t = 0; t < a_.tets.tets.size(); ++t) {
      if (labels[t] == kLabel33)
        tet33(static_cast<int>(t));
      else if (labels[t] == kLabel44)
        tet44(static_cast<int>(t));
    }
    orient_sheets(out_);
    return std::move(out_);
  }

 private:
  // Patch p when it is an extrusion patch with a partner, else nullptr.
  const Patch* extrusion(int p) const {
    if (p < 0) return nullptr;
    const Patch& patch = a_.sorting.patches[p];
    if (patch.kind != PatchKind::kExtrusion || patch.partner < 0 || patch.pair < 0) return nullptr;
    return &patch;
  }

  int rung_vertex(int pair, int s, int t) {
    return abstraction_detail::rung_vertex(rungs_, a_, rel_, out_, pair, s, t);
  }

  // Emits polygon `poly` (rung vertices in cyclic order) of `sheet`, turned so
  // that its normal points along the rungs (source to target).
  void emit(std::vector<int> poly, int sheet, int tet) {
    Vec3 n{0, 0, 0}, dir{0, 0, 0};
    const std::size_t k = poly.size();
    const Vec3 o = out_.vertices[poly[0]];
    for (std::size_t i = 0; i < k; ++i) {
      const Vec3 p = sub(out_.vertices[poly[i]], o);
      const Vec3 q = sub(out_.vertices[poly[(i + 1) % k]], o);
      n = add(n, cross(p, q));
      dir = add(dir, out_.rung_vector[poly[i]]);
    }
    if (dot(n, dir) < 0) std::reverse(poly.begin(), poly.end());
    if (k == 3) {
      out_.add_triangle({poly[0], poly[1], poly[2]}, sheet, tet);
      return;
    }
    out_.add_quad({poly[0], poly[1], poly[2], poly[3]}, sheet, tet);
  }

  // A 33-tet: its surface face on one patch of a pair, its fourth vertex on the other.
  void tet33(int t) {
    const Tet& tet = a_.tets.tets[t];
    for (int i = 0; i < 4; ++i) {
      if (a_.tets.neighbours[t][i] >= 0) continue;
      Tri face = tet_face(tet, i);
      int f = rel_.surface_triangle(face);
      if (f < 0) return;
      const Patch* patch = extrusion(a_.sorting.triangle_patch[f]);
      if (patch == nullptr) return;
      const int apex = tet[i];
      if (!rel_.on_patch(apex, patch->partner)) return;
      const ExtrusionPair& pair = a_.sorting.extrusion_pairs[patch->pair];
      const bool face_on_source = a_.sorting.triangle_patch[f] == pair.source;
      std::vector<int> poly(3);
      for (int k = 0; k < 3; ++k)
        poly[k] = face_on_source ? rung_vertex(patch->pair, face[k], apex)
                                 : rung_vertex(patch->pair, apex, face[k]);
      emit(std::move(poly), patch->pair, t);
      return;
    }
  }

  // A 44-tet: its two exposed edges (opposite) on the two patches of a pair.
  void tet44(int t) {
    const Tet& tet = a_.tets.tets[t];
    int found = 0;
    std::array<std::array<int, 2>, 2> edges{};
    for (const auto& e : kTetEdges) {
      if (!rel_.exposed(tet[e[0]], tet[e[1]])) continue;
      if (found == 2) return;
      edges[found++] = {tet[e[0]], tet[e[1]]};
    }
    if (found != 2) return;
    // An exposed edge lies on a patch when one of its triangles does, or else
    // (a rail edge folded into an edge patch) when both its ends do.
    auto on = [&](const std::array<int, 2>& e, int p) {
      auto tp = rel_.edge_patches(e[0], e[1]);
      return tp[0] == p || tp[1] == p;
    };
    auto on_ends = [&](const std::array<int, 2>& e, int p) {
      return rel_.on_patch(e[0], p) && rel_.on_patch(e[1], p);
    };
    int x = -1;
    for (int strict = 1; strict >= 0 && x < 0; --strict) {
      std::vector<int> candidates = rel_.common_patches(edges[0][0], edges[0][1]);
      for (int c : candidates) {
        const Patch* patch = extrusion(c);
        if (patch == nullptr) continue;
        bool ok = strict ? on(edges[0], c) && on(edges[1], patch->partner)
                         : on_ends(edges[0], c) && on_ends(edges[1], patch->partner);
        if (ok) {
          x = c;
          break;
        }
      }
    }
    if (x >= 0) {
      const Patch* patch = extrusion(x);
      const ExtrusionPair& pair = a_.sorting.extrusion_pairs[patch->pair];
      // (a, b) on the source, (c, d) on the target.
      auto [a, b] = x == pair.source ? edges[0] : edges[1];
      auto [c, d] = x == pair.source ? edges[1] : edges[0];
      const int q = patch->pair;
      emit({rung_vertex(q, a, c), rung_vertex(q, a, d), rung_vertex(q, b, d), rung_vertex(q, b, c)},
           q, t);
      return;
    }
  }

  const Analysis& a_;
  SurfaceRelations rel_;
  Abstraction out_;
  std::unordered_map<std::uint64_t, int> rungs_;
};

}  // namespace

Abstraction build_midmeshes(const Analysis& analysis) {
  return MidMeshBuilder(analysis).run();
}

}  // namespace hexsort
