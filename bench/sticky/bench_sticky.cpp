// bench_sticky: the sticky mode's measured numbers (printed; see docs/MODES.md).
//   Table 4.1   local model faces (median, max) on a closed random walk over each model at
//               the thesis' size, 4x and 16x; continuity (sheet jumps) alongside
//   BM_Tick     servo tick (simulated device -> scripted probe -> sticky -> filter -> device)
//               median / p99.9 on the spun trefoil (~2800 triangles) and a 1M-triangle torus
//   BM_ModeTickCold, BM_OtherSheetSearchCold   the 1M mode tick and the check's search for
//               other sheets alone with cold caches (a pass over other memory before each)
//   BM_Build    shadow index build (BVH + adjacency) for 1M triangles
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <thread>
#include <ctime>

#include <benchmark/benchmark.h>

#include <shadowbench/mode_stats.h>
#include <shadowbench/shadowbench.h>

#include "core/shadow_frame.h"
#include "core/shadow_index.h"
#include "haptics/servo_loop.h"
#include "loader/instances.h"
#include "loader/plugin_registry.h"
#include "shadow_query_service.h"
#include "sticky_harness.h"

namespace {

using namespace sb;

using namespace sb::bench;


// [SECTION] Table 4.1

struct Model {
  const char* name;
  const char* id;
  int thesis_total, thesis_local;
  std::vector<std::pair<std::string, std::string>> params;  // at the thesis' size (x1)
};

std::vector<std::pair<std::string, std::string>> scaled(const Model& m, int per_axis) {
  auto p = m.params;
  for (auto& [k, v] : p)
    if (k.rfind("resolution", 0) == 0) v = std::to_string(std::stoi(v) * per_axis);
  return p;
}

void print_table_4_1() {
  const Model models[] = {
      {"4-torus", "flat_torus", 900, 220, {{"resolution_u", "15"}, {"resolution_v", "30"}}},
      {"spun trefoil", "spun_knot", 2800, 600, {{"resolution_u", "20"}, {"resolution_v", "70"}}},
      {"Roman surface", "roman_surface", 1600, 360, {{"resolution_u", "40"}, {"resolution_v", "20"}}},
      {"twist-spun trefoil", "spun_knot", 2800, 600, {{"twist", "2"}, {"resolution_u", "20"}, {"resolution_v", "70"}}},
  };
  std::printf("\nTable 4.1 reproduced: local model (faces examined per tick) vs overall model\n");
  std::printf("%-20s %6s %9s %9s | %9s %7s %7s %7s %7s\n", "model", "scale", "overall", "thesis", "local med", "max",
              "thesis", "ticks", "jumps");
  for (const Model& m : models) {
    for (int per_axis : {1, 2, 4}) {
      auto params = scaled(m, per_axis);
      std::shared_ptr<const core::Surface> s;
      {
        std::string error;
        auto obj = harness().host.create_object(m.id, &error);
        if (!obj) { std::printf("%s: %s\n", m.name, error.c_str()); break; }
        bool ok = true;
        for (const auto& [k, v] : params) ok &= loader::set_param_text(obj->get()->parameters(), k, v, &error);
        if (!ok) { std::printf("%s: %s\n", m.name, error.c_str()); break; }
        core::Geometry g;
        if (!loader::build_geometry(*obj, &g, &error)) { std::printf("%s: %s\n", m.name, error.c_str()); break; }
        s = std::make_shared<const core::Surface>(std::move(g.surfaces.at(0)));
      }
      core::View4 view;
      std::mt19937 rng(1);
      std::uniform_real_distribution<double> a(-3.1, 3.1);
      view.rotation = core::so4_from_angles({a(rng), a(rng), a(rng), a(rng), a(rng), a(rng)});
      std::vector<core::ShadowItemData> items(1);
      items[0].surface = s;
      core::ShadowFrame frame(1, view, std::move(items));
      const auto path = surface_walk(*s, view, 400 * size_t(per_axis), 4, 5);
      std::string error;
      auto mode = harness().host.create_mode("sticky", &error);
      mode->get()->activate();
      SbTickInput in{};
      in.struct_size = sizeof in;
      in.view = &frame.abi();
      in.probe.dt_s = 1e-3;
      in.probe.su_per_m = 10;
      for (size_t i = 0; i < path.size(); ++i) {
        in.probe.t_s = i * 1e-3;
        in.probe.position[0] = path[i].x, in.probe.position[1] = path[i].y, in.probe.position[2] = path[i].z;
        SbTickOutput out{};
        mode->get()->tick(&in, &out);
      }
      const SbModeStats st = stats_of(mode->get());
      mode->get()->deactivate();
      std::printf("%-20s %5dx %9zu %9d | %9u %7u %7d %7llu %7llu\n", m.name, per_axis * per_axis, s->triangles.size(),
                  m.thesis_total, st.local_model_faces_median, st.local_model_faces_max, m.thesis_local,
                  (unsigned long long)st.contact_ticks, (unsigned long long)st.sheet_jumps);
    }
  }
  std::printf("\n");
}

// [SECTION] Tick cost and build time

std::shared_ptr<const core::Surface> million_torus() {
  static std::shared_ptr<const core::Surface> s = build("flat_torus", {{"resolution_u", "500"}, {"resolution_v", "1000"}});
  return s;
}

void BM_Tick(benchmark::State& state) {
  std::shared_ptr<const core::Surface> s =
      state.range(0) == 0 ? build("spun_knot", {{"resolution_u", "20"}, {"resolution_v", "70"}}) : million_torus();
  core::View4 view;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> a(-3.1, 3.1);
  view.rotation = core::so4_from_angles({a(rng), a(rng), a(rng), a(rng), a(rng), a(rng)});
  const auto path = surface_walk(*s, view, state.range(0) == 0 ? 2000 : 20000, 4, 9);
  // arg 2: 1 = the frame's shadow self-intersection curves serve the other-sheet check
  // (computed with the frame up to 6000 triangles, beyond that by the exchange's
  // background worker: the run starts once they are in); 0 = no background worker, so a
  // large mesh's check searches the shadow (what a tick does until a new view's curves
  // are in); 2 = as 1, and while the ticks run a second thread publishes a new view every
  // 16 ms (turned by 1e-7 rad: the walk stays on the surface), as a user turning the view
  // does: each new frame's check searches until its curves are in, with the worker busy.
  const bool curves = state.range(2) != 0, turning = state.range(2) == 2;
  core::ShadowFrameExchange frames(curves);
  double curves_ms = 0;
  {
    std::vector<core::ShadowItemData> items(1);
    items[0].surface = s;
    items[0].surface_index = core::surface_index_for(s);
    const auto t0 = std::chrono::steady_clock::now();
    frames.publish(std::make_unique<const core::ShadowFrame>(1, view, std::move(items)));
    if (curves && !frames.wait_for_background(60)) {
      state.SkipWithError("the background curves took over 60 s");
      return;
    }
    curves_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }
  const bool have_curves = frames.latest()->sheet_crossings(0) != nullptr;
  uint64_t views_published = 0, views_with_curves = 0;
  std::unique_ptr<loader::DeviceInstance> dev_keep;
  sb::IDevice* dev = make_device(&dev_keep);
  if (!dev) {
    state.SkipWithError("no simulated device");
    return;
  }
  std::string error;
  auto sticky = harness().host.create_mode("sticky", &error);
  // SB_BENCH_STICKY="k=v,k=v" sets sticky parameters (e.g. check_every=100 to see what the
  // other-sheet check costs).
  if (const char* extra = std::getenv("SB_BENCH_STICKY")) {
    std::string text = extra;
    size_t at = 0;
    while (at < text.size()) {
      size_t comma = text.find(',', at);
      if (comma == std::string::npos) comma = text.size();
      const std::string kv = text.substr(at, comma - at);
      const size_t eq = kv.find('=');
      if (eq != std::string::npos && !loader::set_param_text(sticky->get()->parameters(), kv.substr(0, eq), kv.substr(eq + 1), &error))
        std::fprintf(stderr, "SB_BENCH_STICKY: %s\n", error.c_str());
      at = comma + 1;
    }
  }
  sticky->get()->activate();
  ScriptedProbe mode(sticky->get(), &path);
  haptics::ServoConfig cfg;
  cfg.tick_budget_us = 1e9;
  haptics::TickStats ts;
  {
    haptics::ServoLoop loop(frames, cfg);
    loop.set_device(dev);
    loop.set_mode(&mode);
    loop.start(haptics::RunKind::Lockstep);
    loop.run_ticks(1000);
    std::atomic<bool> stop{false};
    std::thread publisher;
    if (turning)
      publisher = std::thread([&] {  // from here on the exchange's only writer
        for (uint64_t g = 2; !stop.load(); ++g) {
          std::this_thread::sleep_for(std::chrono::milliseconds(16));
          core::View4 turned = view;
          turned.rotation = core::plane_rotation(core::Plane::XW, 1e-7 * double(g)) * view.rotation;
          std::vector<core::ShadowItemData> items(1);
          items[0].surface = s;
          frames.publish(std::make_unique<const core::ShadowFrame>(g, turned, std::move(items)));
          ++views_published;
          if (frames.latest()->sheet_crossings(0)) ++views_with_curves;  // filled at once: none
        }
      });
    for (auto _ : state) loop.run_ticks(uint64_t(state.range(1)));
    state.SetItemsProcessed(int64_t(state.iterations()) * state.range(1));
    stop = true;
    if (publisher.joinable()) publisher.join();
    ts = loop.stats();
    loop.stop();
  }
  const SbModeStats st = stats_of(sticky->get());
  sticky->get()->deactivate();
  dev->close();
  state.counters["median_us"] = ts.median_us;
  state.counters["p999_us"] = ts.p999_us;
  state.counters["max_us"] = ts.max_us;
  if (turning)
    std::printf("view turning: %llu new views published during the run, every 16 ms (first curves in: %.1f ms)\n",
                (unsigned long long)views_published, curves_ms);
  else if (have_curves)
    std::printf("other-sheet check from the shadow's curves (publish to curves in: %.1f ms)\n", curves_ms);
  else
    std::printf("other-sheet check by searching the shadow (no curves)\n");
  std::printf("tick (device -> sticky -> filter -> device), %zu triangles, %llu ticks: median %.3f us, p99 %.3f us, "
              "p99.9 %.3f us, max %.1f us; contact %llu ticks, local model median %u max %u, sheet jumps %llu, "
              "crossing events %llu\n",
              s->triangles.size(), (unsigned long long)ts.ticks, ts.median_us, ts.p99_us, ts.p999_us, ts.max_us,
              (unsigned long long)st.contact_ticks, st.local_model_faces_median, st.local_model_faces_max,
              (unsigned long long)st.sheet_jumps, (unsigned long long)st.crossing_events);
}
BENCHMARK(BM_Tick)->Args({0, 20000, 1})->Args({1, 20000, 1})->Args({1, 20000, 0})->Args({1, 20000, 2})->Unit(benchmark::kMicrosecond)->UseRealTime()->Iterations(5);

// The sticky mode ticked by hand (no servo loop, no device) on one surface in a seeded
// random view, its probe walking a closed path over the surface there and back.
struct ModeOnSurface {
  std::shared_ptr<const core::Surface> surface;
  core::View4 view;
  std::vector<glm::dvec3> path;
  std::unique_ptr<core::ShadowFrame> frame;
  std::unique_ptr<loader::ModeInstance> mode;
  SbTickInput in{};
  size_t i = 0;
  ModeOnSurface(const std::shared_ptr<const core::Surface>& s, size_t points, int64_t check_every) : surface(s) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> a(-3.1, 3.1);
    view.rotation = core::so4_from_angles({a(rng), a(rng), a(rng), a(rng), a(rng), a(rng)});
    path = surface_walk(*s, view, points, 4, 9);
    turn(0);
    std::string error;
    mode = harness().host.create_mode("sticky", &error);
    loader::set_param_text(mode->get()->parameters(), "check_every", std::to_string(check_every), &error);
    mode->get()->activate();
    in.struct_size = sizeof in;
    in.probe.dt_s = 1e-3;
    in.probe.su_per_m = 10;
  }
  // A new frame, the view turned by 1e-7 g rad (as a user turning it: the walk stays on the
  // surface), the surface the same item of the same topology (its id and versions).
  void turn(uint64_t g) {
    core::View4 turned = view;
    turned.rotation = core::plane_rotation(core::Plane::XW, 1e-7 * double(g)) * view.rotation;
    std::vector<core::ShadowItemData> items(1);
    items[0].surface = surface;
    items[0].id = 1, items[0].geometry_version = 1, items[0].topology_version = 1;
    frame = std::make_unique<core::ShadowFrame>(1 + g, turned, std::move(items));
    in.view = &frame->abi();
  }
  // The probe at the walk's next point (there and back: continuous), one tick later.
  void next_probe() {
    const size_t n = path.size();
    const size_t k = i % (2 * n - 2);
    const glm::dvec3& p = path[k < n ? k : 2 * n - 2 - k];
    in.probe.t_s = double(i++) * 1e-3;
    in.probe.position[0] = p.x, in.probe.position[1] = p.y, in.probe.position[2] = p.z;
  }
};

