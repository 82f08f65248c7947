// Every shipped object's parameter ranges fit in memory: built with each count parameter
// (resolution_*, points, links) at its maximum, an item stays within the budget documented
// in docs/ABI.md ("Parameter ranges"). Every object is built for real, not estimated,
// which takes minutes under the sanitizers: the test runs when SB_SLOW_TESTS is set
// (SB_SLOW_TESTS=1 ctest --preset debug -R object_limits) and is skipped otherwise.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string_view>

#include <loader/instances.h>
#include <loader/plugin_registry.h>

namespace sb::loader {
namespace {

constexpr size_t kMaxVertices = 1100000;   // per item, surfaces and curves together
constexpr size_t kMaxTriangles = 2200000;  // per item

TEST(object_limits, every_shipped_object_at_its_largest_parameters_fits_the_item_budget) {
  if (!std::getenv("SB_SLOW_TESTS")) GTEST_SKIP() << "minutes under the sanitizers: set SB_SLOW_TESTS=1 to run it";
  PluginRegistry registry;
  HostLog log;
  log.set_echo(false);
  ServiceTable services;
  PluginHost host{registry, log, services, SB_TEST_ASSETS};
  registry.scan({SB_TEST_PLUGIN_DIR});
  const std::vector<std::string> ids = registry.ids_of_kind(SB_KIND_OBJECT);
  ASSERT_GE(ids.size(), 14u);
  for (const std::string& id : ids) {
    if (id == "oogl_file") continue;  // its size is the file's: bounded by the reader's limits
    std::string error;
    auto obj = host.create_object(id, &error);
    ASSERT_TRUE(obj) << error;
    IParameters* p = obj->get()->parameters();
    std::string set;
    for (uint32_t i = 0; p && i < p->count(); ++i) {
      SbParamInfo info{};
      info.struct_size = sizeof info;
      ASSERT_EQ(p->info(i, &info), SB_OK);
      const std::string_view pid = info.id;
      // Counts scale the object; degrees and turns (p, q, twists, waves) only shape it,
      // except fermat's degree n, whose n^2 patches multiply the count.
      const bool count = pid.rfind("resolution", 0) == 0 || pid == "points" || pid == "links" || (id == "fermat" && pid == "n");
      if (info.type != SB_PARAM_INT || !count) continue;
      ASSERT_EQ(p->set(i, info.max_value), SB_OK) << id << " " << info.id;
      set += std::string(" ") + info.id + "=" + std::to_string(int64_t(info.max_value));
    }
    core::Geometry g;
    ASSERT_TRUE(build_geometry(*obj, &g, &error)) << id << set << ": " << error;
    size_t vertices = 0, triangles = 0;
    for (const auto& s : g.surfaces) vertices += s.positions.size(), triangles += s.triangles.size();
    for (const auto& c : g.curves) vertices += c.positions.size();
    EXPECT_LE(vertices, kMaxVertices) << id << set;
    EXPECT_LE(triangles, kMaxTriangles) << id << set;
    std::printf("%-14s%s: %zu vertices, %zu triangles\n", id.c_str(), set.c_str(), vertices, triangles);
  }
}

}  // namespace
}  // namespace sb::loader
