// Scenes and workshop profiles: documented JSON files (docs/FORMATS.md), read with
// errors that name the file, the line and the reason, and saved atomically.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "cli.h"
#include "haptics/calibration.h"
#include "render/render_options.h"

namespace sb::app {

// Limits (docs/FORMATS.md): over one, a file is refused with the limit in the message.
constexpr uint64_t SCENE_MAX_BYTES = uint64_t(16) << 20;  // 16 MiB
constexpr uint64_t PROFILE_MAX_BYTES = uint64_t(1) << 20;  // 1 MiB
constexpr size_t SCENE_MAX_ITEMS = 256;
constexpr size_t SCENE_MAX_PARTS = 256;             // parts of one item with saved geometry
constexpr size_t SCENE_MAX_CURVE_POINTS = 1000000;  // points of one saved curve
constexpr size_t PROFILE_MAX_SONIFIERS = 64;
constexpr size_t PROFILE_MAX_PLUGIN_DIRS = 64;
constexpr size_t PROFILE_MAX_STATIONS = 256;
constexpr int JSON_MAX_DEPTH = 64;  // arrays and objects inside each other

// One part (curve or surface) of an item's saved geometry (docs/FORMATS.md, "Saved
// geometry"): a curve's points inline, a surface in a 4OFF file beside the scene.
struct SavedPart {
  bool surface = false;
  uint64_t id = 0;  // the part's item id (SbShadowItem::item_id); 0: a new one on load
  std::string name;
  uint32_t dim = 3;             // 3 or 4, as its maker declared it
  bool closed = false;          // a closed curve, or a closed surface
  std::vector<double> points;   // a curve's points, #P by 4 (x, y, z, w), finite
  std::string file;             // a surface's 4OFF file as the scene names it (relative to its folder)
  std::string path;             // the same, resolved
  bool orientable = false, embedded = false;  // a surface's declared properties
  int32_t euler_characteristic = INT32_MIN;
  uint32_t grid_u = 0, grid_v = 0;
  bool wrap_u = false, wrap_v = false;
  std::string source = {};      // "FILE:LINE" of the part when read from a file
};

// An item's "material" and its physical parameters (docs/FORMATS.md, "Physics"). A value
// left out takes the material's default; an empty name, the object's default material.
struct MaterialSpec {
  std::string name;  // "fixed", "rigid", "cloth" or "immersion"; "" the object's default
  std::optional<double> density = {}, stiffness = {}, damping = {}, friction = {};  // [kg/su^2], [N/su], [1/s], []
  bool operator==(const MaterialSpec&) const = default;
};

// The scene's "physics" object: the world's parameters, each optional (defaults in
// docs/FORMATS.md). Gravity is along the shadow's -y, rotated into object space.
struct PhysicsSpec {
  std::optional<double> gravity = {};    // [su/s^2], >= 0
  std::optional<double> dt = {};         // [s] one step, > 0
  std::optional<double> thickness = {};  // [su] collision avoidance distance, > 0
  std::string integrator = {};           // "semi_implicit_euler" or "explicit_euler"; "" the default
};

struct SceneItemSpec {
  std::string object;                                  // plugin id; empty for an added item (a sketch)
  std::vector<std::pair<std::string, std::string>> params;  // stable id -> value text
  // "FILE:LINE" of the item and of each parameter value (parallel to params) when read
  // from a file, for messages about them; empty for --object items.
  std::string source = {};
  std::vector<std::string> param_sources = {};
  // Saved geometry: with has_parts the item's geometry is parts (not built from the
  // object's parameters, which are still set, for a rebuild the user asks for).
  bool has_parts = false;
  bool edited = false;                 // "edited": changed after the build
  std::vector<SavedPart> parts = {};   // surfaces first, then curves, as the item holds them
  std::vector<uint64_t> ids = {};      // "ids": the part ids of an item built from parameters
  // A malformed part (a bad point list): the item is left out with this reason, which
  // error_source ("FILE:LINE") places.
  std::string error = {}, error_source = {};
  // "material": a bad name or value leaves the item fixed (it still loads) with this
  // reason, which material_source ("FILE:LINE") places.
  MaterialSpec material = {};
  std::string material_error = {}, material_source = {};
};

struct SceneSpec {
  std::vector<SceneItemSpec> items;
  std::optional<std::array<double, 16>> rotation;  // row-major SO(4), or
  std::string view;                                // plane angles as on the command line
  std::string projection = "orthographic";         // or "perspective"
  double eye_distance = 5.0;
  std::optional<std::array<double, 3>> centre;     // view centre, the screen centre's shadow point [su]
  std::optional<render::RenderOptions> render;     // "render": the visual modes (docs/VISUAL_MODES.md)
  // "physics": the world's parameters; a bad value is left at its default with this
  // reason, placed by physics_source ("FILE:LINE"), and the scene still loads.
  PhysicsSpec physics = {};
  std::string physics_error = {}, physics_source = {};
};

// One station of a workshop: a scene, the short text the panel shows beside it, and
// optionally the mode to use there. The leader steps through them in order.
struct StationSpec {
  std::string title;
  std::string text;
  std::string scene;                  // scene file, absolute (given relative to the profile)
  std::optional<PluginChoice> mode;   // the station's mode; absent: the profile's
};

struct ProfileSpec {
  std::string name;
  std::string title;        // shown in the chooser and the panel; "" falls back to name
  std::string leader_notes; // a paragraph for the workshop leader (the chooser shows it)
  std::vector<StationSpec> stations;      // in order; the first one's scene opens when "scene" is absent
  std::vector<std::string> hide_panels;   // panel names kept out of the side panel (PROFILE_PANELS)
  std::vector<std::string> plugins;  // enabled plugin ids; empty = all found
  std::vector<std::string> plugin_dirs;  // plugin folders to scan too, absolute (given relative to the profile)
  std::string scene;                 // scene file, relative to the profile's folder
  std::optional<PluginChoice> device;
  std::optional<PluginChoice> mode;
  std::vector<PluginChoice> sonifiers;
  std::map<std::string, std::string> keys;  // action -> key name ("screenshot": "F12")
  std::optional<render::RenderOptions> render;  // "render": the visual modes (docs/VISUAL_MODES.md)
  std::optional<haptics::Calibration> calibration;  // "calibration": device workspace -> shadow space
  std::optional<double> max_force_n;  // "haptics": {"max_force_n"}: the host's force cap [N], > 0
};

// The side panel's sections a profile's "hide_panels" may name.
inline constexpr const char* PROFILE_PANELS[] = {"scene", "interaction", "calibration", "view", "live", "plugins"};

// Read a file; on failure nullopt and *error = "FILE:LINE: reason" ("FILE: reason" when
// the file cannot be read: missing, a directory, a FIFO or a device, over the size limit).
std::optional<SceneSpec> read_scene(const std::string& path, std::string* error);
std::optional<ProfileSpec> read_profile(const std::string& path, std::string* error);
// The same for text already read; name is the file name for messages (and, for a
// profile, the folder its relative paths start from). Never throws.
std::optional<SceneSpec> parse_scene_text(const std::string& text, const std::string& name, std::string* error);
std::optional<ProfileSpec> parse_profile_text(const std::string& text, const std::string& name, std::string* error);

std::string scene_to_json(const SceneSpec& scene);
std::string profile_to_json(const ProfileSpec& profile);

// Writes text to path atomically (core::write_file_atomic): a temporary file in the same
// folder, fsync, rename, fsync of the folder. A crash leaves either the old file or the
// new one, never half; the next save removes the temporary file a killed one left.
bool save_atomically(const std::string& path, const std::string& text, std::string* error);

// The 1-based line on which the value at a JSON pointer ("/items/0/object") starts in
// text, or 0 when it cannot be found. Used to point errors at the right line. The text
// must be valid JSON.
int json_line_of(const std::string& text, const std::string& pointer);
// The same for many pointers in one pass over the text.
std::vector<int> json_lines_of(const std::string& text, const std::vector<std::string>& pointers);
// The first line where JSON text nests arrays and objects deeper than max_depth (outside
// strings), or 0.
int json_line_too_deep(const std::string& text, int max_depth);

}  // namespace sb::app
