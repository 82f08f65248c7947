// Simulated device: a virtual hand that follows a scripted path and feels the forces it
// is given. A point mass on a spring-damper pulled towards a target path; the force
// written by the host acts on the mass too. Deterministic: read_state(t_s) integrates
// with fixed substeps on an integer clock up to t_s.
//
// Supports:
//   - 3 DOF position and velocity, device coordinates [m]
//   - force output (SB_DEVICE_FORCE_OUTPUT), max 3.3 N / continuous 0.88 N (PHANToM Omni-like)
//   - figures: circle, lissajous, line, figure8, still; or a CSV path file t_s,x_m,y_m,z_m
//     (path_file.h: a regular file of at most 64 MiB and 1,000,000 points)
//   - figure=trace: walks the scene's object at speed_m_per_s (the host's sb.object_path.v1:
//     the first curve, or a loop over the front of the first surface, as the object lay
//     when the device opened), round and round on a closed curve
//   - 8 buttons, pressed only by a path file's optional buttons column
//   - workspace box +-0.1 m (the hand stops at its walls)
//   - record of every written force (extension sb.simulated.record.v1, CSV on close)
//   - optional own servo thread (param own_thread) to exercise SB_DEVICE_OWNS_SERVO_THREAD
//   - emergency stop (sb.device.emergency_stop.v1): zero force, latched until reopened
//   - last_force_file: the latest force rendered, in a memory-mapped file that survives
//     a crash of the host (SbSimulatedLastForce in simulated_record.h)
// Limits:
//   - heat (not reported)
#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <thread>
#include <vector>

#include <new>

#include <shadowbench/emergency_stop.h>
#include <shadowbench/object_path.h>
#include <shadowbench/shadowbench.h>

#include "path_file.h"
#include "simulated_record.h"
#include "sb_math.h"

namespace {

using sb::math::PI;
constexpr double WORKSPACE_M = 0.1;

enum Param : uint32_t {
  P_FIGURE,
  P_SIZE,
  P_PERIOD,
  P_CX,
  P_CY,
  P_CZ,
  P_PATH,
  P_MASS,
  P_STIFFNESS,
  P_DAMPING,
  P_SUBSTEPS,
  P_MAX_FORCE,
  P_RECORD_CAPACITY,
  P_RECORD,
  P_OWN_THREAD,
  P_LAST_FORCE_FILE,
  P_SPEED,
};

enum Figure { FIG_CIRCLE, FIG_LISSAJOUS, FIG_LINE, FIG_FIGURE8, FIG_STILL, FIG_TRACE };

using sb::path_file::PathPoint;

struct RecordEntry {
  double t, f[3];
};

class SimulatedDevice final : public sb::IDevice, public sb::ISimulatedRecord, public sb::IEmergencyStop {
 public:
  explicit SimulatedDevice(sb::IHost* host)
      : host_(host),
        params_({
            sb::param_choice("figure", "Figure", "circle|lissajous|line|figure8|still|trace", FIG_CIRCLE),
            sb::param_double("size_m", "Figure size", 0.0, WORKSPACE_M, 0.03, "m"),
            sb::param_double("period_s", "Figure period", 0.01, 1000.0, 4.0, "s"),
            sb::param_double("centre_x_m", "Centre x", -WORKSPACE_M, WORKSPACE_M, 0.0, "m"),
            sb::param_double("centre_y_m", "Centre y", -WORKSPACE_M, WORKSPACE_M, 0.0, "m"),
            sb::param_double("centre_z_m", "Centre z", -WORKSPACE_M, WORKSPACE_M, 0.0, "m"),
            sb::param_string("path", "Path file (CSV t_s,x_m,y_m,z_m)", ""),
            sb::param_double("mass_kg", "Hand mass", 0.001, 10.0, 0.1, "kg"),
            sb::param_double("stiffness_n_per_m", "Hand stiffness", 0.0, 10000.0, 200.0, "N/m"),
            sb::param_double("damping_n_s_per_m", "Hand damping", 0.0, 1000.0, 4.0, "N s/m"),
            sb::param_int("substeps", "Substeps per servo period", 1, 1000, 10),
            sb::param_double("max_force_n", "Max force", 0.0, 100.0, 3.3, "N"),
            sb::param_int("record_capacity", "Record capacity", 0, 100000000, 200000),
            sb::param_string("record", "Record CSV file", ""),
            sb::param_bool("own_thread", "Own servo thread", false),
            sb::param_string("last_force_file", "Last force file (survives a crash)", ""),
            sb::param_double("speed_m_per_s", "Tracing speed (figure trace)", 0.001, 1.0, 0.05, "m/s"),
        }) {}

