#include "workshop_files.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <unordered_map>

#include <nlohmann/json.hpp>

#include <core/export/atomic_file.h>
#include <core/physics/materials.h>
#include <core/so4.h>
#include <read_file.h>

#include "json_text.h"

namespace sb::app {
namespace fs = std::filesystem;
using nlohmann::json;

// [SECTION] locating JSON pointers in the text

namespace {

// "~" and "/" escaped as a JSON pointer token (RFC 6901).
std::string pointer_token(const std::string& key) {
  std::string t;
  for (char c : key) {
    if (c == '~') t += "~0";
    else if (c == '/') t += "~1";
    else t += c;
  }
  return t;
}

void append_utf8(uint32_t cp, std::string* out) {
  if (cp < 0x80) {
    *out += char(cp);
  } else if (cp < 0x800) {
    *out += char(0xc0 | (cp >> 6));
    *out += char(0x80 | (cp & 0x3f));
  } else if (cp < 0x10000) {
    *out += char(0xe0 | (cp >> 12));
    *out += char(0x80 | ((cp >> 6) & 0x3f));
    *out += char(0x80 | (cp & 0x3f));
  } else {
    *out += char(0xf0 | (cp >> 18));
    *out += char(0x80 | ((cp >> 12) & 0x3f));
    *out += char(0x80 | ((cp >> 6) & 0x3f));
    *out += char(0x80 | (cp & 0x3f));
  }
}

// The string whose opening quote is at text[*i], decoded as nlohmann decodes it (so a key
// matches the document's); *i is left on the closing quote. The text is valid JSON.
std::string json_string_at(const std::string& text, size_t* i) {
  auto hex4 = [&](size_t at) {
    uint32_t v = 0;
    for (size_t k = at; k < at + 4 && k < text.size(); ++k) {
      const char h = text[k];
      v = v * 16 + uint32_t(h <= '9' ? h - '0' : (h | 0x20) - 'a' + 10);
    }
    return v;
  };
  std::string s;
  size_t k = *i + 1;
  for (; k < text.size() && text[k] != '"'; ++k) {
    if (text[k] != '\\' || k + 1 >= text.size()) {
      s += text[k];
      continue;
    }
    const char e = text[++k];
    switch (e) {
      case 'b': s += '\b'; break;
      case 'f': s += '\f'; break;
      case 'n': s += '\n'; break;
      case 'r': s += '\r'; break;
      case 't': s += '\t'; break;
      case 'u': {
        uint32_t cp = hex4(k + 1);
        k += 4;
        if (cp >= 0xd800 && cp < 0xdc00 && k + 6 < text.size() && text[k + 1] == '\\' && text[k + 2] == 'u') {
          cp = 0x10000 + ((cp - 0xd800) << 10) + (hex4(k + 3) - 0xdc00);
          k += 6;
        }
        append_utf8(cp, &s);
        break;
      }
      default: s += e;  // \" \\ \/
    }
  }
  *i = k;
  return s;
}

}  // namespace

std::vector<int> json_lines_of(const std::string& text, const std::vector<std::string>& pointers) {
  std::vector<int> lines(pointers.size(), 0);
  std::unordered_map<std::string, std::vector<size_t>> wanted;
  for (size_t k = 0; k < pointers.size(); ++k) {
    if (pointers[k].empty()) lines[k] = 1;
    else wanted[pointers[k]].push_back(k);
  }
  size_t left = wanted.size();
  // Walk the text keeping the path to the current value; a tiny tokenizer suffices
  // because the text has already parsed as valid JSON.
  struct Level {
    bool array;
    int index;
    std::string key;
  };
  std::vector<Level> stack;
  int line = 1;
  bool expecting_value = true;
  std::string current;
  auto arrive = [&]() {  // a value starts here: is its pointer wanted?
    current.clear();
    for (const Level& l : stack) current += "/" + (l.array ? std::to_string(l.index) : l.key);
    auto it = wanted.find(current);
    if (it == wanted.end()) return;
    for (size_t k : it->second) lines[k] = line;
    wanted.erase(it);
    --left;
  };
  for (size_t i = 0; i < text.size() && left > 0; ++i) {
    char c = text[i];
    if (c == '\n') { ++line; continue; }
    if (c == ' ' || c == '\t' || c == '\r') continue;
    if (c == '"') {
      const std::string s = json_string_at(text, &i);
      if (!stack.empty() && !stack.back().array && !expecting_value) {
        stack.back().key = pointer_token(s);  // an object key
        continue;
      }
      if (expecting_value) arrive();
      expecting_value = false;
      continue;
    }
    if (c == ':') { expecting_value = true; continue; }
    if (c == ',') {
      if (!stack.empty() && stack.back().array) { ++stack.back().index; expecting_value = true; }
      else expecting_value = false;
      continue;
    }
    if (c == '{' || c == '[') {
      arrive();
      stack.push_back({c == '[', 0, ""});
      expecting_value = (c == '[');
      continue;
    }
    if (c == '}' || c == ']') {
      if (!stack.empty()) stack.pop_back();
      expecting_value = false;
      continue;
    }
    // A bare literal (number, true, false, null).
    if (expecting_value) arrive();
    while (i + 1 < text.size() && std::strchr(",]}\n \t\r", text[i + 1]) == nullptr) ++i;
    expecting_value = false;
  }
  return lines;
}

int json_line_of(const std::string& text, const std::string& pointer) { return json_lines_of(text, {pointer})[0]; }

// [SECTION] reading

namespace {

// A semantic problem at a JSON pointer, reported as FILE:LINE.
struct FileError {
  std::string pointer;
  std::string reason;
};

// The nlohmann message without its "[json.exception.kind.N] " prefix.
std::string json_reason(const std::exception& e) {
  std::string what = e.what();
  const size_t cut = what.find("] ");
  return what.rfind("[json.exception.", 0) == 0 && cut != std::string::npos ? what.substr(cut + 2) : what;
}

}  // namespace

int json_line_too_deep(const std::string& text, int max_depth) {
  int depth = 0, line = 1;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') ++line;
    else if (c == '"') {
      for (++i; i < text.size() && text[i] != '"'; ++i) {
        if (text[i] == '\\') ++i;
        else if (text[i] == '\n') ++line;
      }
    } else if (c == '{' || c == '[') {
      if (++depth > max_depth) return line;
    } else if (c == '}' || c == ']') {
      --depth;
    }
  }
  return 0;
}

