#include "crossing_passes.h"

namespace sb::app {

bool CrossingPasses::init(render::Renderer& renderer, std::string* error) {
  renderer_ = &renderer;
  knot_ = std::make_unique<render::KnotDiagramPass>();
  if (!knot_->init(error)) return false;
  renderer.add_pass([this](const render::PassContext& ctx) { draw(ctx); });
  return true;
}

void CrossingPasses::update(const SceneModel& scene, const render::RenderOptions& options, uint64_t frame_generation,
                            bool synchronous) {
  options_ = options;
  curves_.clear();
  std::vector<std::shared_ptr<const core::Surface>> surfaces;
  for (const SceneItem& it : scene.items()) {
    if (!it.visible) continue;
    for (const auto& c : it.curves) curves_.push_back(c.get());
    for (const auto& s : it.surfaces) surfaces.push_back(s);
  }
  if (!draws_surfaces(options)) {
    marks_.clear();
    for (render::ItemHandle h : surface_items_) renderer_->set_surface_marks(h, {});
    return;
  }
  // One marks pass per surface; a new geometry replaces its pass.
  bool rebuilt = marks_.size() != surfaces.size();
  for (size_t i = 0; i < surfaces.size() && !rebuilt; ++i) rebuilt = marks_[i].surface != surfaces[i];
  if (rebuilt) {
    marks_.clear();
    for (size_t i = 0; i < surfaces.size(); ++i) {
      const auto& s = surfaces[i];
      Marks m{s, std::make_unique<render::CrossingMarksPass>(), i};
      std::string error;
      if (!m.pass->init(&error)) continue;  // the surface is then simply not drawn with marks
      // The adjacency the scene's shadow index already has (built when the geometry came).
      const std::shared_ptr<const core::SurfaceIndex> index = core::surface_index_for(s);
      m.pass->set_surface(*s, std::shared_ptr<const std::vector<glm::u32vec3>>(index, &index->neighbors));
      marks_.push_back(std::move(m));
    }
    marked_generation_ = 0;
  }
  for (Marks& m : marks_)
    m.pass->set_params({double(options.crossing_marks.width), double(options.cutaway.width)});
  if (frame_generation != marked_generation_) {
    marked_generation_ = frame_generation;
    for (Marks& m : marks_) {
      if (synchronous) m.pass->update(m.surface, scene.view());
      else m.pass->update_async(m.surface, scene.view());
    }
  }
  for (Marks& m : marks_) m.pass->poll();
  for (render::ItemHandle h : surface_items_) renderer_->set_surface_marks(h, {});
  for (Marks& m : marks_)
    if (m.index < surface_items_.size())
      renderer_->set_surface_marks(surface_items_[m.index],
                                   m.pass->surface_marks(options.crossing_marks.on, options.cutaway.on));
}

void CrossingPasses::draw(const render::PassContext& ctx) {
  if (!ctx.options || !ctx.view || !ctx.camera) return;
  if (options_.knot_diagram.on && !curves_.empty()) {
    render::KnotDiagramStyle style;
    style.background = renderer_->settings().background;
    style.line_width_px = options_.knot_diagram.line_width_px;
    style.gap_px = options_.knot_diagram.gap_px;
    style.clear = options_.knot_diagram.alone;
    knot_->draw(curves_, *ctx.view, ctx.shadow_to_clip, ctx.width, ctx.height, style);
  }
}

}  // namespace sb::app
