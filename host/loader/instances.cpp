#include "instances.h"

#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>

#include <core/padded_struct.h>
#include <core/thread_role.h>

namespace sb::loader {

namespace {

// The methods of each kind's interface, in declaration order: the vtable's slots.
const std::vector<const char*>& interface_methods(uint32_t kind) {
  static const std::vector<const char*> object{"destroy", "query_interface", "parameters", "build"};
  static const std::vector<const char*> mode{"destroy", "query_interface", "parameters", "activate",
                                             "deactivate", "tick", "frame"};
  static const std::vector<const char*> device{"destroy", "query_interface", "parameters", "capabilities",
                                               "open", "close", "set_output_enabled", "read_state",
                                               "write_force", "start_servo", "stop_servo"};
  static const std::vector<const char*> sonifier{"destroy", "query_interface", "parameters", "activate",
                                                 "deactivate", "on_event", "update"};
  switch (kind) {
    case SB_KIND_OBJECT: return object;
    case SB_KIND_MODE: return mode;
    case SB_KIND_DEVICE: return device;
    default: return sonifier;
  }
}

// Copies n bytes at p of this process, false where they are not mapped (the kernel checks;
// a plain read would be a SIGSEGV). True without copying where the kernel will not say.
bool read_own_memory(const void* p, void* out, size_t n, bool* known) {
  iovec local{out, n}, remote{const_cast<void*>(p), n};
  const ssize_t got = process_vm_readv(::getpid(), &local, 1, &remote, 1, 0);
  *known = got >= 0 || errno == EFAULT;
  return got == ssize_t(n);
}

// "" when iface looks like an instance of the kind's interface (C++ pure virtual, Itanium
// layout: its first word points at a table of one code address per method, in the
// plugin's image), else what is wrong. A pointer from create that is none would crash
// the host at its first call.
std::string instance_problem(void* iface, uint32_t kind) {
  const void* vtable = nullptr;
  bool known = true;
  if (!read_own_memory(iface, &vtable, sizeof vtable, &known)) {
    if (!known) return "";  // the kernel will not tell: nothing checked
    return "create returned a pointer that is no instance (its memory cannot be read)";
  }
  const std::vector<const char*>& methods = interface_methods(kind);
  if (bytes_in_loaded_image(vtable, false) < methods.size() * sizeof(void*))
    return "create returned an instance whose method table is not in a loaded library";
  const void* const* slots = static_cast<const void* const*>(vtable);
  for (size_t i = 0; i < methods.size(); ++i)
    if (bytes_in_loaded_image(slots[i], true) == 0)
      return std::string("create returned an instance whose ") + methods[i] + " is not code";
  return "";
}

}  // namespace

void* PluginHost::create_raw(std::string_view id, uint32_t kind, std::unique_ptr<HostContext>* ctx,
                             const PluginRecord** rec_out, std::string* error) {
  SB_ASSERT_NOT_HAPTIC();
  const PluginRecord* rec = registry_.find(id);
  if (!rec) {
    *error = "no loaded plugin with id '" + std::string(id) + "' (see --list-plugins)";
    return nullptr;
  }
  if (rec->kind != kind) {
    *error = "plugin '" + rec->id + "' is of kind " + kind_name(rec->kind) + ", not " + kind_name(kind);
    return nullptr;
  }
  *ctx = std::make_unique<HostContext>(rec->id, log_, services_, assets_);
  void* iface = nullptr;
  try {
    iface = rec->descriptor->create(ctx->get());
  } catch (...) {
    // A C entry point should not throw; if one does, the plugin is not trusted again.
    registry_.disable_library(rec->path, rec->path + ": create threw; plugin disabled");
    *error = rec->path + ": create threw";
    return nullptr;
  }
  if (!iface) {
    *error = rec->path + ": create failed" +
             ((*ctx)->last_error().empty() ? std::string() : ": " + (*ctx)->last_error());
    return nullptr;
  }
  if (std::string why = instance_problem(iface, kind); !why.empty()) {
    // Not destroyed: its destroy is one of the calls that cannot be trusted.
    registry_.disable_library(rec->path, rec->path + ": " + why + "; plugin disabled");
    *error = rec->path + ": " + why + "; plugin disabled";
    return nullptr;
  }
  *rec_out = rec;
  return iface;
}

template <class I>
std::unique_ptr<PluginInstance<I>> PluginHost::create(std::string_view id, uint32_t kind, std::string* error) {
  std::unique_ptr<HostContext> ctx;
  const PluginRecord* rec = nullptr;
  void* raw = create_raw(id, kind, &ctx, &rec, error);
  if (!raw) return nullptr;
  return std::make_unique<PluginInstance<I>>(*rec, std::move(ctx), static_cast<I*>(raw), registry_);
}

std::unique_ptr<ObjectInstance> PluginHost::create_object(std::string_view id, std::string* error) {
  return create<sb::IObject>(id, SB_KIND_OBJECT, error);
}
std::unique_ptr<ModeInstance> PluginHost::create_mode(std::string_view id, std::string* error) {
  return create<sb::IMode>(id, SB_KIND_MODE, error);
}
std::unique_ptr<DeviceInstance> PluginHost::create_device(std::string_view id, std::string* error) {
  return create<sb::IDevice>(id, SB_KIND_DEVICE, error);
}
std::unique_ptr<SonifierInstance> PluginHost::create_sonifier(std::string_view id, std::string* error) {
  return create<sb::ISonifier>(id, SB_KIND_SONIFIER, error);
}

// [SECTION] geometry

namespace {

glm::dvec4 read_point(const double* p, uint32_t dim) {
  return {p[0], p[1], p[2], dim == 4 ? p[3] : 0.0};
}

bool finite4(const glm::dvec4& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) && std::isfinite(p.w);
}

// Reads a struct a plugin passed: it must be at least as large as ABI 1.0 made it
// (min_size, a SB_*_SIZE_1_0 constant, never this host's sizeof); a newer plugin's larger
// struct is cut to what this host knows, and the fields an older plugin's struct lacks
// are zero.
template <class T>
bool read_sized(const T* in, size_t min_size, T* out) {
  if (!in || in->struct_size < min_size) return false;
  *out = T{};
  std::memcpy(static_cast<void*>(out), in, std::min<size_t>(in->struct_size, sizeof(T)));
  return true;
}

// Copies and checks what an object emits; the first problem found is kept.
class GeometrySink final : public sb::IGeometrySink {
 public:
  explicit GeometrySink(core::Geometry* out) : out_(out) {}
  const std::string& error() const { return error_; }

