// The host's plugin loading and an empty scene, as the app tests need them: the shipped
// plugins of this build, no assets, and a frame exchange without a background worker so
// that every frame is complete when it is published.
#pragma once

#include <core/shadow_frame.h>
#include <core/thread_role.h>
#include <loader/instances.h>
#include <scene_model.h>

namespace sb::app {

struct SceneHarness {
  loader::PluginRegistry registry;
  loader::HostLog log;
  loader::ServiceTable services;
  loader::PluginHost host{registry, log, services, "/nonexistent-assets"};
  core::ShadowFrameExchange frames{false};  // no background worker: everything inline
  SceneModel scene{frames};
  SceneHarness() {
    core::this_thread_role() = core::ThreadRole::Main;
    log.set_echo(false);
    registry.scan({SB_TEST_PLUGIN_DIR});
  }
};

}  // namespace sb::app
