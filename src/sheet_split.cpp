#include "sheet_split.h"

#include <Eigen/Sparse>
#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>

namespace hexsort {
namespace {

// Components of equal side through neighbour links: component id per node.
// (Graph: std::vector<std::vector<int>> or FlatGraph.)
template <class Graph>
std::vector<int> side_components(const Graph& neighbours, const std::vector<char>& side,
                                 std::vector<int>& sizes) {
  const std::size_t n = neighbours.size();
  std::vector<int> component(n, -1);
  sizes.clear();
  std::deque<int> queue;
  for (std::size_t s = 0; s < n; ++s) {
    if (component[s] >= 0) continue;
    const int id = static_cast<int>(sizes.size());
    sizes.push_back(0);
    component[s] = id;
    queue.push_back(static_cast<int>(s));
    while (!queue.empty()) {
      const int i = queue.front();
      queue.pop_front();
      ++sizes[id];
      for (int j : neighbours[i])
        if (component[j] < 0 && side[j] == side[i]) {
          component[j] = id;
          queue.push_back(j);
        }
    }
  }
  return component;
}

// Groups of the nodes within `radius` links of a seed, seeds taken in index
// order among the nodes no group has yet: group id per node; returns the count.
int aggregate(const std::vector<std::vector<int>>& neighbours, int radius,
              std::vector<int>& group) {
  const std::size_t n = neighbours.size();
  group.assign(n, -1);
  int groups = 0;
  std::vector<int> frontier, next;
  for (std::size_t s = 0; s < n; ++s) {
    if (group[s] >= 0) continue;
    group[s] = groups;
    frontier.assign(1, static_cast<int>(s));
    for (int r = 0; r < radius && !frontier.empty(); ++r) {
      next.clear();
      for (int i : frontier)
        for (int j : neighbours[i])
          if (group[j] < 0) {
            group[j] = groups;
            next.push_back(j);
          }
      frontier.swap(next);
    }
    ++groups;
  }
  return groups;
}

// The eigenvector of the smallest eigenvalue of the signed Laplacian of the
// graph whose nodes are `group`s of the fine nodes (links between groups
// summed, links inside one dropped): a neighbour link pulls two values
// together, a facing link pulls them to opposite signs. Inverse iteration from
// `start`; empty when the factorization fails.
std::vector<double> signed_laplacian_eigenvector(
    const std::vector<std::vector<int>>& neighbours,
    const std::vector<std::vector<std::pair<int, double>>>& facing, const std::vector<int>& group,
    int groups, const std::vector<double>& start, const TwoSidedSplitOptions& options,
    int& iterations) {
  std::vector<Eigen::Triplet<double>> entries;
  std::vector<double> diagonal(groups, 0);
  for (std::size_t i = 0; i < neighbours.size(); ++i) {
    const int a = group[i];
    for (int j : neighbours[i])
      if (group[j] != a) {
        entries.emplace_back(a, group[j], -options.neighbour_weight);
        diagonal[a] += options.neighbour_weight;
      }
    for (const auto& [j, w] : facing[i])
      if (group[j] != a) {
        entries.emplace_back(a, group[j], w);
        diagonal[a] += w;
      }
  }
  double trace = 0;
  for (double d : diagonal) trace += d;
  const double shift = 1e-9 * trace / groups + 1e-12;  // a balanced graph is singular
  for (int a = 0; a < groups; ++a) entries.emplace_back(a, a, diagonal[a] + shift);
  Eigen::SparseMatrix<double> laplacian(groups, groups);
  laplacian.setFromTriplets(entries.begin(), entries.end());  // duplicates add up
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(laplacian);
  if (solver.info() != Eigen::Success) return {};
  Eigen::VectorXd x(groups);
  for (int a = 0; a < groups; ++a) x[a] = start[a];
  if (!(x.norm() > 0)) return {};
  x.normalize();
  int stable = 0;  // iterations since a group last changed sides
  for (int it = 0; it < options.spectral_iterations; ++it) {
    Eigen::VectorXd y = solver.solve(x);
    const double norm = y.norm();
    if (solver.info() != Eigen::Success || !(norm > 0) || !std::isfinite(norm)) break;
    y /= norm;
    if (y.dot(x) < 0) y = -y;
    const double change = (y - x).norm();
    bool same_sides = true;
    for (int a = 0; a < groups && same_sides; ++a) same_sides = (y[a] < 0) == (x[a] < 0);
    stable = same_sides ? stable + 1 : 0;
    x = y;
    ++iterations;
    if (change < 1e-7 ||
        (options.stable_sides_iterations > 0 && stable >= options.stable_sides_iterations))
      break;
  }
  return std::vector<double>(x.data(), x.data() + groups);
}

}  // namespace

TwoSidedSplit two_sided_split(const std::vector<std::vector<int>>& neighbours,
                              const std::vector<std::vector<std::pair<int, double>>>& facing,
                              const TwoSidedSplitOptions& options) {
  const std::size_t n = neighbours.size();
  TwoSidedSplit out;
  out.side.assign(n, 0);
  if (n == 0) return out;
  // Seed: the node facing the other side most strongly (lowest index on ties).
  std::vector<double> facing_total(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (const auto& [j, w] : facing[i]) facing_total[i] += w;
  const int seed = static_cast<int>(std::max_element(facing_total.begin(), facing_total.end()) -
                                    facing_total.begin());
  std::vector<char> assigned(n, 0);
  std::deque<int> queue{seed};
  assigned[seed] = 1;
  while (!queue.empty()) {
    const int i = queue.front();
    queue.pop_front();
    // The facing partners first: the far side grows in step with the near one.
    for (const auto& [j, w] : facing[i])
      if (!assigned[j] && w > 0) {
        assigned[j] = 1;
        out.side[j] = static_cast<char>(1 - out.side[i]);
        queue.push_back(j);
      }
    for (int j : neighbours[i])
      if (!assigned[j]) {
        assigned[j] = 1;
        out.side[j] = out.side[i];
        queue.push_back(j);
      }
  }
  // The growth cannot undo a seam where the two fronts crossed over (a side
  // running from the top onto the bottom round a rim). The global answer is
  // the eigenvector of the smallest eigenvalue of the signed Laplacian (a
  // neighbour link pulls two values together, a facing link pulls them to
  // opposite signs), by inverse iteration from the grown sides.
  if (options.spectral_iterations > 0) {
    // On a large patch the eigenvector is taken on aggregates of nearby nodes
    // (their links summed): the sides are large smooth regions, and the
    // factorization of the whole graph costs seconds. The local improvement
    // below settles the rim at full resolution.
    std::vector<int> group(n);
    int groups = static_cast<int>(n);
    if (static_cast<int>(n) > options.aggregate_above) {
      groups = aggregate(neighbours, options.aggregate_radius, group);
    } else {
      for (std::size_t i = 0; i < n; ++i) group[i] = static_cast<int>(i);
    }
    std::vector<double> start(groups, 0);
    for (std::size_t i = 0; i < n; ++i) start[group[i]] += out.side[i] ? -1.0 : 1.0;
    const std::vector<double> x = signed_laplacian_eigenvector(
        neighbours, facing, group, groups, start, options, out.spectral_iterations);
    if (!x.empty())
      for (std::size_t i = 0; i < n; ++i) out.side[i] = x[group[i]] < 0;
  }
  // Local improvement: each node takes the side that costs it less.
  const auto cost = [&](std::size_t i, char s) {
    double c = 0;
    for (int j : neighbours[i]) c += options.neighbour_weight * (out.side[j] != s);
    for (const auto& [j, w] : facing[i]) c += w * (out.side[j] == s);
    return c;
  };
  const auto improve = [&] {
    for (int sweep = 0; sweep < options.max_sweeps; ++sweep) {
      bool changed = false;
      for (std::size_t i = 0; i < n; ++i) {
        const char other = static_cast<char>(1 - out.side[i]);
        if (cost(i, other) < cost(i, out.side[i])) {
          out.side[i] = other;
          changed = true;
        }
      }
      if (!changed) break;
    }
  };
  improve();
  // One component per side: the smaller pieces go over to the side around
  // them (without connected_sides, the small ones only).
  const double keep =
      options.connected_sides ? std::numeric_limits<double>::infinity() : options.side_piece_share;
  if (!options.connected_sides) out.moved.assign(n, 0);
  for (int round = 0; round < 8; ++round) {
    std::vector<int> sizes;
    const std::vector<int> component = side_components(neighbours, out.side, sizes);
    int largest[2] = {-1, -1};
    for (std::size_t i = 0; i < n; ++i) {
      int& best = largest[static_cast<int>(out.side[i])];
      if (best < 0 || sizes[component[i]] > sizes[best]) best = component[i];
    }
    bool changed = false;
    for (std::size_t i = 0; i < n; ++i) {
      const int of_side = largest[static_cast<int>(out.side[i])];
      if (component[i] != of_side && sizes[component[i]] < keep * sizes[of_side]) {
        out.side[i] = static_cast<char>(1 - out.side[i]);
        if (!out.moved.empty()) out.moved[i] = 1;
        changed = true;
      }
    }
    if (!changed) break;
  }
  double across = 0, total = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (const auto& [j, w] : facing[i]) {
      if (!out.moved.empty() && (out.moved[i] || out.moved[j])) continue;
      total += w;
      across += w * (out.side[j] != out.side[i]);
    }
    for (int j : neighbours[i])
      out.cut_links += static_cast<int>(j > static_cast<int>(i) && out.side[j] != out.side[i]);
  }
  out.agreement = total > 0 ? across / total : 0;
  return out;
}

namespace {

template <class Graph>
std::vector<char> marked_region_of(const Graph& neighbours, const std::vector<double>& weight,
                                   const std::vector<char>& anchored, int max_sweeps,
                                   RegionReach* reach = nullptr) {
  const std::size_t n = neighbours.size();
  const auto anchor = [&](std::size_t i) { return !anchored.empty() && anchored[i]; };
  std::size_t last_in = 0;  // 1 + the last node ever inside
  std::vector<char> in(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    in[i] = weight[i] > 0 && !anchor(i);
    if (in[i]) last_in = i + 1;
  }
  for (int sweep = 0; sweep < max_sweeps; ++sweep) {
    bool changed = false;
    for (std::size_t i = 0; i < n; ++i) {
      int inside = 0;
      for (int j : neighbours[i]) inside += in[j];
      if (!in[i] && inside >= 2 && !anchor(i)) {
        in[i] = 1;
        last_in = std::max(last_in, i + 1);
        changed = true;
      } else if (in[i] && !(weight[i] > 0) && inside <= 1 && neighbours[i].size() >= 2) {
        in[i] = 0;
        changed = true;
      }
    }
    if (!changed) break;
  }
  const bool any_anchored = std::find(anchored.begin(), anchored.end(), 1) != anchored.end();
  if (reach) reach->decided = !any_anchored || last_in <= reach->near_edge_from;
  std::vector<int> sizes;
  std::vector<int> component = side_components(neighbours, in, sizes);
  int largest = -1;
  for (std::size_t i = 0; i < n; ++i)
    if (in[i] && (largest < 0 || sizes[component[i]] > sizes[largest])) largest = component[i];
  if (largest < 0) return std::vector<char>(n, 0);
  const int region_size = sizes[largest];
  for (std::size_t i = 0; i < n; ++i) in[i] = component[i] == largest;
  component = side_components(neighbours, in, sizes);
  // The pieces of the rest that are no hole: the largest, and those reaching on.
  std::vector<char> open(sizes.size(), 0);
  int rest = -1;
  for (std::size_t i = 0; i < n; ++i) {
    if (in[i]) continue;
    if (rest < 0 || sizes[component[i]] > sizes[rest]) rest = component[i];
    if (anchor(i)) open[component[i]] = 1;
  }
  if (reach && reach->decided && any_anchored) {
    // The pieces reaching the cut (the anchored ones) only grow on a larger
    // ball; the others stay as they are.
    std::vector<char> region_piece(sizes.size(), 0);
    for (std::size_t i = 0; i < n; ++i)
      if (in[i]) region_piece[component[i]] = 1;
    bool sure = rest >= 0 && open[rest];
    for (std::size_t c = 0; sure && c < sizes.size(); ++c) {
      if (region_piece[c]) continue;
      sure = open[c] ? 4 * sizes[c] >= region_size : sizes[c] < sizes[rest];
    }
    reach->decided = sure;
  }
  if (rest < 0) return std::vector<char>(n, 0);  // it would take in everything
  open[rest] = 1;
  std::vector<char> out = in;
  for (std::size_t i = 0; i < n; ++i)
    if (!in[i] && !open[component[i]] && 4 * sizes[component[i]] < region_size) out[i] = 1;
  return out;
}

}  // namespace

std::vector<char> marked_region(const std::vector<std::vector<int>>& neighbours,
                                const std::vector<double>& weight,
                                const std::vector<char>& anchored, int max_sweeps) {
  return marked_region_of(neighbours, weight, anchored, max_sweeps);
}

std::vector<char> marked_region(const FlatGraph& neighbours, const std::vector<double>& weight,
                                const std::vector<char>& anchored, int max_sweeps) {
  return marked_region_of(neighbours, weight, anchored, max_sweeps);
}

std::vector<char> marked_region(const FlatGraph& neighbours, const std::vector<double>& weight,
                                const std::vector<char>& anchored, int max_sweeps,
                                RegionReach* reach) {
  return marked_region_of(neighbours, weight, anchored, max_sweeps, reach);
}

}  // namespace hexsort
