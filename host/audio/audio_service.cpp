// AudioService on OpenAL Soft. Index:
//   [SECTION] Process-wide OpenAL configuration
//   [SECTION] Tone synthesis
//   [SECTION] Open and close
//   [SECTION] sb::IAudio
#include "audio_service.h"

#include <AL/al.h>
#include <AL/alc.h>

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <numbers>
#include <optional>

#include <unistd.h>

#include <core/thread_role.h>

#include "wav_file.h"

namespace sb::audio {
namespace {

// [SECTION] Process-wide OpenAL configuration

// OpenAL Soft loads its configuration once, at the first ALC call of the process, and
// uses one current context for the whole process: both are process state.
struct ProcessAudio {
  std::mutex mutex;
  bool configured = false;  // the first open happened: the config is fixed from now on
  std::string wav_out;      // what that first open asked for ("" = a device)
  bool service_open = false;
};
ProcessAudio& process_audio() {
  static ProcessAudio p;
  return p;
}

// Sets an environment variable for one scope and restores the old value.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value) ::setenv(name, value, 1); else ::unsetenv(name);
  }
  ~ScopedEnv() {
    if (old_) ::setenv(name_, old_->c_str(), 1); else ::unsetenv(name_);
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
  std::optional<std::string> old_;
};

double now_s() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

constexpr size_t POOL_SIZE = 16;          // overlapping one-shot plays
constexpr double FADE_OUT_S = 0.1;        // a faded tone's source is freed after this
constexpr double PITCH_MIN = 0.5, PITCH_MAX = 2.0;  // outside: a new buffer, cross-faded

// [SECTION] Tone synthesis

// One loop of a tone: N samples holding exactly K periods, so the loop seam is seamless
// and the tone is pure; base_hz = K * rate / N is within a hair of freq_hz. Square and
// triangle are band-limited sums of odd harmonics kept below a quarter of the rate, so
// a glide up to PITCH_MAX does not alias. Every waveform is 0 at phase 0, so a tone
// starts without a step.
std::vector<int16_t> tone_loop(uint32_t waveform, double freq_hz, uint32_t rate_hz, double* base_hz) {
  const double k = std::max(1.0, std::round(freq_hz * 4096.0 / rate_hz));
  const size_t n = size_t(std::max(2.0, std::round(k * rate_hz / freq_hz)));
  *base_hz = k * rate_hz / double(n);
  std::vector<double> wave(n, 0.0);
  const double two_pi = 2 * std::numbers::pi;
  for (size_t i = 0; i < n; ++i) {
    const double phase = two_pi * k * double(i) / double(n);
    if (waveform == SB_WAVE_SINE) {
      wave[i] = std::sin(phase);
      continue;
    }
    for (int h = 1; h * *base_hz < rate_hz / 4.0; h += 2) {
      if (waveform == SB_WAVE_SQUARE) wave[i] += std::sin(h * phase) / h;
      else wave[i] += ((h / 2) % 2 ? -1.0 : 1.0) * std::sin(h * phase) / (double(h) * h);  // triangle
    }
  }
  double peak = 1e-9;
  for (double v : wave) peak = std::max(peak, std::abs(v));
  std::vector<int16_t> out(n);
  for (size_t i = 0; i < n; ++i) out[i] = int16_t(std::lround(wave[i] / peak * 32000.0));
  return out;
}

double clamp_gain(double g) { return std::clamp(g, 0.0, 1.0); }

}  // namespace

// [SECTION] Open and close

AudioService::AudioService(const AudioOptions& options) : options_(options), owner_(std::this_thread::get_id()) {}

AudioService::~AudioService() { close(); }

std::unique_ptr<AudioService> AudioService::open(const AudioOptions& options, std::string* error) {
  std::unique_ptr<AudioService> s(new AudioService(options));
  std::string why;
  if (!options.enabled) why = "disabled by the options";
  else s->open_device(&why);
  if (error) *error = why;
  return s;
}