namespace {

// The first number literal (outside strings) that overflows a double, and its line.
bool find_overflow(const std::string& text, int* line_out, std::string* token) {
  int line = 1;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') ++line;
    else if (c == '"') {
      for (++i; i < text.size() && text[i] != '"'; ++i)
        if (text[i] == '\\') ++i;
    } else if (c == '-' || (c >= '0' && c <= '9')) {
      size_t j = i;
      while (j < text.size() && std::strchr("0123456789+-.eE", text[j]) != nullptr) ++j;
      const std::string number = text.substr(i, j - i);
      if (!std::isfinite(std::strtod(number.c_str(), nullptr))) {
        *line_out = line;
        *token = number.size() > 24 ? number.substr(0, 20) + "... (" + std::to_string(number.size()) + " characters)"
                                    : number;
        return true;
      }
      i = j - 1;
    }
  }
  return false;
}

bool parse_json(const std::string& path, const std::string& text, json* out, std::string* error) {
  if (const int deep = json_line_too_deep(text, JSON_MAX_DEPTH)) {
    *error = path + ":" + std::to_string(deep) + ": arrays and objects nested more than " +
             std::to_string(JSON_MAX_DEPTH) + " deep";
    return false;
  }
  try {
    *out = json::parse(text);
    return true;
  } catch (const json::parse_error& e) {
    // Turn the byte offset into a line number.
    size_t upto = std::min<size_t>(e.byte, text.size());
    int line = 1;
    for (size_t i = 0; i + 1 < upto; ++i) line += (text[i] == '\n');
    std::string what = e.what();
    size_t cut = what.find("parse error");
    *error = path + ":" + std::to_string(line) + ": not valid JSON: " + (cut == std::string::npos ? what : what.substr(cut));
  } catch (const json::out_of_range& e) {
    // nlohmann refuses a number beyond a double (1e400, a 310-digit integer) without
    // saying where: find it.
    int line = 1;
    std::string token;
    if (find_overflow(text, &line, &token))
      *error = path + ":" + std::to_string(line) + ": the number " + token + " is beyond the range of a double";
    else
      *error = path + ":1: not valid JSON: " + json_reason(e);
  } catch (const json::exception& e) {
    *error = path + ":1: not valid JSON: " + json_reason(e);
  } catch (const std::exception& e) {  // std::bad_alloc
    *error = path + ":1: cannot read: " + e.what();
  }
  return false;
}

std::string where(const std::string& path, const std::string& text, const FileError& fe) {
  int line = json_line_of(text, fe.pointer);
  return path + ":" + std::to_string(line > 0 ? line : 1) + ": " + fe.reason + " (at " +
         (fe.pointer.empty() ? "/" : fe.pointer) + ")";
}

// While a file is read, each `source` field holds its JSON pointer; this turns them all
// into "FILE:LINE" with one pass over the text.
void locate(const std::vector<std::string*>& fields, const std::string& name, const std::string& text) {
  std::vector<std::string> pointers;
  pointers.reserve(fields.size());
  for (const std::string* f : fields) pointers.push_back(*f);
  const std::vector<int> lines = json_lines_of(text, pointers);
  for (size_t k = 0; k < fields.size(); ++k) *fields[k] = name + ":" + std::to_string(std::max(lines[k], 1));
}

void add_fields(PluginChoice& c, std::vector<std::string*>* fields) {
  fields->push_back(&c.source);
  for (std::string& s : c.param_sources) fields->push_back(&s);
}

std::string value_text(const json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  return v.dump();
}

void require_object(const json& j, const std::string& ptr, const char* what) {
  if (!j.is_object()) throw FileError{ptr, std::string(what) + " must be a JSON object"};
}

void require_at_most(const json& j, size_t limit, const std::string& ptr, const char* what) {
  if (j.size() > limit)
    throw FileError{ptr, std::to_string(j.size()) + " " + what + ", over the limit of " + std::to_string(limit)};
}

