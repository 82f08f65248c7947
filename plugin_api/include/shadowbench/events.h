// Events flowing from modes and physics to sonifiers and the report.
#pragma once

#include "abi.h"

extern "C" {

enum SbEventType : uint32_t {
  SB_EVENT_CONTACT = 1,    // the probe touched an item; a = item, b = face or segment
  SB_EVENT_RELEASE = 2,    // the probe left it
  // The probe passed a visual crossing; b = 1 over / 0 under. a: on a curve, the index of
  // the crossing (SbCrossingInfo::index); on a surface, where crossings have no index,
  // the running count of passages since the mode was activated (1, 2, ...), and b = 1
  // when the probe's sheet is the one nearer the 4D eye (larger w).
  SB_EVENT_CROSSING = 3,
  SB_EVENT_COLLISION = 4,  // a real contact in the full dimension
  SB_EVENT_BUTTON = 5,     // a = button index, b = 1 down / 0 up
  SB_EVENT_CUSTOM = 100,   // plugin-defined; name says what
};

// An array element in SbTickOutput, so it never grows: an event's item id travels beside
// it (SbTickOutput::event_item_id, mode.h).
struct SbEvent {
  uint32_t struct_size;
  uint32_t type;       // SbEventType
  double t_s;          // servo time [s]
  int32_t a, b;        // type-specific integers, see SbEventType
  double value[4];     // type-specific reals (e.g. a position in shadow space and w)
  const char* name;    // static string for SB_EVENT_CUSTOM, else null
};
#define SB_EVENT_SIZE_1_0 64u

}  // extern "C"
