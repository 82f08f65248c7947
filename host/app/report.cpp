#include "report.h"

#include <nlohmann/json.hpp>

#include "json_text.h"

namespace sb::app {

const char* event_type_name(uint32_t type) {
  switch (type) {
    case SB_EVENT_CONTACT: return "contact";
    case SB_EVENT_RELEASE: return "release";
    case SB_EVENT_CROSSING: return "crossing";
    case SB_EVENT_COLLISION: return "collision";
    case SB_EVENT_BUTTON: return "button";
    default: return "custom";
  }
}

void Report::add_event(const SbEvent& e, const std::string& source, uint64_t item_id) {
  ReportEvent r{};
  r.item_id = item_id;
  r.t_s = e.t_s;
  r.type = (e.type == SB_EVENT_CUSTOM && e.name) ? e.name : event_type_name(e.type);
  r.source = source;
  r.a = e.a;
  r.b = e.b;
  for (int i = 0; i < 4; ++i) r.value[i] = e.value[i];
  events.push_back(std::move(r));
}

std::string Report::to_json() const {
  using nlohmann::json;
  json j;
  j["shadowbench_report"] = 1;
  j["ticks"] = ticks;
  j["frames"] = frames;
  j["servo_rate_hz"] = servo_rate_hz;
  j["tick_us"] = {{"median", tick_median_us}, {"p99", tick_p99_us}, {"p999", tick_p999_us}, {"max", tick_max_us}};
  j["frame_ms"] = {{"host_median", frame_host_ms_median}};
  j["force_n"] = {{"max", force_max_n}};
  j["safety"] = {{"clamped", safety_clamped},   {"faults", safety_faults},
                 {"overruns", safety_overruns}, {"stalls", safety_stalls},
                 {"device_stalls", device_stalls}, {"device_jumps", device_jumps}, {"heat_invalid", safety_heat_invalid},
                 {"rearms", safety_rearms},     {"fault_latched", safety_fault_latched},
                 {"force_cap_n", force_cap_n}};
  j["servo_scheduling"] = servo_scheduling;
  j["log_lines_dropped"] = log_lines_dropped;
  json ev = json::array();
  for (const ReportEvent& e : events) {
    json x{{"t", e.t_s}, {"type", e.type}, {"a", e.a}, {"b", e.b},
           {"value", {e.value[0], e.value[1], e.value[2], e.value[3]}}};
    if (!e.source.empty()) x["source"] = e.source;
    if (e.item_id) x["item"] = e.item_id;
    if (e.type == "crossing") {
      x["crossing_index"] = e.a;
      x["over"] = e.b != 0;
    }
    ev.push_back(std::move(x));
  }
  j["events"] = ev;
  j["events_dropped"] = events_dropped;
  if (!steps.empty()) {
    json st = json::array();
    for (const ReportStep& s : steps)
      st.push_back({{"tick", s.tick}, {"at_tick", s.at_tick}, {"action", s.action}, {"done", s.done}, {"label", s.label}});
    j["steps"] = st;
  }
  j["items"] = object_summary.empty() ? json::array() : json::parse(object_summary);
  j["mode"] = mode;
  j["device"] = device;
  j["calibration"] = {{"su_per_m", su_per_m}, {"centre_m", {centre_m[0], centre_m[1], centre_m[2]}}};
  j["sonifiers"] = sonifiers;
  j["messages"] = messages;
  j["outputs"] = {{"screenshot", screenshot}, {"audio", audio}};
  if (!physics.empty()) j["physics"] = json::parse(physics);
  if (has_mode_stats) {
    j["local_model_faces"] = {{"median", local_model_faces_median}, {"max", local_model_faces_max}};
    j["contact_ticks"] = contact_ticks;
    j["sheet_jumps"] = sheet_jumps;
  }
  return json_text(j, 2) + "\n";
}

}  // namespace sb::app
