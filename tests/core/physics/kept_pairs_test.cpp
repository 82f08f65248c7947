// The kept pairs of two bodies (KeptPairs, body_bvh.h) against brute force: a list built at
// a reference pose, then the bodies moved (seeded random rotations and translations, or a
// deformed cloth's vertices) by a motion its bound covers; every pair of elements whose
// exact 4D distance is within d at the new pose must be listed, and its key minus its
// motion bound must not exceed its distance (so the pair is reported to a caller that
// needs d). Keys tightened from distances measured at an intermediate pose must stay sound
// at the next one. The near elements keep the list complete while the far side of a body
// turning about its contact moves past the skin. Also the motion bounds themselves against
// the points' displacements.
#include <array>
#include <random>
#include <set>
#include <string>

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

// A rotation by about `angle` about a random pair of planes: the Cayley transform of a
// random antisymmetric matrix of that size.
dmat4 small_rotation(std::mt19937_64& rng, double angle) {
  std::normal_distribution<double> n(0, 1);
  dmat4 A(0.0);
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      const double a = n(rng);
      A[j][i] = a;
      A[i][j] = -a;
    }
  double f = 0;
  for (int c = 0; c < 4; ++c) f += glm::dot(A[c], A[c]);
  A *= angle / std::sqrt(f);
  const dmat4 I(1.0);
  return glm::inverse(I - 0.5 * A) * (I + 0.5 * A);
}

std::vector<dvec4> carried(const Mesh& m, const BodyBvh::Carry& c) {
  std::vector<dvec4> w(m.p.size());
  for (size_t i = 0; i < w.size(); ++i) w[i] = c.M * m.p[i] + c.t;
  return w;
}
// A lower bound of the elements' distance, as the world's: the gap of their boxes.
double box_bound(const std::vector<dvec4>& a, const glm::u32vec3& ta, const std::vector<dvec4>& b,
                 const glm::u32vec3& tb) {
  return box_gap(boxes_of(a, {ta})[0], boxes_of(b, {tb})[0]);
}

// Each element's centroid and radius about it, in its mesh's frame.
void centroids(const Mesh& m, std::vector<dvec4>& o, std::vector<double>& rho) {
  o.resize(m.t.size());
  rho.resize(m.t.size());
  for (size_t k = 0; k < m.t.size(); ++k) {
    const dvec4 a = m.p[m.t[k].x], b = m.p[m.t[k].y], c = m.p[m.t[k].z];
    o[k] = (a + b + c) / 3.0;
    rho[k] = std::max({glm::length(a - o[k]), glm::length(b - o[k]), glm::length(c - o[k])});
  }
}

TEST(PhysicsKeptPairs, MotionBoundsCoverEveryPoint) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 200; ++trial) {
    const dmat4 R0 = random_rotation(rng);
    const dmat4 R1 = small_rotation(rng, 0.3 * std::abs(u(rng))) * R0;
    const dmat4 dM = R1 - R0;
    const double dm = KeptPairs::norm2_bound(dM);
    // The spectral norm is at least the stretch of any vector, and the bound is never
    // above the Frobenius norm.
    double fro = 0;
    for (int c = 0; c < 4; ++c) fro += glm::dot(dM[c], dM[c]);
    EXPECT_LE(dm, std::sqrt(fro) * (1 + 1e-9));
    const dvec4 dt = 0.01 * dvec4(u(rng), u(rng), u(rng), u(rng));
    const dvec4 o(u(rng), u(rng), u(rng), u(rng));
    const double rho = 0.05 * std::abs(u(rng));
    const double m = KeptPairs::element_motion(dM, dt, dm, o, rho);
    for (int k = 0; k < 50; ++k) {
      const dvec4 v(u(rng), u(rng), u(rng), u(rng));
      EXPECT_LE(glm::length(dM * v), dm * glm::length(v) * (1 + 1e-9));
      const dvec4 p = o + rho * glm::normalize(v);
      EXPECT_LE(glm::length((R1 * p + dt) - R0 * p), m * (1 + 1e-9) + 1e-15);
    }
  }
}

