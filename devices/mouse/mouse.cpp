// mouse: the window's cursor as a probe, optionally with pseudo-haptics.
//
// Supports:
//   - 2-DOF position from the cursor, mapped onto a square workspace (half_width_m)
//   - depth (z) from ctrl+wheel (the plain wheel zooms the view)
//   - three buttons
//   - pseudo-haptics (param pseudo_haptics, thesis 3.4.3, Lecuyer): the force the mode
//     writes changes the control/display ratio (pseudo_haptics.h): the cursor slows
//     against resistance and stops at a collision (|F| >= stop_force_n); the device
//     moves the cursor through the host's IPointer::warp, as the thesis' Program 2 does
//     with SetCursorPos
//   - grid-constrained drawing (param grid_m > 0, thesis 3.4.3.2): the probe moves
//     along the nearest grid line
//   - emergency stop (sb.device.emergency_stop.v1): the force that slows the cursor is
//     taken as zero from then on, until the device is reopened
// Limits:
//   - real force output (none: pseudo-haptics only moves the cursor)
//   - no window (headless runs): open() fails with a sentence saying so
//   - a warp lands on the next frame, not the next tick: until it lands the driver
//     keeps measuring hand motion from the old cursor position (see read_state)
// With pseudo_haptics off and grid_m 0 it behaves exactly as before: position = cursor.
#include <algorithm>
#include <atomic>
#include <cmath>

#include <cstring>

#include <shadowbench/emergency_stop.h>
#include <shadowbench/shadowbench.h>

#include "pseudo_haptics.h"

namespace {

enum Param : uint32_t { HALF_WIDTH, WHEEL_STEP, PSEUDO, STOP_FORCE, GRID };

class Mouse final : public sb::IDevice, public sb::IEmergencyStop {
 public:
  explicit Mouse(sb::IHost* host)
      : host_(host),
        params_({sb::param_double("half_width_m", "Workspace half width", 0.01, 1, 0.1, "m"),
                 sb::param_double("wheel_step_m", "Depth per wheel step", 0.0005, 0.05, 0.005, "m"),
                 sb::param_bool("pseudo_haptics", "Pseudo-haptics (cursor slows on force)", false),
                 sb::param_double("stop_force_n", "Force that stops the cursor", 0.05, 20, 1.0, "N"),
                 sb::param_double("grid_m", "Drawing grid spacing (0: off)", 0, 0.1, 0, "m")}) {}

  void destroy() noexcept override { delete this; }
  void* query_interface(const char* id) noexcept override {
    if (id && std::strcmp(id, SB_INTERFACE_DEVICE) == 0) return static_cast<sb::IDevice*>(this);
    if (id && std::strcmp(id, SB_INTERFACE_EMERGENCY_STOP) == 0) return static_cast<sb::IEmergencyStop*>(this);
    return nullptr;
  }
  // [any, async-signal-safe] One atomic store; write_force renders zero from then on.
  void emergency_stop() noexcept override { estop_.store(true); }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t capabilities(SbDeviceCaps* caps) noexcept override {
    if (!caps || caps->struct_size < sizeof(SbDeviceCaps)) return SB_ERR_SIZE;
    const double h = params_.value(HALF_WIDTH);
    const bool pseudo = params_.value(PSEUDO) != 0;
    *caps = SbDeviceCaps{};
    caps->struct_size = sizeof(SbDeviceCaps);
    caps->flags = SB_DEVICE_USES_POINTER | (pseudo ? uint32_t(SB_DEVICE_FORCE_OUTPUT) : 0u);
    caps->dof_in = 3;
    caps->dof_out = pseudo ? 3 : 0;
    caps->button_count = 3;
    if (pseudo) {
      // The safety filter clamps at max_force_n, so a collision reaches the stop force.
      caps->max_force_n = caps->continuous_force_n = params_.value(STOP_FORCE);
      caps->max_stiffness_n_per_m = 10000;  // nothing physical to destabilise
      caps->max_damping_n_s_per_m = 100;
    }
    for (int i = 0; i < 3; ++i) {
      caps->workspace_min_m[i] = -h;
      caps->workspace_max_m[i] = h;
    }
    caps->servo_rate_hz = 1000;
    return SB_OK;
  }

  int32_t open() noexcept override {
    pointer_ = static_cast<sb::IPointer*>(host_->query_service(SB_SERVICE_POINTER));
    if (!pointer_) {
      host_->log(SB_LOG_ERROR,
                 "the mouse device needs a window and there is none (no sb.pointer.v1 service); "
                 "use --device simulated for headless runs");
      return SB_ERR_DEVICE;
    }
    have_last_ = false;
    warp_pending_ = false;
    for (double& f : force_) f = 0;
    estop_.store(false);
    return SB_OK;
  }
  void close() noexcept override { pointer_ = nullptr; }
  void set_output_enabled(uint32_t on) noexcept override { output_enabled_.store(on != 0); }

