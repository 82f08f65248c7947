// Tests of host/core/so4.h: plane rotations, SO(4) angles, cross4, projection, parse_view.
#include "core/so4.h"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

namespace sb::core {
namespace {

constexpr double PI = std::numbers::pi;

double max_abs_diff(const glm::dmat4& a, const glm::dmat4& b) {
  double e = 0.0;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) e = std::max(e, std::abs(a[c][r] - b[c][r]));
  return e;
}

double max_abs_diff(const glm::dvec3& a, const glm::dvec3& b) {
  return std::max({std::abs(a.x - b.x), std::abs(a.y - b.y), std::abs(a.z - b.z)});
}

std::array<double, 6> random_angles(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> angle(-PI, PI);
  std::array<double, 6> a;
  for (double& x : a) x = angle(rng);
  return a;
}

glm::dvec4 random_vec(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return {u(rng), u(rng), u(rng), u(rng)};
}

const glm::dvec4 E[4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};

TEST(plane_rotation, xw_by_half_pi_maps_x_to_w) {
  const glm::dmat4 r = plane_rotation(Plane::XW, PI / 2);
  const glm::dvec4 x = r * E[0];
  EXPECT_NEAR(glm::distance(x, E[3]), 0.0, 1e-15);
  // and w to -x, leaving y and z alone
  EXPECT_NEAR(glm::distance(r * E[3], -E[0]), 0.0, 1e-15);
  EXPECT_EQ(r * E[1], E[1]);
  EXPECT_EQ(r * E[2], E[2]);
}

TEST(plane_rotation, every_plane_maps_a_towards_b_and_is_a_rotation) {
  const int axes[6][2] = {{0, 1}, {1, 2}, {2, 0}, {0, 3}, {1, 3}, {2, 3}};
  for (int p = 0; p < 6; ++p) {
    const glm::dmat4 r = plane_rotation(Plane(p), 0.3);
    const glm::dvec4 expect = std::cos(0.3) * E[axes[p][0]] + std::sin(0.3) * E[axes[p][1]];
    EXPECT_NEAR(glm::distance(r * E[axes[p][0]], expect), 0.0, 1e-15) << plane_name(Plane(p));
    EXPECT_LT(orthonormality_error(r), 1e-15);
    EXPECT_NEAR(glm::determinant(r), 1.0, 1e-15);
  }
}

TEST(parse_plane, names_round_trip_and_reversed_names_parse) {
  for (int p = 0; p < 6; ++p) EXPECT_EQ(parse_plane(plane_name(Plane(p))), Plane(p));
  EXPECT_EQ(parse_plane("wx"), Plane::XW);
  EXPECT_EQ(parse_plane("XZ"), Plane::ZX);
  EXPECT_FALSE(parse_plane("xx"));
  EXPECT_FALSE(parse_plane("xq"));
  EXPECT_FALSE(parse_plane("xyz"));
  EXPECT_FALSE(parse_plane(""));
}

TEST(so4_from_angles, applies_planes_in_order_xy_first) {
  std::array<double, 6> a{0.1, 0.2, 0.3, 0.4, 0.5, 0.6};
  glm::dmat4 expect(1.0);
  for (int p = 0; p < 6; ++p) expect = plane_rotation(Plane(p), a[p]) * expect;
  EXPECT_LT(max_abs_diff(so4_from_angles(a), expect), 1e-15);
}

TEST(so4_from_angles, two_plane_composition_by_hand) {
  // R = XW(pi/2) * XY(pi/2): x -XY-> y (XW leaves y); y -XY-> -x -XW-> -w.
  const glm::dmat4 r = so4_from_angles({PI / 2, 0, 0, PI / 2, 0, 0});
  EXPECT_NEAR(glm::distance(r * E[0], E[1]), 0.0, 1e-15);
  EXPECT_NEAR(glm::distance(r * E[1], -E[3]), 0.0, 1e-15);
}

TEST(angles_from_so4, round_trips_random_rotations) {
  std::mt19937_64 rng(42);
  double worst = 0.0;
  for (int i = 0; i < 10000; ++i) {
    const glm::dmat4 r = so4_from_angles(random_angles(rng));
    worst = std::max(worst, max_abs_diff(so4_from_angles(angles_from_so4(r)), r));
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_LT(worst, 1e-13);  // in practice, a few ulps
}

TEST(angles_from_so4, round_trips_degenerate_rotations) {
  // Gimbal-lock-like cases: the w column along an axis, angles of exactly +-pi/2 and pi.
  const std::array<double, 6> cases[] = {
      {0, 0, 0, 0, 0, 0},       {0, 0, 0, PI / 2, 0, 0}, {0.3, 0.2, 0.1, -PI / 2, 0.4, 0.5},
      {0, PI / 2, 0, 0, PI / 2, 0}, {PI, PI, PI, PI, PI, PI}, {0.1, 0.2, PI / 2, 0.3, -PI / 2, 0.4},
  };
  for (const auto& a : cases) {
    const glm::dmat4 r = so4_from_angles(a);
    EXPECT_LT(max_abs_diff(so4_from_angles(angles_from_so4(r)), r), 1e-12);
  }
}

TEST(angles_from_so4, round_trips_products_not_made_by_so4_from_angles) {
  // Any SO(4) decomposes this way, e.g. products of rotations in arbitrary plane order.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(-PI, PI);
  std::uniform_int_distribution<int> plane(0, 5);
  for (int i = 0; i < 1000; ++i) {
    glm::dmat4 r(1.0);
    for (int k = 0; k < 10; ++k) r = plane_rotation(Plane(plane(rng)), angle(rng)) * r;
    EXPECT_LT(max_abs_diff(so4_from_angles(angles_from_so4(r)), r), 1e-12);
  }
}

TEST(reorthonormalize, stays_orthonormal_over_a_million_compositions) {
  std::mt19937_64 rng(1);
  std::vector<glm::dmat4> steps;
  for (int i = 0; i < 16; ++i) steps.push_back(so4_from_angles(random_angles(rng)));
  glm::dmat4 r(1.0);
  double worst_drift = 0.0, worst_after = 0.0;
  for (int i = 1; i <= 1000000; ++i) {
    r = r * steps[size_t(i) % steps.size()];
    if (i % 100 == 0) {
      worst_drift = std::max(worst_drift, orthonormality_error(r));
      r = reorthonormalize(r);
      worst_after = std::max(worst_after, orthonormality_error(r));
    }
  }
  EXPECT_LT(worst_drift, 1e-12);  // 100 products drift a few ulps each
  EXPECT_LT(worst_after, 1e-12);
  EXPECT_NEAR(glm::determinant(r), 1.0, 1e-12);
}

TEST(reorthonormalize, repairs_drift_and_fixes_a_reflection) {
  std::mt19937_64 rng(3);
  const glm::dmat4 r = so4_from_angles(random_angles(rng));
  glm::dmat4 noisy = r;
  for (int c = 0; c < 4; ++c) noisy[c] += 1e-6 * random_vec(rng);
  const glm::dmat4 q = reorthonormalize(noisy);
  EXPECT_LT(orthonormality_error(q), 1e-15);
  EXPECT_LT(max_abs_diff(q, r), 1e-5);
  glm::dmat4 reflection = r;
  reflection[3] = -reflection[3];
  EXPECT_NEAR(glm::determinant(reorthonormalize(reflection)), 1.0, 1e-14);
}

TEST(reorthonormalize, is_total_denormal_columns_keep_their_direction_and_dead_ones_are_completed) {
  // A scene's rotation with a 1e-320 entry on the diagonal: the column's squared length
  // underflows to 0, which divided it by zero and turned the whole view into NaN (then
  // the crossing analysis of that view asked for gigabytes).
  glm::dmat4 tiny(1.0);
  tiny[0][0] = 1e-320;
  const glm::dmat4 q = reorthonormalize(tiny);
  EXPECT_LT(max_abs_diff(q, glm::dmat4(1.0)), 1e-15);
  std::mt19937_64 rng(5);
  const glm::dmat4 r = so4_from_angles(random_angles(rng));
  std::vector<glm::dmat4> bad;
  bad.push_back(glm::dmat4(0.0));               // all zero
  bad.push_back(r), bad.back()[2] = r[1];       // two equal columns
  bad.push_back(r), bad.back()[3] = glm::dvec4(0.0);
  bad.push_back(r), bad.back()[1] *= 1e-300;    // tiny but independent: kept
  bad.push_back(r), bad.back()[0] = glm::dvec4(std::nan(""), 0, 0, 0);
  bad.push_back(r), bad.back()[3] = glm::dvec4(HUGE_VAL, 1, 0, 0);
  for (size_t i = 0; i < bad.size(); ++i) {
    const glm::dmat4 p = reorthonormalize(bad[i]);
    for (int c = 0; c < 4; ++c)
      for (int k = 0; k < 4; ++k) ASSERT_TRUE(std::isfinite(p[c][k])) << "case " << i;
    EXPECT_LT(orthonormality_error(p), 1e-14) << "case " << i;
    EXPECT_NEAR(glm::determinant(p), 1.0, 1e-14) << "case " << i;
  }
  EXPECT_LT(max_abs_diff(reorthonormalize(bad[3]), r), 1e-12);  // the tiny column's direction
  EXPECT_LT(glm::length(reorthonormalize(bad[1])[0] - r[0]), 1e-12);  // earlier columns kept
}

TEST(cross4, orthogonal_to_its_inputs_with_positive_orientation) {
  std::mt19937_64 rng(11);
  for (int i = 0; i < 10000; ++i) {
    const glm::dvec4 a = random_vec(rng), b = random_vec(rng), c = random_vec(rng);
    const glm::dvec4 r = cross4(a, b, c);
    const double scale = glm::length(r) * std::max({glm::length(a), glm::length(b), glm::length(c)});
    EXPECT_LT(std::abs(glm::dot(r, a)), 1e-14 * scale + 1e-300);
    EXPECT_LT(std::abs(glm::dot(r, b)), 1e-14 * scale + 1e-300);
    EXPECT_LT(std::abs(glm::dot(r, c)), 1e-14 * scale + 1e-300);
    EXPECT_GT(glm::determinant(glm::dmat4(a, b, c, r)), 0.0);
    // |r| is the 3-volume: sqrt of the Gram determinant of a, b, c.
    const glm::dmat3 gram(glm::dot(a, a), glm::dot(a, b), glm::dot(a, c), glm::dot(b, a),
                          glm::dot(b, b), glm::dot(b, c), glm::dot(c, a), glm::dot(c, b),
                          glm::dot(c, c));
    EXPECT_NEAR(glm::length(r), std::sqrt(std::max(0.0, glm::determinant(gram))), 1e-12);
  }
}

TEST(cross4, basis_vectors_follow_the_sign_convention) {
  EXPECT_EQ(cross4(E[0], E[1], E[2]), E[3]);  // det[x y z w] = +1
  EXPECT_EQ(cross4(E[1], E[2], E[3]), -E[0]);  // det[y z w -x] = +1
  EXPECT_EQ(cross4(E[1], E[0], E[2]), -E[3]);  // swapping two inputs flips it
  EXPECT_EQ(cross4(E[0], E[0], E[2]), glm::dvec4(0.0));
}

TEST(project, orthographic_known_points) {
  View4 v;
  const ShadowPoint a = project(v, {1, 2, 3, 4});
  EXPECT_EQ(a.position, glm::dvec3(1, 2, 3));
  EXPECT_EQ(a.w, 4.0);
  v.rotation = plane_rotation(Plane::XW, PI / 2);  // e_x goes to pure depth
  const ShadowPoint b = project(v, {1, 0, 0, 0});
  EXPECT_LT(max_abs_diff(b.position, glm::dvec3(0.0)), 1e-15);
  EXPECT_NEAR(b.w, 1.0, 1e-15);
}

TEST(project, perspective_known_points) {
  View4 v;
  v.projection = Projection::Perspective;
  v.eye_distance = 5.0;
  // s = d / (d - w) = 5 / 4
  const ShadowPoint a = project(v, {1, 2, 3, 1});
  EXPECT_LT(max_abs_diff(a.position, glm::dvec3(1.25, 2.5, 3.75)), 1e-15);
  EXPECT_EQ(a.w, 1.0);
  // s = 5 / 10: points behind the origin shrink
  const ShadowPoint b = project(v, {2, 0, -4, -5});
  EXPECT_LT(max_abs_diff(b.position, glm::dvec3(1, 0, -2)), 1e-15);
  EXPECT_EQ(b.w, -5.0);
  // Rotation first: XW(pi/2) maps w to -x, so (0,0,0,2) -> (-2,0,0,0) and s = 1.
  v.rotation = plane_rotation(Plane::XW, PI / 2);
  const ShadowPoint c = project(v, {0, 0, 0, 2});
  EXPECT_LT(max_abs_diff(c.position, glm::dvec3(-2, 0, 0)), 1e-15);
  EXPECT_NEAR(c.w, 0.0, 1e-15);
}

TEST(project_tangent, known_value_and_matches_finite_differences) {
  View4 v;
  v.projection = Projection::Perspective;
  v.eye_distance = 5.0;
  // d/dw [x d / (d - w)] = x d / (d - w)^2 = 5 / 16 at x = w = 1.
  EXPECT_LT(max_abs_diff(project_tangent(v, {1, 0, 0, 1}, {0, 0, 0, 1}), glm::dvec3(0.3125, 0, 0)),
            1e-15);
  std::mt19937_64 rng(5);
  for (Projection proj : {Projection::Orthographic, Projection::Perspective}) {
    v.projection = proj;
    for (int i = 0; i < 1000; ++i) {
      v.rotation = so4_from_angles(random_angles(rng));
      const glm::dvec4 p = random_vec(rng), t = random_vec(rng);
      const double h = 1e-5;
      const glm::dvec3 fd =
          (project(v, p + h * t).position - project(v, p - h * t).position) / (2 * h);
      EXPECT_LT(max_abs_diff(project_tangent(v, p, t), fd), 1e-8);
    }
  }
}

TEST(parse_view, applies_tokens_left_to_right) {
  std::string err;
  const auto r = parse_view("xw=0.7,yz=0.3", &err);
  ASSERT_TRUE(r) << err;
  EXPECT_LT(max_abs_diff(*r, plane_rotation(Plane::YZ, 0.3) * plane_rotation(Plane::XW, 0.7)),
            1e-15);
  const auto spaced = parse_view(" xw = 0.7 , yz=0.3 ", &err);
  ASSERT_TRUE(spaced) << err;
  EXPECT_LT(max_abs_diff(*spaced, *r), 1e-15);
  const auto reversed = parse_view("wx=0.7", &err);
  ASSERT_TRUE(reversed) << err;
  EXPECT_LT(max_abs_diff(*reversed, plane_rotation(Plane::XW, -0.7)), 1e-15);
  const auto none = parse_view("", &err);
  ASSERT_TRUE(none);
  EXPECT_EQ(*none, glm::dmat4(1.0));
}

TEST(parse_view, errors_name_the_bad_token) {
  struct Case {
    const char* spec;
    const char* must_mention;
  };
  const Case cases[] = {
      {"xw=0.7,xq=1", "\"xq\""},    {"xw=0.7,xq=1", "token 2"}, {"xw", "no '='"},
      {"xw=abc", "\"abc\""},        {"xw=", "no valid angle"},  {"xw=0.7,,yz=1", "token 2 is empty"},
      {"xw=1e999", "\"1e999\""},    {"xx=1", "\"xx\""},         {"xw=0.7x", "\"0.7x\""},
      {"xw=0.7,", "token 2 is empty"},
  };
  for (const Case& c : cases) {
    std::string err;
    EXPECT_FALSE(parse_view(c.spec, &err)) << c.spec;
    EXPECT_NE(err.find(c.must_mention), std::string::npos) << c.spec << " -> " << err;
    EXPECT_NE(err.find(c.spec), std::string::npos) << err;  // quotes the whole spec too
  }
  EXPECT_FALSE(parse_view("nope", nullptr));  // no error sink: still fails cleanly
}

TEST(checked_rotation, refuses_what_is_not_a_rotation_and_says_why) {
  struct Case {
    const char* name;
    glm::dmat4 m;
    const char* must_mention;
  };
  glm::dmat4 rank3(1.0);
  rank3[3] = rank3[2];  // two equal columns
  glm::dmat4 nan(1.0);
  nan[1][2] = std::nan("");
  glm::dmat4 inf(1.0);
  inf[0][0] = INFINITY;
  glm::dmat4 reflection(1.0);
  reflection[3][3] = -1.0;
  glm::dmat4 huge(1.0);
  huge[0][0] = 1e300;  // finite, but R^T R overflows
  const Case cases[] = {
      {"all zero", glm::dmat4(0.0), "orthonormal"},   {"rank deficient", rank3, "orthonormal"},
      {"scaled", glm::dmat4(2.0), "orthonormal"},     {"NaN", nan, "(2, 1) is not finite"},
      {"infinite", inf, "not finite"},                 {"reflection", reflection, "determinant -1"},
      {"overflowing", huge, "orthonormal"},
      {"sheared", plane_rotation(Plane::XW, 0.3) + glm::dmat4(glm::dvec4(0), glm::dvec4(0.01, 0, 0, 0),
                                                             glm::dvec4(0), glm::dvec4(0)),
       "orthonormal"},
  };
  for (const Case& c : cases) {
    std::string why;
    EXPECT_FALSE(checked_rotation(c.m, &why)) << c.name;
    EXPECT_NE(why.find(c.must_mention), std::string::npos) << c.name << " -> " << why;
  }
  EXPECT_FALSE(checked_rotation(glm::dmat4(0.0), nullptr));  // no sink: still refused
}

TEST(checked_rotation, takes_a_rotation_with_drift_and_returns_it_exact) {
  const glm::dmat4 r = so4_from_angles({0.3, -0.2, 0.9, 0.7, -1.1, 0.4});
  std::string why;
  const auto same = checked_rotation(r, &why);
  ASSERT_TRUE(same) << why;
  EXPECT_LT(max_abs_diff(*same, r), 1e-14);
  // Four-digit entries, as a hand-written scene holds: accepted and made orthonormal.
  glm::dmat4 typed = r;
  for (int c = 0; c < 4; ++c)
    for (int k = 0; k < 4; ++k) typed[c][k] = std::round(typed[c][k] * 1e4) / 1e4;
  ASSERT_GT(orthonormality_error(typed), 1e-6);
  const auto fixed = checked_rotation(typed, &why);
  ASSERT_TRUE(fixed) << why;
  EXPECT_LT(orthonormality_error(*fixed), 1e-14);
  EXPECT_GT(glm::determinant(*fixed), 0.0);
  EXPECT_LT(max_abs_diff(*fixed, r), 1e-3);
}

}  // namespace
}  // namespace sb::core
