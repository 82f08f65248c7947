// Each plugin instance's audio view: its own tones and sounds, nobody else's.
#include "loader/host_context.h"

#include <map>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <shadowbench/host.h>

#include "core/thread_role.h"

namespace sb::loader {
namespace {

// The shared service as the host has it: global ids, and what each id was asked.
class FakeAudio final : public sb::IAudio {
 public:
  int32_t create_tone(uint32_t, double, double, uint32_t* out_id) noexcept override {
    *out_id = next_++;
    tones[*out_id] = 0;
    return SB_OK;
  }
  int32_t set_tone(uint32_t id, double, double) noexcept override {
    if (!tones.count(id)) return SB_ERR_INVALID_ARGUMENT;
    ++tones[id];
    return SB_OK;
  }
  void destroy_tone(uint32_t id) noexcept override { tones.erase(id); }
  int32_t create_sound(const float*, uint32_t, uint32_t, uint32_t* out_id) noexcept override {
    *out_id = next_++;
    plays[*out_id] = 0;
    return SB_OK;
  }
  int32_t load_sound(const char*, uint32_t* out_id) noexcept override { return create_sound(nullptr, 0, 0, out_id); }
  int32_t play_sound(uint32_t id, double, double) noexcept override {
    if (!plays.count(id)) return SB_ERR_INVALID_ARGUMENT;
    ++plays[id];
    return SB_OK;
  }
  std::map<uint32_t, int> tones, plays;  // id -> set_tone / play_sound calls

 private:
  uint32_t next_ = 1;
};

struct Two {
  HostLog log;
  ServiceTable services;
  FakeAudio audio;
  HostContext a{"son_a", log, services, "/nonexistent"};
  HostContext b{"son_b", log, services, "/nonexistent"};
  Two() {
    log.set_echo(false);
    services.set(SB_SERVICE_AUDIO, static_cast<sb::IAudio*>(&audio));
  }
  sb::IAudio* audio_of(HostContext& c) { return static_cast<sb::IAudio*>(c.query_service(SB_SERVICE_AUDIO)); }
  std::vector<std::string> lines() {
    std::vector<std::string> out;
    log.drain([&](const LogLine& l) { out.push_back(l.text); });
    return out;
  }
};

TEST(audio_view, a_sonifier_cannot_destroy_or_retune_another_ones_tone) {
  Two t;
  sb::IAudio* a = t.audio_of(t.a);
  sb::IAudio* b = t.audio_of(t.b);
  ASSERT_TRUE(a && b);
  EXPECT_NE(a, b);                  // each instance its own view
  EXPECT_EQ(a, t.audio_of(t.a));    // and the same one each time it asks
  uint32_t tone = 0;
  ASSERT_EQ(a->create_tone(SB_WAVE_SINE, 440, 0.5, &tone), SB_OK);
  // b guesses a's id (ids are small integers): refused, a's tone lives on.
  b->destroy_tone(tone);
  EXPECT_EQ(t.audio.tones.count(tone), 1u);
  EXPECT_EQ(b->set_tone(tone, 220, 1.0), SB_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(t.audio.tones[tone], 0);
  // The refusal names the caller, not the owner.
  const std::vector<std::string> lines = t.lines();
  ASSERT_FALSE(lines.empty());
  bool named_b = false;
  for (const std::string& l : lines) {
    EXPECT_EQ(l.find("[son_a]"), std::string::npos) << l;
    named_b |= l.find("[son_b] IAudio::destroy_tone: tone " + std::to_string(tone)) == 0;
  }
  EXPECT_TRUE(named_b);
  // The owner goes on as before.
  EXPECT_EQ(a->set_tone(tone, 330, 0.2), SB_OK);
  EXPECT_EQ(t.audio.tones[tone], 1);
}

TEST(audio_view, a_stale_id_is_refused_and_sounds_are_owned_too) {
  Two t;
  sb::IAudio* a = t.audio_of(t.a);
  sb::IAudio* b = t.audio_of(t.b);
  uint32_t tone = 0, sound = 0;
  ASSERT_EQ(a->create_tone(SB_WAVE_SINE, 440, 0.5, &tone), SB_OK);
  a->destroy_tone(tone);
  EXPECT_EQ(t.audio.tones.count(tone), 0u);
  EXPECT_EQ(a->set_tone(tone, 440, 0.5), SB_ERR_INVALID_ARGUMENT);  // destroyed: stale
  const float samples[4] = {0, 0.5f, -0.5f, 0};
  ASSERT_EQ(a->create_sound(samples, 4, 8000, &sound), SB_OK);
  EXPECT_EQ(b->play_sound(sound, 1.0, 1.0), SB_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(a->play_sound(sound, 1.0, 1.0), SB_OK);
  EXPECT_EQ(t.audio.plays[sound], 1);
}

// A sonifier disabled mid-tone (or one that forgets) leaves nothing sounding once the host
// lets it go; another instance's tones, and a service the host no longer offers, are left.
TEST(audio_view, the_tones_an_instance_left_are_silenced_when_it_goes) {
  Two t;
  sb::IAudio* a = t.audio_of(t.a);
  sb::IAudio* b = t.audio_of(t.b);
  uint32_t a1 = 0, a2 = 0, b1 = 0;
  ASSERT_EQ(a->create_tone(SB_WAVE_SINE, 440, 0.5, &a1), SB_OK);
  ASSERT_EQ(a->create_tone(SB_WAVE_SINE, 660, 0.5, &a2), SB_OK);
  ASSERT_EQ(b->create_tone(SB_WAVE_SINE, 220, 0.5, &b1), SB_OK);
  t.a.release_audio();
  EXPECT_EQ(t.audio.tones.count(a1), 0u);
  EXPECT_EQ(t.audio.tones.count(a2), 0u);
  EXPECT_EQ(t.audio.tones.count(b1), 1u);
  // The service was replaced (audio reopened): b's old tones belong to a service gone.
  FakeAudio other;
  t.services.set(SB_SERVICE_AUDIO, static_cast<sb::IAudio*>(&other));
  t.b.release_audio();
  EXPECT_EQ(t.audio.tones.count(b1), 1u);
}

TEST(audio_view, the_haptic_thread_gets_no_service) {
  Two t;
  void* got = &t;
  std::thread haptic([&] {
    core::this_thread_role() = core::ThreadRole::Haptic;
    got = t.a.query_service(SB_SERVICE_AUDIO);
  });
  haptic.join();
  EXPECT_EQ(got, nullptr);
  EXPECT_GE(core::haptic_refusals("IHost::query_service"), 1u);
}

}  // namespace
}  // namespace sb::loader
