#include "audio/audio_service.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "audio/wav_file.h"
#include "core/thread_role.h"
#include "spectrum.h"

using sb::audio::AudioOptions;
using sb::audio::AudioService;

namespace {

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("sb_audio_" + std::to_string(::getpid()) + "_" + name)).string();
}

// OpenAL Soft fixes its configuration at a process's first ALC call, so tests that
// open real output must run alone in their process (ctest runs each test alone).
bool g_output_opened = false;
#define NEEDS_FRESH_PROCESS()                                                          \
  do {                                                                                 \
    if (g_output_opened) GTEST_SKIP() << "needs its own process; run it through ctest"; \
    g_output_opened = true;                                                            \
  } while (0)

std::unique_ptr<AudioService> open_silent(std::vector<std::string>* log = nullptr) {
  AudioOptions o;
  o.enabled = false;
  if (log) o.log = [log](const std::string& s) { log->push_back(s); };
  std::string err;
  auto s = AudioService::open(o, &err);
  EXPECT_TRUE(s->silent());
  EXPECT_NE(err.find("disabled"), std::string::npos) << err;
  return s;
}

}  // namespace

TEST(AudioService, silent_service_accepts_every_valid_call_and_rejects_invalid_ones) {
  auto a = open_silent();
  EXPECT_EQ(a->rate_hz(), 0u);
  uint32_t tone = 0, sound = 0;
  ASSERT_EQ(a->create_tone(SB_WAVE_SINE, 440, 0.5, &tone), SB_OK);
  EXPECT_NE(tone, 0u);
  EXPECT_EQ(a->set_tone(tone, 880, 0.2), SB_OK);
  EXPECT_EQ(a->set_tone(tone + 100, 880, 0.2), SB_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(a->set_tone(tone, NAN, 0.2), SB_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(a->set_tone(tone, -5, 0.2), SB_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(a->create_tone(7, 440, 0.5, &tone), SB_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(a->create_tone(SB_WAVE_SINE, 440, 0.5, nullptr), SB_ERR_INVALID_ARGUMENT);
  const float samples[4] = {0, 0.5f, -0.5f, 0};
  ASSERT_EQ(a->create_sound(samples, 4, 8000, &sound), SB_OK);
  EXPECT_NE(sound, tone);
  EXPECT_EQ(a->play_sound(sound, 1.0, 1.0), SB_OK);
  EXPECT_EQ(a->play_sound(sound, 1.0, 0.0), SB_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(a->play_sound(12345, 1.0, 1.0), SB_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(a->create_sound(nullptr, 4, 8000, &sound), SB_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(a->create_sound(samples, 0, 8000, &sound), SB_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(a->load_sound(nullptr, &sound), SB_ERR_INVALID_ARGUMENT);
  a->destroy_tone(tone);
  a->destroy_tone(tone);  // twice, and unknown ids: no effect
  a->destroy_tone(999);
  a->destroy_sound(sound);
  EXPECT_EQ(a->play_sound(sound, 1.0, 1.0), SB_ERR_INVALID_ARGUMENT);
  a->close();
  a->close();
  EXPECT_EQ(a->create_tone(SB_WAVE_SQUARE, 440, 0.5, &tone), SB_OK);  // still usable after close
}

// The service is [main] only: a mode's tick that found it (or any other thread) is
// refused in every build, before OpenAL or the id maps are touched.
TEST(AudioService, calls_from_the_haptic_thread_are_refused) {
  auto a = open_silent();
  uint32_t tone = 0;
  ASSERT_EQ(a->create_tone(SB_WAVE_SINE, 440, 0.5, &tone), SB_OK);
  int32_t created = SB_OK, set = SB_OK;
  uint32_t other = 0;
  std::thread haptic([&] {
    sb::core::this_thread_role() = sb::core::ThreadRole::Haptic;
    created = a->create_tone(SB_WAVE_SINE, 220, 0.5, &other);
    set = a->set_tone(tone, 880, 0.1);
    a->destroy_tone(tone);
  });
  haptic.join();
  EXPECT_EQ(created, SB_ERR_STATE);
  EXPECT_EQ(other, 0u);
  EXPECT_EQ(set, SB_ERR_STATE);
  EXPECT_GE(sb::core::haptic_refusals("IAudio::create_tone"), 1u);
  EXPECT_GE(sb::core::haptic_refusals("IAudio::destroy_tone"), 1u);
  EXPECT_EQ(a->set_tone(tone, 880, 0.1), SB_OK);  // the tone was not destroyed
}

TEST(AudioService, bad_wav_file_error_names_the_file_and_the_reason) {
  std::vector<std::string> log;
  auto a = open_silent(&log);
  uint32_t id = 0;
  EXPECT_EQ(a->load_sound("/nonexistent/dir/boom.wav", &id), SB_ERR_IO);
  EXPECT_NE(a->last_error().find("/nonexistent/dir/boom.wav"), std::string::npos) << a->last_error();
  EXPECT_NE(a->last_error().find("No such file"), std::string::npos) << a->last_error();

  const std::string junk = temp_path("junk.wav");
  std::ofstream(junk) << "this is not audio";
  EXPECT_EQ(a->load_sound(junk.c_str(), &id), SB_ERR_IO);
  EXPECT_EQ(a->last_error(), junk + ": not a RIFF/WAVE file");
  ASSERT_EQ(log.size(), 2u);  // the host's log sees the same sentence
  EXPECT_EQ(log.back(), a->last_error());
  std::filesystem::remove(junk);
}

TEST(AudioService, load_sound_resolves_relative_paths_against_the_assets_folder) {
  const std::filesystem::path dir = temp_path("assets");
  std::filesystem::create_directories(dir / "sounds");
  const float x[3] = {0.1f, 0.2f, 0.3f};
  std::string err;
  ASSERT_TRUE(sb::audio::write_wav_mono16((dir / "sounds" / "tick.wav").string(), x, 3, 8000, &err)) << err;
  AudioOptions o;
  o.enabled = false;
  o.assets_dir = dir.string();
  auto a = AudioService::open(o, &err);
  uint32_t id = 0;
  EXPECT_EQ(a->load_sound("sounds/tick.wav", &id), SB_OK) << a->last_error();
  EXPECT_EQ(a->play_sound(id, 0.5, 1.0), SB_OK);
  std::filesystem::remove_all(dir);
}

TEST(AudioService, unwritable_wav_path_gives_a_silent_service_and_says_why) {
  NEEDS_FRESH_PROCESS();
  AudioOptions o;
  o.wav_out = "/nonexistent/dir/out.wav";
  std::string err;
  auto a = AudioService::open(o, &err);
  EXPECT_TRUE(a->silent());
  EXPECT_NE(err.find("/nonexistent/dir/out.wav"), std::string::npos) << err;
  uint32_t tone = 0;
  EXPECT_EQ(a->create_tone(SB_WAVE_SINE, 440, 0.5, &tone), SB_OK);
  EXPECT_EQ(a->set_tone(tone, 500, 0.5), SB_OK);
}

TEST(AudioService, wav_output_holds_the_tone_for_the_time_the_service_was_open) {
  NEEDS_FRESH_PROCESS();
  AudioOptions o;
  o.wav_out = temp_path("tone.wav");
  std::string err;
  auto a = AudioService::open(o, &err);
  ASSERT_FALSE(a->silent()) << err;
  EXPECT_TRUE(err.empty()) << err;
  ASSERT_GT(a->rate_hz(), 0u);
  uint32_t tone = 0, sound = 0;
  ASSERT_EQ(a->create_tone(SB_WAVE_SINE, 440, 0.4, &tone), SB_OK);
  std::vector<float> click(200, 0.0f);
  click[0] = 1.0f;
  ASSERT_EQ(a->create_sound(click.data(), uint32_t(click.size()), 44100, &sound), SB_OK);
  for (int i = 0; i < 20; ++i) ASSERT_EQ(a->play_sound(sound, 0.1, 1.0), SB_OK);  // more than the pool
  const auto t0 = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  const double held_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const uint32_t rate = a->rate_hz();
  a->close();
  EXPECT_TRUE(a->silent());
  EXPECT_EQ(a->set_tone(tone, 500, 0.1), SB_OK);  // ids outlive the device, silently
  EXPECT_EQ(a->play_sound(sound, 0.1, 1.0), SB_OK);

  sb::audio::WavData w;
  ASSERT_TRUE(sb::audio::read_wav(o.wav_out, &w, &err)) << err;
  EXPECT_EQ(w.rate_hz, rate);
  // Plain PCM, not the wave writer's WAVE_FORMAT_EXTENSIBLE (0xFFFE) that strict readers refuse.
  EXPECT_TRUE(a->wav_written()) << a->last_error();
  EXPECT_EQ(w.format_tag, 1u);
  EXPECT_EQ(w.bits_per_sample, 16u);
  const double seconds = double(w.frames()) / w.rate_hz;
  // The wave writer renders in real time: the file is as long as the service was open.
  EXPECT_NEAR(seconds, held_s, 0.15);
  std::vector<float> mono(w.frames());
  for (size_t i = 0; i < mono.size(); ++i) mono[i] = w.mono(i);
  const std::vector<float> mid(mono.begin() + mono.size() / 4, mono.begin() + 3 * mono.size() / 4);
  EXPECT_NEAR(sb::audio::test::dominant_hz(mid, w.rate_hz), 440.0, 440.0 * 0.01);
  EXPECT_GT(sb::audio::test::rms(mid), 0.05);
  std::filesystem::remove(o.wav_out);
}

TEST(AudioService, a_second_open_cannot_switch_the_wav_file) {
  NEEDS_FRESH_PROCESS();
  AudioOptions first;
  first.wav_out = temp_path("first.wav");
  std::string err;
  auto a = AudioService::open(first, &err);
  ASSERT_FALSE(a->silent()) << err;
  auto busy = AudioService::open(first, &err);  // one current context per process
  EXPECT_TRUE(busy->silent());
  EXPECT_NE(err.find("another audio service is open"), std::string::npos) << err;
  a->close();

  AudioOptions second;
  second.wav_out = temp_path("second.wav");
  auto b = AudioService::open(second, &err);
  EXPECT_TRUE(b->silent());
  EXPECT_NE(err.find("once per process"), std::string::npos) << err;
  EXPECT_NE(err.find(second.wav_out), std::string::npos) << err;

  auto again = AudioService::open(first, &err);  // the same file again is fine
  EXPECT_FALSE(again->silent()) << err;
  again->close();
  std::filesystem::remove(first.wav_out);
}
