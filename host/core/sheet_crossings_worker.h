// The background worker that computes the curves where a published frame's surfaces'
// shadows pass through themselves and each other (and then each surface's broken surface
// diagram and its invariants, surface_diagram.h), for frames too large to do it at publish
// (220 ms at 1M triangles on one core here). The haptic thread never waits for it: until
// a frame's curves are filled in, the sticky mode searches the shadow instead.
#pragma once

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "geometry.h"
#include "so4.h"
#include "surface_intersections.h"

namespace sb::core {

struct SheetCrossings;
class SheetCrossingsSlot;

// [any thread] Where the surfaces' shadows under view pass through themselves and each
// other, per surface: [i] holds the curves, or the pieces of curves, on which one of the
// two sheets is surface i's, with a segment index per curve (shadow space, w = 0).
// With cancel set and raised meanwhile, the result is incomplete: drop it.
std::vector<std::shared_ptr<const SheetCrossings>> make_sheet_crossings(const std::vector<const Surface*>& surfaces,
                                                                        const View4& view, unsigned threads,
                                                                        const std::atomic<bool>* cancel = nullptr);
// [any thread] make_sheet_crossings of one surface from its shadow_self_intersections.
std::shared_ptr<const SheetCrossings> sheet_crossings_of_one(std::vector<ShadowCurve> curves);

// One frame's surfaces and their slots (slots[i] for surfaces[i]).
struct SheetCrossingsJob {
  std::vector<std::shared_ptr<SheetCrossingsSlot>> slots;
  std::vector<std::shared_ptr<const Surface>> surfaces;
  View4 view;
};

// One thread at low priority (nice 10) computing on half the cores (one of two here: the
// other stays with the haptic and main threads). Its scratch arrays (~150 bytes per
// triangle of the largest surface, per computing thread) live as long as the worker.
class SheetCrossingsWorker {
 public:
  SheetCrossingsWorker();
  ~SheetCrossingsWorker();  // abandons the job in progress (nobody will read it) and joins
  SheetCrossingsWorker(const SheetCrossingsWorker&) = delete;
  SheetCrossingsWorker& operator=(const SheetCrossingsWorker&) = delete;

  // [main] The job of the newest frame (none: nothing to do for it); an older frame's job
  // not started yet is dropped (that frame is no longer current). A job whose curves are
  // already in derived_data() is filled at once from there; the worker puts what it
  // computes there, so a job is never computed twice.
  void submit(std::optional<SheetCrossingsJob> job);
  // [main, tests] Waits until no job is queued or running; false on timeout.
  bool wait_idle(double timeout_s);

 private:
  void run();
  static bool reuse(SheetCrossingsJob& job);

  std::mutex mutex_;
  std::condition_variable wake_, idle_;
  std::optional<SheetCrossingsJob> queued_;
  bool busy_ = false, stop_ = false;
  std::atomic<bool> cancel_{false};  // raised by the destructor: the running job stops early
  const unsigned threads_;  // for shadow_self_intersections
  std::thread thread_;  // last: starts after the members above exist
};

}  // namespace sb::core
