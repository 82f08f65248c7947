#include "scene_model.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include <core/geometry_ops.h>
#include <core/shadow_index.h>
#include <core/thread_role.h>

#include "scene_parts.h"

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

// A saved or added part joins its item, its index built now (before any frame shows it).
void append_part(SceneItem& item, std::shared_ptr<const core::Surface> s, std::shared_ptr<const core::Curve> c,
                 const PartMeta& m) {
  if (s) {
    core::surface_index_for(s);
    item.surfaces.push_back(std::move(s));
    item.surface_meta.push_back(m);
  } else {
    core::curve_index_for(c);
    item.curves.push_back(std::move(c));
    item.curve_meta.push_back(m);
  }
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// b differs from a at most in its positions and tangents (so b is a version of a that
// SurfaceVersions can make).
bool positions_only(const core::Surface& a, const core::Surface& b) {
  return a.positions.size() == b.positions.size() && a.triangles == b.triangles && same_bits(a.uv, b.uv) &&
         a.name == b.name && a.source_dim == b.source_dim && a.grid_u == b.grid_u && a.grid_v == b.grid_v &&
         a.wrap_u == b.wrap_u && a.wrap_v == b.wrap_v && a.closed == b.closed && a.orientable == b.orientable &&
         a.embedded == b.embedded && a.euler_characteristic == b.euler_characteristic;
}

}  // namespace

// Copies built geometry into shared immutable parts, filling what the object left out. A
// rebuild keeps the parts' ids in order (the i-th surface stays the i-th); extra parts get
// new ones.
void SceneModel::adopt(SceneItem& item, core::Geometry&& g) {
  const std::vector<PartMeta> old_s = item.surface_meta, old_c = item.curve_meta;
  item.surfaces.clear();
  item.curves.clear();
  item.surface_meta.clear();
  item.curve_meta.clear();
  for (core::Surface& s : g.surfaces) {
    if (s.tangent_u.size() != s.positions.size() || s.tangent_v.size() != s.positions.size())
      core::estimate_tangents(s);
    item.surfaces.push_back(std::make_shared<const core::Surface>(std::move(s)));
    core::surface_index_for(item.surfaces.back());  // the shadow index: built once per geometry, here on main
    const size_t k = item.surface_meta.size();
    item.surface_meta.push_back({k < old_s.size() ? old_s[k].id : new_id(), new_version(), version_counter_});
  }
  for (core::Curve& c : g.curves) {
    if (c.arc_length.size() != c.positions.size()) core::compute_arc_length(c);
    item.curves.push_back(std::make_shared<const core::Curve>(std::move(c)));
    core::curve_index_for(item.curves.back());  // likewise
    const size_t k = item.curve_meta.size();
    item.curve_meta.push_back({k < old_c.size() ? old_c[k].id : new_id(), new_version(), version_counter_});
  }
  item.edited = false;
  ++item.geometry_version;
  geometry_dirty_ = true;
}

bool SceneModel::add_item(loader::PluginHost& host, const SceneItemSpec& spec, std::string* error) {
  if (!build_item(host, spec, error)) return false;
  clear_history();  // an undo step never spans a new object
  publish();
  return true;
}

bool SceneModel::add_items(loader::PluginHost& host, const std::vector<SceneItemSpec>& specs,
                           const std::function<void(size_t, const std::string&)>& on_error,
                           const std::function<bool()>& stop) {
  // Saved ids first, so no new id handed out during the load takes one of them.
  for (const SceneItemSpec& spec : specs) {
    for (uint64_t id : spec.ids) reserve_ids_above(id);
    for (const SavedPart& p : spec.parts) reserve_ids_above(p.id);
  }
  for (size_t i = 0; i < specs.size(); ++i) {
    if (stop && stop()) return false;  // the app is quitting: no frame for a half-built scene
    std::string error;
    if (!build_item(host, specs[i], &error) && on_error) on_error(i, error);
  }
  clear_history();
  publish();
  return true;
}

