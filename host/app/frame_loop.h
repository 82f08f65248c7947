// The frame loop: the window, the renderer and what one frame does, in order: the mode's
// frame, the view animation and the camera, the overlay (the probe), the UI panels, the
// scene's render and the screenshot. Also the best-view search the UI and --best-view ask
// for, and the per-item summaries the panel shows.
// Thread: main (the window's GL context is current here only).
#pragma once

#include <atomic>
#include <functional>
#include <future>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include <core/shadow_frame.h>

namespace sb::core::knots {
struct DiagramDrawing;
}
#include <loader/host_log.h>
#include <loader/instances.h>
#include <loader/plugin_registry.h>
#include <render/camera.h>
#include <render/progress.h>
#include <render/render_options.h>
#include <shadowbench/mode.h>

#include "cli.h"
#include "report.h"
#include "scene_model.h"
#include "session.h"
#include "view_centre_service.h"
#include "workshop_files.h"

namespace sb::render {
class OffscreenTarget;
class ViewAnimation;
class Window;
class Renderer;
class Overlay;
}  // namespace sb::render

namespace sb::app {

class AppCommands;
class AppUi;
class Presenter;
struct WorkshopState;
class CrossingPasses;
class PointerService;

// One part as the renderer holds it, in upload order.
struct UploadedPart {
  uint64_t id = 0, version = 0, topology = 0;  // PartMeta
  bool surface = false;
  bool operator==(const UploadedPart&) const = default;
};
// The visible parts of items in the order the renderer holds them (each item's surfaces,
// then its curves); geometry (may be null) gets each part's geometry.
std::vector<UploadedPart> upload_order(const std::vector<SceneItem>& items,
                                       std::vector<std::pair<const core::Surface*, const core::Curve*>>* geometry = nullptr);
// The parts whose positions alone need uploading (indices into now), when the renderer
// holds the same parts with the same topology as now; nullopt when everything must be
// uploaded again (a part added, removed, hidden, reordered or of a new topology).
std::optional<std::vector<size_t>> positions_only_uploads(const std::vector<UploadedPart>& uploaded,
                                                          const std::vector<UploadedPart>& now);

class FrameLoop {
 public:
  FrameLoop(const Options& options, loader::ServiceTable& services, core::ShadowFrameExchange& frames,
            SceneModel& scene, Session& session, ViewCentreService& view_centre, Report& report,
            Session::MessageFn message);
  ~FrameLoop();
  FrameLoop(const FrameLoop&) = delete;
  FrameLoop& operator=(const FrameLoop&) = delete;

  // What the UI reads besides the session and the scene.
  struct UiFeeds {
    AppCommands& commands;
    const loader::PluginRegistry& registry;
    const ProfileSpec& profile;
    const std::vector<std::string>& messages;
    const loader::HostLog& log;
    WorkshopState* workshop = nullptr;  // stations, presenter, restore offer
  };
  // [main] Opens the window, the renderer, the overlay and the UI; registers the pointer
  // and overlay services. False with a message already given.
  bool open_window(const UiFeeds& feeds);
  // [main] Releases them in reverse order and unregisters the pointer; idempotent.
  void close_window();

  // One frame with a window; `last` takes the --screenshot.
  void render_frame(double t_s, bool draw_ui, const std::vector<SbUiEvent>& ui_events, bool last);
  // The active mode's frame() (its per-frame work: rolling_manifold turns the view there),
  // with or without a window.
  void mode_frame(double t_s, const std::vector<SbUiEvent>& ui_events);

  // The best view ([3.5] for curves, the probe's neighbourhood for surfaces), animated.
  bool best_view_target(glm::dmat4* rotation);
  void start_best_view(double t_s);
  void step_view_animation(double t_s);

  void request_screenshot() { screenshot_requested_ = true; }
  // The user's zoom back to 1: the object fills the free area again (reset view).
  void reset_camera_zoom() { camera_zoom_ = 1.0; }
  // The part of the window the panels left free in the last frame (all of it without UI).
  const render::FreeArea& free_area() const { return free_area_; }
  // A bound on the shadow's distance from the origin in every 4D view [su]: the scene's
  // 4D radius, grown by perspective and by tubes.
  double framing_radius() const;
  double last_frame_t_s() const { return last_frame_t_s_; }
  // The profile's, then the scene's, then --render; the View section edits them from the
  // window's opening on.
  render::RenderOptions& render_options() { return render_options_; }
  void set_scene_radius4(double r) { scene_radius4_ = r; }
  // [main] The scene was replaced at run time (a station, a restore, a leader's scene):
  // the camera fits it again, the depth range and visual modes follow it, and every
  // item is uploaded afresh.
  void scene_replaced();
  // [main] The scene alone (no panels, no overlay labels) rendered offscreen at w x h,
  // read back as RGBA rows bottom-up: the chooser's thumbnails and the presenter's
  // picture. Empty when there is no window or the size is impossible.
  // thumbnail: without the probe, crossing marks computed at once.
  std::vector<uint8_t> render_offscreen(int w, int h, bool thumbnail = true);
  // [main] The presenter window (presenter.h): the view alone, each frame after the main
  // window's. False with a message when it cannot open (no main window, GLFW refuses).
  bool set_presenter(bool on);
  bool presenter_on() const { return presenter_ != nullptr; }
  // The renderer's host time of each frame rendered so far [ms].
  const std::vector<double>& frame_host_ms() const { return frame_host_ms_; }

