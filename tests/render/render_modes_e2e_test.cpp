// End-to-end checks of the visual modes on the pixels, under xvfb-run (Mesa
// llvmpipe); skips without a display. Set SB_TEST_OUTPUT_DIR to keep the pictures.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <functional>
#include <numeric>

#include <gtest/gtest.h>

#include "core/surface_diagram.h"
#include "render/crossing_marks.h"
#include "render/renderer.h"
#include "render/screenshot.h"
#include "render/window.h"
#include "torus_fixture.h"

namespace sb::render {
namespace {

constexpr int W = 192, H = 144;
using Pixels = std::vector<uint8_t>;

bool have_display() {
  const char* d = std::getenv("DISPLAY");
  return d && *d;
}

core::View4 view_a() {
  core::View4 v;
  v.rotation = test::plane_rot(1, 2, 0.7) * test::plane_rot(0, 3, 0.4);  // YZ then XW
  return v;
}

// A trefoil in R^3 (w = 0) for the curve modes.
core::Curve trefoil(int n) {
  core::Curve c;
  c.closed = true;
  for (int i = 0; i < n; ++i) {
    const double t = 2.0 * std::numbers::pi * i / n;
    c.positions.push_back({0.4 * (2 + std::cos(3 * t)) * std::cos(2 * t), 0.4 * (2 + std::cos(3 * t)) * std::sin(2 * t),
                           0.4 * std::sin(3 * t), 0.0});
  }
  return c;
}

class ModesE2E : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!have_display()) return;
    WindowOptions o;
    o.width = W, o.height = H, o.visible = false, o.vsync = false, o.imgui = false;
    std::string error;
    window_ = Window::create(o, &error).release();
    ASSERT_NE(window_, nullptr) << error;
  }
  static void TearDownTestSuite() {
    delete window_;
    window_ = nullptr;
  }
  void SetUp() override {
    if (!have_display()) GTEST_SKIP() << "No DISPLAY: run under xvfb-run -a (./test.sh does).";
    ASSERT_NE(window_, nullptr);
    std::string error;
    ASSERT_TRUE(renderer_.init(&error)) << error;
    ASSERT_TRUE(target_.create(W, H, &error)) << error;
    target_.bind();
    renderer_.set_view(view_a());
  }
  void TearDown() override { OffscreenTarget::unbind(); }

  Pixels frame(const RenderOptions& o, const char* keep_as = nullptr) {
    renderer_.set_options(o);
    target_.bind();
    renderer_.render(W, H);
    const char* dir = std::getenv("SB_TEST_OUTPUT_DIR");
    if (keep_as && dir && *dir) {
      std::string error;
      EXPECT_TRUE(save_png(std::string(dir) + "/mode_" + keep_as + ".png", W, H, &error)) << error;
    }
    return read_pixels_rgba(W, H);
  }
  bool is_bg(const Pixels& px, size_t i) const {
    const glm::vec4 bg = renderer_.settings().background;
    int d = 0;
    for (int c = 0; c < 3; ++c) d += std::abs(int(px[4 * i + c]) - int(bg[c] * 255.0f + 0.5f));
    return d <= 12;
  }
  static double difference(const Pixels& a, const Pixels& b) {
    size_t n = 0;
    for (size_t i = 0; i < a.size(); i += 4)
      n += std::abs(int(a[i]) - int(b[i])) + std::abs(int(a[i + 1]) - int(b[i + 1])) +
               std::abs(int(a[i + 2]) - int(b[i + 2])) > 24;
    return double(n) / double(a.size() / 4);
  }

  static inline Window* window_ = nullptr;
  Renderer renderer_;
  OffscreenTarget target_;
};

// [SECTION] every mode changes the picture

