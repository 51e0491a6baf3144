// What every hexsort subcommand shares: input/report/progress options and error exits.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <nlohmann/json.hpp>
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
  int affine_retries = PipelineOptions{}.affine_retries;
  int affine_structure_retries = PipelineOptions{}.affine_structure_retries;
  bool quiet = false;
  bool no_self_intersection_check = false;
  double weld = 0;                      // --weld D: merge open-edge vertices within D (0: off)
  bool no_tetgen_optimization = false;  // --no-tetgen-optimization: TetGen -O0
  double timeout = 600;
  std::size_t max_triangles = 20'000'000;  // --max-triangles N: refuse larger inputs
  double memory_limit_mb = 0;              // --memory-limit MB for TetGen (0: 3/4 of the machine)
  double feature_angle = 30;  // --feature-angle DEG
  double size = 0;            // --size H: re-size at H whatever the rule says (0: automatic)
  bool no_resize = false;     // --no-resize: never re-size
  std::size_t fine_triangles = ResizeOptions{}.fine_triangles;  // --fine-triangles N (0: never)
  bool no_repair = false;     // --no-repair: sort the first tetrahedralization as it is
  // --no-facing-pairs: pair patches by rails only (docs/facing.md)
  bool no_facing_pairs = false;
  int max_repair_rounds = RepairOptions{}.max_rounds;  // --max-repair-rounds N
  // --max-polish-trials N: single edits after the rounds
  int max_polish_trials = PolishOptions{}.max_trials;
  // --max-round-share-change X: the repair rounds' guard on structure
  double max_round_share_change = RepairOptions{}.max_round_share_change;
  // --min-structure-gain X: when the most structured round is tried as well
  double min_structure_gain = RepairOptions{}.min_structure_gain;
  // --structure-retries N: rounds started again after one lost the structure
  int structure_retries = RepairOptions{}.structure_retries;
  // --no-second-look: no freer facing for the captive patches the repair leaves
  bool no_second_look = false;
  // --no-unfold: the folds the peels leave stay in the surface handed on
  bool no_unfold = false;
  // --finer-retries N: runs at half the size after an unclean one
  int finer_retries = PipelineOptions{}.finer_retries;
};

// Adds INPUT, --report, --stages, --no-affine, --no-self-intersection-check,
// --timeout, --max-triangles, --memory-limit, --feature-angle, --size, --no-resize,
// --fine-triangles,
// --no-repair, --no-facing-pairs, --max-repair-rounds, --max-polish-trials,
// --max-round-share-change, --min-structure-gain, --structure-retries, --no-second-look,
// --finer-retries and --quiet
// to `cmd`. A --report or --stages path that is the input itself is a usage error.
void add_common_options(CLI::App* cmd, CommonOptions& options);

// Option checks whose messages name the value and the bounds as written
// ("200 is not within 0 to 180"): the whole text one finite number, within
// [lo, hi], or above 0. CLI::Range prints its bounds as "0.000000", and
// CLI::PositiveNumber its upper one as DBL_MAX in full.
CLI::Validator number_between(double lo, double hi);
CLI::Validator positive_number();

// True when paths `a` and `b` name the same file (or would, once created).
bool names_same_file(const std::string& a, const std::string& b);

// Prints, when the surface was re-meshed, at which size, why, and the
// triangles sorted; nothing otherwise.
void print_resizing(const nlohmann::json& report);
// What the validation changed in the input (a weld, triangles turned, shells
// reversed), one line, or nothing when it changed nothing.
void print_input_changes(const nlohmann::json& report);

// Prints what the report says of the sorting: the degeneracies that stop the
// method apart from those only counted, then the distance to the input and
// whether the sorting is clean.
void print_sorting_verdict(const nlohmann::json& report);

// The pipeline options those flags select, with progress lines on stderr unless quiet.
PipelineOptions pipeline_options(const CommonOptions& options);

// A subcommand: registers its options on `app` and returns the function that
// runs it once parsed.
using Command = std::function<int()>;
Command add_analyze_command(CLI::App& app);
Command add_abstract_command(CLI::App& app);

}  // namespace hexsort::cli
