#include "render/render_options.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>

#include <nlohmann/json.hpp>

namespace sb::render {

namespace {

constexpr const char* kMapNames[] = {"ramp", "viridis", "grey", "coolwarm"};
constexpr int kMapCount = 4;

// Piecewise-linear maps through a few stops; depth_colour.glsl has the same stops.
struct Stops {
  int n;
  float c[5][3];
};
constexpr Stops kStops[kMapCount] = {
    {3, {{0.90f, 0.20f, 0.15f}, {0.25f, 0.80f, 0.30f}, {0.15f, 0.35f, 0.95f}}},  // far red .. near blue
    {5, {{0.267f, 0.005f, 0.329f}, {0.229f, 0.322f, 0.546f}, {0.128f, 0.567f, 0.551f},
         {0.369f, 0.789f, 0.383f}, {0.993f, 0.906f, 0.144f}}},
    {2, {{0.10f, 0.10f, 0.10f}, {0.95f, 0.95f, 0.95f}}},
    {3, {{0.71f, 0.02f, 0.15f}, {0.87f, 0.87f, 0.87f}, {0.23f, 0.30f, 0.75f}}},
};

bool parse_number(const std::string& s, double* out) {
  const char* b = s.data();
  const char* e = b + s.size();
  auto [p, ec] = std::from_chars(b, e, *out);
  return ec == std::errc() && p == e && std::isfinite(*out);
}

// Sets one parameter from text; false with a reason (no mode/key prefix).
bool set_param(const ParamRef& p, const std::string& value, std::string* why) {
  double d = 0;
  switch (p.kind) {
    case ParamRef::Bool:
      if (value == "1" || value == "true" || value == "on") *static_cast<bool*>(p.ptr) = true;
      else if (value == "0" || value == "false" || value == "off") *static_cast<bool*>(p.ptr) = false;
      else return *why = "'" + value + "' is not true/false", false;
      return true;
    case ParamRef::Map:
      for (int m = 0; m < kMapCount; ++m)
        if (value == kMapNames[m]) return *static_cast<int*>(p.ptr) = m, true;
      return *why = "'" + value + "' is not a colour map (ramp, viridis, grey, coolwarm)", false;
    case ParamRef::Float:
    case ParamRef::Int:
      if (!parse_number(value, &d)) return *why = "'" + value + "' is not a number", false;
      if (p.kind == ParamRef::Int && d != std::floor(d)) return *why = "'" + value + "' is not a whole number", false;
      if (d < p.lo || d > p.hi) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "%g is outside [%g, %g]", d, p.lo, p.hi);
        return *why = buf, false;
      }
      if (p.kind == ParamRef::Int) *static_cast<int*>(p.ptr) = int(d);
      else *static_cast<float*>(p.ptr) = float(d);
      return true;
  }
  return false;
}

std::string param_text(const ParamRef& p) {
  switch (p.kind) {
    case ParamRef::Bool: return *static_cast<const bool*>(p.ptr) ? "true" : "false";
    case ParamRef::Map: return colour_map_name(*static_cast<const int*>(p.ptr));
    case ParamRef::Int: return std::to_string(*static_cast<const int*>(p.ptr));
    case ParamRef::Float: {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%g", double(*static_cast<const float*>(p.ptr)));
      return buf;
    }
  }
  return "";
}

}  // namespace

