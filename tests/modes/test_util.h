// Shared helpers for the mode tests: a plugin harness with the shadow query service, and
// geometry built through the ABI.
#pragma once

#include <map>
#include <memory>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include <core/shadow_frame.h>
#include <core/so4.h>
#include <loader/instances.h>
#include <loader/plugin_registry.h>

#include "shadow_query_service.h"

namespace sb::modes_test {

struct Harness {
  loader::PluginRegistry registry;
  loader::HostLog log;
  loader::ServiceTable services;
  app::ShadowQueryService query;
  loader::PluginHost host{registry, log, services, "/nonexistent-assets"};
  Harness() {
    log.set_echo(false);
    registry.scan({SB_TEST_PLUGIN_DIR});
    services.set(SB_SERVICE_SHADOW_QUERY, static_cast<sb::IShadowQuery*>(&query));
    services.set(SB_SERVICE_SHADOW_QUERY_V2, static_cast<sb::IShadowQuery2*>(&query));
  }
};

inline Harness& harness() {
  static Harness h;
  return h;
}

inline core::Geometry build(const std::string& id, const std::map<std::string, std::string>& params) {
  std::string error;
  auto obj = harness().host.create_object(id, &error);
  EXPECT_TRUE(obj) << error;
  core::Geometry g;
  if (!obj) return g;
  for (const auto& [k, v] : params) EXPECT_TRUE(loader::set_param_text(obj->get()->parameters(), k, v, &error)) << error;
  EXPECT_TRUE(loader::build_geometry(*obj, &g, &error)) << error;
  return g;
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

}  // namespace sb::modes_test
