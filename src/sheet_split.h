// The two sides of a thin sheet whose rim has no prism (an extension of paper
// §6.5): a captive patch that faces itself through its 33-tets is the top and
// the bottom of one sheet run together over a rounded rim.
#pragma once

#include <utility>
#include <vector>

#include "geometry.h"

namespace hexsort {

struct TwoSidedSplitOptions {
  double neighbour_weight = 0.5;  // cost of two neighbours on different sides
  int max_sweeps = 50;            // local-improvement sweeps (each stops early when stable)
  int spectral_iterations = 100;  // inverse iterations on the signed Laplacian (0: none)
  // They stop once no node has changed sides over this many (0: only when the
  // vector has converged): the sides are what the split reads, and near the
  // rim, where the vector is near 0, the local improvement settles them.
  int stable_sides_iterations = 10;
  // Above this many nodes the eigenvector is taken on groups of the nodes
  // within `aggregate_radius` links of a seed (about 10 triangles each at 2).
  int aggregate_above = 20000;
  int aggregate_radius = 2;
  // Whether each side is made connected at the end (all but its largest
  // piece given to the other side). Without it, only pieces under
  // `side_piece_share` of their side's largest are given over, and they are
  // left out of the agreement (TwoSidedSplit::moved): a bit of another sheet
  // inside the patch, which the facing puts on the side it does not border.
  bool connected_sides = true;
  double side_piece_share = 0.25;
};

struct TwoSidedSplit {
  std::vector<char> side;  // per node: 0 or 1
  double agreement = 0;    // facing weight across the two sides over all facing weight
  int cut_links = 0;       // neighbour links between the sides
  int spectral_iterations = 0;  // inverse iterations run
  // Without connected_sides, per node: whether it was in a small piece given
  // to the other side (left out of `agreement`); empty with connected_sides.
  std::vector<char> moved;
};

// Splits the nodes 0..n-1 of a connected graph into two sides such that
// `neighbours` (symmetric; the nodes that should share a side, at
// options.neighbour_weight each) mostly stay together and `facing` (symmetric;
// (node, weight) pairs that should be on opposite sides) mostly cross:
// - a breadth-first growth from the most strongly facing node, its partners
//   seeded on the other side, so that both sides grow together and meet where
//   the facing stops (the rim);
// - the signs of the signed Laplacian's eigenvector of smallest eigenvalue,
//   by inverse iteration from the grown sides (on groups of nodes above
//   options.aggregate_above), which undoes seams the growth left;
// - local improvement, then every component of a side but its largest given
//   to the other side, so each side is connected (or without
//   options.connected_sides, the pieces under options.side_piece_share of
//   their side's largest, which the agreement then leaves out).
// Deterministic. The growth and sweeps are O(links × sweeps); the eigenvector
// costs a sparse factorization and up to options.spectral_iterations solves.
TwoSidedSplit two_sided_split(const std::vector<std::vector<int>>& neighbours,
                              const std::vector<std::vector<std::pair<int, double>>>& facing,
                              const TwoSidedSplitOptions& options = {});

// The region of a graph (nodes 0..n-1 joined by symmetric `neighbours`) that
// `weight` (>= 0 per node) marks, made whole: a majority filter (a node with
// two neighbours inside joins; an unmarked node with at most one leaves), then
// its largest connected piece, with the pieces of the rest that are under a
// quarter of its size (its holes) filled in. `anchored` (empty, or a flag per
// node) marks nodes that lead on to the graph beyond: they never join, and a
// piece of the rest holding one is no hole. Empty when nothing is marked or the
// region would take in every node. Deterministic.
std::vector<char> marked_region(const std::vector<std::vector<int>>& neighbours,
                                const std::vector<double>& weight,
                                const std::vector<char>& anchored = {}, int max_sweeps = 20);
std::vector<char> marked_region(const FlatGraph& neighbours, const std::vector<double>& weight,
                                const std::vector<char>& anchored = {}, int max_sweeps = 20);

// For a graph that is a breadth-first ball around the marked nodes (all at
// its centre, node order the search's), cut at some depth where `anchored`
// marks the nodes with neighbours beyond. `decided` tells whether
// marked_region gives the same region on every larger ball of the same
// search: no node from `near_edge_from` on (those within a step of the cut)
// ever joined, so none beyond can; every piece of the rest reaching the cut
// is at least a quarter of the region, so it is no hole however far it goes;
// and the largest piece of the rest reaches the cut and is larger than every
// piece that does not, so those stay what they are. Without an anchored node
// the ball is the whole graph.
struct RegionReach {
  std::size_t near_edge_from = 0;
  bool decided = false;  // set by marked_region
};
std::vector<char> marked_region(const FlatGraph& neighbours, const std::vector<double>& weight,
                                const std::vector<char>& anchored, int max_sweeps,
                                RegionReach* reach);

}  // namespace hexsort
