// Tests of host/core/shadow_frame.h: the ABI view of a frame and the lock-free exchange.
#include "core/shadow_frame.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "clifford_torus.h"
#include "core/thread_role.h"

namespace sb::core {
namespace {

// A frame whose every field encodes its generation, so a reader can tell a torn or
// freed frame from a good one.
std::unique_ptr<const ShadowFrame> make_frame(uint64_t g) {
  auto s = std::make_shared<Surface>();
  const double x = double(g);
  s->positions = {glm::dvec4(x), glm::dvec4(x + 1), glm::dvec4(x + 2)};
  s->triangles = {{0, 1, 2}};
  View4 view;
  view.rotation = glm::dmat4(x);
  view.eye_distance = x;
  std::vector<ShadowItemData> items(1);
  items[0].surface = std::move(s);
  return std::make_unique<const ShadowFrame>(g, view, std::move(items));
}

bool intact(const ShadowFrame& f) {
  const double x = double(f.generation());
  if (f.view().eye_distance != x || f.view().rotation[2][2] != x) return false;
  if (f.items().size() != 1 || !f.items()[0].surface) return false;
  const Surface& s = *f.items()[0].surface;
  if (s.positions.size() != 3 || s.positions[2] != glm::dvec4(x + 2)) return false;
  const SbShadowView& abi = f.abi();
  return abi.generation == f.generation() && abi.eye_distance == x && abi.rotation[15] == x &&
         abi.item_count == 1 && abi.items[0].vertex_count == 3 && abi.items[0].positions[4] == x + 1 &&
         abi.items[0].triangles[2] == 2;
}

TEST(ShadowFrame, abi_view_points_into_the_frame_row_major) {
  auto s = std::make_shared<Surface>();
  s->source_dim = 3;
  s->positions = {{1, 2, 3, 0}, {4, 5, 6, 0}, {7, 8, 9, 0}};
  s->triangles = {{0, 1, 2}};
  auto c = std::make_shared<Curve>();
  c->positions = {{0, 0, 0, 1}, {1, 0, 0, 1}};
  c->closed = true;
  View4 view;
  view.rotation = plane_rotation(Plane::XW, 0.5);
  view.projection = Projection::Perspective;
  view.eye_distance = 4.0;
  std::vector<ShadowItemData> items(2);
  items[0].surface = s;
  items[1].curve = c;
  const ShadowFrame f(7, view, std::move(items));
  const SbShadowView& a = f.abi();
  EXPECT_EQ(a.struct_size, sizeof(SbShadowView));
  EXPECT_EQ(a.generation, 7u);
  EXPECT_EQ(a.projection, uint32_t(SB_PROJECTION_PERSPECTIVE));
  EXPECT_EQ(a.eye_distance, 4.0);
  ASSERT_EQ(a.item_count, 2u);
  EXPECT_EQ(a.items[0].dim, 3u);
  EXPECT_EQ(a.items[0].positions, &s->positions[0].x);
  EXPECT_EQ(a.items[0].triangle_count, 1u);
  EXPECT_EQ(a.items[1].closed_curve, 1u);
  EXPECT_EQ(a.items[1].triangle_count, 0u);
  // The ABI's own projection agrees with the host's: row-major rotation, same formula.
  const glm::dvec4 p(0.3, -0.2, 0.7, 1.1);
  double out[3], w;
  sb::project_point(a, &p.x, out, &w);
  const ShadowPoint q = project(view, p);
  EXPECT_NEAR(out[0], q.position.x, 1e-15);
  EXPECT_NEAR(out[1], q.position.y, 1e-15);
  EXPECT_NEAR(out[2], q.position.z, 1e-15);
  EXPECT_NEAR(w, q.w, 1e-15);
}

TEST(ShadowFrameExchange, null_before_first_publish_then_latest) {
  ShadowFrameExchange x;
  EXPECT_EQ(x.acquire(), nullptr);
  x.publish(make_frame(1));
  x.publish(make_frame(2));
  ASSERT_NE(x.latest(), nullptr);
  EXPECT_EQ(x.latest()->generation(), 2u);
  const ShadowFrame* f = x.acquire();
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->generation(), 2u);
  x.publish(make_frame(3));  // the reader still holds 2: it must survive
  EXPECT_TRUE(intact(*f));
  x.release();
  x.publish(make_frame(4));
  EXPECT_EQ(x.acquire()->generation(), 4u);
}

// One writer publishes 200k frames while a reader acquires, checks and releases. The
// properties hold on every schedule, so this cannot be flaky; under ASan a frame freed
// while held is a reported use-after-free.
TEST(ShadowFrameExchange, reader_sees_increasing_intact_frames_under_concurrent_publish) {
  // Each frame builds its surface's shadow index (a new surface each time): 25k frames are
  // tens of thousands of exchanges under the reader's spin, in seconds under the sanitisers.
  constexpr uint64_t FRAMES = 25000;
  ShadowFrameExchange x;
  std::atomic<bool> done{false};
  uint64_t reads = 0, went_back = 0, torn = 0, last = 0;
  std::thread reader([&] {
    for (uint64_t i = 0; !done.load(std::memory_order_acquire) || reads == 0; ++i) {
      const ShadowFrame* f = x.acquire();
      if (!f) continue;  // nothing published yet
      ++reads;
      if (f->generation() < last) ++went_back;
      last = f->generation();
      if (!intact(*f)) ++torn;
      if (!intact(*f)) ++torn;  // read it twice: it must not change while held
      if (i % 7 == 0) x.release();
    }
    x.release();
  });
  for (uint64_t g = 1; g <= FRAMES; ++g) x.publish(make_frame(g));
  done.store(true, std::memory_order_release);
  reader.join();
  EXPECT_GT(reads, 0u);
  EXPECT_EQ(went_back, 0u);
  EXPECT_EQ(torn, 0u);
  EXPECT_LE(last, FRAMES);
  const ShadowFrame* f = x.acquire();
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->generation(), FRAMES);
  EXPECT_TRUE(intact(*f));
}

