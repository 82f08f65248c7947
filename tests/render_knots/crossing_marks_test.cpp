// crossing_marks / cutaway e2e on the spun trefoil (built through the plugin ABI): an ID
// image and the depth buffer say which triangle and which shadow point each pixel shows;
// the self-intersection curves (core::shadow_self_intersections) say which is the far sheet.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <thread>

#include <gtest/gtest.h>

#include <core/derived_data.h>
#include <core/geometry_ops.h>
#include <core/shadow_frame.h>

#include "gl_fixture.h"
#include "knot_fixtures.h"
#include "render/crossing_marks.h"

namespace sb::render {
namespace {

constexpr int W = 320, H = 320;

test::PluginHarness& harness() {
  static test::PluginHarness h(SB_TEST_PLUGIN_DIR);
  return h;
}

using test::generic_view;
using test::open_view;

double point_segment_distance(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b) {
  const glm::dvec3 ab = b - a;
  const double l2 = glm::dot(ab, ab);
  const double t = l2 > 0 ? std::clamp(glm::dot(p - a, ab) / l2, 0.0, 1.0) : 0.0;
  return glm::length(p - (a + t * ab));
}

TEST(compute_crossing_marks, marks_the_two_faces_of_every_curve_segment_on_the_right_side) {
  std::string error;
  const core::Surface s = test::spun_trefoil(harness(), 0, 0, &error);
  ASSERT_FALSE(s.triangles.empty()) << error;
  const auto nb = core::triangle_adjacency(s);
  CrossingMarksData d;
  compute_crossing_marks(s, nb, generic_view(), 0.05, &d);
  ASSERT_FALSE(d.curves.empty());
  size_t segments = 0;
  for (const auto& c : d.curves)
    for (size_t k = 0; k < c.far_face.size(); ++k, ++segments) {
      const TriangleMark& far = d.marks[c.far_face[k]];
      const TriangleMark& near = d.marks[c.near_face[k]];
      ASSERT_GE(far.far_lo, 0);
      EXPECT_LE(far.far_lo, int(segments));
      EXPECT_GE(far.far_hi, int(segments));
      ASSERT_GE(near.near_lo, 0);
      EXPECT_LE(near.near_lo, int(segments));
      EXPECT_GE(near.near_hi, int(segments));
    }
  EXPECT_EQ(d.segments.size(), 2 * segments);
  // A band, not the whole surface.
  EXPECT_LT(d.far_triangles, s.triangles.size() / 2);
  std::printf("  %zu triangles, %zu curves, %zu segments: %zu near / %zu far marked; %.2f + %.2f ms\n",
              s.triangles.size(), d.curves.size(), segments, d.near_triangles, d.far_triangles,
              d.intersect_ms, d.mark_ms);
}

// The marks take their curves from core::derived_data(), where the shadow frame and --info
// take theirs: one computation for a surface and view, and the same marks as computed
// directly.
TEST(compute_crossing_marks, shares_the_curves_of_a_surface_and_view_with_the_frame) {
  std::string error;
  const auto s = std::make_shared<const core::Surface>(test::spun_trefoil(harness(), 0, 0, &error));
  ASSERT_FALSE(s->triangles.empty()) << error;
  const auto nb = core::triangle_adjacency(*s);
  core::DerivedData& derived = core::derived_data();
  const auto before = derived.counts();
  std::vector<core::ShadowItemData> items{{s, nullptr, nullptr, nullptr}};
  const core::ShadowFrame frame(1, generic_view(), items);
  CrossingMarksData shared, again, direct;
  compute_crossing_marks(s, nb, generic_view(), 0.05, &shared);
  compute_crossing_marks(s, nb, generic_view(), 0.05, &again);
  EXPECT_EQ(derived.counts().shadow_curves - before.shadow_curves, 1u);
  compute_crossing_marks(*s, nb, generic_view(), 0.05, &direct);
  ASSERT_EQ(shared.curves.size(), direct.curves.size());
  for (size_t c = 0; c < direct.curves.size(); ++c) EXPECT_EQ(shared.curves[c].points, direct.curves[c].points);
  EXPECT_EQ(shared.segments, direct.segments);
  ASSERT_EQ(shared.marks.size(), direct.marks.size());
  for (size_t t = 0; t < direct.marks.size(); ++t) {
    EXPECT_EQ(shared.marks[t].near_lo, direct.marks[t].near_lo);
    EXPECT_EQ(shared.marks[t].far_hi, direct.marks[t].far_hi);
  }
}

class CrossingMarksE2E : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!test::have_display()) GTEST_SKIP() << "No DISPLAY: run under xvfb-run -a (./test.sh does).";
    ASSERT_NE(test::gl_window(), nullptr);
    std::string error;
    surface_ = test::spun_trefoil(harness(), 0, 0, &error);
    ASSERT_FALSE(surface_.triangles.empty()) << error;
    ASSERT_TRUE(pass_.init(&error)) << error;
    ASSERT_TRUE(target_.create(W, H, &error)) << error;
    target_.bind();
    // Frame the shadow.
    const core::View4 v = open_view();
    glm::dvec3 lo(1e30), hi(-1e30);
    for (const auto& p : surface_.positions) {
      const glm::dvec3 q = core::project(v, p).position;
      lo = glm::min(lo, q), hi = glm::max(hi, q);
    }
    camera_.target = 0.5 * (lo + hi);
    camera_.distance = 1.6 * glm::length(hi - lo);
  }
  void TearDown() override { OffscreenTarget::unbind(); }

  struct Frame {
    std::vector<uint8_t> rgba;  // rows top to bottom
    std::vector<float> depth;   // rows bottom to top (GL)
  };
  Frame draw(const CrossingMarksStyle& st) {
    glViewport(0, 0, W, H);
    glClearColor(0, 0, 0, 1);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    pass_.draw(camera_, W, H, st);
    if (const char* dir = std::getenv("SB_TEST_DUMP_DIR")) {  // pictures for a person to look at
      std::string error;
      save_png(std::string(dir) + "/crossing_marks_" + std::to_string(dumps_++) + ".png", W, H, &error);
    }
    Frame f;
    f.rgba = read_pixels_rgba(W, H);
    f.depth.resize(size_t(W) * H);
    glReadPixels(0, 0, W, H, GL_DEPTH_COMPONENT, GL_FLOAT, f.depth.data());
    return f;
  }

  core::Surface surface_;
  CrossingMarksPass pass_;
  int dumps_ = 0;
  OffscreenTarget target_;
  Camera3 camera_;
};

