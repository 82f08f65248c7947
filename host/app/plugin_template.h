// shadowbench --new-plugin KIND NAME: a plugin folder that builds at once against the
// installed CMake package (find_package(Shadowbench) and one shadowbench_add_plugin).
#pragma once

#include <string>

namespace sb::app {

// [main] Writes DIR/NAME/{CMakeLists.txt, NAME.cpp, README.md} for KIND (object, mode,
// device, sonifier); refuses a bad kind, a NAME that is not [a-z0-9_]{1,64} or a folder
// that exists. Prints what it wrote and how to build it; returns the exit status.
int write_plugin_folder(const std::string& kind, const std::string& name, const std::string& dir);

// The files' texts, for the tests: "" for an unknown kind.
std::string plugin_template_source(const std::string& kind, const std::string& name);
std::string plugin_template_cmake(const std::string& name);

}  // namespace sb::app
