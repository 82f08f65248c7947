// The shadowbench binary failing safe: a disabled mode stops pushing at once, and a crash
// (fatal signal, an exception escaping a plugin) zeroes the device before the process
// dies. The simulated device's last_force_file is a shared mapping: it still holds the
// last force the device rendered after the host is gone.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>


#include <nlohmann/json.hpp>

#include "simulated_record.h"

namespace {
namespace fs = std::filesystem;

struct RunResult {
  int status = -1;  // as waitpid reports it (through the shell)
  std::string output;
  bool exited_ok() const { return WIFEXITED(status) && WEXITSTATUS(status) == 0; }
};

// env: assignments put before the command (e.g. "ASAN_OPTIONS=...").
RunResult run_shadowbench(const std::string& args, const std::string& env = "") {
  const std::string cmd = (env.empty() ? "" : env + " ") + std::string(SB_BIN) + " --plugin-dir " +
                          SB_FIXTURE_MODES_DIR + " --plugin-dir " + SB_FIXTURE_SONIFIERS_DIR + " --plugin-dir " +
                          SB_FIXTURE_DEVICES_DIR + " " + args + " 2>&1";
  RunResult r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  r.status = pclose(p);
  return r;
}

class FailSafe : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("sb_failsafe_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

// The simulated device's record CSV: one force per write, in order.
std::vector<std::array<double, 3>> read_forces(const std::string& file) {
  std::vector<std::array<double, 3>> out;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::array<double, 3> f{};
    double t = 0;
    if (std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf", &t, &f[0], &f[1], &f[2]) == 4) out.push_back(f);
  }
  return out;
}

double length(const std::array<double, 3>& f) { return std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]); }

struct LastForce {
  uint64_t magic = 0, writes = 0, emergency_stopped = 0;
  double t_s = 0, force_n[3] = {0, 0, 0};
  double length() const { return std::sqrt(force_n[0] * force_n[0] + force_n[1] * force_n[1] + force_n[2] * force_n[2]); }
};

// Read as plain bytes, as any other process would.
LastForce read_last_force(const std::string& file) {
  LastForce lf;
  std::ifstream in(file, std::ios::binary);
  uint64_t w[7] = {};
  in.read(reinterpret_cast<char*>(w), sizeof w);
  if (in.gcount() != std::streamsize(sizeof w)) return lf;
  lf.magic = w[0];
  lf.writes = w[1];
  lf.emergency_stopped = w[2];
  std::memcpy(&lf.t_s, &w[3], 8);
  std::memcpy(lf.force_n, &w[4], 24);
  return lf;
}