TEST_F(ModesE2E, each_surface_mode_changes_the_picture_against_the_plain_render) {
  renderer_.add_surface(test::clifford_torus(40, 40));
  Camera3 cam = renderer_.camera();
  cam.pitch_rad = 0.5;  // look down a little so the floor shadow is visible
  renderer_.set_camera(cam);
  const Pixels plain = frame({}, "plain");
  struct Case {
    const char* name;
    const char* text;
    double min_changed;  // fraction of pixels
  };
  const Case cases[] = {
      {"depth_color", "depth_color", 0.10},     {"screen_door", "screen_door:t=0.6", 0.05},
      {"transparent", "transparent", 0.05},     {"floor_shadow", "floor_shadow:darkness=0.9", 0.02},
      {"wireframe", "wireframe", 0.05},         {"vertices", "vertices:size=3", 0.02},
      {"gizmo", "gizmo:size=40", 0.003},        {"anaglyph", "anaglyph:eye_sep=0.05", 0.05},
      {"tunnel", "tunnel:radius=0.5", 0.02},    {"probe_trail", "probe_trail:width=4", 0.003},
  };
  // The probe: behind the torus, on the line through the picture's centre, so the
  // tunnel has sheets to open; the trail is a circle of samples.
  renderer_.set_probe(glm::dvec3(cam.target), true);
  for (int k = 0; k < 60; ++k) {
    const double a = 2 * std::numbers::pi * k / 59;
    renderer_.add_probe_sample({0.9 * std::cos(a), 0.9 * std::sin(a), 1.5}, std::sin(a));
  }
  for (const Case& c : cases) {
    RenderOptions o;
    std::string error;
    ASSERT_TRUE(parse_render_options(c.text, &o, &error)) << error;
    const Pixels px = frame(o, c.name);
    EXPECT_GT(difference(plain, px), c.min_changed) << c.name;
  }
  // With every mode off again the picture is the plain one (no state left behind).
  EXPECT_LT(difference(plain, frame({})), 1e-4);
}

TEST_F(ModesE2E, tube_replaces_the_ribbon_and_follows_a_view_change) {
  renderer_.add_curve(trefoil(200));
  const Pixels ribbon = frame({}, "ribbon");
  RenderOptions o;
  o.tube.on = true, o.tube.radius = 0.06f;
  const Pixels tube = frame(o, "tube");
  EXPECT_GT(difference(ribbon, tube), 0.03);
  size_t ribbon_px = 0, tube_px = 0;
  for (size_t i = 0; i < size_t(W * H); ++i) ribbon_px += !is_bg(ribbon, i), tube_px += !is_bg(tube, i);
  EXPECT_GT(tube_px, ribbon_px) << "a tube of radius 0.06 is wider than a 2 px ribbon here";
  // A 3D turn of the knot: the tube is rebuilt from the new shadow.
  core::View4 v = view_a();
  v.rotation = test::plane_rot(0, 2, 0.8) * v.rotation;
  renderer_.set_view(v);
  const Pixels turned = frame(o, "tube_turned");
  EXPECT_GT(difference(tube, turned), 0.03);
}

// [SECTION] depth colour: hue follows w

// Hue in degrees, or -1 for a grey pixel.
double hue_of(const uint8_t* p) {
  const double r = p[0], g = p[1], b = p[2];
  const double mx = std::max({r, g, b}), mn = std::min({r, g, b});
  if (mx - mn < 20) return -1;
  double h = mx == r ? (g - b) / (mx - mn) : mx == g ? 2 + (b - r) / (mx - mn) : 4 + (r - g) / (mx - mn);
  h *= 60;
  if (h < -30) h += 360;  // the ramp runs red (0) .. green (120) .. blue (240)
  return h;
}

std::vector<double> ranks(const std::vector<double>& v) {
  std::vector<size_t> idx(v.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::sort(idx.begin(), idx.end(), [&](size_t a, size_t b) { return v[a] < v[b]; });
  std::vector<double> r(v.size());
  for (size_t k = 0; k < idx.size(); ++k) r[idx[k]] = double(k);
  return r;
}

double spearman(const std::vector<double>& a, const std::vector<double>& b) {
  const auto ra = ranks(a), rb = ranks(b);
  const double n = double(a.size()), mean = (n - 1) / 2;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    sab += (ra[i] - mean) * (rb[i] - mean);
    saa += (ra[i] - mean) * (ra[i] - mean);
    sbb += (rb[i] - mean) * (rb[i] - mean);
  }
  return sab / std::sqrt(saa * sbb);
}

