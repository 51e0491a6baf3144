// Stage 1 tests: every surface reader/writer pair, the error messages of the
// readers, atomic writing, and the cell writers checked through meshio.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <bit>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "io.h"

namespace hexsort {
namespace {

namespace fs = std::filesystem;

// A fresh folder under GoogleTest's temp dir, removed with everything in it.
class Scratch {
 public:
  Scratch() {
    std::string pattern = (fs::path(::testing::TempDir()) / "hexsort_io_XXXXXX").string();
    char* made = ::mkdtemp(pattern.data());
    if (made == nullptr) ADD_FAILURE() << "mkdtemp failed: " << std::strerror(errno);
    dir_ = pattern;
  }
  ~Scratch() {
    std::error_code ec;
    fs::permissions(dir_, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(dir_, ec);
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  const fs::path& dir() const { return dir_; }
  // Names in the folder, to prove no temporary file was left behind.
  std::set<std::string> listing() const {
    std::set<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir_)) names.insert(entry.path().filename().string());
    return names;
  }

 private:
  fs::path dir_;
};

void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The readers' error contract: BadInput with exactly this message.
void expect_error(const std::string& path, const std::string& message) {
  const Result<SurfaceMesh> r = read_surface(path);
  ASSERT_FALSE(r.ok()) << path << " was read but should fail with: " << message;
  EXPECT_EQ(r.status().code(), ErrorCode::kBadInput);
  EXPECT_EQ(r.status().message(), message);
}

SurfaceMesh read_ok(const std::string& path) {
  Result<SurfaceMesh> r = read_surface(path);
  EXPECT_TRUE(r.ok()) << r.status().message();
  if (!r.ok()) return {};
  return std::move(r.value());
}

// --- Test surfaces, with coordinates that are not short decimals, so a lossy
// number format would show.

constexpr double kThird = 1.0 / 3.0;

SurfaceMesh tetrahedron() {
  SurfaceMesh m;
  m.vertices = {{0.1, 0.2, 0.3}, {1.0 + kThird, 0.2, 0.3}, {0.1, 1e-7 + 1.0, 0.3}, {0.1, 0.2, -2.5e17}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
  return m;
}

SurfaceMesh cube() {
  SurfaceMesh m;
  for (int i = 0; i < 8; ++i) {
    m.vertices.push_back({(i & 1) ? 1.1 : -kThird, (i & 2) ? 2.0 / 7.0 : 0.0, (i & 4) ? 1e-300 + 5.5 : -0.7});
  }
  // Listed so each vertex first appears in index order (as an STL read keeps it).
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

SurfaceMesh octahedron() {
  SurfaceMesh m;
  const double r = std::sqrt(2.0);
  m.vertices = {{r, 0, 0}, {0, r, 0}, {0, 0, r}, {-r, 0, 0}, {0, -r, 0}, {0, 0, -r}};
  m.triangles = {{0, 1, 2}, {1, 3, 2}, {3, 4, 2}, {4, 0, 2}, {1, 0, 5}, {3, 1, 5}, {4, 3, 5}, {0, 4, 5}};
  return m;
}

// Rounds to float32 through a volatile: GCC 12.2 (-O2 and -O3) compiles the
// loop `for (double& c : array) c = double(float(c));` into a plain copy of
// the first two elements, a vectorizer bug that once made this test lie.
double to_float32(double c) {
  volatile float f = static_cast<float>(c);
  return f;
}

// What an STL round trip should give: float32 coordinates, vertices numbered
// by first appearance in the triangles.
SurfaceMesh as_stl(const SurfaceMesh& m) {
  SurfaceMesh out;
  std::map<std::array<double, 3>, int> index;
  for (const Tri& t : m.triangles) {
    Tri nt{};
    for (int k = 0; k < 3; ++k) {
      Vec3 p = m.vertices[static_cast<std::size_t>(t[static_cast<std::size_t>(k)])];
      for (double& c : p) c = to_float32(c);
      auto [it, inserted] = index.emplace(p, static_cast<int>(out.vertices.size()));
      if (inserted) out.vertices.push_back(p);
      nt[static_cast<std::size_t>(k)] = it->second;
    }
    out.triangles.push_back(nt);
  }
  return out;
}

// Bitwise comparison of coordinates (so 0.1 vs 0.1000000000000001 fails).
void expect_same(const SurfaceMesh& want, const SurfaceMesh& got) {
  ASSERT_EQ(want.vertices.size(), got.vertices.size());
  ASSERT_EQ(want.triangles.size(), got.triangles.size());
  for (std::size_t v = 0; v < want.vertices.size(); ++v) {
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(std::bit_cast<std::uint64_t>(want.vertices[v][i] + 0.0), std::bit_cast<std::uint64_t>(got.vertices[v][i] + 0.0))
          << "vertex " << v << " axis " << i << ": " << want.vertices[v][i] << " vs " << got.vertices[v][i];
    }
  }
  for (std::size_t t = 0; t < want.triangles.size(); ++t) EXPECT_EQ(want.triangles[t], got.triangles[t]) << "triangle " << t;
}

// --- Byte builders for the binary files the tests write (little-endian
// unless told otherwise: binary STL always is, PLY may be either).

void put_bytes(std::string& s, std::uint64_t bits, int size, std::endian order) {
  for (int i = 0; i < size; ++i) {
    const int shift = 8 * (order == std::endian::little ? i : size - 1 - i);
    s.push_back(static_cast<char>((bits >> shift) & 0xff));
  }
}
void put_u8(std::string& s, std::uint8_t v) { s.push_back(static_cast<char>(v)); }
void put_u16(std::string& s, std::uint16_t v, std::endian order = std::endian::little) {
  put_bytes(s, v, 2, order);
}
void put_u32(std::string& s, std::uint32_t v, std::endian order = std::endian::little) {
  put_bytes(s, v, 4, order);
}
void put_i32(std::string& s, std::int32_t v, std::endian order = std::endian::little) {
  put_u32(s, static_cast<std::uint32_t>(v), order);
}
void put_f32(std::string& s, float v, std::endian order = std::endian::little) {
  put_u32(s, std::bit_cast<std::uint32_t>(v), order);
}
void put_f64(std::string& s, double v, std::endian order = std::endian::little) {
  put_bytes(s, std::bit_cast<std::uint64_t>(v), 8, order);
}

// A binary STL of `mesh` with the given 80-byte header text.
std::string binary_stl(const SurfaceMesh& mesh, const std::string& header) {
  std::string s = header;
  s.resize(80, ' ');
  put_u32(s, static_cast<std::uint32_t>(mesh.triangles.size()));
  for (const Tri& t : mesh.triangles) {
    for (int i = 0; i < 3; ++i) put_f32(s, 0.0f);
    for (int v : t) {
      for (double c : mesh.vertices[static_cast<std::size_t>(v)]) put_f32(s, static_cast<float>(c));
    }
    put_u16(s, 0);
  }
  return s;
}

// ===========================================================================
// Surface round trips.

TEST(IoRoundTrip, StlBinaryKeepsFloat32CoordinatesAndConnectivity) {
  Scratch dir;
  for (const SurfaceMesh& m : {tetrahedron(), cube(), octahedron()}) {
    const std::string path = dir.file("shape.stl");
    ASSERT_TRUE(write_surface(path, m).ok());
    EXPECT_EQ(fs::file_size(path), 84u + 50u * m.triangles.size());
    expect_same(as_stl(m), read_ok(path));
  }
}

TEST(IoRoundTrip, ObjIsBitExact) {
  Scratch dir;
  for (const SurfaceMesh& m : {tetrahedron(), cube(), octahedron()}) {
    const std::string path = dir.file("shape.obj");
    ASSERT_TRUE(write_surface(path, m).ok());
    expect_same(m, read_ok(path));
  }
}

TEST(IoRoundTrip, OffIsBitExact) {
  Scratch dir;
  for (const SurfaceMesh& m : {tetrahedron(), cube(), octahedron()}) {
    const std::string path = dir.file("shape.off");
    ASSERT_TRUE(write_surface(path, m).ok());
    expect_same(m, read_ok(path));
  }
}

TEST(IoRoundTrip, PlyAsciiIsBitExact) {
  Scratch dir;
  for (const SurfaceMesh& m : {tetrahedron(), cube(), octahedron()}) {
    const std::string path = dir.file("shape.ply");
    ASSERT_TRUE(write_surface(path, m).ok());
    EXPECT_EQ(read_file(path).rfind("ply\nformat ascii 1.0\n", 0), 0u);
    expect_same(m, read_ok(path));
  }
}

TEST(IoRoundTrip, ExtremeDoublesSurviveText) {
  Scratch dir;
  SurfaceMesh m;
  m.vertices = {{std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::max(), -0.1},
                {std::nextafter(1.0, 2.0), std::numeric_limits<double>::lowest(), 1e-310},
                {std::numeric_limits<double>::min(), 123456789012345678.0, std::nextafter(0.3, 0.0)}};
  m.triangles = {{0, 1, 2}};
  for (const char* ext : {".obj", ".off", ".ply"}) {
    const std::string path = dir.file(std::string("extreme") + ext);
    ASSERT_TRUE(write_surface(path, m).ok()) << ext;
    expect_same(m, read_ok(path));
  }
}

TEST(IoRoundTrip, UppercaseExtensions) {
  Scratch dir;
  for (const char* name : {"A.STL", "B.Obj", "C.OFF", "D.PlY"}) {
    const std::string path = dir.file(name);
    ASSERT_TRUE(write_surface(path, cube()).ok()) << name;
    EXPECT_EQ(read_ok(path).triangles.size(), 12u) << name;
  }
}

TEST(IoRoundTrip, AtomicWriteLeavesNoTemporaryFiles) {
  Scratch dir;
  ASSERT_TRUE(write_surface(dir.file("a.obj"), cube()).ok());
  ASSERT_TRUE(write_surface(dir.file("a.obj"), tetrahedron()).ok());  // replace
  EXPECT_EQ(dir.listing(), std::set<std::string>{"a.obj"});
  EXPECT_EQ(read_ok(dir.file("a.obj")).triangles.size(), 4u);
}

// ===========================================================================
// STL.

TEST(IoStl, BinaryWriterHeaderAndNormals) {
  Scratch dir;
  SurfaceMesh m;
  m.vertices = {{0, 0, 0}, {2, 0, 0}, {0, 3, 0}, {5, 5, 5}};
  m.triangles = {{0, 1, 2}, {0, 2, 1}, {3, 3, 3}};
  const std::string path = dir.file("n.stl");
  ASSERT_TRUE(write_surface(path, m).ok());
  const std::string bytes = read_file(path);
  ASSERT_EQ(bytes.size(), 84u + 150u);
  EXPECT_EQ(bytes.substr(0, 7), "hexsort");
  const auto normal = [&](int t, int axis) {
    float f;
    std::memcpy(&f, bytes.data() + 84 + 50 * t + 4 * axis, 4);
    return f;
  };
  EXPECT_EQ(normal(0, 2), 1.0f);
  EXPECT_EQ(normal(1, 2), -1.0f);
  EXPECT_EQ(normal(0, 0), 0.0f);
  EXPECT_EQ(normal(2, 0), 0.0f);  // degenerate: zero normal, not nan
  EXPECT_EQ(normal(2, 2), 0.0f);
  EXPECT_EQ(bytes[84 + 48], 0);
  EXPECT_EQ(bytes[84 + 49], 0);
}

TEST(IoStl, BinaryWithSolidHeaderIsReadAsBinary) {
  Scratch dir;
  const std::string path = dir.file("solid_header.stl");
  write_file(path, binary_stl(octahedron(), "solid octahedron exported by a careless tool"));
  expect_same(as_stl(octahedron()), read_ok(path));
}

TEST(IoStl, AsciiFromString) {
  Scratch dir;
  const std::string path = dir.file("tet.stl");
  write_file(path,
             "solid tet\n"
             "  facet normal 0 0 -1\n"
             "    outer loop\n"
             "      vertex 0 0 0\n"
             "      vertex 0 1 0\n"
             "      vertex 1 0 0\n"
             "    endloop\n"
             "  endfacet\n"
             "  facet normal 0 -1 0\n"
             "    outer loop\n"
             "      vertex 0 0 0\n"
             "      vertex 1 0 0\n"
             "      vertex 0 0 1\n"
             "    endloop\n"
             "  endfacet\n"
             "  facet normal 1 1 1\n"
             "    outer loop\n"
             "      vertex 1 0 0\n"
             "      vertex 0 1 0\n"
             "      vertex 0 0 1\n"
             "    endloop\n"
             "  endfacet\n"
             "  facet normal -1 0 0\n"
             "    outer loop\n"
             "      vertex 0 1 0\n"
             "      vertex 0 0 0\n"
             "      vertex 0 0 1\n"
             "    endloop\n"
             "  endfacet\n"
             "endsolid tet\n");
  SurfaceMesh want;
  want.vertices = {{0, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 0, 1}};
  want.triangles = {{0, 1, 2}, {0, 2, 3}, {2, 1, 3}, {1, 0, 3}};
  expect_same(want, read_ok(path));
}

TEST(IoStl, AsciiMultipleSolidsCrlfOddWhitespaceAndDoublePrecision) {
  Scratch dir;
  const std::string path = dir.file("multi.stl");
  // Two solids, CRLF, tabs, blank lines, uppercase keywords, nan normals, a
  // solid without a name, and 17-digit coordinates (kept as doubles).
  write_file(path,
             "  \r\n\tsolid first part\r\n"
             "facet normal nan nan nan\r\n outer   loop\r\n"
             "\t\tvertex 0.1 0.2 0.30000000000000004\r\n"
             "vertex +1e0 0 0\r\nvertex 0 1 0\r\n"
             "endloop\r\nendfacet\r\n\r\n"
             "endsolid first part\r\n"
             "SOLID\r\n"
             "FACET NORMAL 0 0 1 OUTER LOOP VERTEX 1 0 0 VERTEX 0 1 0 VERTEX 0 0 1 ENDLOOP ENDFACET\r\n"
             "ENDSOLID");
  SurfaceMesh want;
  want.vertices = {{0.1, 0.2, 0.30000000000000004}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  want.triangles = {{0, 1, 2}, {1, 2, 3}};
  expect_same(want, read_ok(path));
}

TEST(IoStl, AsciiErrorsNameTheLine) {
  Scratch dir;
  const std::string head = "solid s\nfacet normal 0 0 1\nouter loop\n";
  const std::string tail = "endloop\nendfacet\nendsolid s\n";
  const std::string path = dir.file("bad.stl");

  write_file(path, head + "vertex 0 0 0\nvertex 1 0x 0\nvertex 0 1 0\n" + tail);
  expect_error(path, path + ":5: malformed number '0x'");

  write_file(path, head + "vertex 0 0 0\nvertex 1 0 0\nvertex 0 nan 0\n" + tail);
  expect_error(path, path + ":6: non-finite coordinate 'nan'");

  write_file(path, head + "vertex 0 0 0\nvertex -inf 0 0\nvertex 0 1 0\n" + tail);
  expect_error(path, path + ":5: non-finite coordinate '-inf'");

  write_file(path, head + "vertex 0 0 0\nvertex 1e999 0 0\nvertex 0 1 0\n" + tail);
  expect_error(path, path + ":5: non-finite coordinate '1e999'");

  write_file(path, head + "vertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nvertex 1 1 0\n" + tail);
  expect_error(path, path + ":2: facet with 4 vertices (expected 3)");

  write_file(path, head + "vertex 0 0 0\nvertex 1 0 0\n" + tail);
  expect_error(path, path + ":2: facet with 2 vertices (expected 3)");

  write_file(path, head + "vertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\n");
  expect_error(path, path + ":7: unexpected end of file (expected 'endfacet')");

  write_file(path, head + "vertex 0 0 0\nvertex 1 0 0\nvertex 0 1");
  expect_error(path, path + ":6: unexpected end of file (expected a number)");

  write_file(path, head + "vertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n");
  expect_error(path, path + ":8: unexpected end of file (expected 'facet' or 'endsolid')");

  write_file(path, head + "vertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nfacet normal 0 0 1\n"
                          "outer lop\n");
  expect_error(path, path + ":10: expected 'loop', found 'lop'");
}

TEST(IoStl, EmptyAsciiSolidHasNoTriangles) {
  Scratch dir;
  const std::string path = dir.file("empty_solid.stl");
  write_file(path, "solid nothing\nendsolid nothing\n");
  expect_error(path, path + ": no triangles");
}

TEST(IoStl, TruncatedAndOverlongBinary) {
  Scratch dir;
  const std::string path = dir.file("cut.stl");
  std::string bytes = binary_stl(cube(), "hexsort test");
  write_file(path, bytes.substr(0, bytes.size() - 7));
  expect_error(path, path + ": binary STL claims 12 triangles (needs 684 bytes) but the file has 677 bytes");
  write_file(path, bytes + "extra");
  expect_error(path, path + ": binary STL claims 12 triangles (needs 684 bytes) but the file has 689 bytes");
  // A header starting with "solid" does not turn a truncated binary into text.
  bytes = binary_stl(cube(), "solid cube");
  write_file(path, bytes.substr(0, bytes.size() - 50));
  expect_error(path, path + ": binary STL claims 12 triangles (needs 684 bytes) but the file has 634 bytes");
  write_file(path, "hello");
  expect_error(path, path + ": not an STL file: 5 bytes is too short for a binary STL (84 at least) and it does not "
                            "start with 'solid'");
}

TEST(IoStl, HugeTriangleCountIsRejectedBeforeAllocating) {
  Scratch dir;
  const std::string path = dir.file("huge.stl");
  std::string bytes(80, 'x');
  put_u32(bytes, 0xFFFFFFFFu);
  bytes += std::string(50, '\0');
  write_file(path, bytes);
  // Allocating for 2^32-1 triangles would need hundreds of GB; this must
  // answer at once.
  const auto start = std::chrono::steady_clock::now();
  expect_error(path, path + ": binary STL claims 4294967295 triangles (needs 214748364834 bytes) but the file has 134 bytes");
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1));
}

TEST(IoStl, BinaryNonFiniteNamesTheTriangle) {
  Scratch dir;
  SurfaceMesh m = cube();
  const std::string path = dir.file("nan.stl");
  std::string bytes = binary_stl(m, "hexsort");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(bytes.data() + 84 + 50 * 7 + 12 + 12 * 2 + 4, &nan, 4);
  write_file(path, bytes);
  expect_error(path, path + ": triangle 7 has a non-finite coordinate");
  const float inf = std::numeric_limits<float>::infinity();
  bytes = binary_stl(m, "hexsort");
  std::memcpy(bytes.data() + 84 + 50 * 0 + 12, &inf, 4);
  write_file(path, bytes);
  expect_error(path, path + ": triangle 0 has a non-finite coordinate");
}

TEST(IoStl, WriterRefusesCoordinatesBeyondFloat) {
  Scratch dir;
  SurfaceMesh m = tetrahedron();
  m.vertices[2][1] = 1e300;
  const Status s = write_surface(dir.file("big.stl"), m);
  EXPECT_EQ(s.code(), ErrorCode::kBadInput);
  EXPECT_TRUE(dir.listing().empty());
}

TEST(IoStl, LargeBinaryIsFastAndMergedExactly) {
  // A 400 x 400 grid of quads on a torus-like closed surface: 320 000
  // triangles, 160 000 distinct vertices.
  Scratch dir;
  constexpr int kN = 400;
  SurfaceMesh m;
  for (int i = 0; i < kN; ++i) {
    for (int j = 0; j < kN; ++j) {
      const double u = 2 * std::numbers::pi * i / kN;
      const double v = 2 * std::numbers::pi * j / kN;
      m.vertices.push_back({(3 + std::cos(v)) * std::cos(u), (3 + std::cos(v)) * std::sin(u), std::sin(v)});
    }
  }
  const auto id = [](int i, int j) { return (i % kN) * kN + (j % kN); };
  for (int i = 0; i < kN; ++i) {
    for (int j = 0; j < kN; ++j) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  const std::string path = dir.file("torus.stl");
  ASSERT_TRUE(write_surface(path, m).ok());
  const auto start = std::chrono::steady_clock::now();
  const SurfaceMesh got = read_ok(path);
  const auto elapsed = std::chrono::steady_clock::now() - start;
  const SurfaceMesh want = as_stl(m);
  EXPECT_EQ(got.triangles.size(), m.triangles.size());
  EXPECT_EQ(got.vertices.size(), want.vertices.size());
  expect_same(want, got);
  EXPECT_LT(elapsed, std::chrono::seconds(2));  // generous: a shared, possibly sanitized build
}

// ===========================================================================
// Exact merging.

TEST(IoMerge, LastBitDifferenceStaysDistinct) {
  Scratch dir;
  const std::string path = dir.file("bits.obj");
  const double a = 0.1;
  const double b = std::nextafter(0.1, 1.0);
  std::ostringstream s;
  s.precision(17);
  s << "v 0 0 0\nv 1 0 0\nv " << a << " 1 0\nv " << b << " 1 0\nv 0 0 0\nf 1 2 3\nf 5 2 4\n";
  write_file(path, s.str());
  const SurfaceMesh m = read_ok(path);
  ASSERT_EQ(m.vertices.size(), 4u);  // v5 merges with v1; v3 and v4 stay apart
  EXPECT_EQ(m.vertices[2][0], a);
  EXPECT_EQ(m.vertices[3][0], b);
  EXPECT_EQ(m.triangles[0], (Tri{0, 1, 2}));
  EXPECT_EQ(m.triangles[1], (Tri{0, 1, 3}));
}

TEST(IoMerge, NegativeZeroMergesWithZero) {
  Scratch dir;
  const std::string path = dir.file("zero.stl");
  write_file(path,
             "solid z\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n"
             "facet normal 0 0 1\nouter loop\nvertex -0.0 -0 0\nvertex 0 1 0\nvertex 0 0 1\nendloop\nendfacet\n"
             "endsolid z\n");
  const SurfaceMesh m = read_ok(path);
  ASSERT_EQ(m.vertices.size(), 4u);
  EXPECT_EQ(m.triangles[1], (Tri{0, 2, 3}));
  EXPECT_FALSE(std::signbit(m.vertices[0][0]));
}

TEST(IoMerge, BinaryStlMergesInFirstOccurrenceOrder) {
  Scratch dir;
  SurfaceMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {-0.0, 0, 0}};
  m.triangles = {{3, 1, 2}, {4, 2, 1}, {0, 3, 2}};
  const std::string path = dir.file("order.stl");
  write_file(path, binary_stl(m, "hexsort"));
  const SurfaceMesh got = read_ok(path);
  ASSERT_EQ(got.vertices.size(), 4u);
  EXPECT_EQ(got.vertices[0], (Vec3{0, 0, 1}));
  EXPECT_EQ(got.triangles[0], (Tri{0, 1, 2}));
  EXPECT_EQ(got.triangles[1], (Tri{3, 2, 1}));
  EXPECT_EQ(got.triangles[2], (Tri{3, 0, 2}));  // -0.0 and 0.0 are one vertex
}

// ===========================================================================
// OBJ.

TEST(IoObj, IndexFormsNegativeIndicesAndIgnoredStatements) {
  Scratch dir;
  const std::string path = dir.file("forms.obj");
  write_file(path,
             "# comment\nmtllib x.mtl\no thing\ng group\ns 1\nusemtl red\n"
             "v 0 0 0\nv 1 0 0 1.0\nv 0 1 0 0.5 0.5 0.5\n"
             "vt 0 0\nvt 1 0\nvn 0 0 1\n"
             "f 1 2 3\n"
             "v 0 0 1  # trailing comment\n"
             "f 1/1 2/2 4/1\n"
             "f 2//1 3//1 4//1\n"
             "f -4/1/1 -1/2/1 -2/1/1\n"
             "l 1 2\n");
  SurfaceMesh want;
  want.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  want.triangles = {{0, 1, 2}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  expect_same(want, read_ok(path));
}

TEST(IoObj, NegativeIndicesAreRelativeToTheCurrentCount) {
  Scratch dir;
  const std::string path = dir.file("neg.obj");
  write_file(path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 5 5 5\nv 6 5 5\nf -5 -2 -1\n");
  SurfaceMesh want;
  want.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 5, 5}, {6, 5, 5}};
  want.triangles = {{0, 1, 2}, {0, 3, 4}};
  expect_same(want, read_ok(path));
}

TEST(IoObj, PolygonsAreFanTriangulatedAndLineContinuationsJoined) {
  Scratch dir;
  const std::string path = dir.file("poly.obj");
  write_file(path, "v 0 0 0\nv 1 0 0\nv 2 1 0\nv 1 2 0\nv 0 1 0\nf 1 2 3 \\\n 4 5\n");
  const SurfaceMesh m = read_ok(path);
  ASSERT_EQ(m.triangles.size(), 3u);
  EXPECT_EQ(m.triangles[0], (Tri{0, 1, 2}));
  EXPECT_EQ(m.triangles[1], (Tri{0, 2, 3}));
  EXPECT_EQ(m.triangles[2], (Tri{0, 3, 4}));
}

TEST(IoObj, UnreferencedVerticesAreDroppedInFileOrder) {
  Scratch dir;
  const std::string path = dir.file("unused.obj");
  write_file(path, "v 9 9 9\nv 0 0 0\nv 8 8 8\nv 1 0 0\nv 0 1 0\nv 0 0 0\nf 6 4 5\nf 2 5 4\n");
  SurfaceMesh want;
  want.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};  // v6 duplicates v2
  want.triangles = {{0, 1, 2}, {0, 2, 1}};
  expect_same(want, read_ok(path));
}

TEST(IoObj, Errors) {
  Scratch dir;
  const std::string path = dir.file("bad.obj");
  std::string forty;
  for (int i = 0; i < 40; ++i) {
    forty += "v ";
    forty += std::to_string(i);
    forty += " 0 0\n";
  }

  write_file(path, forty + "f 1 2 3\nf 1 57 3\n");
  expect_error(path, path + ":42: vertex index 57 out of range (1..40)");
  write_file(path, forty + "f 0 1 2\n");
  expect_error(path, path + ":41: vertex index 0 out of range (1..40)");
  write_file(path, forty + "f -41 1 2\n");
  expect_error(path, path + ":41: vertex index -41 out of range (-40..-1)");
  write_file(path, "f -1 -2 -3\n");
  expect_error(path, path + ":1: vertex index -1 out of range (no vertex defined yet)");
  write_file(path, forty + "f 1 2\n");
  expect_error(path, path + ":41: face with 2 vertices (need at least 3)");
  write_file(path, forty + "f 1 x/2 3\n");
  expect_error(path, path + ":41: malformed vertex reference 'x/2'");
  write_file(path, "v 0 0\n");
  expect_error(path, path + ":1: vertex needs 3 coordinates, found 2");
  write_file(path, "v 0 0 1..5\n");
  expect_error(path, path + ":1: malformed number '1..5'");
  write_file(path, "v 0 inf 0\n");
  expect_error(path, path + ":1: non-finite coordinate 'inf'");
  write_file(path, forty);
  expect_error(path, path + ": no triangles");
}

// ===========================================================================
// OFF.

TEST(IoOff, CommentsCountsOnHeaderLineColoursAndPolygons) {
  Scratch dir;
  const std::string path = dir.file("shape.off");
  write_file(path,
             "OFF 5 2 0 # counts on the header line\n"
             "# a comment line\n\n"
             "0 0 0\n1 0 0\n1 1 0 # corner\n0 1 0\n7 7 7\n"
             "4 0 1 2 3 255 0 0\n"
             "3 0 3 2\n");
  SurfaceMesh want;
  want.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};  // the unused 7 7 7 is dropped
  want.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 3, 2}};
  expect_same(want, read_ok(path));
}