  render::Window* window() { return window_.get(); }
  render::Renderer* renderer() { return renderer_.get(); }
  PointerService* pointer() { return pointer_.get(); }
  AppUi* ui() { return ui_.get(); }

 private:
  // The steps of render_frame, in order.
  void prepare_scene();                      // render options from the UI, uploads, passes
  void follow_view_centre();                 // the camera looks at the centre chosen this frame
  void draw_probe(const haptics::ProbeSnapshot& probe);
  void draw_panels(double t_s);
  void render_scene(const haptics::ProbeSnapshot& probe, int* fw, int* fh);
  void save_screenshot(bool last, int fw, int fh);
  // The camera's lens shift and distance for the free area of a fw x fh frame, keeping
  // the user's zoom (the wheel changes the distance between frames).
  void frame_camera(int fw, int fh, const render::FreeArea& area);

  void sync_renderer();  // uploads geometry that changed
  // The best view search as a job holding what it reads (no scene access), so it can run
  // off the main thread; fraction (may be null) is raised as it goes.
  std::function<std::optional<glm::dmat4>(std::atomic<float>* fraction)> best_view_search();
  void poll_best_view(double t_s);
  void draw_progress(double t_s);  // the bars of work running longer than 0.3 s
  void refresh_item_summaries(double t_s);

  const Options& options_;
  loader::ServiceTable& services_;
  core::ShadowFrameExchange& frames_;
  SceneModel& scene_;
  Session& session_;
  ViewCentreService& view_centre_;
  Report& report_;
  Session::MessageFn message_;

  std::unique_ptr<render::Window> window_;
  std::unique_ptr<render::Renderer> renderer_;
  std::unique_ptr<render::Overlay> overlay_;
  std::unique_ptr<PointerService> pointer_;
  std::unique_ptr<CrossingPasses> crossing_passes_;  // knot diagram, crossing marks, cutaway
  std::string colouring_status_shown_;  // the colouring mode's last word, said once
  void note_colouring_status();
  std::unique_ptr<AppUi> ui_;
  std::vector<uint32_t> render_handles_;     // per scene part, in scene order
  std::vector<uint64_t> uploaded_versions_;  // per item
  std::vector<UploadedPart> uploaded_parts_;  // parallel to render_handles_
  std::vector<double> frame_host_ms_;
  // The UI's one-line summary per item, recomputed when the view or geometry changes
  // (curves at once; surfaces once the view has rested, as their checks take milliseconds).
  std::vector<std::string> item_summaries_;
  std::vector<std::shared_ptr<const core::knots::DiagramDrawing>> item_drawings_;  // per item, the panel's inset
  uint64_t summary_key_ = 0;  // view/geometry state the summaries describe
  bool summary_has_surfaces_ = false;
  double view_changed_at_s_ = 0;
  std::unique_ptr<render::ViewAnimation> view_animation_;
  double view_animation_t0_ = 0;
  double scene_radius4_ = 1.0;  // max |p| over the scene: w of any view lies in [-r, r]
  render::RenderOptions render_options_;
  double last_frame_t_s_ = 0;
  bool screenshot_requested_ = false;
  render::FreeArea free_area_;
  double camera_zoom_ = 1.0;      // the user's distance / the framed distance
  double framed_distance_ = 0.0;  // the distance frame_camera set last (0: none yet)
  uint64_t frames_saved_ = 0;  // --frames-out: the numbered pictures written so far
  std::unique_ptr<render::OffscreenTarget> offscreen_;  // render_offscreen's target, kept between calls
  std::unique_ptr<Presenter> presenter_;                // closed before the main window
  void present();                                       // render_frame's last step
  // The best view search in interactive runs: on a worker, with a progress bar.
  std::future<std::optional<glm::dmat4>> best_view_job_;
  std::shared_ptr<std::atomic<float>> best_view_fraction_;
  render::Progress best_view_progress_, analyses_progress_;
};

// [main] Samples the cursor for the mouse device (see PointerService in frame_loop.cpp).
void update_pointer(PointerService& pointer, double wheel);

}  // namespace sb::app
