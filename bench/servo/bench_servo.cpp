// bench_servo: the servo loop's cost per tick with the simulated device and a trivial
// in-process viscous mode, run in lockstep (no sleeping: pure overhead).
//   BM_ServoTick      Time = run_ticks(N) wall time; items_per_second = ticks/s (1e9/that = ns per tick)
//   counters          median_ns / p99_ns / p999_ns / max_ns of the whole tick as the
//                     haptic thread measures it (read_state -> mode -> filter -> write_force)
//   BM_ServoRealTimeStalls/RT  5 s of real-time servo loop while every core is kept busy
//                     (as llvmpipe rendering does under Xvfb); RT 1 asks for real-time
//                     scheduling, RT 0 does not. Counters: ticks, stalls, stall_pct; the
//                     label says what scheduling the servo thread got.
#include <dlfcn.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include <benchmark/benchmark.h>

#include <shadowbench/shadowbench.h>

#include "core/shadow_frame.h"
#include "haptics/servo_loop.h"

namespace {

class NullHost final : public sb::IHost {
 public:
  void log(int32_t, const char* m) noexcept override { std::fprintf(stderr, "simulated: %s\n", m); }
  const char* assets_dir() noexcept override { return "/nonexistent"; }
  void* query_service(const char*) noexcept override { return nullptr; }
};

// F = -b v in shadow space: the cheapest mode that still reads the probe.
class ViscousMode final : public sb::IMode {
 public:
  void destroy() noexcept override {}
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return nullptr; }
  int32_t activate() noexcept override { return SB_OK; }
  void deactivate() noexcept override {}
  int32_t tick(const SbTickInput* in, SbTickOutput* out) noexcept override {
    for (int i = 0; i < 3; ++i) out->force_n[i] = -0.02 * in->probe.velocity[i];
    return SB_OK;
  }
  int32_t frame(const SbFrameInput*) noexcept override { return SB_OK; }
};

sb::IDevice* make_device(sb::IHost* host) {
  void* h = dlopen(SB_BENCH_SIMULATED_SO, RTLD_NOW | RTLD_LOCAL);
  if (!h) return nullptr;
  auto* d = static_cast<const SbPluginDescriptor*>(dlsym(h, SB_ENTRY_SYMBOL_NAME));
  if (!d || d->magic != SB_PLUGIN_MAGIC) return nullptr;
  auto* dev = static_cast<sb::IDevice*>(d->create(host));
  if (!dev) return nullptr;
  // A long run: keep the record small (it only fills once) and follow a circle.
  sb::IParameters* p = dev->parameters();
  SbParamInfo info{};
  for (uint32_t i = 0; i < p->count(); ++i) {
    info.struct_size = sizeof info;
    p->info(i, &info);
    if (std::strcmp(info.id, "record_capacity") == 0) p->set(i, 1000);
    if (std::strcmp(info.id, "figure") == 0) p->set(i, 0);
  }
  if (dev->open() != SB_OK) return nullptr;
  return dev;
}

void BM_ServoTick(benchmark::State& state) {
  NullHost host;
  sb::IDevice* dev = make_device(&host);
  if (!dev) {
    state.SkipWithError("cannot load " SB_BENCH_SIMULATED_SO);
    return;
  }
  sb::core::ShadowFrameExchange frames;
  sb::haptics::ServoConfig cfg;
  cfg.tick_budget_us = 1e9;
  ViscousMode mode;
  double median = 0, p99 = 0, p999 = 0, max = 0;
  uint64_t ticks = 0;
  {
    sb::haptics::ServoLoop loop(frames, cfg);
    loop.set_device(dev);
    loop.set_mode(&mode);
    loop.start(sb::haptics::RunKind::Lockstep);
    const uint64_t n = uint64_t(state.range(0));
    loop.run_ticks(1000);  // warm up
    for (auto _ : state) loop.run_ticks(n);
    state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(n));
    const sb::haptics::TickStats s = loop.stats();
    median = s.median_us * 1000;
    p99 = s.p99_us * 1000;
    p999 = s.p999_us * 1000;
    max = s.max_us * 1000;
    ticks = s.ticks;
    loop.stop();
  }
  dev->close();
  dev->destroy();
  state.counters["median_ns"] = median;
  state.counters["p99_ns"] = p99;
  state.counters["p999_ns"] = p999;
  state.counters["max_ns"] = max;
  std::printf("servo tick (device -> mode -> filter -> device), %llu ticks: median %.0f ns, "
              "p99 %.0f ns, p99.9 %.0f ns, max %.0f ns\n",
              (unsigned long long)ticks, median, p99, p999, max);
}
// Real time: the main thread only waits while the servo thread ticks.
BENCHMARK(BM_ServoTick)->Arg(10000)->Unit(benchmark::kMicrosecond)->UseRealTime();

// Stalls of the real-time loop under full CPU load: what an interactive session with
// rendering costs the hand. Not a pass/fail test: the result depends on the machine and
// on whether SCHED_FIFO is permitted (the label says).
void BM_ServoRealTimeStalls(benchmark::State& state) {
  NullHost host;
  sb::IDevice* dev = make_device(&host);
  if (!dev) {
    state.SkipWithError("cannot load " SB_BENCH_SIMULATED_SO);
    return;
  }
  sb::core::ShadowFrameExchange frames;
  sb::haptics::ServoConfig cfg;
  cfg.realtime.enabled = state.range(0) != 0;
  ViscousMode mode;
  uint64_t ticks = 0, stalls = 0;
  std::string scheduling;
  for (auto _ : state) {
    std::atomic<bool> stop{false};
    std::vector<std::thread> load;
    for (unsigned i = 0; i < std::max(1u, std::thread::hardware_concurrency()); ++i)
      load.emplace_back([&] {
        volatile double x = 1;
        while (!stop.load(std::memory_order_relaxed)) x = x * 1.0000001 + 1e-9;
      });
    sb::haptics::ServoLoop loop(frames, cfg);
    loop.set_device(dev);
    loop.set_mode(&mode);
    loop.start(sb::haptics::RunKind::RealTime);
    std::this_thread::sleep_for(std::chrono::seconds(5));
    loop.stop();
    stop = true;
    for (auto& t : load) t.join();
    ticks = loop.tick_count();
    stalls = loop.safety_counters().stalls;
    scheduling = loop.servo_scheduling();
  }
  dev->close();
  dev->destroy();
  state.counters["ticks"] = double(ticks);
  state.counters["stalls"] = double(stalls);
  state.counters["stall_pct"] = ticks ? 100.0 * double(stalls) / double(ticks) : 0.0;
  state.SetLabel(scheduling);
  std::printf("real-time servo under load (%s): %llu ticks, %llu stalls (%.3f %%)\n", scheduling.c_str(),
              (unsigned long long)ticks, (unsigned long long)stalls, ticks ? 100.0 * double(stalls) / double(ticks) : 0.0);
}
BENCHMARK(BM_ServoRealTimeStalls)->ArgName("RT")->Arg(1)->Arg(0)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