bool SceneModel::build_item(loader::PluginHost& host, const SceneItemSpec& spec, std::string* error) {
  // An item from a scene file is named by its file and line (of the parameter at fault).
  auto at = [&](size_t param) {
    const std::string& s = param < spec.param_sources.size() ? spec.param_sources[param] : spec.source;
    return s.empty() ? s : s + ": ";
  };
  if (!spec.error.empty()) return *error = spec.error_source + ": " + spec.error, false;
  SceneItem item;
  item.material = spec.material;
  if (!spec.object.empty()) {
    item.object = host.create_object(spec.object, error);
    if (!item.object && spec.has_parts) {
      // The saved geometry is the item: it loads without its object, which is kept by name
      // with its parameters for the next save.
      const bool missing = !host.registry().find(spec.object);
      notes_.push_back(at(SIZE_MAX) + "object plugin '" + spec.object + "' is " +
                       (missing ? "missing" : "unavailable (" + *error + ")") +
                       ": the item is loaded from its saved geometry; rebuilding it from its parameters is "
                       "unavailable until the plugin is back");
      error->clear();
      item.missing_object = spec.object;
      item.missing_params = spec.params;
    } else if (!item.object) {
      return *error = at(SIZE_MAX) + *error, false;
    }
    for (size_t i = 0; item.object && i < spec.params.size(); ++i) {
      std::string why;
      if (!loader::set_param_text(item.object->get()->parameters(), spec.params[i].first, spec.params[i].second, &why)) {
        *error = at(i) + "object '" + spec.object + "' " + why;
        return false;
      }
    }
  } else if (!spec.has_parts) {
    return *error = at(SIZE_MAX) + "an item needs an \"object\" or saved \"parts\"", false;
  }
  // A saved id once per scene: not another item's, nor another part's of this item.
  std::vector<uint64_t> taken;
  auto claim = [&](uint64_t wanted, uint64_t fallback) {
    const bool twice = std::find(taken.begin(), taken.end(), wanted) != taken.end();
    const uint64_t id = twice ? (fallback ? fallback : new_id()) : claim_id(wanted, fallback);
    taken.push_back(id);
    return id;
  };
  if (spec.has_parts) {
    // Saved geometry, as it was (the object, if any, keeps its parameters for a rebuild).
    for (const SavedPart& part : spec.parts) {
      std::shared_ptr<const core::Surface> s;
      std::shared_ptr<const core::Curve> c;
      if (!load_saved_part(part, &s, &c, error)) return false;
      append_part(item, std::move(s), std::move(c), {claim(part.id, 0), new_version(), version_counter_});
    }
    item.edited = spec.edited || !item.object;  // an item without its object always saves its geometry
    ++item.geometry_version;
    geometry_dirty_ = true;
  } else {
    core::Geometry g;
    if (!loader::build_geometry(*item.object, &g, error)) return *error = at(SIZE_MAX) + *error, false;
    adopt(item, std::move(g));
    // The ids the scene saved for its parts, surfaces first, while they are free.
    size_t k = 0;
    for (PartMeta& m : item.surface_meta)
      if (k < spec.ids.size()) m.id = claim(spec.ids[k++], m.id);
    for (PartMeta& m : item.curve_meta)
      if (k < spec.ids.size()) m.id = claim(spec.ids[k++], m.id);
  }
  items_.push_back(std::move(item));
  return true;
}

uint64_t SceneModel::claim_id(uint64_t wanted, uint64_t fallback) {
  PartRef r;
  if (wanted == 0 || find_part(wanted, &r)) return fallback ? fallback : new_id();
  reserve_ids_above(wanted);
  return wanted;
}

bool SceneModel::rebuild(size_t i, std::string* error) {
  if (i >= items_.size()) {
    *error = "no item " + std::to_string(i);
    return false;
  }
  if (!items_[i].object) {
    *error = items_[i].missing_object.empty()
                 ? "item " + std::to_string(i) + " has no object to rebuild it from (it was added by a mode)"
                 : "item " + std::to_string(i) + "'s object plugin '" + items_[i].missing_object +
                       "' is missing: it cannot be rebuilt from its parameters";
    return false;
  }
  core::Geometry g;
  if (!loader::build_geometry(*items_[i].object, &g, error)) return false;
  for (const PartMeta& m : items_[i].surface_meta) versions_.erase(m.id);
  adopt(items_[i], std::move(g));
  clear_history();  // the steps before name geometry the rebuild replaced
  publish();
  return true;
}

