#include "host_context.h"

#include <cstring>

#include <core/thread_role.h>

namespace sb::loader {

void HostContext::log(int32_t level, const char* message) noexcept {
  try {
    if (level >= SB_LOG_ERROR && message && core::this_thread_role() != core::ThreadRole::Haptic)
      last_error_ = message;
    log_.write(level, id_.c_str(), message);
  } catch (...) {
    // Logging must never throw back into a plugin.
  }
}

void* HostContext::query_service(const char* id) noexcept {
  if (core::refuse_on_haptic("IHost::query_service")) return nullptr;
  try {
    void* service = services_.get(id);
    if (!service || std::strcmp(id, SB_SERVICE_AUDIO) != 0) return service;
    auto* audio = static_cast<sb::IAudio*>(service);
    if (!audio_view_ || audio_view_->service() != audio) {
      if (audio_view_) retired_views_.push_back(std::move(audio_view_));
      audio_view_ = std::make_unique<AudioView>(audio, *this);
    }
    return static_cast<sb::IAudio*>(audio_view_.get());
  } catch (...) {
    return nullptr;
  }
}

void HostContext::release_audio() noexcept {
  try {
    if (audio_view_ && services_.get(SB_SERVICE_AUDIO) == static_cast<void*>(audio_view_->service()))
      audio_view_->release_tones();
  } catch (...) {  // the lookup cannot allocate for this id; nothing to undo if it did
  }
}

}  // namespace sb::loader
