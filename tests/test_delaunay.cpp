// Stage 3 and 4 tests: Φ, and the constrained Delaunay tetrahedralization in its child process.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "affine.h"
#include "delaunay.h"
#include "geometry.h"
#include "shapes.h"

namespace hexsort {
namespace {

double tet_volume(const TetMesh& m, const Tet& t) {
  return orient3d(m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]], m.vertices[t[3]]) / 6.0;
}

SurfaceMesh reversed(SurfaceMesh m) {
  for (Tri& t : m.triangles) std::swap(t[1], t[2]);
  return m;
}

using testing::merged;
using testing::shifted;

TEST(Affine, ForwardInverseAboutBoxCentre) {
  SurfaceMesh s = testing::box_surface(10, 20, 30, 5);
  AffineMap phi = symmetry_breaking_map(s);
  EXPECT_EQ(phi.centre, (Vec3{5, 10, 15}));
  EXPECT_EQ(phi.scale, (Vec3{1.1, 1.2, 1.3}));
  Vec3 p{1, 2, 3};
  Vec3 q = phi.forward(p);
  EXPECT_NEAR(q[0], 5 + 1.1 * (1 - 5), 1e-12);
  Vec3 r = phi.inverse(q);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(r[k], p[k], 1e-12);
  EXPECT_TRUE(symmetry_breaking_map(s, false).identity());
  EXPECT_EQ(apply_forward(symmetry_breaking_map(s, false), s).vertices, s.vertices);
}

// The retries' stretches: the paper's factors in every order, each once in
// six attempts (shifted along the axes first, then reversed), round again
// after; none when Φ is off.
TEST(Affine, RetriesTryEveryOrderOfTheFactors) {
  const SurfaceMesh s = testing::box_surface(10, 20, 30, 5);
  EXPECT_EQ(symmetry_breaking_map(s, true, 0).scale, (Vec3{1.1, 1.2, 1.3}));
  EXPECT_EQ(symmetry_breaking_map(s, true, 1).scale, (Vec3{1.3, 1.1, 1.2}));
  EXPECT_EQ(symmetry_breaking_map(s, true, 2).scale, (Vec3{1.2, 1.3, 1.1}));
  EXPECT_EQ(symmetry_breaking_map(s, true, 3).scale, (Vec3{1.3, 1.2, 1.1}));
  std::set<std::vector<double>> orders;
  for (int attempt = 0; attempt < 6; ++attempt) {
    const Vec3 scale = symmetry_breaking_map(s, true, attempt).scale;
    std::vector<double> sorted(scale.begin(), scale.end());
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(sorted, (std::vector<double>{1.1, 1.2, 1.3})) << attempt;
    orders.insert(std::vector<double>(scale.begin(), scale.end()));
  }
  EXPECT_EQ(orders.size(), 6u);
  EXPECT_EQ(symmetry_breaking_map(s, true, 6).scale, (Vec3{1.1, 1.2, 1.3}));
  EXPECT_EQ(symmetry_breaking_map(s, true, 2).centre, (Vec3{5, 10, 15}));
  for (int attempt = 0; attempt < 6; ++attempt)
    EXPECT_TRUE(symmetry_breaking_map(s, false, attempt).identity()) << attempt;
}

TEST(Delaunay, BoxTetsFillTheVolume) {
  SurfaceMesh s = testing::box_surface(10, 8, 6, 2.0);
  auto r = constrained_delaunay(s);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const TetMesh& m = *r;
  EXPECT_EQ(m.steiner_points(), 0);
  EXPECT_EQ(m.input_vertices, static_cast<int>(s.vertices.size()));
  double volume = 0;
  for (const Tet& t : m.tets) {
    double v = tet_volume(m, t);
    EXPECT_GT(v, 0);
    volume += v;
  }
  EXPECT_NEAR(volume, 10 * 8 * 6, 1e-9);
}

TEST(Delaunay, NeighboursAreSymmetricAndSurfaceFacesAreTheTriangles) {
  SurfaceMesh s = testing::box_surface(10, 8, 6, 2.0);
  auto r = constrained_delaunay(s);
  ASSERT_TRUE(r.ok());
  const TetMesh& m = *r;
  std::set<FaceKey> input;
  for (const Tri& t : s.triangles) input.insert(face_key(t));
  std::set<FaceKey> boundary;
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    for (int i = 0; i < 4; ++i) {
      int n = m.neighbours[t][i];
      FaceKey f = face_key(tet_face(m.tets[t], i));
      if (n < 0) {
        boundary.insert(f);
        continue;
      }
      int back = -1;
      for (int j = 0; j < 4; ++j)
        if (m.neighbours[n][j] == static_cast<int>(t)) back = j;
      ASSERT_GE(back, 0);
      EXPECT_EQ(face_key(tet_face(m.tets[n], back)), f);
    }
  EXPECT_EQ(boundary, input);
}