std::unique_ptr<const ShadowFrame> frame_of(uint64_t g, const std::vector<std::shared_ptr<const Surface>>& surfaces,
                                            const View4& view) {
  std::vector<ShadowItemData> items;
  for (const auto& s : surfaces) items.push_back({s, nullptr, nullptr, nullptr});
  return std::make_unique<const ShadowFrame>(g, view, std::move(items));
}

View4 turned(double a) {
  View4 v;
  v.rotation = so4_from_angles({0.3 + a, 0.7, -0.4, 1.1 - a, 0.2, -0.9});
  return v;
}

void expect_same_curves(const SheetCrossings& x, const std::vector<ShadowCurve>& want) {
  ASSERT_EQ(x.curves.size(), want.size());
  ASSERT_EQ(x.lines.size(), want.size());
  ASSERT_EQ(x.indexes.size(), want.size());
  for (size_t c = 0; c < want.size(); ++c) {
    EXPECT_EQ(x.curves[c].points, want[c].points);
    EXPECT_EQ(x.curves[c].near_face, want[c].near_face);
    EXPECT_EQ(x.lines[c].positions.size(), want[c].points.size());
  }
}

// A lone surface too large to have its shadow's self-intersection curves computed at
// publish gets them from the exchange's worker: the same curves as computed directly. A
// frame of the same surface under the same view reuses them at once; frames that went by
// before their turn are skipped; a frame of two surfaces or an exchange without background
// analysis gets none.
TEST(ShadowFrameExchange, a_large_lone_surface_gets_its_sheet_crossings_from_the_background_worker) {
  const auto s = clifford_torus(60);  // 7200 triangles
  ASSERT_GT(s->triangles.size(), ShadowFrame::kSheetCrossingsMaxTriangles);
  const auto want = shadow_self_intersections(*s, turned(0));
  ASSERT_FALSE(want.empty());

  ShadowFrameExchange x;
  x.publish(frame_of(1, {s}, turned(0)));
  ASSERT_TRUE(x.wait_for_background(60));
  ASSERT_NE(x.latest()->sheet_crossings(0), nullptr);
  expect_same_curves(*x.latest()->sheet_crossings(0), want);
  const SheetCrossings* first = x.latest()->sheet_crossings(0);

  x.publish(frame_of(2, {s}, turned(0)));  // same surface, same view: no wait
  EXPECT_EQ(x.latest()->sheet_crossings(0), first);

  // A user turning the view: each publish supersedes the last; the newest gets its curves.
  for (int k = 1; k <= 8; ++k) x.publish(frame_of(2 + uint64_t(k), {s}, turned(0.05 * k)));
  ASSERT_TRUE(x.wait_for_background(60));
  ASSERT_NE(x.latest()->sheet_crossings(0), nullptr);
  expect_same_curves(*x.latest()->sheet_crossings(0), shadow_self_intersections(*s, turned(0.4)));

  x.publish(frame_of(20, {s, clifford_torus(4)}, turned(0)));  // two surfaces: both get theirs
  ASSERT_TRUE(x.wait_for_background(60));
  EXPECT_NE(x.latest()->sheet_crossings(0), nullptr);
  EXPECT_NE(x.latest()->sheet_crossings(1), nullptr);

  {  // with a curve item: none (the sticky mode searches, curves included)
    std::vector<ShadowItemData> items{{s, nullptr, nullptr, nullptr}, {nullptr, std::make_shared<Curve>(), nullptr, nullptr}};
    x.publish(std::make_unique<const ShadowFrame>(21, turned(0), std::move(items)));
    ASSERT_TRUE(x.wait_for_background(60));
    EXPECT_EQ(x.latest()->sheet_crossings(0), nullptr);
  }

  // Without background analysis nothing computes them (in a view not seen before: curves
  // already known for a surface and view are handed to every frame that shows them).
  ShadowFrameExchange quiet(false);
  quiet.publish(frame_of(1, {s}, turned(0.9)));
  EXPECT_TRUE(quiet.wait_for_background(0));
  EXPECT_EQ(quiet.latest()->sheet_crossings(0), nullptr);
}

