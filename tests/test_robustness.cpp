// Robustness under bad input (issue 4): the catalogue of broken, huge and hostile
// inputs, each run through the hexsort binary with its expected exit code and
// message; TetGen failures, limits, atomic outputs and determinism. Every input is
// built here, in a fresh folder. docs/robustness.md lists the same catalogue
// with the messages a user sees.
#include <fcntl.h>
#include <grp.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <bit>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "io.h"
#include "pipeline.h"
#include "shapes.h"
#include "surface.h"

namespace hexsort {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// ---------------------------------------------------------------------------
// Running the binary.

struct RunSpec {
  std::vector<std::string> args;
  double deadline_seconds = 240;  // longer is a hang: the run is killed and the test fails
  rlim_t file_size_limit = 0;     // RLIMIT_FSIZE in bytes with SIGXFSZ ignored (0: none)
  bool unprivileged = false;      // when root, run as nobody (uid/gid 65534)
  bool memory_cap = false;        // no allocation may exceed 1 GiB
  std::string cwd;
};

struct Outcome {
  int code = -1;     // exit code; -1 when signalled or hung
  int signal = 0;    // terminating signal, 0 if none
  bool hung = false;
  double seconds = 0;
  std::string out;   // stdout and stderr together
};

constexpr int kSetupFailed = 125;  // the child could not prepare the run

// Starts HEXSORT_BINARY with `spec` in its own process group; returns its pid,
// with its combined output on *out_fd.
pid_t start(const RunSpec& spec, int* out_fd) {
  int fds[2];
  if (::pipe(fds) != 0) return -1;
  const pid_t pid = ::fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    ::setpgid(0, 0);
    ::dup2(fds[1], 1);
    ::dup2(fds[1], 2);
    ::close(fds[0]);
    ::close(fds[1]);
    const auto die = [](const char* what) {
      std::fprintf(stderr, "test setup failed: %s: %s\n", what, std::strerror(errno));
      ::_exit(kSetupFailed);
    };
    if (!spec.cwd.empty() && ::chdir(spec.cwd.c_str()) != 0) die("chdir");
    if (spec.file_size_limit > 0) {
      // Ignored, SIGXFSZ stays ignored across exec: writes past the limit fail with EFBIG.
      ::signal(SIGXFSZ, SIG_IGN);
      rlimit rl{spec.file_size_limit, spec.file_size_limit};
      if (::setrlimit(RLIMIT_FSIZE, &rl) != 0) die("setrlimit(RLIMIT_FSIZE)");
    }
    if (spec.memory_cap) {
#ifdef HEXSORT_SANITIZE
      // No address-space limit under AddressSanitizer: cap each allocation instead.
      std::string options = std::getenv("ASAN_OPTIONS") ? std::getenv("ASAN_OPTIONS") : "";
      options += (options.empty() ? "" : ":") + std::string("max_allocation_size_mb=1024");
      ::setenv("ASAN_OPTIONS", options.c_str(), 1);
#else
      rlimit rl{rlim_t{1} << 30, rlim_t{1} << 30};
      if (::setrlimit(RLIMIT_AS, &rl) != 0) die("setrlimit(RLIMIT_AS)");
#endif
    }
    if (spec.unprivileged && ::geteuid() == 0) {
      if (::setgroups(0, nullptr) != 0 || ::setgid(65534) != 0 || ::setuid(65534) != 0) die("dropping root");
    }
    std::vector<char*> argv;
    std::string binary = HEXSORT_BINARY;
    argv.push_back(binary.data());
    std::vector<std::string> args = spec.args;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(binary.c_str(), argv.data());
    die("execv");
  }
  ::close(fds[1]);
  *out_fd = fds[0];
  return pid;
}

// Waits for `pid`, collecting its output, killing its group past the deadline.
Outcome finish(pid_t pid, int fd, double deadline_seconds) {
  Outcome r;
  const auto begin = std::chrono::steady_clock::now();
  const auto deadline = begin + std::chrono::milliseconds(static_cast<long long>(deadline_seconds * 1000));
  char buf[4096];
  for (;;) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) {
      r.hung = true;
      ::kill(-pid, SIGKILL);
      break;
    }
    pollfd p{fd, POLLIN, 0};
    const int n = ::poll(&p, 1, static_cast<int>(std::min<long long>(left, 200)));
    if (n < 0 && errno == EINTR) continue;
    if (n == 0) continue;
    const ssize_t got = ::read(fd, buf, sizeof buf);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) break;
    r.out.append(buf, static_cast<std::size_t>(got));
  }
  ::close(fd);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  if (WIFEXITED(status) && !r.hung) r.code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
  return r;
}

// HEXSORT_ROBUST_VERBOSE=1 prints every run and what it said (how
// docs/robustness.md was written).
Outcome run(const RunSpec& spec) {
  int fd = -1;
  const pid_t pid = start(spec, &fd);
  if (pid < 0) return Outcome{-1, 0, false, 0, std::string("fork/pipe failed: ") + std::strerror(errno)};
  Outcome r = finish(pid, fd, spec.deadline_seconds);
  if (std::getenv("HEXSORT_ROBUST_VERBOSE")) {
    std::string line = "hexsort";
    for (const std::string& a : spec.args) line += " " + a;
    std::printf("$ %s\n[exit %d]\n%s\n", line.c_str(), r.code, r.out.c_str());
  }
  return r;
}

std::string describe(const Outcome& r) {
  std::ostringstream s;
  s << "exit " << r.code << ", signal " << r.signal << (r.hung ? ", HUNG" : "") << ", " << r.seconds
    << " s, output:\n"
    << r.out;
  return s.str();
}

// ---------------------------------------------------------------------------
// Files.

