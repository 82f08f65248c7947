// Tests of host/core/derived_data.h: each derived fact is computed once for what it depends
// on, however many consumers ask, and equals the direct computation.
#include "core/derived_data.h"

#include <atomic>
#include <cmath>
#include <thread>

#include <gtest/gtest.h>

#include "core/shadow_frame.h"

#include "clifford_torus.h"

namespace sb::core {
namespace {

std::shared_ptr<const Curve> trefoil(int n = 150) {
  auto c = std::make_shared<Curve>();
  c->closed = true;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * M_PI * i / n;
    c->positions.push_back({std::sin(t) + 2 * std::sin(2 * t), std::cos(t) - 2 * std::cos(2 * t), -std::sin(3 * t), 0.3});
  }
  return c;
}

View4 turned(double a) {
  View4 v;
  v.rotation = so4_from_angles({0.3 + a, 0.7, -0.4, 1.1 - a, 0.2, -0.9});
  return v;
}

std::unique_ptr<const ShadowFrame> frame_of(uint64_t g, const std::vector<ShadowItemData>& items, const View4& v) {
  return std::make_unique<const ShadowFrame>(g, v, items);
}

void expect_same_curves(const std::vector<ShadowCurve>& got, const std::vector<ShadowCurve>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t c = 0; c < want.size(); ++c) {
    EXPECT_EQ(got[c].points, want[c].points);
    EXPECT_EQ(got[c].near_face, want[c].near_face);
    EXPECT_EQ(got[c].far_face, want[c].far_face);
  }
}

// Frames of one curve under one view (a republish, the exchange's next frame) and the
// other consumers (--info, the UI's summary) share one analysis: the frame's crossings and
// the diagram are the direct analysis's. A new view is analysed once more.
TEST(DerivedData, the_knot_analysis_of_one_geometry_and_view_runs_once_for_every_consumer) {
  DerivedData& d = derived_data();
  const auto c = trefoil();
  const View4 v = turned(0.1);
  const auto before = d.counts();
  std::vector<ShadowItemData> items{{nullptr, c, nullptr, nullptr}};
  const auto f1 = frame_of(1, items, v), f2 = frame_of(2, items, v);
  const auto a = d.knot_analysis({c}, v);
  const auto inv = d.knot_invariants({c}, v);
  const auto inv_again = d.knot_invariants({c}, v);
  EXPECT_EQ(d.knot_analysis({c}, v), a);
  EXPECT_EQ(inv_again, inv);
  EXPECT_EQ(d.counts().knot_analyses - before.knot_analyses, 1u);
  EXPECT_EQ(d.counts().knot_invariants - before.knot_invariants, 1u);

  std::string error;
  const auto direct = knots::analyse({c.get()}, v, &error);
  ASSERT_TRUE(direct) << error;
  ASSERT_TRUE(a->diagram);
  EXPECT_EQ(a->diagram->pd, direct->pd);
  EXPECT_EQ(a->diagram->gauss, direct->gauss);
  EXPECT_EQ(a->diagram->writhe, direct->writhe);
  EXPECT_EQ(a->diagram->crossings.size(), 3u);
  ASSERT_EQ(f1->crossings().size(), direct->crossings.size());
  for (size_t i = 0; i < direct->crossings.size(); ++i) {
    EXPECT_EQ(f1->crossings()[i].over_segment, direct->crossings[i].over_segment);
    EXPECT_EQ(f1->crossings()[i].sign, direct->crossings[i].sign);
    EXPECT_EQ(f2->crossings()[i].over_t, direct->crossings[i].over_t);
  }
  ASSERT_TRUE(inv);
  EXPECT_EQ(inv->jones, knots::jones(*direct));
  ASSERT_TRUE(inv->alexander);
  EXPECT_EQ(*inv->alexander, knots::alexander(*direct));

  const auto f3 = frame_of(3, items, turned(0.2));
  EXPECT_EQ(d.counts().knot_analyses - before.knot_analyses, 2u);
  // A new geometry (the same points, another object) is another key.
  const auto c2 = std::make_shared<const Curve>(*c);
  d.knot_analysis({c2}, v);
  EXPECT_EQ(d.counts().knot_analyses - before.knot_analyses, 3u);
}

// The shadow curves of a surface under one view: the frame's, the crossing marks' and
// --info's are one computation, equal to shadow_self_intersections.
TEST(DerivedData, the_sheet_crossings_of_one_surface_and_view_are_computed_once) {
  DerivedData& d = derived_data();
  const auto s = clifford_torus(20);  // 800 triangles: the frame computes them at once
  const View4 v = turned(0.3);
  const auto before = d.counts();
  std::vector<ShadowItemData> items{{s, nullptr, nullptr, nullptr}};
  const auto f1 = frame_of(1, items, v), f2 = frame_of(2, items, v);
  const auto curves = d.shadow_curves(s, v);
  const auto x = d.sheet_crossings({s}, v);
  EXPECT_EQ(d.shadow_curves(s, v), curves);
  EXPECT_EQ(d.counts().shadow_curves - before.shadow_curves, 1u);
  EXPECT_EQ(d.counts().sheet_crossings - before.sheet_crossings, 1u);
  ASSERT_NE(f1->sheet_crossings(0), nullptr);
  EXPECT_EQ(f1->sheet_crossings(0), f2->sheet_crossings(0));
  EXPECT_EQ(f1->sheet_crossings(0), (*x)[0].get());
  const auto want = shadow_self_intersections(*s, v);
  ASSERT_FALSE(want.empty());
  expect_same_curves(*curves, want);
  expect_same_curves(f1->sheet_crossings(0)->curves, want);
}

