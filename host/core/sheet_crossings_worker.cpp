#include "sheet_crossings_worker.h"

#include <chrono>
#include <cstring>

#if defined(__linux__)
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

#include "shadow_frame.h"

namespace sb::core {

std::shared_ptr<const SheetCrossings> make_sheet_crossings(const Surface& surface, const View4& view,
                                                           unsigned threads) {
  auto x = std::make_shared<SheetCrossings>();
  ShadowOptions options;
  options.threads = threads;
  x->curves = shadow_self_intersections(surface, view, options);
  for (const ShadowCurve& c : x->curves) {
    Curve line;
    line.closed = c.closed;
    for (const glm::dvec3& q : c.points) line.positions.push_back(glm::dvec4(q, 0.0));
    x->indexes.push_back(build_curve_index(line));
    x->lines.push_back(std::move(line));
  }
  return x;
}

namespace {
bool same_view(const View4& a, const View4& b) {
  return a.projection == b.projection && a.eye_distance == b.eye_distance &&
         std::memcmp(&a.rotation, &b.rotation, sizeof a.rotation) == 0;
}
}  // namespace

SheetCrossingsWorker::SheetCrossingsWorker() : thread_([this] { run(); }) {}

SheetCrossingsWorker::~SheetCrossingsWorker() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
    queue_.clear();
  }
  wake_.notify_all();
  thread_.join();
}

bool SheetCrossingsWorker::reuse(SheetCrossingsJob& job) {
  if (!last_ || last_surface_.lock() != job.surface || !same_view(last_view_, job.view)) return false;
  job.slot->fill(last_);
  return true;
}

void SheetCrossingsWorker::submit(std::vector<SheetCrossingsJob> jobs) {
  {
    std::lock_guard lock(mutex_);
    queue_.clear();
    for (SheetCrossingsJob& j : jobs)
      if (j.slot && j.surface && !reuse(j)) queue_.push_back(std::move(j));
  }
  wake_.notify_all();
}

bool SheetCrossingsWorker::wait_idle(double timeout_s) {
  std::unique_lock lock(mutex_);
  return idle_.wait_for(lock, std::chrono::duration<double>(timeout_s), [this] { return queue_.empty() && !busy_; });
}

void SheetCrossingsWorker::run() {
#if defined(__linux__)
  // Behind the haptic and render threads for the CPU (a thread's own nice value on Linux).
  setpriority(PRIO_PROCESS, pid_t(syscall(SYS_gettid)), 10);
#endif
  std::unique_lock lock(mutex_);
  for (;;) {
    if (queue_.empty()) idle_.notify_all();
    wake_.wait(lock, [this] { return stop_ || !queue_.empty(); });
    if (stop_) return;
    SheetCrossingsJob job = std::move(queue_.front());
    queue_.erase(queue_.begin());
    if (job.slot->abandoned()) continue;
    busy_ = true;
    lock.unlock();
    std::shared_ptr<const SheetCrossings> x = make_sheet_crossings(*job.surface, job.view, 1);
    job.slot->fill(x);
    std::weak_ptr<const Surface> done_surface = job.surface;
    const View4 done_view = job.view;
    job = SheetCrossingsJob{};  // may free the surface: outside the lock, never on the haptic thread
    lock.lock();
    busy_ = false;
    last_surface_ = std::move(done_surface), last_view_ = done_view, last_ = std::move(x);
  }
}

}  // namespace sb::core