  int32_t read_state(double t_s, SbDeviceState* out) noexcept override {
    if (!out || out->struct_size < sizeof(SbDeviceState)) return SB_ERR_SIZE;
    SbPointerState p{};
    p.struct_size = sizeof p;
    if (!pointer_ || pointer_->get(&p) != SB_OK) return SB_ERR_STATE;
    const double h = params_.value(HALF_WIDTH);
    const double span = std::fmax(1.0, std::fmin(p.width_px, p.height_px));
    const double m_per_px = 2 * h / span;
    // Centre of the window is the workspace centre; y grows upwards in device space.
    double raw[3] = {(p.x_px - 0.5 * p.width_px) * m_per_px, (0.5 * p.height_px - p.y_px) * m_per_px,
                     p.wheel * params_.value(WHEEL_STEP)};
    for (double& v : raw) v = std::clamp(v, -h, h);
    double pos[3] = {raw[0], raw[1], raw[2]};

    const bool pseudo = params_.value(PSEUDO) != 0;
    const double grid = params_.value(GRID);
    if (pseudo || grid > 0) shape(raw, h, m_per_px, p, pos);

    *out = SbDeviceState{};
    out->struct_size = sizeof(SbDeviceState);
    out->flags = p.inside ? uint32_t(SB_STATE_VALID) : 0u;
    out->t_s = t_s;
    const double dt = t_s - last_t_;
    for (int i = 0; i < 3; ++i) {
      out->position_m[i] = pos[i];
      out->velocity_m_per_s[i] = (have_last_ && dt > 0) ? (pos[i] - last_[i]) / dt : 0.0;
      last_[i] = pos[i];
    }
    last_t_ = t_s;
    have_last_ = true;
    out->buttons = p.buttons;
    out->heat = -1;
    return SB_OK;
  }
  int32_t write_force(const SbForce* f) noexcept override {
    if (!f || f->struct_size < sizeof(SbForce)) return SB_ERR_SIZE;
    const bool on = output_enabled_.load(std::memory_order_relaxed) && !estop_.load();
    for (int i = 0; i < 3; ++i) force_[i] = (on && std::isfinite(f->force_n[i])) ? f->force_n[i] : 0.0;
    return SB_OK;
  }
  int32_t start_servo(sb::IServoCallback*) noexcept override { return SB_ERR_UNSUPPORTED; }
  void stop_servo() noexcept override {}

 private:
  // [haptic] The displayed probe: hand motion since the last tick, through the C/D ratio
  // the last force sets and the grid, added to the displayed position; then the cursor
  // is warped there (Program 2) so what the user sees is the probe.
  void shape(const double raw[3], double h, double m_per_px, const SbPointerState& p, double pos[3]) {
    if (!have_last_) {
      for (int i = 0; i < 3; ++i) display_[i] = last_raw_[i] = raw[i];
    }
    // Until the host applies a warp, the cursor still shows the hand's own position.
    // Once it lands (the cursor is nearer the warp target than the last reading), hand
    // motion is measured from the target.
    if (warp_pending_ && dist(raw, warp_to_) < dist(raw, last_raw_)) {
      for (int i = 0; i < 2; ++i) last_raw_[i] = warp_to_[i];
      warp_pending_ = false;
    }
    double step[3] = {raw[0] - last_raw_[0], raw[1] - last_raw_[1], raw[2] - last_raw_[2]};
    if (params_.value(PSEUDO) != 0) {
      double shaped[3];
      sb::pseudo_haptics::display_step(step, force_, params_.value(STOP_FORCE), shaped);
      for (int i = 0; i < 3; ++i) step[i] = shaped[i];
    }
    for (int i = 0; i < 3; ++i) {
      display_[i] = std::clamp(display_[i] + step[i], -h, h);
      last_raw_[i] = raw[i];
    }
    if (params_.value(GRID) > 0) {
      double g[2];
      sb::pseudo_haptics::grid_constrain(display_, params_.value(GRID), g);
      display_[0] = g[0];
      display_[1] = g[1];
    }
    for (int i = 0; i < 3; ++i) pos[i] = display_[i];
    // Program 2: move the cursor by the difference between shown and actual positions.
    if (std::fabs(display_[0] - raw[0]) > 0.5 * m_per_px || std::fabs(display_[1] - raw[1]) > 0.5 * m_per_px) {
      const double x_px = display_[0] / m_per_px + 0.5 * p.width_px;
      const double y_px = 0.5 * p.height_px - display_[1] / m_per_px;
      pointer_->warp(x_px, y_px);
      warp_to_[0] = display_[0];
      warp_to_[1] = display_[1];
      warp_to_[2] = raw[2];
      warp_pending_ = true;
    }
  }
  static double dist(const double a[3], const double b[3]) { return std::hypot(a[0] - b[0], a[1] - b[1]); }

  sb::IHost* host_;
  sb::ParamTable params_;
  sb::IPointer* pointer_ = nullptr;
  double last_[3] = {0, 0, 0};
  double last_t_ = 0;
  bool have_last_ = false;
  // Pseudo-haptics, haptic thread only.
  double display_[3] = {0, 0, 0}, last_raw_[3] = {0, 0, 0}, warp_to_[3] = {0, 0, 0};
  bool warp_pending_ = false;
  double force_[3] = {0, 0, 0};
  std::atomic<bool> output_enabled_{false};
  std::atomic<bool> estop_{false};  // emergency_stop() since open()
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_DEVICE, "mouse", "Mouse", "1.0.0",
                  "The window's cursor as a 3-DOF probe; pseudo-haptics through the control/display ratio.", sb::create_instance<Mouse>);
