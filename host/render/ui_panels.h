// The host's ImGui panels, drawn from an abstract model the app implements: plugins (and
// why one was refused), scene items with their declared parameters, pickers for mode,
// device and sonifiers, view settings, and a status bar.
//
// Threads: [main], inside an ImGui frame (Window::begin_ui_frame .. render_ui).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <shadowbench/params.h>

#include "render/camera.h"
#include "render/render_options.h"

namespace sb::render {

class Progress;

struct PluginRow {
  std::string id, kind, file, version;  // kind: "object", "mode", "device", "sonifier"
  bool loaded = false;
  std::string reason;                   // why it was refused; empty when loaded
};

struct SceneItemRow {
  std::string name;
  sb::IParameters* params = nullptr;  // null: no parameters; owned by the app
  bool visible = true;
  std::string info;  // what the item is in this view (crossings, knot name, embedding), or ""
  bool edited = false;           // its geometry was changed after the build
  bool rebuild_pending = false;  // a parameter changed on an edited item: rebuild (losing the edits)?
  // A knot's simplified diagram, drawn small beside its info: polylines in [-1, 1]^2 (y up),
  // broken at under-passages; empty for none.
  std::vector<std::vector<std::array<float, 2>>> diagram{};
  std::string diagram_caption{};
  // The colouring mode: per polyline of diagram, its arc's colour (RGB in [0, 1]); empty:
  // the panel's text colour.
  std::vector<std::array<float, 3>> diagram_colours{};
  int material = -1;             // index in MATERIAL_NAMES (its combo), -1: no combo
};

// The materials an item may have, in the combo's order.
inline constexpr const char* MATERIAL_NAMES[] = {"fixed", "rigid", "cloth", "immersion"};

// The simulation's world, shown and set in the Scene section.
struct PhysicsUiState {
  double gravity = 9.81;     // [su/s^2] along the shadow's -y
  double dt = 1e-3;          // [s] one step
  double thickness = 0.01;   // [su] collision avoidance distance
  int integrator = 1;        // 0 explicit Euler, 1 semi-implicit Euler
  double stable_step = 0;    // [s] T0 of the stiffest deformable body (0: none deforms)
  bool simulating = false;   // some item is not fixed
  uint64_t steps = 0;
  double speed = 0;          // simulated s per wall s in real time (below 1: it runs slow); 0 in lockstep
};

// The edit history (undo list), oldest first.
struct EditHistory {
  std::vector<std::string> undo, redo;  // labels; redo's last is the next to redo
};

struct Picker {
  std::vector<std::string> ids;
  std::string current;  // "" for none
};

struct SonifierRow {
  std::string id;
  bool enabled = false;
};

struct ViewUiState {
  bool perspective = false;
  double eye_distance = 5.0;  // [su]
  RenderOptions render;       // the visual modes (depth colour among them): a checkbox and parameters each
};

// The "render modes" part of the View section: a checkbox per mode, its parameters
// under it while it is on. true when anything changed. Exposed for tests.
bool draw_render_options(RenderOptions* o);

struct StatusInfo {
  double servo_hz = 0.0;   // measured haptic loop rate
  double tick_us = 0.0;    // mean mode tick time
  double fps = 0.0;        // frame rate
  std::vector<std::string> messages;  // newest last; the last few are shown
  std::string narration;              // a sonifier's running text (e.g. the Gauss code so far), or ""
  bool force_fault = false;           // the safety filter's fault is latched: force is off until re-armed
  std::string servo_scheduling;       // what the servo thread got ("SCHED_FIFO 80, memory locked, core 3")
  uint64_t stalls = 0;                // ticks zeroed by a stall of the loop or the device
  uint64_t log_lines_dropped = 0;     // haptic-thread log lines lost to a full queue
  // The last seconds, oldest first, one sample per frame: plotted in the "Live" section.
  std::vector<float> force_history_n;    // |force| sent to the device [N]
  std::vector<float> tick_us_history;    // median mode tick time [us]
  std::vector<float> servo_hz_history;   // servo loop rate [Hz]
};

// The workshop the panel's top section shows: the profile's title, the current station
// and its text; empty title and no stations: the section is left out.
struct WorkshopInfo {
  std::string title;
  size_t station = 0, station_count = 0;
  std::string station_title, station_text;
  bool presenter_available = false;  // a presenter window can be opened
  bool presenter_on = false;
  std::string restore_offer;  // a crashed session's autosave to offer back, or ""
};

// What the panels read and whom they tell about changes. Reads happen every frame, so
// keep them cheap; callbacks run inside draw_panels.
class UiModel {
 public:
  virtual ~UiModel() = default;

