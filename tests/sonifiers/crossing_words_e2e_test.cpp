// End to end (thesis 3.3.3.2, 4.4): crossing_words.so drives the real AudioService writing
// a WAV through OpenAL Soft's wave writer while a scripted traversal of the trefoil passes
// its crossings in Gauss-code order ("-1 2 -3 1 -2 3": under, over, under, over, under,
// over) every 0.8 s in real time. With eyes closed the user must hear one word at each
// crossing, at its time, and tell over from under: a burst per event near its time
// (kWavClockSlack_s), and the bursts of "over" and "under" spectrally apart as the two
// files are.
#include "sonifier_harness.h"

namespace {

using namespace sb::sonify::test;
using namespace std::chrono;

struct Word {
  double length_s, centroid_hz;
};

Word measure_asset(const char* name) {
  double rate = 0;
  const std::vector<float> x = read_mono(std::string(SB_ASSETS) + "/sounds/" + name, &rate);
  return {x.size() / rate, spectral_centroid(x, rate)};
}

}  // namespace

TEST(crossing_words_e2e, trefoil_traversal_gives_a_word_burst_at_each_crossing_and_the_right_word) {
  const SbPluginDescriptor* desc = load_sonifier(SB_CROSSING_WORDS_PATH, "crossing_words");
  ASSERT_NE(desc, nullptr);
  const Word over = measure_asset("over.wav"), under = measure_asset("under.wav");
  std::printf("assets: over %.3f s centroid %.0f Hz, under %.3f s centroid %.0f Hz\n", over.length_s,
              over.centroid_hz, under.length_s, under.centroid_hz);

  Recording rec = open_recording("sb_crossing_words");
  TestHost host(rec.audio.get());
  auto* s = static_cast<sb::ISonifier*>(desc->create(&host));
  ASSERT_NE(s, nullptr);
  ASSERT_EQ(s->activate(), SB_OK);

  // The trefoil's Gauss code -1 2 -3 1 -2 3; the mode's crossing indices are 0-based.
  const int code[6] = {-1, 2, -3, 1, -2, 3};
  // 0.8 s apart: a stalled wave writer (a loaded CI machine) once delayed one word by 0.14 s,
  // leaving less than find_bursts' 80 ms merge gap before the next at 0.5 s.
  const double spacing_s = 0.8, lead_s = 0.3;
  std::vector<double> sent_s;  // recording time at which each event reached the sonifier
  const auto t0 = Clock::now();
  for (int i = 0; i < 6; ++i) {
    std::this_thread::sleep_until(t0 + duration_cast<Clock::duration>(duration<double>(lead_s + spacing_s * i)));
    const SbEvent e = event(SB_EVENT_CROSSING, lead_s + spacing_s * i, std::abs(code[i]) - 1, code[i] > 0 ? 1 : 0);
    sent_s.push_back(rec.at(Clock::now()));
    ASSERT_EQ(s->on_event(&e), SB_OK);
  }
  std::this_thread::sleep_for(milliseconds(600));  // the last word and some silence
  s->deactivate();
  s->destroy();
  rec.audio->close();

  double rate = 0;
  const std::vector<float> mono = read_mono(rec.path, &rate);
  ASSERT_GT(rate, 0);
  const double win = 0.02;
  const std::vector<Burst> bursts = find_bursts(rms_envelope(mono, rate, win), win, 0.008);  // -42 dBFS: the /v/ of "over" dips to ~0.015
  for (const Burst& b : bursts) std::printf("burst %.3f - %.3f s\n", b.start_s, b.end_s);
  ASSERT_EQ(bursts.size(), 6u) << "one word per crossing in " << rec.path;

  std::vector<double> over_c, under_c;  // burst centroids [Hz] by the word expected
  for (int i = 0; i < 6; ++i) {
    const Burst& b = bursts[size_t(i)];
    const bool is_over = code[i] > 0;
    const double c = spectral_centroid(slice(mono, rate, b.start_s, b.end_s), rate);
    std::printf("event %d (%s) sent at %.3f s: onset %.3f s (%+.0f ms), %.3f s long, centroid %.0f Hz\n", i,
                is_over ? "over" : "under", sent_s[size_t(i)], b.start_s, 1000 * (b.start_s - sent_s[size_t(i)]),
                b.end_s - b.start_s, c);
    EXPECT_NEAR(b.start_s, sent_s[size_t(i)], kWavClockSlack_s) << "event " << i;
    EXPECT_NEAR(b.end_s - b.start_s, is_over ? over.length_s : under.length_s, 0.08) << "event " << i;
    (is_over ? over_c : under_c).push_back(c);
  }
  // The recording's spectra sit a little above the files' (the mixer's resampling), so
  // the words are told apart relatively: every "under" burst on the side of every "over"
  // burst that under.wav is of over.wav, the two groups apart by at least 10%.
  ASSERT_GT(std::abs(under.centroid_hz - over.centroid_hz), 0.2 * over.centroid_hz) << "the assets are too alike";
  const bool under_brighter = under.centroid_hz > over.centroid_hz;
  const auto [o_lo, o_hi] = std::minmax_element(over_c.begin(), over_c.end());
  const auto [u_lo, u_hi] = std::minmax_element(under_c.begin(), under_c.end());
  if (under_brighter) {
    EXPECT_GT(*u_lo, 1.1 * *o_hi) << "an \"under\" burst sounds like \"over\"";
  } else {
    EXPECT_GT(*o_lo, 1.1 * *u_hi) << "an \"over\" burst sounds like \"under\"";
  }
  EXPECT_TRUE(host.warnings.empty());
  keep_or_remove(rec.path, HasFailure());
}
