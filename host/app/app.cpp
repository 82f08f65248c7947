// Index
// [SECTION] services the app offers plugins (pointer)
// [SECTION] set-up
// [SECTION] scripted and interactive runs
// [SECTION] shutdown and outputs
#include "app.h"

#include "app_ui.h"
#include "commands.h"
#include "session.h"

#include "crossing_passes.h"
#include "json_text.h"
#include "scene_info.h"
#include "stop_signals.h"

#include <GLFW/glfw3.h>

#include <algorithm>
#include <array>
#include <atomic>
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

#include <shadowbench/sonifier_text.h>

#include <config.h>
#include <core/thread_role.h>
#include <haptics/crash_guard.h>  // install_crash_handlers
#include <render/best_view.h>
#include <render/overlay.h>
#include <render/renderer.h>
#include <render/screenshot.h>
#include <render/ui_panels.h>
#include <render/view_controller.h>
#include <render/window.h>

namespace sb::app {
namespace fs = std::filesystem;

std::string assets_dir() {
  if (const char* env = std::getenv("SHADOWBENCH_ASSETS")) return env;
  return SB_SOURCE_ASSETS_DIR;
}

// [SECTION] services the app offers plugins (pointer)

// The cursor as the mouse device reads it: written by main each frame, read by the
// haptic thread; fields are separate atomics (a torn read mixes two frames, harmless).
class PointerService final : public sb::IPointer {
 public:
  explicit PointerService(GLFWwindow* window) : window_(window) {}
  // [main] Samples GLFW and applies a pending warp.
  void update(double wheel) {
    double x = 0, y = 0;
    int w = 0, h = 0;
    if (warp_pending_.exchange(false)) glfwSetCursorPos(window_, warp_x_.load(), warp_y_.load());
    glfwGetCursorPos(window_, &x, &y);
    glfwGetWindowSize(window_, &w, &h);
    x_ = x;
    y_ = y;
    w_ = w;
    h_ = h;
    wheel_ = wheel;
    uint32_t b = 0;
    for (int i = 0; i < 3; ++i) b |= glfwGetMouseButton(window_, i) == GLFW_PRESS ? (1u << i) : 0u;
    buttons_ = b;
    uint32_t m = 0;
    if (glfwGetKey(window_, GLFW_KEY_LEFT_SHIFT) == GLFW_PRESS || glfwGetKey(window_, GLFW_KEY_RIGHT_SHIFT) == GLFW_PRESS) m |= 1;
    if (glfwGetKey(window_, GLFW_KEY_LEFT_CONTROL) == GLFW_PRESS || glfwGetKey(window_, GLFW_KEY_RIGHT_CONTROL) == GLFW_PRESS) m |= 2;
    if (glfwGetKey(window_, GLFW_KEY_LEFT_ALT) == GLFW_PRESS || glfwGetKey(window_, GLFW_KEY_RIGHT_ALT) == GLFW_PRESS) m |= 4;
    modifiers_ = m;
    inside_ = glfwGetWindowAttrib(window_, GLFW_FOCUSED) && x >= 0 && y >= 0 && x < w && y < h;
  }
  int32_t get(SbPointerState* out) noexcept override {
    if (!out || out->struct_size < sizeof(SbPointerState)) return SB_ERR_SIZE;
    *out = SbPointerState{};
    out->struct_size = sizeof(SbPointerState);
    out->x_px = x_;
    out->y_px = y_;
    out->width_px = w_;
    out->height_px = h_;
    out->wheel = wheel_;
    out->buttons = buttons_;
    out->modifiers = modifiers_;
    out->inside = inside_ ? 1 : 0;
    return SB_OK;
  }
  void warp(double x_px, double y_px) noexcept override {
    warp_x_ = x_px;
    warp_y_ = y_px;
    warp_pending_ = true;
  }

