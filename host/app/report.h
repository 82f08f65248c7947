// The JSON report of a run: what ran, tick timings, forces, safety and events.
// Everything but the wall-clock timings (tick_us, frame_ms) depends only on the inputs,
// so two scripted runs with the same inputs give identical reports once those are removed.
#pragma once

#include <string>
#include <vector>

#include <shadowbench/events.h>

namespace sb::app {

struct ReportEvent {
  double t_s;
  std::string type;   // "contact", "release", "crossing", "collision", "button", or the custom name
  std::string source; // plugin id that raised it ("" for the host)
  int32_t a, b;
  double value[4];
  uint64_t item_id = 0;  // the item it is about (SbShadowItem::item_id), 0 when none
};

// A --step of a scripted run and what it did.
struct ReportStep {
  uint64_t tick = 0, at_tick = 0;  // asked for, and the control step's tick it ran at
  std::string action;               // "undo" or "redo"
  bool done = false;                // false: nothing to undo / redo
  std::string label;                // the step undone or redone
};

struct Report {
  uint64_t ticks = 0, frames = 0;
  double servo_rate_hz = 0;
  double tick_median_us = 0, tick_p99_us = 0, tick_p999_us = 0, tick_max_us = 0;
  double frame_host_ms_median = 0;     // renderer host time per frame (wall clock)
  double force_max_n = 0;
  uint64_t safety_clamped = 0, safety_faults = 0, safety_overruns = 0, safety_stalls = 0;
  uint64_t safety_heat_invalid = 0, safety_rearms = 0;
  bool safety_fault_latched = false;   // at the end of the run
  double force_cap_n = 0;              // the host's force cap in use [N]
  uint64_t events_dropped = 0;
  uint64_t device_stalls = 0;          // ticks whose read_state blocked past the budget (in stalls too)
  uint64_t device_jumps = 0;           // samples further from the previous one than the device moves in a tick
  uint64_t log_lines_dropped = 0;      // haptic-thread log lines the full ring lost
  std::string servo_scheduling;        // what the servo thread got: "SCHED_FIFO 80, memory locked, core 3"
  std::vector<ReportEvent> events;
  std::vector<ReportStep> steps;       // --step actions, in order
  std::string object_summary;          // JSON array text of the items
  std::string mode, device;
  double su_per_m = 0;                 // the device calibration used
  double centre_m[3] = {0, 0, 0};
  std::vector<std::string> sonifiers;
  std::vector<std::string> messages;   // warnings and errors shown to the user
  std::string screenshot, audio;       // outputs written
  // From the mode's sb.mode_stats.v1 (sticky): written only when the mode offers it.
  bool has_mode_stats = false;
  uint64_t contact_ticks = 0, sheet_jumps = 0;
  uint32_t local_model_faces_median = 0, local_model_faces_max = 0;

  // The simulation (physics_runner.h), JSON object text; empty when nothing was simulated.
  std::string physics;

  void add_event(const SbEvent& e, const std::string& source, uint64_t item_id = 0);
  std::string to_json() const;
};

const char* event_type_name(uint32_t type);

}  // namespace sb::app
