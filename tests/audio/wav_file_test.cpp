#include "audio/wav_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <sys/stat.h>
#include <unistd.h>

using sb::audio::parse_wav;
using sb::audio::read_wav;
using sb::audio::WavData;

namespace {

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("sb_wav_" + std::to_string(::getpid()) + "_" + name)).string();
}

// A minimal header with the given fmt fields and data bytes.
std::vector<uint8_t> wav_image(uint16_t tag, uint16_t channels, uint32_t rate, uint16_t bits,
                               const std::vector<uint8_t>& data) {
  std::vector<uint8_t> b;
  auto p16 = [&](uint32_t v) { b.push_back(uint8_t(v)); b.push_back(uint8_t(v >> 8)); };
  auto p32 = [&](uint32_t v) { p16(v & 0xFFFF); p16(v >> 16); };
  auto tag4 = [&](const char* t) { b.insert(b.end(), t, t + 4); };
  const uint16_t align = uint16_t(channels * bits / 8);
  tag4("RIFF"); p32(uint32_t(36 + data.size())); tag4("WAVE");
  tag4("fmt "); p32(16); p16(tag); p16(channels); p32(rate); p32(rate * align); p16(align); p16(bits);
  tag4("data"); p32(uint32_t(data.size()));
  b.insert(b.end(), data.begin(), data.end());
  return b;
}

}  // namespace

TEST(read_wav, mono16_round_trip_within_one_lsb) {
  std::vector<float> x(1000);
  for (size_t i = 0; i < x.size(); ++i) x[i] = float(0.9 * std::sin(0.05 * double(i)));
  const std::string path = temp_path("rt.wav");
  std::string err;
  ASSERT_TRUE(sb::audio::write_wav_mono16(path, x.data(), x.size(), 22050, &err)) << err;
  WavData w;
  ASSERT_TRUE(read_wav(path, &w, &err)) << err;
  EXPECT_EQ(w.rate_hz, 22050u);
  EXPECT_EQ(w.channels, 1u);
  ASSERT_EQ(w.frames(), x.size());
  for (size_t i = 0; i < x.size(); ++i) EXPECT_NEAR(w.samples[i], x[i], 2.0 / 32768);
  std::filesystem::remove(path);
}

// The header fields as a strict reader (Python's wave) checks them: plain PCM, 16 bits.
void expect_plain_pcm16_header(const std::string& path, uint16_t channels, uint32_t rate) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  ASSERT_NE(f, nullptr) << path;
  uint8_t h[44] = {};
  const size_t got = std::fread(h, 1, sizeof h, f);
  std::fclose(f);
  ASSERT_EQ(got, sizeof h) << path;
  auto u16 = [&](int at) { return uint32_t(h[at] | h[at + 1] << 8); };
  auto u32 = [&](int at) { return u16(at) | u16(at + 2) << 16; };
  EXPECT_EQ(std::memcmp(h, "RIFF", 4), 0);
  EXPECT_EQ(std::memcmp(h + 8, "WAVEfmt ", 8), 0);
  EXPECT_EQ(u32(16), 16u) << "fmt chunk size";
  EXPECT_EQ(u16(20), 1u) << "format tag (1 = PCM; 0xFFFE = extensible)";
  EXPECT_EQ(u16(22), channels);
  EXPECT_EQ(u32(24), rate);
  EXPECT_EQ(u32(28), rate * channels * 2) << "byte rate";
  EXPECT_EQ(u16(32), channels * 2) << "block align";
  EXPECT_EQ(u16(34), 16u) << "bits per sample";
  EXPECT_EQ(std::memcmp(h + 36, "data", 4), 0);
}

