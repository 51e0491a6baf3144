// Stage 1 readers: STL (ASCII and binary), OBJ, OFF and PLY (ASCII and binary
// of either byte order) into a SurfaceMesh with exactly merged vertices.
//
// Each reader loads the whole file in one go and parses it in memory. Errors are
// raised internally as ReadFailure and turned into a BadInput Status at the API
// boundary, so no exception escapes read_surface.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <limits>
#include <memory>
#include <new>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "io.h"

namespace hexsort {
namespace {

// The one internal error type: a finished, user-facing BadInput message.
struct ReadFailure {
  std::string message;
};

[[noreturn]] void fail(std::string message) { throw ReadFailure{std::move(message)}; }

// "FILE:LINE: " prefix of every line-numbered message.
std::string at(const std::string& path, int line) { return path + ":" + std::to_string(line) + ": "; }

// Quotes a token for a message: bounded length, no control bytes, so a binary
// blob mistaken for text cannot wreck the one-line message.
std::string quoted(std::string_view token) {
  constexpr std::size_t kMax = 40;
  std::string out = "'";
  for (std::size_t i = 0; i < token.size() && i < kMax; ++i) {
    const auto c = static_cast<unsigned char>(token[i]);
    out += (c < 0x20 || c == 0x7f) ? '?' : static_cast<char>(c);
  }
  if (token.size() > kMax) out += "...";
  out += "'";
  return out;
}

// "(LO..HI)" for range messages, or "(EMPTY)" when there is no valid value.
// Built by appending: GCC 12 warns falsely (-Wrestrict) on "lit" + to_string().
std::string range(long long lo, long long hi, const char* empty) {
  std::string s = "(";
  if (hi < lo) {
    s += empty;
  } else {
    s += std::to_string(lo);
    s += "..";
    s += std::to_string(hi);
  }
  s += ')';
  return s;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i]))) {
      return false;
    }
  }
  return true;
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }

// ---------------------------------------------------------------------------
// Loading the file.

// A whole file in memory. Not a std::string: zero-filling 50 MB before
// overwriting it costs a noticeable part of a large binary STL read.
struct FileData {
  std::unique_ptr<char[]> bytes;
  std::size_t size = 0;
  std::string_view view() const { return {bytes.get(), size}; }
};

// Reads the whole file; every way of failing gets its own one-line message.
FileData load_file(const std::string& path) {
  // O_NONBLOCK: opening a FIFO (or a device) for reading must not wait for a
  // writer; anything but a regular file is refused below before any read.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
  if (fd < 0) {
    const int err = errno;
    if (err == ENOENT) fail(path + ": no such file");
    if (err == ENOTDIR) fail(path + ": no such file (a parent in the path is not a folder)");
    if (err == EACCES) fail(path + ": cannot open for reading: permission denied");
    fail(path + ": cannot open for reading: " + std::strerror(err));
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) fail(path + ": cannot stat: " + std::strerror(errno));
  if (S_ISDIR(st.st_mode)) fail(path + ": is a directory, not a surface file");
  if (S_ISFIFO(st.st_mode)) fail(path + ": is a pipe, not a regular file");
  if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode)) fail(path + ": is a device, not a regular file");
  if (!S_ISREG(st.st_mode)) fail(path + ": is not a regular file");
  if (st.st_size == 0) fail(path + ": file is empty");
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags >= 0) ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);

  FileData data;
  const auto capacity = static_cast<std::size_t>(st.st_size);
  data.bytes = std::make_unique_for_overwrite<char[]>(capacity);
  while (data.size < capacity) {
    const ssize_t n = ::read(fd, data.bytes.get() + data.size, capacity - data.size);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(path + ": read failed: " + std::strerror(errno));
    }
    if (n == 0) break;  // the file shrank while we read it
    data.size += static_cast<std::size_t>(n);
  }
  if (data.size == 0) fail(path + ": file is empty");
  return data;
}

// ---------------------------------------------------------------------------
// Numbers.

// Skips one leading '+' (from_chars takes none); false for an empty token or "+-".
bool skip_plus_sign(const char*& b, const char* e) {
  if (b != e && *b == '+') {
    ++b;
    if (b != e && *b == '-') return false;
  }
  return b != e;
}

// Parses a whole token as a double (from_chars: fast, locale-free). Accepts a
// leading '+', which from_chars does not; nan/inf parse and are rejected later.
bool parse_double(std::string_view token, double& out) {
  const char* b = token.data();
  const char* e = b + token.size();
  if (!skip_plus_sign(b, e)) return false;
  const auto [p, ec] = std::from_chars(b, e, out);
  if (ec == std::errc::result_out_of_range) {
    // Overflow or underflow: strtod tells which (HUGE_VAL or a tiny value).
    const std::string s(b, e);
    char* end = nullptr;
    out = std::strtod(s.c_str(), &end);
    return end == s.c_str() + s.size();
  }
  return ec == std::errc() && p == e;
}

bool parse_int(std::string_view token, long long& out) {
  const char* b = token.data();
  const char* e = b + token.size();
  if (!skip_plus_sign(b, e)) return false;
  const auto [p, ec] = std::from_chars(b, e, out);
  return ec == std::errc() && p == e;
}

// ---------------------------------------------------------------------------
// Text scanning.

// Whitespace-separated tokens of one line.
class Tokens {
 public:
  explicit Tokens(std::string_view line) : s_(line) {}
  bool next(std::string_view& token) {
    while (i_ < s_.size() && is_space(s_[i_])) ++i_;
    if (i_ >= s_.size()) return false;
    const std::size_t start = i_;
    while (i_ < s_.size() && !is_space(s_[i_])) ++i_;
    token = s_.substr(start, i_ - start);
    return true;
  }

 private:
  std::string_view s_;
  std::size_t i_ = 0;
};

// Lines of a text ("\n" or "\r\n" terminated), counted from 1.
class Lines {
 public:
  explicit Lines(std::string_view text) : text_(text) {}
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    const std::size_t nl = text_.find('\n', pos_);
    const std::size_t stop = nl == std::string_view::npos ? text_.size() : nl;
    line = text_.substr(pos_, stop - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = nl == std::string_view::npos ? text_.size() : nl + 1;
    ++number_;
    return true;
  }
  int number() const { return number_; }    // number of the line last returned
  std::size_t offset() const { return pos_; }  // byte offset just after it

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  int number_ = 0;
};

