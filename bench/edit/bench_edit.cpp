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
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <thread>

#include <shadowbench/scene_edit.h>

#include "core/shadow_frame.h"
#include "core/shadow_index.h"
#include "core/thread_role.h"
#include "haptics/servo_loop.h"
#include "scene_edit_service.h"
#include "scene_model.h"
#include "sticky_harness.h"

namespace {

using namespace sb;
using namespace sb::bench;
using Clock = std::chrono::steady_clock;

double ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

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

// A mode that asks for nothing: the bare servo path (device -> mode -> filter -> device).
class Bare final : public sb::IMode {
 public:
  void destroy() noexcept override {}
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return nullptr; }
  int32_t activate() noexcept override { return SB_OK; }
  void deactivate() noexcept override {}
  int32_t tick(const SbTickInput* in, SbTickOutput* out) noexcept override {
    for (int i = 0; i < 3; ++i) out->force_n[i] = -0.1 * in->probe.velocity[i];
    return SB_OK;
  }
  int32_t frame(const SbFrameInput*) noexcept override { return SB_OK; }
};

// The servo loop in real time (its own thread at the servo rate) for `seconds`, while
// during() runs on a second thread every 16 ms by the clock (sleep_until a deadline, so a
// slow call does not stretch the cadence; a late one runs at once). The stats cover every
// tick, the first second's (before during() starts) too; *calls says how often during() ran.
haptics::TickStats run_real_time(core::ShadowFrameExchange& frames, sb::IMode* mode, sb::IDevice* dev, double seconds,
                                 const std::function<void()>& during, uint64_t* calls, std::string* scheduling) {
  haptics::ServoConfig cfg;
  cfg.tick_budget_us = 1e9;
  haptics::ServoLoop loop(frames, cfg);
  loop.set_device(dev);
  loop.set_mode(mode);
  loop.start(haptics::RunKind::RealTime);
  std::this_thread::sleep_for(std::chrono::seconds(1));
  std::atomic<bool> stop{false};
  uint64_t n = 0;
  std::thread side;
  if (during) side = std::thread([&] {
      auto next = Clock::now();
      while (!stop.load()) {
        next += std::chrono::milliseconds(16);
        std::this_thread::sleep_until(next);
        if (Clock::now() > next + std::chrono::milliseconds(16)) next = Clock::now();  // fell behind: no burst
        during();
        ++n;
      }
    });
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  stop = true;
  if (side.joinable()) side.join();
  haptics::TickStats ts = loop.stats();
  if (scheduling) *scheduling = loop.servo_scheduling();
  loop.stop();
  if (calls) *calls = n;
  return ts;
}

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
  ScriptedProbe mode(sticky->get(), &path);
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
  Bare bare_mode;
  std::string scheduling;
  const haptics::TickStats bare = run_real_time(rig->frames, &bare_mode, dev, seconds, {}, nullptr, nullptr);
  // The service's main thread is the one that makes it: the side thread that turns and drags.
  rig->edit.reset();
  const haptics::TickStats busy = run_real_time(rig->frames, &mode, dev, seconds, [&] {
    if (!rig->edit) {
      core::this_thread_role() = core::ThreadRole::Main;
      rig->edit = std::make_unique<app::SceneEditService>(rig->scene);
    }
    turn_and_drag();
  }, &calls, &scheduling);
  const SbModeStats st = stats_of(sticky->get());
  sticky->get()->deactivate();
  dev->close();
  std::printf("tick, %zu triangles, real time (%.0f s, %s): %llu ticks while the view turned %llu times and 100 "
              "grabbed vertices moved %llu times (every 16 ms by the clock): sticky median %.3f us, p99.9 %.3f us, "
              "max %.1f us; bare tick (same run, real time) median %.3f us, p99.9 %.3f us; p99.9 ratio %.2f; contact "
              "%llu ticks\n",
              s->triangles.size(), seconds, scheduling.c_str(), (unsigned long long)busy.ticks,
              (unsigned long long)calls, (unsigned long long)drags, busy.median_us, busy.p999_us, busy.max_us,
              bare.median_us, bare.p999_us, bare.p999_us > 0 ? busy.p999_us / bare.p999_us : 0.0,
              (unsigned long long)st.contact_ticks);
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

}  // namespace

// Arguments name the parts to run (refit, drag, tick, build); none: all of them.
int main(int argc, char** argv) {
  const auto wants = [&](const char* part) {
    if (argc < 2) return true;
    for (int i = 1; i < argc; ++i)
      if (std::strcmp(argv[i], part) == 0) return true;
    return false;
  };
  if (wants("refit")) refit_100k();
  if (!wants("drag") && !wants("tick") && !wants("build")) return 0;
  const auto million = build("flat_torus", {{"resolution_u", "500"}, {"resolution_v", "1000"}});
  if (wants("drag")) drag_1m(million);
  if (wants("tick")) tick_1m(million);
  if (wants("build")) build_1m(million);
  return 0;
}
