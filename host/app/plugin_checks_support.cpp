// The validator's stand-in host and shared helpers (plugin_checks.h).
#include "plugin_checks.h"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>

#include <core/clifford_torus.h>
#include <core/geometry_ops.h>
#include <core/shadow_index.h>
#include <core/thread_role.h>

namespace sb::app::checks {

std::unique_ptr<core::ShadowFrame> torus_frame(int n) {
  auto s = std::make_shared<core::Surface>(core::clifford_torus(uint32_t(n), uint32_t(n)));
  s->name = "validator torus";
  s->source_dim = 4;
  core::estimate_tangents(*s);  // kept for surfaces without tangents; the torus has analytic ones
  std::shared_ptr<const core::Surface> surface = s;
  std::vector<core::ShadowItemData> items;
  items.push_back({surface, nullptr, core::surface_index_for(surface), nullptr});
  return std::make_unique<core::ShadowFrame>(1, core::View4{}, std::move(items));
}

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

SbFrameInput frame_input(const SbShadowView* view, double t) {
  SbFrameInput f{};
  f.struct_size = sizeof f;
  f.t_s = t;
  f.view = view;
  return f;
}

SbEvent event(uint32_t type, double t, int32_t a, int32_t b, const char* name) {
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

}  // namespace sb::app::checks
