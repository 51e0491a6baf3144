// Timed driver: runs the analysis pipeline on parts and prints per-stage
// seconds (median of --repeat runs; "repair/…" splits the repair stage by
// step) as one JSON line per part, with the peak resident memory of the
// analysis and of TetGen's child processes. "delaunay_alone" is the first
// tetrahedralization of --repeat more runs without repair.
//   hexsort_bench [--repeat N] PART.stl...
// Default part: ../shared/models/brick_two_cylinders.stl (the paper's part).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "delaunay.h"
#include "pipeline.h"

namespace {

// This process's peak resident size (VmHWM) in MB, or -1 where /proc has none.
double peak_rss_mb() {
  std::ifstream status("/proc/self/status");
  std::string key;
  while (status >> key) {
    if (key == "VmHWM:") {
      double kb = 0;
      status >> kb;
      return kb / 1024;
    }
    status.ignore(1 << 20, '\n');
  }
  return -1;
}

// Starts the peak over (Linux: writing 5 to clear_refs resets VmHWM), so
// that each part's peak is its own.
void reset_peak_rss() {
  std::ofstream("/proc/self/clear_refs") << "5";
}

// The largest peak of TetGen's child processes so far, in MB.
double children_peak_rss_mb() {
  return static_cast<double>(hexsort::tetgen_peak_rss_bytes()) / (1 << 20);
}

// The analysis of `part`; a message and exit code 1 when it fails.
hexsort::Analysis analyze_or_exit(const std::string& part,
                                  const hexsort::PipelineOptions& options) {
  auto a = hexsort::analyze_file(part, options);
  if (!a.ok()) {
    std::fprintf(stderr, "hexsort_bench: %s\n", a.status().message().c_str());
    std::exit(1);
  }
  return std::move(a.value());
}

}  // namespace

int main(int argc, char** argv) {
  hexsort::tune_allocator();  // as the CLI does
  int repeat = 5;
  std::vector<std::string> parts;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--repeat") == 0 && i + 1 < argc)
      repeat = std::max(1, std::atoi(argv[++i]));
    else
      parts.emplace_back(argv[i]);
  }
  if (parts.empty()) parts.emplace_back("../shared/models/brick_two_cylinders.stl");
  for (const std::string& part : parts) {
    std::map<std::string, std::vector<double>> seconds;
    std::map<std::string, std::array<std::vector<double>, 2>> cpu;  // main thread, all threads
    nlohmann::json last;
    reset_peak_rss();
    for (int r = 0; r < repeat; ++r) {
      const hexsort::Analysis a = analyze_or_exit(part, {});
      for (const auto& [stage, s] : a.timings.stages) seconds[stage].push_back(s);
      for (const auto& [step, s] : a.repair_info.repair_step_seconds)
        seconds["repair/" + step].push_back(s);
      for (const auto& [step, s] : a.repair_info.overlapped_step_seconds)
        seconds["repair/" + step + " (overlapped)"].push_back(s);
      for (const auto& [step, s] : a.repair_info.polish.step_seconds)
        seconds["repair/polish/" + step].push_back(s);
      seconds["total"].push_back(a.timings.total);
      for (const auto& [stage, c] : a.timings.cpu) {
        cpu[stage][0].push_back(c.main_thread);
        cpu[stage][1].push_back(c.all_threads);
      }
      last = {{"triangles", a.input_triangles},
              {"tets", a.tets.tets.size()},
              {"repair_rounds_run", a.repair_info.degeneracies_per_round.size() - 1},
              {"affine_attempts", a.affine_attempts.size()}};
    }
    // Issue 3's denominator alone: the first tetrahedralization of runs
    // without repair, where nothing else runs beside TetGen (with repair, the
    // first round's distance to the input is measured on the other core
    // meanwhile).
    std::vector<double> delaunay_alone;
    hexsort::PipelineOptions no_repair;
    no_repair.repair.enabled = false;
    for (int r = 0; r < repeat; ++r) {
      const hexsort::Analysis a = analyze_or_exit(part, no_repair);
      for (const auto& [stage, s] : a.timings.stages)
        if (stage == "delaunay") delaunay_alone.push_back(s);
    }
    std::sort(delaunay_alone.begin(), delaunay_alone.end());
    nlohmann::json out = {{"part", part}, {"repeat", repeat}, {"size", last}};
    for (auto& [stage, v] : seconds) {
      std::sort(v.begin(), v.end());
      out["median_seconds"][stage] = v[v.size() / 2];
    }
    const double sorting = out["median_seconds"]["sorting"], delaunay = out["median_seconds"]["delaunay"];
    out["sorting_over_delaunay"] = sorting / delaunay;
    // Issue 3's budget: preparation + repair against one tetrahedralization.
    double prepare = out["median_seconds"].value("prepare", 0.0);
    double repair = out["median_seconds"].value("repair", 0.0);
    out["prepare_repair_over_delaunay"] = (prepare + repair) / delaunay;
    if (!delaunay_alone.empty()) {
      const double alone = delaunay_alone[delaunay_alone.size() / 2];
      out["median_seconds"]["delaunay_alone"] = alone;
      out["prepare_repair_over_delaunay_alone"] = (prepare + repair) / alone;
    }
    // The same budget in CPU seconds of this process (all its threads; TetGen's
    // children apart), which the machine's other load moves far less than
    // wall time. "delaunay_sorting_repair" holds the first sorting too.
    for (auto& [stage, v] : cpu) {
      for (auto& w : v) std::sort(w.begin(), w.end());
      out["median_cpu_seconds"][stage] = {{"main_thread", v[0][v[0].size() / 2]},
                                          {"all_threads", v[1][v[1].size() / 2]}};
    }
    if (cpu.count("prepare") && cpu.count("delaunay_sorting_repair"))
      out["prepare_repair_cpu_over_delaunay"] =
          (out["median_cpu_seconds"]["prepare"]["all_threads"].get<double>() +
           out["median_cpu_seconds"]["delaunay_sorting_repair"]["all_threads"].get<double>()) /
          delaunay;
    // Children cannot be reset: TetGen's figure is the largest of this run so far.
    out["memory_mb"] = {{"peak_rss", std::round(peak_rss_mb())},
                        {"tetgen_peak_rss_so_far", std::round(children_peak_rss_mb())}};
    std::printf("%s\n", out.dump().c_str());
  }
  return 0;
}