struct SheetCount {
  size_t far_within = 0, near_within = 0;  // pixels of the seed faces within 0.8 cut width
};

// Counts pixels showing a curve segment's far (near) face at a shadow point within
// 0.8 cut_width of that segment. The faces come from shadow_self_intersections, not from
// the pass's own band.
SheetCount count_sheets(const std::vector<uint8_t>& rgba, const std::vector<float>& depth,
                        const glm::dmat4& shadow_to_clip, const CrossingMarksData& d, double cut) {
  std::multimap<uint32_t, std::pair<glm::dvec3, glm::dvec3>> far_seg, near_seg;
  for (const auto& c : d.curves)
    for (size_t k = 0; k < c.far_face.size(); ++k) {
      const auto seg = std::make_pair(c.points[k], c.points[(k + 1) % c.points.size()]);
      far_seg.emplace(c.far_face[k], seg);
      near_seg.emplace(c.near_face[k], seg);
    }
  const glm::dmat4 inv = glm::inverse(shadow_to_clip);
  SheetCount n;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const uint8_t* p = &rgba[4 * (size_t(y) * W + x)];
      const uint32_t id = p[0] | (p[1] << 8) | (p[2] << 16);
      if (id == 0) continue;
      const int gy = H - 1 - y;
      const double z = depth[size_t(gy) * W + x];
      glm::dvec4 q = inv * glm::dvec4((x + 0.5) / W * 2 - 1, (gy + 0.5) / H * 2 - 1, z * 2 - 1, 1.0);
      const glm::dvec3 s = glm::dvec3(q) / q.w;
      auto within = [&](const auto& map) {
        auto [b, e] = map.equal_range(id - 1);
        for (auto it = b; it != e; ++it)
          if (point_segment_distance(s, it->second.first, it->second.second) < 0.8 * cut) return true;
        return false;
      };
      n.far_within += within(far_seg);
      n.near_within += within(near_seg);
    }
  return n;
}

TEST_F(CrossingMarksE2E, cutaway_leaves_no_far_sheet_pixel_within_the_cut_width) {
  CrossingMarksParams params;
  params.width = params.cut_width = 0.04;
  pass_.set_params(params);
  const auto t0 = std::chrono::steady_clock::now();
  pass_.update(surface_, open_view());
  const double update_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const CrossingMarksData& d = pass_.data();
  ASSERT_FALSE(d.curves.empty());
  std::printf("  update: %.2f ms (intersections %.2f, marks %.2f, upload %.2f); %zu segments, %zu + %zu marked\n",
              update_ms, d.intersect_ms, d.mark_ms, d.upload_ms, d.segments.size() / 2, d.near_triangles,
              d.far_triangles);
  const glm::dmat4 m = camera_.projection(double(W) / H) * camera_.view();
  CrossingMarksStyle st;
  st.id_colours = true;
  st.cutaway = false;
  const Frame plain = draw(st);
  st.cutaway = true;
  const Frame cut = draw(st);
  const SheetCount a = count_sheets(plain.rgba, plain.depth, m, d, params.cut_width);
  const SheetCount b = count_sheets(cut.rgba, cut.depth, m, d, params.cut_width);
  std::printf("  pixels within the cut width: far sheet %zu -> %zu, near sheet %zu -> %zu\n", a.far_within,
              b.far_within, a.near_within, b.near_within);
  EXPECT_GT(a.far_within, 100u);  // the plain picture shows the far sheet there
  EXPECT_EQ(b.far_within, 0u);    // the cutaway removes all of it
  EXPECT_GT(b.near_within, 100u); // and keeps the near sheet
}

