#include "render/ui_panels.h"

#include <algorithm>
#include <cfloat>
#include <cstdio>
#include <cstring>
#include <iterator>

#include <imgui.h>

#include "render/progress.h"

namespace sb::render {

namespace {

// '|'-separated choice labels as ImGui's "\0"-separated list.
std::string choices_to_imgui(const char* choices) {
  std::string out = choices ? choices : "";
  std::replace(out.begin(), out.end(), '|', '\0');
  out.push_back('\0');
  return out;
}

bool draw_one(sb::IParameters& p, uint32_t i, const SbParamInfo& info) {
  const bool readonly = (info.flags & SB_PARAM_READONLY) != 0;
  const char* label = info.label && *info.label ? info.label : info.id;
  bool changed = false;
  ImGui::PushID(static_cast<int>(i));
  if (readonly) ImGui::BeginDisabled();
  double v = 0.0;
  if (info.type != SB_PARAM_STRING) p.get(i, &v);
  switch (info.type) {
    case SB_PARAM_DOUBLE: {
      // The unit goes into the printf format, so a literal '%' must be doubled.
      std::string format = "%.4g";
      if (info.unit && *info.unit) {
        format += ' ';
        for (const char* u = info.unit; *u; ++u) format += *u == '%' ? std::string("%%") : std::string(1, *u);
      }
      changed = ImGui::SliderScalar(label, ImGuiDataType_Double, &v, &info.min_value,
                                    &info.max_value, format.c_str());
      break;
    }
    case SB_PARAM_INT: {
      int iv = static_cast<int>(v), lo = static_cast<int>(info.min_value),
          hi = static_cast<int>(info.max_value);
      if (ImGui::SliderInt(label, &iv, lo, hi)) v = iv, changed = true;
      break;
    }
    case SB_PARAM_BOOL: {
      bool b = v != 0.0;
      if (ImGui::Checkbox(label, &b)) v = b ? 1.0 : 0.0, changed = true;
      break;
    }
    case SB_PARAM_CHOICE: {
      int c = static_cast<int>(v);
      const std::string items = choices_to_imgui(info.choices);
      if (ImGui::Combo(label, &c, items.c_str())) v = c, changed = true;
      break;
    }
    case SB_PARAM_STRING: {
      char buf[512] = {};
      uint32_t needed = 0;
      p.get_string(i, buf, sizeof buf, &needed);
      // Applied on Enter: a path half typed must not trigger a rebuild per keystroke.
      if (ImGui::InputText(label, buf, sizeof buf, ImGuiInputTextFlags_EnterReturnsTrue)) {
        changed = p.set_string(i, buf) == SB_OK;
      }
      break;
    }
    default:
      ImGui::TextDisabled("%s: unknown type %u", label, info.type);
  }
  if (changed && info.type != SB_PARAM_STRING) changed = p.set(i, v) == SB_OK;
  if (readonly) ImGui::EndDisabled();
  if (ImGui::IsItemHovered() && (info.flags & SB_PARAM_REBUILD))
    ImGui::SetTooltip("Changing this rebuilds the object.");
  ImGui::PopID();
  return changed && !readonly;
}

// The item's simplified knot diagram in a small square below its info, in the panel's text
// colour (or, in the colouring mode, each arc in its colour), y up as in the view.
void draw_diagram_inset(const SceneItemRow& it) {
  ImGui::TextDisabled("%s", it.diagram_caption.c_str());
  const float side = std::clamp(ImGui::GetContentRegionAvail().x, 96.0f, 140.0f);
  const ImVec2 o = ImGui::GetCursorScreenPos();
  ImGui::Dummy(ImVec2(side, side));
  ImDrawList* dl = ImGui::GetWindowDrawList();
  const float half = 0.5f * side, r = half - 4.0f;
  const ImU32 colour = ImGui::GetColorU32(ImGuiCol_Text);
  std::vector<ImVec2> pts;
  const bool coloured = it.diagram_colours.size() == it.diagram.size();
  for (size_t k = 0; k < it.diagram.size(); ++k) {
    pts.clear();
    for (const auto& p : it.diagram[k]) pts.emplace_back(o.x + half + r * p[0], o.y + half - r * p[1]);
    const ImU32 c = coloured ? ImGui::GetColorU32(ImVec4(it.diagram_colours[k][0], it.diagram_colours[k][1],
                                                         it.diagram_colours[k][2], 1.0f))
                             : colour;
    dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), c, ImDrawFlags_None, coloured ? 2.0f : 1.5f);
  }
}