// The w under pixel (x, y) by casting the camera ray against the shadow's triangles on
// the CPU (orthographic 4D projection: shadow = (R p).xyz, w = (R p).w); NaN on a miss.
double cpu_w_under(const core::Surface& s, const core::View4& v, const glm::dmat4& inv_clip, int x, int y) {
  const double nx = (x + 0.5) / W * 2 - 1, ny = 1 - (y + 0.5) / H * 2;  // rows top down
  glm::dvec4 a = inv_clip * glm::dvec4(nx, ny, -1, 1), b = inv_clip * glm::dvec4(nx, ny, 1, 1);
  const glm::dvec3 o = glm::dvec3(a) / a.w, d = glm::normalize(glm::dvec3(b) / b.w - o);
  double best = 1e30, w = std::nan("");
  for (const auto& t : s.triangles) {
    const glm::dvec4 q0 = v.rotation * s.positions[t.x], q1 = v.rotation * s.positions[t.y],
                     q2 = v.rotation * s.positions[t.z];
    const glm::dvec3 p0(q0), e1 = glm::dvec3(q1) - p0, e2 = glm::dvec3(q2) - p0;  // Moller-Trumbore
    const glm::dvec3 pv = glm::cross(d, e2);
    const double det = glm::dot(e1, pv);
    if (std::abs(det) < 1e-14) continue;
    const glm::dvec3 tv = o - p0;
    const double u = glm::dot(tv, pv) / det;
    if (u < 0 || u > 1) continue;
    const glm::dvec3 qv = glm::cross(tv, e1);
    const double vv = glm::dot(d, qv) / det;
    if (vv < 0 || u + vv > 1) continue;
    const double dist = glm::dot(e2, qv) / det;
    if (dist > 0 && dist < best) best = dist, w = (1 - u - vv) * q0.w + u * q1.w + vv * q2.w;
  }
  return w;
}

TEST_F(ModesE2E, depth_colour_hue_rank_correlates_with_w_under_the_pixel) {
  const core::Surface s = test::clifford_torus(40, 40);
  renderer_.add_surface(s);
  RenderOptions o;
  o.depth_colour.on = true;  // ramp, auto range [-r, r]
  o.depth_colour.legend = false;
  const Pixels px = frame(o, "depth_hue");
  const glm::dmat4 inv = glm::inverse(renderer_.shadow_to_clip(W, H));
  std::vector<double> hues, ws;
  for (int y = 4; y < H; y += 7)
    for (int x = 4; x < W; x += 7) {
      const size_t i = size_t(y) * W + size_t(x);
      if (is_bg(px, i)) continue;
      const double h = hue_of(&px[4 * i]);
      const double w = cpu_w_under(s, renderer_.view(), inv, x, y);
      if (h < 0 || std::isnan(w)) continue;  // grey highlight, or a silhouette pixel the ray misses
      hues.push_back(h), ws.push_back(w);
    }
  ASSERT_GT(hues.size(), 150u) << "too few surface samples";
  // Hue rises with w (far red 0 deg, green 120, near blue 240).
  const double rho = spearman(hues, ws);
  std::printf("depth_color: Spearman rank correlation hue~w = %.4f over %zu pixels\n", rho, hues.size());
  EXPECT_GT(rho, 0.95) << hues.size() << " samples";
}

// [SECTION] screen door: the holes grow with t

