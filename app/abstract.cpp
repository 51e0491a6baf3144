// `hexsort abstract`: the 2D abstraction (paper §5.1): mid-meshes of the extrusion
// pairs extended to the prism centre lines and smoothed, with the wall thickness.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <system_error>

#include "abstraction.h"
#include "common.h"
#include "io.h"
#include "report.h"
#include "stages.h"

namespace hexsort::cli {
namespace {

namespace fs = std::filesystem;

struct AbstractOptions {
  CommonOptions common;
  std::string output;
  SmoothOptions smooth;
  bool no_projection = false;
};

void print_summary(const nlohmann::json& r) {
  print_input_changes(r);
  print_resizing(r);         // the sheets are those of the re-meshed surface
  print_sorting_verdict(r);  // the abstraction holds the extrusion pairs the sorting found
  const auto& a = r["abstraction"];
  std::printf("abstraction: %d sheets, %d vertices, %d triangles, area %.6g\n",
              a["sheets"].get<int>(), a["vertices"].get<int>(), a["triangles"].get<int>(),
              a["area"].get<double>());
  std::printf("edges: %d boundary, %d non-manifold (%d off centre lines); thickness %.4g .. %.4g\n",
              a["boundary_edges"].get<int>(), a["nonmanifold_edges"].get<int>(),
              a["nonmanifold_edges_off_centre_lines"].get<int>(),
              a["thickness"]["min"].get<double>(), a["thickness"]["max"].get<double>());
}

}  // namespace

Command add_abstract_command(CLI::App& app) {
  auto options = std::make_shared<AbstractOptions>();
  CLI::App* cmd = app.add_subcommand(
      "abstract",
      "2D abstraction: mid-meshes of the extrusion pairs, extended to the prism centre lines and "
      "smoothed, with the local wall thickness (.vtu, .obj, .msh, or .inp as an Abaqus shell "
      "model)");
  add_common_options(cmd, options->common);
  cmd->add_option(
         "-o,--output", options->output,
         "the abstraction: .vtu (cell data sheet, point data thickness), .obj, .msh, or .inp "
         "(Abaqus S3 shells with nodal thickness)")
      ->required();
  cmd->add_option("--smooth-iterations", options->smooth.iterations,
                  "HC smoothing iterations (default 30; 0 writes the unsmoothed abstraction)")
      ->check(CLI::Range(0, 10000));
  cmd->add_option("--smooth-alpha", options->smooth.alpha,
                  "HC smoothing: pull towards the original positions (default 0.1)")
      ->check(number_between(0.0, 1.0));
  cmd->add_option("--smooth-beta", options->smooth.beta,
                  "HC smoothing: weight of a vertex's own correction (default 0.5; below 0.5 "
                  "HC amplifies the zig-zag it should remove)")
      ->check(number_between(0.5, 1.0));
  cmd->add_option("--smooth-reach", options->smooth.curve_reach,
                  "HC smoothing: centre-line and boundary vertices average this many curve "
                  "neighbours each way (default 4)")
      ->check(CLI::Range(1, 1000));
  cmd->add_flag("--no-centre-line-projection", options->no_projection,
                "HC smoothing: leave centre lines where the curve smoothing puts them, not on "
                "the plane of the one sheet that reaches them");
  return [cmd, options]() -> int {
    if (!cmd->parsed()) return -1;
    const AbstractOptions& o = *options;
    if (Status format = check_abstraction_format(o.output); !format.ok()) return fail(format);
    if (names_same_file(o.common.input, o.output))
      return fail(Status::Usage(o.output + ": the output would overwrite the input"));
    {
      // Fail before the pipeline runs rather than after.
      std::error_code ec;
      const fs::path dir = fs::path(o.output).parent_path();
      if (!dir.empty() && !fs::is_directory(dir, ec))
        return fail(Status::BadInput(o.output + ": cannot write: folder '" + dir.string() +
                                     "' does not exist"));
    }
    PipelineOptions po = pipeline_options(o.common);
    auto analysis = analyze_file(o.common.input, po);
    if (!analysis.ok()) return fail(analysis.status());
    if (po.progress) po.progress("abstraction", -1.0);
    AbstractionOptions ao;
    ao.smooth = o.smooth;
    ao.smooth.project_centre_lines = !o.no_projection;
    auto abstraction = build_abstraction(*analysis, ao);
    if (!abstraction.ok()) return fail(abstraction.status());
    double seconds = 0;
    for (const auto& [name, s] : abstraction->timings) seconds += s;
    if (po.progress) po.progress("abstraction", seconds);

    nlohmann::json report = make_report(*analysis);
    report["abstraction"] = abstraction_report(abstraction->smoothed);
    report["abstraction"]["midmeshes"] = abstraction_report(abstraction->midmeshes);
    report["abstraction"]["raw"] = abstraction_report(abstraction->raw);
    report["abstraction"]["smoothing"] = {{"iterations", o.smooth.iterations},
                                          {"alpha", o.smooth.alpha},
                                          {"beta", o.smooth.beta},
                                          {"curve_reach", o.smooth.curve_reach},
                                          {"project_centre_lines", !o.no_projection}};
    for (const auto& [name, s] : abstraction->timings) {
      report["timings"][name] = s;
      report["timings"]["total"] = report["timings"]["total"].get<double>() + s;
    }
    if (!o.common.stages.empty()) {
      Status s = write_stage_files(o.common.stages, *analysis);
      if (s.ok())
        s = write_cells((fs::path(o.common.stages) / "midmeshes.vtu").string(),
                        abstraction_cells(abstraction->midmeshes));
      if (s.ok())
        s = write_cells((fs::path(o.common.stages) / "abstraction_raw.vtu").string(),
                        abstraction_cells(abstraction->raw));
      if (!s.ok()) return fail(s);
    }
    Status s = write_abstraction(o.output, abstraction->smoothed);
    if (!s.ok()) return fail(s);
    if (!o.common.report.empty()) {
      Status r = write_report(o.common.report, report);
      if (!r.ok()) return fail(r);
    }
    print_summary(report);
    return 0;
  };
}

}  // namespace hexsort::cli