void draw_picker(const char* label, const Picker& picker, UiModel& model,
                 void (UiModel::*on_select)(const std::string&)) {
  const char* preview = picker.current.empty() ? "(none)" : picker.current.c_str();
  if (ImGui::BeginCombo(label, preview)) {
    for (const auto& id : picker.ids) {
      const bool selected = id == picker.current;
      if (ImGui::Selectable(id.c_str(), selected) && !selected) (model.*on_select)(id);
      if (selected) ImGui::SetItemDefaultFocus();
    }
    ImGui::EndCombo();
  }
}

void draw_plugins(UiModel& model) {
  const auto rows = model.plugins();
  const ImGuiTableFlags flags = ImGuiTableFlags_RowBg | ImGuiTableFlags_BordersInnerV |
                                ImGuiTableFlags_SizingStretchProp | ImGuiTableFlags_Resizable;
  if (!ImGui::BeginTable("plugins", 4, flags)) return;
  ImGui::TableSetupColumn("id");
  ImGui::TableSetupColumn("kind");
  ImGui::TableSetupColumn("version");
  ImGui::TableSetupColumn("state");
  ImGui::TableHeadersRow();
  for (const auto& r : rows) {
    ImGui::TableNextRow();
    ImGui::TableNextColumn();
    ImGui::TextUnformatted(r.id.empty() ? "?" : r.id.c_str());
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", r.file.c_str());
    ImGui::TableNextColumn();
    ImGui::TextUnformatted(r.kind.c_str());
    ImGui::TableNextColumn();
    ImGui::TextUnformatted(r.version.c_str());
    ImGui::TableNextColumn();
    if (r.loaded) {
      ImGui::TextColored(ImVec4(0.45f, 0.85f, 0.45f, 1.0f), "loaded");
    } else {
      ImGui::TextColored(ImVec4(0.95f, 0.45f, 0.35f, 1.0f), "refused");
      if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s\n%s", r.file.c_str(), r.reason.c_str());
    }
  }
  ImGui::EndTable();
  // Reasons in full below the table: a refusal must be readable without hovering.
  for (const auto& r : rows)
    if (!r.loaded) ImGui::TextWrapped("%s: %s", r.file.c_str(), r.reason.c_str());
}

float status_height() { return ImGui::GetFrameHeight() + 8.0f; }

void draw_status(UiModel& model, const ImVec2& display) {
  const StatusInfo st = model.status();
  const float h = status_height();
  ImGui::SetNextWindowPos(ImVec2(0.0f, display.y - h));
  ImGui::SetNextWindowSize(ImVec2(display.x, h));
  const ImGuiWindowFlags flags = ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove |
                                 ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoFocusOnAppearing |
                                 ImGuiWindowFlags_NoNav;
  if (ImGui::Begin("##status", nullptr, flags)) {
    ImGui::Text("servo %.0f Hz | tick %.1f us | %llu stalls | %.1f fps", st.servo_hz, st.tick_us,
                static_cast<unsigned long long>(st.stalls), st.fps);
    if (st.force_fault) {  // force is off until the user says otherwise
      ImGui::SameLine();
      ImGui::TextColored(ImVec4(1.0f, 0.35f, 0.3f, 1.0f), "force off: safety fault");
      ImGui::SameLine();
      if (ImGui::SmallButton("re-arm")) model.on_rearm();
    }
    if (!st.servo_scheduling.empty()) {  // whether the servo thread got real-time scheduling
      ImGui::SameLine();
      ImGui::TextDisabled("| %s", st.servo_scheduling.c_str());
    }
    if (st.log_lines_dropped > 0) {
      ImGui::SameLine();
      ImGui::TextDisabled("|");
      ImGui::SameLine();
      ImGui::TextColored(ImVec4(1.0f, 0.7f, 0.2f, 1.0f), "%llu log lines dropped",
                         static_cast<unsigned long long>(st.log_lines_dropped));
    }
    if (!st.narration.empty()) {
      ImGui::SameLine();
      ImGui::TextDisabled("|");
      ImGui::SameLine();
      ImGui::TextUnformatted(st.narration.c_str());
    }
    if (!st.messages.empty()) {
      ImGui::SameLine();
      ImGui::TextDisabled("|");
      ImGui::SameLine();
      ImGui::TextUnformatted(st.messages.back().c_str());
      if (ImGui::IsItemHovered() && st.messages.size() > 1) {
        ImGui::BeginTooltip();
        const size_t first = st.messages.size() > 12 ? st.messages.size() - 12 : 0;
        for (size_t i = first; i < st.messages.size(); ++i) ImGui::TextUnformatted(st.messages[i].c_str());
        ImGui::EndTooltip();
      }
    }
  }
  ImGui::End();
}

}  // namespace

