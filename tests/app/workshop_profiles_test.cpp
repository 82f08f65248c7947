// Workshop profiles as tool mixes: the shipped ones read with their stations, the chooser
// lists every profile (a broken one with its file and line), and hostile station lists,
// hidden panels and session recordings are refused with the file, the line and the reason.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "profile_chooser.h"
#include "session_recording.h"
#include "station_link.h"
#include "workshop_files.h"

namespace {

namespace fs = std::filesystem;
using namespace sb::app;

class WorkshopProfiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("sb_workshop_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_ / "scenes");
    std::ofstream(dir_ / "scenes" / "a.json") << R"({"shadowbench_scene": 1, "items": [{"object": "flat_torus"}]})";
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream((dir_ / name).string()) << text;
    return (dir_ / name).string();
  }
  fs::path dir_;
};

TEST(workshop_profiles, every_shipped_profile_reads_with_a_title_notes_and_stations_whose_scenes_read) {
  const auto entries = list_profiles(SB_ASSETS "/profiles");
  ASSERT_GE(entries.size(), 4u);
  EXPECT_EQ(fs::path(entries.front().path).filename(), "default.json");
  for (const ProfileEntry& e : entries) {
    ASSERT_TRUE(e.profile) << e.error;
    EXPECT_FALSE(e.profile->title.empty()) << e.path;
    EXPECT_FALSE(e.profile->leader_notes.empty()) << e.path;
    for (const StationSpec& s : e.profile->stations) {
      std::string error;
      EXPECT_FALSE(s.title.empty()) << e.path;
      EXPECT_TRUE(fs::path(s.scene).is_absolute()) << s.scene;
      EXPECT_TRUE(read_scene(s.scene, &error)) << error;
    }
    // Saving keeps the workshop: the stations, the notes, the hidden panels.
    std::string error;
    const auto again = parse_profile_text(profile_to_json(*e.profile), e.path, &error);
    ASSERT_TRUE(again) << error;
    EXPECT_EQ(again->stations.size(), e.profile->stations.size());
    EXPECT_EQ(again->leader_notes, e.profile->leader_notes);
    EXPECT_EQ(again->hide_panels, e.profile->hide_panels);
  }
  // The knot workshop is the tool mix it says it is.
  const auto knot = std::find_if(entries.begin(), entries.end(),
                                 [](const ProfileEntry& e) { return fs::path(e.path).stem() == "knot_workshop"; });
  ASSERT_NE(knot, entries.end());
  ASSERT_TRUE(knot->profile->mode);
  EXPECT_EQ(knot->profile->mode->id, "sticky");
  ASSERT_EQ(knot->profile->sonifiers.size(), 2u);
  EXPECT_EQ(knot->profile->sonifiers[0].id, "crossing_words");
  EXPECT_EQ(knot->profile->sonifiers[1].id, "gauss_narrator");
  EXPECT_GE(knot->profile->stations.size(), 3u);
}

TEST_F(WorkshopProfiles, station_scenes_and_plugin_folders_are_relative_to_the_profile) {
  fs::create_directories(dir_ / "sub" / "my_plugins");
  const std::string p = write("sub/p.json", R"({"shadowbench_profile": 1, "plugin_dirs": ["my_plugins"],
    "stations": [{"title": "one", "text": "first", "scene": "../scenes/a.json"}]})");
  std::string error;
  const auto prof = read_profile(p, &error);
  ASSERT_TRUE(prof) << error;
  ASSERT_EQ(prof->plugin_dirs.size(), 1u);
  EXPECT_EQ(fs::path(prof->plugin_dirs[0]), fs::absolute(dir_ / "sub" / "my_plugins").lexically_normal());
  ASSERT_EQ(prof->stations.size(), 1u);
  EXPECT_EQ(fs::path(prof->stations[0].scene), (dir_ / "scenes" / "a.json").lexically_normal());
  EXPECT_EQ(prof->scene, prof->stations[0].scene);  // no "scene": the first station's opens
}

TEST_F(WorkshopProfiles, hostile_stations_and_panels_are_refused_with_the_file_and_line) {
  struct Case {
    const char* text;
    const char* line;
    const char* says;
  };
  const Case cases[] = {
      {"{\"shadowbench_profile\": 1,\n \"stations\": {}}", ":2:", "must be an array"},
      {"{\"shadowbench_profile\": 1,\n \"stations\": [\n 7]}", ":3:", "a station must be a JSON object"},
      {"{\"shadowbench_profile\": 1,\n \"stations\": [\n {\"text\": \"x\", \"scene\": \"scenes/a.json\"}]}", ":3:", "missing \"title\""},
      {"{\"shadowbench_profile\": 1,\n \"stations\": [{\"title\": \"t\",\n \"scene\": \"nowhere.json\"}]}", ":3:", "does not exist"},
      {"{\"shadowbench_profile\": 1,\n \"stations\": [{\"title\": \"t\",\n \"scene\": 5}]}", ":3:", "must be a string"},
      {"{\"shadowbench_profile\": 1,\n \"stations\": [{\"title\": \"t\", \"scene\": \"scenes/a.json\",\n \"mode\": 5}]}", ":3:",
       "plugin choice"},
      {"{\"shadowbench_profile\": 1,\n \"hide_panels\": [\"view\",\n \"the kitchen\"]}", ":3:", "a hidden panel is one of"},
      {"{\"shadowbench_profile\": 1,\n \"leader_notes\": [1]}", ":2:", "must be a string"},
  };
  for (const Case& c : cases) {
    const std::string p = write("bad.json", c.text);
    std::string error;
    EXPECT_FALSE(read_profile(p, &error)) << c.text;
    EXPECT_NE(error.find(p + c.line), std::string::npos) << error;
    EXPECT_NE(error.find(c.says), std::string::npos) << error;
  }
}

