// The UI's commands without a window: AppUi (as the panels see it, a render::UiModel)
// sends each change through AppCommands to the session or the scene, and the panels'
// next read shows it. No friend access and no window are involved.
#include <gtest/gtest.h>

#include <app_ui.h>
#include <commands.h>
#include <core/thread_role.h>
#include <session.h>

#include "scene_harness.h"

namespace sb::app {
namespace {

struct Harness : SceneHarness {
  SceneService scene_service{scene};
  ShadowQueryService shadow_query;
  ViewCentreService view_centre;
  Report report;
  Options options;
  ProfileSpec profile;
  std::vector<std::string> messages;
  std::vector<std::string> summaries;
  Session::MessageFn say = [this](int, const std::string& text) { messages.push_back(text); };
  Session session{options, profile, host, services, frames, scene, scene_service, shadow_query, view_centre, report, say};
  Commands commands{session, scene, view_centre, say};
  AppUi app_ui{commands, UiSources{registry, profile, session, scene, summaries, messages, log}};
  render::UiModel& ui = app_ui;

  Harness() {
    services.set(SB_SERVICE_SCENE, static_cast<sb::IScene*>(&scene_service));
    services.set(SB_SERVICE_SHADOW_QUERY, static_cast<sb::IShadowQuery*>(&shadow_query));
    services.set(SB_SERVICE_SHADOW_QUERY_V2, static_cast<sb::IShadowQuery2*>(&shadow_query));
    services.set(SB_SERVICE_VIEW_CENTRE, static_cast<sb::IViewCentre*>(&view_centre));
    std::string error;
    EXPECT_TRUE(scene.add_item(host, {"flat_torus", {{"resolution_u", "4"}, {"resolution_v", "4"}}}, &error)) << error;
    session.start_servo(haptics::ServoConfig{});
  }
  ~Harness() { session.shutdown(log.dropped(), [](double) {}); }
};

TEST(app_commands, the_ui_selects_a_device_and_a_mode_through_the_session) {
  Harness h;
  h.ui.on_device_selected("simulated");
  ASSERT_NE(h.session.device(), nullptr);
  EXPECT_EQ(h.session.device()->id(), "simulated");
  EXPECT_EQ(h.ui.devices().current, "simulated");
  h.ui.on_mode_selected("inspect");
  ASSERT_NE(h.session.mode(), nullptr);
  EXPECT_EQ(h.session.mode()->id(), "inspect");
  EXPECT_EQ(h.report.mode, "inspect");
  EXPECT_EQ(h.ui.modes().current, "inspect");
  EXPECT_EQ(h.session.servo()->requested_mode(), h.session.mode()->get());  // the loop has it
  // A mode that does not exist leaves the current one in place, with a message.
  const size_t said = h.messages.size();
  EXPECT_FALSE(h.commands.select_mode("no_such_mode"));
  EXPECT_EQ(h.session.mode()->id(), "inspect");
  EXPECT_GT(h.messages.size(), said);
}

TEST(app_commands, set_param_rebuilds_the_item_and_the_panel_reads_the_new_value) {
  Harness h;
  ASSERT_EQ(h.scene.items().size(), 1u);
  const uint64_t version = h.scene.items()[0].geometry_version;
  const uint64_t published = h.scene.publish_count();
  std::string error;
  ASSERT_TRUE(h.commands.set_param(0, "radius_u", "0.75", &error)) << error;
  EXPECT_GT(h.scene.items()[0].geometry_version, version);  // SB_PARAM_REBUILD: rebuilt
  EXPECT_GT(h.scene.publish_count(), published);             // and a new frame published
  const std::vector<render::SceneItemRow> rows = h.ui.items();
  ASSERT_EQ(rows.size(), 1u);
  bool found = false;
  for (const loader::ParamValue& v : loader::read_params(rows[0].params)) {
    if (v.id != "radius_u") continue;
    found = true;
    EXPECT_DOUBLE_EQ(v.number, 0.75);
  }
  EXPECT_TRUE(found);
  EXPECT_FALSE(h.commands.set_param(0, "no_such_key", "1", &error));
  EXPECT_NE(error.find("no_such_key"), std::string::npos) << error;
  EXPECT_FALSE(h.commands.set_param(7, "radius_u", "1", &error));  // no item 7
}

TEST(app_commands, hiding_an_item_publishes_and_resets_the_view_centre) {
  Harness h;
  const double centre[3] = {0.5, 0, 0};
  h.view_centre.set_centre(centre);
  const uint64_t published = h.scene.publish_count();
  h.ui.on_item_visible(0, false);
  EXPECT_FALSE(h.scene.items()[0].visible);
  EXPECT_FALSE(h.ui.items()[0].visible);
  EXPECT_GT(h.scene.publish_count(), published);
  EXPECT_EQ(h.view_centre.centre(), glm::dvec3(0.0));
}

TEST(app_commands, the_projection_and_view_commands_reach_the_scene_and_their_hooks) {
  Harness h;
  render::ViewUiState s = h.ui.view_state();
  s.perspective = true;
  s.eye_distance = 7.5;
  h.ui.on_view_state_changed(s);
  EXPECT_EQ(h.scene.view().projection, core::Projection::Perspective);
  EXPECT_DOUBLE_EQ(h.scene.view().eye_distance, 7.5);
  int best = 0, reset = 0;
  h.commands.on_best_view = [&] { ++best; };
  h.commands.on_reset_view = [&] { ++reset; };
  h.ui.on_best_view();
  h.commands.reset_view();
  EXPECT_EQ(best, 1);
  EXPECT_EQ(reset, 1);
}

}  // namespace
}  // namespace sb::app
