// Stage 1 writers: surfaces (.stl binary, .obj, .off, .ply ASCII) and mixed cell
// meshes (.vtu, .msh, .inp), every one through write_atomically so a reader of
// the target never sees a half-written file.
//
// Node orders: CellMesh uses VTK's. Lines, triangles, quads, tets and hexes
// number their corners the same way in VTK, Gmsh and Abaqus. The wedge does
// not: in VTK the normal of triangle (0,1,2) by the right-hand rule points away
// from triangle (3,4,5) (vtkWedge's documented convention, which its face list
// and ParaView's cell volumes follow), while a Gmsh prism and an Abaqus C3D6
// have (0,1,2) counter-clockwise seen from (3,4,5). The .msh and .inp writers
// therefore swap corners 1<->2 and 4<->5 of every wedge, as meshio does.
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <filesystem>
#include <limits>
#include <map>
#include <new>
#include <streambuf>
#include <string>
#include <string_view>
#include <system_error>
#include <tuple>
#include <vector>

#include "io.h"

namespace hexsort {
namespace {

namespace fs = std::filesystem;

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string extension_of(const std::string& path) { return lower(fs::path(path).extension().string()); }

// ---------------------------------------------------------------------------
// Atomic file output.

// A streambuf over a POSIX descriptor: std::ofstream cannot be fsync'ed, and a
// rename without fsync can leave an empty file after a crash.
class FdBuf : public std::streambuf {
 public:
  explicit FdBuf(int fd) : fd_(fd), buffer_(1 << 16) { setp(buffer_.data(), buffer_.data() + buffer_.size()); }
  FdBuf(const FdBuf&) = delete;
  FdBuf& operator=(const FdBuf&) = delete;
  int error() const { return error_; }  // errno of the first failed write, 0 if none

 protected:
  int_type overflow(int_type ch) override {
    if (!drain()) return traits_type::eof();
    if (!traits_type::eq_int_type(ch, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(ch);
      pbump(1);
    }
    return traits_type::not_eof(ch);
  }

  std::streamsize xsputn(const char* s, std::streamsize n) override {
    if (n < static_cast<std::streamsize>(buffer_.size())) return std::streambuf::xsputn(s, n);
    // Large chunks go straight to the descriptor.
    if (!drain() || !write_all(s, static_cast<std::size_t>(n))) return 0;
    return n;
  }

  int sync() override { return drain() ? 0 : -1; }

 private:
  bool drain() {
    const bool ok = write_all(pbase(), static_cast<std::size_t>(pptr() - pbase()));
    setp(buffer_.data(), buffer_.data() + buffer_.size());
    return ok;
  }

  bool write_all(const char* p, std::size_t n) {
    if (error_ != 0) return false;
    while (n > 0) {
      const ssize_t written = ::write(fd_, p, n);
      if (written < 0) {
        if (errno == EINTR) continue;
        error_ = errno;
        return false;
      }
      p += written;
      n -= static_cast<std::size_t>(written);
    }
    return true;
  }

  int fd_;
  std::vector<char> buffer_;
  int error_ = 0;
};

// Formats text into a large buffer and hands it to the stream in chunks; far
// faster than operator<< per number, and std::to_chars gives the shortest
// string that reads back to the same double.
class TextOut {
 public:
  explicit TextOut(std::ostream& os) : os_(os) { buffer_.reserve(kChunk + 512); }
  TextOut(const TextOut&) = delete;
  TextOut& operator=(const TextOut&) = delete;
  ~TextOut() { flush(); }

  TextOut& operator<<(std::string_view s) {
    buffer_.append(s);
    return maybe_flush();
  }
  TextOut& operator<<(char c) {
    buffer_.push_back(c);
    return maybe_flush();
  }
  TextOut& operator<<(double v) {
    char tmp[64];
    const auto result = std::to_chars(tmp, tmp + sizeof tmp, v);
    buffer_.append(tmp, result.ptr);
    return maybe_flush();
  }
  TextOut& operator<<(long long v) {
    char tmp[32];
    const auto result = std::to_chars(tmp, tmp + sizeof tmp, v);
    buffer_.append(tmp, result.ptr);
    return maybe_flush();
  }
  TextOut& operator<<(int v) { return *this << static_cast<long long>(v); }
  TextOut& operator<<(long v) { return *this << static_cast<long long>(v); }
  TextOut& operator<<(unsigned long v) { return *this << static_cast<long long>(v); }