TEST(IoOff, CountsOnTheirOwnLineAndVariants) {
  Scratch dir;
  const std::string path = dir.file("c.off");
  write_file(path, "COFF\r\n3 1 3\r\n0 0 0 1 1 1 1\r\n1 0 0 1 1 1 1\r\n0 1 0 1 1 1 1\r\n3 0 1 2\r\n");
  EXPECT_EQ(read_ok(path).triangles.size(), 1u);
}

TEST(IoOff, Errors) {
  Scratch dir;
  const std::string path = dir.file("bad.off");
  const std::string head = "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n";
  write_file(path, head + "3 0 1 2\n3 0 1 4\n");
  expect_error(path, path + ":8: vertex index 4 out of range (0..3)");
  write_file(path, head + "3 0 1 2\n3 0 -1 2\n");
  expect_error(path, path + ":8: vertex index -1 out of range (0..3)");
  write_file(path, head + "3 0 1 2\n4 0 1 2\n");
  expect_error(path, path + ":8: face with 4 vertices lists only 3 indices");
  write_file(path, head + "3 0 1 2\n2 0 1\n");
  expect_error(path, path + ":8: face with 2 vertices (need at least 3)");
  write_file(path, head + "3 0 1 2\n");
  expect_error(path, path + ":7: unexpected end of file: expected 2 faces, found 1");
  write_file(path, "OFF\n4 2 0\n0 0 0\n1 0\n");
  expect_error(path, path + ":4: vertex needs 3 coordinates, found 2");
  write_file(path, "OFF\n4 2 0\n0 0 0\n1 0 nan\n");
  expect_error(path, path + ":4: non-finite coordinate 'nan'");
  write_file(path, "OFF\n4\n");
  expect_error(path, path + ":2: OFF header needs the vertex and face counts");
  write_file(path, "PLY\n4 2 0\n");
  expect_error(path, path + ":1: not an OFF file (expected 'OFF', found 'PLY')");
  write_file(path, "OFF BINARY\n");
  expect_error(path, path + ":1: binary OFF is not supported");
  write_file(path, head + "3 0 1 2\n3 0 1 3\n3 1 2 3\n");
  expect_error(path, path + ":9: unexpected data after the last face (the header declares 2 faces)");
}