// The sticky mode's tick alone (no servo loop, no device), on the spun trefoil (arg 0) or
// the 1M torus (arg 1); arg 2 = check_every (100: the other-sheet check nearly off).
void BM_ModeTick(benchmark::State& state) {
  ModeOnSurface rig(state.range(0) == 0 ? build("spun_knot", {{"resolution_u", "20"}, {"resolution_v", "70"}})
                                        : million_torus(),
                    state.range(0) == 0 ? 2000 : 20000, state.range(1));
  sb::IMode* mode = rig.mode->get();
  for (auto _ : state) {
    rig.next_probe();
    SbTickOutput out{};
    mode->tick(&rig.in, &out);
    benchmark::DoNotOptimize(out.force_n[0]);
  }
  const SbModeStats st = stats_of(mode);
  state.counters["crossings"] = double(st.crossing_events);
  state.counters["jumps"] = double(st.sheet_jumps);
  mode->deactivate();
}
BENCHMARK(BM_ModeTick)->Args({0, 4})->Args({0, 100})->Args({1, 4})->Args({1, 100})->Iterations(200000)->Unit(benchmark::kNanosecond);

// The same mode tick on the 1M torus with cold caches, as in real time after the servo
// thread's sleep: before each tick a pass over arg 1 MB of other memory (2: the core's L2
// and more; 8: much of the shared L3 too), timed tick by tick; arg 0 = check_every; arg 2
// (when given) = a new view every that many ticks, as bench_edit's turn every 16 ms.
// Counters: the ticks' median, p99 and p99.9 [us] (the flush and the new frames left out),
// and the median and p99 of the ticks on a new frame.
void BM_ModeTickCold(benchmark::State& state) {
  ModeOnSurface rig(million_torus(), 20000, state.range(0));
  const int64_t turn_every = state.range(2);
  uint64_t turns = 0;
  sb::IMode* mode = rig.mode->get();
  std::vector<char> other(size_t(state.range(1)) << 20);
  std::vector<double> us, fresh_us;  // fresh: the ticks on a new frame
  us.reserve(size_t(state.max_iterations));
  fresh_us.reserve(size_t(state.max_iterations));
  for (auto _ : state) {
    state.PauseTiming();
    const bool fresh = turn_every > 0 && rig.i > 0 && rig.i % size_t(turn_every) == 0;
    if (fresh) rig.turn(++turns);
    for (size_t b = 0; b < other.size(); b += 64) other[b] = char(other[b] + 1);
    rig.next_probe();
    SbTickOutput out{};
    state.ResumeTiming();
    const auto t0 = std::chrono::steady_clock::now();
    mode->tick(&rig.in, &out);
    us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    if (fresh) fresh_us.push_back(us.back());
    benchmark::DoNotOptimize(out.force_n[0]);
  }
  auto q = [](std::vector<double>& v, double f) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[std::min(v.size() - 1, size_t(f * double(v.size())))];
  };
  state.counters["median_us"] = q(us, 0.5);
  state.counters["p99_us"] = q(us, 0.99);
  state.counters["p999_us"] = q(us, 0.999);
  if (turn_every > 0) state.counters["fresh_median_us"] = q(fresh_us, 0.5), state.counters["fresh_p99_us"] = q(fresh_us, 0.99);
  const SbModeStats st = stats_of(mode);
  state.counters["crossings"] = double(st.crossing_events);
  mode->deactivate();
  benchmark::DoNotOptimize(other.data());
}
BENCHMARK(BM_ModeTickCold)->Args({4, 2, 0})->Args({4, 8, 0})->Args({100, 8, 0})->Args({4, 2, 16})->Iterations(8000)->Unit(benchmark::kMicrosecond);