TEST_F(ModesE2E, screen_door_background_inside_the_silhouette_grows_with_t) {
  renderer_.add_surface(test::clifford_torus(24, 24));  // big facets: holes of many pixels
  const Pixels plain = frame({});
  std::vector<double> fractions;
  for (float t : {0.0f, 0.45f, 0.7f, 0.9f}) {
    RenderOptions o;
    o.screen_door.on = true, o.screen_door.t = t;
    const Pixels px = frame(o, t == 0.7f ? "screen_door_07" : nullptr);
    size_t inside = 0, holes = 0;
    for (size_t i = 0; i < size_t(W * H); ++i)
      if (!is_bg(plain, i)) ++inside, holes += is_bg(px, i);
    fractions.push_back(double(holes) / double(inside));
  }
  std::printf("screen_door: background inside the silhouette at t = 0, .45, .7, .9: %.3f %.3f %.3f %.3f\n",
              fractions[0], fractions[1], fractions[2], fractions[3]);
  EXPECT_LT(fractions[0], 0.01) << "t = 0 cuts (almost) nothing";
  // Strictly growing (by more than pixel noise), and large holes show a lot of background.
  for (size_t k = 1; k < fractions.size(); ++k)
    EXPECT_GT(fractions[k], fractions[k - 1] + 0.005) << "t step " << k;
  EXPECT_GT(fractions.back(), 0.3);
}

// [SECTION] transparency: exact, hence independent of the draw order

core::Surface reversed(core::Surface s) {
  std::reverse(s.triangles.begin(), s.triangles.end());
  for (auto& t : s.triangles) std::swap(t.y, t.z);  // and each winding
  return s;
}

int max_channel_difference(const Pixels& a, const Pixels& b, double* frac_over_1) {
  int worst = 0;
  size_t over = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const int d = std::abs(int(a[i]) - int(b[i]));
    worst = std::max(worst, d);
    over += d > 1;
  }
  *frac_over_1 = double(over) / double(a.size());
  return worst;
}

TEST_F(ModesE2E, transparent_result_does_not_depend_on_the_draw_order) {
  const core::Surface s = test::clifford_torus(40, 40);
  RenderOptions o;
  o.transparent.on = true, o.transparent.alpha = 0.45f, o.transparent.layers = 12;
  const ItemHandle h = renderer_.add_surface(s);
  const Pixels forward = frame(o, "transparent_forward");
  renderer_.remove(h);
  renderer_.add_surface(reversed(s));
  const Pixels backward = frame(o, "transparent_reversed");
  double over = 0;
  const int worst = max_channel_difference(forward, backward, &over);
  std::printf("transparent: reversed draw order, max channel difference %d, %.5f of channels differ by > 1\n", worst, over);
  EXPECT_LE(worst, 2);
  // And it is really blended: the picture differs from the opaque one.
  EXPECT_GT(difference(forward, frame({})), 0.05);
}

TEST_F(ModesE2E, transparent_with_alpha_one_is_the_opaque_picture) {
  renderer_.add_surface(test::clifford_torus(40, 40));
  renderer_.add_curve(trefoil(120));
  const Pixels opaque = frame({});
  RenderOptions o;
  o.transparent.on = true, o.transparent.alpha = 1.0f;
  double over = 0;
  EXPECT_LE(max_channel_difference(opaque, frame(o), &over), 2);
}

// [SECTION] the hook for extra passes

TEST_F(ModesE2E, extra_passes_run_after_the_scene_with_its_depth_and_camera) {
  renderer_.add_surface(test::clifford_torus(40, 40));
  int calls = 0;
  float centre_depth = -1.0f;
  PassContext seen;
  const uint32_t id = renderer_.add_pass([&](const PassContext& c) {
    ++calls;
    seen = c;
    glReadPixels(W / 2 + 30, H / 2, 1, 1, GL_DEPTH_COMPONENT, GL_FLOAT, &centre_depth);
  });
  for (bool transparent : {false, true}) {
    RenderOptions o;
    o.transparent.on = transparent;
    centre_depth = -1.0f;
    frame(o);
    EXPECT_GT(centre_depth, 0.0f) << "transparent " << transparent;
    EXPECT_LT(centre_depth, 1.0f) << "the scene's depth is in the buffer (transparent " << transparent << ")";
  }
  EXPECT_EQ(calls, 2);
  EXPECT_EQ(seen.width, W);
  EXPECT_EQ(seen.view, &renderer_.view());
  const glm::dmat4 expect = renderer_.shadow_to_clip(W, H);
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) EXPECT_NEAR(seen.shadow_to_clip[c][r], expect[c][r], 1e-12);
  renderer_.remove_pass(id);
  frame({});
  EXPECT_EQ(calls, 2);
}