TEST(Delaunay, CavityTetsAreRemoved) {
  SurfaceMesh outer = testing::box_surface(20, 20, 20, 4.0);
  SurfaceMesh inner = reversed(shifted(testing::box_surface(6, 6, 6, 2.0), {7, 7, 7}));
  auto r = constrained_delaunay(merged(outer, inner));
  ASSERT_TRUE(r.ok()) << r.status().message();
  double volume = 0;
  for (const Tet& t : r->tets) volume += tet_volume(*r, t);
  EXPECT_NEAR(volume, 20 * 20 * 20 - 6 * 6 * 6, 1e-9);
}

TEST(Delaunay, HugePagesChangeNothingButTime) {
  SurfaceMesh s = testing::tube_surface(15, 25, 60, 2.0);
  DelaunayOptions plain;
  plain.huge_pages = false;
  auto a = constrained_delaunay(s);
  auto b = constrained_delaunay(s, plain);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->tets, b->tets);
  EXPECT_EQ(a->neighbours, b->neighbours);
  EXPECT_EQ(a->vertices, b->vertices);
}

// Internal faces whose opposite vertex lies inside the other tet's
// circumsphere by more than `slack` of its radius (not locally Delaunay).
int non_delaunay_faces(const TetMesh& m, double slack) {
  int n = 0;
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    for (int i = 0; i < 4; ++i) {
      const int u = m.neighbours[t][i];
      if (u < static_cast<int>(t)) continue;  // each face once; none on the surface
      int far = -1;
      for (int v : m.tets[u])
        if (std::find(m.tets[t].begin(), m.tets[t].end(), v) == m.tets[t].end()) far = v;
      const Tet& q = m.tets[t];
      Vec3 centre;
      double radius;
      if (!circumsphere(m.vertices[q[0]], m.vertices[q[1]], m.vertices[q[2]], m.vertices[q[3]],
                        centre, radius))
        continue;
      const Vec3 to_far = sub(m.vertices[far], centre);
      n += std::sqrt(dot(to_far, to_far)) < (1 - slack) * radius;
    }
  return n;
}

// TetGen's own optimization (the default) flips tets towards larger dihedral
// angles after the constrained tetrahedralization: without it, fewer internal
// faces are not locally Delaunay.
TEST(Delaunay, WithoutTetGensOptimizationFewerFacesAreNotDelaunay) {
  const SurfaceMesh part = testing::tube_surface(15, 25, 60, 1.5, 1, 0.2);
  const SurfaceMesh s = apply_forward(symmetry_breaking_map(part), part);
  DelaunayOptions exact;
  exact.tetgen_optimization = false;
  EXPECT_EQ(tetgen_switches(exact), "pYQnO0");
  EXPECT_EQ(tetgen_switches({}), "pYQn");
  auto optimized = constrained_delaunay(s);
  auto delaunay = constrained_delaunay(s, exact);
  ASSERT_TRUE(optimized.ok() && delaunay.ok());
  ASSERT_EQ(delaunay->steiner_points(), 0);
  // 70 against 83 here, of 28,181 tets: keeping every surface triangle with no
  // Steiner point, the mesh cannot always be Delaunay.
  EXPECT_LT(non_delaunay_faces(*delaunay, 1e-9), non_delaunay_faces(*optimized, 1e-9));
  EXPECT_NE(delaunay->tets, optimized->tets);
  // Both fill the same volume with the surface's own triangles.
  double v_optimized = 0, v_delaunay = 0;
  for (const Tet& t : optimized->tets) v_optimized += tet_volume(*optimized, t);
  for (const Tet& t : delaunay->tets) v_delaunay += tet_volume(*delaunay, t);
  EXPECT_NEAR(v_optimized, v_delaunay, 1e-9 * v_delaunay);
}

TEST(Delaunay, TwoShellsAreBothMeshed) {
  SurfaceMesh a = testing::box_surface(4, 4, 4, 2.0);
  SurfaceMesh b = shifted(testing::box_surface(4, 4, 4, 2.0), {10, 0, 0});
  auto r = constrained_delaunay(merged(a, b));
  ASSERT_TRUE(r.ok()) << r.status().message();
  double volume = 0;
  for (const Tet& t : r->tets) volume += tet_volume(*r, t);
  EXPECT_NEAR(volume, 128, 1e-9);
}

