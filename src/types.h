// The plain data structs that flow one way through the pipeline (DESIGN.md §2).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace hexsort {

using Vec3 = std::array<double, 3>;
using Tri = std::array<int, 3>;
using Tet = std::array<int, 4>;

// A closed triangle surface with merged vertices. Triangles are counter-clockwise
// seen from outside once validated.
struct SurfaceMesh {
  std::vector<Vec3> vertices;
  std::vector<Tri> triangles;
};

// A tetrahedral mesh with face neighbours: neighbours[t][i] is the tet across the
// face opposite vertex i of tet t, or -1 when that face is a surface face.
// Vertices [0, input_vertices) are the surface vertices in input order; the rest
// are Steiner points the tetrahedralization added.
struct TetMesh {
  std::vector<Vec3> vertices;
  std::vector<Tet> tets;
  std::vector<Tet> neighbours;
  int input_vertices = 0;
  int steiner_points() const { return static_cast<int>(vertices.size()) - input_vertices; }
};

// Cell kinds the writers know, with VTK's node orders.
enum class CellType : std::uint8_t { kLine, kTriangle, kQuad, kTet, kWedge, kHex };

// One named array over the points or the cells of a CellMesh.
struct DataArray {
  std::string name;
  bool integer = true;  // written as Int32 (true) or Float64 (false)
  std::vector<double> values;
};

// A mixed cell mesh, what every volume/stage writer takes.
struct CellMesh {
  std::vector<Vec3> points;
  std::vector<CellType> cell_types;
  std::vector<std::int64_t> offsets{0};  // cell c uses connectivity[offsets[c], offsets[c+1])
  std::vector<std::int64_t> connectivity;
  std::vector<DataArray> cell_data;
  std::vector<DataArray> point_data;

  std::size_t num_cells() const { return cell_types.size(); }
  void add_cell(CellType type, std::initializer_list<std::int64_t> nodes) {
    cell_types.push_back(type);
    connectivity.insert(connectivity.end(), nodes.begin(), nodes.end());
    offsets.push_back(static_cast<std::int64_t>(connectivity.size()));
  }
};

}  // namespace hexsort
