#include "shadow_frame.h"

#include <algorithm>
#include <cstddef>
#include <cstring>
#include <string>
#include <type_traits>

#include "derived_data.h"
#include "knots/knot_diagram.h"

namespace sb::core {

namespace {
constexpr uint64_t kFrameMagic = 0x53424652414D4531ull;  // "SBFRAME1"
static_assert(std::is_standard_layout_v<ShadowFrameAbi>);
static_assert(offsetof(ShadowFrameAbi, view) == 0);

// Live frames' views, so from_abi never reads past a view that is not a frame's (a plain
// SbShadowView, e.g. the servo loop's empty one). First free slot: frames are few at a
// time (current + retired), so lookups scan a handful of slots. Lock-free.
constexpr uint32_t kSlots = 256;
std::atomic<const SbShadowView*> g_live[kSlots];
std::atomic<uint32_t> g_high{0};  // slots [0, g_high) may be in use

int register_view(const SbShadowView* v) {
  for (uint32_t i = 0; i < kSlots; ++i) {
    const SbShadowView* expected = nullptr;
    if (g_live[i].compare_exchange_strong(expected, v, std::memory_order_acq_rel)) {
      uint32_t h = g_high.load(std::memory_order_relaxed);
      while (h < i + 1 && !g_high.compare_exchange_weak(h, i + 1, std::memory_order_acq_rel)) {}
      return int(i);
    }
  }
  return -1;  // full: this frame answers no queries (more than 256 frames alive at once)
}

// The first scalar of a vector of packed glm vectors (dvec4: 4 doubles), null when empty
// (an empty item: no element to take the address of).
template <class V>
const auto* first_of(const std::vector<V>& v) {
  return v.empty() ? nullptr : &v.front().x;
}

}  // namespace

const ShadowFrame* ShadowFrame::from_abi(const SbShadowView* view) {
  if (!view) return nullptr;
  const uint32_t n = g_high.load(std::memory_order_acquire);
  for (uint32_t i = 0; i < n; ++i)
    if (g_live[i].load(std::memory_order_acquire) == view) {
      const auto* a = reinterpret_cast<const ShadowFrameAbi*>(view);
      return a->magic == kFrameMagic ? a->owner : nullptr;
    }
  return nullptr;
}

ShadowFrame::~ShadowFrame() {
  for (const auto& x : sheet_slots_)
    if (x) x->abandon();
  if (slot_ >= 0) g_live[slot_].store(nullptr, std::memory_order_release);
  if (slot_1_0_ >= 0) g_live[slot_1_0_].store(nullptr, std::memory_order_release);
}


ShadowFrame::ShadowFrame(uint64_t generation, const View4& view, std::vector<ShadowItemData> items,
                         uint64_t geometry_generation, uint64_t view_generation)
    : generation_(generation), view_(view), items_(std::move(items)) {
  if (geometry_generation == 0 && view_generation == 0) geometry_generation = view_generation = generation;
  abi_items_.reserve(items_.size());
  for (ShadowItemData& it : items_) {
    if (it.surface && !it.surface_index) it.surface_index = surface_index_for(it.surface);
    if (it.curve && !it.curve_index) it.curve_index = curve_index_for(it.curve);
  }
  for (const ShadowItemData& it : items_) {
    SbShadowItem a{};
    a.struct_size = sizeof(SbShadowItem);
    if (it.surface) {
      a.dim = it.surface->source_dim;
      a.vertex_count = uint32_t(it.surface->positions.size());
      a.positions = first_of(it.surface->positions);
      a.triangle_count = uint32_t(it.surface->triangles.size());
      a.triangles = first_of(it.surface->triangles);
    } else if (it.curve) {
      a.dim = it.curve->source_dim;
      a.vertex_count = uint32_t(it.curve->positions.size());
      a.positions = first_of(it.curve->positions);
      a.closed_curve = it.curve->closed ? 1 : 0;
    }
    a.item_id = it.id;
    a.geometry_version = it.geometry_version;
    a.topology_version = it.topology_version;
    abi_items_.push_back(a);
  }
  SbShadowView& v = abi_.view;
  v.struct_size = sizeof(SbShadowView);
  v.generation = generation_;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) v.rotation[r * 4 + c] = view_.rotation[c][r];  // row-major
  v.projection = view_.projection == Projection::Perspective ? SB_PROJECTION_PERSPECTIVE
                                                             : SB_PROJECTION_ORTHOGRAPHIC;
  v.eye_distance = view_.eye_distance;
  v.item_count = uint32_t(abi_items_.size());
  v.items = abi_items_.data();
  v.geometry_generation = geometry_generation;
  v.view_generation = view_generation;
  v.item_stride = uint32_t(sizeof(SbShadowItem));
  abi_.magic = kFrameMagic;
  abi_.owner = this;
  slot_ = register_view(&abi_.view);
  // A 1.0 plugin indexes items by its own (shorter) sizeof: it gets the prefixes packed.
  abi_items_1_0_.resize(abi_items_.size() * SB_SHADOW_ITEM_SIZE_1_0);
  for (size_t i = 0; i < abi_items_.size(); ++i) {
    SbShadowItem a = abi_items_[i];
    a.struct_size = SB_SHADOW_ITEM_SIZE_1_0;
    std::memcpy(abi_items_1_0_.data() + i * SB_SHADOW_ITEM_SIZE_1_0, &a, SB_SHADOW_ITEM_SIZE_1_0);
  }
  abi_1_0_.view = v;
  abi_1_0_.view.items = reinterpret_cast<const SbShadowItem*>(abi_items_1_0_.empty() ? nullptr : abi_items_1_0_.data());
  abi_1_0_.view.item_stride = SB_SHADOW_ITEM_SIZE_1_0;
  abi_1_0_.magic = kFrameMagic;
  abi_1_0_.owner = this;
  slot_1_0_ = register_view(&abi_1_0_.view);

