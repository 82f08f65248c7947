// The knot-diagram and crossing-marks/cutaway passes (host/render) driven from the scene:
// which curves and surfaces they draw, and when the marks are recomputed (each 4D view
// change; in the background while a user rotates, at once in scripted runs), and the
// colouring mode's colours: a surface's sheets and a curve item's arcs in this view.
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
  // [main] The same for the visible curves, in scene order (each item's curves in turn):
  // the colouring mode paints their arcs through the renderer.
  void set_curve_items(std::vector<render::ItemHandle> handles) { curve_items_ = std::move(handles); }
  // Whether a marks update is running in the background.
  bool busy() const {
    for (const Marks& m : marks_)
      if (m.pass->busy()) return true;
    return false;
  }
  // Whether the marks are computed at all.
  static bool draws_surfaces(const render::RenderOptions& o) { return o.crossing_marks.on || o.cutaway.on; }
  // The colouring mode's word on a surface or curve it draws plain, or on what a painted
  // curve in R^4 shows (its 3D shadow's diagram); empty when every visible one is coloured
  // without a caveat, or the mode is off.
  const std::string& colouring_status() const { return colouring_status_; }

 private:
  void draw(const render::PassContext& ctx);
  // The colouring mode on the curves: each item's knot or link diagram in this view (its
  // arcs and colourings, derived_data's, computed when the view or the curves change),
  // painted on the renderer's line or tube and on the knot-diagram pass. Returns the word
  // on an item drawn plain, if any.
  std::string update_curve_colouring(const SceneModel& scene, const render::RenderOptions& options);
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
  struct CurveColouring {  // per visible item with curves, in scene order
    std::vector<std::shared_ptr<const core::Curve>> curves;  // the item's, as derived_data keys them
    std::vector<render::ItemHandle> handles;  // the renderer's, one per curve
    core::View4 view;                         // the view the colours are of
    std::string status;                       // why it is drawn plain (or what it shows), or empty
  };
  std::vector<CurveColouring> curve_colourings_;
  std::vector<std::vector<glm::vec3>> curve_segment_colours_;  // parallel to curves_; empty: plain
  std::vector<render::ItemHandle> curve_items_;
  std::string colouring_status_;
  std::vector<const core::Curve*> curves_;
  render::RenderOptions options_;
  uint64_t marked_generation_ = 0;
  render::Renderer* renderer_ = nullptr;
};

}  // namespace sb::app