// One bound for all the near elements' motions (the world tests their reach and the
// partition against it before taking them one by one): above each element's bound under
// changes of turns and translations, and without its turn's term it fails.
TEST(PhysicsKeptPairs, OneBoundCoversEveryElementsMotion) {
  std::mt19937_64 rng(59);
  std::uniform_real_distribution<double> u(-1, 1);
  const Mesh sphere = of(test::sphere(6, 10, 0.3, dvec4(0)));
  std::vector<dvec4> o;
  std::vector<double> rho;
  centroids(sphere, o, rho);
  double radius = 0;
  for (size_t k = 0; k < o.size(); ++k) radius = std::max(radius, glm::length(o[k]) + rho[k]);
  size_t turn_mattered = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const dmat4 R0 = random_rotation(rng);
    const dmat4 dM = small_rotation(rng, 1e-4 + 0.1 * std::abs(u(rng))) * R0 - R0;
    const dvec4 dt = (trial % 2 ? 1e-2 : 1e-6) * dvec4(u(rng), u(rng), u(rng), u(rng));
    const double dm = KeptPairs::norm2_bound(dM);
    const double bound = KeptPairs::elements_motion(dt, dm, radius);
    double worst = 0;
    for (size_t k = 0; k < o.size(); ++k) worst = std::max(worst, KeptPairs::element_motion(dM, dt, dm, o[k], rho[k]));
    EXPECT_LE(worst, bound) << "trial " << trial;
    if (worst > glm::length(dt) * (1 + 1e-12)) ++turn_mattered;
  }
  EXPECT_GT(turn_mattered, 100u);
}

// The safety pass's bound of a rigid body's largest vertex motion between two poses (it
// stands in for the vertices' while a pair's two bounds sum below delta / 4): above every
// vertex's motion as the world computes it (c + R r at both poses), for turns about far
// and near points, at small and large coordinates, and without the turn's term it fails.
TEST(PhysicsKeptPairs, PoseMotionCoversEveryVertex) {
  std::mt19937_64 rng(53);
  std::uniform_real_distribution<double> u(-1, 1);
  const Mesh sphere = of(test::sphere(6, 10, 0.3, dvec4(0)));
  double r_max = 0;
  for (const dvec4& r : sphere.p) r_max = std::max(r_max, glm::length(r));
  size_t turn_mattered = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const double scale = trial % 2 ? 1.0 : 1e3;  // world coordinates near 1 and near 1000
    const dmat4 R0 = random_rotation(rng);
    const dmat4 R1 = small_rotation(rng, 1e-4 + 0.05 * std::abs(u(rng))) * R0;
    const dvec4 c0 = scale * dvec4(u(rng), u(rng), u(rng), u(rng));
    // A turn about the centre, or about a point on the body (its centre then moves too).
    const dvec4 z = trial % 3 ? c0 : c0 + R0 * sphere.p[size_t(rng() % sphere.p.size())];
    const dvec4 c1 = z + R1 * glm::transpose(R0) * (c0 - z) + 1e-5 * dvec4(u(rng), u(rng), u(rng), u(rng));
    const double bound = KeptPairs::pose_motion(c0, R0, c1, R1, r_max);
    double worst = 0;
    for (const dvec4& r : sphere.p) worst = std::max(worst, glm::length((c1 + R1 * r) - (c0 + R0 * r)));
    EXPECT_LE(worst, bound) << "trial " << trial;
    if (worst > glm::length(c1 - c0) * (1 + 1e-12) + 1e-12 * (1 + glm::length(c0) + glm::length(c1))) ++turn_mattered;
  }
  EXPECT_GT(turn_mattered, 100u);  // the bound's turn term is what covers those
}