  int32_t add_surface(const SbSurface* in) noexcept override {
    try {
      SbSurface copy;
      if (!read_sized(in, SB_SURFACE_SIZE_1_0, &copy)) return fail("add_surface: null or short SbSurface");
      const SbSurface* s = &copy;
      if (s->dim != 3 && s->dim != 4) return fail("add_surface: dim must be 3 or 4, got " + std::to_string(s->dim));
      if (!s->positions || !s->triangles) return fail("add_surface: null positions or triangles");
      // Counts first: the arrays are read that far, so a lie would read past them.
      if (s->vertex_count > MAX_SURFACE_VERTICES)
        return fail("add_surface: " + std::to_string(s->vertex_count) + " vertices, more than " +
                    std::to_string(MAX_SURFACE_VERTICES));
      if (s->triangle_count > MAX_SURFACE_TRIANGLES)
        return fail("add_surface: " + std::to_string(s->triangle_count) + " triangles, more than " +
                    std::to_string(MAX_SURFACE_TRIANGLES));
      // A grid claim the analysis and the exports would trust must be true.
      if ((s->grid_u || s->grid_v) && uint64_t(s->grid_u) * s->grid_v != s->vertex_count)
        return fail("add_surface: a " + std::to_string(s->grid_u) + " x " + std::to_string(s->grid_v) +
                    " grid is not its " + std::to_string(s->vertex_count) + " vertices");
      core::Surface surf;
      surf.name = s->name ? s->name : "surface " + std::to_string(out_->surfaces.size() + 1);
      surf.source_dim = s->dim;
      surf.positions.reserve(s->vertex_count);
      for (uint32_t i = 0; i < s->vertex_count; ++i) {
        glm::dvec4 p = read_point(s->positions + size_t(i) * s->dim, s->dim);
        if (!finite4(p)) return fail("add_surface: vertex " + std::to_string(i) + " is not finite");
        surf.positions.push_back(p);
      }
      if (s->uv) {
        surf.uv.resize(s->vertex_count);
        for (uint32_t i = 0; i < s->vertex_count; ++i) {
          surf.uv[i] = {s->uv[2 * i], s->uv[2 * i + 1]};
          if (!std::isfinite(surf.uv[i].x) || !std::isfinite(surf.uv[i].y))
            return fail("add_surface: uv of vertex " + std::to_string(i) + " is not finite");
        }
      }
      if (s->tangent_u && s->tangent_v) {
        surf.tangent_u.resize(s->vertex_count);
        surf.tangent_v.resize(s->vertex_count);
        for (uint32_t i = 0; i < s->vertex_count; ++i) {
          surf.tangent_u[i] = read_point(s->tangent_u + size_t(i) * s->dim, s->dim);
          surf.tangent_v[i] = read_point(s->tangent_v + size_t(i) * s->dim, s->dim);
          if (!finite4(surf.tangent_u[i]) || !finite4(surf.tangent_v[i]))
            return fail("add_surface: tangent of vertex " + std::to_string(i) + " is not finite");
        }
      }
      surf.triangles.reserve(s->triangle_count);
      for (uint32_t f = 0; f < s->triangle_count; ++f) {
        const uint32_t* t = s->triangles + size_t(f) * 3;
        if (t[0] >= s->vertex_count || t[1] >= s->vertex_count || t[2] >= s->vertex_count)
          return fail("add_surface: triangle " + std::to_string(f) + " names a vertex past " +
                      std::to_string(s->vertex_count));
        // A triangle through one vertex twice has no face: no normal, no orientation, and
        // the intersection analysis would meet it as a sliver along its one edge.
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2])
          return fail("add_surface: triangle " + std::to_string(f) + " repeats a vertex (" + std::to_string(t[0]) +
                      ", " + std::to_string(t[1]) + ", " + std::to_string(t[2]) + ")");
        surf.triangles.push_back({t[0], t[1], t[2]});
      }
      surf.grid_u = s->grid_u;
      surf.grid_v = s->grid_v;
      surf.wrap_u = s->flags & SB_SURFACE_WRAP_U;
      surf.wrap_v = s->flags & SB_SURFACE_WRAP_V;
      surf.closed = s->flags & SB_SURFACE_CLOSED;
      surf.orientable = s->flags & SB_SURFACE_ORIENTABLE;
      surf.embedded = s->flags & SB_SURFACE_EMBEDDED;
      surf.euler_characteristic = s->euler_characteristic;
      out_->surfaces.push_back(std::move(surf));
      return SB_OK;
    } catch (const std::exception& e) {
      return fail(std::string("add_surface: ") + e.what());
    }
  }

  int32_t add_curve(const SbCurve* in) noexcept override {
    try {
      SbCurve copy;
      if (!read_sized(in, SB_CURVE_SIZE_1_0, &copy)) return fail("add_curve: null or short SbCurve");
      const SbCurve* c = &copy;
      if (c->dim != 3 && c->dim != 4) return fail("add_curve: dim must be 3 or 4, got " + std::to_string(c->dim));
      if (!c->positions || c->point_count < 2) return fail("add_curve: needs at least 2 points");
      if (c->point_count > MAX_CURVE_POINTS)
        return fail("add_curve: " + std::to_string(c->point_count) + " points, more than " +
                    std::to_string(MAX_CURVE_POINTS));
      core::Curve curve;
      curve.name = c->name ? c->name : "curve " + std::to_string(out_->curves.size() + 1);
      curve.source_dim = c->dim;
      curve.closed = c->closed != 0;
      for (uint32_t i = 0; i < c->point_count; ++i) {
        glm::dvec4 p = read_point(c->positions + size_t(i) * c->dim, c->dim);
        if (!finite4(p)) return fail("add_curve: point " + std::to_string(i) + " is not finite");
        curve.positions.push_back(p);
      }
      if (c->arc_length) {
        // Cumulative from point 0: finite, starting at 0, never decreasing.
        for (uint32_t i = 0; i < c->point_count; ++i) {
          const double s = c->arc_length[i];
          if (!std::isfinite(s) || (i == 0 ? s != 0.0 : s < c->arc_length[i - 1]))
            return fail("add_curve: arc_length at point " + std::to_string(i) + " is not a cumulative length");
        }
        curve.arc_length.assign(c->arc_length, c->arc_length + c->point_count);
      }
      out_->curves.push_back(std::move(curve));
      return SB_OK;
    } catch (const std::exception& e) {
      return fail(std::string("add_curve: ") + e.what());
    }
  }

 private:
  int32_t fail(std::string why) {
    if (error_.empty()) error_ = std::move(why);
    return SB_ERR_INVALID_ARGUMENT;
  }
  core::Geometry* out_;
  std::string error_;
};

}  // namespace

