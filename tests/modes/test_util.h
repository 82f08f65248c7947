// Shared helpers for the mode tests: the plugin harness of plugin_geometry.h with the
// shadow query service registered, so modes created through it can query their frames.
#pragma once

#include "plugin_geometry.h"
#include "shadow_query_service.h"

namespace sb::modes_test {

using test::build;
using test::frame_of;
using test::random_rotation;

struct Harness {
  app::ShadowQueryService query;
  loader::ServiceTable& services = test::plugins().services;
  loader::PluginHost& host = test::plugins().host;
  Harness() {
    services.set(SB_SERVICE_SHADOW_QUERY, static_cast<sb::IShadowQuery*>(&query));
    services.set(SB_SERVICE_SHADOW_QUERY_V2, static_cast<sb::IShadowQuery2*>(&query));
  }
};

inline Harness& harness() {
  static Harness h;
  return h;
}

}  // namespace sb::modes_test
