#include "cli.h"
#include "servo_rate.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <cstring>

namespace sb::app {

namespace {
const char* usage_template();
}  // namespace

const char* usage_text() {
  // The modes' list comes from the same table as the parser (render_options.cpp).
  static const std::string text = [] {
    std::string t = usage_template();
    const std::string key = "%RENDER_HELP%";
    t.replace(t.find(key), key.size(), render::render_options_help());
    return t;
  }();
  return text.c_str();
}

namespace {

const char* usage_template() {
  return R"(Usage: shadowbench [options]

Shadowbench: touch mathematical objects through their shadows (3D knots through 2D
diagrams, surfaces in R^4 through their 3D projections).

Scene
  --profile F               workshop profile (JSON): plugins, scene, device, mode, sonifiers, keys
  --scene F                 scene file (JSON): items, their parameters, the 4D view
  --object ID[:k=v,...]     add an object item (repeatable), e.g. flat_torus:resolution_u=60
  --view PLANE=RAD,...      4D orientation by plane rotations, applied left to right
                            (planes xy yz zx xw yw zw), e.g. --view xw=0.7,yz=0.3
  --best-view               turn to the most informative view first: for curves the knot
                            viewpoint quality [3.5], for surfaces the largest shadow of the
                            neighbourhood under the probe (smoothly over a second; at once
                            with --info and --export)
  --mode ID[:k=v,...]       interaction mode, e.g. inspect
  --device ID[:k=v,...]     device, e.g. mouse, simulated:figure=circle
  --sonifier ID[:k=v,...]   add a sonifier (repeatable), e.g. depth_tone
  --no-sonifier             no sonifiers (overrides the profile)
  --render MODE[:k=v,...],...  visual modes, combinable, on top of the profile's and scene's
                            "render"; e.g. --render depth_color:map=viridis,screen_door:t=0.4,wireframe
                            (a k=v after a mode belongs to it). Modes and defaults:
%RENDER_HELP%
Plugins
  --plugin-path A:B         replace the plugin search path (also SHADOWBENCH_PLUGIN_PATH)
  --plugin-dir D            add a plugin folder (repeatable)
  --list-plugins [--json]   list every plugin file found: loaded, or refused and why
                            (with --json also each plugin's name, description and parameters)
  --describe ID [--json]    a plugin's name, kind, description and parameters (type, range,
                            default, unit, flags)
  --validate-plugin FILE [--json]  check a plugin library against the ABI in child processes
                            (lifetimes, call orders, parameters, determinism, tick time,
                            threads, struct sizes, exceptions); exit status 1 on any failure
  --validate-tick-samples N ticks per timing round of --validate-plugin (default 10000)
  --validate-params k=v,... parameters set on every instance the validator makes (a plugin
                            that needs one to work, e.g. oogl_file's path)
  --new-plugin KIND NAME    write a plugin folder (KIND object, mode, device or sonifier) that
                            builds against the installed package; into --out-dir (default .)
  --watch                   reload a plugin whose file changes, keeping its instances' parameters

Inspecting and exporting (no window, no servo loop)
  --info [--json]           per item: vertices, faces, components, crossings, writhe, Gauss and PD
                            codes, Jones and Alexander polynomials and the catalogue name (curves),
                            shadow self-intersection curves and the R^4 embedding check (surfaces),
                            all under the current --view
  --export FORMAT --out F   write 4off or 4mesh (one surface), obj or stl (the 3D shadow), knot
                            (curve points, KnotPlot text) or crossings (JSON) under the current --view

Scripted runs (lockstep time: the same inputs give the same report)
  --headless                open no window (rendering for --screenshot still needs a display
                            or Xvfb: xvfb-run shadowbench ...)
  --ticks N                 run N servo ticks (1 ms each at the default rate)
  --frames N                render N frames (one per 1/60 s of servo time)
  --screenshot F.png        save the last frame as PNG
  --size WxH                window / screenshot size (default 1024x768)
  --screenshot-size WxH     render the screenshot offscreen at this size, whatever the window's
                            (the scene and overlays; the UI panels are not in it)
  --show-ui                 draw the panels in scripted frames (for screenshots of the UI)
  --audio-out F.wav         write the sound to a WAV file (OpenAL Soft's wave writer;
                            the run is paced to real time so the sound has its true length)
  --report F.json           write ticks, frames, tick times, forces, safety and events
  --record F                record the device's stream (states and the forces sent) as a trace
                            that --device replay:file=F plays back (docs/DEVICES.md)
  --step TICK:ACTION        (repeatable) undo or redo the last edit at servo tick TICK,
                            e.g. --step 500:undo --step 800:redo
  --save-scene F            on exit, save the scene (items, parameters, 4D view, edited
                            geometry: curves inline, surfaces as F's stem.ID.4off), atomically
  --save-profile F          on exit, save the workshop profile (plugins, device, mode, sonifiers)
  --tick-budget-us N        servo tick budget; a longer mode call zeroes the force (default 1000)
  --servo-rate HZ           servo rate (default 1000)
  --demo                    the scripted demo of the default workshop (what ./run.sh runs
                            without a display); outputs go to --out-dir (default ./shadowbench-demo)
  --out-dir D               where --demo writes its pictures, sound and report

Workshops (docs/USER.md, "Running a workshop")
  --list-profiles [--json]  the profiles the chooser offers (started without --profile, with a display)
  --station N               start at the profile's station N (1-based); PageDown/N and
                            PageUp/P step through the stations in the window
  --presenter               open a presenter window: the view alone, on a second monitor if any
  --state-dir D             autosave folder (default $XDG_STATE_HOME/shadowbench)
  --autosave S              autosave the scene every S seconds (default 30 in a window; 0: off)
  --restore                 load the scene a session that did not shut down cleanly autosaved
  --record-session F        record the session (commands, views, frames) to F, the device to F.trace
  --replay-session F        replay a recorded session (a scripted run); with --frames-out
  --frames-out D            save every rendered frame as D/frame_000001.png, ...
  --lead HOST[:PORT]        publish profile, station, view and scene to an MQTT broker (port 1883)
  --follow HOST[:PORT]      follow a leader through the broker: apply its station, view and scene
  --room NAME               the room (topic shadowbench/NAME/...) for --lead and --follow

  --version                 print the version and ABI
  --help                    this text

Interactive keys: drag rotates the shadow in 3D, shift-drag (or right-drag) rotates in the
XW/YW planes, wheel zooms, F12 saves a screenshot, R resets the view, Esc quits.
Docs: docs/USER.md (workshops), docs/ABI.md (writing plugins), docs/PLUGINS.md (plugin
authors' tools), docs/FORMATS.md (files).
)";
}

bool parse_u64(const char* s, uint64_t* out) {
  const char* end = s + std::strlen(s);
  auto [p, ec] = std::from_chars(s, end, *out);
  return ec == std::errc() && p == end;
}
bool parse_double(const char* s, double* out) {
  const char* end = s + std::strlen(s);
  auto [p, ec] = std::from_chars(s, end, *out);
  return ec == std::errc() && p == end;
}

}  // namespace

std::optional<PluginChoice> parse_plugin_choice(const std::string& text, std::string* error) {
  PluginChoice c;
  size_t colon = text.find(':');
  c.id = text.substr(0, colon);
  if (c.id.empty()) {
    *error = "'" + text + "' has no plugin id before ':'";
    return std::nullopt;
  }
  if (colon == std::string::npos) return c;
  std::string rest = text.substr(colon + 1);
  size_t start = 0;
  while (start < rest.size()) {
    size_t comma = rest.find(',', start);
    if (comma == std::string::npos) comma = rest.size();
    std::string kv = rest.substr(start, comma - start);
    size_t eq = kv.find('=');
    if (eq == std::string::npos || eq == 0) {
      *error = "'" + kv + "' in '" + text + "' is not key=value";
      return std::nullopt;
    }
    c.params.emplace_back(kv.substr(0, eq), kv.substr(eq + 1));
    start = comma + 1;
  }
  return c;
}

std::optional<Options> parse_command_line(int argc, const char* const* argv, std::string* error) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&](const char** out) {
      if (i + 1 >= argc) {
        *error = arg + " needs a value (see --help)";
        return false;
      }
      *out = argv[++i];
      return true;
    };
    auto choice = [&](std::optional<PluginChoice>* out) {
      const char* v;
      if (!value(&v)) return false;
      *out = parse_plugin_choice(v, error);
      if (!*out) *error = arg + ": " + *error;
      return out->has_value();
    };
    const char* v = nullptr;
    std::optional<PluginChoice> c;
    if (arg == "--help" || arg == "-h") o.help = true;
    else if (arg == "--version") o.version = true;
    else if (arg == "--list-plugins") o.list_plugins = true;
    else if (arg == "--json") o.json = true;
    else if (arg == "--headless") o.headless = true;
    else if (arg == "--demo") o.demo = true;
    else if (arg == "--show-ui") o.show_ui = true;
    else if (arg == "--no-sonifier") o.no_sonifiers = true;
    else if (arg == "--list-profiles") o.list_profiles = true;
    else if (arg == "--restore") o.restore = true;
    else if (arg == "--presenter") o.presenter = true;
    else if (arg == "--state-dir") { if (!value(&v)) return std::nullopt; o.state_dir = v; }
    else if (arg == "--record-session") { if (!value(&v)) return std::nullopt; o.record_session = v; }
    else if (arg == "--replay-session") { if (!value(&v)) return std::nullopt; o.replay_session = v; }
    else if (arg == "--frames-out") { if (!value(&v)) return std::nullopt; o.frames_out = v; }
    else if (arg == "--lead") { if (!value(&v)) return std::nullopt; o.lead = v; }
    else if (arg == "--follow") { if (!value(&v)) return std::nullopt; o.follow = v; }
    else if (arg == "--room") {
      if (!value(&v)) return std::nullopt;
      o.room = v;
      if (o.room.empty() || o.room.find_first_of("/#+") != std::string::npos) {
        *error = "--room needs a name without '/', '#' or '+', got '" + o.room + "'";
        return std::nullopt;
      }
    }
    else if (arg == "--station") {
      if (!value(&v)) return std::nullopt;
      if (!parse_u64(v, &o.station) || o.station == 0) {
        *error = "--station needs a station number from 1, got '" + std::string(v) + "'";
        return std::nullopt;
      }
    }
    else if (arg == "--autosave") {
      double d = 0;
      if (!value(&v)) return std::nullopt;
      if (!parse_double(v, &d) || !(d >= 0) || !std::isfinite(d)) {
        *error = "--autosave needs a number of seconds (0: off), got '" + std::string(v) + "'";
        return std::nullopt;
      }
      o.autosave_s = d;
    }
    else if (arg == "--profile") { if (!value(&v)) return std::nullopt; o.profile = v; }
    else if (arg == "--scene") { if (!value(&v)) return std::nullopt; o.scene = v; }
    else if (arg == "--view") { if (!value(&v)) return std::nullopt; o.view = v; }
    else if (arg == "--render") {
      if (!value(&v)) return std::nullopt;
      render::RenderOptions r = o.render.value_or(render::RenderOptions{});
      std::string why;
      if (!render::parse_render_options(v, &r, &why)) {
        *error = "--render: " + why;
        return std::nullopt;
      }
      o.render = r;
      o.render_text += (o.render_text.empty() ? "" : ",") + std::string(v);
    }
    else if (arg == "--screenshot") { if (!value(&v)) return std::nullopt; o.screenshot = v; }
    else if (arg == "--audio-out") { if (!value(&v)) return std::nullopt; o.audio_out = v; }
    else if (arg == "--report") { if (!value(&v)) return std::nullopt; o.report = v; }
    else if (arg == "--info") o.info = true;
    else if (arg == "--best-view") o.best_view = true;
    else if (arg == "--export") { if (!value(&v)) return std::nullopt; o.export_format = v; }
    else if (arg == "--out") { if (!value(&v)) return std::nullopt; o.export_out = v; }
    else if (arg == "--record") { if (!value(&v)) return std::nullopt; o.record = v; }
    else if (arg == "--save-scene") { if (!value(&v)) return std::nullopt; o.save_scene = v; }
    else if (arg == "--save-profile") { if (!value(&v)) return std::nullopt; o.save_profile = v; }
    else if (arg == "--out-dir") { if (!value(&v)) return std::nullopt; o.out_dir = v; }
    else if (arg == "--plugin-path") { if (!value(&v)) return std::nullopt; o.plugin_path = v; }
    else if (arg == "--plugin-dir") { if (!value(&v)) return std::nullopt; o.plugin_dirs.push_back(v); }
    else if (arg == "--object" || arg == "--sonifier") {
      if (!choice(&c)) return std::nullopt;
      (arg == "--object" ? o.objects : o.sonifiers).push_back(*c);
    }
    else if (arg == "--mode") { if (!choice(&o.mode)) return std::nullopt; }
    else if (arg == "--device") { if (!choice(&o.device)) return std::nullopt; }
    else if (arg == "--ticks" || arg == "--frames") {
      uint64_t n = 0;
      if (!value(&v)) return std::nullopt;
      if (!parse_u64(v, &n)) {
        *error = arg + " needs a whole number, got '" + v + "'";
        return std::nullopt;
      }
      (arg == "--ticks" ? o.ticks : o.frames) = n;
    }
    else if (arg == "--step") {
      if (!value(&v)) return std::nullopt;
      const std::string text = v;
      const size_t colon = text.find(':');
      const std::string tick = text.substr(0, colon);
      const std::string action = colon == std::string::npos ? "" : text.substr(colon + 1);
      char* end = nullptr;
      errno = 0;
      const unsigned long long n = std::strtoull(tick.c_str(), &end, 10);
      if (tick.empty() || *end != '\0' || errno == ERANGE || tick[0] == '-' || (action != "undo" && action != "redo")) {
        *error = "--step '" + text + "': expected TICK:undo or TICK:redo (TICK a whole number of servo ticks)";
        return std::nullopt;
      }
      Options::Step st{uint64_t(n), action};
      o.steps.insert(std::upper_bound(o.steps.begin(), o.steps.end(), st,
                                      [](const Options::Step& a, const Options::Step& b) { return a.tick < b.tick; }),
                     st);
    }
    else if (arg == "--tick-budget-us" || arg == "--servo-rate") {
      double d = 0;
      if (!value(&v)) return std::nullopt;
      // from_chars reads "inf": a rate of inf Hz made every tick's period 0.
      if (!parse_double(v, &d) || !(d > 0) || !std::isfinite(d)) {
        *error = arg + " needs a positive number, got '" + v + "'";
        return std::nullopt;
      }
      if (arg == "--servo-rate" && !servo_rate_ok(d)) {
        *error = "--servo-rate " + std::string(v) + ": " + SERVO_RATE_RANGE;
        return std::nullopt;
      }
      (arg == "--tick-budget-us" ? o.tick_budget_us : o.servo_rate_hz) = d;
    }
    else if (arg == "--size" || arg == "--screenshot-size") {
      if (!value(&v)) return std::nullopt;
      int w = 0, h = 0;
      if (std::sscanf(v, "%dx%d", &w, &h) != 2 || w < 16 || h < 16 || w > 8192 || h > 8192) {
        *error = arg + " needs WxH between 16 and 8192, got '" + v + "'";
        return std::nullopt;
      }
      if (arg == "--size") o.size_given = true;
      (arg == "--size" ? o.width : o.shot_width) = w;
      (arg == "--size" ? o.height : o.shot_height) = h;
    }
    else if (arg == "--watch") o.watch = true;
    else if (arg == "--describe") { if (!value(&v)) return std::nullopt; o.describe = v; }
    else if (arg == "--validate-plugin") { if (!value(&v)) return std::nullopt; o.validate_plugin = v; }
    else if (arg == "--validate-params") {
      if (!value(&v)) return std::nullopt;
      std::string why;
      if (!parse_plugin_choice(std::string("x:") + v, &why)) {
        *error = "--validate-params: " + why;
        return std::nullopt;
      }
      o.validate_params = v;
    }
    else if (arg == "--validate-tick-samples") {
      uint64_t n = 0;
      if (!value(&v)) return std::nullopt;
      if (!parse_u64(v, &n) || n < 10 || n > 10000000) {
        *error = arg + " needs a whole number from 10 to 10000000, got '" + v + "'";
        return std::nullopt;
      }
      o.validate_tick_samples = uint32_t(n);
    }
    else if (arg == "--new-plugin") {
      const char* kind = nullptr;
      const char* name = nullptr;
      if (!value(&kind) || !value(&name)) {
        *error = "--new-plugin needs KIND and NAME, e.g. --new-plugin object my_knot";
        return std::nullopt;
      }
      o.new_plugin = {kind, name};
    }
    else {
      *error = "unknown argument '" + arg + "' (see --help)";
      return std::nullopt;
    }
  }
  if (!o.lead.empty() && !o.follow.empty()) {
    *error = "--lead and --follow exclude each other: a station leads or follows";
    return std::nullopt;
  }
  if (!o.export_format.empty() && o.export_out.empty()) {
    *error = "--export needs --out FILE";
    return std::nullopt;
  }
  return o;
}

}  // namespace sb::app