bool copy_surface(const SbSurface* in, core::Surface* out, std::string* error) {
  core::Geometry g;
  GeometrySink sink(&g);
  if (sink.add_surface(in) != SB_OK) return *error = sink.error(), false;
  *out = std::move(g.surfaces.front());
  return true;
}

bool copy_curve(const SbCurve* in, core::Curve* out, std::string* error) {
  core::Geometry g;
  GeometrySink sink(&g);
  if (sink.add_curve(in) != SB_OK) return *error = sink.error(), false;
  *out = std::move(g.curves.front());
  return true;
}

bool build_geometry(ObjectInstance& object, core::Geometry* out, std::string* error) {
  SB_ASSERT_NOT_HAPTIC();
  sb::IObject* obj = object.get();
  if (!obj) {
    *error = object.disabled_reason();
    return false;
  }
  core::Geometry geometry;
  GeometrySink sink(&geometry);
  object.context().clear_last_error();
  int32_t status = obj->build(&sink);
  if (!object.check("build", status)) {
    // The reason: what the sink refused, else what the plugin logged as an error (e.g. the
    // file, line and reason of a bad OOGL file), so --info and --export say it too.
    const std::string& logged = object.context().last_error();
    const std::string why = !sink.error().empty() ? sink.error() : logged;
    *error = object.path() + ": build failed" + (why.empty() ? "" : ": " + why) +
             (object.disabled() ? " (" + object.disabled_reason() + ")" : "");
    return false;
  }
  if (!sink.error().empty()) {
    *error = object.path() + ": " + sink.error();
    return false;
  }
  if (geometry.surfaces.empty() && geometry.curves.empty()) {
    *error = object.path() + ": build produced no geometry";
    return false;
  }
  *out = std::move(geometry);
  return true;
}

