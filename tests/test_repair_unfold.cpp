// unfold_surface (src/repair_unfold.h): the folds the peel leaves, opened by
// moving vertices along the input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <string>

#include "delaunay.h"
#include "geometry.h"
#include "repair_unfold.h"
#include "resize.h"
#include "shapes.h"

namespace hexsort {
namespace {

// data/rocker_fold_piece.txt: the repaired surface's triangles near a fold,
// the tets at their vertices, the vertices on the piece's rim, the input there.
struct FoldPiece {
  SurfaceMesh surface;
  TetMesh tets;
  std::vector<char> rim;
  SurfaceMesh input;
};

FoldPiece read_fold_piece() {
  FoldPiece piece;
  std::ifstream in(std::string(HEXSORT_DATA_DIR) + "/rocker_fold_piece.txt");
  EXPECT_TRUE(in.good());
  std::string word;
  std::size_t count = 0;
  std::vector<Vec3> vertices;
  while (in >> word) {
    if (word == "#") {
      std::getline(in, word);
      continue;
    }
    in >> count;
    if (word == "vertices") {
      vertices.resize(count);
      for (Vec3& v : vertices) in >> v[0] >> v[1] >> v[2];
    } else if (word == "triangles") {
      piece.surface.triangles.resize(count);
      for (Tri& t : piece.surface.triangles) in >> t[0] >> t[1] >> t[2];
    } else if (word == "tets") {
      piece.tets.tets.resize(count);
      for (Tet& t : piece.tets.tets) in >> t[0] >> t[1] >> t[2] >> t[3];
    } else if (word == "rim") {
      for (std::size_t i = 0; i < count; ++i) {
        int v = 0;
        in >> v;
        piece.rim.resize(std::max(piece.rim.size(), static_cast<std::size_t>(v) + 1), 0);
        piece.rim[static_cast<std::size_t>(v)] = 1;
      }
    } else if (word == "input") {
      for (std::size_t i = 0; i < count; ++i) {
        Tri t;
        for (int k = 0; k < 3; ++k) {
          Vec3 p;
          in >> p[0] >> p[1] >> p[2];
          t[k] = static_cast<int>(piece.input.vertices.size());
          piece.input.vertices.push_back(p);
        }
        piece.input.triangles.push_back(t);
      }
    }
  }
  // The surface's vertices are the first of the tets' (those of its triangles).
  int surface_vertices = 0;
  for (const Tri& t : piece.surface.triangles)
    for (int v : t) surface_vertices = std::max(surface_vertices, v + 1);
  piece.surface.vertices.assign(vertices.begin(), vertices.begin() + surface_vertices);
  piece.tets.vertices = vertices;
  piece.tets.input_vertices = static_cast<int>(vertices.size());
  piece.rim.resize(piece.surface.vertices.size(), 0);
  return piece;
}

// The largest angle between the normals of two triangles on one edge, degrees.
double largest_turn(const SurfaceMesh& m) {
  std::map<std::uint64_t, std::vector<int>> edge_triangles;
  for (std::size_t f = 0; f < m.triangles.size(); ++f)
    for (int k = 0; k < 3; ++k)
      edge_triangles[edge_key(m.triangles[f][k], m.triangles[f][(k + 1) % 3])].push_back(
          static_cast<int>(f));
  const auto normal = [&](int f) {
    const Vec3 n = doubled_area_vector(m.vertices, m.triangles[static_cast<std::size_t>(f)]);
    return scale(n, 1 / std::sqrt(dot(n, n)));
  };
  double largest = 0;
  for (const auto& [key, faces] : edge_triangles)
    if (faces.size() == 2) {
      const double c = std::clamp(dot(normal(faces[0]), normal(faces[1])), -1.0, 1.0);
      largest = std::max(largest, std::acos(c) * 180 / std::numbers::pi);
    }
  return largest;
}

double smallest_orientation(const TetMesh& m) {
  double smallest = std::numeric_limits<double>::infinity();
  for (const Tet& t : m.tets)
    smallest = std::min(
        smallest, orient3d(m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]], m.vertices[t[3]]));
  return smallest;
}

