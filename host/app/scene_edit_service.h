// The scene-editing service modes use (sb.scene_edit.v1, scene_edit.h): item ids,
// transactions with undo, checked changes, and the grab channel a tick moves vertices
// through. Checks everything before SceneModel changes anything.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <shadowbench/scene_edit.h>

#include "scene_model.h"

namespace sb::app {

class SceneEditService final : public sb::ISceneEdit {
 public:
  // [main] The thread that constructs the service is the main thread for its checks.
  // log receives one sentence per refused call.
  explicit SceneEditService(SceneModel& scene, std::function<void(const std::string&)> log = {});
  void set_log(std::function<void(const std::string&)> log) { log_ = std::move(log); }

  uint32_t item_count() noexcept override;
  uint64_t item_id_at(uint32_t index) noexcept override;
  int32_t item_info(uint64_t id, SbItemInfo* out) noexcept override;
  int32_t read_positions(uint64_t id, double* out, uint32_t capacity, uint32_t* vertex_count) noexcept override;
  int32_t read_triangles(uint64_t id, uint32_t* out, uint32_t capacity, uint32_t* triangle_count) noexcept override;
  int32_t begin_edit(const char* label) noexcept override;
  int32_t commit_edit() noexcept override;
  int32_t cancel_edit() noexcept override;
  int32_t add_curve(const SbCurve* curve, uint64_t* out_id) noexcept override;
  int32_t add_surface(const SbSurface* surface, uint64_t* out_id) noexcept override;
  int32_t replace_positions(uint64_t id, const double* positions, uint32_t vertex_count, uint32_t dim) noexcept override;
  int32_t move_vertices(uint64_t id, const uint32_t* indices, const double* positions, uint32_t count,
                        uint32_t dim) noexcept override;
  int32_t replace_curve(uint64_t id, const SbCurve* curve) noexcept override;
  int32_t replace_surface(uint64_t id, const SbSurface* surface) noexcept override;
  int32_t remove_item(uint64_t id) noexcept override;
  int32_t grab_begin(uint64_t id, const uint32_t* indices, uint32_t count, uint32_t* out_handle) noexcept override;
  int32_t grab_move(uint32_t handle, const double* positions4, uint32_t count) noexcept override;
  int32_t grab_end(uint32_t handle, uint32_t cancel) noexcept override;
  uint32_t grab_status(uint32_t handle, uint64_t* applied_version) noexcept override;

  // [main] Applies the grab channel: checks new grabs, moves live ones to their newest
  // positions (one positions-only change per item, one publish), ends released ones.
  // Called once per frame and once per control step. True when something was applied.
  bool apply_grabs();
  // [main] Cancels an open transaction and every grab (the mode is going).
  void reset();
  // [main] Calls refused so far (tests and the report).
  uint64_t refused() const { return refused_; }

 private:
  enum SlotState : uint32_t { kFree = 0, kPending = 1, kLive = 2, kRefused = 3, kClaiming = 4 };
  struct Slot {
    std::atomic<uint32_t> state{kFree};
    std::atomic<uint32_t> handle{0};  // changes at each claim, so a stale handle names nothing
    std::atomic<uint32_t> ended{0};   // 1 end, 2 end and cancel
    std::atomic<uint32_t> seq{0};     // seqlock over positions: odd while the writer writes
    std::atomic<uint32_t> moves{0};   // completed grab_move calls
    std::atomic<uint64_t> applied_version{0};
    uint64_t item = 0;
    uint32_t count = 0;
    uint32_t indices[SB_GRAB_MAX_VERTICES] = {};
    std::atomic<double> positions[SB_GRAB_MAX_VERTICES * 4];
    // Main thread only.
    uint32_t applied_moves = 0;
    bool own_step = false;  // the grab opened its own undo step
    std::vector<double> original;  // the vertices at grab_begin, #count by 4
  };

  bool on_main(const char* method);  // false (and counted) from any other thread
  int32_t refuse(const std::string& method, const std::string& why, int32_t status = SB_ERR_INVALID_ARGUMENT);
  // Runs change inside the open transaction, or in one of its own (one undo step).
  template <class Change>
  int32_t in_step(const char* label, Change&& change);
  // Checks and applies new positions of some vertices of part id (main).
  int32_t apply_moves(const std::string& method, uint64_t id, const uint32_t* indices, const double* p,
                      uint32_t count, uint32_t dim, bool all);
  Slot* slot_of(uint32_t handle);
  void end_slot(Slot& s);

  SceneModel& scene_;
  std::function<void(const std::string&)> log_;
  std::thread::id main_;
  std::atomic<uint64_t> off_main_calls_{0};
  uint64_t off_main_reported_ = 0;
  uint64_t refused_ = 0;
  std::string name_;  // item_info's name, valid until the next call
  std::array<Slot, SB_GRAB_MAX_SLOTS> slots_;
  std::atomic<uint32_t> next_handle_{1};
};

}  // namespace sb::app
