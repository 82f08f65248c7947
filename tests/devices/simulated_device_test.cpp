// The simulated device: caps, following its path, feeling forces, path files, the record.
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "path_file.h"
#include "plugin_fixture.h"

namespace {

using namespace sb;
using namespace sb::test;

struct Device {
  TestHost host;
  IDevice* dev = nullptr;
  Device() { dev = create_instance<IDevice>(SB_TEST_SIMULATED_SO, &host, SB_KIND_DEVICE); }
  ~Device() {
    if (dev) {
      dev->close();
      dev->destroy();
    }
  }
  SbDeviceState read(double t) {
    SbDeviceState s{};
    s.struct_size = sizeof s;
    EXPECT_EQ(dev->read_state(t, &s), SB_OK);
    return s;
  }
  void force(double fx, double fy, double fz) {
    SbForce f{};
    f.struct_size = sizeof f;
    f.force_n[0] = fx;
    f.force_n[1] = fy;
    f.force_n[2] = fz;
    EXPECT_EQ(dev->write_force(&f), SB_OK);
  }
};

std::string temp_file(const char* name, const char* text) {
  std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

TEST(SimulatedDevice, DeclaresOmniLikeCaps) {
  Device d;
  ASSERT_TRUE(d.dev);
  ASSERT_EQ(d.dev->open(), SB_OK);
  SbDeviceCaps c{};
  c.struct_size = sizeof c;
  ASSERT_EQ(d.dev->capabilities(&c), SB_OK);
  EXPECT_DOUBLE_EQ(c.max_force_n, 3.3);
  EXPECT_DOUBLE_EQ(c.continuous_force_n, 0.88);
  EXPECT_DOUBLE_EQ(c.servo_rate_hz, 1000);
  EXPECT_TRUE(c.flags & SB_DEVICE_FORCE_OUTPUT);
  EXPECT_FALSE(c.flags & SB_DEVICE_OWNS_SERVO_THREAD);
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(c.workspace_min_m[i], -0.1);
    EXPECT_DOUBLE_EQ(c.workspace_max_m[i], 0.1);
  }
  SbDeviceCaps small{};
  small.struct_size = 4;
  EXPECT_EQ(d.dev->capabilities(&small), SB_ERR_SIZE);
}

TEST(SimulatedDevice, FeelsTheForceItIsGivenOnlyWhenEnabled) {
  Device d;
  set_param(d.dev->parameters(), "figure", 4);  // still
  set_param(d.dev->parameters(), "centre_x_m", 0.01);
  ASSERT_EQ(d.dev->open(), SB_OK);
  EXPECT_NEAR(d.read(0).position_m[0], 0.01, 1e-12);
  d.force(1, 0, 0);  // output disabled after open(): no effect
  EXPECT_NEAR(d.read(1.0).position_m[0], 0.01, 1e-9);
  d.dev->set_output_enabled(1);
  d.force(1, 0, 0);
  // Equilibrium of the 200 N/m hand spring under 1 N: 5 mm.
  const SbDeviceState s = d.read(4.0);
  EXPECT_NEAR(s.position_m[0], 0.015, 1e-5);
  EXPECT_NEAR(s.velocity_m_per_s[0], 0.0, 1e-4);
  EXPECT_TRUE(s.flags & SB_STATE_VALID);
}

TEST(SimulatedDevice, FollowsACircle) {
  Device d;
  set_param(d.dev->parameters(), "figure", 0);
  set_param(d.dev->parameters(), "size_m", 0.03);
  set_param(d.dev->parameters(), "period_s", 4.0);
  ASSERT_EQ(d.dev->open(), SB_OK);
  const SbDeviceState a = d.read(4.0);  // one period: back at (0.03, 0, 0)
  EXPECT_NEAR(a.position_m[0], 0.03, 5e-4);
  EXPECT_NEAR(a.position_m[1], 0.0, 5e-4);
  const SbDeviceState b = d.read(5.0);  // a quarter more: (0, 0.03, 0)
  EXPECT_NEAR(b.position_m[0], 0.0, 5e-4);
  EXPECT_NEAR(b.position_m[1], 0.03, 5e-4);
}

TEST(SimulatedDevice, PathFileInterpolatesLinearly) {
  const std::string path = temp_file("sim_path_ok.csv",
                                     "# t_s,x_m,y_m,z_m\n"
                                     "0, 0, 0, 0\n"
                                     "\n"
                                     "1,0.01,0,0   # a comment\n"
                                     "2,0.01,0.02,0\n");
  Device d;
  set_string_param(d.dev->parameters(), "path", path.c_str());
  ASSERT_EQ(d.dev->open(), SB_OK) << (d.host.lines.empty() ? "" : d.host.lines[0]);
  EXPECT_NEAR(d.read(0.9).position_m[0], 0.009, 5e-4);
  const SbDeviceState s = d.read(10.0);  // after the end: holds the last point
  EXPECT_NEAR(s.position_m[0], 0.01, 1e-5);
  EXPECT_NEAR(s.position_m[1], 0.02, 1e-5);
}

TEST(SimulatedDevice, BadPathLineNamesFileLineAndReason) {
  struct Case {
    const char* text;
    const char* where;
    const char* why;
  } cases[] = {
      {"0,0,0,0\n1,abc,0,0\n", ":2:", "numbers"},
      {"# header\n0,0,0\n", ":2:", "numbers"},
      {"0,0,0,0\n1,0,0,0\n0.5,0,0,0\n", ":3:", "increase"},
      {"0,0,0,0 x\n", ":1:", "after"},
      {"# only comments\n", ":1:", "no path points"},
  };
  int i = 0;
  for (const Case& c : cases) {
    const std::string path = temp_file(("sim_path_bad" + std::to_string(i++) + ".csv").c_str(), c.text);
    Device d;
    set_string_param(d.dev->parameters(), "path", path.c_str());
    EXPECT_NE(d.dev->open(), SB_OK) << c.text;
    EXPECT_TRUE(d.host.logged(path + c.where)) << c.text;
    EXPECT_TRUE(d.host.logged(c.why)) << c.text << (d.host.lines.empty() ? "" : d.host.lines[0]);
  }
  Device missing;
  set_string_param(missing.dev->parameters(), "path", "/nonexistent/path.csv");
  EXPECT_NE(missing.dev->open(), SB_OK);
  EXPECT_TRUE(missing.host.logged("/nonexistent/path.csv"));
}

// /dev/zero as a path file spun forever (every NUL "line" was skipped as blank) and a FIFO
// blocked open(); numbers beyond a double are refused like any bad number.
TEST(SimulatedDevice, PathFilesMustBeRegularTextFilesWithFiniteNumbers) {
  const std::string fifo = ::testing::TempDir() + "sim_path.fifo";
  ::unlink(fifo.c_str());
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string zeros = temp_file("sim_path_zeros.csv", "");
  { std::ofstream(zeros, std::ios::binary) << std::string("0,0,0,0\n\0\0\0\0\n", 12); }
  const std::string huge = temp_file("sim_path_1e400.csv", "0,0,0,0\n1,1e400,0,0\n");
  const std::string digits = temp_file("sim_path_digits.csv", ("0,-" + std::string(310, '1') + ",0,0\n").c_str());
  struct Case {
    std::string path, expect;
  } cases[] = {{fifo, fifo + ": is not a regular file (a FIFO)"},
               {"/dev/zero", "/dev/zero: is not a regular file (a character device)"},
               {zeros, zeros + ":2: not a text file (a NUL byte)"},
               {huge, huge + ":2: expected 4 numbers"},
               {digits, digits + ":1: expected 4 numbers"}};
  for (const Case& c : cases) {
    Device d;
    set_string_param(d.dev->parameters(), "path", c.path.c_str());
    EXPECT_NE(d.dev->open(), SB_OK) << c.path;
    EXPECT_TRUE(d.host.logged(c.expect)) << (d.host.lines.empty() ? "(no log)" : d.host.lines[0]);
  }
  ::unlink(fifo.c_str());
  std::vector<sb::path_file::PathPoint> points;
  std::string error;
  EXPECT_FALSE(sb::path_file::parse_path_text("0,0,0,0\n1,0,0,0\n2,0,0,0\n", "p.csv", &points, &error, 2));
  EXPECT_EQ(error, "p.csv:3: more than 2 path points");
  EXPECT_TRUE(points.empty());
}

TEST(SimulatedDevice, PathButtonsColumnPressesButtonsFromItsLineToTheNext) {
  std::vector<sb::path_file::PathPoint> points;
  std::string error;
  ASSERT_TRUE(sb::path_file::parse_path_text("0,0,0,0\n1,0,0,0, 3 # grab\n2,0,0,0,0\n", "p.csv", &points, &error)) << error;
  ASSERT_EQ(points.size(), 3u);
  EXPECT_EQ(points[0].buttons, 0u);
  EXPECT_EQ(points[1].buttons, 3u);
  EXPECT_FALSE(sb::path_file::parse_path_text("0,0,0,0,256\n", "p.csv", &points, &error));
  EXPECT_EQ(error, "p.csv:1: expected the buttons as an integer 0..255 after the 4th number");
  EXPECT_FALSE(sb::path_file::parse_path_text("0,0,0,0,x\n", "p.csv", &points, &error));
  EXPECT_FALSE(sb::path_file::parse_path_text("0,0,0,0,1,2\n", "p.csv", &points, &error));
  EXPECT_EQ(error, "p.csv:1: unexpected text after the 4th number");
  // The device reports them between the times of their lines, and none before.
  const std::string file = ::testing::TempDir() + "sim_buttons.csv";
  {
    std::FILE* f = std::fopen(file.c_str(), "w");
    ASSERT_TRUE(f);
    std::fputs("0.5,0,0,0,2\n1.0,0,0,0,0\n", f);
    std::fclose(f);
  }
  Device d;
  set_string_param(d.dev->parameters(), "path", file.c_str());
  ASSERT_EQ(d.dev->open(), SB_OK);
  SbDeviceState st{};
  st.struct_size = sizeof st;
  const double times[] = {0.25, 0.5, 0.75, 1.0, 1.5};
  const uint32_t want[] = {0, 2, 2, 0, 0};
  for (int i = 0; i < 5; ++i) {
    ASSERT_EQ(d.dev->read_state(times[i], &st), SB_OK);
    EXPECT_EQ(st.buttons, want[i]) << "t = " << times[i];
  }
  std::remove(file.c_str());
}

TEST(SimulatedDevice, RecordsForcesAndWritesCsvOnClose) {
  const std::string out = ::testing::TempDir() + "sim_record.csv";
  std::remove(out.c_str());
  {
    Device d;
    set_string_param(d.dev->parameters(), "record", out.c_str());
    set_param(d.dev->parameters(), "record_capacity", 2);
    ASSERT_EQ(d.dev->open(), SB_OK);
    d.dev->set_output_enabled(1);
    d.read(0.001);
    d.force(1, 2, 3);
    d.read(0.002);
    d.force(0.5, 0, 0);
    d.force(0.25, 0, 0);  // over capacity: dropped
    auto* rec = static_cast<ISimulatedRecord*>(d.dev->query_interface(SB_SIMULATED_RECORD_V1));
    ASSERT_TRUE(rec);
    EXPECT_EQ(rec->count(), 2u);
    EXPECT_EQ(rec->dropped(), 1u);
    double t, f[3];
    ASSERT_EQ(rec->at(0, &t, f), SB_OK);
    EXPECT_DOUBLE_EQ(t, 0.001);
    EXPECT_DOUBLE_EQ(f[2], 3);
    EXPECT_NE(rec->at(2, &t, f), SB_OK);
  }  // close() writes the CSV
  std::ifstream in(out);
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(in, line)) lines.push_back(line);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0][0], '#');
  EXPECT_EQ(lines[1], "0.001,1,2,3");
  EXPECT_EQ(lines[2], "0.002,0.5,0,0");
}

}  // namespace
