// Self-intersection test of stage 2. The only translation unit that includes CGAL:
// its headers are slow to compile, so they stay out of everything else.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Intersections_3/Segment_3_Triangle_3.h>
#include <CGAL/Intersections_3/Triangle_3_Triangle_3.h>
#include <CGAL/box_intersection_d.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <future>
#include <limits>
#include <optional>
#include <utility>
#include <variant>
#include <vector>

#include "surface.h"

namespace hexsort {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Segment = Kernel::Segment_3;
using Triangle = Kernel::Triangle_3;

// Axis-aligned box of one triangle. The id is the triangle index, so the box
// algorithm's tie-breaking depends only on the input, never on addresses or a
// global counter.
struct TriBox {
  using NT = double;
  using ID = std::size_t;
  double lo[3];
  double hi[3];
  std::size_t index;
  static int dimension() { return 3; }
  double min_coord(int d) const { return lo[d]; }
  double max_coord(int d) const { return hi[d]; }
  std::size_t id() const { return index; }
};

// Exact test of two distinct non-degenerate triangles that may share vertices
// (by index). Sharing is what a manifold mesh does along its edges and around its
// vertices; only contact beyond the shared part counts as an intersection.
bool triangles_intersect(const std::vector<Point>& pts, const Tri& s, const Tri& t) {
  int shared_s[3];  // positions in s of vertices shared with t
  int shared_t[3];  // the matching positions in t
  int shared = 0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (s[i] == t[j]) {
        shared_s[shared] = i;
        shared_t[shared] = j;
        ++shared;
      }
    }
  }
  const auto P = [&](int v) -> const Point& { return pts[static_cast<std::size_t>(v)]; };
  if (shared == 0) {
    return CGAL::do_intersect(Triangle(P(s[0]), P(s[1]), P(s[2])),
                              Triangle(P(t[0]), P(t[1]), P(t[2])));
  }
  if (shared == 1) {
    // Triangles (p,a,b) and (p,c,d) meet beyond p exactly when edge ab meets
    // triangle pcd or edge cd meets triangle pab: walking from p into the common
    // part, one leaves it through the far edge of one of the two triangles.
    const int i = shared_s[0];
    const int j = shared_t[0];
    const Point& a = P(s[(i + 1) % 3]);
    const Point& b = P(s[(i + 2) % 3]);
    const Point& c = P(t[(j + 1) % 3]);
    const Point& d = P(t[(j + 2) % 3]);
    const Point& p = P(s[i]);
    return CGAL::do_intersect(Segment(a, b), Triangle(p, c, d)) ||
           CGAL::do_intersect(Segment(c, d), Triangle(p, a, b));
  }
  if (shared == 2) {
    // Triangles (p,q,r) and (p,q,u) on a common edge pq: when not coplanar their
    // planes meet in line pq and the triangles only in the edge; when coplanar they
    // overlap exactly when r and u lie on the same side of pq.
    const Point& p = P(s[shared_s[0]]);
    const Point& q = P(s[shared_s[1]]);
    const Point& r = P(s[3 - shared_s[0] - shared_s[1]]);
    const Point& u = P(t[3 - shared_t[0] - shared_t[1]]);
    if (!CGAL::coplanar(p, q, r, u)) return false;
    return CGAL::coplanar_orientation(p, q, r, u) != CGAL::NEGATIVE;
  }
  return true;  // same three vertices: the triangles coincide
}

}  // namespace

