// bench_crossings: what a 4D view change costs the crossing_marks / cutaway modes: the
// shadow self-intersection curves, then the per-triangle marks (compute_crossing_marks),
// on the spun trefoil and the Clifford torus at ~2.8k and ~100k triangles, the view
// turning in XW each iteration.
// The GL upload (#F x 16 B of marks + the segments) is timed by the e2e test; it needs a
// display. Run: build/<dir>/bin/bench_crossings (see docs/VISUAL_MODES_KNOTS.md).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>
#include <tuple>
#include <utility>

#include "knot_fixtures.h"
#include "render/crossing_marks.h"

namespace {

sb::test::PluginHarness& harness() {
  static sb::test::PluginHarness h(SB_BENCH_PLUGIN_DIR);
  return h;
}

// The object plugin `id` (spun_knot or flat_torus, the Clifford torus) at res_u x res_v.
const sb::core::Surface& surface(const std::string& id, int res_u, int res_v) {
  static std::map<std::tuple<std::string, int, int>, sb::core::Surface> cache;
  const auto key = std::make_tuple(id, res_u, res_v);
  auto it = cache.find(key);
  if (it == cache.end()) {
    std::string error;
    sb::core::Surface s;
    if (id == "spun_knot") {
      s = sb::test::spun_trefoil(harness(), res_u, res_v, &error);
    } else if (auto obj = harness().host.create_object(id, &error)) {
      sb::core::Geometry g;
      if (sb::loader::set_param_text(obj->get()->parameters(), "resolution_u", std::to_string(res_u), &error) &&
          sb::loader::set_param_text(obj->get()->parameters(), "resolution_v", std::to_string(res_v), &error) &&
          sb::loader::build_geometry(*obj, &g, &error) && !g.surfaces.empty())
        s = g.surfaces[0];
    }
    if (s.triangles.empty()) std::fprintf(stderr, "bench_crossings: %s: %s\n", id.c_str(), error.c_str());
    it = cache.emplace(key, std::move(s)).first;
  }
  return it->second;
}

void crossing_marks_update(benchmark::State& state, const std::string& id) {
  const sb::core::Surface& s = surface(id, int(state.range(0)), int(state.range(1)));
  if (s.triangles.empty()) {
    state.SkipWithError("the object did not build");
    return;
  }
  const auto nb = sb::core::triangle_adjacency(s);
  sb::core::View4 v;
  const glm::dmat4 base = sb::core::so4_from_angles({0.3, 0.2, 0.1, 0.5, 0.4, 0.3});
  sb::render::CrossingMarksData d;
  double angle = 0, intersect = 0, mark = 0;
  size_t segments = 0, marked = 0;
  for (auto _ : state) {
    angle += 0.01;  // a user turning the view in XW
    v.rotation = sb::core::plane_rotation(sb::core::Plane::XW, angle) * base;
    sb::render::compute_crossing_marks(s, nb, v, 0.04, &d);
    intersect += d.intersect_ms, mark += d.mark_ms;
    segments += d.segments.size() / 2, marked += d.near_triangles + d.far_triangles;
    benchmark::DoNotOptimize(d.marks.data());
  }
  const double n = double(state.iterations());
  state.counters["triangles"] = double(s.triangles.size());
  state.counters["intersect_ms"] = intersect / n;
  state.counters["mark_ms"] = mark / n;
  state.counters["segments"] = double(segments) / n;
  state.counters["marked_tris"] = double(marked) / n;
}
void BM_crossing_marks_update(benchmark::State& state) { crossing_marks_update(state, "spun_knot"); }
void BM_crossing_marks_update_clifford(benchmark::State& state) { crossing_marks_update(state, "flat_torus"); }
// Spun trefoil, resolution_u x resolution_v: 24 x 60 (2.8k triangles), 24 x 120 (the
// default, 5.7k), 96 x 520 (100k). Clifford torus: 38 x 38 (2.9k), 224 x 224 (100k).
BENCHMARK(BM_crossing_marks_update)
    ->Args({24, 60})
    ->Args({24, 120})
    ->Args({96, 520})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5)
    ->UseRealTime();
BENCHMARK(BM_crossing_marks_update_clifford)
    ->Args({38, 38})
    ->Args({224, 224})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5)
    ->UseRealTime();

// The curves alone, by thread count: how well the broad phase and pair tests scale.
void BM_shadow_curves_threads(benchmark::State& state) {
  const sb::core::Surface& s = surface("spun_knot", int(state.range(0)), int(state.range(1)));
  if (s.triangles.empty()) {
    state.SkipWithError("spun_knot did not build");
    return;
  }
  sb::core::View4 v;
  const glm::dmat4 base = sb::core::so4_from_angles({0.3, 0.2, 0.1, 0.5, 0.4, 0.3});
  sb::core::ShadowOptions opt;
  opt.threads = unsigned(state.range(2));
  double angle = 0;
  size_t curves = 0;
  for (auto _ : state) {
    angle += 0.01;
    v.rotation = sb::core::plane_rotation(sb::core::Plane::XW, angle) * base;
    curves += sb::core::shadow_self_intersections(s, v, opt).size();
  }
  state.counters["triangles"] = double(s.triangles.size());
  state.counters["curves"] = double(curves) / double(state.iterations());
}
BENCHMARK(BM_shadow_curves_threads)
    ->Args({96, 520, 1})
    ->Args({96, 520, 2})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
