// The bead model: the no-passage rule refuses a strand through another and lets the rest
// move; relaxing catalogue knots (5_2, 8_18) keeps their names while the energy falls;
// random moves checked by the rule never bring non-adjacent segments within the radius;
// the grid finds what brute force finds; an edited chain's kept broad phase decides as the
// full check does, drift included; bad chains and parameters are refused with a reason.
#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include <core/bead_relax.h>
#include <core/proximity.h>

#include "knot_curves.h"
#include "knot_name.h"

namespace sb::core {
namespace {

BeadChain catalogue_knot(const std::string& name, uint32_t beads) {
  BeadChain c;
  std::string error;
  EXPECT_TRUE(sb::knots::knot_curve(name, false, beads, &c.points, &error)) << error;
  return c;
}

TEST(no_passage, a_strand_moved_through_another_is_refused_and_frozen) {
  // Segment 0 along x at z = 0; segment 2 along y at z = 1, to be moved to z = -1.
  const std::vector<double> before = {-1, 0, 0, 1, 0, 0, 0, -1, 1, 0, 1, 1};
  std::vector<double> after = before;
  after[8] = after[11] = -1;
  NoPassage np;
  const auto refused = np.check(3, false, 4, before.data(), after.data(), {2, 3}, 0.1, false);
  EXPECT_FALSE(refused.allowed);
  EXPECT_EQ(refused.segment_a + refused.segment_b, 2u);
  const auto frozen = np.check(3, false, 4, before.data(), after.data(), {2, 3}, 0.1, true);
  EXPECT_TRUE(frozen.allowed);
  EXPECT_EQ(frozen.frozen, 2u);
  EXPECT_EQ(after, before);
  // The same strand lowered only to z = 0.5 passes nothing.
  after[8] = after[11] = 0.5;
  EXPECT_TRUE(np.check(3, false, 4, before.data(), after.data(), {2, 3}, 0.1, false).allowed);
  // ... but to z = 0.05 it would come within the radius.
  after[8] = after[11] = 0.05;
  EXPECT_FALSE(np.check(3, false, 4, before.data(), after.data(), {2, 3}, 0.1, false).allowed);
}

TEST(no_passage, random_checked_moves_keep_the_radius_and_the_knot_type) {
  BeadChain c = catalogue_knot("5_2", 60);
  const double radius = 0.9 * min_nonadjacent_distance(c);
  ASSERT_GT(radius, 0);
  const std::string start = sb::test::knot_type(c.points, 3).name;
  ASSERT_EQ(start, "5_2");
  std::mt19937 rng(5);
  std::uniform_int_distribution<uint32_t> bead(0, c.size() - 1);
  std::normal_distribution<double> step(0, 0.15);
  NoPassage np;
  int accepted = 0;
  for (int k = 0; k < 600; ++k) {
    std::vector<double> after = c.points;
    const uint32_t i = bead(rng);
    for (int t = 0; t < 3; ++t) after[3 * i + t] += step(rng);
    if (!np.check(3, true, c.size(), c.points.data(), after.data(), {i}, radius, false).allowed) continue;
    ++accepted;
    c.points = after;
    ASSERT_GE(min_nonadjacent_distance(c), radius * (1 - 1e-12)) << "move " << k;
    if (k % 20 == 0) {
      ASSERT_EQ(sb::test::knot_type(c.points, 3).name, "5_2") << "move " << k;
    }
  }
  EXPECT_GT(accepted, 100);  // the rule refuses what passes, not everything
  EXPECT_EQ(sb::test::knot_type(c.points, 3).name, "5_2");
}

TEST(hash_grid, near_and_pairs_report_every_item_within_a_cell_as_brute_force_finds) {
  std::mt19937 rng(11);
  for (uint32_t dim : {2u, 3u, 4u}) {
    std::uniform_real_distribution<double> u(-3, 3);
    std::vector<double> c(300 * dim);
    for (double& x : c) x = u(rng);
    for (double cell : {0.2, 0.7, 5.0}) {
      HashGrid g;
      g.build(c.data(), 300, dim, cell);
      auto d = [&](const double* a, const double* b) {
        double s = 0;
        for (uint32_t t = 0; t < dim; ++t) s += (a[t] - b[t]) * (a[t] - b[t]);
        return std::sqrt(s);
      };
      std::vector<int> seen(300 * 300, 0);
      g.pairs([&](uint32_t i, uint32_t j) { ++seen[std::min(i, j) * 300 + std::max(i, j)]; });
      for (uint32_t i = 0; i < 300; ++i) {
        std::vector<int> found(300, 0);
        g.near(&c[i * dim], [&](uint32_t j) { ++found[j]; });
        for (uint32_t j = 0; j < 300; ++j) {
          ASSERT_LE(found[j], 1) << "reported twice";
          if (d(&c[i * dim], &c[j * dim]) <= cell) {
            ASSERT_EQ(found[j], 1) << "dim " << dim << " cell " << cell << ": " << i << " misses " << j;
            if (j > i) {
              ASSERT_EQ(seen[i * 300 + j], 1) << "pairs misses " << i << ", " << j;
            }
          }
          if (j > i) {
            ASSERT_LE(seen[i * 300 + j], 1) << "pair reported twice";
          }
        }
      }
    }
  }
  // Far out or not finite: everything in one cell, still each item once.
  std::vector<double> far = {0, 0, 0, 1e300, 0, 0, NAN, 1, 2};
  HashGrid g;
  g.build(far.data(), 3, 3, 1.0);
  int n = 0;
  g.near(far.data(), [&](uint32_t) { ++n; });
  EXPECT_EQ(n, 3);
}

TEST(editable_chain, decides_every_move_as_the_full_check_does_and_rarely_rebuilds) {
  // Windows of a 200-bead 5_2 dragged at random (small and now and then large moves):
  // the incremental broad phase must allow and refuse exactly what the full check does.
  BeadChain c = catalogue_knot("5_2", 200);
  const double radius = 0.9 * min_nonadjacent_distance(c);
  EditableChain ed;
  ed.reset(3, true, c.points, radius);
  NoPassage full;
  std::mt19937 rng(21);
  std::uniform_int_distribution<uint32_t> bead(0, 199), width(1, 9);
  std::normal_distribution<double> small(0, 0.05), large(0, 0.6);
  int allowed = 0, refused = 0;
  const int moves = 1500;
  for (int k = 0; k < moves; ++k) {
    const uint32_t i0 = bead(rng), w = width(rng);
    const bool big = k % 50 == 49;
    double d[3];
    for (double& x : d) x = big ? large(rng) : small(rng);
    std::vector<uint32_t> beads;
    std::vector<double> to;
    for (uint32_t q = 0; q < w; ++q) {
      const uint32_t i = (i0 + q) % 200;
      beads.push_back(i);
      for (int t = 0; t < 3; ++t) to.push_back(ed.points()[3 * i + t] + d[t]);
    }
    std::vector<double> after = ed.points();
    for (uint32_t q = 0; q < w; ++q)
      for (int t = 0; t < 3; ++t) after[3 * beads[q] + t] = to[3 * q + t];
    const bool want = full.check(3, true, 200, ed.points().data(), after.data(), beads, radius, false).allowed;
    const std::vector<double> before = ed.points();
    const bool got = ed.move(beads.data(), w, to.data(), true).allowed;
    ASSERT_EQ(got, want) << "move " << k;
    ASSERT_EQ(ed.points(), got ? after : before) << "move " << k;
    (got ? allowed : refused) += 1;
  }
  EXPECT_GT(allowed, moves / 4);
  EXPECT_GT(refused, moves / 100);
  EXPECT_LT(ed.grid_builds(), uint32_t(moves / 10)) << "the broad phase is rebuilt nearly every move";
  // Out of range and non-finite moves are refused and change nothing.
  const std::vector<double> before = ed.points();
  const uint32_t out = 200;
  const double p3[3] = {0, 0, 0}, nan3[3] = {NAN, 0, 0};
  const uint32_t one = 3;
  EXPECT_FALSE(ed.move(&out, 1, p3, true).allowed);
  EXPECT_FALSE(ed.move(&one, 1, nan3, true).allowed);
  EXPECT_FALSE(ed.move(&one, 1, nan3, false).allowed);
  EXPECT_EQ(ed.points(), before);
  // A chain with a non-finite coordinate refuses every checked move; unchecked ones apply.
  std::vector<double> bad = before;
  bad[7] = NAN;
  ed.reset(3, true, bad, radius);
  EXPECT_FALSE(ed.move(&one, 1, p3, true).allowed);
  EXPECT_TRUE(ed.move(&one, 1, p3, false).allowed);
  EXPECT_EQ(ed.points()[9], 0.0);
}

TEST(editable_chain, a_window_dragged_far_in_small_steps_still_stops_a_strand_moved_onto_it) {
  // A 10 by 2 rectangle, beads 0.1 apart: a smooth bump of its bottom (W, beads 20-80) is
  // raised to y = 1 in 50 small moves, then one of its top (T, beads 140-200) lowered in
  // small moves towards and past W. The broad phase must follow W's drift (its segments
  // barely stretch, so only the drift can tell), or T would be let through it.
  std::vector<double> pts;
  for (int i = 0; i <= 100; ++i) pts.insert(pts.end(), {0.1 * i, 0, 0});
  for (int i = 1; i < 20; ++i) pts.insert(pts.end(), {10, 0.1 * i, 0});
  for (int i = 0; i <= 100; ++i) pts.insert(pts.end(), {10 - 0.1 * i, 2, 0});
  for (int i = 1; i < 20; ++i) pts.insert(pts.end(), {0, 2 - 0.1 * i, 0});
  const uint32_t n = uint32_t(pts.size() / 3);
  const double radius = 0.05;
  EditableChain ed;
  ed.reset(3, true, pts, radius);
  NoPassage full;
  auto drag = [&](uint32_t first, uint32_t last, double dy) {
    std::vector<uint32_t> beads;
    std::vector<double> to;
    std::vector<double> after = ed.points();
    for (uint32_t i = first + 1; i < last; ++i) {
      const double x = (2.0 * i - first - last) / (last - first), w = (1 - x * x) * (1 - x * x);
      beads.push_back(i);
      after[3 * i + 1] += w * dy;
      to.insert(to.end(), {after[3 * i], after[3 * i + 1], after[3 * i + 2]});
    }
    const bool want = full.check(3, true, n, ed.points().data(), after.data(), beads, radius, false).allowed;
    const bool got = ed.move(beads.data(), uint32_t(beads.size()), to.data(), true).allowed;
    EXPECT_EQ(got, want);
    return got;
  };
  for (int k = 0; k < 50; ++k) ASSERT_TRUE(drag(20, 80, 0.02)) << "raising W, move " << k;
  int lowered = 0;
  for (int k = 0; k < 60; ++k) lowered += drag(140, 200, -0.02);
  EXPECT_LT(lowered, 60) << "T passed through W";
  EXPECT_GT(ed.points()[3 * 170 + 1], 1.0 + radius);
  BeadChain c{3, true, ed.points()};
  EXPECT_GE(min_nonadjacent_distance(c), radius * (1 - 1e-12));
}

void relax_keeps_name(const std::string& name, uint32_t beads, int steps) {
  BeadChain c = catalogue_knot(name, beads);
  const auto before = sb::test::knot_type(c.points, 3);
  ASSERT_EQ(before.name, name) << before.error;
  BeadRelaxer r(c);
  ASSERT_TRUE(r.error().empty()) << r.error();
  const double e0 = r.energy().total();
  double last = e0, moved = 0;
  uint32_t accepted = 0;
  for (int k = 0; k < steps; ++k) {
    const auto s = r.step();
    EXPECT_LE(s.energy, last + 1e-12 * std::abs(last)) << "step " << k;
    last = s.energy;
    accepted += s.accepted;
  }
  for (size_t i = 0; i < c.points.size(); i += 3)
    moved = std::max(moved, std::hypot(r.chain().points[i] - c.points[i], r.chain().points[i + 1] - c.points[i + 1],
                                       r.chain().points[i + 2] - c.points[i + 2]));
  EXPECT_LT(r.energy().total(), 0.9 * e0) << name;
  EXPECT_GT(accepted, uint32_t(steps / 2));
  EXPECT_GT(moved, r.params().rest_length) << "the knot barely moved";
  EXPECT_GT(min_nonadjacent_distance(r.chain()), 0);
  const auto after = sb::test::knot_type(r.chain().points, 3);
  EXPECT_EQ(after.name, name) << after.error;
  EXPECT_EQ(after.mirror, before.mirror);
}

TEST(bead_relax, relaxing_5_2_keeps_its_name_and_lowers_the_energy) { relax_keeps_name("5_2", 100, 400); }
TEST(bead_relax, relaxing_8_18_keeps_its_name_and_lowers_the_energy) { relax_keeps_name("8_18", 160, 400); }

TEST(bead_relax, a_curve_in_r4_relaxes_without_touching_itself) {
  BeadChain c;
  c.dim = 4;
  const int n = 80;
  for (int i = 0; i < n; ++i) {  // a wobbly loop in R^4
    const double t = 2 * M_PI * i / n;
    for (double v : {std::cos(t), std::sin(t), 0.3 * std::cos(3 * t), 0.3 * std::sin(5 * t)}) c.points.push_back(v);
  }
  BeadRelaxer r(c);
  ASSERT_TRUE(r.error().empty());
  const double e0 = r.energy().total();
  for (int k = 0; k < 200; ++k) r.step();
  EXPECT_LT(r.energy().total(), e0);
  EXPECT_GT(min_nonadjacent_distance(r.chain()), 0);
}

TEST(bead_relax, bad_chains_and_parameters_are_refused_with_a_reason) {
  BeadChain c = catalogue_knot("3_1", 40);
  BeadChain nan = c;
  nan.points[7] = NAN;
  EXPECT_NE(BeadRelaxer(nan).error().find("not finite"), std::string::npos);
  BeadChain dup = c;
  for (int t = 0; t < 3; ++t) dup.points[3 + t] = dup.points[t];
  EXPECT_NE(BeadRelaxer(dup).error().find("coincide"), std::string::npos);
  BeadChain few = c;
  few.points.resize(9);
  EXPECT_NE(BeadRelaxer(few).error().find("too few"), std::string::npos);
  BeadChain odd = c;
  odd.points.pop_back();
  EXPECT_FALSE(BeadRelaxer(odd).error().empty());
  BeadChain one = c;
  one.dim = 1;
  EXPECT_NE(BeadRelaxer(one).error().find("dimension"), std::string::npos);
  BeadParams p;
  p.d_max = -1;
  BeadRelaxer bad(c, p);
  EXPECT_FALSE(bad.error().empty());
  const auto s = bad.step();  // does nothing
  EXPECT_FALSE(s.accepted);
}

}  // namespace
}  // namespace sb::core
