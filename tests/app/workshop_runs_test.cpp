// The workshop tools end to end, through the shadowbench binary: each shipped profile
// (each station) starts headless and renders; a run killed with SIGKILL is restored from
// its autosave; a recorded session replays to the same frames, pixel for pixel; a
// follower's view equals its leader's through a real mosquitto broker, and a lost broker
// leaves both stations running. Needs a display (xvfb-run) for the pictures.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "profile_chooser.h"
#include "station_link.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class WorkshopRuns : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("sb_runs_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  // Runs shadowbench with args; its exit status (stderr to dir_/log.txt).
  int run(const std::string& args) const {
    const std::string cmd = std::string(SB_BIN) + " " + args + " >>" + (dir_ / "log.txt").string() + " 2>&1";
    const int rc = std::system(cmd.c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  }
  std::string log() const {
    std::ifstream f(dir_ / "log.txt");
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  }
  // Starts a process in the background; its pid.
  static pid_t spawn(const std::vector<std::string>& argv, const fs::path& log) {
    const pid_t pid = fork();
    if (pid == 0) {
      FILE* f = std::fopen(log.c_str(), "a");
      if (f) dup2(fileno(f), 1), dup2(fileno(f), 2);
      std::vector<char*> a;
      for (const std::string& s : argv) a.push_back(const_cast<char*>(s.c_str()));
      a.push_back(nullptr);
      execv(a[0], a.data());
      _exit(127);
    }
    return pid;
  }
  static json read_json(const fs::path& p) {
    std::ifstream f(p);
    return json::parse(f, nullptr, false);
  }
  fs::path dir_;
};

std::string read_bytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

TEST_F(WorkshopRuns, each_shipped_profile_starts_headless_renders_and_steps_through_its_stations) {
  const auto entries = sb::app::list_profiles(SB_ASSETS "/profiles");
  ASSERT_GE(entries.size(), 4u);
  for (const auto& e : entries) {
    ASSERT_TRUE(e.profile) << e.error;
    // Two frames per station; the step to station k comes before frame 2k, as the
    // PageDown key's command would.
    const size_t stations = std::max<size_t>(1, e.profile->stations.size());
    const fs::path script = dir_ / "steps.jsonl", frames = dir_ / fs::path(e.path).stem();
    fs::create_directories(frames);
    {
      std::ofstream f(script);
      f << "{\"shadowbench_session\": 1}\n";
      for (size_t k = 1; k < stations; ++k)
        f << "{\"f\": " << 2 * k << ", \"commands\": [{\"cmd\": \"go_to_station\", \"station\": " << k << "}]}\n";
    }
    fs::remove(dir_ / "log.txt");
    ASSERT_EQ(run("--profile " + e.path + " --headless --size 160x120 --frames " + std::to_string(2 * stations) +
                  " --replay-session " + script.string() + " --frames-out " + frames.string()),
              0)
        << e.path << "\n" << log();
    EXPECT_EQ(log().find("shadowbench: error:"), std::string::npos) << log();
    for (size_t k = 0; k < stations; ++k) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%06zu.png", 2 * k + 2);
      ASSERT_TRUE(fs::exists(frames / name)) << e.path << " station " << k + 1;
      EXPECT_GT(fs::file_size(frames / name), 500u) << frames / name;  // a picture, not an empty frame
      if (k > 0) {
        std::snprintf(name, sizeof name, "frame_%06zu.png", 2 * k);
        const std::string before = read_bytes(frames / name);
        std::snprintf(name, sizeof name, "frame_%06zu.png", 2 * k + 2);
        EXPECT_NE(before, read_bytes(frames / name)) << e.path << ": station " << k + 1 << " looks like station " << k;
      }
    }
    if (stations > 1) {
      EXPECT_NE(log().find("station " + std::to_string(stations) + ":"), std::string::npos) << log();
    }
  }
  // The chooser's list, as --list-profiles prints it, names each of them.
  const fs::path out = dir_ / "list.json";
  ASSERT_EQ(std::system((std::string(SB_BIN) + " --list-profiles --json >" + out.string()).c_str()), 0);
  const json list = read_json(out);
  ASSERT_TRUE(list.contains("profiles"));
  ASSERT_EQ(list["profiles"].size(), entries.size());
  for (size_t i = 0; i < entries.size(); ++i) {
    EXPECT_EQ(list["profiles"][i]["title"], entries[i].title());
    EXPECT_TRUE(list["profiles"][i]["ok"].get<bool>());
  }
}

