// The World's integrators and bookkeeping: energy with and without damping [7.3], the
// stable step [7.5] against an experiment, determinism, and refusals of bad input.
#include <cmath>
#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include "core/physics/world.h"
#include "core/proximity.h"
#include "meshes.h"

namespace sb::core::physics {
namespace {

using glm::dmat4;
using glm::dvec4;

// An asymmetric rigid body spanning all four axes: distinct principal moments.
Surface lumpy_body() {
  Surface s = test::sphere(4, 8, 0.2, dvec4(0));
  for (auto& p : s.positions) p = dvec4(1.0 * p.x, 0.7 * p.y, 0.5 * p.z, 0.6 * p.x + 0.3 * p.z);
  return s;
}

dmat4 bivector(double xy, double xz, double xw, double yz, double yw, double zw) {
  dmat4 W(0.0);
  auto set = [&](int a, int b, double v) {
    W[b][a] = -v;  // row a, column b: W e_b has component -v on e_a
    W[a][b] = v;
  };
  set(0, 1, xy);
  set(0, 2, xz);
  set(0, 3, xw);
  set(1, 2, yz);
  set(1, 3, yw);
  set(2, 3, zw);
  return W;
}

TEST(PhysicsWorld, SpinningRigidBodyKeepsItsKineticEnergyWithoutDamping) {
  WorldParams wp;
  wp.gravity = dvec4(0);
  wp.thickness = 0.05;
  World w(wp);
  BodyParams bp;
  bp.material = Material::Rigid;
  const size_t b = w.add_surface(lumpy_body(), bp);
  w.set_rigid_velocity(b, dvec4(0.1, 0, 0, 0), bivector(1.0, 0.3, 2.0, -0.5, 1.2, 0.7));
  const double e0 = w.energy().kinetic;
  ASSERT_GT(e0, 0);
  double worst = 0;
  for (int s = 0; s < 10000; ++s) {  // 10 s at dt = 1 ms
    w.step();
    worst = std::max(worst, std::fabs(w.energy().kinetic / e0 - 1));
  }
  EXPECT_LT(worst, 0.01);
  // It really turned: the posed vertices are not where they started.
  EXPECT_GT(glm::length(w.positions(b)[5] - lumpy_body().positions[5] - dvec4(1.0, 0, 0, 0)), 0.05);
}

TEST(PhysicsWorld, RigidBodyEnergyDecreasesWithDamping) {
  WorldParams wp;
  wp.gravity = dvec4(0);
  World w(wp);
  BodyParams bp;
  bp.material = Material::Rigid;
  bp.damping = 0.5;
  const size_t b = w.add_surface(lumpy_body(), bp);
  w.set_rigid_velocity(b, dvec4(0.1, 0, 0, 0), bivector(1.0, 0.3, 2.0, -0.5, 1.2, 0.7));
  const double e_start = w.energy().kinetic;
  double prev = e_start;
  for (int s = 0; s < 2000; ++s) {
    w.step();
    const double e = w.energy().kinetic;
    ASSERT_LE(e, prev * (1 + 1e-9)) << "step " << s;
    prev = e;
  }
  EXPECT_LT(prev, 0.2 * e_start);  // momentum e^-1 after 2 s at 0.5/s: energy e^-2
}

// A free cloth (no gravity, no contact) set spinning in its plane and rippling across it.
World spinning_cloth(double damping, size_t* body) {
  WorldParams wp;
  wp.gravity = dvec4(0);
  wp.dt = 1e-3;
  World w(wp);
  BodyParams bp;
  bp.material = Material::Cloth;
  bp.stiffness = 50;
  bp.shear_stiffness = 10;
  bp.bend_stiffness = 2;
  bp.damping = damping;
  const Surface s = test::cloth_grid(6, 0.5, dvec4(-0.25, 0, -0.25, 0));
  *body = w.add_surface(s, bp);
  std::vector<dvec4> v(s.positions.size());
  for (size_t i = 0; i < v.size(); ++i) {
    const dvec4 p = s.positions[i];
    v[i] = dvec4(-p.z, 0, p.x, 0) * 1.5 + dvec4(0, 0.3 * std::sin(6 * p.x), 0, 0.2 * std::cos(5 * p.z));
  }
  w.set_velocities(*body, v);
  return w;
}

TEST(PhysicsWorld, FreeClothKeepsItsTotalEnergyWithoutDamping) {
  size_t b;
  World w = spinning_cloth(0.0, &b);
  const double e0 = w.energy().total();
  ASSERT_GT(e0, 0);
  double worst = 0, max_elastic = 0;
  for (int s = 0; s < 10000; ++s) {
    w.step();
    worst = std::max(worst, std::fabs(w.energy().total() / e0 - 1));
    max_elastic = std::max(max_elastic, w.energy().elastic);
  }
  EXPECT_LT(worst, 0.01);
  EXPECT_GT(max_elastic, 1e-3 * e0);  // the springs took part
  EXPECT_EQ(w.stats().clamped, 0u);
}

TEST(PhysicsWorld, FreeClothLosesEnergyWithDamping) {
  size_t b;
  World w = spinning_cloth(1.0, &b);
  const double e0 = w.energy().total();
  w.step_for(2.0);
  EXPECT_LT(w.energy().total(), 0.3 * e0);  // e^-2 for the kinetic part, springs follow
}

// A chain of 6 masses on linear springs, no bending: a random longitudinal kick.
World chain(double dt, Integrator integ, std::vector<dvec4>* rest) {
  WorldParams wp;
  wp.gravity = dvec4(0);
  wp.dt = dt;
  wp.thickness = 100;  // no motion clamp: the experiment is about the integrator alone
  wp.integrator = integ;
  World w(wp);
  Curve c;
  for (int i = 0; i < 6; ++i) c.positions.push_back(dvec4(0.1 * i, 0, 0, 0));
  *rest = c.positions;
  BodyParams bp;
  bp.material = Material::Immersion;
  bp.stiffness = 50;
  bp.bend_stiffness = 0;
  bp.tau_c = 0;  // Provot off
  const size_t b = w.add_curve(c, bp);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  std::vector<dvec4> v(6);
  for (auto& q : v) q = dvec4(u(rng), 0, 0, 0);
  w.set_velocities(b, v);
  return w;
}

TEST(PhysicsWorld, StableStepAgreesWithExperimentOnAChain) {
  std::vector<dvec4> rest;
  const World probe = chain(1e-3, Integrator::SemiImplicitEuler, &rest);
  const double t0 = probe.stable_step(0), bound = probe.step_bound(0);
  // Interior particles: m = 1 kg/su * 0.1 su, K = 2 * 50 N/su.
  EXPECT_NEAR(t0, M_PI * std::sqrt(0.1 / 100), 1e-12);
  EXPECT_NEAR(bound, std::sqrt(2 * 0.1 / 100), 1e-12);
  EXPECT_LT(bound, t0);
  // The largest energy over the first and the second half of 3000 steps, over the first.
  auto run = [&](double dt, Integrator integ, double* late) {
    World w = chain(dt, integ, &rest);
    const double e0 = w.energy().total();
    double early = e0, later = 0;
    for (int s = 0; s < 3000 && early < 1e6 * e0; ++s) {
      w.step();
      (s < 1500 ? early : later) = std::max(s < 1500 ? early : later, w.energy().total());
    }
    if (late) *late = later / e0;
    return std::max(early, later) / e0;
  };
  auto grows = [&](double dt, Integrator integ) { return run(dt, integ, nullptr); };
  // Bounded below the bound: the energy oscillates (strongly this close to the limit) but
  // the second half reaches no higher than the first.
  double late = 0;
  const double first = run(0.95 * bound, Integrator::SemiImplicitEuler, &late);
  EXPECT_LT(first, 100.0);
  EXPECT_LT(late, 1.5 * first);
  EXPECT_GT(grows(t0, Integrator::SemiImplicitEuler), 1e6);           // diverges at the thesis' T0
  // Forward Euler has no stable step without damping: it diverges even far below.
  EXPECT_GT(grows(0.3 * bound, Integrator::ExplicitEuler), 1e3);
}

TEST(PhysicsWorld, SameInputsGiveTheSameBits) {
  auto run = [] {
    WorldParams wp;
    World w(wp);
    BodyParams cloth;
    cloth.material = Material::Cloth;
    cloth.stiffness = 50;
    cloth.shear_stiffness = 10;
    cloth.bend_stiffness = 2;
    BodyParams rigid;
    rigid.material = Material::Rigid;
    const size_t c = w.add_surface(test::cloth_grid(6, 0.4, dvec4(-0.2, 0.25, -0.2, 0)), cloth);
    const size_t s = w.add_surface(test::sphere(4, 8, 0.15, dvec4(0)), rigid);
    BodyParams fixed;
    w.add_surface(test::cloth_grid(2, 2.0, dvec4(-1, -0.2, -1, 0)), fixed);
    w.grab(c, 3, w.positions(c)[3] + dvec4(0, 0.05, 0, 0), 100);
    std::vector<dvec4> out;
    for (int k = 0; k < 300; ++k) {
      w.move_grab(w.positions(c)[3] + dvec4(0.001 * std::sin(k * 0.01), 0.001, 0, 0));
      w.step();
    }
    out = w.positions(c);
    out.insert(out.end(), w.positions(s).begin(), w.positions(s).end());
    return out;
  };
  const auto a = run(), b = run();
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i)
    for (int k = 0; k < 4; ++k) ASSERT_EQ(std::memcmp(&a[i][k], &b[i][k], sizeof(double)), 0) << i;
}

TEST(PhysicsWorld, RefusesBadInputAndNamesMaterials) {
  World w;
  Surface s = test::cloth_grid(3, 1.0, dvec4(0));
  s.triangles.push_back({0, 1, 99});
  EXPECT_THROW(w.add_surface(s, {}), std::invalid_argument);
  s = test::cloth_grid(3, 1.0, dvec4(0));
  s.positions[2].y = std::nan("");
  EXPECT_THROW(w.add_surface(s, {}), std::invalid_argument);
  EXPECT_EQ(w.body_count(), 0u);
  BodyParams bad;
  bad.density = -1;
  EXPECT_THROW(w.add_surface(test::cloth_grid(3, 1.0, dvec4(0)), bad), std::invalid_argument);
  EXPECT_THROW(w.grab(0, 0, dvec4(0), 1), std::out_of_range);
  for (Material m : {Material::Fixed, Material::Rigid, Material::Cloth, Material::Immersion})
    EXPECT_EQ(material_from_name(material_name(m)), m);
  EXPECT_FALSE(material_from_name("jelly"));
  EXPECT_EQ(integrator_from_name("explicit_euler"), Integrator::ExplicitEuler);
}

// Beyond the world's ranges (materials.h) a step's forces or energies could overflow: a
// stiffness of 1e200 made a cloth's positions NaN in one step. Each is refused, and
// nothing is added or changed.
TEST(PhysicsWorld, RefusesParametersBeyondItsRanges) {
  const Surface s = test::cloth_grid(3, 1.0, dvec4(0));
  BodyParams cloth;
  cloth.material = Material::Cloth;
  for (auto bad : std::vector<void (*)(BodyParams&)>{
           [](BodyParams& p) { p.stiffness = 1e200; }, [](BodyParams& p) { p.shear_stiffness = 1e10; },
           [](BodyParams& p) { p.bend_stiffness = std::nan(""); }, [](BodyParams& p) { p.density = 1e-300; },
           [](BodyParams& p) { p.density = 1e7; }, [](BodyParams& p) { p.damping = 1e300; },
           [](BodyParams& p) { p.friction = INFINITY; }, [](BodyParams& p) { p.tau_c = -1; },
           [](BodyParams& p) { p.tau_c = std::nan(""); }}) {
    World w;
    BodyParams p = cloth;
    bad(p);
    EXPECT_THROW(w.add_surface(s, p), std::invalid_argument);
    EXPECT_EQ(w.body_count(), 0u);
  }
  for (auto bad : std::vector<void (*)(WorldParams&)>{
           [](WorldParams& p) { p.dt = 1e-300; }, [](WorldParams& p) { p.dt = 1; },
           [](WorldParams& p) { p.thickness = 1e9; }, [](WorldParams& p) { p.gravity.w = -1e300; }}) {
    WorldParams p;
    bad(p);
    EXPECT_THROW(World{p}, std::invalid_argument);
  }
  World w;
  Surface far = s;
  far.positions[1].x = 1e200;
  EXPECT_THROW(w.add_surface(far, cloth), std::invalid_argument);
  const size_t b = w.add_surface(s, cloth);
  EXPECT_THROW(w.set_velocities(b, std::vector<dvec4>(s.positions.size(), dvec4(1e200, 0, 0, 0))),
               std::invalid_argument);
  EXPECT_THROW(w.grab(b, 0, dvec4(0), 1e200), std::invalid_argument);
  EXPECT_THROW(w.grab(b, 0, dvec4(0, 1e200, 0, 0), 100), std::invalid_argument);
  EXPECT_FALSE(w.grabbing());
  EXPECT_THROW(w.set_gravity(dvec4(0, -1e300, 0, 0)), std::invalid_argument);
  EXPECT_EQ(w.params().gravity, WorldParams{}.gravity);
  w.grab(b, 0, dvec4(0), 100);
  w.move_grab(dvec4(1e200, 0, 0, 0));  // ignored, as a non-finite target is
  w.step();
  for (const dvec4& q : w.positions(b)) EXPECT_LT(glm::length(q), 10.0);
}

// At the edges of the ranges, with the integrator the thesis shows diverging, a cloth
// dragged about by the stiffest hand over a rigid sphere keeps every position, velocity
// and energy finite: the motion clamp bounds each step, whatever the springs do.
TEST(PhysicsWorld, EveryValueStaysFiniteAtTheEdgesOfTheRanges) {
  for (const double dt : {Limits::min_dt, 1e-3, Limits::max_dt}) {
    WorldParams wp;
    wp.dt = dt;
    wp.integrator = Integrator::ExplicitEuler;
    wp.gravity = dvec4(Limits::max_gravity, -Limits::max_gravity, 0, Limits::max_gravity);
    World w(wp);
    BodyParams cloth;
    cloth.material = Material::Cloth;
    cloth.stiffness = cloth.shear_stiffness = cloth.bend_stiffness = Limits::max_stiffness;
    cloth.density = Limits::min_density;
    cloth.damping = 0;
    cloth.tau_c = 0;  // Provot off
    const size_t c = w.add_surface(test::cloth_grid(8, 1.0, dvec4(-0.5, 0.32, -0.5, 0)), cloth);
    BodyParams rigid;
    rigid.material = Material::Rigid;
    rigid.density = Limits::max_density;
    const size_t r = w.add_surface(test::sphere(4, 8, 0.3, dvec4(0)), rigid);
    w.grab(c, 0, dvec4(0.5, 0.5, 0, 0.1), Limits::max_stiffness);
    for (int k = 0; k < 120; ++k) {
      if (k % 10 == 0) w.move_grab(dvec4(std::sin(0.2 * k), 0.3, std::cos(0.26 * k), 0.1));
      w.step();
    }
    for (size_t b : {c, r})
      for (const dvec4& q : w.positions(b)) ASSERT_TRUE(std::isfinite(glm::dot(q, q))) << dt;
    const World::Energy e = w.energy();
    EXPECT_TRUE(std::isfinite(e.total())) << dt;
    EXPECT_TRUE(std::isfinite(glm::dot(w.grab_force(), w.grab_force()))) << dt;
  }
}

// set_gravity turns the fall from the next step on and keeps the motion: a rigid body's
// centre's second difference is dt^2 g exactly before and after, and its velocity runs on.
TEST(PhysicsWorld, SetGravityTurnsTheFallAndKeepsTheMotion) {
  World w;
  BodyParams rigid;
  rigid.material = Material::Rigid;
  const size_t b = w.add_surface(test::sphere(3, 6, 0.2, dvec4(0)), rigid);
  for (int k = 0; k < 100; ++k) w.step();
  const double dt = w.params().dt;
  const dvec4 c0 = w.center(b);
  w.step();
  const dvec4 c1 = w.center(b);
  const dvec4 g(0, 0, 0, -9.81);  // now along -w
  w.set_gravity(g);
  EXPECT_EQ(w.params().gravity, g);
  w.step();
  const dvec4 c2 = w.center(b);
  w.step();
  const dvec4 c3 = w.center(b);
  const dvec4 a = (c3 - 2.0 * c2 + c1) / (dt * dt);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(a[i], g[i], 1e-6) << i;
  // The velocity before the turn (about 1 su/s down y) carries on: no restart from rest.
  EXPECT_NEAR((c2 - c1).y / dt, (c1 - c0).y / dt, 1e-6);
  EXPECT_LT((c1 - c0).y / dt, -0.9);
  EXPECT_THROW(w.set_gravity(dvec4(0, NAN, 0, 0)), std::invalid_argument);
  EXPECT_EQ(w.params().gravity, g);
}

// The element lower bound every judgement of a pair rests on (the safety pass's certificate
// among them) is never above the exact 4D distance: random triangles and segments at three
// scales, half placed beside a triangle across one of its edges, a little off its plane
// (its plane gap's edge term is what shows those apart), half anywhere near it.
TEST(PhysicsWorld, TheElementLowerBoundNeverExceedsTheDistance) {
  std::mt19937_64 rng(20261218);
  std::uniform_real_distribution<double> u(-1, 1), u01(0, 1);
  auto rnd = [&] { return dvec4(u(rng), u(rng), u(rng), u(rng)); };
  auto exact = [](const dvec4* a, uint8_t na, const dvec4* b, uint8_t nb) {
    if (na == 3 && nb == 3) return triangle_triangle_distance(&a[0].x, &a[1].x, &a[2].x, &b[0].x, &b[1].x, &b[2].x, 4);
    if (na == 2 && nb == 3) return segment_triangle_distance(&a[0].x, &a[1].x, &b[0].x, &b[1].x, &b[2].x, 4);
    if (na == 3 && nb == 2) return segment_triangle_distance(&b[0].x, &b[1].x, &a[0].x, &a[1].x, &a[2].x, 4);
    return closest_points_segment_segment(&a[0].x, &a[1].x, &b[0].x, &b[1].x, 4).distance;
  };
  int beside = 0;
  for (const double scale : {1e-3, 1.0, 1e3})
    for (int trial = 0; trial < 4000; ++trial) {
      const dvec4 base = rnd() * scale * 10.0;
      const dvec4 t[3] = {base, base + rnd() * 0.1 * scale, base + rnd() * 0.1 * scale};
      const uint8_t nq = trial % 3 == 0 ? 2 : 3;
      dvec4 q[3];
      if (trial % 2 == 0) {
        const dvec4 c = (t[0] + t[1] + t[2]) / 3.0;
        for (uint8_t k = 0; k < nq; ++k) q[k] = c + rnd() * 0.15 * scale;
      } else {
        // Beside edge (e, f) of t: outward in t's plane by up to 0.03, off the plane by up
        // to 0.02, spread along the edge.
        const int e = trial % 3, f = (e + 1) % 3, o = 3 - e - f;
        const dvec4 along = t[f] - t[e];
        const dvec4 a1 = glm::normalize(along);
        dvec4 a2 = t[o] - t[e];
        a2 = glm::normalize(a2 - glm::dot(a2, a1) * a1);
        dvec4 out = -(a2 - glm::dot(a2, a1) * a1);
        out = glm::normalize(out);
        dvec4 nrm = rnd();
        nrm -= glm::dot(nrm, a1) * a1 + glm::dot(nrm, a2) * a2;
        nrm = glm::normalize(nrm);
        for (uint8_t k = 0; k < nq; ++k)
          q[k] = t[e] + u01(rng) * along + (u01(rng) * 0.03 * scale) * out + (u(rng) * 0.02 * scale) * nrm +
                 rnd() * 0.005 * scale;
        ++beside;
      }
      const double d = exact(t, 3, q, nq);
      const double lb1 = World::element_lower_bound(t, 3, q, nq), lb2 = World::element_lower_bound(q, nq, t, 3);
      EXPECT_LE(lb1, d * (1 + 1e-9) + 1e-12 * scale) << "scale " << scale << " trial " << trial;
      EXPECT_LE(lb2, d * (1 + 1e-9) + 1e-12 * scale) << "scale " << scale << " trial " << trial;
    }
  EXPECT_EQ(beside, 6000);
}

// Elements of a 3D scene (every w = 0, as a shadow's objects mostly are): a triangle's
// normal space holds only its 3D normal and w, so the other element's vertices project
// onto one line there and the projected hull is a degenerate triangle, the case where a
// closest-point routine's region tests are decided by rounding. The pair below (a cloth's
// triangle against a sphere's, from the cloth on the held sphere) is one where the bound
// came out 0.017 against a distance of 0.0093; the random pairs are small triangles near
// each other, many crossing the other's plane.
TEST(PhysicsWorld, TheElementLowerBoundNeverExceedsTheDistanceInA3DScene) {
  const dvec4 a[3] = {{-0x1.4cb8d8f5ec957p-5, -0x1.63503260d9ecbp-6, -0x1.4492b55b94a9ep-2, 0},
                      {-0x1.d1dd24458856cp-6, -0x1.263b8322915d7p-6, -0x1.398c102e43c64p-2, 0},
                      {-0x1.20efa3ff8f45ap-5, -0x1.5b82838a5b284p-9, -0x1.391bd2f38674dp-2, 0}};
  const dvec4 b[3] = {{-0x1.dd184ae8244b7p-5, 0x1.cde22b0b6964cp-6, -0x1.2bd93a38db4d5p-2, 0},
                      {0x1.a5b67d1d3f541p-18, -0x1.3e3cf29edb14dp-10, -0x1.33337e85fb872p-2, 0},
                      {-0x1.df6746bb5ce4dp-5, -0x1.3e3e67c3c8c2p-10, -0x1.2d4cb02bf71f7p-2, 0}};
  const double dab = triangle_triangle_distance(&a[0].x, &a[1].x, &a[2].x, &b[0].x, &b[1].x, &b[2].x, 4);
  EXPECT_NEAR(dab, 0.00931, 1e-5);
  EXPECT_LE(World::element_lower_bound(a, 3, b, 3), dab);
  EXPECT_LE(World::element_lower_bound(b, 3, a, 3), dab);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  auto rnd3 = [&] { return dvec4(u(rng), u(rng), u(rng), 0); };
  size_t close = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const dvec4 c = rnd3();
    const dvec4 t[3] = {c + 0.03 * rnd3(), c + 0.03 * rnd3(), c + 0.03 * rnd3()};
    const dvec4 o = c + 0.04 * rnd3();
    const dvec4 q[3] = {o + 0.03 * rnd3(), o + 0.03 * rnd3(), o + 0.03 * rnd3()};
    const double d = triangle_triangle_distance(&t[0].x, &t[1].x, &t[2].x, &q[0].x, &q[1].x, &q[2].x, 4);
    close += d < 0.01;
    EXPECT_LE(World::element_lower_bound(t, 3, q, 3), d * (1 + 1e-9) + 1e-15) << "trial " << trial;
    EXPECT_LE(World::element_lower_bound(q, 3, t, 3), d * (1 + 1e-9) + 1e-15) << "trial " << trial;
    EXPECT_LE(World::element_lower_bound(t, 3, q, 2),
              segment_triangle_distance(&q[0].x, &q[1].x, &t[0].x, &t[1].x, &t[2].x, 4) * (1 + 1e-9) + 1e-15)
        << "trial " << trial;
  }
  EXPECT_GT(close, 2000u);
}

}  // namespace
}  // namespace sb::core::physics