void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void put_u16(std::string& s, std::uint16_t v) {
  for (int i = 0; i < 2; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void put_u32(std::string& s, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void put_f32(std::string& s, float v) { put_u32(s, std::bit_cast<std::uint32_t>(v)); }

std::string binary_stl(const SurfaceMesh& m) {
  std::string s = "hexsort robustness test";
  s.resize(80, ' ');
  put_u32(s, static_cast<std::uint32_t>(m.triangles.size()));
  for (const Tri& t : m.triangles) {
    for (int i = 0; i < 3; ++i) put_f32(s, 0.0f);
    for (int v : t)
      for (double c : m.vertices[static_cast<std::size_t>(v)]) put_f32(s, static_cast<float>(c));
    put_u16(s, 0);
  }
  return s;
}

// ASCII STL, one keyword group a line: "solid" is line 1 and the first corner
// of facet k is on line 4 + 7k.
std::string ascii_stl(const SurfaceMesh& m) {
  std::ostringstream s;
  s.precision(17);
  s << "solid part\n";
  for (const Tri& t : m.triangles) {
    s << "facet normal 0 0 0\nouter loop\n";
    for (int v : t) {
      const Vec3& p = m.vertices[static_cast<std::size_t>(v)];
      s << "vertex " << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
    }
    s << "endloop\nendfacet\n";
  }
  s << "endsolid part\n";
  return s.str();
}

// OBJ with absolute (1-based) or relative (negative) indices; vertices on lines
// 1..V, triangle t on line V + 1 + t.
std::string obj(const SurfaceMesh& m, bool relative = false) {
  std::ostringstream s;
  s.precision(17);
  for (const Vec3& p : m.vertices) s << "v " << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
  const long long n = static_cast<long long>(m.vertices.size());
  for (const Tri& t : m.triangles) {
    s << 'f';
    for (int v : t) s << ' ' << (relative ? v - n : v + 1);
    s << '\n';
  }
  return s.str();
}

// ---------------------------------------------------------------------------
// Surfaces.

SurfaceMesh small_box() { return testing::box_surface(10, 10, 10, 5.0); }

using testing::merged;
using testing::shifted;

SurfaceMesh scaled(SurfaceMesh m, double s) {
  for (Vec3& p : m.vertices)
    for (double& c : p) c *= s;
  return m;
}

SurfaceMesh flipped(SurfaceMesh m) {
  for (Tri& t : m.triangles) std::swap(t[1], t[2]);
  return m;
}

// A unit cube at `o`, two outward triangles a face, exact coordinates (so that
// cubes written to one file share the vertices they touch at).
SurfaceMesh unit_cube(const Vec3& o) {
  SurfaceMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.push_back({o[0] + (i & 1), o[1] + ((i >> 1) & 1), o[2] + ((i >> 2) & 1)});
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

// ---------------------------------------------------------------------------
// The fixture: a fresh folder, and `analyze` runs that must fail cleanly.

class Robust : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern = (fs::path(::testing::TempDir()) / "hexsort_robust_XXXXXX").string();
    ASSERT_NE(::mkdtemp(pattern.data()), nullptr) << std::strerror(errno);
    dir_ = pattern;
    // Readable by the unprivileged runs.
    fs::permissions(dir_, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                              fs::perms::others_read | fs::perms::others_exec);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string put(const std::string& name, const std::string& bytes) {
    write_file(path(name), bytes);
    return path(name);
  }
  std::string put(const std::string& name, const SurfaceMesh& m) {
    EXPECT_TRUE(write_surface(path(name), m).ok()) << name;
    return path(name);
  }

  // hexsort analyze INPUT -q --report R --stages S [extra...].
  Outcome analyze(const std::string& input, std::vector<std::string> extra = {}, RunSpec spec = {}) {
    spec.args = {"analyze", input, "-q", "--report", path("report.json"), "--stages", path("stages")};
    spec.args.insert(spec.args.end(), extra.begin(), extra.end());
    return run(spec);
  }

  // Exit code 1, the line "hexsort: error: MESSAGE", no signal, no hang, and
  // nothing written: a failed run leaves neither report nor stage files.
  void expect_bad_input(const Outcome& r, const std::string& message) {
    EXPECT_FALSE(r.hung) << describe(r);
    EXPECT_EQ(r.signal, 0) << describe(r);
    EXPECT_EQ(r.code, 1) << describe(r);
    EXPECT_NE(r.out.find("hexsort: error: " + message), std::string::npos)
        << "expected \"hexsort: error: " << message << "\" in " << describe(r);
    EXPECT_FALSE(fs::exists(path("report.json"))) << "a failed run wrote a report";
    EXPECT_FALSE(fs::exists(path("stages"))) << "a failed run wrote stage files";
  }

  // The run succeeded; its report.
  json expect_ok(const Outcome& r) {
    EXPECT_EQ(r.code, 0) << describe(r);
    std::ifstream f(path("report.json"));
    if (!f) {
      ADD_FAILURE() << "no report: " << describe(r);
      return json::object();
    }
    return json::parse(f);
  }

  // Name -> contents of the four stage files (empty when missing).
  std::map<std::string, std::string> stage_files() const {
    std::map<std::string, std::string> files;
    for (const char* f : {"tets.vtu", "prisms.vtu", "patches.vtu", "rails.vtu"}) files[f] = read_file(dir_ / "stages" / f);
    return files;
  }

  // Files in `folder` whose name marks them as temporaries of write_atomically.
  static std::vector<std::string> temporaries(const fs::path& folder) {
    std::vector<std::string> found;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(folder, ec))
      if (e.path().filename().string().find(".tmp.") != std::string::npos) found.push_back(e.path().string());
    return found;
  }

  fs::path dir_;
};

// ===========================================================================
// Files that are not there or cannot be read.

TEST_F(Robust, EmptyFile) {
  const std::string in = put("empty.stl", std::string());
  expect_bad_input(analyze(in), in + ": file is empty");
}

TEST_F(Robust, Directory) {
  fs::create_directory(path("folder.stl"));
  expect_bad_input(analyze(path("folder.stl")), path("folder.stl") + ": is a directory, not a surface file");
}

TEST_F(Robust, MissingFile) {
  expect_bad_input(analyze(path("missing.obj")), path("missing.obj") + ": no such file");
}

// Root reads files whatever their mode bits, so as root the run drops to nobody:
// the kernel then refuses the open as it would for any user.
TEST_F(Robust, UnreadableFile) {
  const std::string in = put("locked.stl", binary_stl(small_box()));
  fs::permissions(in, fs::perms::none);
  RunSpec spec;
  spec.unprivileged = true;
  const Outcome r = analyze(in, {}, spec);
  ASSERT_NE(r.code, kSetupFailed) << describe(r);
  expect_bad_input(r, in + ": cannot open for reading: permission denied");
}

// A FIFO blocks a plain open() until a writer comes: the reader must refuse it
// at once instead of hanging.
TEST_F(Robust, PipeIsRefusedWithoutBlocking) {
  ASSERT_EQ(::mkfifo(path("pipe.stl").c_str(), 0644), 0) << std::strerror(errno);
  RunSpec spec;
  spec.deadline_seconds = 30;
  expect_bad_input(analyze(path("pipe.stl"), {}, spec), path("pipe.stl") + ": is a pipe, not a regular file");
}

// /dev/zero never ends and /dev/urandom is never a surface.
TEST_F(Robust, DeviceIsRefused) {
  fs::create_symlink("/dev/zero", path("zero.stl"));
  RunSpec spec;
  spec.deadline_seconds = 30;
  spec.memory_cap = true;
  expect_bad_input(analyze(path("zero.stl"), {}, spec), path("zero.stl") + ": is a device, not a regular file");
}

TEST_F(Robust, UnknownExtension) {
  const std::string in = put("part.step", std::string("ISO-10303-21;\n"));
  expect_bad_input(analyze(in), in + ": unknown surface format '.step' (expected .stl, .obj, .off or .ply)");
}

// ===========================================================================
// STL.

TEST_F(Robust, TruncatedBinaryStl) {
  std::string bytes = binary_stl(small_box());  // 48 triangles: 84 + 48 * 50 = 2484 bytes
  ASSERT_EQ(bytes.size(), 2484u);
  bytes.resize(bytes.size() - 20);
  const std::string in = put("truncated.stl", bytes);
  expect_bad_input(analyze(in), in + ": binary STL claims 48 triangles (needs 2484 bytes) but the file has 2464 bytes");
}

TEST_F(Robust, BinaryStlCountBeyondTheFile) {
  std::string bytes = binary_stl(small_box());
  const std::string count = [] {
    std::string c;
    put_u32(c, 1000);
    return c;
  }();
  bytes.replace(80, 4, count);
  const std::string in = put("overcount.stl", bytes);
  expect_bad_input(analyze(in), in + ": binary STL claims 1000 triangles (needs 50084 bytes) but the file has 2484 bytes");
}

// 2^32 - 1 triangles would be 200 GB of records and 48 GB of triangles: the
// claim is checked against the file size before anything is allocated (the run
// is capped at 1 GiB per allocation).
TEST_F(Robust, BinaryStlClaimingFourBillionTriangles) {
  std::string bytes = binary_stl(small_box());
  std::string count;
  put_u32(count, 0xffffffffu);
  bytes.replace(80, 4, count);
  const std::string in = put("maxcount.stl", bytes);
  RunSpec spec;
  spec.memory_cap = true;
  spec.deadline_seconds = 60;
  const Outcome r = analyze(in, {}, spec);
  expect_bad_input(r, in + ": binary STL claims 4294967295 triangles (needs 214748364834 bytes) but the file has "
                           "2484 bytes");
}

TEST_F(Robust, BinaryStlWithNaN) {
  SurfaceMesh m = small_box();
  std::string bytes = binary_stl(m);
  std::string nan;
  put_f32(nan, std::numeric_limits<float>::quiet_NaN());
  bytes.replace(84 + 5 * 50 + 12 + 4, 4, nan);  // triangle 5, first corner, y
  const std::string in = put("nan.stl", bytes);
  expect_bad_input(analyze(in), in + ": triangle 5 has a non-finite coordinate");
}

// The first corner of facet 2 is on line 4 + 7 * 2 = 18.
std::string ascii_stl_with_first_coordinate_of_facet_2(const std::string& token) {
  std::string text = ascii_stl(small_box());
  std::size_t at = 0;
  for (int line = 1; line < 18; ++line) at = text.find('\n', at) + 1;
  const std::size_t x = at + std::string("vertex ").size();
  const std::size_t end = text.find(' ', x);
  text.replace(x, end - x, token);
  return text;
}

TEST_F(Robust, AsciiStlMalformedNumber) {
  const std::string in = put("malformed.stl", ascii_stl_with_first_coordinate_of_facet_2("1.0.0"));
  expect_bad_input(analyze(in), in + ":18: malformed number '1.0.0'");
  const std::string comma = put("comma.stl", ascii_stl_with_first_coordinate_of_facet_2("1,5"));
  expect_bad_input(analyze(comma), comma + ":18: malformed number '1,5'");
}

TEST_F(Robust, AsciiStlNaN) {
  for (const char* token : {"nan", "NaN", "-nan"}) {
    const std::string in = put("nan.stl", ascii_stl_with_first_coordinate_of_facet_2(token));
    expect_bad_input(analyze(in), in + ":18: non-finite coordinate '" + token + "'");
  }
}

TEST_F(Robust, AsciiStlInf) {
  // 1e999 overflows a double: as infinite as "inf".
  for (const char* token : {"inf", "-Infinity", "1e999"}) {
    const std::string in = put("inf.stl", ascii_stl_with_first_coordinate_of_facet_2(token));
    expect_bad_input(analyze(in), in + ":18: non-finite coordinate '" + token + "'");
  }
}

TEST_F(Robust, AsciiStlCutShort) {
  std::string text = ascii_stl(small_box());
  text.resize(text.size() / 2);
  text.resize(text.rfind('\n') + 1);  // ends after a whole line
  const std::string in = put("cut.stl", text);
  const Outcome r = analyze(in);
  expect_bad_input(r, in + ":");
  EXPECT_NE(r.out.find("unexpected end of file (expected"), std::string::npos) << r.out;
}

// ===========================================================================
// OBJ.

TEST_F(Robust, ObjIndexOutOfRange) {
  // 26 vertices on lines 1..26, triangles from line 27: the last one is line 74.
  SurfaceMesh m = small_box();
  ASSERT_EQ(m.vertices.size(), 26u);
  m.triangles.back()[2] = 98;  // written as 99
  const std::string in = put("range.obj", obj(m));
  expect_bad_input(analyze(in), in + ":74: vertex index 99 out of range (1..26)");
  std::string zero = obj(small_box());
  zero += "f 0 1 2\n";
  const std::string in0 = put("zero.obj", zero);
  expect_bad_input(analyze(in0), in0 + ":75: vertex index 0 out of range (1..26)");
}

TEST_F(Robust, ObjNegativeIndices) {
  // Relative indices (-1 is the latest vertex) read as the absolute ones do.
  const std::string in = put("relative.obj", obj(small_box(), true));
  const json j = expect_ok(analyze(in));
  EXPECT_EQ(j["input"]["triangles"], 48);
  EXPECT_EQ(j["input"]["vertices"], 26);
  fs::remove_all(path("stages"));
  fs::remove(path("report.json"));
  // One that reaches before the first vertex.
  std::string text = obj(small_box(), true);
  text += "f -1 -2 -27\n";
  const std::string bad = put("before.obj", text);
  expect_bad_input(analyze(bad), bad + ":75: vertex index -27 out of range (-26..-1)");
}

// Faces of 4 and 6 corners are fanned into triangles: a hexagonal prism of 2
// hexagons and 6 quads is 2 x 4 + 6 x 2 = 20 triangles.
TEST_F(Robust, ObjPolygons) {
  std::ostringstream s;
  s.precision(17);
  for (int z = 0; z < 2; ++z)
    for (int i = 0; i < 6; ++i) {
      const double a = M_PI / 3 * i + 0.05 * (i % 2);
      s << "v " << 10 * std::cos(a) << ' ' << 10 * std::sin(a) << ' ' << 7.3 * z << '\n';
    }
  s << "f 6 5 4 3 2 1\nf 7 8 9 10 11 12\n";
  for (int i = 0; i < 6; ++i) {
    const int j = (i + 1) % 6;
    s << "f " << i + 1 << ' ' << j + 1 << ' ' << j + 7 << ' ' << i + 7 << '\n';
  }
  const std::string in = put("hexagonal_prism.obj", s.str());
  const json j = expect_ok(analyze(in));
  EXPECT_EQ(j["input"]["triangles"], 20);
  EXPECT_EQ(j["validation"]["shells"], 1);
  EXPECT_GT(j["delaunay"]["tets"].get<int>(), 0);
}

TEST_F(Robust, ObjFaceOfTwoCorners) {
  std::string text = obj(small_box());
  text += "f 1 2\n";
  const std::string in = put("two.obj", text);
  expect_bad_input(analyze(in), in + ":75: face with 2 vertices (need at least 3)");
}

TEST_F(Robust, ObjMissingVertices) {
  const std::string none = put("novertices.obj", std::string("f 1 2 3\nf 1 3 4\n"));
  expect_bad_input(analyze(none), none + ":1: vertex index 1 out of range (the file has no vertices)");
  const std::string short_v = put("short.obj", std::string("v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n"));
  expect_bad_input(analyze(short_v), short_v + ":2: vertex needs 3 coordinates, found 2");
  // Faces only refer to vertices defined before them when relative.
  const std::string early = put("early.obj", std::string("f -1 -2 -3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"));
  expect_bad_input(analyze(early), early + ":1: vertex index -1 out of range (no vertex defined yet)");
}

// ===========================================================================
// PLY.

TEST_F(Robust, PlyWrongHeader) {
  const std::string body =
      "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  struct Case {
    const char* name;
    std::string text;
    std::string message;  // after "PATH: "
  } cases[] = {
      {"notply.ply", "plx\nformat ascii 1.0\n" + body, "PLY header: the first line must be 'ply'"},
      {"version.ply", "ply\nformat ascii 2.0\n" + body,
       "PLY header: unsupported format version '2.0' (line 2)"},
      {"middleendian.ply", "ply\nformat binary_middle_endian 1.0\n" + body,
       "PLY header: unknown format 'binary_middle_endian' (line 2)"},
      {"noformat.ply", "ply\n" + body, "PLY header: missing 'format' line"},
      {"noend.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n",
       "PLY header: missing 'end_header'"},
      {"type.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty real x\n" + body,
       "PLY header: unknown property type 'real' (line 4)"},
      {"noface.ply",
       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty "
       "float z\nend_header\n",
       "PLY header: no 'face' element"},
      {"count.ply", "ply\nformat ascii 1.0\nelement vertex -3\n" + body,
       "PLY header: malformed element line, expected 'element NAME COUNT' (line 3)"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string in = put(c.name, c.text);
    expect_bad_input(analyze(in), in + ": " + c.message);
  }
}

TEST_F(Robust, PlyCountBeyondTheData) {
  const std::string text =
      "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n" +
      std::string(64, '\0');
  const std::string in = put("huge.ply", text);
  RunSpec spec;
  spec.memory_cap = true;
  expect_bad_input(analyze(in, {}, spec), in + ": PLY header: too many vertices (4000000000)");
}

// ===========================================================================
// Surfaces that read but do not bound a solid.

TEST_F(Robust, OpenSurface) {
  SurfaceMesh m = small_box();
  m.triangles.pop_back();
  const std::string in = put("open.obj", m);
  const Outcome r = analyze(in);
  expect_bad_input(r, in + ": open surface: edge (17, 23) from (10, 10, 10) to (4.640106850397227, "
                           "10, 10) belongs to "
                           "only triangle 30 (3 boundary edges in all, around 1 hole)");
}

// Two shells side by side are one part of two solids: both are meshed.
TEST_F(Robust, TwoDisjointShellsAreBothMeshed) {
  const std::string in = put("two.obj", merged(small_box(), shifted(small_box(), {20, 3, 1})));
  const json j = expect_ok(analyze(in));
  EXPECT_EQ(j["validation"]["shells"], 2);
  EXPECT_EQ(j["validation"]["cavities"], 0);
  EXPECT_NEAR(j["validation"]["volume"].get<double>(), 2000.0, 1e-6);
  EXPECT_GT(j["delaunay"]["tets"].get<int>(), 0);
}

// A shell inside another is a cavity: it is turned to face into the void (it
// was given facing out) and the void gets no tets.
TEST_F(Robust, NestedShellsMakeACavity) {
  const SurfaceMesh outer = testing::box_surface(30, 30, 30, 5.0);
  const SurfaceMesh inner = shifted(small_box(), {10, 10, 10});
  const std::string in = put("cavity.obj", merged(outer, inner));
  const json j = expect_ok(analyze(in));
  EXPECT_EQ(j["validation"]["shells"], 2);
  EXPECT_EQ(j["validation"]["cavities"], 1);
  EXPECT_EQ(j["validation"]["reoriented"], true);
  EXPECT_NEAR(j["validation"]["volume"].get<double>(), 27000.0 - 1000.0, 1e-6);
}

TEST_F(Robust, NonManifoldEdge) {
  // Two cubes sharing the edge x = y = 1: four triangles on one edge.
  const std::string in = put("edge.obj", merged(unit_cube({0, 0, 0}), unit_cube({1, 1, 0})));
  const Outcome r = analyze(in);
  expect_bad_input(r, in + ": non-manifold edge (3, 7) from (1, 1, 0) to (1, 1, 1) shared by 4 "
                           "triangles (7, 11, 16, 20)");
}

TEST_F(Robust, NonManifoldVertex) {
  // Two cubes touching at the corner (1, 1, 1) only.
  const std::string in = put("vertex.obj", merged(unit_cube({0, 0, 0}), unit_cube({1, 1, 1})));
  const Outcome r = analyze(in);
  expect_bad_input(r, in + ": non-manifold vertex 7 at (1, 1, 1): its triangles form 2 separate fans");
}

// A triangle facing the other way from its neighbours is turned, and the
// part is analysed as if it never was.
TEST_F(Robust, FlippedTriangleIsTurnedToAgree) {
  SurfaceMesh m = small_box();
  std::swap(m.triangles[7][1], m.triangles[7][2]);
  const Outcome flipped = analyze(put("flipped.obj", m));
  EXPECT_NE(flipped.out.find("validation: 1 triangle turned to agree with their neighbours\n"),
            std::string::npos)
      << flipped.out;
  const json j = expect_ok(flipped);
  EXPECT_EQ(j["validation"]["turned_triangles"], 1);
  EXPECT_EQ(j["validation"]["reoriented"], false);
  const json k = expect_ok(analyze(put("box.obj", small_box())));
  for (const char* key : {"surface", "labels", "prisms", "patches", "degeneracies"})
    EXPECT_EQ(j[key], k[key]) << key;
}

// A one-sided closed surface (the projective plane on six vertices) cannot be
// oriented: refused, naming where.
TEST_F(Robust, OneSidedSurface) {
  const SurfaceMesh m = testing::projective_plane();
  const Outcome r = analyze(put("rp2.obj", m));
  expect_bad_input(
      r, path("rp2.obj") + ": shell 0 (from triangle 0) is one-sided (not orientable): triangles ");
}

// Facing inward everywhere is a convention, not a fault: the surface is turned.
TEST_F(Robust, FlippedSurfaceIsTurnedOutward) {
  const json j = expect_ok(analyze(put("inward.obj", flipped(small_box()))));
  EXPECT_EQ(j["validation"]["reoriented"], true);
  EXPECT_NEAR(j["validation"]["volume"].get<double>(), 1000.0, 1e-6);
}

TEST_F(Robust, DuplicateTriangles) {
  SurfaceMesh m = small_box();
  m.triangles.push_back(m.triangles[3]);
  expect_bad_input(
      analyze(put("duplicate.obj", m)),
      path("duplicate.obj") + ": triangles 3 and 48 at about (0, 3.07548, 7.88667) are duplicates");
  SurfaceMesh r = small_box();
  Tri t = r.triangles[5];
  r.triangles.push_back({t[0], t[2], t[1]});
  expect_bad_input(
      analyze(put("reversed.obj", r)),
      path("reversed.obj") + ": triangles 5 and 48 at about (0, 7.88667, 3.16855) are duplicates");
}

TEST_F(Robust, ZeroAreaTriangles) {
  SurfaceMesh m = small_box();
  const int n = static_cast<int>(m.vertices.size());
  m.vertices.push_back({0, 0, -1});
  m.vertices.push_back({1, 0, -1});
  m.vertices.push_back({3, 0, -1});
  m.triangles.push_back({n, n + 1, n + 2});
  expect_bad_input(
      analyze(put("flat.obj", m)),
      path("flat.obj") + ": triangle 48 at about (1.33333, 0, -1) is degenerate (zero area)");
  SurfaceMesh k = small_box();
  k.triangles.push_back({4, 9, 4});
  expect_bad_input(
      analyze(put("repeated.obj", k)),
      path("repeated.obj") +
          ": triangle 48 at about (3.33333, 3.71096, 6.66667) is degenerate (repeated vertex 4)");
}

// 1e7 from the origin a part of 1e-2 is one point in a binary STL's floats:
// the message says so instead of naming a degenerate triangle alone.
TEST_F(Robust, APartCollapsedByThirtyTwoBitCoordinatesSaysWhy) {
  const std::string in =
      put("far.stl", binary_stl(shifted(scaled(small_box(), 1e-3), {1e7, -1e7, 1e7})));
  expect_bad_input(
      analyze(in),
      in + ": triangle 0 at about (1e+07, -1e+07, 1e+07) is degenerate (repeated vertex 0); all "
           "its vertices are one "
           "point 1e+07 from the origin, where 32-bit coordinates (binary STL, most PLY "
           "files) are 1.19 apart: export it nearer the origin or with 64-bit "
           "coordinates");
}

TEST_F(Robust, SelfIntersectingSurface) {
  const std::string in = put("crossing.obj", merged(small_box(), shifted(small_box(), {5.5, 4.5, 3.5})));
  const Outcome r = analyze(in);
  expect_bad_input(r, in + ": self-intersecting surface: triangles ");
  EXPECT_NE(r.out.find(" intersect at about ("), std::string::npos) << r.out;
  // Two boxes in one file, each closed: two bodies, and the message says so.
  EXPECT_NE(
      r.out.find(
          "); they are on different shells (0 and 1): two bodies touch or overlap, unite them "
          "into one closed surface"),
      std::string::npos)
      << r.out;
}

// Scale-free: a part of 1e9 and one of 1e-9 give exactly the unit part's sorting.
TEST_F(Robust, HugeAndTinyPartsWork) {
  const SurfaceMesh unit = testing::box_surface(1.0, 0.6, 0.4, 0.1);
  auto sorting_of = [&](const std::string& name, const SurfaceMesh& m) {
    fs::remove_all(path("stages"));
    fs::remove(path("report.json"));
    json j = expect_ok(analyze(put(name, m)));  // .ply: doubles, read back bit-exact
    for (const char* stage_only : {"timings", "input", "affine", "validation", "surface"}) j.erase(stage_only);
    return j;
  };
  const json base = sorting_of("unit.ply", unit);
  ASSERT_TRUE(base.contains("labels"));
  EXPECT_EQ(sorting_of("huge.ply", scaled(unit, 1e9)), base);
  EXPECT_EQ(sorting_of("tiny.ply", scaled(unit, 1e-9)), base);
}

// A hostile file of many tiny solids: finding which shells enclose which must
// not compare every pair (100,000 shells: 5e9 pairs took minutes). Validation
// in-process, as the CLI would run it first.
TEST(RobustShells, HundredThousandShellsValidateInSeconds) {
  SurfaceMesh m;
  testing::Jitter jitter(7);
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const Vec3 o{3.0 * (i % 50), 3.0 * ((i / 50) % 50), 3.0 * (i / 2500)};
    const int b = static_cast<int>(m.vertices.size());
    for (const Vec3& c : {Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, 0, 1}})
      m.vertices.push_back({o[0] + c[0] + 0.1 * jitter.next(), o[1] + c[1] + 0.1 * jitter.next(),
                            o[2] + c[2] + 0.1 * jitter.next()});
    for (const Tri& t : {Tri{0, 2, 1}, Tri{0, 1, 3}, Tri{0, 3, 2}, Tri{1, 2, 3}})
      m.triangles.push_back({b + t[0], b + t[1], b + t[2]});
  }
  // Without the self-intersection test (sub-quadratic, and timed elsewhere), the
  // pairwise nesting test alone took over 30 s here; the box intersection takes 3.
  ValidateOptions options;
  options.check_self_intersections = false;
  const auto start = std::chrono::steady_clock::now();
  ValidateInfo info;
  const Result<SurfaceMesh> r = validate_surface(std::move(m), options, &info);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(info.shells, n);
  EXPECT_EQ(info.cavities, 0);
#ifdef HEXSORT_SANITIZE
  EXPECT_LT(seconds, 60.0);  // the sanitizers make everything about 4 times slower
#else
  EXPECT_LT(seconds, 15.0);
#endif
}