std::vector<std::pair<std::string, std::string>> read_params(const json& j, const std::string& ptr) {
  std::vector<std::pair<std::string, std::string>> out;
  if (j.is_null()) return out;
  require_object(j, ptr, "\"params\"");
  for (const auto& [k, v] : j.items()) {
    if (v.is_object() || v.is_array())
      throw FileError{ptr + "/" + pointer_token(k), "parameter values are numbers, booleans or strings"};
    out.emplace_back(k, value_text(v));
  }
  return out;
}

// The JSON pointer of each parameter's value, for locate().
std::vector<std::string> param_pointers(const std::string& ptr, const std::vector<std::pair<std::string, std::string>>& params) {
  std::vector<std::string> out;
  for (const auto& kv : params) out.push_back(ptr + "/" + pointer_token(kv.first));
  return out;
}

std::string read_string(const json& j, const char* key, const std::string& ptr, bool required) {
  if (!j.contains(key)) {
    if (required) throw FileError{ptr, std::string("missing \"") + key + "\""};
    return "";
  }
  if (!j[key].is_string()) throw FileError{ptr + "/" + key, std::string("\"") + key + "\" must be a string"};
  return j[key].get<std::string>();
}

PluginChoice read_choice(const json& j, const std::string& ptr) {
  PluginChoice c;
  if (j.is_string()) {
    c.id = j.get<std::string>();
  } else {
    require_object(j, ptr, "a plugin choice");
    c.id = read_string(j, "id", ptr, true);
    if (j.contains("params")) {
      c.params = read_params(j["params"], ptr + "/params");
      c.param_sources = param_pointers(ptr + "/params", c.params);
    }
  }
  c.source = ptr;
  return c;
}

void check_version(const json& j, const char* key, int version) {
  if (!j.contains(key)) throw FileError{"", std::string("missing \"") + key + "\": " + std::to_string(version) + " (is this the right kind of file?)"};
  if (!j[key].is_number_integer() || j[key] != version)
    throw FileError{std::string("/") + key, "unsupported version; this Shadowbench reads version " + std::to_string(version)};
}

// "calibration": {"su_per_m": 15, "centre_m": [0, 0, 0], "axes": "xyz", "signs": [1, 1, 1]}
// maps device metres onto shadow units: shadow[i] = sign[i] su_per_m (device[axis[i]] - centre).
haptics::Calibration read_calibration(const json& j) {
  require_object(j, "/calibration", "\"calibration\"");
  haptics::Calibration c;
  if (j.contains("su_per_m")) {
    if (!j["su_per_m"].is_number() || !(j["su_per_m"].get<double>() > 0))
      throw FileError{"/calibration/su_per_m", "su_per_m must be a positive number (shadow units per metre)"};
    c.su_per_m = j["su_per_m"].get<double>();
  }
  auto three = [&](const char* key, double* out, bool signs) {
    if (!j.contains(key)) return;
    const json& v = j[key];
    if (!v.is_array() || v.size() != 3) throw FileError{std::string("/calibration/") + key, std::string(key) + " must be 3 numbers"};
    for (int i = 0; i < 3; ++i) {
      if (!v[i].is_number()) throw FileError{std::string("/calibration/") + key + "/" + std::to_string(i), "not a number"};
      out[i] = v[i].get<double>();
      if (signs && out[i] != 1 && out[i] != -1)
        throw FileError{std::string("/calibration/") + key + "/" + std::to_string(i), "a sign is 1 or -1"};
    }
  };
  three("centre_m", c.centre_m, false);
  three("signs", c.sign, true);
  if (j.contains("axes")) {
    // "xyz", "xzy", ...: shadow axis i reads the device axis named by letter i.
    const json& a = j["axes"];
    const std::string s = a.is_string() ? a.get<std::string>() : "";
    if (s.size() != 3 || s.find('x') == std::string::npos || s.find('y') == std::string::npos ||
        s.find('z') == std::string::npos)
      throw FileError{"/calibration/axes", "axes must be a permutation of \"xyz\", e.g. \"xzy\""};
    for (int i = 0; i < 3; ++i) c.axis[i] = s[size_t(i)] - 'x';
  }
  return c;
}

// The optional "render" object (render_options.h), errors pointed at the bad value.
std::optional<render::RenderOptions> read_render(const json& j) {
  if (!j.contains("render")) return std::nullopt;
  render::RenderOptions o;
  std::string why, ptr;
  if (!render::render_options_from_json(j["render"], &o, &why, &ptr)) throw FileError{"/render" + ptr, why};
  return o;
}

std::vector<std::string*> source_fields(SceneSpec& s) {
  std::vector<std::string*> fields;
  for (SceneItemSpec& it : s.items) {
    fields.push_back(&it.source);
    for (std::string& p : it.param_sources) fields.push_back(&p);
    for (SavedPart& p : it.parts) fields.push_back(&p.source);
    if (!it.error.empty()) fields.push_back(&it.error_source);
    if (!it.material_error.empty()) fields.push_back(&it.material_source);
  }
  if (!s.physics_error.empty()) fields.push_back(&s.physics_source);
  return fields;
}

uint64_t read_id(const json& v, const std::string& ptr) {
  // Ids stay far from the counter's end, so a file cannot make a new id wrap to 0.
  if (!v.is_number_unsigned() || v.get<uint64_t>() == 0 || v.get<uint64_t>() > (uint64_t(1) << 62))
    throw FileError{ptr, "an item id must be a whole number from 1 to 2^62"};
  return v.get<uint64_t>();
}

