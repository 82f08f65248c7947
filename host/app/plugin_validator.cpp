// The validator's parent side: starts children, reads their verdicts, turns a crash or a
// hang into the failing check's verdict, and prints the report. The checks themselves are
// in plugin_checks.cpp (the child).
#include "plugin_validator.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>

#include <nlohmann/json.hpp>

#include "json_text.h"

namespace sb::app {

const char* verdict_name(Verdict v) {
  switch (v) {
    case Verdict::Pass: return "pass";
    case Verdict::Fail: return "fail";
    default: return "skip";
  }
}

namespace {

// The last line of the child's stderr that says what went wrong (a sanitizer's summary,
// the plugin's last log line), for a crash's verdict.
std::string telling_line(const std::string& err) {
  std::string last, summary;
  size_t start = 0;
  while (start < err.size()) {
    size_t end = err.find('\n', start);
    if (end == std::string::npos) end = err.size();
    std::string line = err.substr(start, end - start);
    if (!line.empty()) {
      if (line.rfind("SUMMARY:", 0) == 0 || line.find("terminate called") != std::string::npos) summary = line;
      last = line;
    }
    start = end + 1;
  }
  std::string s = summary.empty() ? last : summary;
  if (s.size() > 200) s = s.substr(0, 200) + "...";
  return s;
}

struct Child {
  pid_t pid = -1;
  int results = -1;  // read end of the verdict pipe
  int errors = -1;   // read end of the child's stderr
};

bool start_child(const ValidateOptions& o, size_t first, Child* c, std::string* why) {
  int res[2], err[2];
  if (::pipe2(res, O_CLOEXEC) != 0 || ::pipe2(err, O_CLOEXEC) != 0) {
    *why = std::string("pipe: ") + std::strerror(errno);
    return false;
  }
  const std::string first_s = std::to_string(first), fd_s = "3", samples_s = std::to_string(o.tick_samples),
                    budget_s = std::to_string(o.tick_budget_us);
  const pid_t pid = ::fork();
  if (pid < 0) {
    *why = std::string("fork: ") + std::strerror(errno);
    return false;
  }
  if (pid == 0) {
    // The child: verdicts on fd 3, stderr to the parent, stdout dropped (a plugin may print).
    ::dup2(res[1], 3);
    ::dup2(err[1], 2);
    const int null = ::open("/dev/null", O_WRONLY);
    if (null >= 0) ::dup2(null, 1);
    const char* argv[] = {"shadowbench", kValidateChildFlag, o.file.c_str(), first_s.c_str(), fd_s.c_str(),
                          samples_s.c_str(), budget_s.c_str(), o.params.c_str(), nullptr};
    ::execv("/proc/self/exe", const_cast<char* const*>(argv));
    ::_exit(127);
  }
  ::close(res[1]);
  ::close(err[1]);
  c->pid = pid;
  c->results = res[0];
  c->errors = err[0];
  return true;
}

std::string exit_text(int status) {
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    std::string s = "the plugin crashed the process (signal " + std::to_string(sig) + ", " + strsignal(sig) + ")";
    if (sig == SIGABRT) s += "; an exception escaping a noexcept method ends this way";
    return s;
  }
  if (WIFEXITED(status)) return "the process ended with status " + std::to_string(WEXITSTATUS(status));
  return "the process ended";
}

}  // namespace