// A sphere (the host, fixed in its frame) and a ribbon carried into its frame: the list
// built at a reference carry, then three poses each within the skin of the reference, the
// keys tightened at each from the exact distances (as the world does at a look).
TEST(PhysicsKeptPairs, EveryPairWithinTheDistanceIsListedAfterARigidMotion) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1, 1);
  const Mesh sphere = of(test::sphere(8, 12, 0.3, dvec4(0)));
  const Mesh ribbon = of(test::ribbon(40, 2, 0.15, 0.1, dvec4(0), dvec4(0, 1, 0, 0), dvec4(0, 0, 0, 1), dvec4(1, 0, 0, 0)));
  BodyBvh ts, tr;
  ts.build(boxes_of(sphere.p, sphere.t));
  tr.build(boxes_of(ribbon.p, ribbon.t));
  std::vector<dvec4> o;
  std::vector<double> rho;
  centroids(ribbon, o, rho);
  double r_max = 0;
  for (const dvec4& p : ribbon.p) r_max = std::max(r_max, glm::length(p));
  const double d = 0.015, skin = 0.01, margin = 1e-9;
  size_t close = 0, listed = 0;
  BodyBvh::Stack stack;
  for (int trial = 0; trial < 16; ++trial) {
    BodyBvh::Carry ref;
    ref.M = random_rotation(rng);
    ref.t = (0.2 + 0.1 * u(rng)) * glm::normalize(dvec4(u(rng), u(rng), u(rng), u(rng)));
    ref.identity = false;
    const std::vector<dvec4> w_ref = carried(ribbon, ref);
    KeptPairs kept;
    // Half the trials with the exact distance as the bound: the tightest keys, so that a
    // motion bound that is too small shows.
    const bool exact = trial % 2 == 0;
    kept.rebuild(ts, tr, ref, d + skin, d + skin, margin, false, 0, stack, [&](uint32_t i, uint32_t j, double) {
      return exact ? tri_distance(sphere.p, sphere.t[i], w_ref, ribbon.t[j])
                   : box_bound(sphere.p, sphere.t[i], w_ref, ribbon.t[j]);
    });
    ASSERT_TRUE(kept.valid());
    listed += kept.entries().size();
    // The entries are in (i, j) order, each at most once.
    for (size_t k = 1; k < kept.entries().size(); ++k) {
      const auto& p = kept.entries()[k - 1];
      const auto& q = kept.entries()[k];
      EXPECT_TRUE(p.i < q.i || (p.i == q.i && p.j < q.j));
    }
    BodyBvh::Carry now = ref;
    for (int step = 0; step < 3; ++step) {
      // A random rigid motion of the ribbon's frame, within what the skin allows: a turn
      // about its centre and a shift.
      const dmat4 Q = small_rotation(rng, 0.012 * (0.5 + 0.5 * std::abs(u(rng))));
      now.M = Q * now.M;
      now.t += 0.002 * dvec4(u(rng), u(rng), u(rng), u(rng));
      const dmat4 dM = now.M - ref.M;
      const dvec4 dt = now.t - ref.t;
      const double dm = KeptPairs::norm2_bound(dM);
      const double body = dm * r_max + glm::length(dt) + margin;
      if (!kept.covers(body, d)) break;  // the world would rebuild here
      EXPECT_LE(body, KeptPairs::carry_motion(now, ref, r_max) + margin);
      const std::vector<dvec4> w = carried(ribbon, now);
      std::set<std::pair<uint32_t, uint32_t>> reported;
      for (auto& e : kept.entries()) {
        const double mo = KeptPairs::element_motion(dM, dt, dm, o[e.j], rho[e.j]) + margin;
        const double dist = tri_distance(sphere.p, sphere.t[e.i], w, ribbon.t[e.j]);
        EXPECT_LE(e.k - mo, dist + 1e-12) << "key above the distance";
        if (e.k - mo <= d) reported.insert({e.i, e.j});
        e.k = std::max(e.k, dist - mo);  // measured here: tighter for the next pose
      }
      // Brute force at the new pose.
      for (uint32_t i = 0; i < sphere.t.size(); ++i)
        for (uint32_t j = 0; j < ribbon.t.size(); ++j) {
          if (box_bound(sphere.p, sphere.t[i], w, ribbon.t[j]) > d) continue;
          const double dist = tri_distance(sphere.p, sphere.t[i], w, ribbon.t[j]);
          if (dist > d) continue;
          ++close;
          EXPECT_TRUE(reported.count({i, j})) << "trial " << trial << " step " << step << ": pair " << i << "," << j
                                              << " at " << dist << " not reported";
        }
    }
  }
  EXPECT_GT(close, 100u);
  // The list is a small part of all pairs.
  EXPECT_LT(listed, 16 * sphere.t.size() * ribbon.t.size() / 10);
}

