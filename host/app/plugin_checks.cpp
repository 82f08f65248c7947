// The validator's check list and the child process's main (plugin_validator.h); the
// checks themselves are in plugin_checks_*.cpp, by family.
#include "plugin_checks.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>

#include <nlohmann/json.hpp>

#include <core/thread_role.h>

#include "cli.h"  // parse_plugin_choice
#include "json_text.h"

namespace sb::app {

const std::vector<std::string>& validator_check_names() {
  static const std::vector<std::string> names{
      "load",           "create_destroy",      "call_order",          "illegal_calls",
      "params_round_trip", "params_out_of_range", "build_deterministic", "tick_budget",
      "tick_thread",    "struct_size_smaller", "struct_size_larger",  "exceptions"};
  return names;
}

using namespace checks;

int validate_plugin_child(int argc, char** argv) {
  if (argc < 8) return 2;
  core::this_thread_role() = core::ThreadRole::Main;
  Env env;
  env.file = argv[2];
  const size_t first = size_t(std::strtoul(argv[3], nullptr, 10));
  const int fd = int(std::strtol(argv[4], nullptr, 10));
  env.tick_samples = uint32_t(std::max(10ul, std::strtoul(argv[5], nullptr, 10)));
  env.budget_us = std::strtod(argv[6], nullptr);
  if (*argv[7]) {
    std::string why;
    if (auto c = parse_plugin_choice(std::string("x:") + argv[7], &why)) env.params = c->params;
  }
  env.frame = torus_frame(24);
  FILE* out = ::fdopen(fd, "w");
  if (!out) return 2;
  auto say = [&](const nlohmann::json& j) {
    std::fprintf(out, "%s\n", json_text(j).c_str());
    std::fflush(out);
  };
  using Check = Result (*)(Env&);
  static const Check checks[] = {check_load,           check_create_destroy,     check_call_order,
                                 check_illegal_calls,  check_params_round_trip,  check_params_out_of_range,
                                 check_build_deterministic, check_tick_budget,   check_tick_thread,
                                 check_struct_size_smaller, check_struct_size_larger, check_exceptions};
  const auto& names = validator_check_names();
  static_assert(sizeof checks / sizeof checks[0] == 12);
  // A child that starts after check 0 loads the file again first (quietly: check 0 said how it went).
  if (first > 0) {
    env.registry.load_file(env.file);
    if (env.registry.records().back().loaded) env.record = &env.registry.records().back();
  }
  for (size_t i = first; i < names.size(); ++i) {
    if (i > 0 && !env.record) {
      say({{"result", i}, {"verdict", "skip"}, {"detail", "the library did not load"}});
      continue;
    }
    say({{"begin", i}});
    Result r;
    try {
      r = checks[i](env);
    } catch (const Failure& f) {
      r = {Verdict::Fail, f.why};
    }
    env.log.drain([](const loader::LogLine&) {});
    say({{"result", i}, {"verdict", verdict_name(r.first)}, {"detail", r.second}});
    // After a failure the next check starts in a fresh process: a plugin the host has
    // disabled, or state the failure left, does not spill into it.
    if (r.first == Verdict::Fail && i > 0 && i + 1 < names.size()) {
      say({{"restart", true}});
      break;
    }
  }
  std::fclose(out);
  return 0;
}

}  // namespace sb::app