// [SECTION] parameters

uint32_t param_count(sb::IParameters* params) {
  return params ? std::min(params->count(), MAX_PLUGIN_PARAMETERS) : 0u;
}

int32_t read_param_info(sb::IParameters* params, uint32_t i, SbParamInfo* out) {
  return core::fill_padded(out, [&](SbParamInfo* info) { return params->info(i, info); });
}

std::vector<ParamValue> read_params(sb::IParameters* params) {
  std::vector<ParamValue> out;
  const uint32_t n = param_count(params);
  for (uint32_t i = 0; i < n; ++i) {
    SbParamInfo info{};
    info.struct_size = sizeof info;
    if (read_param_info(params, i, &info) != SB_OK || !info.id) continue;
    ParamValue v;
    v.id = info.id;
    v.type = info.type;
    if (info.type == SB_PARAM_STRING) {
      uint32_t needed = 0;
      params->get_string(i, nullptr, 0, &needed);
      // The size as told, within limits (UINT32_MAX + 1 would be an empty buffer), and a
      // NUL of the host's own at the end whatever the plugin wrote.
      std::vector<char> buf(size_t(std::min(needed, MAX_PARAM_STRING_BYTES)) + 1, '\0');
      params->get_string(i, buf.data(), uint32_t(buf.size()), &needed);
      buf.back() = '\0';
      v.text = buf.data();
    } else {
      params->get(i, &v.number);
    }
    out.push_back(std::move(v));
  }
  return out;
}

