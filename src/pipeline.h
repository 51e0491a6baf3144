// The analysis pipeline, stages 1–5: read, validate, Φ, Delaunay, sorting.
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "affine.h"
#include "delaunay.h"
#include "sorting.h"
#include "status.h"
#include "surface.h"
#include "types.h"

namespace hexsort {

struct PipelineOptions {
  bool affine = true;  // apply Φ before the tetrahedralization (paper §6.1)
  ValidateOptions validate;
  DelaunayOptions delaunay;
  SortingOptions sorting;
  // Called when a stage starts (seconds = -1) and when it ends (its duration).
  std::function<void(const std::string& stage, double seconds)> progress;
};

// Seconds per stage, in pipeline order.
struct Timings {
  std::vector<std::pair<std::string, double>> stages;
  double total = 0.0;
};

struct Analysis {
  std::string input_path;
  std::size_t input_vertices = 0, input_triangles = 0;
  SurfaceMesh surface;  // validated, outward oriented, original coordinates
  ValidateInfo validation;
  int unused_vertices = 0;  // input vertices no triangle used, dropped before validation
  AffineMap phi;
  TetMesh tets;         // in Φ coordinates
  Sorting sorting;
  Timings timings;

  // Coordinates of tet-mesh vertex v in the part's own frame (Φ⁻¹): exact
  // for surface vertices, which keep their input coordinates.
  Vec3 part_point(int v) const {
    return v < tets.input_vertices ? surface.vertices[v] : phi.inverse(tets.vertices[v]);
  }
};

// Runs stages 1–5 on a surface file.
Result<Analysis> analyze_file(const std::string& path, const PipelineOptions& options = {});

// Runs stages 2–5 on a surface already in memory.
Result<Analysis> analyze_surface(SurfaceMesh surface, const PipelineOptions& options = {});

}  // namespace hexsort