bool AudioService::open_device(std::string* error) {
  ProcessAudio& p = process_audio();
  std::lock_guard<std::mutex> lock(p.mutex);
  if (p.service_open) {
    *error = "another audio service is open in this process (OpenAL has one current context)";
    return false;
  }
  const std::string& wav = options_.wav_out;
  auto describe = [](const std::string& w) { return w.empty() ? std::string("a sound device") : "WAV output to " + w; };
  if (p.configured && p.wav_out != wav) {
    *error = "OpenAL Soft reads its configuration once per process, and this process first opened " +
             describe(p.wav_out) + ", so " + describe(wav) + " is unavailable";
    return false;
  }
  const bool first = !p.configured;
  // From the first ALC call on, the configuration is fixed for the process.
  auto mark_configured = [&] {
    p.configured = true;
    p.wav_out = wav;
  };

  ALCdevice* device = nullptr;
  if (!wav.empty()) {
    // Remove any old file so its presence after the open proves the wave writer made it.
    std::error_code ec;
    std::filesystem::remove(wav, ec);
  }
  if (!wav.empty() && first) {
    // OpenAL Soft has no API for its wave writer: it is a backend chosen by the config
    // file, read from ALSOFT_CONF at the first ALC call. The file is only needed until
    // then, so it is removed and the environment restored right after the open.
    static int counter = 0;
    const std::filesystem::path conf = std::filesystem::temp_directory_path() /
        ("shadowbench-alsoft-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ".conf");
    std::FILE* f = std::fopen(conf.c_str(), "w");
    if (!f) {
      *error = conf.string() + ": cannot create the OpenAL Soft config for WAV output";
      return false;
    }
    std::fprintf(f, "[general]\ndrivers = wave\nsample-type = int16\n");
    if (options_.rate_hz) std::fprintf(f, "frequency = %u\n", options_.rate_hz);
    std::fprintf(f, "[wave]\nfile = %s\n", wav.c_str());
    std::fclose(f);
    {
      ScopedEnv conf_env("ALSOFT_CONF", conf.c_str());
      ScopedEnv drivers_env("ALSOFT_DRIVERS", nullptr);  // it would override `drivers`
      mark_configured();
      device = alcOpenDevice(nullptr);
    }
    std::error_code ec;
    std::filesystem::remove(conf, ec);
  } else {
    mark_configured();
    device = alcOpenDevice(nullptr);
  }
  if (!device) {
    *error = wav.empty() ? "no sound device could be opened"
                         : "OpenAL Soft's wave writer could not open " + wav;
    return false;
  }
  if (!wav.empty() && !std::filesystem::exists(wav)) {
    alcCloseDevice(device);
    *error = "OpenAL Soft opened a device but not its wave writer (is ALSOFT_CONF honoured?); no " + wav;
    return false;
  }
  const ALCint attrs[] = {ALC_FREQUENCY, ALCint(options_.rate_hz), 0};
  ALCcontext* context = alcCreateContext(device, options_.rate_hz ? attrs : nullptr);
  if (!context || alcMakeContextCurrent(context) != ALC_TRUE) {
    if (context) alcDestroyContext(context);
    alcCloseDevice(device);
    *error = "OpenAL could not create a context on " + describe(wav);
    return false;
  }
  ALCint rate = 0;
  alcGetIntegerv(device, ALC_FREQUENCY, 1, &rate);
  device_ = device;
  context_ = context;
  rate_hz_ = rate > 0 ? uint32_t(rate) : 44100;
  pool_.assign(POOL_SIZE, 0);
  alGenSources(ALsizei(POOL_SIZE), pool_.data());
  if (alGetError() != AL_NO_ERROR) pool_.clear();
  for (uint32_t s : pool_) {
    alSourcei(s, AL_SOURCE_RELATIVE, AL_TRUE);  // at the listener: no distance attenuation
    alSourcef(s, AL_ROLLOFF_FACTOR, 0.0f);
  }
  p.service_open = true;
  error->clear();
  return true;
}

void AudioService::close() noexcept {
  if (!device_) return;
  check_thread();
  // Tone and sound ids stay valid, now silent: a sonifier may still hold them.
  for (auto& [id, t] : tones_) {
    if (t.source) dying_.push_back({t.source, t.buffer, 0});
    t.source = t.buffer = 0;
  }
  reap(true);
  for (uint32_t s : pool_) alSourceStop(s);
  if (!pool_.empty()) alDeleteSources(ALsizei(pool_.size()), pool_.data());
  pool_.clear();
  for (auto& [id, b] : sounds_) {
    if (b) alDeleteBuffers(1, &b);
    b = 0;
  }
  alcMakeContextCurrent(nullptr);
  alcDestroyContext(static_cast<ALCcontext*>(context_));
  alcCloseDevice(static_cast<ALCdevice*>(device_));  // the wave writer finalises the header here
  context_ = device_ = nullptr;
  rate_hz_ = 0;
  {
    std::lock_guard<std::mutex> lock(process_audio().mutex);
    process_audio().service_open = false;
  }
  if (!options_.wav_out.empty()) {
    // The wave writer's file is WAVE_FORMAT_EXTENSIBLE, which many readers refuse.
    std::string why;
    try {
      wav_written_ = rewrite_wav_as_pcm16(options_.wav_out, &why);
    } catch (const std::exception& e) {
      why = options_.wav_out + ": " + e.what();
    }
    if (!wav_written_) report(SB_ERR_IO, "cannot finalise the WAV output: " + why);
  }
}

void AudioService::check_thread() const {
  assert(std::this_thread::get_id() == owner_ && "the host closes audio on the thread that opened it");
}

// OpenAL state and the id maps are the owner's: a call from the haptic thread (a mode's
// tick that found the service) or any other thread is refused in every build.
bool AudioService::off_owner_thread(const char* method) const {
  if (core::refuse_on_haptic(method)) return true;
  return std::this_thread::get_id() != owner_;
}

int32_t AudioService::report(int32_t status, const std::string& sentence) {
  last_error_ = sentence;
  if (options_.log) {
    try {
      options_.log(sentence);
    } catch (...) {  // a logger must not take audio down
    }
  }
  return status;
}

// Frees faded tones whose fade is over (or all, when closing).
void AudioService::reap(bool all) {
  if (dying_.empty()) return;
  const double t = now_s();
  auto done = [&](const Dying& d) {
    if (!all && d.free_at_s > t) return false;
    if (d.source) {
      alSourceStop(d.source);
      alDeleteSources(1, &d.source);
    }
    if (d.buffer) alDeleteBuffers(1, &d.buffer);
    return true;
  };
  dying_.erase(std::remove_if(dying_.begin(), dying_.end(), done), dying_.end());
}

// Starts tone on a new source and buffer at freq_hz. The previous source, if any,
// fades out: OpenAL Soft ramps gain changes over a mix update, and the new loop
// starts at value 0, so the hand-over has no step.
bool AudioService::start_tone_loop(Tone& tone, double freq_hz) {
  if (!device_) return true;
  double base = 0;
  const std::vector<int16_t> loop = tone_loop(tone.waveform, freq_hz, rate_hz_, &base);
  ALuint buffer = 0, source = 0;
  alGetError();
  alGenBuffers(1, &buffer);
  alBufferData(buffer, AL_FORMAT_MONO16, loop.data(), ALsizei(loop.size() * sizeof(int16_t)), ALsizei(rate_hz_));
  alGenSources(1, &source);
  if (alGetError() != AL_NO_ERROR) {
    if (source) alDeleteSources(1, &source);
    if (buffer) alDeleteBuffers(1, &buffer);
    return false;
  }
  ALfloat gain = 0.0f;
  if (tone.source) alGetSourcef(tone.source, AL_GAIN, &gain);
  alSourcei(source, AL_BUFFER, ALint(buffer));
  alSourcei(source, AL_LOOPING, AL_TRUE);
  alSourcei(source, AL_SOURCE_RELATIVE, AL_TRUE);
  alSourcef(source, AL_ROLLOFF_FACTOR, 0.0f);
  alSourcef(source, AL_PITCH, float(freq_hz / base));
  alSourcef(source, AL_GAIN, gain);
  alSourcePlay(source);
  if (tone.source) {
    alSourcef(tone.source, AL_GAIN, 0.0f);
    dying_.push_back({tone.source, tone.buffer, now_s() + FADE_OUT_S});
  }
  tone.source = source;
  tone.buffer = buffer;
  tone.base_hz = base;
  return alGetError() == AL_NO_ERROR;
}

// [SECTION] sb::IAudio

int32_t AudioService::create_tone(uint32_t waveform, double freq_hz, double gain, uint32_t* out_id) noexcept {
  if (off_owner_thread("IAudio::create_tone")) return SB_ERR_STATE;
  if (!out_id || waveform > SB_WAVE_SQUARE || !std::isfinite(freq_hz) || freq_hz <= 0 || !std::isfinite(gain))
    return SB_ERR_INVALID_ARGUMENT;
  reap(false);
  if (device_ && freq_hz >= rate_hz_ / 2.0) return SB_ERR_INVALID_ARGUMENT;
  try {
    Tone tone;
    tone.waveform = waveform;
    if (!start_tone_loop(tone, freq_hz)) return report(SB_ERR_DEVICE, "OpenAL could not create a tone");
    if (tone.source) alSourcef(tone.source, AL_GAIN, float(clamp_gain(gain)));
    const uint32_t id = next_id_++;
    tones_[id] = tone;
    *out_id = id;
    return SB_OK;
  } catch (...) {
    return SB_ERR_EXCEPTION;
  }
}

int32_t AudioService::set_tone(uint32_t id, double freq_hz, double gain) noexcept {
  if (off_owner_thread("IAudio::set_tone")) return SB_ERR_STATE;
  auto it = tones_.find(id);
  if (it == tones_.end() || !std::isfinite(freq_hz) || freq_hz <= 0 || !std::isfinite(gain))
    return SB_ERR_INVALID_ARGUMENT;
  reap(false);
  Tone& tone = it->second;
  if (!tone.source) return SB_OK;  // silent
  if (freq_hz >= rate_hz_ / 2.0) return SB_ERR_INVALID_ARGUMENT;
  // Pitch changes keep the phase (the loop is resampled), gain changes are ramped by
  // OpenAL Soft: both glide. A leap beyond the loop's good pitch range cross-fades.
  const double pitch = freq_hz / tone.base_hz;
  try {
    if ((pitch < PITCH_MIN || pitch > PITCH_MAX) && !start_tone_loop(tone, freq_hz))
      return report(SB_ERR_DEVICE, "OpenAL could not re-create a tone");
  } catch (...) {
    return SB_ERR_EXCEPTION;
  }
  alSourcef(tone.source, AL_PITCH, float(freq_hz / tone.base_hz));
  alSourcef(tone.source, AL_GAIN, float(clamp_gain(gain)));
  return SB_OK;
}

void AudioService::destroy_tone(uint32_t id) noexcept {
  if (off_owner_thread("IAudio::destroy_tone")) return;
  auto it = tones_.find(id);
  if (it == tones_.end()) return;
  const Tone tone = it->second;
  tones_.erase(it);
  if (!tone.source) return;
  try {
    // Fade, free later: stopping a playing source at once would click.
    alSourcef(tone.source, AL_GAIN, 0.0f);
    dying_.push_back({tone.source, tone.buffer, now_s() + FADE_OUT_S});
  } catch (...) {  // push_back failed: free now, a click beats a leak
    alSourceStop(tone.source);
    alDeleteSources(1, &tone.source);
    alDeleteBuffers(1, &tone.buffer);
  }
  reap(false);
}

int32_t AudioService::create_sound(const float* samples, uint32_t count, uint32_t rate_hz, uint32_t* out_id) noexcept {
  if (off_owner_thread("IAudio::create_sound")) return SB_ERR_STATE;
  if (!samples || count == 0 || rate_hz == 0 || rate_hz > 768000 || !out_id) return SB_ERR_INVALID_ARGUMENT;
  reap(false);
  try {
    ALuint buffer = 0;
    if (device_) {
      std::vector<int16_t> pcm(count);
      for (uint32_t i = 0; i < count; ++i) {
        const float v = std::isfinite(samples[i]) ? std::clamp(samples[i], -1.0f, 1.0f) : 0.0f;
        pcm[i] = int16_t(std::lround(v * 32767.0f));
      }
      alGetError();
      alGenBuffers(1, &buffer);
      alBufferData(buffer, AL_FORMAT_MONO16, pcm.data(), ALsizei(count * sizeof(int16_t)), ALsizei(rate_hz));
      if (alGetError() != AL_NO_ERROR) {
        if (buffer) alDeleteBuffers(1, &buffer);
        return report(SB_ERR_DEVICE, "OpenAL could not create a sound of " + std::to_string(count) + " samples");
      }
    }
    const uint32_t id = next_id_++;
    sounds_[id] = buffer;
    *out_id = id;
    return SB_OK;
  } catch (...) {
    return SB_ERR_EXCEPTION;
  }
}

int32_t AudioService::load_sound(const char* path, uint32_t* out_id) noexcept {
  if (off_owner_thread("IAudio::load_sound")) return SB_ERR_STATE;
  if (!path || !*path || !out_id) return SB_ERR_INVALID_ARGUMENT;
  try {
    std::filesystem::path p(path);
    if (p.is_relative() && !options_.assets_dir.empty()) p = std::filesystem::path(options_.assets_dir) / p;
    WavData wav;
    std::string why;
    // Parsed even when silent, so a bad file is reported the same way with audio off.
    if (!read_wav(p.string(), &wav, &why, SOUND_MAX_BYTES)) return report(SB_ERR_IO, why);
    if (wav.frames() == 0) return report(SB_ERR_IO, p.string() + ": no samples");
    if (wav.frames() > UINT32_MAX) return report(SB_ERR_IO, p.string() + ": too long");
    std::vector<float> mono(wav.frames());
    for (size_t i = 0; i < mono.size(); ++i) mono[i] = wav.mono(i);  // sounds are mono
    const int32_t rc = create_sound(mono.data(), uint32_t(mono.size()), wav.rate_hz, out_id);
    if (rc == SB_ERR_INVALID_ARGUMENT) return report(SB_ERR_IO, p.string() + ": unsupported sample rate " + std::to_string(wav.rate_hz));
    return rc;
  } catch (...) {
    return SB_ERR_EXCEPTION;
  }
}

int32_t AudioService::play_sound(uint32_t id, double gain, double pitch) noexcept {
  if (off_owner_thread("IAudio::play_sound")) return SB_ERR_STATE;
  auto it = sounds_.find(id);
  if (it == sounds_.end() || !std::isfinite(gain) || !std::isfinite(pitch) || pitch <= 0)
    return SB_ERR_INVALID_ARGUMENT;
  reap(false);
  if (!it->second || pool_.empty()) return SB_OK;  // silent
  // A free source, else the one that has played longest (the quietest tail, usually).
  ALuint chosen = 0;
  float longest = -1.0f;
  for (uint32_t s : pool_) {
    ALint state = 0;
    alGetSourcei(s, AL_SOURCE_STATE, &state);
    if (state != AL_PLAYING) {
      chosen = s;
      break;
    }
    ALfloat at = 0;
    alGetSourcef(s, AL_SEC_OFFSET, &at);
    if (at > longest) {
      longest = at;
      chosen = s;
    }
  }
  alGetError();
  alSourceStop(chosen);
  alSourcei(chosen, AL_BUFFER, ALint(it->second));
  alSourcef(chosen, AL_GAIN, float(clamp_gain(gain)));
  alSourcef(chosen, AL_PITCH, float(std::clamp(pitch, 0.125, 8.0)));
  alSourcePlay(chosen);
  return alGetError() == AL_NO_ERROR ? SB_OK : report(SB_ERR_DEVICE, "OpenAL could not play a sound");
}

void AudioService::destroy_sound(uint32_t id) noexcept {
  if (off_owner_thread("IAudio::destroy_sound")) return;
  auto it = sounds_.find(id);
  if (it == sounds_.end()) return;
  if (it->second) {
    // A buffer still queued on a source cannot be deleted: stop those plays first.
    for (uint32_t s : pool_) {
      ALint b = 0;
      alGetSourcei(s, AL_BUFFER, &b);
      if (ALuint(b) == it->second) {
        alSourceStop(s);
        alSourcei(s, AL_BUFFER, 0);
      }
    }
    alDeleteBuffers(1, &it->second);
  }
  sounds_.erase(it);
}

}  // namespace sb::audio