// A ribbon just touching a sphere, the two tests below turn it about its contact: the
// meshes and their trees, the ribbon's element centroids and radii, and the distances.
struct TouchingRibbon {
  const Mesh sphere = of(test::sphere(8, 12, 0.3, dvec4(0)));
  const Mesh ribbon = of(test::ribbon(40, 2, 0.15, 0.1, dvec4(0), dvec4(0, 1, 0, 0), dvec4(0, 0, 0, 1), dvec4(1, 0, 0, 0)));
  BodyBvh ts, tr;
  std::vector<dvec4> o;
  std::vector<double> rho;
  double r_max = 0;
  const double d = 0.015, reach = 0.025, far = 0.045, margin = 1e-9;
  BodyBvh::Stack stack;

  TouchingRibbon() {
    ts.build(boxes_of(sphere.p, sphere.t));
    tr.build(boxes_of(ribbon.p, ribbon.t));
    centroids(ribbon, o, rho);
    for (const dvec4& p : ribbon.p) r_max = std::max(r_max, glm::length(p));
  }
  // A random orientation, then moved out along a random direction until its nearest vertex
  // is at 0.29 from the sphere's centre (its facets lie up to 0.023 inside its radius 0.3),
  // so that it is close over a small part of it; the list at that reference.
  BodyBvh::Carry touching(std::mt19937_64& rng, KeptPairs& kept) {
    std::uniform_real_distribution<double> u(-1, 1);
    BodyBvh::Carry ref;
    ref.M = random_rotation(rng);
    ref.identity = false;
    const dvec4 n = glm::normalize(dvec4(u(rng), u(rng), u(rng), u(rng)));
    double lo = 0, hi = 1;
    for (int it = 0; it < 40; ++it) {
      const double mid = 0.5 * (lo + hi);
      double nearest = 1e9;
      for (const dvec4& p : ribbon.p) nearest = std::min(nearest, glm::length(ref.M * p + mid * n));
      (nearest < 0.29 ? lo : hi) = mid;
    }
    ref.t = hi * n;
    const std::vector<dvec4> w_ref = carried(ribbon, ref);
    kept.rebuild(ts, tr, ref, reach, far, margin, false, 0, stack, [&](uint32_t i, uint32_t j, double) {
      return tri_distance(sphere.p, sphere.t[i], w_ref, ribbon.t[j]);
    });
    return ref;
  }
  // Every pair within d at carry `now` (dM, dt, dm: its change since the reference, dm >=
  // |dM|_2), by brute force, must be one the list reports there; returns how many there were.
  size_t expect_reported(const KeptPairs& kept, const BodyBvh::Carry& now, const dmat4& dM, const dvec4& dt,
                         double dm, const std::string& where) const {
    const std::vector<dvec4> w = carried(ribbon, now);
    std::set<std::pair<uint32_t, uint32_t>> reported;
    for (const auto& e : kept.entries()) {
      const double mo = KeptPairs::element_motion(dM, dt, dm, o[e.j], rho[e.j]) + margin;
      if (e.k - mo <= d) reported.insert({e.i, e.j});
    }
    size_t close = 0;
    for (uint32_t i = 0; i < sphere.t.size(); ++i)
      for (uint32_t j = 0; j < ribbon.t.size(); ++j) {
        if (box_bound(sphere.p, sphere.t[i], w, ribbon.t[j]) > d) continue;
        const double dist = tri_distance(sphere.p, sphere.t[i], w, ribbon.t[j]);
        if (dist > d) continue;
        ++close;
        EXPECT_TRUE(reported.count({i, j})) << where << ": pair " << i << "," << j << " at " << dist << " not reported";
      }
    return close;
  }
};