  // [SECTION] IDevice

  void destroy() noexcept override {
    if (open_) close();
    delete this;
  }

  void* query_interface(const char* id) noexcept override {
    if (!id) return nullptr;
    if (std::strcmp(id, SB_INTERFACE_DEVICE) == 0) return static_cast<sb::IDevice*>(this);
    if (std::strcmp(id, SB_SIMULATED_RECORD_V1) == 0) return static_cast<sb::ISimulatedRecord*>(this);
    if (std::strcmp(id, SB_INTERFACE_EMERGENCY_STOP) == 0) return static_cast<sb::IEmergencyStop*>(this);
    return nullptr;
  }

  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t capabilities(SbDeviceCaps* caps) noexcept override {
    if (!caps) return SB_ERR_INVALID_ARGUMENT;
    if (caps->struct_size < sizeof(SbDeviceCaps)) return SB_ERR_SIZE;
    SbDeviceCaps c{};
    c.struct_size = sizeof c;
    c.flags = SB_DEVICE_FORCE_OUTPUT | (params_.value(P_OWN_THREAD) != 0 ? SB_DEVICE_OWNS_SERVO_THREAD : 0u);
    c.dof_in = 3;
    c.dof_out = 3;
    c.button_count = 8;  // up only, unless a path file presses them
    c.max_force_n = open_ ? max_force_ : params_.value(P_MAX_FORCE);
    c.continuous_force_n = std::min(0.88, c.max_force_n);
    c.max_stiffness_n_per_m = 1000.0;
    c.max_damping_n_s_per_m = 5.0;
    for (int i = 0; i < 3; ++i) {
      c.workspace_min_m[i] = -WORKSPACE_M;
      c.workspace_max_m[i] = WORKSPACE_M;
    }
    c.servo_rate_hz = 1000.0;
    *caps = c;
    return SB_OK;
  }

  int32_t open() noexcept override {
    return sb::guard(host_, "simulated open", [&]() -> int32_t {
      if (open_) return SB_ERR_STATE;
      path_.clear();
      const std::string& file = params_.text(P_PATH);
      if (!file.empty() && !load_path(file)) return SB_ERR_IO;
      loop_ = false;
      if (file.empty() && int(params_.value(P_FIGURE)) == FIG_TRACE && !trace_object(params_.value(P_SPEED)))
        return SB_ERR_UNSUPPORTED;
      if (!map_last_force(params_.text(P_LAST_FORCE_FILE))) return SB_ERR_IO;
      estop_.store(false);
      // Snapshot the numeric parameters: the haptic thread reads these plain copies.
      figure_ = int(params_.value(P_FIGURE));
      size_m_ = params_.value(P_SIZE);
      period_s_ = params_.value(P_PERIOD);
      for (int i = 0; i < 3; ++i) centre_[i] = params_.value(P_CX + uint32_t(i));
      mass_ = params_.value(P_MASS);
      k_ = params_.value(P_STIFFNESS);
      c_ = params_.value(P_DAMPING);
      substeps_ = int(params_.value(P_SUBSTEPS));
      max_force_ = params_.value(P_MAX_FORCE);
      h_ = 1.0 / (1000.0 * substeps_);
      record_.assign(size_t(params_.value(P_RECORD_CAPACITY)), RecordEntry{});  // preallocated here
      record_count_.store(0);
      record_dropped_.store(0);
      step_ = 0;
      target_step_ = -1;
      target(0.0, x_);
      v_[0] = v_[1] = v_[2] = 0.0;
      for (double& f : force_) f = 0.0;
      last_t_ = 0.0;
      output_enabled_.store(false);
      open_ = true;
      return SB_OK;
    });
  }