  // The exact shadow boxes of every surface's BVH nodes under this view, so the haptic
  // thread's searches near the probe visit a few nodes instead of every node whose 4D box
  // might reach (1.4 ms at 100k triangles here, 3.9 ms at 200k: larger meshes keep the
  // 4D boxes, whose depth pruning already serves them).
  {
    const QueryView qv = make_query_view(v.rotation, v.projection == SB_PROJECTION_PERSPECTIVE, v.eye_distance);
    view_shadows_.resize(items_.size());
    for (size_t i = 0; i < items_.size(); ++i)
      if (items_[i].surface && items_[i].surface_index && items_[i].surface->triangles.size() <= kViewBoxesMaxTriangles)
        view_shadows_[i] = core::view_shadow(*items_[i].surface, *items_[i].surface_index, qv);
  }

  // Where the surfaces' shadows pass through themselves and each other, so the sticky mode
  // hears each passage through one from the curves themselves (over/under from their two
  // depths): now for small frames, in the exchange's background for large ones. With a
  // curve item it searches instead (a surface's shadow meets curves too).
  sheet_slots_.resize(items_.size());
  size_t triangles = 0;
  bool surfaces_only = !items_.empty();
  SurfaceSet surfaces;
  for (const ShadowItemData& it : items_) {
    surfaces_only &= it.surface && !it.surface->triangles.empty();
    if (it.surface) triangles += it.surface->triangles.size(), surfaces.push_back(it.surface);
  }
  if (surfaces_only && triangles <= kSheetCrossingsBackgroundMaxTriangles) {
    for (auto& slot : sheet_slots_) slot = std::make_shared<SheetCrossingsSlot>();
    // Small frames compute now; large ones take what is already known (a view seen
    // before, or asked for by another consumer) and leave the rest to the worker.
    const auto x = triangles <= kSheetCrossingsMaxTriangles ? derived_data().sheet_crossings(surfaces, view_, 1)
                                                            : derived_data().find_sheet_crossings(surfaces, view_);
    if (x)
      for (size_t i = 0; i < items_.size(); ++i) sheet_slots_[i]->fill((*x)[i]);
  }

