#include "session_recording.h"

#include <cmath>
#include <filesystem>
#include <numbers>

#include <core/so4.h>
#include <read_file.h>

#include "json_text.h"
#include "servo_rate.h"

namespace sb::app {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

template <size_t N>
bool read_numbers(const json& j, std::array<double, N>* out) {
  if (!j.is_array() || j.size() != N) return false;
  for (size_t k = 0; k < N; ++k) {
    if (!j[k].is_number() || !std::isfinite(j[k].get<double>())) return false;
    (*out)[k] = j[k].get<double>();
  }
  return true;
}

std::optional<PluginChoice> read_choice(const json& j) {
  if (!j.is_object() || !j.contains("id") || !j["id"].is_string()) return std::nullopt;
  PluginChoice c{j["id"].get<std::string>(), {}};
  if (j.contains("params")) {
    if (!j["params"].is_object()) return std::nullopt;
    for (const auto& [k, v] : j["params"].items()) {
      if (!v.is_string()) return std::nullopt;
      c.params.emplace_back(k, v.get<std::string>());
    }
  }
  return c;
}

}  // namespace

std::string rotation_problem(const std::array<double, 16>& row_major) {
  glm::dmat4 r(1.0);
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 4; ++col) r[col][row] = row_major[size_t(row * 4 + col)];
  std::string why;
  return core::checked_rotation(r, &why) ? std::string() : why;
}

std::string camera_problem(const std::array<double, 7>& c) {
  for (double v : c)
    if (!std::isfinite(v)) return "every number must be finite";
  if (!(c[5] > 0)) return "the distance must be positive";
  if (!(c[6] > 0 && c[6] < std::numbers::pi)) return "the field of view must be between 0 and pi radians";
  return "";
}

std::optional<SessionScript> read_session(const std::string& path, std::string* error) {
  std::string text;
  if (!files::read_text_file(path, SESSION_MAX_BYTES, "a session recording", &text, error)) return std::nullopt;
  return parse_session_text(text, path, error);
}

