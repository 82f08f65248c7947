// The shadow frame: an immutable snapshot of the scene geometry and the view, published
// by the main thread and picked up by the haptic thread without locks or waiting.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <shadowbench/shadow.h>

#include "geometry.h"
#include "shadow_index.h"
#include "sheet_crossings_worker.h"
#include "so4.h"
#include "surface_intersections.h"

namespace sb::core {

// One item's geometry as the ABI sees it (4D positions, triangles).
struct ShadowItemData {
  std::shared_ptr<const Surface> surface;  // exactly one of surface / curve is set
  std::shared_ptr<const Curve> curve;
  // The geometric index (built once per geometry, shared by every frame that shows it).
  // Left null, the frame fills it from the cache (surface_index_for / curve_index_for).
  std::shared_ptr<const SurfaceIndex> surface_index;
  std::shared_ptr<const CurveIndex> curve_index;
  // The item's identity as modes see it (SbShadowItem, ABI 1.1); 0 in frames made without.
  uint64_t id = 0, geometry_version = 0, topology_version = 0;
};

// A curve crossing under the frame's view, items as in ShadowFrame::items().
struct FrameCrossing {
  uint32_t index;  // 1-based, in order of first passage (knots::Crossing::index)
  uint32_t over_item, under_item, over_segment, under_segment;
  double over_t, under_t;
  int32_t sign;
  double position[2];
};

// The curves where a surface item's shadow passes through itself or through another
// surface item's under one frame's view, each as a polyline in shadow space (w = 0) with
// its segment index, so the haptic thread can ask how near the probe is to the nearest.
struct SheetCrossings {
  std::vector<ShadowCurve> curves;  // faces: triangles of the items below
  std::vector<std::vector<uint32_t>> near_item, far_item;  // per curve, per segment: whose faces
  std::vector<Curve> lines;         // curves[i] as (x, y, z, 0)
  std::vector<CurveIndex> indexes;  // of lines[i]
};

// One item's SheetCrossings under one frame's view, filled once: by the frame's constructor
// (small surfaces) or later by the exchange's background worker (large ones). Shared by
// the frame and the worker, so a worker still busy when the frame goes writes into a slot
// nobody reads.
class SheetCrossingsSlot {
 public:
  // [any] The curves, or null while they are being computed. Lock-free.
  const SheetCrossings* get() const { return ready_.load(std::memory_order_acquire); }
  // [constructor or worker] At most once.
  void fill(std::shared_ptr<const SheetCrossings> x) {
    owned_ = std::move(x);
    ready_.store(owned_.get(), std::memory_order_release);
  }
  // [main] The frame has gone: nobody will read this slot.
  void abandon() { abandoned_.store(true, std::memory_order_relaxed); }
  bool abandoned() const { return abandoned_.load(std::memory_order_relaxed); }

 private:
  std::shared_ptr<const SheetCrossings> owned_;
  std::atomic<const SheetCrossings*> ready_{nullptr};
  std::atomic<bool> abandoned_{false};
};

class ShadowFrame;

// The ABI view with a back pointer to its frame, so services can map the SbShadowView*
// a tick received to the frame (SbShadowView is the first member: standard layout).
struct ShadowFrameAbi {
  SbShadowView view{};
  uint64_t magic = 0;
  const ShadowFrame* owner = nullptr;
};

// Immutable after construction. Geometry is shared between frames (a view change copies
// no vertex), so publishing a rotated view costs O(items), not O(vertices).
class ShadowFrame {
 public:
  // geometry_generation / view_generation: the scene's two counters (SbShadowView, ABI
  // 1.1); both 0 means "not kept": each is then generation.
  ShadowFrame(uint64_t generation, const View4& view, std::vector<ShadowItemData> items,
              uint64_t geometry_generation = 0, uint64_t view_generation = 0);
  ~ShadowFrame();
  ShadowFrame(const ShadowFrame&) = delete;
  ShadowFrame& operator=(const ShadowFrame&) = delete;

