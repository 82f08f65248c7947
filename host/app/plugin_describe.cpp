#include "plugin_describe.h"

#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "json_text.h"

namespace sb::app {

namespace {

const char* type_name(uint32_t type) {
  switch (type) {
    case SB_PARAM_DOUBLE: return "double";
    case SB_PARAM_INT: return "int";
    case SB_PARAM_BOOL: return "bool";
    case SB_PARAM_CHOICE: return "choice";
    case SB_PARAM_STRING: return "string";
    default: return "unknown";
  }
}

std::vector<std::string> choice_labels(const char* choices) {
  std::vector<std::string> out;
  if (!choices) return out;
  std::string cur;
  for (const char* c = choices;; ++c) {
    if (*c == '|' || *c == '\0') {
      out.push_back(cur);
      cur.clear();
      if (*c == '\0') break;
    } else {
      cur += *c;
    }
  }
  return out;
}

// A number as the command line reads it back: integers without a fraction.
nlohmann::json number(double v, uint32_t type) {
  if (!std::isfinite(v)) return nullptr;
  if (type != SB_PARAM_DOUBLE && std::fabs(v) < 9e15) return int64_t(std::llround(v));
  return v;
}

std::string text_of(const nlohmann::json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_null()) return "-";
  return v.dump();
}

}  // namespace

nlohmann::json describe_parameters(sb::IParameters* params) {
  nlohmann::json arr = nlohmann::json::array();
  if (!params) return arr;
  const uint32_t n = loader::param_count(params);
  for (uint32_t i = 0; i < n; ++i) {
    SbParamInfo info{};
    info.struct_size = sizeof info;
    if (loader::read_param_info(params, i, &info) != SB_OK || !info.id) continue;
    nlohmann::json p;
    p["id"] = info.id;
    p["label"] = info.label ? info.label : "";
    p["type"] = type_name(info.type);
    // The default as the command line and scene files take it (k=v).
    switch (info.type) {
      case SB_PARAM_STRING: p["default"] = info.default_string ? info.default_string : ""; break;
      case SB_PARAM_BOOL: p["default"] = info.default_value != 0; break;
      case SB_PARAM_CHOICE: {
        const auto labels = choice_labels(info.choices);
        const long k = std::lround(info.default_value);
        p["default"] = k >= 0 && size_t(k) < labels.size() ? nlohmann::json(labels[size_t(k)]) : number(info.default_value, info.type);
        p["choices"] = labels;
        break;
      }
      default:
        p["default"] = number(info.default_value, info.type);
        p["min"] = number(info.min_value, info.type);
        p["max"] = number(info.max_value, info.type);
    }
    p["unit"] = info.unit ? info.unit : "";
    p["group"] = info.group ? info.group : "";
    nlohmann::json flags = nlohmann::json::array();
    if (info.flags & SB_PARAM_REBUILD) flags.push_back("rebuild");
    if (info.flags & SB_PARAM_READONLY) flags.push_back("readonly");
    if (info.flags & SB_PARAM_HIDDEN) flags.push_back("hidden");
    p["flags"] = flags;
    arr.push_back(std::move(p));
  }
  return arr;
}

nlohmann::json describe_plugin(loader::PluginHost& host, const loader::PluginRecord& r) {
  nlohmann::json d{{"id", r.id},
                   {"name", r.name},
                   {"kind", loader::kind_name(r.kind)},
                   {"version", r.version},
                   {"description", r.description},
                   {"abi", std::to_string(r.abi_major) + "." + std::to_string(r.abi_minor)},
                   {"file", r.path},
                   {"state", r.loaded ? "loaded" : "refused"},
                   {"reason", r.reason}};
  if (!r.loaded) return d;
  std::string error;
  sb::IParameters* params = nullptr;
  std::unique_ptr<loader::ObjectInstance> object;
  std::unique_ptr<loader::ModeInstance> mode;
  std::unique_ptr<loader::DeviceInstance> device;
  std::unique_ptr<loader::SonifierInstance> sonifier;
  switch (r.kind) {
    case SB_KIND_OBJECT: if ((object = host.create_object(r.id, &error))) params = object->raw()->parameters(); break;
    case SB_KIND_MODE: if ((mode = host.create_mode(r.id, &error))) params = mode->raw()->parameters(); break;
    case SB_KIND_DEVICE: if ((device = host.create_device(r.id, &error))) params = device->raw()->parameters(); break;
    case SB_KIND_SONIFIER: if ((sonifier = host.create_sonifier(r.id, &error))) params = sonifier->raw()->parameters(); break;
    default: error = "unknown kind";
  }
  if (!object && !mode && !device && !sonifier) {
    d["parameters_error"] = error;
    return d;
  }
  d["parameters"] = describe_parameters(params);
  return d;
}

