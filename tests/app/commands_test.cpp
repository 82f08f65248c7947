// The UI's commands without a window: AppUi (as the panels see it, a render::UiModel)
// sends each change through AppCommands to the session or the scene, and the panels'
// next read shows it. No friend access and no window are involved.
#include <gtest/gtest.h>

#include <app_ui.h>
#include <commands.h>
#include <core/thread_role.h>
#include <nlohmann/json.hpp>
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

namespace sb::app {
namespace {

TEST(app_commands, every_command_is_told_as_json_that_apply_command_gives_back_the_same_way) {
  Harness a;
  std::vector<nlohmann::json> told;
  a.commands.on_command = [&](const nlohmann::json& c) { told.push_back(c); };
  std::string error;
  ASSERT_TRUE(a.commands.set_param(0, "radius_u", "0.75", &error)) << error;
  a.commands.set_item_visible(0, false);
  a.commands.set_projection(true, 3.5);
  a.commands.select_device("simulated");
  // A panel widget sets the value itself and says so: told as the set_param that does it.
  sb::IParameters* p = a.scene.items()[0].object->get()->parameters();
  ASSERT_TRUE(loader::set_param_text(p, "radius_v", "0.25", &error)) << error;
  for (uint32_t i = 0; i < p->count(); ++i) {
    SbParamInfo info{};
    info.struct_size = sizeof info;
    if (p->info(i, &info) == SB_OK && std::string(info.id) == "radius_v") a.ui.on_param_changed(0, i);
  }
  ASSERT_EQ(told.size(), 5u);  // set_param once, not twice through param_changed
  EXPECT_EQ(told[0]["cmd"], "set_param");
  EXPECT_EQ(told[4]["key"], "radius_v");
  // The same commands given to a second workbench leave it in the same state.
  Harness b;
  for (const nlohmann::json& c : told) EXPECT_TRUE(apply_command(b.commands, c, &error)) << c.dump() << ": " << error;
  EXPECT_EQ(b.scene.items()[0].visible, false);
  EXPECT_EQ(b.scene.view().projection, core::Projection::Perspective);
  EXPECT_EQ(b.scene.view().eye_distance, 3.5);
  ASSERT_NE(b.session.device(), nullptr);
  EXPECT_EQ(b.session.device()->id(), "simulated");
  const auto va = loader::read_params(a.scene.items()[0].object->get()->parameters());
  const auto vb = loader::read_params(b.scene.items()[0].object->get()->parameters());
  ASSERT_EQ(va.size(), vb.size());
  for (size_t i = 0; i < va.size(); ++i)
    EXPECT_EQ(loader::format_param(va[i], p), loader::format_param(vb[i], b.scene.items()[0].object->get()->parameters()));
}

TEST(app_commands, a_hostile_command_is_refused_with_a_sentence_and_changes_nothing) {
  Harness h;
  const char* bad[] = {
      "7", "{}", "{\"cmd\": 3}", "{\"cmd\": \"format_disk\"}", "{\"cmd\": \"set_param\", \"item\": -1, \"key\": \"radius_u\", \"value\": \"1\"}",
      "{\"cmd\": \"set_param\", \"item\": 0, \"key\": \"radius_u\", \"value\": 1}",
      "{\"cmd\": \"set_param\", \"item\": 99, \"key\": \"radius_u\", \"value\": \"1\"}",
      "{\"cmd\": \"set_projection\", \"perspective\": true, \"eye_distance\": -2}",
      "{\"cmd\": \"set_projection\", \"perspective\": \"yes\", \"eye_distance\": 2}",
      "{\"cmd\": \"set_item_visible\", \"item\": 0}",
      "{\"cmd\": \"set_calibration\", \"su_per_m\": 10, \"centre_m\": [0, 0], \"axis\": [0, 1, 2], \"sign\": [1, 1, 1]}",
      "{\"cmd\": \"set_calibration\", \"su_per_m\": 10, \"centre_m\": [0, 0, 0], \"axis\": [0.5, 1, 2], \"sign\": [1, 1, 1]}",
      "{\"cmd\": \"set_calibration\", \"su_per_m\": 10, \"centre_m\": [0, 0, 0], \"axis\": [4294967296, 1, 2], \"sign\": [1, 1, 1]}",
      "{\"cmd\": \"go_to_station\", \"station\": \"one\"}",
      "{\"cmd\": \"select_mode\"}",
  };
  const core::View4 before = h.scene.view();
  for (const char* text : bad) {
    std::string error;
    EXPECT_FALSE(apply_command(h.commands, nlohmann::json::parse(text), &error)) << text;
    EXPECT_FALSE(error.empty()) << text;
  }
  EXPECT_TRUE(h.scene.items()[0].visible);
  EXPECT_EQ(h.scene.view().projection, before.projection);
  EXPECT_EQ(h.scene.view().eye_distance, before.eye_distance);
}

// The MQTT leader builds its scene message only when geometry_generation or
// params_generation moved: every change that message shows must move one of them, and a
// view turn (every frame while the view animates) neither.
TEST(app_commands, item_and_parameter_changes_move_the_scene_generations_and_a_view_turn_does_not) {
  Harness h;
  auto generations = [&] { return std::make_pair(h.scene.geometry_generation(), h.scene.params_generation()); };
  auto g = generations();
  h.scene.set_rotation(core::plane_rotation(core::Plane::XW, 0.4));
  h.scene.set_rotation(core::plane_rotation(core::Plane::YZ, 0.2));
  EXPECT_EQ(generations(), g) << "a view turn moved a scene generation";
  std::string error;
  ASSERT_TRUE(h.commands.set_param(0, "radius_u", "0.75", &error)) << error;  // a rebuild
  EXPECT_GT(h.scene.geometry_generation(), g.first);
  EXPECT_GT(h.scene.params_generation(), g.second);
  // An edited item's rebuild waits for the user: only the value changed.
  g = generations();
  h.scene.items()[0].edited = true;
  ASSERT_TRUE(h.commands.set_param(0, "radius_u", "0.5", &error)) << error;
  ASSERT_TRUE(h.commands.rebuild_pending(0));
  EXPECT_EQ(h.scene.geometry_generation(), g.first);
  EXPECT_GT(h.scene.params_generation(), g.second);
  g = generations();
  h.scene.remove_all_items();
  EXPECT_GT(h.scene.geometry_generation(), g.first) << "the items went and the generation stayed";
}

}  // namespace
}  // namespace sb::app
