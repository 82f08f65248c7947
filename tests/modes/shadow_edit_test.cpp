// The shadow_edit mode's geometry (edit_core.h) under random drags:
//   - seeded drags on 5_2 with preserve_type: after every accepted one the Jones
//     polynomial is 5_2's and no two non-adjacent segments are closer than the bead radius;
//   - seeded drags on the spun trefoil with preserve_embedding: after every accepted
//     one the host's embedding check says embedded;
//   - the surface editor's kept broad phase decides as a fresh editor does, and follows
//     the drift of what it moved;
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
// moved segments only), the Jones polynomial every kJonesEvery and at the end. The spun
// trefoil: each accepted drag checked for the moved triangles, the full embedding check
// every kFullCheckEvery and at the end. A few seconds of CPU each under ASan.
constexpr int kDrags52 = 10000;
constexpr int kJonesEvery = 250;
constexpr int kDragsSpun = 2000;
constexpr int kFullCheckEvery = 500;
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

// Checked after every accepted drag, independently of the editor (the host's own 4D
// triangle test, a grid of the centroids after the drag built afresh): every triangle
// with a moved vertex is more than kApart from every triangle sharing no vertex with it.
// That suffices for the embedding after every drag, by induction: a pair with no moved
// triangle has the distance it had, which the check before (or the full check at the
// start) found above kApart; so after each drag all non-adjacent pairs are more than
// kApart apart, which is more than the full check's tolerance (1e-9 of the bounding
// box's diagonal, asserted below 1e-6 too). The full check every kFullCheckEvery drags
// and at the end confirms it end to end, through its own broad phase.
constexpr double kApart = 1e-6;

::testing::AssertionResult moved_triangles_keep_apart(const std::vector<double>& before, const std::vector<double>& after,
                                                       const std::vector<uint32_t>& tris,
                                                       const std::vector<std::vector<uint32_t>>& vertex_tris) {
  const size_t nv = after.size() / 4, nf = tris.size() / 3;
  auto P = [&](uint32_t v) { return glm::dvec4(after[4 * v], after[4 * v + 1], after[4 * v + 2], after[4 * v + 3]); };
  std::vector<uint8_t> moved(nf, 0);
  for (size_t v = 0; v < nv; ++v)
    if (!std::equal(&before[4 * v], &before[4 * v] + 4, &after[4 * v]))
      for (uint32_t f : vertex_tris[v]) moved[f] = 1;
  std::vector<double> centres(4 * nf), rads(nf, 0.0);
  double rad = 0;
  for (size_t f = 0; f < nf; ++f) {
    const glm::dvec4 c = (P(tris[3 * f]) + P(tris[3 * f + 1]) + P(tris[3 * f + 2])) / 3.0;
    for (int i = 0; i < 4; ++i) centres[4 * f + i] = c[i];
    for (int k = 0; k < 3; ++k) rads[f] = std::max(rads[f], glm::length(P(tris[3 * f + k]) - c));
    rad = std::max(rad, rads[f]);
  }
  // Triangles within kApart have centroids within 2 rad + kApart: in the 27 cells around.
  core::HashGrid grid;
  grid.build(centres.data(), uint32_t(nf), 4, 2 * rad + kApart);
  for (uint32_t a = 0; a < nf; ++a) {
    if (!moved[a]) continue;
    std::string fail;
    grid.near(&centres[4 * a], [&](uint32_t b) {
      if (!fail.empty() || b == a || (moved[b] && b < a)) return;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          if (tris[3 * a + i] == tris[3 * b + j]) return;
      // Bounding spheres apart, or apart along the line of their centroids (projection
      // shortens no distance): apart.
      double u[4], len = 0;
      for (int i = 0; i < 4; ++i) u[i] = centres[4 * b + i] - centres[4 * a + i], len += u[i] * u[i];
      len = std::sqrt(len);
      if (len > rads[a] + rads[b] + 2 * kApart) return;
      double hi_a = -INFINITY, lo_b = INFINITY;
      for (int k = 0; k < 3; ++k) {
        const double* x = &after[4 * tris[3 * a + k]];
        const double* y = &after[4 * tris[3 * b + k]];
        hi_a = std::max(hi_a, u[0] * x[0] + u[1] * x[1] + u[2] * x[2] + u[3] * x[3]);
        lo_b = std::min(lo_b, u[0] * y[0] + u[1] * y[1] + u[2] * y[2] + u[3] * y[3]);
      }
      if (len > 0 && (lo_b - hi_a) / len > 2 * kApart) return;
      if (core::triangles_intersect_r4(P(tris[3 * a]), P(tris[3 * a + 1]), P(tris[3 * a + 2]), P(tris[3 * b]),
                                       P(tris[3 * b + 1]), P(tris[3 * b + 2]), kApart))
        fail = "triangles " + std::to_string(a) + " and " + std::to_string(b) + " within " + std::to_string(kApart);
    });
    if (!fail.empty()) return ::testing::AssertionFailure() << fail;
  }
  return ::testing::AssertionSuccess();
}

