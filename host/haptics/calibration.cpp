#include "calibration.h"

#include <algorithm>
#include <cmath>

namespace sb::haptics {

bool calibration_valid(const Calibration& c) {
  bool seen[3] = {false, false, false};
  for (int i = 0; i < 3; ++i) {
    if (c.axis[i] < 0 || c.axis[i] > 2 || seen[c.axis[i]]) return false;
    seen[c.axis[i]] = true;
    if (c.sign[i] != 1.0 && c.sign[i] != -1.0) return false;
    if (!std::isfinite(c.centre_m[i])) return false;
  }
  return std::isfinite(c.su_per_m) && c.su_per_m > 0.0;
}

const char* workspace_problem(const SbDeviceCaps& caps) {
  double largest = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double lo = caps.workspace_min_m[i], hi = caps.workspace_max_m[i];
    if (!std::isfinite(lo) || !std::isfinite(hi)) return "a bound is not a finite number";
    // Halves first: hi - lo of two huge bounds overflows to inf.
    const double extent = 2.0 * (0.5 * hi - 0.5 * lo);
    if (extent < 0.0) return "a minimum lies above its maximum";
    largest = std::max(largest, extent);
  }
  if (largest > MAX_WORKSPACE_EXTENT_M) return "an extent is larger than 100 m";
  if (largest == 0.0) return "the box is a single point";
  return nullptr;
}

Calibration calibration_for_workspace(const SbDeviceCaps& caps, double half_extent_su) {
  Calibration c;
  // A workspace that is not a box of device size says nothing usable: the default mapping,
  // rather than a centre of NaN or inf, or a scale of 0, that would make every probe
  // position NaN (or the hand reach nothing).
  if (workspace_problem(caps)) return c;
  double half = 0.0;
  for (int i = 0; i < 3; ++i) {
    c.centre_m[i] = 0.5 * caps.workspace_min_m[i] + 0.5 * caps.workspace_max_m[i];
    const double h = 0.5 * caps.workspace_max_m[i] - 0.5 * caps.workspace_min_m[i];
    half = i == 0 ? h : std::min(half, h);
  }
  if (half > 0.0 && std::isfinite(half_extent_su) && half_extent_su > 0.0) c.su_per_m = half_extent_su / half;
  if (!calibration_valid(c)) return Calibration{};  // a scale that overflowed
  return c;
}

void device_to_shadow_position(const Calibration& c, const double* p_m, double* out_su) {
  for (int i = 0; i < 3; ++i) {
    const int a = c.axis[i];
    out_su[i] = c.sign[i] * c.su_per_m * (p_m[a] - c.centre_m[a]);
  }
}

void device_to_shadow_velocity(const Calibration& c, const double* v_m_per_s, double* out_su_per_s) {
  for (int i = 0; i < 3; ++i) out_su_per_s[i] = c.sign[i] * c.su_per_m * v_m_per_s[c.axis[i]];
}

void shadow_to_device_force(const Calibration& c, const double* f_shadow_n, double* out_device_n) {
  // Signed permutation matrices are orthogonal: the inverse is the transpose.
  for (int i = 0; i < 3; ++i) out_device_n[c.axis[i]] = c.sign[i] * f_shadow_n[i];
}

}  // namespace sb::haptics