  // Crossings of the curve items, on the publishing (main) thread, so modes read them on
  // the haptic thread for free; the analysis itself is derived_data()'s, shared with --info
  // and the UI's summaries.
  CurveSet curves;
  std::vector<uint32_t> curve_item;
  for (size_t i = 0; i < items_.size(); ++i)
    if (items_[i].curve && items_[i].curve->closed && items_[i].curve->positions.size() >= 3) {
      curves.push_back(items_[i].curve);
      curve_item.push_back(uint32_t(i));
    }
  size_t points = 0;
  for (const auto& c : curves) points += c->positions.size();
  constexpr size_t kMaxCrossingPoints = 200000;  // the analysis runs on every published frame
  if (points > kMaxCrossingPoints) {
    crossing_error_ = "crossings not computed: " + std::to_string(points) + " curve points (more than " +
                      std::to_string(kMaxCrossingPoints) + ")";
  } else if (!curves.empty()) {
    const std::shared_ptr<const KnotAnalysis> a = derived_data().knot_analysis(curves, view_);
    if (a->diagram) {
      for (const knots::Crossing& c : a->diagram->crossings) {
        FrameCrossing f{};
        f.index = c.index;
        f.over_item = curve_item[c.over_component];
        f.under_item = curve_item[c.under_component];
        f.over_segment = c.over_segment, f.under_segment = c.under_segment;
        f.over_t = c.over_t, f.under_t = c.under_t;
        f.sign = c.sign;
        f.position[0] = c.position.x, f.position[1] = c.position.y;
        crossings_.push_back(f);
      }
    } else {
      crossing_error_ = a->error;
    }
  }
}

ShadowFrameExchange::ShadowFrameExchange(bool background_analysis, double settle_s)
    : background_(background_analysis), settle_s_(settle_s) {}

ShadowFrameExchange::~ShadowFrameExchange() {
  // The reader has stopped by now (the servo loop is joined before the exchange dies).
  for (const ShadowFrame* f : retired_) delete f;
  delete current_.load();
}

void ShadowFrameExchange::publish(std::unique_ptr<const ShadowFrame> frame) {
  if (background_) {
    std::optional<SheetCrossingsJob> job;
    const auto& items = frame->items();
    if (!items.empty() && frame->sheet_crossings_slot(0) && !frame->sheet_crossings_slot(0)->get()) {
      job.emplace();
      job->view = frame->view();
      for (size_t i = 0; i < items.size(); ++i) {
        job->slots.push_back(frame->sheet_crossings_slot(i));
        job->surfaces.push_back(items[i].surface);
      }
    }
    if (job && !worker_) worker_ = std::make_unique<SheetCrossingsWorker>(settle_s_);
    if (worker_) worker_->submit(std::move(job));  // also drops an older frame's queued job
  }
  const ShadowFrame* old = current_.exchange(frame.release(), std::memory_order_acq_rel);
  if (old) retired_.push_back(old);
  reclaim();
}

void ShadowFrameExchange::reclaim() {
  const ShadowFrame* held = in_use_.load(std::memory_order_seq_cst);
  auto keep = std::remove_if(retired_.begin(), retired_.end(), [this, held](const ShadowFrame* f) {
    if (f == held || f == pinned_) return false;
    delete f;
    return true;
  });
  retired_.erase(keep, retired_.end());
}

const ShadowFrame* ShadowFrameExchange::acquire() {
  // Classic hazard pointer: announce, then confirm it is still current, so the writer
  // either sees the announcement or has not retired the frame yet.
  const ShadowFrame* f = current_.load(std::memory_order_seq_cst);
  for (;;) {
    in_use_.store(f, std::memory_order_seq_cst);
    const ShadowFrame* again = current_.load(std::memory_order_seq_cst);
    if (again == f) return f;
    f = again;
  }
}

bool ShadowFrameExchange::wait_for_background(double timeout_s) {
  return !worker_ || worker_->wait_idle(timeout_s);
}

void ShadowFrameExchange::release() { in_use_.store(nullptr, std::memory_order_seq_cst); }

}  // namespace sb::core