TEST_F(WorkshopProfiles, the_chooser_lists_a_broken_profile_with_its_error_and_the_others_still) {
  write("a.json", R"({"shadowbench_profile": 1, "title": "Alpha", "stations": [{"title": "s", "scene": "scenes/a.json"}]})");
  write("b.json", "{\"shadowbench_profile\": 1,\n \"title\": }");
  write("default.json", R"({"shadowbench_profile": 1, "name": "plain"})");
  write("notes.txt", "not a profile");
  const auto entries = list_profiles(dir_.string());
  ASSERT_EQ(entries.size(), 3u);
  EXPECT_EQ(entries[0].title(), "plain");  // default first, then by file name
  EXPECT_EQ(entries[1].title(), "Alpha");
  EXPECT_FALSE(entries[2].profile);
  EXPECT_NE(entries[2].error.find("b.json:2:"), std::string::npos) << entries[2].error;
}

TEST_F(WorkshopProfiles, a_session_recording_reads_back_and_a_hostile_one_names_its_line) {
  const std::string good = write("s.jsonl",
                                 "{\"shadowbench_session\": 1, \"trace\": \"s.trace\", \"mode\": {\"id\": \"inspect\"}}\n"
                                 "{\"f\": 0, \"ticks\": 17}\n"
                                 "{\"f\": 3, \"ticks\": 50, \"commands\": [{\"cmd\": \"best_view\"}],"
                                 " \"view\": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}\n");
  std::string error;
  const auto s = read_session(good, &error);
  ASSERT_TRUE(s) << error;
  EXPECT_EQ(fs::path(s->trace), dir_ / "s.trace");
  ASSERT_EQ(s->frames.size(), 2u);
  EXPECT_EQ(s->frames[1].frame, 3u);
  EXPECT_EQ(*s->frames[1].ticks, 50u);
  EXPECT_EQ(s->frames[1].commands.size(), 1u);
  ASSERT_TRUE(s->frames[1].rotation);
  const char* bad[][2] = {
      {"{\"shadowbench_session\": 2}\n", ":1:"},
      {"{\"shadowbench_session\": 1}\n{\"f\": 2}\n{\"f\": 1}\n", ":3:"},
      {"{\"shadowbench_session\": 1}\n{\"f\": 0, \"view\": [1, 2]}\n", ":2:"},
      {"{\"shadowbench_session\": 1}\n{\"f\": -1}\n", ":2:"},
      {"{\"shadowbench_session\": 1}\n\n{\"f\": 0,\n", ":3:"},
      {"{\"shadowbench_session\": 1, \"scene\": {\"shadowbench_scene\": 1, \"items\": 4}}\n", ":1:"},
      // A rate of 1e300 Hz asked for 1.7e298 ticks a frame (and llround of that is not a number).
      {"{\"shadowbench_session\": 1, \"servo_rate_hz\": 1e300}\n", ":1: \"servo_rate_hz\": the servo rate must be from 1 to 100000 Hz"},
      // A view that is not a rotation, a camera that shows nothing: refused, not replayed.
      {"{\"shadowbench_session\": 1}\n{\"f\": 0, \"view\": [2,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}\n", ":2: \"view\": not a rotation"},
      {"{\"shadowbench_session\": 1}\n{\"f\": 0, \"camera\": [0,0,0, 0,0, 0, 0.7]}\n", ":2: \"camera\": the distance"},
      {"{\"shadowbench_session\": 1}\n{\"f\": 0, \"camera\": [0,0,0, 0,0, 4, 0]}\n", ":2: \"camera\": the field of view"},
  };
  for (const auto& b : bad) {
    const std::string p = write("bad.jsonl", b[0]);
    EXPECT_FALSE(read_session(p, &error)) << b[0];
    EXPECT_NE(error.find(p + b[1]), std::string::npos) << error;
  }
}

TEST_F(WorkshopProfiles, a_session_line_nested_a_hundred_thousand_deep_is_refused_not_a_stack_overflow) {
  // The parser takes it; copying the frame's commands (a recursion a level) overflowed the stack.
  std::string text = "{\"shadowbench_session\": 1}\n{\"f\": 0, \"commands\": ";
  text += std::string(100000, '[') + std::string(100000, ']') + "}\n";
  const std::string p = write("deep.jsonl", text);
  std::string error;
  EXPECT_FALSE(read_session(p, &error));
  EXPECT_EQ(error, p + ":2: arrays and objects nested more than 64 deep");
}

TEST(workshop_link, broker_addresses_parse_and_bad_ones_are_refused) {
  std::string host, error;
  int port = 0;
  ASSERT_TRUE(parse_broker_address("127.0.0.1", &host, &port, &error));
  EXPECT_EQ(host, "127.0.0.1");
  EXPECT_EQ(port, 1883);
  ASSERT_TRUE(parse_broker_address("broker.local:18830", &host, &port, &error));
  EXPECT_EQ(host, "broker.local");
  EXPECT_EQ(port, 18830);
  ASSERT_TRUE(parse_broker_address("[::1]:1884", &host, &port, &error));
  EXPECT_EQ(host, "::1");
  EXPECT_EQ(port, 1884);
  for (const char* bad : {"", ":1883", "h:0", "h:65536", "h:12x", "[::1", "h:"}) {
    EXPECT_FALSE(parse_broker_address(bad, &host, &port, &error)) << bad;
    EXPECT_FALSE(error.empty());
  }
}

}  // namespace
