// bench_edit: geometry that changes (printed; docs/BENCHMARKS.md, "Editing").
//   refit     BVH refit after moving every vertex of a 100k-triangle surface, beside its
//             full build
//   drag      a 100-vertex grab on a 1M-triangle surface: from the mode's grab_move to the
//             frame the haptic thread reads showing it (apply_grabs: the new version in a
//             recycled buffer, its tangents and refit near the moved vertices, the publish)
//   tick      the servo tick (simulated device -> sticky -> filter -> device) on the 1M
//             surface, run in real time at the servo rate for some seconds, while a second
//             thread, paced to the clock, turns the view every 16 ms and moves a grab of 100
//             vertices every 16 ms (as a mode's drag and the frame loop do); the bare tick (a
//             trivial mode) in real time in the same run; the 1M index build in the same run
//   publish   one frame's positions of a surface whose every vertex moved (a physics
//             step), for a 64x64 cloth and the 1M-triangle surface, from the call to the
//             frame published: as bare positions (the physics runner's path: the next
//             version in a recycled buffer, every tangent again, the flat full refit) and
//             as a whole new Surface handed to move_parts, tangents left out (a copy of
//             the surface per frame on the caller's side; the scene then takes its
//             positions the same way); wall and CPU time of the publishing thread
// Usage: bench_edit [refit|drag|tick|build|publish ...] (no argument: all, in that order)
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <thread>

#include <shadowbench/scene_edit.h>

#include "core/shadow_frame.h"
#include "core/shadow_index.h"
#include "core/thread_role.h"
#include "haptics/servo_loop.h"
#include "scene_edit_service.h"
#include "scene_model.h"
#include "real_time_servo.h"
#include "sticky_harness.h"

