// Optional mode extension: statistics the host reads at the end of a run for its report
// (local model size, contact ticks, sheet jumps). Queried with
// IMode::query_interface(SB_INTERFACE_MODE_STATS); a mode without it reports nothing.
#pragma once

#include "abi.h"

#define SB_INTERFACE_MODE_STATS "sb.mode_stats.v1"  // sb::IModeStats

extern "C" {

struct SbModeStats {
  uint32_t struct_size;             // sizeof(SbModeStats): the host sets it, the mode checks it
  uint64_t contact_ticks;           // ticks with the probe in contact
  uint64_t sheet_jumps;             // contact moved to a face sharing no vertex with the last one
  uint64_t local_model_samples;     // ticks that built a local model
  uint32_t local_model_faces_median;  // faces (segments) examined per such tick
  uint32_t local_model_faces_max;
  uint64_t crossing_events;         // SB_EVENT_CROSSING emitted
  // The current contact (for the UI and tests): item, face or segment, barycentrics in it
  // (curves: 1-t, t, 0) and its w. in_contact = 0 when free.
  uint32_t in_contact;
  uint32_t contact_item, contact_element;
  double contact_bary[3];
  double contact_w;
};

}  // extern "C"

namespace sb {

class IModeStats {
 public:
  // [main] Fills *out (out->struct_size must be at least sizeof(SbModeStats)); counts since
  // activate(). The values are written by the haptic thread with relaxed atomics, so a
  // read while ticking is a consistent-enough snapshot; at the end of a run it is exact.
  virtual int32_t get_stats(SbModeStats* out) noexcept = 0;

 protected:
  ~IModeStats() = default;
};

}  // namespace sb