std::vector<uint32_t> draw_parameters(sb::IParameters& params, const char* id_scope) {
  std::vector<uint32_t> changed;
  ImGui::PushID(id_scope);
  const char* group = "";
  const uint32_t n = params.count();
  for (uint32_t i = 0; i < n; ++i) {
    SbParamInfo info{};
    info.struct_size = sizeof info;
    if (params.info(i, &info) != SB_OK || (info.flags & SB_PARAM_HIDDEN)) continue;
    const char* g = info.group ? info.group : "";
    if (std::strcmp(g, group) != 0) {
      if (*g) {  // ImGui 1.86 has no SeparatorText
        ImGui::Separator();
        ImGui::TextDisabled("%s", g);
      }
      group = g;
    }
    if (draw_one(params, i, info)) changed.push_back(i);
  }
  ImGui::PopID();
  return changed;
}

bool draw_render_options(RenderOptions* o) {
  bool changed = false;
  ImGui::PushID("render_modes");
  for (const ModeRef& m : describe_modes(*o)) {
    ImGui::PushID(m.name);
    changed |= ImGui::Checkbox(m.name, m.on);
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", m.help);
    if (*m.on) {
      ImGui::Indent();
      for (const ParamRef& p : m.params) {
        switch (p.kind) {
          case ParamRef::Bool: changed |= ImGui::Checkbox(p.key, static_cast<bool*>(p.ptr)); break;
          case ParamRef::Map:
            changed |= ImGui::Combo(p.key, static_cast<int*>(p.ptr), "ramp\0viridis\0grey\0coolwarm\0");
            break;
          case ParamRef::Int: {
            // Sliders over a sensible part of the accepted range.
            const int lo = int(p.lo), hi = int(std::min(p.hi, 256.0));
            changed |= ImGui::SliderInt(p.key, static_cast<int*>(p.ptr), lo, hi);
            break;
          }
          case ParamRef::Float: {
            const float lo = float(std::max(p.lo, -10.0)), hi = float(std::min(p.hi, 10.0));
            changed |= ImGui::SliderFloat(p.key, static_cast<float*>(p.ptr), lo, hi, "%.3g");
            break;
          }
        }
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", p.help);
      }
      ImGui::Unindent();
    }
    ImGui::PopID();
  }
  ImGui::PopID();
  return changed;
}

FreeArea free_area_beside(double panel_x0, double panel_x1, double status_h, double display_w, double display_h) {
  FreeArea a;
  if (!(display_w > 1) || !(display_h > 1)) return a;
  const double left = std::clamp(panel_x0, 0.0, display_w), right = std::clamp(panel_x1, 0.0, display_w);
  // The object goes on the wider side of the panel.
  if (display_w - right >= left) a.x0 = right / display_w;
  else a.x1 = left / display_w;
  a.y1 = std::clamp(1.0 - status_h / display_h, 0.05, 1.0);
  if (a.x1 - a.x0 < 0.05) a.x0 = 0, a.x1 = 1;  // a panel over everything: frame the window
  return a;
}

