// Session recordings: what happened in a session, frame by frame, so that it can be
// played back and rendered again. A recording is JSON lines (docs/FORMATS.md, "Session
// recordings"): a header with the starting scene and plugins, then one line per frame
// with the servo ticks done by then and, when they changed, the commands given, the 4D
// view, the camera and the visual modes. The device's stream goes beside it as a
// device trace (F.trace), which the replay device plays back.
// Thread: main.
#pragma once

#include <array>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli.h"
#include "workshop_files.h"

namespace sb::app {

constexpr uint64_t SESSION_MAX_BYTES = uint64_t(256) << 20;  // 256 MiB
constexpr size_t SESSION_MAX_FRAMES = size_t(1) << 24;

// What a frame line holds; absent parts did not change.
struct SessionFrame {
  uint64_t frame = 0;                    // 0-based index of the frame this comes before
  std::optional<uint64_t> ticks;         // servo ticks done before the frame renders
  std::vector<nlohmann::json> commands;  // apply_command's JSON, in order
  std::optional<std::array<double, 16>> rotation;  // the 4D view, row-major
  std::optional<std::array<double, 7>> camera;     // target x y z, yaw, pitch, distance, fov [su, rad]
  std::optional<nlohmann::json> render;  // render_options_to_json
  std::string source;                    // "FILE:LINE"
};

struct SessionScript {
  std::optional<SceneSpec> scene;  // the scene at the start; absent: the command line's
  std::optional<PluginChoice> mode, device;
  std::optional<std::vector<PluginChoice>> sonifiers;
  std::string trace;               // the device trace beside it, absolute; "" if none
  std::optional<double> servo_rate_hz;
  std::optional<std::pair<int, int>> size;  // the window's size when recorded
  std::vector<SessionFrame> frames;  // by frame, ascending
};

// Why 16 numbers (row-major) are not a view rotation (core::checked_rotation), or "".
// A replay and a follower take a view from outside only when this is "".
std::string rotation_problem(const std::array<double, 16>& row_major);
// Why 7 numbers are not a camera (target x y z, yaw, pitch, distance, fov), or "": a
// distance that is not positive or a field of view outside (0, pi) makes no picture.
std::string camera_problem(const std::array<double, 7>& camera);

// Reads a recording; nullopt with *error = "FILE:LINE: reason".
std::optional<SessionScript> read_session(const std::string& path, std::string* error);
// The same from its text; path names it in errors and places a relative trace.
std::optional<SessionScript> parse_session_text(const std::string& text, const std::string& path, std::string* error);

class SessionRecorder {
 public:
  // Opens path for writing and writes the header. False with *error.
  bool open(const std::string& path, const nlohmann::json& header, std::string* error);
  // Commands given while frame `frame` is prepared (or drawn).
  void command(const nlohmann::json& c) { pending_.commands.push_back(c); }
  // Ends the line of frame `frame`: the view, camera and modes when they changed.
  void frame(uint64_t frame, uint64_t ticks, const std::array<double, 16>& rotation, const std::array<double, 7>& camera,
             const nlohmann::json& render);
  // Flushes and closes; false when a write failed.
  bool close(std::string* error);
  ~SessionRecorder();

 private:
  std::FILE* f_ = nullptr;
  std::string path_;
  SessionFrame pending_;
  std::optional<std::array<double, 16>> last_rotation_;
  std::optional<std::array<double, 7>> last_camera_;
  nlohmann::json last_render_;
  bool failed_ = false;
};

}  // namespace sb::app
