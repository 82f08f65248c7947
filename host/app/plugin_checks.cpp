// The validator's checks, run in the child process (plugin_validator.h). Each check makes
// its own instances through the host's own loader, with stand-in services (audio that
// makes no sound, a still pointer, a scene that keeps its view) and a Clifford torus as
// the shadow a mode touches.
// Index
// [SECTION] stand-in host
// [SECTION] helpers: instances, threads, guarded buffers
// [SECTION] checks
// [SECTION] the child's main
#include "plugin_validator.h"

#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <thread>

#include <nlohmann/json.hpp>

#include <core/geometry_ops.h>
#include <core/shadow_frame.h>
#include <core/shadow_index.h>
#include <core/thread_role.h>
#include <loader/instances.h>

#include "app.h"  // assets_dir
#include "cli.h"  // parse_plugin_choice
#include "json_text.h"
#include "shadow_query_service.h"
#include "view_centre_service.h"

namespace sb::app {

const std::vector<std::string>& validator_check_names() {
  static const std::vector<std::string> names{
      "load",           "create_destroy",      "call_order",          "illegal_calls",
      "params_round_trip", "params_out_of_range", "build_deterministic", "tick_budget",
      "tick_thread",    "struct_size_smaller", "struct_size_larger",  "exceptions"};
  return names;
}

namespace {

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

// The Clifford torus (cos u, sin u, cos v, sin v), n by n: its shadow meets itself, so a
// mode sees sheets, crossings and depth.
std::unique_ptr<core::ShadowFrame> torus_frame(int n) {
  auto s = std::make_shared<core::Surface>();
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double u = 2 * M_PI * i / n, v = 2 * M_PI * j / n;
      s->positions.push_back({std::cos(u), std::sin(u), std::cos(v), std::sin(v)});
    }
  auto at = [n](int i, int j) { return uint32_t((j % n) * n + (i % n)); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      s->triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      s->triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  s->name = "validator torus";
  s->source_dim = 4;
  core::estimate_tangents(*s);
  std::shared_ptr<const core::Surface> surface = s;
  std::vector<core::ShadowItemData> items;
  items.push_back({surface, nullptr, core::surface_index_for(surface), nullptr});
  return std::make_unique<core::ShadowFrame>(1, core::View4{}, std::move(items));
}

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

Inst create(Env& env) {
  Inst in;
  std::string error;
  const std::string& id = env.record->id;
  switch (env.kind()) {
    case SB_KIND_OBJECT: in.object = env.host->create_object(id, &error); break;
    case SB_KIND_MODE: in.mode = env.host->create_mode(id, &error); break;
    case SB_KIND_DEVICE: in.device = env.host->create_device(id, &error); break;
    case SB_KIND_SONIFIER: in.sonifier = env.host->create_sonifier(id, &error); break;
    default: error = "unknown kind";
  }
  if (!in) throw Failure{"create returned null: " + error};
  for (const auto& [k, v] : env.params) {
    std::string why;
    if (!loader::set_param_text(in.params(), k, v, &why)) throw Failure{"--validate-params: " + why};
  }
  return in;
}

std::string status_text(int32_t s) {
  switch (s) {
    case SB_OK: return "SB_OK";
    case SB_ERR_INVALID_ARGUMENT: return "SB_ERR_INVALID_ARGUMENT";
    case SB_ERR_UNSUPPORTED: return "SB_ERR_UNSUPPORTED";
    case SB_ERR_EXCEPTION: return "SB_ERR_EXCEPTION";
    case SB_ERR_DEVICE: return "SB_ERR_DEVICE";
    case SB_ERR_IO: return "SB_ERR_IO";
    case SB_ERR_STATE: return "SB_ERR_STATE";
    case SB_ERR_SIZE: return "SB_ERR_SIZE";
    default: return "status " + std::to_string(s);
  }
}

void expect_status(const char* call, int32_t got, int32_t want, const Inst& in) {
  if (got == want) return;
  const std::string said = in.last_error();
  throw Failure{std::string(call) + " returned " + status_text(got) + ", expected " + status_text(want) +
                (said.empty() ? "" : " (plugin said: " + said + ")")};
}

// A short struct the plugin only reads: SB_ERR_SIZE, or SB_OK from a plugin that reads
// none of its fields (reading past the size is caught by the page after it).
void expect_input_refused(const char* call, int32_t got, const Inst& in) {
  if (got != SB_ERR_SIZE && got != SB_OK) expect_status(call, got, SB_ERR_SIZE, in);
}

// Runs fn on a new thread that is the haptic thread by the host's rules.
void on_haptic_thread(const std::function<void()>& fn) {
  std::exception_ptr error;
  std::thread t([&] {
    core::this_thread_role() = core::ThreadRole::Haptic;
    try {
      fn();
    } catch (...) {
      error = std::current_exception();
    }
  });
  t.join();
  if (error) std::rethrow_exception(error);
}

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

SbFrameInput frame_input(const SbShadowView* view, double t) {
  SbFrameInput f{};
  f.struct_size = sizeof f;
  f.t_s = t;
  f.view = view;
  return f;
}

SbEvent event(uint32_t type, double t, int32_t a, int32_t b, const char* name = nullptr) {
  SbEvent e{};
  e.struct_size = sizeof e;
  e.type = type;
  e.t_s = t;
  e.a = a;
  e.b = b;
  e.value[0] = 0.5;
  e.name = name;
  return e;
}

SbSonifyInput sonify_input(double t) {
  SbSonifyInput s{};
  s.struct_size = sizeof s;
  s.t_s = t;
  s.position[0] = std::cos(t);
  s.position[1] = std::sin(t);
  s.depth_w = 0.3 * std::sin(t);
  s.depth_min = -1;
  s.depth_max = 1;
  s.force_n = 0.5;
  s.in_contact = 1;
  return s;
}

// The kind's way to begin work: activate (mode, sonifier) or open (device). False with
// *why when a device cannot open here (no hardware): the caller skips what needs it.
bool start(Inst& in, std::string* why) {
  int32_t rc = SB_OK;
  if (in.mode) rc = in.mode->raw()->activate();
  else if (in.sonifier) rc = in.sonifier->raw()->activate();
  else if (in.device) {
    rc = in.device->raw()->open();
    if (rc != SB_OK && rc != SB_ERR_EXCEPTION) {
      *why = "open returned " + status_text(rc) + (in.last_error().empty() ? "" : ": " + in.last_error());
      return false;
    }
  }
  if (rc != SB_OK) {
    expect_status(in.mode ? "activate" : in.sonifier ? "activate" : "open", rc, SB_OK, in);
  }
  in.active = !in.object;
  if (in.device) in.device->raw()->set_output_enabled(1);
  return true;
}

bool owns_servo(const Inst& in) {
  if (!in.device) return false;
  SbDeviceCaps caps{};
  caps.struct_size = sizeof caps;
  return in.device->raw()->capabilities(&caps) == SB_OK && (caps.flags & SB_DEVICE_OWNS_SERVO_THREAD);
}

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

// Drives an owning device's own servo thread for a moment; *why on a failure.
std::string run_own_servo(Inst& in, int wanted_ticks) {
  Callback cb;
  cb.device = in.device->raw();
  const int32_t rc = in.device->raw()->start_servo(&cb);
  if (rc != SB_OK) return "start_servo returned " + status_text(rc) + " for a device that owns its servo thread";
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (cb.ticks < uint64_t(wanted_ticks) && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  in.device->raw()->stop_servo();
  const uint64_t after = cb.ticks;
  std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (cb.ticks != after) return "the callback still ran after stop_servo returned";
  if (after == 0) return "start_servo returned SB_OK but the callback never ran within 2 s";
  if (cb.on_main) return "the servo callback ran on the main thread";
  if (cb.failures) return std::to_string(cb.failures.load()) + " read_state/write_force calls failed inside the callback";
  return "";
}

// Work after start(): ticks, frames, events, state reads. Throws Failure on a bad status.
void exercise(Env& env, Inst& in, int ticks) {
  const SbShadowView* view = &env.frame->abi();
  if (in.mode) {
    SbFrameInput f = frame_input(view, 0);
    expect_status("frame", in.mode->raw()->frame(&f), SB_OK, in);
    std::string problem;
    int32_t bad = SB_OK;
    on_haptic_thread([&] {
      Ticker t(view);
      for (int k = 0; k < ticks && bad == SB_OK && problem.empty(); ++k) {
        t.at(uint64_t(k));
        bad = in.mode->raw()->tick(&t.in, &t.out);
        if (bad == SB_OK) problem = t.output_problem();
      }
    });
    expect_status("tick", bad, SB_OK, in);
    if (!problem.empty()) throw Failure{"tick: " + problem};
    f = frame_input(view, ticks * 1e-3);
    expect_status("frame", in.mode->raw()->frame(&f), SB_OK, in);
  } else if (in.sonifier) {
    const SbEvent events[] = {event(SB_EVENT_CONTACT, 0.01, 0, 3), event(SB_EVENT_CROSSING, 0.02, 1, 1),
                              event(SB_EVENT_CROSSING, 0.03, 2, 0), event(SB_EVENT_RELEASE, 0.04, 0, 3),
                              event(SB_EVENT_BUTTON, 0.05, 0, 1), event(SB_EVENT_CUSTOM, 0.06, 0, 0, "validator")};
    for (const SbEvent& e : events) expect_status("on_event", in.sonifier->raw()->on_event(&e), SB_OK, in);
    for (int k = 0; k < std::max(1, ticks / 10); ++k) {
      const SbSonifyInput s = sonify_input(k / 60.0);
      expect_status("update", in.sonifier->raw()->update(&s), SB_OK, in);
    }
  } else if (in.device) {
    if (owns_servo(in)) {
      if (std::string why = run_own_servo(in, std::min(ticks, 20)); !why.empty()) throw Failure{why};
      return;
    }
    int32_t bad_read = SB_OK, bad_write = SB_OK;
    on_haptic_thread([&] {
      for (int k = 0; k < ticks && bad_read == SB_OK && bad_write == SB_OK; ++k) {
        SbDeviceState st{};
        st.struct_size = sizeof st;
        bad_read = in.device->raw()->read_state(k * 1e-3, &st);
        SbForce f{};
        f.struct_size = sizeof f;
        bad_write = in.device->raw()->write_force(&f);
      }
    });
    expect_status("read_state", bad_read, SB_OK, in);
    expect_status("write_force", bad_write, SB_OK, in);
  }
}

std::string build_or_why(Inst& in, core::Geometry* g) {
  std::string error;
  return loader::build_geometry(*in.object, g, &error) ? "" : error;
}

struct ParamInfo {
  uint32_t index;
  SbParamInfo info;
};
std::vector<ParamInfo> param_infos(sb::IParameters* p) {
  std::vector<ParamInfo> out;
  if (!p) return out;
  for (uint32_t i = 0; i < p->count(); ++i) {
    SbParamInfo info{};
    info.struct_size = sizeof info;
    if (p->info(i, &info) != SB_OK) throw Failure{"info(" + std::to_string(i) + ") failed"};
    out.push_back({i, info});
  }
  return out;
}
bool numeric(const SbParamInfo& i) { return i.type != SB_PARAM_STRING; }
bool settable(const SbParamInfo& i) { return !(i.flags & SB_PARAM_READONLY); }
std::string pname(const SbParamInfo& i) { return std::string("parameter '") + (i.id ? i.id : "?") + "'"; }

// [SECTION] checks
using Result = std::pair<Verdict, std::string>;

Result check_load(Env& env) {
  env.registry.load_file(env.file);
  const loader::PluginRecord& r = env.registry.records().back();
  if (!r.loaded) return {Verdict::Fail, "refused by the loader: " + r.reason};
  env.record = &r;
  return {Verdict::Pass, r.id + " " + r.version + ", " + loader::kind_name(r.kind) + " plugin, ABI " +
                             std::to_string(r.abi_major) + "." + std::to_string(r.abi_minor)};
}

Result check_create_destroy(Env& env) {
  const int cycles = 20;
  for (int i = 0; i < cycles; ++i) {
    try {
      Inst in = create(env);
    } catch (const Failure& f) {
      return {Verdict::Fail, "cycle " + std::to_string(i + 1) + ": " + f.why};
    }
  }
  std::vector<Inst> alive;
  for (int i = 0; i < 4; ++i) alive.push_back(create(env));
  alive.clear();
  return {Verdict::Pass, std::to_string(cycles) + " create/destroy cycles, then 4 instances at once"};
}

Result check_call_order(Env& env) {
  std::string note;
  {
    Inst in = create(env);  // create -> destroy, never started
  }
  if (env.kind() == SB_KIND_OBJECT) {
    Inst in = create(env);
    core::Geometry g;
    for (int i = 0; i < 2; ++i)
      if (std::string why = build_or_why(in, &g); !why.empty()) throw Failure{"build " + std::to_string(i + 1) + ": " + why};
    for (const ParamInfo& p : param_infos(in.params())) {  // a rebuild after a (no-op) change
      if (!numeric(p.info) || !settable(p.info)) continue;
      double v = 0;
      if (in.params()->get(p.index, &v) == SB_OK) in.params()->set(p.index, v);
    }
    if (std::string why = build_or_why(in, &g); !why.empty()) throw Failure{"build after set: " + why};
    return {Verdict::Pass, "create-destroy; create-build-build-set-build-destroy"};
  }
  if (env.kind() == SB_KIND_DEVICE) {
    Inst in = create(env);
    SbDeviceCaps caps{};
    caps.struct_size = sizeof caps;
    expect_status("capabilities before open", in.device->raw()->capabilities(&caps), SB_OK, in);
  }
  Inst in = create(env);
  std::string why;
  if (!start(in, &why)) return {Verdict::Pass, "create-destroy; capabilities before open (" + why + ": calls after open not checked)"};
  exercise(env, in, 50);
  in.stop();
  if (!start(in, &why)) throw Failure{"the second start failed: " + why};
  exercise(env, in, 20);
  in.stop();
  const char* seq = env.kind() == SB_KIND_MODE ? "create-destroy; activate-frame-tick*50-frame-deactivate, twice"
                    : env.kind() == SB_KIND_DEVICE ? "create-destroy; capabilities before open; open-read/write-close, twice"
                                                   : "create-destroy; activate-on_event-update-deactivate, twice";
  return {Verdict::Pass, seq};
}

Result check_illegal_calls(Env& env) {
  Inst in = create(env);
  int checked = 0;
  if (in.query("sb.validator.no_such_interface.v1") != nullptr)
    throw Failure{"query_interface of an unknown id returned non-null"};
  ++checked;
  if (sb::IParameters* p = in.params()) {
    const uint32_t n = p->count();
    SbParamInfo info{};
    info.struct_size = sizeof info;
    double v = 0;
    char buf[8];
    uint32_t needed = 0;
    expect_status("info(count)", p->info(n, &info), SB_ERR_INVALID_ARGUMENT, in);
    expect_status("get(count)", p->get(n, &v), SB_ERR_INVALID_ARGUMENT, in);
    expect_status("set(count)", p->set(n, 0.0), SB_ERR_INVALID_ARGUMENT, in);
    expect_status("get_string(count)", p->get_string(n, buf, sizeof buf, &needed), SB_ERR_INVALID_ARGUMENT, in);
    expect_status("set_string(count)", p->set_string(n, "x"), SB_ERR_INVALID_ARGUMENT, in);
    checked += 5;
    for (const ParamInfo& q : param_infos(p)) {
      if (q.info.type == SB_PARAM_STRING) {
        expect_status(("get on string " + pname(q.info)).c_str(), p->get(q.index, &v), SB_ERR_INVALID_ARGUMENT, in);
        expect_status(("set on string " + pname(q.info)).c_str(), p->set(q.index, 1.0), SB_ERR_INVALID_ARGUMENT, in);
        expect_status(("set_string(null) on " + pname(q.info)).c_str(), p->set_string(q.index, nullptr),
                      SB_ERR_INVALID_ARGUMENT, in);
      } else {
        expect_status(("set_string on numeric " + pname(q.info)).c_str(), p->set_string(q.index, "1"),
                      SB_ERR_INVALID_ARGUMENT, in);
        expect_status(("get_string on numeric " + pname(q.info)).c_str(),
                      p->get_string(q.index, buf, sizeof buf, &needed), SB_ERR_INVALID_ARGUMENT, in);
      }
      checked += 2;
    }
    if (p->count() != n) throw Failure{"count() changed between calls"};
  }
  if (in.device) {
    SbDeviceState st{};
    st.struct_size = sizeof st;
    SbForce f{};
    f.struct_size = sizeof f;
    expect_status("read_state before open", in.device->raw()->read_state(0, &st), SB_ERR_STATE, in);
    // write_force before open may be refused or ignored: either renders nothing.
    if (const int32_t rc = in.device->raw()->write_force(&f); rc != SB_OK && rc != SB_ERR_STATE)
      expect_status("write_force before open", rc, SB_ERR_STATE, in);
    checked += 2;
    std::string why;
    if (start(in, &why) && !owns_servo(in)) {
      Callback cb;
      cb.device = in.device->raw();
      expect_status("start_servo on a device that does not own its servo thread", in.device->raw()->start_servo(&cb),
                    SB_ERR_UNSUPPORTED, in);
      ++checked;
    }
  }
  return {Verdict::Pass, std::to_string(checked) + " refusals: unknown interface, parameter index past count, "
                         "wrong value type" + (in.device ? ", device calls before open" : std::string())};
}

Result check_params_round_trip(Env& env) {
  Inst in = create(env);
  sb::IParameters* p = in.params();
  if (!p || p->count() == 0) return {Verdict::Skip, "the plugin has no parameters"};
  std::vector<std::string> ids;
  int values = 0;
  for (const ParamInfo& q : param_infos(p)) {
    const SbParamInfo& i = q.info;
    if (!i.id || !*i.id) throw Failure{"parameter " + std::to_string(q.index) + " has no id"};
    for (const char* c = i.id; *c; ++c)
      if (!((*c >= 'a' && *c <= 'z') || (*c >= '0' && *c <= '9') || *c == '_'))
        throw Failure{pname(i) + ": the id is not [a-z0-9_]"};
    if (std::find(ids.begin(), ids.end(), i.id) != ids.end()) throw Failure{pname(i) + " is declared twice"};
    ids.push_back(i.id);
    if (i.type > SB_PARAM_STRING) throw Failure{pname(i) + ": unknown type " + std::to_string(i.type)};
    if (!settable(i)) continue;
    if (i.type == SB_PARAM_STRING) {
      const std::string want = "validator round trip \xc3\xa4";
      expect_status(("set_string " + pname(i)).c_str(), p->set_string(q.index, want.c_str()), SB_OK, in);
      uint32_t needed = 0;
      std::vector<char> buf(want.size() + 16, 'x');
      expect_status(("get_string " + pname(i)).c_str(), p->get_string(q.index, buf.data(), uint32_t(buf.size()), &needed),
                    SB_OK, in);
      if (buf.data() != want || needed != want.size() + 1)
        throw Failure{pname(i) + ": set_string then get_string gave '" + std::string(buf.data()) + "'"};
      char small[5];
      std::memset(small, 'x', sizeof small);
      p->get_string(q.index, small, sizeof small, &needed);
      if (small[4] != '\0' || std::strncmp(small, want.c_str(), 4) != 0)
        throw Failure{pname(i) + ": get_string into a 5-byte buffer did not truncate with a NUL"};
      ++values;
      continue;
    }
    if (!(i.min_value <= i.default_value && i.default_value <= i.max_value))
      throw Failure{pname(i) + ": the default " + std::to_string(i.default_value) + " is outside [" +
                    std::to_string(i.min_value) + ", " + std::to_string(i.max_value) + "]"};
    double got = 0;
    expect_status(("get " + pname(i)).c_str(), p->get(q.index, &got), SB_OK, in);
    if (got != i.default_value)
      throw Failure{pname(i) + ": a new instance holds " + std::to_string(got) + ", not the declared default " +
                    std::to_string(i.default_value)};
    std::vector<double> tries{i.min_value, i.max_value, i.default_value};
    if (i.type == SB_PARAM_DOUBLE) tries.push_back(i.min_value + (i.max_value - i.min_value) * 0.375);
    else if (i.max_value - i.min_value >= 2) tries.push_back(std::round(i.min_value + (i.max_value - i.min_value) / 3));
    for (double v : tries) {
      if (!std::isfinite(v)) continue;
      expect_status(("set " + pname(i)).c_str(), p->set(q.index, v), SB_OK, in);
      expect_status(("get " + pname(i)).c_str(), p->get(q.index, &got), SB_OK, in);
      if (got != v) throw Failure{pname(i) + ": set " + std::to_string(v) + ", got back " + std::to_string(got)};
      ++values;
    }
    p->set(q.index, i.default_value);
  }
  return {Verdict::Pass, std::to_string(values) + " values set and read back over " + std::to_string(ids.size()) +
                             " parameters (ids, defaults within range)"};
}

Result check_params_out_of_range(Env& env) {
  Inst in = create(env);
  sb::IParameters* p = in.params();
  int refused = 0;
  for (const ParamInfo& q : param_infos(p)) {
    const SbParamInfo& i = q.info;
    if (!numeric(i) || !settable(i)) continue;
    double before = 0, got = 0;
    p->get(q.index, &before);
    for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                       -std::numeric_limits<double>::infinity()}) {
      expect_status(("set(" + std::to_string(bad) + ") on " + pname(i)).c_str(), p->set(q.index, bad),
                    SB_ERR_INVALID_ARGUMENT, in);
      p->get(q.index, &got);
      if (got != before) throw Failure{pname(i) + ": a refused non-finite value changed it to " + std::to_string(got)};
      ++refused;
    }
    // Finite values outside [min, max] are clamped (params.h), never stored as given.
    const double span = i.max_value - i.min_value + 1;
    const std::pair<double, double> outside[] = {{i.max_value + span, i.max_value}, {i.min_value - span, i.min_value}};
    for (auto [v, want] : outside) {
      if (!std::isfinite(v)) continue;
      expect_status(("set(" + std::to_string(v) + ") on " + pname(i)).c_str(), p->set(q.index, v), SB_OK, in);
      p->get(q.index, &got);
      if (got != want)
        throw Failure{pname(i) + ": set(" + std::to_string(v) + ") outside [" + std::to_string(i.min_value) + ", " +
                      std::to_string(i.max_value) + "] left " + std::to_string(got) + ", not the clamped " +
                      std::to_string(want)};
      ++refused;
    }
    p->set(q.index, before);
  }
  if (refused == 0) return {Verdict::Skip, "the plugin has no settable numeric parameters"};
  return {Verdict::Pass, std::to_string(refused) + " out-of-range values: non-finite refused, finite clamped"};
}

bool same(const core::Geometry& a, const core::Geometry& b, std::string* where) {
  if (a.surfaces.size() != b.surfaces.size() || a.curves.size() != b.curves.size()) {
    *where = "a different number of parts";
    return false;
  }
  for (size_t s = 0; s < a.surfaces.size(); ++s) {
    if (a.surfaces[s].positions != b.surfaces[s].positions || a.surfaces[s].triangles != b.surfaces[s].triangles) {
      *where = "surface " + std::to_string(s) + " differs";
      return false;
    }
  }
  for (size_t c = 0; c < a.curves.size(); ++c) {
    if (a.curves[c].positions != b.curves[c].positions) {
      *where = "curve " + std::to_string(c) + " differs";
      return false;
    }
  }
  return true;
}

Result check_build_deterministic(Env& env) {
  if (env.kind() != SB_KIND_OBJECT) return {Verdict::Skip, "only objects build"};
  Inst a = create(env), b = create(env);
  core::Geometry g1, g2, g3, g4;
  for (auto [in, g] : {std::pair{&a, &g1}, {&a, &g2}, {&b, &g3}})
    if (std::string why = build_or_why(*in, g); !why.empty()) throw Failure{"build: " + why};
  std::string where;
  if (!same(g1, g2, &where)) return {Verdict::Fail, "two builds of one instance differ: " + where};
  if (!same(g1, g3, &where)) return {Verdict::Fail, "builds of two instances differ: " + where};
  // A change and back gives the first geometry again.
  for (const ParamInfo& q : param_infos(a.params())) {
    if (!numeric(q.info) || !settable(q.info) || !(q.info.flags & SB_PARAM_REBUILD)) continue;
    double v = 0;
    a.params()->get(q.index, &v);
    const double other = v == q.info.min_value ? q.info.max_value : q.info.min_value;
    if (q.info.type == SB_PARAM_DOUBLE || q.info.max_value - q.info.min_value < 1e6) {
      a.params()->set(q.index, q.info.type == SB_PARAM_DOUBLE ? (v + other) / 2 : v == q.info.min_value ? v + 1 : v - 1);
      core::Geometry changed;
      build_or_why(a, &changed);  // may fail for some values; only the way back matters
      a.params()->set(q.index, v);
      break;
    }
  }
  if (std::string why = build_or_why(a, &g4); !why.empty()) throw Failure{"build after a change and back: " + why};
  if (!same(g1, g4, &where)) return {Verdict::Fail, "a change of a parameter and back gives other geometry: " + where};
  return {Verdict::Pass, "identical geometry from two builds, two instances, and after a change and back"};
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  size_t i = size_t(std::ceil(q * double(v.size()))) - 1;
  return v[std::min(i, v.size() - 1)];
}

Result check_tick_budget(Env& env) {
  if (env.kind() != SB_KIND_MODE && env.kind() != SB_KIND_DEVICE)
    return {Verdict::Skip, std::string(loader::kind_name(env.kind())) + " plugins are not called from the servo tick"};
  Inst in = create(env);
  std::string why;
  if (!start(in, &why)) return {Verdict::Skip, why};
  if (owns_servo(in)) return {Verdict::Skip, "the device runs its own servo thread; the host does not time it"};
  const SbShadowView* view = &env.frame->abi();
  const size_t n = env.tick_samples;
  double best_p999 = 0, best_median = 0;
  size_t preempted = 0, best_count = 0;
  int32_t bad = SB_OK;
  for (int round = 0; round < 3 && bad == SB_OK; ++round) {
    std::vector<double> us;  // reserved here, not grown in the timed loop
    us.reserve(n);
    on_haptic_thread([&] {
      Ticker t(view);
      for (size_t k = 0; k < n && bad == SB_OK; ++k) {
        t.at(round * n + k);
        SbDeviceState st{};
        st.struct_size = sizeof st;
        SbForce f{};
        f.struct_size = sizeof f;
        rusage r0{}, r1{};
        ::getrusage(RUSAGE_THREAD, &r0);
        const auto t0 = std::chrono::steady_clock::now();
        if (in.mode) bad = in.mode->raw()->tick(&t.in, &t.out);
        else if ((bad = in.device->raw()->read_state(t.in.probe.t_s, &st)) == SB_OK) bad = in.device->raw()->write_force(&f);
        const auto t1 = std::chrono::steady_clock::now();
        ::getrusage(RUSAGE_THREAD, &r1);
        // A call the scheduler took the CPU from (an involuntary switch and no voluntary
        // one) measures the machine's load, not the plugin: it is left out. A call that
        // slept, waited or locked switches voluntarily and is counted.
        if (r1.ru_nivcsw != r0.ru_nivcsw && r1.ru_nvcsw == r0.ru_nvcsw) {
          ++preempted;
          continue;
        }
        us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      }
    });
    if (bad != SB_OK || us.empty()) continue;
    // The best of three rounds: a disturbance hits one round, a slow tick every round.
    const double p = percentile(us, 0.999);
    if (best_count == 0 || p < best_p999) {
      best_p999 = p;
      best_median = percentile(us, 0.5);
      best_count = us.size();
    }
  }
  expect_status(in.mode ? "tick" : "read_state/write_force", bad, SB_OK, in);
  if (best_count == 0) return {Verdict::Skip, "every timed call was preempted by the scheduler; nothing to judge"};
  char text[260];
  std::snprintf(text, sizeof text,
                "median %.2f us, p99.9 %.2f us against a budget of %.0f us (best of 3 rounds of %zu calls; %zu "
                "preempted calls left out)",
                best_median, best_p999, env.budget_us, n, preempted);
  if (best_p999 > env.budget_us) return {Verdict::Fail, std::string("over budget: ") + text};
  return {Verdict::Pass, text};
}

Result check_tick_thread(Env& env) {
  if (env.kind() != SB_KIND_MODE && env.kind() != SB_KIND_DEVICE)
    return {Verdict::Skip, std::string(loader::kind_name(env.kind())) + " plugins are called on the main thread only"};
  Inst in = create(env);
  std::string why;
  if (!start(in, &why)) return {Verdict::Skip, why};
  if (owns_servo(in)) {
    if (std::string w = run_own_servo(in, 20); !w.empty()) throw Failure{w};
    return {Verdict::Pass, "the device's own servo thread ran the callback, and stopped with stop_servo"};
  }
  // Two haptic threads in turn (a device swap changes the servo thread), while the main
  // thread sets parameters to their current values (set may run while the tick runs). The
  // first thread stays alive until the second is done, so the two are surely distinct.
  sb::IParameters* p = in.params();
  std::vector<ParamInfo> infos = param_infos(p);
  int32_t bad[2] = {SB_OK, SB_OK};
  std::string problem[2];
  std::atomic<bool> done[2] = {false, false};
  std::atomic<bool> release{false};
  auto ticks = [&](int pass) {
    core::this_thread_role() = core::ThreadRole::Haptic;
    Ticker t(&env.frame->abi());
    for (int k = 0; k < 300 && bad[pass] == SB_OK && problem[pass].empty(); ++k) {
      t.at(uint64_t(pass * 300 + k));
      if (in.mode) {
        bad[pass] = in.mode->raw()->tick(&t.in, &t.out);
        if (bad[pass] == SB_OK) problem[pass] = t.output_problem();
      } else {
        SbDeviceState st{};
        st.struct_size = sizeof st;
        SbForce f{};
        f.struct_size = sizeof f;
        if ((bad[pass] = in.device->raw()->read_state(k * 1e-3, &st)) == SB_OK) bad[pass] = in.device->raw()->write_force(&f);
      }
    }
    done[pass] = true;
  };
  auto set_while = [&](std::atomic<bool>& until) {
    while (!until) {
      for (const ParamInfo& q : infos) {
        double v = 0;
        if (numeric(q.info) && settable(q.info) && p->get(q.index, &v) == SB_OK) p->set(q.index, v);
      }
      std::this_thread::yield();
    }
  };
  std::thread first([&] {
    ticks(0);
    while (!release) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  });
  set_while(done[0]);
  std::thread second([&] { ticks(1); });
  set_while(done[1]);
  release = true;
  second.join();
  first.join();
  for (int pass = 0; pass < 2; ++pass) {
    const std::string which = pass == 0 ? "on a first haptic thread" : "on a second haptic thread";
    if (bad[pass] != SB_OK)
      throw Failure{(in.mode ? "tick " : "read_state/write_force ") + which + " returned " + status_text(bad[pass]) +
                    (in.last_error().empty() ? "" : ": " + in.last_error())};
    if (!problem[pass].empty()) throw Failure{"tick " + which + ": " + problem[pass]};
  }
  return {Verdict::Pass, "300 calls on each of two threads other than main, parameters set meanwhile"};
}

Result check_struct_size_smaller(Env& env) {
  constexpr size_t SMALL = 8;  // struct_size and its padding only
  Inst in = create(env);
  int checked = 0;
  if (sb::IParameters* p = in.params(); p && p->count() > 0) {
    PageEnd b(SMALL);
    expect_status("info with a short SbParamInfo", p->info(0, b.as<SbParamInfo>()), SB_ERR_SIZE, in);
    ++checked;
  }
  if (in.device) {
    {
      PageEnd b(SMALL);
      expect_status("capabilities with a short SbDeviceCaps", in.device->raw()->capabilities(b.as<SbDeviceCaps>()),
                    SB_ERR_SIZE, in);
      ++checked;
    }
    std::string why;
    if (start(in, &why)) {
      PageEnd s(SMALL), f(SMALL);
      expect_status("read_state with a short SbDeviceState", in.device->raw()->read_state(0, s.as<SbDeviceState>()),
                    SB_ERR_SIZE, in);
      expect_input_refused("write_force with a short SbForce", in.device->raw()->write_force(f.as<SbForce>()), in);
      checked += 2;
    }
  }
  if (in.sonifier) {
    std::string why;
    start(in, &why);
    PageEnd e(SMALL), s(SMALL);
    expect_input_refused("on_event with a short SbEvent", in.sonifier->raw()->on_event(e.as<SbEvent>()), in);
    expect_input_refused("update with a short SbSonifyInput", in.sonifier->raw()->update(s.as<SbSonifyInput>()), in);
    checked += 2;
  }
  if (checked == 0) return {Verdict::Skip, "no struct crosses to this plugin that it must check (no parameters)"};
  return {Verdict::Pass, std::to_string(checked) + " structs of 8 bytes (before an unreadable page) refused with SB_ERR_SIZE, "
                                                  "nothing read or written past them"};
}

Result check_struct_size_larger(Env& env) {
  Inst in = create(env);
  int checked = 0;
  if (sb::IParameters* p = in.params(); p && p->count() > 0) {
    Larger<SbParamInfo> b(SbParamInfo{});
    expect_status("info with a larger SbParamInfo", p->info(0, b.get()), SB_OK, in);
    if (!b.tail_untouched()) throw Failure{"info wrote past sizeof(SbParamInfo)"};
    ++checked;
  }
  if (in.device) {
    Larger<SbDeviceCaps> c(SbDeviceCaps{});
    expect_status("capabilities with a larger SbDeviceCaps", in.device->raw()->capabilities(c.get()), SB_OK, in);
    if (!c.tail_untouched()) throw Failure{"capabilities wrote past sizeof(SbDeviceCaps)"};
    ++checked;
    std::string why;
    if (start(in, &why) && !owns_servo(in)) {
      Larger<SbDeviceState> s(SbDeviceState{});
      Larger<SbForce> f(SbForce{}, 0);
      int32_t rs = SB_OK, wf = SB_OK;
      on_haptic_thread([&] {
        rs = in.device->raw()->read_state(0, s.get());
        wf = in.device->raw()->write_force(f.get());
      });
      expect_status("read_state with a larger SbDeviceState", rs, SB_OK, in);
      if (!s.tail_untouched()) throw Failure{"read_state wrote past sizeof(SbDeviceState)"};
      expect_status("write_force with a larger SbForce", wf, SB_OK, in);
      checked += 2;
    }
  }
  if (in.sonifier) {
    std::string why;
    start(in, &why);
    Larger<SbEvent> e(event(SB_EVENT_CONTACT, 0.1, 0, 0), 0);
    Larger<SbSonifyInput> s(sonify_input(0.1), 0);
    expect_status("on_event with a larger SbEvent", in.sonifier->raw()->on_event(e.get()), SB_OK, in);
    expect_status("update with a larger SbSonifyInput", in.sonifier->raw()->update(s.get()), SB_OK, in);
    checked += 2;
  }
  if (in.mode) {
    std::string why;
    start(in, &why);
    const SbShadowView* view = &env.frame->abi();
    Ticker t(view);
    t.at(1);
    SbTickInput tin = t.in;
    Larger<SbTickInput> li(tin, 0);
    Larger<SbTickOutput> lo(SbTickOutput{});
    std::memset(lo.get(), 0, sizeof(SbTickOutput));
    lo.get()->struct_size = uint32_t(sizeof(SbTickOutput) + EXTRA);
    int32_t rc = SB_OK;
    on_haptic_thread([&] { rc = in.mode->raw()->tick(li.get(), lo.get()); });
    expect_status("tick with a larger SbTickInput and SbTickOutput", rc, SB_OK, in);
    if (!lo.tail_untouched()) throw Failure{"tick wrote past sizeof(SbTickOutput)"};
    SbFrameInput f = frame_input(view, 0.1);
    Larger<SbFrameInput> lf(f, 0);
    expect_status("frame with a larger SbFrameInput", in.mode->raw()->frame(lf.get()), SB_OK, in);
    checked += 2;
  }
  if (checked == 0) return {Verdict::Skip, "no struct crosses to this plugin (no parameters)"};
  return {Verdict::Pass, std::to_string(checked) + " calls with structs 64 bytes larger than this ABI's, as a newer "
                                                  "peer sends them: accepted, nothing written past the known fields"};
}

Result check_exceptions(Env& env) {
  // Odd but legal settings: every string empty, every string a missing file, each number
  // at its minimum. Errors are fine; an exception is not (caught, it disables the plugin;
  // escaping, it ends the process).
  struct Setting {
    std::string what;
    std::function<void(sb::IParameters*, const std::vector<ParamInfo>&)> apply;
  };
  std::vector<Setting> settings;
  auto strings_to = [](const char* text) {
    return [text](sb::IParameters* p, const std::vector<ParamInfo>& infos) {
      for (const ParamInfo& q : infos)
        if (q.info.type == SB_PARAM_STRING && settable(q.info)) p->set_string(q.index, text);
    };
  };
  settings.push_back({"the defaults", [](sb::IParameters*, const std::vector<ParamInfo>&) {}});
  {
    Inst probe = create(env);
    const std::vector<ParamInfo> infos = param_infos(probe.params());
    bool any_string = false;
    for (const ParamInfo& q : infos) {
      if (q.info.type == SB_PARAM_STRING && settable(q.info)) any_string = true;
      if (numeric(q.info) && settable(q.info) && std::isfinite(q.info.min_value)) {
        const uint32_t i = q.index;
        const double lo = q.info.min_value;
        settings.push_back({pname(q.info) + " at its minimum",
                            [i, lo](sb::IParameters* p, const std::vector<ParamInfo>&) { p->set(i, lo); }});
      }
    }
    if (any_string) {
      settings.push_back({"every string parameter empty", strings_to("")});
      settings.push_back({"every string parameter a missing file", strings_to("/nonexistent/shadowbench-validator/missing.file")});
    }
  }
  for (const Setting& s : settings) {
    Inst in = create(env);
    s.apply(in.params(), param_infos(in.params()));
    std::string why;
    try {
      if (in.object) {
        core::Geometry g;
        build_or_why(in, &g);
      } else if (start(in, &why)) {
        exercise(env, in, 20);
      }
    } catch (const Failure&) {
      // A failing call is this setting's right; only an exception counts here.
    }
    const loader::HostContext* ctx = in.context();
    const bool threw = (in.object && in.object->disabled()) || (in.mode && in.mode->disabled()) ||
                       (in.device && in.device->disabled()) || (in.sonifier && in.sonifier->disabled()) ||
                       (ctx && ctx->last_error().find("threw") != std::string::npos);
    if (threw)
      return {Verdict::Fail, "with " + s.what + " a call threw" + (ctx && !ctx->last_error().empty() ? ": " + ctx->last_error() : "")};
  }
  return {Verdict::Pass, std::to_string(settings.size()) + " settings (defaults, each number at its minimum, odd strings): "
                                                           "no exception escaped or was caught"};
}

}  // namespace

