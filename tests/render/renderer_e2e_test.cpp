// End-to-end: a Clifford torus through Window, Renderer, Overlay and save_png, checked
// on the pixels. Runs under xvfb-run (Mesa llvmpipe); skips without a display.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <random>

#include <gtest/gtest.h>

#include "render/overlay.h"
#include "render/renderer.h"
#include "render/screenshot.h"
#include "render/window.h"
#include "torus_fixture.h"

namespace sb::render {
namespace {

constexpr int W = 200, H = 160;

bool have_display() {
  const char* d = std::getenv("DISPLAY");
  return d && *d;
}

// Runs before any window exists (gtest runs tests in file order).
TEST(Window, without_a_display_returns_a_sentence_not_a_crash) {
  const char* d = std::getenv("DISPLAY");
  const std::string saved = d ? d : "";
  unsetenv("DISPLAY");
  std::string error;
  auto w = Window::create({}, &error);
  EXPECT_EQ(w, nullptr);
  EXPECT_NE(error.find("no display"), std::string::npos) << error;
  if (!saved.empty()) setenv("DISPLAY", saved.c_str(), 1);
}

class RenderE2E : public ::testing::Test {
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
  }
  void TearDown() override { OffscreenTarget::unbind(); }

  // Fraction of pixels that differ from the background by more than a little.
  static double coverage(const std::vector<uint8_t>& px, const glm::vec4& bg) {
    size_t n = 0;
    for (size_t i = 0; i < px.size(); i += 4) {
      int d = 0;
      for (int c = 0; c < 3; ++c) d += std::abs(int(px[i + c]) - int(bg[c] * 255.0f + 0.5f));
      n += d > 12;
    }
    return double(n) / double(px.size() / 4);
  }
  static double difference(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
    size_t n = 0;
    for (size_t i = 0; i < a.size(); i += 4)
      n += std::abs(int(a[i]) - int(b[i])) + std::abs(int(a[i + 1]) - int(b[i + 1])) +
               std::abs(int(a[i + 2]) - int(b[i + 2])) > 24;
    return double(n) / double(a.size() / 4);
  }
  // Set SB_TEST_OUTPUT_DIR to keep the pictures for a look.
  std::vector<uint8_t> frame(const char* keep_as = nullptr) {
    renderer_.render(W, H);
    const char* dir = std::getenv("SB_TEST_OUTPUT_DIR");
    if (keep_as && dir && *dir) {
      std::string error;
      EXPECT_TRUE(save_png(std::string(dir) + "/" + keep_as + ".png", W, H, &error)) << error;
    }
    return read_pixels_rgba(W, H);
  }

