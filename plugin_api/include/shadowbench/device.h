// Device plugins: haptic devices, pointers, recorded and simulated hands.
#pragma once

#include "abi.h"
#include "params.h"

#define SB_INTERFACE_DEVICE "sb.device.v1"

extern "C" {

enum SbDeviceFlags : uint32_t {
  SB_DEVICE_FORCE_OUTPUT = 1u << 0,       // write_force moves something
  SB_DEVICE_OWNS_SERVO_THREAD = 1u << 1,  // calls IServoCallback::tick from its own thread
  SB_DEVICE_REPORTS_HEAT = 1u << 2,       // SbDeviceState::heat is meaningful
  SB_DEVICE_USES_POINTER = 1u << 3,       // needs the host's sb.pointer.v1 service (a window)
};

// What a device can do, in SI units.
struct SbDeviceCaps {
  uint32_t struct_size;
  uint32_t flags;                   // SbDeviceFlags
  uint32_t dof_in;                  // tracked degrees of freedom
  uint32_t dof_out;                 // actuated degrees of freedom (0 for no force)
  uint32_t button_count;
  double max_force_n;               // nominal peak force [N]
  double continuous_force_n;        // force sustainable indefinitely [N]
  double max_stiffness_n_per_m;     // stiffest stable spring [N/m]
  double max_damping_n_s_per_m;     // [N s / m]
  double workspace_min_m[3];        // usable workspace box in device coordinates [m]
  double workspace_max_m[3];
  double servo_rate_hz;             // the rate the device wants to be served at
};
#define SB_DEVICE_CAPS_SIZE_1_0 112u

enum SbDeviceStateFlags : uint32_t {
  SB_STATE_VALID = 1u << 0,  // position and velocity are fresh
  SB_STATE_FAULT = 1u << 1,  // communication or hardware error; the host zeroes force
};

struct SbDeviceState {
  uint32_t struct_size;
  uint32_t flags;              // SbDeviceStateFlags
  double t_s;                  // the time this state was sampled, on the host's servo clock [s]
  double position_m[3];        // [m], device coordinates
  double velocity_m_per_s[3];  // [m/s]
  uint32_t buttons;            // bit i = button i down
  double heat;                 // 0 cool .. 1 at the thermal limit; < 0 when unknown
};
#define SB_DEVICE_STATE_SIZE_1_0 80u

struct SbForce {
  uint32_t struct_size;
  double force_n[3];  // [N], device coordinates
};
#define SB_FORCE_SIZE_1_0 32u

// The window pointer, for SB_SERVICE_POINTER.
struct SbPointerState {
  uint32_t struct_size;
  double x_px, y_px;            // cursor in window pixels, origin top left
  double width_px, height_px;   // window size
  double wheel;                 // accumulated wheel offset since start
  uint32_t buttons;             // bit 0 left, 1 right, 2 middle
  uint32_t modifiers;           // bit 0 shift, 1 ctrl, 2 alt
  uint32_t inside;              // 1 when the window has focus and the cursor is inside
};
#define SB_POINTER_STATE_SIZE_1_0 64u

}  // extern "C"

namespace sb {

// Implemented by the host for devices that own their servo thread.
class IServoCallback {
 public:
  // [haptic: the device's servo thread] Runs one host tick at time t_s (device clock);
  // the host calls read_state and write_force from inside it.
  virtual void tick(double t_s) noexcept = 0;

 protected:
  ~IServoCallback() = default;
};

// Lifetime: create -> open -> (read_state / write_force)* -> close -> destroy.
class IDevice {
 public:
  // [main & closed] Frees the instance; no call follows.
  virtual void destroy() noexcept = 0;
  // [main] An optional newer interface by id, or null.
  virtual void* query_interface(const char* id) noexcept = 0;
  // [main] The parameters, or null.
  virtual IParameters* parameters() noexcept = 0;
  // [main] Fills *caps; valid after open() (before open it may describe the model only).
  virtual int32_t capabilities(SbDeviceCaps* caps) noexcept = 0;
  // [main & closed] Opens the hardware; on failure logs why and returns an error, and
  // the host goes on without the device. Force output starts disabled.
  virtual int32_t open() noexcept = 0;
  // [main & open] The host has already zeroed the force and disabled output.
  virtual void close() noexcept = 0;
  // [main or haptic, open] Enables or disables force output; disabled means zero force.
  virtual void set_output_enabled(uint32_t enabled) noexcept = 0;
  // [haptic & open] The state at servo time t_s [s]. A simulated device advances its
  // physics to t_s (so lockstep runs are deterministic); real devices sample now and may
  // ignore t_s. Never blocks.
  virtual int32_t read_state(double t_s, SbDeviceState* out) noexcept = 0;
  // [haptic & open] The force to render until the next call; already filtered by the
  // host's safety filter. Never blocks.
  virtual int32_t write_force(const SbForce* force) noexcept = 0;
  // [main & open] Devices with SB_DEVICE_OWNS_SERVO_THREAD start calling cb->tick;
  // others return SB_ERR_UNSUPPORTED and are polled by the host's servo thread.
  virtual int32_t start_servo(IServoCallback* cb) noexcept = 0;
  // [main & open] Returns after the last cb->tick has finished.
  virtual void stop_servo() noexcept = 0;

 protected:
  ~IDevice() = default;
};

// Pointer service (SB_SERVICE_POINTER), offered when the host has a window.
class IPointer {
 public:
  // [any] The latest pointer state (lock-free copy).
  virtual int32_t get(SbPointerState* out) noexcept = 0;
  // [any] Asks the host to move the cursor (pseudo-haptics); applied on the next frame.
  virtual void warp(double x_px, double y_px) noexcept = 0;

 protected:
  ~IPointer() = default;
};

}  // namespace sb
