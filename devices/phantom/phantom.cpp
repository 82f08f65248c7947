// phantom: SensAble / 3D Systems PHANToM Omni, Touch (and other HDAPI devices) through
// OpenHaptics HDAPI, loaded at run time with dlopen: no build-time dependency.
//
// Supports:
//   - 3-DOF position and velocity (HDAPI mm, mm/s -> m, m/s at the boundary)
//   - buttons (HD_CURRENT_BUTTONS, bit i = button i)
//   - 3-DOF force output (HD_CURRENT_FORCE, N), gated by hdEnable/hdDisable(HD_FORCE_OUTPUT)
//   - workspace from HD_USABLE_WORKSPACE_DIMENSIONS; nominal max / continuous force,
//     stiffness and damping limits (N/mm -> N/m)
//   - motor temperature (HD_MOTOR_TEMPERATURE, hottest motor) -> SbDeviceState::heat
//   - owns the servo thread: the HDAPI scheduler's callback runs the host's tick
//   - a device or communication error mid-run flags the state FAULT (sticky until the
//     device is reopened); the host then sends zero force, and the driver sends zero too
//   - shutdown order: zero force, disable output, stop scheduler, unschedule, disable device
//   - emergency stop (sb.device.emergency_stop.v1): a flag the scheduler's next frame
//     obeys (zero force from then on, until reopened). HDAPI calls are not
//     async-signal-safe and HD_CURRENT_FORCE may only be set inside a frame on the
//     scheduler thread, so the stop never calls libHD itself: the zero lands within one
//     servo frame (1 ms) while the scheduler runs. Caveat: when the scheduler thread is
//     the one that crashed, no further frame comes; the device keeps the last frame's
//     force until the process is gone and the driver stops it
// Limits:
//   - orientation (gimbal angles, HD_CURRENT_TRANSFORM): not read; SbDeviceState is 3-DOF
//   - torque output (6-DOF PHANToM Premium): not sent
//   - calibration procedure (hdUpdateCalibration): left to the vendor's tools
//   - several devices at once: one HDAPI device per process (the scheduler is global)
//   - the library is never dlclose()d (HDAPI keeps threads and state alive)
#include <dlfcn.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include <shadowbench/emergency_stop.h>
#include <shadowbench/shadowbench.h>

#include "hdapi.h"

namespace {

enum Param : uint32_t { P_LIBRARY, P_DEVICE_NAME };

constexpr const char* DEFAULT_LIBRARY = "libHD.so";
// Tried, in order, when the library parameter is left at its default.
constexpr const char* FALLBACK_LIBRARIES[] = {"libHD.so.3.4", "libHD.so.3.4.0", "libHD.so.3.5",
                                              "libHD.so.3.3", "libHD.so.3.0", "libHD.so.3"};

// The resolved entry points. Filled once per open(); the handle is never closed.
struct Hd {
  PFN_hdInitDevice hdInitDevice = nullptr;
  PFN_hdDisableDevice hdDisableDevice = nullptr;
  PFN_hdMakeCurrentDevice hdMakeCurrentDevice = nullptr;
  PFN_hdGetError hdGetError = nullptr;
  PFN_hdGetErrorString hdGetErrorString = nullptr;  // optional
  PFN_hdEnable hdEnable = nullptr;
  PFN_hdDisable hdDisable = nullptr;
  PFN_hdStartScheduler hdStartScheduler = nullptr;
  PFN_hdStopScheduler hdStopScheduler = nullptr;
  PFN_hdScheduleAsynchronous hdScheduleAsynchronous = nullptr;
  PFN_hdUnschedule hdUnschedule = nullptr;
  PFN_hdBeginFrame hdBeginFrame = nullptr;
  PFN_hdEndFrame hdEndFrame = nullptr;
  PFN_hdGetDoublev hdGetDoublev = nullptr;
  PFN_hdGetIntegerv hdGetIntegerv = nullptr;
  PFN_hdSetDoublev hdSetDoublev = nullptr;
};

const char* hd_error_name(HDerror e) {
  switch (e) {
    case HD_SUCCESS: return "HD_SUCCESS";
    case HD_DEVICE_FAULT: return "HD_DEVICE_FAULT";
    case HD_COMM_ERROR: return "HD_COMM_ERROR";
    case HD_COMM_CONFIG_ERROR: return "HD_COMM_CONFIG_ERROR";
    default: return "HD error";
  }
}

class Phantom final : public sb::IDevice, public sb::IEmergencyStop {
 public:
  explicit Phantom(sb::IHost* host)
      : host_(host),
        params_({sb::param_string("library", "HDAPI library", DEFAULT_LIBRARY),
                 sb::param_string("device_name", "Device name (Touch Setup; empty: default)", "")}) {}

