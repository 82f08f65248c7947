// Exact proximity in R^dim checked against brute force: dense sampling of the parameters
// gives an upper bound on each distance and, by the Lipschitz bound of the sampling step,
// a lower one. Random 3D and 4D inputs, and the degenerate ones: parallel, collinear and
// zero-length segments, collinear and point triangles, crossing and touching pairs.
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include <core/proximity.h>
#include <core/surface_intersections.h>

namespace sb::core {
namespace {

using Pt = std::vector<double>;

double dist(const Pt& a, const Pt& b) {
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(s);
}
double len(const Pt& a, const Pt& b) { return dist(a, b); }
Pt lerp(const Pt& a, const Pt& b, double t) {
  Pt r(a.size());
  for (size_t i = 0; i < a.size(); ++i) r[i] = a[i] + t * (b[i] - a[i]);
  return r;
}
Pt bary(const Pt& a, const Pt& b, const Pt& c, double u, double v) {
  Pt r(a.size());
  for (size_t i = 0; i < a.size(); ++i) r[i] = (1 - u - v) * a[i] + u * b[i] + v * c[i];
  return r;
}

Pt random_point(std::mt19937& rng, uint32_t dim) {
  std::uniform_real_distribution<double> u(-1, 1);
  Pt p(dim);
  for (double& x : p) x = u(rng);
  return p;
}

// Random segments, with one case in three made degenerate in a different way.
void random_segments(std::mt19937& rng, uint32_t dim, int k, Pt* p0, Pt* p1, Pt* q0, Pt* q1) {
  *p0 = random_point(rng, dim), *p1 = random_point(rng, dim), *q0 = random_point(rng, dim), *q1 = random_point(rng, dim);
  const Pt off = random_point(rng, dim);
  switch (k % 6) {
    case 1:  // parallel, same direction, shifted
      for (uint32_t i = 0; i < dim; ++i) (*q0)[i] = (*p0)[i] + 0.3 * off[i], (*q1)[i] = (*p1)[i] + 0.3 * off[i];
      break;
    case 2:  // parallel, reversed, overlapping along the line (collinear)
      *q0 = lerp(*p0, *p1, 0.7), *q1 = lerp(*p0, *p1, -0.4);
      break;
    case 3:  // a zero-length segment
      *q1 = *q0;
      break;
    case 4:  // both zero-length
      *q1 = *q0, *p1 = *p0;
      break;
    case 5:  // crossing: they share an interior point
      *q0 = lerp(*p0, *p1, 0.4);
      for (uint32_t i = 0; i < dim; ++i) (*q1)[i] = (*q0)[i] + off[i], (*q0)[i] -= 0.5 * off[i];
      break;
    default:
      break;
  }
}

TEST(closest_points_segment_segment, matches_dense_sampling_in_3d_and_4d_including_degenerate_pairs) {
  std::mt19937 rng(11);
  constexpr int kSteps = 64;
  for (uint32_t dim : {2u, 3u, 4u}) {
    for (int k = 0; k < 36; ++k) {
      Pt p0, p1, q0, q1;
      random_segments(rng, dim, k, &p0, &p1, &q0, &q1);
      const SegmentSegment r = closest_points_segment_segment(p0.data(), p1.data(), q0.data(), q1.data(), dim);
      ASSERT_TRUE(r.s >= 0 && r.s <= 1 && r.t >= 0 && r.t <= 1) << dim << " " << k;
      // The reported points are at the reported distance.
      EXPECT_NEAR(dist(lerp(p0, p1, r.s), lerp(q0, q1, r.t)), r.distance, 1e-12);
      double sampled = INFINITY;
      for (int i = 0; i <= kSteps; ++i)
        for (int j = 0; j <= kSteps; ++j)
          sampled = std::min(sampled, dist(lerp(p0, p1, double(i) / kSteps), lerp(q0, q1, double(j) / kSteps)));
      EXPECT_LE(r.distance, sampled + 1e-12) << "dim " << dim << " case " << k;
      const double slack = 0.5 / kSteps * (len(p0, p1) + len(q0, q1));
      EXPECT_GE(r.distance, sampled - slack - 1e-12) << "dim " << dim << " case " << k;
      if (k % 6 == 5 || k % 6 == 2) {
        EXPECT_NEAR(r.distance, 0.0, 1e-12) << "meeting segments, dim " << dim;
      }
    }
  }
}

TEST(closest_points_segment_segment, parallel_segments_give_their_gap_and_points_on_both) {
  const double p0[4] = {0, 0, 0, 0}, p1[4] = {2, 0, 0, 0};
  const double q0[4] = {1, 0.5, 0, 0.5}, q1[4] = {3, 0.5, 0, 0.5};
  const SegmentSegment r = closest_points_segment_segment(p0, p1, q0, q1, 4);
  EXPECT_NEAR(r.distance, std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(2 * r.s, 1 + 2 * r.t, 1e-12);  // opposite points of the overlap
}

TEST(closest_point_triangle, matches_dense_sampling_including_degenerate_triangles) {
  std::mt19937 rng(12);
  constexpr int kSteps = 48;
  for (uint32_t dim : {3u, 4u}) {
    for (int k = 0; k < 60; ++k) {
      Pt a = random_point(rng, dim), b = random_point(rng, dim), c = random_point(rng, dim), p = random_point(rng, dim);
      switch (k % 5) {
        case 1: c = lerp(a, b, 0.3); break;   // collinear
        case 2: c = lerp(a, b, 1.7); break;   // collinear, c outside ab
        case 3: b = a; break;                 // two vertices equal
        case 4: b = a, c = a; break;          // a point
        default: break;
      }
      if (k % 7 == 6) p = bary(a, b, c, 0.2, 0.3);  // on the triangle
      const PointTriangle r = closest_point_triangle(p.data(), a.data(), b.data(), c.data(), dim);
      EXPECT_NEAR(r.bary[0] + r.bary[1] + r.bary[2], 1.0, 1e-12);
      for (double w : r.bary) EXPECT_GE(w, -1e-15);
      EXPECT_NEAR(dist(bary(a, b, c, r.bary[1], r.bary[2]), p), r.distance, 1e-12);
      double sampled = INFINITY;
      for (int i = 0; i <= kSteps; ++i)
        for (int j = 0; i + j <= kSteps; ++j)
          sampled = std::min(sampled, dist(bary(a, b, c, double(i) / kSteps, double(j) / kSteps), p));
      EXPECT_LE(r.distance, sampled + 1e-12) << "dim " << dim << " case " << k;
      EXPECT_GE(r.distance, sampled - (len(a, b) + len(a, c)) / kSteps - 1e-12) << "dim " << dim << " case " << k;
      if (k % 7 == 6) {
        EXPECT_NEAR(r.distance, 0.0, 1e-12);
      }
    }
  }
}

// Brute force over both triangles: a barycentric grid on each.
double sampled_triangle_distance(const Pt* A, const Pt* B, int steps) {
  std::vector<Pt> sa, sb;
  for (int i = 0; i <= steps; ++i)
    for (int j = 0; i + j <= steps; ++j) {
      sa.push_back(bary(A[0], A[1], A[2], double(i) / steps, double(j) / steps));
      sb.push_back(bary(B[0], B[1], B[2], double(i) / steps, double(j) / steps));
    }
  double best = INFINITY;
  for (const Pt& x : sa)
    for (const Pt& y : sb) best = std::min(best, dist(x, y));
  return best;
}

TEST(triangle_triangle_distance, matches_sampling_and_the_r4_embedding_check_primitive) {
  std::mt19937 rng(13);
  constexpr int kSteps = 14;
  for (uint32_t dim : {3u, 4u}) {
    for (int k = 0; k < 24; ++k) {
      Pt A[3], B[3];
      for (auto& p : A) p = random_point(rng, dim);
      for (auto& p : B) p = random_point(rng, dim);
      if (k % 4 == 1) B[2] = lerp(B[0], B[1], 0.5);  // a degenerate (segment) triangle
      if (k % 4 == 2) {                              // B pierces A (meets it at an interior point)
        const Pt x = bary(A[0], A[1], A[2], 0.25, 0.25), off = random_point(rng, dim);
        for (uint32_t i = 0; i < dim; ++i) B[0][i] = x[i] - off[i], B[1][i] = x[i] + off[i];
      }
      const double d = triangle_triangle_distance(A[0].data(), A[1].data(), A[2].data(), B[0].data(), B[1].data(),
                                                  B[2].data(), dim);
      const double sampled = sampled_triangle_distance(A, B, kSteps);
      const double slack = (len(A[0], A[1]) + len(A[0], A[2]) + len(B[0], B[1]) + len(B[0], B[2])) / kSteps;
      EXPECT_LE(d, sampled + 1e-12) << "dim " << dim << " case " << k;
      EXPECT_GE(d, sampled - slack - 1e-12) << "dim " << dim << " case " << k;
      if (k % 4 == 2) {
        EXPECT_NEAR(d, 0.0, 1e-12);
      }
      if (dim == 4) {
        auto v = [](const Pt& p) { return glm::dvec4(p[0], p[1], p[2], p[3]); };
        EXPECT_NEAR(d, triangle_distance_r4(v(A[0]), v(A[1]), v(A[2]), v(B[0]), v(B[1]), v(B[2])), 1e-12);
      }
    }
  }
}

TEST(triangle_triangle_distance, generic_triangles_in_r4_meet_at_an_interior_point) {
  // The xy-plane triangle and the zw-plane triangle, both around the origin: only their
  // interiors meet, so neither edges nor vertices find the contact.
  const double a0[4] = {-1, -1, 0, 0}, a1[4] = {2, -1, 0, 0}, a2[4] = {-1, 2, 0, 0};
  const double b0[4] = {0, 0, -1, -1}, b1[4] = {0, 0, 2, -1}, b2[4] = {0, 0, -1, 2};
  EXPECT_NEAR(triangle_triangle_distance(a0, a1, a2, b0, b1, b2, 4), 0.0, 1e-15);
  const double c0[4] = {0, 0, -1, -1 + 0.25}, c1[4] = {0, 0, 2, -1 + 0.25}, c2[4] = {0, 0, -1, 2 + 0.25};
  EXPECT_NEAR(triangle_triangle_distance(a0, a1, a2, c0, c1, c2, 4), 0.0, 1e-15);  // still inside
  // Moved along x until their planes' meeting point leaves the first triangle: the gap is
  // from B's interior point (5, 0, 0, 0) to A's nearest vertex (2, -1, 0, 0).
  const double d0[4] = {5, 0, -1, -1}, d1[4] = {5, 0, 2, -1}, d2[4] = {5, 0, -1, 2};
  EXPECT_NEAR(triangle_triangle_distance(a0, a1, a2, d0, d1, d2, 4), std::sqrt(10.0), 1e-12);
}

// Two random triangles, or (lying) a small one over the other's plane at a height, tilted a
// little, as a cloth lies on a body's facet.
void random_triangle_pair(std::mt19937& rng, uint32_t dim, bool lying, Pt* A, Pt* B) {
  std::uniform_real_distribution<double> u(-1, 1);
  for (int q = 0; q < 3; ++q) A[q] = random_point(rng, dim);
  for (int q = 0; q < 3; ++q) B[q] = random_point(rng, dim);
  if (!lying) return;
  const Pt c = bary(A[0], A[1], A[2], 0.2 + 0.3 * std::fabs(u(rng)), 0.2 + 0.3 * std::fabs(u(rng)));
  Pt n = random_point(rng, dim);
  const double h = 0.05 * std::fabs(u(rng));
  for (int q = 0; q < 3; ++q)
    for (uint32_t i = 0; i < dim; ++i) B[q][i] = c[i] + 0.1 * (A[q][i] - c[i]) + 0.3 * h * u(rng) + h * n[i];
}

// f(dim, k, A, B, d) for 400 triangle pairs in each of R^3 and R^4 (seeded), every other one
// lying along its partner, with their distance.
template <class F>
void for_triangle_pairs(uint32_t seed, F&& f) {
  std::mt19937 rng(seed);
  for (uint32_t dim : {3u, 4u})
    for (int k = 0; k < 400; ++k) {
      Pt A[3], B[3];
      random_triangle_pair(rng, dim, k % 2 == 1, A, B);
      f(dim, k, A, B,
        triangle_triangle_distance(A[0].data(), A[1].data(), A[2].data(), B[0].data(), B[1].data(), B[2].data(), dim));
    }
}

// The capped distance against the full one: exact below the cap, a lower bound of at least
// the cap above it, on random pairs and on pairs lying along each other (a small triangle
// over a large one, nearly parallel, as a cloth lies on a body's facet), in R^3 and R^4.
TEST(triangle_triangle_distance_below, is_the_distance_below_the_cap_and_a_lower_bound_of_at_least_it_above) {
  for_triangle_pairs(29, [](uint32_t dim, int k, const Pt* A, const Pt* B, double d) {
    for (double f : {0.0, 0.3, 0.9, 0.999, 1.001, 1.5, 4.0, -1.0}) {
      const double cap = f < 0 ? INFINITY : f * d;
      const double r = triangle_triangle_distance_below(A[0].data(), A[1].data(), A[2].data(), B[0].data(),
                                                        B[1].data(), B[2].data(), cap, dim);
      EXPECT_LE(r, d * (1 + 1e-12) + 1e-15) << "dim " << dim << " case " << k << " cap " << f;
      if (d < cap) {
        EXPECT_NEAR(r, d, 1e-12 * (1 + d)) << "dim " << dim << " case " << k << " cap " << f;
      }
      EXPECT_GE(r, std::min(d, cap) * (1 - 1e-12) - 1e-15) << "dim " << dim << " case " << k << " cap " << f;
    }
  });
}

// The direction between the closest points that the capped distance gives: a unit vector
// along which the triangles' projections lie as far apart as their distance (within
// rounding), on the same random and lying-along pairs, whenever the distance is below the
// cap and positive; the gap along it never exceeds the distance.
TEST(triangle_triangle_distance_below, gives_the_direction_along_which_the_projections_are_the_distance_apart) {
  int along = 0;
  for_triangle_pairs(31, [&](uint32_t dim, int k, const Pt* A, const Pt* B, double d) {
    for (double f : {0.5, 1.5, -1.0}) {
      const double cap = f < 0 ? INFINITY : f * d;
      double n[4] = {0, 0, 0, 0};
      triangle_triangle_distance_below(A[0].data(), A[1].data(), A[2].data(), B[0].data(), B[1].data(),
                                       B[2].data(), cap, dim, n);
      double nn = 0, hi = -INFINITY, lo = INFINITY;
      for (uint32_t i = 0; i < dim; ++i) nn += n[i] * n[i];
      for (int q = 0; q < 3; ++q) {
        double pa = 0, pb = 0;
        for (uint32_t i = 0; i < dim; ++i) pa += n[i] * A[q][i], pb += n[i] * B[q][i];
        hi = std::max(hi, pa);
        lo = std::min(lo, pb);
      }
      if (nn == 0) continue;  // none given (only when the capped search found no candidate)
      EXPECT_NEAR(nn, 1.0, 1e-12) << "dim " << dim << " case " << k << " cap " << f;
      EXPECT_LE(lo - hi, d * (1 + 1e-12) + 1e-12) << "dim " << dim << " case " << k << " cap " << f;
      if (d < cap && d > 1e-9) {
        EXPECT_NEAR(lo - hi, d, 1e-9 * (1 + d)) << "dim " << dim << " case " << k << " cap " << f;
        ++along;
      }
    }
  });
  EXPECT_GT(along, 1000);  // the direction was checked on most pairs
}

TEST(segment_triangle_distance, a_segment_piercing_a_triangle_in_3d_is_at_distance_zero) {
  const double a[3] = {-1, -1, 0}, b[3] = {2, -1, 0}, c[3] = {-1, 2, 0};
  const double p0[3] = {0.1, 0.1, -1}, p1[3] = {0.1, 0.1, 1};
  EXPECT_NEAR(segment_triangle_distance(p0, p1, a, b, c, 3), 0.0, 1e-15);
  const double q0[3] = {0.1, 0.1, 0.5}, q1[3] = {0.1, 0.1, 1};
  EXPECT_NEAR(segment_triangle_distance(q0, q1, a, b, c, 3), 0.5, 1e-15);
}

TEST(proximity, an_unsupported_dimension_gives_nan_not_a_wrong_distance) {
  double p[17] = {}, q[17] = {};
  q[0] = 1;
  EXPECT_TRUE(std::isnan(closest_points_segment_segment(p, q, p, q, 17).distance));
  EXPECT_TRUE(std::isnan(closest_point_triangle(p, p, q, q, 0).distance));
  EXPECT_TRUE(std::isnan(triangle_triangle_distance(p, p, q, q, p, q, 17)));
}

}  // namespace
}  // namespace sb::core