  void close() noexcept override {
    if (!open_) return;
    stop_servo();
    const std::string& out = params_.text(P_RECORD);
    if (!out.empty()) write_record(out);
    if (last_) munmap(static_cast<void*>(last_), sizeof(SbSimulatedLastForce));
    last_ = nullptr;
    open_ = false;
  }

  void set_output_enabled(uint32_t enabled) noexcept override { output_enabled_.store(enabled != 0); }

  int32_t read_state(double t_s, SbDeviceState* out) noexcept override {
    if (!out) return SB_ERR_INVALID_ARGUMENT;
    if (out->struct_size < sizeof(SbDeviceState)) return SB_ERR_SIZE;
    if (!open_) return SB_ERR_STATE;
    advance_to(t_s);
    SbDeviceState s{};
    s.struct_size = sizeof s;
    s.flags = SB_STATE_VALID;
    s.t_s = t_s;
    s.buttons = buttons_at(t_s);
    for (int i = 0; i < 3; ++i) {
      s.position_m[i] = x_[i];
      s.velocity_m_per_s[i] = v_[i];
    }
    s.heat = -1.0;
    *out = s;
    last_t_ = t_s;
    return SB_OK;
  }

  int32_t write_force(const SbForce* force) noexcept override {
    if (!force) return SB_ERR_INVALID_ARGUMENT;
    if (force->struct_size < sizeof(SbForce)) return SB_ERR_SIZE;
    if (!open_) return SB_ERR_STATE;
    const bool on = output_enabled_.load(std::memory_order_relaxed) && !estop_.load();
    double given[3];
    for (int i = 0; i < 3; ++i) {
      given[i] = on ? force->force_n[i] : 0.0;
      force_[i] = std::isfinite(given[i]) ? given[i] : 0.0;  // hardware would not render NaN
    }
    // The record keeps what the host sent (NaN included), so tests see the filter's output.
    const uint64_t n = record_count_.load(std::memory_order_relaxed);
    if (n < record_.size()) {
      record_[n] = RecordEntry{last_t_, {given[0], given[1], given[2]}};
      record_count_.store(n + 1, std::memory_order_release);
    } else {
      record_dropped_.fetch_add(1, std::memory_order_relaxed);
    }
    if (last_) {
      publish_last(given, last_t_);
      // An emergency stop between our check above and this store wrote its zero first:
      // write it again, so the file's last word is the zero (all seq_cst).
      if (estop_.load()) publish_last(ZERO);
    }
    return SB_OK;
  }

  // [SECTION] IEmergencyStop

  // [any, async-signal-safe] A flag and a few stores into memory mapped at open().
  void emergency_stop() noexcept override {
    estop_.store(true);
    if (last_) {
      publish_last(ZERO);
      last_->emergency_stopped.store(1);
    }
  }

  int32_t start_servo(sb::IServoCallback* cb) noexcept override {
    if (!cb) return SB_ERR_INVALID_ARGUMENT;
    if (!open_) return SB_ERR_STATE;
    if (params_.value(P_OWN_THREAD) == 0) return SB_ERR_UNSUPPORTED;
    if (servo_.joinable()) return SB_ERR_STATE;
    return sb::guard(host_, "simulated start_servo", [&]() -> int32_t {
      servo_quit_.store(false);
      servo_ = std::thread([this, cb] { servo_main(cb); });
      return SB_OK;
    });
  }

  void stop_servo() noexcept override {
    if (!servo_.joinable()) return;
    servo_quit_.store(true);
    servo_.join();
  }

  // [SECTION] ISimulatedRecord

  uint64_t count() noexcept override { return record_count_.load(std::memory_order_acquire); }

