#include "audio_view.h"

#include <algorithm>

#include <core/thread_role.h>

#include "host_context.h"

namespace sb::loader {

int32_t AudioView::refuse(const char* method, const char* what, uint32_t id) {
  try {
    if (std::find(warned_.begin(), warned_.end(), method) == warned_.end()) {
      warned_.push_back(method);
      const std::string line = std::string(method) + ": " + what + " " + std::to_string(id) +
                               " was not created by this plugin, or was already destroyed; refused";
      owner_.log(SB_LOG_ERROR, line.c_str());
    }
  } catch (...) {  // the refusal stands without its message
  }
  return SB_ERR_INVALID_ARGUMENT;
}

int32_t AudioView::create_tone(uint32_t waveform, double freq_hz, double gain, uint32_t* out_id) noexcept {
  if (core::refuse_on_haptic("IAudio::create_tone")) return SB_ERR_STATE;
  if (!out_id) return SB_ERR_INVALID_ARGUMENT;
  try {
    tones_.reserve(tones_.size() + 1);  // a bad_alloc now, not after the tone exists
  } catch (...) {
    return SB_ERR_EXCEPTION;
  }
  uint32_t id = 0;
  const int32_t rc = audio_->create_tone(waveform, freq_hz, gain, &id);
  if (rc != SB_OK) return rc;
  tones_.insert(id);
  *out_id = id;
  return SB_OK;
}

int32_t AudioView::set_tone(uint32_t id, double freq_hz, double gain) noexcept {
  if (core::refuse_on_haptic("IAudio::set_tone")) return SB_ERR_STATE;
  if (!tones_.count(id)) return refuse("IAudio::set_tone", "tone", id);
  return audio_->set_tone(id, freq_hz, gain);
}

void AudioView::destroy_tone(uint32_t id) noexcept {
  if (core::refuse_on_haptic("IAudio::destroy_tone")) return;
  if (!tones_.count(id)) {
    refuse("IAudio::destroy_tone", "tone", id);
    return;
  }
  audio_->destroy_tone(id);
  tones_.erase(id);
}

void AudioView::release_tones() noexcept {
  for (uint32_t id : tones_) audio_->destroy_tone(id);
  tones_.clear();
}

int32_t AudioView::create_sound(const float* samples, uint32_t count, uint32_t rate_hz, uint32_t* out_id) noexcept {
  if (core::refuse_on_haptic("IAudio::create_sound")) return SB_ERR_STATE;
  if (!out_id) return SB_ERR_INVALID_ARGUMENT;
  try {
    sounds_.reserve(sounds_.size() + 1);
  } catch (...) {
    return SB_ERR_EXCEPTION;
  }
  uint32_t id = 0;
  const int32_t rc = audio_->create_sound(samples, count, rate_hz, &id);
  if (rc != SB_OK) return rc;
  sounds_.insert(id);
  *out_id = id;
  return SB_OK;
}

int32_t AudioView::load_sound(const char* path, uint32_t* out_id) noexcept {
  if (core::refuse_on_haptic("IAudio::load_sound")) return SB_ERR_STATE;
  if (!out_id) return SB_ERR_INVALID_ARGUMENT;
  try {
    sounds_.reserve(sounds_.size() + 1);
  } catch (...) {
    return SB_ERR_EXCEPTION;
  }
  uint32_t id = 0;
  const int32_t rc = audio_->load_sound(path, &id);
  if (rc != SB_OK) return rc;
  sounds_.insert(id);
  *out_id = id;
  return SB_OK;
}

int32_t AudioView::play_sound(uint32_t id, double gain, double pitch) noexcept {
  if (core::refuse_on_haptic("IAudio::play_sound")) return SB_ERR_STATE;
  if (!sounds_.count(id)) return refuse("IAudio::play_sound", "sound", id);
  return audio_->play_sound(id, gain, pitch);
}

}  // namespace sb::loader
