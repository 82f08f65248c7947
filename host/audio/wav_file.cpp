#include "wav_file.h"

#include "read_file.h"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace sb::audio {
namespace {

constexpr uint16_t FORMAT_PCM = 1;
constexpr uint16_t FORMAT_FLOAT = 3;
constexpr uint16_t FORMAT_EXTENSIBLE = 0xFFFE;

uint16_t le16(const uint8_t* p) { return uint16_t(p[0] | (p[1] << 8)); }
uint32_t le32(const uint8_t* p) { return uint32_t(p[0]) | (uint32_t(p[1]) << 8) | (uint32_t(p[2]) << 16) | (uint32_t(p[3]) << 24); }

bool fail(std::string* error, const std::string& name, const std::string& reason) {
  if (error) *error = name + ": " + reason;
  return false;
}

}  // namespace

float WavData::mono(size_t frame) const {
  float sum = 0;
  for (uint32_t c = 0; c < channels; ++c) sum += samples[frame * channels + c];
  return channels ? sum / float(channels) : 0.0f;
}

bool parse_wav(const uint8_t* bytes, size_t size, const std::string& name, WavData* out,
               std::string* error) {
  if (size < 12 || std::memcmp(bytes, "RIFF", 4) != 0 || std::memcmp(bytes + 8, "WAVE", 4) != 0)
    return fail(error, name, "not a RIFF/WAVE file");
  uint16_t format = 0, channels = 0, bits = 0, block_align = 0;
  uint32_t rate = 0;
  bool have_fmt = false;
  size_t pos = 12;
  while (pos + 8 <= size) {
    const uint8_t* chunk = bytes + pos;
    size_t chunk_size = le32(chunk + 4);
    size_t body = pos + 8;
    if (std::memcmp(chunk, "fmt ", 4) == 0) {
      if (chunk_size < 16 || body + 16 > size) return fail(error, name, "truncated 'fmt ' chunk");
      format = le16(bytes + body);
      out->format_tag = format;
      channels = le16(bytes + body + 2);
      rate = le32(bytes + body + 4);
      block_align = le16(bytes + body + 12);
      bits = le16(bytes + body + 14);
      if (format == FORMAT_EXTENSIBLE) {
        // The sub-format GUID (offset 24) begins with the real format tag.
        if (chunk_size < 26 || body + 26 > size) return fail(error, name, "truncated extensible 'fmt ' chunk");
        format = le16(bytes + body + 24);
      }
      have_fmt = true;
    } else if (std::memcmp(chunk, "data", 4) == 0) {
      if (!have_fmt) return fail(error, name, "'data' chunk before 'fmt ' chunk");
      if (format != FORMAT_PCM && format != FORMAT_FLOAT)
        return fail(error, name, "unsupported format tag " + std::to_string(format) +
                                     " (only PCM and IEEE float are read)");
      if (channels == 0 || rate == 0) return fail(error, name, "zero channels or sample rate");
      const bool ok_bits = format == FORMAT_FLOAT ? bits == 32 : (bits == 8 || bits == 16 || bits == 24 || bits == 32);
      if (!ok_bits)
        return fail(error, name, "unsupported sample size " + std::to_string(bits) + " bits" +
                                     (format == FORMAT_FLOAT ? " for float" : ""));
      const size_t bytes_per_sample = bits / 8;
      if (block_align != bytes_per_sample * channels) return fail(error, name, "inconsistent block alignment");
      // A writer killed before it finalised the header leaves a wrong size: read what is there.
      if (chunk_size > size - body) chunk_size = size - body;
      const size_t count = chunk_size / bytes_per_sample / channels * channels;
      out->rate_hz = rate;
      out->channels = channels;
      out->bits_per_sample = bits;
      out->is_float = format == FORMAT_FLOAT;
      out->samples.resize(count);
      const uint8_t* p = bytes + body;
      for (size_t i = 0; i < count; ++i, p += bytes_per_sample) {
        float v = 0;
        if (format == FORMAT_FLOAT) {
          uint32_t u = le32(p);
          std::memcpy(&v, &u, 4);
        } else if (bits == 8) {
          v = (float(p[0]) - 128.0f) / 128.0f;  // 8-bit WAV is unsigned
        } else if (bits == 16) {
          v = float(int16_t(le16(p))) / 32768.0f;
        } else if (bits == 24) {
          int32_t s = int32_t(uint32_t(p[0]) << 8 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 24) >> 8;
          v = float(s) / 8388608.0f;
        } else {
          v = float(double(int32_t(le32(p))) / 2147483648.0);
        }
        out->samples[i] = v;
      }
      return true;
    }
    pos = body + chunk_size + (chunk_size & 1);  // chunks are padded to even sizes
  }
  return fail(error, name, have_fmt ? "no 'data' chunk" : "no 'fmt ' chunk");
}

