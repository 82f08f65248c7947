// The pair cache's certificates against brute force: bodies moved at random (large common
// translations, so that frames and budgets matter, and small deformations), and after
// every step every pair of elements that comes within the floor at some instant must be
// among the safety pass's uncertified pairs, and every pair closer than its avoidance
// distance at the step's end among the contact sweep's candidates.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "core/physics/pair_cache.h"
#include "core/proximity.h"
#include "brute_force.h"
#include "meshes.h"

namespace sb::core::physics {
namespace {

using namespace test;

using glm::dvec4;
using Positions = PairCache::Positions;


// The cheap bound of elements sharing a vertex against every feature the contact sweep may
// test for them, by brute force: when it shows what it is asked to show, never above the
// least of them; and for elements sharing one vertex in a common 3-space (a cloth's fan
// about a vertex, bent a little) asked to show 0.9 of it, it shows that for most.
// Triangles sharing one or two vertices, a segment and a triangle, two segments; R^3, R^4.
TEST(PhysicsPairCache, TheBoundOfElementsSharingAVertexNeverExceedsTheirFeatures) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(-1, 1);
  auto brute = [](const Positions& p, const PairCache::Elem& A, const PairCache::Elem& B) {
    auto in = [](const PairCache::Elem& E, uint32_t q) { return std::find(E.v, E.v + E.n, q) != E.v + E.n; };
    auto vertex_elem = [&](uint32_t q, const PairCache::Elem& E) {
      return E.n == 3 ? closest_point_triangle(&p[q].x, &p[E.v[0]].x, &p[E.v[1]].x, &p[E.v[2]].x, 4).distance
                      : closest_point_segment(&p[q].x, &p[E.v[0]].x, &p[E.v[1]].x, 4).distance;
    };
    double d = std::numeric_limits<double>::infinity();
    for (uint8_t k = 0; k < A.n; ++k)
      if (!in(B, A.v[k])) d = std::min(d, vertex_elem(A.v[k], B));
    for (uint8_t k = 0; k < B.n; ++k)
      if (!in(A, B.v[k])) d = std::min(d, vertex_elem(B.v[k], A));
    for (uint8_t i = 0; i < (A.n == 3 ? 3 : 1); ++i)
      for (uint8_t j = 0; j < (B.n == 3 ? 3 : 1); ++j) {
        const uint32_t a0 = A.v[i], a1 = A.v[(i + 1) % A.n], b0 = B.v[j], b1 = B.v[(j + 1) % B.n];
        if (a0 == b0 || a0 == b1 || a1 == b0 || a1 == b1) continue;
        d = std::min(d, closest_points_segment_segment(&p[a0].x, &p[a1].x, &p[b0].x, &p[b1].x, 4).distance);
      }
    return d;
  };
  int shown = 0, flat_one = 0;
  for (int k = 0; k < 4000; ++k) {
    const bool flat = k % 2 == 0;  // in the 3-space w = 0, a fan about vertex 0 bent a little
    Positions p(5);
    for (int q = 0; q < 5; ++q) {
      if (flat) {
        const double a = 0.9 * q + 0.3 * u(rng), r = q == 0 ? 0.0 : 1.0 + 0.2 * u(rng);
        p[q] = dvec4(r * std::cos(a), 0.15 * r * u(rng), r * std::sin(a), 0);
      } else {
        p[q] = dvec4(u(rng), u(rng), u(rng), u(rng));
      }
    }
    PairCache::Elem A, B;
    switch (k % 8 / 2) {
      case 0: A = {{0, 1, 2}, 3, 0}, B = {{0, 3, 4}, 3, 0}; break;  // one vertex
      case 1: A = {{0, 1, 2}, 3, 0}, B = {{2, 0, 3}, 3, 0}; break;  // an edge
      case 2: A = {{1, 0, 2}, 3, 0}, B = {{0, 3, 0}, 2, 0}; break;  // a triangle and a segment
      default: A = {{0, 1, 0}, 2, 0}, B = {{3, 0, 0}, 2, 0}; break;  // two segments
    }
    const double d = brute(p, A, B);
    for (double want : {0.0, 0.5 * d, 0.999 * d, d, 2 * d, std::numeric_limits<double>::infinity()}) {
      if (const double lb = PairCache::adjacent_feature_bound(p, A, B, want); lb >= want) {
        EXPECT_LE(lb, d * (1 + 1e-12) + 1e-15) << "case " << k << " want " << want / d;
      }
    }
    if (flat && k % 8 / 2 != 1) {
      ++flat_one;
      if (PairCache::adjacent_feature_bound(p, A, B, 0.9 * d) >= 0.9 * d) ++shown;
    }
  }
  EXPECT_GE(shown, flat_one * 3 / 4);  // close to the features for a cloth that does not cross itself
}

TEST(PhysicsPairCache, EveryPairThatComesCloseIsReported) {
  const double delta = 0.02;
  Scene sc(delta);
  const Surface cloth = test::cloth_grid(10, 0.5, dvec4(-0.25, 0.0, -0.25, 0));
  sc.add(cloth, true, true, 0.3 * 0.5 / 9);
  sc.add(test::sphere(4, 8, 0.1, dvec4(0, 0.2, 0, 0)), true, false, delta);
  sc.add(test::ribbon(24, 1, 0.12, 0.06, dvec4(0.1, -0.1, 0, 0), dvec4(1, 0, 0, 0), dvec4(0, 0, 0, 1), dvec4(0, 0, 1, 0)),
         false, false, delta);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  size_t close_seen = 0;
  dvec4 drift[2] = {dvec4(0), dvec4(0)};
  for (int step = 0; step < 200; ++step) {
    const Positions x0 = sc.x;
    Positions x = x0;
    // Each movable body: a common translation (the sphere swings through the cloth and
    // back, the cloth slides) plus a small jitter per vertex; at most delta / 2 a vertex.
    for (int b = 0; b < 2; ++b) {
      for (int k = 0; k < 4; ++k) drift[b][k] = std::clamp(0.9 * drift[b][k] + 0.002 * u(rng), -0.006, 0.006);
      const dvec4 sweep = b == 1 ? dvec4(0, -0.004 * std::cos(step * 0.03), 0, 0.001 * std::sin(step * 0.05)) : dvec4(0);
      for (uint32_t i = sc.body_first[b]; i < sc.body_first[b] + sc.body_count[b]; ++i)
        x[i] += drift[b] + sweep + 0.0005 * dvec4(u(rng), u(rng), u(rng), u(rng));
    }
    sc.x = x;
    check_step(sc, x0, x, step, close_seen);
    if (HasFatalFailure()) return;
    sc.cache.commit();
  }
  // The scene really exercised the cache: close pairs happened and lists were rebuilt.
  EXPECT_GT(close_seen, 10u);
  EXPECT_GT(sc.cache.rebuilds(), 2u);
}

// A cloth large enough to be cut into several frames (patches) folds onto itself and
// back while it turns in R^4 and drifts, with a seeded jitter per vertex: its patches move
// relative to each other (the frames' drift and each element's motion off its frame are
// what the budgets count), and its halves come within the floor of each other.
TEST(PhysicsPairCache, AFoldingClothCutIntoFramesReportsEveryClosePair) {
  for (uint64_t seed : {11u, 12u}) {
    const double delta = 0.03;
    Scene sc(delta);
    const int n = 12;  // 144 vertices: two frames
    const double size = 0.3;
    const Surface cloth = test::cloth_grid(n, size, dvec4(-0.15, 0.0, -0.15, 0));
    sc.add(cloth, true, true, 0.3 * size / (n - 1));
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    const double fold_rate = 0.09 + 0.005 * u(rng), turn_rate = 0.008 + 0.004 * u(rng);
    size_t close_seen = 0;
    double theta = 0;
    for (int step = 0; step < 45; ++step) {
      const Positions x0 = sc.x;
      // Fold the half x > 0 about the line x = 0 (in the (x, y) plane) over the other
      // half, to 0.05 rad short of flat, and back; turn everything in the (y, w) plane. A
      // vertex moves at most about delta / 2 a step.
      theta = step < 35 ? std::min(M_PI - 0.05, theta + fold_rate) : theta - fold_rate;
      const double phi = turn_rate * step;
      Positions x = x0;
      for (size_t i = 0; i < x.size(); ++i) {
        dvec4 p = cloth.positions[i];
        if (p.x > 0) p = dvec4(p.x * std::cos(theta), p.y + p.x * std::sin(theta), p.z, p.w);
        p = dvec4(p.x, p.y * std::cos(phi) - p.w * std::sin(phi), p.z, p.y * std::sin(phi) + p.w * std::cos(phi));
        x[i] = p + dvec4(0.001 * step, 0, 0, 0) + 0.0003 * dvec4(u(rng), u(rng), u(rng), u(rng));
      }
      sc.x = x;
      check_step(sc, x0, x, step, close_seen);
      if (HasFatalFailure()) return;
      sc.cache.commit();
    }
    EXPECT_GT(close_seen, 20u) << "seed " << seed;
    RecordProperty("close_" + std::to_string(seed), std::to_string(close_seen) + " rebuilds " + std::to_string(sc.cache.rebuilds()));
    EXPECT_GT(sc.cache.rebuilds(), 2u) << "seed " << seed;
  }
}

// Patches that turn: a 16 x 16 cloth (four patches, cut along the fold line and across it)
// folds its half x > 0 onto the other half and back while everything spins in two planes
// of R^4 at once and drifts, with a seeded jitter per vertex. Each patch moves nearly
// rigidly, so the frames' fitted rotations carry most of the motion; the pairs across the
// fold (different patches) come within the floor of each other, and only the frames'
// drift bounds (the poses' disagreement, D) stand between them and a wrong certificate.
TEST(PhysicsPairCache, PatchesThatTurnAndFoldReportEveryClosePair) {
  for (uint64_t seed : {21u}) {
    const double delta = 0.03;
    Scene sc(delta);
    const int n = 16;
    const double size = 0.3;
    const Surface cloth = test::cloth_grid(n, size, dvec4(-0.15, 0.0, -0.15, 0));
    sc.add(cloth, true, true, 0.3 * size / (n - 1));
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    const double fold_rate = 0.09 + 0.005 * u(rng), spin_xw = 0.02 + 0.005 * u(rng), spin_yz = 0.012 + 0.004 * u(rng);
    size_t close_seen = 0;
    double theta = 0;
    for (int step = 0; step < 46; ++step) {
      const Positions x0 = sc.x;
      theta = step < 40 ? std::min(M_PI - 0.03, theta + fold_rate) : theta - fold_rate;
      const double a = spin_xw * step, b = spin_yz * step;
      Positions x = x0;
      for (size_t i = 0; i < x.size(); ++i) {
        dvec4 p = cloth.positions[i];
        if (p.x > 0) p = dvec4(p.x * std::cos(theta), p.y + p.x * std::sin(theta), p.z, p.w);
        p = dvec4(p.x * std::cos(a) - p.w * std::sin(a), p.y, p.z, p.x * std::sin(a) + p.w * std::cos(a));
        p = dvec4(p.x, p.y * std::cos(b) - p.z * std::sin(b), p.y * std::sin(b) + p.z * std::cos(b), p.w);
        x[i] = p + dvec4(0.002 * step, 0, 0.001 * step, 0) + 0.0002 * dvec4(u(rng), u(rng), u(rng), u(rng));
      }
      sc.x = x;
      if (step < 20) {  // the fold still wide open (no pair near its threshold): the cache only
        (void)sc.cache.contact_pairs(x0, x);
        (void)sc.cache.uncertified(x0, x);
      } else {
        check_step(sc, x0, x, step, close_seen);
        if (HasFatalFailure()) return;
      }
      sc.cache.commit();
    }
    EXPECT_GT(close_seen, 20u) << "seed " << seed;
  }
}

// A cloth turning as one (in two planes of R^4 at once, and drifting) keeps its list and
// its budgets: its patches' rotations follow the turn, so no element moves off its patch
// and, once the pairs listed with loose bounds have had their exact distances (the first
// steps), no pair needs a look (frames that only translated would see every patch's rim
// move by its radius times the angle, and rebuild every few steps).
TEST(PhysicsPairCache, AClothTurningAsOneKeepsItsListAndVisitsNoPair) {
  const double delta = 0.01;
  Scene sc(delta);
  const int n = 24;  // 576 vertices: nine patches
  const double size = 0.4;
  const Surface cloth = test::cloth_grid(n, size, dvec4(-0.2, 0.0, -0.2, 0));
  sc.add(cloth, true, true, 0.3 * size / (n - 1));
  uint64_t visited_early = 0;
  for (int step = 0; step < 80; ++step) {
    const Positions x0 = sc.x;
    const double a = 0.012 * (step + 1), b = 0.007 * (step + 1);
    Positions x = x0;
    for (size_t i = 0; i < x.size(); ++i) {
      dvec4 p = cloth.positions[i];
      p = dvec4(p.x * std::cos(a) - p.w * std::sin(a), p.y, p.z, p.x * std::sin(a) + p.w * std::cos(a));
      p = dvec4(p.x, p.y * std::cos(b) - p.z * std::sin(b), p.y * std::sin(b) + p.z * std::cos(b), p.w);
      x[i] = p + dvec4(0.001 * (step + 1), 0.002 * (step + 1), 0, 0);
    }
    sc.x = x;
    (void)sc.cache.contact_pairs(x0, x);
    (void)sc.cache.uncertified(x0, x);
    ASSERT_TRUE(sc.cache.covers());
    sc.cache.commit();
    if (step == 20) visited_early = sc.cache.counters().visited;
  }
  EXPECT_EQ(sc.cache.rebuilds(), 1u);
  EXPECT_EQ(sc.cache.counters().visited, visited_early);
}

// One cloth body of two parallel n x n sheets kSheetSize wide, the second `gap` above the
// first (its vertices numbered after the first's, in the same order).
constexpr double kSheetSize = 0.3;
Surface two_sheets(int n, double gap) {
  Surface two = test::cloth_grid(n, kSheetSize, dvec4(-0.15, 0.0, -0.15, 0));
  const uint32_t nv = uint32_t(two.positions.size());
  const size_t nt = two.triangles.size();
  for (uint32_t i = 0; i < nv; ++i) two.positions.push_back(two.positions[i] + dvec4(0, gap, 0, 0));
  for (size_t t = 0; t < nt; ++t) two.triangles.push_back(two.triangles[t] + glm::u32vec3(nv));
  return two;
}

// Vertices that leave their patches: one cloth body of two parallel 16 x 16 sheets 0.058
// apart (farther than the list's reach G, so no pair across them is listed at its
// rebuild), everything still but for one vertex of each sheet, one above the other, moving
// towards each other 0.0018 a step until they nearly touch. Each leaves its skin (h =
// delta / 2) every eight steps or so while the patches' poses hold, so the list is kept by
// local re-references (the vertex's reference point taken afresh), and the pairs between
// the two spikes' elements must be listed by them: the brute force fails if a
// re-reference does not add them (the list's slack, 2h + W, is less than the two
// vertices' approach).
TEST(PhysicsPairCache, VerticesLeavingTheirPatchesGetTheirNewPairsListed) {
  const double delta = 0.03, gap = 0.058;
  Scene sc(delta);
  const int n = 16;
  const Surface two = two_sheets(n, gap);
  const uint32_t nv = uint32_t(two.positions.size() / 2);
  sc.add(two, true, true, 0.3 * kSheetSize / (n - 1));
  const uint32_t low = uint32_t(7 * n + 7), high = low + nv;  // an interior vertex of each sheet
  size_t close_seen = 0;
  for (int step = 0; step < 16; ++step) {
    const Positions x0 = sc.x;
    Positions x = x0;
    x[low].y += 0.0018;
    x[high].y -= 0.0018;
    sc.x = x;
    check_step(sc, x0, x, step, close_seen);
    if (HasFatalFailure()) return;
    sc.cache.commit();
  }
  EXPECT_LT(glm::length(sc.x[high] - sc.x[low]), 0.25 * 0.3 * kSheetSize / (n - 1));
  EXPECT_GT(close_seen, 0u);
  EXPECT_GT(sc.cache.rereferences(), 0u);
  EXPECT_EQ(sc.cache.rebuilds(), 1u);
}

// A spike after a rebuild at other positions: two sheets of one cloth start 0.1 apart, the
// upper one comes down to 0.032 in one step (beyond the list's reach inside a patch, and a
// patch holds both sheets), and a new thickness rebuilds the list there; then one vertex of
// the lower sheet rises towards the upper one by local re-references alone, which must
// match its elements against the unmoved elements' boxes at the new reference (those of
// the first rebuild lie 0.068 too far, and the pairs go unlisted).
TEST(PhysicsPairCache, AVertexLeavingItsPatchAfterARebuildGetsItsNewPairsListed) {
  const double delta = 0.03, gap = 0.032, start = 0.1;
  Scene sc(delta);
  const int n = 16;
  const Surface two = two_sheets(n, start);
  const uint32_t nv = uint32_t(two.positions.size() / 2);
  sc.add(two, true, true, 0.3 * kSheetSize / (n - 1));
  const uint32_t low = uint32_t(7 * n + 7);
  size_t close_seen = 0;
  uint64_t rebuilt = 0;
  for (int step = 0; step < 19; ++step) {
    const Positions x0 = sc.x;
    Positions x = x0;
    if (step == 1) {
      for (uint32_t i = nv; i < 2 * nv; ++i) x[i].y -= start - gap;
    } else if (step == 2) {
      sc.cache.set_thickness(1.05 * delta);
    } else if (step > 2) {
      x[low].y += 0.0018;
    }
    sc.x = x;
    check_step(sc, x0, x, step, close_seen);
    if (HasFatalFailure()) return;
    sc.cache.commit();
    if (step == 2) rebuilt = sc.cache.rebuilds();
  }
  EXPECT_LT(gap - sc.x[low].y, 0.3 * kSheetSize / (n - 1));  // within its avoidance distance at the end
  EXPECT_GT(sc.cache.rereferences(), 0u);
  EXPECT_EQ(sc.cache.rebuilds(), rebuilt);  // its pairs came from re-references
}

// One triangle in the plane w = 0 (legs 0.1 along x and z).
Surface one_triangle() {
  Surface tri;
  tri.positions = {dvec4(0, 0, 0, 0), dvec4(0.1, 0, 0, 0), dvec4(0, 0, 0.1, 0)};
  tri.triangles = {{0, 1, 2}};
  return tri;
}

// A pair that starts within a quarter of its threshold of it is watched (looked at every
// scan, outside the budgets); moved apart, it rejoins the budgets (its frame pair's share
// cut to its slack), and moved back it must be reported again before the list's drift
// allowance would force a rebuild: two single triangles, parallel, 0.07 apart in w.
TEST(PhysicsPairCache, AWatchedPairThatRejoinsTheBudgetsIsStillReported) {
  const double delta = 0.04;
  Scene sc(delta);
  Surface tri = one_triangle();
  sc.add(tri, true, false, delta);
  for (auto& q : tri.positions) q.w = 0.07;
  sc.add(tri, true, false, delta);
  size_t close_seen = 0, reported = 0;
  for (int step = 0; step < 40; ++step) {
    const Positions x0 = sc.x;
    Positions x = x0;
    const double dw = step < 8 ? 0.003 : -0.003;  // apart for 8 steps, then back
    for (uint32_t i = 3; i < 6; ++i) x[i].w += dw;
    sc.x = x;
    check_step(sc, x0, x, step, close_seen);
    if (HasFatalFailure()) return;
    if (x[3].w < delta) reported += sc.cache.contact_pairs(x0, x).size();
    sc.cache.commit();
    if (x[3].w < 0.008) break;
  }
  EXPECT_GT(reported, 0u);
  EXPECT_GT(close_seen, 0u);
}

// A watched pair is certified by its own trigger (its elements' S and its frame pair's D
// within their shares of its slack) and looked at once any of the three grows past its
// share. Each case starts a pair 0.2 x its avoidance distance above its threshold (so it is
// watched, with nothing else near: no budget of its elements or frames goes hot) and lets
// only one of the three grow until the pair is within its avoidance distance, which the
// brute force must then see among the candidates. S of the lower or the upper element: one
// cloth of two parallel sheets (its own pairs across them; its skin, 0.35 x the thickness,
// wide enough that the list holds throughout), one vertex of one sheet moving towards the
// other. D: two single triangles (bodies) parallel in w, one translating towards the other.
TEST(PhysicsPairCache, AWatchedPairIsLookedAtWhenItsElementsOrFramesMove) {
  for (int which : {0, 1}) {  // the moving vertex: of the lower sheet (S_a), of the upper (S_b)
    SCOPED_TRACE(which ? "S of the upper element" : "S of the lower element");
    const int n = 16;
    const double self_delta = 0.1 * kSheetSize / (n - 1), gap = 1.5 * self_delta + 0.2 * self_delta;
    Scene sc(4 * self_delta);
    const Surface two = two_sheets(n, gap);
    const uint32_t nv = uint32_t(two.positions.size() / 2);
    sc.add(two, true, true, self_delta);
    const uint32_t moving = uint32_t(7 * n + 7) + (which ? nv : 0), opposite = which ? moving - nv : moving + nv;
    size_t close_seen = 0, near_steps = 0;
    for (int step = 0; step < 20; ++step) {
      const Positions x0 = sc.x;
      Positions x = x0;
      x[moving].y += (which ? -1 : 1) * 0.05 * self_delta;
      sc.x = x;
      check_step(sc, x0, x, step, close_seen);
      if (HasFatalFailure()) return;
      sc.cache.commit();
      if (std::fabs(x[moving].y - x[opposite].y) < self_delta) ++near_steps;
    }
    EXPECT_GT(near_steps, 2u) << "case " << which;
    EXPECT_EQ(sc.cache.rebuilds(), 1u) << "case " << which;
    EXPECT_EQ(sc.cache.rereferences(), 0u) << "case " << which;
  }
  {
    SCOPED_TRACE("D of the frame pair");
    const double delta = 0.04;
    Scene sc(delta);
    Surface tri = one_triangle();
    sc.add(tri, true, false, delta);
    for (auto& q : tri.positions) q.w = 1.7 * delta;
    sc.add(tri, true, false, delta);
    size_t close_seen = 0, near_steps = 0;
    for (int step = 0; step < 20; ++step) {
      const Positions x0 = sc.x;
      Positions x = x0;
      for (uint32_t i = 3; i < 6; ++i) x[i].w -= 0.05 * delta;
      sc.x = x;
      check_step(sc, x0, x, step, close_seen);
      if (HasFatalFailure()) return;
      sc.cache.commit();
      if (x[3].w < delta) ++near_steps;
    }
    EXPECT_GT(near_steps, 2u);
    EXPECT_EQ(sc.cache.rebuilds(), 1u);
  }
}

// A later scan of a step keeps the first scan's maps of the frames and takes again only
// what the vertices moved since (the sweep's pushes) change: their elements' S and their
// skins. One cloth of two parallel sheets, scanned twice in each step, first unmoved, then
// with one vertex of the upper sheet pushed down towards the lower one: 0.9 x the avoidance
// distance from 1.7 x it, within its skin (its elements' S must grow, or the pairs stay
// certified by their triggers); and, the sheets far apart (no pair across them listed), a
// vertex of each pushed within the avoidance distance of the other, out of their skins (the
// list must be re-referenced or rebuilt, or the pairs stay unlisted).
TEST(PhysicsPairCache, ALaterScanOfAStepSeesWhatThePushesMoved) {
  for (int far : {0, 1}) {
    SCOPED_TRACE(far ? "out of the skins" : "within the skins");
    const int n = 16;
    const double self_delta = 0.1 * kSheetSize / (n - 1);
    const double gap = far ? 20 * self_delta : 1.7 * self_delta;
    Scene sc(4 * self_delta);
    const Surface two = two_sheets(n, gap);
    const uint32_t nv = uint32_t(two.positions.size() / 2);
    sc.add(two, true, true, self_delta);
    const uint32_t low = uint32_t(7 * n + 7), high = low + nv;
    size_t close_seen = 0;
    for (int step = 0; step < 3; ++step) {
      const Positions x0 = sc.x;
      check_step(sc, x0, x0, step, close_seen);
      if (HasFatalFailure()) return;
      if (step == 2) {
        Positions x = x0;
        if (far) {
          x[low].y += 0.5 * (gap - 0.8 * self_delta);
          x[high].y -= 0.5 * (gap - 0.8 * self_delta);
        } else {
          x[high].y -= 0.9 * self_delta;
        }
        sc.x = x;
        check_step(sc, x0, x, step, close_seen);
        if (HasFatalFailure()) return;
      }
      sc.cache.commit();
    }
    EXPECT_LT(std::fabs(sc.x[high].y - sc.x[low].y), self_delta);
  }
}

}  // namespace
}  // namespace sb::core::physics