// [SECTION] the child's main

int validate_plugin_child(int argc, char** argv) {
  if (argc < 8) return 2;
  core::this_thread_role() = core::ThreadRole::Main;
  Env env;
  env.file = argv[2];
  const size_t first = size_t(std::strtoul(argv[3], nullptr, 10));
  const int fd = int(std::strtol(argv[4], nullptr, 10));
  env.tick_samples = uint32_t(std::max(10ul, std::strtoul(argv[5], nullptr, 10)));
  env.budget_us = std::strtod(argv[6], nullptr);
  if (*argv[7]) {
    std::string why;
    if (auto c = parse_plugin_choice(std::string("x:") + argv[7], &why)) env.params = c->params;
  }
  env.frame = torus_frame(24);
  FILE* out = ::fdopen(fd, "w");
  if (!out) return 2;
  auto say = [&](const nlohmann::json& j) {
    std::fprintf(out, "%s\n", json_text(j).c_str());
    std::fflush(out);
  };
  using Check = Result (*)(Env&);
  static const Check checks[] = {check_load,           check_create_destroy,     check_call_order,
                                 check_illegal_calls,  check_params_round_trip,  check_params_out_of_range,
                                 check_build_deterministic, check_tick_budget,   check_tick_thread,
                                 check_struct_size_smaller, check_struct_size_larger, check_exceptions};
  const auto& names = validator_check_names();
  static_assert(sizeof checks / sizeof checks[0] == 12);
  // A child that starts after check 0 loads the file again first (quietly: check 0 said how it went).
  if (first > 0) {
    env.registry.load_file(env.file);
    if (env.registry.records().back().loaded) env.record = &env.registry.records().back();
  }
  for (size_t i = first; i < names.size(); ++i) {
    if (i > 0 && !env.record) {
      say({{"result", i}, {"verdict", "skip"}, {"detail", "the library did not load"}});
      continue;
    }
    say({{"begin", i}});
    Result r;
    try {
      r = checks[i](env);
    } catch (const Failure& f) {
      r = {Verdict::Fail, f.why};
    }
    env.log.drain([](const loader::LogLine&) {});
    say({{"result", i}, {"verdict", verdict_name(r.first)}, {"detail", r.second}});
    // After a failure the next check starts in a fresh process: a plugin the host has
    // disabled, or state the failure left, does not spill into it.
    if (r.first == Verdict::Fail && i > 0 && i + 1 < names.size()) {
      say({{"restart", true}});
      break;
    }
  }
  std::fclose(out);
  return 0;
}

}  // namespace sb::app
