#include "common.h"

#include <chrono>
#include <cstdio>

namespace hexsort::cli {

int fail(const Status& s) {
  std::fprintf(stderr, "hexsort: error: %s\n", s.message().c_str());
  return static_cast<int>(s.code());
}

void add_common_options(CLI::App* cmd, CommonOptions& o) {
  cmd->add_option("INPUT", o.input, "closed triangle surface: .stl (ASCII or binary), .obj, .off, .ply")
      ->required();
  cmd->add_option("--report", o.report, "write a JSON report of every stage to this file");
  cmd->add_option("--stages", o.stages,
                  "write the intermediate stages as .vtu files for ParaView into this folder");
  cmd->add_flag("--no-affine", o.no_affine,
                "skip the symmetry-breaking stretch diag(1.1, 1.2, 1.3) applied before the "
                "tetrahedralization");
  cmd->add_flag("--no-self-intersection-check", o.no_self_intersection_check,
                "trust the input not to self-intersect (saves the test on huge inputs)");
  cmd->add_option("--timeout", o.timeout, "seconds the tetrahedralization may take (default 600)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--feature-angle", o.feature_angle,
                  "feature edges: normals of their two triangles differ by more than DEG degrees "
                  "(default 30)")
      ->check(CLI::Range(0.0, 180.0));
  CLI::Option* size = cmd->add_option(
      "--size", o.size, "re-mesh the surface at edge length H before the tetrahedralization, "
                        "whether or not the automatic rule asks for it");
  size->check(CLI::PositiveNumber);
  cmd->add_flag("--no-resize", o.no_resize, "never re-mesh the surface")->excludes(size);
  cmd->add_flag("-q,--quiet", o.quiet, "no progress lines on stderr");
}

PipelineOptions pipeline_options(const CommonOptions& o) {
  PipelineOptions p;
  p.affine = !o.no_affine;
  p.validate.check_self_intersections = !o.no_self_intersection_check;
  p.delaunay.time_limit_seconds = o.timeout;
  p.resize_enabled = !o.no_resize;
  p.resize.feature_angle_degrees = o.feature_angle;
  p.resize.target_size = o.size;
  p.resize.force = o.size > 0;
  if (!o.quiet) {
    auto start = std::chrono::steady_clock::now();
    p.progress = [start](const std::string& stage, double seconds) {
      double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (seconds < 0)
        std::fprintf(stderr, "[%8.3f s] %s ...\n", t, stage.c_str());
      else
        std::fprintf(stderr, "[%8.3f s] %s done in %.3f s\n", t, stage.c_str(), seconds);
    };
  }
  return p;
}

}  // namespace hexsort::cli
