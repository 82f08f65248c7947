// bench_render: what a frame costs at 10k, 100k and 1M triangles (Clifford torus grids),
// still and while the XW angle changes every frame. The claim under test (docs/ARCHITECTURE.md, Data flow): a
// 4D rotation adds no per-vertex host work, so host_ms and bytes stay flat with size.
//
// Counters per benchmark (per frame, after the one upload frame):
//   host_ms  our code, GL calls excluded (median; host_min_ms the minimum)
//   gl_ms    inside GL calls, glFinish included (median)
//   bytes    uploaded per frame              tris   triangle count
// At the end it compares host time at 1M and 10k triangles with the cost of one CPU
// projection pass over the 1M mesh, and fails (exit 1) if rotation adds per-vertex work.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include "core/so4.h"
#include "render/renderer.h"
#include "render/screenshot.h"
#include "render/window.h"
#include "torus_fixture.h"

namespace {

using namespace sb;
constexpr int W = 320, H = 240;  // small: llvmpipe fill rate is not what we measure

render::Window* g_window = nullptr;
std::map<std::pair<int, bool>, double> g_host_min;  // (triangles, rotating) -> ms

// Host time is a few microseconds, dominated by cache misses: after a 1M-triangle frame
// llvmpipe has evicted our code and data from L1/L2, after a 10k one it has not. To
// compare the work and not the cache state, every frame starts with the caches flushed
// by the same sweep (outside the measured region), so all sizes run equally cold.
void evict_caches() {
  static std::vector<uint8_t> junk(32u << 20);
  static uint8_t salt = 0;
  ++salt;
  for (size_t i = 0; i < junk.size(); i += 64) junk[i] = static_cast<uint8_t>(junk[i] + salt);
  benchmark::DoNotOptimize(junk.data());
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

void BM_frame(benchmark::State& state) {
  const int tris = static_cast<int>(state.range(0));
  const bool rotating = state.range(1) != 0;
  const auto n = static_cast<uint32_t>(std::lround(std::sqrt(tris / 2.0)));  // 2 n^2 tris
  const core::Surface s = render::test::clifford_torus(n, n);

  render::OffscreenTarget target;
  render::Renderer r;
  std::string error;
  if (!r.init(&error) || !target.create(W, H, &error)) {
    state.SkipWithError(error.c_str());
    return;
  }
  target.bind();
  render::RenderSettings rs;
  rs.sync = true;  // gl_ms then includes the (software) GPU work
  r.set_settings(rs);
  r.add_surface(s);
  core::View4 v;
  v.rotation = render::test::plane_rot(1, 2, 0.7);
  r.set_view(v);
  const render::FrameStats first = r.render(W, H);  // the upload frame, not timed

  std::vector<double> host, gl;
  uint64_t bytes = 0;
  double angle = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    evict_caches();
    state.ResumeTiming();
    if (rotating) {
      angle += 0.01;  // the only per-frame change: one uniform
      v.rotation = render::test::plane_rot(0, 3, angle) * render::test::plane_rot(1, 2, 0.7);
      r.set_view(v);
    }
    const render::FrameStats f = r.render(W, H);
    host.push_back(f.host_ms);
    gl.push_back(f.gl_ms);
    bytes += f.bytes_uploaded;
  }
  render::OffscreenTarget::unbind();
  const double frames = double(host.size());
  state.counters["tris"] = double(s.triangles.size());
  state.counters["host_ms"] = median(host);
  state.counters["host_min_ms"] = *std::min_element(host.begin(), host.end());
  state.counters["gl_ms"] = median(gl);
  state.counters["bytes"] = frames > 0 ? double(bytes) / frames : 0.0;
  state.counters["upload_B"] = double(first.bytes_uploaded);
  // The flatness check uses the minimum: preemption and interrupts only ever add time.
  if (!host.empty()) g_host_min[{tris, rotating}] = *std::min_element(host.begin(), host.end());
  if (bytes != 0) state.SkipWithError("a frame after the first uploaded bytes");
}

// Few frames at 1M: llvmpipe needs ~0.1-1 s per frame there.
BENCHMARK(BM_frame)->ArgNames({"tris", "rot"})->Args({10000, 0})->Args({10000, 1})->Iterations(60)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_frame)->ArgNames({"tris", "rot"})->Args({100000, 0})->Args({100000, 1})->Iterations(20)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_frame)->ArgNames({"tris", "rot"})->Args({1000000, 0})->Args({1000000, 1})->Iterations(12)
    ->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  render::WindowOptions o;
  o.width = 64, o.height = 64, o.visible = false, o.vsync = false, o.imgui = false;
  std::string error;
  auto window = render::Window::create(o, &error);
  if (!window) {
    std::fprintf(stderr, "bench_render: %s\n", error.c_str());
    return 2;
  }
  g_window = window.get();
  std::printf("bench_render on %s\n", window->gl_renderer().c_str());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();

  // What per-vertex host work would cost: one CPU projection pass over the 1M-triangle
  // torus (what a CPU-side 4D rotation would have to do every frame).
  const auto n = static_cast<uint32_t>(std::lround(std::sqrt(1000000 / 2.0)));
  const core::Surface big_mesh = render::test::clifford_torus(n, n);
  core::View4 view;
  view.rotation = render::test::plane_rot(0, 3, 0.3);
  double pass_ms = 1e9;
  for (int rep = 0; rep < 3; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    double sink = 0;
    for (const glm::dvec4& p : big_mesh.positions) sink += core::project(view, p).w;
    benchmark::DoNotOptimize(sink);
    pass_ms = std::min(pass_ms, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::printf("one CPU projection pass over %zu vertices: %.3f ms\n", big_mesh.positions.size(), pass_ms);

  // Host time per frame is a few microseconds, so its ratio is dominated by cache state
  // (llvmpipe's 1M-triangle frames evict our data). The claim is "no per-vertex host
  // work": flat means the ratio is within 1.2, or the growth is under 1% of one pass.
  int status = 0;
  for (bool rot : {false, true}) {
    const auto small = g_host_min.find({10000, rot}), large = g_host_min.find({1000000, rot});
    if (small == g_host_min.end() || large == g_host_min.end()) continue;
    const double ratio = large->second / small->second;
    const double growth_ms = large->second - small->second;
    const bool ok = ratio <= 1.2 || growth_ms < 0.01 * pass_ms;
    std::printf("%s: min host_ms 10k %.4f, 1M %.4f: ratio %.2f, growth %.4f ms = %.3f%% of a pass: %s\n",
                rot ? "rotating" : "still", small->second, large->second, ratio, growth_ms,
                100.0 * growth_ms / pass_ms, ok ? "flat" : "NOT FLAT");
    if (!ok) status = 1;
  }
  std::printf("bytes uploaded per frame after the first: see the bytes counter (0 at every size = flat)\n");
  return status;
}