// ===========================================================================
// PLY.

// A binary PLY with mixed types, lists and elements the reader skips, in the
// given byte order; its surface is `mixed_ply_surface()`.
const double kMixedXs[4] = {0.1, 1.0 + kThird, 0.1, 0.1};
const float kMixedYs[4] = {0.2f, 0.2f, 1.5f, 0.2f};
const std::int32_t kMixedZs[4] = {0, 0, 0, -3};

std::string mixed_ply(std::endian order) {
  std::string s =
      std::string("ply\r\nformat ") +
      (order == std::endian::little ? "binary_little_endian" : "binary_big_endian") +
      " 1.0\r\ncomment made by the test\r\nobj_info nothing\r\n"
      "element material 2\r\nproperty uchar id\r\nproperty list uint8 float32 rgb\r\n"
      "element vertex 4\r\nproperty int16 flag\r\nproperty double x\r\nproperty float y\r\n"
      "property list uchar int neighbours\r\nproperty int z\r\nproperty uchar alpha\r\n"
      "element face 2\r\nproperty uchar kind\r\nproperty list int uint vertex_index\r\n"
      "property float weight\r\n"
      "element edge 1\r\nproperty int a\r\nproperty int b\r\n"
      "end_header\n";
  // material: id, list of floats
  put_u8(s, 1);
  put_u8(s, 3);
  for (int i = 0; i < 3; ++i) put_f32(s, 0.5f, order);
  put_u8(s, 2);
  put_u8(s, 0);
  for (int v = 0; v < 4; ++v) {
    put_u16(s, 0xff00, order);
    put_f64(s, kMixedXs[v], order);
    put_f32(s, kMixedYs[v], order);
    put_u8(s, static_cast<std::uint8_t>(v));  // list of v ints
    for (int k = 0; k < v; ++k) put_i32(s, 99, order);
    put_i32(s, kMixedZs[v], order);
    put_u8(s, 7);
  }
  put_u8(s, 0);
  put_i32(s, 4, order);  // quad 0 1 2 3
  for (std::uint32_t i : {0u, 1u, 2u, 3u}) put_u32(s, i, order);
  put_f32(s, 1.0f, order);
  put_u8(s, 0);
  put_i32(s, 3, order);
  for (std::uint32_t i : {0u, 3u, 1u}) put_u32(s, i, order);
  put_f32(s, 1.0f, order);
  put_i32(s, 0, order);
  put_i32(s, 1, order);
  return s;
}

