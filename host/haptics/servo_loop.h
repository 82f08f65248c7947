// The haptic servo loop: device -> calibration -> mode -> safety filter -> device, on its
// own thread (or the device's, for SB_DEVICE_OWNS_SERVO_THREAD), at the servo rate.
//
// Two ways to run (RunKind):
//  - RealTime: absolute deadlines on CLOCK_MONOTONIC (clock_nanosleep TIMER_ABSTIME, then
//    a short spin), for interactive use. Servo time is wall time since start().
//  - Lockstep: run_ticks(n) from main makes the servo thread run n ticks at servo time
//    t = k / rate_hz and returns when they are done. Same inputs -> same forces and events.
//
// The haptic thread never allocates, takes a lock, logs or does I/O: the event queue, the
// timing buffer and the probe snapshot are preallocated, and requests from main (mode,
// device, calibration) are handed over through atomics and applied between ticks.
// The view centre (set_view_centre) is a translation of shadow space: the probe's shadow
// position is the calibrated device position plus the centre, so the hand follows the
// camera when a mode moves the screen centre (thesis 4.5.1: graphics and haptics in
// tandem). Velocities and forces are unchanged by it.
// Shutdown order (stop()): zero force, disable output, stop the loop; then the caller
// deactivates the mode and closes the device.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include <shadowbench/device.h>
#include <shadowbench/events.h>
#include <shadowbench/mode.h>

#include "calibration.h"
#include "core/padded_struct.h"
#include "realtime_thread.h"
#include "safety_filter.h"
#include "spsc_queue.h"

namespace sb::core {
class ShadowFrameExchange;
}

namespace sb::haptics {

struct ServoConfig {
  double rate_hz = 1000.0;          // servo rate when the device does not say [Hz]; 0 = use caps
  double tick_budget_us = 1000.0;   // a mode call longer than this is an overrun [us]
  double spin_us = 50.0;            // RealTime: busy-wait this long before each deadline [us]
  uint32_t stats_capacity = 1u << 18;  // tick times kept for stats() (the latest ones)
  uint32_t event_capacity = 4096;      // events buffered between drains
  SafetyParams safety;              // max/continuous force and period come from the device
  // The host's force cap [N]: the filter's limit is min(device max, cap). Non-finite or
  // <= 0 means DEFAULT_FORCE_CAP_N; never above ABSOLUTE_FORCE_CAP_N (safety_filter.h).
  double force_cap_n = DEFAULT_FORCE_CAP_N;
  // How long a request from main (mode, device, calibration, re-arm) waits for a haptic
  // thread that ticks on its own before it gives up [ms].
  uint32_t request_timeout_ms = 2000;
  // RealTime: what the servo thread asks for (SCHED_FIFO, locked memory, its own core);
  // what it got is servo_scheduling().
  RealtimeRequest realtime;
  // A device whose reads keep failing this long is dropped [s]: read_state returned an
  // error, or a state flagged SB_STATE_FAULT or VALID with non-finite values, or a read
  // longer than the tick budget, on every tick for device_fail_s of servo time (or, in
  // lockstep, device_fail_s of wall time spent blocked in those reads). A state that is
  // merely not VALID (the mouse outside the window) is no failure.
  double device_fail_s = 1.0;
  // RealTime, or a device's own servo thread: a tick stuck inside the device's read_state
  // or the mode's tick for this long is a hang [ms]. A watchdog thread then commands zero
  // force at once through every guarded device's emergency stop (crash_guard.h), without
  // waiting for the tick, which may never return; if it does, the mode (or the device) it
  // was stuck in fails. 0: no watchdog. Lockstep runs have none: no hand waits on them,
  // and a slow machine must not change what a scripted run computes.
  double hang_ms = 250.0;
};

enum class RunKind { RealTime, Lockstep };

// Whole-tick durations over the latest stats_capacity ticks [us]; max over all ticks.
struct TickStats {
  uint64_t ticks = 0;
  double median_us = 0, p99_us = 0, p999_us = 0, max_us = 0;
};

// The latest tick as the main thread sees it (a seqlock copy).
struct ProbeSnapshot {
  uint64_t tick_index = 0;
  double t_s = 0;             // servo time [s]
  double position[3] = {};    // shadow space [su]
  double velocity[3] = {};    // [su/s]
  double force_n[3] = {};     // after the safety filter, device axes [N]
  uint32_t buttons = 0;
  bool valid = false;         // the device reported a valid state that tick
};

class ServoLoop {
 public:
  // [main] frames outlives the loop. Preallocates everything the haptic thread uses.
  explicit ServoLoop(core::ShadowFrameExchange& frames, const ServoConfig& config = {});
  // [main] Calls stop().
  ~ServoLoop();
  ServoLoop(const ServoLoop&) = delete;
  ServoLoop& operator=(const ServoLoop&) = delete;

