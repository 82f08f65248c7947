// best_view: the knot viewpoint quality [3.5], its optimiser, the neighbourhood-area view
// and the SO(4) view animation. Pure math, no GL.
#include <cmath>
#include <cstdio>
#include <numbers>

#include <gtest/gtest.h>

#include "knot_curves.h"
#include "knot_fixtures.h"
#include "render/best_view.h"

#include <random>

namespace sb::render {
namespace {

constexpr double PI = std::numbers::pi;

core::View4 view_of(const glm::dmat4& r) {
  core::View4 v;
  v.rotation = r;
  return v;
}

// Looking along +y: the shadow's (x, z) shows, and the trefoil's three lobes overlap in
// long, nearly parallel runs (z = -sin 3t is small): many crossed segments.
glm::dmat4 side_view() { return core::plane_rotation(core::Plane::YZ, PI / 2 + 0.01); }

TEST(knot_view_quality, generic_trefoil_view_beats_a_near_degenerate_side_view) {
  const core::Curve k = test::trefoil(240);
  const KnotViewQuality top = knot_view_quality({&k}, view_of(glm::dmat4(1.0)));
  const KnotViewQuality side = knot_view_quality({&k}, view_of(side_view()));
  std::printf("  I(top) = %.3f (%d of %d segments crossed), I(side) = %.3f (%d crossed)\n", top.value,
              top.crossed_segments, top.segments, side.value, side.crossed_segments);
  EXPECT_EQ(top.segments, 240);
  EXPECT_EQ(top.crossed_segments, 6);  // 3 crossings, 2 segments each
  EXPECT_GT(side.crossed_segments, top.crossed_segments);
  EXPECT_GT(top.value, side.value + 1.0);
  // [3.5]: I = entropy + (uncrossed - crossed), entropy <= 0.
  EXPECT_NEAR(top.value, top.entropy + (top.segments - 2 * top.crossed_segments), 1e-9);
  EXPECT_LE(top.entropy, 0.0);
}

TEST(best_knot_view, improves_the_quality_from_a_bad_view_and_never_worsens_a_good_one) {
  const core::Curve k = test::trefoil(160);
  const core::View4 bad = view_of(side_view());
  const BestView b = best_knot_view({&k}, bad);
  std::printf("  side view I = %.3f -> %.3f after %d evaluations\n", b.start_quality, b.quality, b.evaluations);
  EXPECT_GT(b.quality, b.start_quality + 1.0);
  // The reported quality is that of the returned rotation.
  EXPECT_NEAR(knot_view_quality({&k}, view_of(b.rotation)).value, b.quality, 1e-6);
  EXPECT_LT(core::orthonormality_error(b.rotation), 1e-12);
  EXPECT_NEAR(glm::determinant(b.rotation), 1.0, 1e-12);
  // w is untouched: the result only turns the 3D shadow.
  EXPECT_NEAR(b.rotation[3][3], 1.0, 1e-12);
  const BestView g = best_knot_view({&k}, view_of(glm::dmat4(1.0)));
  EXPECT_GE(g.quality, g.start_quality);
}

// A closed braid's axis is object z (knot_curves.cpp: strands circle the z axis). Face-on:
// that axis, after the view, within FACE_ON_DEG of the viewing direction (shadow z, the
// camera's axis), either way (from the back the diagram is the mirror image).
constexpr double FACE_ON_DEG = 10.0;

double axis_angle_to_view_deg(const glm::dmat4& rotation) {
  const glm::dvec3 a = glm::normalize(glm::dvec3(rotation * glm::dvec4(0, 0, 1, 0)));
  return std::acos(std::min(1.0, std::abs(a.z))) * 180.0 / PI;
}

// A uniformly random rotation of R^3 (unit quaternion from four normals), embedded in SO(4).
glm::dmat4 random_rotation3(std::mt19937& rng) {
  std::normal_distribution<double> n;
  double q[4];
  double len = 0;
  for (double& x : q) x = n(rng), len += x * x;
  len = std::sqrt(len);
  const double w = q[0] / len, x = q[1] / len, y = q[2] / len, z = q[3] / len;
  glm::dmat4 r(1.0);
  r[0][0] = 1 - 2 * (y * y + z * z), r[1][0] = 2 * (x * y - z * w), r[2][0] = 2 * (x * z + y * w);
  r[0][1] = 2 * (x * y + z * w), r[1][1] = 1 - 2 * (x * x + z * z), r[2][1] = 2 * (y * z - x * w);
  r[0][2] = 2 * (x * z - y * w), r[1][2] = 2 * (y * z + x * w), r[2][2] = 1 - 2 * (x * x + y * y);
  return r;
}

core::Curve catalogue_knot(const std::string& name, uint32_t points = 400) {
  std::vector<double> xyz;
  std::string error;
  EXPECT_TRUE(knots::knot_curve(name, false, points, &xyz, &error)) << error;
  core::Curve c;
  c.name = name;
  c.source_dim = 3;
  c.closed = true;
  for (size_t i = 0; i + 2 < xyz.size(); i += 3) c.positions.emplace_back(xyz[i], xyz[i + 1], xyz[i + 2], 0.0);
  return c;
}

TEST(best_knot_view, finds_the_catalogue_braids_face_on_from_20_random_starts) {
  // 20 uniformly random starting rotations, dealt round the closed braids of the catalogue
  // (each braid gets one or two; a search costs ~0.3 s in the sanitised debug build).
  std::vector<std::string> braids;
  for (const std::string& name : knots::knot_names())
    if (name != "0_1") braids.push_back(name);  // one strand: the circle, no braid
  std::vector<core::Curve> curves;
  for (const std::string& name : braids) curves.push_back(catalogue_knot(name));
  std::mt19937 rng(52);
  for (int start = 0; start < 20; ++start) {
    const size_t i = size_t(start) % braids.size();
    const core::View4 from = view_of(random_rotation3(rng));
    const BestView b = best_knot_view({&curves[i]}, from);
    const double angle = axis_angle_to_view_deg(b.rotation);
    std::printf("  %s from start %d (axis %.1f deg off): %.2f deg off\n", braids[i].c_str(), start,
                axis_angle_to_view_deg(from.rotation), angle);
    EXPECT_LE(angle, FACE_ON_DEG) << braids[i] << " from start " << start << ": the braid axis is " << angle
                                  << " deg off the view direction";
    EXPECT_GE(b.score, b.start_score) << braids[i];
  }
}

TEST(best_knot_view, the_issue_view_of_5_2_ends_face_on) {
  // --view yz=1.2,zx=0.5 on the closed braid 5_2 used to end oblique, strands close.
  const core::Curve k = catalogue_knot("5_2");
  const glm::dmat4 r = core::plane_rotation(core::Plane::ZX, 0.5) * core::plane_rotation(core::Plane::YZ, 1.2);
  const BestView b = best_knot_view({&k}, view_of(r));
  EXPECT_LE(axis_angle_to_view_deg(b.rotation), FACE_ON_DEG);
  // Face-on the strands are as far apart as anywhere: an oblique view separates them less.
  const double face_on = strand_separation({&k}, view_of(b.rotation));
  const double oblique = strand_separation({&k}, view_of(core::plane_rotation(core::Plane::YZ, 0.6) * b.rotation));
  EXPECT_GT(face_on, oblique + 0.02);
}

TEST(best_area_view, turns_a_patch_seen_edge_on_to_its_full_area) {
  // A unit square in the x-w plane: edge-on (zero shadow area) under the identity view.
  core::Surface s;
  const int n = 4;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) s.positions.emplace_back(double(i) / n, 0.0, 0.0, double(j) / n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const uint32_t a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      s.triangles.push_back({a, b, d});
      s.triangles.push_back({a, d, c});
    }
  const auto faces = faces_near(s, glm::dvec4(0.5, 0, 0, 0.5), 10.0);
  ASSERT_EQ(faces.size(), s.triangles.size());
  const core::View4 v;
  EXPECT_NEAR(shadow_area(s, faces, v), 0.0, 1e-12);
  const BestView b = best_area_view(s, faces, v);
  std::printf("  shadow area %.4f -> %.4f of 1\n", b.start_quality, b.quality);
  EXPECT_GT(b.quality, 0.99);
  EXPECT_LE(b.quality, 1.0 + 1e-9);  // projection never enlarges
  EXPECT_LT(core::orthonormality_error(b.rotation), 1e-12);
}

TEST(ViewAnimation, stays_in_so4_and_moves_smoothly_from_start_to_target) {
  const glm::dmat4 from = core::so4_from_angles({0.3, -0.2, 0.5, 0.9, -1.1, 0.4});
  const glm::dmat4 to = core::so4_from_angles({-1.2, 0.7, 2.0, -0.4, 0.6, 2.5});
  ViewAnimation a;
  a.start(from, to, 1.0);
  const int steps = 200;
  glm::dmat4 prev = a.at(0.0);
  double max_step = 0;
  for (int i = 0; i <= steps; ++i) {
    const glm::dmat4 r = a.at(double(i) / steps);
    ASSERT_LT(core::orthonormality_error(r), 1e-12) << "step " << i;
    ASSERT_NEAR(glm::determinant(r), 1.0, 1e-12) << "step " << i;
    double d = 0;
    for (int c = 0; c < 4; ++c)
      for (int k = 0; k < 4; ++k) d = std::max(d, std::abs(r[c][k] - prev[c][k]));
    max_step = std::max(max_step, d);
    prev = r;
  }
  for (int c = 0; c < 4; ++c)
    for (int k = 0; k < 4; ++k) {
      EXPECT_NEAR(a.at(0.0)[c][k], from[c][k], 1e-12);
      EXPECT_NEAR(a.at(1.0)[c][k], to[c][k], 1e-12);
      EXPECT_NEAR(a.at(0.999999)[c][k], to[c][k], 1e-6);  // no jump at the end
    }
  // 200 steps over a finite path: no step jumps (a smooth path moves ~path/200 per step).
  EXPECT_LT(max_step, 0.1);
  EXPECT_TRUE(a.done(1.0));
  EXPECT_FALSE(a.done(0.5));
}

}  // namespace
}  // namespace sb::render
