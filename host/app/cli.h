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
  // --step TICK:ACTION (repeatable): an edit step of a scripted run, at the first control
  // step at or after servo tick TICK; ACTION is "undo" or "redo". In tick order.
  struct Step {
    uint64_t tick = 0;
    std::string action;
  };
  std::vector<Step> steps;
  bool version = false;                 // --version
  bool help = false;                    // --help
  // A scripted run: lockstep time, no interaction, fixed outputs.
  bool scripted() const { return ticks.has_value() || frames.has_value() || demo; }
};

// Parses argv; on error returns nullopt with *error a sentence naming the argument.
std::optional<Options> parse_command_line(int argc, const char* const* argv, std::string* error);
// "flat_torus:resolution_u=40,radius_v=0.5"; error names the bad piece.
std::optional<PluginChoice> parse_plugin_choice(const std::string& text, std::string* error);
const char* usage_text();

}  // namespace sb::app
