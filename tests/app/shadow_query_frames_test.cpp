// The shadow query service on real frames: it maps a tick's view to its frame, answers
// the nearest crossing of the shadow's sheets like brute force, and gives a curve frame's
// knot crossings.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include <core/shadow_index.h>
#include <core/surface_intersections.h>

#include "plugin_geometry.h"
#include "shadow_query_service.h"

namespace sb::test {
namespace {

app::ShadowQueryService& service() {
  static app::ShadowQueryService q;
  return q;
}

TEST(shadow_query, service_maps_the_tick_view_to_its_frame_and_refuses_others) {
  auto s = spun_trefoil();
  auto f = frame_of(s, core::View4{});
  sb::IShadowQuery& q = service();
  SbClosestPoint c{};
  c.struct_size = sizeof c;
  const double p[3] = {0.1, 0.2, 0.0};
  EXPECT_EQ(q.closest_point(&f->abi(), p, 10.0, &c), SB_OK);
  EXPECT_LT(c.element, s->triangles.size());
  EXPECT_NEAR(c.bary[0] + c.bary[1] + c.bary[2], 1.0, 1e-12);
  SbShadowView copy = f->abi();  // not a frame's own view
  EXPECT_EQ(q.closest_point(&copy, p, 10.0, &c), SB_ERR_INVALID_ARGUMENT);
  // Nearest first, count of all.
  SbClosestPoint buf[8];
  uint32_t count = 0;
  ASSERT_EQ(q.points_within(&f->abi(), p, 0.3, buf, 8, &count), SB_OK);
  for (uint32_t i = 1; i < std::min(count, 8u); ++i) EXPECT_LE(buf[i - 1].distance, buf[i].distance);
  EXPECT_EQ(q.closest_point(&f->abi(), p, 0.0, &c) == SB_OK, c.distance == 0.0);
  uint32_t nb[3];
  EXPECT_EQ(q.triangle_neighbors(&f->abi(), 0, 0, nb), SB_OK);
  EXPECT_EQ(q.triangle_neighbors(&f->abi(), 0, uint32_t(s->triangles.size()), nb), SB_ERR_INVALID_ARGUMENT);
}

// The frame of a small surface carries its shadow's self-intersection curves; the query
// answers with the nearest point on them (brute force over every segment agrees), the two
// sheets' depths there, and nothing beyond the radius. A large surface has none.
TEST(shadow_query, nearest_sheet_crossing_is_the_nearest_point_of_the_shadows_self_intersection_curves) {
  auto s = spun_trefoil();  // 2800 triangles
  std::mt19937 rng(19);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  core::View4 view;
  view.rotation = random_rotation(rng);
  auto f = frame_of(s, view);
  const auto curves = core::shadow_self_intersections(*s, view);
  ASSERT_FALSE(curves.empty());
  sb::IShadowQuery2& q = service();
  size_t found = 0;
  for (int k = 0; k < 60; ++k) {
    // Near a point of some curve, or anywhere.
    const core::ShadowCurve& c = curves[size_t(k) % curves.size()];
    const glm::dvec3 on = c.points[size_t(k * 7) % c.points.size()];
    const double jitter = k % 3 == 0 ? 0.5 : 0.01;
    const double p[3] = {on.x + jitter * u(rng), on.y + jitter * u(rng), on.z + jitter * u(rng)};
    double best = HUGE_VAL;
    for (const core::ShadowCurve& cc : curves) {
      const size_t n = cc.points.size(), segs = cc.closed ? n : n - 1;
      for (size_t i = 0; i < segs; ++i) {
        const double a[3] = {cc.points[i].x, cc.points[i].y, cc.points[i].z};
        const double b[3] = {cc.points[(i + 1) % n].x, cc.points[(i + 1) % n].y, cc.points[(i + 1) % n].z};
        const double t = core::closest_on_segment(p, a, b);
        double d2 = 0;
        for (int j = 0; j < 3; ++j) d2 += (a[j] + t * (b[j] - a[j]) - p[j]) * (a[j] + t * (b[j] - a[j]) - p[j]);
        best = std::min(best, std::sqrt(d2));
      }
    }
    const double radius = 0.05;
    SbSheetCrossing x{};
    x.struct_size = sizeof x;
    ASSERT_EQ(q.nearest_sheet_crossing(&f->abi(), 0, p, radius, &x), SB_OK);
    EXPECT_EQ(x.found != 0, best <= radius) << "point " << k;
    if (!x.found) continue;
    ++found;
    EXPECT_NEAR(x.distance, best, 1e-12) << "point " << k;
    EXPECT_GE(x.near_w, x.far_w);
    EXPECT_LT(x.near_face, s->triangles.size());
    EXPECT_LT(x.far_face, s->triangles.size());
    EXPECT_EQ(x.near_item, 0u);  // a lone surface: both sheets are its own
    EXPECT_EQ(x.far_item, 0u);
    // A plugin built before near_item existed: the host writes no further than its struct.
    struct Older {
      SbSheetCrossing head;
      uint32_t after[2];
    } older;
    std::memset(&older, 0xAB, sizeof older);
    older.head.struct_size = uint32_t(offsetof(SbSheetCrossing, near_item));
    ASSERT_EQ(q.nearest_sheet_crossing(&f->abi(), 0, p, radius, &older.head), SB_OK);
    EXPECT_EQ(older.head.distance, x.distance);
    EXPECT_EQ(older.head.near_item, 0xABABABABu);
    older.head.struct_size = 8;
    EXPECT_EQ(q.nearest_sheet_crossing(&f->abi(), 0, p, radius, &older.head), SB_ERR_SIZE);
  }
  EXPECT_GT(found, 20u);
  EXPECT_LT(found, 60u);
  // A surface over kSheetCrossingsMaxTriangles: the frame did not compute them.
  auto big = spun_trefoil(40, 100);  // 8000 triangles
  auto fb = frame_of(big, view);
  SbSheetCrossing x{};
  x.struct_size = sizeof x;
  const double p[3] = {0, 0, 0};
  EXPECT_EQ(q.nearest_sheet_crossing(&fb->abi(), 0, p, 0.05, &x), SB_ERR_UNSUPPORTED);
  EXPECT_EQ(q.nearest_sheet_crossing(&fb->abi(), 7, p, 0.05, &x), SB_ERR_INVALID_ARGUMENT);
}

TEST(shadow_query, frame_crossings_are_the_knot_analysis_of_its_curves) {
  core::Geometry g = build("knot", {{"name", "3_1"}});
  auto c = std::make_shared<const core::Curve>(g.curves.at(0));
  std::vector<core::ShadowItemData> items(1);
  items[0].curve = c;
  core::ShadowFrame f(1, core::View4{}, std::move(items));
  SbCrossingInfo buf[8];
  uint32_t n = 0;
  ASSERT_EQ(service().crossings(&f.abi(), buf, 8, &n), SB_OK);
  EXPECT_EQ(n, 3u) << f.crossing_error();
  for (uint32_t i = 0; i < std::min(n, 8u); ++i) EXPECT_EQ(buf[i].index, i + 1);
}

}  // namespace
}  // namespace sb::test
