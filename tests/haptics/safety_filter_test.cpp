// SafetyFilter: one test per rule of docs/USER.md "The safety filter".
#include "haptics/safety_filter.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace {

using sb::haptics::SafetyFilter;
using sb::haptics::SafetyParams;

constexpr double DT = 0.001;
constexpr double NAN_ = std::numeric_limits<double>::quiet_NaN();

double len(const double* f) { return std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]); }

// Ramp and rate limit out of the way, to look at one rule at a time.
SafetyParams instant() {
  SafetyParams p;
  p.ramp_s = 0.0;
  p.slew_per_ms = 1e9;
  return p;
}

SafetyParams with_heat(SafetyParams p) {
  p.reports_heat = true;
  return p;
}

// The slew limit per 1 ms tick at the default 3.3 N peak and 1/20 per ms [N].
constexpr double STEP = 3.3 / 20;

// Runs n ticks of a constant request; returns the last output.
void run(SafetyFilter& f, double fx, double fy, double fz, int n, double* out, double dt = DT, double heat = -1) {
  const double r[3] = {fx, fy, fz};
  for (int i = 0; i < n; ++i) f.apply(r, dt, heat, false, out);
}

TEST(SafetyFilter, NonFiniteGivesZeroAndLatchesFault) {
  SafetyFilter f(instant());
  double out[3];
  run(f, 0, 0, 0, 5, out);
  run(f, 1, 0, 0, 1, out);
  EXPECT_DOUBLE_EQ(out[0], 1.0);
  const double bad[3] = {NAN_, 0, 0};
  f.apply(bad, DT, -1, false, out);
  EXPECT_EQ(len(out), 0.0);
  EXPECT_TRUE(f.faulted());
  EXPECT_EQ(f.counters().faults, 1u);
  const double inf[3] = {0, std::numeric_limits<double>::infinity(), 0};
  f.apply(inf, DT, -1, false, out);
  EXPECT_EQ(f.counters().faults, 2u);
  run(f, 1, 0, 0, 100, out);  // finite again: still zero, latched
  EXPECT_EQ(len(out), 0.0);
  f.reset();  // a new start, device or mode clears it, then the gate applies again
  EXPECT_FALSE(f.faulted());
  run(f, 1, 0, 0, 10, out);
  EXPECT_EQ(len(out), 0.0);
  run(f, 0, 0, 0, 5, out);
  run(f, 1, 0, 0, 1, out);
  EXPECT_DOUBLE_EQ(out[0], 1.0);
}

TEST(SafetyFilter, FaultStaysLatchedThroughReengageUntilRearm) {
  SafetyFilter f(instant());
  double out[3];
  run(f, 0, 0, 0, 5, out);
  const double bad[3] = {NAN_, 0, 0};
  f.apply(bad, DT, -1, false, out);
  ASSERT_TRUE(f.faulted());
  f.reengage();  // what an invalid device sample does: it must not release the fault
  EXPECT_TRUE(f.faulted());
  run(f, 0, 0, 0, 5, out);
  run(f, 1, 0, 0, 1000, out);
  EXPECT_EQ(len(out), 0.0);
  EXPECT_EQ(f.counters().rearms, 0u);
  f.rearm();  // the user re-arms: gate first, then force again
  EXPECT_FALSE(f.faulted());
  EXPECT_EQ(f.counters().rearms, 1u);
  run(f, 1, 0, 0, 1, out);
  EXPECT_EQ(len(out), 0.0);
  run(f, 0, 0, 0, 5, out);
  run(f, 1, 0, 0, 1, out);
  EXPECT_DOUBLE_EQ(out[0], 1.0);
  f.rearm();  // nothing latched: not counted
  EXPECT_EQ(f.counters().rearms, 1u);
}

TEST(SafetyFilter, ClampsVectorLengthNotAxes) {
  SafetyFilter f(instant());
  double out[3];
  run(f, 0, 0, 0, 5, out);
  run(f, 30, 40, 0, 1, out);  // length 50, direction (0.6, 0.8, 0)
  EXPECT_NEAR(len(out), 3.3, 1e-12);
  EXPECT_NEAR(out[0] / out[1], 0.75, 1e-12);  // per-axis clamping would give 1
  EXPECT_EQ(f.counters().clamped_ticks, 1u);
  run(f, 1, 1, 1, 1, out);
  EXPECT_EQ(f.counters().clamped_ticks, 1u);
}