// The near elements (KeptPairs::near()): the ribbon turned about a point of its contact
// with the sphere by more than the skin allows at its far side. The list still holds every
// pair within d while its near elements moved at most reach - d and the whole ribbon at
// most far - d (the world's test before it rebuilds), and an element that is not near has
// no pair within far at the reference.
TEST(PhysicsKeptPairs, NearElementsCoverATurnAboutTheContact) {
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> u(-1, 1);
  TouchingRibbon rig;
  const Mesh& sphere = rig.sphere;
  const Mesh& ribbon = rig.ribbon;
  const std::vector<dvec4>& o = rig.o;
  const std::vector<double>& rho = rig.rho;
  const double d = rig.d, reach = rig.reach, far = rig.far, margin = rig.margin, r_max = rig.r_max;
  size_t close = 0, turned = 0;
  for (int trial = 0; trial < 16; ++trial) {
    KeptPairs kept;
    const BodyBvh::Carry ref = rig.touching(rng, kept);
    const std::vector<dvec4> w_ref = carried(ribbon, ref);
    if (kept.near().empty()) continue;
    // Elements not near: no pair within far at the reference.
    std::vector<uint8_t> is_near(ribbon.t.size(), 0);
    for (uint32_t j : kept.near()) is_near[j] = 1;
    for (uint32_t j = 0; j < ribbon.t.size(); ++j) {
      if (is_near[j]) continue;
      for (uint32_t i = 0; i < sphere.t.size(); ++i)
        EXPECT_GT(tri_distance(sphere.p, sphere.t[i], w_ref, ribbon.t[j]), far) << "element " << j << " not near";
    }
    // The pivot: the centroid (in the sphere's frame) of a near element of the ribbon.
    const dvec4 z = ref.M * o[kept.near()[kept.near().size() / 2]] + ref.t;
    for (int step = 0; step < 4; ++step) {
      const dmat4 Q = small_rotation(rng, 0.02 + 0.05 * std::abs(u(rng)));
      BodyBvh::Carry now = ref;
      now.M = Q * ref.M;
      now.t = Q * (ref.t - z) + z;
      const dmat4 dM = now.M - ref.M;
      const dvec4 dt = now.t - ref.t;
      const double dm = KeptPairs::norm2_bound(dM);
      const double body = dm * r_max + glm::length(dt) + margin;
      double near_mot = 0;
      for (uint32_t j : kept.near()) near_mot = std::max(near_mot, KeptPairs::element_motion(dM, dt, dm, o[j], rho[j]));
      near_mot += margin;
      if (!(far - body >= d && reach - near_mot >= d)) continue;  // the world would rebuild
      if (body > reach - d) ++turned;  // beyond what the body's bound alone allows
      const std::string where = "trial " + std::to_string(trial) + " step " + std::to_string(step);
      close += rig.expect_reported(kept, now, dM, dt, dm, where);
    }
  }
  EXPECT_GT(close, 50u);
  EXPECT_GT(turned, 3u);  // the near elements' bound was what kept the list
}

