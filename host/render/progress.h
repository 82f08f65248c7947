// A progress bar for work that outlasts a glance (best view search, background analyses):
// shown only once the work has run for show_after_s (0.3 s, so quick work never flickers a
// bar), its fraction never moves backwards, hidden as soon as the work ends.
//
// Threads: [main]. Workers report through a std::atomic<float> the main thread passes to
// report() each frame.
#pragma once

#include <string>

namespace sb::render {

class Progress {
 public:
  static constexpr double show_after_s = 0.3;

  // Starts (or restarts) tracking work named label at time t_s [s].
  void begin(std::string label, double t_s);
  // The work's fraction done in [0, 1] (clamped); a smaller value than before is ignored.
  // Negative: unknown (the bar shows the elapsed time only).
  void report(double fraction);
  void end() { active_ = false; }

  bool active() const { return active_; }
  bool visible(double t_s) const { return active_ && t_s - t0_s_ >= show_after_s; }
  float fraction() const { return fraction_; }  // 0 while unknown
  bool known() const { return known_; }
  double elapsed_s(double t_s) const { return active_ ? t_s - t0_s_ : 0.0; }
  const std::string& label() const { return label_; }

 private:
  std::string label_;
  double t0_s_ = 0;
  float fraction_ = 0;
  bool known_ = false, active_ = false;
};

}  // namespace sb::render
