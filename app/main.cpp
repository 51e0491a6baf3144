// hexsort command-line tool. Exit codes: 0 ok, 1 bad input, 2 usage, 3 internal failure.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>

#include "io.h"
#include "pipeline.h"
#include "report.h"
#include "stages.h"

namespace {

int exit_code(const hexsort::Status& s) { return static_cast<int>(s.code()); }

int fail(const hexsort::Status& s) {
  std::fprintf(stderr, "hexsort: error: %s\n", s.message().c_str());
  return exit_code(s);
}

struct CommonOptions {
  std::string input;
  std::string report;
  bool no_affine = false;
  bool quiet = false;
  bool no_self_intersection_check = false;
  double timeout = 600;
};

void add_common(CLI::App* cmd, CommonOptions& o) {
  cmd->add_option("INPUT", o.input, "closed triangle surface: .stl (ASCII or binary), .obj, .off, .ply")
      ->required();
  cmd->add_option("--report", o.report, "write a JSON report of every stage to this file");
  cmd->add_flag("--no-affine", o.no_affine,
                "skip the symmetry-breaking stretch diag(1.1, 1.2, 1.3) applied before the "
                "tetrahedralization");
  cmd->add_flag("--no-self-intersection-check", o.no_self_intersection_check,
                "trust the input not to self-intersect (saves the test on huge inputs)");
  cmd->add_option("--timeout", o.timeout, "seconds the tetrahedralization may take (default 600)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("-q,--quiet", o.quiet, "no progress lines on stderr");
}

hexsort::PipelineOptions pipeline_options(const CommonOptions& o) {
  hexsort::PipelineOptions p;
  p.affine = !o.no_affine;
  p.validate.check_self_intersections = !o.no_self_intersection_check;
  p.delaunay.time_limit_seconds = o.timeout;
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

void print_summary(const nlohmann::json& r) {
  auto l = [&](const char* k) { return r["labels"].contains(k) ? r["labels"][k].get<int>() : 0; };
  std::printf("input: %d vertices, %d triangles\n", r["input"]["vertices"].get<int>(),
              r["input"]["triangles"].get<int>());
  std::printf("delaunay: %d tets, %d Steiner points\n", r["delaunay"]["tets"].get<int>(),
              r["delaunay"]["steiner_points"].get<int>());
  std::printf("labels: 64:%d 54:%d 34:%d 44:%d 144:%d 33:%d\n", l("64"), l("54"), l("34"), l("44"),
              l("144"), l("33"));
  const auto& p = r["prisms"];
  std::printf("primary prisms: %d (regular %d, loop %d, degenerate %d, knife %d, irregular %d)\n",
              p["primary"].get<int>(), p["regular"].get<int>(), p["loop"].get<int>(),
              p["degenerate"].get<int>(), p["knife"].get<int>(), p["irregular"].get<int>());
  const auto& q = r["patches"];
  std::printf("patches: %d (extrusion %d, edge %d, captive %d); extrusion pairs %d; secondary "
              "prisms %d; ducts %d\n",
              q["total"].get<int>(), q["extrusion"].get<int>(), q["edge"].get<int>(),
              q["captive"].get<int>(), r["extrusion_pairs"].get<int>(),
              r["secondary_prisms"].get<int>(), r["ducts"].get<int>());
  std::string left;
  for (const auto& [name, count] : r["degeneracies"].items())
    if (count.get<int>() > 0) left += " " + name + ":" + std::to_string(count.get<int>());
  std::printf("degeneracies:%s\n", left.empty() ? " none" : left.c_str());
}

int run_analyze(const CommonOptions& o, const std::string& stages) {
  auto analysis = hexsort::analyze_file(o.input, pipeline_options(o));
  if (!analysis.ok()) return fail(analysis.status());
  nlohmann::json report = hexsort::make_report(*analysis);
  if (!stages.empty()) {
    hexsort::Status s = hexsort::write_stage_files(stages, *analysis);
    if (!s.ok()) return fail(s);
  }
  if (!o.report.empty()) {
    hexsort::Status s = hexsort::write_report(o.report, report);
    if (!s.ok()) return fail(s);
  }
  print_summary(report);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hexsort: block-structured hex meshes and 2D abstractions of closed surfaces, by "
               "sorting a constrained Delaunay tetrahedralization.\nExit codes: 0 ok, 1 bad input, "
               "2 usage, 3 internal failure."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "hexsort 0.1.0");

  CommonOptions analyze;
  std::string stages;
  CLI::App* cmd = app.add_subcommand("analyze", "tetrahedralize and sort: labels, prisms, rails, "
                                                "patches, extrusion pairs, secondary prisms");
  add_common(cmd, analyze);
  cmd->add_option("--stages", stages,
                  "write tets.vtu, prisms.vtu, patches.vtu, rails.vtu into this folder");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    if (cmd->parsed()) return run_analyze(analyze, stages);
  } catch (const std::exception& e) {
    return fail(hexsort::Status::Internal(e.what()));
  }
  return 2;
}
