#include "common.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <system_error>
#include <utility>

#include "text.h"

namespace hexsort::cli {

int fail(const Status& s) {
  std::fprintf(stderr, "hexsort: error: %s\n", s.message().c_str());
  return static_cast<int>(s.code());
}

namespace {

// One finite number, all of the text, for which `accept` holds; else the
// message: "not a number: abc", "not a finite number: nan", or the text and
// `refusal` ("-1 is not above 0"). CLI11's own checks let "nan" and "inf"
// through and call "abc" out of range.
CLI::Validator number_check(std::function<bool(double)> accept, std::string refusal,
                            std::string description) {
  return CLI::Validator(
      [accept = std::move(accept), refusal = std::move(refusal)](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (text.empty() || end == text.c_str() || *end != '\0') return "not a number: " + text;
        if (!std::isfinite(v)) return "not a finite number: " + text;
        return accept(v) ? std::string() : text + refusal;
      },
      std::move(description));
}

}  // namespace

CLI::Validator number_between(double lo, double hi) {
  return number_check([lo, hi](double v) { return v >= lo && v <= hi; },
                      " is not within " + g_text(lo) + " to " + g_text(hi),
                      "[" + g_text(lo) + ", " + g_text(hi) + "]");
}

CLI::Validator positive_number() {
  return number_check([](double v) { return v > 0; }, " is not above 0", "POSITIVE");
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
  cmd->add_option("--affine-retries", o.affine_retries,
                  "when the repair ends not clean, tetrahedralize, sort and repair again with the "
                  "stretch's factors in another order (diag(1.3, 1.1, 1.2), diag(1.2, 1.3, 1.1), "
                  "diag(1.3, 1.2, 1.1), diag(1.1, 1.3, 1.2), diag(1.2, 1.1, 1.3)), at most this "
                  "many times, and keep the first clean result, else the best (default " +
                      std::to_string(PipelineOptions{}.affine_retries) + ", every order; 0: never)")
      ->check(CLI::Range(0, 5));
  cmd->add_option("--affine-structure-retries", o.affine_structure_retries,
                  "when the repair ends clean but one patch holds more than " +
                      std::to_string(static_cast<int>(
                          std::lround(100 * PipelineOptions{}.poor_structure_share))) +
                      "% of the area (next to no sheets found), try the stretch's next orders "
                      "too, at most this many times within --affine-retries, and keep the clean "
                      "result with the most area in extrusion pairs (default " +
                      std::to_string(PipelineOptions{}.affine_structure_retries) +
                      "; 0: a clean result ends the retries)")
      ->check(CLI::Range(0, 5));
  cmd->add_option("--weld", o.weld,
                  "merge each vertex of an open edge into one within this distance (model units) "
                  "before validation, then split the open edges that such vertices lie on within "
                  "it (T-junctions): closes the cracks of exporters that tessellate each face "
                  "alone (default 0: off, only equal coordinates are one vertex)")
      ->check(number_between(0, 1e300));
  cmd->add_flag("--no-self-intersection-check", o.no_self_intersection_check,
                "trust the input not to self-intersect (saves the test on huge inputs)");
  cmd->add_flag("--no-tetgen-optimization", o.no_tetgen_optimization,
                "TetGen without its own mesh optimization (-O0), which by default flips the "
                "tets towards larger dihedral angles, away from the Delaunay mesh the method "
                "assumes");
  cmd->add_option("--timeout", o.timeout,
                  "seconds a tetrahedralization may take (default 600; the repair stops its later "
                  "runs past 20 times the first one's, at least 10 s)")
      ->check(number_between(1e-3, 86400.0));
  cmd->add_option("--max-triangles", o.max_triangles,
                  "refuse an input of more triangles than this (default 20000000)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1} << 31));
  cmd->add_option(
         "--memory-limit", o.memory_limit_mb,
         "megabytes the tetrahedralization may use (default: three quarters of the memory)")
      ->check(number_between(1.0, 1e9));
  cmd->add_option("--feature-angle", o.feature_angle,
                  "feature edges: normals of their two triangles differ by more than DEG degrees "
                  "(default 30)")
      ->check(number_between(0.0, 180.0));
  CLI::Option* size = cmd->add_option(
      "--size", o.size, "re-mesh the surface at edge length H before the tetrahedralization, "
                        "whether or not the automatic rule asks for it");
  size->check(positive_number());
  CLI::Option* no_resize =
      cmd->add_flag("--no-resize", o.no_resize, "never re-mesh the surface")->excludes(size);
  cmd->add_option("--fine-triangles", o.fine_triangles,
                  "re-mesh a surface of more triangles than this coarser, towards half as many "
                  "(feature lines divided anew), when the automatic rule re-meshes it or its "
                  "first sorting stops the method: the repair's time grows faster than the "
                  "surface (default " +
                      std::to_string(ResizeOptions{}.fine_triangles) + "; 0: never)")
      ->check(CLI::Range(std::size_t{0}, std::size_t{1} << 31))
      ->excludes(size)
      ->excludes(no_resize);
  cmd->add_flag("--no-repair", o.no_repair,
                "no degeneracy repair: sort the first tetrahedralization as it is");
  cmd->add_flag("--no-facing-pairs", o.no_facing_pairs,
                "pair patches by their rails only: no sheet split, no partner carved out by "
                "the 33-tets' facing");
  cmd->add_option("--max-repair-rounds", o.max_repair_rounds,
                  "tetrahedralizations the repair loop may add (default " +
                      std::to_string(RepairOptions{}.max_rounds) + ")")
      ->check(CLI::Range(0, 100));
  cmd->add_option("--max-polish-trials", o.max_polish_trials,
                  "single edits the repair may try, each judged by a new sorting, at the "
                  "prisms of fewer than 3 tets and small captive patches the rounds leave "
                  "(default " +
                      std::to_string(PolishOptions{}.max_trials) + "; 0: none)")
      ->check(CLI::Range(0, 100000));
  cmd->add_option("--max-round-share-change", o.max_round_share_change,
                  "largest fall of the paired share of the area, or rise of the largest "
                  "patch's share, for a repair round to keep the structure (default " +
                      g_text(RepairOptions{}.max_round_share_change) +
                      "; 1: rounds ranked by their counts alone)")
      ->check(number_between(0.0, 1.0));
  cmd->add_option("--min-structure-gain", o.min_structure_gain,
                  "how much more of the area in extrusion pairs the most structured repair "
                  "round must have than the result, for its single edits to be tried as well "
                  "(default " +
                      g_text(RepairOptions{}.min_structure_gain) + "; -1: never)")
      ->check(number_between(-1.0, 1.0));
  cmd->add_option("--structure-retries", o.structure_retries,
                  "times the repair may start a round again from the one before, with the "
                  "rails of its pairs held, when a round loses its structure (default " +
                      std::to_string(RepairOptions{}.structure_retries) + "; 0: never)")
      ->check(CLI::Range(0, 100));
  cmd->add_flag("--no-second-look", o.no_second_look,
                "leave the captive patches the repair ends with as they are: no second "
                "sorting that reads the 33-tets' facing more freely, neither at the end "
                "nor to judge the single edits");
  cmd->add_flag("--no-unfold", o.no_unfold,
                "leave the folds the repair's peels make in the surface: no vertex moved "
                "along the input after the repair to open them");
  cmd->add_option("--finer-retries", o.finer_retries,
                  "when the analysis ends with a degeneracy that stops the method at the "
                  "automatic size, analyse the surface re-meshed at half that size, and again "
                  "at half of that while it does better, at most this many times (default " +
                      std::to_string(PipelineOptions{}.finer_retries) + "; 0: never)")
      ->check(CLI::Range(0, 4));
  cmd->add_flag("-q,--quiet", o.quiet, "no progress lines on stderr");
  // Outputs never replace the input (hard links and symlinks included).
  cmd->parse_complete_callback([&o] {
    if (!o.report.empty() && names_same_file(o.input, o.report))
      throw CLI::ValidationError("--report", o.report + ": the report would overwrite the input");
    if (!o.stages.empty() && names_same_file(o.input, o.stages))
      throw CLI::ValidationError("--stages", o.stages + ": is the input file, not a folder");
  });
}

bool names_same_file(const std::string& a, const std::string& b) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) return fs::equivalent(a, b, ec);
  const fs::path ca = fs::weakly_canonical(a, ec);
  if (ec) return a == b;
  const fs::path cb = fs::weakly_canonical(b, ec);
  if (ec) return a == b;
  return ca == cb;
}

