#include "frame_loop.h"

#include "app.h"  // assets_dir
#include "app_ui.h"
#include "commands.h"
#include "crossing_passes.h"
#include "presenter.h"
#include "scene_info.h"

#include <GLFW/glfw3.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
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
  presenter_.reset();
  if (window_) window_->make_current();
  offscreen_.reset();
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
  cam.distance = render::framing_distance(cam, framing_radius(), options_.width, options_.height, render::FreeArea{});
  renderer_->set_camera(cam);
  pointer_ = std::make_unique<PointerService>(window_->handle());
  services_.set(SB_SERVICE_POINTER, static_cast<sb::IPointer*>(pointer_.get()));
  services_.set(SB_SERVICE_OVERLAY, static_cast<sb::IOverlay*>(overlay_.get()));
  ui_ = std::make_unique<AppUi>(feeds.commands, UiSources{feeds.registry, feeds.profile, session_, scene_,
                                                          item_summaries_, feeds.messages, feeds.log, feeds.workshop,
                                                          &item_drawings_});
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
  free_area_ = render::FreeArea{};
  if (draw_ui && ui_) draw_panels(t_s);
  int fw = 0, fh = 0;
  render_scene(probe, &fw, &fh);
  window_->render_ui();
  save_screenshot(last, fw, fh);
  if (!options_.frames_out.empty()) {
    char name[32];
    std::snprintf(name, sizeof name, "/frame_%06llu.png", static_cast<unsigned long long>(++frames_saved_));
    std::string error;
    if (!render::save_png(options_.frames_out + name, fw, fh, &error)) message_(SB_LOG_ERROR, error);
  }
  present();
  window_->swap_buffers();
}

bool FrameLoop::set_presenter(bool on) {
  if (!on) {
    presenter_.reset();
    if (window_) window_->make_current();
    return true;
  }
  if (presenter_) return true;
  if (!window_) {
    message_(SB_LOG_WARN, "the presenter window needs the main window (this run has none)");
    return false;
  }
  std::string error;
  presenter_ = Presenter::open(!options_.scripted(), &error);
  window_->make_current();
  if (!presenter_) {
    message_(SB_LOG_WARN, error);
    return false;
  }
  message_(SB_LOG_INFO, "presenter window on " + presenter_->where());
  return true;
}

void FrameLoop::present() {
  if (!presenter_) return;
  if (presenter_->closed()) {  // closed by its own window's button
    set_presenter(false);
    return;
  }
  int w = 0, h = 0;
  presenter_->size(&w, &h);
  if (w <= 0 || h <= 0) return;  // minimised
  const std::vector<uint8_t> px = render_offscreen(w, h, false);
  presenter_->show(px, w, h);
  window_->make_current();
}

void FrameLoop::scene_replaced() {
  uploaded_versions_.clear();  // new items may carry the old ones' versions
  item_summaries_.clear();
  summary_key_ = 0;
  view_animation_.reset();
  camera_zoom_ = 1.0;  // the next frame frames the new scene afresh
  framed_distance_ = 0.0;
  if (!renderer_) return;
  if (ui_) {
    ui_->view_.eye_distance = scene_.view().eye_distance;
    ui_->view_.perspective = scene_.view().projection == core::Projection::Perspective;
    ui_->view_.render = render_options_;
  }
}

std::vector<uint8_t> FrameLoop::render_offscreen(int w, int h, bool thumbnail) {
  if (!window_ || !renderer_) return {};
  window_->make_current();
  std::string error;
  if (!offscreen_ || offscreen_->width() != w || offscreen_->height() != h) {
    offscreen_ = std::make_unique<render::OffscreenTarget>();
    if (!offscreen_->create(w, h, &error)) {
      offscreen_.reset();
      message_(SB_LOG_WARN, error);
      return {};
    }
  }
  sync_renderer();
  crossing_passes_->update(scene_, render_options_, frames_.latest() ? frames_.latest()->generation() : 0,
                           thumbnail || options_.scripted());
  note_colouring_status();
  renderer_->set_view(scene_.view());
  renderer_->set_options(render_options_);
  if (thumbnail) renderer_->set_probe(glm::dvec3(0.0), false);
  offscreen_->bind();
  renderer_->render(w, h, nullptr);
  std::vector<uint8_t> px = render::read_pixels_rgba(w, h);
  render::OffscreenTarget::unbind();
  return px;
}

void FrameLoop::prepare_scene() {
  if (ui_) render_options_ = ui_->view_.render;
  sync_renderer();
  crossing_passes_->update(scene_, render_options_, frames_.latest() ? frames_.latest()->generation() : 0,
                           options_.scripted());
  note_colouring_status();
}

// The colouring mode says once why a surface is drawn plain (until the reason changes).
void FrameLoop::note_colouring_status() {
  const std::string& s = crossing_passes_->colouring_status();
  if (s == colouring_status_shown_) return;
  colouring_status_shown_ = s;
  if (!s.empty()) message_(SB_LOG_INFO, s);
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
  ui_->sample_live();
  free_area_ = render::draw_panels(*ui_);
  draw_progress(t_s);
}