  // [main] Uses an open device (or none: null). Reads its caps for the filter limits and
  // the rate; the old device gets zero force and output disabled; the caller closes it
  // once the hand-over is done. The filter is reset. Errors: the device's capabilities()
  // code; SB_ERR_INVALID_ARGUMENT for a force device whose declared limits are unusable
  // (device_limits_problem says why; the device is not used); SB_ERR_STATE in two cases,
  // told apart by requested_device() as set_mode's are:
  //  - refused (an earlier request is still pending): requested_device() != device; the
  //    loop never saw device and still holds the old one;
  //  - timed out: requested_device() == device; the haptic thread may take it at any time
  //    and may still be using the old one (its output is already disabled). The caller
  //    must keep both open and alive until request_pending() is false or the loop stopped.
  int32_t set_device(IDevice* device);
  // [main] The device of the latest accepted set_device (null at construction).
  IDevice* requested_device() const { return device_main_; }
  // [main] Ticks an active mode (or none: null) from the next tick on; returns true once
  // the haptic thread has let go of the old one. A different mode resets the filter
  // (clearing a latched fault); the same one again only re-engages it.
  // False in two cases, told apart by requested_mode():
  //  - refused (an earlier request is still pending): requested_mode() != mode; the loop
  //    never saw mode, the caller may deactivate and destroy it.
  //  - timed out: requested_mode() == mode; the haptic thread may take it at any time
  //    and may still be ticking the old one. The caller must keep both active and alive
  //    until request_pending() is false (then the loop holds requested_mode()).
  // abi_minor: the ABI minor the mode was built against; its ticks get views of that minor.
  bool set_mode(IMode* mode, uint16_t abi_minor = SB_ABI_MINOR);
  // [main] The mode of the latest accepted set_mode (null at construction).
  IMode* requested_mode() const { return mode_main_; }
  // [main] An accepted request the haptic thread has not applied yet.
  bool request_pending() const;
  // [main] Clears a latched safety fault (the user re-arms): the filter starts over,
  // gate and ramp first. False on a timeout or while an earlier request is pending.
  bool rearm();
  // [any] A non-finite force latched the filter's fault as of the latest tick.
  bool fault_latched() const { return c_faulted_.load(std::memory_order_relaxed); }
  // [any] The host's force cap in use [N] (config's force_cap_n after its limits).
  double force_cap_n() const { return force_cap_n_; }
  // [main] Applied between ticks; false if invalid (calibration_valid) or on a timeout.
  bool set_calibration(const Calibration& calibration);
  // [main] The shadow point the device's workspace centre maps to [su] (3 doubles):
  // probe = calibrated position + centre from the next tick on. Never waits: three
  // atomics under a sequence number, adopted by the haptic thread at the start of a tick.
  // False (centre unchanged) for null or non-finite input.
  bool set_view_centre(const double* centre_su);
  // [main] The centre last set (origin at construction) [su].
  void view_centre(double* out_su) const;
  // [main] Overrun threshold for the mode call [us]; takes effect on the next tick.
  void set_tick_budget_us(double budget_us);

