// The command line: every interactive choice can be made here, so runs can be scripted.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "render/render_options.h"

namespace sb::app {

// "id:k=v,k=v" as given on the command line or in a profile.
struct PluginChoice {
  std::string id;
  std::vector<std::pair<std::string, std::string>> params;
  // "FILE:LINE" of the choice and of each parameter value (parallel to params) when a
  // profile gave it, for messages; empty from the command line.
  std::string source = {};
  std::vector<std::string> param_sources = {};
};

struct Options {
  std::string profile;                  // --profile F
  std::string scene;                    // --scene F
  std::vector<PluginChoice> objects;    // --object ID[:k=v,...]  (repeatable)
  std::string view;                     // --view xw=0.7,yz=0.3
  std::optional<PluginChoice> mode;     // --mode ID[:k=v,...]
  std::optional<PluginChoice> device;   // --device ID[:k=v,...]
  std::vector<PluginChoice> sonifiers;  // --sonifier ID[:k=v,...] (repeatable)
  bool no_sonifiers = false;            // --no-sonifier
  std::optional<std::string> plugin_path;  // --plugin-path A:B (replaces the default)
  std::vector<std::string> plugin_dirs;    // --plugin-dir D (adds)
  bool list_plugins = false;            // --list-plugins
  bool json = false;                    // --json
  bool headless = false;                // --headless
  std::optional<uint64_t> ticks;        // --ticks N
  std::optional<uint64_t> frames;       // --frames N
  std::string screenshot;               // --screenshot F.png
  int width = 1024, height = 768;       // --size WxH
  bool size_given = false;              // --size was given (a replay keeps the recorded size otherwise)
  int shot_width = 0, shot_height = 0;  // --screenshot-size WxH (0: the window's size)
  std::string audio_out;                // --audio-out F.wav
  std::string report;                   // --report F.json
  std::string record;                   // --record F: the device's stream as a replay trace
  std::string save_scene;               // --save-scene F: the scene as it is at the end
  std::string save_profile;             // --save-profile F: the workshop as it is at the end
  double tick_budget_us = 1000;         // --tick-budget-us N
  double servo_rate_hz = 1000;          // --servo-rate N
  std::optional<render::RenderOptions> render;  // --render a,b:k=v,... (on top of profile, scene)
  std::string render_text;              // the --render text as given (repeats joined by ',')
  bool show_ui = false;                 // --show-ui: draw the panels in scripted frames too
  bool demo = false;                    // --demo: the scripted default-workshop demo
  std::string out_dir;                  // --out-dir D (demo outputs)
  bool info = false;                    // --info [--json]
  bool best_view = false;               // --best-view: start by turning to the best view
  std::string export_format;            // --export FORMAT
  std::string export_out;               // --out FILE
  // Workshops (docs/USER.md, "Running a workshop")
  uint64_t station = 0;                 // --station N: start at the profile's station N (1-based); 0: the first
  bool list_profiles = false;           // --list-profiles [--json]: what the chooser offers
  std::string state_dir;                // --state-dir D: autosave and crash marker (default $XDG_STATE_HOME/shadowbench)
  std::optional<double> autosave_s;     // --autosave S: autosave period [s] (interactive default 30; 0 off)
  bool restore = false;                 // --restore: load the scene a crashed session autosaved
  std::string record_session;           // --record-session F: commands, views and frames (+ F.trace)
  std::string replay_session;           // --replay-session F: play a recorded session back (scripted)
  std::string frames_out;               // --frames-out D: every rendered frame as D/frame_NNNNNN.png
  bool presenter = false;               // --presenter: a second window with the view alone
  std::string lead;                     // --lead HOST[:PORT]: publish this station's workshop over MQTT
  std::string follow;                   // --follow HOST[:PORT]: apply a leader's workshop
  std::string room = "default";         // --room NAME: the MQTT topic prefix's room
  // --step TICK:ACTION (repeatable): an edit step of a scripted run, at the first control
  // step at or after servo tick TICK; ACTION is "undo" or "redo". In tick order.
  struct Step {
    uint64_t tick = 0;
    std::string action;
  };
  std::vector<Step> steps;
  bool version = false;                 // --version
  bool help = false;                    // --help
  // Plugin authors' tools (docs/PLUGINS.md)
  std::string describe;                 // --describe ID [--json]
  std::string validate_plugin;          // --validate-plugin FILE [--json]
  uint32_t validate_tick_samples = 10000;  // --validate-tick-samples N (ticks per timing round)
  std::string validate_params;          // --validate-params k=v,...: set on every instance validated
  std::vector<std::string> new_plugin;  // --new-plugin KIND NAME [--out-dir D]
  bool watch = false;                   // --watch: reload a plugin file when it changes
  // A scripted run: lockstep time, no interaction, fixed outputs.
  bool scripted() const { return ticks.has_value() || frames.has_value() || demo || !replay_session.empty(); }
};

// Parses argv; on error returns nullopt with *error a sentence naming the argument.
std::optional<Options> parse_command_line(int argc, const char* const* argv, std::string* error);
// "flat_torus:resolution_u=40,radius_v=0.5"; error names the bad piece.
std::optional<PluginChoice> parse_plugin_choice(const std::string& text, std::string* error);
const char* usage_text();

}  // namespace sb::app
