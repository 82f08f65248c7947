// The device trace format (docs/DEVICES.md) and a recorder that wraps any IDevice.
// Header-only and plain C++17 over the plugin API, so the replay plugin, the host and
// tests share one definition.
//
// A trace is text: line 1 "# shadowbench device trace v1", then any "# key=value"
// comment lines, then the column header line (TRACE_COLUMNS), then one row per servo
// tick: the state the device reported and the force the host sent after it. Numbers
// are printed with %.17g, so a row parses back to the same doubles and prints again to
// the same bytes.
#pragma once

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include <shadowbench/device.h>
#include <shadowbench/emergency_stop.h>

#include "read_file.h"

namespace sb::trace {

constexpr const char* TRACE_MAGIC = "# shadowbench device trace v1";
constexpr const char* TRACE_COLUMNS =
    "t_s,x_m,y_m,z_m,vx_m_per_s,vy_m_per_s,vz_m_per_s,buttons,flags,heat,fx_n,fy_n,fz_n";

struct TraceRow {
  double t_s = 0;
  double position_m[3] = {0, 0, 0};
  double velocity_m_per_s[3] = {0, 0, 0};
  uint32_t buttons = 0;
  uint32_t flags = 0;  // SbDeviceStateFlags
  double heat = -1;
  double force_n[3] = {0, 0, 0};  // sent after this state (0 when none was)
};

struct Trace {
  std::string device;  // "# device=<id>", informational
  bool has_workspace = false;  // "# workspace_m=minx,miny,minz,maxx,maxy,maxz"
  double workspace_min_m[3] = {0, 0, 0}, workspace_max_m[3] = {0, 0, 0};
  std::vector<TraceRow> rows;
};

// [any] One row as text, with the trailing newline.
inline std::string format_row(const TraceRow& r) {
  char b[640];
  std::snprintf(b, sizeof b, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%u,%u,%.17g,%.17g,%.17g,%.17g\n", r.t_s,
                r.position_m[0], r.position_m[1], r.position_m[2], r.velocity_m_per_s[0], r.velocity_m_per_s[1],
                r.velocity_m_per_s[2], r.buttons, r.flags, r.heat, r.force_n[0], r.force_n[1], r.force_n[2]);
  return b;
}

// [main] Writes the trace; false with *error = "file: reason" on failure.
inline bool write_trace(const std::string& path, const Trace& t, std::string* error) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) {
    if (error) *error = path + ": " + std::strerror(errno);
    return false;
  }
  std::fprintf(f, "%s\n# device=%s\n", TRACE_MAGIC, t.device.c_str());
  if (t.has_workspace)
    std::fprintf(f, "# workspace_m=%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", t.workspace_min_m[0], t.workspace_min_m[1],
                 t.workspace_min_m[2], t.workspace_max_m[0], t.workspace_max_m[1], t.workspace_max_m[2]);
  std::fprintf(f, "%s\n", TRACE_COLUMNS);
  for (const TraceRow& r : t.rows) std::fputs(format_row(r).c_str(), f);
  if (std::fclose(f) != 0) {
    if (error) *error = path + ": write failed";
    return false;
  }
  return true;
}

// Limits (docs/FORMATS.md): a trace is a regular file of at most MAX_BYTES with at most
// MAX_ROWS rows; the recorder keeps at most MAX_ROWS, so what it writes reads back.
constexpr uint64_t MAX_BYTES = uint64_t(512) << 20;  // 512 MiB
constexpr size_t MAX_ROWS = 2000000;                  // 33 minutes at 1 kHz
constexpr size_t MAX_LINE = 2047;                     // characters, without the newline

