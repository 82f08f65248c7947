// SIGINT and SIGTERM: a stop request the app honours within half a second, at any point.
//
// The handlers only raise a flag and wake a watchdog thread (both async-signal-safe). The
// app checks the flag between items while loading and once per frame while running, then
// shuts down in order (zero force first). A plugin's single call (an object's build, a
// library's static initialisers) cannot be interrupted, so the set-up before any device
// is open runs inside an ExitSafeSection: if a stop is still pending kStopGraceS after it
// arrived while such a section is open, the watchdog ends the process at once. That is
// safe there, as nothing can push a hand yet. Once a device is open, the normal shutdown
// path is the way out; should it hang (a device's read that never returns holds the servo
// loop, so the loop cannot stop), the watchdog waits kStuckShutdownS, then commands zero
// force through every device that is still open (the crash guard's emergency stops) and
// ends the process.
#pragma once

namespace sb::app {

constexpr double kStopGraceS = 0.3;       // the app's own checks get this long before the watchdog acts
constexpr double kStuckShutdownS = 3.0;   // an ordered shutdown still holding a device after this is stuck

// [main, once] Installs the handlers and starts the watchdog. Idempotent.
void install_stop_signals();
// [any] True once SIGINT or SIGTERM arrived (or request_stop() was called).
bool stop_requested() noexcept;
// [any] The signal that asked (SIGINT, SIGTERM), 0 for request_stop() or none.
int stop_signal() noexcept;
// [any] Raises the flag as a signal would (tests; the UI's quit).
void request_stop() noexcept;
// [any] The exit status of a process stopped this way: 128 + the signal (130, 143).
int stopped_status() noexcept;

// [main] While one is alive, a stop request not honoured within kStopGraceS ends the
// process with status 128 + signal and a line on stderr naming what it was doing.
class ExitSafeSection {
 public:
  explicit ExitSafeSection(const char* doing) noexcept;  // doing: a string literal
  ~ExitSafeSection();
  ExitSafeSection(const ExitSafeSection&) = delete;
  ExitSafeSection& operator=(const ExitSafeSection&) = delete;

 private:
  const char* previous_;
};

}  // namespace sb::app
