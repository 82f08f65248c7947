// Adversarial checks of the pair cache's certificates against brute force (exact 4D
// distances over every pair): shapes and motions chosen to sit on the edges of its
// arguments (docs/PHYSICS.md) rather than in their comfortable middle. After every step,
// every pair that comes within its floor (delta_pair / 4) at a sampled instant must be
// among the safety pass's uncertified pairs, and every pair closer than its avoidance
// distance at the step's end among the contact sweep's candidates.
#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "core/physics/body_bvh.h"
#include "core/physics/pair_cache.h"
#include "core/physics/world.h"
#include "core/proximity.h"
#include "brute_force.h"
#include "meshes.h"

namespace sb::core::physics {
namespace {

using namespace test;

using glm::dvec4;
using Positions = PairCache::Positions;


// A rotation by angle a in the plane of coordinates i, j about centre c.
dvec4 turn(const dvec4& p, const dvec4& c, int i, int j, double a) {
  dvec4 q = p - c;
  const double qi = q[i], qj = q[j];
  q[i] = qi * std::cos(a) - qj * std::sin(a);
  q[j] = qi * std::sin(a) + qj * std::cos(a);
  return c + q;
}

// One self-colliding body of two layers (a lined garment: two sheets, not joined), each
// layer one patch, facing each other 0.06 apart across a direction tilted 45 degrees in
// (x, w), so that their boxes overlap and the frames' gap bound is 0: only the finer drift
// test (the projections on the line between the patches' centres, less the skin 2h and
// the contact threshold) keeps the list while one layer slides straight onto the other.
// The layers' pairs start unlisted (farther than G); the test holds only while the finer
// test keeps its "2h + threshold" (without it the list is kept until the layers touch);
// laid flat instead (boxes apart), only while the frames' gap allowance keeps it.
TEST(PhysicsCertificate, TwoLayersOfOneClothSlidingTogetherAcrossTiltedPatches) {
  for (uint64_t seed : {31u, 32u, 33u}) {
    // The last seed lays the layers flat, facing across w: their boxes apart, the frames'
    // gap bound (less 2h + threshold) is what keeps the list.
    const bool tilted = seed != 33u;
    const double delta = 0.01, sd = 0.01, gap = 0.06;
    Scene sc(delta);
    // Patched end to end along x (the longest axis: the median split parts the layers),
    // then laid face to face.
    Surface two;
    const Surface a = test::cloth_grid(8, 0.1, dvec4(0)), b = test::cloth_grid(8, 0.1, dvec4(0.5, 0, 0, 0));
    two.positions = a.positions;
    two.positions.insert(two.positions.end(), b.positions.begin(), b.positions.end());
    two.triangles = a.triangles;
    for (auto t : b.triangles) two.triangles.push_back(t + glm::u32vec3(uint32_t(a.positions.size())));
    sc.add(two, true, true, sd);
    const dvec4 e1 = tilted ? dvec4(1, 0, 0, 1) / std::sqrt(2.0) : dvec4(1, 0, 0, 0);
    const dvec4 nu = tilted ? dvec4(1, 0, 0, -1) / std::sqrt(2.0) : dvec4(0, 0, 0, 1);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    const dvec4 origin(0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng));
    for (size_t i = 0; i < sc.x.size(); ++i) {
      const dvec4 p = i < a.positions.size() ? a.positions[i] : b.positions[i - a.positions.size()] - dvec4(0.5, 0, 0, 0);
      sc.x[i] = origin + p.x * e1 + dvec4(0, 0, p.z, 0) + (i < a.positions.size() ? 0.0 : gap) * nu;
    }
    const double rate = 0.0028 + 0.0004 * u(rng);
    size_t close_seen = 0;
    for (int step = 0; step < 40; ++step) {
      const Positions x0 = sc.x;
      Positions x = x0;
      for (size_t i = 0; i < a.positions.size(); ++i) x[i] += rate * nu + 0.00005 * dvec4(u(rng), u(rng), u(rng), u(rng));
      sc.x = x;
      check_step(sc, x0, x, step, close_seen);
      if (HasFatalFailure()) return;
      sc.cache.commit();
      if (glm::dot(x[a.positions.size()] - x[0], nu) < 0.0012) break;  // well inside the floor
    }
    EXPECT_GT(close_seen, 10u) << "seed " << seed;
  }
}


// A rigid body spinning at its contact with a cloth, at large coordinates: a sphere rolls
// a fraction of delta above a 2-patch cloth (everything 1e4 from the origin, where
// rounding is 1e-12 of a coordinate), turning about its centre in the (x, y) and (z, w)
// planes by a seeded angle each step on either side of the rate at which the fitted
// rotation gives way to translation (blend loss theta^2 / 8 against half of kUMax: about
// 0.2 rad), while the cloth slides under it and ripples and the gap breathes between
// 0.1 delta and 2 delta. Its surface sweeps past the cloth at about theta r = delta a
// step while its centre stays put: the budgets' rotation terms (|R_f - R_g| r, the blend
// inside the step) are what certify.
TEST(PhysicsCertificate, ASphereSpinningAtItsContactWithAClothAtLargeCoordinates) {
  for (uint64_t seed : {41u, 42u}) {
    const double delta = 0.02, r = 0.1;
    const dvec4 far(1e4, -1e4, 1e4, 1e4);
    Scene sc(delta);
    const Surface cloth = test::cloth_grid(12, 0.3, far + dvec4(-0.15, 0, -0.15, 0));
    sc.add(cloth, true, true, 0.3 * 0.3 / 11);
    const Surface ball = test::sphere(4, 8, r, far + dvec4(0, r + delta, 0, 0));
    sc.add(ball, true, false, delta);
    const uint32_t s0 = sc.body_first[1], sn = sc.body_count[1];
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    size_t close_seen = 0;
    double lift = delta;  // the sphere's lowest vertex above the cloth's plane
    for (int step = 0; step < 36; ++step) {
      const Positions x0 = sc.x;
      Positions x = x0;
      // The sphere rolls: it turns about its centre in the (x, y) plane (its surface passes
      // the cloth at theta r a step) and in (z, w), then is set so that its lowest vertex
      // is `lift` above the cloth's plane.
      dvec4 c(0);
      for (uint32_t i = s0; i < s0 + sn; ++i) c += x0[i];
      c /= double(sn);
      lift = delta * (1.05 + 0.95 * std::cos(0.4 * step + 0.5 * u(rng)));
      const double a = 0.2 + 0.08 * u(rng), b = 0.1 * u(rng);
      double low = 1e300;
      for (uint32_t i = s0; i < s0 + sn; ++i) {
        x[i] = turn(turn(x0[i], c, 0, 1, a), c, 2, 3, b);
        low = std::min(low, x[i].y);
      }
      for (uint32_t i = s0; i < s0 + sn; ++i) x[i].y += far.y + lift - low;
      // The cloth slides in x and ripples in y (a vertex moves at most about delta / 4).
      for (uint32_t i = 0; i < sc.body_count[0]; ++i) {
        const dvec4 p = cloth.positions[i] - far;
        x[i] = far + p + dvec4(0.002 * step, -0.003 * std::fabs(std::sin(9 * p.x + 0.3 * step) * std::sin(7 * p.z)), 0, 0) +
               0.0002 * dvec4(u(rng), u(rng), u(rng), u(rng));
        x[i].y = std::min(x[i].y, far.y);  // the ripple stays below the cloth's plane
      }
      sc.x = x;
      check_step(sc, x0, x, step, close_seen);
      if (HasFatalFailure()) return;
      sc.cache.commit();
    }
    EXPECT_GT(close_seen, 5u) << "seed " << seed;
  }
}

// A thickness raised between steps: the lists and budgets built for the old one must not
// certify what the new one needs (a sphere hovering 2 to 3 old deltas above a cloth, then
// the thickness tripled: its pairs are within the new avoidance distance).
TEST(PhysicsCertificate, ARaisedThicknessIsHonouredAtOnce) {
  for (uint64_t seed : {51u, 52u}) {
    const double delta = 0.01, r = 0.08;
    Scene sc(delta);
    const Surface cloth = test::cloth_grid(10, 0.3, dvec4(-0.15, 0, -0.15, 0));
    sc.add(cloth, true, true, 0.3 * 0.3 / 9);
    sc.add(test::sphere(4, 8, r, dvec4(0, r + 2.5 * delta, 0, 0)), true, false, delta);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    size_t close_seen = 0;
    for (int step = 0; step < 16; ++step) {
      if (step == 8) {  // tripled: the sphere now sits inside the avoidance distance
        sc.delta = 3 * delta;
        sc.cache.set_thickness(sc.delta);
      }
      const Positions x0 = sc.x;
      Positions x = x0;
      for (uint32_t i = 0; i < x.size(); ++i) x[i] += 0.0002 * dvec4(u(rng), u(rng), u(rng), u(rng));
      sc.x = x;
      check_step(sc, x0, x, step, close_seen);
      if (HasFatalFailure()) return;
      sc.cache.commit();
    }
  }
}

// Degenerate elements: a cloth whose rows 4 and 5 coincide (zero-area triangles between
// them) and whose column 3 lies 1e-9 from column 2 (slivers) folds onto itself across its
// two patches while it turns in (y, w), with a seeded jitter; its pairs' cheap bounds
// (closest points on degenerate triangles, fitted rotations of nearly collinear strips)
// must stay lower bounds.
TEST(PhysicsCertificate, AClothOfSliversAndZeroAreaTrianglesFoldsOntoItself) {
  for (uint64_t seed : {61u, 62u}) {
    const double delta = 0.03;
    Scene sc(delta);
    const int n = 12;
    const double size = 0.3;
    Surface cloth = test::cloth_grid(n, size, dvec4(-0.15, 0.0, -0.15, 0));
    for (int i = 0; i < n; ++i) {
      cloth.positions[5 * n + i].z = cloth.positions[4 * n + i].z;
      cloth.positions[i * n + 3].x = cloth.positions[i * n + 2].x + 1e-9;
    }
    sc.add(cloth, true, true, 0.3 * size / (n - 1));
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    const double fold_rate = 0.09 + 0.005 * u(rng), turn_rate = 0.01 + 0.004 * u(rng);
    size_t close_seen = 0;
    double theta = 0;
    for (int step = 0; step < 40; ++step) {
      const Positions x0 = sc.x;
      theta = std::min(M_PI - 0.04, theta + fold_rate);
      const double phi = turn_rate * step;
      Positions x = x0;
      for (size_t i = 0; i < x.size(); ++i) {
        dvec4 p = cloth.positions[i];
        if (p.x > 0) p = dvec4(p.x * std::cos(theta), p.y + p.x * std::sin(theta), p.z, p.w);
        x[i] = turn(p, dvec4(0), 1, 3, phi) + dvec4(0.001 * step, 0, 0, 0) + 0.0002 * dvec4(u(rng), u(rng), u(rng), u(rng));
      }
      sc.x = x;
      check_step(sc, x0, x, step, close_seen);
      if (HasFatalFailure()) return;
      sc.cache.commit();
    }
    EXPECT_GT(close_seen, 20u) << "seed " << seed;
  }
}

// Two cloths (separate bodies) 2.6 delta apart, parallel, closing by just under W (the
// drift the list between bodies allows) while each bulges toward the other by just under
// h (the skin): their pairs, unlisted at first only if G keeps room for 2h + W above the
// threshold, come well within delta.
TEST(PhysicsCertificate, TwoClothsClosingByTheirSkinAndDrift) {
  for (uint64_t seed : {71u, 72u}) {
    const double delta = 0.02;
    Scene sc(delta);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    const double gap = (2.6 + 0.05 * u(rng)) * delta;
    const Surface lower = test::cloth_grid(9, 0.2, dvec4(-0.1, 0, -0.1, 0));
    const Surface upper = test::cloth_grid(9, 0.2, dvec4(-0.1, gap, -0.1, 0));
    sc.add(lower, true, false, delta);
    sc.add(upper, true, false, delta);
    size_t close_seen = 0;
    const uint32_t nl = uint32_t(lower.positions.size());
    for (int step = 0; step < 12; ++step) {
      const Positions x0 = sc.x;
      Positions x = x0;
      // s: 0 -> 1 over steps 1..10: the upper cloth comes down 0.9 delta, and both bulge
      // 0.45 delta toward each other about their centres (a bump of radius 0.06).
      const double s = std::clamp((step - 1) / 9.0, 0.0, 1.0);
      for (uint32_t i = 0; i < x.size(); ++i) {
        const bool up = i >= nl;
        const dvec4 p = up ? upper.positions[i - nl] : lower.positions[i];
        const double rr = std::sqrt(p.x * p.x + p.z * p.z), bump = std::max(0.0, 1 - rr / 0.06);
        const double dy = (up ? -0.9 * delta * s : 0.0) + (up ? -1 : 1) * 0.45 * delta * s * bump;
        x[i] = p + dvec4(0, dy, 0, 0) + 1e-5 * dvec4(u(rng), u(rng), u(rng), u(rng));
      }
      sc.x = x;
      check_step(sc, x0, x, step, close_seen);
      if (HasFatalFailure()) return;
      sc.cache.commit();
    }
    // They did come within delta of each other (the contact sweep's concern).
    double least = 1e300;
    for (uint32_t a = 0; a < sc.elems.size(); ++a)
      for (uint32_t b = a + 1; b < sc.elems.size(); ++b)
        if (sc.elems[a].body != sc.elems[b].body) least = std::min(least, tri_distance(sc.x, sc.elems[a], sc.elems[b]));
    EXPECT_LT(least, delta) << "seed " << seed;
    RecordProperty("rebuilds_" + std::to_string(seed), std::to_string(sc.cache.rebuilds()));
  }
}

// The kept pairs' motion bounds at the extremes: |dM|_2 <= norm2_bound(dM) for matrices of
// rank 1 to 4, condition up to 1e12 and entries from 1e-150 to 1e150 (the stretch of the
// top singular vector, found by power iteration, is a lower bound of |dM|_2), and
// element_motion covering the points of a ball far from the frame's origin (1e4).
TEST(PhysicsCertificate, KeptPairsMotionBoundsAtExtremeScales) {
  std::mt19937_64 rng(81);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> nd(0, 1);
  for (int trial = 0; trial < 400; ++trial) {
    const int rank = 1 + trial % 4;
    const double scale = std::pow(10.0, -150 + 300 * (0.5 + 0.5 * u(rng)));
    glm::dmat4 D(0.0);
    for (int r = 0; r < rank; ++r) {
      const dvec4 a(nd(rng), nd(rng), nd(rng), nd(rng)), b(nd(rng), nd(rng), nd(rng), nd(rng));
      const double s = r == 0 ? 1.0 : std::pow(10.0, -12 * (0.5 + 0.5 * u(rng)));
      D += glm::outerProduct(a, b) * s;
    }
    D *= scale;
    const double dm = KeptPairs::norm2_bound(D);
    dvec4 v(nd(rng), nd(rng), nd(rng), nd(rng));
    double stretch = 0;
    for (int it = 0; it < 60; ++it) {
      v = glm::normalize(glm::transpose(D) * (D * v / scale));
      if (!std::isfinite(v.x)) break;
      stretch = std::max(stretch, glm::length(D * v / scale) * scale);
    }
    ASSERT_LE(stretch, dm) << "trial " << trial;
    // A ball about o, far out, moved by D (as a change of carry) and a shift.
    const glm::dmat4 dM = D / scale * 1e-3;
    const double dmm = KeptPairs::norm2_bound(dM);
    const dvec4 o = 1e4 * dvec4(u(rng), u(rng), u(rng), u(rng)), dt = 1e-3 * dvec4(u(rng), u(rng), u(rng), u(rng));
    const double rho = 0.05 * (0.5 + 0.5 * u(rng));
    const double m = KeptPairs::element_motion(dM, dt, dmm, o, rho);
    for (int k = 0; k < 20; ++k) {
      const dvec4 p = o + rho * glm::normalize(dvec4(nd(rng), nd(rng), nd(rng), nd(rng)));
      ASSERT_LE(glm::length(dM * p + dt), m * (1 + 1e-12)) << "trial " << trial;
    }
  }
}

// The safety pass after the contact sweep moved things (its pushes): it must not reuse the
// pairs the sweep's last scan saw at other positions. Two cloths approach; each step the
// sweep scans a proposal, then its "pushes" bring the upper cloth delta lower than
// that proposal, and every pair within its floor at some instant of x0 -> x must be among
// the safety pass's uncertified pairs at x.
TEST(PhysicsCertificate, TheSafetyPassAfterPushesLooksAtTheNewPositions) {
  const double delta = 0.02;
  Scene sc(delta);
  const Surface lower = test::cloth_grid(9, 0.2, dvec4(-0.1, 0, -0.1, 0));
  const Surface upper = test::cloth_grid(9, 0.2, dvec4(-0.1, 1.2 * delta, -0.1, 0));
  sc.add(lower, true, false, delta);
  sc.add(upper, true, false, delta);
  const uint32_t nl = uint32_t(lower.positions.size());
  std::mt19937_64 rng(91);
  std::uniform_real_distribution<double> u(-1, 1);
  size_t close_seen = 0;
  for (int step = 0; step < 6; ++step) {
    const Positions x0 = sc.x;
    Positions xp = x0, x = x0;
    for (uint32_t i = nl; i < x.size(); ++i) {
      xp[i] += dvec4(0, -0.02 * delta, 0, 0) + 1e-5 * dvec4(u(rng), u(rng), u(rng), u(rng));
      x[i] = xp[i] + dvec4(0, -1.0 * delta * (step == 3), 0, 0);
    }
    (void)sc.cache.contact_pairs(x0, xp);
    const auto& unc = sc.cache.uncertified(x0, x);
    const std::set<std::pair<uint32_t, uint32_t>> open(unc.begin(), unc.end());
    for (uint32_t a = 0; a < sc.elems.size(); ++a)
      for (uint32_t b = a + 1; b < sc.elems.size(); ++b) {
        if (sc.elems[a].body == sc.elems[b].body) continue;
        if (std::min(tri_distance(x0, sc.elems[a], sc.elems[b]), tri_distance(x, sc.elems[a], sc.elems[b])) > 0.25 * delta) continue;
        ++close_seen;
        ASSERT_TRUE(open.count({a, b})) << "step " << step << ": pair " << a << "," << b << " certified";
      }
    if (step == 3) {
      sc.x = x0;  // the pass undid the step (as the world's would)
    } else {
      sc.x = x;
    }
    sc.cache.commit();
  }
  EXPECT_GT(close_seen, 0u);
}

// The safety pass over pairs of solid bodies, in the World: a rigid sphere wedged between
// a fixed floor and a fixed ceiling 0.6 delta farther apart than its diameter (all in the
// hyperplane w = 0, where a plate is a wall), pulled about by the hand within w = 0. No
// pose keeps both gaps at delta, so the contact sweep's pushes bounce it from one plate to
// the other and leave one gap short: what keeps the sphere out of the plates is the
// safety pass alone (without it the sphere sinks into the floor within ten steps), through the kept lists of both pairs (their
// keys, the partition of their entries, the entries a safety query scans). After every
// step, over every pair of triangles of different bodies, with exact 4D distances d0
// (step start) and d1 (end) and m the two bodies' largest vertex motions: d0 + d1 - m > 0
// (no passage during the step) and d1 >= min(delta / 4, d0), what the pass certifies or
// undoes; and the pass had to undo steps.
TEST(PhysicsCertificate, ARigidSphereWedgedBetweenFixedPlatesIsHeldByTheSafetyPass) {
  WorldParams wp;
  World w(wp);
  const double delta = wp.thickness, floor = 0.25 * delta, r = 0.1, gap = 0.3 * delta;
  auto plate = [](double y) {
    Surface s;
    s.positions = {dvec4(-0.5, y, -0.5, 0), dvec4(0.5, y, -0.5, 0), dvec4(-0.5, y, 0.5, 0), dvec4(0.5, y, 0.5, 0)};
    s.triangles = {{0, 1, 3}, {0, 3, 2}};
    return s;
  };
  BodyParams fixed, rigid;
  rigid.material = Material::Rigid;
  std::vector<std::pair<size_t, std::vector<glm::u32vec3>>> bodies;
  auto add = [&](const Surface& s, const BodyParams& p) { bodies.push_back({w.add_surface(s, p), s.triangles}); };
  add(plate(-r - gap), fixed);
  add(test::sphere(6, 10, r, dvec4(0)), rigid);
  add(plate(r + gap), fixed);
  std::mt19937_64 rng(4243);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<std::vector<dvec4>> prev;
  for (const auto& b : bodies) prev.push_back(w.positions(b.first));
  auto box_gap3 = [](const dvec4* p, const dvec4* q) {
    const dvec4 plo = glm::min(glm::min(p[0], p[1]), p[2]), phi = glm::max(glm::max(p[0], p[1]), p[2]);
    const dvec4 qlo = glm::min(glm::min(q[0], q[1]), q[2]), qhi = glm::max(glm::max(q[0], q[1]), q[2]);
    return glm::length(glm::max(glm::max(plo - qhi, qlo - phi), dvec4(0)));
  };
  uint32_t undone = 0;
  for (int step = 0; step < 200; ++step) {
    if (step % 10 == 0) {  // the hand pulls a random vertex towards a random point of w = 0
      const uint32_t v = uint32_t(rng() % w.positions(bodies[1].first).size());
      const dvec4 p = w.positions(bodies[1].first)[v];
      w.grab(bodies[1].first, v, p + 0.2 * dvec4(u(rng), u(rng), u(rng), 0), 2e3);
    }
    w.step();
    undone += w.stats().clamped;
    std::vector<double> motion;
    for (size_t a = 0; a < bodies.size(); ++a) {
      double m = 0;
      const auto& x = w.positions(bodies[a].first);
      for (size_t i = 0; i < x.size(); ++i) m = std::max(m, glm::length(x[i] - prev[a][i]));
      motion.push_back(m);
    }
    for (size_t a = 0; a < bodies.size(); ++a)
      for (size_t b = a + 1; b < bodies.size(); ++b) {
        const auto& xa = w.positions(bodies[a].first);
        const auto& xb = w.positions(bodies[b].first);
        const double m = motion[a] + motion[b];
        for (const auto& ta : bodies[a].second)
          for (const auto& tb : bodies[b].second) {
            const dvec4 A1[3] = {xa[ta[0]], xa[ta[1]], xa[ta[2]]}, B1[3] = {xb[tb[0]], xb[tb[1]], xb[tb[2]]};
            const dvec4 A0[3] = {prev[a][ta[0]], prev[a][ta[1]], prev[a][ta[2]]};
            const dvec4 B0[3] = {prev[b][tb[0]], prev[b][tb[1]], prev[b][tb[2]]};
            const double b1 = box_gap3(A1, B1), b0 = box_gap3(A0, B0);
            if (b1 >= std::min(floor, b0) && b0 + b1 - m > 0) continue;
            const double d1 = triangle_triangle_distance(&A1[0].x, &A1[1].x, &A1[2].x, &B1[0].x, &B1[1].x, &B1[2].x, 4);
            const double d0 = triangle_triangle_distance(&A0[0].x, &A0[1].x, &A0[2].x, &B0[0].x, &B0[1].x, &B0[2].x, 4);
            ASSERT_GT(d0 + d1 - m, 0) << "step " << step << ": bodies " << a << ", " << b << " may have met";
            ASSERT_GE(d1, std::min(floor, d0) * (1 - 1e-9)) << "step " << step << ": bodies " << a << ", " << b;
          }
      }
    for (size_t a = 0; a < bodies.size(); ++a) prev[a] = w.positions(bodies[a].first);
  }
  EXPECT_GT(undone, 0u);  // the sweep alone does not hold it
}

}  // namespace
}  // namespace sb::core::physics