// The sticky check's search for other sheets alone (points_within_outside_depth through the
// service: within 0.02 su of the contact, w outside its +- 0.02, at most 16), on the 1M
// torus along the walk's contacts, with cold caches as above (arg MB of other memory
// before each query). Counters: the queries' median, p99 and p99.9 [us], hits a query.
void BM_OtherSheetSearchCold(benchmark::State& state) {
  std::shared_ptr<const core::Surface> s = million_torus();
  core::View4 view;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> a(-3.1, 3.1);
  view.rotation = core::so4_from_angles({a(rng), a(rng), a(rng), a(rng), a(rng), a(rng)});
  const auto path = surface_walk(*s, view, 20000, 4, 9);
  std::vector<core::ShadowItemData> items(1);
  items[0].surface = s;
  core::ShadowFrame frame(1, view, std::move(items));
  sb::IShadowQuery2& q2 = harness().query;
  std::vector<SbClosestPoint> contacts;
  for (size_t k = 0; k < path.size(); k += 4) {
    SbClosestPoint c{};
    c.struct_size = sizeof c;
    if (q2.closest_point(&frame.abi(), &path[k].x, 0.05, &c) == SB_OK) contacts.push_back(c);
  }
  std::vector<char> other(size_t(state.range(0)) << 20);
  std::vector<double> us;
  us.reserve(size_t(state.max_iterations));
  uint64_t hits = 0;
  size_t i = 0;
  for (auto _ : state) {
    state.PauseTiming();
    for (size_t b = 0; b < other.size(); b += 64) other[b] = char(other[b] + 1);
    const SbClosestPoint& c = contacts[i++ % contacts.size()];
    SbClosestPoint near[16];
    uint32_t count = 0;
    state.ResumeTiming();
    const auto t0 = std::chrono::steady_clock::now();
    q2.points_within_outside_depth(&frame.abi(), c.position, 0.02, c.w - 0.02, c.w + 0.02, near, 16, &count);
    us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    hits += count;
  }
  std::sort(us.begin(), us.end());
  auto q = [&](double f) { return us.empty() ? 0.0 : us[std::min(us.size() - 1, size_t(f * double(us.size())))]; };
  state.counters["median_us"] = q(0.5);
  state.counters["p99_us"] = q(0.99);
  state.counters["p999_us"] = q(0.999);
  state.counters["hits"] = double(hits) / double(std::max<size_t>(i, 1));
  benchmark::DoNotOptimize(other.data());
}
BENCHMARK(BM_OtherSheetSearchCold)->Arg(0)->Arg(2)->Arg(8)->Iterations(4000)->Unit(benchmark::kMicrosecond);

