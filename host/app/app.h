// The Shadowbench application: wires the plugin registry, the scene, the servo loop, the
// audio service and the renderer together for an interactive session or a scripted run.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <audio/audio_service.h>
#include <core/shadow_frame.h>
#include <haptics/servo_loop.h>
#include <loader/instances.h>
#include <trace.h>

#include "cli.h"
#include "report.h"
#include "scene_model.h"
#include "shadow_query_service.h"
#include "view_centre_service.h"
#include "workshop_files.h"

namespace sb::render {
class ViewAnimation;
class Window;
class Renderer;
class Overlay;
}  // namespace sb::render

namespace sb::app {

class PointerService;
class CrossingPasses;
class AppUi;

class Application {
 public:
  explicit Application(Options options);
  ~Application();
  Application(const Application&) = delete;
  Application& operator=(const Application&) = delete;

  // [main] Runs to completion; returns the process exit code.
  int run();

 private:
  friend class AppUi;

  // [SECTION] set-up, each returning false with a message already printed
  bool load_profile();  // before scan_plugins: the profile may name plugin folders
  void scan_plugins();
  int list_plugins();
  bool load_workshop();
  bool open_window();
  void open_audio();
  bool select_device(const PluginChoice& choice);
  bool select_mode(const PluginChoice& choice);
  bool add_sonifier(const PluginChoice& choice);
  void remove_sonifier(const std::string& id);

  // [SECTION] running
  int run_scripted();
  int run_interactive();
  void control_step(double t_s);   // events -> sonifiers and report; continuous values
  void render_frame(double t_s, bool draw_ui, const std::vector<SbUiEvent>& ui_events, bool last);
  // [main] The active mode's frame() (its per-frame work: rolling_manifold turns the view
  // there), with or without a window.
  void mode_frame(double t_s, const std::vector<SbUiEvent>& ui_events);
  void sync_renderer();            // uploads geometry that changed
  // The 4D depth w of the scene point nearest the probe's shadow position (0 when empty).
  double probe_depth_w(const haptics::ProbeSnapshot& probe);
  void check_failed_plugins();
  // [SECTION] force safety: plugins leave the loop before they are destroyed
  // A disabled mode leaves the servo loop (zero force from the next tick), is deactivated
  // and destroyed; a disabled sonifier is deactivated and destroyed.
  void retire_disabled_plugins();
  // Parks a mode the loop was given, then settles: it is deactivated and destroyed only
  // once the servo loop can no longer call it (ServoLoop::set_mode's contract).
  void retire_mode(std::unique_ptr<loader::ModeInstance> mode);
  void settle_parked_modes();
  // Closes the devices parked by a timed-out set_device once the loop has let go of them.
  void settle_parked_devices();
  void rearm_force();              // the user re-arms a latched safety fault
  void report_safety_notices();    // once per device: nonsense heat values
  void check_failed_device();
  void shutdown();
  bool write_outputs();
  bool save_workshop();            // --save-scene / --save-profile
  void message(int level, const std::string& text);  // to stderr, the UI and the report

  Options options_;
  ProfileSpec profile_;
  loader::HostLog log_;
  loader::PluginRegistry registry_;
  loader::ServiceTable services_;
  std::unique_ptr<loader::PluginHost> plugins_;
  core::ShadowFrameExchange frames_;
  SceneModel scene_{frames_};
  SceneService scene_service_{scene_};
  ShadowQueryService shadow_query_;
  // The screen centre in shadow space: the camera's target and the probe mapping's offset
  // (sb.view_centre.v1); reset on reset view, mode change and object change.
  ViewCentreService view_centre_;
  std::unique_ptr<audio::AudioService> audio_;
  std::unique_ptr<render::Window> window_;
  std::unique_ptr<render::Renderer> renderer_;
  std::unique_ptr<render::Overlay> overlay_;
  std::unique_ptr<PointerService> pointer_;
  std::unique_ptr<CrossingPasses> crossing_passes_;  // knot diagram, crossing marks, cutaway
  bool surfaces_uploaded_ = true;                    // the renderer draws the surfaces itself
  std::unique_ptr<AppUi> ui_;
  std::unique_ptr<haptics::ServoLoop> servo_;
  std::unique_ptr<loader::DeviceInstance> device_;
  std::unique_ptr<sb::trace::TraceRecorder> recorder_;  // --record: sits between the loop and device_
  bool write_recording();
  std::unique_ptr<loader::ModeInstance> mode_;
  // Modes handed to the loop whose hand-over has not finished: active and alive until it has.
  std::vector<std::unique_ptr<loader::ModeInstance>> parked_modes_;
  // Devices the loop may still use after a timed-out set_device: open, guarded, alive.
  struct ParkedDevice {
    std::unique_ptr<loader::DeviceInstance> device;
    std::unique_ptr<sb::trace::TraceRecorder> recorder;  // its --record wrapper, if any
    sb::IDevice* served = nullptr;                       // what the loop and the guard held
  };
  std::vector<ParkedDevice> parked_devices_;
  sb::IDevice* served_ = nullptr;  // what the loop and the crash guard hold: recorder_ or device_
  bool heat_reported_ = false;     // the current device's nonsense heat was reported
  std::vector<std::unique_ptr<loader::SonifierInstance>> sonifiers_;
  std::vector<uint32_t> render_handles_;       // per scene part, in scene order
  std::vector<uint64_t> uploaded_versions_;    // per item
  std::vector<double> frame_host_ms_;
  std::vector<std::string> ui_messages_;
  // The UI's one-line summary per item, recomputed when the view or geometry changes
  // (curves at once; surfaces once the view has rested, as their checks take milliseconds).
  std::vector<std::string> item_summaries_;
  uint64_t summary_key_ = 0;      // view/geometry state the summaries describe
  bool summary_has_surfaces_ = false;
  double view_changed_at_s_ = 0;
  void refresh_item_summaries(double t_s);
  // The best view ([3.5] for curves, the probe's neighbourhood for surfaces), animated.
  std::unique_ptr<render::ViewAnimation> view_animation_;
  double view_animation_t0_ = 0;
  bool best_view_target(glm::dmat4* rotation);
  void start_best_view(double t_s);
  void step_view_animation(double t_s);
  Report report_;
  double scene_radius4_ = 1.0;  // max |p| over the scene: w of any view lies in [-r, r]
  render::RenderOptions render_options_;  // visual modes: profile "render", then scene's, then --render
  bool shut_down_ = false;
  double last_frame_t_s_ = 0;
  haptics::Calibration calibration_;  // in use for the current device
  bool recording_written_ = true;
  bool screenshot_requested_ = false;
};

// The directory holding assets (shaders, profiles, scenes): SHADOWBENCH_ASSETS, or the
// source tree's assets folder this build came from.
std::string assets_dir();

}  // namespace sb::app