std::vector<ModeRef> describe_modes(RenderOptions& o) {
  using P = ParamRef;
  return {
      {"depth_color", &o.depth_colour.on,
       {{P::Map, "map", &o.depth_colour.map, 0, 0, "ramp (far red, near blue), viridis, grey, coolwarm"},
        {P::Bool, "legend", &o.depth_colour.legend, 0, 1, "colour bar in the corner"},
        {P::Bool, "auto", &o.depth_colour.auto_range, 0, 1, "w range from the scene's 4D radius"},
        {P::Float, "w_min", &o.depth_colour.w_min, -1e6, 1e6, "far end of the map [su]"},
        {P::Float, "w_max", &o.depth_colour.w_max, -1e6, 1e6, "near end of the map [su]"}},
       "colour by 4D depth w (z for curves in R^3)"},
      {"screen_door", &o.screen_door.on,
       {{P::Float, "t", &o.screen_door.t, 0, 1, "cutout proportion: hole corners m + t (v - m)"}},
       "cut a hole in every facet (thesis Table 1)"},
      {"transparent", &o.transparent.on,
       {{P::Float, "alpha", &o.transparent.alpha, 0, 1, "opacity of every sheet"},
        {P::Int, "layers", &o.transparent.layers, 1, 32, "depth-peeling layers"}},
       "exact back-to-front blending by depth peeling"},
      {"tube", &o.tube.on,
       {{P::Float, "radius", &o.tube.radius, 1e-4, 10, "[su]"},
        {P::Int, "sides", &o.tube.sides, 3, 64, "polygon sides"},
        {P::Bool, "frenet", &o.tube.frenet, 0, 1, "Frenet frames instead of Bishop frames"}},
       "curves as tubes (parallel-transport frames, seamless)"},
      {"floor_shadow", &o.floor_shadow.on,
       {{P::Float, "darkness", &o.floor_shadow.darkness, 0, 1, "0 invisible, 1 black"}},
       "the shadow cast on a floor below the object"},
      {"tunnel", &o.tunnel.on,
       {{P::Float, "radius", &o.tunnel.radius, 1e-3, 100, "[su] around the eye-probe line"},
        {P::Float, "softness", &o.tunnel.softness, 0, 1, "fraction of the radius that fades"}},
       "sheets between the eye and the probe fade away"},
      {"probe_trail", &o.probe_trail.on,
       {{P::Int, "length", &o.probe_trail.length, 2, 100000, "samples kept"},
        {P::Float, "width", &o.probe_trail.width_px, 0.5, 50, "[px]"}},
       "the probe's path in its 4D depth colour"},
      {"wireframe", &o.wireframe.on, {{P::Float, "width", &o.wireframe.width_px, 0.1, 20, "[px]"}}, "facet edges"},
      {"vertices", &o.vertices.on, {{P::Float, "size", &o.vertices.size_px, 1, 64, "[px]"}}, "mesh vertices as dots"},
      {"gizmo", &o.gizmo.on, {{P::Float, "size", &o.gizmo.size_px, 10, 500, "[px]"}},
       "the four axes under the current SO(4) view, in a corner"},
      {"anaglyph", &o.anaglyph.on,
       {{P::Float, "eye_sep", &o.anaglyph.eye_sep, 0, 0.5, "eye separation / camera distance"}},
       "red/cyan stereo"},
      {"knot_diagram", &o.knot_diagram.on,
       {{P::Float, "width", &o.knot_diagram.line_width_px, 0.5, 50, "line width [px]"},
        {P::Float, "gap", &o.knot_diagram.gap_px, 0, 50, "gap each side of an over-strand [px]"},
        {P::Bool, "alone", &o.knot_diagram.alone, 0, 1, "the 2D diagram only"}},
       "curves as a knot diagram: under-strands broken at each crossing (Program 1)"},
      {"crossing_marks", &o.crossing_marks.on,
       {{P::Float, "width", &o.crossing_marks.width, 1e-4, 10, "band half width [su]"}},
       "at shadow self-intersections the nearer sheet blue, the farther red"},
      {"cutaway", &o.cutaway.on,
       {{P::Float, "width", &o.cutaway.width, 1e-4, 10, "[su]"}},
       "the farther sheet cut away at shadow self-intersections, like a knot diagram"},
      {"colouring", &o.colouring.on, {},
       "each sheet of the broken surface diagram, and each arc of a knot or link diagram, in its colour of "
       "a non-trivial Fox 3-, 5- or 7-colouring of this view (proof of knottedness)"},
  };
}

const char* colour_map_name(int map) { return kMapNames[std::clamp(map, 0, kMapCount - 1)]; }

void colour_map_rgb(int map, float t, float rgb[3]) {
  const Stops& s = kStops[std::clamp(map, 0, kMapCount - 1)];
  const float x = std::clamp(t, 0.0f, 1.0f) * float(s.n - 1);
  const int i = std::min(int(x), s.n - 2);
  const float f = x - float(i);
  for (int c = 0; c < 3; ++c) rgb[c] = s.c[i][c] + (s.c[i + 1][c] - s.c[i][c]) * f;
}

