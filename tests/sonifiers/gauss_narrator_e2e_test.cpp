// End to end (thesis 6.3, 4.4): gauss_narrator.so with speak_numbers on, through the real
// AudioService writing a WAV. Walking the trefoil (-1 2 -3 1 -2 3, then -1 again) every
// 0.8 s, an eyes-closed user hears each crossing's number at its time and "done" when the
// code closes, while the status-bar text reads the code.
#include "sonifier_harness.h"

#include <shadowbench/sonifier_text.h>

namespace {

using namespace sb::sonify::test;
using namespace std::chrono;

double asset_length_s(const std::string& rel) {
  double rate = 0;
  const std::vector<float> x = read_mono(std::string(SB_ASSETS) + "/" + rel, &rate);
  return x.size() / rate;
}

}  // namespace

TEST(gauss_narrator_e2e, speaks_each_crossing_number_at_its_time_and_done_when_the_code_closes) {
  const SbPluginDescriptor* desc = load_sonifier(SB_GAUSS_NARRATOR_PATH, "gauss_narrator");
  ASSERT_NE(desc, nullptr);
  Recording rec = open_recording("sb_gauss_narrator");
  TestHost host(rec.audio.get());
  auto* s = static_cast<sb::ISonifier*>(desc->create(&host));
  ASSERT_NE(s, nullptr);
  ASSERT_EQ(set_param(s, "speak_numbers", 1), SB_OK);
  auto* text = static_cast<sb::ISonifierText*>(s->query_interface(SB_INTERFACE_SONIFIER_TEXT));
  ASSERT_NE(text, nullptr);
  ASSERT_EQ(s->activate(), SB_OK);

  const int walk[7] = {-1, 2, -3, 1, -2, 3, -1};
  // 0.8 s apart: at 0.5 s a stalled wave writer (a loaded CI machine) can delay a word
  // into the next one's 80 ms merge gap (seen with crossing_words).
  const double spacing_s = 0.8, lead_s = 0.3;
  std::vector<double> sent_s;
  const auto t0 = Clock::now();
  for (int i = 0; i < 7; ++i) {
    std::this_thread::sleep_until(t0 + duration_cast<Clock::duration>(duration<double>(lead_s + spacing_s * i)));
    const SbEvent e = event(SB_EVENT_CROSSING, lead_s + spacing_s * i, std::abs(walk[i]) + 9, walk[i] > 0 ? 1 : 0);
    sent_s.push_back(rec.at(Clock::now()));
    ASSERT_EQ(s->on_event(&e), SB_OK);
    if (i == 5) {
      EXPECT_STREQ(text->text(), "U1 O2 U3 O1 U2 O3 | -1 2 -3 1 -2 3");
    }
  }
  EXPECT_STREQ(text->text(), "U1 O2 U3 O1 U2 O3 | -1 2 -3 1 -2 3 (closed)");
  std::this_thread::sleep_for(milliseconds(500));
  s->deactivate();
  s->destroy();
  rec.audio->close();

  double rate = 0;
  const std::vector<float> mono = read_mono(rec.path, &rate);
  ASSERT_GT(rate, 0);
  const double win = 0.02;
  const std::vector<Burst> bursts = find_bursts(rms_envelope(mono, rate, win), win, 0.008);
  for (const Burst& b : bursts) std::printf("burst %.3f - %.3f s\n", b.start_s, b.end_s);
  ASSERT_EQ(bursts.size(), 7u) << "six numbers and \"done\" in " << rec.path;
  for (int i = 0; i < 7; ++i) {
    const std::string file = i == 6 ? "sounds/done.wav" : "sounds/numbers/" + std::to_string(std::abs(walk[i])) + ".wav";
    const Burst& b = bursts[size_t(i)];
    EXPECT_NEAR(b.start_s, sent_s[size_t(i)], kWavClockSlack_s) << "crossing " << i;
    EXPECT_NEAR(b.end_s - b.start_s, asset_length_s(file), 0.08) << "crossing " << i << " should say " << file;
  }
  EXPECT_TRUE(host.warnings.empty());
  keep_or_remove(rec.path, HasFailure());
}
