// The panels run headless (an ImGui context without a backend): they draw every model
// row and every parameter type (each visible parameter's value is read), call back only
// on changes, and skip hidden parameters (a hidden one's value is never read).
#include <cmath>

#include <gtest/gtest.h>
#include <imgui.h>

#include "render/ui_panels.h"

namespace sb::render {
namespace {

class FakeParams final : public sb::IParameters {
 public:
  uint32_t count() noexcept override { return 5; }
  int32_t info(uint32_t i, SbParamInfo* out) noexcept override {
    if (out->struct_size < sizeof(SbParamInfo) || i >= 5) return SB_ERR_SIZE;
    static const char* ids[] = {"radius", "steps", "closed", "style", "file"};
    *out = SbParamInfo{sizeof(SbParamInfo), ids[i], ids[i], i, 0, 0.0, 10.0, 1.0, i == 0 ? "m" : "",
                       i < 2 ? "shape" : "", i == 3 ? "a|b|c" : nullptr, i == 4 ? "x.off" : nullptr};
    if (i == 2) out->flags = SB_PARAM_HIDDEN;
    ++info_calls[i];
    return SB_OK;
  }
  int32_t get(uint32_t i, double* out) noexcept override {
    ++get_calls[i];
    *out = values[i];
    return SB_OK;
  }
  int32_t set(uint32_t i, double v) noexcept override {
    ++sets;
    values[i] = v;
    return SB_OK;
  }
  int32_t get_string(uint32_t i, char* buf, uint32_t cap, uint32_t* needed) noexcept override {
    ++get_calls[i];
    std::snprintf(buf, cap, "x.off");
    *needed = 6;
    return SB_OK;
  }
  int32_t set_string(uint32_t, const char*) noexcept override {
    ++sets;
    return SB_OK;
  }
  double values[5] = {1.0, 3.0, 1.0, 1.0, 0.0};
  int info_calls[5] = {};
  int get_calls[5] = {};  // get or get_string: the panel drew that parameter
  int sets = 0;
};

class FakeModel final : public UiModel {
 public:
  std::vector<PluginRow> plugins() override {
    return {{"clifford_torus", "object", "clifford_torus.so", "1.0", true, ""},
            {"", "?", "broken.so", "", false, "ABI major 2, host speaks 1"}};
  }
  std::vector<SceneItemRow> items() override {
    std::vector<SceneItemRow> rows{{"torus", &params, true, "3 crossings"}, {"knot", nullptr, false, ""}};
    if (diagram_points > 1) {
      // A circle in three arcs (three gaps), as a simplified diagram's drawing.
      for (int k = 0; k < 3; ++k) {
        auto& arc = rows[1].diagram.emplace_back();
        for (int i = 0; i < diagram_points; ++i) {
          const float a = 2.0944f * (static_cast<float>(k) + 0.9f * static_cast<float>(i) / static_cast<float>(diagram_points - 1));
          arc.push_back({std::cos(a), std::sin(a)});
        }
      }
      rows[1].diagram_caption = "simplified diagram: 3 crossings";
    }
    return rows;
  }
  int diagram_points = 0;  // per arc; 0: no diagram
  void on_param_changed(size_t, uint32_t) override { ++callbacks; }
  void on_item_visible(size_t, bool) override { ++callbacks; }
  Picker modes() override { return {{"touch", "sketch"}, "touch"}; }
  void on_mode_selected(const std::string&) override { ++callbacks; }
  Picker devices() override { return {{"mouse", "phantom"}, ""}; }
  void on_device_selected(const std::string&) override { ++callbacks; }
  std::vector<SonifierRow> sonifiers() override { return {{"crossing_voice", true}}; }
  void on_sonifier_enabled(const std::string&, bool) override { ++callbacks; }
  ViewUiState view_state() override { return {true, 4.0, {}}; }
  void on_view_state_changed(const ViewUiState&) override { ++callbacks; }
  StatusInfo status() override {
    return {1000.0, 12.5, 60.0, {"loaded 2 plugins", "ready"}, "U1 O2 U3", true, "SCHED_FIFO 80, memory locked, core 3", 2, 7, {0.1f, 0.4f}, {12.0f, 13.0f}, {1000.0f, 999.0f}};
  }
  FakeParams params;
  int callbacks = 0;
};

TEST(UiPanels, draw_every_row_and_call_back_only_on_change) {
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;
  io.DisplaySize = ImVec2(1024, 768);
  unsigned char* pixels = nullptr;
  int w = 0, h = 0;
  io.Fonts->GetTexDataAsRGBA32(&pixels, &w, &h);  // a headless context still needs a font
  FakeModel model;
  for (int frame = 0; frame < 3; ++frame) {
    io.DeltaTime = 1.0f / 60.0f;
    ImGui::NewFrame();
    ImGui::GetCurrentContext();
    draw_panels(model);
    ImGui::Render();
    EXPECT_GT(ImGui::GetDrawData()->TotalVtxCount, 100);
  }
  EXPECT_EQ(model.callbacks, 0);
  EXPECT_EQ(model.params.sets, 0);
  EXPECT_GT(model.params.info_calls[0], 0);
  // Parameter 2 is hidden; 0..4 are double, int, (hidden), choice and string.
  for (int i : {0, 1, 3, 4}) EXPECT_GT(model.params.get_calls[i], 0) << "parameter " << i << " not drawn";
  EXPECT_EQ(model.params.get_calls[2], 0) << "the hidden parameter was drawn";
  ImGui::DestroyContext();
}

// An item's simplified knot diagram is drawn below its info: its polylines' points add
// vertices (the panel's text and widgets stay the same).
TEST(UiPanels, an_items_simplified_diagram_is_drawn_as_an_inset) {
  ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;
  io.DisplaySize = ImVec2(1024, 768);
  unsigned char* pixels = nullptr;
  int w = 0, h = 0;
  io.Fonts->GetTexDataAsRGBA32(&pixels, &w, &h);
  FakeModel model;
  const int points[3] = {0, 21, 201};
  int vertices[3] = {0, 0, 0};
  for (int with = 0; with < 3; ++with) {
    model.diagram_points = points[with];
    for (int frame = 0; frame < 3; ++frame) {
      io.DeltaTime = 1.0f / 60.0f;
      ImGui::NewFrame();
      draw_panels(model);
      ImGui::Render();
      vertices[with] = ImGui::GetDrawData()->TotalVtxCount;
    }
  }
  // The caption and the polylines; each polyline point costs at least 2 vertices.
  EXPECT_GT(vertices[1], vertices[0]);
  EXPECT_GE(vertices[2] - vertices[1], 2 * 3 * (201 - 21)) << vertices[1] << " vs " << vertices[2];
  ImGui::DestroyContext();
}

}  // namespace
}  // namespace sb::render
