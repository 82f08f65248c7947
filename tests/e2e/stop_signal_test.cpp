// SIGTERM while the host loads a scene that would take far longer than the bound: the
// process must end soon, with status 143 and a line saying why. The time measured here is
// only a generous upper bound (5 s against a load of a minute or more); docs/USER.md gives
// the measured figure (under 0.5 s).
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace {
namespace fs = std::filesystem;

struct Stopped {
  int status = -1;         // exit status, or -1 when killed by a signal
  double after_kill_s = -1;
  std::string output;      // stderr and stdout
};

// Starts shadowbench with args, waits until it has listed its plugins (the refused
// fixture's warning: the handlers are installed before the scan) and delay_s more, sends
// SIGTERM, and waits for the process to end (killing it 20 s after the signal: a hang).
Stopped stop_while_loading(const std::vector<std::string>& args, double delay_s = 0) {
  Stopped r;
  int out[2];
  if (::pipe(out) != 0) return r;
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, out[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&fa, out[1], STDERR_FILENO);
  posix_spawn_file_actions_addclose(&fa, out[0]);
  std::vector<std::string> all = {SB_BIN, "--plugin-dir", SB_FIXTURE_DIR, "--headless", "--ticks", "1", "--no-sonifier"};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int spawned = posix_spawn(&pid, SB_BIN, &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(out[1]);
  if (spawned != 0) {
    ::close(out[0]);
    return r;
  }
  char buf[4096];
  bool killed = false;
  std::chrono::steady_clock::time_point t0;
  for (;;) {
    pollfd p{out[0], POLLIN, 0};
    if (::poll(&p, 1, 100) == 0) {
      if (killed && std::chrono::steady_clock::now() - t0 > std::chrono::seconds(20)) ::kill(pid, SIGKILL);  // a hang
      continue;
    }
    const ssize_t n = ::read(out[0], buf, sizeof buf);
    if (n <= 0) break;
    r.output.append(buf, size_t(n));
    if (!killed && r.output.find("refused") != std::string::npos) {
      std::this_thread::sleep_for(std::chrono::duration<double>(delay_s));
      t0 = std::chrono::steady_clock::now();
      ::kill(pid, SIGTERM);
      killed = true;
    }
  }
  ::close(out[0]);
  int ws = 0;
  ::waitpid(pid, &ws, 0);
  if (killed) r.after_kill_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.status = WIFEXITED(ws) ? WEXITSTATUS(ws) : -1;
  return r;
}

TEST(stop_signals, sigterm_during_a_long_load_of_many_items_ends_the_process_at_once) {
  const fs::path scene = fs::temp_directory_path() / ("sb_stop_" + std::to_string(::getpid()) + ".json");
  {
    std::ofstream f(scene);
    f << "{\"shadowbench_scene\": 1, \"items\": [";
    for (int i = 0; i < 200000; ++i)  // minutes to build in this build
      f << (i ? "," : "") << "{\"object\": \"flat_torus\", \"params\": {\"resolution_u\": 3, \"resolution_v\": 3}}";
    f << "]}";
  }
  const Stopped r = stop_while_loading({"--scene", scene.string()});
  fs::remove(scene);
  ASSERT_GE(r.after_kill_s, 0) << r.output;
  EXPECT_EQ(r.status, 128 + SIGTERM) << r.output;  // exited by itself, not killed by the signal
  EXPECT_LT(r.after_kill_s, 5.0) << r.output;
  EXPECT_NE(r.output.find("stopped"), std::string::npos) << r.output;
}

TEST(stop_signals, sigterm_inside_one_long_object_build_ends_the_process_at_once) {
  // One build call cannot be interrupted: if the signal lands inside it, the watchdog ends
  // the process (no device is open) while the plugin still computes its 1M vertices; if it
  // lands before, the load stops before the item. Either way: status 143, not a finished
  // run (before, the build ran to its end and the run then stopped with status 0). The
  // watchdog itself is tested in tests/app/stop_signals_test.cpp.
  const Stopped r = stop_while_loading({"--object", "flat_torus:resolution_u=1024,resolution_v=1024"});
  ASSERT_GE(r.after_kill_s, 0) << r.output;
  EXPECT_EQ(r.status, 128 + SIGTERM) << r.output;
  EXPECT_LT(r.after_kill_s, 5.0) << r.output;
  EXPECT_NE(r.output.find("stopped"), std::string::npos) << r.output;
}

TEST(stop_signals, sigterm_while_a_replayed_frame_asks_for_a_trillion_ticks_ends_the_process_at_once) {
  // The servo thread ran a frame's ticks in one command: a stop waited for all of them,
  // until the watchdog's last resort (3 s, the emergency stop, status 143). A stop during
  // a run ends it as its end would (docs/USER.md): outputs written, status 0.
  const fs::path script = fs::temp_directory_path() / ("sb_stop_" + std::to_string(::getpid()) + ".jsonl");
  {
    std::ofstream f(script);
    f << "{\"shadowbench_session\": 1}\n{\"f\": 0, \"ticks\": 1000000000000}\n";
  }
  const Stopped r = stop_while_loading({"--replay-session", script.string()}, 2.0);
  fs::remove(script);
  ASSERT_GE(r.after_kill_s, 0) << r.output;
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_LT(r.after_kill_s, 2.0) << r.output;
  EXPECT_EQ(r.output.find("the shutdown did not finish"), std::string::npos) << r.output;
}

}  // namespace