SurfaceMesh mixed_ply_surface() {
  SurfaceMesh want;
  for (int v = 0; v < 4; ++v) {
    want.vertices.push_back(
        {kMixedXs[v], static_cast<double>(kMixedYs[v]), static_cast<double>(kMixedZs[v])});
  }
  want.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 3, 1}};
  return want;
}

// Big-endian files (older scanners' and workstations' exports) hold the same
// records with every multi-byte value reversed; read as the other order they
// would give wrong coordinates and out-of-range indices.
TEST(IoPly, BinaryOfEitherByteOrderWithMixedTypesAndExtraElements) {
  Scratch dir;
  ASSERT_NE(mixed_ply(std::endian::big), mixed_ply(std::endian::little));
  for (const std::endian order : {std::endian::little, std::endian::big}) {
    SCOPED_TRACE(order == std::endian::little ? "little-endian" : "big-endian");
    const std::string path = dir.file("mixed.ply");
    const std::string s = mixed_ply(order);
    write_file(path, s);
    expect_same(mixed_ply_surface(), read_ok(path));

    // Cut inside the face element.
    write_file(path, s.substr(0, s.size() - 20));
    expect_error(path, path + ": PLY data ends early in element 'face' (record 1 of 2)");
  }
}

// Windows tools may save text with the UTF-8 byte order mark in front. It was
// read as part of the first token: an ASCII STL taken for a broken binary,
// an OBJ's first vertex skipped as an unknown statement, "OFF" not recognised.
TEST(IoText, AUtf8ByteOrderMarkIsSkippedInEveryTextFormat) {
  Scratch dir;
  const std::string bom = "\xEF\xBB\xBF";
  const std::string tet_stl =
      "solid tet\n"
      "facet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 0 1 0\nvertex 1 0 "
      "0\nendloop\nendfacet\n"
      "facet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 0 "
      "1\nendloop\nendfacet\n"
      "facet normal 0 0 0\nouter loop\nvertex 1 0 0\nvertex 0 1 0\nvertex 0 0 "
      "1\nendloop\nendfacet\n"
      "facet normal 0 0 0\nouter loop\nvertex 0 1 0\nvertex 0 0 0\nvertex 0 0 "
      "1\nendloop\nendfacet\n"
      "endsolid tet\n";
  const std::string corners = "0 0 0\n0 1 0\n1 0 0\n0 0 1\n";
  const std::string faces = "3 0 1 2\n3 0 2 3\n3 2 1 3\n3 1 0 3\n";
  const struct {
    const char* name;
    std::string text;
  } files[] = {
      {"tet.stl", tet_stl},
      {"tet.obj", "v 0 0 0\nv 0 1 0\nv 1 0 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 3 2 4\nf 2 1 4\n"},
      {"tet.off", "OFF\n4 4 0\n" + corners + faces},
      {"tet.ply",
       "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty "
       "float z\n"
       "element face 4\nproperty list uchar int vertex_indices\nend_header\n" +
           corners + faces},
  };
  for (const auto& file : files) {
    SCOPED_TRACE(file.name);
    const std::string plain = dir.file(std::string("plain_") + file.name);
    const std::string marked = dir.file(std::string("bom_") + file.name);
    write_file(plain, file.text);
    write_file(marked, bom + file.text);
    const SurfaceMesh want = read_ok(plain);
    ASSERT_EQ(want.triangles.size(), 4u);
    expect_same(want, read_ok(marked));
  }
  // The mark does not shift line numbers: an error on the first line is on line 1.
  const std::string bad = dir.file("bad.obj");
  write_file(bad, bom + "v 0 0\n");
  expect_error(bad, bad + ":1: vertex needs 3 coordinates, found 2");
}

