#include "pipeline.h"

#include <malloc.h>
#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <tuple>

#include "delaunay.h"
#include "io.h"
#include "text.h"

namespace hexsort {
namespace {

double clock_seconds(clockid_t clock) {
  timespec t{};
  if (clock_gettime(clock, &t) != 0) return 0.0;
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// The CPU seconds since `start`, into `timings.cpu` under `name`.
void add_cpu(Timings& timings, const std::string& name, const CpuSeconds& start) {
  const CpuSeconds now = cpu_seconds_now();
  timings.cpu.emplace_back(
      name, CpuSeconds{now.main_thread - start.main_thread, now.all_threads - start.all_threads});
}

// Times one stage into `timings` (wall and CPU) and tells the progress callback.
class StageClock {
 public:
  StageClock(const PipelineOptions& options, Timings& timings, std::string name)
      : options_(options),
        timings_(timings),
        name_(std::move(name)),
        start_(std::chrono::steady_clock::now()),
        cpu_start_(cpu_seconds_now()) {
    if (options_.progress) options_.progress(name_, -1.0);
  }
  ~StageClock() {
    double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    timings_.stages.emplace_back(name_, s);
    timings_.total += s;
    add_cpu(timings_, name_, cpu_start_);
    if (options_.progress) options_.progress(name_, s);
  }

 private:
  const PipelineOptions& options_;
  Timings& timings_;
  std::string name_;
  std::chrono::steady_clock::time_point start_;
  CpuSeconds cpu_start_;
};

// "diag(1.1, 1.2, 1.3)": Φ's factors, for the notes.
std::string diag_text(const Vec3& v) {
  char text[64];
  std::snprintf(text, sizeof text, "diag(%g, %g, %g)", v[0], v[1], v[2]);
  return text;
}

// "96%": a share of the area, for the notes.
std::string percent_text(double share) {
  return std::to_string(static_cast<int>(std::lround(100 * share))) + "%";
}

// Whether the surface is re-sized body by body (resize_bodies): several
// shells, none enclosing another. A body with cavities is one surface, its
// walls' thickness between them.
bool separate_bodies(const Analysis& a) {
  return a.validation.shells > 1 && a.validation.cavities == 0;
}

// Stage "prepare": re-size (automatic rule or forced), then the feature edges
// of the surface the tets will be built on. An automatic re-sizing whose
// output fails validation keeps the input (and says so); a forced one is an error.
Status prepare_surface(Analysis& a, const PipelineOptions& options) {
  a.input_surface = a.surface;
  ResizeInfo& info = a.resize_info;
  info = ResizeInfo{};
  bool resized = false;
  if (options.resize_enabled) {
    ResizeOptions ro = options.resize;
    ro.check_self_intersections = ro.check_self_intersections && options.validate.check_self_intersections;
    Result<SurfaceMesh> r = separate_bodies(a) ? resize_bodies(a.surface, ro, &info)
                                               : resize_surface(a.surface, ro, &info);
    if (r.ok()) {
      resized = info.resized;
      if (resized) a.surface = std::move(r.value());
    } else if (options.resize.force || r.status().code() == ErrorCode::kUsage) {
      return r.status();
    } else {
      info = ResizeInfo{};
      info.reason = "re-meshing failed, input kept: " + r.status().message();
    }
  } else {
    info.reason = "disabled";
  }
  a.features = find_feature_edges(a.surface, options.resize.feature_angle_degrees);
  if (!resized) {
    info.input_vertices = info.output_vertices = a.surface.vertices.size();
    info.input_triangles = info.output_triangles = a.surface.triangles.size();
    info.feature_edges = info.output_feature_edges = static_cast<int>(a.features.edges.size());
    info.corners = a.features.num_corners();
  }
  return Status::Ok();
}

Status run_stages(Analysis& a, SurfaceMesh surface, const PipelineOptions& options) {
  a.input_vertices = surface.vertices.size();
  a.input_triangles = surface.triangles.size();
  {
    StageClock clock(options, a.timings, "validate");
    if (options.weld_tolerance > 0)
      surface = weld_open_edges(std::move(surface), options.weld_tolerance, &a.weld,
                                options.weld_search_limit);
    surface = remove_unused_vertices(std::move(surface), &a.unused_vertices);
    Result<SurfaceMesh> valid = validate_surface(std::move(surface), options.validate, &a.validation);
    if (!valid.ok()) {
      if (!a.weld.t_junction_search_stopped || valid.status().code() != ErrorCode::kBadInput)
        return valid.status();
      return Status::BadInput(valid.status().message() +
                              "; --weld gave up its search for T-junctions (too many long open "
                              "edges packed close), so it split none");
    }
    a.surface = std::move(valid.value());
  }
  {
    StageClock clock(options, a.timings, "prepare");
    Status s = prepare_surface(a, options);
    if (!s.ok()) return s;
  }
  {
    StageClock clock(options, a.timings, "affine");
    a.phi = symmetry_breaking_map(a.surface, options.affine);
  }
  // Delaunay, sorting and the repair loop, timed apart: "delaunay" and
  // "sorting" are the first round's, "repair" all the rest.
  if (options.progress) options.progress("delaunay, sorting and repair", -1.0);
  RepairOptions repair = options.repair;
  repair.feature_angle_degrees = options.resize.feature_angle_degrees;
  if (options.note) repair.note = options.note;
  // One budget for re-sizing and repair: the repairs measure against the
  // input, so they spend what the re-sizing left of it.
  repair.distance_budget_relative = options.resize.distance_budget_relative;
  a.distance_budget = options.resize.distance_budget_relative;
  // A too fine surface the rule kept is re-meshed coarser after all when its
  // first sorting stops the method (run_with_coarser_retry): the repair of so
  // many triangles is slow, and it would run for every stretch. Only where the
  // rule itself decided (kept_too_fine: not forced, not re-meshed, a limit).
  // Separate bodies are each decided by the rule (resize_bodies), and the
  // retry re-meshes only those it kept too fine.
  const bool too_fine_kept = separate_bodies(a)
                                 ? a.resize_info.kept_too_fine_bodies > 0
                                 : kept_too_fine(a.resize_info.stats, options.resize);
  const bool test_too_fine = options.resize_enabled && options.repair.enabled && too_fine_kept;
  const CpuSeconds cpu_start = cpu_seconds_now();
  const int attempts =
      1 + (options.affine && options.repair.enabled ? std::max(0, options.affine_retries) : 0);
  // How far preparation and repair moved the surface, both ways: as the loop
  // measured it, else (no budget) measured here.
  const auto distance_of = [&](const Repaired& r) {
    if (r.info.rounds == 0 && r.info.repairs.empty()) return a.resize_info.hausdorff;
    return r.info.kept_distance >= 0 ? r.info.kept_distance
                                     : relative_surface_distance(a.input_surface, r.surface);
  };
  const auto within_budget = [&](double distance) {
    return a.distance_budget <= 0 || distance <= a.distance_budget;
  };
  // Settled before not settled (clean, when the surface started within the
  // budget); of those, the most area in pairs; of the rest, within their
  // limit first, then by degeneracy_score.
  const auto rank = [&](const AffineAttempt& t) {
    const bool within = t.distance_limit < 0 || t.distance <= t.distance_limit;
    return std::make_tuple(!within, t.structural, t.settled ? -t.shares.paired : 0.0, t.repairable);
  };
  std::optional<Repaired> kept;
  AffineMap kept_phi;
  bool have_settled = false;  // a settled attempt is among those made
  int structure_retries_made = 0;
  double first_delaunay = 0, first_sorting = 0, first_repair = 0, retry_seconds = 0;
  for (int attempt = 0; attempt < attempts; ++attempt) {
    const AffineMap phi =
        attempt == 0 ? a.phi : symmetry_breaking_map(a.surface, options.affine, attempt);
    const auto t0 = std::chrono::steady_clock::now();
    RepairOptions this_repair = repair;
    this_repair.stop_when_first_sorting_stops = test_too_fine && attempt == 0;
    Result<Repaired> r = sort_with_repairs(a.surface, a.input_surface, phi, this_repair,
                                           options.delaunay, options.sorting);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (r.ok() && r->info.stopped_after_first_sorting) {
      a.too_fine_first_sorting = degeneracy_score(r->sorting).structural;
      a.timings.total += seconds;
      return Status::Ok();
    }
    if (!r.ok()) {
      if (!kept) return r.status();
      // A retry that fails (TetGen past its limits, say) leaves the attempts
      // before it; its time is the repair's all the same.
      retry_seconds += seconds;
      if (options.note)
        options.note("the retry with " + diag_text(phi.scale) + " failed: " + r.status().message() +
                     "; the attempts before it stand");
      break;
    }
    if (attempt == 0) {
      first_delaunay = r->info.delaunay_seconds;
      first_sorting = r->info.sorting_seconds;
      first_repair = r->info.repair_seconds;
    } else {
      retry_seconds += seconds;
    }
    AffineAttempt tried;
    tried.scale = phi.scale;
    const DegeneracyScore score = degeneracy_score(r->sorting);
    tried.structural = score.structural;
    tried.repairable = score.repairable;
    tried.distance = distance_of(*r);
    tried.clean = tried.structural == 0 && within_budget(tried.distance);
    tried.distance_limit = r->info.distance_limit;
    tried.settled = tried.structural == 0 &&
                    (tried.distance_limit < 0 || tried.distance <= tried.distance_limit);
    tried.shares = patch_area_shares(r->surface, r->sorting);
    tried.seconds = seconds;
    a.affine_attempts.push_back(tried);
    if (!kept || rank(tried) < rank(a.affine_attempts[a.kept_affine_attempt])) {
      kept = std::move(r.value());
      kept_phi = phi;
      a.kept_affine_attempt = attempt;
    }
    // Judged as the rails and the plain splits left it: a patch the carving
    // of an edge sheet cut (SortingOptions::carve_edge_sheets) counts whole.
    const bool poor = tried.settled && tried.shares.largest_uncarved > options.poor_structure_share;
    if ((tried.settled && !poor) || attempt + 1 == attempts) break;
    // Once a settled attempt is kept, the attempts after it are for structure.
    have_settled = have_settled || tried.settled;
    if (have_settled && structure_retries_made++ == options.affine_structure_retries) break;
    if (options.note) {
      const std::string again =
          ": delaunay, sorting and repair again with " +
          diag_text(symmetry_breaking_map(a.surface, options.affine, attempt + 1).scale);
      if (poor)
        options.note(std::string(tried.clean ? "clean" : "no degeneracy that stops the method") +
                     " with " + diag_text(phi.scale) + ", but one patch holds " +
                     percent_text(tried.shares.largest_uncarved) + " of the area" +
                     (tried.shares.largest_uncarved > tried.shares.largest
                          ? " before an edge sheet was carved out of it"
                          : "") +
                     again);
      else
        options.note("not clean with " + diag_text(phi.scale) + " (" +
                     (tried.structural > 0 ? stopping_the_method(tried.structural)
                                           : std::string("beyond the distance budget")) +
                     ")" + again);
    }
  }
  add_cpu(a.timings, "delaunay_sorting_repair", cpu_start);
  // The first attempt's tetrahedralization and sorting; the retries are
  // repair work.
  a.repair_info = std::move(kept->info);
  a.phi = kept_phi;
  a.timings.stages.emplace_back("delaunay", first_delaunay);
  a.timings.stages.emplace_back("sorting", first_sorting);
  a.timings.stages.emplace_back("repair", first_repair + retry_seconds);
  a.timings.total += first_delaunay + first_sorting + first_repair + retry_seconds;
  a.timings.affine_retries = retry_seconds;
  // The steps are the kept attempt's loop; the rest of the stage (the other
  // attempts, and a retry's own tetrahedralization and sorting) apart, so
  // that they still add up to it.
  if (a.affine_attempts.size() > 1)
    a.repair_info.repair_step_seconds["other_attempts"] =
        std::max(0.0, first_repair + retry_seconds - a.repair_info.repair_seconds);
  if (options.progress) {
    options.progress("delaunay", first_delaunay);
    options.progress("sorting", first_sorting);
    const RepairInfo& info = a.repair_info;
    std::string what = "repair (round " + std::to_string(info.rounds) + " of " +
                       std::to_string(info.degeneracies_per_round.size() - 1) + " kept";
    if (info.polish.trials > 0)
      what += "; " + std::to_string(info.polish.kept_total()) + " of " +
              std::to_string(info.polish.trials) + " single edits kept";
    if (a.affine_attempts.size() > 1)
      what += "; attempt " + std::to_string(a.kept_affine_attempt + 1) + " of " +
              std::to_string(a.affine_attempts.size()) + " kept";
    options.progress(what + ")", first_repair + retry_seconds);
  }
  a.repair_info.distance_to_input = a.affine_attempts[a.kept_affine_attempt].distance;
  if (a.repair_info.rounds > 0 || !a.repair_info.repairs.empty()) {
    a.surface = std::move(kept->surface);
    a.features = find_feature_edges(a.surface, options.resize.feature_angle_degrees);
  }
  a.tets = std::move(kept->tets);
  a.tetgen_switches = tetgen_switches(options.delaunay);
  a.sorting = std::move(kept->sorting);
  return Status::Ok();
}

// The degeneracies that stop the method in the kept attempt, and whether it
// is within the distance budget.
int structural_of(const Analysis& a) {
  return a.affine_attempts[a.kept_affine_attempt].structural;
}
bool within_budget_of(const Analysis& a) {
  const AffineAttempt& t = a.affine_attempts[a.kept_affine_attempt];
  return a.distance_budget <= 0 || t.distance <= a.distance_budget;
}

// What `b`, a later run of a.input_surface, keeps of `a`: the input as read
// (before the weld and the unused vertices' removal) and its validation.
void keep_input_as_read(const Analysis& a, Analysis& b) {
  b.input_vertices = a.input_vertices;
  b.input_triangles = a.input_triangles;
  b.unused_vertices = a.unused_vertices;
  b.validation = a.validation;
}

// The reading (analyze_file's), which stays a stage of its own when a later
// run takes the first one's place: its stages appended to `out`, its seconds
// returned.
double reading_stages(const Timings& t, std::vector<std::pair<std::string, double>>& out) {
  double read = 0;
  for (const auto& stage : t.stages)
    if (stage.first == "read") {
      out.push_back(stage);
      read += stage.second;
    }
  return read;
}

// The parts of `a`, the first run's, that stay the analysis' when a later run
// `b` (of a.input_surface) takes its place: the input as read and validated,
// and the first run's time as `stage` (the reading apart, which stays a stage
// of its own).
void take_run(Analysis& a, Analysis& b, const std::string& stage) {
  keep_input_as_read(a, b);
  std::vector<std::pair<std::string, double>> stages;
  const double read = reading_stages(a.timings, stages);
  stages.emplace_back(stage, a.timings.total - read);
  for (const auto& st : b.timings.stages) stages.push_back(st);
  b.timings.stages = std::move(stages);
  b.timings.total += a.timings.total;
  std::swap(a, b);
}

// run_stages; when the surface is a too fine one the rule kept and its first
// sorting stops the method (Analysis::too_fine_first_sorting), again on it
// re-meshed coarser (ResizeOptions::too_fine_when_kept).
Status run_with_coarser_retry(Analysis& a, SurfaceMesh surface, const PipelineOptions& options) {
  Status s = run_stages(a, std::move(surface), options);
  if (!s.ok() || a.too_fine_first_sorting == 0) return s;
  if (options.note)
    options.note(stopping_the_method(a.too_fine_first_sorting) + " in the first sorting of " +
                 std::to_string(a.surface.triangles.size()) +
                 " triangles: re-meshed coarser and analysed again");
  PipelineOptions coarser = options;
  coarser.resize.too_fine_when_kept = true;
  Analysis b;
  b.input_path = a.input_path;
  s = run_stages(b, a.input_surface, coarser);
  if (!s.ok()) return s;
  b.too_fine_first_sorting = a.too_fine_first_sorting;
  b.resize_info.reason +=
      "; its first sorting as given left " + stopping_the_method(a.too_fine_first_sorting);
  take_run(a, b, "too_fine_first_sorting");
  return Status::Ok();
}

// run_with_coarser_retry, then PipelineOptions::finer_retries, which start
// again from the validated input (validating it again changes nothing).
Status run_with_finer_retry(Analysis& a, SurfaceMesh surface, const PipelineOptions& options) {
  Status s = run_with_coarser_retry(a, std::move(surface), options);
  if (!s.ok()) return s;
  const ResizeInfo z = a.resize_info;  // the first run's
  if (options.finer_retries <= 0 || !options.resize_enabled || options.resize.force ||
      !options.repair.enabled || a.affine_attempts.empty() || structural_of(a) == 0 ||
      z.stats.triangles == 0)
    return Status::Ok();
  ResizeOptions own = options.resize;
  own.force = true;
  own.target_size = 0;
  FinerRetry retry;
  // Separate bodies re-sized one by one (resize_bodies) are each halved from
  // their own rule's size; the sizes reported are the largest body's.
  const bool by_body = !z.body_rule_sizes.empty();
  std::size_t largest = 0;
  for (std::size_t b = 0; b < z.body_areas.size(); ++b)
    if (z.body_areas[b] > z.body_areas[largest]) largest = b;
  retry.from_size = by_body     ? z.body_rule_sizes[largest]
                    : z.resized ? z.target_size
                                : decide_resize(z.stats, own).target_size;
  retry.structural_before = structural_of(a);
  std::vector<std::pair<std::string, double>> stages;
  const double read = reading_stages(a.timings, stages);
  double other_runs = 0;  // the seconds of the runs not kept
  double size = retry.from_size;
  for (int run = 0; run < options.finer_retries; ++run) {
    const double to = size / 2;
    const double scale = to / retry.from_size;  // of each body's rule size
    double needed = 0;
    if (by_body)
      for (std::size_t b = 0; b < z.body_areas.size(); ++b)
        needed += isotropic_triangles(z.body_areas[b], z.body_rule_sizes[b] * scale);
    else
      needed = isotropic_triangles(z.stats.area, to);
    if (!(to > 0) || (options.resize.fine_triangles > 0 &&
                      needed > static_cast<double>(options.resize.fine_triangles)))
      break;
    ++retry.runs;
    retry.to_size = to;
    if (options.note)
      options.note(stopping_the_method(structural_of(a)) +
                   (by_body ? " left with each body at " + g_text(scale * 2) +
                                  " of its own size: re-meshed at half that and analysed again"
                            : " left at size " + g_text(size) +
                                  ": re-meshed at half that size and analysed again"));
    PipelineOptions finer = options;
    finer.resize.force = true;
    finer.resize.target_size = by_body ? 0.0 : to;
    finer.resize.size_scale = by_body ? scale : 1.0;
    finer.resize.refuse_beyond_budget = true;  // such a run could not be kept
    Analysis b;
    b.input_path = a.input_path;
    const Status t = run_stages(b, a.input_surface, finer);
    if (!t.ok()) {
      retry.structural_after = -1;
      retry.why = t.message();
      break;
    }
    retry.structural_after = structural_of(b);
    if (!within_budget_of(b) || retry.structural_after >= structural_of(a)) {
      retry.why = within_budget_of(b) ? stopping_the_method(retry.structural_after) + " left"
                                      : "beyond the distance budget";
      other_runs += b.timings.total;
      break;
    }
    // Better: the analysis from now on, with the input as read.
    retry.kept = true;
    retry.kept_size = to;
    retry.why.clear();
    keep_input_as_read(a, b);
    other_runs += a.timings.total - read;
    b.timings.total += read;
    std::swap(a, b);
    size = to;
    if (structural_of(a) == 0) break;
  }
  if (retry.runs == 0) return Status::Ok();
  if (retry.kept && by_body) {
    a.resize_info.reason = z.reason + "; " + stopping_the_method(retry.structural_before) +
                           " left: re-meshed finer, each body at " +
                           g_text(retry.kept_size / retry.from_size) + " of its rule's size";
  } else if (retry.kept) {
    a.resize_info.reason =
        (z.resized
             ? z.reason + "; " + stopping_the_method(retry.structural_before) + " left at size " +
                   g_text(retry.from_size)
             : stopping_the_method(retry.structural_before) + " left on the surface as given (" +
                   z.reason + ") at the rule's size " + g_text(retry.from_size)) +
        ": re-meshed finer, at " + g_text(retry.kept_size);
  }
  // The reading first, the runs not kept next, then the kept run's stages.
  stages.emplace_back(retry.kept ? "finer_retry_earlier_runs" : "finer_retry", other_runs);
  for (const auto& stage : a.timings.stages)
    if (stage.first != "read") stages.push_back(stage);
  a.timings.stages = std::move(stages);
  a.timings.total += other_runs;
  a.finer_retry = retry;
  return Status::Ok();
}

}  // namespace

CpuSeconds cpu_seconds_now() {
  return {clock_seconds(CLOCK_THREAD_CPUTIME_ID), clock_seconds(CLOCK_PROCESS_CPUTIME_ID)};
}

Result<Analysis> analyze_surface(SurfaceMesh surface, const PipelineOptions& options) {
  prefork_tetgen();  // while this process is at its smallest (else at the first run)
  Analysis a;
  Status s = run_with_finer_retry(a, std::move(surface), options);
  if (!s.ok()) return s;
  return a;
}

Result<Analysis> analyze_file(const std::string& path, const PipelineOptions& options) {
  prefork_tetgen();  // while this process is at its smallest (else at the first run)
  Analysis a;
  a.input_path = path;
  SurfaceMesh surface;
  {
    StageClock clock(options, a.timings, "read");
    Result<SurfaceMesh> read = read_surface(path);
    if (!read.ok()) return read.status();
    surface = std::move(read.value());
    if (surface.triangles.size() > options.max_triangles)
      return Status::BadInput(path + ": " + std::to_string(surface.triangles.size()) +
                              " triangles, more than the limit of " + std::to_string(options.max_triangles));
  }
  Status s = run_with_finer_retry(a, std::move(surface), options);
  if (!s.ok()) {
    // Every failure names the file, internal ones (a TetGen crash) included.
    if (s.message().rfind(path, 0) == 0) return s;
    if (s.code() == ErrorCode::kBadInput) return Status::BadInput(path + ": " + s.message());
    if (s.code() == ErrorCode::kInternal) return Status::Internal(path + ": " + s.message());
    if (s.code() == ErrorCode::kUsage) return Status::Usage(path + ": " + s.message());
    return s;
  }
  return a;
}

bool tune_allocator() {
  // Setting either turns off glibc's own sliding threshold, so both are set.
  const bool mmap_ok = mallopt(M_MMAP_THRESHOLD, 256 << 20) == 1;
  const bool trim_ok = mallopt(M_TRIM_THRESHOLD, 1 << 30) == 1;
  return mmap_ok && trim_ok;
}

}  // namespace hexsort
