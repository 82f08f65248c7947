// Sonifier plugins: map events and continuous values to sound through the host's audio.
#pragma once

#include "abi.h"
#include "events.h"
#include "params.h"

#define SB_INTERFACE_SONIFIER "sb.sonifier.v1"

extern "C" {

enum SbWaveform : uint32_t { SB_WAVE_SINE = 0, SB_WAVE_TRIANGLE = 1, SB_WAVE_SQUARE = 2 };

// Continuous values, once per control step (each frame, or each scripted step).
struct SbSonifyInput {
  uint32_t struct_size;
  double t_s;           // servo time [s]
  double position[3];   // probe in shadow space [su]
  double depth_w;       // 4D depth w of the scene point nearest the probe in shadow space [su]
  double depth_z;       // its 3D depth z [su]
  double depth_min;     // range of w over the scene, for normalising
  double depth_max;
  double force_n;       // magnitude of the filtered force [N]
  uint32_t in_contact;  // 1 while the probe is in contact (0 when the mode reports none)
};
#define SB_SONIFY_INPUT_SIZE_1_0 88u

}  // extern "C"

namespace sb {

// Audio service (SB_SERVICE_AUDIO), owned by the host on OpenAL Soft. All methods
// [main]; ids are the host's and become invalid when the sonifier is destroyed.
class IAudio {
 public:
  // A looping tone; starts silent when gain is 0.
  virtual int32_t create_tone(uint32_t waveform, double freq_hz, double gain, uint32_t* out_id) noexcept = 0;
  // Glides to the new frequency and gain within a few milliseconds (no clicks).
  virtual int32_t set_tone(uint32_t id, double freq_hz, double gain) noexcept = 0;
  virtual void destroy_tone(uint32_t id) noexcept = 0;
  // A one-shot sound from mono float samples in [-1, 1]; samples are copied.
  virtual int32_t create_sound(const float* samples, uint32_t count, uint32_t rate_hz, uint32_t* out_id) noexcept = 0;
  // A one-shot sound from a WAV file (path absolute or relative to the assets folder).
  virtual int32_t load_sound(const char* path, uint32_t* out_id) noexcept = 0;
  // Plays it once, overlapping earlier plays; pitch 1 is the recorded speed.
  virtual int32_t play_sound(uint32_t id, double gain, double pitch) noexcept = 0;

 protected:
  ~IAudio() = default;
};

// ABI 1.1, optional: a sonifier that wants to know which item an event is about returns
// this from query_interface(SB_SONIFIER_ITEM_EVENTS); the host then calls on_item_event
// instead of on_event for every event. A 1.0 host never asks.
#define SB_SONIFIER_ITEM_EVENTS "sb.sonifier_item_events.v1"
class ISonifierItemEvents {
 public:
  // [main & active] As ISonifier::on_event, with the id of the item the event is about
  // (SbShadowItem::item_id, the mode's SbTickOutput::event_item_id), or 0 when none.
  virtual int32_t on_item_event(const SbEvent* event, uint64_t item_id) noexcept = 0;

 protected:
  ~ISonifierItemEvents() = default;
};

// Lifetime: create -> (activate -> (on_event | update)* -> deactivate)* -> destroy.
class ISonifier {
 public:
  // [main & !active]
  virtual void destroy() noexcept = 0;
  // [main]
  virtual void* query_interface(const char* id) noexcept = 0;
  // [main]
  virtual IParameters* parameters() noexcept = 0;
  // [main & !active] The audio service is available from here on.
  virtual int32_t activate() noexcept = 0;
  // [main & active] Silences and frees what it created.
  virtual void deactivate() noexcept = 0;
  // [main & active] Events in time order, drained from the haptic thread each step.
  virtual int32_t on_event(const SbEvent* event) noexcept = 0;
  // [main & active] Continuous values, once per control step.
  virtual int32_t update(const SbSonifyInput* in) noexcept = 0;

 protected:
  ~ISonifier() = default;
};

}  // namespace sb