// Far beyond any part, squared lengths would overflow (1e200) or underflow
// (1e-200): refused as out of range, not misread as degenerate triangles.
TEST_F(Robust, CoordinatesOutOfRange) {
  const SurfaceMesh unit = small_box();
  const std::string huge = put("e200.ply", scaled(unit, 1e199));
  expect_bad_input(analyze(huge), huge + ": vertex ");
  const Outcome r = analyze(huge);
  EXPECT_NE(r.out.find("is beyond 1e60 from the origin, outside the range hexsort computes in (rescale the part)"),
            std::string::npos)
      << r.out;
  const std::string tiny = put("em200.ply", scaled(unit, 1e-201));
  expect_bad_input(analyze(tiny), tiny + ": the part is 1e-200 across, below 1e-60, outside the range hexsort "
                                         "computes in (rescale the part)");
}

// ===========================================================================
// TetGen in its child process.

// With the check switched off, TetGen gets a self-intersecting surface; it
// crashes on these (signal 11 in Debian's 1.5) or reports the intersection.
// Either way: exit 1 or 3, a message, no core file, no hang.
TEST_F(Robust, TetGenFailureOnSelfIntersection) {
  const std::string in = put("crossing.obj", merged(small_box(), shifted(small_box(), {5.5, 4.5, 3.5})));
  RunSpec spec;
  spec.cwd = dir_.string();
  spec.deadline_seconds = 120;
  const Outcome r = analyze(in, {"--no-self-intersection-check"}, spec);
  EXPECT_FALSE(r.hung) << describe(r);
  EXPECT_EQ(r.signal, 0) << describe(r);
  EXPECT_TRUE(r.code == 1 || r.code == 3) << describe(r);
  EXPECT_NE(r.out.find("hexsort: error: "), std::string::npos) << describe(r);
  EXPECT_NE(r.out.find("TetGen"), std::string::npos) << describe(r);
  // TetGen's own words stay in its process: the one line is the user's.
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << describe(r);
  EXPECT_FALSE(fs::exists(path("report.json")));
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_EQ(e.path().filename().string().find("core"), std::string::npos) << e.path();
}

