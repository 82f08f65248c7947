// Plugin instances as the host holds them: created through the descriptor, destroyed
// through the interface, disabled (never called again) when a method throws.
#pragma once

#include <algorithm>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <shadowbench/shadowbench.h>

#include <core/geometry.h>

#include "host_context.h"
#include "plugin_registry.h"

namespace sb::loader {

template <class Interface>
class PluginInstance {
 public:
  PluginInstance(const PluginRecord& rec, std::unique_ptr<HostContext> ctx, Interface* iface, PluginRegistry& reg)
      : id_(rec.id), path_(rec.path), abi_minor_(rec.abi_minor), ctx_(std::move(ctx)), iface_(iface), registry_(reg) {}
  ~PluginInstance() {
    if (iface_) iface_->destroy();
    ctx_->release_audio();
  }
  PluginInstance(const PluginInstance&) = delete;
  PluginInstance& operator=(const PluginInstance&) = delete;

  const std::string& id() const { return id_; }
  const std::string& path() const { return path_; }
  // The ABI minor the plugin was built against: arrays of grown structs are handed to it
  // at that minor's element size (ShadowFrame::abi_for_minor).
  uint16_t abi_minor() const { return abi_minor_; }
  // The interface, or null once disabled: callers skip a disabled instance.
  Interface* get() const { return disabled_ ? nullptr : iface_; }
  // The interface even when disabled, for the lifetime calls that must still come
  // (deactivate before destroy); nothing else.
  Interface* raw() const { return iface_; }
  bool disabled() const { return disabled_; }
  const std::string& disabled_reason() const { return reason_; }
  HostContext& context() { return *ctx_; }

  // [main] Records the outcome of a call: SB_ERR_EXCEPTION disables the instance and
  // marks its plugin disabled in the registry, with the file and the reason.
  bool check(const char* method, int32_t status) {
    if (status == SB_OK) return true;
    if (status == SB_ERR_EXCEPTION) {
      disable(std::string(method) + " threw" + (ctx_->last_error().empty() ? "" : ": " + ctx_->last_error()));
    } else if (std::find(warned_.begin(), warned_.end(), method) == warned_.end()) {
      // Other errors are the plugin's business, but say so once per method.
      warned_.push_back(method);
      const std::string line = std::string(method) + " returned status " + std::to_string(status);
      ctx_->log(SB_LOG_WARN, line.c_str());
    }
    return false;
  }
  void disable(const std::string& why) {
    if (disabled_) return;
    disabled_ = true;
    reason_ = path_ + ": " + why + "; plugin disabled";
    ctx_->log(SB_LOG_ERROR, reason_.c_str());
    registry_.disable_library(path_, reason_);
  }

 private:
  std::string id_, path_;
  uint16_t abi_minor_ = SB_ABI_MINOR;
  std::unique_ptr<HostContext> ctx_;
  Interface* iface_;
  PluginRegistry& registry_;
  bool disabled_ = false;
  std::string reason_;
  std::vector<std::string> warned_;  // methods already reported for an error status
};

using ObjectInstance = PluginInstance<sb::IObject>;
using ModeInstance = PluginInstance<sb::IMode>;
using DeviceInstance = PluginInstance<sb::IDevice>;
using SonifierInstance = PluginInstance<sb::ISonifier>;

// Creates instances of loaded plugins.
class PluginHost {
 public:
  PluginHost(PluginRegistry& registry, HostLog& log, ServiceTable& services, std::string assets_dir)
      : registry_(registry), log_(log), services_(services), assets_(std::move(assets_dir)) {}

  // [main] A new instance of plugin id, which must be loaded and of this kind; null and
  // *error set to a sentence otherwise (unknown id, wrong kind, create failed).
  std::unique_ptr<ObjectInstance> create_object(std::string_view id, std::string* error);
  std::unique_ptr<ModeInstance> create_mode(std::string_view id, std::string* error);
  std::unique_ptr<DeviceInstance> create_device(std::string_view id, std::string* error);
  std::unique_ptr<SonifierInstance> create_sonifier(std::string_view id, std::string* error);

  PluginRegistry& registry() { return registry_; }
  HostLog& log() { return log_; }
  ServiceTable& services() { return services_; }

 private:
  void* create_raw(std::string_view id, uint32_t kind, std::unique_ptr<HostContext>* ctx,
                   const PluginRecord** rec, std::string* error);
  template <class I>
  std::unique_ptr<PluginInstance<I>> create(std::string_view id, uint32_t kind, std::string* error);

  PluginRegistry& registry_;
  HostLog& log_;
  ServiceTable& services_;
  std::string assets_;
};

// The most one part a plugin hands in may hold: past these the claimed count is taken as
// a lie (the host would read that many values from the plugin's arrays) and the part is
// refused before anything is read. Every shipped object stays well below (docs/ABI.md,
// "Parameter ranges").
constexpr uint32_t MAX_SURFACE_VERTICES = 1u << 22;
constexpr uint32_t MAX_SURFACE_TRIANGLES = 1u << 23;
constexpr uint32_t MAX_CURVE_POINTS = 1000000;

// [main] Builds an object's geometry; validates what the plugin emitted (dimension,
// counts, finite coordinates, tangents, uv and arc lengths, indices in range, no
// triangle that repeats a vertex, a grid that matches the vertex count). False and
// *error on failure.
bool build_geometry(ObjectInstance& object, core::Geometry* out, std::string* error);
// [any but haptic] Copies and checks one part a plugin hands in, as build's sink does (the
// same reasons, e.g. "add_surface: vertex 7 is not finite"). False with *error.
bool copy_surface(const SbSurface* in, core::Surface* out, std::string* error);
bool copy_curve(const SbCurve* in, core::Curve* out, std::string* error);

// Parameter access by stable id, for the CLI, scenes and profiles.
struct ParamValue {
  std::string id;
  uint32_t type = SB_PARAM_DOUBLE;
  double number = 0;
  std::string text;  // STRING parameters
};
// How many parameters the host reads from a plugin: count(), but never more than
// MAX_PLUGIN_PARAMETERS (a count that lies would make every loop over them endless), and
// never more than a STRING value's MAX_PARAM_STRING_BYTES (a size that lies would be one
// huge allocation).
constexpr uint32_t MAX_PLUGIN_PARAMETERS = 1024;
constexpr uint32_t MAX_PARAM_STRING_BYTES = 1u << 20;
// [main] params->count() within MAX_PLUGIN_PARAMETERS; 0 for null.
uint32_t param_count(sb::IParameters* params);
// [main] params->info(i, out) into a struct with slack after it: the call's status, or
// SB_ERR_SIZE (and *out zeroed) when the plugin wrote past the SbParamInfo.
int32_t read_param_info(sb::IParameters* params, uint32_t i, SbParamInfo* out);
// [main] All current values, in declaration order (empty for null params).
std::vector<ParamValue> read_params(sb::IParameters* params);
// [main] Sets key from text ("12", "true", "0.5", a choice label, a path). False and a
// sentence naming the key and the reason on failure.
bool set_param_text(sb::IParameters* params, std::string_view key, std::string_view text, std::string* error);
// Formats a value as set_param_text reads it back.
std::string format_param(const ParamValue& v, sb::IParameters* params);

}  // namespace sb::loader