// A line with a '#' comment removed.
std::string_view strip_comment(std::string_view line) {
  const std::size_t hash = line.find('#');
  return hash == std::string_view::npos ? line : line.substr(0, hash);
}

bool is_blank(std::string_view line) {
  return std::all_of(line.begin(), line.end(), [](char c) { return is_space(c); });
}

// ---------------------------------------------------------------------------
// Exact vertex merging.

// Open-addressing hash set of points keyed on the bit patterns of the three
// doubles: bitwise-equal points share an index, numbered in first-seen order.
// Never a tolerance, so nearby-but-distinct points stay distinct. -0.0 is
// stored as +0.0 so the two zeros are one point. Each slot keeps 32 bits of
// the hash next to the index, so probing past other points rarely has to
// fetch their coordinates (a cache miss each).
class VertexMerger {
 public:
  explicit VertexMerger(std::size_t expected) {
    std::size_t capacity = 1024;
    while (capacity < 2 * expected) capacity *= 2;
    slots_.assign(capacity, kEmpty);
    vertices_.reserve(expected);
  }

  int add(Vec3 p) {
    for (double& c : p) {
      if (c == 0.0) c = 0.0;  // folds -0.0 onto +0.0
    }
    const std::uint64_t h = hash(p);
    // Surfaces list a vertex again a few triangles later; a small cache of
    // recent lookups answers those without touching the big table.
    Recent& recent = recent_[static_cast<std::size_t>(h >> 20) & (kRecent - 1)];
    if (recent.hash == h && recent.index >= 0 && vertices_[static_cast<std::size_t>(recent.index)] == p) {
      return recent.index;
    }
    const int found = find_or_insert(p, h);
    recent = {h, found};
    return found;
  }

  std::vector<Vec3> take() { return std::move(vertices_); }

 private:
  int find_or_insert(const Vec3& p, std::uint64_t h) {
    const std::uint64_t tag = h & 0xffffffff00000000ULL;
    const std::size_t mask = slots_.size() - 1;
    std::size_t i = static_cast<std::size_t>(h) & mask;
    while (true) {
      const std::uint64_t slot = slots_[i];
      if (slot == kEmpty) break;
      if ((slot & 0xffffffff00000000ULL) == tag) {
        const auto index = static_cast<std::uint32_t>(slot);
        if (vertices_[index] == p) return static_cast<int>(index);  // no NaN here: == is bitwise
      }
      i = (i + 1) & mask;
    }
    if (vertices_.size() >= static_cast<std::size_t>(std::numeric_limits<int>::max())) {
      throw ReadFailure{"too many vertices"};
    }
    const int index = static_cast<int>(vertices_.size());
    slots_[i] = tag | static_cast<std::uint32_t>(index);
    vertices_.push_back(p);
    if (2 * vertices_.size() > slots_.size()) grow();
    return index;
  }

  // No valid slot equals this: indices stay below 2^31.
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};
  static constexpr std::size_t kRecent = 4096;
  struct Recent {
    std::uint64_t hash = 0;
    int index = -1;
  };

  static std::uint64_t hash(const Vec3& p) {
    std::uint64_t h = std::bit_cast<std::uint64_t>(p[0]) * 0x9e3779b97f4a7c15ULL;
    h ^= std::bit_cast<std::uint64_t>(p[1]) * 0xc2b2ae3d27d4eb4fULL;
    h ^= std::bit_cast<std::uint64_t>(p[2]) * 0x165667b19e3779f9ULL;
    h ^= h >> 31;
    h *= 0xd6e8feb86659fd93ULL;
    h ^= h >> 32;
    return h;
  }

  void grow() {
    std::vector<std::uint64_t> bigger(slots_.size() * 2, kEmpty);
    const std::size_t mask = bigger.size() - 1;
    for (std::size_t v = 0; v < vertices_.size(); ++v) {
      const std::uint64_t h = hash(vertices_[v]);
      std::size_t i = static_cast<std::size_t>(h) & mask;
      while (bigger[i] != kEmpty) i = (i + 1) & mask;
      bigger[i] = (h & 0xffffffff00000000ULL) | static_cast<std::uint32_t>(v);
    }
    slots_.swap(bigger);
  }

  std::vector<std::uint64_t> slots_;
  std::vector<Vec3> vertices_;
  std::vector<Recent> recent_ = std::vector<Recent>(kRecent);
};

// For the indexed formats (OBJ, OFF, PLY): drops vertices no triangle uses and
// merges bitwise-equal ones, keeping file order among the survivors.
SurfaceMesh finish_indexed(const std::vector<Vec3>& vertices, std::vector<Tri> triangles) {
  std::vector<int> remap(vertices.size(), -1);
  std::size_t used = 0;
  for (const Tri& t : triangles) {
    for (int v : t) {
      if (remap[static_cast<std::size_t>(v)] == -1) {
        remap[static_cast<std::size_t>(v)] = -2;
        ++used;
      }
    }
  }
  VertexMerger merger(used);
  for (std::size_t v = 0; v < vertices.size(); ++v) {
    if (remap[v] == -2) remap[v] = merger.add(vertices[v]);
  }
  for (Tri& t : triangles) {
    for (int& v : t) v = remap[static_cast<std::size_t>(v)];
  }
  SurfaceMesh mesh;
  mesh.vertices = merger.take();
  mesh.triangles = std::move(triangles);
  return mesh;
}

// Fan-triangulates polygon `poly` (>= 3 corners) around its first corner.
void add_fan(const std::vector<int>& poly, std::vector<Tri>& triangles) {
  for (std::size_t i = 1; i + 1 < poly.size(); ++i) triangles.push_back({poly[0], poly[i], poly[i + 1]});
}

// ---------------------------------------------------------------------------
// STL.

