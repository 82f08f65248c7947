// The plugin validator's checks (plugin_validator.h), run in the child process: the
// stand-in host they run against, the helpers they share, and the checks by family
// (plugin_checks_*.cpp). Internal to host/app.
//
// Threads: [main] unless a helper says otherwise (on_haptic_thread starts its own).
#pragma once

#include <sys/mman.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <core/shadow_frame.h>
#include <loader/instances.h>

#include "app.h"  // assets_dir
#include "plugin_validator.h"
#include "shadow_query_service.h"
#include "view_centre_service.h"

namespace sb::app::checks {

// [SECTION] stand-in host

class QuietAudio final : public sb::IAudio {
 public:
  int32_t create_tone(uint32_t, double f, double g, uint32_t* id) noexcept override {
    if (!id || !std::isfinite(f) || !std::isfinite(g)) return SB_ERR_INVALID_ARGUMENT;
    *id = ++next_;
    return SB_OK;
  }
  int32_t set_tone(uint32_t id, double f, double g) noexcept override {
    return id == 0 || id > next_ || !std::isfinite(f) || !std::isfinite(g) ? SB_ERR_INVALID_ARGUMENT : SB_OK;
  }
  void destroy_tone(uint32_t) noexcept override {}
  int32_t create_sound(const float* s, uint32_t n, uint32_t rate, uint32_t* id) noexcept override {
    if (!id || (!s && n) || rate == 0) return SB_ERR_INVALID_ARGUMENT;
    *id = ++next_;
    return SB_OK;
  }
  int32_t load_sound(const char* path, uint32_t* id) noexcept override {
    if (!path || !id) return SB_ERR_INVALID_ARGUMENT;
    *id = ++next_;
    return SB_OK;
  }
  int32_t play_sound(uint32_t id, double, double) noexcept override {
    return id == 0 || id > next_ ? SB_ERR_INVALID_ARGUMENT : SB_OK;
  }

 private:
  uint32_t next_ = 0;
};

class NoOverlay final : public sb::IOverlay {
 public:
  void point(const double*, const float*, float) noexcept override {}
  void line(const double*, const double*, const float*, float) noexcept override {}
  void label(const double*, const float*, const char*) noexcept override {}
};

class StillScene final : public sb::IScene {
 public:
  void get_view(double* r) noexcept override {
    if (r) std::memcpy(r, view_, sizeof view_);
  }
  int32_t set_view(const double* r) noexcept override {
    if (!r) return SB_ERR_INVALID_ARGUMENT;
    std::memcpy(view_, r, sizeof view_);
    return SB_OK;
  }
  void post_event(const SbEvent*) noexcept override {}

