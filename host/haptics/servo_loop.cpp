#include "servo_loop.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <vector>

#include "core/shadow_frame.h"
#include "crash_guard.h"
#include "core/thread_role.h"

namespace sb::haptics {

namespace {

using Clock = std::chrono::steady_clock;

int64_t ns_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(b - a).count();
}

bool finite3(const double* v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

double length3(const double* v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

timespec add_ns(timespec t, int64_t ns) {
  t.tv_sec += ns / 1000000000;
  t.tv_nsec += ns % 1000000000;
  if (t.tv_nsec >= 1000000000) {
    t.tv_nsec -= 1000000000;
    ++t.tv_sec;
  }
  return t;
}

int64_t diff_ns(const timespec& a, const timespec& b) {  // b - a
  return (int64_t(b.tv_sec) - int64_t(a.tv_sec)) * 1000000000 + (int64_t(b.tv_nsec) - int64_t(a.tv_nsec));
}

// Waits until applied (an atomic the haptic thread advances) reaches seq; false after
// timeout. Used only where the haptic thread ticks on its own (RealTime, DeviceThread).
bool wait_for(const std::atomic<uint64_t>& applied, uint64_t seq, std::chrono::milliseconds timeout) {
  const auto until = Clock::now() + timeout;
  while (applied.load(std::memory_order_acquire) < seq) {
    if (Clock::now() > until) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
  return true;
}

}  // namespace

// [SECTION] Construction and main-thread requests

ServoLoop::ServoLoop(core::ShadowFrameExchange& frames, const ServoConfig& config)
    : frames_(frames), config_(config), filter_(config.safety), events_(config.event_capacity) {
  const uint32_t cap = std::max<uint32_t>(config_.stats_capacity, 1);
  tick_ns_.reset(new std::atomic<uint32_t>[cap]);
  for (uint32_t i = 0; i < cap; ++i) tick_ns_[i].store(0, std::memory_order_relaxed);
  for (int i = 0; i < 3; ++i) {
    p_pos_[i].store(0);
    p_vel_[i].store(0);
    p_force_[i].store(0);
    centre_in_[i].store(0);
  }
  set_tick_budget_us(config_.tick_budget_us);
  rate_hz_.store(config_.rate_hz > 0 ? config_.rate_hz : 1000.0);
  empty_view_.struct_size = sizeof(SbShadowView);
  for (int i = 0; i < 4; ++i) empty_view_.rotation[i * 5] = 1.0;
  empty_view_.eye_distance = 5.0;
  callback_.loop = this;
  force_cap_n_ = effective_force_cap_n(config_.force_cap_n);
}

ServoLoop::~ServoLoop() { stop(); }

void ServoLoop::set_tick_budget_us(double budget_us) {
  const double ns = std::isfinite(budget_us) && budget_us > 0 ? budget_us * 1000.0 : 1e15;
  budget_ns_.store(int64_t(std::min(ns, 1e15)), std::memory_order_relaxed);
}

// The hand-over protocol, and why it is safe. The haptic thread reads pending_ only in
// apply_requests, only while request_seq_ is ahead of applied_seq_, and stores
// applied_seq_ (release) after its last read. Main writes pending_ only in set_device,
// set_mode, set_calibration and rearm, each after begin_request() returned true, that is
// once applied_seq_ (acquire) has caught up with every request it published, or while no
// haptic thread runs (stopped: the thread was joined, or the device's servo stopped).
// So the two never touch pending_ at the same time, and a request that timed out is
// never overwritten: later ones are refused until it has been applied. A pointer handed
// over (mode, device) may be used by the haptic thread from the moment its request is
// published until a later request replacing it has been applied, or the loop stopped;
// set_mode's false return and requested_mode() tell the caller which pointers that
// covers, and request_pending() when it ends.
bool ServoLoop::request_pending() const {
  return applied_seq_.load(std::memory_order_acquire) != request_counter_;
}

bool ServoLoop::begin_request() {
  if (!request_pending()) return true;
  switch (state_) {
    case State::Stopped:
      apply_requests();  // left over from a timed-out request: main owns the haptic state now
      return true;
    case State::Lockstep:
      run_command(0, false);  // cannot happen (lockstep requests never time out); harmless
      return true;
    case State::RealTime:
    case State::DeviceThread:
      return wait_for(applied_seq_, request_counter_, std::chrono::milliseconds(config_.request_timeout_ms));
  }
  return false;
}

bool ServoLoop::commit_request() {
  const uint64_t seq = ++request_counter_;
  request_seq_.store(seq, std::memory_order_release);
  switch (state_) {
    case State::Stopped:
      apply_requests();  // no haptic thread: main applies it itself
      return true;
    case State::Lockstep:
      run_command(0, false);  // the servo thread applies it without ticking
      return true;
    case State::RealTime:
    case State::DeviceThread:
      return wait_for(applied_seq_, seq, std::chrono::milliseconds(config_.request_timeout_ms));
  }
  return false;
}

int32_t ServoLoop::set_device(IDevice* device) {
  SB_ASSERT_NOT_HAPTIC();
  SbDeviceCaps caps{};
  caps.struct_size = sizeof caps;
  if (device) {
    const int32_t rc = core::fill_padded(&caps, [&](SbDeviceCaps* c) { return device->capabilities(c); });
    if (rc != SB_OK) return rc;
    // Whatever a plugin declares, a force device needs limits that mean something.
    if (device_limits_problem(caps)) return SB_ERR_INVALID_ARGUMENT;
  }
  IDevice* old = device_main_;
  const bool threads_involved = (old && (caps_main_.flags & SB_DEVICE_OWNS_SERVO_THREAD)) ||
                                (device && (caps.flags & SB_DEVICE_OWNS_SERVO_THREAD));
  if (running() && threads_involved) {
    // A device's own servo thread cannot hand over to another's between ticks: restart.
    const RunKind kind = state_ == State::Lockstep ? RunKind::Lockstep : RunKind::RealTime;
    stop();
    begin_request();  // stopped: applies a leftover request, never fails
    device_main_ = device;
    caps_main_ = caps;
    pending_ = Pending{};
    pending_.has_device = true;
    pending_.device = device;
    pending_.caps = caps;
    commit_request();
    return start(kind);
  }
  if (!begin_request()) return SB_ERR_STATE;  // refused: requested_device() stays old
  pending_ = Pending{};
  pending_.has_device = true;
  pending_.device = device;
  pending_.caps = caps;
  device_main_ = device;
  caps_main_ = caps;
  const bool applied = commit_request();
  // Applied: the haptic thread wrote zero to the old device when it let go of it. Timed
  // out: it may still write one more force; with output off the device renders none.
  if (old && old != device) old->set_output_enabled(0);
  if (device && running()) device->set_output_enabled(1);
  return applied ? SB_OK : SB_ERR_STATE;
}

bool ServoLoop::set_mode(IMode* mode, uint16_t abi_minor) {
  SB_ASSERT_NOT_HAPTIC();
  if (!begin_request()) return false;  // refused: mode_main_ stays, the loop never sees mode
  pending_ = Pending{};
  pending_.has_mode = true;
  pending_.mode = mode;
  pending_.mode_minor = abi_minor;
  mode_main_ = mode;
  return commit_request();
}

bool ServoLoop::rearm() {
  SB_ASSERT_NOT_HAPTIC();
  if (!begin_request()) return false;
  pending_ = Pending{};
  pending_.has_rearm = true;
  return commit_request();
}

bool ServoLoop::set_calibration(const Calibration& calibration) {
  if (!calibration_valid(calibration)) return false;
  if (!begin_request()) return false;
  pending_ = Pending{};
  pending_.has_calibration = true;
  pending_.calibration = calibration;
  return commit_request();
}

bool ServoLoop::set_view_centre(const double* centre_su) {
  SB_ASSERT_NOT_HAPTIC();
  if (!centre_su || !finite3(centre_su)) return false;
  // Seqlock writer (main is the only writer): odd while the three values change.
  const uint32_t s = centre_seq_.load(std::memory_order_relaxed);
  centre_seq_.store(s + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  for (int i = 0; i < 3; ++i) centre_in_[i].store(centre_su[i], std::memory_order_relaxed);
  centre_seq_.store(s + 2, std::memory_order_release);
  return true;
}

void ServoLoop::view_centre(double* out_su) const {
  for (int i = 0; i < 3; ++i) out_su[i] = centre_in_[i].load(std::memory_order_relaxed);
}

// [SECTION] Start and stop

int32_t ServoLoop::start(RunKind kind) {
  SB_ASSERT_NOT_HAPTIC();
  if (running()) return SB_ERR_STATE;
  if (request_pending()) apply_requests();  // left over from a timeout: never start on a stale device
  const bool device_thread = device_ && (caps_.flags & SB_DEVICE_OWNS_SERVO_THREAD);
  if (device_thread && kind == RunKind::Lockstep) return SB_ERR_UNSUPPORTED;
  // Stopped: the haptic state is main's to reset.
  filter_.reset();
  tick_index_ = 0;
  have_last_t_ = false;
  have_last_position_ = false;
  last_faulted_ = false;
  ticks_done_.store(0, std::memory_order_release);
  quit_.store(false);
  cmd_quit_.store(false);
  zero_request_.store(false);
  zero_ack_.store(false);
  fail_device_ = nullptr;
  scheduling_ready_.store(false);
  if (kind == RunKind::Lockstep) scheduling_ = "lockstep: ticked on request, normal scheduling (no real-time needed)";
  else if (device_thread) scheduling_ = "the device's own servo thread (its scheduling is the device's)";
  else scheduling_.clear();  // the servo thread fills it in
  if (!scheduling_.empty()) scheduling_ready_.store(true, std::memory_order_release);
  if (device_) device_->set_output_enabled(1);  // the filter's gate and ramp protect the start
  tick_begin_ns_.store(0);
  hang_phase_.store(0);
  if (device_thread) {
    state_ = State::DeviceThread;
    const int32_t rc = device_->start_servo(&callback_);
    if (rc != SB_OK) {
      device_->set_output_enabled(0);
      state_ = State::Stopped;
      return rc;
    }
  } else {
    state_ = kind == RunKind::Lockstep ? State::Lockstep : State::RealTime;
    try {
      thread_ = std::thread([this] { state_ == State::Lockstep ? lockstep_main() : realtime_main(); });
    } catch (...) {
      if (device_) device_->set_output_enabled(0);
      state_ = State::Stopped;
      return SB_ERR_STATE;
    }
  }
  if (state_ != State::Lockstep && config_.hang_ms > 0) {
    watchdog_quit_.store(false);
    try {
      watchdog_ = std::thread([this] { watchdog_main(); });
    } catch (...) {  // no watchdog: the loop still runs, as before there was one
    }
  }
  return SB_OK;
}

void ServoLoop::stop_watchdog() {
  if (!watchdog_.joinable()) return;
  watchdog_quit_.store(true, std::memory_order_release);
  watchdog_.join();
}

// Wakes every 2 ms and looks at the running tick; never touches the haptic state. It
// calls only emergency_stop_all, which any thread may call at any moment.
void ServoLoop::watchdog_main() {
  const int64_t hang_ns = int64_t(std::min(config_.hang_ms, 1e9) * 1e6);
  int64_t fired_for = 0;  // the start of the tick it last fired for
  while (!watchdog_quit_.load(std::memory_order_acquire)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    const int64_t begin = tick_begin_ns_.load(std::memory_order_acquire);
    if (begin == 0 || begin == fired_for) continue;
    if (Clock::now().time_since_epoch().count() - begin < hang_ns) continue;
    fired_for = begin;
    const uint32_t phase = tick_phase_.load(std::memory_order_acquire);
    emergency_stop_all();
    c_hangs_.fetch_add(1, std::memory_order_relaxed);
    hang_notice_.store(phase, std::memory_order_release);
    hang_phase_.store(phase, std::memory_order_release);
  }
}

bool ServoLoop::hung_in(uint32_t phase) {
  uint32_t expected = phase;
  return hang_phase_.load(std::memory_order_relaxed) == phase &&
         hang_phase_.compare_exchange_strong(expected, 0, std::memory_order_acq_rel);
}

bool ServoLoop::take_hang(std::string* where) {
  const uint32_t phase = hang_notice_.exchange(0, std::memory_order_acq_rel);
  if (phase == 0) return false;
  if (where)
    *where = phase == PHASE_MODE ? "the mode's tick" : phase == PHASE_DEVICE ? "the device's read_state or write_force"
                                                                               : "the servo loop";
  return true;
}

void ServoLoop::stop() {
  SB_ASSERT_NOT_HAPTIC();
  if (!running()) return;
  // 1. Zero force, written by the thread that ticks.
  zero_ack_.store(false);
  zero_request_.store(true);
  if (state_ == State::Lockstep) {
    run_command(0, false);  // the command writes zero before it returns
  } else {
    const auto until = Clock::now() + std::chrono::milliseconds(200);
    while (!zero_ack_.load(std::memory_order_acquire) && Clock::now() < until)
      std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
  // 2. Disable output (the device accepts this from main).
  if (device_main_) device_main_->set_output_enabled(0);
  // 3. Stop the loop.
  if (state_ == State::DeviceThread) {
    if (device_main_) device_main_->stop_servo();
  } else if (state_ == State::Lockstep) {
    run_command(0, true);
    thread_.join();
  } else {
    quit_.store(true);
    thread_.join();
    release_pinning(grant_);  // the other threads may use the servo's core again
    grant_ = RealtimeGrant{};
  }
  frames_.release();  // the reader has stopped; drop its hazard pointer
  stop_watchdog();  // after the join: a tick stuck until now was still watched
  state_ = State::Stopped;
  zero_request_.store(false);
}

int32_t ServoLoop::run_ticks(uint64_t n) {
  SB_ASSERT_NOT_HAPTIC();
  if (state_ != State::Lockstep) return SB_ERR_STATE;
  run_command(n, false);
  return SB_OK;
}

void ServoLoop::run_command(uint64_t ticks, bool quit) {
  const uint64_t seq = ++command_counter_;
  cmd_ticks_.store(ticks, std::memory_order_relaxed);
  cmd_quit_.store(quit, std::memory_order_relaxed);
  cmd_seq_.store(seq, std::memory_order_release);
  cmd_seq_.notify_one();
  // Main waits here while the servo thread ticks; the servo thread never waits on main.
  for (uint64_t d = done_seq_.load(std::memory_order_acquire); d < seq; d = done_seq_.load(std::memory_order_acquire))
    done_seq_.wait(d, std::memory_order_acquire);
}

// [SECTION] Main-thread readers

IMode* ServoLoop::take_failed_mode(std::string* why) {
  IMode* m = failed_mode_.exchange(nullptr, std::memory_order_acq_rel);
  if (m && why) {
    const int32_t rc = failed_mode_status_.load(std::memory_order_relaxed);
    if (failed_mode_hung_.exchange(false, std::memory_order_relaxed))
      *why = "tick did not return for " + std::to_string(int64_t(config_.hang_ms)) +
             " ms (zero force was commanded through the emergency stop meanwhile)";
    else if (failed_mode_wrote_past_.exchange(false, std::memory_order_relaxed))
      *why = "tick wrote past the SbTickOutput it was given (" + std::to_string(sizeof(SbTickOutput)) + " bytes)";
    else
      *why = "tick returned status " + std::to_string(rc) + (rc > 0 || rc < SB_ERR_SIZE ? ", not an SbStatus" : "");
  }
  return m;
}

IDevice* ServoLoop::take_failed_device(std::string* why) {
  IDevice* d = failed_device_.exchange(nullptr, std::memory_order_acq_rel);
  if (d && why) {
    const std::string span = " on every tick for " + std::to_string(failed_device_ticks_.load()) + " ticks (" +
                             std::to_string(config_.device_fail_s) + " s)";
    const int32_t rc = failed_device_status_.load();
    if (failed_device_hung_.exchange(false))
      *why = "read_state did not return for " + std::to_string(int64_t(config_.hang_ms)) +
             " ms (zero force was commanded through the emergency stop meanwhile)";
    else if (failed_device_wrote_past_.load())
      *why = "read_state wrote past the SbDeviceState it was given (" + std::to_string(sizeof(SbDeviceState)) +
             " bytes)";
    else if (failed_device_stalled_.load())
      *why = "read_state took longer than the tick budget" + span;
    else if (failed_device_jumped_.load())
      *why = "read_state gave positions that jump further in one tick than across the device's workspace" + span;
    else if (rc != SB_OK)
      *why = "read_state returned status " + std::to_string(rc) + span;
    else if (failed_device_flags_.load() & SB_STATE_FAULT)
      *why = "read_state reported a device fault" + span;
    else
      *why = "read_state gave non-finite positions or velocities" + span;
  }
  return d;
}

std::string ServoLoop::servo_scheduling() const {
  return scheduling_ready_.load(std::memory_order_acquire) ? scheduling_ : std::string();
}

size_t ServoLoop::drain_events(const std::function<void(const SbEvent&)>& fn) {
  return drain_item_events([&](const SbEvent& e, uint64_t) {
    if (fn) fn(e);
  });
}

size_t ServoLoop::drain_item_events(const std::function<void(const SbEvent&, uint64_t)>& fn) {
  size_t n = 0;
  QueuedEvent q;
  while (events_.pop(q)) {
    if (fn) fn(q.event, q.item_id);
    ++n;
  }
  return n;
}

ProbeSnapshot ServoLoop::latest_probe() const {
  ProbeSnapshot p;
  for (;;) {
    const uint32_t s1 = probe_seq_.load(std::memory_order_acquire);
    if (s1 & 1u) {
      std::this_thread::yield();
      continue;
    }
    p.tick_index = p_tick_.load(std::memory_order_relaxed);
    p.t_s = p_t_.load(std::memory_order_relaxed);
    for (int i = 0; i < 3; ++i) {
      p.position[i] = p_pos_[i].load(std::memory_order_relaxed);
      p.velocity[i] = p_vel_[i].load(std::memory_order_relaxed);
      p.force_n[i] = p_force_[i].load(std::memory_order_relaxed);
    }
    p.buttons = p_buttons_.load(std::memory_order_relaxed);
    p.valid = p_valid_.load(std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_acquire);
    if (probe_seq_.load(std::memory_order_relaxed) == s1) return p;
  }
}

TickStats ServoLoop::stats() const {
  TickStats s;
  const uint64_t count = tick_ns_count_.load(std::memory_order_acquire);
  s.ticks = count;
  const uint64_t cap = std::max<uint32_t>(config_.stats_capacity, 1);
  const size_t n = size_t(std::min(count, cap));
  if (n == 0) return s;
  std::vector<uint32_t> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = tick_ns_[i].load(std::memory_order_relaxed);
  std::sort(v.begin(), v.end());
  auto q = [&](double f) {
    size_t i = size_t(std::ceil(f * double(n)));
    i = i == 0 ? 0 : i - 1;
    return double(v[std::min(i, n - 1)]) / 1000.0;
  };
  s.median_us = q(0.5);
  s.p99_us = q(0.99);
  s.p999_us = q(0.999);
  s.max_us = double(tick_ns_max_.load(std::memory_order_relaxed)) / 1000.0;
  return s;
}

SafetyCounters ServoLoop::safety_counters() const {
  SafetyCounters c;
  c.clamped_ticks = c_clamped_.load(std::memory_order_relaxed);
  c.faults = c_faults_.load(std::memory_order_relaxed);
  c.overruns = c_overruns_.load(std::memory_order_relaxed);
  c.stalls = c_stalls_.load(std::memory_order_relaxed) + c_device_stalls_.load(std::memory_order_relaxed);
  c.heat_invalid = c_heat_invalid_.load(std::memory_order_relaxed);
  c.rearms = c_rearms_.load(std::memory_order_relaxed);
  return c;
}

// [SECTION] Haptic thread

void ServoLoop::Callback::tick(double t_s) noexcept {
  // The device's thread gets an alternate signal stack on its first tick (a syscall, no
  // allocation), so the crash guard's handler runs even after a stack overflow there.
  thread_local bool alt_stack_tried = false;
  if (!alt_stack_tried) {
    alt_stack_tried = true;
    ensure_alt_signal_stack();
  }
  loop->tick_once(t_s);
}

void ServoLoop::configure_filter_for(const SbDeviceCaps& caps) {
  SafetyParams p = config_.safety;
  // A device rate that is not a number, or past any device's (inf, 1e300), gives the default.
  const bool device_rate_ok =
      std::isfinite(caps.servo_rate_hz) && caps.servo_rate_hz > 0 && caps.servo_rate_hz <= 100000;
  const double rate = config_.rate_hz > 0 ? config_.rate_hz : device_rate_ok ? caps.servo_rate_hz : 1000.0;
  rate_hz_.store(rate, std::memory_order_relaxed);
  p.period_s = 1.0 / rate;
  // The device's limits (set_device refused unusable ones; anything else gives zero
  // force), never above the host's cap.
  const bool force = (caps.flags & SB_DEVICE_FORCE_OUTPUT) && !device_limits_problem(caps);
  p.max_force_n = force ? std::min(caps.max_force_n, force_cap_n_) : 0.0;
  p.continuous_force_n = force ? std::min(caps.continuous_force_n, p.max_force_n) : 0.0;
  p.reports_heat = (caps.flags & SB_DEVICE_REPORTS_HEAT) != 0;
  filter_.configure(p);
  // No device moves further in a tick than across its workspace box (a pointer device's
  // cursor steps once a frame, at most across the window, which is the box), nor half a
  // metre (a 500 m/s hand at 1 kHz); a box that is no box gives the half metre.
  double diag2 = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double e = caps.workspace_max_m[i] - caps.workspace_min_m[i];
    diag2 += e * e;
  }
  const double diag = std::sqrt(diag2);
  jump_limit_m_ = std::isfinite(diag) && diag > 0.0 ? std::min(diag, 0.5) : 0.5;
  have_last_position_ = false;
}

void ServoLoop::apply_requests() {
  const uint64_t seq = request_seq_.load(std::memory_order_acquire);
  if (seq == applied_seq_.load(std::memory_order_relaxed)) return;
  const Pending& r = pending_;
  if (r.has_device) {
    if (device_ && device_ != r.device) write_zero();  // let go of the old one at zero
    device_ = r.device;
    caps_ = r.caps;
    configure_filter_for(caps_);  // re-engages
    have_last_t_ = false;
  }
  if (r.has_mode) {
    // A new mode starts clean (a latched fault belonged to the old one); the same mode
    // handed over again (focus regained) only re-engages, so its fault stays latched.
    if (r.mode != mode_) filter_.reset();
    else filter_.reengage();
    mode_ = r.mode;
    mode_minor_ = r.mode_minor;
  }
  if (r.has_rearm) filter_.rearm();
  if (r.has_calibration) calibration_ = r.calibration;
  applied_seq_.store(seq, std::memory_order_release);
}

void ServoLoop::adopt_view_centre() {
  const uint32_t s1 = centre_seq_.load(std::memory_order_acquire);
  if (s1 & 1u) return;  // main is writing: this tick keeps the previous centre
  double c[3];
  for (int i = 0; i < 3; ++i) c[i] = centre_in_[i].load(std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_acquire);
  if (centre_seq_.load(std::memory_order_relaxed) != s1) return;
  for (int i = 0; i < 3; ++i) centre_[i] = c[i];
}

void ServoLoop::write_zero() {
  if (!device_) return;
  SbForce f{};
  f.struct_size = sizeof f;
  device_->write_force(&f);
}

void ServoLoop::push_event(uint32_t type, double t_s, int32_t a, int32_t b, const char* name) {
  SbEvent e{};
  e.struct_size = sizeof e;
  e.type = type;
  e.t_s = t_s;
  e.a = a;
  e.b = b;
  e.name = name;
  events_.push(QueuedEvent{e, 0});
}

void ServoLoop::publish_probe(const ProbeSnapshot& p) {
  const uint32_t s = probe_seq_.load(std::memory_order_relaxed);
  probe_seq_.store(s + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  p_tick_.store(p.tick_index, std::memory_order_relaxed);
  p_t_.store(p.t_s, std::memory_order_relaxed);
  for (int i = 0; i < 3; ++i) {
    p_pos_[i].store(p.position[i], std::memory_order_relaxed);
    p_vel_[i].store(p.velocity[i], std::memory_order_relaxed);
    p_force_[i].store(p.force_n[i], std::memory_order_relaxed);
  }
  p_buttons_.store(p.buttons, std::memory_order_relaxed);
  p_valid_.store(p.valid, std::memory_order_relaxed);
  probe_seq_.store(s + 2, std::memory_order_release);
}

void ServoLoop::record_tick_ns(uint64_t ns) {
  const uint64_t cap = std::max<uint32_t>(config_.stats_capacity, 1);
  const uint64_t k = tick_ns_count_.load(std::memory_order_relaxed);
  const uint32_t v = uint32_t(std::min<uint64_t>(ns, UINT32_MAX));
  tick_ns_[k % cap].store(v, std::memory_order_relaxed);
  tick_ns_count_.store(k + 1, std::memory_order_release);
  if (ns > tick_ns_max_.load(std::memory_order_relaxed)) tick_ns_max_.store(ns, std::memory_order_relaxed);
}

bool ServoLoop::position_jumped(const double* p_m) {
  const double d[3] = {p_m[0] - last_position_m_[0], p_m[1] - last_position_m_[1], p_m[2] - last_position_m_[2]};
  const bool jumped = have_last_position_ && length3(d) > jump_limit_m_;
  for (int i = 0; i < 3; ++i) last_position_m_[i] = p_m[i];
  have_last_position_ = true;
  return jumped;
}

bool ServoLoop::device_failing(bool read_failed, bool stalled, double t_s, int64_t read_ns, int32_t rc,
                               uint32_t flags, bool jumped, bool wrote_past) {
  const bool failed = read_failed || stalled;
  if (device_ != fail_device_) {
    fail_device_ = device_;
    fail_ticks_ = 0;
  }
  if (!failed) {
    fail_ticks_ = 0;
    return false;
  }
  if (fail_ticks_++ == 0) {
    fail_since_t_s_ = t_s;
    fail_wall_ns_ = 0;
  }
  fail_wall_ns_ += read_ns;
  fail_status_ = rc;
  fail_flags_ = flags;
  fail_stalled_ = !read_failed;
  fail_jumped_ = jumped;
  fail_wrote_past_ = wrote_past;
  const double limit = config_.device_fail_s;
  return t_s - fail_since_t_s_ >= limit || double(fail_wall_ns_) * 1e-9 >= limit;
}

void ServoLoop::drop_failed_device() {
  write_zero();
  device_->set_output_enabled(0);
  failed_device_status_.store(fail_status_, std::memory_order_relaxed);
  failed_device_flags_.store(fail_flags_, std::memory_order_relaxed);
  failed_device_ticks_.store(fail_ticks_, std::memory_order_relaxed);
  failed_device_stalled_.store(fail_stalled_, std::memory_order_relaxed);
  failed_device_jumped_.store(fail_jumped_, std::memory_order_relaxed);
  failed_device_wrote_past_.store(fail_wrote_past_, std::memory_order_relaxed);
  failed_device_.store(device_, std::memory_order_release);
  device_ = nullptr;  // the loop goes on without it; main hears of it and closes it
  filter_.reengage();
}

void ServoLoop::tick_once(double t_s) {
  const auto t0 = Clock::now();
  // Whichever thread ticks (ours or a device's) is the haptic thread: logging goes to the
  // lock-free ring and debug builds can check the ABI's thread notes.
  core::this_thread_role() = core::ThreadRole::Haptic;
  tick_phase_.store(PHASE_HOST, std::memory_order_relaxed);
  tick_begin_ns_.store(t0.time_since_epoch().count(), std::memory_order_release);
  apply_requests();
  adopt_view_centre();
  const double period = 1.0 / rate_hz_.load(std::memory_order_relaxed);
  const double dt = have_last_t_ ? t_s - last_t_s_ : period;
  last_t_s_ = t_s;
  have_last_t_ = true;

  ProbeSnapshot snap;
  snap.tick_index = tick_index_;
  snap.t_s = t_s;
  double out_dev[3] = {0, 0, 0};

  if (device_) {
    // Slack after the state: a device that writes past it is dropped, the host's stack intact.
    state_buf_.clear();
    SbDeviceState& st = state_buf_.value;
    st.struct_size = sizeof st;
    const auto r0 = Clock::now();
    tick_phase_.store(PHASE_DEVICE, std::memory_order_release);
    const int32_t rc = device_->read_state(t_s, &st);
    tick_phase_.store(PHASE_HOST, std::memory_order_release);
    // Stuck past hang_ms: the watchdog has stopped the device already; it is dropped now.
    const bool read_hung = hung_in(PHASE_DEVICE);
    // Wall time even in lockstep, as for the mode call: a read that blocks would hold the
    // last force that long on a real device, and a scripted run must show it.
    const int64_t read_ns = ns_between(r0, Clock::now());
    const bool read_stalled = read_ns > budget_ns_.load(std::memory_order_relaxed);
    const bool wrote_past = state_buf_.wrote_past();
    const bool finite = finite3(st.position_m) && finite3(st.velocity_m_per_s);
    // A valid sample further from the last one than any device moves in a tick (a glitch,
    // a garbage read) says nothing about where the hand is: no force from it.
    const bool jumped = (st.flags & SB_STATE_VALID) && finite && position_jumped(st.position_m);
    if (!(st.flags & SB_STATE_VALID) || !finite) have_last_position_ = false;  // nothing to compare with
    const bool failed = rc != SB_OK || wrote_past || read_hung || (st.flags & SB_STATE_FAULT) ||
                        ((st.flags & SB_STATE_VALID) && (!finite || jumped));
    const bool valid = !failed && (st.flags & SB_STATE_VALID);
    if (jumped) {
      c_device_jumps_.fetch_add(1, std::memory_order_relaxed);
      push_event(SB_EVENT_CUSTOM, t_s, 0, 0, "device_jump");
    }
    const bool drop_device =
        device_failing(failed, read_stalled, t_s, read_ns, rc, st.flags, jumped, wrote_past) || wrote_past || read_hung;
    if (read_hung) failed_device_hung_.store(true, std::memory_order_relaxed);
    snap.valid = valid;
    snap.buttons = valid ? st.buttons : last_buttons_;

    if (zero_request_.load(std::memory_order_acquire)) {
      // Shutdown: zero, no mode call; stop() disables output next.
      filter_.reset();
    } else if (!valid) {
      // No trustworthy position: no force, and start over once the state is back.
      filter_.reengage();
    } else {
      device_to_shadow_position(calibration_, st.position_m, snap.position);
      for (int i = 0; i < 3; ++i) snap.position[i] += centre_[i];  // device centre -> view centre
      device_to_shadow_velocity(calibration_, st.velocity_m_per_s, snap.velocity);

      const core::ShadowFrame* frame = frames_.acquire();
      SbTickInput in{};
      in.struct_size = sizeof in;
      in.probe.struct_size = sizeof in.probe;
      in.probe.t_s = t_s;
      in.probe.dt_s = dt;
      for (int i = 0; i < 3; ++i) {
        in.probe.position[i] = snap.position[i];
        in.probe.velocity[i] = snap.velocity[i];
      }
      in.probe.buttons = st.buttons;
      in.probe.su_per_m = calibration_.su_per_m;
      in.view = frame ? &frame->abi_for_minor(mode_minor_) : &empty_view_;
      in.tick_index = tick_index_;

      double requested[3] = {0, 0, 0};
      bool overran = false;
      if (mode_) {
        tick_out_.clear();  // the ABI promises a zero-filled output; the slack catches overruns
        SbTickOutput& out = tick_out_.value;
        out.struct_size = sizeof out;
        const auto m0 = Clock::now();
        tick_phase_.store(PHASE_MODE, std::memory_order_release);
        int32_t mrc = mode_->tick(&in, &out);
        tick_phase_.store(PHASE_HOST, std::memory_order_release);
        const auto m1 = Clock::now();
        // Wall time even in lockstep: a mode that is too slow for real use must show it.
        overran = ns_between(m0, m1) > budget_ns_.load(std::memory_order_relaxed);
        // A mode that wrote past its output wrote where it was not told to: nothing it
        // wrote is used, and it fails as if it had returned an error.
        if (hung_in(PHASE_MODE)) {  // stuck past hang_ms: the watchdog has stopped the device
          mrc = SB_ERR_STATE;
          failed_mode_hung_.store(true, std::memory_order_relaxed);
        } else if (mrc == SB_OK && tick_out_.wrote_past()) {
          mrc = SB_ERR_SIZE;
          failed_mode_wrote_past_.store(true, std::memory_order_relaxed);
        }
        if (mrc != SB_OK) {
          failed_mode_status_.store(mrc, std::memory_order_relaxed);
          failed_mode_.store(mode_, std::memory_order_release);
          mode_ = nullptr;
          filter_.reengage();
          push_event(SB_EVENT_CUSTOM, t_s, mrc, 0, "mode_failed");
        } else {
          shadow_to_device_force(calibration_, out.force_n, requested);
          const uint32_t n = std::min<uint32_t>(out.event_count, SB_TICK_MAX_EVENTS);
          for (uint32_t i = 0; i < n; ++i) {
            SbEvent e = out.events[i];
            e.struct_size = sizeof e;
            // A 1.0 mode leaves the id 0; contacts name their item by index in this view.
            uint64_t item = out.event_item_id[i];
            if (item == 0 && frame && e.a >= 0 && size_t(e.a) < frame->items().size() &&
                (e.type == SB_EVENT_CONTACT || e.type == SB_EVENT_RELEASE || e.type == SB_EVENT_COLLISION))
              item = frame->items()[size_t(e.a)].id;
            events_.push(QueuedEvent{e, item});
          }
        }
      }
      const double heat = (caps_.flags & SB_DEVICE_REPORTS_HEAT) ? st.heat : -1.0;
      const bool was_engaged = filter_.engaged();
      filter_.apply(requested, dt, heat, overran, out_dev);
      if (read_stalled) {
        // The device held the loop up: zero now and re-engage, as after a stall of the
        // loop. The mode was still ticked, so its ticks stay the same in a lockstep run.
        // Before engaging the output is zero anyway (the filter's rule 2 says why).
        if (was_engaged) filter_.reengage();
        for (double& v : out_dev) v = 0.0;
        c_device_stalls_.fetch_add(1, std::memory_order_relaxed);
        push_event(SB_EVENT_CUSTOM, t_s, 0, 0, "device_stall");
      }
      if (overran) push_event(SB_EVENT_CUSTOM, t_s, 0, 0, "tick_overrun");
      if (filter_.faulted() && !last_faulted_) push_event(SB_EVENT_CUSTOM, t_s, 0, 0, "safety_fault");
    }
    last_faulted_ = filter_.faulted();

    SbForce f{};
    f.struct_size = sizeof f;
    for (int i = 0; i < 3; ++i) f.force_n[i] = out_dev[i];
    tick_phase_.store(PHASE_DEVICE, std::memory_order_release);
    device_->write_force(&f);
    tick_phase_.store(PHASE_HOST, std::memory_order_release);
    if (zero_request_.load(std::memory_order_relaxed)) zero_ack_.store(true, std::memory_order_release);
    if (drop_device) drop_failed_device();

    if (valid && !drop_device && st.buttons != last_buttons_) {
      for (int b = 0; b < 32; ++b) {
        const uint32_t bit = 1u << b;
        if ((st.buttons ^ last_buttons_) & bit) push_event(SB_EVENT_BUTTON, t_s, b, (st.buttons & bit) ? 1 : 0, nullptr);
      }
      last_buttons_ = st.buttons;
    }
  } else if (zero_request_.load(std::memory_order_relaxed)) {
    zero_ack_.store(true, std::memory_order_release);
  }

  for (int i = 0; i < 3; ++i) snap.force_n[i] = out_dev[i];
  publish_probe(snap);
  const double fl = length3(out_dev);
  if (fl > force_max_n_.load(std::memory_order_relaxed)) force_max_n_.store(fl, std::memory_order_relaxed);
  const SafetyCounters& c = filter_.counters();
  c_clamped_.store(c.clamped_ticks, std::memory_order_relaxed);
  c_faults_.store(c.faults, std::memory_order_relaxed);
  c_overruns_.store(c.overruns, std::memory_order_relaxed);
  c_stalls_.store(c.stalls, std::memory_order_relaxed);
  c_heat_invalid_.store(c.heat_invalid, std::memory_order_relaxed);
  c_rearms_.store(c.rearms, std::memory_order_relaxed);
  c_faulted_.store(filter_.faulted(), std::memory_order_relaxed);
  ++tick_index_;
  record_tick_ns(uint64_t(std::max<int64_t>(0, ns_between(t0, Clock::now()))));
  tick_begin_ns_.store(0, std::memory_order_release);
  ticks_done_.store(tick_index_, std::memory_order_release);
}

void ServoLoop::lockstep_main() {
  ensure_alt_signal_stack();  // the crash guard's handler runs even after a stack overflow
  uint64_t handled = 0;
  for (;;) {
    cmd_seq_.wait(handled, std::memory_order_acquire);  // idle: no tick is running
    const uint64_t seq = cmd_seq_.load(std::memory_order_acquire);
    if (seq == handled) continue;
    const uint64_t n = cmd_ticks_.load(std::memory_order_relaxed);
    const bool quit = cmd_quit_.load(std::memory_order_relaxed);
    apply_requests();
    if (zero_request_.load(std::memory_order_acquire)) {
      write_zero();
      zero_ack_.store(true, std::memory_order_release);
    }
    const double rate = rate_hz_.load(std::memory_order_relaxed);
    for (uint64_t i = 0; i < n; ++i) tick_once(double(tick_index_) / rate);  // t = k / rate_hz
    handled = seq;
    done_seq_.store(seq, std::memory_order_release);
    done_seq_.notify_one();
    if (quit) break;
  }
  release_alt_signal_stack();
}

void ServoLoop::realtime_main() {
  ensure_alt_signal_stack();  // the crash guard's handler runs even after a stack overflow
  // Before the first tick: asking allocates and reads /proc.
  grant_ = make_this_thread_realtime(config_.realtime);
  scheduling_ = grant_.text;
  scheduling_ready_.store(true, std::memory_order_release);
  const double rate = rate_hz_.load(std::memory_order_relaxed);
  const int64_t period_ns = int64_t(1e9 / rate);
  const int64_t spin_ns = int64_t(std::max(0.0, config_.spin_us) * 1000.0);
  timespec start{};
  clock_gettime(CLOCK_MONOTONIC, &start);
  int64_t k = 0;
  while (!quit_.load(std::memory_order_relaxed)) {
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    tick_once(double(diff_ns(start, now)) * 1e-9);  // wall servo time: stalls show in dt
    ++k;
    clock_gettime(CLOCK_MONOTONIC, &now);
    const int64_t elapsed = diff_ns(start, now);
    if (elapsed > (k + 1) * period_ns) k = elapsed / period_ns + 1;  // missed: skip, never burst
    const timespec deadline = add_ns(start, k * period_ns);
    const timespec wake = add_ns(start, std::max<int64_t>(0, k * period_ns - spin_ns));
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &wake, nullptr) == EINTR) {
    }
    do {
      clock_gettime(CLOCK_MONOTONIC, &now);
    } while (diff_ns(now, deadline) > 0);  // spin the last few microseconds
  }
  release_alt_signal_stack();
}

}  // namespace sb::haptics
