// libFuzzer entry for the text the command line and scene items take: the whole command
// line (argv split at newlines), `--view` strings (so4.h's parse_view), `ID:k=v,...`
// plugin choices and `--render` strings. Any text must give a value or a sentence saying
// why, never a crash or a sanitizer report; a view that reads is a rotation.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "cli.h"
#include "core/so4.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  // The first byte picks the reader, so one corpus holds every kind of text.
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  std::string error;
  switch (data[0] % 4) {
    case 0: {
      std::vector<std::string> args{"shadowbench"};
      size_t start = 0;
      for (size_t nl; (nl = text.find('\n', start)) != std::string::npos; start = nl + 1)
        args.push_back(text.substr(start, nl - start));
      args.push_back(text.substr(start));
      std::vector<const char*> argv;
      for (const std::string& a : args) argv.push_back(a.c_str());
      if (!sb::app::parse_command_line(int(argv.size()), argv.data(), &error) && error.empty()) std::abort();
      break;
    }
    case 1:
      if (const auto r = sb::core::parse_view(text, &error)) {
        if (!(sb::core::orthonormality_error(*r) < 1e-6)) std::abort();
      } else if (error.rfind("view \"", 0) != 0) {
        std::abort();
      }
      break;
    case 2:
      if (!sb::app::parse_plugin_choice(text, &error) && error.empty()) std::abort();
      break;
    case 3: {
      sb::render::RenderOptions o;
      if (!sb::render::parse_render_options(text, &o, &error) && error.empty()) std::abort();
      break;
    }
  }
  return 0;
}