// A value stored in the given byte order (STL: little-endian; PLY: either).
template <class T>
T load_ordered(const char* p, std::endian order) {
  T value;
  std::memcpy(&value, p, sizeof(T));
  if constexpr (sizeof(T) > 1) {
    if (order != std::endian::native) {
      auto bits = std::bit_cast<std::array<unsigned char, sizeof(T)>>(value);
      std::reverse(bits.begin(), bits.end());
      value = std::bit_cast<T>(bits);
    }
  }
  return value;
}

template <class T>
T load_le(const char* p) {
  return load_ordered<T>(p, std::endian::little);
}

SurfaceMesh read_binary_stl(const std::string& path, std::string_view data, std::uint32_t count) {
  if (count > static_cast<std::uint32_t>(std::numeric_limits<int>::max())) {
    fail(path + ": binary STL with " + std::to_string(count) + " triangles is too large");
  }
  SurfaceMesh mesh;
  mesh.triangles.reserve(count);  // safe: the file size already matched the count
  VertexMerger merger(count / 2 + 16);  // a closed surface has about T/2 vertices
  const char* record = data.data() + 84;
  for (std::uint32_t t = 0; t < count; ++t, record += 50) {
    Tri tri{};
    for (int corner = 0; corner < 3; ++corner) {
      Vec3 p{};
      for (int axis = 0; axis < 3; ++axis) {
        const float f = load_le<float>(record + 12 + 12 * corner + 4 * axis);
        if (!std::isfinite(f)) {
          fail(path + ": triangle " + std::to_string(t) + " has a non-finite coordinate");
        }
        p[static_cast<std::size_t>(axis)] = static_cast<double>(f);
      }
      tri[static_cast<std::size_t>(corner)] = merger.add(p);
    }
    mesh.triangles.push_back(tri);
  }
  mesh.vertices = merger.take();
  return mesh;
}

// Token scanner for ASCII STL, where line breaks are plain whitespace but the
// line of every token is remembered for messages.
class StlScanner {
 public:
  StlScanner(const std::string& path, std::string_view text) : path_(path), text_(text) {}

