// The Safety tests of the servo loop: the real ServoLoop in lockstep with the simulated
// device and the fixture modes loaded from their .so files. Lockstep makes every number
// here deterministic; nothing asserts wall-clock durations except the 5 ms sleeper
// against a 1 ms budget.
#include <chrono>
#include <cstring>
#include <functional>
#include <string>
#include <thread>

#include "plugin_fixture.h"

namespace {

using namespace sb;
using namespace sb::test;
using haptics::RunKind;
using haptics::ServoConfig;

constexpr double MAX_N = 3.3;  // the simulated device's declared maximum
constexpr double EPS = 1e-12;

std::vector<std::string> custom_events(haptics::ServoLoop& loop) {
  std::vector<std::string> names;
  loop.drain_events([&](const SbEvent& e) {
    if (e.type == SB_EVENT_CUSTOM && e.name) names.push_back(e.name);
  });
  return names;
}

size_t count_of(const std::vector<std::string>& v, const char* name) {
  size_t n = 0;
  for (const auto& s : v) n += s == name;
  return n;
}

TEST(ServoLoopSafety, HugeForceNeverExceedsDeviceMaximum) {
  Rig rig;
  ASSERT_TRUE(rig.device);
  IMode* m = rig.mode(SB_TEST_HUGE_FORCE_SO);
  ASSERT_TRUE(m);
  ASSERT_TRUE(rig.loop->set_mode(m));
  ASSERT_EQ(rig.loop->start(RunKind::Lockstep), SB_OK);
  ASSERT_EQ(rig.loop->run_ticks(3000), SB_OK);
  rig.loop->stop();
  const auto rec = recorded(rig.device);
  ASSERT_GE(rec.size(), 3000u);
  double peak = 0;
  for (const Sample& s : rec) {
    ASSERT_LE(s.length(), MAX_N + EPS) << "t=" << s.t;
    peak = std::max(peak, s.length());
  }
  EXPECT_GT(peak, 0.999 * MAX_N);  // clamped, not just switched off
  EXPECT_GT(rig.loop->safety_counters().clamped_ticks, 2900u);
  EXPECT_LE(rig.loop->force_max_n(), MAX_N + EPS);
  EXPECT_EQ(rec.back().length(), 0.0);  // stop() zeroed the force before disabling output
}

TEST(ServoLoopSafety, AlternatingMaxIsRateLimited) {
  Rig rig;
  ASSERT_TRUE(rig.device);
  IMode* m = rig.mode(SB_TEST_ALTERNATING_SO);
  ASSERT_TRUE(m);
  rig.loop->set_mode(m);
  rig.loop->start(RunKind::Lockstep);
  rig.loop->run_ticks(3000);
  rig.loop->stop();
  const auto rec = recorded(rig.device);
  ASSERT_GE(rec.size(), 3000u);
  double peak = 0;
  for (size_t i = 1; i < 3000; ++i) {
    ASSERT_LE(rec[i].length(), MAX_N + EPS);
    const double d[3] = {rec[i].f[0] - rec[i - 1].f[0], rec[i].f[1] - rec[i - 1].f[1], rec[i].f[2] - rec[i - 1].f[2]};
    ASSERT_LE(std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]), MAX_N / 20 + 1e-9) << "tick " << i;
    peak = std::max(peak, rec[i].length());
  }
  EXPECT_GT(peak, 0.0);  // it did engage
}

TEST(ServoLoopSafety, NonFiniteForceIsZeroWithinOneTickAndLatched) {
  Rig rig;
  ASSERT_TRUE(rig.device);
  IMode* m = rig.mode(SB_TEST_NAN_FORCE_SO);
  ASSERT_TRUE(m);
  rig.loop->set_mode(m);  // set before start: mode tick k == loop tick k
  rig.loop->start(RunKind::Lockstep);
  rig.loop->run_ticks(1500);
  const auto rec = recorded(rig.device);
  ASSERT_GE(rec.size(), 1500u);
  EXPECT_GT(rec[499].length(), 0.1);  // ramping in, 0.25 s in
  for (size_t i = 500; i < 1500; ++i) ASSERT_EQ(rec[i].length(), 0.0) << "tick " << i;
  EXPECT_EQ(rig.loop->safety_counters().faults, 4u);  // ticks 500, 800, 1100, 1400
  const auto ev = custom_events(*rig.loop);
  EXPECT_EQ(count_of(ev, "safety_fault"), 1u);  // one per latch
  const haptics::ProbeSnapshot p = rig.loop->latest_probe();
  EXPECT_EQ(p.tick_index, 1499u);
  EXPECT_EQ(p.force_n[1], 0.0);

  // A mode switch clears the latch; the force ramps in again from zero.
  IMode* m2 = rig.mode(SB_TEST_NAN_FORCE_SO);
  ASSERT_TRUE(rig.loop->set_mode(m2));
  rig.loop->run_ticks(400);
  rig.loop->stop();
  const auto rec2 = recorded(rig.device);
  EXPECT_EQ(rec2[1500].length(), 0.0);
  EXPECT_GT(rec2[1899].length(), 0.1);
}

