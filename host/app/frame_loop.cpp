#include "frame_loop.h"

#include "app.h"  // assets_dir
#include "app_ui.h"
#include "commands.h"
#include "crossing_passes.h"
#include "scene_info.h"

#include <GLFW/glfw3.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <ctime>

#include <render/best_view.h>
#include <render/overlay.h>
#include <render/renderer.h>
#include <render/screenshot.h>
#include <render/ui_panels.h>
#include <render/view_controller.h>
#include <render/window.h>

namespace sb::app {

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
    if (!out || out->struct_size < SB_POINTER_STATE_SIZE_1_0) return SB_ERR_SIZE;
    SbPointerState st{};
    st.struct_size = std::min<uint32_t>(out->struct_size, sizeof st);  // no further than the caller's struct
    st.x_px = x_;
    st.y_px = y_;
    st.width_px = w_;
    st.height_px = h_;
    st.wheel = wheel_;
    st.buttons = buttons_;
    st.modifiers = modifiers_;
    st.inside = inside_ ? 1 : 0;
    std::memcpy(static_cast<void*>(out), &st, st.struct_size);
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

void update_pointer(PointerService& pointer, double wheel) { pointer.update(wheel); }

FrameLoop::FrameLoop(const Options& options, loader::ServiceTable& services, core::ShadowFrameExchange& frames,
                     SceneModel& scene, Session& session, ViewCentreService& view_centre, Report& report,
                     Session::MessageFn message)
    : options_(options), services_(services), frames_(frames), scene_(scene), session_(session),
      view_centre_(view_centre), report_(report), message_(std::move(message)) {}

FrameLoop::~FrameLoop() { close_window(); }

void FrameLoop::close_window() {
  overlay_.reset();
  renderer_.reset();
  services_.set(SB_SERVICE_POINTER, nullptr);
  pointer_.reset();
  window_.reset();
}

bool FrameLoop::open_window(const UiFeeds& feeds) {
  render::WindowOptions wo;
  wo.width = options_.width;
  wo.height = options_.height;
  wo.visible = !options_.scripted();
  wo.vsync = !options_.scripted();
  wo.imgui = true;
  std::string error;
  window_ = render::Window::create(wo, &error);
  if (!window_) {
    message_(SB_LOG_ERROR, "cannot open a window: " + error);
    return false;
  }
  renderer_ = std::make_unique<render::Renderer>();
  overlay_ = std::make_unique<render::Overlay>();
  if (!renderer_->init(&error) || !overlay_->init(&error)) {
    message_(SB_LOG_ERROR, "cannot start the renderer: " + error);
    return false;
  }
  crossing_passes_ = std::make_unique<CrossingPasses>();
  if (!crossing_passes_->init(*renderer_, &error)) {
    message_(SB_LOG_ERROR, "cannot start the knot-diagram pass: " + error);
    return false;
  }
  render::Camera3 cam;
  cam.distance = 3.2 * std::max(1.0, scene_.shadow_radius());
  renderer_->set_camera(cam);
  pointer_ = std::make_unique<PointerService>(window_->handle());
  services_.set(SB_SERVICE_POINTER, static_cast<sb::IPointer*>(pointer_.get()));
  services_.set(SB_SERVICE_OVERLAY, static_cast<sb::IOverlay*>(overlay_.get()));
  ui_ = std::make_unique<AppUi>(feeds.commands, UiSources{feeds.registry, feeds.profile, session_, scene_,
                                                          item_summaries_, feeds.messages, feeds.log});
  ui_->view_.w_min = float(-scene_radius4_);
  ui_->view_.w_max = float(scene_radius4_);
  ui_->view_.eye_distance = scene_.view().eye_distance;
  ui_->view_.perspective = scene_.view().projection == core::Projection::Perspective;
  ui_->view_.render = render_options_;  // the View section edits these from now on
  return true;
}

void FrameLoop::render_frame(double t_s, bool draw_ui, const std::vector<SbUiEvent>& ui_events, bool last) {
  window_->make_current();
  last_frame_t_s_ = t_s;
  step_view_animation(t_s);
  prepare_scene();
  window_->begin_ui_frame();
  overlay_->begin_frame();
  mode_frame(t_s, ui_events);
  follow_view_centre();
  const haptics::ProbeSnapshot probe = session_.latest_probe();
  draw_probe(probe);
  if (draw_ui && ui_) draw_panels(t_s);
  int fw = 0, fh = 0;
  render_scene(probe, &fw, &fh);
  window_->render_ui();
  save_screenshot(last, fw, fh);
  window_->swap_buffers();
}

void FrameLoop::prepare_scene() {
  if (ui_) render_options_ = ui_->view_.render;
  sync_renderer();
  crossing_passes_->update(scene_, render_options_, frames_.latest() ? frames_.latest()->generation() : 0,
                           options_.scripted());
}

void FrameLoop::follow_view_centre() {
  // The camera looks at the centre the mode (or the scene) chose this frame; the probe's
  // shadow position already includes it (the servo loop adds it).
  render::Camera3 cam = renderer_->camera();
  cam.target = view_centre_.centre();
  renderer_->set_camera(cam);
}

void FrameLoop::draw_probe(const haptics::ProbeSnapshot& probe) {
  // The probe, always on top so it is never lost behind a sheet.
  if (probe.valid && session_.device()) {
    static const float colour[4] = {1.0f, 1.0f, 0.2f, 1.0f};
    overlay_->set_depth_test(false);
    overlay_->point(probe.position, colour, 10.0f);
  }
}

void FrameLoop::draw_panels(double t_s) {
  refresh_item_summaries(t_s);
  render::draw_panels(*ui_);
}

void FrameLoop::render_scene(const haptics::ProbeSnapshot& probe, int* fw, int* fh) {
  const bool have_device = session_.device() != nullptr;  // the panels may just have chosen one
  render::RenderSettings rs = renderer_->settings();
  if (ui_) {
    rs.depth_colour = ui_->view_.depth_colour;
    rs.w_min = ui_->view_.w_min;
    rs.w_max = ui_->view_.w_max;
  }
  renderer_->set_settings(rs);
  renderer_->set_view(scene_.view());
  // Options from the UI (seeded from profile/scene/--render), and the probe for the tunnel
  // and the trail (its w: the depth of the sheet under it).
  if (ui_) render_options_ = ui_->view_.render;
  renderer_->set_options(render_options_);
  renderer_->set_probe(glm::dvec3(probe.position[0], probe.position[1], probe.position[2]), probe.valid && have_device);
  if (probe.valid && have_device && render_options_.probe_trail.on) {
    renderer_->add_probe_sample(glm::dvec3(probe.position[0], probe.position[1], probe.position[2]),
                                session_.probe_depth_w(probe));
  }
  window_->framebuffer_size(fw, fh);
  render::FrameStats st = renderer_->render(*fw, *fh, overlay_.get());
  frame_host_ms_.push_back(st.host_ms);
}

void FrameLoop::save_screenshot(bool last, int fw, int fh) {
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
    if (!saved) message_(SB_LOG_ERROR, error);
    else report_.screenshot = path;
    if (screenshot_requested_) message_(SB_LOG_INFO, "screenshot saved to " + path);
    screenshot_requested_ = false;
  }
}