  int32_t at(uint64_t i, double* t_s, double* f3) noexcept override {
    if (i >= count()) return SB_ERR_INVALID_ARGUMENT;
    const RecordEntry& e = record_[size_t(i)];
    if (t_s) *t_s = e.t;
    if (f3)
      for (int k = 0; k < 3; ++k) f3[k] = e.f[k];
    return SB_OK;
  }

  uint64_t dropped() noexcept override { return record_dropped_.load(std::memory_order_relaxed); }

 private:
  // [SECTION] Path and physics

  // [main] Reads the CSV path (path_file.h); on the first problem logs "file:line: reason".
  bool load_path(const std::string& file) {
    std::string error;
    if (sb::path_file::read_path_file(file, &path_, &error)) return true;
    if (host_) host_->log(SB_LOG_ERROR, error.c_str());
    return false;
  }

  void log_error(const std::string& file, int line_no, const char* reason) {
    if (!host_) return;
    char msg[512];
    if (line_no > 0)
      std::snprintf(msg, sizeof msg, "%s:%d: %s", file.c_str(), line_no, reason);
    else
      std::snprintf(msg, sizeof msg, "%s: %s", file.c_str(), reason);
    host_->log(SB_LOG_ERROR, msg);
  }

  // [main] The scene's object as the path, walked at speed [m/s]; false (logged) without
  // the host service or anything to trace.
  bool trace_object(double speed) {
    auto* svc = host_ ? static_cast<sb::IObjectPath*>(host_->query_service(SB_SERVICE_OBJECT_PATH)) : nullptr;
    if (!svc) {
      if (host_) host_->log(SB_LOG_ERROR, "figure=trace: this host offers no object path (sb.object_path.v1)");
      return false;
    }
    const double spacing = 0.0005;  // [m] finer than the hand's spring smooths anyway
    uint32_t count = 0, closed = 0;
    if (svc->sample_path(spacing, nullptr, 0, &count, &closed) != SB_OK || count < 2) {
      if (host_) host_->log(SB_LOG_ERROR, "figure=trace: the scene has no curve or surface to trace");
      return false;
    }
    std::vector<double> xyz(size_t(count) * 3);
    if (svc->sample_path(spacing, xyz.data(), count, &count, &closed) != SB_OK) return false;
    path_.clear();
    double t = 0;
    for (uint32_t i = 0; i < count; ++i) {
      PathPoint p{};
      p.t = t;
      for (int k = 0; k < 3; ++k) p.p[k] = std::clamp(xyz[3 * i + k], -WORKSPACE_M, WORKSPACE_M);
      if (i > 0) t += std::hypot(p.p[0] - path_.back().p[0], p.p[1] - path_.back().p[1], p.p[2] - path_.back().p[2]) / speed;
      p.t = t;
      if (i == 0 || p.t > path_.back().t) path_.push_back(p);
    }
    if (closed && path_.size() > 1) {  // back to the start, then round again
      PathPoint p = path_.front();
      p.t = path_.back().t + std::hypot(p.p[0] - path_.back().p[0], p.p[1] - path_.back().p[1], p.p[2] - path_.back().p[2]) / speed;
      if (p.t > path_.back().t) path_.push_back(p);
      loop_ = true;
    }
    return path_.size() > 1;
  }

  // [haptic] The path's buttons at time t: those of the latest point at or before t.
  uint32_t buttons_at(double t) const {
    if (path_.empty() || t < path_.front().t) return 0;
    return path_[point_after(t) - 1].buttons;
  }

  // [haptic] The index of the first path point later than t (upper_bound), searched from
  // the last answer: the clock moves forward by a fraction of a point a substep, so the
  // answer is mostly the last one or the next.
  size_t point_after(double t) const {
    size_t i = path_hint_ > 0 && path_hint_ <= path_.size() && path_[path_hint_ - 1].t <= t ? path_hint_ : 0;
    for (int k = 0; k < 8 && i < path_.size() && path_[i].t <= t; ++k) ++i;
    if (i < path_.size() && path_[i].t <= t)
      i = size_t(std::upper_bound(path_.begin() + ptrdiff_t(i), path_.end(), t,
                                  [](double v, const PathPoint& p) { return v < p.t; }) -
                 path_.begin());
    path_hint_ = i;
    return i;
  }

