#include "profile_chooser.h"

#include <algorithm>
#include <filesystem>

#include <imgui.h>

#include <render/gl.h>
#include <render/window.h>

#include <GLFW/glfw3.h>

namespace sb::app {
namespace fs = std::filesystem;

std::string ProfileEntry::title() const {
  if (profile && !profile->title.empty()) return profile->title;
  if (profile && !profile->name.empty()) return profile->name;
  return fs::path(path).stem().string();
}

std::vector<ProfileEntry> list_profiles(const std::string& dir) {
  std::vector<std::string> files;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec))
    if (e.path().extension() == ".json" && e.is_regular_file(ec)) files.push_back(e.path().string());
  std::sort(files.begin(), files.end(), [](const std::string& a, const std::string& b) {
    const bool da = fs::path(a).filename() == "default.json", db = fs::path(b).filename() == "default.json";
    return da != db ? da : a < b;
  });
  std::vector<ProfileEntry> out;
  for (const std::string& f : files) {
    ProfileEntry e;
    e.path = f;
    e.profile = read_profile(f, &e.error);
    out.push_back(std::move(e));
  }
  return out;
}

std::optional<size_t> run_profile_chooser(render::Window& window, const std::vector<ProfileEntry>& entries,
                                          const std::vector<Thumbnail>& thumbnails, const std::function<bool()>& stop) {
  std::vector<GLuint> textures(entries.size(), 0);
  for (size_t i = 0; i < entries.size() && i < thumbnails.size(); ++i) {
    const Thumbnail& t = thumbnails[i];
    if (t.rgba.empty()) continue;
    glGenTextures(1, &textures[i]);
    glBindTexture(GL_TEXTURE_2D, textures[i]);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, t.width, t.height, 0, GL_RGBA, GL_UNSIGNED_BYTE, t.rgba.data());
  }
  glBindTexture(GL_TEXTURE_2D, 0);
  std::optional<size_t> picked;
  size_t selected = 0;
  while (!picked && !window.should_close() && !(stop && stop())) {
    window.poll_events();
    for (const SbUiEvent& e : window.take_events()) {
      if (e.type != SB_UI_KEY || e.action != 1) continue;
      if (e.key == GLFW_KEY_DOWN && selected + 1 < entries.size()) ++selected;
      if (e.key == GLFW_KEY_UP && selected > 0) --selected;
      if ((e.key == GLFW_KEY_ENTER || e.key == GLFW_KEY_KP_ENTER) && entries[selected].profile) picked = selected;
      if (e.key == GLFW_KEY_ESCAPE) window.request_close();
    }
    window.begin_ui_frame();
    const ImVec2 display = ImGui::GetIO().DisplaySize;
    ImGui::SetNextWindowPos(ImVec2(0, 0));
    ImGui::SetNextWindowSize(display);
    ImGui::Begin("Choose a workshop", nullptr, ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoCollapse);
    ImGui::TextWrapped("Choose a workshop (arrows and Enter, or a click). --profile F opens one directly.");
    ImGui::Separator();
    for (size_t i = 0; i < entries.size(); ++i) {
      const ProfileEntry& e = entries[i];
      ImGui::PushID(int(i));
      ImGui::BeginGroup();
      if (textures[i]) {
        const Thumbnail& t = thumbnails[i];
        // Rows come bottom-up: flip v.
        ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(textures[i])), ImVec2(float(t.width), float(t.height)),
                     ImVec2(0, 1), ImVec2(1, 0));
      } else {
        ImGui::Dummy(ImVec2(200, 150));
      }
      ImGui::EndGroup();
      ImGui::SameLine();
      ImGui::BeginGroup();
      if (ImGui::Selectable(e.title().c_str(), selected == i, ImGuiSelectableFlags_AllowDoubleClick)) {
        selected = i;
        if (e.profile) picked = i;
      }
      if (e.profile) {
        if (!e.profile->leader_notes.empty()) ImGui::TextWrapped("%s", e.profile->leader_notes.c_str());
        if (!e.profile->stations.empty()) ImGui::TextDisabled("%zu stations", e.profile->stations.size());
      } else {
        ImGui::TextColored(ImVec4(1, 0.5f, 0.4f, 1), "cannot be opened: %s", e.error.c_str());
      }
      ImGui::TextDisabled("%s", e.path.c_str());
      ImGui::EndGroup();
      ImGui::Separator();
      ImGui::PopID();
    }
    ImGui::End();
    int w = 0, h = 0;
    window.framebuffer_size(&w, &h);
    glViewport(0, 0, w, h);
    glClearColor(0.1f, 0.1f, 0.12f, 1);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    window.render_ui();
    window.swap_buffers();
  }
  for (GLuint t : textures)
    if (t) glDeleteTextures(1, &t);
  return picked;
}

}  // namespace sb::app
