// The colouring mode on the pixels: the spun trefoil's broken surface diagram in a generic
// view, its sheets painted in a non-trivial Fox 3-colouring through the renderer's surface
// shader, shows exactly three sheet hues (the lighting changes brightness, not hue); the
// round sphere, which has only the trivial colourings, gets nothing to paint and one hue.
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include <core/surface_diagram.h>

#include "gl_fixture.h"
#include "knot_fixtures.h"
#include "render/crossing_marks.h"
#include "render/renderer.h"

namespace sb::render {
namespace {

constexpr int W = 256, H = 256;

test::PluginHarness& harness() {
  static test::PluginHarness h(SB_TEST_PLUGIN_DIR);
  return h;
}

core::Surface sphere(std::string* error) {
  auto obj = harness().host.create_object("sphere", error);
  if (!obj) return {};
  core::Geometry g;
  if (!loader::build_geometry(*obj, &g, error) || g.surfaces.empty()) return {};
  return g.surfaces[0];
}

core::View4 generic_view() {
  core::View4 v;
  v.rotation = core::so4_from_angles({0.3, 0.2, 0.1, 0.5, 0.4, 0.3});
  return v;
}

// A generic view in which the double curves lie on the visible outside of the shadow (in
// most views they are inside it, and the outer sheet, one colour, hides the others).
core::View4 open_view() {
  core::View4 v;
  v.rotation = core::so4_from_angles({0.6, 1.4, 0.2, 1.3, -0.2, 2.1});
  return v;
}

// Hue in degrees, or -1 for a pixel too grey to have one (background, highlights).
double hue_of(const uint8_t* p) {
  const double r = p[0], g = p[1], b = p[2];
  const double mx = std::max({r, g, b}), mn = std::min({r, g, b});
  if (mx - mn < 0.25 * mx || mx < 30) return -1;
  double h = mx == r ? (g - b) / (mx - mn) : mx == g ? 2 + (b - r) / (mx - mn) : 4 + (r - g) / (mx - mn);
  h *= 60;
  return h < 0 ? h + 360 : h;
}

// The hues (to 30 degrees) that at least 1% of the surface's coloured pixels show.
std::set<int> sheet_hues(const core::Surface& s, const core::View4& view, int* painted_n) {
  Renderer renderer;
  OffscreenTarget target;
  std::string error;
  EXPECT_TRUE(renderer.init(&error)) << error;
  EXPECT_TRUE(target.create(W, H, &error)) << error;
  renderer.set_view(view);
  const ItemHandle item = renderer.add_surface(s);
  const core::SurfaceDiagram d = core::surface_diagram(s, view);
  EXPECT_TRUE(d.has_invariants()) << d.problem;
  SheetColours colours;
  colours.upload(core::colouring_triangle_colours(d, painted_n));
  SurfaceMarks m;
  m.colours_tex = colours.tex();
  EXPECT_TRUE(renderer.set_surface_marks(item, m));
  RenderOptions o;
  o.colouring.on = true;
  renderer.set_options(o);
  target.bind();
  renderer.render(W, H);
  const std::vector<uint8_t> px = read_pixels_rgba(W, H);
  OffscreenTarget::unbind();
  std::map<int, size_t> bins;
  size_t coloured = 0;
  for (size_t i = 0; i < px.size() / 4; ++i) {
    const double h = hue_of(&px[4 * i]);
    if (h < 0) continue;
    ++coloured, ++bins[int(std::lround(h / 30.0)) % 12];
  }
  std::set<int> hues;
  for (const auto& [bin, n] : bins)
    if (n > coloured / 100) hues.insert(bin * 30);
  std::printf("  %zu coloured pixels, %zu hue bins over 1%%\n", coloured, hues.size());
  EXPECT_GT(coloured, size_t(W * H / 20)) << "the surface fills part of the picture";
  return hues;
}

TEST(colouring_mode, the_spun_trefoil_shows_three_sheet_hues) {
  if (!test::have_display() || !test::gl_window()) GTEST_SKIP() << "No DISPLAY: run under xvfb-run -a.";
  std::string error;
  const core::Surface s = test::spun_trefoil(harness(), 0, 0, &error);
  ASSERT_FALSE(s.triangles.empty()) << error;
  int n = 0;
  const std::set<int> hues = sheet_hues(s, open_view(), &n);
  EXPECT_EQ(n, 3);
  // fox_colour's three: red, green, blue, 120 degrees apart.
  EXPECT_EQ(hues, (std::set<int>{0, 120, 240}));
}

TEST(colouring_mode, the_round_sphere_has_one_hue) {
  if (!test::have_display() || !test::gl_window()) GTEST_SKIP() << "No DISPLAY: run under xvfb-run -a.";
  std::string error;
  const core::Surface s = sphere(&error);
  ASSERT_FALSE(s.triangles.empty()) << error;
  int n = -1;
  const std::set<int> hues = sheet_hues(s, generic_view(), &n);
  EXPECT_EQ(hues.size(), 1u) << "only the trivial colourings: drawn in the plain colour";
}

}  // namespace
}  // namespace sb::render
