// A small RIFF/WAVE reader and writer: reads PCM 8/16/24/32-bit, IEEE float 32-bit, and
// WAVE_FORMAT_EXTENSIBLE wrapping either (what OpenAL Soft's wave writer produces);
// writes plain 16-bit PCM (format tag 1), the form every reader takes (Python's `wave`
// refuses the extensible one). No dependency beyond the standard library; the audio
// service and the tests share it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace sb::audio {

struct WavData {
  uint32_t rate_hz = 0;
  uint32_t channels = 0;
  uint32_t bits_per_sample = 0;  // as stored in the file
  bool is_float = false;         // stored as IEEE float
  uint16_t format_tag = 0;       // the 'fmt ' chunk's tag as stored: 1 PCM, 3 float, 0xFFFE extensible
  std::vector<float> samples;    // interleaved, channels per frame, in [-1, 1]

  size_t frames() const { return channels ? samples.size() / channels : 0; }
  // Frame i averaged over the channels (a mono mix).
  float mono(size_t frame) const;
};

// The largest WAV read [bytes]: RIFF's own limit (the host's recordings), and the limit
// for a sound a plugin loads (a few seconds of effect: 64 MiB is minutes of stereo float).
constexpr uint64_t WAV_MAX_BYTES = uint64_t(4) << 30;
constexpr uint64_t SOUND_MAX_BYTES = uint64_t(64) << 20;

// [any] Reads path into *out: a regular file of at most max_bytes (never blocks on a FIFO
// or reads a device without bound). On failure returns false and sets *error to a
// sentence naming the file and the reason ("x.wav: not a RIFF/WAVE file").
bool read_wav(const std::string& path, WavData* out, std::string* error, uint64_t max_bytes = WAV_MAX_BYTES);

// [any] Parses a WAV image held in memory; name is used in error messages only.
bool parse_wav(const uint8_t* bytes, size_t size, const std::string& name, WavData* out,
               std::string* error);

// [any] Writes mono samples as 16-bit PCM (clamped to [-1, 1]). Returns false and sets
// *error on an I/O failure.
bool write_wav_mono16(const std::string& path, const float* samples, size_t count, uint32_t rate_hz,
                      std::string* error);
// [any] Writes interleaved samples (count a multiple of channels) as plain 16-bit PCM,
// clamped to [-1, 1], through a temporary file beside path renamed over it.
bool write_wav_pcm16(const std::string& path, const float* samples, size_t count, uint32_t channels,
                     uint32_t rate_hz, std::string* error);
// [any] Rewrites the WAV file at path as plain 16-bit PCM with the same rate and channels
// (a no-op for a file that already is). False with *error naming the file and the reason.
bool rewrite_wav_as_pcm16(const std::string& path, std::string* error);

}  // namespace sb::audio
