// The host as a plugin sees it: logging, assets, and services found by string id.
#pragma once

#include "abi.h"

namespace sb {

// Service ids for IHost::query_service. Each is frozen once released.
#define SB_SERVICE_AUDIO "sb.audio.v1"      // sb::IAudio, for sonifiers
#define SB_SERVICE_OVERLAY "sb.overlay.v1"  // sb::IOverlay, for modes
#define SB_SERVICE_SCENE "sb.scene.v1"      // sb::IScene, for modes
#define SB_SERVICE_POINTER "sb.pointer.v1"  // sb::IPointer, for pointer-driven devices

class IHost {
 public:
  // [any] Writes one line to the host log, prefixed with the plugin's id. Never blocks:
  // from the haptic thread the line goes into a preallocated queue (truncated to 255
  // bytes, dropped and counted if the queue is full). message is copied before return.
  virtual void log(int32_t level, const char* message) noexcept = 0;

  // [any] The host's assets folder (shaders, sounds, scenes), absolute, no trailing
  // slash. Valid for the host's lifetime.
  virtual const char* assets_dir() noexcept = 0;

  // [main] A host service by id, or null when this host does not offer it. The pointer
  // stays valid until the calling instance is destroyed.
  virtual void* query_service(const char* id) noexcept = 0;

 protected:
  ~IHost() = default;  // never deleted through this interface
};

}  // namespace sb