  void flush() {
    if (!buffer_.empty()) os_.write(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
    buffer_.clear();
  }

 private:
  static constexpr std::size_t kChunk = 1 << 16;
  TextOut& maybe_flush() {
    if (buffer_.size() >= kChunk) flush();
    return *this;
  }
  std::ostream& os_;
  std::string buffer_;
};

// ---------------------------------------------------------------------------
// Surfaces.

// The mesh invariants every surface writer relies on; breaking them is a bug
// upstream, hence Internal.
Status check_surface(const std::string& path, const SurfaceMesh& mesh) {
  const auto nv = static_cast<long long>(mesh.vertices.size());
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    for (double c : mesh.vertices[v]) {
      if (!std::isfinite(c)) {
        return Status::Internal(path + ": vertex " + std::to_string(v) + " has a non-finite coordinate");
      }
    }
  }
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int v : mesh.triangles[t]) {
      if (v < 0 || v >= nv) {
        return Status::Internal(path + ": triangle " + std::to_string(t) + " refers to vertex " + std::to_string(v) +
                                " but the mesh has " + std::to_string(nv) + " vertices");
      }
    }
  }
  return Status::Ok();
}

void put_le32(char* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<char>((v >> (8 * i)) & 0xffu);
}

void put_float(char* p, float f) { put_le32(p, std::bit_cast<std::uint32_t>(f)); }

Status write_stl(const std::string& path, std::ostream& os, const SurfaceMesh& mesh) {
  if (mesh.triangles.size() > std::numeric_limits<std::uint32_t>::max()) {
    return Status::BadInput(path + ": too many triangles for binary STL");
  }
  char header[84] = {};
  std::memcpy(header, "hexsort", 7);  // not "solid": that would suggest ASCII to naive readers
  put_le32(header + 80, static_cast<std::uint32_t>(mesh.triangles.size()));
  os.write(header, sizeof header);
  constexpr std::size_t kBatch = 4096;
  std::vector<char> records(kBatch * 50);
  std::size_t filled = 0;
  for (const Tri& tri : mesh.triangles) {
    const Vec3& a = mesh.vertices[static_cast<std::size_t>(tri[0])];
    const Vec3& b = mesh.vertices[static_cast<std::size_t>(tri[1])];
    const Vec3& c = mesh.vertices[static_cast<std::size_t>(tri[2])];
    const Vec3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const Vec3 w{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    Vec3 n{u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    const double length = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (double& x : n) x = (length > 0.0 && std::isfinite(length)) ? x / length : 0.0;
    char* r = records.data() + 50 * filled;
    for (int i = 0; i < 3; ++i) put_float(r + 4 * i, static_cast<float>(n[static_cast<std::size_t>(i)]));
    const Vec3* corners[3] = {&a, &b, &c};
    for (int k = 0; k < 3; ++k) {
      for (int i = 0; i < 3; ++i) {
        put_float(r + 12 + 12 * k + 4 * i, static_cast<float>((*corners[k])[static_cast<std::size_t>(i)]));
      }
    }
    r[48] = 0;
    r[49] = 0;
    if (++filled == kBatch) {
      os.write(records.data(), static_cast<std::streamsize>(50 * filled));
      filled = 0;
    }
  }
  os.write(records.data(), static_cast<std::streamsize>(50 * filled));
  return Status::Ok();
}

Status write_obj(std::ostream& os, const SurfaceMesh& mesh) {
  TextOut out(os);
  out << "# hexsort\n";
  for (const Vec3& v : mesh.vertices) out << "v " << v[0] << ' ' << v[1] << ' ' << v[2] << '\n';
  for (const Tri& t : mesh.triangles) out << "f " << t[0] + 1 << ' ' << t[1] + 1 << ' ' << t[2] + 1 << '\n';
  return Status::Ok();
}

Status write_off(std::ostream& os, const SurfaceMesh& mesh) {
  TextOut out(os);
  out << "OFF\n" << mesh.vertices.size() << ' ' << mesh.triangles.size() << " 0\n";
  for (const Vec3& v : mesh.vertices) out << v[0] << ' ' << v[1] << ' ' << v[2] << '\n';
  for (const Tri& t : mesh.triangles) out << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
  return Status::Ok();
}

Status write_ply(std::ostream& os, const SurfaceMesh& mesh) {
  TextOut out(os);
  // double coordinates so the ASCII values read back bit-exact.
  out << "ply\nformat ascii 1.0\ncomment hexsort\nelement vertex " << mesh.vertices.size()
      << "\nproperty double x\nproperty double y\nproperty double z\nelement face " << mesh.triangles.size()
      << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const Vec3& v : mesh.vertices) out << v[0] << ' ' << v[1] << ' ' << v[2] << '\n';
  for (const Tri& t : mesh.triangles) out << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
  return Status::Ok();
}

// ---------------------------------------------------------------------------
// Cell meshes.

struct CellInfo {
  int nodes;
  int dim;
  int vtk;
  int gmsh;
  const char* abaqus;
};

// Indexed by CellType. VTK ids: line 3, triangle 5, quad 9, tetra 10, wedge 13,
// hexahedron 12. Gmsh ids: line 1, triangle 2, quad 3, tet 4, hex 5, prism 6.
constexpr CellInfo kCellInfo[] = {
    {2, 1, 3, 1, "T3D2"}, {3, 2, 5, 2, "S3"}, {4, 2, 9, 3, "S4"},
    {4, 3, 10, 4, "C3D4"}, {6, 3, 13, 6, "C3D6"}, {8, 3, 12, 5, "C3D8"},
};

const CellInfo& info(CellType t) { return kCellInfo[static_cast<std::size_t>(t)]; }

// Corner i of a cell in Gmsh/Abaqus order is corner order[i] in VTK order.
constexpr std::array<int, 6> kWedgeToGmsh = {0, 2, 1, 3, 5, 4};

// Node `i` (0-based position) of cell `c` in Gmsh/Abaqus order, 0-based.
std::int64_t fe_node(const CellMesh& mesh, std::size_t c, std::int64_t i) {
  if (mesh.cell_types[c] == CellType::kWedge) i = kWedgeToGmsh[static_cast<std::size_t>(i)];
  return mesh.connectivity[static_cast<std::size_t>(mesh.offsets[c] + i)];
}

// Components of each data array (values per cell or per point).
struct DataShape {
  std::vector<int> cell_components;
  std::vector<int> point_components;
};

Status check_array(const std::string& path, const DataArray& array, std::size_t items, const char* what,
                   int& components) {
  const std::string name = path + ": " + what + " data '" + array.name + "'";
  if (items == 0) {
    if (!array.values.empty()) return Status::Internal(name + " has values but there are no " + what + "s");
    components = 1;
    return Status::Ok();
  }
  if (array.values.empty() || array.values.size() % items != 0) {
    return Status::Internal(name + " has " + std::to_string(array.values.size()) + " values, not a multiple of " +
                            std::to_string(items));
  }
  const std::size_t k = array.values.size() / items;
  if (k > 1000) return Status::Internal(name + " has " + std::to_string(k) + " components");
  components = static_cast<int>(k);
  for (std::size_t i = 0; i < array.values.size(); ++i) {
    const double v = array.values[i];
    // Readers (VTK's among them) cannot parse nan or inf in ASCII arrays.
    if (!std::isfinite(v)) {
      return Status::Internal(name + " has a non-finite value at " + what + " " + std::to_string(i / k));
    }
    if (array.integer && (v != std::floor(v) || v < std::numeric_limits<std::int32_t>::min() ||
                          v > std::numeric_limits<std::int32_t>::max())) {
      return Status::Internal(name + " is integer but holds " + std::to_string(v) + " at " + what + " " +
                              std::to_string(i / k));
    }
  }
  return Status::Ok();
}

// The invariants every cell writer relies on; breaking them is a bug upstream.
Status check_cells(const std::string& path, const CellMesh& mesh, DataShape& shape) {
  const std::size_t nc = mesh.num_cells();
  const auto np = static_cast<std::int64_t>(mesh.points.size());
  if (mesh.offsets.size() != nc + 1 || mesh.offsets.front() != 0 ||
      mesh.offsets.back() != static_cast<std::int64_t>(mesh.connectivity.size())) {
    return Status::Internal(path + ": cell mesh offsets do not match its cells and connectivity");
  }
  for (std::size_t p = 0; p < mesh.points.size(); ++p) {
    for (double c : mesh.points[p]) {
      if (!std::isfinite(c)) return Status::Internal(path + ": point " + std::to_string(p) + " has a non-finite coordinate");
    }
  }
  for (std::size_t c = 0; c < nc; ++c) {
    const auto type = static_cast<std::size_t>(mesh.cell_types[c]);
    if (type >= std::size(kCellInfo)) return Status::Internal(path + ": cell " + std::to_string(c) + " has an unknown type");
    const std::int64_t begin = mesh.offsets[c];
    const std::int64_t end = mesh.offsets[c + 1];
    if (end - begin != kCellInfo[type].nodes) {
      return Status::Internal(path + ": cell " + std::to_string(c) + " has " + std::to_string(end - begin) +
                              " nodes, its type needs " + std::to_string(kCellInfo[type].nodes));
    }
    for (std::int64_t i = begin; i < end; ++i) {
      const std::int64_t node = mesh.connectivity[static_cast<std::size_t>(i)];
      if (node < 0 || node >= np) {
        return Status::Internal(path + ": cell " + std::to_string(c) + " refers to point " + std::to_string(node) +
                                " but the mesh has " + std::to_string(np) + " points");
      }
    }
  }
  shape.cell_components.resize(mesh.cell_data.size());
  for (std::size_t a = 0; a < mesh.cell_data.size(); ++a) {
    Status s = check_array(path, mesh.cell_data[a], nc, "cell", shape.cell_components[a]);
    if (!s.ok()) return s;
  }
  shape.point_components.resize(mesh.point_data.size());
  for (std::size_t a = 0; a < mesh.point_data.size(); ++a) {
    Status s = check_array(path, mesh.point_data[a], mesh.points.size(), "point", shape.point_components[a]);
    if (!s.ok()) return s;
  }
  return Status::Ok();
}

void put_value(TextOut& out, const DataArray& array, std::size_t i) {
  if (array.integer) {
    out << static_cast<long long>(array.values[i]);
  } else {
    out << array.values[i];
  }
}

std::string xml_escape(std::string_view s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += (static_cast<unsigned char>(c) < 0x20) ? ' ' : c;
    }
  }
  return out;
}

