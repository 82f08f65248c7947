// RenderOptions: the visual modes of the thesis (docs/VISUAL_MODES.md) as combinable
// switches with parameters, parsed from CLI text and read/written as JSON for scenes and
// profiles. One table (describe_modes) drives the parser, the JSON, the UI and --help.
//
// Text:  "depth_color:map=viridis,screen_door:t=0.4,transparent:alpha=0.5,wireframe"
//        a token "name" or "name:k=v" starts a mode; a following "k=v" token (no ':')
//        adds a parameter to the mode before it.
// JSON:  {"depth_color": {"map": "viridis"}, "wireframe": {}}  (the value of "render")
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace sb::render {

enum class ColourMap : int { Ramp = 0, Viridis = 1, Grey = 2, Coolwarm = 3 };

struct RenderOptions {
  struct DepthColour {   // colour by 4D depth w (3D z for curves lying in w = 0)
    bool on = false;
    int map = 0;         // ColourMap
    bool legend = true;  // colour bar in the lower right corner
    bool auto_range = true;  // w range from the scene's 4D radius (orthographic w lies in [-r, r])
    float w_min = -1.0f, w_max = 1.0f;  // [su] when !auto_range
    bool operator==(const DepthColour&) const = default;
  } depth_colour;
  struct ScreenDoor {    // Table 1: each facet keeps a ring, its middle is cut out
    bool on = false;
    float t = 0.5f;      // radial proportion of the cutout: hole corners m + t (v - m)
    bool operator==(const ScreenDoor&) const = default;
  } screen_door;
  struct Transparent {   // exact order by depth peeling
    bool on = false;
    float alpha = 0.5f;
    int layers = 8;      // peeled layers; fragments deeper than this are dropped
    bool operator==(const Transparent&) const = default;
  } transparent;
  struct Tube {          // curves as tubes around their 3D shadow
    bool on = false;
    float radius = 0.04f;  // [su]
    int sides = 12;
    bool frenet = false;   // Frenet frames instead of Bishop (parallel transport)
    bool operator==(const Tube&) const = default;
  } tube;
  struct FloorShadow {
    bool on = false;
    float darkness = 0.6f;  // 0 invisible .. 1 black
    bool operator==(const FloorShadow&) const = default;
  } floor_shadow;
  struct Tunnel {        // thesis 4.5.3: sheets between the eye and the probe fade
    bool on = false;
    float radius = 0.35f;   // [su] around the eye-probe line, in the probe's depth plane
    float softness = 0.5f;  // fraction of the radius over which the fade goes 0 -> 1
    bool operator==(const Tunnel&) const = default;
  } tunnel;
  struct ProbeTrail {
    bool on = false;
    int length = 600;       // samples kept (ring buffer)
    float width_px = 3.0f;
    bool operator==(const ProbeTrail&) const = default;
  } probe_trail;
  struct Wireframe {
    bool on = false;
    float width_px = 1.0f;
    bool operator==(const Wireframe&) const = default;
  } wireframe;
  struct Vertices {
    bool on = false;
    float size_px = 4.0f;
    bool operator==(const Vertices&) const = default;
  } vertices;
  struct Gizmo {         // images of the four axes under the current SO(4)
    bool on = false;
    float size_px = 60.0f;
    bool operator==(const Gizmo&) const = default;
  } gizmo;
  struct Anaglyph {      // red (left) / cyan (right) stereo
    bool on = false;
    float eye_sep = 0.03f;  // eye separation as a fraction of the camera distance
    bool operator==(const Anaglyph&) const = default;
  } anaglyph;

  struct KnotDiagram {    // thesis Program 1: under-strands broken by a background stroke
    bool on = false;
    float line_width_px = 3.0f;
    float gap_px = 4.0f;
    bool alone = false;     // the 2D diagram only (clears the picture first)
    bool operator==(const KnotDiagram&) const = default;
  } knot_diagram;
  struct CrossingMarks {  // thesis 5.1.3.1: near sheet blue, far sheet red at shadow crossings
    bool on = false;
    float width = 0.08f;    // [su] band half width
    bool operator==(const CrossingMarks&) const = default;
  } crossing_marks;
  struct Cutaway {        // the far sheet removed near each shadow crossing (Figure 5.6)
    bool on = false;
    float width = 0.08f;    // [su]
    bool operator==(const Cutaway&) const = default;
  } cutaway;
  struct Colouring {      // the sheets of a surface in a non-trivial Fox colouring's colours
    bool on = false;
    bool operator==(const Colouring&) const = default;
  } colouring;
  bool operator==(const RenderOptions&) const = default;
};

// One parameter or mode as the table sees it: pointers into a RenderOptions.
struct ParamRef {
  enum Kind { Float, Int, Bool, Map } kind;
  const char* key;
  void* ptr;        // float*, int*, bool* (Map: int*)
  double lo, hi;    // accepted range (Float, Int)
  const char* help;
};
struct ModeRef {
  const char* name;
  bool* on;
  std::vector<ParamRef> params;
  const char* help;
};
std::vector<ModeRef> describe_modes(RenderOptions& o);

const char* colour_map_name(int map);  // "ramp", "viridis", "grey", "coolwarm"
// The map at t in [0, 1] (clamped), rgb in [0, 1]; the same formulas as the shaders.
void colour_map_rgb(int map, float t, float rgb[3]);

// Parses text into *out (modes named there are switched on, on top of *out's state).
// false with *error naming the bad token and why; *out is then unchanged.
bool parse_render_options(const std::string& text, RenderOptions* out, std::string* error);
// The enabled modes as text that parse_render_options reads back to the same options.
std::string render_options_to_text(const RenderOptions& o);

// JSON (the value of a file's "render" key): enabled modes only, every parameter written.
nlohmann::json render_options_to_json(const RenderOptions& o);
// Modes present in j are switched on; *error_pointer is the JSON pointer of the bad value
// relative to j ("/depth_color/map"), for the file reader's line numbers.
bool render_options_from_json(const nlohmann::json& j, RenderOptions* out, std::string* error,
                              std::string* error_pointer);

// "  depth_color  map=ramp|viridis|..." lines for --help.
std::string render_options_help();

}  // namespace sb::render
