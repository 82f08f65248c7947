// The presenter window: the view alone, without panels, for a projector. It opens on the
// second monitor when there is one (full screen there), else as an ordinary window; in a
// scripted run it stays invisible and still renders, so scripts and headless runs with
// --presenter behave as on a desk. The picture is the main window's scene rendered
// offscreen in the main context at the presenter's size and shown here with a blit, so
// the two contexts share nothing and the renderer keeps one context.
// Thread: main (GLFW's rule).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

struct GLFWwindow;

namespace sb::app {

class Presenter {
 public:
  // Needs GLFW initialised (the main window open). nullptr with *error on failure.
  static std::unique_ptr<Presenter> open(bool visible, std::string* error);
  ~Presenter();
  Presenter(const Presenter&) = delete;
  Presenter& operator=(const Presenter&) = delete;

  void size(int* w, int* h) const;  // framebuffer pixels
  // Shows rgba (w x h, rows bottom-up) and swaps; leaves no context current.
  void show(const std::vector<uint8_t>& rgba, int w, int h);
  bool closed() const;  // the user closed it
  const std::string& where() const { return where_; }  // "monitor NAME" or "a window"

 private:
  Presenter() = default;
  GLFWwindow* window_ = nullptr;
  unsigned texture_ = 0, fbo_ = 0;
  int tex_w_ = 0, tex_h_ = 0;
  std::string where_;
};

}  // namespace sb::app
