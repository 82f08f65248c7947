// The simulated hand traces the scene's object (figure=trace, through the host's
// sb.object_path.v1): a scripted sticky run on the trefoil touches it from the first tick,
// passes crossings, and crossing_words speaks them, with no path file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include <audio/wav_file.h>

namespace {

TEST(simulated_trace_e2e, sticky_crossing_words_on_the_trefoil_touches_and_speaks_without_a_path_file) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "sb_simulated_trace";
  std::filesystem::create_directories(dir);
  const std::string report = (dir / "report.json").string(), wav = (dir / "words.wav").string();
  std::filesystem::remove(report);
  std::filesystem::remove(wav);
  const std::string cmd = std::string(SB_BIN) +
                          " --headless --object knot:name=3_1 --mode sticky --sonifier crossing_words"
                          " --device simulated:figure=trace,speed_m_per_s=0.15 --ticks 6000 --report " +
                          report + " --audio-out " + wav + " >" + (dir / "log.txt").string() + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(report);
  const nlohmann::json r = nlohmann::json::parse(in);
  EXPECT_GT(r.at("contact_ticks").get<int64_t>(), 0) << "the hand never touched the trefoil";
  int crossings = 0;
  for (const auto& e : r.at("events"))
    if (e.at("type") == "crossing") ++crossings;
  EXPECT_GE(crossings, 2) << "the walk passes crossings (3_1 has three, each passed twice a lap)";
  // The words are in the sound: the WAV is not silent.
  sb::audio::WavData w;
  std::string error;
  ASSERT_TRUE(sb::audio::read_wav(wav, &w, &error)) << error;
  double peak = 0;
  for (float x : w.samples) peak = std::max(peak, double(std::abs(x)));
  EXPECT_GT(peak, 0.05) << "a silent WAV: no word was spoken";
}

}  // namespace