TEST(Delaunay, TimeOutIsAnErrorNotAHang) {
  DelaunayOptions o;
  o.time_limit_seconds = 1e-3;
  auto r = constrained_delaunay(testing::tube_surface(15, 25, 60, 1.0), o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kBadInput);
  EXPECT_NE(r.status().message().find("timed out"), std::string::npos) << r.status().message();
}

// The children are forked by a spawning process, so that the analysis does
// not fork (and pay a fault per page it writes afterwards). Runs go on when
// it is killed: the next run forks its child itself, the one after starts a
// new spawner.
TEST(Delaunay, SpawnerServesRunsAndSurvivesItsLoss) {
  const SurfaceMesh box = testing::box_surface(4, 4, 4, 2.0);
  ASSERT_TRUE(prefork_tetgen());
  const int spawner = tetgen_spawner_pid();
  ASSERT_GT(spawner, 0);
  EXPECT_NE(spawner, ::getpid());
  auto first = constrained_delaunay(box);
  ASSERT_TRUE(first.ok()) << first.status().message();
  EXPECT_EQ(tetgen_spawner_pid(), spawner);  // one spawner for every run
  EXPECT_GT(tetgen_peak_rss_bytes(), 0u);
  ASSERT_EQ(::kill(spawner, SIGKILL), 0);
  ::usleep(20000);
  auto second = constrained_delaunay(box);
  ASSERT_TRUE(second.ok()) << second.status().message();
  EXPECT_EQ(second->tets, first->tets);
  auto third = constrained_delaunay(box);
  ASSERT_TRUE(third.ok()) << third.status().message();
  EXPECT_EQ(third->tets, first->tets);
  const int restarted = tetgen_spawner_pid();
  EXPECT_GT(restarted, 0);
  EXPECT_NE(restarted, spawner);
}

// A forked copy of the process starts a spawner of its own and leaves the
// original's alone.
TEST(Delaunay, ForkedProcessUsesItsOwnSpawner) {
  const SurfaceMesh box = testing::box_surface(4, 4, 4, 2.0);
  ASSERT_TRUE(prefork_tetgen());
  const int spawner = tetgen_spawner_pid();
  ASSERT_GT(spawner, 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const bool own = tetgen_spawner_pid() == -1;
    auto r = constrained_delaunay(box);
    _exit(own && r.ok() && tetgen_spawner_pid() > 0 && tetgen_spawner_pid() != spawner ? 0 : 1);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  auto r = constrained_delaunay(box);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(tetgen_spawner_pid(), spawner);
}

// TetGen prints its errors and failed asserts itself; in its child they go
// nowhere, not onto the output the user reads the summary from. Here without
// its quiet switch, in a forked copy (with a spawner of its own) whose
// outputs are a pipe, unbuffered.
TEST(Delaunay, TetGenSaysNothingOnTheOutputs) {
  const SurfaceMesh box = testing::box_surface(4, 4, 4, 2.0);
  int out[2];
  ASSERT_EQ(::pipe(out), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::dup2(out[1], STDOUT_FILENO);
    ::dup2(out[1], STDERR_FILENO);
    ::close(out[0]);
    ::close(out[1]);
    std::setvbuf(stdout, nullptr, _IONBF, 0);  // as on a terminal, at once
    DelaunayOptions loud;
    loud.switches = "pYn";
    auto r = constrained_delaunay(box, loud);
    _exit(r.ok() ? 0 : 1);
  }
  ::close(out[1]);
  std::string said;
  char buffer[4096];
  for (ssize_t n; (n = ::read(out[0], buffer, sizeof buffer)) > 0;) said.append(buffer, n);
  ::close(out[0]);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_EQ(said, "");
}

TEST(Delaunay, SelfIntersectingInputFailsCleanly) {
  // Two overlapping boxes in one surface: TetGen reports the intersection (or
  // aborts); either way the caller gets a Status and keeps running.
  SurfaceMesh a = testing::box_surface(4, 4, 4, 2.0);
  SurfaceMesh b = shifted(testing::box_surface(4, 4, 4, 2.0), {2.1, 2.2, 2.3});
  auto r = constrained_delaunay(merged(a, b));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().code(), ErrorCode::kOk);
  EXPECT_FALSE(r.status().message().empty());
}

TEST(Delaunay, EmptySurfaceIsBadInput) {
  auto r = constrained_delaunay(SurfaceMesh{});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kBadInput);
}

}  // namespace
}  // namespace hexsort