  // [haptic] The target position at time t [m].
  void target(double t, double* out) const {
    if (loop_ && path_.size() > 1 && path_.back().t > 0) t = std::fmod(std::max(0.0, t), path_.back().t);
    if (!path_.empty()) {
      if (t <= path_.front().t) return copy3(path_.front().p, out);
      if (t >= path_.back().t) return copy3(path_.back().p, out);
      const size_t after = point_after(t);
      const PathPoint& b = path_[after];
      const PathPoint& a = path_[after - 1];
      const double s = (t - a.t) / (b.t - a.t);
      for (int i = 0; i < 3; ++i) out[i] = a.p[i] + s * (b.p[i] - a.p[i]);
      return;
    }
    const double w = 2.0 * PI / period_s_;
    const double r = size_m_;
    double d[3] = {0, 0, 0};
    switch (figure_) {
      case FIG_CIRCLE: d[0] = r * std::cos(w * t); d[1] = r * std::sin(w * t); break;
      case FIG_LISSAJOUS:
        d[0] = r * std::sin(3.0 * w * t);
        d[1] = r * std::sin(2.0 * w * t);
        d[2] = 0.5 * r * std::sin(w * t);
        break;
      case FIG_LINE: d[0] = r * std::sin(w * t); break;
      case FIG_FIGURE8: d[0] = r * std::sin(w * t); d[1] = 0.5 * r * std::sin(2.0 * w * t); break;
      default: break;
    }
    for (int i = 0; i < 3; ++i) out[i] = centre_[i] + d[i];
  }

  static void copy3(const double* a, double* out) {
    for (int i = 0; i < 3; ++i) out[i] = a[i];
  }

  // [haptic] Semi-implicit Euler on the integer substep clock, up to t_s. The velocity
  // damping is relative to the path's, so the hand follows the figure without lag bias.
  void advance_to(double t_s) {
    if (!std::isfinite(t_s)) return;
    const int64_t goal = int64_t(std::llround(t_s / h_));
    if (goal - step_ > 10000000) step_ = goal - 10000000;  // a huge jump: skip, stay bounded
    // Each substep's end target is the next one's start: the path is evaluated once a
    // substep (a figure costs three sines), at the integer clock's instants.
    if (target_step_ != step_) target(double(step_) * h_, target_at_step_);
    double p0[3], p1[3];
    copy3(target_at_step_, p0);
    while (step_ < goal) {
      target(double(step_ + 1) * h_, p1);
      for (int i = 0; i < 3; ++i) {
        const double vt = (p1[i] - p0[i]) / h_;
        const double a = (k_ * (p0[i] - x_[i]) + c_ * (vt - v_[i]) + force_[i]) / mass_;
        v_[i] += a * h_;
        x_[i] += v_[i] * h_;
        if (x_[i] > WORKSPACE_M || x_[i] < -WORKSPACE_M) {  // the mechanism's end stop
          x_[i] = std::clamp(x_[i], -WORKSPACE_M, WORKSPACE_M);
          v_[i] = 0.0;
        }
      }
      copy3(p1, p0);
      ++step_;
    }
    copy3(p0, target_at_step_);
    target_step_ = step_;
  }

  static constexpr double ZERO[3] = {0, 0, 0};

  // [main] Maps the last-force file (created or truncated); true when none is asked for.
  bool map_last_force(const std::string& file) {
    if (last_) munmap(static_cast<void*>(last_), sizeof(SbSimulatedLastForce));
    last_ = nullptr;
    if (file.empty()) return true;
    const int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0 || ftruncate(fd, sizeof(SbSimulatedLastForce)) != 0) {
      log_error(file, 0, std::strerror(errno));
      if (fd >= 0) ::close(fd);
      return false;
    }
    void* m = mmap(nullptr, sizeof(SbSimulatedLastForce), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    ::close(fd);  // the mapping keeps the file
    if (m == MAP_FAILED) {
      log_error(file, 0, std::strerror(errno));
      return false;
    }
    last_ = new (m) SbSimulatedLastForce{};  // zero-filled by ftruncate; atomics in place
    last_->magic.store(SB_SIMULATED_LAST_FORCE_MAGIC);
    return true;
  }