  // Next token, or empty at the end of the text.
  std::string_view next() {
    while (pos_ < text_.size() && is_space(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ >= text_.size()) return {};
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
    token_line_ = line_;
    return text_.substr(start, pos_ - start);
  }

  // Skips the rest of the current line (a solid's name).
  void skip_line() {
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
  }

  // Reads the keyword `word` (case-insensitive) or fails naming what was found.
  void expect(std::string_view word) {
    const std::string_view token = next();
    if (token.empty()) eof(std::string("'") + std::string(word) + "'");
    if (!iequals(token, word)) {
      fail(here() + "expected '" + std::string(word) + "', found " + quoted(token));
    }
  }

  double number(bool coordinate) {
    const std::string_view token = next();
    if (token.empty()) eof("a number");
    double value = 0.0;
    if (!parse_double(token, value)) fail(here() + "malformed number " + quoted(token));
    if (coordinate && !std::isfinite(value)) fail(here() + "non-finite coordinate " + quoted(token));
    return value;
  }

  [[noreturn]] void eof(const std::string& wanted) {
    fail(at(path_, token_line_) + "unexpected end of file (expected " + wanted + ")");
  }

  std::string here() const { return at(path_, token_line_); }
  int line() const { return token_line_; }

 private:
  const std::string& path_;
  std::string_view text_;
  std::size_t pos_ = 0;
  int line_ = 1;
  int token_line_ = 1;
};

SurfaceMesh read_ascii_stl(const std::string& path, std::string_view text) {
  StlScanner in(path, text);
  // ~250 bytes per facet in typical files; only a reservation hint.
  VertexMerger merger(text.size() / 500 + 16);
  SurfaceMesh mesh;
  std::string_view token = in.next();
  while (!token.empty()) {
    if (!iequals(token, "solid")) fail(in.here() + "expected 'solid', found " + quoted(token));
    in.skip_line();  // the solid's name
    while (true) {
      token = in.next();
      if (token.empty()) in.eof("'facet' or 'endsolid'");
      if (iequals(token, "endsolid")) {
        in.skip_line();
        break;
      }
      if (!iequals(token, "facet")) {
        fail(in.here() + "expected 'facet' or 'endsolid', found " + quoted(token));
      }
      const int facet_line = in.line();
      token = in.next();
      if (token.empty()) in.eof("'normal' or 'outer'");
      if (iequals(token, "normal")) {
        // The stored normal is ignored (it is recomputed from the corners when
        // needed); some exporters write nan for degenerate facets, so any
        // number is accepted here.
        for (int i = 0; i < 3; ++i) in.number(false);
        in.expect("outer");
      } else if (!iequals(token, "outer")) {
        fail(in.here() + "expected 'normal' or 'outer', found " + quoted(token));
      }
      in.expect("loop");
      Tri tri{};
      int corners = 0;
      while (true) {
        token = in.next();
        if (token.empty()) in.eof("'vertex' or 'endloop'");
        if (iequals(token, "endloop")) break;
        if (!iequals(token, "vertex")) {
          fail(in.here() + "expected 'vertex' or 'endloop', found " + quoted(token));
        }
        Vec3 p{};
        for (double& c : p) c = in.number(true);
        if (corners < 3) tri[static_cast<std::size_t>(corners)] = merger.add(p);
        ++corners;
      }
      if (corners != 3) {
        fail(at(path, facet_line) + "facet with " + std::to_string(corners) + " vertices (expected 3)");
      }
      in.expect("endfacet");
      mesh.triangles.push_back(tri);
    }
    token = in.next();
  }
  mesh.vertices = merger.take();
  return mesh;
}

// A text file saved by Windows tools may begin with the UTF-8 byte order mark;
// it is no part of the first line's text.
std::string_view without_utf8_bom(std::string_view text) {
  constexpr std::string_view kBom = "\xEF\xBB\xBF";
  return text.substr(0, kBom.size()) == kBom ? text.substr(kBom.size()) : text;
}

// Binary iff the size is exactly 84 + 50 n for the count n at offset 80, so a
// binary file whose header happens to begin with "solid" is still binary.
SurfaceMesh read_stl(const std::string& path, std::string_view bytes) {
  const std::uint64_t size = bytes.size();
  if (size >= 84) {
    const std::uint32_t count = load_le<std::uint32_t>(bytes.data() + 80);
    const std::uint64_t needed = 84 + 50 * static_cast<std::uint64_t>(count);
    if (needed == size) return read_binary_stl(path, bytes, count);
  }
  const std::string_view data = without_utf8_bom(bytes);
  std::size_t first = 0;
  while (first < data.size() && is_space(data[first])) ++first;
  const bool solid = data.size() - first >= 5 && iequals(data.substr(first, 5), "solid");
  // ASCII never holds a NUL byte; a binary file nearly always does (zero
  // attribute counts, zero coordinates), so "solid" + NUL is a broken binary.
  const bool text = data.find('\0') == std::string_view::npos;
  if (solid && text) return read_ascii_stl(path, data);
  if (size >= 84) {
    const std::uint32_t count = load_le<std::uint32_t>(bytes.data() + 80);
    const std::uint64_t needed = 84 + 50 * static_cast<std::uint64_t>(count);
    fail(path + ": binary STL claims " + std::to_string(count) + " triangles (needs " + std::to_string(needed) +
         " bytes) but the file has " + std::to_string(size) + " bytes");
  }
  fail(path + ": not an STL file: " + std::to_string(size) +
       " bytes is too short for a binary STL (84 at least) and it does not start with 'solid'");
}

// ---------------------------------------------------------------------------
// OBJ.

SurfaceMesh read_obj(const std::string& path, std::string_view text) {
  std::vector<Vec3> vertices;
  std::vector<Tri> triangles;
  std::vector<int> triangle_lines;  // for range errors found after the last 'v'
  std::vector<int> poly;
  std::string joined;  // a logical line built from '\' continuations
  Lines lines(text);
  std::string_view raw;
  while (lines.next(raw)) {
    const int line_no = lines.number();
    std::string_view line = strip_comment(raw);
    // A trailing backslash continues the statement on the next line.
    while (true) {
      std::size_t end = line.size();
      while (end > 0 && is_space(line[end - 1])) --end;
      if (end == 0 || line[end - 1] != '\\') break;
      joined.assign(line.substr(0, end - 1));
      joined += ' ';
      std::string_view more;
      if (!lines.next(more)) {
        line = joined;
        break;
      }
      joined += strip_comment(more);
      line = joined;
    }
    Tokens tokens(line);
    std::string_view keyword;
    if (!tokens.next(keyword)) continue;
    if (keyword == "v") {
      Vec3 p{};
      for (std::size_t i = 0; i < 3; ++i) {
        std::string_view token;
        if (!tokens.next(token)) {
          fail(at(path, line_no) + "vertex needs 3 coordinates, found " + std::to_string(i));
        }
        if (!parse_double(token, p[i])) fail(at(path, line_no) + "malformed number " + quoted(token));
        if (!std::isfinite(p[i])) fail(at(path, line_no) + "non-finite coordinate " + quoted(token));
      }
      // An optional w, or the r g b some tools append, is ignored.
      vertices.push_back(p);
    } else if (keyword == "f") {
      poly.clear();
      std::string_view token;
      while (tokens.next(token)) {
        const std::string_view index_text = token.substr(0, token.find('/'));
        long long index = 0;
        if (!parse_int(index_text, index)) {
          fail(at(path, line_no) + "malformed vertex reference " + quoted(token));
        }
        const long long count = static_cast<long long>(vertices.size());
        if (index < 0) {
          // Relative to the vertices defined so far: -1 is the latest.
          if (index < -count) {
            fail(at(path, line_no) + "vertex index " + std::to_string(index) + " out of range " +
                 range(-count, -1, "no vertex defined yet"));
          }
          poly.push_back(static_cast<int>(count + index));
        } else {
          // Positive indices are checked once every vertex is known.
          if (index > std::numeric_limits<int>::max()) {
            fail(at(path, line_no) + "vertex index " + std::to_string(index) + " out of range");
          }
          poly.push_back(static_cast<int>(index) - 1);
        }
      }
      if (poly.size() < 3) {
        fail(at(path, line_no) + "face with " + std::to_string(poly.size()) + " vertices (need at least 3)");
      }
      add_fan(poly, triangles);
      triangle_lines.resize(triangles.size(), line_no);
    }
    // vn, vt, vp, g, o, s, l, p, usemtl, mtllib, ... carry nothing we need.
  }
  const int n = static_cast<int>(vertices.size());
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    for (int v : triangles[t]) {
      if (v < 0 || v >= n) {
        fail(at(path, triangle_lines[t]) + "vertex index " + std::to_string(static_cast<long long>(v) + 1) +
             " out of range " + range(1, n, "the file has no vertices"));
      }
    }
  }
  if (triangles.empty()) fail(path + ": no triangles");
  return finish_indexed(vertices, std::move(triangles));
}

// ---------------------------------------------------------------------------
// OFF.

// Next line that is not blank once comments are removed; false at the end.
bool next_content_line(Lines& lines, std::string_view& line) {
  std::string_view raw;
  while (lines.next(raw)) {
    line = strip_comment(raw);
    if (!is_blank(line)) return true;
  }
  return false;
}

