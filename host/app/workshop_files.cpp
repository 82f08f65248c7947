#include "workshop_files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace sb::app {
namespace fs = std::filesystem;
using nlohmann::json;

// [SECTION] locating a JSON pointer in the text

int json_line_of(const std::string& text, const std::string& pointer) {
  // Split the pointer into tokens.
  std::vector<std::string> target;
  for (size_t i = 1; i <= pointer.size() && !pointer.empty();) {
    size_t j = pointer.find('/', i);
    if (j == std::string::npos) j = pointer.size();
    target.push_back(pointer.substr(i, j - i));
    i = j + 1;
  }
  // Walk the text keeping the path to the current value; a tiny tokenizer suffices
  // because the text has already parsed as valid JSON.
  struct Level {
    bool array;
    int index;
    std::string key;
  };
  std::vector<Level> stack;
  int line = 1;
  std::string last_string;
  bool expecting_value = true;
  auto current_matches = [&]() {
    if (stack.size() != target.size()) return false;
    for (size_t k = 0; k < stack.size(); ++k) {
      std::string tok = stack[k].array ? std::to_string(stack[k].index) : stack[k].key;
      if (tok != target[k]) return false;
    }
    return true;
  };
  if (target.empty()) return 1;
  for (size_t i = 0; i < text.size(); ++i) {
    char c = text[i];
    if (c == '\n') { ++line; continue; }
    if (c == ' ' || c == '\t' || c == '\r') continue;
    if (c == '"') {
      std::string s;
      for (++i; i < text.size() && text[i] != '"'; ++i) {
        if (text[i] == '\\' && i + 1 < text.size()) ++i;
        s += text[i];
      }
      if (!stack.empty() && !stack.back().array && !expecting_value) {
        stack.back().key = s;  // an object key
        continue;
      }
      if (expecting_value && current_matches()) return line;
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
      if (current_matches()) return line;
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
    if (expecting_value && current_matches()) return line;
    while (i + 1 < text.size() && std::strchr(",]}\n \t\r", text[i + 1]) == nullptr) ++i;
    expecting_value = false;
  }
  return 0;
}

// [SECTION] reading

namespace {

// A semantic problem at a JSON pointer, reported as FILE:LINE.
struct FileError {
  std::string pointer;
  std::string reason;
};

bool read_text(const std::string& path, std::string* text, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = path + ": cannot open: " + std::strerror(errno);
    return false;
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  *text = ss.str();
  return true;
}

bool parse_json(const std::string& path, const std::string& text, json* out, std::string* error) {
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
    return false;
  }
}

std::string where(const std::string& path, const std::string& text, const FileError& fe) {
  int line = json_line_of(text, fe.pointer);
  return path + ":" + std::to_string(line > 0 ? line : 1) + ": " + fe.reason + " (at " +
         (fe.pointer.empty() ? "/" : fe.pointer) + ")";
}

std::string value_text(const json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  return v.dump();
}

void require_object(const json& j, const std::string& ptr, const char* what) {
  if (!j.is_object()) throw FileError{ptr, std::string(what) + " must be a JSON object"};
}

std::vector<std::pair<std::string, std::string>> read_params(const json& j, const std::string& ptr) {
  std::vector<std::pair<std::string, std::string>> out;
  if (j.is_null()) return out;
  require_object(j, ptr, "\"params\"");
  for (const auto& [k, v] : j.items()) {
    if (v.is_object() || v.is_array()) throw FileError{ptr + "/" + k, "parameter values are numbers, booleans or strings"};
    out.emplace_back(k, value_text(v));
  }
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
    return c;
  }
  require_object(j, ptr, "a plugin choice");
  c.id = read_string(j, "id", ptr, true);
  if (j.contains("params")) c.params = read_params(j["params"], ptr + "/params");
  return c;
}

void check_version(const json& j, const char* key, int version) {
  if (!j.contains(key)) throw FileError{"", std::string("missing \"") + key + "\": " + std::to_string(version) + " (is this the right kind of file?)"};
  if (!j[key].is_number_integer() || j[key].get<int>() != version)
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

}  // namespace

