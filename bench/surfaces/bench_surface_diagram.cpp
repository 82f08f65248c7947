// bench_surface_diagram: what a 4D view change costs the surface invariants: the shadow's
// double curves (exact predicates), then the broken surface diagram, its sheets, the Fox
// 3-, 5- and 7-colourings and the Alexander polynomial, on the spun trefoil at 2.8k
// triangles (20 x 70) and 5.5k (28 x 100), the view turning in XW each iteration. The
// sheet crossings worker runs exactly this in the background after a view change.
// Run: build/<dir>/bin/bench_surface_diagram (see docs/BENCHMARKS.md).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>
#include <utility>

#include <core/surface_diagram.h>

#include "knot_fixtures.h"

namespace {

const sb::core::Surface& trefoil(int u, int v) {
  static sb::test::PluginHarness harness(SB_BENCH_PLUGIN_DIR);
  static std::map<std::pair<int, int>, sb::core::Surface> cache;
  auto it = cache.find({u, v});
  if (it == cache.end()) {
    std::string error;
    sb::core::Surface s = sb::test::spun_trefoil(harness, u, v, &error);
    if (s.triangles.empty()) std::fprintf(stderr, "bench_surface_diagram: %s\n", error.c_str());
    it = cache.emplace(std::make_pair(u, v), std::move(s)).first;
  }
  return it->second;
}

void BM_surface_diagram(benchmark::State& state) {
  const sb::core::Surface& s = trefoil(int(state.range(0)), int(state.range(1)));
  if (s.triangles.empty()) {
    state.SkipWithError("the spun trefoil did not build");
    return;
  }
  const glm::dmat4 base = sb::core::so4_from_angles({0.3, 0.2, 0.1, 0.5, 0.4, 0.3});
  double angle = 0;
  size_t with_invariants = 0, n = 0;
  for (auto _ : state) {
    sb::core::View4 v;
    v.rotation = sb::core::so4_from_angles({0, 0, angle, 0, 0, 0}) * base;
    angle += 0.01;
    const sb::core::SurfaceDiagram d = sb::core::surface_diagram(s, v);
    with_invariants += d.has_invariants();
    ++n;
    benchmark::DoNotOptimize(d.sheets);
  }
  state.counters["triangles"] = double(s.triangles.size());
  state.counters["generic_share"] = n ? double(with_invariants) / double(n) : 0;
}
BENCHMARK(BM_surface_diagram)->Args({20, 70})->Args({28, 100})->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