// Candidate pairs come from CGAL's box intersection (sub-quadratic); each is then
// decided with exact predicates. CGAL's callback order is an implementation detail,
// so the lexicographically smallest intersecting pair is kept, which also lets
// pairs that cannot beat it skip the exact test. Triangles with out-of-range
// indices or (exactly) collinear corners are skipped: validation rejects them
// before it gets here, and CGAL's predicates require proper triangles.
namespace {

// From this many boxes to search among, the search runs on two threads: each
// takes one half of the boxes, split by the x of their centres, and keeps its
// own smallest pair; the smaller of the two is the answer of one search.
constexpr std::size_t kTwoThreadBoxes = 20000;

struct Halves {
  std::vector<TriBox> low, high;
  double low_end = 0;     // the largest x of a box in `low`
  double high_start = 0;  // the smallest x of a box in `high`
};

Halves split_in_halves(const std::vector<TriBox>& boxes) {
  std::vector<double> centres(boxes.size());
  for (std::size_t i = 0; i < boxes.size(); ++i) centres[i] = boxes[i].lo[0] + boxes[i].hi[0];
  std::nth_element(centres.begin(), centres.begin() + centres.size() / 2, centres.end());
  const double middle = centres[centres.size() / 2];
  Halves h;
  h.low_end = -std::numeric_limits<double>::infinity();
  h.high_start = std::numeric_limits<double>::infinity();
  for (const TriBox& box : boxes)
    if (box.lo[0] + box.hi[0] < middle) {
      h.low.push_back(box);
      h.low_end = std::max(h.low_end, box.hi[0]);
    } else {
      h.high.push_back(box);
      h.high_start = std::min(h.high_start, box.lo[0]);
    }
  return h;
}

// The smallest intersecting pair among those one search is handed.
struct Smallest {
  bool found = false;
  std::pair<std::size_t, std::size_t> best{0, 0};
};

Smallest smaller(const Smallest& a, const Smallest& b) {
  return b.found && (!a.found || b.best < a.best) ? b : a;
}

// All pairs when `among` is null, else the pairs with a triangle in it.
bool first_self_intersection(const SurfaceMesh& mesh, const std::vector<int>* among, int* a,
                             int* b) {
  const std::size_t nv = mesh.vertices.size();
  std::vector<Point> pts;
  pts.reserve(nv);
  for (const Vec3& v : mesh.vertices) pts.emplace_back(v[0], v[1], v[2]);

  std::vector<TriBox> boxes;
  boxes.reserve(mesh.triangles.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Tri& tri = mesh.triangles[t];
    bool in_range = true;
    for (int v : tri) in_range = in_range && v >= 0 && static_cast<std::size_t>(v) < nv;
    if (!in_range) continue;
    const Point& p0 = pts[static_cast<std::size_t>(tri[0])];
    const Point& p1 = pts[static_cast<std::size_t>(tri[1])];
    const Point& p2 = pts[static_cast<std::size_t>(tri[2])];
    if (CGAL::collinear(p0, p1, p2)) continue;
    TriBox box{};
    for (int d = 0; d < 3; ++d) {
      box.lo[d] = std::min({p0[d], p1[d], p2[d]});
      box.hi[d] = std::max({p0[d], p1[d], p2[d]});
    }
    box.index = t;
    boxes.push_back(box);
  }

  const auto callback_into = [&](Smallest& out) {
    return [&pts, &mesh, &out](const TriBox& x, const TriBox& y) {
      const std::pair<std::size_t, std::size_t> pair = std::minmax(x.index, y.index);
      if (pair.first == pair.second || (out.found && pair >= out.best)) return;
      if (triangles_intersect(pts, mesh.triangles[pair.first], mesh.triangles[pair.second])) {
        out.best = pair;
        out.found = true;
      }
    };
  };
  Smallest smallest;
  auto callback = callback_into(smallest);
  // Two searches, the second on another thread, each keeping its own smallest pair.
  const auto on_two_threads = [&](auto&& here, auto&& there) {
    Smallest other;
    std::future<void> upper = std::async(std::launch::async, [&] { there(callback_into(other)); });
    here(callback);
    upper.get();
    smallest = smaller(smallest, other);
  };
  const auto traits = CGAL::Box_intersection_d::Box_traits_d<TriBox>();
  constexpr auto kClosed = CGAL::Box_intersection_d::CLOSED;
  // Closed boxes: triangles that merely touch still have touching boxes.
  if (among) {
    std::vector<char> wanted(mesh.triangles.size(), 0);
    for (int t : *among)
      if (t >= 0 && static_cast<std::size_t>(t) < wanted.size()) wanted[t] = 1;
    std::vector<TriBox> some;
    for (const TriBox& box : boxes)
      if (wanted[box.index]) some.push_back(box);
    // Only boxes that meet the box around `some` can meet one of them: an
    // edit's few triangles are then tested against their neighbourhood, not
    // against the whole surface (the pairs, and so the answer, are the same).
    TriBox around{};
    for (int d = 0; d < 3; ++d) {
      around.lo[d] = std::numeric_limits<double>::infinity();
      around.hi[d] = -std::numeric_limits<double>::infinity();
    }
    for (const TriBox& box : some)
      for (int d = 0; d < 3; ++d) {
        around.lo[d] = std::min(around.lo[d], box.lo[d]);
        around.hi[d] = std::max(around.hi[d], box.hi[d]);
      }
    if (some.empty()) return false;
    // The boxes of `some` in a sparse grid of cubes as large as the largest
    // of them: a box meets one of `some` only in a cube both cover (closed
    // boxes, floor being monotone), so each box of the surface is tested
    // against the few of `some` in its cubes. The pairs tested, and so the
    // smallest intersecting one, are those a box intersection would report.
    double cell = 0;
    for (const TriBox& box : some)
      for (int d = 0; d < 3; ++d) cell = std::max(cell, box.hi[d] - box.lo[d]);
    if (!(cell > 0)) cell = 1;
    constexpr double kMaxCell = (1 << 20) - 1;
    const auto cell_of = [&](double x, int d) {
      return static_cast<std::uint64_t>(
          std::clamp(std::floor((x - around.lo[d]) / cell), 0.0, kMaxCell));
    };
    const auto key = [](std::uint64_t i, std::uint64_t j, std::uint64_t k) {
      return (i << 40) | (j << 20) | k;
    };
    const auto for_cells = [&](const TriBox& box, auto&& visit) {
      std::uint64_t lo[3], hi[3];
      for (int d = 0; d < 3; ++d) lo[d] = cell_of(box.lo[d], d), hi[d] = cell_of(box.hi[d], d);
      for (std::uint64_t i = lo[0]; i <= hi[0]; ++i)
        for (std::uint64_t j = lo[1]; j <= hi[1]; ++j)
          for (std::uint64_t k = lo[2]; k <= hi[2]; ++k) visit(key(i, j, k));
    };
    std::vector<std::pair<std::uint64_t, int>> cells;  // (cube, index in `some`), sorted
    for (std::size_t i = 0; i < some.size(); ++i)
      for_cells(some[i], [&](std::uint64_t k) { cells.push_back({k, static_cast<int>(i)}); });
    std::sort(cells.begin(), cells.end());
    const auto meet = [](const TriBox& x, const TriBox& y) {
      for (int d = 0; d < 3; ++d)
        if (x.hi[d] < y.lo[d] || y.hi[d] < x.lo[d]) return false;
      return true;
    };
    std::vector<std::size_t> tested_with(some.size(), std::numeric_limits<std::size_t>::max());
    for (const TriBox& box : boxes) {
      if (!meet(box, around)) continue;
      const auto test = [&](int i) {
        if (tested_with[i] == box.index) return;  // met already in another cube
        tested_with[i] = box.index;
        if (meet(box, some[i])) callback(some[i], box);
      };
      double cubes = 1;
      for (int d = 0; d < 3; ++d)
        cubes *= static_cast<double>(cell_of(box.hi[d], d) - cell_of(box.lo[d], d) + 1);
      if (cubes > static_cast<double>(some.size())) {  // a large triangle: test them all
        for (std::size_t i = 0; i < some.size(); ++i) test(static_cast<int>(i));
        continue;
      }
      for_cells(box, [&](std::uint64_t k) {
        auto it =
            std::lower_bound(cells.begin(), cells.end(), std::pair<std::uint64_t, int>{k, -1});
        for (; it != cells.end() && it->first == k; ++it) test(it->second);
      });
    }
  } else if (boxes.size() < kTwoThreadBoxes) {
    CGAL::box_self_intersection_d(boxes.begin(), boxes.end(), callback, traits, 10, kClosed);
  } else {
    // Each half on its own thread, the second also against the boxes of the
    // first that reach into it: every pair is in one of the three searches.
    Halves halves = split_in_halves(boxes);
    std::vector<TriBox> reaching;
    for (const TriBox& box : halves.low)
      if (box.hi[0] >= halves.high_start) reaching.push_back(box);
    on_two_threads(
        [&](auto visit) {
          CGAL::box_self_intersection_d(halves.low.begin(), halves.low.end(), visit, traits, 10,
                                        kClosed);
        },
        [&](auto visit) {
          CGAL::box_self_intersection_d(halves.high.begin(), halves.high.end(), visit, traits, 10,
                                        kClosed);
          CGAL::box_intersection_d(reaching.begin(), reaching.end(), halves.high.begin(),
                                   halves.high.end(), visit, traits, 10, kClosed);
        });
  }
  if (smallest.found) {
    if (a) *a = static_cast<int>(smallest.best.first);
    if (b) *b = static_cast<int>(smallest.best.second);
  }
  return smallest.found;
}

}  // namespace