void FrameLoop::render_scene(const haptics::ProbeSnapshot& probe, int* fw, int* fh) {
  const bool have_device = session_.device() != nullptr;  // the panels may just have chosen one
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
  frame_camera(*fw, *fh, free_area_);
  render::FrameStats st = renderer_->render(*fw, *fh, overlay_.get());
  frame_host_ms_.push_back(st.host_ms);
}

double FrameLoop::framing_radius() const {
  double r = std::max(scene_radius4_, 1e-6);
  const core::View4& v = scene_.view();
  // Perspective: the shadow of w grows by d / (d - w), at most d / (d - r) while the eye
  // is outside the object; inside it the shadow is unbounded: frame what this view shows.
  if (v.projection == core::Projection::Perspective)
    r = v.eye_distance > 1.01 * r ? r * v.eye_distance / (v.eye_distance - r) : std::max(r, scene_.shadow_radius());
  if (render_options_.tube.on) r += render_options_.tube.radius;
  return r;
}

void FrameLoop::frame_camera(int fw, int fh, const render::FreeArea& area) {
  render::Camera3 cam = renderer_->camera();
  if (framed_distance_ > 0 && cam.distance > 0 && std::abs(cam.distance - framed_distance_) > 1e-9 * framed_distance_)
    camera_zoom_ *= cam.distance / framed_distance_;  // the wheel moved it since the last frame
  cam.lens_shift_ndc = render::framing_lens_shift(area);
  cam.distance = camera_zoom_ * render::framing_distance(cam, framing_radius(), fw, fh, area);
  framed_distance_ = cam.distance;
  renderer_->set_camera(cam);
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
        // No panels in this picture: the object framed in the whole of it.
        const render::Camera3 window_camera = renderer_->camera();
        const double zoom = camera_zoom_, framed = framed_distance_;
        frame_camera(options_.shot_width, options_.shot_height, render::FreeArea{});
        renderer_->render(options_.shot_width, options_.shot_height, overlay_.get());
        renderer_->set_camera(window_camera);
        camera_zoom_ = zoom, framed_distance_ = framed;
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
  // The mode may set the view, which publishes a new frame: the one it was given stays
  // alive until it returns.
  frames_.pin(frames_.latest());
  const int32_t rc = mode->get()->frame(&in);
  frames_.unpin();
  if (!mode->check("frame", rc)) session_.retire_disabled_plugins();  // out of the loop before the next tick
}

