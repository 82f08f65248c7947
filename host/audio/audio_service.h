// The host's audio service (SB_SERVICE_AUDIO) on OpenAL Soft.
//
//   Supports:
//     - looping tones (sine, triangle, square) with click-free glides of pitch and gain
//     - one-shot sounds from float samples or WAV files, overlapping plays from a pool
//     - WAV output through OpenAL Soft's wave-writer backend (real time, see below),
//       rewritten as plain 16-bit PCM on close (the writer's WAVE_FORMAT_EXTENSIBLE is
//       refused by common readers, Python's `wave` among them)
//     - a silent service when audio is off or no device opens: every call succeeds
//   Limits:
//     - 3D positioning, effects, capture
//
// OpenAL Soft reads its configuration once per process, at the first ALC call. So the
// first AudioService opened in a process decides whether output goes to a device or to
// a WAV file (and which file); a later open that asks for something else comes back
// silent and says why. The wave writer renders in real time: keep the service open for
// as long as the file should last.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <shadowbench/sonifier.h>

namespace sb::audio {

struct AudioOptions {
  bool enabled = true;     // false: a silent service, no device is opened
  std::string wav_out;     // non-empty: render to this WAV file instead of a device
  std::string assets_dir;  // load_sound resolves relative paths against it
  uint32_t rate_hz = 0;    // requested output rate; 0 takes the device's default
  // Receives one sentence per failure the ABI can only report as a status code
  // (e.g. "sounds/x.wav: not a RIFF/WAVE file"). May be empty. Called on [main].
  std::function<void(const std::string&)> log;
};

class AudioService final : public sb::IAudio {
 public:
  // [main] Opens the output. Never returns null: when audio is disabled or no device
  // opens, the service is silent and *error (if given) says why, so the host can log
  // "audio off: ..." and go on. *error is cleared on success.
  static std::unique_ptr<AudioService> open(const AudioOptions& options, std::string* error);

  AudioService(const AudioService&) = delete;
  AudioService& operator=(const AudioService&) = delete;
  ~AudioService();  // [main] close()

  // [main] Stops every source, frees buffers and closes the device; with wav_out this
  // finalises the WAV file as plain 16-bit PCM (format tag 1). Idempotent; afterwards the
  // service is silent. A failure to finalise goes to options.log and last_error().
  void close() noexcept;
  // [main] True once close() has finalised the WAV file of wav_out.
  bool wav_written() const noexcept { return wav_written_; }

  // [main] True when nothing can play (disabled, no device, or closed).
  bool silent() const noexcept { return device_ == nullptr; }
  // [main] Output rate [Hz]; 0 when silent.
  uint32_t rate_hz() const noexcept { return rate_hz_; }
  // [main] The last failure reported through options.log, "" if none.
  const std::string& last_error() const noexcept { return last_error_; }

  // [main] Frees a sound. Not in IAudio 1.0 (which has no destroy_sound): the host
  // calls it for the sounds a sonifier made when that sonifier is destroyed.
  void destroy_sound(uint32_t id) noexcept;

  // sb::IAudio, all [main]: from another thread (the haptic thread above all) each call is
  // refused (SB_ERR_STATE, or nothing) and a haptic one logged once. Ids are never reused
  // within one service. Each sonifier sees the service through its own loader::AudioView,
  // which keeps it to the ids it created.
  int32_t create_tone(uint32_t waveform, double freq_hz, double gain, uint32_t* out_id) noexcept override;
  int32_t set_tone(uint32_t id, double freq_hz, double gain) noexcept override;
  void destroy_tone(uint32_t id) noexcept override;
  int32_t create_sound(const float* samples, uint32_t count, uint32_t rate_hz, uint32_t* out_id) noexcept override;
  int32_t load_sound(const char* path, uint32_t* out_id) noexcept override;
  int32_t play_sound(uint32_t id, double gain, double pitch) noexcept override;

 private:
  struct Tone {
    uint32_t waveform = 0;
    uint32_t source = 0, buffer = 0;  // AL names; 0 when silent
    double base_hz = 0;               // the buffer's frequency at pitch 1
  };
  struct Dying {                      // a tone fading out before its source is freed
    uint32_t source = 0, buffer = 0;
    double free_at_s = 0;
  };

  explicit AudioService(const AudioOptions& options);
  bool open_device(std::string* error);
  int32_t report(int32_t status, const std::string& sentence);
  bool start_tone_loop(Tone& tone, double freq_hz);
  void reap(bool all);
  void check_thread() const;
  bool off_owner_thread(const char* method) const;

  AudioOptions options_;
  std::thread::id owner_;
  void* device_ = nullptr;   // ALCdevice*; null when silent
  void* context_ = nullptr;  // ALCcontext*
  uint32_t rate_hz_ = 0;
  uint32_t next_id_ = 1;
  std::map<uint32_t, Tone> tones_;
  std::map<uint32_t, uint32_t> sounds_;  // id -> AL buffer (0 when silent)
  std::vector<uint32_t> pool_;           // sources for one-shot plays
  std::vector<Dying> dying_;
  std::string last_error_;
  bool wav_written_ = false;
};

}  // namespace sb::audio