// A crash inside TetGen (here a segmentation fault on two cubes crossing) ends
// the child only; the run reports it by name.
TEST_F(Robust, TetGenCrashBecomesAnError) {
  const std::string in = put("cubes.obj", merged(unit_cube({0, 0, 0}), shifted(scaled(unit_cube({0, 0, 0}), 0.5),
                                                                             {0.25, 0.25, -0.5})));
  RunSpec spec;
  spec.cwd = dir_.string();
  const Outcome r = analyze(in, {"--no-self-intersection-check"}, spec);
  EXPECT_EQ(r.signal, 0) << describe(r);
  EXPECT_EQ(r.code, 3) << describe(r);
  EXPECT_NE(r.out.find("hexsort: error: "), std::string::npos) << describe(r);
  EXPECT_NE(r.out.find("TetGen crashed (signal 11, Segmentation fault); the surface is probably not a valid solid"),
            std::string::npos)
      << describe(r);
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << describe(r);
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_EQ(e.path().filename().string().find("core"), std::string::npos) << e.path();
}

TEST_F(Robust, TimeoutStopsTetGen) {
  const std::string in = put("tube.stl", testing::tube_surface(15, 25, 60, 1.0));
  RunSpec spec;
  spec.deadline_seconds = 120;
  const Outcome r = analyze(in, {"--timeout", "0.01"}, spec);
  expect_bad_input(r, in + ": tetrahedralization timed out after 0.01 s");
}