TEST(IoPly, AsciiWithOtherElementsAndProperties) {
  Scratch dir;
  const std::string path = dir.file("a.ply");
  write_file(path,
             "ply\nformat ascii 1.0\ncomment x\n"
             "element camera 1\nproperty float view\n"
             "element vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\n"
             "property list uchar float tex\n"
             "element face 1\nproperty list uchar int vertex_indices\nproperty int material\n"
             "end_header\n"
             "1.5 anything goes on this line\n"
             "0 0 0 255 2 0.5 0.5\n1 0 0 0 0\n1 1 0 0 1 7\n0.25 1 0 0 0\n\n"
             "4 0 1 2 3 12\n");
  SurfaceMesh want;
  want.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0.25, 1, 0}};
  want.triangles = {{0, 1, 2}, {0, 2, 3}};
  expect_same(want, read_ok(path));
}

TEST(IoPly, HeaderErrors) {
  Scratch dir;
  const std::string path = dir.file("h.ply");
  const std::string vertex = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
  const std::string face = "element face 1\nproperty list uchar int vertex_indices\n";
  const std::string body = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";

  write_file(path, "plyx\nformat ascii 1.0\n" + vertex + face + "end_header\n" + body);
  expect_error(path, path + ": PLY header: the first line must be 'ply'");
  write_file(path, "ply\nformat binary_middle_endian 1.0\n" + vertex + face + "end_header\n");
  expect_error(path, path + ": PLY header: unknown format 'binary_middle_endian' (line 2)");
  write_file(path, "ply\nformat ascii 2.0\n" + vertex + face + "end_header\n" + body);
  expect_error(path, path + ": PLY header: unsupported format version '2.0' (line 2)");
  write_file(path, "ply\n" + vertex + face + "end_header\n" + body);
  expect_error(path, path + ": PLY header: missing 'format' line");
  write_file(path, "ply\nformat ascii 1.0\n" + vertex + face);
  expect_error(path, path + ": PLY header: missing 'end_header'");
  write_file(path, "ply\nformat ascii 1.0\n" + face + "end_header\n3 0 1 2\n");
  expect_error(path, path + ": PLY header: no 'vertex' element");
  write_file(path, "ply\nformat ascii 1.0\n" + vertex + "end_header\n" + body);
  expect_error(path, path + ": PLY header: no 'face' element");
  write_file(path, "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n" + face +
                       "end_header\n");
  expect_error(path, path + ": PLY header: vertex element lacks property 'z'");
  write_file(path, "ply\nformat ascii 1.0\n" + vertex + "element face 1\nproperty list uchar int corners\n" +
                       "end_header\n" + body);
  expect_error(path, path + ": PLY header: face element has no 'vertex_indices' list property");
  write_file(path, "ply\nformat ascii 1.0\n" + vertex + "element face 1\nproperty list uchar float vertex_indices\n" +
                       "end_header\n" + body);
  expect_error(path, path + ": PLY header: face vertex indices must have an integer type");
  write_file(path, "ply\nformat ascii 1.0\nelement vertex 3\nproperty real x\n" + face + "end_header\n");
  expect_error(path, path + ": PLY header: unknown property type 'real' (line 4)");
  write_file(path, "ply\nformat ascii 1.0\nproperty float x\n" + vertex + face + "end_header\n");
  expect_error(path, path + ": PLY header: property before any element (line 3)");
  write_file(path, "ply\nformat ascii 1.0\nelement vertex many\n" + face + "end_header\n");
  expect_error(path, path + ": PLY header: malformed element line, expected 'element NAME COUNT' (line 3)");
  write_file(path, "ply\nformat ascii 1.0\nbogus line\n" + vertex + face + "end_header\n");
  expect_error(path, path + ": PLY header: unexpected line 'bogus line' (line 3)");
}

TEST(IoPly, BodyErrors) {
  Scratch dir;
  const std::string path = dir.file("b.ply");
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  write_file(path, head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n");
  expect_error(path, path + ":13: vertex index 3 out of range (0..2)");
  write_file(path, head + "0 0 0\n1 0 0\n0 1 0\n3 0 1\n");
  expect_error(path, path + ":13: too few values for a 'face' record");
  write_file(path, head + "0 0 0\n1 0 0 5\n0 1 0\n3 0 1 2\n");
  expect_error(path, path + ":11: too many values for a 'vertex' record (unexpected '5')");
  write_file(path, head + "0 0 0\n1 0 0\n0 nan 0\n3 0 1 2\n");
  expect_error(path, path + ":12: non-finite coordinate 'nan'");
  write_file(path, head + "0 0 0\n1 0 0\n0 1 0\n");
  expect_error(path, path + ":12: unexpected end of file in element 'face' (record 0 of 1)");

  // Binary: an index out of range and a count no file could hold.
  std::string bin =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  std::string good = bin;
  for (int i = 0; i < 9; ++i) put_f32(good, static_cast<float>(i));
  std::string bad = good;
  put_u8(bad, 3);
  for (int i : {0, 1, 5}) put_i32(bad, i);
  write_file(path, bad);
  expect_error(path, path + ": PLY face 0: vertex index 5 out of range (0..2)");
  std::string huge =
      "ply\nformat binary_little_endian 1.0\nelement vertex 2000000000\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  for (int i = 0; i < 9; ++i) put_f32(huge, 0.0f);
  write_file(path, huge);
  expect_error(path, path + ": PLY element 'vertex' claims 2000000000 records (at least 2000000000 x 12 bytes) but only "
                            "36 bytes of data follow");
  std::string nan = bin;
  for (int i = 0; i < 9; ++i) put_f32(nan, i == 4 ? std::numeric_limits<float>::infinity() : 0.0f);
  put_u8(nan, 3);
  for (int i : {0, 1, 2}) put_i32(nan, i);
  write_file(path, nan);
  expect_error(path, path + ": PLY vertex 1 has a non-finite coordinate");
}

// ===========================================================================
// Files that cannot be read.

TEST(IoRead, UnknownExtension) {
  Scratch dir;
  const std::string path = dir.file("points.xyz");
  write_file(path, "1 2 3\n");
  expect_error(path, path + ": unknown surface format '.xyz' (expected .stl, .obj, .off or .ply)");
  const std::string bare = dir.file("noext");
  write_file(bare, "1 2 3\n");
  expect_error(bare, bare + ": no file extension to tell the surface format (expected .stl, .obj, .off or .ply)");
}

TEST(IoRead, MissingDirectoryEmptyAndUnreadable) {
  Scratch dir;
  expect_error(dir.file("missing.stl"), dir.file("missing.stl") + ": no such file");
  fs::create_directory(dir.file("folder.obj"));
  expect_error(dir.file("folder.obj"), dir.file("folder.obj") + ": is a directory, not a surface file");
  write_file(dir.file("empty.off"), "");
  expect_error(dir.file("empty.off"), dir.file("empty.off") + ": file is empty");
  write_file(dir.file("blank.obj"), "\n\n# nothing\n");
  expect_error(dir.file("blank.obj"), dir.file("blank.obj") + ": no triangles");
  write_file(dir.file("plain"), "x");
  expect_error(dir.file("plain") + "/inner.stl", dir.file("plain") + "/inner.stl" +
                                                     ": no such file (a parent in the path is not a folder)");
}

TEST(IoRead, UnreadableFile) {
  Scratch dir;
  const std::string path = dir.file("locked.ply");
  write_file(path, "ply\n");
  fs::permissions(path, fs::perms::none);
  const std::string want = path + ": cannot open for reading: permission denied";
  if (::geteuid() != 0) {
    expect_error(path, want);
    return;
  }
  // Root reads anything, so read from a child that gave up root for nobody.
  fs::permissions(dir.dir(), fs::perms::others_exec, fs::perm_options::add);
  int pipe_fds[2];
  ASSERT_EQ(::pipe(pipe_fds), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(pipe_fds[0]);
    std::string report = "setuid failed";
    if (::setgid(65534) == 0 && ::setuid(65534) == 0) {
      const Result<SurfaceMesh> r = read_surface(path);
      report = r.ok() ? std::string("read ok") : r.status().message();
      if (!r.ok() && r.status().code() != ErrorCode::kBadInput) report = "wrong code: " + report;
    }
    const ssize_t n = ::write(pipe_fds[1], report.data(), report.size());
    ::_exit(n == static_cast<ssize_t>(report.size()) ? 0 : 1);
  }
  ::close(pipe_fds[1]);
  std::string report;
  char buf[512];
  ssize_t n;
  while ((n = ::read(pipe_fds[0], buf, sizeof buf)) > 0) report.append(buf, static_cast<std::size_t>(n));
  ::close(pipe_fds[0]);
  int status = 0;
  ::waitpid(child, &status, 0);
  // Not a skip: a root that cannot become nobody leaves the case untested, a failure.
  ASSERT_NE(report, "setuid failed") << "running as root, the test could not drop to nobody (65534)";
  EXPECT_EQ(report, want);
}

// ===========================================================================
// Atomic writing.

TEST(IoWrite, MissingFolderFailsCleanly) {
  Scratch dir;
  const std::string path = dir.file("nope/out.obj");
  const Status s = write_surface(path, cube());
  EXPECT_EQ(s.code(), ErrorCode::kBadInput);
  EXPECT_EQ(s.message(), path + ": cannot write: folder '" + dir.file("nope") + "' does not exist");
  EXPECT_TRUE(dir.listing().empty());
  EXPECT_FALSE(fs::exists(dir.file("nope")));
  const Status c = write_cells(dir.file("nope/out.vtu"), CellMesh{});
  EXPECT_EQ(c.code(), ErrorCode::kBadInput);
  EXPECT_TRUE(dir.listing().empty());
}

// A pipe (as /dev/stdout often is) or a device (/dev/null) is written to, not
// replaced by a plain file; a pipe nobody reads from fails at once instead of
// waiting for a reader.
TEST(IoWrite, PipesAreWrittenToNotReplaced) {
  Scratch dir;
  const std::string fifo = dir.file("out.fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0) << std::strerror(errno);
  const auto is_fifo = [&] {
    struct stat st {};
    return ::lstat(fifo.c_str(), &st) == 0 && S_ISFIFO(st.st_mode);
  };
  const auto hello = [](std::ostream& os) {
    os << "hello\n";
    return Status::Ok();
  };
  Status s = write_atomically(fifo, hello);
  EXPECT_EQ(s.code(), ErrorCode::kBadInput);
  EXPECT_EQ(s.message(), fifo + ": cannot write: no process reads from it");
  EXPECT_TRUE(is_fifo());
  EXPECT_EQ(dir.listing(), std::set<std::string>{"out.fifo"});

  const int reader = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
  ASSERT_GE(reader, 0) << std::strerror(errno);
  s = write_atomically(fifo, hello);
  EXPECT_TRUE(s.ok()) << s.message();
  char got[16] = {};
  EXPECT_EQ(::read(reader, got, sizeof got), 6);
  EXPECT_STREQ(got, "hello\n");
  ::close(reader);
  EXPECT_TRUE(is_fifo());
  EXPECT_EQ(dir.listing(), std::set<std::string>{"out.fifo"});

  // Through a symlink too: the link stays, and so does the pipe.
  const std::string link = dir.file("out.link");
  ASSERT_EQ(::symlink(fifo.c_str(), link.c_str()), 0);
  s = write_atomically(link, hello);
  EXPECT_EQ(s.code(), ErrorCode::kBadInput);
  EXPECT_TRUE(is_fifo());
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(link)));
}