// While frames stream (a view turning every frame) the worker computes nothing and the
// newest frame says its curves are being updated; once the frames stop for the settle
// time, the last frame gets its curves, equal to a fresh computation for its view, and
// only it was computed.
TEST(ShadowFrameExchange, streaming_frames_are_analysed_once_they_settle_and_the_last_one_gets_fresh_curves) {
  const auto s = clifford_torus(61);  // 7442 triangles: over the at-publish limit
  ASSERT_GT(s->triangles.size(), ShadowFrame::kSheetCrossingsMaxTriangles);
  ShadowFrameExchange x(true, /*settle_s=*/1.0);
  for (int k = 0; k < 12; ++k) {
    x.publish(frame_of(1 + uint64_t(k), {s}, turned(0.013 * k)));
    EXPECT_EQ(x.analysis_state(), SheetCrossingsWorker::State::Settling);
    EXPECT_EQ(x.latest()->sheet_crossings(0), nullptr);
  }
  EXPECT_EQ(x.analysis_counts().completed, 0u);  // nothing ran while the frames came
  ASSERT_TRUE(x.wait_for_background(60));
  EXPECT_EQ(x.analysis_state(), SheetCrossingsWorker::State::Current);
  ASSERT_NE(x.latest()->sheet_crossings(0), nullptr);
  expect_same_curves(*x.latest()->sheet_crossings(0), shadow_self_intersections(*s, turned(0.013 * 11)));
  EXPECT_EQ(x.analysis_counts().completed, 1u);
  EXPECT_EQ(x.analysis_counts().abandoned, 0u);
}