  // [main & stopped] Resets servo time and the filter, enables output and starts ticking.
  // Lockstep with a device that owns its servo thread: SB_ERR_UNSUPPORTED.
  int32_t start(RunKind kind);
  // [main] Zero force, disable output, stop the thread (or the device's servo). Idempotent.
  void stop();
  // [main & Lockstep] Runs n ticks on the servo thread; returns when they are done.
  int32_t run_ticks(uint64_t n);
  // [main]
  bool running() const { return state_ != State::Stopped; }

  // [main] The mode whose tick returned an error or wrote past its SbTickOutput (it is
  // no longer ticked), or null. *why (if given) says which, e.g. "tick returned status -4".
  // The caller deactivates and disables it.
  IMode* take_failed_mode(std::string* why = nullptr);
  // [main] The device the haptic thread dropped because its reads kept failing
  // (ServoConfig::device_fail_s), or null: its force was zeroed and its output disabled,
  // and the loop ticks without a device from then on. *why (if given) says what failed,
  // e.g. "read_state returned status -4 on every tick for 1 s". The caller should
  // set_device(nullptr) and close it.
  IDevice* take_failed_device(std::string* why = nullptr);
  // [main] What the servo thread got from the system, e.g. "SCHED_FIFO 80, memory
  // locked, core 3", "SCHED_OTHER nice -5 (SCHED_FIFO not permitted), ..." or how a
  // lockstep run is ticked; "" before start() (or while the thread is still asking).
  std::string servo_scheduling() const;
  // [main] True once for each hang the watchdog saw (ServoConfig::hang_ms), the zero force
  // already commanded; *where (if given) says what the tick was inside: "the mode's tick",
  // "the device's read_state" or "the servo loop". The caller should switch the device's
  // output off (a device without an emergency stop is told nothing by the watchdog).
  bool take_hang(std::string* where = nullptr);
  // [any] ServoConfig::hang_ms as configured [ms].
  double hang_ms() const { return config_.hang_ms; }
  // [any] Hangs the watchdog saw since construction.
  uint64_t hangs() const { return c_hangs_.load(std::memory_order_relaxed); }
  // [any] Valid samples that jumped further from the previous one than the device can move
  // in a tick (jump_limit_m); each gives zero force and a re-engage, like an invalid one.
  uint64_t device_jumps() const { return c_device_jumps_.load(std::memory_order_relaxed); }
  // [any] Ticks whose read_state took longer than the tick budget (measured in wall time,
  // lockstep too); each zeroes the force like a stall and is counted in
  // safety_counters().stalls as well.
  uint64_t device_stalls() const { return c_device_stalls_.load(std::memory_order_relaxed); }
  // [main] Calls fn for each queued event in order; returns how many.
  size_t drain_events(const std::function<void(const SbEvent&)>& fn);
  // The same with the id of the item each event is about (SbTickOutput::event_item_id,
  // filled from the view for contacts, releases and collisions), 0 when none.
  size_t drain_item_events(const std::function<void(const SbEvent&, uint64_t item_id)>& fn);
  // [any] Events lost because the queue was full.
  uint64_t dropped_events() const { return events_.dropped(); }
  // [any] Lock-free copy of the latest tick's probe.
  ProbeSnapshot latest_probe() const;
  // [main] Timing of the latest ticks (sorts a copy: allocates, main only).
  TickStats stats() const;
  // [any] The filter's counters as of the latest tick.
  SafetyCounters safety_counters() const;
  // [any] Largest filtered force length sent to a device since construction [N].
  double force_max_n() const { return force_max_n_.load(std::memory_order_relaxed); }
  // [any] Ticks run since start().
  uint64_t tick_count() const { return ticks_done_.load(std::memory_order_acquire); }
  // [any] The servo rate in use [Hz].
  double rate_hz() const { return rate_hz_.load(std::memory_order_relaxed); }

 private:
  enum class State { Stopped, RealTime, Lockstep, DeviceThread };

  // Hands a device-owned servo thread's calls to tick_once. final: never deleted through
  // the interface.
  struct Callback final : IServoCallback {
    ServoLoop* loop = nullptr;
    void tick(double t_s) noexcept override;  // [haptic: the device's thread]
  };

