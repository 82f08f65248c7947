// The validator's checks of structs smaller and larger than this ABI's (plugin_checks.h).
#include "plugin_checks.h"

#include <cstring>

namespace sb::app::checks {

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

}  // namespace sb::app::checks