namespace {

int find_param(sb::IParameters* params, std::string_view key, SbParamInfo* info) {
  const uint32_t n = param_count(params);
  for (uint32_t i = 0; i < n; ++i) {
    *info = SbParamInfo{};
    info->struct_size = sizeof(SbParamInfo);
    if (read_param_info(params, i, info) == SB_OK && info->id && key == info->id) return int(i);
  }
  return -1;
}

std::vector<std::string> split_choices(const char* choices) {
  std::vector<std::string> out;
  if (!choices) return out;
  std::string cur;
  for (const char* c = choices; *c; ++c) {
    if (*c == '|') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += *c;
    }
  }
  out.push_back(cur);
  return out;
}

}  // namespace

bool set_param_text(sb::IParameters* params, std::string_view key, std::string_view text, std::string* error) {
  if (!params) {
    *error = "has no parameters, so '" + std::string(key) + "' cannot be set";
    return false;
  }
  SbParamInfo info{};
  int index = find_param(params, key, &info);
  if (index < 0) {
    std::string known;
    for (const ParamValue& v : read_params(params)) known += (known.empty() ? "" : ", ") + v.id;
    *error = "has no parameter '" + std::string(key) + "' (it has: " + (known.empty() ? "none" : known) + ")";
    return false;
  }
  if (info.flags & SB_PARAM_READONLY) {
    *error = "parameter '" + std::string(key) + "' is read-only";
    return false;
  }
  if (info.type == SB_PARAM_STRING) {
    std::string value(text);
    return params->set_string(uint32_t(index), value.c_str()) == SB_OK ||
           (*error = "refused the value for '" + std::string(key) + "'", false);
  }
  double number = 0;
  if (info.type == SB_PARAM_BOOL && (text == "true" || text == "on" || text == "yes")) {
    number = 1;
  } else if (info.type == SB_PARAM_BOOL && (text == "false" || text == "off" || text == "no")) {
    number = 0;
  } else if (info.type == SB_PARAM_CHOICE && !text.empty() && !(text[0] >= '0' && text[0] <= '9')) {
    std::vector<std::string> labels = split_choices(info.choices);
    auto it = std::find(labels.begin(), labels.end(), text);
    if (it == labels.end()) {
      *error = "'" + std::string(text) + "' is not one of " + (info.choices ? info.choices : "") + " for '" +
               std::string(key) + "'";
      return false;
    }
    number = double(it - labels.begin());
  } else {
    auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), number);
    if (ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(number)) {
      // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "x" + std::string(...).
      error->assign(1, '\'');
      error->append(text).append("' is not a number for '").append(key).append("'");
      return false;
    }
  }
  // An integer, a choice index or a bool takes whole numbers only: 3.5 would be rounded
  // by the plugin and the file would not mean what it says.
  if (info.type != SB_PARAM_DOUBLE && number != std::floor(number)) {
    *error = "value " + std::string(text) + " for '" + std::string(key) + "' is not a whole number (the parameter is " +
             (info.type == SB_PARAM_INT ? "an integer" : info.type == SB_PARAM_BOOL ? "a boolean" : "a choice index") + ")";
    return false;
  }
  if (number < info.min_value || number > info.max_value) {
    char range[96];
    std::snprintf(range, sizeof range, "[%g, %g]", info.min_value, info.max_value);
    *error = "value " + std::string(text) + " for '" + std::string(key) + "' is outside " + range;
    return false;
  }
  if (params->set(uint32_t(index), number) != SB_OK) {
    *error = "refused the value " + std::string(text) + " for '" + std::string(key) + "'";
    return false;
  }
  return true;
}

std::string format_param(const ParamValue& v, sb::IParameters* params) {
  if (v.type == SB_PARAM_STRING) return v.text;
  if (v.type == SB_PARAM_BOOL) return v.number != 0 ? "true" : "false";
  if (v.type == SB_PARAM_CHOICE && params) {
    SbParamInfo info{};
    if (find_param(params, v.id, &info) >= 0) {
      std::vector<std::string> labels = split_choices(info.choices);
      size_t i = size_t(v.number);
      if (i < labels.size()) return labels[i];
    }
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v.number);
  return buf;
}

}  // namespace sb::loader