// A number that must be finite, at least min (or above it when strict) and at most max.
double read_number(const json& j, const std::string& ptr, const char* what, double min, bool strict, const char* unit,
                   double max = std::numeric_limits<double>::infinity()) {
  if (!j.is_number() || !std::isfinite(j.get<double>()))
    throw FileError{ptr, std::string(what) + " must be a number [" + unit + "]"};
  const double v = j.get<double>();
  if (strict ? !(v > min) : !(v >= min))
    throw FileError{ptr, std::string(what) + " must be " + (strict ? "above " : "at least ") + json(min).dump() +
                             " [" + unit + "], not " + j.dump()};
  if (!(v <= max))
    throw FileError{ptr, std::string(what) + " must be at most " + json(max).dump() + " [" + unit + "], not " + j.dump()};
  return v;
}

// An item's "material": a name, or {"name", "density", "stiffness", "damping", "friction"}.
MaterialSpec read_material(const json& j, const std::string& ptr) {
  using L = core::physics::Limits;
  MaterialSpec m;
  const json* name = &j;
  if (j.is_object()) {
    if (!j.contains("name")) throw FileError{ptr, "a material object needs \"name\""};
    name = &j["name"];
    for (const auto& [k, v] : j.items()) {
      const std::string kp = ptr + "/" + pointer_token(k);
      if (k == "name") continue;
      else if (k == "density") m.density = read_number(v, kp, "density", L::min_density, false, "kg/su^2", L::max_density);
      else if (k == "stiffness") m.stiffness = read_number(v, kp, "stiffness", 0, false, "N/su", L::max_stiffness);
      else if (k == "damping") m.damping = read_number(v, kp, "damping", 0, false, "1/s", L::max_damping);
      else if (k == "friction") m.friction = read_number(v, kp, "friction", 0, false, "Coulomb coefficient", L::max_friction);
      else throw FileError{kp, "unknown material parameter \"" + k + "\" (density, stiffness, damping, friction)"};
    }
  }
  const std::string np = j.is_object() ? ptr + "/name" : ptr;
  if (!name->is_string()) throw FileError{np, "a material is a name (fixed, rigid, cloth, immersion) or an object"};
  m.name = name->get<std::string>();
  if (!core::physics::material_from_name(m.name))
    throw FileError{np, "unknown material \"" + m.name + "\" (fixed, rigid, cloth, immersion)"};
  return m;
}

// The scene's "physics": {"gravity", "dt", "thickness", "integrator"}.
PhysicsSpec read_physics(const json& j) {
  using L = core::physics::Limits;
  require_object(j, "/physics", "\"physics\"");
  PhysicsSpec p;
  for (const auto& [k, v] : j.items()) {
    const std::string kp = "/physics/" + pointer_token(k);
    if (k == "gravity") p.gravity = read_number(v, kp, "gravity", 0, false, "su/s^2", L::max_gravity);
    else if (k == "dt") p.dt = read_number(v, kp, "dt", L::min_dt, false, "s", L::max_dt);
    else if (k == "thickness") p.thickness = read_number(v, kp, "thickness", 0, true, "su", L::max_thickness);
    else if (k == "integrator") {
      if (!v.is_string() || !core::physics::integrator_from_name(v.get<std::string>()))
        throw FileError{kp, "integrator must be \"semi_implicit_euler\" or \"explicit_euler\""};
      p.integrator = v.get<std::string>();
    } else {
      throw FileError{kp, "unknown physics parameter \"" + k + "\" (gravity, dt, thickness, integrator)"};
    }
  }
  return p;
}

