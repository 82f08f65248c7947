// libFuzzer entry for session recordings (session_recording.h, `--replay-session F`): any
// bytes must give a script or a "NAME:LINE: reason" error, never a crash, an escaping
// exception or a sanitizer report; each frame's visual modes are read as a replay reads
// them, and a script's frames and parts are copied as the replay copies them.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "render/render_options.h"
#include "session_recording.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::string error;
  const auto script = sb::app::parse_session_text(text, "fuzz.jsonl", &error);
  if (!script) {
    if (error.rfind("fuzz.jsonl:", 0) != 0) std::abort();  // every error names the input
    return 0;
  }
  uint64_t last = 0;
  for (size_t k = 0; k < script->frames.size(); ++k) {
    const sb::app::SessionFrame& f = script->frames[k];
    if ((k > 0 && f.frame <= last) || f.frame >= sb::app::SESSION_MAX_FRAMES) std::abort();
    last = f.frame;
    if (f.render) {
      sb::render::RenderOptions o;
      std::string why, pointer;
      sb::render::render_options_from_json(*f.render, &o, &why, &pointer);
    }
  }
  const sb::app::SessionScript copy = *script;
  if (copy.frames.size() != script->frames.size()) std::abort();
  return 0;
}
