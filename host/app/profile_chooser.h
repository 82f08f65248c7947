// The profiles a workbench offers when it starts without --profile: every *.json in the
// profiles folder, read with the profile reader (a broken one is listed with its error,
// file and line, and cannot be opened), and the chooser window that shows them with a
// thumbnail each.
// Thread: main.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "workshop_files.h"

namespace sb::render {
class Window;
}

namespace sb::app {

struct ProfileEntry {
  std::string path;
  std::optional<ProfileSpec> profile;  // absent: error says why
  std::string error;
  std::string title() const;  // the profile's title, else its name, else the file's name
};

// The profiles in dir, by file name ("default.json" first). Never throws.
std::vector<ProfileEntry> list_profiles(const std::string& dir);

// A thumbnail: RGBA rows bottom-up, width x height (empty: none).
struct Thumbnail {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;
};

// Shows the entries in window until one is picked (its index) or the window closes
// (nullopt). The window's GL context and ImGui must be current.
std::optional<size_t> run_profile_chooser(render::Window& window, const std::vector<ProfileEntry>& entries,
                                          const std::vector<Thumbnail>& thumbnails, const std::function<bool()>& stop);

}  // namespace sb::app