std::optional<SceneSpec> read_scene(const std::string& path, std::string* error) {
  std::string text;
  json j;
  if (!read_text(path, &text, error) || !parse_json(path, text, &j, error)) return std::nullopt;
  try {
    require_object(j, "", "a scene");
    check_version(j, "shadowbench_scene", 1);
    SceneSpec s;
    if (j.contains("items")) {
      if (!j["items"].is_array()) throw FileError{"/items", "\"items\" must be an array"};
      for (size_t i = 0; i < j["items"].size(); ++i) {
        const std::string ptr = "/items/" + std::to_string(i);
        const json& it = j["items"][i];
        require_object(it, ptr, "an item");
        SceneItemSpec item;
        item.object = read_string(it, "object", ptr, true);
        if (it.contains("params")) item.params = read_params(it["params"], ptr + "/params");
        s.items.push_back(std::move(item));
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
    return s;
  } catch (const FileError& fe) {
    *error = where(path, text, fe);
    return std::nullopt;
  }
}

std::optional<ProfileSpec> read_profile(const std::string& path, std::string* error) {
  std::string text;
  json j;
  if (!read_text(path, &text, error) || !parse_json(path, text, &j, error)) return std::nullopt;
  try {
    require_object(j, "", "a profile");
    check_version(j, "shadowbench_profile", 1);
    ProfileSpec p;
    p.name = read_string(j, "name", "", false);
    if (j.contains("plugins")) {
      if (!j["plugins"].is_array()) throw FileError{"/plugins", "\"plugins\" must be an array of plugin ids"};
      for (size_t i = 0; i < j["plugins"].size(); ++i) {
        if (!j["plugins"][i].is_string()) throw FileError{"/plugins/" + std::to_string(i), "a plugin id must be a string"};
        p.plugins.push_back(j["plugins"][i].get<std::string>());
      }
    }
    p.scene = read_string(j, "scene", "", false);
    if (!p.scene.empty() && fs::path(p.scene).is_relative())
      p.scene = (fs::path(path).parent_path() / p.scene).lexically_normal().string();
    if (j.contains("device")) p.device = read_choice(j["device"], "/device");
    if (j.contains("mode")) p.mode = read_choice(j["mode"], "/mode");
    if (j.contains("sonifiers")) {
      if (!j["sonifiers"].is_array()) throw FileError{"/sonifiers", "\"sonifiers\" must be an array"};
      for (size_t i = 0; i < j["sonifiers"].size(); ++i)
        p.sonifiers.push_back(read_choice(j["sonifiers"][i], "/sonifiers/" + std::to_string(i)));
    }
    if (j.contains("keys")) {
      require_object(j["keys"], "/keys", "\"keys\"");
      for (const auto& [k, v] : j["keys"].items()) {
        if (!v.is_string()) throw FileError{"/keys/" + k, "a key binding must be a key name string"};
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
  } catch (const FileError& fe) {
    *error = where(path, text, fe);
    return std::nullopt;
  }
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
  for (const SceneItemSpec& it : s.items) items.push_back({{"object", it.object}, {"params", params_json(it.params)}});
  j["items"] = items;
  json view{{"projection", s.projection}, {"eye_distance", s.eye_distance}};
  if (s.rotation) view["rotation"] = *s.rotation;
  if (!s.view.empty()) view["planes"] = s.view;
  if (s.centre) view["centre"] = *s.centre;
  j["view"] = view;
  if (s.render) j["render"] = render::render_options_to_json(*s.render);
  return j.dump(2) + "\n";
}

std::string profile_to_json(const ProfileSpec& p) {
  json j{{"shadowbench_profile", 1}, {"name", p.name}, {"plugins", p.plugins}, {"scene", p.scene}};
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
  return j.dump(2) + "\n";
}

bool save_atomically(const std::string& path, const std::string& text, std::string* error) {
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::string name = ".";  // built by appending: GCC 12 warns falsely (-Wrestrict) on "." + std::string
  name += target.filename().string();
  name += ".tmpXXXXXX";
  std::string tmp = (dir / name).string();
  int fd = mkstemp(tmp.data());
  if (fd < 0) {
    *error = path + ": cannot create a temporary file in " + dir.string() + ": " + std::strerror(errno);
    return false;
  }
  auto fail = [&](const char* step) {
    *error = path + ": " + step + ": " + std::strerror(errno);
    ::close(fd);
    ::unlink(tmp.c_str());
    return false;
  };
  size_t done = 0;
  while (done < text.size()) {
    ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return fail("write failed");
    }
    done += size_t(n);
  }
  if (::fsync(fd) != 0) return fail("fsync failed");
  if (::fchmod(fd, 0644) != 0) return fail("chmod failed");
  if (::close(fd) != 0) {
    fd = -1;
    ::unlink(tmp.c_str());
    *error = path + ": close failed: " + std::strerror(errno);
    return false;
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    *error = path + ": rename failed: " + std::strerror(errno);
    ::unlink(tmp.c_str());
    return false;
  }
  // Make the rename itself durable.
  int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
  return true;
}

}  // namespace sb::app