// Each near element's own reach (KeptPairs::near_reach()): every pair of that element that
// is not listed was farther than it at the reference (brute force), and the list stays
// complete through turns about the contact while each near element moved at most its own
// reach less d, including turns that the list's reach alone would not allow.
TEST(PhysicsKeptPairs, EachNearElementsReachCoversATurn) {
  std::mt19937_64 rng(43);
  std::uniform_real_distribution<double> u(-1, 1);
  TouchingRibbon rig;
  const Mesh& sphere = rig.sphere;
  const Mesh& ribbon = rig.ribbon;
  const std::vector<dvec4>& o = rig.o;
  const std::vector<double>& rho = rig.rho;
  const double d = rig.d, reach = rig.reach, far = rig.far, margin = rig.margin, r_max = rig.r_max;
  size_t close = 0, beyond = 0, checked = 0;
  for (int trial = 0; trial < 16; ++trial) {
    KeptPairs kept;
    const BodyBvh::Carry ref = rig.touching(rng, kept);
    const std::vector<dvec4> w_ref = carried(ribbon, ref);
    ASSERT_EQ(kept.near().size(), kept.near_reach().size());
    if (kept.near().empty()) continue;
    std::set<std::pair<uint32_t, uint32_t>> listed;
    for (const auto& e : kept.entries()) listed.insert({e.i, e.j});
    for (size_t q = 0; q < kept.near().size(); ++q) {
      const uint32_t j = kept.near()[q];
      EXPECT_GE(kept.near_reach()[q], reach);
      EXPECT_LE(kept.near_reach()[q], far);
      for (uint32_t i = 0; i < sphere.t.size(); ++i) {
        if (listed.count({i, j})) continue;
        ++checked;
        EXPECT_GT(tri_distance(sphere.p, sphere.t[i], w_ref, ribbon.t[j]), kept.near_reach()[q])
            << "element " << j << ": an unlisted pair within its reach";
      }
    }
    // Turns about a near element in the contact: the ones farther out swing most.
    size_t pick = 0;
    for (size_t q = 0; q < kept.near().size(); ++q)
      if (kept.near_reach()[q] < kept.near_reach()[pick]) pick = q;
    const dvec4 z = ref.M * o[kept.near()[pick]] + ref.t;
    for (int step = 0; step < 6; ++step) {
      const dmat4 Q = small_rotation(rng, 0.02 + 0.08 * std::abs(u(rng)));
      BodyBvh::Carry now = ref;
      now.M = Q * ref.M;
      now.t = Q * (ref.t - z) + z;
      const dmat4 dM = now.M - ref.M;
      const dvec4 dt = now.t - ref.t;
      const double dm = KeptPairs::norm2_bound(dM);
      const double body = dm * r_max + glm::length(dt) + margin;
      double near_mot = 0, slack = 1e9;
      for (size_t q = 0; q < kept.near().size(); ++q) {
        const uint32_t j = kept.near()[q];
        const double mo = KeptPairs::element_motion(dM, dt, dm, o[j], rho[j]) + margin;
        near_mot = std::max(near_mot, mo);
        slack = std::min(slack, kept.near_reach()[q] - mo);
      }
      if (!(far - body >= d && slack >= d)) continue;  // the world would rebuild
      if (reach - near_mot < d) ++beyond;               // the list's reach alone would not do
      const std::string where = "trial " + std::to_string(trial) + " step " + std::to_string(step);
      close += rig.expect_reported(kept, now, dM, dt, dm, where);
    }
  }
  EXPECT_GT(checked, 1000u);
  EXPECT_GT(close, 50u);
  EXPECT_GT(beyond, 2u);  // the elements' own reach was what kept the list
}

// The bound a sweep charges a pair between two cur() states of a rigid body, whose maps
// r -> u + N r (N = R + dt W R) are not rotations: |dN o + du| + |dN|_F rho covers every
// point o + w, |w| <= rho, of an element.
TEST(PhysicsKeptPairs, MotionBoundsCoverAffineStates) {
  std::mt19937_64 rng(47);
  std::uniform_real_distribution<double> u(-1, 1);
  auto antisym = [&](double s) {
    dmat4 W(0.0);
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) {
        const double a = s * u(rng);
        W[j][i] = a;
        W[i][j] = -a;
      }
    return W;
  };
  for (int trial = 0; trial < 200; ++trial) {
    const dmat4 R0 = random_rotation(rng);
    const dmat4 R1 = small_rotation(rng, 0.2 * std::abs(u(rng))) * R0;
    const dmat4 N0 = R0 + antisym(0.05) * R0, N1 = R1 + antisym(0.05) * R1;
    const dvec4 u0 = 0.1 * dvec4(u(rng), u(rng), u(rng), u(rng)), u1 = u0 + 0.01 * dvec4(u(rng), u(rng), u(rng), u(rng));
    const dmat4 dN = N1 - N0;
    double fro = 0;
    for (int c = 0; c < 4; ++c) fro += glm::dot(dN[c], dN[c]);
    const dvec4 o(u(rng), u(rng), u(rng), u(rng));
    const double rho = 0.05 * std::abs(u(rng));
    const double m = KeptPairs::element_motion(dN, u1 - u0, std::sqrt(fro), o, rho);
    double worst = 0;
    for (int k = 0; k < 50; ++k) {
      const dvec4 p = o + rho * std::abs(u(rng)) * glm::normalize(dvec4(u(rng), u(rng), u(rng), u(rng)));
      const double moved = glm::length((N1 * p + u1) - (N0 * p + u0));
      worst = std::max(worst, moved);
      EXPECT_LE(moved, m * (1 + 1e-9) + 1e-15);
    }
    EXPECT_GT(worst, 0.3 * m);  // not vacuous: the bound is near the motion
  }
}

