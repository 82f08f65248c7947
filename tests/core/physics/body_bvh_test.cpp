// The bodies' trees against brute force: two meshes, each in a frame of its own, at random
// poses (seeded) near each other; every pair of elements whose exact 4D distance is within
// d must be reported by the traversal (the first carried into the second's frame by the
// rigid motion between them, or both in one frame after a refit), at several distances.
#include <limits>
#include <map>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "core/physics/body_bvh.h"
#include "core/proximity.h"
#include "brute_force.h"
#include "meshes.h"

namespace sb::core::physics {
namespace {

using namespace test;

using glm::dmat4;
using glm::dvec4;

std::vector<dvec4> posed(const Mesh& m, const dmat4& R, const dvec4& c) {
  std::vector<dvec4> w(m.p.size());
  for (size_t i = 0; i < w.size(); ++i) w[i] = R * m.p[i] + c;
  return w;
}

// Checks one configuration: every pair within each d is reported. Returns the number of
// close pairs seen (so that the test can insist the poses were close enough to matter).
size_t check(const Mesh& ma, const Mesh& mb, const dmat4& Ra, const dvec4& ca, const dmat4& Rb, const dvec4& cb,
             bool refit_b) {
  const std::vector<dvec4> wa = posed(ma, Ra, ca), wb = posed(mb, Rb, cb);
  BodyBvh ta, tb;
  ta.build(boxes_of(ma.p, ma.t));
  BodyBvh::Carry c;
  if (refit_b) {
    // B deformable: its tree built at rest in its own frame, refitted at the world
    // positions; A's tree carried into the world by A's pose.
    tb.build(boxes_of(mb.p, mb.t));
    tb.refit(boxes_of(wb, mb.t));
    c.M = Ra;
    c.t = ca;
    c.identity = false;
  } else {
    // Both rigid: B carried into A's frame, R_A^T (R_B p + c_B - c_A).
    tb.build(boxes_of(mb.p, mb.t));
    c.M = glm::transpose(Ra) * Rb;
    c.t = glm::transpose(Ra) * (cb - ca);
    c.identity = false;
  }
  // Exact distances once (world boxes farther than the largest d cannot be within it).
  const double dmax = 0.08;
  const auto ba = boxes_of(wa, ma.t), bb = boxes_of(wb, mb.t);
  std::vector<std::pair<std::pair<uint32_t, uint32_t>, double>> near;
  for (uint32_t i = 0; i < ma.t.size(); ++i)
    for (uint32_t j = 0; j < mb.t.size(); ++j)
      if (box_gap(ba[i], bb[j]) <= dmax) near.push_back({{i, j}, tri_distance(wa, ma.t[i], wb, mb.t[j])});
  size_t close = 0;
  BodyBvh::Stack stack;
  for (double d : {0.0, 0.005, 0.02, dmax}) {
    std::set<std::pair<uint32_t, uint32_t>> got;
    if (refit_b) {
      BodyBvh::near_pairs(tb, ta, c, d, stack, [&](uint32_t j, uint32_t i) { got.insert({i, j}); });
    } else {
      BodyBvh::near_pairs(ta, tb, c, d, stack, [&](uint32_t i, uint32_t j) { got.insert({i, j}); });
    }
    for (const auto& [ij, dist] : near) {
      if (dist > d) continue;
      ++close;
      EXPECT_TRUE(got.count(ij)) << "pair " << ij.first << "," << ij.second << " at " << dist << " not reported within " << d;
    }
    // Pruning works: far fewer pairs than all of them at the small distances.
    if (d < 0.01) {
      EXPECT_LT(got.size(), ma.t.size() * mb.t.size() / 4);
    }
  }
  return close;
}

TEST(PhysicsBodyBvh, EveryPairWithinTheDistanceIsFound) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  const Mesh sphere = of(test::sphere(8, 12, 0.3, dvec4(0)));
  const Mesh ribbon = of(test::ribbon(40, 2, 0.15, 0.1, dvec4(0), dvec4(0, 1, 0, 0), dvec4(0, 0, 0, 1), dvec4(1, 0, 0, 0)));
  size_t close = 0;
  for (int trial = 0; trial < 24; ++trial) {
    const dmat4 Ra = random_rotation(rng), Rb = random_rotation(rng);
    // Far from the origin (rounding of the frames), the ribbon's centre within reach of
    // the sphere's surface so that many pairs are close.
    const dvec4 ca = dvec4(3, -2, 1, 5) + 0.1 * dvec4(u(rng), u(rng), u(rng), u(rng));
    const dvec4 dir = glm::normalize(dvec4(u(rng), u(rng), u(rng), u(rng)));
    const dvec4 cb = ca + (0.2 + 0.15 * u(rng)) * dir;
    close += check(sphere, ribbon, Ra, ca, Rb, cb, trial % 2 == 1);
  }
  EXPECT_GT(close, 200u);
}

TEST(PhysicsBodyBvh, RefitFollowsADeformedMesh) {
  // A cloth built flat, then bent and crumpled: the same tree with new boxes still finds
  // every close pair against a sphere in the world frame (identity carry).
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  ClothAndSphere scene;
  const Surface& cl = scene.cl;
  const Mesh& sphere = scene.sphere;
  BodyBvh &ts = scene.ts, &tc = scene.tc;
  size_t close = 0;
  for (int trial = 0; trial < 6; ++trial) {
    std::vector<dvec4> w = cl.positions;
    for (auto& p : w) {
      const double r2 = p.x * p.x + p.z * p.z;
      p.y = 0.26 - 0.8 * r2 + 0.01 * u(rng);
      p.w = 0.05 * u(rng) * trial / 6.0;
    }
    tc.refit(boxes_of(w, cl.triangles));
    BodyBvh::Stack stack;
    std::set<std::pair<uint32_t, uint32_t>> got;
    const double d = 0.015;
    BodyBvh::near_pairs(tc, ts, BodyBvh::Carry{}, d, stack, [&](uint32_t i, uint32_t j) { got.insert({i, j}); });
    for_pairs_within(w, cl.triangles, sphere.p, sphere.t, d, [&](uint32_t i, uint32_t j, double dist) {
      ++close;
      EXPECT_TRUE(got.count({i, j})) << "trial " << trial << ": pair " << i << "," << j << " at " << dist;
    });
  }
  EXPECT_GT(close, 20u);
}

// One box against a tree (a single element's re-listing): exactly the elements whose boxes
// lie within d of it are reported, each with its gap, at random query boxes about a sphere,
// and the least gap the query passed over is at most every other element's.
TEST(PhysicsBodyBvh, ABoxQueryReportsExactlyTheElementsWithinTheDistance) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1, 1);
  const Mesh sphere = of(test::sphere(8, 12, 0.3, dvec4(0)));
  const auto boxes = boxes_of(sphere.p, sphere.t);
  BodyBvh t;
  t.build(boxes);
  BodyBvh::Stack stack;
  size_t reported = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const dvec4 c = (0.3 + 0.05 * u(rng)) * glm::normalize(dvec4(u(rng), u(rng), u(rng), u(rng)));
    const dvec4 h = 0.05 * glm::abs(dvec4(u(rng), u(rng), u(rng), u(rng)));
    const BodyBvh::Box q{c - h, c + h};
    const double d = 0.05 * std::abs(u(rng));
    std::map<uint32_t, double> got;
    const double passed =
        t.near_box(q, d, stack, [&](uint32_t i, double g) { EXPECT_TRUE(got.emplace(i, g).second) << "twice: " << i; });
    EXPECT_GT(passed, d);
    double least = std::numeric_limits<double>::infinity();
    for (uint32_t i = 0; i < boxes.size(); ++i) {
      const double g = box_gap(boxes[i], q);
      if (g > d) {
        EXPECT_FALSE(got.count(i)) << "element " << i << " at " << g << " reported within " << d;
        least = std::min(least, g);
        continue;
      }
      ASSERT_TRUE(got.count(i)) << "element " << i << " at " << g << " not reported within " << d;
      EXPECT_EQ(got[i], g);
    }
    // What the query passed over bounds every element it did not report.
    EXPECT_LE(passed, least);
    reported += got.size();
  }
  EXPECT_GT(reported, 150u);
}

}  // namespace
}  // namespace sb::core::physics
