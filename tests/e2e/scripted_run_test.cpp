// The shadowbench binary driven as a script would drive it: pictures, sound, reports,
// determinism, and clear errors for bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>
#include <stb_image.h>

#include <audio/spectrum.h>
#include <audio/wav_file.h>

namespace {
namespace fs = std::filesystem;
using nlohmann::json;

struct RunResult {
  int rc;
  std::string output;  // stdout and stderr together
};

RunResult run_shadowbench(const std::string& args) {
  const std::string cmd = std::string(SB_BIN) + " " + args + " 2>&1";
  RunResult r{-1, ""};
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  int status = pclose(p);
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

class ScriptedRun : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("sb_e2e_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  static bool has_display() { return std::getenv("DISPLAY") != nullptr; }
  fs::path dir_;
};

json read_json(const std::string& file) {
  std::ifstream in(file);
  return json::parse(in);
}

struct Image {
  int w = 0, h = 0;
  std::vector<uint8_t> rgba;
};

Image load_png(const std::string& file) {
  Image img;
  int n = 0;
  unsigned char* px = stbi_load(file.c_str(), &img.w, &img.h, &n, 4);
  if (px) {
    img.rgba.assign(px, px + size_t(img.w) * img.h * 4);
    stbi_image_free(px);
  }
  return img;
}

TEST_F(ScriptedRun, picture_is_not_blank_and_changes_with_the_4d_view) {
  if (!has_display()) GTEST_SKIP() << "no DISPLAY: ./test.sh runs this under xvfb-run";
  const std::string common = "--headless --frames 3 --object flat_torus --device simulated --size 320x240 ";
  RunResult a = run_shadowbench(common + "--view xw=0.7,yz=0.3 --screenshot " + path("a.png"));
  RunResult b = run_shadowbench(common + "--view xw=1.3,yw=0.6 --screenshot " + path("b.png"));
  ASSERT_EQ(a.rc, 0) << a.output;
  ASSERT_EQ(b.rc, 0) << b.output;
  Image ia = load_png(path("a.png")), ib = load_png(path("b.png"));
  ASSERT_EQ(ia.w, 320);
  ASSERT_EQ(ia.h, 240);
  ASSERT_EQ(ib.rgba.size(), ia.rgba.size());
  // The background is the corner pixel's colour; the torus must cover a real part.
  auto coverage = [](const Image& im) {
    size_t lit = 0;
    for (size_t i = 0; i < im.rgba.size(); i += 4) {
      int d = 0;
      for (int c = 0; c < 3; ++c) d += std::abs(int(im.rgba[i + c]) - int(im.rgba[c]));
      lit += d > 24;
    }
    return double(lit) / (im.rgba.size() / 4);
  };
  EXPECT_GT(coverage(ia), 0.10);
  EXPECT_GT(coverage(ib), 0.10);
  size_t differ = 0;
  for (size_t i = 0; i < ia.rgba.size(); i += 4) {
    int d = 0;
    for (int c = 0; c < 3; ++c) d += std::abs(int(ia.rgba[i + c]) - int(ib.rgba[i + c]));
    differ += d > 24;
  }
  EXPECT_GT(double(differ) / (ia.rgba.size() / 4), 0.05) << "two 4D views gave nearly the same picture";
}

TEST_F(ScriptedRun, report_has_the_documented_keys) {
  RunResult r = run_shadowbench("--headless --ticks 1500 --object flat_torus --device simulated:figure=circle --report " +
              path("r.json"));
  ASSERT_EQ(r.rc, 0) << r.output;
  json j = read_json(path("r.json"));
  EXPECT_EQ(j["ticks"], 1500);
  EXPECT_TRUE(j["frames"].is_number_integer());
  for (const char* k : {"median", "p99", "p999", "max"}) {
    ASSERT_TRUE(j["tick_us"][k].is_number()) << k;
    EXPECT_GT(j["tick_us"][k].get<double>(), 0.0) << k;
  }
  EXPECT_LE(j["tick_us"]["median"].get<double>(), j["tick_us"]["max"].get<double>());
  ASSERT_TRUE(j["force_n"]["max"].is_number());
  EXPECT_LE(j["force_n"]["max"].get<double>(), 3.3);  // the simulated device's maximum
  EXPECT_TRUE(j["safety"]["clamped"].is_number_integer());
  EXPECT_TRUE(j["safety"]["faults"].is_number_integer());
  EXPECT_TRUE(j["safety"]["device_stalls"].is_number_integer());
  EXPECT_EQ(j["log_lines_dropped"], 0);
  ASSERT_TRUE(j["servo_scheduling"].is_string());
  EXPECT_EQ(j["servo_scheduling"].get<std::string>().rfind("lockstep", 0), 0u) << j["servo_scheduling"];
  EXPECT_TRUE(j["events"].is_array());
  EXPECT_EQ(j["items"][0]["object"], "flat_torus");
  EXPECT_EQ(j["items"][0]["faces"], 1800);
}

TEST_F(ScriptedRun, two_runs_with_the_same_inputs_give_identical_reports) {
  const std::string args =
      // A generous tick budget: on a shared machine a preempted tick counts as an overrun,
      // which zeroes the force by design and would make two runs differ for that reason alone.
      "--headless --ticks 3000 --tick-budget-us 100000 --object flat_torus:resolution_u=20 --view xw=0.4 "
      "--device simulated:figure=lissajous,size_m=0.05 --mode inspect:damping=0.5 --report ";
  RunResult a = run_shadowbench(args + path("a.json"));
  RunResult b = run_shadowbench(args + path("b.json"));
  ASSERT_EQ(a.rc, 0) << a.output;
  ASSERT_EQ(b.rc, 0) << b.output;
  json ja = read_json(path("a.json")), jb = read_json(path("b.json"));
  EXPECT_GT(ja["force_n"]["max"].get<double>(), 0.0) << "the run should have produced some force";
  // Wall-clock timings are the only fields allowed to differ (docs/FORMATS.md).
  for (json* j : {&ja, &jb}) {
    j->erase("tick_us");
    j->erase("frame_ms");
  }
  EXPECT_EQ(ja.dump(), jb.dump());
}

TEST_F(ScriptedRun, depth_tone_pitch_rises_with_the_probe_depth_w) {
  // With --view xw=0.7 the top rim of the Clifford torus (v = 0) has a single preimage:
  // shadow (c cos u, sin u, 1) with w = s cos u (c, s = cos, sin 0.7). Walking u from pi
  // to 0 raises w from -s to +s. First ask the host for its calibration, then script it.
  const std::string scene = "--headless --object flat_torus:resolution_u=60,resolution_v=60 --view xw=0.7 ";
  RunResult cal = run_shadowbench(scene + "--ticks 1 --device simulated --no-sonifier --report " + path("cal.json"));
  ASSERT_EQ(cal.rc, 0) << cal.output;
  json cj = read_json(path("cal.json"));
  const double su_per_m = cj["calibration"]["su_per_m"].get<double>();
  ASSERT_GT(su_per_m, 0);
  const double c = std::cos(0.7);
  {
    std::ofstream csv(path("path.csv"));
    csv << "# t_s,x_m,y_m,z_m: the top rim of the flat torus's shadow, u from pi to 0\n";
    for (int k = 0; k <= 100; ++k) {
      const double t = 2.4 * k / 100.0;
      const double u = M_PI * std::clamp((t - 0.2) / 2.0, 0.0, 1.0);
      const double uu = M_PI - u;
      csv << t << "," << c * std::cos(uu) / su_per_m << "," << std::sin(uu) / su_per_m << "," << 1.0 / su_per_m << "\n";
    }
  }
  RunResult r = run_shadowbench(scene + "--ticks 2400 --device simulated:path=" + path("path.csv") +
              " --sonifier depth_tone --audio-out " + path("tone.wav") + " --report " + path("r.json"));
  ASSERT_EQ(r.rc, 0) << r.output;
  sb::audio::WavData wav;
  std::string error;
  ASSERT_TRUE(sb::audio::read_wav(path("tone.wav"), &wav, &error)) << error;
  EXPECT_EQ(wav.format_tag, 1u) << "plain PCM, not WAVE_FORMAT_EXTENSIBLE";
  EXPECT_EQ(read_json(path("r.json"))["outputs"]["audio"], path("tone.wav"));
  std::vector<float> mono(wav.frames());
  for (size_t i = 0; i < mono.size(); ++i) mono[i] = wav.mono(i);
  ASSERT_GT(mono.size(), size_t(wav.rate_hz * 2)) << "the WAV should last about the 2.4 s of the run";
  // Compare a window early in the walk with one late in it (the file starts a little
  // before the first tick, so stay well inside).
  auto window = [&](double from_s, double to_s) {
    size_t a = size_t(from_s * wav.rate_hz), b = std::min(mono.size(), size_t(to_s * wav.rate_hz));
    return std::vector<float>(mono.begin() + a, mono.begin() + b);
  };
  const double early = sb::audio::test::dominant_hz(window(0.45, 0.85), wav.rate_hz);
  const double late = sb::audio::test::dominant_hz(window(1.75, 2.15), wav.rate_hz);
  EXPECT_GT(sb::audio::test::rms(window(0.45, 2.15)), 0.01) << "the tone is silent";
  EXPECT_GT(late, 1.4 * early) << "early " << early << " Hz, late " << late << " Hz";
}

TEST_F(ScriptedRun, broken_plugins_are_listed_with_file_and_reason_and_the_host_exits_zero) {
  RunResult r = run_shadowbench(std::string("--plugin-dir ") + SB_FIXTURE_DIR + " --list-plugins --json");
  ASSERT_EQ(r.rc, 0) << r.output;
  json j = json::parse(r.output.substr(r.output.find('{')));
  bool saw_flat_torus = false, saw_refusal = false;
  for (const json& p : j["plugins"]) {
    for (const char* k : {"id", "kind", "file", "version", "abi", "state", "reason"}) ASSERT_TRUE(p.contains(k)) << k;
    if (p["id"] == "flat_torus" && p["state"] == "loaded") saw_flat_torus = true;
    if (p["state"] == "refused") {
      saw_refusal = true;
      EXPECT_FALSE(p["reason"].get<std::string>().empty());
      EXPECT_NE(p["file"].get<std::string>().find(SB_FIXTURE_DIR), std::string::npos);
    }
  }
  EXPECT_TRUE(saw_flat_torus);
  EXPECT_TRUE(saw_refusal);
  // A run with a throwing object: it is disabled with file and reason; the rest goes on.
  RunResult t = run_shadowbench(std::string("--plugin-dir ") + SB_FIXTURE_DIR +
              " --headless --ticks 100 --object fixture_throwing --object flat_torus --device simulated");
  EXPECT_EQ(t.rc, 0) << t.output;
  EXPECT_NE(t.output.find("fixture_throwing.so"), std::string::npos) << t.output;
  EXPECT_NE(t.output.find("fixture failure on purpose"), std::string::npos) << t.output;
}

TEST_F(ScriptedRun, malformed_scene_files_name_file_line_and_reason) {
  {
    std::ofstream f(path("bad.json"));
    f << "{\n  \"shadowbench_scene\": 1,\n  \"items\": [ {\"object\": \"flat_torus\",, } ]\n}\n";
  }
  RunResult r = run_shadowbench("--headless --ticks 1 --scene " + path("bad.json"));
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.output.find(path("bad.json") + ":3:"), std::string::npos) << r.output;
  {
    std::ofstream f(path("missing.json"));
    f << "{\n  \"shadowbench_scene\": 1,\n  \"items\": [\n    {\"params\": {}}\n  ]\n}\n";
  }
  r = run_shadowbench("--headless --ticks 1 --scene " + path("missing.json"));
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.output.find(path("missing.json") + ":4: missing \"object\""), std::string::npos) << r.output;
  r = run_shadowbench("--headless --ticks 1 --object flat_torus:resolution_u=abc");
  EXPECT_NE(r.output.find("'abc' is not a number for 'resolution_u'"), std::string::npos) << r.output;
  r = run_shadowbench("--headless --ticks 1 --view xq=1");
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.output.find("--view"), std::string::npos) << r.output;
  r = run_shadowbench("--no-such-flag");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.output.find("unknown argument '--no-such-flag'"), std::string::npos) << r.output;
}

