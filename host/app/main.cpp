// shadowbench: the workbench's entry point. See --help and docs/USER.md.
#include <cstdio>

#include "app.h"
#include "demo.h"
#include "plugin_validator.h"

int main(int argc, char** argv) {
  // --validate-plugin runs its checks in children of this same executable.
  if (argc > 1 && std::string(argv[1]) == sb::app::kValidateChildFlag) return sb::app::validate_plugin_child(argc, argv);
  std::string error;
  auto options = sb::app::parse_command_line(argc, argv, &error);
  if (!options) {
    std::fprintf(stderr, "shadowbench: %s\n", error.c_str());
    return 2;
  }
  if (options->demo && !options->help && !options->version) return sb::app::run_demo(*options);
  sb::app::Application app(std::move(*options));
  return app.run();
}
