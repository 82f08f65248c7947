// End to end (thesis 4.4): contact.so drives the real AudioService writing a WAV through
// OpenAL Soft's wave writer. A scripted touch: contact at 0.3 s, resting contact, the
// probe pulled off with the force rising 0.2 -> 3 N over 1.2 s, off the surface, release
// at 2.1 s. The user must hear a short tick at contact and at release (the release one
// lower), and between them a tone whose pitch rises with the pull as the mapping says.
#include "sonifier_harness.h"

namespace {

using namespace sb::sonify::test;
using namespace std::chrono;

double mapped_hz(double force_n) {  // the defaults: 300 -> 1200 Hz exponentially over 0.2 -> 3 N
  return 300.0 * std::pow(4.0, std::clamp((force_n - 0.2) / 2.8, 0.0, 1.0));
}

}  // namespace

TEST(contact_e2e, ticks_at_contact_and_release_and_a_pull_tone_rising_with_force) {
  const SbPluginDescriptor* desc = load_sonifier(SB_CONTACT_PATH, "contact");
  ASSERT_NE(desc, nullptr);
  Recording rec = open_recording("sb_contact");
  TestHost host(rec.audio.get());
  auto* s = static_cast<sb::ISonifier*>(desc->create(&host));
  ASSERT_NE(s, nullptr);
  ASSERT_EQ(s->activate(), SB_OK);

  const double t_contact = 0.3, t_pull = 0.6, t_off = 1.8, t_release = 2.1, t_end = 2.4;
  double sent_contact = 0, sent_release = 0, sent_pull = 0, sent_off = 0;
  const auto t0 = Clock::now();
  bool contact_sent = false, release_sent = false;
  for (int i = 0; 0.02 * i <= t_end; ++i) {
    const double t = 0.02 * i;
    std::this_thread::sleep_until(t0 + duration_cast<Clock::duration>(duration<double>(t)));
    if (!contact_sent && t >= t_contact) {
      const SbEvent e = event(SB_EVENT_CONTACT, t, 0, 12);
      sent_contact = rec.at(Clock::now());
      ASSERT_EQ(s->on_event(&e), SB_OK);
      contact_sent = true;
    }
    if (!release_sent && t >= t_release) {
      const SbEvent e = event(SB_EVENT_RELEASE, t, 0, 12);
      sent_release = rec.at(Clock::now());
      ASSERT_EQ(s->on_event(&e), SB_OK);
      release_sent = true;
    }
    SbSonifyInput in{};
    in.struct_size = sizeof in;
    in.t_s = t;
    in.in_contact = t >= t_contact && t < t_off;
    in.force_n = t < t_contact || t >= t_off ? 0.0 : t < t_pull ? 0.1 : 0.2 + 2.8 * (t - t_pull) / (t_off - t_pull);
    if (sent_pull == 0 && t >= t_pull) sent_pull = rec.at(Clock::now());
    if (sent_off == 0 && t >= t_off) sent_off = rec.at(Clock::now());
    ASSERT_EQ(s->update(&in), SB_OK);
  }
  s->deactivate();
  std::this_thread::sleep_for(milliseconds(200));
  s->destroy();
  rec.audio->close();

  double rate = 0;
  const std::vector<float> mono = read_mono(rec.path, &rate);
  ASSERT_GT(rate, 0);
  const double win = 0.02;
  const std::vector<Burst> bursts = find_bursts(rms_envelope(mono, rate, win), win, 0.008, 0.04);
  for (const Burst& b : bursts) std::printf("burst %.3f - %.3f s\n", b.start_s, b.end_s);
  ASSERT_EQ(bursts.size(), 3u) << "tick, tone, tick in " << rec.path;

  // Ticks: short, on time, the release one lower.
  const Burst &tick_on = bursts[0], &tone = bursts[1], &tick_off = bursts[2];
  EXPECT_NEAR(tick_on.start_s, sent_contact, kWavClockSlack_s);
  EXPECT_NEAR(tick_off.start_s, sent_release, kWavClockSlack_s);
  EXPECT_LE(tick_on.end_s - tick_on.start_s, 0.08) << "a tick, not a tone";
  EXPECT_LE(tick_off.end_s - tick_off.start_s, 0.08) << "a tick, not a tone";
  const double f_on = sb::audio::test::dominant_hz(slice(mono, rate, tick_on.start_s, tick_on.end_s), rate);
  const double f_off = sb::audio::test::dominant_hz(slice(mono, rate, tick_off.start_s, tick_off.end_s), rate);
  std::printf("ticks: contact %.0f Hz at %.3f s (sent %.3f), release %.0f Hz at %.3f s (sent %.3f)\n", f_on,
              tick_on.start_s, sent_contact, f_off, tick_off.start_s, sent_release);
  EXPECT_LT(f_off, 0.85 * f_on) << "the release tick should sound lower";

  // The tone: silent while resting in contact, sounding while pulled, off when released.
  EXPECT_NEAR(tone.start_s, sent_pull, kWavClockSlack_s);
  EXPECT_NEAR(tone.end_s, sent_off, kWavClockSlack_s);
  const size_t w = 4096;  // ~85 ms at 48 kHz: the force moves < 0.2 N within it
  double previous = 0;
  for (double frac : {0.1, 0.3, 0.5, 0.7, 0.9}) {
    const size_t centre = size_t((sent_pull + frac * (sent_off - sent_pull)) * rate);
    ASSERT_LT(centre + w / 2, mono.size());
    const double f = sb::audio::test::dominant_hz({mono.begin() + (centre - w / 2), mono.begin() + (centre + w / 2)}, rate);
    const double want = mapped_hz(0.2 + 2.8 * frac);
    std::printf("  pull at %.1f of the ramp: %.1f Hz (mapping %.1f)\n", frac, f, want);
    EXPECT_NEAR(f, want, 0.1 * want) << "at " << frac << " of the pull";
    EXPECT_GT(f, previous) << "the pitch must rise with the force";
    previous = f;
  }
  EXPECT_TRUE(host.warnings.empty());
  keep_or_remove(rec.path, HasFailure());
}
