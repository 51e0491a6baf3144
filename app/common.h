// What every hexsort subcommand shares: input/report/progress options and error exits.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

#include "pipeline.h"
#include "status.h"

namespace hexsort::cli {

// Prints "hexsort: error: MESSAGE" on stderr and returns the exit code of `s`
// (0 ok, 1 bad input, 2 usage, 3 internal failure).
int fail(const Status& s);

// Options of the analysis stages, shared by every subcommand that runs them.
struct CommonOptions {
  std::string input;
  std::string report;
  std::string stages;
  bool no_affine = false;
  bool quiet = false;
  bool no_self_intersection_check = false;
  double timeout = 600;
  double feature_angle = 30;  // --feature-angle DEG
  double size = 0;            // --size H: re-size at H whatever the rule says (0: automatic)
  bool no_resize = false;     // --no-resize: never re-size
};

// Adds INPUT, --report, --stages, --no-affine, --no-self-intersection-check,
// --timeout, --feature-angle, --size, --no-resize and --quiet to `cmd`.
void add_common_options(CLI::App* cmd, CommonOptions& options);

// The pipeline options those flags select, with progress lines on stderr unless quiet.
PipelineOptions pipeline_options(const CommonOptions& options);

// A subcommand: registers its options on `app` and returns the function that
// runs it once parsed.
using Command = std::function<int()>;
Command add_analyze_command(CLI::App& app);

}  // namespace hexsort::cli
