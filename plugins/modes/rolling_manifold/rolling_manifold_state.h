// rolling_manifold's own extension (not part of plugin_api): the interest point and the
// view centre it steers, for tests and tools. Queried with
// IMode::query_interface(SB_INTERFACE_ROLLING_STATE).
#pragma once

#include <shadowbench/abi.h>

#define SB_INTERFACE_ROLLING_STATE "sb.rolling_manifold.state.v1"  // sb::IRollingState

extern "C" {

struct SbRollingState {
  uint32_t struct_size;         // sizeof(SbRollingState): the caller sets it, the mode checks it
  uint32_t has_point;           // 0 until the first frame found a facet
  uint32_t item, face;          // the interest facet (SbShadowView::items[item], triangle face)
  double bary[3];               // the interest point P in it
  uint32_t uses_centre_service; // 1: P is brought to the screen centre by sb.view_centre.v1
  double centre[3];             // the centre the rubber band pulls towards [su]
  uint64_t frames;              // frames since activate()
  uint64_t edge_crossings;      // facets entered by the walk since activate()
};

}  // extern "C"

namespace sb {

class IRollingState {
 public:
  // [main] Fills *out (out->struct_size >= sizeof(SbRollingState), else SB_ERR_SIZE).
  virtual int32_t get_state(SbRollingState* out) noexcept = 0;

 protected:
  ~IRollingState() = default;
};

}  // namespace sb