namespace {

// The mean of a construction's points: inside a convex intersection (point,
// segment, triangle or polygon), so inside both triangles that made it.
struct MeanPoint {
  using result_type = Vec3;  // for boost::apply_visitor
  Vec3 operator()(const Point& p) const { return {p.x(), p.y(), p.z()}; }
  Vec3 operator()(const Segment& s) const { return mean({s.source(), s.target()}); }
  Vec3 operator()(const Triangle& t) const { return mean({t.vertex(0), t.vertex(1), t.vertex(2)}); }
  Vec3 operator()(const std::vector<Point>& polygon) const { return mean(polygon); }
  static Vec3 mean(const std::vector<Point>& points) {
    Vec3 sum{0, 0, 0};
    for (const Point& p : points) sum = {sum[0] + p.x(), sum[1] + p.y(), sum[2] + p.z()};
    const double n = points.empty() ? 1.0 : static_cast<double>(points.size());
    return {sum[0] / n, sum[1] / n, sum[2] / n};
  }
};

template <class A, class B>
std::optional<Vec3> common_point(const A& a, const B& b) {
  const auto result = CGAL::intersection(a, b);
  if (!result) return std::nullopt;
  // CGAL 5 answers with a boost::variant, CGAL 6 with a std::variant.
  if constexpr (requires { std::visit(MeanPoint{}, *result); }) {
    return std::visit(MeanPoint{}, *result);
  } else {
    return boost::apply_visitor(MeanPoint{}, *result);
  }
}

}  // namespace

