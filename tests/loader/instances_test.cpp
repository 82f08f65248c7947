// What an object plugin emits is checked before the host keeps it: each way of being
// wrong (tests/fixtures/objects/test_bad_geometry) fails the build with the plugin's file
// and the first problem, and nothing of it reaches the scene.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include <loader/instances.h>
#include <loader/plugin_registry.h>

namespace sb::loader {
namespace {

struct Harness {
  PluginRegistry registry;
  HostLog log;
  ServiceTable services;
  PluginHost host{registry, log, services, "/nonexistent-assets"};
  Harness() {
    log.set_echo(false);
    registry.load_file(SB_TEST_BAD_GEOMETRY_SO);
  }
  // The build's error for one defect ("" when it built).
  std::string build(const char* defect, core::Geometry* g) {
    std::string error;
    auto obj = host.create_object("test_bad_geometry", &error);
    if (!obj) return "create failed: " + error;
    if (!set_param_text(obj->get()->parameters(), "defect", defect, &error)) return "param: " + error;
    if (build_geometry(*obj, g, &error)) return "";
    return error.empty() ? "failed without a reason" : error;
  }
};

TEST(instances, the_good_geometry_builds) {
  Harness h;
  core::Geometry g;
  EXPECT_EQ(h.build("none", &g), "");
  ASSERT_EQ(g.surfaces.size(), 1u);
  EXPECT_EQ(g.surfaces[0].positions.size(), 16u);
  EXPECT_EQ(g.curves.size(), 1u);
}

TEST(instances, every_kind_of_bad_geometry_fails_the_build_naming_the_file_and_the_problem) {
  struct Case {
    const char* defect;
    const char* reason;
  };
  const Case cases[] = {
      {"nan_vertex", "add_surface: vertex 5 is not finite"},
      {"inf_tangent", "add_surface: tangent of vertex 6 is not finite"},
      {"nan_uv", "add_surface: uv of vertex 7 is not finite"},
      {"index_past", "add_surface: triangle 1 names a vertex past 16"},
      {"repeated_index", "add_surface: triangle 1 repeats a vertex"},
      {"huge_count", "add_surface: 1000000000 vertices, more than"},
      {"grid_lie", "add_surface: a 5 x 4 grid is not its 16 vertices"},
      {"bad_arc_length", "add_curve: arc_length at point 2 is not a cumulative length"},
      {"huge_curve", "add_curve: 1000000000 points, more than"},
      {"short_struct", "add_surface: null or short SbSurface"},
      {"null_surface", "add_surface: null or short SbSurface"},
      {"nothing", "build produced no geometry"},
  };
  for (const Case& c : cases) {
    Harness h;
    core::Geometry g;
    const std::string error = h.build(c.defect, &g);
    EXPECT_NE(error.find(c.reason), std::string::npos) << c.defect << ": " << error;
    EXPECT_NE(error.find("test_bad_geometry"), std::string::npos) << c.defect << ": " << error;
    EXPECT_TRUE(g.surfaces.empty() && g.curves.empty()) << c.defect;
    // A bad part is the plugin's error, not an exception: the plugin stays usable.
    EXPECT_NE(h.registry.find("test_bad_geometry"), nullptr) << c.defect;
  }
}

// A parameter table that starts lying after `lie` is set: the host's reads stay bounded
// (at most MAX_PLUGIN_PARAMETERS entries, strings of at most MAX_PARAM_STRING_BYTES, always
// terminated) and give what the honest part of the table holds.
TEST(instances, a_parameter_table_that_lies_is_read_within_bounds) {
  for (const char* lie : {"huge_count", "huge_string", "unterminated_string"}) {
    PluginRegistry registry;
    HostLog log;
    log.set_echo(false);
    ServiceTable services;
    PluginHost host{registry, log, services, "/nonexistent-assets"};
    registry.load_file(SB_TEST_BAD_PARAMS_SO);
    std::string error;
    auto obj = host.create_object("test_bad_params", &error);
    ASSERT_TRUE(obj) << error;
    IParameters* p = obj->get()->parameters();
    ASSERT_TRUE(set_param_text(p, "lie", lie, &error)) << error;
    EXPECT_LE(param_count(p), MAX_PLUGIN_PARAMETERS) << lie;
    const std::vector<ParamValue> values = read_params(p);
    ASSERT_EQ(values.size(), 2u) << lie;  // the indices past the real table are refused by it
    EXPECT_EQ(values[0].id, "lie");
    EXPECT_EQ(values[1].id, "label");
    EXPECT_LE(values[1].text.size(), MAX_PARAM_STRING_BYTES) << lie;
    // Setting by id still works with the count lying.
    EXPECT_TRUE(set_param_text(p, "label", "x", &error)) << lie << ": " << error;
  }
}

// The checks refuse only what is wrong: every shipped object's default geometry passes.
TEST(instances, every_shipped_object_passes_the_checks_at_its_defaults) {
  PluginRegistry registry;
  HostLog log;
  log.set_echo(false);
  ServiceTable services;
  PluginHost host{registry, log, services, SB_TEST_ASSETS};
  registry.scan({SB_TEST_PLUGIN_DIR});
  const std::vector<std::string> ids = registry.ids_of_kind(SB_KIND_OBJECT);
  ASSERT_GE(ids.size(), 14u);
  for (const std::string& id : ids) {
    // The file reader's geometry is the file's: each meshview file in the test data.
    std::vector<std::string> files{""};
    if (id == "oogl_file") files = {"4torus.4mesh", "Klein1.4mesh", "Spin.4mesh"};
    for (const std::string& file : files) {
      std::string error;
      auto obj = host.create_object(id, &error);
      ASSERT_TRUE(obj) << error;
      if (!file.empty()) {
        ASSERT_TRUE(set_param_text(obj->get()->parameters(), "path", SB_TEST_MESHVIEW "/" + file, &error)) << error;
      }
      core::Geometry g;
      EXPECT_TRUE(build_geometry(*obj, &g, &error)) << id << " " << file << ": " << error;
    }
  }
}

}  // namespace
}  // namespace sb::loader
