// --watch: a plugin file that changes on disk is reloaded without ending the session. The
// new library is opened afresh (PluginRegistry::reload) and every instance of the plugin
// is recreated from it with the old instance's parameter values, through the same paths as
// a user's choice: a mode or device through the session's hand-over (the old one leaves
// the servo loop at zero force and is parked until it let go), an object by rebuilding
// its scene item, a sonifier by removing and adding it.
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <loader/instances.h>
#include <loader/plugin_watch.h>

#include "scene_model.h"
#include "session.h"

namespace sb::app {

class PluginReloader {
 public:
  using MessageFn = std::function<void(int level, const std::string& text)>;
  PluginReloader(loader::PluginRegistry& registry, loader::PluginHost& host, Session& session, SceneModel& scene,
                 MessageFn message, double settle_s = 0.3)
      : registry_(registry), host_(host), session_(session), scene_(scene), message_(std::move(message)),
        watcher_(settle_s), poll_interval_s_(settle_s / 2) {}

  // [main] Watches the file of every loaded plugin.
  void watch_loaded();
  // [main] Reloads the files that changed and settled; returns how many were reloaded.
  size_t step();
  // [main] Reloads one plugin file (its original path) and recreates its instances.
  bool reload(const std::string& source);

 private:
  loader::PluginRegistry& registry_;
  loader::PluginHost& host_;
  Session& session_;
  SceneModel& scene_;
  MessageFn message_;
  loader::PluginWatcher watcher_;
  double poll_interval_s_;
  loader::PluginWatcher::Clock::time_point last_poll_{};
};

// The settable values of old that the new plugin version (fresh) still declares, as
// "key=value" text the command line takes; the rest are named in *dropped.
std::vector<std::pair<std::string, std::string>> carried_params(sb::IParameters* old, sb::IParameters* fresh,
                                                                std::vector<std::string>* dropped);

}  // namespace sb::app