std::vector<UploadedPart> upload_order(const std::vector<SceneItem>& items,
                                       std::vector<std::pair<const core::Surface*, const core::Curve*>>* geometry) {
  std::vector<UploadedPart> now;
  for (const SceneItem& it : items) {
    if (!it.visible) continue;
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
  bool changed = false;
  for (size_t i = 0; i < items.size(); ++i) changed |= uploaded_versions_[i] != items[i].geometry_version;
  if (!changed) return;
  std::vector<std::pair<const core::Surface*, const core::Curve*>> geometry;
  const std::vector<UploadedPart> now = upload_order(items, &geometry);
  // An edit that kept the topology (a drag, undo of one): only the moved parts' positions.
  if (const auto moved = positions_only_uploads(uploaded_parts_, now); moved) {
    bool ok = true;
    std::vector<uint32_t> changed;
    for (size_t j : *moved) {
      const auto& [s, c] = geometry[j];
      // A surface sends only the vertices that changed since the version the GPU holds,
      // when its version history can tell; else all of its positions.
      const bool ranged = s && scene_.surface_changed_between(now[j].id, uploaded_parts_[j].version, now[j].version, &changed);
      ok = ok && (ranged ? renderer_->update_surface_positions(render_handles_[j], *s, changed.data(), changed.size())
                  : s    ? renderer_->update_surface_positions(render_handles_[j], *s)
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
  std::vector<render::ItemHandle> surface_items;  // the crossing marks are drawn on these
  for (size_t i = 0; i < items.size(); ++i) {
    uploaded_versions_[i] = items[i].geometry_version;
    if (!items[i].visible) continue;
    render::ItemStyle style;
    style.colour = palette[k++ % 4];
    for (const auto& s : items[i].surfaces) {
      render_handles_.push_back(renderer_->add_surface(*s, style));
      surface_items.push_back(render_handles_.back());
    }
    for (const auto& c : items[i].curves) render_handles_.push_back(renderer_->add_curve(*c, style));
  }
  if (crossing_passes_) crossing_passes_->set_surface_items(std::move(surface_items));
}

std::function<std::optional<glm::dmat4>(std::atomic<float>*)> FrameLoop::best_view_search() {
  std::vector<std::shared_ptr<const core::Curve>> curves;
  for (const SceneItem& it : scene_.items())
    if (it.visible) curves.insert(curves.end(), it.curves.begin(), it.curves.end());
  const core::View4 view = scene_.view();
  if (!curves.empty()) {
    return [curves, view](std::atomic<float>* fraction) -> std::optional<glm::dmat4> {
      std::vector<const core::Curve*> ptrs;
      for (const auto& c : curves) ptrs.push_back(c.get());
      render::BestViewOptions o;
      o.progress = fraction;
      return render::best_knot_view(ptrs, view, o).rotation;
    };
  }
  // Surfaces: the neighbourhood under the probe (or the scene centre), a fifth of its size.
  const haptics::ProbeSnapshot probe = session_.latest_probe();
  const glm::dvec3 at = probe.valid ? glm::dvec3(probe.position[0], probe.position[1], probe.position[2]) : glm::dvec3(0.0);
  glm::dvec4 centre;
  const core::Surface* surface = nullptr;
  if (!scene_.nearest_surface_vertex(at, &centre, &surface)) return nullptr;
  std::shared_ptr<const core::Surface> held;  // the job keeps the surface alive
  for (const SceneItem& it : scene_.items())
    for (const auto& s : it.surfaces)
      if (s.get() == surface) held = s;
  if (!held) return nullptr;
  const double radius = 0.2 * scene_radius4_;
  return [held, centre, radius, view](std::atomic<float>* fraction) -> std::optional<glm::dmat4> {
    const auto faces = render::faces_near(*held, centre, radius);
    if (faces.empty()) return std::nullopt;
    render::BestViewOptions o;
    o.progress = fraction;
    return render::best_area_view(*held, faces, view, o).rotation;
  };
}

bool FrameLoop::best_view_target(glm::dmat4* rotation) {
  const auto search = best_view_search();
  const std::optional<glm::dmat4> r = search ? search(nullptr) : std::nullopt;
  if (r) *rotation = *r;
  return r.has_value();
}

void FrameLoop::start_best_view(double t_s) {
  if (best_view_job_.valid()) return;  // one search at a time
  const auto search = best_view_search();
  if (!search) {
    message_(SB_LOG_WARN, "best view: the scene has nothing to look at");
    return;
  }
  if (options_.scripted() || !window_) {  // a scripted run's pictures wait for the result
    const std::optional<glm::dmat4> target = search(nullptr);
    if (!target) return message_(SB_LOG_WARN, "best view: the scene has nothing to look at");
    view_animation_ = std::make_unique<render::ViewAnimation>();
    view_animation_->start(scene_.view().rotation, *target, 1.0);
    view_animation_t0_ = t_s;
    return;
  }
  best_view_fraction_ = std::make_shared<std::atomic<float>>(0.0f);
  best_view_job_ = std::async(std::launch::async, [search, f = best_view_fraction_] { return search(f.get()); });
  best_view_progress_.begin("best view", t_s);
}

void FrameLoop::poll_best_view(double t_s) {
  if (!best_view_job_.valid()) return;
  best_view_progress_.report(best_view_fraction_->load(std::memory_order_relaxed));
  if (best_view_job_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return;
  best_view_progress_.end();
  const std::optional<glm::dmat4> target = best_view_job_.get();
  if (!target) return message_(SB_LOG_WARN, "best view: the scene has nothing to look at");
  // From the view as it is now: the user may have turned it while the search ran.
  view_animation_ = std::make_unique<render::ViewAnimation>();
  view_animation_->start(scene_.view().rotation, *target, 1.0);
  view_animation_t0_ = t_s;
}

void FrameLoop::draw_progress(double t_s) {
  // Background analyses: the sheet crossings of a large surface (the exchange's worker) and
  // the crossing marks' worker; neither reports a fraction, so the bar shows the time.
  bool analysing = crossing_passes_ && crossing_passes_->busy();
  if (const core::ShadowFrame* f = frames_.latest())
    for (size_t i = 0; i < f->items().size() && !analysing; ++i)
      analysing = f->sheet_crossings_slot(i) && !f->sheet_crossings(i);  // set, not filled yet
  if (analysing && !analyses_progress_.active()) analyses_progress_.begin("sheet crossings", t_s);
  if (!analysing) analyses_progress_.end();
  render::draw_progress_bars({&best_view_progress_, &analyses_progress_}, t_s);
}

void FrameLoop::step_view_animation(double t_s) {
  poll_best_view(t_s);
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
    item_drawings_.clear();
    for (size_t i = 0; i < scene_.items().size(); ++i) {
      item_summaries_.push_back(item_summary(scene_.items()[i], i, scene_.view(), assets_dir() + "/knots/invariants.json",
                                             false));
      item_drawings_.push_back(
          item_simplified_drawing(scene_.items()[i], scene_.view(), assets_dir() + "/knots/invariants.json"));
    }
  } else if (!summary_has_surfaces_ && t_s - view_changed_at_s_ > 0.4) {
    summary_has_surfaces_ = true;
    for (size_t i = 0; i < scene_.items().size() && i < item_summaries_.size(); ++i)
      if (!scene_.items()[i].surfaces.empty())
        item_summaries_[i] = item_summary(scene_.items()[i], i, scene_.view(), assets_dir() + "/knots/invariants.json", true);
  }
}

}  // namespace sb::app
