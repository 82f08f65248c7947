// The shadow query service never writes past the struct size its caller gave.
#include "shadow_query_service.h"

#include <cstddef>
#include <cstring>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include <core/geometry_ops.h>
#include <core/shadow_frame.h>
#include <core/shadow_index.h>

namespace sb::app {
namespace {

constexpr unsigned char FILL = 0xAB;

// Two triangles crossing in the shadow (one at w = +1, one at w = -1), one item each.
std::unique_ptr<core::ShadowFrame> crossing_frame() {
  auto make = [](double w, bool upright) {
    auto s = std::make_shared<core::Surface>();
    if (upright)
      s->positions = {{-1, 0, -1, w}, {1, 0, -1, w}, {0, 0, 1, w}};
    else
      s->positions = {{-1, -1, 0, w}, {1, -1, 0, w}, {0, 1, 0, w}};
    s->triangles = {{0, 1, 2}};
    core::estimate_tangents(*s);
    return std::shared_ptr<const core::Surface>(s);
  };
  std::vector<core::ShadowItemData> items;
  for (auto s : {make(1.0, true), make(-1.0, false)}) items.push_back({s, nullptr, core::surface_index_for(s), nullptr});
  return std::make_unique<core::ShadowFrame>(1, core::View4{}, std::move(items));
}

// A caller's buffer: struct_size first, the rest FILL, with room beyond for a check.
struct Buffer {
  explicit Buffer(uint32_t struct_size) : bytes(512, FILL) { std::memcpy(bytes.data(), &struct_size, 4); }
  template <class T>
  T* as() { return reinterpret_cast<T*>(bytes.data()); }
  bool untouched_from(size_t offset) const {
    for (size_t i = offset; i < bytes.size(); ++i)
      if (bytes[i] != FILL) return false;
    return true;
  }
  std::vector<unsigned char> bytes;  // heap storage: aligned for any struct
};

TEST(shadow_query_service, closest_point_refuses_a_short_struct_without_writing) {
  auto f = crossing_frame();
  ShadowQueryService q;
  const double p[3] = {0.1, 0.0, 0.1};
  Buffer short_one(8);
  EXPECT_EQ(q.closest_point(&f->abi(), p, 10.0, short_one.as<SbClosestPoint>()), SB_ERR_SIZE);
  EXPECT_TRUE(short_one.untouched_from(4));
  Buffer just_short(sizeof(SbClosestPoint) - 1);
  EXPECT_EQ(q.closest_point(&f->abi(), p, 10.0, just_short.as<SbClosestPoint>()), SB_ERR_SIZE);
  EXPECT_TRUE(just_short.untouched_from(4));
}

TEST(shadow_query_service, closest_point_writes_its_own_size_into_a_larger_struct) {
  auto f = crossing_frame();
  ShadowQueryService q;
  const double p[3] = {0.1, 0.0, 0.1};
  // A newer plugin's struct with fields this host does not know: they stay the caller's.
  Buffer newer(sizeof(SbClosestPoint) + 24);
  ASSERT_EQ(q.closest_point(&f->abi(), p, 10.0, newer.as<SbClosestPoint>()), SB_OK);
  EXPECT_TRUE(newer.untouched_from(sizeof(SbClosestPoint)));
  const SbClosestPoint* c = newer.as<SbClosestPoint>();
  EXPECT_EQ(c->struct_size, sizeof(SbClosestPoint));
  EXPECT_LT(c->distance, 1e-9);
  SbClosestPoint exact{};
  exact.struct_size = sizeof exact;
  EXPECT_EQ(q.closest_point(&f->abi(), p, 10.0, &exact), SB_OK);
  EXPECT_EQ(exact.struct_size, sizeof exact);
}

TEST(shadow_query_service, nearest_sheet_crossing_writes_at_most_struct_size) {
  auto f = crossing_frame();
  ShadowQueryService q;
  const double p[3] = {0.0, 0.0, 0.0};
  Buffer short_one(8);
  EXPECT_EQ(q.nearest_sheet_crossing(&f->abi(), 0, p, 1.0, short_one.as<SbSheetCrossing>()), SB_ERR_SIZE);
  EXPECT_TRUE(short_one.untouched_from(4));
  // A 1.0-era struct (before near_item / far_item): only its fields are written.
  const uint32_t old_size = offsetof(SbSheetCrossing, near_item);
  Buffer older(old_size);
  const int32_t rc = q.nearest_sheet_crossing(&f->abi(), 0, p, 1.0, older.as<SbSheetCrossing>());
  EXPECT_TRUE(rc == SB_OK || rc == SB_ERR_UNSUPPORTED) << rc;
  EXPECT_TRUE(older.untouched_from(old_size));
  if (rc == SB_OK) {
    EXPECT_EQ(older.as<SbSheetCrossing>()->struct_size, old_size);
  }
}

TEST(shadow_query_service, arrays_are_written_at_the_1_0_element_size_and_capacity) {
  auto f = crossing_frame();
  ShadowQueryService q;
  const double p[3] = {0.0, 0.0, 0.0};
  Buffer buf(0);
  uint32_t count = 0;
  ASSERT_EQ(q.points_within(&f->abi(), p, 10.0, buf.as<SbClosestPoint>(), 1, &count), SB_OK);
  EXPECT_EQ(count, 2u);  // found both, kept one
  EXPECT_TRUE(buf.untouched_from(sizeof(SbClosestPoint)));
  Buffer buf2(0);
  ASSERT_EQ(q.points_within_outside_depth(&f->abi(), p, 10.0, 0.5, 2.0, buf2.as<SbClosestPoint>(), 1, &count), SB_OK);
  EXPECT_EQ(count, 1u);  // the sheet at w = -1
  EXPECT_TRUE(buf2.untouched_from(sizeof(SbClosestPoint)));
  Buffer none(0);
  ASSERT_EQ(q.crossings(&f->abi(), none.as<SbCrossingInfo>(), 0, &count), SB_OK);
  EXPECT_TRUE(none.untouched_from(4));
}

}  // namespace
}  // namespace sb::app