// [SECTION] modes compose: depth colour survives every other mode

// Object pixels whose green channel leads by a margin relative to its brightness (so edges
// darkened by the wireframe still count): the ramp's middle (w near 0) is green, while the
// plain orange, the marks' blue and red, and the background never are.
double green_fraction(const Pixels& px, const std::function<bool(size_t)>& is_bg) {
  size_t object = 0, green = 0;
  for (size_t i = 0; i < px.size() / 4; ++i) {
    if (is_bg(i)) continue;
    ++object;
    const int r = px[4 * i], g = px[4 * i + 1], b = px[4 * i + 2];
    green += g > 24 && g - std::max(r, b) > 0.2 * g;
  }
  return object ? double(green) / double(object) : 0.0;
}

// Object pixels near magenta: the test's crossing-mark colour, which neither the plain
// orange nor any depth-colour map (ramp, viridis) produces.
double magenta_fraction(const Pixels& px, const std::function<bool(size_t)>& is_bg) {
  size_t object = 0, magenta = 0;
  for (size_t i = 0; i < px.size() / 4; ++i) {
    if (is_bg(i)) continue;
    ++object;
    const int r = px[4 * i], g = px[4 * i + 1], b = px[4 * i + 2];
    magenta += std::min(r, b) > 40 && std::min(r, b) - g > 0.35 * std::max(r, b);
  }
  return object ? double(magenta) / double(object) : 0.0;
}

bool differs(const Pixels& a, const Pixels& b, size_t i) {
  return std::abs(int(a[4 * i]) - int(b[4 * i])) + std::abs(int(a[4 * i + 1]) - int(b[4 * i + 1])) +
             std::abs(int(a[4 * i + 2]) - int(b[4 * i + 2])) >
         24;
}