SurfaceMesh read_off(const std::string& path, std::string_view text) {
  Lines lines(text);
  std::string_view line;
  if (!next_content_line(lines, line)) fail(path + ": no triangles");
  Tokens header(line);
  std::string_view token;
  header.next(token);
  // [ST][C][N]OFF; their extra per-vertex data (colours, normals, texture
  // coordinates) follows x y z on the line and is ignored.
  std::string_view keyword = token;
  long long counts[3] = {0, 0, 0};
  int have = 0;
  if (keyword.ends_with("OFF")) {
    std::string_view prefix = keyword.substr(0, keyword.size() - 3);
    if (prefix.starts_with("ST")) prefix.remove_prefix(2);
    if (prefix.starts_with("C")) prefix.remove_prefix(1);
    if (prefix.starts_with("N")) prefix.remove_prefix(1);
    if (!prefix.empty()) fail(at(path, lines.number()) + "unsupported OFF variant " + quoted(keyword));
    if (header.next(token)) {
      if (token == "BINARY") fail(at(path, lines.number()) + "binary OFF is not supported");
      // Counts on the same line as OFF.
      do {
        if (have == 3 || !parse_int(token, counts[have])) {
          fail(at(path, lines.number()) + "malformed OFF header count " + quoted(token));
        }
        ++have;
      } while (header.next(token));
    }
  } else {
    long long dummy = 0;
    if (!parse_int(keyword, dummy)) {
      fail(at(path, lines.number()) + "not an OFF file (expected 'OFF', found " + quoted(keyword) + ")");
    }
    // The keyword is optional: this line already holds the counts.
    Tokens again(line);
    while (again.next(token)) {
      if (have == 3 || !parse_int(token, counts[have])) {
        fail(at(path, lines.number()) + "malformed OFF header count " + quoted(token));
      }
      ++have;
    }
  }
  if (have == 0) {
    if (!next_content_line(lines, line)) {
      fail(at(path, lines.number()) + "unexpected end of file (expected the vertex and face counts)");
    }
    Tokens count_tokens(line);
    while (count_tokens.next(token)) {
      if (have == 3 || !parse_int(token, counts[have])) {
        fail(at(path, lines.number()) + "malformed OFF header count " + quoted(token));
      }
      ++have;
    }
  }
  if (have < 2) fail(at(path, lines.number()) + "OFF header needs the vertex and face counts");
  const long long nv = counts[0];
  const long long nf = counts[1];
  if (nv < 0 || nf < 0 || nv > std::numeric_limits<int>::max() || nf > std::numeric_limits<int>::max()) {
    fail(at(path, lines.number()) + "invalid OFF counts " + std::to_string(nv) + " " + std::to_string(nf));
  }
  // Every record takes at least 2 bytes, so larger claims cannot be true;
  // reserve no more than the file could hold.
  const auto cap = static_cast<long long>(text.size() / 2);
  std::vector<Vec3> vertices;
  vertices.reserve(static_cast<std::size_t>(std::min(nv, cap)));
  std::vector<Tri> triangles;
  triangles.reserve(static_cast<std::size_t>(std::min(nf, cap)));

  for (long long v = 0; v < nv; ++v) {
    if (!next_content_line(lines, line)) {
      fail(at(path, lines.number()) + "unexpected end of file: expected " + std::to_string(nv) + " vertices, found " +
           std::to_string(v));
    }
    Tokens t(line);
    Vec3 p{};
    for (std::size_t i = 0; i < 3; ++i) {
      if (!t.next(token)) {
        fail(at(path, lines.number()) + "vertex needs 3 coordinates, found " + std::to_string(i));
      }
      if (!parse_double(token, p[i])) fail(at(path, lines.number()) + "malformed number " + quoted(token));
      if (!std::isfinite(p[i])) fail(at(path, lines.number()) + "non-finite coordinate " + quoted(token));
    }
    vertices.push_back(p);
  }
  std::vector<int> poly;
  for (long long f = 0; f < nf; ++f) {
    if (!next_content_line(lines, line)) {
      fail(at(path, lines.number()) + "unexpected end of file: expected " + std::to_string(nf) + " faces, found " +
           std::to_string(f));
    }
    Tokens t(line);
    long long k = 0;
    if (!t.next(token) || !parse_int(token, k)) {
      fail(at(path, lines.number()) + "malformed face vertex count " + quoted(token));
    }
    if (k < 3) fail(at(path, lines.number()) + "face with " + std::to_string(k) + " vertices (need at least 3)");
    poly.clear();
    for (long long i = 0; i < k; ++i) {
      long long index = 0;
      if (!t.next(token)) {
        fail(at(path, lines.number()) + "face with " + std::to_string(k) + " vertices lists only " +
             std::to_string(i) + " indices");
      }
      if (!parse_int(token, index)) fail(at(path, lines.number()) + "malformed vertex index " + quoted(token));
      if (index < 0 || index >= nv) {
        fail(at(path, lines.number()) + "vertex index " + std::to_string(index) + " out of range " +
             range(0, nv - 1, "the file has no vertices"));
      }
      poly.push_back(static_cast<int>(index));
    }
    // A colour may follow the indices; it is ignored.
    add_fan(poly, triangles);
  }
  if (next_content_line(lines, line)) {
    fail(at(path, lines.number()) + "unexpected data after the last face (the header declares " +
         std::to_string(nf) + " faces)");
  }
  if (triangles.empty()) fail(path + ": no triangles");
  return finish_indexed(vertices, std::move(triangles));
}

// ---------------------------------------------------------------------------
// PLY.

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

bool ply_type(std::string_view name, PlyType& type) {
  struct Entry {
    std::string_view name;
    PlyType type;
  };
  static constexpr Entry kTypes[] = {
      {"char", PlyType::kInt8},     {"int8", PlyType::kInt8},       {"uchar", PlyType::kUint8},
      {"uint8", PlyType::kUint8},   {"short", PlyType::kInt16},     {"int16", PlyType::kInt16},
      {"ushort", PlyType::kUint16}, {"uint16", PlyType::kUint16},   {"int", PlyType::kInt32},
      {"int32", PlyType::kInt32},   {"uint", PlyType::kUint32},     {"uint32", PlyType::kUint32},
      {"float", PlyType::kFloat32}, {"float32", PlyType::kFloat32}, {"double", PlyType::kFloat64},
      {"float64", PlyType::kFloat64},
  };
  for (const Entry& e : kTypes) {
    if (e.name == name) {
      type = e.type;
      return true;
    }
  }
  return false;
}