void vtu_arrays(TextOut& out, const char* section, const std::vector<DataArray>& arrays,
                const std::vector<int>& components, std::size_t items) {
  if (arrays.empty()) return;
  out << "      <" << section << ">\n";
  for (std::size_t a = 0; a < arrays.size(); ++a) {
    const DataArray& array = arrays[a];
    const auto k = static_cast<std::size_t>(components[a]);
    out << "        <DataArray type=\"" << (array.integer ? "Int32" : "Float64") << "\" Name=\"" << xml_escape(array.name)
        << "\" NumberOfComponents=\"" << components[a] << "\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < items; ++i) {
      out << "          ";
      for (std::size_t j = 0; j < k; ++j) {
        if (j > 0) out << ' ';
        put_value(out, array, i * k + j);
      }
      out << '\n';
    }
    out << "        </DataArray>\n";
  }
  out << "      </" << section << ">\n";
}

Status write_vtu(std::ostream& os, const CellMesh& mesh, const DataShape& shape) {
  TextOut out(os);
  const std::size_t nc = mesh.num_cells();
  out << "<?xml version=\"1.0\"?>\n"
      << "<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      << "  <UnstructuredGrid>\n"
      << "    <Piece NumberOfPoints=\"" << mesh.points.size() << "\" NumberOfCells=\"" << nc << "\">\n";
  vtu_arrays(out, "PointData", mesh.point_data, shape.point_components, mesh.points.size());
  vtu_arrays(out, "CellData", mesh.cell_data, shape.cell_components, nc);
  out << "      <Points>\n        <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const Vec3& p : mesh.points) out << "          " << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
  out << "        </DataArray>\n      </Points>\n      <Cells>\n"
      << "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (std::size_t c = 0; c < nc; ++c) {
    out << "         ";
    for (std::int64_t i = mesh.offsets[c]; i < mesh.offsets[c + 1]; ++i) {
      out << ' ' << mesh.connectivity[static_cast<std::size_t>(i)];
    }
    out << '\n';
  }
  // Version 0.1 offsets are the end of each cell, without the leading 0.
  out << "        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (std::size_t c = 0; c < nc; ++c) out << "          " << mesh.offsets[c + 1] << '\n';
  out << "        </DataArray>\n        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
  for (std::size_t c = 0; c < nc; ++c) out << "          " << info(mesh.cell_types[c]).vtk << '\n';
  out << "        </DataArray>\n      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n";
  return Status::Ok();
}

