// The knot-diagram and crossing-marks/cutaway passes (host/render) driven from the scene:
// which curves and surfaces they draw, and when the marks are recomputed (each 4D view
// change; in the background while a user rotates, at once in scripted runs).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <render/crossing_marks.h>
#include <render/knot_diagram.h>
#include <render/render_options.h>
#include <render/renderer.h>

#include "scene_model.h"

namespace sb::core {
struct SurfaceDiagram;
}

namespace sb::app {

class CrossingPasses {
 public:
  // [main, GL current] Registers one extra pass with the renderer (it outlives this).
  bool init(render::Renderer& renderer, std::string* error);
  // [main] Each frame, before Renderer::render: picks up the scene's curves and surfaces
  // and recomputes the marks when the view or the geometry changed.
  void update(const SceneModel& scene, const render::RenderOptions& options, uint64_t frame_generation,
              bool synchronous);
  // [main] The renderer's items for the scene's visible surfaces, in scene order (after
  // each upload): the marks are drawn on them by the renderer's surface shader, so they
  // compose with every other mode.
  void set_surface_items(std::vector<render::ItemHandle> handles) { surface_items_ = std::move(handles); }
  // Whether a marks update is running in the background.
  bool busy() const {
    for (const Marks& m : marks_)
      if (m.pass->busy()) return true;
    return false;
  }
  // Whether the marks are computed at all.
  static bool draws_surfaces(const render::RenderOptions& o) { return o.crossing_marks.on || o.cutaway.on; }
  // The colouring mode's word on a surface it draws plain (empty when every visible
  // surface is coloured, or the mode is off).
  const std::string& colouring_status() const { return colouring_status_; }

 private:
  void draw(const render::PassContext& ctx);
  void update_marks(const SceneModel& scene, const render::RenderOptions& options, uint64_t frame_generation,
                    bool synchronous, const std::vector<std::shared_ptr<const core::Surface>>& surfaces,
                    std::vector<render::SurfaceMarks>* per_item);
  void update_colouring(const SceneModel& scene, const render::RenderOptions& options, bool synchronous,
                        const std::vector<std::shared_ptr<const core::Surface>>& surfaces,
                        std::vector<render::SurfaceMarks>* per_item);
  std::unique_ptr<render::KnotDiagramPass> knot_;
  struct Marks {
    std::shared_ptr<const core::Surface> surface;
    std::unique_ptr<render::CrossingMarksPass> pass;
    size_t index = 0;  // into surface_items_
  };
  std::vector<render::ItemHandle> surface_items_;
  std::vector<Marks> marks_;
  struct Colouring {  // per visible surface, in scene order
    std::shared_ptr<const core::Surface> surface;
    std::shared_ptr<const core::SurfaceDiagram> diagram;  // the view's, whose colours are uploaded
    std::unique_ptr<render::SheetColours> colours;
    int n = 0;  // the colouring's modulus, 0 = none
  };
  std::vector<Colouring> colourings_;
  std::string colouring_status_;
  std::vector<const core::Curve*> curves_;
  render::RenderOptions options_;
  uint64_t marked_generation_ = 0;
  render::Renderer* renderer_ = nullptr;
};

}  // namespace sb::app