nlohmann::json describe_plugin_isolated(loader::PluginHost& host, const loader::PluginRecord& r, double timeout_s) {
  if (!r.loaded) return describe_plugin(host, r);  // refused: no plugin code to run
  int fds[2];
  if (::pipe(fds) != 0) return describe_plugin(host, r);
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    return describe_plugin(host, r);
  }
  if (pid == 0) {
    ::close(fds[0]);
    const std::string text = json_text(describe_plugin(host, r));
    for (size_t at = 0; at < text.size();) {
      const ssize_t n = ::write(fds[1], text.data() + at, text.size() - at);
      if (n <= 0) break;
      at += size_t(n);
    }
    ::_exit(0);  // no destructors, no exit handlers: the parent owns all of that
  }
  ::close(fds[1]);
  std::string text;
  bool hung = false;
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    pollfd p{fds[0], POLLIN, 0};
    const int left = int(std::chrono::duration<double, std::milli>(until - std::chrono::steady_clock::now()).count());
    if (left <= 0) {
      hung = true;
      break;
    }
    const int rc = ::poll(&p, 1, left);
    if (rc < 0 && errno == EINTR) continue;
    if (rc <= 0) {
      hung = rc == 0;
      break;
    }
    char buf[4096];
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n <= 0) break;
    text.append(buf, size_t(n));
  }
  ::close(fds[0]);
  if (hung) ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  nlohmann::json d = nlohmann::json::parse(text, nullptr, false);
  if (!hung && WIFEXITED(status) && WEXITSTATUS(status) == 0 && d.is_object()) return d;
  // Only the descriptor, which the loader already read without running plugin code.
  loader::PluginRecord fields = r;
  fields.loaded = false;  // describe_plugin then reads the descriptor's fields only
  d = describe_plugin(host, fields);
  d["state"] = "loaded";
  d["reason"] = "";
  d["parameters_error"] = hung ? "creating an instance did not return within " + std::to_string(int(timeout_s)) + " s"
                          : WIFSIGNALED(status) ? std::string("creating an instance crashed (signal ") +
                                                      std::to_string(WTERMSIG(status)) + ", " + strsignal(WTERMSIG(status)) + ")"
                                                : "creating an instance crashed or ended the process (exit status " +
                                                      std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) + ")";
  return d;
}

std::string describe_text(const nlohmann::json& d) {
  std::string out;
  auto line = [&](const std::string& s) { out += s + "\n"; };
  line(d.value("id", "") + " (" + d.value("kind", "") + " plugin \"" + d.value("name", "") + "\", version " +
       d.value("version", "") + ", ABI " + d.value("abi", "") + ")");
  if (!d.value("description", "").empty()) line("  " + d.value("description", ""));
  line("  file: " + d.value("file", ""));
  if (d.value("state", "") != "loaded") {
    line("  refused: " + d.value("reason", ""));
    return out;
  }
  if (d.contains("parameters_error")) {
    line("  parameters unknown: " + d["parameters_error"].get<std::string>());
    return out;
  }
  const nlohmann::json& ps = d["parameters"];
  if (ps.empty()) {
    line("  no parameters");
    return out;
  }
  line("  parameters (set as ID:key=value,...):");
  char buf[512];
  std::snprintf(buf, sizeof buf, "    %-20s %-7s %-24s %-12s %-6s %s", "key", "type", "range / choices", "default",
                "unit", "[flags] label");
  line(buf);
  for (const nlohmann::json& p : ps) {
    std::string range;
    if (p.contains("choices")) {
      for (const auto& c : p["choices"]) {
        if (!range.empty()) range += '|';
        range += c.get<std::string>();
      }
    } else if (p.contains("min")) {
      range = "[" + text_of(p["min"]) + ", " + text_of(p["max"]) + "]";
    }
    std::string flags;
    // Appended piece by piece: "literal" + string&& here gave GCC 12 -O3 a -Wrestrict false positive.
    for (const auto& f : p["flags"]) {
      if (!flags.empty()) flags += ',';
      flags += f.get<std::string>();
    }
    if (!flags.empty()) flags = "[" + flags + "] ";
    std::snprintf(buf, sizeof buf, "    %-20s %-7s %-24s %-12s %-6s %s%s", p["id"].get<std::string>().c_str(),
                  p["type"].get<std::string>().c_str(), range.c_str(), text_of(p["default"]).c_str(),
                  p["unit"].get<std::string>().c_str(), flags.c_str(), p["label"].get<std::string>().c_str());
    line(buf);
  }
  return out;
}

}  // namespace sb::app