TEST(write_wav_pcm16, writes_plain_pcm_and_rewrites_an_extensible_file_sample_for_sample) {
  // An extensible 16-bit stereo image, as OpenAL Soft's wave writer makes them.
  std::vector<uint8_t> b;
  auto p16 = [&](uint32_t v) { b.push_back(uint8_t(v)); b.push_back(uint8_t(v >> 8)); };
  auto p32 = [&](uint32_t v) { p16(v & 0xFFFF); p16(v >> 16); };
  auto tag4 = [&](const char* t) { b.insert(b.end(), t, t + 4); };
  const std::vector<int16_t> pcm = {0, 1, -1, 32767, -32768, 1234, -4321, 77};
  tag4("RIFF"); p32(uint32_t(60 + pcm.size() * 2)); tag4("WAVE");
  tag4("fmt "); p32(40); p16(0xFFFE); p16(2); p32(44100); p32(44100 * 4); p16(4); p16(16);
  p16(22); p16(16); p32(3);  // cbSize, valid bits, channel mask
  p16(1); p16(0); p32(0x00100000); p32(0xAA000080); p32(0x719B3800);  // KSDATAFORMAT_SUBTYPE_PCM
  tag4("data"); p32(uint32_t(pcm.size() * 2));
  for (int16_t v : pcm) p16(uint16_t(v));
  const std::string path = temp_path("ext.wav");
  {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    std::fwrite(b.data(), 1, b.size(), f);
    std::fclose(f);
  }
  WavData before;
  std::string err;
  ASSERT_TRUE(read_wav(path, &before, &err)) << err;
  EXPECT_EQ(before.format_tag, 0xFFFE);
  ASSERT_TRUE(sb::audio::rewrite_wav_as_pcm16(path, &err)) << err;
  expect_plain_pcm16_header(path, 2, 44100);
  WavData after;
  ASSERT_TRUE(read_wav(path, &after, &err)) << err;
  EXPECT_EQ(after.format_tag, 1);
  EXPECT_EQ(after.channels, 2u);
  EXPECT_EQ(after.samples, before.samples);  // exact: the same 16-bit values
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp" + std::to_string(::getpid())));

  const std::vector<float> mono = {0.0f, 0.5f, -0.5f, 2.0f, NAN};
  ASSERT_TRUE(sb::audio::write_wav_mono16(path, mono.data(), mono.size(), 8000, &err)) << err;
  expect_plain_pcm16_header(path, 1, 8000);
  ASSERT_TRUE(read_wav(path, &after, &err)) << err;
  EXPECT_EQ(after.samples, (std::vector<float>{0.0f, 0.5f, -0.5f, 32767 / 32768.0f, 0.0f}));  // clamped; NaN is 0
  EXPECT_FALSE(sb::audio::write_wav_pcm16(path, mono.data(), mono.size(), 2, 8000, &err));  // 5 samples, 2 channels
  EXPECT_NE(err.find("bad WAV layout"), std::string::npos) << err;
  std::filesystem::remove(path);
}

TEST(read_wav, missing_file_names_the_file_and_the_reason) {
  WavData w;
  std::string err;
  EXPECT_FALSE(read_wav("/nonexistent/dir/sound.wav", &w, &err));
  EXPECT_NE(err.find("/nonexistent/dir/sound.wav"), std::string::npos) << err;
  EXPECT_NE(err.find("No such file"), std::string::npos) << err;
}