std::optional<SessionScript> parse_session_text(const std::string& text, const std::string& path, std::string* error) {
  SessionScript s;
  size_t start = 0;
  int line = 0;
  uint64_t last_frame = 0;
  auto fail = [&](const std::string& why) {
    *error = path + ":" + std::to_string(line) + ": " + why;
    return std::nullopt;
  };
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string one = text.substr(start, end - start);
    start = end + 1;
    ++line;
    if (one.find_first_not_of(" \t\r") == std::string::npos) continue;
    // Copying and writing a value recurse once a level: a line of a million '[' would
    // overflow the stack after the parser (which does not recurse) accepted it.
    if (json_line_too_deep(one, JSON_MAX_DEPTH))
      return fail("arrays and objects nested more than " + std::to_string(JSON_MAX_DEPTH) + " deep");
    json j;
    try {
      j = json::parse(one);
    } catch (const std::exception& e) {
      return fail(std::string("not valid JSON: ") + e.what());
    }
    if (!j.is_object()) return fail("each line is a JSON object");
    if (line == 1) {
      if (!j.contains("shadowbench_session") || j["shadowbench_session"] != 1)
        return fail("missing \"shadowbench_session\": 1 (is this a session recording?)");
      if (j.contains("scene")) {
        if (!j["scene"].is_object()) return fail("\"scene\" must be a scene object");
        std::string why;
        auto scene = parse_scene_text(json_text(j["scene"], 2), path + " (header scene)", &why);
        if (!scene) return fail("the starting scene: " + why);
        s.scene = std::move(scene);
      }
      for (const char* k : {"mode", "device"}) {
        if (!j.contains(k)) continue;
        auto c = read_choice(j[k]);
        if (!c) return fail(std::string("\"") + k + "\" must be {\"id\": ..., \"params\": {k: \"v\"}}");
        (std::string(k) == "mode" ? s.mode : s.device) = c;
      }
      if (j.contains("sonifiers")) {
        if (!j["sonifiers"].is_array()) return fail("\"sonifiers\" must be an array");
        s.sonifiers.emplace();
        for (const json& c : j["sonifiers"]) {
          auto one_choice = read_choice(c);
          if (!one_choice) return fail("a sonifier must be {\"id\": ..., \"params\": {k: \"v\"}}");
          s.sonifiers->push_back(*one_choice);
        }
      }
      if (j.contains("trace")) {
        if (!j["trace"].is_string()) return fail("\"trace\" must be a file name");
        fs::path t(j["trace"].get<std::string>());
        if (t.is_relative()) t = fs::path(path).parent_path() / t;
        s.trace = t.lexically_normal().string();
      }
      if (j.contains("size")) {
        const json& z = j["size"];
        if (!z.is_array() || z.size() != 2 || !z[0].is_number_integer() || !z[1].is_number_integer() ||
            z[0].get<int64_t>() < 16 || z[1].get<int64_t>() < 16 || z[0].get<int64_t>() > 8192 || z[1].get<int64_t>() > 8192)
          return fail("\"size\" must be [width, height], each from 16 to 8192");
        s.size = std::make_pair(z[0].get<int>(), z[1].get<int>());
      }
      if (j.contains("servo_rate_hz")) {
        if (!j["servo_rate_hz"].is_number() || !servo_rate_ok(j["servo_rate_hz"].get<double>()))
          return fail(std::string("\"servo_rate_hz\": ") + SERVO_RATE_RANGE);
        s.servo_rate_hz = j["servo_rate_hz"].get<double>();
      }
      continue;
    }
    if (!j.contains("f") || !j["f"].is_number_unsigned()) return fail("a frame line needs \"f\": the frame number");
    SessionFrame fr;
    fr.frame = j["f"].get<uint64_t>();
    fr.source = path + ":" + std::to_string(line);
    if (!s.frames.empty() && fr.frame <= last_frame) return fail("frame numbers must increase");
    if (fr.frame >= SESSION_MAX_FRAMES) return fail("frame number over the limit of " + std::to_string(SESSION_MAX_FRAMES));
    last_frame = fr.frame;
    if (j.contains("ticks")) {
      if (!j["ticks"].is_number_unsigned()) return fail("\"ticks\" must be a whole number");
      fr.ticks = j["ticks"].get<uint64_t>();
    }
    if (j.contains("commands")) {
      if (!j["commands"].is_array()) return fail("\"commands\" must be an array");
      for (const json& c : j["commands"]) fr.commands.push_back(c);
    }
    if (j.contains("view")) {
      std::array<double, 16> r{};
      if (!read_numbers(j["view"], &r)) return fail("\"view\" must be 16 finite numbers (row-major SO(4))");
      if (const std::string why = rotation_problem(r); !why.empty()) return fail("\"view\": " + why);
      fr.rotation = r;
    }
    if (j.contains("camera")) {
      std::array<double, 7> c{};
      if (!read_numbers(j["camera"], &c)) return fail("\"camera\" must be 7 finite numbers");
      if (const std::string why = camera_problem(c); !why.empty()) return fail("\"camera\": " + why);
      fr.camera = c;
    }
    if (j.contains("render")) {
      if (!j["render"].is_object()) return fail("\"render\" must be an object");
      fr.render = j["render"];
    }
    s.frames.push_back(std::move(fr));
  }
  if (line == 0) {
    line = 1;
    return fail("empty: missing the header line");
  }
  return s;
}

bool SessionRecorder::open(const std::string& path, const json& header, std::string* error) {
  path_ = path;
  f_ = std::fopen(path.c_str(), "wb");
  if (!f_) {
    *error = path + ": cannot write the session recording: " + std::strerror(errno);
    return false;
  }
  const std::string h = json_text(header) + "\n";
  failed_ |= std::fwrite(h.data(), 1, h.size(), f_) != h.size();
  return true;
}

void SessionRecorder::frame(uint64_t frame, uint64_t ticks, const std::array<double, 16>& rotation,
                            const std::array<double, 7>& camera, const json& render) {
  if (!f_) return;
  json j{{"f", frame}, {"ticks", ticks}};
  if (!pending_.commands.empty()) j["commands"] = pending_.commands;
  if (!last_rotation_ || *last_rotation_ != rotation) j["view"] = rotation, last_rotation_ = rotation;
  if (!last_camera_ || *last_camera_ != camera) j["camera"] = camera, last_camera_ = camera;
  if (render != last_render_) j["render"] = render, last_render_ = render;
  pending_.commands.clear();
  const std::string line = json_text(j) + "\n";
  failed_ |= std::fwrite(line.data(), 1, line.size(), f_) != line.size();
}

bool SessionRecorder::close(std::string* error) {
  if (!f_) return true;
  failed_ |= std::fclose(f_) != 0;
  f_ = nullptr;
  if (failed_) *error = path_ + ": writing the session recording failed";
  return !failed_;
}

SessionRecorder::~SessionRecorder() {
  if (f_) std::fclose(f_);
}

}  // namespace sb::app
