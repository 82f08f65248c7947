// The sb.shadow_query.v1 and .v2 services (one object): geometric queries on the shadow frame a tick received.
// Maps the SbShadowView* back to its ShadowFrame (ShadowFrame::from_abi) and answers from
// the frame's index. Lock-free and allocation-free: callable from the haptic thread.
#pragma once

#include <shadowbench/query.h>

namespace sb::app {

class ShadowQueryService final : public sb::IShadowQuery2 {
 public:
  int32_t closest_point(const SbShadowView* view, const double* p3, double max_distance,
                        SbClosestPoint* out) noexcept override;
  int32_t points_within(const SbShadowView* view, const double* p3, double radius, SbClosestPoint* out,
                        uint32_t capacity, uint32_t* count) noexcept override;
  int32_t triangle_neighbors(const SbShadowView* view, uint32_t item, uint32_t triangle,
                             uint32_t* out3) noexcept override;
  int32_t crossings(const SbShadowView* view, SbCrossingInfo* out, uint32_t capacity,
                    uint32_t* count) noexcept override;
  int32_t points_within_outside_depth(const SbShadowView* view, const double* p3, double radius, double w_lo,
                                      double w_hi, SbClosestPoint* out, uint32_t capacity,
                                      uint32_t* count) noexcept override;
  int32_t nearest_sheet_crossing(const SbShadowView* view, uint32_t item, const double* p3, double radius,
                                 SbSheetCrossing* out) noexcept override;
};

}  // namespace sb::app