Vec3 self_intersection_point(const SurfaceMesh& mesh, int a, int b) {
  const auto P = [&](int v) {
    const Vec3& p = mesh.vertices[static_cast<std::size_t>(v)];
    return Point(p[0], p[1], p[2]);
  };
  const Tri& s = mesh.triangles[static_cast<std::size_t>(a)];
  const Tri& t = mesh.triangles[static_cast<std::size_t>(b)];
  const Triangle ts(P(s[0]), P(s[1]), P(s[2]));
  const Triangle tt(P(t[0]), P(t[1]), P(t[2]));
  // Crossing triangles meet in a segment, coplanar ones in a polygon; either's
  // mean lies in both, and beyond what they share: that is more than what they
  // share, and convex.
  if (auto p = common_point(ts, tt)) return *p;
  return MeanPoint::mean({ts.vertex(0), ts.vertex(1), ts.vertex(2)});
}

bool find_self_intersection(const SurfaceMesh& mesh, int* a, int* b) {
  return first_self_intersection(mesh, nullptr, a, b);
}

bool find_self_intersection(const SurfaceMesh& mesh, const std::vector<int>& among, int* a,
                            int* b) {
  return first_self_intersection(mesh, &among, a, b);
}

// Bipartite box intersection of the points (as empty closed boxes) with the
// boxes; ids tell the two sides apart (points first), so the answer does not
// depend on which side CGAL hands the callback first.
std::vector<std::pair<int, int>> points_in_boxes(const std::vector<Vec3>& points,
                                                 const std::vector<std::pair<Vec3, Vec3>>& boxes) {
  std::vector<TriBox> a, b;
  a.reserve(points.size());
  b.reserve(boxes.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    TriBox box{};
    for (int d = 0; d < 3; ++d) box.lo[d] = box.hi[d] = points[i][static_cast<std::size_t>(d)];
    box.index = i;
    a.push_back(box);
  }
  for (std::size_t j = 0; j < boxes.size(); ++j) {
    TriBox box{};
    for (int d = 0; d < 3; ++d) {
      box.lo[d] = boxes[j].first[static_cast<std::size_t>(d)];
      box.hi[d] = boxes[j].second[static_cast<std::size_t>(d)];
    }
    box.index = points.size() + j;
    b.push_back(box);
  }
  std::vector<std::pair<int, int>> pairs;
  const std::size_t n = points.size();
  auto callback = [&](const TriBox& x, const TriBox& y) {
    const TriBox& point = x.index < n ? x : y;
    const TriBox& box = x.index < n ? y : x;
    pairs.emplace_back(static_cast<int>(point.index), static_cast<int>(box.index - n));
  };
  CGAL::box_intersection_d(a.begin(), a.end(), b.begin(), b.end(), callback,
                           CGAL::Box_intersection_d::Box_traits_d<TriBox>(), 10,
                           CGAL::Box_intersection_d::CLOSED, CGAL::Box_intersection_d::BIPARTITE);
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

}  // namespace hexsort