  static inline Window* window_ = nullptr;
  Renderer renderer_;
  OffscreenTarget target_;
};

core::View4 view_a() {
  core::View4 v;
  v.rotation = test::plane_rot(1, 2, 0.7) * test::plane_rot(0, 3, 0.4);  // YZ then XW
  return v;
}
core::View4 view_b() {
  core::View4 v = view_a();
  v.rotation = test::plane_rot(0, 3, 1.1) * v.rotation;
  return v;
}

TEST_F(RenderE2E, torus_is_drawn_and_two_views_differ) {
  renderer_.add_surface(test::clifford_torus(48, 48));
  renderer_.set_view(view_a());
  const auto a = frame("torus_view_a");
  renderer_.set_view(view_b());
  const auto b = frame("torus_view_b");
  const glm::vec4 bg = renderer_.settings().background;
  EXPECT_GT(coverage(a, bg), 0.15) << "view A looks blank";
  EXPECT_GT(coverage(b, bg), 0.15) << "view B looks blank";
  EXPECT_GT(difference(a, b), 0.05) << "a 4D rotation did not change the picture";
}

TEST_F(RenderE2E, geometry_uploads_once_and_rotation_uploads_nothing) {
  const core::Surface s = test::clifford_torus(40, 30);
  renderer_.add_surface(s);
  renderer_.set_view(view_a());
  const FrameStats first = renderer_.render(W, H);
  // 3 vec4 float32 per vertex + 3 uint32 per triangle, exactly once.
  EXPECT_EQ(first.bytes_uploaded, s.positions.size() * 48 + s.triangles.size() * 12);
  for (int k = 1; k <= 5; ++k) {
    core::View4 v = view_a();
    v.rotation = test::plane_rot(0, 3, 0.2 * k) * v.rotation;
    v.projection = k % 2 ? core::Projection::Perspective : core::Projection::Orthographic;
    renderer_.set_view(v);
    EXPECT_EQ(renderer_.render(W, H).bytes_uploaded, 0u) << "frame " << k;
  }
  EXPECT_GE(renderer_.last_stats().host_ms, 0.0);
  EXPECT_GT(renderer_.last_stats().gl_ms, 0.0);
}

TEST_F(RenderE2E, a_positions_edit_uploads_that_item_s_vertices_only) {
  core::Surface a = test::clifford_torus(40, 30), b = test::clifford_torus(12, 12);
  for (auto& p : b.positions) p *= 0.3;
  core::Curve c;
  for (int i = 0; i < 50; ++i) c.positions.push_back({0.9 * std::cos(i * 0.125), 0.9 * std::sin(i * 0.125), 0.2, 0});
  c.closed = true;
  const ItemHandle ha = renderer_.add_surface(a), hb = renderer_.add_surface(b), hc = renderer_.add_curve(c);
  renderer_.set_view(view_a());
  const auto before = frame();
  EXPECT_EQ(renderer_.upload_counts().full, 3u);
  EXPECT_EQ(renderer_.upload_counts().positions, 0u);
  // Move a: its vertex buffer is rewritten (3 vec4 float32 per vertex), nothing else.
  for (auto& p : a.positions) p = glm::dvec4(p.x * 0.5, p.y * 0.5, p.z, p.w);
  ASSERT_TRUE(renderer_.update_surface_positions(ha, a));
  const FrameStats st = renderer_.render(W, H);
  EXPECT_EQ(st.bytes_uploaded, a.positions.size() * 48) << "the triangles or another item went up again";
  EXPECT_EQ(renderer_.upload_counts().full, 3u);
  EXPECT_EQ(renderer_.upload_counts().positions, 1u);
  EXPECT_GT(difference(before, read_pixels_rgba(W, H)), 0.01) << "the moved surface looks the same";
  // A curve's points the same way; a count that is not the item's is refused, uploading nothing.
  c.positions[3].z = -0.5;
  EXPECT_TRUE(renderer_.update_curve_positions(hc, c));
  EXPECT_EQ(renderer_.render(W, H).bytes_uploaded, c.positions.size() * 16);
  b.positions.pop_back();
  EXPECT_FALSE(renderer_.update_surface_positions(hb, b));
  EXPECT_FALSE(renderer_.update_curve_positions(hb, c));  // a surface's handle
  EXPECT_EQ(renderer_.render(W, H).bytes_uploaded, 0u);
  EXPECT_EQ(renderer_.upload_counts().positions, 2u);
  EXPECT_EQ(renderer_.upload_counts().full, 3u);
}

// A ranged update (only the moved vertices' spans go up) must leave the GPU with what a
// fresh full upload of the same surface gives: the same picture, pixel for pixel, with
// depth colour on so that the radius the range is taken from counts too.
TEST_F(RenderE2E, a_ranged_update_draws_what_a_full_upload_draws_and_sends_the_moved_vertices_only) {
  core::Surface s = test::clifford_torus(120, 100);
  const size_t nv = s.positions.size();
  RenderOptions o = renderer_.options();
  o.depth_colour.on = true, o.depth_colour.legend = false, o.depth_colour.auto_range = true;
  renderer_.set_options(o);
  const ItemHandle h = renderer_.add_surface(s);
  renderer_.set_view(view_a());
  const auto before = frame();
  // 100 vertices: one run of 40, and 60 scattered (each its own span, or merged with a
  // neighbour within kSpanGap), pushed out of the torus (the radius grows).
  std::mt19937 rng(4);
  std::vector<uint32_t> moved;
  for (uint32_t v = 500; v < 540; ++v) moved.push_back(v);
  while (moved.size() < 100) {
    const uint32_t v = 600 + uint32_t(rng() % (nv - 600));
    if (std::find(moved.begin(), moved.end(), v) == moved.end()) moved.push_back(v);
  }
  std::sort(moved.begin(), moved.end());
  const core::Surface original = s;
  for (uint32_t v : moved) s.positions[v] *= 1.35, s.tangent_u[v] = -s.tangent_u[v];
  const uint64_t bytes0 = renderer_.upload_counts().position_bytes, ranged0 = renderer_.upload_counts().ranged;
  ASSERT_TRUE(renderer_.update_surface_positions(h, s, moved.data(), moved.size()));
  const uint64_t sent = renderer_.upload_counts().position_bytes - bytes0;
  const auto ranged = frame("ranged_update");
  EXPECT_EQ(renderer_.upload_counts().ranged, ranged0 + 1);
  EXPECT_EQ(renderer_.last_stats().bytes_uploaded, sent);
  EXPECT_GE(sent, 100u * 48u);
  EXPECT_LE(sent, 100u * 48u + 60u * Renderer::kSpanGap * 48u) << "more than the moved vertices and their gaps went up";
  EXPECT_LT(sent, nv * 48 / 20) << "the whole part went up";
  EXPECT_NE(ranged, before) << "the moved vertices do not show";
  // A fresh full upload of the same surface draws the same picture.
  renderer_.clear();
  renderer_.add_surface(s);
  EXPECT_EQ(ranged, frame()) << "a ranged update draws another picture than a full upload";
  // Back in, ranged again (the farthest vertices come in: the radius is found again): the
  // first picture, which was a full upload of the original.
  renderer_.clear();
  const ItemHandle h2 = renderer_.add_surface(s);
  ASSERT_TRUE(renderer_.update_surface_positions(h2, original, moved.data(), moved.size()));
  EXPECT_EQ(frame(), before) << "after the farthest vertices moved in";
  // Most vertices named: one whole upload instead of spans.
  std::vector<uint32_t> all(nv);
  for (uint32_t v = 0; v < nv; ++v) all[v] = v;
  const uint64_t b0 = renderer_.upload_counts().position_bytes, r0 = renderer_.upload_counts().ranged;
  ASSERT_TRUE(renderer_.update_surface_positions(h2, s, all.data(), all.size()));
  EXPECT_EQ(renderer_.upload_counts().position_bytes - b0, nv * 48);
  EXPECT_EQ(renderer_.upload_counts().ranged, r0);
  EXPECT_EQ(frame(), ranged);
  // Indices not ascending: the whole part, never a wrong span.
  const uint32_t unordered[2] = {9, 3};
  ASSERT_TRUE(renderer_.update_surface_positions(h2, original, unordered, 2));
  EXPECT_EQ(renderer_.upload_counts().position_bytes - b0, 2 * nv * 48);
  EXPECT_EQ(frame(), before);
}

TEST_F(RenderE2E, depth_colouring_changes_the_picture) {
  renderer_.add_surface(test::clifford_torus(48, 48));
  renderer_.set_view(view_a());
  const auto plain = frame();
  RenderOptions o = renderer_.options();
  o.depth_colour.on = true, o.depth_colour.legend = false;
  o.depth_colour.auto_range = false, o.depth_colour.w_min = -1.0f, o.depth_colour.w_max = 1.0f;
  renderer_.set_options(o);
  const auto coloured = frame("torus_depth");
  EXPECT_GT(difference(plain, coloured), 0.10);
  // Same geometry: the silhouette (coverage) must not change, only the colours.
  const glm::vec4 bg = renderer_.settings().background;
  EXPECT_NEAR(coverage(plain, bg), coverage(coloured, bg), 0.01);
}

TEST_F(RenderE2E, perspective_changes_the_picture) {
  renderer_.add_surface(test::clifford_torus(48, 48));
  core::View4 v = view_a();
  renderer_.set_view(v);
  const auto ortho = frame();
  v.projection = core::Projection::Perspective, v.eye_distance = 2.5;
  renderer_.set_view(v);
  EXPECT_GT(difference(ortho, frame("torus_perspective")), 0.05);
}

TEST_F(RenderE2E, curves_and_overlay_add_pixels) {
  const glm::vec4 bg = renderer_.settings().background;
  const double empty = coverage(frame(), bg);
  EXPECT_LT(empty, 0.001);
  core::Curve c;
  for (int i = 0; i < 64; ++i) {
    const double t = 2.0 * 3.14159265358979 * i / 64;
    c.positions.push_back({std::cos(t), std::sin(t), 0.0, std::sin(2 * t)});
  }
  c.closed = true;
  ItemStyle st;
  st.line_width_px = 4.0f;
  renderer_.add_curve(c, st);
  const double with_curve = coverage(frame(), bg);
  EXPECT_GT(with_curve, 0.01);

  Overlay overlay;
  std::string error;
  ASSERT_TRUE(overlay.init(&error)) << error;
  const double p[3] = {0, 0, 0}, q[3] = {0.5, 0.5, 0};
  const float red[4] = {1, 0, 0, 1};
  overlay.point(p, red, 20.0f);
  overlay.line(p, q, red, 3.0f);
  overlay.label(q, red, "probe");  // no ImGui frame: kept, not drawn
  const FrameStats s = renderer_.render(W, H, &overlay);
  if (const char* dir = std::getenv("SB_TEST_OUTPUT_DIR"); dir && *dir)
    save_png(std::string(dir) + "/curve_overlay.png", W, H, &error);
  const auto px = read_pixels_rgba(W, H);
  EXPECT_GT(s.bytes_uploaded, 0u);  // the overlay streams its quads
  const size_t centre = (size_t(H / 2) * W + W / 2) * 4;
  EXPECT_GT(px[centre], 200);
  EXPECT_LT(px[centre + 1], 60);
  glm::dvec2 scr;
  ASSERT_TRUE(Overlay::to_screen(renderer_.shadow_to_clip(W, H), {0, 0, 0}, W, H, &scr));
  EXPECT_NEAR(scr.x, W / 2.0, 1e-9);
  EXPECT_NEAR(scr.y, H / 2.0, 1e-9);
}

TEST_F(RenderE2E, save_png_writes_a_file_and_names_a_bad_path) {
  renderer_.add_surface(test::clifford_torus(24, 24));
  renderer_.set_view(view_a());
  renderer_.render(W, H);
  const auto path = std::filesystem::temp_directory_path() / "sb_render_test.png";
  std::string error;
  ASSERT_TRUE(save_png(path.string(), W, H, &error)) << error;
  EXPECT_GT(std::filesystem::file_size(path), 500u);
  std::filesystem::remove(path);
  EXPECT_FALSE(save_png("/nonexistent-dir/x.png", W, H, &error));
  EXPECT_NE(error.find("/nonexistent-dir/x.png"), std::string::npos) << error;
}

TEST_F(RenderE2E, hidden_window_default_framebuffer_renders) {
  OffscreenTarget::unbind();  // draw into the hidden window itself, as --screenshot may
  int fw = 0, fh = 0;
  window_->framebuffer_size(&fw, &fh);
  ASSERT_GT(fw, 0);
  renderer_.add_surface(test::clifford_torus(32, 32));
  renderer_.set_view(view_a());
  renderer_.render(fw, fh);
  EXPECT_GT(coverage(read_pixels_rgba(fw, fh), renderer_.settings().background), 0.15);
}

// A full UI frame as the app runs it: ImGui backends, scene, overlay labels, panels.
TEST(WindowUi, a_frame_with_imgui_labels_and_panels_renders) {
  if (!have_display()) GTEST_SKIP() << "No DISPLAY: run under xvfb-run -a (./test.sh does).";
  WindowOptions o;
  o.width = W, o.height = H, o.visible = false, o.vsync = false, o.imgui = true;
  std::string error;
  auto window = Window::create(o, &error);
  ASSERT_NE(window, nullptr) << error;
  Renderer r;
  Overlay overlay;
  ASSERT_TRUE(r.init(&error)) << error;
  ASSERT_TRUE(overlay.init(&error)) << error;
  r.add_surface(test::clifford_torus(24, 24));
  r.set_view(view_a());
  int fw = 0, fh = 0;
  window->framebuffer_size(&fw, &fh);
  std::vector<uint8_t> with_label, without_label;
  for (int k = 0; k < 2; ++k) {
    window->poll_events();
    window->begin_ui_frame();
    overlay.begin_frame();
    const double p[3] = {0, 0, 0};
    const float white[4] = {1, 1, 1, 1};
    if (k == 0) overlay.label(p, white, "LABEL");
    r.render(fw, fh, &overlay);
    window->render_ui();
    (k == 0 ? with_label : without_label) = read_pixels_rgba(fw, fh);
    window->swap_buffers();
  }
  size_t differ = 0;
  for (size_t i = 0; i < with_label.size(); ++i) differ += with_label[i] != without_label[i];
  EXPECT_GT(differ, 20u) << "the label did not reach the picture";
  EXPECT_FALSE(window->gl_renderer().empty());
}

}  // namespace
}  // namespace sb::render