// An item's saved geometry ("parts"); a malformed part throws, and the caller leaves the
// item out with the reason while the rest of the scene loads.
void read_parts(const json& it, const std::string& ptr, const fs::path& folder, SceneItemSpec* item) {
  const json& parts = it["parts"];
  if (!parts.is_array()) throw FileError{ptr + "/parts", "\"parts\" must be an array of parts"};
  require_at_most(parts, SCENE_MAX_PARTS, ptr + "/parts", "parts");
  for (size_t k = 0; k < parts.size(); ++k) {
    const std::string pp = ptr + "/parts/" + std::to_string(k);
    const json& j = parts[k];
    require_object(j, pp, "a part");
    SavedPart part;
    part.source = pp;
    const std::string kind = read_string(j, "kind", pp, true);
    if (kind != "curve" && kind != "surface") throw FileError{pp + "/kind", "kind must be \"curve\" or \"surface\""};
    part.surface = kind == "surface";
    if (j.contains("id")) part.id = read_id(j["id"], pp + "/id");
    part.name = read_string(j, "name", pp, false);
    if (j.contains("dim")) {
      if (!j["dim"].is_number_unsigned() || (j["dim"].get<uint64_t>() != 3 && j["dim"].get<uint64_t>() != 4))
        throw FileError{pp + "/dim", "dim must be 3 or 4"};
      part.dim = uint32_t(j["dim"].get<uint64_t>());
    }
    auto flag = [&](const char* key, bool* out) {
      if (!j.contains(key)) return;
      if (!j[key].is_boolean()) throw FileError{pp + "/" + key, std::string("\"") + key + "\" must be true or false"};
      *out = j[key].get<bool>();
    };
    flag("closed", &part.closed);
    if (!part.surface) {
      if (!j.contains("points") || !j["points"].is_array())
        throw FileError{pp + (j.contains("points") ? "/points" : ""), "a curve needs \"points\": an array of points"};
      const json& pts = j["points"];
      require_at_most(pts, SCENE_MAX_CURVE_POINTS, pp + "/points", "curve points");
      if (pts.size() < 2) throw FileError{pp + "/points", "a curve needs at least 2 points"};
      part.points.reserve(pts.size() * 4);
      for (size_t i = 0; i < pts.size(); ++i) {
        const std::string ip = pp + "/points/" + std::to_string(i);
        if (!pts[i].is_array() || (pts[i].size() != 3 && pts[i].size() != 4))
          throw FileError{ip, "point " + std::to_string(i) + " must be 3 or 4 numbers (x, y, z[, w])"};
        for (size_t c = 0; c < 4; ++c) {
          if (c == pts[i].size()) {
            part.points.push_back(0.0);  // w of a 3-number point
            break;
          }
          const json& v = pts[i][c];
          if (!v.is_number() || !std::isfinite(v.get<double>()))
            throw FileError{ip + "/" + std::to_string(c), "point " + std::to_string(i) + ": not a finite number"};
          part.points.push_back(v.get<double>());
        }
      }
    } else {
      part.file = read_string(j, "file", pp, true);
      if (part.file.empty()) throw FileError{pp + "/file", "a surface needs its 4OFF \"file\""};
      fs::path f(part.file);
      part.path = (f.is_relative() ? folder / f : f).lexically_normal().string();
      flag("orientable", &part.orientable);
      flag("embedded", &part.embedded);
      flag("wrap_u", &part.wrap_u);
      flag("wrap_v", &part.wrap_v);
      if (j.contains("euler_characteristic")) {
        if (!j["euler_characteristic"].is_number_integer())
          throw FileError{pp + "/euler_characteristic", "euler_characteristic must be a whole number"};
        part.euler_characteristic = int32_t(std::clamp<int64_t>(j["euler_characteristic"].get<int64_t>(), INT32_MIN, INT32_MAX));
      }
      for (const char* key : {"grid_u", "grid_v"})
        if (j.contains(key)) {
          if (!j[key].is_number_unsigned() || j[key].get<uint64_t>() > UINT32_MAX)
            throw FileError{pp + "/" + key, std::string(key) + " must be a whole number"};
          (key[5] == 'u' ? part.grid_u : part.grid_v) = uint32_t(j[key].get<uint64_t>());
        }
    }
    item->parts.push_back(std::move(part));
  }
}

std::vector<std::string*> source_fields(ProfileSpec& p) {
  std::vector<std::string*> fields;
  if (p.device) add_fields(*p.device, &fields);
  if (p.mode) add_fields(*p.mode, &fields);
  for (PluginChoice& c : p.sonifiers) add_fields(c, &fields);
  for (StationSpec& st : p.stations)
    if (st.mode) add_fields(*st.mode, &fields);
  return fields;
}

// Parses text as JSON and hands the document to read(); every failure becomes one
// "FILE:LINE: reason" in *error, whatever threw it.
template <class Spec, class Read>
std::optional<Spec> parse_with(const std::string& text, const std::string& name, std::string* error, Read read) {
  json j;
  if (!parse_json(name, text, &j, error)) return std::nullopt;
  try {
    Spec spec = read(j);
    locate(source_fields(spec), name, text);
    return spec;
  } catch (const FileError& fe) {
    *error = where(name, text, fe);
  } catch (const json::exception& e) {
    *error = name + ":1: " + json_reason(e);
  } catch (const std::exception& e) {
    *error = name + ":1: cannot read: " + e.what();
  }
  return std::nullopt;
}

}  // namespace

