// camera: the object framed in the part of the window the side panel leaves free, in
// every 4D view and at any window size.
#include "render/camera.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>

#include "core/so4.h"
#include "render/ui_panels.h"
#include "torus_fixture.h"

namespace sb::render {
namespace {

// A random SO(4) rotation: six plane angles, uniform in [-pi, pi).
core::View4 random_view(std::mt19937& rng, bool perspective) {
  std::uniform_real_distribution<double> a(-M_PI, M_PI);
  std::array<double, 6> angles{};
  for (double& x : angles) x = a(rng);
  core::View4 v;
  v.rotation = core::so4_from_angles(angles);
  v.projection = perspective ? core::Projection::Perspective : core::Projection::Orthographic;
  v.eye_distance = 3.0;
  return v;
}

// Screen bounds (fractions of the window, y down) of the shadow of s under view.
FreeArea shadow_bounds(const core::Surface& s, const core::View4& view, const Camera3& cam, int w, int h) {
  const glm::dmat4 m = cam.projection(double(w) / double(h)) * cam.view();
  FreeArea b{1e9, 1e9, -1e9, -1e9};
  for (const glm::dvec4& p : s.positions) {
    const glm::dvec4 c = m * glm::dvec4(core::project(view, p).position, 1.0);
    EXPECT_GT(c.w, 0.0) << "a shadow point behind the camera";
    const double x = 0.5 * (c.x / c.w + 1.0), y = 0.5 * (1.0 - c.y / c.w);
    b.x0 = std::min(b.x0, x), b.x1 = std::max(b.x1, x);
    b.y0 = std::min(b.y0, y), b.y1 = std::max(b.y1, y);
  }
  return b;
}

TEST(camera, framing_keeps_the_shadow_inside_the_area_the_panel_leaves_free) {
  const core::Surface torus = test::clifford_torus(40, 40);
  double r4 = 0;
  for (const auto& p : torus.positions) r4 = std::max(r4, glm::length(p));
  std::mt19937 rng(20240531);
  for (const auto [w, h] : {std::array<int, 2>{1024, 768}, std::array<int, 2>{640, 900}}) {
    double px, py, pw, ph;
    initial_panel_rect(w, h, &px, &py, &pw, &ph);
    const FreeArea free = free_area_beside(px, px + pw, 30.0, w, h);
    ASSERT_GE(free.x0, (px + pw) / w - 1e-12) << "the free area starts right of the panel";
    for (int k = 0; k < 20; ++k) {
      const bool perspective = k % 2 == 1;
      const core::View4 view = random_view(rng, perspective);
      // The bound the frame loop uses: 4D radius, grown by d / (d - r) in perspective.
      const double r = perspective ? r4 * view.eye_distance / (view.eye_distance - r4) : r4;
      Camera3 cam;
      cam.lens_shift_ndc = framing_lens_shift(free);
      cam.distance = framing_distance(cam, r, w, h, free);
      const FreeArea b = shadow_bounds(torus, view, cam, w, h);
      EXPECT_GE(b.x0, free.x0) << w << "x" << h << " view " << k;
      EXPECT_LE(b.x1, free.x1) << w << "x" << h << " view " << k;
      EXPECT_GE(b.y0, free.y0) << w << "x" << h << " view " << k;
      EXPECT_LE(b.y1, free.y1) << w << "x" << h << " view " << k;
      // Framed, not lost in a corner: the shadow spans a good part of the free area.
      EXPECT_GT(std::max((b.x1 - b.x0) / (free.x1 - free.x0), (b.y1 - b.y0) / (free.y1 - free.y0)), 0.3);
    }
  }
}

TEST(camera, lens_shift_puts_the_target_at_the_centre_of_the_area) {
  const FreeArea area{0.4, 0.0, 1.0, 0.95};
  Camera3 cam;
  cam.target = {0.3, -0.2, 0.1};
  cam.lens_shift_ndc = framing_lens_shift(area);
  const glm::dvec4 c = cam.projection(4.0 / 3.0) * cam.view() * glm::dvec4(cam.target, 1.0);
  EXPECT_NEAR(0.5 * (c.x / c.w + 1.0), 0.7, 1e-12);
  EXPECT_NEAR(0.5 * (1.0 - c.y / c.w), 0.475, 1e-12);
}

TEST(camera, free_area_is_the_wider_side_of_the_panel) {
  const FreeArea left_panel = free_area_beside(8, 408, 30, 1024, 768);
  EXPECT_NEAR(left_panel.x0, 408.0 / 1024.0, 1e-12);
  EXPECT_EQ(left_panel.x1, 1.0);
  EXPECT_NEAR(left_panel.y1, 1.0 - 30.0 / 768.0, 1e-12);
  const FreeArea right_panel = free_area_beside(700, 1016, 30, 1024, 768);
  EXPECT_EQ(right_panel.x0, 0.0);
  EXPECT_NEAR(right_panel.x1, 700.0 / 1024.0, 1e-12);
}

}  // namespace
}  // namespace sb::render
