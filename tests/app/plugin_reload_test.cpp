// --watch: a plugin file replaced during a session is reloaded from a fresh copy; the
// scene's object and the session's mode are the new version's, with the old instances'
// parameter values, and the mode was handed over through the servo loop (zero force).
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include <core/thread_role.h>
#include <plugin_reload.h>
#include <session.h>

#include "scene_harness.h"

namespace sb::app {
namespace {
namespace fs = std::filesystem;

double param(sb::IParameters* p, const char* id) {
  for (const loader::ParamValue& v : loader::read_params(p))
    if (v.id == id) return v.number;
  return -1;
}
bool has_param(sb::IParameters* p, const char* id) {
  for (const loader::ParamValue& v : loader::read_params(p))
    if (v.id == id) return true;
  return false;
}

// Replaces dst with src the way a build does: a new file renamed over the old one.
void replace_file(const fs::path& src, const fs::path& dst) {
  const fs::path tmp = dst.string() + ".tmp";
  fs::copy_file(src, tmp, fs::copy_options::overwrite_existing);
  fs::rename(tmp, dst);
}

struct Harness : SceneHarness {
  SceneService scene_service{scene};
  ShadowQueryService shadow_query;
  ViewCentreService view_centre;
  Report report;
  Options options;
  ProfileSpec profile;
  std::vector<std::string> messages;
  Session::MessageFn say = [this](int, const std::string& text) { messages.push_back(text); };
  Session session{options, profile, host, services, frames, scene, scene_service, shadow_query, view_centre, report, say};
  fs::path dir = fs::temp_directory_path() / ("sb_reload_test_" + std::to_string(::getpid()));
  Harness() {
    services.set(SB_SERVICE_SCENE, static_cast<sb::IScene*>(&scene_service));
    fs::create_directories(dir);
    for (const char* f : {"watch_object.so", "watch_mode.so"}) {
      fs::copy_file(fs::path(SB_WATCH_V1) / f, dir / f, fs::copy_options::overwrite_existing);
      registry.load_file((dir / f).string());
    }
    session.start_servo(haptics::ServoConfig{});
  }
  ~Harness() {
    session.shutdown(log.dropped(), [](double) {});
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

TEST(plugin_reload, a_replaced_file_is_reloaded_and_its_instances_keep_their_parameters) {
  Harness h;
  std::string error;
  ASSERT_TRUE(h.scene.add_item(h.host, {"watch_object", {{"radius", "1.5"}}}, &error)) << error;
  ASSERT_TRUE(h.session.select_device({"simulated", {}}));
  ASSERT_TRUE(h.session.select_mode({"watch_mode", {{"radius", "0.7"}, {"level", "4"}}}));
  ASSERT_EQ(h.scene.items()[0].curves[0]->positions.size(), 16u);
  const std::string old_mode_path = h.session.mode()->path();

  PluginReloader reloader(h.registry, h.host, h.session, h.scene, h.say, /*settle_s=*/0.0);
  reloader.watch_loaded();
  EXPECT_EQ(reloader.step(), 0u);  // nothing changed yet
  replace_file(fs::path(SB_WATCH_V2) / "watch_object.so", h.dir / "watch_object.so");
  replace_file(fs::path(SB_WATCH_V2) / "watch_mode.so", h.dir / "watch_mode.so");
  EXPECT_EQ(reloader.step(), 2u);

  // The registry has the new version under the same id; the old record says it was replaced.
  const loader::PluginRecord* object = h.registry.find("watch_object");
  ASSERT_NE(object, nullptr);
  EXPECT_EQ(object->description, "Watch fixture, version 2.");
  EXPECT_EQ(object->source(), (h.dir / "watch_object.so").string());
  EXPECT_NE(object->path, object->source());  // opened from a copy under a new name

  // The object: the new code builds (24 points) with the old instance's radius.
  SceneItem& item = h.scene.items()[0];
  EXPECT_EQ(item.object->path(), object->path);
  EXPECT_EQ(item.curves[0]->positions.size(), 24u);
  EXPECT_DOUBLE_EQ(param(item.object->raw()->parameters(), "radius"), 1.5);
  EXPECT_DOUBLE_EQ(param(item.object->raw()->parameters(), "level"), 1.0);  // v1's value, not v2's default 2
  EXPECT_DOUBLE_EQ(param(item.object->raw()->parameters(), "extra"), 3.0);  // new in v2: its default

  // The mode: a new instance of the new version, in the servo loop, values carried over.
  ASSERT_NE(h.session.mode(), nullptr);
  EXPECT_NE(h.session.mode()->path(), old_mode_path);
  EXPECT_EQ(h.session.mode()->path(), h.registry.find("watch_mode")->path);
  EXPECT_EQ(h.session.servo()->requested_mode(), h.session.mode()->get());
  EXPECT_DOUBLE_EQ(param(h.session.mode()->raw()->parameters(), "radius"), 0.7);
  EXPECT_DOUBLE_EQ(param(h.session.mode()->raw()->parameters(), "level"), 4.0);
  EXPECT_TRUE(has_param(h.session.mode()->raw()->parameters(), "extra"));
  EXPECT_EQ(reloader.step(), 0u);  // each change is reloaded once
}

TEST(plugin_reload, a_broken_replacement_leaves_the_loaded_version_in_use) {
  Harness h;
  std::string error;
  ASSERT_TRUE(h.scene.add_item(h.host, {"watch_object", {{"radius", "1.5"}}}, &error)) << error;
  PluginReloader reloader(h.registry, h.host, h.session, h.scene, h.say, 0.0);
  reloader.watch_loaded();
  const std::string before = h.scene.items()[0].object->path();
  {
    const fs::path tmp = h.dir / "junk.tmp";
    FILE* f = std::fopen(tmp.c_str(), "w");
    std::fputs("not a library\n", f);
    std::fclose(f);
    fs::rename(tmp, h.dir / "watch_object.so");
  }
  EXPECT_EQ(reloader.step(), 0u);
  EXPECT_EQ(h.scene.items()[0].object->path(), before);
  ASSERT_NE(h.registry.find("watch_object"), nullptr);
  EXPECT_EQ(h.registry.find("watch_object")->description, "Watch fixture, version 1.");
  bool said = false;
  for (const std::string& m : h.messages) said |= m.find("reload refused") != std::string::npos;
  EXPECT_TRUE(said);
}

// An instance of the replaced library that throws later disables that library only: the
// fresh copy under the same id stays loaded, and a failure of the fresh copy's own
// instance disables it.
TEST(plugin_reload, an_old_instance_that_throws_disables_its_own_library_not_the_reload) {
  Harness h;
  std::string error;
  auto old_instance = h.host.create_object("watch_object", &error);
  ASSERT_TRUE(old_instance) << error;
  replace_file(fs::path(SB_WATCH_V2) / "watch_object.so", h.dir / "watch_object.so");
  const loader::PluginRecord* fresh = h.registry.reload((h.dir / "watch_object.so").string(), &error);
  ASSERT_NE(fresh, nullptr) << error;
  const std::string fresh_path = fresh->path;
  ASSERT_NE(fresh_path, old_instance->path());

  EXPECT_FALSE(old_instance->check("build", SB_ERR_EXCEPTION));
  EXPECT_TRUE(old_instance->disabled());
  const loader::PluginRecord* found = h.registry.find("watch_object");
  ASSERT_NE(found, nullptr) << "the reloaded version was disabled by the old one's failure";
  EXPECT_EQ(found->path, fresh_path);
  EXPECT_EQ(found->description, "Watch fixture, version 2.");
  auto fresh_instance = h.host.create_object("watch_object", &error);
  ASSERT_TRUE(fresh_instance) << error;

  EXPECT_FALSE(fresh_instance->check("build", SB_ERR_EXCEPTION));
  EXPECT_EQ(h.registry.find("watch_object"), nullptr);
  for (const loader::PluginRecord& r : h.registry.records()) {
    if (r.path != fresh_path) continue;
    EXPECT_NE(r.reason.find("build threw"), std::string::npos) << r.reason;
  }
}

}  // namespace
}  // namespace sb::app
