// ABI 1.1 keeps every 1.0 plugin binary working: plugins of each kind compiled against
// the frozen 1.0 headers (tests/abi/v1_0/include) load and behave as they did, and a
// plugin whose structs are longer than this host's loads with only the known part read.
#include <gtest/gtest.h>

#include <cstring>

#include <core/shadow_frame.h>
#include <core/thread_role.h>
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
    core::this_thread_role() = core::ThreadRole::Main;
    log.set_echo(false);
    registry.scan({SB_TEST_COMPAT_DIR});
  }
};

TEST(abi_compat, the_1_0_plugins_and_the_future_one_load) {
  Harness h;
  for (const char* id : {"v10_object", "v10_mode", "v10_sonifier", "v10_device"}) {
    const PluginRecord* r = h.registry.find(id);
    ASSERT_NE(r, nullptr) << id;
    EXPECT_EQ(r->abi_minor, 0) << id;
  }
  const PluginRecord* f = h.registry.find("future_object");
  ASSERT_NE(f, nullptr) << "a descriptor longer than the host's is refused";
  EXPECT_EQ(f->descriptor->struct_size, SB_PLUGIN_DESCRIPTOR_SIZE_1_0 + 16);
  for (const PluginRecord& r : h.registry.records()) EXPECT_TRUE(r.loaded) << r.path << ": " << r.reason;
}

TEST(abi_compat, a_1_0_object_builds_the_same_geometry) {
  Harness h;
  std::string error;
  auto obj = h.host.create_object("v10_object", &error);
  ASSERT_TRUE(obj) << error;
  core::Geometry g;
  ASSERT_TRUE(build_geometry(*obj, &g, &error)) << error;
  ASSERT_EQ(g.curves.size(), 1u);
  ASSERT_EQ(g.surfaces.size(), 1u);
  EXPECT_EQ(g.curves[0].name, "v10 curve");
  EXPECT_EQ(g.curves[0].positions.size(), 3u);
  EXPECT_TRUE(g.curves[0].closed);
  EXPECT_EQ(g.curves[0].positions[2], glm::dvec4(-1, -1, 0.5, 0));
  EXPECT_EQ(g.surfaces[0].positions[1], glm::dvec4(2, 0, 0, 1));
  EXPECT_EQ(g.surfaces[0].triangles.size(), 1u);
}

TEST(abi_compat, a_1_0_mode_reads_the_items_by_its_own_layout) {
  Harness h;
  std::string error;
  auto obj = h.host.create_object("v10_object", &error);
  ASSERT_TRUE(obj) << error;
  core::Geometry g;
  ASSERT_TRUE(build_geometry(*obj, &g, &error)) << error;
  std::vector<core::ShadowItemData> items;
  items.push_back({nullptr, std::make_shared<const core::Curve>(g.curves[0]), nullptr, nullptr, 11, 1, 1});
  items.push_back({std::make_shared<const core::Surface>(g.surfaces[0]), nullptr, nullptr, nullptr, 12, 2, 2});
  core::View4 view;
  const core::ShadowFrame frame(5, view, std::move(items));

  auto mode = h.host.create_mode("v10_mode", &error);
  ASSERT_TRUE(mode) << error;
  EXPECT_EQ(mode->abi_minor(), 0);
  ASSERT_EQ(mode->get()->activate(), SB_OK);
  SbTickInput in{};
  in.struct_size = sizeof in;
  in.probe.struct_size = sizeof in.probe;
  in.probe.position[0] = 2;
  in.view = &frame.abi_for_minor(mode->abi_minor());  // what the servo loop and frame loop hand it
  SbTickOutput out{};
  out.struct_size = sizeof out;
  ASSERT_EQ(mode->get()->tick(&in, &out), SB_OK);
  EXPECT_EQ(out.force_n[0], -1.0);
  ASSERT_EQ(out.event_count, 1u);
  EXPECT_EQ(out.events[0].b, 2);
  EXPECT_EQ(out.events[0].a, 3);  // the surface, the second item, found at the 1.0 stride
  EXPECT_EQ(out.events[0].value[0], 0.0);
  EXPECT_EQ(out.events[0].value[1], 5.0);
  EXPECT_EQ(out.event_item_id[0], 0u);  // a 1.0 mode leaves the 1.1 fields alone
  SbFrameInput fin{};
  fin.struct_size = sizeof fin;
  fin.view = in.view;
  EXPECT_EQ(mode->get()->frame(&fin), SB_OK);
  mode->get()->deactivate();
  // A 1.1 plugin gets the 1.1 items: the ids it names them by.
  const SbShadowView& v11 = frame.abi_for_minor(SB_ABI_MINOR);
  EXPECT_EQ(sb::shadow_item_id(v11, 1), 12u);
  EXPECT_EQ(sb::shadow_item(v11, 1)->vertex_count, 3u);
}

TEST(abi_compat, a_1_0_sonifier_and_device_work) {
  Harness h;
  std::string error;
  auto son = h.host.create_sonifier("v10_sonifier", &error);
  ASSERT_TRUE(son) << error;
  ASSERT_EQ(son->get()->activate(), SB_OK);
  SbEvent e{};
  e.struct_size = sizeof e;
  e.type = SB_EVENT_CONTACT;
  EXPECT_EQ(son->get()->on_event(&e), SB_OK);
  SbSonifyInput u{};
  u.struct_size = sizeof u;
  EXPECT_EQ(son->get()->update(&u), SB_OK);
  son->get()->deactivate();
  EXPECT_EQ(read_params(son->get()->parameters()).size(), 1u);

  auto dev = h.host.create_device("v10_device", &error);
  ASSERT_TRUE(dev) << error;
  SbDeviceCaps caps{};
  caps.struct_size = sizeof caps;
  ASSERT_EQ(dev->get()->capabilities(&caps), SB_OK);
  EXPECT_EQ(caps.max_force_n, 3.0);
  ASSERT_EQ(dev->get()->open(), SB_OK);
  SbDeviceState st{};
  st.struct_size = sizeof st;
  ASSERT_EQ(dev->get()->read_state(0.5, &st), SB_OK);
  EXPECT_EQ(st.position_m[0], 0.01);
  dev->get()->close();
}

TEST(abi_compat, a_longer_future_struct_is_read_only_as_far_as_the_host_knows) {
  Harness h;
  std::string error;
  auto obj = h.host.create_object("future_object", &error);
  ASSERT_TRUE(obj) << error;
  core::Geometry g;
  ASSERT_TRUE(build_geometry(*obj, &g, &error)) << error;
  ASSERT_EQ(g.curves.size(), 1u);
  EXPECT_EQ(g.curves[0].name, "future");
  EXPECT_EQ(g.curves[0].positions.size(), 2u);
  EXPECT_FALSE(g.curves[0].closed);
  EXPECT_EQ(g.curves[0].positions[1], glm::dvec4(1, 1, 1, 1));
}

}  // namespace
}  // namespace sb::loader