// A sound a plugin asks to load may name anything: /dev/zero was read until memory ran
// out, a FIFO would block the main thread for good.
TEST(read_wav, only_regular_files_within_the_limit_are_read) {
  WavData w;
  std::string err;
  EXPECT_FALSE(read_wav("/dev/zero", &w, &err, sb::audio::SOUND_MAX_BYTES));
  EXPECT_NE(err.find("/dev/zero: is not a regular file"), std::string::npos) << err;
  const std::string fifo = temp_path("fifo.wav");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_FALSE(read_wav(fifo, &w, &err));
  EXPECT_NE(err.find("is not a regular file (a FIFO)"), std::string::npos) << err;
  std::remove(fifo.c_str());
  EXPECT_FALSE(read_wav(std::filesystem::temp_directory_path().string(), &w, &err));
  EXPECT_NE(err.find("is a directory"), std::string::npos) << err;
  // A real file one byte over the limit is refused, with the limit in the message.
  const std::vector<uint8_t> img = wav_image(1, 1, 8000, 16, std::vector<uint8_t>(64, 0));
  const std::string path = temp_path("big.wav");
  std::FILE* f = std::fopen(path.c_str(), "wb");
  ASSERT_TRUE(f);
  std::fwrite(img.data(), 1, img.size(), f);
  std::fclose(f);
  EXPECT_FALSE(read_wav(path, &w, &err, img.size() - 1));
  EXPECT_NE(err.find("over the limit"), std::string::npos) << err;
  EXPECT_TRUE(read_wav(path, &w, &err, img.size())) << err;
  std::remove(path.c_str());
}

TEST(parse_wav, rejects_what_it_cannot_read_with_a_reason) {
  struct Case {
    std::vector<uint8_t> bytes;
    const char* reason;
  };
  const std::vector<uint8_t> two = {0, 0, 0, 0};
  std::vector<uint8_t> no_data = wav_image(1, 1, 8000, 16, {});
  no_data.resize(36);  // cut before the data chunk
  const Case cases[] = {
      {{'h', 'e', 'l', 'l', 'o'}, "not a RIFF/WAVE file"},
      {wav_image(2, 1, 8000, 4, two), "unsupported format tag 2"},
      {wav_image(1, 1, 8000, 12, two), "unsupported sample size 12 bits"},
      {wav_image(3, 1, 8000, 64, std::vector<uint8_t>(8)), "unsupported sample size 64 bits for float"},
      {wav_image(1, 0, 8000, 16, two), "zero channels"},
      {no_data, "no 'data' chunk"},
  };
  for (const Case& c : cases) {
    WavData w;
    std::string err;
    EXPECT_FALSE(parse_wav(c.bytes.data(), c.bytes.size(), "x.wav", &w, &err)) << c.reason;
    EXPECT_EQ(err.rfind("x.wav: ", 0), 0u) << err;
    EXPECT_NE(err.find(c.reason), std::string::npos) << err;
  }
}

TEST(parse_wav, reads_float_8_and_24_bit_and_clamps_an_unfinalised_size) {
  const float f = 0.5f;
  std::vector<uint8_t> fl(4);
  std::memcpy(fl.data(), &f, 4);
  WavData w;
  std::string err;
  auto img = wav_image(3, 1, 48000, 32, fl);
  ASSERT_TRUE(parse_wav(img.data(), img.size(), "f.wav", &w, &err)) << err;
  EXPECT_TRUE(w.is_float);
  EXPECT_FLOAT_EQ(w.samples.at(0), 0.5f);
  img = wav_image(1, 2, 8000, 8, {192, 64});
  ASSERT_TRUE(parse_wav(img.data(), img.size(), "u8.wav", &w, &err)) << err;
  EXPECT_FLOAT_EQ(w.samples.at(0), 0.5f);
  EXPECT_FLOAT_EQ(w.samples.at(1), -0.5f);
  EXPECT_FLOAT_EQ(w.mono(0), 0.0f);
  img = wav_image(1, 1, 8000, 24, {0x00, 0x00, 0xC0});
  ASSERT_TRUE(parse_wav(img.data(), img.size(), "s24.wav", &w, &err)) << err;
  EXPECT_FLOAT_EQ(w.samples.at(0), -0.5f);
  // A writer that never finalised its header claims more data than the file holds.
  img = wav_image(1, 1, 8000, 16, {0x00, 0x40, 0x00, 0x40});
  img[40] = 0xFF, img[41] = 0xFF, img[42] = 0xFF, img[43] = 0x7F;
  ASSERT_TRUE(parse_wav(img.data(), img.size(), "open.wav", &w, &err)) << err;
  EXPECT_EQ(w.frames(), 2u);
}