// [any] Parses the text of a trace; on the first problem false with
// *error = "NAME:LINE: reason".
inline bool parse_trace_text(std::string_view text, const std::string& name, Trace* out, std::string* error,
                             size_t max_rows = MAX_ROWS) {
  int line_no = 0;
  auto fail = [&](int line, const std::string& why) {
    if (error) *error = name + ":" + std::to_string(line) + ": " + why;
    return false;
  };
  Trace t;
  bool header = false;
  size_t pos = 0;
  std::string line, why;
  while (files::next_text_line(text, &pos, &line_no, MAX_LINE, &line, &why) || !why.empty()) {
    if (!why.empty()) return fail(line_no, why);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line_no == 1) {
      if (line != TRACE_MAGIC) return fail(1, std::string("not a device trace (expected \"") + TRACE_MAGIC + "\")");
      continue;
    }
    if (!header) {
      if (line.rfind("# device=", 0) == 0) t.device = line.substr(9);
      if (line.rfind("# workspace_m=", 0) == 0) {
        double* w[6] = {&t.workspace_min_m[0], &t.workspace_min_m[1], &t.workspace_min_m[2],
                        &t.workspace_max_m[0], &t.workspace_max_m[1], &t.workspace_max_m[2]};
        const char* s = line.c_str() + 14;
        for (int i = 0; i < 6; ++i) {
          char* stop = nullptr;
          *w[i] = std::strtod(s, &stop);
          if (stop == s || !std::isfinite(*w[i]) || (i < 5 && *stop != ',') || (i == 5 && *stop != '\0'))
            return fail(line_no, "workspace_m: expected 6 comma-separated numbers minx,miny,minz,maxx,maxy,maxz");
          s = stop + 1;
        }
        for (int i = 0; i < 3; ++i)
          if (!(t.workspace_min_m[i] < t.workspace_max_m[i]))
            return fail(line_no, "workspace_m: each min must be below its max");
        t.has_workspace = true;
      }
      if (!line.empty() && line[0] == '#') continue;
      if (line != TRACE_COLUMNS) return fail(line_no, std::string("expected the column header \"") + TRACE_COLUMNS + "\"");
      header = true;
      continue;
    }
    if (line.empty() || line[0] == '#') continue;
    TraceRow r;
    double* d[13] = {&r.t_s, &r.position_m[0], &r.position_m[1], &r.position_m[2], &r.velocity_m_per_s[0],
                     &r.velocity_m_per_s[1], &r.velocity_m_per_s[2], nullptr, nullptr, &r.heat,
                     &r.force_n[0], &r.force_n[1], &r.force_n[2]};
    const char* s = line.c_str();
    for (int i = 0; i < 13; ++i) {
      const std::string column = "column " + std::to_string(i + 1);
      char* stop = nullptr;
      errno = 0;
      if (i == 7 || i == 8) {
        const unsigned long v = std::strtoul(s, &stop, 10);
        if (stop == s || errno == ERANGE || v > 0xffffffffUL || *s == '-')
          return fail(line_no, column + ": expected an unsigned integer");
        (i == 7 ? r.buttons : r.flags) = uint32_t(v);
      } else {
        *d[i] = std::strtod(s, &stop);
        // ERANGE and isfinite refuse 1e400, inf and nan alike: a replayed state is finite.
        if (stop == s || errno == ERANGE || !std::isfinite(*d[i]))
          return fail(line_no, column + ": expected a finite number");
      }
      s = stop;
      if (i < 12) {
        if (*s != ',') return fail(line_no, "expected 13 comma-separated columns");
        ++s;
      } else if (*s != '\0') {
        return fail(line_no, "unexpected text after the 13th column");
      }
    }
    if (!t.rows.empty() && r.t_s < t.rows.back().t_s) return fail(line_no, "times must be finite and must not decrease");
    if (t.rows.size() >= max_rows) return fail(line_no, "more than " + std::to_string(max_rows) + " rows");
    t.rows.push_back(r);
  }
  if (!header) return fail(line_no, "no column header line");
  if (t.rows.empty()) return fail(line_no, "no samples");
  if (out) *out = std::move(t);
  return true;
}

// [main] Reads a trace (a regular file of at most MAX_BYTES); on the first problem false
// with *error = "file:line: reason" (or "file: reason" when it cannot be read at all).
inline bool read_trace(const std::string& path, Trace* out, std::string* error) {
  std::string text;
  if (!files::read_text_file(path, MAX_BYTES, "a device trace", &text, error)) return false;
  return parse_trace_text(text, path, out, error);
}

// Wraps a device and records its stream: every read_state adds a row, and the force
// written next fills that row's force. Rows live in a buffer allocated up front, so the
// haptic thread never allocates; rows past the capacity are counted as dropped.
// Design: recording is a wrapper (the host, or a test, puts it between the servo loop
// and the real device) rather than a "record_from" parameter of the replay plugin,
// because only the host can create and own the recorded device.
// The recorder always offers the emergency stop (sb.device.emergency_stop.v1): it zeroes
// the latest row's force, records zero for every later write, sends zero to the device,
// and passes the stop on to the device when it has one.
class TraceRecorder final : public IDevice, public IEmergencyStop {
 public:
  // inner outlives the recorder; the recorder does not destroy it.
  TraceRecorder(IDevice* inner, std::string device_id, size_t capacity)
      : inner_(inner), id_(std::move(device_id)), rows_(std::min(capacity, MAX_ROWS)) {}

