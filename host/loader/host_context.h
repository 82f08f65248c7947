// The sb::IHost each plugin instance is given: its log prefix and the host services.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include <shadowbench/host.h>

#include "audio_view.h"
#include "host_log.h"

namespace sb::loader {

// Services the application offers, by id (SB_SERVICE_*); shared by every instance.
class ServiceTable {
 public:
  void set(const std::string& id, void* service) { services_[id] = service; }
  void* get(const char* id) const {
    auto it = services_.find(id ? id : "");
    return it == services_.end() ? nullptr : it->second;
  }

 private:
  std::map<std::string, void*> services_;
};

class HostContext final : public sb::IHost {
 public:
  HostContext(std::string plugin_id, HostLog& log, const ServiceTable& services, std::string assets_dir)
      : id_(std::move(plugin_id)), log_(log), services_(services), assets_(std::move(assets_dir)) {}
  HostContext(const HostContext&) = delete;
  HostContext& operator=(const HostContext&) = delete;

  void log(int32_t level, const char* message) noexcept override;
  const char* assets_dir() noexcept override { return assets_.c_str(); }
  // [main] The service by id; SB_SERVICE_AUDIO is this instance's own AudioView over the
  // shared service (its tones are its own). From the haptic thread: null, logged once.
  void* query_service(const char* id) noexcept override;

  // [main, after the instance is destroyed] Silences the tones it left, when the service
  // they came from is still the one the host offers.
  void release_audio() noexcept;

  const std::string& plugin_id() const { return id_; }
  // The last error-level line this plugin logged, for the disabled-plugin message.
  const std::string& last_error() const { return last_error_; }
  // [main] Forgets it, so that a call's failure is told with that call's own reason.
  void clear_last_error() { last_error_.clear(); }

 private:
  std::string id_;
  HostLog& log_;
  const ServiceTable& services_;
  std::string assets_;
  std::string last_error_;  // main thread only
  std::unique_ptr<AudioView> audio_view_;  // made at the first query for audio
  // Views of a service the table no longer offers: the plugin may still hold them.
  std::vector<std::unique_ptr<AudioView>> retired_views_;
};

}  // namespace sb::loader
