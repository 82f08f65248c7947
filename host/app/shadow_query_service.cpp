#include "shadow_query_service.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>

#include <core/shadow_frame.h>
#include <core/shadow_index.h>

namespace sb::app {

namespace {

core::QueryView query_view(const SbShadowView& v) {
  return core::make_query_view(v.rotation, v.projection == SB_PROJECTION_PERSPECTIVE, v.eye_distance);
}

// The fields nearest_sheet_crossing needs at least: those before the appended items.
constexpr uint32_t SHEET_CROSSING_MIN_SIZE = offsetof(SbSheetCrossing, near_item);

SbClosestPoint to_abi(uint32_t item, const core::IndexHit& h) {
  SbClosestPoint c{};
  c.struct_size = sizeof(SbClosestPoint);
  c.item = item;
  c.element = h.element;
  for (int i = 0; i < 3; ++i) c.bary[i] = h.bary[i], c.position[i] = h.position[i];
  c.w = h.w;
  c.distance = h.distance;
  return c;
}

bool finite3(const double* p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

// Keeps the `capacity` nearest hits sorted by distance (insertion into a fixed array).
struct NearestSink {
  SbClosestPoint* out;
  uint32_t capacity;
  uint32_t kept;
  uint32_t item;
  static void add(void* ctx, const core::IndexHit& h) {
    auto* s = static_cast<NearestSink*>(ctx);
    if (s->capacity == 0) return;
    uint32_t pos = s->kept;
    if (pos == s->capacity) {
      if (h.distance >= s->out[pos - 1].distance) return;
      --pos;  // drop the farthest
    } else {
      ++s->kept;
    }
    while (pos > 0 && s->out[pos - 1].distance > h.distance) {
      s->out[pos] = s->out[pos - 1];
      --pos;
    }
    s->out[pos] = to_abi(s->item, h);
  }
};

}  // namespace

int32_t ShadowQueryService::closest_point(const SbShadowView* view, const double* p3, double max_distance,
                                          SbClosestPoint* out) noexcept {
  const core::ShadowFrame* f = core::ShadowFrame::from_abi(view);
  if (!f || !p3 || !out || !finite3(p3) || !(max_distance >= 0)) return SB_ERR_INVALID_ARGUMENT;
  // The caller's struct may be older (shorter) than ours: never write past its size.
  if (out->struct_size < SB_CLOSEST_POINT_SIZE_1_0) return SB_ERR_SIZE;
  const uint32_t out_size = std::min<uint32_t>(out->struct_size, sizeof(SbClosestPoint));
  const core::QueryView qv = query_view(*view);
  double best = max_distance;
  bool found = false;
  const auto& items = f->items();
  for (uint32_t i = 0; i < items.size(); ++i) {
    core::IndexHit h;
    bool hit = false;
    if (items[i].surface && items[i].surface_index)
      hit = core::surface_closest(*items[i].surface, *items[i].surface_index, qv, p3, best, &h);
    else if (items[i].curve && items[i].curve_index)
      hit = core::curve_closest(*items[i].curve, *items[i].curve_index, qv, p3, best, &h);
    if (hit && h.distance <= best) {
      best = h.distance;
      SbClosestPoint c = to_abi(i, h);
      c.struct_size = out_size;
      std::memcpy(static_cast<void*>(out), &c, out_size);
      found = true;
    }
  }
  return found ? SB_OK : SB_ERR_UNSUPPORTED;
}

int32_t ShadowQueryService::points_within(const SbShadowView* view, const double* p3, double radius,
                                          SbClosestPoint* out, uint32_t capacity, uint32_t* count) noexcept {
  const core::ShadowFrame* f = core::ShadowFrame::from_abi(view);
  if (!f || !p3 || !count || !finite3(p3) || !(radius >= 0) || (capacity && !out)) return SB_ERR_INVALID_ARGUMENT;
  const core::QueryView qv = query_view(*view);
  NearestSink sink{out, capacity, 0, 0};
  uint32_t total = 0;
  const auto& items = f->items();
  for (uint32_t i = 0; i < items.size(); ++i) {
    sink.item = i;
    if (items[i].surface && items[i].surface_index)
      total += core::surface_within(*items[i].surface, *items[i].surface_index, qv, p3, radius, &NearestSink::add,
                                    &sink, f->view_shadow(i));
    else if (items[i].curve && items[i].curve_index)
      total += core::curve_within(*items[i].curve, *items[i].curve_index, qv, p3, radius, &NearestSink::add, &sink);
  }
  *count = total;
  return SB_OK;
}

namespace {

// Appends hits in the order found (the outside-depth query is not sorted).
struct AppendSink {
  SbClosestPoint* out;
  uint32_t capacity;
  uint32_t kept;
  uint32_t item;
  static void add(void* ctx, const core::IndexHit& h) {
    auto* s = static_cast<AppendSink*>(ctx);
    if (s->kept < s->capacity) s->out[s->kept++] = to_abi(s->item, h);
  }
};

}  // namespace

int32_t ShadowQueryService::points_within_outside_depth(const SbShadowView* view, const double* p3, double radius,
                                                        double w_lo, double w_hi, SbClosestPoint* out,
                                                        uint32_t capacity, uint32_t* count) noexcept {
  const core::ShadowFrame* f = core::ShadowFrame::from_abi(view);
  if (!f || !p3 || !count || !finite3(p3) || !(radius >= 0) || !(w_lo <= w_hi) || (capacity && !out))
    return SB_ERR_INVALID_ARGUMENT;
  const core::QueryView qv = query_view(*view);
  AppendSink sink{out, capacity, 0, 0};
  const auto& items = f->items();
  for (uint32_t i = 0; i < items.size() && sink.kept < capacity; ++i) {
    sink.item = i;
    const uint32_t left = capacity - sink.kept;
    if (items[i].surface && items[i].surface_index)
      core::surface_within_outside_depth(*items[i].surface, *items[i].surface_index, qv, p3, radius, w_lo, w_hi, left,
                                         &AppendSink::add, &sink, f->view_shadow(i));
    else if (items[i].curve && items[i].curve_index)
      core::curve_within_outside_depth(*items[i].curve, *items[i].curve_index, qv, p3, radius, w_lo, w_hi, left,
                                       &AppendSink::add, &sink);
  }
  *count = sink.kept;
  return SB_OK;
}

int32_t ShadowQueryService::nearest_sheet_crossing(const SbShadowView* view, uint32_t item, const double* p3,
                                                   double radius, SbSheetCrossing* out) noexcept {
  const core::ShadowFrame* f = core::ShadowFrame::from_abi(view);
  if (!f || !p3 || !out || !finite3(p3) || !(radius >= 0) || item >= f->items().size())
    return SB_ERR_INVALID_ARGUMENT;
  if (out->struct_size < SHEET_CROSSING_MIN_SIZE) return SB_ERR_SIZE;
  const core::SheetCrossings* x = f->sheet_crossings(item);
  if (!x) return SB_ERR_UNSUPPORTED;
  static const core::QueryView identity = core::make_query_view(core::View4{});  // lines are in shadow space
  SbSheetCrossing r{};
  r.struct_size = std::min<uint32_t>(out->struct_size, sizeof r);
  double best = radius;
  for (size_t c = 0; c < x->lines.size(); ++c) {
    core::IndexHit h;
    if (!core::curve_closest(x->lines[c], x->indexes[c], identity, p3, best, &h) || h.distance > best) continue;
    const core::ShadowCurve& sc = x->curves[c];
    const size_t n = sc.points.size(), k = h.element, k1 = (k + 1) % n;
    if (k >= sc.near_face.size() || k >= n) continue;
    const double t = h.bary[1];
    best = h.distance;
    r.found = 1;
    for (int i = 0; i < 3; ++i) r.position[i] = h.position[i];
    r.distance = h.distance;
    r.near_w = sc.near_w[k] + t * (sc.near_w[k1] - sc.near_w[k]);
    r.far_w = sc.far_w[k] + t * (sc.far_w[k1] - sc.far_w[k]);
    r.near_face = sc.near_face[k], r.far_face = sc.far_face[k];
    r.near_item = x->near_item[c][k], r.far_item = x->far_item[c][k];
  }
  std::memcpy(out, &r, r.struct_size);
  return SB_OK;
}

int32_t ShadowQueryService::triangle_neighbors(const SbShadowView* view, uint32_t item, uint32_t triangle,
                                               uint32_t* out3) noexcept {
  const core::ShadowFrame* f = core::ShadowFrame::from_abi(view);
  if (!f || !out3 || item >= f->items().size()) return SB_ERR_INVALID_ARGUMENT;
  const core::ShadowItemData& it = f->items()[item];
  if (!it.surface_index || triangle >= it.surface_index->neighbors.size()) return SB_ERR_INVALID_ARGUMENT;
  const glm::u32vec3& n = it.surface_index->neighbors[triangle];
  out3[0] = n.x, out3[1] = n.y, out3[2] = n.z;
  return SB_OK;
}

int32_t ShadowQueryService::crossings(const SbShadowView* view, SbCrossingInfo* out, uint32_t capacity,
                                      uint32_t* count) noexcept {
  const core::ShadowFrame* f = core::ShadowFrame::from_abi(view);
  if (!f || !count || (capacity && !out)) return SB_ERR_INVALID_ARGUMENT;
  const auto& cs = f->crossings();
  *count = uint32_t(cs.size());
  for (uint32_t i = 0; i < cs.size() && i < capacity; ++i) {
    const core::FrameCrossing& c = cs[i];
    SbCrossingInfo& o = out[i];
    o = SbCrossingInfo{};
    o.struct_size = sizeof(SbCrossingInfo);
    o.index = c.index;
    o.over_item = c.over_item, o.under_item = c.under_item;
    o.over_segment = c.over_segment, o.under_segment = c.under_segment;
    o.over_t = c.over_t, o.under_t = c.under_t;
    o.sign = c.sign;
    o.position[0] = c.position[0], o.position[1] = c.position[1];
  }
  return SB_OK;
}

}  // namespace sb::app