// Gmsh string tags are double-quoted; keep names printable and quote-free.
std::string gmsh_name(std::string_view s) {
  std::string out;
  for (char c : s) out += c == '"' ? '\'' : (static_cast<unsigned char>(c) < 0x20 ? ' ' : c);
  return out;
}

// The "block" cell array that becomes Abaqus element sets and Gmsh physical
// groups, or null.
const DataArray* block_array(const CellMesh& mesh, const DataShape& shape) {
  for (std::size_t a = 0; a < mesh.cell_data.size(); ++a) {
    if (mesh.cell_data[a].name == "block" && mesh.cell_data[a].integer && shape.cell_components[a] == 1 &&
        mesh.num_cells() > 0) {
      return &mesh.cell_data[a];
    }
  }
  return nullptr;
}

// One $ElementData or $NodeData view. Gmsh views hold 1, 3 or 9 components;
// other widths are split into one scalar view per component, "name_0", ...
void gmsh_views(TextOut& out, const char* section, const DataArray& array, int components,
                const std::vector<std::size_t>& order, const std::vector<long long>& tags) {
  const auto k = static_cast<std::size_t>(components);
  const bool split = !(k == 1 || k == 3 || k == 9);
  for (std::size_t view = 0; view < (split ? k : 1); ++view) {
    const std::string name = split ? array.name + "_" + std::to_string(view) : array.name;
    out << '$' << section << "\n1\n\"" << gmsh_name(name) << "\"\n1\n0\n3\n0\n"
        << (split ? 1 : components) << '\n' << order.size() << '\n';
    for (std::size_t i = 0; i < order.size(); ++i) {
      const std::size_t item = order[i];
      out << tags[i];
      if (split) {
        out << ' ';
        put_value(out, array, item * k + view);
      } else {
        for (std::size_t j = 0; j < k; ++j) {
          out << ' ';
          put_value(out, array, item * k + j);
        }
      }
      out << '\n';
    }
    out << "$End" << section << '\n';
  }
}