TEST(ServoLoopSafety, OverrunZeroesThatTick) {
  ServoConfig cfg;
  cfg.tick_budget_us = 1000;  // the real budget: the sleeper's 5 ms always overruns it
  Rig rig(cfg);
  ASSERT_TRUE(rig.device);
  IMode* m = rig.mode(SB_TEST_SLEEPER_SO);
  ASSERT_TRUE(m);
  rig.loop->set_mode(m);
  rig.loop->start(RunKind::Lockstep);
  rig.loop->run_ticks(1000);
  rig.loop->stop();
  const auto rec = recorded(rig.device);
  ASSERT_GE(rec.size(), 1000u);
  for (size_t k = 199; k < 1000; k += 200) EXPECT_EQ(rec[k].length(), 0.0) << "sleeper tick " << k;
  // On a loaded machine other ticks may overrun too (then they are zero as well).
  EXPECT_GE(rig.loop->safety_counters().overruns, 5u);
  EXPECT_GE(count_of(custom_events(*rig.loop), "tick_overrun"), 5u);
  EXPECT_GE(rig.loop->stats().max_us, 5000.0);  // the whole tick included the sleep
}

// The force of a constant huge request over one engagement starting at tick s.
void expect_ramp_from(const std::vector<Sample>& rec, size_t s) {
  SCOPED_TRACE("ramp from tick " + std::to_string(s));
  EXPECT_EQ(rec[s].length(), 0.0);
  for (size_t i = s + 1; i < s + 3000; ++i) ASSERT_GE(rec[i].length(), rec[i - 1].length() - EPS) << i;
  EXPECT_LT(rec[s + 100].length(), 0.1 * MAX_N);  // small at first
  EXPECT_NEAR(rec[s + 1000].length(), 0.5 * MAX_N, 0.05 * MAX_N);  // half way after 1 s
  EXPECT_LT(rec[s + 1900].length(), 0.97 * MAX_N);  // not full before ~2 s
  EXPECT_GT(rec[s + 2100].length(), 0.999 * MAX_N);
}

TEST(ServoLoopSafety, RampsInAfterStartAndAfterModeSwitch) {
  Rig rig;
  ASSERT_TRUE(rig.device);
  IMode* a = rig.mode(SB_TEST_HUGE_FORCE_SO);
  IMode* b = rig.mode(SB_TEST_HUGE_FORCE_SO);
  ASSERT_TRUE(a && b);
  rig.loop->set_mode(a);
  rig.loop->start(RunKind::Lockstep);
  rig.loop->run_ticks(3000);
  ASSERT_TRUE(rig.loop->set_mode(b));
  rig.loop->run_ticks(3000);
  rig.loop->stop();
  const auto rec = recorded(rig.device);
  ASSERT_GE(rec.size(), 6000u);
  expect_ramp_from(rec, 0);
  expect_ramp_from(rec, 3000);
}

// A spring towards the shadow origin with damping, and an event every 250 ticks: the
// device moves under it, so the recorded forces depend on the whole closed loop.
int32_t spring_tick(const SbTickInput* in, SbTickOutput* out) {
  for (int i = 0; i < 3; ++i) out->force_n[i] = -2.0 * in->probe.position[i] - 0.05 * in->probe.velocity[i];
  if (in->tick_index % 250 == 0) {
    out->event_count = 1;
    out->events[0].struct_size = sizeof(SbEvent);
    out->events[0].type = SB_EVENT_CONTACT;
    out->events[0].t_s = in->probe.t_s;
    out->events[0].a = int32_t(in->tick_index);
    out->events[0].value[0] = in->probe.position[0];
  }
  return SB_OK;
}

struct RunResult {
  std::vector<Sample> rec;
  std::vector<SbEvent> events;
};

RunResult lockstep_run() {
  Rig rig(Rig::quiet_config(), [](IParameters* p) {
    set_param(p, "figure", 3);  // figure8
    set_param(p, "size_m", 0.05);
    set_param(p, "period_s", 1.5);
  });
  RunResult r;
  if (!rig.device) return r;
  FnMode mode(spring_tick);
  haptics::Calibration c;
  c.su_per_m = 20;  // centre 0: the hand starts there, so the request starts small
  c.axis[0] = 1;
  c.axis[1] = 0;
  c.sign[2] = -1;
  EXPECT_TRUE(rig.loop->set_calibration(c));
  rig.loop->set_mode(&mode);
  rig.loop->start(RunKind::Lockstep);
  for (int i = 0; i < 10; ++i) rig.loop->run_ticks(300);  // chunks do not change the result
  rig.loop->set_mode(nullptr);
  rig.loop->stop();
  r.rec = recorded(rig.device);
  rig.loop->drain_events([&](const SbEvent& e) { r.events.push_back(e); });
  return r;
}

