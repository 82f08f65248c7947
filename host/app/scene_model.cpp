#include "scene_model.h"

#include <cmath>
#include <cstdint>
#include <limits>

#include <core/geometry_ops.h>
#include <core/shadow_index.h>
#include <core/thread_role.h>

namespace sb::app {

glm::dmat4 from_row_major(const double* m) {
  glm::dmat4 r(1.0);
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 4; ++col) r[col][row] = m[row * 4 + col];
  return r;
}

void to_row_major(const glm::dmat4& r, double* m) {
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 4; ++col) m[row * 4 + col] = r[col][row];
}

namespace {

// Copies built geometry into shared immutable parts, filling what the object left out.
void adopt(SceneItem& item, core::Geometry&& g) {
  item.surfaces.clear();
  item.curves.clear();
  for (core::Surface& s : g.surfaces) {
    if (s.tangent_u.size() != s.positions.size() || s.tangent_v.size() != s.positions.size())
      core::estimate_tangents(s);
    item.surfaces.push_back(std::make_shared<const core::Surface>(std::move(s)));
    core::surface_index_for(item.surfaces.back());  // the shadow index: built once per geometry, here on main
  }
  for (core::Curve& c : g.curves) {
    if (c.arc_length.size() != c.positions.size()) core::compute_arc_length(c);
    item.curves.push_back(std::make_shared<const core::Curve>(std::move(c)));
    core::curve_index_for(item.curves.back());  // likewise
  }
  ++item.geometry_version;
}

}  // namespace

bool SceneModel::add_item(loader::PluginHost& host, const SceneItemSpec& spec, std::string* error) {
  if (!build_item(host, spec, error)) return false;
  publish();
  return true;
}

bool SceneModel::add_items(loader::PluginHost& host, const std::vector<SceneItemSpec>& specs,
                           const std::function<void(size_t, const std::string&)>& on_error,
                           const std::function<bool()>& stop) {
  for (size_t i = 0; i < specs.size(); ++i) {
    if (stop && stop()) return false;  // the app is quitting: no frame for a half-built scene
    std::string error;
    if (!build_item(host, specs[i], &error) && on_error) on_error(i, error);
  }
  publish();
  return true;
}

bool SceneModel::build_item(loader::PluginHost& host, const SceneItemSpec& spec, std::string* error) {
  // An item from a scene file is named by its file and line (of the parameter at fault).
  auto at = [&](size_t param) {
    const std::string& s = param < spec.param_sources.size() ? spec.param_sources[param] : spec.source;
    return s.empty() ? s : s + ": ";
  };
  SceneItem item;
  item.object = host.create_object(spec.object, error);
  if (!item.object) return *error = at(SIZE_MAX) + *error, false;
  for (size_t i = 0; i < spec.params.size(); ++i) {
    std::string why;
    if (!loader::set_param_text(item.object->get()->parameters(), spec.params[i].first, spec.params[i].second, &why)) {
      *error = at(i) + "object '" + spec.object + "' " + why;
      return false;
    }
  }
  core::Geometry g;
  if (!loader::build_geometry(*item.object, &g, error)) return *error = at(SIZE_MAX) + *error, false;
  adopt(item, std::move(g));
  items_.push_back(std::move(item));
  return true;
}

bool SceneModel::rebuild(size_t i, std::string* error) {
  if (i >= items_.size()) {
    *error = "no item " + std::to_string(i);
    return false;
  }
  core::Geometry g;
  if (!loader::build_geometry(*items_[i].object, &g, error)) return false;
  adopt(items_[i], std::move(g));
  publish();
  return true;
}

void SceneModel::set_view(const core::View4& view) {
  view_ = view;
  view_.rotation = core::reorthonormalize(view.rotation);
  publish();
}

void SceneModel::set_rotation(const glm::dmat4& rotation) {
  core::View4 v = view_;
  v.rotation = rotation;
  set_view(v);
}

void SceneModel::remove_all_items() {
  items_.clear();  // the frames own the geometry they show: the haptic thread's stays valid
  publish();
}