TEST_F(WorkshopRuns, a_run_killed_with_sigkill_is_restored_from_its_autosave) {
  const fs::path state = dir_ / "state";
  const pid_t pid = spawn({SB_BIN, "--headless", "--object", "flat_torus:resolution_u=9,resolution_v=7", "--view",
                           "xw=0.7,yz=0.3", "--device", "simulated", "--no-sonifier", "--ticks", "4000000000",
                           "--frames", "4000000000", "--autosave", "0.05", "--state-dir", state.string()},
                          dir_ / "log.txt");
  ASSERT_GT(pid, 0);
  const fs::path autosave = state / ("autosave-" + std::to_string(pid) + ".json");
  const fs::path lock = state / ("session-" + std::to_string(pid) + ".lock");
  for (int i = 0; i < 1200 && !fs::exists(autosave); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(fs::exists(autosave)) << log();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(fs::exists(lock));  // nobody removed it: the marker of an unclean end
  const json saved = read_json(autosave);
  ASSERT_FALSE(saved.is_discarded());
  ASSERT_EQ(saved["items"].size(), 1u);
  EXPECT_EQ(saved["items"][0]["params"]["resolution_u"], "9");

  const fs::path restored = dir_ / "restored.json";
  ASSERT_EQ(run("--headless --restore --state-dir " + state.string() +
                " --device simulated --no-sonifier --ticks 1 --save-scene " + restored.string()),
            0)
      << log();
  const json back = read_json(restored);
  EXPECT_EQ(back["items"], saved["items"]);
  ASSERT_EQ(back["view"]["rotation"].size(), 16u);
  bool turned = false;
  for (size_t k = 0; k < 16; ++k) {
    EXPECT_NEAR(back["view"]["rotation"][k].get<double>(), saved["view"]["rotation"][k].get<double>(), 1e-12);
    turned |= std::abs(saved["view"]["rotation"][k].get<double>() - (k % 5 == 0 ? 1.0 : 0.0)) > 1e-3;
  }
  EXPECT_TRUE(turned);  // the --view of the killed run, not the identity a fresh start has
  // Restored and ended cleanly: nothing is offered again.
  EXPECT_FALSE(fs::exists(autosave));
  EXPECT_FALSE(fs::exists(lock));
  EXPECT_TRUE(fs::is_empty(state)) << log();
}

TEST_F(WorkshopRuns, an_autosave_keeps_added_geometry_and_its_files_go_with_it) {
  // An added surface (as a sketch would leave) lives only in its 4OFF file: the autosave
  // must write it too, or a crash loses it; a clean end removes it with the autosave.
  std::ofstream(dir_ / "tet.4off") << "4OFF\n4 4 0\n0 0 0 0.5\n1 0 0 0\n0 1 0 0\n0 0 1 -0.25\n"
                                      "3 0 1 2\n3 0 3 1\n3 0 2 3\n3 1 3 2\n";
  std::ofstream(dir_ / "scene.json")
      << R"({"shadowbench_scene": 1, "items": [{"parts": [{"kind": "surface", "id": 7, "name": "tet", "dim": 4,
             "closed": true, "file": "tet.4off"}]}]})";
  const fs::path state = dir_ / "state";
  const pid_t pid = spawn({SB_BIN, "--headless", "--scene", (dir_ / "scene.json").string(), "--device", "simulated",
                           "--no-sonifier", "--ticks", "4000000000", "--frames", "4000000000", "--autosave", "0.05",
                           "--state-dir", state.string()},
                          dir_ / "log.txt");
  ASSERT_GT(pid, 0);
  const fs::path autosave = state / ("autosave-" + std::to_string(pid) + ".json");
  const fs::path part = state / ("autosave-" + std::to_string(pid) + ".7.4off");
  for (int i = 0; i < 1200 && !(fs::exists(autosave) && fs::exists(part)); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(fs::exists(autosave)) << log();
  ASSERT_TRUE(fs::exists(part)) << log();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  int status = 0;
  waitpid(pid, &status, 0);
  const json saved = read_json(autosave);
  ASSERT_EQ(saved["items"].size(), 1u) << saved.dump();
  ASSERT_EQ(saved["items"][0]["parts"].size(), 1u) << saved.dump();
  EXPECT_EQ(saved["items"][0]["parts"][0]["file"], part.filename().string());

  const fs::path restored = dir_ / "restored.json";
  ASSERT_EQ(run("--headless --restore --state-dir " + state.string() +
                " --device simulated --no-sonifier --ticks 1 --save-scene " + restored.string()),
            0)
      << log();
  const json back = read_json(restored);
  ASSERT_EQ(back["items"].size(), 1u) << back.dump();
  ASSERT_EQ(back["items"][0]["parts"].size(), 1u) << back.dump();
  const auto data_lines = [](const fs::path& f) {  // the writer adds a comment line
    std::vector<std::string> out;
    std::ifstream in(f);
    for (std::string line; std::getline(in, line);)
      if (line.rfind('#', 0) != 0) out.push_back(line);
    return out;
  };
  EXPECT_EQ(data_lines(dir_ / "restored.7.4off"), data_lines(dir_ / "tet.4off"))
      << "the restored surface is the added one, vertex for vertex";
  EXPECT_TRUE(fs::is_empty(state)) << "the autosave's surface file is left behind; " << log();
}