  // A request from main, read by the haptic thread once request_seq_ moves on. Main
  // writes it only after the previous one was applied (applied_seq_ caught up).
  struct Pending {
    bool has_mode = false, has_device = false, has_calibration = false, has_rearm = false;
    IMode* mode = nullptr;
    uint16_t mode_minor = SB_ABI_MINOR;
    IDevice* device = nullptr;
    SbDeviceCaps caps{};
    Calibration calibration;
  };

  void apply_requests();                    // [haptic] between ticks
  bool begin_request();                     // [main] true once pending_ may be written
  bool commit_request();                    // [main] publishes pending_, waits for it
  void run_command(uint64_t ticks, bool quit);  // [main] Lockstep handshake
  void tick_once(double t_s);               // [haptic] one whole tick
  void write_zero();                        // [haptic] zero force to the current device
  void push_event(uint32_t type, double t_s, int32_t a, int32_t b, const char* name);  // [haptic]
  void publish_probe(const ProbeSnapshot& p);  // [haptic] seqlock writer
  void record_tick_ns(uint64_t ns);         // [haptic]
  void realtime_main();                     // [haptic] thread body
  void lockstep_main();                     // [haptic] thread body
  void configure_filter_for(const SbDeviceCaps& caps);  // [haptic or stopped main]
  void adopt_view_centre();                 // [haptic] start of a tick
  // [haptic] After a read: counts a failing run; true once it lasted device_fail_s.
  bool device_failing(bool read_failed, bool stalled, double t_s, int64_t read_ns, int32_t rc, uint32_t flags,
                      bool jumped, bool wrote_past);
  // [haptic] True when p_m lies further than jump_limit_m_ from the previous finite
  // sample; remembers p_m as the previous one either way.
  bool position_jumped(const double* p_m);
  void drop_failed_device();                // [haptic] zero, output off, no more calls
  void watchdog_main();                     // [watchdog] thread body, RealTime and DeviceThread
  void stop_watchdog();                     // [main]
  // [haptic] True when the watchdog found the running tick stuck in phase (consumes it).
  bool hung_in(uint32_t phase);

  core::ShadowFrameExchange& frames_;
  const ServoConfig config_;

  // [SECTION] Main-thread state.
  State state_ = State::Stopped;
  IDevice* device_main_ = nullptr;
  SbDeviceCaps caps_main_{};
  IMode* mode_main_ = nullptr;  // the latest accepted set_mode
  double force_cap_n_ = DEFAULT_FORCE_CAP_N;
  uint64_t request_counter_ = 0;
  uint64_t command_counter_ = 0;
  std::thread thread_;
  std::thread watchdog_;
  Pending pending_;

  // [SECTION] Haptic-thread state (main touches it only while stopped).
  IDevice* device_ = nullptr;
  SbDeviceCaps caps_{};
  IMode* mode_ = nullptr;
  uint16_t mode_minor_ = SB_ABI_MINOR;
  Calibration calibration_;
  SafetyFilter filter_;
  uint64_t tick_index_ = 0;
  double last_t_s_ = 0;
  bool have_last_t_ = false;
  uint32_t last_buttons_ = 0;
  bool last_faulted_ = false;
  double centre_[3] = {0, 0, 0};  // the view centre this tick adds [su]
  IDevice* fail_device_ = nullptr;  // the device the counts below are about
  uint64_t fail_ticks_ = 0;       // consecutive failed reads of the current device
  double fail_since_t_s_ = 0;     // servo time of the first of them [s]
  int64_t fail_wall_ns_ = 0;      // wall time spent in them [ns]
  int32_t fail_status_ = SB_OK;   // the last failed read's status
  uint32_t fail_flags_ = 0;       // ... and its state flags
  bool fail_stalled_ = false;     // ... which were fine, but the read blocked
  bool fail_jumped_ = false;      // ... which jumped
  bool fail_wrote_past_ = false;  // ... which wrote past its SbDeviceState
  double last_position_m_[3] = {0, 0, 0};  // the previous finite valid sample [m]
  bool have_last_position_ = false;
  double jump_limit_m_ = 0.5;     // the furthest a sample may be from the previous one [m]
  core::PaddedStruct<SbDeviceState> state_buf_{};  // read_state's output, with slack
  core::PaddedStruct<SbTickOutput> tick_out_{};    // tick's output, with slack
  SbShadowView empty_view_{};   // handed to modes before the first frame is published
  Callback callback_;