  // [SECTION] IDevice

  void destroy() noexcept override {
    if (open_) close();
    delete this;
  }
  void* query_interface(const char* id) noexcept override {
    if (id && std::strcmp(id, SB_INTERFACE_DEVICE) == 0) return static_cast<sb::IDevice*>(this);
    if (id && std::strcmp(id, SB_INTERFACE_EMERGENCY_STOP) == 0) return static_cast<sb::IEmergencyStop*>(this);
    return nullptr;
  }
  // [any, async-signal-safe] One atomic store, no libHD call (see the checklist above).
  void emergency_stop() noexcept override { estop_.store(true); }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t capabilities(SbDeviceCaps* caps) noexcept override {
    if (!caps) return SB_ERR_INVALID_ARGUMENT;
    if (caps->struct_size < sizeof(SbDeviceCaps)) return SB_ERR_SIZE;
    *caps = caps_;  // before open(): a PHANToM Omni's published figures
    return SB_OK;
  }

  int32_t open() noexcept override {
    return sb::guard(host_, "phantom open", [&]() -> int32_t {
      if (open_) return SB_ERR_STATE;
      if (!load_library()) return SB_ERR_DEVICE;
      const std::string& name = params_.text(P_DEVICE_NAME);
      hhd_ = hd_.hdInitDevice(name.empty() ? nullptr : name.c_str());
      HDErrorInfo err = hd_.hdGetError();
      if (err.errorCode != HD_SUCCESS || hhd_ == HD_INVALID_HANDLE) {
        log_hd_error("could not initialise the haptic device", err);
        hhd_ = HD_INVALID_HANDLE;
        return SB_ERR_DEVICE;
      }
      hd_.hdMakeCurrentDevice(hhd_);
      hd_.hdDisable(HD_FORCE_OUTPUT);  // force output starts disabled (device.h)
      read_caps();
      err = hd_.hdGetError();
      if (err.errorCode != HD_SUCCESS) {
        log_hd_error("could not read the device's workspace and limits", err);
        hd_.hdDisableDevice(hhd_);
        hhd_ = HD_INVALID_HANDLE;
        return SB_ERR_DEVICE;
      }
      fault_.store(false);
      fault_code_.store(HD_SUCCESS);
      output_enabled_.store(false);
      estop_.store(false);
      open_ = true;
      return SB_OK;
    });
  }

  void close() noexcept override {
    if (!open_) return;
    stop_servo();
    hd_.hdDisable(HD_FORCE_OUTPUT);
    hd_.hdDisableDevice(hhd_);
    hhd_ = HD_INVALID_HANDLE;
    const HDerror code = fault_code_.load();
    if (code != HD_SUCCESS && host_) {
      char msg[256];
      std::snprintf(msg, sizeof msg, "phantom: the device reported %s (0x%04x) during the run; force was cut",
                    hd_error_name(code), code);
      host_->log(SB_LOG_WARN, msg);
    }
    open_ = false;
  }

  void set_output_enabled(uint32_t enabled) noexcept override {
    output_enabled_.store(enabled != 0);
    if (!open_) return;
    if (enabled)
      hd_.hdEnable(HD_FORCE_OUTPUT);
    else
      hd_.hdDisable(HD_FORCE_OUTPUT);
  }

