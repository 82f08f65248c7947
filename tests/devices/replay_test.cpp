// The replay device and the trace recorder: a recorded session replays to the same
// bytes; speed, seek and loop; trace errors with file:line.
#include <sys/stat.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <string>

#include "plugin_fixture.h"
#include "trace.h"

namespace {

using namespace sb;
using namespace sb::test;
using sb::trace::Trace;
using sb::trace::TraceRecorder;

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}
std::string temp(const char* name) { return ::testing::TempDir() + name; }

// A session the way the servo loop runs it: read the state at t_k, send a force that
// depends on it (a spring to the origin, so the recorded forces vary and matter).
void run_session(IDevice* dev, int ticks) {
  dev->set_output_enabled(1);
  for (int k = 0; k < ticks; ++k) {
    const double t = k * 1e-3;
    SbDeviceState s{};
    s.struct_size = sizeof s;
    ASSERT_EQ(dev->read_state(t, &s), SB_OK);
    SbForce f{};
    f.struct_size = sizeof f;
    for (int i = 0; i < 3; ++i) f.force_n[i] = -20.0 * s.position_m[i] - 0.5 * s.velocity_m_per_s[i];
    ASSERT_EQ(dev->write_force(&f), SB_OK);
  }
}

// Records `ticks` of the simulated hand on a circle into path.
void record_simulated(const std::string& path, int ticks) {
  TestHost host;
  IDevice* sim = create_instance<IDevice>(SB_TEST_SIMULATED_SO, &host, SB_KIND_DEVICE);
  ASSERT_TRUE(sim);
  set_param(sim->parameters(), "period_s", 0.5);
  TraceRecorder rec(sim, "simulated", size_t(ticks));
  ASSERT_EQ(rec.open(), SB_OK);
  run_session(&rec, ticks);
  rec.close();
  std::string error;
  ASSERT_TRUE(sb::trace::write_trace(path, rec.trace(), &error)) << error;
  EXPECT_EQ(rec.dropped(), 0u);
  sim->destroy();
}

struct Player {
  TestHost host;
  IDevice* dev = nullptr;
  explicit Player(const std::string& file, double speed = 1, double seek = 0, bool loop = false) {
    dev = create_instance<IDevice>(SB_TEST_REPLAY_SO, &host, SB_KIND_DEVICE);
    if (!dev) return;
    set_string_param(dev->parameters(), "file", file.c_str());
    set_param(dev->parameters(), "speed", speed);
    set_param(dev->parameters(), "seek_s", seek);
    set_param(dev->parameters(), "loop", loop ? 1 : 0);
  }
  ~Player() {
    if (dev) {
      dev->close();
      dev->destroy();
    }
  }
  SbDeviceState at(double t) {
    SbDeviceState s{};
    s.struct_size = sizeof s;
    EXPECT_EQ(dev->read_state(t, &s), SB_OK);
    return s;
  }
};

TEST(Replay, RecordPlayRecordIsByteIdentical) {
  const std::string a = temp("replay_a.trace"), b = temp("replay_b.trace");
  record_simulated(a, 1500);
  Player p(a);
  ASSERT_TRUE(p.dev);
  TraceRecorder rec(p.dev, "simulated", 1500);
  ASSERT_EQ(rec.open(), SB_OK);
  run_session(&rec, 1500);
  rec.close();
  std::string error;
  ASSERT_TRUE(sb::trace::write_trace(b, rec.trace(), &error)) << error;
  const std::string ta = slurp(a), tb = slurp(b);
  EXPECT_GT(ta.size(), 1500u * 13);
  EXPECT_EQ(ta, tb);
  // And the trace carries what a user depends on: moving positions and nonzero forces.
  Trace t;
  ASSERT_TRUE(sb::trace::read_trace(a, &t, &error)) << error;
  ASSERT_EQ(t.rows.size(), 1500u);
  EXPECT_GT(std::fabs(t.rows[1125].position_m[0] - t.rows[0].position_m[0]), 1e-3);
  EXPECT_GT(std::fabs(t.rows[1125].force_n[0]), 1e-3);
  EXPECT_TRUE(t.has_workspace);
  EXPECT_DOUBLE_EQ(t.workspace_max_m[0], 0.1);
}

TEST(Replay, SpeedSeekAndLoopMapServoTimeOntoTraceTime) {
  const std::string a = temp("replay_c.trace");
  record_simulated(a, 1000);  // rows at 0, 1 ms, ..., 999 ms
  Trace t;
  std::string error;
  ASSERT_TRUE(sb::trace::read_trace(a, &t, &error)) << error;
  const auto& rows = t.rows;
  {
    Player p(a, 2.0);
    ASSERT_EQ(p.dev->open(), SB_OK);
    p.at(0);
    const SbDeviceState s = p.at(0.2);  // trace time 0.4 s
    EXPECT_DOUBLE_EQ(s.position_m[0], rows[400].position_m[0]);
    EXPECT_DOUBLE_EQ(s.velocity_m_per_s[1], 2.0 * rows[400].velocity_m_per_s[1]);
    EXPECT_DOUBLE_EQ(s.t_s, 0.2);  // the host's servo clock, not the trace's
  }
  {
    Player p(a, 1.0, 0.5);
    ASSERT_EQ(p.dev->open(), SB_OK);
    EXPECT_DOUBLE_EQ(p.at(0).position_m[1], rows[500].position_m[1]);
    EXPECT_DOUBLE_EQ(p.at(0.1).position_m[1], rows[600].position_m[1]);
    EXPECT_DOUBLE_EQ(p.at(5.0).position_m[1], rows[999].position_m[1]);  // holds the end
  }
  {
    Player p(a, 1.0, 0, true);
    ASSERT_EQ(p.dev->open(), SB_OK);
    p.at(0);
    // The loop's period is 1000 ticks: 1.25 s plays trace time 0.25 s.
    EXPECT_DOUBLE_EQ(p.at(1.2505).position_m[0], rows[250].position_m[0]);
    EXPECT_DOUBLE_EQ(p.at(0.9995).position_m[0], rows[999].position_m[0]);
  }
}