TEST(IoWrite, FailedWriteKeepsThePreviousFile) {
  Scratch dir;
  const std::string path = dir.file("keep.txt");
  write_file(path, "previous contents\n");

  Status s = write_atomically(path, [](std::ostream& os) {
    os << "half of a new fi";
    return Status::BadInput("the writer gave up");
  });
  EXPECT_EQ(s.message(), "the writer gave up");
  EXPECT_EQ(read_file(path), "previous contents\n");
  EXPECT_EQ(dir.listing(), std::set<std::string>{"keep.txt"});

  s = write_atomically(path, [](std::ostream& os) -> Status {
    os << std::string(1 << 20, 'x');  // more than one buffer's worth reached the disk
    throw std::runtime_error("boom");
  });
  EXPECT_EQ(s.code(), ErrorCode::kInternal);
  EXPECT_EQ(s.message(), path + ": internal error while writing: boom");
  EXPECT_EQ(read_file(path), "previous contents\n");
  EXPECT_EQ(dir.listing(), std::set<std::string>{"keep.txt"});

  s = write_atomically(path, [](std::ostream& os) {
    os.setstate(std::ios::badbit);
    return Status::Ok();
  });
  EXPECT_EQ(s.code(), ErrorCode::kBadInput);
  EXPECT_EQ(read_file(path), "previous contents\n");
  EXPECT_EQ(dir.listing(), std::set<std::string>{"keep.txt"});

  // A mesh the writer refuses does not touch the file either.
  SurfaceMesh broken = cube();
  broken.triangles[3][1] = 8;
  const std::string obj = dir.file("keep.obj");
  ASSERT_TRUE(write_surface(obj, tetrahedron()).ok());
  const std::string before = read_file(obj);
  s = write_surface(obj, broken);
  EXPECT_EQ(s.code(), ErrorCode::kInternal);
  EXPECT_EQ(s.message(), obj + ": triangle 3 refers to vertex 8 but the mesh has 8 vertices");
  EXPECT_EQ(read_file(obj), before);

  s = write_atomically(path, [](std::ostream& os) {
    os << "new contents\n";
    return Status::Ok();
  });
  EXPECT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(read_file(path), "new contents\n");
  EXPECT_EQ(dir.listing(), (std::set<std::string>{"keep.obj", "keep.txt"}));
}