  // [SECTION] Shared atomics.
  std::atomic<uint64_t> request_seq_{0}, applied_seq_{0};
  std::atomic<uint64_t> cmd_seq_{0}, done_seq_{0}, cmd_ticks_{0};
  std::atomic<bool> cmd_quit_{false}, quit_{false};
  std::atomic<bool> zero_request_{false}, zero_ack_{false};
  std::atomic<int64_t> budget_ns_{1000000};
  std::atomic<double> rate_hz_{1000.0};
  std::atomic<IMode*> failed_mode_{nullptr};
  std::atomic<int32_t> failed_mode_status_{0};
  std::atomic<bool> failed_mode_wrote_past_{false};
  std::atomic<bool> failed_device_jumped_{false}, failed_device_wrote_past_{false};
  std::atomic<uint64_t> c_device_jumps_{0};
  std::atomic<bool> failed_mode_hung_{false}, failed_device_hung_{false};
  // The watchdog's view of the running tick: its start (steady clock ns, 0 between ticks)
  // and what it is inside (a TickPhase); a hang found is posted to hang_phase_ for the
  // haptic thread and to hang_notice_ for main.
  enum TickPhase : uint32_t { PHASE_HOST = 1, PHASE_DEVICE = 2, PHASE_MODE = 3 };
  std::atomic<int64_t> tick_begin_ns_{0};
  std::atomic<uint32_t> tick_phase_{0}, hang_phase_{0}, hang_notice_{0};
  std::atomic<bool> watchdog_quit_{false};
  std::atomic<uint64_t> c_hangs_{0};
  std::atomic<IDevice*> failed_device_{nullptr};
  std::atomic<int32_t> failed_device_status_{0};
  std::atomic<uint32_t> failed_device_flags_{0};
  std::atomic<uint64_t> failed_device_ticks_{0};
  std::atomic<bool> failed_device_stalled_{false};  // its reads blocked rather than failed
  std::atomic<uint64_t> c_device_stalls_{0};
  // servo_scheduling(): written by main (lockstep, device thread) or by the servo thread
  // before its first tick, then published through scheduling_ready_.
  std::string scheduling_;
  std::atomic<bool> scheduling_ready_{false};
  RealtimeGrant grant_;  // the servo thread's, released by stop()
  std::atomic<double> force_max_n_{0.0};
  std::atomic<uint64_t> ticks_done_{0};
  std::atomic<uint64_t> c_clamped_{0}, c_faults_{0}, c_overruns_{0}, c_stalls_{0};
  std::atomic<uint64_t> c_heat_invalid_{0}, c_rearms_{0};
  std::atomic<bool> c_faulted_{false};
  struct QueuedEvent {
    SbEvent event;
    uint64_t item_id;
  };
  SpscQueue<QueuedEvent> events_;

  // Seqlock for latest_probe(): odd while the haptic thread writes.
  std::atomic<uint32_t> probe_seq_{0};
  std::atomic<uint64_t> p_tick_{0};
  std::atomic<double> p_t_{0}, p_pos_[3], p_vel_[3], p_force_[3];
  std::atomic<uint32_t> p_buttons_{0};
  std::atomic<bool> p_valid_{false};

  // The view centre from main: odd sequence while main writes; a tick that sees a write in
  // progress keeps the previous centre (it never waits).
  std::atomic<uint32_t> centre_seq_{0};
  std::atomic<double> centre_in_[3];

  // Tick durations [ns], a ring of the latest stats_capacity ticks.
  std::unique_ptr<std::atomic<uint32_t>[]> tick_ns_;
  std::atomic<uint64_t> tick_ns_count_{0};
  std::atomic<uint64_t> tick_ns_max_{0};
};

}  // namespace sb::haptics
