// replay: plays a recorded device trace (trace.h, docs/DEVICES.md) back as a device,
// deterministically: the state at servo time t depends only on t, the trace and the
// parameters, never on the wall clock.
//
// Supports:
//   - position, velocity, buttons, state flags and heat as recorded
//   - speed (velocity scaled with it), seek (start offset into the trace), loop
//   - sample-and-hold: at playback time tau the latest row with t <= tau, so a replay
//     at speed 1 on the recorded tick times reproduces the recorded states exactly
//   - workspace from the trace's "# workspace_m" line (else the recorded positions' box)
//   - trace errors name file:line and the reason; open() fails, never a crash
//   - recording any device: trace.h's TraceRecorder wraps it (a wrapper, not a
//     parameter here, because only the host can create the recorded device)
// Limits:
//   - force output: forces sent to a replay are accepted and dropped (nothing moves);
//     wrap the replay in a TraceRecorder to record them
//   - emergency stop (sb.device.emergency_stop.v1): not offered, as there is no force
//     to stop; a TraceRecorder around the replay offers it and records the zero
//   - interpolation between rows (hold only, for exact round trips)
#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include <shadowbench/shadowbench.h>

#include "trace.h"

namespace {

enum Param : uint32_t { P_FILE, P_SPEED, P_SEEK, P_LOOP };

class Replay final : public sb::IDevice {
 public:
  explicit Replay(sb::IHost* host)
      : host_(host),
        params_({sb::param_string("file", "Trace file", ""),
                 sb::param_double("speed", "Playback speed", 0.01, 100.0, 1.0),
                 sb::param_double("seek_s", "Start at", 0.0, 1e7, 0.0, "s"),
                 sb::param_bool("loop", "Loop", false)}) {}

  void destroy() noexcept override {
    if (open_) close();
    delete this;
  }
  void* query_interface(const char* id) noexcept override {
    return (id && std::strcmp(id, SB_INTERFACE_DEVICE) == 0) ? static_cast<sb::IDevice*>(this) : nullptr;
  }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t capabilities(SbDeviceCaps* caps) noexcept override {
    if (!caps) return SB_ERR_INVALID_ARGUMENT;
    if (caps->struct_size < sizeof(SbDeviceCaps)) return SB_ERR_SIZE;
    SbDeviceCaps c{};
    c.struct_size = sizeof c;
    c.flags = 0;
    c.dof_in = 3;
    c.dof_out = 0;
    c.button_count = 32;
    for (int i = 0; i < 3; ++i) {
      c.workspace_min_m[i] = ws_min_[i];
      c.workspace_max_m[i] = ws_max_[i];
    }
    c.servo_rate_hz = 1000;
    *caps = c;
    return SB_OK;
  }

  int32_t open() noexcept override {
    return sb::guard(host_, "replay open", [&]() -> int32_t {
      if (open_) return SB_ERR_STATE;
      const std::string& file = params_.text(P_FILE);
      if (file.empty()) {
        log("replay: no trace file (set the 'file' parameter)");
        return SB_ERR_INVALID_ARGUMENT;
      }
      sb::trace::Trace t;
      std::string error;
      if (!sb::trace::read_trace(file, &t, &error)) {
        log("replay: " + error);
        return SB_ERR_IO;
      }
      trace_ = std::move(t);
      workspace_from_trace();
      speed_ = params_.value(P_SPEED);
      seek_ = params_.value(P_SEEK);
      loop_ = params_.value(P_LOOP) != 0;
      const auto& rows = trace_.rows;
      const double span = rows.back().t_s - rows.front().t_s;
      // One mean tick past the last row, so a loop does not show the last row twice.
      period_ = rows.size() > 1 ? span + span / double(rows.size() - 1) : 0.0;
      have_start_ = false;
      cursor_ = 0;
      open_ = true;
      return SB_OK;
    });
  }
  void close() noexcept override { open_ = false; }
  void set_output_enabled(uint32_t) noexcept override {}

  int32_t read_state(double t_s, SbDeviceState* out) noexcept override {
    if (!out) return SB_ERR_INVALID_ARGUMENT;
    if (out->struct_size < sizeof(SbDeviceState)) return SB_ERR_SIZE;
    if (!open_ || !std::isfinite(t_s)) return SB_ERR_STATE;
    if (!have_start_) {
      start_t_ = t_s;
      have_start_ = true;
    }
    const auto& rows = trace_.rows;
    const double t0 = rows.front().t_s;
    double rel = seek_ + speed_ * (t_s - start_t_);  // playback time from the first row
    if (loop_ && period_ > 0) rel = std::fmod(std::max(0.0, rel), period_);
    const double tau = t0 + rel;
    // The latest row at or before tau; the cursor makes the usual forward step O(1).
    if (cursor_ >= rows.size() || rows[cursor_].t_s > tau) cursor_ = 0;
    while (cursor_ + 1 < rows.size() && rows[cursor_ + 1].t_s <= tau) ++cursor_;
    const sb::trace::TraceRow& r = rows[cursor_];
    SbDeviceState s{};
    s.struct_size = sizeof s;
    s.flags = r.flags;
    s.t_s = t_s;
    for (int i = 0; i < 3; ++i) {
      s.position_m[i] = r.position_m[i];
      s.velocity_m_per_s[i] = speed_ == 1.0 ? r.velocity_m_per_s[i] : r.velocity_m_per_s[i] * speed_;
    }
    s.buttons = r.buttons;
    s.heat = r.heat;
    *out = s;
    return SB_OK;
  }
  int32_t write_force(const SbForce* force) noexcept override {
    if (!force) return SB_ERR_INVALID_ARGUMENT;
    if (force->struct_size < sizeof(SbForce)) return SB_ERR_SIZE;
    return open_ ? SB_OK : SB_ERR_STATE;
  }
  int32_t start_servo(sb::IServoCallback*) noexcept override { return SB_ERR_UNSUPPORTED; }
  void stop_servo() noexcept override {}

 private:
  void workspace_from_trace() {
    if (trace_.has_workspace) {
      for (int i = 0; i < 3; ++i) {
        ws_min_[i] = trace_.workspace_min_m[i];
        ws_max_[i] = trace_.workspace_max_m[i];
      }
      return;
    }
    for (int i = 0; i < 3; ++i) ws_min_[i] = ws_max_[i] = trace_.rows.front().position_m[i];
    for (const auto& r : trace_.rows)
      for (int i = 0; i < 3; ++i) {
        ws_min_[i] = std::min(ws_min_[i], r.position_m[i]);
        ws_max_[i] = std::max(ws_max_[i], r.position_m[i]);
      }
    for (int i = 0; i < 3; ++i)  // a flat or still trace still gets a usable box
      if (ws_max_[i] - ws_min_[i] < 0.01) {
        const double c = 0.5 * (ws_min_[i] + ws_max_[i]);
        ws_min_[i] = c - 0.005;
        ws_max_[i] = c + 0.005;
      }
  }
  void log(const std::string& m) {
    if (host_) host_->log(SB_LOG_ERROR, m.c_str());
  }

  sb::IHost* host_;
  sb::ParamTable params_;
  bool open_ = false;
  sb::trace::Trace trace_;
  double ws_min_[3] = {-0.1, -0.1, -0.1}, ws_max_[3] = {0.1, 0.1, 0.1};
  double speed_ = 1, seek_ = 0, period_ = 0, start_t_ = 0;
  bool loop_ = false, have_start_ = false;
  size_t cursor_ = 0;
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_DEVICE, "replay", "Replay", "1.0.0",
                  "Plays a recorded device trace back deterministically (speed, seek, loop).", sb::create_instance<Replay>);
