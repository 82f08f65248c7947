// Geometric queries on the shadow frame, for modes: what is near the probe in shadow
// space, which triangles are neighbours, and where the curve crossings are. The host
// keeps the topology and a spatial index with each frame (built once per geometry, valid
// for every view), so these run on the haptic thread without allocating.
#pragma once

#include "abi.h"
#include "shadow.h"

#define SB_SERVICE_SHADOW_QUERY "sb.shadow_query.v1"  // sb::IShadowQuery
// Added after ABI 1.0 (null in older hosts: fall back to v1). The same object as v1.
#define SB_SERVICE_SHADOW_QUERY_V2 "sb.shadow_query.v2"  // sb::IShadowQuery2
#define SB_NO_NEIGHBOR 0xFFFFFFFFu

extern "C" {

// The nearest point of one triangle (surfaces) or segment (curves) to a shadow point.
struct SbClosestPoint {
  uint32_t struct_size;
  uint32_t item;        // index into SbShadowView::items
  uint32_t element;     // triangle (surface) or segment i from point i to i+1 (curve)
  double bary[3];       // barycentric coordinates in the triangle (curves: 1-t, t, 0)
  double position[3];   // the point in shadow space [su]
  double w;             // its 4D depth [su]
  double distance;      // from the query point, in shadow space [su]
};

// A crossing of a curve item's 2D diagram (screen x, y) under the frame's view.
struct SbCrossingInfo {
  uint32_t struct_size;
  uint32_t index;           // 1-based, in order of first passage along the curves
  uint32_t over_item, under_item;
  uint32_t over_segment, under_segment;
  double over_t, under_t;   // parameter along the segment in [0, 1)
  int32_t sign;             // +1 right-handed, -1 left-handed
  double position[2];       // screen-plane position (shadow x, y) [su]
};

// The nearest point of a curve where a surface item's shadow passes through itself or
// through another surface item's shadow, under the frame's view.
struct SbSheetCrossing {
  uint32_t struct_size;
  uint32_t found;         // 1 when a curve point lies within the radius asked
  double position[3];     // that point, in shadow space [su]
  double distance;        // from the query point [su]
  double near_w, far_w;   // the depths of the two sheets there (near: the larger w)
  uint32_t near_face, far_face;  // the two sheets' triangles there (of near_item, far_item)
  // Appended: the items the two sheets belong to (both the item asked about for its own
  // sheets; one of them when the other is another surface's).
  uint32_t near_item, far_item;
};

}  // extern "C"

namespace sb {

class IShadowQuery {
 public:
  // [haptic or main] The closest point of any item of view's frame to p3 (shadow space)
  // within max_distance. SB_OK, or SB_ERR_UNSUPPORTED when nothing is that close.
  // view must be the SbShadowView the host handed out (a tick's in->view). The caller sets
  // out->struct_size (at least sizeof(SbClosestPoint) of ABI 1.0, else SB_ERR_SIZE); the
  // host writes no more than that many bytes.
  virtual int32_t closest_point(const SbShadowView* view, const double* p3, double max_distance,
                                SbClosestPoint* out) noexcept = 0;
  // [haptic or main] Every triangle / segment within radius of p3, its closest point each,
  // nearest first; writes at most capacity, *count = how many were found in all.
  // Arrays (here, crossings and points_within_outside_depth) are written element by
  // element at the ABI 1.0 size: SbClosestPoint and SbCrossingInfo never grow, as a
  // larger element would move every element after the first in an older caller's array.
  virtual int32_t points_within(const SbShadowView* view, const double* p3, double radius, SbClosestPoint* out,
                                uint32_t capacity, uint32_t* count) noexcept = 0;
  // [haptic or main] The neighbours of triangle t of a surface item across its edges
  // (v0,v1), (v1,v2), (v2,v0); SB_NO_NEIGHBOR at a boundary.
  virtual int32_t triangle_neighbors(const SbShadowView* view, uint32_t item, uint32_t triangle,
                                     uint32_t* out3) noexcept = 0;
  // [haptic or main] The crossings of the frame's curve items under its view (computed by
  // the host when the frame was published). *count = how many; writes at most capacity.
  virtual int32_t crossings(const SbShadowView* view, SbCrossingInfo* out, uint32_t capacity,
                            uint32_t* count) noexcept = 0;

 protected:
  ~IShadowQuery() = default;
};

// v1 and one query more; its vtable starts with v1's, so a v2 pointer is a v1 pointer.
class IShadowQuery2 : public IShadowQuery {
 public:
  // [haptic or main] Like points_within, leaving out every triangle / segment whose closest
  // point has its depth w inside [w_lo, w_hi] (the probe's own sheet, as its depth +- a
  // gap), and stopping once capacity points are found: *count = how many were written, in
  // no particular order. The index skips whole regions inside the depth window, so asking
  // "is another sheet near?" costs about what the answer does, not the own sheet's size.
  virtual int32_t points_within_outside_depth(const SbShadowView* view, const double* p3, double radius,
                                              double w_lo, double w_hi, SbClosestPoint* out, uint32_t capacity,
                                              uint32_t* count) noexcept = 0;
  // [haptic or main] The nearest point within radius of p3 on the curves where surface
  // item's shadow passes through itself or another surface item's (out->found = 0 when
  // none is that near). The host computes those curves only for a frame of surfaces alone:
  // with the frame for small ones, in the background for large ones (220 ms at 1M
  // triangles here). SB_ERR_UNSUPPORTED while it has not (yet): then use
  // points_within_outside_depth. Writes out->struct_size bytes at most (the fields before
  // near_item at least, else SB_ERR_SIZE).
  virtual int32_t nearest_sheet_crossing(const SbShadowView* view, uint32_t item, const double* p3, double radius,
                                         SbSheetCrossing* out) noexcept = 0;

 protected:
  ~IShadowQuery2() = default;
};

}  // namespace sb
