// Index
// [SECTION] services the app offers plugins (pointer)
// [SECTION] the UI model
// [SECTION] set-up
// [SECTION] plugins: device, mode, sonifiers
// [SECTION] scripted and interactive runs
// [SECTION] shutdown and outputs
#include "app.h"

#include "crossing_passes.h"
#include "json_text.h"
#include "scene_info.h"
#include "shadow_query_service.h"
#include "stop_signals.h"

#include <shadowbench/mode_stats.h>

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
#include <haptics/crash_guard.h>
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

// [SECTION] the UI model

class AppUi final : public render::UiModel {
 public:
  explicit AppUi(Application& app) : app_(app) {}
  std::vector<render::PluginRow> plugins() override {
    std::vector<render::PluginRow> rows;
    for (const loader::PluginRecord& r : app_.registry_.records())
      rows.push_back({r.id.empty() ? fs::path(r.path).filename().string() : r.id, loader::kind_name(r.kind), r.path,
                      r.version, r.loaded, r.reason});
    return rows;
  }
  std::vector<render::SceneItemRow> items() override {
    std::vector<render::SceneItemRow> rows;
    auto& items = app_.scene_.items();
    for (size_t i = 0; i < items.size(); ++i) {
      SceneItem& it = items[i];
      rows.push_back({it.object->id(), it.object->get() ? it.object->get()->parameters() : nullptr, it.visible,
                      i < app_.item_summaries_.size() ? app_.item_summaries_[i] : ""});
    }
    return rows;
  }
  void on_param_changed(size_t item, uint32_t param_index) override {
    auto& items = app_.scene_.items();
    if (item >= items.size() || !items[item].object->get()) return;
    SbParamInfo info{};
    info.struct_size = sizeof info;
    sb::IParameters* p = items[item].object->get()->parameters();
    if (!p || p->info(param_index, &info) != SB_OK || !(info.flags & SB_PARAM_REBUILD)) return;
    std::string error;
    if (!app_.scene_.rebuild(item, &error)) app_.message(SB_LOG_ERROR, error);
    else app_.view_centre_.reset();  // the object changed: the old centre means nothing now
  }
  void on_item_visible(size_t item, bool visible) override {
    auto& items = app_.scene_.items();
    if (item < items.size()) {
      items[item].visible = visible;
      ++items[item].geometry_version;
      app_.scene_.publish();
      app_.view_centre_.reset();
    }
  }
  render::Picker modes() override { return picker(SB_KIND_MODE, app_.mode_ ? app_.mode_->id() : ""); }
  void on_mode_selected(const std::string& id) override { app_.select_mode(PluginChoice{id, {}}); }
  render::Picker devices() override { return picker(SB_KIND_DEVICE, app_.device_ ? app_.device_->id() : ""); }
  void on_device_selected(const std::string& id) override { app_.select_device(PluginChoice{id, {}}); }
  std::vector<render::SonifierRow> sonifiers() override {
    std::vector<render::SonifierRow> rows;
    for (const std::string& id : offered(SB_KIND_SONIFIER)) {
      bool on = std::any_of(app_.sonifiers_.begin(), app_.sonifiers_.end(), [&](auto& s) { return s->id() == id; });
      rows.push_back({id, on});
    }
    return rows;
  }
  void on_sonifier_enabled(const std::string& id, bool enabled) override {
    if (enabled) app_.add_sonifier(PluginChoice{id, {}});
    else app_.remove_sonifier(id);
  }
  render::ViewUiState view_state() override { return view_; }
  void on_best_view() override { app_.start_best_view(app_.last_frame_t_s_); }
  void on_rearm() override { app_.rearm_force(); }
  bool calibration(Calibration* out) override {
    if (!app_.device_) return false;
    const haptics::Calibration& c = app_.calibration_;
    out->su_per_m = c.su_per_m;
    for (int i = 0; i < 3; ++i) {
      out->centre_m[i] = c.centre_m[i];
      out->flip[i] = c.sign[i] < 0;
    }
    for (int k = 0; k < 6; ++k)
      if (kOrders[k][0] == c.axis[0] && kOrders[k][1] == c.axis[1]) out->axis_order = k;
    return true;
  }
  void on_calibration_changed(const Calibration& in) override {
    haptics::Calibration c;
    c.su_per_m = in.su_per_m;
    for (int i = 0; i < 3; ++i) {
      c.centre_m[i] = in.centre_m[i];
      c.axis[i] = kOrders[in.axis_order][i];
      c.sign[i] = in.flip[i] ? -1.0 : 1.0;
    }
    if (app_.servo_->set_calibration(c)) app_.calibration_ = c;
  }
  void on_calibration_auto() override {
    if (!app_.device_ || !app_.device_->get()) return;
    SbDeviceCaps caps{};
    caps.struct_size = sizeof caps;
    app_.device_->get()->capabilities(&caps);
    const haptics::Calibration c = haptics::calibration_for_workspace(caps, 1.1 * app_.scene_.shadow_radius());
    if (app_.servo_->set_calibration(c)) app_.calibration_ = c;
  }
  static constexpr int kOrders[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  void on_view_state_changed(const render::ViewUiState& s) override {
    view_ = s;
    core::View4 v = app_.scene_.view();
    v.projection = s.perspective ? core::Projection::Perspective : core::Projection::Orthographic;
    v.eye_distance = s.eye_distance;
    app_.scene_.set_view(v);
  }
  render::StatusInfo status() override {
    render::StatusInfo st;
    if (app_.servo_) {
      st.servo_hz = app_.servo_->rate_hz();
      haptics::TickStats ts = stats_cache_;
      st.tick_us = ts.median_us;
    }
    st.fps = fps_;
    st.force_fault = app_.servo_ && app_.servo_->fault_latched();
    st.messages = app_.ui_messages_;
    st.servo_scheduling = scheduling_cache_;
    st.stalls = stalls_cache_;
    st.log_lines_dropped = app_.log_.dropped();
    for (auto& s : app_.sonifiers_) {  // e.g. gauss_narrator's code so far
      if (!s->get()) continue;
      auto* text = static_cast<sb::ISonifierText*>(s->get()->query_interface(SB_INTERFACE_SONIFIER_TEXT));
      if (text && text->text() && *text->text()) st.narration += (st.narration.empty() ? "" : "  ") + std::string(text->text());
    }
    return st;
  }
  void set_fps(double fps) { fps_ = fps; }
  void refresh_stats() {
    if (!app_.servo_) return;
    stats_cache_ = app_.servo_->stats();
    scheduling_cache_ = app_.servo_->servo_scheduling();
    stalls_cache_ = app_.servo_->safety_counters().stalls;
  }
  render::ViewUiState view_{};

 private:
  // The ids the pickers offer: the profile's list when it has one, else every loaded one.
  std::vector<std::string> offered(uint32_t kind) {
    std::vector<std::string> ids = app_.registry_.ids_of_kind(kind);
    const auto& allow = app_.profile_.plugins;
    if (allow.empty()) return ids;
    std::vector<std::string> out;
    for (const std::string& id : ids)
      if (std::find(allow.begin(), allow.end(), id) != allow.end()) out.push_back(id);
    return out;
  }
  render::Picker picker(uint32_t kind, const std::string& current) { return {offered(kind), current}; }
  Application& app_;
  double fps_ = 0;
  haptics::TickStats stats_cache_;
  std::string scheduling_cache_;
  uint64_t stalls_cache_ = 0;
};

// [SECTION] set-up

Application::Application(Options options) : options_(std::move(options)) {
  core::this_thread_role() = core::ThreadRole::Main;
  plugins_ = std::make_unique<loader::PluginHost>(registry_, log_, services_, assets_dir());
  services_.set(SB_SERVICE_SCENE, static_cast<sb::IScene*>(&scene_service_));
  // The shadow query is stateless (everything lives in the frames): one instance serves the
  // modes and the host's own probe-depth lookups.
  services_.set(SB_SERVICE_SHADOW_QUERY, static_cast<sb::IShadowQuery*>(&shadow_query_));
  services_.set(SB_SERVICE_SHADOW_QUERY_V2, static_cast<sb::IShadowQuery2*>(&shadow_query_));
  // Modes move the screen centre for the camera and the hand together.
  services_.set(SB_SERVICE_VIEW_CENTRE, static_cast<sb::IViewCentre*>(&view_centre_));
  scene_service_.set_log([this](const std::string& why) { message(SB_LOG_ERROR, "mode: " + why); });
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
  // The scene's saved view centre; kept by the first mode (only a change resets it).
  if (scene.centre) view_centre_.set_centre(scene.centre->data());
  // Visual modes: the profile's render options, the scene's on top, then --render.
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
  ui_ = std::make_unique<AppUi>(*this);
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

// [SECTION] plugins: device, mode, sonifiers

namespace {

// "FILE:LINE: " when a profile gave the choice: refusals name where it was.
std::string from_file(const PluginChoice& choice) { return choice.source.empty() ? "" : choice.source + ": "; }

bool apply_params(sb::IParameters* params, const PluginChoice& choice, const char* kind, std::string* error) {
  for (size_t i = 0; i < choice.params.size(); ++i) {
    const auto& [k, v] = choice.params[i];
    std::string why;
    if (!loader::set_param_text(params, k, v, &why)) {
      const std::string at = i < choice.param_sources.size() ? choice.param_sources[i] + ": " : from_file(choice);
      *error = at + kind + " '" + choice.id + "' " + why;
      return false;
    }
  }
  return true;
}

}  // namespace

bool Application::select_device(const PluginChoice& choice) {
  settle_parked_devices();
  if (!parked_devices_.empty()) {
    message(SB_LOG_ERROR, "the servo loop has not let go of the previous device yet; choose '" + choice.id +
                              "' again in a moment");
    return false;
  }
  std::string error;
  auto dev = plugins_->create_device(choice.id, &error);
  if (!dev) {
    message(SB_LOG_ERROR, from_file(choice) + "device: " + error);
    return false;
  }
  if (!apply_params(dev->get()->parameters(), choice, "device", &error)) {
    message(SB_LOG_ERROR, error);
    return false;
  }
  SbDeviceCaps model{};
  model.struct_size = sizeof model;
  if (dev->get()->capabilities(&model) == SB_OK && (model.flags & SB_DEVICE_USES_POINTER) &&
      !services_.get(SB_SERVICE_POINTER)) {
    message(options_.scripted() ? SB_LOG_INFO : SB_LOG_ERROR,
            "device '" + choice.id + "' needs a window and there is none");
    return false;
  }
  // --record puts a recorder between the servo loop and the first device it is asked for.
  std::unique_ptr<sb::trace::TraceRecorder> recorder;
  if (!options_.record.empty() && !recorder_) {
    const size_t capacity = options_.ticks ? size_t(*options_.ticks) + 16
                            : options_.frames ? size_t(*options_.frames) * 20 + 16
                                              : size_t(600000);  // ten minutes at 1 kHz
    recorder = std::make_unique<sb::trace::TraceRecorder>(dev->get(), choice.id, capacity);
  }
  sb::IDevice* served = recorder ? static_cast<sb::IDevice*>(recorder.get()) : dev->get();
  const int32_t opened = served->open();
  if (opened == SB_ERR_EXCEPTION) dev->check("open", opened);
  if (opened != SB_OK) {
    const std::string why = dev->context().last_error();
    message(SB_LOG_ERROR, "device '" + choice.id + "' did not open" + (why.empty() ? "" : ": " + why) +
                              "; going on without a device");
    return false;
  }
  haptics::guard_device(served);  // from now until close, a crash zeroes its force
  SbDeviceCaps caps{};
  caps.struct_size = sizeof caps;
  const bool have_caps = dev->get()->capabilities(&caps) == SB_OK;
  // Hand the new device to the loop first: it zeroes the old one's force and lets go.
  const int32_t handed = servo_->set_device(served);
  // Timed out: the loop took the new device but may still use the old one (parked below).
  const bool timed_out = handed == SB_ERR_STATE && servo_->requested_device() == served;
  if (const int32_t rc = handed; rc != SB_OK && !timed_out) {
    haptics::unguard_device(served);
    dev->get()->close();
    const char* bad_limits = have_caps ? haptics::device_limits_problem(caps) : nullptr;
    if (rc == SB_ERR_INVALID_ARGUMENT && bad_limits) {
      char values[96];
      std::snprintf(values, sizeof values, "max_force_n = %g N, continuous_force_n = %g N", caps.max_force_n,
                    caps.continuous_force_n);
      message(SB_LOG_ERROR, "device plugin '" + choice.id + "' (" + dev->path() + ") declares " + values + ": " +
                                bad_limits + "; device refused, going on with the previous one");
    } else if (rc == SB_ERR_STATE) {
      message(SB_LOG_ERROR, "device '" + choice.id + "': the servo loop is still busy with an earlier change; "
                            "going on with the previous one");
    } else {
      message(SB_LOG_ERROR, "device '" + choice.id + "' gave no capabilities; going on with the previous one");
    }
    return false;
  }
  if ((caps.flags & SB_DEVICE_FORCE_OUTPUT) && caps.max_force_n > servo_->force_cap_n()) {
    char line[160];
    std::snprintf(line, sizeof line, "declares a peak force of %g N; forces are capped at %g N", caps.max_force_n,
                  servo_->force_cap_n());
    message(SB_LOG_WARN, "device '" + choice.id + "' " + line + " (the profile's haptics.max_force_n, default " +
                             std::to_string(int(haptics::DEFAULT_FORCE_CAP_N)) + " N, at most " +
                             std::to_string(int(haptics::ABSOLUTE_FORCE_CAP_N)) + " N)");
  }
  heat_reported_ = false;
  // The profile's calibration when it has one, else the workspace box mapped onto the shadow.
  const haptics::Calibration cal = profile_.calibration ? *profile_.calibration
                                   : haptics::calibration_for_workspace(caps, 1.1 * scene_.shadow_radius());
  servo_->set_calibration(cal);
  calibration_ = cal;
  report_.su_per_m = cal.su_per_m;
  for (int i = 0; i < 3; ++i) report_.centre_m[i] = cal.centre_m[i];
  if (timed_out) {
    message(SB_LOG_WARN, "the servo loop did not take device '" + choice.id +
                             "' in time; the previous device stays open (output off) until it lets go");
    parked_devices_.push_back({std::move(device_), std::move(recorder_), served_});
  } else {
    haptics::unguard_device(served_);
    if (device_ && device_->get()) device_->get()->close();
    if (recorder_) write_recording();  // a device swap ends the recording of the old one
  }
  device_ = std::move(dev);
  if (recorder) recorder_ = std::move(recorder);
  served_ = served;
  report_.device = choice.id;
  return true;
}

bool Application::select_mode(const PluginChoice& choice) {
  std::string error;
  auto mode = plugins_->create_mode(choice.id, &error);
  if (!mode) {
    message(SB_LOG_ERROR, from_file(choice) + "mode: " + error);
    return false;
  }
  if (!apply_params(mode->get()->parameters(), choice, "mode", &error)) {
    message(SB_LOG_ERROR, error);
    return false;
  }
  // Never two modes active at once: the loop lets go of the old one (zero force), it is
  // deactivated, then the new one is activated and handed over (the filter is reset).
  if (mode_) {
    retire_mode(std::move(mode_));
    report_.mode.clear();
    view_centre_.reset();  // a new mode starts with the view centre at the origin
  }
  if (!parked_modes_.empty()) {
    message(SB_LOG_ERROR, "the servo loop has not let go of the previous mode yet; choose '" + choice.id +
                              "' again in a moment");
    return false;
  }
  if (!mode->check("activate", mode->get()->activate())) {
    message(SB_LOG_ERROR, "mode '" + choice.id + "' did not activate: " + mode->context().last_error());
    return false;
  }
  if (!servo_->set_mode(mode->get())) {
    message(SB_LOG_ERROR, "the servo loop did not take the new mode '" + choice.id + "' in time");
    // Timed out: the haptic thread may take it any moment, so it stays active and alive
    // until the loop has let go of it again. Refused: the loop never saw it.
    if (servo_->requested_mode() == mode->get()) retire_mode(std::move(mode));
    else mode->get()->deactivate();
    return false;
  }
  mode_ = std::move(mode);
  report_.mode = choice.id;
  return true;
}

bool Application::add_sonifier(const PluginChoice& choice) {
  std::string error;
  auto son = plugins_->create_sonifier(choice.id, &error);
  if (!son) {
    message(SB_LOG_ERROR, from_file(choice) + "sonifier: " + error);
    return false;
  }
  if (!apply_params(son->get()->parameters(), choice, "sonifier", &error)) {
    message(SB_LOG_ERROR, error);
    return false;
  }
  if (!son->check("activate", son->get()->activate())) {
    message(SB_LOG_ERROR, "sonifier '" + choice.id + "' did not activate: " + son->context().last_error());
    return false;
  }
  report_.sonifiers.push_back(choice.id);
  sonifiers_.push_back(std::move(son));
  return true;
}

void Application::remove_sonifier(const std::string& id) {
  for (auto it = sonifiers_.begin(); it != sonifiers_.end(); ++it) {
    if ((*it)->id() != id) continue;
    if ((*it)->raw()) (*it)->raw()->deactivate();  // disabled or not: deactivate before destroy
    sonifiers_.erase(it);
    return;
  }
}

void Application::check_failed_plugins() {
  if (servo_) {
    if (sb::IMode* failed = servo_->take_failed_mode(); failed && mode_ && mode_->get() == failed)
      mode_->disable("tick returned an error");
    retire_disabled_plugins();
    settle_parked_devices();
    report_safety_notices();
  }
  std::string error;
  log_.drain([&](const loader::LogLine& l) {
    if (l.level >= SB_LOG_WARN) report_.messages.push_back(l.text);
    ui_messages_.push_back(l.text);
  });
  if (ui_messages_.size() > 50) ui_messages_.erase(ui_messages_.begin(), ui_messages_.end() - 50);
}

void Application::retire_disabled_plugins() {
  if (mode_ && mode_->disabled()) {
    message(SB_LOG_ERROR, mode_->disabled_reason() + "; the force is zero until another mode is chosen");
    retire_mode(std::move(mode_));
  }
  // Sonifiers are called from main only: skipping them stops the calls; they still get
  // their deactivate before destroy.
  for (auto it = sonifiers_.begin(); it != sonifiers_.end();) {
    if (!(*it)->disabled()) {
      ++it;
      continue;
    }
    if ((*it)->raw()) (*it)->raw()->deactivate();
    it = sonifiers_.erase(it);
  }
  settle_parked_modes();
}

void Application::retire_mode(std::unique_ptr<loader::ModeInstance> mode) {
  if (!mode) return;
  const std::string id = mode->id();
  parked_modes_.push_back(std::move(mode));
  settle_parked_modes();
  if (!parked_modes_.empty())
    message(SB_LOG_WARN, "the servo loop has not let go of mode '" + id + "' yet; it stays loaded until it has");
}

void Application::settle_parked_modes() {
  if (parked_modes_.empty()) return;
  if (servo_) {
    bool held = false;
    for (const auto& m : parked_modes_) held |= servo_->requested_mode() == m->raw();
    // Let go of it; while stopped this also applies a request left over from a timeout.
    if ((held || !servo_->running()) && !servo_->set_mode(nullptr)) return;
    if (servo_->request_pending()) return;  // the haptic thread may still use any of them
  }
  for (auto& m : parked_modes_)
    if (m->raw()) m->raw()->deactivate();
  parked_modes_.clear();  // destroyed only now, when nothing can call them
}

void Application::settle_parked_devices() {
  if (parked_devices_.empty() || (servo_ && servo_->running() && servo_->request_pending())) return;
  for (ParkedDevice& p : parked_devices_) {  // the loop holds the new device now, or is stopped
    haptics::unguard_device(p.served);
    if (p.device && p.device->get()) p.device->get()->close();
    if (p.recorder) {
      recorder_ = std::move(p.recorder);  // null meanwhile: select_device waits for this
      write_recording();
    }
  }
  parked_devices_.clear();
}

void Application::rearm_force() {
  if (!servo_) return;
  const bool was = servo_->fault_latched();
  if (!servo_->rearm()) {
    message(SB_LOG_ERROR, "re-arm: the servo loop did not answer in time");
    return;
  }
  if (was) message(SB_LOG_INFO, "force re-armed: it ramps in again once the mode asks for a small force");
}

void Application::report_safety_notices() {
  if (heat_reported_ || servo_->safety_counters().heat_invalid == 0) return;
  heat_reported_ = true;
  message(SB_LOG_WARN, "device '" + (device_ ? device_->id() : std::string("?")) +
                           "' reports heat values outside 0..1 (or not a number); they count as hot: "
                           "the force limit is the device's continuous force");
}

// The servo loop dropped the device (its reads kept failing): say so and let it go.
void Application::check_failed_device() {
  std::string why;
  if (!servo_ || !servo_->take_failed_device(&why)) return;
  const std::string id = device_ ? device_->id() : "?";
  message(SB_LOG_ERROR, "device '" + id + "' disabled: " + why +
                            "; its output is off and the force zero, and the run goes on without it");
  if (servo_->set_device(nullptr) != SB_OK) {
    // The loop has not taken the change yet: it may still hold the device, so it is closed
    // only once the loop lets go (settle_parked_devices).
    parked_devices_.push_back({std::move(device_), std::move(recorder_), served_});
  } else {
    haptics::unguard_device(served_);
    if (device_ && device_->get()) device_->get()->close();
    if (recorder_) write_recording();  // the recorder wraps the device that is going
  }
  served_ = nullptr;
  device_.reset();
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
  servo_ = std::make_unique<haptics::ServoLoop>(frames_, sc);
  view_centre_.attach(servo_.get());  // from now on every centre change reaches the ticks

  // A device that cannot open (no window for the mouse, no PHANToM) is not fatal.
  std::optional<PluginChoice> device = options_.device ? options_.device : profile_.device;
  if (!device) device = PluginChoice{options_.scripted() ? "simulated" : "mouse", {}};
  if (!select_device(*device) && !options_.device && options_.scripted() && device->id != "simulated") {
    // The profile's device (often the mouse) cannot serve a scripted run: use the virtual hand.
    message(SB_LOG_INFO, "using the simulated device for this scripted run");
    select_device(PluginChoice{"simulated", {}});
  }
  std::optional<PluginChoice> mode = options_.mode ? options_.mode : profile_.mode;
  if (!mode) mode = PluginChoice{"inspect", {}};
  if (!select_mode(*mode) && options_.mode) return 1;
  if (!options_.no_sonifiers) {
    for (const PluginChoice& s : options_.sonifiers.empty() ? profile_.sonifiers : options_.sonifiers) add_sonifier(s);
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
  const double rate = servo_->rate_hz() > 0 ? servo_->rate_hz() : options_.servo_rate_hz;
  const uint64_t ticks_per_frame = std::max<uint64_t>(1, uint64_t(std::llround(rate / 60.0)));
  uint64_t frames_total = options_.frames.value_or(0);
  const uint64_t ticks_total = options_.ticks.value_or(frames_total * ticks_per_frame);
  if (frames_total == 0 && window_ && !options_.screenshot.empty()) frames_total = 1;
  if (servo_->start(haptics::RunKind::Lockstep) != SB_OK) {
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
    if (n > 0 && servo_->run_ticks(n) != SB_OK) {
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
  if (servo_->start(haptics::RunKind::RealTime) != SB_OK) {
    message(SB_LOG_ERROR, "the servo loop did not start");
    return 1;
  }
  render::ViewController view_control;
  const KeyBindings keys = key_bindings(profile_.keys, [this](const std::string& m) { message(SB_LOG_WARN, m); });
  const glm::dmat4 initial_rotation = scene_.view().rotation;
  const render::Camera3 initial_camera = renderer_->camera();
  const auto start = std::chrono::steady_clock::now();
  auto last_fps = start;
  int frames_since = 0;
  double wheel = 0;
  uint64_t frames = 0;
  bool had_focus = true;
  while (!window_->should_close() && !stop_requested()) {
    window_->poll_events();
    // Focus loss zeroes the force (DESIGN: safety); on return it ramps in again.
    const bool focus = glfwGetWindowAttrib(window_->handle(), GLFW_FOCUSED) != 0;
    if (focus != had_focus && device_ && device_->get()) {
      if (!focus) {
        device_->get()->set_output_enabled(0);
      } else {
        if (mode_ && mode_->get()) servo_->set_mode(mode_->get());  // re-engage: gate, then ramp
        device_->get()->set_output_enabled(1);
      }
      had_focus = focus;
    }
    std::vector<SbUiEvent> pass_on;
    for (const SbUiEvent& e : window_->take_events()) {
      if (e.type == SB_UI_KEY && e.action == 1) {
        if (e.key == keys.quit) window_->request_close();
        if (e.key == keys.screenshot) screenshot_requested_ = true;
        if (e.key == keys.best_view) start_best_view(last_frame_t_s_);
        if (e.key == keys.rearm) rearm_force();
        if (e.key == keys.reset_view) {
          scene_.set_rotation(initial_rotation);
          renderer_->set_camera(initial_camera);
          view_centre_.reset();
        }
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
  check_failed_device();
  const std::string mode_id = mode_ ? mode_->id() : "";
  std::vector<SbEvent> events;
  servo_->drain_events([&](const SbEvent& e) { events.push_back(e); });
  for (const SbEvent& e : scene_service_.take_events()) events.push_back(e);
  for (const SbEvent& e : events) {
    report_.add_event(e, mode_id);
    for (auto& s : sonifiers_)
      if (s->get()) s->check("on_event", s->get()->on_event(&e));
  }
  if (sonifiers_.empty()) return;
  const haptics::ProbeSnapshot probe = servo_->latest_probe();
  SbSonifyInput in{};
  in.struct_size = sizeof in;
  in.t_s = t_s;
  for (int i = 0; i < 3; ++i) in.position[i] = probe.position[i];
  in.depth_w = probe_depth_w(probe);
  in.depth_z = probe.position[2];
  // Orthographic w of any view lies in [-r, r]: the same depth sounds the same in every view.
  in.depth_min = -scene_radius4_;
  in.depth_max = scene_radius4_;
  in.force_n = std::sqrt(probe.force_n[0] * probe.force_n[0] + probe.force_n[1] * probe.force_n[1] +
                         probe.force_n[2] * probe.force_n[2]);
  for (auto& s : sonifiers_)
    if (s->get()) s->check("update", s->get()->update(&in));
}

double Application::probe_depth_w(const haptics::ProbeSnapshot& probe) {
  // The frame's spatial index answers in O(log n) for any view: no per-vertex work per frame.
  const core::ShadowFrame* frame = frames_.latest();
  if (!frame) return 0;
  SbClosestPoint hit{};
  hit.struct_size = sizeof hit;
  return shadow_query_.closest_point(&frame->abi(), probe.position, 1e300, &hit) == SB_OK ? hit.w : 0.0;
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
  if (!mode_ || !mode_->get() || !frames_.latest()) return;
  SbFrameInput in{};
  in.struct_size = sizeof in;
  in.t_s = t_s;
  in.ui_event_count = uint32_t(ui_events.size());
  in.ui_events = ui_events.data();
  in.view = &frames_.latest()->abi();
  if (!mode_->check("frame", mode_->get()->frame(&in))) retire_disabled_plugins();  // out of the loop before the next tick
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
  // The camera looks at the view centre the mode (or the scene) chose this frame;
  // the probe's shadow position already includes it (the servo loop adds it).
  {
    render::Camera3 cam = renderer_->camera();
    cam.target = view_centre_.centre();
    renderer_->set_camera(cam);
  }
  // The probe, always on top so it is never lost behind a sheet.
  const haptics::ProbeSnapshot probe = servo_ ? servo_->latest_probe() : haptics::ProbeSnapshot{};
  if (probe.valid && device_) {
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
  // Visual modes from the UI (seeded from profile/scene/--render), and
  // the probe for the tunnel and the trail (its w: the depth of the sheet under it).
  if (ui_) render_options_ = ui_->view_.render;
  renderer_->set_options(render_options_);
  renderer_->set_probe(glm::dvec3(probe.position[0], probe.position[1], probe.position[2]), probe.valid && device_);
  if (probe.valid && device_ && render_options_.probe_trail.on) {
    renderer_->add_probe_sample(glm::dvec3(probe.position[0], probe.position[1], probe.position[2]),
                                probe_depth_w(probe));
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
  const haptics::ProbeSnapshot probe = servo_ ? servo_->latest_probe() : haptics::ProbeSnapshot{};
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
  if (servo_) {
    // Zero force, disable output, stop the loop; then close the device (docs/ARCHITECTURE.md).
    servo_->stop();
    haptics::TickStats ts = servo_->stats();
    report_.ticks = servo_->tick_count();
    report_.servo_rate_hz = servo_->rate_hz();
    report_.tick_median_us = ts.median_us;
    report_.tick_p99_us = ts.p99_us;
    report_.tick_p999_us = ts.p999_us;
    report_.tick_max_us = ts.max_us;
    report_.force_max_n = servo_->force_max_n();
    haptics::SafetyCounters c = servo_->safety_counters();
    report_.safety_clamped = c.clamped_ticks;
    report_.safety_faults = c.faults;
    report_.safety_overruns = c.overruns;
    report_.safety_stalls = c.stalls;
    report_.safety_heat_invalid = c.heat_invalid;
    report_.safety_rearms = c.rearms;
    report_.safety_fault_latched = servo_->fault_latched();
    report_.force_cap_n = servo_->force_cap_n();
    report_.device_stalls = servo_->device_stalls();
    report_.servo_scheduling = servo_->servo_scheduling();
    report_.log_lines_dropped = log_.dropped();
    report_.events_dropped = servo_->dropped_events();
    control_step(double(report_.ticks) / std::max(1.0, report_.servo_rate_hz));  // the last events
    servo_->set_mode(nullptr);
    servo_->set_device(nullptr);
    settle_parked_modes();  // stopped: nothing can call them any more
    settle_parked_devices();
  }
  // The mode's own statistics (sb.mode_stats.v1), read once it stopped ticking.
  if (mode_ && mode_->get()) {
    if (auto* ms = static_cast<sb::IModeStats*>(mode_->get()->query_interface(SB_INTERFACE_MODE_STATS))) {
      SbModeStats st{};
      st.struct_size = sizeof st;
      if (ms->get_stats(&st) == SB_OK) {
        report_.has_mode_stats = true;
        report_.contact_ticks = st.contact_ticks;
        report_.sheet_jumps = st.sheet_jumps;
        report_.local_model_faces_median = st.local_model_faces_median;
        report_.local_model_faces_max = st.local_model_faces_max;
      }
    }
  }
  if (mode_ && mode_->raw()) mode_->raw()->deactivate();  // disabled or not: deactivate before destroy
  haptics::unguard_device(served_);
  served_ = nullptr;
  if (device_ && device_->get()) device_->get()->close();
  recording_written_ = write_recording();
  for (auto& s : sonifiers_)
    if (s->raw()) s->raw()->deactivate();
  sonifiers_.clear();
  mode_.reset();
  device_.reset();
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
    if (device_) p.calibration = calibration_;
    if (!options_.save_scene.empty()) p.scene = fs::absolute(options_.save_scene).string();
    else if (!options_.scene.empty()) p.scene = fs::absolute(options_.scene).string();
    if (device_ && device_->get()) p.device = choice_of(device_->id(), device_->get()->parameters());
    if (mode_ && mode_->get()) p.mode = choice_of(mode_->id(), mode_->get()->parameters());
    p.sonifiers.clear();
    for (auto& son : sonifiers_)
      if (son->get()) p.sonifiers.push_back(choice_of(son->id(), son->get()->parameters()));
    if (!save_atomically(options_.save_profile, profile_to_json(p), &error)) {
      message(SB_LOG_ERROR, error);
      ok = false;
    }
  }
  return ok;
}

bool Application::write_recording() {
  if (!recorder_) return true;
  std::string error;
  const bool ok = sb::trace::write_trace(options_.record, recorder_->trace(), &error);
  if (!ok) message(SB_LOG_ERROR, error);
  else if (recorder_->dropped() > 0)
    message(SB_LOG_WARN, options_.record + ": the recording is full; " + std::to_string(recorder_->dropped()) +
                             " ticks were not recorded");
  recorder_.reset();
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