core::Surface with_positions(core::Surface s, const std::vector<double>& p4) {
  for (size_t v = 0; v < s.positions.size(); ++v) s.positions[v] = glm::dvec4(p4[4 * v], p4[4 * v + 1], p4[4 * v + 2], p4[4 * v + 3]);
  return s;
}

TEST(shadow_edit, seeded_drags_on_the_spun_trefoil_with_preserve_embedding_stay_embedded) {
  const auto surface = sb::test::spun_trefoil(5, 24);
  const auto first = core::check_embedded_r4(*surface);
  ASSERT_TRUE(first.embedded);
  ASSERT_LT(first.tolerance, kApart);
  std::vector<double> p4;
  for (const auto& p : surface->positions) p4.insert(p4.end(), {p.x, p.y, p.z, p.w});
  std::vector<uint32_t> tris;
  for (const auto& t : surface->triangles) tris.insert(tris.end(), {t.x, t.y, t.z});
  std::vector<std::vector<uint32_t>> vertex_tris(surface->positions.size());
  for (uint32_t f = 0; f < tris.size() / 3; ++f)
    for (int k = 0; k < 3; ++k) vertex_tris[tris[3 * f + k]].push_back(f);
  SurfaceEditor ed(p4, tris, 1e-3);
  std::mt19937 rng(31);
  std::uniform_int_distribution<uint32_t> vertex(0, uint32_t(surface->positions.size() - 1));
  std::uniform_int_distribution<uint32_t> rings(0, 3);
  std::normal_distribution<double> step(0, 0.08);
  int accepted = 0;
  std::vector<double> last = p4;
  for (int k = 0; k < kDragsSpun; ++k) {
    // A pull back towards the start, as for 5_2, keeps the surface near its shape.
    const uint32_t v = vertex(rng);
    double d[4] = {step(rng), step(rng), step(rng), step(rng)};
    for (int i = 0; i < 4; ++i) d[i] += kPull * (p4[4 * v + i] - ed.positions()[4 * v + i]);
    if (!ed.drag(v, d, rings(rng), true)) {
      ASSERT_EQ(ed.positions(), last) << "a refused drag moved something";
      continue;
    }
    ++accepted;
    ASSERT_TRUE(moved_triangles_keep_apart(last, ed.positions(), tris, vertex_tris)) << "drag " << k;
    last = ed.positions();
    if (accepted % kFullCheckEvery == 0 || k + 1 == kDragsSpun) {
      const auto check = core::check_embedded_r4(with_positions(*surface, ed.positions()));
      ASSERT_TRUE(check.embedded) << "drag " << k << ": " << check.problem;
      ASSERT_LT(check.tolerance, kApart);
    }
  }
  EXPECT_GT(accepted, kDragsSpun / 4);
  EXPECT_GT(ed.refused(), 0u);
  EXPECT_LT(ed.grid_builds(), uint32_t(kDragsSpun / 4)) << "the editor's broad phase is rebuilt nearly every drag";
}

