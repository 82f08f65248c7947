// One plugin instance's view of the host's audio service (SB_SERVICE_AUDIO): it forwards
// to the shared service and keeps the instance to the tone and sound ids it created
// itself. Ids are the service's, global to the process, so without this one sonifier
// could silence or retune another's tone and the host would then blame the victim for
// the error its next set_tone gets. A foreign or stale id is refused
// (SB_ERR_INVALID_ARGUMENT) and logged under the caller's own id, once per method.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_set>
#include <vector>

#include <shadowbench/sonifier.h>

namespace sb::loader {

class HostContext;

class AudioView final : public sb::IAudio {
 public:
  // [main] audio: the shared service (outlives the view); owner: whose log names the caller.
  AudioView(sb::IAudio* audio, HostContext& owner) : audio_(audio), owner_(owner) {}

  // sb::IAudio, [main]; the shared service refuses other threads.
  int32_t create_tone(uint32_t waveform, double freq_hz, double gain, uint32_t* out_id) noexcept override;
  int32_t set_tone(uint32_t id, double freq_hz, double gain) noexcept override;
  void destroy_tone(uint32_t id) noexcept override;
  int32_t create_sound(const float* samples, uint32_t count, uint32_t rate_hz, uint32_t* out_id) noexcept override;
  int32_t load_sound(const char* path, uint32_t* out_id) noexcept override;
  int32_t play_sound(uint32_t id, double gain, double pitch) noexcept override;

  sb::IAudio* service() const { return audio_; }
  // [main] The ids this instance holds now.
  size_t tone_count() const { return tones_.size(); }
  size_t sound_count() const { return sounds_.size(); }
  // [main] Destroys every tone this instance still holds: a plugin that was disabled (or
  // forgot) must not leave a tone sounding after it is gone.
  void release_tones() noexcept;

 private:
  int32_t refuse(const char* method, const char* what, uint32_t id);
  sb::IAudio* audio_;
  HostContext& owner_;
  std::unordered_set<uint32_t> tones_, sounds_;
  std::vector<const char*> warned_;  // methods already logged for a foreign id
};

}  // namespace sb::loader
