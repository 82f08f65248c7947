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

#include "app_ui.h"  // WorkshopState
#include "autosave.h"
#include "cli.h"
#include "session_recording.h"
#include "physics_runner.h"
#include "report.h"
#include "scene_edit_service.h"
#include "scene_model.h"
#include "shadow_query_service.h"
#include "view_centre_service.h"
#include "workshop_files.h"

namespace sb::app {

class Session;
class Commands;
class FrameLoop;
class StationLink;
class PluginReloader;

class Application {
 public:
  explicit Application(Options options);
  ~Application();
  Application(const Application&) = delete;
  Application& operator=(const Application&) = delete;

  // [main] Runs to completion; returns the process exit code.
  int run();

 private:
  // [SECTION] set-up, each returning false with a message already printed
  bool load_profile();  // before scan_plugins: the profile may name plugin folders
  void scan_plugins();
  int list_plugins();
  int describe();  // --describe ID
  bool load_workshop();
  void open_audio();

  // [SECTION] running
  int run_scripted();
  int run_interactive();
  void control_step(double t_s);
  void run_script_steps(uint64_t ticks_done);  // the --step actions due by this tick   // events -> sonifiers and report; continuous values
  // The session's per-step checks (failed and disabled plugins), then the log's lines.
  void check_failed_plugins();
  void shutdown();
  bool write_outputs();
  bool save_workshop();            // --save-scene / --save-profile
  void message(int level, const std::string& text);  // to stderr, the UI and the report

  // [SECTION] workshop (app_workshop.cpp): the chooser, stations, autosave, session
  // recording and replay, lead/follow, the presenter window
  bool choose_profile();        // the chooser: without --profile, with a display
  int list_profiles_command();  // --list-profiles [--json]
  bool prepare_workshop();      // before load_workshop: --station, --restore, --replay-session
  bool start_workshop_services();  // once the plugins are chosen: autosave, recorder, link, presenter
  // The scene's view, centre, render options and items (load_workshop's second half).
  bool install_scene(const SceneSpec& scene, const std::string& source, bool inspecting);
  bool replace_scene(const SceneSpec& scene, const std::string& source);  // at run time
  bool go_to_station(size_t i);
  // What --save-scene and the autosave write. With scene_path, edited and added items keep
  // their geometry (surfaces in 4OFF files beside it; a file that cannot be written sets
  // *error and the items fall back to their parameters); without (the MQTT leader, a
  // session record's header), every item is its object's parameters and part ids.
  SceneSpec current_scene_spec(const std::string& scene_path = {}, std::string* error = nullptr);
  // Before each frame: replay, the leader's messages, the recording, the leader's
  // publishing, the autosave; `ticks` the servo ticks done so far.
  void before_frame(uint64_t frame, uint64_t ticks, double t_s);  // t_s: reserved for timed replays
  std::optional<uint64_t> replay_ticks(uint64_t frame) const;  // a replay's ticks before frame
  uint64_t replay_frames() const;
  void publish_lead_state();  // a leader's changes since the last call, to the broker
  void wait_for_leader();  // a scripted follower: the leader's state before the first frame
  void finish_workshop();  // the ordered end: the recording closed, the autosave removed

  Options options_;
  ProfileSpec profile_;
  loader::HostLog log_;
  loader::PluginRegistry registry_;
  loader::ServiceTable services_;
  std::unique_ptr<loader::PluginHost> plugins_;
  core::ShadowFrameExchange frames_;
  SceneModel scene_{frames_};
  SceneService scene_service_{scene_};
  // sb.scene_edit.v1: modes' checked edits, undo, and the grab channel applied each step.
  size_t next_step_ = 0;  // the next --step to run
  SceneEditService scene_edit_{scene_};
  // The 4D simulation of the items whose material is not fixed (sb.physics.v1).
  PhysicsRunner physics_{scene_};
  ShadowQueryService shadow_query_;
  // The screen centre in shadow space: the camera's target and the probe mapping's offset
  // (sb.view_centre.v1); reset on reset view, mode change and object change.
  ViewCentreService view_centre_;
  std::unique_ptr<audio::AudioService> audio_;
  // The window, renderer and UI; destroyed after the session (and before audio).
  std::unique_ptr<FrameLoop> frame_loop_;
  // Device, mode, sonifiers and the servo loop; destroyed before the window and audio.
  std::unique_ptr<Session> session_;
  std::unique_ptr<PluginReloader> reloader_;  // --watch
  std::unique_ptr<Commands> commands_;  // what the UI and the keys ask for, routed to their owner
  std::vector<std::string> ui_messages_;
  Report report_;
  double scene_radius4_ = 1.0;  // max |p| over the scene: w of any view lies in [-r, r]
  bool shut_down_ = false;
  WorkshopState workshop_;
  std::unique_ptr<Autosave> autosave_;
  std::optional<CrashedSession> crashed_;
  double autosave_period_s_ = 0;
  std::unique_ptr<SessionRecorder> session_recorder_;
  std::optional<SessionScript> replay_;
  size_t replay_next_ = 0;
  std::unique_ptr<StationLink> link_;
  std::string lead_last_view_, lead_last_scene_, lead_last_station_, follow_last_scene_;
  std::string follow_last_refusal_;  // the leader's last view refusal said, so it is said once
  // What the leader's scene message depends on, so that a quiet frame compares numbers
  // instead of serialising the scene: the items' geometry and parameters, and the render
  // options; the station, the rotation and the camera likewise for theirs.
  struct LeadKey {
    uint64_t geometry = 0, params = 0;
    render::RenderOptions render;
    size_t station = 0;
    std::array<double, 16> rotation{};
    std::array<double, 7> camera{};
  };
  std::optional<LeadKey> lead_key_;
  bool workshop_ok_ = true;
  bool scene_installed_ = false;
  bool chooser_scanned_ = false;  // the chooser scanned the plugins (every listed profile's folders)  // the first scene is in: --view no longer applies  // false when the session recording failed
  bool recording_written_ = true;
};

// The directory holding assets (shaders, profiles, scenes): SHADOWBENCH_ASSETS, or the
// source tree's assets folder this build came from.
std::string assets_dir();

}  // namespace sb::app
