// Brute-force checks shared by the physics broad-phase tests: meshes as bare arrays and
// their element boxes, random rotations of R^4 (the trees' tests), and a pair cache over
// a few bodies whose step is checked against exact distances over every pair.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include <glm/glm.hpp>
#include <gtest/gtest.h>

#include "core/geometry.h"
#include "core/physics/body_bvh.h"
#include "core/physics/pair_cache.h"
#include "core/proximity.h"
#include "meshes.h"

namespace sb::core::physics::test {

using glm::dmat4;
using glm::dvec4;
using Positions = PairCache::Positions;

struct Mesh {
  std::vector<dvec4> p;  // in the mesh's own frame
  std::vector<glm::u32vec3> t;
};
inline Mesh of(const Surface& s) { return {s.positions, s.triangles}; }

inline std::vector<BodyBvh::Box> boxes_of(const std::vector<dvec4>& p, const std::vector<glm::u32vec3>& t) {
  std::vector<BodyBvh::Box> b(t.size());
  for (size_t k = 0; k < t.size(); ++k) {
    b[k] = {p[t[k].x], p[t[k].x]};
    for (uint32_t v : {t[k].y, t[k].z}) {
      b[k].lo = glm::min(b[k].lo, p[v]);
      b[k].hi = glm::max(b[k].hi, p[v]);
    }
  }
  return b;
}

// The exact 4D distance of triangle ta of mesh positions a and tb of b.
inline double tri_distance(const std::vector<dvec4>& a, const glm::u32vec3& ta, const std::vector<dvec4>& b,
                    const glm::u32vec3& tb) {
  return triangle_triangle_distance(&a[ta.x].x, &a[ta.y].x, &a[ta.z].x, &b[tb.x].x, &b[tb.y].x, &b[tb.z].x, 4);
}

// f(i, j, distance) for every pair of a triangle i of (a, ta) and j of (b, tb) within d
// (their exact 4D distance; the boxes' gap first).
template <class F>
void for_pairs_within(const std::vector<dvec4>& a, const std::vector<glm::u32vec3>& ta, const std::vector<dvec4>& b,
                      const std::vector<glm::u32vec3>& tb, double d, F&& f) {
  const auto ba = boxes_of(a, ta), bb = boxes_of(b, tb);
  for (uint32_t i = 0; i < ta.size(); ++i)
    for (uint32_t j = 0; j < tb.size(); ++j) {
      if (box_gap(ba[i], bb[j]) > d) continue;
      if (const double dist = tri_distance(a, ta[i], b, tb[j]); dist <= d) f(i, j, dist);
    }
}

// A 12 x 12 cloth 0.6 wide at y = 0 and a sphere of radius 0.25 about the origin, with a
// tree over each (the cloth's at its flat start): the trees' and kept lists' cloth tests.
struct ClothAndSphere {
  Surface cl = test::cloth_grid(12, 0.6, dvec4(-0.3, 0.0, -0.3, 0));
  Mesh sphere = of(test::sphere(8, 12, 0.25, dvec4(0)));
  BodyBvh ts, tc;
  ClothAndSphere() {
    ts.build(boxes_of(sphere.p, sphere.t));
    tc.build(boxes_of(cl.positions, cl.triangles));
  }
};

// A random rotation of R^4: Gram-Schmidt on a random matrix, sign fixed into SO(4).
inline dmat4 random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0, 1);
  dmat4 R;
  for (int c = 0; c < 4; ++c) {
    dvec4 v(n(rng), n(rng), n(rng), n(rng));
    for (int k = 0; k < c; ++k) v -= glm::dot(v, R[k]) * R[k];
    R[c] = glm::normalize(v);
  }
  if (glm::determinant(R) < 0) R[3] = -R[3];
  return R;
}

struct Scene {
  PairCache cache;
  std::vector<PairCache::Elem> elems;
  std::vector<uint32_t> body_first, body_count;  // vertices
  std::vector<bool> movable, self;
  std::vector<double> self_delta;
  Positions x;
  double delta;

