// The host's force safety filter (docs/USER.md, "The safety filter"). Every force the
// servo loop sends to a device passes apply(), in device coordinates, in this order:
//   1. non-finite request  -> zero and a latched fault, cleared only by reset() (start,
//                              a new device, a new mode) or rearm() (the user)
//   2. overrun or stall     -> zero this tick, then re-engage as after a mode switch
//                              (before engaging: zero this tick, the gate keeps counting)
//   3. length clamp         -> |f| <= L, where L follows the heat limit (max, lowered
//                              linearly to the continuous max as heat 0.5 -> 1) at no more
//                              than the slew rate
//   4. engage gate + ramp   -> zero until the request stayed small for N ticks, then a
//                              linear ramp 0 -> 1 over ramp_s
//   5. rate limit           -> |f_k - f_{k-1}| <= max_force * slew_per_ms * dt_ms
// The rate limit is applied to the final output (after the ramp gain) so the bound holds
// on what the device actually renders; moves to zero (rules 1, 2) skip it: dropping the
// force never pushes a hand. Because L moves by at most one slew step per tick, pulling
// the previous output back inside a lowered L costs at most that step, and the output
// never jumps more than the slew limit, however the heat toggles.
// The limits come from the device (max_force_n, continuous_force_n) but never exceed the
// host's cap (ServoConfig::force_cap_n, at most ABSOLUTE_FORCE_CAP_N).
// Plain class, no allocation, no locks: owned and driven by one thread at a time.
#pragma once

#include <cstdint>

#include <shadowbench/device.h>

namespace sb::haptics {

// The host's force cap when the profile sets none [N], and the most any profile may set
// [N]: a device that declares more is sent at most the cap.
constexpr double DEFAULT_FORCE_CAP_N = 10.0;
constexpr double ABSOLUTE_FORCE_CAP_N = 40.0;

// [any] Why a device's declared force limits are unusable, or null when they are fine:
// with SB_DEVICE_FORCE_OUTPUT, max_force_n and continuous_force_n must be finite and > 0.
const char* device_limits_problem(const SbDeviceCaps& caps);

// [any] The cap a requested value gives: non-finite or <= 0 -> DEFAULT_FORCE_CAP_N, and
// never above ABSOLUTE_FORCE_CAP_N [N].
double effective_force_cap_n(double requested_n);

struct SafetyParams {
  double max_force_n = 3.3;          // device peak [N]
  double continuous_force_n = 0.88;  // device continuous [N]; the limit when hot
  double period_s = 0.001;           // nominal servo period [s]
  double slew_per_ms = 1.0 / 20.0;   // max change per ms as a fraction of max_force_n
  double engage_fraction = 0.02;     // "small" request: below this fraction of max_force_n
  uint32_t engage_ticks = 5;         // consecutive small ticks before engaging
  double ramp_s = 2.0;               // linear ramp-in duration after engaging [s]
  double stall_periods = 2.0;        // dt above this many periods is a stall
  bool reports_heat = false;         // the heat argument of apply() is meaningful
};

struct SafetyCounters {
  uint64_t clamped_ticks = 0;  // ticks whose request was longer than the limit
  uint64_t faults = 0;         // non-finite requests seen (each tick counts)
  uint64_t overruns = 0;       // ticks zeroed because the mode overran its budget
  uint64_t stalls = 0;         // ticks zeroed because dt exceeded stall_periods
  uint64_t heat_invalid = 0;   // ticks whose heat was NaN or outside 0..1 (taken as hot)
  uint64_t rearms = 0;         // rearm() calls that cleared a latched fault
};

class SafetyFilter {
 public:
  // [main] Starts disengaged with zero output.
  explicit SafetyFilter(const SafetyParams& params = {});

  // [main, or haptic between ticks] New device limits; resets like reset().
  void configure(const SafetyParams& params);
  // [main, or haptic between ticks] Start / device swap / new mode: clears the fault,
  // zero output, waits for a small request again. Counters are kept.
  void reset();
  // [haptic] An invalid device state, a failed mode, the same mode handed over again:
  // zero output and the gate and ramp start over, but a latched fault stays latched.
  void reengage();
  // [haptic between ticks] The user re-arms: like reset(); counted when a fault was latched.
  void rearm();

  // [haptic] Filters one tick. requested_n: the mode's force in device axes [N] (may be
  // non-finite); dt_s: time since the previous tick [s]; heat: the device's 0..1 when
  // params().reports_heat (NaN or outside 0..1 counts as hot: 1), else ignored; overran:
  // the mode call exceeded the tick budget. Writes out_n [N].
  void apply(const double requested_n[3], double dt_s, double heat, bool overran, double out_n[3]);

  // [same thread as apply] The heat limit for a heat value [N] (the peak without heat).
  double limit_n(double heat) const;
  // [same thread as apply] The length limit in force, following limit_n at the slew rate [N].
  double effective_limit_n() const { return limit_eff_n_; }
  bool faulted() const { return faulted_; }
  bool engaged() const { return engaged_; }
  double ramp_gain() const;
  const SafetyCounters& counters() const { return counters_; }
  const SafetyParams& params() const { return params_; }

 private:
  void zero_output(double out_n[3]);
  void restart();  // zero output, gate and ramp start over; the fault is left alone

  SafetyParams params_;
  SafetyCounters counters_;
  double last_[3] = {0, 0, 0};  // the previous output [N]
  bool faulted_ = false;
  bool engaged_ = false;
  uint32_t small_ticks_ = 0;    // consecutive small requests while disengaged
  double ramp_t_s_ = 0.0;       // time since engaging [s]
  double limit_eff_n_ = -1.0;   // rule 3's L [N]; < 0: not set since reset (set at once)
};

}  // namespace sb::haptics