// A cloth against a fixed sphere, both in the world: the list built at a crumpled
// reference, then the cloth's vertices moved at random by at most s each; the element's
// motion bound is the largest displacement of its vertices.
TEST(PhysicsKeptPairs, EveryPairWithinTheDistanceIsListedAfterADeformation) {
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<double> u(-1, 1);
  ClothAndSphere scene;
  const Surface& cl = scene.cl;
  const Mesh& sphere = scene.sphere;
  BodyBvh &ts = scene.ts, &tc = scene.tc;
  const double d = 0.015, skin = 0.01, margin = 1e-9;
  size_t close = 0;
  BodyBvh::Stack stack;
  for (int trial = 0; trial < 6; ++trial) {
    std::vector<dvec4> ref = cl.positions;
    for (auto& p : ref) {
      const double r2 = p.x * p.x + p.z * p.z;
      p.y = 0.262 - 0.8 * r2 + 0.01 * u(rng);
      p.w = 0.02 * u(rng);
    }
    tc.refit(boxes_of(ref, cl.triangles));
    KeptPairs kept;
    kept.rebuild(tc, ts, BodyBvh::Carry{}, d + skin, d + skin, margin, false, 0, stack, [&](uint32_t i, uint32_t j, double) {
      return box_bound(ref, cl.triangles[i], sphere.p, sphere.t[j]);
    });
    std::vector<dvec4> w = ref;
    for (int step = 0; step < 3; ++step) {
      for (auto& p : w) p += 0.002 * dvec4(u(rng), u(rng), u(rng), u(rng));
      double worst = 0;
      std::vector<double> vm(w.size());
      for (size_t i = 0; i < w.size(); ++i) worst = std::max(worst, vm[i] = glm::length(w[i] - ref[i]));
      if (!kept.covers(worst + margin, d)) break;
      std::set<std::pair<uint32_t, uint32_t>> reported;
      for (auto& e : kept.entries()) {
        const auto& t = cl.triangles[e.i];
        const double mo = std::max({vm[t.x], vm[t.y], vm[t.z]}) + margin;
        const double dist = tri_distance(w, t, sphere.p, sphere.t[e.j]);
        EXPECT_LE(e.k - mo, dist + 1e-12);
        if (e.k - mo <= d) reported.insert({e.i, e.j});
        e.k = std::max(e.k, dist - mo);
      }
      for (uint32_t i = 0; i < cl.triangles.size(); ++i)
        for (uint32_t j = 0; j < sphere.t.size(); ++j) {
          if (box_bound(w, cl.triangles[i], sphere.p, sphere.t[j]) > d) continue;
          const double dist = tri_distance(w, cl.triangles[i], sphere.p, sphere.t[j]);
          if (dist > d) continue;
          ++close;
          EXPECT_TRUE(reported.count({i, j})) << "trial " << trial << " step " << step << ": pair " << i << "," << j;
        }
    }
  }
  EXPECT_GT(close, 20u);
}

