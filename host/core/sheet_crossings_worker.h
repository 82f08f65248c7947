// The background worker that computes the curves where a published frame's surfaces'
// shadows pass through themselves and each other (and then each surface's broken surface
// diagram and its invariants, surface_diagram.h), for frames too large to do it at publish
// (220 ms at 1M triangles on one core here). The haptic thread never waits for it: until
// a frame's curves are filled in, the sticky mode searches the shadow instead.
#pragma once

#include <atomic>
#include <chrono>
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

// One thread at low priority (nice 10, make_this_thread_background: the haptic and main
// threads preempt it) computing on half the cores (one of two here). While frames stream (a view turning, a drag, physics) it computes
// nothing: a job starts once the newest one has stood for settle_s, and a job running when
// a frame of another state comes is abandoned (its frame is no longer current; an analysis
// of a 1M-triangle surface takes ~450 ms, ten times the interval of a drag's frames). Its
// scratch arrays (~150 bytes per triangle of the largest surface, per computing thread)
// live as long as the worker.
class SheetCrossingsWorker {
 public:
  static constexpr double kSettleS = 0.1;
  explicit SheetCrossingsWorker(double settle_s = kSettleS);
  ~SheetCrossingsWorker();  // abandons the job in progress (nobody will read it) and joins
  SheetCrossingsWorker(const SheetCrossingsWorker&) = delete;
  SheetCrossingsWorker& operator=(const SheetCrossingsWorker&) = delete;

  // [main] The job of the newest frame (none: nothing to do for it); an older frame's job
  // not started yet is dropped, and one running is abandoned unless it computes the same
  // surfaces and view (that frame is no longer current). A job whose curves are already in
  // derived_data() is filled at once from there; the worker puts what it computes there, so
  // a job is never computed twice.
  void submit(std::optional<SheetCrossingsJob> job);
  // [main, tests] Waits until no job is queued or running; false on timeout.
  bool wait_idle(double timeout_s);

  // What the newest frame's analysis is doing: nothing to do (Current: its curves are in, or
  // it needs none), waiting for the frames to settle, or running. While it is not Current
  // the frame's curves are missing and every consumer says "updating" (the last view's
  // curves are not this view's).
  enum class State { Current, Settling, Running };
  // [any]
  State state() const;
  // [tests] How many jobs were abandoned for a newer frame, and how many ran to the end.
  struct Counts {
    size_t abandoned = 0, completed = 0;
  };
  Counts counts() const;

 private:
  void run();
  static bool reuse(SheetCrossingsJob& job);

  mutable std::mutex mutex_;
  std::condition_variable wake_, idle_;
  std::optional<SheetCrossingsJob> queued_;
  std::chrono::steady_clock::time_point queued_at_;
  std::vector<const Surface*> running_surfaces_;  // the running job's key (under mutex_)
  View4 running_view_;
  bool busy_ = false, stop_ = false;
  // Raised by the destructor or by a frame of another state: the running job stops early.
  std::atomic<bool> cancel_{false};
  std::atomic<int> state_{int(State::Current)};
  Counts counts_;
  const double settle_s_;
  const unsigned threads_;  // for shadow_self_intersections
  std::thread thread_;  // last: starts after the members above exist
};

}  // namespace sb::core
