// contact: a soft tick when the probe touches an item and a lower one when it leaves, and
// a tone that rises in pitch (and fades in) as the probe is pulled off the surface against
// the sticky force, so the user hears how close they are to letting go (thesis 4.4).
#include <shadowbench/shadowbench.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "sb_math.h"

namespace {

enum Param : uint32_t { TICK_GAIN, TONE, TONE_GAIN, FORCE_MIN, FORCE_MAX, FREQ_LOW, FREQ_HIGH };

constexpr uint32_t kTickRate = 22050;
constexpr double kReleasePitch = 0.7;    // the release tick sounds lower than the contact tick
constexpr double kTickDebounceS = 0.02;  // contact chatter faster than this ticks once

// A soft tick: a 2.4 kHz damped sine with a touch of noise, one-pole low-passed, 4 ms decay,
// 30 ms long, peak about 0.8; deterministic (fixed-seed noise).
std::vector<float> make_tick() {
  const size_t n = size_t(0.030 * kTickRate);
  std::vector<float> x(n);
  uint32_t seed = 12345;
  double lp = 0, peak = 0;
  for (size_t i = 0; i < n; ++i) {
    const double t = double(i) / kTickRate;
    seed = seed * 1664525u + 1013904223u;
    const double noise = double(seed >> 8) / double(1u << 24) * 2.0 - 1.0;
    const double raw = (std::sin(sb::math::TAU * 2400.0 * t) + 0.3 * noise) * std::exp(-t / 0.004);
    lp += 0.5 * (raw - lp);  // one-pole low-pass, corner ~2.5 kHz: takes the edge off
    x[i] = float(lp);
    peak = std::max(peak, std::abs(lp));
  }
  const size_t fade = size_t(0.002 * kTickRate);
  for (size_t i = 0; i < n; ++i) {
    double g = peak > 0 ? 0.8 / peak : 0.0;
    if (i < fade) g *= double(i) / double(fade);  // 2 ms attack: soft, not a click
    x[i] = float(x[i] * g);
  }
  return x;
}

// The pull tone at a force [N]: silent below force_min, then pitch rises exponentially
// from freq_low to freq_high as the force goes to force_max, and the level fades in over
// the first fifth of that span.
struct PullTone {
  double freq_hz, gain;
};
PullTone pull_tone(double force_n, bool in_contact, double force_min, double force_max, double f_lo, double f_hi,
                   double gain) {
  if (!in_contact || !std::isfinite(force_n) || force_n <= force_min || force_max <= force_min) return {f_lo, 0.0};
  const double t = std::clamp((force_n - force_min) / (force_max - force_min), 0.0, 1.0);
  return {f_lo * std::pow(f_hi / f_lo, t), gain * std::min(1.0, 5.0 * t)};
}

class Contact final : public sb::ISonifier {
 public:
  explicit Contact(sb::IHost* host)
      : host_(host),
        params_({
            sb::param_double("tick_gain", "Tick gain", 0, 1, 0.6),
            sb::param_bool("pull_tone", "Tone while pulling off", true),
            sb::param_double("tone_gain", "Tone gain", 0, 1, 0.25),
            sb::param_double("force_min_n", "Tone starts at", 0, 10, 0.2, "N"),
            // The PHANToM Omni's nominal maximum is 3.3 N: the tone tops out just below.
            sb::param_double("force_max_n", "Tone tops out at", 0.1, 20, 3.0, "N"),
            sb::param_double("freq_low_hz", "Tone low frequency", 20, 8000, 300, "Hz"),
            sb::param_double("freq_high_hz", "Tone high frequency", 20, 8000, 1200, "Hz"),
        }) {}

  // [main & !active]
  void destroy() noexcept override { delete this; }
  // [main]
  void* query_interface(const char* id) noexcept override {
    return id && std::strcmp(id, SB_INTERFACE_SONIFIER) == 0 ? static_cast<sb::ISonifier*>(this) : nullptr;
  }
  // [main]
  sb::IParameters* parameters() noexcept override { return &params_; }

  // [main & !active] The tick is made once (sound ids live until destroy); the tone is
  // created silent on each activate and freed on deactivate.
  int32_t activate() noexcept override {
    return sb::guard(host_, "activate", [&] {
      audio_ = static_cast<sb::IAudio*>(host_->query_service(SB_SERVICE_AUDIO));
      if (!audio_) {
        if (!warned_) host_->log(SB_LOG_WARN, "no audio service: contact stays silent");
        warned_ = true;
        return int32_t(SB_OK);
      }
      if (!tick_) {
        const std::vector<float> tick = make_tick();
        if (audio_->create_sound(tick.data(), uint32_t(tick.size()), kTickRate, &tick_) != SB_OK) {
          tick_ = 0;
          host_->log(SB_LOG_WARN, "contact: the audio service refused the tick sound; no ticks");
        }
      }
      if (audio_->create_tone(SB_WAVE_SINE, params_.value(FREQ_LOW), 0.0, &tone_) != SB_OK) {
        tone_ = 0;
        host_->log(SB_LOG_WARN, "contact: the audio service refused a tone; no pull tone");
      }
      last_tick_t_ = -1e9;
      return int32_t(SB_OK);
    });
  }

  // [main & active]
  void deactivate() noexcept override {
    if (audio_ && tone_) audio_->destroy_tone(tone_);
    tone_ = 0;
    audio_ = nullptr;
  }

  // [main & active]
  int32_t on_event(const SbEvent* e) noexcept override {
    if (!e || e->struct_size < sizeof(SbEvent)) return SB_ERR_SIZE;
    if (!audio_ || !tick_ || (e->type != SB_EVENT_CONTACT && e->type != SB_EVENT_RELEASE)) return SB_OK;
    if (e->t_s - last_tick_t_ < kTickDebounceS) return SB_OK;
    last_tick_t_ = e->t_s;
    return audio_->play_sound(tick_, params_.value(TICK_GAIN), e->type == SB_EVENT_CONTACT ? 1.0 : kReleasePitch);
  }

  // [main & active]
  int32_t update(const SbSonifyInput* in) noexcept override {
    if (!in || in->struct_size < sizeof(SbSonifyInput)) return SB_ERR_SIZE;
    if (!audio_ || !tone_) return SB_OK;
    const bool on = params_.value(TONE) != 0;
    const PullTone p = pull_tone(in->force_n, on && in->in_contact != 0, params_.value(FORCE_MIN),
                                 params_.value(FORCE_MAX), params_.value(FREQ_LOW), params_.value(FREQ_HIGH),
                                 params_.value(TONE_GAIN));
    return audio_->set_tone(tone_, p.freq_hz, p.gain);
  }

 private:
  sb::IHost* host_;
  sb::ParamTable params_;
  sb::IAudio* audio_ = nullptr;  // the host's; valid until this instance is destroyed
  uint32_t tick_ = 0, tone_ = 0;
  double last_tick_t_ = -1e9;
  bool warned_ = false;
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_SONIFIER, "contact", "Contact", "1.0.0",
                  "A soft tick on contact and release; a tone rising with the pull as the probe is drawn off the surface.",
                  sb::create_instance<Contact>);