// The other-sheet check's query alone: surface_within(intersection_gap = 0.02) at points of
// the surface under a random view (the contact points of the tick runs), per query.
void BM_Within(benchmark::State& state) {
  std::shared_ptr<const core::Surface> s =
      state.range(0) == 0 ? build("spun_knot", {{"resolution_u", "20"}, {"resolution_v", "70"}}) : million_torus();
  const core::SurfaceIndex idx = core::build_surface_index(*s);
  core::View4 view;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> a(-3.1, 3.1);
  view.rotation = core::so4_from_angles({a(rng), a(rng), a(rng), a(rng), a(rng), a(rng)});
  const core::QueryView qv = core::make_query_view(view);
  std::vector<glm::dvec3> pts;
  for (size_t i = 0; i < 4096; ++i) {
    const auto& tri = s->triangles[(i * 2654435761u) % s->triangles.size()];
    pts.push_back(core::project(view, (s->positions[tri[0]] + s->positions[tri[1]] + s->positions[tri[2]]) / 3.0).position);
  }
  uint64_t hits = 0;
  size_t k = 0;
  for (auto _ : state) {
    const glm::dvec3& p = pts[k++ & 4095];
    hits += core::surface_within(*s, idx, qv, &p.x, 0.02, nullptr, nullptr);
  }
  state.counters["hits_per_query"] = double(hits) / double(state.iterations());
  state.counters["total_nodes"] = double(idx.bvh.nodes.size());
  state.counters["depth"] = double(idx.bvh.depth);

}
BENCHMARK(BM_Within)->Arg(0)->Arg(1)->Unit(benchmark::kNanosecond);

