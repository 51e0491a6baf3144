#include "stages.h"

#include <filesystem>
#include <system_error>

#include "io.h"

namespace hexsort {
namespace {

std::vector<Vec3> part_points(const Analysis& a) {
  std::vector<Vec3> points(a.tets.vertices.size());
  for (std::size_t v = 0; v < points.size(); ++v) points[v] = a.part_point(static_cast<int>(v));
  return points;
}

DataArray int_array(std::string name, std::size_t n) {
  DataArray d{std::move(name), true, {}};
  d.values.reserve(n);
  return d;
}

}  // namespace

CellMesh tets_stage(const Analysis& a) {
  CellMesh m;
  m.points = part_points(a);
  const Sorting& s = a.sorting;
  DataArray label = int_array("label", a.tets.tets.size());
  DataArray prism = int_array("prism", a.tets.tets.size());
  DataArray block = int_array("block", a.tets.tets.size());
  DataArray kind = int_array("block_kind", a.tets.tets.size());
  for (std::size_t t = 0; t < a.tets.tets.size(); ++t) {
    const Tet& q = a.tets.tets[t];
    m.add_cell(CellType::kTet, {q[0], q[1], q[2], q[3]});
    label.values.push_back(s.labels[t]);
    prism.values.push_back(s.tet_prism[t]);
    block.values.push_back(s.tet_block[t]);
    kind.values.push_back(s.tet_block[t] < 0 ? -1 : static_cast<int>(s.block_kinds[s.tet_block[t]]));
  }
  m.cell_data = {std::move(label), std::move(prism), std::move(block), std::move(kind)};
  return m;
}

CellMesh prisms_stage(const Analysis& a) {
  CellMesh m;
  m.points = part_points(a);
  DataArray prism = int_array("prism", 0), kind = int_array("kind", 0), step = int_array("step", 0);
  const auto& prisms = a.sorting.primary_prisms;
  for (std::size_t p = 0; p < prisms.size(); ++p) {
    for (std::size_t i = 0; i < prisms[p].tets.size(); ++i) {
      const Tet& q = a.tets.tets[prisms[p].tets[i]];
      m.add_cell(CellType::kTet, {q[0], q[1], q[2], q[3]});
      prism.values.push_back(static_cast<double>(p));
      kind.values.push_back(static_cast<int>(prisms[p].kind));
      step.values.push_back(prisms[p].chain ? static_cast<double>(i) : -1.0);
    }
  }
  m.cell_data = {std::move(prism), std::move(kind), std::move(step)};
  return m;
}

CellMesh patches_stage(const Analysis& a) {
  CellMesh m;
  m.points = a.surface.vertices;
  const Sorting& s = a.sorting;
  DataArray patch = int_array("patch", 0), kind = int_array("kind", 0), pair = int_array("pair", 0);
  for (std::size_t f = 0; f < a.surface.triangles.size(); ++f) {
    const Tri& t = a.surface.triangles[f];
    m.add_cell(CellType::kTriangle, {t[0], t[1], t[2]});
    int p = s.triangle_patch[f];
    patch.values.push_back(p);
    kind.values.push_back(static_cast<int>(s.patches[p].kind));
    pair.values.push_back(s.patches[p].pair);
  }
  m.cell_data = {std::move(patch), std::move(kind), std::move(pair)};
  return m;
}

CellMesh rails_stage(const Analysis& a) {
  CellMesh m;
  m.points = a.surface.vertices;
  DataArray rail = int_array("rail", 0), prism = int_array("prism", 0);
  const auto& rails = a.sorting.rails;
  for (std::size_t r = 0; r < rails.size(); ++r) {
    const auto& v = rails[r].vertices;
    std::size_t segments = rails[r].closed ? v.size() : (v.empty() ? 0 : v.size() - 1);
    for (std::size_t i = 0; i < segments; ++i) {
      m.add_cell(CellType::kLine, {v[i], v[(i + 1) % v.size()]});
      rail.values.push_back(static_cast<double>(r));
      prism.values.push_back(rails[r].prism);
    }
  }
  m.cell_data = {std::move(rail), std::move(prism)};
  return m;
}

Status write_stage_files(const std::string& dir, const Analysis& a) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Status::BadInput(dir + ": cannot create the stages folder: " + ec.message());
  const std::pair<const char*, CellMesh (*)(const Analysis&)> files[] = {
      {"tets.vtu", tets_stage}, {"prisms.vtu", prisms_stage},
      {"patches.vtu", patches_stage}, {"rails.vtu", rails_stage}};
  for (const auto& [name, make] : files) {
    Status s = write_cells((std::filesystem::path(dir) / name).string(), make(a));
    if (!s.ok()) return s;
  }
  return Status::Ok();
}

}  // namespace hexsort