TEST_F(Robust, MemoryLimitStopsTetGen) {
  const std::string in = put("tube.stl", testing::tube_surface(15, 25, 60, 1.0));
  const Outcome r = analyze(in, {"--memory-limit", "1"});
  EXPECT_EQ(r.code, 1) << describe(r);
  EXPECT_NE(r.out.find("memory limit of 1 MB"), std::string::npos) << describe(r);
  EXPECT_FALSE(fs::exists(path("report.json")));
}

// ===========================================================================
// Limits and option values.

TEST_F(Robust, MaxTriangles) {
  const std::string in = put("box.stl", small_box());
  expect_bad_input(analyze(in, {"--max-triangles", "47"}), in + ": 48 triangles, more than the limit of 47");
  expect_ok(analyze(in, {"--max-triangles", "48"}));
}

TEST_F(Robust, OptionValuesOutOfRangeAreUsageErrors) {
  const std::string in = put("box.stl", small_box());
  // Each bad value, and what the one-line message must say about it: the
  // value and the bounds as written, never CLI11's "0.000000" or DBL_MAX.
  struct Case {
    std::vector<std::string> args;
    const char* message;
  } cases[] = {
      {{"--max-triangles", "0"}, "--max-triangles"},
      {{"--max-triangles", "-5"}, "--max-triangles"},
      {{"--timeout", "0"}, "--timeout: 0 is not within 0.001 to 86400"},
      {{"--timeout", "1e300"}, "--timeout: 1e300 is not within 0.001 to 86400"},
      {{"--timeout", "nan"}, "--timeout: not a finite number: nan"},
      {{"--timeout", "inf"}, "--timeout: not a finite number: inf"},
      {{"--timeout", "10s"}, "--timeout: not a number: 10s"},
      {{"--memory-limit", "0"}, "--memory-limit: 0 is not within 1 to 1e+09"},
      {{"--memory-limit", "nan"}, "--memory-limit: not a finite number: nan"},
      {{"--feature-angle", "-1"}, "--feature-angle: -1 is not within 0 to 180"},
      {{"--feature-angle", "nan"}, "--feature-angle: not a finite number: nan"},
      {{"--feature-angle", "thirty"}, "--feature-angle: not a number: thirty"},
      {{"--size", "nan"}, "--size: not a finite number: nan"},
      {{"--size", "-1"}, "--size: -1 is not above 0"},
      {{"--size", "0"}, "--size: 0 is not above 0"},
      {{"--size", "abc"}, "--size: not a number: abc"},
      {{"--max-round-share-change", "1.5"}, "--max-round-share-change: 1.5 is not within 0 to 1"},
  };
  for (const Case& c : cases) {
    const Outcome r = analyze(in, c.args);
    const std::string what = c.args[0] + ' ' + c.args[1];
    EXPECT_EQ(r.code, 2) << what << ": " << describe(r);
    EXPECT_NE(r.out.find(c.message), std::string::npos) << what << ": " << r.out;
    EXPECT_EQ(r.out.find("000000"), std::string::npos) << what << ": " << r.out;
    EXPECT_FALSE(fs::exists(path("report.json")));
  }
  // `abstract`'s smoothing options the same way.
  for (const auto& [args, message] :
       {std::pair<std::vector<std::string>, const char*>{{"--smooth-alpha", "2"},
                                                         "--smooth-alpha: 2 is not within 0 to 1"},
        {{"--smooth-beta", "0.2"}, "--smooth-beta: 0.2 is not within 0.5 to 1"},
        {{"--smooth-beta", "half"}, "--smooth-beta: not a number: half"}}) {
    RunSpec spec;
    spec.args = {"abstract", in, "-q", "-o", path("sheets.vtu"), args[0], args[1]};
    const Outcome r = run(spec);
    EXPECT_EQ(r.code, 2) << args[0] << ' ' << args[1] << ": " << describe(r);
    EXPECT_NE(r.out.find(message), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(path("sheets.vtu")));
  }
  // A size in the wrong unit names itself as written.
  const Outcome tiny = analyze(in, {"--size", "1e-9"});
  EXPECT_EQ(tiny.code, 2) << describe(tiny);
  EXPECT_NE(tiny.out.find("re-meshing at size 1e-09 would need more than"), std::string::npos)
      << tiny.out;
  EXPECT_NE(tiny.out.find(in + ": "), std::string::npos) << tiny.out;  // the file named
  // A size too coarse for the part's wall: where the surface folds, and what to do.
  const std::string tube = put("tube.stl", testing::tube_surface(15, 25, 60, 1.5));
  const Outcome coarse = analyze(tube, {"--size", "4"});
  EXPECT_EQ(coarse.code, 2) << describe(coarse);
  EXPECT_NE(coarse.out.find("hexsort: error: " + tube +
                            ": re-meshing at size 4 made the surface intersect itself near ("),
            std::string::npos)
      << coarse.out;
  EXPECT_NE(coarse.out.find("try a smaller one"), std::string::npos) << coarse.out;
  EXPECT_FALSE(fs::exists(path("report.json")));
}

