// World::step on one core: a 64x64 cloth (7938 triangles, self-collision avoidance on)
// falling onto a rigid sphere, a chain of 8 alternating links (spheres of 2k triangles,
// ribbons of 1k) held at the top by the hand, and the cloth draped over a fixed sphere.
// Counters: steps per second, contacts and safety-pass undos per step at the end.
#include <benchmark/benchmark.h>

#include "core/physics/world.h"
#include "meshes.h"

namespace {

using namespace sb::core::physics;
using glm::dvec4;

// 100 steps of warm-up (the cloth reaches the sphere, the chain settles), then one step per
// iteration; the counters as the header says.
void measure(World& w, benchmark::State& state) {
  for (int k = 0; k < 100; ++k) w.step();
  uint64_t steps = 0;
  for (auto _ : state) {
    w.step();
    ++steps;
  }
  state.counters["steps_per_s"] = benchmark::Counter(double(steps), benchmark::Counter::kIsRate);
  state.counters["contacts"] = w.stats().contacts;
  state.counters["undone"] = w.stats().clamped;
}

// A 1 kg, 1 su cloth: T0 and the step bound stay above dt = 1 ms.
BodyParams light_cloth() {
  BodyParams cloth;
  cloth.material = Material::Cloth;
  cloth.stiffness = 50;
  cloth.shear_stiffness = 10;
  cloth.bend_stiffness = 2;
  cloth.damping = 0.2;
  return cloth;
}

void cloth_64_on_sphere(benchmark::State& state) {
  WorldParams wp;
  World w(wp);
  const BodyParams cloth = light_cloth();
  w.add_surface(test::cloth_grid(64, 1.0, dvec4(-0.5, 0.32, -0.5, 0)), cloth);
  BodyParams rigid;
  rigid.material = Material::Rigid;
  rigid.density = 20;
  w.add_surface(test::sphere(31, 32, 0.3, dvec4(0)), rigid);  // ~2k triangles
  measure(w, state);
}

// The same cloth onto a fixed sphere: it drapes, and most of its elements over the cap stay
// within delta of the sphere (the contact sweep's worst case; fewer iterations).
void cloth_64_draped_on_fixed_sphere(benchmark::State& state) {
  World w;
  const BodyParams cloth = light_cloth();
  w.add_surface(test::cloth_grid(64, 1.0, dvec4(-0.5, 0.32, -0.5, 0)), cloth);
  w.add_surface(test::sphere(31, 32, 0.3, dvec4(0)), BodyParams{});  // fixed
  measure(w, state);
}

void chain_of_8(benchmark::State& state) {
  WorldParams wp;
  World w(wp);
  BodyParams rigid;
  rigid.material = Material::Rigid;
  rigid.damping = 0.5;
  // Links alternate down y: ribbon (in the (y, w) plane, through the sphere below it),
  // sphere, ribbon, ... each ribbon linking the sphere under it in R^4.
  // Spacing 0.35: each ribbon's lower crossing of w = 0 lies 0.1 inside the sphere below,
  // the next ribbon's upper crossing 0.1 inside that sphere's bottom.
  size_t top = 0;
  for (int k = 0; k < 8; ++k) {
    const double y = -0.35 * k;
    if (k % 2 == 0) {
      const size_t b = w.add_surface(test::ribbon(250, 2, 0.15, 0.1, dvec4(0, y, 0, 0), dvec4(0, 1, 0, 0),
                                                  dvec4(0, 0, 0, 1), dvec4(1, 0, 0, 0)),
                                     rigid);  // 1000 triangles
      if (k == 0) top = b;
    } else {
      w.add_surface(test::sphere(31, 32, 0.3, dvec4(0, y, 0, 0)), rigid);  // 1984 triangles
    }
  }
  const dvec4 hold = w.positions(top)[0];
  w.grab(top, 0, hold, 5000);
  measure(w, state);
}

}  // namespace

BENCHMARK(cloth_64_on_sphere)->Unit(benchmark::kMillisecond)->Iterations(300);
BENCHMARK(chain_of_8)->Unit(benchmark::kMillisecond)->Iterations(300);
BENCHMARK(cloth_64_draped_on_fixed_sphere)->Unit(benchmark::kMillisecond)->Iterations(20);

BENCHMARK_MAIN();