TEST_F(FailSafe, a_mode_disabled_in_frame_stops_pushing_within_one_tick) {
  // 3000 ticks, a frame every 17 (1000 Hz / 60): frame 150 comes after tick 2550, when the
  // force has ramped in to 1.5 N; it throws, and the very next tick must be at zero. The
  // budget is wide: on a loaded machine a preempted tick overruns and is zeroed too, which
  // is right but not what this test is about.
  const RunResult r = run_shadowbench(
      "--headless --object flat_torus --ticks 3000 --tick-budget-us 1000000 --no-sonifier --report " + path("r.json") +
      " --device simulated:figure=still,record=" + path("forces.csv") + " --mode test_misbehave:frame_throws_at=150");
  ASSERT_TRUE(r.exited_ok()) << r.output;
  EXPECT_NE(r.output.find("frame failed on purpose"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("plugin disabled"), std::string::npos) << r.output;
  const auto forces = read_forces(path("forces.csv"));
  ASSERT_GE(forces.size(), 3000u);
  constexpr size_t THREW_AFTER = 150 * 17;
  EXPECT_NEAR(length(forces[THREW_AFTER - 1]), 1.5, 1e-9) << "the force was on before frame() threw";
  for (size_t i = THREW_AFTER; i < forces.size(); ++i)
    ASSERT_EQ(length(forces[i]), 0.0) << "tick " << i << ": the disabled mode still pushes";
}

std::vector<std::string> read_lines(const std::string& file) {
  std::vector<std::string> out;
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// A sonifier whose 30th update() fails (thrown and caught by sb::guard, or the status
// returned bare): after that call it gets its deactivate, then its destroy, and nothing
// else, though the run goes on for hundreds of steps.
void expect_a_failed_sonifier_is_never_called_again(const std::string& how, const std::string& log,
                                                     const std::string& report) {
  const RunResult r = run_shadowbench("--headless --object flat_torus --ticks 3000 --report " + report +
                                      " --device simulated:figure=circle --mode test_misbehave"
                                      " --sonifier test_misbehave_sonifier:fail_at=30,how=" + how + ",call_log=" + log);
  ASSERT_TRUE(r.exited_ok()) << r.output;
  EXPECT_NE(r.output.find("plugin disabled"), std::string::npos) << r.output;
  const std::vector<std::string> calls = read_lines(log);
  size_t failed = calls.size();
  for (size_t i = 0; i < calls.size(); ++i)
    if (calls[i] == "fails") failed = std::min(failed, i);
  ASSERT_LT(failed, calls.size()) << "it never failed; " << r.output;
  const std::vector<std::string> after(calls.begin() + long(failed) + 1, calls.end());
  const std::vector<std::string> expected = {"deactivate", "destroy", "destroy after the tone"};
  EXPECT_EQ(after, expected) << how << ": the calls after the failure";
}

TEST_F(FailSafe, a_sonifier_that_throws_is_deactivated_destroyed_and_never_called_again) {
  expect_a_failed_sonifier_is_never_called_again("guard", path("calls.txt"), path("r.json"));
}

TEST_F(FailSafe, a_sonifier_that_returns_the_exception_status_is_treated_the_same) {
  expect_a_failed_sonifier_is_never_called_again("status", path("calls.txt"), path("r.json"));
}

// A mode that breaks the ABI from tick 2600 on without crashing (test_hostile_mode): the
// run goes on to its end, the report is written, and the log names the mode and what it
// did. `stops` says whether the mode is disabled for it, with the force zero from that tick.
void expect_a_hostile_mode_is_survived(const std::string& misbehave, const std::string& says, bool stops,
                                       const std::string& dir) {
  const RunResult r = run_shadowbench("--headless --object flat_torus --ticks 3000 --tick-budget-us 1000000 "
                                      "--no-sonifier --report " + dir + "/r.json --device simulated:figure=still,record=" +
                                      dir + "/forces.csv --mode test_hostile_mode:at_tick=2600,misbehave=" + misbehave);
  ASSERT_TRUE(r.exited_ok()) << misbehave << ": " << r.output;
  EXPECT_NE(r.output.find(says), std::string::npos) << misbehave << ": " << r.output;
  EXPECT_TRUE(std::ifstream(dir + "/r.json").good()) << misbehave;
  const auto forces = read_forces(dir + "/forces.csv");
  ASSERT_GE(forces.size(), 3000u);
  EXPECT_NEAR(length(forces[2599]), 1.5, 1e-9) << misbehave << ": the force was on before";
  if (!stops) return;
  EXPECT_NE(r.output.find("test_hostile_mode.so"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("plugin disabled"), std::string::npos) << r.output;
  for (size_t i = 2600; i < forces.size(); ++i)
    ASSERT_EQ(length(forces[i]), 0.0) << misbehave << ", tick " << i << ": the failed mode still pushes";
}

TEST_F(FailSafe, a_mode_whose_event_names_point_anywhere_is_survived_and_named) {
  expect_a_hostile_mode_is_survived("bad_event_name", "mode 'test_hostile_mode' (", false, dir_.string());
}

TEST_F(FailSafe, a_mode_that_claims_a_million_events_a_tick_is_read_for_eight) {
  expect_a_hostile_mode_is_survived("huge_events", "", false, dir_.string());
}

TEST_F(FailSafe, a_mode_that_writes_past_its_tick_output_is_disabled_at_once) {
  expect_a_hostile_mode_is_survived("write_past", "tick wrote past the SbTickOutput", true, dir_.string());
}

TEST_F(FailSafe, a_mode_that_returns_no_status_of_the_abi_is_disabled_at_once) {
  expect_a_hostile_mode_is_survived("bad_status", "tick returned status 42, not an SbStatus", true, dir_.string());
}

// A device that breaks the ABI (test_hostile_device) under a mode that pushes 1.5 N: the
// host never crashes, says what the device did naming it, and keeps the force out of it.
struct HostileDeviceRun {
  RunResult r;
  nlohmann::json report;
};
HostileDeviceRun run_hostile_device(const std::string& misbehave, const std::string& dir, int at_tick = 2600) {
  HostileDeviceRun run;
  run.r = run_shadowbench("--headless --object flat_torus --ticks 3000 --tick-budget-us 1000000 --no-sonifier "
                          "--report " + dir + "/r.json --mode test_hostile_mode --device test_hostile_device:at_tick=" +
                          std::to_string(at_tick) + ",misbehave=" + misbehave);
  std::ifstream in(dir + "/r.json");
  if (in) run.report = nlohmann::json::parse(in, nullptr, false);
  return run;
}

TEST_F(FailSafe, a_device_whose_capabilities_write_past_their_struct_is_refused_with_a_sentence) {
  const HostileDeviceRun run = run_hostile_device("caps_write_past", dir_.string());
  ASSERT_TRUE(WIFEXITED(run.r.status)) << run.r.output;  // refused, not crashed
  EXPECT_NE(run.r.output.find("'test_hostile_device' (" SB_FIXTURE_DEVICES_DIR "/test_hostile_device.so): capabilities "
                              "wrote past the SbDeviceCaps"),
            std::string::npos)
      << run.r.output;
}

TEST_F(FailSafe, a_device_whose_read_writes_past_its_state_is_disabled_and_the_run_goes_on) {
  const HostileDeviceRun run = run_hostile_device("state_write_past", dir_.string());
  ASSERT_TRUE(run.r.exited_ok()) << run.r.output;
  EXPECT_NE(run.r.output.find("device 'test_hostile_device' disabled: read_state wrote past the SbDeviceState"),
            std::string::npos)
      << run.r.output;
}

TEST_F(FailSafe, a_device_that_jumps_a_metre_is_counted_and_one_that_reads_garbage_is_disabled) {
  const HostileDeviceRun jump = run_hostile_device("jump", dir_.string());
  ASSERT_TRUE(jump.r.exited_ok()) << jump.r.output;
  ASSERT_TRUE(jump.report.is_object()) << jump.r.output;
  EXPECT_EQ(jump.report["safety"]["device_jumps"], 1) << jump.report["safety"].dump();
  const HostileDeviceRun garbage = run_hostile_device("garbage", dir_.string(), 1000);  // 2 s of it
  ASSERT_TRUE(garbage.r.exited_ok()) << garbage.r.output;
  EXPECT_NE(garbage.r.output.find("device 'test_hostile_device' disabled: read_state gave positions that jump"),
            std::string::npos)
      << garbage.r.output;
}

TEST_F(FailSafe, a_device_that_declares_no_usable_workspace_gets_the_default_mapping_and_a_warning) {
  for (const char* m : {"huge_workspace", "point_workspace"}) {
    const HostileDeviceRun run = run_hostile_device(m, dir_.string());
    ASSERT_TRUE(run.r.exited_ok()) << m << ": " << run.r.output;
    EXPECT_NE(run.r.output.find("declares the workspace"), std::string::npos) << m << ": " << run.r.output;
    EXPECT_NE(run.r.output.find("using the default mapping"), std::string::npos) << m << ": " << run.r.output;
  }
}

// Runs the host with a mode that crashes on the haptic thread at tick 2500 (force 1.5 N by
// then), the simulated device under the --record wrapper; returns what the device was
// left with.
LastForce crash_run(const std::string& how, const std::string& lf, const std::string& trace,
                    std::string* output, int* status, const std::string& env = "") {
  const RunResult r = run_shadowbench("--headless --object flat_torus --ticks 4000 --no-sonifier --record " + trace +
                                      " --device simulated:figure=still,last_force_file=" + lf +
                                      " --mode test_misbehave:crash=" + how + ",crash_at_tick=2500",
                                      env);
  *output = r.output;
  *status = r.status;
  return read_last_force(lf);
}

void expect_zeroed_by_the_crash_handler(const std::string& how, const std::string& lf,
                                        const std::string& trace, const std::string& env = "") {
  std::string out;
  int status = 0;
  const LastForce f = crash_run(how, lf, trace, &out, &status, env);
  EXPECT_FALSE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "the run was meant to die:\n" << out;
  ASSERT_EQ(f.magic, SB_SIMULATED_LAST_FORCE_MAGIC) << out;
  EXPECT_GE(f.writes, 2500u) << out;  // it ran up to the crash
  EXPECT_EQ(f.emergency_stopped, 1u) << out;
  EXPECT_EQ(f.length(), 0.0) << "the device was left pushing after the crash:\n" << out;
  EXPECT_NE(out.find("zero force commanded to 1 device(s)"), std::string::npos) << out;
}

TEST_F(FailSafe, a_segfault_on_the_haptic_thread_zeroes_the_device) {
  expect_zeroed_by_the_crash_handler("segv", path("last.bin"), path("trace.csv"));
}

TEST_F(FailSafe, a_stack_overflow_on_the_servo_thread_zeroes_the_device) {
  // The handler needs a stack of its own: the servo thread's is used up. AddressSanitizer
  // gives every thread one; told not to, the host's own must do (as in a release build).
  const char* asan = std::getenv("ASAN_OPTIONS");
  const std::string env = "ASAN_OPTIONS='" + std::string(asan ? asan : "") + ":use_sigaltstack=0'";
  expect_zeroed_by_the_crash_handler("overflow", path("last.bin"), path("trace.csv"), env);
}

TEST_F(FailSafe, an_abort_zeroes_the_device) {
  expect_zeroed_by_the_crash_handler("abort", path("last.bin"), path("trace.csv"));
}

TEST_F(FailSafe, an_exception_escaping_a_plugin_zeroes_the_device) {
  expect_zeroed_by_the_crash_handler("throw", path("last.bin"), path("trace.csv"));
}

// A stop while a plugin call never returns (here the mode's tick, as a device read that
// blocks for good would): the ordered shutdown cannot run, so the watchdog commands zero
// through the emergency stop and ends the process (it waits kStuckShutdownS, 3 s, first).
TEST_F(FailSafe, a_stop_while_the_servo_loop_hangs_zeroes_the_device_and_exits) {
  std::string out;
  int status = 0;
  const LastForce f = crash_run("term_and_hang", path("last.bin"), path("trace.csv"), &out, &status);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 143) << out;
  ASSERT_EQ(f.magic, SB_SIMULATED_LAST_FORCE_MAGIC) << out;
  EXPECT_EQ(f.emergency_stopped, 1u) << out;
  EXPECT_EQ(f.length(), 0.0) << "the device was left pushing:\n" << out;
  EXPECT_NE(out.find("zero force commanded through the emergency stop"), std::string::npos) << out;
}

TEST_F(FailSafe, without_a_crash_the_same_run_ends_at_zero_by_the_normal_shutdown) {
  // The control: the file shows the force flowing and the ordinary stop's zero, no
  // emergency stop.
  std::string out;
  int status = 0;
  const LastForce f = crash_run("none", path("last.bin"), path("trace.csv"), &out, &status);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << out;
  ASSERT_EQ(f.magic, SB_SIMULATED_LAST_FORCE_MAGIC) << out;
  EXPECT_GE(f.writes, 4000u);
  EXPECT_EQ(f.emergency_stopped, 0u);
  EXPECT_EQ(f.length(), 0.0);
}

}  // namespace