Status write_msh(std::ostream& os, const CellMesh& mesh, const DataShape& shape) {
  TextOut out(os);
  const std::size_t nc = mesh.num_cells();
  const std::size_t np = mesh.points.size();

  // Entities: one per dimension used, or with a positive "block" array one per
  // (dimension, block value), carrying the block as its physical tag.
  const DataArray* block = block_array(mesh, shape);
  bool physical = block != nullptr;
  if (block) {
    for (double v : block->values) physical = physical && v > 0;
  }
  const auto group_of = [&](std::size_t c) { return physical ? static_cast<long long>(block->values[c]) : 0LL; };
  std::map<std::pair<int, long long>, int> entity_of;  // (dim, group) -> entity tag
  for (std::size_t c = 0; c < nc; ++c) entity_of.emplace(std::make_pair(info(mesh.cell_types[c]).dim, group_of(c)), 0);
  int counts[4] = {0, 0, 0, 0};
  for (auto& [key, tag] : entity_of) tag = ++counts[key.first];
  // Nodes all go on entity 1 of the highest dimension (a volume when there
  // are no cells at all).
  const int node_dim = entity_of.empty() ? 3 : entity_of.rbegin()->first.first;
  const int node_entity = 1;
  if (entity_of.empty()) counts[3] = 1;

  // Element blocks: cells grouped by (dim, entity, Gmsh type), in cell order.
  // Element tags are cell index + 1, so data maps back to the CellMesh cells.
  std::map<std::tuple<int, int, int>, std::vector<std::size_t>> blocks;
  for (std::size_t c = 0; c < nc; ++c) {
    const CellInfo& ci = info(mesh.cell_types[c]);
    blocks[{ci.dim, entity_of.at({ci.dim, group_of(c)}), ci.gmsh}].push_back(c);
  }
  // Bounding boxes of the entities.
  struct Box {
    Vec3 lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
            std::numeric_limits<double>::infinity()};
    Vec3 hi{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
            -std::numeric_limits<double>::infinity()};
    void add(const Vec3& p) {
      for (std::size_t i = 0; i < 3; ++i) {
        lo[i] = std::min(lo[i], p[i]);
        hi[i] = std::max(hi[i], p[i]);
      }
    }
  };
  std::map<std::pair<int, int>, Box> boxes;
  for (std::size_t c = 0; c < nc; ++c) {
    const int dim = info(mesh.cell_types[c]).dim;
    Box& box = boxes[{dim, entity_of.at({dim, group_of(c)})}];
    for (std::int64_t i = mesh.offsets[c]; i < mesh.offsets[c + 1]; ++i) {
      box.add(mesh.points[static_cast<std::size_t>(mesh.connectivity[static_cast<std::size_t>(i)])]);
    }
  }
  Box& node_box = boxes[{node_dim, node_entity}];
  for (const Vec3& p : mesh.points) node_box.add(p);
  std::map<std::pair<int, int>, long long> physical_of;
  for (const auto& [key, tag] : entity_of) physical_of[{key.first, tag}] = key.second;

  out << "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Entities\n0 " << counts[1] << ' ' << counts[2] << ' ' << counts[3]
      << '\n';
  for (int dim = 1; dim <= 3; ++dim) {
    for (int tag = 1; tag <= counts[dim]; ++tag) {
      Box box = boxes[{dim, tag}];
      if (box.lo[0] > box.hi[0]) box.lo = box.hi = Vec3{0.0, 0.0, 0.0};
      out << tag << ' ' << box.lo[0] << ' ' << box.lo[1] << ' ' << box.lo[2] << ' ' << box.hi[0] << ' ' << box.hi[1]
          << ' ' << box.hi[2];
      if (physical) {
        out << " 1 " << physical_of[{dim, tag}];
      } else {
        out << " 0";
      }
      out << " 0\n";  // no bounding entities
    }
  }
  out << "$EndEntities\n$Nodes\n";
  if (np == 0) {
    out << "0 0 0 0\n";
  } else {
    out << "1 " << np << " 1 " << np << '\n' << node_dim << ' ' << node_entity << " 0 " << np << '\n';
    for (std::size_t p = 1; p <= np; ++p) out << p << '\n';
    for (const Vec3& p : mesh.points) out << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
  }
  out << "$EndNodes\n$Elements\n";
  out << blocks.size() << ' ' << nc << ' ' << (nc == 0 ? 0 : 1) << ' ' << nc << '\n';
  std::vector<std::size_t> order;  // cells in file order, for the data views
  order.reserve(nc);
  for (const auto& [key, cells] : blocks) {
    out << std::get<0>(key) << ' ' << std::get<1>(key) << ' ' << std::get<2>(key) << ' ' << cells.size() << '\n';
    for (std::size_t c : cells) {
      out << c + 1;
      for (std::int64_t i = 0; i < mesh.offsets[c + 1] - mesh.offsets[c]; ++i) out << ' ' << fe_node(mesh, c, i) + 1;
      out << '\n';
      order.push_back(c);
    }
  }
  out << "$EndElements\n";
  // Data lines follow the element order of the file: Gmsh maps them by tag,
  // and readers that ignore the tags (meshio) still line them up right.
  std::vector<long long> cell_tags(order.size());
  for (std::size_t i = 0; i < order.size(); ++i) cell_tags[i] = static_cast<long long>(order[i]) + 1;
  std::vector<std::size_t> point_order(np);
  std::vector<long long> point_tags(np);
  for (std::size_t p = 0; p < np; ++p) {
    point_order[p] = p;
    point_tags[p] = static_cast<long long>(p) + 1;
  }
  if (np > 0) {
    for (std::size_t a = 0; a < mesh.point_data.size(); ++a) {
      gmsh_views(out, "NodeData", mesh.point_data[a], shape.point_components[a], point_order, point_tags);
    }
  }
  if (nc > 0) {
    for (std::size_t a = 0; a < mesh.cell_data.size(); ++a) {
      gmsh_views(out, "ElementData", mesh.cell_data[a], shape.cell_components[a], order, cell_tags);
    }
  }
  return Status::Ok();
}

