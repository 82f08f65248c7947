// Test helpers for sonifier plugins: load a sonifier .so as the host's loader does, give
// it a host with a real AudioService (a WAV file through OpenAL Soft's wave writer, or
// none), pace events in real time, and find sound bursts in the recording.
#pragma once

#include <gtest/gtest.h>

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <shadowbench/shadowbench.h>

#include "audio/audio_service.h"
#include "audio/wav_file.h"
#include "../audio/spectrum.h"

namespace sb::sonify::test {

using Clock = std::chrono::steady_clock;

// A host with the assets folder of the source tree and, optionally, an audio service.
class TestHost final : public sb::IHost {
 public:
  explicit TestHost(sb::IAudio* audio) : audio_(audio) {}
  void log(int32_t level, const char* message) noexcept override {
    std::fprintf(stderr, "[sonifier %d] %s\n", level, message);
    if (level >= SB_LOG_WARN) warnings.push_back(message);
  }
  const char* assets_dir() noexcept override { return SB_ASSETS; }
  void* query_service(const char* id) noexcept override {
    return audio_ && std::strcmp(id, SB_SERVICE_AUDIO) == 0 ? static_cast<void*>(audio_) : nullptr;
  }
  std::vector<std::string> warnings;

 private:
  sb::IAudio* audio_;
};

// The plugin's descriptor from the .so at path, checked as the loader checks it.
inline const SbPluginDescriptor* load_sonifier(const char* path, const char* id) {
  void* lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);  // never closed, as in production
  EXPECT_NE(lib, nullptr) << dlerror();
  if (!lib) return nullptr;
  auto* d = static_cast<const SbPluginDescriptor*>(dlsym(lib, SB_ENTRY_SYMBOL_NAME));
  EXPECT_NE(d, nullptr) << path << ": no " << SB_ENTRY_SYMBOL_NAME;
  if (!d) return nullptr;
  EXPECT_EQ(d->magic, SB_PLUGIN_MAGIC);
  EXPECT_EQ(d->abi_major, SB_ABI_MAJOR);
  EXPECT_EQ(d->kind, uint32_t(SB_KIND_SONIFIER));
  EXPECT_STREQ(d->id, id);
  return d;
}

inline int set_param(sb::ISonifier* s, const char* id, double v) {
  sb::IParameters* p = s->parameters();
  for (uint32_t i = 0; i < p->count(); ++i) {
    SbParamInfo info{};
    info.struct_size = sizeof info;
    if (p->info(i, &info) == SB_OK && std::strcmp(info.id, id) == 0) return p->set(i, v);
  }
  return SB_ERR_INVALID_ARGUMENT;
}

inline SbEvent event(uint32_t type, double t_s, int32_t a, int32_t b) {
  SbEvent e{};
  e.struct_size = sizeof e;
  e.type = type;
  e.t_s = t_s;
  e.a = a;
  e.b = b;
  return e;
}

// How far a sound's start in the WAV may be from the wall-clock moment its event was sent.
// The wave writer's clock is its sample count: when the writer thread stalls (a loaded
// machine, a sanitizer build) it falls behind the wall clock and then catches up, so
// sounds land early or late in the file by up to ~0.1 s there. Events in these tests are
// 0.5 s or more apart, so this still tells each one from its neighbours.
constexpr double kWavClockSlack_s = 0.15;

// A WAV-writing service (one per process: OpenAL Soft reads its configuration once) and
// the moment it opened, which is time 0 of the recording.
struct Recording {
  std::string path;
  std::unique_ptr<sb::audio::AudioService> audio;
  Clock::time_point opened;
  // Seconds of recording at wall time t.
  double at(Clock::time_point t) const { return std::chrono::duration<double>(t - opened).count(); }
};

inline Recording open_recording(const std::string& name) {
  Recording r;
  sb::audio::AudioOptions opts;
  opts.wav_out = (std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid()) + ".wav")).string();
  opts.assets_dir = SB_ASSETS;
  r.path = opts.wav_out;
  std::string err;
  r.audio = sb::audio::AudioService::open(opts, &err);
  r.opened = Clock::now();
  EXPECT_FALSE(r.audio->silent()) << "audio off: " << err;
  return r;
}

inline std::vector<float> read_mono(const std::string& path, double* rate_hz) {
  sb::audio::WavData wav;
  std::string err;
  EXPECT_TRUE(sb::audio::read_wav(path, &wav, &err)) << err;
  std::vector<float> mono(wav.frames());
  for (size_t i = 0; i < mono.size(); ++i) mono[i] = wav.mono(i);
  *rate_hz = wav.rate_hz;
  return mono;
}

struct Burst {
  double start_s, end_s;
};

// Energy envelope: RMS in consecutive windows of window_s.
inline std::vector<double> rms_envelope(const std::vector<float>& x, double rate_hz, double window_s = 0.02) {
  const size_t w = std::max<size_t>(1, size_t(window_s * rate_hz));
  std::vector<double> env;
  for (size_t b = 0; b + w <= x.size(); b += w) env.push_back(sb::audio::test::rms({x.begin() + b, x.begin() + b + w}));
  return env;
}

// Bursts: runs of windows above threshold, runs separated by less than merge_gap_s joined
// (a word's stop consonant dips for a few tens of ms).
inline std::vector<Burst> find_bursts(const std::vector<double>& env, double window_s, double threshold,
                                      double merge_gap_s = 0.08) {
  std::vector<Burst> out;
  for (size_t i = 0; i < env.size(); ++i) {
    if (env[i] <= threshold) continue;
    const double s = i * window_s, e = (i + 1) * window_s;
    if (!out.empty() && s - out.back().end_s < merge_gap_s) out.back().end_s = e;
    else out.push_back({s, e});
  }
  return out;
}

// Spectral centroid [Hz] of x (Hann window, zero-padded to a power of two).
inline double spectral_centroid(const std::vector<float>& x, double rate_hz) {
  size_t n = 1;
  while (n < x.size()) n <<= 1;
  std::vector<std::complex<double>> a(n);
  for (size_t i = 0; i < x.size(); ++i) a[i] = x[i] * (0.5 - 0.5 * std::cos(2.0 * M_PI * double(i) / double(x.size() - 1)));
  sb::audio::test::fft(a);
  double num = 0, den = 0;
  for (size_t k = 1; k < n / 2; ++k) {
    const double m = std::abs(a[k]);
    num += m * double(k) * rate_hz / double(n);
    den += m;
  }
  return den > 0 ? num / den : 0.0;
}

inline std::vector<float> slice(const std::vector<float>& x, double rate_hz, double from_s, double to_s) {
  const size_t a = std::min(x.size(), size_t(std::max(0.0, from_s) * rate_hz));
  const size_t b = std::min(x.size(), size_t(std::max(0.0, to_s) * rate_hz));
  return {x.begin() + a, x.begin() + std::max(a, b)};
}

// Kept on failure, or when SB_AUDIO_KEEP_WAV is set, for listening and `sox F -n stat`.
inline void keep_or_remove(const std::string& path, bool failed) {
  if (!failed && !std::getenv("SB_AUDIO_KEEP_WAV")) std::filesystem::remove(path);
  else std::printf("kept %s\n", path.c_str());
}

}  // namespace sb::sonify::test