void initial_panel_rect(double display_w, double display_h, double* x, double* y, double* w, double* h) {
  *x = 8.0;
  *y = 8.0;
  *w = std::clamp(0.4 * display_w, 220.0, 400.0);  // a narrow window keeps room for the object
  *h = std::max(200.0, display_h - 60.0);
}

// The workshop's title, the station with its text and the buttons to step, the presenter
// toggle, and the offer to restore a crashed session's scene.
static void draw_workshop(UiModel& model) {
  const WorkshopInfo w = model.workshop();
  if (!w.restore_offer.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1.0f, 0.8f, 0.3f, 1.0f));
    ImGui::TextWrapped("%s", w.restore_offer.c_str());
    ImGui::PopStyleColor();
    if (ImGui::Button("restore it")) model.on_restore(true);
    ImGui::SameLine();
    if (ImGui::Button("discard it")) model.on_restore(false);
    ImGui::Separator();
  }
  if (w.title.empty() && w.station_count == 0 && !w.presenter_available) return;
  if (!w.title.empty()) ImGui::TextWrapped("%s", w.title.c_str());
  if (w.station_count > 0) {
    ImGui::Text("Station %zu of %zu: %s", w.station + 1, w.station_count, w.station_title.c_str());
    if (!w.station_text.empty()) ImGui::TextWrapped("%s", w.station_text.c_str());
    ImGui::BeginDisabled(w.station == 0);
    if (ImGui::Button("< previous")) model.on_station(w.station - 1);
    ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::BeginDisabled(w.station + 1 >= w.station_count);
    if (ImGui::Button("next >")) model.on_station(w.station + 1);
    ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::TextDisabled("PageUp/PageDown, P/N");
  }
  if (w.presenter_available) {
    bool on = w.presenter_on;
    if (ImGui::Checkbox("presenter window", &on)) model.on_presenter(on);
  }
  ImGui::Separator();
}

void draw_progress_bars(const std::vector<const Progress*>& bars, double t_s) {
  std::vector<const Progress*> shown;
  for (const Progress* p : bars)
    if (p && p->visible(t_s)) shown.push_back(p);
  if (shown.empty()) return;
  const ImVec2 display = ImGui::GetIO().DisplaySize;
  ImGui::SetNextWindowPos(ImVec2(display.x * 0.5f, display.y - 12.0f), ImGuiCond_Always, ImVec2(0.5f, 1.0f));
  ImGui::SetNextWindowBgAlpha(0.8f);
  const ImGuiWindowFlags flags = ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize |
                                 ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoFocusOnAppearing |
                                 ImGuiWindowFlags_NoNav | ImGuiWindowFlags_NoInputs;
  if (ImGui::Begin("##progress", nullptr, flags)) {
    for (const Progress* p : shown) {
      char text[64];
      // Unknown fraction: the elapsed time, so the user still sees the work is alive.
      if (p->known()) std::snprintf(text, sizeof text, "%.0f %%", 100.0 * p->fraction());
      else std::snprintf(text, sizeof text, "%.1f s", p->elapsed_s(t_s));
      ImGui::TextUnformatted(p->label().c_str());
      ImGui::ProgressBar(p->known() ? p->fraction() : 0.0f, ImVec2(260.0f, 0.0f), text);
    }
  }
  ImGui::End();
}