// The same cloth over the fixed sphere, half of it sliding (turning about the sphere's
// centre) and sinking onto it, about a centimetre a step, the rest still, all with a
// jitter; its elements re-listed one at a time: each element keeps its vertices' positions
// at its own reference, and when its motion since then leaves less than d of its
// elem_reach(), it alone is re-listed there. Every pair within d is then reported (key less
// motion at most d), every key stays a lower bound, the list stays in its order, and the
// steps re-list a few elements each, not all.
TEST(PhysicsKeptPairs, ElementsReListedOneByOneKeepEveryPairWithinTheDistance) {
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> u(-1, 1);
  ClothAndSphere scene;
  const Surface& cl = scene.cl;
  const Mesh& sphere = scene.sphere;
  BodyBvh& ts = scene.ts;
  const double d = 0.015, skin = 0.01, reach = d + skin, far = reach + 0.02, margin = 1e-9;
  const uint32_t ne = uint32_t(cl.triangles.size());
  size_t close = 0, relisted = 0, steps = 0;
  BodyBvh::Stack stack;
  for (int trial = 0; trial < 2; ++trial) {
    // The cloth as the list's first side, then as its second (the list by the sphere's
    // elements first).
    const bool cloth_first = trial == 0;
    auto cloth_of = [&](const KeptPairs::Entry& q) { return cloth_first ? q.i : q.j; };
    auto sphere_of = [&](const KeptPairs::Entry& q) { return cloth_first ? q.j : q.i; };
    std::vector<dvec4> w = cl.positions;
    for (auto& p : w) {
      const double r2 = p.x * p.x + p.z * p.z;
      p.y = 0.31 - 0.8 * r2 + 0.01 * u(rng);  // 6 cm above the sphere's top
      p.w = 0.02 * u(rng);
    }
    KeptPairs kept;
    kept.start_local(ne);
    std::vector<std::array<dvec4, 3>> ref(ne);  // each element's vertices at its reference
    auto take_ref = [&](uint32_t e) {
      const auto& t = cl.triangles[e];
      ref[e] = {w[t.x], w[t.y], w[t.z]};
    };
    auto motion = [&](uint32_t e) {
      const auto& t = cl.triangles[e];
      return std::max({glm::length(w[t.x] - ref[e][0]), glm::length(w[t.y] - ref[e][1]),
                       glm::length(w[t.z] - ref[e][2])}) +
             margin;
    };
    const dmat4 turn = small_rotation(rng, 0.012);
    // Step 0 lists every element where it starts (start_local: each element's reach 0).
    for (int step = 0; step < 12; ++step, steps += step > 1) {
      // The side x > 0 slides and sinks onto the sphere, the other half stays, the middle
      // in between (a shear).
      for (auto& p : w) {
        if (step == 0) break;
        const double s = std::clamp(p.x / 0.3 + 0.5, 0.0, 1.0);
        p += s * (turn * p - p - dvec4(0, 0.008, 0, 0)) + 0.0005 * dvec4(u(rng), u(rng), u(rng), u(rng));
      }
      std::vector<uint32_t> out;
      for (uint32_t e = 0; e < ne; ++e)
        if (!(kept.elem_reach()[e] - motion(e) >= d)) out.push_back(e);
      if (step > 0) relisted += out.size();
      for (uint32_t e : out) take_ref(e);
      kept.relist(ts, cloth_first, false, out, [&](uint32_t e) { return boxes_of(w, {cl.triangles[e]})[0]; }, reach,
                  far, margin, 0, stack, [&](uint32_t i, uint32_t j, double) {
                    const uint32_t c = cloth_first ? i : j, t = cloth_first ? j : i;
                    return box_bound(w, cl.triangles[c], sphere.p, sphere.t[t]);
                  });
      ASSERT_EQ(kept.old_of().size(), kept.entries().size());
      std::set<std::pair<uint32_t, uint32_t>> reported;
      for (size_t n = 0; n < kept.entries().size(); ++n) {
        auto& q = kept.entries()[n];
        if (n > 0) {
          const auto& p = kept.entries()[n - 1];
          EXPECT_TRUE(p.i < q.i || (p.i == q.i && p.j < q.j)) << "entry " << n << " out of order";
        }
        const double mo = motion(cloth_of(q));
        const double dist = tri_distance(w, cl.triangles[cloth_of(q)], sphere.p, sphere.t[sphere_of(q)]);
        EXPECT_LE(q.k - mo, dist + 1e-12);
        if (q.k - mo <= d) reported.insert({cloth_of(q), sphere_of(q)});
      }
      for_pairs_within(w, cl.triangles, sphere.p, sphere.t, d, [&](uint32_t i, uint32_t j, double) {
        ++close;
        EXPECT_TRUE(reported.count({i, j})) << "trial " << trial << " step " << step << ": pair " << i << "," << j;
      });
    }
  }
  EXPECT_GT(close, 200u);
  EXPECT_GT(relisted, steps);           // the slide re-lists elements
  EXPECT_LT(relisted, steps * ne / 4);  // a few at a time
}

}  // namespace
}  // namespace sb::core::physics
