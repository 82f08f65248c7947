// shadowbench --validate-plugin FILE: a plugin library checked against the ABI's rules,
// one verdict per check (pass, fail, skip with the reason), as clap-validator does for
// audio plugins. The checks run in a child process (the same executable, exec'ed afresh),
// so a plugin that crashes or hangs fails the check it was in and the rest still run in a
// new child. docs/PLUGINS.md lists the checks and what each asks of a plugin.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace sb::app {

struct ValidateOptions {
  std::string file;
  bool json = false;
  uint32_t tick_samples = 10000;  // ticks per timing round (three rounds, the best counts)
  double tick_budget_us = 1000;   // the servo tick budget the timings are held against
  double check_timeout_s = 30;    // a check running longer fails as hung
  std::string params;             // "k=v,..." set on every instance after create ("" none)
};

enum class Verdict { Pass, Fail, Skip };

struct CheckResult {
  std::string name;
  Verdict verdict = Verdict::Skip;
  std::string detail;  // one sentence: what was checked, or why it failed or was skipped
};

// The checks, in the order they run. Every report lists each of them.
const std::vector<std::string>& validator_check_names();
const char* verdict_name(Verdict v);

// [main] Runs every check on options.file in child processes; the results in check order.
std::vector<CheckResult> run_validation(const ValidateOptions& options);

// [main] run_validation, the report printed (text or --json) to stdout; returns the exit
// status: 0 when no check failed, 1 otherwise.
int validate_plugin(const ValidateOptions& options);

// The child's entry point, from main(): argv is
//   shadowbench --validate-plugin-child FILE FIRST_CHECK FD TICK_SAMPLES BUDGET_US PARAMS
// It runs the checks from FIRST_CHECK on, writing one JSON line per event to FD
// ({"begin": i} before check i, {"result": i, "verdict", "detail"} after it).
int validate_plugin_child(int argc, char** argv);
inline constexpr const char* kValidateChildFlag = "--validate-plugin-child";

}  // namespace sb::app
