#include "sheet_crossings_worker.h"

#include <algorithm>
#include <chrono>

#include "derived_data.h"
#include "shadow_frame.h"
#include "thread_role.h"

namespace sb::core {

namespace {

std::shared_ptr<const SheetCrossings> indexed(SheetCrossings x) {
  for (const ShadowCurve& c : x.curves) {
    Curve line;
    line.closed = c.closed;
    for (const glm::dvec3& q : c.points) line.positions.push_back(glm::dvec4(q, 0.0));
    x.indexes.push_back(build_curve_index(line));
    x.lines.push_back(std::move(line));
  }
  return std::make_shared<const SheetCrossings>(std::move(x));
}

// Surface `item`'s share of curve c of the union mesh: the runs of segments with one of
// its faces (all of c for a crossing of two of its own sheets), faces made local.
void add_share(SheetCrossings* x, const ShadowCurve& c, uint32_t item, const std::vector<uint32_t>& first_face) {
  auto item_of = [&](uint32_t f) {
    return uint32_t(std::upper_bound(first_face.begin(), first_face.end(), f) - first_face.begin() - 1);
  };
  const size_t n = c.points.size(), segs = c.near_face.size();
  if (n < 2 || segs == 0) return;
  std::vector<char> mine(segs);
  size_t count = 0;
  for (size_t k = 0; k < segs; ++k) count += mine[k] = item_of(c.near_face[k]) == item || item_of(c.far_face[k]) == item;
  if (count == 0) return;
  // A run starts after a segment that is not ours (a closed curve wholly ours stays closed).
  const bool whole = c.closed && count == segs;
  size_t start = 0;
  if (c.closed && !whole)
    while (mine[start]) ++start;
  ShadowCurve* run = nullptr;
  for (size_t step = 0; step < segs; ++step) {
    const size_t k = c.closed ? (start + step) % segs : step;
    if (!mine[k]) {
      run = nullptr;
      continue;
    }
    if (!run) {
      x->curves.emplace_back();
      x->near_item.emplace_back();
      x->far_item.emplace_back();
      run = &x->curves.back();
      run->closed = whole;
      run->points.push_back(c.points[k]);
      run->near_w.push_back(c.near_w[k]);
      run->far_w.push_back(c.far_w[k]);
    }
    const size_t k1 = (k + 1) % n;
    if (!(whole && step + 1 == segs)) {  // a closed run's last segment ends at its first point
      run->points.push_back(c.points[k1]);
      run->near_w.push_back(c.near_w[k1]);
      run->far_w.push_back(c.far_w[k1]);
    }
    const uint32_t ni = item_of(c.near_face[k]), fi = item_of(c.far_face[k]);
    run->near_face.push_back(c.near_face[k] - first_face[ni]);
    run->far_face.push_back(c.far_face[k] - first_face[fi]);
    x->near_item.back().push_back(ni);
    x->far_item.back().push_back(fi);
  }
}

}  // namespace

std::vector<std::shared_ptr<const SheetCrossings>> make_sheet_crossings(const std::vector<const Surface*>& surfaces,
                                                                        const View4& view, unsigned threads,
                                                                        const std::atomic<bool>* cancel) {
  ShadowOptions options;
  options.threads = threads;
  options.cancel = cancel;
  std::vector<std::shared_ptr<const SheetCrossings>> out;
  if (surfaces.size() == 1) {
    out.push_back(sheet_crossings_of_one(shadow_self_intersections(*surfaces[0], view, options)));
    return out;
  }
  // Several surfaces: one mesh of them all, so crossings between two are found like a
  // surface's own (the mesh's connectivity still keeps them apart).
  Surface all;
  std::vector<uint32_t> first_face;
  for (const Surface* s : surfaces) {
    const uint32_t base = uint32_t(all.positions.size()), nv = uint32_t(s->positions.size());
    first_face.push_back(uint32_t(all.triangles.size()));
    all.positions.insert(all.positions.end(), s->positions.begin(), s->positions.end());
    for (const glm::u32vec3& t : s->triangles) {
      glm::u32vec3 u;  // a bad index stays bad (never another surface's vertex)
      for (int k = 0; k < 3; ++k) u[k] = t[k] < nv ? t[k] + base : UINT32_MAX;
      all.triangles.push_back(u);
    }
  }
  const std::vector<ShadowCurve> curves = shadow_self_intersections(all, view, options);
  for (uint32_t i = 0; i < surfaces.size(); ++i) {
    SheetCrossings x;
    for (const ShadowCurve& c : curves) add_share(&x, c, i, first_face);
    out.push_back(indexed(std::move(x)));
  }
  return out;
}

std::shared_ptr<const SheetCrossings> sheet_crossings_of_one(std::vector<ShadowCurve> curves) {
  SheetCrossings x;
  x.curves = std::move(curves);
  for (const ShadowCurve& c : x.curves) {
    x.near_item.emplace_back(c.near_face.size(), 0u);
    x.far_item.emplace_back(c.near_face.size(), 0u);
  }
  return indexed(std::move(x));
}

SheetCrossingsWorker::SheetCrossingsWorker(double settle_s)
    : settle_s_(std::max(0.0, settle_s)),
      threads_(std::max(1u, std::thread::hardware_concurrency() / 2)),
      thread_([this] { run(); }) {}

SheetCrossingsWorker::~SheetCrossingsWorker() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
    queued_.reset();
  }
  cancel_.store(true, std::memory_order_relaxed);
  wake_.notify_all();
  thread_.join();
}

