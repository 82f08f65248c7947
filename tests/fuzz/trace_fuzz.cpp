// libFuzzer entry for the replay device's trace reader (trace.h): any bytes must give a
// trace of finite rows or a "NAME:LINE: reason" error, never a crash or a sanitizer report.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "trace.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  sb::trace::Trace t;
  std::string error;
  if (!sb::trace::parse_trace_text(text, "fuzz.trace", &t, &error)) {
    if (error.rfind("fuzz.trace:", 0) != 0) std::abort();
    return 0;
  }
  for (const sb::trace::TraceRow& r : t.rows)
    for (double v : {r.t_s, r.position_m[0], r.position_m[1], r.position_m[2], r.force_n[0], r.heat})
      if (!std::isfinite(v)) std::abort();
  return 0;
}