bool read_wav(const std::string& path, WavData* out, std::string* error, uint64_t max_bytes) {
  std::string bytes;
  std::string why;
  if (!files::read_text_file(path, max_bytes, "a WAV file", &bytes, &why)) {
    if (error) *error = why;
    return false;
  }
  return parse_wav(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), path, out, error);
}

bool write_wav_mono16(const std::string& path, const float* samples, size_t count, uint32_t rate_hz,
                      std::string* error) {
  return write_wav_pcm16(path, samples, count, 1, rate_hz, error);
}

bool write_wav_pcm16(const std::string& path, const float* samples, size_t count, uint32_t channels,
                     uint32_t rate_hz, std::string* error) {
  if (channels == 0 || channels > 0xFFFF || count % channels != 0 || rate_hz == 0)
    return fail(error, path, "bad WAV layout (" + std::to_string(count) + " samples, " + std::to_string(channels) +
                                 " channels, " + std::to_string(rate_hz) + " Hz)");
  if (count * 2 > 0xFFFFFFFFull - 36) return fail(error, path, "too long for a WAV file (4 GB)");
  std::vector<uint8_t> b;
  b.reserve(44 + count * 2);
  auto put16 = [&](uint32_t v) { b.push_back(uint8_t(v)); b.push_back(uint8_t(v >> 8)); };
  auto put32 = [&](uint32_t v) { put16(v & 0xFFFF); put16(v >> 16); };
  auto tag = [&](const char* t) { b.insert(b.end(), t, t + 4); };
  const uint32_t data_bytes = uint32_t(count * 2), block = 2 * channels;
  tag("RIFF"); put32(36 + data_bytes); tag("WAVE");
  tag("fmt "); put32(16); put16(FORMAT_PCM); put16(channels); put32(rate_hz); put32(rate_hz * block); put16(block); put16(16);
  tag("data"); put32(data_bytes);
  for (size_t i = 0; i < count; ++i) {
    // The reader's scale (s / 32768), so a 16-bit file rewritten keeps every sample exactly.
    const float x = std::isfinite(samples[i]) ? samples[i] : 0.0f;
    const long q = std::lround(double(x) * 32768.0);
    put16(uint16_t(int16_t(q < -32768 ? -32768 : q > 32767 ? 32767 : q)));
  }
  // Beside the target and renamed over it: a reader never sees a half-written file.
  const std::string tmp = path + ".tmp" + std::to_string(::getpid());
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return fail(error, path, std::string("cannot create: ") + std::strerror(errno));
  const bool ok = std::fwrite(b.data(), 1, b.size(), f) == b.size();
  if (std::fclose(f) != 0 || !ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return fail(error, path, "write error");
  }
  return true;
}

bool rewrite_wav_as_pcm16(const std::string& path, std::string* error) {
  WavData w;
  if (!read_wav(path, &w, error)) return false;
  if (w.format_tag == FORMAT_PCM && w.bits_per_sample == 16) return true;
  return write_wav_pcm16(path, w.samples.data(), w.samples.size(), w.channels, w.rate_hz, error);
}

}  // namespace sb::audio