void BM_Build(benchmark::State& state) {
  std::shared_ptr<const core::Surface> s = million_torus();
  double bvh = 0, adj = 0, cpu = 0, total = 0;
  int n = 0;
  auto thread_ms = [] {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
  };
  for (auto _ : state) {
    const double c0 = thread_ms();
    core::SurfaceIndex idx = core::build_surface_index(*s);
    cpu += thread_ms() - c0;
    bvh += idx.build_ms_bvh, adj += idx.build_ms_adjacency, total += idx.build_ms_total, ++n;
    benchmark::DoNotOptimize(idx.bvh.nodes.data());
  }
  state.counters["bvh_ms"] = bvh / n;
  state.counters["adjacency_ms"] = adj / n;
  state.counters["total_ms"] = total / n;
  // Wall time includes preemption on a shared machine; the thread's CPU time does not.
  std::printf("index build, %zu triangles: BVH %.1f ms, adjacency %.1f ms (on a second thread), total %.1f ms wall; "
              "the building thread's CPU %.1f ms (mean of %d)\n",
              s->triangles.size(), bvh / n, adj / n, total / n, cpu / n, n);
}
BENCHMARK(BM_Build)->Unit(benchmark::kMillisecond)->Iterations(5);

}  // namespace

int main(int argc, char** argv) {
  // SB_BENCH_STICKY_NO_TABLE=1: the benchmarks alone (a profile of one of them without
  // the table's walks in it).
  const char* no_table = std::getenv("SB_BENCH_STICKY_NO_TABLE");
  if (!no_table || std::strcmp(no_table, "1") != 0) print_table_4_1();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
