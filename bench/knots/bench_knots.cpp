// bench_knots: what naming a knot in a new view costs (crossing analysis, Jones, Alexander,
// signature, then identify_diagram with Regina's simplification, HOMFLY-PT and volume, as
// --info and the panel ask), for a 14-crossing census knot seen in views with about 30
// crossings; and building a census knot's curve from its code (the `knot` plugin's work).
// Run: build/release/bin/bench_knots (numbers in docs/BENCHMARKS.md).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <numbers>
#include <optional>
#include <random>
#include <string>

#include "core/knots/colourings.h"
#include "core/knots/knot_diagram.h"
#include "core/knots/naming.h"
#include "core/so4.h"
#include "knot_builder.h"
#include "knot_census.h"
#include "knot_codes.h"

namespace {

using namespace sb::core;

// 14-crossing census knots, every 997th (alternating and not).
std::vector<const sb::knots::CensusKnot*> knots14() {
  static std::vector<const sb::knots::CensusKnot*> v = [] {
    std::string err;
    static auto census = sb::knots::KnotCensus::load(SB_KNOT_CENSUS, &err);
    std::vector<const sb::knots::CensusKnot*> out;
    if (!census) std::fprintf(stderr, "%s\n", err.c_str());
    size_t k = 0;
    if (census)
      for (const auto& c : census->knots())
        if (c.crossings == 14 && k++ % 997 == 0) out.push_back(&c);
    return out;
  }();
  return v;
}

Curve built_curve(const sb::knots::CensusKnot& k, uint32_t points) {
  sb::knots::LinkCode code;
  sb::knots::BuiltLink built;
  std::string err;
  Curve c;
  if (!sb::knots::census_diagram(k.dt, false, &code, &err) || !sb::knots::build_from_pd(code.pd, 0, points, &built, &err))
    return c;
  c.closed = true;
  const auto& xyz = built.components[0];
  for (size_t i = 0; i + 2 < xyz.size(); i += 3) c.positions.emplace_back(xyz[i], xyz[i + 1], xyz[i + 2], 0.0);
  return c;
}

void BM_BuildCensusKnot14(benchmark::State& state) {
  const auto ks = knots14();
  size_t i = 0;
  for (auto _ : state) {
    const sb::knots::CensusKnot& k = *ks[i++ % ks.size()];
    sb::knots::LinkCode code;
    sb::knots::BuiltLink built;
    std::string err;
    if (!sb::knots::census_diagram(k.dt, false, &code, &err) || !sb::knots::build_from_pd(code.pd, 0, 400, &built, &err))
      state.SkipWithError(err.c_str());
    benchmark::DoNotOptimize(built.components.data());
  }
}
BENCHMARK(BM_BuildCensusKnot14)->Unit(benchmark::kMillisecond);

// Views of the built curve with 26-34 crossings, found once (steep tilts of the flat curve).
struct Viewed {
  Curve curve;
  std::vector<View4> views;
};
const std::vector<Viewed>& viewed() {
  static std::vector<Viewed> v = [] {
    std::vector<Viewed> out;
    std::mt19937_64 rng(30);
    std::uniform_real_distribution<double> spin(-std::numbers::pi, std::numbers::pi), tilt(0.6, 1.3);
    for (const auto* k : knots14()) {
      Viewed w{built_curve(*k, 400), {}};
      for (int tries = 0; tries < 400 && w.views.size() < 4; ++tries) {
        View4 view;
        view.rotation = so4_from_angles({spin(rng), tilt(rng), 0.1, 0.0, 0.0, 0.0});
        std::string err;
        const auto d = knots::analyse({&w.curve}, view, &err);
        if (d && d->crossings.size() >= 26 && d->crossings.size() <= 34) w.views.push_back(view);
      }
      if (!w.views.empty()) out.push_back(std::move(w));
    }
    return out;
  }();
  return v;
}

void BM_NameInNewView14(benchmark::State& state) {
  const auto& vs = viewed();
  if (vs.empty()) return state.SkipWithError("no views with ~30 crossings");
  size_t i = 0, crossings = 0, named = 0;
  for (auto _ : state) {
    const Viewed& w = vs[i % vs.size()];
    const View4& view = w.views[(i / vs.size()) % w.views.size()];
    ++i;
    std::string err;
    const auto d = knots::analyse({&w.curve}, view, &err);
    if (!d) return state.SkipWithError(err.c_str());
    const knots::Polynomial j = knots::jones(*d);
    const knots::KnotIdentity id = knots::identify_diagram(*d, j, knots::alexander(*d), SB_KNOT_CENSUS);
    crossings += d->crossings.size();
    named += !id.name.empty() || !id.candidates.empty();
  }
  state.counters["crossings"] = static_cast<double>(crossings) / static_cast<double>(i);
  state.counters["named"] = static_cast<double>(named) / static_cast<double>(i);
}
BENCHMARK(BM_NameInNewView14)->Unit(benchmark::kMillisecond);

// The colouring mode's work after a view change: the analysed ~30-crossing diagram's arcs,
// its 3-, 5-, 7-colourings and the colour of each curve segment (the analysis itself is
// the naming's, shared through DerivedData, so it is left out here).
void BM_ColouringInNewView14(benchmark::State& state) {
  const auto& vs = viewed();
  if (vs.empty()) return state.SkipWithError("no views with ~30 crossings");
  std::vector<std::optional<knots::KnotDiagram>> diagrams;
  std::vector<const Curve*> curves;
  for (const Viewed& w : vs)
    for (const View4& view : w.views) {
      std::string err;
      diagrams.push_back(knots::analyse({&w.curve}, view, &err));
      if (!diagrams.back()) return state.SkipWithError(err.c_str());
      curves.push_back(&w.curve);
    }
  size_t i = 0, coloured = 0;
  for (auto _ : state) {
    const size_t k = i++ % diagrams.size();
    const knots::KnotColourings c = knots::knot_colourings(*diagrams[k]);
    const auto colours = knots::colouring_segment_colours(*diagrams[k], c, {curves[k]});
    coloured += !colours.empty();
    benchmark::DoNotOptimize(colours.data());
  }
  state.counters["coloured"] = static_cast<double>(coloured) / static_cast<double>(i);
}
BENCHMARK(BM_ColouringInNewView14)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