std::size_t ply_size(PlyType t) {
  switch (t) {
    case PlyType::kInt8:
    case PlyType::kUint8: return 1;
    case PlyType::kInt16:
    case PlyType::kUint16: return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 0;
}

bool ply_integer(PlyType t) { return t != PlyType::kFloat32 && t != PlyType::kFloat64; }

double ply_load(PlyType t, const char* p, std::endian order) {
  switch (t) {
    case PlyType::kInt8:
      return load_ordered<std::int8_t>(p, order);
    case PlyType::kUint8:
      return load_ordered<std::uint8_t>(p, order);
    case PlyType::kInt16:
      return load_ordered<std::int16_t>(p, order);
    case PlyType::kUint16:
      return load_ordered<std::uint16_t>(p, order);
    case PlyType::kInt32:
      return load_ordered<std::int32_t>(p, order);
    case PlyType::kUint32:
      return load_ordered<std::uint32_t>(p, order);
    case PlyType::kFloat32:
      return static_cast<double>(load_ordered<float>(p, order));
    case PlyType::kFloat64:
      return load_ordered<double>(p, order);
  }
  return 0.0;
}

// Integer types up to 32 bits are exact in a double.
long long ply_load_int(PlyType t, const char* p, std::endian order) {
  // The header check keeps float types out of here.
  return ply_integer(t) ? static_cast<long long>(ply_load(t, p, order)) : 0;
}

struct PlyProperty {
  std::string name;
  bool list = false;
  PlyType type = PlyType::kFloat32;        // value type (element type for lists)
  PlyType count_type = PlyType::kUint8;    // lists only
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

// What the body parsers need from the header, resolved once.
struct PlyLayout {
  bool binary = false;
  std::endian byte_order = std::endian::little;  // binary bodies only
  std::size_t data_offset = 0;
  int data_line = 0;  // line number just before the first body line (ASCII)
  std::vector<PlyElement> elements;
  int vertex_element = -1;
  int face_element = -1;
  int xyz[3] = {-1, -1, -1};  // property indices in the vertex element
  int indices = -1;           // property index in the face element
};

PlyLayout read_ply_header(const std::string& path, std::string_view data) {
  const std::string where = path + ": PLY header: ";
  PlyLayout layout;
  Lines lines(data);
  std::string_view line;
  if (!lines.next(line)) fail(where + "the first line must be 'ply'");
  while (!line.empty() && is_space(line.back())) line.remove_suffix(1);
  if (line != "ply") fail(where + "the first line must be 'ply'");
  bool have_format = false;
  bool ended = false;
  while (lines.next(line)) {
    std::string suffix = " (line ";
    suffix += std::to_string(lines.number());
    suffix += ')';
    Tokens t(line);
    std::string_view keyword;
    if (!t.next(keyword)) continue;
    if (keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "end_header") {
      ended = true;
      break;
    }
    std::vector<std::string_view> words;
    std::string_view w;
    while (t.next(w)) words.push_back(w);
    if (keyword == "format") {
      if (words.size() != 2) fail(where + "malformed format line" + suffix);
      if (words[0] == "ascii") {
        layout.binary = false;
      } else if (words[0] == "binary_little_endian" || words[0] == "binary_big_endian") {
        layout.binary = true;
        layout.byte_order =
            words[0] == "binary_big_endian" ? std::endian::big : std::endian::little;
      } else {
        fail(where + "unknown format " + quoted(words[0]) + suffix);
      }
      if (words[1] != "1.0") fail(where + "unsupported format version " + quoted(words[1]) + suffix);
      have_format = true;
    } else if (keyword == "element") {
      long long count = 0;
      if (words.size() != 2 || !parse_int(words[1], count) || count < 0) {
        fail(where + "malformed element line, expected 'element NAME COUNT'" + suffix);
      }
      layout.elements.push_back({std::string(words[0]), static_cast<std::uint64_t>(count), {}});
    } else if (keyword == "property") {
      if (layout.elements.empty()) fail(where + "property before any element" + suffix);
      PlyProperty property;
      if (!words.empty() && words[0] == "list") {
        if (words.size() != 4) fail(where + "malformed list property, expected 'property list COUNT TYPE NAME'" + suffix);
        if (!ply_type(words[1], property.count_type)) fail(where + "unknown property type " + quoted(words[1]) + suffix);
        if (!ply_integer(property.count_type)) fail(where + "list count type must be an integer type" + suffix);
        if (!ply_type(words[2], property.type)) fail(where + "unknown property type " + quoted(words[2]) + suffix);
        property.list = true;
        property.name = std::string(words[3]);
      } else {
        if (words.size() != 2) fail(where + "malformed property line, expected 'property TYPE NAME'" + suffix);
        if (!ply_type(words[0], property.type)) fail(where + "unknown property type " + quoted(words[0]) + suffix);
        property.name = std::string(words[1]);
      }
      layout.elements.back().properties.push_back(std::move(property));
    } else {
      fail(where + "unexpected line " + quoted(line) + suffix);
    }
  }
  if (!ended) fail(where + "missing 'end_header'");
  if (!have_format) fail(where + "missing 'format' line");
  layout.data_offset = lines.offset();
  layout.data_line = lines.number();

  for (std::size_t e = 0; e < layout.elements.size(); ++e) {
    if (layout.elements[e].name == "vertex" && layout.vertex_element < 0) layout.vertex_element = static_cast<int>(e);
    if (layout.elements[e].name == "face" && layout.face_element < 0) layout.face_element = static_cast<int>(e);
  }
  if (layout.vertex_element < 0) fail(where + "no 'vertex' element");
  if (layout.face_element < 0) fail(where + "no 'face' element");
  const PlyElement& vertex = layout.elements[static_cast<std::size_t>(layout.vertex_element)];
  const char* axes[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    for (std::size_t p = 0; p < vertex.properties.size(); ++p) {
      if (vertex.properties[p].name == axes[a]) {
        layout.xyz[a] = static_cast<int>(p);
        break;
      }
    }
    if (layout.xyz[a] < 0) fail(where + "vertex element lacks property '" + axes[a] + "'");
    if (vertex.properties[static_cast<std::size_t>(layout.xyz[a])].list) {
      fail(where + "vertex property '" + axes[a] + "' is a list, expected a scalar");
    }
  }
  const PlyElement& face = layout.elements[static_cast<std::size_t>(layout.face_element)];
  for (std::size_t p = 0; p < face.properties.size(); ++p) {
    if (face.properties[p].name == "vertex_indices" || face.properties[p].name == "vertex_index") {
      layout.indices = static_cast<int>(p);
      break;
    }
  }
  if (layout.indices < 0) fail(where + "face element has no 'vertex_indices' list property");
  const PlyProperty& indices = face.properties[static_cast<std::size_t>(layout.indices)];
  if (!indices.list) fail(where + "face property '" + indices.name + "' is not a list");
  if (!ply_integer(indices.type)) fail(where + "face vertex indices must have an integer type");
  if (vertex.count > static_cast<std::uint64_t>(std::numeric_limits<int>::max())) {
    fail(where + "too many vertices (" + std::to_string(vertex.count) + ")");
  }
  return layout;
}

// Range check shared by both PLY bodies; `where` is "FILE:LINE: " or
// "FILE: PLY face N: ".
void check_ply_index(const std::string& where, long long index, std::uint64_t nv) {
  if (index < 0 || static_cast<std::uint64_t>(index) >= nv) {
    fail(where + "vertex index " + std::to_string(index) + " out of range " +
         range(0, static_cast<long long>(nv) - 1, "the file has no vertices"));
  }
}

SurfaceMesh read_ply_binary(const std::string& path, std::string_view data, const PlyLayout& layout) {
  const std::uint64_t nv = layout.elements[static_cast<std::size_t>(layout.vertex_element)].count;
  std::vector<Vec3> vertices;
  std::vector<Tri> triangles;
  std::vector<int> poly;
  std::size_t pos = layout.data_offset;
  for (std::size_t e = 0; e < layout.elements.size(); ++e) {
    const PlyElement& element = layout.elements[e];
    // Smallest possible record; refuse counts the remaining bytes cannot hold
    // before reserving anything for them.
    std::size_t min_record = 0;
    bool all_scalar = true;
    for (const PlyProperty& p : element.properties) {
      min_record += p.list ? ply_size(p.count_type) : ply_size(p.type);
      all_scalar = all_scalar && !p.list;
    }
    const std::uint64_t remaining = data.size() - pos;
    if (min_record > 0 && element.count > remaining / min_record) {
      fail(path + ": PLY element '" + element.name + "' claims " + std::to_string(element.count) +
           " records (at least " + std::to_string(element.count) + " x " + std::to_string(min_record) +
           " bytes) but only " + std::to_string(remaining) + " bytes of data follow");
    }
    const bool is_vertex = static_cast<int>(e) == layout.vertex_element;
    const bool is_face = static_cast<int>(e) == layout.face_element;
    if (!is_vertex && !is_face && all_scalar) {
      pos += static_cast<std::size_t>(element.count) * min_record;  // fits: checked above
      continue;
    }
    if (is_vertex) vertices.reserve(static_cast<std::size_t>(element.count));
    if (is_face) triangles.reserve(static_cast<std::size_t>(element.count));
    for (std::uint64_t r = 0; r < element.count; ++r) {
      const auto need = [&](std::uint64_t bytes) {
        if (bytes > data.size() - pos) {
          fail(path + ": PLY data ends early in element '" + element.name + "' (record " + std::to_string(r) +
               " of " + std::to_string(element.count) + ")");
        }
      };
      Vec3 p{};
      for (std::size_t k = 0; k < element.properties.size(); ++k) {
        const PlyProperty& property = element.properties[k];
        if (!property.list) {
          const std::size_t size = ply_size(property.type);
          need(size);
          if (is_vertex) {
            for (int a = 0; a < 3; ++a) {
              if (layout.xyz[a] == static_cast<int>(k)) {
                p[static_cast<std::size_t>(a)] =
                    ply_load(property.type, data.data() + pos, layout.byte_order);
              }
            }
          }
          pos += size;
          continue;
        }
        need(ply_size(property.count_type));
        const long long count =
            ply_load_int(property.count_type, data.data() + pos, layout.byte_order);
        pos += ply_size(property.count_type);
        if (count < 0) {
          fail(path + ": PLY element '" + element.name + "' record " + std::to_string(r) + " has a negative list count");
        }
        const std::size_t item = ply_size(property.type);
        need(static_cast<std::uint64_t>(count) * item);  // count < 2^32, item <= 8: no overflow
        if (is_face && layout.indices == static_cast<int>(k)) {
          const std::string where = path + ": PLY face " + std::to_string(r) + ": ";
          if (count < 3) fail(where + "face with " + std::to_string(count) + " vertices (need at least 3)");
          poly.clear();
          for (long long i = 0; i < count; ++i) {
            const long long index =
                ply_load_int(property.type, data.data() + pos, layout.byte_order);
            pos += item;
            check_ply_index(where, index, nv);
            poly.push_back(static_cast<int>(index));
          }
          add_fan(poly, triangles);
        } else {
          pos += static_cast<std::size_t>(count) * item;
        }
      }
      if (is_vertex) {
        if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
          fail(path + ": PLY vertex " + std::to_string(r) + " has a non-finite coordinate");
        }
        vertices.push_back(p);
      }
    }
  }
  if (triangles.empty()) fail(path + ": no triangles");
  return finish_indexed(vertices, std::move(triangles));
}

SurfaceMesh read_ply_ascii(const std::string& path, std::string_view data, const PlyLayout& layout) {
  const std::uint64_t nv = layout.elements[static_cast<std::size_t>(layout.vertex_element)].count;
  std::vector<Vec3> vertices;
  std::vector<Tri> triangles;
  std::vector<int> poly;
  Lines lines(data.substr(layout.data_offset));
  const auto line_no = [&] { return layout.data_line + lines.number(); };
  const auto cap = static_cast<std::uint64_t>((data.size() - layout.data_offset) / 2);
  std::string_view line;
  for (std::size_t e = 0; e < layout.elements.size(); ++e) {
    const PlyElement& element = layout.elements[e];
    const bool is_vertex = static_cast<int>(e) == layout.vertex_element;
    const bool is_face = static_cast<int>(e) == layout.face_element;
    // One record per line; each needs at least 2 bytes, so bigger counts are
    // not reserved for.
    if (is_vertex) vertices.reserve(static_cast<std::size_t>(std::min(element.count, cap)));
    if (is_face) triangles.reserve(static_cast<std::size_t>(std::min(element.count, cap)));
    for (std::uint64_t r = 0; r < element.count; ++r) {
      do {
        if (!lines.next(line)) {
          fail(at(path, line_no()) + "unexpected end of file in element '" + element.name + "' (record " +
               std::to_string(r) + " of " + std::to_string(element.count) + ")");
        }
      } while (is_blank(line));
      if (!is_vertex && !is_face) continue;  // other elements: one line each
      Tokens t(line);
      std::string_view token;
      const auto value = [&]() {
        if (!t.next(token)) fail(at(path, line_no()) + "too few values for a '" + element.name + "' record");
        return token;
      };
      const auto integer = [&]() {
        long long v = 0;
        const std::string_view tok = value();
        if (!parse_int(tok, v)) fail(at(path, line_no()) + "malformed integer " + quoted(tok));
        return v;
      };
      Vec3 p{};
      for (std::size_t k = 0; k < element.properties.size(); ++k) {
        const PlyProperty& property = element.properties[k];
        if (!property.list) {
          const std::string_view tok = value();
          if (is_vertex) {
            for (int a = 0; a < 3; ++a) {
              if (layout.xyz[a] != static_cast<int>(k)) continue;
              double& c = p[static_cast<std::size_t>(a)];
              if (!parse_double(tok, c)) fail(at(path, line_no()) + "malformed number " + quoted(tok));
              if (!std::isfinite(c)) fail(at(path, line_no()) + "non-finite coordinate " + quoted(tok));
            }
          }
          continue;
        }
        const long long count = integer();
        if (count < 0) fail(at(path, line_no()) + "negative list count " + std::to_string(count));
        if (is_face && layout.indices == static_cast<int>(k)) {
          if (count < 3) {
            fail(at(path, line_no()) + "face with " + std::to_string(count) + " vertices (need at least 3)");
          }
          poly.clear();
          for (long long i = 0; i < count; ++i) {
            const long long index = integer();
            check_ply_index(at(path, line_no()), index, nv);
            poly.push_back(static_cast<int>(index));
          }
          add_fan(poly, triangles);
        } else {
          for (long long i = 0; i < count; ++i) value();
        }
      }
      if (t.next(token)) {
        fail(at(path, line_no()) + "too many values for a '" + element.name + "' record (unexpected " +
             quoted(token) + ")");
      }
      if (is_vertex) vertices.push_back(p);
    }
  }
  while (lines.next(line)) {
    if (!is_blank(line)) fail(at(path, line_no()) + "unexpected data after the last PLY element");
  }
  if (triangles.empty()) fail(path + ": no triangles");
  return finish_indexed(vertices, std::move(triangles));
}

SurfaceMesh read_ply(const std::string& path, std::string_view data) {
  const PlyLayout layout = read_ply_header(path, data);
  return layout.binary ? read_ply_binary(path, data, layout) : read_ply_ascii(path, data, layout);
}

// The format named by an extension (".stl", "STL", ...), or false.
enum class Format { kStl, kObj, kOff, kPly };

bool format_of(std::string_view extension, Format& format) {
  std::string ext = lower(extension);
  if (!ext.empty() && ext.front() != '.') ext.insert(ext.begin(), '.');
  if (ext == ".stl") {
    format = Format::kStl;
  } else if (ext == ".obj") {
    format = Format::kObj;
  } else if (ext == ".off") {
    format = Format::kOff;
  } else if (ext == ".ply") {
    format = Format::kPly;
  } else {
    return false;
  }
  return true;
}

SurfaceMesh parse(Format format, const std::string& name, std::string_view data) {
  if (data.empty()) fail(name + ": file is empty");
  SurfaceMesh mesh;
  switch (format) {
    case Format::kStl: mesh = read_stl(name, data); break;
    case Format::kObj:
      mesh = read_obj(name, without_utf8_bom(data));
      break;
    case Format::kOff:
      mesh = read_off(name, without_utf8_bom(data));
      break;
    case Format::kPly:
      mesh = read_ply(name, without_utf8_bom(data));
      break;
  }
  if (mesh.triangles.empty()) fail(name + ": no triangles");
  return mesh;
}

// Runs `body` and turns every way it can fail into a Status naming `name`.
template <class Body>
Result<SurfaceMesh> guarded(const std::string& name, Body&& body) {
  try {
    return body();
  } catch (const ReadFailure& failure) {
    // Messages raised below the file level (the merger) lack the file name.
    if (failure.message.rfind(name, 0) == 0) return Status::BadInput(failure.message);
    return Status::BadInput(name + ": " + failure.message);
  } catch (const std::bad_alloc&) {
    return Status::Internal(name + ": out of memory while reading");
  } catch (const std::exception& e) {
    return Status::Internal(name + ": internal error while reading: " + e.what());
  } catch (...) {
    return Status::Internal(name + ": internal error while reading");
  }
}

}  // namespace

Result<SurfaceMesh> parse_surface(std::string_view bytes, std::string_view extension,
                                  const std::string& name_for_messages) {
  const std::string& name = name_for_messages;
  return guarded(name, [&]() -> Result<SurfaceMesh> {
    Format format{};
    if (!format_of(extension, format)) {
      return Status::BadInput(name + ": unknown surface format '" + std::string(extension) +
                              "' (expected .stl, .obj, .off or .ply)");
    }
    return parse(format, name, bytes);
  });
}

Result<SurfaceMesh> read_surface(const std::string& path) {
  return guarded(path, [&]() -> Result<SurfaceMesh> {
    const std::string ext = lower(std::filesystem::path(path).extension().string());
    Format format{};
    if (ext.empty()) {
      return Status::BadInput(path + ": no file extension to tell the surface format (expected .stl, .obj, .off or .ply)");
    }
    if (!format_of(ext, format)) {
      return Status::BadInput(path + ": unknown surface format '" + ext + "' (expected .stl, .obj, .off or .ply)");
    }
    const FileData file = load_file(path);
    return parse(format, path, file.view());
  });
}

}  // namespace hexsort