void SceneModel::set_view(const core::View4& view) {
  view_ = view;
  ++view_generation_;
  view_.rotation = core::reorthonormalize(view.rotation);
  publish();
}

void SceneModel::set_rotation(const glm::dmat4& rotation) {
  core::View4 v = view_;
  v.rotation = rotation;
  set_view(v);
}

void SceneModel::remove_all_items() {
  items_.clear();
  clear_history();  // its steps name parts that are gone
  versions_.clear();  // the frames own the geometry they show: the haptic thread's stays valid
  geometry_dirty_ = true;
  publish();
}

void SceneModel::publish() {
  std::vector<core::ShadowItemData> data;
  for (const SceneItem& it : items_) {
    if (!it.visible) continue;
    // The cached shadow index built in adopt() travels with the geometry.
    for (size_t k = 0; k < it.surfaces.size(); ++k) {
      const PartMeta& m = it.surface_meta[k];
      data.push_back({it.surfaces[k], nullptr, core::surface_index_for(it.surfaces[k]), nullptr, m.id, m.version, m.topology});
    }
    for (size_t k = 0; k < it.curves.size(); ++k) {
      const PartMeta& m = it.curve_meta[k];
      data.push_back({nullptr, it.curves[k], nullptr, core::curve_index_for(it.curves[k]), m.id, m.version, m.topology});
    }
  }
  if (geometry_dirty_) ++geometry_generation_, geometry_dirty_ = false;
  if (view_generation_ == 0) view_generation_ = 1;
  frames_.publish(std::make_unique<const core::ShadowFrame>(++generation_, view_, std::move(data),
                                                            geometry_generation_, view_generation_));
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

// ---- Editing ----

bool SceneModel::find_part(uint64_t id, PartRef* out) const {
  if (id == 0) return false;
  for (size_t i = 0; i < items_.size(); ++i) {
    const SceneItem& it = items_[i];
    for (size_t k = 0; k < it.surface_meta.size(); ++k)
      if (it.surface_meta[k].id == id) return *out = {i, true, k}, true;
    for (size_t k = 0; k < it.curve_meta.size(); ++k)
      if (it.curve_meta[k].id == id) return *out = {i, false, k}, true;
  }
  return false;
}

const PartMeta* SceneModel::part_meta(uint64_t id) const {
  PartRef r;
  if (!find_part(id, &r)) return nullptr;
  const SceneItem& it = items_[r.item];
  return r.surface ? &it.surface_meta[r.part] : &it.curve_meta[r.part];
}

void SceneModel::changed() {
  geometry_dirty_ = true;
  if (!open_ && !hold_publish_) publish();
}

bool SceneModel::move_parts(const std::vector<PartPositions>& parts) {
  hold_publish_ = true;
  bool found = false, moved = false;
  for (const PartPositions& p : parts) {
    if (p.positions) {
      PartRef r;
      if (!find_part(p.id, &r) || !r.surface) continue;
      bool unchanged = false;
      std::shared_ptr<const core::Surface> v = positions_version(p.id, r, p.positions, p.count, &unchanged);
      found = found || v || unchanged;
      if (v) install_version(p.id, r, std::move(v)), moved = true;
      continue;
    }
    const bool replaced = replace_part(p.id, p.surface, p.curve, true);
    found = found || replaced, moved = moved || replaced;
  }
  hold_publish_ = false;
  if (moved && !open_) publish();
  return found;
}

uint64_t SceneModel::add_part(std::shared_ptr<const core::Surface> s, std::shared_ptr<const core::Curve> c) {
  SceneItem item;
  const uint64_t id = new_id();
  append_part(item, std::move(s), std::move(c), {id, new_version(), version_counter_});
  item.edited = true;
  item.geometry_version = 1;
  items_.push_back(std::move(item));
  changed();
  return id;
}

bool SceneModel::replace_part(uint64_t id, std::shared_ptr<const core::Surface> s,
                              std::shared_ptr<const core::Curve> c, bool same_topology,
                              const std::vector<uint32_t>* moved) {
  PartRef r;
  if (!find_part(id, &r) || (r.surface ? !s : !c)) return false;
  SceneItem& it = items_[r.item];
  PartMeta& m = r.surface ? it.surface_meta[r.part] : it.curve_meta[r.part];
  if (r.surface && same_topology && positions_only(*it.surfaces[r.part], *s)) {
    // Only the positions differ: the recycled versions' path (s itself is not kept).
    static const uint32_t kNone = 0;
    bool unchanged = false;
    std::shared_ptr<const core::Surface> v = positions_version(id, r, s->positions.data(), s->positions.size(), &unchanged);
    if (unchanged) v = next_version(id, r, &kNone, s->positions.data(), 0);  // a change all the same, as asked
    // Tangents the caller gave that the moved mesh does not give stay the caller's: s is kept.
    if (v && (!s->tangent_u.empty() || !s->tangent_v.empty()) &&
        !(same_bits(v->tangent_u, s->tangent_u) && same_bits(v->tangent_v, s->tangent_v)))
      v.reset();
    if (v) {
      install_version(id, r, std::move(v));
      return true;
    }
  }
  if (r.surface) {
    // Same topology: the old index refitted to the new positions, not a new build.
    const auto old = core::surface_index_for(it.surfaces[r.part]);
    if (same_topology && old) {
      auto idx = std::make_shared<core::SurfaceIndex>();
      idx->bvh = core::copy_bvh4(old->bvh);
      idx->neighbors = old->neighbors;
      bool refitted = false;
      if (moved && moved->size() * 8 < s->positions.size()) {
        // A few vertices: their leaves and the paths above them only.
        idx->links = old->links ? old->links : core::bvh_links(old->bvh);
        idx->vertex_triangles = old->vertex_triangles ? old->vertex_triangles : core::vertex_triangle_lists(*s);
        refitted = core::refit_surface_index_partial(*idx, *s, *idx->links, *idx->vertex_triangles, moved->data(),
                                                     moved->size());
      }
      if (!refitted) refitted = core::refit_surface_index(*idx, *s);
      if (refitted) core::adopt_surface_index(s, std::move(idx));
    }
    core::surface_index_for(s);
    it.surfaces[r.part] = std::move(s);
  } else {
    const auto old = core::curve_index_for(it.curves[r.part]);
    if (same_topology && old) {
      auto idx = std::make_shared<core::CurveIndex>();
      idx->bvh = core::copy_bvh4(old->bvh);
      idx->segment_count = old->segment_count;
      if (core::refit_curve_index(*idx, *c)) core::adopt_curve_index(c, std::move(idx));
    }
    core::curve_index_for(c);
    it.curves[r.part] = std::move(c);
  }
  m.version = new_version();
  if (!same_topology) m.topology = m.version;
  it.edited = true;
  ++it.geometry_version;
  changed();
  return true;
}

bool SceneModel::remove_part(uint64_t id) {
  PartRef r;
  if (!find_part(id, &r)) return false;
  SceneItem& it = items_[r.item];
  if (r.surface) {
    versions_.erase(id);
    it.surfaces.erase(it.surfaces.begin() + long(r.part));
    it.surface_meta.erase(it.surface_meta.begin() + long(r.part));
  } else {
    it.curves.erase(it.curves.begin() + long(r.part));
    it.curve_meta.erase(it.curve_meta.begin() + long(r.part));
  }
  it.edited = true;
  ++it.geometry_version;
  changed();
  return true;
}

bool SceneModel::move_surface_vertices(uint64_t id, const uint32_t* indices, const glm::dvec4* p, size_t count) {
  PartRef r;
  if (!find_part(id, &r) || !r.surface) return false;
  std::shared_ptr<const core::Surface> s = next_version(id, r, indices, p, count);
  if (!s) return false;
  install_version(id, r, std::move(s));
  return true;
}

std::shared_ptr<const core::Surface> SceneModel::next_version(uint64_t id, const PartRef& r, const uint32_t* moved,
                                                              const glm::dvec4* p, size_t count) {
  auto& versions = versions_[id];
  if (!versions) versions = std::make_unique<core::SurfaceVersions>();
  return versions->next(items_[r.item].surfaces[r.part], moved, p, count);
}

std::shared_ptr<const core::Surface> SceneModel::positions_version(uint64_t id, const PartRef& r, const glm::dvec4* p,
                                                                   size_t count, bool* unchanged) {
  *unchanged = false;
  const std::vector<glm::dvec4>& now = items_[r.item].surfaces[r.part]->positions;
  if (!p || count != now.size()) return nullptr;
  // A refit along the moved leaves pays per moved vertex what the flat refit pays per
  // node: past an eighth of the vertices the flat one is cheaper (and so is not listing).
  const size_t few = count / 8;
  publish_moved_.clear();
  for (size_t v = 0; v < count && publish_moved_.size() <= few; ++v)
    if (std::memcmp(&p[v], &now[v], sizeof(glm::dvec4)) != 0) publish_moved_.push_back(uint32_t(v));
  if (publish_moved_.empty()) {
    *unchanged = true;
    return nullptr;
  }
  if (publish_moved_.size() > few) return next_version(id, r, nullptr, p, count);
  publish_at_.clear();
  for (uint32_t v : publish_moved_) publish_at_.push_back(p[v]);
  return next_version(id, r, publish_moved_.data(), publish_at_.data(), publish_moved_.size());
}

void SceneModel::install_version(uint64_t id, const PartRef& r, std::shared_ptr<const core::Surface> s) {
  SceneItem& it = items_[r.item];
  core::SurfaceVersions& versions = *versions_[id];
  const std::shared_ptr<const core::Surface> input = it.surfaces[r.part];
  const uint64_t from = it.surface_meta[r.part].version;
  it.surface_meta[r.part].version = new_version();
  versions.name_last(from, it.surface_meta[r.part].version);
  if (open_) {
    // What this move changed, for the step's diff at commit (no compare of the surface).
    Tracked& t = tracked_[id];
    if (!t.first_input) t.first_input = input;
    else if (t.last_output != input) t.broken = true;
    t.last_output = s;
    std::vector<uint32_t> changed;
    if (!t.broken && versions.changed_between(from, it.surface_meta[r.part].version, &changed) &&
        t.changed.size() + changed.size() <= 4 * s->positions.size()) {
      t.changed.insert(t.changed.end(), changed.begin(), changed.end());
    } else {
      t.broken = true;  // the commit compares the whole surface instead
      std::vector<uint32_t>().swap(t.changed);
    }
  }
  it.surfaces[r.part] = std::move(s);
  it.edited = true;
  ++it.geometry_version;
  changed();
}

core::SurfaceVersions::Counts SceneModel::surface_version_counts(uint64_t id) const {
  const auto it = versions_.find(id);
  return it == versions_.end() ? core::SurfaceVersions::Counts{} : it->second->counts();
}

bool SceneModel::surface_changed_between(uint64_t id, uint64_t from, uint64_t to, std::vector<uint32_t>* out) const {
  const auto it = versions_.find(id);
  return it != versions_.end() && it->second->changed_between(from, to, out);
}

namespace {

// s's shadow index: old's refitted to s's positions (the same triangles), along the moved
// vertices' leaves when they are few, or a fresh build when old has none to refit.
void refit_index_from(const std::shared_ptr<const core::Surface>& old, const std::shared_ptr<const core::Surface>& s,
                      const std::vector<uint32_t>& moved) {
  const auto from = core::surface_index_for(old);
  if (from && old->triangles.size() == s->triangles.size()) {
    auto idx = std::make_shared<core::SurfaceIndex>();
    idx->bvh = core::copy_bvh4(from->bvh);
    idx->neighbors = from->neighbors;
    bool refitted = false;
    if (moved.size() * 8 < s->positions.size()) {
      idx->links = from->links ? from->links : core::bvh_links(from->bvh);
      idx->vertex_triangles = from->vertex_triangles ? from->vertex_triangles : core::vertex_triangle_lists(*s);
      refitted = core::refit_surface_index_partial(*idx, *s, *idx->links, *idx->vertex_triangles, moved.data(),
                                                   moved.size());
    }
    if (!refitted) refitted = core::refit_surface_index(*idx, *s);
    if (refitted) core::adopt_surface_index(s, std::move(idx));
  }
  core::surface_index_for(s);
}

void refit_index_from(const std::shared_ptr<const core::Curve>& old, const std::shared_ptr<const core::Curve>& c) {
  const auto from = core::curve_index_for(old);
  if (from && old->positions.size() == c->positions.size()) {
    auto idx = std::make_shared<core::CurveIndex>();
    idx->bvh = core::copy_bvh4(from->bvh);
    idx->segment_count = from->segment_count;
    if (core::refit_curve_index(*idx, *c)) core::adopt_curve_index(c, std::move(idx));
  }
  core::curve_index_for(c);
}

}  // namespace

std::vector<SceneModel::ItemState> SceneModel::capture() const {
  std::vector<ItemState> out;
  out.reserve(items_.size());
  for (const SceneItem& it : items_) out.push_back({it.surfaces, it.curves, it.surface_meta, it.curve_meta, it.edited});
  return out;
}

void SceneModel::restore(const std::vector<ItemState>& state, const std::vector<PartDiff>& diffs, bool before) {
  // What the scene shows now, by part id: a null part in the state stands for it.
  std::unordered_map<uint64_t, std::shared_ptr<const core::Surface>> now_s;
  std::unordered_map<uint64_t, std::shared_ptr<const core::Curve>> now_c;
  std::unordered_map<uint64_t, PartMeta> now_meta;
  for (const SceneItem& it : items_) {
    for (size_t k = 0; k < it.surfaces.size(); ++k) now_s[it.surface_meta[k].id] = it.surfaces[k];
    for (size_t k = 0; k < it.curves.size(); ++k) now_c[it.curve_meta[k].id] = it.curves[k];
    for (const PartMeta& m : it.surface_meta) now_meta[m.id] = m;
    for (const PartMeta& m : it.curve_meta) now_meta[m.id] = m;
  }
  // The diffed parts, rebuilt from what the scene shows (the step's other side), each with
  // its new version: a surface's few vertices in a recycled version (core::SurfaceVersions,
  // so the renderer too sends only them), else in a copy with its index refitted.
  std::unordered_map<uint64_t, uint64_t> rebuilt;
  for (const PartDiff& d : diffs) {
    if (d.surface) {
      const auto f = now_s.find(d.id);
      if (f == now_s.end()) continue;
      const std::vector<uint32_t> idx = diff_vertices(d);
      const size_t nv = f->second->positions.size(), n = idx.size();
      const std::vector<glm::dvec4>& values = before ? d.before : d.after;
      std::shared_ptr<const core::Surface> s;
      if (n * 8 < nv && values.size() == n * d.arrays) {
        auto& versions = versions_[d.id];
        if (!versions) versions = std::make_unique<core::SurfaceVersions>();
        const bool tangents = f->second->tangent_u.size() == nv && f->second->tangent_v.size() == nv;
        if (d.arrays == 3) s = versions->next_exact(f->second, idx.data(), values.data(), values.data() + n,
                                                     values.data() + 2 * n, n);
        else if (!tangents) s = versions->next(f->second, idx.data(), values.data(), n);  // no tangents to estimate
        if (s) versions->name_last(now_meta[d.id].version, rebuilt[d.id] = new_version());
      }
      if (!s) {
        s = apply_diff(*f->second, d, before);
        if (!s) continue;
        refit_index_from(f->second, s, idx);
        rebuilt[d.id] = new_version();
      }
      f->second = std::move(s);
    } else {
      const auto f = now_c.find(d.id);
      if (f == now_c.end()) continue;
      std::shared_ptr<const core::Curve> c = apply_diff(*f->second, d, before);
      if (!c) continue;
      refit_index_from(f->second, c);
      f->second = std::move(c);
      rebuilt[d.id] = new_version();
    }
  }
  // Items only grow while a history lasts (anything else clears it), and those past the
  // state's end were added by modes: they have no object to lose.
  while (items_.size() > state.size() && !items_.back().object) items_.pop_back();
  while (items_.size() < state.size()) items_.emplace_back();
  // A part's geometry and meta as the state says: a whole part that differs from what the
  // scene shows gets a new version, so every consumer keyed by versions sees the change
  // (undo is a change too); a rebuilt part likewise; a part the step left alone keeps its.
  auto resolve = [&](const auto& parts, const std::vector<PartMeta>& metas, const auto& now, auto* out,
                     std::vector<PartMeta>* out_meta) {
    for (size_t k = 0; k < parts.size(); ++k) {
      PartMeta m = metas[k];
      auto p = parts[k];
      const auto f = now.find(m.id);
      if (!p) {
        if (f == now.end()) continue;  // not in the scene: nothing to take it from
        p = f->second;
        m = now_meta[m.id];
        if (const auto r = rebuilt.find(m.id); r != rebuilt.end()) m.version = r->second;
      } else if (f == now.end() || f->second != p) {
        m.version = new_version();
      }
      out->push_back(std::move(p));
      out_meta->push_back(m);
    }
  };
  for (size_t i = 0; i < state.size() && i < items_.size(); ++i) {
    SceneItem& it = items_[i];
    const ItemState& st = state[i];
    ItemState then;
    resolve(st.surfaces, st.surface_meta, now_s, &then.surfaces, &then.surface_meta);
    resolve(st.curves, st.curve_meta, now_c, &then.curves, &then.curve_meta);
    if (it.surfaces == then.surfaces && it.curves == then.curves && it.edited == st.edited) continue;
    it.surface_meta = std::move(then.surface_meta);
    it.curve_meta = std::move(then.curve_meta);
    it.surfaces = std::move(then.surfaces);
    it.curves = std::move(then.curves);
    it.edited = st.edited;
    ++it.geometry_version;
  }
  geometry_dirty_ = true;
}

void SceneModel::compact(Step& step) {
  struct Where {
    size_t item, part;
  };
  std::unordered_map<uint64_t, Where> was_s, was_c;
  for (size_t i = 0; i < step.before.size(); ++i) {
    for (size_t k = 0; k < step.before[i].surface_meta.size(); ++k) was_s[step.before[i].surface_meta[k].id] = {i, k};
    for (size_t k = 0; k < step.before[i].curve_meta.size(); ++k) was_c[step.before[i].curve_meta[k].id] = {i, k};
  }
  for (size_t i = 0; i < step.after.size(); ++i) {
    ItemState& after = step.after[i];
    for (size_t k = 0; k < after.surfaces.size(); ++k) {
      const PartMeta& am = after.surface_meta[k];
      const auto w = was_s.find(am.id);
      if (w == was_s.end() || w->second.item != i) continue;  // added here, or not comparable: whole
      auto& bp = step.before[i].surfaces[w->second.part];
      auto& ap = after.surfaces[k];
      if (bp && bp == ap) {
        bp.reset(), ap.reset();  // unchanged: the scene has it
        continue;
      }
      if (!bp || !ap || step.before[i].surface_meta[w->second.part].topology != am.topology) continue;
      // The drags' own record of what they changed, when it covers the whole step.
      const std::vector<uint32_t>* candidates = nullptr;
      if (auto t = tracked_.find(am.id);
          t != tracked_.end() && !t->second.broken && t->second.first_input == bp && t->second.last_output == ap) {
        std::vector<uint32_t>& c = t->second.changed;
        std::sort(c.begin(), c.end());
        c.erase(std::unique(c.begin(), c.end()), c.end());
        candidates = &c;
      }
      std::optional<PartDiff> d = diff_surfaces(*bp, *ap, candidates);
      if (!d) continue;
      d->id = am.id;
      step.diffs.push_back(std::move(*d));
      bp.reset(), ap.reset();
    }
    for (size_t k = 0; k < after.curves.size(); ++k) {
      const PartMeta& am = after.curve_meta[k];
      const auto w = was_c.find(am.id);
      if (w == was_c.end() || w->second.item != i) continue;
      auto& bp = step.before[i].curves[w->second.part];
      auto& ap = after.curves[k];
      if (bp && bp == ap) {
        bp.reset(), ap.reset();
        continue;
      }
      if (!bp || !ap || step.before[i].curve_meta[w->second.part].topology != am.topology) continue;
      // A knot's few thousand points stay whole: the very curve comes back on undo, and
      // with it every fact derived from it (analyses are keyed by the geometry itself).
      if (geometry_bytes(*bp) + geometry_bytes(*ap) <= kWholeCurveBytes) continue;
      std::optional<PartDiff> d = diff_curves(*bp, *ap);
      if (!d) continue;
      d->id = am.id;
      step.diffs.push_back(std::move(*d));
      bp.reset(), ap.reset();
    }
  }
  tracked_.clear();
  size_t bytes = sizeof(Step) + step.label.size();
  for (const auto* side : {&step.before, &step.after})
    for (const ItemState& st : *side) {
      bytes += sizeof(ItemState) + (st.surface_meta.size() + st.curve_meta.size()) * sizeof(PartMeta) +
               (st.surfaces.size() + st.curves.size()) * sizeof(std::shared_ptr<const void>);
      for (const auto& p : st.surfaces)
        if (p) bytes += geometry_bytes(*p);
      for (const auto& p : st.curves)
        if (p) bytes += geometry_bytes(*p);
    }
  for (const PartDiff& d : step.diffs) bytes += d.bytes();
  step.bytes = bytes;
}

void SceneModel::push_undo(Step&& step) {
  for (const Step& r : redo_) history_bytes_ -= r.bytes;
  redo_.clear();
  history_bytes_ += step.bytes;
  undo_.push_back(std::move(step));
  while (history_bytes_ > history_cap_ && undo_.size() > 1) {
    history_bytes_ -= undo_.front().bytes;
    undo_.pop_front();
    if (!cap_said_ && log_) {
      cap_said_ = true;
      const std::string cap = history_cap_ >= (size_t(1) << 20) ? std::to_string(history_cap_ >> 20) + " MiB"
                                                                 : std::to_string(history_cap_) + " bytes";
      log_("the undo history reached its cap of " + cap + ": its oldest steps are dropped from now on");
    }
  }
}

bool SceneModel::begin_edit(const std::string& label) {
  if (open_) return false;
  open_ = Step{label, capture(), {}, {}, 0};
  tracked_.clear();
  return true;
}

bool SceneModel::commit_edit() {
  if (!open_) return false;
  Step step = std::move(*open_);
  open_.reset();
  step.after = capture();
  bool same = step.before.size() == step.after.size();
  for (size_t i = 0; same && i < step.before.size(); ++i)
    same = step.before[i].surfaces == step.after[i].surfaces && step.before[i].curves == step.after[i].curves &&
           step.before[i].edited == step.after[i].edited;
  if (!same) {
    compact(step);
    push_undo(std::move(step));
  }
  tracked_.clear();
  if (geometry_dirty_) publish();
  return true;
}

bool SceneModel::cancel_edit() {
  if (!open_) return false;
  Step step = std::move(*open_);
  open_.reset();
  tracked_.clear();
  restore(step.before, {}, true);  // an open step's capture is whole
  publish();
  return true;
}

bool SceneModel::undo() {
  if (open_ || undo_.empty()) return false;
  Step step = std::move(undo_.back());
  undo_.pop_back();
  restore(step.before, step.diffs, true);
  redo_.push_back(std::move(step));
  publish();
  return true;
}

bool SceneModel::redo() {
  if (open_ || redo_.empty()) return false;
  Step step = std::move(redo_.back());
  redo_.pop_back();
  restore(step.after, step.diffs, false);
  undo_.push_back(std::move(step));
  publish();
  return true;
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
  if (!event || event->struct_size < SB_EVENT_SIZE_1_0) return;
  try {
    uint64_t item = 0;
    const core::ShadowFrame* f = scene_.frames().pinned() ? scene_.frames().pinned() : scene_.frames().latest();
    if (f && event->a >= 0 && size_t(event->a) < f->items().size() &&
        (event->type == SB_EVENT_CONTACT || event->type == SB_EVENT_RELEASE || event->type == SB_EVENT_COLLISION))
      item = f->items()[size_t(event->a)].id;
    SbEvent e{};
    std::memcpy(static_cast<void*>(&e), event, std::min<size_t>(event->struct_size, sizeof e));
    e.struct_size = sizeof e;
    events_.emplace_back(e, item);
  } catch (...) {
  }
}

std::vector<SbEvent> SceneService::take_events() {
  std::vector<SbEvent> out;
  for (const auto& [e, item] : take_item_events()) out.push_back(e);
  return out;
}

std::vector<std::pair<SbEvent, uint64_t>> SceneService::take_item_events() {
  std::vector<std::pair<SbEvent, uint64_t>> out;
  out.swap(events_);
  return out;
}

}  // namespace sb::app