// ===========================================================================
// Outputs.

TEST_F(Robust, OutputsNeverReplaceTheInput) {
  const std::string in = put("part.stl", small_box());
  const std::string before = read_file(in);
  fs::create_symlink(in, path("link.stl"));
  fs::create_hard_link(in, path("hard.stl"));
  for (const std::string& target : {in, path("link.stl"), path("hard.stl"), path("./part.stl")}) {
    RunSpec spec;
    spec.args = {"analyze", in, "-q", "--report", target};
    Outcome r = run(spec);
    EXPECT_EQ(r.code, 2) << target << ": " << describe(r);
    EXPECT_NE(r.out.find("the report would overwrite the input"), std::string::npos) << r.out;
    spec.args = {"analyze", in, "-q", "--stages", target};
    r = run(spec);
    EXPECT_EQ(r.code, 2) << target << ": " << describe(r);
  }
  EXPECT_EQ(read_file(in), before);
  // `abstract -o` as well (an .obj input, since .obj is an abstraction format).
  const std::string obj_in = put("part.obj", obj(small_box()));
  const std::string obj_before = read_file(obj_in);
  fs::create_symlink(obj_in, path("link.obj"));
  for (const std::string& target : {obj_in, path("link.obj")}) {
    RunSpec spec;
    spec.args = {"abstract", obj_in, "-q", "-o", target};
    const Outcome r = run(spec);
    EXPECT_EQ(r.code, 2) << target << ": " << describe(r);
    EXPECT_NE(r.out.find("the output would overwrite the input"), std::string::npos) << r.out;
  }
  EXPECT_EQ(read_file(obj_in), obj_before);
}

