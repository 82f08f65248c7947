#include "render/progress.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace sb::render {

void Progress::begin(std::string label, double t_s) {
  label_ = std::move(label);
  t0_s_ = t_s;
  fraction_ = 0;
  known_ = false;
  active_ = true;
}

void Progress::report(double fraction) {
  if (!active_ || std::isnan(fraction) || fraction < 0) return;
  known_ = true;
  fraction_ = std::max(fraction_, float(std::min(fraction, 1.0)));  // never backwards
}

}  // namespace sb::render
