// sb.scene.v1 as modes use it: set_view takes rotations only, and only from main.
#include "scene_model.h"

#include <cmath>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <core/thread_role.h>

namespace sb::app {
namespace {

struct Rig {
  core::ShadowFrameExchange frames{false};
  SceneModel scene{frames};
  std::vector<std::string> logged;
  SceneService service{scene, [this](const std::string& s) { logged.push_back(s); }};
  sb::IScene& abi() { return service; }
  uint64_t generation() const { return frames.latest() ? frames.latest()->generation() : 0; }
};

std::vector<double> row_major(const glm::dmat4& m) {
  std::vector<double> r(16);
  to_row_major(m, r.data());
  return r;
}

template <class Fn>
void on_haptic_thread(Fn fn) {
  std::thread t([&] {
    core::this_thread_role() = core::ThreadRole::Haptic;
    fn();
  });
  t.join();
}

TEST(scene_service, set_view_refuses_a_matrix_that_is_not_a_rotation_and_logs_why) {
  Rig rig;
  rig.scene.set_rotation(core::plane_rotation(core::Plane::XW, 0.5));
  const uint64_t gen = rig.generation();
  const glm::dmat4 before = rig.scene.view().rotation;
  glm::dmat4 rank3(1.0);
  rank3[2] = rank3[1];
  glm::dmat4 reflection(1.0);
  reflection[0][0] = -1.0;
  const std::vector<double> nan_entry = [] {
    std::vector<double> m = row_major(glm::dmat4(1.0));
    m[6] = std::nan("");
    return m;
  }();
  const std::vector<std::vector<double>> bad = {row_major(glm::dmat4(0.0)), row_major(rank3),
                                                row_major(glm::dmat4(3.0)), row_major(reflection), nan_entry};
  for (const auto& m : bad) EXPECT_EQ(rig.abi().set_view(m.data()), SB_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(rig.abi().set_view(nullptr), SB_ERR_INVALID_ARGUMENT);
  // Nothing was published and the view is the one before: no NaN reaches a tick.
  EXPECT_EQ(rig.generation(), gen);
  EXPECT_EQ(rig.scene.view().rotation, before);
  EXPECT_EQ(rig.service.refused_views(), bad.size() + 1);
  ASSERT_FALSE(rig.logged.empty());
  EXPECT_NE(rig.logged.front().find("IScene::set_view refused: not a rotation"), std::string::npos)
      << rig.logged.front();
  bool said_reflection = false, said_finite = false;
  for (const std::string& l : rig.logged) {
    said_reflection |= l.find("determinant -1") != std::string::npos;
    said_finite |= l.find("not finite") != std::string::npos;
  }
  EXPECT_TRUE(said_reflection);
  EXPECT_TRUE(said_finite);
}

TEST(scene_service, set_view_takes_a_rotation_with_drift_and_removes_it) {
  Rig rig;
  glm::dmat4 r = core::so4_from_angles({0.1, 0.2, 0.3, 0.4, 0.5, 0.6});
  r[1] *= 1.0 + 1e-5;  // a mode's accumulated rounding
  const uint64_t gen = rig.generation();
  EXPECT_EQ(rig.abi().set_view(row_major(r).data()), SB_OK);
  EXPECT_GT(rig.generation(), gen);
  EXPECT_LT(core::orthonormality_error(rig.scene.view().rotation), 1e-14);
  EXPECT_TRUE(rig.logged.empty());
}

TEST(scene_service, main_only_methods_refuse_the_haptic_thread) {
  Rig rig;
  const uint64_t gen = rig.generation();
  const std::vector<double> turn = row_major(core::plane_rotation(core::Plane::YW, 0.3));
  int32_t rc = SB_OK;
  double got[16];
  for (double& g : got) g = -7;
  SbEvent e{};
  e.struct_size = sizeof e;
  e.type = SB_EVENT_CUSTOM;
  on_haptic_thread([&] {
    rc = rig.abi().set_view(turn.data());
    rig.abi().post_event(&e);
    rig.abi().get_view(got);
  });
  EXPECT_EQ(rc, SB_ERR_STATE);
  EXPECT_EQ(rig.generation(), gen);  // no frame was published from the tick
  EXPECT_TRUE(rig.service.take_events().empty());
  EXPECT_EQ(got[0], -7);  // get_view wrote nothing either
  EXPECT_GE(core::haptic_refusals("IScene::set_view"), 1u);
  EXPECT_GE(core::haptic_refusals("IScene::post_event"), 1u);
  // The same calls from main work.
  core::this_thread_role() = core::ThreadRole::Main;
  EXPECT_EQ(rig.abi().set_view(turn.data()), SB_OK);
  rig.abi().post_event(&e);
  EXPECT_EQ(rig.service.take_events().size(), 1u);
}

TEST(scene_service, a_contact_posted_from_frame_names_its_item_by_id_in_the_frame_the_mode_reads) {
  Rig rig;
  core::this_thread_role() = core::ThreadRole::Main;
  auto quad = std::make_shared<core::Surface>();
  quad->positions = {{0, 0, 0, 0}, {1, 0, 0, 0}, {1, 1, 0, 0}, {0, 1, 0, 0}};
  quad->triangles = {{0, 1, 2}, {0, 2, 3}};
  const uint64_t a = rig.scene.add_part(quad, nullptr), b = rig.scene.add_part(quad, nullptr);
  ASSERT_NE(a, b);
  // The frame loop pins the frame a mode's frame() reads; the mode's own edit publishes a
  // newer one (here without item a) before it posts.
  rig.frames.pin(rig.frames.latest());
  ASSERT_TRUE(rig.scene.remove_part(a));
  SbEvent e{};
  e.struct_size = sizeof e;
  e.type = SB_EVENT_CONTACT;
  e.a = 1;  // item b in the view the mode was given
  rig.abi().post_event(&e);
  e.type = SB_EVENT_CUSTOM;  // not about an item
  e.a = 0;
  rig.abi().post_event(&e);
  e.type = SB_EVENT_RELEASE;
  e.a = 7;  // past the view's items
  rig.abi().post_event(&e);
  rig.frames.unpin();
  e.type = SB_EVENT_COLLISION;  // unpinned: the latest frame, where b is item 0
  e.a = 0;
  rig.abi().post_event(&e);
  const auto events = rig.service.take_item_events();
  ASSERT_EQ(events.size(), 4u);
  EXPECT_EQ(events[0].second, b);
  EXPECT_EQ(events[1].second, 0u);
  EXPECT_EQ(events[2].second, 0u);
  EXPECT_EQ(events[3].second, b);
  EXPECT_TRUE(rig.service.take_item_events().empty());
}

}  // namespace
}  // namespace sb::app