// The world's parameters under the items, with the stable step T0 beside dt.
static void draw_physics(UiModel& model) {
  PhysicsUiState p;
  if (!model.physics(&p) || !ImGui::TreeNode("physics")) return;
  bool changed = false;
  changed |= ImGui::InputDouble("gravity [su/s^2]", &p.gravity, 0, 0, "%.3g", ImGuiInputTextFlags_EnterReturnsTrue);
  changed |= ImGui::InputDouble("dt [s]", &p.dt, 0, 0, "%.3g", ImGuiInputTextFlags_EnterReturnsTrue);
  ImGui::SameLine();
  if (p.stable_step > 0) {
    const bool stable = p.dt < p.stable_step;
    ImGui::TextColored(stable ? ImVec4(0.6f, 0.9f, 0.6f, 1) : ImVec4(1, 0.5f, 0.4f, 1), "T0 %.3g s", p.stable_step);
  } else {
    ImGui::TextDisabled("T0: nothing deforms");
  }
  changed |= ImGui::InputDouble("thickness [su]", &p.thickness, 0, 0, "%.3g", ImGuiInputTextFlags_EnterReturnsTrue);
  static const char* const integrators[] = {"explicit Euler", "semi-implicit Euler"};
  changed |= ImGui::Combo("integrator", &p.integrator, integrators, 2);
  ImGui::TextDisabled(p.simulating ? "simulating: %llu steps" : "off: every item is fixed (%llu steps)",
                      static_cast<unsigned long long>(p.steps));
  if (p.speed > 0) {
    ImGui::SameLine();
    if (p.speed < 0.95)
      ImGui::TextColored(ImVec4(1, 0.5f, 0.4f, 1), "%.2gx real time: each step takes longer than dt", p.speed);
    else
      ImGui::TextDisabled("%.2gx real time", p.speed);
  }
  if (changed) model.on_physics_changed(p);
  ImGui::TreePop();
}