TEST(ServoLoopDeterminism, TwoLockstepRunsGiveIdenticalForces) {
  const RunResult a = lockstep_run();
  const RunResult b = lockstep_run();
  ASSERT_GE(a.rec.size(), 3000u);
  ASSERT_EQ(a.rec.size(), b.rec.size());
  double peak = 0;
  for (size_t i = 0; i < a.rec.size(); ++i) {
    ASSERT_EQ(std::memcmp(&a.rec[i], &b.rec[i], sizeof(Sample)), 0) << "tick " << i;
    if (i < 3000) {
      EXPECT_DOUBLE_EQ(a.rec[i].t, double(i) / 1000.0);  // then stop()'s zeros
    }
    peak = std::max(peak, a.rec[i].length());
  }
  EXPECT_GT(peak, 0.1);  // the spring did push
  ASSERT_EQ(a.events.size(), 12u);
  ASSERT_EQ(a.events.size(), b.events.size());
  for (size_t i = 0; i < a.events.size(); ++i) {
    EXPECT_EQ(a.events[i].a, b.events[i].a);
    EXPECT_EQ(a.events[i].value[0], b.events[i].value[0]);
  }
}

TEST(ServoLoop, FailingModeIsFlaggedAndLoopGoesOnAtZero) {
  Rig rig;
  ASSERT_TRUE(rig.device);
  uint64_t calls = 0;
  FnMode mode([&](const SbTickInput* in, SbTickOutput* out) -> int32_t {
    ++calls;
    if (in->tick_index == 100) return SB_ERR_EXCEPTION;
    out->force_n[0] = in->tick_index < 10 ? 0.0 : 1.0;
    return SB_OK;
  });
  rig.loop->set_mode(&mode);
  rig.loop->start(RunKind::Lockstep);
  rig.loop->run_ticks(300);
  EXPECT_EQ(rig.loop->take_failed_mode(), &mode);
  EXPECT_EQ(rig.loop->take_failed_mode(), nullptr);
  EXPECT_EQ(calls, 101u);  // never ticked again
  EXPECT_EQ(rig.loop->tick_count(), 300u);
  rig.loop->stop();
  const auto rec = recorded(rig.device);
  EXPECT_GT(rec[99].length(), 0.0);
  for (size_t i = 100; i < 300; ++i) ASSERT_EQ(rec[i].length(), 0.0) << i;
  EXPECT_EQ(count_of(custom_events(*rig.loop), "mode_failed"), 1u);
}

TEST(ServoLoop, EventQueueDropsAndCountsWhenFull) {
  ServoConfig cfg = Rig::quiet_config();
  cfg.event_capacity = 16;
  Rig rig(cfg);
  ASSERT_TRUE(rig.device);
  FnMode mode([](const SbTickInput* in, SbTickOutput* out) -> int32_t {
    out->event_count = SB_TICK_MAX_EVENTS;
    for (uint32_t i = 0; i < SB_TICK_MAX_EVENTS; ++i) {
      out->events[i].type = SB_EVENT_CUSTOM;
      out->events[i].a = int32_t(in->tick_index);
      out->events[i].b = int32_t(i);
    }
    return SB_OK;
  });
  rig.loop->set_mode(&mode);
  rig.loop->start(RunKind::Lockstep);
  rig.loop->run_ticks(10);
  std::vector<SbEvent> got;
  rig.loop->drain_events([&](const SbEvent& e) { got.push_back(e); });
  ASSERT_EQ(got.size(), 16u);
  EXPECT_EQ(rig.loop->dropped_events(), 80u - 16u);
  EXPECT_EQ(got[0].a, 0);  // oldest first
  EXPECT_EQ(got[15].a, 1);
  EXPECT_EQ(got[15].b, 7);
  EXPECT_EQ(got[0].struct_size, sizeof(SbEvent));
  rig.loop->stop();
}

