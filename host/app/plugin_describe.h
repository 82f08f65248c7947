// What a plugin offers, for its author and for tools: name, kind, version, description
// and each parameter with its type, range, default, unit, group and flags (--describe,
// --list-plugins --json). Parameters belong to instances in the ABI, so one instance is
// created, read and destroyed; nothing else is called on it.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include <loader/instances.h>

namespace sb::app {

// [main] The record's descriptor fields, plus "parameters" (an array) when the plugin is
// loaded and an instance could be created, else "parameters_error" saying why.
nlohmann::json describe_plugin(loader::PluginHost& host, const loader::PluginRecord& record);

// [main] The same as text for a person: a header and one line per parameter.
std::string describe_text(const nlohmann::json& description);

// The parameters of one instance, as describe_plugin lists them (empty for null).
nlohmann::json describe_parameters(sb::IParameters* params);

}  // namespace sb::app
