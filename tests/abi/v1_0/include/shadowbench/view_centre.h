// Host service: the view centre, the shadow-space point at the screen centre. Moving it is
// a translation of the whole shadow for the eye AND the hand in tandem (thesis 4.5.1): the
// 3D camera looks at it, and the device's workspace centre maps onto it (the probe's
// shadow position = calibrated device position + centre; forces are unchanged).
//
// Added after ABI 1.0 as a separate service, so 1.0 hosts and plugins are unaffected: a
// mode asks IHost::query_service(SB_SERVICE_VIEW_CENTRE) and must work without it (null:
// the centre is the shadow origin for good).
//
// The host resets the centre to the origin on "reset view", when the active mode changes
// and when the scene's objects change (docs/MODES.md); a mode that steers it therefore
// reads it back with get_centre each frame rather than trusting its own copy.
#pragma once

#include "abi.h"

#define SB_SERVICE_VIEW_CENTRE "sb.view_centre.v1"  // sb::IViewCentre

namespace sb {

class IViewCentre {
 public:
  // [main] Writes the current centre, shadow space [su], to xyz3 (3 doubles, the
  // caller's). A null pointer is ignored.
  virtual void get_centre(double* xyz3) noexcept = 0;
  // [main] Moves the centre to xyz3 (3 doubles, read during the call) [su]. The camera
  // follows from the next rendered frame, the probe mapping from the next servo tick.
  // SB_ERR_INVALID_ARGUMENT for null or non-finite input (the centre is unchanged).
  // The host does not ease it: a mode that moves it limits its own steps.
  virtual int32_t set_centre(const double* xyz3) noexcept = 0;

 protected:
  ~IViewCentre() = default;  // never deleted through this interface
};

}  // namespace sb