// Abaqus names: letters, digits and underscores; "BLOCK_M3" for block -3.
std::string abaqus_set_name(long long value) {
  std::string name = value < 0 ? "BLOCK_M" : "BLOCK_";
  name += std::to_string(value < 0 ? -value : value);
  return name;
}

Status write_inp(std::ostream& os, const CellMesh& mesh, const DataShape& shape) {
  TextOut out(os);
  const std::size_t nc = mesh.num_cells();
  out << "*HEADING\nhexsort mesh\n*NODE\n";
  for (std::size_t p = 0; p < mesh.points.size(); ++p) {
    const Vec3& x = mesh.points[p];
    out << p + 1 << ", " << x[0] << ", " << x[1] << ", " << x[2] << '\n';
  }
  // One *ELEMENT block per type; element ids are cell index + 1 so sets and
  // results map back to the CellMesh cells.
  for (std::size_t type = 0; type < std::size(kCellInfo); ++type) {
    bool started = false;
    for (std::size_t c = 0; c < nc; ++c) {
      if (static_cast<std::size_t>(mesh.cell_types[c]) != type) continue;
      if (!started) {
        out << "*ELEMENT, TYPE=" << kCellInfo[type].abaqus << '\n';
        started = true;
      }
      out << c + 1;
      for (std::int64_t i = 0; i < mesh.offsets[c + 1] - mesh.offsets[c]; ++i) out << ", " << fe_node(mesh, c, i) + 1;
      out << '\n';
    }
  }
  if (const DataArray* block = block_array(mesh, shape)) {
    std::map<long long, std::vector<std::size_t>> sets;
    for (std::size_t c = 0; c < nc; ++c) sets[static_cast<long long>(block->values[c])].push_back(c + 1);
    for (const auto& [value, ids] : sets) {
      out << "*ELSET, ELSET=" << abaqus_set_name(value) << '\n';
      // Abaqus reads at most 16 entries per data line.
      for (std::size_t i = 0; i < ids.size(); ++i) {
        out << ids[i] << ((i + 1) % 16 == 0 || i + 1 == ids.size() ? "\n" : ", ");
      }
    }
  }
  return Status::Ok();
}

