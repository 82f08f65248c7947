// The simulated device's path file (docs/DEVICES.md, limits in docs/FORMATS.md): CSV
// lines "t_s,x_m,y_m,z_m[,buttons]", '#' comments and blank lines allowed, times
// increasing. buttons (optional, an integer 0..255, bit i = button i down) holds from its
// line until the next: scripted runs press and release device buttons with it.
// Header only and plain C++17 so the plugin, the tests and the fuzz target share it.
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "read_file.h"

namespace sb::path_file {

constexpr uint64_t MAX_BYTES = uint64_t(64) << 20;  // 64 MiB
constexpr size_t MAX_POINTS = 1000000;               // 1000 s at 1 kHz
constexpr size_t MAX_LINE = 1023;                    // characters, without the newline

struct PathPoint {
  double t = 0, p[3] = {0, 0, 0};  // [s], [m] device coordinates
  uint32_t buttons = 0;            // bit i = button i down, from this point to the next
};

// Parses the text of a path file; on the first problem false with
// *error = "NAME:LINE: reason". *out is left empty on failure.
inline bool parse_path_text(std::string_view text, const std::string& name, std::vector<PathPoint>* out,
                            std::string* error, size_t max_points = MAX_POINTS) {
  out->clear();
  int line_no = 0;
  auto fail = [&](const std::string& why) {
    if (error) *error = name + ":" + std::to_string(line_no) + ": " + why;
    out->clear();
    return false;
  };
  size_t pos = 0;
  std::string line, why;
  while (files::next_text_line(text, &pos, &line_no, MAX_LINE, &line, &why) || !why.empty()) {
    if (!why.empty()) return fail(why);
    const char* s = line.c_str();
    while (*s == ' ' || *s == '\t') ++s;
    if (*s == '#' || *s == '\r' || *s == '\0') continue;
    PathPoint p;
    double* fields[4] = {&p.t, &p.p[0], &p.p[1], &p.p[2]};
    for (int i = 0; i < 4; ++i) {
      char* stop = nullptr;
      errno = 0;
      *fields[i] = std::strtod(s, &stop);
      // ERANGE and the isfinite check refuse 1e400, inf and nan alike.
      if (stop == s || errno == ERANGE || !std::isfinite(*fields[i]))
        return fail("expected 4 numbers t_s,x_m,y_m,z_m");
      s = stop;
      while (*s == ' ' || *s == '\t') ++s;
      if (i < 3) {
        if (*s != ',') return fail("expected 4 comma-separated numbers t_s,x_m,y_m,z_m");
        ++s;
      }
    }
    if (*s == ',') {  // the optional buttons column
      ++s;
      while (*s == ' ' || *s == '\t') ++s;
      char* stop = nullptr;
      errno = 0;
      const long b = std::strtol(s, &stop, 10);
      if (stop == s || errno == ERANGE || b < 0 || b > 255)
        return fail("expected the buttons as an integer 0..255 after the 4th number");
      p.buttons = uint32_t(b);
      s = stop;
      while (*s == ' ' || *s == '\t') ++s;
    }
    if (*s != '\r' && *s != '\0' && *s != '#') return fail("unexpected text after the 4th number");
    if (!out->empty() && p.t <= out->back().t) return fail("times must increase from line to line");
    if (out->size() >= max_points) return fail("more than " + std::to_string(max_points) + " path points");
    out->push_back(p);
  }
  if (out->empty()) return fail("no path points");
  return true;
}

// Reads a path file (at most MAX_BYTES, a regular file) and parses it.
inline bool read_path_file(const std::string& path, std::vector<PathPoint>* out, std::string* error) {
  std::string text;
  if (!files::read_text_file(path, MAX_BYTES, "a path file", &text, error)) return false;
  return parse_path_text(text, path, out, error);
}

}  // namespace sb::path_file
