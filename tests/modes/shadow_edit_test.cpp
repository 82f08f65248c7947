// The shadow_edit mode's geometry (edit_core.h) under random drags:
//   - seeded drags on 5_2 with preserve_type: after every accepted one the Jones
//     polynomial is 5_2's and no two non-adjacent segments are closer than the bead radius;
//   - seeded drags on the spun trefoil with preserve_embedding: after every accepted
//     one the host's embedding check says embedded;
//   - the falloff is smooth and the neighbourhoods follow arc length and mesh rings.
#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include <core/proximity.h>
#include <core/surface_intersections.h>

#include "edit_core.h"
#include "knot_curves.h"
#include "knot_name.h"
#include "plugin_geometry.h"

namespace sb::shadow_edit {
namespace {

// Drag counts. 5_2: each accepted drag checked for the bead radius and no passage (the
// moved segments only), the Jones polynomial every kJonesEvery and at the end (about 2 s
// of CPU under ASan for 10,000); the spun trefoil's full embedding check per drag keeps
// it at 40.
constexpr int kDrags52 = 10000;
constexpr int kJonesEvery = 250;
constexpr int kDragsSpun = 40;
constexpr double kPull = 0.1;

TEST(falloff, is_one_at_the_grab_zero_at_the_radius_and_decreasing) {
  EXPECT_EQ(falloff(0, 1), 1.0);
  EXPECT_EQ(falloff(1, 1), 0.0);
  EXPECT_EQ(falloff(2, 1), 0.0);
  double last = 1;
  for (double d = 0.01; d < 1; d += 0.01) {
    EXPECT_LT(falloff(d, 1), last);
    last = falloff(d, 1);
  }
  EXPECT_NEAR((falloff(1e-6, 1) - 1) / 1e-6, 0.0, 1e-4);  // flat at the grab
  EXPECT_NEAR(falloff(1 - 1e-6, 1) / 1e-6, 0.0, 1e-4);     // and at the radius
}

TEST(curve_neighbourhood, follows_arc_length_both_ways_and_wraps_on_closed_curves) {
  std::vector<double> pts;
  for (int i = 0; i < 20; ++i) pts.insert(pts.end(), {double(i), 0, 0});
  const Neighbourhood open = curve_neighbourhood(pts, 3, false, 1, 3.5);
  EXPECT_EQ(open.indices.size(), 5u);  // 1, 0 and 2, 3, 4
  std::vector<double> ring;  // 20 points 1 apart (in chord length) around a circle
  const double rad = 0.5 / std::sin(M_PI / 20);
  for (int i = 0; i < 20; ++i) ring.insert(ring.end(), {rad * std::cos(2 * M_PI * i / 20), rad * std::sin(2 * M_PI * i / 20), 0});
  const Neighbourhood closed = curve_neighbourhood(ring, 3, true, 0, 3.5);
  EXPECT_NE(std::find(closed.indices.begin(), closed.indices.end(), 19u), closed.indices.end());
  EXPECT_EQ(closed.indices.size(), 7u);
}

// Checked after every accepted drag, independently of the editor (brute force over the
// moved segments, not its grid): no two non-adjacent segments closer than the bead radius,
// and no strand passed through another while the beads moved linearly. The second is the
// invariant the knot type rests on: every point of segment a moved at most M_a (its
// larger bead move), so |a(s) - b(s)| >= d_after - (M_a + M_b) and >= d_before - (M_a +
// M_b) along the way, and it stays positive when d_before + d_after > M_a + M_b (one of
// the two exceeds half of it). A move for which that holds for every pair is an isotopy,
// so the knot type, and its Jones polynomial, cannot change: the full Jones computation
// every kJonesEvery drags and at the end confirms it end to end.
//
// Pairs whose bounding spheres (midpoint, half length) are far apart both before and after
// are skipped: the sphere gap bounds the distance from below, so when it already clears
// the radius and the passage test, the exact distances would too.
::testing::AssertionResult moved_segments_keep_apart(const std::vector<double>& before,
                                                      const std::vector<double>& after, double radius) {
  const size_t n = before.size() / 3;
  std::vector<double> move(n, 0.0), mid0(3 * n), mid1(3 * n), half0(n), half1(n);
  std::vector<uint32_t> moved;
  auto len = [](const double* a, const double* b) {
    return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
  };
  for (size_t v = 0; v < n; ++v) {
    move[v] = len(&before[v * 3], &after[v * 3]);
    const size_t w = (v + 1) % n;
    for (int t = 0; t < 3; ++t) {
      mid0[3 * v + t] = 0.5 * (before[3 * v + t] + before[3 * w + t]);
      mid1[3 * v + t] = 0.5 * (after[3 * v + t] + after[3 * w + t]);
    }
    half0[v] = 0.5 * len(&before[v * 3], &before[w * 3]);
    half1[v] = 0.5 * len(&after[v * 3], &after[w * 3]);
  }
  for (size_t s = 0; s < n; ++s)
    if (move[s] > 0 || move[(s + 1) % n] > 0) moved.push_back(uint32_t(s));
  for (uint32_t a : moved)
    for (size_t b = 0; b < n; ++b) {
      const size_t gap = (b + n - a) % n;
      if (gap <= 1 || gap == n - 1) continue;  // the segment itself and its neighbours
      const uint32_t a1 = uint32_t((a + 1) % n), b1 = uint32_t((b + 1) % n);
      const double m = std::max(move[a], move[a1]) + std::max(move[b], move[b1]);
      const double low0 = len(&mid0[3 * a], &mid0[3 * b]) - half0[a] - half0[b];
      const double low1 = len(&mid1[3 * a], &mid1[3 * b]) - half1[a] - half1[b];
      if (low1 > radius * (1 + 1e-9) && low0 + low1 > m * (1 + 1e-9) + 1e-12) continue;
      const double d1 = core::closest_points_segment_segment(&after[a * 3], &after[a1 * 3], &after[b * 3], &after[b1 * 3], 3).distance;
      const double d0 = core::closest_points_segment_segment(&before[a * 3], &before[a1 * 3], &before[b * 3], &before[b1 * 3], 3).distance;
      if (d1 < radius * (1 - 1e-12))
        return ::testing::AssertionFailure() << "segments " << a << " and " << b << " at " << d1 << " < bead radius " << radius;
      if (!(d0 + d1 > m))
        return ::testing::AssertionFailure() << "segments " << a << " and " << b << " may have passed: " << d0 << " + " << d1 << " <= " << m;
    }
  return ::testing::AssertionSuccess();
}

TEST(shadow_edit, seeded_drags_on_5_2_with_preserve_type_keep_5_2_and_the_bead_radius) {
  std::vector<double> pts;
  std::string error;
  ASSERT_TRUE(sb::knots::knot_curve("5_2", false, 48, &pts, &error)) << error;
  core::BeadChain chain{3, true, pts};
  const double radius = 0.9 * core::min_nonadjacent_distance(chain);
  const auto start = sb::test::knot_type(pts, 3);
  ASSERT_EQ(start.name, "5_2");
  CurveEditor ed(3, true, pts, radius);
  std::mt19937 rng(52);
  std::uniform_int_distribution<uint32_t> bead(0, chain.size() - 1);
  std::normal_distribution<double> step(0, 0.12);
  std::uniform_real_distribution<double> reach(0, 1.0);
  int accepted = 0;
  std::vector<double> last = pts;
  for (int k = 0; k < kDrags52; ++k) {
    // In the shadow plane with the depth fixed, or (one in four) along the shadow ray; each
    // drag also pulls the bead a tenth of the way back to where it started, so the curve
    // wanders about 5_2's shape instead of diffusing without bound (an unbounded random
    // walk of 10,000 drags tangles the 48 beads into a diagram of some 60 crossings, whose
    // Jones polynomial alone then takes minutes). Pulls across a strand are refused too.
    const uint32_t i = bead(rng);
    double d[3] = {step(rng), step(rng), 0};
    if (k % 4 == 3) d[0] = d[1] = 0, d[2] = step(rng);
    for (int t = 0; t < 3; ++t)
      if (d[t] != 0) d[t] += kPull * (pts[3 * i + t] - ed.points()[3 * i + t]);
    if (!ed.drag(i, d, reach(rng), true)) {
      ASSERT_EQ(ed.points(), last) << "a refused drag moved something";
      continue;
    }
    ++accepted;
    ASSERT_TRUE(moved_segments_keep_apart(last, ed.points(), radius)) << "drag " << k;
    last = ed.points();
    if (accepted % kJonesEvery == 0 || k + 1 == kDrags52) {
      const auto now = sb::test::knot_type(ed.points(), 3);
      ASSERT_EQ(now.jones, start.jones) << "drag " << k << ": " << now.error;
    }
  }
  chain.points = ed.points();
  EXPECT_GE(core::min_nonadjacent_distance(chain), radius * (1 - 1e-12));
  EXPECT_EQ(sb::test::knot_type(ed.points(), 3).name, "5_2");
  EXPECT_GT(accepted, kDrags52 / 5);
  EXPECT_GT(ed.refused(), uint32_t(kDrags52 / 100));  // the rule did hold strands back
}

TEST(shadow_edit, without_preserve_type_random_drags_do_change_the_knot) {
  // The control: the same kind of drags unchecked soon leave 5_2.
  std::vector<double> pts;
  std::string error;
  ASSERT_TRUE(sb::knots::knot_curve("5_2", false, 48, &pts, &error)) << error;
  const auto start = sb::test::knot_type(pts, 3);
  CurveEditor ed(3, true, pts, 0.01);
  std::mt19937 rng(53);
  std::uniform_int_distribution<uint32_t> bead(0, 47);
  std::normal_distribution<double> step(0, 0.5);
  bool changed = false;
  for (int k = 0; k < 400 && !changed; ++k) {
    double d[3] = {step(rng), step(rng), step(rng)};
    ed.drag(bead(rng), d, 0.5, false);
    const auto now = sb::test::knot_type(ed.points(), 3);
    changed = !now.error.empty() || now.jones != start.jones;
  }
  EXPECT_TRUE(changed);
}

core::Surface with_positions(core::Surface s, const std::vector<double>& p4) {
  for (size_t v = 0; v < s.positions.size(); ++v) s.positions[v] = glm::dvec4(p4[4 * v], p4[4 * v + 1], p4[4 * v + 2], p4[4 * v + 3]);
  return s;
}

TEST(shadow_edit, seeded_drags_on_the_spun_trefoil_with_preserve_embedding_stay_embedded) {
  const auto surface = sb::test::spun_trefoil(5, 24);
  ASSERT_TRUE(core::check_embedded_r4(*surface).embedded);
  std::vector<double> p4;
  for (const auto& p : surface->positions) p4.insert(p4.end(), {p.x, p.y, p.z, p.w});
  std::vector<uint32_t> tris;
  for (const auto& t : surface->triangles) tris.insert(tris.end(), {t.x, t.y, t.z});
  SurfaceEditor ed(p4, tris, 1e-3);
  std::mt19937 rng(31);
  std::uniform_int_distribution<uint32_t> vertex(0, uint32_t(surface->positions.size() - 1));
  std::uniform_int_distribution<uint32_t> rings(0, 3);
  std::normal_distribution<double> step(0, 0.08);
  int accepted = 0;
  for (int k = 0; k < kDragsSpun; ++k) {
    const double d[4] = {step(rng), step(rng), step(rng), step(rng)};
    if (!ed.drag(vertex(rng), d, rings(rng), true)) continue;
    ++accepted;
    const auto check = core::check_embedded_r4(with_positions(*surface, ed.positions()));
    ASSERT_TRUE(check.embedded) << "drag " << k << ": " << check.problem;
  }
  EXPECT_GT(accepted, kDragsSpun / 4);
  EXPECT_GT(ed.refused(), 0u);
}

}  // namespace
}  // namespace sb::shadow_edit
