// The colouring mode on the pixels: the spun trefoil's broken surface diagram in a generic
// view, its sheets painted in a non-trivial Fox 3-colouring through the renderer's surface
// shader, shows exactly three sheet hues (the lighting changes brightness, not hue); the
// round sphere, which has only the trivial colourings, gets nothing to paint and one hue.
// The same for curves: the trefoil's arcs in a non-trivial 3-colouring show three hues on
// its line, its tube and the knot-diagram strokes; the unknot is drawn in its own colour.
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include <core/knots/colourings.h>
#include <core/surface_diagram.h>

#include "gl_fixture.h"
#include "knot_fixtures.h"
#include "render/crossing_marks.h"
#include "render/knot_diagram.h"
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

using test::generic_view;
using test::open_view;

// Hue in degrees, or -1 for a pixel too grey to have one (background, highlights).
double hue_of(const uint8_t* p) {
  const double r = p[0], g = p[1], b = p[2];
  const double mx = std::max({r, g, b}), mn = std::min({r, g, b});
  if (mx - mn < 0.25 * mx || mx < 30) return -1;
  double h = mx == r ? (g - b) / (mx - mn) : mx == g ? 2 + (b - r) / (mx - mn) : 4 + (r - g) / (mx - mn);
  h *= 60;
  return h < 0 ? h + 360 : h;
}

// The hues (to 30 degrees) that more than 1 / share_divisor of the coloured pixels of the
// render show.
std::set<int> picture_hues(Renderer& renderer, const RenderOptions& o, size_t* coloured_out,
                           size_t share_divisor = 50) {
  OffscreenTarget target;
  std::string error;
  EXPECT_TRUE(target.create(W, H, &error)) << error;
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
    if (n > coloured / share_divisor) hues.insert(bin * 30);
  *coloured_out = coloured;
  return hues;
}

// The hues (to 30 degrees) that at least 1% of the surface's coloured pixels show.
std::set<int> sheet_hues(const core::Surface& s, const core::View4& view, int* painted_n) {
  Renderer renderer;
  std::string error;
  EXPECT_TRUE(renderer.init(&error)) << error;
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
  size_t coloured = 0;
  const std::set<int> hues = picture_hues(renderer, o, &coloured, 100);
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


// A curve's colours as the colouring mode computes them: its diagram in view, the first
// non-trivial colouring's colour per segment (empty: none).
std::vector<glm::vec3> curve_colours(const core::Curve& c, const core::View4& view, int* n) {
  std::string error;
  const auto d = core::knots::analyse({&c}, view, &error);
  EXPECT_TRUE(d) << error;
  if (!d) return {};
  EXPECT_FALSE(d->perturbed) << d->note;
  const core::knots::KnotColourings k = core::knots::knot_colourings(*d);
  const auto per_curve = core::knots::colouring_segment_colours(*d, k, {&c}, n);
  return per_curve.empty() ? std::vector<glm::vec3>{} : per_curve[0];
}

// The trefoil's shadow with heights that do not alternate: a diagram of the unknot with
// crossings (the colouring is of the knot, not of how tangled the picture looks).
core::Curve unknot_with_crossings(int n) {
  core::Curve c = test::trefoil(n);
  for (int i = 0; i < n; ++i) c.positions[i].z = 0.6 * std::sin(2 * 3.14159265358979 * i / n);
  return c;
}

TEST(colouring_mode, the_trefoils_arcs_show_three_hues_on_its_line_tube_and_knot_diagram) {
  if (!test::have_display() || !test::gl_window()) GTEST_SKIP() << "No DISPLAY: run under xvfb-run -a.";
  const core::Curve c = test::trefoil(600);
  core::View4 view;
  view.rotation = core::so4_from_angles({0.3, 0.2, 0.1, 0.0, 0.0, 0.0});
  int n = 0;
  const std::vector<glm::vec3> colours = curve_colours(c, view, &n);
  EXPECT_EQ(n, 3);
  ASSERT_EQ(colours.size(), c.positions.size());
  Renderer renderer;
  std::string error;
  ASSERT_TRUE(renderer.init(&error)) << error;
  renderer.set_view(view);
  ItemStyle style;
  style.line_width_px = 6.0f;
  const ItemHandle item = renderer.add_curve(c, style);
  EXPECT_FALSE(renderer.set_curve_colours(item, std::vector<glm::vec3>(7))) << "a count not the curve's is refused";
  ASSERT_TRUE(renderer.set_curve_colours(item, colours));
  RenderOptions o;
  o.colouring.on = true;
  size_t coloured = 0;
  // fox_colour's three: red, green, blue, 120 degrees apart; the item's own orange is gone.
  EXPECT_EQ(picture_hues(renderer, o, &coloured), (std::set<int>{0, 120, 240})) << "line";
  EXPECT_GT(coloured, size_t(500));
  o.tube.on = true;
  o.tube.radius = 0.15;
  EXPECT_EQ(picture_hues(renderer, o, &coloured), (std::set<int>{0, 120, 240})) << "tube";
  EXPECT_GT(coloured, size_t(2000));
  // The knot-diagram strokes take the same colours for their lines.
  KnotDiagramStyle ks;
  const std::vector<std::vector<glm::vec3>> per_curve{colours};
  ks.segment_colours = &per_curve;
  std::set<std::array<float, 3>> line_colours;
  const auto strokes = knot_diagram_strokes({&c}, view, renderer.shadow_to_clip(W, H), W, H, ks);
  for (const KnotStrokeVertex& v : strokes)
    if (v.colour != ks.background) line_colours.insert({v.colour.r, v.colour.g, v.colour.b});
  EXPECT_EQ(line_colours.size(), 3u);
  // Dropped again: the plain colour.
  ASSERT_TRUE(renderer.set_curve_colours(item, {}));
  o.tube.on = false;
  EXPECT_EQ(picture_hues(renderer, o, &coloured).size(), 1u);
}

TEST(colouring_mode, the_unknot_is_drawn_plain) {
  if (!test::have_display() || !test::gl_window()) GTEST_SKIP() << "No DISPLAY: run under xvfb-run -a.";
  const core::Curve c = unknot_with_crossings(600);
  core::View4 view;
  view.rotation = core::so4_from_angles({0.3, 0.2, 0.1, 0.0, 0.0, 0.0});
  std::string why;
  const auto d = core::knots::analyse({&c}, view, &why);
  ASSERT_TRUE(d) << why;
  EXPECT_GE(d->crossings.size(), 3u) << "a diagram with crossings";
  int n = -1;
  const std::vector<glm::vec3> colours = curve_colours(c, view, &n);
  EXPECT_TRUE(colours.empty()) << "only the trivial colourings";
  EXPECT_EQ(n, -1);
  Renderer renderer;
  std::string error;
  ASSERT_TRUE(renderer.init(&error)) << error;
  renderer.set_view(view);
  ItemStyle style;
  style.line_width_px = 6.0f;
  const ItemHandle item = renderer.add_curve(c, style);
  ASSERT_TRUE(renderer.set_curve_colours(item, colours));
  RenderOptions o;
  o.colouring.on = true;
  size_t coloured = 0;
  EXPECT_EQ(picture_hues(renderer, o, &coloured).size(), 1u);
  EXPECT_GT(coloured, size_t(500));
}

}  // namespace
}  // namespace sb::render