// Temporaries being written, for the signal handler: fixed slots of atomic
// pointers (async-signal-safe to read), each owned by one write_atomically call.
constexpr std::size_t kTemporarySlots = 16;
std::atomic<const char*> g_temporaries[kTemporarySlots];

// Registers `path` for removal on SIGINT/SIGTERM/SIGHUP while it lives.
class TemporaryGuard {
 public:
  explicit TemporaryGuard(const std::string& path) {
    for (std::size_t i = 0; i < kTemporarySlots; ++i) {
      const char* empty = nullptr;
      if (g_temporaries[i].compare_exchange_strong(empty, path.c_str())) {
        slot_ = i;
        return;
      }
    }
  }
  ~TemporaryGuard() {
    if (slot_ < kTemporarySlots) g_temporaries[slot_].store(nullptr);
  }
  TemporaryGuard(const TemporaryGuard&) = delete;
  TemporaryGuard& operator=(const TemporaryGuard&) = delete;

 private:
  std::size_t slot_ = kTemporarySlots;
};

extern "C" void remove_temporaries_and_die(int sig) {
  for (auto& slot : g_temporaries) {
    if (const char* path = slot.load()) ::unlink(path);
  }
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

}  // namespace

void remove_temporaries_on_signals() {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction action {};
    action.sa_handler = remove_temporaries_and_die;
    sigemptyset(&action.sa_mask);
    ::sigaction(sig, &action, nullptr);
  }
}

namespace {

// Runs `write` into descriptor `fd` and flushes it: its status, or the first
// failed write's.
Status write_to_descriptor(int fd, const std::string& path,
                           const std::function<Status(std::ostream&)>& write) {
  FdBuf buffer(fd);
  std::ostream os(&buffer);
  Status status;
  try {
    status = write(os);
  } catch (const std::bad_alloc&) {
    status = Status::Internal(path + ": out of memory while writing");
  } catch (const std::exception& e) {
    status = Status::Internal(path + ": internal error while writing: " + e.what());
  } catch (...) {
    status = Status::Internal(path + ": internal error while writing");
  }
  if (status.ok()) {
    os.flush();
    if (buffer.error() != 0) {
      status = Status::BadInput(path + ": write failed: " + std::strerror(buffer.error()));
    } else if (!os.good()) {
      status = Status::BadInput(path + ": write failed (stream error)");
    }
  }
  return status;
}

// A device or a pipe (/dev/null, /dev/stdout) is written to, never replaced:
// a rename onto it would put a plain file where the device was. A pipe no
// process reads from is refused at once instead of waiting for a reader.
Status write_in_place(const std::string& path, const fs::path& target,
                      const std::function<Status(std::ostream&)>& write) {
  const int fd = ::open(target.c_str(), O_WRONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) {
    const int err = errno;
    return Status::BadInput(
        path + ": cannot write: " +
        (err == ENXIO ? std::string("no process reads from it") : std::string(std::strerror(err))));
  }
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags >= 0) ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
  Status status = write_to_descriptor(fd, path, write);
  if (::close(fd) != 0 && status.ok())
    status = Status::BadInput(path + ": close failed: " + std::strerror(errno));
  return status;
}

}  // namespace

