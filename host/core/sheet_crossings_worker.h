// The background worker that computes a large surface's shadow self-intersection curves
// for a published frame (220 ms at 1M triangles on one core here: too slow for the main
// thread at publish). The haptic thread never waits for it: until a frame's curves are
// filled in, the sticky mode searches the shadow instead.
#pragma once

#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "geometry.h"
#include "so4.h"

namespace sb::core {

struct SheetCrossings;
class SheetCrossingsSlot;

// The curves of surface under view, with a segment index per curve (shadow space, w = 0).
std::shared_ptr<const SheetCrossings> make_sheet_crossings(const Surface& surface, const View4& view,
                                                           unsigned threads);

struct SheetCrossingsJob {
  std::shared_ptr<SheetCrossingsSlot> slot;
  std::shared_ptr<const Surface> surface;
  View4 view;
};

// One thread at low priority (nice 10), one core: the other core stays with the haptic
// and main threads. Its scratch arrays (~150 bytes per triangle of the largest surface)
// live as long as the worker.
class SheetCrossingsWorker {
 public:
  SheetCrossingsWorker();
  ~SheetCrossingsWorker();  // waits for the job in progress (at most one)
  SheetCrossingsWorker(const SheetCrossingsWorker&) = delete;
  SheetCrossingsWorker& operator=(const SheetCrossingsWorker&) = delete;

  // [main] The jobs of the newest frame; jobs of older frames not started yet are dropped
  // (their frames are no longer current). A job whose surface and view are the last
  // finished job's is filled at once from that result.
  void submit(std::vector<SheetCrossingsJob> jobs);
  // [main, tests] Waits until no job is queued or running; false on timeout.
  bool wait_idle(double timeout_s);

 private:
  void run();
  bool reuse(SheetCrossingsJob& job);  // under mutex_

  std::mutex mutex_;
  std::condition_variable wake_, idle_;
  std::vector<SheetCrossingsJob> queue_;
  bool busy_ = false, stop_ = false;
  std::weak_ptr<const Surface> last_surface_;
  View4 last_view_;
  std::shared_ptr<const SheetCrossings> last_;
  std::thread thread_;  // last: starts after the members above exist
};

}  // namespace sb::core
