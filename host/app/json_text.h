// Every JSON text the host writes goes through json_text: a string with invalid UTF-8 (a
// file name, a plugin's message or id) is written with U+FFFD in place of the bad bytes
// instead of making nlohmann throw (type_error 316) and the program abort.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace sb::app {

// indent < 0: one line, as nlohmann's dump.
inline std::string json_text(const nlohmann::json& j, int indent = -1) {
  return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace sb::app
