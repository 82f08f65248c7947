// Geometry built by the shipped object plugins through the ABI, for tests that need real
// meshes and curves (a spun knot, a flat torus, a catalogue knot): the plugins of
// SB_TEST_PLUGIN_DIR, loaded once per test program.
#pragma once

#include <array>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <core/shadow_frame.h>
#include <core/so4.h>
#include <loader/instances.h>
#include <loader/plugin_registry.h>

namespace sb::test {

struct PluginHarness {
  loader::PluginRegistry registry;
  loader::HostLog log;
  loader::ServiceTable services;  // empty unless a test program registers its own
  loader::PluginHost host{registry, log, services, "/nonexistent-assets"};
  PluginHarness() {
    log.set_echo(false);
    registry.scan({SB_TEST_PLUGIN_DIR});
  }
};

inline PluginHarness& plugins() {
  static PluginHarness h;
  return h;
}

inline core::Geometry build(const std::string& id, const std::map<std::string, std::string>& params) {
  std::string error;
  auto obj = plugins().host.create_object(id, &error);
  EXPECT_TRUE(obj) << error;
  core::Geometry g;
  if (!obj) return g;
  for (const auto& [k, v] : params) EXPECT_TRUE(loader::set_param_text(obj->get()->parameters(), k, v, &error)) << error;
  EXPECT_TRUE(loader::build_geometry(*obj, &g, &error)) << error;
  return g;
}

inline std::shared_ptr<const core::Surface> spun_trefoil(int res_u = 20, int res_v = 70) {
  core::Geometry g = build("spun_knot", {{"resolution_u", std::to_string(res_u)}, {"resolution_v", std::to_string(res_v)}});
  EXPECT_EQ(g.surfaces.size(), 1u);
  return std::make_shared<const core::Surface>(std::move(g.surfaces.at(0)));
}

inline std::unique_ptr<core::ShadowFrame> frame_of(const std::shared_ptr<const core::Surface>& s,
                                                   const core::View4& view, uint64_t gen = 1) {
  std::vector<core::ShadowItemData> items(1);
  items[0].surface = s;
  return std::make_unique<core::ShadowFrame>(gen, view, std::move(items));
}

inline glm::dmat4 random_rotation(std::mt19937& rng) {
  std::uniform_real_distribution<double> a(-3.14159, 3.14159);
  std::array<double, 6> ang;
  for (double& x : ang) x = a(rng);
  return core::so4_from_angles(ang);
}

}  // namespace sb::test