  explicit Scene(double d) : cache(d), delta(d) {}
  void add(const Surface& s, bool mov, bool slf, double sd) {
    const uint32_t v0 = uint32_t(x.size()), id = uint32_t(movable.size());
    for (const auto& p : s.positions) x.push_back(p);
    std::vector<PairCache::Elem> es;
    for (const auto& t : s.triangles) es.push_back({{v0 + t.x, v0 + t.y, v0 + t.z}, 3, id});
    elems.insert(elems.end(), es.begin(), es.end());
    body_first.push_back(v0);
    body_count.push_back(uint32_t(s.positions.size()));
    movable.push_back(mov);
    self.push_back(slf);
    self_delta.push_back(sd);
    cache.add_body(mov, slf, sd, v0, uint32_t(s.positions.size()), es, x);
  }
};

inline bool adjacent(const PairCache::Elem& a, const PairCache::Elem& b) {
  for (uint8_t i = 0; i < a.n; ++i)
    for (uint8_t j = 0; j < b.n; ++j)
      if (a.v[i] == b.v[j]) return true;
  return false;
}

inline double tri_distance(const Positions& p, const PairCache::Elem& a, const PairCache::Elem& b) {
  return triangle_triangle_distance(&p[a.v[0]].x, &p[a.v[1]].x, &p[a.v[2]].x, &p[b.v[0]].x, &p[b.v[1]].x,
                                    &p[b.v[2]].x, 4);
}

// After a step x0 -> x: every pair that comes within its floor at some instant is among
// the safety pass's uncertified pairs, every pair closer than its avoidance distance at the
// end among the contact sweep's candidates. Counts the close pairs seen.
inline void check_step(Scene& sc, const Positions& x0, const Positions& x, int step, size_t& close_seen) {
  const auto contacts = sc.cache.contact_pairs(x0, x);
  std::set<std::pair<uint32_t, uint32_t>> cand;
  for (const auto& c : contacts) cand.insert({c.a, c.b});
  const auto& unc = sc.cache.uncertified(x0, x);
  const std::set<std::pair<uint32_t, uint32_t>> open(unc.begin(), unc.end());
  ASSERT_TRUE(sc.cache.covers());
  const size_t ne = sc.elems.size();
  // Brute force over every pair the safety pass must certify.
  for (uint32_t a = 0; a < ne; ++a)
    for (uint32_t b = a + 1; b < ne; ++b) {
      const auto &A = sc.elems[a], &B = sc.elems[b];
      const bool same = A.body == B.body;
      if (same && (!sc.self[A.body] || adjacent(A, B))) continue;
      if (!sc.movable[A.body] && !sc.movable[B.body]) continue;
      const double pd = same ? sc.self_delta[A.body] : sc.delta;
      // Swept boxes farther than the threshold: nothing closer at any instant.
      dvec4 alo(1e300), ahi(-1e300), blo(1e300), bhi(-1e300);
      for (const Positions* p : {&x0, &x})
        for (int k = 0; k < 3; ++k) {
          alo = glm::min(alo, (*p)[A.v[k]]);
          ahi = glm::max(ahi, (*p)[A.v[k]]);
          blo = glm::min(blo, (*p)[B.v[k]]);
          bhi = glm::max(bhi, (*p)[B.v[k]]);
        }
      if (glm::length(glm::max(glm::max(alo - bhi, blo - ahi), dvec4(0))) > pd) continue;
      double least = 1e300;
      Positions xt = x0;
      for (double t : {0.0, 0.25, 0.5, 0.75, 1.0}) {
        for (int k = 0; k < 3; ++k)
          for (uint32_t v : {A.v[k], B.v[k]}) xt[v] = (1 - t) * x0[v] + t * x[v];
        least = std::min(least, tri_distance(xt, A, B));
      }
      if (least <= 0.25 * pd) {
        ++close_seen;
        ASSERT_TRUE(open.count({a, b})) << "step " << step << ": pair " << a << "," << b << " at " << least
                                        << " was certified";
      }
      if (tri_distance(x, A, B) < pd) {
        ASSERT_TRUE(cand.count({a, b})) << "step " << step << ": pair " << a << "," << b << " within delta, not a candidate";
      }
    }
}

}  // namespace sb::core::physics::test