std::optional<SceneSpec> parse_scene_text(const std::string& text, const std::string& name, std::string* error) {
  return parse_with<SceneSpec>(text, name, error, [&name](const json& j) {
    require_object(j, "", "a scene");
    const fs::path folder = fs::path(name).parent_path();  // saved surfaces lie beside the scene
    check_version(j, "shadowbench_scene", 1);
    SceneSpec s;
    if (j.contains("items")) {
      if (!j["items"].is_array()) throw FileError{"/items", "\"items\" must be an array"};
      require_at_most(j["items"], SCENE_MAX_ITEMS, "/items", "items");
      s.items.reserve(j["items"].size());
      for (size_t i = 0; i < j["items"].size(); ++i) {
        const std::string ptr = "/items/" + std::to_string(i);
        const json& it = j["items"][i];
        require_object(it, ptr, "an item");
        SceneItemSpec& item = s.items.emplace_back();
        item.has_parts = it.contains("parts");
        item.object = read_string(it, "object", ptr, !item.has_parts);
        // Saved without "object" when empty: an item with neither would not read back.
        if (item.object.empty() && !item.has_parts)
          throw FileError{ptr + "/object", "\"object\" must name an object plugin (it is empty)"};
        if (it.contains("params")) {
          item.params = read_params(it["params"], ptr + "/params");
          item.param_sources = param_pointers(ptr + "/params", item.params);
        }
        item.source = ptr;
        if (it.contains("edited")) {
          if (!it["edited"].is_boolean()) throw FileError{ptr + "/edited", "\"edited\" must be true or false"};
          item.edited = it["edited"].get<bool>();
        }
        if (it.contains("ids")) {
          if (!it["ids"].is_array()) throw FileError{ptr + "/ids", "\"ids\" must be an array of item ids"};
          require_at_most(it["ids"], SCENE_MAX_PARTS, ptr + "/ids", "ids");
          for (size_t k = 0; k < it["ids"].size(); ++k) item.ids.push_back(read_id(it["ids"][k], ptr + "/ids/" + std::to_string(k)));
        }
        if (it.contains("material")) {
          try {
            item.material = read_material(it["material"], ptr + "/material");
          } catch (const FileError& fe) {
            item.material = MaterialSpec{"fixed"};
            item.material_error = fe.reason + " (at " + fe.pointer + "); the item stays fixed";
            item.material_source = fe.pointer;
          }
        }
        if (item.has_parts) {
          try {
            read_parts(it, ptr, folder, &item);
          } catch (const FileError& fe) {
            item.parts.clear();
            item.error = fe.reason + " (at " + fe.pointer + ")";
            item.error_source = fe.pointer;
          }
        }
      }
    }
    if (j.contains("view")) {
      const json& v = j["view"];
      require_object(v, "/view", "\"view\"");
      if (v.contains("rotation")) {
        const json& r = v["rotation"];
        if (!r.is_array() || r.size() != 16) throw FileError{"/view/rotation", "\"rotation\" must be 16 numbers (row-major SO(4))"};
        std::array<double, 16> m{};
        for (size_t k = 0; k < 16; ++k) {
          if (!r[k].is_number()) throw FileError{"/view/rotation/" + std::to_string(k), "not a number"};
          m[k] = r[k].get<double>();
        }
        s.rotation = m;
      }
      s.view = read_string(v, "planes", "/view", false);
      // Read here too, so that a bad one names its line (installing the scene reads it again).
      if (std::string why; !s.view.empty() && !core::parse_view(s.view, &why)) throw FileError{"/view/planes", why};
      if (v.contains("projection")) {
        s.projection = read_string(v, "projection", "/view", false);
        if (s.projection != "orthographic" && s.projection != "perspective")
          throw FileError{"/view/projection", "projection must be \"orthographic\" or \"perspective\""};
      }
      if (v.contains("eye_distance")) {
        if (!v["eye_distance"].is_number() || !(v["eye_distance"].get<double>() > 0))
          throw FileError{"/view/eye_distance", "eye_distance must be a positive number"};
        s.eye_distance = v["eye_distance"].get<double>();
      }
      if (v.contains("centre")) {
        const json& c = v["centre"];
        if (!c.is_array() || c.size() != 3) throw FileError{"/view/centre", "\"centre\" must be 3 numbers (x, y, z in su)"};
        std::array<double, 3> x{};
        for (size_t k = 0; k < 3; ++k) {
          if (!c[k].is_number() || !std::isfinite(c[k].get<double>()))
            throw FileError{"/view/centre/" + std::to_string(k), "not a finite number"};
          x[k] = c[k].get<double>();
        }
        s.centre = x;
      }
    }
    s.render = read_render(j);
    if (j.contains("physics")) {
      try {
        s.physics = read_physics(j["physics"]);
      } catch (const FileError& fe) {
        s.physics_error = fe.reason + " (at " + fe.pointer + "); the physics keeps its defaults";
        s.physics_source = fe.pointer;
      }
    }
    return s;
  });
}

