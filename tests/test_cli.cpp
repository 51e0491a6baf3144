// End-to-end tests of the hexsort binary: exit codes, messages, report keys.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "io.h"
#include "shapes.h"

namespace hexsort {
namespace {

namespace fs = std::filesystem;

struct RunResult {
  int code;
  std::string out;  // stdout and stderr together
};

RunResult run(const std::string& args) {
  std::string cmd = std::string(HEXSORT_BINARY) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return {-1, "popen failed"};
  std::string out;
  std::array<char, 4096> buf;
  while (std::size_t n = fread(buf.data(), 1, buf.size(), p)) out.append(buf.data(), n);
  int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("hexsort_cli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const std::string& name, const SurfaceMesh& m) {
    EXPECT_TRUE(write_surface(path(name), m).ok());
    return path(name);
  }
  fs::path dir_;
};

TEST_F(Cli, AnalyzeBoxWritesReportAndStages) {
  std::string in = write("box.stl", testing::box_surface(100, 60, 40, 2.0));
  RunResult r = run("analyze " + in + " --report " + path("r.json") + " --stages " + path("st") + " -q");
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream f(path("r.json"));
  nlohmann::json j = nlohmann::json::parse(f);
  for (const char* key : {"input", "delaunay", "labels", "prisms", "rails", "patches",
                          "extrusion_pairs", "secondary_prisms", "ducts", "degeneracies", "timings"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["labels"]["64"], 4);
  EXPECT_EQ(j["prisms"]["primary"], 12);
  EXPECT_EQ(j["prisms"]["regular"], 4);
  EXPECT_EQ(j["prisms"]["degenerate"], 8);
  EXPECT_EQ(j["prisms"]["lone_34_components"], 0);  // the box's 34-tets all end prisms
  EXPECT_EQ(j["patches"]["sheet_splits"], 0);  // its patches are bounded by rails
  EXPECT_EQ(j["degeneracies"]["rail_end_gaps"], 0);
  EXPECT_EQ(j["structural_degeneracies"], 0);
  EXPECT_EQ(j["clean"], true);
  EXPECT_NE(r.out.find("; clean\n"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("stop the method:"), std::string::npos) << r.out;
  EXPECT_EQ(j["patches"]["total"], 14);
  EXPECT_EQ(j["patches"]["extrusion"], 2);
  // The summary says how much of the area the pairs hold, as the report does.
  char area[96];
  std::snprintf(area, sizeof area, "area: %.0f%% in extrusion pairs, %.0f%% in the largest patch",
                100 * j["patches"]["paired_area_share"].get<double>(),
                100 * j["patches"]["largest_area_share"].get<double>());
  EXPECT_NE(r.out.find(area), std::string::npos) << r.out;
  EXPECT_EQ(j["patches"]["edge"], 12);
  EXPECT_EQ(j["extrusion_pairs"], 1);
  EXPECT_EQ(j["secondary_prisms"], 12);
  EXPECT_EQ(j["delaunay"]["steiner_points"], 0);
  EXPECT_EQ(j["delaunay"]["switches"], "pYQn");
  EXPECT_TRUE(j["timings"].contains("delaunay"));
  EXPECT_TRUE(j["timings"].contains("sorting"));
  EXPECT_TRUE(j["timings"].contains("total"));
  EXPECT_TRUE(j["timings"].contains("repair"));
  EXPECT_TRUE(j["timings"]["repair_steps"].contains("distance"));
  EXPECT_TRUE(j["timings"]["repair_steps"].contains("plan_and_edit"));
  EXPECT_TRUE(j["timings"]["repair_overlapped"].contains("distance"));
  EXPECT_EQ(j["repair_polish"]["trials"], 0);  // nothing structural to polish
  EXPECT_EQ(j["repair_rounds"], 0);  // the box is clean: nothing to repair
  EXPECT_EQ(j["repair_structure_guard"]["count_only_round"], 0);  // the same round
  EXPECT_EQ(j["repair_structure_guard"]["count_only_handed_on"], true);
  EXPECT_EQ(j["repair_structure_guard"]["discarded_polish_trials"], 0);
  EXPECT_EQ(j["repair_structure_retries"], 0);
  EXPECT_EQ(j["surface"]["distance_to_input_relative"], 0.0);
  for (const auto& n : j["repair_structural_per_round"]) EXPECT_EQ(n, 0);
  // Every round after the first was tetrahedralized where its edits reached.
  EXPECT_EQ(j["repair_local_tetrahedralizations"].get<std::size_t>(),
            j["repair_structural_per_round"].size() - 1);
  // The largest patch is the top or the bottom, less the strips at its edges.
  const double share = j["patches"]["largest_area_share"];
  EXPECT_GT(share, 0.1);
  // Top and bottom are the pair, where the medial sheet is: at most the
  // 60 x 20 middle of each (the box less its thickness).
  EXPECT_GT(j["patches"]["paired_area_share"].get<double>(), 0.03);
  EXPECT_LT(j["patches"]["paired_area_share"].get<double>(), 2 * 1200.0 / 24800.0);
  EXPECT_LT(share, 6000.0 / 24800.0);
  for (const char* f : {"tets.vtu", "prisms.vtu", "patches.vtu", "rails.vtu"})
    EXPECT_TRUE(fs::exists(dir_ / "st" / f)) << f;
  // Nothing but the outputs: no temporary file left behind.
  for (const auto& e : fs::directory_iterator(dir_ / "st"))
    EXPECT_EQ(e.path().extension(), ".vtu") << e.path();
}

// A thin lens has no rim prism: one patch facing itself, which the sorting
// splits into the two sides of a sheet unless told to pair by rails only.

// The box sorts the same with TetGen's optimization off, and the report says
// which switches ran.
TEST_F(Cli, NoTetGenOptimizationOption) {
  std::string in = write("box.stl", testing::box_surface(100, 60, 40, 2.0));
  RunResult r =
      run("analyze " + in + " --no-tetgen-optimization --report " + path("r.json") + " -q");
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream f(path("r.json"));
  nlohmann::json j = nlohmann::json::parse(f);
  EXPECT_EQ(j["delaunay"]["switches"], "pYQnO0");
  EXPECT_EQ(j["delaunay"]["steiner_points"], 0);
  EXPECT_EQ(j["labels"]["64"], 4);
  EXPECT_EQ(j["prisms"]["primary"], 12);
  EXPECT_EQ(j["patches"]["total"], 14);
  EXPECT_EQ(j["extrusion_pairs"], 1);
}
// A slab with a soft crease (so re-meshed) of more triangles than
// --fine-triangles is re-meshed coarser, and sorts clean into its sheet; 0
// re-meshes it at its own size; a size asked for or --no-resize excludes it.
// A needle box sorted at one edge across is analysed again at half the size,
// and the summary says so; --finer-retries 0 keeps the first run.
TEST_F(Cli, FinerRetriesOption) {
  const std::string in = write("needle.stl", testing::coarse_box(10, 1, 1));
  for (bool retry : {true, false}) {
    RunResult r =
        run("analyze " + in + (retry ? "" : " --finer-retries 0") + " --report " + path("n.json"));
    ASSERT_EQ(r.code, 0) << r.out;
    std::ifstream f(path("n.json"));
    const nlohmann::json j = nlohmann::json::parse(f);
    EXPECT_EQ(j["clean"], retry) << r.out;
    EXPECT_EQ(j["surface"]["finer_retry"]["runs"], retry ? 1 : 0);
    EXPECT_EQ(j["surface"]["target_size"], retry ? 0.5 : 1.0);
    EXPECT_EQ(r.out.find("surface: re-meshed at size 0.5 (") != std::string::npos, retry) << r.out;
    EXPECT_EQ(r.out.find("left at size 1: re-meshed at half that size and analysed again") !=
                  std::string::npos,
              retry)
        << r.out;
  }
}

// A box whose top face was exported with its own copies of the edge vertices,
// 1e-6 off: refused as open, with the weld that closes it; with --weld, the
// same analysis as the box itself.
TEST_F(Cli, WeldOption) {
  const SurfaceMesh box = testing::box_surface(100, 60, 40, 4.0);
  const SurfaceMesh crack = testing::cracked_top(box, 1e-6);
  const std::string in = write("crack.obj", crack);
  RunResult r = run("analyze " + in + " -q");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(
      r.out.find(
          "a crack between separately exported faces, which welding them closes (--weld 1.1e-06)"),
      std::string::npos)
      << r.out;

  r = run("analyze " + in + " --weld 1.1e-06 -q --report " + path("welded.json"));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("validation: welded " +
                       std::to_string(crack.vertices.size() - box.vertices.size()) +
                       " vertices within 1.1e-06 ("),
            std::string::npos)
      << r.out;
  r = run("analyze " + write("box.obj", box) + " -q --report " + path("box.json"));
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream fw(path("welded.json"));
  std::ifstream fb(path("box.json"));
  const nlohmann::json w = nlohmann::json::parse(fw);
  const nlohmann::json b = nlohmann::json::parse(fb);
  EXPECT_EQ(w["validation"]["weld"]["tolerance"], 1.1e-6);
  EXPECT_GT(w["validation"]["weld"]["open_edges_before"].get<int>(), 0);
  EXPECT_EQ(w["validation"]["weld"]["open_edges_after"], 0);
  EXPECT_EQ(w["validation"]["weld"]["merged_vertices"],
            static_cast<int>(crack.vertices.size() - box.vertices.size()));
  EXPECT_EQ(w["validation"]["unused_vertices_removed"], w["validation"]["weld"]["merged_vertices"]);
  EXPECT_EQ(b["validation"]["weld"]["tolerance"], 0.0);
  for (const char* key :
       {"surface", "labels", "prisms", "patches", "extrusion_pairs", "degeneracies"})
    EXPECT_EQ(w[key], b[key]) << key;

  r = run("analyze " + in + " --weld -1");
  EXPECT_EQ(r.code, 2) << r.out;
}

// The same top divides the edges it shares with the sides at their midpoints
// too: the refusal says so, and the weld it names splits those edges.
TEST_F(Cli, WeldOptionSplitsTJunctions) {
  const SurfaceMesh box = testing::box_surface(100, 60, 40, 4.0);
  const SurfaceMesh t = testing::t_junction_top(box, 1e-6);
  const std::string in = write("t.obj", t);
  RunResult r = run("analyze " + in + " -q");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("that divide their shared edges differently, which welding them closes "
                       "(--weld 1.1e-06)"),
            std::string::npos)
      << r.out;
  const std::size_t midpoints = t.vertices.size() - testing::cracked_top(box, 1e-6).vertices.size();
  r = run("analyze " + in + " --weld 1.1e-06 -q --report " + path("t.json"));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find(" vertices within 1.1e-06 and split " + std::to_string(midpoints) +
                       " edges at T-junctions ("),
            std::string::npos)
      << r.out;
  std::ifstream f(path("t.json"));
  const nlohmann::json w = nlohmann::json::parse(f)["validation"]["weld"];
  EXPECT_EQ(w["split_edges"], static_cast<int>(midpoints));
  EXPECT_EQ(w["t_junction_vertices"], static_cast<int>(midpoints));
  EXPECT_EQ(w["open_edges_after"], 0);
}

TEST_F(Cli, FineTrianglesOption) {
  const SurfaceMesh slab = testing::bent_slab(40, 20, 6, 0.5, 25);
  ASSERT_GT(slab.triangles.size(), 16000u);
  std::string in = write("slab.stl", slab);
  for (const char* limit : {"8000", "0"}) {
    RunResult r =
        run("analyze " + in + " --fine-triangles " + limit + " --report " + path("r.json") + " -q");
    ASSERT_EQ(r.code, 0) << r.out;
    std::ifstream f(path("r.json"));
    nlohmann::json j = nlohmann::json::parse(f);
    const bool limited = std::string(limit) != "0";
    // The summary says how the surface was re-meshed.
    EXPECT_NE(r.out.find("surface: re-meshed at size "), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("; too fine (") != std::string::npos, limited) << r.out;
    EXPECT_TRUE(j["surface"]["resized"].get<bool>()) << limit;
    EXPECT_EQ(j["surface"]["too_fine"], limited) << limit;
    const std::string reason = j["surface"]["resize_reason"];
    EXPECT_EQ(reason.find("; too fine (" + std::to_string(slab.triangles.size()) +
                          " triangles, above 8000)") != std::string::npos,
              limited)
        << reason;
    if (limited)
      EXPECT_LT(j["surface"]["triangles"].get<int>(), 8000);
    else
      EXPECT_GT(j["surface"]["triangles"].get<int>(), 12000);
    EXPECT_TRUE(j["clean"].get<bool>()) << limit;
    EXPECT_GE(j["extrusion_pairs"].get<int>(), 1) << limit;
  }
  // The abstraction's summary says so too: its sheets are the re-meshed surface's.
  RunResult sheets =
      run("abstract " + in + " --fine-triangles 8000 -o " + path("sheets.vtu") + " -q");
  ASSERT_EQ(sheets.code, 0) << sheets.out;
  EXPECT_NE(sheets.out.find("surface: re-meshed at size "), std::string::npos) << sheets.out;
  EXPECT_NE(sheets.out.find("; too fine ("), std::string::npos) << sheets.out;
  EXPECT_EQ(run("analyze " + in + " --fine-triangles 8000 --size 3").code, 2);
  EXPECT_EQ(run("analyze " + in + " --fine-triangles 8000 --no-resize").code, 2);
  EXPECT_EQ(run("analyze " + in + " --fine-triangles -1").code, 2);
}

TEST_F(Cli, NoFacingPairsLeavesTheLensOneCaptivePatch) {
  std::string in = write("lens.stl", testing::ellipsoid_surface(6, 5, 1, 10, 1.0));
  for (bool facing : {true, false}) {
    const std::string report = path(facing ? "with.json" : "without.json");
    RunResult r = run("analyze " + in + " --no-resize --no-repair --report " + report + " -q" +
                      (facing ? "" : " --no-facing-pairs"));
    ASSERT_EQ(r.code, 0) << r.out;
    std::ifstream f(report);
    nlohmann::json j = nlohmann::json::parse(f);
    EXPECT_EQ(j["patches"]["sheet_splits"], facing ? 1 : 0);
    EXPECT_EQ(j["patches"]["captive"], facing ? 0 : 1);
    EXPECT_EQ(j["extrusion_pairs"], facing ? 1 : 0);
  }
}

// The heatsink's first fin keeps a captive patch through the rounds; the
// single edits after them remove it, unless told to try none.
TEST_F(Cli, PolishTrialsOption) {
  const std::string in = std::string(HEXSORT_DATA_DIR) + "/fin_small.stl";
  for (int trials : {64, 0}) {
    const std::string report = path("fin" + std::to_string(trials) + ".json");
    RunResult r = run("analyze " + in + " --max-polish-trials " + std::to_string(trials) +
                      " --affine-retries 0 --finer-retries 0 --report " + report + " -q");
    ASSERT_EQ(r.code, 0) << r.out;
    std::ifstream f(report);
    nlohmann::json j = nlohmann::json::parse(f);
    const nlohmann::json& polish = j["repair_polish"];
    EXPECT_EQ(j["degeneracies"]["captive_patches"], trials ? 0 : 1);
    // The summary and the report say whether the method can go on.
    EXPECT_EQ(j["clean"], trials != 0);
    EXPECT_EQ(j["structural_degeneracies"].get<int>() > 0, trials == 0);
    EXPECT_EQ(
        r.out.find("degeneracies that stop the method: captive_patches:1") != std::string::npos,
        trials == 0)
        << r.out;
    EXPECT_NE(r.out.find(trials ? "; clean\n" : "; not clean\n"), std::string::npos) << r.out;
    if (trials) {
      EXPECT_GE(polish["trials"].get<int>(), 1);
      EXPECT_LE(polish["trials"].get<int>(), trials);
      EXPECT_GE(polish["kept"]["collapse"].get<int>(), 1);
      EXPECT_EQ(j["repairs"]["polish_collapse"], polish["kept"]["collapse"]);
      EXPECT_TRUE(j["timings"]["repair_steps"].contains("polish"));
      EXPECT_TRUE(j["timings"]["repair_polish_steps"].contains("sort"));
      // CPU seconds per stage: the distances to the input run on another
      // thread, so the process spends more than its main thread.
      const nlohmann::json& cpu = j["timings"]["cpu"];
      for (const char* stage : {"read", "validate", "prepare", "affine", "delaunay_sorting_repair"})
        EXPECT_TRUE(cpu.contains(stage)) << stage;
      const nlohmann::json& loop = cpu["delaunay_sorting_repair"];
      EXPECT_GT(loop["main_thread"].get<double>(), 0.0);
      EXPECT_GT(loop["all_threads"].get<double>(), loop["main_thread"].get<double>());
    } else {
      EXPECT_EQ(polish["trials"], 0);
      EXPECT_TRUE(polish["kept"].empty());
      EXPECT_FALSE(j["timings"]["repair_steps"].contains("polish"));
    }
  }
  EXPECT_EQ(run("analyze " + in + " --max-polish-trials -1").code, 2);
  // The rounds' guard on structure: a share, so 0 to 1 and finite.
  for (const char* bad : {"1.5", "-0.1", "nan"}) {
    const RunResult r = run("analyze " + in + " --max-round-share-change " + bad);
    EXPECT_EQ(r.code, 2) << bad;
    EXPECT_NE(r.out.find("--max-round-share-change"), std::string::npos) << r.out;
  }
  const std::string report = path("guard.json");
  ASSERT_EQ(run("analyze " + in + " --max-round-share-change 1 -q --report " + report).code, 0);
  std::ifstream f(report);
  const nlohmann::json j = nlohmann::json::parse(f);
  // With no guard the two candidates are the same round.
  EXPECT_EQ(j["repair_structure_guard"]["count_only_round"], j["repair_rounds"]);
  EXPECT_EQ(j["repair_structure_guard"]["count_only_handed_on"], true);
  for (const char* option : {"--affine-retries", "--affine-structure-retries"})
    for (const char* bad : {"-1", "6", "two"}) {
      const RunResult r = run("analyze " + in + " " + option + " " + bad);
      EXPECT_EQ(r.code, 2) << option << " " << bad;
      EXPECT_NE(r.out.find(option), std::string::npos) << r.out;
    }
  for (const char* bad : {"-1", "101", "two"}) {
    const RunResult r = run("analyze " + in + " --structure-retries " + bad);
    EXPECT_EQ(r.code, 2) << bad;
    EXPECT_NE(r.out.find("--structure-retries"), std::string::npos) << r.out;
  }
  // The most structured round is looked at only when asked: -1 turns it off,
  // and anything outside -1 to 1 is a usage error.
  for (const char* bad : {"1.5", "-2", "nan"}) {
    const RunResult r = run("analyze " + in + " --min-structure-gain " + bad);
    EXPECT_EQ(r.code, 2) << bad;
    EXPECT_NE(r.out.find("--min-structure-gain"), std::string::npos) << r.out;
  }
  const std::string off = path("structure_off.json");
  ASSERT_EQ(run("analyze " + in + " --min-structure-gain -1 -q --report " + off).code, 0);
  std::ifstream g(off);
  const nlohmann::json k = nlohmann::json::parse(g);
  EXPECT_EQ(k["repair_structure_guard"]["structured_tried"], false);
  EXPECT_EQ(k["repair_structure_guard"]["structured_handed_on"], false);
  EXPECT_GE(k["repair_structure_guard"]["structured_round"].get<int>(), 0);
}

// The bracket after its first round keeps a captive patch that only the
// second look's freer facing pairs; --no-second-look leaves it.
// The unfold runs (and is timed) unless --no-unfold; the bracket has no fold,
// so it moves nothing either way.
TEST_F(Cli, NoUnfoldOption) {
  const std::string in = std::string(HEXSORT_DATA_DIR) + "/bracket.stl";
  for (bool unfold : {true, false}) {
    const std::string report = path(unfold ? "unfold.json" : "nounfold.json");
    RunResult r = run("analyze " + in + " --affine-retries 0 --finer-retries 0 -q" +
                      (unfold ? "" : " --no-unfold") + " --report " + report);
    ASSERT_EQ(r.code, 0) << r.out;
    std::ifstream f(report);
    const nlohmann::json j = nlohmann::json::parse(f);
    EXPECT_EQ(j["timings"]["repair_steps"].contains("unfold"), unfold);
    EXPECT_EQ(j["repair_unfold"]["ran"], unfold);
    EXPECT_EQ(j["repair_unfold"]["folded_before"], 0);
    EXPECT_EQ(j["repair_unfold"]["moved_vertices"], 0);
    EXPECT_EQ(j["repair_unfold"]["kept"], false);
    EXPECT_EQ(j["clean"], true);
  }
  RunResult help = run("analyze --help");
  EXPECT_NE(help.out.find("--no-unfold"), std::string::npos);
}

TEST_F(Cli, SecondLookOption) {
  const std::string in = std::string(HEXSORT_DATA_DIR) + "/bracket.stl";
  for (bool look : {true, false}) {
    const std::string report = path(look ? "look.json" : "nolook.json");
    RunResult r =
        run("analyze " + in +
            " --max-repair-rounds 0 --max-polish-trials 0 --affine-retries 0 --finer-retries 0 -q" +
            (look ? "" : " --no-second-look") + " --report " + report);
    ASSERT_EQ(r.code, 0) << r.out;
    std::ifstream f(report);
    const nlohmann::json j = nlohmann::json::parse(f);
    EXPECT_EQ(j["degeneracies"]["captive_patches"], look ? 0 : 1);
    EXPECT_EQ(j["repair_second_look"]["ran"], look);
    EXPECT_EQ(j["repair_second_look"]["handed_on"], look);
    EXPECT_EQ(j["timings"]["repair_steps"].contains("second_look"), look);
  }
}

TEST_F(Cli, StageFilesOpenInMeshio) {
  std::string in = write("tube.stl", testing::tube_surface(15, 25, 60, 3.0));
  ASSERT_EQ(run("analyze " + in + " --stages " + path("st") + " -q").code, 0);
  std::string py = "/usr/bin/python3 -c \"import meshio,sys\nfor f in sys.argv[1:]:\n m=meshio.read(f)\n "
                   "print(len(m.points), sum(len(c.data) for c in m.cells), sorted(m.cell_data))\" ";
  for (const char* f : {"tets.vtu", "prisms.vtu", "patches.vtu", "rails.vtu"}) py += path("st/") + f + " ";
  FILE* p = popen(py.c_str(), "r");
  ASSERT_NE(p, nullptr);
  char buf[4096];
  std::string out;
  while (fgets(buf, sizeof buf, p)) out += buf;
  ASSERT_EQ(pclose(p), 0) << "meshio could not read the stage files: " << out;
  EXPECT_NE(out.find("'block', 'block_kind', 'label', 'prism'"), std::string::npos) << out;
  EXPECT_NE(out.find("'kind', 'pair', 'patch'"), std::string::npos) << out;
  EXPECT_NE(out.find("'prism', 'rail'"), std::string::npos) << out;
}

TEST_F(Cli, SameInputSameStageFiles) {
  std::string in = write("box.stl", testing::box_surface(30, 20, 10, 2.0));
  ASSERT_EQ(run("analyze " + in + " --stages " + path("a") + " -q").code, 0);
  ASSERT_EQ(run("analyze " + in + " --stages " + path("b") + " -q").code, 0);
  for (const char* f : {"tets.vtu", "prisms.vtu", "patches.vtu", "rails.vtu"}) {
    std::ifstream a(dir_ / "a" / f, std::ios::binary), b(dir_ / "b" / f, std::ios::binary);
    std::stringstream sa, sb;
    sa << a.rdbuf();
    sb << b.rdbuf();
    EXPECT_EQ(sa.str(), sb.str()) << f;
  }
}

TEST_F(Cli, RepairedTubeStaysCloseToItsInput) {
  std::string in = write("tube.stl", testing::tube_surface(15, 25, 60, 1.5, 1, 0.2));
  ASSERT_EQ(run("analyze " + in + " --report " + path("r.json") + " -q").code, 0);
  std::ifstream f(path("r.json"));
  nlohmann::json j = nlohmann::json::parse(f);
  EXPECT_GE(j["repair_rounds"].get<int>(), 1);
  EXPECT_FALSE(j["repairs"].empty());
  const double d = j["surface"]["distance_to_input_relative"];
  EXPECT_GT(d, 0.0);
  EXPECT_LT(d, 1e-3);  // within 0.1% of the bounding-box diagonal
  EXPECT_EQ(j["prisms"]["loop"], 2);
  EXPECT_EQ(j["patches"]["total"], 6);
  // Rounds after the first were tetrahedralized where the edits reached.
  EXPECT_GE(j["repair_local_tetrahedralizations"].get<int>(), 1);
  EXPECT_EQ(j["repair_structural_per_round"].size(), j["repair_degeneracies_per_round"].size());
  EXPECT_TRUE(j["repair_self_intersection_replans"].is_number_integer());
  ASSERT_EQ(j["repair_paired_share_per_round"].size(), j["repair_degeneracies_per_round"].size());
  ASSERT_EQ(j["repair_largest_patch_share_per_round"].size(),
            j["repair_degeneracies_per_round"].size());
  for (const auto& x : j["repair_largest_patch_share_per_round"]) {
    EXPECT_GT(x.get<double>(), 0.0);
    EXPECT_LE(x.get<double>(), 1.0);
  }
  // The kept round's figures are the report's.
  const int kept = j["repair_rounds"];
  EXPECT_EQ(j["repair_paired_share_per_round"][kept], j["patches"]["paired_area_share"]);
  EXPECT_EQ(j["repair_largest_patch_share_per_round"][kept], j["patches"]["largest_area_share"]);
}

TEST_F(Cli, UsageErrorsExitTwo) {
  EXPECT_EQ(run("").code, 2);
  EXPECT_EQ(run("analyze").code, 2);
  EXPECT_EQ(run("analyze x.stl --no-such-option").code, 2);
  EXPECT_EQ(run("frobnicate").code, 2);
  RunResult help = run("analyze --help");
  EXPECT_EQ(help.code, 0);
  for (const char* opt : {"--report", "--stages", "--no-affine", "--quiet", "--timeout"})
    EXPECT_NE(help.out.find(opt), std::string::npos) << opt;
}

TEST_F(Cli, BadInputsExitOneWithTheirOwnMessage) {
  SurfaceMesh box = testing::box_surface(10, 10, 10, 5.0);
  SurfaceMesh open = box;
  open.triangles.pop_back();
  // (A flipped triangle is no longer bad input: it is turned to agree.)
  SurfaceMesh duplicate = box;
  duplicate.triangles.push_back(box.triangles[0]);
  SurfaceMesh degenerate = box;
  degenerate.vertices.push_back({0, 0, 0});
  degenerate.vertices.push_back({1, 0, 0});
  degenerate.vertices.push_back({2, 0, 0});
  int n = static_cast<int>(degenerate.vertices.size());
  degenerate.triangles.push_back({n - 3, n - 2, n - 1});
  struct Case {
    const char* name;
    std::string file;
    const char* expect;
  } cases[] = {
      {"missing", path("missing.stl"), "no such file"},
      {"open", write("open.obj", open), "open surface"},
      {"duplicate", write("duplicate.obj", duplicate), "are duplicates"},
      {"degenerate", write("degenerate.obj", degenerate), "degenerate"},
  };
  for (const Case& c : cases) {
    RunResult r = run("analyze " + c.file + " -q");
    EXPECT_EQ(r.code, 1) << c.name << ": " << r.out;
    EXPECT_NE(r.out.find(c.expect), std::string::npos) << c.name << ": " << r.out;
    EXPECT_NE(r.out.find(c.file), std::string::npos) << c.name << " names the file: " << r.out;
  }
}

// The repair's notes on stderr: each round's counts, in order and as the
// report has them, and the single edits as they start and end; none with -q.
TEST_F(Cli, RepairNotesFollowTheRounds) {
  const std::string in = std::string(HEXSORT_DATA_DIR) + "/fin_small.stl";
  const std::string report = path("fin.json");
  const RunResult r = run("analyze " + in + " --report " + report);
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream f(report);
  const nlohmann::json j = nlohmann::json::parse(f);
  const nlohmann::json& structural = j["repair_structural_per_round"];
  const nlohmann::json& all = j["repair_degeneracies_per_round"];
  ASSERT_GE(structural.size(), 2u);
  std::size_t at = 0;
  for (std::size_t k = 0; k < structural.size(); ++k) {
    const int n = structural[k].get<int>();
    const std::string line =
        "round " + std::to_string(k) + (k == 0 ? " (the first sorting): " : ": ") +
        std::to_string(n) + (n == 1 ? " degeneracy that stops" : " degeneracies that stop") +
        " the method, " + std::to_string(all[k].get<int>()) + " repairable in all\n";
    const std::size_t found = r.out.find(line, at);
    ASSERT_NE(found, std::string::npos) << line << r.out;
    at = found + line.size();
  }
  // The fin's rounds leave a captive patch that a single edit mends.
  const int trials = j["repair_polish"]["trials"].get<int>();
  int kept = 0;
  for (const auto& [kind, count] : j["repair_polish"]["kept"].items()) kept += count.get<int>();
  ASSERT_GE(trials, 1);
  const std::string on = "single edits on round " + std::to_string(j["repair_rounds"].get<int>());
  EXPECT_NE(r.out.find(on + ": 1 degeneracy that stops the method, at most 256 trials\n", at),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find(on + ": " + std::to_string(kept) + " of " + std::to_string(trials) +
                           " kept, 0 left\n",
                       at),
            std::string::npos)
      << r.out;
  const RunResult quiet = run("analyze " + in + " -q");
  ASSERT_EQ(quiet.code, 0);
  EXPECT_EQ(quiet.out.find("round 0"), std::string::npos) << quiet.out;
  EXPECT_EQ(quiet.out.find("single edits on"), std::string::npos) << quiet.out;
}

// A result that is not clean is tried again with the stretch shifted: the
// notes say so, the summary and the report are the kept attempt's, and the
// report lists every attempt; --affine-retries 0 keeps the first.
TEST_F(Cli, AffineRetriesOption) {
  const std::string in = std::string(HEXSORT_DATA_DIR) + "/fin_small.stl";
  for (int retries : {2, 0}) {
    const std::string report = path("fin_retries" + std::to_string(retries) + ".json");
    const RunResult r =
        run("analyze " + in + " --max-polish-trials 0 --finer-retries 0 --affine-retries " +
            std::to_string(retries) + " --report " + report);
    ASSERT_EQ(r.code, 0) << r.out;
    std::ifstream f(report);
    const nlohmann::json j = nlohmann::json::parse(f);
    const nlohmann::json& attempts = j["affine"]["attempts"];
    const std::string note =
        "not clean with diag(1.1, 1.2, 1.3) (1 degeneracy that stops the method): delaunay, "
        "sorting and repair again with diag(1.3, 1.1, 1.2)\n";
    if (retries) {
      ASSERT_EQ(attempts.size(), 2u);
      EXPECT_EQ(attempts[0]["clean"], false);
      EXPECT_EQ(attempts[0]["structural_degeneracies"], 1);
      EXPECT_EQ(attempts[1]["clean"], true);
      // Started within the budget: settled is clean, and the limit the budget.
      EXPECT_EQ(attempts[0]["settled"], false);
      EXPECT_EQ(attempts[1]["settled"], true);
      EXPECT_EQ(attempts[1]["distance_limit_relative"], 1e-3);
      EXPECT_EQ(j["repair_distance_limit"], 1e-3);
      EXPECT_EQ(j["affine"]["kept_attempt"], 1);
      EXPECT_EQ(j["affine"]["scale"], attempts[1]["scale"]);
      EXPECT_EQ(j["clean"], true);
      EXPECT_EQ(attempts[1]["paired_area_share"], j["patches"]["paired_area_share"]);
      EXPECT_EQ(attempts[1]["largest_area_share"], j["patches"]["largest_area_share"]);
      EXPECT_NE(r.out.find(note), std::string::npos) << r.out;
      EXPECT_NE(r.out.find("; attempt 2 of 2 kept)"), std::string::npos) << r.out;
      EXPECT_GT(j["timings"]["affine_retries"].get<double>(), 0.0);
      EXPECT_GE(j["timings"]["repair"].get<double>(), j["timings"]["affine_retries"].get<double>());
      EXPECT_EQ(j["timings"]["affine_attempts"].size(), 2u);
      // The steps of the kept attempt's loop and the other attempts add up
      // to the repair stage.
      double steps = 0;
      for (const auto& [step, seconds] : j["timings"]["repair_steps"].items())
        steps += seconds.get<double>();
      EXPECT_TRUE(j["timings"]["repair_steps"].contains("other_attempts"));
      EXPECT_NEAR(steps, j["timings"]["repair"].get<double>(),
                  1e-3 + 1e-3 * j["timings"]["repair"].get<double>());
    } else {
      ASSERT_EQ(attempts.size(), 1u);
      EXPECT_EQ(j["affine"]["kept_attempt"], 0);
      EXPECT_EQ(j["clean"], false);
      EXPECT_EQ(r.out.find("not clean with"), std::string::npos) << r.out;
      EXPECT_EQ(j["timings"]["affine_retries"].get<double>(), 0.0);
      EXPECT_FALSE(j["timings"]["repair_steps"].contains("other_attempts"));
    }
  }
}

TEST_F(Cli, ProgressOnStderrUnlessQuiet) {
  std::string in = write("box.stl", testing::box_surface(10, 10, 10, 2.5));
  EXPECT_NE(run("analyze " + in).out.find("delaunay done"), std::string::npos);
  EXPECT_EQ(run("analyze " + in + " -q").out.find("delaunay done"), std::string::npos);
}

}  // namespace
}  // namespace hexsort
