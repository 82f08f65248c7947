// Mode plugins: an interaction. Each servo tick a mode turns the probe state into a
// force; each frame it sees UI events and may draw an overlay or edit the scene.
#pragma once

#include <cmath>

#include "abi.h"
#include "events.h"
#include "params.h"
#include "shadow.h"

#define SB_INTERFACE_MODE "sb.mode.v1"
#define SB_TICK_MAX_EVENTS 8

extern "C" {

// The probe in shadow space (the device workspace mapped by its calibration).
// Embedded by value in SbTickInput, so it never grows (docs/ABI.md, "Growing structs").
struct SbProbe {
  uint32_t struct_size;
  double t_s;               // servo time [s]
  double dt_s;              // time since the previous tick [s]
  double position[3];       // shadow space [su]
  double velocity[3];       // [su/s]
  uint32_t buttons;         // bit i = device button i
  double su_per_m;          // calibration scale: shadow units per device metre
};
#define SB_PROBE_SIZE_1_0 88u

// Everything a tick reads. Valid only during the call.
struct SbTickInput {
  uint32_t struct_size;
  SbProbe probe;
  const SbShadowView* view;  // the current shadow frame; never null
  uint64_t tick_index;
};
#define SB_TICK_INPUT_SIZE_1_0 112u

// Everything a tick writes. The host zero-fills it before each call and sets struct_size
// to its own size; a mode writes only the fields its own struct_size covers (a 1.0 mode
// leaves event_item_id zero).
struct SbTickOutput {
  uint32_t struct_size;
  double force_n[3];        // requested force in shadow axes [N]; the host filters it
  uint32_t event_count;     // <= SB_TICK_MAX_EVENTS
  SbEvent events[SB_TICK_MAX_EVENTS];  // SbEvent never grows: it is an array element here
  // ABI 1.1: the id of the item events[i] is about (SbShadowItem::item_id), or 0. For
  // CONTACT, RELEASE and COLLISION left 0, the host fills it from events[i].a (the item's
  // index in the tick's view).
  uint64_t event_item_id[SB_TICK_MAX_EVENTS];
};
#define SB_TICK_OUTPUT_SIZE_1_0 552u
#define SB_TICK_OUTPUT_SIZE_1_1 616u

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
#define SB_UI_EVENT_SIZE_1_0 40u

// The camera of the window (or of a headless run's virtual screen), for turning a mouse
// position into shadow space. Pixels: origin top left, y down, window pixels (as
// SbUiEvent x, y). Clip space as OpenGL: clip = shadow_to_clip * (x, y, z, 1), then
// ndc = clip.xyz / clip.w in [-1, 1]; px = (ndc.x + 1) / 2 * width, py = (1 - ndc.y) / 2 * height.
struct SbCamera {
  uint32_t struct_size;
  uint32_t width_px, height_px;  // viewport size
  uint32_t orthographic;         // 1: every pixel ray has the same direction
  double shadow_to_clip[16];     // row-major 4x4
  double clip_to_shadow[16];     // row-major 4x4, its inverse
  double eye[3];                 // camera position in shadow space [su] (perspective)
};
#define SB_CAMERA_SIZE_1_1 296u

// Once per frame on the main thread.
struct SbFrameInput {
  uint32_t struct_size;
  double t_s;                   // wall or scripted time [s]
  uint32_t ui_event_count;
  const SbUiEvent* ui_events;   // events not consumed by the host's own UI
  const SbShadowView* view;
  // ABI 1.1 (a 1.0 host's struct_size stops before these):
  const SbProbe* probe;    // the probe as the latest tick saw it, or null (no device yet)
  const SbCamera* camera;  // the camera this frame is drawn with, or null
};
#define SB_FRAME_INPUT_SIZE_1_0 40u
#define SB_FRAME_INPUT_SIZE_1_1 56u

}  // extern "C"

namespace sb {

// The shadow-space ray under pixel (px, py) of cam: origin on the near plane, dir unit
// length towards the scene. False for a degenerate camera.
inline bool pixel_ray(const SbCamera& cam, double px, double py, double* origin3, double* dir3) {
  if (cam.width_px == 0 || cam.height_px == 0) return false;
  const double nx = 2.0 * px / cam.width_px - 1.0, ny = 1.0 - 2.0 * py / cam.height_px;
  double pts[2][3];
  for (int k = 0; k < 2; ++k) {
    const double c[4] = {nx, ny, k == 0 ? -1.0 : 1.0, 1.0};
    double h[4];
    for (int r = 0; r < 4; ++r)
      h[r] = cam.clip_to_shadow[r * 4 + 0] * c[0] + cam.clip_to_shadow[r * 4 + 1] * c[1] +
             cam.clip_to_shadow[r * 4 + 2] * c[2] + cam.clip_to_shadow[r * 4 + 3] * c[3];
    if (!(h[3] != 0)) return false;
    for (int i = 0; i < 3; ++i) pts[k][i] = h[i] / h[3];
  }
  double d[3] = {pts[1][0] - pts[0][0], pts[1][1] - pts[0][1], pts[1][2] - pts[0][2]};
  const double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  if (!(n > 0)) return false;
  for (int i = 0; i < 3; ++i) {
    origin3[i] = pts[0][i];
    dir3[i] = d[i] / n;
  }
  return true;
}

// The pixel (px2[0], px2[1]) where shadow point p3 is drawn; false behind the camera.
inline bool shadow_to_pixel(const SbCamera& cam, const double* p3, double* px2) {
  double h[4];
  for (int r = 0; r < 4; ++r)
    h[r] = cam.shadow_to_clip[r * 4 + 0] * p3[0] + cam.shadow_to_clip[r * 4 + 1] * p3[1] +
           cam.shadow_to_clip[r * 4 + 2] * p3[2] + cam.shadow_to_clip[r * 4 + 3];
  if (!(h[3] > 0)) return false;
  px2[0] = (h[0] / h[3] + 1.0) * 0.5 * cam.width_px;
  px2[1] = (1.0 - h[1] / h[3]) * 0.5 * cam.height_px;
  return true;
}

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