std::vector<CheckResult> run_validation(const ValidateOptions& o) {
  const auto& names = validator_check_names();
  std::vector<CheckResult> results(names.size());
  for (size_t i = 0; i < names.size(); ++i) results[i].name = names[i];
  std::vector<bool> done(names.size(), false);
  size_t next = 0;
  while (next < names.size()) {
    Child c;
    std::string why;
    if (!start_child(o, next, &c, &why)) {
      for (size_t i = next; i < names.size(); ++i) results[i] = {names[i], Verdict::Fail, "cannot start a child: " + why};
      break;
    }
    std::string line_buf, err_buf;
    long current = -1;  // the check that has begun and not ended
    auto started = std::chrono::steady_clock::now();
    bool hung = false, open_res = true, open_err = true, restart = false;
    while (open_res || open_err) {
      pollfd fds[2] = {{open_res ? c.results : -1, POLLIN, 0}, {open_err ? c.errors : -1, POLLIN, 0}};
      const int rc = ::poll(fds, 2, 200);
      if (rc < 0 && errno != EINTR) break;
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      if (current >= 0 && elapsed > o.check_timeout_s) {
        hung = true;
        ::kill(c.pid, SIGKILL);
        break;
      }
      char buf[4096];
      if (open_err && (fds[1].revents & (POLLIN | POLLHUP))) {
        const ssize_t n = ::read(c.errors, buf, sizeof buf);
        if (n <= 0) open_err = false;
        else {
          err_buf.append(buf, size_t(n));
          if (err_buf.size() > 65536) err_buf.erase(0, err_buf.size() - 32768);
        }
      }
      if (open_res && (fds[0].revents & (POLLIN | POLLHUP))) {
        const ssize_t n = ::read(c.results, buf, sizeof buf);
        if (n <= 0) {
          open_res = false;
          continue;
        }
        line_buf.append(buf, size_t(n));
        for (size_t nl; (nl = line_buf.find('\n')) != std::string::npos;) {
          const std::string line = line_buf.substr(0, nl);
          line_buf.erase(0, nl + 1);
          const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
          if (j.is_discarded()) continue;
          if (j.contains("restart")) {
            restart = true;
          } else if (j.contains("begin")) {
            current = j["begin"].get<long>();
            started = std::chrono::steady_clock::now();
          } else if (j.contains("result")) {
            const size_t i = j["result"].get<size_t>();
            if (i >= names.size()) continue;
            const std::string v = j.value("verdict", "fail");
            results[i].verdict = v == "pass" ? Verdict::Pass : v == "skip" ? Verdict::Skip : Verdict::Fail;
            results[i].detail = j.value("detail", "");
            done[i] = true;
            next = i + 1;
            current = -1;
          }
        }
      }
    }
    int status = 0;
    ::waitpid(c.pid, &status, 0);
    ::close(c.results);
    ::close(c.errors);
    if (current >= 0 && size_t(current) < names.size() && !done[size_t(current)]) {
      const std::string said = telling_line(err_buf);
      results[size_t(current)].verdict = Verdict::Fail;
      results[size_t(current)].detail =
          (hung ? "did not finish within " + std::to_string(int(o.check_timeout_s)) + " s (killed)" : exit_text(status)) +
          (said.empty() ? "" : ": " + said);
      done[size_t(current)] = true;
      next = size_t(current) + 1;
    } else if (next < names.size() && !done[next] && !restart) {
      // The child ended between checks: not the plugin's doing, and nothing to retry.
      const std::string said = telling_line(err_buf);
      for (size_t i = next; i < names.size(); ++i)
        results[i] = {names[i], Verdict::Fail, "the validator's child ended early: " + exit_text(status) +
                                                   (said.empty() ? "" : ": " + said)};
      break;
    }
  }
  return results;
}

int validate_plugin(const ValidateOptions& o) {
  const std::vector<CheckResult> results = run_validation(o);
  size_t failed = 0, skipped = 0;
  for (const CheckResult& r : results) {
    failed += r.verdict == Verdict::Fail;
    skipped += r.verdict == Verdict::Skip;
  }
  if (o.json) {
    nlohmann::json checks = nlohmann::json::array();
    for (const CheckResult& r : results)
      checks.push_back({{"name", r.name}, {"verdict", verdict_name(r.verdict)}, {"detail", r.detail}});
    const nlohmann::json report{{"file", o.file},
                                {"verdict", failed ? "fail" : "pass"},
                                {"failed", failed},
                                {"skipped", skipped},
                                {"checks", checks}};
    std::printf("%s\n", json_text(report, 2).c_str());
  } else {
    std::printf("Validating %s\n", o.file.c_str());
    for (const CheckResult& r : results)
      std::printf("  %-4s  %-20s %s\n", verdict_name(r.verdict), r.name.c_str(), r.detail.c_str());
    std::printf("%s: %zu of %zu checks failed, %zu skipped\n", failed ? "FAIL" : "PASS", failed, results.size(),
                skipped);
  }
  std::fflush(stdout);
  return failed ? 1 : 0;
}

}  // namespace sb::app