  // [haptic: the scheduler thread] The state latched at the start of this servo frame.
  int32_t read_state(double t_s, SbDeviceState* out) noexcept override {
    if (!out) return SB_ERR_INVALID_ARGUMENT;
    if (out->struct_size < sizeof(SbDeviceState)) return SB_ERR_SIZE;
    if (!open_) return SB_ERR_STATE;
    SbDeviceState s = frame_state_;
    s.t_s = t_s;
    *out = s;
    return SB_OK;
  }

  // [haptic: the scheduler thread, inside hdBeginFrame/hdEndFrame]
  int32_t write_force(const SbForce* force) noexcept override {
    if (!force) return SB_ERR_INVALID_ARGUMENT;
    if (force->struct_size < sizeof(SbForce)) return SB_ERR_SIZE;
    if (!open_) return SB_ERR_STATE;
    const bool send = output_enabled_.load(std::memory_order_relaxed) && !fault_.load(std::memory_order_relaxed) &&
                      !quit_.load(std::memory_order_relaxed) && !estop_.load();
    HDdouble f[3];
    for (int i = 0; i < 3; ++i) f[i] = (send && std::isfinite(force->force_n[i])) ? force->force_n[i] : 0.0;
    if (in_frame_) hd_.hdSetDoublev(HD_CURRENT_FORCE, f);  // HDAPI forces are already in N
    return SB_OK;
  }

  int32_t start_servo(sb::IServoCallback* cb) noexcept override {
    if (!cb) return SB_ERR_INVALID_ARGUMENT;
    if (!open_ || handle_ != 0) return SB_ERR_STATE;
    cb_ = cb;
    quit_.store(false);
    done_.store(false);
    t0_ = std::chrono::steady_clock::now();
    handle_ = hd_.hdScheduleAsynchronous(&Phantom::servo_callback, this, HD_MAX_SCHEDULER_PRIORITY);
    hd_.hdStartScheduler();
    const HDErrorInfo err = hd_.hdGetError();
    if (err.errorCode != HD_SUCCESS) {
      log_hd_error("could not start the servo scheduler", err);
      hd_.hdStopScheduler();
      if (handle_) hd_.hdUnschedule(handle_);
      handle_ = 0;
      cb_ = nullptr;
      return SB_ERR_DEVICE;
    }
    return SB_OK;
  }

  // [main] The callback writes zero force from now on; the scheduler stops after its
  // current frame (hdStopScheduler waits for it), then the callback is unscheduled.
  void stop_servo() noexcept override {
    if (handle_ == 0) return;
    quit_.store(true);
    hd_.hdStopScheduler();
    hd_.hdUnschedule(handle_);
    handle_ = 0;
    cb_ = nullptr;
  }

 private:
  // [SECTION] Library and caps

