// libFuzzer entry for the scene reader: any bytes must give a scene or a "NAME:LINE: reason"
// error, never a crash, an escaping exception or a sanitizer report; a scene read back from
// its own saved text must read again.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "workshop_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::string error;
  const auto scene = sb::app::parse_scene_text(text, "fuzz.json", &error);
  if (!scene) {
    if (error.rfind("fuzz.json:", 0) != 0) std::abort();  // every error names the input
    return 0;
  }
  for (const auto& item : scene->items)
    if (item.source.rfind("fuzz.json:", 0) != 0 || item.param_sources.size() != item.params.size()) std::abort();
  if (!sb::app::parse_scene_text(sb::app::scene_to_json(*scene), "saved.json", &error)) std::abort();
  return 0;
}