  virtual std::vector<PluginRow> plugins() = 0;
  virtual std::vector<SceneItemRow> items() = 0;
  // A parameter of item `item` was changed through params (already set): rebuild if
  // its flags say SB_PARAM_REBUILD.
  virtual void on_param_changed(size_t item, uint32_t param_index) = 0;
  virtual void on_item_visible(size_t item, bool visible) = 0;

  virtual Picker modes() = 0;
  virtual void on_mode_selected(const std::string& id) = 0;
  virtual Picker devices() = 0;
  virtual void on_device_selected(const std::string& id) = 0;
  virtual std::vector<SonifierRow> sonifiers() = 0;
  virtual void on_sonifier_enabled(const std::string& id, bool enabled) = 0;

  virtual ViewUiState view_state() = 0;
  virtual void on_view_state_changed(const ViewUiState& s) = 0;

  virtual StatusInfo status() = 0;
  // The "best view" button: turn smoothly to the most informative view ([3.5] for curves,
  // the largest shadow of the neighbourhood under the probe for surfaces).
  virtual void on_best_view() {}
  // The "re-arm" button, shown while StatusInfo::force_fault: clears the latched fault.
  virtual void on_rearm() {}
  // The device calibration (workspace -> shadow space), shown and adjustable in the panel.
  struct Calibration {
    double su_per_m = 10;       // shadow units per device metre
    double centre_m[3] = {0, 0, 0};
    int axis_order = 0;         // 0 xyz, 1 xzy, 2 yxz, 3 yzx, 4 zxy, 5 zyx
    bool flip[3] = {false, false, false};
  };
  virtual bool calibration(Calibration*) { return false; }  // false: no device
  virtual void on_calibration_changed(const Calibration&) {}
  virtual void on_calibration_auto() {}
  // The workshop section: stations stepped in order, the presenter window, a restore
  // offer after a crash. A panel named in the profile's "hide_panels" is left out.
  virtual WorkshopInfo workshop() { return {}; }
  virtual void on_station(size_t) {}
  virtual void on_presenter(bool) {}
  virtual void on_restore(bool) {}  // true: restore the autosaved scene; false: discard it
  virtual bool panel_hidden(const char*) { return false; }  // "scene", "interaction", "calibration", "view", "plugins"
  // The Undo / Redo buttons and the undo list (Ctrl+Z / Ctrl+Shift+Z do the same).
  virtual EditHistory history() { return {}; }
  virtual void on_undo() {}
  virtual void on_redo() {}
  // The answer to "rebuild this edited item from its parameters?" (rebuild_pending).
  virtual void on_rebuild_answer(size_t /*item*/, bool /*rebuild*/) {}
  // Physics: an item's material (an index in MATERIAL_NAMES) and the world's parameters.
  virtual void on_item_material(size_t /*item*/, int /*material*/) {}
  virtual bool physics(PhysicsUiState*) { return false; }  // false: no simulation to show
  virtual void on_physics_changed(const PhysicsUiState&) {}
};

// Draws the side panel and the status bar for the current display size. Returns the part
// of the display they leave free (the camera frames the object there).
FreeArea draw_panels(UiModel& model);
// Bars for the work that has run longer than Progress::show_after_s, stacked at the bottom
// centre of the display (nothing drawn when none is).
void draw_progress_bars(const std::vector<const Progress*>& bars, double t_s);

// The free area beside a side panel occupying [panel_x0, panel_x1] (any height) over a
// status bar status_h tall, on a display_w x display_h display (pixels): the larger side.
FreeArea free_area_beside(double panel_x0, double panel_x1, double status_h, double display_w, double display_h);
// The side panel's first placement (before the user moves it) on a display, pixels.
void initial_panel_rect(double display_w, double display_h, double* x, double* y, double* w, double* h);

// Draws one parameter set's widgets (labels, ranges, units, groups as separators);
// returns the indices whose value changed this frame. Exposed for mode/device panels.
std::vector<uint32_t> draw_parameters(sb::IParameters& params, const char* id_scope);

}  // namespace sb::render