  // [haptic, or an emergency stop] The latest force into the mapped file.
  // t_s < 0: keep the time already there (an emergency stop has no state of its own).
  void publish_last(const double* f, double t_s = -1.0) {
    for (int i = 0; i < 3; ++i) last_->force_n[i].store(f[i]);
    if (t_s >= 0.0) last_->t_s.store(t_s);
    last_->writes.fetch_add(1);
  }

  // [main] Writes t_s,fx,fy,fz per recorded force.
  void write_record(const std::string& file) {
    std::FILE* f = std::fopen(file.c_str(), "w");
    if (!f) {
      log_error(file, 0, std::strerror(errno));
      return;
    }
    std::fprintf(f, "# t_s,fx,fy,fz\n");
    const uint64_t n = count();
    for (uint64_t i = 0; i < n; ++i) {
      const RecordEntry& e = record_[size_t(i)];
      std::fprintf(f, "%.9g,%.9g,%.9g,%.9g\n", e.t, e.f[0], e.f[1], e.f[2]);
    }
    if (std::fclose(f) != 0) log_error(file, 0, "write failed");
  }

  // [haptic: this device's thread] 1 kHz absolute-deadline loop calling the host.
  void servo_main(sb::IServoCallback* cb) {
    timespec start{};
    clock_gettime(CLOCK_MONOTONIC, &start);
    for (int64_t k = 0; !servo_quit_.load(std::memory_order_relaxed); ++k) {
      cb->tick(double(k) * 1e-3);
      timespec next = start;
      const int64_t ns = (k + 1) * 1000000;
      next.tv_sec += ns / 1000000000;
      next.tv_nsec += ns % 1000000000;
      if (next.tv_nsec >= 1000000000) {
        next.tv_nsec -= 1000000000;
        ++next.tv_sec;
      }
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr) == EINTR) {
      }
    }
  }

  sb::IHost* host_;
  sb::ParamTable params_;
  bool open_ = false;
  std::vector<PathPoint> path_;
  mutable size_t path_hint_ = 0;  // point_after's last answer (haptic thread, or main before the servo starts)
  bool loop_ = false;  // figure=trace on a closed path: round and round
  // Snapshot of the parameters at open(), read by the haptic thread.
  int figure_ = FIG_CIRCLE;
  double size_m_ = 0, period_s_ = 1, centre_[3] = {0, 0, 0};
  double mass_ = 0.1, k_ = 0, c_ = 0, max_force_ = 3.3, h_ = 1e-4;
  int substeps_ = 10;
  // Hand state, haptic thread only.
  int64_t step_ = 0;
  int64_t target_step_ = -1;  // target_at_step_ is the target at this substep (-1: none yet)
  double target_at_step_[3] = {0, 0, 0};
  double x_[3] = {0, 0, 0}, v_[3] = {0, 0, 0}, force_[3] = {0, 0, 0};
  double last_t_ = 0;
  std::atomic<bool> output_enabled_{false};
  std::vector<RecordEntry> record_;
  std::atomic<uint64_t> record_count_{0};
  std::atomic<uint64_t> record_dropped_{0};
  std::thread servo_;
  std::atomic<bool> servo_quit_{false};
  std::atomic<bool> estop_{false};  // emergency_stop() since open()
  SbSimulatedLastForce* last_ = nullptr;  // the mapped last_force_file, or null
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_DEVICE, "simulated", "Simulated hand", "1.0.0",
                  "A virtual hand on a spring that follows a scripted path and feels the forces it is given.",
                  sb::create_instance<SimulatedDevice>);
