#include "scene_parts.h"

#include <cmath>
#include <filesystem>

#include <core/export/export.h>
#include <core/geometry_ops.h>
#include <oogl_reader.h>

namespace sb::app {
namespace fs = std::filesystem;

bool load_saved_part(const SavedPart& part, std::shared_ptr<const core::Surface>* surface,
                     std::shared_ptr<const core::Curve>* curve, std::string* error) {
  const std::string at = part.source.empty() ? std::string() : part.source + ": ";
  if (!part.surface) {
    // The points were checked when the scene was read (count, dim, finite).
    core::Curve c;
    c.name = part.name;
    c.source_dim = part.dim;
    c.closed = part.closed;
    const size_t n = part.points.size() / 4;  // x, y, z, w each (w = 0 for 3-number points)
    c.positions.resize(n);
    for (size_t i = 0; i < n; ++i)
      for (int k = 0; k < 4; ++k) c.positions[i][k] = part.points[i * 4 + k];
    core::compute_arc_length(c);
    *curve = std::make_shared<const core::Curve>(std::move(c));
    return true;
  }
  oogl::Parts parts;
  std::string why;
  if (!oogl::read_file(part.path, &parts, &why)) return *error = at + why, false;
  if (parts.surfaces.size() != 1 || !parts.curves.empty())
    return *error = at + part.path + ": expected one surface, found " + std::to_string(parts.surfaces.size()) +
                    " surfaces and " + std::to_string(parts.curves.size()) + " curves",
           false;
  const oogl::Surface& o = parts.surfaces[0];
  if (o.dim != 3 && o.dim != 4) return *error = at + part.path + ": vertices of " + std::to_string(o.dim) + " coordinates", false;
  core::Surface s;
  s.name = part.name;
  s.source_dim = part.dim == 3 || part.dim == 4 ? part.dim : o.dim;
  const size_t nv = o.vertex_count();
  s.positions.resize(nv);
  for (size_t i = 0; i < nv; ++i)
    for (uint32_t k = 0; k < o.dim; ++k) {
      const double v = o.positions[i * o.dim + k];
      if (!std::isfinite(v)) return *error = at + part.path + ": vertex " + std::to_string(i) + " is not finite", false;
      s.positions[i][int(k)] = v;
    }
  s.triangles.resize(o.triangles.size() / 3);
  for (size_t t = 0; t < s.triangles.size(); ++t)
    s.triangles[t] = glm::u32vec3(o.triangles[3 * t], o.triangles[3 * t + 1], o.triangles[3 * t + 2]);
  if (s.triangles.empty()) return *error = at + part.path + ": no triangles", false;
  s.grid_u = part.grid_u, s.grid_v = part.grid_v;
  if (uint64_t(s.grid_u) * s.grid_v != nv) s.grid_u = s.grid_v = 0;
  s.wrap_u = part.wrap_u, s.wrap_v = part.wrap_v;
  s.closed = part.closed, s.orientable = part.orientable, s.embedded = part.embedded;
  s.euler_characteristic = part.euler_characteristic;
  core::estimate_tangents(s);
  *surface = std::make_shared<const core::Surface>(std::move(s));
  return true;
}

SavedPart saved_curve(const core::Curve& c, uint64_t id) {
  SavedPart p;
  p.surface = false;
  p.id = id;
  p.name = c.name;
  p.dim = c.source_dim == 3 ? 3 : 4;
  p.closed = c.closed;
  p.points.reserve(c.positions.size() * 4);
  for (const glm::dvec4& q : c.positions)
    for (int k = 0; k < 4; ++k) p.points.push_back(q[k]);
  return p;
}

bool save_surface_part(const core::Surface& s, uint64_t id, const std::string& scene_path, SavedPart* out,
                       std::string* error) {
  const fs::path scene(scene_path);
  const std::string file = scene.stem().string() + "." + std::to_string(id) + ".4off";
  const fs::path path = scene.parent_path() / file;
  // The writer drops w of a 3D surface whose w are all 0; a -0.0 among them would come back
  // as +0.0, so such a surface is written with its w.
  const core::Surface* src = &s;
  core::Surface with_w;
  bool negative_zero = false;
  for (const glm::dvec4& q : s.positions) negative_zero = negative_zero || (q.w == 0.0 && std::signbit(q.w));
  if (s.source_dim == 3 && negative_zero) {
    with_w = s;
    with_w.source_dim = 4;
    src = &with_w;
  }
  std::string why;
  if (!core::write_4off(*src, path.string(), &why)) return *error = path.string() + ": " + why, false;
  SavedPart p;
  p.surface = true;
  p.id = id;
  p.name = s.name;
  p.dim = s.source_dim;
  p.file = file;
  p.path = path.string();
  p.closed = s.closed, p.orientable = s.orientable, p.embedded = s.embedded;
  p.euler_characteristic = s.euler_characteristic;
  p.grid_u = s.grid_u, p.grid_v = s.grid_v, p.wrap_u = s.wrap_u, p.wrap_v = s.wrap_v;
  *out = std::move(p);
  return true;
}

bool scene_items_spec(const SceneModel& scene, const std::string& scene_path, std::vector<SceneItemSpec>* out,
                      std::string* error) {
  out->clear();
  for (const SceneItem& it : scene.items()) {
    SceneItemSpec spec;
    spec.material = it.material;
    if (it.object) {
      spec.object = it.object->id();
      sb::IParameters* params = it.object->get() ? it.object->get()->parameters() : nullptr;
      for (const loader::ParamValue& v : loader::read_params(params))
        spec.params.emplace_back(v.id, loader::format_param(v, params));
    } else if (!it.missing_object.empty()) {
      spec.object = it.missing_object;  // written back as it was read, for when the plugin returns
      spec.params = it.missing_params;
    }
    if (it.edited || !it.object) {
      spec.has_parts = true;
      spec.edited = it.edited && !spec.object.empty();
      for (size_t k = 0; k < it.surfaces.size(); ++k) {
        SavedPart part;
        if (!save_surface_part(*it.surfaces[k], it.surface_meta[k].id, scene_path, &part, error)) return false;
        spec.parts.push_back(std::move(part));
      }
      for (size_t k = 0; k < it.curves.size(); ++k) spec.parts.push_back(saved_curve(*it.curves[k], it.curve_meta[k].id));
    } else {
      for (const PartMeta& m : it.surface_meta) spec.ids.push_back(m.id);
      for (const PartMeta& m : it.curve_meta) spec.ids.push_back(m.id);
    }
    out->push_back(std::move(spec));
  }
  return true;
}

}  // namespace sb::app