Status write_atomically(const std::string& path, const std::function<Status(std::ostream&)>& write) {
  std::string tmp;
  int fd = -1;
  try {
    if (path.empty()) return Status::BadInput("cannot write: empty output path");
    fs::path target(path);
    if (!target.has_filename()) return Status::BadInput(path + ": cannot write: the path names a folder, not a file");
    std::error_code ec;
    // Writing through a symlink replaces the file it points to, not the link.
    if (fs::is_symlink(fs::symlink_status(target, ec))) {
      const fs::path resolved = fs::canonical(target, ec);
      if (!ec) target = resolved;
    }
    fs::path dir = target.parent_path();
    if (dir.empty()) dir = ".";
    const fs::file_status dir_status = fs::status(dir, ec);
    if (!fs::exists(dir_status)) {
      return Status::BadInput(path + ": cannot write: folder '" + dir.string() + "' does not exist");
    }
    if (!fs::is_directory(dir_status)) {
      return Status::BadInput(path + ": cannot write: '" + dir.string() + "' is not a folder");
    }
    const fs::file_status target_status = fs::status(target, ec);
    if (fs::is_directory(target_status)) {
      return Status::BadInput(path + ": cannot write: it is a folder");
    }
    if (fs::exists(target_status) && !fs::is_regular_file(target_status)) {
      return write_in_place(path, target, write);
    }
    static std::atomic<unsigned> counter{0};
    tmp = (dir / ("." + target.filename().string() + ".tmp." + std::to_string(::getpid()) + "." +
                  std::to_string(counter.fetch_add(1))))
              .string();
    const TemporaryGuard guard(tmp);  // registered before it exists: a signal now removes nothing
    fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0) {
      const int err = errno;
      tmp.clear();
      return Status::BadInput(path + ": cannot create a file in '" + dir.string() + "': " + std::strerror(err));
    }
    // Replacing a file keeps its permissions.
    struct stat old {};
    if (::stat(target.c_str(), &old) == 0 && S_ISREG(old.st_mode)) ::fchmod(fd, old.st_mode & 07777);

    Status status = write_to_descriptor(fd, path, write);
    if (status.ok() && ::fsync(fd) != 0) status = Status::BadInput(path + ": fsync failed: " + std::strerror(errno));
    if (::close(fd) != 0 && status.ok()) status = Status::BadInput(path + ": close failed: " + std::strerror(errno));
    fd = -1;
    if (status.ok() && ::rename(tmp.c_str(), target.c_str()) != 0) {
      status = Status::BadInput(path + ": cannot rename the temporary file onto it: " + std::strerror(errno));
    }
    if (!status.ok()) {
      ::unlink(tmp.c_str());
      return status;
    }
    // Make the rename itself durable (best effort: some file systems refuse).
    const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dir_fd >= 0) {
      ::fsync(dir_fd);
      ::close(dir_fd);
    }
    return Status::Ok();
  } catch (const std::exception& e) {
    if (fd >= 0) ::close(fd);
    if (!tmp.empty()) ::unlink(tmp.c_str());
    return Status::Internal(path + ": internal error while writing: " + e.what());
  }
}

Status write_surface(const std::string& path, const SurfaceMesh& mesh) {
  try {
    const std::string ext = extension_of(path);
    if (ext != ".stl" && ext != ".obj" && ext != ".off" && ext != ".ply") {
      return Status::BadInput(path + ": unknown surface format '" + ext + "' (expected .stl, .obj, .off or .ply)");
    }
    Status valid = check_surface(path, mesh);
    if (!valid.ok()) return valid;
    if (ext == ".stl") {
      // STL stores float32; refuse what would turn into inf.
      for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
        for (double c : mesh.vertices[v]) {
          if (std::fabs(c) > static_cast<double>(std::numeric_limits<float>::max())) {
            return Status::BadInput(path + ": vertex " + std::to_string(v) + " coordinate " + std::to_string(c) +
                                    " does not fit the float32 of binary STL");
          }
        }
      }
      return write_atomically(path, [&](std::ostream& os) { return write_stl(path, os, mesh); });
    }
    if (ext == ".obj") return write_atomically(path, [&](std::ostream& os) { return write_obj(os, mesh); });
    if (ext == ".off") return write_atomically(path, [&](std::ostream& os) { return write_off(os, mesh); });
    return write_atomically(path, [&](std::ostream& os) { return write_ply(os, mesh); });
  } catch (const std::exception& e) {
    return Status::Internal(path + ": internal error while writing: " + e.what());
  }
}

Status write_cells(const std::string& path, const CellMesh& mesh) {
  try {
    const std::string ext = extension_of(path);
    if (ext != ".vtu" && ext != ".msh" && ext != ".inp") {
      return Status::BadInput(path + ": unknown cell mesh format '" + ext + "' (expected .vtu, .msh or .inp)");
    }
    DataShape shape;
    Status valid = check_cells(path, mesh, shape);
    if (!valid.ok()) return valid;
    if (ext == ".vtu") return write_atomically(path, [&](std::ostream& os) { return write_vtu(os, mesh, shape); });
    if (ext == ".msh") return write_atomically(path, [&](std::ostream& os) { return write_msh(os, mesh, shape); });
    return write_atomically(path, [&](std::ostream& os) { return write_inp(os, mesh, shape); });
  } catch (const std::exception& e) {
    return Status::Internal(path + ": internal error while writing: " + e.what());
  }
}

}  // namespace hexsort
