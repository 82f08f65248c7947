// The scene: object instances, the geometry they built, and the 4D view. The main thread
// owns it; every change publishes a new immutable shadow frame for the haptic thread.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <shadowbench/mode.h>

#include <core/geometry.h>
#include <core/shadow_frame.h>
#include <core/so4.h>
#include <loader/instances.h>

#include "workshop_files.h"

namespace sb::app {

struct SceneItem {
  std::unique_ptr<loader::ObjectInstance> object;
  std::vector<std::shared_ptr<const core::Surface>> surfaces;
  std::vector<std::shared_ptr<const core::Curve>> curves;
  bool visible = true;
  uint64_t geometry_version = 0;  // bumps on each rebuild, so the renderer re-uploads
};

class SceneModel {
 public:
  explicit SceneModel(core::ShadowFrameExchange& frames) : frames_(frames) {}

  // [main] Creates, configures and builds one item, then publishes. False with *error
  // naming the object and the reason; the scene is left as it was.
  bool add_item(loader::PluginHost& host, const SceneItemSpec& spec, std::string* error);
  // [main] Adds the items of specs in order and publishes one frame for them all: a frame
  // analyses every item (sheet crossings are pairwise), so one publish per item made
  // loading N items cost O(N^2) analyses. An item that fails is left out, reported through
  // on_error(index in specs, message). Between items, stop() (when given) may end the
  // load early: the result is then false and nothing is published (the app is quitting).
  bool add_items(loader::PluginHost& host, const std::vector<SceneItemSpec>& specs,
                 const std::function<void(size_t, const std::string&)>& on_error,
                 const std::function<bool()>& stop = {});
  // [main] Removes every item (a station or a restored scene replaces them) and publishes.
  void remove_all_items();
  // [main] Rebuilds item i after a parameter change. On failure the old geometry stays.
  bool rebuild(size_t i, std::string* error);

  std::vector<SceneItem>& items() { return items_; }
  const std::vector<SceneItem>& items() const { return items_; }

  // [main] The view; set_view re-orthonormalises and publishes.
  const core::View4& view() const { return view_; }
  void set_view(const core::View4& view);
  void set_rotation(const glm::dmat4& rotation);

  // [main] Publishes the current items and view as a new shadow frame.
  void publish();
  // [main] Frames published so far (each one analyses the whole scene once).
  uint64_t publish_count() const { return generation_; }

  // [main] The range of w over every vertex in the current view, for colour and sound.
  void depth_range(double* w_min, double* w_max) const;
  // [main] The surface vertex nearest to shadow point p (its 4D position and surface), or
  // false when the scene has no surface.
  bool nearest_surface_vertex(const glm::dvec3& p, glm::dvec4* position, const core::Surface** surface) const;
  // [main] Radius of the scene's shadow around the origin (for calibration and camera).
  double shadow_radius() const;

  size_t vertex_count() const;
  size_t triangle_count() const;

 private:
  core::ShadowFrameExchange& frames_;
  std::vector<SceneItem> items_;
  core::View4 view_;
  bool build_item(loader::PluginHost& host, const SceneItemSpec& spec, std::string* error);  // no publish
  uint64_t generation_ = 0;
};

// The IScene service modes use: the view and posting events, applied by the app. Every
// method is [main]: from the haptic thread each is refused (SB_ERR_STATE or nothing) and
// logged once (core::refuse_on_haptic), so a tick can never publish a frame or race the
// main thread's event list.
class SceneService final : public sb::IScene {
 public:
  // log receives one sentence per refused set_view (the first of each reason in a row).
  explicit SceneService(SceneModel& scene, std::function<void(const std::string&)> log = {})
      : scene_(scene), log_(std::move(log)) {}
  void set_log(std::function<void(const std::string&)> log) { log_ = std::move(log); }
  void get_view(double* rotation16) noexcept override;
  // Refuses (SB_ERR_INVALID_ARGUMENT, the reason logged, the view unchanged) a matrix that
  // is not a rotation: see core::checked_rotation. Drift within its tolerance is removed.
  int32_t set_view(const double* rotation16) noexcept override;
  void post_event(const SbEvent* event) noexcept override;
  // [main] Events posted since the last call.
  std::vector<SbEvent> take_events();
  // [main] set_view calls refused for their matrix.
  uint64_t refused_views() const { return refused_views_; }

 private:
  int32_t refuse_view(const std::string& why);
  SceneModel& scene_;
  std::function<void(const std::string&)> log_;
  std::string last_refusal_;  // logged once until another reason (or an accepted view) comes
  uint64_t refused_views_ = 0;
  std::vector<SbEvent> events_;
};

// Row-major 16 doubles <-> glm (column-major).
glm::dmat4 from_row_major(const double* m);
void to_row_major(const glm::dmat4& r, double* m);

}  // namespace sb::app
