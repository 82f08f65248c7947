// Finds plugin libraries, checks their descriptors before running any of their code,
// and keeps a record of every file: loaded, or refused with the reason.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <shadowbench/abi.h>

namespace sb::loader {

struct PluginRecord {
  std::string path;         // the library file
  std::string id;           // from the descriptor ("" when it could not be read)
  std::string name;
  std::string version;
  std::string description;
  uint32_t kind = 0;        // SbKind, 0 when unknown
  uint16_t abi_major = 0, abi_minor = 0;
  bool loaded = false;      // usable: descriptor valid and id unique
  std::string reason;       // why it was refused or disabled
  const SbPluginDescriptor* descriptor = nullptr;  // valid while loaded
  void* handle = nullptr;   // dlopen handle; never closed in production
  std::string origin;       // the file a reload copied path from ("" when path is the original)
  // The file the user knows this plugin by: origin for a reload copy, else path.
  const std::string& source() const { return origin.empty() ? path : origin; }
};

const char* kind_name(uint32_t kind);  // "object", "mode", "device", "sonifier", "unknown"

class PluginRegistry {
 public:
  // [main] Loads every entry ending in .so in each folder, in order (file names sorted
  // within a folder); one that is not a regular file is refused. Missing folders are
  // skipped silently; unreadable ones logged.
  void scan(const std::vector<std::string>& dirs);
  // [main] Loads one file; the outcome is appended to records().
  void load_file(const std::string& path);
  // [main] --watch: loads a fresh copy of a changed plugin file (copied to a new name, since
  // dlopen of a name already open returns the old library) in place of the loaded plugin
  // that came from source. The old record is marked replaced; its library stays mapped for
  // the instances that still run its code. On failure (refused, another id) the old plugin
  // stays loaded, the refusal is recorded, and *error says why. The new record, or null.
  const PluginRecord* reload(const std::string& source, std::string* error);
  // [main] Marks the plugin loaded from library file path (PluginRecord::path, a reload
  // copy's own name) disabled, with the reason (e.g. a method threw). By the library, not
  // the id: after a --watch reload the replaced library and its fresh copy share an id,
  // and an old instance that throws must not disable the new version.
  void disable_library(std::string_view path, std::string reason);

  const std::vector<PluginRecord>& records() const { return records_; }
  // The loaded plugin with this id, or null.
  const PluginRecord* find(std::string_view id) const;
  // Ids of loaded plugins of one kind, in load order.
  std::vector<std::string> ids_of_kind(uint32_t kind) const;

 private:
  std::vector<PluginRecord> records_;
};

// [any but haptic] True when text is a NUL-terminated string inside a readable segment of
// a loaded library or the executable: what the ABI calls a static string (SbEvent::name).
// A pointer into the heap, a stack or nowhere is not one. Walks the loaded objects'
// program headers (dl_iterate_phdr, which takes the loader's lock).
bool is_static_string(const char* text);
// [any but haptic] How many bytes from p on lie inside one loaded image's readable
// segment (0 when p is in none); with executable, only an executable segment counts.
size_t bytes_in_loaded_image(const void* p, bool executable);

// <prefix>/RELATIVE when this executable is <prefix>/bin/NAME and that folder exists (an
// installed host), else "".
std::string installed_dir(const char* relative);
// The default search path: the installed plugin folder (<prefix>/lib/shadowbench/plugins)
// for an installed host, else the build's plugin folder; then ~/.local/share/shadowbench/plugins.
std::vector<std::string> default_plugin_path();
// Splits "A:B:C" (empty parts dropped).
std::vector<std::string> split_path_list(std::string_view list);

}  // namespace sb::loader
