// The single edits after the repair rounds (src/repair_polish.*).
#include <gtest/gtest.h>

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "affine.h"
#include "data_parts.h"
#include "io.h"
#include "repair.h"
#include "repair_polish.h"
#include "resize.h"
#include "surface.h"
#include "tet_checks.h"

namespace hexsort {
namespace {

using testing::data_part;

Result<Repaired> repair(const SurfaceMesh& s, int max_trials, int max_rounds = 12) {
  RepairOptions options;
  options.polish.max_trials = max_trials;
  options.max_rounds = max_rounds;
  return sort_with_repairs(s, s, symmetry_breaking_map(s), options, {}, {});
}

// The heatsink's first fin, sorted straight from its file: the rounds keep a
// structural degeneracy they cannot mend, and one edit judged by its sorting
// removes it.
TEST(RepairPolish, FinLeftByTheRoundsEndsClean) {
  const SurfaceMesh fin = data_part("fin_small.stl");
  auto rounds_only = repair(fin, 0);
  ASSERT_TRUE(rounds_only.ok()) << rounds_only.status().message();
  const DegeneracyScore before = degeneracy_score(rounds_only->sorting);
  ASSERT_GT(before.structural, 0);
  EXPECT_EQ(rounds_only->info.polish.trials, 0);

  auto polished = repair(fin, 64);
  ASSERT_TRUE(polished.ok()) << polished.status().message();
  const DegeneracyScore after = degeneracy_score(polished->sorting);
  EXPECT_EQ(after.structural, 0);
  const RepairInfo& info = polished->info;
  // The distance handed on is the kept edit's, exactly the full measure of
  // the surface handed back (and the rounds' own, without edits).
  EXPECT_EQ(info.kept_distance, relative_surface_distance(fin, polished->surface));
  EXPECT_EQ(info.kept_distance, info.polish.distance);
  EXPECT_EQ(rounds_only->info.kept_distance, relative_surface_distance(fin, rounds_only->surface));
  // Every edit kept lowered the structural count: no more edits than it fell by.
  EXPECT_GE(info.polish.kept_total(), 1);
  EXPECT_LE(info.polish.kept_total(), before.structural - after.structural);
  EXPECT_LE(info.polish.trials, 64);
  EXPECT_GE(info.polish.trials, info.polish.kept_total());
  for (const auto& [kind, n] : info.polish.kept) EXPECT_EQ(info.repairs.at("polish_" + kind), n);
  // Its time is a repair step, and its own steps are within it.
  ASSERT_TRUE(info.repair_step_seconds.count("polish"));
  double inside = 0;
  for (const auto& [step, seconds] : info.polish.step_seconds) inside += seconds;
  EXPECT_GT(inside, 0);
  const auto early = info.overlapped_step_seconds.find("polish/early");  // beside the rounds
  EXPECT_LE(inside, info.repair_step_seconds.at("polish") +
                        (early == info.overlapped_step_seconds.end() ? 0.0 : early->second));
  // Every trial's distance ran on the other core; only its wait is a step.
  ASSERT_TRUE(info.polish.step_seconds.count("distance"));
  ASSERT_TRUE(info.overlapped_step_seconds.count("polish/distance"));
  EXPECT_GT(info.overlapped_step_seconds.at("polish/distance"), 0);
  EXPECT_EQ(info.overlapped_step_seconds.at("polish/distance"),
            info.polish.overlapped_step_seconds.at("distance"));
  // The same rounds led there.
  EXPECT_EQ(info.rounds, rounds_only->info.rounds);
  EXPECT_EQ(info.structural_per_round, rounds_only->info.structural_per_round);

  // What is handed on is consistent: a valid closed surface near the input,
  // tets whose boundary is exactly that surface (Φ frame), and their sorting.
  ASSERT_TRUE(validate_surface(polished->surface).ok());
  EXPECT_LE(relative_surface_distance(fin, polished->surface), 1e-3);
  const SurfaceMesh mapped = apply_forward(symmetry_breaking_map(fin), polished->surface);
  testing::expect_valid(polished->tets, mapped);
  const Sorting again = sort_tets(polished->tets, mapped);
  EXPECT_EQ(again.labels, polished->sorting.labels);
  EXPECT_EQ(again.triangle_patch, polished->sorting.triangle_patch);
  // No structure traded for it: the area shares moved by at most the guard.
  const PatchAreaShares a = patch_area_shares(rounds_only->surface, rounds_only->sorting);
  const PatchAreaShares b = patch_area_shares(polished->surface, polished->sorting);
  const double guard = PolishOptions{}.max_share_change;
  EXPECT_GE(b.paired, a.paired - guard);
  EXPECT_LE(b.largest, a.largest + guard);

  // Deterministic.
  auto twice = repair(fin, 64);
  ASSERT_TRUE(twice.ok());
  EXPECT_EQ(twice->surface.vertices, polished->surface.vertices);
  EXPECT_EQ(twice->surface.triangles, polished->surface.triangles);
  EXPECT_EQ(twice->info.polish.trials, info.polish.trials);
}

// The single edits of a best round that at most `early_rounds` rounds can
// follow start beside those rounds (PolishOptions::early_rounds), and are
// dropped when one of them does better: the same result as starting them
// after the loop, whichever round the limit stops at. (Started at every new
// best, most are dropped.)
TEST(RepairPolish, StartedBesideTheLastRoundsTheSame) {
  // The fin stalls after its first round; the bracket mends its structural
  // degeneracy in its second round, which drops what started before it.
  const SurfaceMesh fin = data_part("fin_small.stl"), bracket = data_part("bracket.stl");
  std::vector<std::pair<const SurfaceMesh*, int>> cases = {{&bracket, 2}, {&bracket, 4}};
  for (int max_rounds = 1; max_rounds <= 6; ++max_rounds) cases.push_back({&fin, max_rounds});
  int used = 0, dropped = 0;
  for (const auto& [part, max_rounds] : cases) {
    const AffineMap phi = symmetry_breaking_map(*part);
    RepairOptions options;
    options.max_rounds = max_rounds;
    options.polish.max_trials = 64;
    options.polish.early_rounds = 0;
    auto after = sort_with_repairs(*part, *part, phi, options, {}, {});
    ASSERT_TRUE(after.ok()) << after.status().message();
    EXPECT_EQ(after->info.early_polish_started, 0);
    EXPECT_FALSE(after->info.early_polish_used);
    for (int early_rounds : {2, 100}) {
      SCOPED_TRACE(std::string(part == &fin ? "fin" : "bracket") + ", max_rounds " +
                   std::to_string(max_rounds) + ", early_rounds " + std::to_string(early_rounds));
      options.polish.early_rounds = early_rounds;
      auto beside = sort_with_repairs(*part, *part, phi, options, {}, {});
      ASSERT_TRUE(beside.ok()) << beside.status().message();
      const RepairInfo &a = after->info, &b = beside->info;
      used += b.early_polish_used;
      dropped += b.early_polish_started - b.early_polish_used;
      EXPECT_EQ(beside->surface.vertices, after->surface.vertices);
      EXPECT_EQ(beside->surface.triangles, after->surface.triangles);
      EXPECT_EQ(beside->tets.tets, after->tets.tets);
      testing::expect_same_sorting(beside->sorting, after->sorting);
      EXPECT_EQ(b.rounds, a.rounds);
      EXPECT_EQ(b.degeneracies_per_round, a.degeneracies_per_round);
      EXPECT_EQ(b.structural_per_round, a.structural_per_round);
      EXPECT_EQ(b.distance_per_round, a.distance_per_round);
      EXPECT_EQ(b.repairs, a.repairs);
      EXPECT_EQ(b.kept_distance, a.kept_distance);
      EXPECT_EQ(b.polish.trials, a.polish.trials);
      EXPECT_EQ(b.polish.kept, a.polish.kept);
      EXPECT_EQ(b.polish.distance, a.polish.distance);
      EXPECT_EQ(b.stop_reason, a.stop_reason);
    }
  }
  EXPECT_GT(used, 0);
  EXPECT_GT(dropped, 0);
}

// Straight after the first sorting (no round), the small plate's one
// structural degeneracy goes in one trial, and the trials obey their limit.
TEST(RepairPolish, OneTrialAfterTheFirstSorting) {
  const SurfaceMesh plate = data_part("plate_holes_small.stl");
  auto first = repair(plate, 0, 0);
  ASSERT_TRUE(first.ok());
  ASSERT_EQ(degeneracy_score(first->sorting).structural, 1);
  auto polished = repair(plate, 1, 0);
  ASSERT_TRUE(polished.ok()) << polished.status().message();
  EXPECT_EQ(polished->info.polish.trials, 1);
  EXPECT_EQ(polished->info.polish.kept_total(), 1);
  EXPECT_EQ(degeneracy_score(polished->sorting).structural, 0);
  EXPECT_NE(polished->surface.triangles, first->surface.triangles);
}

// An edit that would take the area shares beyond the guard is refused: with
// a guard no change can meet, nothing is kept and the rounds' result stands.
TEST(RepairPolish, SharesGuardRefusesEveryEdit) {
  const SurfaceMesh fin = data_part("fin_small.stl");
  RepairOptions options;
  options.polish.max_trials = 64;
  options.polish.max_share_change = -1;
  auto r = sort_with_repairs(fin, fin, symmetry_breaking_map(fin), options, {}, {});
  ASSERT_TRUE(r.ok());
  EXPECT_GT(r->info.polish.trials, 0);
  EXPECT_EQ(r->info.polish.kept_total(), 0);
  auto rounds_only = repair(fin, 0);
  ASSERT_TRUE(rounds_only.ok());
  EXPECT_EQ(r->surface.triangles, rounds_only->surface.triangles);
  EXPECT_EQ(degeneracy_score(r->sorting), degeneracy_score(rounds_only->sorting));
}

// The loop's notes (RepairOptions::note): a line per round, then the single
// edits as they start, every progress_every trials, and as they end.
TEST(RepairPolish, NotesFollowTheRoundsAndTrials) {
  const SurfaceMesh fin = data_part("fin_small.stl");
  RepairOptions options;
  options.polish.max_trials = 64;
  options.polish.max_share_change = -1;  // every edit refused: many trials
  options.polish.progress_every = 4;
  std::vector<std::string> notes;
  options.note = [&notes](const std::string& line) { notes.push_back(line); };
  auto r = sort_with_repairs(fin, fin, symmetry_breaking_map(fin), options, {}, {});
  ASSERT_TRUE(r.ok());
  const RepairInfo& info = r->info;
  const int trials = info.polish.trials;
  ASSERT_GT(trials, 4);
  const std::size_t rounds_run = info.structural_per_round.size();
  ASSERT_EQ(notes.size(), rounds_run + 2 + static_cast<std::size_t>((trials - 1) / 4)) << notes[0];
  for (std::size_t k = 0; k < rounds_run; ++k)
    EXPECT_EQ(notes[k].rfind("round " + std::to_string(k), 0), 0u) << notes[k];
  const std::string on = "single edits on round " + std::to_string(info.rounds) + ": ";
  const std::string left = std::to_string(info.structural_per_round[info.rounds]) + " left";
  EXPECT_EQ(notes[rounds_run].rfind(on, 0), 0u) << notes[rounds_run];
  for (int n = 4, i = static_cast<int>(rounds_run) + 1; n < trials; n += 4, ++i)
    EXPECT_EQ(notes[i], on + "0 of " + std::to_string(n) + " kept so far, " + left);
  EXPECT_EQ(notes.back(), on + "0 of " + std::to_string(trials) + " kept, " + left);
  // They change nothing.
  RepairOptions silent = options;
  silent.note = nullptr;
  auto s = sort_with_repairs(fin, fin, symmetry_breaking_map(fin), silent, {}, {});
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->surface.triangles, r->surface.triangles);
  EXPECT_EQ(s->info.polish.trials, trials);
}

// The rounds keep two candidates (RepairOptions::max_round_share_change). With
// a guard every later round fails, the guarded one is the first round and the
// count-only one the rounds' best; the second is handed on only when the
// single edits from the first leave more than it does.
Result<Repaired> repair_guarded(const SurfaceMesh& s, double max_round_share_change,
                                bool second_look_judge = true) {
  RepairOptions options;
  options.max_round_share_change = max_round_share_change;
  options.structure_retries = 0;  // the guard alone (retries: RepairStructure below)
  if (!second_look_judge) options.polish.second_look_trials_per_degeneracy = 0;
  return sort_with_repairs(s, s, symmetry_breaking_map(s), options, {}, {});
}

TEST(RepairGuard, FirstRoundWithItsSingleEditsBeatsALaterRound) {
  // Round 1 mends the first round's one structural degeneracy; so does one
  // single edit from the first round (OneTrialAfterTheFirstSorting).
  const SurfaceMesh plate = data_part("plate_holes_small.stl");
  auto loose = repair_guarded(plate, 2.0);  // no round can fail it
  ASSERT_TRUE(loose.ok()) << loose.status().message();
  ASSERT_EQ(loose->info.rounds, 1);
  EXPECT_EQ(loose->info.count_only_round, 1);
  EXPECT_TRUE(loose->info.count_only_handed_on);
  EXPECT_EQ(loose->info.polish.trials, 0);
  auto strict = repair_guarded(plate, -1.0);  // every round after the first fails it
  ASSERT_TRUE(strict.ok()) << strict.status().message();
  EXPECT_EQ(strict->info.degeneracies_per_round, loose->info.degeneracies_per_round);
  EXPECT_EQ(strict->info.rounds, 0);
  EXPECT_EQ(strict->info.count_only_round, 1);
  EXPECT_FALSE(strict->info.count_only_handed_on);
  EXPECT_EQ(strict->info.polish.kept_total(), 1);
  EXPECT_EQ(strict->info.discarded_polish_trials, 0);  // none needed from round 1
  EXPECT_EQ(degeneracy_score(strict->sorting).structural, 0);
  testing::expect_valid(strict->tets, apply_forward(symmetry_breaking_map(plate), strict->surface));
}

TEST(RepairGuard, LaterRoundHandedOnWhenTheFirstStaysDegenerate) {
  // The first round's structural degeneracy is no single edit's site: the
  // guarded candidate keeps it, and the count-only round, clean, goes on.
  // (It is a captive patch the second look pairs: looked at before the single
  // edits, it leaves the first round clean, RepairSecondLook below.)
  const SurfaceMesh bracket = data_part("bracket.stl");
  auto loose = repair_guarded(bracket, 2.0, false);
  ASSERT_TRUE(loose.ok()) << loose.status().message();
  ASSERT_GT(loose->info.rounds, 0);
  ASSERT_EQ(degeneracy_score(loose->sorting).structural, 0);
  auto strict = repair_guarded(bracket, -1.0, false);
  ASSERT_TRUE(strict.ok()) << strict.status().message();
  ASSERT_GT(strict->info.structural_per_round.at(0), 0);
  EXPECT_EQ(strict->info.degeneracies_per_round, loose->info.degeneracies_per_round);
  EXPECT_TRUE(strict->info.count_only_handed_on);
  EXPECT_EQ(strict->info.rounds, loose->info.rounds);
  EXPECT_EQ(strict->surface.triangles, loose->surface.triangles);
  EXPECT_EQ(strict->info.repairs, loose->info.repairs);
  EXPECT_EQ(degeneracy_score(strict->sorting), degeneracy_score(loose->sorting));
}

// A mirror turns the triangles inside out: each is turned back.
SurfaceMesh mirrored_in_x(SurfaceMesh s) {
  for (auto& v : s.vertices) v[0] = -v[0];
  for (auto& t : s.triangles) std::swap(t[1], t[2]);
  return s;
}

SurfaceMesh turned_90_about_z(SurfaceMesh s) {
  for (auto& v : s.vertices) v = {-v[1], v[0], v[2]};
  return s;
}

Result<Repaired> repair_structured(const SurfaceMesh& s, double min_structure_gain,
                                   int trials_per_degeneracy = 16, bool second_look_judge = true) {
  RepairOptions options;
  options.min_structure_gain = min_structure_gain;
  options.structured_trials_per_degeneracy = trials_per_degeneracy;
  if (!second_look_judge) options.polish.second_look_trials_per_degeneracy = 0;
  return sort_with_repairs(s, s, symmetry_breaking_map(s), options, {}, {});
}

// The within-budget round with the largest paired share, earliest on ties.
int most_paired_round(const RepairInfo& info, double budget) {
  int best = -1;
  for (std::size_t r = 0; r < info.shares_per_round.size(); ++r)
    if (info.distance_per_round.at(r) <= budget &&
        (best < 0 || info.shares_per_round[r].paired > info.shares_per_round[best].paired))
      best = static_cast<int>(r);
  return best;
}

// RepairOptions::min_structure_gain, at 0 so that any gain counts. The fin
// turned by 90° about z: the rounds are the same either way, but with it the
// most structured round (4 of 6) goes on, clean, with more of the area in
// pairs than the round the counts rank best.
TEST(RepairStructure, MostStructuredRoundHandedOnWhenItEndsAsClean) {
  const SurfaceMesh fin = turned_90_about_z(data_part("fin_small.stl"));
  auto off = repair_structured(fin, -1);
  auto on = repair_structured(fin, 0);
  ASSERT_TRUE(off.ok()) << off.status().message();
  ASSERT_TRUE(on.ok()) << on.status().message();
  EXPECT_EQ(on->info.degeneracies_per_round, off->info.degeneracies_per_round);
  const int structured = most_paired_round(on->info, RepairOptions{}.distance_budget_relative);
  EXPECT_EQ(on->info.structured_round, structured);
  EXPECT_EQ(off->info.structured_round, structured);
  EXPECT_FALSE(off->info.structured_tried);
  ASSERT_NE(off->info.rounds, structured);
  ASSERT_TRUE(on->info.structured_tried);
  ASSERT_TRUE(on->info.structured_handed_on);
  EXPECT_EQ(on->info.rounds, structured);
  EXPECT_FALSE(on->info.count_only_handed_on);
  EXPECT_LE(degeneracy_score(on->sorting).structural, degeneracy_score(off->sorting).structural);
  EXPECT_GT(patch_area_shares(on->surface, on->sorting).paired,
            patch_area_shares(off->surface, off->sorting).paired);
  testing::expect_valid(on->tets, apply_forward(symmetry_breaking_map(fin), on->surface));
}

TEST(RepairStructure, MostStructuredRoundNotTriedWithTooFewTrialsPerDegeneracy) {
  // The mirrored fin's most structured round has structural degeneracies
  // (RepairStructure below tries it); asking for more trials each than the
  // single edits' limit gives leaves it untried, and the result as without.
  const SurfaceMesh fin = mirrored_in_x(data_part("fin_small.stl"));
  auto off = repair_structured(fin, -1);
  auto capped = repair_structured(fin, 0, PolishOptions{}.max_trials + 1);
  ASSERT_TRUE(off.ok() && capped.ok());
  ASSERT_GT(capped->info.structural_per_round.at(capped->info.structured_round), 0);
  EXPECT_FALSE(capped->info.structured_tried);
  EXPECT_EQ(capped->info.discarded_polish_trials, off->info.discarded_polish_trials);
  EXPECT_EQ(capped->surface.triangles, off->surface.triangles);
}

TEST(RepairStructure, MostStructuredRoundDroppedWhenItsEditsLoseTheGain) {
  // The fin mirrored in x: its first round has the most in pairs, but its
  // single edits end with less than the round handed on has, which stays.
  // (Judged by the second look, the single edits of the round handed on keep
  // more in pairs, and the first round is not tried: its edits are judged as
  // the rounds are here.)
  const SurfaceMesh fin = mirrored_in_x(data_part("fin_small.stl"));
  auto off = repair_structured(fin, -1, 16, false);
  auto on = repair_structured(fin, 0, 16, false);
  ASSERT_TRUE(off.ok()) << off.status().message();
  ASSERT_TRUE(on.ok()) << on.status().message();
  ASSERT_NE(on->info.structured_round, on->info.rounds);
  EXPECT_TRUE(on->info.structured_tried);
  EXPECT_FALSE(on->info.structured_handed_on);
  EXPECT_GT(on->info.discarded_polish_trials, off->info.discarded_polish_trials);
  EXPECT_EQ(on->info.rounds, off->info.rounds);
  EXPECT_EQ(on->surface.triangles, off->surface.triangles);
  EXPECT_EQ(on->surface.vertices, off->surface.vertices);
  EXPECT_EQ(degeneracy_score(on->sorting), degeneracy_score(off->sorting));
}

// RepairOptions::structure_retries. With a guard no round can pass, the
// round after the first loses its structure, and the one after it starts
// again from the first, with its pairs' rails held; once, when asked once.
TEST(RepairStructure, RoundThatLosesStructureStartsAgainFromTheOneBefore) {
  const SurfaceMesh bracket = data_part("bracket.stl");
  RepairOptions options;
  options.max_round_share_change = -1;
  options.structure_retries = 0;
  auto never = sort_with_repairs(bracket, bracket, symmetry_breaking_map(bracket), options, {}, {});
  options.structure_retries = 1;
  auto once = sort_with_repairs(bracket, bracket, symmetry_breaking_map(bracket), options, {}, {});
  ASSERT_TRUE(never.ok()) << never.status().message();
  ASSERT_TRUE(once.ok()) << once.status().message();
  EXPECT_EQ(never->info.structure_retries, 0);
  EXPECT_EQ(once->info.structure_retries, 1);
  // The first two rounds are the same; the third starts from another surface.
  ASSERT_GE(once->info.degeneracies_per_round.size(), 3u);
  ASSERT_GE(never->info.degeneracies_per_round.size(), 3u);
  for (int r = 0; r < 2; ++r) {
    EXPECT_EQ(once->info.degeneracies_per_round[r], never->info.degeneracies_per_round[r]);
    EXPECT_EQ(once->info.shares_per_round[r].paired, never->info.shares_per_round[r].paired);
  }
  EXPECT_NE(once->info.distance_per_round, never->info.distance_per_round);
  testing::expect_valid(once->tets, apply_forward(symmetry_breaking_map(bracket), once->surface));
}

// RepairOptions::hold_pairs_after_retry: after the retry, the later rounds'
// plans hold their own pairs' rails, so they differ from plans that do not;
// the rounds up to the retried one are the same either way.
TEST(RepairStructure, LaterPlansHoldTheirPairsRailsAfterARetry) {
  const SurfaceMesh bracket = data_part("bracket.stl");
  RepairOptions options;
  options.max_round_share_change = -1;
  options.structure_retries = 1;
  options.hold_pairs_after_retry = false;
  auto loose = sort_with_repairs(bracket, bracket, symmetry_breaking_map(bracket), options, {}, {});
  options.hold_pairs_after_retry = true;
  auto held = sort_with_repairs(bracket, bracket, symmetry_breaking_map(bracket), options, {}, {});
  ASSERT_TRUE(loose.ok()) << loose.status().message();
  ASSERT_TRUE(held.ok()) << held.status().message();
  ASSERT_EQ(held->info.structure_retries, 1);
  ASSERT_EQ(loose->info.structure_retries, 1);
  const auto& a = loose->info.distance_per_round;
  const auto& b = held->info.distance_per_round;
  ASSERT_GE(a.size(), 4u);
  ASSERT_GE(b.size(), 4u);
  for (int r = 0; r < 3; ++r) EXPECT_EQ(a[r], b[r]) << r;
  EXPECT_NE(std::vector<double>(a.begin() + 3, a.end()),
            std::vector<double>(b.begin() + 3, b.end()));
  testing::expect_valid(held->tets, apply_forward(symmetry_breaking_map(bracket), held->surface));
}

// At the default guard the small parts never lose structure between rounds:
// the retries change nothing there.
TEST(RepairStructure, NoRetryWhereNoRoundLosesStructure) {
  for (const char* name : {"bracket.stl", "fin_small.stl", "plate_holes_small.stl"}) {
    const SurfaceMesh s = data_part(name);
    RepairOptions options;
    auto with = sort_with_repairs(s, s, symmetry_breaking_map(s), options, {}, {});
    options.structure_retries = 0;
    auto without = sort_with_repairs(s, s, symmetry_breaking_map(s), options, {}, {});
    ASSERT_TRUE(with.ok() && without.ok()) << name;
    EXPECT_EQ(with->info.structure_retries, 0) << name;
    EXPECT_EQ(with->surface.triangles, without->surface.triangles) << name;
    EXPECT_EQ(with->info.degeneracies_per_round, without->info.degeneracies_per_round) << name;
  }
}

// A clean part has no site: the phase tries nothing.
// A one-tet prism whose tet has a Steiner point, and a captive patch: the
// sites are surface vertices only (the Steiner point was read past the
// surface's vertices, which the sanitizers caught on a sliver cylinder
// re-meshed finer).
TEST(RepairPolish, SitesHoldSurfaceVerticesOnly) {
  PolishState state;
  state.surface.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  state.surface.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  state.tets.vertices = state.surface.vertices;
  state.tets.vertices.push_back({0.2, 0.2, 0.2});  // a Steiner point, vertex 4
  state.tets.input_vertices = 4;
  state.tets.tets = {{0, 1, 2, 4}, {0, 1, 4, 3}};
  PrimaryPrism prism;
  prism.tets = {0, 1};
  state.sorting.primary_prisms.push_back(prism);
  Patch captive;
  captive.kind = PatchKind::kCaptive;
  captive.triangles = {2};
  state.sorting.patches.push_back(captive);
  const std::vector<std::vector<int>> sites = structural_sites(state, 24);
  ASSERT_EQ(sites.size(), 2u);
  EXPECT_EQ(sites[0], (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(sites[1], (std::vector<int>{1, 2, 3}));
  EXPECT_TRUE(structural_sites(state, 0).size() == 1u);  // the patch above the limit
}

TEST(RepairPolish, CleanPartTriesNothing) {
  const SurfaceMesh plate = data_part("plate_holes_small.stl");
  auto r = repair(plate, 64);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(degeneracy_score(r->sorting).structural, 0);
  EXPECT_EQ(r->info.polish.trials, 0);
  EXPECT_FALSE(r->info.repair_step_seconds.count("polish"));
}

// Every site's inner edges go before any site's ring; a tier that failed is
// tried again only once an edit has been kept since, first in the same order.
TEST(RepairPolish, InnerTiersOfEverySiteBeforeAnyRing) {
  std::map<std::pair<int, int>, int> failed;  // (site, tier) → edits kept when it failed
  const auto next = [&](int sites, int kept) {
    return next_site_tier(sites, kept, [&](int i, int tier) {
      const auto it = failed.find({i, tier});
      return it == failed.end() ? -1 : it->second;
    });
  };
  const auto is = [](SiteTier st, int site, int tier) {
    return st.site == site && st.tier == tier;
  };
  EXPECT_TRUE(is(next(3, 0), 0, 0));
  failed[{0, 0}] = 0;
  EXPECT_TRUE(is(next(3, 0), 1, 0));  // not site 0's ring
  failed[{1, 0}] = 0;
  failed[{2, 0}] = 0;
  EXPECT_TRUE(is(next(3, 0), 0, 1));  // every inner tier failed: the rings
  failed[{0, 1}] = 0;
  failed[{1, 1}] = 0;
  failed[{2, 1}] = 0;
  EXPECT_TRUE(is(next(3, 0), -1, 0));  // all failed, nothing kept since
  EXPECT_TRUE(is(next(3, 1), 0, 0));   // an edit kept since: again, in order
  failed[{0, 0}] = 1;
  EXPECT_TRUE(is(next(3, 1), 1, 0));
  EXPECT_TRUE(is(next(0, 0), -1, 0));  // no site
}

// The bracket after its first round alone keeps one captive patch, whose
// partner lies in an extrusion patch: the second look's sorting pairs it and
// is handed on, as a fresh sorting of the tets handed on with its options.
TEST(RepairSecondLook, BracketsCaptivePatchPairedBySecondLook) {
  const SurfaceMesh bracket = data_part("bracket.stl");
  RepairOptions options;
  options.polish.max_trials = 0;
  options.max_rounds = 0;
  options.second_look_facing = false;
  const AffineMap phi = symmetry_breaking_map(bracket);
  auto without = sort_with_repairs(bracket, bracket, phi, options, {}, {});
  ASSERT_TRUE(without.ok()) << without.status().message();
  EXPECT_EQ(without->sorting.degeneracies.at("captive_patches"), 1);
  EXPECT_FALSE(without->info.second_look_ran);
  EXPECT_FALSE(without->info.repair_step_seconds.count("second_look"));

  options.second_look_facing = true;
  auto with = sort_with_repairs(bracket, bracket, phi, options, {}, {});
  ASSERT_TRUE(with.ok()) << with.status().message();
  const RepairInfo& info = with->info;
  EXPECT_TRUE(info.second_look_ran);
  EXPECT_TRUE(info.second_look_handed_on);
  EXPECT_TRUE(info.repair_step_seconds.count("second_look"));
  EXPECT_EQ(with->sorting.degeneracies.at("captive_patches"), 0);
  EXPECT_LT(degeneracy_score(with->sorting), degeneracy_score(without->sorting));
  // Only the sorting differs: the same surface and tets.
  EXPECT_EQ(with->surface.triangles, without->surface.triangles);
  EXPECT_EQ(with->tets.tets, without->tets.tets);
  const Sorting fresh =
      sort_tets(with->tets, apply_forward(phi, with->surface), second_look_options({}));
  EXPECT_EQ(with->sorting.triangle_patch, fresh.triangle_patch);
  EXPECT_EQ(with->sorting.extrusion_pairs.size(), fresh.extrusion_pairs.size());
}

// The patch of `s` at a point of the part's surface (given in the part's
// frame; `surface` is the one sorted, mapped by `phi`), by the closest
// triangle's centroid.
const Patch& patch_nearest(const Sorting& s, const SurfaceMesh& surface, const AffineMap& phi,
                           const Vec3& p) {
  const SurfaceMesh mapped = apply_forward(phi, surface);
  const Vec3 q = phi.forward(p);
  int best = -1;
  double nearest = 1e300;
  for (std::size_t f = 0; f < mapped.triangles.size(); ++f) {
    Vec3 c{0, 0, 0};
    for (int v : mapped.triangles[f]) c = add(c, scale(mapped.vertices[v], 1.0 / 3));
    const double d = dot(sub(c, q), sub(c, q));
    if (d < nearest) nearest = d, best = static_cast<int>(f);
  }
  return s.patches[s.triangle_patch[best]];
}

// The gusset's rib joins its plate's top to its wall's inner face, so the
// wall's outer face is left captive, facing into the extrusion patch of the
// plate's top. The second look carves the wall's inner face out of it, and
// the rest of that patch stays paired with the plate's bottom: the carving
// leaves it two rails of the corner's prism, which made it an edge patch and
// left the bottom captive instead.
TEST(RepairSecondLook, ThePatchAPartnerIsCarvedOutOfKeepsItsPair) {
  const SurfaceMesh gusset = data_part("gusset_small.stl");
  RepairOptions options;
  options.second_look_facing = false;
  const AffineMap phi = symmetry_breaking_map(gusset);
  auto without = sort_with_repairs(gusset, gusset, phi, options, {}, {});
  ASSERT_TRUE(without.ok()) << without.status().message();
  EXPECT_EQ(without->sorting.degeneracies.at("captive_patches"), 1);
  options.second_look_facing = true;
  auto with = sort_with_repairs(gusset, gusset, phi, options, {}, {});
  ASSERT_TRUE(with.ok()) << with.status().message();
  EXPECT_TRUE(with->info.second_look_handed_on);
  const Sorting& s = with->sorting;
  EXPECT_EQ(degeneracy_score(s).structural, 0);
  EXPECT_EQ(s.carved_partners, 1);
  EXPECT_EQ(s.extrusion_pairs.size(), 2u);
  const auto patch_at = [&](const Vec3& p) -> const Patch& {
    return patch_nearest(s, with->surface, phi, p);
  };
  const Patch& plate_bottom = patch_at({40, 10, 0});
  const Patch& plate_top = patch_at({40, 10, 5});
  const Patch& wall_outer = patch_at({0, 10, 30});
  const Patch& wall_inner = patch_at({5, 10, 30});
  for (const Patch* p : {&plate_bottom, &plate_top, &wall_outer, &wall_inner})
    EXPECT_EQ(p->kind, PatchKind::kExtrusion);
  EXPECT_EQ(plate_bottom.pair, plate_top.pair);
  EXPECT_EQ(wall_outer.pair, wall_inner.pair);
  EXPECT_NE(plate_bottom.pair, wall_outer.pair);
}

// A shaft with a keyway: its surface faces itself and is split in two sides,
// and the middles of its end faces are left captive, facing the keyway's ends
// inside one of those sides. The second look carves the keyway's ends out of
// that side (which stays paired with the other), and it is looked at before
// the single edits, which then work only on what it leaves: without that the
// 256 edits went to the captive patches, which no single edit removes (8.3 s).
TEST(RepairSecondLook, TheEndsOfAKeywayAreCarvedOutOfASideOfASheetBeforeTheSingleEdits) {
  const SurfaceMesh shaft = data_part("keyed_shaft_small.stl");
  const AffineMap phi = symmetry_breaking_map(shaft);
  RepairOptions options;
  options.second_look_facing = false;
  options.polish.max_trials = 0;
  auto without = sort_with_repairs(shaft, shaft, phi, options, {}, {});
  ASSERT_TRUE(without.ok()) << without.status().message();
  EXPECT_GE(without->sorting.degeneracies.at("captive_patches"), 1);
  options = RepairOptions{};
  auto with = sort_with_repairs(shaft, shaft, phi, options, {}, {});
  ASSERT_TRUE(with.ok()) << with.status().message();
  EXPECT_EQ(with->info.second_look_before_polish, 1);
  EXPECT_TRUE(with->info.second_look_handed_on);
  EXPECT_LE(with->info.polish.trials, 32);
  const Sorting& s = with->sorting;
  EXPECT_EQ(degeneracy_score(s).structural, 0);
  EXPECT_GE(s.sheet_splits, 1);
  EXPECT_GE(s.carved_partners, 2);
  const auto patch_at = [&](const Vec3& p) -> const Patch& {
    return patch_nearest(s, with->surface, phi, p);
  };
  for (const double z : {0.0, 60.0}) {
    const Patch& end_face = patch_at({0, 1.5, z});
    const Patch& keyway_end = patch_at({0, 7.5, z == 0 ? 10.0 : 50.0});
    EXPECT_EQ(end_face.kind, PatchKind::kExtrusion) << z;
    EXPECT_EQ(keyway_end.kind, PatchKind::kExtrusion) << z;
    EXPECT_GE(end_face.pair, 0) << z;
    EXPECT_EQ(end_face.pair, keyway_end.pair) << z;
  }
  // The two sides of the sheet: the keyway's floor and the shaft's round side.
  const Patch& floor = patch_at({0, 7, 30});
  const Patch& round_side = patch_at({0, -10, 30});
  EXPECT_EQ(floor.pair, round_side.pair);
  EXPECT_NE(&floor, &round_side);
}

// The single edits judged by the second look get a few trials; when they
// leave something, those judged as the rounds are start from the same state
// with the trials left. Together they keep to the limit.
TEST(RepairSecondLook, TheEditsJudgedEitherWayShareTheTrialLimit) {
  const SurfaceMesh shaft = data_part("keyed_shaft_small.stl");
  const AffineMap phi = symmetry_breaking_map(shaft);
  for (const int limit : {4, 6}) {
    RepairOptions options;
    options.polish.max_trials = limit;
    std::vector<std::string> notes;
    options.note = [&notes](const std::string& line) { notes.push_back(line); };
    auto r = sort_with_repairs(shaft, shaft, phi, options, {}, {});
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_GE(r->info.second_look_before_polish, 1) << limit;
    // Each polish that looked both ways: "... the edits judged by it: N
    // trials, judged without: M trials, ...".
    int looked = 0;
    for (const std::string& note : notes) {
      const std::size_t at = note.find("judged by it: ");
      if (at == std::string::npos) continue;
      ++looked;
      const int by_look = std::stoi(note.substr(at + 14));
      const std::size_t w = note.find("judged without: ");
      ASSERT_NE(w, std::string::npos) << note;
      const int without = std::stoi(note.substr(w + 16));
      EXPECT_EQ(by_look, (limit + 1) / 2) << note;
      EXPECT_EQ(by_look + without, limit) << note;
    }
    EXPECT_GE(looked, 1) << limit;
    EXPECT_GT(degeneracy_score(r->sorting).structural, 0) << limit;
  }
}

// The heatsink's fin keeps its captive patch whichever way its facing is
// read: the second look runs and its sorting is dropped.
TEST(RepairSecondLook, DroppedWhenItPairsNothingMore) {
  const SurfaceMesh fin = data_part("fin_small.stl");
  auto r = repair(fin, 0);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->sorting.degeneracies.at("captive_patches"), 1);
  EXPECT_TRUE(r->info.second_look_ran);
  EXPECT_FALSE(r->info.second_look_handed_on);
  const Sorting fresh = sort_tets(r->tets, apply_forward(symmetry_breaking_map(fin), r->surface));
  EXPECT_EQ(r->sorting.triangle_patch, fresh.triangle_patch);
}

// A clean result needs no second look.
TEST(RepairSecondLook, CleanPartsGetNone) {
  const SurfaceMesh plate = data_part("plate_holes_small.stl");
  auto r = repair(plate, 128);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->sorting.degeneracies.at("captive_patches"), 0);
  EXPECT_FALSE(r->info.second_look_ran);
}

}  // namespace
}  // namespace hexsort
