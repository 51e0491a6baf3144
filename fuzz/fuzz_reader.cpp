// libFuzzer target for one surface reader; HEXSORT_FUZZ_FORMAT (".stl", ".obj",
// ".off" or ".ply") picks which. Each input is parsed from memory; a mesh that
// parses must satisfy the reader's contract (triangles, indices in range, finite
// coordinates, exactly merged vertices), and small ones go on through
// validation, whose result must satisfy it too. Any other outcome than a
// Status is a finding: a crash, a sanitizer report, an exception, a time-out,
// an allocation over -malloc_limit_mb.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <string>
#include <string_view>

#include "io.h"
#include "surface.h"

#ifndef HEXSORT_FUZZ_FORMAT
#error "define HEXSORT_FUZZ_FORMAT, e.g. \".stl\""
#endif

namespace {

[[noreturn]] void broken(const char* what, const std::string& detail = {}) {
  std::fprintf(stderr, "contract broken: %s %s\n", what, detail.c_str());
  std::abort();
}

// The reader's contract: at least one triangle, every index a vertex, every
// coordinate finite, no two vertices bitwise equal (up to the sign of zero).
void check_mesh(const hexsort::SurfaceMesh& mesh, bool merged) {
  if (mesh.triangles.empty()) broken("a mesh without triangles was returned");
  for (const auto& t : mesh.triangles)
    for (int v : t)
      if (v < 0 || static_cast<std::size_t>(v) >= mesh.vertices.size()) broken("index out of range", std::to_string(v));
  std::set<hexsort::Vec3> seen;
  for (const auto& p : mesh.vertices) {
    for (double c : p)
      if (!std::isfinite(c)) broken("non-finite coordinate");
    hexsort::Vec3 key = p;
    for (double& c : key) c = c == 0.0 ? 0.0 : c;
    if (merged && !seen.insert(key).second) broken("two vertices with equal coordinates");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  hexsort::Result<hexsort::SurfaceMesh> mesh = hexsort::parse_surface(bytes, HEXSORT_FUZZ_FORMAT, "fuzz");
  if (!mesh.ok()) {
    const hexsort::Status& s = mesh.status();
    if (s.code() != hexsort::ErrorCode::kBadInput) broken("a read failure that is not BadInput:", s.message());
    if (s.message().rfind("fuzz", 0) != 0) broken("a message that does not name the input:", s.message());
    if (s.message().find('\n') != std::string::npos) broken("a message of several lines:", s.message());
    return 0;
  }
  check_mesh(*mesh, true);
  // Validation (with the exact self-intersection test) of what the reader
  // accepted, bounded so that each input stays fast.
  if (mesh->triangles.size() <= 512) {
    hexsort::SurfaceMesh surface = hexsort::remove_unused_vertices(std::move(*mesh));
    hexsort::ValidateInfo info;
    hexsort::Result<hexsort::SurfaceMesh> valid = hexsort::validate_surface(std::move(surface), {}, &info);
    if (valid.ok()) {
      check_mesh(*valid, false);
      if (!(info.volume > 0.0)) broken("a valid surface enclosing no volume");
    } else if (valid.status().code() != hexsort::ErrorCode::kBadInput) {
      broken("a validation failure that is not BadInput:", valid.status().message());
    }
  }
  return 0;
}
