// Host service: the hand in the host's 4D simulation (thesis 5.3.1, 6.2.2.3).
//
// Added in ABI 1.1 as a separate service, so older hosts and plugins are unaffected: a
// mode asks IHost::query_service(SB_SERVICE_PHYSICS) and must work without it (null: the
// host simulates nothing). Not included by shadowbench.h; include it where it is used.
//
// The host steps every scene item whose material is not `fixed` (docs/USER.md, "Physics")
// on its own thread in real time, or in lockstep in a scripted run, and publishes the
// positions like any edit. A mode grabs one vertex of a simulated item: a spring of the
// given stiffness joins the vertex to a target point the mode moves (object space, R^4);
// the hand feels minus the spring's pull. Fixed items are obstacles but cannot be grabbed.
//
// Threads. grab, move_grab and release are [main]: the host applies them before the next
// simulation step. read_hand is [haptic or main]: it copies the state the simulation
// published after its latest step, without locking, waiting or allocating.
#pragma once

#include "abi.h"

#define SB_SERVICE_PHYSICS "sb.physics.v1"  // sb::IPhysics

extern "C" {

// The hand's state after the latest simulation step. The caller sets struct_size (at
// least SB_PHYSICS_HAND_SIZE_1_1); the host writes no more than that many bytes.
struct SbPhysicsHand {
  uint32_t struct_size;
  uint32_t grabbing;         // 1 while a grab holds a vertex
  uint64_t item_id;          // the grabbed item (SbShadowItem::item_id), 0 when none
  uint32_t vertex;           // the grabbed vertex
  uint32_t contacts;         // pairs the last step pushed apart (a collision's jolt follows)
  double point[4];           // the grabbed vertex now, object space [su]
  double target[4];          // the spring's other end, as the latest step used it [su]
  double force_n[4];         // on the hand, object space [N]: minus the spring's pull
  double t_s;                // simulated time of that step [s]
  uint64_t steps;            // steps done so far
};
#define SB_PHYSICS_HAND_SIZE_1_1 136u

}  // extern "C"

namespace sb {

class IPhysics {
 public:
  // [main] 1 when the scene has a simulated item (some material other than fixed).
  virtual uint32_t active() noexcept = 0;
  // [main] 1 when item id moves in the simulation (known, not fixed), else 0.
  virtual uint32_t simulated(uint64_t id) noexcept = 0;
  // [main] Grabs vertex `vertex` of item id with a spring of stiffness [N/su] towards
  // target4 (4 doubles, object space, read during the call). Replaces an earlier grab.
  // SB_ERR_INVALID_ARGUMENT: unknown or fixed item, vertex past #V, non-finite or
  // non-positive input, a stiffness above 1e9 or a coordinate beyond 1e6 (the world's
  // ranges: docs/PHYSICS.md) (nothing changes).
  virtual int32_t grab(uint64_t id, uint32_t vertex, const double* target4, double stiffness) noexcept = 0;
  // [main] Moves the grab's target (4 doubles, object space). SB_ERR_STATE without a grab,
  // SB_ERR_INVALID_ARGUMENT for null or non-finite input, or a coordinate beyond 1e6.
  virtual int32_t move_grab(const double* target4) noexcept = 0;
  // [main] Lets go (nothing when nothing is held).
  virtual void release() noexcept = 0;
  // [haptic or main] Copies the latest published hand state into *out. SB_ERR_SIZE when
  // out->struct_size < SB_PHYSICS_HAND_SIZE_1_1, SB_ERR_INVALID_ARGUMENT for null.
  virtual int32_t read_hand(SbPhysicsHand* out) noexcept = 0;

 protected:
  ~IPhysics() = default;  // never deleted through this interface
};

}  // namespace sb