// A full disk, simulated by a file-size limit: the first stage file cannot be
// written. The run says so, leaves no temporary file, and the files of an
// earlier run stay as they were.
TEST_F(Robust, FullDiskLeavesNoPartialFile) {
  const std::string in = put("box.stl", testing::box_surface(40, 30, 20, 2.0));
  fs::create_directories(path("stages"));
  write_file(path("stages/tets.vtu"), "earlier tets.vtu\n");
  write_file(path("report.json"), "earlier report\n");
  RunSpec spec;
  spec.file_size_limit = 64 * 1024;
  const Outcome r = analyze(in, {}, spec);
  EXPECT_EQ(r.code, 1) << describe(r);
  EXPECT_EQ(r.signal, 0) << describe(r);
  EXPECT_NE(r.out.find("hexsort: error: " + path("stages/tets.vtu") + ": write failed: File too large"),
            std::string::npos)
      << describe(r);
  EXPECT_EQ(read_file(path("stages/tets.vtu")), "earlier tets.vtu\n");
  EXPECT_EQ(read_file(path("report.json")), "earlier report\n");
  EXPECT_TRUE(temporaries(path("stages")).empty());
  EXPECT_TRUE(temporaries(dir_).empty());
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(path("stages"))) names.insert(e.path().filename().string());
  EXPECT_EQ(names, std::set<std::string>{"tets.vtu"});
}