  bool load_library() {
    if (!hd_.hdInitDevice) {
      const std::string& lib = params_.text(P_LIBRARY);
      std::string errors;
      void* h = dlopen(lib.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (!h) errors = dlerror();
      if (!h && lib == DEFAULT_LIBRARY) {
        for (const char* alt : FALLBACK_LIBRARIES) {
          h = dlopen(alt, RTLD_NOW | RTLD_LOCAL);
          if (h) break;
        }
      }
      if (!h) {
        log("phantom: could not load the OpenHaptics HDAPI library '" + lib + "' (dlerror: " + errors +
            "); install OpenHaptics (3D Systems) and the Touch device driver, or set the 'library' "
            "parameter to the full path of libHD.so");
        return false;
      }
      // Deliberately never dlclose()d: HDAPI owns threads and global state.
      Hd hd;
      bool ok = true;
      auto need = [&](auto& fn, const char* name) {
        fn = reinterpret_cast<std::remove_reference_t<decltype(fn)>>(dlsym(h, name));
        if (!fn) {
          log("phantom: '" + lib + "' has no " + name + " (is it OpenHaptics HDAPI?)");
          ok = false;
        }
      };
      need(hd.hdInitDevice, "hdInitDevice");
      need(hd.hdDisableDevice, "hdDisableDevice");
      need(hd.hdMakeCurrentDevice, "hdMakeCurrentDevice");
      need(hd.hdGetError, "hdGetError");
      need(hd.hdEnable, "hdEnable");
      need(hd.hdDisable, "hdDisable");
      need(hd.hdStartScheduler, "hdStartScheduler");
      need(hd.hdStopScheduler, "hdStopScheduler");
      need(hd.hdScheduleAsynchronous, "hdScheduleAsynchronous");
      need(hd.hdUnschedule, "hdUnschedule");
      need(hd.hdBeginFrame, "hdBeginFrame");
      need(hd.hdEndFrame, "hdEndFrame");
      need(hd.hdGetDoublev, "hdGetDoublev");
      need(hd.hdGetIntegerv, "hdGetIntegerv");
      need(hd.hdSetDoublev, "hdSetDoublev");
      hd.hdGetErrorString = reinterpret_cast<PFN_hdGetErrorString>(dlsym(h, "hdGetErrorString"));
      if (!ok) return false;
      hd_ = hd;
    }
    return true;
  }

  // [main] Workspace and limits from the device, converted to SI.
  void read_caps() {
    SbDeviceCaps c = default_caps();
    HDdouble ws[6] = {0, 0, 0, 0, 0, 0};
    hd_.hdGetDoublev(HD_USABLE_WORKSPACE_DIMENSIONS, ws);
    for (int i = 0; i < 3; ++i) {
      c.workspace_min_m[i] = ws[i] * 1e-3;
      c.workspace_max_m[i] = ws[i + 3] * 1e-3;
    }
    HDdouble v = 0;
    hd_.hdGetDoublev(HD_NOMINAL_MAX_FORCE, &v);
    c.max_force_n = v;
    v = 0;
    hd_.hdGetDoublev(HD_NOMINAL_MAX_CONTINUOUS_FORCE, &v);
    c.continuous_force_n = v;
    v = 0;
    hd_.hdGetDoublev(HD_NOMINAL_MAX_STIFFNESS, &v);
    c.max_stiffness_n_per_m = v * 1e3;  // N/mm -> N/m
    v = 0;
    hd_.hdGetDoublev(HD_NOMINAL_MAX_DAMPING, &v);
    c.max_damping_n_s_per_m = v * 1e3;  // N s/mm -> N s/m
    caps_ = c;
  }

  // A PHANToM Omni's published figures, until the device says otherwise.
  static SbDeviceCaps default_caps() {
    SbDeviceCaps c{};
    c.struct_size = sizeof c;
    c.flags = SB_DEVICE_FORCE_OUTPUT | SB_DEVICE_OWNS_SERVO_THREAD | SB_DEVICE_REPORTS_HEAT;
    c.dof_in = 3;
    c.dof_out = 3;
    c.button_count = 2;
    c.max_force_n = 3.3;
    c.continuous_force_n = 0.88;
    c.max_stiffness_n_per_m = 1260;
    c.max_damping_n_s_per_m = 0;
    const double lo[3] = {-0.080, -0.060, -0.035}, hi[3] = {0.080, 0.060, 0.035};  // 160x120x70 mm
    for (int i = 0; i < 3; ++i) {
      c.workspace_min_m[i] = lo[i];
      c.workspace_max_m[i] = hi[i];
    }
    c.servo_rate_hz = 1000;
    return c;
  }

  // [SECTION] Servo

  static HDCallbackCode servo_callback(void* self) { return static_cast<Phantom*>(self)->servo_frame(); }

  // [haptic: the HDAPI scheduler thread] One frame: latch the state, run the host's tick
  // (which reads it and writes the force), end the frame; any error flags FAULT.
  HDCallbackCode servo_frame() {
    hd_.hdBeginFrame(hhd_);
    in_frame_ = true;
    SbDeviceState s{};
    s.struct_size = sizeof s;
    HDdouble p[3] = {0, 0, 0}, v[3] = {0, 0, 0}, temp[6] = {-1, -1, -1, -1, -1, -1};
    HDint buttons = 0;
    hd_.hdGetDoublev(HD_CURRENT_POSITION, p);
    hd_.hdGetDoublev(HD_CURRENT_VELOCITY, v);
    hd_.hdGetIntegerv(HD_CURRENT_BUTTONS, &buttons);
    hd_.hdGetDoublev(HD_MOTOR_TEMPERATURE, temp);
    note_error(hd_.hdGetError());
    for (int i = 0; i < 3; ++i) {
      s.position_m[i] = p[i] * 1e-3;
      s.velocity_m_per_s[i] = v[i] * 1e-3;
    }
    s.buttons = uint32_t(buttons);
    s.heat = std::max({temp[0], temp[1], temp[2], temp[3], temp[4], temp[5]});
    s.flags = fault_.load(std::memory_order_relaxed) ? uint32_t(SB_STATE_FAULT) : uint32_t(SB_STATE_VALID);
    frame_state_ = s;

    const bool quitting = quit_.load(std::memory_order_acquire);
    if (quitting || estop_.load()) {
      const HDdouble zero[3] = {0, 0, 0};
      hd_.hdSetDoublev(HD_CURRENT_FORCE, zero);
    } else if (cb_) {
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
      cb_->tick(t);
    }
    in_frame_ = false;
    hd_.hdEndFrame(hhd_);
    note_error(hd_.hdGetError());
    return quitting ? HD_CALLBACK_DONE : HD_CALLBACK_CONTINUE;
  }

  // [haptic] A failed call mid-run: sticky FAULT, and zero force from now on.
  void note_error(const HDErrorInfo& e) {
    if (e.errorCode == HD_SUCCESS) return;
    if (!fault_.exchange(true)) fault_code_.store(e.errorCode);
    const HDdouble zero[3] = {0, 0, 0};
    if (in_frame_) hd_.hdSetDoublev(HD_CURRENT_FORCE, zero);
  }

  // [SECTION] Logging (main thread only)

  void log(const std::string& msg) {
    if (host_) host_->log(SB_LOG_ERROR, msg.c_str());
  }
  void log_hd_error(const char* what, const HDErrorInfo& e) {
    char msg[512];
    const char* text = hd_.hdGetErrorString ? hd_.hdGetErrorString(e.errorCode) : nullptr;
    std::snprintf(msg, sizeof msg, "phantom: %s: %s (0x%04x, internal %d)%s%s", what, hd_error_name(e.errorCode),
                  e.errorCode, e.internalErrorCode, text ? ": " : "", text ? text : "");
    log(msg);
  }

  sb::IHost* host_;
  sb::ParamTable params_;
  Hd hd_;
  SbDeviceCaps caps_ = default_caps();
  HHD hhd_ = HD_INVALID_HANDLE;
  bool open_ = false;
  HDSchedulerHandle handle_ = 0;
  sb::IServoCallback* cb_ = nullptr;
  std::chrono::steady_clock::time_point t0_{};
  // Scheduler thread only.
  SbDeviceState frame_state_{};
  bool in_frame_ = false;
  // Shared between main and the scheduler thread.
  std::atomic<bool> output_enabled_{false};
  std::atomic<bool> fault_{false};
  std::atomic<HDerror> fault_code_{HD_SUCCESS};
  std::atomic<bool> quit_{false};
  std::atomic<bool> done_{false};
  std::atomic<bool> estop_{false};  // emergency_stop() since open(): zero in every frame
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_DEVICE, "phantom", "PHANToM (OpenHaptics)", "1.0.0",
                  "SensAble / 3D Systems PHANToM Omni and Touch through OpenHaptics HDAPI (loaded at run time).",
                  sb::create_instance<Phantom>);