 private:
  GLFWwindow* window_;
  std::atomic<double> x_{0}, y_{0}, w_{1}, h_{1}, wheel_{0}, warp_x_{0}, warp_y_{0};
  std::atomic<uint32_t> buttons_{0}, modifiers_{0};
  std::atomic<bool> inside_{false}, warp_pending_{false};
};

// [SECTION] set-up

Application::Application(Options options) : options_(std::move(options)) {
  core::this_thread_role() = core::ThreadRole::Main;
  plugins_ = std::make_unique<loader::PluginHost>(registry_, log_, services_, assets_dir());
  services_.set(SB_SERVICE_SCENE, static_cast<sb::IScene*>(&scene_service_));
  // Stateless (everything lives in the frames): one instance serves the
  // modes and the host's own probe-depth lookups.
  services_.set(SB_SERVICE_SHADOW_QUERY, static_cast<sb::IShadowQuery*>(&shadow_query_));
  services_.set(SB_SERVICE_SHADOW_QUERY_V2, static_cast<sb::IShadowQuery2*>(&shadow_query_));
  // Modes move the screen centre for the camera and the hand together.
  services_.set(SB_SERVICE_VIEW_CENTRE, static_cast<sb::IViewCentre*>(&view_centre_));
  scene_service_.set_log([this](const std::string& why) { message(SB_LOG_ERROR, "mode: " + why); });
  auto say = [this](int level, const std::string& text) { message(level, text); };
  session_ = std::make_unique<Session>(options_, profile_, *plugins_, services_, frames_, scene_, scene_service_,
                                       shadow_query_, view_centre_, report_, say);
  commands_ = std::make_unique<Commands>(*session_, scene_, view_centre_, say);
  commands_->on_best_view = [this] { start_best_view(last_frame_t_s_); };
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
      arr.push_back({{"id", r.id},
                     {"kind", loader::kind_name(r.kind)},
                     {"file", r.path},
                     {"version", r.version},
                     {"abi", std::to_string(r.abi_major) + "." + std::to_string(r.abi_minor)},
                     {"state", r.loaded ? "loaded" : "refused"},
                     {"reason", r.reason}});
    }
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
  if (!options_.view.empty()) {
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
  if (profile_.render) render_options_ = *profile_.render;
  if (scene.render) render_options_ = *scene.render;
  if (!options_.render_text.empty() && !render::parse_render_options(options_.render_text, &render_options_, &error)) {
    message(SB_LOG_ERROR, "--render: " + error);
    return false;
  }
  // An item that fails (bad parameter, a plugin that throws) is left out with the reason;
  // the rest of the scene still loads, except for --info and --export, whose output
  // would silently lack it.
  const bool inspecting = options_.info || !options_.export_format.empty();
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
  if (inspecting && !all_items) return false;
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
  return true;
}

bool Application::open_window() {
  render::WindowOptions wo;
  wo.width = options_.width;
  wo.height = options_.height;
  wo.visible = !options_.scripted();
  wo.vsync = !options_.scripted();
  wo.imgui = true;
  std::string error;
  window_ = render::Window::create(wo, &error);
  if (!window_) {
    message(SB_LOG_ERROR, "cannot open a window: " + error);
    return false;
  }
  renderer_ = std::make_unique<render::Renderer>();
  overlay_ = std::make_unique<render::Overlay>();
  if (!renderer_->init(&error) || !overlay_->init(&error)) {
    message(SB_LOG_ERROR, "cannot start the renderer: " + error);
    return false;
  }
  crossing_passes_ = std::make_unique<CrossingPasses>();
  if (!crossing_passes_->init(*renderer_, &error)) {
    message(SB_LOG_ERROR, "cannot start the knot-diagram pass: " + error);
    return false;
  }
  render::Camera3 cam;
  cam.distance = 3.2 * std::max(1.0, scene_.shadow_radius());
  renderer_->set_camera(cam);
  pointer_ = std::make_unique<PointerService>(window_->handle());
  services_.set(SB_SERVICE_POINTER, static_cast<sb::IPointer*>(pointer_.get()));
  services_.set(SB_SERVICE_OVERLAY, static_cast<sb::IOverlay*>(overlay_.get()));
  ui_ = std::make_unique<AppUi>(*commands_, UiSources{registry_, profile_, *session_, scene_, item_summaries_,
                                                       ui_messages_, log_});
  ui_->view_.w_min = float(-scene_radius4_);
  ui_->view_.w_max = float(scene_radius4_);
  ui_->view_.eye_distance = scene_.view().eye_distance;
  ui_->view_.perspective = scene_.view().projection == core::Projection::Perspective;
  ui_->view_.render = render_options_;  // the View section edits these from now on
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
  // Ctrl-C or a kill ends a run the same way as closing the window: zero force first.
  // Until a device opens there is no force to zero, so a stop that the loading loops
  // cannot reach in time (one long plugin call) ends the process at once.
  install_stop_signals();
  haptics::install_crash_handlers();  // a crash zeroes every open device before the process dies
  std::optional<ExitSafeSection> setup(std::in_place, "loading plugins");
  if (!load_profile()) return 1;
  scan_plugins();
  log_.drain([](const loader::LogLine&) {});
  if (options_.list_plugins) return list_plugins();
  for (const loader::PluginRecord& r : registry_.records())
    if (!r.loaded) message(SB_LOG_WARN, "plugin " + r.path + " refused: " + r.reason);

  if (options_.demo) {
    if (options_.out_dir.empty()) options_.out_dir = "shadowbench-demo";
    std::error_code ec;
    fs::create_directories(options_.out_dir, ec);
    if (ec) {
      message(SB_LOG_ERROR, options_.out_dir + ": cannot create the output folder: " + ec.message());
      return 1;
    }
    if (options_.screenshot.empty()) options_.screenshot = options_.out_dir + "/shadow.png";
    if (options_.audio_out.empty()) options_.audio_out = options_.out_dir + "/depth_tone.wav";
    if (options_.report.empty()) options_.report = options_.out_dir + "/report.json";
    if (!options_.device) options_.device = PluginChoice{"simulated", {{"figure", "lissajous"}, {"size_m", "0.06"}, {"period_s", "3"}}};
    if (!options_.ticks && !options_.frames) options_.frames = 180;  // 3 s of servo time
    options_.show_ui = true;
  }
  {
    ExitSafeSection loading("loading the scene");
    if (!load_workshop()) return stop_requested() ? stopped_status() : 1;
  }
  if (options_.info || !options_.export_format.empty()) {
    ExitSafeSection analysing("analysing the scene");
    check_failed_plugins();
    glm::dmat4 best;
    if (options_.best_view && best_view_target(&best)) scene_.set_rotation(best);
    if (options_.info) std::fputs(scene_info(scene_, options_.json, assets_dir() + "/knots/invariants.json").c_str(), stdout);
    std::string error;
    if (!options_.export_format.empty() &&
        !export_scene(scene_, options_.export_format, options_.export_out, &error)) {
      message(SB_LOG_ERROR, error);
      return 1;
    }
    return 0;
  }

  const bool want_window = !options_.headless || !options_.screenshot.empty();
  if (want_window && !open_window()) {
    if (!options_.scripted()) {
      message(SB_LOG_ERROR, "no display for the interactive workbench; for a scripted run without one use "
                            "--headless (e.g. --headless --ticks 1000 --report r.json), or xvfb-run for pictures");
      return 1;
    }
    if (!options_.screenshot.empty()) return 1;  // the picture was asked for and cannot be made
  }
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

  // A device that cannot open (no window for the mouse, no PHANToM) is not fatal.
  std::optional<PluginChoice> device = options_.device ? options_.device : profile_.device;
  if (!device) device = PluginChoice{options_.scripted() ? "simulated" : "mouse", {}};
  if (!session_->select_device(*device) && !options_.device && options_.scripted() && device->id != "simulated") {
    // The profile's device (often the mouse) cannot serve a scripted run: use the virtual hand.
    message(SB_LOG_INFO, "using the simulated device for this scripted run");
    session_->select_device(PluginChoice{"simulated", {}});
  }
  std::optional<PluginChoice> mode = options_.mode ? options_.mode : profile_.mode;
  if (!mode) mode = PluginChoice{"inspect", {}};
  if (!session_->select_mode(*mode) && options_.mode) return 1;
  if (!options_.no_sonifiers) {
    for (const PluginChoice& s : options_.sonifiers.empty() ? profile_.sonifiers : options_.sonifiers) session_->add_sonifier(s);
  }

  if (options_.best_view) start_best_view(0.0);
  const int rc = options_.scripted() ? run_scripted() : run_interactive();
  const bool saved = save_workshop();
  shutdown();
  check_failed_plugins();  // the last log lines belong in the report
  const bool wrote = write_outputs();
  if (options_.demo) {
    std::printf("Shadowbench demo done.\n  picture: %s\n  sound:   %s\n  report:  %s\n", options_.screenshot.c_str(),
                options_.audio_out.c_str(), options_.report.c_str());
  }
  return rc != 0 ? rc : (wrote && saved && recording_written_ ? 0 : 1);
}

int Application::run_scripted() {
  haptics::ServoLoop* servo = session_->servo();
  const double rate = servo->rate_hz() > 0 ? servo->rate_hz() : options_.servo_rate_hz;
  const uint64_t ticks_per_frame = std::max<uint64_t>(1, uint64_t(std::llround(rate / 60.0)));
  uint64_t frames_total = options_.frames.value_or(0);
  const uint64_t ticks_total = options_.ticks.value_or(frames_total * ticks_per_frame);
  if (frames_total == 0 && window_ && !options_.screenshot.empty()) frames_total = 1;
  if (servo->start(haptics::RunKind::Lockstep) != SB_OK) {
    message(SB_LOG_ERROR, "the servo loop cannot run in lockstep with this device (it owns its servo thread)");
    return 1;
  }
  // With a WAV file the wave writer renders in real time, so pace servo time to the clock.
  const bool paced = !options_.audio_out.empty() && audio_ && !audio_->silent();
  const auto wall_start = std::chrono::steady_clock::now();
  uint64_t ticks_done = 0, frames_done = 0;
  // Frames are spread evenly over the ticks; the last frame comes after the last tick.
  while ((ticks_done < ticks_total || frames_done < frames_total) && !stop_requested()) {
    uint64_t n = std::min(ticks_per_frame, ticks_total - ticks_done);
    if (frames_total > 0 && ticks_total > 0) {
      const uint64_t due = (frames_done + 1) * ticks_total / frames_total;
      n = due > ticks_done ? due - ticks_done : 0;
    }
    if (n > 0 && servo->run_ticks(n) != SB_OK) {
      message(SB_LOG_ERROR, "the servo loop stopped");
      return 1;
    }
    ticks_done += n;
    const double t_s = double(ticks_done) / rate;
    control_step(t_s);
    step_view_animation(t_s);
    bool rendered = false;
    if (frames_done < frames_total) {
      if (ui_ && options_.show_ui && frames_done % 30 == 0) {  // stats() sorts: not every frame
        ui_->refresh_stats();
        ui_->set_fps(60.0);  // scripted frames are one per 1/60 s of servo time
      }
      if (window_) render_frame(t_s, options_.show_ui, {}, frames_done + 1 == frames_total), rendered = true;
      ++frames_done;
    }
    // A step not rendered (no window, or ticks only) is still a frame for the mode: modes
    // that work per frame (rolling_manifold turns the view) behave as they do on screen.
    if (!rendered) mode_frame(t_s, {});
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
  return -1;
}

struct KeyBindings {
  int screenshot = GLFW_KEY_F12, reset_view = GLFW_KEY_R, quit = GLFW_KEY_ESCAPE, best_view = GLFW_KEY_B;
  int rearm = GLFW_KEY_A;  // clears a latched safety fault
};

KeyBindings key_bindings(const std::map<std::string, std::string>& names,
                         const std::function<void(const std::string&)>& warn) {
  KeyBindings k;
  for (const auto& [action, key] : names) {
    int* slot = action == "screenshot" ? &k.screenshot : action == "reset_view" ? &k.reset_view
              : action == "quit" ? &k.quit : action == "best_view" ? &k.best_view
              : action == "rearm" ? &k.rearm : nullptr;
    const int code = key_code(key);
    if (!slot)
      warn("profile key binding '" + action + "' is not an action (screenshot, reset_view, quit, best_view, rearm)");
    else if (code < 0) warn("profile key binding " + action + " = '" + key + "' is not a key name");
    else *slot = code;
  }
  return k;
}

}  // namespace

int Application::run_interactive() {
  if (!window_) return 1;
  if (session_->servo()->start(haptics::RunKind::RealTime) != SB_OK) {
    message(SB_LOG_ERROR, "the servo loop did not start");
    return 1;
  }
  render::ViewController view_control;
  const KeyBindings keys = key_bindings(profile_.keys, [this](const std::string& m) { message(SB_LOG_WARN, m); });
  const glm::dmat4 initial_rotation = scene_.view().rotation;
  const render::Camera3 initial_camera = renderer_->camera();
  commands_->on_reset_view = [this, initial_rotation, initial_camera] {
    scene_.set_rotation(initial_rotation);
    renderer_->set_camera(initial_camera);
    view_centre_.reset();
  };
  const auto start = std::chrono::steady_clock::now();
  auto last_fps = start;
  int frames_since = 0;
  double wheel = 0;
  uint64_t frames = 0;
  bool had_focus = true;
  while (!window_->should_close() && !stop_requested()) {
    window_->poll_events();
    // Focus loss zeroes the force; on return it ramps in again.
    const bool focus = glfwGetWindowAttrib(window_->handle(), GLFW_FOCUSED) != 0;
    if (focus != had_focus && session_->device() && session_->device()->get()) {
      session_->focus_changed(focus);
      had_focus = focus;
    }
    std::vector<SbUiEvent> pass_on;
    for (const SbUiEvent& e : window_->take_events()) {
      if (e.type == SB_UI_KEY && e.action == 1) {
        if (e.key == keys.quit) window_->request_close();
        if (e.key == keys.screenshot) screenshot_requested_ = true;
        if (e.key == keys.best_view) commands_->best_view();
        if (e.key == keys.rearm) commands_->rearm();
        if (e.key == keys.reset_view) commands_->reset_view();
      }
      if (e.type == SB_UI_SCROLL && (e.modifiers & 2u)) {  // ctrl+wheel: the mouse probe's depth
        wheel += e.y;
        continue;
      }
      glm::dmat4 rot = scene_.view().rotation;
      render::Camera3 cam = renderer_->camera();
      if (view_control.handle(e, &rot, &cam)) {
        scene_.set_rotation(rot);
        renderer_->set_camera(cam);
        continue;
      }
      pass_on.push_back(e);
    }
    pointer_->update(wheel);
    const double t_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    control_step(t_s);
    render_frame(t_s, true, pass_on, false);
    ++frames;
    ++frames_since;
    auto now = std::chrono::steady_clock::now();
    if (now - last_fps > std::chrono::milliseconds(500)) {
      ui_->set_fps(frames_since / std::chrono::duration<double>(now - last_fps).count());
      ui_->refresh_stats();
      frames_since = 0;
      last_fps = now;
    }
  }
  report_.frames = frames;
  return 0;
}

void Application::control_step(double t_s) {
  check_failed_plugins();
  session_->check_failed_device();
  session_->sonify(t_s);
}

void Application::check_failed_plugins() {
  session_->check_failed_plugins();
  log_.drain([&](const loader::LogLine& l) {
    if (l.level >= SB_LOG_WARN) report_.messages.push_back(l.text);
    ui_messages_.push_back(l.text);
  });
  if (ui_messages_.size() > 50) ui_messages_.erase(ui_messages_.begin(), ui_messages_.end() - 50);
}

void Application::sync_renderer() {
  auto& items = scene_.items();
  if (uploaded_versions_.size() != items.size()) {
    renderer_->clear();
    render_handles_.clear();
    uploaded_versions_.assign(items.size(), 0);
  }
  // With crossing marks or the cutaway on, the marks pass draws the surfaces instead.
  const bool renderer_draws_surfaces = !CrossingPasses::draws_surfaces(render_options_);
  bool changed = renderer_draws_surfaces != surfaces_uploaded_;
  surfaces_uploaded_ = renderer_draws_surfaces;
  for (size_t i = 0; i < items.size(); ++i) changed |= uploaded_versions_[i] != items[i].geometry_version;
  if (!changed) return;
  // Geometry changed (a rebuild or visibility): re-upload everything; rare, never per rotation.
  renderer_->clear();
  render_handles_.clear();
  static const glm::vec4 palette[] = {{0.85f, 0.62f, 0.30f, 1}, {0.35f, 0.65f, 0.90f, 1}, {0.55f, 0.80f, 0.45f, 1},
                                      {0.85f, 0.45f, 0.60f, 1}};
  size_t k = 0;
  for (size_t i = 0; i < items.size(); ++i) {
    uploaded_versions_[i] = items[i].geometry_version;
    if (!items[i].visible) continue;
    render::ItemStyle style;
    style.colour = palette[k++ % 4];
    if (renderer_draws_surfaces)
      for (const auto& s : items[i].surfaces) render_handles_.push_back(renderer_->add_surface(*s, style));
    for (const auto& c : items[i].curves) render_handles_.push_back(renderer_->add_curve(*c, style));
  }
}

void Application::mode_frame(double t_s, const std::vector<SbUiEvent>& ui_events) {
  loader::ModeInstance* mode = session_->mode();
  if (!mode || !mode->get() || !frames_.latest()) return;
  SbFrameInput in{};
  in.struct_size = sizeof in;
  in.t_s = t_s;
  in.ui_event_count = uint32_t(ui_events.size());
  in.ui_events = ui_events.data();
  in.view = &frames_.latest()->abi();
  if (!mode->check("frame", mode->get()->frame(&in))) session_->retire_disabled_plugins();  // out of the loop before the next tick
}

void Application::render_frame(double t_s, bool draw_ui, const std::vector<SbUiEvent>& ui_events, bool last) {
  window_->make_current();
  last_frame_t_s_ = t_s;
  step_view_animation(t_s);
  if (ui_) render_options_ = ui_->view_.render;
  sync_renderer();
  crossing_passes_->update(scene_, render_options_, frames_.latest() ? frames_.latest()->generation() : 0,
                           options_.scripted());
  window_->begin_ui_frame();
  overlay_->begin_frame();
  mode_frame(t_s, ui_events);
  // The camera looks at the centre the mode (or the scene) chose this frame;
  // the probe's shadow position already includes it (the servo loop adds it).
  {
    render::Camera3 cam = renderer_->camera();
    cam.target = view_centre_.centre();
    renderer_->set_camera(cam);
  }
  // The probe, always on top so it is never lost behind a sheet.
  const haptics::ProbeSnapshot probe = session_->latest_probe();
  const bool have_device = session_->device() != nullptr;
  if (probe.valid && have_device) {
    static const float colour[4] = {1.0f, 1.0f, 0.2f, 1.0f};
    overlay_->set_depth_test(false);
    overlay_->point(probe.position, colour, 10.0f);
  }
  if (draw_ui && ui_) {
    refresh_item_summaries(t_s);
    render::draw_panels(*ui_);
  }
  render::RenderSettings rs = renderer_->settings();
  if (ui_) {
    rs.depth_colour = ui_->view_.depth_colour;
    rs.w_min = ui_->view_.w_min;
    rs.w_max = ui_->view_.w_max;
  }
  renderer_->set_settings(rs);
  renderer_->set_view(scene_.view());
  // Options from the UI (seeded from profile/scene/--render), and
  // the probe for the tunnel and the trail (its w: the depth of the sheet under it).
  if (ui_) render_options_ = ui_->view_.render;
  renderer_->set_options(render_options_);
  renderer_->set_probe(glm::dvec3(probe.position[0], probe.position[1], probe.position[2]), probe.valid && have_device);
  if (probe.valid && have_device && render_options_.probe_trail.on) {
    renderer_->add_probe_sample(glm::dvec3(probe.position[0], probe.position[1], probe.position[2]),
                                session_->probe_depth_w(probe));
  }
  int fw = 0, fh = 0;
  window_->framebuffer_size(&fw, &fh);
  render::FrameStats st = renderer_->render(fw, fh, overlay_.get());
  frame_host_ms_.push_back(st.host_ms);
  window_->render_ui();
  if (screenshot_requested_ || (last && !options_.screenshot.empty())) {
    std::string path = options_.screenshot;
    if (path.empty()) path = "shadowbench-" + std::to_string(std::time(nullptr)) + ".png";
    std::string error;
    // A requested size is rendered again offscreen, independent of the window.
    bool saved = false;
    if (options_.shot_width > 0 && (options_.shot_width != fw || options_.shot_height != fh)) {
      render::OffscreenTarget shot;
      saved = shot.create(options_.shot_width, options_.shot_height, &error);
      if (saved) {
        shot.bind();
        renderer_->render(options_.shot_width, options_.shot_height, overlay_.get());
        saved = render::save_png(path, options_.shot_width, options_.shot_height, &error);
        render::OffscreenTarget::unbind();
      }
    } else {
      saved = render::save_png(path, fw, fh, &error);
    }
    if (!saved) message(SB_LOG_ERROR, error);
    else report_.screenshot = path;
    if (screenshot_requested_) message(SB_LOG_INFO, "screenshot saved to " + path);
    screenshot_requested_ = false;
  }
  window_->swap_buffers();
}

bool Application::best_view_target(glm::dmat4* rotation) {
  std::vector<const core::Curve*> curves;
  for (const SceneItem& it : scene_.items())
    if (it.visible)
      for (const auto& c : it.curves) curves.push_back(c.get());
  if (!curves.empty()) {
    *rotation = render::best_knot_view(curves, scene_.view()).rotation;
    return true;
  }
  // Surfaces: the neighbourhood under the probe (or the scene centre), a fifth of its size.
  const haptics::ProbeSnapshot probe = session_->latest_probe();
  const glm::dvec3 at = probe.valid ? glm::dvec3(probe.position[0], probe.position[1], probe.position[2]) : glm::dvec3(0.0);
  glm::dvec4 centre;
  const core::Surface* surface = nullptr;
  if (!scene_.nearest_surface_vertex(at, &centre, &surface)) return false;
  const auto faces = render::faces_near(*surface, centre, 0.2 * scene_radius4_);
  if (faces.empty()) return false;
  *rotation = render::best_area_view(*surface, faces, scene_.view()).rotation;
  return true;
}

void Application::start_best_view(double t_s) {
  glm::dmat4 target;
  if (!best_view_target(&target)) {
    message(SB_LOG_WARN, "best view: the scene has nothing to look at");
    return;
  }
  view_animation_ = std::make_unique<render::ViewAnimation>();
  view_animation_->start(scene_.view().rotation, target, 1.0);
  view_animation_t0_ = t_s;
}

void Application::step_view_animation(double t_s) {
  if (!view_animation_) return;
  const double t = t_s - view_animation_t0_;
  scene_.set_rotation(view_animation_->at(t));
  if (view_animation_->done(t)) view_animation_.reset();
}

void Application::refresh_item_summaries(double t_s) {
  const uint64_t key = frames_.latest() ? frames_.latest()->generation() : 0;  // bumps on view and geometry changes
  if (key != summary_key_) {
    summary_key_ = key;
    view_changed_at_s_ = t_s;
    summary_has_surfaces_ = false;
    item_summaries_.clear();
    for (size_t i = 0; i < scene_.items().size(); ++i)
      item_summaries_.push_back(item_summary(scene_.items()[i], i, scene_.view(), assets_dir() + "/knots/invariants.json",
                                             false));
  } else if (!summary_has_surfaces_ && t_s - view_changed_at_s_ > 0.4) {
    summary_has_surfaces_ = true;
    for (size_t i = 0; i < scene_.items().size() && i < item_summaries_.size(); ++i)
      if (!scene_.items()[i].surfaces.empty())
        item_summaries_[i] = item_summary(scene_.items()[i], i, scene_.view(), assets_dir() + "/knots/invariants.json", true);
  }
}

// [SECTION] shutdown and outputs

void Application::shutdown() {
  if (shut_down_) return;
  shut_down_ = true;
  // Zero force, disable output, stop the loop, close the device; the last events are
  // handled once the loop stopped.
  recording_written_ = session_->shutdown(log_.dropped(), [this](double t_s) { control_step(t_s); });
  if (audio_) audio_->close();
  nlohmann::json items = nlohmann::json::array();
  for (const SceneItem& it : scene_.items()) {
    size_t v = 0, f = 0, curves = 0;
    for (const auto& s : it.surfaces) v += s->positions.size(), f += s->triangles.size();
    for (const auto& c : it.curves) v += c->positions.size(), ++curves;
    items.push_back({{"object", it.object->id()}, {"vertices", v}, {"faces", f}, {"curves", curves}});
  }
  report_.object_summary = json_text(items);
  if (!frame_host_ms_.empty()) {
    std::vector<double> sorted = frame_host_ms_;
    std::sort(sorted.begin(), sorted.end());
    report_.frame_host_ms_median = sorted[sorted.size() / 2];
  }
  if (audio_ && audio_->wav_written()) report_.audio = options_.audio_out;  // close() above finalised it
  overlay_.reset();
  renderer_.reset();
  services_.set(SB_SERVICE_POINTER, nullptr);
  pointer_.reset();
  window_.reset();
}

namespace {

PluginChoice choice_of(const std::string& id, sb::IParameters* params) {
  PluginChoice c{id, {}};
  for (const loader::ParamValue& v : loader::read_params(params)) c.params.emplace_back(v.id, loader::format_param(v, params));
  return c;
}

}  // namespace

bool Application::save_workshop() {
  std::string error;
  bool ok = true;
  if (!options_.save_scene.empty()) {
    SceneSpec s;
    for (const SceneItem& it : scene_.items()) {
      sb::IParameters* p = it.object->get() ? it.object->get()->parameters() : nullptr;
      s.items.push_back({it.object->id(), choice_of(it.object->id(), p).params});
    }
    std::array<double, 16> r{};
    to_row_major(scene_.view().rotation, r.data());
    s.rotation = r;
    s.projection = scene_.view().projection == core::Projection::Perspective ? "perspective" : "orthographic";
    s.eye_distance = scene_.view().eye_distance;
    if (view_centre_.centre() != glm::dvec3(0.0))
      s.centre = std::array<double, 3>{view_centre_.centre().x, view_centre_.centre().y, view_centre_.centre().z};
    s.render = render_options_;
    if (!save_atomically(options_.save_scene, scene_to_json(s), &error)) {
      message(SB_LOG_ERROR, error);
      ok = false;
    }
  }
  if (!options_.save_profile.empty()) {
    ProfileSpec p = profile_;
    p.render = render_options_;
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
