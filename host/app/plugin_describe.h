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

// [main] describe_plugin run in a forked child, so that a plugin whose create crashes or
// hangs (timeout_s) costs its own "parameters_error", not the listing: the parent never
// runs plugin code for it.
nlohmann::json describe_plugin_isolated(loader::PluginHost& host, const loader::PluginRecord& record,
                                        double timeout_s = 10);

// [main] The same as text for a person: a header and one line per parameter.
std::string describe_text(const nlohmann::json& description);

// The parameters of one instance, as describe_plugin lists them (empty for null).
nlohmann::json describe_parameters(sb::IParameters* params);

}  // namespace sb::app