TEST(SafetyFilter, HeatLowersLimitLinearlyToContinuous) {
  SafetyFilter f(with_heat(instant()));
  EXPECT_DOUBLE_EQ(f.limit_n(-1), 3.3);   // unknown
  EXPECT_DOUBLE_EQ(f.limit_n(NAN_), 3.3);
  EXPECT_DOUBLE_EQ(f.limit_n(0.0), 3.3);
  EXPECT_DOUBLE_EQ(f.limit_n(0.5), 3.3);
  EXPECT_NEAR(f.limit_n(0.75), 0.5 * (3.3 + 0.88), 1e-12);
  EXPECT_NEAR(f.limit_n(1.0), 0.88, 1e-12);
  EXPECT_NEAR(f.limit_n(5.0), 0.88, 1e-12);
  double out[3];
  run(f, 0, 0, 0, 5, out);
  run(f, 10, 0, 0, 1, out, DT, 1.0);
  EXPECT_NEAR(len(out), 0.88, 1e-12);
}

TEST(SafetyFilter, HeatRisingWhileAtLimitLowersItAtTheSlewRate) {
  SafetyParams p;
  p.ramp_s = 0.0;  // keep the default rate limit
  SafetyFilter f(with_heat(p));
  double out[3];
  run(f, 0, 0, 0, 5, out);
  run(f, 10, 0, 0, 100, out, DT, 0.0);
  EXPECT_NEAR(len(out), 3.3, 1e-12);
  double prev = len(out);
  for (int k = 0; k < 14; ++k) {  // (3.3 - 0.88) / STEP = 14.7 ticks down to the continuous limit
    run(f, 10, 0, 0, 1, out, DT, 1.0);
    EXPECT_NEAR(prev - len(out), STEP, 1e-9) << k;
    prev = len(out);
  }
  run(f, 10, 0, 0, 1, out, DT, 1.0);
  EXPECT_NEAR(len(out), 0.88, 1e-12);
  run(f, 10, 0, 0, 100, out, DT, 1.0);
  EXPECT_NEAR(len(out), 0.88, 1e-12);
}

TEST(SafetyFilter, HeatTogglingNeverStepsMoreThanTheSlewLimit) {
  SafetyParams p;
  p.ramp_s = 0.0;
  SafetyFilter f(with_heat(p));
  double out[3], prev[3] = {0, 0, 0};
  run(f, 0, 0, 0, 5, out);
  uint32_t lcg = 12345;
  double max_step = 0;
  for (int k = 0; k < 5000; ++k) {
    // Hot and cool every few ticks, with the request turning round: the worst case for
    // a clamp that follows the heat at once.
    lcg = lcg * 1664525u + 1013904223u;
    const double heat = (k / 3) % 2 ? 1.0 : 0.0;
    const double a = 0.002 * k;
    const double r[3] = {10 * std::cos(a), 10 * std::sin(a), double(lcg % 7) - 3.0};
    f.apply(r, DT, heat, false, out);
    const double d[3] = {out[0] - prev[0], out[1] - prev[1], out[2] - prev[2]};
    max_step = std::max(max_step, len(d));
    EXPECT_LE(len(out), f.effective_limit_n() + 1e-12);
    EXPECT_LE(len(out), 3.3 + 1e-12);
    for (int i = 0; i < 3; ++i) prev[i] = out[i];
  }
  EXPECT_LE(max_step, STEP + 1e-12);
  EXPECT_GT(max_step, 0.5 * STEP);  // the limit was binding: the test looked at something
}

TEST(SafetyFilter, NonsenseHeatCountsAsHotAndIsCounted) {
  SafetyFilter f(with_heat(instant()));
  double out[3];
  run(f, 0, 0, 0, 5, out, DT, 0.0);
  const double inf = std::numeric_limits<double>::infinity();
  uint64_t n = 0;
  for (double heat : {NAN_, 5.0, -inf, inf, -1.0, -0.01, 1.01}) {
    run(f, 10, 0, 0, 1, out, DT, heat);
    EXPECT_NEAR(len(out), 0.88, 1e-12) << heat;
    EXPECT_EQ(f.counters().heat_invalid, ++n) << heat;
  }
  run(f, 10, 0, 0, 1, out, DT, 0.0);  // a sensible value again: the peak, not counted
  EXPECT_NEAR(len(out), 3.3, 1e-12);
  EXPECT_EQ(f.counters().heat_invalid, n);
}