TEST(IoWrite, ReplacingKeepsPermissionsAndRefusesFolders) {
  Scratch dir;
  const std::string path = dir.file("mode.off");
  write_file(path, "old");
  fs::permissions(path, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  ASSERT_TRUE(write_surface(path, cube()).ok());
  EXPECT_EQ(fs::status(path).permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  fs::create_directory(dir.file("taken.obj"));
  const Status s = write_surface(dir.file("taken.obj"), cube());
  EXPECT_EQ(s.code(), ErrorCode::kBadInput);
  EXPECT_EQ(s.message(), dir.file("taken.obj") + ": cannot write: it is a folder");
  EXPECT_TRUE(fs::is_directory(dir.file("taken.obj")));
}

TEST(IoWrite, UnknownExtensions) {
  Scratch dir;
  Status s = write_surface(dir.file("a.xyz"), cube());
  EXPECT_EQ(s.code(), ErrorCode::kBadInput);
  EXPECT_EQ(s.message(), dir.file("a.xyz") + ": unknown surface format '.xyz' (expected .stl, .obj, .off or .ply)");
  s = write_cells(dir.file("a.vtk"), CellMesh{});
  EXPECT_EQ(s.code(), ErrorCode::kBadInput);
  EXPECT_EQ(s.message(), dir.file("a.vtk") + ": unknown cell mesh format '.vtk' (expected .vtu, .msh or .inp)");
  EXPECT_TRUE(dir.listing().empty());
}

TEST(IoWrite, InconsistentCellMeshIsRefused) {
  Scratch dir;
  CellMesh m;
  m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.add_cell(CellType::kTriangle, {0, 1, 3});
  Status s = write_cells(dir.file("bad.vtu"), m);
  EXPECT_EQ(s.code(), ErrorCode::kInternal);
  EXPECT_EQ(s.message(), dir.file("bad.vtu") + ": cell 0 refers to point 3 but the mesh has 3 points");
  m.connectivity[2] = 2;
  m.cell_data.push_back({"q", false, {}});
  s = write_cells(dir.file("bad.vtu"), m);
  EXPECT_EQ(s.code(), ErrorCode::kInternal);
  EXPECT_EQ(s.message(), dir.file("bad.vtu") + ": cell data 'q' has 0 values, not a multiple of 1");
  m.cell_data[0].values = {std::nan("")};
  s = write_cells(dir.file("bad.vtu"), m);
  EXPECT_EQ(s.message(), dir.file("bad.vtu") + ": cell data 'q' has a non-finite value at cell 0");
  m.cell_data[0] = {"block", true, {1.5}};
  s = write_cells(dir.file("bad.vtu"), m);
  EXPECT_EQ(s.code(), ErrorCode::kInternal);
  m.cell_data.clear();
  m.cell_types.push_back(CellType::kTet);  // a type with no offsets entry
  s = write_cells(dir.file("bad.vtu"), m);
  EXPECT_EQ(s.code(), ErrorCode::kInternal);
  EXPECT_TRUE(dir.listing().empty());
}

// ===========================================================================
// Cell writers, checked through meshio.

// A small mixed mesh: a hex, a wedge on its top face, a tet on the wedge, plus
// a boundary triangle, quad and line. Coordinates are scaled and shifted so
// only round-trip printing reproduces them.
CellMesh mixed_mesh() {
  CellMesh m;
  const auto at = [](double x, double y, double z) { return Vec3{0.1 * x + kThird, 0.1 * y - 2.0 / 7.0, 0.1 * z}; };
  for (int i = 0; i < 8; ++i) {
    // VTK hexahedron order: bottom 0 1 2 3 counter-clockwise, then the top.
    const int bx = (i % 4 == 1 || i % 4 == 2) ? 1 : 0;
    const int by = (i % 4 >= 2) ? 1 : 0;
    m.points.push_back(at(bx, by, i / 4));
  }
  m.points.push_back(at(0, 0, 2));  // 8
  m.points.push_back(at(1, 0, 2));  // 9
  m.points.push_back(at(0, 1, 2));  // 10
  m.points.push_back(at(0, 0, 3));  // 11
  m.add_cell(CellType::kHex, {0, 1, 2, 3, 4, 5, 6, 7});
  // VTK wedge: (4,7,5) seen from (8,10,9) runs clockwise.
  m.add_cell(CellType::kWedge, {4, 7, 5, 8, 10, 9});
  m.add_cell(CellType::kTet, {8, 9, 10, 11});
  m.add_cell(CellType::kTriangle, {8, 9, 11});
  m.add_cell(CellType::kQuad, {0, 1, 5, 4});
  m.add_cell(CellType::kLine, {0, 1});
  m.add_cell(CellType::kHex, {0, 1, 2, 3, 4, 5, 6, 7});  // a second block-1 hex, later in the list
  m.cell_data.push_back({"block", true, {1, 1, 2, 3, 3, 4, 1}});
  m.cell_data.push_back({"quality", false, {0.5, kThird, 1e-300, -2.5, 0, 1, 0.75}});
  m.cell_data.push_back({"pair", false, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14}});
  std::vector<double> vec;
  for (int c = 0; c < 7; ++c) {
    for (int k = 0; k < 3; ++k) vec.push_back(c + 0.1 * k);
  }
  m.cell_data.push_back({"vector", false, vec});
  std::vector<double> temperature;
  for (std::size_t p = 0; p < m.points.size(); ++p) temperature.push_back(p * 1.5 - 3);
  m.point_data.push_back({"temperature", false, temperature});
  return m;
}

const char* meshio_name(CellType t) {
  switch (t) {
    case CellType::kLine: return "line";
    case CellType::kTriangle: return "triangle";
    case CellType::kQuad: return "quad";
    case CellType::kTet: return "tetra";
    case CellType::kWedge: return "wedge";
    case CellType::kHex: return "hexahedron";
  }
  return "?";
}

// Runs meshio on `path`; its report lists the points, then per cell its type,
// nodes and the values of `keys` (cell data arrays, flattened), then the cell
// sets, then the point data. Floats are printed with repr, which round-trips.
struct MeshioReport {
  std::size_t points = 0;
  std::size_t cells = 0;
  std::vector<Vec3> coordinates;
  std::vector<std::string> cell_lines;  // "TYPE n0 n1 ... | v v v"
  std::map<std::string, std::size_t> sets;
  std::map<std::string, std::vector<double>> point_data;
  std::vector<std::string> keys;
};

MeshioReport run_meshio(const Scratch& dir, const std::string& path) {
  const std::string script = dir.file("probe.py");
  write_file(script,
             "import sys, meshio\n"
             "m = meshio.read(sys.argv[1])\n"
             "print(len(m.points), sum(len(c.data) for c in m.cells))\n"
             "for p in m.points: print('p', *[repr(float(x)) for x in p])\n"
             "keys = sorted(k for k in m.cell_data if k != 'gmsh:geometrical')\n"
             "print('keys', *keys)\n"
             "for b, c in enumerate(m.cells):\n"
             "    for i, cell in enumerate(c.data):\n"
             "        vals = []\n"
             "        for k in keys:\n"
             "            v = m.cell_data[k][b][i]\n"
             "            vals += [repr(float(x)) for x in getattr(v, 'ravel', lambda: [v])()]\n"
             "        print('c', c.type, *[int(n) for n in cell], '|', *vals)\n"
             "for k in sorted(m.cell_sets): print('set', k, sum(len(s) for s in m.cell_sets[k]))\n"
             "for k in sorted(m.point_data):\n"
             "    if not k.startswith('gmsh:'): print('pd', k, *[repr(float(x)) for x in m.point_data[k].ravel()])\n");
  const std::string out_file = dir.file("probe.out");
  const std::string err_file = dir.file("probe.err");
  const std::string command =
      "/usr/bin/python3 '" + script + "' '" + path + "' >'" + out_file + "' 2>'" + err_file + "'";
  const int rc = std::system(command.c_str());
  MeshioReport report;
  // Missing python or meshio is a failure, not a skip: the formats must be
  // proven readable.
  EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 0)
      << "meshio could not read " << path << " (exit " << rc << "):\n" << read_file(err_file);
  std::istringstream in(read_file(out_file));
  in >> report.points >> report.cells;
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string kind;
    words >> kind;
    if (kind == "p") {
      std::string x, y, z;
      words >> x >> y >> z;
      report.coordinates.push_back({std::strtod(x.c_str(), nullptr), std::strtod(y.c_str(), nullptr),
                                    std::strtod(z.c_str(), nullptr)});
    } else if (kind == "c") {
      std::string rest;
      std::getline(words, rest);
      report.cell_lines.push_back(rest.substr(1));
    } else if (kind == "set") {
      std::string name;
      std::size_t n = 0;
      words >> name >> n;
      report.sets[name] = n;
    } else if (kind == "pd") {
      std::string name, v;
      words >> name;
      while (words >> v) report.point_data[name].push_back(std::strtod(v.c_str(), nullptr));
    } else if (kind == "keys") {
      std::string k;
      while (words >> k) report.keys.push_back(k);
    }
  }
  return report;
}

std::string repr(double v) {
  // Python's repr of a float: shortest round-trip digits, always with '.0' or
  // an exponent. Build it from our own shortest form.
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, r.ptr);
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  return s;
}

// The line meshio should print for cell c, with the values of `arrays`.
std::string expected_line(const CellMesh& m, std::size_t c, const std::vector<std::vector<double>>& arrays) {
  std::string s = meshio_name(m.cell_types[c]);
  // meshio keeps wedges in Gmsh's order (VTK's with corners 1<->2, 4<->5
  // swapped) whatever the file format, so every format must agree on this.
  const int wedge[6] = {0, 2, 1, 3, 5, 4};
  for (std::int64_t i = 0; i < m.offsets[c + 1] - m.offsets[c]; ++i) {
    const std::int64_t j = m.cell_types[c] == CellType::kWedge ? wedge[i] : i;
    s += ' ';
    s += std::to_string(m.connectivity[static_cast<std::size_t>(m.offsets[c] + j)]);
  }
  s += " |";
  for (const auto& values : arrays) {
    const std::size_t k = values.size() / m.num_cells();
    for (std::size_t j = 0; j < k; ++j) {
      s += ' ';
      s += repr(values[c * k + j]);
    }
  }
  return s;
}

void expect_points(const CellMesh& m, const MeshioReport& r) {
  ASSERT_EQ(r.coordinates.size(), m.points.size());
  for (std::size_t p = 0; p < m.points.size(); ++p) EXPECT_EQ(r.coordinates[p], m.points[p]) << "point " << p;
}

TEST(IoCells, VtuStructureAndMeshio) {
  Scratch dir;
  const CellMesh m = mixed_mesh();
  const std::string path = dir.file("mixed.vtu");
  ASSERT_TRUE(write_cells(path, m).ok());
  const std::string text = read_file(path);
  EXPECT_NE(text.find("<VTKFile type=\"UnstructuredGrid\" version=\"0.1\""), std::string::npos);
  EXPECT_NE(text.find("<DataArray type=\"Int32\" Name=\"block\" NumberOfComponents=\"1\" format=\"ascii\">"),
            std::string::npos);
  EXPECT_NE(text.find("<DataArray type=\"Float64\" Name=\"vector\" NumberOfComponents=\"3\" format=\"ascii\">"),
            std::string::npos);
  EXPECT_NE(text.find("<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n          12\n          13\n"
                      "          10\n          5\n          9\n          3\n          12\n"),
            std::string::npos);

  const MeshioReport r = run_meshio(dir, path);
  EXPECT_EQ(r.points, 12u);
  EXPECT_EQ(r.cells, 7u);
  expect_points(m, r);
  // VTU keeps the cell order; arrays are listed by name.
  EXPECT_EQ(r.keys, (std::vector<std::string>{"block", "pair", "quality", "vector"}));
  ASSERT_EQ(r.cell_lines.size(), 7u);
  for (std::size_t c = 0; c < 7; ++c) {
    EXPECT_EQ(r.cell_lines[c], expected_line(m, c, {m.cell_data[0].values, m.cell_data[2].values,
                                                    m.cell_data[1].values, m.cell_data[3].values}));
  }
  EXPECT_EQ(r.point_data.at("temperature"), m.point_data[0].values);
}

