#include "demo.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "app.h"

namespace sb::app {

namespace {

struct Step {
  std::string output;       // file name in the output folder
  std::string what;         // the listing's line
  std::vector<std::string> args;
};

}  // namespace

int run_demo(const Options& base) {
  const std::string dir = base.out_dir.empty() ? "shadowbench-demo" : base.out_dir;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    std::fprintf(stderr, "shadowbench: %s: cannot create the output folder: %s\n", dir.c_str(), ec.message().c_str());
    return 1;
  }
  const std::string d = dir + "/";
  const std::string walk = "simulated:figure=trace,speed_m_per_s=0.15";
  const std::vector<Step> steps = {
      {"knot_diagram.png", "the trefoil as a knot diagram (under-strands broken), named in the panel",
       {"--object", "knot:name=3_1", "--render", "knot_diagram:width=4", "--best-view", "--show-ui", "--frames", "60",
        "--no-sonifier", "--screenshot", d + "knot_diagram.png"}},
      {"spun_knot.png", "the spun trefoil in 4D in depth colour (viridis), crossing marks (near sheet blue, far red) in its hole",
       {"--object", "spun_knot:knot=3_1", "--view", "xw=0.9,yz=1.0", "--render", "depth_color:map=viridis,crossing_marks",
        "--show-ui", "--frames", "30", "--no-sonifier", "--screenshot", d + "spun_knot.png"}},
      {"torus_trail.png", "the probe's trail (in its depth colour) on the flat torus, walked by the simulated hand",
       {"--device", "simulated:figure=trace,speed_m_per_s=0.1", "--render", "probe_trail:width=4", "--show-ui",
        "--frames", "240", "--screenshot", d + "torus_trail.png", "--audio-out", d + "torus_depth_tone.wav", "--report",
        d + "torus_report.json"}},
      {"torus_depth_tone.wav", "the sound of that walk: depth_tone, pitch following the probe's 4D depth", {}},
      {"trefoil_words.wav", "the trefoil walked in sticky mode: 'over'/'under' at each crossing and its Gauss code",
       {"--headless", "--object", "knot:name=3_1", "--mode", "sticky", "--device", walk, "--sonifier", "crossing_words",
        "--sonifier", "gauss_narrator:speak_numbers=true", "--ticks", "9000", "--audio-out", d + "trefoil_words.wav",
        "--report", d + "trefoil_report.json"}},
      {"trefoil_report.json", "the trefoil walk's report: contacts, crossings in order, the Gauss code, timings", {}},
  };
  int failed = 0;
  for (const Step& s : steps) {
    if (s.args.empty()) continue;  // written by the step before
    std::vector<std::string> argv = {"shadowbench"};
    argv.insert(argv.end(), s.args.begin(), s.args.end());
    if (base.plugin_path) argv.insert(argv.end(), {"--plugin-path", *base.plugin_path});
    for (const std::string& p : base.plugin_dirs) argv.insert(argv.end(), {"--plugin-dir", p});
    std::vector<const char*> cargv;
    for (const std::string& a : argv) cargv.push_back(a.c_str());
    std::string error;
    auto o = parse_command_line(int(cargv.size()), cargv.data(), &error);
    if (!o) {
      std::fprintf(stderr, "shadowbench demo: %s\n", error.c_str());
      ++failed;
      continue;
    }
    std::printf("shadowbench demo: %s\n", s.output.c_str());
    std::fflush(stdout);
    std::fflush(stderr);
    // Each step in its own process: OpenAL Soft reads its configuration (the WAV writer's
    // file) once per process, and a step's failure stays its own.
    const pid_t child = fork();
    if (child == 0) {
      int rc = 1;
      {
        Application app(std::move(*o));
        rc = app.run();
      }
      std::fflush(nullptr);
      _exit(rc);
    }
    int status = 0;
    if (child < 0 || waitpid(child, &status, 0) != child || !WIFEXITED(status) || WEXITSTATUS(status) != 0) ++failed;
  }
  std::printf("\nShadowbench demo done (outputs in %s):\n", dir.c_str());
  for (const Step& s : steps) {
    const bool there = std::filesystem::exists(d + s.output);
    std::printf("  %-22s %s%s\n", s.output.c_str(), s.what.c_str(), there ? "" : "  [MISSING]");
    if (!there) ++failed;
  }
  return failed == 0 ? 0 : 1;
}

}  // namespace sb::app