 private:
  double view_[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
};

class StillPointer final : public sb::IPointer {
 public:
  int32_t get(SbPointerState* out) noexcept override {
    if (!out || out->struct_size < sizeof(SbPointerState)) return SB_ERR_SIZE;
    *out = SbPointerState{uint32_t(sizeof(SbPointerState)), 512, 384, 1024, 768, 0, 0, 0, 1};
    return SB_OK;
  }
  void warp(double, double) noexcept override {}
};

// The Clifford torus (core/clifford_torus.h), n by n, as the shadow a mode touches: its
// shadow meets itself, so a mode sees sheets, crossings and depth.
std::unique_ptr<core::ShadowFrame> torus_frame(int n);

struct Env {
  std::string file;
  uint32_t tick_samples = 10000;
  double budget_us = 1000;
  std::vector<std::pair<std::string, std::string>> params;  // --validate-params
  loader::PluginRegistry registry;
  loader::HostLog log;
  loader::ServiceTable services;
  QuietAudio audio;
  NoOverlay overlay;
  StillScene scene;
  StillPointer pointer;
  ShadowQueryService shadow_query;
  ViewCentreService view_centre;
  std::unique_ptr<loader::PluginHost> host;
  std::unique_ptr<core::ShadowFrame> frame;
  const loader::PluginRecord* record = nullptr;
  Env() {
    services.set(SB_SERVICE_AUDIO, static_cast<sb::IAudio*>(&audio));
    services.set(SB_SERVICE_OVERLAY, static_cast<sb::IOverlay*>(&overlay));
    services.set(SB_SERVICE_SCENE, static_cast<sb::IScene*>(&scene));
    services.set(SB_SERVICE_POINTER, static_cast<sb::IPointer*>(&pointer));
    services.set(SB_SERVICE_SHADOW_QUERY, static_cast<sb::IShadowQuery*>(&shadow_query));
    services.set(SB_SERVICE_SHADOW_QUERY_V2, static_cast<sb::IShadowQuery2*>(&shadow_query));
    services.set(SB_SERVICE_VIEW_CENTRE, static_cast<sb::IViewCentre*>(&view_centre));
    host = std::make_unique<loader::PluginHost>(registry, log, services, assets_dir());
  }
  uint32_t kind() const { return record ? record->kind : 0; }
};

// [SECTION] helpers: instances, threads, guarded buffers

// [SECTION] helpers: instances, threads, guarded buffers

// One instance of whichever kind the plugin is.
struct Inst {
  std::unique_ptr<loader::ObjectInstance> object;
  std::unique_ptr<loader::ModeInstance> mode;
  std::unique_ptr<loader::DeviceInstance> device;
  std::unique_ptr<loader::SonifierInstance> sonifier;
  bool active = false;  // mode or sonifier activated, device opened
  Inst() = default;
  Inst(Inst&&) = default;
  Inst& operator=(Inst&&) = delete;
  explicit operator bool() const { return object || mode || device || sonifier; }
  sb::IParameters* params() const {
    if (object) return object->raw()->parameters();
    if (mode) return mode->raw()->parameters();
    if (device) return device->raw()->parameters();
    if (sonifier) return sonifier->raw()->parameters();
    return nullptr;
  }
  void* query(const char* id) const {
    if (object) return object->raw()->query_interface(id);
    if (mode) return mode->raw()->query_interface(id);
    if (device) return device->raw()->query_interface(id);
    if (sonifier) return sonifier->raw()->query_interface(id);
    return nullptr;
  }
  loader::HostContext* context() const {
    if (object) return &object->context();
    if (mode) return &mode->context();
    if (device) return &device->context();
    if (sonifier) return &sonifier->context();
    return nullptr;
  }
  std::string last_error() const { return context() ? context()->last_error() : ""; }
  // Ends what start() began, so destroy is legal.
  void stop() {
    if (!active) return;
    active = false;
    if (mode) mode->raw()->deactivate();
    if (sonifier) sonifier->raw()->deactivate();
    if (device) {
      device->raw()->set_output_enabled(0);
      device->raw()->close();
    }
  }
  ~Inst() { stop(); }
};

struct Failure {
  std::string why;
};

// n bytes that end where an unreadable page begins: a read or write past them is a
// SIGSEGV, which fails the check it happens in.
class PageEnd {
 public:
  explicit PageEnd(size_t n) : page_(size_t(::sysconf(_SC_PAGESIZE))) {
    base_ = static_cast<char*>(::mmap(nullptr, 2 * page_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0));
    if (base_ == MAP_FAILED) throw Failure{"mmap failed"};
    ::mprotect(base_ + page_, page_, PROT_NONE);
    ptr_ = base_ + page_ - n;
    std::memset(ptr_, 0, n);
    const uint32_t size = uint32_t(n);
    std::memcpy(ptr_, &size, sizeof size);
  }
  ~PageEnd() { ::munmap(base_, 2 * page_); }
  PageEnd(const PageEnd&) = delete;
  PageEnd& operator=(const PageEnd&) = delete;
  template <class T>
  T* as() { return reinterpret_cast<T*>(ptr_); }

