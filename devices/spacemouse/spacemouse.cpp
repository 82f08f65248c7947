// spacemouse: a 3Dconnexion SpaceMouse / SpaceNavigator over hidapi (hidraw) as a
// 3-D probe without force output.
//
// Supports:
//   - vendors 0x046d (Logitech-era 3Dconnexion) and 0x256f (3Dconnexion), usage page 1
//     usage 8 (multi-axis controller); the first match is opened
//   - two-report devices (id 1 translation, id 2 rotation) and single-report devices
//     (id 1, 13 bytes, translation + rotation); id 3 buttons (spacemouse_report.h)
//   - rate control (deflection = velocity, integrated and held inside the workspace)
//     or position control (deflection = position), param `control`
//   - dead zone and full-scale counts as params
// Limits:
//   - rotation: parsed, not delivered (SbDeviceState has no orientation)
//   - force output: none (dof_out 0); the host's forces are accepted and dropped
//   - real-time reads: hid_read_timeout(0) is a non-blocking read(2) on hidraw, but it
//     is a system call on the servo thread, not a guaranteed-bounded one
//   - hot-plug: unplugging flags the state FAULT; reopen the device to recover
#include <hidapi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <cwchar>
#include <string>

#include <shadowbench/shadowbench.h>

#include "spacemouse_report.h"

namespace {

enum Param : uint32_t { P_CONTROL, P_HALF_WIDTH, P_MAX_SPEED, P_FULL_SCALE, P_DEADZONE };
enum Control { RATE, POSITION };

constexpr unsigned short VENDORS[] = {0x046d, 0x256f};

class SpaceMouse final : public sb::IDevice {
 public:
  explicit SpaceMouse(sb::IHost* host)
      : host_(host),
        params_({sb::param_choice("control", "Control", "rate|position", RATE),
                 sb::param_double("half_width_m", "Workspace half width", 0.01, 1.0, 0.1, "m"),
                 sb::param_double("max_speed_m_per_s", "Speed at full deflection (rate)", 0.001, 2.0, 0.15, "m/s"),
                 sb::param_double("full_scale", "Full deflection", 50, 2000, 350),
                 sb::param_double("deadzone", "Dead zone", 0, 200, 15)}) {}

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
    const double h = params_.value(P_HALF_WIDTH);
    SbDeviceCaps c{};
    c.struct_size = sizeof c;
    c.dof_in = 3;
    c.button_count = 2;
    for (int i = 0; i < 3; ++i) {
      c.workspace_min_m[i] = -h;
      c.workspace_max_m[i] = h;
    }
    c.servo_rate_hz = 1000;
    *caps = c;
    return SB_OK;
  }

  int32_t open() noexcept override {
    return sb::guard(host_, "spacemouse open", [&]() -> int32_t {
      if (open_) return SB_ERR_STATE;
      if (hid_init() != 0) {
        log("spacemouse: hidapi could not initialise (hid_init failed)");
        return SB_ERR_DEVICE;
      }
      std::string path, product;
      hid_device_info* list = hid_enumerate(0, 0);
      for (hid_device_info* d = list; d && path.empty(); d = d->next) {
        const bool vendor = std::find(std::begin(VENDORS), std::end(VENDORS), d->vendor_id) != std::end(VENDORS);
        if (vendor && d->usage_page == 1 && d->usage == 8 && d->path) {
          path = d->path;
          if (d->product_string) {
            char b[256];
            std::snprintf(b, sizeof b, "%ls", d->product_string);
            product = b;
          }
        }
      }
      hid_free_enumeration(list);
      if (path.empty()) {
        log("spacemouse: no SpaceMouse found (looked for HID devices with vendor 0x046d or 0x256f, "
            "usage page 1, usage 8: a multi-axis controller); check that it is plugged in and that "
            "/dev/hidraw* is readable by this user (a udev rule)");
        return SB_ERR_DEVICE;
      }
      dev_ = hid_open_path(path.c_str());
      if (!dev_) {
        char b[512];
        std::snprintf(b, sizeof b, "spacemouse: found %s at %s but could not open it: %ls", product.c_str(),
                      path.c_str(), hid_error(nullptr));
        log(b);
        return SB_ERR_DEVICE;
      }
      hid_set_nonblocking(dev_, 1);
      axes_ = sb::spacemouse::Axes{};
      for (double& p : pos_) p = 0;
      have_t_ = false;
      fault_ = false;
      open_ = true;
      return SB_OK;
    });
  }