void print_input_changes(const nlohmann::json& r) {
  const auto& v = r["validation"];
  std::string changes;
  const auto add = [&](const std::string& text) {
    changes += (changes.empty() ? "" : "; ") + text;
  };
  if (const auto& w = v["weld"];
      w["merged_vertices"].get<int>() > 0 || w["split_edges"].get<int>() > 0) {
    const int split = w["split_edges"].get<int>();
    add("welded " + std::to_string(w["merged_vertices"].get<int>()) + " vertices within " +
        g_text(w["tolerance"].get<double>()) +
        (split > 0 ? " and split " + std::to_string(split) + (split == 1 ? " edge" : " edges") +
                         " at T-junctions"
                   : "") +
        " (" + std::to_string(w["open_edges_before"].get<int>()) + " open edges, " +
        std::to_string(w["open_edges_after"].get<int>()) + " left)");
  }
  if (const int turned = v["turned_triangles"].get<int>(); turned > 0)
    add(std::to_string(turned) + (turned == 1 ? " triangle" : " triangles") +
        " turned to agree with their neighbours");
  if (v["reoriented"].get<bool>()) add("shells facing the wrong way reversed");
  if (!changes.empty()) std::printf("validation: %s\n", changes.c_str());
}

void print_resizing(const nlohmann::json& r) {
  const auto& s = r["surface"];
  if (const auto& bodies = s["body_sizes"]; s["resized"].get<bool>() && bodies.size() > 1) {
    std::string sizes;
    for (std::size_t b = 0; b < bodies.size() && b < 4; ++b) {
      const double size = bodies[b].get<double>();
      sizes += (b ? ", " : "") + (size > 0 ? g_text(size) : std::string("kept"));
    }
    if (bodies.size() > 4) sizes += ", ...";
    std::printf("surface: re-meshed body by body, at sizes %s (%s); %d triangles sorted\n",
                sizes.c_str(), s["resize_reason"].get<std::string>().c_str(),
                s["triangles"].get<int>());
  } else if (s["resized"].get<bool>())
    std::printf("surface: re-meshed at size %g (%s); %d triangles sorted\n",
                s["target_size"].get<double>(), s["resize_reason"].get<std::string>().c_str(),
                s["triangles"].get<int>());
  // A finer run that did not do better: the summary is the one before it.
  if (const auto& f = s["finer_retry"];
      f["runs"].get<int>() > 0 && !f["why_not_kept"].get<std::string>().empty())
    std::printf("surface: also analysed re-meshed at size %g, not kept: %s\n",
                f["to_size"].get<double>(), f["why_not_kept"].get<std::string>().c_str());
}