void SceneModel::publish() {
  std::vector<core::ShadowItemData> data;
  for (const SceneItem& it : items_) {
    if (!it.visible) continue;
    // The cached shadow index built in adopt() travels with the geometry.
    for (const auto& s : it.surfaces) data.push_back({s, nullptr, core::surface_index_for(s), nullptr});
    for (const auto& c : it.curves) data.push_back({nullptr, c, nullptr, core::curve_index_for(c)});
  }
  frames_.publish(std::make_unique<const core::ShadowFrame>(++generation_, view_, std::move(data)));
}

template <class Fn>
static void for_each_vertex(const std::vector<SceneItem>& items, Fn&& fn) {
  for (const SceneItem& it : items) {
    if (!it.visible) continue;
    for (const auto& s : it.surfaces)
      for (const glm::dvec4& p : s->positions) fn(p);
    for (const auto& c : it.curves)
      for (const glm::dvec4& p : c->positions) fn(p);
  }
}

void SceneModel::depth_range(double* w_min, double* w_max) const {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for_each_vertex(items_, [&](const glm::dvec4& p) {
    double w = core::project(view_, p).w;
    lo = std::min(lo, w);
    hi = std::max(hi, w);
  });
  if (!(lo <= hi)) lo = -1, hi = 1;
  *w_min = lo;
  *w_max = hi;
}

bool SceneModel::nearest_surface_vertex(const glm::dvec3& p, glm::dvec4* position, const core::Surface** surface) const {
  double best = std::numeric_limits<double>::infinity();
  for (const SceneItem& it : items_) {
    if (!it.visible) continue;
    for (const auto& s : it.surfaces)
      for (const glm::dvec4& q : s->positions) {
        const glm::dvec3 d = core::project(view_, q).position - p;
        if (glm::dot(d, d) < best) {
          best = glm::dot(d, d);
          *position = q;
          *surface = s.get();
        }
      }
  }
  return std::isfinite(best);
}

double SceneModel::shadow_radius() const {
  double r = 0;
  for_each_vertex(items_, [&](const glm::dvec4& q) { r = std::max(r, glm::length(core::project(view_, q).position)); });
  return r > 0 ? r : 1.0;
}

size_t SceneModel::vertex_count() const {
  size_t n = 0;
  for_each_vertex(items_, [&](const glm::dvec4&) { ++n; });
  return n;
}

size_t SceneModel::triangle_count() const {
  size_t n = 0;
  for (const SceneItem& it : items_)
    for (const auto& s : it.surfaces) n += s->triangles.size();
  return n;
}

void SceneService::get_view(double* rotation16) noexcept {
  if (core::refuse_on_haptic("IScene::get_view")) return;
  if (rotation16) to_row_major(scene_.view().rotation, rotation16);
}

int32_t SceneService::refuse_view(const std::string& why) {
  ++refused_views_;
  if (why != last_refusal_ && log_) {
    last_refusal_ = why;
    log_("IScene::set_view refused: " + why + "; the view is unchanged");
  }
  return SB_ERR_INVALID_ARGUMENT;
}

int32_t SceneService::set_view(const double* rotation16) noexcept {
  if (core::refuse_on_haptic("IScene::set_view")) return SB_ERR_STATE;
  try {
    if (!rotation16) return refuse_view("a null matrix");
    std::string why;
    const std::optional<glm::dmat4> r = core::checked_rotation(from_row_major(rotation16), &why);
    if (!r) return refuse_view(why);
    last_refusal_.clear();
    scene_.set_rotation(*r);
  } catch (...) {
    return SB_ERR_EXCEPTION;
  }
  return SB_OK;
}

void SceneService::post_event(const SbEvent* event) noexcept {
  if (core::refuse_on_haptic("IScene::post_event")) return;
  if (!event || event->struct_size < sizeof(SbEvent)) return;
  try {
    events_.push_back(*event);
  } catch (...) {
  }
}

std::vector<SbEvent> SceneService::take_events() {
  std::vector<SbEvent> out;
  out.swap(events_);
  return out;
}

}  // namespace sb::app