void FrameLoop::mode_frame(double t_s, const std::vector<SbUiEvent>& ui_events) {
  loader::ModeInstance* mode = session_.mode();
  if (!mode || !mode->get() || !frames_.latest()) return;
  SbFrameInput in{};
  in.struct_size = sizeof in;
  in.t_s = t_s;
  in.ui_event_count = uint32_t(ui_events.size());
  in.ui_events = ui_events.data();
  in.view = &frames_.latest()->abi_for_minor(mode->abi_minor());
  // ABI 1.1: the probe as the latest tick saw it, and the camera for mouse picking.
  SbProbe probe{};
  const haptics::ProbeSnapshot snap = session_.latest_probe();
  if (snap.valid) {
    probe.struct_size = sizeof probe;
    probe.t_s = snap.t_s;
    for (int i = 0; i < 3; ++i) probe.position[i] = snap.position[i], probe.velocity[i] = snap.velocity[i];
    probe.buttons = snap.buttons;
    probe.su_per_m = session_.calibration().su_per_m;
    in.probe = &probe;
  }
  SbCamera camera{};
  if (renderer_ && window_) {
    int w = 0, h = 0;
    window_->window_size(&w, &h);  // UI events are in window pixels
    if (w > 0 && h > 0) {
      camera.struct_size = sizeof camera;
      camera.width_px = uint32_t(w);
      camera.height_px = uint32_t(h);
      const glm::dmat4 m = renderer_->shadow_to_clip(w, h);
      to_row_major(m, camera.shadow_to_clip);
      to_row_major(glm::inverse(m), camera.clip_to_shadow);
      const glm::dvec3 eye = renderer_->camera().eye();
      for (int i = 0; i < 3; ++i) camera.eye[i] = eye[i];
      in.camera = &camera;
    }
  }
  if (!mode->check("frame", mode->get()->frame(&in))) session_.retire_disabled_plugins();  // out of the loop before the next tick
}

