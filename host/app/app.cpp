// The application: set-up (profile, plugins, scene, window, audio), then a scripted or an
// interactive run, then the ordered shutdown and the outputs. The parts it wires together
// are the session (session.h), the frame loop (frame_loop.h) and the UI's commands
// (commands.h, app_ui.h).
// Index
// [SECTION] set-up
// [SECTION] scripted and interactive runs
// [SECTION] shutdown and outputs
#include "app.h"

#include "app_ui.h"
#include "commands.h"
#include "frame_loop.h"
#include "session.h"
#include "station_link.h"

#include "json_text.h"
#include "plugin_describe.h"
#include "plugin_reload.h"
#include "plugin_template.h"
#include "plugin_validator.h"
#include "scene_info.h"
#include "scene_parts.h"
#include "stop_signals.h"

#include <GLFW/glfw3.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <thread>

#include <nlohmann/json.hpp>

#include <config.h>
#include <core/thread_role.h>
#include <haptics/crash_guard.h>  // install_crash_handlers
#include <render/renderer.h>
#include <render/view_controller.h>
#include <render/window.h>

namespace sb::app {
namespace fs = std::filesystem;

std::string assets_dir() {
  if (const char* env = std::getenv("SHADOWBENCH_ASSETS")) return env;
  const std::string installed = loader::installed_dir("share/shadowbench/assets");
  return installed.empty() ? SB_SOURCE_ASSETS_DIR : installed;
}


// [SECTION] set-up

Application::Application(Options options) : options_(std::move(options)) {
  core::this_thread_role() = core::ThreadRole::Main;
  plugins_ = std::make_unique<loader::PluginHost>(registry_, log_, services_, assets_dir());
  services_.set(SB_SERVICE_SCENE, static_cast<sb::IScene*>(&scene_service_));
  services_.set(SB_SERVICE_SCENE_EDIT, static_cast<sb::ISceneEdit*>(&scene_edit_));
  scene_edit_.set_log([this](const std::string& why) { message(SB_LOG_ERROR, "mode: " + why); });
  // Stateless (everything lives in the frames): one instance serves the
  // modes and the host's own probe-depth lookups.
  services_.set(SB_SERVICE_SHADOW_QUERY, static_cast<sb::IShadowQuery*>(&shadow_query_));
  services_.set(SB_SERVICE_SHADOW_QUERY_V2, static_cast<sb::IShadowQuery2*>(&shadow_query_));
  // Modes move the screen centre for the camera and the hand together.
  services_.set(SB_SERVICE_VIEW_CENTRE, static_cast<sb::IViewCentre*>(&view_centre_));
  services_.set(SB_SERVICE_PHYSICS, static_cast<sb::IPhysics*>(&physics_));
  physics_.set_log([this](const std::string& why) { message(SB_LOG_WARN, why); });
  scene_.set_log([this](const std::string& why) { message(SB_LOG_WARN, why); });
  scene_service_.set_log([this](const std::string& why) { message(SB_LOG_ERROR, "mode: " + why); });
  auto say = [this](int level, const std::string& text) { message(level, text); };
  session_ = std::make_unique<Session>(options_, profile_, *plugins_, services_, frames_, scene_, scene_service_,
                                       shadow_query_, view_centre_, report_, say);
  session_->set_on_mode_gone([this] { scene_edit_.reset(); });  // a going mode's edit is cancelled
  commands_ = std::make_unique<Commands>(*session_, scene_, view_centre_, say);
  frame_loop_ = std::make_unique<FrameLoop>(options_, services_, frames_, scene_, *session_, view_centre_, report_, say);
  commands_->on_best_view = [this] { frame_loop_->start_best_view(frame_loop_->last_frame_t_s()); };
  commands_->on_station = [this](size_t i) { return go_to_station(i); };
  commands_->physics = &physics_;
}

Application::~Application() { shutdown(); }

void Application::message(int level, const std::string& text) {
  static const char* const names[] = {"debug", "info", "warning", "error"};
  std::fprintf(stderr, "shadowbench: %s: %s\n", names[std::clamp(level, 0, 3)], text.c_str());
  if (level >= SB_LOG_WARN) report_.messages.push_back(text);
  ui_messages_.push_back(text);
  if (ui_messages_.size() > 50) ui_messages_.erase(ui_messages_.begin());
}

void Application::scan_plugins() {
  std::vector<std::string> dirs;
  if (options_.plugin_path) dirs = loader::split_path_list(*options_.plugin_path);
  else if (const char* env = std::getenv("SHADOWBENCH_PLUGIN_PATH")) dirs = loader::split_path_list(env);
  else dirs = loader::default_plugin_path();
  for (const std::string& d : options_.plugin_dirs) dirs.push_back(d);
  for (const std::string& d : profile_.plugin_dirs) dirs.push_back(d);
  registry_.scan(dirs);
}

int Application::list_plugins() {
  if (options_.json) {
    nlohmann::json arr = nlohmann::json::array();
    for (const loader::PluginRecord& r : registry_.records()) {
      // The same object --describe prints: descriptor fields and parameters.
      arr.push_back(describe_plugin_isolated(*plugins_, r));
    }
    log_.drain([](const loader::LogLine&) {});
    std::printf("%s\n", json_text(nlohmann::json{{"plugins", arr}}, 2).c_str());
    return 0;
  }
  std::printf("%-16s %-9s %-8s %-7s %s\n", "id", "kind", "state", "version", "file / reason");
  for (const loader::PluginRecord& r : registry_.records()) {
    std::printf("%-16s %-9s %-8s %-7s %s%s%s\n", r.id.empty() ? "-" : r.id.c_str(), loader::kind_name(r.kind),
                r.loaded ? "loaded" : "refused", r.version.c_str(), r.path.c_str(), r.reason.empty() ? "" : ": ",
                r.reason.c_str());
  }
  return 0;
}

int Application::describe() {
  const loader::PluginRecord* record = registry_.find(options_.describe);
  if (!record) {
    // A refused file may carry the id too: say why it was refused.
    for (const loader::PluginRecord& r : registry_.records())
      if (r.id == options_.describe) record = &r;
  }
  if (!record) {
    std::string known;
    for (const loader::PluginRecord& r : registry_.records())
      if (r.loaded) known += (known.empty() ? "" : ", ") + r.id;
    message(SB_LOG_ERROR, "--describe: no plugin with id '" + options_.describe + "' (found: " +
                              (known.empty() ? "none" : known) + ")");
    return 1;
  }
  const nlohmann::json d = describe_plugin_isolated(*plugins_, *record);
  log_.drain([](const loader::LogLine&) {});
  if (options_.json) std::printf("%s\n", json_text(d, 2).c_str());
  else std::fputs(describe_text(d).c_str(), stdout);
  return record->loaded ? 0 : 1;
}

bool Application::load_profile() {
  std::string error;
  const std::string profile_path = options_.profile.empty() ? assets_dir() + "/profiles/default.json" : options_.profile;
  if (auto p = read_profile(profile_path, &error)) {
    profile_ = *p;
  } else if (!options_.profile.empty()) {
    message(SB_LOG_ERROR, error);
    return false;
  } else {
    message(SB_LOG_WARN, error + " (going on without a profile)");
  }
  return true;
}

bool Application::load_workshop() {
  // A replayed session starts from the scene it recorded.
  if (replay_ && replay_->scene) return install_scene(*replay_->scene, options_.replay_session, false);
  std::string error;
  SceneSpec scene;
  // --object items replace the profile's scene; with --scene they are added to that file's items.
  const std::string scene_path = !options_.scene.empty() ? options_.scene : (options_.objects.empty() ? profile_.scene : "");
  if (!scene_path.empty()) {
    auto s = read_scene(scene_path, &error);
    if (!s) {
      message(SB_LOG_ERROR, error);
      return false;
    }
    scene = *s;
  }
  for (const PluginChoice& c : options_.objects) scene.items.push_back({c.id, c.params});
  return install_scene(scene, scene_path, options_.info || !options_.export_format.empty());
}

bool Application::install_scene(const SceneSpec& scene, const std::string& scene_path, bool inspecting) {
  std::string error;
  core::View4 view;
  view.projection = scene.projection == "perspective" ? core::Projection::Perspective : core::Projection::Orthographic;
  view.eye_distance = scene.eye_distance;
  if (scene.rotation) view.rotation = from_row_major(scene.rotation->data());
  if (!scene.view.empty()) {
    auto r = core::parse_view(scene.view, &error);
    if (!r) {
      message(SB_LOG_ERROR, scene_path + ": view: " + error);
      return false;
    }
    view.rotation = *r * view.rotation;
  }
  if (!options_.view.empty() && !scene_installed_) {  // the command line's view is the first scene's
    auto r = core::parse_view(options_.view, &error);
    if (!r) {
      message(SB_LOG_ERROR, "--view: " + error);
      return false;
    }
    view.rotation = *r;
  }
  scene_.set_view(view);
  // The scene's saved centre; kept by the first mode (only a change resets it).
  if (scene.centre) view_centre_.set_centre(scene.centre->data());
  // Render options: the profile's, the scene's on top, then --render.
  render::RenderOptions& render_options = frame_loop_->render_options();
  if (profile_.render) render_options = *profile_.render;
  if (scene.render) render_options = *scene.render;
  if (!options_.render_text.empty() && !render::parse_render_options(options_.render_text, &render_options, &error)) {
    message(SB_LOG_ERROR, "--render: " + error);
    return false;
  }
  // An item that fails (bad parameter, a plugin that throws) is left out with the reason;
  // the rest of the scene still loads, except for --info and --export, whose output
  // would silently lack it.
  bool all_items = true;
  if (!scene_.add_items(*plugins_, scene.items,
                        [&](size_t, const std::string& why) {
                          message(SB_LOG_ERROR, inspecting ? why : why + "; item left out");
                          all_items = false;
                        },
                        stop_requested)) {
    message(SB_LOG_WARN, "stopped while loading " + std::to_string(scene_.items().size()) + " of " +
                             std::to_string(scene.items.size()) + " items");
    return false;
  }
  for (const std::string& note : scene_.take_notes()) message(SB_LOG_WARN, note);
  if (inspecting && !all_items) return false;
  // A bad material or world parameter is named and left at its default; the item loads.
  for (const SceneItemSpec& it : scene.items)
    if (!it.material_error.empty()) message(SB_LOG_ERROR, it.material_source + ": " + it.material_error);
  if (!scene.physics_error.empty()) message(SB_LOG_ERROR, scene.physics_source + ": " + scene.physics_error);
  physics_.set_spec(scene.physics);
  if (scene_.items().empty()) message(SB_LOG_WARN, "the scene is empty: add objects with --object ID or a --scene file");
  scene_radius4_ = 0;
  for (const SceneItem& it : scene_.items()) {
    for (const auto& s : it.surfaces)
      for (const auto& p : s->positions) scene_radius4_ = std::max(scene_radius4_, glm::length(p));
    for (const auto& c : it.curves)
      for (const auto& p : c->positions) scene_radius4_ = std::max(scene_radius4_, glm::length(p));
  }
  if (!(scene_radius4_ > 0)) scene_radius4_ = 1;
  session_->set_scene_radius4(scene_radius4_);
  frame_loop_->set_scene_radius4(scene_radius4_);
  scene_installed_ = true;
  return true;
}

void Application::open_audio() {
  audio::AudioOptions ao;
  ao.wav_out = options_.audio_out;
  ao.assets_dir = assets_dir();
  ao.log = [this](const std::string& s) { message(SB_LOG_WARN, "audio: " + s); };
  std::string error;
  audio_ = audio::AudioService::open(ao, &error);
  if (!error.empty()) message(options_.audio_out.empty() ? SB_LOG_INFO : SB_LOG_ERROR, "audio off: " + error);
  services_.set(SB_SERVICE_AUDIO, static_cast<sb::IAudio*>(audio_.get()));
}

// [SECTION] scripted and interactive runs

int Application::run() {
  if (options_.help) {
    std::fputs(usage_text(), stdout);
    return 0;
  }
  if (options_.version) {
    std::printf("shadowbench %s (plugin ABI %d.%d)\n", SB_VERSION_STRING, SB_ABI_MAJOR, SB_ABI_MINOR);
    return 0;
  }
  // Plugin authors' tools that need no scene.
  if (!options_.validate_plugin.empty()) {
    ValidateOptions vo;
    vo.file = options_.validate_plugin;
    vo.json = options_.json;
    vo.tick_samples = options_.validate_tick_samples;
    vo.params = options_.validate_params;
    vo.tick_budget_us = options_.tick_budget_us;
    return validate_plugin(vo);
  }
  if (!options_.new_plugin.empty())
    return write_plugin_folder(options_.new_plugin[0], options_.new_plugin[1],
                               options_.out_dir.empty() ? "." : options_.out_dir);
  // Ctrl-C or a kill ends a run the same way as closing the window: zero force first.
  // Until a device opens there is no force to zero, so a stop that the loading loops
  // cannot reach in time (one long plugin call) ends the process at once.
  install_stop_signals();
  haptics::install_crash_handlers();  // a crash zeroes every open device before the process dies
  std::optional<ExitSafeSection> setup(std::in_place, "loading plugins");
  if (options_.list_profiles) return list_profiles_command();
  if (!choose_profile()) return stop_requested() ? stopped_status() : 1;
  if (!load_profile()) return 1;
  if (!chooser_scanned_) scan_plugins();
  log_.drain([](const loader::LogLine&) {});
  if (options_.list_plugins) return list_plugins();
  if (!options_.describe.empty()) return describe();
  for (const loader::PluginRecord& r : registry_.records())
    if (!r.loaded) message(SB_LOG_WARN, "plugin " + r.path + " refused: " + r.reason);

  if (!prepare_workshop()) return 1;
  {
    ExitSafeSection loading("loading the scene");
    if (!load_workshop()) return stop_requested() ? stopped_status() : 1;
  }
  if (options_.info || !options_.export_format.empty()) {
    ExitSafeSection analysing("analysing the scene");
    check_failed_plugins();
    glm::dmat4 best;
    if (options_.best_view && frame_loop_->best_view_target(&best)) scene_.set_rotation(best);
    if (options_.info) std::fputs(scene_info(scene_, options_.json, assets_dir() + "/knots/invariants.json").c_str(), stdout);
    std::string error;
    if (!options_.export_format.empty() &&
        !export_scene(scene_, options_.export_format, options_.export_out, &error)) {
      message(SB_LOG_ERROR, error);
      return 1;
    }
    return 0;
  }

  const bool want_window = !options_.headless || !options_.screenshot.empty() || !options_.frames_out.empty();
  if (want_window && !frame_loop_->open_window({*commands_, registry_, profile_, ui_messages_, log_, &workshop_})) {
    if (!options_.scripted()) {
      message(SB_LOG_ERROR, "no display for the interactive workbench; for a scripted run without one use "
                            "--headless (e.g. --headless --ticks 1000 --report r.json), or xvfb-run for pictures");
      return 1;
    }
    if (!options_.screenshot.empty() || !options_.frames_out.empty()) return 1;  // the pictures cannot be made
  }
  if (frame_loop_->ui()) frame_loop_->ui()->set_physics(&physics_);
  open_audio();
  setup.reset();  // from here on a device may be open: only the ordered shutdown may end the run
  if (stop_requested()) return stopped_status();

  haptics::ServoConfig sc;
  sc.rate_hz = options_.servo_rate_hz;
  sc.tick_budget_us = options_.tick_budget_us;
  sc.force_cap_n = profile_.max_force_n.value_or(haptics::DEFAULT_FORCE_CAP_N);
  if (profile_.max_force_n && *profile_.max_force_n > haptics::ABSOLUTE_FORCE_CAP_N)
    message(SB_LOG_WARN, "the profile's haptics.max_force_n (" + std::to_string(*profile_.max_force_n) +
                             " N) is above the host's absolute limit; forces are capped at " +
                             std::to_string(int(haptics::ABSOLUTE_FORCE_CAP_N)) + " N");
  session_->start_servo(sc);

  // A device that cannot open (no window for the mouse, no PHANToM) is not fatal in a
  // session; a scripted run that names its device (or sonifier) has asked for something
  // it cannot do, and a report of a run without it would mislead: it fails.
  std::optional<PluginChoice> device = options_.device ? options_.device : profile_.device;
  if (!device) device = PluginChoice{options_.scripted() ? "simulated" : "mouse", {}};
  const bool device_ok = session_->select_device(*device);
  if (!device_ok && options_.device && options_.scripted()) return 1;
  if (!device_ok && !options_.device && options_.scripted() && device->id != "simulated") {
    // The profile's device (often the mouse) cannot serve a scripted run: use the virtual hand.
    message(SB_LOG_INFO, "using the simulated device for this scripted run");
    session_->select_device(PluginChoice{"simulated", {}});
  }
  std::optional<PluginChoice> mode = options_.mode ? options_.mode : profile_.mode;
  if (!options_.mode && workshop_.station < profile_.stations.size() && profile_.stations[workshop_.station].mode)
    mode = profile_.stations[workshop_.station].mode;
  if (!mode) mode = PluginChoice{"inspect", {}};
  if (!session_->select_mode(*mode) && options_.mode) return 1;
  if (!options_.no_sonifiers) {
    for (const PluginChoice& s : options_.sonifiers.empty() ? profile_.sonifiers : options_.sonifiers)
      if (!session_->add_sonifier(s) && !options_.sonifiers.empty() && options_.scripted()) return 1;
  }

  if (options_.best_view) frame_loop_->start_best_view(0.0);
  if (!start_workshop_services()) {
    shutdown();
    finish_workshop();
    return 1;
  }
  if (options_.watch) {
    auto say = [this](int level, const std::string& text) { message(level, text); };
    reloader_ = std::make_unique<PluginReloader>(registry_, *plugins_, *session_, scene_, say);
    reloader_->watch_loaded();
  }
  const int rc = options_.scripted() ? run_scripted() : run_interactive();
  publish_lead_state();  // the last frame's view reaches the followers too
  const bool saved = save_workshop();
  shutdown();
  finish_workshop();
  check_failed_plugins();  // the last log lines belong in the report
  const bool wrote = write_outputs();
  return rc != 0 ? rc : (wrote && saved && recording_written_ && workshop_ok_ ? 0 : 1);
}

namespace {
// Ticks a scripted run hands the servo thread at once: a few ms of work, a quarter second
// even if every tick ran to the 1 ms tick budget, so a stop is honoured in time.
constexpr uint64_t kLockstepChunkTicks = 256;
}  // namespace

int Application::run_scripted() {
  haptics::ServoLoop* servo = session_->servo();
  FrameLoop& frame = *frame_loop_;
  AppUi* ui = frame.ui();
  const double rate = servo->rate_hz() > 0 ? servo->rate_hz() : options_.servo_rate_hz;
  const uint64_t ticks_per_frame = std::max<uint64_t>(1, uint64_t(std::llround(rate / 60.0)));
  uint64_t frames_total = options_.frames.value_or(replay_frames());
  const uint64_t ticks_total = options_.ticks.value_or(frames_total * ticks_per_frame);
  if (frames_total == 0 && frame.window() && !options_.screenshot.empty()) frames_total = 1;
  if (servo->start(haptics::RunKind::Lockstep) != SB_OK) {
    message(SB_LOG_ERROR, "the servo loop cannot run in lockstep with this device (it owns its servo thread)");
    return 1;
  }
  // With a WAV file the wave writer renders in real time, so pace servo time to the clock.
  const bool paced = !options_.audio_out.empty() && audio_ && !audio_->silent();
  physics_.start(PhysicsRunner::Clock::Lockstep);
  wait_for_leader();
  const auto wall_start = std::chrono::steady_clock::now();
  uint64_t ticks_done = 0, frames_done = 0;
  // Frames are spread evenly over the ticks; the last frame comes after the last tick.
  while ((ticks_done < ticks_total || frames_done < frames_total) && !stop_requested()) {
    uint64_t n = std::min(ticks_per_frame, ticks_total - ticks_done);
    if (frames_total > 0 && ticks_total > 0) {
      const uint64_t due = (frames_done + 1) * ticks_total / frames_total;
      n = due > ticks_done ? due - ticks_done : 0;
    }
    if (const auto due = replay_ticks(frames_done)) n = *due > ticks_done ? *due - ticks_done : 0;
    // In chunks, with the stop flag looked at between them: the servo thread runs a
    // chunk to its end, and a frame may ask for any number of ticks (a recording's
    // 10^18 would otherwise hold a stop until the watchdog's last resort).
    for (uint64_t ran = 0; ran < n && !stop_requested();) {
      const uint64_t chunk = std::min<uint64_t>(n - ran, kLockstepChunkTicks);
      if (servo->run_ticks(chunk) != SB_OK) {
        message(SB_LOG_ERROR, "the servo loop stopped");
        return 1;
      }
      ran += chunk;
      ticks_done += chunk;
    }
    if (stop_requested()) break;
    const double t_s = double(ticks_done) / rate;
    control_step(t_s);
    run_script_steps(ticks_done);
    before_frame(frames_done, ticks_done, t_s);
    frame.step_view_animation(t_s);
    bool rendered = false;
    if (frames_done < frames_total) {
      if (ui && options_.show_ui && frames_done % 30 == 0) {  // stats() sorts: not every frame
        ui->refresh_stats();
        ui->set_fps(60.0);  // scripted frames are one per 1/60 s of servo time
      }
      if (frame.window()) frame.render_frame(t_s, options_.show_ui, {}, frames_done + 1 == frames_total), rendered = true;
      ++frames_done;
    }
    // A step not rendered (no window, or ticks only) is still a frame for the mode: modes
    // that work per frame (rolling_manifold turns the view) behave as they do on screen.
    if (!rendered) frame.mode_frame(t_s, {});
    if (paced) std::this_thread::sleep_until(wall_start + std::chrono::duration<double>(t_s));
  }
  report_.frames = frames_done;
  if (paced) std::this_thread::sleep_for(std::chrono::milliseconds(150));  // let the last tone reach the file
  return 0;
}

namespace {

// GLFW key code for a key name in a profile: "A".."Z", "0".."9", "F1".."F12", "Escape",
// "Space", "Enter", "Tab"; -1 when unknown.
int key_code(const std::string& name) {
  if (name.size() == 1 && name[0] >= 'A' && name[0] <= 'Z') return GLFW_KEY_A + (name[0] - 'A');
  if (name.size() == 1 && name[0] >= 'a' && name[0] <= 'z') return GLFW_KEY_A + (name[0] - 'a');
  if (name.size() == 1 && name[0] >= '0' && name[0] <= '9') return GLFW_KEY_0 + (name[0] - '0');
  if (name.size() >= 2 && name[0] == 'F') {
    int n = std::atoi(name.c_str() + 1);
    if (n >= 1 && n <= 12) return GLFW_KEY_F1 + (n - 1);
  }
  if (name == "Escape") return GLFW_KEY_ESCAPE;
  if (name == "Space") return GLFW_KEY_SPACE;
  if (name == "Enter") return GLFW_KEY_ENTER;
  if (name == "Tab") return GLFW_KEY_TAB;
  if (name == "PageUp") return GLFW_KEY_PAGE_UP;
  if (name == "PageDown") return GLFW_KEY_PAGE_DOWN;
  return -1;
}

struct KeyBindings {
  int screenshot = GLFW_KEY_F12, reset_view = GLFW_KEY_R, quit = GLFW_KEY_ESCAPE, best_view = GLFW_KEY_B;
  int rearm = GLFW_KEY_A;  // clears a latched safety fault
  // Stations: each has a second key (N and P), so a presenter's clicker (PageDown and
  // PageUp) and a keyboard both step.
  int next_station = GLFW_KEY_PAGE_DOWN, previous_station = GLFW_KEY_PAGE_UP;
  int next_station_2 = GLFW_KEY_N, previous_station_2 = GLFW_KEY_P;
};

KeyBindings key_bindings(const std::map<std::string, std::string>& names,
                         const std::function<void(const std::string&)>& warn) {
  KeyBindings k;
  for (const auto& [action, key] : names) {
    int* slot = action == "screenshot" ? &k.screenshot : action == "reset_view" ? &k.reset_view
              : action == "quit" ? &k.quit : action == "best_view" ? &k.best_view
              : action == "rearm" ? &k.rearm : action == "next_station" ? &k.next_station
              : action == "previous_station" ? &k.previous_station : nullptr;
    const int code = key_code(key);
    if (!slot)
      warn("profile key binding '" + action +
           "' is not an action (screenshot, reset_view, quit, best_view, rearm, next_station, previous_station)");
    else if (code < 0) warn("profile key binding " + action + " = '" + key + "' is not a key name");
    else *slot = code;
  }
  return k;
}

}  // namespace

int Application::run_interactive() {
  if (!frame_loop_->window()) return 1;
  render::Window& window = *frame_loop_->window();
  render::Renderer& renderer = *frame_loop_->renderer();
  if (session_->servo()->start(haptics::RunKind::RealTime) != SB_OK) {
    message(SB_LOG_ERROR, "the servo loop did not start");
    return 1;
  }
  physics_.start(PhysicsRunner::Clock::RealTime);
  render::ViewController view_control;
  const KeyBindings keys = key_bindings(profile_.keys, [this](const std::string& m) { message(SB_LOG_WARN, m); });
  const glm::dmat4 initial_rotation = scene_.view().rotation;
  const render::Camera3 initial_camera = renderer.camera();
  commands_->on_reset_view = [this, initial_rotation, initial_camera] {
    scene_.set_rotation(initial_rotation);
    frame_loop_->renderer()->set_camera(initial_camera);
    frame_loop_->reset_camera_zoom();
    view_centre_.reset();
  };
  const auto start = std::chrono::steady_clock::now();
  auto last_fps = start;
  int frames_since = 0;
  double wheel = 0;
  uint64_t frames = 0;
  bool had_focus = true;
  while (!window.should_close() && !stop_requested()) {
    window.poll_events();
    // Focus loss zeroes the force; on return it ramps in again.
    const bool focus = glfwGetWindowAttrib(window.handle(), GLFW_FOCUSED) != 0;
    if (focus != had_focus && session_->device() && session_->device()->get()) {
      session_->focus_changed(focus);
      had_focus = focus;
    }
    std::vector<SbUiEvent> pass_on;
    for (const SbUiEvent& e : window.take_events()) {
      if (e.type == SB_UI_KEY && e.action == 1) {
        if (e.key == keys.quit) window.request_close();
        if (e.key == keys.screenshot) frame_loop_->request_screenshot();
        if (e.key == keys.best_view) commands_->best_view();
        if (e.key == keys.rearm) commands_->rearm();
        if (e.key == keys.reset_view) commands_->reset_view();
        // Ctrl+Z undoes the last edit, Ctrl+Shift+Z redoes it.
        if (e.key == GLFW_KEY_Z && (e.modifiers & 2u)) {
          (e.modifiers & 1u) ? commands_->redo() : commands_->undo();
          continue;
        }
        const size_t st = workshop_.station;
        if ((e.key == keys.next_station || e.key == keys.next_station_2) && st + 1 < profile_.stations.size())
          commands_->go_to_station(st + 1);
        if ((e.key == keys.previous_station || e.key == keys.previous_station_2) && st > 0 && !profile_.stations.empty())
          commands_->go_to_station(st - 1);
      }
      if (e.type == SB_UI_SCROLL && (e.modifiers & 2u)) {  // ctrl+wheel: the mouse probe's depth
        wheel += e.y;
        continue;
      }
      glm::dmat4 rot = scene_.view().rotation;
      render::Camera3 cam = renderer.camera();
      if (view_control.handle(e, &rot, &cam)) {
        scene_.set_rotation(rot);
        renderer.set_camera(cam);
        continue;
      }
      pass_on.push_back(e);
    }
    update_pointer(*frame_loop_->pointer(), wheel);
    const double t_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    control_step(t_s);
    before_frame(frames, session_->servo()->tick_count(), t_s);
    frame_loop_->render_frame(t_s, true, pass_on, false);
    ++frames;
    ++frames_since;
    auto now = std::chrono::steady_clock::now();
    if (now - last_fps > std::chrono::milliseconds(500)) {
      frame_loop_->ui()->set_fps(frames_since / std::chrono::duration<double>(now - last_fps).count());
      frame_loop_->ui()->refresh_stats();
      frames_since = 0;
      last_fps = now;
    }
  }
  report_.frames = frames;
  return 0;
}

void Application::control_step(double t_s) {
  if (reloader_) reloader_->step();  // --watch
  scene_edit_.apply_grabs();  // a tick's grabbed vertices, in the frame the next tick reads
  physics_.control_step(t_s);  // lockstep: the world to t_s; then its positions to the scene
  check_failed_plugins();
  session_->check_failed_device();
  session_->sonify(t_s);
}

void Application::run_script_steps(uint64_t ticks_done) {
  while (next_step_ < options_.steps.size() && options_.steps[next_step_].tick <= ticks_done) {
    const Options::Step& st = options_.steps[next_step_++];
    const bool undo = st.action == "undo";
    const std::string label = undo ? scene_.undo_label() : scene_.redo_label();
    // As Ctrl+Z: refused while a mode's transaction is open (its edit is not a step yet).
    const bool open = scene_.edit_open();
    const bool done = undo ? scene_.undo() : scene_.redo();
    report_.steps.push_back({st.tick, ticks_done, st.action, done, done ? label : std::string()});
    if (!done)
      message(SB_LOG_WARN, "--step " + std::to_string(st.tick) + ":" + st.action + ": " +
                               (open ? "a mode's edit is open" : "nothing to " + st.action));
  }
}

void Application::check_failed_plugins() {
  session_->check_failed_plugins();
  log_.drain([&](const loader::LogLine& l) {
    if (l.level >= SB_LOG_WARN) report_.messages.push_back(l.text);
    ui_messages_.push_back(l.text);
  });
  if (ui_messages_.size() > 50) ui_messages_.erase(ui_messages_.begin(), ui_messages_.end() - 50);
}

// [SECTION] shutdown and outputs

void Application::shutdown() {
  if (shut_down_) return;
  shut_down_ = true;
  physics_.stop();
  // Zero force, disable output, stop the loop, close the device; the last events are
  // handled once the loop stopped.
  recording_written_ = session_->shutdown(log_.dropped(), [this](double t_s) { control_step(t_s); });
  if (audio_) audio_->close();
  nlohmann::json items = nlohmann::json::array();
  for (const SceneItem& it : scene_.items()) {
    size_t v = 0, f = 0, curves = 0;
    for (const auto& s : it.surfaces) v += s->positions.size(), f += s->triangles.size();
    for (const auto& c : it.curves) v += c->positions.size(), ++curves;
    items.push_back({{"object", it.object_id()}, {"vertices", v}, {"faces", f}, {"curves", curves}});
  }
  report_.object_summary = json_text(items);
  report_.physics = physics_.report_json();
  if (!frame_loop_->frame_host_ms().empty()) {
    std::vector<double> sorted = frame_loop_->frame_host_ms();
    std::sort(sorted.begin(), sorted.end());
    report_.frame_host_ms_median = sorted[sorted.size() / 2];
  }
  if (audio_ && audio_->wav_written()) report_.audio = options_.audio_out;  // close() above finalised it
  frame_loop_->close_window();
}

namespace {

PluginChoice choice_of(const std::string& id, sb::IParameters* params) {
  PluginChoice c{id, {}};
  for (const loader::ParamValue& v : loader::read_params(params)) c.params.emplace_back(v.id, loader::format_param(v, params));
  return c;
}

}  // namespace

SceneSpec Application::current_scene_spec(const std::string& scene_path, std::string* error) {
  SceneSpec s;
  std::string unused;
  if (scene_path.empty() || !scene_items_spec(scene_, scene_path, &s.items, error ? error : &unused)) {
    s.items.clear();
    for (const SceneItem& it : scene_.items()) {
      sb::IParameters* p = it.object && it.object->get() ? it.object->get()->parameters() : nullptr;
      SceneItemSpec spec{it.object_id(), choice_of(it.object_id(), p).params};
      for (const PartMeta& m : it.surface_meta) spec.ids.push_back(m.id);
      for (const PartMeta& m : it.curve_meta) spec.ids.push_back(m.id);
      spec.material = it.material;
      s.items.push_back(std::move(spec));
    }
  }
  std::array<double, 16> r{};
  to_row_major(scene_.view().rotation, r.data());
  s.rotation = r;
  s.projection = scene_.view().projection == core::Projection::Perspective ? "perspective" : "orthographic";
  s.eye_distance = scene_.view().eye_distance;
  if (view_centre_.centre() != glm::dvec3(0.0))
    s.centre = std::array<double, 3>{view_centre_.centre().x, view_centre_.centre().y, view_centre_.centre().z};
  s.render = frame_loop_->render_options();
  s.physics = physics_.spec();
  return s;
}

bool Application::save_workshop() {
  std::string error;
  bool ok = true;
  // The run is ending and its mode with it: an edit it left open is cancelled (as when a
  // mode is deactivated), so the scene is saved as of its last step.
  scene_edit_.reset();
  if (!options_.save_scene.empty()) {
    const SceneSpec spec = current_scene_spec(options_.save_scene, &error);
    if (!error.empty()) {
      message(SB_LOG_ERROR, error + " (the scene is not saved)");
      ok = false;
    } else if (!save_atomically(options_.save_scene, scene_to_json(spec), &error)) {
      message(SB_LOG_ERROR, error);
      ok = false;
    }
  }
  if (!options_.save_profile.empty()) {
    ProfileSpec p = profile_;
    p.render = frame_loop_->render_options();
    if (session_->device()) p.calibration = session_->calibration();
    if (!options_.save_scene.empty()) p.scene = fs::absolute(options_.save_scene).string();
    else if (!options_.scene.empty()) p.scene = fs::absolute(options_.scene).string();
    if (auto* d = session_->device(); d && d->get()) p.device = choice_of(d->id(), d->get()->parameters());
    if (auto* m = session_->mode(); m && m->get()) p.mode = choice_of(m->id(), m->get()->parameters());
    p.sonifiers.clear();
    for (auto& son : session_->sonifiers())
      if (son->get()) p.sonifiers.push_back(choice_of(son->id(), son->get()->parameters()));
    if (!save_atomically(options_.save_profile, profile_to_json(p), &error)) {
      message(SB_LOG_ERROR, error);
      ok = false;
    }
  }
  return ok;
}

bool Application::write_outputs() {
  if (options_.report.empty()) return true;
  std::string error;
  if (!save_atomically(options_.report, report_.to_json(), &error)) {
    message(SB_LOG_ERROR, error);
    return false;
  }
  return true;
}

}  // namespace sb::app