TEST_F(ModesE2E, every_pair_of_modes_shows_both_signatures) {
  // Each mode's signature, measured on the picture with a partner mode against the
  // partner alone: depth colour its green middle, crossing marks their (here magenta)
  // bands, every other mode its footprint (the pixels it changes on the plain picture
  // still change). The marks and the cutaway are drawn by the renderer's surface shader,
  // as in the app, so a pair fails if either mode's effect is lost.
  // The colouring's sheet colours are a stand-in here (the torus has only the trivial
  // colourings): triangle t in fox_colour(t % 3, 3), as the app would upload them.
  // Left out: anaglyph (the stereo pair keeps one colour channel per eye, by design, so no
  // colour signature can survive it); tube and knot_diagram act on curves only, and the
  // knot diagram is the app's pass, not the renderer's.
  // Coarse enough that wireframe edges and vertex dots leave most of each facet's colour.
  const core::Surface torus = test::clifford_torus(12, 12);
  const ItemHandle item = renderer_.add_surface(torus);
  CrossingMarksPass pass;
  std::string error;
  ASSERT_TRUE(pass.init(&error)) << error;
  // The cut narrower than the bands: with both on, the far sheet's band rims the cut
  // (here the far sheet faces the camera and the near one is seen edge on).
  pass.set_params({0.14, 0.06});
  pass.update(torus, view_a());
  ASSERT_GT(pass.data().segments.size(), 0u) << "the torus under view_a has shadow crossings";
  SheetColours sheets;
  {
    std::vector<glm::vec3> colours(torus.triangles.size());
    for (size_t t = 0; t < colours.size(); ++t) colours[t] = core::fox_colour(int(t % 3), 3);
    sheets.upload(colours);
  }
  ASSERT_NE(sheets.tex(), 0u);
  renderer_.set_probe(glm::dvec3(renderer_.camera().target), true);
  for (int k = 0; k < 60; ++k) {
    const double a = 2 * std::numbers::pi * k / 59;
    renderer_.add_probe_sample({0.9 * std::cos(a), 0.9 * std::sin(a), 1.5}, std::sin(a));
  }
  const char* modes[] = {"depth_color", "screen_door:t=0.6", "transparent", "floor_shadow:darkness=0.9",
                         "tunnel:radius=0.5", "probe_trail:width=4", "wireframe", "vertices:size=3",
                         "gizmo:size=40", "crossing_marks", "cutaway", "colouring"};
  constexpr size_t N = std::size(modes);
  auto options_of = [&](std::initializer_list<size_t> on) {
    RenderOptions o;
    // The w range comes from the items: fixed, so every picture maps w alike.
    o.depth_colour.legend = false, o.depth_colour.auto_range = false;
    o.depth_colour.w_min = -1.0f, o.depth_colour.w_max = 1.0f;
    for (size_t k : on) EXPECT_TRUE(parse_render_options(modes[k], &o, &error)) << error;
    return o;
  };
  auto render = [&](const RenderOptions& o) {
    SurfaceMarks m = pass.surface_marks(o.crossing_marks.on, o.cutaway.on);
    m.near_colour = m.far_colour = glm::vec3(1.0f, 0.0f, 1.0f);
    if (o.colouring.on) m.colours_tex = sheets.tex();
    EXPECT_TRUE(renderer_.set_surface_marks(item, m));
    return frame(o);
  };
  auto bg = [&](const Pixels& px) { return [&, p = &px](size_t i) { return is_bg(*p, i); }; };
  const Pixels plain = render(options_of({}));
  std::vector<Pixels> alone(N);
  std::vector<std::vector<size_t>> footprint(N);  // pixels the mode changes on the plain picture
  for (size_t a = 0; a < N; ++a) {
    alone[a] = render(options_of({a}));
    for (size_t i = 0; i < plain.size() / 4; ++i)
      if (differs(plain, alone[a], i)) footprint[a].push_back(i);
    ASSERT_GT(footprint[a].size(), 20u) << modes[a] << " alone changes the plain picture";
  }
  const size_t depth = 0, marks = N - 3;
  const double g_alone = green_fraction(alone[depth], bg(alone[depth]));
  const double m_alone = magenta_fraction(alone[marks], bg(alone[marks]));
  ASSERT_GT(g_alone, 0.10) << "depth colour alone shows the ramp's green middle";
  ASSERT_GT(m_alone, 0.03) << "crossing marks alone show their bands";
  EXPECT_LT(green_fraction(plain, bg(plain)), 0.02);
  EXPECT_LT(magenta_fraction(plain, bg(plain)), 0.005);
  // Mode a's signature in the picture `both` of a with partner b.
  auto signature = [&](size_t a, size_t b, const Pixels& both) {
    if (a == depth) return green_fraction(both, bg(both)) / g_alone;
    if (a == marks) return magenta_fraction(both, bg(both)) / m_alone;
    size_t kept = 0;
    for (size_t i : footprint[a]) kept += differs(both, alone[b], i);
    return double(kept) / double(footprint[a].size());
  };
  for (size_t a = 0; a < N; ++a)
    for (size_t b = a + 1; b < N; ++b) {
      const Pixels both = render(options_of({a, b}));
      const double sa = signature(a, b, both), sb = signature(b, a, both);
      std::printf("  %-26s + %-26s signatures %.2f %.2f\n", modes[a], modes[b], sa, sb);
      EXPECT_GT(sa, 0.3) << modes[a] << " lost with " << modes[b];
      EXPECT_GT(sb, 0.3) << modes[b] << " lost with " << modes[a];
    }
}

}  // namespace
}  // namespace sb::render