// The fold: two triangles over each other (their normals 179° apart) beside
// a flat tet's two other faces. Moving five vertices along the input opens it:
// no two neighbouring triangles turn by more than 60° after it.
TEST(Unfold, APeelsFoldInAPieceOfRockerOpens) {
  FoldPiece piece = read_fold_piece();
  const FoldPiece before = piece;
  ASSERT_GT(smallest_orientation(before.tets), 0);
  EXPECT_GT(largest_turn(before.surface), 150);
  const SurfaceDistance input(piece.input);
  const UnfoldInfo info = unfold_surface(piece.surface, piece.tets, AffineMap{}, input, piece.rim);
  EXPECT_GT(info.folded_before, 0);
  EXPECT_EQ(info.folded_after, 0);
  EXPECT_FALSE(info.moved.empty());
  EXPECT_EQ(info.self_intersections_undone, 0);
  EXPECT_LT(largest_turn(piece.surface), 60);
  // Every tet keeps its orientation; nothing but the vertices changes.
  EXPECT_GT(smallest_orientation(piece.tets), 0);
  EXPECT_EQ(piece.surface.triangles, before.surface.triangles);
  EXPECT_EQ(piece.tets.tets, before.tets.tets);
  const double diagonal = input.diagonal();
  int moved = 0;
  for (std::size_t v = 0; v < piece.tets.vertices.size(); ++v) {
    const bool on_surface = v < piece.surface.vertices.size();
    if (on_surface) {
      EXPECT_EQ(piece.surface.vertices[v], piece.tets.vertices[v]) << v;
    }
    if (piece.tets.vertices[v] == before.tets.vertices[v]) continue;
    ++moved;
    ASSERT_TRUE(on_surface) << v;
    EXPECT_FALSE(piece.rim[v]) << v;
    EXPECT_LT(input(piece.surface.vertices[v]), 1e-12 * diagonal) << v;  // on the input
  }
  EXPECT_EQ(static_cast<std::size_t>(moved), info.moved.size());
  // Undone, every vertex is where it was.
  undo_unfold(piece.surface, piece.tets, AffineMap{}, info);
  EXPECT_EQ(piece.surface.vertices, before.surface.vertices);
  EXPECT_EQ(piece.tets.vertices, before.tets.vertices);
}

// With every vertex fixed nothing moves, and the folds are left.
TEST(Unfold, FixedVerticesStayPut) {
  FoldPiece piece = read_fold_piece();
  const FoldPiece before = piece;
  const SurfaceDistance input(piece.input);
  const UnfoldInfo info = unfold_surface(piece.surface, piece.tets, AffineMap{}, input,
                                         std::vector<char>(piece.surface.vertices.size(), 1));
  EXPECT_GT(info.folded_before, 0);
  EXPECT_EQ(info.folded_after, info.folded_before);
  EXPECT_TRUE(info.moved.empty());
  EXPECT_EQ(piece.tets.vertices, before.tets.vertices);
}

// The tets move with the surface through Φ: the piece stretched by a map,
// unfolded against the input stretched by none, ends as the piece unfolded
// unstretched, with its tets stretched.
TEST(Unfold, TheTetsMoveThroughTheMap) {
  FoldPiece plain = read_fold_piece();
  FoldPiece stretched = plain;
  AffineMap phi;
  phi.centre = plain.surface.vertices[0];
  phi.scale = {1.1, 1.2, 1.3};
  for (Vec3& v : stretched.tets.vertices) v = phi.forward(v);
  const SurfaceDistance input(plain.input);
  const UnfoldInfo a = unfold_surface(plain.surface, plain.tets, AffineMap{}, input, plain.rim);
  const UnfoldInfo b = unfold_surface(stretched.surface, stretched.tets, phi, input, stretched.rim);
  EXPECT_EQ(a.moved.size(), b.moved.size());
  EXPECT_EQ(b.folded_after, 0);
  EXPECT_GT(smallest_orientation(stretched.tets), 0);
  for (std::size_t v = 0; v < plain.surface.vertices.size(); ++v) {
    EXPECT_EQ(stretched.surface.vertices[v], plain.surface.vertices[v]) << v;
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(stretched.tets.vertices[v][k], phi.forward(plain.tets.vertices[v])[k], 1e-12);
  }
}

// A surface with no fold (a meshed box's tetrahedralization) is left as it is.
TEST(Unfold, ASurfaceWithoutFoldsIsLeftAsItIs) {
  const SurfaceMesh box = testing::box_surface(10, 6, 4, 1.0);
  Result<TetMesh> tets = constrained_delaunay(box);
  ASSERT_TRUE(tets.ok()) << tets.status().message();
  SurfaceMesh surface = box;
  TetMesh moved = *tets;
  const UnfoldInfo info = unfold_surface(surface, moved, AffineMap{}, SurfaceDistance(box),
                                         std::vector<char>(box.vertices.size(), 0));
  EXPECT_EQ(info.folded_before, 0);
  EXPECT_TRUE(info.moved.empty());
  EXPECT_EQ(surface.vertices, box.vertices);
  EXPECT_EQ(moved.vertices, tets->vertices);
}

}  // namespace
}  // namespace hexsort