TEST(SafetyFilter, HeatIsIgnoredWhenTheDeviceDoesNotReportIt) {
  SafetyFilter f(instant());  // reports_heat false
  double out[3];
  run(f, 0, 0, 0, 5, out);
  run(f, 10, 0, 0, 1, out, DT, 1.0);
  EXPECT_NEAR(len(out), 3.3, 1e-12);
  run(f, 10, 0, 0, 1, out, DT, NAN_);
  EXPECT_NEAR(len(out), 3.3, 1e-12);
  EXPECT_EQ(f.counters().heat_invalid, 0u);
}

TEST(SafetyFilter, DeviceLimitsMustBeFiniteAndPositive) {
  SbDeviceCaps c{};
  c.struct_size = sizeof c;
  c.flags = SB_DEVICE_FORCE_OUTPUT;
  c.max_force_n = 3.3;
  c.continuous_force_n = 0.88;
  EXPECT_EQ(sb::haptics::device_limits_problem(c), nullptr);
  const double inf = std::numeric_limits<double>::infinity();
  for (double bad : {NAN_, inf, -inf, -1.0, 0.0}) {
    SbDeviceCaps m = c;
    m.max_force_n = bad;
    EXPECT_NE(sb::haptics::device_limits_problem(m), nullptr) << bad;
    SbDeviceCaps k = c;
    k.continuous_force_n = bad;
    EXPECT_NE(sb::haptics::device_limits_problem(k), nullptr) << bad;
    k.flags = 0;  // no force output: the limits are unused
    EXPECT_EQ(sb::haptics::device_limits_problem(k), nullptr) << bad;
  }
}

TEST(SafetyFilter, ForceCapHasADefaultAndAnAbsoluteMaximum) {
  using sb::haptics::effective_force_cap_n;
  EXPECT_EQ(effective_force_cap_n(5.0), 5.0);
  EXPECT_EQ(effective_force_cap_n(sb::haptics::DEFAULT_FORCE_CAP_N), sb::haptics::DEFAULT_FORCE_CAP_N);
  EXPECT_EQ(effective_force_cap_n(1e30), sb::haptics::ABSOLUTE_FORCE_CAP_N);
  EXPECT_EQ(effective_force_cap_n(NAN_), sb::haptics::DEFAULT_FORCE_CAP_N);
  EXPECT_EQ(effective_force_cap_n(-2.0), sb::haptics::DEFAULT_FORCE_CAP_N);
  EXPECT_LE(sb::haptics::DEFAULT_FORCE_CAP_N, sb::haptics::ABSOLUTE_FORCE_CAP_N);
}

TEST(SafetyFilter, LimitsChangePerTickScaledByDt) {
  SafetyParams p;
  p.ramp_s = 0.0;
  SafetyFilter f(p);
  double out[3];
  run(f, 0, 0, 0, 5, out);
  run(f, 3.3, 0, 0, 1, out);
  EXPECT_NEAR(out[0], 3.3 / 20, 1e-12);  // max / 20 per ms
  run(f, 3.3, 0, 0, 1, out, 0.0005);
  EXPECT_NEAR(out[0], 3.3 / 20 * 1.5, 1e-12);  // half a period: half a step
  run(f, 3.3, 0, 0, 100, out);
  EXPECT_NEAR(out[0], 3.3, 1e-12);
  run(f, -3.3, 0, 0, 1, out);  // a full reversal is also one step
  EXPECT_NEAR(out[0], 3.3 - 3.3 / 20, 1e-12);
}

TEST(SafetyFilter, EngagesOnlyAfterFiveSmallTicks) {
  SafetyFilter f(instant());
  double out[3];
  run(f, 1, 0, 0, 1000, out);  // a mode that starts pushing never engages
  EXPECT_FALSE(f.engaged());
  EXPECT_EQ(len(out), 0.0);
  run(f, 0.05, 0, 0, 4, out);  // below 2% of 3.3 N = 0.066 N, but only 4 ticks
  EXPECT_FALSE(f.engaged());
  run(f, 1, 0, 0, 1, out);  // the count restarts
  run(f, 0.05, 0, 0, 4, out);
  EXPECT_FALSE(f.engaged());
  EXPECT_EQ(len(out), 0.0);
  run(f, 0.05, 0, 0, 1, out);
  EXPECT_TRUE(f.engaged());
}