namespace {

using namespace sb;
using namespace sb::bench;
using Clock = std::chrono::steady_clock;

double ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

// This thread's CPU time [ms]: on a loaded machine the wall time also counts the waits for
// a core (and the frames' background worker shares the two cores with the publisher).
double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

void refit_100k() {
  auto s = build("flat_torus", {{"resolution_u", "250"}, {"resolution_v", "200"}});
  std::vector<double> build_ms, refit_ms, partial_ms;
  core::Surface moved = *s;
  core::RefitScratch scratch;
  uint32_t some[100];
  for (int rep = 0; rep < 11; ++rep) {
    const auto t0 = Clock::now();
    core::SurfaceIndex idx = core::build_surface_index(*s);
    const auto t1 = Clock::now();
    build_ms.push_back(ms(t0, t1));
    for (size_t i = 0; i < moved.positions.size(); ++i)
      moved.positions[i] = s->positions[i] + glm::dvec4(1e-3 * std::sin(double(i + rep)), 1e-3, -1e-3, 2e-3);
    // In place, as an edit's recycled buffer is refitted (no copy: the frames in flight
    // keep their own versions).
    const auto t2 = Clock::now();
    if (!core::refit_surface_index(idx, moved)) std::printf("refit refused\n");
    const auto t3 = Clock::now();
    refit_ms.push_back(ms(t2, t3));
    // A drag's refit: 100 vertices, their leaves and the paths above them.
    const auto links = core::bvh_links(idx.bvh);
    const auto vt = core::vertex_triangle_lists(moved);
    for (uint32_t i = 0; i < 100; ++i) some[i] = 5000 + 7 * i, moved.positions[some[i]].w += 1e-3;
    const auto t4 = Clock::now();
    core::refit_surface_index_partial(idx, moved, *links, *vt, some, 100, scratch);
    const auto t5 = Clock::now();
    partial_ms.push_back(ms(t4, t5));
  }
  std::printf("refit, %zu triangles, every vertex moved: refit %.2f ms (median of 11, in place), full build %.2f ms; "
              "100 vertices moved: partial refit %.3f ms\n",
              s->triangles.size(), median(refit_ms), median(build_ms), median(partial_ms));
}

// The scene, its frames and the editing service, as the app has them (no window).
struct EditRig {
  core::ShadowFrameExchange frames{true};
  app::SceneModel scene{frames};
  std::unique_ptr<app::SceneEditService> edit;
  uint64_t id = 0;
  explicit EditRig(std::shared_ptr<const core::Surface> s) {
    core::this_thread_role() = core::ThreadRole::Main;
    edit = std::make_unique<app::SceneEditService>(scene);
    id = scene.add_part(std::move(s), nullptr);
    scene.clear_history();
  }
};

void drag_1m(const std::shared_ptr<const core::Surface>& s) {
  EditRig rig(s);
  uint32_t idx[100];
  for (uint32_t i = 0; i < 100; ++i) idx[i] = 1000 + i;
  uint32_t handle = 0;
  if (rig.edit->grab_begin(rig.id, idx, 100, &handle) != SB_OK) return;
  rig.edit->apply_grabs();  // checked: the grab is live
  std::vector<double> latency, apply;
  double p[400];
  for (int rep = 0; rep < 15; ++rep) {
    for (uint32_t i = 0; i < 100; ++i)
      for (int k = 0; k < 4; ++k) p[4 * i + k] = s->positions[idx[i]][k] + 1e-3 * (rep + 1);
    const auto t0 = Clock::now();
    rig.edit->grab_move(handle, p, 100);
    const auto t1 = Clock::now();
    rig.edit->apply_grabs();
    // What the haptic thread's next acquire returns: the frame with the moved vertices.
    const core::ShadowFrame* f = rig.frames.latest();
    const auto t2 = Clock::now();
    uint64_t applied = 0;
    rig.edit->grab_status(handle, &applied);
    if (f->items()[0].geometry_version != applied) std::printf("the frame does not show the move\n");
    latency.push_back(ms(t0, t2));
    apply.push_back(ms(t1, t2));
  }
  rig.edit->grab_end(handle, 0);
  rig.edit->apply_grabs();
  const core::SurfaceVersions::Counts c = rig.scene.surface_version_counts(rig.id);
  std::printf("drag, %zu triangles, 100 vertices: grab_move to the haptic frame showing it %.3f ms (median of 15, "
              "max %.2f ms; apply_grabs %.3f ms: the version in a recycled buffer, tangents and refit near the moved "
              "vertices, the publish); %zu versions, %zu in recycled buffers, %zu copied whole (new buffers), "
              "%zu buffers\n",
              s->triangles.size(), median(latency), *std::max_element(latency.begin(), latency.end()), median(apply),
              c.versions, c.recycled, c.full_copies, c.buffers);
}

// The mode call alone, as the servo loop makes it (the whole tick's other parts left out):
// each call's wall time into a preallocated ring, split by whether the call saw a new frame
// (a new view or geometry version: every projection the mode keeps starts again).
class TimedMode final : public WrappedMode {
 public:
  explicit TimedMode(sb::IMode* inner) : WrappedMode(inner), ns_(1u << 16), fresh_(1u << 16) {}
  int32_t tick(const SbTickInput* in, SbTickOutput* out) noexcept override {
    const bool fresh = in->view && in->view->generation != last_generation_;
    if (in->view) last_generation_ = in->view->generation;
    const auto t0 = Clock::now();
    const int32_t rc = inner_->tick(in, out);
    const auto t1 = Clock::now();
    const size_t i = n_++ & (ns_.size() - 1);
    ns_[i] = uint32_t(std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count());
    fresh_[i] = fresh;
    return rc;
  }
  // Median and p99.9 [us] of every call kept, and of the calls that saw a new frame.
  void summary(double* med, double* p999, double* fresh_med, double* fresh_p999, size_t* fresh_n) const {
    std::vector<double> all, fr;
    for (size_t i = 0; i < std::min(n_, ns_.size()); ++i) {
      all.push_back(ns_[i] * 1e-3);
      if (fresh_[i]) fr.push_back(ns_[i] * 1e-3);
    }
    auto q = [](std::vector<double> v, double f) {
      if (v.empty()) return 0.0;
      std::sort(v.begin(), v.end());
      return v[std::min(v.size() - 1, size_t(std::ceil(f * double(v.size()))) - 1)];
    };
    *med = q(all, 0.5), *p999 = q(all, 0.999), *fresh_med = q(fr, 0.5), *fresh_p999 = q(fr, 0.999);
    *fresh_n = fr.size();
  }

