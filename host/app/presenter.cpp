#include "presenter.h"

#include <render/gl.h>

#include <GLFW/glfw3.h>

namespace sb::app {

std::unique_ptr<Presenter> Presenter::open(bool visible, std::string* error) {
  std::unique_ptr<Presenter> p(new Presenter());
  int count = 0;
  GLFWmonitor** monitors = glfwGetMonitors(&count);
  GLFWmonitor* second = visible && monitors && count > 1 ? monitors[1] : nullptr;
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_VISIBLE, visible ? GLFW_TRUE : GLFW_FALSE);
  glfwWindowHint(GLFW_DEPTH_BITS, 0);
  int w = 960, h = 540;
  if (second) {
    const GLFWvidmode* mode = glfwGetVideoMode(second);
    if (mode) w = mode->width, h = mode->height;
    const char* name = glfwGetMonitorName(second);
    p->where_ = std::string("monitor ") + (name ? name : "2");
  } else {
    p->where_ = "a window";
  }
  GLFWwindow* previous = glfwGetCurrentContext();
  p->window_ = glfwCreateWindow(w, h, "Shadowbench presenter", second, nullptr);
  if (!p->window_) {
    const char* why = nullptr;
    glfwGetError(&why);
    *error = std::string("cannot open the presenter window: ") + (why ? why : "GLFW refused");
    return nullptr;
  }
  glfwMakeContextCurrent(p->window_);
  glfwSwapInterval(0);  // the main window paces the frames
  glGenTextures(1, &p->texture_);
  glGenFramebuffers(1, &p->fbo_);
  glfwMakeContextCurrent(previous);
  return p;
}

Presenter::~Presenter() {
  if (!window_) return;
  GLFWwindow* previous = glfwGetCurrentContext();
  glfwMakeContextCurrent(window_);
  glDeleteFramebuffers(1, &fbo_);
  glDeleteTextures(1, &texture_);
  glfwMakeContextCurrent(previous == window_ ? nullptr : previous);
  glfwDestroyWindow(window_);
}

void Presenter::size(int* w, int* h) const { glfwGetFramebufferSize(window_, w, h); }

bool Presenter::closed() const { return glfwWindowShouldClose(window_) != 0; }

void Presenter::show(const std::vector<uint8_t>& rgba, int w, int h) {
  if (rgba.size() != size_t(w) * size_t(h) * 4 || w <= 0 || h <= 0) return;
  GLFWwindow* previous = glfwGetCurrentContext();
  glfwMakeContextCurrent(window_);
  glBindTexture(GL_TEXTURE_2D, texture_);
  if (w != tex_w_ || h != tex_h_) {
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, texture_, 0);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    tex_w_ = w;
    tex_h_ = h;
  } else {
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
  }
  glBindTexture(GL_TEXTURE_2D, 0);
  int fw = 0, fh = 0;
  glfwGetFramebufferSize(window_, &fw, &fh);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  glBlitFramebuffer(0, 0, w, h, 0, 0, fw, fh, GL_COLOR_BUFFER_BIT, GL_LINEAR);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glfwSwapBuffers(window_);
  glfwMakeContextCurrent(previous);
}

}  // namespace sb::app