TEST_F(WorkshopRuns, a_recorded_session_replays_to_the_same_frames_pixel_for_pixel) {
  // The session to record: commands and a view at given frames, as a recording holds them.
  std::ofstream(dir_ / "script.jsonl")
      << "{\"shadowbench_session\": 1}\n"
         "{\"f\": 5, \"commands\": [{\"cmd\": \"set_param\", \"item\": 0, \"key\": \"resolution_u\", \"value\": \"5\"}]}\n"
         "{\"f\": 10, \"view\": [0.8,0,0,0.6, 0,1,0,0, 0,0,1,0, -0.6,0,0,0.8]}\n"
         "{\"f\": 14, \"commands\": [{\"cmd\": \"set_projection\", \"perspective\": true, \"eye_distance\": 3}]}\n"
         "{\"f\": 18, \"commands\": [{\"cmd\": \"best_view\"}]}\n";
  const fs::path a = dir_ / "a", b = dir_ / "b", rec = dir_ / "rec.jsonl";
  fs::create_directories(a);
  fs::create_directories(b);
  ASSERT_EQ(run("--headless --object flat_torus:resolution_u=16,resolution_v=8 --device simulated --no-sonifier "
                "--size 160x120 --frames 30 --replay-session " + (dir_ / "script.jsonl").string() +
                " --record-session " + rec.string() + " --frames-out " + a.string()),
            0)
      << log();
  ASSERT_TRUE(fs::exists(rec.string() + ".trace"));
  // The recording keeps the window's size: the replay needs no --size.
  ASSERT_EQ(run("--headless --replay-session " + rec.string() + " --frames-out " + b.string()), 0)
      << log();
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(a)) {
    const fs::path other = b / e.path().filename();
    ASSERT_TRUE(fs::exists(other)) << other;
    EXPECT_EQ(read_bytes(e.path()), read_bytes(other)) << e.path().filename();
    ++n;
  }
  EXPECT_EQ(n, 30u);
  EXPECT_EQ(std::distance(fs::directory_iterator(b), fs::directory_iterator()), 30);
  // The commands had their effect: the mesh before and after the parameter change differ.
  EXPECT_NE(read_bytes(a / "frame_000005.png"), read_bytes(a / "frame_000007.png"));
}

TEST_F(WorkshopRuns, a_presenter_window_opens_beside_a_scripted_run_and_a_headless_run_goes_on_without_one) {
  const fs::path with = dir_ / "with.png", without = dir_ / "without.png";
  const std::string scene = "--object flat_torus:resolution_u=12,resolution_v=8 --device simulated --no-sonifier --size 160x120 --frames 3 ";
  ASSERT_EQ(run(scene + "--presenter --screenshot " + with.string()), 0) << log();
  EXPECT_NE(log().find("presenter window on"), std::string::npos) << log();
  ASSERT_EQ(run(scene + "--screenshot " + without.string()), 0) << log();
  // The presenter leaves the main window's picture as it was.
  EXPECT_EQ(read_bytes(with), read_bytes(without));
  fs::remove(dir_ / "log.txt");
  EXPECT_EQ(run("--headless --object flat_torus:resolution_u=6,resolution_v=6 --device simulated --no-sonifier "
                "--ticks 20 --presenter"),
            0)
      << log();
  EXPECT_NE(log().find("the presenter window needs the main window"), std::string::npos) << log();
}