 private:
  std::vector<uint32_t> ns_;
  std::vector<uint8_t> fresh_;
  size_t n_ = 0;
  uint64_t last_generation_ = ~uint64_t(0);
};

void tick_1m(const std::shared_ptr<const core::Surface>& s) {
  core::View4 view;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> a(-3.1, 3.1);
  view.rotation = core::so4_from_angles({a(rng), a(rng), a(rng), a(rng), a(rng), a(rng)});
  const auto path = surface_walk(*s, view, 20000, 4, 9);
  std::unique_ptr<loader::DeviceInstance> dev_keep;
  sb::IDevice* dev = make_device(&dev_keep);
  if (!dev) return;
  std::string error;
  auto sticky = harness().host.create_mode("sticky", &error);
  sticky->get()->activate();
  ScriptedProbe scripted(sticky->get(), &path);
  TimedMode mode(&scripted);
  // The scene lives on the side thread, which is its main thread (it publishes).
  std::unique_ptr<EditRig> rig;
  std::thread([&] {
    rig = std::make_unique<EditRig>(s);
    rig->scene.set_view(view);
  }).join();
  rig->frames.wait_for_background(60);
  const double seconds = 10;
  uint64_t g = 0, drags = 0, calls = 0;
  uint32_t idx[100], handle = 0;
  std::vector<double> p(400);
  // 100 vertices far from the probe's walk (the drag of another region), grabbed once and
  // moved every 16 ms through the grab channel, applied as the frame loop applies it.
  for (uint32_t i = 0; i < 100; ++i) idx[i] = uint32_t(s->positions.size() - 1 - i);
  const auto turn_and_drag = [&] {
    ++g;
    core::View4 turned = view;
    turned.rotation = core::plane_rotation(core::Plane::XW, 1e-7 * double(g)) * view.rotation;
    rig->scene.set_view(turned);
    if (!handle && rig->edit->grab_begin(rig->id, idx, 100, &handle) != SB_OK) return;
    for (uint32_t i = 0; i < 100; ++i)
      for (int k = 0; k < 4; ++k) p[4 * i + k] = s->positions[idx[i]][k] + 1e-4 * double(g % 7);
    rig->edit->grab_move(handle, p.data(), 100);
    drags += rig->edit->apply_grabs();
  };
  BareMode bare_mode;
  std::string scheduling;
  const haptics::TickStats bare = run_real_time(rig->frames, &bare_mode, dev, seconds, {}, nullptr, nullptr);
  // The service's main thread is the one that makes it: the side thread that turns and drags.
  rig->edit.reset();
  const haptics::TickStats busy = run_real_time(rig->frames, &mode, dev, seconds, [&](haptics::ServoLoop&) {
    if (!rig->edit) {
      core::this_thread_role() = core::ThreadRole::Main;
      rig->edit = std::make_unique<app::SceneEditService>(rig->scene);
    }
    turn_and_drag();
  }, &calls, &scheduling);
  const SbModeStats st = stats_of(sticky->get());
  sticky->get()->deactivate();
  dev->close();
  const core::SurfaceVersions::Counts vc = rig->scene.surface_version_counts(rig->id);
  double mode_med = 0, mode_p999 = 0, fresh_med = 0, fresh_p999 = 0;
  size_t fresh_n = 0;
  mode.summary(&mode_med, &mode_p999, &fresh_med, &fresh_p999, &fresh_n);
  std::printf("tick, %zu triangles, real time (%.0f s, %s): %llu ticks while the view turned %llu times and 100 "
              "grabbed vertices moved %llu times (every 16 ms by the clock): sticky median %.3f us, p99.9 %.3f us, "
              "max %.1f us; bare tick (same run, real time) median %.3f us, p99.9 %.3f us; p99.9 ratio %.2f; contact "
              "%llu ticks; the mode call alone median %.3f us, p99.9 %.3f us (the %zu calls on a new frame: median "
              "%.3f us, p99.9 %.3f us); crossing events %llu; %zu versions of the surface, %zu copied whole\n",
              s->triangles.size(), seconds, scheduling.c_str(), (unsigned long long)busy.ticks,
              (unsigned long long)calls, (unsigned long long)drags, busy.median_us, busy.p999_us, busy.max_us,
              bare.median_us, bare.p999_us, bare.p999_us > 0 ? busy.p999_us / bare.p999_us : 0.0,
              (unsigned long long)st.contact_ticks, mode_med, mode_p999, fresh_n, fresh_med, fresh_p999,
              (unsigned long long)st.crossing_events, vc.versions, vc.full_copies);
  // Destroyed on a thread whose role lets it (the frames' worker joins here).
  std::thread([&] { rig.reset(); }).join();
}

// The first build of this run's last surface, then five more: each takes the arrays of the
// one freed before it (their pages are mapped: a fresh page costs a fault, ~7 us here under
// load), as a rebuild after a topology change does once the old index has gone.
void build_1m(const std::shared_ptr<const core::Surface>& s) {
  std::vector<double> total, bvh, adj;
  double first = 0;
  const size_t kept_before = core::recycled_index_bytes();
  for (int rep = 0; rep < 6; ++rep) {
    core::SurfaceIndex idx = core::build_surface_index(*s);
    if (rep == 0) {
      first = idx.build_ms_total;
      continue;
    }
    total.push_back(idx.build_ms_total), bvh.push_back(idx.build_ms_bvh), adj.push_back(idx.build_ms_adjacency);
  }
  std::printf("index build, %zu triangles: first %.1f ms (%.0f MB of freed indexes kept before it), then %.1f ms "
              "(median of 5 rebuilds, each in the memory of the one before; BVH %.1f ms, adjacency %.1f ms on a "
              "second thread)\n",
              s->triangles.size(), first, double(kept_before) / (1 << 20), median(total), median(bvh), median(adj));
}

void publish_every_vertex(const std::shared_ptr<const core::Surface>& s, int reps) {
  EditRig rig(s);
  std::vector<glm::dvec4> x(s->positions.size()), copy;
  auto step = [&](int k) {
    for (size_t i = 0; i < x.size(); ++i)
      x[i] = s->positions[i] + 1e-4 * double(k) * glm::dvec4(std::sin(double(i)), 1, std::cos(double(i)), 0.5);
  };
  std::vector<double> bare_ms, whole_ms, bare_cpu, whole_cpu;
  for (int rep = 0; rep < reps; ++rep) {
    step(2 * rep + 1);
    const double c0 = thread_cpu_ms();
    const auto t0 = Clock::now();
    copy.assign(x.begin(), x.end());  // the runner copies the world's positions under its lock
    rig.scene.move_parts({{rig.id, nullptr, nullptr, copy.data(), copy.size()}});
    const auto t1 = Clock::now();
    bare_cpu.push_back(thread_cpu_ms() - c0);
    bare_ms.push_back(ms(t0, t1));
    step(2 * rep + 2);
    const double c2 = thread_cpu_ms();
    const auto t2 = Clock::now();
    auto whole = std::make_shared<core::Surface>(*rig.scene.items()[0].surfaces[0]);
    whole->positions = x;
    whole->tangent_u.clear(), whole->tangent_v.clear();
    rig.scene.move_parts({{rig.id, whole, nullptr}});
    const auto t3 = Clock::now();
    whole_cpu.push_back(thread_cpu_ms() - c2);
    whole_ms.push_back(ms(t2, t3));
  }
  const core::SurfaceVersions::Counts c = rig.scene.surface_version_counts(rig.id);
  std::printf("publish, %zu triangles (%zu vertices), every vertex moved: bare positions %.3f ms (CPU %.3f ms), a "
              "whole new Surface %.3f ms (CPU %.3f ms) (medians of %d; %zu versions, %zu in recycled buffers, %zu "
              "copied whole, %zu buffers)\n",
              s->triangles.size(), s->positions.size(), median(bare_ms), median(bare_cpu), median(whole_ms),
              median(whole_cpu), reps, c.versions, c.recycled, c.full_copies, c.buffers);
  rig.frames.wait_for_background(60);
}

}  // namespace

// Arguments name the parts to run (refit, drag, tick, build, publish); none: all of them.
int main(int argc, char** argv) {
  auto wanted = [&](const char* name) {
    if (argc < 2) return true;
    for (int i = 1; i < argc; ++i)
      if (std::strcmp(argv[i], name) == 0) return true;
    return false;
  };
  if (wanted("refit")) refit_100k();
  std::shared_ptr<const core::Surface> million;
  if (wanted("drag") || wanted("tick") || wanted("build") || wanted("publish"))
    million = build("flat_torus", {{"resolution_u", "500"}, {"resolution_v", "1000"}});
  if (wanted("drag")) drag_1m(million);
  if (wanted("tick")) tick_1m(million);
  if (wanted("build")) build_1m(million);
  if (wanted("publish")) {
    publish_every_vertex(build("cloth", {{"resolution_u", "64"}, {"resolution_v", "64"}}), 200);
    publish_every_vertex(million, 15);
  }
  return 0;
}