TEST(Replay, BadTracesNameFileLineAndReason) {
  auto write = [](const char* name, const char* text) {
    const std::string p = temp(name);
    std::ofstream(p, std::ios::binary) << text;
    return p;
  };
  const std::string hdr = std::string(sb::trace::TRACE_MAGIC) + "\n# device=x\n" + sb::trace::TRACE_COLUMNS + "\n";
  struct Case {
    std::string text;
    const char* expect;
  } cases[] = {
      {"hello\n", ":1: not a device trace"},
      {std::string(sb::trace::TRACE_MAGIC) + "\nt,x\n", ":2: expected the column header"},
      {hdr + "0,0,0,0,0,0,0,0,1,-1,0,0,0\n0.001,0,0,0,0,0,0,0,1,-1,0,0\n", ":5: expected 13 comma-separated"},
      {hdr + "0,0,0,0,0,0,0,x,1,-1,0,0,0\n", ":4: column 8: expected an unsigned integer"},
      {hdr + "0.5,0,0,0,0,0,0,0,1,-1,0,0,0\n0.1,0,0,0,0,0,0,0,1,-1,0,0,0\n", ":5: times must"},
      {hdr, ":3: no samples"},
      {hdr + "0,0,0,0,0,0,0,0,1,-1,0,0,0 junk\n", ":4: unexpected text"},
      // Beyond a double, or not finite: strtod gives inf or nan, which were replayed.
      {hdr + "0,1e400,0,0,0,0,0,0,1,-1,0,0,0\n", ":4: column 2: expected a finite number"},
      {hdr + "0,0,0,0,0,0,0,0,1,-1,-1e309,0,0\n", ":4: column 11: expected a finite number"},
      {hdr + "0,0,inf,0,0,0,0,0,1,-1,0,0,0\n", ":4: column 3: expected a finite number"},
      {hdr + "0,0,0,0,0,nan,0,0,1,-1,0,0,0\n", ":4: column 6: expected a finite number"},
      {hdr + "0,0,0,0,0,0,0," + std::string(310, '9') + ",1,-1,0,0,0\n", ":4: column 8: expected an unsigned integer"},
      {hdr + "0,0,0,0,0,0,0,0,1,-1,0,0,0\n" + std::string(3000, '0') + "\n", ":5: line longer than 2047 characters"},
  };
  int i = 0;
  for (const Case& c : cases) {
    const std::string path = write(("bad_" + std::to_string(i++) + ".trace").c_str(), c.text.c_str());
    Player p(path);
    ASSERT_TRUE(p.dev);
    EXPECT_EQ(p.dev->open(), SB_ERR_IO) << c.text;
    EXPECT_TRUE(p.host.logged(path + c.expect)) << (p.host.lines.empty() ? "(no log)" : p.host.lines.back());
  }
  Player none(temp("missing.trace"));
  EXPECT_EQ(none.dev->open(), SB_ERR_IO);
  EXPECT_TRUE(none.host.logged("missing.trace: "));
}

// A FIFO blocked open() forever, /dev/zero was read without bound; a directory is named.
TEST(Replay, OnlyRegularFilesWithinTheLimitAreRead) {
  const std::string fifo = temp("replay.fifo");
  ::unlink(fifo.c_str());
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  struct Case {
    std::string path, expect;
  } cases[] = {{fifo, fifo + ": is not a regular file (a FIFO)"},
               {"/dev/zero", "/dev/zero: is not a regular file (a character device)"},
               {::testing::TempDir(), ::testing::TempDir() + ": is a directory"}};
  for (const Case& c : cases) {
    Player p(c.path);
    EXPECT_EQ(p.dev->open(), SB_ERR_IO) << c.path;
    EXPECT_TRUE(p.host.logged(c.expect)) << (p.host.lines.empty() ? "(no log)" : p.host.lines.back());
  }
  ::unlink(fifo.c_str());
}

TEST(Replay, RowCountIsLimitedAndTheRecorderKeepsNoMore) {
  const std::string hdr = std::string(sb::trace::TRACE_MAGIC) + "\n" + sb::trace::TRACE_COLUMNS + "\n";
  const std::string row = "0,0,0,0,0,0,0,0,1,-1,0,0,0\n";
  Trace t;
  std::string error;
  EXPECT_TRUE(sb::trace::parse_trace_text(hdr + row + row, "a.trace", &t, &error, 2)) << error;
  EXPECT_FALSE(sb::trace::parse_trace_text(hdr + row + row + row, "a.trace", &t, &error, 2));
  EXPECT_EQ(error, "a.trace:5: more than 2 rows");
  EXPECT_FALSE(sb::trace::parse_trace_text(hdr + row + std::string("\0\0\n", 3), "a.trace", &t, &error));
  EXPECT_EQ(error, "a.trace:4: not a text file (a NUL byte)");
  // A recorder asked for a capacity beyond the limit (--ticks 1e12) allocated it all.
  TraceRecorder huge(nullptr, "x", size_t(1) << 40);
  EXPECT_EQ(huge.trace().rows.size(), 0u);
}

}  // namespace