 private:
  size_t page_;
  char* base_ = nullptr;
  char* ptr_ = nullptr;
};

// A struct as a newer peer would send it: struct_size = sizeof(T) + EXTRA, the fields
// from value, the bytes after them FILL (for a struct the plugin fills: they must stay).
constexpr size_t EXTRA = 64;

constexpr unsigned char FILL = 0xA5;

template <class T>
struct Larger {
  alignas(16) unsigned char bytes[sizeof(T) + EXTRA];
  explicit Larger(const T& value, unsigned char fill = FILL) {
    std::memset(bytes, fill, sizeof bytes);
    std::memcpy(bytes, &value, sizeof(T));
    const uint32_t size = uint32_t(sizeof bytes);
    std::memcpy(bytes, &size, sizeof size);
  }
  T* get() { return reinterpret_cast<T*>(bytes); }
  bool tail_untouched(unsigned char fill = FILL) const {
    for (size_t i = sizeof(T); i < sizeof bytes; ++i)
      if (bytes[i] != fill) return false;
    return true;
  }
};

// A probe circling the torus's shadow, tick k of a 1 kHz servo.
struct Ticker {
  SbTickInput in{};
  SbTickOutput out{};
  explicit Ticker(const SbShadowView* view) {
    in.struct_size = sizeof in;
    in.probe.struct_size = sizeof in.probe;
    in.probe.su_per_m = 20;
    in.probe.dt_s = 1e-3;
    in.view = view;
  }
  void at(uint64_t k) {
    const double t = double(k) * 1e-3, a = 2 * M_PI * 0.5 * t;
    in.probe.t_s = t;
    in.probe.position[0] = 0.9 * std::cos(a);
    in.probe.position[1] = 0.9 * std::sin(a);
    in.probe.position[2] = 0.2 * std::sin(3 * a);
    in.probe.velocity[0] = -0.9 * M_PI * std::sin(a);
    in.probe.velocity[1] = 0.9 * M_PI * std::cos(a);
    in.probe.velocity[2] = 0.6 * M_PI * std::cos(3 * a);
    in.tick_index = k;
    std::memset(&out, 0, sizeof out);
    out.struct_size = sizeof out;
  }
  // The host's own test of a tick's output: finite force, events within bounds.
  std::string output_problem() const {
    for (double f : out.force_n)
      if (!std::isfinite(f)) return "a force component is not finite";
    if (out.event_count > SB_TICK_MAX_EVENTS) return "event_count " + std::to_string(out.event_count) + " > 8";
    return "";
  }
};

// A device's servo callback as the host's: read the state, write zero force.
struct Callback final : sb::IServoCallback {
  sb::IDevice* device = nullptr;
  std::atomic<uint64_t> ticks{0}, failures{0};
  std::atomic<bool> on_main{false};
  std::thread::id main_id = std::this_thread::get_id();
  void tick(double t_s) noexcept override {
    if (std::this_thread::get_id() == main_id) on_main = true;
    SbDeviceState st{};
    st.struct_size = sizeof st;
    SbForce f{};
    f.struct_size = sizeof f;
    if (device->read_state(t_s, &st) != SB_OK || device->write_force(&f) != SB_OK) ++failures;
    ++ticks;
  }
};

struct ParamInfo {
  uint32_t index;
  SbParamInfo info;
};

Inst create(Env& env);

std::string status_text(int32_t s);

void expect_status(const char* call, int32_t got, int32_t want, const Inst& in);

// A short struct the plugin only reads: SB_ERR_SIZE, or SB_OK from a plugin that reads
// none of its fields (reading past the size is caught by the page after it).
void expect_input_refused(const char* call, int32_t got, const Inst& in);

// Runs fn on a new thread that is the haptic thread by the host's rules.
void on_haptic_thread(const std::function<void()>& fn);

SbFrameInput frame_input(const SbShadowView* view, double t);

SbEvent event(uint32_t type, double t, int32_t a, int32_t b, const char* name = nullptr);

SbSonifyInput sonify_input(double t);

// The kind's way to begin work: activate (mode, sonifier) or open (device). False with
// *why when a device cannot open here (no hardware): the caller skips what needs it.
bool start(Inst& in, std::string* why);

bool owns_servo(const Inst& in);

// Drives an owning device's own servo thread for a moment; *why on a failure.
std::string run_own_servo(Inst& in, int wanted_ticks);

// Work after start(): ticks, frames, events, state reads. Throws Failure on a bad status.
void exercise(Env& env, Inst& in, int ticks);

std::string build_or_why(Inst& in, core::Geometry* g);

std::vector<ParamInfo> param_infos(sb::IParameters* p);

inline bool numeric(const SbParamInfo& i) { return i.type != SB_PARAM_STRING; }
inline bool settable(const SbParamInfo& i) { return !(i.flags & SB_PARAM_READONLY); }
inline std::string pname(const SbParamInfo& i) { return std::string("parameter '") + (i.id ? i.id : "?") + "'"; }

// [SECTION] checks, by family (a verdict and its detail; a thrown Failure fails the check)

using Result = std::pair<Verdict, std::string>;

// plugin_checks_lifecycle.cpp: loading, instances, call order, refusals, exceptions.
Result check_load(Env& env);
Result check_create_destroy(Env& env);
Result check_call_order(Env& env);
Result check_illegal_calls(Env& env);
Result check_exceptions(Env& env);
// plugin_checks_params.cpp: parameters and deterministic builds.
Result check_params_round_trip(Env& env);
Result check_params_out_of_range(Env& env);
Result check_build_deterministic(Env& env);
// plugin_checks_servo.cpp: the servo tick's budget and threads.
Result check_tick_budget(Env& env);
Result check_tick_thread(Env& env);
// plugin_checks_structs.cpp: structs smaller and larger than this ABI's.
Result check_struct_size_smaller(Env& env);
Result check_struct_size_larger(Env& env);

}  // namespace sb::app::checks