// Killed (SIGKILL) while writing a stage file: no target is ever partial; each
// is the earlier complete file or its identical successor. Only
// write_atomically's hidden temporary may remain, which no reader of the target sees.
TEST_F(Robust, KilledMidWriteLeavesNoPartialFile) {
  const std::string in = put("tube.stl", testing::tube_surface(15, 25, 60, 1.0));
  ASSERT_EQ(analyze(in).code, 0);
  const std::map<std::string, std::string> complete = stage_files();
  ASSERT_GT(complete.at("tets.vtu").size(), 1000000u);
  RunSpec spec;
  spec.args = {"analyze", in, "-q", "--stages", path("stages")};
  int fd = -1;
  const pid_t pid = start(spec, &fd);
  ASSERT_GT(pid, 0);
  // Kill the moment a temporary appears in the stages folder: mid-write.
  bool killed = false;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(240);
  while (std::chrono::steady_clock::now() < give_up) {
    if (!temporaries(path("stages")).empty()) {
      ::kill(-pid, SIGKILL);
      killed = true;
      break;
    }
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      ::close(fd);
      FAIL() << "the run ended before a temporary file was seen";
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  const Outcome r = finish(pid, fd, 30);
  ASSERT_TRUE(killed) << describe(r);
  EXPECT_EQ(r.signal, SIGKILL) << describe(r);
  // Each stage file is the earlier one or its (identical) successor, never partial.
  EXPECT_TRUE(stage_files() == complete) << "a stage file was replaced by a partial one";
  for (const std::string& t : temporaries(path("stages"))) {
    const std::string name = fs::path(t).filename().string();
    EXPECT_TRUE(name[0] == '.' && complete.count(name.substr(1, name.find(".tmp.") - 1))) << t;
  }
}

// Interrupted (SIGINT, SIGTERM) while writing a stage file: the handler removes
// the temporary and the run ends by that signal; the earlier files stay.
TEST_F(Robust, InterruptedMidWriteLeavesNothing) {
  const std::string in = put("tube.stl", testing::tube_surface(15, 25, 60, 1.0));
  ASSERT_EQ(analyze(in).code, 0);
  const std::map<std::string, std::string> complete = stage_files();
  for (int sig : {SIGINT, SIGTERM}) {
    SCOPED_TRACE(strsignal(sig));
    RunSpec spec;
    spec.args = {"analyze", in, "-q", "--stages", path("stages")};
    int fd = -1;
    const pid_t pid = start(spec, &fd);
    ASSERT_GT(pid, 0);
    bool sent = false;
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(240);
    while (!sent && std::chrono::steady_clock::now() < give_up) {
      if (!temporaries(path("stages")).empty()) {
        ::kill(pid, sig);  // the main process only, as a terminal's Ctrl-C would reach it
        sent = true;
        break;
      }
      int status = 0;
      if (::waitpid(pid, &status, WNOHANG) == pid) {
        ::close(fd);
        FAIL() << "the run ended before a temporary file was seen";
      }
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    const Outcome r = finish(pid, fd, 60);
    ASSERT_TRUE(sent) << describe(r);
    EXPECT_EQ(r.signal, sig) << describe(r);
    EXPECT_TRUE(stage_files() == complete) << "a stage file was replaced by a partial one";
    EXPECT_TRUE(temporaries(path("stages")).empty()) << temporaries(path("stages")).front();
  }
}

// ===========================================================================
// Determinism.

TEST_F(Robust, SameInputSameOutputs) {
  const std::string in = put("tube.stl", testing::tube_surface(10, 16, 30, 2.0));
  auto once = [&](const std::string& tag) {
    RunSpec spec;
    spec.args = {"analyze", in, "-q", "--report", path(tag + ".json"), "--stages", path(tag)};
    EXPECT_EQ(run(spec).code, 0);
  };
  once("a");
  once("b");
  for (const char* f : {"tets.vtu", "prisms.vtu", "patches.vtu", "rails.vtu"}) {
    const std::string a = read_file(dir_ / "a" / f);
    EXPECT_FALSE(a.empty()) << f;
    EXPECT_TRUE(a == read_file(dir_ / "b" / f)) << f << " differs between two runs";
  }
  json ra = json::parse(read_file(path("a.json")));
  json rb = json::parse(read_file(path("b.json")));
  EXPECT_TRUE(ra.contains("timings"));
  ra.erase("timings");
  rb.erase("timings");
  EXPECT_EQ(ra, rb);
}

// Minor page faults of this thread so far (unused where the sanitizers'
// allocator stands in for glibc's, below).
[[maybe_unused]] long thread_minor_faults() {
  rusage usage{};
  getrusage(RUSAGE_THREAD, &usage);
  return usage.ru_minflt;
}

// tune_allocator: a large block freed comes back from the process, not as
// fresh pages from the system. Untuned, glibc maps a 48 MB block anew at
// each allocation, and every page of it faults again.
TEST(Allocator, FreedLargeBlocksAreReusedWithoutFaults) {
#ifdef HEXSORT_SANITIZE
  // The sanitizers' allocator replaces glibc's and takes no such settings.
  EXPECT_FALSE(tune_allocator());
#else
  ASSERT_TRUE(tune_allocator());
  const std::size_t bytes = 48u << 20;
  const long pages = static_cast<long>(bytes / 4096);
  const auto fill = [&] {
    const long before = thread_minor_faults();
    char* block = static_cast<char*>(std::malloc(bytes));
    EXPECT_NE(block, nullptr);
    std::memset(block, 1, bytes);
    // Read back through a volatile so that the writes are not optimized away.
    EXPECT_EQ(static_cast<volatile char*>(block)[bytes - 1], 1);
    std::free(block);
    return thread_minor_faults() - before;
  };
  // What fresh pages cost: at least a fault per 2 MB (the kernel may hand
  // out huge pages). A malloc'd first fill cannot be the reference: a block
  // an earlier test freed may already be in the process.
  const long before = thread_minor_faults();
  void* fresh = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  ASSERT_NE(fresh, MAP_FAILED);
  std::memset(fresh, 1, bytes);
  munmap(fresh, bytes);
  const long fresh_faults = thread_minor_faults() - before;
  EXPECT_GE(fresh_faults, static_cast<long>(bytes >> 21));
  fill();  // faulted in now, if it was not already
  EXPECT_LT(fill(), std::min(pages / 20, fresh_faults / 4));  // then the same pages come back
#endif
}

}  // namespace
}  // namespace hexsort
