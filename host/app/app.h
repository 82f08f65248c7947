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
#include "scene_edit_service.h"
#include "scene_model.h"
#include "shadow_query_service.h"
#include "view_centre_service.h"
#include "workshop_files.h"

namespace sb::app {

class Session;
class Commands;
class FrameLoop;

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
  ShadowQueryService shadow_query_;
  // The screen centre in shadow space: the camera's target and the probe mapping's offset
  // (sb.view_centre.v1); reset on reset view, mode change and object change.
  ViewCentreService view_centre_;
  std::unique_ptr<audio::AudioService> audio_;
  // The window, renderer and UI; destroyed after the session (and before audio).
  std::unique_ptr<FrameLoop> frame_loop_;
  // Device, mode, sonifiers and the servo loop; destroyed before the window and audio.
  std::unique_ptr<Session> session_;
  std::unique_ptr<Commands> commands_;  // what the UI and the keys ask for, routed to their owner
  std::vector<std::string> ui_messages_;
  Report report_;
  double scene_radius4_ = 1.0;  // max |p| over the scene: w of any view lies in [-r, r]
  bool shut_down_ = false;
  bool recording_written_ = true;
};

// The directory holding assets (shaders, profiles, scenes): SHADOWBENCH_ASSETS, or the
// source tree's assets folder this build came from.
std::string assets_dir();

}  // namespace sb::app