  uint64_t generation() const { return generation_; }
  const View4& view() const { return view_; }
  const std::vector<ShadowItemData>& items() const { return items_; }
  // The ABI view handed to modes; points into this frame.
  const SbShadowView& abi() const { return abi_.view; }
  // The ABI view for a plugin built against ABI 1.minor: its items array has that minor's
  // element size (a 1.0 plugin steps through it by the 1.0 sizeof(SbShadowItem)).
  const SbShadowView& abi_for_minor(uint32_t minor) const { return minor == 0 ? abi_1_0_.view : abi_.view; }
  // The frame a view handed out by abi() belongs to; null for any other view.
  static const ShadowFrame* from_abi(const SbShadowView* view);
  // The crossings of the curve items under the view (knots::analyse over all curves, taken
  // from derived_data() at construction, on the publishing thread). Empty without curves or when the
  // analysis failed (crossing_error() says why).
  const std::vector<FrameCrossing>& crossings() const { return crossings_; }
  const std::string& crossing_error() const { return crossing_error_; }
  // view_shadow of surface item i under this frame's view (computed at construction for
  // surfaces of up to kViewBoxesMaxTriangles), or null: then queries use the 4D boxes.
  const ViewShadow* view_shadow(size_t i) const {
    return i < view_shadows_.size() && !view_shadows_[i].empty() ? &view_shadows_[i] : nullptr;
  }
  static constexpr size_t kViewBoxesMaxTriangles = 120000;  // 1.4 ms a publish at 100k here
  // The curves where surface item i's shadow meets itself or another surface item's under
  // this frame's view, when the frame holds only surfaces, or null. Frames of up to
  // kSheetCrossingsMaxTriangles in all have them from construction; larger ones, up to
  // kSheetCrossingsBackgroundMaxTriangles, from construction when derived_data() holds them
  // already, else once the exchange's worker has computed them (sheet_crossings_slot(i) is
  // then set and pending until filled). With a curve item
  // there are none: the sticky mode searches (a surface's shadow meets curves too).
  const SheetCrossings* sheet_crossings(size_t i) const {
    return i < sheet_slots_.size() && sheet_slots_[i] ? sheet_slots_[i]->get() : nullptr;
  }
  const std::shared_ptr<SheetCrossingsSlot>& sheet_crossings_slot(size_t i) const { return sheet_slots_.at(i); }
  static constexpr size_t kSheetCrossingsMaxTriangles = 6000;  // ~2 ms a publish at 5.7k here
  static constexpr size_t kSheetCrossingsBackgroundMaxTriangles = 2000000;  // ~450 ms, 300 MB scratch

 private:
  uint64_t generation_;
  View4 view_;
  std::vector<ShadowItemData> items_;
  std::vector<SbShadowItem> abi_items_;
  ShadowFrameAbi abi_{};
  std::vector<unsigned char> abi_items_1_0_;  // the same items at SB_SHADOW_ITEM_SIZE_1_0 each
  ShadowFrameAbi abi_1_0_{};
  std::vector<ViewShadow> view_shadows_;  // per item
  std::vector<std::shared_ptr<SheetCrossingsSlot>> sheet_slots_;  // per item; null: never computed
  std::vector<FrameCrossing> crossings_;
  std::string crossing_error_;
  int slot_ = -1;  // in the live-view table from_abi searches
  int slot_1_0_ = -1;
};

// Single writer (main), single reader (haptic). The reader announces the frame it uses
// (a hazard pointer); the writer frees retired frames only when the reader is elsewhere.
// With background analysis (the default), publishing a frame whose sheet crossings are
// pending hands them to a worker thread (started on first need).
class ShadowFrameExchange {
 public:
  // settle_s: how long the newest frame must stand before its analysis starts (see
  // SheetCrossingsWorker).
  explicit ShadowFrameExchange(bool background_analysis = true,
                               double settle_s = SheetCrossingsWorker::kSettleS);
  ~ShadowFrameExchange();
  ShadowFrameExchange(const ShadowFrameExchange&) = delete;
  ShadowFrameExchange& operator=(const ShadowFrameExchange&) = delete;

  // [main] Makes frame current; frees older frames the reader has let go of.
  void publish(std::unique_ptr<const ShadowFrame> frame);
  // [haptic] The current frame, valid until this reader's next acquire() or release().
  // Lock-free, allocation-free. Never null after the first publish.
  const ShadowFrame* acquire();
  // [haptic] The reader holds no frame any more.
  void release();
  // [main] The latest published frame (the main thread's own view of it).
  const ShadowFrame* latest() const { return current_.load(std::memory_order_acquire); }
  // [main] While a main-thread call reads frame f (a mode's frame() gets it as its view
  // and may set the view, which publishes), publish keeps f; unpin lets it go.
  void pin(const ShadowFrame* f) { pinned_ = f; }
  void unpin() {
    pinned_ = nullptr;
    reclaim();
  }
  // [main] The frame pin() keeps (the one a mode's frame() is reading), or null.
  const ShadowFrame* pinned() const { return pinned_; }
  // [main, tests] Waits until the background worker has nothing left to do; false on timeout.
  bool wait_for_background(double timeout_s);
  // [main] What the background analysis of the latest frame is doing (Current when there is
  // none to do, or its curves are in).
  SheetCrossingsWorker::State analysis_state() const {
    const SheetCrossingsWorker* w = worker_.get();
    return w ? w->state() : SheetCrossingsWorker::State::Current;
  }
  // [tests] The worker's counts (zeros before it starts).
  SheetCrossingsWorker::Counts analysis_counts() const {
    return worker_ ? worker_->counts() : SheetCrossingsWorker::Counts{};
  }

 private:
  void reclaim();
  std::atomic<const ShadowFrame*> current_{nullptr};
  std::atomic<const ShadowFrame*> in_use_{nullptr};  // the reader's hazard pointer
  std::vector<const ShadowFrame*> retired_;         // main thread only
  const ShadowFrame* pinned_ = nullptr;             // main thread only: see pin()
  bool background_;
  double settle_s_;
  std::unique_ptr<SheetCrossingsWorker> worker_;
};

}  // namespace sb::core
