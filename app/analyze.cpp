// `hexsort analyze`: tetrahedralize and sort, report and stage files.
#include <cstdio>
#include <memory>

#include "common.h"
#include "report.h"
#include "stages.h"

namespace hexsort::cli {
namespace {

void print_summary(const nlohmann::json& r) {
  auto l = [&](const char* k) { return r["labels"].contains(k) ? r["labels"][k].get<int>() : 0; };
  std::printf("input: %d vertices, %d triangles\n", r["input"]["vertices"].get<int>(),
              r["input"]["triangles"].get<int>());
  print_input_changes(r);
  print_resizing(r);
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
  // What the hex mesh can extrude: a clean sorting can still hold most of the
  // surface in one patch (rails broken on blends), and then pairs little.
  std::printf("area: %.0f%% in extrusion pairs, %.0f%% in the largest patch\n",
              100 * q["paired_area_share"].get<double>(),
              100 * q["largest_area_share"].get<double>());
  print_sorting_verdict(r);
}

}  // namespace

Command add_analyze_command(CLI::App& app) {
  auto options = std::make_shared<CommonOptions>();
  CLI::App* cmd = app.add_subcommand(
      "analyze",
      "tetrahedralize and sort: labels, prisms, rails, patches, extrusion pairs, secondary prisms");
  add_common_options(cmd, *options);
  return [cmd, options]() -> int {
    if (!cmd->parsed()) return -1;
    const CommonOptions& o = *options;
    auto analysis = analyze_file(o.input, pipeline_options(o));
    if (!analysis.ok()) return fail(analysis.status());
    nlohmann::json report = make_report(*analysis);
    if (!o.stages.empty()) {
      Status s = write_stage_files(o.stages, *analysis);
      if (!s.ok()) return fail(s);
    }
    if (!o.report.empty()) {
      Status s = write_report(o.report, report);
      if (!s.ok()) return fail(s);
    }
    print_summary(report);
    return 0;
  };
}

}  // namespace hexsort::cli