bool parse_render_options(const std::string& text, RenderOptions* out, std::string* error) {
  RenderOptions o = *out;
  auto modes = describe_modes(o);
  ModeRef* current = nullptr;
  size_t start = 0;
  auto fail = [&](const std::string& token, const std::string& why) {
    *error = "render option '" + token + "': " + why;
    return false;
  };
  auto apply_kv = [&](const std::string& token, const std::string& kv) {
    const size_t eq = kv.find('=');
    if (eq == std::string::npos || eq == 0) return fail(token, "'" + kv + "' is not key=value");
    const std::string key = kv.substr(0, eq);
    for (const ParamRef& p : current->params)
      if (key == p.key) {
        std::string why;
        return set_param(p, kv.substr(eq + 1), &why) ? true : fail(token, std::string(current->name) + "." + key + ": " + why);
      }
    std::string keys;
    for (const ParamRef& p : current->params) keys += std::string(keys.empty() ? "" : ", ") + p.key;
    return fail(token, std::string(current->name) + " has no parameter '" + key + "'" +
                           (keys.empty() ? "" : " (it has " + keys + ")"));
  };
  if (text.find_first_not_of(" ") == std::string::npos) return *out = o, true;
  while (start <= text.size()) {
    size_t comma = text.find(',', start);
    if (comma == std::string::npos) comma = text.size();
    const std::string token = text.substr(start, comma - start);
    start = comma + 1;
    if (token.empty()) return fail(token, "empty item (two commas?)");
    const size_t colon = token.find(':');
    const size_t eq = token.find('=');
    if (colon == std::string::npos && eq != std::string::npos) {  // k=v continuing a mode
      if (!current) return fail(token, "a parameter before any mode name");
      if (!apply_kv(token, token)) return false;
      continue;
    }
    const std::string name = token.substr(0, colon);
    current = nullptr;
    for (ModeRef& m : modes)
      if (name == m.name) current = &m;
    if (!current) {
      std::string names;
      for (const ModeRef& m : modes) names += std::string(names.empty() ? "" : ", ") + m.name;
      return fail(token, "unknown mode '" + name + "' (modes: " + names + ")");
    }
    *current->on = true;
    if (colon != std::string::npos && !apply_kv(token, token.substr(colon + 1))) return false;
  }
  *out = o;
  return true;
}

std::string render_options_to_text(const RenderOptions& in) {
  RenderOptions o = in;
  std::string s;
  for (const ModeRef& m : describe_modes(o)) {
    if (!*m.on) continue;
    s += (s.empty() ? "" : ",") + std::string(m.name);
    char sep = ':';
    for (const ParamRef& p : m.params) {
      s += sep + std::string(p.key) + "=" + param_text(p);
      sep = ',';
    }
  }
  return s;
}

nlohmann::json render_options_to_json(const RenderOptions& in) {
  RenderOptions o = in;
  nlohmann::json j = nlohmann::json::object();
  for (const ModeRef& m : describe_modes(o)) {
    if (!*m.on) continue;
    nlohmann::json params = nlohmann::json::object();
    for (const ParamRef& p : m.params) {
      switch (p.kind) {
        case ParamRef::Bool: params[p.key] = *static_cast<bool*>(p.ptr); break;
        case ParamRef::Map: params[p.key] = colour_map_name(*static_cast<int*>(p.ptr)); break;
        case ParamRef::Int: params[p.key] = *static_cast<int*>(p.ptr); break;
        case ParamRef::Float: params[p.key] = double(*static_cast<float*>(p.ptr)); break;
      }
    }
    j[m.name] = params;
  }
  return j;
}

bool render_options_from_json(const nlohmann::json& j, RenderOptions* out, std::string* error,
                              std::string* pointer) {
  RenderOptions o = *out;
  auto modes = describe_modes(o);
  auto fail = [&](const std::string& ptr, const std::string& why) {
    *pointer = ptr;
    *error = why;
    return false;
  };
  if (!j.is_object()) return fail("", "\"render\" must be an object of modes, e.g. {\"wireframe\": {}}");
  for (const auto& [name, params] : j.items()) {
    ModeRef* m = nullptr;
    for (ModeRef& r : modes)
      if (name == r.name) m = &r;
    if (!m) return fail("/" + name, "unknown render mode \"" + name + "\"");
    if (params.is_boolean()) {  // "wireframe": false switches a mode off
      *m->on = params.get<bool>();
      continue;
    }
    if (!params.is_object()) return fail("/" + name, "render mode \"" + name + "\" needs an object of parameters");
    *m->on = true;
    for (const auto& [key, value] : params.items()) {
      const ParamRef* p = nullptr;
      for (const ParamRef& r : m->params)
        if (key == r.key) p = &r;
      const std::string ptr = "/" + name + "/" + key;
      if (!p) return fail(ptr, "render mode \"" + name + "\" has no parameter \"" + key + "\"");
      std::string text, why;
      if (value.is_string()) text = value.get<std::string>();
      else if (value.is_boolean()) text = value.get<bool>() ? "true" : "false";
      else if (value.is_number()) text = nlohmann::json(value).dump();
      else return fail(ptr, "\"" + key + "\" must be a number, a boolean or a string");
      if (!set_param(*p, text, &why)) return fail(ptr, name + "." + key + ": " + why);
    }
  }
  *out = o;
  return true;
}

std::string render_options_help() {
  RenderOptions o;
  std::string s;
  for (const ModeRef& m : describe_modes(o)) {
    s += "    " + std::string(m.name) + ": " + m.help + "\n";
    for (const ParamRef& p : m.params)
      s += "      " + std::string(p.key) + "=" + param_text(p) + "  " + p.help + "\n";
  }
  return s;
}

}  // namespace sb::render
