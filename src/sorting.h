// Stage 5: the sorting of the Delaunay tets (paper §3, steps 4.2.3–4.2.13).
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "geometry.h"
#include "types.h"

namespace hexsort {

// Tet labels: 10 × internal edges + internal faces, and 144 for the 44-tets
// whose two exposed edges share a vertex (saddle points, paper §5.6).
inline constexpr int kLabel64 = 64, kLabel54 = 54, kLabel44 = 44, kLabel144 = 144, kLabel34 = 34,
                     kLabel33 = 33, kLabel23 = 23, kLabel12 = 12, kLabel01 = 1;

// The label of a tet (step 4.2.3) from its face neighbours (-1 across a
// surface face) and which of its edges are surface edges: bit e of
// `exposed_edges` for edge kTetEdges[e]. An edge is internal unless it is
// exposed, a face unless it is a surface face.
int tet_label_of(unsigned exposed_edges, const Tet& neighbours);

// The same, asking `exposed(a, b)` (true for a surface edge) of each edge.
template <class Exposed>
int tet_label(const Tet& tet, const Tet& neighbours, Exposed&& exposed) {
  unsigned mask = 0;
  for (int e = 0; e < 6; ++e)
    if (exposed(tet[kTetEdges[e][0]], tet[kTetEdges[e][1]])) mask |= 1u << e;
  return tet_label_of(mask, neighbours);
}

// "64", "01", "144": how labels are written in reports.
std::string label_name(int label);

enum class PrismKind { kRegular, kLoop, kDegenerate, kKnife, kIrregular };
const char* prism_kind_name(PrismKind kind);

// A face-connected stack of 54-tets and the 34-tets that end it.
struct PrimaryPrism {
  PrismKind kind = PrismKind::kIrregular;
  std::vector<int> tets;            // in stack order when `chain`
  bool chain = false;               // the stack was walked end to end as one chain
  std::vector<Tri> cross_sections;  // walked faces, one vertex per rail (slot order); ends included
  std::vector<int> rails;           // ids into Sorting::rails
  std::vector<int> end_tets;        // the 64- or 144-tets (or others) the stack opens onto
  int tets_34 = 0;                  // 34-tets in the stack
};

// A chain of exposed edges of one prism lying on one side of it.
struct Rail {
  int prism = -1;
  std::vector<int> vertices;  // surface vertices in order; a closed rail does not repeat its first
  bool closed = false;
};

enum class PatchKind { kExtrusion, kEdge, kCaptive };
const char* patch_kind_name(PatchKind kind);

// A connected set of surface triangles bounded by rails.
struct Patch {
  PatchKind kind = PatchKind::kCaptive;
  std::vector<int> triangles;
  std::vector<int> rails;   // rails on its boundary
  std::vector<int> prisms;  // prisms owning those rails
  int partner = -1;         // the other patch of its extrusion pair
  int pair = -1;            // index into Sorting::extrusion_pairs
  int secondary = -1;       // index into Sorting::secondary_prisms for edge patches
  // An edge patch between a rail each of two prisms that share a third rail
  // (the wedge at a fin root between the prisms beside and under it).
  bool between_bonded_prisms = false;
};

// Two patches carved out by the same loop of prisms, joined by 33/44-tets.
struct ExtrusionPair {
  int source = -1, target = -1;  // patch ids, source < target
  int connecting_tets = 0;       // 33/44-tets with a face/vertex or edges on each side
};

// An edge patch and the side walls of the primary prisms with two rails on it.
struct SecondaryPrism {
  int edge_patch = -1;
  std::vector<int> prisms;
};

// Primary prisms sharing two rails, which act as one (paper §5.5).
struct Duct {
  std::vector<int> prisms;
};

enum class BlockKind { kTet64, kPrimaryPrism, kExtrusion, kSecondaryPrism };

struct Sorting {
  std::vector<int> labels;       // per tet
  std::map<int, int> histogram;  // label → count
  std::vector<int> tet_prism;    // per tet: its primary prism or -1
  std::vector<PrimaryPrism> primary_prisms;
  std::vector<Rail> rails;
  std::vector<int> triangle_patch;  // per surface triangle
  std::vector<Patch> patches;
  std::vector<ExtrusionPair> extrusion_pairs;
  std::vector<SecondaryPrism> secondary_prisms;
  std::vector<Duct> ducts;
  int cables = 0;  // pairs of rails of different prisms sharing all edges
  // Components of 54/34-tets joined through any face, side walls included:
  // stacks that touch side by side count once here (DESIGN.md §3's figure).
  int prism_face_components = 0;
  // Components of 34-tets alone, without a 54-tet: no stack, so no prism
  // (SortingOptions::drop_lone_34_tets); their tets join the blocks around them.
  int lone_34_components = 0;
  // Captive patches split into the two sides of a sheet (SortingOptions::split_sheets),
  // and partners of captive patches carved out of the patch they face
  // (SortingOptions::carve_partners).
  int sheet_splits = 0;
  int carved_partners = 0;
  // Per edge patch cut by SortingOptions::carve_edge_sheets: the patches it
  // became (its own id first, then the pair and any other pieces).
  std::vector<std::vector<int>> carved_edge_sheets;
  // Blocks of paper §4: every tet is in one block (or -1 where the sorting is unclear).
  std::vector<int> tet_block;
  std::vector<BlockKind> block_kinds;
  // Degeneracies of paper §6 that are present: name → count (zeros included).
  std::map<std::string, int> degeneracies;
};

struct SortingOptions {
  double flat_angle_degrees = 30.0;  // surface faces of a 12/01-tet closer than this are "flat"
  // Two patches pair only when the smaller has at least this share of the
  // larger's area: the two sides of an extrudable sub-volume are of a size
  // (generated parts: 0.24 and up). Without it, a rim whose prisms broke
  // merged the wrench into one patch "paired" with one triangle.
  double min_pair_area_ratio = 0.1;
  // Two patches pair only when neither mostly faces itself
  // (min_sheet_self_facing of its 33-tets have their apex inside it): such a
  // patch is two sides of a sheet already, as a cup's walls joined across a
  // rim that grew no prism, and is split as one (split_sheets) instead of
  // paired with a third patch (the cup's inner bottom).
  bool refuse_self_facing_sides = true;
  // A patch with no rail pairs with another such (the two walls of a closed
  // vessel) only when no edge inside it turns by more than this: a rail-less
  // patch with a crease (a coarse box whose edges grew no prism) is a sorting
  // the repair or a finer size should mend, not a wall.
  double smooth_wall_degrees = 30.0;
  // Components of 34-tets alone are not prisms (Sorting::lone_34_components);
  // false counts them as prisms of one or two tets, as DESIGN.md §3 did.
  bool drop_lone_34_tets = true;
  // An unpaired patch between two bonded prisms is their edge patch only when
  // it is a strip: at most this many triangles per edge of its outline (the
  // corpus's strips have 0.3–5.9; wrench's whole surface, one patch around 3
  // rail edges, had 8,800).
  double max_strip_triangles_per_edge = 16;
  // A captive patch whose 33-tets mostly (this share of them) have their apex
  // inside it faces itself: it is the two sides of a thin sheet whose rounded
  // rim grew no prism. It is split in two along the rim and the halves paired,
  // when at least `min_sheet_agreement` of the facing (by weight) runs across
  // the split and the halves are of a size (min_pair_area_ratio).
  bool split_sheets = true;
  // The sheet split takes an edge patch too when the split gives the two
  // sides of a thin sheet: of a size (min_edge_sheet_area_ratio), facing each
  // other squarely (the facing's mean angle between their normals at least
  // min_edge_sheet_facing_degrees: across a convex edge that grew no prism
  // it is 95–113°; between a cup's walls 180°, drafted by 37° 145°, and
  // on rocker mirrored 140°), across a gap of at most
  // max_edge_sheet_thickness of the square root of its area on average (a boss's side wall faces
  // itself across its diameter), and with a rail of some prism on each side. A cup whose rim is one
  // triangle wide has its walls' two sides in one patch, which carries two rails of each of the
  // rim's knife prisms. The repair loop judges its rounds without it (so its path is as before);
  // the sorting handed on has it.
  bool split_edge_sheets = true;
  // The sides of an edge sheet may be in pieces (the cup's inner walls when
  // its rim, one triangle wide, is all the outer side's): pieces of at least
  // a quarter of their side's largest stay on their side, smaller ones go
  // to the side around them and out of the agreement (a bit of another
  // sheet in the patch). Off: each side connected, as for captive patches.
  bool edge_sheet_sides_in_pieces = true;
  // An edge patch whose split agrees with the facing (min_sheet_agreement)
  // but has one side under min_edge_sheet_area_ratio of the other holds a
  // sheet and more: the small side and the part of the large side it faces
  // are cut out and paired when they pass the edge sheet's tests, the rest
  // left an edge patch (or pieces of one, each with two rails of a prism).
  bool carve_edge_sheets = true;
  double min_edge_sheet_area_ratio = 0.5;
  double min_edge_sheet_facing_degrees = 135;
  double max_edge_sheet_thickness = 0.1;
  double min_sheet_self_facing = 0.5;
  double min_sheet_agreement = 0.8;
  // A captive patch whose 33-tets mostly (min_sheet_self_facing) reach into
  // one other edge or captive patch faces its partner there, which the rails
  // failed to cut out: it is carved out and paired, when it is of a size and
  // takes in min_sheet_agreement of the captive patch's 33-tets.
  bool carve_partners = true;
  // Two freer readings of the facing, off by default (second_look_options):
  // a captive patch's 33-tet whose apex lies on a rail, which faces no one
  // patch by its apex, counts for the patch of the triangle around the apex
  // it faces most squarely (when fewer than a quarter of the captive patch's
  // triangles have their apex inside a patch: else those say enough); and a
  // partner may be carved out of an extrusion patch, or out of a side of a
  // sheet just split, too, whose pair keeps the rest (a keyed shaft's end
  // faces face the keyway's ends inside a side of the shaft's split).
  bool facing_through_rail_apexes = false;
  bool carve_from_extrusion_patches = false;
  // A captive patch of fewer triangles gets no partner carved out: set where
  // the sorting judges single edits (RepairOptions::second_look_facing), for
  // which such a patch is a tie to mend (a torus's patch of 2 triangles, the
  // few-triangle patches on rocker's blends), not a missing partner (a keyed
  // shaft's end faces, which no edit mends, hold 17–20 triangles).
  std::size_t min_carved_captive_triangles = 0;
  // Meshes of this many tets or more are labelled on two threads (the labels
  // are the largest step, and a sorting runs some seventy times in a
  // repair); 0: always one. The sorting is the same either way.
  std::size_t two_thread_labels_from = 20000;
  // Each tet's block (Sorting::tet_block, block_kinds) and the count of tets
  // in none (degeneracies' unassigned_tets). The repair loop's sortings go
  // without them: nothing there reads them, and the sorting it hands on is
  // made again with them.
  bool tet_blocks = true;
};

// `options` with both freer readings of the facing on. The repair loop sorts
// its result so once more when captive patches are left: on rocker placed
// otherwise, the loop's own sorting leaves them where the rails stop short of
// a vertex, or where the partner lies in an extrusion patch
// (RepairOptions::second_look_facing).
SortingOptions second_look_options(SortingOptions options);

// The edges (a < b) of a rail in rail order; a closed rail's last vertex joins
// its first. A rail that folds back lists its edge twice.
std::vector<std::pair<int, int>> rail_edges(const Rail& rail);

// For every pair of rails of different prisms (lower id first), the edges
// (a < b) they share, once per pair of passes (a folded rail counts twice).
std::map<std::pair<int, int>, std::vector<std::pair<int, int>>> shared_rail_edges(
    const std::vector<Rail>& rails);

// Two rails sharing `shared` edges are fused over a short stretch when it
// covers less than half of the shorter one; a longer stretch makes their
// prisms run together (a duct, or bonded along one rail).
bool fused_stretch(int shared, const Rail& a, const Rail& b);

// Per vertex (`num_vertices` of them): 1 on a 64-, 34- or 144-tet, where
// prisms end and rails may meet.
std::vector<char> prism_end_vertices(const TetMesh& tets, const std::vector<int>& labels,
                                     std::size_t num_vertices);

// Per vertex of `surface`: the patch all its triangles are in, -2 when they
// are in several (a vertex on a rail), -1 when it has none.
std::vector<int> vertex_patches(const SurfaceMesh& surface, const Sorting& sorting);

// How much of the surface the sorting partitions usefully, by area: the
// largest patch's share (near 1 when the rails have broken and no longer
// partition the surface, whatever the degeneracy counts say) and the share in
// extrusion pairs (what the hex mesh can extrude). `surface` is the sorted
// surface in any frame; the part's own gives the true areas.
struct PatchAreaShares {
  double largest = 0;
  double paired = 0;
  // The largest share with each edge patch that carve_edge_sheets cut taken
  // whole: what the rails and the plain splits found (the pipeline's test of
  // a poor structure, so that the carving does not change which attempts run).
  double largest_uncarved = 0;
};
PatchAreaShares patch_area_shares(const SurfaceMesh& surface, const Sorting& sorting);

// What the sorting reads off the surface alone: its edges (one slot each),
// each triangle side's slot, each slot's two triangles, the triangles' areas
// and unit normals, and each vertex's triangles. Built once where one surface is sorted with
// many tet meshes (the passes of the tet flips); `num_vertices` is the tet
// mesh's (vertices past the surface's have no edge).
struct SurfaceTopology {
  // `two_threads`: a large surface's per-triangle and per-vertex parts on a
  // second thread (for a caller that waits for it; the result is the same).
  SurfaceTopology(const SurfaceMesh& surface, std::size_t num_vertices, bool two_threads = false);
  SurfaceEdgeIndex edges;
  std::vector<int> triangle_edge_slot;         // per triangle side (3 f + k)
  std::vector<int> triangle_across;            // per triangle side: the triangle there, or -1
  std::vector<std::array<int, 2>> edge_faces;  // per edge slot: its triangles
  std::vector<double> triangle_area;           // per triangle
  std::vector<Vec3> triangle_normal;           // per triangle, unit (zero if degenerate)
  FlatGraph vertex_triangles;                  // per vertex, in triangle order
};

// Where each tet meets the surface, as its label is counted: the surface
// edge slots of its six edges (kTetEdges order, -1 for an inner edge) and the
// surface triangles of its four faces (face i opposite vertex i, -1 for an
// inner face). A sorting finds them; a caller that changes few tets between
// sortings of one surface (the tet flips) hands back those of the others.
struct TetSurfaceSlots {
  std::vector<std::array<int, 6>> edges;
  std::vector<std::array<int, 4>> faces;
  std::vector<char> known;  // per tet: edges and faces hold its slots
};

// Sorts the tets of `tets`, a constrained Delaunay tetrahedralization of
// `surface` without boundary Steiner points (so its surface faces are exactly
// the surface triangles). Purely combinatorial but for the flatness test.
Sorting sort_tets(const TetMesh& tets, const SurfaceMesh& surface,
                  const SortingOptions& options = {});

// The same with the surface's topology built before, for `surface` and a tet
// mesh of as many vertices as `tets`: the same sorting.
Sorting sort_tets(const TetMesh& tets, const SurfaceMesh& surface, const SurfaceTopology& topology,
                  const SortingOptions& options = {});

// The same, reading the slots of the tets that `slots.known` marks (for
// `topology`; slots that do not fit `tets` in size count as none) and
// finding the others: the same sorting. On return `slots` holds every tet's.
Sorting sort_tets(const TetMesh& tets, const SurfaceMesh& surface, const SurfaceTopology& topology,
                  const SortingOptions& options, TetSurfaceSlots& slots);

}  // namespace hexsort
