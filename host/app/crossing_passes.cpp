#include "crossing_passes.h"

#include <core/derived_data.h>
#include <core/surface_diagram.h>

#include <algorithm>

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
  // What the renderer's surface shader draws on each item: marks, cutaway, sheet colours.
  std::vector<render::SurfaceMarks> per_item(surface_items_.size());
  update_marks(scene, options, frame_generation, synchronous, surfaces, &per_item);
  update_colouring(scene, options, synchronous, surfaces, &per_item);
  const std::string curves_status = update_curve_colouring(scene, options);
  if (!curves_status.empty())
    colouring_status_ = colouring_status_.empty() ? curves_status : colouring_status_ + "; " + curves_status;
  for (size_t i = 0; i < surface_items_.size(); ++i) renderer_->set_surface_marks(surface_items_[i], per_item[i]);
}

void CrossingPasses::update_marks(const SceneModel& scene, const render::RenderOptions& options,
                                  uint64_t frame_generation, bool synchronous,
                                  const std::vector<std::shared_ptr<const core::Surface>>& surfaces,
                                  std::vector<render::SurfaceMarks>* per_item) {
  if (!draws_surfaces(options)) {
    marks_.clear();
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
  for (Marks& m : marks_)
    if (m.index < per_item->size())
      (*per_item)[m.index] = m.pass->surface_marks(options.crossing_marks.on, options.cutaway.on);
}

void CrossingPasses::update_colouring(const SceneModel& scene, const render::RenderOptions& options,
                                      bool synchronous,
                                      const std::vector<std::shared_ptr<const core::Surface>>& surfaces,
                                      std::vector<render::SurfaceMarks>* per_item) {
  if (!options.colouring.on) {
    colourings_.clear();
    colouring_status_.clear();
    return;
  }
  colourings_.resize(surfaces.size());
  std::string status;
  for (size_t i = 0; i < surfaces.size(); ++i) {
    Colouring& c = colourings_[i];
    if (c.surface != surfaces[i] || !c.colours) {
      c = Colouring{};
      c.surface = surfaces[i];
      c.colours = std::make_unique<render::SheetColours>();
    }
    // The diagram of this view (the sheet crossings worker computes it after a view change;
    // a scripted frame waits for it). Until it comes the surface is drawn plain: the last
    // view's sheets are not this view's.
    const std::shared_ptr<const core::SurfaceDiagram> d =
        synchronous ? core::derived_data().surface_diagram(c.surface, scene.view())
                    : core::derived_data().find_surface_diagram(c.surface, scene.view());
    if (d != c.diagram) {
      c.diagram = d;
      std::vector<glm::vec3> colours;
      c.n = 0;
      if (d) colours = core::colouring_triangle_colours(*d, &c.n);
      if (colours.size() != c.surface->triangles.size()) colours.clear();
      c.colours->upload(colours);
    }
    if (i < per_item->size()) (*per_item)[i].colours_tex = c.colours->tex();
    if (!d || c.colours->tex()) continue;
    if (!d->generic)
      status = "colouring: this view is not generic (no broken surface diagram): drawn plain";
    else if (!d->problem.empty())
      status = "colouring: " + d->problem + ": drawn plain";
    else
      status = "colouring: no non-trivial 3-, 5- or 7-colouring in this view: drawn plain";
  }
  colouring_status_ = status;
}

std::string CrossingPasses::update_curve_colouring(const SceneModel& scene, const render::RenderOptions& options) {
  if (!options.colouring.on) {
    for (const CurveColouring& c : curve_colourings_)
      for (render::ItemHandle h : c.handles) renderer_->set_curve_colours(h, {});
    curve_colourings_.clear();
    curve_segment_colours_.clear();
    return {};
  }
  std::vector<CurveColouring> now;
  size_t next_handle = 0;
  for (const SceneItem& it : scene.items()) {
    if (!it.visible || it.curves.empty()) continue;
    CurveColouring c;
    c.curves = it.curves;
    for (size_t k = 0; k < it.curves.size(); ++k)
      c.handles.push_back(next_handle < curve_items_.size() ? curve_items_[next_handle++] : 0);
    c.view = scene.view();
    now.push_back(std::move(c));
  }
  const bool same = now.size() == curve_colourings_.size() &&
                    std::equal(now.begin(), now.end(), curve_colourings_.begin(), [](const auto& a, const auto& b) {
                      return a.curves == b.curves && a.handles == b.handles && core::same_view(a.view, b.view);
                    });
  if (!same) {
    // A new view or new curves: the diagram is another, and so are its arcs. The analysis
    // is the one --info and the shadow frame's consumers share (derived_data), per item.
    curve_segment_colours_.clear();
    for (CurveColouring& c : now) {
      const auto a = core::derived_data().knot_analysis(c.curves, c.view);
      const auto k = core::derived_data().knot_colourings(c.curves, c.view);
      std::vector<std::vector<glm::vec3>> colours;
      if (!a->diagram) {
        c.status = "colouring: no knot diagram in this view (" + a->error + "): drawn plain";
      } else if (a->diagram->perturbed) {
        c.status = "colouring: this view is not generic (" + a->diagram->note + "): drawn plain";
      } else if (!k || !k->problem.empty()) {
        c.status = "colouring: " + (k ? k->problem : std::string("no colourings")) + ": drawn plain";
      } else {
        std::vector<const core::Curve*> ptrs;
        for (const auto& curve : c.curves) ptrs.push_back(curve.get());
        colours = core::knots::colouring_segment_colours(*a->diagram, *k, ptrs);
        // A link's colourings prove it non-trivial only by outnumbering the unlink's.
        if (colours.empty())
          c.status = c.curves.size() > 1
                         ? "colouring: no more 3-, 5- or 7-colourings than the " + std::to_string(c.curves.size()) +
                               "-component unlink has (n^" + std::to_string(c.curves.size()) + "): drawn plain"
                         : "colouring: no non-trivial 3-, 5- or 7-colouring in this view: drawn plain";
      }
      // Painted, but what is coloured is the shadow's diagram: every closed curve in R^4 is
      // unknotted, so say so rather than let the picture claim the curve knotted.
      bool in_r4 = false;
      for (const auto& curve : c.curves)
        for (const auto& p : curve->positions) in_r4 = in_r4 || p.w != curve->positions.front().w;
      if (c.status.empty() && in_r4)
        c.status = "colouring: these are the arcs of the 3D shadow's diagram in this view; the curve itself is "
                   "unknotted in R^4";
      if (colours.size() != c.curves.size()) colours.assign(c.curves.size(), {});  // drawn plain
      for (size_t i = 0; i < c.curves.size(); ++i) {
        if (c.handles[i]) renderer_->set_curve_colours(c.handles[i], colours[i]);
        curve_segment_colours_.push_back(std::move(colours[i]));
      }
    }
    curve_colourings_ = std::move(now);
  }
  std::string status;
  for (const CurveColouring& c : curve_colourings_)
    if (!c.status.empty()) status = c.status;
  return status;
}

void CrossingPasses::draw(const render::PassContext& ctx) {
  if (!ctx.options || !ctx.view || !ctx.camera) return;
  if (options_.knot_diagram.on && !curves_.empty()) {
    render::KnotDiagramStyle style;
    style.background = renderer_->settings().background;
    style.line_width_px = options_.knot_diagram.line_width_px;
    style.gap_px = options_.knot_diagram.gap_px;
    style.clear = options_.knot_diagram.alone;
    if (options_.colouring.on && curve_segment_colours_.size() == curves_.size())
      style.segment_colours = &curve_segment_colours_;
    knot_->draw(curves_, *ctx.view, ctx.shadow_to_clip, ctx.width, ctx.height, style);
  }
}

}  // namespace sb::app