  // [main, after close or stop] The recorded trace.
  Trace trace() const {
    Trace t;
    t.device = id_;
    t.has_workspace = has_ws_;
    for (int i = 0; i < 3; ++i) {
      t.workspace_min_m[i] = caps_.workspace_min_m[i];
      t.workspace_max_m[i] = caps_.workspace_max_m[i];
    }
    t.rows.assign(rows_.begin(), rows_.begin() + long(count_.load()));
    return t;
  }
  size_t dropped() const { return dropped_; }

  void destroy() noexcept override {}  // owned by whoever made it
  void* query_interface(const char* id) noexcept override {
    if (id && std::strcmp(id, SB_INTERFACE_EMERGENCY_STOP) == 0) return static_cast<IEmergencyStop*>(this);
    return inner_->query_interface(id);
  }
  IParameters* parameters() noexcept override { return inner_->parameters(); }
  int32_t capabilities(SbDeviceCaps* caps) noexcept override { return inner_->capabilities(caps); }
  int32_t open() noexcept override {
    count_ = 0;
    dropped_ = 0;
    estop_.store(false);
    const int32_t rc = inner_->open();
    inner_stop_ = rc == SB_OK ? static_cast<IEmergencyStop*>(inner_->query_interface(SB_INTERFACE_EMERGENCY_STOP))
                              : nullptr;
    caps_ = SbDeviceCaps{};
    caps_.struct_size = sizeof caps_;
    has_ws_ = rc == SB_OK && inner_->capabilities(&caps_) == SB_OK;
    return rc;
  }
  void close() noexcept override { inner_->close(); }
  void set_output_enabled(uint32_t enabled) noexcept override { inner_->set_output_enabled(enabled); }
  int32_t read_state(double t_s, SbDeviceState* out) noexcept override {
    const int32_t rc = inner_->read_state(t_s, out);
    if (rc != SB_OK) return rc;
    const size_t n = count_.load();
    if (n < rows_.size()) {
      TraceRow& r = rows_[n];
      r = TraceRow{};
      r.t_s = out->t_s;
      for (int i = 0; i < 3; ++i) {
        r.position_m[i] = out->position_m[i];
        r.velocity_m_per_s[i] = out->velocity_m_per_s[i];
      }
      r.buttons = out->buttons;
      r.flags = out->flags;
      r.heat = out->heat;
      count_.store(n + 1);
    } else {
      ++dropped_;
    }
    return rc;
  }
  int32_t write_force(const SbForce* force) noexcept override {
    if (!force || force->struct_size < sizeof(SbForce)) return inner_->write_force(force);
    SbForce f = *force;
    if (estop_.load()) f.force_n[0] = f.force_n[1] = f.force_n[2] = 0.0;
    const size_t n = count_.load();
    if (n > 0 && n <= rows_.size()) {
      for (int i = 0; i < 3; ++i) rows_[n - 1].force_n[i] = f.force_n[i];
      // A stop that came between the check and the stores above zeroed the row first:
      // the row must end at zero, as the device does.
      if (estop_.load()) rows_[n - 1].force_n[0] = rows_[n - 1].force_n[1] = rows_[n - 1].force_n[2] = 0.0;
    }
    return inner_->write_force(&f);
  }
  // [any, async-signal-safe] Only atomics, stores into the preallocated rows, and the
  // device's own emergency stop. While the process dies the haptic thread may still
  // write the same row; the order above makes the zero its last value.
  void emergency_stop() noexcept override {
    estop_.store(true);
    const size_t n = count_.load();
    if (n > 0 && n <= rows_.size()) rows_[n - 1].force_n[0] = rows_[n - 1].force_n[1] = rows_[n - 1].force_n[2] = 0.0;
    if (inner_stop_) inner_stop_->emergency_stop();
  }
  int32_t start_servo(IServoCallback* cb) noexcept override { return inner_->start_servo(cb); }
  void stop_servo() noexcept override { inner_->stop_servo(); }

 private:
  IDevice* inner_;
  std::string id_;
  std::vector<TraceRow> rows_;
  std::atomic<size_t> count_{0};  // rows filled; read by emergency_stop from any thread
  size_t dropped_ = 0;
  std::atomic<bool> estop_{false};
  IEmergencyStop* inner_stop_ = nullptr;  // the device's own, looked up at open()
  SbDeviceCaps caps_{};
  bool has_ws_ = false;
};

}  // namespace sb::trace