TEST(IoCells, MshStructureAndMeshio) {
  Scratch dir;
  const CellMesh m = mixed_mesh();
  const std::string path = dir.file("mixed.msh");
  ASSERT_TRUE(write_cells(path, m).ok());
  const std::string text = read_file(path);
  EXPECT_EQ(text.rfind("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Entities\n0 1 1 2\n", 0), 0u);
  // The wedge goes out as a Gmsh prism (type 6), corners 1<->2 and 4<->5
  // swapped into Gmsh's order.
  EXPECT_NE(text.find("\n3 1 6 1\n2 5 6 8 9 10 11\n"), std::string::npos);
  EXPECT_NE(text.find("\n3 1 5 2\n1 1 2 3 4 5 6 7 8\n7 1 2 3 4 5 6 7 8\n"), std::string::npos);

  const MeshioReport r = run_meshio(dir, path);
  EXPECT_EQ(r.points, 12u);
  EXPECT_EQ(r.cells, 7u);
  expect_points(m, r);
  // "pair" has 2 components, which Gmsh views cannot hold: two scalar views.
  EXPECT_EQ(r.keys, (std::vector<std::string>{"block", "gmsh:physical", "pair_0", "pair_1", "quality", "vector"}));
  std::vector<double> pair0, pair1;
  for (std::size_t c = 0; c < 7; ++c) {
    pair0.push_back(m.cell_data[2].values[2 * c]);
    pair1.push_back(m.cell_data[2].values[2 * c + 1]);
  }
  // Blocks: by dimension, then block (physical group), then Gmsh type.
  const std::vector<std::size_t> order = {5, 3, 4, 0, 6, 1, 2};
  ASSERT_EQ(r.cell_lines.size(), 7u);
  for (std::size_t i = 0; i < 7; ++i) {
    EXPECT_EQ(r.cell_lines[i], expected_line(m, order[i], {m.cell_data[0].values, m.cell_data[0].values, pair0, pair1,
                                                           m.cell_data[1].values, m.cell_data[3].values}));
  }
  EXPECT_EQ(r.point_data.at("temperature"), m.point_data[0].values);
}

TEST(IoCells, InpStructureAndMeshio) {
  Scratch dir;
  const CellMesh m = mixed_mesh();
  const std::string path = dir.file("mixed.inp");
  ASSERT_TRUE(write_cells(path, m).ok());
  const std::string text = read_file(path);
  EXPECT_NE(text.find("*ELEMENT, TYPE=C3D6\n2, 5, 6, 8, 9, 10, 11\n"), std::string::npos);
  EXPECT_NE(text.find("*ELEMENT, TYPE=C3D8\n1, 1, 2, 3, 4, 5, 6, 7, 8\n7, 1, 2, 3, 4, 5, 6, 7, 8\n"), std::string::npos);
  EXPECT_NE(text.find("*ELSET, ELSET=BLOCK_1\n1, 2, 7\n"), std::string::npos);

  const MeshioReport r = run_meshio(dir, path);
  EXPECT_EQ(r.points, 12u);
  EXPECT_EQ(r.cells, 7u);
  expect_points(m, r);
  const std::vector<std::size_t> order = {5, 3, 4, 2, 1, 0, 6};  // by type: line, tri, quad, tet, wedge, hex
  ASSERT_EQ(r.cell_lines.size(), 7u);
  for (std::size_t i = 0; i < 7; ++i) EXPECT_EQ(r.cell_lines[i], expected_line(m, order[i], {}));
  EXPECT_EQ(r.sets, (std::map<std::string, std::size_t>{{"BLOCK_1", 3}, {"BLOCK_2", 1}, {"BLOCK_3", 2}, {"BLOCK_4", 1}}));
}

// meshio converts wedges by convention only; Gmsh itself judges orientation.
// A wedge valid in VTK's order (and a hex and a tet) must have a positive
// Jacobian once written to .msh.
// Gmsh's reference prism (and Abaqus' C3D6) has corners (0,0,-1) (1,0,-1)
// (0,1,-1) then the same at z = +1: the first triangle's right-hand normal
// points at the second. A positive Jacobian is (p1 − p0) × (p2 − p0) · (p3 − p0) > 0.
TEST(IoCells, WedgesFollowTheGmshAndAbaqusPrismOrientation) {
  Scratch dir;
  CellMesh m = mixed_mesh();
  m.cell_data.clear();
  m.point_data.clear();
  auto jacobian_sign = [&](const std::array<long, 6>& n) {  // 1-based node tags
    const Vec3 &p0 = m.points[n[0] - 1], &p1 = m.points[n[1] - 1], &p2 = m.points[n[2] - 1],
               &p3 = m.points[n[3] - 1];
    const Vec3 u{p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
    const Vec3 v{p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
    const Vec3 w{p3[0] - p0[0], p3[1] - p0[1], p3[2] - p0[2]};
    return (u[1] * v[2] - u[2] * v[1]) * w[0] + (u[2] * v[0] - u[0] * v[2]) * w[1] +
           (u[0] * v[1] - u[1] * v[0]) * w[2];
  };
  // .msh: the element block of type 6 (prism) holds "tag n1 … n6".
  const std::string msh = dir.file("jac.msh");
  ASSERT_TRUE(write_cells(msh, m).ok());
  std::istringstream in(read_file(msh));
  std::string line;
  bool in_prisms = false, found = false;
  while (std::getline(in, line)) {
    std::istringstream f(line);
    std::vector<long> v;
    long x;
    while (f >> x) v.push_back(x);
    if (v.size() == 4 && v[2] == 6) {
      in_prisms = true;
      continue;
    }
    if (in_prisms && v.size() == 7) {
      EXPECT_GT(jacobian_sign({v[1], v[2], v[3], v[4], v[5], v[6]}), 0) << line;
      found = true;
      in_prisms = false;
    }
  }
  EXPECT_TRUE(found) << "no prism block in the .msh file";
  // .inp: the C3D6 element line "tag, n1, …, n6".
  const std::string inp = dir.file("jac.inp");
  ASSERT_TRUE(write_cells(inp, m).ok());
  std::istringstream text(read_file(inp));
  bool in_c3d6 = false;
  found = false;
  while (std::getline(text, line)) {
    if (line.rfind("*", 0) == 0) {
      in_c3d6 = line.find("C3D6") != std::string::npos;
      continue;
    }
    if (!in_c3d6) continue;
    for (char& c : line)
      if (c == ',') c = ' ';
    std::istringstream f(line);
    std::vector<long> v;
    long x;
    while (f >> x) v.push_back(x);
    ASSERT_EQ(v.size(), 7u) << line;
    EXPECT_GT(jacobian_sign({v[1], v[2], v[3], v[4], v[5], v[6]}), 0) << line;
    found = true;
  }
  EXPECT_TRUE(found) << "no C3D6 element in the .inp file";
}

TEST(IoCells, VtuEscapesArrayNames) {
  Scratch dir;
  CellMesh m;
  m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.add_cell(CellType::kTriangle, {0, 1, 2});
  m.cell_data.push_back({"a<b&\"c\"", true, {7}});
  const std::string path = dir.file("names.vtu");
  ASSERT_TRUE(write_cells(path, m).ok());
  const MeshioReport r = run_meshio(dir, path);
  EXPECT_EQ(r.keys, std::vector<std::string>{"a<b&\"c\""});
  ASSERT_EQ(r.cell_lines.size(), 1u);
  EXPECT_EQ(r.cell_lines[0], "triangle 0 1 2 | 7.0");
}

TEST(IoCells, EveryFormatHandlesATetOnlyMeshWithoutData) {
  Scratch dir;
  CellMesh m;
  m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
  m.add_cell(CellType::kTet, {0, 1, 2, 3});
  m.add_cell(CellType::kTet, {1, 2, 3, 4});
  for (const char* ext : {".vtu", ".msh", ".inp"}) {
    const std::string path = dir.file(std::string("tets") + ext);
    ASSERT_TRUE(write_cells(path, m).ok()) << ext;
    const MeshioReport r = run_meshio(dir, path);
    EXPECT_EQ(r.points, 5u) << ext;
    EXPECT_EQ(r.cells, 2u) << ext;
    ASSERT_EQ(r.cell_lines.size(), 2u) << ext;
    EXPECT_EQ(r.cell_lines[0], "tetra 0 1 2 3 |") << ext;
    EXPECT_EQ(r.cell_lines[1], "tetra 1 2 3 4 |") << ext;
  }
}

}  // namespace
}  // namespace hexsort