TEST(surface_editor, its_kept_broad_phase_decides_every_drag_as_a_fresh_editor_does) {
  // A fresh editor grids the mesh as it is now; the long-lived one has followed its drags.
  const auto surface = sb::test::spun_trefoil(12, 48);
  std::vector<double> p4;
  for (const auto& p : surface->positions) p4.insert(p4.end(), {p.x, p.y, p.z, p.w});
  std::vector<uint32_t> tris;
  for (const auto& t : surface->triangles) tris.insert(tris.end(), {t.x, t.y, t.z});
  SurfaceEditor ed(p4, tris, 1e-3);
  std::mt19937 rng(41);
  std::uniform_int_distribution<uint32_t> vertex(0, uint32_t(surface->positions.size() - 1));
  std::uniform_int_distribution<uint32_t> rings(0, 3);
  std::normal_distribution<double> step(0, 0.08);
  int accepted = 0, refused = 0;
  for (int k = 0; k < 120; ++k) {
    const uint32_t v = vertex(rng), r = rings(rng);
    double d[4] = {step(rng), step(rng), step(rng), step(rng)};
    if (k % 30 == 29)
      for (double& x : d) x *= 10;  // now and then a long drag: a coarser grid, later finer
    SurfaceEditor fresh(ed.positions(), tris, 1e-3);
    const bool want = fresh.drag(v, d, r, true);
    ASSERT_EQ(ed.drag(v, d, r, true), want) << "drag " << k;
    ASSERT_EQ(ed.positions(), fresh.positions()) << "drag " << k;
    (want ? accepted : refused) += 1;
  }
  EXPECT_GT(accepted, 12);
  EXPECT_GT(refused, 12);
  EXPECT_GT(ed.grid_builds(), 1u);  // the long drags made it rebuild
  EXPECT_LT(ed.grid_builds(), 100u);
}

TEST(surface_editor, a_bump_raised_in_small_drags_still_stops_a_sheet_pushed_onto_it) {
  // Two parallel 31 by 31 sheets in R^4, z = 0 and z = 1: a wide bump of the first is
  // raised in small drags to z = 0.9, then one of the second lowered in small drags
  // towards and past it. The bump's triangles barely stretch, so only its drift can tell
  // the kept broad phase (a grid over x, y, z) that they moved: it must follow it, or the
  // sheets would pass.
  std::vector<double> p4;
  std::vector<uint32_t> tris;
  for (int sheet = 0; sheet < 2; ++sheet) {
    const uint32_t base = uint32_t(p4.size() / 4);
    for (int j = 0; j < 31; ++j)
      for (int i = 0; i < 31; ++i) p4.insert(p4.end(), {0.1 * i, 0.1 * j, double(sheet), 0.0});
    for (uint32_t j = 0; j < 30; ++j)
      for (uint32_t i = 0; i < 30; ++i) {
        const uint32_t v = base + 31 * j + i;
        tris.insert(tris.end(), {v, v + 1, v + 32, v, v + 32, v + 31});
      }
  }
  SurfaceEditor ed(p4, tris, 1e-3);
  const uint32_t centre_a = 31 * 15 + 15, centre_b = 961 + centre_a;
  const double up[4] = {0, 0, 0.02, 0}, down[4] = {0, 0, -0.02, 0};
  for (int k = 0; k < 45; ++k) ASSERT_TRUE(ed.drag(centre_a, up, 15, true)) << "raising, drag " << k;
  int lowered = 0;
  for (int k = 0; k < 40; ++k) {
    SurfaceEditor fresh(ed.positions(), tris, 1e-3);
    const bool want = fresh.drag(centre_b, down, 15, true);
    ASSERT_EQ(ed.drag(centre_b, down, 15, true), want) << "lowering, drag " << k;
    lowered += want;
  }
  EXPECT_LT(lowered, 40) << "the sheets passed";
  EXPECT_GT(ed.positions()[4 * centre_b + 2], ed.positions()[4 * centre_a + 2]);
  core::Surface s;
  for (size_t v = 0; v < p4.size() / 4; ++v)
    s.positions.emplace_back(ed.positions()[4 * v], ed.positions()[4 * v + 1], ed.positions()[4 * v + 2], ed.positions()[4 * v + 3]);
  for (size_t f = 0; f < tris.size(); f += 3) s.triangles.emplace_back(tris[f], tris[f + 1], tris[f + 2]);
  EXPECT_TRUE(core::check_embedded_r4(s).embedded);
}

}  // namespace
}  // namespace sb::shadow_edit