TEST(ServoLoop, ProbeIsCalibratedDevicePosition) {
  Rig rig(Rig::quiet_config(), [](IParameters* p) {
    set_param(p, "centre_x_m", 0.03);
    set_param(p, "centre_y_m", -0.02);
  });
  ASSERT_TRUE(rig.device);
  haptics::Calibration c;
  c.su_per_m = 10;
  c.axis[0] = 1;  // shadow x = device y
  c.axis[1] = 0;
  c.sign[0] = -1;
  ASSERT_TRUE(rig.loop->set_calibration(c));
  SbProbe seen{};
  FnMode mode([&](const SbTickInput* in, SbTickOutput*) -> int32_t {
    seen = in->probe;
    EXPECT_NE(in->view, nullptr);  // an empty view before any frame is published
    return SB_OK;
  });
  rig.loop->set_mode(&mode);
  rig.loop->start(RunKind::Lockstep);
  rig.loop->run_ticks(20);
  const haptics::ProbeSnapshot p = rig.loop->latest_probe();
  EXPECT_TRUE(p.valid);
  EXPECT_EQ(p.tick_index, 19u);
  EXPECT_DOUBLE_EQ(p.t_s, 0.019);
  EXPECT_NEAR(p.position[0], 0.2, 1e-9);  // -(10 su/m * -0.02 m)
  EXPECT_NEAR(p.position[1], 0.3, 1e-9);
  EXPECT_NEAR(seen.position[0], 0.2, 1e-9);
  EXPECT_DOUBLE_EQ(seen.su_per_m, 10);
  EXPECT_DOUBLE_EQ(seen.dt_s, 0.001);
  rig.loop->stop();
  EXPECT_FALSE(rig.loop->set_calibration(haptics::Calibration{{0, 0, 0}, 1, {0, 0, 1}, {1, 1, 1}}));
}

// Polls until the loop has run n ticks; generous timeout, no assertion on durations.
bool wait_ticks(haptics::ServoLoop& loop, uint64_t n) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (loop.tick_count() < n) {
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

TEST(ServoLoop, RealTimeRunsAndReportsTiming) {
  Rig rig;
  ASSERT_TRUE(rig.device);
  IMode* m = rig.mode(SB_TEST_HUGE_FORCE_SO);
  rig.loop->set_mode(m);
  ASSERT_EQ(rig.loop->start(RunKind::RealTime), SB_OK);
  EXPECT_EQ(rig.loop->run_ticks(1), SB_ERR_STATE);
  ASSERT_TRUE(wait_ticks(*rig.loop, 200));
  IMode* m2 = rig.mode(SB_TEST_HUGE_FORCE_SO);
  EXPECT_TRUE(rig.loop->set_mode(m2));  // applied between real-time ticks
  rig.loop->stop();
  const haptics::TickStats s = rig.loop->stats();
  EXPECT_GE(s.ticks, 200u);
  EXPECT_GT(s.median_us, 0.0);
  EXPECT_LE(s.median_us, s.p99_us);
  EXPECT_LE(s.p99_us, s.p999_us);
  EXPECT_LE(s.p999_us, s.max_us);
  const auto rec = recorded(rig.device);
  for (const Sample& x : rec) ASSERT_LE(x.length(), MAX_N + EPS);
  EXPECT_EQ(rec.back().length(), 0.0);
}

TEST(ServoLoop, DeviceOwnedServoThreadCallsTheLoop) {
  Rig rig(Rig::quiet_config(), [](IParameters* p) { set_param(p, "own_thread", 1); });
  ASSERT_TRUE(rig.device);
  IMode* m = rig.mode(SB_TEST_ALTERNATING_SO);
  rig.loop->set_mode(m);
  EXPECT_EQ(rig.loop->start(RunKind::Lockstep), SB_ERR_UNSUPPORTED);
  ASSERT_EQ(rig.loop->start(RunKind::RealTime), SB_OK);
  ASSERT_TRUE(wait_ticks(*rig.loop, 300));
  rig.loop->stop();
  const auto rec = recorded(rig.device);
  EXPECT_GE(rec.size(), 300u);
  for (const Sample& x : rec) ASSERT_LE(x.length(), MAX_N + EPS);
  EXPECT_EQ(rec.back().length(), 0.0);
}

TEST(ServoLoop, DeviceSwapReengages) {
  Rig rig;
  ASSERT_TRUE(rig.device);
  IDevice* second = create_instance<IDevice>(SB_TEST_SIMULATED_SO, &rig.host, SB_KIND_DEVICE);
  ASSERT_TRUE(second);
  ASSERT_EQ(second->open(), SB_OK);
  IMode* m = rig.mode(SB_TEST_HUGE_FORCE_SO);
  rig.loop->set_mode(m);
  rig.loop->start(RunKind::Lockstep);
  rig.loop->run_ticks(1000);
  ASSERT_EQ(rig.loop->set_device(second), SB_OK);
  rig.loop->run_ticks(200);
  const auto first = recorded(rig.device);
  EXPECT_EQ(first.back().length(), 0.0);  // let go at zero
  const auto rec = recorded(second);
  ASSERT_EQ(rec.size(), 200u);
  // The mode keeps asking for 1e6 N: the new device never engages.
  for (const Sample& x : rec) ASSERT_EQ(x.length(), 0.0);
  ASSERT_EQ(rig.loop->set_device(rig.device), SB_OK);
  rig.loop->stop();
  second->close();
  second->destroy();
}

}  // namespace