  void close() noexcept override {
    if (!open_) return;
    hid_close(dev_);
    dev_ = nullptr;
    open_ = false;
  }
  void set_output_enabled(uint32_t) noexcept override {}

  int32_t read_state(double t_s, SbDeviceState* out) noexcept override {
    if (!out) return SB_ERR_INVALID_ARGUMENT;
    if (out->struct_size < sizeof(SbDeviceState)) return SB_ERR_SIZE;
    if (!open_) return SB_ERR_STATE;
    // Drain what arrived since the last tick (a few reports at most at ~125 Hz).
    uint8_t buf[64];
    for (int i = 0; i < 16 && !fault_; ++i) {
      const int n = hid_read_timeout(dev_, buf, sizeof buf, 0);
      if (n < 0) fault_ = true;  // unplugged or an I/O error
      if (n <= 0) break;
      sb::spacemouse::parse_report(buf, size_t(n), &axes_);
    }
    const double h = params_.value(P_HALF_WIDTH);
    double a[3];
    sb::spacemouse::to_device_axes(axes_.translation, params_.value(P_FULL_SCALE), params_.value(P_DEADZONE), a);
    const double dt = have_t_ ? std::clamp(t_s - last_t_, 0.0, 0.1) : 0.0;
    SbDeviceState s{};
    s.struct_size = sizeof s;
    s.t_s = t_s;
    if (int(params_.value(P_CONTROL)) == RATE) {
      const double vmax = params_.value(P_MAX_SPEED);
      for (int i = 0; i < 3; ++i) {
        double v = a[i] * vmax;
        const double p = std::clamp(pos_[i] + v * dt, -h, h);
        if (p == h || p == -h) v = 0;  // held at the workspace wall
        pos_[i] = p;
        s.velocity_m_per_s[i] = v;
      }
    } else {
      for (int i = 0; i < 3; ++i) {
        const double p = a[i] * h;
        s.velocity_m_per_s[i] = dt > 0 ? (p - pos_[i]) / dt : 0.0;
        pos_[i] = p;
      }
    }
    for (int i = 0; i < 3; ++i) s.position_m[i] = pos_[i];
    s.buttons = axes_.buttons;
    s.heat = -1;
    s.flags = fault_ ? uint32_t(SB_STATE_FAULT) : uint32_t(SB_STATE_VALID);
    last_t_ = t_s;
    have_t_ = true;
    *out = s;
    return SB_OK;
  }
  int32_t write_force(const SbForce* force) noexcept override {
    if (!force) return SB_ERR_INVALID_ARGUMENT;
    return force->struct_size < sizeof(SbForce) ? SB_ERR_SIZE : SB_OK;
  }
  int32_t start_servo(sb::IServoCallback*) noexcept override { return SB_ERR_UNSUPPORTED; }
  void stop_servo() noexcept override {}

 private:
  void log(const std::string& m) {
    if (host_) host_->log(SB_LOG_ERROR, m.c_str());
  }

  sb::IHost* host_;
  sb::ParamTable params_;
  bool open_ = false;
  hid_device* dev_ = nullptr;
  // Haptic thread only while open.
  sb::spacemouse::Axes axes_;
  double pos_[3] = {0, 0, 0};
  double last_t_ = 0;
  bool have_t_ = false, fault_ = false;
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_DEVICE, "spacemouse", "SpaceMouse", "1.0.0",
                  "3Dconnexion SpaceMouse / SpaceNavigator over hidapi as a rate or position controller, no force.",
                  sb::create_instance<SpaceMouse>);
