#include "safety_filter.h"

#include <algorithm>
#include <cmath>

namespace sb::haptics {

namespace {
double length3(const double* v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }
}  // namespace

const char* device_limits_problem(const SbDeviceCaps& caps) {
  if (!(caps.flags & SB_DEVICE_FORCE_OUTPUT)) return nullptr;  // no force: the limits are unused
  if (!std::isfinite(caps.max_force_n) || caps.max_force_n <= 0.0)
    return "max_force_n must be a finite number above 0";
  if (!std::isfinite(caps.continuous_force_n) || caps.continuous_force_n <= 0.0)
    return "continuous_force_n must be a finite number above 0";
  return nullptr;
}

double effective_force_cap_n(double requested_n) {
  if (!std::isfinite(requested_n) || requested_n <= 0.0) return DEFAULT_FORCE_CAP_N;
  return std::min(requested_n, ABSOLUTE_FORCE_CAP_N);
}

SafetyFilter::SafetyFilter(const SafetyParams& params) : params_(params) {}

void SafetyFilter::configure(const SafetyParams& params) {
  params_ = params;
  reset();
}

void SafetyFilter::restart() {
  last_[0] = last_[1] = last_[2] = 0.0;
  engaged_ = false;
  small_ticks_ = 0;
  ramp_t_s_ = 0.0;
  limit_eff_n_ = -1.0;  // the output is zero, so L may start at the heat limit
}

void SafetyFilter::reset() {
  restart();
  faulted_ = false;
}

void SafetyFilter::reengage() { restart(); }

void SafetyFilter::rearm() {
  if (faulted_) ++counters_.rearms;
  reset();
}

double SafetyFilter::limit_n(double heat) const {
  const double hi = params_.max_force_n;
  // Never let the "continuous" limit exceed the peak (a device may report nonsense).
  const double lo = std::min(params_.continuous_force_n, hi);
  if (!std::isfinite(heat) || heat <= 0.5) return hi;  // unknown or cool: the peak
  const double s = std::min(1.0, (heat - 0.5) / 0.5);
  return hi + (lo - hi) * s;
}

double SafetyFilter::ramp_gain() const {
  if (!engaged_) return 0.0;
  if (params_.ramp_s <= 0.0) return 1.0;
  return std::min(1.0, ramp_t_s_ / params_.ramp_s);
}

void SafetyFilter::zero_output(double out_n[3]) {
  out_n[0] = out_n[1] = out_n[2] = 0.0;
  last_[0] = last_[1] = last_[2] = 0.0;
}

void SafetyFilter::apply(const double requested_n[3], double dt_s, double heat, bool overran,
                         double out_n[3]) {
  // 1. Non-finite: latched until reset() or rearm(), so a plugin that produced NaN once
  // cannot push again before someone re-arms it deliberately (an invalid device state
  // only re-engages, which keeps the fault).
  const bool finite = std::isfinite(requested_n[0]) && std::isfinite(requested_n[1]) &&
                      std::isfinite(requested_n[2]);
  if (!finite) {
    ++counters_.faults;
    faulted_ = true;
  }
  if (faulted_) {
    zero_output(out_n);
    return;
  }

  // 2. Overrun / stall: zero now, then start over (gate + ramp) like a mode switch.
  const bool stalled = !std::isfinite(dt_s) || dt_s > params_.stall_periods * params_.period_s;
  bool hold_zero = false;
  if (overran || stalled) {
    if (overran) ++counters_.overruns;
    if (stalled) ++counters_.stalls;
    if (engaged_) {
      restart();
      zero_output(out_n);
      return;
    }
    // Disengaged, the output is zero already: this tick stays zero, but the gate keeps
    // counting, so a slow first call (a cold cache, a page fault) does not shift a
    // lockstep run's forces by a tick.
    hold_zero = true;
  }
  dt_s = std::max(0.0, dt_s);
  const double max_step = params_.max_force_n * params_.slew_per_ms * (dt_s * 1000.0);

  // 3. Clamp the vector's length (not each axis: that would change its direction) to L,
  // which follows the heat limit by at most one slew step per tick. A heat value that
  // makes no sense counts as hot: the continuous limit is the safe guess.
  double h = -1.0;
  if (params_.reports_heat) {
    h = heat;
    if (!(h >= 0.0 && h <= 1.0)) {
      ++counters_.heat_invalid;
      h = 1.0;
    }
  }
  const double target_limit = limit_n(h);
  if (limit_eff_n_ < 0.0) limit_eff_n_ = target_limit;
  else limit_eff_n_ += std::clamp(target_limit - limit_eff_n_, -max_step, max_step);
  const double limit = limit_eff_n_;
  double f[3] = {requested_n[0], requested_n[1], requested_n[2]};
  const double len = length3(f);
  if (len > limit) {
    ++counters_.clamped_ticks;
    const double s = limit / len;
    for (double& c : f) c *= s;
  }

  // 4. Engage gate, then ramp. The gate looks at the raw request: a mode that starts by
  // asking for a big force is not engaged until it calms down.
  if (!engaged_) {
    const bool small = len < params_.engage_fraction * params_.max_force_n;
    small_ticks_ = small ? small_ticks_ + 1 : 0;
    if (small_ticks_ >= params_.engage_ticks) {
      engaged_ = true;
      ramp_t_s_ = 0.0;
    }
  } else {
    ramp_t_s_ += dt_s;
  }
  if (hold_zero) {
    zero_output(out_n);
    return;
  }
  const double gain = ramp_gain();
  for (double& c : f) c *= gain;

  // 5. Rate limit on the output: step towards the target by at most max_step. The
  // previous output may lie above L (heat lowered it this tick, by at most max_step):
  // pull it back onto L first, out of the same step budget, so both bounds hold.
  double base[3] = {last_[0], last_[1], last_[2]};
  double budget = max_step;
  const double bl = length3(base);
  if (bl > limit) {
    const double s = limit / bl;
    for (double& c : base) c *= s;
    budget = std::max(0.0, budget - (bl - limit));
  }
  double d[3] = {f[0] - base[0], f[1] - base[1], f[2] - base[2]};
  const double dl = length3(d);
  if (dl > budget) {
    const double s = dl > 0.0 ? budget / dl : 0.0;
    for (double& c : d) c *= s;
  }
  for (int i = 0; i < 3; ++i) out_n[i] = last_[i] = base[i] + d[i];
}

}  // namespace sb::haptics
