// Optional device extension: an emergency stop the host calls when the process is about
// to die (a fatal signal, std::terminate), so that no hand is left pushed by the last
// force. Queried once, on the main thread after open(), with
// IDevice::query_interface(SB_INTERFACE_EMERGENCY_STOP); a device without it returns null
// and gets no call. It leaves the released IDevice interface as it is.
#pragma once

#include "abi.h"

#define SB_INTERFACE_EMERGENCY_STOP "sb.device.emergency_stop.v1"  // sb::IEmergencyStop

namespace sb {

class IEmergencyStop {
 public:
  // [any thread, including a signal handler; open or not] Commands zero force now and
  // latches it: every later write_force renders zero until the device is closed and
  // opened again. Must be async-signal-safe: no allocation, no locks, no logging, no
  // calls that may block; only stores to memory the device set up in open() and calls
  // POSIX lists as async-signal-safe. May be called more than once, from several
  // threads at the same time, and while the haptic thread is inside read_state or
  // write_force. The pointer returned by query_interface stays valid until destroy().
  virtual void emergency_stop() noexcept = 0;

 protected:
  ~IEmergencyStop() = default;
};

}  // namespace sb
