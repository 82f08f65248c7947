// Host service: a path along the scene's object in the coordinates of the device being
// opened, so a scripted hand (the simulated device's figure=trace) can walk the object
// without a hand-made path file.
//
// Added after ABI 1.0 as a separate service: a device asks IHost::query_service
// (SB_SERVICE_OBJECT_PATH) and must work without it (null in older hosts).
#pragma once

#include "abi.h"

#define SB_SERVICE_OBJECT_PATH "sb.object_path.v1"  // sb::IObjectPath

namespace sb {

class IObjectPath {
 public:
  // [main, inside IDevice::open or later] Samples the scene's first visible curve (or, in
  // a scene of surfaces, a closed path over the front of the first one) under the current
  // view, mapped into device coordinates [m] by the calibration the host uses for the
  // device being opened (the probe lands on the object's shadow). Points are about
  // spacing_m apart along the path. Writes at most capacity points, 3 doubles each, to
  // xyz_m (the caller's); *count = how many the whole path has (call again with more room
  // for all), *closed = 1 when the path closes on itself. SB_ERR_UNSUPPORTED when the
  // scene has nothing to trace; SB_ERR_INVALID_ARGUMENT for a null count or closed, or a
  // spacing that is not finite and positive.
  virtual int32_t sample_path(double spacing_m, double* xyz_m, uint32_t capacity, uint32_t* count,
                              uint32_t* closed) noexcept = 0;

 protected:
  ~IObjectPath() = default;  // never deleted through this interface
};

}  // namespace sb