// A surface too large for publishing gets its curves from the exchange's worker, which
// leaves them here: the marks and --info then take them, and a later frame of the same
// view has them from construction, with nothing computed again.
TEST(DerivedData, the_background_worker_computes_large_surfaces_once_for_everyone) {
  DerivedData& d = derived_data();
  const auto s = clifford_torus(60);  // 7200 triangles
  ASSERT_GT(s->triangles.size(), ShadowFrame::kSheetCrossingsMaxTriangles);
  const View4 v = turned(0.7);
  const auto before = d.counts();
  std::vector<ShadowItemData> items{{s, nullptr, nullptr, nullptr}};
  ShadowFrameExchange x;
  x.publish(frame_of(1, items, v));
  ASSERT_TRUE(x.wait_for_background(60));
  ASSERT_NE(x.latest()->sheet_crossings(0), nullptr);
  EXPECT_EQ(d.counts().shadow_curves - before.shadow_curves, 1u);
  const auto later = frame_of(2, items, v);
  EXPECT_EQ(later->sheet_crossings(0), x.latest()->sheet_crossings(0));
  expect_same_curves(*d.shadow_curves(s, v), x.latest()->sheet_crossings(0)->curves);
  EXPECT_EQ(d.counts().shadow_curves - before.shadow_curves, 1u);
  EXPECT_EQ(d.counts().sheet_crossings - before.sheet_crossings, 1u);
}

// The R^4 check depends on the geometry alone: once per item geometry over many views.
TEST(DerivedData, the_embedding_check_runs_once_per_geometry_across_views) {
  DerivedData& d = derived_data();
  const auto s = clifford_torus(12), t = clifford_torus(6);
  const auto before = d.counts();
  std::shared_ptr<const EmbeddingCheck> first;
  for (int k = 0; k < 10; ++k) {
    d.shadow_curves(s, turned(0.01 * k));  // a view rest each time
    const auto e = d.embedding({s});
    if (!first) first = e;
    EXPECT_EQ(e, first);
  }
  EXPECT_EQ(d.counts().embedding_checks - before.embedding_checks, 1u);
  EXPECT_EQ(first->embedded, check_embedded_r4(*s).embedded);
  EXPECT_TRUE(first->embedded);
  // Two parts are one item's geometry: checked together, once.
  const auto both = d.embedding({s, t});
  EXPECT_EQ(d.embedding({s, t}), both);
  EXPECT_EQ(d.counts().embedding_checks - before.embedding_checks, 2u);
  EXPECT_EQ(both->embedded, check_embedded_r4(std::vector<Surface>{*s, *t}).embedded);
}

// Entries hold their geometry weakly: a surface that goes is freed, and its entries with it.
TEST(DerivedData, keeps_no_geometry_alive) {
  DerivedData d;
  std::weak_ptr<const Surface> gone;
  {
    const auto s = clifford_torus(8);
    gone = s;
    d.shadow_curves(s, turned(0));
    d.embedding({s});
  }
  EXPECT_TRUE(gone.expired());
}

// Consumers asking at once from several threads share one computation.
TEST(DerivedData, concurrent_requests_for_one_key_wait_for_one_computation) {
  DerivedData d;
  const auto s = clifford_torus(30);
  const View4 v = turned(0.5);
  std::vector<std::shared_ptr<const std::vector<ShadowCurve>>> got(4);
  std::vector<std::thread> threads;
  for (size_t i = 0; i < got.size(); ++i) threads.emplace_back([&, i] { got[i] = d.shadow_curves(s, v); });
  for (auto& t : threads) t.join();
  EXPECT_EQ(d.counts().shadow_curves, 1u);
  for (const auto& g : got) EXPECT_EQ(g, got[0]);
}

// A cancelled computation is incomplete: handed back, never kept.
TEST(DerivedData, a_cancelled_computation_is_not_kept) {
  DerivedData d;
  const auto s = clifford_torus(10);
  std::atomic<bool> cancel{true};
  d.sheet_crossings({s}, turned(0), 1, &cancel);
  EXPECT_EQ(d.find_sheet_crossings({s}, turned(0)), nullptr);
  const auto x = d.sheet_crossings({s}, turned(0));
  EXPECT_EQ(d.find_sheet_crossings({s}, turned(0)), x);
  EXPECT_EQ(d.counts().shadow_curves, 2u);
}

}  // namespace
}  // namespace sb::core
