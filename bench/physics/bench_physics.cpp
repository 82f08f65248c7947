// World::step on one core: a 64x64 cloth (7938 triangles, self-collision avoidance on)
// lying on a rigid sphere held by the hand (and, for comparison, falling beside a free
// one), a chain of 8 alternating links (spheres of 2k triangles,
// ribbons of 1k) held at the top by the hand, and the cloth draped over a fixed sphere.
// Counters: steps per second, contacts and safety-pass undos per step at the end.
// cloth_64_hanging_from_corner has no other body: the cloth, held at one corner by the hand,
// falls and swings, folding as it goes; only its own pairs cost. Per step over the measured
// steps: pairs the kept list's budgets sent to a look (visited), exact distances
// (tightened), candidates of the contact sweep, pairs the safety pass tested (uncertified,
// exact: its exact tests), rebuilds of the list; with a rigid or fixed body, rebuilds of a
// list, exact distances, the safety pass's bounds, re-listings of a cloth's elements alone
// and the elements they re-listed.
#include <algorithm>

#include <benchmark/benchmark.h>

#include "core/physics/world.h"
#include "meshes.h"

namespace {

using namespace sb::core::physics;
using glm::dvec4;

// `warm` steps of warm-up (100: the cloth reaches the sphere, the chain settles), then one
// step per iteration; the counters as the header says.
void measure(World& w, benchmark::State& state, int warm = 100) {
  for (int k = 0; k < warm; ++k) w.step();
  const World::Stats s0 = w.stats();
  uint64_t steps = 0;
  for (auto _ : state) {
    w.step();
    ++steps;
  }
  const World::Stats s1 = w.stats();
  const double n = double(std::max<uint64_t>(steps, 1));
  state.counters["steps_per_s"] = benchmark::Counter(double(steps), benchmark::Counter::kIsRate);
  state.counters["contacts"] = s1.contacts;
  state.counters["undone"] = s1.clamped;
  state.counters["visited"] = double(s1.pairs_visited - s0.pairs_visited) / n;
  state.counters["tightened"] = double(s1.pairs_tightened - s0.pairs_tightened) / n;
  state.counters["candidates"] = double(s1.pairs_candidates - s0.pairs_candidates) / n;
  state.counters["uncertified"] = double(s1.pairs_uncertified - s0.pairs_uncertified) / n;
  state.counters["exact"] = double(s1.safety_exact - s0.safety_exact) / n;
  state.counters["rebuilds"] = double(s1.list_rebuilds - s0.list_rebuilds) / n;
  state.counters["solid_rebuilds"] = double(s1.solid_rebuilds - s0.solid_rebuilds) / n;
  state.counters["solid_exact"] = double(s1.solid_exact - s0.solid_exact) / n;
  state.counters["solid_looked"] = double(s1.solid_looked - s0.solid_looked) / n;
  state.counters["solid_relists"] = double(s1.solid_relists - s0.solid_relists) / n;
  state.counters["solid_relisted"] = double(s1.solid_relisted - s0.solid_relisted) / n;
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

// The 64x64 cloth above a rigid sphere of ~2k triangles; returns the sphere's body.
size_t add_cloth_over_rigid_sphere(World& w, const sb::core::Surface& ball) {
  w.add_surface(test::cloth_grid(64, 1.0, dvec4(-0.5, 0.32, -0.5, 0)), light_cloth());
  BodyParams rigid;
  rigid.material = Material::Rigid;
  rigid.density = 20;
  return w.add_surface(ball, rigid);
}

// The cloth on a rigid sphere that the hand holds by its top vertex (a spring to a fixed
// point; the sphere hangs from it, about 1 mm below, free to swing and turn): the cloth
// lands on the sphere's cap within the warm-up and lies on it, draping, during the measured
// steps (contacts > 0 at the end): cloth-on-rigid contact with self-collision avoidance.
void cloth_64_on_sphere(benchmark::State& state) {
  World w;
  const sb::core::Surface ball = test::sphere(31, 32, 0.3, dvec4(0));
  const size_t sphere = add_cloth_over_rigid_sphere(w, ball);
  uint32_t top = 0;
  for (uint32_t i = 0; i < ball.positions.size(); ++i)
    if (ball.positions[i].y > ball.positions[top].y) top = i;
  w.grab(sphere, top, ball.positions[top], 2e5);
  measure(w, state);
}

// What cloth_64_on_sphere measured before: the same cloth and a free rigid sphere, both
// falling, so after the warm-up the cloth falls beside the sphere touching nothing
// (contacts = 0): the cost of a cloth that keeps its shape.
void cloth_64_falling_with_sphere(benchmark::State& state) {
  World w;
  add_cloth_over_rigid_sphere(w, test::sphere(31, 32, 0.3, dvec4(0)));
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

// Self-collision alone: the cloth held by the hand at one corner (a spring to a fixed
// target, no body), falling and swinging from it; after 300 steps (0.3 s) it hangs about
// 0.4 su down, deforming everywhere.
void cloth_64_hanging_from_corner(benchmark::State& state) {
  World w;
  const sb::core::Surface s = test::cloth_grid(64, 1.0, dvec4(-0.5, 0.32, -0.5, 0));
  w.add_surface(s, light_cloth());
  w.grab(0, 0, s.positions[0], 2000);
  measure(w, state, 300);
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

BENCHMARK(cloth_64_on_sphere)->Unit(benchmark::kMillisecond)->Iterations(100);
BENCHMARK(cloth_64_falling_with_sphere)->Unit(benchmark::kMillisecond)->Iterations(300);
BENCHMARK(chain_of_8)->Unit(benchmark::kMillisecond)->Iterations(300);
BENCHMARK(cloth_64_draped_on_fixed_sphere)->Unit(benchmark::kMillisecond)->Iterations(20);
BENCHMARK(cloth_64_hanging_from_corner)->Unit(benchmark::kMillisecond)->Iterations(20);

BENCHMARK_MAIN();