std::optional<ProfileSpec> parse_profile_text(const std::string& text, const std::string& name, std::string* error) {
  return parse_with<ProfileSpec>(text, name, error, [&name](const json& j) {
    require_object(j, "", "a profile");
    check_version(j, "shadowbench_profile", 1);
    // Relative paths in a profile are relative to the profile's own folder.
    const fs::path folder = fs::path(name).parent_path();
    ProfileSpec p;
    p.name = read_string(j, "name", "", false);
    if (j.contains("plugins")) {
      if (!j["plugins"].is_array()) throw FileError{"/plugins", "\"plugins\" must be an array of plugin ids"};
      for (size_t i = 0; i < j["plugins"].size(); ++i) {
        if (!j["plugins"][i].is_string()) throw FileError{"/plugins/" + std::to_string(i), "a plugin id must be a string"};
        p.plugins.push_back(j["plugins"][i].get<std::string>());
      }
    }
    if (j.contains("plugin_dirs")) {
      const json& d = j["plugin_dirs"];
      if (!d.is_array()) throw FileError{"/plugin_dirs", "\"plugin_dirs\" must be an array of folder names"};
      require_at_most(d, PROFILE_MAX_PLUGIN_DIRS, "/plugin_dirs", "plugin folders");
      for (size_t i = 0; i < d.size(); ++i) {
        const std::string ptr = "/plugin_dirs/" + std::to_string(i);
        if (!d[i].is_string() || d[i].get<std::string>().empty())
          throw FileError{ptr, "a plugin folder must be a non-empty string"};
        fs::path dir(d[i].get<std::string>());
        if (dir.is_relative()) dir = folder / dir;
        std::error_code ec;
        dir = fs::absolute(dir, ec).lexically_normal();
        if (!fs::is_directory(dir, ec))
          throw FileError{ptr, "plugin folder " + dir.string() + (fs::exists(dir, ec) ? " is not a folder" : " does not exist")};
        p.plugin_dirs.push_back(dir.string());
      }
    }
    p.scene = read_string(j, "scene", "", false);
    if (!p.scene.empty() && fs::path(p.scene).is_relative()) p.scene = (folder / p.scene).lexically_normal().string();
    p.title = read_string(j, "title", "", false);
    p.leader_notes = read_string(j, "leader_notes", "", false);
    if (j.contains("stations")) {
      const json& st = j["stations"];
      if (!st.is_array()) throw FileError{"/stations", "\"stations\" must be an array of stations"};
      require_at_most(st, PROFILE_MAX_STATIONS, "/stations", "stations");
      for (size_t i = 0; i < st.size(); ++i) {
        const std::string ptr = "/stations/" + std::to_string(i);
        require_object(st[i], ptr, "a station");
        StationSpec& s = p.stations.emplace_back();
        s.title = read_string(st[i], "title", ptr, true);
        s.text = read_string(st[i], "text", ptr, false);
        s.scene = read_string(st[i], "scene", ptr, true);
        if (s.scene.empty()) throw FileError{ptr + "/scene", "a station's scene must name a scene file"};
        if (fs::path(s.scene).is_relative()) s.scene = (folder / s.scene).lexically_normal().string();
        std::error_code ec;
        if (!fs::is_regular_file(s.scene, ec))
          throw FileError{ptr + "/scene", "station scene " + s.scene + (fs::exists(s.scene, ec) ? " is not a file" : " does not exist")};
        if (st[i].contains("mode")) s.mode = read_choice(st[i]["mode"], ptr + "/mode");
      }
      if (p.scene.empty() && !p.stations.empty()) p.scene = p.stations.front().scene;
    }
    if (j.contains("hide_panels")) {
      const json& h = j["hide_panels"];
      if (!h.is_array()) throw FileError{"/hide_panels", "\"hide_panels\" must be an array of panel names"};
      for (size_t i = 0; i < h.size(); ++i) {
        const std::string ptr = "/hide_panels/" + std::to_string(i);
        const std::string name = h[i].is_string() ? h[i].get<std::string>() : "";
        bool known = false;
        for (const char* n : PROFILE_PANELS) known |= name == n;
        if (!known)
          throw FileError{ptr, "a hidden panel is one of \"scene\", \"interaction\", \"calibration\", \"view\", \"live\", \"plugins\""};
        p.hide_panels.push_back(name);
      }
    }
    if (j.contains("device")) p.device = read_choice(j["device"], "/device");
    if (j.contains("mode")) p.mode = read_choice(j["mode"], "/mode");
    if (j.contains("sonifiers")) {
      if (!j["sonifiers"].is_array()) throw FileError{"/sonifiers", "\"sonifiers\" must be an array"};
      require_at_most(j["sonifiers"], PROFILE_MAX_SONIFIERS, "/sonifiers", "sonifiers");
      for (size_t i = 0; i < j["sonifiers"].size(); ++i)
        p.sonifiers.push_back(read_choice(j["sonifiers"][i], "/sonifiers/" + std::to_string(i)));
    }
    if (j.contains("keys")) {
      require_object(j["keys"], "/keys", "\"keys\"");
      for (const auto& [k, v] : j["keys"].items()) {
        if (!v.is_string()) throw FileError{"/keys/" + pointer_token(k), "a key binding must be a key name string"};
        p.keys[k] = v.get<std::string>();
      }
    }
    p.render = read_render(j);
    if (j.contains("calibration")) p.calibration = read_calibration(j["calibration"]);
    if (j.contains("haptics")) {
      require_object(j["haptics"], "/haptics", "\"haptics\"");
      if (j["haptics"].contains("max_force_n")) {
        const json& v = j["haptics"]["max_force_n"];
        if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() <= 0.0)
          throw FileError{"/haptics/max_force_n", "the force cap must be a number of newtons above 0"};
        p.max_force_n = v.get<double>();
      }
    }
    return p;
  });
}

std::optional<SceneSpec> read_scene(const std::string& path, std::string* error) {
  std::string text;
  if (!files::read_text_file(path, SCENE_MAX_BYTES, "a scene", &text, error)) return std::nullopt;
  return parse_scene_text(text, path, error);
}

std::optional<ProfileSpec> read_profile(const std::string& path, std::string* error) {
  std::string text;
  if (!files::read_text_file(path, PROFILE_MAX_BYTES, "a profile", &text, error)) return std::nullopt;
  return parse_profile_text(text, path, error);
}

// [SECTION] writing

namespace {

json params_json(const std::vector<std::pair<std::string, std::string>>& params) {
  json out = json::object();
  for (const auto& [k, v] : params) out[k] = v;
  return out;
}

json choice_json(const PluginChoice& c) {
  json out{{"id", c.id}};
  if (!c.params.empty()) out["params"] = params_json(c.params);
  return out;
}

}  // namespace