TEST(SafetyFilter, RampsInLinearlyOverTwoSeconds) {
  SafetyParams p;  // default 2 s ramp, default rate limit (not binding for a slow ramp)
  SafetyFilter f(p);
  double out[3];
  run(f, 0, 0, 0, 5, out);
  double prev = 0;
  for (int k = 1; k <= 2500; ++k) {
    run(f, 2.0, 0, 0, 1, out);
    EXPECT_GE(out[0], prev - 1e-15);
    prev = out[0];
    if (k == 1) {
      EXPECT_LT(out[0], 0.01);
    }
    if (k == 1000) {
      EXPECT_NEAR(out[0], 1.0, 1e-9);  // half way: gain 0.5
    }
    if (k == 1990) {
      EXPECT_LT(out[0], 2.0);
    }
  }
  EXPECT_NEAR(out[0], 2.0, 1e-12);
}

TEST(SafetyFilter, OverrunZeroesThatTickAndReengages) {
  SafetyFilter f(instant());
  double out[3];
  run(f, 0, 0, 0, 5, out);
  run(f, 1, 0, 0, 1, out);
  EXPECT_DOUBLE_EQ(out[0], 1.0);
  const double r[3] = {1, 0, 0};
  f.apply(r, DT, -1, true, out);
  EXPECT_EQ(len(out), 0.0);
  EXPECT_EQ(f.counters().overruns, 1u);
  EXPECT_FALSE(f.engaged());
  run(f, 1, 0, 0, 10, out);  // the request is still large: stays off
  EXPECT_EQ(len(out), 0.0);
}

// A slow first call (before the gate opens) must not shift when force engages: lockstep
// runs would give different forces for the same inputs on a busy machine.
TEST(SafetyFilter, AnOverrunBeforeEngagingIsCountedButDoesNotRestartTheGate) {
  SafetyFilter f(instant());
  double out[3];
  run(f, 0.05, 0, 0, 2, out);
  const double r[3] = {0.05, 0, 0};
  f.apply(r, DT, -1, true, out);
  EXPECT_EQ(len(out), 0.0);
  EXPECT_EQ(f.counters().overruns, 1u);
  run(f, 0.05, 0, 0, 1, out);
  EXPECT_FALSE(f.engaged());
  run(f, 0.05, 0, 0, 1, out);  // the fifth small tick, counting the overrun's
  EXPECT_TRUE(f.engaged());
  // An overrun on the tick that opens the gate still gives zero on that tick.
  SafetyFilter g(instant());
  run(g, 0.05, 0, 0, 4, out);
  g.apply(r, DT, -1, true, out);
  EXPECT_TRUE(g.engaged());
  EXPECT_EQ(len(out), 0.0);
}

TEST(SafetyFilter, StallZeroes) {
  SafetyFilter f(instant());
  double out[3];
  run(f, 0, 0, 0, 5, out);
  run(f, 1, 0, 0, 1, out, 0.002);  // exactly 2 periods: still fine
  EXPECT_DOUBLE_EQ(out[0], 1.0);
  run(f, 1, 0, 0, 1, out, 0.0021);
  EXPECT_EQ(len(out), 0.0);
  EXPECT_EQ(f.counters().stalls, 1u);
  run(f, 1, 0, 0, 1, out, NAN_);
  EXPECT_EQ(len(out), 0.0);
}

TEST(SafetyFilter, ResetAfterDeviceSwapZeroesAndGates) {
  SafetyFilter f(instant());
  double out[3];
  run(f, 0, 0, 0, 5, out);
  run(f, 1, 0, 0, 1, out);
  SafetyParams p = instant();
  p.max_force_n = 1.0;
  p.continuous_force_n = 0.5;
  f.configure(p);
  EXPECT_FALSE(f.engaged());
  run(f, 0.01, 0, 0, 5, out);  // 2% of the new 1 N max is 0.02 N
  EXPECT_TRUE(f.engaged());
  run(f, 5, 0, 0, 1, out);
  EXPECT_NEAR(len(out), 1.0, 1e-12);
}

}  // namespace
