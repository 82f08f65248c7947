// The mapping from a device's workspace (metres, device axes) to shadow space (su,
// shadow axes: x right, y up, z towards the viewer) and back for forces.
//   shadow[i] = sign[i] * su_per_m * (device[axis[i]] - centre_m[axis[i]])
// Forces are newtons on both sides: only the axis permutation and signs apply.
// The servo loop adds the view centre (ServoLoop::set_view_centre) to the shadow position
// after this mapping: the calibration itself is fixed per device, the centre moves.
#pragma once

#include <shadowbench/device.h>

namespace sb::haptics {

struct Calibration {
  double centre_m[3] = {0, 0, 0};  // device point mapped to the shadow origin [m]
  double su_per_m = 10.0;          // shadow units per device metre
  int axis[3] = {0, 1, 2};         // shadow axis i reads device axis axis[i]; a permutation
  double sign[3] = {1, 1, 1};      // +1 or -1 per shadow axis
};

// [any] True if axis is a permutation of {0,1,2}, signs are +-1 and the scale is > 0.
bool calibration_valid(const Calibration& c);
// [any] Why a device's declared workspace box is no usable box, or null when it is one:
// every bound finite, no extent negative, none above MAX_WORKSPACE_EXTENT_M, not all zero.
constexpr double MAX_WORKSPACE_EXTENT_M = 100.0;
const char* workspace_problem(const SbDeviceCaps& caps);
// [any] Centre = the workspace box centre; scale maps the box's smallest half-extent to
// half_extent_su. Identity axes. A box workspace_problem refuses gives the default mapping
// (centre at the origin, 10 su/m), so the calibration is always valid.
Calibration calibration_for_workspace(const SbDeviceCaps& caps, double half_extent_su);

// [any] Device position [m] -> shadow position [su].
void device_to_shadow_position(const Calibration& c, const double* p_m, double* out_su);
// [any] Device velocity [m/s] -> shadow velocity [su/s].
void device_to_shadow_velocity(const Calibration& c, const double* v_m_per_s, double* out_su_per_s);
// [any] Force in shadow axes [N] -> force in device axes [N] (the inverse rotation).
void shadow_to_device_force(const Calibration& c, const double* f_shadow_n, double* out_device_n);

}  // namespace sb::haptics
