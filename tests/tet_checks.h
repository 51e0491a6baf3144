// Checks of a tet mesh the tests share.
#pragma once

#include <gtest/gtest.h>

#include <set>

#include "geometry.h"
#include "sorting.h"
#include "types.h"

namespace hexsort::testing {

// Every tet positive, every inner face shared by exactly the two tets that say
// so, and the boundary faces exactly the surface's triangles.
inline void expect_valid(const TetMesh& m, const SurfaceMesh& surface) {
  std::multiset<FaceKey> boundary;
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    const Tet& q = m.tets[t];
    EXPECT_GT(orient3d(m.vertices[q[0]], m.vertices[q[1]], m.vertices[q[2]], m.vertices[q[3]]), 0)
        << "tet " << t;
    for (int i = 0; i < 4; ++i) {
      const int n = m.neighbours[t][i];
      const FaceKey key = face_key(tet_face(q, i));
      if (n < 0) {
        boundary.insert(key);
        continue;
      }
      int back = 0;
      for (int j = 0; j < 4; ++j)
        back +=
            m.neighbours[n][j] == static_cast<int>(t) && face_key(tet_face(m.tets[n], j)) == key;
      EXPECT_EQ(back, 1) << "tet " << t << " face " << i;
    }
  }
  std::multiset<FaceKey> triangles;
  for (const Tri& t : surface.triangles) triangles.insert(face_key(t));
  EXPECT_TRUE(boundary == triangles);
}

// Two sortings agree field by field (those the reports and the repair read).
inline void expect_same_sorting(const Sorting& a, const Sorting& b) {
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_EQ(a.histogram, b.histogram);
  EXPECT_EQ(a.tet_prism, b.tet_prism);
  EXPECT_EQ(a.triangle_patch, b.triangle_patch);
  EXPECT_EQ(a.tet_block, b.tet_block);
  EXPECT_EQ(a.degeneracies, b.degeneracies);
  ASSERT_EQ(a.rails.size(), b.rails.size());
  for (std::size_t r = 0; r < a.rails.size(); ++r)
    EXPECT_EQ(a.rails[r].vertices, b.rails[r].vertices);
  ASSERT_EQ(a.patches.size(), b.patches.size());
  for (std::size_t p = 0; p < a.patches.size(); ++p) {
    EXPECT_EQ(a.patches[p].kind, b.patches[p].kind);
    EXPECT_EQ(a.patches[p].partner, b.patches[p].partner);
  }
  ASSERT_EQ(a.extrusion_pairs.size(), b.extrusion_pairs.size());
  for (std::size_t i = 0; i < a.extrusion_pairs.size(); ++i)
    EXPECT_EQ(a.extrusion_pairs[i].connecting_tets, b.extrusion_pairs[i].connecting_tets);
}

}  // namespace hexsort::testing