TEST_F(CrossingMarksE2E, marks_colour_the_near_sheet_blue_and_the_far_sheet_red) {
  CrossingMarksParams params;
  params.width = 0.04;
  pass_.set_params(params);
  pass_.update(surface_, open_view());
  CrossingMarksStyle st;
  st.marks = false;
  const Frame plain = draw(st);
  st.marks = true;
  const Frame marked = draw(st);
  size_t blue = 0, red = 0, changed = 0;
  for (size_t i = 0; i < marked.rgba.size(); i += 4) {
    const uint8_t* p = &marked.rgba[i];
    const bool diff = std::abs(int(p[0]) - int(plain.rgba[i])) + std::abs(int(p[2]) - int(plain.rgba[i + 2])) > 30;
    changed += diff;
    blue += diff && p[2] > p[0] + 40;
    red += diff && p[0] > p[2] + 40 && p[1] < p[0] / 2;
  }
  std::printf("  marked pixels: %zu changed, %zu blue, %zu red of %d\n", changed, blue, red, W * H);
  EXPECT_GT(blue, 100u);
  EXPECT_GT(red, 100u);
  EXPECT_LT(changed, size_t(W) * H / 4);  // bands, not the whole picture

  // Drawn under a slightly turned view (an asynchronous update still running): the
  // surface follows the new view and the bands stay on it.
  core::View4 turned = open_view();
  turned.rotation = core::plane_rotation(core::Plane::XY, 0.3) * turned.rotation;
  glViewport(0, 0, W, H);
  glClearColor(0, 0, 0, 1);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  pass_.draw(camera_, W, H, st, &turned);
  const std::vector<uint8_t> moved = read_pixels_rgba(W, H);
  size_t moved_blue = 0, moved_red = 0, differs = 0;
  for (size_t i = 0; i < moved.size(); i += 4) {
    const uint8_t* p = &moved[i];
    moved_blue += p[2] > p[0] + 80 && p[2] > p[1] + 40;
    moved_red += p[0] > p[2] + 80 && p[1] < p[0] / 2;
    differs += std::abs(int(p[0]) - int(marked.rgba[i])) > 30;
  }
  std::printf("  turned view: %zu blue, %zu red, %zu pixels moved\n", moved_blue, moved_red, differs);
  EXPECT_GT(moved_blue, 100u);
  EXPECT_GT(moved_red, 100u);
  EXPECT_GT(differs, 500u);
}

TEST_F(CrossingMarksE2E, a_new_4d_view_moves_the_marks) {
  pass_.update(surface_, generic_view());
  const size_t first = pass_.data().far_triangles;
  const auto curves0 = pass_.data().curves.size();
  core::View4 v = generic_view();
  v.rotation = core::plane_rotation(core::Plane::XW, 0.5) * v.rotation;
  pass_.update(surface_, v);
  std::printf("  far triangles %zu -> %zu, curves %zu -> %zu\n", first, pass_.data().far_triangles, curves0,
              pass_.data().curves.size());
  EXPECT_NE(first, pass_.data().far_triangles);
}

TEST_F(CrossingMarksE2E, update_async_gives_the_synchronous_result_and_keeps_the_latest_request) {
  pass_.update(surface_, generic_view());
  const size_t sync_far = pass_.data().far_triangles, sync_segments = pass_.data().segments.size();
  auto s = std::make_shared<const core::Surface>(surface_);
  core::View4 v = open_view();
  pass_.update_async(s, v);
  EXPECT_TRUE(pass_.busy());
  pass_.update_async(s, generic_view());  // queued while the first runs: latest wins
  // The marks drawn meanwhile are the last synchronous ones.
  EXPECT_EQ(pass_.data().far_triangles, sync_far);
  int uploads = 0;
  const auto t0 = std::chrono::steady_clock::now();
  while ((pass_.busy() || uploads == 0) && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60)) {
    uploads += pass_.poll();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  EXPECT_EQ(uploads, 2);
  EXPECT_FALSE(pass_.busy());
  EXPECT_EQ(pass_.data().far_triangles, sync_far);  // the queued (generic) view's result
  EXPECT_EQ(pass_.data().segments.size(), sync_segments);
}

}  // namespace
}  // namespace sb::render
