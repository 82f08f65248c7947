// Extension of the simulated device: the forces it was given, for tests and reports.
// Ask for it with IDevice::query_interface(SB_SIMULATED_RECORD_V1); frozen once released.
#pragma once

#include <atomic>
#include <cstdint>

#define SB_SIMULATED_RECORD_V1 "sb.simulated.record.v1"

// The layout of the simulated device's last_force_file: the latest force it rendered (the
// host's force after output enable and emergency stop), kept in a shared mapping so a
// reader sees it even after the host died. Lock-free atomics of plain 8-byte values, so
// another process may read the file as 6 doubles and 2 uint64 in this order.
#define SB_SIMULATED_LAST_FORCE_MAGIC 0x3146544c53414253ull  // "SBSALTF1" little endian
struct SbSimulatedLastForce {
  std::atomic<uint64_t> magic;              // SB_SIMULATED_LAST_FORCE_MAGIC once open() mapped it
  std::atomic<uint64_t> writes;             // forces written since open() (emergency stops count)
  std::atomic<uint64_t> emergency_stopped;  // 1 after emergency_stop()
  std::atomic<double> t_s;                  // servo time of the state the force answered [s]
  std::atomic<double> force_n[3];           // [N], device axes
};
static_assert(sizeof(SbSimulatedLastForce) == 7 * 8, "a plain layout another process can read");

namespace sb {

class ISimulatedRecord {
 public:
  // [any] Number of forces recorded so far (one per write_force, up to record_capacity).
  virtual uint64_t count() noexcept = 0;
  // [any, i < count()] The i-th force: *t_s = servo time of the state it answered [s],
  // f3[0..2] = the force rendered [N], device axes (zero while output was disabled).
  virtual int32_t at(uint64_t i, double* t_s, double* f3) noexcept = 0;
  // [any] Forces not recorded because the buffer was full.
  virtual uint64_t dropped() noexcept = 0;

 protected:
  ~ISimulatedRecord() = default;
};

}  // namespace sb