FreeArea draw_panels(UiModel& model) {
  const ImVec2 display = ImGui::GetIO().DisplaySize;
  double px, py, pw, ph;
  initial_panel_rect(display.x, display.y, &px, &py, &pw, &ph);
  ImGui::SetNextWindowPos(ImVec2(float(px), float(py)), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(float(pw), float(ph)), ImGuiCond_FirstUseEver);
  FreeArea free;
  const bool open = ImGui::Begin("Shadowbench");
  {
    const ImVec2 pos = ImGui::GetWindowPos(), size = ImGui::GetWindowSize();
    free = free_area_beside(pos.x, pos.x + size.x, status_height(), display.x, display.y);
  }
  if (open) {
    // Widgets take half the panel so labels (with their units) stay readable.
    ImGui::PushItemWidth(ImGui::GetWindowWidth() * 0.45f);
    draw_workshop(model);
    if (!model.panel_hidden("scene") && ImGui::CollapsingHeader("Scene", ImGuiTreeNodeFlags_DefaultOpen)) {
      const auto items = model.items();
      for (size_t k = 0; k < items.size(); ++k) {
        const auto& it = items[k];
        ImGui::PushID(static_cast<int>(k));
        bool visible = it.visible;
        if (ImGui::Checkbox("##visible", &visible)) model.on_item_visible(k, visible);
        ImGui::SameLine();
        if (ImGui::TreeNodeEx(it.name.c_str(), ImGuiTreeNodeFlags_DefaultOpen)) {
          if (it.params)
            for (uint32_t i : draw_parameters(*it.params, "params")) model.on_param_changed(k, i);
          else
            ImGui::TextDisabled("no parameters");
          if (!it.info.empty()) ImGui::TextWrapped("%s", it.info.c_str());
          if (!it.diagram.empty()) draw_diagram_inset(it);
          if (it.edited) ImGui::TextDisabled("edited (saved with its geometry)");
          if (it.material >= 0) {
            int m = it.material;
            if (ImGui::Combo("material", &m, MATERIAL_NAMES, int(std::size(MATERIAL_NAMES)))) model.on_item_material(k, m);
          }
          if (it.rebuild_pending) {
            // A parameter changed on an edited item: rebuilding discards the edits.
            ImGui::TextWrapped("Rebuild from the parameters? The edits and the undo history are lost.");
            if (ImGui::Button("rebuild")) model.on_rebuild_answer(k, true);
            ImGui::SameLine();
            if (ImGui::Button("keep the edits")) model.on_rebuild_answer(k, false);
          }
          ImGui::TreePop();
        }
        ImGui::PopID();
      }
      draw_physics(model);
      const EditHistory h = model.history();
      ImGui::BeginDisabled(h.undo.empty());
      if (ImGui::Button("undo")) model.on_undo();
      ImGui::EndDisabled();
      ImGui::SameLine();
      ImGui::BeginDisabled(h.redo.empty());
      if (ImGui::Button("redo")) model.on_redo();
      ImGui::EndDisabled();
      if (!h.undo.empty() || !h.redo.empty()) {
        ImGui::SameLine();
        if (ImGui::TreeNode("history", "history (%zu)", h.undo.size())) {
          for (const std::string& l : h.undo) ImGui::BulletText("%s", l.c_str());
          for (size_t i = h.redo.size(); i-- > 0;) ImGui::TextDisabled("  %s (undone)", h.redo[i].c_str());
          ImGui::TreePop();
        }
      }
    }
    if (!model.panel_hidden("interaction") && ImGui::CollapsingHeader("Interaction", ImGuiTreeNodeFlags_DefaultOpen)) {
      draw_picker("mode", model.modes(), model, &UiModel::on_mode_selected);
      draw_picker("device", model.devices(), model, &UiModel::on_device_selected);
      const auto sons = model.sonifiers();
      if (!sons.empty()) ImGui::TextUnformatted("sonifiers");
      for (const auto& s : sons) {
        bool on = s.enabled;
        if (ImGui::Checkbox(s.id.c_str(), &on)) model.on_sonifier_enabled(s.id, on);
      }
    }
    UiModel::Calibration cal;
    if (!model.panel_hidden("calibration") && model.calibration(&cal) && ImGui::CollapsingHeader("Device calibration")) {
      bool changed = ImGui::InputDouble("shadow units per m", &cal.su_per_m, 0.5, 5.0, "%.3f");
      float c[3] = {float(cal.centre_m[0]), float(cal.centre_m[1]), float(cal.centre_m[2])};
      if (ImGui::DragFloat3("centre [m]", c, 0.001f, -1.0f, 1.0f, "%.3f")) {
        for (int i = 0; i < 3; ++i) cal.centre_m[i] = c[i];
        changed = true;
      }
      changed |= ImGui::Combo("axes", &cal.axis_order, "xyz\0xzy\0yxz\0yzx\0zxy\0zyx\0");
      changed |= ImGui::Checkbox("flip x", &cal.flip[0]);
      ImGui::SameLine();
      changed |= ImGui::Checkbox("flip y", &cal.flip[1]);
      ImGui::SameLine();
      changed |= ImGui::Checkbox("flip z", &cal.flip[2]);
      if (changed && cal.su_per_m > 0) model.on_calibration_changed(cal);
      if (ImGui::Button("fit the workspace to the shadow")) model.on_calibration_auto();
    }
    if (!model.panel_hidden("view") && ImGui::CollapsingHeader("View", ImGuiTreeNodeFlags_DefaultOpen)) {
      if (ImGui::Button("best view")) model.on_best_view();
      ViewUiState v = model.view_state();
      bool changed = false;
      int proj = v.perspective ? 1 : 0;
      changed |= ImGui::Combo("projection", &proj, "orthographic\0perspective\0");
      v.perspective = proj == 1;
      if (v.perspective) {
        const double lo = 1.5, hi = 50.0;
        changed |= ImGui::SliderScalar("eye distance d", ImGuiDataType_Double, &v.eye_distance, &lo, &hi, "%.2f su");
      }
      changed |= draw_render_options(&v.render);
      if (changed) model.on_view_state_changed(v);
      ImGui::TextDisabled("drag: turn 3D | shift/right drag: turn in 4D\nwheel: zoom | middle drag: orbit");
    }
    if (!model.panel_hidden("live") && ImGui::CollapsingHeader("Live")) {  // where looking beats reading numbers
      const StatusInfo st = model.status();
      auto plot = [](const char* label, const std::vector<float>& v, const char* unit) {
        if (v.empty()) return;
        char overlay[48];
        std::snprintf(overlay, sizeof overlay, "%.3g %s", double(v.back()), unit);
        ImGui::PlotLines(label, v.data(), int(v.size()), 0, overlay, 0.0f, FLT_MAX, ImVec2(0, 48));
      };
      plot("force", st.force_history_n, "N");
      plot("tick time", st.tick_us_history, "us");
      plot("servo rate", st.servo_hz_history, "Hz");
    }
    if (!model.panel_hidden("plugins") && ImGui::CollapsingHeader("Plugins")) draw_plugins(model);
    ImGui::PopItemWidth();
  }
  ImGui::End();
  draw_status(model, display);
  return free;
}

}  // namespace sb::render
