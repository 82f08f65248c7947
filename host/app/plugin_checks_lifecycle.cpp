// The validator's checks of loading, instances, call order, refusals and exceptions (plugin_checks.h).
#include "plugin_checks.h"

#include <cmath>
#include <functional>
#include <string>
#include <vector>

namespace sb::app::checks {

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

}  // namespace sb::app::checks