std::vector<UploadedPart> upload_order(const std::vector<SceneItem>& items, bool surfaces,
                                       std::vector<std::pair<const core::Surface*, const core::Curve*>>* geometry) {
  std::vector<UploadedPart> now;
  for (const SceneItem& it : items) {
    if (!it.visible) continue;
    if (surfaces)
      for (size_t k = 0; k < it.surfaces.size(); ++k) {
        const PartMeta& m = it.surface_meta[k];
        now.push_back({m.id, m.version, m.topology, true});
        if (geometry) geometry->emplace_back(it.surfaces[k].get(), nullptr);
      }
    for (size_t k = 0; k < it.curves.size(); ++k) {
      const PartMeta& m = it.curve_meta[k];
      now.push_back({m.id, m.version, m.topology, false});
      if (geometry) geometry->emplace_back(nullptr, it.curves[k].get());
    }
  }
  return now;
}

std::optional<std::vector<size_t>> positions_only_uploads(const std::vector<UploadedPart>& uploaded,
                                                          const std::vector<UploadedPart>& now) {
  if (uploaded.size() != now.size()) return std::nullopt;
  std::vector<size_t> moved;
  for (size_t j = 0; j < now.size(); ++j) {
    const UploadedPart &a = uploaded[j], &b = now[j];
    if (a.id != b.id || a.surface != b.surface || a.topology != b.topology) return std::nullopt;
    if (a.version != b.version) moved.push_back(j);
  }
  return moved;
}

void FrameLoop::sync_renderer() {
  auto& items = scene_.items();
  if (uploaded_versions_.size() != items.size()) {
    renderer_->clear();
    render_handles_.clear();
    uploaded_parts_.clear();
    uploaded_versions_.assign(items.size(), 0);
  }
  // With crossing marks or the cutaway on, the marks pass draws the surfaces instead.
  const bool renderer_draws_surfaces = !CrossingPasses::draws_surfaces(render_options_);
  const bool draw_changed = renderer_draws_surfaces != surfaces_uploaded_;
  bool changed = draw_changed;
  surfaces_uploaded_ = renderer_draws_surfaces;
  for (size_t i = 0; i < items.size(); ++i) changed |= uploaded_versions_[i] != items[i].geometry_version;
  if (!changed) return;
  std::vector<std::pair<const core::Surface*, const core::Curve*>> geometry;
  const std::vector<UploadedPart> now = upload_order(items, renderer_draws_surfaces, &geometry);
  // An edit that kept the topology (a drag, undo of one): only the moved parts' positions.
  if (const auto moved = positions_only_uploads(uploaded_parts_, now); moved && !draw_changed) {
    bool ok = true;
    for (size_t j : *moved) {
      const auto& [s, c] = geometry[j];
      ok = ok && (s ? renderer_->update_surface_positions(render_handles_[j], *s)
                    : renderer_->update_curve_positions(render_handles_[j], *c));
      if (ok) uploaded_parts_[j] = now[j];
    }
    if (ok) {
      for (size_t i = 0; i < items.size(); ++i) uploaded_versions_[i] = items[i].geometry_version;
      return;
    }
  }
  // Geometry changed (a rebuild or visibility): re-upload everything; rare, never per rotation.
  uploaded_parts_ = now;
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

bool FrameLoop::best_view_target(glm::dmat4* rotation) {
  std::vector<const core::Curve*> curves;
  for (const SceneItem& it : scene_.items())
    if (it.visible)
      for (const auto& c : it.curves) curves.push_back(c.get());
  if (!curves.empty()) {
    *rotation = render::best_knot_view(curves, scene_.view()).rotation;
    return true;
  }
  // Surfaces: the neighbourhood under the probe (or the scene centre), a fifth of its size.
  const haptics::ProbeSnapshot probe = session_.latest_probe();
  const glm::dvec3 at = probe.valid ? glm::dvec3(probe.position[0], probe.position[1], probe.position[2]) : glm::dvec3(0.0);
  glm::dvec4 centre;
  const core::Surface* surface = nullptr;
  if (!scene_.nearest_surface_vertex(at, &centre, &surface)) return false;
  const auto faces = render::faces_near(*surface, centre, 0.2 * scene_radius4_);
  if (faces.empty()) return false;
  *rotation = render::best_area_view(*surface, faces, scene_.view()).rotation;
  return true;
}

void FrameLoop::start_best_view(double t_s) {
  glm::dmat4 target;
  if (!best_view_target(&target)) {
    message_(SB_LOG_WARN, "best view: the scene has nothing to look at");
    return;
  }
  view_animation_ = std::make_unique<render::ViewAnimation>();
  view_animation_->start(scene_.view().rotation, target, 1.0);
  view_animation_t0_ = t_s;
}

void FrameLoop::step_view_animation(double t_s) {
  if (!view_animation_) return;
  const double t = t_s - view_animation_t0_;
  scene_.set_rotation(view_animation_->at(t));
  if (view_animation_->done(t)) view_animation_.reset();
}

void FrameLoop::refresh_item_summaries(double t_s) {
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

}  // namespace sb::app