int free_port() {
  const int s = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  bind(s, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  socklen_t len = sizeof addr;
  getsockname(s, reinterpret_cast<sockaddr*>(&addr), &len);
  close(s);
  return ntohs(addr.sin_port);
}

bool port_open(int port) {
  const int s = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(uint16_t(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const bool ok = connect(s, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
  close(s);
  return ok;
}

TEST_F(WorkshopRuns, a_follower_takes_the_leaders_view_through_mosquitto_and_a_lost_broker_stops_no_one) {
  const char* broker = "/usr/sbin/mosquitto";
  if (!fs::exists(broker)) GTEST_SKIP() << "no " << broker << " (Debian package mosquitto): the MQTT follow test cannot run";
  const int port = free_port();
  const pid_t mosq = spawn({broker, "-p", std::to_string(port)}, dir_ / "broker.txt");
  for (int i = 0; i < 200 && !port_open(port); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(25));
  ASSERT_TRUE(port_open(port));
  const std::string at = "127.0.0.1:" + std::to_string(port);
  const fs::path lead = dir_ / "lead.json", follow = dir_ / "follow.json";
  // The leader turns its view with the rolling manifold as the simulated hand walks.
  const int lead_rc = run("--headless --lead " + at + " --room t --object flat_torus:resolution_u=12,resolution_v=8 "
                          "--view xw=0.3 --mode rolling_manifold --device simulated --no-sonifier --frames 40 "
                          "--save-scene " + lead.string());
  // One frame: the follower's first frame shows the leader's last state.
  const int follow_rc = run("--headless --follow " + at + " --room t --device simulated --no-sonifier --frames 1 "
                            "--save-scene " + follow.string());
  kill(mosq, SIGKILL);
  waitpid(mosq, nullptr, 0);
  ASSERT_EQ(lead_rc, 0) << log();
  ASSERT_EQ(follow_rc, 0) << log();
  const json l = read_json(lead), f = read_json(follow);
  EXPECT_EQ(f["items"], l["items"]);
  ASSERT_EQ(f["view"]["rotation"].size(), 16u) << log();
  for (size_t k = 0; k < 16; ++k)
    EXPECT_NEAR(f["view"]["rotation"][k].get<double>(), l["view"]["rotation"][k].get<double>(), 1e-12) << k;
  // No broker now: both stations run their frames alone and end normally.
  EXPECT_EQ(run("--headless --lead " + at + " --object flat_torus:resolution_u=6,resolution_v=6 --device simulated "
                "--no-sonifier --frames 5"),
            0)
      << log();
  EXPECT_EQ(run("--headless --follow " + at + " --object flat_torus:resolution_u=6,resolution_v=6 --device simulated "
                "--no-sonifier --frames 5"),
            0)
      << log();
  EXPECT_NE(log().find("going on alone"), std::string::npos);
}

}  // namespace

namespace {

// Polls until pred() or about timeout_s have passed.
template <class Pred>
bool eventually(Pred pred, double timeout_s) {
  for (int i = 0; i < int(timeout_s * 50); ++i) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return pred();
}

TEST_F(WorkshopRuns, a_link_outlives_its_broker_and_catches_up_when_it_returns) {
  using sb::app::StationLink;
  const char* broker = "/usr/sbin/mosquitto";
  if (!fs::exists(broker)) GTEST_SKIP() << "no " << broker << " (Debian package mosquitto): the MQTT test cannot run";
  const int port = free_port();
  pid_t mosq = spawn({broker, "-p", std::to_string(port)}, dir_ / "broker.txt");
  ASSERT_TRUE(eventually([&] { return port_open(port); }, 5));
  const std::string at = "127.0.0.1:" + std::to_string(port);
  std::string error;
  auto lead = StationLink::open(at, "r", StationLink::Role::Lead, &error);
  auto follow = StationLink::open(at, "r", StationLink::Role::Follow, &error);
  ASSERT_TRUE(lead && follow) << error;
  ASSERT_TRUE(eventually([&] { return lead->connected() && follow->connected(); }, 10));
  std::vector<StationLink::Message> got;
  auto received = [&](const std::string& payload) {
    for (auto& m : follow->take()) got.push_back(m);
    for (const auto& m : got)
      if (m.what == "view" && m.payload == payload) return true;
    return false;
  };
  lead->publish("view", "{\"n\": 1}");
  ASSERT_TRUE(eventually([&] { return received("{\"n\": 1}"); }, 10));
  // The broker goes: both links stay usable; publishing only queues.
  kill(mosq, SIGKILL);
  waitpid(mosq, nullptr, 0);
  ASSERT_TRUE(eventually([&] { return !lead->connected() && !follow->connected(); }, 10));
  lead->publish("view", "{\"n\": 2}");
  got.clear();
  EXPECT_FALSE(received("{\"n\": 2}"));
  // It comes back on the same port: both reconnect and the leader's latest state arrives.
  mosq = spawn({broker, "-p", std::to_string(port)}, dir_ / "broker.txt");
  EXPECT_TRUE(eventually([&] { return received("{\"n\": 2}"); }, 20)) << "connects: " << lead->connects() << ", "
                                                                         << follow->connects();
  EXPECT_GE(lead->connects(), 2u);
  EXPECT_GE(follow->connects(), 2u);
  lead.reset();
  follow.reset();
  kill(mosq, SIGKILL);
  waitpid(mosq, nullptr, 0);
}

TEST_F(WorkshopRuns, a_hostile_leader_neither_queues_without_bound_nor_turns_a_follower_to_a_non_rotation) {
  using sb::app::StationLink;
  const char* broker = "/usr/sbin/mosquitto";
  if (!fs::exists(broker)) GTEST_SKIP() << "no " << broker << " (Debian package mosquitto): the MQTT test cannot run";
  const int port = free_port();
  pid_t mosq = spawn({broker, "-p", std::to_string(port)}, dir_ / "broker.txt");
  ASSERT_TRUE(eventually([&] { return port_open(port); }, 5));
  const std::string at = "127.0.0.1:" + std::to_string(port);
  std::string error;
  auto lead = StationLink::open(at, "h", StationLink::Role::Lead, &error);
  auto follow = StationLink::open(at, "h", StationLink::Role::Follow, &error);
  ASSERT_TRUE(lead && follow) << error;
  ASSERT_TRUE(eventually([&] { return lead->connected() && follow->connected(); }, 10));
  // Subscribed once a first message comes through.
  lead->publish("station", "{\"index\": 0}");
  ASSERT_TRUE(eventually([&] { return follow->received() >= 1; }, 10));
  // Scenes faster than the follower takes them: it holds the latest, not a queue (each
  // could be 16 MiB; 4096 of them were kept).
  for (int i = 0; i < 50; ++i) lead->publish("scene", "{\"n\": " + std::to_string(i) + "}");
  ASSERT_TRUE(eventually([&] { return follow->received() >= 51; }, 10)) << follow->received();
  const std::vector<StationLink::Message> got = follow->take();
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].what, "station");
  EXPECT_EQ(got[1].payload, "{\"n\": 49}");
  // Retained for the follower run: a sheared matrix (its nearest rotation turns xy by 45
  // degrees), a camera at its target, an out-of-range station, a scene and a profile that
  // do not read.
  lead->publish("view", "{\"rotation\": [1,0,0,0, 1,1,0,0, 0,0,1,0, 0,0,0,1], \"camera\": [0,0,0, 0,0, 0, 0.7]}");
  lead->publish("station", "{\"index\": 18446744073709551615}");
  lead->publish("scene", "{\"shadowbench_scene\": 1, \"items\": 4}");
  lead->publish("profile", std::string(100000, '[') + std::string(100000, ']'));
  ASSERT_TRUE(eventually([&] { return follow->received() >= 55; }, 10)) << follow->received();
  follow.reset();
  lead.reset();  // waits for the broker's acknowledgements
  const fs::path saved = dir_ / "follow.json";
  const int rc = run("--headless --follow " + at + " --room h --object flat_torus:resolution_u=6,resolution_v=6 "
                     "--device simulated --no-sonifier --frames 2 --save-scene " + saved.string());
  kill(mosq, SIGKILL);
  waitpid(mosq, nullptr, 0);
  EXPECT_EQ(rc, 0) << log();
  EXPECT_NE(log().find("the leader's view is refused (rotation: not a rotation: not orthonormal"), std::string::npos)
      << log();
  EXPECT_NE(log().find("camera: the distance must be positive"), std::string::npos) << log();
  EXPECT_NE(log().find("the leader's scene:1:"), std::string::npos) << log();
  const json f = read_json(saved);
  ASSERT_EQ(f["view"]["rotation"].size(), 16u) << log();
  for (size_t k = 0; k < 16; ++k) EXPECT_EQ(f["view"]["rotation"][k].get<double>(), k % 5 == 0 ? 1.0 : 0.0) << k;
  EXPECT_EQ(f["items"].size(), 1u);  // its own flat torus: the leader's scene did not read
}

}  // namespace