// --info with a bad parameter printed the error, then "the scene is empty", and exited 0.
TEST_F(ScriptedRun, info_and_export_with_a_refused_item_fail_with_its_error_only) {
  RunResult r = run_shadowbench("--object flat_torus:resolution_u=3.5 --info");
  EXPECT_NE(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find("value 3.5 for 'resolution_u' is not a whole number"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("the scene is empty"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("item left out"), std::string::npos) << r.output;
  r = run_shadowbench("--object flat_torus --object no_such_object --export obj --out " + path("x.obj"));
  EXPECT_NE(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find("no loaded plugin with id 'no_such_object'"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("x.obj")));
}

// --info said only "oogl_file.so: build failed": the plugin's own reason (the file, line
// and what is wrong) was logged apart, not in the error the user acts on.
TEST_F(ScriptedRun, info_with_an_object_that_fails_to_build_gives_the_plugins_reason) {
  {
    std::ofstream f(path("bad.off"));
    f << "OFF\n3 1 0\n0 0 0\n1 0 0\nnan 1 0\n3 0 1 2\n";
  }
  RunResult r = run_shadowbench("--object oogl_file:path=" + path("bad.off") + " --info");
  EXPECT_NE(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find("build failed: " + path("bad.off") + ":5:"), std::string::npos) << r.output;
}

// A scripted run whose named device or sonifier was refused went on without it and
// exited 0, with a report of a run nobody asked for.
TEST_F(ScriptedRun, a_scripted_run_whose_named_device_or_sonifier_is_refused_fails) {
  RunResult r = run_shadowbench("--headless --object flat_torus --ticks 10 --device simulated:path=" +
                                path("none.csv") + " --report " + path("r.json"));
  EXPECT_NE(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find(path("none.csv")), std::string::npos) << r.output;
  r = run_shadowbench("--headless --object flat_torus --ticks 10 --sonifier no_such_sonifier");
  EXPECT_NE(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find("no_such_sonifier"), std::string::npos) << r.output;
}

// A profile could not name plugin folders: --profile with the user's own plugins started
// an empty scene and exited 0.
TEST_F(ScriptedRun, a_profile_names_its_plugin_folders_relative_to_itself) {
  fs::create_directories(dir_ / "workshop");
  const fs::path rel = fs::relative(SB_EXAMPLE_PLUGIN_DIR, dir_ / "workshop");
  {
    std::ofstream f(path("workshop/p.json"));
    f << "{\"shadowbench_profile\": 1, \"plugin_dirs\": [\"" << rel.string() << "\"]}\n";
  }
  RunResult r = run_shadowbench("--profile " + path("workshop/p.json") + " --object hello_curve --info --json");
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find("\"vertices\""), std::string::npos) << r.output;
  {
    std::ofstream f(path("workshop/bad.json"));
    f << "{\"shadowbench_profile\": 1,\n \"plugin_dirs\": [\"my-plugins\"]}\n";
  }
  r = run_shadowbench("--profile " + path("workshop/bad.json") + " --headless --ticks 1");
  EXPECT_NE(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find(path("workshop/bad.json") + ":2: plugin folder " + path("workshop/my-plugins") +
                          " does not exist"),
            std::string::npos)
      << r.output;
}

// A message with invalid UTF-8 (here an unknown plugin id) aborted the run when the report
// was written (nlohmann type_error 316).
TEST_F(ScriptedRun, a_report_with_invalid_utf8_in_a_message_is_written) {
  RunResult r = run_shadowbench("--headless --ticks 10 --object flat_torus --object \"$(printf 'bad\\377')\" --report " +
                                path("r.json"));
  EXPECT_EQ(r.rc, 0) << r.output;
  const json j = read_json(path("r.json"));
  bool found = false;
  for (const json& m : j["messages"])
    if (m.get<std::string>().find("bad\xef\xbf\xbd") != std::string::npos) found = true;
  EXPECT_TRUE(found) << j["messages"].dump();
}

// Without a window the modes still get their frames (one per 1/60 s of servo time): the
// rolling manifold turns the 4D view and moves the view centre in a headless run as it
// does on screen (it stayed at the start view before).
TEST_F(ScriptedRun, a_headless_rolling_manifold_run_turns_the_view_as_on_screen) {
  RunResult r = run_shadowbench("--headless --ticks 2000 --object flat_torus --mode rolling_manifold "
                                "--device simulated --no-sonifier --save-scene " + path("s.json"));
  ASSERT_EQ(r.rc, 0) << r.output;
  const json view = read_json(path("s.json"))["view"];
  ASSERT_EQ(view["rotation"].size(), 16u);
  double off_identity = 0;
  for (int k = 0; k < 16; ++k)
    off_identity = std::max(off_identity, std::abs(view["rotation"][k].get<double>() - (k % 5 == 0 ? 1.0 : 0.0)));
  EXPECT_GT(off_identity, 0.1);
  ASSERT_TRUE(view.contains("centre")) << view.dump();
  double c2 = 0;
  for (int i = 0; i < 3; ++i) c2 += view["centre"][i].get<double>() * view["centre"][i].get<double>();
  EXPECT_GT(std::sqrt(c2), 0.01);
}

TEST_F(ScriptedRun, a_saved_scene_and_profile_bring_the_same_workshop_back) {
  RunResult a = run_shadowbench("--headless --ticks 200 --object flat_torus:resolution_u=12 --view xw=0.5,yz=0.2 "
                                "--device simulated:figure=circle --no-sonifier --save-scene " + path("s.json") +
                                " --save-profile " + path("p.json") + " --report " + path("a.json"));
  ASSERT_EQ(a.rc, 0) << a.output;
  json scene = read_json(path("s.json"));
  EXPECT_EQ(scene["shadowbench_scene"], 1);
  EXPECT_EQ(scene["items"][0]["object"], "flat_torus");
  EXPECT_EQ(scene["items"][0]["params"]["resolution_u"], "12");
  RunResult b = run_shadowbench("--headless --ticks 200 --profile " + path("p.json") + " --report " + path("b.json"));
  ASSERT_EQ(b.rc, 0) << b.output;
  json ja = read_json(path("a.json")), jb = read_json(path("b.json"));
  EXPECT_EQ(ja["items"], jb["items"]);
  EXPECT_EQ(jb["device"], "simulated");
  EXPECT_EQ(jb["mode"], "inspect");
  // The same workshop gives the same forces, unless a wall-clock stall or overrun (a busy
  // machine) zeroed a tick in one of the runs: the safety filter's doing, not the files'.
  auto disturbed = [](const json& j) {
    return j["safety"]["stalls"].get<int>() + j["safety"]["overruns"].get<int>() > 0;
  };
  if (!disturbed(ja) && !disturbed(jb))
    EXPECT_DOUBLE_EQ(ja["force_n"]["max"].get<double>(), jb["force_n"]["max"].get<double>());
  else
    GTEST_LOG_(INFO) << "a run stalled on this machine: not comparing its forces";
  // Saving where it cannot be written says where and why, and fails the run.
  RunResult c = run_shadowbench("--headless --ticks 1 --object flat_torus --save-scene /nonexistent-dir/s.json");
  EXPECT_NE(c.rc, 0);
  EXPECT_NE(c.output.find("/nonexistent-dir/s.json"), std::string::npos) << c.output;
}

TEST_F(ScriptedRun, info_names_the_knot_and_export_round_trips_through_oogl_file) {
  // The documented keys, for a curve (the docs' example trefoil) and a surface.
  RunResult k = run_shadowbench(std::string("--plugin-dir ") + SB_EXAMPLE_PLUGIN_DIR +
                                " --object hello_curve --view yz=0.4 --info --json");
  ASSERT_EQ(k.rc, 0) << k.output;
  json kj = json::parse(k.output.substr(k.output.find('{')));
  const json& knot = kj["items"][0];
  for (const char* key : {"id", "object", "vertices", "faces", "components", "crossings", "writhe", "gauss", "pd",
                          "alexander", "jones", "name", "self_intersection_curves", "embedded"})
    EXPECT_TRUE(knot.contains(key)) << key;
  EXPECT_EQ(knot["name"], "3_1");
  EXPECT_EQ(std::abs(knot["writhe"].get<int>()), 3);
  EXPECT_EQ(knot["embedded"], true);
  // Export the torus as 4OFF and read it back through the oogl_file object.
  RunResult e = run_shadowbench("--object flat_torus:resolution_u=10,resolution_v=8 --export 4off --out " +
                                path("t.4off"));
  ASSERT_EQ(e.rc, 0) << e.output;
  RunResult a = run_shadowbench("--object flat_torus:resolution_u=10,resolution_v=8 --view xw=0.7 --info --json");
  RunResult b = run_shadowbench("--object oogl_file:path=" + path("t.4off") + " --view xw=0.7 --info --json");
  ASSERT_EQ(a.rc, 0) << a.output;
  ASSERT_EQ(b.rc, 0) << b.output;
  json ja = json::parse(a.output.substr(a.output.find('{'))), jb = json::parse(b.output.substr(b.output.find('{')));
  for (const char* key : {"vertices", "faces", "self_intersection_curves", "embedded"})
    EXPECT_EQ(ja["items"][0][key], jb["items"][0][key]) << key;
  EXPECT_GT(ja["items"][0]["self_intersection_curves"].get<int>(), 0) << "the torus's shadow crosses itself";
  RunResult bad = run_shadowbench("--object flat_torus --export 3ds --out " + path("x"));
  EXPECT_NE(bad.rc, 0);
  EXPECT_NE(bad.output.find("unknown export format '3ds'"), std::string::npos) << bad.output;
}

TEST_F(ScriptedRun, a_recorded_session_replays_to_the_same_states) {
  const std::string scene = "--headless --ticks 1200 --object flat_torus --no-sonifier ";
  RunResult a = run_shadowbench(scene + "--device simulated:figure=lissajous,size_m=0.05 --record " + path("a.trace"));
  ASSERT_EQ(a.rc, 0) << a.output;
  RunResult b = run_shadowbench(scene + "--device replay:file=" + path("a.trace") + " --record " + path("b.trace"));
  ASSERT_EQ(b.rc, 0) << b.output;
  // The states (time, position, velocity, buttons, flags, heat: the first ten columns) come
  // back bit for bit; the forces differ because a replay has no motors to send them to.
  auto states = [](const std::string& file) {
    std::ifstream in(file);
    std::vector<std::string> rows;
    for (std::string line; std::getline(in, line);) {
      if (line.empty() || line[0] == '#') continue;
      size_t cut = 0;
      for (int commas = 0; commas < 10 && cut != std::string::npos; ++commas) cut = line.find(',', cut + 1);
      rows.push_back(line.substr(0, cut));
    }
    return rows;
  };
  const auto ra = states(path("a.trace")), rb = states(path("b.trace"));
  ASSERT_GT(ra.size(), 1000u);
  EXPECT_EQ(ra, rb);
}

TEST_F(ScriptedRun, best_view_untangles_a_cluttered_view_and_keeps_the_knot) {
  // Looking at 6_2 nearly edge-on gives a diagram with many crossings; the best view
  // ([3.5]) finds one with the minimal six, and the knot is still 6_2.
  RunResult a = run_shadowbench("--object knot:name=6_2 --view yz=1.5 --info --json");
  RunResult b = run_shadowbench("--object knot:name=6_2 --view yz=1.5 --best-view --info --json");
  ASSERT_EQ(a.rc, 0) << a.output;
  ASSERT_EQ(b.rc, 0) << b.output;
  json ja = json::parse(a.output.substr(a.output.find('{'))), jb = json::parse(b.output.substr(b.output.find('{')));
  EXPECT_GT(ja["items"][0]["crossings"].get<int>(), 6);
  EXPECT_EQ(jb["items"][0]["crossings"].get<int>(), 6);
  EXPECT_EQ(ja["items"][0]["name"], "6_2");
  EXPECT_EQ(jb["items"][0]["name"], "6_2");
  EXPECT_EQ(ja["items"][0]["jones"], jb["items"][0]["jones"]);
  // A scripted run turns there smoothly and ends at the same view; the saved scene keeps
  // the render modes.
  RunResult c = run_shadowbench("--headless --frames 90 --object knot:name=6_2 --view yz=1.5 --best-view "
                                "--render knot_diagram --save-scene " + path("s.json"));
  ASSERT_EQ(c.rc, 0) << c.output;
  RunResult d = run_shadowbench("--scene " + path("s.json") + " --info --json");
  ASSERT_EQ(d.rc, 0) << d.output;
  json jd = json::parse(d.output.substr(d.output.find('{')));
  EXPECT_EQ(jd["items"][0]["crossings"], 6);
  EXPECT_TRUE(read_json(path("s.json"))["render"].contains("knot_diagram"));
}

TEST_F(ScriptedRun, tracing_the_trefoil_diagram_says_over_and_under_in_gauss_code_order) {
  // The knot's points, its Gauss code in this view, and the device calibration.
  const std::string knot = "--object knot:name=3_1 ";
  ASSERT_EQ(run_shadowbench(knot + "--export knot --out " + path("k.txt")).rc, 0);
  RunResult info = run_shadowbench(knot + "--info --json");
  ASSERT_EQ(info.rc, 0) << info.output;
  const std::string gauss =
      json::parse(info.output.substr(info.output.find('{')))["items"][0]["gauss"].get<std::string>();
  std::vector<bool> expected_over;
  {
    std::stringstream ss(gauss);
    for (int c; ss >> c;) expected_over.push_back(c > 0);  // Regina's sign: + over, - under
  }
  ASSERT_EQ(expected_over.size(), 6u) << gauss;
  RunResult cal = run_shadowbench("--headless " + knot + "--ticks 1 --device simulated --no-sonifier --report " +
                                  path("cal.json"));
  ASSERT_EQ(cal.rc, 0) << cal.output;
  const double su_per_m = read_json(path("cal.json"))["calibration"]["su_per_m"].get<double>();
  // A scripted hand that walks once along the curve from its point 0 in 5 s.
  std::vector<std::array<double, 3>> pts;
  {
    std::ifstream in(path("k.txt"));
    for (std::string line; std::getline(in, line);) {
      if (line.empty() || line[0] == '#') continue;
      std::array<double, 3> p{};
      std::istringstream(line) >> p[0] >> p[1] >> p[2];
      pts.push_back(p);
    }
  }
  ASSERT_GT(pts.size(), 100u);
  {
    std::ofstream csv(path("walk.csv"));
    const double t0 = 0.5, walk = 5.0;
    for (size_t i = 0; i <= pts.size(); ++i) {
      const auto& p = pts[i % pts.size()];
      csv << t0 + walk * double(i) / double(pts.size()) << "," << p[0] / su_per_m << "," << p[1] / su_per_m << ","
          << p[2] / su_per_m << "\n";
    }
  }
  RunResult r = run_shadowbench("--headless " + knot + "--ticks 5800 --mode sticky --device simulated:path=" +
                                path("walk.csv") + " --sonifier crossing_words --audio-out " + path("words.wav") +
                                " --report " + path("r.json"));
  ASSERT_EQ(r.rc, 0) << r.output;
  std::vector<bool> said_over;
  std::vector<double> event_t;
  const json report = read_json(path("r.json"));
  for (const json& e : report["events"]) {
    if (e["type"] != "crossing") continue;
    said_over.push_back(e["over"].get<bool>());
    event_t.push_back(e["t"].get<double>());
  }
  EXPECT_EQ(said_over, expected_over) << "the over/under sequence of one walk should be the Gauss code's";
  // A word burst at each event: 20 ms RMS envelope, onsets matched after aligning the first.
  sb::audio::WavData wav;
  std::string error;
  ASSERT_TRUE(sb::audio::read_wav(path("words.wav"), &wav, &error)) << error;
  const size_t win = wav.rate_hz / 50;
  // A burst ends after 250 ms of quiet, so the syllables of one word count once (words
  // last 0.3 s; crossings here come 0.7 s or more apart).
  std::vector<double> onsets;
  double last_loud = -1.0;
  for (size_t start = 0; start + win <= wav.frames(); start += win) {
    double e = 0;
    for (size_t i = start; i < start + win; ++i) e += double(wav.mono(i)) * wav.mono(i);
    const double t = double(start) / wav.rate_hz;
    if (std::sqrt(e / double(win)) > 0.02) {
      if (last_loud < 0 || t - last_loud > 0.25) onsets.push_back(t);
      last_loud = t;
    }
  }
  ASSERT_EQ(onsets.size(), event_t.size()) << "one word per crossing";
  // Within a quarter second: the run is paced to the clock, and on a loaded machine (ASan,
  // tests in parallel) it can lag the audio by ~0.1 s; crossings here are 0.7 s or more
  // apart, so a burst that close belongs to its crossing and no other.
  for (size_t i = 1; i < onsets.size(); ++i)
    EXPECT_NEAR(onsets[i] - onsets[0], event_t[i] - event_t[0], 0.25) << "word " << i;
}

TEST_F(ScriptedRun, a_profile_calibration_maps_the_device_and_is_saved_back) {
  {
    std::ofstream f(path("p.json"));
    f << "{\n  \"shadowbench_profile\": 1,\n  \"device\": {\"id\": \"simulated\", \"params\": {\"figure\": \"still\", "
         "\"centre_x_m\": 0.05}},\n  \"calibration\": {\"su_per_m\": 20, \"centre_m\": [0.01, 0, 0], "
         "\"axes\": \"xzy\", \"signs\": [1, 1, -1]}\n}\n";
  }
  RunResult r = run_shadowbench("--headless --ticks 300 --profile " + path("p.json") + " --object flat_torus --report " +
                                path("r.json") + " --save-profile " + path("saved.json"));
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_DOUBLE_EQ(read_json(path("r.json"))["calibration"]["su_per_m"].get<double>(), 20.0);
  const json saved = read_json(path("saved.json"))["calibration"];
  EXPECT_EQ(saved["axes"], "xzy");
  EXPECT_EQ(saved["signs"][2], -1.0);
  // A calibration that is not a permutation of the axes is refused with file and line.
  {
    std::ofstream f(path("bad.json"));
    f << "{\n  \"shadowbench_profile\": 1,\n  \"calibration\": {\n    \"axes\": \"xxy\"\n  }\n}\n";
  }
  RunResult bad = run_shadowbench("--headless --ticks 1 --profile " + path("bad.json"));
  EXPECT_NE(bad.rc, 0);
  EXPECT_NE(bad.output.find(path("bad.json") + ":4: axes must be a permutation"), std::string::npos) << bad.output;
}

}  // namespace