void print_sorting_verdict(const nlohmann::json& r) {
  // Those that stop the method apart from those only counted, which a clean
  // sorting may keep (flat 12-tets on a curved face, fused rail segments…).
  std::string stopping, counted;
  for (const auto& [name, count] : r["degeneracies"].items()) {
    if (count.get<int>() <= 0) continue;
    const bool stops = std::any_of(kStructuralDegeneracies.begin(), kStructuralDegeneracies.end(),
                                   [&](const char* s) { return name == s; });
    (stops ? stopping : counted) += " " + name + ":" + std::to_string(count.get<int>());
  }
  if (stopping.empty() && counted.empty())
    std::printf("degeneracies: none\n");
  else if (stopping.empty())
    std::printf("degeneracies: none that stop the method; also counted:%s\n", counted.c_str());
  else
    std::printf("degeneracies that stop the method:%s%s%s\n", stopping.c_str(),
                counted.empty() ? "" : "; also counted:", counted.c_str());
  const double distance = r["surface"]["distance_to_input_relative"].get<double>();
  // Not clean with nothing that stops the method: the distance is why.
  const bool beyond = !r["clean"].get<bool>() && r["structural_degeneracies"].get<int>() == 0;
  std::printf("distance to the input: %.3f%% of the diagonal; %s\n", 100 * distance,
              r["clean"].get<bool>() ? "clean"
              : beyond               ? "not clean: beyond the distance budget"
                                     : "not clean");
}

PipelineOptions pipeline_options(const CommonOptions& o) {
  PipelineOptions p;
  p.affine = !o.no_affine;
  p.affine_retries = o.affine_retries;
  p.affine_structure_retries = o.affine_structure_retries;
  p.validate.check_self_intersections = !o.no_self_intersection_check;
  p.delaunay.time_limit_seconds = o.timeout;
  p.delaunay.tetgen_optimization = !o.no_tetgen_optimization;
  p.delaunay.memory_limit_bytes = static_cast<std::size_t>(o.memory_limit_mb * 1024 * 1024);
  p.max_triangles = o.max_triangles;
  p.resize_enabled = !o.no_resize;
  p.repair.enabled = !o.no_repair;
  p.repair.max_rounds = o.max_repair_rounds;
  p.repair.polish.max_trials = o.max_polish_trials;
  p.repair.max_round_share_change = o.max_round_share_change;
  p.repair.min_structure_gain = o.min_structure_gain;
  p.repair.structure_retries = o.structure_retries;
  p.repair.second_look_facing = !o.no_second_look;
  p.repair.unfold = !o.no_unfold;
  p.finer_retries = o.finer_retries;
  p.weld_tolerance = o.weld;
  p.sorting.split_sheets = p.sorting.carve_partners = !o.no_facing_pairs;
  p.resize.feature_angle_degrees = o.feature_angle;
  p.resize.target_size = o.size;
  p.resize.fine_triangles = o.fine_triangles;
  p.resize.force = o.size > 0;
  if (!o.quiet) {
    // Seconds since the options were made: every progress line's stamp.
    const auto elapsed = [start = std::chrono::steady_clock::now()] {
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    };
    p.progress = [elapsed](const std::string& stage, double seconds) {
      if (seconds < 0)
        std::fprintf(stderr, "[%8.3f s] %s ...\n", elapsed(), stage.c_str());
      else
        std::fprintf(stderr, "[%8.3f s] %s done in %.3f s\n", elapsed(), stage.c_str(), seconds);
    };
    p.note = [elapsed](const std::string& line) {
      std::fprintf(stderr, "[%8.3f s]   %s\n", elapsed(), line.c_str());
    };
  }
  return p;
}

}  // namespace hexsort::cli