// A frame of another state while a job runs: the running job is abandoned (its frame is
// no longer current) or, when it finished first, done; either way the newest frame ends with
// its own fresh curves, and while its analysis runs the state says so.
TEST(ShadowFrameExchange, a_running_analysis_is_abandoned_for_a_newer_frame_which_gets_its_own_curves) {
  const auto s = clifford_torus(120);  // 28.8k triangles: long enough to be caught running
  ShadowFrameExchange x(true, /*settle_s=*/0.0);
  x.publish(frame_of(1, {s}, turned(0)));
  bool saw_running = false;
  for (int i = 0; i < 20000 && !saw_running; ++i) {
    saw_running = x.analysis_state() == SheetCrossingsWorker::State::Running;
    if (saw_running) EXPECT_EQ(x.latest()->sheet_crossings(0), nullptr);  // updating: no curves shown
    else std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  EXPECT_TRUE(saw_running);
  x.publish(frame_of(2, {s}, turned(0.2)));
  ASSERT_TRUE(x.wait_for_background(120));
  const auto c = x.analysis_counts();
  EXPECT_EQ(c.completed + c.abandoned, 2u);
  EXPECT_GE(c.completed, 1u);
  ASSERT_NE(x.latest()->sheet_crossings(0), nullptr);
  expect_same_curves(*x.latest()->sheet_crossings(0), shadow_self_intersections(*s, turned(0.2)));
}

TEST(ThreadRole, a_background_thread_is_put_behind_the_interactive_ones) {
  const bool already = this_thread_is_background();  // a test run started at nice 10 or more
  bool before = true, after = false;
  std::string got;
  std::thread([&] {
    before = this_thread_is_background();
    got = make_this_thread_background();
    after = this_thread_is_background();
  }).join();
  EXPECT_EQ(before, already);
  if (!already) {
    EXPECT_EQ(got, std::string("nice 10"));
  }
  EXPECT_TRUE(after);
  EXPECT_EQ(this_thread_is_background(), already);  // the caller's own class is untouched
}

// Distance from shadow point p to the shadow of triangle f of s.
double distance_to_face(const Surface& s, uint32_t f, const View4& view, const glm::dvec3& p) {
  glm::dvec3 q[3];
  for (int k = 0; k < 3; ++k) q[k] = project(view, s.positions[s.triangles[f][k]]).position;
  const double pp[3] = {p.x, p.y, p.z}, a[3] = {q[0].x, q[0].y, q[0].z}, b[3] = {q[1].x, q[1].y, q[1].z},
               c[3] = {q[2].x, q[2].y, q[2].z};
  double bary[3];
  closest_on_triangle(pp, a, b, c, bary);
  return glm::length(bary[0] * q[0] + bary[1] * q[1] + bary[2] * q[2] - p);
}

// A frame of two surfaces: each one's curves are its share of the curves of one mesh of
// both (its own crossings and those with the other), every segment lying on the two faces
// it names, of the items it names.
TEST(ShadowFrame, two_surfaces_share_the_curves_where_their_shadows_meet_themselves_and_each_other) {
  const auto a = clifford_torus(30);
  auto b = std::make_shared<Surface>(*clifford_torus(24));
  const glm::dmat4 turn = so4_from_angles({0.4, -0.3, 0.8, 0.2, -0.6, 0.5});
  for (glm::dvec4& p : b->positions) p = 0.9 * (turn * p);
  const View4 view = turned(0.2);
  const auto f = frame_of(1, {a, b}, view);  // 3000 triangles: computed with the frame
  const std::vector<const Surface*> items{a.get(), b.get()};
  size_t own[2] = {0, 0}, between[2] = {0, 0};
  for (uint32_t i = 0; i < 2; ++i) {
    const SheetCrossings* x = f->sheet_crossings(i);
    ASSERT_NE(x, nullptr);
    ASSERT_EQ(x->near_item.size(), x->curves.size());
    for (size_t c = 0; c < x->curves.size(); ++c) {
      const ShadowCurve& sc = x->curves[c];
      ASSERT_EQ(sc.near_face.size(), sc.closed ? sc.points.size() : sc.points.size() - 1);
      for (size_t k = 0; k < sc.near_face.size(); ++k) {
        const uint32_t ni = x->near_item[c][k], fi = x->far_item[c][k];
        ASSERT_LT(ni, 2u);
        ASSERT_LT(fi, 2u);
        EXPECT_TRUE(ni == i || fi == i);
        ASSERT_LT(sc.near_face[k], items[ni]->triangles.size());
        ASSERT_LT(sc.far_face[k], items[fi]->triangles.size());
        const glm::dvec3 mid = 0.5 * (sc.points[k] + sc.points[(k + 1) % sc.points.size()]);
        EXPECT_LT(distance_to_face(*items[ni], sc.near_face[k], view, mid), 1e-9);
        EXPECT_LT(distance_to_face(*items[fi], sc.far_face[k], view, mid), 1e-9);
        (ni == fi ? own : between)[i] += 1;
      }
    }
  }
  // Both shares hold the same segments between the two; the own ones are each surface's.
  EXPECT_GT(between[0], 0u);
  EXPECT_EQ(between[0], between[1]);
  size_t self_a = 0, self_b = 0;
  for (const ShadowCurve& c : shadow_self_intersections(*a, view)) self_a += c.near_face.size();
  for (const ShadowCurve& c : shadow_self_intersections(*b, view)) self_b += c.near_face.size();
  EXPECT_EQ(own[0], self_a);
  EXPECT_EQ(own[1], self_b);

  // A triangle of the first with a bad index (past its vertices, inside the second's once
  // the two are one mesh) crosses nothing: the shares stay as they were.
  auto bad = std::make_shared<Surface>(*a);
  bad->triangles.push_back({0, 1, uint32_t(a->positions.size() + 5)});
  const auto fb = frame_of(2, {bad, b}, view);
  for (uint32_t i = 0; i < 2; ++i) {
    size_t n = 0, m = 0;
    for (const ShadowCurve& c : fb->sheet_crossings(i)->curves) n += c.near_face.size();
    for (const ShadowCurve& c : f->sheet_crossings(i)->curves) m += c.near_face.size();
    EXPECT_EQ(n, m) << "item " << i;
  }
}

// The haptic thread reads a frame's curves while the worker fills them: it sees none or
// all of them, never waits, and every frame it sees with curves has its own view's.
TEST(ShadowFrameExchange, a_reader_sees_no_curves_or_whole_curves_while_the_worker_fills_them) {
  const auto s = clifford_torus(60);
  std::vector<size_t> want;  // curve point totals per view
  for (int k = 0; k < 6; ++k) {
    size_t n = 0;
    for (const ShadowCurve& c : shadow_self_intersections(*s, turned(0.1 * k))) n += c.points.size();
    want.push_back(n);
  }
  ShadowFrameExchange x;
  std::atomic<bool> stop{false};
  std::atomic<size_t> seen{0}, wrong{0};
  std::thread reader([&] {
    while (!stop.load()) {
      const ShadowFrame* f = x.acquire();
      if (!f) continue;
      if (const SheetCrossings* c = f->sheet_crossings(0)) {
        size_t n = 0;
        for (const ShadowCurve& sc : c->curves) n += sc.points.size();
        wrong += n != want[f->generation() % want.size()] || c->lines.size() != c->curves.size();
        ++seen;
      }
      x.release();
    }
  });
  for (uint64_t g = 0; g < 24; ++g) {
    x.publish(frame_of(g, {s}, turned(0.1 * double(g % want.size()))));
    if (g % 4 == 3) {
      EXPECT_TRUE(x.wait_for_background(60));  // not ASSERT: the reader must be joined
    }
  }
  stop = true;
  reader.join();
  EXPECT_GT(seen.load(), 0u);
  EXPECT_EQ(wrong.load(), 0u);
}

// The exchange goes (the app closing) while the worker computes a frame's curves: the
// worker finishes into a slot nobody reads, the exchange's destructor waits for it, and
// nothing is left holding the frames' slots or the surface.
TEST(ShadowFrameExchange, closing_while_the_worker_computes_frees_everything) {
  std::weak_ptr<const Surface> surface;
  std::vector<std::weak_ptr<SheetCrossingsSlot>> slots;
  for (int k = 0; k < 3; ++k) {
    auto s = clifford_torus(80);
    surface = s;
    ShadowFrameExchange x;
    x.publish(frame_of(1, {s}, turned(0.1 * k)));
    slots.push_back(x.latest()->sheet_crossings_slot(0));
    x.publish(frame_of(2, {std::move(s)}, turned(0.1 * k + 0.05)));
    slots.push_back(x.latest()->sheet_crossings_slot(0));
  }
  EXPECT_TRUE(surface.expired());
  for (const auto& w : slots) EXPECT_TRUE(w.expired());
}

}  // namespace
}  // namespace sb::core
