// Relaxation of a 1000-bead knot (8_18 and 5_2 from the catalogue) with the exact
// no-passage check: the time of 1000 steps, one thread. Counters: beads held back by the
// rule over the run and the energy after / before.
#include <string>

#include <benchmark/benchmark.h>

#include "core/bead_relax.h"
#include "knot_curves.h"

namespace {

void relax_1000_steps(benchmark::State& state, const std::string& name) {
  sb::core::BeadChain chain;
  std::string error;
  if (!sb::knots::knot_curve(name, false, uint32_t(state.range(0)), &chain.points, &error)) {
    state.SkipWithError(error.c_str());
    return;
  }
  double stuck = 0, ratio = 0;
  for (auto _ : state) {
    state.PauseTiming();
    sb::core::BeadRelaxer r(chain);
    const double e0 = r.energy().total();
    state.ResumeTiming();
    for (int k = 0; k < 1000; ++k) stuck += r.step().stuck;
    benchmark::DoNotOptimize(r.chain().points.data());
    ratio = r.energy().total() / e0;
  }
  state.counters["stuck_per_run"] = stuck / double(state.iterations());
  state.counters["energy_after_over_before"] = ratio;
}

}  // namespace

BENCHMARK_CAPTURE(relax_1000_steps, knot_8_18, std::string("8_18"))->Arg(1000)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(relax_1000_steps, knot_5_2, std::string("5_2"))->Arg(1000)->Unit(benchmark::kMillisecond)->Iterations(3);

BENCHMARK_MAIN();
