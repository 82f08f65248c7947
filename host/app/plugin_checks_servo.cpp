// The validator's checks of the servo tick: its time budget and its threads (plugin_checks.h).
#include "plugin_checks.h"

#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>
#include <vector>

#include <core/thread_role.h>

namespace sb::app::checks {

namespace {

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  size_t i = size_t(std::ceil(q * double(v.size()))) - 1;
  return v[std::min(i, v.size() - 1)];
}

}  // namespace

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

}  // namespace sb::app::checks
