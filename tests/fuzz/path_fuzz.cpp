// libFuzzer entry for the simulated device's path file reader (path_file.h): any bytes
// must give finite points at increasing times or a "NAME:LINE: reason" error.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "path_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::vector<sb::path_file::PathPoint> points;
  std::string error;
  if (!sb::path_file::parse_path_text(text, "fuzz.csv", &points, &error)) {
    if (error.rfind("fuzz.csv:", 0) != 0 || !points.empty()) std::abort();
    return 0;
  }
  for (size_t i = 0; i < points.size(); ++i) {
    if (!std::isfinite(points[i].t) || (i > 0 && !(points[i].t > points[i - 1].t))) std::abort();
    for (double v : points[i].p)
      if (!std::isfinite(v)) std::abort();
  }
  return 0;
}