std::string scene_to_json(const SceneSpec& s) {
  json j{{"shadowbench_scene", 1}};
  json items = json::array();
  for (const SceneItemSpec& it : s.items) {
    json item = json::object();
    if (!it.object.empty()) item["object"] = it.object, item["params"] = params_json(it.params);
    if (!it.ids.empty()) item["ids"] = it.ids;
    if (it.edited) item["edited"] = true;
    if (!it.material.name.empty()) {
      const MaterialSpec& m = it.material;
      if (!m.density && !m.stiffness && !m.damping && !m.friction) {
        item["material"] = m.name;
      } else {
        json jm{{"name", m.name}};
        if (m.density) jm["density"] = *m.density;
        if (m.stiffness) jm["stiffness"] = *m.stiffness;
        if (m.damping) jm["damping"] = *m.damping;
        if (m.friction) jm["friction"] = *m.friction;
        item["material"] = std::move(jm);
      }
    }
    if (it.has_parts) {
      json parts = json::array();
      for (const SavedPart& p : it.parts) {
        json jp{{"kind", p.surface ? "surface" : "curve"}, {"id", p.id}, {"name", p.name}, {"dim", p.dim}, {"closed", p.closed}};
        if (p.surface) {
          jp["file"] = p.file;
          jp["orientable"] = p.orientable, jp["embedded"] = p.embedded;
          if (p.euler_characteristic != INT32_MIN) jp["euler_characteristic"] = p.euler_characteristic;
          if (p.grid_u && p.grid_v) jp["grid_u"] = p.grid_u, jp["grid_v"] = p.grid_v;
          if (p.wrap_u) jp["wrap_u"] = true;
          if (p.wrap_v) jp["wrap_v"] = true;
        } else {
          // Doubles in nlohmann's shortest round-trip form: read back bit for bit.
          // A point is 3 numbers when every w is +0 (a 3D curve), else 4.
          bool flat = true;
          for (size_t i = 3; i < p.points.size(); i += 4) flat = flat && p.points[i] == 0.0 && !std::signbit(p.points[i]);
          const size_t n = flat ? 3 : 4;
          json pts = json::array();
          for (size_t i = 0; i + 4 <= p.points.size(); i += 4)
            pts.push_back(std::vector<double>(p.points.begin() + long(i), p.points.begin() + long(i + n)));
          jp["points"] = std::move(pts);
        }
        parts.push_back(std::move(jp));
      }
      item["parts"] = std::move(parts);
    }
    items.push_back(std::move(item));
  }
  j["items"] = items;
  json view{{"projection", s.projection}, {"eye_distance", s.eye_distance}};
  if (s.rotation) view["rotation"] = *s.rotation;
  if (!s.view.empty()) view["planes"] = s.view;
  if (s.centre) view["centre"] = *s.centre;
  j["view"] = view;
  if (s.render) j["render"] = render::render_options_to_json(*s.render);
  const PhysicsSpec& ph = s.physics;
  if (ph.gravity || ph.dt || ph.thickness || !ph.integrator.empty()) {
    json jp = json::object();
    if (ph.gravity) jp["gravity"] = *ph.gravity;
    if (ph.dt) jp["dt"] = *ph.dt;
    if (ph.thickness) jp["thickness"] = *ph.thickness;
    if (!ph.integrator.empty()) jp["integrator"] = ph.integrator;
    j["physics"] = std::move(jp);
  }
  return json_text(j, 2) + "\n";
}

std::string profile_to_json(const ProfileSpec& p) {
  json j{{"shadowbench_profile", 1}, {"name", p.name}, {"plugins", p.plugins}, {"scene", p.scene}};
  if (!p.plugin_dirs.empty()) j["plugin_dirs"] = p.plugin_dirs;
  if (!p.title.empty()) j["title"] = p.title;
  if (!p.leader_notes.empty()) j["leader_notes"] = p.leader_notes;
  if (!p.stations.empty()) {
    json st = json::array();
    for (const StationSpec& s : p.stations) {
      json one{{"title", s.title}, {"text", s.text}, {"scene", s.scene}};
      if (s.mode) one["mode"] = choice_json(*s.mode);
      st.push_back(one);
    }
    j["stations"] = st;
  }
  if (!p.hide_panels.empty()) j["hide_panels"] = p.hide_panels;
  if (p.device) j["device"] = choice_json(*p.device);
  if (p.mode) j["mode"] = choice_json(*p.mode);
  json sons = json::array();
  for (const PluginChoice& c : p.sonifiers) sons.push_back(choice_json(c));
  j["sonifiers"] = sons;
  j["keys"] = p.keys;
  if (p.render) j["render"] = render::render_options_to_json(*p.render);
  if (p.max_force_n) j["haptics"] = {{"max_force_n", *p.max_force_n}};
  if (p.calibration) {
    const haptics::Calibration& c = *p.calibration;
    std::string axes;
    for (int i = 0; i < 3; ++i) axes += char('x' + c.axis[i]);
    j["calibration"] = {{"su_per_m", c.su_per_m},
                        {"centre_m", {c.centre_m[0], c.centre_m[1], c.centre_m[2]}},
                        {"axes", axes},
                        {"signs", {c.sign[0], c.sign[1], c.sign[2]}}};
  }
  return json_text(j, 2) + "\n";
}

bool save_atomically(const std::string& path, const std::string& text, std::string* error) {
  return core::write_file_atomic(path, text, error);
}

}  // namespace sb::app