bool SheetCrossingsWorker::reuse(SheetCrossingsJob& job) {
  const auto x = derived_data().find_sheet_crossings(job.surfaces, job.view);
  if (!x || x->size() != job.slots.size()) return false;
  for (const auto& s : job.surfaces)
    if (!derived_data().find_surface_diagram(s, job.view)) return false;  // the worker still has that to do
  for (size_t i = 0; i < job.slots.size(); ++i) job.slots[i]->fill((*x)[i]);
  return true;
}

void SheetCrossingsWorker::submit(std::optional<SheetCrossingsJob> job) {
  {
    std::lock_guard lock(mutex_);
    queued_.reset();
    if (job && !reuse(*job)) {
      queued_ = std::move(job);
      queued_at_ = std::chrono::steady_clock::now();
    }
    // The running job is another state's: nobody will read it.
    if (busy_) {
      bool same = queued_ && queued_->surfaces.size() == running_surfaces_.size() &&
                  same_view(queued_->view, running_view_);
      for (size_t i = 0; same && i < running_surfaces_.size(); ++i)
        same = queued_->surfaces[i].get() == running_surfaces_[i];
      if (!same) cancel_.store(true, std::memory_order_relaxed);
    }
    state_.store(int(queued_ ? State::Settling : busy_ && !cancel_.load() ? State::Running : State::Current),
                 std::memory_order_release);
  }
  wake_.notify_all();
}

bool SheetCrossingsWorker::wait_idle(double timeout_s) {
  std::unique_lock lock(mutex_);
  return idle_.wait_for(lock, std::chrono::duration<double>(timeout_s), [this] { return !queued_ && !busy_; });
}

SheetCrossingsWorker::State SheetCrossingsWorker::state() const {
  return State(state_.load(std::memory_order_acquire));
}

SheetCrossingsWorker::Counts SheetCrossingsWorker::counts() const {
  std::lock_guard lock(mutex_);
  return counts_;
}

void SheetCrossingsWorker::run() {
  // Behind every other thread for the CPU; the threads it starts for a job inherit it.
  make_this_thread_background();
  const auto settle = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(settle_s_));
  std::unique_lock lock(mutex_);
  for (;;) {
    if (!queued_) {
      if (!busy_) state_.store(int(State::Current), std::memory_order_release);
      idle_.notify_all();
    }
    wake_.wait(lock, [this] { return stop_ || queued_; });
    if (stop_) return;
    // Frames still coming (each submit restarts the clock): compute nothing yet.
    while (!stop_ && queued_ && std::chrono::steady_clock::now() < queued_at_ + settle)
      wake_.wait_until(lock, queued_at_ + settle);
    if (stop_) return;
    if (!queued_) continue;
    SheetCrossingsJob job = std::move(*queued_);
    queued_.reset();
    if (job.slots.empty() || job.slots[0]->abandoned()) continue;
    busy_ = true;
    cancel_.store(false, std::memory_order_relaxed);
    running_surfaces_.clear();
    for (const auto& s : job.surfaces) running_surfaces_.push_back(s.get());
    running_view_ = job.view;
    state_.store(int(State::Running), std::memory_order_release);
    lock.unlock();
    auto x = derived_data().sheet_crossings(job.surfaces, job.view, threads_, &cancel_);
    if (!cancel_.load(std::memory_order_relaxed)) {
      for (size_t i = 0; i < job.slots.size(); ++i) job.slots[i]->fill((*x)[i]);
      // Then each surface's broken surface diagram and invariants, for --info, the scene
      // panel and the colouring mode (from the curves just computed, for one surface).
      for (const auto& s : job.surfaces) {
        if (cancel_.load(std::memory_order_relaxed) || job.slots[0]->abandoned()) break;
        derived_data().surface_diagram(s, job.view, threads_, &cancel_);
      }
    }
    const bool cancelled = cancel_.load(std::memory_order_relaxed);  // incomplete: not kept
    job = SheetCrossingsJob{};  // may free the surfaces: outside the lock, never on the haptic thread
    x.reset();
    lock.lock();
    if (stop_) return;  // the worker is going
    (cancelled ? counts_.abandoned : counts_.completed)++;
    busy_ = false;
    running_surfaces_.clear();
  }
}

}  // namespace sb::core
