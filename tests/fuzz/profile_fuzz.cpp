// libFuzzer entry for the workshop profile reader: any bytes must give a profile or a
// "NAME:LINE: reason" error, never a crash, an escaping exception or a sanitizer report; a
// profile read back from its own saved text must read again.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "workshop_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::string error;
  // A folder that exists, so relative plugin_dirs and scene paths resolve somewhere.
  const auto profile = sb::app::parse_profile_text(text, "./fuzz.json", &error);
  if (!profile) {
    if (error.rfind("./fuzz.json:", 0) != 0) std::abort();  // every error names the input
    return 0;
  }
  if (!sb::app::parse_profile_text(sb::app::profile_to_json(*profile), "./saved.json", &error)) std::abort();
  return 0;
}
