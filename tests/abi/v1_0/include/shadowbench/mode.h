// Mode plugins: an interaction. Each servo tick a mode turns the probe state into a
// force; each frame it sees UI events and may draw an overlay or edit the scene.
#pragma once

#include "abi.h"
#include "events.h"
#include "params.h"
#include "shadow.h"

#define SB_INTERFACE_MODE "sb.mode.v1"
#define SB_TICK_MAX_EVENTS 8

extern "C" {

// The probe in shadow space (the device workspace mapped by its calibration).
struct SbProbe {
  uint32_t struct_size;
  double t_s;               // servo time [s]
  double dt_s;              // time since the previous tick [s]
  double position[3];       // shadow space [su]
  double velocity[3];       // [su/s]
  uint32_t buttons;         // bit i = device button i
  double su_per_m;          // calibration scale: shadow units per device metre
};

// Everything a tick reads. Valid only during the call.
struct SbTickInput {
  uint32_t struct_size;
  SbProbe probe;
  const SbShadowView* view;  // the current shadow frame; never null
  uint64_t tick_index;
};

// Everything a tick writes. The host zero-fills it before each call.
struct SbTickOutput {
  uint32_t struct_size;
  double force_n[3];        // requested force in shadow axes [N]; the host filters it
  uint32_t event_count;     // <= SB_TICK_MAX_EVENTS
  SbEvent events[SB_TICK_MAX_EVENTS];
};

enum SbUiEventType : uint32_t {
  SB_UI_KEY = 1,           // key = GLFW key code, action 1 press / 0 release / 2 repeat
  SB_UI_MOUSE_BUTTON = 2,  // key = button, action 1 press / 0 release
  SB_UI_MOUSE_MOVE = 3,    // x, y in window pixels
  SB_UI_SCROLL = 4,        // x, y offsets
};

struct SbUiEvent {
  uint32_t struct_size;
  uint32_t type;       // SbUiEventType
  int32_t key;
  int32_t action;
  uint32_t modifiers;  // bit 0 shift, 1 ctrl, 2 alt
  double x, y;
};

// Once per frame on the main thread.
struct SbFrameInput {
  uint32_t struct_size;
  double t_s;                   // wall or scripted time [s]
  uint32_t ui_event_count;
  const SbUiEvent* ui_events;   // events not consumed by the host's own UI
  const SbShadowView* view;
};

}  // extern "C"

namespace sb {

// Overlay service (SB_SERVICE_OVERLAY): primitives in shadow space, drawn this frame.
class IOverlay {
 public:
  // [main, inside IMode::frame] rgba in [0,1]; size in pixels.
  virtual void point(const double* p3, const float* rgba, float size_px) noexcept = 0;
  virtual void line(const double* a3, const double* b3, const float* rgba, float width_px) noexcept = 0;
  // text is copied before return.
  virtual void label(const double* p3, const float* rgba, const char* text) noexcept = 0;

 protected:
  ~IOverlay() = default;
};

// Scene service (SB_SERVICE_SCENE).
class IScene {
 public:
  // [main] The current 4D orientation, row-major SO(4).
  virtual void get_view(double* rotation16) noexcept = 0;
  // [main] Requests a new orientation; re-orthonormalised and applied before the next frame.
  virtual int32_t set_view(const double* rotation16) noexcept = 0;
  // [main] Posts an event to the sonifiers and the report, as if a tick had emitted it.
  virtual void post_event(const SbEvent* event) noexcept = 0;

 protected:
  ~IScene() = default;
};

// Lifetime: create -> (activate -> (tick | frame)* -> deactivate)* -> destroy.
class IMode {
 public:
  // [main & !active] Frees the instance.
  virtual void destroy() noexcept = 0;
  // [main] An optional newer interface by id, or null.
  virtual void* query_interface(const char* id) noexcept = 0;
  // [main] The parameters, or null.
  virtual IParameters* parameters() noexcept = 0;
  // [main & !active] Called before the first tick; the host has not started ticking it.
  virtual int32_t activate() noexcept = 0;
  // [main & active] Called after the last tick.
  virtual void deactivate() noexcept = 0;
  // [haptic & active] One servo tick. Must not allocate, lock, block or do I/O; its time
  // counts against the tick budget (an overrun zeroes the force).
  virtual int32_t tick(const SbTickInput* in, SbTickOutput* out) noexcept = 0;
  // [main & active] Once per rendered (or scripted) frame.
  virtual int32_t frame(const SbFrameInput* in) noexcept = 0;

 protected:
  ~IMode() = default;
};

}  // namespace sb
