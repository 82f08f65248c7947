// Scenes and profiles as users and fuzzers write them: every bad file costs a message
// naming the file, the line and the reason, never a crash, a hang or all the memory.
#include <gtest/gtest.h>

#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <loader/instances.h>
#include <loader/plugin_registry.h>

#include "scene_model.h"
#include "workshop_files.h"

namespace sb::app {
namespace {
namespace fs = std::filesystem;

class WorkshopFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("sb_app_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) const {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  std::vector<std::string> temps() const {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(dir_))
      if (e.path().filename().string().find(".tmp") != std::string::npos) out.push_back(e.path().filename().string());
    return out;
  }
  fs::path dir_;
};

const std::string DIGITS_310(310, '7');

// nlohmann throws out_of_range (not parse_error) for these; it escaped and aborted the program.
TEST_F(WorkshopFiles, numbers_beyond_a_double_name_the_file_and_line) {
  struct Case {
    std::string number;
    std::string shown;
  } cases[] = {{"1e400", "1e400"}, {"-1e309", "-1e309"}, {DIGITS_310, DIGITS_310.substr(0, 20) + "... (310 characters)"}};
  for (const Case& c : cases) {
    std::string error;
    const std::string scene = "{\n  \"shadowbench_scene\": 1,\n  \"view\": {\"eye_distance\": " + c.number + "}\n}\n";
    EXPECT_FALSE(parse_scene_text(scene, "s.json", &error));
    EXPECT_EQ(error, "s.json:3: the number " + c.shown + " is beyond the range of a double");
    const std::string profile = "{\"shadowbench_profile\": 1,\n\"device\": {\"id\": \"simulated\",\n \"params\": {\"size_m\": " +
                                c.number + "}}}";
    EXPECT_FALSE(parse_profile_text(profile, "p.json", &error));
    EXPECT_EQ(error, "p.json:3: the number " + c.shown + " is beyond the range of a double");
  }
  // Inside a string it is only text.
  std::string error;
  EXPECT_TRUE(parse_scene_text("{\"shadowbench_scene\": 1, \"items\": [{\"object\": \"x\", \"params\": {\"a\": \"1e400\"}}]}",
                               "s.json", &error)) << error;
}

TEST_F(WorkshopFiles, deep_nesting_is_refused_with_its_line) {
  std::string error;
  const std::string text = "{\"shadowbench_scene\": 1,\n\"x\": " + std::string(100, '[') + std::string(100, ']') + "}";
  EXPECT_FALSE(parse_scene_text(text, "s.json", &error));
  EXPECT_EQ(error, "s.json:2: arrays and objects nested more than 64 deep");
}

// A bad planes string was refused only when the scene was installed, without its line.
TEST_F(WorkshopFiles, a_view_planes_string_that_does_not_read_is_refused_with_its_line) {
  std::string error;
  const auto read = [&](const std::string& view) {
    return parse_scene_text("{\"shadowbench_scene\": 1,\n\"view\": {\n" + view + "}}", "s.json", &error);
  };
  EXPECT_TRUE(read("\"planes\": \"xw=0.7, yz=0.3\"")) << error;
  EXPECT_FALSE(read("\"planes\": \"xw=0.7,,yz=0.3\""));
  EXPECT_EQ(error.rfind("s.json:3: view \"xw=0.7,,yz=0.3\": token 2 is empty", 0), 0u) << error;
  EXPECT_FALSE(read("\"planes\": \"xw=1e400\""));
  EXPECT_EQ(error.rfind("s.json:3: view \"xw=1e400\": token 1 \"xw=1e400\" has no valid angle", 0), 0u) << error;
}

// A directory read as empty text ("not valid JSON ... unexpected end of input"); a FIFO
// blocked every reader forever; /dev/zero was read until memory ran out.
TEST_F(WorkshopFiles, only_regular_files_within_the_size_limit_are_read) {
  std::string error;
  EXPECT_FALSE(read_scene(dir_.string(), &error));
  EXPECT_EQ(error, dir_.string() + ": is a directory");
  const std::string fifo = (dir_ / "fifo.json").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_FALSE(read_scene(fifo, &error));
  EXPECT_EQ(error, fifo + ": is not a regular file (a FIFO)");
  EXPECT_FALSE(read_profile(fifo, &error));
  EXPECT_EQ(error, fifo + ": is not a regular file (a FIFO)");
  EXPECT_FALSE(read_profile("/dev/zero", &error));
  EXPECT_EQ(error, "/dev/zero: is not a regular file (a character device)");
  // Sparse files just over each limit: refused before anything is read.
  const std::string big = (dir_ / "big.json").string();
  { std::ofstream(big) << "{}"; }
  fs::resize_file(big, SCENE_MAX_BYTES + 1);
  EXPECT_FALSE(read_scene(big, &error));
  EXPECT_EQ(error, big + ": is 16,777,217 bytes, over the limit of 16,777,216 bytes for a scene");
  fs::resize_file(big, PROFILE_MAX_BYTES + 1);
  EXPECT_FALSE(read_profile(big, &error));
  EXPECT_EQ(error, big + ": is 1,048,577 bytes, over the limit of 1,048,576 bytes for a profile");
  EXPECT_FALSE(read_scene((dir_ / "none.json").string(), &error));
  EXPECT_EQ(error, (dir_ / "none.json").string() + ": cannot open: No such file or directory");
}

TEST_F(WorkshopFiles, item_count_is_limited) {
  std::string items;
  for (size_t i = 0; i <= SCENE_MAX_ITEMS; ++i) items += std::string(i ? "," : "") + "{\"object\": \"x\"}";
  std::string error;
  EXPECT_FALSE(parse_scene_text("{\"shadowbench_scene\": 1,\n\"items\": [" + items + "]}", "s.json", &error));
  EXPECT_EQ(error, "s.json:2: 257 items, over the limit of 256 (at /items)");
}

// An item's object is saved only when it names one: an empty name would save an item
// that does not read back (the fuzzer found it), so it is refused where it is written.
TEST_F(WorkshopFiles, an_item_with_an_empty_object_name_is_refused_and_every_read_scene_reads_back) {
  std::string error;
  EXPECT_FALSE(parse_scene_text("{\"shadowbench_scene\": 1,\n \"items\": [{\"object\": \"\"}]}", "s.json", &error));
  EXPECT_EQ(error, "s.json:2: \"object\" must name an object plugin (it is empty) (at /items/0/object)");
  const auto s = parse_scene_text("{\"shadowbench_scene\": 1, \"items\": [{\"object\": \"torus\"}]}", "s.json", &error);
  ASSERT_TRUE(s) << error;
  EXPECT_TRUE(parse_scene_text(scene_to_json(*s), "saved.json", &error)) << error;
}

TEST_F(WorkshopFiles, items_choices_and_parameters_know_their_file_and_line) {
  std::string error;
  const auto s = parse_scene_text(
      "{\n"
      "  \"shadowbench_scene\": 1,\n"
      "  \"items\": [\n"
      "    {\"object\": \"flat_torus\"},\n"
      "    {\"object\": \"flat_torus\",\n"
      "     \"params\": {\"resolution_u\": 3.5,\n"
      "                \"a/b\\u00e9\": true}}\n"
      "  ]\n"
      "}\n",
      "s.json", &error);
  ASSERT_TRUE(s) << error;
  ASSERT_EQ(s->items.size(), 2u);
  EXPECT_EQ(s->items[0].source, "s.json:4");
  EXPECT_EQ(s->items[1].source, "s.json:5");
  const SceneItemSpec& it = s->items[1];
  ASSERT_EQ(it.param_sources.size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    if (it.params[k].first == "resolution_u") EXPECT_EQ(it.param_sources[k], "s.json:6");
    else EXPECT_EQ(it.param_sources[k], "s.json:7");  // a key with '/' and an escape
  }
  const auto p = parse_profile_text(
      "{\"shadowbench_profile\": 1,\n"
      "\"device\": {\"id\": \"simulated\",\n"
      "  \"params\": {\"figure\": \"circle\"}},\n"
      "\"sonifiers\": [\"depth_tone\",\n"
      "  {\"id\": \"crossing_words\"}]}\n",
      "p.json", &error);
  ASSERT_TRUE(p) << error;
  EXPECT_EQ(p->device->source, "p.json:2");
  EXPECT_EQ(p->device->param_sources.at(0), "p.json:3");
  EXPECT_EQ(p->sonifiers.at(0).source, "p.json:4");
  EXPECT_EQ(p->sonifiers.at(1).source, "p.json:5");
}

// The message for a refused item used to name the object and the reason, but not where.
TEST_F(WorkshopFiles, a_refused_item_or_parameter_is_named_with_the_file_and_line) {
  loader::PluginRegistry registry;
  loader::HostLog log;
  log.set_echo(false);
  loader::ServiceTable services;
  loader::PluginHost host{registry, log, services, "/nonexistent-assets"};
  registry.scan({SB_TEST_PLUGIN_DIR});
  core::ShadowFrameExchange frames;
  SceneModel model(frames);
  std::string error;
  const auto s = parse_scene_text(
      "{\"shadowbench_scene\": 1, \"items\": [\n"
      "  {\"object\": \"flat_torus\", \"params\": {\n"
      "    \"resolution_v\": 8,\n"
      "    \"resolution_u\": 3.5}},\n"
      "  {\"object\": \"no_such_object\"}\n"
      "]}\n",
      "s.json", &error);
  ASSERT_TRUE(s) << error;
  EXPECT_FALSE(model.add_item(host, s->items[0], &error));
  EXPECT_EQ(error.rfind("s.json:4: object 'flat_torus' value 3.5 for 'resolution_u' is not a whole number", 0), 0u)
      << error;
  EXPECT_FALSE(model.add_item(host, s->items[1], &error));
  EXPECT_EQ(error.rfind("s.json:5: no loaded plugin with id 'no_such_object'", 0), 0u) << error;
}

TEST_F(WorkshopFiles, profile_plugin_dirs_are_relative_to_the_profile_and_must_exist) {
  fs::create_directories(dir_ / "mine");
  std::string error;
  const std::string good = write("good.json", "{\"shadowbench_profile\": 1, \"plugin_dirs\": [\"mine\", \"" +
                                                  (dir_ / "mine").string() + "\"]}");
  const auto p = read_profile(good, &error);
  ASSERT_TRUE(p) << error;
  ASSERT_EQ(p->plugin_dirs.size(), 2u);
  EXPECT_EQ(p->plugin_dirs[0], (dir_ / "mine").string());
  EXPECT_EQ(p->plugin_dirs[1], (dir_ / "mine").string());
  // Saved and read back: the same folders.
  const std::string saved = write("saved.json", profile_to_json(*p));
  ASSERT_TRUE(read_profile(saved, &error)) << error;
  EXPECT_EQ(read_profile(saved, &error)->plugin_dirs, p->plugin_dirs);
  const std::string bad = write("bad.json", "{\"shadowbench_profile\": 1,\n\"plugin_dirs\": [\"mine\",\n \"nope\"]}");
  EXPECT_FALSE(read_profile(bad, &error));
  EXPECT_EQ(error, bad + ":3: plugin folder " + (dir_ / "nope").string() + " does not exist (at /plugin_dirs/1)");
}

TEST_F(WorkshopFiles, json_lines_of_finds_many_pointers_in_one_pass) {
  const std::string text = "{\n\"a\": [1,\n 2,\n {\"b~c\": null}],\n\"d\": \"x\"\n}";
  const std::vector<int> lines = json_lines_of(text, {"/a/1", "/a/2/b~0c", "/d", "/nope", "", "/a"});
  EXPECT_EQ(lines, (std::vector<int>{3, 4, 5, 0, 1, 2}));
}

// A save killed between creating its temporary file and the rename left `.NAME.tmpXXXXXX`
// behind for good.
TEST_F(WorkshopFiles, a_save_removes_what_killed_saves_left_and_leaves_nothing_itself) {
  const std::string target = (dir_ / "s.json").string();
  const std::string stale = write(".s.json.tmpAb12Cd", "half");
  const std::string stale_old_style = write(".s.json.tmp.4242", "half");
  const std::string held = write(".s.json.tmpHeld00", "being written");
  const std::string other = write(".t.json.tmpZz99Zz", "another file's");
  const std::string fresh = write(".s.json.tmpNew000", "just started");
  // Everything but `fresh` is from before this process started.
  const timespec old_times[2] = {{1000000000, 0}, {1000000000, 0}};
  for (const std::string& p : {stale, stale_old_style, held, other})
    ASSERT_EQ(::utimensat(AT_FDCWD, p.c_str(), old_times, 0), 0);
  // A live writer (here: this test) holds its temporary file locked.
  const int held_fd = ::open(held.c_str(), O_RDONLY);
  ASSERT_GE(held_fd, 0);
  ASSERT_EQ(::flock(held_fd, LOCK_EX), 0);
  std::string error;
  ASSERT_TRUE(save_atomically(target, "{}\n", &error)) << error;
  ::close(held_fd);
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_FALSE(fs::exists(stale_old_style));
  EXPECT_TRUE(fs::exists(held));
  EXPECT_TRUE(fs::exists(other));
  EXPECT_TRUE(fs::exists(fresh));
  fs::remove(held);
  fs::remove(other);
  fs::remove(fresh);
  ASSERT_TRUE(save_atomically(target, "{\"x\": 1}\n", &error)) << error;
  EXPECT_TRUE(temps().empty()) << temps().front();
  EXPECT_EQ(fs::status(target).permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read | fs::perms::others_read);
}

}  // namespace
}  // namespace sb::app
